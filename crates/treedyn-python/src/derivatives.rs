//! Analytical derivatives: RNEA, ABA, gravity, frame velocities, and the linearised step.

use crate::prelude::*;

/// `rnea_derivatives_into` / `aba_derivatives_into`: three nv × nv matrices from (q, v, a or τ,
/// f_ext), written into the three slices.
pub(crate) type Derivatives = fn(&Model, &mut Data, &[f64], &[f64], &[f64], Option<&[Force]>, &mut [f64], &mut [f64], &mut [f64]) -> treedyn::Result<()>;

#[pymethods]
impl PyModel {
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
}
