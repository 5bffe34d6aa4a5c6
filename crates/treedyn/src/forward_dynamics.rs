//! Forward dynamics by the joint-space equation `M(q) q̈ = τ − c̃(q, v)` (the lecture's
//! `q̈ = M⁻¹(τ − c̃)`), with Featherstone's sparse factorisation `M = Lᵀ D L` (Table 6.3).
//!
//! L is unit lower triangular with the sparsity of the tree: row k holds only the ancestor
//! coordinates of k (the λ chain, `model.parent_dof`), so the factorisation costs
//! O(Σ depth²) instead of the dense O(n³), and each solve O(Σ depth).
//! Steps: CRBA for M, RNEA(q, v, 0) for c̃, LTDL of M, back-substitution.

use crate::crba::crba_unchecked;
use crate::data::Data;
use crate::error::{finite_result, Error, Result};
use crate::model::{Model, NO_PARENT};
use crate::rnea::rnea_pass;
use crate::spatial::Force;

/// Joint accelerations q̈ (nv) into `data.ddq` by solving `M q̈ = τ − c̃` with the LTDL factors;
/// also leaves M in `data.m` and its factors in `data.ltdl`. Errors with [`Error::Singular`]
/// naming the joint of the first vanishing pivot.
pub fn forward_dynamics_crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d [f64]> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    model.check_v("tau", tau)?;
    if let Some(f) = f_ext {
        model.check_f_ext(f)?;
    }
    rnea_pass(model, data, q, Some(v), None, f_ext, model.gravity);
    crba_unchecked(model, data); // (a non-finite M shows in the pivots or in q̈)
    ltdl(model, &data.m, &mut data.ltdl)?;
    for k in 0..model.nv {
        data.ddq[k] = tau[k] - data.tau[k];
    }
    ltdl_solve(model, &data.ltdl, &mut data.ddq);
    finite_result("ddq", &data.ddq)
}

/// Factorises `M = Lᵀ D L` (M row-major nv × nv, symmetric) into `h`: D on the diagonal, L
/// strictly below it (entries off the λ chains are not touched and not read). A pivot at or
/// below `1e-14 · M_kk` or the smallest normal f64 (or not finite) is reported as singular at the
/// joint owning that coordinate.
pub fn ltdl(model: &Model, m: &[f64], h: &mut [f64]) -> Result<()> {
    let nv = model.nv;
    let lambda = &model.parent_dof;
    // copy the lower triangle's tree pattern
    for k in 0..nv {
        h[k * nv + k] = m[k * nv + k];
        let mut i = lambda[k];
        while i != NO_PARENT {
            h[k * nv + i] = m[k * nv + i];
            i = lambda[i];
        }
    }
    // from the leaves to the root
    for k in (0..nv).rev() {
        let d = h[k * nv + k];
        // relative to M_kk, and never below the smallest normal f64 (so that 1/d is finite)
        if !(d > (1e-14 * m[k * nv + k].abs()).max(f64::MIN_POSITIVE)) || !d.is_finite() {
            return Err(Error::Singular { joint: model.joints[model.v_body[k]].name.clone(), pivot: d });
        }
        let mut i = lambda[k];
        while i != NO_PARENT {
            let a = h[k * nv + i] / d;
            let mut j = i;
            while j != NO_PARENT {
                h[i * nv + j] -= a * h[k * nv + j];
                j = lambda[j];
            }
            h[k * nv + i] = a;
            i = lambda[i];
        }
    }
    Ok(())
}

/// Solves `Lᵀ D L x = b` in place (`b` becomes x) with the factors from [`ltdl`].
pub fn ltdl_solve(model: &Model, h: &[f64], b: &mut [f64]) {
    let nv = model.nv;
    let lambda = &model.parent_dof;
    // Lᵀ z = b, from the leaves
    for i in (0..nv).rev() {
        let mut j = lambda[i];
        while j != NO_PARENT {
            b[j] -= h[i * nv + j] * b[i];
            j = lambda[j];
        }
    }
    for i in 0..nv {
        b[i] /= h[i * nv + i];
    }
    // L x = D⁻¹ z, from the root
    for i in 0..nv {
        let mut j = lambda[i];
        while j != NO_PARENT {
            b[i] -= h[i * nv + j] * b[j];
            j = lambda[j];
        }
    }
}
