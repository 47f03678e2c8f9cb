//! `fmuResourceLocation`: the `file:` URI of the unpacked FMU's `resources/` directory.
//!
//! Accepted forms (importers write all of them): `file:/abs/path`, `file:///abs/path`,
//! `file://localhost/abs/path`; the path is percent-decoded (`%20` → space). Other schemes
//! and other hosts are refused: the layer only reads local files.

use percent_encoding::percent_decode_str;
use std::path::PathBuf;

/// Why a resource location was refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum UriError {
    #[error("resource location \"{0}\" is not a file: URI")]
    NotFile(String),
    #[error("resource location \"{uri}\" names host \"{host}\"; only local files are supported")]
    RemoteHost { uri: String, host: String },
    #[error("resource location \"{0}\" has no absolute path")]
    NotAbsolute(String),
    #[error("resource location \"{0}\" is not valid UTF-8 after percent-decoding")]
    NotUtf8(String),
}

/// The local directory a `file:` URI names.
pub fn resource_path(uri: &str) -> Result<PathBuf, UriError> {
    let scheme_end = uri
        .find(':')
        .ok_or_else(|| UriError::NotFile(uri.to_owned()))?;
    if !uri[..scheme_end].eq_ignore_ascii_case("file") {
        return Err(UriError::NotFile(uri.to_owned()));
    }
    let rest = &uri[scheme_end + 1..];
    let path = if let Some(authority_and_path) = rest.strip_prefix("//") {
        let slash = authority_and_path
            .find('/')
            .ok_or_else(|| UriError::NotAbsolute(uri.to_owned()))?;
        let host = &authority_and_path[..slash];
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(UriError::RemoteHost {
                uri: uri.to_owned(),
                host: host.to_owned(),
            });
        }
        &authority_and_path[slash..]
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(UriError::NotAbsolute(uri.to_owned()));
    }
    // Query and fragment have no meaning for a directory.
    let path = path.split(['?', '#']).next().unwrap_or(path);
    let decoded = percent_decode_str(path)
        .decode_utf8()
        .map_err(|_| UriError::NotUtf8(uri.to_owned()))?;
    Ok(PathBuf::from(decoded.into_owned()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_the_three_local_forms() {
        for uri in [
            "file:/tmp/fmu/resources",
            "file:///tmp/fmu/resources",
            "file://localhost/tmp/fmu/resources",
            "FILE:///tmp/fmu/resources",
        ] {
            assert_eq!(
                resource_path(uri),
                Ok(PathBuf::from("/tmp/fmu/resources")),
                "{uri}"
            );
        }
    }

    #[test]
    fn keeps_trailing_slash_and_decodes_percent_escapes() {
        assert_eq!(
            resource_path("file:///tmp/my%20fmu/r%C3%A9sources/"),
            Ok(PathBuf::from("/tmp/my fmu/résources/"))
        );
    }

    #[test]
    fn refuses_other_schemes_hosts_and_relative_paths() {
        assert!(matches!(
            resource_path("http://example.invalid/x"),
            Err(UriError::NotFile(_))
        ));
        assert!(matches!(
            resource_path("file://server/share"),
            Err(UriError::RemoteHost { .. })
        ));
        assert!(matches!(
            resource_path("file:relative/dir"),
            Err(UriError::NotAbsolute(_))
        ));
        assert!(matches!(
            resource_path("/no/scheme"),
            Err(UriError::NotFile(_))
        ));
        assert!(matches!(
            resource_path("file:///bad%FF"),
            Err(UriError::NotUtf8(_))
        ));
    }
}
