//! URDF reader: builds a [`Model`] from a URDF file or string.
//!
//! Our own reader on `roxmltree`, so that every error names the file, the line and the element.
//! Fixed joints are merged: the child link's inertia is added to the moving body that carries it
//! (parallel-axis theorem) and the link stays addressable as a [`Frame`]. Tags other than `<link>`
//! and `<joint>` (materials, `<gazebo>`, `<transmission>`, …) are ignored.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::joints::JointModel;
use crate::model::builder::JointSpec;
use crate::model::{Frame, Model};
use crate::spatial::{Inertia, Mat3, Transform, Vec3};

/// Options for loading a URDF.
#[derive(Clone, Debug)]
pub struct UrdfOptions {
    /// Attach the URDF root link to the world by a free-flyer joint named `root_joint` (a URDF
    /// joint of that name is then refused, with its line).
    pub floating_base: bool,
    /// Gravity in the world frame (m/s²).
    pub gravity: Vec3,
    /// Refuse what is otherwise loaded with a warning because other tools load it too: a link
    /// inertia that is positive definite but breaks the triangle inequality of its principal
    /// moments (Pinocchio and urdfdom accept it), a lower limit above the upper one (pybullet's
    /// "no limit"), a number with a stray `.` at its end (pybullet reads it).
    pub strict: bool,
    /// Couple every joint with a `<mimic joint multiplier offset>` to the joint it names,
    /// `q = multiplier · q_joint + offset`: its coordinate leaves q and v, and every algorithm
    /// honours the coupling ([`crate::model::mimic`]). Without it (the default) a mimic joint is
    /// loaded as an independent joint, with a warning.
    pub mimic: bool,
    /// The folder of the URDF file: relative `<collision>` mesh file names are relative to it,
    /// and `package://` names are looked up in the folders above it (see [`resolve_mesh_path`]).
    /// `None`: the working directory for relative names, no folders above for packages.
    /// [`model_from_urdf_file`] sets it to the file's folder when it is `None`.
    pub base_dir: Option<PathBuf>,
    /// Folders searched first for the package `PKG` of a `package://PKG/…` mesh file name: each
    /// folder's `PKG` subfolder (or the folder itself when it is named `PKG`, or its
    /// `share/PKG`), before the folders above [`UrdfOptions::base_dir`].
    pub package_dirs: Vec<PathBuf>,
}

impl Default for UrdfOptions {
    fn default() -> Self {
        UrdfOptions {
            floating_base: false,
            gravity: Vec3::new(0.0, 0.0, -9.81),
            strict: false,
            mimic: false,
            base_dir: None,
            package_dirs: Vec::new(),
        }
    }
}

/// Reads a URDF file into a [`Model`]; its `<collision>` meshes are found relative to its folder
/// (unless `opts.base_dir` says otherwise).
pub fn model_from_urdf_file(path: &str, opts: &UrdfOptions) -> Result<Model> {
    let mut opts = opts.clone();
    if opts.base_dir.is_none() {
        opts.base_dir = Some(Path::new(path).parent().map(Path::to_path_buf).unwrap_or_default());
    }
    model_from_urdf_str(&read_urdf_file(path)?, path, &opts)
}

/// The file a URDF mesh `filename` names, or `None` when no such file exists, looked up as the
/// HTML replay looks up visual meshes (`treedyn.replay.resolve_mesh_path`):
/// - `package://PKG/rest`: `rest` under the folder of package `PKG`, the first that holds it
///   among: for each folder `D` of `package_dirs`, then of the folders above `base_dir` (itself
///   included, up to the root), then of `ROS_PACKAGE_PATH` and `AMENT_PREFIX_PATH`: `D` itself
///   when it is named `PKG`, `D/PKG`, `D/share/PKG`;
/// - `file://` is stripped; `model://` names nothing;
/// - a relative name is relative to `base_dir` (the working directory when `None`).
pub fn resolve_mesh_path(filename: &str, base_dir: Option<&Path>, package_dirs: &[PathBuf]) -> Option<PathBuf> {
    let f = filename.trim();
    let f = f.strip_prefix("file://").unwrap_or(f);
    if let Some(rest) = f.strip_prefix("package://") {
        let (pkg, sub) = rest.split_once('/').unwrap_or((rest, ""));
        let in_dir = |d: &Path| -> Vec<PathBuf> {
            let mut out = Vec::new();
            if d.file_name().is_some_and(|n| n == pkg) {
                out.push(d.to_path_buf());
            }
            out.push(d.join(pkg));
            out.push(d.join("share").join(pkg));
            out
        };
        let mut dirs: Vec<PathBuf> = package_dirs.to_vec();
        if let Some(b) = base_dir {
            let b = std::path::absolute(b).unwrap_or_else(|_| b.to_path_buf());
            dirs.extend(b.ancestors().map(Path::to_path_buf));
        }
        for var in ["ROS_PACKAGE_PATH", "AMENT_PREFIX_PATH"] {
            if let Some(v) = std::env::var_os(var) {
                dirs.extend(std::env::split_paths(&v).filter(|d| !d.as_os_str().is_empty()));
            }
        }
        return dirs.iter().flat_map(|d| in_dir(d)).map(|c| c.join(sub)).find(|p| p.is_file());
    }
    if f.starts_with("model://") {
        return None;
    }
    let p = Path::new(f);
    let p = if p.is_absolute() { p.to_path_buf() } else { base_dir.unwrap_or(Path::new(".")).join(p) };
    p.is_file().then_some(p)
}

/// The text of the URDF file `path`. A file that is not UTF-8 (a Latin-1 comment, say) is an
/// error naming the line and the first offending byte.
pub fn read_urdf_file(path: &str) -> Result<String> {
    crate::io::read_text(path, |line, message| Error::Urdf { source: path.into(), line: Some(line), element: "file".into(), message })
}

struct LinkData {
    name: String,
    line: u32,
    inertia: Inertia,
    /// Line and problem when the link's own inertia tensor is not physically consistent.
    problem: Option<(u32, InertiaProblem)>,
    /// The `<collision>` primitives: placement in the link frame and shape.
    collisions: Vec<(Transform, crate::model::Shape)>,
    /// The `<collision>` elements not kept (meshes, …), for [`Model::collision_skipped`].
    skipped: Vec<String>,
}

/// Why a rotational inertia about the centre of mass is impossible.
#[derive(Clone, Debug)]
enum InertiaProblem {
    /// Not positive semi-definite, or singular and breaking the triangle inequality: refused
    /// (unless the link is welded to a body whose merged inertia is valid).
    Refused(String),
    /// Positive definite, but the principal moments break the triangle inequality `I₁ + I₂ ≥ I₃`
    /// that every mass distribution satisfies. The dynamics stay well defined (M stays positive
    /// definite), which is why Pinocchio and urdfdom load such files: rounded or hand-tuned
    /// tensors in real URDFs break it by a few percent. Loaded with a warning unless strict.
    Triangle(String),
}

impl InertiaProblem {
    fn message(&self) -> &str {
        match self {
            InertiaProblem::Refused(m) | InertiaProblem::Triangle(m) => m,
        }
    }
}

/// Why a rotational inertia about the centre of mass is impossible, if it is: not positive
/// semi-definite, or principal moments violating the triangle inequality.
fn inertia_problem(i: &Mat3) -> Option<InertiaProblem> {
    let e = i.symmetric_eigenvalues();
    let scale = e[2].abs().max(1e-12);
    if e[0] < -1e-9 * scale - 1e-12 {
        return Some(InertiaProblem::Refused(format!(
            "inertia tensor is not positive semi-definite (principal moments {:e}, {:e}, {:e})",
            e[0], e[1], e[2]
        )));
    }
    if e[0] + e[1] < e[2] - 1e-6 * scale - 1e-12 {
        let msg = format!(
            "inertia tensor violates the triangle inequality: principal moments {:e} + {:e} < {:e} (by {:.2} %)",
            e[0],
            e[1],
            e[2],
            100.0 * (e[2] - e[0] - e[1]) / e[2]
        );
        let definite = e[0] > 1e-9 * scale;
        return Some(if definite { InertiaProblem::Triangle(msg) } else { InertiaProblem::Refused(msg) });
    }
    None
}

struct JointData {
    name: String,
    /// Line of the `<joint>` element.
    line: u32,
    kind: String,
    parent: usize,
    child: usize,
    origin: Transform,
    axis: Vec3,
    lower: f64,
    upper: f64,
    effort: f64,
    velocity: f64,
    damping: f64,
    friction: f64,
    /// With `UrdfOptions::mimic`: the `<mimic>` element's line, joint, multiplier and offset.
    mimic: Option<(u32, String, f64, f64)>,
}

struct Reader<'a> {
    source: &'a str,
    /// Byte offset of the start of every line.
    line_starts: Vec<usize>,
    /// Refuse what is otherwise fixed up with a warning.
    strict: bool,
    /// Warnings about numbers read leniently (see [`Reader::floats`]).
    fixups: std::cell::RefCell<Vec<String>>,
    /// Where `<collision>` mesh files are looked up ([`resolve_mesh_path`]).
    base_dir: Option<&'a Path>,
    package_dirs: &'a [PathBuf],
    /// The convex hulls of the collision meshes read (for [`Model::collision_meshes`]), and
    /// the index of each (file, scale) among them.
    hulls: std::cell::RefCell<Hulls>,
}

/// The collision hulls read, and the index among them of each (file, scale bits).
type Hulls = (Vec<crate::model::CollisionMesh>, HashMap<(PathBuf, [u64; 3]), usize>);

impl<'a> Reader<'a> {
    fn line(&self, node: roxmltree::Node) -> u32 {
        self.line_starts.partition_point(|&s| s <= node.range().start) as u32
    }
    fn err(&self, node: roxmltree::Node, element: &str, message: String) -> Error {
        Error::Urdf { source: self.source.into(), line: Some(self.line(node)), element: element.into(), message }
    }
    /// Parses `n` whitespace-separated finite numbers from attribute `attr` of `node`. A number
    /// with a stray `.` at its end (`-1.57.`, in pybullet's biped2d_pybullet.urdf, which pybullet
    /// reads as C's `atof` does) is read without it, with a warning; `strict` refuses it.
    fn floats(&self, node: roxmltree::Node, attr: &str, n: usize, element: &str) -> Result<Option<Vec<f64>>> {
        let Some(text) = node.attribute(attr) else { return Ok(None) };
        let tag = node.tag_name().name();
        let mut out = Vec::with_capacity(n);
        for tok in text.split_whitespace() {
            let stray_dot = tok.strip_suffix('.').filter(|t| t.contains('.') && !self.strict).and_then(|t| t.parse::<f64>().ok());
            match tok.parse::<f64>() {
                Ok(x) if x.is_finite() => out.push(x),
                Err(_) if stray_dot.is_some_and(f64::is_finite) => {
                    let x = stray_dot.unwrap_or_default();
                    let mut warnings = self.fixups.borrow_mut();
                    warnings.push(format!(
                        "{}:{}: {element}: {tag} {attr} '{tok}' read as {x} (a stray '.' at its end); strict refuses it",
                        self.source,
                        self.line(node)
                    ));
                    out.push(x);
                }
                Ok(_) => {
                    return Err(self.err(node, element, format!("{tag} {attr} '{tok}' is not a finite number")))
                }
                Err(_) => {
                    let hint = if tok.contains("${") || tok.contains("$(") {
                        " (an unexpanded xacro expression: run xacro on the file first)"
                    } else {
                        ""
                    };
                    return Err(self.err(node, element, format!("{tag} {attr} '{tok}' is not a number{hint}")));
                }
            }
        }
        if out.len() != n {
            return Err(self.err(
                node,
                element,
                format!("{tag} {attr} '{text}' has {} numbers, expected {n}", out.len()),
            ));
        }
        Ok(Some(out))
    }
    fn float(&self, node: roxmltree::Node, attr: &str, element: &str) -> Result<Option<f64>> {
        Ok(self.floats(node, attr, 1, element)?.map(|v| v[0]))
    }
    fn origin(&self, parent: roxmltree::Node, element: &str) -> Result<Transform> {
        let Some(o) = child(parent, "origin") else { return Ok(Transform::IDENTITY) };
        let xyz = self.floats(o, "xyz", 3, element)?.unwrap_or(vec![0.0; 3]);
        let rpy = self.floats(o, "rpy", 3, element)?.unwrap_or(vec![0.0; 3]);
        Ok(Transform::from_xyz_rpy([xyz[0], xyz[1], xyz[2]], [rpy[0], rpy[1], rpy[2]]))
    }

    fn link(&self, node: roxmltree::Node, warnings: &mut Vec<String>) -> Result<LinkData> {
        let name = node
            .attribute("name")
            .ok_or_else(|| self.err(node, "link", "has no 'name' attribute".into()))?
            .to_string();
        let el = format!("link '{name}'");
        let mut inertia = Inertia::ZERO;
        let mut problem = None;
        let source = self.source;
        if let Some(inl) = child(node, "inertial") {
            let origin = self.origin(inl, &el)?;
            let mass = match child(inl, "mass") {
                Some(m) => self.float(m, "value", &el)?.ok_or_else(|| self.err(m, &el, "mass has no 'value'".into()))?,
                None => {
                    warnings.push(format!(
                        "{source}:{}: link '{name}' has an <inertial> without <mass>: loaded massless",
                        self.line(inl)
                    ));
                    0.0
                }
            };
            if mass < 0.0 {
                return Err(self.err(inl, &el, format!("negative mass {mass}")));
            }
            let mut i = Mat3::ZERO;
            if let Some(t) = child(inl, "inertia") {
                let get = |a: &str| -> Result<f64> { Ok(self.float(t, a, &el)?.unwrap_or(0.0)) };
                let (ixx, ixy, ixz, iyy, iyz, izz) =
                    (get("ixx")?, get("ixy")?, get("ixz")?, get("iyy")?, get("iyz")?, get("izz")?);
                i = Mat3([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]);
                // judged after merging: a bad tensor on a link welded to a real body is harmless
                problem = inertia_problem(&i).map(|m| (self.line(t), m));
            }
            // inertia given about the COM in the inertial frame: rotate into the link frame
            inertia = Inertia::from_mass_com_inertia(mass, origin.trans, i.rotate(&origin.rot));
            if !inertia_is_finite(&inertia) {
                return Err(self.err(
                    inl,
                    &el,
                    format!(
                        "inertia overflows: mass {mass:e} at ({:e}, {:e}, {:e}) from the link origin gives a non-finite spatial inertia",
                        origin.trans.0[0], origin.trans.0[1], origin.trans.0[2]
                    ),
                ));
            }
        } else if child(node, "collision").is_some() {
            warnings.push(format!(
                "{source}:{}: link '{name}' has <collision> geometry but no <inertial>: loaded massless",
                self.line(node)
            ));
        }
        let mut skipped = Vec::new();
        let collisions = self.collisions(node, &el, &name, &mut skipped)?;
        Ok(LinkData { name, line: self.line(node), inertia, problem, collisions, skipped })
    }

    /// A link's `<collision>` primitives (sphere, box, cylinder, capsule) with their origins; a
    /// mesh (or anything else) is skipped with a warning naming the file, line and link.
    fn collisions(&self, node: roxmltree::Node, el: &str, name: &str, skipped: &mut Vec<String>) -> Result<Vec<(Transform, crate::model::Shape)>> {
        use crate::model::Shape;
        let mut out = Vec::new();
        for c in node.children().filter(|c| c.is_element() && c.tag_name().name() == "collision") {
            let origin = self.origin(c, el)?;
            let Some(g) = child(c, "geometry").and_then(|g| g.children().find(|x| x.is_element())) else {
                skipped.push(format!("{}:{}: link '{name}': a <collision> without geometry", self.source, self.line(c)));
                continue;
            };
            let positive = |attr: &str| -> Result<f64> {
                let v = self.float(g, attr, el)?.ok_or_else(|| self.err(g, el, format!("<{}> has no '{attr}'", g.tag_name().name())))?;
                if !(v > 0.0 && v.is_finite()) {
                    return Err(self.err(g, el, format!("<{}> {attr} must be positive and finite, got {v}", g.tag_name().name())));
                }
                Ok(v)
            };
            let shape = match g.tag_name().name() {
                "sphere" => Shape::Sphere { radius: positive("radius")? },
                "cylinder" => Shape::Cylinder { radius: positive("radius")?, half_length: positive("length")? / 2.0 },
                "capsule" => Shape::Capsule { radius: positive("radius")?, half_length: positive("length")? / 2.0 },
                "box" => {
                    let s = self.floats(g, "size", 3, el)?.ok_or_else(|| self.err(g, el, "<box> has no 'size'".into()))?;
                    if !s.iter().all(|x| *x > 0.0 && x.is_finite()) {
                        return Err(self.err(g, el, format!("<box> size must be three positive numbers, got {s:?}")));
                    }
                    Shape::Box { half: [s[0] / 2.0, s[1] / 2.0, s[2] / 2.0] }
                }
                "mesh" => match self.collision_mesh(g, el) {
                    Ok(hull) => Shape::Mesh { hull },
                    Err(why) => {
                        skipped.push(format!("{}:{}: link '{name}': <collision> <mesh>: {why}", self.source, self.line(g)));
                        continue;
                    }
                },
                other => {
                    skipped.push(format!("{}:{}: link '{name}': <collision> <{other}>", self.source, self.line(g)));
                    continue;
                }
            };
            out.push((origin, shape));
        }
        Ok(out)
    }

    /// The index in `self.hulls` of the convex hull of the `<mesh filename scale>` element `g`
    /// (read once per file and scale), or why it cannot be used: no or an unknown file name, a
    /// bad scale, a file that is not found or not read, a hull that cannot be built.
    fn collision_mesh(&self, g: roxmltree::Node, el: &str) -> std::result::Result<usize, String> {
        use crate::io::mesh::{convex_hull_vertices, read_mesh, MeshFormat};
        let filename = g.attribute("filename").ok_or("no 'filename'")?;
        let scale = match self.floats(g, "scale", 3, el) {
            Ok(s) => s.map_or([1.0; 3], |s| [s[0], s[1], s[2]]),
            Err(Error::Urdf { message, .. }) => return Err(message),
            Err(e) => return Err(e.to_string()),
        };
        let path = resolve_mesh_path(filename, self.base_dir, self.package_dirs).ok_or_else(|| {
            format!(
                "mesh file '{filename}' not found{}",
                if filename.trim().starts_with("package://") { " (looked up as package_dirs, the folders above the URDF, ROS_PACKAGE_PATH and AMENT_PREFIX_PATH say)" } else { "" }
            )
        })?;
        let key = (path.clone(), scale.map(f64::to_bits));
        if let Some(&k) = self.hulls.borrow().1.get(&key) {
            return Ok(k);
        }
        // COLLADA is read for URDF collision meshes only (MuJoCo, so MJCF, takes no .dae)
        let collada = path.extension().and_then(|e| e.to_str()).is_some_and(|e| e.eq_ignore_ascii_case("dae"));
        if !collada && MeshFormat::from_path(&path).is_none() {
            return Err(format!("mesh file '{}': the format is not read for collision (STL, OBJ, MSH and COLLADA .dae are)", path.display()));
        }
        let mesh = if collada { crate::io::collada::read_collada(&path, scale) } else { read_mesh(&path, scale) };
        let mesh = mesh.map_err(|e| e.to_string())?;
        let vertices = convex_hull_vertices(&mesh.vertices, &mesh.source).map_err(|e| e.to_string())?;
        let mut h = self.hulls.borrow_mut();
        let k = h.0.len();
        h.0.push(crate::model::CollisionMesh::new(mesh.source, vertices));
        h.1.insert(key, k);
        Ok(k)
    }
}

fn inertia_is_finite(i: &Inertia) -> bool {
    i.mass.is_finite() && i.h.is_finite() && i.i_o.is_finite()
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| c.is_element() && c.tag_name().name() == tag)
}

/// The quirks of real files that urdfdom reads past and so does treedyn, each with a warning:
/// an XML declaration after blank lines (or after a byte-order mark and blank lines), which XML
/// forbids, is blanked out in place (so that every line keeps its number); NUL bytes at the end of
/// the file (a C string written out whole) are dropped. Anything else is left to the XML parser.
fn fix_up_text<'a>(xml: &'a str, source: &str, warnings: &mut Vec<String>) -> std::borrow::Cow<'a, str> {
    let mut text = std::borrow::Cow::Borrowed(xml);
    let body = xml.trim_end_matches(|c: char| c == '\0' || c.is_ascii_whitespace());
    let nuls = xml[body.len()..].matches('\0').count();
    if nuls > 0 {
        warnings.push(format!("{source}: {nuls} NUL byte(s) at the end of the file ignored"));
        text = std::borrow::Cow::Owned(body.to_string());
    }
    let lead = text.len() - text.trim_start_matches('\u{feff}').trim_start().len();
    let has_space = text[..lead].trim_start_matches('\u{feff}').chars().next().is_some();
    if has_space && text[lead..].starts_with("<?xml") {
        if let Some(end) = text[lead..].find("?>") {
            let line = 1 + text[..lead].matches('\n').count();
            warnings.push(format!(
                "{source}:{line}: the XML declaration comes after blank lines, which XML does not allow; read as if it came first"
            ));
            let mut s = text.into_owned();
            let blank: String = s[lead..lead + end + 2].chars().map(|c| if c == '\n' { '\n' } else { ' ' }).collect();
            s.replace_range(lead..lead + end + 2, &blank);
            text = std::borrow::Cow::Owned(s);
        }
    }
    text
}

/// Reads a URDF document into a [`Model`]. `source` names it in error messages (a path, or
/// `<string>`).
pub fn model_from_urdf_str(xml: &str, source: &str, opts: &UrdfOptions) -> Result<Model> {
    let mut warnings = Vec::new();
    let fixed = fix_up_text(xml, source, &mut warnings);
    let xml: &str = &fixed;
    let doc = crate::io::parse_xml(xml, source, "a URDF")?;
    let line_starts = std::iter::once(0).chain(xml.match_indices('\n').map(|(i, _)| i + 1)).collect();
    let r = Reader {
        source,
        line_starts,
        strict: opts.strict,
        fixups: Default::default(),
        base_dir: opts.base_dir.as_deref(),
        package_dirs: &opts.package_dirs,
        hulls: Default::default(),
    };
    let robot = doc.root_element();
    if robot.tag_name().name() != "robot" {
        return Err(r.err(robot, "document", format!("root element is <{}>, expected <robot>", robot.tag_name().name())));
    }
    let robot_name = robot.attribute("name").unwrap_or("robot").to_string();

    // links
    let mut links: Vec<LinkData> = Vec::new();
    let mut link_index: HashMap<String, usize> = HashMap::new();
    for node in robot.children().filter(|n| n.is_element() && n.tag_name().name() == "link") {
        let l = r.link(node, &mut warnings)?;
        if let Some(&prev) = link_index.get(&l.name) {
            return Err(r.err(node, &format!("link '{}'", l.name), format!("is defined twice (first on line {})", links[prev].line)));
        }
        link_index.insert(l.name.clone(), links.len());
        links.push(l);
    }
    if links.is_empty() {
        return Err(Error::Urdf { source: source.into(), line: None, element: format!("robot '{robot_name}'"), message: "has no links".into() });
    }

    // joints
    let mut joints: Vec<JointData> = Vec::new();
    let mut joint_names: HashMap<String, u32> = HashMap::new();
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    for node in robot.children().filter(|n| n.is_element() && n.tag_name().name() == "joint") {
        let name = node
            .attribute("name")
            .ok_or_else(|| r.err(node, "joint", "has no 'name' attribute".into()))?
            .to_string();
        let el = format!("joint '{name}'");
        if let Some(l) = joint_names.get(&name) {
            return Err(r.err(node, &el, format!("is defined twice (first on line {l})")));
        }
        if opts.floating_base && name == "root_joint" {
            return Err(r.err(node, &el, "has the name of the free-flyer joint that floating_base adds at the root: rename it".into()));
        }
        joint_names.insert(name.clone(), r.line(node));
        let kind = node.attribute("type").ok_or_else(|| r.err(node, &el, "has no 'type' attribute".into()))?.to_string();
        if !["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "spherical"].contains(&kind.as_str()) {
            return Err(r.err(
                node,
                &el,
                format!("unknown joint type '{kind}' (expected revolute, continuous, prismatic, fixed, floating, planar or spherical)"),
            ));
        }
        let link_of = |tag: &str| -> Result<usize> {
            let n = child(node, tag).ok_or_else(|| r.err(node, &el, format!("has no <{tag}> element")))?;
            let ln = n.attribute("link").ok_or_else(|| r.err(n, &el, format!("<{tag}> has no 'link' attribute")))?;
            link_index.get(ln).copied().ok_or_else(|| r.err(n, &el, format!("{tag} link '{ln}' does not exist")))
        };
        let parent = link_of("parent")?;
        let childl = link_of("child")?;
        if parent == childl {
            return Err(r.err(node, &el, format!("link '{}' is its own parent", links[parent].name)));
        }
        if let Some(prev) = parent_joint[childl] {
            return Err(r.err(
                node,
                &el,
                format!("link '{}' has two parents: joints '{}' and '{}'", links[childl].name, joints[prev].name, name),
            ));
        }
        let origin = r.origin(node, &el)?;
        let mut axis = Vec3::new(1.0, 0.0, 0.0);
        if let Some(a) = child(node, "axis") {
            if let Some(v) = r.floats(a, "xyz", 3, &el)? {
                // the norm scaled by the largest component, so that it neither overflows (1e300)
                // nor underflows (1e-170)
                let big = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let scaled = if big > 0.0 { Vec3::new(v[0] / big, v[1] / big, v[2] / big) } else { Vec3::ZERO };
                let n = big * scaled.norm();
                if n < 1e-12 && matches!(kind.as_str(), "revolute" | "continuous" | "prismatic" | "planar") {
                    return Err(r.err(a, &el, "axis is the zero vector".into()));
                }
                if n >= 1e-12 {
                    axis = scaled * (1.0 / scaled.norm());
                }
            }
        }
        let (mut lower, mut upper) = (f64::NEG_INFINITY, f64::INFINITY);
        let (mut effort, mut velocity) = (f64::INFINITY, f64::INFINITY);
        if let Some(l) = child(node, "limit") {
            if kind == "revolute" || kind == "prismatic" {
                let lo = r.float(l, "lower", &el)?;
                let up = r.float(l, "upper", &el)?;
                let missing: Vec<&str> =
                    [("lower", lo), ("upper", up)].iter().filter(|(_, x)| x.is_none()).map(|(n, _)| *n).collect();
                (lower, upper) = (lo.unwrap_or(0.0), up.unwrap_or(0.0));
                if !missing.is_empty() {
                    warnings.push(format!(
                        "{source}:{}: joint '{name}' ({kind}): <limit> has no '{}': taken as 0 (the URDF default), so the position range is [{lower}, {upper}]",
                        r.line(l),
                        missing.join("' or '"),
                    ));
                }
                if lower > upper && r.strict {
                    return Err(r.err(l, &el, format!("limit lower {lower} is above upper {upper}")));
                }
                if lower > upper {
                    warnings.push(format!(
                        "{source}:{}: joint '{name}' ({kind}): limit lower {lower} is above upper {upper}: read as no position limit, as pybullet does (its convention for an unlimited joint); strict refuses it",
                        r.line(l)
                    ));
                    (lower, upper) = (f64::NEG_INFINITY, f64::INFINITY);
                }
            }
            if kind != "revolute" && kind != "prismatic" && kind != "fixed" && kind != "spherical"
                && (l.attribute("lower").is_some() || l.attribute("upper").is_some())
            {
                warnings.push(format!(
                    "{source}:{}: joint '{name}' ({kind}): <limit> lower/upper ignored: a {kind} joint has no position limits",
                    r.line(l)
                ));
            }
            if let Some(e) = r.float(l, "effort", &el)? {
                if e < 0.0 {
                    return Err(r.err(l, &el, format!("limit effort {e} is negative")));
                }
                effort = e;
            }
            if let Some(v) = r.float(l, "velocity", &el)? {
                if v < 0.0 {
                    return Err(r.err(l, &el, format!("limit velocity {v} is negative")));
                }
                velocity = v;
            }
        } else if kind == "revolute" || kind == "prismatic" {
            warnings.push(format!(
                "{source}:{}: joint '{name}' ({kind}) has no <limit>: loaded without position, velocity or effort limits",
                r.line(node)
            ));
        }
        let (mut damping, mut friction) = (0.0, 0.0);
        if let Some(d) = child(node, "dynamics") {
            damping = r.float(d, "damping", &el)?.unwrap_or(0.0);
            friction = r.float(d, "friction", &el)?.unwrap_or(0.0);
            if damping < 0.0 || friction < 0.0 {
                return Err(r.err(d, &el, format!("dynamics damping {damping} / friction {friction} must not be negative")));
            }
        }
        if kind == "spherical" {
            // pybullet's extension: a ball joint, which turns about every axis and has no position
            // limits (pybullet reads lower/upper/twist as cone limits)
            let bounds = child(node, "limit").is_some_and(|l| ["lower", "upper", "twist"].iter().any(|a| l.attribute(*a).is_some()));
            let ignored: Vec<&str> =
                [("<axis>", child(node, "axis").is_some()), ("<limit> lower/upper/twist", bounds)].iter().filter(|x| x.1).map(|x| x.0).collect();
            if !ignored.is_empty() {
                warnings.push(format!(
                    "{source}:{}: joint '{name}' (spherical): {} ignored: a ball joint turns about every axis and has no position limits",
                    r.line(node),
                    ignored.join(" and "),
                ));
            }
        }
        let mut mimic = None;
        if let Some(m) = child(node, "mimic").filter(|_| opts.mimic) {
            let primary = m.attribute("joint").ok_or_else(|| r.err(m, &el, "<mimic> has no 'joint' attribute".into()))?;
            let multiplier = r.float(m, "multiplier", &el)?.unwrap_or(1.0);
            let offset = r.float(m, "offset", &el)?.unwrap_or(0.0);
            mimic = Some((r.line(m), primary.to_string(), multiplier, offset));
        } else if let Some(m) = child(node, "mimic") {
            warnings.push(format!(
                "{source}:{}: joint '{name}' mimics joint '{}' (multiplier {}, offset {}): loaded as an independent joint, the coupling is ignored",
                r.line(node),
                m.attribute("joint").unwrap_or("?"),
                m.attribute("multiplier").unwrap_or("1"),
                m.attribute("offset").unwrap_or("0"),
            ));
        }
        parent_joint[childl] = Some(joints.len());
        joints.push(JointData {
            name,
            line: r.line(node),
            kind,
            parent,
            child: childl,
            origin,
            axis,
            lower,
            upper,
            effort,
            velocity,
            damping,
            friction,
            mimic,
        });
    }

    warnings.extend(r.fixups.take());

    // the tree: exactly one root, everything reachable from it
    let roots: Vec<usize> = (0..links.len()).filter(|&l| parent_joint[l].is_none()).collect();
    if roots.is_empty() {
        return Err(Error::Urdf {
            source: source.into(),
            line: None,
            element: format!("robot '{robot_name}'"),
            message: "has no root link: every link has a parent, so the joints form a cycle".into(),
        });
    }
    if roots.len() > 1 {
        let names: Vec<String> = roots.iter().map(|&l| format!("'{}'", links[l].name)).collect();
        return Err(Error::Urdf {
            source: source.into(),
            line: Some(links[roots[1]].line),
            element: format!("robot '{robot_name}'"),
            message: format!("has several root links ({}): a URDF tree has exactly one", names.join(", ")),
        });
    }
    let root = roots[0];
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); links.len()];
    for (ji, j) in joints.iter().enumerate() {
        children[j.parent].push(ji);
    }

    // build bodies in depth-first order (parent before child)
    let mut m = if opts.floating_base {
        let mut m = Model::with_root(&robot_name, "universe", opts.gravity, warnings);
        let root_joint = JointSpec::free("root_joint", "floating", JointModel::Floating, Transform::IDENTITY);
        m.add_body(0, &links[root].name, &root_joint);
        m
    } else {
        Model::with_root(&robot_name, &links[root].name, opts.gravity, warnings)
    };
    let root_body = if opts.floating_base { 1 } else { 0 };
    let mut visited = vec![false; links.len()];
    // depth-first, bodies numbered when first visited (pre-order, children in document order), so
    // that every subtree is a contiguous range of bodies and of coordinates.
    // Stack entries: (link, the moving joint reaching it if any, body it hangs from, placement of
    // the link — or of the moving joint's frame — in that body)
    let mut stack: Vec<(usize, Option<usize>, usize, Transform)> = vec![(root, None, root_body, Transform::IDENTITY)];
    while let Some((l, joint, hang, placement)) = stack.pop() {
        visited[l] = true;
        let (body, bml) = match joint {
            Some(ji) => (m.add_body(hang, &links[l].name, &joints[ji].spec(placement)), Transform::IDENTITY),
            None => (hang, placement),
        };
        let link = &links[l];
        m.inertias[body] += link.inertia.act(&bml);
        m.frames.push(Frame { name: link.name.clone(), body, placement: bml, inertia: link.inertia });
        m.collision_skipped.extend(link.skipped.iter().cloned());
        for (origin, shape) in &link.collisions {
            m.collision.push(crate::model::CollisionGeom { name: link.name.clone(), body, placement: bml.compose(origin), shape: *shape });
        }
        // children pushed in reverse so that they pop (and are numbered) in document order
        for &ji in children[l].iter().rev() {
            let j = &joints[ji];
            let moving = if j.kind == "fixed" { None } else { Some(ji) };
            let placement = bml.compose(&j.origin);
            if !(placement.rot.is_finite() && placement.trans.is_finite()) {
                // each origin is finite, but a chain of fixed joints can add up past f64
                return Err(Error::Urdf {
                    source: source.into(),
                    line: Some(j.line),
                    element: format!("joint '{}'", j.name),
                    message: format!(
                        "origin places link '{}' at a non-finite position in body '{}' (the chain of fixed-joint origins overflows)",
                        links[j.child].name, m.body_names[body]
                    ),
                });
            }
            stack.push((j.child, moving, body, placement));
        }
    }
    if let Some(l) = (0..links.len()).find(|&l| !visited[l]) {
        return Err(Error::Urdf {
            source: source.into(),
            line: Some(links[l].line),
            element: format!("link '{}'", links[l].name),
            message: "is not reachable from the root link: the joints form a cycle".into(),
        });
    }
    check_body_inertias(&mut m, &links, source, opts.strict)?;
    m.collision_meshes = r.hulls.take().0;
    m.finish_topology();
    couple_mimic_joints(&mut m, &joints, source)?;
    Ok(m)
}

/// Couples the joints read with a `<mimic>` (with `UrdfOptions::mimic`) to the joints they name;
/// an error names the file, the `<mimic>`'s line and the joint: a joint that does not exist or is
/// fixed, a mimic or primary that is not a one-coordinate joint, a cycle.
fn couple_mimic_joints(m: &mut Model, joints: &[JointData], source: &str) -> Result<()> {
    let mut specs = Vec::new();
    let mut at = Vec::new();
    for j in joints {
        let Some((line, primary, multiplier, offset)) = &j.mimic else { continue };
        let err = |message: String| Error::Urdf { source: source.into(), line: Some(*line), element: format!("joint '{}'", j.name), message };
        if j.kind == "fixed" {
            return Err(err(format!("is a fixed joint with a <mimic> of joint '{primary}': a fixed joint has no coordinate to couple")));
        }
        let Some(pj) = joints.iter().find(|x| &x.name == primary) else {
            return Err(err(format!("mimics joint '{primary}', which does not exist")));
        };
        if pj.kind == "fixed" {
            return Err(err(format!("mimics joint '{primary}', a fixed joint: only a one-coordinate joint (revolute, continuous, prismatic) can be mimicked")));
        }
        let body = |name: &str| m.joint_id(name).expect("every moving joint is a body");
        specs.push(crate::model::mimic::MimicSpec { joint: body(&j.name), primary: body(primary), multiplier: *multiplier, offset: *offset });
        at.push((*line, j.name.as_str()));
    }
    let warnings = m.couple(&specs).map_err(|(k, message)| Error::Urdf {
        source: source.into(),
        line: Some(at[k].0),
        element: format!("joint '{}'", at[k].1),
        message,
    })?;
    for (k, w) in warnings {
        m.warnings.push(format!("{source}:{}: joint '{}': {w}", at[k].0, at[k].1));
    }
    Ok(())
}

/// Rejects bodies whose merged inertia is impossible (naming the offending link), and warns about
/// links whose own tensor is impossible but whose body's merged inertia is valid, and (unless
/// `strict`) about bodies whose inertia only breaks the triangle inequality.
fn check_body_inertias(m: &mut Model, links: &[LinkData], source: &str, strict: bool) -> Result<()> {
    let link_of_frame: HashMap<&str, &LinkData> = links.iter().map(|l| (l.name.as_str(), l)).collect();
    // the links on each body, in one pass (a body per link at most)
    let mut on_bodies: Vec<Vec<&LinkData>> = vec![Vec::new(); m.n_bodies()];
    for f in &m.frames {
        if let Some(l) = link_of_frame.get(f.name.as_str()) {
            on_bodies[f.body].push(l);
        }
    }
    for (b, on_body) in on_bodies.iter().enumerate() {
        let line = on_body.first().map(|l| l.line);
        if !inertia_is_finite(&m.inertias[b]) {
            return Err(Error::Urdf {
                source: source.into(),
                line,
                element: format!("body '{}'", m.body_names[b]),
                message: "merged inertia overflows: the masses and lever arms of its links give a non-finite spatial inertia"
                    .into(),
            });
        }
        let body_problem = inertia_problem(&m.inertias[b].inertia_about_com());
        // a body that only breaks the triangle inequality, through links that do, loads unless
        // strict, with a warning per such link; anything else impossible about it is refused,
        // naming the first link at fault
        let tolerated = matches!(body_problem, Some(InertiaProblem::Triangle(_)))
            && !strict
            && on_body.iter().all(|l| !matches!(l.problem, Some((_, InertiaProblem::Refused(_)))))
            && on_body.iter().any(|l| l.problem.is_some());
        for l in on_body.iter() {
            let Some((line, problem)) = &l.problem else { continue };
            let msg = problem.message();
            if body_problem.is_none() {
                m.warnings.push(format!(
                    "{source}:{line}: link '{}': {msg}; accepted because body '{}', which it is part of, has a physically valid inertia",
                    l.name, m.body_names[b]
                ));
            } else if tolerated {
                m.warnings.push(format!(
                    "{source}:{line}: link '{}': {msg}; loaded as it is, as Pinocchio and urdfdom do (the tensor is positive definite, so M stays positive definite); strict refuses it",
                    l.name
                ));
            } else {
                return Err(Error::Urdf { source: source.into(), line: Some(*line), element: format!("link '{}'", l.name), message: msg.into() });
            }
        }
        match body_problem {
            Some(p) if !tolerated => {
                return Err(Error::Urdf {
                    source: source.into(),
                    line,
                    element: format!("body '{}'", m.body_names[b]),
                    message: format!("merged {}", p.message()),
                })
            }
            _ => {}
        }
    }
    Ok(())
}

impl JointData {
    /// The joint as the model builder takes it, with its placement already expressed in the
    /// parent body frame.
    fn spec(&self, placement: Transform) -> JointSpec {
        let model = match self.kind.as_str() {
            "revolute" | "continuous" => JointModel::revolute(self.axis),
            "prismatic" => JointModel::prismatic(self.axis),
            "planar" => JointModel::planar(self.axis),
            "spherical" => JointModel::Spherical,
            _ => JointModel::Floating,
        };
        JointSpec {
            name: self.name.clone(),
            kind: self.kind.clone(),
            model,
            placement,
            lower: self.lower,
            upper: self.upper,
            effort: self.effort,
            velocity: self.velocity,
            damping: self.damping,
            friction: self.friction,
            armature: 0.0,
        }
    }
}
