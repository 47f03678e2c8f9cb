//! Runs the packaged `CrankshaftTorqueDVM.fmu` through a third-party importer, the `fmi`
//! crate (FMI 2.0 Co-Simulation bindings generated from the standard's headers), for the
//! Python tests: sets the inputs of each row of `in.csv`, reads the outputs, then
//! `fmi2DoStep(t_k, t_(k+1) − t_k)`.
//!
//! ```text
//! cargo run --release -p crankshaft_torque_dvm --example fmi_crate_import -- \
//!     CrankshaftTorqueDVM.fmu in.csv out.csv
//! ```
//!
//! `in.csv` as for `causal_reference`; `out.csv`: `time,crankshaftTorque,torque.gearboxInput,
//! referenceTorqueFiltered,inputValid`.

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use std::error::Error;

type Result<T> = std::result::Result<T, Box<dyn Error>>;

const REALS: [(&str, u32); 7] = [
    ("wheelTorqueLeft", 1),
    ("wheelTorqueRight", 2),
    ("engineSpeed", 3),
    ("turbineSpeed", 4),
    ("gearboxOutputSpeed", 5),
    ("oilTemperature", 6),
    ("referenceTorque", 7),
];
const GEAR: u32 = 8;
const LOCKUP: u32 = 9;
const OUTPUTS: [u32; 3] = [100, 103, 111];
const INPUT_VALID: u32 = 117;

fn check<T, E: std::fmt::Debug>(what: &str, result: std::result::Result<T, E>) -> Result<T> {
    result.map_err(|e| format!("{what}: {e:?}").into())
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [fmu, input, output] = args.as_slice() else {
        return Err("usage: fmi_crate_import FMU IN.csv OUT.csv".into());
    };
    let import: Fmi2Import = fmi::import::from_path(fmu)?;
    let mut instance = import.instantiate_cs("dvm", false, true)?;
    check("setup", instance.setup_experiment(None, 0.0, None))?;
    check("enter", instance.enter_initialization_mode())?;
    check("exit", instance.exit_initialization_mode())?;

    let mut reader = csv::Reader::from_path(input)?;
    let headers = reader.headers()?.clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or(format!("no column {name}"))
    };
    let time_column = column("time")?;
    let real_columns: Vec<usize> = REALS
        .iter()
        .map(|(n, _)| column(n))
        .collect::<std::result::Result<_, _>>()?;
    let (gear_column, lockup_column) = (column("gear")?, column("lockupClosed")?);
    let rows: Vec<csv::StringRecord> = reader.records().collect::<std::result::Result<_, _>>()?;
    let number =
        |row: &csv::StringRecord, i: usize| -> Result<f64> { Ok(row[i].trim().parse::<f64>()?) };

    let mut writer = csv::Writer::from_path(output)?;
    writer.write_record([
        "time",
        "crankshaftTorque",
        "torque.gearboxInput",
        "referenceTorqueFiltered",
        "inputValid",
    ])?;
    for (k, row) in rows.iter().enumerate() {
        let t = number(row, time_column)?;
        let values: Vec<f64> = real_columns
            .iter()
            .map(|&i| number(row, i))
            .collect::<Result<_>>()?;
        let vrs: Vec<u32> = REALS.iter().map(|(_, vr)| *vr).collect();
        check("set real", instance.set_real(&vrs, &values))?;
        check(
            "set gear",
            instance.set_integer(&[GEAR], &[number(row, gear_column)? as i32]),
        )?;
        check(
            "set lockup",
            instance.set_boolean(&[LOCKUP], &[i32::from(number(row, lockup_column)? != 0.0)]),
        )?;
        let mut outputs = [0.0; 3];
        check("get real", instance.get_real(&OUTPUTS, &mut outputs))?;
        let mut valid = [0];
        check(
            "get boolean",
            instance.get_boolean(&[INPUT_VALID], &mut valid),
        )?;
        let next = match rows.get(k + 1) {
            Some(next) => number(next, time_column)?,
            None => t + 0.01,
        };
        check("do step", instance.do_step(t, next - t, true))?;
        let mut record = vec![format!("{t:e}")];
        record.extend(outputs.iter().map(|x| format!("{x:e}")));
        record.push(valid[0].to_string());
        writer.write_record(&record)?;
    }
    writer.flush()?;
    check("terminate", instance.terminate())?;
    Ok(())
}
