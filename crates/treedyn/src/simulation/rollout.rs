//! Rollouts: many runs of the fixed-step simulation loop of [`simulate`](crate::simulate), each
//! from its own initial state, with the same options.
//!
//! A run is the loop `simulate` runs (the same `fixed_steps`, the same right-hand side), so run
//! `i` of a rollout is bit for bit `simulate` from `(q0[i], v0[i])` over `(0, steps·dt)` with the
//! same integrator, controller, joint dynamics and external wrenches. What differs is what is
//! kept: q and v at the `steps + 1` sample times `k·dt` and the τ applied over each step (the
//! controller's τ at the step's start, or row k of an open-loop input held over step k), written
//! into caller-owned rows instead of a growing [`Trajectory`](crate::Trajectory), and no energies.
//! As in `simulate`, a controller's τ acts on the actuated coordinates only ([`Model::actuated`]):
//! it is set to zero on the others (and recorded so); an open-loop input is applied as given, on
//! every coordinate, as [`crate::step`] applies its τ.
//! A run that fails (diverges, or meets a singular inertia) stops there: its later rows are NaN and
//! its [`RunOutcome`] holds the error; the other runs are not affected.
//!
//! Only fixed-step schemes (`Euler`, `SemiImplicitEuler`, `Rk4`) are accepted: `Dopri5` adapts
//! its steps and has no fixed step to roll out on (use `simulate` per run).
//!
//! SIMD across runs: [`rollout_lanes`] steps four runs in lockstep, their right-hand sides through
//! the four-lane ABA ([`aba_lanes`], bit for bit the single-state one), the rest of the step lane
//! by lane with `fixed_step`'s operations in its order, so each run is still bit for bit
//! `simulate`'s. It applies without external wrenches on models the lanes handle (no planar
//! joint); a lane that fails sends the four runs on one by one from their last common sample.

use std::cell::Cell;

use crate::error::{check_len, check_vec, Error, Result};
use crate::model::configuration::normalize;
use crate::model::data::Data;
use crate::model::Model;
use crate::simulation::controller::Controller;
use crate::model::configuration::integrate;
use crate::simd::lanes::{aba_lanes, supports_aba, AbaLaneData, LANES};
use crate::simulation::contact::{ContactWork, Ground};
use crate::simulation::simulate::{check_state, contact_steps, dexp_inv, fixed_steps, total_joint_forces, Dynamics, Integrator, StepOptions, Work, RK4_C};
use crate::spatial::Force;

/// The settings shared by every run of a rollout.
#[derive(Clone, Debug)]
pub struct RolloutOptions {
    /// Steps per run; each run has `steps + 1` samples at times `k·dt`.
    pub steps: usize,
    /// The step (s).
    pub dt: f64,
    /// A fixed-step scheme (`Euler`, `SemiImplicitEuler`, `Rk4`).
    pub integrator: Integrator,
    /// Apply the joints' damping, Coulomb friction and springs (as [`crate::SimOptions::joint_dynamics`]).
    pub joint_dynamics: bool,
    /// Constant external wrenches per body (`n_bodies`, body frames), if any.
    pub f_ext: Option<Vec<Force>>,
    /// A speed (any |v_i|) above which a run is declared divergent.
    pub max_speed: f64,
    /// A ground to stand on, as [`crate::SimOptions::ground`] (needs `SemiImplicitEuler`; runs
    /// one by one, not through the lanes).
    pub ground: Option<Ground>,
    /// Hold the joints' position limits, as [`crate::SimOptions::joint_limits`].
    pub joint_limits: bool,
}

impl Default for RolloutOptions {
    fn default() -> Self {
        RolloutOptions { steps: 1000, dt: 1e-3, integrator: Integrator::Rk4, joint_dynamics: false, f_ext: None, max_speed: 1e6, ground: None, joint_limits: false }
    }
}

impl RolloutOptions {
    /// Checks the options against `model`: `dt` positive and finite, a fixed-step integrator,
    /// `f_ext` of `n_bodies` finite wrenches, `max_speed` positive.
    pub fn check(&self, model: &Model) -> Result<()> {
        let bad = |argument: &str, message: String| Err(Error::InvalidArgument { argument: argument.into(), message });
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return bad("dt", format!("must be positive and finite, got {}", self.dt));
        }
        if let Integrator::Dopri5 { .. } = self.integrator {
            return bad(
                "integrator",
                "a rollout takes fixed steps (euler, semi_implicit_euler, rk4); dopri5 adapts its steps: \
                 simulate each run with it instead"
                    .into(),
            );
        }
        if let Some(f) = &self.f_ext {
            model.check_f_ext(f)?;
        }
        if !(self.max_speed > 0.0) {
            return bad("max_speed", format!("must be positive, got {}", self.max_speed));
        }
        if let Some(g) = &self.ground {
            g.check()?;
        }
        if (self.ground.is_some() || self.joint_limits) && self.integrator != Integrator::SemiImplicitEuler {
            return bad(
                "integrator",
                format!("{:?} cannot take contact or joint limits: they need the time-stepping scheme semi_implicit_euler", self.integrator),
            );
        }
        Ok(())
    }

    /// The time of sample `k` (s): `k·dt`, as [`crate::simulate`] computes it over `(0, steps·dt)`.
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.dt
    }
}

/// Checks `n` initial states, `q0` (n × nq, each a valid configuration) and `v0` (n × nv, finite);
/// the error names the run (`q0[i]`).
pub fn check_initial_states(model: &Model, n: usize, q0: &[f64], v0: &[f64]) -> Result<()> {
    check_len("q0", q0.len(), n * model.nq)?;
    check_len("v0", v0.len(), n * model.nv)?;
    for i in 0..n {
        model.check_configuration(&format!("q0[{i}]"), &q0[i * model.nq..(i + 1) * model.nq])?;
        check_vec(&format!("v0[{i}]"), &v0[i * model.nv..(i + 1) * model.nv], model.nv)?;
    }
    Ok(())
}

/// Checks an open-loop input of `steps` rows of nv finite joint forces (`name`, e.g. `tau[3]`).
pub fn check_open_loop(model: &Model, name: &str, steps: usize, tau: &[f64]) -> Result<()> {
    check_len(name, tau.len(), steps * model.nv)?;
    if let Some(k) = tau.iter().position(|x| !x.is_finite()) {
        let nv = model.nv.max(1);
        return Err(Error::InvalidArgument {
            argument: name.into(),
            message: format!("non-finite value at step {}, joint coordinate {}", k / nv, k % nv),
        });
    }
    Ok(())
}

/// Where a run's joint forces come from.
pub enum Inputs<'a> {
    /// A controller `τ(t, q, v)`, evaluated at every integrator stage (as in `simulate`).
    Controller(&'a mut dyn Controller),
    /// An open-loop input: `steps` rows of nv joint forces, row k held over step k (zero-order
    /// hold: every stage of step k sees it).
    OpenLoop(&'a [f64]),
}

/// The rows a run writes; `None` skips that record.
#[derive(Default)]
pub struct RunRecord<'a> {
    /// Configurations ((steps + 1) × nq).
    pub q: Option<&'a mut [f64]>,
    /// Velocities ((steps + 1) × nv).
    pub v: Option<&'a mut [f64]>,
    /// Joint forces applied over each step (steps × nv): the controller's τ at the step's start,
    /// or the open-loop row (joint damping and friction not included).
    pub tau: Option<&'a mut [f64]>,
    /// With a ground ([`RolloutOptions::ground`]): the ground's force on each contact candidate
    /// ((steps + 1) × n_c × 3, world frame `[x, y, z]`, N; n_c = `model.contact_candidates().len()`),
    /// as [`crate::Trajectory::contact_forces`]: the impulses of the step that ended at the sample
    /// over its length, zero at sample 0.
    pub contact_forces: Option<&'a mut [f64]>,
    /// With a ground: the sum of the normal forces at each sample (steps + 1, N).
    pub contact_normal_force_total: Option<&'a mut [f64]>,
    /// With a ground: the deepest penetration of a candidate below the ground at each sample
    /// (steps + 1, m, ≥ 0).
    pub max_penetration: Option<&'a mut [f64]>,
}

/// How a run ended.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    /// Samples recorded (`steps + 1` when the run finished; rows from there on are NaN).
    pub samples: usize,
    /// The time of the failure (s); None when the run finished.
    pub failed_at: Option<f64>,
    /// Why the run stopped ([`Error::Diverged`] for a non-finite or too fast state); None when it
    /// finished.
    pub error: Option<Error>,
}

/// The scratch of one worker: reused from run to run, so a run allocates nothing once it exists.
pub struct RolloutWork {
    data: Data,
    /// The contact solve, made when a run first needs it (for its ground and limits).
    contact: Option<ContactWork>,
    work: Work,
    tau: Vec<f64>,
    tau_total: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

impl RolloutWork {
    /// Scratch for runs of `model`.
    pub fn new(model: &Model) -> RolloutWork {
        let (nq, nv) = (model.nq, model.nv);
        RolloutWork {
            data: Data::new(model),
            contact: None,
            work: Work::new(nq, nv),
            tau: vec![0.0; nv],
            tau_total: vec![0.0; nv],
            q: vec![0.0; nq],
            v: vec![0.0; nv],
            a: vec![0.0; nv],
        }
    }
}

/// An open-loop input as a controller: the row the loop last selected.
struct OpenLoop<'a> {
    tau: &'a [f64],
    row: &'a Cell<usize>,
}

impl Controller for OpenLoop<'_> {
    fn torque(&mut self, model: &Model, _: &mut Data, _: f64, _: &[f64], _: &[f64], tau: &mut [f64]) -> Result<()> {
        let nv = model.nv;
        let k = self.row.get();
        if self.tau.len() >= (k + 1) * nv {
            tau.copy_from_slice(&self.tau[k * nv..(k + 1) * nv]);
        } else {
            // steps = 0: no row, and no step to apply one to
            tau.iter_mut().for_each(|x| *x = 0.0);
        }
        Ok(())
    }
}

impl RunRecord<'_> {
    /// Writes sample `k` (q, v, and the τ of step k when k < steps).
    fn write(&mut self, k: usize, steps: usize, q: &[f64], v: &[f64], tau: &[f64]) {
        let (nq, nv) = (q.len(), v.len());
        if let Some(r) = self.q.as_deref_mut() {
            r[k * nq..(k + 1) * nq].copy_from_slice(q);
        }
        if let Some(r) = self.v.as_deref_mut() {
            r[k * nv..(k + 1) * nv].copy_from_slice(v);
        }
        if k < steps {
            if let Some(r) = self.tau.as_deref_mut() {
                r[k * nv..(k + 1) * nv].copy_from_slice(tau);
            }
        }
    }

    /// Writes the contact records of sample `k` from the contact solve's last forces and the
    /// penetration at q.
    fn write_contact(&mut self, model: &Model, cw: &mut ContactWork, k: usize, q: &[f64]) -> Result<()> {
        let n_c = cw.candidates.len();
        let forces = cw.forces();
        if let Some(r) = self.contact_forces.as_deref_mut() {
            for (c, f) in forces.iter().enumerate() {
                r[(k * n_c + c) * 3..(k * n_c + c + 1) * 3].copy_from_slice(f);
            }
        }
        if let Some(r) = self.contact_normal_force_total.as_deref_mut() {
            r[k] = cw.normal_force_total();
        }
        if let Some(r) = self.max_penetration.as_deref_mut() {
            r[k] = cw.points(model, q, None)?;
        }
        Ok(())
    }

    fn has_contact_records(&self) -> bool {
        self.contact_forces.is_some() || self.contact_normal_force_total.is_some() || self.max_penetration.is_some()
    }

    /// Checks the lengths of the rows against `steps` and the model; contact records need a
    /// ground in `opts`.
    fn check(&self, model: &Model, opts: &RolloutOptions) -> Result<()> {
        let steps = opts.steps;
        if self.has_contact_records() {
            if opts.ground.is_none() {
                return Err(Error::InvalidArgument {
                    argument: "record".into(),
                    message: "contact forces and penetrations are recorded only in runs with a ground".into(),
                });
            }
            let n_c = model.contact_candidates().len();
            if let Some(r) = &self.contact_forces {
                check_len("contact_forces (record)", r.len(), (steps + 1) * n_c * 3)?;
            }
            if let Some(r) = &self.contact_normal_force_total {
                check_len("contact_normal_force_total (record)", r.len(), steps + 1)?;
            }
            if let Some(r) = &self.max_penetration {
                check_len("max_penetration (record)", r.len(), steps + 1)?;
            }
        }
        if let Some(r) = &self.q {
            check_len("q (record)", r.len(), (steps + 1) * model.nq)?;
        }
        if let Some(r) = &self.v {
            check_len("v (record)", r.len(), (steps + 1) * model.nv)?;
        }
        if let Some(r) = &self.tau {
            check_len("tau (record)", r.len(), steps * model.nv)?;
        }
        Ok(())
    }

    /// How a run that recorded `samples` samples ended with `result`; the rows not reached NaN.
    fn finish(self, model: &Model, opts: &RolloutOptions, samples: usize, result: Result<()>) -> RunOutcome {
        let Err(error) = result else { return RunOutcome { samples, failed_at: None, error: None } };
        let (nq, nv, steps) = (model.nq, model.nv, opts.steps);
        if let Some(r) = self.q {
            r[samples * nq..].iter_mut().for_each(|x| *x = f64::NAN);
        }
        if let Some(r) = self.v {
            r[samples * nv..].iter_mut().for_each(|x| *x = f64::NAN);
        }
        if let Some(r) = self.tau {
            r[(samples * nv).min(steps * nv)..].iter_mut().for_each(|x| *x = f64::NAN);
        }
        if let Some(r) = self.contact_forces {
            let width = r.len() / (steps + 1);
            r[samples * width..].iter_mut().for_each(|x| *x = f64::NAN);
        }
        for r in [self.contact_normal_force_total, self.max_penetration].into_iter().flatten() {
            r[samples..].iter_mut().for_each(|x| *x = f64::NAN);
        }
        let failed_at = match &error {
            Error::Diverged { time, .. } | Error::Interrupted { time } => *time,
            _ => opts.time(samples),
        };
        RunOutcome { samples, failed_at: Some(failed_at), error: Some(error) }
    }
}

/// One run from `(q0 (nq), v0 (nv))` under `opts` (checked beforehand with
/// [`RolloutOptions::check`], the state with [`check_initial_states`], an open-loop input with
/// [`check_open_loop`]): q0 is normalised as `simulate` does, then `opts.steps` steps; the rows of
/// `rec` are written sample by sample, NaN from a failure on. A bad `rec` length is the only error
/// returned; how the run ended is the [`RunOutcome`].
pub fn rollout_run(
    model: &Model,
    work: &mut RolloutWork,
    q0: &[f64],
    v0: &[f64],
    opts: &RolloutOptions,
    inputs: Inputs,
    mut rec: RunRecord,
) -> Result<RunOutcome> {
    check_len("q0", q0.len(), model.nq)?;
    check_len("v0", v0.len(), model.nv)?;
    rec.check(model, opts)?;
    let mut samples = 0;
    // the start of `simulate`'s loop: q0 normalised
    work.q.copy_from_slice(q0);
    let r = normalize(model, &mut work.q).and_then(|_| {
        work.v.copy_from_slice(v0);
        continue_run(model, work, 0, opts, inputs, &mut rec, &mut samples)
    });
    Ok(rec.finish(model, opts, samples, r))
}

/// The run from sample `k0`, whose state is in `work.q`, `work.v`: q̈ and τ evaluated there,
/// the sample recorded, then the steps to the end ([`fixed_steps`], on the times `k·dt` of the
/// whole run); `samples` counts the samples recorded.
fn continue_run(model: &Model, work: &mut RolloutWork, k0: usize, opts: &RolloutOptions, inputs: Inputs, rec: &mut RunRecord, samples: &mut usize) -> Result<()> {
    let steps = opts.steps;
    let RolloutWork { data, contact, work: ws, tau, tau_total, q, v, a } = work;
    let row = Cell::new(k0.min(steps.saturating_sub(1)));
    let mut open_loop;
    let actuated_only = matches!(inputs, Inputs::Controller(_));
    let controller: &mut dyn Controller = match inputs {
        Inputs::Controller(c) => c,
        Inputs::OpenLoop(rows) => {
            open_loop = OpenLoop { tau: rows, row: &row };
            &mut open_loop
        }
    };
    let mut dy = Dynamics { model, data, controller, actuated_only, joint_dynamics: opts.joint_dynamics, f_ext: opts.f_ext.as_deref(), tau, tau_total };
    dy.eval(opts.time(k0), q, v, a)?;
    rec.write(k0, steps, q, v, dy.tau);
    *samples = k0 + 1;
    let out_time = |j: usize| opts.time(k0 + j);
    let mut before = |j: usize| row.set((k0 + j).min(steps.saturating_sub(1)));
    let mut sample = |dy: &mut Dynamics, j: usize, _t: f64, q: &[f64], v: &[f64], _a: &[f64]| {
        rec.write(k0 + j, steps, q, v, dy.tau);
        *samples = k0 + j + 1;
        Ok(())
    };
    if opts.ground.is_some() || opts.joint_limits {
        // run by run from sample 0 (no lanes), the warm start of simulate's first step
        if !contact.as_ref().is_some_and(|c| c.is_for(opts.ground, opts.joint_limits)) {
            *contact = Some(ContactWork::new(model, opts.ground, opts.joint_limits));
        }
        let cw = contact.as_mut().expect("made above");
        cw.reset();
        // (write_contact writes only the records asked for)
        rec.write_contact(model, cw, k0, q)?;
        let mut csample = |dy: &mut Dynamics, cw: &mut ContactWork, j: usize, _t: f64, q: &[f64], v: &[f64], _a: &[f64]| {
            rec.write(k0 + j, steps, q, v, dy.tau);
            rec.write_contact(model, cw, k0 + j, q)?;
            *samples = k0 + j + 1;
            Ok(())
        };
        return contact_steps(model, &mut dy, cw, q, v, a, steps - k0, &out_time, opts.max_speed, ws, &mut before, &mut csample);
    }
    fixed_steps(model, &mut dy, opts.integrator, q, v, a, steps - k0, &out_time, opts.max_speed, ws, &mut before, &mut sample)
}

/// Where the joint forces of [`LANES`] runs in lockstep come from ([`rollout_lanes`]).
pub enum LaneInputs<'a> {
    /// One controller for all of them (called lane after lane; the built-in ones keep no state
    /// between calls).
    Controller(&'a mut dyn Controller),
    /// An open-loop input per lane, as [`Inputs::OpenLoop`].
    OpenLoop([&'a [f64]; LANES]),
}

/// The scratch of [`rollout_lanes`]: the four-lane ABA workspace and per-lane state and stages.
pub struct LaneWork {
    aba: AbaLaneData,
    q: [Vec<f64>; LANES],
    v: [Vec<f64>; LANES],
    a: [Vec<f64>; LANES],
    qn: [Vec<f64>; LANES],
    vn: [Vec<f64>; LANES],
    an: [Vec<f64>; LANES],
    qs: [Vec<f64>; LANES],
    vs: [Vec<f64>; LANES],
    xi: [Vec<f64>; LANES],
    kxi: [[Vec<f64>; LANES]; 4],
    kv: [[Vec<f64>; LANES]; 4],
    tau: [Vec<f64>; LANES],
    tau_total: [Vec<f64>; LANES],
}

impl LaneWork {
    /// Scratch for runs of `model`.
    pub fn new(model: &Model) -> LaneWork {
        let (nq, nv) = (model.nq, model.nv);
        let lanes = |n: usize| -> [Vec<f64>; LANES] { std::array::from_fn(|_| vec![0.0; n]) };
        LaneWork {
            aba: AbaLaneData::new(model),
            q: lanes(nq),
            v: lanes(nv),
            a: lanes(nv),
            qn: lanes(nq),
            vn: lanes(nv),
            an: lanes(nv),
            qs: lanes(nq),
            vs: lanes(nv),
            xi: lanes(nv),
            kxi: std::array::from_fn(|_| lanes(nv)),
            kv: std::array::from_fn(|_| lanes(nv)),
            tau: lanes(nv),
            tau_total: lanes(nv),
        }
    }
}

/// True when [`rollout_lanes`] takes its runs four at a time: a model [`aba_lanes`] handles and no
/// external wrenches (else it runs them one by one).
pub fn lanes_apply(model: &Model, opts: &RolloutOptions) -> bool {
    supports_aba(model) && opts.f_ext.is_none() && opts.ground.is_none() && !opts.joint_limits
}

fn as_refs(x: &[Vec<f64>; LANES]) -> [&[f64]; LANES] {
    std::array::from_fn(|l| x[l].as_slice())
}

/// q̈ of the four lanes at (t, q, v) into `a`, the applied τ into `tau`: the controller (or the
/// open-loop `row`) and the joint dynamics lane by lane, ABA across the lanes ([`aba_lanes`], bit
/// for bit [`crate::aba()`]). False on any error (the caller then replays the step run by run,
/// which meets the same error).
#[allow(clippy::too_many_arguments)]
fn eval_lanes(
    model: &Model,
    data: &mut Data,
    inputs: &mut LaneInputs,
    opts: &RolloutOptions,
    row: usize,
    t: f64,
    q: [&[f64]; LANES],
    v: [&[f64]; LANES],
    aba_ws: &mut AbaLaneData,
    tau: &mut [Vec<f64>; LANES],
    tau_total: &mut [Vec<f64>; LANES],
    a: &mut [Vec<f64>; LANES],
) -> bool {
    let nv = model.nv;
    let so = StepOptions { joint_dynamics: opts.joint_dynamics, f_ext: None };
    for l in 0..LANES {
        match inputs {
            LaneInputs::Controller(c) => {
                if c.torque(model, data, t, q[l], v[l], &mut tau[l]).is_err() {
                    return false;
                }
                // as Dynamics::eval: a controller acts on the actuated coordinates only
                model.mask_unactuated(&mut tau[l]);

            }
            LaneInputs::OpenLoop(rows) => {
                // as OpenLoop::torque
                if rows[l].len() >= (row + 1) * nv {
                    tau[l].copy_from_slice(&rows[l][row * nv..(row + 1) * nv]);
                } else {
                    tau[l].iter_mut().for_each(|x| *x = 0.0);
                }
            }
        }
        if tau[l].iter().any(|x| !x.is_finite()) {
            return false;
        }
        total_joint_forces(model, q[l], v[l], &tau[l], &so, &mut tau_total[l]);
    }
    let mut it = a.iter_mut();
    let out: [&mut [f64]; LANES] = std::array::from_fn(|_| it.next().expect("LANES").as_mut_slice());
    aba_lanes(model, aba_ws, q, v, as_refs(tau_total), out).is_ok()
}

/// Lane `l`'s inputs as one run's.
fn lane_inputs<'b>(inputs: &'b mut LaneInputs<'_>, l: usize) -> Inputs<'b> {
    match inputs {
        LaneInputs::Controller(c) => Inputs::Controller(&mut **c),
        LaneInputs::OpenLoop(rows) => Inputs::OpenLoop(rows[l]),
    }
}

/// [`LANES`] runs in lockstep, bit for bit [`rollout_run`] on each: the steps of `fixed_step`
/// (the same operations in the same order, lane by lane), with the right-hand side of the four
/// lanes evaluated together. When a lane fails (an error, a divergence), every lane
/// goes on run by run from the last sample all of them reached, so that the failing run stops
/// where `simulate` stops it and the others finish. Without [`lanes_apply`], runs them one by one.
/// Lane l runs from `q0[l]` (nq), `v0[l]` (nv) into the rows of `recs[l]` (as [`RunRecord`]),
/// its outcome at index l of the result; inputs checked beforehand as for [`rollout_run`] (a bad
/// record length is the only error returned); `work` serves the run-by-run part and the
/// controller's workspace.
#[allow(clippy::too_many_arguments)]
pub fn rollout_lanes(
    model: &Model,
    work: &mut RolloutWork,
    lw: &mut LaneWork,
    q0: [&[f64]; LANES],
    v0: [&[f64]; LANES],
    opts: &RolloutOptions,
    mut inputs: LaneInputs,
    mut recs: [RunRecord; LANES],
) -> Result<[RunOutcome; LANES]> {
    let (nv, steps) = (model.nv, opts.steps);
    for l in 0..LANES {
        check_len("q0", q0[l].len(), model.nq)?;
        check_len("v0", v0[l].len(), nv)?;
        recs[l].check(model, opts)?;
    }
    // the last sample every lane reached in lockstep
    let mut reached: Option<usize> = None;
    let lockstep = (|| -> Option<()> {
        if !lanes_apply(model, opts) {
            return None;
        }
        let LaneWork { aba, q, v, a, qn, vn, an, qs, vs, xi, kxi, kv, tau, tau_total } = &mut *lw;
        for l in 0..LANES {
            q[l].copy_from_slice(q0[l]);
            normalize(model, &mut q[l]).ok()?;
            v[l].copy_from_slice(v0[l]);
        }
        let data = &mut work.data;
        eval_lanes(model, data, &mut inputs, opts, 0, opts.time(0), as_refs(q), as_refs(v), aba, tau, tau_total, a).then_some(())?;
        for l in 0..LANES {
            recs[l].write(0, steps, &q[l], &v[l], &tau[l]);
        }
        reached = Some(0);
        for k in 0..steps {
            let (t, t_next) = (opts.time(k), opts.time(k + 1));
            let h = t_next - t;
            let row = k.min(steps.saturating_sub(1));
            match opts.integrator {
                Integrator::Euler => {
                    for l in 0..LANES {
                        integrate(model, &q[l], &v[l], h, &mut qn[l]).ok()?;
                        for i in 0..nv {
                            vn[l][i] = v[l][i] + h * a[l][i];
                        }
                    }
                }
                Integrator::SemiImplicitEuler => {
                    for l in 0..LANES {
                        for i in 0..nv {
                            vn[l][i] = v[l][i] + h * a[l][i];
                        }
                        integrate(model, &q[l], &vn[l], h, &mut qn[l]).ok()?;
                    }
                }
                Integrator::Rk4 => {
                    // fixed_step's RK4 in exponential coordinates at q, lane by lane
                    const C: [f64; 4] = RK4_C;
                    for l in 0..LANES {
                        kxi[0][l].copy_from_slice(&v[l]);
                        kv[0][l].copy_from_slice(&a[l]);
                    }
                    for s in 1..4 {
                        let (done, rest) = kv.split_at_mut(s);
                        for l in 0..LANES {
                            for i in 0..nv {
                                xi[l][i] = C[s] * h * kxi[s - 1][l][i];
                                vs[l][i] = v[l][i] + C[s] * h * done[s - 1][l][i];
                            }
                            integrate(model, &q[l], &xi[l], 1.0, &mut qs[l]).ok()?;
                        }
                        let ok = eval_lanes(model, data, &mut inputs, opts, row, t + C[s] * h, as_refs(qs), as_refs(vs), aba, tau, tau_total, &mut rest[0]);
                        ok.then_some(())?;
                        for l in 0..LANES {
                            dexp_inv(model, &xi[l], &vs[l], &mut kxi[s][l]);
                        }
                    }
                    for l in 0..LANES {
                        for i in 0..nv {
                            xi[l][i] = h / 6.0 * (kxi[0][l][i] + 2.0 * kxi[1][l][i] + 2.0 * kxi[2][l][i] + kxi[3][l][i]);
                            vn[l][i] = v[l][i] + h / 6.0 * (kv[0][l][i] + 2.0 * kv[1][l][i] + 2.0 * kv[2][l][i] + kv[3][l][i]);
                        }
                        integrate(model, &q[l], &xi[l], 1.0, &mut qn[l]).ok()?;
                    }
                }
                Integrator::Dopri5 { .. } => return None,
            }
            for l in 0..LANES {
                check_state(model, t_next, &qn[l], &vn[l], opts.max_speed).ok()?;
            }
            let row = (k + 1).min(steps.saturating_sub(1));
            eval_lanes(model, data, &mut inputs, opts, row, t_next, as_refs(qn), as_refs(vn), aba, tau, tau_total, an).then_some(())?;
            for l in 0..LANES {
                std::mem::swap(&mut q[l], &mut qn[l]);
                std::mem::swap(&mut v[l], &mut vn[l]);
                std::mem::swap(&mut a[l], &mut an[l]);
                recs[l].write(k + 1, steps, &q[l], &v[l], &tau[l]);
            }
            reached = Some(k + 1);
        }
        Some(())
    })();
    // done in lockstep, or the runs one by one from the last sample all lanes reached (from the
    // start when the lanes do not apply or the start failed)
    let mut outs: [Option<RunOutcome>; LANES] = Default::default();
    for (l, mut rec) in recs.into_iter().enumerate() {
        let outcome = match (lockstep, reached) {
            (Some(()), _) => RunOutcome { samples: steps + 1, failed_at: None, error: None },
            (None, None) => rollout_run(model, work, q0[l], v0[l], opts, lane_inputs(&mut inputs, l), rec)?,
            (None, Some(k)) => {
                work.q.copy_from_slice(&lw.q[l]);
                work.v.copy_from_slice(&lw.v[l]);
                let mut samples = 0;
                let r = continue_run(model, work, k, opts, lane_inputs(&mut inputs, l), &mut rec, &mut samples);
                rec.finish(model, opts, samples, r)
            }
        };
        outs[l] = Some(outcome);
    }
    Ok(outs.map(|o| o.expect("every lane's outcome is set above")))
}

/// The rows of run `i` of `n` in record arrays `q` (n × (steps + 1) × nq), `v` (n × (steps + 1) ×
/// nv) and `tau` (n × steps × nv), each optional.
fn split_rows(buf: Option<&mut [f64]>, n: usize, width: usize) -> Vec<Option<&mut [f64]>> {
    match buf {
        None => (0..n).map(|_| None).collect(),
        Some(_) if width == 0 => (0..n).map(|_| Some(&mut [][..])).collect(),
        Some(b) => b.chunks_mut(width).map(Some).collect(),
    }
}

/// `n` runs one after the other on this thread: run i from `q0` row i (n × nq) and `v0` row i
/// (n × nv), under `controller` (the same one for every run) or, when `tau` is given, an open-loop
/// input of `steps` rows of nv (one for all runs, `per_run` false) or n of them (`per_run` true,
/// n × steps × nv). Record arrays as [`RunRecord`], n runs deep (`q` n × (steps + 1) × nq, …).
/// Checks everything first; returns each run's [`RunOutcome`]. Runs go four at a time through
/// [`rollout_lanes`] where [`lanes_apply`], the rest through [`rollout_run`]. (The Python binding
/// runs the same functions in parallel.)
#[allow(clippy::too_many_arguments)]
pub fn rollout(
    model: &Model,
    n: usize,
    q0: &[f64],
    v0: &[f64],
    opts: &RolloutOptions,
    controller: &mut dyn Controller,
    tau: Option<(&[f64], bool)>,
    rec: RunRecord,
) -> Result<Vec<RunOutcome>> {
    let (nq, nv, steps) = (model.nq, model.nv, opts.steps);
    opts.check(model)?;
    check_initial_states(model, n, q0, v0)?;
    if let Some((t, per_run)) = tau {
        check_open_loop(model, "tau", if per_run { n * steps } else { steps }, t)?;
    }
    if let Some(r) = &rec.q {
        check_len("q (record)", r.len(), n * (steps + 1) * nq)?;
    }
    if let Some(r) = &rec.v {
        check_len("v (record)", r.len(), n * (steps + 1) * nv)?;
    }
    if let Some(r) = &rec.tau {
        check_len("tau (record)", r.len(), n * steps * nv)?;
    }
    // the contact records (each run checks that it has a ground)
    let n_c = if rec.has_contact_records() { model.contact_candidates().len() } else { 0 };
    if let Some(r) = &rec.contact_forces {
        check_len("contact_forces (record)", r.len(), n * (steps + 1) * n_c * 3)?;
    }
    for (r, name) in [(&rec.contact_normal_force_total, "contact_normal_force_total (record)"), (&rec.max_penetration, "max_penetration (record)")] {
        if let Some(r) = r {
            check_len(name, r.len(), n * (steps + 1))?;
        }
    }
    let mut work = RolloutWork::new(model);
    let mut lanes = LaneWork::new(model);
    let qs = split_rows(rec.q, n, (steps + 1) * nq);
    let vs = split_rows(rec.v, n, (steps + 1) * nv);
    let ts = split_rows(rec.tau, n, steps * nv);
    let fs = split_rows(rec.contact_forces, n, (steps + 1) * n_c * 3);
    let ns = split_rows(rec.contact_normal_force_total, n, steps + 1);
    let ps = split_rows(rec.max_penetration, n, steps + 1);
    let mut recs: Vec<RunRecord> = qs
        .into_iter()
        .zip(vs)
        .zip(ts)
        .zip(fs.into_iter().zip(ns).zip(ps))
        .map(|(((q, v), tau), ((contact_forces, contact_normal_force_total), max_penetration))| RunRecord { q, v, tau, contact_forces, contact_normal_force_total, max_penetration })
        .collect();
    let rows = |i: usize| match tau {
        Some((rows, true)) => &rows[i * steps * nv..(i + 1) * steps * nv],
        Some((rows, false)) => rows,
        None => &[],
    };
    let (q_row, v_row) = (|i: usize| &q0[i * nq..(i + 1) * nq], |i: usize| &v0[i * nv..(i + 1) * nv]);
    let mut out = Vec::with_capacity(n);
    // four at a time in lockstep where the lanes apply, the rest one by one
    let grouped = if lanes_apply(model, opts) { n / LANES * LANES } else { 0 };
    let rest = recs.split_off(grouped);
    let mut it = recs.into_iter();
    for g in 0..grouped / LANES {
        let group: [RunRecord; LANES] = std::array::from_fn(|_| it.next().expect("a group of LANES"));
        let first = g * LANES;
        let inputs = match tau {
            Some(_) => LaneInputs::OpenLoop(std::array::from_fn(|l| rows(first + l))),
            None => LaneInputs::Controller(&mut *controller),
        };
        let q: [&[f64]; LANES] = std::array::from_fn(|l| q_row(first + l));
        let v: [&[f64]; LANES] = std::array::from_fn(|l| v_row(first + l));
        out.extend(rollout_lanes(model, &mut work, &mut lanes, q, v, opts, inputs, group)?);
    }
    for (k, r) in rest.into_iter().enumerate() {
        let i = grouped + k;
        let inputs = if tau.is_some() { Inputs::OpenLoop(rows(i)) } else { Inputs::Controller(&mut *controller) };
        out.push(rollout_run(model, &mut work, q_row(i), v_row(i), opts, inputs, r)?);
    }
    Ok(out)
}
