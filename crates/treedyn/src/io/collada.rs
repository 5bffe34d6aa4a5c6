//! COLLADA (`.dae`) meshes: the triangles that a file's visual scene instances, with their
//! vertices in metres in the file's world frame, for URDF `<collision>` meshes.
//!
//! Our own reader on `roxmltree` (the XML crate the core already uses): the crates.io COLLADA
//! readers were not a fit — `mesh-loader` 0.1 reads positions in `f32` and does not apply the
//! node transforms, and `dae-parser` 0.11 is some 11,000 lines with its own XML stack (minidom)
//! and chrono; a hull needs only positions, faces and node transforms.
//!
//! What is read, and how it matches trimesh (with pycollada) and assimp (in Pinocchio, through
//! coal):
//! - `<scene><instance_visual_scene url="#id">` names the visual scene; its `<node>`s are walked
//!   in document order, nested `<node>`s and `<instance_node url="#id">` (a node anywhere in the
//!   file, usually `<library_nodes>`) included. A node's transform is the product of its
//!   `<matrix>` (16 numbers, row-major), `<translate>` (x y z), `<rotate>` (axis x y z, angle in
//!   degrees) and `<scale>` (x y z) elements in document order, and a vertex of an
//!   `<instance_geometry url="#id">` goes through the transforms of its nodes, outermost last.
//!   `<lookat>` and `<skew>` are refused (no exporter of robot meshes writes them).
//! - A geometry's `<mesh>`: the `<float_array>` that its `<vertices>`'s `POSITION` input points
//!   to (through the `<source>`'s `<accessor>`: count, stride ≥ 3, offset; the first three
//!   values of each record are x y z), and its `<triangles>`, `<polylist>` (`<vcount>`) and
//!   `<polygons>` (one `<p>` per polygon; polygons are split into fans from their first corner),
//!   their `VERTEX` input's indices in `<p>`. `<lines>` and `<linestrips>` hold no faces and are
//!   ignored (as trimesh and coal do); `<tristrips>`, `<trifans>` and `<polygons>` with holes
//!   (`<ph>`) are refused, as are external references (`url="other.dae#id"`).
//! - Only the vertices that some face uses are kept, each once per instance: trimesh
//!   (`vertex[vertex_index]`) and assimp (which builds its meshes from the faces) both drop the
//!   others.
//! - Every number is parsed as a double and rounded to float32, and each transform element's
//!   matrix is rounded to float32, as pycollada and assimp hold them (and as the STL, OBJ and MSH
//!   readers of [`crate::io::mesh`] round vertices); the products and the transformed vertices
//!   are computed in double precision. (pycollada multiplies a node's several elements in
//!   float32: a node with more than one non-trivial element may differ from trimesh by ~1e-7 of
//!   its size; example-robot-data's files have at most one.)
//! - `<asset><unit meter="s">` (default 1) multiplies every vertex by `s`, as ROS's rviz and
//!   Gazebo do. trimesh and Pinocchio (coal's assimp loader) do not: trimesh only records it in
//!   its metadata, and coal leaves out assimp's root node transform, which is where assimp puts
//!   the unit. Every COLLADA collision mesh of example-robot-data has no `<unit>` or
//!   `meter="1"`, so they agree there.
//! - `<asset><up_axis>` is ignored: trimesh ignores it, and coal (Pinocchio), rviz and Gazebo
//!   leave out assimp's root transform, which holds the up-axis rotation, so a `Z_UP` and a
//!   `Y_UP` file with the same numbers give the same mesh in all of them.
//!
//! Every malformed file is an [`Error::Mesh`] naming the file, the line and the element. Files
//! over [`crate::io::mesh::MAX_FILE_BYTES`] are refused before they are read; array lengths are
//! checked against the numbers actually present (nothing is allocated from a count attribute),
//! the instanced vertices are bounded by [`MAX_INSTANCED_VERTICES`], the nodes visited by
//! [`MAX_NODE_VISITS`] and the nesting of nodes by [`MAX_NODE_DEPTH`].

use std::collections::HashMap;
use std::path::Path;

use roxmltree::Node;

use crate::error::{Error, Result};
use crate::io::mesh::{Mesh, MAX_COORDINATE, MAX_FILE_BYTES};
use crate::spatial::Vec3;

/// The most vertices the instanced geometries may hold in all (each vertex counted once per
/// instance): 2²⁴.
pub const MAX_INSTANCED_VERTICES: usize = 1 << 24;

/// The most scene nodes walked (nested and instanced nodes, each time it is instanced): 2²⁰.
pub const MAX_NODE_VISITS: usize = 1 << 20;

/// The deepest nesting of nodes (`<node>` in `<node>`, `<instance_node>`): 256.
pub const MAX_NODE_DEPTH: usize = 256;

/// Reads a COLLADA file (see the module doc) and scales it: vertex `k` becomes `scale ⊙ v_k` (m),
/// a mirroring scale reversing the faces' winding as [`crate::io::mesh::read_mesh`] does.
/// Errors: [`Error::Io`] when the file cannot be read, [`Error::Mesh`] when it is not a COLLADA
/// file this reader takes.
pub fn read_collada(path: &Path, scale: [f64; 3]) -> Result<Mesh> {
    let source = path.display().to_string();
    let io = |e: std::io::Error| Error::Io { path: source.clone(), message: e.to_string() };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > MAX_FILE_BYTES {
        return Err(err(&source, format!("the file has {len} bytes, more than the {MAX_FILE_BYTES} read")));
    }
    let bytes = std::fs::read(path).map_err(io)?;
    let mut mesh = parse_collada(&bytes, &source)?;
    mesh.transform([0.0; 3], [1.0, 0.0, 0.0, 0.0], scale)?;
    Ok(mesh)
}

/// Parses the bytes of a COLLADA file (`source` names it in errors) into the triangles its visual
/// scene instances: vertices (m, after the node transforms and `<unit meter>`) in the file's world
/// frame, only those a face uses, each once per instance; faces index them. See the module doc.
pub fn parse_collada(bytes: &[u8], source: &str) -> Result<Mesh> {
    if bytes.is_empty() {
        return Err(err(source, "the file is empty"));
    }
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        err(source, format!("line {line}: COLLADA that is not UTF-8 text"))
    })?;
    let doc = roxmltree::Document::parse(text).map_err(|e| match e {
        roxmltree::Error::DtdDetected => err(source, "a DOCTYPE declaration (DTD) is not supported: remove it, COLLADA needs none"),
        e => err(source, format!("line {}: not well-formed XML: {e}", e.pos().row)),
    })?;
    let mut reader = Reader { doc: &doc, source, ids: HashMap::new(), geometries: HashMap::new(), visits: 0, unit: 1.0, out: Mesh { source: source.to_string(), vertices: Vec::new(), faces: Vec::new() } };
    reader.read()?;
    Ok(reader.out)
}

fn err(source: &str, message: impl Into<String>) -> Error {
    Error::Mesh { source: source.to_string(), message: message.into() }
}

/// An affine map x ↦ a x + t.
#[derive(Clone, Copy)]
struct Affine {
    a: [[f64; 3]; 3],
    t: [f64; 3],
}

impl Affine {
    const IDENTITY: Affine = Affine { a: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], t: [0.0; 3] };

    /// self ∘ o: first o, then self.
    fn then_after(&self, o: &Affine) -> Affine {
        let mut r = Affine { a: [[0.0; 3]; 3], t: self.t };
        for i in 0..3 {
            for j in 0..3 {
                r.a[i][j] = (0..3).map(|k| self.a[i][k] * o.a[k][j]).sum();
                r.t[i] += self.a[i][j] * o.t[j];
            }
        }
        r
    }

    fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let mut r = self.t;
        for (i, ri) in r.iter_mut().enumerate() {
            *ri += self.a[i][0] * p[0] + self.a[i][1] * p[1] + self.a[i][2] * p[2];
        }
        r
    }

    /// Every entry rounded to float32 (how pycollada and assimp hold a transform element).
    fn rounded(mut self) -> Affine {
        for row in &mut self.a {
            for x in row.iter_mut() {
                *x = *x as f32 as f64;
            }
        }
        for x in &mut self.t {
            *x = *x as f32 as f64;
        }
        self
    }
}

/// The positions (float32-rounded) that a geometry's faces use, in order of first use, and its
/// triangles (indices into them).
struct Geometry {
    positions: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
}

struct Reader<'a, 'x> {
    doc: &'a roxmltree::Document<'x>,
    source: &'a str,
    ids: HashMap<&'a str, Node<'a, 'x>>,
    geometries: HashMap<&'a str, std::rc::Rc<Geometry>>,
    visits: usize,
    /// `<unit meter>`: applied to each vertex once placed by its nodes.
    unit: f64,
    out: Mesh,
}

fn children<'a, 'x>(n: Node<'a, 'x>, name: &'static str) -> impl Iterator<Item = Node<'a, 'x>> {
    n.children().filter(move |c| c.is_element() && c.tag_name().name() == name)
}

fn child<'a, 'x>(n: Node<'a, 'x>, name: &'static str) -> Option<Node<'a, 'x>> {
    children(n, name).next()
}

impl<'a, 'x> Reader<'a, 'x> {
    fn line(&self, n: Node) -> u32 {
        self.doc.text_pos_at(n.range().start).row
    }

    /// An error at element `n`: "line L: <tag id='…'>: message".
    fn at(&self, n: Node, message: impl std::fmt::Display) -> Error {
        let id = n.attribute("id").map_or(String::new(), |id| format!(" id='{id}'"));
        err(self.source, format!("line {}: <{}{id}>: {message}", self.line(n), n.tag_name().name()))
    }

    fn read(&mut self) -> Result<()> {
        let root = self.doc.root_element();
        if root.tag_name().name() != "COLLADA" {
            return Err(self.at(root, "not a COLLADA file: the root element must be <COLLADA>"));
        }
        for n in self.doc.descendants().filter(|n| n.is_element()) {
            if let Some(id) = n.attribute("id") {
                if let Some(first) = self.ids.insert(id, n) {
                    return Err(self.at(n, format!("the id '{id}' is also that of the <{}> on line {}", first.tag_name().name(), self.line(first))));
                }
            }
        }
        let unit = match child(root, "asset").and_then(|a| child(a, "unit")) {
            None => 1.0,
            Some(u) => match u.attribute("meter") {
                None => 1.0,
                Some(s) => match s.trim().parse::<f64>() {
                    Ok(x) if x.is_finite() && x > 0.0 => x,
                    _ => return Err(self.at(u, format!("meter='{s}' is not a positive finite number"))),
                },
            },
        };
        let scene = child(root, "scene").ok_or_else(|| self.at(root, "no <scene>: nothing is instanced (a <scene><instance_visual_scene url=\"#…\"/></scene> is needed)"))?;
        let inst = child(scene, "instance_visual_scene").ok_or_else(|| self.at(scene, "no <instance_visual_scene>: nothing is instanced"))?;
        let vs = self.target(inst, "visual_scene")?;
        self.unit = unit;
        let mut path = Vec::new();
        for n in children(vs, "node") {
            self.node(n, &Affine::IDENTITY, &mut path)?;
        }
        if self.out.faces.is_empty() {
            return Err(self.at(vs, "the visual scene instances no triangles (<triangles>, <polylist> or <polygons> of an <instance_geometry>)"));
        }
        Ok(())
    }

    /// The element a `url="#id"` attribute of `n` points to, which must be a `<tag>`.
    fn target(&self, n: Node<'a, 'x>, tag: &str) -> Result<Node<'a, 'x>> {
        self.reference(n, "url", tag)
    }

    fn reference(&self, n: Node<'a, 'x>, attr: &str, tag: &str) -> Result<Node<'a, 'x>> {
        let url = n.attribute(attr).ok_or_else(|| self.at(n, format!("no '{attr}'")))?;
        let id = url.strip_prefix('#').ok_or_else(|| {
            self.at(n, format!("{attr}='{url}' is not a reference into this file ('#id'): external references are not read"))
        })?;
        let t = *self.ids.get(id).ok_or_else(|| self.at(n, format!("{attr}='{url}': no element has the id '{id}'")))?;
        if t.tag_name().name() != tag {
            return Err(self.at(n, format!("{attr}='{url}' names a <{}> (line {}), not a <{tag}>", t.tag_name().name(), self.line(t))));
        }
        Ok(t)
    }

    /// Walks node `n` under the transform `parent`; `path` holds the nodes being walked (for
    /// cycles through `<instance_node>`).
    fn node(&mut self, n: Node<'a, 'x>, parent: &Affine, path: &mut Vec<Node<'a, 'x>>) -> Result<()> {
        self.visits += 1;
        if self.visits > MAX_NODE_VISITS {
            return Err(self.at(n, format!("more than {MAX_NODE_VISITS} nodes are walked (nested and instanced): refused")));
        }
        if path.len() >= MAX_NODE_DEPTH {
            return Err(self.at(n, format!("nodes nested (or instanced) more than {MAX_NODE_DEPTH} deep: refused")));
        }
        if path.contains(&n) {
            return Err(self.at(n, "cyclic <instance_node>: this node instances itself (through the nodes it holds)"));
        }
        path.push(n);
        let mut m = *parent;
        for c in n.children().filter(|c| c.is_element()) {
            let e = match c.tag_name().name() {
                "matrix" => {
                    let x = self.numbers(c, 16)?;
                    if x[12] != 0.0 || x[13] != 0.0 || x[14] != 0.0 || x[15] != 1.0 {
                        return Err(self.at(c, "not an affine transform: the last row must be 0 0 0 1"));
                    }
                    Affine { a: [[x[0], x[1], x[2]], [x[4], x[5], x[6]], [x[8], x[9], x[10]]], t: [x[3], x[7], x[11]] }
                }
                "translate" => {
                    let x = self.numbers(c, 3)?;
                    Affine { t: [x[0], x[1], x[2]], ..Affine::IDENTITY }
                }
                "scale" => {
                    let x = self.numbers(c, 3)?;
                    Affine { a: [[x[0], 0.0, 0.0], [0.0, x[1], 0.0], [0.0, 0.0, x[2]]], t: [0.0; 3] }
                }
                "rotate" => {
                    let x = self.numbers(c, 4)?;
                    let len = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
                    if len == 0.0 {
                        return Err(self.at(c, "the rotation axis is zero"));
                    }
                    let r = crate::spatial::Mat3::from_axis_angle(&Vec3::new(x[0] / len, x[1] / len, x[2] / len), x[3].to_radians());
                    Affine { a: r.0, t: [0.0; 3] }
                }
                "lookat" | "skew" => return Err(self.at(c, "this transform element is not read (matrix, translate, rotate and scale are)")),
                _ => continue,
            };
            m = m.then_after(&e.rounded());
        }
        for c in n.children().filter(|c| c.is_element()) {
            match c.tag_name().name() {
                "node" => self.node(c, &m, path)?,
                "instance_node" => {
                    let t = self.target(c, "node")?;
                    self.node(t, &m, path)?
                }
                "instance_geometry" => {
                    let g = self.target(c, "geometry")?;
                    self.instance(g, &m)?
                }
                _ => {}
            }
        }
        path.pop();
        Ok(())
    }

    /// Adds an instance of geometry `g` under transform `m`.
    fn instance(&mut self, g: Node<'a, 'x>, m: &Affine) -> Result<()> {
        let id = g.attribute("id").unwrap_or_default();
        let geometry = match self.geometries.get(id) {
            Some(x) => x.clone(),
            None => {
                let x = std::rc::Rc::new(self.geometry(g)?);
                self.geometries.insert(id, x.clone());
                x
            }
        };
        if self.out.vertices.len() + geometry.positions.len() > MAX_INSTANCED_VERTICES {
            return Err(self.at(g, format!("the instanced geometries hold more than {MAX_INSTANCED_VERTICES} vertices: refused")));
        }
        let base = self.out.vertices.len();
        for &q in &geometry.positions {
            let p = m.apply(q).map(|x| x * self.unit);
            if !p.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE) {
                return Err(self.at(g, format!("its vertex ({}, {}, {}) is at ({}, {}, {}) m once placed by its nodes: beyond ±2^30 or not finite", q[0], q[1], q[2], p[0], p[1], p[2])));
            }
            self.out.vertices.push(Vec3(p));
        }
        let flip = det3(&m.a) < 0.0;
        for t in &geometry.triangles {
            let f = [base + t[0], base + t[1], base + t[2]];
            self.out.faces.push(if flip { [f[0], f[2], f[1]] } else { f });
        }
        Ok(())
    }

    /// Exactly `n` float32-rounded finite numbers from the text of `e`.
    fn numbers(&self, e: Node, n: usize) -> Result<Vec<f64>> {
        let mut out = Vec::with_capacity(n);
        for w in e.text().unwrap_or("").split_ascii_whitespace() {
            if out.len() == n {
                return Err(self.at(e, format!("more than {n} numbers")));
            }
            out.push(self.number(e, w)?);
        }
        if out.len() != n {
            return Err(self.at(e, format!("{} numbers, expected {n}", out.len())));
        }
        Ok(out)
    }

    fn number(&self, e: Node, w: &str) -> Result<f64> {
        let x: f64 = w.parse().map_err(|_| self.at(e, format!("'{w}' is not a number")))?;
        let x = x as f32 as f64;
        if !x.is_finite() {
            return Err(self.at(e, format!("'{w}' is not finite (as a float32)")));
        }
        Ok(x)
    }

    /// A count attribute: a non-negative integer.
    fn count(&self, e: Node, attr: &str, default: Option<usize>) -> Result<usize> {
        match e.attribute(attr) {
            None => default.ok_or_else(|| self.at(e, format!("no '{attr}'"))),
            Some(s) => s.trim().parse::<usize>().map_err(|_| self.at(e, format!("{attr}='{s}' is not a non-negative integer"))),
        }
    }

    fn geometry(&self, g: Node<'a, 'x>) -> Result<Geometry> {
        let mesh = match g.children().find(|c| c.is_element() && c.tag_name().name() != "asset" && c.tag_name().name() != "extra") {
            Some(m) if m.tag_name().name() == "mesh" => m,
            Some(m) => return Err(self.at(m, "not read: only <mesh> geometry is (not <convex_mesh> or <spline>)")),
            None => return Err(self.at(g, "no <mesh>")),
        };
        let vertices = child(mesh, "vertices").ok_or_else(|| self.at(mesh, "no <vertices>"))?;
        let input = children(vertices, "input")
            .find(|i| i.attribute("semantic") == Some("POSITION"))
            .ok_or_else(|| self.at(vertices, "no <input semantic=\"POSITION\">"))?;
        let src = self.reference(input, "source", "source")?;
        let positions = self.positions(src)?;
        let vid = vertices.attribute("id").unwrap_or_default();
        let mut used_at = vec![usize::MAX; positions.len()];
        let mut used = Vec::new();
        let mut triangles = Vec::new();
        for prim in mesh.children().filter(|c| c.is_element()) {
            let kind = prim.tag_name().name();
            match kind {
                "triangles" | "polylist" | "polygons" => {}
                "lines" | "linestrips" | "vertices" | "source" | "extra" => continue,
                _ => return Err(self.at(prim, "not read (the faces read are <triangles>, <polylist> and <polygons>)")),
            }
            // the inputs: the VERTEX one's offset, and the number of indices per corner
            let mut stride = 0;
            let mut vertex = None;
            for i in children(prim, "input") {
                let offset = self.count(i, "offset", None)?;
                if offset >= 1 << 16 {
                    return Err(self.at(i, format!("offset='{offset}' is too large")));
                }
                stride = stride.max(offset + 1);
                if i.attribute("semantic") == Some("VERTEX") {
                    let s = i.attribute("source").unwrap_or("");
                    if s.strip_prefix('#') != Some(vid) {
                        return Err(self.at(i, format!("source='{s}' is not the mesh's <vertices id='{vid}'>")));
                    }
                    vertex = Some(offset);
                }
            }
            let vo = vertex.ok_or_else(|| self.at(prim, "no <input semantic=\"VERTEX\">"))?;
            if children(prim, "ph").next().is_some() {
                return Err(self.at(prim, "polygons with holes (<ph>) are not read"));
            }
            // each polygon: its corners' position indices
            let mut polygons: Vec<Vec<usize>> = Vec::new();
            let ps: Vec<Node> = children(prim, "p").collect();
            if kind != "polygons" && ps.len() > 1 {
                return Err(self.at(ps[1], format!("a second <p> in <{kind}>")));
            }
            let corners = |p: Node| -> Result<Vec<usize>> {
                let mut idx = Vec::new();
                for (k, w) in p.text().unwrap_or("").split_ascii_whitespace().enumerate() {
                    if k % stride != vo {
                        if w.parse::<u64>().is_err() {
                            return Err(self.at(p, format!("'{w}' is not an index (a non-negative integer)")));
                        }
                        continue;
                    }
                    let i: usize = w.parse().map_err(|_| self.at(p, format!("'{w}' is not an index (a non-negative integer)")))?;
                    if i >= positions.len() {
                        return Err(self.at(p, format!("vertex index {i} is out of range: the positions hold {}", positions.len())));
                    }
                    idx.push(i);
                }
                let n = p.text().unwrap_or("").split_ascii_whitespace().count();
                if n % stride != 0 {
                    return Err(self.at(p, format!("{n} indices, not a multiple of the {stride} per corner")));
                }
                Ok(idx)
            };
            match kind {
                "triangles" => {
                    let idx = match ps.first() {
                        Some(&p) => corners(p)?,
                        None => Vec::new(),
                    };
                    if idx.len() % 3 != 0 {
                        return Err(self.at(ps[0], format!("{} corners, not a multiple of 3", idx.len())));
                    }
                    let count = self.count(prim, "count", Some(idx.len() / 3))?;
                    if count != idx.len() / 3 {
                        return Err(self.at(prim, format!("count='{count}' but <p> holds {} triangles", idx.len() / 3)));
                    }
                    polygons.extend(idx.chunks(3).map(|c| c.to_vec()));
                }
                "polylist" => {
                    let idx = match ps.first() {
                        Some(&p) => corners(p)?,
                        None => Vec::new(),
                    };
                    let vc = child(prim, "vcount");
                    let mut at = 0;
                    let mut n_poly = 0;
                    if let Some(vc) = vc {
                        for w in vc.text().unwrap_or("").split_ascii_whitespace() {
                            let k: usize = w.parse().map_err(|_| self.at(vc, format!("'{w}' is not a count (a non-negative integer)")))?;
                            if k > idx.len() - at {
                                return Err(self.at(vc, format!("the counts need more than the {} corners of <p>", idx.len())));
                            }
                            polygons.push(idx[at..at + k].to_vec());
                            at += k;
                            n_poly += 1;
                        }
                    }
                    if at != idx.len() {
                        return Err(self.at(vc.unwrap_or(prim), format!("the counts add up to {at} corners, <p> holds {}", idx.len())));
                    }
                    let count = self.count(prim, "count", Some(n_poly))?;
                    if count != n_poly {
                        return Err(self.at(prim, format!("count='{count}' but <vcount> holds {n_poly} polygons")));
                    }
                }
                _ => {
                    for &p in &ps {
                        polygons.push(corners(p)?);
                    }
                }
            }
            for poly in polygons.into_iter().filter(|p| p.len() >= 3) {
                for &i in &poly {
                    if used_at[i] == usize::MAX {
                        used_at[i] = used.len();
                        used.push(i);
                    }
                }
                for j in 1..poly.len().saturating_sub(1) {
                    triangles.push([used_at[poly[0]], used_at[poly[j]], used_at[poly[j + 1]]]);
                }
            }
        }
        // the triangles index the used positions, kept in order of first use
        Ok(Geometry { positions: used.iter().map(|&i| positions[i]).collect(), triangles })
    }

    /// The positions of a `<source>`: its `<float_array>` read through its accessor.
    fn positions(&self, src: Node<'a, 'x>) -> Result<Vec<[f64; 3]>> {
        let fa = child(src, "float_array").ok_or_else(|| self.at(src, "no <float_array>"))?;
        let mut values = Vec::new();
        for w in fa.text().unwrap_or("").split_ascii_whitespace() {
            values.push(self.number(fa, w)?);
        }
        let count = self.count(fa, "count", Some(values.len()))?;
        if count != values.len() {
            return Err(self.at(fa, format!("count='{count}' but it holds {} numbers", values.len())));
        }
        let acc = child(src, "technique_common")
            .and_then(|t| child(t, "accessor"))
            .ok_or_else(|| self.at(src, "no <technique_common><accessor>"))?;
        if acc.attribute("source").map(|s| s.trim_start_matches('#')) != fa.attribute("id") || fa.attribute("id").is_none() {
            return Err(self.at(acc, format!("source='{}' is not the <float_array> of its <source>", acc.attribute("source").unwrap_or(""))));
        }
        let n = self.count(acc, "count", None)?;
        let stride = self.count(acc, "stride", Some(1))?;
        let offset = self.count(acc, "offset", Some(0))?;
        if stride < 3 {
            return Err(self.at(acc, format!("stride='{stride}': positions need at least 3 values (x y z) per vertex")));
        }
        let need = if n == 0 { Some(0) } else { (n - 1).checked_mul(stride).and_then(|x| x.checked_add(offset.checked_add(3)?)) };
        if need.map_or(true, |need| need > values.len()) {
            let need = need.map_or("more than 2^64".to_string(), |x| x.to_string());
            return Err(self.at(acc, format!("count='{n}' stride='{stride}' offset='{offset}' need {need} numbers, the <float_array> holds {}", values.len())));
        }
        Ok((0..n).map(|k| {
            let at = offset + k * stride;
            [values[at], values[at + 1], values[at + 2]]
        }).collect())
    }
}

fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}
