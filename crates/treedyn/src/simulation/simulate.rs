//! Simulation: integrate `M(q) q̈ + c̃(q, q̇) = τ(t, q, q̇) + τ_joint(q̇)` from `(q₀, v₀)` over a time
//! span, on the configuration manifold.
//!
//! Every integrator advances exponential coordinates ξ in the tangent space at the step's start,
//! `q(t) = q_k ⊕ ξ(t)`, with `ξ̇ = dexp⁻¹(ξ) v` (Runge–Kutta–Munthe-Kaas), so the quaternions of
//! free-flyers and ball joints stay unit and the order of accuracy holds on SE(3) and SO(3) as on
//! ℝⁿ:
//! - `Euler`: `q ⊕ h v`, `v + h a` (order 1);
//! - `SemiImplicitEuler`: `v + h a`, then `q ⊕ h v_{k+1}` (order 1, symplectic);
//! - `Rk4`: classical 4th order;
//! - `Dopri5`: Dormand–Prince 5(4), adaptive steps under `rtol`/`atol`, samples at the requested
//!   output times by cubic Hermite interpolation of (ξ, v).
//!
//! The joint dynamics (`joint_dynamics`) are the URDF `<dynamics>` (MJCF `damping`,
//! `frictionloss`, `stiffness`, `springref`): viscous damping `−d v`, Coulomb friction
//! `−μ sign(v)` (sign(0) = 0; explicit integrators chatter around v = 0) and, on one-coordinate
//! joints, springs `−k (q − q_ref)` ([`Model::stiffness`], [`Model::spring_reference`]).
//! The controller acts on the model's actuated coordinates only ([`Model::actuated`]; by default
//! all but a free joint's): its τ is set to zero on every other coordinate before it is applied
//! and recorded, so a floating base gets no controller wrench ([`step`] applies its τ as given).
//! A non-finite state, or a speed above `max_speed`, stops the run with [`Error::Diverged`] at that
//! step; the trajectory up to there is kept.

use crate::algorithms::aba::aba;
use crate::model::configuration::integrate;
use crate::simulation::controller::Controller;
use crate::model::data::Data;
use crate::algorithms::energy::mechanical_energy;
use crate::error::{check_len, check_vec, finite_result, Error, Result};
use crate::joints::JointModel;
use crate::model::Model;
use crate::simulation::contact::{ContactWork, Ground};
use crate::spatial::Force;

/// The time-stepping scheme.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Explicit Euler (order 1).
    Euler,
    /// Semi-implicit (symplectic) Euler (order 1).
    SemiImplicitEuler,
    /// Classical Runge–Kutta (order 4).
    Rk4,
    /// Dormand–Prince 5(4) with adaptive steps; `dt` is then the output interval.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

impl Integrator {
    /// From a name: `euler`, `semi_implicit_euler` (or `symplectic_euler`), `rk4`, `dopri5`
    /// (or `rk45`).
    pub fn from_name(name: &str, rtol: f64, atol: f64) -> Result<Integrator> {
        match name {
            "euler" => Ok(Integrator::Euler),
            "semi_implicit_euler" | "symplectic_euler" => Ok(Integrator::SemiImplicitEuler),
            "rk4" => Ok(Integrator::Rk4),
            "dopri5" | "rk45" => {
                if !(rtol > 0.0 && atol > 0.0 && rtol.is_finite() && atol.is_finite()) {
                    return Err(Error::InvalidArgument {
                        argument: "rtol/atol".into(),
                        message: format!("must be positive and finite, got rtol={rtol}, atol={atol}"),
                    });
                }
                Ok(Integrator::Dopri5 { rtol, atol })
            }
            _ => Err(Error::InvalidArgument {
                argument: "integrator".into(),
                message: format!("'{name}' is not one of euler, semi_implicit_euler, rk4, dopri5"),
            }),
        }
    }
}

/// What to simulate, besides the model, the initial state and the controller.
#[derive(Clone, Debug)]
pub struct SimOptions {
    /// Start time (s).
    pub t0: f64,
    /// End time (s).
    pub t1: f64,
    /// Step (fixed-step integrators) or output interval (`Dopri5`), in s.
    pub dt: f64,
    /// The scheme.
    pub integrator: Integrator,
    /// Apply URDF damping and Coulomb friction as joint forces.
    pub joint_dynamics: bool,
    /// Constant external wrenches per body (`n_bodies`, body frames), if any.
    pub f_ext: Option<Vec<Force>>,
    /// A speed (any |v_i|) above which the run is declared divergent.
    pub max_speed: f64,
    /// Most integrator steps (accepted and rejected) before giving up (`Dopri5`).
    pub max_steps: usize,
    /// A ground plane to stand on: contact of the model's collision geometry
    /// ([`Model::collision`]) with Coulomb friction ([`crate::simulation::contact`]). Needs
    /// `integrator` = `SemiImplicitEuler`: contact runs are time-stepped at the velocity level
    /// (RK4 and Dopri5 are refused with a message).
    pub ground: Option<Ground>,
    /// Hold the position limits of one-coordinate joints as unilateral constraints, in the same
    /// solve as the contacts (same integrator requirement as `ground`).
    pub joint_limits: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            t0: 0.0,
            t1: 1.0,
            dt: 1e-3,
            integrator: Integrator::Rk4,
            joint_dynamics: false,
            f_ext: None,
            max_speed: 1e6,
            max_steps: 100_000_000,
            ground: None,
            joint_limits: false,
        }
    }
}

/// A simulated trajectory: `n` samples of time, state, acceleration, applied τ and energies
/// (matrices row-major, one row per sample).
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    /// Configuration size.
    pub nq: usize,
    /// Velocity size.
    pub nv: usize,
    /// Sample times (n).
    pub t: Vec<f64>,
    /// Configurations (n × nq).
    pub q: Vec<f64>,
    /// Velocities (n × nv).
    pub v: Vec<f64>,
    /// Accelerations q̈ (n × nv): the smooth dynamics' at each sample, ABA at (q, v, τ); with a
    /// ground or joint limits the impulses are not in it (step k changes v by `h q̈_{k−1} + M⁻¹Jᵀp`).
    pub a: Vec<f64>,
    /// Controller torques τ (n × nv) as applied: zero on the coordinates that are not actuated
    /// ([`Model::actuated`]); joint damping and friction are not included.
    pub tau: Vec<f64>,
    /// Kinetic energy (n), J.
    pub kinetic_energy: Vec<f64>,
    /// Potential energy (n), J.
    pub potential_energy: Vec<f64>,
    /// Integrator steps taken (accepted).
    pub steps: usize,
    /// Steps rejected by the adaptive error control.
    pub rejected_steps: usize,
    /// The ground of the run, if any ([`SimOptions::ground`]).
    pub ground: Option<Ground>,
    /// Number of contact candidates n_c (0 without a ground).
    pub n_contacts: usize,
    /// Lowest point of each contact candidate in the world (n × n_c × 3); empty without ground.
    pub contact_points: Vec<f64>,
    /// Force of the ground on each candidate over the step that ended at the sample (world
    /// frame, N; n × n_c × 3; zero at sample 0); empty without ground.
    pub contact_forces: Vec<f64>,
    /// Sum of the normal (z) contact forces per sample (n, N); empty without ground.
    pub contact_normal_force_total: Vec<f64>,
    /// Deepest penetration of a candidate below the ground per sample (n, m, ≥ 0); empty without
    /// ground.
    pub max_penetration: Vec<f64>,
    /// Gauss–Seidel sweeps of the contact solve of the step that ended at each sample (n; 0 at
    /// sample 0 and for steps without an active contact or limit); empty without contact.
    pub contact_sweeps: Vec<usize>,
    /// Residual of the contact solve of the step that ended at each sample (n, m/s or rad/s; the
    /// largest over the active rows of the natural residual, [`crate::simulation::contact`]; 0 at
    /// sample 0 and for steps without an active contact or limit); empty without contact.
    pub contact_residual: Vec<f64>,
    /// Whether that solve reached the stated tolerance (n; true at sample 0 and for steps without
    /// an active contact or limit); empty without contact.
    pub contact_converged: Vec<bool>,
}

impl Trajectory {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }
    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// A failed simulation: the error and the trajectory up to the last good sample.
#[derive(Clone, Debug)]
pub struct SimFailure {
    /// What went wrong (e.g. [`Error::Diverged`]).
    pub error: Error,
    /// The samples recorded before it went wrong.
    pub trajectory: Trajectory,
}

/// The right-hand side: controller, joint dynamics and ABA (`data` is ABA's and the controller's
/// workspace; `tau`, `tau_total` have nv entries).
pub(crate) struct Dynamics<'a> {
    pub(crate) model: &'a Model,
    pub(crate) data: &'a mut Data,
    pub(crate) controller: &'a mut dyn Controller,
    /// Zero the controller's τ on the coordinates that are not actuated (false for a rollout's
    /// open-loop input, applied as given).
    pub(crate) actuated_only: bool,
    pub(crate) joint_dynamics: bool,
    pub(crate) f_ext: Option<&'a [Force]>,
    pub(crate) tau: &'a mut [f64],
    pub(crate) tau_total: &'a mut [f64],
}

impl Dynamics<'_> {
    /// q̈ into `a` and the controller τ into `self.tau`.
    pub(crate) fn eval(&mut self, t: f64, q: &[f64], v: &[f64], a: &mut [f64]) -> Result<()> {
        self.controller.torque(self.model, self.data, t, q, v, self.tau)?;
        if let Some(k) = self.tau.iter().position(|x| !x.is_finite()) {
            return Err(Error::Diverged { time: t, message: format!("the controller returned a non-finite τ[{k}]") });
        }
        // a controller acts on the actuated coordinates only (a floating base gets no wrench)
        if self.actuated_only {
            self.model.mask_unactuated(self.tau);
        }
        let opts = StepOptions { joint_dynamics: self.joint_dynamics, f_ext: self.f_ext };
        accelerations(self.model, self.data, q, v, self.tau, &opts, self.tau_total, a)
    }
}

/// What a single integrator step applies besides the joint forces τ (see [`step`]).
#[derive(Clone, Copy, Debug, Default)]
pub struct StepOptions<'a> {
    /// Apply URDF damping and Coulomb friction as joint forces (as [`SimOptions::joint_dynamics`]).
    pub joint_dynamics: bool,
    /// Constant external wrenches per body (`n_bodies`, each `[n; f]` in the body frame), if any.
    pub f_ext: Option<&'a [Force]>,
}

/// The right-hand side of the simulation: `q̈ = ABA(q, v, τ + τ_joint(q, v), f_ext)` into `a` (nv),
/// with `τ_joint = −d v − μ sign(v) − k (q − q_ref)` when `opts.joint_dynamics`; `tau_total` (nv)
/// is scratch.
#[allow(clippy::too_many_arguments)]
pub(crate) fn accelerations(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    opts: &StepOptions,
    tau_total: &mut [f64],
    a: &mut [f64],
) -> Result<()> {
    total_joint_forces(model, q, v, tau, opts, tau_total);
    a.copy_from_slice(aba(model, data, q, v, tau_total, opts.f_ext)?);
    Ok(())
}

/// `τ_total = τ − d v − μ sign(v) − k (q ⊖ q_ref)` (nv): the joint forces plus damping, Coulomb
/// friction and the joint springs ([`super::joint_springs`]) when `opts.joint_dynamics`, else τ.
/// The one place the step and its linearisation take them from.
pub(crate) fn total_joint_forces(model: &Model, q: &[f64], v: &[f64], tau: &[f64], opts: &StepOptions, tau_total: &mut [f64]) {
    tau_total.copy_from_slice(tau);
    if opts.joint_dynamics {
        for k in 0..model.nv {
            let s = if v[k] > 0.0 { 1.0 } else if v[k] < 0.0 { -1.0 } else { 0.0 };
            tau_total[k] -= model.damping[k] * v[k] + model.friction[k] * s;
        }
        super::joint_springs::subtract_spring_forces(model, q, tau_total);
    }
}

/// One step of a fixed-step integrator (`Euler`, `SemiImplicitEuler`, `Rk4`) of length `dt` from
/// (q (nq), v (nv)) under constant joint forces τ (nv), into `q_out` (nq) and `v_out` (nv): the
/// step [`simulate`] takes with a [`crate::ConstantTorque`] controller, bit for bit, when given
/// the same length (RK4 on the manifold with `dexp⁻¹`, joint damping and friction per `opts`).
/// `simulate`'s step k has the length `t_{k+1} − t_k` of its time grid, which can differ from
/// `dt` in the last bit. `Dopri5` is refused (its steps
/// are adaptive). Uses `data` as ABA's workspace.
#[allow(clippy::too_many_arguments)]
pub fn step(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    dt: f64,
    integrator: Integrator,
    opts: &StepOptions,
    q_out: &mut [f64],
    v_out: &mut [f64],
) -> Result<()> {
    check_step(model, q, v, tau, dt, integrator, opts)?;
    check_len("q_out", q_out.len(), model.nq)?;
    check_len("v_out", v_out.len(), model.nv)?;
    let mut sw = data.step_work.take().unwrap_or_else(|| Box::new(crate::derivatives::linearize::StepWork::new(model)));
    q_out.copy_from_slice(q);
    v_out.copy_from_slice(v);
    let r = {
        let crate::derivatives::linearize::StepWork { work, tau_total, a0, .. } = &mut *sw;
        accelerations(model, data, q, v, tau, opts, tau_total, a0).and_then(|_| {
            let mut eval = |_t: f64, qs: &[f64], vs: &[f64], a: &mut [f64]| accelerations(model, data, qs, vs, tau, opts, tau_total, a);
            fixed_step(model, &mut eval, integrator, 0.0, dt, q_out, v_out, a0, work)
        })
    };
    data.step_work = Some(sw);
    r?;
    finite_result("q_out", q_out)?;
    finite_result("v_out", v_out)?;
    Ok(())
}

/// The argument checks of [`step`] and [`crate::linearize_step()`].
pub(crate) fn check_step(model: &Model, q: &[f64], v: &[f64], tau: &[f64], dt: f64, integrator: Integrator, opts: &StepOptions) -> Result<()> {
    model.check_dynamics_args(q, v, "tau", tau, opts.f_ext)?;
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(Error::InvalidArgument { argument: "dt".into(), message: format!("must be positive and finite, got {dt}") });
    }
    if let Integrator::Dopri5 { .. } = integrator {
        return Err(Error::InvalidArgument {
            argument: "integrator".into(),
            message: "a single step needs a fixed-step integrator (euler, semi_implicit_euler, rk4), not dopri5".into(),
        });
    }
    Ok(())
}


/// `out = dexp⁻¹(ξ) u`, joint by joint.
pub(crate) fn dexp_inv(model: &Model, xi: &[f64], u: &[f64], out: &mut [f64]) {
    model.for_each_coordinate_joint(|_, j, _, iv| {
        let r = iv..iv + j.nv();
        j.model.dexp_inv(&xi[r.clone()], &u[r.clone()], &mut out[r]);
    });
}

/// Magnitude of each velocity coordinate's configuration counterpart (error scaling of Dopri5).
fn coordinate_magnitudes(model: &Model, q: &[f64], out: &mut [f64]) {
    model.for_each_coordinate_joint(|_, j, iq, iv| {
        match j.model {
            JointModel::Floating => {
                out[iv..iv + 3].iter_mut().for_each(|x| *x = 1.0);
                for k in 0..3 {
                    out[iv + 3 + k] = q[iq + k].abs();
                }
            }
            JointModel::Planar { .. } => {
                out[iv] = q[iq].abs();
                out[iv + 1] = q[iq + 1].abs();
                out[iv + 2] = 1.0;
            }
            // rotation vectors: angles, scale 1 as the free-flyer's
            JointModel::Spherical => out[iv..iv + 3].iter_mut().for_each(|x| *x = 1.0),
            JointModel::Fixed => {}
            _ => out[iv] = q[iq].abs(),
        }
    });
}

impl Trajectory {
    /// Appends the sample (t, q, v, a), the controller τ of `dynamics` and the energies.
    fn record(&mut self, dynamics: &mut Dynamics, t: f64, q: &[f64], v: &[f64], a: &[f64]) -> Result<()> {
        let tr = self;
        tr.t.push(t);
        tr.q.extend_from_slice(q);
        tr.v.extend_from_slice(v);
        tr.a.extend_from_slice(a);
        tr.tau.extend_from_slice(dynamics.tau);
        let (t, u) = mechanical_energy(dynamics.model, dynamics.data, q, v)?;
        tr.kinetic_energy.push(t);
        tr.potential_energy.push(u);
        Ok(())
    }
}

/// A non-finite q or v, or a speed above `max_speed`, as [`Error::Diverged`] at time `t`.
pub(crate) fn check_state(model: &Model, t: f64, q: &[f64], v: &[f64], max_speed: f64) -> Result<()> {
    if let Some(k) = q.iter().position(|x| !x.is_finite()) {
        return Err(Error::Diverged { time: t, message: format!("q[{k}] became non-finite") });
    }
    if let Some(k) = v.iter().position(|x| !x.is_finite() || x.abs() > max_speed) {
        return Err(Error::Diverged {
            time: t,
            message: format!(
                "v[{k}] = {:e} (joint '{}') exceeds the speed limit {max_speed:e}",
                v[k],
                model.joints[model.coordinate_body(k)].name
            ),
        });
    }
    Ok(())
}

/// Simulates from `(q0, v0)` under `controller`; `progress(fraction)` is called now and then and
/// stops the run (with an error) when it returns `false`. Returns the trajectory, or the failure
/// with the samples recorded so far.
#[allow(clippy::result_large_err)] // returned once per run, with the whole trajectory anyway
pub fn simulate(
    model: &Model,
    q0: &[f64],
    v0: &[f64],
    opts: &SimOptions,
    controller: &mut dyn Controller,
    progress: &mut dyn FnMut(f64) -> bool,
) -> std::result::Result<Trajectory, SimFailure> {
    let mut rec = Trajectory { nq: model.nq, nv: model.nv, ..Default::default() };
    let result = run(model, q0, v0, opts, controller, progress, &mut rec);
    match result {
        Ok(()) => Ok(rec),
        Err(error) => Err(SimFailure { error, trajectory: rec }),
    }
}

fn validate(model: &Model, q0: &[f64], v0: &[f64], opts: &SimOptions) -> Result<()> {
    model.check_configuration("q0", q0)?;
    check_vec("v0", v0, model.nv)?;
    let bad = |argument: &str, message: String| Err(Error::InvalidArgument { argument: argument.into(), message });
    if !(opts.dt > 0.0 && opts.dt.is_finite()) {
        return bad("dt", format!("must be positive and finite, got {}", opts.dt));
    }
    if !(opts.t0.is_finite() && opts.t1.is_finite() && opts.t1 >= opts.t0 && (opts.t1 - opts.t0).is_finite()) {
        return bad("t_span", format!("must be finite with t1 ≥ t0, got ({}, {})", opts.t0, opts.t1));
    }
    // every output sample is recorded: refuse a run whose trajectory cannot fit in memory (it
    // would abort on allocation, or run for days) instead of starting it
    let samples = (opts.t1 - opts.t0) / opts.dt + 1.0;
    let bytes = samples * ((model.nq + 3 * model.nv + 3) * std::mem::size_of::<f64>()) as f64;
    if bytes > MAX_RECORD_BYTES {
        return bad(
            "t_span",
            format!(
                "({}, {}) with dt = {} asks for {samples:.3e} samples ({:.3e} GiB recorded, more than {} GiB): \
                 lengthen dt (the output interval) or shorten the run",
                opts.t0,
                opts.t1,
                opts.dt,
                bytes / GIB,
                MAX_RECORD_BYTES / GIB
            ),
        );
    }
    if let Some(f) = &opts.f_ext {
        model.check_f_ext(f)?;
    }
    if !(opts.max_speed > 0.0) {
        return bad("max_speed", format!("must be positive, got {}", opts.max_speed));
    }
    if let Some(g) = &opts.ground {
        g.check()?;
    }
    if (opts.ground.is_some() || opts.joint_limits) && opts.integrator != Integrator::SemiImplicitEuler {
        return bad(
            "integrator",
            format!(
                "{:?} cannot take contact or joint limits: they are solved by the velocity-level time-stepping scheme, \
                 semi_implicit_euler (v⁺ = v + h q̈ + M⁻¹Jᵀp, q⁺ = q ⊕ h v⁺)",
                opts.integrator
            ),
        );
    }
    Ok(())
}

const GIB: f64 = (1u64 << 30) as f64;
/// The largest trajectory [`simulate`] records (8 GiB).
const MAX_RECORD_BYTES: f64 = 8.0 * GIB;

fn run(
    model: &Model,
    q0: &[f64],
    v0: &[f64],
    opts: &SimOptions,
    controller: &mut dyn Controller,
    progress: &mut dyn FnMut(f64) -> bool,
    rec: &mut Trajectory,
) -> Result<()> {
    validate(model, q0, v0, opts)?;
    let (nq, nv) = (model.nq, model.nv);
    let (mut data, mut tau, mut tau_total) = (Data::new(model), vec![0.0; nv], vec![0.0; nv]);
    let mut dy = Dynamics {
        model,
        data: &mut data,
        controller,
        actuated_only: true,
        joint_dynamics: opts.joint_dynamics,
        f_ext: opts.f_ext.as_deref(),
        tau: &mut tau,
        tau_total: &mut tau_total,
    };
    let mut q = q0.to_vec();
    crate::model::configuration::normalize(model, &mut q)?;
    let mut v = v0.to_vec();
    let mut a = vec![0.0; nv];
    let span = opts.t1 - opts.t0;
    let n_out = if span == 0.0 { 0 } else { ((span / opts.dt) - 1e-9).ceil().max(1.0) as usize };
    let out_time = |k: usize| if k == n_out { opts.t1 } else { opts.t0 + k as f64 * opts.dt };
    dy.eval(opts.t0, &q, &v, &mut a)?;
    rec.record(&mut dy, opts.t0, &q, &v, &a)?;
    let report_every = (n_out / 200).max(1);
    let mut ws = Work::new(nq, nv);
    if opts.ground.is_some() || opts.joint_limits {
        let mut cw = ContactWork::new(model, opts.ground, opts.joint_limits);
        rec.ground = opts.ground;
        rec.n_contacts = cw.candidates.len();
        record_contacts(rec, &mut cw, model, &q)?;
        let taken = std::cell::Cell::new(0);
        let mut sample = |dy: &mut Dynamics, cw: &mut ContactWork, k: usize, t: f64, q: &[f64], v: &[f64], a: &[f64]| {
            rec.record(dy, t, q, v, a)?;
            record_contacts(rec, cw, model, q)?;
            if k % report_every == 0 && !progress(k as f64 / n_out as f64) {
                return Err(Error::Interrupted { time: t });
            }
            Ok(())
        };
        let r = contact_steps(model, &mut dy, &mut cw, &mut q, &mut v, &mut a, n_out, &out_time, opts.max_speed, &mut ws, &mut |_| taken.set(taken.get() + 1), &mut sample);
        rec.steps += taken.get();
        return r;
    }
    match opts.integrator {
        Integrator::Dopri5 { rtol, atol } => {
            dopri5(model, &mut dy, &mut q, &mut v, &mut a, opts, rtol, atol, n_out, &out_time, rec, &mut ws, progress)?;
        }
        scheme => {
            // steps taken: counted when a step is done, before its state is checked
            let taken = std::cell::Cell::new(0);
            let mut sample = |dy: &mut Dynamics, k: usize, t: f64, q: &[f64], v: &[f64], a: &[f64]| {
                rec.record(dy, t, q, v, a)?;
                if k % report_every == 0 && !progress(k as f64 / n_out as f64) {
                    return Err(Error::Interrupted { time: t });
                }
                Ok(())
            };
            let r = fixed_steps(model, &mut dy, scheme, &mut q, &mut v, &mut a, n_out, &out_time, opts.max_speed, &mut ws, &mut |_| taken.set(taken.get() + 1), &mut sample);
            rec.steps += taken.get();
            r?;
        }
    }
    Ok(())
}

/// Appends the contact arrays of a sample at q: the forces and the solve's figures of the step
/// that ended there (at the first sample those of a new `ContactWork`: zero forces, no sweeps,
/// converged).
fn record_contacts(rec: &mut Trajectory, cw: &mut ContactWork, model: &Model, q: &[f64]) -> Result<()> {
    if cw.ground.is_some() {
        let deepest = cw.points(model, q, Some(&mut rec.contact_points))?;
        rec.max_penetration.push(deepest);
        rec.contact_forces.extend(cw.forces.iter().flatten());
        rec.contact_normal_force_total.push(cw.normal_force_total());
    }
    rec.contact_sweeps.push(cw.sweeps);
    rec.contact_residual.push(cw.residual);
    rec.contact_converged.push(cw.converged);
    Ok(())
}

/// What [`contact_steps`] calls with each new sample `(dynamics, contact work, k, t, q, v, q̈)`.
pub(crate) type ContactSample<'a> = dyn FnMut(&mut Dynamics, &mut ContactWork, usize, f64, &[f64], &[f64], &[f64]) -> Result<()> + 'a;

/// The stepping loop with contact and joint limits ([`crate::simulation::contact`]), shared by
/// [`simulate`] and [`crate::simulation::rollout`]: the semi-implicit Euler step of
/// [`fixed_step`] with the contact solve between its velocity and position updates; then, as in
/// [`fixed_steps`], `before(k)`, the state check, q̈ at sample k and `sample`. `taken` counts the
/// steps.
#[allow(clippy::too_many_arguments)]
pub(crate) fn contact_steps(
    model: &Model,
    dy: &mut Dynamics,
    cw: &mut ContactWork,
    q: &mut [f64],
    v: &mut [f64],
    a: &mut [f64],
    n_out: usize,
    out_time: &dyn Fn(usize) -> f64,
    max_speed: f64,
    ws: &mut Work,
    before: &mut dyn FnMut(usize),
    sample: &mut ContactSample,
) -> Result<()> {
    let nv = model.nv;
    for k in 1..=n_out {
        let (t, t_next) = (out_time(k - 1), out_time(k));
        let h = t_next - t;
        // as fixed_step's SemiImplicitEuler, with the impulses between the two updates
        ws.v_new.copy_from_slice(v);
        for i in 0..nv {
            v[i] += h * a[i];
        }
        cw.solve(model, q, &ws.v_new, v, h).map_err(|e| match e {
            Error::Diverged { message, .. } => Error::Diverged { time: t, message },
            e => e,
        })?;
        integrate(model, q, v, h, &mut ws.qs)?;
        q.copy_from_slice(&ws.qs);
        before(k);
        check_state(model, t_next, q, v, max_speed)?;
        dy.eval(t_next, q, v, a)?;
        sample(dy, cw, k, t_next, q, v, a)?;
    }
    Ok(())
}

/// What [`fixed_steps`] calls with each new sample `(dynamics, k, t, q, v, q̈)`, the controller τ in
/// `dynamics.tau`.
pub(crate) type Sample<'a> = dyn FnMut(&mut Dynamics, usize, f64, &[f64], &[f64], &[f64]) -> Result<()> + 'a;

/// The stepping loop of the fixed-step schemes, shared by [`simulate`] and
/// [`crate::simulation::rollout`]: `n_out` steps of `scheme` from (q (nq), v (nv)) at
/// `out_time(0)`, with `a` (nv) = q̈ there, to the times `out_time(k)`; q, v, a end at the last
/// sample. After step k is taken, `before(k)` is called (an open-loop input switches to its row k
/// there), the new state is checked ([`check_state`]), q̈ is evaluated at sample k and `sample`
/// gets it.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fixed_steps(
    model: &Model,
    dy: &mut Dynamics,
    scheme: Integrator,
    q: &mut [f64],
    v: &mut [f64],
    a: &mut [f64],
    n_out: usize,
    out_time: &dyn Fn(usize) -> f64,
    max_speed: f64,
    ws: &mut Work,
    before: &mut dyn FnMut(usize),
    sample: &mut Sample,
) -> Result<()> {
    for k in 1..=n_out {
        let (t, t_next) = (out_time(k - 1), out_time(k));
        let h = t_next - t;
        let mut eval = |t: f64, q: &[f64], v: &[f64], a: &mut [f64]| dy.eval(t, q, v, a);
        fixed_step(model, &mut eval, scheme, t, h, q, v, a, ws)?;
        before(k);
        check_state(model, t_next, q, v, max_speed)?;
        dy.eval(t_next, q, v, a)?;
        sample(dy, k, t_next, q, v, a)?;
    }
    Ok(())
}

/// Scratch vectors of the integrators, allocated once per run.
#[derive(Clone, Debug)]
pub(crate) struct Work {
    xi: Vec<f64>,
    vs: Vec<f64>,
    qs: Vec<f64>,
    kxi: Vec<Vec<f64>>,
    kv: Vec<Vec<f64>>,
    tmp: Vec<f64>,
    mag0: Vec<f64>,
    mag1: Vec<f64>,
    q_new: Vec<f64>,
    v_new: Vec<f64>,
    xi_new: Vec<f64>,
}

impl Work {
    pub(crate) fn new(nq: usize, nv: usize) -> Work {
        Work {
            xi: vec![0.0; nv],
            vs: vec![0.0; nv],
            qs: vec![0.0; nq],
            kxi: vec![vec![0.0; nv]; 7],
            kv: vec![vec![0.0; nv]; 7],
            tmp: vec![0.0; nv],
            mag0: vec![0.0; nv],
            mag1: vec![0.0; nv],
            q_new: vec![0.0; nq],
            v_new: vec![0.0; nv],
            xi_new: vec![0.0; nv],
        }
    }
}

/// The right-hand side `(t, q, v, q̈ out)` evaluated by the integrators.
type Rhs<'a> = dyn FnMut(f64, &[f64], &[f64], &mut [f64]) -> Result<()> + 'a;

/// The stage times of the classical RK4 (fractions of the step).
pub(crate) const RK4_C: [f64; 4] = [0.0, 0.5, 0.5, 1.0];

/// One step of a fixed-step scheme from (t, q, v) with `a0` = q̈ there; updates q, v in place.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fixed_step(
    model: &Model,
    eval: &mut Rhs,
    scheme: Integrator,
    t: f64,
    h: f64,
    q: &mut [f64],
    v: &mut [f64],
    a0: &[f64],
    ws: &mut Work,
) -> Result<()> {
    let nv = model.nv;
    match scheme {
        Integrator::Euler => {
            integrate(model, q, v, h, &mut ws.qs)?;
            q.copy_from_slice(&ws.qs);
            for k in 0..nv {
                v[k] += h * a0[k];
            }
        }
        Integrator::SemiImplicitEuler => {
            for k in 0..nv {
                v[k] += h * a0[k];
            }
            integrate(model, q, v, h, &mut ws.qs)?;
            q.copy_from_slice(&ws.qs);
        }
        Integrator::Rk4 => {
            // stages in exponential coordinates at q: (ξ_i, v_i), slopes kξ_i = dexp⁻¹(ξ_i) v_i, kv_i = a_i
            const C: [f64; 4] = RK4_C;
            ws.kxi[0].copy_from_slice(v);
            ws.kv[0].copy_from_slice(a0);
            for s in 1..4 {
                for k in 0..nv {
                    ws.xi[k] = C[s] * h * ws.kxi[s - 1][k];
                    ws.vs[k] = v[k] + C[s] * h * ws.kv[s - 1][k];
                }
                integrate(model, q, &ws.xi, 1.0, &mut ws.qs)?;
                eval(t + C[s] * h, &ws.qs, &ws.vs, &mut ws.kv[s])?;
                dexp_inv(model, &ws.xi, &ws.vs, &mut ws.kxi[s]);
            }
            for k in 0..nv {
                ws.xi[k] = h / 6.0 * (ws.kxi[0][k] + 2.0 * ws.kxi[1][k] + 2.0 * ws.kxi[2][k] + ws.kxi[3][k]);
                v[k] += h / 6.0 * (ws.kv[0][k] + 2.0 * ws.kv[1][k] + 2.0 * ws.kv[2][k] + ws.kv[3][k]);
            }
            integrate(model, q, &ws.xi, 1.0, &mut ws.qs)?;
            q.copy_from_slice(&ws.qs);
        }
        Integrator::Dopri5 { .. } => unreachable!("adaptive scheme handled by dopri5()"),
    }
    Ok(())
}

// Dormand–Prince 5(4) tableau
const DP_C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const DP_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// 5th-order weights minus 4th-order weights (the error estimate).
const DP_E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

#[allow(clippy::too_many_arguments)]
fn dopri5(
    model: &Model,
    dy: &mut Dynamics,
    q: &mut [f64],
    v: &mut [f64],
    a: &mut [f64],
    opts: &SimOptions,
    rtol: f64,
    atol: f64,
    n_out: usize,
    out_time: &dyn Fn(usize) -> f64,
    rec: &mut Trajectory,
    ws: &mut Work,
    progress: &mut dyn FnMut(f64) -> bool,
) -> Result<()> {
    let nv = model.nv;
    let mut t = opts.t0;
    let mut h = opts.dt.min(opts.t1 - opts.t0).max(1e-12);
    let mut next_out = 1;
    let mut attempts = 0usize;
    let mut a_out = vec![0.0; nv];
    let mut q_out = vec![0.0; model.nq];
    let mut v_out = vec![0.0; nv];
    let mut last_report = 0.0;
    while next_out <= n_out {
        attempts += 1;
        if attempts > opts.max_steps {
            return Err(Error::Diverged { time: t, message: format!("more than {} integrator steps", opts.max_steps) });
        }
        h = h.min(opts.t1 - t);
        // stage 1 is the FSAL evaluation at (t, q, v)
        ws.kxi[0].copy_from_slice(v);
        ws.kv[0].copy_from_slice(a);
        for s in 1..7 {
            for k in 0..nv {
                let mut dxi = 0.0;
                let mut dv = 0.0;
                for l in 0..s {
                    dxi += DP_A[s][l] * ws.kxi[l][k];
                    dv += DP_A[s][l] * ws.kv[l][k];
                }
                ws.xi[k] = h * dxi;
                ws.vs[k] = v[k] + h * dv;
            }
            integrate(model, q, &ws.xi, 1.0, &mut ws.qs)?;
            dy.eval(t + DP_C[s] * h, &ws.qs, &ws.vs, &mut ws.kv[s])?;
            dexp_inv(model, &ws.xi, &ws.vs, &mut ws.kxi[s]);
        }
        // stage 7 sits at the 5th-order solution
        ws.q_new.copy_from_slice(&ws.qs);
        ws.v_new.copy_from_slice(&ws.vs);
        ws.xi_new.copy_from_slice(&ws.xi);
        coordinate_magnitudes(model, q, &mut ws.mag0);
        coordinate_magnitudes(model, &ws.q_new, &mut ws.mag1);
        let mut err2 = 0.0;
        for k in 0..nv {
            let (mut ex, mut ev) = (0.0, 0.0);
            for s in 0..7 {
                ex += DP_E[s] * ws.kxi[s][k];
                ev += DP_E[s] * ws.kv[s][k];
            }
            let sx = atol + rtol * ws.mag0[k].max(ws.mag1[k]);
            let sv = atol + rtol * v[k].abs().max(ws.v_new[k].abs());
            err2 += (h * ex / sx).powi(2) + (h * ev / sv).powi(2);
        }
        let err = (err2 / (2 * nv).max(1) as f64).sqrt();
        if !err.is_finite() {
            return Err(Error::Diverged { time: t, message: "the error estimate became non-finite".into() });
        }
        let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
        if err > 1.0 {
            rec.rejected_steps += 1;
            h *= factor.min(1.0);
            if h < 1e-14 * t.abs().max(1.0) {
                return Err(Error::Diverged { time: t, message: format!("step size underflow (h = {h:e})") });
            }
            continue;
        }
        // accepted: samples inside (t, t + h] by Hermite interpolation of (ξ, v)
        let t_new = t + h;
        rec.steps += 1;
        check_state(model, t_new, &ws.q_new, &ws.v_new, opts.max_speed)?;
        while next_out <= n_out && out_time(next_out) <= t_new + 1e-12 * t_new.abs().max(1.0) {
            let to = out_time(next_out);
            let th = ((to - t) / h).clamp(0.0, 1.0);
            let (h00, h10, h01, h11) =
                (2.0 * th.powi(3) - 3.0 * th * th + 1.0, th.powi(3) - 2.0 * th * th + th, -2.0 * th.powi(3) + 3.0 * th * th, th.powi(3) - th * th);
            for k in 0..nv {
                ws.tmp[k] = h10 * h * ws.kxi[0][k] + h01 * ws.xi_new[k] + h11 * h * ws.kxi[6][k];
                v_out[k] = h00 * v[k] + h10 * h * ws.kv[0][k] + h01 * ws.v_new[k] + h11 * h * ws.kv[6][k];
            }
            integrate(model, q, &ws.tmp, 1.0, &mut q_out)?;
            dy.eval(to, &q_out, &v_out, &mut a_out)?;
            rec.record(dy, to, &q_out, &v_out, &a_out)?;
            next_out += 1;
        }
        t = t_new;
        q.copy_from_slice(&ws.q_new);
        v.copy_from_slice(&ws.v_new);
        a.copy_from_slice(&ws.kv[6]);
        h *= factor;
        let frac = (t - opts.t0) / (opts.t1 - opts.t0);
        if frac - last_report >= 0.005 {
            last_report = frac;
            if !progress(frac) {
                return Err(Error::Interrupted { time: t });
            }
        }
    }
    Ok(())
}
