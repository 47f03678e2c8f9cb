//! Finds the phase start times of scenario 1 (`driver::SCENARIO_1_TIMELINE`): runs the engine
//! and the driveline of the nominal car in 3rd gear with the lock-up clutch closed, switching
//! each phase when the engine speed crosses the threshold it ends at (plateau and full load:
//! 4000 and 5500 rpm; coast-down: 800 rpm; back to cruise: 1200 rpm), and prints the start
//! times rounded up to 0.1 s.
//!
//! `cargo run -p crankcheck-plant --example scenario_1_timing`

use crankcheck_plant::driveline::{Driveline, DrivelineInputs, DrivelineParams};
use crankcheck_plant::driver::SCENARIO_1_TIMELINE;
use crankcheck_plant::engine_ecm::{EngineEcm, EngineEcmInputs, EngineEcmParams};
use crankcheck_plant::rad_s_to_rpm;

/// Whether phase `index` of the timeline has ended at `rpm` (the next one starts).
fn ended(index: usize, rpm: f64) -> bool {
    match SCENARIO_1_TIMELINE[index].label {
        l if l.contains("plateau") => rpm >= 4000.0,
        l if l.contains("full load") => rpm >= 5500.0,
        l if l.contains("coast-down") => rpm <= 800.0,
        l if l.contains("back to") => rpm >= 1200.0,
        _ => false,
    }
}

fn inputs(torque_nm: f64) -> DrivelineInputs {
    DrivelineInputs {
        true_crankshaft_torque_nm: torque_nm,
        gear_request: 3,
        lockup_command: true,
        brake_torque_nm: 0.0,
    }
}

/// One communication step of both plants under `request`.
fn step(
    ecm: &mut EngineEcm,
    plant: &mut Driveline,
    request: f64,
    step_s: f64,
) -> Result<(), Box<dyn std::error::Error>> {
    let torque = ecm.true_crankshaft_torque_nm();
    let engine_speed = plant.outputs().engine_speed_rad_s;
    ecm.do_step(
        EngineEcmInputs {
            torque_request_nm: request,
            engine_speed_rad_s: engine_speed,
            torque_intervention_nm: 0.0,
        },
        step_s,
    )?;
    plant.do_step(inputs(torque), step_s)?;
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let step_s = 0.01;
    let params = DrivelineParams::default();
    let speed = params.initial_vehicle_speed_m_s / params.tyre_radius_m
        * params.gear_ratios[2]
        * params.final_drive_ratio;
    let first = SCENARIO_1_TIMELINE[0];
    let mut ecm = EngineEcm::new(
        EngineEcmParams::default(),
        0.0,
        EngineEcmInputs {
            torque_request_nm: first.torque_nm,
            engine_speed_rad_s: speed,
            torque_intervention_nm: 0.0,
        },
    )?;
    let mut plant = Driveline::new(params, 0.0, inputs(ecm.true_crankshaft_torque_nm()))?;
    // The first phase lasts as long as in the timeline; then each ends on its threshold.
    let mut starts = vec![0.0, SCENARIO_1_TIMELINE[1].start_s];
    let mut k = (SCENARIO_1_TIMELINE[1].start_s / step_s).round() as u64;
    for _ in 0..k {
        step(&mut ecm, &mut plant, first.torque_nm, step_s)?;
    }
    let (mut index, mut held) = (1, first.torque_nm);
    while index + 1 < SCENARIO_1_TIMELINE.len() {
        let t = k as f64 * step_s;
        let phase = SCENARIO_1_TIMELINE[index];
        let start = starts.last().copied().unwrap_or(0.0);
        let rpm = rad_s_to_rpm(plant.outputs().engine_speed_rad_s);
        if t - start > phase.ramp_s && ended(index, rpm) {
            held = phase.torque_nm;
            index += 1;
            starts.push((t * 10.0).ceil() / 10.0);
            continue;
        }
        let u = if phase.ramp_s > 0.0 {
            ((t - start) / phase.ramp_s).min(1.0)
        } else {
            1.0
        };
        step(
            &mut ecm,
            &mut plant,
            held + (phase.torque_nm - held) * u,
            step_s,
        )?;
        k += 1;
    }
    for (phase, start) in SCENARIO_1_TIMELINE.iter().zip(&starts) {
        println!("{start:>7.1} s  {}", phase.label);
    }
    Ok(())
}
