//! The demo's second part: the DVM across the car's operating range, measured against the
//! truth in the plant's scenarios 3–7 (every gear, shifts, an open converter, WLTC).
//!
//! For each scenario the nominal system `examples/thesis/thesis.ssd` is rewritten with the
//! driver's `scenario`, the car's starting speed and the scenario's duration, packed as an SSP
//! archive, co-simulated (`crankcheck cosim`, 10 ms) and verified (`crankcheck verify`) with
//! the vehicle the nominal run calibrated. Every sample is then sorted by the car's state as
//! the plant reports it (engaged gear, lock-up clutch locked or not, a shift in progress or
//! not) and the DVM's crankshaft torque is compared with the true one (through the same
//! zero-phase filter): the mean and RMS error over all samples of that state and over those
//! the DVM evaluates. Nothing here is a promise: the figures are reported as measured.

use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

/// Communication step of the scenario runs [s].
const STEP_S: f64 = 0.01;

/// One scenario of the second part.
struct Scenario {
    number: i32,
    title: &'static str,
    /// `initialVehicleSpeed` [m/s]: the speed the scenario starts from.
    start_speed_m_s: f64,
    duration_s: f64,
}

const SCENARIOS: [Scenario; 5] = [
    Scenario {
        number: 3,
        title: "thesis test in gears 2-6, lock-up closed",
        start_speed_m_s: 4.32,
        duration_s: 1300.0,
    },
    Scenario {
        number: 4,
        title: "WLTC class 3b, closed-loop driver",
        start_speed_m_s: 0.0,
        duration_s: 1800.0,
    },
    Scenario {
        number: 5,
        title: "launches at 30/60/90 % pedal with 1-2-3-4 upshifts",
        start_speed_m_s: 0.0,
        duration_s: 90.0,
    },
    Scenario {
        number: 6,
        title: "tip-ins and tip-outs in 3rd and 5th",
        start_speed_m_s: 8.4,
        duration_s: 80.0,
    },
    Scenario {
        number: 7,
        title: "coast-downs with fuel-cut re-entry and lock-up opening",
        start_speed_m_s: 0.0,
        duration_s: 300.0,
    },
];

/// The car's state at a sample, as the plant reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
struct State {
    gear: i32,
    lockup_closed: bool,
    shifting: bool,
}

/// Error sums of one state.
#[derive(Debug, Clone, Copy, Default)]
struct Sums {
    samples: usize,
    evaluated: usize,
    error: f64,
    error_sq: f64,
    truth_abs: f64,
    evaluated_error: f64,
    evaluated_error_sq: f64,
}

impl Sums {
    fn add(&mut self, error_nm: f64, truth_nm: f64, evaluated: bool) {
        self.samples += 1;
        self.error += error_nm;
        self.error_sq += error_nm * error_nm;
        self.truth_abs += truth_nm.abs();
        if evaluated {
            self.evaluated += 1;
            self.evaluated_error += error_nm;
            self.evaluated_error_sq += error_nm * error_nm;
        }
    }
}

/// `ssd` for scenario `s`: the driver's scenario, the starting speed, the stop time.
fn scenario_ssd(ssd: &str, s: &Scenario) -> Result<String> {
    let scenario = r#"<ssv:Parameter name="scenario"><ssv:Integer value="1"/></ssv:Parameter>"#;
    let seed_connector =
        r#"<ssd:Connector name="seed" kind="parameter"><ssc:Integer/></ssd:Connector>"#;
    let seed = r#"<ssv:Parameter name="seed"><ssv:Integer value="1"/></ssv:Parameter>"#;
    let stop = r#"<ssd:DefaultExperiment startTime="0" stopTime="190.3"/>"#;
    for (what, text) in [
        ("scenario", scenario),
        ("seed connector", seed_connector),
        ("seed", seed),
        ("stop time", stop),
    ] {
        if ssd.matches(text).count() != 1 {
            bail!("examples/thesis/thesis.ssd: expected one {what} entry `{text}`");
        }
    }
    Ok(ssd
        .replace(
            scenario,
            &format!(r#"<ssv:Parameter name="scenario"><ssv:Integer value="{}"/></ssv:Parameter>"#, s.number),
        )
        .replace(
            seed_connector,
            &format!(
                "{seed_connector}\n          <ssd:Connector name=\"initialVehicleSpeed\" kind=\"parameter\"><ssc:Real unit=\"m/s\"/></ssd:Connector>"
            ),
        )
        .replace(
            seed,
            &format!(
                "{seed}\n                  <ssv:Parameter name=\"initialVehicleSpeed\"><ssv:Real value=\"{}\"/></ssv:Parameter>",
                s.start_speed_m_s
            ),
        )
        .replace(
            stop,
            &format!(r#"<ssd:DefaultExperiment startTime="0" stopTime="{}"/>"#, s.duration_s),
        ))
}

/// Runs every scenario and returns the report section (Markdown).
pub fn run(
    binary: &Path,
    examples: &Path,
    fmu_dir: &Path,
    demo: &Path,
    vehicle: &Path,
) -> Result<String> {
    let ssd = std::fs::read_to_string(examples.join("thesis.ssd"))
        .context("reading examples/thesis/thesis.ssd")?;
    let mut rows: BTreeMap<(i32, State), Sums> = BTreeMap::new();
    let mut verdicts = Vec::new();
    let mut balances = Vec::new();
    for s in &SCENARIOS {
        let dir = demo.join(format!("scenario_{}", s.number));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        eprintln!("xtask: demo: scenario {} ({})", s.number, s.title);
        let system = dir.join("system.ssd");
        std::fs::write(&system, scenario_ssd(&ssd, s)?)
            .with_context(|| format!("writing {}", system.display()))?;
        let ssp = dir.join("system.ssp");
        crate::demo::pack_ssp(&system, fmu_dir, &ssp)?;
        let log = dir.join("cosim.csv");
        crate::demo::cosim(binary, &ssp, STEP_S, &log)?;
        let out = dir.join("verify");
        let mut verify = Command::new(binary);
        verify
            .arg("verify")
            .arg(&log)
            .arg("--vehicle")
            .arg(vehicle)
            .arg("--out")
            .arg(&out)
            .arg("--no-plots")
            .stdout(std::process::Stdio::null());
        let status = verify.status().context("running crankcheck verify")?;
        verdicts.push((s.number, status.code()));
        balances.push((s.number, energy_balance(&log)?));
        for (state, sums) in measure(&log, &out.join("processed.csv"))? {
            rows.insert((s.number, state), sums);
        }
    }
    Ok(report(&rows, &verdicts, &balances))
}

/// The driveline's largest energy imbalance over the log, `|W_engine − W_dissipated −
/// (E_stored − E_stored,0)|`, relative to the largest work.
fn energy_balance(log: &Path) -> Result<f64> {
    let c = crate::demo::read_columns(
        log,
        &[
            "driveline.trueEngineWork",
            "driveline.trueDissipatedEnergy",
            "driveline.trueStoredEnergy",
        ],
    )?;
    let stored_0 = c[2].first().copied().unwrap_or(0.0);
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 1.0;
    for ((work, dissipated), stored) in c[0].iter().zip(&c[1]).zip(&c[2]) {
        worst = worst.max((work - dissipated - (stored - stored_0)).abs());
        scale = scale.max(work.abs()).max(dissipated.abs());
    }
    Ok(worst / scale)
}

/// Sums of the DVM's error against the truth per car state.
fn measure(log: &Path, processed: &Path) -> Result<BTreeMap<State, Sums>> {
    let cosim = crate::demo::read_columns(
        log,
        &[
            "time",
            "engine.trueCrankshaftTorque",
            "driveline.gear",
            "driveline.lockupClosed",
            "driveline.shiftPhase",
        ],
    )?;
    let columns =
        crate::demo::read_columns(processed, &["time", "crankshaftTorque", "evaluationValid"])?;
    let time = &columns[0];
    if cosim[0].len() != time.len() {
        bail!(
            "{} and {} differ in length",
            log.display(),
            processed.display()
        );
    }
    let (truth, _) = crate::demo::filtered_truth(time, &cosim[1])?;
    let mut sums: BTreeMap<State, Sums> = BTreeMap::new();
    for k in 0..time.len() {
        let crank = columns[1][k];
        if !crank.is_finite() {
            continue;
        }
        let state = State {
            gear: cosim[2][k] as i32,
            lockup_closed: cosim[3][k] != 0.0,
            shifting: cosim[4][k] != 0.0,
        };
        sums.entry(state)
            .or_default()
            .add(crank - truth[k], truth[k], columns[2][k] != 0.0);
    }
    Ok(sums)
}

fn report(
    rows: &BTreeMap<(i32, State), Sums>,
    verdicts: &[(i32, Option<i32>)],
    balances: &[(i32, f64)],
) -> String {
    let mut text = String::from(
        "## Across the operating range (scenarios 3-7)\n\n\
         The DVM's crankshaft torque against the true one (both through the 1 Hz zero-phase \
         filter), per scenario and car state: engaged gear, lock-up clutch locked or open, a \
         shift in progress (from the fill of the on-coming clutch to its completion). \
         \"all\" counts every sample with a finite DVM torque, \"evaluated\" the samples the DVM \
         itself judges (its gates: lock-up closed, no shift, warm oil, …). Reported as \
         measured; nothing here is tuned.\n\n\
         | scenario | gear | lock-up | shift | samples | evaluated | mean abs. truth N·m | \
         mean error N·m | RMS error N·m | RMS error, evaluated N·m |\n\
         |--:|--:|:--|:--|--:|--:|--:|--:|--:|--:|\n",
    );
    for ((scenario, state), s) in rows {
        if s.samples < 100 {
            continue;
        }
        let n = s.samples as f64;
        let evaluated_rms = if s.evaluated > 0 {
            format!("{:.2}", (s.evaluated_error_sq / s.evaluated as f64).sqrt())
        } else {
            "-".to_string()
        };
        let _ = writeln!(
            text,
            "| {scenario} | {} | {} | {} | {} | {:.0} % | {:.1} | {:+.2} | {:.2} | {evaluated_rms} |",
            state.gear,
            if state.lockup_closed {
                "locked"
            } else {
                "open"
            },
            if state.shifting { "yes" } else { "no" },
            s.samples,
            100.0 * s.evaluated as f64 / n,
            s.truth_abs / n,
            s.error / n,
            (s.error_sq / n).sqrt(),
        );
    }
    text.push_str("\nStates with fewer than 100 samples (1 s) are left out.\n\n`crankcheck verify` on each scenario's log (exit 0 pass, 1 fail):");
    for (scenario, code) in verdicts {
        let _ = write!(
            text,
            " scenario {scenario}: {};",
            code.map_or("killed".to_string(), |c| format!("exit {c}"))
        );
    }
    text.push_str("\n\nThe plant's energy balance over each whole run (engine work − every loss, brake, accessory and road work − change of stored energy, relative to the work):");
    for (scenario, balance) in balances {
        let _ = write!(text, " scenario {scenario}: {balance:.1e};");
    }
    text.push('\n');
    text
}
