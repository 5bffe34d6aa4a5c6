//! Loading models: `Model.from_urdf`, the source it was read from, and the bundled models.

use crate::prelude::*;
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};

#[pymethods]
impl PyModel {
    /// Loads a URDF from a file path or an XML string. What other tools read is read too, with
    /// a warning saying what was fixed up (an inertia that breaks the triangle inequality but is
    /// positive definite, an XML declaration after blank lines, NUL bytes at the end); `strict`
    /// refuses the inertia.
    #[staticmethod]
    #[pyo3(signature = (path_or_xml, floating_base=false, gravity=None, *, strict=false))]
    fn from_urdf(
        py: Python<'_>,
        path_or_xml: &Bound<'_, PyAny>,
        floating_base: bool,
        gravity: Option<&Bound<'_, PyAny>>,
        strict: bool,
    ) -> PyResult<Self> {
        let mut opts = UrdfOptions { floating_base, strict, ..Default::default() };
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
}

/// `{name: URDF text}` of the models bundled with treedyn.
#[pyfunction]
pub(crate) fn bundled_models() -> std::collections::BTreeMap<&'static str, &'static str> {
    treedyn::io::bundled::BUNDLED_MODELS.iter().copied().collect()
}
