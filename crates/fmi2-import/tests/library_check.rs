//! A truncated or non-matching shared library is refused before it is loaded (the probe: a
//! truncated `.so` made the loader die of SIGBUS).
#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

mod support;

use std::path::{Path, PathBuf};

use crankcheck_fmi2_import::{Fmu, ImportError};
use support::{FixtureOptions, compile_library, fixture_folder, model_description};

/// The fixture's shared library, compiled into `dir`.
fn fixture_library(dir: &Path) -> Vec<u8> {
    std::fs::read(compile_library(dir, &FixtureOptions::default())).unwrap()
}

/// Opens an FMU folder whose library holds `bytes`; returns the library's path and the
/// loader's message.
fn refusal(dir: &Path, name: &str, bytes: &[u8]) -> (PathBuf, String) {
    let xml = model_description(&FixtureOptions::default());
    let folder = fixture_folder(dir, name, &xml, bytes);
    match Fmu::open(&folder) {
        Err(ImportError::Library { path, message }) => (path, message),
        Err(other) => panic!("{name}: unexpected error {other}"),
        Ok(_) => panic!("{name}: a broken library was loaded"),
    }
}

/// Reads a little-endian u64 / u16 field of the ELF header.
fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}
fn u16_at(b: &[u8], at: usize) -> u64 {
    u64::from(u16::from_le_bytes(b[at..at + 2].try_into().unwrap()))
}

#[test]
fn a_truncated_library_is_refused_at_every_cut() {
    let dir = tempfile::tempdir().unwrap();
    let whole = fixture_library(dir.path());
    let len = whole.len();
    // The section headers end the file (as gcc writes it): every cut past the ELF header
    // leaves them incomplete, so every cut is refused.
    let shoff = u64_at(&whole, 0x28);
    let shentsize = u16_at(&whole, 0x3a);
    let shnum = u16_at(&whole, 0x3c);
    assert_eq!(shoff + shentsize * shnum, len as u64, "fixture layout");
    let phoff = u64_at(&whole, 0x20);
    for cut in [
        0,
        1,
        16,
        63,
        64,
        phoff as usize + 10,
        len / 4,
        len / 2,
        len - 1,
    ] {
        let (path, message) = refusal(dir.path(), &format!("cut{cut}"), &whole[..cut]);
        assert!(path.ends_with("binaries/linux64/Fixture.so"), "{cut}");
        assert!(
            message.contains(&format!("{cut} bytes")),
            "cut {cut}: {message}"
        );
    }
    // The whole library loads.
    let xml = model_description(&FixtureOptions::default());
    let folder = fixture_folder(dir.path(), "whole", &xml, &whole);
    Fmu::open(&folder).unwrap();
}

#[test]
fn a_program_header_past_the_end_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = fixture_library(dir.path());
    // Make the first program header's file range end one byte past the file.
    let phoff = u64_at(&bytes, 0x20) as usize;
    let offset = u64_at(&bytes, phoff + 8);
    let filesz = bytes.len() as u64 - offset + 1;
    bytes[phoff + 32..phoff + 40].copy_from_slice(&filesz.to_le_bytes());
    let (_, message) = refusal(dir.path(), "ph", &bytes);
    assert!(
        message.contains("program header 0") && message.contains(&format!("{}", bytes.len() + 1)),
        "{message}"
    );
}

#[test]
fn a_library_for_another_machine_or_format_is_refused_naming_expected_and_actual() {
    let dir = tempfile::tempdir().unwrap();
    let good = fixture_library(dir.path());
    let patched = |at: usize, value: &[u8]| {
        let mut b = good.clone();
        b[at..at + value.len()].copy_from_slice(value);
        b
    };
    let cases: Vec<(&str, Vec<u8>, &[&str])> = vec![
        (
            "text",
            b"not a library at all, just some text".repeat(3),
            &["ELF"],
        ),
        ("class32", patched(4, &[1]), &["64-bit", "32-bit"]),
        (
            "bigendian",
            patched(5, &[2]),
            &["little-endian", "big-endian"],
        ),
        (
            "aarch64",
            patched(0x12, &183u16.to_le_bytes()),
            &["x86-64 (62)", "183"],
        ),
        (
            "exec",
            patched(0x10, &2u16.to_le_bytes()),
            &["ET_DYN (3)", "2"],
        ),
    ];
    for (name, bytes, wanted) in cases {
        let (_, message) = refusal(dir.path(), name, &bytes);
        for w in wanted {
            assert!(message.contains(w), "{name}: {message} lacks {w}");
        }
    }
}
