//! `cargo xtask test`: every test of the project, as CI and a new user run them.
//!
//! 1. a Python venv in `.venv/` with the pinned `tests/requirements.txt` (created once); it also
//!    holds the `libclang` wheel, which the `fmi` crate's bindgen build script (a test-only
//!    dependency) loads, so no system `libclang-dev` and no root are needed;
//! 2. `cargo test --workspace` (unit, property, integration and doc tests) with bindgen pointed at
//!    that libclang ([`bindgen_env`]);
//! 3. `cargo xtask fmus` (release builds of every FMU, packaged into `target/fmus/`);
//!    then, when Wine is installed, `cargo xtask windows` (`crankcheck.exe`, which
//!    `tests/test_wine.py` runs); without Wine a SKIPPED line says the Windows tests did not
//!    run (in CI that is an error);
//! 4. `pytest tests/` in that venv (fmpy validates and runs every FMU).

use crate::util::{cargo, root, run as run_command};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

pub fn run(no_python: bool) -> Result<()> {
    let python = venv()?;
    let bindgen = bindgen_env(&python)?;
    let mut test = cargo();
    test.args(["test", "--workspace", "--all-targets", "--locked"])
        .envs(bindgen.iter().cloned());
    run_command(test)?;
    let mut doc = cargo();
    doc.args(["test", "--workspace", "--doc", "--locked"])
        .envs(bindgen.iter().cloned());
    run_command(doc)?;
    crate::fmus::run()?;
    crate::windows::prepare_wine_tests(no_python)?;
    if no_python {
        eprintln!("xtask: Python tests not run (--no-python)");
        return Ok(());
    }
    let mut pytest = Command::new(&python);
    pytest
        .current_dir(root())
        .args(["-m", "pytest", "tests", "-q", "-rs"])
        // Some tests build Rust examples of the FMU crates, whose dev-dependencies include `fmi`.
        .envs(bindgen.iter().cloned());
    run_command(pytest)
}

/// `cargo xtask env`: prints the shell lines that let a plain `cargo test` (or `cargo clippy`)
/// build the `fmi` crate's bindings, e.g. `eval "$(cargo xtask env)"`.
pub fn print_env() -> Result<()> {
    let python = venv()?;
    for (name, value) in bindgen_env(&python)? {
        println!("export {name}='{}'", value.replace('\'', r"'\''"));
    }
    Ok(())
}

/// The environment bindgen needs: `LIBCLANG_PATH` at the venv's `libclang` wheel and, when the C
/// compiler has its own header folder (`stddef.h` lives there, not in the wheel),
/// `BINDGEN_EXTRA_CLANG_ARGS=-I<that folder>`. A value the user already set is kept.
pub fn bindgen_env(python: &Path) -> Result<Vec<(String, String)>> {
    let mut env = Vec::new();
    let libclang = match std::env::var("LIBCLANG_PATH") {
        Ok(set) => set,
        Err(_) => wheel_libclang_dir(python)?,
    };
    env.push(("LIBCLANG_PATH".to_owned(), libclang));
    let extra = match std::env::var("BINDGEN_EXTRA_CLANG_ARGS") {
        Ok(set) => Some(set),
        Err(_) => compiler_include_dir().map(|dir| format!("-I{}", dir.display())),
    };
    if let Some(extra) = extra {
        env.push(("BINDGEN_EXTRA_CLANG_ARGS".to_owned(), extra));
    }
    Ok(env)
}

/// The folder of `libclang.so` inside the venv's `libclang` wheel (`clang/native`).
fn wheel_libclang_dir(python: &Path) -> Result<String> {
    let output = Command::new(python)
        .args([
            "-c",
            "import clang, os; print(os.path.join(os.path.dirname(clang.__file__), 'native'))",
        ])
        .output()
        .with_context(|| format!("could not run {}", python.display()))?;
    if !output.status.success() {
        bail!(
            "the venv has no libclang wheel (pinned in tests/requirements.txt): {}",
            String::from_utf8_lossy(&output.stderr).trim()
        );
    }
    let dir = String::from_utf8_lossy(&output.stdout).trim().to_owned();
    if !Path::new(&dir).is_dir() {
        bail!("the libclang wheel has no folder {dir}");
    }
    Ok(dir)
}

/// The C compiler's own include folder (where `stddef.h` is), if it has one.
fn compiler_include_dir() -> Option<PathBuf> {
    let compiler = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let output = Command::new(compiler)
        .arg("-print-file-name=include")
        .output()
        .ok()?;
    let dir = PathBuf::from(String::from_utf8_lossy(&output.stdout).trim());
    dir.join("stddef.h").is_file().then_some(dir)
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
