//! Composite-Rigid-Body Algorithm: the joint-space inertia matrix `M(q)` of `τ = M(q) q̈ + c̃(q, q̇)`
//! (Featherstone, Table 6.2).
//!
//! Backward pass: composite inertias `I^c_p(i) += X_up[i]* I^c_i X_up[i]⁻¹`; for each joint i,
//! `F = I^c_i S_i`, `M_ii = S_iᵀ F`, then `F` is carried towards the root and `M_ij = S_jᵀ F` for
//! every ancestor joint j. Body-frame coordinates keep the entries of light distal bodies accurate
//! wherever the robot is in the world (a world-frame variant loses ~1e-9 relative on ill-conditioned
//! humanoids).

use crate::data::Data;
use crate::error::Result;
use crate::kinematics::joint_placements;
use crate::model::Model;

/// Mass matrix M(q) (nv × nv, row-major, symmetric: both triangles filled) into `data.m`.
/// Also leaves the composite inertias (body frames) in `data.ycrb` and the joint placements in
/// `data.x_up`.
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    joint_placements(model, data, q);
    crba_unchecked(model, data);
    Ok(&data.m)
}

/// CRBA on the joint placements already in `data.x_up`.
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data) {
    let nb = model.n_bodies();
    let nv = model.nv;
    data.ycrb.copy_from_slice(&model.inertias);
    // backward pass: the columns F = I^c S carried to the root, then I^c_p += X* I^c_i
    for i in (1..nb).rev() {
        let ji = &model.joints[i];
        for k in ji.idx_v..ji.idx_v + ji.nv() {
            let mut f = match ji.model.unit_axis() {
                Some(c) => data.ycrb[i].column(c),
                None => data.ycrb[i].mul_motion(&ji.model.s_column(k - ji.idx_v)),
            };
            // the joint's own block (earlier coordinates of a multi-DoF joint, then the diagonal)
            let mut sf = [0.0; 6];
            ji.model.s_transpose_force(&f, &mut sf);
            for l in ji.idx_v..=k {
                let mkl = sf[l - ji.idx_v];
                data.m[k * nv + l] = mkl;
                data.m[l * nv + k] = mkl;
            }
            data.m[k * nv + k] += model.armature[k];
            let mut b = i;
            while model.parent[b] > 0 {
                f = data.x_up[b].act_force_kind(&f, model.joints[b].up_rotation);
                b = model.parent[b];
                let jb = &model.joints[b];
                jb.model.s_transpose_force(&f, &mut sf);
                for (l, mkl) in (jb.idx_v..jb.idx_v + jb.nv()).zip(sf) {
                    data.m[k * nv + l] = mkl;
                    data.m[l * nv + k] = mkl;
                }
            }
        }
        let p = model.parent[i];
        if p > 0 {
            let yp = data.ycrb[i].act_kind(&data.x_up[i], ji.up_rotation);
            data.ycrb[p] += yp;
        }
    }
}
