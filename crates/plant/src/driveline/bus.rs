//! The driveline's signals as a logger on the car's CAN bus records them: the `can…` outputs.
//!
//! The engine, turbine and gearbox output speeds come from toothed-wheel sensors (60 teeth on
//! the crank, 48 on the turbine and the output; period measurement with a 1 µs capture timer,
//! [`crate::measurement::ToothedWheel`]) whose readings the control units send on the bus; the
//! engaged gear, the lock-up state and the oil temperature are sent as they are. Every signal
//! is a [`crate::measurement::CanSignal`]: sampled at `can.cycle` (10 ms; the oil temperature
//! every 100 ms) with a uniform frame jitter of ±`can.jitter`, quantized (speeds to
//! `can.speedResolution`, 0.25 rpm; the oil temperature to 1 K), held, visible after
//! `can.delay` (20 ms). The jitter streams are the measurement channels 2–7 of `seed`
//! (engine, turbine, output speed, gear, lock-up, oil temperature). The physical outputs
//! (`engineSpeed`, …) stay exact: the plant's couplings use them.

use crate::PlantError;
use crate::driveline::bodies::{StateVector, ix};
use crate::measurement::can::CanChannel;
use crate::measurement::{
    CanParams, CanState, CanValue, ToothedWheel, ToothedWheelParams, ToothedWheelState,
    channel_seed,
};

/// Parameters of the bus signals (`can.*`, `speedSensor.*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusParams {
    /// `can.cycle` \[s\]: the frame cycle of every signal but the oil temperature.
    pub cycle_s: f64,
    /// `can.jitter` \[s\]: half-width of the uniform frame jitter.
    pub jitter_s: f64,
    /// `can.delay` \[s\]: transport delay.
    pub delay_s: f64,
    /// `can.speedResolution` [rad/s].
    pub speed_resolution_rad_s: f64,
    /// `speedSensor.timerResolution` \[s\]: the capture timer of the toothed-wheel sensors.
    pub timer_resolution_s: f64,
}

impl Default for BusParams {
    fn default() -> Self {
        let speed = CanParams::speed();
        Self {
            cycle_s: speed.cycle_s,
            jitter_s: speed.jitter_s,
            delay_s: speed.delay_s,
            speed_resolution_rad_s: speed.resolution,
            timer_resolution_s: ToothedWheelParams::default().timer_resolution_s,
        }
    }
}

impl BusParams {
    fn can(&self, resolution: f64) -> CanParams {
        CanParams {
            cycle_s: self.cycle_s,
            jitter_s: self.jitter_s,
            resolution,
            delay_s: self.delay_s,
        }
    }

    fn temperature(&self) -> CanParams {
        CanParams {
            jitter_s: self.jitter_s,
            delay_s: self.delay_s,
            ..CanParams::temperature()
        }
    }

    fn wheel(&self, teeth: u32) -> ToothedWheelParams {
        ToothedWheelParams {
            teeth,
            timer_resolution_s: self.timer_resolution_s,
            ..ToothedWheelParams::default()
        }
    }
}

/// Teeth of the crank, turbine and output wheels.
const TEETH: [u32; 3] = [60, 48, 48];
/// State indices of the three shafts' speeds and angles.
const SHAFTS: [(usize, usize); 3] = [
    (ix::ENGINE_SPEED, ix::ENGINE_ANGLE),
    (ix::TURBINE_SPEED, ix::TURBINE_ANGLE),
    (ix::OUTPUT_SPEED, ix::OUTPUT_ANGLE),
];

/// The bus signals and the speed sensors behind them.
#[derive(Debug, Clone, PartialEq)]
pub struct Bus {
    params: BusParams,
    wheels: [ToothedWheel; 3],
    speeds: [CanChannel<f64>; 3],
    gear: CanChannel<i32>,
    lockup: CanChannel<bool>,
    oil: CanChannel<f64>,
}

/// What the bus shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BusValues {
    /// `canEngineSpeed`, `canTurbineSpeed`, `canGearboxOutputSpeed` [rad/s].
    pub speeds_rad_s: [f64; 3],
    pub gear: i32,
    pub lockup_closed: bool,
    /// `canOilTemperature` \[K\].
    pub oil_temperature_k: f64,
}

impl Bus {
    /// The sensors at the state `x` at `t_s` (every speed sensor at steady state), seeded
    /// from `seed`.
    pub fn new(
        params: BusParams,
        seed: u64,
        t_s: f64,
        x: &StateVector,
    ) -> Result<Self, PlantError> {
        let wheel = |k: usize| {
            let (speed, angle) = SHAFTS[k];
            ToothedWheel::new(params.wheel(TEETH[k]), t_s, x[angle], x[speed])
        };
        let speed = |k: u32| {
            CanChannel::new(
                params.can(params.speed_resolution_rad_s),
                channel_seed(seed, 2 + k),
            )
        };
        Ok(Self {
            params,
            wheels: [wheel(0)?, wheel(1)?, wheel(2)?],
            speeds: [speed(0)?, speed(1)?, speed(2)?],
            gear: CanChannel::new(params.can(0.0), channel_seed(seed, 5))?,
            lockup: CanChannel::new(params.can(0.0), channel_seed(seed, 6))?,
            oil: CanChannel::new(params.temperature(), channel_seed(seed, 7))?,
        })
    }

    /// The physical values at `t_s`.
    pub fn update(
        &mut self,
        t_s: f64,
        x: &StateVector,
        gear: i32,
        lockup_closed: bool,
    ) -> Result<(), PlantError> {
        for k in 0..3 {
            self.wheels[k].update(t_s, x[SHAFTS[k].1])?;
            self.speeds[k].update(t_s, self.wheels[k].value())?;
        }
        self.gear.update(t_s, gear)?;
        self.lockup.update(t_s, lockup_closed)?;
        self.oil.update(t_s, x[ix::OIL_TEMPERATURE])
    }

    pub fn values(&self) -> BusValues {
        BusValues {
            speeds_rad_s: [
                self.speeds[0].value(),
                self.speeds[1].value(),
                self.speeds[2].value(),
            ],
            gear: self.gear.try_value().unwrap_or(0),
            lockup_closed: self.lockup.try_value().unwrap_or(false),
            oil_temperature_k: self.oil.value(),
        }
    }

    /// Appends every evolving value as words (the queues of frames in flight with their
    /// lengths).
    pub fn save(&self, w: &mut Vec<u64>) {
        for wheel in &self.wheels {
            let s = wheel.snapshot();
            w.extend([s.time_s, s.angle_rad].map(f64::to_bits));
            for edge in [s.last_edge_s, s.previous_edge_s] {
                w.push(u64::from(edge.is_some()));
                w.push(edge.unwrap_or(0.0).to_bits());
            }
            w.extend([s.measured_rad_s, s.reading_rad_s].map(f64::to_bits));
        }
        for speed in &self.speeds {
            save_can(w, &speed.snapshot(), |v| v.to_bits());
        }
        save_can(w, &self.gear.snapshot(), |v| u64::from(v as u32));
        save_can(w, &self.lockup.snapshot(), u64::from);
        save_can(w, &self.oil.snapshot(), |v| v.to_bits());
    }

    /// Restores what [`Bus::save`] wrote, reading from `next`.
    pub fn load(&mut self, next: &mut impl FnMut() -> Option<u64>) -> Result<(), PlantError> {
        let p = self.params;
        let mut wheels = self.wheels.clone();
        for (k, wheel) in wheels.iter_mut().enumerate() {
            let mut word = || next().ok_or_else(truncated);
            let real = |w: u64| f64::from_bits(w);
            let time_s = real(word()?);
            let angle_rad = real(word()?);
            let mut edges = [None, None];
            for edge in &mut edges {
                let present = word()? != 0;
                let value = real(word()?);
                *edge = present.then_some(value);
            }
            let state = ToothedWheelState {
                time_s,
                angle_rad,
                last_edge_s: edges[0],
                previous_edge_s: edges[1],
                measured_rad_s: real(word()?),
                reading_rad_s: real(word()?),
            };
            *wheel = ToothedWheel::from_snapshot(p.wheel(TEETH[k]), &state)?;
        }
        let mut speeds = self.speeds.clone();
        for speed in &mut speeds {
            let state = load_can(next, f64::from_bits)?;
            *speed = CanChannel::from_snapshot(p.can(p.speed_resolution_rad_s), &state)?;
        }
        let gear = load_can(next, |w| w as u32 as i32)?;
        let lockup = load_can(next, |w| w != 0)?;
        let oil = load_can(next, f64::from_bits)?;
        self.wheels = wheels;
        self.speeds = speeds;
        self.gear = CanChannel::from_snapshot(p.can(0.0), &gear)?;
        self.lockup = CanChannel::from_snapshot(p.can(0.0), &lockup)?;
        self.oil = CanChannel::from_snapshot(p.temperature(), &oil)?;
        Ok(())
    }
}

fn truncated() -> PlantError {
    PlantError::Parameter {
        name: "FMU state",
        expected: "the bus signals' words",
        actual: "fewer words".into(),
    }
}

fn save_can<T: CanValue>(w: &mut Vec<u64>, s: &CanState<T>, word: impl Fn(T) -> u64) {
    match s.last_update {
        Some((t0, t, x)) => w.extend([1, t0.to_bits(), t.to_bits(), word(x)]),
        None => w.extend([0, 0, 0, 0]),
    }
    match s.held {
        Some(x) => w.extend([1, word(x)]),
        None => w.extend([0, 0]),
    }
    w.push(s.next_frame);
    w.push(s.next_jitter_s.to_bits());
    w.push(s.noise.0);
    w.push(u64::from(s.noise.1.is_some()));
    w.push(s.noise.1.unwrap_or(0.0).to_bits());
    w.push(s.in_flight.len() as u64);
    for &(t, x) in &s.in_flight {
        w.push(t.to_bits());
        w.push(word(x));
    }
}

/// Frames in flight a saved state may hold (a 10 ms cycle and a 1 s delay need 100).
const MAX_IN_FLIGHT: u64 = 100_000;

fn load_can<T: CanValue>(
    next: &mut impl FnMut() -> Option<u64>,
    value: impl Fn(u64) -> T,
) -> Result<CanState<T>, PlantError> {
    let mut word = || next().ok_or_else(truncated);
    let real = f64::from_bits;
    let has_update = word()? != 0;
    let (t0, t, x) = (real(word()?), real(word()?), value(word()?));
    let has_held = word()? != 0;
    let held = value(word()?);
    let next_frame = word()?;
    let next_jitter_s = real(word()?);
    let noise_state = word()?;
    let has_spare = word()? != 0;
    let spare = real(word()?);
    let count = word()?;
    if count > MAX_IN_FLIGHT {
        return Err(PlantError::Parameter {
            name: "FMU state",
            expected: "at most 100000 CAN frames in flight",
            actual: format!("{count}"),
        });
    }
    let mut in_flight = Vec::with_capacity(count as usize);
    for _ in 0..count {
        let t = real(word()?);
        in_flight.push((t, value(word()?)));
    }
    Ok(CanState {
        last_update: has_update.then_some((t0, t, x)),
        held: has_held.then_some(held),
        next_frame,
        next_jitter_s,
        noise: (noise_state, has_spare.then_some(spare)),
        in_flight,
    })
}
