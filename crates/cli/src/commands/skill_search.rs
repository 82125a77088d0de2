//! `snn4hrl skill-search --skills DIR [--maze maze0] [--cell-size S]`: could any sequence of these
//! skills, one every T steps within the maze's path length, reach the goal from the start?
//! ([`snn4hrl::maze_search`]: a beam search on the real maze, the sequence found replayed from
//! the start to check it, or the one that ended nearest to the goal along the free space.)

use std::path::PathBuf;

use anyhow::Result;
use snn4hrl::error::InputError;
use snn4hrl::maze_search::{MazeSearch, Request};
use snn4hrl::resources;
use snn4hrl_envs::MazeId;

/// Arguments of `snn4hrl skill-search`.
#[derive(clap::Args)]
pub struct Args {
    /// Skills: an SNN run or a Multi-policy skill set.
    #[arg(long, value_name = "DIR")]
    pub skills: PathBuf,
    /// Maze: maze0, maze1, maze2 or maze3.
    #[arg(long, default_value = "maze0")]
    pub maze: String,
    /// Cell size s (default: the paper's, Swimmer 2, Snake 7; the released code's Swimmer: 3).
    #[arg(long)]
    pub cell_size: Option<f64>,
    /// Robot steps per decision T (default: the hierarchy preset's, 500).
    #[arg(long)]
    pub switch_time: Option<usize>,
    /// Robot steps in all (default: the hierarchy preset's path length scaled with s: 5,000 · s).
    #[arg(long)]
    pub path_length: Option<usize>,
    /// States kept per decision.
    #[arg(long, default_value_t = 64)]
    pub beam: usize,
    /// Seed of the skills' action noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores). The result does not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Draw the sequence found (its replay from the start) over the maze into this PNG.
    #[arg(long, value_name = "PNG")]
    pub plot: Option<PathBuf>,
}

/// Runs `snn4hrl skill-search`.
pub fn run(args: Args) -> Result<()> {
    let threads = resources::threads(args.threads)?;
    let maze: MazeId = args.maze.parse().map_err(InputError::new)?;
    let request = Request {
        skills: args.skills.clone(),
        maze,
        cell_size: args.cell_size,
        switch_time: args.switch_time,
        path_length: args.path_length,
        beam: args.beam,
        seed: args.seed,
        threads,
    };
    let mut search = MazeSearch::new(&request)?;
    println!("{search}");
    let bar = indicatif::ProgressBar::new(search.max_decisions() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} decision {pos}/{len} | {msg} | ETA {eta}").expect("template"),
    );
    let searched = search.run(|nearest| {
        bar.inc(1);
        bar.set_message(format!("nearest {nearest:.2} from the goal"));
    });
    bar.finish_and_clear();
    println!("{searched}");
    if let Some(png) = &args.plot {
        search.draw(&searched, png)?;
        println!("path plot: {}", png.display());
    }
    Ok(())
}
