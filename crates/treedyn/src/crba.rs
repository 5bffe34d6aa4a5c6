//! Composite-Rigid-Body Algorithm: the joint-space inertia matrix `M(q)` of `τ = M(q) q̈ + c̃(q, q̇)`.
//!
//! Backward pass: composite inertias `I^c_p(i) += X_up[i]* I^c_i X_up[i]⁻¹`; for each joint i,
//! `F = I^c_i S_i`, `M_ii = S_iᵀ F`, then `F` is carried towards the root and `M_ij = S_jᵀ F` for
//! every ancestor joint j (Featherstone, Table 6.2).

use crate::data::Data;
use crate::error::Result;
use crate::kinematics::forward_kinematics_unchecked;
use crate::model::Model;

/// Mass matrix M(q) (nv × nv, row-major, symmetric: both triangles filled) into `data.m`.
/// Also leaves the composite inertias in `data.ycrb` and the kinematics in `data.x_up`, `data.o_m`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    forward_kinematics_unchecked(model, data, q);
    crba_unchecked(model, data);
    Ok(&data.m)
}

/// The backward pass of CRBA on the kinematics already in `data.x_up`.
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data) {
    let nb = model.n_bodies();
    let nv = model.nv;
    data.ycrb.copy_from_slice(&model.inertias);
    // backward pass: composite inertias and the columns F = I^c S carried to the root
    for i in (1..nb).rev() {
        let ji = &model.joints[i];
        for k in 0..ji.nv() {
            let row = ji.idx_v + k;
            let mut f = data.ycrb[i].mul_motion(&ji.model.s_column(k));
            for l in 0..=k {
                let mij = ji.model.s_column(l).dot(&f);
                data.m[row * nv + ji.idx_v + l] = mij;
                data.m[(ji.idx_v + l) * nv + row] = mij;
            }
            let mut b = i;
            while model.parent[b] > 0 {
                f = data.x_up[b].act_force(&f);
                b = model.parent[b];
                let jb = &model.joints[b];
                for l in 0..jb.nv() {
                    let col = jb.idx_v + l;
                    let mij = jb.model.s_column(l).dot(&f);
                    data.m[row * nv + col] = mij;
                    data.m[col * nv + row] = mij;
                }
            }
        }
        for k in ji.idx_v..ji.idx_v + ji.nv() {
            data.m[k * nv + k] += model.armature[k];
        }
        let p = model.parent[i];
        if p > 0 {
            let yp = data.ycrb[i].act(&data.x_up[i]);
            data.ycrb[p] += yp;
        }
    }
}
