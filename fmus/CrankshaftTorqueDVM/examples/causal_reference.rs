//! The expected outputs of `CrankshaftTorqueDVM.fmu` on a recorded input signal, computed
//! with the chain library's causal form (`crankcheck::chain::run_causal`), for the Python
//! tests that run the packaged FMU through fmpy.
//!
//! ```text
//! cargo run --release -p crankshaft_torque_dvm --example causal_reference -- \
//!     --input in.csv --output expected.csv --resources DIR [name=value …]
//! ```
//!
//! `in.csv`: a `time` column and one column per FMU input (the FMU's interface names; `gear` an integer,
//! `lockupClosed` 0/1). `name=value` sets an FMU parameter by its name. The output has
//! `time` and one column per FMU output, every real printed so that it reads back exactly.

use crankcheck::chain::{ChainOutputs, RawSample, Tables, run_causal};
use crankcheck::params::ChainParameters;
use crankcheck::table::csv::{parse_converter, parse_loss_map, parse_residual};
use crankshaft_torque_dvm::variables as v;
use std::error::Error;
use std::path::{Path, PathBuf};

type Result<T> = std::result::Result<T, Box<dyn Error>>;

const INPUTS: [&str; 9] = [
    "wheelTorqueLeft",
    "wheelTorqueRight",
    "engineSpeed",
    "turbineSpeed",
    "gearboxOutputSpeed",
    "gear",
    "oilTemperature",
    "lockupClosed",
    "referenceTorque",
];

struct Options {
    input: PathBuf,
    output: PathBuf,
    resources: PathBuf,
    params: ChainParameters,
    tables: [String; 4],
}

fn parse_args() -> Result<Options> {
    let mut args = std::env::args().skip(1);
    let (mut input, mut output, mut resources) = (None, None, None);
    let mut params = ChainParameters::default();
    let mut tables = v::TABLE_FILES.map(str::to_owned);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--input" => input = args.next().map(PathBuf::from),
            "--output" => output = args.next().map(PathBuf::from),
            "--resources" => resources = args.next().map(PathBuf::from),
            setting => {
                let (name, value) = setting
                    .split_once('=')
                    .ok_or_else(|| format!("expected name=value, got {setting}"))?;
                set_parameter(&mut params, &mut tables, name, value)?;
            }
        }
    }
    Ok(Options {
        input: input.ok_or("--input missing")?,
        output: output.ok_or("--output missing")?,
        resources: resources.ok_or("--resources missing")?,
        params,
        tables,
    })
}

fn set_parameter(
    p: &mut ChainParameters,
    tables: &mut [String; 4],
    name: &str,
    value: &str,
) -> Result<()> {
    let variable = v::table()
        .into_iter()
        .find(|x| x.name == name)
        .ok_or_else(|| format!("no parameter {name}"))?;
    let vr = variable.value_reference;
    if let Some(slot) = v::real_parameter(p, vr) {
        *slot = value.parse()?;
        return Ok(());
    }
    let flag = || -> Result<bool> {
        match value {
            "1" | "true" => Ok(true),
            "0" | "false" => Ok(false),
            _ => Err(format!("{name}: expected a boolean, got {value}").into()),
        }
    };
    match vr {
        v::FILTER_ORDER => p.filter.order = value.parse()?,
        v::LOSS_MAX_ITERATIONS => p.loss_iteration.max_iterations = value.parse()?,
        v::GATE_GEAR => p.gate.gear = value.parse()?,
        v::COMPENSATE_ENGINE_INERTIA => p.compensate_engine_inertia = flag()?,
        v::COMPENSATE_RESIDUAL_LOSS => p.compensate_residual_loss = flag()?,
        vr if (v::TABLE_GEARBOX_LOSS..v::TABLE_GEARBOX_LOSS + 4).contains(&vr) => {
            tables[(vr - v::TABLE_GEARBOX_LOSS) as usize] = value.to_owned();
        }
        _ => return Err(format!("{name} is not a parameter").into()),
    }
    Ok(())
}

fn read_tables(dir: &Path, files: &[String; 4]) -> Result<Tables> {
    let read = |i: usize| -> Result<(String, String)> {
        let path = dir.join(&files[i]);
        let text =
            std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok((path.display().to_string(), text))
    };
    let (g, p, c, r) = (read(0)?, read(1)?, read(2)?, read(3)?);
    Ok(Tables {
        gearbox_loss: parse_loss_map(&g.0, &g.1)?,
        oil_pump_loss: parse_loss_map(&p.0, &p.1)?,
        converter: parse_converter(&c.0, &c.1)?,
        residual: parse_residual(&r.0, &r.1)?,
    })
}

fn read_samples(path: &Path) -> Result<Vec<RawSample>> {
    let mut reader = csv::Reader::from_path(path)?;
    let headers = reader.headers()?.clone();
    let column = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| format!("{}: no column {name}", path.display()))
    };
    let time = column("time")?;
    let c: Vec<usize> = INPUTS
        .iter()
        .map(|n| column(n))
        .collect::<std::result::Result<_, _>>()?;
    let mut samples = Vec::new();
    for (line, record) in reader.records().enumerate() {
        let record = record?;
        let real = |i: usize| -> Result<f64> {
            record[i]
                .trim()
                .parse::<f64>()
                .map_err(|e| format!("{} line {}: {e}", path.display(), line + 2).into())
        };
        samples.push(RawSample {
            time_s: real(time)?,
            wheel_torque_left_nm: real(c[0])?,
            wheel_torque_right_nm: real(c[1])?,
            engine_speed_rad_s: real(c[2])?,
            turbine_speed_rad_s: real(c[3])?,
            gearbox_output_speed_rad_s: real(c[4])?,
            gear: real(c[5])? as i32,
            oil_temperature_k: real(c[6])?,
            lockup_closed: real(c[7])? != 0.0,
            reference_torque_nm: real(c[8])?,
        });
    }
    Ok(samples)
}

const OUTPUTS: [&str; 19] = crankcheck::chain::OUTPUT_NAMES;

fn row(time: f64, o: &ChainOutputs) -> Vec<String> {
    let mut fields = vec![format!("{time:e}")];
    fields.extend(o.real_outputs().iter().map(|x| format!("{x:e}")));
    fields.extend(o.flag_outputs().map(|flag| u8::from(flag).to_string()));
    fields.push(o.stages.gearbox_loss_iterations.to_string());
    fields
}

fn main() -> Result<()> {
    let options = parse_args()?;
    let tables = read_tables(&options.resources, &options.tables)?;
    let samples = read_samples(&options.input)?;
    let outputs = run_causal(&options.params, &tables, &samples)?;
    let rows: Vec<(f64, ChainOutputs)> = samples.iter().map(|s| s.time_s).zip(outputs).collect();
    let mut writer = csv::Writer::from_path(&options.output)?;
    let mut header = vec!["time"];
    header.extend(OUTPUTS);
    writer.write_record(&header)?;
    for (time, outputs) in &rows {
        writer.write_record(row(*time, outputs))?;
    }
    writer.flush()?;
    Ok(())
}
