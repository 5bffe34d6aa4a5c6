//! Analytical derivatives of forward dynamics `q̈ = ABA(q, v, τ, f_ext)`.
//!
//! Differentiating `RNEA(q, v, ABA(q, v, τ)) = τ` gives `∂τ/∂q + M ∂q̈/∂q = 0`, hence
//! `∂q̈/∂q = −M⁻¹ ∂τ/∂q`, `∂q̈/∂v = −M⁻¹ ∂τ/∂v` and `∂q̈/∂τ = M⁻¹`, with the RNEA derivatives
//! ([`crate::rnea_derivatives()`]) evaluated at `a = q̈` and M⁻¹ from the articulated-body recursion
//! ([`crate::inverse_mass_matrix`]). No finite differences. Steps: ABA for q̈, M⁻¹, the RNEA
//! derivatives at q̈, the products with M⁻¹ (over the structural non-zeros of ∂τ only).
//! Joint damping and friction are not part of ABA (the simulator adds them to τ).

use crate::aba::aba;
use crate::data::Data;
use crate::error::Result;
use crate::minv::inverse_mass_matrix;
use crate::model::{Model, NO_PARENT};
use crate::rnea_derivatives::rnea_derivatives_unchecked;
use crate::spatial::Force;

/// The derivatives of forward dynamics `q̈ = ABA(q, v, τ, f_ext)` at q (nq), v (nv), τ (nv), with
/// optional external wrenches (`n_bodies` entries in body frames, as [`crate::aba()`]): returns
/// `(∂q̈/∂q, ∂q̈/∂v, ∂q̈/∂τ)`, each nv × nv row-major (row: q̈ coordinate, column: the coordinate
/// differentiated), written into `data.ddq_dq`, `data.ddq_dv` and `data.minv` (`∂q̈/∂τ = M⁻¹`).
/// `∂/∂q` is taken along `q ⊕ δ = configuration::integrate(q, δ, 1)`. Also leaves q̈ in
/// `data.ddq`, the RNEA derivatives at q̈ in `data.dtau_dq`, `data.dtau_dv`, and M in `data.m`.
/// Errors with [`crate::Error::Singular`] as ABA does.
pub fn aba_derivatives<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<(&'d [f64], &'d [f64], &'d [f64])> {
    aba(model, data, q, v, tau, f_ext)?;
    inverse_mass_matrix(model, data, q)?;
    let ddq = std::mem::take(&mut data.ddq);
    rnea_derivatives_unchecked(model, data, q, v, &ddq, f_ext);
    data.ddq = ddq;
    minv_products(model, &data.minv, &data.dtau_dq, &data.dtau_dv, &mut data.ddq_dq, &mut data.ddq_dv);
    Ok((&data.ddq_dq, &data.ddq_dv, &data.minv))
}

/// `out_q = −M⁻¹ d_q` and `out_v = −M⁻¹ d_v` (nv × nv, row-major) for `d_q`, `d_v` with the
/// sparsity of the RNEA derivatives: column k is non-zero only in the rows r of the subtree of k's
/// joint (a contiguous range) and of its strict ancestors (the λ chain). With M⁻¹ symmetric, row k
/// of the transposed product is `−Σ_r d[r, k] M⁻¹[r, :]` over those rows only (contiguous axpys of
/// length nv); the results are transposed in place at the end.
pub(crate) fn minv_products(model: &Model, minv: &[f64], d_q: &[f64], d_v: &[f64], out_q: &mut [f64], out_v: &mut [f64]) {
    let nv = model.nv;
    for k in 0..nv {
        let iv = model.joints[model.v_body[k]].idx_v;
        let end = iv + model.subtree_size[iv];
        let (oq, ov) = (&mut out_q[k * nv..(k + 1) * nv], &mut out_v[k * nv..(k + 1) * nv]);
        oq.iter_mut().for_each(|x| *x = 0.0);
        ov.iter_mut().for_each(|x| *x = 0.0);
        let mut axpy = |r: usize| {
            let (cq, cv) = (-d_q[r * nv + k], -d_v[r * nv + k]);
            for ((a, b), m) in oq.iter_mut().zip(ov.iter_mut()).zip(&minv[r * nv..(r + 1) * nv]) {
                *a += cq * m;
                *b += cv * m;
            }
        };
        for r in iv..end {
            axpy(r);
        }
        let mut r = model.parent_dof[iv];
        while r != NO_PARENT {
            axpy(r);
            r = model.parent_dof[r];
        }
    }
    for r in 0..nv {
        for c in r + 1..nv {
            out_q.swap(r * nv + c, c * nv + r);
            out_v.swap(r * nv + c, c * nv + r);
        }
    }
}
