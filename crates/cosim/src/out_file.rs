//! The output CSV file, handled so that a run never harms a file it was not asked to write.
//!
//! - An output that is the same file (same device and inode) as any input of the run — the
//!   `.ssd`/`.ssp`, an FMU, an `--input` file, an `.ssv` file — is refused before anything is
//!   opened or written ([`refuse_inputs`]).
//! - An existing regular file is emptied only at the first write, that is once the system is
//!   initialized and its first row is ready; a run that fails before leaves it as it was.
//!   Anything that is not a regular file (a device, a FIFO) is written to as it is, never
//!   truncated.
//! - A run that fails before writing removes the output only if the run created it, it is
//!   still a regular file and still the file the run created ([`OutputFile::discard`]).

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The output is the same file as an input.
#[derive(Debug, thiserror::Error)]
#[error(
    "{}: is the same file as the input {}; choose another output file (nothing was written)",
    output.display(),
    input.display()
)]
pub struct SameFileError {
    /// The output path.
    pub output: PathBuf,
    /// The input it is the same file as.
    pub input: PathBuf,
}

/// The identity of a file: device and inode on Unix, the canonical path elsewhere.
#[cfg(unix)]
fn identity(path: &Path) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// The identity of a file: device and inode on Unix, the canonical path elsewhere.
#[cfg(not(unix))]
fn identity(path: &Path) -> Option<PathBuf> {
    std::fs::canonicalize(path).ok()
}

/// Refuses an output that is the same file as one of `inputs` (a path that does not exist
/// yet is no input's).
pub fn refuse_inputs(output: &Path, inputs: &[PathBuf]) -> Result<(), SameFileError> {
    let Some(out) = identity(output) else {
        return Ok(());
    };
    match inputs
        .iter()
        .find(|input| identity(input).as_ref() == Some(&out))
    {
        Some(input) => Err(SameFileError {
            output: output.to_path_buf(),
            input: input.clone(),
        }),
        None => Ok(()),
    }
}

/// The open output file.
pub struct OutputFile {
    path: PathBuf,
    file: File,
    /// The run created the file (it did not exist before).
    created: bool,
    /// A previous result is still in the file; emptied at the first write.
    stale: bool,
    /// Something was written.
    written: bool,
}

impl OutputFile {
    /// Opens `path` for writing: creates it if it does not exist, else opens it as it is
    /// (emptied at the first write if it is a non-empty regular file).
    pub fn open(path: &Path) -> std::io::Result<Self> {
        let created = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path);
        let (file, created) = match created {
            Ok(file) => (file, true),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                (std::fs::OpenOptions::new().write(true).open(path)?, false)
            }
            Err(e) => return Err(e),
        };
        let metadata = file.metadata()?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            created,
            stale: !created && metadata.is_file() && metadata.len() > 0,
            written: false,
        })
    }

    /// After a run that failed: removes the file if the run created it, wrote nothing into
    /// it, and the path still names that regular file. Anything else is left alone.
    pub fn discard(self) {
        if !self.created || self.written {
            return;
        }
        let ours = same_regular_file(&self.file, &self.path);
        drop(self.file);
        if ours {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// True when `path` (not followed if it is a link) is a regular file and the one `file` has
/// open.
#[cfg(unix)]
fn same_regular_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::symlink_metadata(path)) {
        (Ok(open), Ok(named)) => {
            named.is_file() && open.dev() == named.dev() && open.ino() == named.ino()
        }
        _ => false,
    }
}

/// True when `path` (not followed if it is a link) is a regular file and empty.
#[cfg(not(unix))]
fn same_regular_file(_file: &File, path: &Path) -> bool {
    std::fs::symlink_metadata(path).is_ok_and(|m| m.is_file() && m.len() == 0)
}

impl Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.stale {
            self.file.set_len(0)?;
            self.stale = false;
        }
        self.written = true;
        self.file.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}
