//! Ground contact and joint limits in the simulator, against closed forms: a resting box carries
//! Σ f_n = m g; a box pushed at 2 m/s on μ = 0.5 stops after v²/(2 μ g); on an incline it sticks
//! iff tan θ < μ (else slides with g (sin θ − μ cos θ)); a drop with r = 0 never gains energy;
//! the friction cone holds at every sample; joint limits hold; a run without contact is the
//! semi-implicit Euler run bit for bit. And the collision geometry the URDF and MJCF readers keep.
mod common;
use common::*;
use treedyn::io::mjcf::{model_from_mjcf_str, MjcfOptions};
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::*;

const G: f64 = 9.81;

fn free_body(geom: &str) -> Model {
    let xml = format!(
        r#"<mujoco model="body"><worldbody><body name="b" pos="0 0 1"><freejoint name="root"/>{geom}</body></worldbody></mujoco>"#
    );
    model_from_mjcf_str(&xml, "body.xml", &MjcfOptions::default()).unwrap()
}

/// A 2 kg box of half sizes 0.2, 0.15, 0.1.
fn box_model() -> Model {
    free_body(r#"<geom type="box" size="0.2 0.15 0.1" mass="2"/>"#)
}

fn sim(model: &Model, q0: &[f64], v0: &[f64], t1: f64, ground: Option<Ground>, joint_limits: bool) -> Trajectory {
    let opts = SimOptions { t1, dt: 1e-3, integrator: Integrator::SemiImplicitEuler, ground, joint_limits, ..Default::default() };
    simulate(model, q0, v0, &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap()
}

fn ground(mu: f64) -> Option<Ground> {
    Some(Ground { height: 0.0, friction: mu, restitution: 0.0 })
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// ‖f_t‖ ≤ μ f_n and f_n ≥ 0 at every candidate of every sample.
fn assert_cone(tr: &Trajectory, mu: f64) {
    for f in tr.contact_forces.chunks(3) {
        assert!(f[2] >= 0.0, "{f:?}");
        assert!((f[0] * f[0] + f[1] * f[1]).sqrt() <= mu * f[2] * (1.0 + 1e-12) + 1e-12, "{f:?}");
    }
}

#[test]
fn a_resting_box_carries_its_weight() {
    let m = box_model();
    let mass = m.total_mass();
    assert!((mass - 2.0).abs() < 1e-12);
    let tr = sim(&m, &[0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0], &[0.0; 6], 1.0, ground(0.8), false);
    assert_eq!(tr.n_contacts, 8);
    let n = tr.len();
    for k in n / 2..n {
        let total = tr.contact_normal_force_total[k];
        assert!((total - mass * G).abs() <= 1e-6 * mass * G, "sample {k}: Σ f_n = {total}, m g = {}", mass * G);
        assert!(tr.max_penetration[k] < 1e-9, "{}", tr.max_penetration[k]);
    }
    assert_cone(&tr, 0.8);
}

#[test]
fn every_step_records_its_residual_and_a_resting_box_reaches_the_tolerance() {
    use treedyn::simulation::contact::{TOLERANCE_ABS, TOLERANCE_REL};
    // eight corners on the ground: 24 rows of rank 6, the impulses not unique; the residual
    // (velocity units) must reach the stated tolerance in every step, and the box be at rest
    let m = box_model();
    let tr = sim(&m, &[0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0], &[0.0; 6], 0.5, ground(0.8), false);
    let n = tr.len();
    assert_eq!((tr.contact_sweeps.len(), tr.contact_residual.len(), tr.contact_converged.len()), (n, n, n));
    assert!(tr.contact_converged.iter().all(|&c| c));
    // b here: the free velocity g h and the gap targets, under 0.1 m/s
    assert!(tr.contact_residual.iter().all(|&r| r <= TOLERANCE_ABS + 0.1 * TOLERANCE_REL), "{:?}", tr.contact_residual);
    let last = n - 1;
    let speed = tr.v[last * 6..(last + 1) * 6].iter().map(|x| x.abs()).fold(0.0, f64::max);
    assert!(speed < 1e-8, "still moving at {speed}");
    // the arm thrown into its limits: the limit rows reach it too
    let arm = bundled("arm7.urdf", false);
    let (lo, hi) = (&arm.lower_position_limit, &arm.upper_position_limit);
    let q0: Vec<f64> = (0..arm.nq).map(|i| 0.5 * (lo[i] + hi[i]) + 0.3 * (hi[i] - lo[i])).collect();
    let tr = sim(&arm, &q0, &vec![0.0; arm.nv], 1.0, None, true);
    assert!(tr.contact_sweeps.iter().any(|&s| s > 0));
    assert!(tr.contact_converged.iter().all(|&c| c));
}

#[test]
fn a_pushed_box_stops_after_v2_over_2_mu_g() {
    let m = box_model();
    let mu = 0.5;
    let tr = sim(&m, &[0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0], &[0.0, 0.0, 0.0, 2.0, 0.0, 0.0], 0.8, ground(mu), false);
    let last = tr.len() - 1;
    let x = tr.q[last * 7];
    let want = 2.0 * 2.0 / (2.0 * mu * G);
    assert!((x - want).abs() < 0.01 * want, "stopped after {x} m, v²/(2 μ g) = {want}");
    assert!(tr.v[last * 6 + 3].abs() < 1e-9, "still moving: {}", tr.v[last * 6 + 3]);
    // it slid on its face: no tipping, no bounce
    for k in 0..tr.len() {
        assert!((tr.q[k * 7 + 2] - 0.1).abs() < 1e-4, "z = {} at sample {k}", tr.q[k * 7 + 2]);
    }
    assert_cone(&tr, mu);
}

#[test]
fn on_an_incline_a_box_sticks_iff_tan_theta_is_under_mu() {
    let mu = 0.5;
    for tan in [0.3, 0.45, 0.55, 0.7] {
        let th: f64 = f64::atan(tan);
        // the incline as gravity tilted by θ about y: downhill is +x
        let mut m = box_model();
        m.set_gravity(Vec3::new(G * th.sin(), 0.0, -G * th.cos()));
        let t1 = 0.5;
        let tr = sim(&m, &[0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0], &[0.0; 6], t1, ground(mu), false);
        let x = tr.q[(tr.len() - 1) * 7];
        if tan < mu {
            assert!(x.abs() < 1e-9, "tan θ = {tan} < μ: slid by {x}");
        } else {
            // sliding from rest: x = ½ g (sin θ − μ cos θ) t²
            let want = 0.5 * G * (th.sin() - mu * th.cos()) * t1 * t1;
            assert!((x - want).abs() < 0.01 * want, "tan θ = {tan}: slid {x}, want {want}");
        }
        assert_cone(&tr, mu);
    }
}

fn energy(tr: &Trajectory) -> Vec<f64> {
    (0..tr.len()).map(|k| tr.kinetic_energy[k] + tr.potential_energy[k]).collect()
}

#[test]
fn a_drop_without_restitution_never_gains_energy() {
    // a box landing flat and sliding (it never turns): semi-implicit Euler's free flight loses
    // energy at every step, and so must every step, contact or not
    for mu in [0.0, 0.3, 1.0] {
        let tr = sim(&box_model(), &[0.0, 0.0, 0.6, 1.0, 0.0, 0.0, 0.0], &[0.0, 0.0, 0.0, 1.0, -0.5, 0.0], 1.0, ground(mu), false);
        let e = energy(&tr);
        for k in 1..e.len() {
            assert!(e[k] <= e[k - 1] + 1e-12 * e[0].abs(), "μ = {mu}: energy rose at sample {k}: {} -> {}", e[k - 1], e[k]);
        }
        assert!(tr.contact_normal_force_total.iter().any(|&f| f > 0.0), "it landed");
        assert_cone(&tr, mu);
    }
    // a ball that friction sets rolling, and a tumbling box: a body that turns gains energy under semi-implicit Euler in its
    // free flight (its velocity in its own frame turns with it, which the explicit update
    // lengthens: 4e-4 J per step for the box once the landing set it spinning, the same with no
    // ground at all; 7e-7 J for the rolling ball), so E(t) ≤ E(0) is what holds at every sample
    let ball = free_body(r#"<geom type="sphere" size="0.1" mass="1"/>"#);
    for mu in [0.0, 0.3, 1.0] {
        let tr = sim(&ball, &[0.0, 0.0, 0.8, 1.0, 0.0, 0.0, 0.0], &[0.0, 0.0, 0.0, 1.0, -0.5, 0.0], 1.0, ground(mu), false);
        let e = energy(&tr);
        assert!(e.iter().all(|&x| x <= e[0]), "ball, μ = {mu}");
        assert_cone(&tr, mu);
    }
    let m = box_model();
    let (ang, axis) = (0.4f64, Vec3::new(0.3, 1.0, 0.2) * (1.0 / (1.0f64 + 0.09 + 0.04).sqrt()));
    let qa = [(ang / 2.0).cos(), axis.0[0] * (ang / 2.0).sin(), axis.0[1] * (ang / 2.0).sin(), axis.0[2] * (ang / 2.0).sin()];
    let q0 = [0.0, 0.0, 0.6, qa[0], qa[1], qa[2], qa[3]];
    let v0 = [1.0, -2.0, 0.5, 0.3, 0.1, 0.0];
    for mu in [0.0, 0.3, 1.0] {
        let tr = sim(&m, &q0, &v0, 1.5, ground(mu), false);
        let e = energy(&tr);
        assert!(e.iter().all(|&x| x <= e[0]), "μ = {mu}: max {} > E(0) = {}", e.iter().cloned().fold(f64::MIN, f64::max), e[0]);
        assert_cone(&tr, mu);
        assert!(tr.max_penetration.iter().all(|&p| p < 2e-3));
    }
}

#[test]
fn joint_limits_hold() {
    let m = bundled("arm7.urdf", false);
    let (lo, hi) = (m.lower_position_limit.clone(), m.upper_position_limit.clone());
    assert!(lo.iter().chain(&hi).any(|x| x.is_finite()));
    // start at the middle of each range and let gravity throw the arm into its limits
    let q0: Vec<f64> = (0..m.nq).map(|i| if lo[i].is_finite() && hi[i].is_finite() { 0.5 * (lo[i] + hi[i]) + 0.3 * (hi[i] - lo[i]) } else { 0.5 }).collect();
    let inside = |tr: &Trajectory, tol: f64| {
        let mut worst: f64 = 0.0;
        for k in 0..tr.len() {
            for i in 0..m.nq {
                let x = tr.q[k * m.nq + i];
                worst = worst.max(lo[i] - x).max(x - hi[i]);
            }
        }
        worst <= tol
    };
    let tr = sim(&m, &q0, &vec![0.0; m.nv], 2.0, None, true);
    assert!(inside(&tr, 1e-3), "a limit was passed by more than 1 mrad");
    assert!(tr.contact_points.is_empty() && tr.contact_sweeps.iter().any(|&s| s > 0));
    // without the limits the same run passes them: the check can fail
    let free = sim(&m, &q0, &vec![0.0; m.nv], 2.0, None, false);
    assert!(!inside(&free, 1e-3));
}

#[test]
fn a_run_without_contact_is_the_semi_implicit_euler_run_bit_for_bit() {
    let m = box_model();
    let q0 = [0.1, 0.0, 1.5, 1.0, 0.0, 0.0, 0.0];
    let v0 = [0.5, 0.2, 0.1, 0.3, 0.0, 1.0];
    // 0.3 s of flight from 1.5 m: no contact yet
    let a = sim(&m, &q0, &v0, 0.3, ground(0.8), false);
    let b = sim(&m, &q0, &v0, 0.3, None, false);
    assert_eq!(bits(&a.q), bits(&b.q));
    assert_eq!(bits(&a.v), bits(&b.v));
    assert!(a.contact_forces.iter().all(|&f| f == 0.0));
    // an arm with limits it never reaches
    let arm = bundled("arm7.urdf", false);
    let q0 = vec![0.0; 7];
    let a = sim(&arm, &q0, &[0.0; 7], 0.05, None, true);
    let b = sim(&arm, &q0, &[0.0; 7], 0.05, None, false);
    assert_eq!(bits(&a.q), bits(&b.q));
    assert_eq!(bits(&a.v), bits(&b.v));
}

#[test]
fn contact_needs_the_time_stepping_scheme_and_a_valid_ground() {
    let m = box_model();
    let q0 = [0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0];
    for integrator in [Integrator::Rk4, Integrator::Euler, Integrator::Dopri5 { rtol: 1e-6, atol: 1e-8 }] {
        let opts = SimOptions { integrator, ground: ground(0.5), ..Default::default() };
        let e = simulate(&m, &q0, &[0.0; 6], &opts, &mut ZeroTorque, &mut |_| true).unwrap_err().error.to_string();
        assert!(e.contains("integrator") && e.contains("semi_implicit_euler"), "{e}");
    }
    for (g, what) in [
        (Ground { height: f64::NAN, friction: 0.5, restitution: 0.0 }, "height"),
        (Ground { height: 0.0, friction: -0.1, restitution: 0.0 }, "friction"),
        (Ground { height: 0.0, friction: 0.5, restitution: 1.5 }, "restitution"),
    ] {
        let opts = SimOptions { integrator: Integrator::SemiImplicitEuler, ground: Some(g), ..Default::default() };
        let e = simulate(&m, &q0, &[0.0; 6], &opts, &mut ZeroTorque, &mut |_| true).unwrap_err().error.to_string();
        assert!(e.contains("ground") && e.contains(what), "{e}");
    }
}

#[test]
fn restitution_bounces_a_ball() {
    // a sphere dropped from 1 m with r = 0.5 comes back up to about r² of the drop height
    let m = free_body(r#"<geom type="sphere" size="0.1" mass="1"/>"#);
    let gr = Some(Ground { height: 0.0, friction: 0.5, restitution: 0.5 });
    let tr = sim(&m, &[0.0, 0.0, 1.1, 1.0, 0.0, 0.0, 0.0], &[0.0; 6], 1.2, gr, false);
    let z: Vec<f64> = (0..tr.len()).map(|k| tr.q[k * 7 + 2]).collect();
    // the first bounce: where the ball first moves up
    let first = (0..tr.len()).position(|k| tr.v[k * 6 + 5] > 0.0).expect("it bounces");
    let apex = z[first..].iter().cloned().fold(f64::MIN, f64::max) - 0.1;
    assert!((apex - 0.25).abs() < 0.02, "bounced to {apex} m, want 0.25");
}

#[test]
fn the_readers_keep_primitive_collision_geometry() {
    let urdf = r#"<robot name="r">
      <link name="base"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><origin xyz="0 0 0.5"/><geometry><sphere radius="0.1"/></geometry></collision>
        <collision><geometry><box size="0.2 0.4 0.6"/></geometry></collision>
        <collision><geometry><mesh filename="foot.stl"/></geometry></collision></link>
      <link name="leg"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>
        <collision><geometry><capsule radius="0.02" length="0.2"/></geometry></collision></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="leg"/><origin xyz="1 0 0"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    let m = model_from_urdf_str(urdf, "r.urdf", &UrdfOptions { floating_base: true, ..Default::default() }).unwrap();
    assert_eq!(m.collision.len(), 4);
    assert_eq!(m.collision[0].shape, Shape::Sphere { radius: 0.1 });
    assert_eq!(m.collision[0].placement.trans.0, [0.0, 0.0, 0.5]);
    assert_eq!(m.collision[1].shape, Shape::Box { half: [0.1, 0.2, 0.3] });
    assert_eq!(m.collision[2].shape, Shape::Cylinder { radius: 0.05, half_length: 0.15 });
    assert_eq!(m.collision[3].shape, Shape::Capsule { radius: 0.02, half_length: 0.1 });
    assert_eq!(m.collision[2].body, 2);
    assert_eq!(m.collision_skipped.len(), 1);
    assert!(m.collision_skipped[0].contains("r.urdf:5") && m.collision_skipped[0].contains("mesh"), "{:?}", m.collision_skipped);
    // 1 + 8 + 2·8 + 2 candidates
    let c = m.contact_candidates();
    assert_eq!(c.len(), 1 + 8 + 16 + 2);
    assert!(c.iter().take(9).all(|x| x.body == 1));
    let e = model_from_urdf_str(&urdf.replace("radius=\"0.1\"", "radius=\"-1\""), "r.urdf", &UrdfOptions::default()).unwrap_err().to_string();
    assert!(e.contains("r.urdf") && e.contains("radius") && e.contains("positive"), "{e}");

    let mjcf = r#"<mujoco><worldbody><geom type="plane" size="5 5 1"/>
      <body name="b" pos="0 0 1"><freejoint/><geom type="box" size="0.1 0.2 0.3" pos="0 0 0.1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.05"/><geom type="ellipsoid" size="0.1 0.2 0.3"/>
        <geom type="sphere" size="0.1" contype="0" conaffinity="0"/></body></worldbody></mujoco>"#;
    let m = model_from_mjcf_str(mjcf, "m.xml", &MjcfOptions::default()).unwrap();
    assert_eq!(m.collision.len(), 2, "{:?}", m.collision);
    assert_eq!(m.collision[0].shape, Shape::Box { half: [0.1, 0.2, 0.3] });
    assert!((m.collision[0].placement.trans.0[2] - 0.1).abs() < 1e-12);
    assert_eq!(m.collision[1].shape, Shape::Capsule { radius: 0.05, half_length: 0.2 });
    assert!((m.collision[1].placement.trans.0[2] + 0.2).abs() < 1e-12);
    assert_eq!(m.collision_skipped.len(), 1);
    assert!(m.collision_skipped[0].contains("ellipsoid"), "{:?}", m.collision_skipped);
}

#[test]
fn a_body_started_in_the_ground_comes_out_slowly() {
    // the box's centre at the ground: 10 cm deep; it rises at the capped correction speed, not
    // thrown out
    let m = box_model();
    let tr = sim(&m, &[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0], &[0.0; 6], 1.0, ground(0.8), false);
    let vz_max = (0..tr.len()).map(|k| tr.v[k * 6 + 5]).fold(f64::MIN, f64::max);
    assert!(vz_max <= treedyn::simulation::contact::MAX_CORRECTION_SPEED + 1e-9, "rose at {vz_max} m/s");
    let last = tr.len() - 1;
    assert!(tr.max_penetration[last] < 1e-6, "{}", tr.max_penetration[last]);
    assert!((tr.q[last * 7 + 2] - 0.1).abs() < 1e-6, "rests at z = {}", tr.q[last * 7 + 2]);
}


#[test]
fn rollouts_with_a_ground_are_simulate_bit_for_bit() {
    let m = box_model();
    let (n, steps) = (5, 300);
    let mut rng = Rng::new(12);
    let mut q0 = Vec::new();
    let mut v0 = Vec::new();
    for _ in 0..n {
        q0.extend([0.0, 0.0, 0.12 + rng.range(0.0, 0.2), 1.0, 0.0, 0.0, 0.0]);
        v0.extend((0..6).map(|_| rng.range(-1.0, 1.0)));
    }
    let opts = RolloutOptions { steps, dt: 1e-3, integrator: Integrator::SemiImplicitEuler, ground: ground(0.6), ..Default::default() };
    let n_c = m.contact_candidates().len();
    let (mut q, mut v) = (vec![0.0; n * (steps + 1) * 7], vec![0.0; n * (steps + 1) * 6]);
    let (mut f, mut fn_total, mut pen) = (vec![0.0; n * (steps + 1) * n_c * 3], vec![0.0; n * (steps + 1)], vec![0.0; n * (steps + 1)]);
    let rec = RunRecord {
        q: Some(&mut q),
        v: Some(&mut v),
        tau: None,
        contact_forces: Some(&mut f),
        contact_normal_force_total: Some(&mut fn_total),
        max_penetration: Some(&mut pen),
    };
    let out = rollout(&m, n, &q0, &v0, &opts, &mut ZeroTorque, None, rec).unwrap();
    let run = |x: &[f64], i: usize, w: usize| bits(&x[i * (steps + 1) * w..(i + 1) * (steps + 1) * w]);
    for i in 0..n {
        assert!(out[i].error.is_none());
        let tr = sim(&m, &q0[i * 7..(i + 1) * 7], &v0[i * 6..(i + 1) * 6], steps as f64 * 1e-3, ground(0.6), false);
        assert_eq!(run(&q, i, 7), bits(&tr.q), "run {i}");
        assert_eq!(run(&v, i, 6), bits(&tr.v), "run {i}");
        // the contact records as simulate's trajectory has them
        assert_eq!(run(&f, i, n_c * 3), bits(&tr.contact_forces), "run {i}: contact forces");
        assert_eq!(run(&fn_total, i, 1), bits(&tr.contact_normal_force_total), "run {i}: normal force");
        assert_eq!(run(&pen, i, 1), bits(&tr.max_penetration), "run {i}: penetration");
    }
    assert!(fn_total.iter().any(|&x| x > 0.0), "the boxes land");
    // the contact records need a ground
    let no_ground = RolloutOptions { ground: None, ..opts.clone() };
    let mut pen1 = vec![0.0; steps + 1];
    let rec = RunRecord { max_penetration: Some(&mut pen1), ..Default::default() };
    let e = rollout(&m, 1, &q0[..7], &v0[..6], &no_ground, &mut ZeroTorque, None, rec).unwrap_err().to_string();
    assert!(e.contains("only in runs with a ground"), "{e}");
    let bad = RolloutOptions { integrator: Integrator::Rk4, ..opts };
    let e = bad.check(&m).unwrap_err().to_string();
    assert!(e.contains("semi_implicit_euler"), "{e}");
}

#[test]
fn a_gripper_with_mimic_fingers_rests_and_its_limits_hold() {
    // a floating palm (a 1 kg box) with two fingers on vertical prismatic joints, the right one
    // mimicking the left with multiplier −1: the model's one finger coordinate goes through the
    // contact solve's dense Cholesky of the reduced M. The heavier left finger pulls the coordinate
    // down onto its lower limit 0 while the palm lands on its four bottom corners.
    let urdf = r#"<robot name="g">
      <link name="palm"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
      <link name="left"><inertial><origin xyz="0 0 0"/><mass value="0.3"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><sphere radius="0.01"/></geometry></collision></link>
      <link name="right"><inertial><origin xyz="0 0 0"/><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>
        <collision><geometry><sphere radius="0.01"/></geometry></collision></link>
      <joint name="left_finger" type="prismatic"><parent link="palm"/><child link="left"/><origin xyz="0 0.05 0.1"/><axis xyz="0 0 1"/>
        <limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>
      <joint name="right_finger" type="prismatic"><parent link="palm"/><child link="right"/><origin xyz="0 -0.05 0.1"/><axis xyz="0 0 1"/>
        <limit lower="-0.04" upper="0" effort="10" velocity="1"/><mimic joint="left_finger" multiplier="-1"/></joint>
    </robot>"#;
    let m = model_from_urdf_str(urdf, "g.urdf", &UrdfOptions { floating_base: true, mimic: true, ..Default::default() }).unwrap();
    assert!(m.coupling.is_some());
    assert_eq!((m.nq, m.nv), (8, 7));
    let mass = m.total_mass();
    assert!((mass - 1.4).abs() < 1e-12);
    // the palm 5 cm above its resting height, the fingers half open
    let q0 = [0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 0.02];
    let tr = sim(&m, &q0, &[0.0; 7], 1.5, ground(0.8), true);
    let n = tr.len();
    // it landed and rests on the palm's corners carrying m g
    assert!(tr.contact_normal_force_total.iter().any(|&f| f > 0.0));
    for k in n - 200..n {
        let total = tr.contact_normal_force_total[k];
        assert!((total - mass * G).abs() <= 1e-6 * mass * G, "sample {k}: Σ f_n = {total}, m g = {}", mass * G);
    }
    assert!((tr.q[(n - 1) * 8 + 2] - 0.05).abs() < 1e-4, "palm at z = {}", tr.q[(n - 1) * 8 + 2]);
    // the finger coordinate reached its lower limit and held it
    let finger: Vec<f64> = (0..n).map(|k| tr.q[k * 8 + 7]).collect();
    assert!(finger.iter().all(|&x| (-1e-3..=0.04 + 1e-3).contains(&x)), "{:?}", finger.iter().cloned().fold(f64::MAX, f64::min));
    assert!(finger[n - 1].abs() < 1e-4, "finger at {}", finger[n - 1]);
    assert!(tr.contact_converged.iter().all(|&c| c));
    assert_cone(&tr, 0.8);
    // no energy gained: the drop and the finger's stop only dissipate
    let e = energy(&tr);
    for k in 1..n {
        assert!(e[k] <= e[k - 1] + 1e-12 * e[0].abs(), "energy rose at sample {k}: {} -> {}", e[k - 1], e[k]);
    }
    // without the limits the finger passes 0: the limit check can fail
    let free = sim(&m, &q0, &[0.0; 7], 1.5, ground(0.8), false);
    assert!(free.q[(free.len() - 1) * 8 + 7] < -1e-3);
}
