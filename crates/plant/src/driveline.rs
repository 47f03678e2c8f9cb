//! Driveline, vehicle and wheel torque sensors (lock-up closed, fixed gear).
//!
//! # Bodies and states
//!
//! With the lock-up clutch closed and a gear engaged, engine, converter, gearbox and final drive
//! turn together: one rigid *engine-side* body with speed `ω_e` (turbine speed `ω_t = ω_e`,
//! gearbox output `ω_o = ω_e/i_g`, differential `ω_d = ω_o/i_fd`). The two half-shafts (lumped
//! into one compliant shaft of stiffness `k` and damping `c`, twist `φ`) connect it to the
//! *road-side* body: both wheels and the vehicle, `J_v = m·r² + 2·J_wheel`, speed `ω_w`
//! (no tyre slip: `v = ω_w·r`). The fourth state is the oil temperature `θ`.
//! States `x = [ω_e, φ, ω_w, θ]`.
//!
//! # Torque path (engine side to road), the DVM's chain forwards
//!
//! With `α = dω_e/dt` and the inertias scaled by `truth.inertiaScale`:
//! - `τ_oil = τ_c − τ_acc − (J_e + J_conv)·α` (the oil pump's input-side torque; `τ_c` the true
//!   crankshaft torque, `τ_acc` the unmodeled accessory load, where the DVM's residual sits);
//! - `τ_in = τ_oil − s_p·L_p(gear, θ, ω_e, τ_oil)` (lock-up closed: converter factor 1, the
//!   gearbox input torque `trueGearboxInputTorque`);
//! - `τ_m = τ_in − J_gb·α` (the mesh torque), `τ_o = (τ_m − s_g·L_g(gear, θ, ω_e, τ_m))·i_g`
//!   (`trueGearboxOutputTorque`);
//! - final drive (LossyGear): the shaft torque `τ_s = k·φ + c·(ω_d − ω_w)` (`trueWheelTorque`,
//!   the sum of both half-shafts) equals `(τ_o − J_o·α/i_g)·i_fd·η` when `τ_s ≥ 0` and
//!   `(τ_o − J_o·α/i_g)·i_fd/η` when coasting.
//!
//! Given the state, `τ_s` is known, so these equations fix `α`:
//! `J_eq·α = τ_c − τ_acc − s_p·L_p − s_g·L_g − T_fd(τ_s)/i_g`, `J_eq = J_e + J_conv + J_gb + J_o/i_g²`,
//! `T_fd(τ_s) = τ_s/(i_fd·η)` driving, `τ_s·η/i_fd` coasting. The losses depend on `α` through
//! their torque arguments. At a fixed temperature and speed each loss table is piecewise linear
//! in its torque (linear in each torque cell, constant where clamped), so within one pair of
//! cells, `L_p = a_p + b_p·τ_oil` and `L_g = a_g + b_g·τ_m`, the equation is linear in `α`:
//! with `k_p = s_p·tanh(ω_e)`, `k_g = s_g·tanh(ω_e)`,
//! `P₀ = k_p·(a_p + b_p·D)`, `P₁ = k_p·b_p·J_front`, `M₀ = D − P₀`, `M₁ = J_front + J_gb − P₁`,
//! `G₀ = k_g·(a_g + b_g·M₀)`, `G₁ = k_g·b_g·M₁` (`D = τ_c − τ_acc`, `J_front = J_e + J_conv`):
//! `α = (D − P₀ − G₀ − T_fd/i_g)/(J_eq − P₁ − G₁)`.
//! It is solved exactly in the cells of a first guess (no losses); if the torques it gives lie
//! in other cells, it is solved again in those (a Newton step on the piecewise-linear
//! equation: the loss slopes are a few per cent, so one or two cell changes at most). Should
//! that not settle, a fixed-point iteration on `α` (a contraction) finishes to 1e-13 relative.
//! Losses are multiplied by `tanh(ω_e/1 rad/s)` so they vanish at standstill; at engine speeds
//! above 40 rad/s this factor is exactly 1 in f64, so the tables act unchanged.
//!
//! # Road side
//!
//! `J_v·dω_w/dt = τ_s − r·F`, `F = m·g·(c_rr·cos β·tanh(v/0.01 m/s) + sin β) + ½·ρ·C_dA·v·|v|`,
//! `β = atan(road.grade)`; `dφ/dt = ω_d − ω_w`.
//!
//! # Oil temperature
//!
//! `C·dθ/dt = P_loss − G·(θ − θ_amb)`, `P_loss` the gearbox, pump and final-drive loss power.
//!
//! # Sensors (sampled at the communication points)
//!
//! Each hub sensor carries half the shaft torque. Left: `gain_L·τ_s/2 + offset_L + σ·n_L`;
//! right, mounted inverted: `−gain_R·τ_s/2 + offset_R + σ·n_R`, `n` standard normals from
//! [`GaussianNoise`] seeded with `seed` (one draw left then right at initialization and at the
//! end of every step). The DVM recovers `τ_s` with `wheelSign.right = −1`,
//! `wheelGain.* = 1/sensor.gain*` and `wheelOffset.* = sensor.offset*`. The noise never feeds
//! back into the physics.
//!
//! # Integration
//!
//! Classic fixed-step RK4 with `n = ⌈h/h_max⌉` equal sub-steps per communication step `h`, the
//! inputs held over the step; no allocation per step. `h_max = min(solver.maxStepSize, 0.5/ω)`,
//! `ω` the faster rate of the half-shaft mode in the engaged gear (the larger of
//! `√(k·(1/J_up + 1/J_v))` and `c·(1/J_up + 1/J_v)`, `J_up = J_eq·(i_g·i_fd)²·η`): RK4 is
//! stable up to `ω·h ≈ 2.8`, and at `ω·h ≤ 0.5` its error in the mode's frequency is below
//! `(ω·h)⁴/120 ≈ 5e-4`. With the demo vehicle `0.5/ω` is 17.8 ms in 3rd gear and 7.1 ms in 8th,
//! so the default `solver.maxStepSize` of 10 ms gives one sub-step per 10 ms communication step
//! in 3rd gear; over scenario 1 that run stays within 0.03 N·m of the shaft torque and 1e-3
//! rad/s of the engine speed of one with 0.1 ms sub-steps (a test checks it against 1 ms).
//!
//! Only a closed lock-up clutch and a fixed gear are modeled: the gear and the lock-up state are
//! taken from the inputs at initialization; a later change of `gearRequest` or `lockupCommand`
//! is reported by [`Driveline::ignored_commands`] and has no effect.

use crate::noise::GaussianNoise;
use crate::table::{LossPiece, LossSlice, LossTable, SliceHint};
use crate::vehicle_data as vd;
use crate::{PlantError, check};

/// Wheel torque sensor parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    /// `sensor.noiseStdDev` [N·m].
    pub noise_std_dev_nm: f64,
    /// `sensor.gainLeft` \[1\].
    pub gain_left: f64,
    /// `sensor.gainRight` \[1\].
    pub gain_right: f64,
    /// `sensor.offsetLeft` [N·m].
    pub offset_left_nm: f64,
    /// `sensor.offsetRight` [N·m].
    pub offset_right_nm: f64,
    /// `seed`.
    pub seed: u64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            noise_std_dev_nm: 0.5,
            gain_left: 1.0,
            gain_right: 1.0,
            offset_left_nm: 0.0,
            offset_right_nm: 0.0,
            seed: 1,
        }
    }
}

/// Driveline parameters; defaults are the demo vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct DrivelineParams {
    pub gear_ratios: [f64; 8],
    pub final_drive_ratio: f64,
    pub final_drive_efficiency: f64,
    pub engine_inertia_kgm2: f64,
    pub converter_inertia_kgm2: f64,
    pub gearbox_inertia_kgm2: f64,
    pub output_inertia_kgm2: f64,
    /// Each wheel + tyre.
    pub wheel_inertia_kgm2: f64,
    /// `truth.gearboxLossScale` \[1\].
    pub gearbox_loss_scale: f64,
    /// `truth.oilPumpLossScale` \[1\].
    pub oil_pump_loss_scale: f64,
    /// `truth.inertiaScale` \[1\]: multiplies the engine, converter, gearbox and output inertias.
    pub inertia_scale: f64,
    /// `accessoryTorque` [N·m]: unmodeled load at the crankshaft (≥ 0 brakes the engine).
    pub accessory_torque_nm: f64,
    /// `halfShaft.stiffness` [N·m/rad], both shafts together.
    pub halfshaft_stiffness_nm_per_rad: f64,
    /// `halfShaft.damping` [N·m·s/rad], both shafts together.
    pub halfshaft_damping_nms_per_rad: f64,
    /// `vehicleMass` \[kg\].
    pub vehicle_mass_kg: f64,
    /// `tyreRadius` \[m\].
    pub tyre_radius_m: f64,
    /// `road.rollingCoefficient` \[1\].
    pub rolling_coefficient: f64,
    /// `road.dragArea` \[m²\].
    pub drag_area_m2: f64,
    /// `road.airDensity` [kg/m³].
    pub air_density_kg_m3: f64,
    /// `road.grade` \[1\]: rise over run (0.05 = 5 % uphill).
    pub road_grade: f64,
    /// `initialVehicleSpeed` [m/s].
    pub initial_vehicle_speed_m_s: f64,
    /// `initialOilTemperature` \[K\].
    pub initial_oil_temperature_k: f64,
    /// `oil.ambientTemperature` \[K\].
    pub ambient_temperature_k: f64,
    /// `oil.heatCapacity` [J/K].
    pub oil_heat_capacity_j_per_k: f64,
    /// `oil.heatConductance` [W/K].
    pub oil_heat_conductance_w_per_k: f64,
    pub sensor: SensorParams,
    /// `solver.maxStepSize` \[s\]: the largest RK4 sub-step.
    pub max_sub_step_s: f64,
}

impl Default for DrivelineParams {
    fn default() -> Self {
        Self {
            gear_ratios: vd::GEAR_RATIOS,
            final_drive_ratio: vd::FINAL_DRIVE_RATIO,
            final_drive_efficiency: vd::FINAL_DRIVE_EFFICIENCY,
            engine_inertia_kgm2: vd::ENGINE_INERTIA_KGM2,
            converter_inertia_kgm2: vd::CONVERTER_INERTIA_KGM2,
            gearbox_inertia_kgm2: vd::GEARBOX_INERTIA_KGM2,
            output_inertia_kgm2: vd::OUTPUT_INERTIA_KGM2,
            wheel_inertia_kgm2: vd::WHEEL_INERTIA_KGM2,
            gearbox_loss_scale: 1.0,
            oil_pump_loss_scale: 1.0,
            inertia_scale: 1.0,
            accessory_torque_nm: 0.0,
            halfshaft_stiffness_nm_per_rad: 9000.0,
            halfshaft_damping_nms_per_rad: 60.0,
            vehicle_mass_kg: vd::VEHICLE_MASS_KG,
            tyre_radius_m: vd::TYRE_RADIUS_M,
            rolling_coefficient: vd::ROLLING_COEFFICIENT,
            drag_area_m2: vd::DRAG_AREA_M2,
            air_density_kg_m3: vd::AIR_DENSITY_KG_M3,
            road_grade: 0.0,
            initial_vehicle_speed_m_s: 6.7,
            initial_oil_temperature_k: 363.15,
            ambient_temperature_k: 298.15,
            oil_heat_capacity_j_per_k: 30_000.0,
            oil_heat_conductance_w_per_k: 25.0,
            sensor: SensorParams::default(),
            max_sub_step_s: 0.01,
        }
    }
}

/// The rule a scalar parameter of [`DrivelineParams`] must follow (besides being finite).
#[derive(Debug, Clone, Copy)]
enum Rule {
    Positive,
    NonNegative,
    Finite,
    /// `0 < eta <= 1`.
    Efficiency,
    /// `-1 <= grade <= 1`.
    Grade,
    /// `0 < h <= 0.1 s`.
    SubStep,
}

impl Rule {
    /// The rule as the error message states it.
    fn text(self) -> &'static str {
        match self {
            Rule::Positive => "> 0",
            Rule::NonNegative => ">= 0",
            Rule::Finite => "a finite number",
            Rule::Efficiency => "0 < eta <= 1",
            Rule::Grade => "-1 <= grade <= 1",
            Rule::SubStep => "0 < h <= 0.1 s",
        }
    }

    /// Whether the (finite) `value` follows the rule.
    fn holds(self, value: f64) -> bool {
        let v = value;
        match self {
            Rule::Positive => v > 0.0,
            Rule::NonNegative => v >= 0.0,
            Rule::Finite => true,
            Rule::Efficiency => v > 0.0 && v <= 1.0,
            Rule::Grade => v.abs() <= 1.0,
            Rule::SubStep => v > 0.0 && v <= 0.1,
        }
    }
}

impl DrivelineParams {
    /// Checks every parameter: each gear ratio positive, then the rows of [`Self::rules`] in
    /// order. The first value that is not finite or breaks its rule is the error, naming the
    /// parameter, the rule and the value.
    pub fn validate(&self) -> Result<(), PlantError> {
        for ratio in self.gear_ratios {
            check("gearRatio", ratio, Rule::Positive.text(), |v| {
                Rule::Positive.holds(v)
            })?;
        }
        for (name, value, rule) in self.rules() {
            check(name, value, rule.text(), |v| rule.holds(v))?;
        }
        Ok(())
    }

    /// The scalar parameters as (name, value, rule), in the order they are checked.
    fn rules(&self) -> [(&'static str, f64, Rule); 30] {
        [
            ("finalDriveRatio", self.final_drive_ratio, Rule::Positive),
            (
                "finalDriveEfficiency",
                self.final_drive_efficiency,
                Rule::Efficiency,
            ),
            ("inertia.engine", self.engine_inertia_kgm2, Rule::Positive),
            (
                "inertia.converter",
                self.converter_inertia_kgm2,
                Rule::NonNegative,
            ),
            (
                "inertia.gearbox",
                self.gearbox_inertia_kgm2,
                Rule::NonNegative,
            ),
            (
                "inertia.output",
                self.output_inertia_kgm2,
                Rule::NonNegative,
            ),
            ("inertia.wheel", self.wheel_inertia_kgm2, Rule::NonNegative),
            (
                "truth.gearboxLossScale",
                self.gearbox_loss_scale,
                Rule::NonNegative,
            ),
            (
                "truth.oilPumpLossScale",
                self.oil_pump_loss_scale,
                Rule::NonNegative,
            ),
            ("truth.inertiaScale", self.inertia_scale, Rule::Positive),
            ("accessoryTorque", self.accessory_torque_nm, Rule::Finite),
            (
                "halfShaft.stiffness",
                self.halfshaft_stiffness_nm_per_rad,
                Rule::Positive,
            ),
            (
                "halfShaft.damping",
                self.halfshaft_damping_nms_per_rad,
                Rule::NonNegative,
            ),
            ("vehicleMass", self.vehicle_mass_kg, Rule::Positive),
            ("tyreRadius", self.tyre_radius_m, Rule::Positive),
            (
                "road.rollingCoefficient",
                self.rolling_coefficient,
                Rule::NonNegative,
            ),
            ("road.dragArea", self.drag_area_m2, Rule::NonNegative),
            ("road.airDensity", self.air_density_kg_m3, Rule::NonNegative),
            ("road.grade", self.road_grade, Rule::Grade),
            (
                "initialVehicleSpeed",
                self.initial_vehicle_speed_m_s,
                Rule::NonNegative,
            ),
            (
                "initialOilTemperature",
                self.initial_oil_temperature_k,
                Rule::Positive,
            ),
            (
                "oil.ambientTemperature",
                self.ambient_temperature_k,
                Rule::Positive,
            ),
            (
                "oil.heatCapacity",
                self.oil_heat_capacity_j_per_k,
                Rule::Positive,
            ),
            (
                "oil.heatConductance",
                self.oil_heat_conductance_w_per_k,
                Rule::NonNegative,
            ),
            (
                "sensor.noiseStdDev",
                self.sensor.noise_std_dev_nm,
                Rule::NonNegative,
            ),
            ("sensor.gainLeft", self.sensor.gain_left, Rule::Finite),
            ("sensor.gainRight", self.sensor.gain_right, Rule::Finite),
            (
                "sensor.offsetLeft",
                self.sensor.offset_left_nm,
                Rule::Finite,
            ),
            (
                "sensor.offsetRight",
                self.sensor.offset_right_nm,
                Rule::Finite,
            ),
            ("solver.maxStepSize", self.max_sub_step_s, Rule::SubStep),
        ]
    }

    /// Scaled engine-side inertias `(J_e + J_conv, J_gb, J_o)`.
    fn scaled_inertias(&self) -> (f64, f64, f64) {
        let s = self.inertia_scale;
        (
            s * (self.engine_inertia_kgm2 + self.converter_inertia_kgm2),
            s * self.gearbox_inertia_kgm2,
            s * self.output_inertia_kgm2,
        )
    }

    /// Road-side inertia `J_v = m·r² + 2·J_wheel` [kg·m²].
    pub fn road_side_inertia_kgm2(&self) -> f64 {
        self.vehicle_mass_kg * self.tyre_radius_m * self.tyre_radius_m
            + 2.0 * self.wheel_inertia_kgm2
    }

    /// Engine-side inertia `J_eq` referred to the engine [kg·m²] in `gear`.
    pub fn engine_side_inertia_kgm2(&self, gear_ratio: f64) -> f64 {
        let (j_front, j_gb, j_o) = self.scaled_inertias();
        j_front + j_gb + j_o / (gear_ratio * gear_ratio)
    }

    /// The faster rate of the half-shaft mode in a gear [rad/s]: the larger of its undamped
    /// angular frequency `√(k·(1/J_up + 1/J_v))` and its damping rate `c·(1/J_up + 1/J_v)`,
    /// with `J_up = J_eq·(i_g·i_fd)²·η` the engine side referred to the differential.
    pub fn half_shaft_rate_rad_s(&self, gear_ratio: f64) -> f64 {
        let overall = gear_ratio * self.final_drive_ratio;
        let j_up = self.engine_side_inertia_kgm2(gear_ratio)
            * overall
            * overall
            * self.final_drive_efficiency;
        let compliance = 1.0 / j_up + 1.0 / self.road_side_inertia_kgm2();
        (self.halfshaft_stiffness_nm_per_rad * compliance)
            .sqrt()
            .max(self.halfshaft_damping_nms_per_rad * compliance)
    }

    /// Road-load force \[N\] at vehicle speed `v`.
    pub fn road_force_n(&self, speed_m_s: f64) -> f64 {
        RoadLoad::new(self).force_n(speed_m_s)
    }
}

/// `tanh(x)`, without evaluating it where it is ±1 in f64 (`|x| ≥ 20`; `tanh(x)` rounds to 1
/// from `x ≈ 19.06`), so the result is the same.
fn saturated_tanh(x: f64) -> f64 {
    if x.abs() >= 20.0 {
        1.0f64.copysign(x)
    } else {
        x.tanh()
    }
}

/// The road load `F(v) = m·g·(c_r·cos(atan(grade))·tanh(v/0.01 m/s) + sin(atan(grade)))
/// + ½·ρ·c_dA·v·|v|` \[N\], its constant factors computed once.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RoadLoad {
    /// `m·g` \[N\].
    weight_n: f64,
    /// `c_r·cos(atan(grade))`.
    rolling_cos: f64,
    /// `sin(atan(grade))`.
    grade_sin: f64,
    /// `½·ρ·c_dA` [kg/m].
    half_rho_cda_kg_m: f64,
}

impl RoadLoad {
    fn new(p: &DrivelineParams) -> Self {
        let angle = p.road_grade.atan();
        Self {
            weight_n: p.vehicle_mass_kg * vd::GRAVITY_M_S2,
            rolling_cos: p.rolling_coefficient * angle.cos(),
            grade_sin: angle.sin(),
            half_rho_cda_kg_m: 0.5 * p.air_density_kg_m3 * p.drag_area_m2,
        }
    }

    fn force_n(&self, speed_m_s: f64) -> f64 {
        self.weight_n * (self.rolling_cos * saturated_tanh(speed_m_s / 0.01) + self.grade_sin)
            + self.half_rho_cda_kg_m * speed_m_s * speed_m_s.abs()
    }
}

/// Constants of the equations of motion in the engaged gear, computed once at construction
/// (each with the same expression as its defining function, so the results do not change).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Derived {
    /// Scaled `J_e + J_conv` [kg·m²].
    j_front_kgm2: f64,
    /// Scaled `J_gb` [kg·m²].
    j_gearbox_kgm2: f64,
    /// `J_eq`, engine-referred [kg·m²].
    j_eq_kgm2: f64,
    /// `i_g·i_fd`.
    overall_ratio: f64,
    /// `J_v` [kg·m²].
    road_side_inertia_kgm2: f64,
    road: RoadLoad,
    /// `0.5/ω_max` [s], `ω_max` the faster of the half-shaft mode's rates (module doc,
    /// Integration).
    stable_sub_step_s: f64,
}

impl Derived {
    fn new(p: &DrivelineParams, gear_ratio: f64) -> Self {
        let (j_front, j_gb, j_o) = p.scaled_inertias();
        Self {
            j_front_kgm2: j_front,
            j_gearbox_kgm2: j_gb,
            j_eq_kgm2: j_front + j_gb + j_o / (gear_ratio * gear_ratio),
            overall_ratio: gear_ratio * p.final_drive_ratio,
            road_side_inertia_kgm2: p.road_side_inertia_kgm2(),
            road: RoadLoad::new(p),
            stable_sub_step_s: 0.5 / p.half_shaft_rate_rad_s(gear_ratio),
        }
    }
}

/// The true loss tables (nominal data; the plant scales them).
#[derive(Debug, Clone, PartialEq)]
pub struct DrivelineTables {
    pub gearbox_loss: LossTable,
    pub oil_pump_loss: LossTable,
}

impl DrivelineTables {
    /// Parses both tables from their CSV texts.
    pub fn parse(
        gearbox_loss_csv: &str,
        gearbox_source: &str,
        oil_pump_loss_csv: &str,
        oil_pump_source: &str,
    ) -> Result<Self, PlantError> {
        Ok(Self {
            gearbox_loss: LossTable::parse(gearbox_loss_csv, gearbox_source)?,
            oil_pump_loss: LossTable::parse(oil_pump_loss_csv, oil_pump_source)?,
        })
    }

    /// The demo vehicle's nominal tables, generated from [`crate::vehicle_data`].
    pub fn nominal() -> Result<Self, PlantError> {
        Self::parse(
            &vd::gearbox_loss_csv(),
            "gearbox_loss.csv",
            &vd::oil_pump_loss_csv(),
            "oil_pump_loss.csv",
        )
    }
}

/// Inputs, held over a communication step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivelineInputs {
    /// `trueCrankshaftTorque` [N·m].
    pub true_crankshaft_torque_nm: f64,
    /// `gearRequest`.
    pub gear_request: i32,
    /// `lockupCommand`.
    pub lockup_command: bool,
}

/// The state `x = [ω_e, φ, ω_w, θ]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivelineState {
    pub engine_speed_rad_s: f64,
    pub twist_rad: f64,
    pub wheel_speed_rad_s: f64,
    pub oil_temperature_k: f64,
}

impl DrivelineState {
    fn to_array(self) -> [f64; 4] {
        [
            self.engine_speed_rad_s,
            self.twist_rad,
            self.wheel_speed_rad_s,
            self.oil_temperature_k,
        ]
    }
    fn from_array(x: [f64; 4]) -> Self {
        Self {
            engine_speed_rad_s: x[0],
            twist_rad: x[1],
            wheel_speed_rad_s: x[2],
            oil_temperature_k: x[3],
        }
    }
}

/// The true internal torques at one instant (state + held inputs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Internals {
    /// `trueEngineAcceleration` α [rad/s²].
    pub engine_acceleration_rad_s2: f64,
    /// τ_oil: the oil pump's input-side torque [N·m].
    pub oil_pump_input_torque_nm: f64,
    /// `trueOilPumpLoss` [N·m] (scaled).
    pub oil_pump_loss_nm: f64,
    /// `trueGearboxInputTorque` τ_in [N·m].
    pub gearbox_input_torque_nm: f64,
    /// τ_m = τ_in − J_gb·α [N·m].
    pub gearbox_mesh_torque_nm: f64,
    /// `trueGearboxLoss` [N·m] (scaled, input-referred).
    pub gearbox_loss_nm: f64,
    /// `trueGearboxOutputTorque` τ_o [N·m].
    pub gearbox_output_torque_nm: f64,
    /// `trueWheelTorque` τ_s: the sum of both half-shaft torques [N·m].
    pub wheel_torque_nm: f64,
    /// Final-drive loss power \[W\] (≥ 0).
    pub final_drive_loss_power_w: f64,
    /// Road-load force \[N\].
    pub road_force_n: f64,
    /// Vehicle acceleration [m/s²].
    pub vehicle_acceleration_m_s2: f64,
    /// A loss table was evaluated outside its axes.
    pub table_clamped: bool,
}

/// Everything the Driveline FMU reports at a communication point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivelineOutputs {
    pub wheel_torque_left_nm: f64,
    pub wheel_torque_right_nm: f64,
    pub engine_speed_rad_s: f64,
    pub turbine_speed_rad_s: f64,
    pub gearbox_output_speed_rad_s: f64,
    pub gear: i32,
    pub oil_temperature_k: f64,
    pub lockup_closed: bool,
    pub vehicle_speed_m_s: f64,
    pub internals: Internals,
}

/// Commands that arrived but are not modeled (shifts, an open converter).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IgnoredCommands {
    pub gear_change: bool,
    pub lockup_open: bool,
}

/// The time-varying part of a [`Driveline`] (for FMU states).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivelineSnapshot {
    pub time_s: f64,
    pub gear: i32,
    pub state: DrivelineState,
    pub noise: GaussianNoise,
    pub noise_left_nm: f64,
    pub noise_right_nm: f64,
    pub ignored: IgnoredCommands,
}

/// The driveline plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Driveline {
    params: DrivelineParams,
    tables: DrivelineTables,
    gear: i32,
    gear_ratio: f64,
    derived: Derived,
    /// Both tables have the same temperature and speed axes in the engaged gear, so one
    /// location serves both slices of a solve.
    shared_axes: bool,
    state: DrivelineState,
    time_s: f64,
    noise: GaussianNoise,
    noise_left_nm: f64,
    noise_right_nm: f64,
    ignored: IgnoredCommands,
    /// Where the last step's table searches ended, for the next step's to start from.
    hints: SolveHints,
}

/// Cell changes of the direct acceleration solve before the fixed-point iteration takes over.
const PIECE_MAX_CHANGES: usize = 8;
/// Relative widening of a cell when checking that a solved torque lies in it: covers the
/// rounding of a solution that falls on a cell boundary (the loss is continuous there).
const PIECE_TOLERANCE: f64 = 1e-13;
/// Tolerance of the fallback fixed-point iteration.
const ALPHA_TOLERANCE: f64 = 1e-13;
const ALPHA_MAX_ITERATIONS: usize = 60;

/// Where the loss-table searches of the previous acceleration solve ended (search starts only;
/// the results do not depend on them, so every two compare equal).
#[derive(Debug, Clone, Copy, Default)]
struct SolveHints {
    pump: SliceHint,
    gear: SliceHint,
}

impl PartialEq for SolveHints {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

/// The piece of `slice` at `torque_nm`; a table without the gear has no loss.
fn piece_of(slice: &mut Option<LossSlice<'_>>, torque_nm: f64) -> LossPiece {
    slice
        .as_mut()
        .map_or(LossPiece::ZERO, |s| s.piece(torque_nm))
}

/// Whether a lookup at `torque_nm` clamps (a table without the gear counts as clamped).
fn clamped_at(slice: &Option<LossSlice<'_>>, torque_nm: f64) -> bool {
    slice.as_ref().is_none_or(|s| s.clamped_at(torque_nm))
}

impl Driveline {
    /// Builds the plant at `start_time_s`: the gear and lock-up state come from `inputs`; the
    /// engine speed from `initialVehicleSpeed` in that gear; the half-shaft twist is set so that
    /// both bodies accelerate alike under `inputs` (no start-up shuffle).
    pub fn new(
        params: DrivelineParams,
        tables: DrivelineTables,
        start_time_s: f64,
        inputs: DrivelineInputs,
    ) -> Result<Self, PlantError> {
        params.validate()?;
        check(
            "trueCrankshaftTorque",
            inputs.true_crankshaft_torque_nm,
            "a finite number",
            |_| true,
        )?;
        let gear = inputs.gear_request;
        let gear_ratio = match usize::try_from(gear)
            .ok()
            .and_then(|g| g.checked_sub(1))
            .and_then(|i| params.gear_ratios.get(i))
        {
            Some(&ratio) => ratio,
            None => {
                return Err(PlantError::Parameter {
                    name: "gearRequest",
                    expected: "a forward gear 1..=8 at initialization",
                    actual: format!("{gear}"),
                });
            }
        };
        for (table, name) in [
            (&tables.gearbox_loss, "table.gearboxLoss"),
            (&tables.oil_pump_loss, "table.oilPumpLoss"),
        ] {
            if !table.gears().any(|g| g == gear) {
                return Err(PlantError::Parameter {
                    name,
                    expected: "a table with rows for the engaged gear",
                    actual: format!("no rows for gear {gear}"),
                });
            }
        }
        if !inputs.lockup_command {
            return Err(PlantError::Parameter {
                name: "lockupCommand",
                expected: "true (only a closed lock-up clutch is modeled)",
                actual: "false".into(),
            });
        }
        let overall = gear_ratio * params.final_drive_ratio;
        let wheel_speed = params.initial_vehicle_speed_m_s / params.tyre_radius_m;
        let mut plant = Self {
            gear,
            gear_ratio,
            derived: Derived::new(&params, gear_ratio),
            shared_axes: tables.gearbox_loss.same_axes(&tables.oil_pump_loss, gear),
            state: DrivelineState {
                engine_speed_rad_s: wheel_speed * overall,
                twist_rad: 0.0,
                wheel_speed_rad_s: wheel_speed,
                oil_temperature_k: params.initial_oil_temperature_k,
            },
            time_s: start_time_s,
            noise: GaussianNoise::new(params.sensor.seed),
            noise_left_nm: 0.0,
            noise_right_nm: 0.0,
            ignored: IgnoredCommands::default(),
            hints: SolveHints::default(),
            params,
            tables,
        };
        plant.state.twist_rad = plant.balanced_twist(inputs.true_crankshaft_torque_nm);
        plant.draw_noise();
        Ok(plant)
    }

    pub fn params(&self) -> &DrivelineParams {
        &self.params
    }
    pub fn state(&self) -> DrivelineState {
        self.state
    }
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
    pub fn gear(&self) -> i32 {
        self.gear
    }
    /// Ratio of the engaged gear.
    pub fn gear_ratio(&self) -> f64 {
        self.gear_ratio
    }
    pub fn ignored_commands(&self) -> IgnoredCommands {
        self.ignored
    }

    /// Everything that evolves in time.
    pub fn snapshot(&self) -> DrivelineSnapshot {
        DrivelineSnapshot {
            time_s: self.time_s,
            gear: self.gear,
            state: self.state,
            noise: self.noise,
            noise_left_nm: self.noise_left_nm,
            noise_right_nm: self.noise_right_nm,
            ignored: self.ignored,
        }
    }

    /// Restores a snapshot taken from a plant with the same parameters and gear.
    pub fn restore(&mut self, snapshot: &DrivelineSnapshot) -> Result<(), PlantError> {
        if snapshot.gear != self.gear {
            return Err(PlantError::Parameter {
                name: "FMU state",
                expected: "a state of the same engaged gear",
                actual: format!("gear {} (running in {})", snapshot.gear, self.gear),
            });
        }
        self.time_s = snapshot.time_s;
        self.state = snapshot.state;
        self.noise = snapshot.noise;
        self.noise_left_nm = snapshot.noise_left_nm;
        self.noise_right_nm = snapshot.noise_right_nm;
        self.ignored = snapshot.ignored;
        Ok(())
    }

    /// The shaft twist for which, under crankshaft torque `tau_c`, the engine side and the road
    /// side accelerate alike (bisection on the shaft torque; the mismatch falls monotonically).
    fn balanced_twist(&self, tau_c: f64) -> f64 {
        let x = self.state.to_array();
        let overall = self.gear_ratio * self.params.final_drive_ratio;
        let j_v = self.params.road_side_inertia_kgm2();
        let r = self.params.tyre_radius_m;
        let v = x[2] * r;
        let mut hints = SolveHints::default();
        let mut mismatch = |tau_s: f64| {
            let (alpha, _) = self.solve_acceleration(x, tau_c, tau_s, &mut hints);
            alpha / overall - (tau_s - r * self.params.road_force_n(v)) / j_v
        };
        let (mut lo, mut hi) = (-1e6, 1e6);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid == lo || mid == hi {
                break;
            }
            if mismatch(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi) / self.params.halfshaft_stiffness_nm_per_rad
    }

    /// Solves the engine-side equation for α given the state and the shaft torque (module
    /// doc: exactly within a pair of loss-table cells).
    #[inline(always)]
    fn solve_acceleration(
        &self,
        x: [f64; 4],
        tau_c: f64,
        tau_s: f64,
        hints: &mut SolveHints,
    ) -> (f64, Internals) {
        let p = &self.params;
        let d = &self.derived;
        let (j_front, j_gb, j_eq) = (d.j_front_kgm2, d.j_gearbox_kgm2, d.j_eq_kgm2);
        let i_g = self.gear_ratio;
        let (i_fd, eta) = (p.final_drive_ratio, p.final_drive_efficiency);
        let (omega_e, theta) = (x[0], x[3]);
        let speed_factor = saturated_tanh(omega_e);
        let (k_pump, k_gear) = (
            p.oil_pump_loss_scale * speed_factor,
            p.gearbox_loss_scale * speed_factor,
        );
        let t_fd = if tau_s >= 0.0 {
            tau_s / (i_fd * eta)
        } else {
            tau_s * eta / i_fd
        };
        let drive = tau_c - p.accessory_torque_nm;
        let load = t_fd / i_g;
        // Temperature and speed are fixed during the solve: locate them once per table.
        let mut pump_table = self
            .tables
            .oil_pump_loss
            .slice_near(self.gear, theta, omega_e, hints.pump);
        let gearbox = &self.tables.gearbox_loss;
        let mut gear_table = match &pump_table {
            Some(pump) if self.shared_axes => {
                gearbox.slice_located(self.gear, pump.location(), hints.gear)
            }
            _ => gearbox.slice_near(self.gear, theta, omega_e, hints.gear),
        };
        // First guess: no losses.
        let mut alpha = (drive - load) / j_eq;
        let mut pump = piece_of(&mut pump_table, drive - j_front * alpha);
        let mut gear = piece_of(&mut gear_table, drive - (j_front + j_gb) * alpha);
        let mut solved = false;
        for _ in 0..PIECE_MAX_CHANGES {
            let pump0 = k_pump * pump.value_at(drive);
            let pump1 = k_pump * pump.slope * j_front;
            let (mesh0, mesh1) = (drive - pump0, j_front + j_gb - pump1);
            let gear0 = k_gear * gear.value_at(mesh0);
            let gear1 = k_gear * gear.slope * mesh1;
            alpha = (drive - pump0 - gear0 - load) / (j_eq - pump1 - gear1);
            let tau_oil = drive - j_front * alpha;
            let tau_m = tau_oil - k_pump * pump.value_at(tau_oil) - j_gb * alpha;
            let pump_holds = pump.holds(tau_oil, PIECE_TOLERANCE * (1.0 + tau_oil.abs()));
            let gear_holds = gear.holds(tau_m, PIECE_TOLERANCE * (1.0 + tau_m.abs()));
            if pump_holds && gear_holds {
                solved = true;
                break;
            }
            if !pump_holds {
                pump = piece_of(&mut pump_table, tau_oil);
            }
            if !gear_holds {
                gear = piece_of(&mut gear_table, tau_m);
            }
        }
        let (pump_loss, gear_loss) = if solved {
            let tau_oil = drive - j_front * alpha;
            let pump_loss = k_pump * pump.value_at(tau_oil);
            let tau_m = tau_oil - pump_loss - j_gb * alpha;
            (pump_loss, k_gear * gear.value_at(tau_m))
        } else {
            let losses;
            (alpha, losses) = fixed_point_acceleration(
                alpha,
                [drive, load, j_front, j_gb, j_eq, k_pump, k_gear],
                &mut pump_table,
                &mut gear_table,
            );
            losses
        };
        if let Some(s) = &pump_table {
            hints.pump = s.hint();
        }
        if let Some(s) = &gear_table {
            hints.gear = s.hint();
        }
        // The torques at the final α, so that they satisfy the path exactly.
        let tau_oil = drive - j_front * alpha;
        let tau_in = tau_oil - pump_loss;
        let tau_m = tau_in - j_gb * alpha;
        let internals = Internals {
            engine_acceleration_rad_s2: alpha,
            oil_pump_input_torque_nm: tau_oil,
            oil_pump_loss_nm: pump_loss,
            gearbox_input_torque_nm: tau_in,
            gearbox_mesh_torque_nm: tau_m,
            gearbox_loss_nm: gear_loss,
            gearbox_output_torque_nm: (tau_m - gear_loss) * i_g,
            wheel_torque_nm: tau_s,
            final_drive_loss_power_w: t_fd * omega_e / i_g - tau_s * omega_e / (i_g * i_fd),
            table_clamped: clamped_at(&pump_table, tau_oil) || clamped_at(&gear_table, tau_m),
            ..Internals::default()
        };
        (alpha, internals)
    }

    /// State derivative and the internals at `x` under crankshaft torque `tau_c`.
    #[inline(always)]
    fn derivatives(
        &self,
        x: [f64; 4],
        tau_c: f64,
        hints: &mut SolveHints,
    ) -> ([f64; 4], Internals) {
        let p = &self.params;
        let d = &self.derived;
        let omega_d = x[0] / d.overall_ratio;
        let relative = omega_d - x[2];
        let tau_s =
            p.halfshaft_stiffness_nm_per_rad * x[1] + p.halfshaft_damping_nms_per_rad * relative;
        let (alpha, mut internals) = self.solve_acceleration(x, tau_c, tau_s, hints);
        let v = x[2] * p.tyre_radius_m;
        let force = d.road.force_n(v);
        let wheel_acceleration = (tau_s - p.tyre_radius_m * force) / d.road_side_inertia_kgm2;
        let loss_power = (internals.gearbox_loss_nm + internals.oil_pump_loss_nm) * x[0]
            + internals.final_drive_loss_power_w;
        let oil_rate = (loss_power
            - p.oil_heat_conductance_w_per_k * (x[3] - p.ambient_temperature_k))
            / p.oil_heat_capacity_j_per_k;
        internals.road_force_n = force;
        internals.vehicle_acceleration_m_s2 = wheel_acceleration * p.tyre_radius_m;
        ([alpha, relative, wheel_acceleration, oil_rate], internals)
    }

    fn draw_noise(&mut self) {
        let sigma = self.params.sensor.noise_std_dev_nm;
        self.noise_left_nm = sigma * self.noise.next_normal();
        self.noise_right_nm = sigma * self.noise.next_normal();
    }

    fn note_commands(&mut self, inputs: DrivelineInputs) {
        if inputs.gear_request != self.gear {
            self.ignored.gear_change = true;
        }
        if !inputs.lockup_command {
            self.ignored.lockup_open = true;
        }
    }

    /// The largest RK4 sub-step [s]: `solver.maxStepSize`, or less where the half-shaft mode
    /// of the engaged gear needs it (module doc, Integration).
    pub fn largest_sub_step_s(&self) -> f64 {
        self.params
            .max_sub_step_s
            .min(self.derived.stable_sub_step_s)
    }

    /// Advances by `step_s` with the inputs held (RK4 sub-steps), then samples the sensors.
    pub fn do_step(&mut self, inputs: DrivelineInputs, step_s: f64) -> Result<(), PlantError> {
        check("communicationStepSize", step_s, "> 0", |v| v > 0.0)?;
        check(
            "trueCrankshaftTorque",
            inputs.true_crankshaft_torque_nm,
            "a finite number",
            |_| true,
        )?;
        self.note_commands(inputs);
        let tau_c = inputs.true_crankshaft_torque_nm;
        let count = (step_s / self.largest_sub_step_s() - 1e-9).ceil().max(1.0);
        let h = step_s / count;
        let mut x = self.state.to_array();
        let mut hints = self.hints;
        for _ in 0..(count as u64) {
            // The four stages through one call site, so that the solve is inlined once and
            // the internals the stages do not use are never stored.
            let mut k = [[0.0; 4]; 4];
            for stage in 0..4 {
                let at = match stage {
                    0 => x,
                    1 => axpy(x, 0.5 * h, k[0]),
                    2 => axpy(x, 0.5 * h, k[1]),
                    _ => axpy(x, h, k[2]),
                };
                k[stage] = self.derivatives(at, tau_c, &mut hints).0;
            }
            let [k1, k2, k3, k4] = k;
            for i in 0..4 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        self.hints = hints;
        self.state = DrivelineState::from_array(x);
        self.time_s += step_s;
        self.draw_noise();
        Ok(())
    }

    /// The true internal torques at the current state under `tau_c` (direct feedthrough of
    /// the crankshaft torque into α and the torques upstream of the shaft).
    pub fn internals(&self, tau_c: f64) -> Internals {
        let mut hints = self.hints;
        self.derivatives(self.state.to_array(), tau_c, &mut hints).1
    }

    /// The half-shaft torque `τ_s` [N·m] (a function of the state only).
    pub fn shaft_torque_nm(&self) -> f64 {
        let p = &self.params;
        let omega_d = self.state.engine_speed_rad_s / (self.gear_ratio * p.final_drive_ratio);
        p.halfshaft_stiffness_nm_per_rad * self.state.twist_rad
            + p.halfshaft_damping_nms_per_rad * (omega_d - self.state.wheel_speed_rad_s)
    }

    /// All outputs at the current communication point.
    pub fn outputs(&self, tau_c: f64) -> DrivelineOutputs {
        let p = &self.params;
        let half = 0.5 * self.shaft_torque_nm();
        let s = &p.sensor;
        DrivelineOutputs {
            wheel_torque_left_nm: s.gain_left * half + s.offset_left_nm + self.noise_left_nm,
            wheel_torque_right_nm: -s.gain_right * half + s.offset_right_nm + self.noise_right_nm,
            engine_speed_rad_s: self.state.engine_speed_rad_s,
            turbine_speed_rad_s: self.state.engine_speed_rad_s,
            gearbox_output_speed_rad_s: self.state.engine_speed_rad_s / self.gear_ratio,
            gear: self.gear,
            oil_temperature_k: self.state.oil_temperature_k,
            lockup_closed: true,
            vehicle_speed_m_s: self.state.wheel_speed_rad_s * p.tyre_radius_m,
            internals: self.internals(tau_c),
        }
    }
}

/// The fallback of the acceleration solve: the fixed-point iteration
/// `α ← (D − k_p·L_p(D − J_front·α) − k_g·L_g(τ_m) − T_fd/i_g)/J_eq` from `alpha` to
/// [`ALPHA_TOLERANCE`] relative (a contraction: the loss slopes are a few per cent). `c` holds
/// `[D, T_fd/i_g, J_front, J_gb, J_eq, k_p, k_g]`. Returns α and the (pump, gearbox) losses
/// [N·m] of the last iteration.
fn fixed_point_acceleration(
    mut alpha: f64,
    c: [f64; 7],
    pump_table: &mut Option<LossSlice<'_>>,
    gear_table: &mut Option<LossSlice<'_>>,
) -> (f64, (f64, f64)) {
    let [drive, load, j_front, j_gb, j_eq, k_pump, k_gear] = c;
    let (mut pump_loss, mut gear_loss) = (0.0, 0.0);
    for _ in 0..ALPHA_MAX_ITERATIONS {
        let tau_oil = drive - j_front * alpha;
        pump_loss = pump_table
            .as_mut()
            .map_or(0.0, |s| s.at(tau_oil).value_nm * k_pump);
        let tau_m = tau_oil - pump_loss - j_gb * alpha;
        gear_loss = gear_table
            .as_mut()
            .map_or(0.0, |s| s.at(tau_m).value_nm * k_gear);
        let next = (drive - pump_loss - gear_loss - load) / j_eq;
        let converged = (next - alpha).abs() <= ALPHA_TOLERANCE * (1.0 + alpha.abs());
        alpha = next;
        if converged {
            break;
        }
    }
    (alpha, (pump_loss, gear_loss))
}

fn axpy(x: [f64; 4], a: f64, k: [f64; 4]) -> [f64; 4] {
    [
        x[0] + a * k[0],
        x[1] + a * k[1],
        x[2] + a * k[2],
        x[3] + a * k[3],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{degc_to_k, rpm_to_rad_s};

    fn inputs(tau_c: f64, gear: i32) -> DrivelineInputs {
        DrivelineInputs {
            true_crankshaft_torque_nm: tau_c,
            gear_request: gear,
            lockup_command: true,
        }
    }

    fn plant(params: DrivelineParams, tau_c: f64, gear: i32) -> Driveline {
        Driveline::new(
            params,
            DrivelineTables::nominal().unwrap(),
            0.0,
            inputs(tau_c, gear),
        )
        .unwrap()
    }

    /// Kinetic + spring energy [J], written out from the lumped model.
    fn energy_j(d: &Driveline) -> f64 {
        let p = d.params();
        let s = d.state();
        let i_g = d.gear_ratio();
        let j_eq = p.inertia_scale
            * (p.engine_inertia_kgm2
                + p.converter_inertia_kgm2
                + p.gearbox_inertia_kgm2
                + p.output_inertia_kgm2 / (i_g * i_g));
        let j_v = p.vehicle_mass_kg * p.tyre_radius_m.powi(2) + 2.0 * p.wheel_inertia_kgm2;
        0.5 * j_eq * s.engine_speed_rad_s.powi(2)
            + 0.5 * j_v * s.wheel_speed_rad_s.powi(2)
            + 0.5 * p.halfshaft_stiffness_nm_per_rad * s.twist_rad.powi(2)
    }

    /// Power \[W\] leaving the mechanical system: road load (incl. climbing), every loss, and
    /// the engine's drag (its input power counted negative).
    fn dissipated_power_w(d: &Driveline, tau_c: f64) -> (f64, f64) {
        let p = d.params();
        let s = d.state();
        let i = d.internals(tau_c);
        let overall = d.gear_ratio() * p.final_drive_ratio;
        let v = s.wheel_speed_rad_s * p.tyre_radius_m;
        let road = i.road_force_n * v;
        let relative = s.engine_speed_rad_s / overall - s.wheel_speed_rad_s;
        let losses = (i.gearbox_loss_nm + i.oil_pump_loss_nm + p.accessory_torque_nm)
            * s.engine_speed_rad_s
            + i.final_drive_loss_power_w
            + p.halfshaft_damping_nms_per_rad * relative * relative
            - tau_c * s.engine_speed_rad_s;
        (road, losses)
    }

    #[test]
    fn coast_down_energy_balance() {
        let params = DrivelineParams {
            initial_vehicle_speed_m_s: 25.0,
            road_grade: 0.02,
            accessory_torque_nm: 5.0,
            initial_oil_temperature_k: degc_to_k(75.0),
            ..Default::default()
        };
        let tau_c = -30.0; // fuel-cut drag
        let mut d = plant(params, tau_c, 3);
        let h = 1e-3;
        let e0 = energy_j(&d);
        let (mut road_j, mut loss_j) = (0.0, 0.0);
        let (mut road_prev, mut loss_prev) = dissipated_power_w(&d, tau_c);
        for _ in 0..30_000 {
            d.do_step(inputs(tau_c, 3), h).unwrap();
            let (road, loss) = dissipated_power_w(&d, tau_c);
            road_j += 0.5 * h * (road + road_prev);
            loss_j += 0.5 * h * (loss + loss_prev);
            (road_prev, loss_prev) = (road, loss);
        }
        let lost = e0 - energy_j(&d);
        let balance = road_j + loss_j;
        assert!(
            lost > 0.3 * e0,
            "the car must really slow down: {lost} of {e0} J"
        );
        let error = (lost - balance).abs() / lost;
        eprintln!(
            "coast-down: lost {lost:.1} J, road {road_j:.1} J, losses {loss_j:.1} J, error {error:.2e}"
        );
        assert!(
            error < 0.005,
            "lost {lost} J, road {road_j} J + losses {loss_j} J: {error}"
        );
        // In practice it balances far better than 0.5 %.
        assert!(error < 1e-5, "{error}");
    }

    #[test]
    fn steady_state_speed_matches_the_road_load_balance() {
        // 6th gear, 60 N·m; oil held at 80 °C (a table grid temperature, where the table
        // reproduces the formulas of vehicle_data exactly in speed and torque).
        let tau_c = 60.0;
        let (i_g, i_fd, eta, r) = (1.0, 3.075, 0.97, 0.32);
        let m = 1700.0;
        let theta = degc_to_k(80.0);
        // Hand balance at α = 0: τ_in = τ_c − L_p(τ_c), τ_o = (τ_in − L_g(τ_in))·i_g,
        // τ_s = τ_o·i_fd·η = r·F(v), F = m·g·0.012 + ½·1.2·0.68·v².
        let residual = |v: f64| {
            let omega_e = v / r * i_g * i_fd;
            let n = omega_e * 30.0 / std::f64::consts::PI;
            let pump = 1.3f64.powf(0.0) * (1.0 + 1.5 * n / 7000.0)
                + 2.5 * (tau_c / 500.0) * (0.5 + 0.5 * n / 7000.0);
            let tau_in = tau_c - pump;
            let gear_loss = (2.5 + 0.1 * 1.0 + 5.0 * n / 7000.0) + 0.01 * tau_in;
            let tau_s = (tau_in - gear_loss) * i_g * i_fd * eta;
            tau_s - r * (m * 9.81 * 0.012 + 0.5 * 1.2 * 0.68 * v * v)
        };
        let (mut lo, mut hi) = (10.0, 80.0);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if residual(mid) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        let v_star = 0.5 * (lo + hi);
        assert!(v_star > 20.0 && v_star < 50.0, "{v_star}");
        let params = DrivelineParams {
            initial_vehicle_speed_m_s: v_star,
            initial_oil_temperature_k: theta,
            ambient_temperature_k: theta,
            oil_heat_capacity_j_per_k: 1e30,
            ..Default::default()
        };
        let mut d = plant(params, tau_c, 6);
        for _ in 0..1000 {
            d.do_step(inputs(tau_c, 6), 0.1).unwrap();
        }
        let v = d.outputs(tau_c).vehicle_speed_m_s;
        // A 0.03 N error of the road-load balance would drift the speed by ≈ 1e-3 m/s in
        // 100 s (time constant m_eff/(dF/dv) ≈ 60 s).
        assert!((v - v_star).abs() < 1e-3, "v = {v}, hand balance {v_star}");
        // And from 5 m/s below it approaches the same speed.
        let params = DrivelineParams {
            initial_vehicle_speed_m_s: v_star - 5.0,
            initial_oil_temperature_k: theta,
            ambient_temperature_k: theta,
            oil_heat_capacity_j_per_k: 1e30,
            ..Default::default()
        };
        let mut d = plant(params, tau_c, 6);
        let mut previous_gap = 5.0;
        for _ in 0..10 {
            for _ in 0..100 {
                d.do_step(inputs(tau_c, 6), 0.1).unwrap();
            }
            let gap = v_star - d.outputs(tau_c).vehicle_speed_m_s;
            assert!(gap > 0.0 && gap < previous_gap, "{gap}");
            previous_gap = gap;
        }
        // Time constant m_eff/(dF/dv) ≈ 80 s: after 100 s about a quarter of the gap is left.
        assert!(previous_gap < 2.0, "{previous_gap}");
    }

    #[test]
    fn shuffle_frequency_matches_the_lumped_model() {
        let params = DrivelineParams {
            initial_vehicle_speed_m_s: 10.0,
            ..Default::default()
        };
        let mut d = plant(params.clone(), 50.0, 3);
        let h = 1e-3;
        let overall = 1.95 * 3.075;
        let mut relative = Vec::new();
        for _ in 0..3000 {
            d.do_step(inputs(150.0, 3), h).unwrap();
            let s = d.state();
            relative.push(s.engine_speed_rad_s / overall - s.wheel_speed_rad_s);
        }
        // Upward zero crossings, linearly interpolated.
        let mut crossings = Vec::new();
        for k in 1..relative.len() {
            if relative[k - 1] < 0.0 && relative[k] >= 0.0 {
                let frac = relative[k - 1] / (relative[k - 1] - relative[k]);
                crossings.push((k as f64 - 1.0 + frac) * h);
            }
        }
        assert!(crossings.len() >= 6, "{crossings:?}");
        let periods = (crossings.len() - 1) as f64;
        let measured_hz = periods / (crossings[crossings.len() - 1] - crossings[0]);
        // Lumped model: J_up = J_eq·N²·η (LossyGear, driving) at the differential, J_v on
        // the road side, f = √(k·(1/J_up + 1/J_v))/2π.
        let j_eq = 0.18 + 0.12 + 0.035 + 0.05 / (1.95f64 * 1.95);
        let j_up = j_eq * overall * overall * 0.97;
        let j_v = 1700.0 * 0.32 * 0.32 + 2.0 * 0.78;
        let expected_hz = (9000.0 * (1.0 / j_up + 1.0 / j_v)).sqrt() / (2.0 * std::f64::consts::PI);
        eprintln!("shuffle: measured {measured_hz:.4} Hz, lumped model {expected_hz:.4} Hz");
        assert!(
            (measured_hz - expected_hz).abs() / expected_hz < 0.05,
            "measured {measured_hz} Hz, lumped model {expected_hz} Hz"
        );
        assert!((2.0..8.0).contains(&measured_hz));
    }

    /// With scales 1, no noise and no accessory load, the truth pushed forward through the
    /// nominal tables by hand gives the driveline's internal torques.
    #[test]
    fn truth_through_the_nominal_tables_gives_the_internal_torques() {
        let tables = DrivelineTables::nominal().unwrap();
        let quiet = DrivelineParams {
            sensor: SensorParams {
                noise_std_dev_nm: 0.0,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut d = plant(quiet, 250.0, 3);
        for step in 0..300 {
            // A varying torque so that α and the shaft torque move.
            let tau_c = 250.0 + 80.0 * (step as f64 * 0.05).sin();
            d.do_step(inputs(tau_c, 3), 0.01).unwrap();
        }
        for tau_c in [250.0, 320.0, -25.0] {
            let out = d.outputs(tau_c);
            let i = out.internals;
            let s = d.state();
            let alpha = i.engine_acceleration_rad_s2;
            let (omega_e, theta) = (s.engine_speed_rad_s, s.oil_temperature_k);
            // Engine inertia, (no residual), converter inertia:
            let tau_oil = tau_c - 0.18 * alpha - 0.12 * alpha;
            let pump = tables
                .oil_pump_loss
                .lookup(3, theta, omega_e, tau_oil)
                .unwrap()
                .value_nm;
            // Lock-up closed, F = 1:
            let tau_in = tau_oil - pump;
            let tau_m = tau_in - 0.035 * alpha;
            let gear_loss = tables
                .gearbox_loss
                .lookup(3, theta, omega_e, tau_m)
                .unwrap()
                .value_nm;
            let tau_o = (tau_m - gear_loss) * 1.95;
            let net = tau_o - 0.05 * alpha / 1.95;
            let tau_w = if net >= 0.0 {
                net * 3.075 * 0.97
            } else {
                net * 3.075 / 0.97
            };
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * (1.0 + b.abs());
            assert!(close(i.oil_pump_input_torque_nm, tau_oil));
            assert!(close(i.oil_pump_loss_nm, pump));
            assert!(
                close(i.gearbox_input_torque_nm, tau_in),
                "{} {tau_in}",
                i.gearbox_input_torque_nm
            );
            assert!(close(i.gearbox_loss_nm, gear_loss));
            assert!(close(i.gearbox_output_torque_nm, tau_o));
            // The shaft torque is a state function; the chain must end on it.
            assert!(
                close(tau_w, i.wheel_torque_nm),
                "{tau_w} vs {}",
                i.wheel_torque_nm
            );
            // The sensors carry it: left + (−right) = τ_s with unit gains, no offsets, no noise.
            assert!(close(
                out.wheel_torque_left_nm - out.wheel_torque_right_nm,
                tau_w
            ));
            assert_eq!(out.gearbox_output_speed_rad_s, omega_e / 1.95);
        }
        // The warm-up really moved the engine (the test is not at a trivial state).
        assert!(d.state().engine_speed_rad_s > rpm_to_rad_s(1500.0));
    }

    #[test]
    fn scales_and_accessory_load_change_the_torques() {
        let base = plant(DrivelineParams::default(), 200.0, 3).internals(200.0);
        let scaled = plant(
            DrivelineParams {
                gearbox_loss_scale: 1.5,
                oil_pump_loss_scale: 2.0,
                ..Default::default()
            },
            200.0,
            3,
        )
        .internals(200.0);
        assert!((scaled.oil_pump_loss_nm / base.oil_pump_loss_nm - 2.0).abs() < 0.01);
        assert!((scaled.gearbox_loss_nm / base.gearbox_loss_nm - 1.5).abs() < 0.01);
        let accessory = plant(
            DrivelineParams {
                accessory_torque_nm: 10.0,
                ..Default::default()
            },
            200.0,
            3,
        )
        .internals(200.0);
        assert!(accessory.wheel_torque_nm < base.wheel_torque_nm - 20.0);
    }

    #[test]
    fn saturated_tanh_is_tanh() {
        // Dense around the switch at 20 and out to where tanh is long saturated, both signs.
        for k in 0..=400_000 {
            let x = 15.0 + k as f64 * 1e-4;
            for x in [x, -x, 30.0 * x, -30.0 * x] {
                assert_eq!(saturated_tanh(x).to_bits(), x.tanh().to_bits(), "{x}");
            }
        }
        assert_eq!(saturated_tanh(0.5), 0.5f64.tanh());
    }

    /// The direct solve satisfies the implicit equation of α written out with the trilinear
    /// table lookups (not the cell pieces), and agrees with the fixed-point iteration, over
    /// random states inside and beyond the table axes (clamped temperatures, speeds and
    /// torques), driving and coasting, with scaled losses and an accessory load.
    #[test]
    fn direct_acceleration_solve_satisfies_the_implicit_equation() {
        let tables = DrivelineTables::nominal().unwrap();
        let mut uniform = crate::uniform_source(0x2545_f491_4f6c_dd1d);
        let mut d = plant(DrivelineParams::default(), 100.0, 3);
        for case in 0..3000 {
            if case % 100 == 0 {
                let params = DrivelineParams {
                    gearbox_loss_scale: uniform(0.0, 2.0),
                    oil_pump_loss_scale: uniform(0.0, 2.0),
                    accessory_torque_nm: uniform(-5.0, 20.0),
                    ..Default::default()
                };
                d = Driveline::new(params, tables.clone(), 0.0, inputs(100.0, 3)).unwrap();
            }
            let p = d.params();
            let (s_g, s_p, acc) = (
                p.gearbox_loss_scale,
                p.oil_pump_loss_scale,
                p.accessory_torque_nm,
            );
            // Crankshaft torques across the whole torque axis (−200…500 N·m) and beyond;
            // the shaft torque such that α stays within what the car can do.
            let tau_c = uniform(-260.0, 560.0);
            let tau_s = uniform(-2500.0, 9000.0);
            let omega_e = if case % 10 == 0 {
                uniform(-5.0, 5.0) // around standstill, where tanh(ω_e) matters
            } else {
                rpm_to_rad_s(uniform(-100.0, 7600.0))
            };
            let theta = degc_to_k(uniform(0.0, 140.0));
            let x = [omega_e, 0.0, 0.0, theta];
            let (alpha, i) = d.solve_acceleration(x, tau_c, tau_s, &mut SolveHints::default());
            // By hand: 3rd gear, the demo inertias, final drive 3.075, η 0.97.
            let (i_g, i_fd, eta) = (1.95, 3.075, 0.97);
            let (j_front, j_gb) = (0.18 + 0.12, 0.035);
            let j_eq = j_front + j_gb + 0.05 / (i_g * i_g);
            let t_fd = if tau_s >= 0.0 {
                tau_s / (i_fd * eta)
            } else {
                tau_s * eta / i_fd
            };
            let f = omega_e.tanh();
            let drive = tau_c - acc;
            let tau_oil = drive - j_front * alpha;
            let pump = tables
                .oil_pump_loss
                .lookup(3, theta, omega_e, tau_oil)
                .unwrap();
            let pump_loss = s_p * f * pump.value_nm;
            let tau_m = tau_oil - pump_loss - j_gb * alpha;
            let gear = tables
                .gearbox_loss
                .lookup(3, theta, omega_e, tau_m)
                .unwrap();
            let gear_loss = s_g * f * gear.value_nm;
            let residual = j_eq * alpha - (drive - pump_loss - gear_loss - t_fd / i_g);
            let scale = 1.0 + drive.abs() + (t_fd / i_g).abs();
            assert!(
                residual.abs() <= 1e-13 * scale,
                "case {case}: residual {residual} N.m (α = {alpha})"
            );
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * (1.0 + b.abs());
            assert!(close(i.oil_pump_loss_nm, pump_loss), "case {case}");
            assert!(close(i.gearbox_loss_nm, gear_loss), "case {case}");
            assert!(close(i.gearbox_mesh_torque_nm, tau_m), "case {case}");
            assert_eq!(
                i.table_clamped,
                pump.clamped || gear.clamped,
                "case {case}: {tau_oil} {tau_m} {theta} {omega_e}"
            );
            // The fixed-point iteration (the fallback) converges to the same α.
            let mut pump_slice = tables.oil_pump_loss.slice(3, theta, omega_e);
            let mut gear_slice = tables.gearbox_loss.slice(3, theta, omega_e);
            let (fixed, _) = fixed_point_acceleration(
                (drive - t_fd / i_g) / j_eq,
                [drive, t_fd / i_g, j_front, j_gb, j_eq, s_p * f, s_g * f],
                &mut pump_slice,
                &mut gear_slice,
            );
            assert!(
                (alpha - fixed).abs() <= 1e-12 * (1.0 + alpha.abs()),
                "case {case}: direct {alpha}, fixed point {fixed}"
            );
        }
    }

    #[test]
    fn sub_steps_follow_the_half_shaft_mode() {
        // 0.5/ω by hand (the demo vehicle): J_up = J_eq·(i_g·i_fd)²·η, J_v = m·r² + 2·J_wheel,
        // ω = √(k·(1/J_up + 1/J_v)) (larger than the damping rate c·(1/J_up + 1/J_v) here).
        let limit_s = |i_g: f64| {
            let j_eq = 0.18 + 0.12 + 0.035 + 0.05 / (i_g * i_g);
            let j_up = j_eq * (i_g * 3.075) * (i_g * 3.075) * 0.97;
            let j_v = 1700.0 * 0.32 * 0.32 + 2.0 * 0.78;
            0.5 / (9000.0 * (1.0 / j_up + 1.0 / j_v)).sqrt()
        };
        assert!((limit_s(1.95) - 17.76e-3).abs() < 0.01e-3);
        assert!((limit_s(0.673) - 7.13e-3).abs() < 0.01e-3);
        // 3rd gear: the default 10 ms is below the limit and is used as it is.
        let third = plant(DrivelineParams::default(), 100.0, 3);
        assert_eq!(third.largest_sub_step_s(), 0.01);
        // 8th gear: the half-shaft mode limits the sub-step.
        let eighth = plant(DrivelineParams::default(), 100.0, 8);
        let h8 = eighth.largest_sub_step_s();
        assert!((h8 - limit_s(0.673)).abs() < 1e-12, "{h8}");
        // A smaller solver.maxStepSize is used as it is.
        let fine = DrivelineParams {
            max_sub_step_s: 1e-3,
            ..Default::default()
        };
        assert_eq!(plant(fine.clone(), 100.0, 8).largest_sub_step_s(), 1e-3);
        // With even the largest solver.maxStepSize, 8th gear integrates the shuffle as 1 ms
        // sub-steps do: a torque step excites it, and 2 s later the runs agree.
        let coarse = DrivelineParams {
            max_sub_step_s: 0.1,
            initial_vehicle_speed_m_s: 30.0,
            ..Default::default()
        };
        let fine = DrivelineParams {
            initial_vehicle_speed_m_s: 30.0,
            ..fine
        };
        let mut a = plant(coarse, 50.0, 8);
        let mut b = plant(fine, 50.0, 8);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            a.do_step(inputs(250.0, 8), 0.01).unwrap();
            b.do_step(inputs(250.0, 8), 0.01).unwrap();
            worst = worst.max((a.shaft_torque_nm() - b.shaft_torque_nm()).abs());
        }
        assert!(b.shaft_torque_nm() > 300.0, "{}", b.shaft_torque_nm());
        assert!(worst < 0.2, "shaft torque differs by up to {worst} N.m");
    }

    /// Scenario 1 with the default sub-steps (one per 10 ms step in 3rd gear) against 1 ms
    /// sub-steps: the difference is far below the sensor noise (σ = 0.5 N·m per sensor).
    #[test]
    fn default_sub_steps_agree_with_fine_ones_over_the_scenario() {
        let run = |max_sub_step_s: f64| {
            crate::coupled::run(
                1,
                crate::engine_ecm::EngineEcmParams::default(),
                DrivelineParams {
                    max_sub_step_s,
                    ..Default::default()
                },
                DrivelineTables::nominal().unwrap(),
                0.01,
                196.3,
            )
            .unwrap()
        };
        let coarse = run(DrivelineParams::default().max_sub_step_s);
        let fine = run(1e-3);
        let (mut torque, mut speed, mut alpha): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for (c, f) in coarse.iter().zip(&fine) {
            let (c, f) = (&c.outputs, &f.outputs);
            torque = torque.max((c.internals.wheel_torque_nm - f.internals.wheel_torque_nm).abs());
            speed = speed.max((c.engine_speed_rad_s - f.engine_speed_rad_s).abs());
            alpha = alpha.max(
                (c.internals.engine_acceleration_rad_s2 - f.internals.engine_acceleration_rad_s2)
                    .abs(),
            );
        }
        eprintln!(
            "10 ms vs 1 ms sub-steps: shaft torque {torque:.2e} N.m, engine speed {speed:.2e} rad/s, α {alpha:.2e} rad/s²"
        );
        assert!(torque < 0.05, "{torque}");
        assert!(speed < 2e-3, "{speed}");
        assert!(alpha < 0.05, "{alpha}");
    }

    #[test]
    fn sensors_gain_offset_and_inverted_right() {
        let params = DrivelineParams {
            sensor: SensorParams {
                gain_left: 1.02,
                gain_right: 0.98,
                offset_left_nm: 3.0,
                offset_right_nm: -2.0,
                noise_std_dev_nm: 0.0,
                ..Default::default()
            },
            ..Default::default()
        };
        let d = plant(params, 200.0, 3);
        let out = d.outputs(200.0);
        let half = 0.5 * d.shaft_torque_nm();
        assert!(half > 500.0);
        assert_eq!(out.wheel_torque_left_nm, 1.02 * half + 3.0);
        assert_eq!(out.wheel_torque_right_nm, -0.98 * half - 2.0);
    }

    fn run_outputs(seed: u64, sigma: f64) -> Vec<DrivelineOutputs> {
        let params = DrivelineParams {
            sensor: SensorParams {
                noise_std_dev_nm: sigma,
                seed,
                ..Default::default()
            },
            ..Default::default()
        };
        let mut d = plant(params, 100.0, 3);
        let mut out = vec![d.outputs(100.0)];
        for k in 0..200 {
            let tau_c = if k < 50 { 100.0 } else { 300.0 };
            d.do_step(inputs(tau_c, 3), 0.01).unwrap();
            out.push(d.outputs(tau_c));
        }
        out
    }

    #[test]
    fn determinism_and_seed_changes_only_the_noise() {
        let a = run_outputs(11, 2.0);
        let b = run_outputs(11, 2.0);
        let c = run_outputs(12, 2.0);
        let quiet = run_outputs(11, 0.0);
        assert_eq!(a, b, "same seed, bit-identical");
        assert_ne!(a, c);
        for ((a, c), q) in a.iter().zip(&c).zip(&quiet) {
            assert_eq!(
                a.engine_speed_rad_s.to_bits(),
                c.engine_speed_rad_s.to_bits()
            );
            assert_eq!(a.vehicle_speed_m_s.to_bits(), c.vehicle_speed_m_s.to_bits());
            assert_eq!(a.internals, c.internals);
            assert_eq!(a.internals, q.internals);
            assert_ne!(a.wheel_torque_left_nm, c.wheel_torque_left_nm);
        }
        // The noise has the requested standard deviation (401 pairs, ±15 %).
        let n = a.len() as f64;
        let var = a
            .iter()
            .zip(&quiet)
            .map(|(a, q)| (a.wheel_torque_left_nm - q.wheel_torque_left_nm).powi(2))
            .sum::<f64>()
            / n;
        assert!((var.sqrt() - 2.0).abs() < 0.3, "{}", var.sqrt());
    }

    #[test]
    fn bad_inputs_and_parameters_are_refused_by_name() {
        let tables = DrivelineTables::nominal().unwrap();
        let bad = DrivelineParams {
            final_drive_efficiency: 1.2,
            ..Default::default()
        };
        match Driveline::new(bad, tables.clone(), 0.0, inputs(0.0, 3)) {
            Err(PlantError::Parameter { name, .. }) => assert_eq!(name, "finalDriveEfficiency"),
            other => panic!("{other:?}"),
        }
        match Driveline::new(
            DrivelineParams::default(),
            tables.clone(),
            0.0,
            inputs(0.0, 0),
        ) {
            Err(PlantError::Parameter { name, .. }) => assert_eq!(name, "gearRequest"),
            other => panic!("{other:?}"),
        }
        let mut d =
            Driveline::new(DrivelineParams::default(), tables, 0.0, inputs(0.0, 3)).unwrap();
        assert!(d.do_step(inputs(f64::NAN, 3), 0.01).is_err());
        d.do_step(inputs(0.0, 4), 0.01).unwrap();
        assert!(d.ignored_commands().gear_change);
        assert_eq!(d.gear(), 3);
    }
}
