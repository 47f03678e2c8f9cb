//! Errors of the importer.

use std::path::PathBuf;

use crate::instance::Status;
use crate::xml::XmlError;

/// Everything that can go wrong while unpacking, reading, loading or calling an FMU.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The archive is not a readable zip file.
    #[error("{path}: not a readable zip archive: {message}")]
    Archive {
        /// The archive.
        path: PathBuf,
        /// The cause.
        message: String,
    },
    /// An FMU packed in another archive is not there (or is a folder there).
    #[error("{archive}: the archive has no file \"{entry}\"")]
    MissingEntry {
        /// The archive.
        archive: PathBuf,
        /// The entry's name.
        entry: String,
    },
    /// An archive entry would land outside the unpack folder (or is a link); nothing was unpacked.
    #[error("{archive}: refused entry \"{entry}\": {reason}; nothing was unpacked")]
    UnsafeEntry {
        /// The archive.
        archive: PathBuf,
        /// The entry's name as stored in the archive.
        entry: String,
        /// Why it is refused.
        reason: &'static str,
    },
    /// An archive entry declares or inflates to more than a limit (size per entry, compression
    /// ratio, its own declared size, or the size of a file read into memory).
    #[error("{archive}: refused entry \"{entry}\": {reason}")]
    EntryLimit {
        /// The archive.
        archive: PathBuf,
        /// The entry's name as stored in the archive.
        entry: String,
        /// Which limit, with the entry's value and the limit's.
        reason: String,
    },
    /// The entries to unpack declare more than the total unpacked size limit together, or the
    /// archive's list of entries is larger than its limit; nothing was unpacked.
    #[error("{archive}: refused: {reason}; nothing was unpacked")]
    ArchiveLimit {
        /// The archive.
        archive: PathBuf,
        /// Which limit, with the archive's value and the limit's.
        reason: String,
    },
    /// `modelDescription.xml` is malformed or has a value that cannot be read.
    #[error("{path}: {source}")]
    ModelDescription {
        /// The file.
        path: PathBuf,
        /// Line and message.
        source: XmlError,
    },
    /// The FMU has no Co-Simulation interface.
    #[error(
        "{path}: the FMU has no <CoSimulation> element (Model Exchange only FMUs are not supported)"
    )]
    NoCoSimulation {
        /// The model description.
        path: PathBuf,
    },
    /// The shared library is missing or cannot be loaded.
    #[error("{path}: cannot load the FMU's shared library: {message}")]
    Library {
        /// The library.
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// Required FMI 2.0 functions are not exported by the shared library.
    #[error("{path}: missing FMI 2.0 Co-Simulation function(s): {}", .symbols.join(", "))]
    MissingSymbols {
        /// The library.
        path: PathBuf,
        /// Names of the missing functions.
        symbols: Vec<&'static str>,
    },
    /// A name or string passed to the FMU contains a NUL byte.
    #[error("{what} \"{value}\" contains a NUL byte")]
    NulInString {
        /// What the string is.
        what: &'static str,
        /// The string (NUL bytes shown as `\0`).
        value: String,
    },
    /// `fmi2Instantiate` returned NULL.
    #[error(
        "fmi2Instantiate returned NULL for instance \"{instance}\" of model \"{model}\" (GUID {guid}); see the FMU's log messages"
    )]
    InstantiateFailed {
        /// Instance name.
        instance: String,
        /// Model name.
        model: String,
        /// GUID passed.
        guid: String,
    },
    /// An FMI function call returned `fmi2Discard`, `fmi2Error`, `fmi2Fatal` or `fmi2Pending`.
    #[error(transparent)]
    Call(#[from] CallError),
}

/// An FMI function returned a status other than `fmi2OK` or `fmi2Warning`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("instance \"{instance}\": {function} returned {status}")]
pub struct CallError {
    /// Instance name.
    pub instance: String,
    /// FMI function name.
    pub function: &'static str,
    /// The status returned.
    pub status: Status,
}
