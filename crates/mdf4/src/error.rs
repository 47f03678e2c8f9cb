//! Errors of the MDF reader and writer: each names the file and, where it applies, the block
//! offset, the channel and what was expected.

use std::path::PathBuf;

/// A problem with an MDF file (reading or writing).
#[derive(Debug, thiserror::Error)]
pub enum MdfError {
    #[error("{path}: cannot read: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{path}: not an MDF file (expected `MDF     ` at byte 0, found {found:?})")]
    NotMdf { path: PathBuf, found: String },
    #[error(
        "{path}: MDF version {version} is not supported (MDF 4.0 to 4.2 are read; convert MDF 3 files, e.g. with asammdf's `MDF(...).convert('4.10')`)"
    )]
    Version { path: PathBuf, version: String },
    #[error(
        "{path}: truncated: {what} at byte {offset} needs {needed} bytes, the file has {file_len}"
    )]
    Truncated {
        path: PathBuf,
        what: String,
        offset: u64,
        needed: u64,
        file_len: u64,
    },
    #[error("{path}: block at byte {offset}: {message}")]
    Block {
        path: PathBuf,
        offset: u64,
        message: String,
    },
    #[error("{path}: link cycle in the {list} list: block at byte {offset} is reached twice")]
    LinkCycle {
        path: PathBuf,
        list: &'static str,
        offset: u64,
    },
    #[error("{path}: channel `{channel}` (group {group}): {message}")]
    Channel {
        path: PathBuf,
        channel: String,
        group: usize,
        message: String,
    },
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
}

impl MdfError {
    /// A [`MdfError::Block`] for the block at `offset` of `path`.
    pub(crate) fn block(path: &std::path::Path, offset: u64, message: impl Into<String>) -> Self {
        MdfError::Block {
            path: path.to_path_buf(),
            offset,
            message: message.into(),
        }
    }
}

/// The reader's and writer's result.
pub type Result<T> = std::result::Result<T, MdfError>;
