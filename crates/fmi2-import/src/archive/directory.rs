//! The size limit of a zip archive's central directory (its list of entries).
//!
//! Opening a zip archive reads its whole central directory into memory, a few hundred bytes per
//! entry: a small file listing millions of empty entries would take gigabytes and minutes before
//! a single entry is looked at. So the reader handed to the zip crate counts the bytes read
//! while the archive is being opened and fails past [`MAX_DIRECTORY_BYTES`]; the count stops
//! once the archive is open (entries are bounded by the entry limits instead).

use std::cell::Cell;
use std::io::{self, Read, Seek, SeekFrom};
use std::path::Path;
use std::rc::Rc;

use crate::error::ImportError;

/// The most bytes read while a zip archive is opened (8 MiB): its central directory, and the
/// search for that directory's end. About 80 000 entries with 50-character names fit.
pub const MAX_DIRECTORY_BYTES: u64 = 8 << 20;

/// The bytes left to read while an archive is being opened; `None` once it is open.
#[derive(Debug)]
struct Budget {
    left_bytes: Cell<Option<u64>>,
    exceeded: Cell<bool>,
}

/// A reader that fails once it has read more than its budget, while the budget is counted.
pub(crate) struct Budgeted<R> {
    inner: R,
    budget: Rc<Budget>,
}

impl<R> Budgeted<R> {
    /// The reader inside.
    pub(crate) fn into_inner(self) -> R {
        self.inner
    }
}

impl<R: Read> Read for Budgeted<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let Some(left_bytes) = self.budget.left_bytes.get() else {
            return self.inner.read(buf);
        };
        let n = self.inner.read(buf)?;
        if n as u64 > left_bytes {
            self.budget.exceeded.set(true);
            return Err(io::Error::other(format!(
                "more than {MAX_DIRECTORY_BYTES} bytes read to list the entries"
            )));
        }
        self.budget.left_bytes.set(Some(left_bytes - n as u64));
        Ok(n)
    }
}

impl<R: Seek> Seek for Budgeted<R> {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        self.inner.seek(to)
    }
}

/// Opens the zip archive read by `reader` (the archive `archive`, for messages), reading at
/// most [`MAX_DIRECTORY_BYTES`] to do so; more is an [`ImportError::ArchiveLimit`].
pub(crate) fn open_zip<R: Read + Seek>(
    reader: R,
    archive: &Path,
) -> Result<zip::ZipArchive<Budgeted<R>>, ImportError> {
    let budget = Rc::new(Budget {
        left_bytes: Cell::new(Some(MAX_DIRECTORY_BYTES)),
        exceeded: Cell::new(false),
    });
    let opened = zip::ZipArchive::new(Budgeted {
        inner: reader,
        budget: Rc::clone(&budget),
    });
    budget.left_bytes.set(None);
    match opened {
        Ok(zip) => Ok(zip),
        // Whatever the zip crate made of the failed read, the budget is the cause.
        Err(_) if budget.exceeded.get() => Err(ImportError::ArchiveLimit {
            archive: archive.to_path_buf(),
            reason: format!(
                "listing its entries (the central directory, and the search for its end) takes \
                 more than the limit of {MAX_DIRECTORY_BYTES} bytes: too many entries, or not a \
                 zip archive"
            ),
        }),
        Err(e) => Err(ImportError::Archive {
            path: archive.to_path_buf(),
            message: e.to_string(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_counts_only_while_the_archive_is_opened() {
        let budget = Rc::new(Budget {
            left_bytes: Cell::new(Some(10)),
            exceeded: Cell::new(false),
        });
        let data = [1u8; 64];
        let mut r = Budgeted {
            inner: io::Cursor::new(&data[..]),
            budget: Rc::clone(&budget),
        };
        let mut buf = [0u8; 6];
        assert_eq!(r.read(&mut buf).unwrap(), 6);
        assert!(r.read(&mut buf).is_err());
        assert!(budget.exceeded.get());
        budget.left_bytes.set(None);
        assert_eq!(r.read(&mut buf).unwrap(), 6);
    }
}
