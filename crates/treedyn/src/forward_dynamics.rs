//! Forward dynamics by the joint-space equation: `M(q) q̈ = τ − c̃(q, v)`, solved with a Cholesky
//! factorisation `M = L Lᵀ` (the lecture's `q̈ = M⁻¹(τ − c̃)`), and the inverse mass matrix `M⁻¹`.
//!
//! Steps: CRBA for M, RNEA(q, v, 0) for c̃, Cholesky of M, two triangular solves.

use crate::crba::crba_unchecked;
use crate::data::Data;
use crate::error::{Error, Result};
use crate::kinematics::forward_kinematics_unchecked;
use crate::model::Model;
use crate::rnea::rnea_pass;
use crate::spatial::Force;

/// Joint accelerations q̈ (nv) into `data.ddq` by Cholesky solve of `M q̈ = τ − c̃`; also leaves M in
/// `data.m` and its factor in `data.chol`. Errors with [`Error::Singular`] naming the joint of the
/// first vanishing pivot.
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
    crba_unchecked(model, data);
    let nv = model.nv;
    cholesky(model, &data.m, &mut data.chol)?;
    for k in 0..nv {
        data.ddq[k] = tau[k] - data.tau[k];
    }
    cholesky_solve(nv, &data.chol, &mut data.ddq);
    Ok(&data.ddq)
}

/// The inverse mass matrix M⁻¹(q) (nv × nv, row-major) into `data.minv`; also leaves M in `data.m`.
pub fn inverse_mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    forward_kinematics_unchecked(model, data, q);
    crba_unchecked(model, data);
    let nv = model.nv;
    cholesky(model, &data.m, &mut data.chol)?;
    let mut col = std::mem::take(&mut data.tmp_v);
    for j in 0..nv {
        col.iter_mut().for_each(|x| *x = 0.0);
        col[j] = 1.0;
        cholesky_solve(nv, &data.chol, &mut col);
        for i in 0..nv {
            data.minv[i * nv + j] = col[i];
        }
    }
    data.tmp_v = col;
    Ok(&data.minv)
}

/// Dense Cholesky `M = L Lᵀ` of the row-major nv × nv matrix `m` into `l` (lower triangle).
/// A pivot at or below `1e-14 · M_kk` (relative cancellation) or not finite is reported as singular
/// at the joint owning that coordinate.
pub fn cholesky(model: &Model, m: &[f64], l: &mut [f64]) -> Result<()> {
    let nv = model.nv;
    for i in 0..nv {
        for k in 0..=i {
            let mut s = m[i * nv + k];
            for p in 0..k {
                s -= l[i * nv + p] * l[k * nv + p];
            }
            if i == k {
                let mkk = m[i * nv + i];
                if !(s > 1e-14 * mkk.abs()) || !s.is_finite() {
                    return Err(Error::Singular { joint: model.joints[model.v_body[i]].name.clone(), pivot: s });
                }
                l[i * nv + i] = s.sqrt();
            } else {
                l[i * nv + k] = s / l[k * nv + k];
            }
        }
        for k in i + 1..nv {
            l[i * nv + k] = 0.0;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place (`b` becomes x).
pub fn cholesky_solve(nv: usize, l: &[f64], b: &mut [f64]) {
    for i in 0..nv {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * nv + k] * b[k];
        }
        b[i] = s / l[i * nv + i];
    }
    for i in (0..nv).rev() {
        let mut s = b[i];
        for k in i + 1..nv {
            s -= l[k * nv + i] * b[k];
        }
        b[i] = s / l[i * nv + i];
    }
}
