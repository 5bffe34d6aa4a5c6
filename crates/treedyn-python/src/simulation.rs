//! Simulation: controllers (built-in or a Python callable), one step, the stepping loop, and
//! inverse dynamics along a trajectory.

use crate::prelude::*;

/// Two (n, nv) arrays (v and a of a sampled trajectory).
type Rows2<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// A Python callable `f(t, q, v) -> tau` as a controller; a Python exception stops the run and is
/// re-raised as is.
pub(crate) struct PyController {
    f: Py<PyAny>,
    error: Option<PyErr>,
}

impl treedyn::Controller for PyController {
    fn torque(&mut self, model: &Model, _: &mut Data, t: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> treedyn::Result<()> {
        let r = Python::attach(|py| -> PyResult<()> {
            let out = self.f.call1(py, (t, out1(py, q), out1(py, v)))?;
            let x = in1(out.bind(py), "controller(t, q, v)", model.nv)?;
            tau.copy_from_slice(x.values());
            Ok(())
        });
        r.map_err(|e| {
            let msg = e.to_string();
            self.error = Some(e);
            Error::InvalidArgument { argument: "controller".into(), message: msg }
        })
    }
}

pub(crate) fn trajectory_dict<'py>(py: Python<'py>, tr: &treedyn::Trajectory) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = tr.len();
    d.set_item("t", out1(py, &tr.t))?;
    d.set_item("q", out2(py, &tr.q, n, tr.nq))?;
    d.set_item("v", out2(py, &tr.v, n, tr.nv))?;
    d.set_item("a", out2(py, &tr.a, n, tr.nv))?;
    d.set_item("tau", out2(py, &tr.tau, n, tr.nv))?;
    d.set_item("kinetic_energy", out1(py, &tr.kinetic_energy))?;
    d.set_item("potential_energy", out1(py, &tr.potential_energy))?;
    d.set_item("steps", tr.steps)?;
    d.set_item("rejected_steps", tr.rejected_steps)?;
    if let Some(g) = tr.ground {
        // (n, n_c * 3): reshaped to (n, n_c, 3) by treedyn.Trajectory
        d.set_item("contact_points", out2(py, &tr.contact_points, n, 3 * tr.n_contacts))?;
        d.set_item("contact_forces", out2(py, &tr.contact_forces, n, 3 * tr.n_contacts))?;
        d.set_item("contact_normal_force_total", out1(py, &tr.contact_normal_force_total))?;
        d.set_item("max_penetration", out1(py, &tr.max_penetration))?;
        d.set_item("ground", (g.height, g.friction, g.restitution))?;
    }
    if !tr.contact_sweeps.is_empty() {
        let sweeps: Vec<f64> = tr.contact_sweeps.iter().map(|&x| x as f64).collect();
        d.set_item("contact_sweeps", out1(py, &sweeps))?;
        d.set_item("contact_residual", out1(py, &tr.contact_residual))?;
        // 1.0 / 0.0: made a bool array by treedyn.Trajectory
        let converged: Vec<f64> = tr.contact_converged.iter().map(|&c| if c { 1.0 } else { 0.0 }).collect();
        d.set_item("contact_converged", out1(py, &converged))?;
    }
    Ok(d)
}

/// Makes a fresh copy of a built-in controller (one per worker of a rollout).
pub(crate) type MakeController = dyn Fn() -> Box<dyn treedyn::Controller> + Send + Sync;

/// The built-in controllers (an instance and a maker of copies), or a Python callable.
pub(crate) enum AnyController {
    Builtin(Box<dyn treedyn::Controller>, Box<MakeController>),
    Python(PyController),
}

/// A built-in controller with the maker of its copies.
fn builtin<C: treedyn::Controller + Clone + Send + Sync + 'static>(c: C) -> AnyController {
    let proto = c.clone();
    AnyController::Builtin(Box::new(c), Box::new(move || Box::new(proto.clone())))
}

impl AnyController {
    pub(crate) fn as_mut(&mut self) -> &mut dyn treedyn::Controller {
        match self {
            AnyController::Builtin(c, _) => c.as_mut(),
            AnyController::Python(c) => c,
        }
    }
    pub(crate) fn take_py_error(&mut self) -> Option<PyErr> {
        match self {
            AnyController::Python(c) => c.error.take(),
            _ => None,
        }
    }
}

impl PyModel {
    /// A controller from a callable or a spec tuple built by `treedyn.controllers`:
    /// ("zero",), ("constant", tau), ("gravity",), ("pd", kp, kd, q_target, v_target, gravity_ff),
    /// ("computed_torque", kp, kd, t, q, v | None, a | None).
    pub(crate) fn controller(&self, _py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<AnyController> {
        use treedyn::{ComputedTorque, ConstantTorque, GravityCompensation, Pd, Reference, ZeroTorque};
        let m = &self.model;
        let nv = m.nv;
        if spec.is_callable() {
            return Ok(AnyController::Python(PyController { f: spec.clone().unbind(), error: None }));
        }
        let kind: String = spec.get_item(0).and_then(|k| k.extract()).map_err(|_| {
            PyValueError::new_err("argument 'controller' must be a callable f(t, q, v) -> tau or a treedyn.controllers object")
        })?;
        let item = |i: usize| spec.get_item(i);
        let c = match kind.as_str() {
            "zero" => builtin(ZeroTorque),
            "gravity" => builtin(GravityCompensation),
            "constant" => builtin(ConstantTorque::new(m, in1(&item(1)?, "tau", nv)?.values()).map_err(to_py)?),
            "pd" => builtin(
                Pd::new(
                    m,
                    in1(&item(1)?, "kp", nv)?.values(),
                    in1(&item(2)?, "kd", nv)?.values(),
                    in1(&item(3)?, "q_target", m.nq)?.values(),
                    in1(&item(4)?, "v_target", nv)?.values(),
                    item(5)?.extract()?,
                )
                .map_err(to_py)?,
            ),
            "computed_torque" => {
                let t: Vec<f64> = in1_any(&item(3)?, "t")?;
                let n = t.len();
                let rows = |name: &str, obj: Bound<'_, PyAny>, cols: usize| -> PyResult<Option<Vec<f64>>> {
                    if obj.is_none() {
                        return Ok(None);
                    }
                    in_rows(&obj, name, n, cols, "one row per time in t").map(Some)
                };
                let q = rows("q", item(4)?, m.nq)?.unwrap_or_default();
                let v = rows("v", item(5)?, nv)?;
                let a = rows("a", item(6)?, nv)?;
                let reference = Reference::new(m, &t, &q, v.as_deref(), a.as_deref()).map_err(to_py)?;
                builtin(
                    ComputedTorque::new(m, in1(&item(1)?, "kp", nv)?.values(), in1(&item(2)?, "kd", nv)?.values(), reference)
                        .map_err(to_py)?,
                )
            }
            other => {
                return Err(PyValueError::new_err(format!(
                    "unknown controller '{other}' (expected zero, constant, gravity, pd, computed_torque, or a callable)"
                )))
            }
        };
        Ok(c)
    }
}

#[pymethods]
impl PyModel {
    /// One step of a fixed-step integrator ('euler', 'semi_implicit_euler', 'rk4') of length `dt`
    /// under constant τ: `(q_next (nq,), v_next (nv,))`, the step `simulate` takes for a step of
    /// that length (its step k lasts `t[k+1] - t[k]`, which can differ from dt in the last bit;
    /// RK4 on the manifold; URDF damping and friction when `joint_dynamics`); batched.
    #[pyo3(signature = (q, v, tau, dt, integrator="rk4", joint_dynamics=false, f_ext=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, dt: f64, integrator: &str, joint_dynamics: bool, f_ext: Option<&Bound<'py, PyAny>>) -> PyResult<(Arr<'py>, Arr<'py>)> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v, tau, fe, scheme) = self.step_args(q, v, tau, f_ext, integrator)?;
        let arr = run(py, &self.model, &self.work, [&q, &v, &tau], ["q", "v", "tau"], None, &[nq + nv], |m, d, [q, v, t], o| {
            let opts = treedyn::StepOptions { joint_dynamics, f_ext: fe.as_deref() };
            let (qo, vo) = o.split_at_mut(nq);
            treedyn::step(m, d, q, v, t, dt, scheme, &opts, qo, vo)
        })?;
        Ok((last_axis(&arr, 0, nq)?, last_axis(&arr, nq, nq + nv)?))
    }

    /// Joint forces τ (n, nv) along a sampled trajectory: t (n,), q (n, nq), and optionally v, a
    /// (n, nv); missing derivatives are taken on the manifold by finite differences.
    #[pyo3(signature = (t, q, v=None, a=None))]
    fn inverse_dynamics_trajectory<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        q: &Bound<'py, PyAny>,
        v: Option<&Bound<'py, PyAny>>,
        a: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let tv = in1_any(t, "t")?;
        let n = tv.len();
        let (nq, nv) = (self.model.nq, self.model.nv);
        let rows = |name: &str, obj: &Bound<'py, PyAny>, cols: usize| in_rows(obj, name, n, cols, "one row per time in t");
        let qv = rows("q", q, nq)?;
        let vv = match v { Some(o) if !o.is_none() => Some(rows("v", o, nv)?), _ => None };
        let av = match a { Some(o) if !o.is_none() => Some(rows("a", o, nv)?), _ => None };
        let tau = self
            .with_data(|m, d| treedyn::inverse_dynamics_trajectory(m, d, &tv, &qv, vv.as_deref(), av.as_deref()))
            .map_err(to_py)?;
        Ok(out2(py, &tau, n, nv))
    }

    /// v and a (n, nv) at the samples of a trajectory t (n,), q (n, nq), differentiated on the
    /// manifold as `inverse_dynamics_trajectory` does (five-point Fornberg weights in the tangent
    /// space of each sample: 4th-order v, 3rd-order a; one-sided windows at the ends).
    fn differentiate_trajectory<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>, q: &Bound<'py, PyAny>) -> PyResult<Rows2<'py>> {
        let tv = in1_any(t, "t")?;
        let n = tv.len();
        let qv = in_rows(q, "q", n, self.model.nq, "one row per time in t")?;
        let r = treedyn::Reference::new(&self.model, &tv, &qv, None, None).map_err(to_py)?;
        Ok((out2(py, r.velocities(), n, self.model.nv), out2(py, r.accelerations(), n, self.model.nv)))
    }

    /// Runs a simulation (see `treedyn.simulate`, which wraps this): returns a dict of arrays t,
    /// q, v, a, tau, kinetic_energy, potential_energy and step counts.
    #[pyo3(signature = (q0, v0, t0, t1, dt, integrator, rtol, atol, controller, f_ext=None, joint_dynamics=false, max_speed=1e6, progress=None, ground=None, joint_limits=false))]
    #[allow(clippy::too_many_arguments)]
    fn _simulate<'py>(
        &self,
        py: Python<'py>,
        q0: &Bound<'py, PyAny>,
        v0: &Bound<'py, PyAny>,
        t0: f64,
        t1: f64,
        dt: f64,
        integrator: &str,
        rtol: f64,
        atol: f64,
        controller: &Bound<'py, PyAny>,
        f_ext: Option<&Bound<'py, PyAny>>,
        joint_dynamics: bool,
        max_speed: f64,
        progress: Option<&Bound<'py, PyAny>>,
        ground: Option<(f64, f64, f64)>,
        joint_limits: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let model = &self.model;
        let (q0, v0) = (in1(q0, "q0", model.nq)?, in1(v0, "v0", model.nv)?);
        let opts = treedyn::SimOptions {
            t0,
            t1,
            dt,
            integrator: treedyn::Integrator::from_name(integrator, rtol, atol).map_err(to_py)?,
            joint_dynamics,
            f_ext: self.f_ext(f_ext)?,
            max_speed,
            ground: ground.map(|(height, friction, restitution)| treedyn::Ground { height, friction, restitution }),
            joint_limits,
            ..Default::default()
        };
        let mut ctrl = self.controller(py, controller)?;
        let mut py_error: Option<PyErr> = None;
        let mut report = |frac: f64| -> bool {
            if let Err(e) = py.check_signals() {
                py_error = Some(e);
                return false;
            }
            if let Some(p) = progress {
                if !p.is_none() {
                    if let Err(e) = p.call1((frac,)) {
                        py_error = Some(e);
                        return false;
                    }
                }
            }
            true
        };
        let result = treedyn::simulate(model, q0.values(), v0.values(), &opts, ctrl.as_mut(), &mut report);
        let callback_error = ctrl.take_py_error();
        match result {
            Ok(tr) => trajectory_dict(py, &tr),
            Err(failure) => {
                if let Some(e) = py_error.or(callback_error) {
                    return Err(e);
                }
                let err = match failure.error {
                    Error::Diverged { .. } | Error::Interrupted { .. } => SimulationError::new_err(failure.error.to_string()),
                    other => to_py(other),
                };
                err.value(py).setattr("trajectory", trajectory_dict(py, &failure.trajectory)?)?;
                Err(err)
            }
        }
    }
}
