//! Energy, centre of mass and momentum.
//!
//! Kinetic energy `T = Σ ½ V_iᵀ I_i V_i` (= ½ vᵀ M v), potential energy `U = −Σ m_i gᵀ c_i`
//! (world-frame centres of mass), centre of mass `Σ m_i c_i / Σ m_i`, and the spatial momentum
//! `Σ world_X_i* I_i V_i` about the world origin. With mimic joints, the tree's bodies at
//! `(G q + o, G v)` ([`crate::model::mimic`]): the energies are those of the tree.

use crate::model::data::Data;
use crate::error::{finite_result, Result};
use crate::algorithms::kinematics::forward_kinematics_unchecked;
use crate::model::Model;
use crate::spatial::{Force, Motion, Vec3};

/// The placements (and with `v` the body velocities) of the bodies at the model's (q, v).
pub(crate) fn kinematics(model: &Model, data: &mut Data, q: &[f64], v: Option<&[f64]>) {
    match (model.coupling.as_deref(), v) {
        (None, Some(v)) => velocity_pass(model, data, q, v),
        (None, None) => forward_kinematics_unchecked(model, data, q),
        (Some(c), v) => data.on_tree(|d, t| {
            c.tree_configuration(q, &mut t.q);
            match v {
                Some(v) => {
                    c.tree_velocity(v, &mut t.v);
                    velocity_pass(model, d, &t.q, &t.v);
                }
                None => forward_kinematics_unchecked(model, d, &t.q),
            }
        }),
    }
}

/// Placements and body velocities of the tree at (q_tree, v_tree).
pub(crate) fn velocity_pass(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    forward_kinematics_unchecked(model, data, q);
    velocities_from_placements(model, data, v);
}

/// Body velocities `V_i = ⁱX_λ(i) V_λ(i) + S_i q̇_i` into `data.v` at v_tree (unchecked), from the
/// joint placements already in `data.x_up`.
pub(crate) fn velocities_from_placements(model: &Model, data: &mut Data, v: &[f64]) {
    data.v[0] = Motion::ZERO;
    for i in 1..model.n_bodies() {
        let j = &model.joints[i];
        let vj = j.model.motion(&v[j.idx_v..j.idx_v + j.nv()]);
        data.v[i] = data.x_up[i].inv_act_motion(&data.v[model.parent[i]]) + vj;
    }
}

/// `Σ ½ V_iᵀ I_i V_i + ½ Σ armature_k v_k²` from the body velocities in `data.v` (v: the model's).
fn kinetic_from_velocities(model: &Model, data: &Data, v: &[f64]) -> f64 {
    let bodies: f64 = (1..model.n_bodies()).map(|i| model.inertias[i].kinetic_energy(&data.v[i])).sum();
    let rotors: f64 = v.iter().zip(&model.armature).map(|(v, r)| 0.5 * r * v * v).sum();
    bodies + rotors
}

/// `(Σ m_i c_i, Σ m_i)` in the world frame from the placements in `data.o_m`.
fn mass_moment(model: &Model, data: &Data) -> (Vec3, f64) {
    let mut mc = Vec3::ZERO;
    let mut m = 0.0;
    for i in 0..model.n_bodies() {
        let inertia = &model.inertias[i];
        mc += data.o_m[i].act_point(&inertia.com()) * inertia.mass;
        m += inertia.mass;
    }
    (mc, m)
}

/// Kinetic energy ½ vᵀ M(q) v (J), armature included; leaves body velocities in `data.v`.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<f64> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    kinematics(model, data, q, Some(v));
    Ok(finite_result("kinetic energy", &[kinetic_from_velocities(model, data, v)])?[0])
}

/// Potential energy in gravity, zero at the world origin (J): `−gᵀ Σ m_i c_i`.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> Result<f64> {
    model.check_q(q)?;
    kinematics(model, data, q, None);
    Ok(finite_result("potential energy", &[-model.gravity.dot(&mass_moment(model, data).0)])?[0])
}

/// Kinetic and potential energy `(T, U)` (J) from one kinematic pass (what
/// [`kinetic_energy`] and [`potential_energy`] give separately).
pub fn mechanical_energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<(f64, f64)> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    kinematics(model, data, q, Some(v));
    let e = [kinetic_from_velocities(model, data, v), -model.gravity.dot(&mass_moment(model, data).0)];
    finite_result("mechanical energy", &e)?;
    Ok((e[0], e[1]))
}

/// Centre of mass of the whole robot in the world frame (m); the origin for a massless model.
/// Every link counts, the links welded to the world of a fixed base (body 0) included; the
/// centroidal functions ([`crate::algorithms::centroidal`]: [`crate::com_jacobian()`], `A_G`, `h_G`)
/// take the CoM of the moving bodies only (bodies 1.., as Pinocchio's `centerOfMass`). The two
/// agree for a floating base and for a massless root link.
pub fn center_of_mass(model: &Model, data: &mut Data, q: &[f64]) -> Result<Vec3> {
    model.check_q(q)?;
    kinematics(model, data, q, None);
    let (mc, m) = mass_moment(model, data);
    let c = if m > 0.0 { mc * (1.0 / m) } else { Vec3::ZERO };
    finite_result("center of mass", &c.0)?;
    Ok(c)
}

/// Total spatial momentum `[angular; linear]` in the world frame, about the world origin.
pub fn momentum(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<Force> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    kinematics(model, data, q, Some(v));
    let mut h = Force::ZERO;
    for i in 1..model.n_bodies() {
        h += data.o_m[i].act_force(&model.inertias[i].mul_motion(&data.v[i]));
    }
    finite_result("momentum", &h.to_array())?;
    Ok(h)
}
