//! `cargo xtask test`: every test of the project, as CI and a new user run them.
//!
//! 1. `cargo test --workspace` (unit, property, integration and doc tests);
//! 2. `cargo xtask fmus` (release builds of every FMU, packaged into `target/fmus/`);
//!    then, when Wine is installed, `cargo xtask windows` (`crankcheck.exe`, which
//!    `tests/test_wine.py` runs); without Wine a SKIPPED line says the Windows tests did not
//!    run (in CI that is an error);
//! 3. a Python venv in `.venv/` with the pinned `tests/requirements.txt` (created once);
//! 4. `pytest tests/` in that venv (fmpy validates and runs every FMU).

use crate::util::{cargo, root, run as run_command};
use anyhow::{Context, Result, bail};
use std::path::PathBuf;
use std::process::Command;

pub fn run(no_python: bool) -> Result<()> {
    let mut test = cargo();
    test.args(["test", "--workspace", "--all-targets", "--locked"]);
    run_command(test)?;
    let mut doc = cargo();
    doc.args(["test", "--workspace", "--doc", "--locked"]);
    run_command(doc)?;
    crate::fmus::run()?;
    crate::windows::prepare_wine_tests(no_python)?;
    if no_python {
        eprintln!("xtask: Python tests not run (--no-python)");
        return Ok(());
    }
    let python = venv()?;
    let mut pytest = Command::new(&python);
    pytest
        .current_dir(root())
        .args(["-m", "pytest", "tests", "-q", "-rs"]);
    run_command(pytest)
}

/// The venv's python, creating the venv and installing the pinned requirements if needed.
pub fn venv() -> Result<PathBuf> {
    let root = root();
    let venv = root.join(".venv");
    let python = venv.join("bin").join("python");
    let requirements = root.join("tests").join("requirements.txt");
    let stamp = venv.join(".requirements-installed");
    let wanted = std::fs::read_to_string(&requirements)
        .with_context(|| format!("reading {}", requirements.display()))?;
    let installed = std::fs::read_to_string(&stamp).unwrap_or_default();
    if python.exists() && installed == wanted {
        return Ok(python);
    }
    if !python.exists() {
        let host = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
        let mut create = Command::new(host);
        create.args(["-m", "venv"]).arg(&venv);
        run_command(create)?;
    }
    let mut install = Command::new(&python);
    install
        .args([
            "-m",
            "pip",
            "install",
            "--quiet",
            "--disable-pip-version-check",
            "-r",
        ])
        .arg(&requirements);
    run_command(install)?;
    std::fs::write(&stamp, wanted).with_context(|| format!("writing {}", stamp.display()))?;
    if !python.exists() {
        bail!("the venv at {} has no python", venv.display());
    }
    Ok(python)
}
