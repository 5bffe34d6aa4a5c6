//! Centroidal dynamics: the centre-of-mass Jacobian, the centroidal momentum matrix `A_G`
//! (Orin, Goswami & Lee 2013), the centroidal momentum `h_G = A_G q̇`, its time derivative
//! `Ȧ_G` (so that `ḣ_G = A_G q̈ + Ȧ_G q̇`) and the locked (composite) inertia at the CoM.
//!
//! Everything is about the centre of mass `c` of the bodies that joints move, in world-aligned
//! axes, rows `[angular; linear]`: body 0 (the world, or the root link of a fixed-base robot with
//! the links welded to it) moves with nothing and is left out, as Pinocchio leaves it out.
//! ([`crate::center_of_mass`] counts it; the two agree for a floating base or a massless root.)
//!
//! `A_G` alone (and `∂c/∂q`, its linear rows over the mass) comes from the composite inertias `Y_i`
//! in body frames (CRBA's backward pass): column k of joint i is `⁰X_i* (Y_i S_k)` moved to the
//! CoM. `h_G` alone: the body velocities forward, the subtrees' momenta backward (body frames). With q̇ (`Ȧ_G`, `∂h_G/∂q`) the passes are
//! in the world frame (`⁰I_i` body i's inertia in the world, `S⁰_k` the world axis of coordinate
//! k, spatial at the world origin):
//! - forward: `⁰I_i = ⁰X_i* I_i ⁱX_0`; with q̇ the world velocities `⁰V_i = ⁰V_λ(i) + Σ S⁰_k q̇_k`,
//!   the momenta `⁰h_i = ⁰I_i ⁰V_i` and the rates `d⁰I_i/dt = ⁰V_i ×* ⁰I_i − ⁰I_i ⁰V_i ×`;
//! - backward: subtree sums `Y_i = Σ ⁰I_j`, `H_i = Σ ⁰h_j`, `Ẏ_i = Σ d⁰I_j/dt` (j in the subtree
//!   of i), their totals at body 0;
//! - per coordinate k of joint i: the column at the world origin `F_k = Y_i S⁰_k`, moved to the CoM
//!   (`n_G = n − c × f`): `A_G[:, k]`; its rate `Ẏ_i S⁰_k + Y_i (⁰V_i × S⁰_k)`, moved to the CoM,
//!   less `ċ × f_k` from the moving CoM: `Ȧ_G[:, k]`.
//!
//! With mimic joints the tree's matrices at `(G q + o, G q̇)` times G ([`crate::model::mimic`]).

use crate::algorithms::jacobian::world_axes;
use crate::algorithms::kinematics::{body_velocities, forward_kinematics_unchecked};
use crate::error::{finite_result, Result};
use crate::model::data::Data;
use crate::model::{Coupling, Model};
use crate::spatial::{Force, Inertia, Mat3, Motion, Vec3};

/// The centroidal quantities, written by the functions of this module into `Data::centroidal`.
/// Matrices are row-major with the model's nv columns.
#[derive(Clone, Debug, Default)]
pub struct Centroidal {
    /// Mass of the moving bodies (kg).
    pub mass: f64,
    /// Their centre of mass in the world (m); the origin when they are massless.
    pub com: Vec3,
    /// Velocity of the CoM in the world (m/s), written with a velocity.
    pub com_velocity: Vec3,
    /// `∂c/∂q` (3 × nv), by [`com_jacobian`].
    pub com_jacobian: Vec<f64>,
    /// `A_G` (6 × nv, rows [angular; linear], about the CoM, world axes).
    pub ag: Vec<f64>,
    /// `Ȧ_G` (6 × nv), by [`centroidal_momentum_matrix_derivative`].
    pub dag: Vec<f64>,
    /// `h_G = A_G q̇` ([angular; linear] about the CoM, world axes).
    pub hg: Force,
    /// The locked inertia at the CoM in world axes (`h = 0`: mass and rotational inertia about the
    /// CoM of the whole robot frozen in its configuration).
    pub ig: Inertia,
    /// `∂h_G/∂q` (6 × nv), by [`crate::centroidal_momentum_derivatives`].
    pub dhg_dq: Vec<f64>,
    /// Subtree sums of the world inertias `Y_i`, per body (body 0: the total).
    pub(crate) oy: Vec<Inertia>,
    /// Subtree sums of their rates `Ẏ_i` (mass 0), per body.
    pub(crate) doy: Vec<Inertia>,
    /// World velocities `⁰V_i`, per body.
    pub(crate) ov: Vec<Motion>,
    /// Subtree sums of the world momenta `H_i` (about the world origin), per body.
    pub(crate) oh: Vec<Force>,
    /// The children's terms of the subtree masses and first moments `[m, h]` in body frames, per
    /// body (the CoM Jacobian's; zero but at the parents of children other than their first).
    pub(crate) mh: Vec<[f64; 4]>,
    /// The same for the composite inertias of `A_G` (body frames).
    pub(crate) acc: Vec<Inertia>,
    /// The same for the subtree momenta of `h_G` (body frames).
    pub(crate) hacc: Vec<Force>,
    /// The tree's matrices (nv_tree columns) of a model with mimic joints for the passes with a
    /// velocity: `ag`, `dag`, `dhg_dq` in that order (empty otherwise; `∂c/∂q` and `A_G` alone are
    /// reduced as their columns are written).
    pub(crate) tree: [Vec<f64>; 3],
}

impl Centroidal {
    /// Buffers for `model`.
    pub fn new(model: &Model) -> Centroidal {
        let (nb, nv, nt) = (model.n_bodies(), model.nv, model.nv_tree);
        let tree = |rows: usize| if model.coupling.is_some() { vec![0.0; rows * nt] } else { Vec::new() };
        Centroidal {
            com_jacobian: vec![0.0; 3 * nv],
            ag: vec![0.0; 6 * nv],
            dag: vec![0.0; 6 * nv],
            dhg_dq: vec![0.0; 6 * nv],
            oy: vec![Inertia::ZERO; nb],
            doy: vec![Inertia::ZERO; nb],
            ov: vec![Motion::ZERO; nb],
            oh: vec![Force::ZERO; nb],
            mh: vec![[0.0; 4]; nb],
            acc: vec![Inertia::ZERO; nb],
            hacc: vec![Force::ZERO; nb],
            tree: [tree(6), tree(6), tree(6)],
            ..Default::default()
        }
    }
}

/// What a pass computes.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Want {
    /// Mass, CoM and `∂c/∂q`.
    ComJacobian,
    /// Mass, CoM, `A_G`, the locked inertia.
    Map,
    /// Mass, CoM, its velocity and `h_G` (no matrix).
    Momentum,
    /// `Momentum` and `Ȧ_G`.
    MapDerivative,
    /// `Momentum` and `∂h_G/∂q`.
    MomentumDerivatives,
}

/// Runs the passes for `want` at the model's (q, q̇) (checked by the caller) into
/// `data.centroidal`: on the tree directly, or for a model with mimic joints on the tree at
/// `(G q + o, G q̇)` with the matrices reduced by G.
pub(crate) fn centroidal_pass(model: &Model, data: &mut Data, q: &[f64], v: Option<&[f64]>, want: Want) {
    if matches!(want, Want::ComJacobian | Want::Map) {
        // only the matrices and the composites' buffers taken out of `data.centroidal` (moving the
        // whole struct out and back costs as much as a small model's columns)
        let com_only = want == Want::ComJacobian;
        let w = &mut data.centroidal;
        let mut out = std::mem::take(out_slot(w, com_only));
        let (mut mh, mut acc) = (std::mem::take(&mut w.mh), std::mem::take(&mut w.acc));
        let r = match model.coupling.as_deref() {
            None => body_frame_pass(model, data, q, &mut out, (&mut mh, &mut acc), com_only, None),
            Some(c) => data.on_tree(|d, t| {
                c.tree_configuration(q, &mut t.q);
                body_frame_pass(model, d, &t.q, &mut out, (&mut mh, &mut acc), com_only, Some(c))
            }),
        };
        let w = &mut data.centroidal;
        (*out_slot(w, com_only), w.mh, w.acc) = (out, mh, acc);
        w.mass = r.mass;
        w.com = r.com;
        if let Some(i_o) = r.ig {
            w.ig = Inertia { mass: r.mass, h: Vec3::ZERO, i_o };
        }
        return;
    }
    if model.coupling.is_none() && want == Want::Momentum {
        let w = &mut data.centroidal;
        let (mut hacc, mut mh) = (std::mem::take(&mut w.hacc), std::mem::take(&mut w.mh));
        let r = momentum_pass(model, data, q, v.expect("a velocity"), &mut hacc, &mut mh);
        let w = &mut data.centroidal;
        (w.hacc, w.mh) = (hacc, mh);
        (w.mass, w.com, w.com_velocity, w.hg) = (r.mass, r.com, r.com_velocity, r.hg);
        return;
    }
    let mut w = std::mem::take(&mut data.centroidal);
    match model.coupling.as_deref() {
        None => tree_pass(model, data, &mut w, q, v, want, false),
        Some(c) => {
            data.on_tree(|d, t| {
                c.tree_configuration(q, &mut t.q);
                if let Some(v) = v {
                    c.tree_velocity(v, &mut t.v);
                }
                tree_pass(model, d, &mut w, &t.q, v.map(|_| &t.v[..]), want, true);
            });
            let [ta, tda, tdh] = &w.tree;
            match want {
                Want::ComJacobian | Want::Map | Want::Momentum => {}
                Want::MapDerivative => {
                    c.reduce_columns(6, ta, &mut w.ag);
                    c.reduce_columns(6, tda, &mut w.dag);
                }
                Want::MomentumDerivatives => {
                    c.reduce_columns(6, ta, &mut w.ag);
                    c.reduce_columns(6, tdh, &mut w.dhg_dq);
                }
            }
        }
    }
    data.centroidal = w;
}

/// `f` (a force at the world origin) about the point `c`: `[n − c × f; f]`.
#[inline(always)]
fn at(c: &Vec3, f: &Force) -> Force {
    Force { n: f.n - c.cross(&f.f), f: f.f }
}

/// Writes `f` into column `k` of the row-major `6 × nv` block `out`.
#[inline(always)]
fn put(out: &mut [f64], nv: usize, k: usize, f: &Force) {
    let a = f.to_array();
    for r in 0..6 {
        out[r * nv + k] = a[r];
    }
}

/// Column `k` of the tree's coordinates into the row-major `ROWS × nv` block `out` of the model's:
/// written into column k without a coupling, else added, times the factor of tree coordinate k,
/// into the column of the coordinate it follows (`out` zeroed before: `A_tree G` column by
/// column, without the tree's matrix).
#[inline(always)]
fn put_reduced<const ROWS: usize>(out: &mut [f64], nv: usize, coupling: Option<&Coupling>, k: usize, a: &[f64; ROWS]) {
    match coupling {
        None => (0..ROWS).for_each(|r| out[r * nv + k] = a[r]),
        Some(c) => {
            let (col, g) = (c.v_source[k], c.v_scale[k]);
            (0..ROWS).for_each(|r| out[r * nv + col] += g * a[r]);
        }
    }
}

/// The rate `d⁰I/dt = V ×* I − I V×` of a world inertia `I = (m, h, I_o)` moving with the world
/// velocity `V = [ω; u]`, `h_dot = m u + ω × h` its linear momentum: an inertia of mass 0 with
/// first moment `h_dot` and rotational part `[ω×] I_o − I_o [ω×] − (h uᵀ + u hᵀ) + 2 (u·h) 1`.
#[inline(always)]
fn inertia_rate(i: &Inertia, v: &Motion, h_dot: Vec3) -> Inertia {
    let a = v.w.skew().mul_mat(&i.i_o); // [ω×] I_o; I_o [ω×] = −([ω×] I_o)ᵀ
    let (h, u) = (i.h, v.v);
    let d = 2.0 * u.dot(&h);
    let mut r = Mat3::ZERO;
    for x in 0..3 {
        for y in 0..3 {
            r.0[x][y] = a.0[x][y] + a.0[y][x] - (h[x] * u[y] + u[x] * h[y]) + if x == y { d } else { 0.0 };
        }
    }
    Inertia { mass: 0.0, h: h_dot, i_o: r }
}

/// `h_G` alone at (q_tree, v_tree), in body frames (no world placement): the body velocities
/// forward, then the subtrees' momenta and first moments of mass backward to the world (body 0
/// is at the identity), `h_G` the total moved to the CoM.
fn momentum_pass(model: &Model, data: &mut Data, q: &[f64], v: &[f64], hacc: &mut [Force], mh: &mut [[f64; 4]]) -> Momentum {
    let nb = model.n_bodies();
    // forward pass: body velocities (the joint placements only)
    body_velocities(model, data, q, v, |_, _| {});
    // backward pass: H_λ(i) += λ(i)X_i* H_i with H_i = I_i V_i + the children's, and the first
    // moments [m, m c] likewise, summed at the roots into the world's; the children's terms in
    // registers along a chain, else through `hacc`, `mh` (zeroed at the parents of such
    // children, zero elsewhere)
    for i in 2..nb {
        let p = model.parent[i];
        if p != 0 && p != i - 1 {
            hacc[p] = Force::ZERO;
            mh[p] = [0.0; 4];
        }
    }
    let (mut h0, mut t) = (Force::ZERO, [0.0; 4]);
    let (mut carry_h, mut carry_m) = (Force::ZERO, [0.0; 4]);
    for i in (1..nb).rev() {
        let y = &model.inertias[i];
        let p = model.parent[i];
        let (sh, sm) = (hacc[i], mh[i]);
        let h = y.mul_motion(&data.v[i]) + sh + carry_h;
        let m = y.mass + sm[0] + carry_m[0];
        let c = Vec3([y.h[0] + sm[1] + carry_m[1], y.h[1] + sm[2] + carry_m[2], y.h[2] + sm[3] + carry_m[3]]);
        let x = &data.x_up[i];
        let k = model.joints[i].up_rotation;
        let hp = x.act_force_kind(&h, k);
        let cp = k.apply(&x.rot, &c) + x.trans * m;
        let d = [m, cp[0], cp[1], cp[2]];
        (carry_h, carry_m) = (Force::ZERO, [0.0; 4]);
        if p == 0 {
            h0 += hp;
            (0..4).for_each(|r| t[r] += d[r]);
        } else if p == i - 1 {
            (carry_h, carry_m) = (hp, d);
        } else {
            hacc[p] += hp;
            (0..4).for_each(|r| mh[p][r] += d[r]);
        }
    }
    let inv_m = if t[0] > 0.0 { 1.0 / t[0] } else { 0.0 };
    let com = Vec3([t[1], t[2], t[3]]) * inv_m;
    Momentum { mass: t[0], com, com_velocity: h0.f * inv_m, hg: at(&com, &h0) }
}

/// What [`momentum_pass`] finds.
struct Momentum {
    mass: f64,
    com: Vec3,
    com_velocity: Vec3,
    hg: Force,
}

/// [`momentum_pass`] with the buffers of `w`, its results into `w`.
fn momentum_into(model: &Model, data: &mut Data, w: &mut Centroidal, q: &[f64], v: &[f64]) {
    let r = momentum_pass(model, data, q, v, &mut w.hacc, &mut w.mh);
    (w.mass, w.com, w.com_velocity, w.hg) = (r.mass, r.com, r.com_velocity, r.hg);
}

/// What [`body_frame_pass`] finds besides its matrix: the mass, the CoM and (for `A_G`) the
/// locked rotational inertia about the CoM.
struct BodyFrameTotals {
    mass: f64,
    com: Vec3,
    ig: Option<Mat3>,
}

/// `∂c/∂q` or `A_G` with the locked inertia at q_tree into `out` (3 or 6 × nv: the model's
/// columns, reduced by `coupling` as they are written when the model has mimic joints), from
/// composite inertias in body frames (CRBA's backward pass with the joints' cheap rotations):
/// column k of joint i is `⁰X_i* (Y_i S_k)`, moved to the CoM. For `∂c/∂q` only the masses and
/// first moments are carried (the children's terms through `mh`, `A_G`'s through `acc`: nonzero
/// only at the parents of children other than their first) and only the linear part `R_i (m S_v
/// + S_ω × h)` is formed,
/// over the mass of the moving bodies (known ahead: it does not depend on q); `A_G`'s columns
/// first about the world origin, moved to the CoM once it is known. The composites are not kept
/// (the copy of each into `data.ycrb` went through the stack and stalled the pass).
fn body_frame_pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    out: &mut [f64],
    (mh, acc): (&mut [[f64; 4]], &mut [Inertia]),
    com_only: bool,
    coupling: Option<&Coupling>,
) -> BodyFrameTotals {
    let nb = model.n_bodies();
    let nv = model.nv;
    if coupling.is_some() {
        out.fill(0.0);
    }
    forward_kinematics_unchecked(model, data, q);
    // backward pass: Y_λ(i) += λ(i)X_i* Y_i ⁱX_λ(i), the roots' composites in the world summed,
    // and body i's columns as soon as Y_i is complete. A child's term goes to its parent in
    // registers when the parent is the body just before it (along a chain), else through memory
    // (`mh`, `acc`), read much later: a term stored and read back at once stalls the load when the
    // two are split differently into vectors. Only the slots of parents with such children are
    // zeroed first; the others stay zero (as allocated) and are read as they are.
    for i in 2..nb {
        let p = model.parent[i];
        if p != 0 && p != i - 1 {
            if com_only {
                mh[p] = [0.0; 4];
            } else {
                acc[p] = Inertia::ZERO;
            }
        }
    }
    let mut total = Inertia::ZERO;
    if com_only {
        let m_total: f64 = model.inertias[1..].iter().map(|y| y.mass).sum();
        let inv_m = if m_total > 0.0 { 1.0 / m_total } else { 0.0 };
        let (mut t, mut carry) = ([0.0; 4], [0.0; 4]);
        for i in (1..nb).rev() {
            let (a, y) = (mh[i], &model.inertias[i]);
            let m = y.mass + a[0] + carry[0];
            let h = Vec3([y.h[0] + a[1] + carry[1], y.h[1] + a[2] + carry[2], y.h[2] + a[3] + carry[3]]);
            // the linear part of Y_i S_k over the mass, in the world
            let j = &model.joints[i];
            let o = &data.o_m[i];
            for k in j.idx_v..j.idx_v + j.nv() {
                let f = match j.model.unit_column(k - j.idx_v) {
                    Some(0) => Vec3([0.0, -h[2], h[1]]),
                    Some(1) => Vec3([h[2], 0.0, -h[0]]),
                    Some(2) => Vec3([-h[1], h[0], 0.0]),
                    Some(3) => Vec3([m, 0.0, 0.0]),
                    Some(4) => Vec3([0.0, m, 0.0]),
                    Some(_) => Vec3([0.0, 0.0, m]),
                    None => {
                        let s = j.model.s_column(k - j.idx_v);
                        s.v * m + s.w.cross(&h)
                    }
                };
                put_reduced(out, nv, coupling, k, &(o.rot.mul_vec(&f) * inv_m).0);
            }
            let x = &data.x_up[i];
            let hp = j.up_rotation.apply(&x.rot, &h) + x.trans * m;
            let d = [m, hp[0], hp[1], hp[2]];
            let p = model.parent[i];
            carry = [0.0; 4];
            if p == 0 {
                (0..4).for_each(|r| t[r] += d[r]);
            } else if p == i - 1 {
                carry = d;
            } else {
                (0..4).for_each(|r| mh[p][r] += d[r]);
            }
        }
        total.mass = t[0];
        total.h = Vec3([t[1], t[2], t[3]]);
    } else {
        let mut carry = Inertia::ZERO;
        for i in (1..nb).rev() {
            let y = model.inertias[i] + acc[i] + carry;
            // body i's columns in world axes: about body i's origin (moved to the CoM below), or
            // for a model with mimic joints about the world origin (columns of several bodies
            // are summed)
            let j = &model.joints[i];
            let o = &data.o_m[i];
            for k in j.idx_v..j.idx_v + j.nv() {
                let f = match j.model.unit_column(k - j.idx_v) {
                    Some(a) => y.column(a),
                    None => y.mul_motion(&j.model.s_column(k - j.idx_v)),
                };
                let fw = match coupling {
                    None => Force { n: o.rot.mul_vec(&f.n), f: o.rot.mul_vec(&f.f) },
                    Some(_) => o.act_force(&f),
                };
                put_reduced(out, nv, coupling, k, &fw.to_array());
            }
            let yp = y.act_kind_inlined(&data.x_up[i], j.up_rotation);
            let p = model.parent[i];
            carry = Inertia::ZERO;
            if p == 0 {
                total += yp;
            } else if p == i - 1 {
                carry = yp;
            } else {
                acc[p] += yp;
            }
        }
    }
    let inv_m = if total.mass > 0.0 { 1.0 / total.mass } else { 0.0 };
    let c = total.h * inv_m;
    if com_only {
        return BodyFrameTotals { mass: total.mass, com: c, ig: None };
    }
    // the columns moved to the CoM: n_G = n + (p − c) × f, p the origin they are about (the
    // body's, or the world's)
    let (ang, lin) = out.split_at_mut(3 * nv);
    for k in 0..nv {
        let f = Vec3([lin[k], lin[nv + k], lin[2 * nv + k]]);
        let r = match coupling {
            None => data.o_m[model.v_body[k]].trans - c,
            Some(_) => -c,
        };
        let d = r.cross(&f);
        for x in 0..3 {
            ang[x * nv + k] += d[x];
        }
    }
    BodyFrameTotals { mass: total.mass, com: c, ig: Some(total.inertia_about_com()) }
}

/// The buffer of `∂c/∂q` (`com_only`) or `A_G`.
fn out_slot(w: &mut Centroidal, com_only: bool) -> &mut Vec<f64> {
    if com_only {
        &mut w.com_jacobian
    } else {
        &mut w.ag
    }
}

/// The passes on the tree at (q_tree, v_tree) into `w` (the matrices into `w.tree` when `tree`).
fn tree_pass(model: &Model, data: &mut Data, w: &mut Centroidal, q: &[f64], v: Option<&[f64]>, want: Want, tree: bool) {
    match want {
        Want::Momentum => return momentum_into(model, data, w, q, v.expect("a velocity")),
        Want::ComJacobian | Want::Map => unreachable!("centroidal_pass runs body_frame_pass for these"),
        _ => {}
    }
    let nb = model.n_bodies();
    let nv = model.nv_tree;
    forward_kinematics_unchecked(model, data, q);
    world_axes(model, data);
    // forward pass: world inertias, velocities, momenta, inertia rates
    w.ov[0] = Motion::ZERO;
    for i in 1..nb {
        let oi = model.inertias[i].act(&data.o_m[i]);
        if let Some(v) = v {
            let j = &model.joints[i];
            let mut vi = w.ov[model.parent[i]];
            for k in j.idx_v..j.idx_v + j.nv() {
                vi += data.s_world[k] * v[k];
            }
            w.ov[i] = vi;
            let h = oi.mul_motion(&vi);
            w.oh[i] = h;
            if want == Want::MapDerivative {
                w.doy[i] = inertia_rate(&oi, &vi, h.f);
            }
        }
        w.oy[i] = oi;
    }
    // backward pass: subtree sums, the totals at body 0
    w.oy[0] = Inertia::ZERO;
    w.oh[0] = Force::ZERO;
    w.doy[0] = Inertia::ZERO;
    for i in (1..nb).rev() {
        let p = model.parent[i];
        let y = w.oy[i];
        w.oy[p] += y;
        if v.is_some() {
            let h = w.oh[i];
            w.oh[p] += h;
            if want == Want::MapDerivative {
                let d = w.doy[i];
                w.doy[p] += d;
            }
        }
    }
    let total = w.oy[0];
    w.mass = total.mass;
    let inv_m = if total.mass > 0.0 { 1.0 / total.mass } else { 0.0 };
    let c = total.h * inv_m;
    w.com = c;
    w.ig = Inertia { mass: total.mass, h: Vec3::ZERO, i_o: total.inertia_about_com() };
    let h0 = w.oh[0];
    if v.is_some() {
        w.hg = at(&c, &h0);
        w.com_velocity = h0.f * inv_m;
    }
    let [ta, tda, tdh] = &mut w.tree;
    let (ag, dag, dh) = if tree { (ta, tda, tdh) } else { (&mut w.ag, &mut w.dag, &mut w.dhg_dq) };
    let vc = w.com_velocity;
    // one column per coordinate k of joint i: F_k = Y_i S⁰_k and what follows from it
    for i in 1..nb {
        let j = &model.joints[i];
        let y = &w.oy[i];
        for k in j.idx_v..j.idx_v + j.nv() {
            let s = data.s_world[k];
            let f = y.mul_motion(&s);
            put(ag, nv, k, &at(&c, &f));
            match want {
                Want::MapDerivative => {
                    // Ẏ_i S⁰_k + Y_i (⁰V_i × S⁰_k), about the moving CoM
                    let df = w.doy[i].mul_motion(&s) + y.mul_motion(&w.ov[i].cross(&s));
                    let mut d = at(&c, &df);
                    d.n -= vc.cross(&f.f);
                    put(dag, nv, k, &d);
                }
                Want::MomentumDerivatives => {
                    // coordinate k moves the subtree of i by the world twist S⁰_k:
                    // ∂H/∂q_k = S⁰_k ×* H_i + Y_i (⁰V_λ(i) × S⁰_k), and the CoM by f_k / m
                    let wp = w.ov[model.parent[i]];
                    let dho = s.cross_force(&w.oh[i]) + y.mul_motion(&wp.cross(&s));
                    let mut d = at(&c, &dho);
                    d.n -= (f.f * inv_m).cross(&h0.f);
                    put(dh, nv, k, &d);
                }
                _ => {}
            }
        }
    }
}

/// `∂c/∂q` (3 × nv, row-major) of the centre of mass `c` of the moving bodies (body 0 left out;
/// see the module documentation) at q (nq), into `data.centroidal.com_jacobian`; the mass and
/// `c` go to `data.centroidal.mass` and `.com`. Zero for massless moving bodies. Leaves the
/// placements in `data.x_up`, `data.o_m`.
pub fn com_jacobian<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    centroidal_pass(model, data, q, None, Want::ComJacobian);
    finite_result("com_jacobian", &data.centroidal.com_jacobian)
}

/// The centroidal momentum matrix `A_G` (6 × nv, row-major, rows [angular; linear] about the CoM
/// of the moving bodies, world axes) at q (nq): `h_G = A_G q̇`. Into `data.centroidal.ag`; also
/// writes the mass, the CoM and the locked inertia (`data.centroidal.ig`), and leaves the
/// placements in `data.x_up`, `data.o_m`.
pub fn centroidal_momentum_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    centroidal_pass(model, data, q, None, Want::Map);
    finite_result("A_G", &data.centroidal.ag)
}

/// The centroidal momentum `h_G` ([angular; linear] about the CoM of the moving bodies, world
/// axes) at (q (nq), q̇ (nv)): the linear part is `m ċ`. Into `data.centroidal.hg`, with the mass,
/// the CoM and its velocity (not `A_G`: a forward pass of the body velocities and a backward pass
/// of the subtrees' momenta, as Pinocchio's); also leaves the joint placements and the body
/// velocities in `data.x_up` and `data.v` (not the world placements `data.o_m`).
pub fn centroidal_momentum(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<Force> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    centroidal_pass(model, data, q, Some(v), Want::Momentum);
    finite_result("h_G", &data.centroidal.hg.to_array())?;
    Ok(data.centroidal.hg)
}

/// `Ȧ_G` (6 × nv, row-major), the time derivative of the centroidal momentum matrix at (q (nq),
/// q̇ (nv)), so that `ḣ_G = A_G q̈ + Ȧ_G q̇`. Into `data.centroidal.dag`; also writes `A_G`, `h_G`,
/// the mass, the CoM and its velocity, the locked inertia (Pinocchio's `dccrba`).
pub fn centroidal_momentum_matrix_derivative<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    centroidal_pass(model, data, q, Some(v), Want::MapDerivative);
    finite_result("A_G", &data.centroidal.ag)?;
    finite_result("dA_G/dt", &data.centroidal.dag)
}

/// The locked (composite) inertia of the whole robot frozen at q (nq): an [`Inertia`] at the CoM
/// of the moving bodies in world axes (mass, `h = 0`, rotational inertia about the CoM), as
/// Pinocchio's `ccrba` leaves in `data.Ig`. Also writes `A_G` and the CoM into `data.centroidal`.
pub fn locked_inertia(model: &Model, data: &mut Data, q: &[f64]) -> Result<Inertia> {
    model.check_q(q)?;
    centroidal_pass(model, data, q, None, Want::Map);
    let ig = data.centroidal.ig;
    finite_result("locked inertia", &[ig.mass, ig.i_o.0[0][0], ig.i_o.0[1][1], ig.i_o.0[2][2], ig.i_o.0[0][1], ig.i_o.0[0][2], ig.i_o.0[1][2]])?;
    Ok(ig)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::Mat6;

    #[test]
    fn inertia_rate_is_the_cross_product_form() {
        let mut rng = crate::Rng::new(3);
        for _ in 0..50 {
            let mut r = || rng.range(-1.0, 1.0);
            let c = Vec3([r(), r(), r()]);
            let l = Mat3([[r(), r(), r()], [r(), r(), r()], [r(), r(), r()]]);
            let i = Inertia::from_mass_com_inertia(1.0 + r().abs(), c, l.mul_mat_tr(&l));
            let v = Motion { w: Vec3([r(), r(), r()]), v: Vec3([r(), r(), r()]) };
            let got = inertia_rate(&i, &v, i.mul_motion(&v).f).matrix();
            let want = Mat6::force_cross(&v).mul_mat(&i.matrix()) + i.matrix().mul_mat(&Mat6::motion_cross(&v)) * -1.0;
            for x in 0..6 {
                for y in 0..6 {
                    assert!((got.0[x][y] - want.0[x][y]).abs() < 1e-12, "{x} {y}: {} vs {}", got.0[x][y], want.0[x][y]);
                }
            }
        }
    }
}
