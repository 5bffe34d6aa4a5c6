//! Row operations on blocks of four f64 lanes, for the dense passes of M⁻¹: AVX2 instructions in
//! the code paths chosen at run time on processors that have it, plain arrays elsewhere. Both do
//! the same IEEE multiplications, additions and subtractions lane by lane, in the same order (no
//! fused multiply-add), so that the results are the same bits on every processor.
//!
//! Why intrinsics: written with four-lane arrays, a loop over blocks is taken by LLVM's loop
//! vectoriser as a loop of scalars to widen. It then handles four blocks per iteration and leaves
//! the remaining blocks to scalar code: most of the work, on rows of a few blocks.
//!
//! Every function takes `AVX`: `true` only on a path where the processor has AVX2 (detected).

/// Lanes per block.
pub(crate) const W: usize = 4;

/// `d −= k · s`, block by block (`d` and `s` of the same length, a multiple of [`W`]).
///
/// # Safety
/// With `AVX`, the processor must have AVX2.
#[inline(always)]
pub(crate) unsafe fn sub_scaled<const AVX: bool>(d: &mut [f64], s: &[f64], k: f64) {
    assert!(d.len() == s.len() && d.len() % W == 0, "whole blocks of the same length");
    #[cfg(target_arch = "x86_64")]
    {
        if AVX {
            // SAFETY: AVX2 (the caller's contract); the lengths are checked above.
            return unsafe { avx2::sub_scaled(d, s, k) };
        }
    }
    for (d, s) in d.chunks_exact_mut(W).zip(s.chunks_exact(W)) {
        for l in 0..W {
            d[l] -= k * s[l];
        }
    }
}

/// `x += Σ_t c[t] · y[t]`, block by block, the terms added in the order of t (`x` and every
/// `y[t]` of the same length, a multiple of [`W`]).
///
/// # Safety
/// With `AVX`, the processor must have AVX2.
#[inline(always)]
pub(crate) unsafe fn add_products<const N: usize, const AVX: bool>(x: &mut [f64], y: [&[f64]; N], c: [f64; N]) {
    assert!(x.len() % W == 0 && y.iter().all(|y| y.len() == x.len()), "whole blocks of the same length");
    #[cfg(target_arch = "x86_64")]
    {
        if AVX {
            // SAFETY: AVX2 (the caller's contract); the lengths are checked above.
            return unsafe { avx2::add_products(x, y, c) };
        }
    }
    for (b, xb) in x.chunks_exact_mut(W).enumerate() {
        let mut a = [xb[0], xb[1], xb[2], xb[3]];
        for t in 0..N {
            let yt = &y[t][b * W..b * W + W];
            for l in 0..W {
                a[l] += c[t] * yt[l];
            }
        }
        xb.copy_from_slice(&a);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::W;
    use std::arch::x86_64::*;

    /// [`super::sub_scaled`] (lengths checked by the caller).
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn sub_scaled(d: &mut [f64], s: &[f64], k: f64) {
        let kk = _mm256_set1_pd(k);
        let (dp, sp) = (d.as_mut_ptr(), s.as_ptr());
        for b in 0..d.len() / W {
            // SAFETY: block b lies inside both slices (equal lengths, a multiple of W).
            unsafe {
                let v = _mm256_sub_pd(_mm256_loadu_pd(dp.add(b * W)), _mm256_mul_pd(kk, _mm256_loadu_pd(sp.add(b * W))));
                _mm256_storeu_pd(dp.add(b * W), v);
            }
        }
    }

    /// [`super::add_products`] (lengths checked by the caller).
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn add_products<const N: usize>(x: &mut [f64], y: [&[f64]; N], c: [f64; N]) {
        let cc: [__m256d; N] = std::array::from_fn(|t| _mm256_set1_pd(c[t]));
        let xp = x.as_mut_ptr();
        let yp: [*const f64; N] = std::array::from_fn(|t| y[t].as_ptr());
        for b in 0..x.len() / W {
            // SAFETY: block b lies inside x and every y[t] (equal lengths, a multiple of W).
            unsafe {
                let mut a = _mm256_loadu_pd(xp.add(b * W));
                for t in 0..N {
                    a = _mm256_add_pd(a, _mm256_mul_pd(cc[t], _mm256_loadu_pd(yp[t].add(b * W))));
                }
                _mm256_storeu_pd(xp.add(b * W), a);
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::{Model, Rng};

    /// Whether this processor runs the AVX2 paths (else the tests comparing them are vacuous and
    /// say so).
    pub(crate) fn avx2() -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                return true;
            }
        }
        eprintln!("no AVX2 on this processor: the AVX2 path is not compared");
        false
    }

    /// Whether `a` and `b` hold the same bits, entry by entry.
    pub(crate) fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// A seeded random configuration of `model`.
    pub(crate) fn random_q(model: &Model, seed: u64) -> Vec<f64> {
        let mut q = vec![0.0; model.nq];
        crate::random_configuration(model, &mut Rng::new(seed), &mut q).expect("a configuration");
        q
    }

    /// Branching trees of revolute links under a free-flyer (seeded), for the dense passes: every
    /// shape of group and block the passes meet (chains of 1..7, branches, nv from 7 to 46).
    pub(crate) fn trees() -> Vec<Model> {
        let mut rng = Rng::new(5);
        [1usize, 2, 5, 12, 23, 40]
            .iter()
            .map(|&n| {
                let mut s = String::from(r#"<robot name="t"><link name="l0"><inertial><mass value="3"/><inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial></link>"#);
                for i in 1..=n {
                    let parent = if rng.uniform() < 0.7 { i - 1 } else { (rng.uniform() * i as f64) as usize };
                    let axis = ["1 0 0", "0 1 0", "0 0 1", "0.6 0 0.8"][(rng.uniform() * 4.0) as usize];
                    s += &format!(
                        r#"<link name="l{i}"><inertial><origin xyz="{} 0 0.1"/><mass value="{}"/><inertia ixx="0.01" iyy="0.02" izz="0.015" ixy="0" ixz="0" iyz="0"/></inertial></link>
                        <joint name="j{i}" type="revolute"><parent link="l{parent}"/><child link="l{i}"/><origin xyz="0.1 0.2 0.3" rpy="{} 0.2 0.1"/><axis xyz="{axis}"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>"#,
                        rng.range(-0.2, 0.2),
                        rng.range(0.1, 2.0),
                        rng.range(-3.0, 3.0)
                    );
                }
                s += "</robot>";
                let opts = crate::io::urdf::UrdfOptions { floating_base: true, ..Default::default() };
                crate::io::urdf::model_from_urdf_str(&s, "<test tree>", &opts).expect("valid test tree")
            })
            .collect()
    }

    #[test]
    fn portable_and_avx2_blocks_agree_bit_for_bit() {
        if !avx2() {
            return;
        }
        let mut rng = Rng::new(9);
        for blocks in 1..6 {
            let n = blocks * W;
            let v = |rng: &mut Rng| (0..n).map(|_| rng.range(-3.0, 3.0)).collect::<Vec<f64>>();
            let (d0, s0, y0, y1, y2) = (v(&mut rng), v(&mut rng), v(&mut rng), v(&mut rng), v(&mut rng));
            let k = rng.range(-2.0, 2.0);
            let c = [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)];
            let (mut a, mut b) = (d0.clone(), d0.clone());
            // SAFETY: AVX2 is present (checked above) for the `true` calls.
            unsafe {
                sub_scaled::<false>(&mut a, &s0, k);
                sub_scaled::<true>(&mut b, &s0, k);
                assert!(same_bits(&a, &b), "sub_scaled");
                add_products::<3, false>(&mut a, [&y0, &y1, &y2], c);
                add_products::<3, true>(&mut b, [&y0, &y1, &y2], c);
            }
            assert!(same_bits(&a, &b), "add_products");
            // and the arithmetic is the stated one
            let want: Vec<f64> = (0..n).map(|i| (((d0[i] - k * s0[i]) + c[0] * y0[i]) + c[1] * y1[i]) + c[2] * y2[i]).collect();
            assert!(same_bits(&a, &want), "the formula");
        }
    }
}
