//! The checks at the API boundary: non-unit quaternions are errors past the tolerance, results
//! that overflow are errors naming the result, not inf/NaN.

mod common;

use common::bundled;
use treedyn::model::QUATERNION_TOLERANCE;
use treedyn::{aba, crba, difference, kinetic_energy, neutral, rnea, Data, Error};

#[test]
fn quaternions_are_unit_within_the_tolerance_or_an_error() {
    let m = bundled("arm7.urdf", true);
    let mut d = Data::new(&m);
    let mut q = vec![0.0; m.nq];
    neutral(&m, &mut q).unwrap();
    let z = vec![0.0; m.nv];
    let tau0 = rnea(&m, &mut d, &q, &z, &z).unwrap().to_vec();
    // just inside the tolerance: the normalised rotation (here the identity)
    let mut inside = q.clone();
    inside[3] = (1.0 + 0.9 * QUATERNION_TOLERANCE).sqrt();
    let tau = rnea(&m, &mut d, &inside, &z, &z).unwrap();
    assert!(common::rel_err(tau, &tau0) < 1e-12);
    // just outside: an error naming the joint and the slice of q
    let mut outside = q.clone();
    outside[3] = (1.0 + 1.1 * QUATERNION_TOLERANCE).sqrt();
    let e = rnea(&m, &mut d, &outside, &z, &z).unwrap_err().to_string();
    assert!(e.contains("argument 'q': the quaternion of joint 'root_joint' (q[3..7]) has norm 1.00000055"), "{e}");
    assert!(e.contains("normalize(q)"), "{e}");
    let e = difference(&m, &q, &outside, &mut vec![0.0; m.nv]).unwrap_err().to_string();
    assert!(e.contains("argument 'q1': the quaternion of joint 'root_joint' (q1[3..7])"), "{e}");
    outside[3..7].copy_from_slice(&[0.0; 4]);
    let e = crba(&m, &mut d, &outside).unwrap_err().to_string();
    assert!(e.contains("(q[3..7]) is zero"), "{e}");
}

#[test]
fn overflowing_results_are_errors_naming_the_result() {
    let m = bundled("arm7.urdf", false);
    let mut d = Data::new(&m);
    let q = vec![0.3; m.nq];
    let huge = vec![1e200; m.nv];
    let z = vec![0.0; m.nv];
    for (e, result) in [
        (rnea(&m, &mut d, &q, &huge, &z).unwrap_err(), "tau"),
        (aba(&m, &mut d, &q, &huge, &z, None).unwrap_err(), "ddq"),
        (kinetic_energy(&m, &mut d, &q, &huge).unwrap_err(), "kinetic energy"),
    ] {
        assert!(matches!(&e, Error::Overflow { result: r, .. } if r == result), "{e}");
        assert!(e.to_string().contains("too large for double precision"), "{e}");
    }
    // large but representable: fine
    let big = vec![1e100; m.nv];
    assert!(rnea(&m, &mut d, &q, &big, &z).unwrap().iter().all(|x| x.is_finite()));
}

#[test]
fn an_overflowing_mass_matrix_is_an_error() {
    // a slider pushed out to 1e300 m: the base block of M holds m·p² ~ 1e600
    let m = bundled("tree.urdf", true);
    let mut d = Data::new(&m);
    let mut q = vec![0.0; m.nq];
    neutral(&m, &mut q).unwrap();
    let k = m.joints[m.joint_id("right_slide").unwrap()].idx_q;
    q[k] = 1e300;
    let e = crba(&m, &mut d, &q).unwrap_err();
    assert!(matches!(&e, Error::Overflow { result, .. } if result == "M"), "{e}");
    q[k] = 0.5;
    assert!(crba(&m, &mut d, &q).unwrap().iter().all(|x| x.is_finite()));
}

#[test]
fn a_simulation_too_long_to_record_is_refused_before_it_starts() {
    use treedyn::{simulate, Integrator, SimOptions, ZeroTorque};
    let m = bundled("pendulum.urdf", false);
    let mut q = vec![0.0; m.nq];
    neutral(&m, &mut q).unwrap();
    let v = vec![0.0; m.nv];
    // 1e18 samples; and a span whose length overflows
    for (t0, t1, dt) in [(0.0, 1e15, 1e-3), (-f64::MAX, f64::MAX, 1.0)] {
        let opts = SimOptions { t0, t1, dt, integrator: Integrator::Rk4, ..Default::default() };
        let e = simulate(&m, &q, &v, &opts, &mut ZeroTorque, &mut |_| true).unwrap_err().error.to_string();
        assert!(e.contains("argument 't_span'"), "{e}");
    }
    let opts = SimOptions { t0: 0.0, t1: 0.01, dt: 1e-3, integrator: Integrator::Rk4, ..Default::default() };
    assert!(simulate(&m, &q, &v, &opts, &mut ZeroTorque, &mut |_| true).is_ok());
}
