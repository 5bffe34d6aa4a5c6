//! The inverse of the joint-space inertia matrix, `M⁻¹(q)`, by the articulated-body recursion
//! (Carpentier, "Analytical inverse of the joint space inertia matrix", 2018).
//!
//! Column j of M⁻¹ is the acceleration of ABA under a unit torque at coordinate j with zero velocity
//! and no gravity. The recursion runs ABA for all columns at once, exploiting that the bias forces
//! of body i are non-zero only for the columns of its subtree (a contiguous range in depth-first
//! order) and that M⁻¹ is symmetric:
//! Pass 1 (backward): `U_i = I^A_i S_i`, `D_i = S_iᵀ U_i`, `u_i[c] = δ_ic − S_iᵀ P_i[c]` for the
//! subtree columns c, `I^A_p += X*(I^A_i − U D⁻¹ Uᵀ)`, `P_p[c] += X*(P_i[c] + U D⁻¹ u_i[c])`.
//! Pass 2 (forward, world coordinates so that no column is transformed): for the columns c ≥ i
//! only, `M⁻¹[i, c] = D⁻¹(u_i[c] − U⁰_iᵀ A_p[c])`, `A_i[c] = A_p[c] + S⁰_i M⁻¹[i, c]`; then the
//! lower triangle is mirrored.

use crate::aba::joint_block;
use crate::data::Data;
use crate::error::{finite_result, Error, Result};
use crate::kinematics::joint_placements;
use crate::model::Model;
use crate::spatial::{Force, Motion, SymSpatial};

/// The inverse mass matrix M⁻¹(q) (nv × nv, row-major, symmetric) into `data.minv`. Errors with
/// [`Error::Singular`] naming the joint whose articulated inertia is singular. Leaves the
/// placements in `data.x_up` and `data.o_m`.
pub fn inverse_mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    joint_placements(model, data, q);
    let nb = model.n_bodies();
    let nv = model.nv;
    if data.minv_p.len() != nb * nv {
        data.minv_p.resize(nb * nv, Force::ZERO);
        data.minv_a.resize(nb * nv, Motion::ZERO);
    }
    for i in 1..nb {
        data.ia[i] = SymSpatial::from_inertia(&model.inertias[i]);
        let iv = model.joints[i].idx_v;
        for c in iv..iv + model.subtree_size[iv] {
            data.minv_p[i * nv + c] = Force::ZERO;
        }
    }
    // pass 1 (backward): U, D⁻¹, the subtree rows u_i (kept in data.minv), I^A and P to the parent
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let cols = iv..iv + model.subtree_size[iv];
        let ia = data.ia[i];
        let scale = ia.diagonal_scale();
        let mut sp = [0.0; 6];
        if nvj == 1 {
            let (uc, dd) = match j.model.unit_axis() {
                Some(a) => {
                    let uc = ia.column(a);
                    (uc, uc.to_array()[a])
                }
                None => {
                    let uc = ia.mul_motion(&j.model.s_column(0));
                    (uc, j.model.s_column(0).dot(&uc))
                }
            };
            let dd = dd + model.armature[iv];
            if !(dd > crate::aba::pivot_tolerance(scale)) {
                return Err(Error::Singular { joint: j.name.clone(), pivot: dd });
            }
            let dinv = 1.0 / dd;
            data.u_cols[iv] = uc;
            data.d_inv[iv][0] = dinv;
            let x = data.x_up[i];
            let p = model.parent[i];
            for c in cols {
                j.model.s_transpose_force(&data.minv_p[i * nv + c], &mut sp);
                let u = if iv == c { 1.0 } else { 0.0 } - sp[0];
                data.minv[iv * nv + c] = u;
                if p > 0 {
                    let f = data.minv_p[i * nv + c] + uc * (dinv * u);
                    data.minv_p[p * nv + c] += x.act_force_kind(&f, j.up_rotation);
                }
            }
            if p > 0 {
                let mut ia_art = ia;
                ia_art.sub_outer(&uc, &(uc * dinv));
                data.ia[p] += ia_art.act_kind(&x, j.up_rotation);
            }
            continue;
        }
        joint_block(model, j, &ia, &mut data.u_cols[iv..iv + nvj], &mut data.d_inv[iv..iv + nvj])?;
        let mut dinv = [[0.0; 6]; 6];
        dinv[..nvj].copy_from_slice(&data.d_inv[iv..iv + nvj]);
        for c in cols.clone() {
            j.model.s_transpose_force(&data.minv_p[i * nv + c], &mut sp);
            for k in 0..nvj {
                data.minv[(iv + k) * nv + c] = if iv + k == c { 1.0 } else { 0.0 } - sp[k];
            }
        }
        let p = model.parent[i];
        if p > 0 {
            let mut ia_art = ia;
            for k in 0..nvj {
                let mut g = Force::ZERO;
                for l in 0..nvj {
                    g += data.u_cols[iv + l] * dinv[k][l];
                }
                ia_art.sub_outer(&data.u_cols[iv + k], &g);
            }
            let x = data.x_up[i];
            data.ia[p] += ia_art.act_kind(&x, j.up_rotation);
            for c in cols {
                let mut f = data.minv_p[i * nv + c];
                for k in 0..nvj {
                    let du: f64 = (0..nvj).map(|l| dinv[k][l] * data.minv[(iv + l) * nv + c]).sum();
                    f += data.u_cols[iv + k] * du;
                }
                data.minv_p[p * nv + c] += x.act_force_kind(&f, j.up_rotation);
            }
        }
    }
    // pass 2 (forward), in world coordinates (no transform per column): rows of M⁻¹ on and above
    // the diagonal, with the accelerations A_i[c] accumulated along the tree
    for i in 1..nb {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let p = model.parent[i];
        let sub_end = iv + model.subtree_size[iv];
        data.o_m[i] = data.o_m[p].compose(&data.x_up[i]);
        let o = data.o_m[i];
        let mut uw = [Force::ZERO; 6];
        let mut sw = [Motion::ZERO; 6];
        for k in 0..nvj {
            uw[k] = o.act_force(&data.u_cols[iv + k]);
            sw[k] = o.act_motion(&j.model.s_column(k));
        }
        if nvj == 1 {
            // the common case, without the small dense blocks of multi-DoF joints
            let dinv = data.d_inv[iv][0];
            for c in iv..nv {
                let ap = if p > 0 { data.minv_a[p * nv + c] } else { Motion::ZERO };
                let u = if c < sub_end { data.minv[iv * nv + c] } else { 0.0 };
                let m = dinv * (u - ap.dot(&uw[0]));
                data.minv[iv * nv + c] = m;
                data.minv_a[i * nv + c] = ap + sw[0] * m;
            }
            continue;
        }
        for c in iv..nv {
            let ap = if p > 0 { data.minv_a[p * nv + c] } else { Motion::ZERO };
            let mut r = [0.0; 6];
            for k in 0..nvj {
                let u = if c < sub_end { data.minv[(iv + k) * nv + c] } else { 0.0 };
                r[k] = u - ap.dot(&uw[k]);
            }
            let mut acc = ap;
            for k in 0..nvj {
                let m: f64 = (0..nvj).map(|l| data.d_inv[iv + k][l] * r[l]).sum();
                data.minv[(iv + k) * nv + c] = m;
                acc += sw[k] * m;
            }
            data.minv_a[i * nv + c] = acc;
        }
    }
    for r in 0..nv {
        for c in r + 1..nv {
            data.minv[c * nv + r] = data.minv[r * nv + c];
        }
    }
    finite_result("Minv", &data.minv)
}
