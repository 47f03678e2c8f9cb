//! Only regular files are read, never blocking, with a size limit (the probe: an FMU path at
//! `/dev/zero` read without end, a FIFO blocking forever).
#![cfg(unix)]

mod support;

use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use crankcheck_fmi2_import::archive::{MAX_ARCHIVE_BYTES, file_entries, read_entry};
use crankcheck_fmi2_import::xml::{MAX_XML_BYTES, read_file};
use crankcheck_fmi2_import::{Fmu, FmuSource, read_model_description};

/// Every reader of a path given by the user, applied to `path`: each must fail, within a few
/// seconds; returns their messages.
fn messages_for(path: &Path) -> Vec<String> {
    let path = path.to_path_buf();
    let (send, receive) = mpsc::channel();
    std::thread::spawn(move || {
        let packed = FmuSource::Packed {
            archive: path.clone(),
            entry: "a.fmu".into(),
        };
        let results: Vec<Result<(), String>> = vec![
            Fmu::open(&path).map(|_| ()).map_err(|e| e.to_string()),
            Fmu::open_source(&packed)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            read_model_description(&path)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            file_entries(&path).map(|_| ()).map_err(|e| e.to_string()),
            read_entry(&path, "x")
                .map(|_| ())
                .map_err(|e| e.to_string()),
            read_file(&path)
                .map(|_| ())
                .map_err(|e| format!("{}: {e}", path.display())),
        ];
        let _ = send.send(results);
    });
    let results = receive
        .recv_timeout(Duration::from_secs(20))
        .expect("the readers return within 20 s instead of blocking");
    results
        .into_iter()
        .enumerate()
        .map(|(i, r)| r.expect_err(&format!("reader {i} refuses the path")))
        .collect()
}

/// A FIFO made with `mkfifo` in `dir`.
fn fifo(dir: &Path) -> PathBuf {
    let path = dir.join("pipe.fmu");
    let status = std::process::Command::new("mkfifo")
        .arg(&path)
        .status()
        .unwrap();
    assert!(status.success());
    path
}

#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let path = fifo(dir.path());
    for (i, m) in messages_for(&path).iter().enumerate() {
        assert!(m.contains(&path.display().to_string()), "{i}: {m}");
        assert!(m.contains("not a regular file (a FIFO)"), "{i}: {m}");
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_device_is_refused_without_reading_it() {
    let path = Path::new("/dev/zero");
    for (i, m) in messages_for(path).iter().enumerate() {
        assert!(m.contains("/dev/zero"), "{i}: {m}");
        assert!(
            m.contains("not a regular file (a character device)"),
            "{i}: {m}"
        );
    }
}

#[test]
fn a_directory_is_no_archive_and_no_xml_file() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("folder.ssp");
    std::fs::create_dir(&folder).unwrap();
    for m in [
        file_entries(&folder).unwrap_err().to_string(),
        read_entry(&folder, "x").unwrap_err().to_string(),
        read_file(&folder).unwrap_err().to_string(),
    ] {
        assert!(m.contains("not a regular file (a directory)"), "{m}");
    }
}

#[test]
fn a_fifo_inside_an_fmu_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("F");
    std::fs::create_dir(&folder).unwrap();
    let status = std::process::Command::new("mkfifo")
        .arg(folder.join("modelDescription.xml"))
        .status()
        .unwrap();
    assert!(status.success());
    let (send, receive) = mpsc::channel();
    let f = folder.clone();
    std::thread::spawn(move || {
        let _ = send.send((
            Fmu::open(&f).unwrap_err().to_string(),
            read_model_description(&f).unwrap_err().to_string(),
        ));
    });
    let (a, b) = receive.recv_timeout(Duration::from_secs(20)).unwrap();
    for m in [a, b] {
        assert!(
            m.contains("modelDescription.xml") && m.contains("(a FIFO)"),
            "{m}"
        );
    }
}

#[test]
fn files_above_the_size_limits_are_refused_naming_size_and_limit() {
    assert_eq!(MAX_XML_BYTES, 128 << 20);
    assert_eq!(MAX_ARCHIVE_BYTES, 8 << 30);
    let dir = tempfile::tempdir().unwrap();
    // Sparse files: no disk space is used.
    let xml = dir.path().join("big.ssd");
    let file = std::fs::File::create(&xml).unwrap();
    file.set_len(MAX_XML_BYTES + 1).unwrap();
    let m = read_file(&xml).unwrap_err().to_string();
    assert!(
        m.contains(&format!("{} bytes", MAX_XML_BYTES + 1))
            && m.contains(&format!("limit of {MAX_XML_BYTES} bytes")),
        "{m}"
    );
    // Exactly at the limit is read (and then fails as XML, not on its size).
    file.set_len(MAX_XML_BYTES).unwrap();
    assert_eq!(read_file(&xml).unwrap().len() as u64, MAX_XML_BYTES);
    drop(file);
    std::fs::remove_file(&xml).unwrap();

    let archive = dir.path().join("huge.fmu");
    let file = std::fs::File::create(&archive).unwrap();
    file.set_len(MAX_ARCHIVE_BYTES + 1).unwrap();
    let m = Fmu::open(&archive).unwrap_err().to_string();
    assert!(
        m.starts_with(&archive.display().to_string())
            && m.contains(&format!("{} bytes", MAX_ARCHIVE_BYTES + 1))
            && m.contains(&format!("limit of {MAX_ARCHIVE_BYTES} bytes")),
        "{m}"
    );
}
