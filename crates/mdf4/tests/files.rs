//! Whole files: written by the crate's writer, then read back, cut, or corrupted.

use crankcheck_mdf4::write::{ChannelSpec, Writer};
use crankcheck_mdf4::{ChannelRef, MdfError, MdfFile};
use std::path::{Path, PathBuf};

/// A file of `rows` records: time = k / 100 s, `a` = k, `b` = −2k.
fn written(dir: &Path, rows: usize) -> PathBuf {
    let path = dir.join("w.mf4");
    let file = std::fs::File::create(&path).unwrap();
    let channels = [
        ChannelSpec {
            name: "a".into(),
            unit: "N.m".into(),
        },
        ChannelSpec {
            name: "b".into(),
            unit: String::new(),
        },
    ];
    let mut w = Writer::begin(std::io::BufWriter::new(file), &channels).unwrap();
    for k in 0..rows {
        w.push_row(k as f64 / 100.0, &[k as f64, -2.0 * k as f64])
            .unwrap();
    }
    w.finish().unwrap();
    path
}

fn error_of(path: &Path) -> String {
    match MdfFile::open(path).and_then(|mut f| {
        let refs: Vec<ChannelRef> = (0..f.groups[0].channels.len())
            .map(|c| ChannelRef {
                group: 0,
                channel: c,
            })
            .collect();
        f.read(&refs)
    }) {
        Ok(_) => panic!("{} was read", path.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn reads_back_what_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let path = written(dir.path(), 1000);
    let mut f = MdfFile::open(&path).unwrap();
    assert_eq!(f.version, "4.10");
    let s = f
        .read(&[ChannelRef {
            group: 0,
            channel: 2,
        }])
        .unwrap();
    assert_eq!(s[0].values.len(), 1000);
    assert_eq!(s[0].values[999], -1998.0);
    assert_eq!(s[0].time[999], 9.99);
    assert!(s[0].invalid.iter().all(|&i| !i));
}

#[test]
fn the_same_rows_give_the_same_bytes() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let bytes_a = std::fs::read(written(a.path(), 50)).unwrap();
    let bytes_b = std::fs::read(written(b.path(), 50)).unwrap();
    assert_eq!(bytes_a, bytes_b);
}

#[test]
fn not_mdf_and_mdf3_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("log.mf4");
    std::fs::write(&text, "time,a\n0,1\n").unwrap();
    assert!(matches!(MdfFile::open(&text), Err(MdfError::NotMdf { .. })));
    let mut v3 = vec![0u8; 64];
    v3[..16].copy_from_slice(b"MDF     3.30    ");
    v3[28..30].copy_from_slice(&330u16.to_le_bytes());
    let path = dir.path().join("v3.mdf");
    std::fs::write(&path, &v3).unwrap();
    let message = MdfFile::open(&path).unwrap_err().to_string();
    assert!(
        message.contains("MDF version 3.30 is not supported"),
        "{message}"
    );
}

#[test]
fn a_truncated_file_is_refused_at_every_cut() {
    let dir = tempfile::tempdir().unwrap();
    let path = written(dir.path(), 100);
    let whole = std::fs::read(&path).unwrap();
    let cut = dir.path().join("cut.mf4");
    // Every cut through the blocks, and through the records, is an error (never a panic).
    for len in (0..whole.len() - 1).step_by(7) {
        std::fs::write(&cut, &whole[..len]).unwrap();
        let message = error_of(&cut);
        assert!(
            message.contains("truncated") || message.contains("not an MDF file"),
            "cut at {len}: {message}"
        );
    }
}

#[test]
fn a_link_cycle_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = written(dir.path(), 10);
    let mut bytes = std::fs::read(&path).unwrap();
    // The first CN block's `cn_next` (its first link) pointed back at itself.
    let cn = (0..bytes.len() - 4)
        .find(|&k| &bytes[k..k + 4] == b"##CN")
        .unwrap();
    bytes[cn + 24..cn + 32].copy_from_slice(&(cn as u64).to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    let message = MdfFile::open(&path).unwrap_err().to_string();
    assert!(
        message.contains("link cycle in the channel list"),
        "{message}"
    );
}

#[test]
fn a_channel_outside_its_record_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = written(dir.path(), 10);
    let mut bytes = std::fs::read(&path).unwrap();
    // The last CN block's byte offset moved past the 24-byte record.
    let cn = (0..bytes.len() - 4)
        .rev()
        .find(|&k| &bytes[k..k + 4] == b"##CN")
        .unwrap();
    let data = cn + 24 + 8 * 8;
    bytes[data + 4..data + 8].copy_from_slice(&20u32.to_le_bytes());
    std::fs::write(&path, &bytes).unwrap();
    let message = MdfFile::open(&path).unwrap_err().to_string();
    assert!(message.contains("channel `b`"), "{message}");
    assert!(message.contains("24 data bytes"), "{message}");
}
