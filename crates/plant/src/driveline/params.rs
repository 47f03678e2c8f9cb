//! The Driveline's parameters: the demo car by default, each checked against its rule.

use crate::converter::ConverterParams;
use crate::driveline::bodies::{Bodies, Losses, RoadLoad};
use crate::driveline::bus::BusParams;
use crate::losses::{FinalDriveParams, GearboxLossParams, OilPumpParams};
use crate::math::{atan, cos, sin};
use crate::measurement::{Ripple, TorqueSensorParams};
use crate::variation::UnitVariation;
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
    /// `sensor.bandwidth` [Hz]: the first-order bandwidth of each sensor; 0 = none.
    pub bandwidth_hz: f64,
    /// `sensor.rippleAmplitude` [N·m]: once-per-revolution ripple of each sensor (half of it
    /// twice per revolution too); 0 = none.
    pub ripple_amplitude_nm: f64,
    /// `sensor.offsetDrift` [N·m/K]: offset drift with the sensor's temperature (the ambient
    /// temperature `oil.ambientTemperature`) from 20 °C; 0 = none.
    pub offset_drift_nm_per_k: f64,
    /// `sensor.sampleRate` [Hz]: the data acquisition's rate (sample and hold, one noise draw
    /// per sample); 0 = every sub-step.
    pub sample_rate_hz: f64,
}

impl SensorParams {
    /// The measurement block of the left (`right = false`) or right hub sensor. The right one
    /// is mounted inverted: the Driveline feeds it `−τ_s/2`.
    pub fn hub(&self, right: bool) -> TorqueSensorParams {
        let (gain, offset) = if right {
            (self.gain_right, self.offset_right_nm)
        } else {
            (self.gain_left, self.offset_left_nm)
        };
        let ripple = |order: f64, amplitude_nm: f64, phase_rad: f64| Ripple {
            order,
            amplitude_nm,
            phase_rad,
        };
        TorqueSensorParams {
            bandwidth_hz: self.bandwidth_hz,
            ripple: [
                ripple(1.0, self.ripple_amplitude_nm, if right { 1.9 } else { 0.0 }),
                ripple(
                    2.0,
                    0.5 * self.ripple_amplitude_nm,
                    if right { 2.6 } else { 0.7 },
                ),
            ],
            gain_error: gain - 1.0,
            offset_nm: offset,
            offset_drift_nm_per_k: self.offset_drift_nm_per_k,
            reference_temperature_k: 293.15,
            noise_std_dev_nm: self.noise_std_dev_nm,
            sample_rate_hz: self.sample_rate_hz,
        }
    }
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
            bandwidth_hz: 200.0,
            ripple_amplitude_nm: 1.0,
            offset_drift_nm_per_k: 0.05,
            sample_rate_hz: 1000.0,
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
    /// `truth.finalDriveLossScale` \[1\].
    pub final_drive_loss_scale: f64,
    /// `clutch.capacity` [N·m]: holding capacity of the engaged gear's clutches, at the input.
    pub clutch_capacity_nm: f64,
    pub shift: ShiftParams,
    pub lockup: LockupParams,
    pub gearbox_losses: GearboxLossParams,
    pub final_drive: FinalDriveParams,
    pub oil_pump: OilPumpParams,
    pub converter: ConverterParams,
    /// The unit's deviations from the nominal car (`unitSeed`, [`crate::variation`]): its
    /// loss, inertia and converter factors act on top of the `truth.*` parameters, its sensor
    /// gains and offsets on top of `sensor.*` (see [`DrivelineParams::sensor_of_unit`]).
    pub unit: UnitVariation,
    /// The signals a bus logger records (`can.*`, `speedSensor.*`, see [`super::bus`]).
    pub bus: BusParams,
}

/// The shift control's timing (clutch-to-clutch shifts, see the module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftParams {
    /// `shift.fillTime` \[s\]: filling the on-coming clutch (no torque yet).
    pub fill_time_s: f64,
    /// `shift.torquePhaseTime` \[s\]: the capacity exchange of an upshift (the release of a
    /// downshift).
    pub torque_phase_time_s: f64,
    /// `shift.inertiaPhaseTime` \[s\]: the aimed duration of the speed synchronization.
    pub inertia_phase_time_s: f64,
    /// `shift.interventionShare` \[1\]: the share of the synchronization torque the engine's
    /// torque intervention provides in an upshift (0: none).
    pub intervention_share: f64,
    /// `shift.completionTime` \[s\]: ramping the on-coming clutch to its holding capacity.
    pub completion_time_s: f64,
}

impl Default for ShiftParams {
    fn default() -> Self {
        Self {
            fill_time_s: 0.08,
            torque_phase_time_s: 0.2,
            inertia_phase_time_s: 0.35,
            intervention_share: 0.7,
            completion_time_s: 0.15,
        }
    }
}

/// The lock-up clutch's control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LockupParams {
    /// `lockup.capacity` [N·m]: capacity when fully applied.
    pub capacity_nm: f64,
    /// `lockup.engageTime` \[s\]: the capacity ramp 0 → full on closing (slip-controlled
    /// engagement).
    pub engage_time_s: f64,
    /// `lockup.releaseTime` \[s\]: the ramp full → 0 on opening.
    pub release_time_s: f64,
}

impl Default for LockupParams {
    fn default() -> Self {
        Self {
            capacity_nm: 700.0,
            engage_time_s: 1.0,
            release_time_s: 0.2,
        }
    }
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
            max_sub_step_s: 0.001,
            final_drive_loss_scale: 1.0,
            clutch_capacity_nm: 1200.0,
            shift: ShiftParams::default(),
            lockup: LockupParams::default(),
            gearbox_losses: GearboxLossParams::default(),
            final_drive: FinalDriveParams::default(),
            oil_pump: OilPumpParams::default(),
            converter: ConverterParams::default(),
            unit: UnitVariation::nominal(),
            bus: BusParams::default(),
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
    /// `0 <= x <= 1`.
    Fraction,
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
            Rule::Fraction => "0 <= x <= 1",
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
            Rule::Fraction => (0.0..=1.0).contains(&v),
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
        self.gearbox_losses.validate()?;
        self.final_drive.validate()?;
        self.oil_pump.validate()?;
        self.converter.validate()
    }

    /// The scalar parameters as (name, value, rule), in the order they are checked.
    fn rules(&self) -> [(&'static str, f64, Rule); 49] {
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
            (
                "sensor.bandwidth",
                self.sensor.bandwidth_hz,
                Rule::NonNegative,
            ),
            (
                "sensor.rippleAmplitude",
                self.sensor.ripple_amplitude_nm,
                Rule::NonNegative,
            ),
            (
                "sensor.offsetDrift",
                self.sensor.offset_drift_nm_per_k,
                Rule::Finite,
            ),
            (
                "sensor.sampleRate",
                self.sensor.sample_rate_hz,
                Rule::NonNegative,
            ),
            ("can.cycle", self.bus.cycle_s, Rule::NonNegative),
            ("can.jitter", self.bus.jitter_s, Rule::NonNegative),
            ("can.delay", self.bus.delay_s, Rule::NonNegative),
            (
                "can.speedResolution",
                self.bus.speed_resolution_rad_s,
                Rule::NonNegative,
            ),
            (
                "speedSensor.timerResolution",
                self.bus.timer_resolution_s,
                Rule::NonNegative,
            ),
            (
                "truth.finalDriveLossScale",
                self.final_drive_loss_scale,
                Rule::NonNegative,
            ),
            ("clutch.capacity", self.clutch_capacity_nm, Rule::Positive),
            ("shift.fillTime", self.shift.fill_time_s, Rule::NonNegative),
            (
                "shift.torquePhaseTime",
                self.shift.torque_phase_time_s,
                Rule::Positive,
            ),
            (
                "shift.inertiaPhaseTime",
                self.shift.inertia_phase_time_s,
                Rule::Positive,
            ),
            (
                "shift.interventionShare",
                self.shift.intervention_share,
                Rule::Fraction,
            ),
            (
                "shift.completionTime",
                self.shift.completion_time_s,
                Rule::Positive,
            ),
            ("lockup.capacity", self.lockup.capacity_nm, Rule::Positive),
            (
                "lockup.engageTime",
                self.lockup.engage_time_s,
                Rule::Positive,
            ),
            (
                "lockup.releaseTime",
                self.lockup.release_time_s,
                Rule::Positive,
            ),
        ]
    }

    /// The bodies of the car: inertias scaled by `truth.inertiaScale`, the converter's inertia
    /// split [`CONVERTER_PUMP_SHARE`] to the pump (engine) side and the rest to the turbine.
    pub fn bodies(&self) -> Bodies {
        let s = self.inertia_scale * self.unit.inertia_factor;
        let converter = self.converter_inertia_kgm2;
        Bodies {
            engine_kgm2: s * (self.engine_inertia_kgm2 + CONVERTER_PUMP_SHARE * converter),
            turbine_kgm2: s
                * ((1.0 - CONVERTER_PUMP_SHARE) * converter + self.gearbox_inertia_kgm2),
            output_kgm2: s * self.output_inertia_kgm2,
            road_kgm2: self.road_side_inertia_kgm2(),
            gear_ratios: self.gear_ratios,
            final_drive_ratio: self.final_drive_ratio,
            shaft_stiffness_nm_per_rad: self.halfshaft_stiffness_nm_per_rad,
            shaft_damping_nms_per_rad: self.halfshaft_damping_nms_per_rad,
            tyre_radius_m: self.tyre_radius_m,
            oil_heat_capacity_j_per_k: self.oil_heat_capacity_j_per_k,
            oil_heat_conductance_w_per_k: self.oil_heat_conductance_w_per_k,
            ambient_temperature_k: self.ambient_temperature_k,
        }
    }

    /// Road-side inertia `J_v = m·r² + 2·J_wheel` [kg·m²].
    pub fn road_side_inertia_kgm2(&self) -> f64 {
        self.vehicle_mass_kg * self.tyre_radius_m * self.tyre_radius_m
            + 2.0 * self.wheel_inertia_kgm2
    }

    /// The wheel torque sensors of this unit: `sensor.*` with the unit's gain factors and
    /// offsets on top.
    pub fn sensor_of_unit(&self) -> SensorParams {
        let u = &self.unit;
        SensorParams {
            gain_left: self.sensor.gain_left * u.wheel_sensor_gain_left,
            gain_right: self.sensor.gain_right * u.wheel_sensor_gain_right,
            offset_left_nm: self.sensor.offset_left_nm + u.wheel_sensor_offset_left_nm,
            offset_right_nm: self.sensor.offset_right_nm + u.wheel_sensor_offset_right_nm,
            ..self.sensor
        }
    }

    /// The road load's constant factors.
    pub fn road_load(&self) -> RoadLoad {
        let angle = atan(self.road_grade);
        RoadLoad {
            weight_n: self.vehicle_mass_kg * vd::GRAVITY_M_S2,
            rolling_cos: self.rolling_coefficient * cos(angle),
            grade_sin: sin(angle),
            half_rho_cda_kg_m: 0.5 * self.air_density_kg_m3 * self.drag_area_m2,
        }
    }

    /// The loss laws with their `truth.*Scale` factors.
    pub fn losses(&self) -> Losses {
        Losses {
            gearbox: self.gearbox_losses,
            spin_scale: self.gearbox_loss_scale * self.unit.gearbox_spin_loss_factor,
            mesh_scale: self.gearbox_loss_scale * self.unit.gearbox_mesh_loss_factor,
            final_drive: self.final_drive,
            final_drive_scale: self.final_drive_loss_scale * self.unit.final_drive_loss_factor,
            pump: self.oil_pump,
            pump_scale: self.oil_pump_loss_scale * self.unit.oil_pump_loss_factor,
            converter: ConverterParams {
                stall_k_factor: self.converter.stall_k_factor * self.unit.converter_k_factor_factor,
                ..self.converter
            },
        }
    }

    /// The largest stable RK4 sub-step [s]: `0.5/ω`, `ω` the faster rate of the half-shaft
    /// mode when the least inertia drives it (the gearbox output alone, during a shift's
    /// inertia phase): `J_up = J_O·i_fd²`.
    pub fn stable_sub_step_s(&self) -> f64 {
        let b = self.bodies();
        let j_up = b.output_kgm2 * b.final_drive_ratio * b.final_drive_ratio;
        let compliance = 1.0 / j_up + 1.0 / b.road_kgm2;
        let rate = (b.shaft_stiffness_nm_per_rad * compliance)
            .sqrt()
            .max(b.shaft_damping_nms_per_rad * compliance);
        0.5 / rate
    }
}

/// Share of `inertia.converter` that turns with the pump (impeller, housing, lock-up piston);
/// the turbine carries the rest.
pub const CONVERTER_PUMP_SHARE: f64 = 0.6;
