//! Forward kinematics: the placement of every body and frame in the world.
//!
//! `X_up[i] = parent_M_joint · X_J(q_i)` and `world_M_i = world_M_parent(i) · X_up[i]`, one forward pass.

use crate::model::data::Data;
use crate::error::{finite_result, Result};
use crate::model::Model;
use crate::spatial::{Mat3, Transform, Vec3};
use crate::simd::trig::{chain_sin_cos, joint_sin_cos};

/// Computes `data.x_up` and `data.o_m` (world placement of every body) for configuration `q` (nq).
/// A mimic joint's body is placed at its coordinate `multiplier · q_primary + offset`.
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    model.check_q(q)?;
    match model.coupling.as_deref() {
        None => forward_kinematics_unchecked(model, data, q),
        Some(c) => data.on_tree(|d, t| {
            c.tree_configuration(q, &mut t.q);
            forward_kinematics_unchecked(model, d, &t.q);
        }),
    }
    // rotations stay orthonormal; only translations can overflow (prismatic or free-flyer
    // coordinates near 1e308)
    let mut acc = 0.0;
    for m in &data.o_m[1..] {
        acc += (m.trans.0[0] + m.trans.0[1] + m.trans.0[2]) * 0.0;
    }
    if acc != 0.0 {
        let body = data.o_m.iter().position(|m| !m.trans.is_finite()).unwrap_or(0);
        return Err(crate::Error::Overflow { result: format!("placement of body '{}'", model.body_names[body]), index: body });
    }
    Ok(())
}

/// [`forward_kinematics`] without the argument checks, on the tree (q_tree: nq_tree finite entries).
pub(crate) fn forward_kinematics_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    // forward pass: joint transforms composed from the root outwards. The placement of body i − 1
    // is kept in registers for its child i (the common case along a chain): reloading it right
    // after storing it stalls store-to-load forwarding when the store is one wide vector write.
    // The root (body 0) is at the identity: its children's placements are their X_up. Products
    // are taken on the 3 × 4 rows [R | p] (`Rows`): on whole 3 × 3 matrices the SLP vectoriser
    // builds shuffle-bound code for AVX-512 (a native build was 15-20% slower than the default one).
    joint_sin_cos(model, q, &mut data.sin_q, &mut data.cos_q);
    let mut last = Rows::from(&Transform::IDENTITY);
    for i in 1..model.n_bodies() {
        let p = model.parent[i];
        let x_up = data.set_x_up(model, i, q);
        last = match p {
            0 => Rows::from(&x_up),
            _ if p == i - 1 => last.compose(&x_up),
            _ => Rows::from(&data.o_m[p]).compose(&x_up),
        };
        data.o_m[i] = last.to_transform();
    }
}

/// Body velocities `V_i = ⁱX_λ(i) V_λ(i) + S_i q̇_i` (body frames) into `data.v` at (q_tree,
/// v_tree) (unchecked), with the joint placements into `data.x_up` but not the world placements
/// (`data.o_m` is left as it was): the forward pass of the quantities that need no world frame
/// (the kinetic-energy regressor, `h_G`). The velocity of body i − 1 stays in registers for its
/// child i (the common case along a chain); `each(i, V_i)` is called as soon as V_i is known
/// (reading them back from `data.v` afterwards stalls on the stores: the kinetic-energy
/// regressor's rows computed in a second loop were 13-26 % slower in the native build).
#[inline(always)]
pub(crate) fn body_velocities(model: &Model, data: &mut Data, q: &[f64], v: &[f64], mut each: impl FnMut(usize, &crate::spatial::Motion)) {
    joint_sin_cos(model, q, &mut data.sin_q, &mut data.cos_q);
    data.v[0] = crate::spatial::Motion::ZERO;
    let mut last = crate::spatial::Motion::ZERO;
    for i in 1..model.n_bodies() {
        let j = &model.joints[i];
        let p = model.parent[i];
        let x = data.set_x_up(model, i, q);
        let vp = if p == i - 1 { last } else { data.v[p] };
        last = x.inv_act_motion_kind(&vp, j.up_rotation) + j.model.motion(&v[j.idx_v..j.idx_v + j.nv()]);
        data.v[i] = last;
        each(i, &last);
    }
}

/// `data.x_up[i]` (placement of body i in its parent) for every body; q_tree (nq_tree) unchecked. The placements
/// are inlined with compile-time columns ([`JointModel::child_placement_into`]), as in the forward
/// kinematics.
///
/// [`JointModel::child_placement_into`]: crate::joints::JointModel::child_placement_into
pub(crate) fn joint_placements(model: &Model, data: &mut Data, q: &[f64]) {
    joint_sin_cos(model, q, &mut data.sin_q, &mut data.cos_q);
    for i in 1..model.n_bodies() {
        data.set_x_up(model, i, q);
    }
}

/// Computes the world placement of every frame into `data.o_mf` from `data.o_m` (call
/// [`forward_kinematics`] first).
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    for (k, f) in model.frames.iter().enumerate() {
        data.o_mf[k] = data.o_m[f.body].compose(&f.placement);
    }
}

/// World placement of frame `frame` (an index into `model.frames`) at configuration `q`; only the
/// bodies supporting the frame are computed (their `data.x_up`, `data.o_m`).
pub fn frame_placement(model: &Model, data: &mut Data, q: &[f64], frame: usize) -> Result<Transform> {
    let f = model.frame(frame)?;
    model.check_q(q)?;
    match model.coupling.as_deref() {
        None => chain_placements(model, data, q, f.body),
        Some(c) => data.on_tree(|d, t| {
            c.tree_configuration(q, &mut t.q);
            chain_placements(model, d, &t.q, f.body);
        }),
    }
    let m = data.o_m[f.body].compose(&f.placement);
    finite_result("frame placement", &m.trans.0)?;
    Ok(m)
}

/// `data.x_up` and `data.o_m` of the bodies supporting `body`, listed root first in `data.chain`;
/// other bodies are left as they were. q_tree (nq_tree) unchecked.
#[inline(always)]
pub(crate) fn chain_placements(model: &Model, data: &mut Data, q: &[f64], body: usize) {
    data.chain.clear();
    let mut b = body;
    while b > 0 {
        data.chain.push(b);
        b = model.parent[b];
    }
    data.chain.reverse();
    chain_sin_cos(model, body, q, &mut data.sin_q, &mut data.cos_q);
    // each body's parent is the previous one of the chain (the root, at the identity, for the
    // first): its placement stays in registers, as in the forward kinematics
    let mut last = Rows::from(&Transform::IDENTITY);
    for c in 0..data.chain.len() {
        let i = data.chain[c];
        let x_up = data.set_x_up(model, i, q);
        last = if c == 0 { Rows::from(&x_up) } else { last.compose(&x_up) };
        data.o_m[i] = last.to_transform();
    }
}

/// A placement `[R | p]` as its three rows of four (3 × 4), for products that vectorise row by row.
#[derive(Clone, Copy)]
struct Rows([[f64; 4]; 3]);

impl Rows {
    #[inline(always)]
    fn from(t: &Transform) -> Rows {
        let (r, p) = (&t.rot.0, &t.trans.0);
        Rows([
            [r[0][0], r[0][1], r[0][2], p[0]],
            [r[1][0], r[1][1], r[1][2], p[1]],
            [r[2][0], r[2][1], r[2][2], p[2]],
        ])
    }
    #[inline(always)]
    fn to_transform(self) -> Transform {
        let a = &self.0;
        Transform {
            rot: Mat3([[a[0][0], a[0][1], a[0][2]], [a[1][0], a[1][1], a[1][2]], [a[2][0], a[2][1], a[2][2]]]),
            trans: Vec3([a[0][3], a[1][3], a[2][3]]),
        }
    }
    /// `self · o`, bit for bit [`Transform::compose`] (up to the sign of zeros): row i is
    /// `Σ_k a_ik row_k(o) + (0, 0, 0, p_i)`, summed in the same order.
    #[inline(always)]
    fn compose(&self, o: &Transform) -> Rows {
        let b = Rows::from(o).0;
        let mut r = [[0.0; 4]; 3];
        for (ri, a) in r.iter_mut().zip(&self.0) {
            let c = [0.0, 0.0, 0.0, a[3]];
            for j in 0..4 {
                ri[j] = a[0] * b[0][j] + a[1] * b[1][j] + a[2] * b[2][j] + c[j];
            }
        }
        Rows(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_compose_is_transform_compose_bit_for_bit() {
        let mut rng = crate::Rng::new(7);
        let mut t = || {
            let xyz = [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)];
            Transform::from_xyz_rpy(xyz, [rng.range(-3.0, 3.0), rng.range(-1.5, 1.5), rng.range(-3.0, 3.0)])
        };
        for _ in 0..1000 {
            let (a, b) = (t(), t());
            let (want, got) = (a.compose(&b), Rows::from(&a).compose(&b).to_transform());
            let bits = |m: &Transform| m.to_homogeneous().map(|row| row.map(|x| (x + 0.0).to_bits()));
            assert_eq!(bits(&got), bits(&want));
        }
    }
}
