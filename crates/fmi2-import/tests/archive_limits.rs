//! Archive limits: an entry's declared size and compression ratio, the total unpacked size, and
//! the actual inflated size while streaming (the probe: a zip bomb under `resources/`).

mod support;

use std::io::Write;
use std::path::Path;

use crankcheck_fmi2_import::archive::{
    MAX_COMPRESSION_RATIO, MAX_DIRECTORY_BYTES, MAX_ENTRY_BYTES, MAX_TOTAL_UNPACKED_BYTES,
    RATIO_CHECKED_ABOVE_BYTES, file_entries, read_entry, unpack_into,
};
use crankcheck_fmi2_import::{Fmu, FmuSource, ImportError, read_model_description_of};
use support::{FixtureOptions, build_fixture_fmu, patch_declared_size, write_zip};

/// Writes a zip of `(name, bytes, method)` entries and returns its bytes.
fn zip_bytes(entries: &[(&str, &[u8], zip::CompressionMethod)]) -> Vec<u8> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, data, method) in entries {
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(*method)
            .large_file(false);
        zip.start_file(*name, opts).unwrap();
        zip.write_all(data).unwrap();
    }
    zip.finish().unwrap().into_inner()
}

/// Asserts `err` stopped entry `entry` of `archive` when it inflated past the `declared`
/// bytes its header gives: our own count ([`ImportError::EntryLimit`]) or the zip reader's,
/// which counts too and fires first (an I/O error of `archive/entry`).
fn assert_stopped_past_declared(err: &ImportError, archive: &Path, entry: &str, declared: u64) {
    match err {
        ImportError::Io { path, source } => {
            assert_eq!(path, &archive.join(entry), "{err}");
            assert!(
                source.to_string().contains("larger than its declared"),
                "{err}"
            );
        }
        _ => assert_entry_refused(err, archive, entry, &[&declared.to_string(), "declares"]),
    }
}

/// Asserts `err` is an entry-limit refusal of `entry` in `archive` whose reason holds `wanted`.
fn assert_entry_refused(err: &ImportError, archive: &Path, entry: &str, wanted: &[&str]) {
    let ImportError::EntryLimit {
        archive: a,
        entry: e,
        reason,
    } = err
    else {
        panic!("unexpected error {err}");
    };
    assert_eq!((a.as_path(), e.as_str()), (archive, entry), "{err}");
    let shown = err.to_string();
    assert!(shown.contains(&archive.display().to_string()) && shown.contains(entry));
    for w in wanted {
        assert!(reason.contains(w), "{reason} lacks {w}");
    }
}

#[test]
fn the_limits_are_the_documented_ones() {
    assert_eq!(MAX_ENTRY_BYTES, 1 << 30);
    assert_eq!(MAX_TOTAL_UNPACKED_BYTES, 4 << 30);
    assert_eq!(MAX_COMPRESSION_RATIO, 1000);
    assert_eq!(RATIO_CHECKED_ABOVE_BYTES, 1 << 20);
}

#[test]
fn an_entry_declaring_more_than_1_gib_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("big.fmu");
    let mut bytes = zip_bytes(&[
        (
            "modelDescription.xml",
            b"<x/>",
            zip::CompressionMethod::Stored,
        ),
        (
            "resources/big.bin",
            &[7u8; 4096],
            zip::CompressionMethod::Stored,
        ),
    ]);
    // 3 GiB declared.
    patch_declared_size(&mut bytes, "resources/big.bin", 3 << 30);
    std::fs::write(&archive, &bytes).unwrap();
    let target = dir.path().join("unpack");
    std::fs::create_dir(&target).unwrap();
    let err = unpack_into(&archive, &target).unwrap_err();
    assert_entry_refused(
        &err,
        &archive,
        "resources/big.bin",
        &["3221225472", "1073741824"],
    );
    assert_eq!(std::fs::read_dir(&target).unwrap().count(), 0);
    let err = Fmu::open(&archive).unwrap_err();
    assert_entry_refused(&err, &archive, "resources/big.bin", &["1073741824"]);
}

#[test]
fn an_entry_compressed_more_than_1000_to_1_is_refused_but_a_small_one_is_not() {
    let dir = tempfile::tempdir().unwrap();
    let zeros = vec![0u8; 4 << 20];
    // Deflated at level 6 (as the zip writer does), 4 MiB of zeros shrink more than
    // 1000-fold (checked below): above the limit. 1 MiB of zeros shrink as much, but are not
    // above 1 MiB.
    let archive = dir.path().join("bomb.fmu");
    let deflated = zip::CompressionMethod::Deflated;
    std::fs::write(
        &archive,
        zip_bytes(&[
            ("modelDescription.xml", b"<x/>", deflated),
            ("resources/small.bin", &zeros[..1 << 20], deflated),
            ("resources/zeros.bin", &zeros, deflated),
        ]),
    )
    .unwrap();
    {
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&archive).unwrap()).unwrap();
        let mut ratio = |name: &str| {
            let e = zip.by_name(name).unwrap();
            e.size() as f64 / e.compressed_size() as f64
        };
        assert!(ratio("resources/zeros.bin") > 1000.0);
        assert!(ratio("resources/small.bin") > 1000.0);
    }
    let target = dir.path().join("unpack");
    std::fs::create_dir(&target).unwrap();
    let err = unpack_into(&archive, &target).unwrap_err();
    assert_entry_refused(&err, &archive, "resources/zeros.bin", &["1000"]);
    assert_eq!(std::fs::read_dir(&target).unwrap().count(), 0);

    // Without the big entry the small one unpacks byte for byte.
    let archive = dir.path().join("small.fmu");
    std::fs::write(
        &archive,
        zip_bytes(&[("resources/small.bin", &zeros[..1 << 20], deflated)]),
    )
    .unwrap();
    unpack_into(&archive, &target).unwrap();
    assert_eq!(
        std::fs::read(target.join("resources/small.bin")).unwrap(),
        &zeros[..1 << 20]
    );
}

#[test]
fn a_total_above_4_gib_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("many.fmu");
    let names: Vec<String> = (0..5).map(|i| format!("resources/part{i}.bin")).collect();
    let data = vec![3u8; 1 << 20];
    let entries: Vec<(&str, &[u8], zip::CompressionMethod)> = names
        .iter()
        .map(|n| (n.as_str(), data.as_slice(), zip::CompressionMethod::Stored))
        .collect();
    let mut bytes = zip_bytes(&entries);
    // Five entries of 900 MiB each (declared; stored, so the ratio is about 900 / 1).
    for n in &names {
        patch_declared_size(&mut bytes, n, 900 << 20);
    }
    std::fs::write(&archive, &bytes).unwrap();
    let target = dir.path().join("unpack");
    std::fs::create_dir(&target).unwrap();
    let err = unpack_into(&archive, &target).unwrap_err();
    let ImportError::ArchiveLimit { archive: a, reason } = &err else {
        panic!("unexpected error {err}");
    };
    assert_eq!(a, &archive);
    assert!(
        reason.contains(&(5u64 * (900 << 20)).to_string()) && reason.contains("4294967296"),
        "{reason}"
    );
    assert_eq!(std::fs::read_dir(&target).unwrap().count(), 0);
}

#[test]
fn a_list_of_too_many_entries_is_refused_before_it_is_read_whole() {
    assert_eq!(MAX_DIRECTORY_BYTES, 8 << 20);
    // 40 000 empty entries with 200-byte names: a central directory of about 9.8 MB (246 bytes
    // per record), in a file of about 19 MB.
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("many.fmu");
    let mut zip = zip::ZipWriter::new(std::io::BufWriter::new(
        std::fs::File::create(&archive).unwrap(),
    ));
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let padding = "x".repeat(190);
    for i in 0..40_000 {
        zip.start_file(format!("r/{i:07}/{padding}"), opts).unwrap();
    }
    zip.finish().unwrap();
    let check = |err: ImportError| {
        let ImportError::ArchiveLimit { archive: a, reason } = &err else {
            panic!("unexpected error {err}");
        };
        assert_eq!(a, &archive);
        assert!(
            reason.contains("8388608") && reason.contains("central directory"),
            "{reason}"
        );
    };
    check(file_entries(&archive).unwrap_err());
    check(Fmu::open(&archive).unwrap_err());
    check(read_model_description_of(&FmuSource::Path(archive.clone())).unwrap_err());
}

#[test]
fn an_entry_inflating_past_its_declared_size_is_stopped_and_its_file_removed() {
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("liar.fmu");
    // 2 MiB of varied bytes, stored and deflated, each declared as 4096 bytes.
    let data: Vec<u8> = (0..2u32 << 20).map(|i| (i % 251) as u8).collect();
    for method in [
        zip::CompressionMethod::Stored,
        zip::CompressionMethod::Deflated,
    ] {
        let mut bytes = zip_bytes(&[
            ("resources/a.txt", b"first", method),
            ("resources/liar.bin", &data, method),
        ]);
        patch_declared_size(&mut bytes, "resources/liar.bin", 4096);
        std::fs::write(&archive, &bytes).unwrap();
        let target = tempfile::tempdir_in(dir.path()).unwrap();
        let err = unpack_into(&archive, target.path()).unwrap_err();
        assert_stopped_past_declared(&err, &archive, "resources/liar.bin", 4096);
        // The entry written before stays; the one being written when the lie showed is gone.
        assert_eq!(
            std::fs::read(target.path().join("resources/a.txt")).unwrap(),
            b"first"
        );
        assert!(
            !target.path().join("resources/liar.bin").exists(),
            "{method:?}"
        );
        // Reading it into memory stops at the same point.
        let err = read_entry(&archive, "resources/liar.bin").unwrap_err();
        assert_stopped_past_declared(&err, &archive, "resources/liar.bin", 4096);
    }
}

#[test]
fn a_model_description_bomb_and_a_packed_fmu_bomb_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let zeros = vec![b' '; 4 << 20];
    let deflated = zip::CompressionMethod::Deflated;
    // A modelDescription.xml of 4 MiB of blanks, deflated about 1000-fold.
    let fmu = dir.path().join("md.fmu");
    std::fs::write(
        &fmu,
        zip_bytes(&[("modelDescription.xml", &zeros, deflated)]),
    )
    .unwrap();
    let err = read_model_description_of(&FmuSource::Path(fmu.clone())).unwrap_err();
    assert_entry_refused(&err, &fmu, "modelDescription.xml", &["1000"]);

    // A deflated FMU inside an .ssp, declared smaller than it inflates.
    let inner = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let inner_bytes = std::fs::read(&inner).unwrap();
    let mut ssp = zip_bytes(&[("resources/f.fmu", &inner_bytes, deflated)]);
    patch_declared_size(&mut ssp, "resources/f.fmu", 1000);
    let ssp_path = dir.path().join("s.ssp");
    std::fs::write(&ssp_path, &ssp).unwrap();
    let source = FmuSource::Packed {
        archive: ssp_path.clone(),
        entry: "resources/f.fmu".into(),
    };
    let err = Fmu::open_source(&source).unwrap_err();
    assert_stopped_past_declared(&err, &ssp_path, "resources/f.fmu", 1000);
    // The honest one opens.
    write_zip(&ssp_path, &[("resources/f.fmu".into(), inner_bytes)]);
    Fmu::open_source(&source).unwrap();
}

/// Peak resident memory of this process in bytes (`VmHWM` of `/proc/self/status`).
#[cfg(target_os = "linux")]
fn peak_rss_bytes() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    let kb: u64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
    kb * 1024
}

#[cfg(target_os = "linux")]
#[test]
#[ignore = "run in a child process by entries_are_streamed_in_bounded_memory"]
fn child_open_and_report_peak_memory() {
    let fmu = support::child_input("CRANKCHECK_TEST_FMU");
    let before = peak_rss_bytes();
    let opened = Fmu::open(&fmu).unwrap();
    let resources = std::fs::read_dir(opened.unpacked_folder().join("resources")).unwrap();
    let bytes: u64 = resources
        .map(|e| e.unwrap().metadata().unwrap().len())
        .sum();
    println!("resources={bytes}");
    println!("before={before} peak={}", peak_rss_bytes());
}

#[cfg(target_os = "linux")]
#[test]
fn entries_are_streamed_in_bounded_memory() {
    // A 128 MiB resource, stored: read whole it would take 128 MiB of memory at least.
    let dir = tempfile::tempdir().unwrap();
    let big: Vec<u8> = (0..128u32 << 20).map(|i| (i % 253) as u8).collect();
    let plain = build_fixture_fmu(dir.path(), "Plain.fmu", &FixtureOptions::default());
    // The fixture with the big entry added, stored.
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&plain).unwrap()).unwrap();
    let fmu = dir.path().join("Big.fmu");
    let mut out = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
    for i in 0..zip.len() {
        out.raw_copy_file(zip.by_index(i).unwrap()).unwrap();
    }
    let opts =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    out.start_file("resources/big.bin", opts).unwrap();
    out.write_all(&big).unwrap();
    out.finish().unwrap();
    drop(big);

    let tmp = tempfile::tempdir().unwrap();
    let output = support::run_ignored_child(
        "child_open_and_report_peak_memory",
        tmp.path(),
        &[("CRANKCHECK_TEST_FMU", fmu.as_os_str())],
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    // The fixture's own resource is `data.txt`, 9 bytes.
    assert!(
        stdout.contains(&format!("resources={}", (128u64 << 20) + 9)),
        "{stdout}"
    );
    let field = |key: &str| -> u64 {
        let at = stdout.find(&format!("{key}=")).unwrap() + key.len() + 1;
        stdout[at..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (before, peak) = (field("before"), field("peak"));
    println!("peak resident memory: {before} B before opening, {peak} B after");
    // Unpacking 128 MiB grew the peak by less than 16 MiB.
    assert!(peak - before < 16 << 20, "before {before} B, peak {peak} B");
}
