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
//! - mesh: the vertices of its convex hull (at most [`MESH_CANDIDATE_DIRECTIONS`] of them, see
//!   [`CollisionMesh`]), radius 0.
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

/// How many directions choose a collision mesh's contact candidates (at most this many hull
/// vertices stand for it). A CAD mesh's hull has hundreds to thousands of vertices
/// (example-robot-data: median 205, up to 6,807 per geom, 7,858 on solo12), and every candidate
/// is a column of the trajectory's contact arrays and a possible row of the contact solve. Against
/// a plane, what a convex shape needs is its support point, the vertex lowest along the plane's
/// normal; so a hull with more vertices is represented by its support vertices in this many
/// directions spread evenly over the sphere ([`CollisionMesh::new`]), with the resulting error
/// in [`CollisionMesh::candidate_error`] (as MuJoCo's `maxhullvert` caps the hull it collides
/// with).
pub const MESH_CANDIDATE_DIRECTIONS: usize = 64;

/// The directions over which [`CollisionMesh::candidate_error`] is measured.
pub const CANDIDATE_ERROR_DIRECTIONS: usize = 1024;

/// `n` unit vectors spread evenly over the sphere (a Fibonacci lattice), the i-th of them.
fn fibonacci_direction(i: usize, n: usize) -> Vec3 {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let a = golden * i as f64;
    Vec3::new(r * a.cos(), r * a.sin(), z)
}

/// The index of the vertex farthest along `d` (the first of equals).
fn support(vertices: &[Vec3], d: &Vec3) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (i, v) in vertices.iter().enumerate() {
        let x = v.dot(d);
        if x > best.1 {
            best = (i, x);
        }
    }
    best.0
}

/// The convex hull of a collision mesh, as its vertices, and the ones that are its contact
/// candidates.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionMesh {
    /// The mesh file it was read from (as found on disk), or the MJCF element of an inline mesh.
    pub source: String,
    /// The vertices of the mesh's convex hull (m), in the frame of the geoms using it, scale
    /// applied; (n,) points, n ≥ 4, in the order of their first appearance in the file.
    pub vertices: Vec<Vec3>,
    /// The contact candidates: all of `vertices` when there are at most
    /// [`MESH_CANDIDATE_DIRECTIONS`], else the support vertices (farthest along) of that many
    /// directions spread over the sphere, each once, in the order of `vertices`.
    pub candidates: Vec<Vec3>,
    /// How much farther the hull reaches than its candidates' hull, the largest over
    /// [`CANDIDATE_ERROR_DIRECTIONS`] directions spread over the sphere (m; 0 when every vertex is
    /// a candidate): on a plane, the candidates' lowest point is about this much too high at
    /// worst (between those directions it may be slightly more).
    pub candidate_error: f64,
}

impl CollisionMesh {
    /// The hull of `source` from its `vertices` (n ≥ 1), with its candidates and their error.
    pub fn new(source: String, vertices: Vec<Vec3>) -> CollisionMesh {
        let n = vertices.len();
        if n <= MESH_CANDIDATE_DIRECTIONS {
            return CollisionMesh { source, candidates: vertices.clone(), vertices, candidate_error: 0.0 };
        }
        let mut taken: Vec<usize> = (0..MESH_CANDIDATE_DIRECTIONS).map(|k| support(&vertices, &fibonacci_direction(k, MESH_CANDIDATE_DIRECTIONS))).collect();
        taken.sort_unstable();
        taken.dedup();
        let candidates: Vec<Vec3> = taken.iter().map(|&i| vertices[i]).collect();
        let mut error: f64 = 0.0;
        for k in 0..CANDIDATE_ERROR_DIRECTIONS {
            let d = fibonacci_direction(k, CANDIDATE_ERROR_DIRECTIONS);
            let full = vertices[support(&vertices, &d)].dot(&d);
            let reduced = candidates[support(&candidates, &d)].dot(&d);
            error = error.max(full - reduced);
        }
        CollisionMesh { source, vertices, candidates, candidate_error: error }
    }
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
                    for p in &self.collision_meshes[hull].candidates {
                        push(*p, 0.0);
                    }
                }
            }
        }
        out
    }
}
