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
fn an_overflowing_local_jacobian_is_an_error() {
    // two sliders pushed out to 1e308 m each below a revolute joint: in the tip's frame the
    // revolute axis passes 2e308 m away (the local Jacobian checks only the columns it writes)
    use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
    use treedyn::{body_jacobian, frame_jacobian, ReferenceFrame};
    let link = |n: &str| {
        format!(r#"<link name="{n}"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#)
    };
    let joint = |n: &str, t: &str, p: &str, c: &str, axis: &str| {
        format!(
            r#"<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/><origin xyz="0.1 0.2 0.3"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
        )
    };
    let xml = format!(
        "<robot name=\"sliders\">{}{}{}{}{}{}{}</robot>",
        link("l0"),
        link("l1"),
        link("l2"),
        link("l3"),
        joint("turn", "revolute", "l0", "l1", "0 0 1"),
        joint("slide1", "prismatic", "l1", "l2", "1 0 0"),
        joint("slide2", "prismatic", "l2", "l3", "1 0 0"),
    );
    let m = model_from_urdf_str(&xml, "sliders.urdf", &UrdfOptions::default()).unwrap();
    let mut d = Data::new(&m);
    let tip = m.frames.iter().position(|f| f.name == "l3").unwrap();
    let mut q = vec![0.3, 1e308, 1e308];
    let e = frame_jacobian(&m, &mut d, &q, tip, ReferenceFrame::Local).unwrap_err();
    assert!(matches!(&e, Error::Overflow { result, .. } if result == "J"), "{e}");
    let e = body_jacobian(&m, &mut d, &q, m.n_bodies() - 1).unwrap_err();
    assert!(matches!(&e, Error::Overflow { result, .. } if result == "J"), "{e}");
    q[1] = 1.0;
    assert!(frame_jacobian(&m, &mut d, &q, tip, ReferenceFrame::Local).unwrap().iter().all(|x| x.is_finite()));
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
