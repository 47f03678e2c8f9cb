//! Opening the files a user names: regular files only, never blocking, with a size limit.
//!
//! A path from the user (an `.fmu` or `.ssp` archive, an XML file, an FMU's shared library) may
//! name a FIFO, a device, a socket or a folder; reading such a path may block forever (a FIFO
//! without a writer) or never end (`/dev/zero`). Such a path is refused by its metadata before
//! it is opened; it is then opened with `O_NONBLOCK` (on Unix), so that a FIFO put in its place
//! in between cannot block the open, and the opened file's own metadata is checked again. A file
//! above its size limit is refused before anything is read, and a file that grows while it is
//! read is cut off one byte past its limit and refused too.
//!
//! The errors are plain [`std::io::Error`]s of kind `InvalidInput`; the caller names the path.

use std::fs::{File, Metadata};
use std::io::{self, Read};
use std::path::Path;

/// What kind of file `meta` describes, for an error message ("a FIFO", "a directory", …).
fn kind_of(meta: &Metadata) -> &'static str {
    let file_type = meta.file_type();
    if file_type.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if file_type.is_fifo() {
            return "a FIFO";
        }
        if file_type.is_char_device() {
            return "a character device";
        }
        if file_type.is_block_device() {
            return "a block device";
        }
        if file_type.is_socket() {
            return "a socket";
        }
    }
    "not a file"
}

/// Checks that `meta` is a regular file of at most `limit_bytes`; returns its size.
fn check(meta: &Metadata, limit_bytes: u64) -> io::Result<u64> {
    if !meta.is_file() {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "not a regular file ({}); only regular files are read",
                kind_of(meta)
            ),
        ));
    }
    if meta.len() > limit_bytes {
        return Err(too_large(meta.len(), limit_bytes));
    }
    Ok(meta.len())
}

fn too_large(size_bytes: u64, limit_bytes: u64) -> io::Error {
    io::Error::new(
        io::ErrorKind::InvalidInput,
        format!("the file has {size_bytes} bytes, above the limit of {limit_bytes} bytes"),
    )
}

/// Opens the regular file `path` of at most `limit_bytes` for reading, without blocking on
/// a FIFO; returns the file and its size in bytes.
pub fn open(path: &Path, limit_bytes: u64) -> io::Result<(File, u64)> {
    check(&std::fs::metadata(path)?, limit_bytes)?;
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    // The path may have changed between the first check and the open: check what was opened.
    let size_bytes = check(&file.metadata()?, limit_bytes)?;
    Ok((file, size_bytes))
}

/// The whole content of the regular file `path` of at most `limit_bytes`.
pub(crate) fn read(path: &Path, limit_bytes: u64) -> io::Result<Vec<u8>> {
    let (file, size_bytes) = open(path, limit_bytes)?;
    let mut bytes = Vec::with_capacity(usize::try_from(size_bytes).unwrap_or(0));
    let read_bytes = file
        .take(limit_bytes.saturating_add(1))
        .read_to_end(&mut bytes)?;
    if read_bytes as u64 > limit_bytes {
        return Err(too_large(read_bytes as u64, limit_bytes));
    }
    Ok(bytes)
}
