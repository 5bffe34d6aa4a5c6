//! The energy regressors: kinetic and potential energy are linear in the inertial parameters π
//! ([`Model::inertial_parameters`], ten per moving body in body order, as
//! [`crate::torque_regressor()`]'s columns).
//!
//! Kinetic energy of body i with body twist `V_i = [ω; v]`: `T_i = ½ Vᵀ I_i V = ½ m |v|² +
//! h · (v × ω) + ½ ωᵀ I_o ω`, so its row block is `[½|v|², v × ω, ½ω_x², ω_xω_y, ½ω_y², ω_xω_z,
//! ω_yω_z, ½ω_z²]`. Potential energy with body i at `world_M_i = (R_i, p_i)`: `U_i = −gᵀ (m p_i +
//! R_i h)`, row block `[−g·p_i, −R_iᵀ g, 0 (6)]`. With mimic joints, those of the tree's bodies at
//! `(G q + o, G v)`.

use crate::algorithms::energy::kinematics;
use crate::algorithms::regressor::PARAMETERS_PER_BODY;
use crate::error::{finite_result, Result};
use crate::model::data::Data;
use crate::model::Model;

/// The kinetic-energy regressor (10·(n_bodies − 1)) at q (nq), v (nv): `row · π =
/// kinetic_energy(q, v) − ½ Σ armature_k v_k²` (the rotors' energy is not in π). Result in
/// `data.kinetic_regressor` (allocated by the first call); leaves the placements in `data.o_m` and
/// the body velocities in `data.v`.
pub fn kinetic_energy_regressor<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    kinematics(model, data, q, Some(v));
    let mut row = std::mem::take(&mut data.kinetic_regressor);
    row.resize(PARAMETERS_PER_BODY * (model.n_bodies() - 1), 0.0);
    // per body: ½ Vᵀ I V as a row in π_i
    for (i, r) in (1..model.n_bodies()).zip(row.chunks_exact_mut(PARAMETERS_PER_BODY)) {
        let (w, lin) = (data.v[i].w.0, data.v[i].v);
        let vw = lin.cross(&data.v[i].w).0;
        *r.first_chunk_mut::<10>().expect("ten") =
            [0.5 * lin.dot(&lin), vw[0], vw[1], vw[2], 0.5 * w[0] * w[0], w[0] * w[1], 0.5 * w[1] * w[1], w[0] * w[2], w[1] * w[2], 0.5 * w[2] * w[2]];
    }
    data.kinetic_regressor = row;
    finite_result("kinetic energy regressor", &data.kinetic_regressor)
}

/// The potential-energy regressor (10·(n_bodies − 1)) at q (nq): `row · π = potential_energy(q) −
/// U_root`, `U_root` that of the root body's (body 0's) own mass (links welded to the world of a
/// fixed-base robot: a constant). Result in `data.potential_regressor` (allocated by the first
/// call); leaves the placements in `data.o_m`.
pub fn potential_energy_regressor<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    kinematics(model, data, q, None);
    let mut row = std::mem::take(&mut data.potential_regressor);
    row.resize(PARAMETERS_PER_BODY * (model.n_bodies() - 1), 0.0);
    // per body: −gᵀ (m p_i + R_i h)
    let g = model.gravity;
    for (i, r) in (1..model.n_bodies()).zip(row.chunks_exact_mut(PARAMETERS_PER_BODY)) {
        let x = &data.o_m[i];
        let rg = x.rot.tr_mul_vec(&g).0;
        r.fill(0.0);
        r[0] = -g.dot(&x.trans);
        r[1..4].copy_from_slice(&[-rg[0], -rg[1], -rg[2]]);
    }
    data.potential_regressor = row;
    finite_result("potential energy regressor", &data.potential_regressor)
}
