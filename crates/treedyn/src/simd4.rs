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
