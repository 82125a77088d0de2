//! `snn4hrl presets`.

use anyhow::Result;

/// Prints every preset: name, description, source.
pub fn run() -> Result<()> {
    let all = snn4hrl::presets::all();
    let width = all.iter().map(|p| p.name.len()).max().unwrap_or(0);
    for p in all {
        println!("{:width$}  {}  [{}]", p.name, p.description, p.source);
    }
    Ok(())
}
