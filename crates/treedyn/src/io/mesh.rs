//! Triangle meshes from files (binary and ASCII STL, Wavefront OBJ, MuJoCo's binary MSH), and
//! their volume, centre of mass and inertia computed as MuJoCo's compiler computes them for a
//! mesh geom (`user_mesh.cc`, checked against the pip `mujoco` 4.1.0 wheel).
//!
//! What MuJoCo does, and so what this module does:
//! - every vertex coordinate is rounded to float32 when read (STL and MSH store float32; OBJ text
//!   is parsed as a double and then rounded), and the reference frame (`refpos`, `refquat`) and
//!   `scale` are then applied in double precision ([`Mesh::transform`]);
//! - the volume integrals (divergence theorem over the faces, one tetrahedron per face with its
//!   apex at the area-weighted centroid of the faces) run in double precision; the inertia about
//!   the centre of mass is diagonalised by MuJoCo's own Jacobi iteration, which also fixes the
//!   principal axes' order (moments decreasing) and signs;
//! - MuJoCo re-centres the mesh on its centre of mass and principal axes: a mesh geom's frame in
//!   its body is the geom's pose composed with [`MeshInertia::frame`].
//!
//! Inertia modes ([`InertiaMode`]): `legacy` (MuJoCo's default: each face's tetrahedron counted
//! with a positive volume, which overcounts non-convex shapes), `exact` (signed volumes, so any
//! closed, consistently oriented mesh is exact), `convex` (the convex hull's volume) and `shell`
//! (the surface carries the mass: area instead of volume).
//!
//! Every malformed file is an [`Error::Mesh`] naming the file and what is wrong (with the line for
//! text formats, the triangle or byte count for binary ones). Sizes read from binary headers are
//! checked against the file's length before anything is allocated, and files over
//! [`MAX_FILE_BYTES`] are refused.

use std::collections::HashMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::spatial::{Inertia, Mat3, Transform, Vec3};

/// The largest mesh file read (1 GiB): larger files are refused before they are read.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// The largest vertex coordinate accepted in a file, in absolute value (2³⁰, MuJoCo's STL bound).
pub const MAX_COORDINATE: f64 = 1_073_741_824.0;

/// MuJoCo's `mjMINVAL`: areas and volumes below it count as zero.
const MIN_VAL: f64 = 1e-15;
/// MuJoCo's `mjEPS`.
const EPS: f64 = 1e-14;
/// The Jacobi eigen-solver's tolerances, relative to the matrix's largest diagonal entry: an
/// off-diagonal entry below `JACOBI_TOL` ends the iteration; eigenvalues closer than `EIG_EPS`
/// keep their order.
const JACOBI_TOL: f64 = 1e-7;
const EIG_EPS: f64 = 1e-12;

/// A triangle mesh: vertices and triangles (indices into `vertices`, counter-clockwise seen from
/// outside for a correctly oriented closed mesh).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    /// Where the mesh came from (the file name), for error messages.
    pub source: String,
    /// Vertex positions (m once scaled), in the mesh's coordinates.
    pub vertices: Vec<Vec3>,
    /// Triangles, each three indices into `vertices`. May be empty: the mass properties then use
    /// the convex hull of the vertices, as MuJoCo does.
    pub faces: Vec<[usize; 3]>,
}

/// The file formats read by [`parse_mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// STL, binary or ASCII (told apart by the file's size and first word).
    Stl,
    /// Wavefront OBJ (`v` and `f` lines).
    Obj,
    /// MuJoCo's binary MSH.
    Msh,
}

impl MeshFormat {
    /// The format of a file from its extension (`.stl`, `.obj`, `.msh`, any case), or `None`.
    pub fn from_path(path: &Path) -> Option<MeshFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "stl" => Some(MeshFormat::Stl),
            "obj" => Some(MeshFormat::Obj),
            "msh" => Some(MeshFormat::Msh),
            _ => None,
        }
    }
}

/// How MuJoCo computes a mesh's mass distribution (MJCF `<mesh inertia="...">`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum InertiaMode {
    /// MuJoCo's default: every face's tetrahedron counts with a positive volume (exact for convex
    /// meshes, an overcount for non-convex ones).
    #[default]
    Legacy,
    /// Signed tetrahedron volumes: exact for any closed, consistently oriented mesh; a mesh with
    /// inconsistently oriented faces is refused.
    Exact,
    /// The volume of the convex hull of the vertices.
    Convex,
    /// The mass lies on the surface (MJCF `inertia="shell"`): area instead of volume.
    Shell,
}

impl std::str::FromStr for InertiaMode {
    type Err = Error;
    /// `"legacy"`, `"exact"`, `"convex"` or `"shell"` (MJCF's keywords).
    fn from_str(s: &str) -> Result<InertiaMode> {
        match s {
            "legacy" => Ok(InertiaMode::Legacy),
            "exact" => Ok(InertiaMode::Exact),
            "convex" => Ok(InertiaMode::Convex),
            "shell" => Ok(InertiaMode::Shell),
            _ => Err(Error::InvalidArgument {
                argument: "inertia".into(),
                message: format!("unknown mesh inertia mode '{s}': expected legacy, exact, convex or shell"),
            }),
        }
    }
}

/// The mass properties of a mesh per unit density, as MuJoCo computes them, in the mesh's
/// coordinates (after [`Mesh::transform`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshInertia {
    /// The mode they were computed in.
    pub mode: InertiaMode,
    /// Volume (m³), or area (m²) for [`InertiaMode::Shell`]: mass = density × measure.
    pub measure: f64,
    /// Centre of mass (m) in mesh coordinates.
    pub com: Vec3,
    /// Orientation of the principal axes in mesh coordinates, as MuJoCo's unit quaternion
    /// (w, x, y, z): MuJoCo's `mesh_quat`.
    pub quat: [f64; 4],
    /// The same orientation as a rotation matrix: its columns are the principal axes in mesh
    /// coordinates.
    pub rotation: Mat3,
    /// Principal moments of inertia about the centre of mass per unit density (m⁵, m⁴ for a
    /// shell), along the columns of `rotation`, in MuJoCo's order (decreasing).
    pub principal: Vec3,
}

impl MeshInertia {
    /// The placement of the mesh's principal frame (origin at the centre of mass, axes the
    /// principal axes) in mesh coordinates. MuJoCo moves a mesh geom there: the geom's frame in
    /// its body is `geom_pose.compose(&self.frame())`.
    pub fn frame(&self) -> Transform {
        Transform::new(self.rotation, self.com)
    }

    /// Mass (kg) for a density (kg/m³, kg/m² for a shell): `density × measure`.
    pub fn mass(&self, density: f64) -> f64 {
        density * self.measure
    }

    /// Principal moments (kg·m²) about the centre of mass, along the principal axes, for a total
    /// `mass` (kg), computed as MuJoCo computes a mesh geom's inertia (through the sides of the
    /// box of equal inertia); `mass / measure` times [`MeshInertia::principal`] up to rounding.
    pub fn principal_inertia(&self, mass: f64) -> Vec3 {
        let e = &self.principal.0;
        // half sides of the box of equal inertia (a moment violating the triangle inequality by
        // rounding gives a zero side)
        let side = |a: f64, b: f64, c: f64| 0.5 * (6.0 * (b + c - a) / self.measure).max(0.0).sqrt();
        let b = [side(e[0], e[1], e[2]), side(e[1], e[0], e[2]), side(e[2], e[0], e[1])];
        Vec3::new(
            mass * (b[1] * b[1] + b[2] * b[2]) / 3.0,
            mass * (b[0] * b[0] + b[2] * b[2]) / 3.0,
            mass * (b[0] * b[0] + b[1] * b[1]) / 3.0,
        )
    }

    /// The spatial inertia for a density (kg/m³, kg/m² for a shell) in mesh coordinates (about
    /// the mesh's origin, not its centre of mass).
    pub fn inertia(&self, density: f64) -> Inertia {
        let mass = self.mass(density);
        let p = self.principal_inertia(mass);
        let r = &self.rotation;
        let i_c = r.mul_mat(&diag3(p)).mul_mat_tr(r);
        Inertia::from_mass_com_inertia(mass, self.com, i_c)
    }
}

fn diag3(d: Vec3) -> Mat3 {
    Mat3([[d.0[0], 0.0, 0.0], [0.0, d.0[1], 0.0], [0.0, 0.0, d.0[2]]])
}

fn mesh_error(source: &str, message: impl Into<String>) -> Error {
    Error::Mesh { source: source.to_string(), message: message.into() }
}

// ------------------------------------------------------------------------------------------------
// Reading

/// Reads a mesh file (format from the extension, see [`MeshFormat::from_path`]) and scales it:
/// vertex `k` becomes `scale ⊙ v_k` (m), and a scale with a negative product of its entries
/// (a mirror) reverses every face's winding so that the faces stay outward, as in MuJoCo.
/// Vertices are rounded to float32 on reading, before the scale. Errors: [`Error::Io`] when the
/// file cannot be read, [`Error::Mesh`] when it is not a valid mesh file.
pub fn read_mesh(path: &Path, scale: [f64; 3]) -> Result<Mesh> {
    let mut mesh = read_mesh_file(path)?;
    mesh.transform([0.0; 3], [1.0, 0.0, 0.0, 0.0], scale)?;
    Ok(mesh)
}

/// Reads a mesh file as it is stored (vertices rounded to float32, no transformation).
pub fn read_mesh_file(path: &Path) -> Result<Mesh> {
    let source = path.display().to_string();
    let format = MeshFormat::from_path(path)
        .ok_or_else(|| mesh_error(&source, "unknown mesh file format: the name must end in .stl, .obj or .msh"))?;
    let io = |e: std::io::Error| Error::Io { path: source.clone(), message: e.to_string() };
    let len = std::fs::metadata(path).map_err(io)?.len();
    if len > MAX_FILE_BYTES {
        return Err(mesh_error(&source, format!("the file has {len} bytes, more than the {MAX_FILE_BYTES} read")));
    }
    let bytes = std::fs::read(path).map_err(io)?;
    parse_mesh(&bytes, format, &source)
}

/// Parses the bytes of a mesh file in `format`; `source` names it in errors. Vertices are rounded
/// to float32, as MuJoCo stores them; nothing is transformed.
///
/// - STL: binary when the length is 84 + 50 × (the triangle count at byte 80), else ASCII when it
///   starts with `solid`. Vertices are merged when their float32 coordinates are bit-identical,
///   as MuJoCo's STL reader does, so that a closed STL mesh is closed by its indices too.
/// - OBJ: `v` lines (x y z; further numbers, w or colours, ignored) and `f` lines (`i`, `i/t`,
///   `i//n`, `i/t/n`; negative indices count back from the latest vertex). Quads are split along
///   their shorter diagonal (lengths compared in float32, as MuJoCo's reader does); larger
///   polygons into a fan of triangles from their first corner (MuJoCo's ear clipping gives the
///   same triangles for convex polygons). As in MuJoCo, only the faces of the first group or
///   object (`g`, `o`) that has faces are kept; every vertex is kept. Other lines are ignored.
/// - MSH: MuJoCo's binary layout (four int32 counts: vertices, normals, texture coordinates,
///   faces; then float32 vertices, normals and texture coordinates, and int32 faces).
pub fn parse_mesh(bytes: &[u8], format: MeshFormat, source: &str) -> Result<Mesh> {
    if bytes.is_empty() {
        return Err(mesh_error(source, "the file is empty"));
    }
    match format {
        MeshFormat::Stl => parse_stl(bytes, source),
        MeshFormat::Obj => parse_obj(bytes, source),
        MeshFormat::Msh => parse_msh(bytes, source),
    }
}

/// A float32 vertex checked for finiteness and MuJoCo's coordinate bound.
fn checked_vertex(v: [f32; 3], source: &str, what: &dyn Fn() -> String) -> Result<Vec3> {
    if !v.iter().all(|x| x.is_finite()) {
        return Err(mesh_error(source, format!("{}: vertex ({}, {}, {}) is not finite", what(), v[0], v[1], v[2])));
    }
    if v.iter().any(|&x| (x as f64).abs() > MAX_COORDINATE) {
        return Err(mesh_error(
            source,
            format!("{}: vertex ({}, {}, {}) has a coordinate beyond ±2^30", what(), v[0], v[1], v[2]),
        ));
    }
    Ok(Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64))
}

/// Triangles with vertices merged by their float32 bits (MuJoCo's STL reader).
struct MergedVertices {
    index: HashMap<[u32; 3], usize>,
    vertices: Vec<Vec3>,
}

impl MergedVertices {
    fn new() -> Self {
        MergedVertices { index: HashMap::new(), vertices: Vec::new() }
    }
    fn add(&mut self, v: [f32; 3], p: Vec3) -> usize {
        let key = [v[0].to_bits(), v[1].to_bits(), v[2].to_bits()];
        let next = self.vertices.len();
        *self.index.entry(key).or_insert_with(|| {
            self.vertices.push(p);
            next
        })
    }
}

fn parse_stl(bytes: &[u8], source: &str) -> Result<Mesh> {
    let len = bytes.len() as u64;
    let count =
        if bytes.len() >= 84 { u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64 } else { 0 };
    let binary_len = 84 + 50 * count;
    let text = bytes.len() < 84 || binary_len != len;
    if text && is_ascii_stl(bytes) {
        return parse_ascii_stl(bytes, source);
    }
    if bytes.len() < 84 {
        return Err(mesh_error(
            source,
            format!("truncated binary STL: {len} bytes, less than the 84-byte header (and not ASCII STL: no 'solid' at the start)"),
        ));
    }
    if count == 0 {
        return Err(mesh_error(source, "binary STL with no triangles (its header's triangle count is 0)"));
    }
    if binary_len > len {
        return Err(mesh_error(
            source,
            format!("truncated binary STL: the header declares {count} triangles ({binary_len} bytes), the file has {len} bytes"),
        ));
    }
    if binary_len < len {
        return Err(mesh_error(
            source,
            format!(
                "binary STL of the wrong size: the header declares {count} triangles ({binary_len} bytes), the file has {len} bytes"
            ),
        ));
    }
    let mut merged = MergedVertices::new();
    let mut faces = Vec::with_capacity(count as usize);
    for t in 0..count as usize {
        let rec = &bytes[84 + 50 * t..84 + 50 * (t + 1)];
        let mut tri = [0usize; 3];
        for (j, slot) in tri.iter_mut().enumerate() {
            let at = 12 + 12 * j;
            let f = |k: usize| {
                f32::from_le_bytes([rec[at + 4 * k], rec[at + 4 * k + 1], rec[at + 4 * k + 2], rec[at + 4 * k + 3]])
            };
            let v = [f(0), f(1), f(2)];
            let p = checked_vertex(v, source, &|| format!("triangle {}", t + 1))?;
            *slot = merged.add(v, p);
        }
        faces.push(tri);
    }
    Ok(Mesh { source: source.to_string(), vertices: merged.vertices, faces })
}

/// Text that starts with the word `solid` and holds no NUL byte.
fn is_ascii_stl(bytes: &[u8]) -> bool {
    let start = bytes.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(bytes.len());
    let rest = &bytes[start..];
    rest.len() >= 5
        && rest[..5].eq_ignore_ascii_case(b"solid")
        && rest.get(5).map_or(true, |b| b.is_ascii_whitespace())
        && !bytes.contains(&0)
}

/// A number of a text mesh file: parsed as a double, then rounded to float32 as MuJoCo stores it.
fn parse_coordinate(token: &str, source: &str, line: usize) -> Result<f32> {
    let x: f64 = token.parse().map_err(|_| mesh_error(source, format!("line {line}: '{token}' is not a number")))?;
    Ok(x as f32)
}

fn parse_ascii_stl(bytes: &[u8], source: &str) -> Result<Mesh> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        mesh_error(source, format!("line {line}: ASCII STL that is not UTF-8 text"))
    })?;
    #[derive(PartialEq)]
    enum State {
        Outside,
        Solid,
        Facet,
        Loop,
        EndLoop,
    }
    let mut state = State::Outside;
    let mut merged = MergedVertices::new();
    let mut faces = Vec::new();
    let mut corners: Vec<usize> = Vec::with_capacity(3);
    let mut last_line = 0;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        last_line = line;
        let mut words = raw.split_whitespace();
        let Some(word) = words.next() else { continue };
        let unexpected = || mesh_error(source, format!("line {line}: unexpected '{word}' in ASCII STL"));
        match (word.to_ascii_lowercase().as_str(), &state) {
            ("solid", State::Outside) => state = State::Solid,
            ("endsolid", State::Solid) => state = State::Outside,
            ("facet", State::Solid) => {
                corners.clear();
                state = State::Facet;
            }
            ("outer", State::Facet) => state = State::Loop,
            ("vertex", State::Loop) => {
                let xs: Vec<&str> = words.collect();
                if xs.len() != 3 {
                    return Err(mesh_error(
                        source,
                        format!("line {line}: 'vertex' needs 3 numbers, found {}", xs.len()),
                    ));
                }
                if corners.len() == 3 {
                    return Err(mesh_error(source, format!("line {line}: a facet with more than 3 vertices")));
                }
                let v = [
                    parse_coordinate(xs[0], source, line)?,
                    parse_coordinate(xs[1], source, line)?,
                    parse_coordinate(xs[2], source, line)?,
                ];
                let p = checked_vertex(v, source, &|| format!("line {line}"))?;
                corners.push(merged.add(v, p));
            }
            ("endloop", State::Loop) => {
                if corners.len() != 3 {
                    return Err(mesh_error(
                        source,
                        format!("line {line}: a facet with {} vertices, expected 3", corners.len()),
                    ));
                }
                state = State::EndLoop;
            }
            ("endfacet", State::EndLoop) => {
                faces.push([corners[0], corners[1], corners[2]]);
                state = State::Solid;
            }
            _ => return Err(unexpected()),
        }
    }
    if state != State::Outside && state != State::Solid {
        return Err(mesh_error(
            source,
            format!("truncated ASCII STL: the file ends inside a facet (line {last_line})"),
        ));
    }
    if faces.is_empty() {
        return Err(mesh_error(source, "ASCII STL with no facets"));
    }
    Ok(Mesh { source: source.to_string(), vertices: merged.vertices, faces })
}

fn parse_obj(bytes: &[u8], source: &str) -> Result<Mesh> {
    let text = std::str::from_utf8(bytes).map_err(|e| {
        let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
        mesh_error(source, format!("line {line}: OBJ that is not UTF-8 text"))
    })?;
    let mut vertices: Vec<Vec3> = Vec::new();
    // triangles of the first group or object with faces
    let mut faces: Vec<[usize; 3]> = Vec::new();
    // (line, index) of positive references, checked once every vertex is read
    let mut forward: Vec<(usize, usize)> = Vec::new();
    let mut closed = false; // a group or object after faces: later faces are not MuJoCo's
    let mut corners: Vec<usize> = Vec::new();
    // quads, split along their shorter diagonal: (first of their two faces, corners)
    let mut quads: Vec<(usize, [usize; 4])> = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let mut words = raw.split_whitespace();
        let Some(word) = words.next() else { continue };
        match word {
            "v" => {
                let xs: Vec<&str> = words.take(3).collect();
                if xs.len() < 3 {
                    return Err(mesh_error(
                        source,
                        format!("line {line}: 'v' needs 3 coordinates, found {}", xs.len()),
                    ));
                }
                let v = [
                    parse_coordinate(xs[0], source, line)?,
                    parse_coordinate(xs[1], source, line)?,
                    parse_coordinate(xs[2], source, line)?,
                ];
                vertices.push(checked_vertex(v, source, &|| format!("line {line}"))?);
            }
            "f" => {
                corners.clear();
                for r in words {
                    let first = r.split('/').next().unwrap_or("");
                    let i: i64 = first.parse().map_err(|_| {
                        mesh_error(
                            source,
                            format!("line {line}: '{r}' is not a vertex reference (i, i/t, i//n or i/t/n)"),
                        )
                    })?;
                    let n = vertices.len() as i64;
                    let index = if i > 0 {
                        forward.push((line, (i - 1) as usize));
                        (i - 1) as usize
                    } else if i < 0 && n + i >= 0 {
                        (n + i) as usize
                    } else if i == 0 {
                        return Err(mesh_error(
                            source,
                            format!("line {line}: vertex index 0 (OBJ indices start at 1)"),
                        ));
                    } else {
                        return Err(mesh_error(
                            source,
                            format!("line {line}: vertex index {i} is out of range: only {n} vertices precede it"),
                        ));
                    };
                    corners.push(index);
                }
                if corners.len() < 3 {
                    return Err(mesh_error(
                        source,
                        format!("line {line}: a face needs at least 3 vertices, found {}", corners.len()),
                    ));
                }
                if !closed {
                    if corners.len() == 4 {
                        quads.push((faces.len(), [corners[0], corners[1], corners[2], corners[3]]));
                        faces.extend([[0; 3], [0; 3]]); // split once every vertex is read
                    } else {
                        for j in 1..corners.len() - 1 {
                            faces.push([corners[0], corners[j], corners[j + 1]]);
                        }
                    }
                }
            }
            "g" | "o" if !faces.is_empty() => closed = true,
            _ => {}
        }
    }
    if vertices.is_empty() {
        return Err(mesh_error(source, "OBJ with no vertices ('v' lines)"));
    }
    if let Some(&(line, i)) = forward.iter().find(|(_, i)| *i >= vertices.len()) {
        return Err(mesh_error(
            source,
            format!("line {line}: vertex index {} is out of range: the file has {} vertices", i + 1, vertices.len()),
        ));
    }
    for (at, q) in quads {
        let [a, b, c, d] = q;
        let split = split_quad([vertices[a], vertices[b], vertices[c], vertices[d]]);
        faces[at] = if split { [a, b, c] } else { [a, b, d] };
        faces[at + 1] = if split { [a, c, d] } else { [b, c, d] };
    }
    Ok(Mesh { source: source.to_string(), vertices, faces })
}

/// Whether a quad (a, b, c, d) is split along a–c (into abc, acd) rather than b–d (abd, bcd): the
/// shorter diagonal, squared lengths compared in float32 arithmetic (ties go to b–d), as
/// MuJoCo's OBJ reader (tinyobjloader) splits quads.
fn split_quad(q: [Vec3; 4]) -> bool {
    let f = |v: Vec3| [v.0[0] as f32, v.0[1] as f32, v.0[2] as f32];
    let [a, b, c, d] = q.map(f);
    let sq = |p: [f32; 3], r: [f32; 3]| {
        let (x, y, z) = (r[0] - p[0], r[1] - p[1], r[2] - p[2]);
        x * x + y * y + z * z
    };
    sq(a, c) < sq(b, d)
}

fn parse_msh(bytes: &[u8], source: &str) -> Result<Mesh> {
    let len = bytes.len() as u64;
    if bytes.len() < 16 {
        return Err(mesh_error(source, format!("truncated MSH: {len} bytes, less than the 16-byte header")));
    }
    let int = |at: usize| i32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    let (nv, nn, nt, nf) = (int(0), int(4), int(8), int(12));
    if nv < 4 || nn < 0 || nt < 0 || nf < 0 || (nn > 0 && nn != nv) || (nt > 0 && nt != nv) {
        return Err(mesh_error(
            source,
            format!(
                "MSH header with invalid counts: {nv} vertices (at least 4), {nn} normals and {nt} texture \
                 coordinates (0 or one per vertex), {nf} faces"
            ),
        ));
    }
    let (nv, nn, nt, nf) = (nv as u64, nn as u64, nt as u64, nf as u64);
    let expected = 16 + 12 * nv + 12 * nn + 8 * nt + 12 * nf;
    if expected != len {
        let what = if expected > len { "truncated MSH" } else { "MSH of the wrong size" };
        return Err(mesh_error(
            source,
            format!("{what}: its header's counts ({nv} vertices, {nn} normals, {nt} texture coordinates, {nf} faces) need {expected} bytes, the file has {len}"),
        ));
    }
    let float = |at: usize| f32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]);
    let mut vertices = Vec::with_capacity(nv as usize);
    for k in 0..nv as usize {
        let at = 16 + 12 * k;
        let v = [float(at), float(at + 4), float(at + 8)];
        vertices.push(checked_vertex(v, source, &|| format!("vertex {}", k + 1))?);
    }
    let face_at = (16 + 12 * nv + 12 * nn + 8 * nt) as usize;
    let mut faces = Vec::with_capacity(nf as usize);
    for k in 0..nf as usize {
        let mut f = [0usize; 3];
        for (j, slot) in f.iter_mut().enumerate() {
            let i = int(face_at + 12 * k + 4 * j);
            if i < 0 || i as u64 >= nv {
                return Err(mesh_error(
                    source,
                    format!(
                        "face {}: vertex index {i} is out of range (the file has {nv} vertices, indices from 0)",
                        k + 1
                    ),
                ));
            }
            *slot = i as usize;
        }
        faces.push(f);
    }
    Ok(Mesh { source: source.to_string(), vertices, faces })
}

// ------------------------------------------------------------------------------------------------
// MuJoCo's small rotation helpers (row-major matrices, quaternions (w, x, y, z))

/// Normalises a vector as MuJoCo does (left alone when its norm is within 1e-14 of 1 or when its
/// squared norm is below 1e-14); returns the norm (0 in the second case).
fn normalize_mj(v: &mut [f64]) -> f64 {
    let n2: f64 = v.iter().map(|x| x * x).sum();
    if n2 < EPS {
        return 0.0;
    }
    let n = n2.sqrt();
    if (n - 1.0).abs() > EPS {
        for x in v.iter_mut() {
            *x /= n;
        }
    }
    n
}


/// Quaternion product `a ⊗ b`, normalised.
fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let mut r = [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ];
    normalize_mj(&mut r);
    r
}

/// Eigen-decomposition of a symmetric 3×3 matrix by MuJoCo's Jacobi iteration: the rotation is
/// kept as a quaternion `q` and each step zeroes the largest off-diagonal entry of `R(q)ᵀ A R(q)`
/// by a rotation about the third axis, until that entry is below 1e-7 of A's largest diagonal
/// entry. The eigenvalues are then sorted decreasing by quarter turns of `q` (a swap needs a gap
/// above 1e-12 of that entry). Returns (eigenvalues, q): the columns of `R(q)` are the
/// eigenvectors.
///
/// MuJoCo 3.x's source (`mjuu_eig3`) stops on absolute tolerances (1e-12, and a rotation's cosine
/// within 1e-12 of 1); the 4.1 wheel's results (quaternions of ~50 random boxes and tetrahedra
/// from 1e-2 to 3 m) are those of the relative tolerances above, which this follows.
fn jacobi_eigen(a: &Mat3) -> ([f64; 3], [f64; 4]) {
    let scale = a.0[0][0].abs().max(a.0[1][1].abs()).max(a.0[2][2].abs());
    let mut q = [1.0, 0.0, 0.0, 0.0];
    let mut ev = [a.0[0][0], a.0[1][1], a.0[2][2]];
    for _ in 0..500 {
        let r = Mat3::from_unit_quaternion(&q);
        let d = r.transpose().mul_mat(a).mul_mat(&r);
        ev = [d.0[0][0], d.0[1][1], d.0[2][2]];
        let (a01, a02, a12) = (d.0[0][1].abs(), d.0[0][2].abs(), d.0[1][2].abs());
        let (row, col, axis) = if a01 > a02 && a01 > a12 {
            (0, 1, 2)
        } else if a02 > a12 {
            (0, 2, 1)
        } else {
            (1, 2, 0)
        };
        let off = d.0[row][col];
        if !(off.abs() >= JACOBI_TOL * scale) {
            break;
        }
        // the 2×2 symmetric Schur decomposition: tangent t, cosine c of the angle
        let tau = (d.0[col][col] - d.0[row][row]) / (2.0 * off);
        let t =
            if tau >= 0.0 { 1.0 / (tau + (1.0 + tau * tau).sqrt()) } else { -1.0 / (-tau + (1.0 + tau * tau).sqrt()) };
        let c = 1.0 / (1.0 + t * t).sqrt();
        // the same rotation as a quaternion about `axis` (half-angle sine from the cosine)
        let mut s = (0.5 - 0.5 * c).sqrt();
        if tau >= 0.0 {
            s = -s;
        }
        if axis == 1 {
            s = -s;
        }
        let mut step = [(1.0 - s * s).sqrt(), 0.0, 0.0, 0.0];
        step[axis + 1] = s;
        normalize_mj(&mut step);
        q = quat_mul(&q, &step);
        normalize_mj(&mut q);
    }
    // decreasing order: compare (0,1), (1,2), (0,1); a swap is a quarter turn about the third axis
    for j in 0..3 {
        let k = j % 2;
        if ev[k] + EIG_EPS * scale < ev[k + 1] {
            ev.swap(k, k + 1);
            let h = std::f64::consts::FRAC_1_SQRT_2;
            let mut turn = [h, 0.0, 0.0, 0.0];
            turn[(k + 2) % 3 + 1] = h;
            q = quat_mul(&q, &turn);
            normalize_mj(&mut q);
        }
    }
    (ev, q)
}

// ------------------------------------------------------------------------------------------------
// Transformations and mass properties

impl Mesh {
    /// Applies MuJoCo's mesh attributes `refpos`, `refquat` and `scale`, in MuJoCo's order: each
    /// vertex becomes `scale ⊙ (R(refquat)ᵀ (v − refpos))`, i.e. the mesh is expressed in the
    /// frame at `refpos` with orientation `refquat` (w, x, y, z; normalised here), then scaled.
    /// A scale whose entries multiply to a negative number mirrors the mesh: every face's winding
    /// is then reversed so that the faces stay outward. Errors: a non-finite argument, a zero
    /// quaternion.
    pub fn transform(&mut self, refpos: [f64; 3], refquat: [f64; 4], scale: [f64; 3]) -> Result<()> {
        for (name, x) in [("refpos", &refpos[..]), ("refquat", &refquat[..]), ("scale", &scale[..])] {
            if let Some(index) = x.iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFinite { argument: name.into(), index });
            }
        }
        let mut q = refquat;
        if normalize_mj(&mut q) == 0.0 {
            return Err(Error::InvalidArgument {
                argument: "refquat".into(),
                message: format!("the quaternion {refquat:?} is (nearly) zero"),
            });
        }
        let r = Mat3::from_unit_quaternion(&q);
        for v in &mut self.vertices {
            let p = r.tr_mul_vec(&(*v - Vec3(refpos)));
            *v = Vec3::new(p.0[0] * scale[0], p.0[1] * scale[1], p.0[2] * scale[2]);
        }
        if scale[0] * scale[1] * scale[2] < 0.0 {
            for f in &mut self.faces {
                f.swap(1, 2);
            }
        }
        Ok(())
    }

    /// Checks what [`mass_properties`] needs: at least 4 vertices, all finite, face indices in range.
    fn check(&self) -> Result<()> {
        if self.vertices.len() < 4 {
            return Err(mesh_error(
                &self.source,
                format!("at least 4 vertices are required, the mesh has {}", self.vertices.len()),
            ));
        }
        if let Some(k) = self.vertices.iter().position(|v| !v.is_finite()) {
            return Err(mesh_error(&self.source, format!("vertex {} is not finite", k + 1)));
        }
        let n = self.vertices.len();
        if let Some((k, f)) = self.faces.iter().enumerate().find(|(_, f)| f.iter().any(|&i| i >= n)) {
            return Err(mesh_error(
                &self.source,
                format!("face {} refers to vertex {:?} (0-based), but the mesh has {n} vertices", k + 1, f),
            ));
        }
        Ok(())
    }
}

/// Area, unit normal and centroid of a triangle (MuJoCo's `triangle`: area 0 and the raw normal
/// when the cross product's length is below 1e-15).
fn triangle(a: &Vec3, b: &Vec3, c: &Vec3) -> (f64, Vec3, Vec3) {
    let center =
        Vec3::new((a.0[0] + b.0[0] + c.0[0]) / 3.0, (a.0[1] + b.0[1] + c.0[1]) / 3.0, (a.0[2] + b.0[2] + c.0[2]) / 3.0);
    let n = (*b - *a).cross(&(*c - *a));
    let len = n.dot(&n).sqrt();
    if len < MIN_VAL {
        return (0.0, n, center);
    }
    (0.5 * len, n * (1.0 / len), center)
}

/// The volume (area for a shell), centre of mass, principal axes and principal moments per unit
/// density of a mesh, computed as MuJoCo's compiler does (`mjCMesh::Process`), in the mesh's
/// coordinates (apply `refpos`, `refquat` and `scale` first: [`Mesh::transform`]). A mesh without
/// faces stands for its convex hull, as in MuJoCo.
///
/// 1. `exact` refuses a mesh in which two faces share a directed edge (inconsistent orientation;
///    faces of area up to 3.2e-8 ignored);
/// 2. the area-weighted centroid `f` of the faces is the common apex of one tetrahedron per face
///    (per hull face for `convex`); volume and centre of mass are their sums (for `legacy` each
///    volume taken positive; for `shell` each face's area with the same centroid weights);
/// 3. the second moments about that centre of mass are summed over the same tetrahedra (faces for
///    a shell), which gives the measure returned, and diagonalised by MuJoCo's Jacobi iteration.
///
/// Errors ([`Error::Mesh`]): fewer than 4 vertices, a non-finite vertex, a face index out of range,
/// inconsistent orientation (`exact`), a total area or volume below 1e-15 (a negative volume: faces
/// oriented inward), a convex hull that cannot be built (all vertices coplanar), a principal
/// moment that is not positive.
pub fn mass_properties(mesh: &Mesh, mode: InertiaMode) -> Result<MeshInertia> {
    mesh.check()?;
    let source = &mesh.source;
    let v = &mesh.vertices;
    // the convex hull stands in for missing faces, and bounds the mass for `convex`
    let hull = if mesh.faces.is_empty() || mode == InertiaMode::Convex { Some(convex_hull(v, source)?) } else { None };
    let faces: &[[usize; 3]] = hull.as_deref().unwrap_or(&mesh.faces);

    // 1. consistent orientation: no directed edge twice
    if mode == InertiaMode::Exact {
        let mut edges: Vec<(usize, usize)> = Vec::with_capacity(3 * faces.len());
        for f in faces {
            if triangle(&v[f[0]], &v[f[1]], &v[f[2]]).0 > MIN_VAL.sqrt() {
                edges.extend([(f[0], f[1]), (f[1], f[2]), (f[2], f[0])]);
            }
        }
        edges.sort_unstable();
        if let Some(w) = edges.windows(2).find(|w| w[0] == w[1]) {
            return Err(mesh_error(
                source,
                format!(
                    "faces have inconsistent orientation: two faces run from vertex {} to vertex {} (1-based); \
                     the 'exact' inertia needs a consistently oriented mesh",
                    w[0].0 + 1,
                    w[0].1 + 1
                ),
            ));
        }
    }
    // the faces that bound the mass: the hull's for `convex`
    let solid: &[[usize; 3]] = if mode == InertiaMode::Convex { hull.as_deref().unwrap_or(faces) } else { faces };

    // 2. the area-weighted centroid of the faces, apex of every tetrahedron
    let mut apex = Vec3::ZERO;
    let mut total_area = 0.0;
    for f in faces {
        let (area, _, center) = triangle(&v[f[0]], &v[f[1]], &v[f[2]]);
        apex += center * area;
        total_area += area;
    }
    if total_area < MIN_VAL {
        return Err(mesh_error(source, format!("the mesh's surface area ({total_area:e}) is too small")));
    }
    apex = apex * (1.0 / total_area);

    // volume (area) and centre of mass: each tetrahedron's centroid is 3/4 of the way from the
    // apex to its face's centroid
    let mut com = Vec3::ZERO;
    let mut measure = 0.0;
    for f in if mode == InertiaMode::Shell { faces } else { solid } {
        let (area, normal, center) = triangle(&v[f[0]], &v[f[1]], &v[f[2]]);
        let w = match mode {
            InertiaMode::Shell => area,
            InertiaMode::Legacy => ((center - apex).dot(&normal) * area / 3.0).abs(),
            _ => (center - apex).dot(&normal) * area / 3.0,
        };
        measure += w;
        com += Vec3::new(
            center.0[0] * 3.0 / 4.0 + apex.0[0] / 4.0,
            center.0[1] * 3.0 / 4.0 + apex.0[1] / 4.0,
            center.0[2] * 3.0 / 4.0 + apex.0[2] / 4.0,
        ) * w;
    }
    if measure >= MIN_VAL {
        com = com * (1.0 / measure);
    } else if mode == InertiaMode::Shell {
        return Err(mesh_error(source, format!("the mesh's surface area ({measure:e}) is too small")));
    } else if measure < 0.0 {
        return Err(mesh_error(
            source,
            format!(
                "the mesh's volume is negative ({measure:e}): its faces are oriented inward (misoriented triangles)"
            ),
        ));
    } else {
        return Err(mesh_error(
            source,
            format!("the mesh's volume ({measure:e}) is too small: an open or flat mesh needs inertia=\"shell\""),
        ));
    }

    // 3. second moments about the centre of mass, P_kl = Σ ∫ x_k x_l over the tetrahedra (faces)
    let divisor = if mode == InertiaMode::Shell { 12.0 } else { 20.0 };
    let mut p = [[0.0f64; 3]; 3];
    let mut total = 0.0;
    for f in if mode == InertiaMode::Shell { faces } else { solid } {
        let (d, e, g) = (v[f[0]] - com, v[f[1]] - com, v[f[2]] - com);
        let (area, normal, center) = triangle(&d, &e, &g);
        let w = match mode {
            InertiaMode::Shell => area,
            InertiaMode::Legacy => (center.dot(&normal) * area / 3.0).abs(),
            _ => center.dot(&normal) * area / 3.0,
        };
        total += w;
        let (d, e, g) = (d.0, e.0, g.0);
        for (k, l) in [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)] {
            p[k][l] += w / divisor
                * (2.0 * (d[k] * d[l] + e[k] * e[l] + g[k] * g[l])
                    + d[k] * e[l]
                    + d[l] * e[k]
                    + d[k] * g[l]
                    + d[l] * g[k]
                    + e[k] * g[l]
                    + e[l] * g[k]);
        }
    }
    let i = Mat3([
        [p[1][1] + p[2][2], -p[0][1], -p[0][2]],
        [-p[0][1], p[0][0] + p[2][2], -p[1][2]],
        [-p[0][2], -p[1][2], p[0][0] + p[1][1]],
    ]);
    let (ev, quat) = jacobi_eigen(&i);
    if !(ev[2] > 0.0) || !ev.iter().all(|x| x.is_finite()) {
        return Err(mesh_error(
            source,
            format!(
                "a principal moment of the mesh's inertia is not positive ({:e}, {:e}, {:e} per unit density)",
                ev[0], ev[1], ev[2]
            ),
        ));
    }
    Ok(MeshInertia { mode, measure: total, com, quat, rotation: Mat3::from_unit_quaternion(&quat), principal: Vec3(ev) })
}

/// Mass (kg), centre of mass (m), principal axes (columns, in the scaled mesh's coordinates) and
/// principal moments (kg·m², about the centre of mass, decreasing) of the mesh file at `path`
/// scaled by `scale`, with `density` (kg/m³, kg/m² for [`InertiaMode::Shell`]), as MuJoCo
/// computes them for a mesh geom: [`read_mesh`], [`mass_properties`], then
/// [`MeshInertia::mass`] and [`MeshInertia::principal_inertia`]. The body frame of a MuJoCo body
/// holding only this geom, at the geom's identity pose, has `body_ipos` = the centre of mass and
/// `body_iquat` = the rotation.
pub fn mesh_inertia(path: &Path, scale: [f64; 3], density: f64, mode: InertiaMode) -> Result<(f64, Vec3, Mat3, Vec3)> {
    if !density.is_finite() || density < 0.0 {
        return Err(Error::InvalidArgument {
            argument: "density".into(),
            message: format!("must be finite and non-negative, got {density}"),
        });
    }
    let mesh = read_mesh(path, scale)?;
    let m = mass_properties(&mesh, mode)?;
    let mass = m.mass(density);
    Ok((mass, m.com, m.rotation, m.principal_inertia(mass)))
}

// ------------------------------------------------------------------------------------------------
// Convex hull (quickhull)

/// A face of the hull under construction: corners (counter-clockwise seen from outside), outward
/// unit normal, offset (`n·x = d` on the plane) and the points not yet on the hull above it.
struct HullFace {
    v: [usize; 3],
    n: Vec3,
    d: f64,
    outside: Vec<usize>,
    alive: bool,
}

fn hull_face(p: &[Vec3], v: [usize; 3]) -> HullFace {
    let (e1, e2) = (p[v[1]] - p[v[0]], p[v[2]] - p[v[0]]);
    let n = e1.cross(&e2);
    let len = n.norm();
    // a sliver (its corners collinear) has no normal: it is flagged by a zero normal, and
    // removed with the first visible face next to it
    let n = if len > 0.0 { n * (1.0 / len) } else { Vec3::ZERO };
    HullFace { v, n, d: n.dot(&p[v[0]]), outside: Vec::new(), alive: true }
}

/// The initial tetrahedron of quickhull: `p[0]`, the farthest point from it, the farthest from
/// that line, the farthest from that plane; errors when the points are colocated, collinear or
/// coplanar (within `relative` × the largest coordinate).
fn initial_simplex(p: &[Vec3], source: &str, relative: f64) -> Result<[usize; 4]> {
    let extent = p.iter().fold(0.0f64, |m, x| m.max(x.0[0].abs()).max(x.0[1].abs()).max(x.0[2].abs())).max(MIN_VAL);
    let eps = relative * extent;
    let a = 0;
    let dist = |i: usize| (p[i] - p[a]).norm();
    let b = (1..p.len()).max_by(|&i, &j| dist(i).total_cmp(&dist(j))).unwrap_or(0);
    if b == 0 || dist(b) <= eps {
        return Err(mesh_error(source, "the vertices are colocated: no convex hull (use a small sphere instead)"));
    }
    let ab = p[b] - p[a];
    let line_dist = |i: usize| (p[i] - p[a]).cross(&ab).norm() / ab.norm();
    let c = (0..p.len()).max_by(|&i, &j| line_dist(i).total_cmp(&line_dist(j))).unwrap_or(0);
    if line_dist(c) <= eps {
        return Err(mesh_error(source, "the vertices are collinear: no convex hull (use a thin capsule instead)"));
    }
    let n = ab.cross(&(p[c] - p[a]));
    let n = n * (1.0 / n.norm());
    let plane_dist = |i: usize| (p[i] - p[a]).dot(&n);
    let d = (0..p.len()).max_by(|&i, &j| plane_dist(i).abs().total_cmp(&plane_dist(j).abs())).unwrap_or(0);
    if plane_dist(d).abs() <= eps {
        return Err(mesh_error(
            source,
            "the vertices are coplanar: no convex hull (use inertia=\"shell\" or a thin box instead)",
        ));
    }
    Ok([a, b, c, d])
}

/// The triangles of the convex hull of `p`, outward (quickhull; points within a relative 1e-10 of
/// a face count as inside). Errors, with MuJoCo's checks: all points colocated, collinear or
/// coplanar.
fn convex_hull(p: &[Vec3], source: &str) -> Result<Vec<[usize; 3]>> {
    convex_hull_within(p, source, 1e-10)
}

/// [`convex_hull`] with points within `relative` × (the largest coordinate) of a face inside.
fn convex_hull_within(p: &[Vec3], source: &str, relative: f64) -> Result<Vec<[usize; 3]>> {
    let extent = p.iter().fold(0.0f64, |m, x| m.max(x.0[0].abs()).max(x.0[1].abs()).max(x.0[2].abs())).max(MIN_VAL);
    let eps = relative * extent;
    let [a, b, c, d] = initial_simplex(p, source, relative)?;
    let n = (p[b] - p[a]).cross(&(p[c] - p[a]));
    let plane_dist = |i: usize| (p[i] - p[a]).dot(&n);
    let mut faces: Vec<HullFace> = if plane_dist(d) < 0.0 {
        vec![hull_face(p, [a, b, c]), hull_face(p, [a, d, b]), hull_face(p, [b, d, c]), hull_face(p, [c, d, a])]
    } else {
        vec![hull_face(p, [a, c, b]), hull_face(p, [a, b, d]), hull_face(p, [b, c, d]), hull_face(p, [c, a, d])]
    };
    // directed edge -> face holding it
    let mut edge: HashMap<(usize, usize), usize> = HashMap::new();
    for (k, f) in faces.iter().enumerate() {
        for j in 0..3 {
            edge.insert((f.v[j], f.v[(j + 1) % 3]), k);
        }
    }
    let assign = |faces: &mut Vec<HullFace>, candidates: &[usize], points: &[usize]| {
        for &i in points {
            for &k in candidates {
                let f = &mut faces[k];
                if f.alive && f.n.dot(&p[i]) - f.d > eps {
                    f.outside.push(i);
                    break;
                }
            }
        }
    };
    let all: Vec<usize> = (0..p.len()).filter(|&i| i != a && i != b && i != c && i != d).collect();
    assign(&mut faces, &[0, 1, 2, 3], &all);
    let mut work: Vec<usize> = (0..4).collect();
    while let Some(k) = work.pop() {
        if !faces[k].alive || faces[k].outside.is_empty() {
            continue;
        }
        // the farthest outside point of this face
        let f = &faces[k];
        let top =
            *f.outside.iter().max_by(|&&i, &&j| (f.n.dot(&p[i])).total_cmp(&f.n.dot(&p[j]))).unwrap_or(&f.outside[0]);
        // the faces it sees, grown from this one across edges
        let mut visible = vec![k];
        let mut seen = std::collections::HashSet::from([k]);
        let mut s = 0;
        while s < visible.len() {
            let fv = faces[visible[s]].v;
            for j in 0..3 {
                if let Some(&g) = edge.get(&(fv[(j + 1) % 3], fv[j])) {
                    if !seen.contains(&g) {
                        seen.insert(g);
                        let sliver = faces[g].n == Vec3::ZERO;
                        if sliver || faces[g].n.dot(&p[top]) - faces[g].d > eps {
                            visible.push(g);
                        }
                    }
                }
            }
            s += 1;
        }
        let visible_set: std::collections::HashSet<usize> = visible.iter().copied().collect();
        // horizon: edges of visible faces whose other side is not visible
        let mut horizon = Vec::new();
        let mut orphans = Vec::new();
        for &g in &visible {
            let fv = faces[g].v;
            for j in 0..3 {
                let (x, y) = (fv[j], fv[(j + 1) % 3]);
                match edge.get(&(y, x)) {
                    Some(h) if visible_set.contains(h) => {}
                    _ => horizon.push((x, y)),
                }
            }
            faces[g].alive = false;
            orphans.append(&mut faces[g].outside);
        }
        for &g in &visible {
            let fv = faces[g].v;
            for j in 0..3 {
                if edge.get(&(fv[j], fv[(j + 1) % 3])) == Some(&g) {
                    edge.remove(&(fv[j], fv[(j + 1) % 3]));
                }
            }
        }
        let mut created = Vec::with_capacity(horizon.len());
        for (x, y) in horizon {
            let id = faces.len();
            faces.push(hull_face(p, [x, y, top]));
            for (u, w) in [(x, y), (y, top), (top, x)] {
                edge.insert((u, w), id);
            }
            created.push(id);
        }
        orphans.retain(|&i| i != top);
        assign(&mut faces, &created, &orphans);
        work.extend(created.iter().copied());
    }
    Ok(faces.iter().filter(|f| f.alive).map(|f| f.v).collect())
}

/// A hull corner sticks out of the hull of the other corners by more than this angle (radians):
/// every other corner is at least this far below it, relative to its distance, along a direction
/// its faces face.
const CORNER_TOL: f64 = 1e-10;

/// Points closer than this times the bounding box's diagonal count as one in
/// [`convex_hull_vertices`].
const SAME: f64 = 1e-12;

/// The relative size of the perturbation of the points (their bounding box's diagonal times
/// this) under which [`convex_hull_vertices`] builds the hull's faces.
const JOGGLE: f64 = 1e-9;

/// The vertices of the convex hull of `points`: the points that are corners of the hull, each
/// once, sorted by z, then y, then x (a box's corners come in the order of
/// [`crate::model::Shape::Box`]'s candidates). A point in a flat face or on a straight edge of
/// the hull is not a corner, nor is a point that sticks out of the hull of the others by less
/// than 1e-10 rad; of points closer than 1e-12 of the bounding box's diagonal, only the first in
/// `points` is one. `source` names the points in errors.
///
/// CAD meshes hold many exactly coplanar points, on which a quickhull in floating point keeps
/// points that are not corners and loses some that are. So the faces are built (quickhull) on
/// the points perturbed by a seeded 1e-9 of their bounding box's diagonal, which leaves no
/// coplanar points; each vertex of that hull is then kept if, in the points as given, every
/// other vertex lies below it along the area-weighted sum of its faces' normals (by at least
/// 1e-10 of its distance). A corner that sticks out by less than the perturbation may be missed.
///
/// Errors ([`Error::Mesh`]): fewer than 4 points, a non-finite point, all points colocated,
/// collinear or coplanar.
pub fn convex_hull_vertices(points: &[Vec3], source: &str) -> Result<Vec<Vec3>> {
    if points.len() < 4 {
        return Err(mesh_error(source, format!("a convex hull needs at least 4 vertices, the mesh has {}", points.len())));
    }
    if let Some(k) = points.iter().position(|v| !v.is_finite()) {
        return Err(mesh_error(source, format!("vertex {} is not finite", k + 1)));
    }
    // the checks of degenerate sets (colocated, collinear, coplanar) on the points as given
    initial_simplex(points, source, 1e-10)?;
    let (lo, hi) = points.iter().fold((points[0], points[0]), |(lo, hi), v| {
        (Vec3::new(lo.0[0].min(v.0[0]), lo.0[1].min(v.0[1]), lo.0[2].min(v.0[2])), Vec3::new(hi.0[0].max(v.0[0]), hi.0[1].max(v.0[1]), hi.0[2].max(v.0[2])))
    });
    let size = JOGGLE * (hi - lo).norm();
    // points closer than this are one point (the first of them), before the hull is built:
    // copies would share a corner's faces between them
    let same = SAME * (hi - lo).norm();
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&i, &j| points[i].0[0].total_cmp(&points[j].0[0]).then(i.cmp(&j)));
    let mut copy = vec![false; points.len()];
    for (a, &i) in order.iter().enumerate() {
        if copy[i] {
            continue;
        }
        for &j in &order[a + 1..] {
            if points[j].0[0] - points[i].0[0] > same {
                break;
            }
            if !copy[j] && (points[j] - points[i]).norm() <= same {
                copy[j.max(i)] = true;
            }
        }
    }
    let p: Vec<Vec3> = (0..points.len()).filter(|&i| !copy[i]).map(|i| points[i]).collect();
    let mut rng = crate::Rng::new(0x5eed_c011);
    let q: Vec<Vec3> = p.iter().map(|v| *v + Vec3::new(rng.range(-size, size), rng.range(-size, size), rng.range(-size, size))).collect();
    // each vertex's direction: the area-weighted sum of its faces' normals, in the points as given
    let mut dir = vec![Vec3::ZERO; p.len()];
    let mut on_hull = vec![false; p.len()];
    for f in convex_hull_within(&q, source, 1e-13)? {
        let n = (p[f[1]] - p[f[0]]).cross(&(p[f[2]] - p[f[0]]));
        for i in f {
            dir[i] += n;
            on_hull[i] = true;
        }
    }
    let vertices: Vec<usize> = (0..p.len()).filter(|&i| on_hull[i]).collect();
    let mut out: Vec<Vec3> = vertices
        .iter()
        .filter(|&&i| {
            let len = dir[i].norm();
            len > 0.0 && {
                let u = dir[i] * (1.0 / len);
                vertices.iter().all(|&j| {
                    let d = p[j] - p[i];
                    j == i || u.dot(&d) < -CORNER_TOL * d.norm()
                })
            }
        })
        .map(|&i| p[i])
        .collect();
    out.sort_by(|a, b| a.0[2].total_cmp(&b.0[2]).then(a.0[1].total_cmp(&b.0[1])).then(a.0[0].total_cmp(&b.0[0])));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An axis-aligned box [0, a] × [0, b] × [0, c] with outward faces.
    pub(crate) fn box_mesh(a: f64, b: f64, c: f64) -> Mesh {
        let vertices = (0..8)
            .map(|k| {
                Vec3::new(
                    if k & 1 != 0 { a } else { 0.0 },
                    if k & 2 != 0 { b } else { 0.0 },
                    if k & 4 != 0 { c } else { 0.0 },
                )
            })
            .collect();
        // corners k = x + 2y + 4z; quads counter-clockwise from outside
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let faces = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        Mesh { source: "box".into(), vertices, faces }
    }

    #[test]
    fn jacobi_diagonalises_and_sorts() {
        let r = Mat3::from_rpy(0.3, -0.7, 1.1);
        let a = r.mul_mat(&diag3(Vec3::new(1.0, 3.0, 2.0))).mul_mat_tr(&r);
        let (ev, q) = jacobi_eigen(&a);
        assert!((ev[0] - 3.0).abs() < 1e-12 && (ev[1] - 2.0).abs() < 1e-12 && (ev[2] - 1.0).abs() < 1e-12, "{ev:?}");
        let rq = Mat3::from_unit_quaternion(&q);
        let back = rq.mul_mat(&diag3(Vec3(ev))).mul_mat_tr(&rq);
        for i in 0..3 {
            for j in 0..3 {
                // MuJoCo stops at an off-diagonal entry below 1e-7 of the largest diagonal one:
                // the axes are that accurate, the eigenvalues (second order) far more
                assert!((back.0[i][j] - a.0[i][j]).abs() < 1e-6, "{back:?} vs {a:?}");
            }
        }
    }

    #[test]
    fn hull_vertices_of_a_box_are_its_corners() {
        // a box with interior points, points on its faces and edges, and copies of its corners
        let mut m = box_mesh(1.0, 2.0, 3.0);
        let mut rng = crate::Rng::new(11);
        let mut p = Vec::new();
        for _ in 0..40 {
            p.push(Vec3::new(rng.range(0.1, 0.9), rng.range(0.1, 1.9), rng.range(0.1, 2.9)));
            p.push(Vec3::new(rng.range(0.0, 1.0), rng.range(0.0, 2.0), 3.0));
            p.push(Vec3::new(0.0, rng.range(0.0, 2.0), 0.0));
        }
        p.extend(m.vertices.iter().rev().copied());
        m.vertices.splice(0..0, p);
        let hull = convex_hull_vertices(&m.vertices, "box").unwrap();
        let corners = box_mesh(1.0, 2.0, 3.0).vertices;
        assert_eq!(hull.len(), 8, "{hull:?}");
        // the corners in the order of their index k = x + 2y + 4z
        assert_eq!(hull, corners);
        assert!(convex_hull_vertices(&corners[..3], "three").unwrap_err().to_string().contains("at least 4"));
        let flat: Vec<Vec3> = corners.iter().map(|v| Vec3::new(v.0[0], v.0[1], 0.0)).collect();
        assert!(convex_hull_vertices(&flat, "flat").unwrap_err().to_string().contains("coplanar"));
        let mut bad = corners.clone();
        bad[5] = Vec3::new(f64::NAN, 0.0, 0.0);
        assert!(convex_hull_vertices(&bad, "nan").unwrap_err().to_string().contains("vertex 6 is not finite"));
    }

    #[test]
    fn hull_of_a_box_with_interior_points() {
        let mut m = box_mesh(1.0, 2.0, 3.0);
        let mut rng = crate::Rng::new(7);
        for _ in 0..50 {
            m.vertices.push(Vec3::new(rng.range(0.1, 0.9), rng.range(0.1, 1.9), rng.range(0.1, 2.9)));
        }
        let hull = convex_hull(&m.vertices, "box").unwrap();
        assert!(hull.iter().flatten().all(|&i| i < 8), "an interior point on the hull");
        m.faces = hull;
        let r = mass_properties(&m, InertiaMode::Exact).unwrap();
        assert!((r.measure - 6.0).abs() < 1e-12, "{}", r.measure);
    }
}
