#![no_main]
//! `cargo +nightly fuzz run f32`: see `rover_planner::fuzzing::f32`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rover_planner::fuzzing::f32(data));
