//! Fuzz target: arbitrary bytes through the STL, OBJ and MSH readers and the mesh mass
//! properties (see the harness).
#![no_main]

#[path = "../../crates/treedyn/tests/fuzz_harness/mesh.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|bytes: &[u8]| harness::run(bytes));
