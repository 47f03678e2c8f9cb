//! Safe unpacking of zip archives (`.fmu`, `.ssp`).
//!
//! Every entry name is checked *before* anything is written: an absolute path, a drive prefix,
//! a `..` component, a NUL byte or a symbolic link refuses the whole archive with an error that
//! names the entry. Files are then created with `create_new` inside the target folder only.
//!
//! Sizes are bounded (see [`limits`](self#limits)): every entry to unpack is checked on what it
//! declares before anything is written, then streamed to disk in 64 KiB pieces (memory stays
//! bounded, an entry is never read whole), counting what it really inflates to; an entry that
//! inflates past its declared size is stopped there and its partial file removed. (The zip
//! reader counts too and usually stops first: the error is then an [`ImportError::Io`] of
//! `archive/entry`, "File is larger than its declared uncompressed size".)
//!
//! An FMU may also be unpacked straight from inside another archive ([`FmuSource::Packed`], an
//! `.fmu` in an `.ssp`): a stored entry is read as a byte range of the outer file; a compressed
//! one is inflated, within the same limits, into an anonymous temporary file (it has no name on
//! disk, so nothing is left behind however the process ends).
//!
//! # Limits
//!
//! - an archive file: a regular file (never a FIFO, a device or a folder) of at most
//!   [`MAX_ARCHIVE_BYTES`] (8 GiB);
//! - its list of entries (the central directory): at most [`MAX_DIRECTORY_BYTES`] (8 MiB) read
//!   to open it, so that millions of empty entries cannot exhaust memory;
//! - one entry: at most [`MAX_ENTRY_BYTES`] (1 GiB) unpacked, declared and actual;
//! - an entry above [`RATIO_CHECKED_ABOVE_BYTES`] (1 MiB): at most [`MAX_COMPRESSION_RATIO`]
//!   (1000) times its compressed size;
//! - the entries unpacked from one archive together: at most [`MAX_TOTAL_UNPACKED_BYTES`]
//!   (4 GiB) declared (and, as no entry may inflate past its declared size, actual);
//! - an entry read into memory (an XML file, [`read_entry`]): at most
//!   [`MAX_XML_BYTES`] (128 MiB).
//!
//! A refused entry is an [`ImportError::EntryLimit`] naming the archive, the entry, the limit
//! and the entry's value; a refused total or central directory an [`ImportError::ArchiveLimit`].

mod directory;
mod limits;

use std::fs;
use std::io::{self, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

pub use directory::MAX_DIRECTORY_BYTES;
pub use limits::{
    MAX_ARCHIVE_BYTES, MAX_COMPRESSION_RATIO, MAX_ENTRY_BYTES, MAX_TOTAL_UNPACKED_BYTES,
    RATIO_CHECKED_ABOVE_BYTES,
};

use crate::error::ImportError;
use crate::xml::MAX_XML_BYTES;
use directory::{Budgeted, open_zip};
use limits::{CopyError, check_declared, check_total, copy_at_most};

/// Where an FMU is: a file or folder of its own, or an entry of another archive (an `.fmu`
/// inside an `.ssp`), read in place without being unpacked first.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FmuSource {
    /// An `.fmu` file or an unpacked FMU folder.
    Path(PathBuf),
    /// The `.fmu` stored as `entry` in the zip archive `archive`.
    Packed {
        /// The archive holding the FMU (an `.ssp`).
        archive: PathBuf,
        /// The FMU's entry name in that archive, as stored.
        entry: String,
    },
}

impl FmuSource {
    /// The path shown in messages: the file or folder, or `archive/entry`.
    pub fn shown(&self) -> PathBuf {
        match self {
            Self::Path(p) => p.clone(),
            Self::Packed { archive, entry } => archive.join(entry),
        }
    }
}

/// A readable, seekable zip archive: a file of its own (also an anonymous temporary file
/// holding an inflated entry), or a stored entry read in place as a byte range of the outer
/// file.
pub(crate) enum ArchiveReader {
    /// A whole file.
    File(fs::File),
    /// Bytes `start..start + len` of a file.
    Range {
        file: fs::File,
        start: u64,
        len: u64,
        pos: u64,
    },
}

impl Read for ArchiveReader {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        match self {
            Self::File(f) => f.read(buf),
            Self::Range {
                file,
                start,
                len,
                pos,
            } => {
                let left = len.saturating_sub(*pos);
                let n = buf.len().min(usize::try_from(left).unwrap_or(usize::MAX));
                if n == 0 {
                    return Ok(0);
                }
                file.seek(SeekFrom::Start(*start + *pos))?;
                let got = file.read(&mut buf[..n])?;
                *pos += got as u64;
                Ok(got)
            }
        }
    }
}

impl Seek for ArchiveReader {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        match self {
            Self::File(f) => f.seek(to),
            Self::Range { len, pos, .. } => {
                let target = match to {
                    SeekFrom::Start(n) => Some(n),
                    SeekFrom::End(d) => len.checked_add_signed(d),
                    SeekFrom::Current(d) => pos.checked_add_signed(d),
                };
                match target {
                    Some(n) => {
                        *pos = n;
                        Ok(n)
                    }
                    None => Err(io::Error::new(
                        io::ErrorKind::InvalidInput,
                        "seek before the start of the entry",
                    )),
                }
            }
        }
    }
}

fn zip_error(path: &Path) -> impl Fn(zip::result::ZipError) -> ImportError + '_ {
    move |e| ImportError::Archive {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Opens the archive file `path`: a regular file of at most [`MAX_ARCHIVE_BYTES`], opened
/// without blocking.
fn open_archive_file(path: &Path) -> Result<fs::File, ImportError> {
    crate::regular_file::open(path, MAX_ARCHIVE_BYTES)
        .map(|(file, _)| file)
        .map_err(|e| ImportError::Io {
            path: path.to_path_buf(),
            source: e,
        })
}

/// The zip archive `archive`, opened, with the index of its file entry `entry`.
fn find_file(
    archive: &Path,
    entry: &str,
) -> Result<(zip::ZipArchive<Budgeted<fs::File>>, usize), ImportError> {
    let mut zip = open_zip(open_archive_file(archive)?, archive)?;
    let missing = || ImportError::MissingEntry {
        archive: archive.to_path_buf(),
        entry: entry.to_string(),
    };
    let index = zip.index_for_name(entry).ok_or_else(missing)?;
    if zip
        .by_index_raw(index)
        .map_err(zip_error(archive))?
        .is_dir()
    {
        return Err(missing());
    }
    Ok((zip, index))
}

/// The error for copying entry `entry` of `archive` to `destination` (the file written, or
/// `None` for memory) failing with `e`.
fn copy_error(
    e: CopyError,
    archive: &Path,
    entry: &str,
    destination: Option<&Path>,
) -> ImportError {
    match e {
        CopyError::Read(source) => ImportError::Io {
            path: archive.join(entry),
            source,
        },
        CopyError::Write(source) => ImportError::Io {
            path: destination.map_or_else(|| archive.join(entry), Path::to_path_buf),
            source,
        },
        CopyError::Oversized { declared_bytes } => ImportError::EntryLimit {
            archive: archive.to_path_buf(),
            entry: entry.to_string(),
            reason: CopyError::oversized_reason(declared_bytes),
        },
    }
}

/// Checks the sizes the entry `entry` of `archive` declares (`e`) against the entry limits,
/// and against `memory_limit_bytes` when it is read into memory; returns its declared size.
fn checked_size<R: Read>(
    e: &zip::read::ZipFile<'_, R>,
    archive: &Path,
    entry: &str,
    memory_limit_bytes: Option<u64>,
) -> Result<u64, ImportError> {
    let refuse = |reason| ImportError::EntryLimit {
        archive: archive.to_path_buf(),
        entry: entry.to_string(),
        reason,
    };
    check_declared(e.size(), e.compressed_size()).map_err(refuse)?;
    if let Some(limit) = memory_limit_bytes.filter(|&limit| e.size() > limit) {
        return Err(refuse(format!(
            "it declares {} bytes, above the limit of {limit} bytes for a file read into memory",
            e.size()
        )));
    }
    Ok(e.size())
}

/// The whole content of entry `index`, called `entry`, of `zip` (the archive `archive`),
/// inflated into memory: at most [`MAX_XML_BYTES`], within the entry limits.
fn read_whole<R: Read + Seek>(
    zip: &mut zip::ZipArchive<R>,
    index: usize,
    archive: &Path,
    entry: &str,
) -> Result<Vec<u8>, ImportError> {
    let mut e = zip.by_index(index).map_err(zip_error(archive))?;
    let size_bytes = checked_size(&e, archive, entry, Some(MAX_XML_BYTES))?;
    let mut bytes = Vec::with_capacity(usize::try_from(size_bytes).unwrap_or(0));
    copy_at_most(&mut e, &mut bytes, size_bytes)
        .map_err(|err| copy_error(err, archive, entry, None))?;
    Ok(bytes)
}

/// Inflates entry `index`, called `entry`, of `zip` (the archive `archive`) within the entry
/// limits into an anonymous temporary file (no name on disk: it goes when it is closed, or
/// when the process ends in any way) and returns that file, rewound.
fn inflate_to_anonymous_file(
    zip: &mut zip::ZipArchive<Budgeted<fs::File>>,
    index: usize,
    archive: &Path,
    entry: &str,
) -> Result<fs::File, ImportError> {
    let mut e = zip.by_index(index).map_err(zip_error(archive))?;
    let size_bytes = checked_size(&e, archive, entry, None)?;
    let temp_error = |source| ImportError::Io {
        path: std::env::temp_dir(),
        source,
    };
    let mut file = tempfile::tempfile().map_err(temp_error)?;
    copy_at_most(&mut e, &mut file, size_bytes)
        .map_err(|err| copy_error(err, archive, entry, Some(&std::env::temp_dir())))?;
    file.seek(SeekFrom::Start(0)).map_err(temp_error)?;
    Ok(file)
}

/// Opens the zip archive at `source` for reading. A packed FMU stored uncompressed (as `.ssp`
/// tools usually store them) is read in place; a compressed one is inflated into an anonymous
/// temporary file.
pub(crate) fn open_archive(source: &FmuSource) -> Result<ArchiveReader, ImportError> {
    match source {
        FmuSource::Path(path) => Ok(ArchiveReader::File(open_archive_file(path)?)),
        FmuSource::Packed { archive, entry } => {
            let (mut outer, index) = find_file(archive, entry)?;
            let stored = {
                let e = outer.by_index_raw(index).map_err(zip_error(archive))?;
                match (e.compression(), e.data_start(), e.encrypted()) {
                    (zip::CompressionMethod::Stored, Some(start), false)
                        if e.compressed_size() == e.size() =>
                    {
                        Some((start, e.size()))
                    }
                    _ => None,
                }
            };
            Ok(match stored {
                Some((start, len)) => ArchiveReader::Range {
                    file: outer.into_inner().into_inner(),
                    start,
                    len,
                    pos: 0,
                },
                None => ArchiveReader::File(inflate_to_anonymous_file(
                    &mut outer, index, archive, entry,
                )?),
            })
        }
    }
}
/// Checks an archive entry name and returns its path relative to the unpack folder.
///
/// Both `/` and `\` count as separators; `.` and empty components are skipped.
pub fn safe_relative_path(name: &str) -> Result<PathBuf, &'static str> {
    if name.contains('\0') {
        return Err("the name contains a NUL byte");
    }
    if name.starts_with('/') || name.starts_with('\\') {
        return Err("absolute path");
    }
    let mut out = PathBuf::new();
    for (i, part) in name.split(['/', '\\']).enumerate() {
        match part {
            "" | "." => {}
            ".." => return Err("a `..` component would leave the unpack folder"),
            p if i == 0 && p.len() >= 2 && p.as_bytes()[1] == b':' => {
                return Err("a drive prefix (absolute path)");
            }
            p => out.push(p),
        }
    }
    Ok(out)
}

/// Unpacks `archive` into the existing folder `target`.
pub fn unpack_into(archive: &Path, target: &Path) -> Result<(), ImportError> {
    unpack_selected(&FmuSource::Path(archive.to_path_buf()), target, |_| true)
}

/// Whether an FMU running on `platform` can need the entry at `relative` (a checked path):
/// `modelDescription.xml`, everything under `resources/` (the only folder an FMI 2.0 FMU is given
/// at run time, as `fmuResourceLocation`) and under `binaries/<platform>/` (its shared library
/// and the libraries that one may load beside it). Sources, documentation, the icon and the
/// binaries of other platforms are not needed to run it.
pub fn fmu_needs(relative: &Path, platform: &str) -> bool {
    let mut parts = relative.components().map(|c| c.as_os_str());
    match parts.next().and_then(|p| p.to_str()) {
        Some("modelDescription.xml") => parts.next().is_none(),
        Some("resources") => true,
        Some("binaries") => parts.next().is_none_or(|p| p == platform),
        _ => false,
    }
}

/// Unpacks the entries an FMU needs to run on `platform` (see [`fmu_needs`]) into the existing
/// folder `target`. Every entry name is checked first, also of the entries left out.
pub fn unpack_fmu_into(
    archive: &FmuSource,
    target: &Path,
    platform: &str,
) -> Result<(), ImportError> {
    unpack_selected(archive, target, |relative| fmu_needs(relative, platform))
}

/// Unpacks the entries of `archive` for which `keep` is true into the existing folder
/// `target`; returns the names, as stored, of the file entries left out. Every entry name is
/// checked first, also of the entries left out.
pub fn unpack_into_except(
    archive: &Path,
    target: &Path,
    keep: impl Fn(&Path) -> bool,
) -> Result<Vec<(String, PathBuf)>, ImportError> {
    let mut left_out = Vec::new();
    unpack_entries(
        &FmuSource::Path(archive.to_path_buf()),
        target,
        keep,
        &mut left_out,
    )?;
    Ok(left_out)
}

/// The file entries of `archive`: each name as stored, with its checked relative path. Every
/// entry name is checked as by [`unpack_into`]; nothing is written.
pub fn file_entries(archive: &Path) -> Result<Vec<(String, PathBuf)>, ImportError> {
    unpack_into_except(archive, Path::new(""), |_| false)
}

/// The bytes of the file entry `entry` of `archive`, read into memory: an XML file, so at
/// most [`MAX_XML_BYTES`], within the entry limits.
pub fn read_entry(archive: &Path, entry: &str) -> Result<Vec<u8>, ImportError> {
    let (mut zip, index) = find_file(archive, entry)?;
    read_whole(&mut zip, index, archive, entry)
}

/// [`read_entry`] of the zip archive at `source`, also an FMU packed inside another archive;
/// an entry that is not there is an [`ImportError::Archive`] error.
pub(crate) fn read_entry_of(source: &FmuSource, entry: &str) -> Result<Vec<u8>, ImportError> {
    let shown = source.shown();
    let mut zip = open_zip(open_archive(source)?, &shown)?;
    let index = zip
        .index_for_name(entry)
        .ok_or(zip::result::ZipError::FileNotFound)
        .map_err(zip_error(&shown))?;
    read_whole(&mut zip, index, &shown, entry)
}

fn unpack_selected(
    archive: &FmuSource,
    target: &Path,
    keep: impl Fn(&Path) -> bool,
) -> Result<(), ImportError> {
    unpack_entries(archive, target, keep, &mut Vec::new())
}

/// Unpacks the entries of `source` for which `keep` is true into `target`, pushing the file
/// entries left out onto `left_out`. The first pass checks every entry's name, and the sizes
/// of the entries to unpack, before anything is written; the second pass streams them.
fn unpack_entries(
    source: &FmuSource,
    target: &Path,
    keep: impl Fn(&Path) -> bool,
    left_out: &mut Vec<(String, PathBuf)>,
) -> Result<(), ImportError> {
    let shown = source.shown();
    let archive = shown.as_path();
    let zip_err = zip_error(archive);
    let mut zip = open_zip(open_archive(source)?, archive)?;

    // First pass: validate every entry; nothing is written if one is refused.
    let mut plan: Vec<Planned> = Vec::with_capacity(zip.len());
    let mut total_bytes = 0u64;
    for index in 0..zip.len() {
        let entry = zip.by_index_raw(index).map_err(&zip_err)?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        let refuse = |reason| ImportError::UnsafeEntry {
            archive: archive.to_path_buf(),
            entry: name.clone(),
            reason,
        };
        if entry.is_symlink() {
            return Err(refuse("symbolic links are not unpacked"));
        }
        let relative = safe_relative_path(&name).map_err(refuse)?;
        if relative.as_os_str().is_empty() {
            continue;
        }
        if !keep(&relative) {
            if !entry.is_dir() {
                left_out.push((name, relative));
            }
            continue;
        }
        let size_bytes = if entry.is_dir() {
            None
        } else {
            let size = checked_size(&entry, archive, &name, None)?;
            total_bytes = total_bytes.saturating_add(size);
            Some(size)
        };
        plan.push(Planned {
            index,
            name,
            relative,
            size_bytes,
        });
    }
    check_total(total_bytes).map_err(|reason| ImportError::ArchiveLimit {
        archive: archive.to_path_buf(),
        reason,
    })?;

    // Second pass: write.
    for planned in plan {
        write_entry(&mut zip, &planned, archive, target)?;
    }
    Ok(())
}

/// An entry to unpack, checked: its index, name as stored, relative path, and declared size
/// (`None` for a folder).
struct Planned {
    index: usize,
    name: String,
    relative: PathBuf,
    size_bytes: Option<u64>,
}

/// Writes the checked entry `planned` of `zip` (the archive `archive`) below `target`,
/// streaming it; a file left incomplete by an error is removed (it was created here).
fn write_entry<R: Read + Seek>(
    zip: &mut zip::ZipArchive<R>,
    planned: &Planned,
    archive: &Path,
    target: &Path,
) -> Result<(), ImportError> {
    let io_err = |path: &Path, source: io::Error| ImportError::Io {
        path: path.to_path_buf(),
        source,
    };
    let destination = target.join(&planned.relative);
    let Some(size_bytes) = planned.size_bytes else {
        return fs::create_dir_all(&destination).map_err(|e| io_err(&destination, e));
    };
    if let Some(parent) = destination.parent() {
        fs::create_dir_all(parent).map_err(|e| io_err(parent, e))?;
    }
    let mut entry = zip.by_index(planned.index).map_err(zip_error(archive))?;
    let mut out = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&destination)
        .map_err(|e| io_err(&destination, e))?;
    let copied = copy_at_most(&mut entry, &mut out, size_bytes);
    drop(out);
    if let Err(e) = copied {
        // Best effort: the error below is what the user needs to see.
        let _ = fs::remove_file(&destination);
        return Err(copy_error(e, archive, &planned.name, Some(&destination)));
    }
    Ok(())
}

/// Unpacks what an FMU needs to run on `platform` (see [`fmu_needs`]) into a fresh temporary
/// folder, removed when the returned value drops.
pub fn unpack_fmu_to_temp(
    archive: &FmuSource,
    platform: &str,
) -> Result<tempfile::TempDir, ImportError> {
    let dir = temp_folder()?;
    unpack_fmu_into(archive, dir.path(), platform)?;
    Ok(dir)
}

/// A fresh temporary folder for unpacking, removed when the returned value drops.
pub fn temp_folder() -> Result<tempfile::TempDir, ImportError> {
    tempfile::Builder::new()
        .prefix("crankcheck-unpack-")
        .tempdir()
        .map_err(|e| ImportError::Io {
            path: std::env::temp_dir(),
            source: e,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn entry_names_are_checked() {
        assert_eq!(
            safe_relative_path("binaries/linux64/a.so").unwrap(),
            PathBuf::from("binaries/linux64/a.so")
        );
        assert_eq!(safe_relative_path("./a//b").unwrap(), PathBuf::from("a/b"));
        assert!(safe_relative_path("../evil").is_err());
        assert!(safe_relative_path("a/../../evil").is_err());
        assert!(safe_relative_path("a\\..\\evil").is_err());
        assert!(safe_relative_path("/etc/passwd").is_err());
        assert!(safe_relative_path("\\x").is_err());
        assert!(safe_relative_path("C:/x").is_err());
        assert!(safe_relative_path("a\0b").is_err());
    }

    #[test]
    fn an_fmu_needs_its_description_resources_and_own_platform_binaries() {
        let needs = |name: &str| fmu_needs(&safe_relative_path(name).unwrap(), "linux64");
        for kept in [
            "modelDescription.xml",
            "resources",
            "resources/tables/a.csv",
            "binaries",
            "binaries/linux64",
            "binaries/linux64/m.so",
            "binaries/linux64/libdep.so.1",
        ] {
            assert!(needs(kept), "{kept}");
        }
        for left in [
            "model.png",
            "documentation/index.html",
            "sources/model.c",
            "binaries/win64/m.dll",
            "binaries/darwin64/m.dylib",
            "modelDescription.xml/x",
            "extra/x",
        ] {
            assert!(!needs(left), "{left}");
        }
    }

    #[test]
    fn a_stored_entry_is_read_in_place_and_a_deflated_one_from_memory() {
        use std::io::Write;
        let dir = tempfile::tempdir().unwrap();
        let outer = dir.path().join("outer.ssp");
        let data: Vec<u8> = (0..100_000u32).map(|i| (i * 7 % 251) as u8).collect();
        let mut zip = zip::ZipWriter::new(fs::File::create(&outer).unwrap());
        for (name, method) in [
            ("first.txt", zip::CompressionMethod::Deflated),
            ("stored.fmu", zip::CompressionMethod::Stored),
            ("deflated.fmu", zip::CompressionMethod::Deflated),
        ] {
            let opts = zip::write::SimpleFileOptions::default().compression_method(method);
            zip.start_file(name, opts).unwrap();
            zip.write_all(&data).unwrap();
        }
        zip.finish().unwrap();

        for (entry, in_place) in [("stored.fmu", true), ("deflated.fmu", false)] {
            let source = FmuSource::Packed {
                archive: outer.clone(),
                entry: entry.into(),
            };
            let Ok(mut r) = open_archive(&source) else {
                panic!("{entry} opens");
            };
            assert_eq!(
                matches!(r, ArchiveReader::Range { .. }),
                in_place,
                "{entry}"
            );
            let mut all = Vec::new();
            r.read_to_end(&mut all).unwrap();
            assert_eq!(all, data, "{entry}");
            // Seeks are relative to the entry, not to the outer file.
            assert_eq!(r.seek(SeekFrom::End(-3)).unwrap(), data.len() as u64 - 3);
            let mut tail = Vec::new();
            r.read_to_end(&mut tail).unwrap();
            assert_eq!(tail, data[data.len() - 3..], "{entry}");
            r.seek(SeekFrom::Start(10)).unwrap();
            assert_eq!(r.seek(SeekFrom::Current(5)).unwrap(), 15);
            let mut one = [0u8; 1];
            r.read_exact(&mut one).unwrap();
            assert_eq!(one[0], data[15]);
            assert!(r.seek(SeekFrom::Current(-100)).is_err(), "{entry}");
            // Reading past the end gives nothing rather than the outer file's next bytes.
            r.seek(SeekFrom::Start(data.len() as u64 + 5)).unwrap();
            assert_eq!(r.read(&mut one).unwrap(), 0, "{entry}");
        }
    }
}
