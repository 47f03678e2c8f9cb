//! FMU states: what `fmi2GetFMUstate` keeps and the byte format of `fmi2SerializeFMUstate`.
//!
//! Format (little endian): magic `CCFMI2ST`, format version `u32` (2), GUID length `u32` and
//! GUID bytes, FMI state `u8`, time `f64`, start time `f64`, model state length `u64` and
//! the model's [`crate::Model::state`] bytes, then a checksum `u64`: FNV-1a 64 of every byte
//! before it. Deserializing ([`decode`]) checks the header, the version and the checksum
//! before it reads anything else, so a corrupted buffer is refused (naming the expected and
//! the actual checksum) and never applied; then every field, the total length, and that the
//! state belongs to this FMU (GUID). FNV-1a detects every change confined to one byte: each
//! step `h = (h ^ byte) · prime` is a bijection of `h` (the prime is odd).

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
/// Version 2: version 1 plus the trailing checksum.
const FORMAT_VERSION: u32 = 2;
/// Length of the trailing checksum.
const CHECKSUM_LEN: usize = 8;
/// The shortest buffer that can hold a header and a checksum.
const MIN_LEN: usize = MAGIC.len() + 4 + CHECKSUM_LEN;

/// FNV-1a 64 of `bytes` (offset basis 0xcbf29ce484222325, prime 0x100000001b3).
pub fn fnv1a_64(bytes: &[u8]) -> u64 {
    const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes.iter().fold(OFFSET_BASIS, |hash, byte| {
        (hash ^ u64::from(*byte)).wrapping_mul(PRIME)
    })
}

/// The length of [`encode`]'s bytes for the FMU with `guid`.
pub fn encoded_len(guid: &str, state: &SavedState) -> usize {
    MAGIC.len() + 4 + 4 + guid.len() + 1 + 8 + 8 + 8 + state.model.len() + CHECKSUM_LEN
}

/// The serialized bytes of `state` of the FMU with `guid`.
pub fn encode(guid: &str, state: &SavedState) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(encoded_len(guid, state));
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    bytes.extend_from_slice(guid.as_bytes());
    bytes.push(state.fmi_state.to_byte());
    bytes.extend_from_slice(&state.time.to_le_bytes());
    bytes.extend_from_slice(&state.start_time.to_le_bytes());
    bytes.extend_from_slice(&(state.model.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&state.model);
    let checksum = fnv1a_64(&bytes);
    bytes.extend_from_slice(&checksum.to_le_bytes());
    bytes
}

/// [`encoded_len`] for a model type.
pub fn serialized_len<M: Model>(state: &SavedState) -> usize {
    encoded_len(M::GUID, state)
}

/// [`encode`] for a model type.
pub fn serialize<M: Model>(state: &SavedState) -> Vec<u8> {
    encode(M::GUID, state)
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

/// [`decode`] for a model type: what `fmi2DeSerializeFMUstate` calls.
pub fn deserialize<M: Model>(bytes: &[u8]) -> Result<SavedState, String> {
    decode(M::GUID, bytes)
}

/// Checks the header, the format version and the checksum of serialized bytes, and returns
/// the bytes the checksum covers.
fn checked_payload(bytes: &[u8]) -> Result<&[u8], String> {
    if bytes.len() < MIN_LEN {
        return Err(format!(
            "serialized state of {} bytes is too short: at least {MIN_LEN} bytes expected",
            bytes.len()
        ));
    }
    if &bytes[..MAGIC.len()] != MAGIC {
        return Err("not a serialized state of this FMI layer (bad header)".to_owned());
    }
    let mut version = [0u8; 4];
    version.copy_from_slice(&bytes[MAGIC.len()..MAGIC.len() + 4]);
    let version = u32::from_le_bytes(version);
    if version != FORMAT_VERSION {
        return Err(format!(
            "serialized state format version: expected {FORMAT_VERSION}, was {version}"
        ));
    }
    let (covered, stored) = bytes.split_at(bytes.len() - CHECKSUM_LEN);
    let mut stored_bytes = [0u8; CHECKSUM_LEN];
    stored_bytes.copy_from_slice(stored);
    let stored = u64::from_le_bytes(stored_bytes);
    let computed = fnv1a_64(covered);
    if stored != computed {
        return Err(format!(
            "serialized state is corrupted: expected checksum 0x{computed:016x} (FNV-1a 64 of \
             its first {} bytes), the buffer holds 0x{stored:016x}",
            covered.len()
        ));
    }
    Ok(covered)
}

/// Reads serialized bytes of the FMU with `guid` (any bytes: a corrupted, truncated or
/// foreign buffer is an error naming what is wrong, never a panic).
pub fn decode(guid: &str, bytes: &[u8]) -> Result<SavedState, String> {
    let payload = checked_payload(bytes)?;
    let mut reader = Reader::new(payload);
    reader.take(MAGIC.len() + 4, "the header")?;
    let guid_len = reader.u32("the GUID length")? as usize;
    let found = reader.take(guid_len, "the GUID")?;
    if found != guid.as_bytes() {
        return Err(format!(
            "serialized state belongs to another FMU: expected GUID \"{guid}\", was \"{}\"",
            String::from_utf8_lossy(found)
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

#[cfg(test)]
mod tests {
    use super::*;

    const GUID: &str = "{6f1c2d3e-serialize-test}";

    /// A state as the layer keeps it after some steps: a model part written by [`Writer`].
    fn state() -> SavedState {
        let mut model = Writer::new();
        model
            .f64(1.5)
            .u32(7)
            .bool(true)
            .bytes(b"table.csv")
            .f64(-0.25);
        SavedState {
            fmi_state: FmiState::StepComplete,
            time: 0.3,
            start_time: 0.1,
            model: model.finish(),
        }
    }

    #[test]
    fn fnv1a_64_matches_the_published_test_vectors() {
        // FNV reference vectors (Fowler, Noll, Vo: "FNV-1a", 64-bit).
        assert_eq!(fnv1a_64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a_64(b"a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a_64(b"foobar"), 0x8594_4171_f739_67e8);
    }

    #[test]
    fn a_state_round_trips_and_its_length_is_announced() {
        let state = state();
        let bytes = encode(GUID, &state);
        assert_eq!(bytes.len(), encoded_len(GUID, &state));
        assert_eq!(decode(GUID, &bytes), Ok(state));
    }

    #[test]
    fn every_flipped_byte_and_bit_is_refused() {
        let bytes = encode(GUID, &state());
        for position in 0..bytes.len() {
            for mask in [0xff, 0x01, 0x80, 0x55] {
                let mut corrupted = bytes.clone();
                corrupted[position] ^= mask;
                let error = decode(GUID, &corrupted).expect_err("a corrupted state was accepted");
                let expected = if position < MAGIC.len() {
                    "bad header"
                } else if position < MAGIC.len() + 4 {
                    "format version"
                } else {
                    "serialized state is corrupted: expected checksum 0x"
                };
                assert!(
                    error.contains(expected),
                    "byte {position} ^ {mask:#04x}: {error}"
                );
            }
        }
    }

    #[test]
    fn the_checksum_message_names_expected_and_actual_values() {
        let mut bytes = encode(GUID, &state());
        let covered = bytes.len() - CHECKSUM_LEN;
        bytes[covered - 1] ^= 1;
        let computed = fnv1a_64(&bytes[..covered]);
        let stored = u64::from_le_bytes(bytes[covered..].try_into().unwrap());
        assert_eq!(
            decode(GUID, &bytes),
            Err(format!(
                "serialized state is corrupted: expected checksum 0x{computed:016x} (FNV-1a 64 \
                 of its first {covered} bytes), the buffer holds 0x{stored:016x}"
            ))
        );
    }

    #[test]
    fn truncated_extended_and_foreign_states_are_refused() {
        let bytes = encode(GUID, &state());
        for len in 0..bytes.len() {
            assert!(decode(GUID, &bytes[..len]).is_err(), "first {len} bytes");
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(decode(GUID, &longer).is_err());
        let foreign = encode("{another-fmu}", &state());
        let error = decode(GUID, &foreign).unwrap_err();
        assert_eq!(
            error,
            format!(
                "serialized state belongs to another FMU: expected GUID \"{GUID}\", was \"{{another-fmu}}\""
            )
        );
    }

    #[test]
    fn a_consistent_checksum_does_not_hide_a_bad_field() {
        // A buffer whose checksum fits its bytes is still read field by field.
        let mut state = state();
        state.fmi_state = FmiState::Error;
        let mut bytes = encode(GUID, &state);
        let state_at = MAGIC.len() + 4 + 4 + GUID.len();
        bytes[state_at] = 8;
        let covered = bytes.len() - CHECKSUM_LEN;
        let checksum = fnv1a_64(&bytes[..covered]);
        bytes[covered..].copy_from_slice(&checksum.to_le_bytes());
        assert_eq!(
            decode(GUID, &bytes),
            Err("serialized FMI state 8 is not a state".to_owned())
        );
    }
}
