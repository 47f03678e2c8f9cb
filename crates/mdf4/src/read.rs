//! Reading the samples of chosen channels: each data group holding one of them is streamed
//! once ([`crate::data`]); its records (sorted, or unsorted with record ids) are cut out and
//! only the chosen channels and their groups' masters are decoded and converted.

use crate::conversion::Converted;
use crate::data::{data_blocks, stream_blocks};
use crate::error::{MdfError, Result};
use crate::file::{Channel, DataType, MdfFile};
use std::collections::BTreeMap;
use std::sync::Arc;

/// A channel, by its group's index and its index in the group.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct ChannelRef {
    pub group: usize,
    pub channel: usize,
}

/// The samples of one channel, physical values; invalid samples are NaN.
#[derive(Debug, Clone)]
pub struct Signal {
    pub channel: ChannelRef,
    /// Its group's master channel (shared by the signals of one group); for a group without a
    /// master, the record index.
    pub time: Arc<Vec<f64>>,
    pub values: Vec<f64>,
    /// Whether each sample is invalid (all false when the channel has no invalidation bit).
    pub invalid: Vec<bool>,
}

/// How one channel is decoded from a record.
struct Decoder {
    kind: Kind,
    byte_offset: usize,
    bytes: usize,
    bit_offset: u32,
    bit_count: u32,
    invalid: Option<(usize, u8)>,
    all_invalid: bool,
    raw: Vec<f64>,
    flags: Vec<bool>,
}

#[derive(Clone, Copy)]
enum Kind {
    F64(bool),
    F32(bool),
    Unsigned(bool),
    Signed(bool),
    Index,
}

impl Decoder {
    fn new(c: &Channel, data_bytes: u32, capacity: usize) -> std::result::Result<Decoder, String> {
        let be = matches!(
            c.data_type,
            DataType::UnsignedBe | DataType::SignedBe | DataType::FloatBe
        );
        let kind = if c.is_virtual() {
            Kind::Index
        } else if c.channel_type == 1 {
            return Err("a variable-length (VLSD) channel holds no numbers".into());
        } else {
            match (c.data_type, c.bit_count) {
                (DataType::FloatLe | DataType::FloatBe, 64) => Kind::F64(be),
                (DataType::FloatLe | DataType::FloatBe, _) => Kind::F32(be),
                (DataType::UnsignedLe | DataType::UnsignedBe, _) => Kind::Unsigned(be),
                (DataType::SignedLe | DataType::SignedBe, _) => Kind::Signed(be),
                (DataType::Other(code), _) => {
                    return Err(format!("data type {code} (text or bytes) holds no numbers"));
                }
            }
        };
        let bytes = (c.bit_offset as u32 + c.bit_count).div_ceil(8) as usize;
        Ok(Decoder {
            kind,
            byte_offset: c.byte_offset as usize,
            bytes,
            bit_offset: u32::from(c.bit_offset),
            bit_count: c.bit_count,
            invalid: c
                .invalidation_bit
                .map(|bit| (data_bytes as usize + bit as usize / 8, 1u8 << (bit % 8))),
            all_invalid: c.all_invalid,
            raw: Vec::with_capacity(capacity),
            flags: Vec::new(),
        })
    }

    /// Decodes the raw value of `record` (the record without its id), number `index`.
    #[inline]
    fn push(&mut self, record: &[u8], index: u64) {
        let o = self.byte_offset;
        let value = match self.kind {
            Kind::F64(be) => {
                let b: [u8; 8] = record[o..o + 8].try_into().unwrap_or_default();
                if be {
                    f64::from_be_bytes(b)
                } else {
                    f64::from_le_bytes(b)
                }
            }
            Kind::F32(be) => {
                let b: [u8; 4] = record[o..o + 4].try_into().unwrap_or_default();
                f64::from(if be {
                    f32::from_be_bytes(b)
                } else {
                    f32::from_le_bytes(b)
                })
            }
            Kind::Unsigned(be) => self.bits(record, be) as f64,
            Kind::Signed(be) => {
                let shift = 128 - self.bit_count;
                (((self.bits(record, be) << shift) as i128) >> shift) as f64
            }
            Kind::Index => index as f64,
        };
        self.raw.push(value);
        if let Some((byte, mask)) = self.invalid {
            self.flags.push(record[byte] & mask != 0);
        }
    }

    /// The channel's bits as an unsigned integer (little or big endian bytes, shifted by the bit
    /// offset and masked to the bit count).
    #[inline]
    fn bits(&self, record: &[u8], be: bool) -> u128 {
        let bytes = &record[self.byte_offset..self.byte_offset + self.bytes];
        let mut v: u128 = 0;
        if be {
            for &b in bytes {
                v = (v << 8) | u128::from(b);
            }
        } else {
            for &b in bytes.iter().rev() {
                v = (v << 8) | u128::from(b);
            }
        }
        (v >> self.bit_offset) & ((1u128 << self.bit_count) - 1)
    }
}

/// The decoders of one channel group, with the group's record length.
struct GroupReader {
    group: usize,
    record_len: usize,
    records: u64,
    declared: u64,
    decoders: Vec<(usize, Decoder)>,
}

impl GroupReader {
    fn record(&mut self, record: &[u8]) {
        let index = self.records;
        for (_, d) in &mut self.decoders {
            d.push(record, index);
        }
        self.records += 1;
    }
}

impl MdfFile {
    /// Reads the samples of `wanted` (physical values, in the order given). Only the data
    /// groups holding them are read, one block at a time.
    pub fn read(&mut self, wanted: &[ChannelRef]) -> Result<Vec<Signal>> {
        let mut by_data_group: BTreeMap<usize, Vec<ChannelRef>> = BTreeMap::new();
        for &w in wanted {
            let group = self.groups.get(w.group).ok_or_else(|| MdfError::File {
                path: self.file.path.clone(),
                message: format!("no channel group {}", w.group),
            })?;
            if w.channel >= group.channels.len() {
                return Err(MdfError::File {
                    path: self.file.path.clone(),
                    message: format!("group {} has no channel {}", w.group, w.channel),
                });
            }
            by_data_group.entry(group.data_group).or_default().push(w);
        }
        let mut decoded: BTreeMap<ChannelRef, (Vec<f64>, Vec<bool>)> = BTreeMap::new();
        let mut times: BTreeMap<usize, Arc<Vec<f64>>> = BTreeMap::new();
        for (dg, refs) in by_data_group {
            self.read_data_group(dg, &refs, &mut decoded, &mut times)?;
        }
        let mut signals = Vec::with_capacity(wanted.len());
        for (k, &w) in wanted.iter().enumerate() {
            // A channel wanted twice is copied for all but its last place.
            let (values, invalid) = if wanted[k + 1..].contains(&w) {
                decoded.get(&w).cloned().unwrap_or_default()
            } else {
                decoded.remove(&w).unwrap_or_default()
            };
            signals.push(Signal {
                channel: w,
                time: times.get(&w.group).cloned().unwrap_or_default(),
                values,
                invalid,
            });
        }
        Ok(signals)
    }

    /// Streams data group `dg` and decodes `refs` and their groups' masters into `decoded` and
    /// `times`.
    fn read_data_group(
        &mut self,
        dg: usize,
        refs: &[ChannelRef],
        decoded: &mut BTreeMap<ChannelRef, (Vec<f64>, Vec<bool>)>,
        times: &mut BTreeMap<usize, Arc<Vec<f64>>>,
    ) -> Result<()> {
        let data_group = self.data_groups[dg].clone();
        let mut readers: Vec<GroupReader> = Vec::new();
        for &g in &data_group.groups {
            let group = &self.groups[g];
            let capacity = group.record_count.min(1 << 24) as usize;
            let mut wanted: Vec<usize> = refs
                .iter()
                .filter(|r| r.group == g)
                .map(|r| r.channel)
                .collect();
            if let Some(m) = group.master {
                wanted.push(m);
            }
            wanted.sort_unstable();
            wanted.dedup();
            let mut decoders = Vec::new();
            for c in wanted {
                let channel = &group.channels[c];
                let decoder =
                    Decoder::new(channel, group.data_bytes, capacity).map_err(|message| {
                        MdfError::Channel {
                            path: self.file.path.clone(),
                            channel: channel.name.clone(),
                            group: g,
                            message,
                        }
                    })?;
                decoders.push((c, decoder));
            }
            readers.push(GroupReader {
                group: g,
                record_len: group.data_bytes as usize + group.invalidation_bytes as usize,
                records: 0,
                declared: group.record_count,
                decoders,
            });
        }
        let vlsd: Vec<(u64, bool)> = data_group
            .groups
            .iter()
            .map(|&g| (self.groups[g].record_id, self.groups[g].vlsd))
            .collect();
        let blocks = data_blocks(&mut self.file, data_group.data_link)?;
        let path = self.file.path.clone();
        let id_size = data_group.record_id_size as usize;
        let mut pending: Vec<u8> = Vec::new();
        let mut consumed_total: u64 = 0;
        stream_blocks(&mut self.file, &blocks, |piece| {
            pending.extend_from_slice(piece);
            let used = if id_size == 0 {
                sorted_records(&pending, &mut readers[0])
            } else {
                unsorted_records(&pending, id_size, &vlsd, &mut readers).map_err(|m| {
                    MdfError::File {
                        path: path.clone(),
                        message: format!("data group {dg}, byte {}: {m}", consumed_total),
                    }
                })?
            };
            pending.drain(..used);
            consumed_total += used as u64;
            Ok(())
        })?;
        if id_size != 0 && !pending.is_empty() {
            return Err(MdfError::File {
                path: path.clone(),
                message: format!(
                    "data group {dg} ends inside a record ({} bytes left over)",
                    pending.len()
                ),
            });
        }
        for reader in readers {
            self.finish_group(reader, refs, decoded, times)?;
        }
        Ok(())
    }

    /// Checks a group's record count, converts its decoded raw values and files them.
    fn finish_group(
        &self,
        reader: GroupReader,
        refs: &[ChannelRef],
        decoded: &mut BTreeMap<ChannelRef, (Vec<f64>, Vec<bool>)>,
        times: &mut BTreeMap<usize, Arc<Vec<f64>>>,
    ) -> Result<()> {
        let group = &self.groups[reader.group];
        if reader.records < reader.declared {
            return Err(MdfError::File {
                path: self.file.path.clone(),
                message: format!(
                    "channel group {}: the data ends after {} of its {} records (truncated?)",
                    reader.group, reader.records, reader.declared
                ),
            });
        }
        for (c, decoder) in reader.decoders {
            let channel = &group.channels[c];
            let (values, invalid) =
                convert(channel, decoder).map_err(|message| MdfError::Channel {
                    path: self.file.path.clone(),
                    channel: channel.name.clone(),
                    group: reader.group,
                    message,
                })?;
            let r = ChannelRef {
                group: reader.group,
                channel: c,
            };
            let wanted = refs.contains(&r);
            if Some(c) == group.master {
                // The master's samples are moved into the shared time, copied only if wanted.
                let copy = wanted.then(|| values.clone());
                times.insert(reader.group, Arc::new(values));
                if let Some(values) = copy {
                    decoded.insert(r, (values, invalid));
                }
            } else if wanted {
                decoded.insert(r, (values, invalid));
            }
        }
        if group.master.is_none() {
            times.insert(
                reader.group,
                Arc::new((0..reader.records).map(|k| k as f64).collect()),
            );
        }
        Ok(())
    }
}

/// Decodes the complete records of a sorted data group at the start of `data` (at most the
/// group's declared count); returns the bytes used.
fn sorted_records(data: &[u8], reader: &mut GroupReader) -> usize {
    let len = reader.record_len.max(1);
    let left = reader.declared.saturating_sub(reader.records);
    let complete = ((data.len() / len) as u64).min(left) as usize;
    for record in data[..complete * len].chunks_exact(len) {
        reader.record(record);
    }
    if left == complete as u64 {
        // Everything after the declared records is padding.
        return data.len();
    }
    complete * len
}

/// Decodes the complete records of an unsorted data group at the start of `data`; returns the
/// bytes used (a record cut by the end of `data` waits for the next piece).
fn unsorted_records(
    data: &[u8],
    id_size: usize,
    groups: &[(u64, bool)],
    readers: &mut [GroupReader],
) -> std::result::Result<usize, String> {
    let mut at = 0;
    while data.len() - at >= id_size {
        let mut id = 0u64;
        for (k, &b) in data[at..at + id_size].iter().enumerate() {
            id |= u64::from(b) << (8 * k);
        }
        let k = groups
            .iter()
            .position(|(rid, _)| *rid == id)
            .ok_or_else(|| format!("record id {id} belongs to no channel group"))?;
        let body = at + id_size;
        let len = if groups[k].1 {
            let Some(b) = data.get(body..body + 4) else {
                break;
            };
            4 + u32::from_le_bytes(b.try_into().unwrap_or_default()) as usize
        } else {
            readers[k].record_len
        };
        if data.len() - body < len {
            break;
        }
        if !groups[k].1 {
            readers[k].record(&data[body..body + len]);
        }
        at = body + len;
    }
    Ok(at)
}

/// The physical values of a decoded channel; samples that are invalid (by their bit, the
/// channel's flag or a value-to-text entry without a text) are NaN and flagged.
fn convert(
    channel: &Channel,
    decoder: Decoder,
) -> std::result::Result<(Vec<f64>, Vec<bool>), String> {
    let Decoder {
        mut raw,
        mut flags,
        all_invalid,
        ..
    } = decoder;
    if flags.is_empty() {
        flags = vec![false; raw.len()];
    }
    if all_invalid {
        flags.iter_mut().for_each(|f| *f = true);
    }
    let conversion = &channel.conversion;
    for (value, flag) in raw.iter_mut().zip(flags.iter_mut()) {
        match conversion.apply(*value) {
            Converted::Value(v) => *value = v,
            Converted::Text(text) => {
                if *flag {
                    *value = f64::NAN;
                    continue;
                }
                return Err(format!(
                    "raw value {value} converts to the text `{text}`, which is not a number \
                     (numbers and the words closed/open, on/off, true/false, locked/unlocked, \
                     active/inactive, engaged/disengaged are)"
                ));
            }
            Converted::Invalid => *flag = true,
        }
        if *flag {
            *value = f64::NAN;
        }
    }
    Ok((raw, flags))
}
