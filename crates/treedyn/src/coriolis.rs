//! Coriolis matrix `C(q, v)` with `C v = c̃ − g` and `Ṁ − 2C` skew-symmetric (the Christoffel-
//! consistent factorisation).
//!
//! With world-frame Jacobians, `C = Σ_i J_iᵀ (I_i J̇_i + B_i J_i)` where
//! `B_i = ½[(V_i×*) I_i + (I_i V_i)×̄* − I_i (V_i×)]` (Echeandia & Wensing, 2021) and
//! `(f ×̄*) m = m ×* f`. Forward pass: world inertias `I_i`, `B_i`, axes `S_k` and `Ṡ_k = V_i × S_k`.
//! Backward pass: composite sums of `I` and `B` over subtrees; then, for joint k deeper than or equal
//! to joint l: `C_kl = S_kᵀ(I^c_k Ṡ_l + B^c_k S_l)` and `C_lk = S_lᵀ(I^c_k Ṡ_k + B^c_k S_k)`.

use crate::data::Data;
use crate::error::Result;
use crate::jacobian::world_axes;
use crate::kinematics::forward_kinematics_unchecked;
use crate::model::Model;
use crate::spatial::{Mat6, Motion};

/// The Coriolis matrix C(q, v) (nv × nv, row-major) into `data.c`.
pub fn coriolis_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    let nb = model.n_bodies();
    let nv = model.nv;
    forward_kinematics_unchecked(model, data, q);
    world_axes(model, data);
    // forward pass: world twists V_i (kept in data.v), world inertias I_i and B_i per body
    data.v[0] = Motion::ZERO;
    for i in 1..nb {
        let j = &model.joints[i];
        let vj = j.model.motion(&v[j.idx_v..j.idx_v + j.nv()]);
        let vw = data.v[model.parent[i]] + data.o_m[i].act_motion(&vj);
        data.v[i] = vw;
        let iw = model.inertias[i].act(&data.o_m[i]);
        let imat = iw.matrix();
        let h = iw.mul_motion(&vw);
        let b = (Mat6::force_cross(&vw).mul_mat(&imat) + Mat6::force_cross_bar(&h)
            + imat.mul_mat(&Mat6::motion_cross(&vw)) * -1.0)
            * 0.5;
        data.mat6_a[i] = imat;
        data.mat6_b[i] = b;
    }
    // backward pass: composite I^c and B^c over each subtree
    for i in (1..nb).rev() {
        let p = model.parent[i];
        if p > 0 {
            let (ia, ib) = (data.mat6_a[i], data.mat6_b[i]);
            data.mat6_a[p] += ia;
            data.mat6_b[p] += ib;
        }
    }
    data.c.iter_mut().for_each(|x| *x = 0.0);
    for k in 0..nv {
        let bk = model.v_body[k];
        let sk = data.s_world[k];
        let sdk = data.v[bk].cross(&sk);
        let (ic, bc) = (&data.mat6_a[bk], &data.mat6_b[bk]);
        // the same joint and every ancestor joint l
        let mut b = bk;
        while b > 0 {
            let jb = &model.joints[b];
            for l in jb.idx_v..jb.idx_v + jb.nv() {
                let sl = data.s_world[l];
                let sdl = data.v[b].cross(&sl);
                data.c[k * nv + l] = sk.dot(&(ic.mul_motion(&sdl) + bc.mul_motion(&sl)));
                if b != bk {
                    data.c[l * nv + k] = sl.dot(&(ic.mul_motion(&sdk) + bc.mul_motion(&sk)));
                }
            }
            b = model.parent[b];
        }
    }
    Ok(&data.c)
}
