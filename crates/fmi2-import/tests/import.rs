//! Importer tests against the C fixture FMU (`fixtures/fixture.c`, built with gcc).

mod support;

use std::sync::{Arc, Mutex};

use crankcheck_fmi2_import::{Fmu, ImportError, LogRecord, Logger, Status, StatusKind};
use support::{FIXTURE_GUID, FixtureOptions, build_fixture_fmu, write_zip};

type Messages = Arc<Mutex<Vec<(String, Status, String)>>>;

fn collecting_logger() -> (Logger, Messages) {
    let messages: Messages = Arc::default();
    let sink = Arc::clone(&messages);
    let logger: Logger = Arc::new(move |r: &LogRecord<'_>| {
        sink.lock()
            .unwrap()
            .push((r.instance.to_string(), r.status, r.message.to_string()));
    });
    (logger, messages)
}

#[test]
fn runs_the_fixture_and_forwards_formatted_log_messages() {
    let dir = tempfile::tempdir().unwrap();
    let path = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let fmu = Fmu::open(&path).unwrap();
    let md = fmu.model_description();
    assert_eq!(md.guid, FIXTURE_GUID);
    assert!(fmu.resource_uri().starts_with("file:///"));
    assert!(fmu.resource_uri().ends_with("/resources"));

    let (logger, messages) = collecting_logger();
    let mut inst = fmu.instantiate("plant one", logger, false).unwrap();
    assert_eq!(inst.version(), "2.0");
    assert_eq!(inst.types_platform(), "default");
    {
        let log = messages.lock().unwrap();
        assert_eq!(log.len(), 1);
        assert_eq!(log[0].0, "plant one");
        assert_eq!(log[0].1, Status::Ok);
        // The variadic arguments were formatted by the shim: "%d" -> 8, "%s" -> the URI.
        assert_eq!(
            log[0].2,
            format!(
                "instantiated with 8 reals, resources at {}",
                fmu.resource_uri()
            )
        );
    }

    inst.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    inst.set_real(&[1, 4], &[3.0, 0.5]).unwrap(); // k = 3, x0 = 0.5
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    // Two steps of h = 0.25 with u = 2: x = 0.5 + 2·0.25 + 2·0.25 = 1.5; y = k·u = 6.
    inst.set_real(&[0], &[2.0]).unwrap();
    inst.set_integer(&[1], &[21]).unwrap();
    inst.set_boolean(&[1], &[true]).unwrap();
    inst.do_step(0.0, 0.25).unwrap();
    inst.do_step(0.25, 0.25).unwrap();
    let mut r = [0.0; 3];
    inst.get_real(&[2, 3, 7], &mut r).unwrap();
    assert_eq!(r, [6.0, 1.5, 0.5]);
    let mut i = [0; 2];
    inst.get_integer(&[0, 2], &mut i).unwrap();
    assert_eq!(i, [2, 42]);
    let mut b = [true; 2];
    inst.get_boolean(&[0, 2], &mut b).unwrap();
    assert_eq!(b, [true, false]);
    inst.set_string(&[0], &["renamed"]).unwrap();
    assert_eq!(inst.get_string(&[0]).unwrap(), ["renamed"]);
    inst.terminate().unwrap();
}

#[test]
fn error_and_discard_are_errors_with_instance_and_function() {
    let dir = tempfile::tempdir().unwrap();
    let path = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let fmu = Fmu::open(&path).unwrap();
    let (logger, messages) = collecting_logger();
    let mut inst = fmu.instantiate("a", Arc::clone(&logger), false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.set_real(&[5], &[0.15]).unwrap(); // failAt
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 0.1).unwrap();
    let err = inst.do_step(0.1, 0.1).unwrap_err();
    assert_eq!(err.status, Status::Error);
    assert_eq!(err.function, "fmi2DoStep");
    assert_eq!(
        err.to_string(),
        "instance \"a\": fmi2DoStep returned fmi2Error"
    );
    assert!(
        messages
            .lock()
            .unwrap()
            .iter()
            .any(|m| m.1 == Status::Error && m.2.contains("failAt"))
    );
    drop(inst);

    let mut inst = fmu.instantiate("b", logger, false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.set_real(&[6], &[0.05]).unwrap(); // discardAt
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    let err = inst.do_step(0.0, 0.1).unwrap_err();
    assert_eq!(err.status, Status::Discard);
    assert_eq!(
        inst.get_real_status(StatusKind::LastSuccessfulTime)
            .unwrap(),
        0.0
    );
    assert!(inst.get_boolean_status(StatusKind::Terminated).unwrap());
}

#[test]
fn wrong_guid_fails_instantiation_with_the_fmus_message() {
    let dir = tempfile::tempdir().unwrap();
    let options = FixtureOptions {
        xml_guid: Some("{00000000-0000-0000-0000-000000000000}".into()),
        ..Default::default()
    };
    let path = build_fixture_fmu(dir.path(), "WrongGuid.fmu", &options);
    let fmu = Fmu::open(&path).unwrap();
    let (logger, messages) = collecting_logger();
    let err = fmu.instantiate("g", logger, false).unwrap_err();
    match &err {
        ImportError::InstantiateFailed { instance, guid, .. } => {
            assert_eq!(instance, "g");
            assert_eq!(guid, "{00000000-0000-0000-0000-000000000000}");
        }
        other => panic!("unexpected error {other}"),
    }
    let log = messages.lock().unwrap();
    assert_eq!(
        log[0].2,
        format!(
            "GUID mismatch: expected {FIXTURE_GUID}, got {{00000000-0000-0000-0000-000000000000}}"
        )
    );
}

#[test]
fn missing_symbol_is_named_before_any_call() {
    let dir = tempfile::tempdir().unwrap();
    let options = FixtureOptions {
        omit_cancel_step: true,
        ..Default::default()
    };
    let path = build_fixture_fmu(dir.path(), "NoCancel.fmu", &options);
    let err = Fmu::open(&path).unwrap_err();
    match &err {
        ImportError::MissingSymbols { symbols, path } => {
            assert_eq!(symbols, &["fmi2CancelStep"]);
            assert!(path.ends_with("binaries/linux64/Fixture.so"));
        }
        other => panic!("unexpected error {other}"),
    }
    assert!(err.to_string().contains("fmi2CancelStep"));
}

#[test]
fn vendor_annotations_and_unknown_attributes_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let options = FixtureOptions {
        vendor_annotations: true,
        ..Default::default()
    };
    let xml = support::model_description(&options);
    assert!(xml.contains("<Annotations>") && xml.contains("VendorAnnotations"));
    let path = build_fixture_fmu(dir.path(), "Vendor.fmu", &options);
    let fmu = Fmu::open(&path).unwrap();
    let md = fmu.model_description();
    assert_eq!(md.model_variables.len(), 15);
    assert_eq!(md.variable("y").unwrap().value_reference, 2);
    let (logger, _) = collecting_logger();
    let mut inst = fmu.instantiate("v", logger, false).unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.do_step(0.0, 0.1).unwrap();
}

#[test]
fn archive_entry_outside_the_folder_is_refused_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let target = dir.path().join("unpack");
    std::fs::create_dir(&target).unwrap();
    for evil in [
        "../escaped.txt",
        "resources/../../escaped.txt",
        "/tmp/escaped-abs.txt",
    ] {
        let archive = dir.path().join("evil.fmu");
        write_zip(
            &archive,
            &[
                ("modelDescription.xml".into(), b"<x/>".to_vec()),
                (evil.into(), b"gotcha".to_vec()),
            ],
        );
        let err = crankcheck_fmi2_import::archive::unpack_into(&archive, &target).unwrap_err();
        match &err {
            ImportError::UnsafeEntry { entry, .. } => assert_eq!(entry, evil),
            other => panic!("unexpected error {other}"),
        }
        assert!(err.to_string().contains(evil));
        assert!(!dir.path().join("escaped.txt").exists());
        assert!(!std::path::Path::new("/tmp/escaped-abs.txt").exists());
        // Validation happens before writing: not even the harmless entry was unpacked.
        assert_eq!(std::fs::read_dir(&target).unwrap().count(), 0);
        // Opening it as an FMU reports the same refusal.
        assert!(matches!(
            Fmu::open(&archive),
            Err(ImportError::UnsafeEntry { .. })
        ));
    }
}

#[test]
fn symlink_entries_are_refused() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let archive = dir.path().join("link.fmu");
    let file = std::fs::File::create(&archive).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default();
    zip.add_symlink("resources/link", "/etc", opts).unwrap();
    zip.start_file("resources/link/passwd", opts).unwrap();
    zip.write_all(b"x").unwrap();
    zip.finish().unwrap();
    let target = dir.path().join("unpack");
    std::fs::create_dir(&target).unwrap();
    let err = crankcheck_fmi2_import::archive::unpack_into(&archive, &target).unwrap_err();
    assert!(
        matches!(&err, ImportError::UnsafeEntry { entry, .. } if entry == "resources/link"),
        "{err}"
    );
    assert_eq!(std::fs::read_dir(&target).unwrap().count(), 0);
}

#[test]
fn several_instances_live_side_by_side() {
    let dir = tempfile::tempdir().unwrap();
    let path = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let fmu = Fmu::open(&path).unwrap();
    let (logger, _) = collecting_logger();
    let mut a = fmu.instantiate("a", Arc::clone(&logger), false).unwrap();
    let mut b = fmu.instantiate("b", logger, false).unwrap();
    for inst in [&mut a, &mut b] {
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
    }
    a.set_real(&[0], &[1.0]).unwrap();
    b.set_real(&[0], &[-1.0]).unwrap();
    let (mut ya, mut yb) = ([0.0], [0.0]);
    a.get_real(&[2], &mut ya).unwrap();
    b.get_real(&[2], &mut yb).unwrap();
    assert_eq!((ya[0], yb[0]), (2.0, -2.0));
}

/// Writes a zip whose entries are stored or deflated as given.
fn write_zip_methods(path: &std::path::Path, entries: &[(&str, &[u8], zip::CompressionMethod)]) {
    use std::io::Write;
    let mut zip = zip::ZipWriter::new(std::fs::File::create(path).unwrap());
    for (name, data, method) in entries {
        let opts = zip::write::SimpleFileOptions::default().compression_method(*method);
        zip.start_file(*name, opts).unwrap();
        zip.write_all(data).unwrap();
    }
    zip.finish().unwrap();
}

#[test]
fn an_fmu_packed_in_another_archive_is_read_in_place_stored_or_deflated() {
    use crankcheck_fmi2_import::{FmuSource, read_model_description_of};
    use zip::CompressionMethod::{Deflated, Stored};

    let dir = tempfile::tempdir().unwrap();
    let path = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let bytes = std::fs::read(&path).unwrap();
    let outer = dir.path().join("system.ssp");
    // An entry before the FMUs, so that the stored one starts at an offset inside the file.
    write_zip_methods(
        &outer,
        &[
            ("SystemStructure.ssd", b"<x/>".as_slice(), Deflated),
            ("resources/stored.fmu", &bytes, Stored),
            ("resources/deflated.fmu", &bytes, Deflated),
        ],
    );
    for entry in ["resources/stored.fmu", "resources/deflated.fmu"] {
        let source = FmuSource::Packed {
            archive: outer.clone(),
            entry: entry.to_string(),
        };
        assert_eq!(source.shown(), outer.join(entry));
        assert_eq!(
            read_model_description_of(&source).unwrap().guid,
            FIXTURE_GUID
        );
        let fmu = Fmu::open_source(&source).unwrap();
        assert_eq!(fmu.source(), outer.join(entry));
        // The resources were unpacked beside the library, byte for byte.
        let resources = fmu
            .resource_uri()
            .strip_prefix("file://")
            .unwrap()
            .to_string();
        assert_eq!(
            std::fs::read(std::path::Path::new(&resources).join("data.txt")).unwrap(),
            b"resource\n"
        );
        let (logger, _) = collecting_logger();
        let mut inst = fmu.instantiate("packed", logger, false).unwrap();
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.set_real(&[1, 4], &[3.0, 0.5]).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        inst.set_real(&[0], &[2.0]).unwrap();
        inst.do_step(0.0, 0.25).unwrap();
        let mut r = [0.0; 2];
        inst.get_real(&[2, 3], &mut r).unwrap();
        // y = k·u = 6, x = 0.5 + 2·0.25 = 1
        assert_eq!(r, [6.0, 1.0], "{entry}");
    }

    // A missing entry and a folder entry are named with the archive.
    let missing = FmuSource::Packed {
        archive: outer.clone(),
        entry: "resources/none.fmu".into(),
    };
    let msg = Fmu::open_source(&missing).unwrap_err().to_string();
    assert!(
        msg.ends_with("system.ssp: the archive has no file \"resources/none.fmu\""),
        "{msg}"
    );
    // A packed archive that is not a zip is an archive error naming `archive/entry`.
    let junk = FmuSource::Packed {
        archive: outer.clone(),
        entry: "SystemStructure.ssd".into(),
    };
    let msg = Fmu::open_source(&junk).unwrap_err().to_string();
    assert!(msg.contains("system.ssp/SystemStructure.ssd"), "{msg}");
}
