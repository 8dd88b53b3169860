//! Hybrid-A* planning time on Nav2's published case: 384 x 384 = 147,456 cells of
//! open terrain, 0.05 m cells (as a Nav2 costmap), minimum turning radius 0.4 m,
//! 72 heading bins, Nav2's penalties (all defaults). Nav2 Smac Hybrid-A* reports
//! 2-20 ms there. Each iteration is a whole plan (`prepare` + `solve`: validation,
//! search, path, waypoint table); "cold" empties the 2-D heuristic cache first,
//! "warm" reuses it as a repeated request does.
//!
//! Two groups: wall time, and (on Linux) the thread's CPU time, which a machine
//! shared with other work inflates far less. `cargo bench --bench hybrid`

use criterion::{Criterion, criterion_group, criterion_main};
use rover_planner::plan::hybrid::clear_heuristic_cache;
use rover_planner::plan::{
    Algorithm, Budget, Constraints, Location, PlanRequest, PlannerSpec, prepare, solve,
};
use rover_planner::terrain::{Grid, Terrain};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// CPU time this thread has run (wall time where that clock is not available).
#[cfg(target_os = "linux")]
fn cpu_time() -> Duration {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    unsafe extern "C" {
        fn clock_gettime(clock: i32, tp: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec { sec: 0, nsec: 0 };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(t.sec as u64, t.nsec as u32)
}

#[cfg(not(target_os = "linux"))]
fn cpu_time() -> Duration {
    static T0: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    T0.get_or_init(Instant::now).elapsed()
}

const N: usize = 384;
const CELL: f64 = 0.05;

fn at(x: f64, y: f64) -> Option<Location> {
    Some(Location {
        x: Some(x),
        y: Some(y),
        ..Location::default()
    })
}

/// Name, start (x, y, heading deg), goal (x, y), goal heading (deg) or any.
type Query = (&'static str, [f64; 3], [f64; 2], Option<f64>);

const QUERIES: [Query; 3] = [
    // Corner to corner (26 m), arriving facing north.
    (
        "corner_to_corner",
        [0.5, 0.5, 0.0],
        [18.6, 18.6],
        Some(90.0),
    ),
    // Turn back: the goal is ahead but must be reached facing the start.
    ("turn_back", [2.0, 2.0, 0.0], [15.0, 6.0], Some(180.0)),
    // Across, any final heading.
    ("across_any_heading", [0.5, 9.5, 0.0], [18.6, 12.0], None),
];

fn request(q: &Query, algorithm: Algorithm) -> PlanRequest {
    let hybrid = algorithm == Algorithm::HybridAstar;
    PlanRequest {
        start: at(q.1[0], q.1[1]),
        goal: at(q.2[0], q.2[1]),
        planner: PlannerSpec {
            algorithm,
            start_heading_deg: hybrid.then_some(q.1[2]),
            goal_heading_deg: if hybrid { q.3 } else { None },
            ..PlannerSpec::default()
        },
        constraints: Constraints::default(),
        waypoints: 30,
        ..PlanRequest::default()
    }
}

fn run(t: &Terrain, req: &PlanRequest) -> f64 {
    let p = prepare(t, req).expect("valid request");
    let out = solve(t, &p, req.waypoints, &Budget::default()).expect("a path");
    out.path.cost
}

fn bench(c: &mut Criterion) {
    let terrains = [
        (
            "flat",
            Terrain::new(Grid::from_fn(N, N, CELL, [0.0, 0.0], |_, _| 0.0).unwrap()),
        ),
        // Gentle swells (a few degrees), so the terrain cost and tilt terms vary.
        (
            "rolling",
            Terrain::new(
                Grid::from_fn(N, N, CELL, [0.0, 0.0], |x, y| {
                    0.08 * (0.9 * x).sin() * (0.7 * y).cos() + 0.02 * x
                })
                .unwrap(),
            ),
        ),
    ];
    for (group, clock) in [("wall", false), ("cpu", true)] {
        let mut g = c.benchmark_group(format!("hybrid_astar_384x384_{group}"));
        g.sample_size(20)
            .warm_up_time(Duration::from_millis(300))
            .measurement_time(Duration::from_secs(2));
        // Times `iters` plans, cold or warm, on the chosen clock.
        let timed = |t: &Terrain, req: &PlanRequest, cold: bool, iters: u64| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if cold {
                    clear_heuristic_cache();
                }
                let (w, c0) = (Instant::now(), cpu_time());
                black_box(run(t, req));
                total += if clock { cpu_time() - c0 } else { w.elapsed() };
            }
            total
        };
        for (tname, t) in &terrains {
            for q in &QUERIES {
                let req = request(q, Algorithm::HybridAstar);
                for (mode, cold) in [("cold", true), ("warm", false)] {
                    g.bench_function(format!("{tname}/{}/{mode}", q.0), |b| {
                        b.iter_custom(|iters| timed(t, &req, cold, iters))
                    });
                }
            }
        }
        // The slow case again with a heuristic weight of 1.02 (`planner.weight`).
        let mut req = request(&QUERIES[2], Algorithm::HybridAstar);
        req.planner.weight = 1.02;
        g.bench_function("rolling/across_any_heading/warm_weight_1.02", |b| {
            b.iter_custom(|iters| timed(&terrains[1].1, &req, false, iters))
        });
        // The grid planner on the same problem, for scale (no headings, no curvature).
        let req = request(&QUERIES[0], Algorithm::Astar);
        g.bench_function("flat/corner_to_corner/grid_astar", |b| {
            b.iter_custom(|iters| timed(&terrains[0].1, &req, false, iters))
        });
        g.finish();
    }

    // One plan of each, to print what is being timed.
    for (tname, t) in &terrains {
        for q in &QUERIES {
            clear_heuristic_cache();
            let req = request(q, Algorithm::HybridAstar);
            let p = prepare(t, &req).unwrap();
            let out = solve(t, &p, 30, &Budget::default()).unwrap();
            let h = out.hybrid.unwrap();
            eprintln!(
                "{tname}/{}: {} expansions, {} states reached, {} cells settled, length {:.2} m, {:.2} ms cold",
                q.0,
                out.stats.expanded,
                h.states_reached,
                h.heuristic_cells_settled,
                out.path.length_m,
                out.stats.plan_ms
            );
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
