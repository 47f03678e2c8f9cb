//! The co-simulation master of `crankcheck cosim`.
//!
//! - [`ssp`]: SSP 1.0 system descriptions (`.ssd`, `.ssp`);
//! - [`input`]: CSV input files that drive component inputs;
//! - [`master`]: initialization, Jacobi / Gauss–Seidel stepping, CSV recording (its module
//!   documentation states the exact timing, ordering and output conventions);
//! - [`cli`]: the `cosim` subcommand's work, from parsed arguments to a finished run (the
//!   command line itself — parsing, progress bar, signals — lives in the `crankcheck` binary).
//!
//! The FMUs themselves are loaded by `crankcheck_fmi2_import`.

pub mod cli;
pub mod input;
pub mod master;
pub mod num;
pub mod out_file;
mod record;
pub mod ssp;
