#![no_main]
//! `cargo +nightly fuzz run asc`: see `rover_planner::fuzzing::asc`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rover_planner::fuzzing::asc(data));
