//! The gearbox control: clutch-to-clutch shifts and the engine torque intervention.
//!
//! Each gear `g` has its clutch path (the clutches closed in that gear, ratio `i_g`). A shift
//! from gear `a` to gear `b` hands the torque from the off-going path `A` to the on-coming
//! path `B`. `T_est` is the gearbox input torque when the shift starts, `J_s` the inertia that
//! changes speed (turbine side, with the engine when the lock-up clutch is locked) and
//! `Δω = |i_a − i_b|·ω_o` the synchronization speed. Capacities are at the gearbox input.
//!
//! **Upshift** (`i_b < i_a`):
//! 1. fill (`shift.fillTime`): `B` fills, no torque; `A` holds;
//! 2. torque phase (`shift.torquePhaseTime`): `C_B` ramps 0 → `|T_est|` while `C_A` ramps
//!    `1.3·|T_est|` → 0. `B` slips forward (`ω_t > i_b·ω_o`), so the torque it takes leaves `A`
//!    and reaches the output at the lower ratio: the output torque sags from `i_a·T` to
//!    `i_b·T` (the torque hole of a real upshift); `A` breaks loose when it can no longer hold;
//! 3. inertia phase: the engine is asked to reduce its torque by `s·J_s·Δω/t_i`
//!    (`torqueIntervention`; `s` = `shift.interventionShare`, `t_i` = `shift.inertiaPhaseTime`)
//!    and `C_B = |T_in| + (1 − s)·J_s·Δω/t_i` with the lock-up clutch locked (the reduction
//!    then reaches the turbine directly), `|T_in| + J_s·Δω/t_i` with it open (`T_in` the
//!    gearbox input torque at the time: the turbine torque of an open converter rises as the
//!    turbine slows down) (the reduction
//!    only keeps the engine from flaring), so the turbine decelerates to `i_b·ω_o` in about
//!    `t_i` without a surge of output torque; `C_B` rises to that value over 60 ms; it ends when `B` locks (synchronous); should it not
//!    within `3·t_i`, `C_B` grows by `|T_est|` per second;
//! 4. completion (`shift.completionTime`): `C_B` ramps to `clutch.capacity`, the intervention
//!    back to 0. Then `b` is the engaged gear.
//!
//! **Downshift** (`i_b > i_a`): fill; release (`shift.torquePhaseTime`): `C_A` ramps
//! `1.3·|T_est| + 10 N·m` → 0; synchronization: `C_B` = `|T_est| + J_s·Δω/t_i` (power-off: `B`
//! slips backwards and pulls the turbine up) — with power on (`T_est > 0`) the engine flares
//! the turbine up by itself and `B` is applied from 10 % short of synchronization on; it ends
//! when `B` locks; completion as above.
//!
//! A new gear request during a shift is kept and served after the shift.

use crate::driveline::bodies::Path;
use crate::driveline::params::ShiftParams;

/// Time the on-coming clutch's pressure takes to rise from its torque-phase value to the
/// inertia phase's [s] (a step would jolt the output, whose inertia is small).
const PRESSURE_RISE_S: f64 = 0.06;

/// Phase of the gearbox control (`shiftPhase`: 0 steady, 1 fill, 2 torque phase or release,
/// 3 inertia phase or synchronization, 4 completion).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Steady,
    Fill,
    Torque,
    Inertia,
    Completion,
}

impl Phase {
    pub fn number(self) -> i32 {
        match self {
            Phase::Steady => 0,
            Phase::Fill => 1,
            Phase::Torque => 2,
            Phase::Inertia => 3,
            Phase::Completion => 4,
        }
    }
}

/// The gearbox control's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftControl {
    /// The engaged gear's index (gear 1 = 0); during a shift the off-going gear.
    pub engaged: usize,
    /// The on-coming gear's index during a shift.
    pub target: Option<usize>,
    pub phase: Phase,
    /// When the phase began [s].
    pub phase_start_s: f64,
    /// `T_est` [N·m].
    pub input_torque_nm: f64,
    /// `J_s·Δω/t_i` [N·m], set when the inertia phase begins.
    pub sync_torque_nm: f64,
    /// `C_B` when the completion began [N·m].
    pub completion_from_nm: f64,
}

/// What the gearbox control knows at the start of a sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Situation {
    /// `clutch.capacity` [N·m].
    pub holding_nm: f64,
    pub ratios: [f64; 8],
    pub t_s: f64,
    /// `J_s` [kg·m²]: the turbine side, with the engine when the lock-up clutch is locked.
    pub sync_inertia_kgm2: f64,
    pub output_speed_rad_s: f64,
    /// The on-coming path's slip `ω_t − i_b·ω_o` [rad/s].
    pub on_coming_slip_rad_s: f64,
    /// The lock-up clutch is locked (an engine torque reduction reaches the turbine).
    pub engine_coupled: bool,
    /// The gearbox input torque now [N·m].
    pub input_torque_now_nm: f64,
}

/// What the control applies over the next sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Slot 0: the engaged (off-going) path; slot 1: the on-coming path. Slip signs are filled
    /// in by the caller.
    pub paths: [Option<Path>; 2],
    pub intervention_nm: f64,
}

impl ShiftControl {
    pub fn new(engaged: usize) -> Self {
        Self {
            engaged,
            target: None,
            phase: Phase::Steady,
            phase_start_s: 0.0,
            input_torque_nm: 0.0,
            sync_torque_nm: 0.0,
            completion_from_nm: 0.0,
        }
    }

    /// Starts a shift to `target` at `t_s` when steady and the target differs.
    pub fn request(&mut self, target: usize, t_s: f64, input_torque_nm: f64) {
        if self.phase == Phase::Steady && target != self.engaged {
            self.target = Some(target);
            self.phase = Phase::Fill;
            self.phase_start_s = t_s;
            self.input_torque_nm = input_torque_nm;
        }
    }

    fn is_upshift(&self, ratios: &[f64; 8]) -> bool {
        self.target
            .is_some_and(|b| ratios[b] < ratios[self.engaged])
    }

    /// Advances the phases that end by time (fill, torque phase, completion) and returns the
    /// capacities for the sub-step that starts now (`now`: the driveline's state as the
    /// control sees it).
    pub fn command(&mut self, p: &ShiftParams, now: &Situation) -> Command {
        let Situation {
            holding_nm,
            ratios,
            t_s,
            sync_inertia_kgm2,
            output_speed_rad_s,
            on_coming_slip_rad_s,
            engine_coupled,
            input_torque_now_nm,
        } = *now;
        let ratios = &ratios;
        let elapsed = t_s - self.phase_start_s;
        let path = |gear_index: usize, capacity_nm: f64| {
            Some(Path {
                gear_index,
                capacity_nm: capacity_nm.max(0.0),
                slip_sign: 1.0,
            })
        };
        let Some(target) = self.target else {
            return Command {
                paths: [path(self.engaged, holding_nm), None],
                intervention_nm: 0.0,
            };
        };
        let up = self.is_upshift(ratios);
        let t_est = self.input_torque_nm.abs();
        match self.phase {
            Phase::Fill if elapsed >= p.fill_time_s => self.enter(Phase::Torque, t_s),
            Phase::Torque if elapsed >= p.torque_phase_time_s => {
                let delta =
                    (ratios[self.engaged] - ratios[target]).abs() * output_speed_rad_s.abs();
                self.sync_torque_nm = sync_inertia_kgm2 * delta / p.inertia_phase_time_s;
                self.enter(Phase::Inertia, t_s);
            }
            Phase::Completion if elapsed >= p.completion_time_s => {
                self.engaged = target;
                self.target = None;
                self.phase = Phase::Steady;
                return Command {
                    paths: [path(self.engaged, holding_nm), None],
                    intervention_nm: 0.0,
                };
            }
            _ => {}
        }
        let elapsed = t_s - self.phase_start_s;
        let share = if up { p.intervention_share } else { 0.0 };
        let (off, on, intervention) = match self.phase {
            Phase::Steady | Phase::Fill => (holding_nm, 0.0, 0.0),
            Phase::Torque => {
                let u = (elapsed / p.torque_phase_time_s).clamp(0.0, 1.0);
                if up {
                    (1.3 * t_est * (1.0 - u), t_est * u, 0.0)
                } else {
                    ((1.3 * t_est + 10.0) * (1.0 - u), 0.0, 0.0)
                }
            }
            Phase::Inertia => {
                let overdue = (elapsed - 3.0 * p.inertia_phase_time_s).max(0.0);
                // The intervention reaches the turbine only through a locked lock-up clutch.
                let clutch_share = if engine_coupled { 1.0 - share } else { 1.0 };
                // The input torque now (the converter's turbine torque rises as the turbine
                // slows down), not the one at the start, so the deceleration stays as aimed.
                let carried = input_torque_now_nm.abs();
                let aimed = carried + clutch_share * self.sync_torque_nm;
                let rise = (elapsed / PRESSURE_RISE_S).min(1.0);
                let mut on = t_est + (aimed - t_est) * rise + t_est.max(20.0) * overdue;
                let delta =
                    (ratios[self.engaged] - ratios[target]).abs() * output_speed_rad_s.abs();
                // Power-on downshift: the engine flares the turbine up (the slip of the
                // on-coming path rises from −Δω); its clutch is applied from 10 % short of
                // synchronization on, and at once should the turbine overshoot within a step.
                if !up && self.input_torque_nm > 0.0 && on_coming_slip_rad_s < -0.1 * delta {
                    on = 0.0;
                }
                (0.0, on, share * self.sync_torque_nm)
            }
            Phase::Completion => {
                let u = (elapsed / p.completion_time_s).clamp(0.0, 1.0);
                let on = self.completion_from_nm + (holding_nm - self.completion_from_nm) * u;
                (0.0, on, share * self.sync_torque_nm * (1.0 - u))
            }
        };
        Command {
            paths: [path(self.engaged, off), path(target, on)],
            intervention_nm: intervention,
        }
    }

    fn enter(&mut self, phase: Phase, t_s: f64) {
        self.phase = phase;
        self.phase_start_s = t_s;
    }

    /// The on-coming path locked at `t_s` (synchronous) with capacity `capacity_nm`.
    pub fn on_coming_locked(&mut self, t_s: f64, capacity_nm: f64) {
        if self.phase == Phase::Inertia || self.phase == Phase::Torque {
            self.completion_from_nm = capacity_nm;
            self.enter(Phase::Completion, t_s);
        }
    }
}
