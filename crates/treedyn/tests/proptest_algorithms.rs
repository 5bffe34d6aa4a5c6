//! Property tests of the algorithms on random kinematic trees (the generators of
//! `tests/common`): ABA inverts RNEA, the LTDL forward dynamics and M⁻¹ agree with ABA, CRBA
//! equals the RNEA columns, ½ vᵀ M v is the kinetic energy, the four-state lanes agree with the
//! one-state algorithms, and integrate / difference round trip.
mod common;
use common::{random_state, random_tree, rel_err};
use proptest::prelude::*;
use treedyn::simd::lanes::{aba_lanes, rnea_lanes, supports_aba, AbaLaneData, LANES};
use treedyn::*;

/// (model, q, v, a, f_ext): a random tree of 2–12 links, fixed or floating base, with or without
/// planar joints and armature, and a random state.
fn case() -> impl Strategy<Value = (Model, Vec<f64>, Vec<f64>, Vec<f64>, Vec<Force>)> {
    (any::<u64>(), 2usize..12, any::<bool>(), any::<bool>(), any::<bool>(), any::<u64>()).prop_map(
        |(seed, n, floating, planar, armature, state_seed)| {
            let mut m = random_tree(seed, n, floating, planar);
            if armature {
                let arm: Vec<f64> = (0..m.nv).map(|k| 0.01 * (k % 3) as f64).collect();
                m.set_armature(&arm).unwrap();
            }
            let mut rng = treedyn::Rng::new(state_seed);
            let (q, v, a) = random_state(&m, &mut rng);
            let f: Vec<Force> = (0..m.n_bodies())
                .map(|_| Force::from_slice(&(0..6).map(|_| rng.range(-1.0, 1.0)).collect::<Vec<_>>()))
                .collect();
            (m, q, v, a, f)
        },
    )
}

fn mat_vec(m: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n).map(|i| (0..n).map(|j| m[i * n + j] * x[j]).sum()).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(2026), ..ProptestConfig::default() })]

    #[test]
    fn aba_inverts_rnea_and_agrees_with_ltdl_and_minv((m, q, v, a, f) in case()) {
        let mut d = Data::new(&m);
        for fe in [None, Some(&f[..])] {
            let tau = match fe {
                None => rnea(&m, &mut d, &q, &v, &a).unwrap().to_vec(),
                Some(f) => rnea_ext(&m, &mut d, &q, &v, &a, f).unwrap().to_vec(),
            };
            let a1 = aba(&m, &mut d, &q, &v, &tau, fe).unwrap().to_vec();
            prop_assert!(rel_err(&a1, &a) < 1e-9, "ABA(RNEA(a)) vs a: {}", rel_err(&a1, &a));
            let a2 = forward_dynamics_crba(&m, &mut d, &q, &v, &tau, fe).unwrap().to_vec();
            prop_assert!(rel_err(&a2, &a) < 1e-9, "LTDL vs a: {}", rel_err(&a2, &a));
            // q̈ = M⁻¹ (τ − c̃)
            let c = bias_forces(&m, &mut d, &q, &v, fe).unwrap().to_vec();
            let minv = inverse_mass_matrix(&m, &mut d, &q).unwrap().to_vec();
            let rhs: Vec<f64> = tau.iter().zip(&c).map(|(t, c)| t - c).collect();
            let a3 = mat_vec(&minv, &rhs);
            prop_assert!(rel_err(&a3, &a) < 1e-8, "M⁻¹(τ − c) vs a: {}", rel_err(&a3, &a));
        }
    }

    #[test]
    fn crba_equals_rnea_columns_and_gives_the_kinetic_energy((m, q, v, _a, _f) in case()) {
        let mut d = Data::new(&m);
        let mm = crba(&m, &mut d, &q).unwrap().to_vec();
        let mr = mass_matrix_rnea(&m, &mut d, &q).unwrap().to_vec();
        prop_assert!(rel_err(&mm, &mr) < 1e-12, "CRBA vs RNEA columns: {}", rel_err(&mm, &mr));
        let n = m.nv;
        for i in 0..n {
            for j in 0..i {
                prop_assert_eq!(mm[i * n + j], mm[j * n + i]);
            }
        }
        let half_vmv = 0.5 * v.iter().zip(mat_vec(&mm, &v)).map(|(a, b)| a * b).sum::<f64>();
        let t = kinetic_energy(&m, &mut d, &q, &v).unwrap();
        prop_assert!((half_vmv - t).abs() <= 1e-10 * (1.0 + t.abs()), "½vᵀMv = {} vs T = {}", half_vmv, t);
        prop_assert!(t >= 0.0);
    }

    #[test]
    fn lanes_agree_with_one_state((m, q, v, a, _f) in case(), seeds in prop::array::uniform3(any::<u64>())) {
        prop_assume!(supports_aba(&m));
        let mut d = Data::new(&m);
        // lane 0 is the case's state, the others random ones
        let mut states = vec![(q, v, a)];
        for s in seeds {
            states.push(random_state(&m, &mut treedyn::Rng::new(s)));
        }
        let q4: [&[f64]; LANES] = std::array::from_fn(|l| states[l].0.as_slice());
        let v4: [&[f64]; LANES] = std::array::from_fn(|l| states[l].1.as_slice());
        let a4: [&[f64]; LANES] = std::array::from_fn(|l| states[l].2.as_slice());
        let mut tau = vec![vec![0.0; m.nv]; LANES];
        let mut ws = AbaLaneData::new(&m);
        {
            let [t0, t1, t2, t3] = &mut tau[..] else { unreachable!() };
            rnea_lanes(&m, ws.rnea_data(), q4, v4, a4, [t0, t1, t2, t3]).unwrap();
        }
        let mut ddq = vec![vec![0.0; m.nv]; LANES];
        {
            let t4: [&[f64]; LANES] = std::array::from_fn(|l| tau[l].as_slice());
            let [o0, o1, o2, o3] = &mut ddq[..] else { unreachable!() };
            aba_lanes(&m, &mut ws, q4, v4, t4, [o0, o1, o2, o3]).unwrap();
        }
        for l in 0..LANES {
            let t1 = rnea(&m, &mut d, q4[l], v4[l], a4[l]).unwrap().to_vec();
            prop_assert!(rel_err(&tau[l], &t1) < 1e-12, "lane {} RNEA: {}", l, rel_err(&tau[l], &t1));
            let a1 = aba(&m, &mut d, q4[l], v4[l], &tau[l], None).unwrap().to_vec();
            prop_assert!(rel_err(&ddq[l], &a1) < 1e-10, "lane {} ABA: {}", l, rel_err(&ddq[l], &a1));
            prop_assert!(rel_err(&ddq[l], a4[l]) < 1e-9, "lane {} ABA(RNEA(a)) vs a", l);
        }
    }

    #[test]
    fn integrate_and_difference_round_trip((m, q, v, _a, _f) in case(), dt in -1.0..1.0f64) {
        // a base turned by π or more comes back by the shorter way round (log's principal value)
        let base_turn = if m.quaternions.is_empty() { 0.0 } else { (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() * dt.abs() };
        prop_assume!(base_turn < std::f64::consts::PI - 0.1);
        let mut q1 = vec![0.0; m.nq];
        integrate(&m, &q, &v, dt, &mut q1).unwrap();
        let mut dq = vec![0.0; m.nv];
        difference(&m, &q, &q1, &mut dq).unwrap();
        let vdt: Vec<f64> = v.iter().map(|x| x * dt).collect();
        prop_assert!(rel_err(&dq, &vdt) < 1e-9, "difference(q, q ⊕ v dt) vs v dt: {}", rel_err(&dq, &vdt));
        let mut q2 = vec![0.0; m.nq];
        integrate(&m, &q, &dq, 1.0, &mut q2).unwrap();
        prop_assert!(rel_err(&q2, &q1) < 1e-12);
    }
}
