//! Opening the files the command line reads (logs, tables, `vehicle.toml`).
//!
//! Only regular files are read, and only up to [`MAX_INPUT_BYTES`]: a device (`/dev/zero`), a
//! FIFO, a socket or a folder is refused by its metadata before it is opened, so nothing
//! blocks on it or reads forever.

use super::error::InputError;
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// The largest input file read: 4 GiB (a one-hour 100 Hz log is about 30 MiB).
pub const MAX_INPUT_BYTES: u64 = 4 << 30;

/// Opens the regular file at `path` for reading; returns it with its size in bytes.
///
/// The importer's check (`crankcheck_fmi2_import::regular_file::open`) does the work: the type
/// and size on the path's metadata before opening, a non-blocking open (a FIFO swapped in
/// meanwhile cannot block it), and the opened file's metadata again.
pub fn open(path: &Path) -> Result<(File, u64), InputError> {
    crankcheck_fmi2_import::regular_file::open(path, MAX_INPUT_BYTES).map_err(|source| {
        if source.kind() == std::io::ErrorKind::InvalidInput {
            InputError::File {
                path: path.to_path_buf(),
                message: source.to_string(),
            }
        } else {
            InputError::Read {
                path: path.to_path_buf(),
                source,
            }
        }
    })
}

/// The whole text of the regular file at `path` (see [`open`]), which must be UTF-8.
pub fn read_to_string(path: &Path) -> Result<String, InputError> {
    let (mut file, size) = open(path)?;
    let mut text = String::with_capacity(usize::try_from(size).unwrap_or(0));
    file.read_to_string(&mut text)
        .map_err(|source| InputError::Read {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_regular_file() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("a.csv");
        std::fs::write(&path, "time\n0\n").expect("write");
        assert_eq!(read_to_string(&path).expect("readable"), "time\n0\n");
        let (_, size) = open(&path).expect("readable");
        assert_eq!(size, 7);
    }

    #[test]
    fn refuses_a_folder_and_a_missing_file() {
        let dir = tempfile::tempdir().expect("temp dir");
        let message = open(dir.path()).unwrap_err().to_string();
        assert!(
            message.contains("not a regular file (a directory)"),
            "{message}"
        );
        let missing = dir.path().join("missing.csv");
        let message = open(&missing).unwrap_err().to_string();
        assert!(message.contains("missing.csv: cannot read"), "{message}");
    }

    #[cfg(unix)]
    #[test]
    fn refuses_a_device_and_a_fifo_without_blocking() {
        let message = open(Path::new("/dev/zero")).unwrap_err().to_string();
        assert_eq!(
            message,
            "/dev/zero: not a regular file (a character device); only regular files are read"
        );
        let dir = tempfile::tempdir().expect("temp dir");
        let fifo = dir.path().join("log.csv");
        let made = std::process::Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .expect("mkfifo runs");
        assert!(made.success());
        // Opening the FIFO for reading would wait for a writer: the check comes first.
        let message = read_to_string(&fifo).unwrap_err().to_string();
        assert!(message.contains("not a regular file (a FIFO)"), "{message}");
    }

    #[cfg(unix)]
    #[test]
    fn refuses_a_file_over_the_limit() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("big.csv");
        let file = File::create(&path).expect("create");
        // A sparse file: no disk is used for its size.
        file.set_len(MAX_INPUT_BYTES + 1).expect("set_len");
        let message = open(&path).unwrap_err().to_string();
        assert!(
            message.contains("the file has 4294967297 bytes, above the limit of 4294967296 bytes"),
            "{message}"
        );
        file.set_len(MAX_INPUT_BYTES).expect("set_len");
        assert_eq!(open(&path).expect("at the limit").1, MAX_INPUT_BYTES);
    }
}
