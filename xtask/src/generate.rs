//! `cargo xtask gen …`: regenerates committed data files from their formulas.
//!
//! - `gen vehicle`: the demo vehicle's nominal residual loss table
//!   `examples/vehicle/residual_loss.csv` from `crankcheck_plant::vehicle_data`.
//! - `gen rig`: the DVM's gearbox loss, oil pump loss and converter tables
//!   `examples/vehicle/{gearbox_loss,oil_pump_loss,converter}.csv`, measured from the plant's
//!   loss and converter models by the simulated supplier rig of `crankcheck_plant::rig`
//!   (default rig, nominal plant, fixed seed).
//! - `gen plant-refs`: the plant FMUs' reference results, computed with the plant models in
//!   Rust the way `fmpy.simulate_fmu` drives the FMUs (inputs set at `t_k` from `<Name>_in.csv`,
//!   then `doStep(t_k, h)`, outputs recorded at `t_{k+1}` before the next inputs are set):
//!   `fmus/DriverScenario/DriverScenario_ref.csv` (scenario 1, 0–190.3 s, h = 0.1 s);
//!   `fmus/EngineEcm/EngineEcm_{in,ref}.csv` and `fmus/Driveline/Driveline_{in,ref}.csv`
//!   (0–20 s, h = 0.01 s; the inputs are those of the coupled run of all three plants in
//!   scenario 1, default parameters).
//! - `gen example-log`: the example measurement log (see `example_log.rs`).
//! - `gen model-descriptions`: `modelDescription/<modelIdentifier>.xml` of every FMU, written
//!   by the export layer from the FMU's variable table and metadata (`fmus/<Name>/src/
//!   variables.rs`), through each FMU crate's own test (which, without the switch, fails
//!   while the committed file differs).

use anyhow::{Context, Result, bail};
use clap::Subcommand;
use crankcheck_fmi2_export::model_description;
use crankcheck_plant::coupled;
use crankcheck_plant::driveline::{Driveline, DrivelineInputs, DrivelineOutputs, DrivelineParams};
use crankcheck_plant::driver::Scenario;
use crankcheck_plant::engine_ecm::{EngineEcm, EngineEcmInputs, EngineEcmParams};
use crankcheck_plant::{rig, vehicle_data};
use std::fmt::Write as _;
use std::path::Path;

#[derive(Subcommand)]
pub enum What {
    /// examples/vehicle/residual_loss.csv, from the demo vehicle's formulas.
    Vehicle,
    /// examples/vehicle/{gearbox_loss,oil_pump_loss,converter}.csv, measured by the simulated rig.
    Rig,
    /// fmus/<Name>/<Name>_ref.csv and <Name>_in.csv of the plant FMUs, from the plant models.
    PlantRefs,
    /// examples/logs/thesis_3rd_gear.csv, by the quasi-static forward calculation of xtask/src/example_log.rs.
    ExampleLog,
    /// modelDescription/<Name>.xml of every FMU, from its variable table (fmus/<Name>/src/variables.rs).
    ModelDescriptions,
}

pub fn run(what: What) -> Result<()> {
    match what {
        What::Vehicle => vehicle(),
        What::Rig => rig(),
        What::PlantRefs => plant_refs(),
        What::ExampleLog => crate::example_log::run(),
        What::ModelDescriptions => model_descriptions(),
    }
}

/// Writes `modelDescription/<Name>.xml` of every FMU crate `fmus/<Name>/`: runs the crate's
/// own test `the_committed_model_description…` with
/// [`model_description::WRITE_ENV`]` = 1`, which writes the file from the crate's variable
/// table. Each crate is built on its own: every FMU crate exports the same `fmi2*` C symbols,
/// so one program linking two of them does not link.
fn model_descriptions() -> Result<()> {
    let root = crate::util::root();
    let python = crate::test::venv()?;
    let bindgen = crate::test::bindgen_env(&python)?;
    let mut names: Vec<String> = std::fs::read_dir(root.join("fmus"))
        .context("listing fmus/")?
        .filter_map(|entry| entry.ok())
        .filter(|entry| entry.path().join("Cargo.toml").is_file())
        .map(|entry| entry.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for name in &names {
        let mut test = crate::util::cargo();
        test.arg("test")
            .arg("--manifest-path")
            .arg(root.join("fmus").join(name).join("Cargo.toml"))
            .args([
                "--lib",
                "--locked",
                "--quiet",
                "the_committed_model_description",
            ])
            .env(model_description::WRITE_ENV, "1")
            .envs(bindgen.iter().cloned());
        crate::util::run(test)?;
        let path = root.join("modelDescription").join(format!("{name}.xml"));
        if !path.is_file() {
            bail!(
                "fmus/{name} wrote no {}: its variables.rs needs the test \
                 `the_committed_model_description_is_the_one_the_table_gives`",
                path.display()
            );
        }
        eprintln!("xtask: {} is its variable table's", path.display());
    }
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent)
            .with_context(|| format!("creating {}", parent.display()))?;
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    eprintln!("xtask: wrote {}", path.display());
    Ok(())
}

/// Writes the residual loss table; the other three tables are the rig's ([`rig`]).
fn vehicle() -> Result<()> {
    let root = crate::util::root();
    write(
        &root.join("examples/vehicle/residual_loss.csv"),
        &vehicle_data::residual_loss_csv(),
    )
}

/// Writes the tables the simulated rig measures on the nominal plant.
fn rig() -> Result<()> {
    let root = crate::util::root();
    for (name, text) in rig::nominal_tables() {
        write(&root.join("examples/vehicle").join(name), &text)?;
    }
    Ok(())
}

/// Reference step and duration of the EngineEcm and Driveline references.
const PLANT_STEP_S: f64 = 0.01;
const PLANT_STOP_S: f64 = 20.0;
/// Reference step of the DriverScenario reference.
const DRIVER_STEP_S: f64 = 0.1;

fn time_at(k: u64, step_s: f64) -> f64 {
    k as f64 * step_s
}

fn bit(value: bool) -> u8 {
    u8::from(value)
}

fn plant_refs() -> Result<()> {
    let root = crate::util::root();
    let fmus = root.join("fmus");

    // DriverScenario: no inputs; outputs at t_k are the schedule at t_k.
    let scenario = Scenario::new(1)?;
    let steps = (scenario.duration_s() / DRIVER_STEP_S).round() as u64;
    let mut text = String::from("time,torqueRequest,gearRequest,lockupCommand\n");
    for k in 0..=steps {
        let t = time_at(k, DRIVER_STEP_S);
        let c = scenario.commands(t);
        writeln!(
            text,
            "{t},{},{},{}",
            c.torque_request_nm,
            c.gear_request,
            bit(c.lockup_command)
        )?;
    }
    write(&fmus.join("DriverScenario/DriverScenario_ref.csv"), &text)?;

    // The inputs of the other two: the coupled run of scenario 1.
    let samples = coupled::run(
        1,
        EngineEcmParams::default(),
        DrivelineParams::default(),
        PLANT_STEP_S,
        PLANT_STOP_S,
    )?;
    // The coupled run shifts no gear, so the gearbox control requests no torque intervention.
    let mut ecm_in = String::from("time,torqueRequest,engineSpeed,torqueIntervention\n");
    let mut driveline_in =
        String::from("time,trueCrankshaftTorque,gearRequest,lockupCommand,brakeTorque\n");
    for (k, s) in samples.iter().enumerate() {
        let t = time_at(k as u64, PLANT_STEP_S);
        writeln!(
            ecm_in,
            "{t},{},{},0",
            s.torque_request_nm, s.outputs.engine_speed_rad_s
        )?;
        writeln!(
            driveline_in,
            "{t},{},{},{},{}",
            s.true_crankshaft_torque_nm,
            s.gear_request,
            bit(s.lockup_command),
            s.brake_torque_nm
        )?;
    }
    write(&fmus.join("EngineEcm/EngineEcm_in.csv"), &ecm_in)?;
    write(&fmus.join("Driveline/Driveline_in.csv"), &driveline_in)?;

    // EngineEcm replayed from its inputs.
    let ecm_inputs: Vec<EngineEcmInputs> = samples
        .iter()
        .map(|s| EngineEcmInputs {
            torque_request_nm: s.torque_request_nm,
            engine_speed_rad_s: s.outputs.engine_speed_rad_s,
            torque_intervention_nm: 0.0,
        })
        .collect();
    let mut ecm = EngineEcm::new(EngineEcmParams::default(), 0.0, ecm_inputs[0])?;
    let mut text = String::from("time,trueCrankshaftTorque,referenceTorque\n");
    for (k, inputs) in ecm_inputs.iter().enumerate() {
        let t = time_at(k as u64, PLANT_STEP_S);
        writeln!(
            text,
            "{t},{},{}",
            ecm.true_crankshaft_torque_nm(),
            ecm.reference_torque_nm()
        )?;
        if k + 1 < ecm_inputs.len() {
            ecm.do_step(*inputs, time_at(k as u64 + 1, PLANT_STEP_S) - t)?;
        }
    }
    write(&fmus.join("EngineEcm/EngineEcm_ref.csv"), &text)?;

    // Driveline replayed from its inputs; the direct-feedthrough outputs are recorded with the
    // inputs last set (those of the step that just ended), as fmpy records them.
    let driveline_inputs: Vec<DrivelineInputs> = samples
        .iter()
        .map(|s| DrivelineInputs {
            true_crankshaft_torque_nm: s.true_crankshaft_torque_nm,
            gear_request: s.gear_request,
            lockup_command: s.lockup_command,
            brake_torque_nm: s.brake_torque_nm,
        })
        .collect();
    let mut plant = Driveline::new(DrivelineParams::default(), 0.0, driveline_inputs[0])?;
    let mut text = String::from(DRIVELINE_HEADER);
    text.push('\n');
    let mut held = driveline_inputs[0];
    for (k, inputs) in driveline_inputs.iter().enumerate() {
        let t = time_at(k as u64, PLANT_STEP_S);
        driveline_row(
            &mut text,
            t,
            &plant.outputs_with(held.true_crankshaft_torque_nm),
        )?;
        if k + 1 < driveline_inputs.len() {
            plant.do_step(*inputs, time_at(k as u64 + 1, PLANT_STEP_S) - t)?;
            held = *inputs;
        }
    }
    write(&fmus.join("Driveline/Driveline_ref.csv"), &text)?;
    Ok(())
}

/// The Driveline's outputs in the order of its variable table.
const DRIVELINE_HEADER: &str = "time,wheelTorqueLeft,wheelTorqueRight,engineSpeed,turbineSpeed,\
gearboxOutputSpeed,gear,oilTemperature,lockupClosed,vehicleSpeed,trueEngineAcceleration,\
trueOilPumpInputTorque,trueOilPumpLoss,trueGearboxInputTorque,trueGearboxLoss,\
trueGearboxOutputTorque,trueWheelTorque,trueTableClamped";

fn driveline_row(text: &mut String, t: f64, o: &DrivelineOutputs) -> Result<()> {
    let i = &o.internals;
    writeln!(
        text,
        "{t},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        o.wheel_torque_left_nm,
        o.wheel_torque_right_nm,
        o.engine_speed_rad_s,
        o.turbine_speed_rad_s,
        o.gearbox_output_speed_rad_s,
        o.gear,
        o.oil_temperature_k,
        bit(o.lockup_closed),
        o.vehicle_speed_m_s,
        i.engine_acceleration_rad_s2,
        o.oil_pump_input_torque_nm,
        i.pump_drive_torque_nm,
        i.gearbox_input_torque_nm,
        o.gearbox_loss_nm,
        i.gearbox_output_torque_nm,
        i.wheel_torque_nm,
        0
    )?;
    Ok(())
}
