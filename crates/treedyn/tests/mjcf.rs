//! The MJCF reader against closed forms: pose conventions, default classes and childclass,
//! include, frame and replicate, ref, multi-joint bodies, geom inertias, armature, and the
//! springs the joint dynamics apply. (Whole models against MuJoCo: tests/test_mjcf.py.)

use treedyn::io::mjcf::{model_from_mjcf_file, model_from_mjcf_in_dir, model_from_mjcf_str, MjcfOptions};
use treedyn::*;

fn load(xml: &str) -> Model {
    model_from_mjcf_str(xml, "<string>", &MjcfOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn placement(m: &Model, q: &[f64], frame: &str) -> Transform {
    let mut d = Data::new(m);
    frame_placement(m, &mut d, q, m.frame_id(frame).unwrap()).unwrap()
}

fn close(a: &Transform, b: &Transform, tol: f64) -> bool {
    (a.trans - b.trans).norm() < tol && a.rot.0.iter().flatten().zip(b.rot.0.iter().flatten()).all(|(x, y)| (x - y).abs() < tol)
}

#[test]
fn every_orientation_convention_gives_the_same_frame() {
    // a rotation of 90° about z, written five ways (degrees), and euler in radians
    let xml = r#"<mujoco><worldbody>
        <body name="quat" quat="0.7071067811865476 0 0 0.7071067811865476"/>
        <body name="axisangle" axisangle="0 0 2 90"/>
        <body name="euler" euler="0 0 90"/>
        <body name="xyaxes" xyaxes="0 1 0 -1 0.3 0"/>
        <body name="zaxis" zaxis="0 0 1" pos="1 2 3"/>
      </worldbody></mujoco>"#;
    let m = load(xml);
    let want = Transform::new(Mat3([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), Vec3::ZERO);
    for f in ["quat", "axisangle", "euler", "xyaxes"] {
        assert!(close(&placement(&m, &[], f), &want, 1e-15), "{f}: {:?}", placement(&m, &[], f));
    }
    assert!(close(&placement(&m, &[], "zaxis"), &Transform::from_translation(Vec3::new(1.0, 2.0, 3.0)), 1e-15));
    let rad = load(r#"<mujoco><compiler angle="radian" eulerseq="ZYX"/><worldbody><body name="b" euler="0.3 0.2 0.1"/></worldbody></mujoco>"#);
    // extrinsic Z-Y-X: R = Rx(0.1) Ry(0.2) Rz(0.3)
    let (rx, ry, rz) = (
        Mat3::from_axis_angle(&Vec3::new(1.0, 0.0, 0.0), 0.1),
        Mat3::from_axis_angle(&Vec3::new(0.0, 1.0, 0.0), 0.2),
        Mat3::from_axis_angle(&Vec3::new(0.0, 0.0, 1.0), 0.3),
    );
    assert!(close(&placement(&rad, &[], "b"), &Transform::new(rx.mul_mat(&ry).mul_mat(&rz), Vec3::ZERO), 1e-15));
}

#[test]
fn classes_childclass_and_own_attributes_resolve_in_order() {
    let xml = r#"<mujoco>
      <default>
        <joint damping="1" armature="0.5"/>
        <geom type="box" size="0.1 0.1 0.1" density="100"/>
        <default class="a">
          <joint damping="2"/>
          <default class="b"><joint armature="3"/><geom mass="7"/></default>
        </default>
      </default>
      <worldbody>
        <body name="p" childclass="a">
          <joint name="j_a"/>
          <geom/>
          <body name="c">
            <joint name="j_b" class="b"/>
            <joint name="j_own" class="b" damping="4" type="slide"/>
            <geom class="b"/>
          </body>
        </body>
        <body name="main"><joint name="j_main"/><geom/></body>
      </worldbody></mujoco>"#;
    let m = load(xml);
    let at = |j: &str| m.joints[m.joint_id(j).unwrap()].idx_v;
    // j_a: class a (childclass): damping 2, armature inherited from main
    assert_eq!((m.damping[at("j_a")], m.armature[at("j_a")]), (2.0, 0.5));
    // j_b: class b: damping from a, armature its own
    assert_eq!((m.damping[at("j_b")], m.armature[at("j_b")]), (2.0, 3.0));
    assert_eq!((m.damping[at("j_own")], m.armature[at("j_own")]), (4.0, 3.0));
    assert_eq!(m.joints[m.joint_id("j_own").unwrap()].kind, "slide");
    assert_eq!((m.damping[at("j_main")], m.armature[at("j_main")]), (1.0, 0.5));
    // geoms: the box of main (density 100 × 0.008 m³ = 0.8 kg) and class b's mass 7
    let mass = |b: &str| m.inertias[m.body_id(b).unwrap()].mass;
    assert!((mass("p") - 0.8).abs() < 1e-15 && (mass("main") - 0.8).abs() < 1e-15);
    assert!((mass("c") - 7.0).abs() < 1e-15);
    // a box's moments m (b² + c²)/3 about its centre
    let i = m.inertias[m.body_id("c").unwrap()].inertia_about_com();
    assert!((i.0[0][0] - 7.0 * 0.02 / 3.0).abs() < 1e-15);
}

#[test]
fn include_frame_and_replicate_build_the_tree() {
    let dir = std::env::temp_dir().join(format!("treedyn_mjcf_include_{}", std::process::id()));
    std::fs::create_dir_all(dir.join("parts")).unwrap();
    std::fs::write(dir.join("parts/arm.xml"), r#"<mujoco><body name="arm" pos="0 0 1"><joint name="j"/><geom size="0.1"/></body></mujoco>"#).unwrap();
    std::fs::write(
        dir.join("main.xml"),
        r#"<mujoco><worldbody>
            <frame pos="1 0 0" euler="0 0 90"><include file="parts/arm.xml"/></frame>
            <replicate count="3" offset="0 1 0" sep="_">
              <body name="leg"><joint name="k" axis="1 0 0"/><geom size="0.1"/><site name="s"/></body>
            </replicate>
          </worldbody></mujoco>"#,
    )
    .unwrap();
    let m = model_from_mjcf_file(dir.join("main.xml").to_str().unwrap(), &MjcfOptions::default()).unwrap();
    assert_eq!(m.joint_names(), vec!["j", "k_0", "k_1", "k_2"]);
    let q = vec![0.0; 4];
    // the frame moves and turns the included body: (0, 0, 1) in the frame is (1, 0, 1)
    assert!((placement(&m, &q, "arm").trans - Vec3::new(1.0, 0.0, 1.0)).norm() < 1e-15);
    assert!((placement(&m, &q, "arm").rot.0[1][0] - 1.0).abs() < 1e-15);
    assert!((placement(&m, &q, "s_2").trans - Vec3::new(0.0, 2.0, 0.0)).norm() < 1e-15);
    // a file included twice is refused, with the line of the second include
    std::fs::write(dir.join("twice.xml"), "<mujoco><worldbody>\n<include file=\"parts/arm.xml\"/>\n<include file=\"parts/arm.xml\"/>\n</worldbody></mujoco>").unwrap();
    let e = model_from_mjcf_file(dir.join("twice.xml").to_str().unwrap(), &MjcfOptions::default()).unwrap_err().to_string();
    assert!(e.contains("twice.xml:3:") && e.contains("already included"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn model_from_mjcf_in_dir_lists_the_files_it_read_and_a_copy_elsewhere_is_the_same_model() {
    let dir = std::env::temp_dir().join(format!("treedyn_mjcf_files_{}", std::process::id()));
    let copy = std::env::temp_dir().join(format!("treedyn_mjcf_files_copy_{}", std::process::id()));
    // a tetrahedron (OBJ) in meshdir, named by an included asset file, and an unused include-free geom
    let obj = "v 0 0 0\nv 0.3 0 0\nv 0 0.2 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    let main = r#"<mujoco><compiler meshdir="meshes"/><include file="parts/assets.xml"/><worldbody>
        <body name="b"><joint name="j" axis="0 1 0"/><geom type="mesh" mesh="tet" density="500"/></body></worldbody></mujoco>"#;
    for d in [&dir, &copy] {
        std::fs::create_dir_all(d.join("parts")).unwrap();
        std::fs::create_dir_all(d.join("meshes")).unwrap();
        std::fs::write(d.join("parts/assets.xml"), r#"<mujoco><asset><mesh name="tet" file="tet.obj"/></asset></mujoco>"#).unwrap();
        std::fs::write(d.join("meshes/tet.obj"), obj).unwrap();
    }
    let opts = MjcfOptions::default();
    let (m, files) = model_from_mjcf_in_dir(main, "main.xml", &dir, &opts).unwrap();
    assert_eq!(files, vec![dir.join("parts/assets.xml"), dir.join("meshes").join("tet.obj")]);
    // the mesh's volume (0.3 · 0.2 · 0.1 / 6) times the density
    assert!((m.inertias[1].mass / (500.0 * 0.001) - 1.0).abs() < 1e-6, "{}", m.inertias[1].mass);
    let (m2, files2) = model_from_mjcf_in_dir(main, "main.xml", &copy, &opts).unwrap();
    assert_eq!(files2, vec![copy.join("parts/assets.xml"), copy.join("meshes").join("tet.obj")]);
    assert_eq!(format!("{:?}", m.inertias), format!("{:?}", m2.inertias));
    // the mesh changed: another model
    std::fs::write(copy.join("meshes/tet.obj"), obj.replace("0.3", "0.6")).unwrap();
    let (m3, _) = model_from_mjcf_in_dir(main, "main.xml", &copy, &opts).unwrap();
    assert!((m3.inertias[1].mass / m.inertias[1].mass - 2.0).abs() < 1e-6);
    // model_from_mjcf_file is model_from_mjcf_in_dir in the file's folder
    std::fs::write(dir.join("main.xml"), main).unwrap();
    let f = model_from_mjcf_file(dir.join("main.xml").to_str().unwrap(), &opts).unwrap();
    assert_eq!(format!("{:?}", f.inertias), format!("{:?}", m.inertias));
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&copy).unwrap();
}

#[test]
fn ref_is_folded_so_that_q_is_qpos() {
    // at q = ref the body is where the file draws it; q = 0 turns it back by ref
    let m = load(r#"<mujoco><worldbody><body name="b" pos="0 0 1"><joint name="h" axis="0 1 0" ref="30"/>
        <geom size="0.1" pos="1 0 0"/><site name="tip" pos="1 0 0"/></body>
        <body name="s" pos="0 0 2"><joint name="sl" type="slide" axis="1 0 0" ref="0.25"/><geom size="0.1"/></body></worldbody></mujoco>"#);
    let r = 30f64.to_radians();
    let at_ref = placement(&m, &[r, 0.25], "tip");
    assert!((at_ref.trans - Vec3::new(1.0, 0.0, 1.0)).norm() < 1e-15, "{:?}", at_ref.trans);
    let at_zero = placement(&m, &[0.0, 0.0], "tip");
    assert!((at_zero.trans - Vec3::new(r.cos(), 0.0, 1.0 + r.sin())).norm() < 1e-15, "{:?}", at_zero.trans);
    assert!((placement(&m, &[0.0, 0.0], "s").trans - Vec3::new(-0.25, 0.0, 2.0)).norm() < 1e-15);
    // the configuration as written (MuJoCo's qpos0) is q = ref
    assert_eq!(m.initial_configuration, vec![r, 0.25]);
    let free = load(r#"<mujoco><worldbody><body pos="1 2 3" quat="0 1 0 0"><freejoint/><geom size="0.1"/>
        <body><joint type="ball"/><geom size="0.1"/></body></body></worldbody></mujoco>"#);
    assert_eq!(free.initial_configuration, vec![1.0, 2.0, 3.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]);
    let mut q = vec![9.0; free.nq];
    neutral(&free, &mut q).unwrap();
    assert_eq!(&q[..4], &[0.0, 0.0, 0.0, 1.0]);
}

#[test]
fn a_body_with_several_joints_is_a_chain_of_bodies_about_each_anchor() {
    // hinge about z at (1, 0, 0), then a hinge about x at (0, 0, 1) of the moved frame
    let m = load(r#"<mujoco><worldbody><body name="b"><joint name="a" axis="0 0 1" pos="1 0 0"/>
        <joint name="c" axis="1 0 0" pos="0 0 1"/><geom size="0.1"/><site name="o"/></body></worldbody></mujoco>"#);
    assert_eq!(m.body_names, vec!["world", "b/a", "b"]);
    assert_eq!(m.inertias[1].mass, 0.0);
    let (t1, t2) = (0.4, -0.9);
    let rz = Transform::new(Mat3::from_axis_angle(&Vec3::new(0.0, 0.0, 1.0), t1), Vec3::ZERO);
    let rx = Transform::new(Mat3::from_axis_angle(&Vec3::new(1.0, 0.0, 0.0), t2), Vec3::ZERO);
    let tr = |x: f64, y: f64, z: f64| Transform::from_translation(Vec3::new(x, y, z));
    // MuJoCo: each joint rotates the body frame about its anchor: T(p) R T(−p)
    let want = tr(1.0, 0.0, 0.0).compose(&rz).compose(&tr(-1.0, 0.0, 0.0)).compose(&tr(0.0, 0.0, 1.0)).compose(&rx).compose(&tr(0.0, 0.0, -1.0));
    assert!(close(&placement(&m, &[t1, t2], "o"), &want, 1e-15));
}

#[test]
fn geom_inertias_and_armature_are_the_closed_forms() {
    // a capsule from fromto (radius r, half length h) on a hinge about its end, plus actuator armature
    let (r, h, rho) = (0.05f64, 0.2f64, 1000.0);
    let m = load(r#"<mujoco><worldbody><body name="b"><joint name="j" axis="1 0 0" armature="0.1"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.05"/></body></worldbody>
        <actuator><motor joint="j" gear="3" armature="0.02"/></actuator></mujoco>"#);
    let pi = std::f64::consts::PI;
    let mass = rho * (pi * r * r * 2.0 * h + 4.0 / 3.0 * pi * r * r * r);
    assert!((m.inertias[1].mass - mass).abs() < 1e-12);
    assert!((m.armature[0] - (0.1 + 0.02 * 9.0)).abs() < 1e-15);
    // M = I_xx about the centre + m h² + armature
    let shape_ix = {
        let ms = mass * 4.0 * r / (4.0 * r + 3.0 * 2.0 * h);
        let mc = mass - ms;
        mc * (3.0 * r * r + 4.0 * h * h) / 12.0 + 2.0 * ms * r * r / 5.0 + ms * (h * h + 3.0 * h * r / 4.0)
    };
    let mut d = Data::new(&m);
    let mm = crba(&m, &mut d, &[0.3]).unwrap()[0];
    assert!((mm - (shape_ix + mass * h * h + 0.28)).abs() < 1e-12, "{mm}");
}

/// The rotation vector of q's rotation relative to q_ref's (quaternions w first), in q_ref's frame.
fn rotation_from(q_ref: &[f64], q: &[f64]) -> Vec3 {
    let (a, b) = (Mat3::from_quaternion(q_ref[0], q_ref[1], q_ref[2], q_ref[3]), Mat3::from_quaternion(q[0], q[1], q[2], q[3]));
    treedyn::spatial::log3(&a.transpose().mul_mat(&b))
}

#[test]
fn ball_and_free_joint_springs_oscillate_about_their_reference() {
    // a sphere (isotropic inertia I = 2/5 m r², centred on the joint) turned by θ0 about a fixed
    // axis n from the spring's reference, at rest, no gravity: the spring's torque −k log(q_ref⁻¹ q)
    // stays along n, so θ(t) = θ0 cos(√(k/I) t) at any amplitude below π; a free body's
    // translational spring acts on the world position, so p(t) = p_ref + Δ cos(√(k/m) t) while it
    // turns (the body-frame force Rᵀ(p − p_ref) changes with the rotation).
    let (mass, r, k): (f64, f64, f64) = (2.0, 0.1, 0.05);
    let inertia = 0.4 * mass * r * r;
    let (w_rot, w_lin) = ((k / inertia).sqrt(), (k / mass).sqrt());
    let n = Vec3::new(0.48, -0.6, 0.64);
    let theta0 = 2.0;
    let turned = |q_ref: &[f64]| {
        let e = treedyn::joints::quaternion::quaternion_exp(&(n * theta0));
        treedyn::joints::quaternion::quaternion_mul(&[q_ref[0], q_ref[1], q_ref[2], q_ref[3]], &e)
    };
    let opts = SimOptions { t1: 2.0, dt: 1e-3, joint_dynamics: true, ..Default::default() };
    // the ball joint, in a body posed arbitrarily (the reference is the identity quaternion)
    let ball = load(&format!(r#"<mujoco><option gravity="0 0 0"/><worldbody><body pos="0 0 1" euler="20 30 40">
        <joint type="ball" stiffness="{k}"/><geom type="sphere" size="{r}" mass="{mass}"/></body></worldbody></mujoco>"#));
    assert_eq!(&ball.spring_reference, &[1.0, 0.0, 0.0, 0.0]);
    let q0 = turned(&[1.0, 0.0, 0.0, 0.0]);
    let traj = simulate(&ball, &q0, &[0.0; 3], &opts, &mut ZeroTorque, &mut |_| true).unwrap();
    let mut worst = 0.0f64;
    for (i, t) in traj.t.iter().enumerate() {
        let got = rotation_from(&[1.0, 0.0, 0.0, 0.0], &traj.q[4 * i..4 * i + 4]);
        worst = worst.max((got - n * (theta0 * (w_rot * t).cos())).norm());
    }
    assert!(worst < 1e-9, "ball: worst rotation error {worst:e}");
    // the free joint, relaxed at the body's written pose
    let free = load(&format!(r#"<mujoco><option gravity="0 0 0"/><worldbody><body pos="0.1 0.2 0.3" euler="20 30 40">
        <joint type="free" stiffness="{k}"/><geom type="sphere" size="{r}" mass="{mass}"/></body></worldbody></mujoco>"#));
    let q_ref = free.spring_reference.clone();
    assert_eq!(&q_ref[..3], &[0.1, 0.2, 0.3]);
    let delta = Vec3::new(0.2, -0.1, 0.3);
    let mut q0 = q_ref.clone();
    (0..3).for_each(|c| q0[c] += delta[c]);
    q0[3..].copy_from_slice(&turned(&q_ref[3..]));
    let traj = simulate(&free, &q0, &[0.0; 6], &opts, &mut ZeroTorque, &mut |_| true).unwrap();
    let (mut worst_rot, mut worst_pos) = (0.0f64, 0.0f64);
    for (i, t) in traj.t.iter().enumerate() {
        let q = &traj.q[7 * i..7 * i + 7];
        worst_rot = worst_rot.max((rotation_from(&q_ref[3..], &q[3..]) - n * (theta0 * (w_rot * t).cos())).norm());
        let p = Vec3::new(q[0] - q_ref[0], q[1] - q_ref[1], q[2] - q_ref[2]);
        worst_pos = worst_pos.max((p - delta * (w_lin * t).cos()).norm());
    }
    assert!(worst_rot < 1e-9 && worst_pos < 1e-9, "free: worst rotation error {worst_rot:e}, position {worst_pos:e}");
}

#[test]
fn joint_springs_oscillate_about_springref() {
    // a slide of stiffness k carrying mass m, no gravity: x(t) = x_ref + (x0 − x_ref) cos(√(k/m) t)
    let m = load(r#"<mujoco><option gravity="0 0 0"/><worldbody><body><joint type="slide" axis="1 0 0" stiffness="50" springref="0.1"/>
        <geom type="sphere" size="0.1" mass="2"/></body></worldbody></mujoco>"#);
    assert_eq!((m.stiffness[0], m.spring_reference[0]), (50.0, 0.1));
    let opts = SimOptions { t1: 1.0, dt: 1e-3, joint_dynamics: true, ..Default::default() };
    let traj = simulate(&m, &[0.3], &[0.0], &opts, &mut ZeroTorque, &mut |_| true).unwrap();
    let w = (50.0f64 / 2.0).sqrt();
    for (t, q) in traj.t.iter().zip(&traj.q) {
        assert!((q - (0.1 + 0.2 * (w * t).cos())).abs() < 1e-9, "t {t}: {q}");
    }
    // the linearised step sees the spring: ∂v⁺/∂q = −h k/m for explicit Euler
    let mut d = Data::new(&m);
    let so = StepOptions { joint_dynamics: true, f_ext: None };
    let (a, _) = linearize_step(&m, &mut d, &[0.3], &[0.0], &[0.0], 1e-3, Integrator::Euler, &so).unwrap();
    assert!((a[2] - (-1e-3 * 50.0 / 2.0)).abs() < 1e-15, "{a:?}");
    // without joint dynamics the spring is off
    let off = SimOptions { joint_dynamics: false, ..opts };
    let traj = simulate(&m, &[0.3], &[0.0], &off, &mut ZeroTorque, &mut |_| true).unwrap();
    assert!(traj.q.iter().all(|q| (q - 0.3).abs() < 1e-15));
}
