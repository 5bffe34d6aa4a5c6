//! Code across SIMD lanes: RNEA and ABA over four states at once, the four-lane row operations of
//! M⁻¹, and the sines and cosines of joint angles four at a time.

pub mod lanes;
pub(crate) mod simd4;
pub mod trig;
