//! An unpacked FMU with its shared library loaded.
//!
//! Opening an FMU unpacks it (within the archive limits, see [`crate::archive`]) into a
//! temporary folder, reads its model description (within the XML limits, see [`crate::xml`]),
//! checks its shared library's headers against the file (`library_check`: a truncated or
//! foreign library is refused, never handed to the loader) and loads it. The temporary folder
//! is removed on every way out, see [`Fmu`].

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use percent_encoding::{AsciiSet, NON_ALPHANUMERIC, utf8_percent_encode};

use crate::archive::{self, FmuSource};
use crate::error::ImportError;
use crate::ffi::Api;
use crate::instance::{Instance, Logger};
use crate::model_description::ModelDescription;

/// Folder under `binaries/` for this platform.
#[cfg(all(target_os = "linux", target_pointer_width = "64"))]
pub const PLATFORM: &str = "linux64";
/// Folder under `binaries/` for this platform.
#[cfg(all(target_os = "macos", target_pointer_width = "64"))]
pub const PLATFORM: &str = "darwin64";
/// Folder under `binaries/` for this platform.
#[cfg(all(target_os = "windows", target_pointer_width = "64"))]
pub const PLATFORM: &str = "win64";

/// Characters kept as they are in a `file://` URI path: RFC 3986 unreserved, `/` and `:` (so a
/// Windows drive reads `file:///C:/…`, the form FMUs written for Windows expect).
const URI_PATH: &AsciiSet = &NON_ALPHANUMERIC
    .remove(b'-')
    .remove(b'.')
    .remove(b'_')
    .remove(b'~')
    .remove(b'/')
    .remove(b':');

/// Builds `file:///…` for an absolute path, percent-encoding everything but unreserved characters.
pub fn file_uri(path: &Path) -> String {
    let text = path.to_string_lossy().replace('\\', "/");
    let encoded = utf8_percent_encode(&text, URI_PATH).to_string();
    if encoded.starts_with('/') {
        format!("file://{encoded}")
    } else {
        format!("file:///{encoded}")
    }
}

/// Reads only the `modelDescription.xml` of an `.fmu` archive or unpacked FMU folder, without
/// unpacking or loading anything.
pub fn read_model_description(path: &Path) -> Result<ModelDescription, ImportError> {
    read_model_description_of(&FmuSource::Path(path.to_path_buf()))
}

/// [`read_model_description`] of an FMU wherever it is, also packed inside another archive.
pub fn read_model_description_of(source: &FmuSource) -> Result<ModelDescription, ImportError> {
    let shown = source.shown().join("modelDescription.xml");
    let text = match source {
        FmuSource::Path(path) if path.is_dir() => {
            crate::xml::read_file(&shown).map_err(|e| ImportError::Io {
                path: shown.clone(),
                source: e,
            })?
        }
        _ => crate::xml::decode_bytes(archive::read_entry_of(source, "modelDescription.xml")?),
    };
    ModelDescription::parse(&text).map_err(|e| ImportError::ModelDescription {
        path: shown,
        source: e,
    })
}

/// An FMU ready to instantiate: unpacked, model description read, library checked (see
/// `library_check`) and loaded, and every FMI 2.0 Co-Simulation function resolved.
///
/// An `.fmu` archive is unpacked into a temporary folder that is removed on every way out: on
/// an error while opening (before or after unpacking), and once the `Fmu` and all its
/// [`Instance`]s are dropped, also by a panic unwinding past them (an instance may read its
/// resources at any time, so the folder lives as long as the library it was loaded from, and
/// is removed right after that library is unloaded). Nothing hands that folder out other than
/// as a borrowed path ([`Fmu::unpacked_folder`]).
pub struct Fmu {
    source: PathBuf,
    folder: PathBuf,
    model_description: ModelDescription,
    resource_uri: CString,
    api: Arc<Api>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("source", &self.source)
            .field("model", &self.model_description.model_name)
            .finish()
    }
}

impl Fmu {
    /// Opens an `.fmu` archive (unpacked safely into a temporary folder removed on drop;
    /// only what the FMU needs to run here, see [`archive::fmu_needs`]) or an already unpacked
    /// FMU folder.
    pub fn open(path: &Path) -> Result<Self, ImportError> {
        Self::open_source(&FmuSource::Path(path.to_path_buf()))
    }

    /// [`Fmu::open`] of an FMU wherever it is: also an `.fmu` packed inside another archive (an
    /// `.ssp`), unpacked from there without being copied out first.
    pub fn open_source(source: &FmuSource) -> Result<Self, ImportError> {
        match source {
            FmuSource::Path(path) if path.is_dir() => Self::load(&source.shown(), path, None),
            _ => {
                let temporary = archive::unpack_fmu_to_temp(source, PLATFORM)?;
                let folder = temporary.path().to_path_buf();
                Self::load(&source.shown(), &folder, Some(temporary))
            }
        }
    }

    /// Loads the FMU unpacked in `folder` (opened from `source`); `temporary` is that folder
    /// when it was made for this FMU: removed on an error here, or handed to the `Api`.
    fn load(
        source: &Path,
        folder: &Path,
        temporary: Option<tempfile::TempDir>,
    ) -> Result<Self, ImportError> {
        let root = std::fs::canonicalize(folder).map_err(|e| ImportError::Io {
            path: folder.to_path_buf(),
            source: e,
        })?;
        let md_path = root.join("modelDescription.xml");
        let text = crate::xml::read_file(&md_path).map_err(|e| ImportError::Io {
            path: source.join("modelDescription.xml"),
            source: e,
        })?;
        let model_description =
            ModelDescription::parse(&text).map_err(|e| ImportError::ModelDescription {
                path: source.join("modelDescription.xml"),
                source: e,
            })?;
        let cs = model_description.co_simulation.as_ref().ok_or_else(|| {
            ImportError::NoCoSimulation {
                path: source.join("modelDescription.xml"),
            }
        })?;
        let library = root.join("binaries").join(PLATFORM).join(format!(
            "{}{}",
            cs.model_identifier,
            std::env::consts::DLL_SUFFIX
        ));
        if !library.is_file() {
            return Err(ImportError::Library {
                path: library,
                message: format!(
                    "no binary for {PLATFORM} (expected binaries/{PLATFORM}/{}{})",
                    cs.model_identifier,
                    std::env::consts::DLL_SUFFIX
                ),
            });
        }
        crate::library_check::check(&library)?;
        let api = Arc::new(Api::load(&library)?.owning_folder(temporary));
        let uri = file_uri(&root.join("resources"));
        let resource_uri = CString::new(uri.clone()).map_err(|_| ImportError::NulInString {
            what: "resource URI",
            value: uri,
        })?;
        Ok(Self {
            source: source.to_path_buf(),
            folder: folder.to_path_buf(),
            model_description,
            resource_uri,
            api,
        })
    }

    /// The path the FMU was opened from.
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// The folder holding the unpacked FMU.
    pub fn unpacked_folder(&self) -> &Path {
        &self.folder
    }

    /// The model description.
    pub fn model_description(&self) -> &ModelDescription {
        &self.model_description
    }

    /// The resource location passed to `fmi2Instantiate` (`file:///…/resources`).
    pub fn resource_uri(&self) -> &str {
        self.resource_uri.to_str().unwrap_or_default()
    }

    /// Creates a Co-Simulation instance, passing the model description's GUID.
    pub fn instantiate(
        &self,
        instance_name: &str,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Instance, ImportError> {
        self.instantiate_with_guid(
            instance_name,
            &self.model_description.guid,
            logger,
            logging_on,
        )
    }

    /// Like [`Fmu::instantiate`] with an explicit GUID (to check an FMU's GUID handling).
    pub fn instantiate_with_guid(
        &self,
        instance_name: &str,
        guid: &str,
        logger: Logger,
        logging_on: bool,
    ) -> Result<Instance, ImportError> {
        Instance::instantiate(
            Arc::clone(&self.api),
            instance_name,
            &self.model_description.model_name,
            guid,
            &self.resource_uri,
            logger,
            logging_on,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_percent_encodes() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/ü#/resources")),
            "file:///tmp/a%20b/%C3%BC%23/resources"
        );
    }

    #[test]
    fn file_uri_keeps_a_windows_drive_letter() {
        // A Windows path as text (the mapping is the same on every host).
        assert_eq!(
            file_uri(Path::new("C:\\Users\\a b\\resources")),
            "file:///C:/Users/a%20b/resources"
        );
    }
}
