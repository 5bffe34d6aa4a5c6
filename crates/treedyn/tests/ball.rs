//! Ball (spherical) joints against closed forms: a rigid body on a ball joint (M, gravity, Euler's
//! equations about the fixed point, ABA, Coriolis, energies, Jacobians), a spherical pendulum's
//! conserved energy and vertical angular momentum, a ball joint turning about one axis against a
//! revolute joint; integrate/difference round trips near 0 and π, the joint's Lie-group Jacobians
//! against finite differences and the free-flyer's rotational block; uniform random rotations;
//! URDF loading; bad quaternions named by joint.
mod common;
use common::*;
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::*;

const PI: f64 = std::f64::consts::PI;

/// A URDF with one body (mass `m`, CoM `r` in the child frame, principal inertia `diag` turned by
/// `rpy`) on a spherical joint placed at `xyz`/`jrpy` in a massless base.
fn one_body(m: f64, r: [f64; 3], diag: [f64; 3], rpy: [f64; 3], xyz: [f64; 3], jrpy: [f64; 3]) -> Model {
    let xml = format!(
        r#"<robot name="ball"><link name="base"/>
        <link name="body"><inertial><origin xyz="{} {} {}" rpy="{} {} {}"/><mass value="{m}"/>
          <inertia ixx="{}" iyy="{}" izz="{}" ixy="0" ixz="0" iyz="0"/></inertial></link>
        <joint name="ball" type="spherical"><parent link="base"/><child link="body"/>
          <origin xyz="{} {} {}" rpy="{} {} {}"/></joint></robot>"#,
        r[0], r[1], r[2], rpy[0], rpy[1], rpy[2], diag[0], diag[1], diag[2], xyz[0], xyz[1], xyz[2], jrpy[0], jrpy[1], jrpy[2]
    );
    model_from_urdf_str(&xml, "ball.urdf", &UrdfOptions::default()).unwrap()
}

fn vec3(x: &[f64]) -> Vec3 {
    Vec3::new(x[0], x[1], x[2])
}

fn mat3(m: &[f64], n: usize) -> Mat3 {
    Mat3(std::array::from_fn(|r| std::array::from_fn(|c| m[r * n + c])))
}

/// `m⁻¹ b` for a 3 × 3 matrix by its adjugate (independent of the library's factorisations).
fn solve3(m: &Mat3, b: &Vec3) -> Vec3 {
    let a = &m.0;
    let c0 = Vec3(a[1]).cross(&Vec3(a[2]));
    let c1 = Vec3(a[2]).cross(&Vec3(a[0]));
    let c2 = Vec3(a[0]).cross(&Vec3(a[1]));
    let det = Vec3(a[0]).dot(&c0);
    (c0 * b[0] + c1 * b[1] + c2 * b[2]) * (1.0 / det)
}

fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let e = rel_err(got, want);
    assert!(e < tol, "{what}: relative error {e:e}\n got {got:?}\nwant {want:?}");
}

#[test]
fn a_body_on_a_ball_joint_matches_the_closed_forms() {
    let mut rng = Rng::new(31);
    let (m, r, rpy) = (2.5, [0.1, -0.3, 0.45], [0.4, -0.7, 1.1]);
    let model = one_body(m, r, [0.04, 0.05, 0.07], rpy, [0.2, -0.1, 0.5], [0.3, 0.2, -0.6]);
    assert_eq!((model.nq, model.nv), (4, 3));
    assert!(matches!(model.joints[1].model, JointModel::Spherical));
    let ic = Mat3::from_rpy(rpy[0], rpy[1], rpy[2]).mul_mat(&Mat3([[0.04, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.07]])).mul_mat(&Mat3::from_rpy(rpy[0], rpy[1], rpy[2]).transpose());
    let rv = Vec3(r);
    // inertia about the joint: I_c + m [r]×ᵀ[r]×
    let mass_matrix = ic + rv.skew().transpose().mul_mat(&rv.skew()) * m;
    let placement = model.joints[1].placement;
    let mut no_gravity = model.clone();
    no_gravity.set_gravity(Vec3::ZERO);
    let mut data = Data::new(&model);
    for _ in 0..20 {
        let (q, v, a) = random_state(&model, &mut rng);
        let (w, dw) = (vec3(&v), vec3(&a));
        let rot = placement.rot.mul_mat(&Mat3::from_quaternion(q[0], q[1], q[2], q[3])); // world_R_body
        // M, constant in the child frame
        let mq = crba(&model, &mut data, &q).unwrap().to_vec();
        close("M", &mq, &mass_matrix.0.concat(), 1e-14);
        // the gravity torque r × (m Rᵀ g) is held by g(q) = −r × (m Rᵀ g)
        let gq = gravity_forces(&model, &mut data, &q).unwrap().to_vec();
        let held = -rv.cross(&(rot.tr_mul_vec(&model.gravity) * m));
        close("g(q)", &gq, &held.0, 1e-14);
        // rotation about a fixed point: τ = M ω̇ + ω × (M ω) (+ g(q))
        let euler = mass_matrix.mul_vec(&dw) + w.cross(&mass_matrix.mul_vec(&w));
        close("RNEA without gravity", rnea(&no_gravity, &mut data, &q, &v, &a).unwrap(), &euler.0, 1e-14);
        close("RNEA", rnea(&model, &mut data, &q, &v, &a).unwrap(), &(euler + held).0, 1e-14);
        // forward dynamics: ω̇ = M⁻¹(τ − ω × M ω − g)
        let tau = vec3(&a) * 3.0;
        let want = solve3(&mass_matrix, &(tau - w.cross(&mass_matrix.mul_vec(&w)) - held));
        close("ABA", aba(&model, &mut data, &q, &v, &tau.0, None).unwrap(), &want.0, 1e-13);
        close("LTDL forward dynamics", forward_dynamics_crba(&model, &mut data, &q, &v, &tau.0, None).unwrap(), &want.0, 1e-13);
        let minv = inverse_mass_matrix(&model, &mut data, &q).unwrap().to_vec();
        close("M⁻¹ M", &mat3(&minv, 3).mul_mat(&mass_matrix).0.concat(), &Mat3::IDENTITY.0.concat(), 1e-13);
        // C(q, v) v = ω × M ω
        let c = coriolis_matrix(&model, &mut data, &q, &v).unwrap().to_vec();
        close("C v", &mat3(&c, 3).mul_vec(&w).0, &w.cross(&mass_matrix.mul_vec(&w)).0, 1e-14);
        // energies: ½ ωᵀ M ω and −m g·(p_joint + R r)
        let (t, u) = mechanical_energy(&model, &mut data, &q, &v).unwrap();
        assert!((t - 0.5 * w.dot(&mass_matrix.mul_vec(&w))).abs() < 1e-14 * t.max(1.0));
        let com = placement.trans + rot.mul_vec(&rv);
        assert!((u + m * model.gravity.dot(&com)).abs() < 1e-13, "U {u}");
        // Jacobians of the body's frame (its origin is the joint's): local [1; 0], world
        // [R; p × R], local-world-aligned [R; 0]
        let f = model.frame_id("body").unwrap();
        let jl = frame_jacobian(&model, &mut data, &q, f, ReferenceFrame::Local).unwrap().to_vec();
        let mut want = [0.0; 18];
        for k in 0..3 {
            want[k * 3 + k] = 1.0;
        }
        close("local Jacobian", &jl, &want, 1e-15);
        let jw = frame_jacobian(&model, &mut data, &q, f, ReferenceFrame::World).unwrap().to_vec();
        let jlwa = frame_jacobian(&model, &mut data, &q, f, ReferenceFrame::LocalWorldAligned).unwrap().to_vec();
        for k in 0..3 {
            let axis = rot.col(k);
            let lin = placement.trans.cross(&axis);
            for row in 0..3 {
                assert!((jw[row * 3 + k] - axis[row]).abs() < 1e-15 && (jw[(row + 3) * 3 + k] - lin[row]).abs() < 1e-15);
                assert!((jlwa[row * 3 + k] - axis[row]).abs() < 1e-15 && jlwa[(row + 3) * 3 + k].abs() < 1e-15);
            }
        }
    }
}

#[test]
fn a_body_with_its_com_at_the_joint_follows_eulers_equations() {
    let mut rng = Rng::new(32);
    let rpy = [-0.3, 0.8, 0.2];
    let model = one_body(1.7, [0.0; 3], [0.02, 0.06, 0.07], rpy, [0.0; 3], [0.0; 3]);
    let ic = Mat3::from_rpy(rpy[0], rpy[1], rpy[2]).mul_mat(&Mat3([[0.02, 0.0, 0.0], [0.0, 0.06, 0.0], [0.0, 0.0, 0.07]])).mul_mat(&Mat3::from_rpy(rpy[0], rpy[1], rpy[2]).transpose());
    let mut data = Data::new(&model);
    for _ in 0..20 {
        let (q, v, a) = random_state(&model, &mut rng);
        let (w, dw) = (vec3(&v), vec3(&a));
        // gravity has no lever: τ = I ω̇ + ω × (I ω)
        let euler = ic.mul_vec(&dw) + w.cross(&ic.mul_vec(&w));
        close("RNEA", rnea(&model, &mut data, &q, &v, &a).unwrap(), &euler.0, 1e-14);
        let free = aba(&model, &mut data, &q, &v, &[0.0; 3], None).unwrap().to_vec();
        close("torque-free ABA", &free, &solve3(&ic, &-w.cross(&ic.mul_vec(&w))).0, 1e-13);
    }
}

/// A spherical pendulum: a 1 kg bob 1 m below the pivot (small inertia of its own).
fn spherical_pendulum() -> Model {
    one_body(1.0, [0.0, 0.0, -1.0], [1e-3, 1e-3, 1e-3], [0.0; 3], [0.0; 3], [0.0; 3])
}

#[test]
fn a_spherical_pendulum_conserves_energy_and_vertical_angular_momentum() {
    let model = spherical_pendulum();
    let mut q0 = vec![0.0; 4];
    // tilted 1 rad from hanging, spinning about the vertical and swinging
    integrate(&model, &[1.0, 0.0, 0.0, 0.0], &[1.0, 0.0, 0.0], 1.0, &mut q0).unwrap();
    let v0 = [0.3, -0.8, 1.5];
    let mut data = Data::new(&model);
    let lz0 = momentum(&model, &mut data, &q0, &v0).unwrap().n[2];
    for (integrator, dt, tol) in [(Integrator::Rk4, 1e-3, 1e-9), (Integrator::Dopri5 { rtol: 1e-10, atol: 1e-12 }, 1e-2, 1e-7)] {
        let opts = SimOptions { t1: 5.0, dt, integrator, ..Default::default() };
        let tr = simulate(&model, &q0, &v0, &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap();
        let e: Vec<f64> = tr.kinetic_energy.iter().zip(&tr.potential_energy).map(|(t, u)| t + u).collect();
        let drift = e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max) / e[0].abs();
        assert!(drift < tol, "{integrator:?}: energy drift {drift:e}");
        for k in 0..tr.len() {
            let (q, v) = (&tr.q[4 * k..4 * k + 4], &tr.v[3 * k..3 * k + 3]);
            let n2: f64 = q.iter().map(|x| x * x).sum();
            assert!((n2 - 1.0).abs() < 1e-14, "quaternion norm² {n2} at sample {k}");
            let lz = momentum(&model, &mut data, q, v).unwrap().n[2];
            assert!((lz - lz0).abs() < tol * 10.0 * lz0.abs(), "{integrator:?}: L_z {lz} vs {lz0} at sample {k}");
        }
        // it really moves in three dimensions: the bob leaves the plane it started in
        let last = &tr.q[tr.q.len() - 4..];
        let mut d = [0.0; 3];
        difference(&model, &q0, last, &mut d).unwrap();
        assert!(d.iter().map(|x| x * x).sum::<f64>().sqrt() > 0.5, "{d:?}");
    }
}

#[test]
fn rk4_is_fourth_order_on_a_ball_joint() {
    let model = spherical_pendulum();
    let q0 = [0.9, 0.3, -0.2, 0.1].map(|x: f64| x / (0.81f64 + 0.09 + 0.04 + 0.01).sqrt());
    let v0 = [2.0, -1.0, 3.0];
    let run = |dt: f64| {
        let opts = SimOptions { t1: 1.0, dt, integrator: Integrator::Rk4, ..Default::default() };
        let tr = simulate(&model, &q0, &v0, &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap();
        tr.q[tr.q.len() - 4..].to_vec()
    };
    let reference = run(1e-4);
    let err = |dt: f64| {
        let mut d = [0.0; 3];
        difference(&model, &reference, &run(dt), &mut d).unwrap();
        d.iter().map(|x| x * x).sum::<f64>().sqrt()
    };
    let ratio = err(0.02) / err(0.01);
    assert!((ratio / 16.0 - 1.0).abs() < 0.15, "error ratio {ratio}");
}

/// A two-link chain whose first joint is `first` (a ball joint or a revolute joint about y).
fn chain(first: &str) -> Model {
    let mut rng = Rng::new(33);
    let mut inertial = |m: f64| {
        format!(
            r#"<inertial><origin xyz="{} {} {}" rpy="{} {} {}"/><mass value="{m}"/><inertia ixx="0.03" iyy="0.04" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial>"#,
            rng.range(-0.2, 0.2),
            rng.range(-0.2, 0.2),
            rng.range(-0.6, -0.2),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0)
        )
    };
    let xml = format!(
        r#"<robot name="chain"><link name="base"/><link name="l1">{}</link><link name="l2">{}</link>
        <joint name="j1" type="{first}"><parent link="base"/><child link="l1"/><origin xyz="0.1 0 0.2" rpy="0.3 0 0.4"/><axis xyz="0 1 0"/></joint>
        <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0 0.1 -0.5"/><axis xyz="0 1 0"/></joint>
        </robot>"#,
        inertial(1.5),
        inertial(0.8)
    );
    model_from_urdf_str(&xml, "chain.urdf", &UrdfOptions::default()).unwrap()
}

#[test]
fn a_ball_joint_turning_about_one_axis_is_a_revolute_joint() {
    let (ball, hinge) = (chain("spherical"), chain("continuous"));
    assert_eq!((ball.nv, hinge.nv), (4, 2));
    let (mut db, mut dh) = (Data::new(&ball), Data::new(&hinge));
    let mut rng = Rng::new(34);
    for _ in 0..10 {
        let (th, th2) = (rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
        let (w, w2, dw, dw2) = (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        let qb = [(0.5 * th).cos(), 0.0, (0.5 * th).sin(), 0.0, th2];
        let (vb, ab) = ([0.0, w, 0.0, w2], [0.0, dw, 0.0, dw2]);
        let (qh, vh, ah) = ([th, th2], [w, w2], [dw, dw2]);
        // the y torque of the ball joint is the hinge's torque (x and z hold the constraint)
        let tb = rnea(&ball, &mut db, &qb, &vb, &ab).unwrap().to_vec();
        let t_hinge = rnea(&hinge, &mut dh, &qh, &vh, &ah).unwrap().to_vec();
        close("τ", &[tb[1], tb[3]], &t_hinge, 1e-14);
        let mb = crba(&ball, &mut db, &qb).unwrap().to_vec();
        let mh = crba(&hinge, &mut dh, &qh).unwrap().to_vec();
        close("M", &[mb[4 + 1], mb[4 + 3], mb[3 * 4 + 1], mb[3 * 4 + 3]], &mh, 1e-14);
        let (eb, eh) = (kinetic_energy(&ball, &mut db, &qb, &vb).unwrap(), kinetic_energy(&hinge, &mut dh, &qh, &vh).unwrap());
        assert!((eb - eh).abs() < 1e-14 * eh.max(1.0), "kinetic energy {eb} vs {eh}");
    }
}

#[test]
fn integrate_and_difference_round_trip_near_zero_and_pi() {
    let model = spherical_pendulum();
    let mut rng = Rng::new(35);
    let mut q0 = [0.0; 4];
    for &th in &[0.0, 1e-300, 1e-12, 1e-8, 1e-4, 0.5, 2.0, 3.0, PI - 1e-6, PI - 1e-9] {
        for _ in 0..20 {
            random_configuration(&model, &mut rng, &mut q0).unwrap();
            let axis = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            let v = axis * (th / axis.norm());
            let mut q1 = [0.0; 4];
            integrate(&model, &q0, &v.0, 1.0, &mut q1).unwrap();
            let n2: f64 = q1.iter().map(|x| x * x).sum();
            assert!((n2 - 1.0).abs() < 1e-15);
            let mut d = [0.0; 3];
            difference(&model, &q0, &q1, &mut d).unwrap();
            let e = (vec3(&d) - v).norm();
            assert!(e < 1e-15 + 2e-15 * th, "θ = {th:e}: difference − v = {e:e}");
            // and back: integrate(q0, q1 ⊖ q0) is q1 (as a rotation)
            let mut back = [0.0; 4];
            integrate(&model, &q0, &d, 1.0, &mut back).unwrap();
            let same = back.iter().zip(&q1).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            let opposite = back.iter().zip(&q1).map(|(a, b)| (a + b).abs()).fold(0.0, f64::max);
            assert!(same.min(opposite) < 1e-15, "θ = {th:e}: {back:?} vs {q1:?}");
        }
    }
    // beyond π the difference is the shorter rotation the other way; at π one of the two
    let n = Vec3::new(0.48, -0.6, 0.64);
    for th in [PI + 1e-9, 4.0, 2.0 * PI - 1e-3] {
        let mut q1 = [0.0; 4];
        integrate(&model, &q0, &(n * th).0, 1.0, &mut q1).unwrap();
        let mut d = [0.0; 3];
        difference(&model, &q0, &q1, &mut d).unwrap();
        assert!((vec3(&d) - n * (th - 2.0 * PI)).norm() < 1e-14, "θ = {th}: {d:?}");
    }
    let mut q1 = [0.0; 4];
    integrate(&model, &q0, &(n * PI).0, 1.0, &mut q1).unwrap();
    let mut d = [0.0; 3];
    difference(&model, &q0, &q1, &mut d).unwrap();
    assert!((vec3(&d).norm() - PI).abs() < 1e-15 && ((vec3(&d) - n * PI).norm() < 1e-7 || (vec3(&d) + n * PI).norm() < 1e-7), "{d:?}");
    // q and −q are the same configuration
    let neg = q0.map(|x| -x);
    difference(&model, &q0, &neg, &mut d).unwrap();
    assert!(vec3(&d).norm() < 1e-16, "{d:?}");
}

#[test]
fn the_ball_joints_lie_group_jacobians_match_finite_differences_and_the_free_flyer() {
    let mut rng = Rng::new(36);
    let (ball, ff) = (JointModel::Spherical, JointModel::Floating);
    let eps = 1e-6;
    for &th in &[0.0, 1e-7, 0.05, 0.5, 2.0, 3.1] {
        let axis = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let u = (axis * (th / axis.norm())).0;
        let q: [f64; 4] = {
            let mut q = [0.0; 4];
            random_configuration(&spherical_pendulum(), &mut rng, &mut q).unwrap();
            q
        };
        let (mut dq, mut du) = ([[0.0; 6]; 6], [[0.0; 6]; 6]);
        ball.integrate_jacobians(&u, &mut dq, &mut du);
        // the free-flyer's rotational blocks (its twist [ω; 0])
        let (mut fq, mut fu) = ([[0.0; 6]; 6], [[0.0; 6]; 6]);
        ff.integrate_jacobians(&[u[0], u[1], u[2], 0.0, 0.0, 0.0], &mut fq, &mut fu);
        // (q ⊕ δ) ⊕ u ≈ (q ⊕ u) ⊕ d_q δ and q ⊕ (u + δ) ≈ (q ⊕ u) ⊕ d_u δ, by central differences
        let plus = |q: &[f64], x: &[f64]| {
            let mut o = [0.0; 4];
            ball.integrate(q, x, 1.0, &mut o);
            o
        };
        let q1 = plus(&q, &u);
        for c in 0..3 {
            let mut e = [0.0; 3];
            e[c] = eps;
            let m = e.map(|x| -x);
            let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
            ball.difference(&q1, &plus(&plus(&q, &e), &u), &mut a);
            ball.difference(&q1, &plus(&plus(&q, &m), &u), &mut b);
            let (mut a2, mut b2) = ([0.0; 3], [0.0; 3]);
            let (up, um): (Vec<f64>, Vec<f64>) = ((0..3).map(|k| u[k] + e[k]).collect(), (0..3).map(|k| u[k] + m[k]).collect());
            ball.difference(&q1, &plus(&q, &up), &mut a2);
            ball.difference(&q1, &plus(&q, &um), &mut b2);
            for r in 0..3 {
                let (fd_q, fd_u) = ((a[r] - b[r]) / (2.0 * eps), (a2[r] - b2[r]) / (2.0 * eps));
                assert!((fd_q - dq[r][c]).abs() < 1e-9, "θ {th}: d_q[{r}][{c}] {} vs FD {fd_q}", dq[r][c]);
                assert!((fd_u - du[r][c]).abs() < 1e-9, "θ {th}: d_u[{r}][{c}] {} vs FD {fd_u}", du[r][c]);
                assert!((dq[r][c] - fq[r][c]).abs() < 1e-15 && (du[r][c] - fu[r][c]).abs() < 1e-15, "θ {th}: vs the free-flyer");
            }
        }
        // dexp⁻¹ and its Jacobians: the free-flyer's rotational part
        let w: [f64; 3] = std::array::from_fn(|_| rng.range(-2.0, 2.0));
        let (mut r, mut rf) = ([0.0; 3], [0.0; 6]);
        ball.dexp_inv(&u, &w, &mut r);
        ff.dexp_inv(&[u[0], u[1], u[2], 0.0, 0.0, 0.0], &[w[0], w[1], w[2], 0.0, 0.0, 0.0], &mut rf);
        close("dexp⁻¹", &r, &rf[..3], 1e-15);
        let (mut jx, mut ju, mut fx, mut fu2) = ([[0.0; 6]; 6], [[0.0; 6]; 6], [[0.0; 6]; 6], [[0.0; 6]; 6]);
        ball.dexp_inv_jacobians(&u, &w, &mut jx, &mut ju);
        ff.dexp_inv_jacobians(&[u[0], u[1], u[2], 0.0, 0.0, 0.0], &[w[0], w[1], w[2], 0.0, 0.0, 0.0], &mut fx, &mut fu2);
        for r in 0..3 {
            for c in 0..3 {
                assert!((jx[r][c] - fx[r][c]).abs() < 1e-14 && (ju[r][c] - fu2[r][c]).abs() < 1e-14, "θ {th}: dexp⁻¹ Jacobians vs the free-flyer");
            }
        }
    }
}

#[test]
fn random_ball_orientations_are_unit_and_uniform() {
    let model = bundled("ball_humanoid.urdf", false);
    let mut rng = Rng::new(37);
    let mut q = vec![0.0; model.nq];
    let n = 4000;
    // for uniform rotations E[R] = 0 and E[R_ij²] = 1/3
    let (mut mean, mut sq) = ([0.0; 9], [0.0; 9]);
    assert_eq!(model.quaternions.len(), 8);
    for _ in 0..n {
        random_configuration(&model, &mut rng, &mut q).unwrap();
        model.check_q(&q).unwrap();
        for &(_, iw) in &model.quaternions {
            let s = &q[iw..iw + 4];
            assert!((s.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-15);
            let r = Mat3::from_quaternion(s[0], s[1], s[2], s[3]);
            for k in 0..9 {
                let x = r.0[k / 3][k % 3];
                mean[k] += x / (8 * n) as f64;
                sq[k] += x * x / (8 * n) as f64;
            }
        }
    }
    // standard errors: 1/√(3 · 32000) ≈ 0.0032 for the means
    for k in 0..9 {
        assert!(mean[k].abs() < 0.015, "E[R_{k}] = {}", mean[k]);
        assert!((sq[k] - 1.0 / 3.0).abs() < 0.015, "E[R_{k}²] = {}", sq[k]);
    }
}

#[test]
fn spherical_urdf_joints_load_as_ball_joints() {
    let model = bundled("ball_humanoid.urdf", true);
    assert_eq!((model.nq, model.nv, model.n_bodies()), (43, 34, 14));
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    let hip = &model.joints[model.joint_id("left_hip").unwrap()];
    assert!(matches!(hip.model, JointModel::Spherical) && hip.kind == "spherical");
    assert_eq!((hip.nq(), hip.nv()), (4, 3));
    let (iq, iv) = (hip.idx_q, hip.idx_v);
    assert!(model.quaternions.contains(&(model.joint_id("left_hip").unwrap(), iq)));
    // no position limits; effort, velocity and damping on each of the three coordinates
    assert!(model.lower_position_limit[iq..iq + 4].iter().all(|x| *x == f64::NEG_INFINITY));
    assert!(model.upper_position_limit[iq..iq + 4].iter().all(|x| *x == f64::INFINITY));
    assert_eq!(&model.effort_limit[iv..iv + 3], &[200.0; 3]);
    assert_eq!(&model.velocity_limit[iv..iv + 3], &[8.0; 3]);
    assert_eq!(&model.damping[iv..iv + 3], &[0.5; 3]);
    // the neutral configuration is the identity quaternion of every ball joint
    let mut q = vec![0.0; model.nq];
    neutral(&model, &mut q).unwrap();
    assert_eq!(&q[iq..iq + 4], &[1.0, 0.0, 0.0, 0.0]);
    assert!((model.total_mass() - 49.2).abs() < 1e-12);
}

#[test]
fn a_zero_or_non_unit_ball_quaternion_is_an_error_naming_the_joint() {
    let model = bundled("ball_humanoid.urdf", false);
    let mut data = Data::new(&model);
    let mut q = vec![0.0; model.nq];
    neutral(&model, &mut q).unwrap();
    let z = vec![0.0; model.nv];
    let neck = &model.joints[model.joint_id("neck").unwrap()];
    let iq = neck.idx_q;
    let slice = format!("q[{iq}..{}]", iq + 4);
    let mut bad = q.clone();
    bad[iq..iq + 4].copy_from_slice(&[0.9, 0.1, 0.0, 0.0]);
    for e in [
        rnea(&model, &mut data, &bad, &z, &z).unwrap_err(),
        aba(&model, &mut data, &bad, &z, &z, None).unwrap_err(),
        crba(&model, &mut data, &bad).unwrap_err(),
        integrate(&model, &bad, &z, 0.1, &mut vec![0.0; model.nq]).unwrap_err(),
    ] {
        let e = e.to_string();
        assert!(e.contains(&format!("the quaternion of joint 'neck' ({slice}) has norm 0.905538514")), "{e}");
    }
    // normalize fixes it; a zero quaternion has no rotation to keep
    let mut fixed = bad.clone();
    normalize(&model, &mut fixed).unwrap();
    assert!(rnea(&model, &mut data, &fixed, &z, &z).is_ok());
    bad[iq..iq + 4].copy_from_slice(&[0.0; 4]);
    let e = normalize(&model, &mut bad).unwrap_err().to_string();
    assert!(e.contains(&format!("the quaternion of joint 'neck' ({slice}) is zero")), "{e}");
    let e = difference(&model, &q, &bad, &mut vec![0.0; model.nv]).unwrap_err().to_string();
    assert!(e.contains(&format!("argument 'q1': the quaternion of joint 'neck' (q1[{iq}..{}]) is zero", iq + 4)), "{e}");
}
