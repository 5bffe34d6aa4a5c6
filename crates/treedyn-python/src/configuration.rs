//! Operations on the configuration manifold: neutral, random, integrate, difference, normalize, and
//! the tree's configuration of a model with mimic joints.

use crate::prelude::*;

pub(crate) fn seed_from_clock() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let t = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0);
    t ^ COUNTER.fetch_add(0x9E37_79B9_7F4A_7C15, Ordering::Relaxed)
}

#[pymethods]
impl PyModel {
    /// The tree's configuration (nq_tree,) of q (nq,): every joint's coordinate, the mimic
    /// joints' multiplier · q_primary + offset included (q itself without mimic joints); batched
    /// over a leading axis.
    #[pyo3(signature = (q, out=None))]
    fn tree_configuration<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, out: Option<&Bound<'py, PyAny>>) -> PyResult<Arr<'py>> {
        let q = input(q, "q", self.model.nq, true)?;
        run(py, &self.model, &self.work, [&q], ["q"], out, &[self.model.nq_tree], |m, _d, [q], o| {
            m.check_q(q)?;
            match m.coupling.as_deref() {
                Some(c) => c.tree_configuration(q, o),
                None => o.copy_from_slice(q),
            }
            Ok(())
        })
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
}
