//! Every committed fuzz input through its target's function: the seed corpus of each target
//! (`fuzz/corpus/<target>/`) and every crash or timeout found so far
//! (`fuzz/regressions/<target>/`). A regression of a bug not fixed yet is listed in
//! `KNOWN_UNFIXED` and runs in its own ignored test instead.

use std::path::{Path, PathBuf};

use crankcheck_fuzz_targets::{TARGETS, Target};

/// Regression inputs of bugs not fixed yet: target, file name, and why.
const KNOWN_UNFIXED: &[(&str, &str, &str)] = &[];

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz")
}

/// The files of `dir`, sorted by name (none if it does not exist).
fn files(dir: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = entries
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    paths.sort();
    paths
}

fn is_known_unfixed(target: &str, path: &Path) -> bool {
    let name = path.file_name().unwrap().to_str().unwrap();
    KNOWN_UNFIXED
        .iter()
        .any(|(t, file, _)| *t == target && *file == name)
}

/// Runs every file of `fuzz/<kind>/<target>/` (skipping the known unfixed) through its target,
/// naming the file of a panic; returns how many ran.
fn run_folder(kind: &str, (name, body): Target) -> usize {
    let mut count = 0;
    for path in files(&fuzz_dir().join(kind).join(name)) {
        if is_known_unfixed(name, &path) {
            continue;
        }
        let data = std::fs::read(&path).unwrap();
        let outcome = std::panic::catch_unwind(|| body(&data));
        assert!(outcome.is_ok(), "{name}: {} panics", path.display());
        count += 1;
    }
    count
}

#[test]
fn every_seed_corpus_runs_without_a_panic() {
    for target in TARGETS {
        let count = run_folder("corpus", target);
        assert!(count > 0, "fuzz/corpus/{} holds no input", target.0);
    }
}

#[test]
fn every_fixed_regression_runs_without_a_panic() {
    for target in TARGETS {
        run_folder("regressions", target);
    }
}

#[test]
#[ignore = "each input of KNOWN_UNFIXED still breaks its reader (the reason is listed beside it)"]
fn known_unfixed_regressions_run_without_a_panic() {
    for (target, file, reason) in KNOWN_UNFIXED {
        let (_, body) = TARGETS.iter().find(|(name, _)| name == target).unwrap();
        let path = fuzz_dir().join("regressions").join(target).join(file);
        let data = std::fs::read(&path).unwrap();
        let outcome = std::panic::catch_unwind(|| body(&data));
        assert!(outcome.is_ok(), "{}: {reason}", path.display());
    }
}

#[test]
fn the_seed_state_is_accepted_and_steps() {
    // Without this the fmu_state corpus could hold a state the layer refuses, and the fuzzer
    // would never reach the model's `set_state`.
    let bytes = crankcheck_fuzz_targets::dvm_seed_state();
    let committed = std::fs::read(fuzz_dir().join("corpus/fmu_state/dvm_after_30_steps")).unwrap();
    assert_eq!(
        committed, bytes,
        "fuzz/corpus/fmu_state/dvm_after_30_steps is stale: \
         cargo run -p crankcheck-fuzz-targets --example write_seeds"
    );
    let saved =
        crankcheck_fmi2_export::serialize::deserialize::<crankshaft_torque_dvm::Dvm>(&bytes)
            .unwrap();
    assert_eq!(
        crankcheck_fuzz_targets::restore_and_step(&saved.model, saved.time),
        Ok(3)
    );
    let model =
        std::fs::read(fuzz_dir().join("corpus/fmu_state/dvm_model_after_30_steps")).unwrap();
    assert_eq!(model, saved.model);
    // A truncated model state is refused, so the count above is not a constant.
    assert!(
        crankcheck_fuzz_targets::restore_and_step(&model[..model.len() - 1], saved.time).is_err()
    );
}

/// The text of a seed file.
fn seed(target: &str, name: &str) -> String {
    let path = fuzz_dir().join("corpus").join(target).join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn the_hand_picked_seeds_are_accepted_by_their_readers() {
    // A seed the reader refuses at its first check would leave the fuzzer far from the code
    // behind it; these are the valid examples each corpus starts from.
    use crankcheck::table::csv::{parse_converter, parse_loss_map, parse_residual};
    for name in ["gearbox_two_gears", "oil_pump_one_gear"] {
        let map = parse_loss_map(name, &seed("loss_map", name)).unwrap();
        assert!(map.gears().count() >= 1);
    }
    assert_eq!(
        parse_converter("c", &seed("converter_curve", "converter"))
            .unwrap()
            .x()
            .len(),
        13
    );
    assert_eq!(
        parse_residual("r", &seed("residual_curve", "residual_signs"))
            .unwrap()
            .x()
            .len(),
        4
    );
    let toml = seed("vehicle_toml", "demo_vehicle.toml");
    crankcheck_cli::vehicle::Vehicle::parse(&toml, Path::new("v.toml")).unwrap();
    for name in [
        "CrankshaftTorqueDVM.xml",
        "Driveline.xml",
        "DriverScenario.xml",
        "EngineEcm.xml",
    ] {
        let text = seed("model_description", name);
        crankcheck_fmi2_import::model_description::ModelDescription::parse(&text).unwrap();
    }
    for name in ["thesis.ssd", "thesis_offnominal.ssd", "with_bindings.ssd"] {
        let text = seed("ssd", name);
        crankcheck_cosim::ssp::parse_ssd(&text, Path::new("/base"), Path::new(name)).unwrap();
    }
}

#[test]
fn the_log_and_ssv_seeds_are_accepted_through_their_files() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::write(&log, seed("log_csv", "thesis_3rd_gear_head")).unwrap();
    let vehicle = crankcheck_cli::vehicle::Vehicle::parse(
        &seed("vehicle_toml", "demo_vehicle.toml"),
        Path::new("v.toml"),
    )
    .unwrap();
    let read = crankcheck_cli::log::read_nominated(&log, &vehicle).unwrap();
    assert_eq!(read.len(), 20);
    std::fs::write(dir.path().join("p.ssv"), seed("ssv", "parameter_set.ssv")).unwrap();
    let system = crankcheck_cosim::ssp::parse_ssd(
        crankcheck_fuzz_targets::SSD_BINDING_P_SSV,
        dir.path(),
        Path::new("s.ssd"),
    )
    .unwrap();
    assert_eq!(system.component("a").unwrap().parameters.len(), 4);
}

#[test]
fn a_state_with_an_unbounded_iteration_limit_is_refused() {
    // fuzz/regressions/fmu_state/max_iterations_huge: the seed's model state with
    // lossIteration.maxIterations = 2^31 - 1. Unchecked, one step of the loss inversion ran for
    // seconds (a libFuzzer timeout); the restored parameters are validated as at initialization.
    let path = fuzz_dir().join("regressions/fmu_state/max_iterations_huge");
    let bytes = std::fs::read(path).unwrap();
    let error = crankcheck_fuzz_targets::restore_and_step(&bytes, 0.3).unwrap_err();
    assert!(error.contains("lossIteration.maxIterations"), "{error}");
}

#[test]
fn a_state_naming_a_device_as_table_is_refused_without_reading_it() {
    // fuzz/regressions/fmu_state/table_name_dev_zero: the seed's model state with the gearbox
    // loss table renamed to /dev/zero. Read to the end, it took all the memory there was.
    let path = fuzz_dir().join("regressions/fmu_state/table_name_dev_zero");
    let bytes = std::fs::read(path).unwrap();
    let error = crankcheck_fuzz_targets::restore_and_step(&bytes, 0.3).unwrap_err();
    assert!(
        error.contains("/dev/zero") && error.contains("not a regular file"),
        "{error}"
    );
}
