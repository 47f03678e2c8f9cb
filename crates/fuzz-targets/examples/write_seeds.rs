//! Writes the generated seeds of the fuzz corpus into `fuzz/corpus/fmu_state/`: a serialized
//! DVM state in the export layer's format, and its model part alone (what `set_state` reads);
//! and the regression `fuzz/regressions/fmu_state/table_name_dev_zero`: that model part with the
//! gearbox loss table renamed to `/dev/zero` (read to the end, it once took all the memory), and
//! `fuzz/regressions/fmu_state/max_iterations_huge`: that model part with
//! `lossIteration.maxIterations` = 2³¹ − 1 (unchecked, it once made one step run for seconds).

use std::path::Path;

use crankcheck_fmi2_export::serialize::deserialize;
use crankshaft_torque_dvm::Dvm;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/fmu_state");
    std::fs::create_dir_all(&dir)?;
    let bytes = crankcheck_fuzz_targets::dvm_seed_state();
    let model = deserialize::<Dvm>(&bytes)?.model;
    for (name, data) in [
        ("dvm_after_30_steps", &bytes),
        ("dvm_model_after_30_steps", &model),
    ] {
        std::fs::write(dir.join(name), data)?;
        println!("{}: {} bytes", dir.join(name).display(), data.len());
    }
    let renamed = rename_table(&model, "gearbox_loss.csv", "/dev/zero")?;
    let regression = dir.join("../../regressions/fmu_state/table_name_dev_zero");
    std::fs::write(&regression, &renamed)?;
    println!("{}: {} bytes", regression.display(), renamed.len());
    // The state holds every real parameter (f64), then filter.order and maxIterations (u32).
    let at = 8 * crankshaft_torque_dvm::variables::real_parameter_references().len() + 4;
    let mut huge = model.clone();
    huge[at..at + 4].copy_from_slice(&(i32::MAX as u32).to_le_bytes());
    let regression = dir.join("../../regressions/fmu_state/max_iterations_huge");
    std::fs::write(&regression, &huge)?;
    println!("{}: {} bytes", regression.display(), huge.len());
    Ok(())
}

/// The model state with the length-prefixed (u64, little endian) table name `from` replaced.
fn rename_table(model: &[u8], from: &str, to: &str) -> Result<Vec<u8>, String> {
    let mut old = (from.len() as u64).to_le_bytes().to_vec();
    old.extend_from_slice(from.as_bytes());
    let at = model
        .windows(old.len())
        .position(|w| w == old.as_slice())
        .ok_or_else(|| format!("the model state names no table {from}"))?;
    let mut renamed = model[..at].to_vec();
    renamed.extend_from_slice(&(to.len() as u64).to_le_bytes());
    renamed.extend_from_slice(to.as_bytes());
    renamed.extend_from_slice(&model[at + old.len()..]);
    Ok(renamed)
}
