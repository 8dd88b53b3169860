//! The shared context of one sampling run (field, parameters, seeded stream,
//! budget) and what a planner's loop hands back.

use super::setup::SamplingParams;
use super::stats::{CostSample, SamplingStop, TreeOut};
use super::tree::Tree;
use super::validity::{Field, Rejections};
use crate::plan::search::{Budget, StopReason};
use rand::RngCore;
use rand_chacha::ChaCha8Rng;
use std::time::Instant;

/// The shared context of one run.
pub struct Run<'a> {
    pub field: Field<'a>,
    pub params: &'a SamplingParams,
    pub start: [f64; 2],
    pub goal: [f64; 2],
    pub rng: ChaCha8Rng,
    pub budget: &'a Budget,
    pub t0: Instant,
    pub max_iterations: u64,
}

/// How often (iterations) the budget is polled and progress published.
const POLL_EVERY: u64 = 256;

impl Run<'_> {
    /// A uniform number in [0, 1) from the top 53 bits: defined here, not by `rand`'s
    /// float conversion, so the stream is this crate's to keep stable.
    pub fn unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform point of the grid's extent.
    pub fn uniform_point(&mut self) -> [f64; 2] {
        let b = self.field.bounds();
        let (u, v) = (self.unit(), self.unit());
        [b[0] + u * (b[1] - b[0]), b[2] + v * (b[3] - b[2])]
    }

    /// Polls cancellation and the deadline; publishes progress.
    pub fn poll(&self, iteration: u64) -> Result<(), StopReason> {
        if !iteration.is_multiple_of(POLL_EVERY) {
            return Ok(());
        }
        self.budget.progress.set(iteration);
        self.budget.interruption().map_or(Ok(()), Err)
    }

    /// The tree for the result, when the request asked for it (`return_tree`).
    pub fn tree_out<const K: usize>(&self, tree: &Tree<K>) -> Option<TreeOut> {
        self.params
            .return_tree
            .then(|| tree.export(|q| self.field.height(q).unwrap_or(f64::NAN)))
    }

    pub fn elapsed_ms(&self) -> f64 {
        self.t0.elapsed().as_secs_f64() * 1e3
    }
}

/// One edge of a found path as a polyline, with its exact end directions (an arc's
/// tangents differ from its first and last chords).
#[derive(Debug, Clone, PartialEq)]
pub struct Piece {
    pub pts: Vec<[f64; 2]>,
    pub start_dir: [f64; 2],
    pub end_dir: [f64; 2],
}

impl Piece {
    pub fn straight(a: [f64; 2], b: [f64; 2]) -> Self {
        let d = sub(b, a);
        Self {
            pts: vec![a, b],
            start_dir: d,
            end_dir: d,
        }
    }

    pub fn is_straight(&self) -> bool {
        self.pts.len() == 2
    }
}

/// What a planner's loop hands back: the tree's path, start to goal.
pub struct Found {
    /// Where the edges meet: `pieces[i]` runs from `vertices[i]` to `vertices[i + 1]`.
    pub vertices: Vec<[f64; 2]>,
    pub pieces: Vec<Piece>,
}

/// The outcome of a planner's loop.
pub struct LoopResult {
    pub found: Option<Found>,
    pub iterations: u64,
    pub stop: Result<SamplingStop, StopReason>,
    /// The tree itself, only when asked for (`return_tree`).
    pub tree: Option<TreeOut>,
    pub rejections: Rejections,
    /// Nodes in the tree.
    pub tree_size: u64,
    pub first_solution: Option<(u64, f64)>,
    pub history: Vec<CostSample>,
    pub guide: Option<Vec<[f64; 2]>>,
}

/// Euclidean distance in the plane.
#[inline]
pub fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt()
}

#[inline]
pub fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
