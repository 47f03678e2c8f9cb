//! Safe unpacking of zip archives (`.fmu`, `.ssp`).
//!
//! Every entry name is checked *before* anything is written: an absolute path, a drive prefix,
//! a `..` component, a NUL byte or a symbolic link refuses the whole archive with an error that
//! names the entry. Files are then created with `create_new` inside the target folder only.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use crate::error::ImportError;

/// Checks an archive entry name and returns its path relative to the unpack folder.
///
/// Both `/` and `\` count as separators; `.` and empty components are skipped.
pub fn safe_relative_path(name: &str) -> Result<PathBuf, &'static str> {
    if name.contains('\0') {
        return Err("the name contains a NUL byte");
    }
    if name.starts_with('/') || name.starts_with('\\') {
        return Err("absolute path");
    }
    let mut out = PathBuf::new();
    for (i, part) in name.split(['/', '\\']).enumerate() {
        match part {
            "" | "." => {}
            ".." => return Err("a `..` component would leave the unpack folder"),
            p if i == 0 && p.len() >= 2 && p.as_bytes()[1] == b':' => {
                return Err("a drive prefix (absolute path)");
            }
            p => out.push(p),
        }
    }
    Ok(out)
}

/// Unpacks `archive` into the existing folder `target`.
pub fn unpack_into(archive: &Path, target: &Path) -> Result<(), ImportError> {
    unpack_selected(archive, target, |_| true)
}

/// Whether an FMU running on `platform` can need the entry at `relative` (a checked path):
/// `modelDescription.xml`, everything under `resources/` (the only folder an FMI 2.0 FMU is given
/// at run time, as `fmuResourceLocation`) and under `binaries/<platform>/` (its shared library
/// and the libraries that one may load beside it). Sources, documentation, the icon and the
/// binaries of other platforms are not needed to run it.
pub fn fmu_needs(relative: &Path, platform: &str) -> bool {
    let mut parts = relative.components().map(|c| c.as_os_str());
    match parts.next().and_then(|p| p.to_str()) {
        Some("modelDescription.xml") => parts.next().is_none(),
        Some("resources") => true,
        Some("binaries") => parts.next().is_none_or(|p| p == platform),
        _ => false,
    }
}

/// Unpacks the entries an FMU needs to run on `platform` (see [`fmu_needs`]) into the existing
/// folder `target`. Every entry name is checked first, also of the entries left out.
pub fn unpack_fmu_into(archive: &Path, target: &Path, platform: &str) -> Result<(), ImportError> {
    unpack_selected(archive, target, |relative| fmu_needs(relative, platform))
}

fn unpack_selected(
    archive: &Path,
    target: &Path,
    keep: impl Fn(&Path) -> bool,
) -> Result<(), ImportError> {
    let io_err = |path: &Path, source: io::Error| ImportError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = fs::File::open(archive).map_err(|e| io_err(archive, e))?;
    let zip_err = |e: zip::result::ZipError| ImportError::Archive {
        path: archive.to_path_buf(),
        message: e.to_string(),
    };
    let mut zip = zip::ZipArchive::new(file).map_err(zip_err)?;

    // First pass: validate every entry; nothing is written if one is refused.
    let mut plan: Vec<(usize, PathBuf, bool)> = Vec::with_capacity(zip.len());
    for i in 0..zip.len() {
        let entry = zip.by_index_raw(i).map_err(zip_err)?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let refuse = |reason| ImportError::UnsafeEntry {
            archive: archive.to_path_buf(),
            entry: name.clone(),
            reason,
        };
        if entry.is_symlink() {
            return Err(refuse("symbolic links are not unpacked"));
        }
        let relative = safe_relative_path(&name).map_err(refuse)?;
        if relative.as_os_str().is_empty() || !keep(&relative) {
            continue;
        }
        plan.push((i, relative, entry.is_dir()));
    }

    // Second pass: write.
    for (i, relative, is_dir) in plan {
        let destination = target.join(&relative);
        if is_dir {
            fs::create_dir_all(&destination).map_err(|e| io_err(&destination, e))?;
            continue;
        }
        if let Some(parent) = destination.parent() {
            fs::create_dir_all(parent).map_err(|e| io_err(parent, e))?;
        }
        let mut entry = zip.by_index(i).map_err(zip_err)?;
        let mut out = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&destination)
            .map_err(|e| io_err(&destination, e))?;
        io::copy(&mut entry, &mut out).map_err(|e| io_err(&destination, e))?;
    }
    Ok(())
}

/// Unpacks `archive` into a fresh temporary folder, removed when the returned value drops.
pub fn unpack_to_temp(archive: &Path) -> Result<tempfile::TempDir, ImportError> {
    let dir = temp_folder()?;
    unpack_into(archive, dir.path())?;
    Ok(dir)
}

/// Unpacks what an FMU needs to run on `platform` (see [`fmu_needs`]) into a fresh temporary
/// folder, removed when the returned value drops.
pub fn unpack_fmu_to_temp(
    archive: &Path,
    platform: &str,
) -> Result<tempfile::TempDir, ImportError> {
    let dir = temp_folder()?;
    unpack_fmu_into(archive, dir.path(), platform)?;
    Ok(dir)
}

fn temp_folder() -> Result<tempfile::TempDir, ImportError> {
    tempfile::Builder::new()
        .prefix("crankcheck-unpack-")
        .tempdir()
        .map_err(|e| ImportError::Io {
            path: std::env::temp_dir(),
            source: e,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_names_are_checked() {
        assert_eq!(
            safe_relative_path("binaries/linux64/a.so").unwrap(),
            PathBuf::from("binaries/linux64/a.so")
        );
        assert_eq!(safe_relative_path("./a//b").unwrap(), PathBuf::from("a/b"));
        assert!(safe_relative_path("../evil").is_err());
        assert!(safe_relative_path("a/../../evil").is_err());
        assert!(safe_relative_path("a\\..\\evil").is_err());
        assert!(safe_relative_path("/etc/passwd").is_err());
        assert!(safe_relative_path("\\x").is_err());
        assert!(safe_relative_path("C:/x").is_err());
        assert!(safe_relative_path("a\0b").is_err());
    }

    #[test]
    fn an_fmu_needs_its_description_resources_and_own_platform_binaries() {
        let needs = |name: &str| fmu_needs(&safe_relative_path(name).unwrap(), "linux64");
        for kept in [
            "modelDescription.xml",
            "resources",
            "resources/tables/a.csv",
            "binaries",
            "binaries/linux64",
            "binaries/linux64/m.so",
            "binaries/linux64/libdep.so.1",
        ] {
            assert!(needs(kept), "{kept}");
        }
        for left in [
            "model.png",
            "documentation/index.html",
            "sources/model.c",
            "binaries/win64/m.dll",
            "binaries/darwin64/m.dylib",
            "modelDescription.xml/x",
            "extra/x",
        ] {
            assert!(!needs(left), "{left}");
        }
    }
}
