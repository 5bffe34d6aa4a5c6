//! Rollouts: many runs of the fixed-step simulation loop of [`simulate`](crate::simulate), each
//! from its own initial state, with the same options.
//!
//! A run is the loop `simulate` runs (the same [`fixed_steps`], the same right-hand side), so run
//! `i` of a rollout is bit for bit `simulate` from `(q0[i], v0[i])` over `(0, steps·dt)` with the
//! same integrator, controller, joint dynamics and external wrenches. What differs is what is
//! kept: q and v at the `steps + 1` sample times `k·dt` and the τ applied over each step (the
//! controller's τ at the step's start, or row k of an open-loop input held over step k), written
//! into caller-owned rows instead of a growing [`Trajectory`](crate::Trajectory), and no energies.
//! A run that fails (diverges, or meets a singular inertia) stops there: its later rows are NaN and
//! its [`RunOutcome`] holds the error; the other runs are not affected.
//!
//! Only fixed-step schemes (`Euler`, `SemiImplicitEuler`, `Rk4`) are accepted: `Dopri5` adapts
//! its steps and has no fixed step to roll out on (use `simulate` per run).

use std::cell::Cell;

use crate::error::{check_len, check_vec, Error, Result};
use crate::model::configuration::normalize;
use crate::model::data::Data;
use crate::model::Model;
use crate::simulation::controller::Controller;
use crate::simulation::simulate::{fixed_steps, Dynamics, Integrator, Work};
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
}

impl Default for RolloutOptions {
    fn default() -> Self {
        RolloutOptions { steps: 1000, dt: 1e-3, integrator: Integrator::Rk4, joint_dynamics: false, f_ext: None, max_speed: 1e6 }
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
    let (nq, nv, steps) = (model.nq, model.nv, opts.steps);
    check_len("q0", q0.len(), nq)?;
    check_len("v0", v0.len(), nv)?;
    if let Some(r) = &rec.q {
        check_len("q (record)", r.len(), (steps + 1) * nq)?;
    }
    if let Some(r) = &rec.v {
        check_len("v (record)", r.len(), (steps + 1) * nv)?;
    }
    if let Some(r) = &rec.tau {
        check_len("tau (record)", r.len(), steps * nv)?;
    }
    let RolloutWork { data, work: ws, tau, tau_total, q, v, a } = work;
    let row = Cell::new(0);
    let mut open_loop;
    let controller: &mut dyn Controller = match inputs {
        Inputs::Controller(c) => c,
        Inputs::OpenLoop(rows) => {
            open_loop = OpenLoop { tau: rows, row: &row };
            &mut open_loop
        }
    };
    let mut dy = Dynamics {
        model,
        data,
        controller,
        joint_dynamics: opts.joint_dynamics,
        f_ext: opts.f_ext.as_deref(),
        tau,
        tau_total,
    };
    let mut samples = 0usize;
    let mut write = |k: usize, q: &[f64], v: &[f64], tau: &[f64]| {
        if let Some(r) = rec.q.as_deref_mut() {
            r[k * nq..(k + 1) * nq].copy_from_slice(q);
        }
        if let Some(r) = rec.v.as_deref_mut() {
            r[k * nv..(k + 1) * nv].copy_from_slice(v);
        }
        if k < steps {
            if let Some(r) = rec.tau.as_deref_mut() {
                r[k * nv..(k + 1) * nv].copy_from_slice(tau);
            }
        }
    };
    let result = (|| -> Result<()> {
        // the start of `simulate`'s loop: q0 normalised, q̈ and τ at sample 0
        q.copy_from_slice(q0);
        normalize(model, q)?;
        v.copy_from_slice(v0);
        dy.eval(0.0, q, v, a)?;
        write(0, q, v, dy.tau);
        samples = 1;
        let out_time = |k: usize| opts.time(k);
        let mut before = |k: usize| row.set(k.min(steps.saturating_sub(1)));
        let mut sample = |dy: &mut Dynamics, k: usize, _t: f64, q: &[f64], v: &[f64], _a: &[f64]| {
            write(k, q, v, dy.tau);
            samples = k + 1;
            Ok(())
        };
        fixed_steps(model, &mut dy, opts.integrator, q, v, a, steps, &out_time, opts.max_speed, ws, &mut before, &mut sample)
    })();
    let Err(error) = result else { return Ok(RunOutcome { samples, failed_at: None, error: None }) };
    // the rows of the samples not reached
    if let Some(r) = rec.q {
        r[samples * nq..].iter_mut().for_each(|x| *x = f64::NAN);
    }
    if let Some(r) = rec.v {
        r[samples * nv..].iter_mut().for_each(|x| *x = f64::NAN);
    }
    if let Some(r) = rec.tau {
        r[(samples * nv).min(steps * nv)..].iter_mut().for_each(|x| *x = f64::NAN);
    }
    let failed_at = match &error {
        Error::Diverged { time, .. } | Error::Interrupted { time } => *time,
        _ => opts.time(samples),
    };
    Ok(RunOutcome { samples, failed_at: Some(failed_at), error: Some(error) })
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
/// Checks everything first; returns each run's [`RunOutcome`]. (The Python binding runs the same
/// [`rollout_run`] in parallel.)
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
    let mut work = RolloutWork::new(model);
    let qs = split_rows(rec.q, n, (steps + 1) * nq);
    let vs = split_rows(rec.v, n, (steps + 1) * nv);
    let ts = split_rows(rec.tau, n, steps * nv);
    let mut out = Vec::with_capacity(n);
    for (i, ((q, v), t)) in qs.into_iter().zip(vs).zip(ts).enumerate() {
        let inputs = match tau {
            Some((rows, true)) => Inputs::OpenLoop(&rows[i * steps * nv..(i + 1) * steps * nv]),
            Some((rows, false)) => Inputs::OpenLoop(rows),
            None => Inputs::Controller(&mut *controller),
        };
        let r = RunRecord { q, v, tau: t };
        out.push(rollout_run(model, &mut work, &q0[i * nq..(i + 1) * nq], &v0[i * nv..(i + 1) * nv], opts, inputs, r)?);
    }
    Ok(out)
}
