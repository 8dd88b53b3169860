//! The replay step of one Hybrid-A* plan: the found states' stored poses and motion
//! ids driven again, with the same sampler the search checked, into a dense list of
//! samples (at most `MAX_POSE_SPACING_M` or half a cell apart).

use super::curve::wrap_pi;
use super::primitives::{Kind, Motion};
use super::search::Found;
use super::space::{END_CURVE, END_TURN};

/// One sample of the rebuilt path, before the terrain is read at it.
pub struct Sample {
    pub pose: [f64; 3],
    pub kappa: f64,
    pub kind: Kind,
}

/// The found path as samples, with what driving it again measured.
pub struct Replay {
    /// Start first; the start carries the first motion's kind.
    pub samples: Vec<Sample>,
    /// The plain `reference-v1` cost of the motions (`path.cost`).
    pub plain_cost: f64,
    /// Whether the last step is an analytic curve.
    pub ends_with_curve: bool,
}

impl Replay {
    /// Rebuilds the path from the stored poses and motion ids.
    pub fn of(found: &Found) -> Self {
        let space = &found.space;
        let nodes = &found.report.path_payloads();
        let mut samples = vec![Sample {
            pose: found.hp.start,
            kappa: 0.0,
            kind: Kind::Forward,
        }];
        let mut plain_cost = 0.0;
        let mut ends_with_curve = false;
        for (i, node) in nodes.iter().enumerate().skip(1) {
            let from = nodes[i - 1].pose;
            let Some(here) = space.ground.probe(from[0], from[1]) else {
                break;
            };
            let mut sink = |p: [f64; 3], m: &Motion| {
                samples.push(Sample {
                    pose: p,
                    kappa: m.kappa,
                    kind: m.kind,
                })
            };
            // The search drove each of these from the same stored pose, so redoing it
            // succeeds by construction.
            let redone = if found.path[i] == space.terminal {
                match node.end {
                    END_TURN => {
                        let m = Motion::turn(wrap_pi(node.pose[2] - from[2]));
                        space.drive(from, here, &m, &mut sink).is_some()
                    }
                    END_CURVE => {
                        ends_with_curve = true;
                        space
                            .curve(from, node.pose)
                            .and_then(|c| {
                                space.drive_curve(from, here, &c, 0, node.pose, &mut sink)
                            })
                            .map(|(_, plain)| plain_cost += plain)
                            .is_some()
                    }
                    _ => true,
                }
            } else {
                space
                    .cfg
                    .motions
                    .get(node.motion as usize)
                    .and_then(|m| space.drive(from, here, m, &mut sink))
                    .map(|(_, c, _)| plain_cost += c)
                    .is_some()
            };
            debug_assert!(redone, "step {i} of the path could not be driven again");
        }
        if samples.len() > 1 {
            samples[0].kind = samples[1].kind;
        }
        Self {
            samples,
            plain_cost,
            ends_with_curve,
        }
    }
}
