//! A singular or indefinite joint-space inertia is `Error::Singular` naming the joint, from every
//! forward-dynamics path (ABA, the LTDL factorisation, M⁻¹, the four-state lanes, simulation),
//! never a NaN or inf result; and bodies that only look light (a massless link carrying a heavy
//! one, a massless leaf with rotor inertia) are not rejected.
use treedyn::simd::lanes::{aba_lanes, AbaLaneData, LANES};
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::*;

const BOX: &str = r#"<inertial><origin xyz="0 0 -0.5"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;

fn load(body: &str, floating_base: bool) -> Model {
    let xml = format!("<robot name=\"r\"><link name=\"base\"/>{body}</robot>");
    model_from_urdf_str(&xml, "singular.urdf", &UrdfOptions { floating_base, ..Default::default() }).unwrap()
}

/// Asserts `Error::Singular` at `joint` from every forward-dynamics path.
fn assert_singular_everywhere(m: &Model, joint: &str) {
    let mut d = Data::new(m);
    let mut q = vec![0.0; m.nq];
    neutral(m, &mut q).unwrap();
    let (v, tau) = (vec![0.1; m.nv], vec![0.5; m.nv]);
    let named = |r: Result<Vec<f64>>, what: &str| match r {
        Err(Error::Singular { joint: j, pivot }) => {
            assert_eq!(j, joint, "{what}");
            assert!(pivot.is_nan() || pivot <= 1e-9, "{what}: pivot {pivot}");
        }
        other => panic!("{what}: expected Error::Singular at '{joint}', got {other:?}"),
    };
    named(aba(m, &mut d, &q, &v, &tau, None).map(|x| x.to_vec()), "aba");
    let f = vec![Force::ZERO; m.n_bodies()];
    named(aba(m, &mut d, &q, &v, &tau, Some(&f)).map(|x| x.to_vec()), "aba f_ext");
    named(forward_dynamics_crba(m, &mut d, &q, &v, &tau, None).map(|x| x.to_vec()), "forward_dynamics_crba");
    named(inverse_mass_matrix(m, &mut d, &q).map(|x| x.to_vec()), "inverse_mass_matrix");
    if treedyn::simd::lanes::supports_aba(m) {
        let mut ws = AbaLaneData::new(m);
        let mut out = vec![vec![0.0; m.nv]; LANES];
        let [o0, o1, o2, o3] = &mut out[..] else { unreachable!() };
        let r = aba_lanes(m, &mut ws, [&q; LANES], [&v; LANES], [&tau; LANES], [o0, o1, o2, o3]);
        match r {
            Err((0, e)) => named(Err(e), "aba_lanes"),
            other => panic!("aba_lanes: expected Error::Singular in lane 0, got {other:?}"),
        }
    }
    for integrator in [Integrator::Euler, Integrator::Rk4, Integrator::Dopri5 { rtol: 1e-6, atol: 1e-8 }] {
        let opts = SimOptions { t1: 0.01, integrator, ..Default::default() };
        let r = simulate(m, &q, &v, &opts, &mut ZeroTorque, &mut |_| true);
        match r {
            Err(fail) => named(Err(fail.error), "simulate"),
            Ok(_) => panic!("simulate {integrator:?} ran with a singular M"),
        }
    }
}

#[test]
fn a_massless_leaf_on_a_moving_joint_is_singular() {
    // axis-aligned (the fast 1-DoF path) and a general axis
    for axis in ["0 1 0", "0.3 0.4 0.5"] {
        let m = load(
            &format!(
                r#"<link name="arm">{BOX}</link><link name="tip"/>
                <joint name="shoulder" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/></joint>
                <joint name="wrist" type="revolute"><parent link="arm"/><child link="tip"/><axis xyz="{axis}"/>
                  <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#
            ),
            false,
        );
        assert_singular_everywhere(&m, "wrist");
    }
    // a massless slider
    let m = load(
        r#"<link name="slider"/><joint name="slide" type="prismatic"><parent link="base"/><child link="slider"/>
           <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
        false,
    );
    assert_singular_everywhere(&m, "slide");
}

#[test]
fn a_point_mass_on_its_own_axis_is_singular() {
    // mass, but no inertia about the joint axis: D = 0
    let m = load(
        r#"<link name="bead"><inertial><mass value="2"/></inertial></link>
           <joint name="spin" type="continuous"><parent link="base"/><child link="bead"/><axis xyz="0 0 1"/></joint>"#,
        false,
    );
    assert_singular_everywhere(&m, "spin");
}

#[test]
fn multi_dof_joints_detect_singular_blocks() {
    // a massless free-flyer (the 6×6 block of the root joint) and a massless planar joint
    let m = load(r#"<link name="ghost"/><joint name="weld" type="fixed"><parent link="base"/><child link="ghost"/></joint>"#, true);
    assert_singular_everywhere(&m, "root_joint");
    let m = load(
        r#"<link name="puck"><inertial><mass value="1"/></inertial></link>
           <joint name="table" type="planar"><parent link="base"/><child link="puck"/><axis xyz="0 0 1"/></joint>"#,
        false,
    );
    // a point mass: the rotation about the normal has no inertia
    assert_singular_everywhere(&m, "table");
}

#[test]
fn light_links_that_do_not_make_m_singular_are_accepted() {
    let mut d;
    // a massless link carrying a heavy one: M is regular
    let m = load(
        &format!(
            r#"<link name="gimbal"/><link name="arm">{BOX}</link>
            <joint name="yaw" type="continuous"><parent link="base"/><child link="gimbal"/><axis xyz="0 0 1"/></joint>
            <joint name="pitch" type="continuous"><parent link="gimbal"/><child link="arm"/><axis xyz="0 1 0"/></joint>"#
        ),
        false,
    );
    d = Data::new(&m);
    let a = aba(&m, &mut d, &[0.3, 0.2], &[0.1, 0.0], &[0.0, 0.0], None).unwrap().to_vec();
    let a2 = forward_dynamics_crba(&m, &mut d, &[0.3, 0.2], &[0.1, 0.0], &[0.0, 0.0], None).unwrap().to_vec();
    assert!(a.iter().chain(&a2).all(|x| x.is_finite()));
    assert!((a[1] - a2[1]).abs() < 1e-9 && (a[0] - a2[0]).abs() < 1e-9);
    // a massless leaf with rotor inertia (armature): regular again
    let mut m = load(
        &format!(
            r#"<link name="arm">{BOX}</link><link name="tip"/>
            <joint name="shoulder" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/></joint>
            <joint name="wrist" type="continuous"><parent link="arm"/><child link="tip"/><axis xyz="0 1 0"/></joint>"#
        ),
        false,
    );
    m.set_armature(&[0.0, 0.01]).unwrap();
    d = Data::new(&m);
    let a = aba(&m, &mut d, &[0.3, 0.2], &[0.1, 0.0], &[0.0, 1.0], None).unwrap().to_vec();
    assert!((a[1] - 100.0).abs() < 1e-9, "{a:?}"); // τ / armature, the tip has no inertia
    assert!(inverse_mass_matrix(&m, &mut d, &[0.3, 0.2]).unwrap().iter().all(|x| x.is_finite()));
}

#[test]
fn a_subnormal_pivot_is_singular_not_nan() {
    // found by the urdf_tree fuzzer: izz = 1.26e-321 passed the relative pivot test, 1/D = inf and
    // ABA returned NaN
    let m = load(
        r#"<link name="speck"><inertial><inertia ixx="0" iyy="0" izz="1.26e-321" ixy="0" ixz="0" iyz="0"/></inertial></link>
           <joint name="j1" type="revolute"><parent link="base"/><child link="speck"/><axis xyz="0 0 1"/>
             <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
        false,
    );
    assert_singular_everywhere(&m, "j1");
    // the same through a free-flyer's 6×6 block
    let m = load(
        r#"<link name="speck"><inertial><mass value="1e-320"/><inertia ixx="1e-320" iyy="1e-320" izz="1e-320" ixy="0" ixz="0" iyz="0"/></inertial></link>
           <joint name="w" type="fixed"><parent link="base"/><child link="speck"/></joint>"#,
        true,
    );
    assert_singular_everywhere(&m, "root_joint");
}
