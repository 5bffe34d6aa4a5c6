//! Analytical derivatives of constrained forward dynamics: `∂q̈/∂q`, `∂q̈/∂v`, `∂q̈/∂τ`,
//! `∂λ/∂q`, `∂λ/∂v`, `∂λ/∂τ`, with ∂/∂q along `integrate(q, δ)` as every other derivative.
//!
//! Differentiating the two equations of [`crate::constraints::constrained_dynamics()`] at the
//! solution (q̈, λ),
//!
//! ```text
//! ID(q, v, q̈) − Jᵀ λ = τ                    →  M ∂q̈ − Jᵀ ∂λ = −D_x
//! A_c(q, v, q̈) + kd V_c(q, v) + kp e(q) = 0  →  J ∂q̈ = −C_x
//! ```
//!
//! for x = q, v (D_τ = −I, C_τ = 0), with `A_c = J q̈ + J̇ v` the constraint accelerations,
//! `V_c = J v` and e the position errors. So, with `∂q̈_free = −M⁻¹ D_x`,
//! `∂λ = −G⁻¹ (J ∂q̈_free + C_x)` and `∂q̈ = ∂q̈_free + M⁻¹ Jᵀ ∂λ` (G = J M⁻¹ Jᵀ, solved by its
//! Cholesky factor or, with mu > 0, by the same proximal iterations as λ).
//!
//! - `D_x`: the RNEA derivatives ([`crate::rnea_derivatives()`]) at (q, v, q̈) with the constraint
//!   forces as external wrenches attached to their bodies, plus the term that comes from λ being
//!   held in world axes instead of turning with the body: moving coordinate k turns the bodies it
//!   carries by `ω_k δ` (its world axis), so for a force F and moment N at point p of such a body,
//!   `∂τ_j/∂q_k −= J_p,jᵀ (F × ω_k) + ω_jᵀ (N × ω_k)` for the coordinates j, k that move the body.
//! - `C_x`: in the world frame, with `S_k` the world axis of coordinate k, `W_k` and `A_λ(k)` the
//!   spatial velocity and acceleration (at q̈) of the body that carries k's joint, `V_c(k)` that of
//!   the body it moves, and V, A those of the constrained body: moving coordinate k moves every
//!   body it carries by the twist `S_k δ`, hence
//!   `∂V/∂q_k = S_k × (V − W_k)`, `∂A/∂q_k = S_k × (A − A_λ) + (W_k × S_k) × (V − W_k)`,
//!   `∂A/∂v_k = S_k × (V − V_c(k)) + W_k × S_k`, `∂p/∂q_k = S_k(p)` (the velocity of point p under
//!   `S_k`); a point's classical acceleration `p̈ = A(p) + ω × V(p)` (`X(p) = X_v + X_ω × p`) gives
//!   `∂p̈/∂q_k = ∂A(p) + ω̇ × S_k(p) + ∂ω × V(p) + ω × (∂V(p) + ω × S_k(p))`,
//!   `∂p̈/∂v_k = ∂A_v(p) + S_k,ω × V(p) + ω × S_k(p)`; a weld's `[ω̇; A(p)]` likewise. The position
//!   errors: `∂e/∂q = J` for points and loops; for a weld, `e = R e_l` with `e_l = log6(c₂Mc₁)`,
//!   `∂e/∂q_k = ω_k × e + R Jlog6(e_l) ξ_k`, `ξ_k` the axis in the frame and `Jlog6` the inverse
//!   of the right Jacobian of exp6.

use crate::algorithms::minv::minv_from_factors;
use crate::constraints::constrained_dynamics::constrained_dynamics_unchecked;
use crate::constraints::{at, constraint_kinematics, ConstraintData, ConstraintKind, ProximalSettings};
use crate::derivatives::aba_derivatives::minv_products;
use crate::derivatives::rnea_derivatives::{rnea_derivatives_pass, DerivOut};
use crate::error::{finite_result, Error, Result};
use crate::model::data::Data;
use crate::model::Model;
use crate::spatial::{se3_right_jacobian, Force, Mat3, Motion, Vec3};

/// Scratch and results of [`constrained_dynamics_derivatives()`] (in [`ConstraintData`]).
#[derive(Clone, Debug)]
pub(crate) struct DerivativeWork {
    /// The constraint wrenches on the bodies, in body frames (n_bodies).
    f_ext: Vec<Force>,
    /// `C_q`, `C_v` (m × nv).
    dac_dq: Vec<f64>,
    dac_dv: Vec<f64>,
    /// `J M⁻¹` (m × nv).
    jminv: Vec<f64>,
    /// Proximal iterations' scratch (m × nv).
    prox: Vec<f64>,
    /// (row, coefficient) terms of the row combinations (capacity max(m, nv)).
    terms: Vec<(usize, f64)>,
    /// `G⁻¹` (m × m).
    ginv: Vec<f64>,
    /// The point Jacobian column and ω of each coordinate of a chain (nv).
    cols: Vec<(Vec3, Vec3)>,
    /// Results: `∂q̈/∂q`, `∂q̈/∂v`, `∂q̈/∂τ` (nv × nv), `∂λ/∂q`, `∂λ/∂v`, `∂λ/∂τ` (m × nv).
    pub(crate) ddq_dq: Vec<f64>,
    pub(crate) ddq_dv: Vec<f64>,
    pub(crate) ddq_dtau: Vec<f64>,
    pub(crate) dlambda_dq: Vec<f64>,
    pub(crate) dlambda_dv: Vec<f64>,
    pub(crate) dlambda_dtau: Vec<f64>,
}

impl DerivativeWork {
    pub(crate) fn new(model: &Model, m: usize) -> DerivativeWork {
        let (nv, nb) = (model.nv, model.n_bodies());
        let z = |n: usize| vec![0.0; n];
        DerivativeWork {
            f_ext: vec![Force::ZERO; nb],
            dac_dq: z(m * nv),
            dac_dv: z(m * nv),
            jminv: z(m * nv),
            prox: z(m * nv),
            terms: Vec::with_capacity(m.max(nv)),
            ginv: z(m * m),
            cols: vec![(Vec3::ZERO, Vec3::ZERO); nv],
            ddq_dq: z(nv * nv),
            ddq_dv: z(nv * nv),
            ddq_dtau: z(nv * nv),
            dlambda_dq: z(m * nv),
            dlambda_dv: z(m * nv),
            dlambda_dtau: z(m * nv),
        }
    }
}

/// The six derivatives of constrained dynamics, views of the results in [`ConstraintData`].
#[derive(Clone, Copy, Debug)]
pub struct ConstraintDerivatives<'c> {
    /// `∂q̈/∂q` (nv × nv, row-major; columns the tangent coordinates of q).
    pub ddq_dq: &'c [f64],
    /// `∂q̈/∂v` (nv × nv).
    pub ddq_dv: &'c [f64],
    /// `∂q̈/∂τ` (nv × nv): `M⁻¹ − M⁻¹ Jᵀ G⁻¹ J M⁻¹`.
    pub ddq_dtau: &'c [f64],
    /// `∂λ/∂q` (m × nv).
    pub dlambda_dq: &'c [f64],
    /// `∂λ/∂v` (m × nv).
    pub dlambda_dv: &'c [f64],
    /// `∂λ/∂τ` (m × nv): `−G⁻¹ J M⁻¹`.
    pub dlambda_dtau: &'c [f64],
}

/// The analytical derivatives of [`crate::constraints::constrained_dynamics::constrained_dynamics`]
/// at q (nq), v (nv), τ (nv) under the constraints of `cd`: `∂q̈/∂q`, `∂q̈/∂v`, `∂q̈/∂τ` (each
/// nv × nv, row-major, rows q̈ and columns the coordinate differentiated) and `∂λ/∂q`, `∂λ/∂v`,
/// `∂λ/∂τ` (each m × nv), with ∂/∂q along `integrate(q, δ)`. Computes the dynamics first (q̈ and
/// λ in `cd.ddq()`, `cd.lambda()`, as that function leaves them); also leaves M⁻¹ in `data.minv`
/// and the RNEA derivatives with the constraint forces in `data.dtau_dq`, `data.dtau_dv`. Errors as
/// the dynamics do. With mu > 0 the solves with G take the proximal iterations; for redundant
/// constraints λ (and so ∂λ) is the least-norm one.
pub fn constrained_dynamics_derivatives<'c>(
    model: &Model,
    data: &mut Data,
    cd: &'c mut ConstraintData,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    settings: &ProximalSettings,
) -> Result<ConstraintDerivatives<'c>> {
    settings.check()?;
    cd.check_model(model)?;
    model.check_dynamics_args(q, v, "tau", tau, None)?;
    // q̈, λ, M and its factors, J, G and its factor, the joint placements
    constrained_dynamics_unchecked(model, data, cd, q, v, tau, settings)?;
    // the constraint wrenches attached to their bodies (body frames)
    constraint_wrenches(data, cd);
    // D_x: the RNEA derivatives at (q, v, q̈) with those wrenches, then the world-aligned term
    let (mut dq, mut dv) = (std::mem::take(&mut data.dtau_dq), std::mem::take(&mut data.dtau_dv));
    rnea_derivatives_pass(model, data, v, &cd.ddq, Some(&cd.deriv.f_ext), DerivOut { dq: &mut dq, dv: &mut dv, m: None, tau: false });
    let mut cols = std::mem::take(&mut cd.deriv.cols);
    world_aligned_force_term(model, data, cd, &mut dq, &mut cols);
    cd.deriv.cols = cols;
    // M⁻¹ from the factors; ∂q̈_free = −M⁻¹ D_x into ddq_dq, ddq_dv
    let minv_result = minv_from_factors(model, &data.factors, &mut data.minv_work, &mut data.minv);
    if minv_result.is_ok() {
        let w = &mut cd.deriv;
        minv_products(model, &data.minv, &dq, &dv, &mut w.ddq_dq, &mut w.ddq_dv, &mut data.deriv_rows);
    }
    data.dtau_dq = dq;
    data.dtau_dv = dv;
    minv_result?;
    // C_x at the solution: the kinematics at q̈, then ∂(J q̈ + J̇ v + kd J v + kp e)
    let ddq = std::mem::take(&mut cd.ddq);
    constraint_kinematics(model, data, cd, Some(v), Some(&ddq));
    cd.ddq = ddq;
    constraint_derivative_rows(model, data, cd);
    // J M⁻¹, and the right-hand sides −(J ∂q̈_free + C_x), −J M⁻¹ into the ∂λ buffers
    dispatch_avx2!(rhs_products, rhs_products_avx2(cd, &data.minv));
    // ∂λ = G⁻¹ (right-hand side)
    solve_delassus_matrices(cd, settings)?;
    // ∂q̈ = ∂q̈_free + (J M⁻¹)ᵀ ∂λ, ∂q̈/∂τ = M⁻¹ + (J M⁻¹)ᵀ ∂λ/∂τ
    dispatch_avx2!(final_products, final_products_avx2(cd, &data.minv));
    let w = &cd.deriv;
    for (name, x) in [("ddq_dq", &w.ddq_dq), ("ddq_dv", &w.ddq_dv), ("ddq_dtau", &w.ddq_dtau), ("dlambda_dq", &w.dlambda_dq), ("dlambda_dv", &w.dlambda_dv), ("dlambda_dtau", &w.dlambda_dtau)] {
        finite_result(name, x)?;
    }
    Ok(ConstraintDerivatives {
        ddq_dq: &w.ddq_dq,
        ddq_dv: &w.ddq_dv,
        ddq_dtau: &w.ddq_dtau,
        dlambda_dq: &w.dlambda_dq,
        dlambda_dv: &w.dlambda_dv,
        dlambda_dtau: &w.dlambda_dtau,
    })
}

/// `x += Σ a · src[r · stride..][..x.len()]` over `terms` (r, a): eight (then four, one) columns
/// at a time, accumulated in registers over all the terms. Panics if a row of `src` is short.
#[inline(always)]
fn add_rows(x: &mut [f64], src: &[f64], stride: usize, terms: &[(usize, f64)]) {
    let n = x.len();
    assert!(terms.iter().all(|&(r, _)| r * stride + n <= src.len()), "rows of src");
    let mut c = 0;
    while c + 8 <= n {
        add_block::<8>(x, src, stride, terms, c);
        c += 8;
    }
    if c + 4 <= n {
        add_block::<4>(x, src, stride, terms, c);
        c += 4;
    }
    while c < n {
        add_block::<1>(x, src, stride, terms, c);
        c += 1;
    }
}

/// Columns `c..c + W` of [`add_rows`] (`c + W ≤ x.len()` and every term's row in `src`: checked
/// by the caller).
#[inline(always)]
fn add_block<const W: usize>(x: &mut [f64], src: &[f64], stride: usize, terms: &[(usize, f64)], c: usize) {
    let mut acc: [f64; W] = x[c..c + W].try_into().expect("W columns");
    for &(r, a) in terms {
        // SAFETY: r · stride + c + W ≤ r · stride + x.len() ≤ src.len() (add_rows' check)
        let s = unsafe { src.get_unchecked(r * stride + c..r * stride + c + W) };
        for t in 0..W {
            acc[t] += a * s[t];
        }
    }
    x[c..c + W].copy_from_slice(&acc);
}

/// A matrix read with strides: entry (i, r) at `data[i · si + r · sr]`.
#[derive(Clone, Copy)]
struct Strided<'a> {
    data: &'a [f64],
    si: usize,
    sr: usize,
}

/// `out[i · os + c] += Σ_{r < nr} a(i, r) · src[row(r) + c]` for i < ni, c < nc: a small matrix
/// product, four rows by eight columns at a time in registers (each row segment of `src` loaded
/// once for four rows of `out`), the sum over r in order for every entry. Panics if an entry of
/// `a` or a row of `src` or `out` is out of range.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gemm_add(out: &mut [f64], os: usize, ni: usize, nc: usize, nr: usize, a: Strided<'_>, src: &[f64], row: impl Fn(usize) -> usize + Copy) {
    if ni == 0 || nc == 0 || nr == 0 {
        return;
    }
    assert!((ni - 1) * os + nc <= out.len(), "rows of out");
    assert!((ni - 1) * a.si + (nr - 1) * a.sr < a.data.len(), "entries of a");
    assert!((0..nr).all(|r| row(r) + nc <= src.len()), "rows of src");
    let mut i = 0;
    while i + 4 <= ni {
        gemm_rows::<4>(out, os, nc, nr, a, src, row, i);
        i += 4;
    }
    match ni - i {
        3 => gemm_rows::<3>(out, os, nc, nr, a, src, row, i),
        2 => gemm_rows::<2>(out, os, nc, nr, a, src, row, i),
        1 => gemm_rows::<1>(out, os, nc, nr, a, src, row, i),
        _ => {}
    }
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gemm_rows<const MI: usize>(out: &mut [f64], os: usize, nc: usize, nr: usize, a: Strided<'_>, src: &[f64], row: impl Fn(usize) -> usize + Copy, i0: usize) {
    let mut c = 0;
    while c + 8 <= nc {
        gemm_block::<MI, 8>(out, os, nr, a, src, row, i0, c);
        c += 8;
    }
    if c + 4 <= nc {
        gemm_block::<MI, 4>(out, os, nr, a, src, row, i0, c);
        c += 4;
    }
    if c + 2 <= nc {
        gemm_block::<MI, 2>(out, os, nr, a, src, row, i0, c);
        c += 2;
    }
    if c < nc {
        gemm_block::<MI, 1>(out, os, nr, a, src, row, i0, c);
    }
}

/// Rows `i0..i0 + MI`, columns `c0..c0 + W` of [`gemm_add`] (in range: checked by it).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn gemm_block<const MI: usize, const W: usize>(out: &mut [f64], os: usize, nr: usize, a: Strided<'_>, src: &[f64], row: impl Fn(usize) -> usize, i0: usize, c0: usize) {
    let mut acc = [[0.0f64; W]; MI];
    for r in 0..nr {
        let o = row(r) + c0;
        // SAFETY: row(r) + c0 + W ≤ row(r) + nc ≤ src.len(), and (i0 + m) · si + r · sr
        // ≤ (ni − 1) · si + (nr − 1) · sr < a.data.len() (gemm_add's checks)
        let s = unsafe { src.get_unchecked(o..o + W) };
        for (m, acc) in acc.iter_mut().enumerate() {
            let x = unsafe { *a.data.get_unchecked((i0 + m) * a.si + r * a.sr) };
            for t in 0..W {
                acc[t] += x * s[t];
            }
        }
    }
    for (m, acc) in acc.iter().enumerate() {
        let o = &mut out[(i0 + m) * os + c0..(i0 + m) * os + c0 + W];
        for t in 0..W {
            o[t] += acc[t];
        }
    }
}

/// `J M⁻¹` into `jminv`, and the right-hand sides `−(J ∂q̈_free + C_q)`, `−(J ∂q̈_free + C_v)`,
/// `−J M⁻¹` into the three ∂λ buffers (J on the supports: row r of each is a combination of the
/// rows of M⁻¹, ∂q̈_free/∂q, ∂q̈_free/∂v of the support's coordinates).
#[inline(always)]
fn rhs_products(cd: &mut ConstraintData, minv: &[f64]) {
    let nv = cd.nv;
    let w = &mut cd.deriv;
    let (jminv, lq, lv, lt) = (&mut w.jminv[..], &mut w.dlambda_dq[..], &mut w.dlambda_dv[..], &mut w.dlambda_dtau[..]);
    let (fq, fv) = (&w.ddq_dq[..], &w.ddq_dv[..]);
    jminv.fill(0.0);
    lq.copy_from_slice(&w.dac_dq);
    lv.copy_from_slice(&w.dac_dv);
    for c in 0..cd.constraints.len() {
        let (r0, rc) = (cd.row_start[c], cd.constraints[c].rows());
        let jp = &cd.jpack[cd.pack[c]..cd.pack[c + 1]];
        let sup = &cd.support[cd.support_start[c]..cd.support_start[c + 1]];
        let (ns, at) = (sup.len(), r0 * nv);
        // rows r0.. of each: Σ_p J[r, sup[p]] · (row sup[p] of the source)
        let a = Strided { data: jp, si: 1, sr: rc };
        let row = |p: usize| sup[p] * nv;
        gemm_add(&mut jminv[at..], nv, rc, nv, ns, a, minv, row);
        gemm_add(&mut lq[at..], nv, rc, nv, ns, a, fq, row);
        gemm_add(&mut lv[at..], nv, rc, nv, ns, a, fv, row);
    }
    for t in 0..lq.len() {
        lq[t] = -lq[t];
        lv[t] = -lv[t];
        lt[t] = -jminv[t];
    }
}
avx2_twin!(rhs_products_avx2, rhs_products(cd: &mut ConstraintData, minv: &[f64]));

/// `∂q̈/∂x = ∂q̈_free/∂x + (J M⁻¹)ᵀ ∂λ/∂x` in place, and `∂q̈/∂τ = M⁻¹ + (J M⁻¹)ᵀ ∂λ/∂τ`: row i
/// of each is a combination of the rows of ∂λ with the coefficients of column i of `J M⁻¹`.
#[inline(always)]
fn final_products(cd: &mut ConstraintData, minv: &[f64]) {
    let (nv, m) = (cd.nv, cd.rows());
    let w = &mut cd.deriv;
    w.ddq_dtau.copy_from_slice(minv);
    let jminv = &w.jminv;
    let a = Strided { data: jminv, si: 1, sr: nv };
    let row = |r: usize| r * nv;
    gemm_add(&mut w.ddq_dq, nv, nv, nv, m, a, &w.dlambda_dq, row);
    gemm_add(&mut w.ddq_dv, nv, nv, nv, m, a, &w.dlambda_dv, row);
    gemm_add(&mut w.ddq_dtau, nv, nv, nv, m, a, &w.dlambda_dtau, row);
}
avx2_twin!(final_products_avx2, final_products(cd: &mut ConstraintData, minv: &[f64]));

/// Solves `C Cᵀ X = X` in place for an m × nv matrix X (rows of nv) with the factor of
/// `factor_delassus` (`1 / C_ii` on its diagonal): forward then backward, each row a combination
/// of the rows solved already.
#[inline(always)]
fn solve_rows(chol: &[f64], m: usize, nv: usize, x: &mut [f64], terms: &mut Vec<(usize, f64)>) {
    for i in 0..m {
        let (done, rest) = x.split_at_mut(i * nv);
        terms.clear();
        terms.extend((0..i).map(|k| (k, -chol[i * m + k])));
        let xi = &mut rest[..nv];
        add_rows(xi, done, nv, terms);
        let d = chol[i * m + i];
        xi.iter_mut().for_each(|a| *a *= d);
    }
    for i in (0..m).rev() {
        let (head, tail) = x.split_at_mut((i + 1) * nv);
        terms.clear();
        terms.extend((i + 1..m).map(|k| (k - i - 1, -chol[k * m + i])));
        let xi = &mut head[i * nv..];
        add_rows(xi, tail, nv, terms);
        let d = chol[i * m + i];
        xi.iter_mut().for_each(|a| *a *= d);
    }
}
avx2_twin!(solve_rows_avx2, solve_rows(chol: &[f64], m: usize, nv: usize, x: &mut [f64], terms: &mut Vec<(usize, f64)>));

/// The force (world axes) and moment (world axes, about the point) that side n of its constraint
/// receives from λ: `±λ` for points and loops, `[n; f]` of λ for a weld.
fn side_wrench(cd: &ConstraintData, c: usize, n: usize) -> (Vec3, Vec3) {
    let r0 = cd.row_start[c];
    let l = &cd.lambda;
    let s = cd.sides[n].sign;
    match cd.constraints[c].kind {
        ConstraintKind::Weld => (Vec3([l[r0 + 3], l[r0 + 4], l[r0 + 5]]) * s, Vec3([l[r0], l[r0 + 1], l[r0 + 2]]) * s),
        _ => (Vec3([l[r0], l[r0 + 1], l[r0 + 2]]) * s, Vec3::ZERO),
    }
}

/// The constraint wrenches (λ, world-aligned at each point) as wrenches attached to the bodies, in
/// body frames, into `cd.deriv.f_ext`.
fn constraint_wrenches(data: &Data, cd: &mut ConstraintData) {
    cd.deriv.f_ext.fill(Force::ZERO);
    for c in 0..cd.constraints.len() {
        for n in [2 * c, 2 * c + 1] {
            let b = cd.sides[n].body;
            if b == 0 {
                continue;
            }
            let (f, nm) = side_wrench(cd, c, n);
            let o = &data.o_m[b];
            let fb = o.rot.tr_mul_vec(&f);
            let r = o.rot.tr_mul_vec(&(cd.points[n].trans - o.trans));
            cd.deriv.f_ext[b] += Force { n: o.rot.tr_mul_vec(&nm) + r.cross(&fb), f: fb };
        }
    }
}

/// `∂τ/∂q −= J_pᵀ (F × ω_k) + J_ωᵀ (N × ω_k)` for each side's wrench (F, N) at point p, over the
/// coordinates j (rows) and k (columns) of its body's chain.
fn world_aligned_force_term(model: &Model, data: &Data, cd: &ConstraintData, dq: &mut [f64], cd_cols: &mut [(Vec3, Vec3)]) {
    let nv = model.nv;
    for c in 0..cd.constraints.len() {
        for n in [2 * c, 2 * c + 1] {
            let b = cd.sides[n].body;
            if b == 0 {
                continue;
            }
            let (f, nm) = side_wrench(cd, c, n);
            let p = cd.points[n].trans;
            // the chain's columns: J_p (the point's linear velocity) and ω of each coordinate
            let cols = &cd.side_cols[cd.side_cols_start[n]..cd.side_cols_start[n + 1]];
            let jw = &mut cd_cols[..cols.len()];
            for (x, &(k, _)) in jw.iter_mut().zip(cols) {
                let sk = &data.s_world[k];
                *x = (at(sk, &p), sk.w);
            }
            for (&(k, _), &(_, wk)) in cols.iter().zip(jw.iter()) {
                let (t, u) = (f.cross(&wk), nm.cross(&wk));
                for (&(j, _), (jp, wj)) in cols.iter().zip(jw.iter()) {
                    dq[j * nv + k] -= jp.dot(&t) + wj.dot(&u);
                }
            }
        }
    }
}

/// The inverse of a 3 × 3 matrix (by its adjugate).
fn mat3_inverse(a: &Mat3) -> Mat3 {
    let c0 = a.col(0);
    let (c1, c2) = (a.col(1), a.col(2));
    let det = c0.dot(&c1.cross(&c2));
    // rows of the inverse: the cross products of the columns, over det
    let (r0, r1, r2) = (c1.cross(&c2), c2.cross(&c0), c0.cross(&c1));
    Mat3([r0.0, r1.0, r2.0]) * (1.0 / det)
}

/// `Jlog6(M)` for `log6(M) = xi`: the inverse of the right Jacobian of exp6 at xi, from its block
/// form `[[A, 0], [C, A]]⁻¹ = [[A⁻¹, 0], [−A⁻¹ C A⁻¹, A⁻¹]]`; applied to `x`.
fn jlog6_times(xi: &Motion, x: &Motion) -> Motion {
    let jr = se3_right_jacobian(xi);
    let block = |r: usize, c: usize| Mat3(std::array::from_fn(|i| std::array::from_fn(|j| jr.0[r + i][c + j])));
    let ainv = mat3_inverse(&block(0, 0));
    let cmat = block(3, 0);
    let w = ainv.mul_vec(&x.w);
    Motion { w, v: ainv.mul_vec(&(x.v - cmat.mul_vec(&w))) }
}

/// `C_q` and `C_v` (m × nv each) into `cd.deriv.dac_dq`, `cd.deriv.dac_dv`: the derivatives of the
/// constraint rows `J q̈ + J̇ v + kd J v + kp e` at the kinematics of `constraint_kinematics` at q̈
/// (see the module documentation).
fn constraint_derivative_rows(model: &Model, data: &Data, cd: &mut ConstraintData) {
    let nv = model.nv;
    let w = &mut cd.deriv;
    w.dac_dq.fill(0.0);
    w.dac_dv.fill(0.0);
    for c in 0..cd.constraints.len() {
        let r0 = cd.row_start[c];
        let k = &cd.constraints[c];
        let (kp, kd) = (k.kp, k.kd);
        let weld = k.kind == ConstraintKind::Weld;
        for n in [2 * c, 2 * c + 1] {
            let side = cd.sides[n];
            let b = side.body;
            if b == 0 {
                continue;
            }
            let sg = side.sign;
            let om = cd.points[n];
            let p = om.trans;
            let (vb, ab) = (cd.v0[b], cd.a0[b]);
            let vp = at(&vb, &p);
            // the weld's position error in the frame, e_l = log6(c₂Mc₁), and in world axes
            let (el, ew) = if weld && kp != 0.0 {
                let el = -crate::spatial::log6(&om.inv_compose(&k.anchor.unwrap_or(crate::spatial::Transform::IDENTITY)));
                (el, Motion { w: Vec3([cd.err[r0], cd.err[r0 + 1], cd.err[r0 + 2]]), v: Vec3([cd.err[r0 + 3], cd.err[r0 + 4], cd.err[r0 + 5]]) })
            } else {
                (Motion::ZERO, Motion::ZERO)
            };
            let mut i = b;
            while i > 0 {
                let jt = &model.joints[i];
                let lam = model.parent[i];
                let (wv, wa, vc) = (cd.v0[lam], cd.a0[lam], cd.v0[i]);
                if !weld {
                    // a point's rows, with every motion at p (world axes: X̂ = [X_ω; X(p)], the
                    // cross product unchanged by the shift), only the parts the rows read
                    let (dvb, dab, dvc) = (shift(&(vb - wv), &p), shift(&(ab - wa), &p), shift(&(vb - vc), &p));
                    let wh = shift(&wv, &p);
                    for x in jt.idx_v..jt.idx_v + jt.nv() {
                        let sh = shift(&data.s_world[x], &p);
                        let sp = sh.v;
                        let dv = sh.cross(&dvb); // ∂V/∂q_k at p
                        let ws = wh.cross(&sh); // W × S
                        // ∂A(p)/∂q_k = (S × (A − A_λ) + (W × S) × (V − W))(p), ∂A(p)/∂v_k likewise
                        let da_p = sh.w.cross(&dab.v) + sh.v.cross(&dab.w) + ws.w.cross(&dvb.v) + ws.v.cross(&dvb.w);
                        let dav_p = sh.w.cross(&dvc.v) + sh.v.cross(&dvc.w) + ws.v;
                        let wsp = vb.w.cross(&sp);
                        let dpd_q = dv.v + wsp;
                        let dpdd_q = da_p + ab.w.cross(&sp) + dv.w.cross(&vp) + vb.w.cross(&dpd_q);
                        let dpdd_v = dav_p + sh.w.cross(&vp) + wsp;
                        let q_row = (dpdd_q + dpd_q * kd + sp * kp) * sg;
                        let v_row = (dpdd_v + sp * kd) * sg;
                        for t in 0..3 {
                            w.dac_dq[(r0 + t) * nv + x] += q_row[t];
                            w.dac_dv[(r0 + t) * nv + x] += v_row[t];
                        }
                    }
                    i = lam;
                    continue;
                }
                for x in jt.idx_v..jt.idx_v + jt.nv() {
                    let s = data.s_world[x];
                    let dv = s.cross(&(vb - wv));
                    let da = s.cross(&(ab - wa)) + wv.cross(&s).cross(&(vb - wv));
                    let dav = s.cross(&(vb - vc)) + wv.cross(&s);
                    let sp = at(&s, &p);
                    let lin_q = at(&da, &p) + ab.w.cross(&sp);
                    let vlin_q = at(&dv, &p) + vb.w.cross(&sp);
                    let de = if kp != 0.0 {
                        let xi = om.inv_act_motion(&s);
                        let d = jlog6_times(&el, &xi);
                        Motion { w: s.w.cross(&ew.w) + om.rot.mul_vec(&d.w), v: s.w.cross(&ew.v) + om.rot.mul_vec(&d.v) }
                    } else {
                        Motion::ZERO
                    };
                    let q_ang = da.w + dv.w * kd + de.w * kp;
                    let q_lin = lin_q + vlin_q * kd + de.v * kp;
                    let v_ang = dav.w + s.w * kd;
                    let v_lin = at(&dav, &p) + sp * kd;
                    for t in 0..3 {
                        w.dac_dq[(r0 + t) * nv + x] += q_ang[t];
                        w.dac_dq[(r0 + 3 + t) * nv + x] += q_lin[t];
                        w.dac_dv[(r0 + t) * nv + x] += v_ang[t];
                        w.dac_dv[(r0 + 3 + t) * nv + x] += v_lin[t];
                    }
                }
                i = lam;
            }
        }
    }
}

/// The motion `x` (given at the world origin) at the world point p: `[x_ω; x_v + x_ω × p]`.
#[inline(always)]
fn shift(x: &Motion, p: &Vec3) -> Motion {
    Motion { w: x.w, v: at(x, p) }
}

/// `G⁻¹ = C⁻ᵀ C⁻¹` (m × m) into `ginv`, from the factor of `factor_delassus` (`1 / C_ii` on its
/// diagonal): the inverse of C by forward substitution, then the product.
fn delassus_inverse(chol: &[f64], m: usize, ginv: &mut [f64]) {
    // L = C⁻¹ (lower triangular) into the lower triangle of ginv, row by row
    ginv.fill(0.0);
    for i in 0..m {
        let d = chol[i * m + i];
        for j in 0..i {
            let mut s = 0.0;
            for k in j..i {
                s -= chol[i * m + k] * ginv[k * m + j];
            }
            ginv[i * m + j] = s * d;
        }
        ginv[i * m + i] = d;
    }
    // G⁻¹ = Lᵀ L, symmetric: (Lᵀ L)_ij = Σ_{k ≥ max(i, j)} L_ki L_kj, into the upper triangle
    // (which L leaves zero), then mirrored
    for i in 0..m {
        for j in i..m {
            let mut s = 0.0;
            for k in j..m {
                s += ginv[k * m + i] * ginv[k * m + j];
            }
            if j > i {
                ginv[i * m + j] = s;
            } else {
                ginv[i * m + i] = s; // (L_ii is read last by row i's own products: k ≥ i)
            }
        }
    }
    for i in 0..m {
        for j in 0..i {
            ginv[i * m + j] = ginv[j * m + i];
        }
    }
}

/// `out = G⁻¹ x` (x, out m × nv; out zero on entry).
#[inline(always)]
fn ginv_product(ginv: &[f64], m: usize, nv: usize, x: &mut [f64], out: &mut [f64]) {
    gemm_add(out, nv, m, nv, m, Strided { data: ginv, si: m, sr: 1 }, x, |r| r * nv);
}
avx2_twin!(ginv_product_avx2, ginv_product(ginv: &[f64], m: usize, nv: usize, x: &mut [f64], out: &mut [f64]));

/// Solves `G X = B` in place for the three m × nv matrices B in `cd.deriv.dlambda_dq`,
/// `dlambda_dv` and `dlambda_dtau`: with the Cholesky factor (operations on whole rows), or with mu > 0 by the proximal iterations `(G + mu I) X_{k+1} = B + mu X_k` until
/// `‖G X − B‖ ≤ tolerance · (1 + ‖B‖)` (max norms) for each.
fn solve_delassus_matrices(cd: &mut ConstraintData, settings: &ProximalSettings) -> Result<()> {
    let (nv, m) = (cd.nv, cd.rows());
    let w = &mut cd.deriv;
    let chol = &cd.chol;
    if settings.mu == 0.0 {
        // G⁻¹ = C⁻ᵀ C⁻¹ from the factor, then X = G⁻¹ B as products
        delassus_inverse(chol, m, &mut w.ginv);
        for x in [&mut w.dlambda_dq, &mut w.dlambda_dv, &mut w.dlambda_dtau] {
            w.prox.fill(0.0);
            dispatch_avx2!(ginv_product, ginv_product_avx2(&w.ginv, m, nv, x, &mut w.prox));
            std::mem::swap(x, &mut w.prox);
        }
        return Ok(());
    }
    let terms = &mut w.terms;
    let mut solve = |x: &mut [f64]| dispatch_avx2!(solve_rows, solve_rows_avx2(chol, m, nv, x, terms));
    // proximal iterations, one matrix at a time: prox holds B, the matrix the iterate
    let mu = settings.mu;
    for which in 0..3 {
        let b = match which {
            0 => &mut w.dlambda_dq,
            1 => &mut w.dlambda_dv,
            _ => &mut w.dlambda_dtau,
        };
        w.prox.copy_from_slice(b);
        let bnorm = w.prox.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let bound = settings.tolerance * (1.0 + bnorm);
        b.fill(0.0);
        let mut residual = f64::INFINITY;
        let mut done = false;
        for _ in 0..settings.max_iter {
            for (x, r) in b.iter_mut().zip(&w.prox) {
                *x = r + mu * *x;
            }
            solve(b);
            // ‖G X − B‖
            residual = 0.0;
            for i in 0..m {
                for c2 in 0..nv {
                    let mut s = -w.prox[i * nv + c2];
                    for j in 0..m {
                        s += cd.g[i * m + j] * b[j * nv + c2];
                    }
                    residual = residual.max(s.abs());
                }
            }
            if residual <= bound || !residual.is_finite() {
                done = residual <= bound;
                break;
            }
        }
        if !done {
            let name = ["dlambda_dq", "dlambda_dv", "dlambda_dtau"][which];
            return Err(Error::InvalidArgument {
                argument: "constraints".into(),
                message: format!(
                    "the proximal iterations (mu = {mu:e}) for {name} did not converge in {} iterations (residual {residual:e}, tolerance {bound:e}): the constraints may be conflicting, or raise max_iter",
                    settings.max_iter
                ),
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::simd4::tests::{avx2, same_bits};

    /// The row solves: the portable build and the AVX2 one give the same bits, and solve G X = B.
    #[test]
    fn solve_rows_portable_and_avx2_agree_bit_for_bit() {
        let mut rng = crate::Rng::new(9);
        for (m, nv) in [(3, 7), (6, 18), (12, 50), (13, 5)] {
            // G = A Aᵀ + I, its factor as factor_delassus leaves it (1 / C_ii on the diagonal)
            let a: Vec<f64> = (0..m * m).map(|_| rng.range(-1.0, 1.0)).collect();
            let g: Vec<f64> = (0..m * m).map(|i| (0..m).map(|k| a[(i / m) * m + k] * a[(i % m) * m + k]).sum::<f64>() + if i / m == i % m { 1.0 } else { 0.0 }).collect();
            let mut c = vec![0.0; m * m];
            for i in 0..m {
                for j in 0..=i {
                    let s = g[i * m + j] - (0..j).map(|k| c[i * m + k] * c[j * m + k]).sum::<f64>();
                    if i == j {
                        c[i * m + i] = s.sqrt();
                    } else {
                        c[i * m + j] = s / c[j * m + j];
                    }
                }
            }
            for i in 0..m {
                c[i * m + i] = 1.0 / c[i * m + i];
            }
            let b: Vec<f64> = (0..m * nv).map(|_| rng.range(-2.0, 2.0)).collect();
            let mut terms = Vec::with_capacity(m);
            let mut x = b.clone();
            solve_rows(&c, m, nv, &mut x, &mut terms);
            for i in 0..m {
                for col in 0..nv {
                    let gx: f64 = (0..m).map(|k| g[i * m + k] * x[k * nv + col]).sum();
                    assert!((gx - b[i * nv + col]).abs() < 1e-10, "m {m}, nv {nv}: (G X − B)[{i}, {col}]");
                }
            }
            #[cfg(target_arch = "x86_64")]
            if avx2() {
                let mut y = b.clone();
                // SAFETY: the processor has AVX2 (checked).
                unsafe { solve_rows_avx2(&c, m, nv, &mut y, &mut terms) };
                assert!(same_bits(&x, &y), "m {m}, nv {nv}");
            }
        }
    }
}
