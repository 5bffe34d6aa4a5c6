//! Mesh files and their mass properties (`treedyn::io::mesh`) against closed forms: unit cube and
//! boxes, a right tetrahedron, a sphere-like mesh, an off-centre rotated box, a cube's shell, a
//! non-convex prism; each reader on tiny files written here; and a malformed-file suite asserting
//! each error message. (MuJoCo itself is the reference of tests/test_mesh_inertia.py.)

#[path = "fuzz_harness/mesh.rs"]
mod fuzz_mesh;

use std::path::PathBuf;

use treedyn::io::mesh::{mass_properties, parse_mesh, read_mesh, InertiaMode, Mesh, MeshFormat};
use treedyn::{Error, Mat3, Rng, Vec3};

const SOLID: [InertiaMode; 3] = [InertiaMode::Legacy, InertiaMode::Exact, InertiaMode::Convex];

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("treedyn_mesh_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Corners k = x + 2y + 4z of [0,a]×[0,b]×[0,c], quads counter-clockwise from outside.
fn box_quads(a: f64, b: f64, c: f64) -> (Vec<Vec3>, Vec<[usize; 4]>) {
    let v = (0..8)
        .map(|k| Vec3::new(a * (k & 1) as f64, b * ((k >> 1) & 1) as f64, c * ((k >> 2) & 1) as f64))
        .collect();
    (v, vec![[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]])
}

fn tris(quads: &[[usize; 4]]) -> Vec<[usize; 3]> {
    quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect()
}

fn box_mesh(a: f64, b: f64, c: f64) -> Mesh {
    let (v, q) = box_quads(a, b, c);
    Mesh { source: "box".into(), vertices: v, faces: tris(&q) }
}

fn binary_stl(v: &[Vec3], f: &[[usize; 3]]) -> Vec<u8> {
    let mut out = vec![b' '; 80];
    out.extend((f.len() as u32).to_le_bytes());
    for t in f {
        out.extend([0u8; 12]);
        for &i in t {
            for x in v[i].0 {
                out.extend((x as f32).to_le_bytes());
            }
        }
        out.extend([0u8; 2]);
    }
    out
}

fn ascii_stl(v: &[Vec3], f: &[[usize; 3]]) -> String {
    let mut s = String::from("solid test\n");
    for t in f {
        s += "  facet normal 0 0 1\n    outer loop\n";
        for &i in t {
            s += &format!("      vertex {} {} {}\n", v[i].0[0] as f32, v[i].0[1] as f32, v[i].0[2] as f32);
        }
        s += "    endloop\n  endfacet\n";
    }
    s + "endsolid test\n"
}

fn msh(v: &[Vec3], f: &[[usize; 3]]) -> Vec<u8> {
    let mut out = Vec::new();
    for n in [v.len(), 0, 0, f.len()] {
        out.extend((n as i32).to_le_bytes());
    }
    for p in v {
        for x in p.0 {
            out.extend((x as f32).to_le_bytes());
        }
    }
    for t in f {
        for &i in t {
            out.extend((i as i32).to_le_bytes());
        }
    }
    out
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * b.abs().max(1e-300)
}

fn sorted_desc(mut x: [f64; 3]) -> [f64; 3] {
    x.sort_by(|a, b| b.total_cmp(a));
    x
}

/// The inertia tensor about the centre of mass, per unit density, in mesh coordinates.
fn tensor(m: &treedyn::io::mesh::MeshInertia) -> Mat3 {
    let p = m.principal.0;
    let d = Mat3([[p[0], 0.0, 0.0], [0.0, p[1], 0.0], [0.0, 0.0, p[2]]]);
    m.rotation.mul_mat(&d).mul_mat_tr(&m.rotation)
}

fn assert_mat(a: &Mat3, b: &Mat3, tol: f64) {
    let scale = b.0.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    for i in 0..3 {
        for j in 0..3 {
            assert!((a.0[i][j] - b.0[i][j]).abs() <= tol * scale, "{a:?} vs {b:?}");
        }
    }
}

#[test]
fn unit_cube_and_box_closed_forms() {
    for mode in SOLID {
        let m = mass_properties(&box_mesh(1.0, 1.0, 1.0), mode).unwrap();
        assert!(close(m.measure, 1.0, 1e-14));
        assert!((m.com - Vec3::new(0.5, 0.5, 0.5)).norm() < 1e-14);
        assert!(m.principal.0.iter().all(|&p| close(p, 1.0 / 6.0, 1e-13)), "{:?}", m.principal);
    }
    let (a, b, c) = (0.5, 2.0, 1.25);
    let moments = [(b * b + c * c) / 12.0, (a * a + c * c) / 12.0, (a * a + b * b) / 12.0].map(|x| x * a * b * c);
    for mode in SOLID {
        let m = mass_properties(&box_mesh(a, b, c), mode).unwrap();
        assert!(close(m.measure, a * b * c, 1e-14));
        assert!((m.com - Vec3::new(a / 2.0, b / 2.0, c / 2.0)).norm() < 1e-14);
        let want = sorted_desc(moments);
        for k in 0..3 {
            assert!(close(m.principal.0[k], want[k], 1e-12), "{:?} vs {want:?}", m.principal);
        }
        // distinct moments: each principal axis is a coordinate axis
        for k in 0..3 {
            let axis = m.rotation.col(k);
            assert!(axis.0.iter().filter(|x| x.abs() > 1.0 - 1e-12).count() == 1, "{:?}", m.rotation);
        }
        // with a density: mass and inertia
        let mass = m.mass(800.0);
        assert!(close(mass, 800.0 * a * b * c, 1e-14));
        let pi = m.principal_inertia(mass);
        for (p, w) in pi.0.iter().zip(want) {
            assert!(close(*p, 800.0 * w, 1e-12));
        }
    }
}

#[test]
fn right_tetrahedron_closed_form() {
    // legs 1 along the axes: volume 1/6, centroid (1/4, 1/4, 1/4), inertia about it
    // (m/80) [[6, 1, 1], [1, 6, 1], [1, 1, 6]] with principal moments m/10, m/16, m/16
    let v = vec![Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)];
    let faces = vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
    let mesh = Mesh { source: "tet".into(), vertices: v, faces };
    for mode in SOLID {
        let m = mass_properties(&mesh, mode).unwrap();
        let vol = 1.0 / 6.0;
        assert!(close(m.measure, vol, 1e-14));
        assert!((m.com - Vec3::new(0.25, 0.25, 0.25)).norm() < 1e-15);
        let want = Mat3([[6.0, 1.0, 1.0], [1.0, 6.0, 1.0], [1.0, 1.0, 6.0]]) * (vol / 80.0);
        assert_mat(&tensor(&m), &want, 1e-6);
        assert!(close(m.principal.0[0], vol / 10.0, 1e-12));
        assert!(close(m.principal.0[1], vol / 16.0, 1e-12) && close(m.principal.0[2], vol / 16.0, 1e-12));
        // the distinct axis is the diagonal (1, 1, 1)/√3, up to sign
        let axis = m.rotation.col(0);
        assert!((axis.dot(&Vec3::new(1.0, 1.0, 1.0)).abs() - 3f64.sqrt()).abs() < 1e-6, "{axis:?}");
    }
}

/// An icosphere of radius 1: 20 · 4^level faces, outward.
fn icosphere(level: usize) -> Mesh {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let mut v: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| {
        let p = Vec3::new(x, y, z);
        p * (1.0 / p.norm())
    })
    .collect();
    let mut f: Vec<[usize; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut mid = std::collections::HashMap::new();
        let mut m = |a: usize, b: usize, v: &mut Vec<Vec3>| {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let p = (v[a] + v[b]) * 0.5;
                v.push(p * (1.0 / p.norm()));
                v.len() - 1
            })
        };
        let mut g = Vec::new();
        for [a, b, c] in f {
            let (ab, bc, ca) = (m(a, b, &mut v), m(b, c, &mut v), m(c, a, &mut v));
            g.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        f = g;
    }
    Mesh { source: "icosphere".into(), vertices: v, faces: f }
}

#[test]
fn sphere_like_mesh_against_the_sphere_formulas() {
    // 5120 faces: volume and moments within 0.5% of the sphere's (inscribed: slightly below)
    let r = 0.3;
    let mut mesh = icosphere(4);
    mesh.transform([0.0; 3], [1.0, 0.0, 0.0, 0.0], [r, r, r]).unwrap();
    for mode in SOLID {
        let m = mass_properties(&mesh, mode).unwrap();
        let vol = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        assert!(m.measure < vol && close(m.measure, vol, 5e-3), "{} vs {vol}", m.measure);
        assert!(m.com.norm() < 1e-12);
        for p in m.principal.0 {
            assert!(close(p, 0.4 * vol * r * r, 1e-2), "{p}");
        }
    }
    let m = mass_properties(&mesh, InertiaMode::Shell).unwrap();
    let area = 4.0 * std::f64::consts::PI * r * r;
    assert!(m.measure < area && close(m.measure, area, 5e-3));
    for p in m.principal.0 {
        assert!(close(p, 2.0 / 3.0 * area * r * r, 1e-2), "{p}");
    }
}

#[test]
fn off_centre_rotated_box_is_recentred_on_its_principal_axes() {
    let (a, b, c) = (0.3, 0.5, 0.9);
    let r = Mat3::from_rpy(0.4, -0.9, 2.1);
    let t = Vec3::new(0.7, -1.2, 0.4);
    let mut mesh = box_mesh(a, b, c);
    for v in &mut mesh.vertices {
        *v = r.mul_vec(v) + t;
    }
    let vol = a * b * c;
    let box_i = Mat3([[b * b + c * c, 0.0, 0.0], [0.0, a * a + c * c, 0.0], [0.0, 0.0, a * a + b * b]]) * (vol / 12.0);
    let want = r.mul_mat(&box_i).mul_mat_tr(&r);
    for mode in SOLID {
        let m = mass_properties(&mesh, mode).unwrap();
        assert!(close(m.measure, vol, 1e-6)); // float32 vertices
        assert!((m.com - (r.mul_vec(&Vec3::new(a / 2.0, b / 2.0, c / 2.0)) + t)).norm() < 1e-7);
        assert_mat(&tensor(&m), &want, 1e-6);
        // the principal frame: a proper rotation whose columns are the box's axes, longest moment first
        let q = m.rotation;
        let det = q.col(0).cross(&q.col(1)).dot(&q.col(2));
        assert!((det - 1.0).abs() < 1e-12);
        assert!(q.col(0).dot(&r.col(0)).abs() > 1.0 - 1e-6, "largest moment about the box's x (shortest side)");
        assert!(q.col(2).dot(&r.col(2)).abs() > 1.0 - 1e-6);
        // the frame maps the principal inertia back onto the mesh's
        let x = m.frame();
        assert_eq!(x.trans, m.com);
        let spatial = m.inertia(1.0);
        assert!(close(spatial.mass, m.measure, 1e-15));
        assert_mat(&spatial.inertia_about_com(), &want, 1e-6);
    }
}

#[test]
fn shell_inertia_of_a_cube() {
    // side s, area 6 s²: I = 5/18 m s² about each axis through the centre
    let s = 0.4;
    let m = mass_properties(&box_mesh(s, s, s), InertiaMode::Shell).unwrap();
    assert!(close(m.measure, 6.0 * s * s, 1e-7));
    assert!((m.com - Vec3::new(s / 2.0, s / 2.0, s / 2.0)).norm() < 1e-7);
    for p in m.principal.0 {
        assert!(close(p, 5.0 / 18.0 * m.measure * s * s, 1e-6), "{p}");
    }
}

#[test]
fn non_convex_prism_legacy_overcounts_exact_and_convex() {
    // an L-shaped prism of area 4 and height 0.5: exact volume 2, the hull's 2 + 0.5·1 = 2.5
    let pts = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 3.0), (0.0, 3.0)];
    let v: Vec<Vec3> = [0.0, 0.5].iter().flat_map(|&z| pts.iter().map(move |&(x, y)| Vec3::new(x, y, z))).collect();
    let caps = [[0, 3, 4], [0, 4, 5], [0, 1, 2], [0, 2, 3]];
    let mut faces: Vec<[usize; 3]> = caps.iter().map(|&[a, b, c]| [c, b, a]).collect();
    faces.extend(caps.iter().map(|&[a, b, c]| [a + 6, b + 6, c + 6]));
    for k in 0..6 {
        let (a, b) = (k, (k + 1) % 6);
        faces.extend([[a, b, b + 6], [a, b + 6, a + 6]]);
    }
    let mesh = Mesh { source: "L".into(), vertices: v, faces };
    let exact = mass_properties(&mesh, InertiaMode::Exact).unwrap();
    assert!(close(exact.measure, 2.0, 1e-14));
    // centre of mass of the L: (2·(1, 0.5) + 2·(0.5, 2)) / 4
    assert!((exact.com - Vec3::new(0.75, 1.25, 0.25)).norm() < 1e-14);
    let convex = mass_properties(&mesh, InertiaMode::Convex).unwrap();
    assert!(close(convex.measure, 2.5, 1e-14), "{}", convex.measure);
    let legacy = mass_properties(&mesh, InertiaMode::Legacy).unwrap();
    assert!(legacy.measure > exact.measure + 1e-3, "{}", legacy.measure);
}

#[test]
fn readers_agree_on_one_mesh() {
    let (v, q) = box_quads(0.3, 0.5, 0.7);
    let f = tris(&q);
    let bin = read_mesh(&tmp("box.stl", &binary_stl(&v, &f)), [1.0; 3]).unwrap();
    let asc = read_mesh(&tmp("box_ascii.STL", ascii_stl(&v, &f).as_bytes()), [1.0; 3]).unwrap();
    // the same vertices (merged by their float32 bits) and faces, apart from the source
    assert_eq!(bin.vertices.len(), 8);
    assert_eq!((&bin.vertices, &bin.faces), (&asc.vertices, &asc.faces));
    let from_msh = read_mesh(&tmp("box.msh", &msh(&v, &f)), [1.0; 3]).unwrap();
    assert_eq!(from_msh.faces, f);
    // OBJ with quads, polygons and every reference form
    let mut obj = String::from("# a box\nmtllib none.mtl\no box\n");
    for p in &v {
        obj += &format!("v {} {} {} 1.0\n", p.0[0], p.0[1], p.0[2]);
    }
    obj += "vt 0 0\nvn 0 0 1\ns off\n";
    for (k, quad) in q.iter().enumerate() {
        let refs: Vec<String> = quad
            .iter()
            .map(|&i| {
                let j = if k % 2 == 0 { (i + 1) as i64 } else { i as i64 - 8 };
                [format!("{j}"), format!("{j}/1"), format!("{j}//1"), format!("{j}/1/1")][k % 4].clone()
            })
            .collect();
        obj += &format!("f {}\n", refs.join(" "));
    }
    let from_obj = read_mesh(&tmp("box.obj", obj.as_bytes()), [1.0; 3]).unwrap();
    assert_eq!(from_obj.faces.len(), 12);
    for mesh in [&bin, &asc, &from_msh, &from_obj] {
        let m = mass_properties(mesh, InertiaMode::Exact).unwrap();
        assert!(close(m.measure, 0.3 * 0.5 * 0.7, 1e-6), "{}: {}", mesh.source, m.measure);
    }
    // a pentagon fanned into three triangles, a hexagon into four
    let fan = "v 0 0 0\nv 1 0 0\nv 1.5 1 0\nv 0.5 1.5 0\nv -0.5 1 0\nv -0.4 0.5 0\nf 1 2 3 4 5\nf 1 2 3 4 5 6\n";
    let m = parse_mesh(fan.as_bytes(), MeshFormat::Obj, "fan.obj").unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]);
}

#[test]
fn obj_keeps_the_first_object_and_splits_quads_on_the_shorter_diagonal() {
    let text = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nv 0 0 1\ng first\nf 1 2 3 4\nf 4 3 2 1\no second\nf 1 2 5\n";
    let m = parse_mesh(text.as_bytes(), MeshFormat::Obj, "t.obj").unwrap();
    // diagonals 1-3 and 2-4 have the same length here: ties go to 2-4 (abd, bcd)
    assert_eq!(m.faces, vec![[0, 1, 3], [1, 2, 3], [3, 2, 0], [2, 1, 0]]);
    assert_eq!(m.vertices.len(), 5);
    let text = "v 0 0 0\nv 2 0 0\nv 2.5 1 0\nv 0 1 0\nf 1 2 3 4\n";
    let m = parse_mesh(text.as_bytes(), MeshFormat::Obj, "t.obj").unwrap();
    assert_eq!(m.faces, vec![[0, 1, 3], [1, 2, 3]]); // 2-4 is the shorter diagonal
    let text = "v 0 0 0\nv 2 0 0\nv 1.5 1 0\nv 0 1 0\nf 1 2 3 4\n";
    let m = parse_mesh(text.as_bytes(), MeshFormat::Obj, "t.obj").unwrap();
    assert_eq!(m.faces, vec![[0, 1, 2], [0, 2, 3]]); // 1-3 is
}

#[test]
fn vertex_only_mesh_is_its_convex_hull() {
    let mut rng = Rng::new(5);
    let (mut v, _) = box_quads(1.0, 2.0, 0.5);
    for _ in 0..200 {
        v.push(Vec3::new(rng.range(0.0, 1.0), rng.range(0.0, 2.0), rng.range(0.0, 0.5)));
    }
    let mut obj = String::new();
    for p in &v {
        obj += &format!("v {} {} {}\n", p.0[0], p.0[1], p.0[2]);
    }
    let mesh = parse_mesh(obj.as_bytes(), MeshFormat::Obj, "cloud.obj").unwrap();
    assert!(mesh.faces.is_empty());
    for mode in [InertiaMode::Legacy, InertiaMode::Exact, InertiaMode::Convex, InertiaMode::Shell] {
        let m = mass_properties(&mesh, mode).unwrap();
        let want = if mode == InertiaMode::Shell { 2.0 * (2.0 + 0.5 + 1.0) } else { 1.0 };
        assert!(close(m.measure, want, 1e-6), "{mode:?}: {}", m.measure);
    }
}

#[test]
fn transform_applies_refpos_refquat_then_scale_and_mirrors_keep_faces_outward() {
    let mut m = box_mesh(1.0, 1.0, 1.0);
    // a quarter turn about z: refquat (cos 45°, 0, 0, sin 45°), not normalised
    m.transform([1.0, 0.0, 0.0], [2.0, 0.0, 0.0, 2.0], [2.0, -3.0, 0.5]).unwrap();
    let r = mass_properties(&m, InertiaMode::Exact).unwrap();
    assert!(close(r.measure, 3.0, 1e-14));
    // centre (0.5, 0.5, 0.5) - refpos = (-0.5, 0.5, 0.5), rotated by -90° about z: (0.5, 0.5, 0.5), scaled
    assert!((r.com - Vec3::new(1.0, -1.5, 0.25)).norm() < 1e-14, "{:?}", r.com);
    let err = m.clone().transform([0.0; 3], [0.0; 4], [1.0; 3]).unwrap_err();
    assert!(err.to_string().contains("refquat"), "{err}");
    let err = m.transform([0.0; 3], [1.0, 0.0, 0.0, 0.0], [1.0, f64::NAN, 1.0]).unwrap_err();
    assert!(matches!(err, Error::NonFinite { ref argument, index: 1 } if argument == "scale"), "{err}");
}

#[test]
fn mass_properties_errors() {
    let msg = |mesh: &Mesh, mode| mass_properties(mesh, mode).unwrap_err().to_string();
    let mut flipped = box_mesh(1.0, 1.0, 1.0);
    flipped.faces[3].swap(1, 2);
    assert!(msg(&flipped, InertiaMode::Exact).contains("inconsistent orientation"));
    assert!(mass_properties(&flipped, InertiaMode::Legacy).is_ok()); // legacy does not check
    let mut inward = box_mesh(1.0, 1.0, 1.0);
    inward.faces.iter_mut().for_each(|f| f.swap(1, 2));
    assert!(msg(&inward, InertiaMode::Exact).contains("volume is negative"), "{}", msg(&inward, InertiaMode::Exact));
    let mut few = box_mesh(1.0, 1.0, 1.0);
    few.vertices.truncate(3);
    few.faces = vec![[0, 1, 2]];
    assert!(msg(&few, InertiaMode::Legacy).contains("at least 4 vertices"));
    let mut out = box_mesh(1.0, 1.0, 1.0);
    out.faces[0][1] = 8;
    assert!(msg(&out, InertiaMode::Legacy).contains("face 1 refers to vertex"));
    let flat = Mesh {
        source: "flat".into(),
        vertices: vec![Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
        faces: vec![[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]],
    };
    assert!(msg(&flat, InertiaMode::Legacy).contains("volume (0e0) is too small"), "{}", msg(&flat, InertiaMode::Legacy));
    assert!(msg(&flat, InertiaMode::Exact).contains("inconsistent orientation"));
    assert!(msg(&flat, InertiaMode::Convex).contains("coplanar"));
    let mut points = flat.clone();
    points.faces.clear();
    assert!(msg(&points, InertiaMode::Legacy).contains("coplanar"));
    assert!(msg(&points, InertiaMode::Legacy).starts_with("flat: "));
    let mut nan = box_mesh(1.0, 1.0, 1.0);
    nan.vertices[2].0[1] = f64::NAN;
    assert!(msg(&nan, InertiaMode::Legacy).contains("vertex 3 is not finite"));
    let mode: Result<InertiaMode, _> = "solid".parse();
    assert!(mode.unwrap_err().to_string().contains("unknown mesh inertia mode 'solid'"));
}

/// One malformed file each: (file name, bytes, expected part of the message).
fn malformed_cases() -> Vec<(&'static str, Vec<u8>, &'static str)> {
    let (v, q) = box_quads(1.0, 1.0, 1.0);
    let f = tris(&q);
    let stl = binary_stl(&v, &f);
    let mut trailing = stl.clone();
    trailing.extend([0u8; 7]);
    let mut nan_stl = stl.clone();
    nan_stl[84 + 12 + 4..84 + 12 + 8].copy_from_slice(&f32::NAN.to_le_bytes());
    let mut far_stl = stl.clone();
    far_stl[84 + 12..84 + 16].copy_from_slice(&2e9f32.to_le_bytes());
    let mut huge = stl[..84].to_vec();
    huge[80..84].copy_from_slice(&u32::MAX.to_le_bytes());
    let mut zero = stl[..84].to_vec();
    zero[80..84].copy_from_slice(&0u32.to_le_bytes());
    let m = msh(&v, &f);
    let mut msh_index = m.clone();
    let at = m.len() - 4;
    msh_index[at..].copy_from_slice(&9i32.to_le_bytes());
    let mut msh_huge = m[..16].to_vec();
    msh_huge[0..4].copy_from_slice(&i32::MAX.to_le_bytes());
    let mut msh_three = m.clone();
    msh_three[0..4].copy_from_slice(&3i32.to_le_bytes());
    let mut msh_nan = m.clone();
    msh_nan[16 + 8..16 + 12].copy_from_slice(&f32::INFINITY.to_le_bytes());
    let ascii = ascii_stl(&v, &f);
    let cut = ascii.find("endloop").unwrap();
    vec![
        ("truncated.stl", stl[..stl.len() - 30].to_vec(), "truncated binary STL: the header declares 12 triangles (684 bytes), the file has 654 bytes"),
        ("short.stl", vec![1, 2, 3], "less than the 84-byte header"),
        ("huge_count.stl", huge, "truncated binary STL: the header declares 4294967295 triangles"),
        ("zero.stl", zero, "no triangles"),
        ("trailing.stl", trailing, "binary STL of the wrong size"),
        ("nan.stl", nan_stl, "triangle 1: vertex (0, NaN, 0) is not finite"),
        ("far.stl", far_stl, "triangle 1: vertex (2000000000, 0, 0) has a coordinate beyond ±2^30"),
        ("cut.stl", ascii.as_bytes()[..cut].to_vec(), "truncated ASCII STL: the file ends inside a facet"),
        ("badnum.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 abc 0\n".to_vec(), "line 4: 'abc' is not a number"),
        ("four.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nvertex 1 1 0\n".to_vec(), "line 7: a facet with more than 3 vertices"),
        ("two.stl", b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n".to_vec(), "line 6: a facet with 2 vertices, expected 3"),
        ("keyword.stl", b"solid x\nfacet normal 0 0 1\nvertex 0 0 0\n".to_vec(), "line 3: unexpected 'vertex' in ASCII STL"),
        ("nofacet.stl", b"solid x\nendsolid x\n".to_vec(), "ASCII STL with no facets"),
        ("empty.obj", Vec::new(), "the file is empty"),
        ("comments.obj", b"# nothing\n\n".to_vec(), "OBJ with no vertices"),
        ("range.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 5\n".to_vec(), "line 5: vertex index 5 is out of range: the file has 4 vertices"),
        ("zero.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n".to_vec(), "line 4: vertex index 0 (OBJ indices start at 1)"),
        ("negative.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n".to_vec(), "line 4: vertex index -4 is out of range: only 3 vertices precede it"),
        ("nan.obj", b"v 0 0 0\nv nan 0 0\n".to_vec(), "line 2: vertex (NaN, 0, 0) is not finite"),
        ("inf.obj", b"v 0 0 1e39\n".to_vec(), "line 1: vertex (0, 0, inf) is not finite"),
        ("word.obj", b"v 0 zero 0\n".to_vec(), "line 1: 'zero' is not a number"),
        ("short_v.obj", b"v 0 0\n".to_vec(), "line 1: 'v' needs 3 coordinates, found 2"),
        ("edge.obj", b"v 0 0 0\nv 1 0 0\nf 1 2\n".to_vec(), "line 3: a face needs at least 3 vertices, found 2"),
        ("ref.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x/1\n".to_vec(), "line 4: 'x/1' is not a vertex reference"),
        ("latin1.obj", b"# caf\xe9\nv 0 0 0\n".to_vec(), "line 1: OBJ that is not UTF-8 text"),
        ("header.msh", vec![0; 10], "truncated MSH: 10 bytes, less than the 16-byte header"),
        ("three.msh", msh_three, "MSH header with invalid counts: 3 vertices"),
        ("huge.msh", msh_huge, "truncated MSH: its header's counts (2147483647 vertices"),
        ("long.msh", [m.clone(), vec![0; 4]].concat(), "MSH of the wrong size"),
        ("index.msh", msh_index, "face 12: vertex index 9 is out of range (the file has 8 vertices"),
        ("inf.msh", msh_nan, "vertex 1: vertex (0, 0, inf) is not finite"),
        ("mesh.ply", b"ply\n".to_vec(), "unknown mesh file format"),
    ]
}

#[test]
fn malformed_files_give_clear_errors() {
    for (name, bytes, want) in malformed_cases() {
        let path = tmp(name, &bytes);
        let err = read_mesh(&path, [1.0; 3]).unwrap_err();
        assert!(matches!(err, Error::Mesh { .. }), "{name}: {err:?}");
        let text = err.to_string();
        assert!(text.starts_with(&path.display().to_string()), "{name}: the message does not name the file: {text}");
        assert!(text.contains(want), "{name}: '{text}' lacks '{want}'");
        // and the fuzz harness's checks hold on it
        fuzz_mesh::run(&bytes);
    }
    let err = read_mesh(std::path::Path::new("/nonexistent/dir/mesh.stl"), [1.0; 3]).unwrap_err();
    assert!(matches!(err, Error::Io { .. }) && err.to_string().contains("/nonexistent/dir/mesh.stl"), "{err}");
}

#[test]
fn fuzz_harness_passes_on_the_seeds() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/seeds/mesh");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let bytes = std::fs::read(entry.unwrap().path()).unwrap();
        fuzz_mesh::run(&bytes);
        n += 1;
    }
    assert!(n >= 4, "seeds in {}", dir.display());
}
