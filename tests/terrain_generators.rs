//! Generators through their JSON descriptions: the sizes the contract promises, the
//! fractal other benchmarks use, determinism, and composition.

use rover_planner::terrain::generate::GENERATORS;
use rover_planner::terrain::layers::Limits;
use rover_planner::terrain::{GeneratorSpec, Grid, Layers, content_id};
use serde_json::{Value, json};

fn generate(v: Value) -> Grid {
    let text = v.to_string();
    GeneratorSpec::from_value(v)
        .unwrap_or_else(|e| panic!("{text}: {e}"))
        .generate(1 << 24)
        .unwrap_or_else(|e| panic!("{text}: {e}"))
}

#[test]
fn every_generator_defaults_to_100_by_100_cells_over_50_m() {
    for name in GENERATORS {
        let g = generate(json!({"generator": name}));
        assert_eq!((g.rows(), g.cols()), (100, 100), "{name}");
        assert!((g.cell_size() * 99.0 - 50.0).abs() < 1e-12, "{name}");
        assert_eq!(g.origin(), [0.0, 0.0]);
        assert_eq!(g.missing_count(), 0, "{name}");
    }
    // `{"generator": "plane"}` is flat ground of that size.
    assert!(
        generate(json!({"generator": "plane"}))
            .heights()
            .iter()
            .all(|&z| z == 0.0)
    );
}

#[test]
fn the_benchmark_fractal_is_mostly_traversable_mars_like_ground() {
    // As other engineers' benchmarks ask for it: 2048^2 half-metre cells.
    let g = generate(
        json!({"generator": "fractal", "rows": 2048, "cols": 2048, "cell_size": 0.5, "seed": 11}),
    );
    assert_eq!((g.rows(), g.cols(), g.cell_size()), (2048, 2048, 0.5));
    let layers = Layers::compute(&g);
    let t = layers.traversability(&g, &Limits::default());
    assert!(
        (0.70..=0.95).contains(&t.share),
        "traversable at 30 degrees: {}",
        t.share
    );
    // Not white noise: relief grows with distance (fBm), tens of metres over the
    // kilometre, while neighbouring cells differ by centimetres to decimetres.
    let (lo, hi) = g
        .heights()
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &z| (a.min(z), b.max(z)));
    assert!(hi - lo > 10.0, "relief {}", hi - lo);
    let mean_step = layers.step_m(&g).iter().map(|&s| f64::from(s)).sum::<f64>() / g.len() as f64;
    assert!(
        (0.05..0.5).contains(&mean_step),
        "mean neighbour step {mean_step}"
    );
}

#[test]
fn the_same_description_gives_the_same_ground_and_the_seed_changes_it() {
    let spec = json!({
        "generator": "fractal", "rows": 120, "cols": 90, "cell_size": 0.5, "seed": 4,
        "add": [{"generator": "craters", "seed": 2}, {"generator": "rocks", "seed": 3},
                {"generator": "sine", "amplitude_m": 0.1}],
        "obstacles": [{"polygon": [[5, 5], [15, 5], [10, 12]]}]
    });
    let a = generate(spec.clone());
    assert_eq!(content_id(&a), content_id(&generate(spec.clone())));
    for (key, layer) in [("seed", None), ("seed", Some(0)), ("seed", Some(1))] {
        let mut other = spec.clone();
        match layer {
            None => other[key] = json!(5),
            Some(i) => other["add"][i][key] = json!(99),
        }
        assert_ne!(
            content_id(&a),
            content_id(&generate(other)),
            "{key} of {layer:?}"
        );
    }
}

#[test]
fn layers_add_up_and_obstacles_come_last() {
    let base = generate(json!({"generator": "fractal", "rows": 50, "cols": 50, "seed": 1}));
    let craters =
        generate(json!({"generator": "craters", "rows": 50, "cols": 50, "seed": 1, "count": 3}));
    let both = generate(json!({
        "generator": "fractal", "rows": 50, "cols": 50, "seed": 1,
        "add": [{"generator": "craters", "seed": 1, "count": 3}],
        "obstacles": [{"circle": {"x": 25, "y": 25, "r": 3}}]
    }));
    let mut holes = 0;
    for i in 0..both.len() {
        let (r, c) = both.cell_of(i);
        let (x, y) = both.xy(r, c);
        if (x - 25.0).powi(2) + (y - 25.0).powi(2) <= 9.0 {
            assert!(both.heights()[i].is_nan());
            holes += 1;
        } else {
            assert!((both.heights()[i] - (base.heights()[i] + craters.heights()[i])).abs() < 1e-12);
        }
    }
    assert!(holes > 0);
}
