//! The body tree of `<worldbody>`: bodies, their joints, geoms, sites and `<inertial>`, with
//! `<frame>` and `<replicate>` folded into the poses of their children, every attribute read
//! through the default classes, and each body's inertia as MuJoCo's compiler sets it.

use super::defaults::{own_orientation, ClassId, Classes, Compiler, FromGeom, Resolved};
use super::geom::{combine, principal_axes, MassProps, Shape};
use super::pose::{self, Alternative, Pose, EPS};
use super::xml::{Attributes, Elem};
use super::Warnings;
use crate::error::Result;
use crate::model::VisualShape;
use crate::spatial::Mat3;
use std::collections::HashMap;

/// MuJoCo's `mjMINVAL`: the least mass and principal moment of a moving body.
pub(crate) const MINVAL: f64 = 1e-15;

/// Most bodies, joints, geoms and sites a model may expand to (nested `<replicate>` multiply).
const MAX_ELEMENTS: usize = 1_000_000;

/// A joint type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum JointKind {
    /// One rotation about `axis` through `pos`.
    Hinge,
    /// One translation along `axis`.
    Slide,
    /// Three rotations about `pos` (quaternion).
    Ball,
    /// Six degrees of freedom of a body of the world.
    Free,
}

impl JointKind {
    /// The MJCF name.
    pub fn name(&self) -> &'static str {
        match self {
            JointKind::Hinge => "hinge",
            JointKind::Slide => "slide",
            JointKind::Ball => "ball",
            JointKind::Free => "free",
        }
    }
}

/// A joint as the compiler sets it, in its body's frame.
#[derive(Clone, Debug)]
pub(crate) struct MjJoint<'a> {
    /// The element.
    pub e: &'a Elem,
    /// Its name (`joint{id}` when it has none).
    pub name: String,
    /// Its type.
    pub kind: JointKind,
    /// The anchor in the body frame (zero for free joints).
    pub pos: [f64; 3],
    /// The unit axis in the body frame.
    pub axis: [f64; 3],
    /// `ref`: the value of qpos at which the body is in its written pose (rad or m).
    pub reference: f64,
    /// The position range when limited (rad or m).
    pub range: Option<(f64, f64)>,
    /// Viscous damping per dof (joint's plus actuators' × gear²).
    pub damping: f64,
    /// Dry friction per dof.
    pub frictionloss: f64,
    /// Armature per dof (joint's plus actuators' × gear²).
    pub armature: f64,
    /// Spring stiffness.
    pub stiffness: f64,
    /// Spring reference (rad or m) of a hinge or slide.
    pub springref: f64,
}

/// A site: a named frame on a body.
#[derive(Clone, Debug)]
pub(crate) struct MjSite {
    /// Its name (`site{id}` when it has none).
    pub name: String,
    /// Whether the file names it.
    pub named: bool,
    /// Its pose in the body frame.
    pub pose: Pose,
}

/// A drawn geom (groups 0 to 2, not a plane) in its body's frame.
#[derive(Clone, Debug)]
pub(crate) struct MjVisual {
    /// Its name with `<replicate>`'s suffix (`geom{id}` set by `finish` when it has none).
    pub name: String,
    /// Whether the file names it.
    pub named: bool,
    /// Its index among all the geoms of its body (MuJoCo's id less the geoms of earlier bodies).
    pub index: usize,
    /// Its pose in the body frame.
    pub pose: Pose,
    /// Its shape.
    pub shape: VisualShape,
    /// Its colour as MuJoCo's viewer draws it.
    pub rgba: [f64; 4],
}

/// A body as the compiler sets it.
#[derive(Clone, Debug)]
pub(crate) struct MjBody<'a> {
    /// The element (None for the world).
    pub e: Option<&'a Elem>,
    /// Its name (`world` for body 0, `body{id}` when it has none).
    pub name: String,
    /// The parent body (0 for the world's children and the world itself).
    pub parent: usize,
    /// Its pose in the parent body's frame, `<frame>`s included.
    pub pose: Pose,
    /// Its joints in order.
    pub joints: Vec<MjJoint<'a>>,
    /// Its sites.
    pub sites: Vec<MjSite>,
    /// Its colliding primitive and mesh geoms (contype or conaffinity non-zero): pose in its
    /// frame, shape.
    pub collision: Vec<(Pose, crate::model::Shape)>,
    /// Its drawn geoms.
    pub visual: Vec<MjVisual>,
    /// Number of its geoms (all of them, drawn or not).
    pub n_geoms: usize,
    /// Mass, centre and principal inertia, in its frame.
    pub inertia: MassProps,
    /// Number of its child bodies.
    pub n_children: usize,
}

/// The worldbody read.
pub(crate) struct Tree<'a> {
    /// The bodies, depth first in document order (MuJoCo's body ids); 0 is the world.
    pub bodies: Vec<MjBody<'a>>,
    /// Number of geoms that can collide (contype or conaffinity non-zero).
    pub collision_geoms: usize,
    /// The colliding geoms of moving bodies not kept as collision geometry (planes, …).
    pub collision_skipped: Vec<String>,
    /// The convex hulls of the collision meshes, which the bodies' `Shape::Mesh` geoms index.
    pub collision_meshes: Vec<crate::model::CollisionMesh>,
    /// The geoms of groups 0 to 2 not kept as visual geometry, one line each.
    pub visual_skipped: Vec<String>,
}

/// Per-body reading state.
struct BodyWork<'a> {
    /// `<inertial>` read: (element, mass props) — mass props with the diagonal as written.
    inertial: Option<(&'a Elem, MassProps)>,
    /// The mass properties of the geoms counted in the inertia (mass > mjEPS).
    geoms: Vec<MassProps>,
    /// The pose written on the body element itself (before any enclosing `<frame>`).
    own_pose: Pose,
    /// `align` of its free joint (None: auto).
    align: Option<bool>,
}

const BODY_ATTRS: &[&str] =
    &["name", "childclass", "pos", "quat", "axisangle", "xyaxes", "zaxis", "euler", "mocap", "gravcomp", "sleep", "simple", "user"];
const FRAME_ATTRS: &[&str] = &["name", "childclass", "pos", "quat", "axisangle", "xyaxes", "zaxis", "euler"];
const INERTIAL_ATTRS: &[&str] = &["pos", "quat", "mass", "diaginertia", "axisangle", "xyaxes", "zaxis", "euler", "fullinertia"];
pub(crate) const JOINT_ATTRS: &[&str] = &[
    "name", "class", "type", "group", "pos", "axis", "springdamper", "limited", "actuatorfrclimited", "solreflimit",
    "solimplimit", "solreffriction", "solimpfriction", "stiffness", "range", "actuatorfrcrange", "actuatorgravcomp", "margin",
    "ref", "springref", "armature", "damping", "frictionloss", "user",
];
pub(crate) const GEOM_ATTRS: &[&str] = &[
    "name", "class", "type", "contype", "conaffinity", "condim", "group", "priority", "size", "material", "friction", "mass",
    "density", "shellinertia", "solmix", "solref", "solimp", "margin", "gap", "surfacevel", "adhesion", "fromto", "pos", "quat",
    "axisangle", "xyaxes", "zaxis", "euler", "hfield", "mesh", "fitscale", "rgba", "fluidshape", "fluidcoef", "user",
];
pub(crate) const SITE_ATTRS: &[&str] =
    &["name", "class", "type", "group", "pos", "quat", "axisangle", "xyaxes", "zaxis", "euler", "material", "size", "fromto", "rgba", "user"];

/// Reads `<worldbody>` elements into the body tree.
pub(crate) struct Reader<'c, 'a> {
    pub meshes: &'c mut super::assets::Meshes<'c, 'a>,
    pub compiler: &'c Compiler,
    pub classes: &'c Classes<'a>,
    pub warnings: &'c mut Warnings,
    /// The `rgba` of each `<material>`, by name.
    pub materials: HashMap<String, [f64; 4]>,
    pub bodies: Vec<MjBody<'a>>,
    work: Vec<BodyWork<'a>>,
    elements: usize,
    collision_geoms: usize,
    collision_skipped: Vec<String>,
    visual_skipped: Vec<String>,
}

impl<'c, 'a> Reader<'c, 'a> {
    /// A reader with the world body only.
    pub fn new(
        compiler: &'c Compiler,
        classes: &'c Classes<'a>,
        meshes: &'c mut super::assets::Meshes<'c, 'a>,
        materials: HashMap<String, [f64; 4]>,
        warnings: &'c mut Warnings,
    ) -> Self {
        let world = MjBody {
            e: None,
            name: "world".into(),
            parent: 0,
            pose: Pose::IDENTITY,
            joints: Vec::new(),
            sites: Vec::new(),
            collision: Vec::new(),
            visual: Vec::new(),
            n_geoms: 0,
            inertia: MassProps { mass: 0.0, pos: [0.0; 3], quat: [1.0, 0.0, 0.0, 0.0], diag: [0.0; 3] },
            n_children: 0,
        };
        let work = BodyWork { inertial: None, geoms: Vec::new(), own_pose: Pose::IDENTITY, align: None };
        Reader {
            meshes,
            compiler,
            classes,
            warnings,
            materials,
            bodies: vec![world],
            work: vec![work],
            elements: 0,
            collision_geoms: 0,
            collision_skipped: Vec::new(),
            visual_skipped: Vec::new(),
        }
    }

    /// Reads one `<worldbody>`.
    pub fn worldbody(&mut self, e: &'a Elem) -> Result<()> {
        if !e.attrs.is_empty() {
            return Err(e.err("the world body cannot have attributes"));
        }
        self.walk(e, 0, Pose::IDENTITY, 0, "")
    }

    /// Finishes the bodies: inertias (from geoms or `<inertial>`, bounds, balance, checks,
    /// total mass) and free-joint alignment.
    pub fn finish(mut self) -> Result<Tree<'a>> {
        for b in 1..self.bodies.len() {
            self.body_inertia(b)?;
        }
        self.check_moving_masses()?;
        if self.compiler.settotalmass > 0.0 {
            let total: f64 = self.bodies[1..].iter().map(|b| b.inertia.mass).sum();
            let scale = (self.compiler.settotalmass / total.max(MINVAL)).max(MINVAL);
            for b in &mut self.bodies[1..] {
                b.inertia.mass *= scale;
                b.inertia.diag = b.inertia.diag.map(|d| d * scale);
            }
        }
        for b in 1..self.bodies.len() {
            self.align_free(b);
        }
        // unnamed joints and sites take MuJoCo's ids, which count them body by body
        let (mut nj, mut ns, mut ng) = (0, 0, 0);
        for body in &mut self.bodies {
            for j in &mut body.joints {
                if j.e.attr("name").is_none() {
                    j.name = format!("joint{nj}");
                }
                nj += 1;
            }
            for s in &mut body.sites {
                if !s.named {
                    s.name = format!("site{ns}");
                }
                ns += 1;
            }
            for v in &mut body.visual {
                if !v.named {
                    v.name = format!("geom{}", ng + v.index);
                }
            }
            ng += body.n_geoms;
        }
        let collision_meshes = self.meshes.take_hulls();
        Ok(Tree {
            bodies: self.bodies,
            collision_geoms: self.collision_geoms,
            collision_skipped: self.collision_skipped,
            collision_meshes,
            visual_skipped: self.visual_skipped,
        })
    }

    fn count(&mut self, e: &Elem) -> Result<()> {
        self.elements += 1;
        if self.elements > MAX_ELEMENTS {
            return Err(e.err(format!("the model expands to more than {MAX_ELEMENTS} bodies, joints, geoms and sites (nested <replicate>?)")));
        }
        Ok(())
    }

    /// The children of `e` (a body, `<frame>` or `<replicate>`) into body `body`, `frame` being
    /// the pose of `e`'s frame in the body's, `class` the class in force and `suffix` what
    /// `<replicate>` appends to names.
    fn walk(&mut self, e: &'a Elem, body: usize, frame: Pose, class: ClassId, suffix: &str) -> Result<()> {
        let world = body == 0;
        for c in &e.children {
            match c.tag.as_str() {
                "body" => {
                    self.count(c)?;
                    c.check_attrs(BODY_ATTRS)?;
                    let childclass = self.classes.class_of(c, "childclass", class)?;
                    let pos = c.array::<3>("pos")?.unwrap_or([0.0; 3]);
                    let quat = own_orientation(c)?.resolve(self.compiler)?;
                    let own_pose = Pose { pos, quat };
                    let id = self.bodies.len();
                    let name = match c.attr("name") {
                        Some(n) => format!("{n}{suffix}"),
                        None => format!("body{id}"),
                    };
                    if c.boolean("mocap")? == Some(true) && body != 0 {
                        return Err(c.err("a mocap body must be a child of the world body"));
                    }
                    if let Some(g) = c.num("gravcomp")? {
                        if g != 0.0 {
                            self.warnings.push(c, &format!("gravcomp {g} ignored: gravity compensation is a passive force, not loaded"));
                        }
                    }
                    self.bodies.push(MjBody {
                        e: Some(c),
                        name,
                        parent: body,
                        pose: frame.then(&own_pose),
                        joints: Vec::new(),
                        sites: Vec::new(),
                        collision: Vec::new(),
                        visual: Vec::new(),
                        n_geoms: 0,
                        inertia: MassProps { mass: 0.0, pos: [0.0; 3], quat: [1.0, 0.0, 0.0, 0.0], diag: [0.0; 3] },
                        n_children: 0,
                    });
                    self.bodies[body].n_children += 1;
                    self.work.push(BodyWork { inertial: None, geoms: Vec::new(), own_pose, align: None });
                    self.walk(c, id, Pose::IDENTITY, childclass, suffix)?;
                }
                "frame" => {
                    c.check_attrs(FRAME_ATTRS)?;
                    let childclass = self.classes.class_of(c, "childclass", class)?;
                    let pos = c.array::<3>("pos")?.unwrap_or([0.0; 3]);
                    let quat = own_orientation(c)?.resolve(self.compiler)?;
                    self.walk(c, body, frame.then(&Pose { pos, quat }), childclass, suffix)?;
                }
                "replicate" => self.replicate(c, body, frame, class, suffix)?,
                "inertial" => {
                    if world {
                        return Err(c.err("the world body cannot have an <inertial>"));
                    }
                    if self.work[body].inertial.is_some() {
                        return Err(c.err(format!("body '{}' has a second <inertial>", self.bodies[body].name)));
                    }
                    let props = self.inertial(c)?;
                    self.work[body].inertial = Some((c, props));
                }
                "joint" | "freejoint" => {
                    if world {
                        return Err(c.err("the world body cannot have joints"));
                    }
                    self.count(c)?;
                    let j = self.joint(c, body, frame, class, suffix)?;
                    self.bodies[body].joints.push(j);
                }
                "geom" => {
                    self.count(c)?;
                    self.geom(c, body, frame, class, suffix)?;
                }
                "site" => {
                    self.count(c)?;
                    let s = self.site(c, frame, class, suffix)?;
                    self.bodies[body].sites.push(s);
                }
                "camera" | "light" => {}
                "composite" | "flexcomp" | "attach" | "plugin" => {
                    return Err(c.err(format!("<{}> is not supported by treedyn's MJCF reader", c.tag)));
                }
                other => return Err(c.err(format!("unknown element <{other}> in a body"))),
            }
        }
        Ok(())
    }

    /// `<replicate count offset euler sep>`: its children `count` times, copy i in a frame at the
    /// i-th accumulated offset and rotated by i × euler, names suffixed with i (zero-padded).
    fn replicate(&mut self, c: &'a Elem, body: usize, frame: Pose, class: ClassId, suffix: &str) -> Result<()> {
        c.check_attrs(&["count", "offset", "euler", "sep", "childclass"])?;
        let count = c.int("count")?.ok_or_else(|| c.err("has no 'count' attribute"))?;
        if !(1..=MAX_ELEMENTS as i64).contains(&count) {
            return Err(c.err(format!("count {count} must be at least 1")));
        }
        let offset = c.array::<3>("offset")?.unwrap_or([0.0; 3]);
        let euler = c.array::<3>("euler")?.unwrap_or([0.0; 3]);
        let sep = c.attr("sep").unwrap_or("");
        let childclass = self.classes.class_of(c, "childclass", class)?;
        let digits = count.to_string().len();
        let mut pos = [0.0; 3];
        for i in 0..count {
            let angles = euler.map(|a| a * i as f64);
            let quat = Alternative::Euler(angles).quaternion(self.compiler.degree, &self.compiler.eulerseq).map_err(|m| c.err(m))?;
            let here = Pose { pos, quat };
            let s = format!("{sep}{i:0digits$}{suffix}");
            self.walk(c, body, frame.then(&here), childclass, &s)?;
            let d = pose::rotate(&quat, &offset);
            pos = [pos[0] + d[0], pos[1] + d[1], pos[2] + d[2]];
        }
        Ok(())
    }

    /// `<inertial>`: mass, centre and principal axes and moments, as written (no bounds yet).
    fn inertial(&mut self, c: &'a Elem) -> Result<MassProps> {
        c.check_attrs(INERTIAL_ATTRS)?;
        let pos = c.array::<3>("pos")?.ok_or_else(|| c.err("has no 'pos' attribute (an <inertial> needs pos and mass)"))?;
        let mass = c.num("mass")?.ok_or_else(|| c.err("has no 'mass' attribute (an <inertial> needs pos and mass)"))?;
        let diag = c.array::<3>("diaginertia")?;
        let full = c.array::<6>("fullinertia")?;
        let orientation = own_orientation(c)?;
        let (quat, diag) = match (full, diag) {
            (Some(_), Some(_)) => return Err(c.err("has both fullinertia and diaginertia: give one")),
            (Some(f), None) => {
                if ["quat", "axisangle", "xyaxes", "zaxis", "euler"].iter().any(|a| c.attr(a).is_some()) {
                    return Err(c.err("has fullinertia and an orientation: fullinertia is in the body's axes, give no orientation"));
                }
                let t = Mat3([[f[0], f[3], f[4]], [f[3], f[1], f[5]], [f[4], f[5], f[2]]]);
                let (q, d) = principal_axes(&t);
                if d[2] < EPS {
                    return Err(c.err(format!(
                        "fullinertia has principal moments {:e}, {:e}, {:e}: they must be positive",
                        d[0], d[1], d[2]
                    )));
                }
                (q, d)
            }
            (None, d) => (orientation.resolve(self.compiler)?, d.unwrap_or([0.0; 3])),
        };
        Ok(MassProps { mass, pos, quat, diag })
    }

    /// A `<joint>` or `<freejoint>`.
    fn joint(&mut self, c: &'a Elem, body: usize, frame: Pose, class: ClassId, suffix: &str) -> Result<MjJoint<'a>> {
        // unnamed: numbered by `finish`
        let name = c.attr("name").map(|n| format!("{n}{suffix}")).unwrap_or_default();
        let free = |name: String, e: &'a Elem| MjJoint {
            e,
            name,
            kind: JointKind::Free,
            pos: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            reference: 0.0,
            range: None,
            damping: 0.0,
            frictionloss: 0.0,
            armature: 0.0,
            stiffness: 0.0,
            springref: 0.0,
        };
        if c.tag == "freejoint" {
            // no defaults: a <freejoint> takes only its name, group and align
            c.check_attrs(&["name", "group", "align"])?;
            c.int("group")?;
            if let Some(a) = c.keyword("align", &["false", "true", "auto"])? {
                self.work[body].align = match a.as_str() {
                    "true" => Some(true),
                    "false" => Some(false),
                    _ => None,
                };
            }
            return Ok(free(name, c));
        }
        c.check_attrs(JOINT_ATTRS)?;
        let class = self.classes.class_of(c, "class", class)?;
        let r = Resolved { e: c, kind: "joint", class, classes: self.classes };
        let kind = match r.keyword("type", &["hinge", "slide", "ball", "free"])?.unwrap_or("hinge") {
            "slide" => JointKind::Slide,
            "ball" => JointKind::Ball,
            "free" => JointKind::Free,
            _ => JointKind::Hinge,
        };
        let limited = r.keyword("limited", &["false", "true", "auto"])?.unwrap_or("auto");
        let range = r.array::<2>("range")?;
        let degree = self.compiler.degree && matches!(kind, JointKind::Hinge | JointKind::Ball);
        let to_si = |x: f64| if degree { x * std::f64::consts::PI / 180.0 } else { x };
        if kind == JointKind::Free {
            if limited == "true" {
                return Err(c.err("a free joint cannot be limited"));
            }
            let mut j = free(name, c);
            j.armature = self.nonnegative(&r, "armature")?;
            j.frictionloss = self.nonnegative(&r, "frictionloss")?;
            j.damping = self.polynomial(&r, "damping")?;
            j.stiffness = self.polynomial(&r, "stiffness")?;
            return Ok(j);
        }
        let has_range = range.is_some_and(|g| !(g[0] == 0.0 && g[1] == 0.0));
        if limited == "auto" && !self.compiler.autolimits && has_range {
            return Err(c.err(
                "has a range but no 'limited', and the compiler's autolimits is false: set limited=\"true\" or \"false\", or autolimits=\"true\"",
            ));
        }
        let g = range.unwrap_or([0.0; 2]);
        let is_limited = limited == "true" || (limited == "auto" && g[0] < g[1]);
        let range = if is_limited {
            if kind != JointKind::Ball && g[0] >= g[1] {
                return Err(c.err(format!("range {} {} is empty: range[0] must be below range[1]", g[0], g[1])));
            }
            if kind == JointKind::Ball && g[0] != 0.0 {
                return Err(c.err(format!("range[0] of a ball joint must be 0 (got {})", g[0])));
            }
            Some((to_si(g[0]), to_si(g[1])))
        } else {
            None
        };
        // pos and axis are in the body frame, moved by the enclosing <frame>s
        let p = r.array::<3>("pos")?.unwrap_or([0.0; 3]);
        let pos = frame.then(&Pose::at(p)).pos;
        let mut axis = [0.0, 0.0, 1.0];
        if kind != JointKind::Ball {
            let a = r.array::<3>("axis")?.unwrap_or([0.0, 0.0, 1.0]);
            axis = pose::rotate(&frame.quat, &a);
            if pose::normalize(&mut axis) < EPS {
                return Err(c.err(format!("axis {} {} {} is (nearly) zero", a[0], a[1], a[2])));
            }
        }
        if let Some(sd) = r.array::<2>("springdamper")? {
            if sd != [0.0, 0.0] {
                self.warnings.push(c, "springdamper ignored: the stiffness and damping it would set (from the mass matrix at qpos0) are not computed; give stiffness and damping");
            }
        }
        let (stiffness, damping) = (self.polynomial(&r, "stiffness")?, self.polynomial(&r, "damping")?);
        if kind == JointKind::Ball && range.is_some() {
            self.warnings.push(c, "range of a ball joint (a cone limit) not loaded: treedyn keeps no position limits on ball joints");
        }
        Ok(MjJoint {
            e: c,
            name,
            kind,
            pos,
            axis,
            reference: to_si(r.num("ref")?.unwrap_or(0.0)),
            range,
            damping,
            frictionloss: self.nonnegative(&r, "frictionloss")?,
            armature: self.nonnegative(&r, "armature")?,
            stiffness,
            springref: to_si(r.num("springref")?.unwrap_or(0.0)),
        })
    }

    /// A number attribute that must not be negative (default 0).
    fn nonnegative(&self, r: &Resolved, attr: &str) -> Result<f64> {
        let x = r.num(attr)?.unwrap_or(0.0);
        if x < 0.0 {
            let (src, _) = r.raw(attr).unwrap_or((r.e, ""));
            return Err(src.err(format!("{attr} {x} is negative")));
        }
        Ok(x)
    }

    /// The linear coefficient of a `damping` or `stiffness` polynomial (1 to 3 numbers); the
    /// higher-order terms are not modelled and give a warning.
    fn polynomial(&mut self, r: &Resolved, attr: &str) -> Result<f64> {
        let Some(v) = r.nums(attr, 1, 3)? else { return Ok(0.0) };
        if v[0] < 0.0 {
            let (src, _) = r.raw(attr).unwrap_or((r.e, ""));
            return Err(src.err(format!("{attr} {} is negative", v[0])));
        }
        if v[1..].iter().any(|&x| x != 0.0) {
            self.warnings.push(r.e, &format!("{attr} has non-linear terms ({}): only the linear coefficient {} is loaded", v[1..].iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", "), v[0]));
        }
        Ok(v[0])
    }

    /// A `<geom>`: its mass properties in the body frame when they count in the body's inertia.
    fn geom(&mut self, c: &'a Elem, body: usize, frame: Pose, class: ClassId, suffix: &str) -> Result<()> {
        c.check_attrs(GEOM_ATTRS)?;
        let class = self.classes.class_of(c, "class", class)?;
        let r = Resolved { e: c, kind: "geom", class, classes: self.classes };
        let ty = r
            .keyword("type", &["plane", "hfield", "sphere", "capsule", "ellipsoid", "cylinder", "box", "mesh", "sdf"])?
            .unwrap_or("sphere");
        let contype = r.int("contype")?.unwrap_or(1);
        let conaffinity = r.int("conaffinity")?.unwrap_or(1);
        if contype != 0 || conaffinity != 0 {
            self.collision_geoms += 1;
        }
        let group = r.int("group")?.unwrap_or(0);
        let mut size = [0.0; 3];
        if let Some(v) = r.nums("size", 1, 3)? {
            size[..v.len()].copy_from_slice(&v);
        }
        let explicit = self.work[body].inertial.is_some() || self.has_inertial(body);
        let infer = body != 0
            && (!explicit || self.compiler.inertiafromgeom == FromGeom::True)
            && group >= self.compiler.inertiagrouprange[0]
            && group <= self.compiler.inertiagrouprange[1];
        let mesh = r.raw("mesh").map(|(_, m)| m);
        let fromto = r.array::<6>("fromto")?;
        let mut pose_ = Pose::IDENTITY;
        if let Some(f) = fromto {
            if !matches!(ty, "capsule" | "cylinder" | "ellipsoid" | "box") {
                return Err(c.err(format!("fromto needs a capsule, cylinder, box or ellipsoid, not a {ty}")));
            }
            if mesh.is_some() {
                return Err(c.err("fromto cannot be used with a mesh"));
            }
            if r.array::<3>("pos")?.is_some_and(|p| p != [0.0; 3]) {
                return Err(c.err("has both pos and fromto: give one"));
            }
            let mut v = [f[0] - f[3], f[1] - f[4], f[2] - f[5]];
            size[1] = pose::normalize(&mut v) / 2.0;
            if size[1] < EPS {
                return Err(c.err("fromto's two points are (nearly) the same"));
            }
            if ty == "ellipsoid" || ty == "box" {
                size[2] = size[1];
                size[1] = size[0];
            }
            pose_ = Pose { pos: [(f[0] + f[3]) / 2.0, (f[1] + f[4]) / 2.0, (f[2] + f[5]) / 2.0], quat: pose::z_to(&v) };
        } else {
            pose_.pos = r.array::<3>("pos")?.unwrap_or([0.0; 3]);
            pose_.quat = r.orientation()?.resolve(self.compiler)?;
        }
        let shape = match ty {
            "sphere" => Some(Shape::Sphere(size[0])),
            "capsule" => Some(Shape::Capsule(size[0], size[1])),
            "cylinder" => Some(Shape::Cylinder(size[0], size[1])),
            "ellipsoid" => Some(Shape::Ellipsoid(size)),
            "box" => Some(Shape::Box(size)),
            _ => None,
        };
        if let Some(_s) = shape {
            let n = match ty {
                "sphere" => 1,
                "capsule" | "cylinder" => 2,
                _ => 3,
            };
            if mesh.is_none() {
                if let Some(k) = (0..n).find(|&k| !(size[k] > 0.0)) {
                    return Err(c.err(format!("size[{k}] of a {ty} must be positive (size {} {} {})", size[0], size[1], size[2])));
                }
            }
        }
        if (contype != 0 || conaffinity != 0) && body != 0 {
            use crate::model::Shape as S;
            let kept = match (shape, mesh) {
                (Some(Shape::Sphere(r)), None) => Ok((Pose::IDENTITY, S::Sphere { radius: r })),
                (Some(Shape::Capsule(r, h)), None) => Ok((Pose::IDENTITY, S::Capsule { radius: r, half_length: h })),
                (Some(Shape::Cylinder(r, h)), None) => Ok((Pose::IDENTITY, S::Cylinder { radius: r, half_length: h })),
                (Some(Shape::Box(half)), None) => Ok((Pose::IDENTITY, S::Box { half })),
                // a mesh: its convex hull's vertices, the geom moved (as MuJoCo moves it) to the
                // mesh's centre of mass and principal axes; a mesh that cannot be read is skipped
                (None, Some(name)) if ty == "mesh" => match self.meshes.hull(c, name) {
                    Ok((hull, mi)) => Ok((Pose { pos: mi.com.0, quat: mi.quat }, S::Mesh { hull })),
                    Err(e) => Err(format!(": {e}")),
                },
                _ => Err(String::new()),
            };
            match kept {
                Ok((centre, k)) => self.bodies[body].collision.push((frame.then(&pose_.then(&centre)), k)),
                Err(why) => self.collision_skipped.push(format!("{}:{}: {}: a {ty} geom{why}", c.file, c.line, c.describe())),
            }
        }
        let index = self.bodies[body].n_geoms;
        self.bodies[body].n_geoms += 1;
        if (0..=2).contains(&group) && ty != "plane" {
            self.visual(&r, body, frame.then(&pose_), ty, size, mesh, index, suffix)?;
        }
        if !infer {
            return Ok(());
        }
        let shell = r.boolean("shellinertia")?.unwrap_or(false);
        let mass = r.num("mass")?;
        let density = r.num("density")?.unwrap_or(1000.0);
        if mass.is_some_and(|m| m < 0.0) || density < 0.0 {
            return Err(c.err(format!("mass {} or density {density} is negative", mass.unwrap_or(0.0))));
        }
        if mass == Some(0.0) || (mass.is_none() && density == 0.0) {
            return Ok(());
        }
        if let (Some(name), "mesh") = (mesh, ty) {
            if shell {
                return Err(c.err("shellinertia on a mesh geom: give the mesh asset inertia=\"shell\" instead"));
            }
            let mi = self.meshes.get(c, name)?;
            let m = match mass {
                Some(m) if mi.measure > EPS => m,
                Some(_) => return Ok(()),
                None => density * mi.measure,
            };
            if !(m > EPS) {
                return Ok(());
            }
            // MuJoCo moves a mesh geom to the mesh's centre of mass and principal axes
            let centre = Pose { pos: mi.com.0, quat: mi.quat };
            let p = frame.then(&pose_.then(&centre));
            self.work[body].geoms.push(MassProps { mass: m, pos: p.pos, quat: p.quat, diag: mi.principal_inertia(m).0 });
            return Ok(());
        }
        let Some(shape) = shape.filter(|_| mesh.is_none()) else {
            if ty == "plane" {
                return Ok(()); // no volume: no mass
            }
            return Err(c.err(format!(
                "{} geoms in a body's inertia are not supported (body '{}'): give the body an <inertial>, or put the geom in a group outside inertiagrouprange, or give it mass=\"0\"",
                if mesh.is_some() { format!("{ty} geoms fitted to a mesh") } else { ty.to_string() },
                self.bodies[body].name
            )));
        };
        let volume = shape.volume(shell);
        let m = match mass {
            Some(m) if volume > EPS => m,
            Some(_) => return Ok(()),
            None => density * volume,
        };
        if !(m > EPS) {
            return Ok(());
        }
        let diag = shape.moments(m, shell);
        let p = frame.then(&pose_);
        self.work[body].geoms.push(MassProps { mass: m, pos: p.pos, quat: p.quat, diag });
        Ok(())
    }

    /// Geom `r` (of type `ty`, its `size` after `fromto`, at `pose` in the body frame, naming
    /// `mesh`, the `index`-th geom of body `body`) kept as a drawn geom, or listed as skipped.
    #[allow(clippy::too_many_arguments)]
    fn visual(&mut self, r: &Resolved, body: usize, pose: Pose, ty: &str, size: [f64; 3], mesh: Option<&str>, index: usize, suffix: &str) -> Result<()> {
        let c = r.e;
        let skip = |why: String| format!("{}:{}: {}: a {ty} geom on body '{}' is not drawn: {why}", c.file, c.line, c.describe(), self.bodies[body].name);
        let shape = match (ty, mesh) {
            ("mesh", Some(m)) => match self.meshes.visual(m)? {
                Ok(s) => s,
                Err(why) => {
                    self.visual_skipped.push(skip(why));
                    return Ok(());
                }
            },
            ("mesh", None) => {
                self.visual_skipped.push(skip("it names no mesh".into()));
                return Ok(());
            }
            (_, Some(m)) if matches!(ty, "sphere" | "capsule" | "cylinder" | "ellipsoid" | "box") => {
                self.visual_skipped.push(skip(format!("a primitive fitted to mesh '{m}' is not supported")));
                return Ok(());
            }
            ("sphere", None) => VisualShape::Sphere { radius: size[0] },
            ("capsule", None) => VisualShape::Capsule { radius: size[0], half_length: size[1] },
            ("cylinder", None) => VisualShape::Cylinder { radius: size[0], half_length: size[1] },
            ("ellipsoid", None) => VisualShape::Ellipsoid { radii: size },
            ("box", None) => VisualShape::Box { half: size },
            _ => {
                self.visual_skipped.push(skip("only spheres, capsules, cylinders, ellipsoids, boxes and file meshes are drawn".into()));
                return Ok(());
            }
        };
        const GREY: [f64; 4] = [0.5, 0.5, 0.5, 1.0];
        let mut rgba = r.array::<4>("rgba")?.unwrap_or(GREY);
        if let Some((_, m)) = r.raw("material") {
            match self.materials.get(m) {
                Some(&mat) if rgba == GREY => rgba = mat,
                Some(_) => {}
                None => self.visual_skipped.push(format!(
                    "{}:{}: {}: material '{m}' is not a material asset: the geom is drawn in its own rgba",
                    c.file,
                    c.line,
                    c.describe()
                )),
            }
        }
        let name = c.attr("name").map(|n| format!("{n}{suffix}")).unwrap_or_default();
        self.bodies[body].visual.push(MjVisual { name, named: c.attr("name").is_some(), index, pose, shape, rgba });
        Ok(())
    }

    /// Whether body `body`'s element has an `<inertial>`, before or after the geom being read
    /// (MuJoCo decides `inertiafromgeom="auto"` on the whole body, whatever the order).
    fn has_inertial(&self, body: usize) -> bool {
        self.bodies[body].e.is_some_and(|e| e.children_named("inertial").next().is_some())
    }

    /// A `<site>`.
    fn site(&mut self, c: &'a Elem, frame: Pose, class: ClassId, suffix: &str) -> Result<MjSite> {
        c.check_attrs(SITE_ATTRS)?;
        let class = self.classes.class_of(c, "class", class)?;
        let r = Resolved { e: c, kind: "site", class, classes: self.classes };
        let name = c.attr("name").map(|n| format!("{n}{suffix}")).unwrap_or_default();
        let ty = r.keyword("type", &["sphere", "capsule", "ellipsoid", "cylinder", "box", "plane", "hfield", "mesh", "sdf"])?.unwrap_or("sphere");
        if matches!(ty, "plane" | "hfield" | "mesh") {
            return Err(c.err(format!("a site cannot be a {ty}")));
        }
        let pose_ = match r.array::<6>("fromto")? {
            Some(f) => {
                if !matches!(ty, "capsule" | "cylinder" | "ellipsoid" | "box") {
                    return Err(c.err(format!("fromto needs a capsule, cylinder, box or ellipsoid, not a {ty}")));
                }
                let mut v = [f[0] - f[3], f[1] - f[4], f[2] - f[5]];
                if pose::normalize(&mut v) / 2.0 < EPS {
                    return Err(c.err("fromto's two points are (nearly) the same"));
                }
                Pose { pos: [(f[0] + f[3]) / 2.0, (f[1] + f[4]) / 2.0, (f[2] + f[5]) / 2.0], quat: pose::z_to(&v) }
            }
            None => Pose { pos: r.array::<3>("pos")?.unwrap_or([0.0; 3]), quat: r.orientation()?.resolve(self.compiler)? },
        };
        Ok(MjSite { name, named: c.attr("name").is_some(), pose: frame.then(&pose_) })
    }

    /// Body `b`'s inertia as MuJoCo's compiler sets it: from its geoms (`inertiafromgeom` true, or
    /// auto without `<inertial>`), else its `<inertial>`; then `boundmass`, `boundinertia` and the
    /// triangle inequality (`balanceinertia`).
    fn body_inertia(&mut self, b: usize) -> Result<()> {
        let w = &self.work[b];
        let e = self.bodies[b].e.expect("a body element");
        let mut props = w.inertial.map(|(_, p)| p);
        let from_geoms = match self.compiler.inertiafromgeom {
            FromGeom::True => true,
            FromGeom::Auto => props.is_none(),
            FromGeom::False => false,
        };
        if from_geoms && !w.geoms.is_empty() {
            props = Some(combine(&w.geoms).ok_or_else(|| e.err("its geoms' masses sum to (nearly) zero: cannot compute its centre of mass"))?);
        }
        // no inertia anywhere: MuJoCo puts the (zero) mass at the body's own pos and quat
        let mut p = props.unwrap_or(MassProps { mass: 0.0, pos: w.own_pose.pos, quat: w.own_pose.quat, diag: [0.0; 3] });
        pose::normalize(&mut p.quat);
        p.mass = p.mass.max(self.compiler.boundmass);
        p.diag = p.diag.map(|d| d.max(self.compiler.boundinertia));
        let el = w.inertial.map(|(i, _)| i).unwrap_or(e);
        if p.mass < 0.0 || p.diag.iter().any(|&d| d < 0.0) {
            return Err(el.err(format!(
                "mass {} and principal moments {} {} {} of body '{}' cannot be negative",
                p.mass, p.diag[0], p.diag[1], p.diag[2], self.bodies[b].name
            )));
        }
        let d = p.diag;
        if d[0] + d[1] < d[2] || d[0] + d[2] < d[1] || d[1] + d[2] < d[0] {
            if self.compiler.balanceinertia {
                let mean = (d[0] + d[1] + d[2]) / 3.0;
                p.diag = [mean; 3];
            } else {
                return Err(el.err(format!(
                    "the principal moments {} {} {} of body '{}' violate the triangle inequality A + B >= C (set the compiler's balanceinertia to average them)",
                    d[0], d[1], d[2], self.bodies[b].name
                )));
            }
        }
        self.bodies[b].inertia = p;
        Ok(())
    }

    /// MuJoCo's check: a body with joints needs mass and principal moments of at least mjMINVAL,
    /// from itself or from a body welded to it (a descendant without joints).
    fn check_moving_masses(&self) -> Result<()> {
        let n = self.bodies.len();
        let mut children = vec![Vec::new(); n];
        for b in 1..n {
            children[self.bodies[b].parent].push(b);
        }
        let ok = |b: usize| {
            let i = &self.bodies[b].inertia;
            i.mass >= MINVAL && i.diag.iter().all(|&d| d >= MINVAL)
        };
        fn welded(b: usize, children: &[Vec<usize>], bodies: &[MjBody], ok: &dyn Fn(usize) -> bool) -> bool {
            ok(b) || children[b].iter().any(|&c| bodies[c].joints.is_empty() && welded(c, children, bodies, ok))
        }
        for b in 1..n {
            if !self.bodies[b].joints.is_empty() && !welded(b, &children, &self.bodies, &ok) {
                let i = &self.bodies[b].inertia;
                let e = self.bodies[b].e.expect("a body element");
                return Err(e.err(format!(
                    "body '{}' moves (it has joints) but has mass {:e} and principal moments {:e} {:e} {:e}: a moving body needs mass and inertia of at least 1e-15 (MuJoCo's mjMINVAL), its own or a welded child's",
                    self.bodies[b].name, i.mass, i.diag[0], i.diag[1], i.diag[2]
                )));
            }
        }
        Ok(())
    }

    /// With `alignfree` (or the free joint's `align="true"`), a free body without children
    /// takes its inertial frame as its frame: qpos is then the pose of its centre and principal
    /// axes, and its sites, drawn geoms and collision geoms are re-expressed in that frame.
    fn align_free(&mut self, b: usize) {
        let body = &self.bodies[b];
        let align = self.work[b].align.unwrap_or(self.compiler.alignfree);
        if !(align && body.joints.len() == 1 && body.joints[0].kind == JointKind::Free && body.n_children == 0) {
            return;
        }
        let i = body.inertia;
        let ipose = Pose { pos: i.pos, quat: i.quat };
        let inv_q = [ipose.quat[0], -ipose.quat[1], -ipose.quat[2], -ipose.quat[3]];
        let back = pose::rotate(&inv_q, &ipose.pos);
        let inv = Pose { pos: [-back[0], -back[1], -back[2]], quat: inv_q };
        let body = &mut self.bodies[b];
        body.pose = body.pose.then(&ipose);
        body.inertia.pos = [0.0; 3];
        body.inertia.quat = [1.0, 0.0, 0.0, 0.0];
        for s in &mut body.sites {
            s.pose = inv.then(&s.pose);
        }
        for v in &mut body.visual {
            v.pose = inv.then(&v.pose);
        }
        for (pose, _) in &mut body.collision {
            *pose = inv.then(pose);
        }
    }
}
