//! `fmuResourceLocation`: the `file:` URI of the unpacked FMU's `resources/` directory.
//!
//! A URI is first split into a host and a percent-decoded path ([`parse_file_uri`]), then
//! mapped to a local path by one of two pure functions, whichever fits the platform the FMU
//! runs on ([`resource_path`] chooses; both are tested on every host):
//!
//! * [`posix_path`] (Linux, macOS): `file:/abs/path`, `file:///abs/path`,
//!   `file://localhost/abs/path`. Other hosts are refused: the layer only reads local files.
//!   A backslash is an ordinary character of a file name there.
//! * [`windows_path`] (Windows): what Windows importers write, with forward or backslashes:
//!   `file:///C:/dir/resources`, `file:/C:/dir`, `file:C:/dir`, `file://localhost/C:/dir`,
//!   `file:///C|/dir` (the legacy drive form), `file:///C%3A/dir`, and UNC shares as
//!   `file://server/share/dir`, `file:////server/share/dir` or `file://///server/share/dir`.
//!   A path without a drive letter or a server is refused (Windows would resolve it on the
//!   current drive, which is not where the importer unpacked the FMU).
//!
//! The path is percent-decoded (`%20` → space) as UTF-8; a query or fragment is dropped.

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
    #[error(
        "resource location \"{0}\" has no absolute Windows path: expected a drive letter \
         (file:///C:/dir) or a server and share (file://server/share/dir)"
    )]
    NotAbsoluteWindows(String),
    #[error("resource location \"{0}\" is not valid UTF-8 after percent-decoding")]
    NotUtf8(String),
}

/// A `file:` URI split into its authority and its percent-decoded path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileUri {
    /// The host of `file://host/…`; `None` for `file:/…`, `file:path` and an empty host.
    pub host: Option<String>,
    /// The decoded path, as written after the authority (it starts with `/` unless the URI was
    /// `file:path`); backslashes are kept as they are.
    pub path: String,
}

/// Splits a `file:` URI (scheme case-insensitive) into host and decoded path.
///
/// `\` counts as `/` only where it opens the authority (`file:\\server\share`), which only a
/// Windows importer writes; inside the path it is left for the mapping to interpret.
pub fn parse_file_uri(uri: &str) -> Result<FileUri, UriError> {
    let scheme_end = uri
        .find(':')
        .ok_or_else(|| UriError::NotFile(uri.to_owned()))?;
    if !uri[..scheme_end].eq_ignore_ascii_case("file") {
        return Err(UriError::NotFile(uri.to_owned()));
    }
    let rest = &uri[scheme_end + 1..];
    // Query and fragment have no meaning for a directory.
    let rest = rest.split(['?', '#']).next().unwrap_or(rest);
    let (host, path) = match rest
        .strip_prefix("//")
        .or_else(|| rest.strip_prefix("\\\\"))
    {
        Some(authority_and_path) => {
            let slash = authority_and_path
                .find(['/', '\\'])
                .unwrap_or(authority_and_path.len());
            let host = &authority_and_path[..slash];
            let host = (!host.is_empty()).then(|| decode(host, uri)).transpose()?;
            (host, &authority_and_path[slash..])
        }
        None => (None, rest),
    };
    Ok(FileUri {
        host,
        path: decode(path, uri)?,
    })
}

/// Percent-decodes one part of `uri` as UTF-8.
fn decode(part: &str, uri: &str) -> Result<String, UriError> {
    percent_decode_str(part)
        .decode_utf8()
        .map(|text| text.into_owned())
        .map_err(|_| UriError::NotUtf8(uri.to_owned()))
}

/// Whether `host` names this machine (no host, or `localhost` in any case).
fn is_local(host: Option<&str>) -> bool {
    host.is_none_or(|h| h.eq_ignore_ascii_case("localhost"))
}

/// The POSIX path a `file:` URI names: an absolute path on this machine.
pub fn posix_path(uri: &str) -> Result<PathBuf, UriError> {
    let parsed = parse_file_uri(uri)?;
    if let Some(host) = parsed.host.as_deref().filter(|h| !is_local(Some(h))) {
        return Err(UriError::RemoteHost {
            uri: uri.to_owned(),
            host: host.to_owned(),
        });
    }
    if !parsed.path.starts_with('/') {
        return Err(UriError::NotAbsolute(uri.to_owned()));
    }
    Ok(PathBuf::from(parsed.path))
}

/// The Windows path a `file:` URI names, as text: `C:\dir\resources` or
/// `\\server\share\dir` (`/` and `\` both separate; the trailing separator is kept).
pub fn windows_path(uri: &str) -> Result<String, UriError> {
    let parsed = parse_file_uri(uri)?;
    let not_absolute = || UriError::NotAbsoluteWindows(uri.to_owned());
    let path = parsed.path.replace('/', "\\");
    if !is_local(parsed.host.as_deref()) {
        let host = parsed.host.as_deref().unwrap_or_default();
        return unc_path(host, &path).ok_or_else(not_absolute);
    }
    // `\C:\dir` (from file:///C:/dir or file:/C:/dir) or `C:\dir` (from file:C:/dir).
    let rooted = path.strip_prefix('\\').unwrap_or(&path);
    if let Some(drive_path) = drive_path(rooted) {
        return Ok(drive_path);
    }
    // file:////server/share/dir and file://///server/share/dir: a UNC path inside the path.
    if parsed.host.is_none()
        && let Some(unc) = path.strip_prefix("\\\\")
    {
        let unc = unc.strip_prefix('\\').unwrap_or(unc);
        if let Some((host, share_path)) = unc.split_once('\\') {
            return unc_path(host, &format!("\\{share_path}")).ok_or_else(not_absolute);
        }
    }
    Err(not_absolute())
}

/// `C:\dir` from `C:\dir`, `C|\dir` or `C:` (drive letters are upper-cased); `None` if the
/// text does not start with a drive.
fn drive_path(text: &str) -> Option<String> {
    let mut chars = text.chars();
    let letter = chars.next().filter(char::is_ascii_alphabetic)?;
    if !matches!(chars.next(), Some(':' | '|')) {
        return None;
    }
    let tail = chars.as_str();
    if !(tail.is_empty() || tail.starts_with('\\')) {
        return None;
    }
    let tail = if tail.is_empty() { "\\" } else { tail };
    Some(format!("{}:{tail}", letter.to_ascii_uppercase()))
}

/// `\\host\share\dir` from the host and `\share\dir`; `None` without a host or share name.
fn unc_path(host: &str, path: &str) -> Option<String> {
    let share = path.strip_prefix('\\')?;
    let share_name = share.split('\\').next().unwrap_or_default();
    if host.is_empty() || share_name.is_empty() || host.contains('\\') {
        return None;
    }
    Some(format!("\\\\{host}\\{share}"))
}

/// The local directory a `file:` URI names, mapped as the platform the FMU runs on reads it.
pub fn resource_path(uri: &str) -> Result<PathBuf, UriError> {
    if cfg!(windows) {
        windows_path(uri).map(PathBuf::from)
    } else {
        posix_path(uri)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_the_three_local_posix_forms() {
        for uri in [
            "file:/tmp/fmu/resources",
            "file:///tmp/fmu/resources",
            "file://localhost/tmp/fmu/resources",
            "file://LocalHost/tmp/fmu/resources",
            "FILE:///tmp/fmu/resources",
        ] {
            assert_eq!(
                posix_path(uri),
                Ok(PathBuf::from("/tmp/fmu/resources")),
                "{uri}"
            );
        }
    }

    #[test]
    fn posix_keeps_trailing_slash_backslashes_and_decodes_percent_escapes() {
        assert_eq!(
            posix_path("file:///tmp/my%20fmu/r%C3%A9sources/"),
            Ok(PathBuf::from("/tmp/my fmu/résources/"))
        );
        assert_eq!(
            posix_path("file:///tmp/a%23b/c%3Fd?query#fragment"),
            Ok(PathBuf::from("/tmp/a#b/c?d"))
        );
        assert_eq!(
            posix_path("file:///tmp/back\\slash"),
            Ok(PathBuf::from("/tmp/back\\slash"))
        );
        // A Windows location read on a POSIX host is a path like any other.
        assert_eq!(posix_path("file:///C:/dir"), Ok(PathBuf::from("/C:/dir")));
    }

    #[test]
    fn posix_refuses_other_schemes_hosts_and_relative_paths() {
        assert!(matches!(
            posix_path("http://example.invalid/x"),
            Err(UriError::NotFile(_))
        ));
        assert!(matches!(
            posix_path("file://server/share"),
            Err(UriError::RemoteHost { .. })
        ));
        assert!(matches!(
            posix_path("file:relative/dir"),
            Err(UriError::NotAbsolute(_))
        ));
        assert!(matches!(
            posix_path("file:C:/dir"),
            Err(UriError::NotAbsolute(_))
        ));
        assert!(matches!(
            posix_path("file://localhost"),
            Err(UriError::NotAbsolute(_))
        ));
        assert!(matches!(
            posix_path("/no/scheme"),
            Err(UriError::NotFile(_))
        ));
        assert!(matches!(
            posix_path("file:///bad%FF"),
            Err(UriError::NotUtf8(_))
        ));
    }

    #[test]
    fn windows_drive_forms_map_to_the_drive_path() {
        for uri in [
            "file:///C:/dir/resources",
            "file:/C:/dir/resources",
            "file:C:/dir/resources",
            "file://localhost/C:/dir/resources",
            "file://LOCALHOST/C:/dir/resources",
            "file:///c:/dir/resources",
            "file:///C|/dir/resources",
            "file:///C%3A/dir/resources",
            "file:///C%3a/dir%2Fresources",
            "file:///C:\\dir\\resources",
            "file:C:\\dir\\resources",
            "file:///C:/dir\\resources",
            "file:///C:/dir/resources?x=1#y",
        ] {
            assert_eq!(
                windows_path(uri).as_deref(),
                Ok("C:\\dir\\resources"),
                "{uri}"
            );
        }
        assert_eq!(windows_path("file:///Z:/").as_deref(), Ok("Z:\\"));
        assert_eq!(windows_path("file:///Z:").as_deref(), Ok("Z:\\"));
        assert_eq!(
            windows_path("file:///C:/dir/resources/").as_deref(),
            Ok("C:\\dir\\resources\\")
        );
    }

    #[test]
    fn windows_decodes_spaces_and_non_ascii_characters() {
        assert_eq!(
            windows_path("file:///C:/Program%20Files/my%20fmu/r%C3%A9sources").as_deref(),
            Ok("C:\\Program Files\\my fmu\\résources")
        );
        assert_eq!(
            windows_path("file:///C:/Program Files/my fmu/resources").as_deref(),
            Ok("C:\\Program Files\\my fmu\\resources")
        );
        assert_eq!(
            windows_path("file:///D:/a%23b/c%25d").as_deref(),
            Ok("D:\\a#b\\c%d")
        );
    }

    #[test]
    fn windows_unc_forms_map_to_the_share() {
        for uri in [
            "file://server/share/dir/resources",
            "file:////server/share/dir/resources",
            "file://///server/share/dir/resources",
            "file:\\\\server\\share\\dir\\resources",
            "file://server\\share\\dir\\resources",
            "file://server/share/dir%5Cresources",
        ] {
            assert_eq!(
                windows_path(uri).as_deref(),
                Ok("\\\\server\\share\\dir\\resources"),
                "{uri}"
            );
        }
        assert_eq!(
            windows_path("file://file%20server/my%20share/x").as_deref(),
            Ok("\\\\file server\\my share\\x")
        );
    }

    #[test]
    fn windows_refuses_paths_without_drive_or_share() {
        for uri in [
            "file:///dir/resources",
            "file:/dir",
            "file:relative/dir",
            "file://localhost/dir",
            "file://server",
            "file://server/",
            "file:////server",
            "file:////server/",
            "file:///CD:/dir",
            "file:///C:dir",
        ] {
            assert!(
                matches!(windows_path(uri), Err(UriError::NotAbsoluteWindows(_))),
                "{uri}: {:?}",
                windows_path(uri)
            );
        }
        assert!(matches!(
            windows_path("https://server/share"),
            Err(UriError::NotFile(_))
        ));
        assert!(matches!(
            windows_path("file:///C:/bad%FF"),
            Err(UriError::NotUtf8(_))
        ));
    }

    #[test]
    fn the_refusal_names_the_location_and_the_expected_forms() {
        let message = windows_path("file:///dir/resources")
            .unwrap_err()
            .to_string();
        assert!(message.contains("\"file:///dir/resources\""), "{message}");
        assert!(message.contains("file:///C:/dir"), "{message}");
    }

    #[test]
    fn resource_path_uses_the_mapping_of_this_platform() {
        let uri = "file:///C:/dir/resources";
        let expected = if cfg!(windows) {
            PathBuf::from("C:\\dir\\resources")
        } else {
            PathBuf::from("/C:/dir/resources")
        };
        assert_eq!(resource_path(uri), Ok(expected));
    }
}
