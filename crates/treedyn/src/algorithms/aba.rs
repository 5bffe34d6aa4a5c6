//! Articulated-Body Algorithm: forward dynamics `q̈ = FD(q, v, τ, f_ext)` in O(n)
//! (Featherstone, Table 7.1).
//!
//! Body-frame coordinates throughout: articulated inertias stay expressed about each body's own
//! origin, which keeps light distal bodies accurate wherever the robot is in the world.
//!
//! Pass 1 (forward): velocities `V_i`, velocity-product accelerations `c_i = V_i × S_i q̇_i`,
//! `I^A_i = I_i`, `p^A_i = V_i ×* I_i V_i − f_ext,i`.
//! Pass 2 (backward): `U_i = I^A_i S_i`, `D_i = S_iᵀ U_i`, `u_i = τ_i − S_iᵀ p^A_i`, and the
//! articulated inertia `I^a = I^A − U D⁻¹ Uᵀ`, bias `p^a = p^A + I^a c + U D⁻¹ u` passed to the parent.
//! Pass 3 (forward): `A'_i = X_up[i]⁻¹ A_p(i) + c_i`, `q̈_i = D⁻¹(u_i − U_iᵀ A'_i)`,
//! `A_i = A'_i + S_i q̈_i`, with `A_0 = −g`.
//!
//! **Mimic joints.** The recursion eliminates one joint at a time, from the leaves, through the
//! articulated inertia it hands its parent: a coupling between two branches (a gripper's fingers
//! following one drive) has no place in it. For a model with mimic joints, `aba` therefore solves
//! the joint-space equation `M q̈ = τ − c̃` in the independent coordinates, with
//! `M = Gᵀ M_tree G + diag(armature)` from CRBA on the tree, `c̃ = Gᵀ c̃_tree` from RNEA on the tree
//! and a dense Cholesky factorisation (see [`crate::model::mimic`] and
//! [`crate::forward_dynamics_crba`], which it then is).

use crate::model::data::Data;
use crate::error::{finite_result, Error, Result};
use crate::model::Model;
use crate::spatial::{Force, Motion, SymSpatial, Vec3};

/// Joint accelerations q̈ (nv) for q (nq), v (nv), τ (nv) into `data.ddq`, with optional external
/// wrenches (`n_bodies` entries in body frames). Errors with [`Error::Singular`] naming the joint
/// whose articulated inertia `D_i` is singular (e.g. a massless leaf body on a moving joint). For
/// a model with mimic joints, q̈ solves `M q̈ = τ − c̃` with the reduced M and c̃ and a dense
/// Cholesky factorisation (the module documentation), leaving c̃ in `data.tau`, M in `data.m` and
/// its factor L (`M = L Lᵀ`) in `data.ltdl`; a singular M names the joint of the first vanishing
/// pivot.
pub fn aba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d [f64]> {
    model.check_dynamics_args(q, v, "tau", tau, f_ext)?;
    if let Some(c) = model.coupling.as_deref() {
        return crate::algorithms::forward_dynamics::forward_dynamics_coupled(model, c, data, q, v, tau, f_ext);
    }
    let nb = model.n_bodies();
    crate::simd::trig::joint_sin_cos(model, q, &mut data.sin_q, &mut data.cos_q);
    // pass 1 (forward): velocities, bias accelerations c_i (kept in data.a), I^A and p^A
    data.v[0] = Motion::ZERO;
    for i in 1..nb {
        let j = &model.joints[i];
        let p = model.parent[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        data.set_x_up(model, i, q);
        let vj = j.model.motion(&v[iv..iv + nvj]);
        data.v[i] = data.x_up[i].inv_act_motion_kind(&data.v[p], j.up_rotation) + vj;
        data.a[i] = data.v[i].cross(&vj);
        let inertia = &model.inertias[i];
        data.ia[i] = SymSpatial::from_inertia(inertia);
        data.pa[i] = data.v[i].cross_force(&inertia.mul_motion(&data.v[i]));
        if let Some(fe) = f_ext {
            data.pa[i] -= fe[i];
        }
    }
    // pass 2 (backward): U, D⁻¹, u, and the articulated inertia and bias handed to the parent
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let ia = data.ia[i];
        let scale = ia.diagonal_scale();
        let p = model.parent[i];
        if nvj == 1 {
            // the common case: U = I^A S is a column of I^A for axis-aligned joints
            let (uc, s_pa, dd) = match j.model.unit_axis() {
                Some(k) => {
                    let uc = ia.column(k);
                    (uc, data.pa[i].to_array()[k], uc.to_array()[k])
                }
                None => {
                    let s = j.model.s_column(0);
                    let uc = ia.mul_motion(&s);
                    (uc, s.dot(&data.pa[i]), s.dot(&uc))
                }
            };
            let dd = dd + model.armature[iv];
            if !(dd > pivot_tolerance(scale)) {
                return Err(Error::Singular { joint: j.name.clone(), pivot: dd });
            }
            let dinv = 1.0 / dd;
            let ui = tau[iv] - s_pa;
            data.u_cols[iv] = uc;
            data.u[iv] = ui;
            data.d_inv[iv][0] = dinv;
            if p > 0 {
                let mut ia_art = ia;
                ia_art.sub_outer(&uc, &(uc * dinv));
                let pa_art = data.pa[i] + ia_art.mul_motion(&data.a[i]) + uc * (dinv * ui);
                let x = data.x_up[i];
                data.ia[p] += ia_art.act_kind(&x, j.up_rotation);
                data.pa[p] += x.act_force_kind(&pa_art, j.up_rotation);
            }
            continue;
        }
        let mut sf = [0.0; 6];
        j.model.s_transpose_force(&data.pa[i], &mut sf);
        for k in 0..nvj {
            data.u[iv + k] = tau[iv + k] - sf[k];
        }
        joint_block(model, j, &ia, &mut data.u_cols[iv..iv + nvj], &mut data.d_inv[iv..iv + nvj])?;
        let mut dinv = [[0.0; 6]; 6];
        dinv[..nvj].copy_from_slice(&data.d_inv[iv..iv + nvj]);
        if p > 0 {
            // I^a = I^A − U D⁻¹ Uᵀ,  p^a = p^A + I^a c + U D⁻¹ u
            let mut ia_art = ia;
            let mut pa_art = data.pa[i];
            for k in 0..nvj {
                let mut g = Force::ZERO;
                let mut du = 0.0;
                for l in 0..nvj {
                    g += data.u_cols[iv + l] * dinv[k][l];
                    du += dinv[k][l] * data.u[iv + l];
                }
                ia_art.sub_outer(&data.u_cols[iv + k], &g);
                pa_art += data.u_cols[iv + k] * du;
            }
            pa_art += ia_art.mul_motion(&data.a[i]);
            let x = data.x_up[i];
            data.ia[p] += ia_art.act_kind(&x, j.up_rotation);
            data.pa[p] += x.act_force_kind(&pa_art, j.up_rotation);
        }
    }
    // pass 3 (forward): accelerations A_i and q̈_i = D⁻¹(u − Uᵀ A')
    data.a[0] = Motion { w: Vec3::ZERO, v: -model.gravity };
    for i in 1..nb {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let ap = data.x_up[i].inv_act_motion_kind(&data.a[model.parent[i]], j.up_rotation) + data.a[i];
        if nvj == 1 {
            let qdd = data.d_inv[iv][0] * (data.u[iv] - ap.dot(&data.u_cols[iv]));
            data.ddq[iv] = qdd;
            data.a[i] = ap + j.model.motion(&[qdd]);
            continue;
        }
        let mut r = [0.0; 6];
        for k in 0..nvj {
            r[k] = data.u[iv + k] - ap.dot(&data.u_cols[iv + k]);
        }
        for k in 0..nvj {
            data.ddq[iv + k] = (0..nvj).map(|l| data.d_inv[iv + k][l] * r[l]).sum();
        }
        data.a[i] = ap + j.model.motion(&data.ddq[iv..iv + nvj]);
    }
    finite_result("ddq", &data.ddq)
}

/// The articulated block of a multi-DoF joint: `U = I^A S` into `u_cols` (one per coordinate),
/// and `D⁻¹ = (Sᵀ U + armature)⁻¹` (rows into `d_inv`), armature from `model` at `iv..`.
pub(crate) fn joint_block(
    model: &Model,
    j: &crate::model::Joint,
    ia: &SymSpatial,
    u_cols: &mut [Force],
    d_inv: &mut [[f64; 6]],
) -> Result<()> {
    let (iv, nvj) = (j.idx_v, j.nv());
    let mut d = [[0.0; 6]; 6];
    for k in 0..nvj {
        let uk = u_column(&j.model, ia, k);
        u_cols[k] = uk;
        let mut col = [0.0; 6];
        j.model.s_transpose_force(&uk, &mut col);
        for l in 0..nvj {
            d[l][k] = col[l];
        }
        d[k][k] += model.armature[iv + k];
    }
    let dinv = invert_spd(&d, nvj, ia.diagonal_scale()).map_err(|pivot| Error::Singular { joint: j.name.clone(), pivot })?;
    d_inv[..nvj].copy_from_slice(&dinv[..nvj]);
    Ok(())
}

/// Column `k` of `U = I^A S` for a multi-DoF joint: a column of `I^A` where S's column is a unit
/// vector (free-flyer, ball joint), else the product.
#[inline(always)]
pub(crate) fn u_column(joint: &crate::joints::JointModel, ia: &SymSpatial, k: usize) -> Force {
    match joint.unit_column(k) {
        Some(c) => ia.column(c),
        None => ia.mul_motion(&joint.s_column(k)),
    }
}

/// The smallest articulated pivot `D` accepted for an articulated inertia of diagonal scale
/// `scale`: `1e-12 · scale`, and never below the smallest normal f64, so that `1/D` stays finite
/// (a subnormal pivot, from a body with a 1e-321 kg m² inertia say, made ABA return NaN).
#[inline(always)]
pub(crate) fn pivot_tolerance(scale: f64) -> f64 {
    (1e-12 * scale).max(f64::MIN_POSITIVE)
}

/// Inverse of the symmetric positive definite `n × n` block `d` (n ≤ 6) by Cholesky; a pivot at or
/// below [`pivot_tolerance`] (or not finite) is reported as `Err(pivot)`.
pub(crate) fn invert_spd(d: &[[f64; 6]; 6], n: usize, scale: f64) -> std::result::Result<[[f64; 6]; 6], f64> {
    let tol = pivot_tolerance(scale);
    if n == 1 {
        let p = d[0][0];
        if !(p > tol) {
            return Err(p);
        }
        let mut r = [[0.0; 6]; 6];
        r[0][0] = 1.0 / p;
        return Ok(r);
    }
    let mut l = [[0.0; 6]; 6];
    for i in 0..n {
        for k in 0..=i {
            let s: f64 = d[i][k] - (0..k).map(|m| l[i][m] * l[k][m]).sum::<f64>();
            if i == k {
                if !(s > tol) {
                    return Err(s);
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][k] = s / l[k][k];
            }
        }
    }
    // inverse of L, then D⁻¹ = L⁻ᵀ L⁻¹
    let mut li = [[0.0; 6]; 6];
    for i in 0..n {
        li[i][i] = 1.0 / l[i][i];
        for k in 0..i {
            let s: f64 = (k..i).map(|m| l[i][m] * li[m][k]).sum();
            li[i][k] = -s / l[i][i];
        }
    }
    let mut r = [[0.0; 6]; 6];
    for i in 0..n {
        for k in 0..n {
            r[i][k] = (i.max(k)..n).map(|m| li[m][i] * li[m][k]).sum();
        }
    }
    Ok(r)
}
