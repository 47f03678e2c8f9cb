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

pub mod archive;
mod error;
mod ffi;
mod fmu;
mod instance;
mod library_check;
pub mod model_description;
mod regular_file;
pub mod xml;

pub use archive::FmuSource;
pub use error::{CallError, ImportError};
pub use ffi::REQUIRED_SYMBOLS;
pub use fmu::{Fmu, PLATFORM, file_uri, read_model_description, read_model_description_of};
pub use instance::{Instance, LogRecord, Logger, Status, StatusKind, stderr_logger};
pub use model_description::ModelDescription;
