//! The algorithms on one state or a batch: kinematics, Jacobians, RNEA, CRBA, Coriolis, ABA and
//! the LTDL solve, M⁻¹, energies and momentum.

use crate::prelude::*;

#[pymethods]
impl PyModel {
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
        let kernel = |m: &Model, ws: &mut treedyn::simd::lanes::AbaLaneData, [q, v, a]: [[&[f64]; treedyn::simd::lanes::LANES]; 3], o: [&mut [f64]; treedyn::simd::lanes::LANES]| {
            treedyn::simd::lanes::rnea_lanes(m, ws.rnea_data(), q, v, a, o)
        };
        let lane: Option<&batch::LaneKernel<'_, 3>> = if fe.is_none() && treedyn::simd::lanes::supports(&self.model) { Some(&kernel) } else { None };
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
        let kernel = |m: &Model, ws: &mut treedyn::simd::lanes::AbaLaneData, [q, v]: [[&[f64]; treedyn::simd::lanes::LANES]; 2], o: [&mut [f64]; treedyn::simd::lanes::LANES]| {
            treedyn::simd::lanes::rnea_lanes(m, ws.rnea_data(), q, v, [zeros.as_slice(); treedyn::simd::lanes::LANES], o)
        };
        let lane: Option<&batch::LaneKernel<'_, 2>> = if fe.is_none() && treedyn::simd::lanes::supports(&self.model) { Some(&kernel) } else { None };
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
        let kernel = |m: &Model, ws: &mut treedyn::simd::lanes::AbaLaneData, [q]: [[&[f64]; treedyn::simd::lanes::LANES]; 1], o: [&mut [f64]; treedyn::simd::lanes::LANES]| {
            let z = [zeros.as_slice(); treedyn::simd::lanes::LANES];
            treedyn::simd::lanes::rnea_lanes(m, ws.rnea_data(), q, z, z, o)
        };
        let lane: Option<&batch::LaneKernel<'_, 1>> = if treedyn::simd::lanes::supports(&self.model) { Some(&kernel) } else { None };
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
        let kernel = |m: &Model, w: &mut treedyn::simd::lanes::AbaLaneData, [q, v, t]: [[&[f64]; treedyn::simd::lanes::LANES]; 3], o: [&mut [f64]; treedyn::simd::lanes::LANES]| {
            treedyn::simd::lanes::aba_lanes(m, w, q, v, t, o)
        };
        let lane: Option<&batch::LaneKernel<'_, 3>> =
            if by_aba && fe.is_none() && treedyn::simd::lanes::supports_aba(&self.model) { Some(&kernel) } else { None };
        batch::run_with_lanes(py, &self.model, &self.work, [&q, &v, &tau], ["q", "v", "tau"], out, &[nv], |m, d, [q, v, t], o| {
            o.copy_from_slice(if by_aba {
                treedyn::aba(m, d, q, v, t, fe.as_deref())?
            } else {
                treedyn::forward_dynamics_crba(m, d, q, v, t, fe.as_deref())?
            });
            Ok(())
        }, lane)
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

    /// Centre of mass (3,) in the world frame; batched. Every link counts, those welded to the
    /// world of a fixed base included (the centroidal functions, `com_jacobian`, ... and
    /// Pinocchio's `centerOfMass` take the moving bodies only).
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
}
