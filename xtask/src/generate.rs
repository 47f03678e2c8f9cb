//! `cargo xtask gen …`: regenerates committed data files from their formulas.

use anyhow::Result;
use clap::Subcommand;

#[derive(Subcommand)]
pub enum What {}

pub fn run(what: What) -> Result<()> {
    match what {}
}
