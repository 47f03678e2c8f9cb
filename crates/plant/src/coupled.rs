//! The three plants coupled in Rust, as a co-simulation master couples their FMUs:
//! `DriverScenario → EngineEcm (torqueRequest)`, `EngineEcm → Driveline (trueCrankshaftTorque)`,
//! `Driveline → EngineEcm (engineSpeed, torqueIntervention)`, `DriverScenario → Driveline
//! (gearRequest, lockupCommand, brakeTorque)`, `Driveline → DriverScenario (vehicleSpeed,
//! engineSpeed, gear)`.
//!
//! At each communication point `t_k = t_0 + k·h` the outputs are read (each a function of its
//! plant's state), recorded, and set as the inputs of the step to `t_{k+1}`. No plant output
//! used in a connection depends directly on an input of the same instant, so Jacobi and
//! Gauss–Seidel orderings give the same result.

use crate::PlantError;
use crate::driveline::{Driveline, DrivelineInputs, DrivelineOutputs, DrivelineParams};
use crate::driver::{Driver, DriverInputs, DriverOutputs};
use crate::engine_ecm::{EngineEcm, EngineEcmInputs, EngineEcmParams};

/// One recorded communication point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub time_s: f64,
    pub torque_request_nm: f64,
    pub gear_request: i32,
    pub lockup_command: bool,
    pub brake_torque_nm: f64,
    pub pedal: f64,
    pub true_crankshaft_torque_nm: f64,
    pub reference_torque_nm: f64,
    pub outputs: DrivelineOutputs,
    /// The driveline's energy integrals: the crankshaft's work, what went into losses, brake,
    /// accessory and road, and the kinetic and elastic energy stored now [J].
    pub engine_work_j: f64,
    pub dissipated_j: f64,
    pub stored_j: f64,
}

fn driver_inputs(o: &DrivelineOutputs) -> DriverInputs {
    DriverInputs {
        vehicle_speed_m_s: o.vehicle_speed_m_s,
        engine_speed_rad_s: o.engine_speed_rad_s,
        gear: o.gear,
    }
}

fn driveline_inputs(torque_nm: f64, c: &DriverOutputs) -> DrivelineInputs {
    DrivelineInputs {
        true_crankshaft_torque_nm: torque_nm,
        gear_request: c.gear_request,
        lockup_command: c.lockup_command,
        brake_torque_nm: c.brake_torque_nm,
    }
}

/// Runs scenario `scenario` from t = 0 to `stop_time_s` with communication step `step_s`.
/// The driveline starts at its `initialVehicleSpeed` in the scenario's starting gear.
pub fn run(
    scenario: i32,
    engine: EngineEcmParams,
    driveline: DrivelineParams,
    step_s: f64,
    stop_time_s: f64,
) -> Result<Vec<Sample>, PlantError> {
    let gear_ratio = |gear: i32| {
        usize::try_from(gear)
            .ok()
            .and_then(|g| g.checked_sub(1))
            .and_then(|i| driveline.gear_ratios.get(i))
            .copied()
            .unwrap_or(1.0)
    };
    // The driver first (its outputs need the engine speed the driveline will start with).
    let wheel_speed = driveline.initial_vehicle_speed_m_s / driveline.tyre_radius_m;
    let probe = Driver::new(scenario, crate::driver::START_INPUTS)?;
    let first_gear = probe.outputs().gear_request;
    let start_engine_speed = wheel_speed * gear_ratio(first_gear) * driveline.final_drive_ratio;
    let mut driver = Driver::new(
        scenario,
        DriverInputs {
            vehicle_speed_m_s: driveline.initial_vehicle_speed_m_s,
            engine_speed_rad_s: start_engine_speed,
            gear: first_gear,
        },
    )?;
    let commands = driver.outputs();
    let mut ecm = EngineEcm::new(
        engine,
        0.0,
        EngineEcmInputs {
            torque_request_nm: commands.torque_request_nm,
            engine_speed_rad_s: start_engine_speed,
            torque_intervention_nm: 0.0,
        },
    )?;
    let mut plant = Driveline::new(
        driveline,
        0.0,
        driveline_inputs(ecm.true_crankshaft_torque_nm(), &commands),
    )?;
    let steps = (stop_time_s / step_s).round() as u64;
    let mut samples = Vec::with_capacity(steps as usize + 1);
    for k in 0..=steps {
        let t = k as f64 * step_s;
        let commands = driver.outputs();
        let tau_c = ecm.true_crankshaft_torque_nm();
        let outputs = plant.outputs_with(tau_c);
        samples.push(Sample {
            time_s: t,
            torque_request_nm: commands.torque_request_nm,
            gear_request: commands.gear_request,
            lockup_command: commands.lockup_command,
            brake_torque_nm: commands.brake_torque_nm,
            pedal: commands.pedal,
            true_crankshaft_torque_nm: tau_c,
            reference_torque_nm: ecm.reference_torque_nm(),
            outputs,
            engine_work_j: plant.energy().engine_j,
            dissipated_j: plant.energy().spent_j(),
            stored_j: plant.stored_energy_j(),
        });
        if k == steps {
            break;
        }
        let next = (k + 1) as f64 * step_s;
        driver.advance_to(next, driver_inputs(&outputs))?;
        ecm.do_step(
            EngineEcmInputs {
                torque_request_nm: commands.torque_request_nm,
                engine_speed_rad_s: outputs.engine_speed_rad_s,
                torque_intervention_nm: outputs.torque_intervention_nm,
            },
            next - t,
        )?;
        plant.do_step(driveline_inputs(tau_c, &commands), next - t)?;
    }
    Ok(samples)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driver::SCENARIO_1_TIMELINE;
    use crate::{k_to_degc, rad_s_to_rpm};

    /// Scenario 1 on the nominal vehicle reaches the speeds its timeline documents.
    #[test]
    fn scenario_1_reaches_the_documented_speeds() {
        let samples = run(
            1,
            EngineEcmParams::default(),
            DrivelineParams::default(),
            0.01,
            190.3,
        )
        .unwrap();
        let rpm_at = |t: f64| -> f64 {
            let k = (t / 0.01).round() as usize;
            rad_s_to_rpm(samples[k].outputs.engine_speed_rad_s)
        };
        // (phase start, expected engine speed there): the end of the previous phase.
        let expected = [
            (2.0, 1200.0),
            (9.6, 4000.0),
            (12.6, 5500.0),
            (62.0, 800.0),
            (68.1, 1200.0),
            (74.3, 4000.0),
            (77.2, 5500.0),
            (126.5, 800.0),
            (132.6, 1200.0),
            (138.0, 4000.0),
            (140.8, 5500.0),
            (190.3, 800.0),
        ];
        for (t, rpm) in expected {
            assert!(
                SCENARIO_1_TIMELINE.iter().any(|p| p.start_s == t),
                "{t} is a phase start"
            );
            let got = rpm_at(t);
            assert!(
                (got - rpm).abs() < 60.0,
                "at {t} s: {got} rpm, expected ≈ {rpm}"
            );
        }
        // The plateaus are held at their level once full load allows it.
        for (t, level) in [(6.0f64, 250.0), (72.0, 300.0), (136.0, 350.0)] {
            let k = (t / 0.01).round() as usize;
            let tau = samples[k].true_crankshaft_torque_nm;
            assert!((tau - level).abs() < 1e-6, "at {t} s: {tau}");
        }
        // Gear 3, lock-up closed and warm oil throughout.
        for s in &samples {
            assert_eq!(s.outputs.gear, 3);
            assert!(s.outputs.lockup_closed);
            assert!(k_to_degc(s.outputs.oil_temperature_k) >= 70.0);
        }
    }

    /// Every scenario, coupled (the first 150 s of the long ones): the energy balance closes
    /// to 1e-6 of the work, and each scenario does what it is for.
    #[test]
    fn every_scenario_runs_coupled_and_keeps_the_energy_balance() {
        // (scenario, start speed [m/s], seconds run)
        for (scenario, speed, seconds) in [
            (1, 6.7, 40.0),
            (2, 30.7, 30.0),
            (3, 4.32, 150.0),
            (4, 0.0, 150.0),
            (5, 0.0, 90.0),
            (6, 8.4, 80.0),
            (7, 0.0, 150.0),
        ] {
            let driveline = DrivelineParams {
                initial_vehicle_speed_m_s: speed,
                ..DrivelineParams::default()
            };
            let samples = run(
                scenario,
                EngineEcmParams::default(),
                driveline,
                0.01,
                seconds,
            )
            .unwrap_or_else(|e| panic!("scenario {scenario}: {e}"));
            let first = &samples[0];
            let scale = samples
                .iter()
                .map(|s| s.engine_work_j.abs().max(s.dissipated_j.abs()))
                .fold(1.0, f64::max);
            let worst = samples
                .iter()
                .map(|s| (s.engine_work_j - s.dissipated_j - (s.stored_j - first.stored_j)).abs())
                .fold(0.0, f64::max);
            assert!(
                worst < 1e-6 * scale,
                "scenario {scenario}: {worst} J of {scale} J"
            );
            let gears: std::collections::BTreeSet<i32> =
                samples.iter().map(|s| s.outputs.gear).collect();
            let opened = samples.iter().any(|s| !s.outputs.lockup_closed);
            let closed = samples.iter().any(|s| s.outputs.lockup_closed);
            match scenario {
                1 | 2 => assert_eq!(gears.len(), 1, "scenario {scenario}: {gears:?}"),
                // Scenario 3 is in its second gear after 150 s.
                3 => assert!(gears.len() >= 2, "scenario 3: {gears:?}"),
                4 | 5 => assert!(gears.len() >= 3, "scenario {scenario}: {gears:?}"),
                7 => assert!(opened && closed, "scenario 7 opens and closes the lock-up"),
                _ => {}
            }
        }
    }
}
