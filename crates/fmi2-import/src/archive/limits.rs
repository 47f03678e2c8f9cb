//! Size limits of archive entries, checked on what an entry declares before anything is
//! written, and on what it actually inflates to while it is streamed.
//!
//! An entry's declared size is only the archive's claim: [`copy_at_most`] counts the bytes an
//! entry really inflates to and stops one byte past its declared size, before writing that
//! byte. So the declared sizes, checked against the limits first, bound what is written and
//! read, whatever the headers say.

use std::io::{self, Read, Write};

/// The largest unpacked size of one entry, in bytes (1 GiB), declared or actual.
pub const MAX_ENTRY_BYTES: u64 = 1 << 30;

/// The largest unpacked size of all entries unpacked from one archive together, in bytes
/// (4 GiB).
pub const MAX_TOTAL_UNPACKED_BYTES: u64 = 4 << 30;

/// The largest ratio of unpacked to compressed size of an entry above
/// [`RATIO_CHECKED_ABOVE_BYTES`]. Deflate cannot shrink data more than about 1030-fold; real
/// tables, libraries and XML files shrink 2- to 50-fold.
pub const MAX_COMPRESSION_RATIO: u64 = 1000;

/// Entries of at most this unpacked size (1 MiB) are not checked for their compression ratio:
/// a small table of zeros may shrink more than [`MAX_COMPRESSION_RATIO`]-fold and is harmless.
pub const RATIO_CHECKED_ABOVE_BYTES: u64 = 1 << 20;

/// The largest archive file (`.fmu`, `.ssp`) opened, in bytes (8 GiB).
pub const MAX_ARCHIVE_BYTES: u64 = 8 << 30;

/// Checks the sizes an entry declares, `size_bytes` unpacked from `compressed_bytes`, against
/// [`MAX_ENTRY_BYTES`] and [`MAX_COMPRESSION_RATIO`]; the error says which limit, with the
/// entry's value and the limit's.
pub(crate) fn check_declared(size_bytes: u64, compressed_bytes: u64) -> Result<(), String> {
    if size_bytes > MAX_ENTRY_BYTES {
        return Err(format!(
            "it declares {size_bytes} bytes unpacked, above the limit of {MAX_ENTRY_BYTES} bytes \
             per entry"
        ));
    }
    if size_bytes > RATIO_CHECKED_ABOVE_BYTES
        && size_bytes > compressed_bytes.saturating_mul(MAX_COMPRESSION_RATIO)
    {
        return Err(format!(
            "it declares {size_bytes} bytes unpacked from {compressed_bytes} compressed, a ratio \
             above the limit of {MAX_COMPRESSION_RATIO} to 1 (checked for entries above \
             {RATIO_CHECKED_ABOVE_BYTES} bytes)"
        ));
    }
    Ok(())
}

/// Checks the total `total_bytes` the entries to unpack declare against
/// [`MAX_TOTAL_UNPACKED_BYTES`].
pub(crate) fn check_total(total_bytes: u64) -> Result<(), String> {
    if total_bytes > MAX_TOTAL_UNPACKED_BYTES {
        return Err(format!(
            "its entries declare {total_bytes} bytes unpacked in all, above the limit of \
             {MAX_TOTAL_UNPACKED_BYTES} bytes"
        ));
    }
    Ok(())
}

/// Why [`copy_at_most`] stopped.
#[derive(Debug)]
pub(crate) enum CopyError {
    /// Reading (inflating) the entry failed.
    Read(io::Error),
    /// Writing the copy failed.
    Write(io::Error),
    /// The entry inflates to more than it declares.
    Oversized {
        /// The declared size, in bytes.
        declared_bytes: u64,
    },
}

impl CopyError {
    /// The reason of an [`crate::ImportError::EntryLimit`] for [`CopyError::Oversized`].
    pub(crate) fn oversized_reason(declared_bytes: u64) -> String {
        format!(
            "it inflates to more than the {declared_bytes} bytes its header declares; stopped \
             there"
        )
    }
}

/// Copies `from` into `to` in pieces of 64 KiB (memory stays bounded whatever the entry's
/// size); a byte past `declared_bytes` is an error before it is written. Returns the number of
/// bytes copied.
pub(crate) fn copy_at_most(
    from: &mut impl Read,
    to: &mut impl Write,
    declared_bytes: u64,
) -> Result<u64, CopyError> {
    let mut buffer = vec![0u8; 64 << 10];
    let mut copied_bytes = 0u64;
    loop {
        let n = match from.read(&mut buffer) {
            Ok(0) => return Ok(copied_bytes),
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(CopyError::Read(e)),
        };
        let left = declared_bytes - copied_bytes;
        if n as u64 > left {
            return Err(CopyError::Oversized { declared_bytes });
        }
        to.write_all(&buffer[..n]).map_err(CopyError::Write)?;
        copied_bytes += n as u64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declared_sizes_are_checked_against_each_limit() {
        assert!(check_declared(MAX_ENTRY_BYTES, MAX_ENTRY_BYTES).is_ok());
        let err = check_declared(MAX_ENTRY_BYTES + 1, MAX_ENTRY_BYTES).unwrap_err();
        assert!(
            err.contains("1073741825") && err.contains("1073741824"),
            "{err}"
        );
        // Exactly 1000 to 1 passes, one byte more does not.
        assert!(check_declared(2_000_000, 2_000).is_ok());
        let err = check_declared(2_000_001, 2_000).unwrap_err();
        assert!(
            err.contains("2000001") && err.contains("1000 to 1"),
            "{err}"
        );
        // Small entries are not checked for their ratio, not even with nothing compressed.
        assert!(check_declared(RATIO_CHECKED_ABOVE_BYTES, 0).is_ok());
        assert!(check_declared(RATIO_CHECKED_ABOVE_BYTES + 1, 0).is_err());
        assert!(check_total(MAX_TOTAL_UNPACKED_BYTES).is_ok());
        assert!(check_total(MAX_TOTAL_UNPACKED_BYTES + 1).is_err());
    }

    #[test]
    fn a_copy_stops_before_writing_a_byte_past_the_declared_size() {
        let data: Vec<u8> = (0..200_000u32).map(|i| i as u8).collect();
        let mut out = Vec::new();
        assert_eq!(
            copy_at_most(&mut data.as_slice(), &mut out, 200_000).unwrap(),
            200_000
        );
        assert_eq!(out, data);
        let mut out = Vec::new();
        let err = copy_at_most(&mut data.as_slice(), &mut out, 199_999).unwrap_err();
        assert!(matches!(
            err,
            CopyError::Oversized {
                declared_bytes: 199_999
            }
        ));
        // Nothing past the declared size was written (whole pieces before it may be).
        assert!(out.len() <= 199_999 && data.starts_with(&out));
    }
}
