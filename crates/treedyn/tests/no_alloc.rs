//! The algorithms allocate nothing per call once `Data` exists (counting global allocator).
//! Allocations are counted per thread, so that the test harness's own threads (which may allocate
//! at any time) cannot make the count of the calls under test wrong.
mod common;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use treedyn::*;

struct Counting;
thread_local! {
    // const-initialised: reading it never allocates (it is read inside the allocator)
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}
fn count() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}
fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        System.realloc(p, l, n)
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn algorithms_do_not_allocate() {
    for (name, model) in common::test_models().into_iter().chain(common::mimic_models()) {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(1);
        let (q, v, a) = common::random_state(&model, &mut rng);
        let f_ext = vec![Force::ZERO; model.n_bodies()];
        let mut out_q = vec![0.0; model.nq];
        let mut out_v = vec![0.0; model.nv];
        let (mut jac_q, mut jac_v) = (vec![0.0; model.nv * model.nv], vec![0.0; model.nv * model.nv]);
        // (models with mimic joints run the lanes' single-state fallback)
        let lanes_ok = treedyn::simd::lanes::supports_aba(&model) || model.coupling.is_some();
        let mut lane_ws = treedyn::simd::lanes::AbaLaneData::new(&model);
        let mut lane_out = vec![vec![0.0; model.nv]; treedyn::simd::lanes::LANES];
        // a rollout run (10 RK4 steps, PD control, open loop) into preallocated rows
        let mut roll_ws = RolloutWork::new(&model);
        let roll_opts = RolloutOptions { steps: 10, dt: 1e-3, joint_dynamics: true, f_ext: Some(f_ext.clone()), ..Default::default() };
        let mut pd = Pd::new(&model, &vec![1.0; model.nv], &vec![0.1; model.nv], &q, &vec![0.0; model.nv], true).unwrap();
        let open_loop = vec![0.1; 10 * model.nv];
        let (mut roll_q, mut roll_v, mut roll_tau) = (vec![0.0; 11 * model.nq], vec![0.0; 11 * model.nv], vec![0.0; 10 * model.nv]);
        let mut lane_work = LaneWork::new(&model);
        let no_f_ext = RolloutOptions { f_ext: None, ..roll_opts.clone() };
        let mut lane_rows: Vec<Vec<f64>> = vec![vec![0.0; 11 * model.nq]; 4];
        let mut run = |data: &mut Data| {
            for inputs in [Inputs::Controller(&mut pd), Inputs::OpenLoop(&open_loop)] {
                let rec = RunRecord { q: Some(&mut roll_q), v: Some(&mut roll_v), tau: Some(&mut roll_tau), ..Default::default() };
                rollout_run(&model, &mut roll_ws, &q, &v, &roll_opts, inputs, rec).unwrap();
            }
            // four runs in lockstep (recording q)
            let mut it = lane_rows.iter_mut();
            let recs: [RunRecord; 4] = std::array::from_fn(|_| RunRecord { q: Some(it.next().unwrap().as_mut_slice()), ..Default::default() });
            rollout_lanes(&model, &mut roll_ws, &mut lane_work, [&q; 4], [&v; 4], &no_f_ext, LaneInputs::Controller(&mut pd), recs).unwrap();
            rnea(&model, data, &q, &v, &a).unwrap();
            rnea_ext(&model, data, &q, &v, &a, &f_ext).unwrap();
            bias_forces(&model, data, &q, &v, Some(&f_ext)).unwrap();
            gravity_forces(&model, data, &q).unwrap();
            crba(&model, data, &q).unwrap();
            mass_matrix_rnea(&model, data, &q).unwrap();
            aba(&model, data, &q, &v, &a, Some(&f_ext)).unwrap();
            forward_dynamics_crba(&model, data, &q, &v, &a, None).unwrap();
            inverse_mass_matrix(&model, data, &q).unwrap();
            coriolis_matrix(&model, data, &q, &v).unwrap();
            forward_kinematics(&model, data, &q).unwrap();
            update_frame_placements(&model, data);
            frame_jacobian(&model, data, &q, model.frames.len() - 1, ReferenceFrame::LocalWorldAligned).unwrap();
            body_jacobian(&model, data, &q, model.n_bodies() - 1).unwrap();
            kinetic_energy(&model, data, &q, &v).unwrap();
            potential_energy(&model, data, &q).unwrap();
            mechanical_energy(&model, data, &q, &v).unwrap();
            center_of_mass(&model, data, &q).unwrap();
            momentum(&model, data, &q, &v).unwrap();
            torque_regressor(&model, data, &q, &v, &a).unwrap();
            kinetic_energy_regressor(&model, data, &q, &v).unwrap();
            potential_energy_regressor(&model, data, &q).unwrap();
            rnea_derivatives(&model, data, &q, &v, &a, Some(&f_ext)).unwrap();
            aba_derivatives(&model, data, &q, &v, &a, Some(&f_ext)).unwrap();
            gravity_derivatives(&model, data, &q).unwrap();
            frame_velocity_derivatives(&model, data, &q, &v, model.frames.len() - 1, ReferenceFrame::World).unwrap();
            com_jacobian(&model, data, &q).unwrap();
            centroidal_momentum_matrix(&model, data, &q).unwrap();
            centroidal_momentum(&model, data, &q, &v).unwrap();
            centroidal_momentum_matrix_derivative(&model, data, &q, &v).unwrap();
            locked_inertia(&model, data, &q).unwrap();
            centroidal_momentum_derivatives(&model, data, &q, &v).unwrap();
            integrate_jacobians(&model, &q, &v, 0.01, &mut jac_q, &mut jac_v).unwrap();
            for scheme in [Integrator::Euler, Integrator::SemiImplicitEuler, Integrator::Rk4] {
                let so = StepOptions { joint_dynamics: true, f_ext: Some(&f_ext) };
                step(&model, data, &q, &v, &a, 0.01, scheme, &so, &mut out_q, &mut out_v).unwrap();
                linearize_step(&model, data, &q, &v, &a, 0.01, scheme, &so).unwrap();
            }
            integrate(&model, &q, &v, 0.01, &mut out_q).unwrap();
            difference(&model, &q, &out_q, &mut out_v).unwrap();
            if lanes_ok {
                use treedyn::simd::lanes::{aba_lanes, rnea_lanes, LANES};
                let mut it = lane_out.iter_mut();
                let outs: [&mut [f64]; LANES] = std::array::from_fn(|_| it.next().unwrap().as_mut_slice());
                rnea_lanes(&model, lane_ws.rnea_data(), [&q; LANES], [&v; LANES], [&a; LANES], outs).unwrap();
                let mut it = lane_out.iter_mut();
                let outs: [&mut [f64]; LANES] = std::array::from_fn(|_| it.next().unwrap().as_mut_slice());
                aba_lanes(&model, &mut lane_ws, [&q; LANES], [&v; LANES], [&a; LANES], outs).unwrap();
            }
        };
        run(&mut data);
        let before = allocations();
        run(&mut data);
        let after = allocations();
        assert_eq!(after - before, 0, "{name}: {} allocations in one round of calls", after - before);
    }
}

#[test]
fn constraint_algorithms_do_not_allocate() {
    // welded and point feet, a loop between the hands, Baumgarte gains with anchors; with and
    // without the proximal iterations
    let model = common::bundled("ball_humanoid.urdf", true);
    let f = |n: &str| model.frame_id(n).unwrap();
    let mut rng = Rng::new(2);
    let (q, v, tau) = common::random_state(&model, &mut rng);
    let anchor = frame_placement(&model, &mut Data::new(&model), &q, f("left_foot")).unwrap();
    let sets = [
        vec![Constraint::weld(&model, f("left_foot")).unwrap().with_anchor(anchor).unwrap().with_baumgarte(10.0, 2.0).unwrap(), Constraint::point(&model, f("right_foot")).unwrap()],
        vec![Constraint::point(&model, f("left_foot")).unwrap(), Constraint::r#loop(&model, f("left_hand"), f("right_hand")).unwrap().with_baumgarte(5.0, 1.0).unwrap()],
    ];
    for cons in &sets {
        let mut data = Data::new(&model);
        let mut cd = ConstraintData::new(&model, cons).unwrap();
        for mu in [0.0, 1e-8] {
            let s = ProximalSettings { mu, ..Default::default() };
            let run = |data: &mut Data, cd: &mut ConstraintData| {
                constrained_dynamics(&model, data, cd, &q, &v, &tau, &s).unwrap();
                impulse_dynamics(&model, data, cd, &q, &v, 0.5, &s).unwrap();
                constrained_dynamics_derivatives(&model, data, cd, &q, &v, &tau, &s).unwrap();
            };
            run(&mut data, &mut cd);
            let before = allocations();
            run(&mut data, &mut cd);
            let after = allocations();
            assert_eq!(after - before, 0, "mu = {mu}: {} allocations in one round of constraint calls", after - before);
        }
    }
}

#[test]
fn the_contact_solve_does_not_allocate() {
    // a box resting on a corner edge, and the arm against its limits
    let xml = r#"<mujoco><worldbody><body name="b" pos="0 0 1"><freejoint/><geom type="box" size="0.2 0.15 0.1" mass="2"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.05" mass="0.2"/></body></worldbody></mujoco>"#;
    let boxm = treedyn::io::mjcf::model_from_mjcf_str(xml, "b.xml", &Default::default()).unwrap();
    let arm = common::bundled("arm7.urdf", false);
    let cases: Vec<(Model, Vec<f64>, Option<Ground>, bool)> = vec![
        (boxm, vec![0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0], Some(Ground::default()), false),
        (arm.clone(), arm.upper_position_limit.clone(), None, true),
    ];
    for (model, q, ground, limits) in cases {
        let mut cw = ContactWork::new(&model, ground, limits);
        let v = vec![0.0; model.nv];
        let mut vf = vec![-0.5; model.nv];
        cw.solve(&model, &q, &v, &mut vf, 1e-3).unwrap();
        let before = allocations();
        for _ in 0..3 {
            vf.iter_mut().for_each(|x| *x = -0.5);
            cw.solve(&model, &q, &v, &mut vf, 1e-3).unwrap();
        }
        assert_eq!(allocations() - before, 0, "{}: the contact solve allocated", model.name);
        assert!(cw.rows() > 0, "{}: something was active", model.name);
    }
}
