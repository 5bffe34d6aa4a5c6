//! Linearisation of one integrator step: `x⁺ = Φ(x, τ)` with `x = (q, v)`, the exact derivatives
//! `A = ∂x⁺/∂x` and `B = ∂x⁺/∂τ` of the step [`crate::simulation::simulate::step`] takes (the one
//! [`crate::simulate()`] takes under a constant τ), for `Euler`, `SemiImplicitEuler` and `Rk4`.
//!
//! **Tangent space.** `δx = (δq, δv) ∈ ℝ^nv × ℝ^nv` with `q' = q ⊕ δq = integrate(q, δq, 1)`, on the
//! input and on the output side: `Φ(q ⊕ δq, v + δv, τ + δτ) ≈ (q⁺ ⊕ δq⁺, v⁺ + δv⁺)` with
//! `(δq⁺; δv⁺) = A (δq; δv) + B δτ`.
//!
//! **Chain rule.** With `F(q, v) = q̈ = ABA(q, v, τ − d v − μ sign v − k (q − q_ref))` and its
//! derivatives `F_q = ∂q̈/∂q − M⁻¹ diag(k)`, `F_v = ∂q̈/∂v − M⁻¹ diag(d)` (damping and springs only
//! when the step applies joint dynamics;
//! the Coulomb term is piecewise constant and adds nothing off v = 0), `F_τ = M⁻¹`
//! ([`crate::aba_derivatives()`]), and the Jacobians of `q ⊕ u`, `∂/∂q = Ad(exp(−u))` and
//! `∂/∂u = Jr(u)` ([`crate::JointModel::integrate_jacobians`]):
//! - Euler: `q⁺ = q ⊕ h v`, `v⁺ = v + h F(q, v)`;
//! - semi-implicit Euler: `v⁺ = v + h F(q, v)`, `q⁺ = q ⊕ h v⁺`;
//! - RK4 (Munthe-Kaas): stages `ξ_s = c_s h kξ_{s−1}`, `v_s = v + c_s h kv_{s−1}`, `q_s = q ⊕ ξ_s`,
//!   `kv_s = F(q_s, v_s)`, `kξ_s = dexp⁻¹(ξ_s) v_s` (the simulator's third-order series, whose
//!   Jacobians are [`crate::JointModel::dexp_inv_jacobians`]), then `ξ = h/6 Σ w_s kξ_s`,
//!   `v⁺ = v + h/6 Σ w_s kv_s`, `q⁺ = q ⊕ ξ`; the tangent of `q_s` is `Ad(exp(−ξ_s)) δq + Jr(ξ_s) δξ_s`.
//!
//! Each stage quantity carries its derivative with respect to `(δq, δv, δτ)` as an nv × 3nv matrix;
//! per stage the cost is one [`crate::aba_derivatives()`] and two nv × nv by nv × 3nv products.

use crate::derivatives::aba_derivatives::aba_derivatives;
use crate::model::configuration::integrate;
use crate::model::data::Data;
use crate::error::{finite_result, Result};
use crate::model::Model;
use crate::simulation::simulate::{check_step, dexp_inv, total_joint_forces, Integrator, StepOptions, Work, RK4_C};

/// Scratch of [`crate::simulation::simulate::step`] and [`linearize_step`], allocated by the first call.
#[derive(Clone, Debug)]
pub(crate) struct StepWork {
    /// The integrator's vectors.
    pub(crate) work: Work,
    /// τ plus the joint forces (nv).
    pub(crate) tau_total: Vec<f64>,
    /// q̈ at the step's start (nv).
    pub(crate) a0: Vec<f64>,
    /// Stage values kξ_s, kv_s (4 × nv each).
    kxi: [Vec<f64>; 4],
    kv: [Vec<f64>; 4],
    /// Stage ξ_s, v_s (nv), q_s (nq).
    xi: Vec<f64>,
    vs: Vec<f64>,
    qs: Vec<f64>,
    /// Derivatives (nv × 3nv, row-major; columns δq, δv, δτ) of kξ_s and kv_s.
    d_kxi: [Vec<f64>; 4],
    d_kv: [Vec<f64>; 4],
    /// Derivatives of ξ_s, v_s and (tangent of) q_s.
    d_xi: Vec<f64>,
    d_vs: Vec<f64>,
    d_qs: Vec<f64>,
    /// Per-body 6 × 6 Jacobian blocks (integrate: ∂/∂q, ∂/∂u; dexp⁻¹: ∂/∂ξ, ∂/∂u).
    blk_a: Vec<[[f64; 6]; 6]>,
    blk_b: Vec<[[f64; 6]; 6]>,
}

impl StepWork {
    pub(crate) fn new(model: &Model) -> StepWork {
        let (nq, nv, nb) = (model.nq, model.nv, model.n_bodies());
        let mat = || vec![0.0; 3 * nv * nv];
        StepWork {
            work: Work::new(nq, nv),
            tau_total: vec![0.0; nv],
            a0: vec![0.0; nv],
            kxi: std::array::from_fn(|_| vec![0.0; nv]),
            kv: std::array::from_fn(|_| vec![0.0; nv]),
            xi: vec![0.0; nv],
            vs: vec![0.0; nv],
            qs: vec![0.0; nq],
            d_kxi: std::array::from_fn(|_| mat()),
            d_kv: std::array::from_fn(|_| mat()),
            d_xi: mat(),
            d_vs: mat(),
            d_qs: mat(),
            blk_a: vec![[[0.0; 6]; 6]; nb],
            blk_b: vec![[[0.0; 6]; 6]; nb],
        }
    }
}

/// The linearisation of one fixed-step integrator step (`Euler`, `SemiImplicitEuler`, `Rk4`) of
/// length `dt` from (q (nq), v (nv)) under constant joint forces τ (nv), with the joint dynamics and
/// external wrenches of `opts`, exactly as [`crate::simulation::simulate::step`] performs it: returns
/// `(A, B)` with A (2nv × 2nv) and B (2nv × nv) row-major, written into `data.step_a` and
/// `data.step_b`. Rows and columns are ordered `(δq, δv)`, δq the tangent coordinates of
/// `integrate(·, δq, 1)` at the input q (columns) and at the output q⁺ (rows). `Dopri5` is refused.
/// Uses `data` as the workspace of [`crate::aba_derivatives()`]: `data.ddq`, `data.ddq_dq`,
/// `data.ddq_dv` and `data.minv` are left from the last stage, `data.ddq_dv` with the damping term
/// `−M⁻¹ diag(d)` when `opts.joint_dynamics`.
#[allow(clippy::too_many_arguments)]
pub fn linearize_step<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    dt: f64,
    integrator: Integrator,
    opts: &StepOptions,
) -> Result<(&'d [f64], &'d [f64])> {
    check_step(model, q, v, tau, dt, integrator, opts)?;
    let nv = model.nv;
    if data.step_a.len() != 4 * nv * nv {
        data.step_a.resize(4 * nv * nv, 0.0);
        data.step_b.resize(2 * nv * nv, 0.0);
    }
    let mut sw = data.step_work.take().unwrap_or_else(|| Box::new(StepWork::new(model)));
    let r = linearize(model, data, &mut sw, q, v, tau, dt, integrator, opts);
    data.step_work = Some(sw);
    r?;
    finite_result("A", &data.step_a)?;
    finite_result("B", &data.step_b)?;
    Ok((&data.step_a, &data.step_b))
}

#[allow(clippy::too_many_arguments)]
fn linearize(
    model: &Model,
    data: &mut Data,
    sw: &mut StepWork,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    h: f64,
    integrator: Integrator,
    opts: &StepOptions,
) -> Result<()> {
    let nv = model.nv;
    let w = 3 * nv;
    // stage 0 at (q, v): kξ_0 = v with derivative E_v, kv_0 = F(q, v) with derivative [F_q F_v F_τ]
    stage_derivatives(model, data, sw, q, v, tau, opts, 0)?;
    sw.kxi[0].copy_from_slice(v);
    let d = &mut sw.d_kxi[0];
    d.iter_mut().for_each(|x| *x = 0.0);
    add_e_v(nv, d);
    match integrator {
        Integrator::Euler => {
            // q⁺ = q ⊕ h v: δξ = h E_v; v⁺ = v + h kv_0
            for k in 0..nv {
                sw.xi[k] = h * v[k];
            }
            for (x, e) in sw.d_xi.iter_mut().zip(&sw.d_kxi[0]) {
                *x = h * e;
            }
            velocity_update(nv, h, &sw.d_kv[0], &mut sw.d_vs);
        }
        Integrator::SemiImplicitEuler => {
            // v⁺ = v + h kv_0, then q⁺ = q ⊕ h v⁺: δξ = h δv⁺
            for k in 0..nv {
                sw.vs[k] = v[k] + h * sw.kv[0][k];
                sw.xi[k] = h * sw.vs[k];
            }
            velocity_update(nv, h, &sw.d_kv[0], &mut sw.d_vs);
            for (x, e) in sw.d_xi.iter_mut().zip(&sw.d_vs) {
                *x = h * e;
            }
        }
        Integrator::Rk4 => {
            for s in 1..4 {
                let c = RK4_C[s] * h;
                // stage values, as the simulator computes them
                for k in 0..nv {
                    sw.xi[k] = c * sw.kxi[s - 1][k];
                    sw.vs[k] = v[k] + c * sw.kv[s - 1][k];
                }
                integrate(model, q, &sw.xi, 1.0, &mut sw.qs)?;
                // their derivatives: δξ_s = c δkξ_{s−1}, δv_s = E_v + c δkv_{s−1}
                let (dxi, dvs, dkxi, dkv) = (&mut sw.d_xi, &mut sw.d_vs, &sw.d_kxi[s - 1], &sw.d_kv[s - 1]);
                for i in 0..nv * w {
                    dxi[i] = c * dkxi[i];
                    dvs[i] = c * dkv[i];
                }
                add_e_v(nv, dvs);
                tangent_of_integrate(model, sw);
                let qs = std::mem::take(&mut sw.qs);
                let vs = std::mem::take(&mut sw.vs);
                let res = stage_derivatives(model, data, sw, &qs, &vs, tau, opts, s);
                sw.qs = qs;
                sw.vs = vs;
                res?;
                // kξ_s = dexp⁻¹(ξ_s) v_s and δkξ_s = D_ξ δξ_s + D_u δv_s
                dexp_inv(model, &sw.xi, &sw.vs, &mut sw.kxi[s]);
                model.for_each_coordinate_joint(|b, j, _, iv| {
                    let r = iv..iv + j.nv();
                    j.model.dexp_inv_jacobians(&sw.xi[r.clone()], &sw.vs[r], &mut sw.blk_a[b], &mut sw.blk_b[b]);
                });
                let StepWork { d_kxi, d_xi, d_vs, blk_a, blk_b, .. } = sw;
                let out = &mut d_kxi[s];
                out.iter_mut().for_each(|x| *x = 0.0);
                block_diag_mul_add(model, blk_a, d_xi, w, out);
                block_diag_mul_add(model, blk_b, d_vs, w, out);
            }
            // ξ = h/6 Σ w_s kξ_s, v⁺ = v + h/6 Σ w_s kv_s
            for k in 0..nv {
                sw.xi[k] = h / 6.0 * (sw.kxi[0][k] + 2.0 * sw.kxi[1][k] + 2.0 * sw.kxi[2][k] + sw.kxi[3][k]);
            }
            let h6 = h / 6.0;
            for i in 0..nv * w {
                sw.d_xi[i] = h6 * (sw.d_kxi[0][i] + 2.0 * sw.d_kxi[1][i] + 2.0 * sw.d_kxi[2][i] + sw.d_kxi[3][i]);
                sw.d_vs[i] = h6 * (sw.d_kv[0][i] + 2.0 * sw.d_kv[1][i] + 2.0 * sw.d_kv[2][i] + sw.d_kv[3][i]);
            }
            add_e_v(nv, &mut sw.d_vs);
        }
        Integrator::Dopri5 { .. } => unreachable!("refused by check_step"),
    }
    // q⁺ = q ⊕ ξ: δq⁺ = Ad(exp(−ξ)) δq + Jr(ξ) δξ
    tangent_of_integrate(model, sw);
    let n2 = 2 * nv;
    for r in 0..nv {
        for c in 0..n2 {
            data.step_a[r * n2 + c] = sw.d_qs[r * w + c];
            data.step_a[(nv + r) * n2 + c] = sw.d_vs[r * w + c];
        }
        for c in 0..nv {
            data.step_b[r * nv + c] = sw.d_qs[r * w + n2 + c];
            data.step_b[(nv + r) * nv + c] = sw.d_vs[r * w + n2 + c];
        }
    }
    Ok(())
}

/// `d_vs = E_v + h d_kv` (nv × 3nv): the derivative of `v + h kv`.
fn velocity_update(nv: usize, h: f64, d_kv: &[f64], d_vs: &mut [f64]) {
    for (x, e) in d_vs.iter_mut().zip(d_kv) {
        *x = h * e;
    }
    add_e_v(nv, d_vs);
}

/// `d += E_v`: the identity in the δv columns of an nv × 3nv derivative (columns δq, δv, δτ).
fn add_e_v(nv: usize, d: &mut [f64]) {
    for r in 0..nv {
        d[r * 3 * nv + nv + r] += 1.0;
    }
}

/// `sw.d_qs = Ad(exp(−ξ)) E_q + Jr(ξ) sw.d_xi` with ξ = `sw.xi`: the tangent of `q ⊕ ξ` at q ⊕ ξ.
fn tangent_of_integrate(model: &Model, sw: &mut StepWork) {
    let nv = model.nv;
    let w = 3 * nv;
    model.for_each_coordinate_joint(|b, j, _, iv| j.model.integrate_jacobians(&sw.xi[iv..iv + j.nv()], &mut sw.blk_a[b], &mut sw.blk_b[b]));
    let StepWork { d_qs, d_xi, blk_a, blk_b, .. } = sw;
    d_qs.iter_mut().for_each(|x| *x = 0.0);
    block_diag_mul_add(model, blk_b, d_xi, w, d_qs);
    model.for_each_coordinate_joint(|b, j, _, iv| {
        for r in 0..j.nv() {
            for c in 0..j.nv() {
                d_qs[(iv + r) * w + iv + c] += blk_a[b][r][c];
            }
        }
    });
}

/// `out += Bd x` for the block-diagonal Bd of the per-body blocks `blk` (one nv_j × nv_j block per
/// joint) and x, out nv × w row-major.
fn block_diag_mul_add(model: &Model, blk: &[[[f64; 6]; 6]], x: &[f64], w: usize, out: &mut [f64]) {
    model.for_each_coordinate_joint(|body, j, _, iv| {
        let n = j.nv();
        let b = &blk[body];
        for r in 0..n {
            for l in 0..n {
                let c = b[r][l];
                if c == 0.0 {
                    continue;
                }
                let (src, dst) = (l + iv, r + iv);
                for k in 0..w {
                    out[dst * w + k] += c * x[src * w + k];
                }
            }
        }
    });
}

/// Stage s at (qs, vs): `kv_s = F(qs, vs)` into `sw.kv[s]` and its derivative
/// `δkv_s = F_q δq_s + F_v δv_s + F_τ δτ` into `sw.d_kv[s]`, with δq_s, δv_s the matrices `sw.d_qs`,
/// `sw.d_vs` (for s = 0: E_q and E_v, so that `δkv_0 = [F_q F_v F_τ]`).
#[allow(clippy::too_many_arguments)]
fn stage_derivatives(
    model: &Model,
    data: &mut Data,
    sw: &mut StepWork,
    qs: &[f64],
    vs: &[f64],
    tau: &[f64],
    opts: &StepOptions,
    s: usize,
) -> Result<()> {
    let nv = model.nv;
    let w = 3 * nv;
    total_joint_forces(model, qs, vs, tau, opts, &mut sw.tau_total);
    aba_derivatives(model, data, qs, vs, &sw.tau_total, opts.f_ext)?;
    sw.kv[s].copy_from_slice(&data.ddq);
    if opts.joint_dynamics {
        // F_v = ∂q̈/∂v − M⁻¹ diag(d), F_q = ∂q̈/∂q + M⁻¹ ∂τ_spring/∂q (the joint springs)
        for i in 0..nv {
            for k in 0..nv {
                data.ddq_dv[i * nv + k] -= data.minv[i * nv + k] * model.damping[k];
            }
        }
        crate::simulation::joint_springs::add_spring_derivatives(model, qs, &data.minv, &mut data.ddq_dq);
    }
    let out = &mut sw.d_kv[s];
    if s == 0 {
        for r in 0..nv {
            out[r * w..r * w + nv].copy_from_slice(&data.ddq_dq[r * nv..(r + 1) * nv]);
            out[r * w + nv..r * w + 2 * nv].copy_from_slice(&data.ddq_dv[r * nv..(r + 1) * nv]);
            out[r * w + 2 * nv..(r + 1) * w].copy_from_slice(&data.minv[r * nv..(r + 1) * nv]);
        }
        return Ok(());
    }
    out.iter_mut().for_each(|x| *x = 0.0);
    for i in 0..nv {
        let row = &mut out[i * w..(i + 1) * w];
        for r in 0..nv {
            let (fq, fv) = (data.ddq_dq[i * nv + r], data.ddq_dv[i * nv + r]);
            let (xq, xv) = (&sw.d_qs[r * w..(r + 1) * w], &sw.d_vs[r * w..(r + 1) * w]);
            for k in 0..w {
                row[k] += fq * xq[k] + fv * xv[k];
            }
        }
        for k in 0..nv {
            row[2 * nv + k] += data.minv[i * nv + k];
        }
    }
    Ok(())
}
