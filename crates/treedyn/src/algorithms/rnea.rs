//! Recursive Newton-Euler Algorithm: inverse dynamics `τ = ID(q, v, a, f_ext)`.
//!
//! Forward pass (lecture, eq. of velocity/acceleration propagation):
//! `V_i = X_up[i]⁻¹ V_p(i) + S_i q̇_i`, `A_i = X_up[i]⁻¹ A_p(i) + S_i q̈_i + V_i × S_i q̇_i`,
//! with `A_0 = −g` so that gravity acts on every body.
//! Backward pass: `F_i = I_i A_i + V_i ×* I_i V_i − F_ext,i + Σ_children X* F_j`, `τ_i = S_iᵀ F_i`
//! (plus the armature term `armature_i q̈_i`).
//!
//! The same file holds the lecture's construction of the mass matrix by RNEA columns,
//! `M[:, j] = RNEA(q, 0, e_j)` with gravity off ([`mass_matrix_rnea`]).
//!
//! A model with mimic joints runs the passes on the tree at `(G q + o, G v, G a)` and returns
//! `τ = Gᵀ τ_tree + armature · a` ([`crate::model::mimic`]).

use crate::model::data::Data;
use crate::error::{finite_result, Result};
use crate::model::mimic::Coupling;
use crate::model::Model;
use crate::spatial::{Force, Motion, Vec3};

/// Inverse dynamics τ (nv) for q (nq), v (nv), a (nv), with gravity; result in `data.tau`.
/// Also leaves body velocities, accelerations (gravity included) and wrenches in `data.v`, `data.a`,
/// `data.f`.
pub fn rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<&'d [f64]> {
    model.check_dynamics_args(q, v, "a", a, None)?;
    if let Some(c) = model.coupling.as_deref() {
        return rnea_coupled(model, c, data, q, Some(v), Some(a), None, model.gravity);
    }
    rnea_pass(model, data, q, Some(v), Some(a), None, model.gravity);
    finite_result("tau", &data.tau)
}

/// [`rnea`] with external wrenches `f_ext` (`n_bodies` entries, each `[n; f]` acting on the body,
/// in the body frame).
pub fn rnea_ext<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    f_ext: &[Force],
) -> Result<&'d [f64]> {
    model.check_dynamics_args(q, v, "a", a, Some(f_ext))?;
    if let Some(c) = model.coupling.as_deref() {
        return rnea_coupled(model, c, data, q, Some(v), Some(a), Some(f_ext), model.gravity);
    }
    rnea_pass(model, data, q, Some(v), Some(a), Some(f_ext), model.gravity);
    finite_result("tau", &data.tau)
}

/// Bias forces `c̃(q, v) = RNEA(q, v, 0)` (nv), gravity and optional external wrenches included;
/// result in `data.tau`.
pub fn bias_forces<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d [f64]> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    if let Some(f) = f_ext {
        model.check_f_ext(f)?;
    }
    if let Some(c) = model.coupling.as_deref() {
        return rnea_coupled(model, c, data, q, Some(v), None, f_ext, model.gravity);
    }
    rnea_pass(model, data, q, Some(v), None, f_ext, model.gravity);
    finite_result("tau", &data.tau)
}

/// Generalised gravity `g(q) = RNEA(q, 0, 0)` (nv); result in `data.tau`.
pub fn gravity_forces<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    if let Some(c) = model.coupling.as_deref() {
        return rnea_coupled(model, c, data, q, None, None, None, model.gravity);
    }
    rnea_pass(model, data, q, None, None, None, model.gravity);
    finite_result("tau", &data.tau)
}

/// Mass matrix by the lecture's RNEA columns: `M[:, j] = RNEA(q, 0, e_j)` with gravity off.
/// O(n²) RNEA passes' worth of work; for checking [`crate::crba()`]. Result in `data.m` (nv × nv,
/// row-major).
pub fn mass_matrix_rnea<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    let nv = model.nv;
    let mut e = std::mem::take(&mut data.tmp_v);
    e.iter_mut().for_each(|x| *x = 0.0);
    for j in 0..nv {
        e[j] = 1.0;
        match model.coupling.as_deref() {
            None => rnea_pass(model, data, q, None, Some(&e), None, Vec3::ZERO),
            // M[:, j] = Gᵀ RNEA_tree(q_tree, 0, G e_j) + armature_j e_j
            Some(c) => {
                let _ = rnea_coupled(model, c, data, q, None, Some(&e[..nv]), None, Vec3::ZERO);
            }
        }
        e[j] = 0.0;
        for r in 0..nv {
            data.m[r * nv + j] = data.tau[r];
        }
    }
    data.tmp_v = e;
    finite_result("M", &data.m)
}

/// RNEA of a model with mimic joints (arguments checked, in the model's coordinates): the passes
/// on the tree at `(G q + o, G v, G a)` (`None`: zero), then `τ = Gᵀ τ_tree + armature · a` into
/// `data.tau`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn rnea_coupled<'d>(
    model: &Model,
    c: &Coupling,
    data: &'d mut Data,
    q: &[f64],
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    f_ext: Option<&[Force]>,
    gravity: Vec3,
) -> Result<&'d [f64]> {
    data.on_tree(|d, t| {
        c.tree_configuration(q, &mut t.q);
        if let Some(v) = v {
            c.tree_velocity(v, &mut t.v);
        }
        if let Some(a) = a {
            c.tree_velocity(a, &mut t.a);
        }
        rnea_pass(model, d, &t.q, v.map(|_| &t.v[..]), a.map(|_| &t.a[..]), f_ext, gravity);
        c.reduce_forces(&d.tau, &mut t.tau);
        if let Some(a) = a {
            for (k, x) in t.tau.iter_mut().enumerate() {
                *x += model.armature[k] * a[k];
            }
        }
    });
    finite_result("tau", &data.tau)
}

/// The two passes of RNEA without argument checks, on the tree (q: nq_tree, v and a: nv_tree; τ
/// into `data.tau`, nv_tree); `None` means zero for v and a.
pub(crate) fn rnea_pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    f_ext: Option<&[Force]>,
    gravity: Vec3,
) {
    let nb = model.n_bodies();
    let armature = model.tree_armature();
    crate::simd::trig::joint_sin_cos(model, q, &mut data.sin_q, &mut data.cos_q);
    data.v[0] = Motion::ZERO;
    data.a[0] = Motion { w: Vec3::ZERO, v: -gravity };
    // forward pass: body velocities V_i and accelerations A_i, then the body wrench I A + V ×* I V
    for i in 1..nb {
        let j = &model.joints[i];
        let p = model.parent[i];
        let (iv, nv) = (j.idx_v, j.nv());
        data.set_x_up(model, i, q);
        let x = data.x_up[i];
        let inertia = &model.inertias[i];
        match v {
            Some(v) => {
                let vj = j.model.motion(&v[iv..iv + nv]);
                data.v[i] = x.inv_act_motion_kind(&data.v[p], j.up_rotation) + vj;
                data.a[i] = x.inv_act_motion_kind(&data.a[p], j.up_rotation) + data.v[i].cross(&vj);
            }
            None => {
                data.v[i] = Motion::ZERO;
                data.a[i] = x.inv_act_motion_kind(&data.a[p], j.up_rotation);
            }
        }
        if let Some(a) = a {
            data.a[i] += j.model.motion(&a[iv..iv + nv]);
        }
        let vi = data.v[i];
        data.f[i] = inertia.mul_motion(&data.a[i]) + vi.cross_force(&inertia.mul_motion(&vi));
        if let Some(fe) = f_ext {
            data.f[i] -= fe[i];
        }
    }
    // backward pass: τ_i = S_iᵀ F_i, and F_i carried to the parent
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        j.model.s_transpose_force(&data.f[i], &mut data.tau[iv..iv + nvj]);
        if let Some(a) = a {
            for k in iv..iv + nvj {
                data.tau[k] += armature[k] * a[k];
            }
        }
        let p = model.parent[i];
        if p > 0 {
            let fp = data.x_up[i].act_force_kind(&data.f[i], j.up_rotation);
            data.f[p] += fp;
        }
    }
}
