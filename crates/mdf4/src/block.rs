//! Reading single MDF 4 blocks from a file: the common header (`##XX`, length, link count),
//! the links and the data section, every length checked against the file's size.
//!
//! Metadata blocks (everything but data blocks) are read whole and are limited to
//! [`MAX_META_BLOCK_BYTES`]; data blocks are read piecewise by [`crate::data`].

use crate::error::{MdfError, Result};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// The largest metadata block read (a TX or MD block larger than this is refused).
pub const MAX_META_BLOCK_BYTES: u64 = 64 << 20;

/// The header of a block: its id (`DT` of `##DT`), total length and link count.
#[derive(Debug, Clone, Copy)]
pub struct Header {
    pub id: [u8; 2],
    pub offset: u64,
    pub length: u64,
    pub link_count: u64,
}

impl Header {
    /// Byte offset of the data section (after the links).
    pub fn data_offset(&self) -> u64 {
        self.offset + 24 + 8 * self.link_count
    }

    /// Length of the data section in bytes.
    pub fn data_len(&self) -> u64 {
        self.length - 24 - 8 * self.link_count
    }

    /// The id as text (`DT`).
    pub fn id_text(&self) -> String {
        String::from_utf8_lossy(&self.id).into_owned()
    }
}

/// A metadata block: header, links and data section.
#[derive(Debug, Clone)]
pub struct Block {
    pub header: Header,
    pub links: Vec<u64>,
    pub data: Vec<u8>,
}

impl Block {
    /// Link `k` (0 when the block has fewer links).
    pub fn link(&self, k: usize) -> u64 {
        self.links.get(k).copied().unwrap_or(0)
    }

    /// The data section's bytes `at..at + N`, or an error naming the block when it is shorter.
    pub fn bytes<const N: usize>(&self, path: &Path, at: usize) -> Result<[u8; N]> {
        self.data
            .get(at..at + N)
            .and_then(|s| s.try_into().ok())
            .ok_or_else(|| {
                MdfError::block(
                    path,
                    self.header.offset,
                    format!(
                        "##{} data section of {} bytes is too short (field at byte {at} of {N} bytes)",
                        self.header.id_text(),
                        self.data.len()
                    ),
                )
            })
    }

    pub fn u8_at(&self, path: &Path, at: usize) -> Result<u8> {
        Ok(self.bytes::<1>(path, at)?[0])
    }

    pub fn u16_at(&self, path: &Path, at: usize) -> Result<u16> {
        Ok(u16::from_le_bytes(self.bytes(path, at)?))
    }

    pub fn u32_at(&self, path: &Path, at: usize) -> Result<u32> {
        Ok(u32::from_le_bytes(self.bytes(path, at)?))
    }

    pub fn u64_at(&self, path: &Path, at: usize) -> Result<u64> {
        Ok(u64::from_le_bytes(self.bytes(path, at)?))
    }

    pub fn f64_at(&self, path: &Path, at: usize) -> Result<f64> {
        Ok(f64::from_le_bytes(self.bytes(path, at)?))
    }
}

/// An open MDF file with its size, for reading blocks at offsets.
#[derive(Debug)]
pub struct BlockFile {
    pub path: PathBuf,
    file: File,
    pub len: u64,
}

impl BlockFile {
    /// Opens `path` for reading.
    pub fn open(path: &Path) -> Result<BlockFile> {
        let io = |source| MdfError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = File::open(path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        Ok(BlockFile {
            path: path.to_path_buf(),
            file,
            len,
        })
    }

    /// Reads `buf.len()` bytes at `offset`; `what` names them in a truncation error.
    pub fn read_at(&mut self, offset: u64, buf: &mut [u8], what: &str) -> Result<()> {
        let needed = buf.len() as u64;
        if offset.checked_add(needed).is_none_or(|end| end > self.len) {
            return Err(MdfError::Truncated {
                path: self.path.clone(),
                what: what.to_string(),
                offset,
                needed,
                file_len: self.len,
            });
        }
        let io = |source| MdfError::Io {
            path: self.path.clone(),
            source,
        };
        self.file.seek(SeekFrom::Start(offset)).map_err(io)?;
        self.file.read_exact(buf).map_err(io)
    }

    /// Reads and checks the header of the block at `offset`.
    pub fn header(&mut self, offset: u64) -> Result<Header> {
        let mut raw = [0u8; 24];
        self.read_at(offset, &mut raw, "block header")?;
        if &raw[0..2] != b"##" {
            return Err(MdfError::block(
                &self.path,
                offset,
                format!(
                    "expected a block (`##`), found {:?}",
                    String::from_utf8_lossy(&raw[0..4])
                ),
            ));
        }
        let length = u64::from_le_bytes(raw[8..16].try_into().unwrap_or_default());
        let link_count = u64::from_le_bytes(raw[16..24].try_into().unwrap_or_default());
        let header = Header {
            id: [raw[2], raw[3]],
            offset,
            length,
            link_count,
        };
        let min = link_count.checked_mul(8).and_then(|l| l.checked_add(24));
        if min.is_none_or(|min| length < min) {
            return Err(MdfError::block(
                &self.path,
                offset,
                format!(
                    "##{} length {length} is shorter than its header and {link_count} links",
                    header.id_text()
                ),
            ));
        }
        if offset.checked_add(length).is_none_or(|end| end > self.len) {
            return Err(MdfError::Truncated {
                path: self.path.clone(),
                what: format!("##{} block", header.id_text()),
                offset,
                needed: length,
                file_len: self.len,
            });
        }
        Ok(header)
    }

    /// Reads the whole metadata block at `offset`, which must be one of `ids`.
    pub fn block(&mut self, offset: u64, ids: &[&[u8; 2]]) -> Result<Block> {
        let header = self.header(offset)?;
        if !ids.iter().any(|id| **id == header.id) {
            let wanted: Vec<String> = ids
                .iter()
                .map(|id| format!("##{}", String::from_utf8_lossy(*id)))
                .collect();
            return Err(MdfError::block(
                &self.path,
                offset,
                format!(
                    "expected {}, found ##{}",
                    wanted.join(" or "),
                    header.id_text()
                ),
            ));
        }
        if header.length > MAX_META_BLOCK_BYTES {
            return Err(MdfError::block(
                &self.path,
                offset,
                format!(
                    "##{} of {} bytes is larger than the {} bytes accepted for it",
                    header.id_text(),
                    header.length,
                    MAX_META_BLOCK_BYTES
                ),
            ));
        }
        let mut rest = vec![0u8; (header.length - 24) as usize];
        self.read_at(offset + 24, &mut rest, "block")?;
        let link_bytes = 8 * header.link_count as usize;
        let links = rest[..link_bytes]
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap_or_default()))
            .collect();
        let data = rest.split_off(link_bytes);
        Ok(Block {
            header,
            links,
            data,
        })
    }

    /// The text of a TX block, or of an MD block with its XML tags removed (an MD block's
    /// `<TX>` element, if any); `""` for link 0.
    pub fn text(&mut self, offset: u64) -> Result<String> {
        if offset == 0 {
            return Ok(String::new());
        }
        let block = self.block(offset, &[b"TX", b"MD"])?;
        let end = block
            .data
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(block.data.len());
        let text = String::from_utf8_lossy(&block.data[..end]).into_owned();
        if block.header.id == *b"MD" {
            return Ok(md_text(&text));
        }
        Ok(text)
    }
}

/// The plain text of an MD block's XML: the content of its first `<TX>` element, else all
/// text outside tags, trimmed.
fn md_text(xml: &str) -> String {
    if let Some(start) = xml.find("<TX>")
        && let Some(len) = xml[start + 4..].find("</TX>")
    {
        return unescape(xml[start + 4..start + 4 + len].trim());
    }
    let mut out = String::new();
    let mut in_tag = false;
    for c in xml.chars() {
        match c {
            '<' => in_tag = true,
            '>' => in_tag = false,
            c if !in_tag => out.push(c),
            _ => {}
        }
    }
    unescape(out.trim())
}

/// XML's five predefined entities.
fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// A guard against link cycles in one linked list: remembers the offsets visited.
pub struct CycleGuard {
    list: &'static str,
    seen: std::collections::HashSet<u64>,
}

impl CycleGuard {
    pub fn new(list: &'static str) -> CycleGuard {
        CycleGuard {
            list,
            seen: std::collections::HashSet::new(),
        }
    }

    /// Records `offset`; an error when it was visited before.
    pub fn visit(&mut self, path: &Path, offset: u64) -> Result<()> {
        if self.seen.insert(offset) {
            Ok(())
        } else {
            Err(MdfError::LinkCycle {
                path: path.to_path_buf(),
                list: self.list,
                offset,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn md_text_takes_the_tx_element() {
        assert_eq!(md_text("<CNunit><TX>N&amp;m</TX></CNunit>"), "N&m");
        assert_eq!(md_text("<a>rpm</a>"), "rpm");
    }
}
