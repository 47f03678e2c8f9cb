//! The data of a data group: the chain of DT/DZ blocks (directly, through DL data lists or
//! an HL header list), inflated and un-transposed, handed on in pieces so that memory is one
//! block at a time plus the nominated channels' samples.

use crate::block::{BlockFile, CycleGuard};
use crate::error::{MdfError, Result};

/// A DT block is handed on in pieces of at most this many bytes.
const DT_PIECE_BYTES: u64 = 1 << 20;

/// A DZ block may declare at most this many inflated bytes (writers use a few MiB).
pub const MAX_DZ_INFLATED_BYTES: u64 = 256 << 20;

/// Deflate cannot expand data by more than about 1032:1; a DZ block declaring more is corrupt.
const MAX_DEFLATE_RATIO: u64 = 1032;

/// The offsets of the data blocks (DT or DZ) of the data whose first block is `link`, in order.
pub fn data_blocks(file: &mut BlockFile, link: u64) -> Result<Vec<u64>> {
    let mut blocks = Vec::new();
    if link == 0 {
        return Ok(blocks);
    }
    let header = file.header(link)?;
    let first_list = match &header.id {
        b"DT" | b"DZ" => {
            blocks.push(link);
            return Ok(blocks);
        }
        b"HL" => file.block(link, &[b"HL"])?.link(0),
        b"DL" => link,
        other => {
            return Err(MdfError::block(
                &file.path,
                link,
                format!(
                    "data of type ##{}; expected ##DT, ##DZ, ##DL or ##HL",
                    String::from_utf8_lossy(other)
                ),
            ));
        }
    };
    let mut guard = CycleGuard::new("data list");
    let mut dl = first_list;
    while dl != 0 {
        guard.visit(&file.path, dl)?;
        let list = file.block(dl, &[b"DL"])?;
        let count = list.u32_at(&file.path, 4)? as usize;
        if list.links.len() < count + 1 {
            return Err(MdfError::block(
                &file.path,
                dl,
                format!(
                    "data list of {count} blocks has only {} links",
                    list.links.len()
                ),
            ));
        }
        for &block in &list.links[1..=count] {
            if block != 0 {
                blocks.push(block);
            }
        }
        dl = list.link(0);
    }
    Ok(blocks)
}

/// Calls `sink` with the bytes of every data block of `blocks` in order (DT blocks in
/// pieces, DZ blocks inflated whole).
pub fn stream_blocks(
    file: &mut BlockFile,
    blocks: &[u64],
    mut sink: impl FnMut(&[u8]) -> Result<()>,
) -> Result<()> {
    let mut buffer = Vec::new();
    for &offset in blocks {
        let header = file.header(offset)?;
        match &header.id {
            b"DT" => {
                let mut at = header.data_offset();
                let end = at + header.data_len();
                while at < end {
                    let n = (end - at).min(DT_PIECE_BYTES) as usize;
                    buffer.resize(n, 0);
                    file.read_at(at, &mut buffer, "##DT data")?;
                    sink(&buffer)?;
                    at += n as u64;
                }
            }
            b"DZ" => {
                let data = inflate_dz(file, offset, header.data_len())?;
                sink(&data)?;
            }
            other => {
                return Err(MdfError::block(
                    &file.path,
                    offset,
                    format!(
                        "data block of type ##{}; expected ##DT or ##DZ",
                        String::from_utf8_lossy(other)
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Reads and inflates the DZ block at `offset` (data section `len` bytes), undoing the
/// transposition of zip type 1; the result has exactly the declared original length.
fn inflate_dz(file: &mut BlockFile, offset: u64, len: u64) -> Result<Vec<u8>> {
    let path = file.path.clone();
    let bad = |message: String| MdfError::block(&path, offset, message);
    if len < 24 {
        return Err(bad(format!(
            "##DZ data section of {len} bytes, expected at least 24"
        )));
    }
    let mut head = [0u8; 24];
    let data_offset = offset + 24;
    file.read_at(data_offset, &mut head, "##DZ header")?;
    let original_type = [head[0], head[1]];
    let zip_type = head[2];
    let columns = u32::from_le_bytes([head[4], head[5], head[6], head[7]]) as usize;
    let original_len = u64::from_le_bytes(head[8..16].try_into().unwrap_or_default());
    let zipped_len = u64::from_le_bytes(head[16..24].try_into().unwrap_or_default());
    if &original_type != b"DT" {
        return Err(bad(format!(
            "##DZ of ##{} data; only compressed ##DT data is read",
            String::from_utf8_lossy(&original_type)
        )));
    }
    if zipped_len > len - 24 {
        return Err(bad(format!(
            "##DZ declares {zipped_len} compressed bytes, its block holds {}",
            len - 24
        )));
    }
    if original_len > MAX_DZ_INFLATED_BYTES || original_len > MAX_DEFLATE_RATIO * zipped_len + 64 {
        return Err(bad(format!(
            "##DZ declares {original_len} inflated bytes from {zipped_len} compressed bytes \
             (at most {} and {MAX_DEFLATE_RATIO}:1 are accepted)",
            MAX_DZ_INFLATED_BYTES
        )));
    }
    let mut zipped = vec![0u8; zipped_len as usize];
    file.read_at(data_offset + 24, &mut zipped, "##DZ compressed data")?;
    let inflated = inflate_exact(&zipped, original_len as usize).map_err(&bad)?;
    match zip_type {
        0 => Ok(inflated),
        1 if columns > 0 => Ok(untranspose(&inflated, columns)),
        1 => Err(bad("##DZ transposition with 0 columns".into())),
        other => Err(bad(format!(
            "##DZ zip type {other}; expected 0 (deflate) or 1 (transposition + deflate)"
        ))),
    }
}

/// Inflates zlib data to exactly `len` bytes: fewer, more, or a corrupt stream is an error.
pub fn inflate_exact(zipped: &[u8], len: usize) -> std::result::Result<Vec<u8>, String> {
    use flate2::{Decompress, FlushDecompress, Status};
    let mut out = vec![0u8; len];
    let mut inflater = Decompress::new(true);
    let status = inflater
        .decompress(zipped, &mut out, FlushDecompress::Finish)
        .map_err(|e| format!("##DZ data does not inflate: {e}"))?;
    let produced = inflater.total_out() as usize;
    if status != Status::StreamEnd {
        if produced == len {
            let mut extra = [0u8; 1];
            let rest = &zipped[(inflater.total_in() as usize).min(zipped.len())..];
            let _ = inflater.decompress(rest, &mut extra, FlushDecompress::Finish);
            if inflater.total_out() as usize > len {
                return Err(format!(
                    "##DZ data inflates beyond its declared {len} bytes"
                ));
            }
        } else {
            return Err(format!(
                "##DZ data ends after {produced} of its declared {len} inflated bytes"
            ));
        }
    }
    if produced < len {
        return Err(format!(
            "##DZ data inflates to {produced} bytes, {len} declared"
        ));
    }
    Ok(out)
}

/// Undoes MDF's byte transposition: the first `rows × columns` bytes were stored column by
/// column (`rows = len / columns`); the rest is as it was.
pub fn untranspose(data: &[u8], columns: usize) -> Vec<u8> {
    // Rows are restored in tiles of `TILE` records, so that both the column pieces read and
    // the records written stay in the cache.
    const TILE: usize = 64;
    let rows = data.len() / columns;
    let mut out = vec![0u8; data.len()];
    for r0 in (0..rows).step_by(TILE) {
        let r1 = (r0 + TILE).min(rows);
        let tile = &mut out[r0 * columns..r1 * columns];
        // Eight columns at a time: eight bytes gathered per record, written at once.
        let mut c = 0;
        while c + 8 <= columns {
            let pieces: [&[u8]; 8] =
                std::array::from_fn(|k| &data[(c + k) * rows + r0..(c + k) * rows + r1]);
            for (i, record) in tile.chunks_exact_mut(columns).enumerate() {
                let bytes: [u8; 8] = std::array::from_fn(|k| pieces[k][i]);
                record[c..c + 8].copy_from_slice(&bytes);
            }
            c += 8;
        }
        for c in c..columns {
            let piece = &data[c * rows + r0..c * rows + r1];
            for (record, &b) in tile.chunks_exact_mut(columns).zip(piece) {
                record[c] = b;
            }
        }
    }
    out[rows * columns..].copy_from_slice(&data[rows * columns..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn untranspose_restores_rows() {
        // Three records of two bytes (a0 a1, b0 b1, c0 c1) plus one trailing byte.
        let transposed = [b'a', b'b', b'c', b'A', b'B', b'C', b'z'];
        assert_eq!(untranspose(&transposed, 2), b"aAbBcCz".to_vec());
        // More records than a tile, and a remainder: record r, column c holds (r · 7 + c).
        let (rows, columns) = (1000usize, 5usize);
        let records: Vec<u8> = (0..rows * columns)
            .map(|i| ((i / columns) * 7 + i % columns) as u8)
            .chain([1, 2, 3])
            .collect();
        let mut transposed = vec![0u8; records.len()];
        for r in 0..rows {
            for c in 0..columns {
                transposed[c * rows + r] = records[r * columns + c];
            }
        }
        transposed[rows * columns..].copy_from_slice(&[1, 2, 3]);
        assert_eq!(untranspose(&transposed, columns), records);
    }

    fn zlib(data: &[u8]) -> Vec<u8> {
        let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
        e.write_all(data).unwrap();
        e.finish().unwrap()
    }

    #[test]
    fn inflation_must_match_the_declared_length() {
        let data = vec![7u8; 10_000];
        let z = zlib(&data);
        assert_eq!(inflate_exact(&z, 10_000).unwrap(), data);
        assert!(inflate_exact(&z, 9_999).unwrap_err().contains("beyond"));
        assert!(inflate_exact(&z, 10_001).unwrap_err().contains("10000"));
        assert!(inflate_exact(&z[..z.len() / 2], 10_000).is_err());
    }
}
