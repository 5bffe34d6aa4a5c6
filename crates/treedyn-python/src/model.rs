//! The `Model` class: the model, its workspace, and what it tells about itself (names, sizes,
//! limits, inertias); copies with another gravity or armature.

use std::collections::HashMap;
use std::sync::Mutex;

use crate::derivatives::Derivatives;
use crate::prelude::*;

/// Where a model was read from: the text, the file (None for a string) and the format
/// (`urdf`, `mjcf`), with what it takes to read it again (`__reduce__`, in io.rs): the name the
/// reader gave the text, the load options, and for MJCF the folder its includes and meshes were
/// found in and the files it read besides the text.
#[derive(Clone, Debug, Default)]
pub(crate) struct Source {
    pub(crate) xml: Option<String>,
    pub(crate) path: Option<String>,
    pub(crate) format: Option<&'static str>,
    /// The name of the text in the reader's messages (the path, or `<string>`).
    pub(crate) name: String,
    /// The folder (absolute) MJCF includes and meshes, or URDF collision meshes, were found
    /// relative to; None for a URDF read from a string.
    pub(crate) dir: Option<std::path::PathBuf>,
    /// The files the MJCF reader read besides the text (includes, then meshes): each one's path
    /// (absolute) and its bytes, read right after loading (shared by the model's copies).
    pub(crate) files: Vec<(std::path::PathBuf, std::sync::Arc<Vec<u8>>)>,
    /// URDF: attach the root by a free-flyer.
    pub(crate) floating_base: bool,
    /// URDF: the folders `package://` collision meshes were looked up in first.
    pub(crate) package_dirs: Vec<std::path::PathBuf>,
    /// The reader's `strict` and `mimic` options.
    pub(crate) strict: bool,
    pub(crate) mimic: bool,
}

/// A robot model (kinematic tree, joint models, inertias, limits) with its own workspace.
#[pyclass(frozen, name = "Model", module = "treedyn")]
pub(crate) struct PyModel {
    pub(crate) model: Model,
    /// The workspace of calls on one state.
    pub(crate) work: Mutex<Work>,
    /// The text the model was read from, its path when read from a file, and its format.
    pub(crate) source: Source,
    /// Frame index by name (the first frame of that name, as `Model::frame_id` finds): a call naming
    /// a frame looks it up in O(1), not by comparing with every frame's name.
    pub(crate) frame_ids: HashMap<String, usize>,
    /// The constraint sets last used with this model, with their workspaces.
    pub(crate) constraint_sets: crate::constraints::ConstraintCache,
}

impl PyModel {
    pub(crate) fn new(model: Model, source: Source) -> Self {
        let work = Mutex::new(Work { data: Data::new(&model), spare: Spare::new() });
        let mut frame_ids = HashMap::with_capacity(model.frames.len());
        for (i, f) in model.frames.iter().enumerate() {
            frame_ids.entry(f.name.clone()).or_insert(i);
        }
        PyModel { model, work, source, frame_ids, constraint_sets: Default::default() }
    }

    /// Runs `f` on this model's workspace (or on a fresh one if another thread holds it).
    pub(crate) fn with_data<R>(&self, f: impl FnOnce(&Model, &mut Data) -> R) -> R {
        match self.work.try_lock() {
            Ok(mut w) => f(&self.model, &mut w.data),
            Err(_) => f(&self.model, &mut Data::new(&self.model)),
        }
    }

    pub(crate) fn frame_index(&self, name: &str) -> PyResult<usize> {
        self.frame_ids.get(name).copied().ok_or_else(|| {
            PyValueError::new_err(format!("the model has no frame (link) named '{name}'; frames are: {}", self.model.frames.iter().map(|f| f.name.as_str()).collect::<Vec<_>>().join(", ")))
        })
    }

    /// The arguments of `step` / `linearize_step`: (q, v, τ) (batched), f_ext and the integrator.
    #[allow(clippy::type_complexity)]
    pub(crate) fn step_args<'py>(&self, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>, integrator: &str) -> PyResult<(Input<'py>, Input<'py>, Input<'py>, Option<Vec<Force>>, treedyn::Integrator)> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v, tau) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?, input(tau, "tau", nv, true)?);
        // (the tolerances only matter to dopri5, which a single step refuses)
        let scheme = treedyn::Integrator::from_name(integrator, 1e-6, 1e-9).map_err(to_py)?;
        Ok((q, v, tau, self.f_ext(f_ext)?, scheme))
    }

    /// Runs a derivative algorithm returning three nv × nv matrices on (q, v, x) (batched), as
    /// views of one (…, 3, nv, nv) array.
    pub(crate) fn derivatives<'py>(&self, py: Python<'py>, args: [&Bound<'py, PyAny>; 3], names: [&str; 3], f_ext: Option<&Bound<'py, PyAny>>, f: Derivatives) -> PyResult<(Arr<'py>, Arr<'py>, Arr<'py>)> {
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
    pub(crate) fn f_ext(&self, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<Force>>> {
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

#[pymethods]
impl PyModel {
    /// A copy of this model with another gravity vector (world frame, m/s²).
    fn with_gravity(&self, gravity: &Bound<'_, PyAny>) -> PyResult<Self> {
        let g = in1(gravity, "gravity", 3)?;
        let s = g.values();
        if !s.iter().all(|x| x.is_finite()) {
            return Err(PyValueError::new_err("argument 'gravity' holds a non-finite value"));
        }
        let mut m = self.model.clone();
        m.set_gravity(Vec3::new(s[0], s[1], s[2]));
        Ok(PyModel::new(m, self.source.clone()))
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// Number of configuration coordinates (the independent ones: a mimic joint has none).
    #[getter]
    fn nq(&self) -> usize {
        self.model.nq
    }

    /// Number of velocity coordinates (the independent ones: a mimic joint has none, see
    /// `mimic_joints`).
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

    /// Types of the moving joints as the file writes them (URDF: revolute, continuous, prismatic,
    /// planar, floating, spherical; MJCF: hinge, slide, ball, free).
    #[getter]
    fn joint_types(&self) -> Vec<String> {
        self.model.joints[1..].iter().map(|j| j.kind.clone()).collect()
    }

    /// Body names (n_bodies): the child link of each body's joint.
    #[getter]
    fn body_names(&self) -> Vec<String> {
        self.model.body_names.clone()
    }

    /// Frame names: every URDF link; every MJCF body and site.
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

    /// Spring stiffness per coordinate of v (nv,), from MJCF `stiffness` (zero for URDF).
    #[getter]
    fn stiffness<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.stiffness)
    }

    /// Where the joint springs are relaxed (nq,): a configuration (MJCF `springref`, a free
    /// joint's written pose; neutral unless set).
    #[getter]
    fn spring_reference<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.spring_reference)
    }

    /// The configuration as the file writes the robot (nq,): MJCF's `qpos0` (hinge and slide
    /// `ref`, a free joint's body pose, identity ball joints); `neutral()` for URDF. The CLI's
    /// default initial configuration.
    #[getter]
    fn initial_configuration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.initial_configuration)
    }

    /// Viscous damping (nv,) from URDF <dynamics> or MJCF `damping`.
    #[getter]
    fn damping<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.damping)
    }

    /// Coulomb friction (nv,) from URDF <dynamics> or MJCF `frictionloss`.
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

    /// First index in q of joint `name`; a mimic joint has none: ValueError naming the joint it
    /// copies.
    fn q_index(&self, name: &str) -> PyResult<usize> {
        self.model.q_index(self.model.joint_id(name).map_err(to_py)?).map_err(to_py)
    }

    /// First index in v of joint `name`; a mimic joint has none: ValueError naming the joint it
    /// copies.
    fn v_index(&self, name: &str) -> PyResult<usize> {
        self.model.v_index(self.model.joint_id(name).map_err(to_py)?).map_err(to_py)
    }

    /// (nq, nv) of joint `name` in q and v: (0, 0) for a mimic joint (its coordinate is its
    /// primary's).
    fn joint_dims(&self, name: &str) -> PyResult<(usize, usize)> {
        self.model.joint_dims(self.model.joint_id(name).map_err(to_py)?).map_err(to_py)
    }

    /// The mimic joints: a list of (joint, primary, multiplier, offset), joint names, with
    /// q_joint = multiplier · q_primary + offset (chains resolved to the independent primary);
    /// empty unless loaded with mimic=True.
    #[getter]
    fn mimic_joints(&self) -> Vec<(String, String, f64, f64)> {
        let m = &self.model;
        m.mimic_joints().iter().map(|x| (m.joints[x.joint].name.clone(), m.joints[x.primary].name.clone(), x.multiplier, x.offset)).collect()
    }

    /// Number of coordinates of the tree, mimic joints included (nq without mimic joints).
    #[getter]
    fn nq_tree(&self) -> usize {
        self.model.nq_tree
    }

    /// Number of velocity coordinates of the tree, mimic joints included (nv without mimic joints).
    #[getter]
    fn nv_tree(&self) -> usize {
        self.model.nv_tree
    }

    /// The coupling matrix G (nv_tree, nv) of v_tree = G v (the identity without mimic joints).
    #[getter]
    fn coupling_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        out2(py, &self.model.coupling_matrix(), self.model.nv_tree, self.model.nv)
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
        Ok(PyModel::new(m, self.source.clone()))
    }

    /// The actuated coordinates: indices into v (ascending). Controllers in `simulate`, `rollout`
    /// and the CLI act on these only (their τ is zero elsewhere, and recorded so). Default: every
    /// coordinate but a free joint's; an MJCF file's `<actuator>`s name the joints when present.
    #[getter]
    fn actuated(&self) -> Vec<usize> {
        self.model.actuated.clone()
    }

    /// A copy of this model whose actuated coordinates are `actuated`: indices into v, or joint
    /// names (every coordinate of the joint), or a mix; an empty list actuates nothing.
    fn with_actuated(&self, actuated: &Bound<'_, PyAny>) -> PyResult<Self> {
        let m = &self.model;
        let mut coords = Vec::new();
        for item in actuated.try_iter().map_err(|_| PyValueError::new_err("argument 'actuated' must be a list of velocity indices or joint names"))? {
            let item = item?;
            if let Ok(name) = item.extract::<String>() {
                let b = m.joint_id(&name).map_err(to_py)?;
                let (iv, (_, nv)) = (m.v_index(b).map_err(to_py)?, m.joint_dims(b).map_err(to_py)?);
                coords.extend(iv..iv + nv);
            } else {
                let k: i64 = item.extract().map_err(|_| {
                    PyValueError::new_err(format!("argument 'actuated': {item} is neither a velocity index nor a joint name"))
                })?;
                if k < 0 {
                    return Err(PyValueError::new_err(format!("argument 'actuated': index {k} is negative")));
                }
                coords.push(k as usize);
            }
        }
        let mut out = m.clone();
        out.set_actuated(&coords).map_err(to_py)?;
        Ok(PyModel::new(out, self.source.clone()))
    }

    /// The collision geometry not kept for ground contact (planes, ellipsoids, height fields,
    /// meshes that cannot be read, …), one line each (file:line, link or geom, what it is, why).
    #[getter]
    fn collision_skipped(&self) -> Vec<String> {
        self.model.collision_skipped.clone()
    }

    /// The collision geometry ground contact uses, one dict per geom, in the order of the
    /// contact candidates: `name` (the URDF link or MJCF body), `body` (index), `shape`
    /// ("sphere", "capsule", "box", "cylinder" or "mesh"), `placement` (4, 4) (the shape's frame
    /// in the body frame, homogeneous; a capsule's or cylinder's axis is its z), and the sizes
    /// (m): `radius` (sphere, capsule, cylinder), `half_length` (capsule, cylinder), `half` (3,)
    /// (box), and for a mesh `vertices` (n, 3) (its convex hull's vertices in the shape's frame),
    /// `candidates` (k, 3) (those of them that are its contact candidates: all when n ≤ 64, else
    /// the support vertices of 64 directions), `candidate_error` (m: how much farther the hull
    /// reaches than the candidates do, the largest over 1,024 directions) and `source` (the mesh
    /// file).
    #[getter]
    fn collision<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        use treedyn::Shape;
        let mut out = Vec::with_capacity(self.model.collision.len());
        for g in &self.model.collision {
            let d = geom_dict(py, &g.name, g.body, &g.placement)?;
            let kind = match g.shape {
                Shape::Sphere { radius } => {
                    d.set_item("radius", radius)?;
                    "sphere"
                }
                Shape::Capsule { radius, half_length } | Shape::Cylinder { radius, half_length } => {
                    d.set_item("radius", radius)?;
                    d.set_item("half_length", half_length)?;
                    if matches!(g.shape, Shape::Capsule { .. }) { "capsule" } else { "cylinder" }
                }
                Shape::Box { half } => {
                    d.set_item("half", out1(py, &half))?;
                    "box"
                }
                Shape::Mesh { hull } => {
                    let m = &self.model.collision_meshes[hull];
                    let v: Vec<f64> = m.vertices.iter().flat_map(|p| p.0).collect();
                    d.set_item("vertices", out2(py, &v, m.vertices.len(), 3))?;
                    let c: Vec<f64> = m.candidates.iter().flat_map(|p| p.0).collect();
                    d.set_item("candidates", out2(py, &c, m.candidates.len(), 3))?;
                    d.set_item("candidate_error", m.candidate_error)?;
                    d.set_item("source", &m.source)?;
                    "mesh"
                }
            };
            d.set_item("shape", kind)?;
            out.push(d);
        }
        Ok(out)
    }

    /// The visual geometry (MJCF geoms of groups 0 to 2, planes left out; empty for URDF), one
    /// dict per geom in MuJoCo's geom order: `name`, `frame` (the MJCF body's frame name), `body`
    /// (the index of the body carrying that frame), `placement` (4, 4) (the geom in that frame,
    /// homogeneous; a capsule's or cylinder's axis is its z), `shape` ("sphere", "capsule",
    /// "cylinder", "box", "ellipsoid" or "mesh"), `rgba` (4,) (the geom's, else its material's
    /// when the geom's is the default grey) and the sizes as MuJoCo's geom_size (m): `radius`
    /// (sphere, capsule, cylinder), `half_length` (capsule, cylinder), `half` (3,) (box),
    /// `radii` (3,) (ellipsoid); a mesh: `file` (the path as found), `scale` (3,), `refpos` (3,)
    /// and `refquat` (4,) (w, x, y, z): a file vertex v is drawn at
    /// `diag(scale) R(refquat)ᵀ (v − refpos)` in the geom's frame.
    #[getter]
    fn visual<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        use treedyn::model::VisualShape;
        let mut out = Vec::with_capacity(self.model.visual.len());
        for g in &self.model.visual {
            let d = geom_dict(py, &g.name, g.body, &g.placement)?;
            d.set_item("frame", &g.frame)?;
            d.set_item("rgba", out1(py, &g.rgba))?;
            let kind = match &g.shape {
                VisualShape::Sphere { radius } => {
                    d.set_item("radius", radius)?;
                    "sphere"
                }
                VisualShape::Capsule { radius, half_length } | VisualShape::Cylinder { radius, half_length } => {
                    d.set_item("radius", radius)?;
                    d.set_item("half_length", half_length)?;
                    if matches!(g.shape, VisualShape::Capsule { .. }) { "capsule" } else { "cylinder" }
                }
                VisualShape::Box { half } => {
                    d.set_item("half", out1(py, half))?;
                    "box"
                }
                VisualShape::Ellipsoid { radii } => {
                    d.set_item("radii", out1(py, radii))?;
                    "ellipsoid"
                }
                VisualShape::Mesh { file, scale, refpos, refquat } => {
                    d.set_item("file", file.to_string_lossy().into_owned())?;
                    d.set_item("scale", out1(py, scale))?;
                    d.set_item("refpos", out1(py, refpos))?;
                    d.set_item("refquat", out1(py, refquat))?;
                    "mesh"
                }
            };
            d.set_item("shape", kind)?;
            out.push(d);
        }
        Ok(out)
    }

    /// The MJCF geoms of groups 0 to 2 not kept in `visual` (height fields, SDFs, inline meshes,
    /// primitives fitted to a mesh, …), and geoms whose material is not an asset, one line each
    /// (file:line, geom, what and why).
    #[getter]
    fn visual_skipped(&self) -> Vec<String> {
        self.model.visual_skipped.clone()
    }

    /// The ground-contact candidates: a list of (body, point (3,) in the body frame, radius), the
    /// columns of a trajectory's contact_points and contact_forces.
    #[getter]
    fn contact_candidates(&self) -> Vec<(usize, [f64; 3], f64)> {
        self.model.contact_candidates().iter().map(|c| (c.body, c.point.0, c.radius)).collect()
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

/// The entries every geom dict of `collision` and `visual` has: `name`, `body` and `placement`
/// (4, 4) (homogeneous, in the body's or frame's coordinates).
fn geom_dict<'py>(py: Python<'py>, name: &str, body: usize, placement: &treedyn::Transform) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("name", name)?;
    d.set_item("body", body)?;
    d.set_item("placement", out2(py, &crate::convert::homogeneous(placement), 4, 4))?;
    Ok(d)
}
