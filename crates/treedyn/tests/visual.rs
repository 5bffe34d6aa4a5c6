//! `Model::visual` from the MJCF reader against closed forms on a small model: which geoms are
//! kept (groups 0 to 2, planes left out), their names (MuJoCo's geom ids for unnamed ones,
//! `<replicate>` suffixes), frames and carrying bodies, placements (`<frame>`, `fromto`, a
//! multi-joint body, replicate offsets, an `<include>`d body), sizes, colours (rgba, material,
//! default classes) and mesh files; and what is listed as skipped. (Against MuJoCo's own geom
//! placements, sizes and colours: tests/test_replay.py.)

use treedyn::io::mjcf::{model_from_mjcf_file, model_from_mjcf_str, MjcfOptions};
use treedyn::model::VisualShape;
use treedyn::*;

const GREY: [f64; 4] = [0.5, 0.5, 0.5, 1.0];
const RED: [f64; 4] = [1.0, 0.0, 0.0, 1.0];

fn world(m: &Model, q: &[f64], frame: &str, local: &Transform) -> Transform {
    let mut d = Data::new(m);
    frame_placement(m, &mut d, q, m.frame_id(frame).unwrap()).unwrap().compose(local)
}

fn near(a: Vec3, b: Vec3) -> bool {
    (a - b).norm() < 1e-12
}

fn rz(t: f64, v: Vec3) -> Vec3 {
    Vec3::new(t.cos() * v.0[0] - t.sin() * v.0[1], t.sin() * v.0[0] + t.cos() * v.0[1], v.0[2])
}

#[test]
fn mjcf_visual_geoms_with_include_replicate_frames_and_materials() {
    let dir = std::env::temp_dir().join(format!("treedyn_mjcf_visual_{}", std::process::id()));
    std::fs::create_dir_all(dir.join("inc")).unwrap();
    std::fs::write(
        dir.join("inc/parts.xml"),
        r#"<mujoco>
             <asset><material name="red" rgba="1 0 0 1"/></asset>
             <worldbody><body name="inc_body" pos="0 0 1"><joint name="ji"/><geom name="g_inc" type="box" size="0.1 0.2 0.3" class="red"/></body></worldbody>
           </mujoco>"#,
    )
    .unwrap();
    // part.stl does not exist: a drawn mesh's file is named, not read
    std::fs::write(
        dir.join("main.xml"),
        r#"<mujoco>
             <compiler angle="radian" meshdir="meshes"/>
             <default><mesh scale="2 2 2"/><default class="red"><geom material="red"/></default></default>
             <asset><mesh name="m" file="part.stl" refpos="0.1 0 0"/></asset>
             <include file="inc/parts.xml"/>
             <worldbody>
               <geom name="floor" type="plane" size="1 1 0.1"/>
               <geom type="sphere" size="0.05" pos="0 0 2" rgba="0 1 0 1"/>
               <body name="a" pos="1 0 0">
                 <joint name="ja" type="hinge" axis="0 0 1"/>
                 <joint name="jb" type="slide" axis="1 0 0"/>
                 <frame pos="0 1 0" quat="1 0 0 1">
                   <geom name="cap" type="capsule" fromto="0 0 0 0.2 0 0" size="0.03"/>
                 </frame>
                 <geom name="hidden" size="0.1" group="3"/>
                 <geom type="ellipsoid" size="0.1 0.2 0.3" material="red"/>
                 <geom name="mesh" type="mesh" mesh="m" mass="0" contype="0" conaffinity="0" pos="0 0 0.5"/>
               </body>
               <replicate count="2" offset="0 0.5 0">
                 <body name="r" pos="-1 0 0"><joint axis="0 1 0"/><geom name="rg" type="cylinder" size="0.04 0.1" material="red" rgba="0 0 1 1"/></body>
               </replicate>
             </worldbody>
           </mujoco>"#,
    )
    .unwrap();
    let m = model_from_mjcf_file(dir.join("main.xml").to_str().unwrap(), &MjcfOptions::default()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(m.visual_skipped.is_empty(), "{:?}", m.visual_skipped);
    // MuJoCo's geom ids: floor 0, the world's sphere 1, g_inc 2, cap 3, hidden 4, the ellipsoid 5,
    // mesh 6, rg0 7, rg1 8; the plane and the group-3 geom are not drawn
    let names: Vec<&str> = m.visual.iter().map(|v| v.name.as_str()).collect();
    assert_eq!(names, ["geom1", "g_inc", "cap", "geom5", "mesh", "rg0", "rg1"]);
    let frames: Vec<&str> = m.visual.iter().map(|v| v.frame.as_str()).collect();
    assert_eq!(frames, ["world", "inc_body", "a", "a", "a", "r0", "r1"]);
    for v in &m.visual {
        assert_eq!(v.body, m.frames[m.frame_id(&v.frame).unwrap()].body, "{}", v.name);
    }
    // "a" has two joints: it is the second of two treedyn bodies
    assert_eq!(m.visual[2].body, m.body_id("a").unwrap());
    assert_eq!(m.body_names[m.visual[2].body - 1], "a/ja");

    let colours: Vec<[f64; 4]> = m.visual.iter().map(|v| v.rgba).collect();
    assert_eq!(colours, [[0.0, 1.0, 0.0, 1.0], RED, GREY, RED, GREY, [0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 1.0, 1.0]]);
    assert_eq!(m.visual[0].shape, VisualShape::Sphere { radius: 0.05 });
    assert_eq!(m.visual[1].shape, VisualShape::Box { half: [0.1, 0.2, 0.3] });
    match m.visual[2].shape {
        VisualShape::Capsule { radius, half_length } => assert!(radius == 0.03 && (half_length - 0.1).abs() < 1e-15),
        ref s => panic!("{s:?}"),
    }
    assert_eq!(m.visual[3].shape, VisualShape::Ellipsoid { radii: [0.1, 0.2, 0.3] });
    assert_eq!(
        m.visual[4].shape,
        VisualShape::Mesh { file: dir.join("meshes").join("part.stl"), scale: [2.0; 3], refpos: [0.1, 0.0, 0.0], refquat: [1.0, 0.0, 0.0, 0.0] }
    );
    assert_eq!(m.visual[5].shape, VisualShape::Cylinder { radius: 0.04, half_length: 0.1 });

    // world placements at a configuration, by hand: q = [ji, ja, jb, r0, r1]
    let (ji, ja, jb, r0) = (0.3, -0.7, 0.25, 0.4);
    let q = [ji, ja, jb, r0, -0.2];
    let w: Vec<Transform> = m.visual.iter().map(|v| world(&m, &q, &v.frame, &v.placement)).collect();
    assert!(near(w[0].trans, Vec3::new(0.0, 0.0, 2.0)));
    // g_inc: on the included body at (0, 0, 1), turned about its z axis by ji
    assert!(near(w[1].trans, Vec3::new(0.0, 0.0, 1.0)) && near(w[1].rot.col(0), rz(ji, Vec3::new(1.0, 0.0, 0.0))));
    // cap: body a at (1, 0, 0), turned by ja about z then slid by jb along its x; the frame at
    // (0, 1, 0) turned 90° about z, the capsule centred 0.1 along the frame's x, its axis the frame's x
    assert!(near(w[2].trans, Vec3::new(1.0, 0.0, 0.0) + rz(ja, Vec3::new(jb, 1.1, 0.0))), "{:?}", w[2].trans);
    // (the axis's sign is free: a capsule is symmetric)
    assert!((w[2].rot.col(2).dot(&rz(ja, Vec3::new(0.0, 1.0, 0.0))).abs() - 1.0).abs() < 1e-12);
    assert!(near(w[4].trans, Vec3::new(1.0, 0.0, 0.0) + rz(ja, Vec3::new(jb, 0.0, 0.5))));
    // the replicated cylinders: at (-1, 0, 0) and (-1, 0.5, 0), r0 turned about y
    assert!(near(w[5].trans, Vec3::new(-1.0, 0.0, 0.0)) && near(w[6].trans, Vec3::new(-1.0, 0.5, 0.0)));
    assert!(near(w[5].rot.col(2), Vec3::new(r0.sin(), 0.0, r0.cos())));
}

#[test]
fn geoms_that_are_not_drawn_are_listed_and_urdf_has_no_visual_geoms() {
    let xml = r#"<mujoco>
      <asset><mesh name="inline" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/></asset>
      <worldbody><body name="b"><joint/>
        <geom size="0.1"/>
        <geom type="box" mesh="inline" mass="0" contype="0" conaffinity="0"/>
        <geom type="mesh" mesh="inline" mass="0" contype="0" conaffinity="0"/>
        <geom size="0.1" material="nowhere"/>
      </body></worldbody></mujoco>"#;
    let m = model_from_mjcf_str(xml, "<string>", &MjcfOptions::default()).unwrap();
    assert_eq!(m.visual.len(), 2, "{:?}", m.visual);
    assert_eq!(m.visual[1].rgba, GREY);
    let s = &m.visual_skipped;
    assert_eq!(s.len(), 3, "{s:?}");
    assert!(s[0].starts_with("<string>:5:") && s[0].contains("fitted to mesh 'inline'"), "{}", s[0]);
    assert!(s[1].starts_with("<string>:6:") && s[1].contains("has no file"), "{}", s[1]);
    assert!(s[2].starts_with("<string>:7:") && s[2].contains("material 'nowhere'"), "{}", s[2]);
    let urdf = r#"<robot name="r"><link name="a"><visual><geometry><box size="1 1 1"/></geometry></visual>
      <inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link></robot>"#;
    let u = treedyn::io::urdf::model_from_urdf_str(urdf, "<string>", &Default::default()).unwrap();
    assert!(u.visual.is_empty() && u.visual_skipped.is_empty());
}
