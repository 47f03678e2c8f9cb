//! The driveline's bodies and the torques between them: one evaluation of the equations of
//! motion for a given state, mode (which clutches are locked) and held control inputs.
//!
//! # Bodies
//!
//! | body | speed | inertia |
//! |---|---|---|
//! | engine, flexplate, converter pump (impeller and housing) | `ω_e` | `J_E` |
//! | converter turbine, gearbox input shaft and input-side gear sets | `ω_t` | `J_T` |
//! | gearbox output, final drive, differential | `ω_o` | `J_O` |
//! | wheels and vehicle | `ω_w` | `J_V = m·r² + 2·J_wheel` |
//!
//! The half-shafts (both together, stiffness `k`, damping `c`, twist `φ`) join the differential
//! to the wheels: `τ_s = k·φ + c·(ω_o/i_fd − ω_w)`, `dφ/dt = ω_o/i_fd − ω_w`.
//!
//! # Equations (positive torque drives the car)
//!
//! - engine: `J_E·α_e = τ_c − τ_acc − τ_pump − τ_p(ω_e, ω_t) − τ_lu`;
//! - turbine: `J_T·α_t = τ_t(ω_e, ω_t) + τ_lu − L_spin − Σ_X T_X`;
//! - output: `J_O·α_o = Σ_X i_X·(T_X − L_X) − τ_fd`, `τ_fd = τ_s/i_fd + L_fd` the final drive's
//!   input torque;
//! - wheels: `J_V·α_w = τ_s − r·F(v) − τ_b·tanh(ω_w/0.05 rad/s)`.
//!
//! `τ_p`, `τ_t` are the converter's hydraulic pump and turbine torques, `τ_pump` the oil pump's
//! drive torque, `τ_lu` the lock-up clutch torque, `T_X` the torque a gearbox clutch path `X`
//! (the clutch pattern of gear `X`, ratio `i_X`) carries at the gearbox input, `L_X` its mesh
//! loss, `L_spin` the load-independent drag (bearings, churning, open clutches), `L_fd` the final
//! drive's loss, `F` the road load, `τ_b` the brake. Every loss is multiplied by a smooth sign of
//! the speed it acts at (`tanh(ω/1 rad/s)`), so its power `L·ω·tanh(ω)` is never negative.
//!
//! A *slipping* clutch carries its capacity with the sign of its slip at the start of the
//! sub-step (Coulomb friction, the sign held over the sub-step). A *locked* clutch joins two
//! bodies (`ω_e = ω_t` for the lock-up clutch, `ω_t = i_X·ω_o` for a gear path) and carries the
//! torque that keeps them together, solved here: with the lock-up clutch locked the engine and
//! turbine bodies add up; with path `X` locked
//! `α_t = (F_O + i_X·(F_up − L_X))/(J_O/i_X + i_X·J_up)`, `T_X = F_up − J_up·α_t`, where
//! `F_up`, `J_up` are the net torque and inertia upstream of the path and `F_O` the other
//! torques on the output. The mesh loss depends on `T_X`; a fixed-point iteration on `L_X`
//! converges because `|∂L_X/∂T_X|` is a few per cent.

use crate::converter::ConverterParams;
use crate::losses::{FinalDriveParams, GearboxLossParams, OilPumpParams};
use crate::math::tanh;

/// Index of each entry of the state vector.
pub mod ix {
    pub const ENGINE_SPEED: usize = 0;
    pub const TURBINE_SPEED: usize = 1;
    pub const OUTPUT_SPEED: usize = 2;
    pub const TWIST: usize = 3;
    pub const WHEEL_SPEED: usize = 4;
    pub const OIL_TEMPERATURE: usize = 5;
    pub const ENGINE_ANGLE: usize = 6;
    pub const TURBINE_ANGLE: usize = 7;
    pub const OUTPUT_ANGLE: usize = 8;
    pub const WHEEL_ANGLE: usize = 9;
    /// First of the energy integrals, in the order of [`super::Energy`]'s fields.
    pub const ENERGY: usize = 10;
    pub const LEN: usize = ENERGY + super::ENERGY_TERMS;
}

/// Number of energy integrals carried in the state vector.
pub const ENERGY_TERMS: usize = 12;

/// The state vector: speeds [rad/s], twist [rad], oil temperature [K], angles [rad], energies [J].
pub type StateVector = [f64; ix::LEN];

/// Energies [J] integrated since the start (each the integral of a power, see [`Internals`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Energy {
    /// Work of the crankshaft torque `∫τ_c·ω_e dt`.
    pub engine_j: f64,
    /// Work of the accessory load `∫τ_acc·ω_e dt`.
    pub accessory_j: f64,
    /// Work against the road load (rolling, grade, air) `∫r·F·ω_w dt`.
    pub road_j: f64,
    /// Brake dissipation.
    pub brake_j: f64,
    /// Converter hydraulic loss `∫(τ_p·ω_e − τ_t·ω_t) dt`.
    pub converter_j: f64,
    /// Lock-up clutch slip loss (and its engagement).
    pub lockup_j: f64,
    /// Shift clutches' slip loss (and their engagements).
    pub clutches_j: f64,
    /// Load-independent gearbox drag.
    pub spin_j: f64,
    /// Mesh losses.
    pub mesh_j: f64,
    /// Oil pump.
    pub pump_j: f64,
    /// Final drive.
    pub final_drive_j: f64,
    /// Half-shaft damping.
    pub shaft_damping_j: f64,
}

impl Energy {
    pub(crate) fn from_state(x: &StateVector) -> Self {
        let e = &x[ix::ENERGY..];
        Self {
            engine_j: e[0],
            accessory_j: e[1],
            road_j: e[2],
            brake_j: e[3],
            converter_j: e[4],
            lockup_j: e[5],
            clutches_j: e[6],
            spin_j: e[7],
            mesh_j: e[8],
            pump_j: e[9],
            final_drive_j: e[10],
            shaft_damping_j: e[11],
        }
    }

    /// Everything dissipated or delivered to the road: what the engine's work went into, less
    /// the change of stored energy.
    pub fn spent_j(&self) -> f64 {
        self.accessory_j
            + self.road_j
            + self.brake_j
            + self.converter_j
            + self.lockup_j
            + self.clutches_j
            + self.spin_j
            + self.mesh_j
            + self.pump_j
            + self.final_drive_j
            + self.shaft_damping_j
    }
}

/// Lumped inertias and stiffnesses (already scaled by `truth.inertiaScale`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bodies {
    pub engine_kgm2: f64,
    pub turbine_kgm2: f64,
    pub output_kgm2: f64,
    pub road_kgm2: f64,
    pub gear_ratios: [f64; 8],
    pub final_drive_ratio: f64,
    pub shaft_stiffness_nm_per_rad: f64,
    pub shaft_damping_nms_per_rad: f64,
    pub tyre_radius_m: f64,
    pub oil_heat_capacity_j_per_k: f64,
    pub oil_heat_conductance_w_per_k: f64,
    pub ambient_temperature_k: f64,
}

/// The road load `F(v)` [N]: rolling (smoothed through standstill), grade, air.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoadLoad {
    pub weight_n: f64,
    pub rolling_cos: f64,
    pub grade_sin: f64,
    pub half_rho_cda_kg_m: f64,
}

impl RoadLoad {
    pub fn force_n(&self, speed_m_s: f64) -> f64 {
        self.weight_n * (self.rolling_cos * tanh(speed_m_s / 0.01) + self.grade_sin)
            + self.half_rho_cda_kg_m * speed_m_s * speed_m_s.abs()
    }
}

/// The loss laws of the car, each with its `truth.*Scale` factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Losses {
    pub gearbox: GearboxLossParams,
    /// Scale of the load-independent gearbox drag.
    pub spin_scale: f64,
    /// Scale of the mesh losses.
    pub mesh_scale: f64,
    pub final_drive: FinalDriveParams,
    pub final_drive_scale: f64,
    pub pump: OilPumpParams,
    pub pump_scale: f64,
    pub converter: ConverterParams,
}

/// A gearbox clutch path that is applied (capacity > 0) or locked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Path {
    /// Gear index 0..8 (gear 1 = 0).
    pub gear_index: usize,
    /// Torque capacity at the gearbox input [N·m] (≥ 0).
    pub capacity_nm: f64,
    /// Sign of the slip `ω_t − i_X·ω_o` held over the sub-step (±1; any when locked).
    pub slip_sign: f64,
}

/// Which clutches are locked (their bodies move together).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Mode {
    pub lockup_locked: bool,
    /// Index into [`Drive::paths`] of the locked gear path.
    pub locked_path: Option<usize>,
}

/// The inputs held over a sub-step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub crankshaft_torque_nm: f64,
    pub accessory_torque_nm: f64,
    pub brake_torque_nm: f64,
    pub lockup_capacity_nm: f64,
    /// Sign of the lock-up slip `ω_e − ω_t` held over the sub-step.
    pub lockup_slip_sign: f64,
    /// At most two paths: the engaged gear's and, during a shift, the other gear's.
    pub paths: [Option<Path>; 2],
    /// Gear whose spin loss applies (the engaged one).
    pub spin_gear_index: usize,
    pub line_pressure_pa: f64,
}

/// Torques and powers at one evaluation (positive drives the car; losses ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Internals {
    pub engine_acceleration_rad_s2: f64,
    pub turbine_acceleration_rad_s2: f64,
    pub output_acceleration_rad_s2: f64,
    pub wheel_acceleration_rad_s2: f64,
    pub pump_drive_torque_nm: f64,
    pub converter_pump_torque_nm: f64,
    pub converter_turbine_torque_nm: f64,
    pub lockup_torque_nm: f64,
    /// Torque of each applied path at the gearbox input.
    pub path_torque_nm: [f64; 2],
    /// Mesh loss of each path (input-referred).
    pub path_mesh_loss_nm: [f64; 2],
    pub spin_loss_nm: f64,
    /// `τ_t + τ_lu`: what the converter assembly delivers to the gearbox input shaft.
    pub gearbox_input_torque_nm: f64,
    /// `Σ i_X·(T_X − L_X)`: the torque at the gearbox output shaft.
    pub gearbox_output_torque_nm: f64,
    pub final_drive_loss_nm: f64,
    pub wheel_torque_nm: f64,
    pub road_force_n: f64,
    pub brake_torque_nm: f64,
}

/// Smooth sign of a speed: `tanh(ω/1 rad/s)` (exactly ±1 beyond 20 rad/s).
pub fn smooth_sign(speed_rad_s: f64) -> f64 {
    if speed_rad_s.abs() >= 20.0 {
        1.0f64.copysign(speed_rad_s)
    } else {
        tanh(speed_rad_s)
    }
}

/// Iterations of the mesh-loss fixed point of a locked path.
const MESH_ITERATIONS: usize = 40;
const MESH_TOLERANCE_NM: f64 = 1e-12;

/// The evaluation context: parameters that do not change during a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    pub bodies: Bodies,
    pub road: RoadLoad,
    pub losses: Losses,
}

impl Model {
    /// The derivative of the state and the internal torques.
    pub fn derivative(
        &self,
        x: &StateVector,
        mode: Mode,
        drive: &Drive,
    ) -> (StateVector, Internals) {
        let b = &self.bodies;
        let (w_e, w_t, w_o, w_w) = (
            x[ix::ENGINE_SPEED],
            x[ix::TURBINE_SPEED],
            x[ix::OUTPUT_SPEED],
            x[ix::WHEEL_SPEED],
        );
        let theta = x[ix::OIL_TEMPERATURE];
        let l = &self.losses;
        let mut n = Internals::default();
        let relative_shaft_speed = w_o / b.final_drive_ratio - w_w;
        n.wheel_torque_nm = b.shaft_stiffness_nm_per_rad * x[ix::TWIST]
            + b.shaft_damping_nms_per_rad * relative_shaft_speed;
        n.final_drive_loss_nm = l.final_drive_scale
            * l.final_drive.loss_nm(n.wheel_torque_nm, w_o, theta)
            * smooth_sign(w_o);
        let fd_input = n.wheel_torque_nm / b.final_drive_ratio + n.final_drive_loss_nm;
        n.pump_drive_torque_nm =
            l.pump_scale * l.pump.torque_nm(w_e, drive.line_pressure_pa, theta) * smooth_sign(w_e);
        let (tau_p, tau_t) = l.converter.torques_nm(w_e, w_t);
        n.converter_pump_torque_nm = tau_p;
        n.converter_turbine_torque_nm = tau_t;
        n.spin_loss_nm = l.spin_scale
            * l.gearbox
                .spin_loss_nm(drive.spin_gear_index + 1, w_t, theta)
            * smooth_sign(w_t);

        // Torques on each body without those of locked clutches.
        let mut f_e =
            drive.crankshaft_torque_nm - drive.accessory_torque_nm - n.pump_drive_torque_nm - tau_p;
        let mut f_t = tau_t - n.spin_loss_nm;
        let mut f_o = -fd_input;
        if !mode.lockup_locked {
            n.lockup_torque_nm = drive.lockup_capacity_nm * drive.lockup_slip_sign;
            f_e -= n.lockup_torque_nm;
            f_t += n.lockup_torque_nm;
        }
        for (k, path) in drive.paths.iter().enumerate() {
            let Some(path) = path else { continue };
            if mode.locked_path == Some(k) {
                continue;
            }
            let torque = path.capacity_nm * path.slip_sign;
            let ratio = b.gear_ratios[path.gear_index];
            let mesh = self.mesh_loss(path.gear_index, torque, w_o * ratio, theta);
            n.path_torque_nm[k] = torque;
            n.path_mesh_loss_nm[k] = mesh;
            f_t -= torque;
            f_o += ratio * (torque - mesh);
        }

        let (a_e, a_t, a_o) = match mode
            .locked_path
            .and_then(|k| drive.paths[k].map(|p| (k, p)))
        {
            Some((k, path)) => {
                let ratio = b.gear_ratios[path.gear_index];
                let (j_up, f_up) = if mode.lockup_locked {
                    (b.engine_kgm2 + b.turbine_kgm2, f_e + f_t)
                } else {
                    (b.turbine_kgm2, f_t)
                };
                let solve = |mesh: f64| {
                    let a_t =
                        (f_o + ratio * (f_up - mesh)) / (b.output_kgm2 / ratio + ratio * j_up);
                    (a_t, f_up - j_up * a_t)
                };
                let mut mesh = 0.0;
                for _ in 0..MESH_ITERATIONS {
                    let next = self.mesh_loss(path.gear_index, solve(mesh).1, w_o * ratio, theta);
                    let done = (next - mesh).abs() <= MESH_TOLERANCE_NM;
                    mesh = next;
                    if done {
                        break;
                    }
                }
                let (a_t, torque) = solve(mesh);
                n.path_torque_nm[k] = torque;
                n.path_mesh_loss_nm[k] = mesh;
                let a_e = if mode.lockup_locked {
                    n.lockup_torque_nm = f_e - b.engine_kgm2 * a_t;
                    a_t
                } else {
                    f_e / b.engine_kgm2
                };
                (a_e, a_t, a_t / ratio)
            }
            None => {
                let a_o = f_o / b.output_kgm2;
                if mode.lockup_locked {
                    let a = (f_e + f_t) / (b.engine_kgm2 + b.turbine_kgm2);
                    n.lockup_torque_nm = f_e - b.engine_kgm2 * a;
                    (a, a, a_o)
                } else {
                    (f_e / b.engine_kgm2, f_t / b.turbine_kgm2, a_o)
                }
            }
        };
        n.engine_acceleration_rad_s2 = a_e;
        n.turbine_acceleration_rad_s2 = a_t;
        n.output_acceleration_rad_s2 = a_o;
        n.gearbox_input_torque_nm = tau_t + n.lockup_torque_nm;
        n.gearbox_output_torque_nm = drive
            .paths
            .iter()
            .enumerate()
            .filter_map(|(k, p)| {
                p.map(|p| {
                    b.gear_ratios[p.gear_index] * (n.path_torque_nm[k] - n.path_mesh_loss_nm[k])
                })
            })
            .sum();
        let v = w_w * b.tyre_radius_m;
        n.road_force_n = self.road.force_n(v);
        n.brake_torque_nm = drive.brake_torque_nm * tanh(w_w / 0.05);
        let a_w = (n.wheel_torque_nm - b.tyre_radius_m * n.road_force_n - n.brake_torque_nm)
            / b.road_kgm2;
        n.wheel_acceleration_rad_s2 = a_w;

        let mut dx = [0.0; ix::LEN];
        dx[ix::ENGINE_SPEED] = a_e;
        dx[ix::TURBINE_SPEED] = a_t;
        dx[ix::OUTPUT_SPEED] = a_o;
        dx[ix::TWIST] = relative_shaft_speed;
        dx[ix::WHEEL_SPEED] = a_w;
        dx[ix::ENGINE_ANGLE] = w_e;
        dx[ix::TURBINE_ANGLE] = w_t;
        dx[ix::OUTPUT_ANGLE] = w_o;
        dx[ix::WHEEL_ANGLE] = w_w;
        let powers = self.powers(x, drive, &n);
        let gearbox_heat: f64 = powers[4..11].iter().sum();
        dx[ix::OIL_TEMPERATURE] = (gearbox_heat
            - b.oil_heat_conductance_w_per_k * (theta - b.ambient_temperature_k))
            / b.oil_heat_capacity_j_per_k;
        dx[ix::ENERGY..].copy_from_slice(&powers);
        (dx, n)
    }

    /// Mesh loss of gear `index` at input torque `torque` (input-referred, ≥ 0 times the
    /// smooth sign of the path's input speed).
    fn mesh_loss(&self, index: usize, torque_nm: f64, input_speed_rad_s: f64, theta: f64) -> f64 {
        let l = &self.losses;
        l.mesh_scale
            * l.gearbox
                .mesh_loss_nm(index + 1, torque_nm, input_speed_rad_s, theta)
            * smooth_sign(input_speed_rad_s)
    }

    /// The powers [W] whose integrals are the [`Energy`] terms, in its field order.
    fn powers(&self, x: &StateVector, drive: &Drive, n: &Internals) -> [f64; ENERGY_TERMS] {
        let b = &self.bodies;
        let (w_e, w_t, w_o, w_w) = (
            x[ix::ENGINE_SPEED],
            x[ix::TURBINE_SPEED],
            x[ix::OUTPUT_SPEED],
            x[ix::WHEEL_SPEED],
        );
        let mut clutches = 0.0;
        let mut mesh = 0.0;
        for (k, path) in drive.paths.iter().enumerate() {
            let Some(path) = path else { continue };
            let ratio = b.gear_ratios[path.gear_index];
            clutches += n.path_torque_nm[k] * (w_t - ratio * w_o);
            mesh += n.path_mesh_loss_nm[k] * ratio * w_o;
        }
        let relative = w_o / b.final_drive_ratio - w_w;
        [
            drive.crankshaft_torque_nm * w_e,
            drive.accessory_torque_nm * w_e,
            b.tyre_radius_m * n.road_force_n * w_w,
            n.brake_torque_nm * w_w,
            n.converter_pump_torque_nm * w_e - n.converter_turbine_torque_nm * w_t,
            n.lockup_torque_nm * (w_e - w_t),
            clutches,
            n.spin_loss_nm * w_t,
            mesh,
            n.pump_drive_torque_nm * w_e,
            n.final_drive_loss_nm * w_o,
            b.shaft_damping_nms_per_rad * relative * relative,
        ]
    }

    /// Kinetic and elastic energy [J] stored in the state.
    pub fn stored_energy_j(&self, x: &StateVector) -> f64 {
        let b = &self.bodies;
        let sq = |v: f64| v * v;
        0.5 * (b.engine_kgm2 * sq(x[ix::ENGINE_SPEED])
            + b.turbine_kgm2 * sq(x[ix::TURBINE_SPEED])
            + b.output_kgm2 * sq(x[ix::OUTPUT_SPEED])
            + b.road_kgm2 * sq(x[ix::WHEEL_SPEED])
            + b.shaft_stiffness_nm_per_rad * sq(x[ix::TWIST]))
    }
}
