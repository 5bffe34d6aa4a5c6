//! Visual geometry: the shapes a viewer draws on each body, as the MJCF reader keeps them
//! ([`Model::visual`]). It changes nothing in the dynamics.
//!
//! The MJCF reader keeps every `<geom>` that MuJoCo's viewer draws by default: geoms of groups
//! 0, 1 and 2 (visual-only geoms, `contype="0" conaffinity="0"`, included), in `<frame>`s,
//! `<replicate>`s and `<include>`d files, of type sphere, capsule, cylinder, box, ellipsoid or a
//! mesh read from a file. Planes are left to the viewer's ground; height fields, SDFs, meshes
//! written inline (`vertex`) and primitives fitted to a mesh (`type="box" mesh="…"`) are not
//! kept, each listed in [`Model::visual_skipped`]. URDF models leave [`Model::visual`] empty
//! (their `<visual>` elements are read by the Python replay from the URDF text).
//!
//! [`Model::visual`]: crate::model::Model::visual
//! [`Model::visual_skipped`]: crate::model::Model::visual_skipped

use std::path::PathBuf;

use crate::spatial::Transform;

/// A visual shape, with its sizes as MuJoCo's `geom_size` (metres: radii and half sizes), centred
/// at its geom's placement; a capsule's or cylinder's axis is the placement's z axis.
#[derive(Clone, Debug, PartialEq)]
pub enum VisualShape {
    /// A sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A capsule along z: a cylinder of half length `half_length` with hemispherical caps.
    Capsule {
        /// Radius.
        radius: f64,
        /// Half the length of the cylindrical part (the caps' centres are ±`half_length` on z).
        half_length: f64,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half length.
        half_length: f64,
    },
    /// A box of half sizes (x, y, z).
    Box {
        /// Half sizes.
        half: [f64; 3],
    },
    /// An ellipsoid of semi-axes (x, y, z).
    Ellipsoid {
        /// Semi-axes.
        radii: [f64; 3],
    },
    /// A mesh read from `file`. A vertex `v` of the file is drawn, in the geom's frame, at
    /// `diag(scale) · R(refquat)ᵀ (v − refpos)` (MuJoCo's mesh asset attributes; the file's own
    /// vertices, not re-centred on their centre of mass as MuJoCo's `geom_xpos` is).
    Mesh {
        /// The mesh file as found: the compiler's `meshdir` (else `assetdir`, relative to the model
        /// file's folder, or to the working directory for a model read from a string) joined
        /// with the path written in the asset, made absolute without reading the file system
        /// (`std::path::absolute`); an absolute path as written.
        file: PathBuf,
        /// The asset's `scale` (three factors; default 1 1 1).
        scale: [f64; 3],
        /// The asset's `refpos` (default 0 0 0).
        refpos: [f64; 3],
        /// The asset's `refquat` (w, x, y, z, normalised; default 1 0 0 0).
        refquat: [f64; 4],
    },
}

/// One drawn geom: a shape on an MJCF body, with its colour.
#[derive(Clone, Debug, PartialEq)]
pub struct VisualGeom {
    /// The geom's name (with `<replicate>`'s suffix), or `geom{i}` with MuJoCo's geom id when
    /// the file gives none.
    pub name: String,
    /// The frame of the MJCF body it is on (its name as the model's frames name bodies: `world`
    /// for the world body, `body{i}` with MuJoCo's id for an unnamed body).
    pub frame: String,
    /// The treedyn body carrying that frame (`frames[k].body` of the frame named `frame`).
    pub body: usize,
    /// The geom's frame in the MJCF body's frame (`<frame>` poses and `fromto` folded in).
    pub placement: Transform,
    /// The shape.
    pub shape: VisualShape,
    /// RGBA as MuJoCo's viewer draws it: the geom's `rgba` (its own or its class's), unless that is
    /// the default 0.5 0.5 0.5 1 and the geom has a `material`, whose `rgba` is used then (default
    /// 1 1 1 1); not clamped.
    pub rgba: [f64; 4],
}
