//! Writing MDF 4.10: one data group with one channel group, a time master (`time`, s) and one
//! f64 channel per variable, records streamed as they come ([`Writer::begin`],
//! [`Writer::push_row`], [`Writer::finish`]).
//!
//! The file: ID, HD, FH (with its MD comment naming the writer), DG, CG, the CN blocks with
//! their name and unit TX blocks, then one DT block holding every record. The DT length and
//! the record count are written at [`Writer::finish`]; the start time is 0 so the same rows
//! give the same bytes.

use std::io::{Seek, SeekFrom, Write};

/// One channel to write: its name (`component.variable`) and unit (may be empty).
#[derive(Debug, Clone)]
pub struct ChannelSpec {
    pub name: String,
    pub unit: String,
}

/// A streaming MDF 4.10 writer over `W`.
pub struct Writer<W: Write + Seek> {
    out: W,
    columns: usize,
    rows: u64,
    record: Vec<u8>,
    /// Offsets of the CG cycle-count field and of the DT block.
    cycle_count_at: u64,
    dt_at: u64,
}

/// A block being laid out: header fields, links and data.
struct Block {
    id: [u8; 4],
    links: Vec<u64>,
    data: Vec<u8>,
}

impl Block {
    fn len(&self) -> u64 {
        24 + 8 * self.links.len() as u64 + self.data.len() as u64
    }

    fn bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(self.len() as usize);
        b.extend_from_slice(&self.id);
        b.extend_from_slice(&[0; 4]);
        b.extend_from_slice(&self.len().to_le_bytes());
        b.extend_from_slice(&(self.links.len() as u64).to_le_bytes());
        for link in &self.links {
            b.extend_from_slice(&link.to_le_bytes());
        }
        b.extend_from_slice(&self.data);
        b
    }
}

/// A TX (or MD) block of `text`, zero-terminated and padded to 8 bytes.
fn text_block(id: &[u8; 4], text: &str) -> Block {
    let mut data = text.as_bytes().to_vec();
    data.push(0);
    while !data.len().is_multiple_of(8) {
        data.push(0);
    }
    Block {
        id: *id,
        links: Vec::new(),
        data,
    }
}

/// The data section of a CN block: an f64 LE value at `byte_offset`, a master if `master`.
fn channel_data(byte_offset: u32, master: bool) -> Vec<u8> {
    let mut d = Vec::with_capacity(72);
    d.push(if master { 2 } else { 0 }); // cn_type: master / fixed length
    d.push(if master { 1 } else { 0 }); // cn_sync_type: time
    d.push(4); // cn_data_type: IEEE 754 little endian
    d.push(0); // cn_bit_offset
    d.extend_from_slice(&byte_offset.to_le_bytes());
    d.extend_from_slice(&64u32.to_le_bytes()); // cn_bit_count
    d.extend_from_slice(&0u32.to_le_bytes()); // cn_flags
    d.extend_from_slice(&0u32.to_le_bytes()); // cn_inval_bit_pos
    d.extend_from_slice(&[0, 0, 0, 0]); // precision, reserved, attachment count
    d.extend_from_slice(&[0; 48]); // value range and limits (not given)
    d
}

impl<W: Write + Seek> Writer<W> {
    /// Writes the file's structure for a time master and `channels` and prepares the records.
    pub fn begin(mut out: W, channels: &[ChannelSpec]) -> std::io::Result<Writer<W>> {
        let columns = channels.len() + 1;
        let mut layout: Vec<Block> = Vec::new();
        let mut at = 64u64;
        // Block k's offset, given the lengths of the blocks before it.
        let mut place = |block: Block, layout: &mut Vec<Block>| -> u64 {
            let offset = at;
            at += block.len();
            layout.push(block);
            offset
        };
        // Offsets are assigned in this order: HD, FH, MD, DG, CG, then per channel CN, TX name,
        // TX unit; the DT block last. Links are filled in once every offset is known.
        place(
            Block {
                id: *b"##HD",
                links: vec![0; 6],
                data: vec![0; 32],
            },
            &mut layout,
        );
        let fh = place(
            Block {
                id: *b"##FH",
                links: vec![0; 2],
                data: vec![0; 16],
            },
            &mut layout,
        );
        let comment = "<FHcomment><TX>written by crankcheck</TX><tool_id>crankcheck</tool_id>\
                       <tool_vendor>crankcheck</tool_vendor><tool_version>0.1</tool_version></FHcomment>";
        let md = place(text_block(b"##MD", comment), &mut layout);
        let dg = place(
            Block {
                id: *b"##DG",
                links: vec![0; 4],
                data: vec![0; 8],
            },
            &mut layout,
        );
        let cg = place(
            Block {
                id: *b"##CG",
                links: vec![0; 6],
                data: vec![0; 32],
            },
            &mut layout,
        );
        let names: Vec<(&str, &str)> = std::iter::once(("time", "s"))
            .chain(channels.iter().map(|c| (c.name.as_str(), c.unit.as_str())))
            .collect();
        let mut cn_offsets = Vec::with_capacity(columns);
        for (k, (name, unit)) in names.iter().enumerate() {
            let cn = place(
                Block {
                    id: *b"##CN",
                    links: vec![0; 8],
                    data: channel_data(8 * k as u32, k == 0),
                },
                &mut layout,
            );
            let cn_index = layout.len() - 1;
            let tx = place(text_block(b"##TX", name), &mut layout);
            let unit_tx = if unit.is_empty() {
                0
            } else {
                place(text_block(b"##TX", unit), &mut layout)
            };
            layout[cn_index].links[2] = tx;
            layout[cn_index].links[6] = unit_tx;
            cn_offsets.push((cn, cn_index));
        }
        let dt = at;
        for k in 0..cn_offsets.len() {
            let next = cn_offsets.get(k + 1).map_or(0, |c| c.0);
            layout[cn_offsets[k].1].links[0] = next;
        }
        let record_bytes = (8 * columns) as u32;
        for block in &mut layout {
            match &block.id {
                b"##HD" => {
                    block.links[0] = dg;
                    block.links[1] = fh;
                }
                b"##FH" => block.links[1] = md,
                b"##DG" => {
                    block.links[1] = cg;
                    block.links[2] = dt;
                }
                b"##CG" => {
                    block.links[1] = cn_offsets[0].0;
                    block.data[24..28].copy_from_slice(&record_bytes.to_le_bytes());
                }
                _ => {}
            }
        }
        out.write_all(&identification())?;
        for block in &layout {
            out.write_all(&block.bytes())?;
        }
        // The DT header; its length is written by `finish`.
        out.write_all(b"##DT\0\0\0\0")?;
        out.write_all(&24u64.to_le_bytes())?;
        out.write_all(&0u64.to_le_bytes())?;
        Ok(Writer {
            out,
            columns,
            rows: 0,
            record: Vec::with_capacity(8 * columns),
            cycle_count_at: cg + 24 + 48 + 8,
            dt_at: dt,
        })
    }

    /// Writes one record: the time \[s\] and one value per channel (in `begin`'s order).
    pub fn push_row(&mut self, time_s: f64, values: &[f64]) -> std::io::Result<()> {
        if values.len() + 1 != self.columns {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "a row of {} values for {} channels",
                    values.len(),
                    self.columns - 1
                ),
            ));
        }
        self.record.clear();
        self.record.extend_from_slice(&time_s.to_le_bytes());
        for v in values {
            self.record.extend_from_slice(&v.to_le_bytes());
        }
        self.out.write_all(&self.record)?;
        self.rows += 1;
        Ok(())
    }

    /// The rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Writes the record count and the DT length, flushes, and returns the inner writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        let dt_len = 24 + self.rows * 8 * self.columns as u64;
        self.out.seek(SeekFrom::Start(self.dt_at + 8))?;
        self.out.write_all(&dt_len.to_le_bytes())?;
        self.out.seek(SeekFrom::Start(self.cycle_count_at))?;
        self.out.write_all(&self.rows.to_le_bytes())?;
        self.out.seek(SeekFrom::End(0))?;
        self.out.flush()?;
        Ok(self.out)
    }
}

/// The 64-byte identification block of an MDF 4.10 file.
fn identification() -> [u8; 64] {
    let mut id = [0u8; 64];
    id[0..8].copy_from_slice(b"MDF     ");
    id[8..16].copy_from_slice(b"4.10    ");
    id[16..24].copy_from_slice(b"crankchk");
    id[28..30].copy_from_slice(&410u16.to_le_bytes());
    id
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MdfFile;

    #[test]
    fn written_file_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("w.mf4");
        let file = std::fs::File::create(&path).unwrap();
        let channels = vec![
            ChannelSpec {
                name: "dvm.crankshaftTorque".into(),
                unit: "N.m".into(),
            },
            ChannelSpec {
                name: "dvm.gear".into(),
                unit: String::new(),
            },
        ];
        let mut w = Writer::begin(std::io::BufWriter::new(file), &channels).unwrap();
        for k in 0..5 {
            w.push_row(k as f64 * 0.01, &[100.0 + k as f64, 3.0])
                .unwrap();
        }
        w.finish().unwrap();
        let mut mdf = MdfFile::open(&path).unwrap();
        assert_eq!(mdf.groups.len(), 1);
        let g = &mdf.groups[0];
        assert_eq!(g.record_count, 5);
        let names: Vec<&str> = g.channels.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["time", "dvm.crankshaftTorque", "dvm.gear"]);
        assert_eq!(g.channels[1].unit, "N.m");
        let refs = [crate::ChannelRef {
            group: 0,
            channel: 1,
        }];
        let s = mdf.read(&refs).unwrap();
        assert_eq!(s[0].values, vec![100.0, 101.0, 102.0, 103.0, 104.0]);
        assert_eq!(s[0].time[4], 0.04);
    }
}
