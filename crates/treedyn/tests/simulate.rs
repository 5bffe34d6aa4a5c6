//! Simulation: energy conservation, orders of accuracy, free rigid bodies, controllers, inverse
//! dynamics along trajectories, the divergence guard.
mod common;
use common::*;
use treedyn::*;

fn run(model: &Model, q0: &[f64], v0: &[f64], t1: f64, dt: f64, integrator: Integrator, c: &mut dyn Controller) -> Trajectory {
    let opts = SimOptions { t1, dt, integrator, ..Default::default() };
    simulate(model, q0, v0, &opts, c, &mut |_| true).map_err(|f| f.error).unwrap()
}

fn energy_drift(tr: &Trajectory) -> f64 {
    let e: Vec<f64> = tr.kinetic_energy.iter().zip(&tr.potential_energy).map(|(t, u)| t + u).collect();
    let tmax = tr.kinetic_energy.iter().cloned().fold(0.0, f64::max);
    let scale = e[0].abs().max(tmax);
    e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max) / scale
}

/// The bundled arm with the rotor inertia of typical actuators (0.1 kg·m² per joint).
fn arm_with_armature() -> Model {
    let mut arm = bundled("arm7.urdf", false);
    arm.set_armature(&[0.1; 7]).unwrap();
    arm
}

fn last_row(x: &[f64], w: usize) -> &[f64] {
    &x[x.len() - w..]
}

#[test]
fn rk4_conserves_energy_of_pendulum_and_arm() {
    let pend = bundled("pendulum.urdf", false);
    let tr = run(&pend, &[1.2], &[0.0], 10.0, 1e-3, Integrator::Rk4, &mut ZeroTorque);
    assert_eq!(tr.len(), 10001);
    assert!((tr.t[10000] - 10.0).abs() < 1e-12);
    let d = energy_drift(&tr);
    assert!(d < 1e-6, "pendulum drift {d:e}");
    // falling from near upright; without armature the light wrist whips up to ~360 rad/s and
    // needs smaller steps (drift 2.6e-5 at 1 kHz, 4e-7 at 2 kHz)
    let arm = arm_with_armature();
    let mut q0 = vec![0.0; 7];
    q0[1] = 0.5;
    let tr = run(&arm, &q0, &[0.0; 7], 10.0, 1e-3, Integrator::Rk4, &mut ZeroTorque);
    let d = energy_drift(&tr);
    assert!(d < 1e-6, "arm drift {d:e}");
}

#[test]
fn orders_of_accuracy() {
    let pend = bundled("pendulum.urdf", false);
    let reference = run(&pend, &[1.0], &[0.5], 1.0, 1e-5, Integrator::Rk4, &mut ZeroTorque);
    let qr = last_row(&reference.q, 1)[0];
    for (scheme, expect, dts) in [
        (Integrator::Euler, 2.0, (2e-3, 1e-3)),
        (Integrator::SemiImplicitEuler, 2.0, (2e-3, 1e-3)),
        (Integrator::Rk4, 16.0, (0.04, 0.02)),
    ] {
        let e1 = (last_row(&run(&pend, &[1.0], &[0.5], 1.0, dts.0, scheme, &mut ZeroTorque).q, 1)[0] - qr).abs();
        let e2 = (last_row(&run(&pend, &[1.0], &[0.5], 1.0, dts.1, scheme, &mut ZeroTorque).q, 1)[0] - qr).abs();
        let ratio = e1 / e2;
        assert!((ratio / expect - 1.0).abs() < 0.15, "{scheme:?}: error ratio {ratio} (expected ~{expect})");
    }
}

#[test]
fn rk4_is_fourth_order_on_a_tumbling_free_body() {
    // the RKMK correction keeps 4th order on SE(3)
    let mut body = bundled("floating_body.urdf", true);
    body.set_gravity(Vec3::ZERO);
    let q0 = [0.1, -0.2, 0.3, 0.9, 0.1, -0.3, 0.2];
    let mut q0n = q0;
    normalize(&body, &mut q0n).unwrap();
    let v0 = [3.0, -1.0, 2.0, 0.5, 0.2, -0.1];
    let reference = run(&body, &q0n, &v0, 1.0, 1e-4, Integrator::Rk4, &mut ZeroTorque);
    let qr = last_row(&reference.q, 7).to_vec();
    let err = |dt: f64| {
        let tr = run(&body, &q0n, &v0, 1.0, dt, Integrator::Rk4, &mut ZeroTorque);
        let mut d = vec![0.0; 6];
        difference(&body, &qr, last_row(&tr.q, 7), &mut d).unwrap();
        d.iter().map(|x| x * x).sum::<f64>().sqrt()
    };
    let ratio = err(0.02) / err(0.01);
    assert!((ratio / 16.0 - 1.0).abs() < 0.15, "error ratio {ratio}");
}

#[test]
fn free_body_conserves_momentum_and_follows_eulers_equations() {
    let mut body = bundled("floating_body.urdf", true);
    body.set_gravity(Vec3::ZERO);
    let q0 = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let v0 = [2.0, -3.0, 1.0, 0.3, 0.1, 0.2];
    let tr = run(&body, &q0, &v0, 2.0, 1e-3, Integrator::Rk4, &mut ZeroTorque);
    let mut data = Data::new(&body);
    let h0 = momentum(&body, &mut data, &q0, &v0).unwrap().to_array();
    for k in (0..tr.len()).step_by(100) {
        let q = &tr.q[k * 7..k * 7 + 7];
        let v = &tr.v[k * 6..k * 6 + 6];
        let h = momentum(&body, &mut data, q, v).unwrap().to_array();
        assert!(rel_err(&h, &h0) < 1e-10, "momentum drift at sample {k}");
        let n: f64 = q[3..7].iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((n - 1.0).abs() < 1e-12, "quaternion norm {n}");
    }
    // ω(t) by an independent integration of Euler's equations I ω̇ + ω × I ω = 0 about the COM
    let ic = body.inertias[1].inertia_about_com();
    let inv = {
        // 3×3 inverse by cofactors
        let m = ic.0;
        let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
        let c = |i: usize, j: usize| {
            let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
            let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
            m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
        };
        Mat3([[c(0, 0), c(1, 0), c(2, 0)], [c(0, 1), c(1, 1), c(2, 1)], [c(0, 2), c(1, 2), c(2, 2)]]) * (1.0 / det)
    };
    let f = |w: Vec3| -> Vec3 { -inv.mul_vec(&w.cross(&ic.mul_vec(&w))) };
    let mut w = Vec3::new(v0[0], v0[1], v0[2]);
    let h = 1e-4;
    for _ in 0..20000 {
        let k1 = f(w);
        let k2 = f(w + k1 * (h / 2.0));
        let k3 = f(w + k2 * (h / 2.0));
        let k4 = f(w + k3 * h);
        w += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    let wt = &tr.v[tr.v.len() - 6..tr.v.len() - 3];
    assert!(rel_err(wt, &w.0) < 1e-9, "{wt:?} vs {w:?}");
}

#[test]
fn dopri5_meets_its_tolerance_at_the_requested_times() {
    let arm = arm_with_armature();
    let q0 = [0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.0];
    let reference = run(&arm, &q0, &[0.0; 7], 2.0, 1e-4, Integrator::Rk4, &mut ZeroTorque);
    let opts = SimOptions { t1: 2.0, dt: 0.01, integrator: Integrator::Dopri5 { rtol: 1e-9, atol: 1e-11 }, ..Default::default() };
    let tr = simulate(&arm, &q0, &[0.0; 7], &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap();
    assert_eq!(tr.len(), 201);
    assert!(tr.steps < 2000, "{} steps", tr.steps);
    for k in 0..tr.len() {
        assert!((tr.t[k] - 0.01 * k as f64).abs() < 1e-12);
        let kr = k * 100;
        let e = rel_err(&tr.q[k * 7..k * 7 + 7], &reference.q[kr * 7..kr * 7 + 7]);
        assert!(e < 1e-6, "sample {k}: {e:e}");
    }
}

#[test]
fn gravity_compensation_holds_the_arm_still() {
    let arm = bundled("arm7.urdf", false);
    let q0 = [0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.0];
    let tr = run(&arm, &q0, &[0.0; 7], 2.0, 1e-3, Integrator::Rk4, &mut GravityCompensation);
    let dq = rel_err(last_row(&tr.q, 7), &q0);
    assert!(dq < 1e-9, "moved by {dq:e}");
}

#[test]
fn pd_and_computed_torque_reach_their_targets() {
    let arm = arm_with_armature();
    let q0 = [0.0; 7];
    let target = [0.5, -0.4, 0.3, -1.2, 0.2, 0.6, -0.3];
    let mut pd = Pd::new(&arm, &[200.0; 7], &[40.0; 7], &target, &[0.0; 7], true).unwrap();
    let opts = SimOptions { t1: 5.0, dt: 1e-3, joint_dynamics: true, ..Default::default() };
    let tr = simulate(&arm, &q0, &[0.0; 7], &opts, &mut pd, &mut |_| true).map_err(|f| f.error).unwrap();
    let e = rel_err(last_row(&tr.q, 7), &target);
    assert!(e < 1e-2, "PD error {e:e}");
    // computed torque tracks a moving reference q_ref(t) = A sin(ω t)
    let ts: Vec<f64> = (0..=300).map(|k| k as f64 * 0.01).collect();
    let (amp, w) = (0.4, 2.0);
    let qs: Vec<f64> = ts.iter().flat_map(|t| (0..7).map(move |i| amp * (w * t + i as f64).sin())).collect();
    let vs: Vec<f64> = ts.iter().flat_map(|t| (0..7).map(move |i| amp * w * (w * t + i as f64).cos())).collect();
    let accs: Vec<f64> = ts.iter().flat_map(|t| (0..7).map(move |i| -amp * w * w * (w * t + i as f64).sin())).collect();
    let reference = Reference::new(&arm, &ts, &qs, Some(&vs), Some(&accs)).unwrap();
    let mut ct = ComputedTorque::new(&arm, &[100.0; 7], &[20.0; 7], reference).unwrap();
    let q0: Vec<f64> = (0..7).map(|i| amp * (i as f64).sin() + 0.05).collect();
    let tr = run(&arm, &q0, &vs[..7], 3.0, 1e-3, Integrator::Rk4, &mut ct);
    let k = tr.len() - 1;
    let e = rel_err(&tr.q[k * 7..], &qs[300 * 7..]);
    assert!(e < 1e-4, "computed-torque tracking error {e:e}");
}

#[test]
fn inverse_dynamics_of_a_simulated_trajectory_recovers_tau() {
    let arm = arm_with_armature();
    let q0 = [0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.0];
    let tau = [5.0, -3.0, 2.0, 1.0, -0.5, 0.3, 0.1];
    let mut c = ConstantTorque::new(&arm, &tau).unwrap();
    let tr = run(&arm, &q0, &[0.0; 7], 1.0, 1e-3, Integrator::Rk4, &mut c);
    let mut data = Data::new(&arm);
    // exact v, a: exact τ
    let t_exact = inverse_dynamics_trajectory(&arm, &mut data, &tr.t, &tr.q, Some(&tr.v), Some(&tr.a)).unwrap();
    for k in 0..tr.len() {
        assert!(rel_err(&t_exact[k * 7..k * 7 + 7], &tau) < 1e-9);
    }
    // from q(t) alone: second-order differences
    let t_fd = inverse_dynamics_trajectory(&arm, &mut data, &tr.t, &tr.q, None, None).unwrap();
    for k in 0..tr.len() {
        assert!(rel_err(&t_fd[k * 7..k * 7 + 7], &tau) < 1e-3, "sample {k}");
    }
}

#[test]
fn inverse_dynamics_trajectory_on_a_floating_base_and_uneven_times() {
    let mut body = bundled("floating_body.urdf", true);
    body.set_gravity(Vec3::ZERO);
    let q0 = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0];
    let v0 = [1.0, -0.5, 0.8, 0.3, 0.1, 0.2];
    let tr = run(&body, &q0, &v0, 0.5, 1e-4, Integrator::Rk4, &mut ZeroTorque);
    // uneven subsampling
    let idx: Vec<usize> = (0..tr.len()).filter(|k| k % 7 == 0 || k % 11 == 0).collect();
    let t: Vec<f64> = idx.iter().map(|&k| tr.t[k]).collect();
    let q: Vec<f64> = idx.iter().flat_map(|&k| tr.q[k * 7..k * 7 + 7].to_vec()).collect();
    let mut data = Data::new(&body);
    let tau = inverse_dynamics_trajectory(&body, &mut data, &t, &q, None, None).unwrap();
    let worst = tau.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(worst < 1e-4, "free motion needs no force, got {worst:e}");
}

struct Exploding;
impl Controller for Exploding {
    fn torque(&mut self, _: &Model, _: &mut Data, t: f64, _: &[f64], _: &[f64], tau: &mut [f64]) -> Result<()> {
        tau.iter_mut().for_each(|x| *x = if t > 0.5 { 1e12 } else { 0.0 });
        Ok(())
    }
}

#[test]
fn divergence_stops_the_run_and_keeps_the_trajectory() {
    let pend = bundled("pendulum.urdf", false);
    let opts = SimOptions { t1: 2.0, dt: 1e-3, ..Default::default() };
    let f = simulate(&pend, &[0.1], &[0.0], &opts, &mut Exploding, &mut |_| true).unwrap_err();
    match f.error {
        Error::Diverged { time, ref message } => {
            assert!(time > 0.5 && time < 0.6, "at {time}");
            assert!(message.contains("joint 'hinge'"), "{message}");
        }
        ref e => panic!("unexpected {e}"),
    }
    assert!(f.trajectory.len() > 500 && f.trajectory.t.last().unwrap() < &0.6);
    // a NaN torque is reported too
    struct NanTorque;
    impl Controller for NanTorque {
        fn torque(&mut self, _: &Model, _: &mut Data, _: f64, _: &[f64], _: &[f64], tau: &mut [f64]) -> Result<()> {
            tau[0] = f64::NAN;
            Ok(())
        }
    }
    let f = simulate(&pend, &[0.1], &[0.0], &opts, &mut NanTorque, &mut |_| true).unwrap_err();
    assert!(f.error.to_string().contains("non-finite τ[0]"), "{}", f.error);
    // bad arguments
    let bad = SimOptions { dt: -1.0, ..Default::default() };
    let f = simulate(&pend, &[0.1], &[0.0], &bad, &mut ZeroTorque, &mut |_| true).unwrap_err();
    assert!(f.error.to_string().contains("argument 'dt'"));
    let f = simulate(&pend, &[0.1, 0.2], &[0.0], &opts, &mut ZeroTorque, &mut |_| true).unwrap_err();
    assert!(f.error.to_string().contains("argument 'q0' has length 2, expected 1"), "{}", f.error);
    // the progress callback can stop the run
    let f = simulate(&pend, &[0.1], &[0.0], &opts, &mut ZeroTorque, &mut |x| x < 0.3).unwrap_err();
    assert!(matches!(f.error, Error::Interrupted { .. }));
}

#[test]
fn joint_damping_dissipates_energy() {
    let arm = arm_with_armature();
    let q0 = [0.3, 0.5, -0.2, -1.0, 0.4, 0.8, 0.0];
    let opts = SimOptions { t1: 3.0, dt: 1e-3, joint_dynamics: true, ..Default::default() };
    let tr = simulate(&arm, &q0, &[1.0; 7], &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap();
    let e: Vec<f64> = tr.kinetic_energy.iter().zip(&tr.potential_energy).map(|(t, u)| t + u).collect();
    assert!(e.windows(2).all(|w| w[1] <= w[0] + 1e-9), "energy increased");
    assert!(e[e.len() - 1] < e[0] - 1.0);
}
