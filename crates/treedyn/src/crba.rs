//! Composite-Rigid-Body Algorithm: the joint-space inertia matrix `M(q)` of `τ = M(q) q̈ + c̃(q, q̇)`
//! (Featherstone, Table 6.2), in world coordinates.
//!
//! Forward pass: world placements, world joint axes `S⁰_k = world_X_i S_k` and world inertias
//! `I⁰_i = world_X_i* I_i`. Backward pass: composite inertias `I^c_p(i) += I^c_i` (a plain sum, the
//! inertias sharing the world frame), and for every joint i and ancestor-or-self joint j,
//! `M_ij = S⁰_jᵀ (I^c_i S⁰_i)`. Working in world coordinates removes the transform of every
//! composite inertia and of every column carried towards the root.

use crate::data::Data;
use crate::error::Result;
use crate::kinematics::joint_placements;
use crate::model::{Model, NO_PARENT};

/// Mass matrix M(q) (nv × nv, row-major, symmetric: both triangles filled) into `data.m`.
/// Also leaves the world-frame composite inertias in `data.ycrb`, the world joint axes in
/// `data.s_world` and the placements in `data.x_up`, `data.o_m`.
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
    // forward pass: world placements, axes and inertias
    for i in 1..nb {
        let j = &model.joints[i];
        data.o_m[i] = data.o_m[model.parent[i]].compose(&data.x_up[i]);
        let o = data.o_m[i];
        for k in 0..j.nv() {
            data.s_world[j.idx_v + k] = o.act_motion(&j.model.s_column(k));
        }
        data.ycrb[i] = model.inertias[i].act(&o);
    }
    // backward pass: M_kl = S⁰_lᵀ I^c_i S⁰_k for every ancestor coordinate l of k (λ chain),
    // then I^c_p += I^c_i
    for i in (1..nb).rev() {
        let ji = &model.joints[i];
        for k in ji.idx_v..ji.idx_v + ji.nv() {
            let f = data.ycrb[i].mul_motion(&data.s_world[k]);
            data.m[k * nv + k] = data.s_world[k].dot(&f) + model.armature[k];
            let mut l = model.parent_dof[k];
            while l != NO_PARENT {
                let mkl = data.s_world[l].dot(&f);
                data.m[k * nv + l] = mkl;
                data.m[l * nv + k] = mkl;
                l = model.parent_dof[l];
            }
        }
        let p = model.parent[i];
        if p > 0 {
            let yi = data.ycrb[i];
            data.ycrb[p] += yi;
        }
    }
}
