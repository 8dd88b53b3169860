#![no_main]
//! `cargo +nightly fuzz run json`: see `rover_planner::fuzzing::json`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rover_planner::fuzzing::json(data));
