//! `cargo xtask fmus`: builds every FMU in release mode and packages it as
//! `target/fmus/<modelIdentifier>.fmu`.
//!
//! The cargo profile is `release` (no debug info, so the binaries stay small) unless
//! `CRANKCHECK_FMU_PROFILE` names another, e.g. `profiling` (the release code with line tables,
//! for callgrind).
//!
//! Every directory `fmus/<Name>/` is an FMU crate whose interface is
//! `modelDescription/<Name>.xml` (`<Name>` = modelIdentifier). An FMU without its XML yet is
//! skipped with a message. The archive holds
//!
//! * `modelDescription.xml`,
//! * `binaries/linux64/<Name>.so` (from `target/release/lib<crate lib name>.so`),
//! * `binaries/win64/<Name>.dll` (from `target/x86_64-pc-windows-gnu/release/<lib>.dll`,
//!   cross-compiled with mingw-w64, see `windows.rs`). Without the Windows toolchain the FMUs
//!   are packed for Linux only, after a warning that says what is missing and how to install
//!   it; with `CI=true` that is an error.
//! * `resources/`: the FMU crate's own `fmus/<Name>/resources/`, plus for the DVM the demo
//!   vehicle's tables `examples/vehicle/*.csv`.
//!
//! Archives are deterministic: sorted entries, fixed timestamps (1980-01-01) and modes. The
//! shared libraries and the resource tables are stored uncompressed (an importer then unpacks
//! them by copying instead of inflating them, which was the larger part of unpacking an FMU:
//! the DVM's and the Driveline's loss tables are 0.5 MB each); the model description and any
//! other file are deflated.

use crate::util::{cargo, root, run as run_command};
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// Extra resource directories per FMU: every `*.csv` in them goes to `resources/`.
/// The Driveline plant reads the demo vehicle's loss maps as its true tables (scaled by its
/// `truth.*Scale` parameters), so both FMUs take them from the one copy in `examples/vehicle/`.
const SHARED_RESOURCES: &[(&str, &str)] = &[
    ("CrankshaftTorqueDVM", "examples/vehicle"),
    ("Driveline", "examples/vehicle"),
];

/// One FMU crate found under `fmus/`.
#[derive(Debug)]
struct FmuCrate {
    /// modelIdentifier = directory name.
    name: String,
    /// Cargo package name.
    package: String,
    /// Library name (the `.so` is `lib<lib>.so`).
    lib: String,
    dir: PathBuf,
    model_description: PathBuf,
}

/// The cargo target directory (honours `CARGO_TARGET_DIR`).
pub fn target_dir() -> PathBuf {
    match std::env::var_os("CARGO_TARGET_DIR") {
        Some(dir) if !dir.is_empty() => {
            let dir = PathBuf::from(dir);
            if dir.is_absolute() {
                dir
            } else {
                root().join(dir)
            }
        }
        _ => root().join("target"),
    }
}

/// `name = "…"` of a TOML section, read line by line (Cargo.toml of the FMU crates).
fn toml_name(manifest: &str, section: &str) -> Option<String> {
    let mut in_section = false;
    for line in manifest.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_section = line == section;
            continue;
        }
        if in_section
            && let Some(rest) = line.strip_prefix("name")
            && let Some(value) = rest.trim_start().strip_prefix('=')
        {
            return Some(value.trim().trim_matches('"').to_owned());
        }
    }
    None
}

fn discover(root: &Path) -> Result<Vec<FmuCrate>> {
    let fmus = root.join("fmus");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&fmus)
        .with_context(|| format!("reading {}", fmus.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.join("Cargo.toml").is_file())
        .collect();
    dirs.sort();
    let mut crates = Vec::new();
    for dir in dirs {
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .context("FMU directory name is not UTF-8")?
            .to_owned();
        let manifest_path = dir.join("Cargo.toml");
        let manifest = std::fs::read_to_string(&manifest_path)
            .with_context(|| format!("reading {}", manifest_path.display()))?;
        let package = toml_name(&manifest, "[package]")
            .with_context(|| format!("{}: no [package] name", manifest_path.display()))?;
        let lib = toml_name(&manifest, "[lib]").unwrap_or_else(|| package.replace('-', "_"));
        let model_description = root.join("modelDescription").join(format!("{name}.xml"));
        if !model_description.is_file() {
            eprintln!(
                "xtask: skipping FMU {name}: {} does not exist yet",
                model_description.display()
            );
            continue;
        }
        crates.push(FmuCrate {
            name,
            package,
            lib,
            dir,
            model_description,
        });
    }
    Ok(crates)
}

/// Files of `dir` (recursively) as archive paths under `prefix`, sorted.
fn collect_files(
    dir: &Path,
    prefix: &str,
    only_csv: bool,
    into: &mut BTreeMap<String, PathBuf>,
) -> Result<()> {
    if !dir.is_dir() {
        return Ok(());
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for path in entries {
        let file_name = path
            .file_name()
            .and_then(|n| n.to_str())
            .with_context(|| format!("{}: name is not UTF-8", path.display()))?;
        let archive_path = format!("{prefix}{file_name}");
        if path.is_dir() {
            if !only_csv {
                collect_files(&path, &format!("{archive_path}/"), only_csv, into)?;
            }
        } else if (!only_csv || path.extension().is_some_and(|e| e == "csv"))
            && into.insert(archive_path.clone(), path.clone()).is_some()
        {
            bail!("two resource files would be packaged as {archive_path}");
        }
    }
    Ok(())
}

/// Writes the archive: entries in sorted order, fixed timestamps.
fn write_fmu(target: &Path, files: &BTreeMap<String, PathBuf>) -> Result<()> {
    let file =
        std::fs::File::create(target).with_context(|| format!("creating {}", target.display()))?;
    let mut zip = ZipWriter::new(file);
    let base = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default());
    let stored = base.compression_method(CompressionMethod::Stored);
    let mut directories: Vec<String> = Vec::new();
    for archive_path in files.keys() {
        let mut prefix = String::new();
        for part in archive_path
            .split('/')
            .rev()
            .skip(1)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
        {
            prefix.push_str(part);
            prefix.push('/');
            if !directories.contains(&prefix) {
                directories.push(prefix.clone());
            }
        }
    }
    if !directories.iter().any(|d| d == "resources/") {
        directories.push("resources/".to_owned());
    }
    directories.sort();
    for directory in &directories {
        zip.add_directory(directory.as_str(), base.unix_permissions(0o755))?;
    }
    for (archive_path, source) in files {
        let bytes =
            std::fs::read(source).with_context(|| format!("reading {}", source.display()))?;
        let options = if archive_path.ends_with(".so") || archive_path.ends_with(".dll") {
            stored.unix_permissions(0o755)
        } else if archive_path.starts_with("resources/") && archive_path.ends_with(".csv") {
            stored.unix_permissions(0o644)
        } else {
            base.unix_permissions(0o644)
        };
        zip.start_file(archive_path.as_str(), options)?;
        zip.write_all(&bytes)?;
    }
    zip.finish()?;
    Ok(())
}

/// Builds and packages every FMU; returns the paths of the `.fmu` files.
pub fn run() -> Result<Vec<PathBuf>> {
    let root = root();
    let crates = discover(&root)?;
    if crates.is_empty() {
        bail!("no FMU crate with a modelDescription/<Name>.xml under fmus/");
    }
    let profile = match std::env::var("CRANKCHECK_FMU_PROFILE") {
        Ok(p) if !p.is_empty() => p,
        _ => "release".to_owned(),
    };
    let mut build = cargo();
    build.args(["build", "--profile", &profile, "--locked"]);
    for c in &crates {
        build.args(["-p", &c.package]);
    }
    run_command(build)?;
    let packages: Vec<&str> = crates.iter().map(|c| c.package.as_str()).collect();
    let windows_dir = crate::windows::build_fmu_dlls(&profile, &packages)?;
    let target = target_dir();
    let out_dir = target.join("fmus");
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let mut written = Vec::new();
    for c in &crates {
        let mut files = BTreeMap::new();
        files.insert(
            "modelDescription.xml".to_owned(),
            c.model_description.clone(),
        );
        let library = target.join(&profile).join(format!("lib{}.so", c.lib));
        if !library.is_file() {
            bail!(
                "{}: the build did not produce {}",
                c.name,
                library.display()
            );
        }
        files.insert(format!("binaries/linux64/{}.so", c.name), library);
        if let Some(dir) = &windows_dir {
            let dll = dir.join(format!("{}.dll", c.lib));
            if !dll.is_file() {
                bail!(
                    "{}: the Windows build did not produce {}",
                    c.name,
                    dll.display()
                );
            }
            files.insert(format!("binaries/win64/{}.dll", c.name), dll);
        }
        collect_files(&c.dir.join("resources"), "resources/", false, &mut files)?;
        for (fmu, dir) in SHARED_RESOURCES {
            if *fmu == c.name {
                collect_files(&root.join(dir), "resources/", true, &mut files)?;
            }
        }
        let path = out_dir.join(format!("{}.fmu", c.name));
        write_fmu(&path, &files)?;
        eprintln!("xtask: wrote {} ({} files)", path.display(), files.len());
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_package_and_lib_names() {
        let manifest = "[package]\nname = \"crankshaft_torque_dvm\"\nversion.workspace = true\n\n[lib]\nname = \"dvm_lib\"\n";
        assert_eq!(
            toml_name(manifest, "[package]").as_deref(),
            Some("crankshaft_torque_dvm")
        );
        assert_eq!(toml_name(manifest, "[lib]").as_deref(), Some("dvm_lib"));
        assert_eq!(toml_name("[package]\nversion = \"1\"\n", "[package]"), None);
    }

    #[test]
    fn archives_are_deterministic_and_sorted() {
        let dir = std::env::temp_dir().join(format!("xtask-fmus-test-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("res/sub")).unwrap();
        std::fs::write(dir.join("res/b.csv"), "b").unwrap();
        std::fs::write(dir.join("res/a.csv"), "a").unwrap();
        std::fs::write(dir.join("res/sub/c.txt"), "c").unwrap();
        let mut files = BTreeMap::new();
        collect_files(&dir.join("res"), "resources/", false, &mut files).unwrap();
        let names: Vec<&str> = files.keys().map(String::as_str).collect();
        assert_eq!(
            names,
            ["resources/a.csv", "resources/b.csv", "resources/sub/c.txt"]
        );
        let first = dir.join("one.zip");
        let second = dir.join("two.zip");
        write_fmu(&first, &files).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(1100));
        write_fmu(&second, &files).unwrap();
        assert_eq!(
            std::fs::read(&first).unwrap(),
            std::fs::read(&second).unwrap()
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn both_platforms_libraries_are_stored_uncompressed() {
        let dir = std::env::temp_dir().join(format!("xtask-fmus-dll-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut files = BTreeMap::new();
        for (archive_path, name) in [
            ("binaries/linux64/M.so", "M.so"),
            ("binaries/win64/M.dll", "M.dll"),
            ("modelDescription.xml", "md.xml"),
        ] {
            std::fs::write(dir.join(name), "x".repeat(4096)).unwrap();
            files.insert(archive_path.to_owned(), dir.join(name));
        }
        let fmu = dir.join("m.fmu");
        write_fmu(&fmu, &files).unwrap();
        let mut archive = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
        let method = |archive: &mut zip::ZipArchive<std::fs::File>, name: &str| {
            archive.by_name(name).unwrap().compression()
        };
        assert_eq!(
            method(&mut archive, "binaries/win64/M.dll"),
            CompressionMethod::Stored
        );
        assert_eq!(
            method(&mut archive, "binaries/linux64/M.so"),
            CompressionMethod::Stored
        );
        assert_eq!(
            method(&mut archive, "modelDescription.xml"),
            CompressionMethod::Deflated
        );
        assert!(archive.by_name("binaries/win64/").unwrap().is_dir());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
