//! Rollouts: many runs of the simulation loop in one call, over rayon with the GIL released
//! (built-in controllers and open-loop inputs), or on the calling thread with the GIL held (a
//! Python callable controller). `treedyn.rollout` wraps this with chunks, `out=` arrays and a
//! progress bar.

use rayon::prelude::*;

use crate::prelude::*;
use crate::simulation::AnyController;
use treedyn::simd::lanes::LANES;
use treedyn::{Inputs, LaneInputs, LaneWork, RolloutOptions, RolloutWork, RunOutcome, RunRecord};

/// A float64 argument of any shape as a C-contiguous copy: (shape, values).
fn array_values(obj: &Bound<'_, PyAny>, name: &str, expected: &str) -> PyResult<(Vec<usize>, Vec<f64>)> {
    let np = obj.py().import("numpy")?;
    let arr = batch::real_array(obj, name)?;
    let conv = np.call_method1("require", (&arr, "float64", "CA")).ok();
    let Some(a) = conv.as_ref().and_then(|c| c.cast::<numpy::PyArrayDyn<f64>>().ok()) else {
        return Err(PyValueError::new_err(format!("argument '{name}' must be a float array of shape {expected}, got shape {}", shape_of(obj))));
    };
    // SAFETY: `require` returned a C-contiguous aligned float64 array, read while the GIL is held.
    let values = unsafe { a.as_slice() }.map_err(|e| PyValueError::new_err(format!("argument '{name}': {e}")))?.to_vec();
    Ok((a.shape().to_vec(), values))
}

/// Initial states: a (n, width) argument; its rows.
fn states(obj: &Bound<'_, PyAny>, name: &str, width: usize) -> PyResult<(usize, Vec<f64>)> {
    let bad = |shape: String| PyValueError::new_err(format!("argument '{name}' has shape {shape}, expected (N, {width}) (one row per run)"));
    let inp = input(obj, name, width, true).map_err(|_| bad(shape_of(obj)))?;
    let n = inp.rows.ok_or_else(|| bad(shape_of(obj)))?;
    Ok((n, inp.values().to_vec()))
}

/// The memory an output slice occupies.
fn span(s: &Option<&mut [f64]>) -> (usize, usize) {
    s.as_ref().map_or((0, 0), |s| (s.as_ptr() as usize, s.as_ptr() as usize + std::mem::size_of_val(*s)))
}

/// `n` slices of `width` of `buf` (run i's rows), or `n` Nones.
fn split(buf: Option<&mut [f64]>, n: usize, width: usize) -> Vec<Option<&mut [f64]>> {
    match buf {
        None => (0..n).map(|_| None).collect(),
        Some(_) if width == 0 => (0..n).map(|_| Some(&mut [][..])).collect(),
        Some(b) => b.chunks_mut(width).map(Some).collect(),
    }
}

#[pymethods]
impl PyModel {
    /// Runs `N` simulations (see `treedyn.rollout`, which wraps this): from the rows of `q0`
    /// (N, nq) and `v0` (N, nv), `steps` steps of `dt` each under `controller` (a spec of
    /// `treedyn.controllers`, a callable, or None for τ = 0) or the open-loop `tau` ((steps, nv)
    /// for every run or (N, steps, nv)). Writes the rows of run i into `q_out` (N, steps + 1, nq),
    /// `v_out` (N, steps + 1, nv) and `tau_out` (N, steps, nv) where given (float64,
    /// C-contiguous, writeable; NaN after a failure), and with a ground the contact records
    /// `contact_forces_out` (N, steps + 1, n_c, 3), `contact_normal_force_total_out` (N, steps + 1)
    /// and `max_penetration_out` (N, steps + 1) (n_c = `len(model.contact_candidates)`). Returns (samples recorded per run (N,), the
    /// failures as (run, time, "diverged" | "failed", message)).
    #[pyo3(signature = (q0, v0, steps, dt, integrator="rk4", controller=None, tau=None, joint_dynamics=false, f_ext=None, max_speed=1e6, q_out=None, v_out=None, tau_out=None, ground=None, joint_limits=false, contact_forces_out=None, contact_normal_force_total_out=None, max_penetration_out=None))]
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn _rollout<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        v0: &Bound<'py, PyAny>,
        steps: usize,
        dt: f64,
        integrator: &str,
        controller: Option<&Bound<'py, PyAny>>,
        tau: Option<&Bound<'py, PyAny>>,
        joint_dynamics: bool,
        f_ext: Option<&Bound<'py, PyAny>>,
        max_speed: f64,
        q_out: Option<&Bound<'py, PyAny>>,
        v_out: Option<&Bound<'py, PyAny>>,
        tau_out: Option<&Bound<'py, PyAny>>,
        ground: Option<(f64, f64, f64)>,
        joint_limits: bool,
        contact_forces_out: Option<&Bound<'py, PyAny>>,
        contact_normal_force_total_out: Option<&Bound<'py, PyAny>>,
        max_penetration_out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Vec<usize>, Vec<(usize, f64, &'static str, String)>)> {
        let model = &self.model;
        let (nq, nv) = (model.nq, model.nv);
        let opts = RolloutOptions {
            steps,
            dt,
            integrator: treedyn::Integrator::from_name(integrator, 1e-8, 1e-10).map_err(to_py)?,
            joint_dynamics,
            f_ext: self.f_ext(f_ext)?,
            max_speed,
            ground: ground.map(|(height, friction, restitution)| treedyn::Ground { height, friction, restitution }),
            joint_limits,
        };
        opts.check(model).map_err(to_py)?;
        let (n, q0) = states(q0, "q0", nq)?;
        let (nv0, v0) = states(v0, "v0", nv)?;
        if nv0 != n {
            return Err(PyValueError::new_err(format!("'q0' has {n} rows (runs) but 'v0' has {nv0}")));
        }
        treedyn::check_initial_states(model, n, &q0, &v0).map_err(to_py)?;
        // the open-loop input: (rows, one per run)
        let open_loop = match tau {
            Some(t) if !t.is_none() => {
                let expected = format!("({steps}, {nv}) or ({n}, {steps}, {nv}) (steps, nv) or (N, steps, nv)");
                let (shape, values) = array_values(t, "tau", &expected)?;
                let per_run = match shape.as_slice() {
                    [s, w] if *s == steps && *w == nv => false,
                    [m, s, w] if *m == n && *s == steps && *w == nv => true,
                    _ => return Err(PyValueError::new_err(format!("argument 'tau' has shape {}, expected {expected}", shape_of(t)))),
                };
                if per_run {
                    for i in 0..n {
                        treedyn::check_open_loop(model, &format!("tau[{i}]"), steps, &values[i * steps * nv..(i + 1) * steps * nv]).map_err(to_py)?;
                    }
                } else {
                    treedyn::check_open_loop(model, "tau", steps, &values).map_err(to_py)?;
                }
                Some((values, per_run))
            }
            _ => None,
        };
        let mut ctrl = match controller {
            Some(c) if !c.is_none() => {
                if open_loop.is_some() {
                    return Err(PyValueError::new_err("give either 'tau' (open loop) or 'controller', not both"));
                }
                Some(self.controller(py, c)?)
            }
            _ => None,
        };
        // the record arrays, checked (shape, float64, C-contiguous, writeable, aligned)
        let given = |o: Option<&Bound<'py, PyAny>>| o.is_some_and(|o| !o.is_none());
        // (contact records without a ground: refused by the core's RunRecord::check)
        let n_c = if given(contact_forces_out) { model.contact_candidates().len() } else { 0 };
        let arrays: [(_, _, Vec<usize>); 6] = [
            (q_out, "q_out", vec![n, steps + 1, nq]),
            (v_out, "v_out", vec![n, steps + 1, nv]),
            (tau_out, "tau_out", vec![n, steps, nv]),
            (contact_forces_out, "contact_forces_out", vec![n, steps + 1, n_c, 3]),
            (contact_normal_force_total_out, "contact_normal_force_total_out", vec![n, steps + 1]),
            (max_penetration_out, "max_penetration_out", vec![n, steps + 1]),
        ];
        let mut outs = Vec::with_capacity(arrays.len());
        for (o, name, shape) in &arrays {
            let (o, name) = (*o, *name);
            match o {
                Some(o) if !o.is_none() => {
                    let a = batch::output(py, Some(o), shape, &[], None)
                        .map_err(|e| PyValueError::new_err(format!("{name}: {}", e.value(py))))?;
                    outs.push(Some(a));
                }
                _ => outs.push(None),
            }
        }
        let mut slices: Vec<Option<&mut [f64]>> = Vec::with_capacity(arrays.len());
        for a in &outs {
            // SAFETY: checked C-contiguous and writeable; the arrays are held (`outs`) for the
            // whole call, and no two of the slices overlap (checked below).
            slices.push(match a {
                Some(a) => Some(unsafe { a.as_slice_mut() }.map_err(|e| PyValueError::new_err(e.to_string()))?),
                None => None,
            });
        }
        for i in 0..slices.len() {
            for j in i + 1..slices.len() {
                let ((a0, a1), (b0, b1)) = (span(&slices[i]), span(&slices[j]));
                if a0 < b1 && b0 < a1 {
                    return Err(PyValueError::new_err(format!("'{}' and '{}' share memory", arrays[i].1, arrays[j].1)));
                }
            }
        }
        let mut it = slices.into_iter();
        let mut next = |width: usize| split(it.next().flatten(), n, width);
        let (q_rows, v_rows, t_rows) = (next((steps + 1) * nq), next((steps + 1) * nv), next(steps * nv));
        let (f_rows, fn_rows, pen_rows) = (next((steps + 1) * n_c * 3), next(steps + 1), next(steps + 1));
        let runs: Vec<_> = q_rows
            .into_iter()
            .zip(v_rows)
            .zip(t_rows)
            .zip(f_rows.into_iter().zip(fn_rows).zip(pen_rows))
            .map(|(((q, v), tau), ((contact_forces, contact_normal_force_total), max_penetration))| RunRecord {
                q,
                v,
                tau,
                contact_forces,
                contact_normal_force_total,
                max_penetration,
            })
            .collect();
        let row = |w: usize, i: usize| i * w..(i + 1) * w;
        let inputs_of = |i: usize| -> Option<&[f64]> {
            open_loop.as_ref().map(|(rows, per_run)| if *per_run { &rows[row(steps * nv, i)] } else { &rows[..] })
        };
        let outcomes: Vec<treedyn::Result<RunOutcome>> = match &mut ctrl {
            Some(c @ AnyController::Python(_)) => {
                // a Python controller needs the GIL at every stage: on this thread, run after run
                let mut work = RolloutWork::new(model);
                let mut out = Vec::with_capacity(n);
                for (i, rec) in runs.into_iter().enumerate() {
                    let r = treedyn::rollout_run(model, &mut work, &q0[row(nq, i)], &v0[row(nv, i)], &opts, Inputs::Controller(c.as_mut()), rec);
                    if let Some(e) = c.take_py_error() {
                        return Err(e);
                    }
                    out.push(r);
                }
                out
            }
            _ => {
                let make = match &ctrl {
                    Some(AnyController::Builtin(_, make)) => Some(make.as_ref()),
                    _ => None,
                };
                let pool = batch::pool();
                let (q0, v0, opts) = (&q0, &v0, &opts);
                // groups of LANES runs in lockstep (SIMD across the runs) where the lanes apply
                let lanes = treedyn::lanes_apply(model, opts);
                let size = if lanes { LANES } else { 1 };
                let mut groups: Vec<(usize, Vec<RunRecord>)> = Vec::with_capacity(n.div_ceil(size));
                for (i, rec) in runs.into_iter().enumerate() {
                    if i % size == 0 {
                        groups.push((i, Vec::with_capacity(size)));
                    }
                    groups.last_mut().expect("a group").1.push(rec);
                }
                let per_group: Vec<treedyn::Result<Vec<RunOutcome>>> = py.detach(|| {
                    pool.install(|| {
                        groups
                            .into_par_iter()
                            .map_init(
                                || (RolloutWork::new(model), lanes.then(|| LaneWork::new(model)), make.map(|m| m())),
                                |(work, lane_work, c), (first, recs)| -> treedyn::Result<Vec<RunOutcome>> {
                                    let mut zero = treedyn::ZeroTorque;
                                    let controller: &mut dyn treedyn::Controller = match c {
                                        Some(c) => c.as_mut(),
                                        None => &mut zero,
                                    };
                                    if let (Some(lw), true) = (lane_work.as_mut(), recs.len() == LANES) {
                                        let inputs = match inputs_of(first) {
                                            Some(_) => LaneInputs::OpenLoop(std::array::from_fn(|l| inputs_of(first + l).unwrap_or(&[]))),
                                            None => LaneInputs::Controller(controller),
                                        };
                                        let mut it = recs.into_iter();
                                        let recs: [RunRecord; LANES] = std::array::from_fn(|_| it.next().expect("LANES records (length checked)"));
                                        let q: [&[f64]; LANES] = std::array::from_fn(|l| &q0[row(nq, first + l)]);
                                        let v: [&[f64]; LANES] = std::array::from_fn(|l| &v0[row(nv, first + l)]);
                                        return treedyn::rollout_lanes(model, work, lw, q, v, opts, inputs, recs).map(|o| o.to_vec());
                                    }
                                    let mut out = Vec::with_capacity(recs.len());
                                    for (k, rec) in recs.into_iter().enumerate() {
                                        let i = first + k;
                                        let inputs = match inputs_of(i) {
                                            Some(rows) => Inputs::OpenLoop(rows),
                                            None => Inputs::Controller(&mut *controller),
                                        };
                                        out.push(treedyn::rollout_run(model, work, &q0[row(nq, i)], &v0[row(nv, i)], opts, inputs, rec)?);
                                    }
                                    Ok(out)
                                },
                            )
                            .collect()
                    })
                });
                let mut out = Vec::with_capacity(n);
                for g in per_group {
                    out.extend(g.map_err(to_py)?.into_iter().map(Ok));
                }
                out
            }
        };
        let mut samples = Vec::with_capacity(n);
        let mut failures = Vec::new();
        for (i, r) in outcomes.into_iter().enumerate() {
            let o = r.map_err(to_py)?;
            samples.push(o.samples);
            if let (Some(e), Some(t)) = (o.error, o.failed_at) {
                let kind = if matches!(e, Error::Diverged { .. }) { "diverged" } else { "failed" };
                failures.push((i, t, kind, e.to_string()));
            }
        }
        Ok((samples, failures))
    }
}
