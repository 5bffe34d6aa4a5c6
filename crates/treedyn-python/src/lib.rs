//! PyO3 binding of treedyn, built by maturin into `treedyn._core`: argument conversion and
//! checks, numpy results, errors mapped to Python exceptions. No dynamics here.

use std::collections::HashMap;
use std::sync::Mutex;

use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyUserWarning, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use treedyn::urdf::{model_from_urdf_str, UrdfOptions};

mod batch;
use batch::{input, run, shape_of, Input, Spare, Work};

type Arr<'py> = Bound<'py, numpy::PyArrayDyn<f64>>;
/// `rnea_derivatives_into` / `aba_derivatives_into`: three nv × nv matrices from (q, v, a or τ,
/// f_ext), written into the three slices.
type Derivatives = fn(&Model, &mut Data, &[f64], &[f64], &[f64], Option<&[Force]>, &mut [f64], &mut [f64], &mut [f64]) -> treedyn::Result<()>;

fn write_transforms(ts: &[Transform], o: &mut [f64]) {
    for (k, t) in ts.iter().enumerate() {
        o[k * 16..k * 16 + 16].copy_from_slice(&homogeneous(t));
    }
}

/// A float for a single state (a 0-d result), the (N,) array for a batch.
fn scalar_or_array(py: Python<'_>, arr: Arr<'_>) -> PyResult<Py<PyAny>> {
    if arr.ndim() > 0 {
        Ok(arr.into_any().unbind())
    } else {
        let x: f64 = arr.readonly().as_slice().map_err(|e| PyValueError::new_err(e.to_string()))?[0];
        Ok(x.into_pyobject(py)?.into_any().unbind())
    }
}
use treedyn::{Data, Error, Force, Model, ReferenceFrame, Rng, Transform, Vec3};

create_exception!(_core, ModelError, PyValueError, "A URDF or model that is not a valid kinematic tree.");
create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "A simulation that could not go on (diverged, interrupted); `.trajectory` holds the samples so far."
);
create_exception!(
    _core,
    SingularInertiaError,
    PyValueError,
    "The joint-space inertia is singular or indefinite (a massless body on a moving joint, say)."
);

pub(crate) fn to_py(e: Error) -> PyErr {
    match e {
        Error::Io { .. } | Error::Xml { .. } | Error::Urdf { .. } => ModelError::new_err(e.to_string()),
        Error::Singular { .. } => SingularInertiaError::new_err(e.to_string()),
        Error::Dimension { argument, expected, got } => {
            PyValueError::new_err(format!("argument '{argument}' has shape ({got},), expected ({expected},)"))
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Reads argument `name` as a float64 vector of length `width` (no batch axis).
fn in1<'py>(obj: &Bound<'py, PyAny>, name: &str, width: usize) -> PyResult<batch::Input<'py>> {
    input(obj, name, width, false)
}

/// Reads argument `name` as a float64 matrix of shape (rows, cols), row-major; `what` says what
/// the rows are, for the error message.
fn in_rows(obj: &Bound<'_, PyAny>, name: &str, rows: usize, cols: usize, what: &str) -> PyResult<Vec<f64>> {
    let arr: PyArrayLike2<'_, f64, AllowTypeChange> = batch::real_array(obj, name)?.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "argument '{name}' must be a 2-D float array of shape ({rows}, {cols}) ({what}), got shape {}",
            shape_of(obj)
        ))
    })?;
    let a = arr.as_array();
    if a.shape() != [rows, cols] {
        return Err(PyValueError::new_err(format!(
            "argument '{name}' has shape ({}, {}), expected ({rows}, {cols}) ({what})",
            a.shape()[0],
            a.shape()[1]
        )));
    }
    Ok(a.iter().copied().collect())
}

/// A Python callable `f(t, q, v) -> tau` as a controller; a Python exception stops the run and is
/// re-raised as is.
struct PyController {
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

fn trajectory_dict<'py>(py: Python<'py>, tr: &treedyn::Trajectory) -> PyResult<Bound<'py, PyDict>> {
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
    Ok(d)
}

fn out1<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, x)
}

fn out2<'py>(py: Python<'py>, x: &[f64], rows: usize, cols: usize) -> Bound<'py, PyArray2<f64>> {
    let a = PyArray2::<f64>::zeros(py, [rows, cols], false);
    // SAFETY: `a` was just created, is C-contiguous and not shared.
    unsafe { a.as_slice_mut().expect("fresh array").copy_from_slice(&x[..rows * cols]) };
    a
}

/// Writes the row-major matrices `a` (rows × wa) and `b` (rows × wb) side by side into `o`
/// (rows × (wa + wb)).
fn side_by_side(o: &mut [f64], a: &[f64], wa: usize, b: &[f64], wb: usize) {
    for ((row, ra), rb) in o.chunks_exact_mut(wa + wb).zip(a.chunks_exact(wa)).zip(b.chunks_exact(wb)) {
        row[..wa].copy_from_slice(ra);
        row[wa..].copy_from_slice(rb);
    }
}

/// The view of `arr` (C-contiguous) with `shape` and `strides` (in elements) from element `offset`,
/// sharing its memory (`arr` is the numpy base object). Made with numpy's C API: indexing from
/// Python, or through ndarray's dynamic-dimension views, costs more than the algorithm on small
/// models.
fn sub_view<'py>(arr: &Arr<'py>, offset: usize, shape: &[usize], strides: &[usize]) -> PyResult<Arr<'py>> {
    use numpy::npyffi::{get_type_object, npy_intp, NpyTypes, NPY_ARRAY_WRITEABLE, PY_ARRAY_API};
    use numpy::{Element, PyArrayDescrMethods};
    let py = arr.py();
    let n = shape.len();
    let last = offset + shape.iter().zip(strides).map(|(d, s)| d.saturating_sub(1) * s).sum::<usize>();
    if n > 4 || n != strides.len() || (shape.iter().all(|&d| d > 0) && last >= arr.len()) {
        return Err(PyValueError::new_err("internal error: view out of bounds")); // (not reachable from Python)
    }
    let mut dims = [0 as npy_intp; 4];
    let mut steps = [0 as npy_intp; 4];
    for k in 0..n {
        dims[k] = shape[k] as npy_intp;
        steps[k] = (strides[k] * std::mem::size_of::<f64>()) as npy_intp;
    }
    // SAFETY: the view lies inside `arr` (checked above), which becomes its base object (the reference
    // passed to SetBaseObject is a new one, which it steals) and so outlives it; the descriptor
    // reference is a new one too, which NewFromDescr steals.
    unsafe {
        let ptr = PY_ARRAY_API.PyArray_NewFromDescr(
            py,
            get_type_object(py, NpyTypes::PyArray_Type),
            f64::get_dtype(py).into_dtype_ptr(),
            n as std::ffi::c_int,
            dims.as_mut_ptr(),
            steps.as_mut_ptr(),
            arr.data().add(offset).cast(),
            NPY_ARRAY_WRITEABLE,
            std::ptr::null_mut(),
        );
        if ptr.is_null() {
            return Err(PyErr::fetch(py));
        }
        let view = Bound::from_owned_ptr(py, ptr);
        if PY_ARRAY_API.PyArray_SetBaseObject(py, ptr.cast(), arr.clone().into_ptr()) != 0 {
            return Err(PyErr::fetch(py));
        }
        Ok(view.cast_into_unchecked())
    }
}

/// The shape and C-order strides (in elements) of `arr`.
fn layout(arr: &Arr<'_>) -> ([usize; 4], [usize; 4], usize) {
    let shape = arr.shape();
    let n = shape.len().min(4);
    let (mut d, mut s) = ([0; 4], [0; 4]);
    let mut step = 1;
    for k in (0..n).rev() {
        d[k] = shape[k];
        s[k] = step;
        step *= shape[k];
    }
    (d, s, n)
}

/// `arr[..., a:b]` (a view).
fn last_axis<'py>(arr: &Arr<'py>, a: usize, b: usize) -> PyResult<Arr<'py>> {
    let (mut d, s, n) = layout(arr);
    d[n - 1] = b - a;
    sub_view(arr, a, &d[..n], &s[..n])
}

/// The three (…, nv, nv) blocks of a (…, 3, nv, nv) array, as views.
fn split3<'py>(arr: &Arr<'py>) -> PyResult<(Arr<'py>, Arr<'py>, Arr<'py>)> {
    let (d, s, n) = layout(arr);
    // drop the axis of length 3
    let (mut dd, mut ss) = ([0; 4], [0; 4]);
    let mut m = 0;
    for k in 0..n {
        if k != n - 3 {
            (dd[m], ss[m]) = (d[k], s[k]);
            m += 1;
        }
    }
    let part = |k: usize| sub_view(arr, k * s[n - 3], &dd[..m], &ss[..m]);
    Ok((part(0)?, part(1)?, part(2)?))
}

fn homogeneous(t: &Transform) -> [f64; 16] {
    let h = t.to_homogeneous();
    let mut o = [0.0; 16];
    for r in 0..4 {
        o[r * 4..r * 4 + 4].copy_from_slice(&h[r]);
    }
    o
}

fn parse_reference(reference: &str) -> PyResult<ReferenceFrame> {
    match reference {
        "local" => Ok(ReferenceFrame::Local),
        "world" => Ok(ReferenceFrame::World),
        "local_world_aligned" => Ok(ReferenceFrame::LocalWorldAligned),
        _ => Err(PyValueError::new_err(format!(
            "argument 'reference' is '{reference}', expected 'local', 'world' or 'local_world_aligned'"
        ))),
    }
}

fn seed_from_clock() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let t = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0);
    t ^ COUNTER.fetch_add(0x9E37_79B9_7F4A_7C15, Ordering::Relaxed)
}

/// A robot model (kinematic tree, joint models, inertias, limits) with its own workspace.
#[pyclass(frozen, name = "Model", module = "treedyn")]
struct PyModel {
    model: Model,
    /// The workspace of calls on one state.
    work: Mutex<Work>,
    /// The URDF text the model was read from, and its path when read from a file.
    urdf_xml: Option<String>,
    urdf_path: Option<String>,
    /// Frame index by name (the first frame of that name, as `Model::frame_id` finds): a call naming
    /// a frame looks it up in O(1), not by comparing with every frame's name.
    frame_ids: HashMap<String, usize>,
}

impl PyModel {
    fn new(model: Model, urdf_xml: Option<String>, urdf_path: Option<String>) -> Self {
        let work = Mutex::new(Work { data: Data::new(&model), spare: Spare::new() });
        let mut frame_ids = HashMap::with_capacity(model.frames.len());
        for (i, f) in model.frames.iter().enumerate() {
            frame_ids.entry(f.name.clone()).or_insert(i);
        }
        PyModel { model, work, urdf_xml, urdf_path, frame_ids }
    }

    /// Runs `f` on this model's workspace (or on a fresh one if another thread holds it).
    fn with_data<R>(&self, f: impl FnOnce(&Model, &mut Data) -> R) -> R {
        match self.work.try_lock() {
            Ok(mut w) => f(&self.model, &mut w.data),
            Err(_) => f(&self.model, &mut Data::new(&self.model)),
        }
    }

    fn frame_index(&self, name: &str) -> PyResult<usize> {
        self.frame_ids.get(name).copied().ok_or_else(|| {
            PyValueError::new_err(format!("the model has no frame (link) named '{name}'; frames are: {}", self.model.frames.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", ")))
        })
    }

    /// The arguments of `step` / `linearize_step`: (q, v, τ) (batched), f_ext and the integrator.
    #[allow(clippy::type_complexity)]
    fn step_args<'py>(&self, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>, integrator: &str) -> PyResult<(Input<'py>, Input<'py>, Input<'py>, Option<Vec<Force>>, treedyn::Integrator)> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v, tau) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?, input(tau, "tau", nv, true)?);
        // (the tolerances only matter to dopri5, which a single step refuses)
        let scheme = treedyn::Integrator::from_name(integrator, 1e-6, 1e-9).map_err(to_py)?;
        Ok((q, v, tau, self.f_ext(f_ext)?, scheme))
    }

    /// Runs a derivative algorithm returning three nv × nv matrices on (q, v, x) (batched), as
    /// views of one (…, 3, nv, nv) array.
    fn derivatives<'py>(&self, py: Python<'py>, args: [&Bound<'py, PyAny>; 3], names: [&str; 3], f_ext: Option<&Bound<'py, PyAny>>, f: Derivatives) -> PyResult<(Arr<'py>, Arr<'py>, Arr<'py>)> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v, x) = (input(args[0], names[0], nq, true)?, input(args[1], names[1], nv, true)?, input(args[2], names[2], nv, true)?);
        let fe = self.f_ext(f_ext)?;
        let arr = run(py, &self.model, &self.work, [&q, &v, &x], names, None, &[3, nv, nv], |m, d, [q, v, x], o| {
            // the three results straight into their blocks of the output (no copy)
            let (a, bc) = o.split_at_mut(nv * nv);
            let (b, c) = bc.split_at_mut(nv * nv);
            f(m, d, q, v, x, fe.as_deref(), a, b, c)
        })?;
        split3(&arr)
    }

    /// Per-body external wrenches from None, a {link name: [n; f]} dict, or an (n_bodies, 6) array.
    fn f_ext(&self, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<Force>>> {
        let Some(obj) = obj else { return Ok(None) };
        if obj.is_none() {
            return Ok(None);
        }
        let nb = self.model.n_bodies();
        let mut out = vec![Force::ZERO; nb];
        if let Ok(d) = obj.cast::<PyDict>() {
            let mut list = Vec::with_capacity(d.len());
            for (k, v) in d.iter() {
                let name: String = k.extract().map_err(|_| PyValueError::new_err("f_ext keys must be link names (str)"))?;
                let fid = self.frame_index(&name)?;
                let w = in1(&v, &format!("f_ext['{name}']"), 6)?;
                list.push((fid, Force::from_slice(w.values())));
            }
            self.model.frame_wrenches_to_bodies(&list, &mut out).map_err(to_py)?;
            return Ok(Some(out));
        }
        let w = in_rows(obj, "f_ext", nb, 6, "one wrench [n; f] per body, in body frames; or a dict {link name: wrench (6,)}")?;
        for (i, f) in out.iter_mut().enumerate() {
            *f = Force::from_slice(&w[i * 6..i * 6 + 6]);
        }
        Ok(Some(out))
    }
}

/// The built-in controllers, or a Python callable.
enum AnyController {
    Builtin(Box<dyn treedyn::Controller>),
    Python(PyController),
}

impl AnyController {
    fn as_mut(&mut self) -> &mut dyn treedyn::Controller {
        match self {
            AnyController::Builtin(c) => c.as_mut(),
            AnyController::Python(c) => c,
        }
    }
    fn take_py_error(&mut self) -> Option<PyErr> {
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
    fn controller(&self, _py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<AnyController> {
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
        let c: Box<dyn treedyn::Controller> = match kind.as_str() {
            "zero" => Box::new(ZeroTorque),
            "gravity" => Box::new(GravityCompensation),
            "constant" => Box::new(ConstantTorque::new(m, in1(&item(1)?, "tau", nv)?.values()).map_err(to_py)?),
            "pd" => Box::new(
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
                Box::new(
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
        Ok(AnyController::Builtin(c))
    }
}

/// Reads a 1-D float array of any length.
fn in1_any(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = batch::real_array(obj, name)?
        .extract()
        .map_err(|_| PyValueError::new_err(format!("argument '{name}' must be a 1-D array, got shape {}", shape_of(obj))))?;
    Ok(arr.as_array().to_vec())
}

#[pymethods]
impl PyModel {
    /// Loads a URDF from a file path or an XML string.
    #[staticmethod]
    #[pyo3(signature = (path_or_xml, floating_base=false, gravity=None))]
    fn from_urdf(
        py: Python<'_>,
        path_or_xml: &Bound<'_, PyAny>,
        floating_base: bool,
        gravity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let mut opts = UrdfOptions { floating_base, ..Default::default() };
        if let Some(g) = gravity {
            if !g.is_none() {
                let g = in1(g, "gravity", 3)?;
                let s = g.values();
                if !s.iter().all(|x| x.is_finite()) {
                    return Err(PyValueError::new_err("argument 'gravity' holds a non-finite value"));
                }
                opts.gravity = Vec3::new(s[0], s[1], s[2]);
            }
        }
        let text: String = if path_or_xml.is_instance_of::<PyString>() {
            path_or_xml.extract()?
        } else {
            // os.PathLike
            let os = py.import("os")?;
            os.call_method1("fspath", (path_or_xml,))?.extract()?
        };
        // XML text (a byte-order mark before it included), else a path
        let (model, xml, path) = if text.trim_start_matches('\u{feff}').trim_start().starts_with('<') {
            (model_from_urdf_str(&text, "<string>", &opts), text, None)
        } else {
            let xml = treedyn::urdf::read_urdf_file(&text).map_err(to_py)?;
            (model_from_urdf_str(&xml, &text, &opts), xml, Some(text))
        };
        let model = model.map_err(to_py)?;
        for w in &model.warnings {
            PyErr::warn(py, &py.get_type::<PyUserWarning>(), &std::ffi::CString::new(w.as_str()).unwrap_or_default(), 1)?;
        }
        Ok(PyModel::new(model, Some(xml), path))
    }

    /// The URDF text the model was read from.
    #[getter]
    fn urdf_xml(&self) -> Option<&str> {
        self.urdf_xml.as_deref()
    }
    /// The URDF file the model was read from (None when read from a string).
    #[getter]
    fn urdf_path(&self) -> Option<&str> {
        self.urdf_path.as_deref()
    }

    /// A copy of this model with another gravity vector (world frame, m/s²).
    fn with_gravity(&self, gravity: &Bound<'_, PyAny>) -> PyResult<Self> {
        let g = in1(gravity, "gravity", 3)?;
        let s = g.values();
        if !s.iter().all(|x| x.is_finite()) {
            return Err(PyValueError::new_err("argument 'gravity' holds a non-finite value"));
        }
        let mut m = self.model.clone();
        m.set_gravity(Vec3::new(s[0], s[1], s[2]));
        Ok(PyModel::new(m, self.urdf_xml.clone(), self.urdf_path.clone()))
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }
    /// Number of configuration coordinates.
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq
    }
    /// Number of velocity coordinates.
    #[getter]
    fn nv(&self) -> usize {
        self.model.nv
    }
    /// Number of bodies (the fixed root, body 0, included).
    #[getter]
    fn n_bodies(&self) -> usize {
        self.model.n_bodies()
    }
    /// Names of the moving joints, in body order (bodies 1..n_bodies).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joint_names().iter().map(|s| s.to_string()).collect()
    }
    /// URDF types of the moving joints (revolute, continuous, prismatic, planar, floating).
    #[getter]
    fn joint_types(&self) -> Vec<String> {
        self.model.joints[1..].iter().map(|j| j.kind.clone()).collect()
    }
    /// Body names (n_bodies): the child link of each body's joint.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.model.body_names.clone()
    }
    /// Frame names: every URDF link.
    #[getter]
    fn frame_names(&self) -> Vec<String> {
        self.model.frames.iter().map(|f| f.name.clone()).collect()
    }
    /// Parent body of each body (parents[0] = 0).
    #[getter]
    fn parents(&self) -> Vec<usize> {
        self.model.parent.clone()
    }
    /// Body carrying each frame.
    #[getter]
    fn frame_bodies(&self) -> Vec<usize> {
        self.model.frames.iter().map(|f| f.body).collect()
    }
    /// Gravity (3,), world frame.
    #[getter]
    fn gravity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.gravity.0)
    }
    /// Total mass (kg).
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model.total_mass()
    }
    /// Lower position limits (nq,), -inf where unbounded.
    #[getter]
    fn lower_position_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.lower_position_limit)
    }
    /// Upper position limits (nq,), +inf where unbounded.
    #[getter]
    fn upper_position_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.upper_position_limit)
    }
    /// Velocity limits (nv,).
    #[getter]
    fn velocity_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.velocity_limit)
    }
    /// Effort limits (nv,).
    #[getter]
    fn effort_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.effort_limit)
    }
    /// Viscous damping (nv,) from URDF <dynamics>.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.damping)
    }
    /// Coulomb friction (nv,) from URDF <dynamics>.
    #[getter]
    fn friction<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.friction)
    }
    /// Warnings raised while loading.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.model.warnings.clone()
    }
    /// Mass of each body (n_bodies,), merged links included.
    #[getter]
    fn body_masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let m: Vec<f64> = self.model.inertias.iter().map(|i| i.mass).collect();
        out1(py, &m)
    }

    /// Centre of mass of each body (n_bodies, 3), in the body frame (m), merged links included.
    #[getter]
    fn body_coms<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let c: Vec<f64> = self.model.inertias.iter().flat_map(|i| i.com().0).collect();
        out2(py, &c, self.model.n_bodies(), 3)
    }

    /// Rotational inertia of each body about its centre of mass (n_bodies, 3, 3), in body-frame
    /// axes (kg·m²), merged links included.
    #[getter]
    fn body_inertias<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let v: Vec<f64> = self.model.inertias.iter().flat_map(|i| i.inertia_about_com().0.concat()).collect();
        PyArray1::from_vec(py, v).reshape([self.model.n_bodies(), 3, 3])
    }

    /// First index in q of joint `name`.
    fn q_index(&self, name: &str) -> PyResult<usize> {
        Ok(self.model.joints[self.model.joint_id(name).map_err(to_py)?].idx_q)
    }
    /// First index in v of joint `name`.
    fn v_index(&self, name: &str) -> PyResult<usize> {
        Ok(self.model.joints[self.model.joint_id(name).map_err(to_py)?].idx_v)
    }
    /// (nq, nv) of joint `name`.
    fn joint_dims(&self, name: &str) -> PyResult<(usize, usize)> {
        let j = &self.model.joints[self.model.joint_id(name).map_err(to_py)?];
        Ok((j.nq(), j.nv()))
    }

    /// The neutral configuration (nq,).
    fn neutral<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut q = vec![0.0; self.model.nq];
        treedyn::neutral(&self.model, &mut q).map_err(to_py)?;
        Ok(out1(py, &q))
    }
    /// A random configuration (nq,) within finite limits; `seed` makes it reproducible.
    #[pyo3(signature = (seed=None))]
    fn random_configuration<'py>(&self, py: Python<'py>, seed: Option<u64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut rng = Rng::new(seed.unwrap_or_else(seed_from_clock));
        let mut q = vec![0.0; self.model.nq];
        treedyn::random_configuration(&self.model, &mut rng, &mut q).map_err(to_py)?;
        Ok(out1(py, &q))
    }
    /// q ⊕ v·dt (nq,) on the configuration manifold; batched over a leading axis.
    #[pyo3(signature = (q, v, dt=1.0, out=None))]
    fn integrate<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, dt: f64, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?);
        run(py, &self.model, &self.work, [&q, &v], ["q", "v"], out, &[nq], |m, _, [q, v], o| treedyn::integrate(m, q, v, dt, o))
    }
    /// q1 ⊖ q0 (nv,): the velocity taking q0 to q1 in unit time; batched over a leading axis.
    #[pyo3(signature = (q0, q1, out=None))]
    fn difference<'py>(&self, py: Python<'py>, q0: &Bound<'py, PyAny>, q1: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q0, q1) = (input(q0, "q0", nq, true)?, input(q1, "q1", nq, true)?);
        run(py, &self.model, &self.work, [&q0, &q1], ["q0", "q1"], out, &[nv], |m, _, [a, b], o| treedyn::difference(m, a, b, o))
    }
    /// A copy of q (nq,) with unit free-flyer quaternions; batched over a leading axis.
    #[pyo3(signature = (q, out=None))]
    fn normalize<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let nq = self.model.nq;
        let q = input(q, "q", nq, true)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[nq], |m, _, [q], o| {
            o.copy_from_slice(q);
            treedyn::normalize(m, o)
        })
    }

    /// Body placements in the world: (n_bodies, 4, 4) (batched: (N, n_bodies, 4, 4)), or
    /// {body name: (4, 4)} with as_dict=True.
    #[pyo3(signature = (q, as_dict=false, out=None))]
    fn forward_kinematics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, as_dict: bool, out: Option<&Bound<'py, PyAny>>) -> PyResult<Py<PyAny>> {
        let nb = self.model.n_bodies();
        let q = input(q, "q", self.model.nq, !as_dict)?;
        let arr = run(py, &self.model, &self.work, [&q], ["q"], out, &[nb, 4, 4], |m, d, [q], o| {
            treedyn::forward_kinematics(m, d, q)?;
            write_transforms(&d.o_m, o);
            Ok(())
        })?;
        if !as_dict {
            return Ok(arr.into_any().unbind());
        }
        let dict = PyDict::new(py);
        for (i, name) in self.model.body_names.iter().enumerate() {
            dict.set_item(name, arr.get_item(i)?)?;
        }
        Ok(dict.into_any().unbind())
    }
    /// Frame placements in the world: (n_frames, 4, 4) in `frame_names` order; batched over a
    /// leading axis.
    #[pyo3(signature = (q, out=None))]
    fn frame_placements<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let nf = self.model.frames.len();
        let q = input(q, "q", self.model.nq, true)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[nf, 4, 4], |m, d, [q], o| {
            treedyn::forward_kinematics(m, d, q)?;
            treedyn::update_frame_placements(m, d);
            write_transforms(&d.o_mf, o);
            Ok(())
        })
    }
    /// World placement (4, 4) of the frame (URDF link) `name`; batched over a leading axis.
    #[pyo3(signature = (q, name, out=None))]
    fn frame_placement<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, name: &str, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        let fid = self.frame_index(name)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[4, 4], |m, d, [q], o| {
            let t = treedyn::frame_placement(m, d, q, fid)?;
            write_transforms(&[t], o);
            Ok(())
        })
    }
    /// Jacobian (6, nv), rows [angular; linear], of frame `name` in `reference`: 'local',
    /// 'world' or 'local_world_aligned'; batched over a leading axis.
    #[pyo3(signature = (q, name, reference="local", out=None))]
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, name: &str, reference: &str, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        let fid = self.frame_index(name)?;
        let r = parse_reference(reference)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[6, self.model.nv], |m, d, [q], o| {
            o.copy_from_slice(treedyn::frame_jacobian(m, d, q, fid, r)?);
            Ok(())
        })
    }
    /// Derivatives of the velocity V = J(q) v of frame `name` in `reference` ('local', 'world',
    /// 'local_world_aligned'): `(dV_dq, dV_dv)`, each (6, nv) (batched: (N, 6, nv)), with
    /// `dV_dv = J` and ∂/∂q along `integrate(q, δ)`.
    #[pyo3(signature = (q, v, name, reference="local"))]
    fn frame_velocity_derivatives<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, name: &str, reference: &str) -> PyResult<(Arr<'py>, Arr<'py>)> {
        let (q, v) = (input(q, "q", self.model.nq, true)?, input(v, "v", self.model.nv, true)?);
        let fid = self.frame_index(name)?;
        let r = parse_reference(reference)?;
        let nv = self.model.nv;
        let arr = run(py, &self.model, &self.work, [&q, &v], ["q", "v"], None, &[6, 2 * nv], |m, d, [q, v], o| {
            let (dq, dv) = treedyn::frame_velocity_derivatives(m, d, q, v, fid, r)?;
            side_by_side(o, dq, nv, dv, nv);
            Ok(())
        })?;
        Ok((last_axis(&arr, 0, nv)?, last_axis(&arr, nv, 2 * nv)?))
    }
    /// `∂g/∂q` (nv, nv) of the gravity torques g(q), along `integrate(q, δ)`; batched.
    #[pyo3(signature = (q, out=None))]
    fn gravity_derivatives<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        let nv = self.model.nv;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[nv, nv], |m, d, [q], o| {
            o.copy_from_slice(treedyn::gravity_derivatives(m, d, q)?);
            Ok(())
        })
    }
    /// The lecture's body Jacobian J_i (6, nv) of body `body` (name or index): V_i = J_i v in the
    /// body frame; batched over a leading axis.
    #[pyo3(signature = (q, body, out=None))]
    fn body_jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, body: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        let b = match body.extract::<usize>() {
            Ok(i) => i,
            Err(_) => {
                let name: String = body.extract().map_err(|_| PyValueError::new_err("argument 'body' must be a body name or index"))?;
                self.model.body_id(&name).map_err(to_py)?
            }
        };
        run(py, &self.model, &self.work, [&q], ["q"], out, &[6, self.model.nv], |m, d, [q], o| {
            o.copy_from_slice(treedyn::body_jacobian(m, d, q, b)?);
            Ok(())
        })
    }

    /// Inverse dynamics τ (nv,) by RNEA; f_ext: None, {link name: [n; f] in the link frame} or
    /// (n_bodies, 6) wrenches in body frames (shared by every state of a batch). Batched: q (N, nq),
    /// v and a (N, nv) (or 1-D, broadcast) give (N, nv).
    #[pyo3(signature = (q, v, a, f_ext=None, out=None))]
    fn rnea<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, a: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v, a) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?, input(a, "a", nv, true)?);
        let fe = self.f_ext(f_ext)?;
        // large batches without external forces go LANES states at a time (SIMD across states)
        let kernel = |m: &Model, ws: &mut treedyn::lanes::AbaLaneData, [q, v, a]: [[&[f64]; treedyn::lanes::LANES]; 3], o: [&mut [f64]; treedyn::lanes::LANES]| {
            treedyn::lanes::rnea_lanes(m, ws.rnea_data(), q, v, a, o)
        };
        let lane: Option<&batch::LaneKernel<'_, 3>> = if fe.is_none() && treedyn::lanes::supports(&self.model) { Some(&kernel) } else { None };
        batch::run_with_lanes(py, &self.model, &self.work, [&q, &v, &a], ["q", "v", "a"], out, &[nv], |m, d, [q, v, a], o| {
            o.copy_from_slice(match &fe {
                None => treedyn::rnea(m, d, q, v, a)?,
                Some(f) => treedyn::rnea_ext(m, d, q, v, a, f)?,
            });
            Ok(())
        }, lane)
    }
    /// Alias of `rnea`.
    #[pyo3(signature = (q, v, a, f_ext=None, out=None))]
    fn inverse_dynamics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, a: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        self.rnea(py, q, v, a, f_ext, out)
    }
    /// Bias forces c̃(q, v) = RNEA(q, v, 0) (nv,), gravity and f_ext included; batched.
    #[pyo3(signature = (q, v, f_ext=None, out=None))]
    fn bias_forces<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?);
        let fe = self.f_ext(f_ext)?;
        let zeros = vec![0.0; nv];
        let kernel = |m: &Model, ws: &mut treedyn::lanes::AbaLaneData, [q, v]: [[&[f64]; treedyn::lanes::LANES]; 2], o: [&mut [f64]; treedyn::lanes::LANES]| {
            treedyn::lanes::rnea_lanes(m, ws.rnea_data(), q, v, [zeros.as_slice(); treedyn::lanes::LANES], o)
        };
        let lane: Option<&batch::LaneKernel<'_, 2>> = if fe.is_none() && treedyn::lanes::supports(&self.model) { Some(&kernel) } else { None };
        batch::run_with_lanes(py, &self.model, &self.work, [&q, &v], ["q", "v"], out, &[nv], |m, d, [q, v], o| {
            o.copy_from_slice(treedyn::bias_forces(m, d, q, v, fe.as_deref())?);
            Ok(())
        }, lane)
    }
    /// Generalised gravity g(q) (nv,); batched.
    #[pyo3(signature = (q, out=None))]
    fn gravity_forces<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        let zeros = vec![0.0; self.model.nv];
        let kernel = |m: &Model, ws: &mut treedyn::lanes::AbaLaneData, [q]: [[&[f64]; treedyn::lanes::LANES]; 1], o: [&mut [f64]; treedyn::lanes::LANES]| {
            let z = [zeros.as_slice(); treedyn::lanes::LANES];
            treedyn::lanes::rnea_lanes(m, ws.rnea_data(), q, z, z, o)
        };
        let lane: Option<&batch::LaneKernel<'_, 1>> = if treedyn::lanes::supports(&self.model) { Some(&kernel) } else { None };
        batch::run_with_lanes(py, &self.model, &self.work, [&q], ["q"], out, &[self.model.nv], |m, d, [q], o| {
            o.copy_from_slice(treedyn::gravity_forces(m, d, q)?);
            Ok(())
        }, lane)
    }
    /// Mass matrix M(q) (nv, nv) by 'crba' or by the lecture's 'rnea' columns; batched.
    #[pyo3(signature = (q, method="crba", out=None))]
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, method: &str, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        let nv = self.model.nv;
        let by_rnea = match method {
            "crba" => false,
            "rnea" => true,
            _ => return Err(PyValueError::new_err(format!("argument 'method' is '{method}', expected 'crba' or 'rnea'"))),
        };
        run(py, &self.model, &self.work, [&q], ["q"], out, &[nv, nv], |m, d, [q], o| {
            o.copy_from_slice(if by_rnea { treedyn::mass_matrix_rnea(m, d, q)? } else { treedyn::crba(m, d, q)? });
            Ok(())
        })
    }
    /// Alias of `mass_matrix(q, method="crba")`.
    #[pyo3(signature = (q, out=None))]
    fn crba<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        self.mass_matrix(py, q, "crba", out)
    }
    /// Coriolis matrix C(q, v) (nv, nv) with C v = c̃ − g and Ṁ − 2C skew-symmetric; batched.
    #[pyo3(signature = (q, v, out=None))]
    fn coriolis_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?);
        run(py, &self.model, &self.work, [&q, &v], ["q", "v"], out, &[nv, nv], |m, d, [q, v], o| {
            o.copy_from_slice(treedyn::coriolis_matrix(m, d, q, v)?);
            Ok(())
        })
    }
    /// Forward dynamics q̈ (nv,) by the Articulated-Body Algorithm; batched.
    #[pyo3(signature = (q, v, tau, f_ext=None, out=None))]
    fn aba<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        self.forward_dynamics(py, q, v, tau, f_ext, "aba", out)
    }
    /// Forward dynamics q̈ (nv,) by 'aba' or by 'crba' (Cholesky solve of M q̈ = τ − c̃); batched.
    #[pyo3(signature = (q, v, tau, f_ext=None, method="aba", out=None))]
    #[allow(clippy::too_many_arguments)]
    fn forward_dynamics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>, method: &str, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v, tau) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?, input(tau, "tau", nv, true)?);
        let fe = self.f_ext(f_ext)?;
        let by_aba = match method {
            "aba" => true,
            "crba" => false,
            _ => return Err(PyValueError::new_err(format!("argument 'method' is '{method}', expected 'aba' or 'crba'"))),
        };
        // large batches of ABA without external forces go LANES states at a time
        let kernel = |m: &Model, w: &mut treedyn::lanes::AbaLaneData, [q, v, t]: [[&[f64]; treedyn::lanes::LANES]; 3], o: [&mut [f64]; treedyn::lanes::LANES]| {
            treedyn::lanes::aba_lanes(m, w, q, v, t, o)
        };
        let lane: Option<&batch::LaneKernel<'_, 3>> =
            if by_aba && fe.is_none() && treedyn::lanes::supports_aba(&self.model) { Some(&kernel) } else { None };
        batch::run_with_lanes(py, &self.model, &self.work, [&q, &v, &tau], ["q", "v", "tau"], out, &[nv], |m, d, [q, v, t], o| {
            o.copy_from_slice(if by_aba {
                treedyn::aba(m, d, q, v, t, fe.as_deref())?
            } else {
                treedyn::forward_dynamics_crba(m, d, q, v, t, fe.as_deref())?
            });
            Ok(())
        }, lane)
    }
    /// Analytical derivatives of inverse dynamics at (q, v, a): `(dtau_dq, dtau_dv, M)`, each
    /// (nv, nv) (or (N, nv, nv) for a batch), rows τ and columns the coordinate differentiated.
    /// ∂/∂q is along the tangent perturbation δ of `integrate(q, δ)` (a free-flyer's `[δθ; δp]` in
    /// the base frame); `M = ∂τ/∂a`. External wrenches `f_ext` as for `rnea`. The three arrays are
    /// views of one (3, nv, nv) block per state.
    #[pyo3(signature = (q, v, a, f_ext=None))]
    fn rnea_derivatives<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, a: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>) -> PyResult<(Arr<'py>, Arr<'py>, Arr<'py>)> {
        self.derivatives(py, [q, v, a], ["q", "v", "a"], f_ext, treedyn::rnea_derivatives_into)
    }
    /// Analytical derivatives of forward dynamics q̈ = ABA(q, v, τ): `(ddq_dq, ddq_dv, Minv)`, each
    /// (nv, nv) (or (N, nv, nv)), with `Minv = ∂q̈/∂τ = M⁻¹`; ∂/∂q along `integrate(q, δ)` as for
    /// `rnea_derivatives`. Computed from the RNEA derivatives at q̈ and M⁻¹, no finite differences.
    #[pyo3(signature = (q, v, tau, f_ext=None))]
    fn aba_derivatives<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>) -> PyResult<(Arr<'py>, Arr<'py>, Arr<'py>)> {
        self.derivatives(py, [q, v, tau], ["q", "v", "tau"], f_ext, treedyn::aba_derivatives_into)
    }
    /// One step of a fixed-step integrator ('euler', 'semi_implicit_euler', 'rk4') of length `dt`
    /// under constant τ: `(q_next (nq,), v_next (nv,))`, the step `simulate` takes (RK4 on the
    /// manifold; URDF damping and friction when `joint_dynamics`); batched.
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
    /// Linearisation of one `step`: `(A (2nv, 2nv), B (2nv, nv))` (batched: (N, 2nv, 2nv) and
    /// (N, 2nv, nv)) with `(δq⁺; δv⁺) = A (δq; δv) + B δτ`, δq in the tangent space
    /// (`integrate(q, δq)`) at the input and at the output q⁺; exact derivatives of the step
    /// (Euler, semi-implicit Euler, RK4 through its stages), from the analytical ABA derivatives.
    #[pyo3(signature = (q, v, tau, dt, integrator="rk4", joint_dynamics=false, f_ext=None))]
    #[allow(clippy::too_many_arguments)]
    fn linearize_step<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, dt: f64, integrator: &str, joint_dynamics: bool, f_ext: Option<&Bound<'py, PyAny>>) -> PyResult<(Arr<'py>, Arr<'py>)> {
        let nv = self.model.nv;
        let (q, v, tau, fe, scheme) = self.step_args(q, v, tau, f_ext, integrator)?;
        let arr = run(py, &self.model, &self.work, [&q, &v, &tau], ["q", "v", "tau"], None, &[2 * nv, 3 * nv], |m, d, [q, v, t], o| {
            let opts = treedyn::StepOptions { joint_dynamics, f_ext: fe.as_deref() };
            let (a, b) = treedyn::linearize_step(m, d, q, v, t, dt, scheme, &opts)?;
            side_by_side(o, a, 2 * nv, b, nv); // rows of [A | B]
            Ok(())
        })?;
        Ok((last_axis(&arr, 0, 2 * nv)?, last_axis(&arr, 2 * nv, 3 * nv)?))
    }
    /// Inverse mass matrix M⁻¹(q) (nv, nv); batched.
    #[pyo3(signature = (q, out=None))]
    fn inverse_mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        let nv = self.model.nv;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[nv, nv], |m, d, [q], o| {
            treedyn::inverse_mass_matrix_into(m, d, q, o)
        })
    }
    /// Kinetic energy ½ vᵀ M v (J): a float, or (N,) for a batch.
    fn kinetic_energy<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let (q, v) = (input(q, "q", self.model.nq, true)?, input(v, "v", self.model.nv, true)?);
        let arr = run(py, &self.model, &self.work, [&q, &v], ["q", "v"], None, &[], |m, d, [q, v], o| {
            o[0] = treedyn::kinetic_energy(m, d, q, v)?;
            Ok(())
        })?;
        scalar_or_array(py, arr)
    }
    /// Potential energy in gravity (J), zero at the world origin: a float, or (N,) for a batch.
    fn potential_energy<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Py<PyAny>> {
        let q = input(q, "q", self.model.nq, true)?;
        let arr = run(py, &self.model, &self.work, [&q], ["q"], None, &[], |m, d, [q], o| {
            o[0] = treedyn::potential_energy(m, d, q)?;
            Ok(())
        })?;
        scalar_or_array(py, arr)
    }
    /// Centre of mass (3,) in the world frame; batched.
    #[pyo3(signature = (q, out=None))]
    fn center_of_mass<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[3], |m, d, [q], o| {
            o.copy_from_slice(&treedyn::center_of_mass(m, d, q)?.0);
            Ok(())
        })
    }
    /// Total spatial momentum (6,) [angular; linear] in the world frame, about the world origin;
    /// batched.
    #[pyo3(signature = (q, v, out=None))]
    fn momentum<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (q, v) = (input(q, "q", self.model.nq, true)?, input(v, "v", self.model.nv, true)?);
        run(py, &self.model, &self.work, [&q, &v], ["q", "v"], out, &[6], |m, d, [q, v], o| {
            o.copy_from_slice(&treedyn::momentum(m, d, q, v)?.to_array());
            Ok(())
        })
    }

    /// The armature (rotor inertia) per coordinate of v (nv,).
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.armature)
    }
    /// A copy of this model with armature (nv,) or one value for every coordinate (kg·m² / kg),
    /// used by rnea, mass_matrix, aba and the energies.
    fn with_armature(&self, armature: &Bound<'_, PyAny>) -> PyResult<Self> {
        let nv = self.model.nv;
        let values = match armature.extract::<f64>() {
            Ok(x) => vec![x; nv],
            Err(_) => in1(armature, "armature", nv)?.values().to_vec(),
        };
        let mut m = self.model.clone();
        m.set_armature(&values).map_err(to_py)?;
        Ok(PyModel::new(m, self.urdf_xml.clone(), self.urdf_path.clone()))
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

    /// Runs a simulation (see `treedyn.simulate`, which wraps this): returns a dict of arrays t,
    /// q, v, a, tau, kinetic_energy, potential_energy and step counts.
    #[pyo3(signature = (q0, v0, t0, t1, dt, integrator, rtol, atol, controller, f_ext=None, joint_dynamics=false, max_speed=1e6, progress=None))]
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

    fn __repr__(&self) -> String {
        format!(
            "Model('{}', nq={}, nv={}, bodies={}, frames={}, mass={:.3} kg)",
            self.model.name,
            self.model.nq,
            self.model.nv,
            self.model.n_bodies(),
            self.model.frames.len(),
            self.model.total_mass()
        )
    }
}

/// The SE(3) logarithm `[ω; v]` (6,) of a placement (4, 4): the twist whose exponential (in the
/// moving frame) gives it.
#[pyfunction]
fn log6<'py>(py: Python<'py>, placement: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = in_rows(placement, "placement", 4, 4, "a homogeneous transform")?;
    let t = Transform::new(
        treedyn::Mat3([[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]]),
        Vec3::new(m[3], m[7], m[11]),
    );
    if !(t.rot.is_finite() && t.trans.is_finite()) {
        return Err(PyValueError::new_err("argument 'placement' holds a non-finite value"));
    }
    Ok(out1(py, &treedyn::spatial::log6(&t).to_array()))
}

/// `{name: URDF text}` of the models bundled with treedyn.
#[pyfunction]
fn bundled_models() -> std::collections::BTreeMap<&'static str, &'static str> {
    treedyn::bundled::BUNDLED_MODELS.iter().copied().collect()
}

/// Sets the number of worker threads used by batched calls (0: all cores).
#[pyfunction]
fn set_num_threads(n: usize) -> PyResult<()> {
    batch::set_num_threads(n)
}

/// The number of worker threads used by batched calls.
#[pyfunction]
fn get_num_threads() -> usize {
    batch::num_threads()
}

/// treedyn's compiled core.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(bundled_models, m)?)?;
    m.add_function(wrap_pyfunction!(log6, m)?)?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add("SingularInertiaError", m.py().get_type::<SingularInertiaError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(set_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(get_num_threads, m)?)?;
    Ok(())
}
