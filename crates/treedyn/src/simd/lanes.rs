//! RNEA over [`LANES`] states at once, in structure-of-arrays form: every spatial quantity holds
//! one value per state in each component, so that each arithmetic step is one vector instruction
//! across the states (SIMD across states, for batched calls).
//!
//! The passes are those of [`crate::rnea()`] (forward: `V_i = X_up⁻¹ V_p + S q̇`,
//! `A_i = X_up⁻¹ A_p + S q̈ + V_i × S q̇`, `F_i = I A_i + V_i ×* I V_i`; backward: `τ_i = Sᵀ F_i`,
//! `F_p += X_up* F_i`), with the same operations in the same order per state, so that each lane's
//! result equals the single-state RNEA's bit for bit. The joint transforms are computed per state
//! (sines and cosines do not vectorise) and packed. On x86-64 an AVX2 build of the passes is chosen
//! at run time when the processor has it.
//!
//! A model with mimic joints or a planar joint is not packed: [`rnea_lanes`] and [`aba_lanes`] run the single-state
//! [`crate::rnea()`] and [`crate::aba()`] lane by lane for it (so that batched still equals single
//! bit for bit), and [`supports`] says false, so that batched callers take the single-state path.

use crate::error::{check_len, finite_result, Error, Result};
use crate::joints::JointModel;
use crate::model::Model;
use crate::spatial::{Inertia, Mat3, RotationKind, Transform, Vec3};

/// Number of states per call of [`rnea_lanes`].
pub const LANES: usize = 4;
type Lane = [f64; LANES];

/// `[f(0), f(1), f(2)]`, always inlined: `std::array::from_fn`, which the compiler may keep out of
/// line, would then run the lanes' arithmetic without the AVX2 of the passes' build.
#[inline(always)]
fn arr3<T>(f: impl Fn(usize) -> T) -> [T; 3] {
    [f(0), f(1), f(2)]
}

#[derive(Clone, Copy, Debug, Default)]
struct V3([Lane; 3]);

#[inline(always)]
fn lanes(f: impl Fn(usize) -> f64) -> Lane {
    [f(0), f(1), f(2), f(3)]
}

impl V3 {
    #[inline(always)]
    fn add(&self, o: &V3) -> V3 {
        V3(arr3(|k| lanes(|l| self.0[k][l] + o.0[k][l])))
    }
    #[inline(always)]
    fn sub(&self, o: &V3) -> V3 {
        V3(arr3(|k| lanes(|l| self.0[k][l] - o.0[k][l])))
    }
    /// `self × o`, per lane, with the operation order of `Vec3::cross`.
    #[inline(always)]
    fn cross(&self, o: &V3) -> V3 {
        let (a, b) = (&self.0, &o.0);
        V3([
            lanes(|l| a[1][l] * b[2][l] - a[2][l] * b[1][l]),
            lanes(|l| a[2][l] * b[0][l] - a[0][l] * b[2][l]),
            lanes(|l| a[0][l] * b[1][l] - a[1][l] * b[0][l]),
        ])
    }
    /// `c × self` for a constant vector c.
    #[inline(always)]
    fn const_cross(c: &Vec3, b: &V3) -> V3 {
        let (a, b) = (&c.0, &b.0);
        V3([
            lanes(|l| a[1] * b[2][l] - a[2] * b[1][l]),
            lanes(|l| a[2] * b[0][l] - a[0] * b[2][l]),
            lanes(|l| a[0] * b[1][l] - a[1] * b[0][l]),
        ])
    }
    /// `M self` for a constant matrix, with the order of `Mat3::mul_vec`.
    #[inline(always)]
    fn const_mul(m: &Mat3, v: &V3) -> V3 {
        let (m, v) = (&m.0, &v.0);
        V3(arr3(|r| lanes(|l| m[r][0] * v[0][l] + m[r][1] * v[1][l] + m[r][2] * v[2][l])))
    }
    #[inline(always)]
    fn scale(&self, s: f64) -> V3 {
        V3(arr3(|k| lanes(|l| self.0[k][l] * s)))
    }
}

/// Per-lane rigid transforms (`parent_M_child`).
#[derive(Clone, Copy, Debug, Default)]
struct XL {
    rot: [[Lane; 3]; 3],
    trans: V3,
}

impl XL {
    /// `Rᵀ v`, with the order of `Mat3::tr_mul_vec`.
    #[inline(always)]
    fn tr_mul(&self, v: &V3) -> V3 {
        let (m, v) = (&self.rot, &v.0);
        V3(arr3(|c| lanes(|l| m[0][c][l] * v[0][l] + m[1][c][l] * v[1][l] + m[2][c][l] * v[2][l])))
    }
    /// `R v`, with the order of `Mat3::mul_vec`.
    #[inline(always)]
    fn mul(&self, v: &V3) -> V3 {
        let (m, v) = (&self.rot, &v.0);
        V3(arr3(|r| lanes(|l| m[r][0][l] * v[0][l] + m[r][1][l] * v[1][l] + m[r][2][l] * v[2][l])))
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct MotionL {
    w: V3,
    v: V3,
}

#[derive(Clone, Copy, Debug, Default)]
struct ForceL {
    n: V3,
    f: V3,
}

/// `bXa m` (as `Transform::inv_act_motion`).
#[inline(always)]
fn inv_act_motion(x: &XL, m: &MotionL) -> MotionL {
    MotionL { w: x.tr_mul(&m.w), v: x.tr_mul(&m.v.sub(&x.trans.cross(&m.w))) }
}

/// `aXb* f` (as `Transform::act_force`).
#[inline(always)]
fn act_force(x: &XL, f: &ForceL) -> ForceL {
    let ff = x.mul(&f.f);
    ForceL { n: x.mul(&f.n).add(&x.trans.cross(&ff)), f: ff }
}

/// `self × m` (as `Motion::cross`).
#[inline(always)]
fn motion_cross(a: &MotionL, b: &MotionL) -> MotionL {
    MotionL { w: a.w.cross(&b.w), v: a.w.cross(&b.v).add(&a.v.cross(&b.w)) }
}

/// `m ×* f` (as `Motion::cross_force`).
#[inline(always)]
fn force_cross(m: &MotionL, f: &ForceL) -> ForceL {
    ForceL { n: m.w.cross(&f.n).add(&m.v.cross(&f.f)), f: m.w.cross(&f.f) }
}

/// `I m` for a constant inertia (as `Inertia::mul_motion`).
#[inline(always)]
fn inertia_mul(i: &Inertia, m: &MotionL) -> ForceL {
    ForceL {
        n: V3::const_mul(&i.i_o, &m.w).add(&V3::const_cross(&i.h, &m.v)),
        f: m.v.scale(i.mass).sub(&V3::const_cross(&i.h, &m.w)),
    }
}

/// `S x` for the 1-DoF, free-flyer and ball joints (as `JointModel::motion`), x holding the
/// joint's coordinates per lane.
#[inline(always)]
fn joint_motion(j: &JointModel, x: &[Lane]) -> MotionL {
    let z = V3::default();
    let unit = |k: usize| {
        let mut v = z;
        v.0[k] = x[0];
        v
    };
    match *j {
        JointModel::RevoluteX => MotionL { w: unit(0), v: z },
        JointModel::RevoluteY => MotionL { w: unit(1), v: z },
        JointModel::RevoluteZ => MotionL { w: unit(2), v: z },
        JointModel::Revolute(a) => MotionL { w: V3(arr3(|k| lanes(|l| a[k] * x[0][l]))), v: z },
        JointModel::PrismaticX => MotionL { w: z, v: unit(0) },
        JointModel::PrismaticY => MotionL { w: z, v: unit(1) },
        JointModel::PrismaticZ => MotionL { w: z, v: unit(2) },
        JointModel::Prismatic(a) => MotionL { w: z, v: V3(arr3(|k| lanes(|l| a[k] * x[0][l]))) },
        JointModel::Floating => MotionL { w: V3([x[0], x[1], x[2]]), v: V3([x[3], x[4], x[5]]) },
        JointModel::Spherical => MotionL { w: V3([x[0], x[1], x[2]]), v: z },
        JointModel::Fixed | JointModel::Planar { .. } => MotionL::default(),
    }
}

/// `Sᵀ f` per lane into `out` (as `JointModel::s_transpose_force`).
#[inline(always)]
fn joint_s_transpose(j: &JointModel, f: &ForceL, out: &mut [Lane]) {
    let dot = |a: &Vec3, v: &V3| lanes(|l| a[0] * v.0[0][l] + a[1] * v.0[1][l] + a[2] * v.0[2][l]);
    match *j {
        JointModel::RevoluteX => out[0] = f.n.0[0],
        JointModel::RevoluteY => out[0] = f.n.0[1],
        JointModel::RevoluteZ => out[0] = f.n.0[2],
        JointModel::Revolute(a) => out[0] = dot(&a, &f.n),
        JointModel::PrismaticX => out[0] = f.f.0[0],
        JointModel::PrismaticY => out[0] = f.f.0[1],
        JointModel::PrismaticZ => out[0] = f.f.0[2],
        JointModel::Prismatic(a) => out[0] = dot(&a, &f.f),
        JointModel::Floating => {
            out[..3].copy_from_slice(&f.n.0);
            out[3..6].copy_from_slice(&f.f.0);
        }
        JointModel::Spherical => out[..3].copy_from_slice(&f.n.0),
        JointModel::Fixed | JointModel::Planar { .. } => {}
    }
}

/// Workspace of [`rnea_lanes`], sized for one model.
#[derive(Clone, Debug)]
pub struct LaneData {
    x: Vec<XL>,
    v: Vec<MotionL>,
    a: Vec<MotionL>,
    f: Vec<ForceL>,
    qd: Vec<Lane>,
    qdd: Vec<Lane>,
    tau: Vec<Lane>,
    /// The single-state workspace of a model that is not packed ([`supports`] false: mimic or
    /// planar joints), lane after lane.
    single: Option<Box<crate::model::data::Data>>,
}

impl LaneData {
    /// A workspace for `model`.
    pub fn new(model: &Model) -> LaneData {
        let nb = model.n_bodies();
        LaneData {
            single: (!supports(model)).then(|| Box::new(crate::model::data::Data::new(model))),
            x: vec![XL::default(); nb],
            v: vec![MotionL::default(); nb],
            a: vec![MotionL::default(); nb],
            f: vec![ForceL::default(); nb],
            qd: vec![[0.0; LANES]; model.nv],
            qdd: vec![[0.0; LANES]; model.nv],
            tau: vec![[0.0; LANES]; model.nv],
        }
    }
}

/// True when [`rnea_lanes`] packs `model`'s states into lanes: not with planar joints, and not with
/// mimic joints (which [`rnea_lanes`] and [`aba_lanes`] run lane by lane through the single-state
/// algorithms).
pub fn supports(model: &Model) -> bool {
    model.coupling.is_none() && model.joints[1..].iter().all(|j| !matches!(j.model, JointModel::Planar { .. }))
}

/// RNEA for [`LANES`] states: `q[l]` (nq), `v[l]`, `a[l]` (nv) for each lane l, with gravity and
/// without external forces; τ of lane l into `tau[l]` (nv). Same checks and errors as
/// [`crate::rnea()`], reported for the first failing lane as `(lane, error)`.
pub fn rnea_lanes(
    model: &Model,
    ws: &mut LaneData,
    q: [&[f64]; LANES],
    v: [&[f64]; LANES],
    a: [&[f64]; LANES],
    tau: [&mut [f64]; LANES],
) -> std::result::Result<(), (usize, Error)> {
    for l in 0..LANES {
        check(model, q[l], v[l], ("a", a[l])).map_err(|e| (l, e))?;
        check_len("tau", tau[l].len(), model.nv).map_err(|e| (l, e))?;
    }
    if let Some(d) = ws.single.as_deref_mut() {
        for (l, t) in tau.into_iter().enumerate() {
            t.copy_from_slice(crate::rnea(model, d, q[l], v[l], a[l]).map_err(|e| (l, e))?);
        }
        return Ok(());
    }
    for k in 0..model.nv {
        ws.qd[k] = lanes(|l| v[l][k]);
        ws.qdd[k] = lanes(|l| a[l][k]);
    }
    passes_dispatch(model, ws, &q);
    for (l, t) in tau.into_iter().enumerate() {
        for k in 0..model.nv {
            t[k] = ws.tau[k][l];
        }
        finite_result("tau", t).map_err(|e| (l, e))?;
    }
    Ok(())
}

/// The checks of the single-state algorithms: q, v and the third argument (`a` or `tau`).
fn check(model: &Model, q: &[f64], v: &[f64], (name, x): (&str, &[f64])) -> Result<()> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    model.check_v(name, x)
}

/// The joint transforms of the lanes' q ([`pack_placements`]) and the two RNEA passes, for AVX2
/// when the processor has it (without FMA: the same bits as the single-state RNEA everywhere).
fn passes_dispatch(model: &Model, ws: &mut LaneData, q: &[&[f64]; LANES]) {
    #[cfg(target_arch = "x86_64")]
    {
        // (the standard library caches the detection)
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked above).
            unsafe { passes_avx2(model, ws, q) };
            return;
        }
    }
    passes(model, ws, q);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn passes_avx2(model: &Model, ws: &mut LaneData, q: &[&[f64]; LANES]) {
    passes(model, ws, q);
}

/// The two RNEA passes on packed lanes, after packing the joint transforms.
#[inline(always)]
fn passes(model: &Model, ws: &mut LaneData, q: &[&[f64]; LANES]) {
    // joint transforms per state, packed per lane
    pack_placements(model, ws, q);
    let nb = model.n_bodies();
    let g = model.gravity;
    ws.v[0] = MotionL::default();
    ws.a[0] = MotionL { w: V3::default(), v: V3(arr3(|k| [-g[k]; LANES])) };
    // forward pass: body velocities V_i and accelerations A_i, then the body wrench I A + V ×* I V
    for i in 1..nb {
        let j = &model.joints[i];
        let (p, iv, nvj) = (model.parent[i], j.idx_v, j.nv());
        let x = ws.x[i];
        let vj = joint_motion(&j.model, &ws.qd[iv..iv + nvj]);
        let vi = inv_act_motion(&x, &ws.v[p]);
        let vi = MotionL { w: vi.w.add(&vj.w), v: vi.v.add(&vj.v) };
        let ai = inv_act_motion(&x, &ws.a[p]);
        let c = motion_cross(&vi, &vj);
        let mut ai = MotionL { w: ai.w.add(&c.w), v: ai.v.add(&c.v) };
        let aj = joint_motion(&j.model, &ws.qdd[iv..iv + nvj]);
        ai = MotionL { w: ai.w.add(&aj.w), v: ai.v.add(&aj.v) };
        let inertia = &model.inertias[i];
        let ia = inertia_mul(inertia, &ai);
        let gyro = force_cross(&vi, &inertia_mul(inertia, &vi));
        ws.f[i] = ForceL { n: ia.n.add(&gyro.n), f: ia.f.add(&gyro.f) };
        ws.v[i] = vi;
        ws.a[i] = ai;
    }
    // backward pass: τ_i = S_iᵀ F_i (plus armature), and F_i carried to the parent
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let f = ws.f[i];
        joint_s_transpose(&j.model, &f, &mut ws.tau[iv..iv + nvj]);
        for k in iv..iv + nvj {
            let arm = model.armature[k];
            ws.tau[k] = lanes(|l| ws.tau[k][l] + arm * ws.qdd[k][l]);
        }
        let p = model.parent[i];
        if p > 0 {
            let fp = act_force(&ws.x[i], &f);
            let acc = ws.f[p];
            ws.f[p] = ForceL { n: acc.n.add(&fp.n), f: acc.f.add(&fp.f) };
        }
    }
}

// ------------------------------------------------------------------------------------------------
// ABA over LANES states: the articulated-body algorithm of `crate::algorithms::aba`, with the same operations
// in the same order per state (bit-identical results). Multi-DoF joints (the free-flyer, ball
// joints) have their small dense block solved, and their articulated inertia and bias formed, per
// state.

#[derive(Clone, Copy, Debug, Default)]
struct M3([[Lane; 3]; 3]);

impl M3 {
    #[inline(always)]
    fn from_const(m: &Mat3) -> M3 {
        M3(arr3(|i| arr3(|j| [m.0[i][j]; LANES])))
    }
    #[inline(always)]
    fn mul_vec(&self, v: &V3) -> V3 {
        let (m, v) = (&self.0, &v.0);
        V3(arr3(|r| lanes(|l| m[r][0][l] * v[0][l] + m[r][1][l] * v[1][l] + m[r][2][l] * v[2][l])))
    }
    #[inline(always)]
    fn tr_mul_vec(&self, v: &V3) -> V3 {
        let (m, v) = (&self.0, &v.0);
        V3(arr3(|c| lanes(|l| m[0][c][l] * v[0][l] + m[1][c][l] * v[1][l] + m[2][c][l] * v[2][l])))
    }
    #[inline(always)]
    fn col(&self, k: usize) -> V3 {
        V3([self.0[0][k], self.0[1][k], self.0[2][k]])
    }
    #[inline(always)]
    fn add(&self, o: &M3) -> M3 {
        M3(arr3(|i| arr3(|j| lanes(|l| self.0[i][j][l] + o.0[i][j][l]))))
    }
    /// `self − a bᵀ` (as `Mat3 - Vec3::outer`).
    #[inline(always)]
    fn sub_outer(&self, a: &V3, b: &V3) -> M3 {
        M3(arr3(|i| arr3(|j| lanes(|l| self.0[i][j][l] - a.0[i][l] * b.0[j][l]))))
    }
}

/// `a b` (as `Mat3::mul_mat`).
#[inline(always)]
fn mat_mul(a: &M3, b: &M3) -> M3 {
    let (a, b) = (&a.0, &b.0);
    let mut out = M3::default();
    for i in 0..3 {
        for j in 0..3 {
            out.0[i][j] = lanes(|l| a[i][0][l] * b[0][j][l] + a[i][1][l] * b[1][j][l] + a[i][2][l] * b[2][j][l]);
        }
    }
    out
}

/// Entry (i, j) of `t rᵀ`.
#[inline(always)]
fn mul_tr_entry(t: &M3, r: &M3, i: usize, j: usize) -> Lane {
    lanes(|l| t.0[i][0][l] * r.0[j][0][l] + t.0[i][1][l] * r.0[j][1][l] + t.0[i][2][l] * r.0[j][2][l])
}

/// `R M Rᵀ` (as `Mat3::rotate_symmetric` or `Mat3::rotate`).
#[inline(always)]
fn rotate(m: &M3, r: &M3, symmetric: bool) -> M3 {
    let t = mat_mul(r, m);
    let e = |i: usize, j: usize| mul_tr_entry(&t, r, i, j);
    if symmetric {
        let (a00, a01, a02, a11, a12, a22) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
        M3([[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]])
    } else {
        let mut out = M3::default();
        for i in 0..3 {
            for j in 0..3 {
                out.0[i][j] = mul_tr_entry(&t, r, i, j);
            }
        }
        out
    }
}

/// `R M Rᵀ` for a rotation in the plane (I, J) and M symmetric (as
/// `spatial::plane_conjugate_symmetric`).
#[inline(always)]
fn plane_conjugate_symmetric<const I: usize, const J: usize>(r: &M3, m: &M3) -> M3 {
    let (c, s) = (r.0[I][I], r.0[J][I]);
    let k = 3 - I - J;
    let m = &m.0;
    let (a, b, d) = (m[I][I], m[I][J], m[J][J]);
    let u = lanes(|l| c[l] * a[l] - s[l] * b[l]);
    let w = lanes(|l| c[l] * b[l] - s[l] * d[l]);
    let x = lanes(|l| s[l] * a[l] + c[l] * b[l]);
    let y = lanes(|l| s[l] * b[l] + c[l] * d[l]);
    let mut t = *m;
    t[I][I] = lanes(|l| c[l] * u[l] - s[l] * w[l]);
    t[I][J] = lanes(|l| s[l] * u[l] + c[l] * w[l]);
    t[J][I] = t[I][J];
    t[J][J] = lanes(|l| s[l] * x[l] + c[l] * y[l]);
    t[I][k] = lanes(|l| c[l] * m[I][k][l] - s[l] * m[J][k][l]);
    t[J][k] = lanes(|l| s[l] * m[I][k][l] + c[l] * m[J][k][l]);
    t[k][I] = t[I][k];
    t[k][J] = t[J][k];
    M3(t)
}

/// `R M Rᵀ` for a rotation in the plane (I, J) (as `spatial::plane_conjugate`).
#[inline(always)]
fn plane_conjugate<const I: usize, const J: usize>(r: &M3, m: &M3) -> M3 {
    let (c, s) = (r.0[I][I], r.0[J][I]);
    let mut t = m.0;
    for k in 0..3 {
        let (a, b) = (t[I][k], t[J][k]);
        t[I][k] = lanes(|l| c[l] * a[l] - s[l] * b[l]);
        t[J][k] = lanes(|l| s[l] * a[l] + c[l] * b[l]);
    }
    for row in t.iter_mut() {
        let (a, b) = (row[I], row[J]);
        row[I] = lanes(|l| c[l] * a[l] - s[l] * b[l]);
        row[J] = lanes(|l| s[l] * a[l] + c[l] * b[l]);
    }
    M3(t)
}

/// As `RotationKind::conjugate`.
#[inline(always)]
fn conjugate(kind: RotationKind, r: &M3, m: &M3, symmetric: bool) -> M3 {
    match kind {
        RotationKind::General => rotate(m, r, symmetric),
        RotationKind::Identity => *m,
        RotationKind::AboutX if symmetric => plane_conjugate_symmetric::<1, 2>(r, m),
        RotationKind::AboutY if symmetric => plane_conjugate_symmetric::<2, 0>(r, m),
        RotationKind::AboutZ if symmetric => plane_conjugate_symmetric::<0, 1>(r, m),
        RotationKind::AboutX => plane_conjugate::<1, 2>(r, m),
        RotationKind::AboutY => plane_conjugate::<2, 0>(r, m),
        RotationKind::AboutZ => plane_conjugate::<0, 1>(r, m),
    }
}

/// Articulated inertias per lane, `[[A, B], [Bᵀ, C]]` (as `SymSpatial`).
#[derive(Clone, Copy, Debug, Default)]
struct SL {
    a: M3,
    b: M3,
    c: M3,
}

impl SL {
    #[inline(always)]
    fn from_inertia(i: &Inertia) -> SL {
        SL { a: M3::from_const(&i.i_o), b: M3::from_const(&i.h.skew()), c: M3::from_const(&Mat3::diag(i.mass)) }
    }
    #[inline(always)]
    fn mul_motion(&self, m: &MotionL) -> ForceL {
        ForceL { n: self.a.mul_vec(&m.w).add(&self.b.mul_vec(&m.v)), f: self.b.tr_mul_vec(&m.w).add(&self.c.mul_vec(&m.v)) }
    }
    #[inline(always)]
    fn column(&self, k: usize) -> ForceL {
        if k < 3 {
            ForceL { n: self.a.col(k), f: V3(self.b.0[k]) }
        } else {
            ForceL { n: self.b.col(k - 3), f: self.c.col(k - 3) }
        }
    }
    #[inline(always)]
    fn add(&self, o: &SL) -> SL {
        SL { a: self.a.add(&o.a), b: self.b.add(&o.b), c: self.c.add(&o.c) }
    }
    /// As `SymSpatial::act_kind`.
    #[inline(always)]
    fn act_kind(&self, x: &XL, kind: RotationKind) -> SL {
        let r = M3(x.rot);
        let p = &x.trans;
        let a1 = conjugate(kind, &r, &self.a, true);
        let b1 = conjugate(kind, &r, &self.b, false);
        let c1 = conjugate(kind, &r, &self.c, true);
        let mut bp = [[[0.0; LANES]; 3]; 3];
        let mut pc = [[[0.0; LANES]; 3]; 3];
        for i in 0..3 {
            bp[i] = V3(b1.0[i]).cross(p).0;
            let c = p.cross(&c1.col(i));
            for k in 0..3 {
                pc[k][i] = c.0[k];
            }
        }
        let mut a = a1;
        let mut b = b1;
        for i in 0..3 {
            let pcp = V3(pc[i]).cross(p);
            for k in 0..3 {
                a.0[i][k] = lanes(|l| a.0[i][k][l] - (bp[i][k][l] + bp[k][i][l] + pcp.0[k][l]));
                b.0[i][k] = lanes(|l| b.0[i][k][l] + pc[i][k][l]);
            }
        }
        SL { a, b, c: c1 }
    }
}

#[inline(always)]
fn fscale(f: &ForceL, s: &Lane) -> ForceL {
    let sc = |v: &V3| V3(arr3(|k| lanes(|l| v.0[k][l] * s[l])));
    ForceL { n: sc(&f.n), f: sc(&f.f) }
}

#[inline(always)]
fn fadd(a: &ForceL, b: &ForceL) -> ForceL {
    ForceL { n: a.n.add(&b.n), f: a.f.add(&b.f) }
}

/// `⟨m, f⟩` per lane (as `Motion::dot`).
#[inline(always)]
fn mdot(m: &MotionL, f: &ForceL) -> Lane {
    let d = |a: &V3, b: &V3| lanes(|l| a.0[0][l] * b.0[0][l] + a.0[1][l] * b.0[1][l] + a.0[2][l] * b.0[2][l]);
    let (x, y) = (d(&m.w, &f.n), d(&m.v, &f.f));
    lanes(|l| x[l] + y[l])
}

/// As `SymSpatial::diagonal_scale`, per lane.
#[inline(always)]
fn diagonal_scale(s: &SL) -> Lane {
    let (a, c) = (&s.a.0, &s.c.0);
    lanes(|l| a[0][0][l].abs().max(a[1][1][l].abs()).max(a[2][2][l].abs()).max(c[0][0][l].abs()).max(c[1][1][l].abs()).max(c[2][2][l].abs()))
}

/// `crate::algorithms::aba::invert_spd` per lane (the same operations in the same order, so the
/// same bits): the inverse of the symmetric positive definite `n × n` block `d` (n ≤ 6) by
/// Cholesky. A pivot at or below the tolerance of the lane's `scale` (or not finite) is reported as
/// `Err((lane, pivot))`, for the first such lane (its first such pivot).
#[inline(always)]
fn invert_spd_lanes(d: &[[Lane; 6]; 6], n: usize, scale: &Lane) -> std::result::Result<[[Lane; 6]; 6], (usize, f64)> {
    use crate::algorithms::aba::pivot_tolerance;
    let tol = lanes(|l| pivot_tolerance(scale[l]));
    // the first failing pivot of each lane
    let mut failed: [Option<f64>; LANES] = [None; LANES];
    let mut check = |s: &Lane| {
        for l in 0..LANES {
            if failed[l].is_none() && !(s[l] > tol[l]) {
                failed[l] = Some(s[l]);
            }
        }
    };
    let mut r = [[[0.0; LANES]; 6]; 6];
    if n == 1 {
        check(&d[0][0]);
        r[0][0] = lanes(|l| 1.0 / d[0][0][l]);
    } else {
        let mut lo = [[[0.0; LANES]; 6]; 6];
        for i in 0..n {
            for k in 0..=i {
                let s = lanes(|l| d[i][k][l] - (0..k).map(|m| lo[i][m][l] * lo[k][m][l]).sum::<f64>());
                if i == k {
                    check(&s);
                    lo[i][i] = lanes(|l| s[l].sqrt());
                } else {
                    lo[i][k] = lanes(|l| s[l] / lo[k][k][l]);
                }
            }
        }
        // inverse of L, then D⁻¹ = L⁻ᵀ L⁻¹
        let mut li = [[[0.0; LANES]; 6]; 6];
        for i in 0..n {
            li[i][i] = lanes(|l| 1.0 / lo[i][i][l]);
            for k in 0..i {
                let s = lanes(|l| (k..i).map(|m| lo[i][m][l] * li[m][k][l]).sum::<f64>());
                li[i][k] = lanes(|l| -s[l] / lo[i][i][l]);
            }
        }
        for i in 0..n {
            for k in 0..n {
                r[i][k] = lanes(|l| (i.max(k)..n).map(|m| li[m][i][l] * li[m][k][l]).sum());
            }
        }
    }
    match (0..LANES).find_map(|l| failed[l].map(|p| (l, p))) {
        Some(e) => Err(e),
        None => Ok(r),
    }
}

/// Workspace of [`aba_lanes`] (and, through [`AbaLaneData::rnea_data`], of [`rnea_lanes`]), sized
/// for one model.
#[derive(Clone, Debug)]
pub struct AbaLaneData {
    rnea: LaneData,
    ia: Vec<SL>,
    pa: Vec<ForceL>,
    u_cols: Vec<ForceL>,
    u: Vec<Lane>,
    /// Rows of D⁻¹ per coordinate: `d_inv[iv + k][m]` (row k of the joint's block, per lane).
    d_inv: Vec<[Lane; 6]>,
}

impl AbaLaneData {
    /// The part used by [`rnea_lanes`].
    pub fn rnea_data(&mut self) -> &mut LaneData {
        &mut self.rnea
    }
    /// A workspace for `model`.
    pub fn new(model: &Model) -> AbaLaneData {
        let (nb, nv) = (model.n_bodies(), model.nv);
        AbaLaneData {
            rnea: LaneData::new(model),
            ia: vec![SL::default(); nb],
            pa: vec![ForceL::default(); nb],
            u_cols: vec![ForceL::default(); nv],
            u: vec![[0.0; LANES]; nv],
            d_inv: vec![[[0.0; LANES]; 6]; nv],
        }
    }
}

/// True when [`aba_lanes`] handles `model`: no planar joint (as [`supports`]).
pub fn supports_aba(model: &Model) -> bool {
    supports(model)
}

/// ABA for [`LANES`] states without external forces: `q[l]` (nq), `v[l]`, `tau[l]` (nv); q̈ of
/// lane l into `ddq[l]`. Same checks and errors as [`crate::aba()`], as `(lane, error)`.
pub fn aba_lanes(
    model: &Model,
    ws: &mut AbaLaneData,
    q: [&[f64]; LANES],
    v: [&[f64]; LANES],
    tau: [&[f64]; LANES],
    ddq: [&mut [f64]; LANES],
) -> std::result::Result<(), (usize, Error)> {
    for l in 0..LANES {
        check(model, q[l], v[l], ("tau", tau[l])).map_err(|e| (l, e))?;
        check_len("ddq", ddq[l].len(), model.nv).map_err(|e| (l, e))?;
    }
    if let Some(d) = ws.rnea.single.as_deref_mut() {
        for (l, out) in ddq.into_iter().enumerate() {
            out.copy_from_slice(crate::aba(model, d, q[l], v[l], tau[l], None).map_err(|e| (l, e))?);
        }
        return Ok(());
    }
    for k in 0..model.nv {
        ws.rnea.qd[k] = lanes(|l| v[l][k]);
        ws.rnea.tau[k] = lanes(|l| tau[l][k]);
    }
    let r = aba_dispatch(model, ws, &q);
    r?;
    for (l, out) in ddq.into_iter().enumerate() {
        for k in 0..model.nv {
            out[k] = ws.rnea.qdd[k][l];
        }
        finite_result("ddq", out).map_err(|e| (l, e))?;
    }
    Ok(())
}

/// The joint transforms `X_up` of every body for each lane's q, packed per lane: a rotation about
/// or a translation along a coordinate axis across the four lanes at once, with the operations of
/// the single-state placement (`JointModel::child_placement_into`: two columns of the placement
/// mixed by the angle's sin and cos, taken for the four lanes at once with the bits of a single
/// call's, or the origin moved along a column), so the same bits; the other joints (free-flyer,
/// ball, general axes, fixed) lane by lane.
#[inline(always)]
fn pack_placements(model: &Model, ws: &mut LaneData, q: &[&[f64]; LANES]) {
    for i in 1..model.n_bodies() {
        let j = &model.joints[i];
        let (x, p, iq) = (&mut ws.x[i], &j.placement, j.idx_q);
        let angle = || crate::simd::trig::sin_cos4(lanes(|l| q[l][iq]));
        match j.model {
            JointModel::RevoluteX => rotate_columns::<1, 2>(p, angle(), x),
            JointModel::RevoluteY => rotate_columns::<2, 0>(p, angle(), x),
            JointModel::RevoluteZ => rotate_columns::<0, 1>(p, angle(), x),
            JointModel::PrismaticX => translate_along::<0>(p, lanes(|l| q[l][iq]), x),
            JointModel::PrismaticY => translate_along::<1>(p, lanes(|l| q[l][iq]), x),
            JointModel::PrismaticZ => translate_along::<2>(p, lanes(|l| q[l][iq]), x),
            _ => {
                let sc: [(f64, f64); LANES] = if j.model.is_revolute() {
                    let (s, c) = angle();
                    std::array::from_fn(|l| (s[l], c[l]))
                } else {
                    [(0.0, 1.0); LANES]
                };
                for (l, ql) in q.iter().enumerate() {
                    let mut t = Transform::IDENTITY;
                    j.model.child_placement_into(p, &model.revolute_terms[i], &ql[iq..iq + j.nq()], sc[l], &mut t);
                    for r in 0..3 {
                        for c in 0..3 {
                            x.rot[r][c][l] = t.rot.0[r][c];
                        }
                        x.trans.0[r][l] = t.trans.0[r];
                    }
                }
            }
        }
    }
}

/// `placement · R(angle)` per lane for a rotation about a coordinate axis (as the single-state
/// `rotate_columns` of `joints`): columns (a, b) = (IA, IB) become (c a + s b, −s a + c b).
#[inline(always)]
fn rotate_columns<const IA: usize, const IB: usize>(p: &Transform, (s, c): (Lane, Lane), x: &mut XL) {
    for r in 0..3 {
        let (a, b) = (p.rot.0[r][IA], p.rot.0[r][IB]);
        x.rot[r] = arr3(|k| [p.rot.0[r][k]; LANES]);
        x.rot[r][IA] = lanes(|l| c[l] * a + s[l] * b);
        x.rot[r][IB] = lanes(|l| -s[l] * a + c[l] * b);
    }
    x.trans = V3(arr3(|r| [p.trans.0[r]; LANES]));
}

/// `placement · Trans(d e_K)` per lane (as the single-state `translate_along` of `joints`).
#[inline(always)]
fn translate_along<const K: usize>(p: &Transform, d: Lane, x: &mut XL) {
    x.rot = arr3(|r| arr3(|k| [p.rot.0[r][k]; LANES]));
    x.trans = V3(arr3(|r| lanes(|l| p.trans.0[r] + p.rot.0[r][K] * d[l])));
}

/// The joint transforms of the lanes' q and the three ABA passes, for AVX2 when the processor has
/// it (as [`passes_dispatch`]).
fn aba_dispatch(model: &Model, ws: &mut AbaLaneData, q: &[&[f64]; LANES]) -> std::result::Result<(), (usize, Error)> {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked above).
            return unsafe { aba_passes_avx2(model, ws, q) };
        }
    }
    aba_passes(model, ws, q)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn aba_passes_avx2(model: &Model, ws: &mut AbaLaneData, q: &[&[f64]; LANES]) -> std::result::Result<(), (usize, Error)> {
    aba_passes(model, ws, q)
}

#[inline(always)]
fn aba_passes(model: &Model, ws: &mut AbaLaneData, q: &[&[f64]; LANES]) -> std::result::Result<(), (usize, Error)> {
    // joint transforms per state, packed per lane
    pack_placements(model, &mut ws.rnea, q);
    let nb = model.n_bodies();
    let AbaLaneData { rnea: r, ia, pa, u_cols, u, d_inv } = ws;
    // pass 1 (forward): velocities, bias accelerations c_i (kept in r.a), I^A and p^A
    r.v[0] = MotionL::default();
    for i in 1..nb {
        let j = &model.joints[i];
        let (p, iv, nvj) = (model.parent[i], j.idx_v, j.nv());
        let x = r.x[i];
        let vj = joint_motion(&j.model, &r.qd[iv..iv + nvj]);
        let vp = inv_act_motion(&x, &r.v[p]);
        let vi = MotionL { w: vp.w.add(&vj.w), v: vp.v.add(&vj.v) };
        r.v[i] = vi;
        r.a[i] = motion_cross(&vi, &vj);
        let inertia = &model.inertias[i];
        ia[i] = SL::from_inertia(inertia);
        pa[i] = force_cross(&vi, &inertia_mul(inertia, &vi));
    }
    // pass 2 (backward): U, D⁻¹, u, and the articulated inertia and bias handed to the parent
    for i in (1..nb).rev() {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let iai = ia[i];
        let p = model.parent[i];
        if nvj != 1 {
            // a multi-DoF joint (free-flyer, ball; a fixed joint has none): its dense block, and
            // what it hands to its parent, across the lanes with the operations of
            // crate::algorithms::aba's general case; S's columns are unit vectors (supports()), so
            // U = I^A S holds columns of I^A and D = Sᵀ U its entries
            let scale = diagonal_scale(&iai);
            let pick = |f: &ForceL, c: usize| if c < 3 { f.n.0[c] } else { f.f.0[c - 3] };
            let col = |k: usize| j.model.unit_column(k).unwrap_or(k);
            let mut d = [[[0.0; LANES]; 6]; 6];
            for k in 0..nvj {
                let uk = iai.column(col(k));
                u_cols[iv + k] = uk;
                let sf = pick(&pa[i], col(k));
                u[iv + k] = lanes(|l| r.tau[iv + k][l] - sf[l]);
                for m in 0..nvj {
                    d[m][k] = pick(&uk, col(m));
                }
                let arm = model.armature[iv + k];
                d[k][k] = lanes(|l| d[k][k][l] + arm);
            }
            let dinv = invert_spd_lanes(&d, nvj, &scale).map_err(|(l, pivot)| (l, Error::Singular { joint: j.name.clone(), pivot }))?;
            d_inv[iv..iv + nvj].copy_from_slice(&dinv[..nvj]);
            if p > 0 {
                // I^a = I^A − U D⁻¹ Uᵀ,  p^a = p^A + I^a c + U D⁻¹ u
                let mut art = iai;
                let mut pa_art = pa[i];
                for k in 0..nvj {
                    let mut g = ForceL::default();
                    let mut du = [0.0; LANES];
                    for m in 0..nvj {
                        g = fadd(&g, &fscale(&u_cols[iv + m], &dinv[k][m]));
                        du = lanes(|l| du[l] + dinv[k][m][l] * u[iv + m][l]);
                    }
                    let uk = u_cols[iv + k];
                    art = SL { a: art.a.sub_outer(&uk.n, &g.n), b: art.b.sub_outer(&uk.n, &g.f), c: art.c.sub_outer(&uk.f, &g.f) };
                    pa_art = fadd(&pa_art, &fscale(&uk, &du));
                }
                pa_art = fadd(&pa_art, &art.mul_motion(&r.a[i]));
                let x = r.x[i];
                ia[p] = ia[p].add(&art.act_kind(&x, j.up_rotation));
                pa[p] = fadd(&pa[p], &act_force(&x, &pa_art));
            }
            continue;
        }
        let scale = diagonal_scale(&iai);
        let (uc, s_pa, dd) = match j.model.unit_axis() {
            Some(k) => {
                let uc = iai.column(k);
                let pick = |f: &ForceL| if k < 3 { f.n.0[k] } else { f.f.0[k - 3] };
                (uc, pick(&pa[i]), pick(&uc))
            }
            None => {
                let s = j.model.s_column(0);
                let sl = MotionL { w: V3(arr3(|k| [s.w[k]; LANES])), v: V3(arr3(|k| [s.v[k]; LANES])) };
                let uc = iai.mul_motion(&sl);
                (uc, mdot(&sl, &pa[i]), mdot(&sl, &uc))
            }
        };
        let arm = model.armature[iv];
        let dd = lanes(|l| dd[l] + arm);
        if let Some(l) = (0..LANES).find(|&l| !(dd[l] > crate::algorithms::aba::pivot_tolerance(scale[l]))) {
            return Err((l, Error::Singular { joint: j.name.clone(), pivot: dd[l] }));
        }
        let dinv = lanes(|l| 1.0 / dd[l]);
        let ui = lanes(|l| r.tau[iv][l] - s_pa[l]);
        u_cols[iv] = uc;
        u[iv] = ui;
        d_inv[iv][0] = dinv;
        if p > 0 {
            let g = fscale(&uc, &dinv);
            let art = SL { a: iai.a.sub_outer(&uc.n, &g.n), b: iai.b.sub_outer(&uc.n, &g.f), c: iai.c.sub_outer(&uc.f, &g.f) };
            let pa_art = fadd(&fadd(&pa[i], &art.mul_motion(&r.a[i])), &fscale(&uc, &lanes(|l| dinv[l] * ui[l])));
            let x = r.x[i];
            ia[p] = ia[p].add(&art.act_kind(&x, j.up_rotation));
            pa[p] = fadd(&pa[p], &act_force(&x, &pa_art));
        }
    }
    // pass 3 (forward): accelerations A_i and q̈_i = D⁻¹(u − Uᵀ A')
    let g = model.gravity;
    r.a[0] = MotionL { w: V3::default(), v: V3(arr3(|k| [-g[k]; LANES])) };
    for i in 1..nb {
        let j = &model.joints[i];
        let (iv, nvj) = (j.idx_v, j.nv());
        let t = inv_act_motion(&r.x[i], &r.a[model.parent[i]]);
        let c = r.a[i];
        let ap = MotionL { w: t.w.add(&c.w), v: t.v.add(&c.v) };
        if nvj == 1 {
            let d = mdot(&ap, &u_cols[iv]);
            let qdd = lanes(|l| d_inv[iv][0][l] * (u[iv][l] - d[l]));
            r.qdd[iv] = qdd;
            let m = joint_motion(&j.model, &r.qdd[iv..iv + 1]);
            r.a[i] = MotionL { w: ap.w.add(&m.w), v: ap.v.add(&m.v) };
            continue;
        }
        let mut rr = [[0.0; LANES]; 6];
        for k in 0..nvj {
            let d = mdot(&ap, &u_cols[iv + k]);
            rr[k] = lanes(|l| u[iv + k][l] - d[l]);
        }
        for k in 0..nvj {
            r.qdd[iv + k] = lanes(|l| (0..nvj).map(|m| d_inv[iv + k][m][l] * rr[m][l]).sum());
        }
        let m = joint_motion(&j.model, &r.qdd[iv..iv + nvj]);
        r.a[i] = MotionL { w: ap.w.add(&m.w), v: ap.v.add(&m.v) };
    }
    Ok(())
}
