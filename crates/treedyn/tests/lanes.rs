//! RNEA and ABA over LANES states at once equal the single-state algorithms, bit for bit.
mod common;
use common::*;
use treedyn::simd::lanes::{aba_lanes, rnea_lanes, supports, supports_aba, AbaLaneData, LANES};
use treedyn::*;

type Lanes<'a> = [&'a [f64]; LANES];

/// Runs `lanes` on LANES random states of every supported test model and compares each lane with
/// `single` on that state; returns the number of models checked.
fn compare(
    seed: u64,
    supported: fn(&Model) -> bool,
    lanes: impl Fn(&Model, &mut AbaLaneData, Lanes, Lanes, Lanes, [&mut [f64]; LANES]) -> std::result::Result<(), (usize, Error)>,
    single: impl Fn(&Model, &mut Data, &[f64], &[f64], &[f64]) -> Vec<f64>,
) -> usize {
    let mut checked = 0;
    for (name, model) in test_models() {
        if !supported(&model) {
            continue;
        }
        let mut data = Data::new(&model);
        let mut ws = AbaLaneData::new(&model);
        let mut rng = Rng::new(seed);
        for _ in 0..3 {
            let states: Vec<_> = (0..LANES).map(|_| random_state(&model, &mut rng)).collect();
            let mut out = vec![vec![0.0; model.nv]; LANES];
            let mut it = out.iter_mut();
            let outs: [&mut [f64]; LANES] = std::array::from_fn(|_| it.next().unwrap().as_mut_slice());
            let col = |c: usize| -> Lanes { std::array::from_fn(|l| [&states[l].0, &states[l].1, &states[l].2][c].as_slice()) };
            lanes(&model, &mut ws, col(0), col(1), col(2), outs).unwrap();
            for (l, (q, v, x)) in states.iter().enumerate() {
                let expect = single(&model, &mut data, q, v, x);
                for k in 0..model.nv {
                    // equal values (a zero may differ in sign)
                    assert!(out[l][k] == expect[k], "{name}, lane {l}, coordinate {k}: {} vs {}", out[l][k], expect[k]);
                }
            }
        }
        checked += 1;
    }
    checked
}

#[test]
fn lanes_equal_single_state_rnea() {
    let n = compare(
        21,
        supports,
        |m, ws, q, v, a, o| rnea_lanes(m, ws.rnea_data(), q, v, a, o),
        |m, d, q, v, a| rnea(m, d, q, v, a).unwrap().to_vec(),
    );
    assert!(n >= 10, "{n}");
}

#[test]
fn lanes_equal_single_state_aba() {
    let n = compare(22, supports_aba, aba_lanes, |m, d, q, v, tau| aba(m, d, q, v, tau, None).unwrap().to_vec());
    assert!(n >= 10, "{n}");
}

#[test]
fn lanes_report_the_failing_lane() {
    let model = bundled("arm7.urdf", false);
    let mut ws = AbaLaneData::new(&model);
    let q = [0.1; 7];
    let mut bad = [0.1; 7];
    bad[3] = f64::NAN;
    let z = [0.0; 7];
    let mut out = [[0.0; 7]; LANES];
    let [o0, o1, o2, o3] = &mut out;
    let e = rnea_lanes(&model, ws.rnea_data(), [&q, &q, &bad, &q], [&z; LANES], [&z; LANES], [o0, o1, o2, o3]).unwrap_err();
    assert_eq!(e.0, 2);
    assert!(e.1.to_string().contains("argument 'q' holds a non-finite value"));
}

/// The models the lanes do not pack (planar joints): each lane is the single-state call's result.
#[test]
fn lanes_equal_single_state_on_unpacked_models() {
    let unpacked = |m: &Model| !supports(m);
    let n = compare(23, unpacked, |m, ws, q, v, a, o| rnea_lanes(m, ws.rnea_data(), q, v, a, o), |m, d, q, v, a| rnea(m, d, q, v, a).unwrap().to_vec());
    let k = compare(24, unpacked, aba_lanes, |m, d, q, v, tau| aba(m, d, q, v, tau, None).unwrap().to_vec());
    assert!(n >= 1 && k == n, "{n} {k}");
}
