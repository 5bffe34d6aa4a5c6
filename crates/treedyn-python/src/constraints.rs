//! Rigid constraints: the `Constraint` class (points, welds, loops) and the constrained dynamics,
//! impulse dynamics and their derivatives on the `Model` class, on one state or a batch.

use std::sync::{Arc, Mutex};

use treedyn::{Constraint, ConstraintData, ConstraintKind, ProximalSettings};

use crate::prelude::*;

/// A rigid constraint on a model's frames, made by `Constraint.point`, `Constraint.weld` or
/// `Constraint.loop`; immutable. Rows and forces are in the world-aligned frame at the
/// constrained point (see docs/conventions.md).
#[pyclass(frozen, name = "Constraint", module = "treedyn")]
pub(crate) struct PyConstraint {
    inner: Constraint,
    /// The identity of the model it was made for (its frames are that model's): its cache's id,
    /// not a reference (the model's cache refers to its constraints).
    model_id: u64,
    /// The model's name, for messages.
    model_name: String,
    /// The frame names: (frame,) or (frame_a, frame_b).
    names: Vec<String>,
}

/// A point (3,) as a pure translation.
fn point_anchor(obj: &Bound<'_, PyAny>) -> PyResult<Transform> {
    let p = in1(obj, "anchor", 3)?;
    let s = p.values();
    Ok(Transform::from_translation(Vec3::new(s[0], s[1], s[2])))
}

/// A placement (4, 4) (homogeneous transform).
fn placement_anchor(obj: &Bound<'_, PyAny>) -> PyResult<Transform> {
    let m = in_rows(obj, "anchor", 4, 4, "the world placement of the welded frame, a homogeneous transform")?;
    if m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0 {
        return Err(PyValueError::new_err("argument 'anchor': the last row of a homogeneous transform must be [0, 0, 0, 1]"));
    }
    Ok(Transform::new(treedyn::Mat3([[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]]), Vec3::new(m[3], m[7], m[11])))
}

impl PyConstraint {
    fn make(model: &Bound<'_, PyModel>, k: Constraint, anchor: Option<Transform>, kp: f64, kd: f64, names: Vec<String>) -> PyResult<Self> {
        let mut k = k;
        if let Some(a) = anchor {
            k = k.with_anchor(a).map_err(to_py)?;
        }
        k = k.with_baumgarte(kp, kd).map_err(to_py)?;
        // a point or weld with kp > 0 needs its anchor: said here rather than at the first call
        ConstraintData::new(&model.get().model, std::slice::from_ref(&k)).map_err(|e| PyValueError::new_err(e.to_string().replace("argument 'constraints[0]': ", "")))?;
        let m = model.get();
        Ok(PyConstraint { inner: k, model_id: m.constraint_sets.id, model_name: m.model.name.clone(), names })
    }
}

#[pymethods]
impl PyConstraint {
    /// A point constraint (3 rows) on the origin of frame `frame`: its velocity in the
    /// world-aligned frame. `anchor` (3,): the world point where it is held (needed for kp > 0);
    /// `kp`, `kd` (≥ 0): Baumgarte gains, the rows then read `J a + J̇ v = −kd J v − kp (p − anchor)`.
    #[staticmethod]
    #[pyo3(signature = (model, frame, anchor=None, kp=0.0, kd=0.0))]
    fn point(model: &Bound<'_, PyModel>, frame: &str, anchor: Option<&Bound<'_, PyAny>>, kp: f64, kd: f64) -> PyResult<Self> {
        let f = model.get().frame_index(frame)?;
        let k = Constraint::point(&model.get().model, f).map_err(to_py)?;
        let a = anchor.filter(|a| !a.is_none()).map(point_anchor).transpose()?;
        Self::make(model, k, a, kp, kd, vec![frame.to_string()])
    }

    /// A weld (6 rows, [angular; linear]) of frame `frame`: its angular velocity and the velocity
    /// of its origin, world-aligned. `anchor` (4, 4): the world placement it is held at (needed
    /// for kp > 0); `kp`, `kd`: Baumgarte gains (position error `R (−log6(oMf⁻¹ anchor))`).
    #[staticmethod]
    #[pyo3(signature = (model, frame, anchor=None, kp=0.0, kd=0.0))]
    fn weld(model: &Bound<'_, PyModel>, frame: &str, anchor: Option<&Bound<'_, PyAny>>, kp: f64, kd: f64) -> PyResult<Self> {
        let f = model.get().frame_index(frame)?;
        let k = Constraint::weld(&model.get().model, f).map_err(to_py)?;
        let a = anchor.filter(|a| !a.is_none()).map(placement_anchor).transpose()?;
        Self::make(model, k, a, kp, kd, vec![frame.to_string()])
    }

    /// A loop closure (3 rows): the origin of `frame_b` held at the origin of `frame_a` (or at
    /// `anchor` (3,), a point in frame_a's frame), rows `ṗ_b − ṗ_a` world-aligned; λ is the force
    /// on frame_b's body (frame_a's gets −λ). `kp`, `kd`: Baumgarte gains on `p_b − p_a`.
    #[staticmethod]
    #[pyo3(name = "loop", signature = (model, frame_a, frame_b, anchor=None, kp=0.0, kd=0.0))]
    fn r#loop(model: &Bound<'_, PyModel>, frame_a: &str, frame_b: &str, anchor: Option<&Bound<'_, PyAny>>, kp: f64, kd: f64) -> PyResult<Self> {
        let (a, b) = (model.get().frame_index(frame_a)?, model.get().frame_index(frame_b)?);
        let k = Constraint::r#loop(&model.get().model, a, b).map_err(to_py)?;
        let an = anchor.filter(|a| !a.is_none()).map(point_anchor).transpose()?;
        Self::make(model, k, an, kp, kd, vec![frame_a.to_string(), frame_b.to_string()])
    }

    /// 'point', 'weld' or 'loop'.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.inner.kind() {
            ConstraintKind::Point => "point",
            ConstraintKind::Weld => "weld",
            ConstraintKind::Loop => "loop",
        }
    }

    /// Number of rows: 3 (point, loop) or 6 (weld).
    #[getter]
    fn rows(&self) -> usize {
        self.inner.rows()
    }

    /// The frame names: (frame,) for a point or weld, (frame_a, frame_b) for a loop.
    #[getter]
    fn frames(&self) -> Vec<String> {
        self.names.clone()
    }

    /// The anchor: None, a point (3,) (point, loop) or a placement (4, 4) (weld).
    #[getter]
    fn anchor<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(a) = self.inner.anchor() else { return Ok(None) };
        Ok(Some(match self.inner.kind() {
            ConstraintKind::Weld => out2(py, &homogeneous(&a), 4, 4).into_any(),
            _ => out1(py, &a.trans.0).into_any(),
        }))
    }

    /// The Baumgarte gain kp.
    #[getter]
    fn kp(&self) -> f64 {
        self.inner.baumgarte().0
    }

    /// The Baumgarte gain kd.
    #[getter]
    fn kd(&self) -> f64 {
        self.inner.baumgarte().1
    }

    fn __repr__(&self) -> String {
        let (kp, kd) = self.inner.baumgarte();
        let names = self.names.iter().map(|n| format!("'{n}'")).collect::<Vec<_>>().join(", ");
        let gains = if kp != 0.0 || kd != 0.0 { format!(", kp={kp}, kd={kd}") } else { String::new() };
        format!("Constraint.{}({names}{gains})", self.kind())
    }
}

/// A constraint set of one model, with the workspaces of the calls on it (one per thread at once).
pub(crate) struct ConstraintSet {
    constraints: Vec<Constraint>,
    rows: usize,
    /// (boxed: a workspace is large, and is taken out of the pool and put back on every call)
    #[allow(clippy::vec_box)]
    pool: Mutex<Vec<Box<ConstraintData>>>,
}

impl ConstraintSet {
    /// Runs `f` on a workspace of this set (taken from the pool, or made), and puts it back.
    fn with_data<R>(&self, model: &Model, f: impl FnOnce(&mut ConstraintData) -> treedyn::Result<R>) -> treedyn::Result<R> {
        let taken = self.pool.lock().unwrap_or_else(|p| p.into_inner()).pop();
        let mut cd = match taken {
            Some(cd) => cd,
            None => Box::new(ConstraintData::new(model, &self.constraints)?),
        };
        let r = f(&mut cd);
        self.pool.lock().unwrap_or_else(|p| p.into_inner()).push(cd);
        r
    }
}

/// The constraint sets last used with a model, by the identity of their `Constraint` objects (kept
/// alive here, so that an address is never another object's): a call with the same list reuses
/// the set and its workspaces. `id` identifies the model (unique in the process) for the
/// constraints made for it.
pub(crate) struct ConstraintCache {
    pub(crate) id: u64,
    sets: Mutex<Vec<CacheEntry>>,
}

impl Default for ConstraintCache {
    fn default() -> Self {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        ConstraintCache { id: NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed), sets: Mutex::new(Vec::new()) }
    }
}

/// The objects of a set, and the set.
type CacheEntry = (Vec<Py<PyConstraint>>, Arc<ConstraintSet>);

/// The most sets a model keeps.
const CACHE_SIZE: usize = 8;

/// The solver settings and the optional info of a call.
fn settings(mu: f64, max_iter: usize, tolerance: f64) -> PyResult<ProximalSettings> {
    let s = ProximalSettings { mu, max_iter, tolerance };
    s.check().map_err(to_py)?;
    Ok(s)
}

impl PyModel {
    /// The constraint set of the Python argument `constraints` (a Constraint or a sequence of
    /// them, each made for this model).
    fn constraint_set(slf: &Bound<'_, Self>, constraints: &Bound<'_, PyAny>) -> PyResult<Arc<ConstraintSet>> {
        // the fast path: a list or tuple of the objects of a cached set (checked when it was made)
        {
            let cache = slf.get().constraint_sets.sets.lock().unwrap_or_else(|p| p.into_inner());
            let hit = |n: usize, item: &dyn Fn(usize) -> *mut pyo3::ffi::PyObject| {
                cache.iter().rev().find(|(k, _)| k.len() == n && k.iter().enumerate().all(|(i, c)| c.as_ptr() == item(i))).map(|(_, s)| s.clone())
            };
            let found = if let Ok(l) = constraints.cast::<pyo3::types::PyList>() {
                // SAFETY (of the reads): borrowed references of indices below the length, compared and not kept, while the GIL is held
                hit(l.len(), &|i| unsafe { pyo3::ffi::PyList_GetItem(l.as_ptr(), i as pyo3::ffi::Py_ssize_t) })
            } else if let Ok(t) = constraints.cast::<pyo3::types::PyTuple>() {
                hit(t.len(), &|i| unsafe { pyo3::ffi::PyTuple_GetItem(t.as_ptr(), i as pyo3::ffi::Py_ssize_t) })
            } else if constraints.cast::<PyConstraint>().is_ok() {
                hit(1, &|_| constraints.as_ptr())
            } else {
                None
            };
            if let Some(set) = found {
                return Ok(set);
            }
        }
        let items: Vec<Bound<'_, PyAny>> = if constraints.cast::<PyConstraint>().is_ok() {
            vec![constraints.clone()]
        } else if constraints.is_instance_of::<PyString>() {
            return Err(PyValueError::new_err("argument 'constraints' must be a Constraint or a list of them, got a str"));
        } else {
            constraints
                .try_iter()
                .map_err(|_| PyValueError::new_err(format!("argument 'constraints' must be a Constraint or a list of them, got {}", constraints.get_type().name().map(|n| n.to_string()).unwrap_or_default())))?
                .collect::<PyResult<_>>()?
        };
        let mut objs = Vec::with_capacity(items.len());
        for (i, it) in items.iter().enumerate() {
            let c = it.cast::<PyConstraint>().map_err(|_| {
                PyValueError::new_err(format!("argument 'constraints[{i}]' must be a treedyn.Constraint, got {}", it.get_type().name().map(|n| n.to_string()).unwrap_or_default()))
            })?;
            if c.get().model_id != slf.get().constraint_sets.id {
                return Err(PyValueError::new_err(format!(
                    "argument 'constraints[{i}]' ({}) was made for another Model object (of '{}'); make it with this model",
                    c.get().__repr__(),
                    c.get().model_name
                )));
            }
            objs.push(c.clone());
        }
        let cache = &slf.get().constraint_sets;
        let mut g = cache.sets.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((_, set)) = g.iter().find(|(k, _)| k.len() == objs.len() && k.iter().zip(&objs).all(|(a, b)| a.as_ptr() == b.as_ptr())) {
            return Ok(set.clone());
        }
        let constraints: Vec<Constraint> = objs.iter().map(|c| c.get().inner.clone()).collect();
        let model = &slf.get().model;
        let cd = ConstraintData::new(model, &constraints).map_err(to_py)?;
        let set = Arc::new(ConstraintSet { rows: cd.rows(), constraints, pool: Mutex::new(vec![Box::new(cd)]) });
        if g.len() >= CACHE_SIZE {
            g.remove(0);
        }
        g.push((objs.into_iter().map(|c| c.unbind()).collect(), set.clone()));
        Ok(set)
    }
}

/// `{'iterations': …, 'residual': …}` from the last two columns of `arr` (…, w): numbers for one
/// state, (N,) arrays for a batch.
fn info_dict<'py>(py: Python<'py>, arr: &Arr<'py>, w: usize) -> PyResult<Bound<'py, PyDict>> {
    let (it, res) = (last_axis(arr, w - 2, w - 1)?, last_axis(arr, w - 1, w)?);
    let d = PyDict::new(py);
    if arr.ndim() == 1 {
        let (i, r): (f64, f64) = (it.get_item(0)?.extract()?, res.get_item(0)?.extract()?);
        d.set_item("iterations", i as i64)?;
        d.set_item("residual", r)?;
    } else {
        let np = py.import("numpy")?;
        d.set_item("iterations", np.call_method1("ravel", (it,))?.call_method1("astype", ("int64",))?)?;
        d.set_item("residual", np.call_method1("ravel", (res,))?.call_method1("copy", ())?)?;
    }
    Ok(d)
}

/// A solve over a (batch of) state(s): `f` writes each state's two results, x (nv) and y (the
/// constraint set's m rows), into its row, followed here by the solve's iterations and residual;
/// returns `(x, y)` as views of one (…, nv + m + 2) array, with the info dict when `info`.
#[allow(clippy::too_many_arguments)]
fn solve_batch<'py, const K: usize>(
    py: Python<'py>,
    this: &PyModel,
    set: &ConstraintSet,
    inputs: [&Input<'py>; K],
    names: [&str; K],
    info: bool,
    f: impl Fn(&Model, &mut Data, &mut ConstraintData, [&[f64]; K], (&mut [f64], &mut [f64])) -> treedyn::Result<()> + Sync,
) -> PyResult<Py<PyAny>> {
    let (nv, m) = (this.model.nv, set.rows);
    let w = nv + m + 2;
    let arr = run(py, &this.model, &this.work, inputs, names, None, &[w], |model, d, args, o| {
        set.with_data(model, |cd| {
            let (x, rest) = o.split_at_mut(nv);
            let (y, stats) = rest.split_at_mut(m);
            f(model, d, cd, args, (x, y))?;
            stats[0] = cd.iterations() as f64;
            stats[1] = cd.residual();
            Ok(())
        })
    })?;
    let (x, y) = (last_axis(&arr, 0, nv)?, last_axis(&arr, nv, nv + m)?);
    if info {
        Ok((x, y, info_dict(py, &arr, w)?).into_pyobject(py)?.into_any().unbind())
    } else {
        Ok((x, y).into_pyobject(py)?.into_any().unbind())
    }
}

/// `arr[..., a:b, :]` (a view) of a (…, rows, cols) array.
fn row_range<'py>(arr: &Arr<'py>, a: usize, b: usize) -> PyResult<Arr<'py>> {
    let (mut d, s, n) = layout(arr);
    d[n - 2] = b - a;
    sub_view(arr, a * s[n - 2], &d[..n], &s[..n])
}

#[pymethods]
impl PyModel {
    /// Constrained forward dynamics: `(ddq, lam)` with `M ddq + c̃ = tau + Jᵀ lam` and
    /// `J ddq + J̇ v = −kd J v − kp e` for `constraints` (a Constraint or a list of them): ddq (nv,),
    /// lam (m,) stacked in constraint order, world-aligned at each constrained point, the force
    /// (and a weld's moment, [n; f]) the environment applies on the robot (a loop's on frame_b's
    /// body). Batched over a leading axis. Solved on the tree-sparse factors of M with the
    /// Delassus matrix `J M⁻¹ Jᵀ`: by Cholesky with mu = 0 (redundant constraints are an error),
    /// by proximal iterations with mu > 0 (until the residual is below tolerance·(1 + ‖b‖), at most
    /// max_iter). `info=True` also returns {'iterations', 'residual'}.
    #[pyo3(signature = (q, v, tau, constraints, mu=0.0, max_iter=100, tolerance=1e-12, info=false))]
    #[allow(clippy::too_many_arguments)]
    fn constrained_dynamics<'py>(slf: &Bound<'py, Self>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, constraints: &Bound<'py, PyAny>, mu: f64, max_iter: usize, tolerance: f64, info: bool) -> PyResult<Py<PyAny>> {
        let py = slf.py();
        let this = slf.get();
        let (nq, nv) = (this.model.nq, this.model.nv);
        let (q, v, tau) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?, input(tau, "tau", nv, true)?);
        let set = Self::constraint_set(slf, constraints)?;
        let s = settings(mu, max_iter, tolerance)?;
        solve_batch(py, this, &set, [&q, &v, &tau], ["q", "v", "tau"], info, |model, d, cd, [q, v, t], (ox, oy)| {
            let (a, l) = treedyn::constrained_dynamics(model, d, cd, q, v, t, &s)?;
            ox.copy_from_slice(a);
            oy.copy_from_slice(l);
            Ok(())
        })
    }

    /// Impulse dynamics of an impact: `(v_plus, P)` with `M (v_plus − v_minus) = Jᵀ P` and
    /// `J v_plus = −restitution · J v_minus` (restitution in [0, 1]; 0: the constrained points
    /// stop), P (m,) the impulse on the robot in the frames of `constrained_dynamics`' lam.
    /// Batched; mu, max_iter, tolerance and info as for `constrained_dynamics`.
    #[pyo3(signature = (q, v_minus, constraints, restitution=0.0, mu=0.0, max_iter=100, tolerance=1e-12, info=false))]
    #[allow(clippy::too_many_arguments)]
    fn impulse_dynamics<'py>(slf: &Bound<'py, Self>, q: &Bound<'py, PyAny>, v_minus: &Bound<'py, PyAny>, constraints: &Bound<'py, PyAny>, restitution: f64, mu: f64, max_iter: usize, tolerance: f64, info: bool) -> PyResult<Py<PyAny>> {
        let py = slf.py();
        let this = slf.get();
        let (nq, nv) = (this.model.nq, this.model.nv);
        let (q, v) = (input(q, "q", nq, true)?, input(v_minus, "v_minus", nv, true)?);
        let set = Self::constraint_set(slf, constraints)?;
        let s = settings(mu, max_iter, tolerance)?;
        solve_batch(py, this, &set, [&q, &v], ["q", "v_minus"], info, |model, d, cd, [q, v], (ox, oy)| {
            let (vp, p) = treedyn::impulse_dynamics(model, d, cd, q, v, restitution, &s)?;
            ox.copy_from_slice(vp);
            oy.copy_from_slice(p);
            Ok(())
        })
    }

    /// Analytical derivatives of `constrained_dynamics`: `(ddq_dq, ddq_dv, ddq_dtau, dlam_dq,
    /// dlam_dv, dlam_dtau)`, the first three (nv, nv), the last three (m, nv) (batched: a leading
    /// N axis), rows the output and columns the coordinate differentiated, ∂/∂q along
    /// `integrate(q, δ)` (a free-flyer's [δθ; δp] in the base frame). mu, max_iter, tolerance as
    /// for `constrained_dynamics`. The six arrays are views of one block per state.
    #[pyo3(signature = (q, v, tau, constraints, mu=0.0, max_iter=100, tolerance=1e-12))]
    #[allow(clippy::too_many_arguments, clippy::type_complexity)]
    fn constrained_dynamics_derivatives<'py>(slf: &Bound<'py, Self>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, constraints: &Bound<'py, PyAny>, mu: f64, max_iter: usize, tolerance: f64) -> PyResult<(Arr<'py>, Arr<'py>, Arr<'py>, Arr<'py>, Arr<'py>, Arr<'py>)> {
        let py = slf.py();
        let this = slf.get();
        let (nq, nv) = (this.model.nq, this.model.nv);
        let (q, v, tau) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?, input(tau, "tau", nv, true)?);
        let set = Self::constraint_set(slf, constraints)?;
        let s = settings(mu, max_iter, tolerance)?;
        let m = set.rows;
        let arr = run(py, &this.model, &this.work, [&q, &v, &tau], ["q", "v", "tau"], None, &[3 * nv + 3 * m, nv], |model, d, [q, v, t], o| {
            set.with_data(model, |cd| {
                let r = treedyn::constrained_dynamics_derivatives(model, d, cd, q, v, t, &s)?;
                let mut at = 0;
                for x in [r.ddq_dq, r.ddq_dv, r.ddq_dtau, r.dlambda_dq, r.dlambda_dv, r.dlambda_dtau] {
                    o[at..at + x.len()].copy_from_slice(x);
                    at += x.len();
                }
                Ok(())
            })
        })?;
        let b = [0, nv, 2 * nv, 3 * nv, 3 * nv + m, 3 * nv + 2 * m, 3 * nv + 3 * m];
        Ok((row_range(&arr, b[0], b[1])?, row_range(&arr, b[1], b[2])?, row_range(&arr, b[2], b[3])?, row_range(&arr, b[3], b[4])?, row_range(&arr, b[4], b[5])?, row_range(&arr, b[5], b[6])?))
    }

    /// The constraint Jacobian J (m, nv) of `constraints` at q: the rows of
    /// `constrained_dynamics` (world-aligned at each constrained point; a weld's [angular;
    /// linear]); batched.
    #[pyo3(signature = (q, constraints))]
    fn constraint_jacobian<'py>(slf: &Bound<'py, Self>, q: &Bound<'py, PyAny>, constraints: &Bound<'py, PyAny>) -> PyResult<Arr<'py>> {
        let py = slf.py();
        let this = slf.get();
        let (nq, nv) = (this.model.nq, this.model.nv);
        let q = input(q, "q", nq, true)?;
        let set = Self::constraint_set(slf, constraints)?;
        let m = set.rows;
        run(py, &this.model, &this.work, [&q], ["q"], None, &[m, nv], |model, d, [q], o| {
            set.with_data(model, |cd| {
                o.copy_from_slice(treedyn::constraints::constraint_jacobian(model, d, cd, q)?);
                Ok(())
            })
        })
    }
}
