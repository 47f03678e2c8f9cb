//! Opening an MDF 4 file: the ID and HD blocks, then every data group, channel group and
//! channel with its conversion, unit and source, into a catalog ([`MdfFile`]). No sample data
//! is read here.

use crate::block::{BlockFile, CycleGuard};
use crate::conversion::Conversion;
use crate::error::{MdfError, Result};
use std::path::Path;

/// How a channel's raw value is stored in its record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DataType {
    UnsignedLe,
    UnsignedBe,
    SignedLe,
    SignedBe,
    FloatLe,
    FloatBe,
    /// Strings, byte arrays and other non-numeric types (listed, not read as numbers).
    Other(u8),
}

impl DataType {
    fn from_code(code: u8) -> DataType {
        match code {
            0 => DataType::UnsignedLe,
            1 => DataType::UnsignedBe,
            2 => DataType::SignedLe,
            3 => DataType::SignedBe,
            4 => DataType::FloatLe,
            5 => DataType::FloatBe,
            other => DataType::Other(other),
        }
    }

    /// Whether raw values are integers.
    pub fn is_integer(self) -> bool {
        matches!(
            self,
            DataType::UnsignedLe | DataType::UnsignedBe | DataType::SignedLe | DataType::SignedBe
        )
    }
}

/// One channel of the catalog.
#[derive(Debug, Clone)]
pub struct Channel {
    /// The CN name as recorded (INCA: `nEng\ETKC:1`).
    pub name: String,
    pub unit: String,
    /// The source (SI) name and path, when the channel has one.
    pub source: Option<String>,
    pub source_path: Option<String>,
    /// `cn_type`: 0 fixed length, 1 VLSD, 2 master, 3 virtual master, 4 sync, 5 maximum
    /// length, 6 virtual data.
    pub channel_type: u8,
    /// `cn_sync_type`: 1 time.
    pub sync_type: u8,
    pub data_type: DataType,
    pub byte_offset: u32,
    pub bit_offset: u8,
    pub bit_count: u32,
    /// Bit position of the invalidation bit in the record's invalidation bytes.
    pub invalidation_bit: Option<u32>,
    /// Every value is invalid (`cn_flags` bit 0).
    pub all_invalid: bool,
    pub conversion: Conversion,
}

impl Channel {
    /// Whether this is its group's master (time) channel.
    pub fn is_master(&self) -> bool {
        self.channel_type == 2 || self.channel_type == 3
    }

    /// Whether the value is computed from the record index (virtual channels).
    pub fn is_virtual(&self) -> bool {
        self.channel_type == 3 || self.channel_type == 6
    }
}

/// One channel group (records of one layout, one master).
#[derive(Debug, Clone)]
pub struct Group {
    /// Index of the group in the file (data groups in order, their channel groups in order).
    pub index: usize,
    /// Index of its data group.
    pub data_group: usize,
    /// The acquisition name (CG `acq_name`), when given.
    pub name: Option<String>,
    /// The acquisition source name (CG `acq_source`), when given.
    pub source: Option<String>,
    pub record_id: u64,
    pub record_count: u64,
    pub data_bytes: u32,
    pub invalidation_bytes: u32,
    /// A VLSD group (variable-length records of another group's channel).
    pub vlsd: bool,
    pub channels: Vec<Channel>,
    /// Index in `channels` of the master channel.
    pub master: Option<usize>,
}

/// One data group: the link to its data and the size of its record ids.
#[derive(Debug, Clone)]
pub struct DataGroup {
    pub data_link: u64,
    pub record_id_size: u8,
    /// Indices of its channel groups in [`MdfFile::groups`].
    pub groups: Vec<usize>,
}

/// An open MDF 4 file with its catalog.
#[derive(Debug)]
pub struct MdfFile {
    pub(crate) file: BlockFile,
    /// `4.10` etc.
    pub version: String,
    pub groups: Vec<Group>,
    pub data_groups: Vec<DataGroup>,
}

impl MdfFile {
    /// Opens `path`, checks its identification and reads the catalog.
    pub fn open(path: &Path) -> Result<MdfFile> {
        let mut file = BlockFile::open(path)?;
        let version = read_identification(&mut file)?;
        let hd = file.block(64, &[b"HD"])?;
        let mut groups = Vec::new();
        let mut data_groups = Vec::new();
        let mut guard = CycleGuard::new("data group");
        let mut dg_offset = hd.link(0);
        while dg_offset != 0 {
            guard.visit(&file.path, dg_offset)?;
            let dg = file.block(dg_offset, &[b"DG"])?;
            let record_id_size = dg.u8_at(&file.path, 0)?;
            if ![0, 1, 2, 4, 8].contains(&record_id_size) {
                return Err(MdfError::block(
                    &file.path,
                    dg_offset,
                    format!("record id size {record_id_size}, expected 0, 1, 2, 4 or 8 bytes"),
                ));
            }
            let data_group = data_groups.len();
            let mut members = Vec::new();
            let mut cg_guard = CycleGuard::new("channel group");
            let mut cg_offset = dg.link(1);
            while cg_offset != 0 {
                cg_guard.visit(&file.path, cg_offset)?;
                let (group, next) = read_group(&mut file, cg_offset, groups.len(), data_group)?;
                members.push(groups.len());
                groups.push(group);
                cg_offset = next;
            }
            if record_id_size == 0 && members.len() > 1 {
                return Err(MdfError::block(
                    &file.path,
                    dg_offset,
                    format!(
                        "{} channel groups share a data group without record ids",
                        members.len()
                    ),
                ));
            }
            data_groups.push(DataGroup {
                data_link: dg.link(2),
                record_id_size,
                groups: members,
            });
            dg_offset = dg.link(0);
        }
        Ok(MdfFile {
            file,
            version,
            groups,
            data_groups,
        })
    }

    pub fn path(&self) -> &Path {
        &self.file.path
    }

    /// Every channel with its group, in file order.
    pub fn channels(&self) -> impl Iterator<Item = (&Group, &Channel)> {
        self.groups
            .iter()
            .flat_map(|g| g.channels.iter().map(move |c| (g, c)))
    }
}

/// Checks the ID block and returns the version (`4.10`).
fn read_identification(file: &mut BlockFile) -> Result<String> {
    let mut id = [0u8; 64];
    let head = file.len.min(64) as usize;
    file.read_at(0, &mut id[..head], "identification block")?;
    let magic = &id[0..8];
    if magic != b"MDF     " && magic != b"UnFinMF " {
        return Err(MdfError::NotMdf {
            path: file.path.clone(),
            found: String::from_utf8_lossy(&id[..head.min(8)]).into_owned(),
        });
    }
    if head < 64 {
        return Err(MdfError::Truncated {
            path: file.path.clone(),
            what: "identification block".into(),
            offset: 0,
            needed: 64,
            file_len: file.len,
        });
    }
    let version = String::from_utf8_lossy(&id[8..16]).trim().to_string();
    let number = u16::from_le_bytes([id[28], id[29]]);
    if !(400..500).contains(&number) {
        return Err(MdfError::Version {
            path: file.path.clone(),
            version: if version.is_empty() {
                number.to_string()
            } else {
                version
            },
        });
    }
    if magic == b"UnFinMF " {
        return Err(MdfError::File {
            path: file.path.clone(),
            message: "the file is not finalized (`UnFinMF`): the recording was not closed; \
                      finalize it with the recording tool"
                .into(),
        });
    }
    Ok(version)
}

/// Reads the CG block at `offset` with its channels; returns it and the next CG's offset.
fn read_group(
    file: &mut BlockFile,
    offset: u64,
    index: usize,
    data_group: usize,
) -> Result<(Group, u64)> {
    let cg = file.block(offset, &[b"CG"])?;
    let path = file.path.clone();
    let record_id = cg.u64_at(&path, 0)?;
    let record_count = cg.u64_at(&path, 8)?;
    let flags = cg.u16_at(&path, 16)?;
    let data_bytes = cg.u32_at(&path, 24)?;
    let invalidation_bytes = cg.u32_at(&path, 28)?;
    let name = non_empty(file.text(cg.link(2))?);
    let source = match cg.link(3) {
        0 => None,
        si => non_empty(read_source(file, si)?.0),
    };
    let mut group = Group {
        index,
        data_group,
        name,
        source,
        record_id,
        record_count,
        data_bytes,
        invalidation_bytes,
        vlsd: flags & 1 != 0,
        channels: Vec::new(),
        master: None,
    };
    let mut guard = CycleGuard::new("channel");
    let mut cn_offset = cg.link(1);
    while cn_offset != 0 && !group.vlsd {
        guard.visit(&path, cn_offset)?;
        let (channel, next) = read_channel(file, cn_offset, &group)?;
        if channel.is_master() && group.master.is_none() {
            group.master = Some(group.channels.len());
        }
        group.channels.push(channel);
        cn_offset = next;
    }
    Ok((group, cg.link(0)))
}

/// Reads the CN block at `offset`; returns it and the next CN's offset.
fn read_channel(file: &mut BlockFile, offset: u64, group: &Group) -> Result<(Channel, u64)> {
    let cn = file.block(offset, &[b"CN"])?;
    let path = file.path.clone();
    let channel_type = cn.u8_at(&path, 0)?;
    let sync_type = cn.u8_at(&path, 1)?;
    let data_type = DataType::from_code(cn.u8_at(&path, 2)?);
    let bit_offset = cn.u8_at(&path, 3)?;
    let byte_offset = cn.u32_at(&path, 4)?;
    let bit_count = cn.u32_at(&path, 8)?;
    let flags = cn.u32_at(&path, 12)?;
    let invalidation_pos = cn.u32_at(&path, 16)?;
    let name = file.text(cn.link(2))?;
    let (source, source_path) = match cn.link(3) {
        0 => (None, None),
        si => {
            let (n, p) = read_source(file, si)?;
            (non_empty(n), non_empty(p))
        }
    };
    let conversion = Conversion::read(file, cn.link(4), data_type.is_integer())?;
    let mut unit = file.text(cn.link(6))?;
    if unit.is_empty() && cn.link(4) != 0 {
        let cc = file.block(cn.link(4), &[b"CC"])?;
        unit = file.text(cc.link(1))?;
    }
    let channel = Channel {
        name,
        unit,
        source,
        source_path,
        channel_type,
        sync_type,
        data_type,
        byte_offset,
        bit_offset,
        bit_count,
        invalidation_bit: (flags & 2 != 0).then_some(invalidation_pos),
        all_invalid: flags & 1 != 0,
        conversion,
    };
    check_layout(&path, &channel, group)?;
    Ok((channel, cn.link(0)))
}

/// Checks that a numeric channel's bits lie inside its group's record (and its invalidation
/// bit inside the invalidation bytes).
fn check_layout(path: &Path, c: &Channel, group: &Group) -> Result<()> {
    let error = |message: String| MdfError::Channel {
        path: path.to_path_buf(),
        channel: c.name.clone(),
        group: group.index,
        message,
    };
    if c.is_virtual() || c.channel_type == 1 || matches!(c.data_type, DataType::Other(_)) {
        return Ok(());
    }
    if c.bit_offset > 7 {
        return Err(error(format!(
            "bit offset {}, expected 0 to 7",
            c.bit_offset
        )));
    }
    let float = matches!(c.data_type, DataType::FloatLe | DataType::FloatBe);
    if float && !(c.bit_count == 32 || c.bit_count == 64) || float && c.bit_offset != 0 {
        return Err(error(format!(
            "a float of {} bits at bit offset {}, expected 32 or 64 bits at bit offset 0",
            c.bit_count, c.bit_offset
        )));
    }
    if !float && !(1..=64).contains(&c.bit_count) {
        return Err(error(format!(
            "an integer of {} bits, expected 1 to 64",
            c.bit_count
        )));
    }
    let end =
        u64::from(c.byte_offset) + (u64::from(c.bit_offset) + u64::from(c.bit_count)).div_ceil(8);
    if end > u64::from(group.data_bytes) {
        return Err(error(format!(
            "its {} bits at byte {} bit {} end at byte {end}, but the group's records hold {} data bytes",
            c.bit_count, c.byte_offset, c.bit_offset, group.data_bytes
        )));
    }
    if let Some(bit) = c.invalidation_bit
        && u64::from(bit) >= 8 * u64::from(group.invalidation_bytes)
    {
        return Err(error(format!(
            "invalidation bit {bit}, but the group's records hold {} invalidation bytes",
            group.invalidation_bytes
        )));
    }
    Ok(())
}

/// The name and path of the SI block at `offset`.
fn read_source(file: &mut BlockFile, offset: u64) -> Result<(String, String)> {
    let si = file.block(offset, &[b"SI"])?;
    Ok((file.text(si.link(0))?, file.text(si.link(1))?))
}

fn non_empty(text: String) -> Option<String> {
    (!text.is_empty()).then_some(text)
}
