//! The inverse of the joint-space inertia matrix, `M⁻¹(q)`, from Featherstone's sparse
//! factorisation `M = Lᵀ D L` (Table 6.3): `M⁻¹ = L⁻¹ D⁻¹ L⁻ᵀ = Yᵀ D⁻¹ Y` with `Y = L⁻ᵀ`.
//!
//! L is unit lower triangular with the sparsity of the tree (row k holds only the ancestor
//! coordinates of k, `model.parent_dof`), and so is L⁻¹: row k of `Y = L⁻ᵀ` is non-zero only on
//! the columns of k's subtree, a contiguous range in depth-first order. Steps: CRBA for M, the
//! LTDL factorisation, then
//! Pass 1 (from the leaves): `Y_j = e_j − Σ L_kj Y_k` over the coordinates k below j.
//! Pass 2: `M⁻¹ = Σ_k Y_kᵀ Y_k / D_k`, one outer product per coordinate on the square block of
//! its subtree (O(Σ subtree²) in all), for the upper triangle, then mirrored.
//! Both passes are contiguous row updates on whole blocks of four columns (AVX2 when the processor
//! has it); no spatial quantity is transformed per column. Up to 12 coordinates they run on
//! small arrays on the stack instead, whole rows at a time.

use crate::model::data::Data;
use crate::error::{check_len, finite_result, Result};
use crate::algorithms::forward_dynamics::{cholesky, cholesky_inverse, factor_mass_matrix, LtdlFactors, SMALL};
use crate::algorithms::kinematics::joint_placements;
use crate::model::Model;
use crate::simd::simd4::{add_products, sub_scaled, W};

/// The inverse mass matrix M⁻¹(q) (nv × nv, row-major, symmetric, both triangles) into
/// `data.minv`. Errors with [`crate::Error::Singular`] naming the joint of the first vanishing
/// pivot of the factorisation (the joint's articulated inertia along its axis, ABA's `D`). Leaves
/// M in `data.m`, the composite inertias in `data.ycrb` and the joint
/// placements in `data.x_up`. With mimic joints, the inverse of the reduced M from its dense
/// Cholesky factor (left in `data.ltdl`; see [`crate::model::mimic`]).
pub fn inverse_mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    data.with_buffers(|d| [&mut d.minv], |d, [minv]| inverse_mass_matrix_into(model, d, q, minv))?;
    Ok(&data.minv)
}

/// [`inverse_mass_matrix`] written into the caller's `minv` (nv × nv, row-major) instead of
/// `data.minv`, without a copy; `data` holds the workspace and the other results listed there.
pub fn inverse_mass_matrix_into(model: &Model, data: &mut Data, q: &[f64], minv: &mut [f64]) -> Result<()> {
    model.check_q(q)?;
    check_len("Minv", minv.len(), model.nv * model.nv)?;
    if let Some(c) = model.coupling.as_deref() {
        // the reduced M (CRBA on the tree), its dense Cholesky factor, and the inverse from it
        crate::algorithms::crba::coupled_mass_matrix(model, c, data, q)?;
        cholesky(model, &data.m, &mut data.ltdl)?;
        cholesky_inverse(model.nv, &data.ltdl, minv);
        return finite_result("Minv", minv).map(|_| ());
    }
    joint_placements(model, data, q);
    factor_mass_matrix(model, data)?;
    minv_from_factors(model, &data.factors, &mut data.minv_work, minv)
}

/// `x = M⁻¹` (nv × nv, row-major, both triangles) from the LTDL factors; an entry that
/// overflowed is [`crate::Error::Overflow`]. On x86-64 processors with AVX2 the same code runs
/// compiled for AVX2 (chosen at run time), without FMA, so that the results are identical on every
/// processor.
pub(crate) fn minv_from_factors(model: &Model, f: &LtdlFactors, w: &mut MinvWork, x: &mut [f64]) -> Result<()> {
    minv_unchecked(model, f, w, x);
    finite_result("Minv", x)?;
    Ok(())
}

/// [`minv_from_factors`] without the finiteness check.
fn minv_unchecked(model: &Model, f: &LtdlFactors, w: &mut MinvWork, x: &mut [f64]) {
    let small = model.nv_tree <= SMALL;
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked above).
            unsafe {
                if small {
                    minv_small_avx2(model, f, x);
                } else {
                    minv_from_factors_avx2(model, f, w, x);
                }
            }
            return;
        }
    }
    if small {
        minv_small_any(model, f, x);
    } else {
        // SAFETY: without AVX2 instructions.
        unsafe { minv_general::<false>(model, f, w, x) };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn minv_from_factors_avx2(model: &Model, f: &LtdlFactors, w: &mut MinvWork, x: &mut [f64]) {
    // SAFETY: the processor has AVX2 (the caller's check).
    unsafe { minv_general::<true>(model, f, w, x) };
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn minv_small_avx2(model: &Model, f: &LtdlFactors, x: &mut [f64]) {
    minv_small_any(model, f, x);
}

/// [`minv_small`] on the smallest array that holds nv ≤ [`SMALL`] coordinates.
#[inline(always)]
fn minv_small_any(model: &Model, f: &LtdlFactors, x: &mut [f64]) {
    if model.nv_tree <= 2 * W {
        minv_small::<{ 2 * W }>(model, f, x);
    } else {
        minv_small::<SMALL>(model, f, x);
    }
}

/// The largest group of coordinates of one pass-2 update.
const G: usize = 6;

/// Scratch of [`minv_from_factors`] (in [`Data`]): `Y = L⁻ᵀ` and the upper triangle of M⁻¹,
/// `nv` rows of `stride` columns (nv rounded up to a multiple of [`W`]). The passes work on whole
/// blocks of W columns, so on the blocks that hold a row's range, not on the range alone: row k
/// of Y is zero on the columns of its blocks outside k's subtree (set at every call; the updates
/// keep it, see pass 1) and on the columns of every other block (never written).
#[derive(Clone, Debug)]
pub(crate) struct MinvWork {
    stride: usize,
    y: Vec<f64>,
    x: Vec<f64>,
}

impl MinvWork {
    pub(crate) fn new(model: &Model) -> MinvWork {
        let stride = model.nv_tree.div_ceil(W) * W;
        MinvWork { stride, y: vec![0.0; model.nv_tree * stride], x: vec![0.0; model.nv_tree * stride] }
    }
}

/// The blocks of columns `a..b`: from the block holding a to the end of the block holding b − 1.
#[inline(always)]
fn blocks(a: usize, b: usize) -> (usize, usize) {
    (a / W * W, b.div_ceil(W) * W)
}

/// The passes of [`minv_from_factors`] on whole blocks (any nv).
///
/// # Safety
/// With `AVX`, the processor must have AVX2.
#[inline(always)]
unsafe fn minv_general<const AVX: bool>(model: &Model, f: &LtdlFactors, w: &mut MinvWork, out: &mut [f64]) {
    let nv = model.nv_tree;
    let s = w.stride;
    let sub = &model.subtree_size;
    let (y, x) = (&mut w.y, &mut w.x);
    // pass 1 (from the leaves): Y = L⁻ᵀ, `Y_j −= L_kj Y_k` for every ancestor j of k, on the
    // blocks of k's subtree (inside j's: j's subtree holds k's); outside k's subtree Y_k is zero
    // and the update leaves Y_j as it was (`0 − L_kj · 0 = 0`)
    for k in 0..nv {
        let (c0, c1) = blocks(k, k + sub[k]);
        let yk = &mut y[k * s + c0..k * s + c1];
        yk.fill(0.0);
        yk[k - c0] = 1.0;
    }
    for k in (0..nv).rev() {
        let (c0, c1) = blocks(k, k + sub[k]);
        let (above, from_k) = y.split_at_mut(k * s);
        let yk = &from_k[c0..c1];
        for n in f.row(k) {
            let j = f.chain[n];
            // SAFETY: AVX2 when AVX (the caller's contract).
            unsafe { sub_scaled::<AVX>(&mut above[j * s + c0..j * s + c1], yk, f.l[n]) };
        }
    }
    // pass 2: the upper triangle of X = Yᵀ D⁻¹ Y = Σ_k Y_kᵀ Y_k / D_k, one outer product per
    // coordinate k on the block of its subtree, a group at a time: consecutive coordinates with
    // the same subtree end (a chain: a multi-DoF joint, joints without branches) update each row
    // of X once, in registers, for all of the group
    for r in 0..nv {
        x[r * s + r / W * W..(r + 1) * s].fill(0.0);
    }
    let mut k0 = 0;
    while k0 < nv {
        let end = k0 + sub[k0];
        let mut g = 1;
        while g < G && k0 + g < nv && k0 + g + sub[k0 + g] == end {
            g += 1;
        }
        // SAFETY (of each call): AVX2 when AVX (the caller's contract).
        unsafe { match g {
            1 => outer_group::<1, AVX>(f, y, x, s, k0, end),
            2 => outer_group::<2, AVX>(f, y, x, s, k0, end),
            3 => outer_group::<3, AVX>(f, y, x, s, k0, end),
            4 => outer_group::<4, AVX>(f, y, x, s, k0, end),
            5 => outer_group::<5, AVX>(f, y, x, s, k0, end),
            _ => outer_group::<G, AVX>(f, y, x, s, k0, end),
        } };
        k0 += g;
    }
    // the upper triangle into `out`, and mirrored into its lower triangle
    for r in 0..nv {
        let xr = &x[r * s..r * s + nv];
        out[r * nv + r..(r + 1) * nv].copy_from_slice(&xr[r..]);
        for c in r + 1..nv {
            out[c * nv + r] = xr[c];
        }
    }
}

/// [`minv_from_factors`] for nv ≤ `S` ≤ [`SMALL`] (12): the same two passes on `S × S` arrays on the
/// stack, whole rows at a time, without the block bookkeeping that costs more than the arithmetic
/// on matrices this small. The same terms in the same order as the general passes (it leaves out
/// only their zero terms: the values are the same, a zero's sign aside).
#[inline(always)]
fn minv_small<const S: usize>(model: &Model, f: &LtdlFactors, out: &mut [f64]) {
    let nv = model.nv_tree;
    let sub = &model.subtree_size;
    let mut y = [[0.0f64; S]; S];
    for (k, row) in y.iter_mut().enumerate().take(nv) {
        row[k] = 1.0;
    }
    // pass 1: Y_j −= L_kj Y_k (Y_k is zero outside k's subtree)
    for k in (0..nv).rev() {
        let yk = y[k];
        for n in f.row(k) {
            let (yj, l) = (&mut y[f.chain[n]], f.l[n]);
            for c in 0..S {
                yj[c] -= l * yk[c];
            }
        }
    }
    // pass 2: X += Y_kᵀ Y_k / D_k on k's subtree rows, k ascending
    let mut x = [[0.0f64; S]; S];
    for k in 0..nv {
        let dinv = 1.0 / f.d[k];
        for r in k..k + sub[k] {
            let coef = y[k][r] * dinv;
            for c in 0..S {
                x[r][c] += coef * y[k][c];
            }
        }
    }
    for r in 0..nv {
        for c in r..nv {
            out[r * nv + c] = x[r][c];
            out[c * nv + r] = x[r][c];
        }
    }
}

/// Pass 2 for the `N` coordinates `k0..k0 + N` whose subtrees end at `end`: for the rows r of
/// the block, `X[r, c] += Σ_t (Y[k0 + t, r] / D_(k0 + t)) Y[k0 + t, c]` over the blocks of the
/// columns `r..end` (the columns of those blocks below r are left with values never read; beyond
/// `end` the terms are zero). A coordinate below row r (k0 + t > r) has no term.
///
/// # Safety
/// With `AVX`, the processor must have AVX2.
#[inline(always)]
unsafe fn outer_group<const N: usize, const AVX: bool>(f: &LtdlFactors, y: &[f64], x: &mut [f64], s: usize, k0: usize, end: usize) {
    let dinv: [f64; N] = std::array::from_fn(|t| 1.0 / f.d[k0 + t]);
    let rows: [&[f64]; N] = std::array::from_fn(|t| &y[(k0 + t) * s..(k0 + t + 1) * s]);
    for r in k0..end {
        let coef: [f64; N] = std::array::from_fn(|t| if k0 + t <= r { rows[t][r] * dinv[t] } else { 0.0 });
        let (c0, c1) = blocks(r, end);
        // SAFETY: AVX2 when AVX (the caller's contract).
        unsafe { add_products::<N, AVX>(&mut x[r * s + c0..r * s + c1], std::array::from_fn(|t| &rows[t][c0..c1]), coef) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::simd4::tests::{avx2, random_q, same_bits, trees};

    /// The portable passes and the AVX2 ones give M⁻¹ to the bit, the small path the values of the
    /// general passes, and M⁻¹ inverts M.
    #[test]
    fn portable_and_avx2_paths_agree_bit_for_bit() {
        for model in trees() {
            let nv = model.nv_tree;
            let mut data = Data::new(&model);
            let q = random_q(&model, 3);
            let minv = inverse_mass_matrix(&model, &mut data, &q).unwrap().to_vec();
            let mut w = MinvWork::new(&model);
            let mut portable = vec![f64::NAN; nv * nv];
            if nv <= SMALL {
                minv_small_any(&model, &data.factors, &mut portable);
            } else {
                // SAFETY: no AVX2 instructions.
                unsafe { minv_general::<false>(&model, &data.factors, &mut w, &mut portable) };
                if avx2() {
                    let mut simd = vec![f64::NAN; nv * nv];
                    // SAFETY: the processor has AVX2 (checked).
                    unsafe { minv_general::<true>(&model, &data.factors, &mut w, &mut simd) };
                    assert!(same_bits(&simd, &portable), "nv {nv}");
                }
            }
            assert!(same_bits(&minv, &portable), "nv {nv}: the call and the passes");
            // the general passes, on every size: the same values as the small path where it runs
            let mut general = vec![f64::NAN; nv * nv];
            // SAFETY: no AVX2 instructions.
            unsafe { minv_general::<false>(&model, &data.factors, &mut w, &mut general) };
            assert!(general == portable, "nv {nv}: the general passes");
            for r in 0..nv {
                for c in 0..nv {
                    let mx: f64 = (0..nv).map(|k| data.m[r * nv + k] * portable[k * nv + c]).sum();
                    let want = if r == c { 1.0 } else { 0.0 };
                    assert!((mx - want).abs() < 1e-9, "nv {nv}: (M M⁻¹)[{r}, {c}] = {mx}");
                }
            }
        }
    }
}
