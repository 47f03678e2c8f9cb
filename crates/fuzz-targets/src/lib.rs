//! The bodies of the fuzz targets in `fuzz/`: one `pub fn <target>(data: &[u8])` per reader of
//! untrusted input. Each feeds the bytes to the product's own reader and returns normally for
//! every input, accepted or refused; a panic, a hang or an unbounded allocation is the bug a
//! fuzzer reports. Where a cheap property holds for every accepted input (a loss map written
//! back parses to the same map), the function asserts it.
//!
//! The same functions run on stable under `cargo test` over every committed file of
//! `fuzz/corpus/<target>/` and `fuzz/regressions/<target>/` (`tests/corpus.rs`), so the corpus
//! and every crash found stay checked without a nightly toolchain.
//!
//! Fixtures shared by all inputs of one process (the demo vehicle, a folder of small tables)
//! are built once and never changed afterwards, so each input sees the same starting point.

mod fixtures;
mod log;
mod state;
mod tables;
mod xml;

pub use log::{log_csv, vehicle_toml};
pub use state::{dvm_seed_state, fmu_state, restore_and_step};
pub use tables::{converter_curve, loss_map, residual_curve};
pub use xml::{SSD_BINDING_P_SSV, model_description, ssd, ssv};

/// A fuzz target's name and body, for running a corpus folder through each.
pub type Target = (&'static str, fn(&[u8]));

/// Every target, by the name of its folder under `fuzz/corpus/` and `fuzz/regressions/`.
pub const TARGETS: [Target; 9] = [
    ("log_csv", log_csv),
    ("loss_map", loss_map),
    ("converter_curve", converter_curve),
    ("residual_curve", residual_curve),
    ("vehicle_toml", vehicle_toml),
    ("model_description", model_description),
    ("ssd", ssd),
    ("ssv", ssv),
    ("fmu_state", fmu_state),
];
