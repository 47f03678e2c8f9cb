//! A 1→2 upshift with the converter open, then the lock-up clutch closing, on the driveline
//! model: prints `docs/plant/upshift_1_2.csv` (plotted by `docs/plant/plot_upshift.py`).
//!
//! `cargo run -p crankcheck-plant --example upshift > docs/plant/upshift_1_2.csv`

use crankcheck_plant::driveline::{Driveline, DrivelineInputs, DrivelineParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = DrivelineParams {
        initial_vehicle_speed_m_s: 4.0,
        ..DrivelineParams::default()
    };
    let engine_torque_nm = 200.0;
    let command = |t: f64, intervention: f64| DrivelineInputs {
        true_crankshaft_torque_nm: engine_torque_nm - intervention,
        gear_request: if t < 1.0 { 1 } else { 2 },
        lockup_command: t >= 3.0,
        brake_torque_nm: 0.0,
    };
    let mut plant = Driveline::new(params, 0.0, command(0.0, 0.0))?;
    println!(
        "time_s,gear,shift_phase,engine_speed_rpm,turbine_speed_rpm,output_speed_x_i2_rpm,\
         crankshaft_torque_Nm,turbine_torque_Nm,lockup_torque_Nm,gearbox_output_torque_Nm,\
         wheel_torque_Nm,intervention_Nm,lockup_closed"
    );
    let rpm = 60.0 / (2.0 * std::f64::consts::PI);
    let step_s = 0.005;
    for k in 0..=1200 {
        let t = f64::from(k) * step_s;
        let o = plant.outputs();
        let n = &o.internals;
        println!(
            "{t:.3},{},{},{:.2},{:.2},{:.2},{:.3},{:.3},{:.3},{:.3},{:.3},{:.3},{}",
            o.gear,
            o.shift_phase,
            o.engine_speed_rad_s * rpm,
            o.turbine_speed_rad_s * rpm,
            o.gearbox_output_speed_rad_s * plant.params().gear_ratios[1] * rpm,
            engine_torque_nm - o.torque_intervention_nm,
            n.converter_turbine_torque_nm,
            n.lockup_torque_nm,
            n.gearbox_output_torque_nm,
            n.wheel_torque_nm,
            o.torque_intervention_nm,
            u8::from(o.lockup_closed),
        );
        plant.do_step(command(t, o.torque_intervention_nm), step_s)?;
    }
    Ok(())
}
