//! Rollouts against separate runs: each run of `rollout` is bit for bit `simulate` from its state
//! (fixed and floating bases, ball joints, each controller, each fixed-step scheme, joint
//! dynamics), an open-loop input is bit for bit a chain of `step` calls on simulate's time grid, a diverging run is marked
//! while the others finish, and bad arguments are named.
mod common;
use common::*;
use treedyn::*;

fn states(model: &Model, n: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let (mut q0, mut v0) = (Vec::new(), Vec::new());
    for _ in 0..n {
        let (q, v, _) = random_state(model, &mut rng);
        q0.extend(q);
        v0.extend(v.iter().map(|x| 0.5 * x));
    }
    (q0, v0)
}

/// A fresh controller per run.
type MakeController<'a> = dyn Fn() -> Box<dyn Controller> + 'a;

struct Out {
    q: Vec<f64>,
    v: Vec<f64>,
    tau: Vec<f64>,
    outcomes: Vec<RunOutcome>,
}

fn roll(model: &Model, n: usize, q0: &[f64], v0: &[f64], opts: &RolloutOptions, c: &mut dyn Controller, tau: Option<(&[f64], bool)>) -> Out {
    let (nq, nv, s) = (model.nq, model.nv, opts.steps);
    let (mut q, mut v, mut t) = (vec![0.0; n * (s + 1) * nq], vec![0.0; n * (s + 1) * nv], vec![0.0; n * s * nv]);
    let rec = RunRecord { q: Some(&mut q), v: Some(&mut v), tau: Some(&mut t), ..Default::default() };
    let outcomes = rollout(model, n, q0, v0, opts, c, tau, rec).unwrap();
    Out { q, v, tau: t, outcomes }
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Every run equals `simulate` over (0, steps·dt) from its state with a fresh controller.
fn check_against_simulate(what: &str, model: &Model, opts: &RolloutOptions, make: &dyn Fn() -> Box<dyn Controller>) {
    // a group of four in lockstep (SIMD across the runs) and one alone
    let n = 5;
    let (q0, v0) = states(model, n, 7);
    let (nq, nv, s) = (model.nq, model.nv, opts.steps);
    let out = roll(model, n, &q0, &v0, opts, make().as_mut(), None);
    for i in 0..n {
        assert!(out.outcomes[i].error.is_none(), "{what} run {i}: {:?}", out.outcomes[i].error);
        assert_eq!(out.outcomes[i].samples, s + 1);
        let sim = SimOptions {
            t0: 0.0,
            t1: s as f64 * opts.dt,
            dt: opts.dt,
            integrator: opts.integrator,
            joint_dynamics: opts.joint_dynamics,
            f_ext: opts.f_ext.clone(),
            max_speed: opts.max_speed,
            ..Default::default()
        };
        let tr = simulate(model, &q0[i * nq..(i + 1) * nq], &v0[i * nv..(i + 1) * nv], &sim, make().as_mut(), &mut |_| true)
            .map_err(|f| f.error)
            .unwrap();
        assert_eq!(tr.len(), s + 1, "{what}");
        let qi = &out.q[i * (s + 1) * nq..(i + 1) * (s + 1) * nq];
        let vi = &out.v[i * (s + 1) * nv..(i + 1) * (s + 1) * nv];
        let ti = &out.tau[i * s * nv..(i + 1) * s * nv];
        assert_eq!(bits(qi), bits(&tr.q), "{what} run {i}: q");
        assert_eq!(bits(vi), bits(&tr.v), "{what} run {i}: v");
        assert_eq!(bits(ti), bits(&tr.tau[..s * nv]), "{what} run {i}: tau");
        for k in 0..=s {
            assert_eq!(opts.time(k).to_bits(), tr.t[k].to_bits(), "{what}: t[{k}]");
        }
    }
}

fn models() -> Vec<(&'static str, Model)> {
    let mut damped = bundled("arm7.urdf", false);
    damped.set_armature(&[0.05; 7]).unwrap();
    vec![
        ("arm7 fixed", damped),
        ("arm7 floating", bundled("arm7.urdf", true)),
        ("ball_humanoid floating", bundled("ball_humanoid.urdf", true)),
        ("random tree floating", random_tree(104, 7, true, true)),
    ]
}

#[test]
fn each_run_is_simulate_bit_for_bit_with_each_controller() {
    for (name, model) in models() {
        let nv = model.nv;
        let mut target = vec![0.0; model.nq];
        neutral(&model, &mut target).unwrap();
        let mut rng = Rng::new(3);
        let tau_c: Vec<f64> = (0..nv).map(|_| rng.range(-1.0, 1.0)).collect();
        // a reference to track: the neutral configuration, then a random one
        let mut q1 = vec![0.0; model.nq];
        random_configuration(&model, &mut rng, &mut q1).unwrap();
        let reference = || Reference::new(&model, &[0.0, 0.05], &[target.clone(), q1.clone()].concat(), None, None).unwrap();
        let controllers: Vec<(&str, Box<MakeController>)> = vec![
            ("zero", Box::new(|| Box::new(ZeroTorque))),
            ("constant", Box::new(|| Box::new(ConstantTorque::new(&model, &tau_c).unwrap()))),
            ("gravity", Box::new(|| Box::new(GravityCompensation))),
            ("pd", Box::new(|| Box::new(Pd::new(&model, &vec![2.0; nv], &vec![0.2; nv], &target, &vec![0.0; nv], true).unwrap()))),
            ("computed torque", Box::new(|| Box::new(ComputedTorque::new(&model, &vec![50.0; nv], &vec![10.0; nv], reference()).unwrap()))),
        ];
        // computed torque on a floating base needs the base actuated (the base's commanded
        // accelerations would otherwise throw the light arm about until it diverges)
        let mut all = model.clone();
        all.set_actuated(&(0..nv).collect::<Vec<_>>()).unwrap();
        for (cname, make) in &controllers {
            let opts = RolloutOptions { steps: 40, dt: 2e-3, ..Default::default() };
            let m = if *cname == "computed torque" { &all } else { &model };
            check_against_simulate(&format!("{name}, {cname}"), m, &opts, make.as_ref());
        }
    }
}

#[test]
fn each_scheme_joint_dynamics_and_external_wrenches_match_simulate() {
    let mut model = bundled("arm7.urdf", true);
    // damping, friction and springs on the arm's joints (the free-flyer's six have none)
    let nv = model.nv;
    for k in 6..nv {
        model.damping[k] = 0.3;
        model.friction[k] = 0.05;
        model.stiffness[k] = 2.0;
    }
    let f_ext: Vec<Force> = (0..model.n_bodies()).map(|b| Force::from_slice(&[0.0, 0.1 * b as f64, 0.0, 0.0, 0.0, 1.0])).collect();
    for integrator in [Integrator::Euler, Integrator::SemiImplicitEuler, Integrator::Rk4] {
        let opts = RolloutOptions { steps: 30, dt: 1e-3, integrator, joint_dynamics: true, f_ext: Some(f_ext.clone()), ..Default::default() };
        check_against_simulate(&format!("{integrator:?}"), &model, &opts, &|| Box::new(GravityCompensation));
    }
}

#[test]
fn an_open_loop_input_is_a_chain_of_steps() {
    for (name, model) in models() {
        let (nq, nv, s, n) = (model.nq, model.nv, 25, 6);
        let (q0, v0) = states(&model, n, 11);
        let mut rng = Rng::new(5);
        let tau: Vec<f64> = (0..n * s * nv).map(|_| rng.range(-2.0, 2.0)).collect();
        let opts = RolloutOptions { steps: s, dt: 1e-3, ..Default::default() };
        for per_run in [false, true] {
            let out = roll(&model, n, &q0, &v0, &opts, &mut ZeroTorque, Some((&tau[..if per_run { n * s * nv } else { s * nv }], per_run)));
            let mut data = Data::new(&model);
            for i in 0..n {
                assert!(out.outcomes[i].error.is_none());
                let rows = if per_run { &tau[i * s * nv..(i + 1) * s * nv] } else { &tau[..s * nv] };
                let mut q = q0[i * nq..(i + 1) * nq].to_vec();
                normalize(&model, &mut q).unwrap();
                let mut v = v0[i * nv..(i + 1) * nv].to_vec();
                let (mut qn, mut vn) = (vec![0.0; nq], vec![0.0; nv]);
                for k in 0..=s {
                    let at = (i * (s + 1) + k) * nq;
                    assert_eq!(bits(&out.q[at..at + nq]), bits(&q), "{name} per_run {per_run} run {i}: q[{k}]");
                    let at = (i * (s + 1) + k) * nv;
                    assert_eq!(bits(&out.v[at..at + nv]), bits(&v), "{name} per_run {per_run} run {i}: v[{k}]");
                    if k == s {
                        break;
                    }
                    let tk = &rows[k * nv..(k + 1) * nv];
                    assert_eq!(bits(&out.tau[(i * s + k) * nv..(i * s + k + 1) * nv]), bits(tk));
                    // simulate's step k is t_{k+1} − t_k on its time grid (not always dt to the bit)
                    let h = opts.time(k + 1) - opts.time(k);
                    step(&model, &mut data, &q, &v, tk, h, opts.integrator, &StepOptions::default(), &mut qn, &mut vn).unwrap();
                    q.copy_from_slice(&qn);
                    v.copy_from_slice(&vn);
                }
            }
        }
        // a constant open-loop input is the constant-torque controller of simulate, which acts on
        // the actuated coordinates only
        let mut row: Vec<f64> = tau[..nv].to_vec();
        model.mask_unactuated(&mut row);
        let constant: Vec<f64> = row.iter().cycle().take(s * nv).copied().collect();
        let a = roll(&model, n, &q0, &v0, &opts, &mut ZeroTorque, Some((&constant, false)));
        let b = roll(&model, n, &q0, &v0, &opts, &mut ConstantTorque::new(&model, &row).unwrap(), None);
        assert_eq!(bits(&a.q), bits(&b.q), "{name}");
        assert_eq!(bits(&a.v), bits(&b.v), "{name}");
    }
}

#[test]
fn a_diverging_run_is_marked_and_the_others_finish() {
    let model = bundled("arm7.urdf", false);
    let (nq, nv, n, s) = (model.nq, model.nv, 5, 50);
    let (q0, mut v0) = states(&model, n, 2);
    // run 1 starts just under the speed limit and is pushed over it
    let opts = RolloutOptions { steps: s, dt: 1e-3, max_speed: 50.0, ..Default::default() };
    v0[nv..2 * nv].iter_mut().for_each(|x| *x = 49.0);
    // τ = 400 N·m on every joint of run 1 only (open loop, per run)
    let mut tau = vec![0.0; n * s * nv];
    tau[s * nv..2 * s * nv].iter_mut().for_each(|x| *x = 400.0);
    let out = roll(&model, n, &q0, &v0, &opts, &mut ZeroTorque, Some((&tau, true)));
    let bad = &out.outcomes[1];
    assert!(matches!(bad.error, Some(Error::Diverged { .. })), "{:?}", bad.error);
    assert!(bad.samples >= 1 && bad.samples <= s, "{}", bad.samples);
    assert_eq!(bad.failed_at.unwrap().to_bits(), opts.time(bad.samples).to_bits());
    let msg = bad.error.as_ref().unwrap().to_string();
    assert!(msg.contains("speed limit") && msg.contains("joint"), "{msg}");
    // its rows up to the failure are simulate's trajectory up to there, NaN after
    let sim = SimOptions { t1: s as f64 * opts.dt, dt: opts.dt, max_speed: 50.0, ..Default::default() };
    let fail = simulate(&model, &q0[nq..2 * nq], &v0[nv..2 * nv], &sim, &mut ConstantTorque::new(&model, &[400.0; 7]).unwrap(), &mut |_| true)
        .unwrap_err();
    assert_eq!(fail.trajectory.len(), bad.samples);
    // simulate counts the step that diverged among the steps taken (samples 0..k-1 kept, k steps)
    assert_eq!(fail.trajectory.steps, bad.samples);
    assert_eq!(fail.error.to_string(), msg);
    let qi = &out.q[(s + 1) * nq..2 * (s + 1) * nq];
    assert_eq!(bits(&qi[..bad.samples * nq]), bits(&fail.trajectory.q));
    assert!(qi[bad.samples * nq..].iter().all(|x| x.is_nan()));
    assert!(out.tau[s * nv..2 * s * nv][bad.samples * nv..].iter().all(|x| x.is_nan()));
    for i in [0, 2, 3, 4] {
        assert!(out.outcomes[i].error.is_none() && out.outcomes[i].failed_at.is_none());
        // runs 0, 2, 3 were in run 1's group of four: they finish run by run, as simulate
        let tr = simulate(&model, &q0[i * nq..(i + 1) * nq], &v0[i * nv..(i + 1) * nv], &sim, &mut ZeroTorque, &mut |_| true).unwrap();
        assert_eq!(bits(&out.q[i * (s + 1) * nq..(i + 1) * (s + 1) * nq]), bits(&tr.q), "run {i}");
        assert_eq!(out.outcomes[i].samples, s + 1);
        assert!(out.q[i * (s + 1) * nq..(i + 1) * (s + 1) * nq].iter().all(|x| x.is_finite()));
    }
}

#[test]
fn bad_arguments_are_named() {
    let model = bundled("ball_humanoid.urdf", true);
    let (nq, nv) = (model.nq, model.nv);
    let (mut q0, v0) = states(&model, 2, 1);
    let opts = RolloutOptions { steps: 5, ..Default::default() };
    let err = |q0: &[f64], v0: &[f64], opts: &RolloutOptions, tau: Option<(&[f64], bool)>| {
        rollout(&model, 2, q0, v0, opts, &mut ZeroTorque, tau, RunRecord::default()).unwrap_err().to_string()
    };
    let e = err(&q0, &v0, &RolloutOptions { integrator: Integrator::Dopri5 { rtol: 1e-6, atol: 1e-8 }, ..opts.clone() }, None);
    assert!(e.contains("integrator") && e.contains("dopri5") && e.contains("fixed steps"), "{e}");
    let e = err(&q0, &v0, &RolloutOptions { dt: 0.0, ..opts.clone() }, None);
    assert!(e.contains("dt"), "{e}");
    let e = err(&q0[..nq], &v0, &opts, None);
    assert!(e.contains("q0"), "{e}");
    let e = err(&q0, &v0[..nv + 1], &opts, None);
    assert!(e.contains("v0"), "{e}");
    let tau = vec![0.0; 5 * nv];
    let e = err(&q0, &v0, &opts, Some((&tau[..4 * nv], false)));
    assert!(e.contains("tau"), "{e}");
    let mut bad_tau = tau.clone();
    bad_tau[2 * nv + 3] = f64::NAN;
    let e = err(&q0, &v0, &opts, Some((&bad_tau, false)));
    assert!(e.contains("tau") && e.contains("step 2") && e.contains("coordinate 3"), "{e}");
    // a zero quaternion in the second run's base
    q0[nq + 3..nq + 7].iter_mut().for_each(|x| *x = 0.0);
    let e = err(&q0, &v0, &opts, None);
    assert!(e.contains("q0[1]"), "{e}");
    let mut short = vec![0.0; 3];
    let e = rollout(&model, 1, &q0[..nq], &v0[..nv], &opts, &mut ZeroTorque, None, RunRecord { q: Some(&mut short), ..Default::default() })
        .unwrap_err()
        .to_string();
    assert!(e.contains("q (record)"), "{e}");
}

#[test]
fn zero_steps_keep_the_normalised_initial_state() {
    let model = bundled("floating_body.urdf", true);
    let (mut q0, v0) = states(&model, 1, 4);
    q0[3..7].iter_mut().for_each(|x| *x *= 1.0 + 1e-9);
    let out = roll(&model, 1, &q0, &v0, &RolloutOptions { steps: 0, ..Default::default() }, &mut ZeroTorque, None);
    let mut qn = q0.clone();
    normalize(&model, &mut qn).unwrap();
    assert_eq!(bits(&out.q), bits(&qn));
    assert_eq!(bits(&out.v), bits(&v0));
    assert!(out.tau.is_empty() && out.outcomes[0].samples == 1);
}
