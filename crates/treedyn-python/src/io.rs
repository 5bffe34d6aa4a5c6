//! Loading models: `Model.from_urdf`, `Model.from_mjcf`, the source a model was read from, and
//! the bundled models.

use crate::model::Source;
use crate::prelude::*;
use std::path::{Path, PathBuf};
use treedyn::io::mjcf::{model_from_mjcf_file, model_from_mjcf_in_dir, MjcfOptions};
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};

/// The text of a `str` or `os.PathLike` argument.
fn text_of(py: Python<'_>, path_or_xml: &Bound<'_, PyAny>) -> PyResult<String> {
    if path_or_xml.is_instance_of::<PyString>() {
        path_or_xml.extract()
    } else {
        // os.PathLike
        let os = py.import("os")?;
        os.call_method1("fspath", (path_or_xml,))?.extract()
    }
}

/// Whether a `str` argument is XML text (a byte-order mark before it included), not a path.
fn is_xml(text: &str) -> bool {
    text.trim_start_matches('\u{feff}').trim_start().starts_with('<')
}

/// Raises each of the model's warnings as a Python `UserWarning`.
fn warn_all(py: Python<'_>, model: &Model) -> PyResult<()> {
    for w in &model.warnings {
        PyErr::warn(py, &py.get_type::<PyUserWarning>(), &std::ffi::CString::new(w.as_str()).unwrap_or_default(), 1)?;
    }
    Ok(())
}

#[pymethods]
impl PyModel {
    /// Loads a URDF from a file path or an XML string. What other tools read is read too, with
    /// a warning saying what was fixed up (an inertia that breaks the triangle inequality but is
    /// positive definite, an XML declaration after blank lines, NUL bytes at the end); `strict`
    /// refuses the inertia. `mimic=True` couples every joint with a `<mimic>` to the joint it
    /// names (q = multiplier · q_joint + offset; its coordinate leaves q and v, see
    /// `mimic_joints`); by default a mimic joint is loaded independent, with a warning.
    /// `<collision>` meshes (their convex hulls are the contact candidates, see `collision`) are
    /// found as the HTML replay finds visual meshes: `package://PKG/…` in the folders of
    /// `package_dirs` (a list of folders holding package folders), then in the folders above the
    /// URDF file, then in `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`; a relative name relative to
    /// the URDF file's folder (the working directory for XML text). A mesh that cannot be found or
    /// read is named in `collision_skipped`.
    #[staticmethod]
    #[pyo3(signature = (path_or_xml, floating_base=false, gravity=None, *, strict=false, mimic=false, package_dirs=None))]
    fn from_urdf(
        py: Python<'_>,
        path_or_xml: &Bound<'_, PyAny>,
        floating_base: bool,
        gravity: Option<&Bound<'_, PyAny>>,
        strict: bool,
        mimic: bool,
        package_dirs: Option<Vec<PathBuf>>,
    ) -> PyResult<Self> {
        let package_dirs = package_dirs.unwrap_or_default();
        let mut opts = UrdfOptions { floating_base, strict, mimic, package_dirs: package_dirs.clone(), ..Default::default() };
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
        let text = text_of(py, path_or_xml)?;
        // XML text, else a path
        let (model, xml, path) = if is_xml(&text) {
            (model_from_urdf_str(&text, "<string>", &opts), text, None)
        } else {
            let xml = treedyn::urdf::read_urdf_file(&text).map_err(to_py)?;
            opts.base_dir = Some(absolute(Path::new(&text).parent().unwrap_or(Path::new("."))));
            (model_from_urdf_str(&xml, &text, &opts), xml, Some(text))
        };
        let model = model.map_err(to_py)?;
        warn_all(py, &model)?;
        let name = path.clone().unwrap_or_else(|| "<string>".into());
        let source = Source { xml: Some(xml), path, format: Some("urdf"), name, dir: opts.base_dir, package_dirs, floating_base, strict, mimic, ..Default::default() };
        Ok(PyModel::new(model, source))
    }

    /// Loads an MJCF (MuJoCo XML) from a file path or an XML string (whose `<include>` files are
    /// found relative to the working directory). q is MuJoCo's qpos; v is its qvel but for free
    /// joints, whose v is the body twist [ω; v] in the body frame (`treedyn.interop.mujoco`
    /// converts). Warnings (what is not loaded) are raised as `UserWarning`; with `strict=True`
    /// each is a `ModelError` instead. `mimic=True` reads every active equality `joint`
    /// constraint with `joint2` and a linear `polycoef` as a mimic coupling (held exactly; a
    /// non-linear polycoef is a `ModelError`); by default such joints are loaded independent, with
    /// a warning.
    #[staticmethod]
    #[pyo3(signature = (path_or_xml, *, strict=false, mimic=false))]
    fn from_mjcf(py: Python<'_>, path_or_xml: &Bound<'_, PyAny>, strict: bool, mimic: bool) -> PyResult<Self> {
        let opts = MjcfOptions { strict, mimic };
        let text = text_of(py, path_or_xml)?;
        // XML text (includes and meshes relative to the working directory), else a path (relative
        // to its folder); a file that cannot be read as UTF-8 text gets the reader's own error
        let (xml, name, path, dir) = if is_xml(&text) {
            (text, "<string>".to_string(), None, PathBuf::from("."))
        } else {
            let Some(xml) = std::fs::read(&text).ok().and_then(|b| String::from_utf8(b).ok()) else {
                return Err(to_py(model_from_mjcf_file(&text, &opts).err().unwrap_or_else(|| Error::Io { path: text.clone(), message: "cannot be read".into() })));
            };
            let dir = Path::new(&text).parent().map(Path::to_path_buf).unwrap_or_default();
            (xml, text.clone(), Some(text), dir)
        };
        let (model, files) = model_from_mjcf_in_dir(&xml, &name, &dir, &opts).map_err(to_py)?;
        warn_all(py, &model)?;
        let dir = Some(absolute(&dir));
        // the files' bytes now, for pickling (the model then travels whatever happens to them)
        let mut carried = Vec::with_capacity(files.len());
        for f in &files {
            let bytes = std::fs::read(f).map_err(|e| to_py(Error::Io { path: f.display().to_string(), message: e.to_string() }))?;
            carried.push((absolute(f), std::sync::Arc::new(bytes)));
        }
        let files = carried;
        Ok(PyModel::new(model, Source { xml: Some(xml), path, format: Some("mjcf"), name, dir, files, floating_base: false, strict, mimic, ..Default::default() }))
    }

    /// The text the model was read from (URDF or MJCF; None for a model not read from a file).
    #[getter]
    fn source_xml(&self) -> Option<&str> {
        self.source.xml.as_deref()
    }

    /// The file the model was read from (None when read from a string).
    #[getter]
    fn source_path(&self) -> Option<&str> {
        self.source.path.as_deref()
    }

    /// The format of the source: `urdf` or `mjcf`.
    #[getter]
    fn source_format(&self) -> Option<&str> {
        self.source.format
    }

    /// The URDF text the model was read from (None for a model read from MJCF).
    #[getter]
    fn urdf_xml(&self) -> Option<&str> {
        self.source.xml.as_deref().filter(|_| self.source.format == Some("urdf"))
    }

    /// The URDF file the model was read from (None when read from a string or from MJCF).
    #[getter]
    fn urdf_path(&self) -> Option<&str> {
        self.source.path.as_deref().filter(|_| self.source.format == Some("urdf"))
    }
}

/// `{name: text}` of the models bundled with treedyn (URDF, or MJCF for the `.xml` ones).
#[pyfunction]
pub(crate) fn bundled_models() -> std::collections::BTreeMap<&'static str, &'static str> {
    treedyn::io::bundled::BUNDLED_MODELS.iter().copied().collect()
}

/// `(mass, com (3,), rotation (3, 3), principal (3,))` of [`mesh_inertia`].
type MeshInertiaResult<'py> = (f64, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// Mass properties of a mesh file (STL, OBJ, MSH) as MuJoCo computes them for a mesh geom:
/// returns `(mass, com (3,), rotation (3, 3), principal (3,))`: the mass (kg) for `density`
/// (kg/m³, kg/m² for `inertia="shell"`), the centre of mass (m) in the scaled mesh's
/// coordinates, the principal axes as the columns of `rotation` (MuJoCo's `body_iquat` for a body
/// holding only this geom at the identity pose), and the principal moments (kg·m², about the
/// centre of mass, decreasing: MuJoCo's `body_inertia`). `scale` (3,) multiplies the vertices
/// (read as float32) and `inertia` is MuJoCo's mesh inertia mode: "legacy" (its default),
/// "exact", "convex" or "shell".
#[pyfunction]
#[pyo3(signature = (path, scale=None, density=1000.0, inertia="legacy"))]
#[allow(clippy::type_complexity)]
pub(crate) fn mesh_inertia<'py>(
    py: Python<'py>,
    path: &Bound<'py, PyAny>,
    scale: Option<&Bound<'py, PyAny>>,
    density: f64,
    inertia: &str,
) -> PyResult<MeshInertiaResult<'py>> {
    let os = py.import("os")?;
    let path: String = os.call_method1("fspath", (path,))?.extract()?;
    let mut s = [1.0; 3];
    if let Some(scale) = scale.filter(|x| !x.is_none()) {
        let v = in1_any(scale, "scale")?;
        if v.len() != 3 {
            return Err(PyValueError::new_err(format!("argument 'scale' has shape ({},), expected (3,)", v.len())));
        }
        s.copy_from_slice(&v);
    }
    let mode: treedyn::io::mesh::InertiaMode = inertia.parse().map_err(to_py)?;
    let (mass, com, rot, principal) =
        treedyn::io::mesh::mesh_inertia(std::path::Path::new(&path), s, density, mode).map_err(to_py)?;
    let r: Vec<f64> = rot.0.iter().flatten().copied().collect();
    Ok((mass, out1(py, &com.0), out2(py, &r, 3, 3), out1(py, &principal.0)))
}

/// `path` made absolute against the working directory (as it is; `..` kept), `.` for an empty one.
fn absolute(path: &Path) -> PathBuf {
    let p = if path.as_os_str().is_empty() { Path::new(".") } else { path };
    std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf())
}

/// The numbers a rebuilt model is checked against: every body's mass, centre of mass and
/// rotational inertia, then gravity and the armature.
fn fingerprint(m: &Model) -> Vec<f64> {
    let mut out: Vec<f64> = m.inertias.iter().flat_map(|i| std::iter::once(i.mass).chain(i.h.0).chain(i.i_o.0.concat())).collect();
    out.extend(m.gravity.0);
    out.extend(&m.armature);
    out
}

/// `path` moved under `root`: `root` joined with `path` without its root (`/a/b` → `root/a/b`).
fn under(root: &Path, path: &Path) -> PathBuf {
    use std::path::Component;
    root.join(path.components().filter(|c| !matches!(c, Component::Prefix(_) | Component::RootDir)).collect::<PathBuf>())
}

/// Reads the MJCF `xml` again with its includes and meshes relative to `dir`: from the files
/// themselves when each is still there with the pickled bytes, else from the pickled bytes written
/// at the same places under a fresh temporary folder (removed after reading).
fn rebuild_mjcf(xml: &str, name: &str, dir: &Path, files: &[(PathBuf, Vec<u8>)], opts: &MjcfOptions) -> treedyn::Result<Model> {
    if files.iter().all(|(p, bytes)| std::fs::read(p).is_ok_and(|b| b == *bytes)) {
        return Ok(model_from_mjcf_in_dir(xml, name, dir, opts)?.0);
    }
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let root = std::env::temp_dir().join(format!("treedyn-unpickle-{}-{k}", std::process::id()));
    let io = |p: &Path, e: std::io::Error| Error::Io { path: p.display().to_string(), message: e.to_string() };
    let result = (|| {
        for (p, bytes) in files {
            let target = under(&root, p);
            if let Some(parent) = target.parent() {
                std::fs::create_dir_all(parent).map_err(|e| io(parent, e))?;
            }
            std::fs::write(&target, bytes).map_err(|e| io(&target, e))?;
        }
        let d = under(&root, dir);
        std::fs::create_dir_all(&d).map_err(|e| io(&d, e))?;
        let mut m = model_from_mjcf_in_dir(xml, name, &d, opts)?.0;
        // the drawn meshes (named, not read) keep the paths they had, not the temporary folder's
        for v in &mut m.visual {
            if let treedyn::model::VisualShape::Mesh { file, .. } = &mut v.shape {
                if let Ok(rest) = file.strip_prefix(&root) {
                    *file = Path::new(std::path::MAIN_SEPARATOR_STR).join(rest);
                }
            }
        }
        Ok(m)
    })();
    let _ = std::fs::remove_dir_all(&root);
    result
}

/// Pickling: a model travels as its source text, its load options, the files an MJCF read (their
/// bytes), its gravity and armature (which `with_gravity` and `with_armature` may have changed)
/// and its warnings; it is read again on the other side and checked against the pickled masses,
/// centres of mass, inertias, gravity and armature.
#[pymethods]
impl PyModel {
    /// `(treedyn.models._model_from_state, (state,))`: the model's source text (URDF or MJCF), load
    /// options, the files an MJCF read (includes, meshes: their paths and their bytes as they were
    /// when it was loaded), gravity (3,), armature (nv,) and warnings, from which
    /// `Model._from_state` reads it again, identical.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, PyDict>,))> {
        let s = &self.source;
        let (Some(xml), Some(format)) = (&s.xml, s.format) else {
            return Err(PyValueError::new_err("this model cannot be pickled: it was not read from a URDF or MJCF text, and only those can be read again"));
        };
        let d = PyDict::new(py);
        d.set_item("version", 1)?;
        d.set_item("format", format)?;
        d.set_item("xml", xml)?;
        d.set_item("name", &s.name)?;
        d.set_item("path", &s.path)?;
        d.set_item("dir", s.dir.as_ref().map(|p| p.to_string_lossy().into_owned()))?;
        let files: Vec<_> = s.files.iter().map(|(p, b)| (p.to_string_lossy().into_owned(), pyo3::types::PyBytes::new(py, b))).collect();
        d.set_item("files", files)?;
        d.set_item("floating_base", s.floating_base)?;
        d.set_item("package_dirs", s.package_dirs.iter().map(|p| p.to_string_lossy().into_owned()).collect::<Vec<_>>())?;
        d.set_item("strict", s.strict)?;
        d.set_item("mimic", s.mimic)?;
        d.set_item("gravity", self.model.gravity.0.to_vec())?;
        d.set_item("armature", self.model.armature.clone())?;
        d.set_item("warnings", self.model.warnings.clone())?;
        d.set_item("fingerprint", fingerprint(&self.model))?;
        let f = py.import("treedyn.models")?.getattr("_model_from_state")?;
        Ok((f, (d,)))
    }

    /// A copy of the model (the same model, its own workspace).
    fn __copy__(&self) -> Self {
        PyModel::new(self.model.clone(), self.source.clone())
    }

    /// A copy of the model (the same model, its own workspace); `memo` is not needed.
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.__copy__()
    }

    /// The model `state` (the dict of `__reduce__`) describes, read again from its source; a
    /// `ValueError` when it cannot be read or does not come out identical.
    #[staticmethod]
    fn _from_state(state: &Bound<'_, PyDict>) -> PyResult<Self> {
        let get = |k: &str| -> PyResult<Bound<'_, PyAny>> {
            state.get_item(k)?.ok_or_else(|| PyValueError::new_err(format!("not a pickled treedyn model: the state has no '{k}'")))
        };
        let version: i64 = get("version")?.extract()?;
        if version != 1 {
            return Err(PyValueError::new_err(format!("pickled treedyn model of state version {version}; this treedyn reads version 1")));
        }
        let format: String = get("format")?.extract()?;
        let xml: String = get("xml")?.extract()?;
        let name: String = get("name")?.extract()?;
        let path: Option<String> = get("path")?.extract()?;
        let dir: Option<String> = get("dir")?.extract()?;
        let files: Vec<(String, Vec<u8>)> = get("files")?.extract()?;
        let (floating_base, strict, mimic): (bool, bool, bool) = (get("floating_base")?.extract()?, get("strict")?.extract()?, get("mimic")?.extract()?);
        let gravity: [f64; 3] = get("gravity")?.extract()?;
        let armature: Vec<f64> = get("armature")?.extract()?;
        let warnings: Vec<String> = get("warnings")?.extract()?;
        let expected: Vec<f64> = get("fingerprint")?.extract()?;
        // (absent from the pickles of treedyn versions before URDF collision meshes)
        let package_dirs: Vec<PathBuf> = match state.get_item("package_dirs")? {
            Some(p) => p.extract()?,
            None => Vec::new(),
        };
        let failed = |e: Error| PyValueError::new_err(format!("cannot read the pickled model '{name}' again: {e}"));
        let files: Vec<(PathBuf, Vec<u8>)> = files.into_iter().map(|(p, b)| (PathBuf::from(p), b)).collect();
        let (mut model, format, dir) = match format.as_str() {
            "urdf" => {
                // collision meshes found again where they were found (the same folder)
                let base_dir = dir.map(PathBuf::from);
                let opts = UrdfOptions { floating_base, strict, mimic, base_dir: base_dir.clone(), package_dirs: package_dirs.clone(), ..Default::default() };
                (model_from_urdf_str(&xml, &name, &opts).map_err(failed)?, "urdf", base_dir)
            }
            "mjcf" => {
                let d = PathBuf::from(dir.unwrap_or_else(|| ".".into()));
                (rebuild_mjcf(&xml, &name, &d, &files, &MjcfOptions { strict, mimic }).map_err(failed)?, "mjcf", Some(d))
            }
            other => return Err(PyValueError::new_err(format!("pickled treedyn model of unknown format '{other}' (expected urdf or mjcf)"))),
        };
        model.set_gravity(Vec3::new(gravity[0], gravity[1], gravity[2]));
        model.set_armature(&armature).map_err(failed)?;
        model.warnings = warnings;
        let got = fingerprint(&model);
        if got.len() != expected.len() || got.iter().zip(&expected).any(|(a, b)| a.to_bits() != b.to_bits()) {
            return Err(PyValueError::new_err(format!(
                "the pickled model '{name}' reads again as another model (its masses, centres of mass or inertias differ): its source or files changed between pickling and loading"
            )));
        }
        let files = files.into_iter().map(|(p, b)| (p, std::sync::Arc::new(b))).collect();
        Ok(PyModel::new(model, Source { xml: Some(xml), path, format: Some(format), name, dir, files, floating_base, package_dirs, strict, mimic }))
    }
}
