//! Derivatives of a frame's velocity `V = J(q) q̇`: `∂V/∂q` and `∂V/∂q̇ = J`, in the three
//! reference frames of [`ReferenceFrame`].
//!
//! Moving coordinate k by δ (`integrate(q, δ e_k)`) turns the bodies at and below joint k, frame f
//! included, by `exp(J_k δ)` (J_k the local Jacobian column, a twist in f); the bodies of the
//! joints above k move by `exp(−J_k δ)` relative to f. So, with `W_k = Σ_{i above k} J_i q̇_i` the
//! velocity those joints contribute (in f):
//! - local: `∂V/∂q_k = −J_k × W_k`;
//! - world (`V⁰ = Ad(⁰M_f) V`): `∂V⁰/∂q_k = Ad(⁰M_f) (J_k × (V − W_k))`;
//! - local-world-aligned (`[R ω; R v]`): `∂/∂q_k = R ([ω_k × ω; ω_k × v] + ∂V/∂q_k)` per half,
//!   `ω_k` the angular part of J_k.
//!
//! One pass from the frame to the root for the local Jacobian, one along the supporting chain from
//! the root for W; O(depth).

use crate::model::data::Data;
use crate::error::{finite_result, Result};
use crate::algorithms::jacobian::{local_jacobian, ReferenceFrame};
use crate::algorithms::kinematics::chain_placements;
use crate::model::Model;
use crate::spatial::{Motion, Vec3};

/// `(∂V/∂q, ∂V/∂q̇)` (each 6 × nv, row-major, rows [angular; linear]) of the velocity V of frame
/// `frame` at (q (nq), q̇ (nv)), expressed in `reference`, into `data.dv_dq` and `data.j` (the
/// frame Jacobian in that reference). `∂/∂q` is along `integrate(q, δ)`. Columns of joints that do
/// not support the frame are zero. With mimic joints, `(∂V/∂q_tree) G` and `J_tree G` at
/// `(G q + o, G v)` ([`crate::model::mimic`]).
pub fn frame_velocity_derivatives<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    frame: usize,
    reference: ReferenceFrame,
) -> Result<(&'d [f64], &'d [f64])> {
    let f = model.frame(frame)?;
    model.check_q(q)?;
    model.check_v("v", v)?;
    let f = (f.body, f.placement);
    match model.coupling.as_deref() {
        None => tree_derivatives(model, data, q, v, &f, reference),
        Some(c) => data.on_tree(|d, t| {
            c.tree_configuration(q, &mut t.q);
            c.tree_velocity(v, &mut t.v);
            tree_derivatives(model, d, &t.q, &t.v, &f, reference);
            c.reduce_columns(6, &d.dv_dq, &mut t.dv_dq);
            c.reduce_columns(6, &d.j, &mut t.j);
        }),
    }
    finite_result("dV/dq", &data.dv_dq)?;
    Ok((&data.dv_dq, &data.j))
}

/// The derivatives of the tree at (q_tree, v_tree) into `data.dv_dq` and `data.j` (6 × nv_tree).
fn tree_derivatives(model: &Model, data: &mut Data, q: &[f64], v: &[f64], &(body, placement): &(usize, crate::spatial::Transform), reference: ReferenceFrame) {
    let nv = model.nv_tree;
    chain_placements(model, data, q, body);
    let o_mf = data.o_m[body].compose(&placement);
    local_jacobian(model, data, None, body, placement.inverse()); // the chain's x_up from above
    let col = |j: &[f64], k: usize| Motion::from_slice(&[j[k], j[nv + k], j[2 * nv + k], j[3 * nv + k], j[4 * nv + k], j[5 * nv + k]]);
    // the frame's velocity (local), then per joint from the root: W_k and the columns
    let mut vel = Motion::ZERO;
    for &i in &data.chain {
        let jt = &model.joints[i];
        for k in jt.idx_v..jt.idx_v + jt.nv() {
            vel += col(&data.j, k) * v[k];
        }
    }
    data.dv_dq.iter_mut().for_each(|x| *x = 0.0);
    let mut w = Motion::ZERO;
    for c in 0..data.chain.len() {
        let jt = &model.joints[data.chain[c]];
        let mut own = Motion::ZERO;
        for k in jt.idx_v..jt.idx_v + jt.nv() {
            let jk = col(&data.j, k);
            own += jk * v[k];
            let local = w.cross(&jk); // −J_k × W_k
            let d = match reference {
                ReferenceFrame::Local => local,
                ReferenceFrame::World => o_mf.act_motion(&jk.cross(&(vel - w))),
                ReferenceFrame::LocalWorldAligned => {
                    let wk: Vec3 = jk.w;
                    Motion { w: o_mf.rot.mul_vec(&(wk.cross(&vel.w) + local.w)), v: o_mf.rot.mul_vec(&(wk.cross(&vel.v) + local.v)) }
                }
            };
            let arr = d.to_array();
            for r in 0..6 {
                data.dv_dq[r * nv + k] = arr[r];
            }
        }
        w += own;
    }
    // the Jacobian in the requested reference
    if reference != ReferenceFrame::Local {
        for &i in &data.chain {
            let jt = &model.joints[i];
            for k in jt.idx_v..jt.idx_v + jt.nv() {
                let jk = col(&data.j, k);
                let m = match reference {
                    ReferenceFrame::World => o_mf.act_motion(&jk),
                    _ => Motion { w: o_mf.rot.mul_vec(&jk.w), v: o_mf.rot.mul_vec(&jk.v) },
                };
                let arr = m.to_array();
                for r in 0..6 {
                    data.j[r * nv + k] = arr[r];
                }
            }
        }
    }
}
