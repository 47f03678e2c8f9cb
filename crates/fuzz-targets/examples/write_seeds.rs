//! Writes the generated seeds of the fuzz corpus into `fuzz/corpus/fmu_state/`: a serialized
//! DVM state in the export layer's format, and its model part alone (what `set_state` reads).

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
    Ok(())
}
