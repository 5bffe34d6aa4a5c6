//! Jacobians: the body Jacobian `J_i` of the lecture (`V_i = J_i q̇`, body frame) and frame
//! Jacobians in three expressions.
//!
//! Local frame (and the body Jacobian): one pass from the frame's body up to the root carrying the
//! placement `f_M_i` of each supporting body in the frame; column k of joint i is `f_X_i S_k`. No
//! world placement is needed. World and local-world-aligned: forward pass along the supporting
//! chain (root to the frame's body) for the world placements and world-frame axes
//! `S⁰_k = world_X_i S_k`, then each column is expressed in the requested frame. O(depth), not O(n).

use crate::model::data::Data;
use crate::error::{finite_result, Result};
use crate::algorithms::kinematics::chain_placements;
use crate::model::Model;
use crate::spatial::{Motion, Transform};

/// In which frame a Jacobian (or a velocity) is expressed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// The frame itself (origin and axes of the frame): `V = J q̇` is the frame's body twist.
    Local,
    /// The world frame: spatial twist with the world origin as reference point.
    World,
    /// Origin at the frame, axes of the world: `[ω; ṗ]` of the frame origin in world axes.
    LocalWorldAligned,
}

/// The world-frame joint axes `data.s_world` (one per coordinate of v) from the body placements
/// in `data.o_m`.
#[inline(always)]
pub(crate) fn world_axes(model: &Model, data: &mut Data) {
    for i in 1..model.n_bodies() {
        let j = &model.joints[i];
        for k in 0..j.nv() {
            data.s_world[j.idx_v + k] = j.model.s_column_in(k, &data.o_m[i]);
        }
    }
}

/// Jacobian (6 × nv, row-major, rows [angular; linear]) of frame `frame` at q into `data.j`. With
/// mimic joints, `J = J_tree G`: a mimic joint's column adds `multiplier ×` its own to its
/// primary's ([`crate::model::mimic`]).
pub fn frame_jacobian<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    frame: usize,
    reference: ReferenceFrame,
) -> Result<&'d [f64]> {
    let f = model.frame(frame)?;
    model.check_q(q)?;
    if let Some(c) = model.coupling.as_deref() {
        return frame_jacobian_coupled(model, c, data, q, f.body, f.placement, reference);
    }
    if reference == ReferenceFrame::Local {
        // only the supporting joints' columns can be non-finite: checked as they are written
        if local_jacobian(model, data, Some(q), f.body, f.placement.inverse()) {
            return Ok(&data.j);
        }
    } else {
        chain_kinematics(model, data, q, f.body);
        let o_mf = data.o_m[f.body].compose(&f.placement);
        jacobian_from_axes(model, data, f.body, &o_mf, reference == ReferenceFrame::World);
    }
    finite_result("J", &data.j)
}

/// [`frame_jacobian`] of a model with mimic joints (arguments checked): the tree's at
/// `q_tree = G q + o`, times G. Out of line, so that the code of models without mimic joints stays
/// as it was.
#[inline(never)]
fn frame_jacobian_coupled<'d>(
    model: &Model,
    c: &crate::model::mimic::Coupling,
    data: &'d mut Data,
    q: &[f64],
    body: usize,
    placement: Transform,
    reference: ReferenceFrame,
) -> Result<&'d [f64]> {
    data.on_tree(|d, t| {
        c.tree_configuration(q, &mut t.q);
        tree_frame_jacobian(model, d, &t.q, body, &placement, reference);
        c.reduce_columns(6, &d.j, &mut t.j);
    });
    finite_result("J", &data.j)
}

/// The tree's Jacobian (6 × nv_tree into `data.j`) of the frame at `placement` on `body`, at
/// q_tree (unchecked).
fn tree_frame_jacobian(model: &Model, data: &mut Data, q: &[f64], body: usize, placement: &Transform, reference: ReferenceFrame) {
    if reference == ReferenceFrame::Local {
        local_jacobian(model, data, Some(q), body, placement.inverse());
    } else {
        chain_kinematics(model, data, q, body);
        let o_mf = data.o_m[body].compose(placement);
        jacobian_from_axes(model, data, body, &o_mf, reference == ReferenceFrame::World);
    }
}

/// The lecture's body Jacobian `J_i` of body `body` (6 × nv, body frame, `V_i = J_i q̇`) into
/// `data.j` (with mimic joints `J_tree G`, as [`frame_jacobian`]).
pub fn body_jacobian<'d>(model: &Model, data: &'d mut Data, q: &[f64], body: usize) -> Result<&'d [f64]> {
    if body >= model.n_bodies() {
        return Err(crate::Error::InvalidArgument {
            argument: "body".into(),
            message: format!("index {body} out of range (the model has {} bodies)", model.n_bodies()),
        });
    }
    model.check_q(q)?;
    if let Some(c) = model.coupling.as_deref() {
        data.on_tree(|d, t| {
            c.tree_configuration(q, &mut t.q);
            local_jacobian(model, d, Some(&t.q), body, Transform::IDENTITY);
            c.reduce_columns(6, &d.j, &mut t.j);
        });
        return finite_result("J", &data.j);
    }
    if local_jacobian(model, data, Some(q), body, Transform::IDENTITY) {
        return Ok(&data.j);
    }
    finite_result("J", &data.j)
}

/// Jacobian in a frame f rigidly attached to `body`, with `f_m_body` the body's placement in f,
/// into `data.j` (6 × nv_tree: the tree's columns). With `Some(q)` (unchecked) the joint placements are computed from q into
/// `data.x_up` of the supporting bodies but the child of the root (`data.o_m` is not touched); with
/// `None` they are read from `data.x_up`, which must hold the supporting chain's (e.g. after
/// `chain_placements`). Returns whether every entry of J is finite.
// (always inlined: with the callers of models with mimic joints the compiler stopped inlining it
// into frame_jacobian, which made the local Jacobian 3-7 % slower)
#[inline(always)]
pub(crate) fn local_jacobian(model: &Model, data: &mut Data, q: Option<&[f64]>, body: usize, f_m_body: Transform) -> bool {
    let nv = model.nv_tree;
    data.j.iter_mut().for_each(|x| *x = 0.0);
    if let Some(q) = q {
        crate::simd::trig::chain_sin_cos(model, body, q, &mut data.sin_q, &mut data.cos_q);
    }
    let mut nonfinite = 0.0; // x · 0 summed over the entries written: 0 unless one is inf or NaN
    // backward pass (frame to root): f_M_i, and the columns f_X_i S_i of each supporting joint
    let mut f_m_i = f_m_body;
    let mut i = body;
    while i > 0 {
        let j = &model.joints[i];
        for k in 0..j.nv() {
            let m = j.model.s_column_in(k, &f_m_i);
            let arr = m.to_array();
            let col = j.idx_v + k;
            for r in 0..6 {
                data.j[r * nv + col] = arr[r];
                nonfinite += arr[r] * 0.0;
            }
        }
        let p = model.parent[i];
        if p == 0 {
            break; // the root's placement in f is not needed
        }
        let x_up = match q {
            Some(q) => data.set_x_up(model, i, q),
            None => data.x_up[i],
        };
        f_m_i = f_m_i.compose_inverse(&x_up); // f_M_parent = f_M_i · (parent_M_i)⁻¹
        i = p;
    }
    nonfinite == 0.0
}

/// Placements and world axes of the bodies supporting `body` (root first) into `data.x_up`,
/// `data.o_m`, `data.s_world`; other bodies are left as they were.
#[inline(always)]
fn chain_kinematics(model: &Model, data: &mut Data, q: &[f64], body: usize) {
    chain_placements(model, data, q, body);
    for &i in &data.chain {
        let j = &model.joints[i];
        for k in 0..j.nv() {
            data.s_world[j.idx_v + k] = j.model.s_column_in(k, &data.o_m[i]);
        }
    }
}

/// Fills `data.j` from `data.s_world` for a frame with world placement `o_mf` on `body`: the world
/// Jacobian (`world_origin`) or the local-world-aligned one (local frames take `local_jacobian`).
#[inline(always)]
pub(crate) fn jacobian_from_axes(
    model: &Model,
    data: &mut Data,
    body: usize,
    o_mf: &Transform,
    world_origin: bool,
) {
    let nv = model.nv_tree;
    data.j.iter_mut().for_each(|x| *x = 0.0);
    let mut b = body;
    while b > 0 {
        let j = &model.joints[b];
        for k in 0..j.nv() {
            let col = j.idx_v + k;
            let s = data.s_world[col];
            // world: the axis itself; local-world-aligned: its velocity moved to the frame origin
            let m = if world_origin { s } else { Motion { w: s.w, v: s.v - o_mf.trans.cross(&s.w) } };
            let arr = m.to_array();
            for r in 0..6 {
                data.j[r * nv + col] = arr[r];
            }
        }
        b = model.parent[b];
    }
}
