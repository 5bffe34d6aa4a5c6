//! Collision meshes as contact candidates (the vertices of their convex hulls): a box given as an
//! STL mesh, in a URDF (`package://` and relative file names, `scale`) and in an MJCF (a mesh
//! asset with `scale`, `refpos`, `refquat`, the geom moved to the mesh's centre of mass as MuJoCo
//! moves it), has the primitive box's candidates and drops and rests exactly as the primitive box
//! does (same forces, same trajectory), and so does a COLLADA box in centimetres in a URDF; what
//! cannot be read is skipped and named.
use std::path::{Path, PathBuf};
use treedyn::io::mjcf::{model_from_mjcf_file, MjcfOptions};
use treedyn::urdf::{model_from_urdf_file, model_from_urdf_str, UrdfOptions};
use treedyn::*;

/// The corners of the cube [-1, 1]³, index k = x + 2y + 4z (bit set: +1).
fn cube() -> Vec<[f32; 3]> {
    (0..8).map(|k| [if k & 1 != 0 { 1.0 } else { -1.0 }, if k & 2 != 0 { 1.0 } else { -1.0 }, if k & 4 != 0 { 1.0 } else { -1.0 }]).collect()
}

/// The 12 outward triangles of the cube, listed in a scrambled order (so that the file's vertex
/// order is not the corners' order).
fn cube_triangles() -> Vec<[usize; 3]> {
    let quads = [[4, 5, 7, 6], [0, 2, 3, 1], [2, 6, 7, 3], [0, 1, 5, 4], [1, 3, 7, 5], [0, 4, 6, 2]];
    let mut t: Vec<[usize; 3]> = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
    t.swap(0, 7);
    t.swap(3, 10);
    t
}

/// A binary STL of the triangles over `points`.
fn write_stl(path: &Path, points: &[[f32; 3]], triangles: &[[usize; 3]]) {
    let mut b = vec![0u8; 80];
    b.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        b.extend([0u8; 12]);
        for &i in t {
            for x in points[i] {
                b.extend(x.to_le_bytes());
            }
        }
        b.extend([0u8; 2]);
    }
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, b).unwrap();
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("treedyn_collision_mesh_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const INERTIAL: &str = r#"<inertial><origin xyz="0.01 -0.02 0.03"/><mass value="2"/><inertia ixx="0.02" iyy="0.03" izz="0.04" ixy="0.001" ixz="0" iyz="0"/></inertial>"#;

fn urdf(collision: &str) -> String {
    format!(
        r#"<robot name="box"><link name="box">{INERTIAL}
  <collision><origin xyz="0.05 0 -0.02" rpy="0.1 -0.2 0.3"/><geometry>{collision}</geometry></collision></link></robot>"#
    )
}

fn sim(model: &Model) -> Trajectory {
    // dropped tilted and spinning from 0.5 m onto μ = 0.8; it lands on an edge, tips and rests
    let q0 = [0.0, 0.0, 0.5, 0.9, 0.3, -0.2, 0.1];
    let n = (q0[3..].iter().map(|x| x * x).sum::<f64>()).sqrt();
    let q0 = [q0[0], q0[1], q0[2], q0[3] / n, q0[4] / n, q0[5] / n, q0[6] / n];
    let v0 = [0.5, -1.0, 2.0, 0.3, 0.0, -0.5];
    let ground = Some(Ground { height: 0.0, friction: 0.8, restitution: 0.0 });
    let opts = SimOptions { t1: 1.5, dt: 1e-3, integrator: Integrator::SemiImplicitEuler, ground, ..Default::default() };
    simulate(model, &q0, &v0, &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// The same candidates (to `tol`), forces and trajectory (each to `traj_tol` of its largest
/// entry) as the primitive box, which has come to rest on the ground carrying its weight.
fn assert_same_as_box(mesh: &Model, primitive: &Model, tol: f64, traj_tol: f64) {
    let (a, b) = (mesh.contact_candidates(), primitive.contact_candidates());
    assert_eq!(a.len(), 8);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!((x.body, x.radius), (y.body, y.radius));
        assert!(max_diff(&x.point.0, &y.point.0) <= tol, "{:?} vs {:?}", x.point, y.point);
    }
    let (ta, tb) = (sim(mesh), sim(primitive));
    assert_eq!(ta.len(), tb.len());
    for (name, x, y) in [
        ("q", &ta.q, &tb.q),
        ("v", &ta.v, &tb.v),
        ("contact_forces", &ta.contact_forces, &tb.contact_forces),
        ("contact_normal_force_total", &ta.contact_normal_force_total, &tb.contact_normal_force_total),
    ] {
        let d = max_diff(x, y);
        let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(d <= traj_tol * scale, "{name} differs by {d:e} (its largest entry: {scale:e})");
    }
    // it rests: Σ f_n = m g over the last 10 %, no penetration
    let n = ta.len();
    for k in n - n / 10..n {
        let w = 2.0 * 9.81;
        assert!((ta.contact_normal_force_total[k] - w).abs() < 1e-6 * w, "sample {k}: {}", ta.contact_normal_force_total[k]);
        assert!(ta.max_penetration[k] < 1e-6, "{}", ta.max_penetration[k]);
    }
}

#[test]
fn an_stl_box_in_a_urdf_drops_and_rests_as_the_primitive_box() {
    // robot/pkg_box/meshes/box.stl, robot/pkg_box/urdf/box.urdf
    let root = scratch("urdf");
    write_stl(&root.join("pkg_box/meshes/box.stl"), &cube(), &cube_triangles());
    let primitive = model_from_urdf_str(&urdf(r#"<box size="0.4 0.3 0.2"/>"#), "box.urdf", &UrdfOptions { floating_base: true, ..Default::default() }).unwrap();
    for name in ["package://pkg_box/meshes/box.stl", "../meshes/box.stl"] {
        let path = root.join("pkg_box/urdf/box.urdf");
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, urdf(&format!(r#"<mesh filename="{name}" scale="0.2 0.15 0.1"/>"#))).unwrap();
        let m = model_from_urdf_file(path.to_str().unwrap(), &UrdfOptions { floating_base: true, ..Default::default() }).unwrap();
        assert!(m.collision_skipped.is_empty(), "{:?}", m.collision_skipped);
        assert_eq!(m.collision.len(), 1);
        assert_eq!(m.collision[0].shape, Shape::Mesh { hull: 0 });
        assert_eq!(m.collision[0].placement, primitive.collision[0].placement);
        assert_eq!(m.collision_meshes.len(), 1);
        assert!(m.collision_meshes[0].source.ends_with("box.stl"), "{}", m.collision_meshes[0].source);
        let want: Vec<[f64; 3]> = cube().iter().map(|c| [c[0] as f64 * 0.2, c[1] as f64 * 0.15, c[2] as f64 * 0.1]).collect();
        assert_eq!(m.collision_meshes[0].vertices.iter().map(|v| v.0).collect::<Vec<_>>(), want);
        // the primitive's corners, bit for bit
        assert_same_as_box(&m, &primitive, 0.0, 0.0);
    }
    // package_dirs: the package found where the option says (the URDF read from a string)
    let text = urdf(r#"<mesh filename="package://pkg_box/meshes/box.stl" scale="0.2 0.15 0.1"/>"#);
    let m = model_from_urdf_str(&text, "<string>", &UrdfOptions { floating_base: true, package_dirs: vec![root.clone()], ..Default::default() }).unwrap();
    assert_eq!(m.collision[0].shape, Shape::Mesh { hull: 0 });
    // without it (nor a folder above), not found: skipped, and named
    let m = model_from_urdf_str(&text, "<string>", &UrdfOptions::default()).unwrap();
    assert!(m.collision.is_empty());
    assert_eq!(m.collision_skipped.len(), 1);
    let s = &m.collision_skipped[0];
    assert!(s.contains("<string>:2") && s.contains("link 'box'") && s.contains("package://pkg_box/meshes/box.stl") && s.contains("not found"), "{s}");
    let _ = std::fs::remove_dir_all(&root);
}

/// A COLLADA file of the cube [-1, 1]³ in centimetres (corners ±50 under a node `<scale>2 2 2`,
/// `<unit meter="0.01">`), with the triangles of [`cube_triangles`] as a `<polylist>`.
fn cube_dae(path: &Path) {
    let pos: Vec<String> = cube().iter().map(|c| format!("{} {} {}", c[0] * 50.0, c[1] * 50.0, c[2] * 50.0)).collect();
    let tris = cube_triangles();
    let p: Vec<String> = tris.iter().flatten().map(|i| i.to_string()).collect();
    let text = format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="cube"><mesh>
    <source id="cube-pos"><float_array id="cube-pos-array" count="24">{}</float_array>
      <technique_common><accessor source="#cube-pos-array" count="8" stride="3"/></technique_common></source>
    <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
    <polylist count="{}"><input semantic="VERTEX" source="#cube-vtx" offset="0"/><vcount>{}</vcount><p>{}</p></polylist>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="Scene"><node><scale>2 2 2</scale><instance_geometry url="#cube"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>"##,
        pos.join(" "),
        tris.len(),
        vec!["3"; tris.len()].join(" "),
        p.join(" ")
    );
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

#[test]
fn a_collada_box_in_a_urdf_drops_and_rests_as_the_primitive_box() {
    let root = scratch("dae");
    cube_dae(&root.join("pkg_box/meshes/box.dae"));
    let primitive = model_from_urdf_str(&urdf(r#"<box size="0.4 0.3 0.2"/>"#), "box.urdf", &UrdfOptions { floating_base: true, ..Default::default() }).unwrap();
    let path = root.join("pkg_box/urdf/box.urdf");
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(&path, urdf(r#"<mesh filename="package://pkg_box/meshes/box.DAE" scale="0.2 0.15 0.1"/>"#).replace(".DAE", ".dae")).unwrap();
    let m = model_from_urdf_file(path.to_str().unwrap(), &UrdfOptions { floating_base: true, ..Default::default() }).unwrap();
    assert!(m.collision_skipped.is_empty(), "{:?}", m.collision_skipped);
    assert_eq!(m.collision[0].shape, Shape::Mesh { hull: 0 });
    assert!(m.collision_meshes[0].source.ends_with("box.dae"), "{}", m.collision_meshes[0].source);
    // ±50 cm x 2 x 0.01 = ±1 m exactly, then the URDF scale: the STL box's corners, bit for bit
    let want: Vec<[f64; 3]> = cube().iter().map(|c| [c[0] as f64 * 0.2, c[1] as f64 * 0.15, c[2] as f64 * 0.1]).collect();
    assert_eq!(m.collision_meshes[0].vertices.iter().map(|v| v.0).collect::<Vec<_>>(), want);
    assert_same_as_box(&m, &primitive, 0.0, 0.0);
    // MJCF takes no .dae (MuJoCo reads none): the mesh asset is refused, naming the formats
    let xml = format!(
        r#"<mujoco><asset><mesh name="m" file="{}"/></asset><worldbody><body name="b"><freejoint/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/><geom type="mesh" mesh="m"/></body></worldbody></mujoco>"#,
        root.join("pkg_box/meshes/box.dae").display()
    );
    std::fs::write(root.join("dae.xml"), xml).unwrap();
    let text = match model_from_mjcf_file(root.join("dae.xml").to_str().unwrap(), &MjcfOptions::default()) {
        Ok(m) => m.collision_skipped.join("\n"),
        Err(e) => e.to_string(),
    };
    assert!(text.contains("box.dae") && text.contains(".stl, .obj or .msh"), "{text}");
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn two_links_using_one_mesh_share_its_hull() {
    let root = scratch("shared");
    write_stl(&root.join("box.stl"), &cube(), &cube_triangles());
    let link = |n: &str| format!(r#"<link name="{n}">{INERTIAL}<collision><geometry><mesh filename="box.stl" scale="0.1 0.1 0.1"/></geometry></collision></link>"#);
    let text = format!(
        r#"<robot name="two">{}{}{}<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#,
        link("a"),
        link("b"),
        r#"<link name="c"><collision><geometry><mesh filename="box.stl" scale="0.2 0.1 0.1"/></geometry></collision></link><joint name="f" type="fixed"><parent link="b"/><child link="c"/><origin xyz="1 0 0"/></joint>"#
    );
    let m = model_from_urdf_str(&text, "two.urdf", &UrdfOptions { floating_base: true, base_dir: Some(root.clone()), ..Default::default() }).unwrap();
    let hulls: Vec<Shape> = m.collision.iter().map(|g| g.shape).collect();
    assert_eq!(hulls, [Shape::Mesh { hull: 0 }, Shape::Mesh { hull: 0 }, Shape::Mesh { hull: 1 }]);
    assert_eq!(m.collision_meshes.len(), 2);
    // the fixed child's mesh is on body 2 at the joint's origin
    assert_eq!(m.collision[2].body, 2);
    assert_eq!(m.collision[2].placement.trans.0, [1.0, 0.0, 0.0]);
    assert_eq!(m.contact_candidates().len(), 24);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn an_stl_box_in_an_mjcf_drops_and_rests_as_the_primitive_box() {
    let root = scratch("mjcf");
    // the file holds the cube turned 90° about z and moved by (0.5, 0, 0): refquat and refpos
    // bring it back; scale makes it the box
    let turned: Vec<[f32; 3]> = cube().iter().map(|c| [0.5 - c[1], c[0], c[2]]).collect();
    write_stl(&root.join("assets/box.stl"), &turned, &cube_triangles());
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let model = |geom: &str| {
        format!(
            r#"<mujoco model="m"><compiler meshdir="assets"/><asset>
  <mesh name="box" file="box.stl" scale="0.2 0.15 0.1" refpos="0.5 0 0" refquat="{h} 0 0 {h}"/></asset>
  <worldbody><body name="b" pos="0 0 1"><freejoint name="root"/>
  <inertial pos="0.01 -0.02 0.03" mass="2" diaginertia="0.02 0.03 0.04"/>{geom}</body></worldbody></mujoco>"#
        )
    };
    let pose = r#"pos="0.05 0 -0.02" euler="5 -10 15""#;
    std::fs::write(root.join("mesh.xml"), model(&format!(r#"<geom type="mesh" mesh="box" {pose}/>"#))).unwrap();
    std::fs::write(root.join("box.xml"), model(&format!(r#"<geom type="box" size="0.2 0.15 0.1" {pose}/>"#))).unwrap();
    let m = model_from_mjcf_file(root.join("mesh.xml").to_str().unwrap(), &MjcfOptions::default()).unwrap();
    let primitive = model_from_mjcf_file(root.join("box.xml").to_str().unwrap(), &MjcfOptions::default()).unwrap();
    assert!(m.collision_skipped.is_empty(), "{:?}", m.collision_skipped);
    assert_eq!(m.collision[0].shape, Shape::Mesh { hull: 0 });
    // MuJoCo moves the geom to the mesh's centre of mass (the box's centre) and principal axes
    // (moments decreasing: the box's x axis, the longest, has the least)
    let (pm, pp) = (&m.collision[0].placement, &primitive.collision[0].placement);
    assert!(max_diff(&pm.trans.0, &pp.trans.0) < 1e-15, "{:?} vs {:?}", pm.trans, pp.trans);
    assert!(max_diff(&pm.rot.col(2).0, &pp.rot.col(0).0) < 1e-12 || max_diff(&pm.rot.col(2).0, &(pp.rot.col(0) * -1.0).0) < 1e-12, "{:?} vs {:?}", pm.rot, pp.rot);
    // the geom frame's rounding (1e-16 m in the candidates) is all that differs: the contact solve,
    // converged to its tolerance (and its active-set polish, which takes a contact's state from
    // the iterate), carries it into forces and velocities at under 1e-9 of their size (1.1e-10
    // measured)
    assert_same_as_box(&m, &primitive, 1e-15, 1e-9);
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn collision_meshes_that_cannot_be_used_are_skipped_and_named() {
    let root = scratch("skipped");
    // a flat mesh (all vertices in z = 0), an unknown format, a malformed STL, a missing file
    let flat: Vec<[f32; 3]> = cube().iter().map(|c| [c[0], c[1], 0.0]).collect();
    write_stl(&root.join("flat.stl"), &flat, &cube_triangles());
    std::fs::write(root.join("m.ply"), "ply\n").unwrap();
    std::fs::write(root.join("bad.stl"), vec![7u8; 90]).unwrap();
    write_stl(&root.join("box.stl"), &cube(), &cube_triangles());
    cube_dae(&root.join("ok.dae"));
    let broken = std::fs::read_to_string(root.join("ok.dae")).unwrap().replace("<float_array", "<int_array").replace("</float_array", "</int_array");
    std::fs::write(root.join("bad.dae"), broken).unwrap();
    let geoms = [
        r#"<mesh filename="flat.stl"/>"#,
        r#"<mesh filename="m.ply"/>"#,
        r#"<mesh filename="bad.stl"/>"#,
        r#"<mesh filename="nothere.stl"/>"#,
        r#"<mesh/>"#,
        r#"<mesh filename="box.stl" scale="1 2"/>"#,
        r#"<mesh filename="box.stl" scale="1 1 1"/>"#,
        r#"<mesh filename="bad.dae"/>"#,
        r#"<mesh filename="ok.dae"/>"#,
    ];
    let collisions: String = geoms.iter().map(|g| format!("\n<collision><geometry>{g}</geometry></collision>")).collect();
    let text = format!(r#"<robot name="r"><link name="l">{INERTIAL}{collisions}</link></robot>"#);
    let m = model_from_urdf_str(&text, "r.urdf", &UrdfOptions { floating_base: true, base_dir: Some(root.clone()), ..Default::default() }).unwrap();
    assert_eq!(m.collision.len(), 2, "{:?}", m.collision_skipped);
    let s = &m.collision_skipped;
    assert_eq!(s.len(), 7, "{s:?}");
    let expect = [
        (2, "coplanar"),
        (3, "the format is not read for collision (STL, OBJ, MSH and COLLADA .dae are)"),
        (4, "STL"),
        (5, "'nothere.stl' not found"),
        (6, "no 'filename'"),
        (7, "has 2 numbers, expected 3"),
        (9, "bad.dae: line 5: <source id='cube-pos'>: no <float_array>"),
    ];
    for (k, (line, what)) in expect.iter().enumerate() {
        assert!(s[k].starts_with(&format!("r.urdf:{line}: link 'l': <collision> <mesh>: ")) && s[k].contains(what), "{k}: {}", s[k]);
    }
    // an MJCF mesh geom whose file is missing, with an explicit inertial: skipped and named
    let xml = r#"<mujoco><asset><mesh name="gone" file="gone.stl"/></asset><worldbody><body name="b"><freejoint/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/><geom type="mesh" mesh="gone"/></body></worldbody></mujoco>"#;
    std::fs::write(root.join("gone.xml"), xml).unwrap();
    let m = model_from_mjcf_file(root.join("gone.xml").to_str().unwrap(), &MjcfOptions::default()).unwrap();
    assert!(m.collision.is_empty());
    assert_eq!(m.collision_skipped.len(), 1);
    assert!(m.collision_skipped[0].contains("gone.xml:2") && m.collision_skipped[0].contains("gone.stl"), "{:?}", m.collision_skipped);
    let _ = std::fs::remove_dir_all(&root);
}

/// A UV sphere of radius `r` (`lat` × `lon` vertices and the two poles), its outward triangles.
fn uv_sphere(r: f32, lat: usize, lon: usize) -> (Vec<[f32; 3]>, Vec<[usize; 3]>) {
    let mut p = vec![[0.0, 0.0, r], [0.0, 0.0, -r]];
    for i in 0..lat {
        let th = std::f32::consts::PI * (i as f32 + 1.0) / (lat as f32 + 1.0);
        for j in 0..lon {
            let ph = 2.0 * std::f32::consts::PI * j as f32 / lon as f32;
            p.push([r * th.sin() * ph.cos(), r * th.sin() * ph.sin(), r * th.cos()]);
        }
    }
    let at = |i: usize, j: usize| 2 + i * lon + j % lon;
    let mut t = Vec::new();
    for j in 0..lon {
        t.push([0, at(0, j), at(0, j + 1)]);
        t.push([1, at(lat - 1, j + 1), at(lat - 1, j)]);
        for i in 0..lat - 1 {
            t.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            t.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    (p, t)
}

#[test]
fn a_mesh_with_many_hull_vertices_stands_on_its_support_vertices() {
    // a sphere of radius 5 cm as a mesh of 722 vertices: its candidates are at most 64 of them,
    // chosen as the support vertices of 64 directions; their error, checked here over 20,000
    // random directions, is under the stated one (plus what lies between its 1,024 directions)
    let root = scratch("sphere");
    let (r, (points, tris)) = (0.05, uv_sphere(0.05, 36, 20));
    write_stl(&root.join("ball.stl"), &points, &tris);
    let xml = r#"<robot name="ball"><link name="ball"><inertial><mass value="1.5"/><inertia ixx="0.0015" iyy="0.0015" izz="0.0015" ixy="0" ixz="0" iyz="0"/></inertial>
      <collision><geometry><mesh filename="ball.stl"/></geometry></collision></link></robot>"#;
    let opts = UrdfOptions { floating_base: true, base_dir: Some(root.clone()), ..Default::default() };
    let m = model_from_urdf_str(xml, "ball.urdf", &opts).unwrap();
    assert!(m.collision_skipped.is_empty(), "{:?}", m.collision_skipped);
    let hull = &m.collision_meshes[0];
    assert_eq!(hull.vertices.len(), points.len());
    assert!(hull.candidates.len() <= model::collision::MESH_CANDIDATE_DIRECTIONS && hull.candidates.len() > 40, "{}", hull.candidates.len());
    assert!(hull.candidates.iter().all(|c| hull.vertices.contains(c)), "a candidate that is not a hull vertex");
    assert_eq!(m.contact_candidates().len(), hull.candidates.len());
    let mut rng = common_rng(7);
    let mut worst: f64 = 0.0;
    for _ in 0..20_000 {
        let d = loop {
            let d = Vec3::new(rng() * 2.0 - 1.0, rng() * 2.0 - 1.0, rng() * 2.0 - 1.0);
            if d.norm() > 0.1 && d.norm() <= 1.0 {
                break d * (1.0 / d.norm());
            }
        };
        let reach = |p: &[Vec3]| p.iter().map(|v| v.dot(&d)).fold(f64::NEG_INFINITY, f64::max);
        worst = worst.max(reach(&hull.vertices) - reach(&hull.candidates));
    }
    let e = hull.candidate_error;
    // (2.7 mm stated, 3.1 mm seen: 64 directions resolve a sphere to about 6 % of its radius)
    assert!(e > 0.0 && e < 3.5e-3 && worst <= 1.25 * e, "stated {e:e} m, seen {worst:e} m");
    // dropped, it lands and rolls from face to face of its candidates' hull: its centre stays at
    // most candidate_error below r (and never above it once down), its candidates never below the ground
    let q0 = [0.0, 0.0, 0.3, 1.0, 0.0, 0.0, 0.0];
    let sopts = SimOptions { t1: 2.0, dt: 1e-3, integrator: Integrator::SemiImplicitEuler, ground: Some(Ground::default()), ..Default::default() };
    let tr = simulate(&m, &q0, &[0.0; 6], &sopts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap();
    for k in tr.len() / 2..tr.len() {
        let z = tr.q[k * 7 + 2];
        assert!(z <= r + 1e-6 && z >= r - e - 1e-6, "at t = {}: z = {z}, r = {r}, error {e:e}", tr.t[k]);
        assert!(tr.max_penetration[k] < 1e-6, "{}", tr.max_penetration[k]);
    }
    let _ = std::fs::remove_dir_all(&root);
}

/// Uniform numbers in [0, 1) from a seed (xorshift64*).
fn common_rng(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}
