//! `cargo xtask demo`: the project's main job (see README).

use anyhow::Result;

pub fn run() -> Result<()> {
    anyhow::bail!("the demo is not built yet")
}
