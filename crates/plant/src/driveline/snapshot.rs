//! The Driveline's time-varying state as a flat list of 64-bit words (FMU states): every
//! field that evolves, in a fixed order, reals as their bit patterns. The parameters are not
//! part of it (the FMU saves those itself and rebuilds the plant before loading).

use super::{Driveline, DrivelineInputs, IgnoredCommands};
use crate::PlantError;
use crate::driveline::bodies::ix;
use crate::driveline::shift::{Phase, ShiftControl};
use crate::measurement::{TorqueSensor, TorqueSensorState};

/// Number of words [`Driveline::save`] writes before the bus signals' (whose queues vary).
pub const WORDS: usize = ix::LEN + 27 + 2 * SENSOR_WORDS;

/// Words of one hub sensor's state.
const SENSOR_WORDS: usize = 11;

fn push_sensor(w: &mut Vec<u64>, s: &TorqueSensorState) {
    let (t0, t) = s.times_s.unwrap_or((f64::NAN, f64::NAN));
    w.push(u64::from(s.times_s.is_some()));
    w.extend([t0, t, s.filter_in_nm, s.filter_out_nm, s.electronics_nm].map(f64::to_bits));
    w.push(s.next_sample);
    w.push(s.held_nm.to_bits());
    w.push(s.noise.0);
    w.push(u64::from(s.noise.1.is_some()));
    w.push(s.noise.1.unwrap_or(0.0).to_bits());
}

fn sensor_state(next: &mut impl FnMut() -> u64) -> TorqueSensorState {
    let real = |w: u64| f64::from_bits(w);
    let started = next() != 0;
    let (t0, t) = (real(next()), real(next()));
    let filter_in_nm = real(next());
    let filter_out_nm = real(next());
    let electronics_nm = real(next());
    let next_sample = next();
    let held_nm = real(next());
    let noise_state = next();
    let has_spare = next() != 0;
    let spare = real(next());
    TorqueSensorState {
        times_s: started.then_some((t0, t)),
        filter_in_nm,
        filter_out_nm,
        electronics_nm,
        next_sample,
        held_nm,
        noise: (noise_state, has_spare.then_some(spare)),
    }
}

/// Sentinel for "no gear" in the words.
const NONE: u64 = u64::MAX;

fn phase_word(phase: Phase) -> u64 {
    u64::from(phase.number().unsigned_abs())
}

fn phase_of(word: u64) -> Result<Phase, PlantError> {
    Ok(match word {
        0 => Phase::Steady,
        1 => Phase::Fill,
        2 => Phase::Torque,
        3 => Phase::Inertia,
        4 => Phase::Completion,
        _ => return Err(bad("shift phase", word)),
    })
}

fn bad(what: &'static str, word: u64) -> PlantError {
    PlantError::Parameter {
        name: "FMU state",
        expected: what,
        actual: format!("word {word:#x}"),
    }
}

fn gear_word(gear: Option<usize>) -> u64 {
    gear.map_or(NONE, |g| g as u64)
}

fn gear_of(word: u64) -> Result<Option<usize>, PlantError> {
    match word {
        NONE => Ok(None),
        0..=7 => Ok(Some(word as usize)),
        _ => Err(bad("a gear index 0..=7", word)),
    }
}

impl Driveline {
    /// Every field that evolves in time, as [`WORDS`] words.
    pub fn save(&self) -> Vec<u64> {
        let mut w: Vec<u64> = Vec::with_capacity(WORDS);
        w.push(self.time_s.to_bits());
        w.extend(self.x.iter().map(|v| v.to_bits()));
        w.push(u64::from(self.lockup_locked));
        w.push(gear_word(self.locked_gear));
        w.push(self.lockup_capacity_nm.to_bits());
        w.push(self.lockup_slip_sign.to_bits());
        w.extend(self.path_slip_signs.iter().map(|v| v.to_bits()));
        let s = &self.shift;
        w.push(s.engaged as u64);
        w.push(gear_word(s.target));
        w.push(phase_word(s.phase));
        for v in [
            s.phase_start_s,
            s.input_torque_nm,
            s.sync_torque_nm,
            s.completion_from_nm,
        ] {
            w.push(v.to_bits());
        }
        w.push(self.intervention_nm.to_bits());
        w.push(self.line_pressure_pa.to_bits());
        let i = &self.inputs;
        w.push(i.true_crankshaft_torque_nm.to_bits());
        w.push(u64::from(i.gear_request as u32));
        w.push(u64::from(i.lockup_command));
        w.push(i.brake_torque_nm.to_bits());
        for sensor in &self.sensors {
            push_sensor(&mut w, &sensor.snapshot());
        }
        w.push(u64::from(self.ignored.gear_out_of_range));
        self.bus.save(&mut w);
        w
    }

    /// Restores what [`Driveline::save`] wrote (onto a plant built with the same parameters).
    pub fn load(&mut self, words: &[u64]) -> Result<(), PlantError> {
        if words.len() < WORDS {
            return Err(PlantError::Parameter {
                name: "FMU state",
                expected: "the Driveline's state words",
                actual: format!("{} words, expected at least {WORDS}", words.len()),
            });
        }
        let mut it = words.iter().copied();
        let mut next = || it.next().unwrap_or(0);
        let real = |w: u64| f64::from_bits(w);
        let time_s = real(next());
        let mut x = self.x;
        for v in x.iter_mut() {
            *v = real(next());
        }
        let lockup_locked = next() != 0;
        let locked_gear = gear_of(next())?;
        let lockup_capacity_nm = real(next());
        let lockup_slip_sign = real(next());
        let mut path_slip_signs = [0.0; 8];
        for v in path_slip_signs.iter_mut() {
            *v = real(next());
        }
        let engaged = gear_of(next())?.ok_or(bad("an engaged gear", NONE))?;
        let target = gear_of(next())?;
        let phase = phase_of(next())?;
        let shift = ShiftControl {
            engaged,
            target,
            phase,
            phase_start_s: real(next()),
            input_torque_nm: real(next()),
            sync_torque_nm: real(next()),
            completion_from_nm: real(next()),
        };
        let intervention_nm = real(next());
        let line_pressure_pa = real(next());
        let inputs = DrivelineInputs {
            true_crankshaft_torque_nm: real(next()),
            gear_request: next() as u32 as i32,
            lockup_command: next() != 0,
            brake_torque_nm: real(next()),
        };
        let left = sensor_state(&mut next);
        let right = sensor_state(&mut next);
        let ignored = IgnoredCommands {
            gear_out_of_range: next() != 0,
        };
        let mut bus = self.bus.clone();
        let mut rest = words[WORDS..].iter().copied();
        bus.load(&mut || rest.next())?;
        if rest.next().is_some() {
            return Err(PlantError::Parameter {
                name: "FMU state",
                expected: "the Driveline's state words",
                actual: "words after the bus signals'".into(),
            });
        }
        self.time_s = time_s;
        self.x = x;
        self.lockup_locked = lockup_locked;
        self.locked_gear = locked_gear;
        self.lockup_capacity_nm = lockup_capacity_nm;
        self.lockup_slip_sign = lockup_slip_sign;
        self.path_slip_signs = path_slip_signs;
        self.shift = shift;
        self.intervention_nm = intervention_nm;
        self.line_pressure_pa = line_pressure_pa;
        self.inputs = inputs;
        let [l, r] = &self.sensors;
        self.sensors = [
            TorqueSensor::from_snapshot(l.params().clone(), &left)?,
            TorqueSensor::from_snapshot(r.params().clone(), &right)?,
        ];
        self.ignored = ignored;
        self.bus = bus;
        self.last = self.evaluate().1;
        Ok(())
    }
}
