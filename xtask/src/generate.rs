//! `cargo xtask gen …`: regenerates committed data files from their formulas.

use anyhow::Result;
use clap::Subcommand;

#[derive(Subcommand)]
pub enum What {
    /// examples/logs/thesis_3rd_gear.csv, by the quasi-static forward calculation of xtask/src/example_log.rs.
    ExampleLog,
}

pub fn run(what: What) -> Result<()> {
    match what {
        What::ExampleLog => crate::example_log::run(),
    }
}
