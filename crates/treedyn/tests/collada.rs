//! The COLLADA reader (`treedyn::io::collada`) on small files written here: a box in centimetres
//! under nested node transforms and `<unit meter="0.01">` gives exactly its corners in metres
//! (closed form), the faces stay outward (the signed volume of the read mesh is the box's,
//! mirrored instances included), `<polylist>`, `<polygons>`, `<instance_node>`, shared geometries
//! and unused vertices; a malformed-file suite asserting each error message (file, line,
//! element); and the fuzz harness on the suite (on the seeds: tests/fuzz_regressions.rs). (trimesh is the reference of
//! tests/test_collision_meshes.py, on example-robot-data's .dae files.)

#[path = "fuzz_harness/collada.rs"]
mod fuzz_collada;

use std::path::PathBuf;

use treedyn::io::collada::{parse_collada, read_collada};
use treedyn::io::mesh::{convex_hull_vertices, mass_properties, InertiaMode};
use treedyn::{Error, Mat3, Vec3};

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("treedyn_collada_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Corners k = x + 2y + 4z of [0,a]×[0,b]×[0,c] and an extra point no face uses, as a
/// `<float_array>` text, and the box's 12 outward triangles as `<p>` text.
fn box_arrays(a: f64, b: f64, c: f64) -> (String, String) {
    let mut pos: Vec<String> = (0..8)
        .map(|k| format!("{} {} {}", if k & 1 != 0 { a } else { 0.0 }, if k & 2 != 0 { b } else { 0.0 }, if k & 4 != 0 { c } else { 0.0 }))
        .collect();
    pos.push("100 100 100".into());
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let p: Vec<String> = quads.iter().flat_map(|q| [q[0], q[1], q[2], q[0], q[2], q[3]]).map(|i| i.to_string()).collect();
    (pos.join(" "), p.join(" "))
}

/// A file with one box geometry `box` (9 positions, 12 triangles) and the scene `nodes`.
fn file(unit: &str, nodes: &str, extra: &str) -> String {
    let (pos, p) = box_arrays(10.0, 20.0, 30.0);
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>{unit}<up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="box" name="box"><mesh>
      <source id="box-pos"><float_array id="box-pos-array" count="27">{pos}</float_array>
        <technique_common><accessor source="#box-pos-array" count="9" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="box-vtx"><input semantic="POSITION" source="#box-pos"/></vertices>
      <triangles count="12"><input semantic="VERTEX" source="#box-vtx" offset="0"/><input semantic="NORMAL" source="#box-pos" offset="1"/><p>{}</p></triangles>
    </mesh></geometry>
    {extra}
  </library_geometries>
  <library_visual_scenes><visual_scene id="Scene">{nodes}</visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>"##,
        // each corner's VERTEX index, then a NORMAL index (ignored)
        p.split(' ').map(|i| format!("{i} 0")).collect::<Vec<_>>().join(" ")
    )
}

const UNIT_CM: &str = r##"<unit name="centimeter" meter="0.01"/>"##;

#[test]
fn a_box_in_centimetres_under_node_transforms_gives_exactly_its_corners_in_metres() {
    // outer node: translate (1, 2, 3) cm; inner: a matrix turning x -> y, y -> -x (exact
    // entries), then scale (2, 1, 1): p_world = 0.01 (t + R S p)
    let nodes = r##"<node id="outer"><translate>1 2 3</translate>
        <node id="inner"><matrix>0 -1 0 0  1 0 0 0  0 0 1 0  0 0 0 1</matrix><scale>2 1 1</scale>
          <instance_geometry url="#box"/></node></node>"##;
    let text = file(UNIT_CM, nodes, "");
    let path = tmp("box.dae", text.as_bytes());
    let mesh = read_collada(&path, [1.0; 3]).unwrap();
    assert_eq!(mesh.source, path.display().to_string());
    // the 8 corners once each (the point no face uses is left out, as trimesh and assimp do)
    assert_eq!(mesh.vertices.len(), 8);
    assert_eq!(mesh.faces.len(), 12);
    let mut want: Vec<Vec3> = (0..8)
        .map(|k| {
            let (x, y, z) = (if k & 1 != 0 { 20.0 } else { 0.0 }, if k & 2 != 0 { 20.0 } else { 0.0 }, if k & 4 != 0 { 30.0 } else { 0.0 });
            // R (x, y, z) = (-y, x, z)
            Vec3::new((1.0 - y) * 0.01, (2.0 + x) * 0.01, (3.0 + z) * 0.01)
        })
        .collect();
    let key = |v: &Vec3| (v.0[2].to_bits(), v.0[1].to_bits(), v.0[0].to_bits());
    let mut got = mesh.vertices.clone();
    got.sort_by_key(key);
    want.sort_by_key(key);
    assert_eq!(got, want);
    // the hull's vertices are those corners, exactly
    let mut hull = convex_hull_vertices(&mesh.vertices, &mesh.source).unwrap();
    hull.sort_by_key(key);
    assert_eq!(hull, want);
    // faces outward: the signed volume is the box's (0.2 x 0.2 x 0.3 m)
    let v = mass_properties(&mesh, InertiaMode::Exact).unwrap().measure;
    assert!((v - 0.2 * 0.2 * 0.3).abs() < 1e-15, "{v}");
    // the URDF scale applies on top, a mirror keeps the faces outward
    let m2 = read_collada(&path, [1.0, -1.0, 2.0]).unwrap();
    assert!(m2.vertices.iter().zip(&mesh.vertices).all(|(a, b)| *a == Vec3::new(b.0[0], -b.0[1], 2.0 * b.0[2])));
    let v2 = mass_properties(&m2, InertiaMode::Exact).unwrap().measure;
    assert!((v2 - 2.0 * v).abs() < 1e-15, "{v2}");
    // no <unit>: centimetres read as metres; up_axis does not matter (Y_UP: the same numbers)
    let plain = parse_collada(file("", nodes, "").as_bytes(), "plain").unwrap();
    assert!(plain.vertices.iter().zip(&mesh.vertices).all(|(a, b)| (*a * 0.01 - *b).norm() < 1e-15));
    let y_up = parse_collada(file(UNIT_CM, nodes, "").replace("Z_UP", "Y_UP").as_bytes(), "y").unwrap();
    assert_eq!(y_up.vertices, mesh.vertices);
}

#[test]
fn rotate_translate_and_scale_compose_in_document_order() {
    // <rotate> 30 degrees about (1, 1, 0), then <translate>, then a mirroring <scale>, applied to
    // the box in that order from the right: p = R (T (S p))
    let nodes = r##"<node><rotate>1 1 0 30</rotate><translate>0.5 0 -1</translate><scale>1 -2 1</scale><instance_geometry url="#box"/></node>"##;
    let mesh = parse_collada(file("", nodes, "").as_bytes(), "r").unwrap();
    let axis = Vec3::new(1.0, 1.0, 0.0) * (1.0 / 2f64.sqrt());
    let r = Mat3::from_axis_angle(&axis, 30f64.to_radians());
    let (pos, _) = box_arrays(10.0, 20.0, 30.0);
    let x: Vec<f64> = pos.split(' ').map(|w| w.parse().unwrap()).collect();
    for (k, v) in mesh.vertices.iter().enumerate() {
        // the used positions in order of first use: find which corner this is
        let want: Vec<Vec3> = (0..8).map(|i| r.mul_vec(&(Vec3::new(x[3 * i], -2.0 * x[3 * i + 1], x[3 * i + 2]) + Vec3::new(0.5, 0.0, -1.0)))).collect();
        // the rotation matrix is held in float32: 1e-7 of the size
        assert!(want.iter().any(|w| (*w - *v).norm() < 1e-7 * 40.0), "vertex {k}: {v:?}");
    }
    // mirrored by the scale: faces still outward
    let vol = mass_properties(&mesh, InertiaMode::Exact).unwrap().measure;
    assert!((vol - 2.0 * 6000.0).abs() < 1e-6 * 12000.0, "{vol}");
}

#[test]
fn polylist_polygons_instance_node_and_shared_geometry() {
    // the same box as quads in a <polylist> (and a pentagon-free check of <polygons>), one
    // <lines> (ignored), instanced twice through a library node
    let (pos, _) = box_arrays(1.0, 2.0, 3.0);
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let p: Vec<String> = quads.iter().flatten().map(|i| i.to_string()).collect();
    let geom = |id: &str, prim: &str| {
        format!(
            r##"<geometry id="{id}"><mesh><source id="{id}-s"><float_array id="{id}-a" count="27">{pos}</float_array>
            <technique_common><accessor source="#{id}-a" count="9" stride="3"/></technique_common></source>
            <vertices id="{id}-v"><input semantic="POSITION" source="#{id}-s"/></vertices>
            <lines count="1"><input semantic="VERTEX" source="#{id}-v" offset="0"/><p>0 8</p></lines>{prim}</mesh></geometry>"##
        )
    };
    let polylist = format!(r##"<polylist count="6"><input semantic="VERTEX" source="#pl-v" offset="0"/><vcount>4 4 4 4 4 4</vcount><p>{}</p></polylist>"##, p.join(" "));
    let polygons = format!(
        r##"<polygons count="6"><input semantic="VERTEX" source="#pg-v" offset="0"/>{}</polygons>"##,
        quads.iter().map(|q| format!("<p>{} {} {} {}</p>", q[0], q[1], q[2], q[3])).collect::<String>()
    );
    let extra = geom("pl", &polylist) + &geom("pg", &polygons);
    let nodes = r##"<node><instance_node url="#lib"/><node><translate>10 0 0</translate><instance_node url="#lib"/></node>
        <node><translate>0 10 0</translate><instance_geometry url="#pg"/></node></node>"##;
    let text = file("", nodes, &extra).replace(
        "<library_visual_scenes>",
        r##"<library_nodes><node id="lib"><instance_geometry url="#pl"/></node></library_nodes><library_visual_scenes>"##,
    );
    let mesh = parse_collada(text.as_bytes(), "p").unwrap();
    // two instances of the polylist box and one of the polygons box, 8 corners each (the line's
    // end point 8 is used by no face), 12 triangles each
    assert_eq!(mesh.vertices.len(), 24);
    assert_eq!(mesh.faces.len(), 36);
    let vol = mass_properties(&mesh, InertiaMode::Exact).unwrap().measure;
    assert!((vol - 18.0).abs() < 1e-12, "{vol}");
    let mx = mesh.vertices.iter().fold(Vec3::ZERO, |m, v| Vec3::new(m.0[0].max(v.0[0]), m.0[1].max(v.0[1]), m.0[2].max(v.0[2])));
    assert_eq!(mx, Vec3::new(11.0, 12.0, 3.0));
}

/// One malformed file each: (name, text, expected part of the message).
fn malformed_cases() -> Vec<(String, Vec<u8>, String)> {
    let node = r##"<node><instance_geometry url="#box"/></node>"##;
    let good = file("", node, "");
    let sub = |from: &str, to: &str| -> Vec<u8> {
        assert!(good.contains(from), "{from}");
        good.replacen(from, to, 1).into_bytes()
    };
    let scene = |nodes: &str| file("", nodes, "").into_bytes();
    let deep = format!("{}<instance_geometry url=\"#box\"/>{}", "<node>".repeat(300), "</node>".repeat(300));
    // a chain of library nodes, each instancing the next twice: 2^30 visits if walked
    let chain: String = (0..30).map(|k| format!(r##"<node id="n{k}"><instance_node url="#n{}"/><instance_node url="#n{}"/></node>"##, k + 1, k + 1)).collect::<String>()
        + r##"<node id="n30"/>"##;
    let dag = file("", r##"<node><instance_node url="#n0"/></node>"##, "")
        .replace("<library_visual_scenes>", &format!("<library_nodes>{chain}</library_nodes><library_visual_scenes>"))
        .into_bytes();
    let cyclic = file("", r##"<node id="a"><node id="b"><instance_node url="#a"/></node></node>"##, "").into_bytes();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("empty.dae", Vec::new(), "the file is empty"),
        ("latin1.dae", b"<?xml version=\"1.0\"?>\n<!-- caf\xe9 -->\n<COLLADA/>".to_vec(), "line 2: COLLADA that is not UTF-8 text"),
        ("xml.dae", sub("</COLLADA>", "</COLLADA"), "not well-formed XML"),
        ("dtd.dae", format!("<!DOCTYPE x [<!ENTITY a \"aa\">]>{}", &good[good.find("<COLLADA").unwrap()..]).into_bytes(), "a DOCTYPE declaration (DTD) is not supported"),
        ("root.dae", b"<mesh/>".to_vec(), "line 1: <mesh>: not a COLLADA file"),
        ("no_scene.dae", sub(r##"<scene><instance_visual_scene url="#Scene"/></scene>"##, ""), "no <scene>: nothing is instanced"),
        ("no_instance.dae", sub(r##"<instance_visual_scene url="#Scene"/>"##, ""), "<scene>: no <instance_visual_scene>"),
        ("missing_scene.dae", sub(r##"url="#Scene""##, r##"url="#Gone""##), "<instance_visual_scene>: url='#Gone': no element has the id 'Gone'"),
        ("missing_geometry.dae", sub(r##"url="#box""##, r##"url="#gone""##), "<instance_geometry>: url='#gone': no element has the id 'gone'"),
        ("wrong_kind.dae", sub(r##"url="#box""##, r##"url="#box-pos""##), "url='#box-pos' names a <source> (line 6), not a <geometry>"),
        ("external.dae", sub(r##"url="#box""##, r##"url="other.dae#box""##), "url='other.dae#box' is not a reference into this file"),
        ("no_url.dae", sub(r##" url="#box""##, ""), "<instance_geometry>: no 'url'"),
        ("cyclic.dae", cyclic, "<node id='a'>: cyclic <instance_node>"),
        ("deep.dae", scene(&deep), "nodes nested (or instanced) more than 256 deep"),
        ("dag.dae", dag, "more than 1048576 nodes are walked"),
        ("duplicate_id.dae", sub(r##"<vertices id="box-vtx">"##, r##"<vertices id="box-pos">"##), "<vertices id='box-pos'>: the id 'box-pos' is also that of the <source> on line 6"),
        ("no_float_array.dae", sub(r##"<float_array id="box-pos-array" count="27">"##, r##"<int_array id="box-pos-array" count="27">"##).replace_str("</float_array>", "</int_array>"), "line 6: <source id='box-pos'>: no <float_array>"),
        ("count.dae", sub(r##"count="27""##, r##"count="28""##), "line 6: <float_array id='box-pos-array'>: count='28' but it holds 27 numbers"),
        ("huge_array_count.dae", sub(r##"count="27""##, r##"count="99999999999999999999""##), "count='99999999999999999999' is not a non-negative integer"),
        ("huge_count.dae", sub(r##"count="9" stride="3""##, r##"count="9223372036854775807" stride="3""##), "count='9223372036854775807' stride='3' offset='0' need more than 2^64 numbers, the <float_array> holds 27"),
        ("short.dae", sub(r##"count="9" stride="3""##, r##"count="10" stride="3""##), "need 30 numbers, the <float_array> holds 27"),
        ("stride.dae", sub(r##"stride="3""##, r##"stride="2""##), "stride='2': positions need at least 3 values"),
        ("accessor.dae", sub(r##"<accessor source="#box-pos-array""##, r##"<accessor source="#elsewhere""##), "<accessor>: source='#elsewhere' is not the <float_array> of its <source>"),
        ("no_accessor.dae", sub(r##"<accessor source="#box-pos-array" count="9" stride="3">"##, "<x>").replace_str("</accessor>", "</x>"), "<source id='box-pos'>: no <technique_common><accessor>"),
        ("bad_number.dae", sub(">0 0 0 10 0 0", ">0 zero 0 10 0 0"), "<float_array id='box-pos-array'>: 'zero' is not a number"),
        ("nan.dae", sub(">0 0 0 10 0 0", ">0 NaN 0 10 0 0"), "'NaN' is not finite"),
        ("overflow.dae", sub(">0 0 0 10 0 0", ">0 1e39 0 10 0 0"), "'1e39' is not finite (as a float32)"),
        ("far.dae", scene(r##"<node><scale>1e30 1 1</scale><instance_geometry url="#box"/></node>"##), "once placed by its nodes: beyond ±2^30 or not finite"),
        ("no_vertices.dae", sub(r##"<vertices id="box-vtx"><input semantic="POSITION" source="#box-pos"/></vertices>"##, ""), "<mesh>: no <vertices>"),
        ("no_position.dae", sub(r##"semantic="POSITION""##, r##"semantic="NORMAL""##), "<vertices id='box-vtx'>: no <input semantic=\"POSITION\">"),
        ("vertex_source.dae", sub(r##"semantic="VERTEX" source="#box-vtx""##, r##"semantic="VERTEX" source="#box-pos""##), "<input>: source='#box-pos' is not the mesh's <vertices id='box-vtx'>"),
        ("no_vertex.dae", sub(r##"semantic="VERTEX""##, r##"semantic="COLOR""##), "<triangles>: no <input semantic=\"VERTEX\">"),
        ("no_offset.dae", sub(r##" offset="1""##, ""), "<input>: no 'offset'"),
        ("index.dae", sub("<p>0 0", "<p>9 0"), "<p>: vertex index 9 is out of range: the positions hold 9"),
        ("negative.dae", sub("<p>0 0", "<p>-1 0"), "<p>: '-1' is not an index"),
        ("odd.dae", sub("<p>0 0", "<p>0 0 0"), "<p>: 73 indices, not a multiple of the 2 per corner"),
        ("corners.dae", sub("<p>0 0", "<p>0 0 0 0"), "<p>: 37 corners, not a multiple of 3"),
        ("tri_count.dae", sub(r##"<triangles count="12">"##, r##"<triangles count="13">"##), "<triangles>: count='13' but <p> holds 12 triangles"),
        ("tristrips.dae", sub("<triangles ", "<tristrips ").replace_str("</triangles>", "</tristrips>"), "<tristrips>: not read (the faces read are <triangles>, <polylist> and <polygons>)"),
        ("convex.dae", sub("<mesh>", "<convex_mesh convex_hull_of=\"#x\"/><mesh>"), "<convex_mesh>: not read: only <mesh> geometry is"),
        ("matrix.dae", scene(r##"<node><matrix>1 0 0 0 0 1 0 0 0 0 1 0</matrix><instance_geometry url="#box"/></node>"##), "<matrix>: 12 numbers, expected 16"),
        ("projective.dae", scene(r##"<node><matrix>1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1</matrix><instance_geometry url="#box"/></node>"##), "<matrix>: not an affine transform"),
        ("rotate.dae", scene(r##"<node><rotate>0 0 0 90</rotate><instance_geometry url="#box"/></node>"##), "<rotate>: the rotation axis is zero"),
        ("translate.dae", scene(r##"<node><translate>1 2 3 4</translate><instance_geometry url="#box"/></node>"##), "<translate>: more than 3 numbers"),
        ("lookat.dae", scene(r##"<node><lookat>0 0 1 0 0 0 0 1 0</lookat><instance_geometry url="#box"/></node>"##), "<lookat>: this transform element is not read"),
        ("unit.dae", file(r##"<unit meter="-1"/>"##, node, "").into_bytes(), "<unit>: meter='-1' is not a positive finite number"),
        ("nothing.dae", scene("<node/>"), "<visual_scene id='Scene'>: the visual scene instances no triangles"),
    ];
    cases.into_iter().map(|(n, b, w)| (n.to_string(), b, w.to_string())).collect()
}

trait ReplaceStr {
    fn replace_str(self, from: &str, to: &str) -> Vec<u8>;
}
impl ReplaceStr for Vec<u8> {
    fn replace_str(self, from: &str, to: &str) -> Vec<u8> {
        String::from_utf8(self).unwrap().replacen(from, to, 1).into_bytes()
    }
}

#[test]
fn malformed_files_give_clear_errors() {
    // the good file of the suite reads
    assert_eq!(parse_collada(file("", r##"<node><instance_geometry url="#box"/></node>"##, "").as_bytes(), "good").unwrap().vertices.len(), 8);
    for (name, bytes, want) in malformed_cases() {
        let path = tmp(&name, &bytes);
        let t = std::time::Instant::now();
        let err = read_collada(&path, [1.0; 3]).unwrap_err();
        assert!(t.elapsed().as_secs_f64() < 5.0, "{name}: took {:?}", t.elapsed());
        assert!(matches!(err, Error::Mesh { .. }), "{name}: {err:?}");
        let text = err.to_string();
        assert!(text.starts_with(&path.display().to_string()), "{name}: the message does not name the file: {text}");
        assert!(text.contains(&want), "{name}: '{text}' lacks '{want}'");
        // the fuzz harness's checks hold on it
        fuzz_collada::run(&bytes);
    }
    let err = read_collada(std::path::Path::new("/nonexistent/dir/mesh.dae"), [1.0; 3]).unwrap_err();
    assert!(matches!(err, Error::Io { .. }) && err.to_string().contains("/nonexistent/dir/mesh.dae"), "{err}");
}
