//! `snn4hrl presets`.

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::config::RunParams;

#[derive(clap::Args)]
pub struct Args {
    /// Print instead the arguments that configure this run (`--preset P --seed S --set k=v …`:
    /// each value its `params.json` holds apart from the preset's; a hierarchy's also `--skills`)
    #[arg(long, value_name = "RUN")]
    of: Option<PathBuf>,
}

/// Prints every preset (name, description, source), or the arguments of one run.
pub fn run(args: Args) -> Result<()> {
    if let Some(dir) = args.of {
        let params = RunParams::load(&dir)?;
        let mut arguments = snn4hrl::presets::arguments_of(&params)?;
        if let Some(skills) = &params.skills {
            // Recorded relative to the run's directory.
            let at = dir.join(skills);
            let at = std::fs::canonicalize(&at).unwrap_or(at);
            arguments.extend(["--skills".into(), at.display().to_string()]);
        }
        println!("{}", arguments.join(" "));
        return Ok(());
    }
    let all = snn4hrl::presets::all();
    let width = all.iter().map(|p| p.name.len()).max().unwrap_or(0);
    for p in all {
        println!("{:width$}  {}  [{}]", p.name, p.description, p.source);
    }
    Ok(())
}
