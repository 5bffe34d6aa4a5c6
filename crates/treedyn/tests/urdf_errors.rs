//! URDF reading beyond single messages: merging of fixed joints, warnings that come with a
//! loaded model, unreadable files. Each error and warning message has its own small file in
//! `tests/malformed/` (checked by `malformed.rs`): every URDF error names the file, the line and
//! the element.
use treedyn::urdf::{model_from_urdf_file, model_from_urdf_str, UrdfOptions};

const INERTIA: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>"#;

fn two_links(joint: &str) -> String {
    format!(
        "<robot name=\"r\">\n<link name=\"a\">{INERTIA}</link>\n<link name=\"b\">{INERTIA}</link>\n{joint}\n</robot>"
    )
}

#[test]
fn missing_file() {
    let e = model_from_urdf_file("/nonexistent/robot.urdf", &UrdfOptions::default()).unwrap_err();
    assert!(e.to_string().contains("cannot read '/nonexistent/robot.urdf'"));
}

#[test]
fn mimic_joints_warn_and_load() {
    let xml = two_links(
        r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/>
<limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="other" multiplier="2" offset="0.1"/></joint>"#,
    );
    let m = model_from_urdf_str(&xml, "bad.urdf", &UrdfOptions::default()).unwrap();
    assert_eq!(m.nv, 1);
    assert_eq!(m.warnings.len(), 1);
    assert!(m.warnings[0].contains("joint 'j' mimics joint 'other' (multiplier 2, offset 0.1)"));
}

#[test]
fn fixed_joints_merge_and_links_stay_frames() {
    // a link reached by a fixed joint adds its inertia to the parent body (parallel axis)
    let xml = r#"<robot name="r"><link name="a"/>
      <link name="b"><inertial><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="c"><inertial><origin xyz="0.5 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="d"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="2"/><dynamics damping="0.5" friction="0.1"/></joint>
      <joint name="f" type="fixed"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/></joint>
      <joint name="f2" type="fixed"><parent link="c"/><child link="d"/><origin xyz="0 1 0"/></joint></robot>"#;
    let m = model_from_urdf_str(xml, "<string>", &UrdfOptions::default()).unwrap();
    assert_eq!(m.n_bodies(), 2);
    assert_eq!(m.body_names, vec!["a", "b"]);
    let i = m.inertias[1];
    assert_eq!(i.mass, 3.0);
    assert!((i.com().0[0] - 0.5).abs() < 1e-15);
    // izz about b's origin: 0.1 + 0.01 + 1 * 1.5²
    assert!((i.i_o.0[2][2] - (0.1 + 0.01 + 2.25)).abs() < 1e-12);
    let d = &m.frames[m.frame_id("d").unwrap()];
    assert_eq!(d.body, 1);
    assert_eq!(d.placement.trans.0, [1.0, 1.0, 0.0]);
    assert_eq!((m.lower_position_limit[0], m.upper_position_limit[0]), (-1.0, 1.0));
    assert_eq!((m.effort_limit[0], m.velocity_limit[0], m.damping[0], m.friction[0]), (5.0, 2.0, 0.5, 0.1));
}

#[test]
fn impossible_inertia_on_a_welded_link_warns_when_the_body_is_valid() {
    // real files (anymal, tiago) weld dummy links with impossible tensors to real bodies
    let xml = r#"<robot name="r">
      <link name="base"><inertial><mass value="1e-6"/><inertia ixx="1e-6" ixy="1e-6" ixz="1e-6" iyy="1e-6" iyz="1e-6" izz="1e-6"/></inertial></link>
      <link name="trunk"><inertial><mass value="10"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="weld" type="fixed"><parent link="base"/><child link="trunk"/></joint></robot>"#;
    let opts = UrdfOptions { floating_base: true, ..Default::default() };
    let m = model_from_urdf_str(xml, "dummy.urdf", &opts).unwrap();
    assert_eq!(m.warnings.len(), 1);
    assert!(m.warnings[0].contains("dummy.urdf:2: link 'base': inertia tensor"), "{}", m.warnings[0]);
    assert!(m.warnings[0].contains("accepted because body 'base'"));
    // the same tensor on a body of its own is an error
    let alone = r#"<robot name="r"><link name="w"/>
      <link name="base"><inertial><mass value="1e-6"/><inertia ixx="1e-6" ixy="1e-6" ixz="1e-6" iyy="1e-6" iyz="1e-6" izz="1e-6"/></inertial></link>
      <joint name="j" type="continuous"><parent link="w"/><child link="base"/></joint></robot>"#;
    let e = model_from_urdf_str(alone, "dummy.urdf", &UrdfOptions::default()).unwrap_err().to_string();
    assert!(e.contains("dummy.urdf:2: link 'base': inertia tensor"), "{e}");
}

#[test]
fn a_urdf_joint_named_root_joint_clashes_with_the_free_flyer() {
    // the free-flyer added by floating_base is `root_joint`: a URDF joint of that name would make
    // two joints answer to it
    let xml = two_links(r#"<joint name="root_joint" type="fixed"><parent link="a"/><child link="b"/></joint>"#);
    let fb = UrdfOptions { floating_base: true, ..Default::default() };
    let e = model_from_urdf_str(&xml, "clash.urdf", &fb).unwrap_err().to_string();
    assert!(e.contains("clash.urdf:4") && e.contains("joint 'root_joint'") && e.contains("free-flyer"), "{e}");
    // without floating_base the name is free
    let m = model_from_urdf_str(&xml, "clash.urdf", &UrdfOptions::default()).unwrap();
    assert!(m.frames.iter().any(|f| f.name == "b"));
}
