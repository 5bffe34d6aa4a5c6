//! The inverse of the joint-space inertia matrix, `M⁻¹(q)`, from Featherstone's sparse
//! factorisation `M = Lᵀ D L` (Table 6.3): `M⁻¹ = L⁻¹ D⁻¹ L⁻ᵀ`.
//!
//! L is unit lower triangular with the sparsity of the tree (row k holds only the ancestor
//! coordinates of k, `model.parent_dof`), and so is L⁻¹: row j of `Y = L⁻ᵀ` is non-zero only on
//! the columns of j's subtree, a contiguous range in depth-first order. Steps: CRBA for M, the
//! LTDL factorisation, then
//! Pass 1 (from the leaves): `Y_j = e_j − Σ L_kj Y_k` over the coordinates k below j.
//! Pass 2 (from the root): `X_r = D_r⁻¹ Y_r − Σ L_ri X_i` over the ancestors i of r (`L X = D⁻¹ Y`),
//! on the columns c ≥ r only, each entry mirrored into the lower triangle as it is written.
//! Each pass is a few contiguous row updates per coordinate (O(Σ depth · nv) in all), which the
//! compiler vectorises; no spatial quantity is transformed per column.

use crate::data::Data;
use crate::error::{finite_result, Result};
use crate::forward_dynamics::{factor_mass_matrix, LtdlFactors};
use crate::kinematics::joint_placements;
use crate::model::Model;

/// The inverse mass matrix M⁻¹(q) (nv × nv, row-major, symmetric, both triangles) into
/// `data.minv`. Errors with [`crate::Error::Singular`] naming the joint of the first vanishing
/// pivot of the factorisation (the joint's articulated inertia along its axis, ABA's `D`). Leaves
/// M in `data.m`, the composite inertias in `data.ycrb` and the joint
/// placements in `data.x_up`.
pub fn inverse_mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    joint_placements(model, data, q);
    factor_mass_matrix(model, data)?;
    minv_from_factors(model, &data.factors, &mut data.minv);
    finite_result("Minv", &data.minv)
}

/// `x = M⁻¹` (nv × nv, row-major, both triangles) from the LTDL factors. On x86-64 processors
/// with AVX2 the same code runs compiled for AVX2 (chosen at run time), without FMA, so that the
/// results are identical on every processor.
pub(crate) fn minv_from_factors(model: &Model, f: &LtdlFactors, x: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked above).
            unsafe { minv_from_factors_avx2(model, f, x) };
            return;
        }
    }
    minv_from_factors_body(model, f, x);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn minv_from_factors_avx2(model: &Model, f: &LtdlFactors, x: &mut [f64]) {
    minv_from_factors_body(model, f, x);
}

#[inline(always)]
fn minv_from_factors_body(model: &Model, f: &LtdlFactors, x: &mut [f64]) {
    const W: usize = 4;
    let nv = model.nv;
    let sub = &model.subtree_size;
    for j in 0..nv {
        let row = &mut x[j * nv + j..j * nv + j + sub[j]];
        row.fill(0.0);
        row[0] = 1.0;
    }
    // pass 1 (from the leaves): Y = L⁻ᵀ in the upper triangle, row k on the columns k..k + sub[k]
    for k in (0..nv).rev() {
        let (a, b) = (k, k + sub[k]);
        let (above, from_k) = x.split_at_mut(k * nv);
        let yk = &from_k[a..b];
        for n in f.start[k]..f.start[k + 1] {
            let (j, l) = (f.chain[n], f.l[n]);
            for (y, z) in above[j * nv + a..j * nv + b].iter_mut().zip(yk) {
                *y -= l * z;
            }
        }
    }
    // pass 2 (from the root): X_r = D_r⁻¹ Y_r − Σ L_ri X_i on the columns r..nv, W columns at a
    // time in registers over all the ancestors i; each entry is mirrored into column r as it is
    // written (pass 2 never reads below the diagonal)
    for r in 0..nv {
        let (chain, l) = (&f.chain[f.start[r]..f.start[r + 1]], &f.l[f.start[r]..f.start[r + 1]]);
        let end = r + sub[r];
        let dinv = 1.0 / f.d[r];
        let (above, from_r) = x.split_at_mut(r * nv);
        let (xr, below) = from_r.split_at_mut(nv);
        let mut c0 = r;
        while c0 + W <= nv {
            let mut acc = [0.0f64; W];
            for c in 0..W {
                acc[c] = if c0 + c < end { xr[c0 + c] * dinv } else { 0.0 };
            }
            for (&i, &lri) in chain.iter().zip(l) {
                debug_assert!(i < r && c0 + W <= nv);
                // SAFETY: i < r (an ancestor) and c0 + W ≤ nv, so the W entries from i·nv + c0 end
                // at most at r·nv = above.len().
                let xi = unsafe { &*(above.as_ptr().add(i * nv + c0) as *const [f64; W]) };
                for c in 0..W {
                    acc[c] -= lri * xi[c];
                }
            }
            xr[c0..c0 + W].copy_from_slice(&acc);
            c0 += W;
        }
        for c in c0..nv {
            let mut y = if c < end { xr[c] * dinv } else { 0.0 };
            for (&i, &lri) in chain.iter().zip(l) {
                y -= lri * above[i * nv + c];
            }
            xr[c] = y;
        }
        // mirror row r into column r (the rows below r)
        for (c, row) in below.chunks_exact_mut(nv).enumerate() {
            row[r] = xr[r + 1 + c];
        }
    }
}
