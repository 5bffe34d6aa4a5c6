//! `<asset><mesh>`: the meshes that mesh geoms name, read only when a geom's inertia or its
//! collision geometry (the convex hull's vertices) needs them (through [`crate::io::mesh`]: STL,
//! OBJ, MSH, vertices rounded to float32, MuJoCo's mass properties), each once. A mesh's file is found in the compiler's `meshdir` (else `assetdir`),
//! itself relative to the model file's folder; its `name` defaults to the file name without
//! folder and extension, as in MuJoCo. `<material>` assets give the visual geoms their colour.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::defaults::{Classes, Compiler, Resolved};
use super::xml::{Attributes, Elem};
use crate::error::Result;
use crate::io::mesh::{convex_hull_vertices, mass_properties, read_mesh_file, InertiaMode, Mesh, MeshInertia};
use crate::model::{CollisionMesh, VisualShape};
use crate::spatial::Vec3;

const MESH_ATTRS: &[&str] = &[
    "name", "class", "content_type", "file", "vertex", "normal", "texcoord", "face", "refpos", "refquat", "scale",
    "smoothnormal", "maxhullvert", "inertia", "builtin", "params", "material",
];

/// The mesh assets of a model.
pub(crate) struct Meshes<'c, 'a> {
    classes: &'c Classes<'a>,
    meshdir: PathBuf,
    assets: HashMap<String, &'a Elem>,
    /// Each mesh read: its element, the mesh (refpos, refquat and scale applied), its inertia
    /// mode, its mass properties once computed, and its hull's index in `hulls` once built.
    cache: HashMap<String, Loaded<'a>>,
    /// The convex hulls of the collision meshes, in MuJoCo's re-centred mesh frame.
    hulls: Vec<CollisionMesh>,
    /// The mesh files read, as found (`meshdir` joined with the written path), in the order read.
    files: &'c RefCell<Vec<PathBuf>>,
}

impl<'c, 'a> Meshes<'c, 'a> {
    /// The `<mesh>` elements of every `<asset>`; `dir` is the model file's folder; the path of each
    /// mesh file read later is pushed onto `files`.
    pub fn read(root: &'a Elem, classes: &'c Classes<'a>, compiler: &Compiler, dir: &Path, files: &'c RefCell<Vec<PathBuf>>) -> Result<Self> {
        let meshdir = match &compiler.meshdir {
            Some(d) if Path::new(d).is_absolute() => PathBuf::from(d),
            Some(d) => dir.join(d),
            None => dir.to_path_buf(),
        };
        let mut assets = HashMap::new();
        for a in root.children_named("asset") {
            for e in a.children_named("mesh") {
                e.check_attrs(MESH_ATTRS)?;
                let name = match (e.attr("name"), e.attr("file")) {
                    (Some(n), _) => n.to_string(),
                    (None, Some(f)) => {
                        let base = f.rsplit(['/', '\\']).next().unwrap_or(f);
                        base.rsplit_once('.').map_or(base, |(stem, _)| stem).to_string()
                    }
                    (None, None) => return Err(e.err("a mesh needs a 'name' or a 'file'")),
                };
                if let Some(prev) = assets.insert(name.clone(), e) {
                    return Err(e.err(format!("mesh name '{name}' is used twice (first on line {})", prev.line)));
                }
            }
        }
        Ok(Meshes { classes, meshdir, assets, cache: HashMap::new(), hulls: Vec::new(), files })
    }

    /// The mass properties per unit density of mesh `name`, which geom `g` names.
    pub fn get(&mut self, g: &Elem, name: &str) -> Result<MeshInertia> {
        let l = self.load(g, name)?;
        if let Some(mi) = l.inertia {
            return Ok(mi);
        }
        let mi = mass_properties(&l.mesh, l.mode).map_err(|err| l.e.err(err.to_string()))?;
        l.inertia = Some(mi);
        Ok(mi)
    }

    /// The collision hull of mesh `name`, which geom `g` names: its index in the hulls (see
    /// [`Meshes::take_hulls`]) and the mesh's mass properties, whose frame
    /// ([`MeshInertia::frame`]) MuJoCo moves the geom to; the hull's vertices are in that frame.
    pub fn hull(&mut self, g: &Elem, name: &str) -> Result<(usize, MeshInertia)> {
        let mi = self.get(g, name)?;
        let k = self.hulls.len();
        let l = self.load(g, name)?;
        if let Some(k) = l.hull {
            return Ok((k, mi));
        }
        let corners = convex_hull_vertices(&l.mesh.vertices, &l.mesh.source).map_err(|err| l.e.err(err.to_string()))?;
        let centre = mi.frame();
        let vertices = corners.iter().map(|v| centre.rot.tr_mul_vec(&(*v - centre.trans))).collect();
        l.hull = Some(k);
        let source = l.mesh.source.clone();
        self.hulls.push(CollisionMesh::new(source, vertices));
        Ok((k, mi))
    }

    /// The collision hulls built, which [`Meshes::hull`] indexes.
    pub fn take_hulls(&mut self) -> Vec<CollisionMesh> {
        std::mem::take(&mut self.hulls)
    }

    /// What a viewer needs of mesh `name` to draw it (the file is not read): the file as found,
    /// `scale`, `refpos` and `refquat` (normalised). `Ok(Err(why))` for a mesh that cannot be
    /// drawn from a file (not a mesh asset, written inline, builtin).
    pub fn visual(&self, name: &str) -> Result<std::result::Result<VisualShape, String>> {
        let Some(&e) = self.assets.get(name) else { return Ok(Err(format!("mesh '{name}' is not a mesh asset"))) };
        let Some(f) = e.attr("file") else {
            return Ok(Err(format!("mesh '{name}' has no file (inline or builtin meshes are not drawn)")));
        };
        let class = self.classes.class_of(e, "class", 0)?;
        let r = Resolved { e, kind: "mesh", class, classes: self.classes };
        let p = Path::new(f);
        let file = if p.is_absolute() { p.to_path_buf() } else { self.meshdir.join(p) };
        // absolute (against the working directory for a model read from a string), as it is not read now
        let file = std::path::absolute(&file).unwrap_or(file);
        let scale = r.array::<3>("scale")?.unwrap_or([1.0; 3]);
        let refpos = e.array::<3>("refpos")?.unwrap_or([0.0; 3]);
        let mut refquat = e.array::<4>("refquat")?.unwrap_or([1.0, 0.0, 0.0, 0.0]);
        if super::pose::normalize(&mut refquat) == 0.0 {
            return Err(e.err(format!("refquat {refquat:?} is (nearly) zero")));
        }
        Ok(Ok(VisualShape::Mesh { file, scale, refpos, refquat }))
    }

    /// Mesh `name` read (once), with refpos, refquat and scale applied.
    fn load(&mut self, g: &Elem, name: &str) -> Result<&mut Loaded<'a>> {
        if self.cache.contains_key(name) {
            return Ok(self.cache.get_mut(name).expect("cached"));
        }
        let e = *self.assets.get(name).ok_or_else(|| g.err(format!("mesh '{name}' is not a mesh asset")))?;
        let class = self.classes.class_of(e, "class", 0)?;
        let r = Resolved { e, kind: "mesh", class, classes: self.classes };
        if e.attr("builtin").is_some() {
            return Err(e.err("builtin meshes are not supported in an inertia"));
        }
        let mut mesh = match (e.attr("file"), e.attr("vertex")) {
            (Some(f), _) => {
                let p = Path::new(f);
                let path = if p.is_absolute() { p.to_path_buf() } else { self.meshdir.join(p) };
                self.files.borrow_mut().push(path.clone());
                read_mesh_file(&path).map_err(|err| e.err(format!("mesh file '{}': {err}", path.display())))?
            }
            (None, Some(_)) => inline_mesh(e)?,
            (None, None) => return Err(e.err("a mesh needs a 'file' or 'vertex'")),
        };
        let refpos = e.array::<3>("refpos")?.unwrap_or([0.0; 3]);
        let refquat = e.array::<4>("refquat")?.unwrap_or([1.0, 0.0, 0.0, 0.0]);
        let scale = r.array::<3>("scale")?.unwrap_or([1.0; 3]);
        let mode = match r.keyword("inertia", &["legacy", "exact", "convex", "shell"])?.unwrap_or("legacy") {
            "exact" => InertiaMode::Exact,
            "convex" => InertiaMode::Convex,
            "shell" => InertiaMode::Shell,
            _ => InertiaMode::Legacy,
        };
        mesh.transform(refpos, refquat, scale).map_err(|err| e.err(err.to_string()))?;
        Ok(self.cache.entry(name.to_string()).or_insert(Loaded { e, mesh, mode, inertia: None, hull: None }))
    }
}

/// A mesh asset read.
struct Loaded<'a> {
    e: &'a Elem,
    mesh: Mesh,
    mode: InertiaMode,
    inertia: Option<MeshInertia>,
    hull: Option<usize>,
}

/// A mesh written in the file: `vertex` (float32, as MuJoCo stores them) and `face`.
fn inline_mesh(e: &Elem) -> Result<Mesh> {
    let v = e.nums("vertex", 0, usize::MAX)?.unwrap_or_default();
    if v.len() % 3 != 0 {
        return Err(e.err(format!("vertex has {} numbers, not a multiple of 3", v.len())));
    }
    let vertices = v.chunks(3).map(|c| Vec3::new(c[0] as f32 as f64, c[1] as f32 as f64, c[2] as f32 as f64)).collect::<Vec<_>>();
    let f = e.nums("face", 0, usize::MAX)?.unwrap_or_default();
    if f.len() % 3 != 0 || f.iter().any(|&x| x < 0.0 || x.fract() != 0.0 || x as usize >= vertices.len()) {
        return Err(e.err("face must be triples of vertex indices"));
    }
    let faces = f.chunks(3).map(|c| [c[0] as usize, c[1] as usize, c[2] as usize]).collect();
    Ok(Mesh { source: e.describe(), vertices, faces })
}

/// The `rgba` of every `<material>` asset (its own, else its class's, else 1 1 1 1), by name.
pub(crate) fn material_colours(root: &Elem, classes: &Classes) -> Result<HashMap<String, [f64; 4]>> {
    let mut out = HashMap::new();
    for a in root.children_named("asset") {
        for e in a.children_named("material") {
            let Some(name) = e.attr("name") else { continue };
            let class = classes.class_of(e, "class", 0)?;
            let r = Resolved { e, kind: "material", class, classes };
            out.insert(name.to_string(), r.array::<4>("rgba")?.unwrap_or([1.0; 4]));
        }
    }
    Ok(out)
}
