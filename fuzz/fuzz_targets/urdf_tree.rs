//! Fuzz target: generated URDF trees with extreme numbers and omitted elements (see the harness).
#![no_main]

#[path = "../../crates/treedyn/tests/fuzz_harness/urdf.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|bytes: &[u8]| harness::run_tree(bytes));
