//! One Hybrid-A* plan, step by step: the SE(2) search ([`super::search`]), the replay
//! of its motions into samples ([`super::replay`]), and those samples as the
//! result's poses ([`super::poses`]).

use super::heuristic;
use super::poses::Poses;
use super::replay::Replay;
use super::search::Search;
use super::setup::HybridSetup;
use crate::plan::error::PlanError;
use crate::plan::output::PlanOutput;
use crate::plan::search::Budget;
use crate::terrain::Terrain;
use std::time::Instant;

/// Plans a prepared SE(2) problem and builds the result body.
pub fn solve(
    terrain: &Terrain,
    hp: &HybridSetup,
    waypoints: usize,
    budget: &Budget,
) -> Result<PlanOutput, PlanError> {
    let t0 = Instant::now();
    let found = Search::new(terrain, hp, budget)?.run(budget)?;
    let replay = Replay::of(&found);
    let poses = Poses::new(terrain, &found.space, &replay.samples);
    let draft = poses.into_draft(terrain, found, &replay);
    Ok(draft.assemble(terrain, waypoints, t0))
}

/// Empties the cache of 2-D heuristics (for benchmarks of cold plans).
pub fn clear_heuristic_cache() {
    heuristic::clear();
}
