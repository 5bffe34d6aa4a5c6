//! sin and cos of joint angles: one definition for every joint placement, computed four angles at
//! a time.
//!
//! Called joint by joint inside the recursions, libm's `sin_cos` took about half of the forward
//! kinematics and a fifth of RNEA and CRBA on the example robots (timed against a stand-in of no
//! cost). The algorithms therefore take the sines and cosines of all revolute joints in one pass
//! before their recursion (`joint_sin_cos`), four lanes at a time (AVX2 when the CPU has it,
//! chosen at run time; SSE2 otherwise). Every other place that needs the rotation of a revolute
//! joint calls [`sin_cos`], the same arithmetic on one lane, so that all algorithms (and single or
//! batched calls) see the same bits on every CPU: only IEEE additions and multiplications, no fused
//! multiply-add.
//!
//! The method: `k = round(x · 2/π)`; `x − k·π/2` reduced exactly as a double-double with π/2 in
//! three parts (the first two of 33 bits, so that their products with `|k| < 2²⁰` are exact);
//! Taylor polynomials on `[−π/4, π/4]` (to degree 17 for sin, 16 for cos, truncation below 1e-19)
//! evaluated by Estrin's scheme, for latency; the quadrant `k mod 4`. Within 1 ulp of libm for
//! `|x| ≤ 1e5` (tested); beyond that, and for non-finite input, libm itself.

use crate::model::Model;

/// Lanes of [`sin_cos4`].
const W: usize = 4;
/// Above this magnitude the reduction is left to libm.
const LIMIT: f64 = 1e5;
const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// π/2 = P1 + P2 + P3 (+ 1e-37): P1, P2 with 33 significant bits.
const P1: f64 = 1.5707963267341256; // 0x3ff921fb54400000
const P2: f64 = 6.077100506303966e-11; // 0x3dd0b4611a600000
const P3: f64 = 2.0222662487959506e-21; // 0x3ba3198a2e037073
/// Adding and subtracting 1.5·2⁵² rounds to the nearest integer (ties to even) for |y| < 2⁵¹, and
/// leaves that integer mod 4 in the low bits of the sum.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// Taylor coefficients of sin (x³ … x¹⁷) and cos (x⁴ … x¹⁶).
const S: [f64; 8] = [
    -0.16666666666666666, // -1/3!
    0.008333333333333333, // 1/5!
    -0.0001984126984126984, // -1/7!
    2.7557319223985893e-06, // 1/9!
    -2.505210838544172e-08, // -1/11!
    1.6059043836821613e-10, // 1/13!
    -7.647163731819816e-13, // -1/15!
    2.8114572543455206e-15, // 1/17!
];
const C: [f64; 7] = [
    0.041666666666666664, // 1/4!
    -0.001388888888888889, // -1/6!
    2.48015873015873e-05, // 1/8!
    -2.755731922398589e-07, // -1/10!
    2.08767569878681e-09, // 1/12!
    -1.1470745597729725e-11, // -1/14!
    4.779477332387385e-14, // 1/16!
];

/// `(sin x, cos x)`: the arithmetic of [`sin_cos4`] on one lane.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if !(x.abs() <= LIMIT) {
        return x.sin_cos();
    }
    lane(x)
}

/// sin and cos of four angles; lanes beyond `LIMIT` (or not finite) through libm.
#[inline(always)]
pub fn sin_cos4(x: [f64; W]) -> ([f64; W], [f64; W]) {
    let mut s = [0.0; W];
    let mut c = [0.0; W];
    for l in 0..W {
        (s[l], c[l]) = lane(x[l]);
    }
    if x.iter().any(|v| !(v.abs() <= LIMIT)) {
        for l in 0..W {
            if !(x[l].abs() <= LIMIT) {
                (s[l], c[l]) = x[l].sin_cos();
            }
        }
    }
    (s, c)
}

/// One lane (|x| ≤ LIMIT); written so that four copies side by side vectorise.
#[inline(always)]
fn lane(x: f64) -> (f64, f64) {
    // k = round(x · 2/π), and k mod 4
    let t = x * FRAC_2_PI + ROUNDER;
    let n = t.to_bits() & 3;
    let k = t - ROUNDER;
    // x − k·π/2 as y0 + y1: x − k·P1 is exact (Sterbenz), k·P2 exact, the subtraction's error kept
    let r1 = x - k * P1;
    let w = k * P2;
    let r2 = r1 - w;
    let bb = r2 - r1;
    let err = (r1 - (r2 - bb)) + (-w - bb);
    let tail = err - k * P3;
    let y0 = r2 + tail;
    let y1 = (r2 - y0) + tail;
    // the polynomials at y0 (Estrin's scheme: three levels deep instead of Horner's seven),
    // corrected to first order in y1
    let z = y0 * y0;
    let z2 = z * z;
    let z4 = z2 * z2;
    let ps = ((S[0] + S[1] * z) + (S[2] + S[3] * z) * z2) + ((S[4] + S[5] * z) + (S[6] + S[7] * z) * z2) * z4;
    let pc = ((C[0] + C[1] * z) + (C[2] + C[3] * z) * z2) + ((C[4] + C[5] * z) + C[6] * z2) * z4;
    let h = 0.5 * z;
    let sin_r = y0 + (y0 * z * ps + y1 * (1.0 - h));
    let one_h = 1.0 - h;
    let cos_r = one_h + (((1.0 - one_h) - h) + (z2 * pc - y0 * y1));
    // the quadrant
    let (a, b) = if n & 1 == 0 { (sin_r, cos_r) } else { (cos_r, sin_r) };
    let sin_x = if n & 2 == 0 { a } else { -a };
    let cos_x = if (n + 1) & 2 == 0 { b } else { -b };
    (sin_x, cos_x)
}

/// `sin q_i` and `cos q_i` of every revolute joint's coordinate i into `sin[i]`, `cos[i]` (both nq
/// long; the other entries are left as they are), four joints at a time.
pub(crate) fn joint_sin_cos(model: &Model, q: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    sin_cos_of(model, 1..model.n_bodies(), q, sin, cos)
}

/// [`joint_sin_cos`] for the joints of the bodies supporting `body` (itself included) only.
pub(crate) fn chain_sin_cos(model: &Model, body: usize, q: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    let chain = std::iter::successors(Some(body), |&b| Some(model.parent[b])).take_while(|&b| b > 0);
    sin_cos_of(model, chain, q, sin, cos)
}

/// [`joint_sin_cos`] for the joints of `bodies`, AVX2-compiled when the CPU has it (the same bits:
/// no fused multiply-add either way).
fn sin_cos_of(model: &Model, bodies: impl Iterator<Item = usize>, q: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if !cfg!(target_feature = "avx2") && std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { sin_cos_avx2(model, bodies, q, sin, cos) };
        }
    }
    sin_cos_body(model, bodies, q, sin, cos)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn sin_cos_avx2(model: &Model, bodies: impl Iterator<Item = usize>, q: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    sin_cos_body(model, bodies, q, sin, cos)
}

#[inline(always)]
fn sin_cos_body(model: &Model, bodies: impl Iterator<Item = usize>, q: &[f64], sin: &mut [f64], cos: &mut [f64]) {
    // the coordinates first, then the angles read from q four at a time (not through a buffer of
    // angles: four narrow stores read back by one wide load stall store-to-load forwarding)
    // a function, not a closure: a closure is compiled on its own, without the caller's AVX2
    #[inline(always)]
    fn run(q: &[f64], at: &[usize; W], n: usize, sin: &mut [f64], cos: &mut [f64]) {
        let mut x = [0.0; W];
        for l in 0..n {
            x[l] = q[at[l]];
        }
        let (s, c) = sin_cos4(x);
        for l in 0..n {
            sin[at[l]] = s[l];
            cos[at[l]] = c[l];
        }
    }
    let mut at = [0usize; W];
    let mut n = 0;
    for b in bodies {
        let j = &model.joints[b];
        if j.model.is_revolute() {
            at[n] = j.idx_q;
            n += 1;
            if n == W {
                run(q, &at, W, sin, cos);
                n = 0;
            }
        }
    }
    if n > 0 {
        run(q, &at, n, sin, cos);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance in ulps between two doubles of the same sign (or both near zero).
    fn ulps(a: f64, b: f64) -> f64 {
        if a == b {
            return 0.0;
        }
        let scale = f64::EPSILON * a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
        (a - b).abs() / scale
    }

    #[test]
    fn agrees_with_libm_within_one_ulp() {
        let mut rng = crate::Rng::new(11);
        let mut worst: f64 = 0.0;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            // near a zero of sin or cos, compare absolutely (the result is tiny either way)
            let es = if s0.abs() < 1e-3 { (s - s0).abs() / f64::EPSILON } else { ulps(s, s0) };
            let ec = if c0.abs() < 1e-3 { (c - c0).abs() / f64::EPSILON } else { ulps(c, c0) };
            worst = worst.max(es).max(ec);
            assert!(es <= 1.0 && ec <= 1.0, "x = {x:e}: sin {s:e} vs {s0:e}, cos {c:e} vs {c0:e}");
        };
        for _ in 0..200_000 {
            check(rng.range(-7.0, 7.0));
        }
        for _ in 0..50_000 {
            check(rng.range(-1e5, 1e5));
        }
        for k in -1000..=1000 {
            // multiples of π/4 and their neighbours, where the quadrant changes
            let x = k as f64 * std::f64::consts::FRAC_PI_4;
            for y in [x, f64::from_bits(x.to_bits() + 1), f64::from_bits(x.to_bits().saturating_sub(1))] {
                check(y);
            }
        }
        for x in [0.0, -0.0, 1e-300, -1e-300, 1e-8, 0.5, 1e5, -1e5] {
            check(x);
        }
        assert!(worst <= 1.0, "worst {worst}");
    }

    #[test]
    fn constants_are_the_intended_doubles() {
        assert_eq!((P1.to_bits(), P2.to_bits(), P3.to_bits()), (0x3ff9_21fb_5440_0000, 0x3dd0_b461_1a60_0000, 0x3ba3_198a_2e03_7073));
        // the parts of π/2: P1 + P2 rounds to π/2, and P1, P2 have 33 significant bits
        assert_eq!(P1 + P2, std::f64::consts::FRAC_PI_2);
        assert_eq!(P1.to_bits() & ((1 << 20) - 1), 0);
        assert_eq!(P2.to_bits() & ((1 << 20) - 1), 0);
        let fact = |n: u64| (1..=n).product::<u64>() as f64;
        for (i, s) in S.iter().enumerate() {
            assert_eq!(*s, if i % 2 == 0 { -1.0 } else { 1.0 } / fact(2 * i as u64 + 3));
        }
        for (i, c) in C.iter().enumerate() {
            assert_eq!(*c, if i % 2 == 0 { 1.0 } else { -1.0 } / fact(2 * i as u64 + 4));
        }
    }

    #[test]
    fn beyond_the_limit_and_non_finite_values_go_to_libm() {
        for x in [1e5 + 1.0, -3e7, 1e300, f64::INFINITY, f64::NAN] {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            assert!(s.to_bits() == s0.to_bits() && c.to_bits() == c0.to_bits(), "{x}");
        }
        let (s, c) = sin_cos4([0.3, 2e6, -1.0, f64::NAN]);
        assert_eq!((s[1], c[1]), 2e6f64.sin_cos());
        assert!(s[3].is_nan() && c[3].is_nan());
        assert_eq!((s[0], c[0]), sin_cos(0.3));
        assert_eq!((s[2], c[2]), sin_cos(-1.0));
    }

    #[test]
    fn four_lanes_are_the_single_lane_bit_for_bit() {
        let mut rng = crate::Rng::new(5);
        for _ in 0..10_000 {
            let x = [rng.range(-10.0, 10.0), rng.range(-1e4, 1e4), rng.range(-1.0, 1.0), rng.range(-100.0, 100.0)];
            let (s, c) = sin_cos4(x);
            for l in 0..W {
                let (s1, c1) = sin_cos(x[l]);
                assert_eq!((s[l].to_bits(), c[l].to_bits()), (s1.to_bits(), c1.to_bits()));
            }
        }
    }
}
