//! Rigid constraints (points, welds, loops): constrained dynamics, impulse dynamics and their
//! derivatives against independent references: closed forms (a body pinned at its centre of mass,
//! a pendulum held by a point against the same pendulum on a ball joint, a welded body against
//! RNEA), a dense KKT solve with Jacobians from `frame_jacobian` and `J̇ v` from finite differences
//! of `J(q(t)) v`, the dynamics residual by RNEA, whole-robot Newton–Euler (the rate of change of
//! momentum against gravity and the constraint wrenches), `J v⁺ = −r J v⁻` and the kinetic energy
//! of impacts, central finite differences of the dynamics for the derivatives, and the errors.
//! Seeded; Pinocchio's are in tests/test_constraints.py.
mod common;
use common::*;
use treedyn::spatial::{exp6, log6, Motion, Transform, Vec3};
use treedyn::*;

/// What a test constraint is, with its options.
#[derive(Clone, Copy, Debug)]
enum Spec {
    Point(usize),
    Weld(usize),
    Loop(usize, usize),
}

#[derive(Clone, Copy, Debug)]
struct Case {
    spec: Spec,
    anchor: Option<Transform>,
    kp: f64,
    kd: f64,
}

fn case(spec: Spec) -> Case {
    Case { spec, anchor: None, kp: 0.0, kd: 0.0 }
}

fn rows(c: &Case) -> usize {
    if let Spec::Weld(_) = c.spec { 6 } else { 3 }
}

fn build(model: &Model, cases: &[Case]) -> Vec<Constraint> {
    cases
        .iter()
        .map(|c| {
            let mut k = match c.spec {
                Spec::Point(f) => Constraint::point(model, f),
                Spec::Weld(f) => Constraint::weld(model, f),
                Spec::Loop(a, b) => Constraint::r#loop(model, a, b),
            }
            .unwrap();
            if let Some(a) = c.anchor {
                k = k.with_anchor(a).unwrap();
            }
            k.with_baumgarte(c.kp, c.kd).unwrap()
        })
        .collect()
}

fn frame_named(model: &Model, name: &str) -> usize {
    model.frame_id(name).unwrap()
}

/// The frame Jacobian (6 × nv) in `reference`.
fn jac(model: &Model, q: &[f64], frame: usize, reference: ReferenceFrame) -> Vec<f64> {
    let mut d = Data::new(model);
    frame_jacobian(model, &mut d, q, frame, reference).unwrap().to_vec()
}

fn placement(model: &Model, q: &[f64], frame: usize) -> Transform {
    frame_placement(model, &mut Data::new(model), q, frame).unwrap()
}

fn mat_vec(a: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    a.chunks(n).map(|r| r.iter().zip(x).map(|(p, q)| p * q).sum()).collect()
}

fn integrate_t(model: &Model, q: &[f64], v: &[f64], t: f64) -> Vec<f64> {
    let mut out = vec![0.0; model.nq];
    integrate(model, q, v, t, &mut out).unwrap();
    out
}

const H: f64 = 1e-5;

/// `d/dt f(integrate(q, v, t))` at t = 0 by central differences (v held constant: a = 0).
fn dt_along(model: &Model, q: &[f64], v: &[f64], f: &dyn Fn(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let (p, m) = (f(&integrate_t(model, q, v, H)), f(&integrate_t(model, q, v, -H)));
    p.iter().zip(&m).map(|(a, b)| (a - b) / (2.0 * H)).collect()
}

/// A function of q giving constraint rows.
type RowFn<'a> = Box<dyn Fn(&[f64]) -> Vec<f64> + 'a>;

/// The independent rows of a constraint set: J from `frame_jacobian` (local-world-aligned), `J̇ v`
/// by finite differences of `J(q(t)) v` (the classical point accelerations; for a weld the world
/// twist's derivative moved to the frame origin), the position errors from `frame_placement`.
fn reference_rows(model: &Model, q: &[f64], v: &[f64], cases: &[Case]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let nv = model.nv;
    let (mut j, mut g, mut e) = (Vec::new(), Vec::new(), Vec::new());
    let lin = |f: usize| -> RowFn<'_> {
        Box::new(move |q: &[f64]| {
            let jl = jac(model, q, f, ReferenceFrame::LocalWorldAligned);
            mat_vec(&jl[3 * nv..], v)
        })
    };
    for c in cases {
        match c.spec {
            Spec::Point(f) => {
                j.extend_from_slice(&jac(model, q, f, ReferenceFrame::LocalWorldAligned)[3 * nv..]);
                g.extend(dt_along(model, q, v, &*lin(f)));
                let p = placement(model, q, f).trans;
                let a = c.anchor.map(|a| a.trans).unwrap_or(p);
                e.extend((p - a).0);
            }
            Spec::Loop(fa, fb) => {
                let (ja, jb) = (jac(model, q, fa, ReferenceFrame::LocalWorldAligned), jac(model, q, fb, ReferenceFrame::LocalWorldAligned));
                j.extend((3 * nv..6 * nv).map(|i| jb[i] - ja[i]));
                let (ga, gb) = (dt_along(model, q, v, &*lin(fa)), dt_along(model, q, v, &*lin(fb)));
                g.extend(gb.iter().zip(&ga).map(|(b, a)| b - a));
                e.extend((placement(model, q, fb).trans - placement(model, q, fa).trans).0);
            }
            Spec::Weld(f) => {
                j.extend_from_slice(&jac(model, q, f, ReferenceFrame::LocalWorldAligned));
                let d = dt_along(model, q, v, &|q: &[f64]| mat_vec(&jac(model, q, f, ReferenceFrame::World), v));
                let om = placement(model, q, f);
                let (dw, dv) = (Vec3([d[0], d[1], d[2]]), Vec3([d[3], d[4], d[5]]));
                g.extend(dw.0);
                g.extend((dv + dw.cross(&om.trans)).0);
                let el = match c.anchor {
                    Some(a) => -log6(&om.inv_compose(&a)),
                    None => Motion::ZERO,
                };
                e.extend(om.rot.mul_vec(&el.w).0);
                e.extend(om.rot.mul_vec(&el.v).0);
            }
        }
    }
    (j, g, e)
}

/// Solves the dense system `a x = b` (n × n) by Gaussian elimination with partial pivoting.
fn dense_solve(mut a: Vec<f64>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &k| a[i * n + c].abs().total_cmp(&a[k * n + c].abs())).unwrap();
        for k in 0..n {
            a.swap(c * n + k, p * n + k);
        }
        b.swap(c, p);
        for r in c + 1..n {
            let f = a[r * n + c] / a[c * n + c];
            for k in c..n {
                a[r * n + k] -= f * a[c * n + k];
            }
            b[r] -= f * b[c];
        }
    }
    for c in (0..n).rev() {
        let s: f64 = (c + 1..n).map(|k| a[c * n + k] * b[k]).sum();
        b[c] = (b[c] - s) / a[c * n + c];
    }
    b
}

/// The dense KKT solve `[M −Jᵀ; J 0] [q̈; λ] = [τ − c̃; −kd J v − kp e − γ]`.
fn dense_kkt(model: &Model, q: &[f64], v: &[f64], tau: &[f64], j: &[f64], gamma: &[f64], target: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let nv = model.nv;
    let m = gamma.len();
    let n = nv + m;
    let mut d = Data::new(model);
    let mm = crba(model, &mut d, q).unwrap().to_vec();
    let c = bias_forces(model, &mut d, q, v, None).unwrap().to_vec();
    let mut k = vec![0.0; n * n];
    let mut b = vec![0.0; n];
    for r in 0..nv {
        for s in 0..nv {
            k[r * n + s] = mm[r * nv + s];
        }
        for i in 0..m {
            k[r * n + nv + i] = -j[i * nv + r];
            k[(nv + i) * n + r] = j[i * nv + r];
        }
        b[r] = tau[r] - c[r];
    }
    for i in 0..m {
        b[nv + i] = target[i] - gamma[i];
    }
    let x = dense_solve(k, b);
    (x[..nv].to_vec(), x[nv..].to_vec())
}

fn targets(cases: &[Case], j: &[f64], v: &[f64], e: &[f64]) -> Vec<f64> {
    let vel = mat_vec(j, v);
    let mut t = Vec::new();
    let mut r = 0;
    for c in cases {
        for _ in 0..rows(c) {
            t.push(-c.kd * vel[r] - c.kp * e[r]);
            r += 1;
        }
    }
    t
}

/// The ball humanoid, floating, with constraint sets: two welded feet; point feet and a loop
/// between the hands; a welded foot, a point foot and a point head with Baumgarte gains and
/// anchors off the current placements.
fn humanoid_sets() -> (Model, Vec<(&'static str, Vec<Case>)>) {
    let model = bundled("ball_humanoid.urdf", true);
    let f = |n: &str| frame_named(&model, n);
    let (lf, rf, lh, rh, head) = (f("left_foot"), f("right_foot"), f("left_hand"), f("right_hand"), f("head"));
    let mut rng = Rng::new(5);
    let mut q0 = vec![0.0; model.nq];
    random_configuration(&model, &mut rng, &mut q0).unwrap();
    let off = |t: &Transform, s: f64| t.compose(&exp6(&Motion { w: Vec3([0.1 * s, -0.05, 0.07]), v: Vec3([0.02, 0.03 * s, -0.04]) }));
    let sets = vec![
        ("two welded feet", vec![case(Spec::Weld(lf)), case(Spec::Weld(rf))]),
        ("point feet and a hand loop", vec![case(Spec::Point(lf)), case(Spec::Point(rf)), case(Spec::Loop(lh, rh))]),
        (
            "Baumgarte",
            vec![
                Case { spec: Spec::Weld(lf), anchor: Some(off(&placement(&model, &q0, lf), 1.0)), kp: 40.0, kd: 5.0 },
                Case { spec: Spec::Point(rf), anchor: Some(off(&placement(&model, &q0, rf), -1.0)), kp: 30.0, kd: 2.0 },
                Case { spec: Spec::Loop(lh, rh), anchor: None, kp: 10.0, kd: 3.0 },
                Case { spec: Spec::Point(head), anchor: None, kp: 0.0, kd: 7.0 },
            ],
        ),
    ];
    (model, sets)
}

/// A seeded random floating tree and a constraint set on its frames (a weld, a point and a loop
/// on frames of different moving bodies, far from each other when the tree allows).
fn random_sets() -> Vec<(String, Model, Vec<Case>)> {
    let mut out = Vec::new();
    for seed in 0..8u64 {
        let model = random_tree(300 + seed, 9, true, seed % 2 == 0);
        // one frame per moving body, deepest bodies first
        let depth = |b: usize| {
            let (mut d, mut x) = (0, b);
            while x > 0 {
                d += model.joints[x].nv();
                x = model.parent[x];
            }
            d
        };
        let mut frames: Vec<usize> = (0..model.frames.len()).filter(|&f| model.frames[f].body > 0).collect();
        frames.sort_by_key(|&f| std::cmp::Reverse((depth(model.frames[f].body), f)));
        frames.dedup_by_key(|f| model.frames[*f].body);
        if frames.len() < 4 {
            continue;
        }
        // the first of a few candidate sets whose Delassus matrix is well conditioned (checked
        // independently: J from frame_jacobian, M from CRBA, a dense solve)
        let candidates = (0..frames.len().saturating_sub(3)).map(|o| {
            let f = &frames[o..];
            match seed % 3 {
                0 => vec![case(Spec::Point(f[0])), case(Spec::Loop(f[1], f[2]))],
                1 => vec![case(Spec::Weld(f[0])), case(Spec::Point(f[1]))],
                _ => vec![Case { spec: Spec::Point(f[0]), anchor: Some(Transform::from_translation(Vec3([0.1, -0.2, 0.3]))), kp: 20.0, kd: 4.0 }, case(Spec::Loop(f[3], f[1]))],
            }
        });
        let Some(cases) = candidates.into_iter().find(|c| well_posed(&model, c)) else { continue };
        out.push((format!("random floating tree {seed}"), model, cases));
    }
    assert!(out.len() >= 6, "only {} random constraint sets", out.len());
    out
}

/// Whether the Delassus matrix `J M⁻¹ Jᵀ` of `cases` is well conditioned (smallest Cholesky pivot
/// above 1e-6 of the largest diagonal entry) at three random configurations, computed densely.
fn well_posed(model: &Model, cases: &[Case]) -> bool {
    let nv = model.nv;
    let mut rng = Rng::new(99);
    (0..3).all(|_| {
        let (q, v, _) = random_state(model, &mut rng);
        let (j, _, _) = reference_rows(model, &q, &v, cases);
        let m = j.len() / nv;
        let mm = crba(model, &mut Data::new(model), &q).unwrap().to_vec();
        // M⁻¹ Jᵀ column by column
        let mut w = vec![0.0; nv * m];
        for r in 0..m {
            let x = dense_solve(mm.clone(), j[r * nv..(r + 1) * nv].to_vec());
            for k in 0..nv {
                w[k * m + r] = x[k];
            }
        }
        let mut g: Vec<f64> = (0..m * m).map(|i| (0..nv).map(|k| j[(i / m) * nv + k] * w[k * m + i % m]).sum()).collect();
        let scale = (0..m).map(|i| g[i * m + i]).fold(0.0, f64::max);
        for c in 0..m {
            let d = g[c * m + c];
            if d.is_nan() || d <= 1e-6 * scale {
                return false;
            }
            for r in c + 1..m {
                let f = g[r * m + c] / d;
                for k in c..m {
                    g[r * m + k] -= f * g[c * m + k];
                }
            }
        }
        true
    })
}

fn random_tau(model: &Model, rng: &mut Rng) -> Vec<f64> {
    (0..model.nv).map(|_| rng.range(-5.0, 5.0)).collect()
}

#[test]
fn jacobian_and_drift_match_frame_jacobians_and_finite_differences() {
    let (hm, hsets) = humanoid_sets();
    let mut all: Vec<(String, Model, Vec<Case>)> = hsets.into_iter().map(|(n, c)| (n.to_string(), hm.clone(), c)).collect();
    all.extend(random_sets());
    let mut rng = Rng::new(11);
    for (name, model, cases) in &all {
        let cons = build(model, cases);
        let mut cd = ConstraintData::new(model, &cons).unwrap();
        let mut data = Data::new(model);
        for trial in 0..2 {
            let (q, v, _) = random_state(model, &mut rng);
            let tau = random_tau(model, &mut rng);
            let r = constrained_dynamics(model, &mut data, &mut cd, &q, &v, &tau, &ProximalSettings::default());
            let Ok(_) = r else { panic!("{name}: {r:?}") };
            let (j, g, _) = reference_rows(model, &q, &v, cases);
            let ej = rel_err(cd.jacobian(), &j);
            assert!(ej < 1e-12, "{name} ({trial}): J vs frame_jacobian {ej:e}");
            let eg = rel_err(cd.drift(), &g);
            assert!(eg < 1e-7, "{name} ({trial}): J̇ v vs finite differences {eg:e}");
        }
    }
}

#[test]
fn dynamics_match_a_dense_kkt_solve_and_rnea() {
    let (hm, hsets) = humanoid_sets();
    let mut all: Vec<(String, Model, Vec<Case>)> = hsets.into_iter().map(|(n, c)| (n.to_string(), hm.clone(), c)).collect();
    all.extend(random_sets());
    let mut rng = Rng::new(12);
    for (name, model, cases) in &all {
        let cons = build(model, cases);
        let mut cd = ConstraintData::new(model, &cons).unwrap();
        let mut data = Data::new(model);
        for trial in 0..3 {
            let (q, v, _) = random_state(model, &mut rng);
            let tau = random_tau(model, &mut rng);
            let (a, lam) = constrained_dynamics(model, &mut data, &mut cd, &q, &v, &tau, &ProximalSettings::default()).unwrap();
            let (a, lam) = (a.to_vec(), lam.to_vec());
            assert_eq!(cd.iterations(), 1);
            let (j, g, e) = reference_rows(model, &q, &v, cases);
            let target = targets(cases, &j, &v, &e);
            // the same J̇ v: the sparse solve against the dense one, to rounding
            let (a1, l1) = dense_kkt(model, &q, &v, &tau, &j, cd.drift(), &target);
            let (ea, el) = (rel_err(&a, &a1), rel_err(&lam, &l1));
            assert!(ea < 1e-9 && el < 1e-9, "{name} ({trial}): vs the dense KKT solve q̈ {ea:e}, λ {el:e}");
            // every row independent: J̇ v by finite differences
            let (a2, l2) = dense_kkt(model, &q, &v, &tau, &j, &g, &target);
            let (ea, el) = (rel_err(&a, &a2), rel_err(&lam, &l2));
            assert!(ea < 1e-6 && el < 1e-6, "{name} ({trial}): vs the independent KKT q̈ {ea:e}, λ {el:e}");
            // the dynamics residual by RNEA: ID(q, v, q̈) = τ + Jᵀ λ
            let id = rnea(model, &mut Data::new(model), &q, &v, &a).unwrap().to_vec();
            let jtl: Vec<f64> = (0..model.nv).map(|k| (0..lam.len()).map(|r| j[r * model.nv + k] * lam[r]).sum()).collect();
            let rhs: Vec<f64> = tau.iter().zip(&jtl).map(|(t, x)| t + x).collect();
            assert!(rel_err(&id, &rhs) < 1e-10, "{name} ({trial}): RNEA(q, v, q̈) − τ − Jᵀλ {:e}", rel_err(&id, &rhs));
            // the constraint rows: J q̈ + J̇ v = target (J̇ v by finite differences)
            let ja = mat_vec(&j, &a);
            let res: Vec<f64> = ja.iter().zip(&g).map(|(x, y)| x + y).collect();
            assert!(rel_err(&res, &target) < 1e-6, "{name} ({trial}): J q̈ + J̇ v − target {:e}", rel_err(&res, &target));
            assert!(cd.residual() < 1e-9 * (1.0 + g.iter().fold(0.0f64, |m, x| m.max(x.abs()))), "{name}: residual {}", cd.residual());
        }
    }
}

#[test]
fn a_body_pinned_at_its_centre_of_mass_follows_eulers_equations() {
    // a free box whose body frame is at its centre of mass, held there by a point constraint:
    // ω̇ = I⁻¹(−ω × I ω), the centre does not accelerate, λ holds up its weight
    let xml = r#"<robot name="box"><link name="b"><inertial><origin xyz="0 0 0"/><mass value="2.5"/>
        <inertia ixx="0.3" iyy="0.5" izz="0.7" ixy="0.02" ixz="-0.01" iyz="0.03"/></inertial></link></robot>"#;
    let opts = urdf::UrdfOptions { floating_base: true, ..Default::default() };
    let model = urdf::model_from_urdf_str(xml, "<box>", &opts).unwrap();
    let f = frame_named(&model, "b");
    let mut cd = ConstraintData::new(&model, &[Constraint::point(&model, f).unwrap()]).unwrap();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(3);
    let i3 = treedyn::spatial::Mat3([[0.3, 0.02, -0.01], [0.02, 0.5, 0.03], [-0.01, 0.03, 0.7]]);
    for _ in 0..5 {
        let (q, v, _) = random_state(&model, &mut rng);
        let (a, lam) = constrained_dynamics(&model, &mut data, &mut cd, &q, &v, &[0.0; 6], &ProximalSettings::default()).unwrap();
        let w = Vec3([v[0], v[1], v[2]]);
        let vb = Vec3([v[3], v[4], v[5]]);
        // I ω̇ = −ω × I ω
        let iwd = i3.mul_vec(&Vec3([a[0], a[1], a[2]]));
        let want = -w.cross(&i3.mul_vec(&w));
        assert!((iwd - want).norm() < 1e-12, "I ω̇ {iwd:?} vs {want:?}");
        // the centre's classical acceleration R (v̇ + ω × v) is zero
        let vd = Vec3([a[3], a[4], a[5]]) + w.cross(&vb);
        assert!(vd.norm() < 1e-12, "centre acceleration {vd:?}");
        assert!((Vec3([lam[0], lam[1], lam[2]]) - Vec3([0.0, 0.0, 2.5 * 9.81])).norm() < 1e-12, "λ = {lam:?}");
    }
}

/// A pendulum held by a point: the same motion as the pendulum on a ball joint.
#[test]
fn a_body_held_by_a_point_moves_as_on_a_ball_joint() {
    let body = r#"<inertial><origin xyz="0.1 -0.05 -0.6" rpy="0.3 0.2 0.1"/><mass value="1.7"/>
        <inertia ixx="0.05" iyy="0.08" izz="0.03" ixy="0" ixz="0" iyz="0"/></inertial>"#;
    // the free body's frame is the pivot: a frame at its origin
    let free = format!(r#"<robot name="free"><link name="bob">{body}</link></robot>"#);
    let ball = format!(r#"<robot name="ball"><link name="base"/><link name="bob">{body}</link>
        <joint name="pivot" type="spherical"><parent link="base"/><child link="bob"/><origin xyz="0.2 0.1 1.0"/></joint></robot>"#);
    let fo = urdf::UrdfOptions { floating_base: true, ..Default::default() };
    let mf = urdf::model_from_urdf_str(&free, "<free>", &fo).unwrap();
    let mb = urdf::model_from_urdf_str(&ball, "<ball>", &Default::default()).unwrap();
    let pivot = Vec3([0.2, 0.1, 1.0]);
    let k = Constraint::point(&mf, frame_named(&mf, "bob")).unwrap().with_anchor(Transform::from_translation(pivot)).unwrap().with_baumgarte(50.0, 10.0).unwrap();
    let mut cd = ConstraintData::new(&mf, &[k]).unwrap();
    let (mut df, mut db) = (Data::new(&mf), Data::new(&mb));
    let mut rng = Rng::new(8);
    for _ in 0..5 {
        let (qb, vb, _) = random_state(&mb, &mut rng);
        let tb: Vec<f64> = (0..3).map(|_| rng.range(-2.0, 2.0)).collect();
        let ab = aba(&mb, &mut db, &qb, &vb, &tb, None).unwrap().to_vec();
        // the same state of the free body: orientation, origin at the pivot, ω, and v = 0 there
        let q = [pivot[0], pivot[1], pivot[2], qb[0], qb[1], qb[2], qb[3]];
        let v = [vb[0], vb[1], vb[2], 0.0, 0.0, 0.0];
        let tau = [tb[0], tb[1], tb[2], 0.0, 0.0, 0.0];
        let (a, lam) = constrained_dynamics(&mf, &mut df, &mut cd, &q, &v, &tau, &ProximalSettings::default()).unwrap();
        let (a, lam) = (a.to_vec(), lam.to_vec());
        assert!(rel_err(&a[..3], &ab) < 1e-12, "ω̇ {:?} vs the ball joint's {ab:?}", &a[..3]);
        // the pivot's classical acceleration is zero (at rest and in place: the gains do nothing)
        let w = Vec3([v[0], v[1], v[2]]);
        assert!((Vec3([a[3], a[4], a[5]]) + w.cross(&Vec3([v[3], v[4], v[5]]))).norm() < 1e-12);
        // λ is the joint's reaction: the force the ball joint transmits, in world axes
        rnea(&mb, &mut db, &qb, &vb, &ab).unwrap();
        let r = treedyn::spatial::Mat3::from_quaternion(qb[0], qb[1], qb[2], qb[3]);
        let reaction = r.mul_vec(&db.f[1].f);
        assert!((reaction - Vec3([lam[0], lam[1], lam[2]])).norm() < 1e-11, "λ {lam:?} vs the reaction {reaction:?}");
    }
}

#[test]
fn a_welded_body_does_not_accelerate_and_its_weld_takes_the_rnea_wrench() {
    let model = bundled("floating_body.urdf", true);
    let f = frame_named(&model, "body");
    let mut cd = ConstraintData::new(&model, &[Constraint::weld(&model, f).unwrap()]).unwrap();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(4);
    for _ in 0..5 {
        let (q, v, _) = random_state(&model, &mut rng);
        let (a, lam) = constrained_dynamics(&model, &mut data, &mut cd, &q, &v, &[0.0; 6], &ProximalSettings::default()).unwrap();
        let (a, lam) = (a.to_vec(), lam.to_vec());
        // the spatial acceleration of a welded frame is zero, so is the free-flyer's q̈
        assert!(a.iter().all(|x| x.abs() < 1e-12), "q̈ = {a:?}");
        // the weld supplies what RNEA(q, v, 0) asks of the base (body frame, at the origin),
        // seen world-aligned at the frame's origin (which is the body origin here)
        let c = bias_forces(&model, &mut Data::new(&model), &q, &v, None).unwrap().to_vec();
        let om = placement(&model, &q, f);
        let (n, fb) = (Vec3([c[0], c[1], c[2]]), Vec3([c[3], c[4], c[5]]));
        let want = [om.rot.mul_vec(&n).0, om.rot.mul_vec(&fb).0].concat();
        assert!(rel_err(&lam, &want) < 1e-12, "λ {lam:?} vs {want:?}");
    }
}

#[test]
fn whole_robot_newton_euler_holds() {
    // d/dt momentum (world frame, at the world origin) = m g + Σ constraint wrenches
    let (model, sets) = humanoid_sets();
    let mut rng = Rng::new(21);
    let mut data = Data::new(&model);
    let mass = model.total_mass();
    for (name, cases) in &sets {
        let cons = build(&model, cases);
        let mut cd = ConstraintData::new(&model, &cons).unwrap();
        for _ in 0..3 {
            let (q, v, _) = random_state(&model, &mut rng);
            let mut tau = random_tau(&model, &mut rng);
            tau[..6].fill(0.0); // no actuation of the free-flyer
            let (a, lam) = constrained_dynamics(&model, &mut data, &mut cd, &q, &v, &tau, &ProximalSettings::default()).unwrap();
            let (a, lam) = (a.to_vec(), lam.to_vec());
            // ḣ = ∂h/∂q v + h(q, q̈) (h is linear in v), the first by differences along q(t)
            let mut d = Data::new(&model);
            let h = |q: &[f64]| {
                let f = momentum(&model, &mut Data::new(&model), q, &v).unwrap();
                [f.n.0, f.f.0].concat()
            };
            let hq = dt_along(&model, &q, &v, &h);
            let ha = momentum(&model, &mut d, &q, &a).unwrap();
            let hdot = [Vec3([hq[0], hq[1], hq[2]]) + ha.n, Vec3([hq[3], hq[4], hq[5]]) + ha.f];
            // the external wrenches about the world origin: gravity at the centre of mass, λ
            let com = center_of_mass(&model, &mut d, &q).unwrap();
            let g = model.gravity * mass;
            let (mut n, mut f) = (com.cross(&g), g);
            let mut r = 0;
            for c in cases {
                let at = |fr: usize| placement(&model, &q, fr).trans;
                match c.spec {
                    Spec::Point(fr) => {
                        let l = Vec3([lam[r], lam[r + 1], lam[r + 2]]);
                        n += at(fr).cross(&l);
                        f += l;
                    }
                    Spec::Loop(fa, fb) => {
                        // internal: +λ at frame_b, −λ at frame_a
                        let l = Vec3([lam[r], lam[r + 1], lam[r + 2]]);
                        n += at(fb).cross(&l) - at(fa).cross(&l);
                    }
                    Spec::Weld(fr) => {
                        let (m, l) = (Vec3([lam[r], lam[r + 1], lam[r + 2]]), Vec3([lam[r + 3], lam[r + 4], lam[r + 5]]));
                        n += m + at(fr).cross(&l);
                        f += l;
                    }
                }
                r += rows(c);
            }
            let got = [hdot[0].0, hdot[1].0].concat();
            let want = [n.0, f.0].concat();
            assert!(rel_err(&got, &want) < 1e-7, "{name}: ḣ {got:?} vs external wrench {want:?}");
        }
    }
}

#[test]
fn impulses_stop_or_reverse_the_constrained_velocities_and_do_not_add_energy() {
    let (hm, hsets) = humanoid_sets();
    let mut all: Vec<(String, Model, Vec<Case>)> = hsets.into_iter().map(|(n, c)| (n.to_string(), hm.clone(), c)).collect();
    all.extend(random_sets());
    let mut rng = Rng::new(31);
    for (name, model, cases) in &all {
        let cons = build(model, cases);
        let mut cd = ConstraintData::new(model, &cons).unwrap();
        let mut data = Data::new(model);
        let (q, v, _) = random_state(model, &mut rng);
        let (j, _, _) = reference_rows(model, &q, &v, cases);
        let ke0 = kinetic_energy(model, &mut Data::new(model), &q, &v).unwrap();
        let mm = crba(model, &mut Data::new(model), &q).unwrap().to_vec();
        let jv = mat_vec(&j, &v);
        for r in [0.0, 0.3, 1.0] {
            let (vp, p) = impulse_dynamics(model, &mut data, &mut cd, &q, &v, r, &ProximalSettings::default()).unwrap();
            let (vp, p) = (vp.to_vec(), p.to_vec());
            let jvp = mat_vec(&j, &vp);
            let want: Vec<f64> = jv.iter().map(|x| -r * x).collect();
            assert!(rel_err(&jvp, &want) < 1e-10, "{name}, r = {r}: J v⁺ + r J v⁻ {:e}", rel_err(&jvp, &want));
            // M (v⁺ − v⁻) = Jᵀ P
            let dv: Vec<f64> = vp.iter().zip(&v).map(|(a, b)| a - b).collect();
            let lhs = mat_vec(&mm, &dv);
            let rhs: Vec<f64> = (0..model.nv).map(|k| (0..p.len()).map(|i| j[i * model.nv + k] * p[i]).sum()).collect();
            assert!(rel_err(&lhs, &rhs) < 1e-10, "{name}, r = {r}: M Δv − Jᵀ P {:e}", rel_err(&lhs, &rhs));
            let ke = kinetic_energy(model, &mut Data::new(model), &q, &vp).unwrap();
            assert!(ke <= ke0 * (1.0 + 1e-12) + 1e-12, "{name}, r = {r}: the impact added energy ({ke0} → {ke})");
            if r == 1.0 {
                assert!((ke - ke0).abs() <= 1e-10 * (1.0 + ke0), "{name}: an elastic impact keeps the energy ({ke0} → {ke})");
            }
        }
    }
}

/// Central differences of the dynamics (q̈ and λ stacked) along a direction's coordinates.
fn fd_dynamics(model: &Model, cd: &mut ConstraintData, q: &[f64], v: &[f64], tau: &[f64], which: usize) -> Vec<f64> {
    let nv = model.nv;
    let m = cd.rows();
    let mut data = Data::new(model);
    let eps = 1e-6;
    let mut out = vec![0.0; (nv + m) * nv];
    for k in 0..nv {
        let mut eval = |s: f64| -> Vec<f64> {
            let mut dk = vec![0.0; nv];
            dk[k] = s;
            let (mut qq, mut vv, mut tt) = (q.to_vec(), v.to_vec(), tau.to_vec());
            match which {
                0 => integrate(model, q, &dk, 1.0, &mut qq).unwrap(),
                1 => vv[k] += s,
                _ => tt[k] += s,
            }
            let (a, l) = constrained_dynamics(model, &mut data, cd, &qq, &vv, &tt, &ProximalSettings::default()).unwrap();
            [a, l].concat()
        };
        let (p, n) = (eval(eps), eval(-eps));
        for r in 0..nv + m {
            out[r * nv + k] = (p[r] - n[r]) / (2.0 * eps);
        }
    }
    out
}

#[test]
fn derivatives_match_finite_differences() {
    let (hm, hsets) = humanoid_sets();
    let mut all: Vec<(String, Model, Vec<Case>)> = hsets.into_iter().map(|(n, c)| (n.to_string(), hm.clone(), c)).collect();
    all.extend(random_sets());
    let mut rng = Rng::new(41);
    for (name, model, cases) in &all {
        let nv = model.nv;
        let cons = build(model, cases);
        let mut cd = ConstraintData::new(model, &cons).unwrap();
        let mut fd_cd = ConstraintData::new(model, &cons).unwrap();
        let mut data = Data::new(model);
        let (q, v, _) = random_state(model, &mut rng);
        let tau = random_tau(model, &mut rng);
        let (a0, l0) = {
            let (a, l) = constrained_dynamics(model, &mut data, &mut cd, &q, &v, &tau, &ProximalSettings::default()).unwrap();
            (a.to_vec(), l.to_vec())
        };
        let d = constrained_dynamics_derivatives(model, &mut data, &mut cd, &q, &v, &tau, &ProximalSettings::default()).unwrap();
        let got = [
            [d.ddq_dq, d.dlambda_dq].concat(),
            [d.ddq_dv, d.dlambda_dv].concat(),
            [d.ddq_dtau, d.dlambda_dtau].concat(),
        ];
        assert!(rel_err(cd.ddq(), &a0) < 1e-14 && rel_err(cd.lambda(), &l0) < 1e-14, "{name}: the derivatives' q̈, λ");
        for (which, what) in ["q", "v", "tau"].iter().enumerate() {
            let fd = fd_dynamics(model, &mut fd_cd, &q, &v, &tau, which);
            let m = cd.rows();
            let ea = rel_err(&got[which][..nv * nv], &fd[..nv * nv]);
            let el = rel_err(&got[which][nv * nv..], &fd[nv * nv..(nv + m) * nv]);
            assert!(ea < 1e-6, "{name}: ∂q̈/∂{what} vs FD {ea:e}");
            assert!(el < 1e-6, "{name}: ∂λ/∂{what} vs FD {el:e}");
        }
    }
}

/// A planar four-bar: three links on z hinges from the ground, the third link's tip held at a
/// ground point by a loop. The loop's z row is redundant (every motion is in the plane).
fn four_bar() -> (Model, Vec<Constraint>) {
    let link = |name: &str, l: f64| {
        format!(
            r#"<link name="{name}"><inertial><origin xyz="{} 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial></link>"#,
            l / 2.0,
            i = l * l / 12.0
        )
    };
    let xml = format!(
        r#"<robot name="four_bar"><link name="ground"/>{}{}{}<link name="tip"/><link name="pivot"/>
        <joint name="j1" type="continuous"><parent link="ground"/><child link="crank"/><axis xyz="0 0 1"/></joint>
        <joint name="j2" type="continuous"><parent link="crank"/><child link="coupler"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/></joint>
        <joint name="j3" type="continuous"><parent link="coupler"/><child link="rocker"/><origin xyz="1.0 0 0"/><axis xyz="0 0 1"/></joint>
        <joint name="t" type="fixed"><parent link="rocker"/><child link="tip"/><origin xyz="0.8 0 0"/></joint>
        <joint name="p" type="fixed"><parent link="ground"/><child link="pivot"/><origin xyz="0.9 0 0"/></joint></robot>"#,
        link("crank", 0.3),
        link("coupler", 1.0),
        link("rocker", 0.8)
    );
    let model = urdf::model_from_urdf_str(&xml, "<four bar>", &Default::default()).unwrap();
    let k = Constraint::r#loop(&model, frame_named(&model, "pivot"), frame_named(&model, "tip")).unwrap();
    (model, vec![k])
}

/// A configuration of the four-bar that closes the loop: crank angle θ1, the rest by the circle
/// intersection of the coupler and rocker.
fn four_bar_state(t1: f64, w1: f64) -> (Vec<f64>, Vec<f64>) {
    let (a, b, c, d) = (0.3, 1.0, 0.8, 0.9);
    let p = Vec3([a * t1.cos(), a * t1.sin(), 0.0]);
    let gp = Vec3([d, 0.0, 0.0]);
    let e = gp - p;
    let l = e.norm();
    let x = (b * b - c * c + l * l) / (2.0 * l);
    let h = (b * b - x * x).sqrt();
    let u = e * (1.0 / l);
    let n = Vec3([-u[1], u[0], 0.0]);
    let knee = p + u * x + n * h;
    let phi2 = (knee[1] - p[1]).atan2(knee[0] - p[0]);
    let phi3 = (gp[1] - knee[1]).atan2(gp[0] - knee[0]);
    let q = vec![t1, phi2 - t1, phi3 - phi2];
    // velocities closing the loop: the tip's in-plane velocity zero, solve for w2, w3 given w1
    let (pk, pt) = (knee, gp);
    // tip velocity = w1 ẑ×(pt) + w2 ẑ×(pt − p) + w3 ẑ×(pt − pk), in-plane: 2 equations
    let z = Vec3([0.0, 0.0, 1.0]);
    let (c1, c2, c3) = (z.cross(&pt), z.cross(&(pt - p)), z.cross(&(pt - pk)));
    let det = c2[0] * c3[1] - c2[1] * c3[0];
    let (rx, ry) = (-w1 * c1[0], -w1 * c1[1]);
    let w2 = (rx * c3[1] - ry * c3[0]) / det;
    let w3 = (c2[0] * ry - c2[1] * rx) / det;
    (q, vec![w1, w2, w3])
}

#[test]
fn redundant_constraints_need_mu_and_converge_with_it() {
    let (model, cons) = four_bar();
    let mut cd = ConstraintData::new(&model, &cons).unwrap();
    let mut data = Data::new(&model);
    let (q, v) = four_bar_state(0.7, 1.3);
    // the loop is closed at this state
    let gap = placement(&model, &q, frame_named(&model, "tip")).trans - placement(&model, &q, frame_named(&model, "pivot")).trans;
    assert!(gap.norm() < 1e-12, "gap {gap:?}");
    let tau = [0.4, -0.2, 0.1];
    let err = constrained_dynamics(&model, &mut data, &mut cd, &q, &v, &tau, &ProximalSettings::default()).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("redundant") && msg.contains("mu > 0") && msg.contains("constraints[0]") && msg.contains("loop of frame 'tip' on frame 'pivot'"), "{msg}");
    let err = impulse_dynamics(&model, &mut data, &mut cd, &q, &v, 0.0, &ProximalSettings::default()).unwrap_err();
    assert!(err.to_string().contains("mu > 0"), "{err}");
    // with mu > 0: converged, the constraint rows hold, and q̈ does not depend on mu
    let mut results = Vec::new();
    for mu in [1e-8, 1e-6, 1e-3] {
        let s = ProximalSettings { mu, ..Default::default() };
        let (a, lam) = constrained_dynamics(&model, &mut data, &mut cd, &q, &v, &tau, &s).unwrap();
        let (a, lam) = (a.to_vec(), lam.to_vec());
        assert!(cd.iterations() >= 1 && cd.iterations() < 100, "mu = {mu}: {} iterations", cd.iterations());
        assert!(cd.residual() <= 1e-12 * 10.0, "mu = {mu}: residual {}", cd.residual());
        let (j, g, _) = reference_rows(&model, &q, &v, &[case(Spec::Loop(frame_named(&model, "pivot"), frame_named(&model, "tip")))]);
        let res: Vec<f64> = mat_vec(&j, &a).iter().zip(&g).map(|(x, y)| x + y).collect();
        assert!(res.iter().all(|x| x.abs() < 1e-6), "mu = {mu}: J q̈ + J̇ v = {res:?}");
        // the redundant z row carries no force (the least-norm λ)
        assert!(lam[2].abs() < 1e-9 * (1.0 + lam[0].abs() + lam[1].abs()), "mu = {mu}: λ = {lam:?}");
        results.push(a);
    }
    assert!(rel_err(&results[0], &results[2]) < 1e-9, "q̈ with mu 1e-8 {:?} and 1e-3 {:?}", results[0], results[2]);
    // the derivatives with mu > 0 match finite differences of the mu > 0 dynamics
    let s = ProximalSettings { mu: 1e-6, ..Default::default() };
    let d = constrained_dynamics_derivatives(&model, &mut data, &mut cd, &q, &v, &tau, &s).unwrap();
    let dq = d.ddq_dtau.to_vec();
    let mut cd2 = ConstraintData::new(&model, &cons).unwrap();
    let eps = 1e-6;
    for k in 0..3 {
        let mut tp = tau.to_vec();
        tp[k] += eps;
        let ap = constrained_dynamics(&model, &mut data, &mut cd2, &q, &v, &tp, &s).unwrap().0.to_vec();
        tp[k] -= 2.0 * eps;
        let an = constrained_dynamics(&model, &mut data, &mut cd2, &q, &v, &tp, &s).unwrap().0.to_vec();
        for r in 0..3 {
            let fd = (ap[r] - an[r]) / (2.0 * eps);
            assert!((dq[r * 3 + k] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "∂q̈/∂τ [{r}, {k}] = {} vs FD {fd}", dq[r * 3 + k]);
        }
    }
    // an impact with mu > 0 stops the tip (in the plane; the z row is zero anyway)
    let s = ProximalSettings { mu: 1e-8, ..Default::default() };
    let vm = [0.5, -1.0, 2.0];
    let (vp, _) = impulse_dynamics(&model, &mut data, &mut cd, &q, &vm, 0.0, &s).unwrap();
    let (j, _, _) = reference_rows(&model, &q, &v, &[case(Spec::Loop(frame_named(&model, "pivot"), frame_named(&model, "tip")))]);
    assert!(mat_vec(&j, vp).iter().all(|x| x.abs() < 1e-9), "J v⁺ = {:?}", mat_vec(&j, vp));
}

#[test]
fn conflicting_constraints_do_not_converge_and_say_so() {
    // a point on a one-hinge pendulum's bob, held where it cannot reach with kp > 0 pulling it
    // off its circle is fine (a target acceleration); two rows asking a 1-DoF arm for a motion
    // out of its plane are conflicting: the proximal iterations cannot meet them
    let xml = r#"<robot name="p"><link name="base"/><link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="1"/>
        <inertia ixx="0.01" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link><link name="tip"/>
        <joint name="hinge" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
        <joint name="t" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="1 0 0"/></joint></robot>"#;
    let model = urdf::model_from_urdf_str(xml, "<pendulum>", &Default::default()).unwrap();
    let k = Constraint::point(&model, frame_named(&model, "tip")).unwrap();
    let mut cd = ConstraintData::new(&model, &[k]).unwrap();
    let mut data = Data::new(&model);
    let q = vec![0.3; model.nq];
    let v = vec![0.5; model.nv];
    let tau = vec![0.0; model.nv];
    let s = ProximalSettings { mu: 1e-3, max_iter: 20, tolerance: 1e-12 };
    let err = constrained_dynamics(&model, &mut data, &mut cd, &q, &v, &tau, &s).unwrap_err().to_string();
    assert!(err.contains("did not converge") && err.contains("20 iterations"), "{err}");
}

#[test]
fn bad_input_is_an_error_naming_it() {
    let (model, sets) = humanoid_sets();
    let cons = build(&model, &sets[0].1);
    let mut cd = ConstraintData::new(&model, &cons).unwrap();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(2);
    let (q, v, _) = random_state(&model, &mut rng);
    let tau = vec![0.0; model.nv];
    let s = ProximalSettings::default();
    let msg = |e: Error| e.to_string();
    // frames
    assert!(msg(Constraint::point(&model, 10_000).unwrap_err()).contains("out of range"));
    let arm = bundled("arm7.urdf", false);
    let world = (0..arm.frames.len()).find(|&f| arm.frames[f].body == 0).unwrap();
    let e = msg(Constraint::weld(&arm, world).unwrap_err());
    assert!(e.contains("fixed root") && e.contains("'frame'"), "{e}");
    let lf = frame_named(&model, "left_foot");
    let e = msg(Constraint::r#loop(&model, lf, lf).unwrap_err());
    assert!(e.contains("both on body"), "{e}");
    // gains, anchors
    assert!(msg(Constraint::point(&model, lf).unwrap().with_baumgarte(-1.0, 0.0).unwrap_err()).contains("'kp'"));
    assert!(msg(Constraint::point(&model, lf).unwrap().with_baumgarte(0.0, f64::NAN).unwrap_err()).contains("'kd'"));
    let bad = Transform::new(treedyn::spatial::Mat3::diag(2.0), Vec3::ZERO);
    assert!(msg(Constraint::weld(&model, lf).unwrap().with_anchor(bad).unwrap_err()).contains("rotation"));
    let e = msg(ConstraintData::new(&model, &[Constraint::point(&model, lf).unwrap().with_baumgarte(5.0, 0.0).unwrap()]).unwrap_err());
    assert!(e.contains("constraints[0]") && e.contains("needs an anchor"), "{e}");
    // settings
    for (st, name) in [
        (ProximalSettings { mu: -1.0, ..s }, "'mu'"),
        (ProximalSettings { mu: f64::INFINITY, ..s }, "'mu'"),
        (ProximalSettings { max_iter: 0, ..s }, "'max_iter'"),
        (ProximalSettings { tolerance: 0.0, ..s }, "'tolerance'"),
    ] {
        let e = msg(constrained_dynamics(&model, &mut data, &mut cd, &q, &v, &tau, &st).unwrap_err());
        assert!(e.contains(name), "{e}");
    }
    // states
    let mut qn = q.clone();
    qn[8] = f64::NAN;
    assert!(matches!(constrained_dynamics(&model, &mut data, &mut cd, &qn, &v, &tau, &s), Err(Error::NonFinite { ref argument, .. }) if argument == "q"));
    assert!(matches!(constrained_dynamics(&model, &mut data, &mut cd, &q, &v[1..], &tau, &s), Err(Error::Dimension { ref argument, .. }) if argument == "v"));
    assert!(matches!(constrained_dynamics_derivatives(&model, &mut data, &mut cd, &q, &v, &tau[1..], &s), Err(Error::Dimension { ref argument, .. }) if argument == "tau"));
    assert!(matches!(impulse_dynamics(&model, &mut data, &mut cd, &q, &v[1..], 0.0, &s), Err(Error::Dimension { ref argument, .. }) if argument == "v_minus"));
    for r in [-0.1, 1.5, f64::NAN] {
        assert!(msg(impulse_dynamics(&model, &mut data, &mut cd, &q, &v, r, &s).unwrap_err()).contains("'restitution'"));
    }
    // a workspace of another model
    let other = bundled("arm7.urdf", false);
    let e = msg(constrained_dynamics(&other, &mut Data::new(&other), &mut cd, &vec![0.0; other.nq], &vec![0.0; other.nv], &vec![0.0; other.nv], &s).unwrap_err());
    assert!(e.contains("made for a model"), "{e}");
    // an empty set is plain forward dynamics
    let mut empty = ConstraintData::new(&model, &[]).unwrap();
    let (a, lam) = constrained_dynamics(&model, &mut data, &mut empty, &q, &v, &tau, &s).unwrap();
    assert!(lam.is_empty());
    let a = a.to_vec();
    let want = aba(&model, &mut Data::new(&model), &q, &v, &tau, None).unwrap().to_vec();
    assert!(rel_err(&a, &want) < 1e-10);
}
