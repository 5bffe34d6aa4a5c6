//! Centroidal dynamics: the CoM Jacobian, the centroidal momentum matrix A_G, h_G, dA_G/dt, the
//! locked inertia and the derivatives of h_G, on one state or a batch.

use crate::prelude::*;

#[pymethods]
impl PyModel {
    /// Jacobian (3, nv) of the centre of mass of the moving bodies (the links welded to the world
    /// of a fixed base left out, as Pinocchio's; `center_of_mass` counts them) in the world frame,
    /// ∂/∂q along `integrate(q, δ)`; batched over a leading axis.
    #[pyo3(signature = (q, out=None))]
    fn com_jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[3, self.model.nv], |m, d, [q], o| {
            o.copy_from_slice(treedyn::com_jacobian(m, d, q)?);
            Ok(())
        })
    }

    /// Centroidal momentum matrix A_G (6, nv): rows [angular; linear] about the CoM of the moving
    /// bodies in world-aligned axes, h_G = A_G v; batched over a leading axis.
    #[pyo3(signature = (q, out=None))]
    fn centroidal_momentum_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[6, self.model.nv], |m, d, [q], o| {
            o.copy_from_slice(treedyn::centroidal_momentum_matrix(m, d, q)?);
            Ok(())
        })
    }

    /// Centroidal momentum h_G (6,) [angular; linear] about the CoM, world-aligned axes (the
    /// linear part is m ċ); batched: (N, 6).
    #[pyo3(signature = (q, v, out=None))]
    fn centroidal_momentum<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (q, v) = (input(q, "q", self.model.nq, true)?, input(v, "v", self.model.nv, true)?);
        run(py, &self.model, &self.work, [&q, &v], ["q", "v"], out, &[6], |m, d, [q, v], o| {
            o.copy_from_slice(&treedyn::centroidal_momentum(m, d, q, v)?.to_array());
            Ok(())
        })
    }

    /// dA_G/dt (6, nv) at (q, v), so that dh_G/dt = A_G a + dA_G/dt v; batched.
    #[pyo3(signature = (q, v, out=None))]
    fn centroidal_momentum_matrix_derivative<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let (q, v) = (input(q, "q", self.model.nq, true)?, input(v, "v", self.model.nv, true)?);
        run(py, &self.model, &self.work, [&q, &v], ["q", "v"], out, &[6, self.model.nv], |m, d, [q, v], o| {
            o.copy_from_slice(treedyn::centroidal_momentum_matrix_derivative(m, d, q, v)?);
            Ok(())
        })
    }

    /// Locked (composite) inertia (6, 6) of the robot frozen at q, at its CoM in world-aligned
    /// axes: [[I_G, 0], [0, m 1]] (rotational inertia about the CoM, mass); batched.
    #[pyo3(signature = (q, out=None))]
    fn locked_inertia<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[6, 6], |m, d, [q], o| {
            let ig = treedyn::locked_inertia(m, d, q)?.matrix();
            for (r, row) in ig.0.iter().enumerate() {
                o[6 * r..6 * r + 6].copy_from_slice(row);
            }
            Ok(())
        })
    }

    /// Derivatives of the centroidal momentum h_G = A_G(q) v: `(dh_dq, dh_dv)`, each (6, nv)
    /// (batched: (N, 6, nv)), ∂/∂q along `integrate(q, δ)`, `dh_dv = A_G`.
    #[pyo3(signature = (q, v))]
    fn centroidal_momentum_derivatives<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, v: &Bound<'py, PyAny>) -> PyResult<(Arr<'py>, Arr<'py>)> {
        let (q, v) = (input(q, "q", self.model.nq, true)?, input(v, "v", self.model.nv, true)?);
        let nv = self.model.nv;
        let arr = run(py, &self.model, &self.work, [&q, &v], ["q", "v"], None, &[6, 2 * nv], |m, d, [q, v], o| {
            let (dq, dv) = treedyn::centroidal_momentum_derivatives(m, d, q, v)?;
            side_by_side(o, dq, nv, dv, nv);
            Ok(())
        })?;
        Ok((last_axis(&arr, 0, nv)?, last_axis(&arr, nv, 2 * nv)?))
    }
}
