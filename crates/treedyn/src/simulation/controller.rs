//! Controllers evaluated inside the simulation loop: `τ = controller(t, q, v)`.

use crate::model::configuration::difference;
use crate::model::data::Data;
use crate::error::{check_vec, Error, Result};
use crate::model::Model;
use crate::algorithms::rnea::{gravity_forces, rnea};
use crate::simulation::trajectory::Reference;

/// A joint-torque law `τ(t, q, v)` (nv entries), evaluated at every integrator stage.
pub trait Controller {
    /// Writes τ (nv) for time `t` and state `q` (nq), `v` (nv) into `tau`. `data` is a workspace
    /// the controller may use (the simulator does not rely on its contents across this call).
    fn torque(&mut self, model: &Model, data: &mut Data, t: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<()>;
}

/// τ = 0.
#[derive(Clone, Debug, Default)]
pub struct ZeroTorque;

impl Controller for ZeroTorque {
    fn torque(&mut self, _: &Model, _: &mut Data, _: f64, _: &[f64], _: &[f64], tau: &mut [f64]) -> Result<()> {
        tau.iter_mut().for_each(|x| *x = 0.0);
        Ok(())
    }
}

/// A constant τ (nv).
#[derive(Clone, Debug)]
pub struct ConstantTorque {
    tau: Vec<f64>,
}

impl ConstantTorque {
    /// τ (nv entries, finite).
    pub fn new(model: &Model, tau: &[f64]) -> Result<Self> {
        check_vec("tau", tau, model.nv)?;
        Ok(ConstantTorque { tau: tau.to_vec() })
    }
}

impl Controller for ConstantTorque {
    fn torque(&mut self, _: &Model, _: &mut Data, _: f64, _: &[f64], _: &[f64], tau: &mut [f64]) -> Result<()> {
        tau.copy_from_slice(&self.tau);
        Ok(())
    }
}

/// Gravity compensation τ = g(q): holds a robot still where it is.
#[derive(Clone, Debug, Default)]
pub struct GravityCompensation;

impl Controller for GravityCompensation {
    fn torque(&mut self, model: &Model, data: &mut Data, _: f64, q: &[f64], _: &[f64], tau: &mut [f64]) -> Result<()> {
        tau.copy_from_slice(gravity_forces(model, data, q)?);
        Ok(())
    }
}

/// PD to a target with optional gravity feed-forward:
/// `τ = Kp (q_target ⊖ q) + Kd (v_target − v) [+ g(q)]`, the position error taken on the manifold.
#[derive(Clone, Debug)]
pub struct Pd {
    kp: Vec<f64>,
    kd: Vec<f64>,
    q_target: Vec<f64>,
    v_target: Vec<f64>,
    gravity_feedforward: bool,
    err: Vec<f64>,
}

impl Pd {
    /// Gains `kp`, `kd` (nv each, ≥ 0), target `q_target` (nq), `v_target` (nv).
    pub fn new(model: &Model, kp: &[f64], kd: &[f64], q_target: &[f64], v_target: &[f64], gravity_feedforward: bool) -> Result<Self> {
        check_vec("kp", kp, model.nv)?;
        check_vec("kd", kd, model.nv)?;
        model.check_configuration("q_target", q_target)?;
        check_vec("v_target", v_target, model.nv)?;
        Ok(Pd {
            kp: kp.to_vec(),
            kd: kd.to_vec(),
            q_target: q_target.to_vec(),
            v_target: v_target.to_vec(),
            gravity_feedforward,
            err: vec![0.0; model.nv],
        })
    }
}

impl Controller for Pd {
    fn torque(&mut self, model: &Model, data: &mut Data, _: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<()> {
        difference(model, q, &self.q_target, &mut self.err)?;
        if self.gravity_feedforward {
            tau.copy_from_slice(gravity_forces(model, data, q)?);
        } else {
            tau.iter_mut().for_each(|x| *x = 0.0);
        }
        for k in 0..model.nv {
            tau[k] += self.kp[k] * self.err[k] + self.kd[k] * (self.v_target[k] - v[k]);
        }
        Ok(())
    }
}

/// Computed-torque tracking of a reference trajectory:
/// `τ = RNEA(q, v, a_ref + Kd (v_ref − v) + Kp (q_ref ⊖ q))`, which linearises the closed loop into
/// `ë + Kd ė + Kp e = 0` for a perfect model.
#[derive(Clone, Debug)]
pub struct ComputedTorque {
    kp: Vec<f64>,
    kd: Vec<f64>,
    reference: Reference,
    q_ref: Vec<f64>,
    v_ref: Vec<f64>,
    a_cmd: Vec<f64>,
    err: Vec<f64>,
}

impl ComputedTorque {
    /// Gains `kp`, `kd` (nv each) and the reference to track.
    pub fn new(model: &Model, kp: &[f64], kd: &[f64], reference: Reference) -> Result<Self> {
        check_vec("kp", kp, model.nv)?;
        check_vec("kd", kd, model.nv)?;
        if reference.nq() != model.nq || reference.nv() != model.nv {
            return Err(Error::InvalidArgument {
                argument: "reference".into(),
                message: format!(
                    "has nq={}, nv={}, the model nq={}, nv={}",
                    reference.nq(),
                    reference.nv(),
                    model.nq,
                    model.nv
                ),
            });
        }
        Ok(ComputedTorque {
            kp: kp.to_vec(),
            kd: kd.to_vec(),
            reference,
            q_ref: vec![0.0; model.nq],
            v_ref: vec![0.0; model.nv],
            a_cmd: vec![0.0; model.nv],
            err: vec![0.0; model.nv],
        })
    }
}

impl Controller for ComputedTorque {
    fn torque(&mut self, model: &Model, data: &mut Data, t: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<()> {
        self.reference.sample(model, t, &mut self.q_ref, &mut self.v_ref, &mut self.a_cmd)?;
        difference(model, q, &self.q_ref, &mut self.err)?;
        for k in 0..model.nv {
            self.a_cmd[k] += self.kd[k] * (self.v_ref[k] - v[k]) + self.kp[k] * self.err[k];
        }
        tau.copy_from_slice(rnea(model, data, q, v, &self.a_cmd)?);
        Ok(())
    }
}
