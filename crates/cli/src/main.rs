//! `snn4hrl`: Stochastic Neural Networks for Hierarchical RL on MuJoCo robots.
//!
//! Exit codes: 0 success, 1 failure of the program, 2 bad input (unknown preset, malformed
//! config, out-of-range value, unusable run directory or checkpoint, a run directory in use),
//! 130 / 143 a run stopped by SIGINT / SIGTERM at a safe point (it says how to continue).

fn main() {
    snn4hrl_cli::main();
}
