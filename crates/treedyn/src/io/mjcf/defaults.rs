//! `<compiler>` settings and `<default>` classes.
//!
//! A class holds, per element kind (`joint`, `geom`, `site`, `mesh`, `tendon`, `equality` and
//! `actuator`, which every actuator shortcut such as `<motor>` or `<position>` writes), the
//! attributes written in its `<default>`; a nested class starts from its parent's values. An
//! element takes its own `class`, else the class in force where it is written: the nearest
//! enclosing `childclass` of a `<body>`, `<frame>` or `<replicate>`, else `main`. An attribute
//! is then the element's own, else its class's, else the class's parent's, and so on.

use std::collections::HashMap;

use super::pose::Alternative;
use super::xml::{Attributes, Elem};
use crate::error::Result;

/// `inertiafromgeom`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum FromGeom {
    /// Inertia only from `<inertial>`.
    False,
    /// Inertia always from the geoms (overriding `<inertial>`).
    True,
    /// From the geoms for bodies without `<inertial>` (the default).
    Auto,
}

/// The `<compiler>` settings that change the model's dynamics.
#[derive(Clone, Debug)]
pub(crate) struct Compiler {
    /// Angles in degrees (the MJCF default) rather than radians.
    pub degree: bool,
    /// Euler sequence (lowercase: intrinsic, uppercase: extrinsic).
    pub eulerseq: [u8; 3],
    /// Where body inertias come from.
    pub inertiafromgeom: FromGeom,
    /// Geom groups counted in inertias (inclusive).
    pub inertiagrouprange: [i64; 2],
    /// Lower bound on every moving body's mass.
    pub boundmass: f64,
    /// Lower bound on every moving body's principal moments.
    pub boundinertia: f64,
    /// Principal moments violating A + B ≥ C are set to their mean instead of refused.
    pub balanceinertia: bool,
    /// Scale all masses so that they sum to this (when positive).
    pub settotalmass: f64,
    /// A joint with a range and no `limited` is limited.
    pub autolimits: bool,
    /// Folder of mesh files (`meshdir`, else `assetdir`).
    pub meshdir: Option<String>,
    /// Free bodies' frames moved to their inertial frames.
    pub alignfree: bool,
}

impl Default for Compiler {
    fn default() -> Self {
        Compiler {
            degree: true,
            eulerseq: *b"xyz",
            inertiafromgeom: FromGeom::Auto,
            inertiagrouprange: [0, 5],
            boundmass: 0.0,
            boundinertia: 0.0,
            balanceinertia: false,
            settotalmass: -1.0,
            autolimits: true,
            meshdir: None,
            alignfree: false,
        }
    }
}

/// The attributes of `<compiler>`.
const COMPILER_ATTRS: &[&str] = &[
    "autolimits", "boundmass", "boundinertia", "settotalmass", "balanceinertia", "strippath", "coordinate", "angle",
    "fitaabb", "eulerseq", "meshdir", "texturedir", "discardvisual", "usethread", "fusestatic", "inertiafromgeom",
    "inertiagrouprange", "saveinertial", "assetdir", "alignfree", "conflict",
];

impl Compiler {
    /// Applies one `<compiler>` element (several apply in document order).
    pub fn read(&mut self, e: &Elem) -> Result<()> {
        e.check_attrs(COMPILER_ATTRS)?;
        if let Some(a) = e.keyword("angle", &["degree", "radian"])? {
            self.degree = a == "degree";
        }
        if let Some(s) = e.attr("eulerseq") {
            let b = s.trim().as_bytes();
            if b.len() != 3 || !b.iter().all(|c| b"xyzXYZ".contains(c)) {
                return Err(e.err(format!("eulerseq '{s}' must be three letters of x, y, z, X, Y, Z")));
            }
            self.eulerseq = [b[0], b[1], b[2]];
        }
        if let Some(a) = e.keyword("inertiafromgeom", &["false", "true", "auto"])? {
            self.inertiafromgeom = match a.as_str() {
                "false" => FromGeom::False,
                "true" => FromGeom::True,
                _ => FromGeom::Auto,
            };
        }
        if let Some(t) = e.attr("inertiagrouprange") {
            let v: Vec<i64> = t.split_whitespace().map(|x| x.parse::<i64>()).collect::<std::result::Result<_, _>>()
                .map_err(|_| e.err(format!("inertiagrouprange '{t}' is not two integers")))?;
            if v.len() != 2 {
                return Err(e.err(format!("inertiagrouprange '{t}' is not two integers")));
            }
            self.inertiagrouprange = [v[0], v[1]];
        }
        for (attr, slot) in [("boundmass", &mut self.boundmass), ("boundinertia", &mut self.boundinertia)] {
            if let Some(x) = e.num(attr)? {
                if x < 0.0 {
                    return Err(e.err(format!("{attr} {x} is negative")));
                }
                *slot = x;
            }
        }
        if let Some(x) = e.num("settotalmass")? {
            self.settotalmass = x;
        }
        if let Some(b) = e.boolean("balanceinertia")? {
            self.balanceinertia = b;
        }
        if let Some(b) = e.boolean("autolimits")? {
            self.autolimits = b;
        }
        if let Some(b) = e.boolean("alignfree")? {
            self.alignfree = b;
        }
        if e.keyword("coordinate", &["local", "global"])?.as_deref() == Some("global") {
            return Err(e.err("coordinate 'global' is not supported (MuJoCo dropped it too): convert the model to local coordinates"));
        }
        if let Some(d) = e.attr("assetdir") {
            self.meshdir = Some(d.to_string());
        }
        if let Some(d) = e.attr("meshdir") {
            self.meshdir = Some(d.to_string());
        }
        Ok(())
    }
}

/// Index of a default class in [`Classes::list`]; 0 is `main`.
pub(crate) type ClassId = usize;

/// One `<default>` class.
#[derive(Debug)]
pub(crate) struct Class<'a> {
    /// Its name.
    #[allow(dead_code)]
    pub name: String,
    /// The enclosing class (None for `main`).
    pub parent: Option<ClassId>,
    /// The elements written in it, per kind (`actuator` collects every actuator shortcut).
    pub elems: HashMap<&'static str, Vec<&'a Elem>>,
}

/// Every default class of the model.
#[derive(Debug)]
pub(crate) struct Classes<'a> {
    /// The classes; `list[0]` is `main`.
    pub list: Vec<Class<'a>>,
    by_name: HashMap<String, ClassId>,
}

/// The element kinds a class can hold, and the tags that write them.
fn kind_of(tag: &str) -> Option<&'static str> {
    Some(match tag {
        "joint" => "joint",
        "geom" => "geom",
        "site" => "site",
        "mesh" => "mesh",
        "material" => "material",
        "tendon" => "tendon",
        "equality" => "equality",
        "general" | "motor" | "position" | "velocity" | "damper" | "intvelocity" | "orientation" | "pid" | "cylinder"
        | "muscle" | "adhesion" | "dcmotor" => "actuator",
        _ => return None,
    })
}

impl<'a> Classes<'a> {
    /// The classes of the top-level `<default>` elements of `root` (each one `main`).
    pub fn read(root: &'a Elem) -> Result<Classes<'a>> {
        let mut c = Classes {
            list: vec![Class { name: "main".into(), parent: None, elems: HashMap::new() }],
            by_name: HashMap::from([("main".to_string(), 0)]),
        };
        for d in root.children_named("default") {
            if let Some(n) = d.attr("class") {
                if n != "main" {
                    return Err(d.err(format!("the top-level default class is 'main' and cannot be renamed (class '{n}')")));
                }
            }
            c.add(d, 0)?;
        }
        Ok(c)
    }

    /// Adds the contents of `<default>` element `d` to class `id`, and its nested classes.
    fn add(&mut self, d: &'a Elem, id: ClassId) -> Result<()> {
        d.check_attrs(&["class"])?;
        for e in &d.children {
            if let Some(kind) = kind_of(&e.tag) {
                if e.attr("name").is_some() || e.attr("class").is_some() {
                    return Err(e.err("an element of a <default> cannot have a 'name' or 'class'"));
                }
                self.list[id].elems.entry(kind).or_default().push(e);
            }
        }
        for e in d.children_named("default") {
            let name = e.attr("class").ok_or_else(|| e.err("a nested <default> needs a 'class' name"))?;
            if name.is_empty() {
                return Err(e.err("a nested <default> needs a non-empty 'class' name"));
            }
            if self.by_name.contains_key(name) {
                return Err(e.err(format!("default class '{name}' is defined twice")));
            }
            let child = self.list.len();
            self.list.push(Class { name: name.to_string(), parent: Some(id), elems: HashMap::new() });
            self.by_name.insert(name.to_string(), child);
            self.add(e, child)?;
        }
        Ok(())
    }

    /// The class named by attribute `attr` (`class` or `childclass`) of `e`, else `current`.
    pub fn class_of(&self, e: &Elem, attr: &str, current: ClassId) -> Result<ClassId> {
        match e.attr(attr) {
            None => Ok(current),
            Some(n) => self.by_name.get(n).copied().ok_or_else(|| e.err(format!("{attr} '{n}' is not a default class"))),
        }
    }

    /// The element of `kind` in class `class` or an ancestor that writes attribute `attr`, nearest
    /// first, with the value.
    pub fn lookup(&self, kind: &str, class: ClassId, attr: &str) -> Option<(&'a Elem, &'a str)> {
        let mut c = Some(class);
        while let Some(id) = c {
            if let Some(list) = self.list[id].elems.get(kind) {
                for e in list.iter().rev() {
                    if let Some(v) = e.attr(attr) {
                        return Some((e, v));
                    }
                }
            }
            c = self.list[id].parent;
        }
        None
    }
}

/// An element read with its class: attributes come from the element, else from the class chain.
#[derive(Clone, Copy)]
pub(crate) struct Resolved<'c, 'a> {
    /// The element.
    pub e: &'a Elem,
    /// The element kind in the classes.
    pub kind: &'static str,
    /// Its class.
    pub class: ClassId,
    /// The classes.
    pub classes: &'c Classes<'a>,
}

impl<'c, 'a> Resolved<'c, 'a> {
    /// The attribute's text and the element it is written in (the element or a default).
    pub fn raw(&self, attr: &str) -> Option<(&'a Elem, &'a str)> {
        match self.e.attr(attr) {
            Some(v) => Some((self.e, v)),
            None => self.classes.lookup(self.kind, self.class, attr),
        }
    }
    /// A keyword among `choices`.
    pub fn keyword(&self, attr: &str, choices: &[&str]) -> Result<Option<&'a str>> {
        match self.raw(attr) {
            None => Ok(None),
            Some((src, t)) if choices.contains(&t.trim()) => {
                let _ = src;
                Ok(Some(t.trim()))
            }
            Some((src, t)) => Err(src.err(format!("{attr} '{t}' is not one of {}", choices.join(", ")))),
        }
    }
    /// A boolean.
    pub fn boolean(&self, attr: &str) -> Result<Option<bool>> {
        Ok(self.keyword(attr, &["true", "false"])?.map(|t| t == "true"))
    }
    /// The orientation: the nearest alternative to `quat` (element first, then its classes),
    /// else the nearest `quat`, else the identity; as MuJoCo reads it, a class's alternative
    /// overrides the element's own `quat`.
    pub fn orientation(&self) -> Result<Orientation<'a>> {
        let mut chain: Vec<&Elem> = vec![self.e];
        let mut c = Some(self.class);
        while let Some(id) = c {
            if let Some(list) = self.classes.list[id].elems.get(self.kind) {
                chain.extend(list.iter().rev());
            }
            c = self.classes.list[id].parent;
        }
        let mut quat = None;
        for e in &chain {
            if let Some(alt) = alternative(e)? {
                return Ok(Orientation::Alternative(alt, e));
            }
            if quat.is_none() {
                quat = read_quat(e)?;
            }
        }
        Ok(Orientation::Quat(quat.unwrap_or([1.0, 0.0, 0.0, 0.0])))
    }
}

impl Attributes for Resolved<'_, '_> {
    fn text_of(&self, attr: &str) -> Option<(&Elem, &str)> {
        self.raw(attr)
    }
}

/// An orientation as written: a quaternion (not yet normalised), or an alternative with the
/// element that wrote it.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Orientation<'a> {
    /// `quat`, or the identity.
    Quat([f64; 4]),
    /// `axisangle`, `xyaxes`, `zaxis` or `euler`.
    Alternative(Alternative, &'a Elem),
}

impl Orientation<'_> {
    /// The unit quaternion.
    pub fn resolve(&self, compiler: &Compiler) -> Result<[f64; 4]> {
        match self {
            Orientation::Quat(q) => {
                let mut q = *q;
                super::pose::normalize(&mut q);
                Ok(q)
            }
            Orientation::Alternative(a, e) => a.quaternion(compiler.degree, &compiler.eulerseq).map_err(|m| e.err(m)),
        }
    }
}

/// The orientation of an element without classes (a body, frame or inertial).
pub(crate) fn own_orientation(e: &Elem) -> Result<Orientation<'_>> {
    if let Some(a) = alternative(e)? {
        return Ok(Orientation::Alternative(a, e));
    }
    Ok(Orientation::Quat(read_quat(e)?.unwrap_or([1.0, 0.0, 0.0, 0.0])))
}

/// The `quat` of one element (refused when zero).
fn read_quat(e: &Elem) -> Result<Option<[f64; 4]>> {
    match e.array::<4>("quat")? {
        Some(q) if q == [0.0; 4] => Err(e.err("quat is zero: a zero quaternion has no rotation")),
        q => Ok(q),
    }
}

/// The one alternative to `quat` written on one element; several orientations are refused.
fn alternative(e: &Elem) -> Result<Option<Alternative>> {
    let mut found = Vec::new();
    if let Some(a) = e.array::<4>("axisangle")? {
        found.push(Alternative::AxisAngle(a));
    }
    if let Some(a) = e.array::<6>("xyaxes")? {
        found.push(Alternative::XyAxes(a));
    }
    if let Some(a) = e.array::<3>("zaxis")? {
        found.push(Alternative::ZAxis(a));
    }
    if let Some(a) = e.array::<3>("euler")? {
        found.push(Alternative::Euler(a));
    }
    let n = found.len() + usize::from(e.attr("quat").is_some());
    if n > 1 {
        let names: Vec<&str> = ["quat", "axisangle", "xyaxes", "zaxis", "euler"].into_iter().filter(|a| e.attr(a).is_some()).collect();
        return Err(e.err(format!("has several orientations ({}): give one", names.join(", "))));
    }
    Ok(found.pop())
}
