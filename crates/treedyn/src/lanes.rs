//! RNEA over [`LANES`] states at once, in structure-of-arrays form: every spatial quantity holds
//! one value per state in each component, so that each arithmetic step is one vector instruction
//! across the states (SIMD across states, for batched calls).
//!
//! The passes are those of [`crate::rnea`] (forward: `V_i = X_up⁻¹ V_p + S q̇`,
//! `A_i = X_up⁻¹ A_p + S q̈ + V_i × S q̇`, `F_i = I A_i + V_i ×* I V_i`; backward: `τ_i = Sᵀ F_i`,
//! `F_p += X_up* F_i`), with the same operations in the same order per state, so that each lane's
//! result equals the single-state RNEA's bit for bit. The joint transforms are computed per state
//! (sines and cosines do not vectorise) and packed. On x86-64 an AVX2 build of the passes is chosen
//! at run time when the processor has it.

use crate::error::{Error, Result};
use crate::joint::JointModel;
use crate::model::Model;
use crate::spatial::{Inertia, Mat3, Transform, Vec3};

/// Number of states per call of [`rnea_lanes`].
pub const LANES: usize = 4;
type Lane = [f64; LANES];

#[derive(Clone, Copy, Debug, Default)]
struct V3([Lane; 3]);

#[inline(always)]
fn lanes(f: impl Fn(usize) -> f64) -> Lane {
    [f(0), f(1), f(2), f(3)]
}

impl V3 {
    #[inline(always)]
    fn add(&self, o: &V3) -> V3 {
        V3(std::array::from_fn(|k| lanes(|l| self.0[k][l] + o.0[k][l])))
    }
    #[inline(always)]
    fn sub(&self, o: &V3) -> V3 {
        V3(std::array::from_fn(|k| lanes(|l| self.0[k][l] - o.0[k][l])))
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
        V3(std::array::from_fn(|r| lanes(|l| m[r][0] * v[0][l] + m[r][1] * v[1][l] + m[r][2] * v[2][l])))
    }
    #[inline(always)]
    fn scale(&self, s: f64) -> V3 {
        V3(std::array::from_fn(|k| lanes(|l| self.0[k][l] * s)))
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
        V3(std::array::from_fn(|c| lanes(|l| m[0][c][l] * v[0][l] + m[1][c][l] * v[1][l] + m[2][c][l] * v[2][l])))
    }
    /// `R v`, with the order of `Mat3::mul_vec`.
    #[inline(always)]
    fn mul(&self, v: &V3) -> V3 {
        let (m, v) = (&self.rot, &v.0);
        V3(std::array::from_fn(|r| lanes(|l| m[r][0][l] * v[0][l] + m[r][1][l] * v[1][l] + m[r][2][l] * v[2][l])))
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

/// `S x` for the 1-DoF and free-flyer joints (as `JointModel::motion`), x holding the joint's
/// coordinates per lane.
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
        JointModel::Revolute(a) => MotionL { w: V3(std::array::from_fn(|k| lanes(|l| a[k] * x[0][l]))), v: z },
        JointModel::PrismaticX => MotionL { w: z, v: unit(0) },
        JointModel::PrismaticY => MotionL { w: z, v: unit(1) },
        JointModel::PrismaticZ => MotionL { w: z, v: unit(2) },
        JointModel::Prismatic(a) => MotionL { w: z, v: V3(std::array::from_fn(|k| lanes(|l| a[k] * x[0][l]))) },
        JointModel::Floating => MotionL { w: V3([x[0], x[1], x[2]]), v: V3([x[3], x[4], x[5]]) },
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
}

impl LaneData {
    /// A workspace for `model`.
    pub fn new(model: &Model) -> LaneData {
        let nb = model.n_bodies();
        LaneData {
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

/// True when [`rnea_lanes`] handles every joint of `model` (planar joints are not).
pub fn supports(model: &Model) -> bool {
    model.joints[1..].iter().all(|j| !matches!(j.model, JointModel::Planar { .. }))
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
        check(model, q[l], v[l], a[l]).map_err(|e| (l, e))?;
        if tau[l].len() != model.nv {
            return Err((l, Error::Dimension { argument: "tau".into(), expected: model.nv, got: tau[l].len() }));
        }
    }
    // joint transforms per state (sines and cosines), packed per lane
    for i in 1..model.n_bodies() {
        let j = &model.joints[i];
        let x = &mut ws.x[i];
        for (l, ql) in q.iter().enumerate() {
            let t: Transform = j.model.child_placement(&j.placement, &ql[j.idx_q..j.idx_q + j.nq()]);
            for r in 0..3 {
                for c in 0..3 {
                    x.rot[r][c][l] = t.rot.0[r][c];
                }
                x.trans.0[r][l] = t.trans.0[r];
            }
        }
    }
    for k in 0..model.nv {
        ws.qd[k] = lanes(|l| v[l][k]);
        ws.qdd[k] = lanes(|l| a[l][k]);
    }
    passes_dispatch(model, ws);
    for (l, t) in tau.into_iter().enumerate() {
        for k in 0..model.nv {
            t[k] = ws.tau[k][l];
        }
    }
    Ok(())
}

fn check(model: &Model, q: &[f64], v: &[f64], a: &[f64]) -> Result<()> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    model.check_v("a", a)
}

fn passes_dispatch(model: &Model, ws: &mut LaneData) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::atomic::{AtomicU8, Ordering};
        static AVX2: AtomicU8 = AtomicU8::new(0); // 0 unknown, 1 no, 2 yes
        let mut has = AVX2.load(Ordering::Relaxed);
        if has == 0 {
            has = if std::arch::is_x86_feature_detected!("avx2") { 2 } else { 1 };
            AVX2.store(has, Ordering::Relaxed);
        }
        if has == 2 {
            // SAFETY: the processor has AVX2 (checked above).
            unsafe { passes_avx2(model, ws) };
            return;
        }
    }
    passes(model, ws);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn passes_avx2(model: &Model, ws: &mut LaneData) {
    passes(model, ws);
}

/// The two RNEA passes on packed lanes.
#[inline(always)]
fn passes(model: &Model, ws: &mut LaneData) {
    let nb = model.n_bodies();
    let g = model.gravity;
    ws.v[0] = MotionL::default();
    ws.a[0] = MotionL { w: V3::default(), v: V3(std::array::from_fn(|k| [-g[k]; LANES])) };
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
