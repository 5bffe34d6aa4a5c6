//! Actuated coordinates: the defaults (all but a free joint's), MJCF `<actuator>`s, `set_actuated`'s
//! checks, and the simulator applying a controller on the actuated coordinates only: a floating
//! robot under gravity compensation falls (its linear momentum grows by m g t, the closed form of a
//! free body's), a single floating body under PD moves as under no torque, bit for bit, and
//! rollouts still equal `simulate` bit for bit.
mod common;
use common::*;
use treedyn::io::mjcf::{model_from_mjcf_str, MjcfOptions};
use treedyn::*;

#[test]
fn defaults_leave_out_free_joints_only() {
    let fixed = bundled("arm7.urdf", false);
    assert_eq!(fixed.actuated, (0..7).collect::<Vec<_>>());
    let floating = bundled("arm7.urdf", true);
    assert_eq!(floating.actuated, (6..13).collect::<Vec<_>>());
    assert!(!floating.is_actuated(5) && floating.is_actuated(6));
    // ball joints are actuated, the free-flyer's six coordinates not
    let ball = bundled("ball_humanoid.urdf", true);
    assert_eq!(ball.actuated, (6..ball.nv).collect::<Vec<_>>());
    for (name, m) in mimic_models() {
        assert_eq!(m.actuated, m.default_actuated(), "{name}");
        assert!(m.actuated.iter().all(|&k| k < m.nv), "{name}");
    }
}

const MJCF: &str = r#"<mujoco model="act">
  <worldbody>
    <body name="base" pos="0 0 1">
      <freejoint name="root"/>
      <geom type="box" size="0.2 0.1 0.05" mass="3"/>
      <body name="a" pos="0.2 0 0">
        <joint name="hip" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="0.5"/>
        <body name="b" pos="0 0 -0.3">
          <joint name="knee" type="hinge" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="0.4"/>
        </body>
      </body>
      <body name="c" pos="-0.2 0 0">
        <joint name="shoulder" type="ball"/>
        <geom type="sphere" size="0.05" mass="0.3"/>
      </body>
    </body>
  </worldbody>
  ACTUATORS
</mujoco>"#;

#[test]
fn mjcf_actuators_set_the_actuated_coordinates() {
    let load = |act: &str| model_from_mjcf_str(&MJCF.replace("ACTUATORS", act), "act.xml", &MjcfOptions::default()).unwrap();
    // no <actuator>: the default (all but the free joint's six)
    let m = load("");
    assert_eq!(m.actuated, (6..11).collect::<Vec<_>>());
    // a motor on the knee, a position servo on the ball joint: the knee's coordinate and the ball's three
    let m = load(r#"<actuator><motor joint="knee" gear="2"/><position joint="shoulder" kp="10"/></actuator>"#);
    let knee = m.v_index(m.joint_id("knee").unwrap()).unwrap();
    let sh = m.v_index(m.joint_id("shoulder").unwrap()).unwrap();
    let mut want = vec![knee, sh, sh + 1, sh + 2];
    want.sort();
    assert_eq!(m.actuated, want);
    assert!(!m.is_actuated(m.v_index(m.joint_id("hip").unwrap()).unwrap()));
    // a general actuator on the hip only
    let m = load(r#"<actuator><general joint="hip"/></actuator>"#);
    assert_eq!(m.actuated, vec![m.v_index(m.joint_id("hip").unwrap()).unwrap()]);
}

#[test]
fn set_actuated_checks_its_indices() {
    let mut m = bundled("arm7.urdf", true);
    let e = m.set_actuated(&[6, 13]).unwrap_err().to_string();
    assert!(e.contains("actuated") && e.contains("13") && e.contains("nv = 13"), "{e}");
    let e = m.set_actuated(&[7, 6, 7]).unwrap_err().to_string();
    assert!(e.contains("coordinate 7 is given twice"), "{e}");
    m.set_actuated(&[9, 6]).unwrap();
    assert_eq!(m.actuated, vec![6, 9]);
    let mut tau = vec![1.0; 13];
    m.mask_unactuated(&mut tau);
    let want: Vec<f64> = (0..13).map(|k| if k == 6 || k == 9 { 1.0 } else { 0.0 }).collect();
    assert_eq!(tau, want);
}

fn run(model: &Model, q0: &[f64], v0: &[f64], c: &mut dyn Controller, t1: f64) -> Trajectory {
    run_dt(model, q0, v0, c, t1, 1e-3)
}

fn run_dt(model: &Model, q0: &[f64], v0: &[f64], c: &mut dyn Controller, t1: f64, dt: f64) -> Trajectory {
    let opts = SimOptions { t1, dt, ..Default::default() };
    simulate(model, q0, v0, &opts, c, &mut |_| true).map_err(|f| f.error).unwrap()
}

#[test]
fn a_floating_robot_under_gravity_compensation_falls_as_a_free_body() {
    let model = bundled("arm7.urdf", true);
    let mut rng = Rng::new(21);
    let (q0, v0, _) = random_state(&model, &mut rng);
    let v0: Vec<f64> = v0.iter().map(|x| 0.2 * x).collect();
    let mass = model.total_mass();
    let g = model.gravity;
    let linear = |m: &Model, tr: &Trajectory, k: usize| {
        let mut d = Data::new(m);
        let h = momentum(m, &mut d, &tr.q[k * m.nq..(k + 1) * m.nq], &tr.v[k * m.nv..(k + 1) * m.nv]).unwrap();
        h.f
    };
    // the arm whips about under g(q) in free fall: a fine step keeps RK4's error small
    let tr = run_dt(&model, &q0, &v0, &mut GravityCompensation, 0.3, 2.5e-4);
    let p0 = linear(&model, &tr, 0);
    for k in (0..tr.len()).step_by(100) {
        // a free body's linear momentum: p0 + m g t (the joints' torques are internal; RK4's error, which
        // shrinks as dt⁴: 6e-4 at dt = 1 ms, 2e-6 at 0.25 ms, t = 0.15 s)
        let want = p0 + g * (mass * tr.t[k]);
        let got = linear(&model, &tr, k);
        assert!((got - want).norm() < 1e-6 * (1.0 + want.norm()), "t = {}: {got:?} vs {want:?}", tr.t[k]);
        // the recorded τ is zero on the base
        assert!(tr.tau[k * model.nv..k * model.nv + 6].iter().all(|&x| x == 0.0));
    }
    // the same with every coordinate actuated holds the base up: the check can fail
    let mut all = model.clone();
    all.set_actuated(&(0..model.nv).collect::<Vec<_>>()).unwrap();
    let tr = run(&all, &q0, &v0, &mut GravityCompensation, 0.3);
    let k = tr.len() - 1;
    let off = (linear(&all, &tr, k) - (p0 + g * (mass * tr.t[k]))).norm();
    assert!(off > 0.5 * mass * 9.81 * tr.t[k], "{off}");
}

#[test]
fn a_floating_body_under_pd_moves_as_under_no_torque() {
    let model = bundled("floating_body.urdf", true);
    assert!(model.actuated.is_empty(), "{:?}", model.actuated);
    let mut rng = Rng::new(4);
    let (q0, v0, _) = random_state(&model, &mut rng);
    let (mut target, nv) = (vec![0.0; model.nq], model.nv);
    neutral(&model, &mut target).unwrap();
    let mut pd = Pd::new(&model, &vec![30.0; nv], &vec![3.0; nv], &target, &vec![0.0; nv], true).unwrap();
    let a = run(&model, &q0, &v0, &mut pd, 0.2);
    let b = run(&model, &q0, &v0, &mut ZeroTorque, 0.2);
    let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.q), bits(&b.q));
    assert_eq!(bits(&a.v), bits(&b.v));
    assert!(a.tau.iter().all(|&x| x == 0.0));
}

#[test]
fn rollouts_stay_simulate_bit_for_bit() {
    let model = bundled("ball_humanoid.urdf", true);
    let (nq, nv, n, steps) = (model.nq, model.nv, 5, 30);
    let mut rng = Rng::new(8);
    let (mut q0, mut v0) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let (q, v, _) = random_state(&model, &mut rng);
        q0.extend(q);
        v0.extend(v.iter().map(|x| 0.3 * x));
    }
    let opts = RolloutOptions { steps, dt: 1e-3, ..Default::default() };
    let (mut q, mut v, mut t) = (vec![0.0; n * (steps + 1) * nq], vec![0.0; n * (steps + 1) * nv], vec![0.0; n * steps * nv]);
    let rec = RunRecord { q: Some(&mut q), v: Some(&mut v), tau: Some(&mut t), ..Default::default() };
    let out = rollout(&model, n, &q0, &v0, &opts, &mut GravityCompensation, None, rec).unwrap();
    for i in 0..n {
        assert!(out[i].error.is_none());
        let so = SimOptions { t1: steps as f64 * 1e-3, dt: 1e-3, ..Default::default() };
        let tr = simulate(&model, &q0[i * nq..(i + 1) * nq], &v0[i * nv..(i + 1) * nv], &so, &mut GravityCompensation, &mut |_| true)
            .map_err(|f| f.error)
            .unwrap();
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&q[i * (steps + 1) * nq..(i + 1) * (steps + 1) * nq]), bits(&tr.q), "run {i}");
        assert_eq!(bits(&t[i * steps * nv..(i + 1) * steps * nv]), bits(&tr.tau[..steps * nv]), "run {i}");
        assert!((0..steps).all(|k| t[(i * steps + k) * nv..(i * steps + k) * nv + 6].iter().all(|&x| x == 0.0)));
    }
}
