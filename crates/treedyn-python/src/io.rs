//! Loading models: `Model.from_urdf`, `Model.from_mjcf`, the source a model was read from, and
//! the bundled models.

use crate::model::Source;
use crate::prelude::*;
use treedyn::io::mjcf::{model_from_mjcf_file, model_from_mjcf_str, MjcfOptions};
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
    #[staticmethod]
    #[pyo3(signature = (path_or_xml, floating_base=false, gravity=None, *, strict=false, mimic=false))]
    fn from_urdf(
        py: Python<'_>,
        path_or_xml: &Bound<'_, PyAny>,
        floating_base: bool,
        gravity: Option<&Bound<'_, PyAny>>,
        strict: bool,
        mimic: bool,
    ) -> PyResult<Self> {
        let mut opts = UrdfOptions { floating_base, strict, mimic, ..Default::default() };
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
            (model_from_urdf_str(&xml, &text, &opts), xml, Some(text))
        };
        let model = model.map_err(to_py)?;
        warn_all(py, &model)?;
        Ok(PyModel::new(model, Source { xml: Some(xml), path, format: Some("urdf") }))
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
        let (model, xml, path) = if is_xml(&text) {
            (model_from_mjcf_str(&text, "<string>", &opts), text, None)
        } else {
            let xml = std::fs::read_to_string(&text).ok();
            (model_from_mjcf_file(&text, &opts), xml.unwrap_or_default(), Some(text))
        };
        let model = model.map_err(to_py)?;
        warn_all(py, &model)?;
        Ok(PyModel::new(model, Source { xml: Some(xml), path, format: Some("mjcf") }))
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
