//! Fuzz target: any bytes through the MJCF reader (the harness is shared with the regression test
//! crates/treedyn/tests/fuzz_regressions.rs).
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "../../crates/treedyn/tests/fuzz_harness/urdf.rs"]
mod urdf;
#[path = "../../crates/treedyn/tests/fuzz_harness/mjcf.rs"]
mod mjcf;

fuzz_target!(|data: &[u8]| mjcf::run(data));
