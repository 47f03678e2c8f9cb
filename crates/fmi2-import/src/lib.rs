//! Import of FMI 2.0 Co-Simulation FMUs from any exporter.
//!
//! - [`archive`]: safe unpacking of an `.fmu` (no entry may land outside the unpack folder),
//!   also of one packed inside an `.ssp` ([`FmuSource`]), read in place.
//! - [`model_description`]: a tolerant `modelDescription.xml` reader built on [`xml`].
//! - [`Fmu`]: the unpacked FMU with its shared library loaded and **every** FMI 2.0
//!   Co-Simulation function resolved right after loading.
//! - [`Instance`]: a safe wrapper around one `fmi2Component`; every call returns a `Result`
//!   (`fmi2OK`/`fmi2Warning` on the `Ok` side, `fmi2Discard`/`fmi2Error`/`fmi2Fatal` as errors),
//!   and dropping it frees the instance.
//!
//! The FMU's log messages go through a C shim (`csrc/logger.c`: the FMI logger callback is a
//! C-variadic function, which stable Rust cannot define) that formats them with `vsnprintf`
//! and hands them to a [`Logger`] with the instance name.
//!
//! All `unsafe` code of the import side lives in this crate; each block states its invariant
//! in a `// SAFETY:` comment.
//!
//! # Untrusted input
//!
//! An FMU or `.ssp` may come from anyone; what it holds can refuse to be read, never crash,
//! hang or exhaust the machine. Each limit is a named constant, documented where it is checked:
//!
//! | what | limit | where |
//! |---|---|---|
//! | XML nesting | [`xml::MAX_XML_DEPTH`] = 256 levels | [`xml`] |
//! | XML file, or XML entry read into memory | [`xml::MAX_XML_BYTES`] = 128 MiB | [`xml`], [`archive`] |
//! | archive file (`.fmu`, `.ssp`) | [`archive::MAX_ARCHIVE_BYTES`] = 8 GiB | [`archive`] |
//! | bytes read to list an archive's entries (central directory) | [`archive::MAX_DIRECTORY_BYTES`] = 8 MiB | [`archive`] |
//! | one entry, declared and actual | [`archive::MAX_ENTRY_BYTES`] = 1 GiB | [`archive`] |
//! | compression ratio of an entry above [`archive::RATIO_CHECKED_ABOVE_BYTES`] (1 MiB) | [`archive::MAX_COMPRESSION_RATIO`] = 1000 | [`archive`] |
//! | all entries unpacked from one archive | [`archive::MAX_TOTAL_UNPACKED_BYTES`] = 4 GiB | [`archive`] |
//! | actual inflated size of an entry | its declared size | [`archive`] |
//!
//! Only regular files are read: a path naming a FIFO, a device, a socket or (where a file is
//! expected) a folder is refused by its metadata and never opened in a blocking way. The shared
//! library's headers are checked against its file size before it is loaded, as a truncated
//! library would kill the process with SIGBUS inside the loader. An FMU's temporary unpack
//! folder is removed on every way out of the importer (see [`Fmu`]).

pub mod archive;
mod error;
mod ffi;
mod fmu;
mod instance;
mod library_check;
pub mod model_description;
pub mod regular_file;
pub mod xml;

pub use archive::FmuSource;
pub use error::{CallError, ImportError};
pub use ffi::REQUIRED_SYMBOLS;
pub use fmu::{Fmu, PLATFORM, file_uri, read_model_description, read_model_description_of};
pub use instance::{Instance, LogRecord, Logger, Status, StatusKind, stderr_logger};
pub use model_description::ModelDescription;
