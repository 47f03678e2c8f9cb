//! Windows x86-64 builds made on Linux: the FMUs' `binaries/win64/<modelIdentifier>.dll`
//! (packed by `cargo xtask fmus`) and `crankcheck.exe` (`cargo xtask windows`).
//!
//! Both are cross-compiled with Rust's `x86_64-pc-windows-gnu` target, linked by mingw-w64's
//! `x86_64-w64-mingw32-gcc`. [`ensure_toolchain`] sets them up: it adds the Rust target with
//! `rustup target add` and, when mingw-w64 is missing and this is root on a Debian-like system,
//! installs `gcc-mingw-w64-x86-64` with apt-get. What cannot be set up is reported with the
//! command that would install it. Outside CI a missing toolchain only costs the win64 binaries
//! (the FMUs are packed for Linux with a warning); with `CI=true` it is an error.
//!
//! The DLLs and the executable carry no link timestamp (`--no-insert-timestamp`), so the same
//! sources give the same bytes.

use crate::fmus::target_dir;
use crate::util::{cargo, run as run_command};
use anyhow::{Context, Result, anyhow, bail};
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// Rust's target triple for 64-bit Windows with the GNU (mingw-w64) toolchain.
pub const TARGET: &str = "x86_64-pc-windows-gnu";
/// The mingw-w64 C compiler that links for [`TARGET`].
pub const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";
/// The Debian package that provides [`MINGW_GCC`].
const MINGW_PACKAGE: &str = "gcc-mingw-w64-x86-64";
/// How to install the toolchain by hand, for error messages.
const INSTALL_HINT: &str = "install it with `sudo apt-get install gcc-mingw-w64-x86-64` \
     (Debian, Ubuntu) or `sudo dnf install mingw64-gcc` (Fedora), and the Rust target with \
     `rustup target add x86_64-pc-windows-gnu`";

/// Whether this runs in CI (`CI=true`), where every platform's binaries are required.
pub fn in_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v.eq_ignore_ascii_case("true"))
}

/// Whether `program --version` runs and succeeds.
fn runs(program: &str) -> bool {
    Command::new(program)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Whether this process runs as root (uid 0 in `/proc/self/status`).
fn is_root() -> bool {
    std::fs::read_to_string("/proc/self/status").is_ok_and(|status| {
        status
            .lines()
            .find_map(|line| line.strip_prefix("Uid:"))
            .and_then(|ids| ids.split_whitespace().next())
            == Some("0")
    })
}

/// Makes sure the Rust standard library for [`TARGET`] is installed (`rustup target add`).
fn ensure_rust_target() -> Result<()> {
    let installed = Command::new("rustup")
        .args(["target", "list", "--installed"])
        .current_dir(crate::util::root())
        .output();
    match installed {
        Ok(output) if output.status.success() => {
            if String::from_utf8_lossy(&output.stdout)
                .lines()
                .any(|line| line.trim() == TARGET)
            {
                return Ok(());
            }
            let mut add = Command::new("rustup");
            add.args(["target", "add", TARGET])
                .current_dir(crate::util::root());
            run_command(add).with_context(|| format!("adding the Rust target {TARGET}"))
        }
        _ => {
            let sysroot = Command::new("rustc")
                .args(["--print", "sysroot"])
                .output()
                .context("running rustc --print sysroot")?;
            let sysroot = PathBuf::from(String::from_utf8_lossy(&sysroot.stdout).trim());
            let library = sysroot.join("lib").join("rustlib").join(TARGET);
            if library.is_dir() {
                return Ok(());
            }
            bail!(
                "the Rust standard library for {TARGET} is not installed ({} does not exist) \
                 and rustup is not available to add it",
                library.display()
            )
        }
    }
}

/// Makes sure [`MINGW_GCC`] runs, installing [`MINGW_PACKAGE`] with apt-get when root.
fn ensure_mingw() -> Result<()> {
    if runs(MINGW_GCC) {
        return Ok(());
    }
    if !is_root() || !runs("apt-get") {
        bail!(
            "{MINGW_GCC} (mingw-w64) is not on PATH, and it cannot be installed here \
             (installing needs root and apt-get)"
        );
    }
    eprintln!("xtask: {MINGW_GCC} is missing; installing {MINGW_PACKAGE} with apt-get");
    let install = || {
        let mut apt = Command::new("apt-get");
        apt.args([
            "install",
            "-y",
            "-qq",
            "--no-install-recommends",
            MINGW_PACKAGE,
        ])
        .env("DEBIAN_FRONTEND", "noninteractive")
        .stdout(Stdio::null());
        run_command(apt)
    };
    if install().is_err() {
        let mut update = Command::new("apt-get");
        update.args(["update", "-qq"]);
        run_command(update).context("apt-get update")?;
        install().with_context(|| format!("apt-get install {MINGW_PACKAGE}"))?;
    }
    if !runs(MINGW_GCC) {
        bail!("{MINGW_PACKAGE} was installed, but {MINGW_GCC} still does not run");
    }
    Ok(())
}

/// Sets up the Windows cross toolchain; the error says what is missing and how to install it.
pub fn ensure_toolchain() -> Result<()> {
    ensure_rust_target()
        .and_then(|()| ensure_mingw())
        .map_err(|error| {
            anyhow!("the Windows toolchain is not available: {error:#}; {INSTALL_HINT}")
        })
}

/// `cargo build --profile PROFILE --locked --target x86_64-pc-windows-gnu` with mingw-w64 as
/// the linker and no link timestamp (a setting already in the environment is kept).
pub fn cargo_build(profile: &str) -> Command {
    let mut build = cargo();
    build.args([
        "build",
        "--profile",
        profile,
        "--locked",
        "--target",
        TARGET,
    ]);
    let linker = "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER";
    if std::env::var_os(linker).is_none() {
        build.env(linker, MINGW_GCC);
    }
    let rustflags = "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUSTFLAGS";
    if std::env::var_os(rustflags).is_none() {
        build.env(rustflags, "-C link-arg=-Wl,--no-insert-timestamp");
    }
    build
}

/// Where the Windows build of `profile` puts its DLLs and executables.
pub fn output_dir(profile: &str) -> PathBuf {
    target_dir().join(TARGET).join(profile)
}

/// Builds the given FMU packages as Windows DLLs; returns their directory, or `None` (after a
/// loud warning) when the toolchain is missing outside CI. In CI a missing toolchain fails.
pub fn build_fmu_dlls(profile: &str, packages: &[&str]) -> Result<Option<PathBuf>> {
    if let Err(error) = ensure_toolchain() {
        if in_ci() {
            return Err(error.context("CI=true: the FMUs must carry binaries/win64"));
        }
        let rule = "=".repeat(78);
        eprintln!("xtask: WARNING: {rule}");
        eprintln!("xtask: WARNING: the FMUs are packed for Linux only (no binaries/win64).");
        eprintln!("xtask: WARNING: {error:#}");
        eprintln!("xtask: WARNING: {rule}");
        return Ok(None);
    }
    let mut build = cargo_build(profile);
    for package in packages {
        build.args(["-p", package]);
    }
    run_command(build)?;
    Ok(Some(output_dir(profile)))
}

/// `cargo xtask windows`: builds `crankcheck.exe` (release) and returns its path.
pub fn build_exe() -> Result<PathBuf> {
    ensure_toolchain()?;
    let mut build = cargo_build("release");
    build.args(["-p", "crankcheck-cli", "--bin", "crankcheck"]);
    run_command(build)?;
    let exe = output_dir("release").join("crankcheck.exe");
    if !exe.is_file() {
        bail!("the build did not produce {}", exe.display());
    }
    eprintln!("xtask: wrote {}", exe.display());
    Ok(exe)
}

/// The Wine step of `cargo xtask test`: builds `crankcheck.exe` for `tests/test_wine.py`
/// when Wine is installed. Without Wine or mingw-w64 (or with `--no-python`, as the comparison
/// runs under pytest) it prints a SKIPPED line; in CI a missing tool is an error.
pub fn prepare_wine_tests(no_python: bool) -> Result<()> {
    if !runs("wine") {
        if in_ci() {
            bail!("CI=true: wine is not installed, so the Windows builds cannot be tested");
        }
        eprintln!(
            "xtask: SKIPPED: the Windows tests under Wine (tests/test_wine.py) did not run: \
             wine is not installed (`sudo apt-get install wine wine64`)"
        );
        return Ok(());
    }
    if no_python {
        eprintln!(
            "xtask: SKIPPED: the Windows tests under Wine (tests/test_wine.py) did not run \
             (--no-python)"
        );
        return Ok(());
    }
    if let Err(error) = ensure_toolchain() {
        if in_ci() {
            return Err(error.context("CI=true: crankcheck.exe is needed for the Wine tests"));
        }
        eprintln!(
            "xtask: SKIPPED: the Windows tests under Wine (tests/test_wine.py) did not run: \
             {error:#}"
        );
        return Ok(());
    }
    build_exe().map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_windows_build_names_the_target_linker_and_no_timestamp() {
        let build = cargo_build("release");
        let args: Vec<_> = build.get_args().map(|a| a.to_string_lossy()).collect();
        assert_eq!(
            args,
            [
                "build",
                "--profile",
                "release",
                "--locked",
                "--target",
                TARGET
            ]
        );
        let envs: Vec<(String, String)> = build
            .get_envs()
            .filter_map(|(k, v)| Some((k.to_string_lossy().into(), v?.to_string_lossy().into())))
            .collect();
        if std::env::var_os("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUSTFLAGS").is_none() {
            assert!(
                envs.iter()
                    .any(|(k, v)| k == "CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUSTFLAGS"
                        && v.contains("--no-insert-timestamp"))
            );
        }
        assert!(output_dir("release").ends_with("x86_64-pc-windows-gnu/release"));
    }
}
