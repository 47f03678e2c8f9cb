//! The co-simulation master: SSP system descriptions, stepping, CSV recording.

pub mod cli;
