#![no_main]
//! `cargo +nightly fuzz run png16`: see `rover_planner::fuzzing::png16`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rover_planner::fuzzing::png16(data));
