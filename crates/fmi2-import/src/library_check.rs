//! Checks an FMU's shared library before it is loaded: the right format for this platform,
//! and no part the loader maps lying past the end of the file.
//!
//! The dynamic loader maps a library's segments straight from the file; a segment that
//! reaches past the end of a truncated file is mapped all the same, and the first access to
//! it kills the process with SIGBUS, inside the loader, where no error can be returned. So
//! before loading, the headers are read (only the headers, never the whole file) and checked:
//!
//! - **ELF** (`linux64`): 64-bit (class 2), little-endian (data 1), a shared object (`ET_DYN`,
//!   3), for this machine (x86-64, 62, or AArch64, 183); the program-header and section-header
//!   tables, and every program header's file range (`p_offset + p_filesz`), within the file.
//! - **PE** (`win64`): `MZ` and `PE\0\0` signatures, machine x86-64 (`0x8664`), a PE32+
//!   optional header, and the section table and every section's raw data within the file.
//! - Other platforms' libraries (`darwin64`, Mach-O) are loaded unchecked.
//!
//! A refusal is an [`ImportError::Library`] naming the file and what is wrong, expected and
//! actual value.

use std::io::{self, Read, Seek, SeekFrom};
use std::path::Path;

use crate::archive::MAX_ENTRY_BYTES;
use crate::error::ImportError;

/// The ELF machine this process runs on, with its name.
#[cfg(target_arch = "x86_64")]
const ELF_MACHINE: Option<(u16, &str)> = Some((62, "x86-64"));
/// The ELF machine this process runs on, with its name.
#[cfg(target_arch = "aarch64")]
const ELF_MACHINE: Option<(u16, &str)> = Some((183, "AArch64"));
/// The ELF machine this process runs on, with its name (not checked on this one).
#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
const ELF_MACHINE: Option<(u16, &str)> = None;

/// Size of an ELF64 file header, of a program header and of a section header, in bytes.
const ELF_HEADER_BYTES: u64 = 64;
const ELF_PHDR_BYTES: u64 = 56;
const ELF_SHDR_BYTES: u64 = 64;

/// Why a library is refused (without the path, which the caller adds).
type Refusal = String;

/// Checks the shared library at `path` for this platform (see the module doc); a regular
/// file of at most [`MAX_ENTRY_BYTES`].
pub(crate) fn check(path: &Path) -> Result<(), ImportError> {
    let refuse = |message: String| ImportError::Library {
        path: path.to_path_buf(),
        message,
    };
    let (mut file, len) =
        crate::regular_file::open(path, MAX_ENTRY_BYTES).map_err(|e| refuse(e.to_string()))?;
    let outcome = if cfg!(target_os = "linux") {
        check_elf(&mut file, len)
    } else if cfg!(target_os = "windows") {
        check_pe(&mut file, len)
    } else {
        Ok(Ok(()))
    };
    match outcome {
        Ok(result) => result.map_err(refuse),
        Err(e) => Err(refuse(format!("cannot read its headers: {e}"))),
    }
}

/// `count` bytes of `file` from `offset` (the caller has checked they lie within the file).
fn read_at(file: &mut (impl Read + Seek), offset: u64, count: u64) -> io::Result<Vec<u8>> {
    file.seek(SeekFrom::Start(offset))?;
    let mut bytes = Vec::with_capacity(usize::try_from(count).unwrap_or(0));
    file.take(count).read_to_end(&mut bytes)?;
    if (bytes.len() as u64) < count {
        return Err(io::ErrorKind::UnexpectedEof.into());
    }
    Ok(bytes)
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}
fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}
fn u64_at(b: &[u8], at: usize) -> u64 {
    let mut word = [0u8; 8];
    word.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(word)
}

/// Checks that `what` at file bytes `offset..offset + count` ends within `len`.
fn within(what: &str, offset: u64, count: u64, len: u64) -> Result<(), Refusal> {
    match offset.checked_add(count) {
        Some(end) if end <= len => Ok(()),
        end => Err(format!(
            "truncated or corrupt: {what} (file bytes {offset}..{}) ends past the end of the \
             file, which has {len} bytes",
            end.map_or_else(|| "overflow".to_string(), |e| e.to_string())
        )),
    }
}

/// Checks the ELF64 header `h` (at least 64 bytes) of a file of `len` bytes.
fn check_elf_header(h: &[u8], len: u64) -> Result<(), Refusal> {
    if h[4] != 2 {
        let found = if h[4] == 1 { " (32-bit)" } else { "" };
        return Err(format!(
            "expected a 64-bit ELF (class 2), found class {}{found}",
            h[4]
        ));
    }
    if h[5] != 1 {
        let found = if h[5] == 2 { " (big-endian)" } else { "" };
        return Err(format!(
            "expected a little-endian ELF (data 1), found data {}{found}",
            h[5]
        ));
    }
    let e_type = u16_at(h, 0x10);
    if e_type != 3 {
        return Err(format!(
            "expected a shared object, ELF type ET_DYN (3), found type {e_type}"
        ));
    }
    let machine = u16_at(h, 0x12);
    if let Some((expected, name)) = ELF_MACHINE.filter(|(m, _)| *m != machine) {
        return Err(format!(
            "built for ELF machine {machine}, expected {name} ({expected})"
        ));
    }
    let (phnum, phentsize) = (u64::from(u16_at(h, 0x38)), u64::from(u16_at(h, 0x36)));
    if phnum > 0 && phentsize != ELF_PHDR_BYTES {
        return Err(format!(
            "program header size {phentsize}, expected {ELF_PHDR_BYTES}"
        ));
    }
    within(
        "the program header table",
        u64_at(h, 0x20),
        phnum * ELF_PHDR_BYTES,
        len,
    )?;
    let (shoff, shnum, shentsize) = (
        u64_at(h, 0x28),
        u64::from(u16_at(h, 0x3c)),
        u64::from(u16_at(h, 0x3a)),
    );
    if shoff != 0 {
        if shnum > 0 && shentsize != ELF_SHDR_BYTES {
            return Err(format!(
                "section header size {shentsize}, expected {ELF_SHDR_BYTES}"
            ));
        }
        within(
            "the section header table",
            shoff,
            shnum * ELF_SHDR_BYTES,
            len,
        )?;
    }
    Ok(())
}

/// Checks an ELF shared library of `len` bytes (see the module doc). The outer `Result` is a
/// read error, the inner one a refusal.
fn check_elf(file: &mut (impl Read + Seek), len: u64) -> io::Result<Result<(), Refusal>> {
    let head = read_at(file, 0, len.min(ELF_HEADER_BYTES))?;
    let magic = b"\x7fELF";
    if !magic.starts_with(&head[..head.len().min(4)]) {
        return Ok(Err(format!(
            "not an ELF shared library: it starts with {:?}, expected {:?}",
            String::from_utf8_lossy(&head[..head.len().min(4)]),
            String::from_utf8_lossy(magic)
        )));
    }
    if len < ELF_HEADER_BYTES {
        return Ok(Err(format!(
            "truncated: the file has {len} bytes, fewer than the {ELF_HEADER_BYTES} of an ELF \
             header"
        )));
    }
    if let Err(refusal) = check_elf_header(&head, len) {
        return Ok(Err(refusal));
    }
    let phnum = u64::from(u16_at(&head, 0x38));
    let table = read_at(file, u64_at(&head, 0x20), phnum * ELF_PHDR_BYTES)?;
    for (i, ph) in table.chunks_exact(ELF_PHDR_BYTES as usize).enumerate() {
        let (offset, filesz) = (u64_at(ph, 8), u64_at(ph, 32));
        if let Err(refusal) = within(&format!("program header {i}"), offset, filesz, len) {
            return Ok(Err(refusal));
        }
    }
    Ok(Ok(()))
}

/// Checks a PE (Windows DLL) library of `len` bytes (see the module doc). The outer `Result`
/// is a read error, the inner one a refusal.
#[cfg_attr(not(target_os = "windows"), allow(dead_code))]
fn check_pe(file: &mut (impl Read + Seek), len: u64) -> io::Result<Result<(), Refusal>> {
    let dos = read_at(file, 0, len.min(64))?;
    if !dos.starts_with(b"MZ") {
        return Ok(Err(
            "not a PE library: it does not start with \"MZ\"".to_string()
        ));
    }
    if len < 64 {
        return Ok(Err(format!(
            "truncated: the file has {len} bytes, fewer than the 64 of a DOS header"
        )));
    }
    let pe = u64::from(u32_at(&dos, 0x3c));
    if let Err(refusal) = within("the PE and COFF headers", pe, 24 + 2, len) {
        return Ok(Err(refusal));
    }
    let coff = read_at(file, pe, 24 + 2)?;
    if &coff[..4] != b"PE\0\0" {
        return Ok(Err(format!("no \"PE\\0\\0\" signature at byte {pe}")));
    }
    let machine = u16_at(&coff, 4);
    if machine != 0x8664 {
        return Ok(Err(format!(
            "built for PE machine {machine:#06x}, expected x86-64 (0x8664)"
        )));
    }
    let optional_magic = u16_at(&coff, 24);
    if optional_magic != 0x20b {
        return Ok(Err(format!(
            "expected a PE32+ optional header (magic 0x020b), found {optional_magic:#06x}"
        )));
    }
    let sections = u64::from(u16_at(&coff, 6));
    let table = pe + 24 + u64::from(u16_at(&coff, 20));
    if let Err(refusal) = within("the section table", table, sections * 40, len) {
        return Ok(Err(refusal));
    }
    let headers = read_at(file, table, sections * 40)?;
    for (i, s) in headers.chunks_exact(40).enumerate() {
        let (size, offset) = (u64::from(u32_at(s, 16)), u64::from(u32_at(s, 20)));
        if let Err(refusal) = within(&format!("section {i}"), offset, size, len) {
            return Ok(Err(refusal));
        }
    }
    Ok(Ok(()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal PE32+ image: DOS header, PE header at 64, an optional header of 240 bytes,
    /// one section whose raw data is the file's last 512 bytes.
    fn pe_image() -> Vec<u8> {
        let mut b = vec![0u8; 1024];
        b[..2].copy_from_slice(b"MZ");
        b[0x3c..0x40].copy_from_slice(&64u32.to_le_bytes());
        b[64..68].copy_from_slice(b"PE\0\0");
        b[68..70].copy_from_slice(&0x8664u16.to_le_bytes());
        b[70..72].copy_from_slice(&1u16.to_le_bytes());
        b[84..86].copy_from_slice(&240u16.to_le_bytes());
        b[88..90].copy_from_slice(&0x20bu16.to_le_bytes());
        let section = 88 + 240;
        b[section + 16..section + 20].copy_from_slice(&512u32.to_le_bytes());
        b[section + 20..section + 24].copy_from_slice(&512u32.to_le_bytes());
        b
    }

    fn pe_refusal(bytes: &[u8]) -> Option<String> {
        let len = bytes.len() as u64;
        check_pe(&mut io::Cursor::new(bytes), len).unwrap().err()
    }

    #[test]
    fn a_pe_image_is_checked_for_signatures_machine_and_truncation() {
        let good = pe_image();
        assert_eq!(pe_refusal(&good), None);
        let message = pe_refusal(&good[..1023]).unwrap();
        assert!(
            message.contains("section 0") && message.contains("1023 bytes"),
            "{message}"
        );
        let message = pe_refusal(&good[..300]).unwrap();
        assert!(message.contains("section table"), "{message}");
        for cut in [0, 1, 10, 63, 64, 70] {
            assert!(pe_refusal(&good[..cut]).is_some(), "cut {cut}");
        }
        let mut arm = good.clone();
        arm[68..70].copy_from_slice(&0xaa64u16.to_le_bytes());
        let message = pe_refusal(&arm).unwrap();
        assert!(
            message.contains("0xaa64") && message.contains("0x8664"),
            "{message}"
        );
        let mut pe32 = good.clone();
        pe32[88..90].copy_from_slice(&0x10bu16.to_le_bytes());
        assert!(pe_refusal(&pe32).unwrap().contains("0x010b"));
        assert!(pe_refusal(b"\x7fELF and more").unwrap().contains("MZ"));
    }

    #[test]
    fn an_elf_header_with_tables_past_the_end_is_refused() {
        // A bare ELF64 x86-64 ET_DYN header claiming a section table past the end.
        let mut h = vec![0u8; 64];
        h[..4].copy_from_slice(b"\x7fELF");
        h[4] = 2;
        h[5] = 1;
        h[0x10] = 3;
        h[0x12..0x14].copy_from_slice(&ELF_MACHINE.map_or(62, |m| m.0).to_le_bytes());
        h[0x28..0x30].copy_from_slice(&64u64.to_le_bytes());
        h[0x3a] = 64;
        h[0x3c] = 1;
        let refusal = check_elf(&mut io::Cursor::new(&h), 64)
            .unwrap()
            .unwrap_err();
        assert!(
            refusal.contains("section header table") && refusal.contains("64..128"),
            "{refusal}"
        );
        // An offset near u64::MAX does not overflow into a pass.
        h[0x28..0x30].copy_from_slice(&u64::MAX.to_le_bytes());
        let refusal = check_elf(&mut io::Cursor::new(&h), 64)
            .unwrap()
            .unwrap_err();
        assert!(refusal.contains("overflow"), "{refusal}");
        // Without a section table the bare header passes.
        h[0x28..0x30].copy_from_slice(&0u64.to_le_bytes());
        assert_eq!(check_elf(&mut io::Cursor::new(&h), 64).unwrap(), Ok(()));
    }
}
