//! Fuzz target: every algorithm with arbitrary states on fixed models (see the harness).
#![no_main]

#[path = "../../crates/treedyn/tests/fuzz_harness/algorithms.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|bytes: &[u8]| harness::run(bytes));
