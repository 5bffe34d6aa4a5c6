//! The energy regressors: kinetic and potential energy are linear in the inertial parameters π
//! ([`Model::inertial_parameters`], ten per moving body in body order, as
//! [`crate::torque_regressor()`]'s columns).
//!
//! Kinetic energy of body i with body twist `V_i = [ω; v]`: `T_i = ½ Vᵀ I_i V = ½ m |v|² +
//! h · (v × ω) + ½ ωᵀ I_o ω`, so its row block is `[½|v|², v × ω, ½ω_x², ω_xω_y, ½ω_y², ω_xω_z,
//! ω_yω_z, ½ω_z²]`. Potential energy with body i at `world_M_i = (R_i, p_i)`: `U_i = −gᵀ (m p_i +
//! R_i h)`, row block `[−g·p_i, −R_iᵀ g, 0 (6)]`. With mimic joints, those of the tree's bodies at
//! `(G q + o, G v)`.

use crate::algorithms::regressor::PARAMETERS_PER_BODY;
use crate::error::{finite_result, Result};
use crate::model::data::Data;
use crate::model::Model;
use crate::simd::trig::joint_sin_cos;
use crate::algorithms::kinematics::body_velocities;
use crate::spatial::Vec3;

/// The kinetic-energy regressor (10·(n_bodies − 1)) at q (nq), v (nv): `row · π =
/// kinetic_energy(q, v) − ½ Σ armature_k v_k²` (the rotors' energy is not in π). Result in
/// `data.kinetic_regressor` (allocated by the first call); leaves the joint placements in
/// `data.x_up` and the body velocities in `data.v` (not the world placements `data.o_m`: the
/// velocities need none).
pub fn kinetic_energy_regressor<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    let mut row = std::mem::take(&mut data.kinetic_regressor);
    row.resize(PARAMETERS_PER_BODY * (model.n_bodies() - 1), 0.0);
    match model.coupling.as_deref() {
        None => kinetic_pass(model, data, q, v, &mut row),
        Some(c) => data.on_tree(|d, t| {
            c.tree_configuration(q, &mut t.q);
            c.tree_velocity(v, &mut t.v);
            kinetic_pass(model, d, &t.q, &t.v, &mut row);
        }),
    }
    data.kinetic_regressor = row;
    finite_result("kinetic energy regressor", &data.kinetic_regressor)
}

/// The kinetic rows on the tree at (q_tree, v_tree), into `row` (10·(n_bodies − 1)).
fn kinetic_pass(model: &Model, data: &mut Data, q: &[f64], v: &[f64], row: &mut [f64]) {
    // forward pass: body velocities (the joint placements only), and body i's row ½ V_iᵀ I_i V_i
    // in π_i as soon as V_i is known
    let mut rows = row.chunks_exact_mut(PARAMETERS_PER_BODY);
    body_velocities(model, data, q, v, |_, vi| {
        let (w, lin) = (vi.w.0, vi.v);
        let vw = lin.cross(&vi.w).0;
        let r = rows.next().expect("a row per moving body, in body order");
        *r.first_chunk_mut::<10>().expect("ten") =
            [0.5 * lin.dot(&lin), vw[0], vw[1], vw[2], 0.5 * w[0] * w[0], w[0] * w[1], 0.5 * w[1] * w[1], w[0] * w[2], w[1] * w[2], 0.5 * w[2] * w[2]];
    });
}

/// The potential-energy regressor (10·(n_bodies − 1)) at q (nq): `row · π = potential_energy(q) −
/// U_root`, `U_root` that of the root body's (body 0's) own mass (links welded to the world of a
/// fixed-base robot: a constant). Result in `data.potential_regressor` (allocated by the first
/// call); leaves the joint placements in `data.x_up` (not the world placements `data.o_m`: the
/// rows need only gravity in each body frame and the height along it, carried down the tree).
pub fn potential_energy_regressor<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    let mut row = std::mem::take(&mut data.potential_regressor);
    row.resize(PARAMETERS_PER_BODY * (model.n_bodies() - 1), 0.0);
    match model.coupling.as_deref() {
        None => potential_pass(model, data, q, &mut row),
        Some(c) => data.on_tree(|d, t| {
            c.tree_configuration(q, &mut t.q);
            potential_pass(model, d, &t.q, &mut row);
        }),
    }
    data.potential_regressor = row;
    finite_result("potential energy regressor", &data.potential_regressor)
}

/// The potential rows on the tree at q_tree, into `row` (10·(n_bodies − 1)).
fn potential_pass(model: &Model, data: &mut Data, q: &[f64], row: &mut [f64]) {
    // forward pass: gravity in body i's frame g_i = R_iᵀ g = ⁱR_λ(i) g_λ(i) and the work term
    // g·p_i = g·p_λ(i) + g_λ(i)·ᵖt_i (ᵖt_i body i's origin in its parent), from body 0 at the
    // identity (g_0 = g, p_0 = 0); the row of body i is [−g·p_i, −g_i, 0 (6)]. The parent's pair
    // is read back from its row, or kept in registers when it is body i − 1.
    joint_sin_cos(model, q, &mut data.sin_q, &mut data.cos_q);
    let (mut g_last, mut u_last) = (model.gravity, 0.0);
    for i in 1..model.n_bodies() {
        let p = model.parent[i];
        let x = data.set_x_up(model, i, q);
        let (gp, up) = if p == i - 1 {
            (g_last, u_last)
        } else if p == 0 {
            (model.gravity, 0.0)
        } else {
            let r = &row[PARAMETERS_PER_BODY * (p - 1)..];
            (Vec3([-r[1], -r[2], -r[3]]), -r[0])
        };
        let gi = model.joints[i].up_rotation.apply_transpose(&x.rot, &gp);
        let ui = up + gp.dot(&x.trans);
        let r = &mut row[PARAMETERS_PER_BODY * (i - 1)..PARAMETERS_PER_BODY * i];
        *r.first_chunk_mut::<10>().expect("ten") = [-ui, -gi[0], -gi[1], -gi[2], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        (g_last, u_last) = (gi, ui);
    }
}
