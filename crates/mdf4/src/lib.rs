//! A focused reader and writer of ASAM MDF 4 measurement files, and the alignment of signals
//! recorded at several rates to one time base.
//!
//! - [`MdfFile::open`] reads the catalog (data groups, channel groups, channels with their
//!   conversions, units and sources); [`MdfFile::read`] the samples of chosen channels only.
//! - [`resample`] aligns signals of different groups (rates) to one evenly sampled time base.
//! - [`write::Writer`] writes one channel group of f64 channels with a time master (MDF 4.10).
//!
//! What is read and what is refused is listed in `docs/mdf4.md`.

#![forbid(unsafe_code)]

mod block;
pub mod conversion;
mod data;
pub mod error;
pub mod file;
pub mod formula;
pub mod read;
pub mod resample;
pub mod write;

pub use error::{MdfError, Result};
pub use file::{Channel, Group, MdfFile};
pub use read::{ChannelRef, Signal};

/// Whether the first bytes of a file are MDF's identification (`MDF     ` or `UnFinMF `).
pub fn has_mdf_magic(first_bytes: &[u8]) -> bool {
    first_bytes.starts_with(b"MDF     ") || first_bytes.starts_with(b"UnFinMF ")
}
