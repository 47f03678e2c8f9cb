//! The temporary unpack folder of an FMU is removed on every way out: an error after unpacking,
//! an error while unpacking, a panic unwinding past an open FMU, and a plain drop.

mod support;

use std::path::Path;

use crankcheck_fmi2_import::{Fmu, FmuSource, ImportError};
use support::{FixtureOptions, build_fixture_fmu, patch_declared_size, write_zip};

/// Entries left in `dir`.
fn left_in(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
#[ignore = "run in a child process by no_unpack_folder_is_left_behind"]
fn child_open_fmus_every_way() {
    let good = support::child_input("CRANKCHECK_TEST_GOOD");
    let broken_library = support::child_input("CRANKCHECK_TEST_BROKEN_LIBRARY");
    let lying = support::child_input("CRANKCHECK_TEST_LYING");
    let ssp = support::child_input("CRANKCHECK_TEST_SSP");
    let tmp = std::env::temp_dir();
    assert!(left_in(&tmp).is_empty(), "{:?}", left_in(&tmp));

    // An error after unpacking (the library is refused) and one while unpacking.
    let err = Fmu::open(&broken_library).unwrap_err();
    assert!(matches!(err, ImportError::Library { .. }), "{err}");
    let err = Fmu::open(&lying).unwrap_err();
    assert!(
        matches!(&err, ImportError::EntryLimit { .. })
            || matches!(&err, ImportError::Io { path, .. } if path.ends_with("resources/liar.bin")),
        "{err}"
    );
    assert!(left_in(&tmp).is_empty(), "{:?}", left_in(&tmp));

    // A panic unwinding past an open FMU.
    let mut folder = None;
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let fmu = Fmu::open(&good).unwrap();
        folder = Some(fmu.unpacked_folder().to_path_buf());
        assert!(fmu.unpacked_folder().starts_with(&tmp));
        panic!("a panic while the FMU is open");
    }));
    assert!(caught.is_err());
    assert!(!folder.unwrap().exists());

    // A drop, also of an FMU inflated out of an .ssp, with an instance outliving the `Fmu`.
    for source in [
        FmuSource::Path(good.clone()),
        FmuSource::Packed {
            archive: ssp.clone(),
            entry: "resources/f.fmu".into(),
        },
    ] {
        let fmu = Fmu::open_source(&source).unwrap();
        let folder = fmu.unpacked_folder().to_path_buf();
        assert!(folder.join("resources/data.txt").exists());
        let logger: crankcheck_fmi2_import::Logger = std::sync::Arc::new(|_| {});
        let instance = fmu.instantiate("i", logger, false).unwrap();
        drop(fmu);
        // The instance may still read its resources.
        assert!(folder.join("resources/data.txt").exists());
        drop(instance);
        assert!(!folder.exists());
    }
    assert!(left_in(&tmp).is_empty(), "{:?}", left_in(&tmp));
    println!("child done");
}

#[test]
fn no_unpack_folder_is_left_behind() {
    let dir = tempfile::tempdir().unwrap();
    let good = build_fixture_fmu(dir.path(), "Good.fmu", &FixtureOptions::default());
    let good_bytes = std::fs::read(&good).unwrap();

    // The fixture with its library cut in half.
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&good).unwrap()).unwrap();
    let mut entries = Vec::new();
    for i in 0..zip.len() {
        let mut e = zip.by_index(i).unwrap();
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut e, &mut bytes).unwrap();
        let name = e.name().unwrap().to_string();
        if name.ends_with(".so") {
            bytes.truncate(bytes.len() / 2);
        }
        entries.push((name, bytes));
    }
    let broken_library = dir.path().join("Broken.fmu");
    write_zip(&broken_library, &entries);

    // The fixture with a resource inflating past its declared size.
    let big: Vec<u8> = (0..4u32 << 20).map(|i| (i % 249) as u8).collect();
    let options = FixtureOptions {
        extra_entries: vec![("resources/liar.bin".into(), big)],
        ..Default::default()
    };
    let lying = build_fixture_fmu(dir.path(), "Lying.fmu", &options);
    let mut bytes = std::fs::read(&lying).unwrap();
    patch_declared_size(&mut bytes, "resources/liar.bin", 100);
    std::fs::write(&lying, bytes).unwrap();

    let ssp = dir.path().join("s.ssp");
    write_zip(&ssp, &[("resources/f.fmu".into(), good_bytes)]);

    let tmp = tempfile::tempdir().unwrap();
    let output = support::run_ignored_child(
        "child_open_fmus_every_way",
        tmp.path(),
        &[
            ("CRANKCHECK_TEST_GOOD", good.as_os_str()),
            ("CRANKCHECK_TEST_BROKEN_LIBRARY", broken_library.as_os_str()),
            ("CRANKCHECK_TEST_LYING", lying.as_os_str()),
            ("CRANKCHECK_TEST_SSP", ssp.as_os_str()),
        ],
    );
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success() && stdout.contains("child done"),
        "{:?}\n{stdout}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(left_in(tmp.path()).is_empty(), "{:?}", left_in(tmp.path()));
}
