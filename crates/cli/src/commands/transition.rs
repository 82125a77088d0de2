//! `snn4hrl transition`: train a transition policy between frozen skills (beyond the paper; its
//! Appendix D's "learning a transition policy", [`snn4hrl::train::transition`]).
//!
//! Outputs as `hier`: params.json (with the skill directory), progress.csv (EnvSteps = robot
//! steps), checkpoint.json, tb/, and visitation.png: the robot's CoM in a few practice rollouts,
//! coloured by the skill each robot step serves (during a transition, the next one), with
//! rollouts.csv (per rollout: steps, skill changes, whether the robot fell, return). A
//! hierarchy takes the run's directory as its `--skills`: the same skills, with the transition
//! after every switch.

use anyhow::Result;
use snn4hrl::train::Kind;

use crate::commands::hier::{Args, over_skills};

/// Runs `snn4hrl transition`.
pub fn run(args: Args) -> Result<()> {
    over_skills(Kind::Transition, args.preset, args.skills, args.resume, &args.run, args.visit_rollouts)
}
