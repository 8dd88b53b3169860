//! The thesis scenario mix, shared by the load generator (`loadtest/main.rs`) and
//! its in-process counterpart (`examples/mix_timing.rs`), so both time the same jobs.

use serde_json::{Value, json};

/// How many distinct jobs the mix has; job `i` is `scenario(i % MIX_LEN)`.
pub const MIX_LEN: u64 = 48;

/// The thesis preset with the corner-to-corner mission and its variants (reverse
/// direction, other corners, slope limits 30-35, k 0-2).
pub fn scenario(i: u64) -> Value {
    let corners = [
        ((0, 0), (99, 99)),
        ((99, 99), (0, 0)),
        ((0, 99), (99, 0)),
        ((10, 5), (90, 95)),
    ];
    let (s, g) = corners[(i % 4) as usize];
    let slope = [30.0, 35.0, 30.0, 32.0][((i / 4) % 4) as usize];
    let k = [1.0, 0.0, 2.0][((i / 16) % 3) as usize];
    json!({
        "terrain": {"generator": "thesis"},
        "start": {"row": s.0, "col": s.1},
        "goal": {"row": g.0, "col": g.1},
        "constraints": {"max_slope_deg": slope},
        "cost": {"normal_weight": k}
    })
}
