//! crankcheck: verifies an engine's *modeled* crankshaft torque from two wheel torque sensors.
//!
//! The library walks the measured wheel torque backwards through the driveline (the torque
//! Design Verification Method, DVM) to a processed crankshaft torque and compares it with the
//! ECM's signal. See `ARCHITECTURE.md` for the code map.
//!
//! Invariant: this library knows nothing about FMI, files or the command line. It parses text
//! handed to it (tables) but never opens a file, and it contains no `unsafe`. It has no features
//! and no command-line dependency; the command line is the crate `crankcheck-cli`.
#![forbid(unsafe_code)]

pub mod calibrate;
pub mod chain;
pub mod compare;
pub mod params;
pub mod signal;
pub mod stages;
pub mod table;
