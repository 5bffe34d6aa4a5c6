//! Spatial algebra exposed to Python: the SE(3) logarithm.

use crate::prelude::*;

/// The SE(3) logarithm `[ω; v]` (6,) of a placement (4, 4): the twist whose exponential (in the
/// moving frame) gives it.
#[pyfunction]
pub(crate) fn log6<'py>(py: Python<'py>, placement: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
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
