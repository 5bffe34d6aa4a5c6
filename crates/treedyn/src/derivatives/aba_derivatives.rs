//! Analytical derivatives of forward dynamics `q̈ = ABA(q, v, τ, f_ext)`.
//!
//! Differentiating `RNEA(q, v, ABA(q, v, τ)) = τ` gives `∂τ/∂q + M ∂q̈/∂q = 0`, hence
//! `∂q̈/∂q = −M⁻¹ ∂τ/∂q`, `∂q̈/∂v = −M⁻¹ ∂τ/∂v` and `∂q̈/∂τ = M⁻¹`, with the RNEA derivatives
//! ([`crate::rnea_derivatives()`]) evaluated at `a = q̈` and M⁻¹ from the sparse factors of M
//! ([`crate::inverse_mass_matrix`]). No finite differences. Steps, all on one set of joint
//! placements: `q̈ = M⁻¹ (τ − c̃)` by the joint-space forward dynamics
//! ([`crate::forward_dynamics_crba`]: c̃, M by CRBA, its factors `M = Lᵀ D L`), M⁻¹ from the
//! factors, the RNEA derivatives at q̈ (without M, known already), the products with M⁻¹ (dense up to
//! 24 coordinates, else over the structural non-zeros of ∂τ only).
//! Joint damping and friction are not part of ABA (the simulator adds them to τ).
//!
//! With mimic joints the same identities hold in the independent coordinates: q̈ and M⁻¹ from the
//! reduced M and its dense Cholesky factor ([`crate::forward_dynamics_crba`]), the RNEA
//! derivatives `Gᵀ (∂τ_tree/∂(q, v)) G` at q̈ ([`crate::model::mimic`]), and dense products.

use crate::model::data::Data;
use crate::error::{check_len, finite_result, Result};
use crate::algorithms::forward_dynamics::forward_dynamics_crba;
use crate::algorithms::minv::minv_from_factors;
use crate::model::{Model, NO_PARENT};
use crate::derivatives::rnea_derivatives::{rnea_derivatives_pass, DerivOut};
use crate::spatial::Force;

/// The derivatives of forward dynamics `q̈ = ABA(q, v, τ, f_ext)` at q (nq), v (nv), τ (nv), with
/// optional external wrenches (`n_bodies` entries in body frames, as [`crate::aba()`]): returns
/// `(∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ)`, each nv × nv row-major (row: q̈ coordinate, column: the coordinate
/// differentiated), written into `data.ddq_dq`, `data.ddq_dv` and `data.minv` (`∂q̈/∂τ = M⁻¹`).
/// `∂/∂q` is taken along `q ⊕ δ = configuration::integrate(q, δ, 1)`. Also leaves q̈ in
/// `data.ddq`, c̃ in `data.tau`, the RNEA derivatives at q̈ in `data.dtau_dq`, `data.dtau_dv`,
/// M in `data.m` and the joint placements in `data.x_up`. q̈ itself is `M⁻¹ (τ − c̃)` solved with the factors of M
/// (the same as ABA's to rounding). Errors with [`crate::Error::Singular`] naming the joint of the
/// first vanishing pivot, as [`crate::inverse_mass_matrix`] does.
pub fn aba_derivatives<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<(&'d [f64], &'d [f64], &'d [f64])> {
    data.with_buffers(|d| [&mut d.ddq_dq, &mut d.ddq_dv, &mut d.minv], |d, [dq, dv, minv]| aba_derivatives_into(model, d, q, v, tau, f_ext, dq, dv, minv))?;
    Ok((&data.ddq_dq, &data.ddq_dv, &data.minv))
}

/// [`aba_derivatives`] with the three results written into the caller's `ddq_dq`, `ddq_dv` and
/// `minv` (each nv × nv, row-major) instead of `data`, which holds the workspace and the other
/// results listed there. For results that go straight into preallocated arrays, without a copy.
#[allow(clippy::too_many_arguments)]
pub fn aba_derivatives_into(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
    ddq_dq: &mut [f64],
    ddq_dv: &mut [f64],
    minv: &mut [f64],
) -> Result<()> {
    let n2 = model.nv * model.nv;
    check_len("ddq_dq", ddq_dq.len(), n2)?;
    check_len("ddq_dv", ddq_dv.len(), n2)?;
    check_len("Minv", minv.len(), n2)?;
    if let Some(c) = model.coupling.as_deref() {
        // q̈ and the Cholesky factor of the reduced M, M⁻¹ from it, the tree's RNEA derivatives at
        // q̈ reduced, and the products with M⁻¹
        forward_dynamics_crba(model, data, q, v, tau, f_ext)?;
        crate::algorithms::forward_dynamics::cholesky_inverse(model.nv, &data.ltdl, minv);
        finite_result("Minv", minv)?;
        data.with_buffers(|d| [&mut d.ddq, &mut d.dtau_dq, &mut d.dtau_dv], |d, [ddq, dq, dv]| {
            crate::derivatives::rnea_derivatives::derivatives_coupled(model, c, d, q, Some(v), Some(ddq), f_ext, DerivOut { dq, dv, m: None, tau: false });
            dense_products(model.nv, minv, dq, dv, ddq_dq, ddq_dv);
        });
        finite_result("ddq_dq", ddq_dq)?;
        finite_result("ddq_dv", ddq_dv)?;
        return Ok(());
    }
    // q̈ = M⁻¹ (τ − c̃) by the factors of M (c̃, M and the joint placements every later step uses
    // are left in data), then M⁻¹ from the same factors
    forward_dynamics_crba(model, data, q, v, tau, f_ext)?;
    minv_from_factors(model, &data.factors, &mut data.minv_work, minv)?;
    // the RNEA derivatives at q̈, then the products with M⁻¹
    data.with_buffers(|d| [&mut d.ddq, &mut d.dtau_dq, &mut d.dtau_dv], |d, [ddq, dq, dv]| {
        rnea_derivatives_pass(model, d, v, ddq, f_ext, DerivOut { dq, dv, m: None, tau: false });
        minv_products(model, minv, dq, dv, ddq_dq, ddq_dv, &mut d.deriv_rows);
    });
    finite_result("ddq_dq", ddq_dq)?;
    finite_result("ddq_dv", ddq_dv)?;
    Ok(())
}

/// `out_q = −M⁻¹ d_q` and `out_v = −M⁻¹ d_v` (nv × nv, row-major): densely up to [`DENSE_MAX`]
/// coordinates ([`dense_products`]), else for `d_q`, `d_v` with the sparsity of the RNEA
/// derivatives: column k is non-zero only in the rows r of the subtree of k's
/// joint (a contiguous range) and of its strict ancestors (the λ chain). With M⁻¹ symmetric, row k
/// of the transposed product is `−Σ_r d[r, k] M⁻¹[r, :]` over those rows only; it is accumulated
/// eight (then four) columns at a time in registers (each M⁻¹ row segment loaded once for both
/// products), and the results are transposed in place at the end. Columns of `d_q` and `d_v` that are zero on
/// those rows (a free-flyer's translations: τ does not change when the robot is moved rigidly)
/// are skipped.
///
/// On x86-64 processors with AVX2 the same code runs compiled for AVX2 (chosen at run time), four
/// lanes per instruction instead of two; without FMA, so that every entry is computed by the same
/// operations in the same order and the results are identical on every processor.
pub(crate) fn minv_products(model: &Model, minv: &[f64], d_q: &[f64], d_v: &[f64], out_q: &mut [f64], out_v: &mut [f64], rows: &mut Vec<(usize, f64, f64)>) {
    let nv = model.nv_tree;
    let dense = nv <= DENSE_MAX;
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked above).
            unsafe {
                if dense {
                    dense_products_avx2::dispatch(nv, minv, d_q, d_v, out_q, out_v);
                } else {
                    minv_products_avx2(model, minv, d_q, d_v, out_q, out_v, rows);
                }
            }
            return;
        }
    }
    if dense {
        dense_products(nv, minv, d_q, d_v, out_q, out_v);
    } else {
        minv_products_body(model, minv, d_q, d_v, out_q, out_v, rows);
    }
}

/// Up to this many coordinates, [`minv_products`] multiplies densely: a row of each product
/// stays in registers (six four-lane blocks each) over all of M⁻¹'s row, which costs less than
/// skipping the structural zeros of small matrices.
const DENSE_MAX: usize = 24;

/// `out_q = −M⁻¹ d_q`, `out_v = −M⁻¹ d_v` (nv × nv, row-major), densely: `out[r, c] =
/// ((0 − M⁻¹[r, 0] d[0, c]) − M⁻¹[r, 1] d[1, c]) − …`, the order of [`dense_products_avx2`].
fn dense_products(nv: usize, minv: &[f64], d_q: &[f64], d_v: &[f64], out_q: &mut [f64], out_v: &mut [f64]) {
    for r in 0..nv {
        let (oq, ov) = (&mut out_q[r * nv..(r + 1) * nv], &mut out_v[r * nv..(r + 1) * nv]);
        oq.fill(0.0);
        ov.fill(0.0);
        for k in 0..nv {
            let m = minv[r * nv + k];
            for ((q, v), (dq, dv)) in oq.iter_mut().zip(ov.iter_mut()).zip(d_q[k * nv..(k + 1) * nv].iter().zip(&d_v[k * nv..(k + 1) * nv])) {
                *q -= m * dq;
                *v -= m * dv;
            }
        }
    }
}

/// [`dense_products`] with each product row in AVX2 registers.
#[cfg(target_arch = "x86_64")]
mod dense_products_avx2 {
    use std::arch::x86_64::*;

    /// # Safety
    /// The processor must have AVX2; `nv ≤ DENSE_MAX`, every matrix nv × nv.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn dispatch(nv: usize, minv: &[f64], d_q: &[f64], d_v: &[f64], out_q: &mut [f64], out_v: &mut [f64]) {
        let n2 = nv * nv;
        assert!(nv <= super::DENSE_MAX && [minv.len(), d_q.len(), d_v.len(), out_q.len(), out_v.len()].iter().all(|&l| l == n2), "nv × nv matrices");
        // SAFETY: AVX2 (the caller's contract), the sizes checked above.
        unsafe {
            match nv.div_ceil(4) {
                0 => {}
                1 => rows::<1>(nv, minv, d_q, d_v, out_q, out_v),
                2 => rows::<2>(nv, minv, d_q, d_v, out_q, out_v),
                3 => rows::<3>(nv, minv, d_q, d_v, out_q, out_v),
                4 => rows::<4>(nv, minv, d_q, d_v, out_q, out_v),
                5 => rows::<5>(nv, minv, d_q, d_v, out_q, out_v),
                _ => rows::<6>(nv, minv, d_q, d_v, out_q, out_v),
            }
        }
    }

    /// The rows of both products, `NB` blocks of four columns each (the last one masked to the
    /// `nv − 4 (NB − 1)` columns that remain).
    #[target_feature(enable = "avx2")]
    #[inline]
    unsafe fn rows<const NB: usize>(nv: usize, minv: &[f64], d_q: &[f64], d_v: &[f64], out_q: &mut [f64], out_v: &mut [f64]) {
        let rest = nv - 4 * (NB - 1);
        let mask = _mm256_setr_epi64x(-1, if rest > 1 { -1 } else { 0 }, if rest > 2 { -1 } else { 0 }, if rest > 3 { -1 } else { 0 });
        let (pm, pq, pv) = (minv.as_ptr(), d_q.as_ptr(), d_v.as_ptr());
        let (oq, ov) = (out_q.as_mut_ptr(), out_v.as_mut_ptr());
        for r in 0..nv {
            let mut aq = [_mm256_setzero_pd(); NB];
            let mut av = [_mm256_setzero_pd(); NB];
            for k in 0..nv {
                // SAFETY: row k of d_q and d_v (nv entries from k·nv; the last block masked to
                // them) and entry (r, k) of M⁻¹, inside the nv × nv matrices.
                unsafe {
                    let m = _mm256_set1_pd(*pm.add(r * nv + k));
                    let (rq, rv) = (pq.add(k * nv), pv.add(k * nv));
                    for b in 0..NB {
                        let (q, v) = if b + 1 < NB {
                            (_mm256_loadu_pd(rq.add(4 * b)), _mm256_loadu_pd(rv.add(4 * b)))
                        } else {
                            (_mm256_maskload_pd(rq.add(4 * b), mask), _mm256_maskload_pd(rv.add(4 * b), mask))
                        };
                        aq[b] = _mm256_sub_pd(aq[b], _mm256_mul_pd(m, q));
                        av[b] = _mm256_sub_pd(av[b], _mm256_mul_pd(m, v));
                    }
                }
            }
            // SAFETY: row r of the outputs (the last block masked to its entries).
            unsafe {
                for b in 0..NB {
                    if b + 1 < NB {
                        _mm256_storeu_pd(oq.add(r * nv + 4 * b), aq[b]);
                        _mm256_storeu_pd(ov.add(r * nv + 4 * b), av[b]);
                    } else {
                        _mm256_maskstore_pd(oq.add(r * nv + 4 * b), mask, aq[b]);
                        _mm256_maskstore_pd(ov.add(r * nv + 4 * b), mask, av[b]);
                    }
                }
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn minv_products_avx2(model: &Model, minv: &[f64], d_q: &[f64], d_v: &[f64], out_q: &mut [f64], out_v: &mut [f64], rows: &mut Vec<(usize, f64, f64)>) {
    minv_products_body(model, minv, d_q, d_v, out_q, out_v, rows);
}

#[inline(always)]
fn minv_products_body(model: &Model, minv: &[f64], d_q: &[f64], d_v: &[f64], out_q: &mut [f64], out_v: &mut [f64], rows: &mut Vec<(usize, f64, f64)>) {
    let nv = model.nv_tree;
    for k in 0..nv {
        let iv = model.joints[model.v_body[k]].idx_v;
        let end = iv + model.subtree_size[iv];
        rows.clear();
        let mut push = |r: usize| {
            let (cq, cv) = (-d_q[r * nv + k], -d_v[r * nv + k]);
            if cq != 0.0 || cv != 0.0 {
                rows.push((r, cq, cv));
            }
        };
        (iv..end).for_each(&mut push);
        let mut r = model.parent_dof[iv];
        while r != NO_PARENT {
            push(r);
            r = model.parent_dof[r];
        }
        let (oq, ov) = (&mut out_q[k * nv..(k + 1) * nv], &mut out_v[k * nv..(k + 1) * nv]);
        // eight columns at a time, then four, then one
        let mut c0 = 0;
        while c0 + 8 <= nv {
            product_block::<8>(rows, minv, nv, c0, oq, ov);
            c0 += 8;
        }
        if c0 + 4 <= nv {
            product_block::<4>(rows, minv, nv, c0, oq, ov);
            c0 += 4;
        }
        for c in c0..nv {
            product_block::<1>(rows, minv, nv, c, oq, ov);
        }
    }
    for r in 0..nv {
        for c in r + 1..nv {
            out_q.swap(r * nv + c, c * nv + r);
            out_v.swap(r * nv + c, c * nv + r);
        }
    }
}

/// Columns `c0..c0 + W` of one row of the transposed products, accumulated in registers over
/// `rows` ((r, −∂τ_r/∂q_k, −∂τ_r/∂v_k)), each M⁻¹ row segment loaded once for both, into
/// `oq[c0..]`, `ov[c0..]`.
#[inline(always)]
fn product_block<const W: usize>(rows: &[(usize, f64, f64)], minv: &[f64], nv: usize, c0: usize, oq: &mut [f64], ov: &mut [f64]) {
    let (mut aq, mut av) = ([0.0f64; W], [0.0f64; W]);
    for &(r, cq, cv) in rows {
        let m: &[f64; W] = minv[r * nv + c0..r * nv + c0 + W].try_into().expect("W entries");
        for c in 0..W {
            aq[c] += cq * m[c];
            av[c] += cv * m[c];
        }
    }
    oq[c0..c0 + W].copy_from_slice(&aq);
    ov[c0..c0 + W].copy_from_slice(&av);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::simd4::tests::same_bits;

    /// The dense products: the portable loop and the AVX2 one give the same bits for every size
    /// they take (the last block masked), and they are −M⁻¹ d.
    #[test]
    fn dense_products_portable_and_avx2_agree_bit_for_bit() {
        let mut rng = crate::Rng::new(17);
        for nv in 1..=DENSE_MAX {
            let n2 = nv * nv;
            let mut mat = || (0..n2).map(|_| rng.range(-2.0, 2.0)).collect::<Vec<f64>>();
            let (minv, dq, dv) = (mat(), mat(), mat());
            let (mut pq, mut pv) = (vec![f64::NAN; n2], vec![f64::NAN; n2]);
            dense_products(nv, &minv, &dq, &dv, &mut pq, &mut pv);
            for r in 0..nv {
                for c in 0..nv {
                    let want: f64 = -(0..nv).map(|k| minv[r * nv + k] * dq[k * nv + c]).sum::<f64>();
                    assert!((pq[r * nv + c] - want).abs() < 1e-12, "nv {nv}: ({r}, {c})");
                }
            }
            #[cfg(target_arch = "x86_64")]
            {
                if std::arch::is_x86_feature_detected!("avx2") {
                    let (mut aq, mut av) = (vec![f64::NAN; n2], vec![f64::NAN; n2]);
                    // SAFETY: the processor has AVX2 (checked above); nv ≤ DENSE_MAX, nv × nv.
                    unsafe { dense_products_avx2::dispatch(nv, &minv, &dq, &dv, &mut aq, &mut av) };
                    assert!(same_bits(&aq, &pq) && same_bits(&av, &pv), "nv {nv}");
                }
            }
        }
    }
}
