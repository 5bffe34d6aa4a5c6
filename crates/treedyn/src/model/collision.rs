//! Collision geometry, as the URDF (`<collision>`) and MJCF (colliding `<geom>`s) readers keep it,
//! and the contact candidates the simulator tests against the ground plane.
//!
//! A [`CollisionGeom`] is a shape on a body at a placement in the body frame (its z axis is the
//! axis of a capsule or cylinder, as in MJCF and URDF): a primitive, or a mesh standing for its
//! convex hull, whose vertices are kept in [`Model::collision_meshes`]. Its contact candidates
//! ([`ContactCandidate`]) are points of the body with a radius: the surface point nearest the
//! ground is the candidate's point minus `radius` along the world's z axis:
//! - sphere: its centre, radius r;
//! - capsule: the centres of its two end caps, radius r;
//! - box: its 8 corners, radius 0;
//! - cylinder: [`CYLINDER_RIM_POINTS`] points on each of its two rims, radius 0;
//! - mesh: the vertices of its convex hull, radius 0.
//!
//! Planes, ellipsoids, height fields, MJCF primitives fitted to a mesh, and meshes that cannot be
//! read (not found, an unknown format, a malformed or flat file) are not kept: the readers list
//! each one skipped in [`Model::collision_skipped`], and the simulator warns about them.

use crate::model::Model;
use crate::spatial::{Transform, Vec3};

/// How many points stand for each rim of a cylinder.
pub const CYLINDER_RIM_POINTS: usize = 8;

/// A collision shape (metres), centred at its geom's placement (a mesh: in its geom's frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A sphere of this radius.
    Sphere {
        /// Radius.
        radius: f64,
    },
    /// A capsule along z: a cylinder of half length `half_length` with hemispherical caps.
    Capsule {
        /// Radius.
        radius: f64,
        /// Half the length of the cylindrical part.
        half_length: f64,
    },
    /// A box of half sizes (x, y, z).
    Box {
        /// Half sizes.
        half: [f64; 3],
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half length.
        half_length: f64,
    },
    /// A mesh, standing for its convex hull: `hull` indexes [`Model::collision_meshes`], which
    /// holds the hull's vertices in the geom's frame (geoms using the same file at the same
    /// scale share one entry).
    Mesh {
        /// Index into [`Model::collision_meshes`].
        hull: usize,
    },
}

/// The convex hull of a collision mesh, as its vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionMesh {
    /// The mesh file it was read from (as found on disk), or the MJCF element of an inline mesh.
    pub source: String,
    /// The vertices of the mesh's convex hull (m), in the frame of the geoms using it, scale
    /// applied; (n,) points, n ≥ 4, in the order of their first appearance in the file.
    pub vertices: Vec<Vec3>,
}

/// One collision shape of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionGeom {
    /// The URDF link or MJCF geom (or body) it came from, for messages.
    pub name: String,
    /// The body carrying it (a fixed-joint child's geometry is on the body it is merged into).
    pub body: usize,
    /// Placement of the shape in the body frame.
    pub placement: Transform,
    /// The shape.
    pub shape: Shape,
}

/// A contact candidate: a point of a body (in the body frame) and a radius; its lowest surface
/// point is `world(point) − radius·ẑ`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactCandidate {
    /// Index of the geom in [`Model::collision`].
    pub geom: usize,
    /// The body.
    pub body: usize,
    /// The point in the body frame.
    pub point: Vec3,
    /// The radius around it (0 for corners and rims).
    pub radius: f64,
}

impl Model {
    /// The contact candidates of every collision geom not on the fixed root (see the
    /// [module documentation](self)), geom after geom.
    pub fn contact_candidates(&self) -> Vec<ContactCandidate> {
        let mut out = Vec::new();
        for (gi, g) in self.collision.iter().enumerate() {
            if g.body == 0 {
                continue;
            }
            let mut push = |p: Vec3, radius: f64| {
                out.push(ContactCandidate { geom: gi, body: g.body, point: g.placement.act_point(&p), radius });
            };
            match g.shape {
                Shape::Sphere { radius } => push(Vec3::ZERO, radius),
                Shape::Capsule { radius, half_length } => {
                    push(Vec3::new(0.0, 0.0, half_length), radius);
                    push(Vec3::new(0.0, 0.0, -half_length), radius);
                }
                Shape::Box { half } => {
                    for k in 0..8 {
                        let s = |bit: usize| if k & (1 << bit) == 0 { -1.0 } else { 1.0 };
                        push(Vec3::new(s(0) * half[0], s(1) * half[1], s(2) * half[2]), 0.0);
                    }
                }
                Shape::Cylinder { radius, half_length } => {
                    for z in [-half_length, half_length] {
                        for k in 0..CYLINDER_RIM_POINTS {
                            let a = 2.0 * std::f64::consts::PI * k as f64 / CYLINDER_RIM_POINTS as f64;
                            push(Vec3::new(radius * a.cos(), radius * a.sin(), z), 0.0);
                        }
                    }
                }
                Shape::Mesh { hull } => {
                    for p in &self.collision_meshes[hull].vertices {
                        push(*p, 0.0);
                    }
                }
            }
        }
        out
    }
}
