#![no_main]
//! `cargo +nightly fuzz run request`: see `rover_planner::fuzzing::request`.

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| rover_planner::fuzzing::request(data));
