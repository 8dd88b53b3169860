#![no_main]
//! `cargo +nightly fuzz run geotiff`: see `rover_planner::fuzzing::geotiff`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rover_planner::fuzzing::geotiff(data));
