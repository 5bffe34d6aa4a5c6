//! Articulated-Body Algorithm: forward dynamics `q̈ = FD(q, v, τ, f_ext)` in O(n)
//! (Featherstone, Table 7.1), in world coordinates.
//!
//! Pass 1 (forward): world placements, axes `S⁰_i`, velocities `V_i = V_p(i) + S⁰_i q̇_i`,
//! velocity-product accelerations `c_i = V_i × S⁰_i q̇_i`, `I^A_i = I⁰_i`,
//! `p^A_i = V_i ×* I⁰_i V_i − f_ext,i`.
//! Pass 2 (backward): `U_i = I^A_i S⁰_i`, `D_i = S⁰_iᵀ U_i`, `u_i = τ_i − S⁰_iᵀ p^A_i`, and the
//! articulated inertia `I^a = I^A − U D⁻¹ Uᵀ` and bias `p^a = p^A + I^a c + U D⁻¹ u` added to the
//! parent's — a plain sum, every quantity sharing the world frame (no 6×6 congruence per joint).
//! Pass 3 (forward): `A'_i = A_p(i) + c_i`, `q̈_i = D⁻¹(u_i − U_iᵀ A'_i)`, `A_i = A'_i + S⁰_i q̈_i`,
//! with `A_0 = −g`.

use crate::data::Data;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::spatial::{Force, Motion, SymSpatial, Vec3};

/// Joint accelerations q̈ (nv) for q (nq), v (nv), τ (nv) into `data.ddq`, with optional external
/// wrenches (`n_bodies` entries, each in its body frame). Errors with [`Error::Singular`] naming the
/// joint whose articulated inertia `D_i` is singular (e.g. a massless leaf body on a moving joint).
/// Leaves world-frame velocities and accelerations in `data.v`, `data.a`, and the placements in
/// `data.x_up`, `data.o_m`.
pub fn aba<'d>(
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
    let nb = model.n_bodies();
    // pass 1 (forward): world placements and axes, velocities, c_i (kept in data.a), I^A and p^A
    data.v[0] = Motion::ZERO;
    for i in 1..nb {
        let j = &model.joints[i];
        let p = model.parent[i];
        let (iq, iv, nvj) = (j.idx_q, j.idx_v, j.nv());
        data.x_up[i] = j.model.child_placement(&j.placement, &q[iq..iq + j.nq()]);
        data.o_m[i] = data.o_m[p].compose(&data.x_up[i]);
        let o = data.o_m[i];
        let mut vj = Motion::ZERO;
        for k in 0..nvj {
            let s = o.act_motion(&j.model.s_column(k));
            data.s_world[iv + k] = s;
            vj += s * v[iv + k];
        }
        data.v[i] = data.v[p] + vj;
        data.a[i] = data.v[i].cross(&vj);
        let inertia = model.inertias[i].act(&o);
        data.ia[i] = SymSpatial::from_inertia(&inertia);
        data.pa[i] = data.v[i].cross_force(&inertia.mul_motion(&data.v[i]));
        if let Some(fe) = f_ext {
            data.pa[i] -= o.act_force(&fe[i]);
        }
    }
    // pass 2 (backward): U, D⁻¹, u, and the articulated inertia and bias handed to the parent
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let ia = data.ia[i];
        let scale = ia.a.0[0][0].abs().max(ia.a.0[1][1].abs()).max(ia.a.0[2][2].abs())
            .max(ia.c.0[0][0].abs()).max(ia.c.0[1][1].abs()).max(ia.c.0[2][2].abs());
        let p = model.parent[i];
        if nvj == 1 {
            // the common case, without the small dense blocks of multi-DoF joints
            let s = data.s_world[iv];
            let uc = ia.mul_motion(&s);
            let dd = s.dot(&uc) + model.armature[iv];
            if !(dd > 1e-12 * scale) {
                return Err(Error::Singular { joint: j.name.clone(), pivot: dd });
            }
            let dinv = 1.0 / dd;
            let ui = tau[iv] - s.dot(&data.pa[i]);
            data.u_cols[iv] = uc;
            data.u[iv] = ui;
            data.d_inv[iv][0] = dinv;
            if p > 0 {
                let mut ia_art = ia;
                ia_art.sub_outer(&uc, &(uc * dinv));
                let pa_art = data.pa[i] + ia_art.mul_motion(&data.a[i]) + uc * (dinv * ui);
                data.ia[p] += ia_art;
                data.pa[p] += pa_art;
            }
            continue;
        }
        let mut d = [[0.0; 6]; 6];
        for k in 0..nvj {
            let uk = ia.mul_motion(&data.s_world[iv + k]);
            data.u_cols[iv + k] = uk;
            data.u[iv + k] = tau[iv + k] - data.s_world[iv + k].dot(&data.pa[i]);
            for l in 0..nvj {
                d[l][k] = data.s_world[iv + l].dot(&uk);
            }
            d[k][k] += model.armature[iv + k];
        }
        let dinv = invert_spd(&d, nvj, scale).map_err(|pivot| Error::Singular { joint: j.name.clone(), pivot })?;
        for k in 0..nvj {
            data.d_inv[iv + k] = dinv[k];
        }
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
            data.ia[p] += ia_art;
            data.pa[p] += pa_art;
        }
    }
    // pass 3 (forward): accelerations A_i and q̈_i = D⁻¹(u − Uᵀ A')
    data.a[0] = Motion { w: Vec3::ZERO, v: -model.gravity };
    for i in 1..nb {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let ap = data.a[model.parent[i]] + data.a[i];
        if nvj == 1 {
            let qdd = data.d_inv[iv][0] * (data.u[iv] - ap.dot(&data.u_cols[iv]));
            data.ddq[iv] = qdd;
            data.a[i] = ap + data.s_world[iv] * qdd;
            continue;
        }
        let mut r = [0.0; 6];
        for k in 0..nvj {
            r[k] = data.u[iv + k] - ap.dot(&data.u_cols[iv + k]);
        }
        let mut acc = ap;
        for k in 0..nvj {
            let qdd: f64 = (0..nvj).map(|l| data.d_inv[iv + k][l] * r[l]).sum();
            data.ddq[iv + k] = qdd;
            acc += data.s_world[iv + k] * qdd;
        }
        data.a[i] = acc;
    }
    Ok(&data.ddq)
}

/// Inverse of the symmetric positive definite `n × n` block `d` (n ≤ 6) by Cholesky; a pivot at or
/// below `1e-12 · scale` (or not finite) is reported as `Err(pivot)`.
fn invert_spd(d: &[[f64; 6]; 6], n: usize, scale: f64) -> std::result::Result<[[f64; 6]; 6], f64> {
    let tol = 1e-12 * scale;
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
