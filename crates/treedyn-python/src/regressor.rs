//! The regressors of the joint torques and energies in the inertial parameters, and the
//! parameters themselves (get, and a copy of the model with others).

use crate::prelude::*;

const P: usize = treedyn::PARAMETERS_PER_BODY;

#[pymethods]
impl PyModel {
    /// The joint-torque regressor Y (nv, 10·(n_bodies − 1)) at (q, v, a): a block of ten columns
    /// per moving body in body order, so that Y @ inertial_parameters() = rnea(q, v, a) −
    /// armature·a (no external wrenches). Batched: q (N, nq), v and a (N, nv) (or 1-D, broadcast)
    /// give (N, nv, 10·(n_bodies − 1)).
    #[pyo3(signature = (q, v, a, out=None))]
    fn torque_regressor<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, a: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (nq, nv) = (self.model.nq, self.model.nv);
        let (q, v, a) = (input(q, "q", nq, true)?, input(v, "v", nv, true)?, input(a, "a", nv, true)?);
        let cols = P * (self.model.n_bodies() - 1);
        run(py, &self.model, &self.work, [&q, &v, &a], ["q", "v", "a"], out, &[nv, cols], |m, d, [q, v, a], o| {
            o.copy_from_slice(treedyn::torque_regressor(m, d, q, v, a)?);
            Ok(())
        })
    }

    /// The kinetic-energy regressor (10·(n_bodies − 1),) at (q, v): row @ inertial_parameters() =
    /// kinetic_energy(q, v) − ½ Σ armature·v²; batched (N, 10·(n_bodies − 1)).
    #[pyo3(signature = (q, v, out=None))]
    fn kinetic_energy_regressor<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (q, v) = (input(q, "q", self.model.nq, true)?, input(v, "v", self.model.nv, true)?);
        run(py, &self.model, &self.work, [&q, &v], ["q", "v"], out, &[P * (self.model.n_bodies() - 1)], |m, d, [q, v], o| {
            o.copy_from_slice(treedyn::kinetic_energy_regressor(m, d, q, v)?);
            Ok(())
        })
    }

    /// The potential-energy regressor (10·(n_bodies − 1),) at q: row @ inertial_parameters() =
    /// potential_energy(q) minus that of the root body's own mass (links welded to the world);
    /// batched (N, 10·(n_bodies − 1)).
    #[pyo3(signature = (q, out=None))]
    fn potential_energy_regressor<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[P * (self.model.n_bodies() - 1)], |m, d, [q], o| {
            o.copy_from_slice(treedyn::potential_energy_regressor(m, d, q)?);
            Ok(())
        })
    }

    /// The inertial parameters π (10·(n_bodies − 1),): per moving body in body order,
    /// [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz] in the body frame, the
    /// rotational inertia about the body frame's origin (merged fixed links included).
    fn inertial_parameters<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        out1(py, &self.model.inertial_parameters())
    }

    /// A copy of this model whose moving bodies have the inertial parameters `pi`
    /// (10·(n_bodies − 1),), in the layout of `inertial_parameters()`; finite values, not checked
    /// for physical consistency (see treedyn.identification.physical_consistency). The copy keeps
    /// this model's source text (its `<inertial>` elements are the loaded ones).
    fn with_inertial_parameters(&self, pi: &Bound<'_, PyAny>) -> PyResult<Self> {
        let pi = in1(pi, "pi", P * (self.model.n_bodies() - 1))?;
        let mut m = self.model.clone();
        m.set_inertial_parameters(pi.values()).map_err(to_py)?;
        Ok(PyModel::new(m, self.source.clone()))
    }
}
