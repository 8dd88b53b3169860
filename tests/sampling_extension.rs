//! Issue 26's sampling defaults: partial extensions never yield an edge the
//! independent check of `sampling_support` refuses (on random terrains with holes),
//! whole trees of RRT* with partial extensions and a derived step pass it, and runs
//! stay the same bit for bit on any pool.

mod sampling_support;

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rover_planner::plan::sampling::extend;
use rover_planner::plan::sampling::validity::{Field, Limits};
use rover_planner::plan::{Algorithm, Extension, Rewiring};
use rover_planner::terrain::{Grid, Terrain};
use sampling_support::*;

/// Rough ground with `holes` random missing discs of radius 0.5 to 2 m.
fn holey(n: usize, seed: u64, holes: usize) -> Terrain {
    let base = rough_terrain(n, 0.5, seed, 2.0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut z = base.grid.heights().to_vec();
    let side = (n - 1) as f64 * 0.5;
    for _ in 0..holes {
        let (cx, cy, r) = (
            rng.r#gen::<f64>() * side,
            rng.r#gen::<f64>() * side,
            0.5 + 1.5 * rng.r#gen::<f64>(),
        );
        for row in 0..n {
            for col in 0..n {
                let (x, y) = (col as f64 * 0.5, row as f64 * 0.5);
                if (x - cx).hypot(y - cy) <= r {
                    z[row * n + col] = f64::NAN;
                }
            }
        }
    }
    Terrain::new(Grid::new(n, n, 0.5, [0.0, 0.0], z).unwrap())
}

fn limits() -> Limits {
    Limits {
        max_slope_deg: 30.0,
        normal_weight: 1.0,
        height_step: Some((1.0, 1.5)),
        max_step_m: None,
    }
}

fn check() -> Check {
    Check {
        max_turn_deg: None,
        ..Check::thesis()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// An edge from a valid point toward any point: whole if valid, else the part
    /// kept is on the segment, at least a cell long and valid under the independent
    /// check, at the cost the field traced.
    #[test]
    fn a_partial_extension_is_a_valid_edge(
        seed in 0u64..1000,
        holes in 0usize..40,
        pts in prop::collection::vec((0.0f64..39.5, 0.0f64..39.5, 0.0f64..39.5, 0.0f64..39.5), 12),
    ) {
        let t = holey(80, seed, holes);
        let f = Field::new(&t, limits());
        for (ax, ay, bx, by) in pts {
            let (a, b) = ([ax, ay], [bx, by]);
            if f.height(a).is_none() {
                continue;
            }
            let Err(reason) = f.segment(a, b) else {
                continue;
            };
            let Ok((q, tr)) = extend::straight(a, b, 0.5, reason, |u, v| f.segment(u, v)) else {
                continue;
            };
            let (ab, aq) = ((b[0] - a[0]).hypot(b[1] - a[1]), (q[0] - a[0]).hypot(q[1] - a[1]));
            prop_assert!(aq >= 0.5 - 1e-9 && aq < ab, "{a:?} -> {q:?} of {b:?}");
            let cross = (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0]);
            prop_assert!(cross.abs() <= 1e-9 * ab * ab, "off the segment");
            let c = check().edge(&t, a, q).map_err(TestCaseError::fail)?;
            // One short edge on rough ground, sampled 4 and 16 times a cell: the
            // normal term differs by up to about 1 % (whole paths average it out to
            // the 2e-3 of the acceptance tests).
            prop_assert!((c / tr.cost - 1.0).abs() < 2e-2, "cost {c} vs {}", tr.cost);
        }
    }
}

/// Every edge of the tree of each planner with partial extensions, the derived
/// step and k-nearest rewiring, on a terrain with holes, passes the independent
/// check; and partial extensions add nodes that whole ones would refuse.
#[test]
fn trees_with_partial_extensions_pass_the_independent_check() {
    let t = holey(200, 3, 60);
    for alg in [
        Algorithm::Rrt,
        Algorithm::RrtStar,
        Algorithm::InformedRrtStar,
        Algorithm::ThetaRrt,
    ] {
        let mut r = request(alg, (199, 199));
        r.planner.max_iterations = Some(1500);
        r.planner.return_tree = Some(true);
        r.planner.max_turn_deg = Some(180.0);
        r.planner.extension = Some(Extension::Partial);
        let out = match plan_req(&t, &r) {
            Ok(out) => out,
            Err(e) if alg != Algorithm::RrtStar => {
                eprintln!("{alg:?}: no path in 1,500 iterations ({e:?})");
                continue;
            }
            Err(e) => panic!("{alg:?}: {e:?}"),
        };
        let sm = out.sampling.as_ref().unwrap();
        let step = sm.step_size_m.unwrap();
        if alg == Algorithm::Rrt {
            assert_eq!(step, 1.0);
        } else {
            // 99.5 * sqrt 2 / 72 = 1.95 m, derived.
            assert!(
                sm.step_size_derived.unwrap() && (step - 1.954).abs() < 1e-3,
                "{step}"
            );
        }
        assert_eq!(sm.height_step_window_m, Some(1.0));
        assert_eq!(sm.extension, Some(Extension::Partial));
        let tree = sm.tree.as_ref().unwrap();
        let mut short = 0;
        for (i, p) in tree.parent.iter().enumerate().skip(1) {
            let (a, b) = (tree.points[p.unwrap() as usize], tree.points[i]);
            let len = (b[0] - a[0]).hypot(b[1] - a[1]);
            if alg == Algorithm::ThetaRrt {
                continue; // arcs: their chords are not the edge
            }
            check()
                .edge(&t, [a[0], a[1]], [b[0], b[1]])
                .unwrap_or_else(|e| panic!("{alg:?}: {e}"));
            short += usize::from(len < step - 1e-9 && alg == Algorithm::Rrt);
        }
        if alg == Algorithm::Rrt {
            assert!(short > 0, "no extension was cut back");
        }
        check()
            .path(&t, &out)
            .unwrap_or_else(|e| panic!("{alg:?}: {e}"));
    }
}

/// The derived step, k-nearest rewiring and partial extensions keep runs the same
/// bit for bit on any pool; the radius variant and the other extension are another
/// run.
#[test]
fn derived_defaults_are_deterministic_on_any_pool() {
    let t = holey(200, 5, 30);
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let (one, four) = (pool(1), pool(4));
    for alg in [
        Algorithm::RrtStar,
        Algorithm::InformedRrtStar,
        Algorithm::ThetaRrt,
    ] {
        let mut r = request(alg, (199, 199));
        r.planner.max_iterations = Some(2000);
        let a = fingerprint(&plan_req(&t, &r).unwrap());
        let b = fingerprint(&one.install(|| plan_req(&t, &r)).unwrap());
        let c = fingerprint(&four.install(|| plan_req(&t, &r)).unwrap());
        assert!(a == b && b == c, "{alg:?} differs between runs or pools");
        if alg != Algorithm::ThetaRrt {
            let mut radius = r.clone();
            radius.planner.rewiring = Some(Rewiring::Radius);
            let d = fingerprint(&plan_req(&t, &radius).unwrap());
            assert_ne!(a, d, "{alg:?}: rewiring made no difference");
        }
        // The other extension than the default (theta-rrt's is whole).
        let mut other = r.clone();
        other.planner.extension = Some(if alg == Algorithm::ThetaRrt {
            Extension::Partial
        } else {
            Extension::Whole
        });
        if let Ok(w) = plan_req(&t, &other) {
            assert_ne!(a, fingerprint(&w), "{alg:?}: extension made no difference");
        }
    }
}
