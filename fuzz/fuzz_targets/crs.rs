#![no_main]
//! `cargo +nightly fuzz run crs`: see `rover_planner::fuzzing::crs`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rover_planner::fuzzing::crs(data));
