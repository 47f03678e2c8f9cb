//! FMU states: what `fmi2GetFMUstate` keeps and the byte format of `fmi2SerializeFMUstate`.
//!
//! Format (little endian): magic `CCFMI2ST`, format version `u32`, GUID length `u32` and
//! GUID bytes, FMI state `u8`, time `f64`, start time `f64`, model state length `u64` and
//! the model's [`crate::Model::state`] bytes. Deserializing checks every field and the total
//! length, and refuses a state of another FMU (GUID).

use crate::model::Model;
use crate::state_machine::FmiState;

/// An FMU state: the layer's part and the model's bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedState {
    pub fmi_state: FmiState,
    pub time: f64,
    pub start_time: f64,
    pub model: Vec<u8>,
}

const MAGIC: &[u8; 8] = b"CCFMI2ST";
const FORMAT_VERSION: u32 = 1;

pub fn serialized_len<M: Model>(state: &SavedState) -> usize {
    MAGIC.len() + 4 + 4 + M::GUID.len() + 1 + 8 + 8 + 8 + state.model.len()
}

pub fn serialize<M: Model>(state: &SavedState) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(serialized_len::<M>(state));
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(M::GUID.len() as u32).to_le_bytes());
    bytes.extend_from_slice(M::GUID.as_bytes());
    bytes.push(state.fmi_state.to_byte());
    bytes.extend_from_slice(&state.time.to_le_bytes());
    bytes.extend_from_slice(&state.start_time.to_le_bytes());
    bytes.extend_from_slice(&(state.model.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&state.model);
    bytes
}

/// A cursor over serialized bytes with messages that say what is missing where.
pub struct Reader<'a> {
    bytes: &'a [u8],
    position: usize,
}

impl<'a> Reader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, position: 0 }
    }

    pub fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], String> {
        let end = self
            .position
            .checked_add(n)
            .filter(|end| *end <= self.bytes.len());
        match end {
            Some(end) => {
                let slice = &self.bytes[self.position..end];
                self.position = end;
                Ok(slice)
            }
            None => Err(format!(
                "serialized state ends at byte {} while reading {what} ({n} bytes needed)",
                self.bytes.len()
            )),
        }
    }

    pub fn array<const N: usize>(&mut self, what: &str) -> Result<[u8; N], String> {
        let slice = self.take(N, what)?;
        let mut array = [0u8; N];
        array.copy_from_slice(slice);
        Ok(array)
    }

    pub fn u8(&mut self, what: &str) -> Result<u8, String> {
        Ok(self.array::<1>(what)?[0])
    }

    pub fn u32(&mut self, what: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.array(what)?))
    }

    pub fn u64(&mut self, what: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array(what)?))
    }

    pub fn f64(&mut self, what: &str) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.array(what)?))
    }

    pub fn bool(&mut self, what: &str) -> Result<bool, String> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(format!("{what}: expected 0 or 1, was {other}")),
        }
    }

    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.position
    }

    /// Fails unless every byte was read.
    pub fn finish(&self) -> Result<(), String> {
        if self.remaining() == 0 {
            Ok(())
        } else {
            Err(format!(
                "{} unexpected bytes at the end of the serialized state",
                self.remaining()
            ))
        }
    }
}

/// A little-endian writer matching [`Reader`], for models' own state bytes.
#[derive(Debug, Default, Clone)]
pub struct Writer {
    pub bytes: Vec<u8>,
}

impl Writer {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn u8(&mut self, value: u8) -> &mut Self {
        self.bytes.push(value);
        self
    }
    pub fn u32(&mut self, value: u32) -> &mut Self {
        self.bytes.extend_from_slice(&value.to_le_bytes());
        self
    }
    pub fn u64(&mut self, value: u64) -> &mut Self {
        self.bytes.extend_from_slice(&value.to_le_bytes());
        self
    }
    pub fn f64(&mut self, value: f64) -> &mut Self {
        self.bytes.extend_from_slice(&value.to_le_bytes());
        self
    }
    pub fn bool(&mut self, value: bool) -> &mut Self {
        self.bytes.push(u8::from(value));
        self
    }
    pub fn bytes(&mut self, value: &[u8]) -> &mut Self {
        self.u64(value.len() as u64);
        self.bytes.extend_from_slice(value);
        self
    }
    pub fn finish(self) -> Vec<u8> {
        self.bytes
    }
}

pub fn deserialize<M: Model>(bytes: &[u8]) -> Result<SavedState, String> {
    let mut reader = Reader::new(bytes);
    let magic = reader.take(MAGIC.len(), "the header")?;
    if magic != MAGIC {
        return Err("not a serialized state of this FMI layer (bad header)".to_owned());
    }
    let version = reader.u32("the format version")?;
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialized state format version: expected {FORMAT_VERSION}, was {version}"
        ));
    }
    let guid_len = reader.u32("the GUID length")? as usize;
    let guid = reader.take(guid_len, "the GUID")?;
    if guid != M::GUID.as_bytes() {
        return Err(format!(
            "serialized state belongs to another FMU: expected GUID \"{}\", was \"{}\"",
            M::GUID,
            String::from_utf8_lossy(guid)
        ));
    }
    let state_byte = reader.u8("the FMI state")?;
    let fmi_state = FmiState::from_byte(state_byte)
        .ok_or_else(|| format!("serialized FMI state {state_byte} is not a state"))?;
    let time = reader.f64("the time")?;
    let start_time = reader.f64("the start time")?;
    let model_len = reader.u64("the model state length")?;
    let model_len = usize::try_from(model_len)
        .map_err(|_| format!("model state length {model_len} does not fit in memory"))?;
    let model = reader.take(model_len, "the model state")?.to_vec();
    reader.finish()?;
    Ok(SavedState {
        fmi_state,
        time,
        start_time,
        model,
    })
}
