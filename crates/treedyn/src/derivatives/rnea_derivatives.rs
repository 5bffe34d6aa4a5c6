//! Analytical derivatives of the Recursive Newton-Euler Algorithm: `∂τ/∂q`, `∂τ/∂v` and
//! `∂τ/∂a = M(q)` of `τ = RNEA(q, v, a, f_ext)` in one O(n²) recursion, after Carpentier & Mansard,
//! "Analytical Derivatives of Rigid Body Dynamics Algorithms" (RSS 2018), derived here in our
//! conventions.
//!
//! **Frame.** Every spatial quantity of the recursion is expressed in one inertial frame `R`: the
//! frame that coincides with body 1 at the given q (frozen; for a floating base, the base frame).
//! Any inertial frame gives the same joint-space result; this one keeps lever arms short wherever the
//! robot stands in the world. Gravity enters as `a_0 = [0; −Rᵀg]`.
//!
//! **Tangent space.** Joint k's coordinates are perturbed by `q ⊕ δ` (`configuration::integrate`),
//! which moves joint k's child frame by `exp(S_k δ)` on its right for every joint type (for the
//! free-flyer: the base twist `[δθ; δp]` in the base frame; for a ball joint: the rotation vector
//! `δθ` in the child frame). Expressed in `R`, the whole subtree of joint k then moves rigidly by
//! the twist `S_k δ`.
//!
//! **Equations** (`×`, `×*` motion and force cross products; λ the parent body of k's joint; all
//! in `R`). Forward: `v_i = v_λ + S_i q̇_i`, `a_i = a_λ + S_i q̈_i + v_i × S_i q̇_i`,
//! `f_i = I_i a_i + v_i ×* I_i v_i − f_ext,i`, and per coordinate k
//! `Ψ̇_k = v_λ × S_k`, `Ψ̈_k = a_λ × S_k + v_λ × Ψ̇_k`, `β_k = (v_λ + v_i) × S_k`, so that for i in
//! the subtree `∂v_i/∂q_k = S_k × v_i + Ψ̇_k`, `∂a_i/∂q_k = S_k × a_i + Ψ̈_k + Ψ̇_k × v_i`,
//! `∂v_i/∂q̇_k = S_k`, `∂a_i/∂q̇_k = S_k × v_i + β_k`. With the composite inertia `I^C_i`, the
//! composite `B^C_i = Σ B_j` of the Coriolis matrix (`B = ½[(v×*) I + (I v)×̄* − I (v×)]`, see
//! [`crate::algorithms::coriolis`]) and the subtree wrench `F_i = Σ f_j`, the covariant terms cancel against
//! `∂S_r/∂q_k = S_k × S_r` and
//! - for a coordinate r of a body in the subtree of k's joint (k's own joint included):
//!   `∂τ_r/∂q_k = S_rᵀ(I^C Ψ̈_k + 2B^C Ψ̇_k)`, `∂τ_r/∂q̇_k = S_rᵀ(I^C β_k + 2B^C S_k)`,
//!   `M_rk = S_rᵀ I^C S_k`, with the composites of r's body;
//! - for a coordinate r of a strict ancestor: `∂τ_r/∂q_k = S_rᵀ(S_k ×* F + I^C Ψ̈_k + 2B^C Ψ̇_k)`,
//!   `∂τ_r/∂q̇_k = S_rᵀ(I^C β_k + 2B^C S_k)`, `M_rk = S_rᵀ I^C S_k`, with the composites of k's body;
//! - zero elsewhere. The armature adds `armature_k` to `M_kk` (RNEA's `armature_k q̈_k`) and nothing
//!   to the other two.
//!
//! External wrenches `f_ext` are attached to their bodies (constant in the body frame, as in
//! [`crate::rnea_ext`]), so they turn with the subtree under a change of q.
//!
//! **Mimic joints.** With `τ = Gᵀ τ_tree(G q + o, G v, G a)` ([`crate::model::mimic`]) and every
//! mimic coordinate a scalar (its tangent perturbation is the coordinate itself), the chain rule
//! gives `∂τ/∂q = Gᵀ (∂τ_tree/∂q_tree) G`, `∂τ/∂v = Gᵀ (∂τ_tree/∂v_tree) G` and
//! `M = Gᵀ M_tree G + diag(armature)`, from the recursion on the tree.

use crate::algorithms::coriolis::CoriolisBlock;
use crate::model::data::Data;
use crate::algorithms::kinematics::joint_placements;
use crate::error::{check_len, finite_result, Result};
use crate::model::{Model, NO_PARENT};
use crate::spatial::{Force, Inertia, Motion, Transform, Vec3};

/// Scratch of [`rnea_derivatives`], per body and per coordinate, in the frame `R` of the module
/// documentation.
#[derive(Clone, Debug)]
pub(crate) struct DerivativeWork {
    /// Placement of each body in `R`.
    o_m: Vec<Transform>,
    /// Velocities `v_i` per body.
    v: Vec<Motion>,
    /// Accelerations `a_i` per body (gravity included).
    a: Vec<Motion>,
    /// Body wrenches `f_i`, then subtree wrenches `F_i`, per body.
    f: Vec<Force>,
    /// Composite inertias `I^C_i` per body.
    ic: Vec<Inertia>,
    /// Composite Coriolis blocks `B^C_i` per body.
    bc: Vec<CoriolisBlock>,
    /// Motion subspace columns `S_k` per coordinate.
    s: Vec<Motion>,
    /// `Ψ̇_k` per coordinate.
    psid: Vec<Motion>,
    /// `Ψ̈_k` per coordinate.
    psidd: Vec<Motion>,
    /// `β_k` per coordinate.
    beta: Vec<Motion>,
    /// `I^C S_k` (composite of k's body) per coordinate.
    ics: Vec<Force>,
    /// The moment of `2 B^Cᵀ S_k` (composite of k's body) per coordinate (its force is zero, see
    /// [`CoriolisBlock`]).
    bts: Vec<Vec3>,
}

impl DerivativeWork {
    pub(crate) fn new(model: &Model) -> DerivativeWork {
        let (nb, nv) = (model.n_bodies(), model.nv_tree);
        DerivativeWork {
            o_m: vec![Transform::IDENTITY; nb],
            v: vec![Motion::ZERO; nb],
            a: vec![Motion::ZERO; nb],
            f: vec![Force::ZERO; nb],
            ic: vec![Inertia::ZERO; nb],
            bc: vec![CoriolisBlock::ZERO; nb],
            s: vec![Motion::ZERO; nv],
            psid: vec![Motion::ZERO; nv],
            psidd: vec![Motion::ZERO; nv],
            beta: vec![Motion::ZERO; nv],
            ics: vec![Force::ZERO; nv],
            bts: vec![Vec3::ZERO; nv],
        }
    }
}

/// The derivatives of inverse dynamics `τ = RNEA(q, v, a, f_ext)` at q (nq), v (nv), a (nv), with
/// optional external wrenches `f_ext` (`n_bodies` entries, each `[n; f]` acting on the body, in the
/// body frame, as [`crate::rnea_ext`]): returns `(∂τ/∂q, ∂τ/∂v, ∂τ/∂a)`, each nv × nv row-major
/// (row: τ coordinate, column: the coordinate differentiated), written into `data.dtau_dq`,
/// `data.dtau_dv` and `data.m`. `∂τ/∂q` is taken along the tangent perturbations
/// `q ⊕ δ = configuration::integrate(q, δ, 1)`, `δ ∈ ℝ^nv`. `∂τ/∂a` is the mass matrix M(q) with
/// the armature, both triangles filled (what [`crate::crba()`] computes, to rounding). τ itself
/// goes into `data.tau`.
///
/// This M comes out of the derivative recursion, in the frame `R` of the module documentation. To
/// invert M, prefer [`crate::crba()`]'s (body frames) or [`crate::inverse_mass_matrix`]: both
/// agree with Pinocchio's M to ~1e-16, but on an ill-conditioned humanoid the inverse of this one
/// lies further from the inverse of Pinocchio's (talos_full, 20 random states: up to 4.6e4 times
/// the error of the inverse of CRBA's M), as the entries of light distal bodies are sums of terms
/// with lever arms from `R`'s origin.
pub fn rnea_derivatives<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<(&'d [f64], &'d [f64], &'d [f64])> {
    data.with_buffers(|d| [&mut d.dtau_dq, &mut d.dtau_dv, &mut d.m], |d, [dq, dv, m]| rnea_derivatives_into(model, d, q, v, a, f_ext, dq, dv, m))?;
    Ok((&data.dtau_dq, &data.dtau_dv, &data.m))
}

/// [`rnea_derivatives`] with the three results written into the caller's `dtau_dq`, `dtau_dv` and
/// `m` (each nv × nv, row-major) instead of `data`, which holds the workspace (and τ in
/// `data.tau`). For results that go straight into preallocated arrays (an optimiser's, numpy's),
/// without a copy.
#[allow(clippy::too_many_arguments)]
pub fn rnea_derivatives_into(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    f_ext: Option<&[Force]>,
    dtau_dq: &mut [f64],
    dtau_dv: &mut [f64],
    m: &mut [f64],
) -> Result<()> {
    model.check_dynamics_args(q, v, "a", a, f_ext)?;
    let n2 = model.nv * model.nv;
    check_len("dtau_dq", dtau_dq.len(), n2)?;
    check_len("dtau_dv", dtau_dv.len(), n2)?;
    check_len("M", m.len(), n2)?;
    match model.coupling.as_deref() {
        None => {
            joint_placements(model, data, q);
            rnea_derivatives_pass(model, data, v, a, f_ext, DerivOut { dq: dtau_dq, dv: dtau_dv, m: Some(m), tau: true });
        }
        Some(c) => derivatives_coupled(model, c, data, q, Some(v), Some(a), f_ext, DerivOut { dq: dtau_dq, dv: dtau_dv, m: Some(m), tau: true }),
    }
    finite_result("dtau_dq", dtau_dq)?;
    finite_result("dtau_dv", dtau_dv)?;
    finite_result("M", m)?;
    Ok(())
}

/// `∂g/∂q` (nv × nv, row-major) of the gravity torques `g(q) = RNEA(q, 0, 0)`, along
/// `integrate(q, δ)`, into `data.dtau_dq` (the RNEA derivatives at zero velocity and acceleration;
/// `data.m` gets M(q)). Singular along a free-flyer's translations (gravity is uniform).
pub fn gravity_derivatives<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    if let Some(c) = model.coupling.as_deref() {
        data.with_buffers(|d| [&mut d.dtau_dq, &mut d.dtau_dv, &mut d.m], |d, [dq, dv, m]| {
            derivatives_coupled(model, c, d, q, None, None, None, DerivOut { dq, dv, m: Some(m), tau: true });
        });
        return finite_result("dg_dq", &data.dtau_dq);
    }
    joint_placements(model, data, q);
    data.with_buffers(|d| [&mut d.dtau_dq, &mut d.dtau_dv, &mut d.m, &mut d.tmp_v], |d, [dq, dv, m, zero]| {
        zero.fill(0.0);
        rnea_derivatives_pass(model, d, zero, zero, None, DerivOut { dq, dv, m: Some(m), tau: true });
    });
    finite_result("dg_dq", &data.dtau_dq)
}

/// The RNEA derivatives of a model with mimic joints at the model's (q, v, a) (`None`: zero;
/// arguments checked): the recursion on the tree at `(G q + o, G v, G a)`, then `Gᵀ D G` of each
/// derivative D into `out` (nv × nv), M with the armature, and with `out.tau` τ into `data.tau`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn derivatives_coupled(
    model: &Model,
    c: &crate::model::mimic::Coupling,
    data: &mut Data,
    q: &[f64],
    v: Option<&[f64]>,
    a: Option<&[f64]>,
    f_ext: Option<&[Force]>,
    out: DerivOut<'_>,
) {
    let DerivOut { dq, dv, m, tau } = out;
    data.on_tree(|d, t| {
        c.tree_configuration(q, &mut t.q);
        match v {
            Some(v) => c.tree_velocity(v, &mut t.v),
            None => t.v.fill(0.0),
        }
        match a {
            Some(a) => c.tree_velocity(a, &mut t.a),
            None => t.a.fill(0.0),
        }
        joint_placements(model, d, &t.q);
        // the tree's M goes into its own buffer (traded into d.m), with its structural zeros kept
        let mut m_tree = std::mem::take(&mut d.m);
        let m_out = if m.is_some() { Some(&mut m_tree[..]) } else { None };
        rnea_derivatives_pass(model, d, &t.v, &t.a, f_ext, DerivOut { dq: &mut t.dtau_dq, dv: &mut t.dtau_dv, m: m_out, tau });
        c.reduce_matrix(&t.dtau_dq, dq);
        c.reduce_matrix(&t.dtau_dv, dv);
        if let Some(m) = m {
            crate::algorithms::crba::reduce_mass_matrix(model, c, &m_tree, m);
        }
        d.m = m_tree;
        if tau {
            c.reduce_forces(&d.tau, &mut t.tau);
            if let Some(a) = a {
                for (k, x) in t.tau.iter_mut().enumerate() {
                    *x += model.armature[k] * a[k];
                }
            }
        }
    });
}

/// Where [`rnea_derivatives_pass`] writes: `∂τ/∂q`, `∂τ/∂v`, when given M (each nv × nv), and
/// when `tau` τ (into `data.tau`).
pub(crate) struct DerivOut<'a> {
    pub dq: &'a mut [f64],
    pub dv: &'a mut [f64],
    pub m: Option<&'a mut [f64]>,
    pub tau: bool,
}

/// The recursion of [`rnea_derivatives`] on the tree, on the joint placements already in
/// `data.x_up` (v, a: nv_tree), into `out` (nv_tree² each; M only when `out.m` is given, τ into
/// `data.tau` only when `out.tau`).
pub(crate) fn rnea_derivatives_pass(model: &Model, data: &mut Data, v: &[f64], a: &[f64], f_ext: Option<&[Force]>, out: DerivOut<'_>) {
    let nb = model.n_bodies();
    let nv = model.nv_tree;
    let armature = model.tree_armature();
    let DerivOut { dq: dtau_dq, dv: dtau_dv, m: mut m_out, tau } = out;
    dtau_dq.fill(0.0);
    dtau_dv.fill(0.0);
    if let Some(m) = m_out.as_deref_mut() {
        m.fill(0.0);
    }
    if nb < 2 {
        return;
    }
    let w = &mut data.deriv;
    // the frame R: body 1's placement at q
    let r_inv = data.x_up[1].inverse();
    w.o_m[0] = r_inv;
    w.v[0] = Motion::ZERO;
    w.a[0] = Motion { w: Vec3::ZERO, v: -data.x_up[1].rot.tr_mul_vec(&model.gravity) };
    // forward pass: placements in R, v_i, a_i, S_k, Ψ̇_k, Ψ̈_k, β_k, inertias I_i, wrenches f_i, B_i
    for i in 1..nb {
        let j = &model.joints[i];
        let p = model.parent[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        w.o_m[i] = if i == 1 { Transform::IDENTITY } else { w.o_m[p].compose(&data.x_up[i]) };
        let o = w.o_m[i];
        let (vp, ap) = (w.v[p], w.a[p]);
        let mut vj = Motion::ZERO;
        let mut aj = Motion::ZERO;
        for k in iv..iv + nvj {
            // S_k in R
            let s = j.model.s_column_in(k - iv, &o);
            w.s[k] = s;
            let psid = vp.cross(&s);
            w.psid[k] = psid;
            w.psidd[k] = ap.cross(&s) + vp.cross(&psid);
            vj += s * v[k];
            aj += s * a[k];
        }
        let vi = vp + vj;
        w.v[i] = vi;
        if nvj == 1 {
            // one axis S: v_i × S q̇ = v_λ × S q̇ = Ψ̇ q̇ and β = (v_λ + v_i) × S = 2 Ψ̇ (S × S = 0)
            w.a[i] = ap + aj + w.psid[iv] * v[iv];
            w.beta[iv] = w.psid[iv] * 2.0;
        } else {
            w.a[i] = ap + aj + vi.cross(&vj);
            let vsum = vp + vi;
            for k in iv..iv + nvj {
                w.beta[k] = vsum.cross(&w.s[k]);
            }
        }
        let inertia = model.inertias[i].act(&o);
        let momentum = inertia.mul_motion(&vi);
        let mut f = inertia.mul_motion(&w.a[i]) + vi.cross_force(&momentum);
        if let Some(fe) = f_ext {
            f -= o.act_force(&fe[i]);
        }
        w.f[i] = f;
        w.ic[i] = inertia;
        w.bc[i] = CoriolisBlock::with_momentum(&inertia, &vi, &momentum);
    }
    // backward pass: composites I^C, B^C, F over each subtree, then the rows of the subtree
    // coordinates and of the ancestors
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let end = iv + model.subtree_size[iv];
        let (ic, fi) = (w.ic[i], w.f[i]);
        let bc = w.bc[i];
        for k in iv..iv + nvj {
            w.ics[k] = ic.mul_motion(&w.s[k]);
            w.bts[k] = bc.tr_mul_motion(&w.s[k]).n * 2.0; // (its linear part is zero)
            if tau {
                data.tau[k] = w.s[k].dot(&fi) + armature[k] * a[k];
            }
        }
        for k in iv..iv + nvj {
            let (s, psid, psidd, beta) = (w.s[k], w.psid[k], w.psidd[k], w.beta[k]);
            // rows r of the subtree (k's own joint included): composites of r's body
            for r in iv..end {
                let (icr, btr) = (w.ics[r], w.bts[r]);
                dtau_dq[r * nv + k] = psidd.dot(&icr) + psid.w.dot(&btr);
                dtau_dv[r * nv + k] = beta.dot(&icr) + s.w.dot(&btr);
                if let Some(mo) = m_out.as_deref_mut() {
                    let m = s.dot(&icr);
                    mo[r * nv + k] = m;
                    mo[k * nv + r] = m;
                }
            }
            // rows r of the strict ancestors: composites of k's body
            let phi = s.cross_force(&fi) + ic.mul_motion(&psidd) + bc.mul_motion(&psid) * 2.0;
            let chi = ic.mul_motion(&beta) + bc.mul_motion(&s) * 2.0;
            let ick = w.ics[k];
            let mut r = model.parent_dof[iv];
            while r != NO_PARENT {
                let sr = w.s[r];
                dtau_dq[r * nv + k] = sr.dot(&phi);
                dtau_dv[r * nv + k] = sr.dot(&chi);
                if let Some(mo) = m_out.as_deref_mut() {
                    let m = sr.dot(&ick);
                    mo[r * nv + k] = m;
                    mo[k * nv + r] = m;
                }
                r = model.parent_dof[r];
            }
            if let Some(mo) = m_out.as_deref_mut() {
                mo[k * nv + k] += armature[k];
            }
        }
        let p = model.parent[i];
        if p > 0 {
            w.ic[p] += ic;
            w.bc[p] += bc;
            w.f[p] += fi;
        }
    }
}
