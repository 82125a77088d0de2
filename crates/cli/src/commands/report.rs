//! `snn4hrl report DIR [--out report.html]`: one self-contained HTML page for the runs under DIR
//! ([`snn4hrl::report`]).

use std::path::PathBuf;

use anyhow::Result;

/// Arguments of `snn4hrl report`.
#[derive(clap::Args)]
pub struct Args {
    /// Directory holding runs (searched recursively) and figures.
    pub dir: PathBuf,
    /// Output HTML file (default: DIR/report.html).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `snn4hrl report`.
pub fn run(args: Args) -> Result<()> {
    let out = args.out.clone().unwrap_or_else(|| args.dir.join("report.html"));
    let (variants, figures) = snn4hrl::report::of_dir(&args.dir, &out)?;
    println!("report: {} ({variants} variants, {figures} figures)", out.display());
    Ok(())
}
