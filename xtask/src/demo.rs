//! `cargo xtask demo`: the project's main job.
//!
//! Builds the `crankcheck` binary in release mode and runs the offline DVM on the example log
//! of the demo vehicle (`examples/logs/thesis_3rd_gear.csv`, made by `cargo xtask gen
//! example-log`), writing `target/demo/` (processed.csv, report, plots).

use crate::util::{cargo, root, run as run_command};
use anyhow::{Context, Result};
use std::process::Command;

pub fn run() -> Result<()> {
    let root = root();
    let mut build = cargo();
    build.args(["build", "--release", "--locked", "--bin", "crankcheck"]);
    run_command(build)?;
    let out = root.join("target").join("demo");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let mut verify = Command::new(root.join("target").join("release").join("crankcheck"));
    verify
        .current_dir(&root)
        .arg("verify")
        .arg(
            root.join("examples")
                .join("logs")
                .join("thesis_3rd_gear.csv"),
        )
        .arg("--vehicle")
        .arg(root.join("examples").join("vehicle").join("vehicle.toml"))
        .arg("--out")
        .arg(&out);
    run_command(verify)?;
    eprintln!("xtask: demo results in {}", out.display());
    Ok(())
}
