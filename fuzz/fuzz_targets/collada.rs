//! Fuzz target: arbitrary bytes through the COLLADA reader and the convex hull of what it reads
//! (see the harness).
#![no_main]

#[path = "../../crates/treedyn/tests/fuzz_harness/collada.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|bytes: &[u8]| harness::run(bytes));
