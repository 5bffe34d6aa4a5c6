//! Coriolis matrix `C(q, v)` with `C v = c̃ − g` and `Ṁ − 2C` skew-symmetric (the Christoffel-
//! consistent factorisation).
//!
//! With world-frame Jacobians, `C = Σ_i J_iᵀ (I_i J̇_i + B_i J_i)` where
//! `B_i = ½[(V_i×*) I_i + (I_i V_i)×̄* − I_i (V_i×)]` (Echeandia & Wensing, 2021) and
//! `(f ×̄*) m = m ×* f`. Since `I (V×) = −((V×*) I)ᵀ`, `B = ½[X + Xᵀ + (I V)×̄*]` with
//! `X = (V×*) I`, one structured 6×6 product per body.
//! Forward pass: world inertias `I_i`, `B_i`, axes `S_k` and `Ṡ_k = V_i × S_k`.
//! Backward pass: composite sums `I^c`, `B^c` over subtrees. Then for coordinate k (joint of body
//! i) and every ancestor-or-self coordinate l: `C_kl = (I^c_i S_k)·Ṡ_l + (B^cᵀ_i S_k)·S_l`, and
//! for strict ancestors `C_lk = S_l·(I^c_i Ṡ_k + B^c_i S_k)`: three 6-vectors per coordinate, two
//! dot products per pair.

use crate::data::Data;
use crate::error::{finite_result, Result};
use crate::jacobian::world_axes;
use crate::kinematics::forward_kinematics_unchecked;
use crate::model::{Model, NO_PARENT};
use crate::spatial::{Force, Inertia, Mat3, Mat6, Motion};

/// `B = ½[X + Xᵀ + (I V)×̄*]` with `X = (V×*) I`, for a rigid inertia and a twist in one frame.
pub(crate) fn coriolis_b(i: &Inertia, vw: &Motion) -> Mat6 {
    let (w, v) = (vw.w, vw.v);
    let hx = i.h.skew(); // H = [h]×, I = [[I_o, H], [Hᵀ, m]]
    let cross_cols = |a: &crate::spatial::Vec3, m: &Mat3| -> Mat3 {
        // a × each column of m
        let c = [a.cross(&m.col(0)), a.cross(&m.col(1)), a.cross(&m.col(2))];
        Mat3([[c[0][0], c[1][0], c[2][0]], [c[0][1], c[1][1], c[2][1]], [c[0][2], c[1][2], c[2][2]]])
    };
    let ht = hx.transpose();
    let wx = w.skew();
    // X = [[ω×I_o + v×Hᵀ, ω×H + m v×], [ω×Hᵀ, m ω×]]
    let x00 = cross_cols(&w, &i.i_o) + cross_cols(&v, &ht);
    let x01 = cross_cols(&w, &hx) + v.skew() * i.mass;
    let x10 = cross_cols(&w, &ht);
    let x11 = wx * i.mass;
    let f = i.mul_motion(vw);
    let (nn, ff) = (f.n.skew(), f.f.skew());
    let mut b = Mat6::ZERO;
    for r in 0..3 {
        for c in 0..3 {
            // X + Xᵀ + F̄, F̄ = [[−[n]×, −[f]×], [−[f]×, 0]]
            b.0[r][c] = 0.5 * (x00.0[r][c] + x00.0[c][r] - nn.0[r][c]);
            b.0[r][c + 3] = 0.5 * (x01.0[r][c] + x10.0[c][r] - ff.0[r][c]);
            b.0[r + 3][c] = 0.5 * (x10.0[r][c] + x01.0[c][r] - ff.0[r][c]);
            b.0[r + 3][c + 3] = 0.5 * (x11.0[r][c] + x11.0[c][r]);
        }
    }
    b
}

/// `b · s` for a motion, as a force, where `b` is a `B` of [`coriolis_b`] or a sum of them: their
/// linear-linear block is exactly zero (`m(ω× + ω×ᵀ) = 0`), so it is skipped.
#[inline]
pub(crate) fn mat6_mul(b: &Mat6, s: &Motion) -> Force {
    let x = s.to_array();
    let mut y = [0.0; 6];
    for (r, yr) in y.iter_mut().enumerate() {
        let n = if r < 3 { 6 } else { 3 };
        *yr = (0..n).map(|c| b.0[r][c] * x[c]).sum();
    }
    Force::from_slice(&y)
}

/// `bᵀ · s` for a motion, as a force, for `b` as in [`mat6_mul`] (the zero block skipped).
#[inline]
pub(crate) fn mat6_tr_mul(b: &Mat6, s: &Motion) -> Force {
    let x = s.to_array();
    let mut y = [0.0; 6];
    for (c, yc) in y.iter_mut().enumerate() {
        let n = if c < 3 { 6 } else { 3 };
        *yc = (0..n).map(|r| b.0[r][c] * x[r]).sum();
    }
    Force::from_slice(&y)
}

/// The Coriolis matrix C(q, v) (nv × nv, row-major) into `data.c`.
pub fn coriolis_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    let nb = model.n_bodies();
    let nv = model.nv;
    forward_kinematics_unchecked(model, data, q);
    world_axes(model, data);
    // forward pass: world twists V_i (data.v), world inertias I_i (data.ycrb) and B_i (data.coriolis_b)
    data.v[0] = Motion::ZERO;
    for i in 1..nb {
        let j = &model.joints[i];
        let mut vw = data.v[model.parent[i]];
        for k in j.idx_v..j.idx_v + j.nv() {
            vw += data.s_world[k] * v[k];
        }
        data.v[i] = vw;
        data.ycrb[i] = model.inertias[i].act(&data.o_m[i]);
        data.coriolis_b[i] = coriolis_b(&data.ycrb[i], &vw);
    }
    // backward pass: composite I^c and B^c over each subtree
    for i in (1..nb).rev() {
        let p = model.parent[i];
        if p > 0 {
            let (yi, bi) = (data.ycrb[i], data.coriolis_b[i]);
            data.ycrb[p] += yi;
            data.coriolis_b[p] += bi;
        }
    }
    data.c.iter_mut().for_each(|x| *x = 0.0);
    for k in 0..nv {
        let bk = model.v_body[k];
        let sk = data.s_world[k];
        let sdk = data.v[bk].cross(&sk);
        let (ic, bc) = (&data.ycrb[bk], &data.coriolis_b[bk]);
        let fk = ic.mul_motion(&sk);
        let gk = mat6_tr_mul(bc, &sk);
        let hk = ic.mul_motion(&sdk) + mat6_mul(bc, &sk);
        // the diagonal, then every ancestor coordinate (λ chain)
        data.c[k * nv + k] = sdk.dot(&fk) + sk.dot(&gk);
        let mut l = model.parent_dof[k];
        while l != NO_PARENT {
            let sl = data.s_world[l];
            let sdl = data.v[model.v_body[l]].cross(&sl);
            data.c[k * nv + l] = sdl.dot(&fk) + sl.dot(&gk);
            data.c[l * nv + k] = sl.dot(&hk);
            l = model.parent_dof[l];
        }
    }
    finite_result("C", &data.c)
}
