//! `crankcheck cosim DVM.fmu --log LOG --vehicle vehicle.toml`: a measurement log replayed
//! into the DVM FMU by the co-simulation master.
//!
//! The log is read by [`read_nominated`] (the nomination of `vehicle.toml`'s `[signals]` and
//! the conversion to SI: rpm → rad/s, °C → K, ms → s), and each nominated signal drives the
//! FMU input of the same name; the gear is set as an Integer and the lock-up flag as a
//! Boolean (non-zero = closed). The vehicle's parameters and table files become the FMU's
//! start values (`gearRatio[i]`, `gate.minOilTemperature` in K, `table.*` as absolute paths).
//!
//! The communication points are the log's samples: `t0 + n·h` with `h` the log's mean step,
//! from its first to its last sample (unless `--start-time`, `--stop-time` or `--step` say
//! otherwise; between samples the master samples the log like an input file). A log whose
//! steps differ from the mean by more than 1e-6·h is refused: resample it first.
//!
//! Vehicle settings the FMU has no parameter for are refused, naming the key, unless they
//! equal its fixed behaviour: `gate.settle_after_shift_s` 0.5 s, `gate.require_lockup_closed`
//! true, no `wheel_sensors.auto_zero_window_s`.

use std::path::{Path, PathBuf};

use crankcheck_cosim::cli::{CosimError, Supplied, fmu_input_names};
use crankcheck_cosim::input::InputTable;
use crankcheck_cosim::ssp::{Origin, Parameter, ParameterValue};

use super::error::InputError;
use super::log::{NominatedLog, mean_step, read_nominated};
use super::vehicle::{Input, Vehicle};
use crankcheck::params::{ChainParameters, Gate};

/// The largest deviation of a log's step from its mean, relative to the mean.
const UNEVEN_STEP: f64 = 1e-6;

/// Errors preparing a replay (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The log or the vehicle file is wrong.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The FMU could not be read.
    #[error(transparent)]
    Cosim(#[from] CosimError),
    /// The FMU or the vehicle does not fit a replay.
    #[error("{path}: {message}")]
    Refused {
        /// The file at fault.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// A log prepared for the master: the start values and the input table, and the log's
/// experiment.
#[derive(Debug, Clone)]
pub struct Replay {
    /// Parameters, inputs and the files they came from.
    pub supplied: Supplied,
    /// The log's first sample time \[s\].
    pub start_s: f64,
    /// The log's last sample time \[s\].
    pub stop_s: f64,
    /// The log's mean step \[s\].
    pub step_s: f64,
}

/// Reads `log` with `vehicle`'s nomination and maps both onto the DVM FMU at `fmu`.
pub fn prepare(fmu: &Path, log: &Path, vehicle: &Path) -> Result<Replay, ReplayError> {
    let is_fmu = fmu
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fmu"))
        || fmu.join("modelDescription.xml").is_file();
    if !is_fmu {
        return Err(ReplayError::Refused {
            path: fmu.to_path_buf(),
            message: "--log replays a log into the DVM FMU: give CrankshaftTorqueDVM.fmu, not a \
                      system (drive a system's inputs with --input)"
                .to_string(),
        });
    }
    check_dvm_inputs(fmu)?;
    let vehicle = Vehicle::load(vehicle)?;
    check_fixed_behaviour(&vehicle)?;
    let log = read_nominated(log, &vehicle)?;
    let step_s = even_step(&log)?;
    let time = log.time_s();
    let mut read = vec![vehicle.path.clone(), log.path.clone()];
    read.extend(table_paths(&vehicle).into_iter().map(|(_, path)| path));
    Ok(Replay {
        start_s: time[0],
        stop_s: time[time.len() - 1],
        step_s,
        supplied: Supplied {
            parameters: start_values(&vehicle)?,
            inputs: vec![input_table(&log)],
            read,
        },
    })
}

/// Refuses an FMU whose inputs are not the DVM's (the `[signals]` names without `time`).
fn check_dvm_inputs(fmu: &Path) -> Result<(), ReplayError> {
    let mut found = fmu_input_names(fmu)?;
    let mut wanted: Vec<String> = Input::ALL[1..]
        .iter()
        .map(|i| i.name().to_string())
        .collect();
    found.sort();
    wanted.sort();
    if found == wanted {
        return Ok(());
    }
    Err(ReplayError::Refused {
        path: fmu.to_path_buf(),
        message: format!(
            "--log drives the inputs of the DVM FMU ({}), but this FMU's inputs are [{}]",
            wanted.join(", "),
            found.join(", ")
        ),
    })
}

/// Refuses vehicle settings the FMU cannot take: it has no parameter for them and behaves
/// as the method's defaults (no auto-zero, 0.5 s settling, lock-up required).
fn check_fixed_behaviour(vehicle: &Vehicle) -> Result<(), ReplayError> {
    let fixed = Gate::default();
    let gate = &vehicle.parameters.gate;
    let refused = |key: &str, value: String, fmu: String| ReplayError::Refused {
        path: vehicle.path.clone(),
        message: format!(
            "{key} = {value}: the DVM FMU has no parameter for it (fixed at {fmu}); \
             remove the key or set it to that value"
        ),
    };
    if gate.settle_after_shift_s != fixed.settle_after_shift_s {
        return Err(refused(
            "gate.settle_after_shift_s",
            gate.settle_after_shift_s.to_string(),
            fixed.settle_after_shift_s.to_string(),
        ));
    }
    if gate.require_lockup_closed != fixed.require_lockup_closed {
        return Err(refused(
            "gate.require_lockup_closed",
            gate.require_lockup_closed.to_string(),
            fixed.require_lockup_closed.to_string(),
        ));
    }
    if let Some((start_s, end_s)) = vehicle.auto_zero_window_s {
        return Err(refused(
            "wheel_sensors.auto_zero_window_s",
            format!("[{start_s}, {end_s}]"),
            "offset_left_Nm/offset_right_Nm, no auto-zero".to_string(),
        ));
    }
    Ok(())
}

/// The log's mean step \[s\]; a log whose steps vary by more than [`UNEVEN_STEP`] of it is
/// refused, naming the line of the worst step.
fn even_step(log: &NominatedLog) -> Result<f64, ReplayError> {
    let time = log.time_s();
    let step_s = mean_step(time);
    let worst = time
        .windows(2)
        .map(|pair| ((pair[1] - pair[0]) - step_s).abs())
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1));
    match worst {
        Some((k, deviation_s)) if deviation_s > UNEVEN_STEP * step_s => {
            Err(ReplayError::Input(InputError::Line {
                path: log.path.clone(),
                line: log.first_data_line + k as u64 + 1,
                message: format!(
                    "the step {} s → {} s differs from the log's mean step {step_s} s by \
                     {deviation_s:.3e} s: the FMU is replayed at the log's samples, so the \
                     log must be evenly sampled (resample it first)",
                    time[k],
                    time[k + 1]
                ),
            }))
        }
        _ => Ok(step_s),
    }
}

/// The input table: one column per DVM input, named like it, in SI units.
fn input_table(log: &NominatedLog) -> InputTable {
    InputTable {
        path: log.path.clone(),
        time: log.time_s().to_vec(),
        columns: Input::ALL[1..]
            .iter()
            .map(|&input| (input.name().to_string(), log.get(input).to_vec()))
            .collect(),
        texts: Vec::new(),
    }
}

/// The four table files with their FMU parameter names (paths as the vehicle resolved them).
fn table_paths(vehicle: &Vehicle) -> [(&'static str, PathBuf); 4] {
    let t = &vehicle.tables;
    [
        ("table.gearboxLoss", t.gearbox_loss.clone()),
        ("table.oilPumpLoss", t.oil_pump_loss.clone()),
        ("table.converter", t.converter.clone()),
        ("table.residualLoss", t.residual_loss.clone()),
    ]
}

/// The FMU's start values from the vehicle: every chain parameter under its FMU name (units
/// of the FMU: K for the oil temperature) and the table files as absolute paths.
fn start_values(vehicle: &Vehicle) -> Result<Vec<Parameter>, ReplayError> {
    let p: &ChainParameters = &vehicle.parameters;
    if p.inertia.gearbox_per_gear_kgm2.is_some() {
        return Err(ReplayError::Refused {
            path: vehicle.path.clone(),
            message: "per-gear gearbox inertias: the DVM FMU has one `inertia.gearbox`".into(),
        });
    }
    let real = |name: &str, v: f64| (name.to_string(), ParameterValue::Real(v));
    let mut values = vec![
        real("wheelSign.left", p.wheel.sign_left),
        real("wheelSign.right", p.wheel.sign_right),
        real("wheelGain.left", p.wheel.gain_left),
        real("wheelGain.right", p.wheel.gain_right),
        real("wheelOffset.left", p.wheel.offset_left_nm),
        real("wheelOffset.right", p.wheel.offset_right_nm),
        real("finalDriveRatio", p.final_drive_ratio),
        real("finalDriveEfficiency", p.final_drive_efficiency),
        real("inertia.output", p.inertia.output_kgm2),
        real("inertia.gearbox", p.inertia.gearbox_kgm2),
        real("inertia.converter", p.inertia.converter_kgm2),
        real("inertia.engine", p.inertia.engine_kgm2),
        real("filter.cutoffFrequency", p.filter.cutoff_hz),
        real("lossIteration.tolerance", p.loss_iteration.tolerance_nm),
        real("tolerance", p.tolerance),
        real("toleranceAbsolute", p.tolerance_absolute_nm),
        real("referenceDelay", p.reference_delay_s),
        real("gate.minOilTemperature", p.gate.min_oil_temperature_k),
    ];
    let integer =
        |name: &str, v: i64, key: &str| -> Result<(String, ParameterValue), ReplayError> {
            let v = i32::try_from(v).map_err(|_| ReplayError::Refused {
                path: vehicle.path.clone(),
                message: format!("{key} = {v}: out of the FMU's Integer range"),
            })?;
            Ok((name.to_string(), ParameterValue::Integer(v)))
        };
    values.push(integer(
        "filter.order",
        p.filter.order as i64,
        "filter.order",
    )?);
    values.push(integer(
        "lossIteration.maxIterations",
        i64::from(p.loss_iteration.max_iterations),
        "loss_iteration.max_iterations",
    )?);
    values.push(integer("gate.gear", i64::from(p.gate.gear), "gate.gear")?);
    values.push((
        "compensateEngineInertia".into(),
        ParameterValue::Boolean(p.compensate_engine_inertia),
    ));
    values.push((
        "compensateResidualLoss".into(),
        ParameterValue::Boolean(p.compensate_residual_loss),
    ));
    for (i, ratio) in p.gear_ratios.iter().enumerate() {
        values.push(real(&format!("gearRatio[{}]", i + 1), *ratio));
    }
    for (name, path) in table_paths(vehicle) {
        let absolute = std::fs::canonicalize(&path).map_err(|source| InputError::Read {
            path: path.clone(),
            source,
        })?;
        let text = absolute.to_str().ok_or_else(|| ReplayError::Refused {
            path: absolute.clone(),
            message: format!("{name}: the path is not valid UTF-8"),
        })?;
        values.push((name.to_string(), ParameterValue::String(text.to_string())));
    }
    let origin = Origin {
        file: vehicle.path.clone(),
        line: 0,
    };
    Ok(values
        .into_iter()
        .map(|(name, value)| Parameter {
            name,
            value,
            unit: None,
            origin: origin.clone(),
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The repository's root (the example log and vehicle, the model descriptions).
    fn root() -> &'static Path {
        Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
    }

    /// The DVM's model description as an unpacked FMU folder (the replay reads only that).
    fn dvm_folder(dir: &Path) -> PathBuf {
        let fmu = dir.join("CrankshaftTorqueDVM");
        std::fs::create_dir(&fmu).unwrap();
        std::fs::copy(
            root().join("modelDescription/CrankshaftTorqueDVM.xml"),
            fmu.join("modelDescription.xml"),
        )
        .unwrap();
        fmu
    }

    fn value<'a>(replay: &'a Replay, name: &str) -> &'a ParameterValue {
        let found: Vec<_> = replay
            .supplied
            .parameters
            .iter()
            .filter(|p| p.name == name)
            .collect();
        assert_eq!(found.len(), 1, "{name}");
        &found[0].value
    }

    #[test]
    fn the_example_log_maps_onto_the_dvm_inputs_and_parameters() {
        let dir = tempfile::tempdir().unwrap();
        let replay = prepare(
            &dvm_folder(dir.path()),
            &root().join("examples/logs/thesis_3rd_gear.csv"),
            &root().join("examples/vehicle/vehicle.toml"),
        )
        .unwrap();
        // The log: 11189 samples 0.00 … 111.88 s every 10 ms.
        assert_eq!((replay.start_s, replay.stop_s), (0.0, 111.88));
        assert!((replay.step_s - 0.01).abs() < 1e-15, "{}", replay.step_s);
        // Its first row, converted by hand: 1200.56 rpm, 82.00 °C, gear 3, lock-up 1.
        let table = &replay.supplied.inputs[0];
        let first = |name: &str| {
            let column = table.columns.iter().find(|(n, _)| n == name).unwrap();
            column.1[0]
        };
        assert_eq!(first("engineSpeed"), 1200.56 * std::f64::consts::PI / 30.0);
        assert_eq!(first("oilTemperature"), 82.0 + 273.15);
        assert_eq!(first("wheelTorqueRight"), -143.43);
        assert_eq!((first("gear"), first("lockupClosed")), (3.0, 1.0));
        assert_eq!(table.columns.len(), 9);
        // The vehicle: 70 °C in K, the 3rd gear's ratio, types of the FMU's variables.
        assert_eq!(
            value(&replay, "gate.minOilTemperature"),
            &ParameterValue::Real(343.15)
        );
        assert_eq!(value(&replay, "gearRatio[3]"), &ParameterValue::Real(1.95));
        assert_eq!(
            value(&replay, "wheelSign.right"),
            &ParameterValue::Real(-1.0)
        );
        assert_eq!(value(&replay, "filter.order"), &ParameterValue::Integer(2));
        assert_eq!(value(&replay, "gate.gear"), &ParameterValue::Integer(3));
        assert_eq!(
            value(&replay, "compensateResidualLoss"),
            &ParameterValue::Boolean(true)
        );
        let ParameterValue::String(table) = value(&replay, "table.gearboxLoss") else {
            panic!("table.gearboxLoss is not a String");
        };
        assert!(Path::new(table).is_absolute() && Path::new(table).is_file());
        assert!(table.ends_with("gearbox_loss.csv"));
    }
}
