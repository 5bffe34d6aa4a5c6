//! MJCF (MuJoCo XML) reader: builds a [`Model`] from a MuJoCo model file or string, with the
//! coordinates in MuJoCo's `qpos` / `qvel` order so that arrays pass between the two.
//!
//! Our own reader, as for URDF: every error names the file (the included one where the element
//! is), the line and the element. What it reads, as MuJoCo's compiler does:
//! - `<compiler>`: `angle` (degrees by default), `eulerseq`, `inertiafromgeom` (false, true,
//!   auto), `inertiagrouprange`, `boundmass`, `boundinertia`, `balanceinertia`, `settotalmass`,
//!   `autolimits`, `alignfree`, `meshdir` / `assetdir`; `<option gravity>` and
//!   `<flag gravity="disable">` (zero gravity).
//! - `<default>` classes, nested, with `class` and `childclass` (an element's own class, else the nearest enclosing childclass, else `main`); `<include>`
//!   anywhere (paths relative to the main file, then to the including file); `<frame>` and
//!   `<replicate>` folded into their children's poses (replicated names get MuJoCo's suffixes).
//! - Poses: `pos` with `quat` (w, x, y, z), `axisangle`, `euler`, `xyaxes` or `zaxis`.
//! - Inertia: `<inertial>` (`diaginertia` or `fullinertia`) or the geoms (sphere, capsule,
//!   cylinder, box, ellipsoid, `fromto`, `mass` or `density`, `shellinertia`), per
//!   `inertiafromgeom`; mesh geoms ([`crate::io::mesh`]: STL, OBJ, MSH with `scale`, `refpos`,
//!   `refquat` and the mesh `inertia` mode, files in `meshdir`); MuJoCo's checks (a moving body
//!   needs mass and inertia ≥ 1e-15, the triangle inequality).
//! - Joints: `hinge`, `slide`, `free` (`<freejoint>` too; only on children of the world); several
//!   joints in one body; `ref`, `range` with `limited` / `autolimits`, `armature` (plus each joint
//!   actuator's `armature × gear²`), `damping` (plus actuators' `damping × gear²`),
//!   `frictionloss`, `stiffness`, `springref`; `ball` joints (q = qpos = `[qw, qx, qy, qz]`, v = ω in
//!   the child frame, as MuJoCo; their cone `range` and `stiffness` are not loaded, with a warning).
//!
//! **Coordinates.** q is MuJoCo's qpos, joint by joint in document order: a hinge's q is its
//! qpos (its `ref` is folded into the joint placement, so that q = ref is the pose written in
//! the file), a free joint's q is `[x, y, z, qw, qx, qy, qz]` of the body in the world. v is
//! MuJoCo's qvel except for free joints: treedyn keeps the body twist `[ω; v]` in the body frame
//! where MuJoCo has `[v_world; ω_body]` (`treedyn.interop.mujoco` converts).
//!
//! **Bodies and frames.** Body 0 is the world (`world`). An MJCF body with one joint is one
//! treedyn body of the same name; with several joints (applied in order, each about its `pos`
//! and `axis` in the body frame as moved by the ones before, as in MuJoCo's kinematics) it is
//! one treedyn body per joint, the earlier ones massless and named `{body}/{joint}`, the last one
//! named like the MJCF body and carrying its inertia. A body without joints is welded to its
//! parent (its inertia added there). Every MJCF body and every `<site>` is a [`Frame`] of that
//! name placed in the treedyn body that carries it; unnamed bodies, joints and sites are named
//! `body{i}`, `joint{i}`, `site{i}` with MuJoCo's ids.
//!
//! **Visual geometry.** The geoms MuJoCo's viewer draws by default (groups 0 to 2, planes left
//! out), with their `<material>`'s colour, are kept in [`Model::visual`]
//! ([`crate::model::visual`]); they change nothing in the dynamics.
//!
//! **What is not loaded** does not change M or the bias and is reported in one warning:
//! actuators (their armature and damping excepted), tendons, contacts, sensors; each equality
//! `joint` constraint gets a warning of its own (the joints are loaded independent), unless
//! [`MjcfOptions::mimic`] reads it as a mimic coupling. With [`MjcfOptions::strict`] every warning
//! is an error instead.

mod assets;
mod body;
mod defaults;
mod geom;
mod pose;
mod xml;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use body::{JointKind, MjJoint, Reader, Tree};
use defaults::{Classes, Compiler, Resolved};
use xml::{Attributes, Elem};

use crate::error::{Error, Result};
use crate::joints::JointModel;
use crate::model::builder::JointSpec;
use crate::model::{Frame, Model};
use crate::spatial::{Inertia, Mat3, Transform, Vec3};

/// Options for loading an MJCF.
#[derive(Clone, Debug, Default)]
pub struct MjcfOptions {
    /// Refuse, as an error, everything the reader otherwise accepts with a warning (actuators,
    /// tendons, contacts, equality constraints, non-linear damping, …).
    pub strict: bool,
    /// Read every active equality `joint` constraint with `joint2` and a linear `polycoef` as a
    /// mimic coupling ([`crate::model::mimic`]): MuJoCo's `y − y₀ = c₀ + c₁ (x − x₀)` with y, x
    /// the qpos of `joint1`, `joint2` and y₀, x₀ their `ref`, i.e. `q₁ = c₁ q₂ + (c₀ + y₀ − c₁ x₀)`,
    /// held exactly (MuJoCo's equality constraints are soft). A polynomial with c₂, c₃ or c₄ ≠ 0
    /// is an error naming its line. Without it (the default) the joints are loaded independent,
    /// with a warning.
    pub mimic: bool,
}

/// Reads an MJCF file into a [`Model`]; includes and meshes are found relative to its folder.
pub fn model_from_mjcf_file(path: &str, opts: &MjcfOptions) -> Result<Model> {
    let text = xml::read_text(path)?;
    let dir = Path::new(path).parent().map(Path::to_path_buf).unwrap_or_default();
    Ok(build(&text, path, &dir, opts)?.0)
}

/// Reads an MJCF document into a [`Model`]. `source` names it in error messages (a path, or
/// `<string>`); `<include>` files are found relative to the folder of `source` when it is a
/// file, else relative to the working directory.
pub fn model_from_mjcf_str(xml: &str, source: &str, opts: &MjcfOptions) -> Result<Model> {
    let p = Path::new(source);
    let dir = if p.is_file() { p.parent().map(Path::to_path_buf).unwrap_or_default() } else { PathBuf::from(".") };
    Ok(build(xml, source, &dir, opts)?.0)
}

/// Reads an MJCF document into a [`Model`] with its `<include>` files and `meshdir` found relative
/// to `dir`, and returns with it the paths of the other files it read (included files, then mesh
/// files, each as found: `dir`, the including file's folder or `meshdir` joined with the path
/// written in the file; an absolute written path as written). `source` names the document in
/// error messages. [`model_from_mjcf_file`] is this with `dir` the file's folder; a model rebuilt
/// from the same text, options and file contents (the files copied under another `dir` at the
/// same relative places) is the same model.
pub fn model_from_mjcf_in_dir(xml: &str, source: &str, dir: &Path, opts: &MjcfOptions) -> Result<(Model, Vec<PathBuf>)> {
    build(xml, source, dir, opts)
}

/// Whether an XML text is MJCF: its root element is `<mujoco>` (a URDF's is `<robot>`).
pub fn is_mjcf(text: &str) -> bool {
    let t = text.trim_start_matches('\u{feff}');
    let mut rest = t;
    // skip the declaration, comments and processing instructions before the root element
    loop {
        rest = rest.trim_start();
        if rest.starts_with("<?") {
            rest = rest.find("?>").map_or("", |k| &rest[k + 2..]);
        } else if rest.starts_with("<!--") {
            rest = rest.find("-->").map_or("", |k| &rest[k + 3..]);
        } else {
            break;
        }
    }
    rest.strip_prefix('<').is_some_and(|r| r.starts_with("mujoco") && r[6..].starts_with(|c: char| c.is_whitespace() || c == '>' || c == '/'))
}

/// A warning with its place: `file:line: element: message`, or `file: message`.
#[derive(Clone, Debug)]
pub(crate) struct Warning {
    source: String,
    line: Option<u32>,
    element: String,
    message: String,
}

/// The warnings of one load.
#[derive(Debug, Default)]
pub(crate) struct Warnings(Vec<Warning>);

impl Warnings {
    /// A warning at element `e`.
    pub fn push(&mut self, e: &Elem, message: &str) {
        self.0.push(Warning { source: e.file.to_string(), line: Some(e.line), element: e.describe(), message: message.into() });
    }
}

/// The top-level elements of `<mujoco>`.
const SECTIONS: &[&str] = &[
    "compiler", "option", "size", "statistic", "visual", "default", "extension", "custom", "asset", "worldbody", "deformable",
    "contact", "tendon", "equality", "actuator", "sensor", "keyframe",
];

const ACTUATORS: &[&str] = &[
    "general", "motor", "position", "velocity", "damper", "intvelocity", "orientation", "pid", "cylinder", "muscle", "adhesion",
    "dcmotor", "plugin",
];

fn build(text: &str, source: &str, dir: &Path, opts: &MjcfOptions) -> Result<(Model, Vec<PathBuf>)> {
    let mut files = Vec::new();
    let root = xml::load(text, source, dir, &mut files)?;
    let mesh_files = std::cell::RefCell::new(Vec::new());
    if root.tag != "mujoco" {
        let hint = if root.tag == "robot" { " (this is a URDF: load it with the URDF reader)" } else { "" };
        return Err(Error::Mjcf {
            source: source.into(),
            line: Some(root.line),
            element: "document".into(),
            message: format!("root element is <{}>, expected <mujoco>{hint}", root.tag),
        });
    }
    root.check_attrs(&["model"])?;
    for c in &root.children {
        if !SECTIONS.contains(&c.tag.as_str()) {
            return Err(c.err(format!("unknown element <{}> in <mujoco> (expected one of {})", c.tag, SECTIONS.join(", "))));
        }
    }
    let mut warnings = Warnings::default();
    let mut compiler = Compiler::default();
    for c in root.children_named("compiler") {
        compiler.read(c)?;
    }
    let gravity = gravity(&root, &mut warnings)?;
    let classes = Classes::read(&root)?;
    check_defaults(&classes)?;
    for s in root.children_named("deformable").chain(root.children_named("extension")) {
        if !s.children.is_empty() {
            return Err(s.children[0].err(format!("<{}> is not supported by treedyn's MJCF reader", s.tag)));
        }
    }
    let mut meshes = assets::Meshes::read(&root, &classes, &compiler, dir, &mesh_files)?;
    let materials = assets::material_colours(&root, &classes)?;
    let mut reader = Reader::new(&compiler, &classes, &mut meshes, materials, &mut warnings);
    for w in root.children_named("worldbody") {
        reader.worldbody(w)?;
    }
    let mut tree = reader.finish()?;

    // joints by name, and names unique
    let mut joint_at: HashMap<String, (usize, usize)> = HashMap::new();
    for (b, body) in tree.bodies.iter().enumerate() {
        for (k, j) in body.joints.iter().enumerate() {
            if let Some(&(b0, k0)) = joint_at.get(&j.name) {
                let first = &tree.bodies[b0].joints[k0];
                return Err(j.e.err(format!("joint name '{}' is used twice (first on line {})", j.name, first.e.line)));
            }
            joint_at.insert(j.name.clone(), (b, k));
        }
    }
    let mut body_at: HashMap<&str, usize> = HashMap::new();
    for (b, body) in tree.bodies.iter().enumerate() {
        if let Some(&b0) = body_at.get(body.name.as_str()) {
            let e = body.e.expect("a body element");
            return Err(e.err(format!("body name '{}' is used twice (first on line {})", body.name, tree.bodies[b0].e.map_or(0, |e| e.line))));
        }
        body_at.insert(&body.name, b);
    }

    let mut ignored: Vec<String> = Vec::new();
    let driven = actuators(&root, &classes, &mut tree, &joint_at, &mut ignored)?;
    tendons(&root, &classes, &mut warnings, &mut ignored)?;
    let couplings = equalities(&root, opts.mimic, &mut warnings, &mut ignored)?;
    let pairs: usize = root.children_named("contact").map(|c| c.children_named("pair").count()).sum();
    // one geom has no other to touch: nothing is lost then (its contact with a ground is simulated)
    if tree.collision_geoms > 1 || pairs > 0 {
        let mut s = format!("the contacts between its {} collision geoms", tree.collision_geoms);
        if pairs > 0 {
            s += &format!(" and of {pairs} contact pair{}", if pairs == 1 { "" } else { "s" });
        }
        // their shapes are kept (Model::collision) for the simulator's ground contact
        s += " (their contact with a ground plane is simulated)";
        ignored.insert(0, s);
    }
    let sensors: usize = root.children_named("sensor").map(|s| s.children.len()).sum();
    if sensors > 0 {
        ignored.push(format!("{sensors} sensor{}", if sensors == 1 { "" } else { "s" }));
    }
    if !ignored.is_empty() {
        warnings.0.push(Warning {
            source: source.into(),
            line: None,
            element: String::new(),
            message: format!("not loaded, as they do not change the mass matrix or the bias forces: {}", ignored.join(", ")),
        });
    }

    if opts.strict {
        if let Some(w) = warnings.0.first() {
            return Err(Error::Mjcf {
                source: w.source.clone(),
                line: w.line,
                element: if w.element.is_empty() { "model".into() } else { w.element.clone() },
                message: format!("{} (refused: strict)", w.message),
            });
        }
    }
    let messages = warnings
        .0
        .iter()
        .map(|w| match w.line {
            Some(l) => format!("{}:{l}: {}: {}", w.source, w.element, w.message),
            None => format!("{}: {}", w.source, w.message),
        })
        .collect();
    let name = root.attr("model").unwrap_or("MuJoCo Model");
    let mut m = assemble(&tree, name, gravity, messages)?;
    m.collision_skipped = std::mem::take(&mut tree.collision_skipped);
    m.collision_meshes = std::mem::take(&mut tree.collision_meshes);
    m.visual_skipped = std::mem::take(&mut tree.visual_skipped);
    couple_joints(&mut m, &tree, &joint_at, &couplings, opts.strict)?;
    if let Some(names) = driven {
        set_actuated_joints(&mut m, &names)?;
    }
    files.extend(mesh_files.into_inner());
    Ok((m, files))
}

/// An equality `joint` constraint read as a mimic coupling: its element, `joint1`, `joint2`, c₀, c₁.
struct EqJoint<'a> {
    e: &'a Elem,
    joint1: &'a str,
    joint2: &'a str,
    c0: f64,
    c1: f64,
}

/// Couples `joint1` of every coupling to its `joint2`, `q₁ = c₁ q₂ + c₀ + ref₁ − c₁ ref₂`; errors
/// name the `<joint>` element of the constraint.
fn couple_joints(m: &mut Model, tree: &Tree, joint_at: &HashMap<String, (usize, usize)>, couplings: &[EqJoint], strict: bool) -> Result<()> {
    let mut specs = Vec::new();
    for c in couplings {
        let mut ends = [(0usize, 0.0f64); 2];
        for (k, (attr, name)) in [("joint1", c.joint1), ("joint2", c.joint2)].into_iter().enumerate() {
            let Some(&(b, j)) = joint_at.get(name) else {
                return Err(c.e.err(format!("{attr} '{name}' is not a joint of the model")));
            };
            let body = m.joint_id(name).map_err(|_| c.e.err(format!("{attr} '{name}' is not a joint of the model")))?;
            ends[k] = (body, tree.bodies[b].joints[j].reference);
        }
        let [(b1, ref1), (b2, ref2)] = ends;
        specs.push(crate::model::mimic::MimicSpec { joint: b1, primary: b2, multiplier: c.c1, offset: c.c0 + ref1 - c.c1 * ref2 });
    }
    let warnings = m.couple(&specs).map_err(|(k, message)| couplings[k].e.err(format!("joint1 '{}' {message}", couplings[k].joint1)))?;
    for (k, w) in warnings {
        let e = couplings[k].e;
        if strict {
            return Err(e.err(format!("joint1 '{}': {w} (refused: strict)", couplings[k].joint1)));
        }
        m.warnings.push(format!("{}:{}: {}: joint1 '{}': {w}", e.file, e.line, e.describe(), couplings[k].joint1));
    }
    Ok(())
}

/// `<option gravity>` with `<flag gravity="disable">`; fluid forces are not modelled.
fn gravity(root: &Elem, warnings: &mut Warnings) -> Result<Vec3> {
    let mut g = [0.0, 0.0, -9.81];
    let mut enabled = true;
    for o in root.children_named("option") {
        if let Some(v) = o.array::<3>("gravity")? {
            g = v;
        }
        for attr in ["density", "viscosity"] {
            if o.num(attr)?.is_some_and(|x| x != 0.0) {
                warnings.push(o, &format!("{attr} ignored: fluid forces are passive forces, not loaded"));
            }
        }
        for f in o.children_named("flag") {
            if let Some(k) = f.keyword("gravity", &["enable", "disable"])? {
                enabled = k == "enable";
            }
        }
    }
    Ok(if enabled { Vec3(g) } else { Vec3::ZERO })
}

/// Checks the attributes of the default elements that the reader interprets.
fn check_defaults(classes: &Classes) -> Result<()> {
    for c in &classes.list {
        for (kind, list) in &c.elems {
            let known: &[&str] = match *kind {
                "joint" => body::JOINT_ATTRS,
                "geom" => body::GEOM_ATTRS,
                "site" => body::SITE_ATTRS,
                _ => continue,
            };
            for e in list {
                e.check_attrs(known)?;
            }
        }
    }
    Ok(())
}

/// The model's actuated coordinates ([`Model::actuated`]) from the joints the `<actuator>`s
/// drive: every coordinate of each (a mimic joint's is its primary's).
fn set_actuated_joints(m: &mut Model, names: &[String]) -> Result<()> {
    let mut coords = Vec::new();
    for name in names {
        let mut b = m.joint_id(name)?;
        if let Some(mi) = m.mimic_of(b) {
            b = mi.primary;
        }
        let (iv, (_, nv)) = (m.v_index(b)?, m.joint_dims(b)?);
        coords.extend(iv..iv + nv);
    }
    coords.sort_unstable();
    coords.dedup();
    m.set_actuated(&coords)
}

/// Actuators: each one on a joint adds `armature × gear²` to its armature and
/// `damping × gear²` to its damping; one on a tendon with armature changes M and is refused.
/// Returns the names of the joints they drive (None without any `<actuator>` element: the
/// model's default actuation then holds; tendon and site transmissions drive no coordinate of
/// treedyn's).
fn actuators(
    root: &Elem,
    classes: &Classes,
    tree: &mut Tree,
    joint_at: &HashMap<String, (usize, usize)>,
    ignored: &mut Vec<String>,
) -> Result<Option<Vec<String>>> {
    let mut n = 0;
    let mut driven = Vec::new();
    for sec in root.children_named("actuator") {
        for a in &sec.children {
            if !ACTUATORS.contains(&a.tag.as_str()) {
                return Err(a.err(format!("unknown actuator <{}>", a.tag)));
            }
            n += 1;
            let class = classes.class_of(a, "class", 0)?;
            let r = Resolved { e: a, kind: "actuator", class, classes };
            let gear = r.nums("gear", 1, 6)?.map_or(1.0, |g| g[0]);
            let armature = r.num("armature")?.unwrap_or(0.0);
            let damping = r.nums("damping", 1, 3)?.map_or(0.0, |d| d[0]);
            if armature < 0.0 || damping < 0.0 {
                return Err(a.err(format!("armature {armature} and damping {damping} must not be negative")));
            }
            let joint = a.attr("joint").or(a.attr("jointinparent"));
            if let Some(jn) = joint {
                let &(b, k) = joint_at.get(jn).ok_or_else(|| a.err(format!("joint '{jn}' does not exist")))?;
                let j = &mut tree.bodies[b].joints[k];
                driven.push(jn.to_string());
                j.armature += armature * gear * gear;
                j.damping += damping * gear * gear;
            } else if armature != 0.0 {
                return Err(a.err(format!(
                    "armature {armature} on a {} transmission changes the mass matrix in a way treedyn cannot represent (only joint actuators' armature is loaded)",
                    if a.attr("tendon").is_some() { "tendon" } else { "non-joint" }
                )));
            }
        }
    }
    if n > 0 {
        ignored.push(format!(
            "{n} actuator{} (their armature and damping loaded on their joints, which are the model's actuated coordinates)",
            if n == 1 { "" } else { "s" }
        ));
    }
    Ok((n > 0).then_some(driven))
}

/// Tendons: armature (a configuration-dependent term of M) is refused; the rest is ignored.
fn tendons(root: &Elem, classes: &Classes, warnings: &mut Warnings, ignored: &mut Vec<String>) -> Result<()> {
    let mut n = 0;
    for sec in root.children_named("tendon") {
        for t in &sec.children {
            n += 1;
            let class = classes.class_of(t, "class", 0)?;
            let r = Resolved { e: t, kind: "tendon", class, classes };
            if r.num("armature")?.is_some_and(|a| a != 0.0) {
                return Err(t.err("tendon armature adds a configuration-dependent term to the mass matrix, which treedyn cannot represent"));
            }
            let passive = ["stiffness", "damping", "frictionloss"].into_iter().filter(|a| r.nums(a, 1, 3).ok().flatten().is_some_and(|v| v.iter().any(|x| *x != 0.0))).collect::<Vec<_>>();
            if !passive.is_empty() {
                warnings.push(t, &format!("tendon {} ignored: tendon forces are not loaded", passive.join(", ")));
            }
        }
    }
    if n > 0 {
        ignored.push(format!("{n} tendon{}", if n == 1 { "" } else { "s" }));
    }
    Ok(())
}

/// Equality constraints: a `joint` coupling gets a warning of its own, the others are counted.
fn equalities<'a>(root: &'a Elem, mimic: bool, warnings: &mut Warnings, ignored: &mut Vec<String>) -> Result<Vec<EqJoint<'a>>> {
    let mut others = 0;
    let mut couplings = Vec::new();
    for sec in root.children_named("equality") {
        for q in &sec.children {
            let active = q.boolean("active")?.unwrap_or(true);
            if q.tag == "joint" && mimic && active && q.attr("joint2").is_some() {
                let (Some(joint1), Some(joint2)) = (q.attr("joint1"), q.attr("joint2")) else {
                    return Err(q.err("has no joint1: a joint coupling needs joint1 and joint2"));
                };
                let c = q.nums("polycoef", 1, 5)?.unwrap_or_else(|| vec![0.0, 1.0]);
                let coef = |k: usize| c.get(k).copied().unwrap_or(if k == 1 { 1.0 } else { 0.0 });
                if let Some(k) = (2..5).find(|&k| coef(k) != 0.0) {
                    return Err(q.err(format!(
                        "polycoef '{}' is not linear (c{k} = {}): only q1 = c0 + c1 q2 is a mimic coupling",
                        q.attr("polycoef").unwrap_or_default(),
                        coef(k)
                    )));
                }
                couplings.push(EqJoint { e: q, joint1, joint2, c0: coef(0), c1: coef(1) });
            } else if q.tag == "joint" {
                let j1 = q.attr("joint1").unwrap_or("?");
                let coupling = match q.attr("joint2") {
                    Some(j2) => format!("couples joint '{j1}' to joint '{j2}' (polycoef {})", q.attr("polycoef").unwrap_or("0 1 0 0 0")),
                    None => format!("fixes joint '{j1}'"),
                };
                let why = match (mimic, active) {
                    (true, false) => " (inactive, active=\"false\")",
                    (true, true) => " (without joint2: not a coupling of two joints)",
                    _ => "",
                };
                warnings.push(q, &format!("{coupling}: loaded as independent joints{why}, the constraint is ignored"));
            } else {
                others += 1;
            }
        }
    }
    if others > 0 {
        ignored.push(format!("{others} equality constraint{}", if others == 1 { "" } else { "s" }));
    }
    Ok(couplings)
}

/// The treedyn model of the body tree.
fn assemble(tree: &Tree, name: &str, gravity: Vec3, warnings: Vec<String>) -> Result<Model> {
    let bodies = &tree.bodies;
    let n = bodies.len();
    let mut m = Model::with_root(name, "world", gravity, warnings);
    m.frames.push(Frame { name: "world".into(), body: 0, placement: Transform::IDENTITY, inertia: Inertia::ZERO });
    // per MJCF body: the treedyn body carrying it and its frame's placement in that body
    let mut carrier = vec![0usize; n];
    let mut offset = vec![Transform::IDENTITY; n];
    for b in 1..n {
        let body = &bodies[b];
        let p = body.parent;
        let written = offset[p].compose(&body.pose.transform());
        let (mut hang, mut at) = (carrier[p], written);
        let last = body.joints.len().saturating_sub(1);
        for (k, j) in body.joints.iter().enumerate() {
            let spec = joint_spec(j, at, p, body.joints.len())?;
            let tname = if k == last { body.name.clone() } else { format!("{}/{}", body.name, j.name) };
            hang = m.add_body(hang, &tname, &spec);
            let jm = &m.joints[hang];
            let (iq, iv, nq, nv) = (jm.idx_q, jm.idx_v, jm.nq(), jm.nv());
            for s in &mut m.stiffness[iv..iv + nv] {
                *s = j.stiffness;
            }
            match j.kind {
                JointKind::Free => {
                    // relaxed at the body's pose as written (MuJoCo's qpos_spring = qpos0)
                    m.spring_reference[iq..iq + 3].copy_from_slice(&body.pose.pos);
                    m.spring_reference[iq + 3..iq + 7].copy_from_slice(&body.pose.quat);
                    m.initial_configuration[iq..iq + 7].copy_from_slice(&m.spring_reference[iq..iq + 7]);
                }
                _ if nq == 1 => {
                    m.spring_reference[iq] = j.springref;
                    // q is qpos (ref folded into the placement): qpos0 = ref
                    m.initial_configuration[iq] = j.reference;
                }
                _ => {}
            }
            // the next joint's anchor is given in the body frame: undo this one's
            at = Transform::from_translation(-Vec3(j.pos));
        }
        if !body.joints.is_empty() {
            carrier[b] = hang;
            offset[b] = at;
        } else {
            carrier[b] = hang;
            offset[b] = written;
        }
        let i = &body.inertia;
        let own = Inertia::from_mass_com_inertia(i.mass, Vec3(i.pos), i.tensor());
        m.inertias[carrier[b]] += own.act(&offset[b]);
        m.frames.push(Frame { name: body.name.clone(), body: carrier[b], placement: offset[b], inertia: own });
    }
    for b in 1..n {
        for s in &bodies[b].sites {
            let placement = offset[b].compose(&s.pose.transform());
            m.frames.push(Frame { name: s.name.clone(), body: carrier[b], placement, inertia: Inertia::ZERO });
        }
    }
    for b in 1..n {
        for (pose, shape) in &bodies[b].collision {
            let placement = offset[b].compose(&pose.transform());
            m.collision.push(crate::model::CollisionGeom { name: bodies[b].name.clone(), body: carrier[b], placement, shape: *shape });
        }
    }
    for b in 0..n {
        for v in &bodies[b].visual {
            m.visual.push(crate::model::VisualGeom {
                name: v.name.clone(),
                frame: bodies[b].name.clone(),
                body: carrier[b],
                placement: v.pose.transform(),
                shape: v.shape.clone(),
                rgba: v.rgba,
            });
        }
    }
    m.finish_topology();
    Ok(m)
}

/// The treedyn joint of MJCF joint `j`, with the placement `at` of the body frame (as moved by
/// the joints before) in the parent treedyn body: `at · T(pos) · X(−ref)` with X the joint's own
/// motion, so that the joint's q is MuJoCo's qpos.
fn joint_spec(j: &MjJoint, at: Transform, parent: usize, n_joints: usize) -> Result<JointSpec> {
    let axis = Vec3(j.axis);
    let model = match j.kind {
        JointKind::Hinge => JointModel::revolute(axis),
        JointKind::Slide => JointModel::prismatic(axis),
        JointKind::Free => JointModel::Floating,
        JointKind::Ball => JointModel::Spherical,
    };
    let placement = match j.kind {
        // a ball joint's qpos is the child's rotation about pos (qpos0 = identity, no ref)
        JointKind::Ball => at.compose(&Transform::from_translation(Vec3(j.pos))),
        JointKind::Free => {
            if parent != 0 || n_joints != 1 {
                return Err(j.e.err(format!(
                    "joint '{}': a free joint must be the only joint of a body whose parent is the world",
                    j.name
                )));
            }
            // the free joint's q is the body's pose in the world: its written pose is qpos0
            Transform::IDENTITY
        }
        _ => {
            let mut x = at.compose(&Transform::from_translation(Vec3(j.pos)));
            if j.reference != 0.0 {
                let back = match j.kind {
                    JointKind::Hinge => Transform::new(Mat3::from_axis_angle(&axis, -j.reference), Vec3::ZERO),
                    _ => Transform::from_translation(axis * -j.reference),
                };
                x = x.compose(&back);
            }
            x
        }
    };
    let (lower, upper) = j.range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
    Ok(JointSpec {
        name: j.name.clone(),
        kind: j.kind.name().into(),
        model,
        placement,
        lower,
        upper,
        effort: f64::INFINITY,
        velocity: f64::INFINITY,
        damping: j.damping,
        friction: j.frictionloss,
        armature: j.armature,
    })
}
