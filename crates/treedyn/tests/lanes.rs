//! RNEA over LANES states at once equals the single-state RNEA, bit for bit.
mod common;
use common::*;
use treedyn::lanes::{rnea_lanes, supports, LaneData, LANES};
use treedyn::*;

#[test]
fn lanes_equal_single_state_rnea() {
    let mut checked = 0;
    for (name, model) in test_models() {
        if !supports(&model) {
            continue;
        }
        let mut data = Data::new(&model);
        let mut ws = LaneData::new(&model);
        let mut rng = Rng::new(21);
        for _ in 0..3 {
            let states: Vec<_> = (0..LANES).map(|_| random_state(&model, &mut rng)).collect();
            let mut out = vec![vec![0.0; model.nv]; LANES];
            {
                let mut it = out.iter_mut();
                let outs: [&mut [f64]; LANES] = std::array::from_fn(|_| it.next().unwrap().as_mut_slice());
                rnea_lanes(
                    &model,
                    &mut ws,
                    std::array::from_fn(|l| states[l].0.as_slice()),
                    std::array::from_fn(|l| states[l].1.as_slice()),
                    std::array::from_fn(|l| states[l].2.as_slice()),
                    outs,
                )
                .unwrap();
            }
            for (l, (q, v, a)) in states.iter().enumerate() {
                let tau = rnea(&model, &mut data, q, v, a).unwrap();
                for k in 0..model.nv {
                    // equal values (a zero may differ in sign)
                    assert!(out[l][k] == tau[k], "{name}, lane {l}, coordinate {k}: {} vs {}", out[l][k], tau[k]);
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 10);
}

#[test]
fn lanes_report_the_failing_lane() {
    let model = bundled("arm7.urdf", false);
    let mut ws = LaneData::new(&model);
    let q = [0.1; 7];
    let mut bad = [0.1; 7];
    bad[3] = f64::NAN;
    let z = [0.0; 7];
    let mut out = [[0.0; 7]; LANES];
    let [o0, o1, o2, o3] = &mut out;
    let e = rnea_lanes(&model, &mut ws, [&q, &q, &bad, &q], [&z; LANES], [&z; LANES], [o0, o1, o2, o3]).unwrap_err();
    assert_eq!(e.0, 2);
    assert!(e.1.to_string().contains("argument 'q' holds a non-finite value"));
}

#[test]
fn aba_lanes_equal_single_state_aba() {
    use treedyn::lanes::{aba_lanes, supports_aba, AbaLaneData};
    let mut checked = 0;
    for (name, model) in test_models() {
        if !supports_aba(&model) {
            continue;
        }
        let mut data = Data::new(&model);
        let mut ws = AbaLaneData::new(&model);
        let mut rng = Rng::new(22);
        for _ in 0..3 {
            let states: Vec<_> = (0..LANES).map(|_| random_state(&model, &mut rng)).collect();
            let mut out = vec![vec![0.0; model.nv]; LANES];
            {
                let mut it = out.iter_mut();
                let outs: [&mut [f64]; LANES] = std::array::from_fn(|_| it.next().unwrap().as_mut_slice());
                aba_lanes(
                    &model,
                    &mut ws,
                    std::array::from_fn(|l| states[l].0.as_slice()),
                    std::array::from_fn(|l| states[l].1.as_slice()),
                    std::array::from_fn(|l| states[l].2.as_slice()),
                    outs,
                )
                .unwrap();
            }
            for (l, (q, v, tau)) in states.iter().enumerate() {
                let ddq = aba(&model, &mut data, q, v, tau, None).unwrap();
                for k in 0..model.nv {
                    assert!(out[l][k] == ddq[k], "{name}, lane {l}, coordinate {k}: {} vs {}", out[l][k], ddq[k]);
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 10, "{checked}");
}
