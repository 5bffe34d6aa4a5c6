//! The immutable robot model: topology, joint models, placements and inertias.
//!
//! Bodies are numbered `0..n_bodies`; body 0 is the fixed root (the world, or the URDF root link of a
//! fixed-base robot) and `parent[i] < i` for every other body. Body `i ≥ 1` is moved by joint `i`,
//! which connects `parent[i]` to `i`. Links merged by fixed joints are not bodies but stay
//! addressable as [`Frame`]s.
//!
//! [`data`] holds the preallocated workspace of the algorithms, [`configuration`] the operations on
//! the configuration manifold (integrate, difference, …), [`mimic`] the coupling of mimic joints.
//!
//! **Two sets of coordinates.** The tree's coordinates, `q_tree` (`nq_tree`) and `v_tree`
//! (`nv_tree`), one per coordinate of every moving joint in body order, are what the recursions
//! run on: [`Joint::idx_q`], [`Joint::idx_v`], [`Model::v_body`], [`Model::parent_dof`] and
//! [`Model::subtree_size`] index them. The model's coordinates, q (`nq`) and v (`nv`), are what
//! every public function takes and returns (q, v, a, τ, M, Jacobian columns, limits, joint dynamics,
//! armature). They are the same unless the model has mimic joints ([`Model::coupling`]), whose
//! coordinates follow their primaries' and are not in q and v ([`mimic`]).

pub(crate) mod builder;
pub mod collision;
pub mod configuration;
pub mod data;
pub mod mimic;
pub mod visual;

pub use collision::{CollisionGeom, CollisionMesh, ContactCandidate, Shape};
pub use mimic::{Coupling, Mimic};
pub use visual::{VisualGeom, VisualShape};

use crate::error::{check_vec, Error, Result};
use crate::joints::JointModel;
use crate::spatial::{Force, Inertia, Transform, Vec3};

/// `parent_dof` of a coordinate whose joint hangs from the fixed root.
pub const NO_PARENT: usize = usize::MAX;

/// One moving joint (or the placeholder of the root body).
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// The joint's name (from the file; `root_joint` for a free-flyer added at load time).
    pub name: String,
    /// The type as the file writes it: URDF `revolute`, `continuous`, `prismatic`, `planar`,
    /// `floating`, `spherical`; MJCF `hinge`, `slide`, `ball`, `free` (`fixed` only for body 0's
    /// placeholder).
    pub kind: String,
    /// Motion model.
    pub model: JointModel,
    /// Placement of the joint frame in the parent body's frame (`parent_M_joint`, constant).
    pub placement: Transform,
    /// First index of this joint's coordinates in `q_tree` (= in q for a model without mimic
    /// joints; [`Model::q_index`] gives the index in q).
    pub idx_q: usize,
    /// First index of this joint's coordinates in `v_tree` (= in v for a model without mimic
    /// joints; [`Model::v_index`] gives the index in v).
    pub idx_v: usize,
    /// The structure of the rotation of `X_up = placement · X_J(q)`, for cheap transforms: the
    /// identity or a rotation about one coordinate axis when the placement's rotation is the
    /// identity or about one axis, the axis of an axis-aligned revolute joint or that of any
    /// prismatic joint; else general.
    pub up_rotation: crate::spatial::RotationKind,
}

impl Joint {
    /// Number of configuration coordinates.
    pub fn nq(&self) -> usize {
        self.model.nq()
    }
    /// Number of velocity coordinates.
    pub fn nv(&self) -> usize {
        self.model.nv()
    }
}

/// A named frame: one per URDF link, or per MJCF body and site, attached to the body that
/// carries it.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// The URDF link name, or the MJCF body or site name.
    pub name: String,
    /// The body the frame is rigidly attached to.
    pub body: usize,
    /// Placement of the frame in the body frame (`body_M_frame`).
    pub placement: Transform,
    /// The link's (MJCF body's) own inertia, in the frame (zero when it has none, and for sites).
    pub inertia: Inertia,
}

/// A kinematic tree with its inertial parameters and joint limits. Build it from URDF with
/// [`crate::io::urdf::model_from_urdf_str`] or [`crate::io::urdf::model_from_urdf_file`], from
/// MJCF with [`crate::io::mjcf::model_from_mjcf_str`] or [`crate::io::mjcf::model_from_mjcf_file`].
#[derive(Clone, Debug)]
pub struct Model {
    /// The robot's name.
    pub name: String,
    /// Number of configuration coordinates (length of q): the independent ones, the mimic joints'
    /// left out.
    pub nq: usize,
    /// Number of velocity coordinates (length of v, a, τ, the side of M): the independent ones.
    pub nv: usize,
    /// Number of coordinates of the tree (length of `q_tree`): every moving joint's, mimic joints
    /// included; `nq` without mimic joints.
    pub nq_tree: usize,
    /// Number of velocity coordinates of the tree (length of `v_tree`); `nv` without mimic joints.
    pub nv_tree: usize,
    /// Body names, `n_bodies` of them: the child link of each body's joint (body 0: the root link,
    /// or `universe` for a free-flyer added at load time; MJCF: `world`, and each body's name, an
    /// MJCF body with several joints being one body per joint, see [`crate::io::mjcf`]).
    pub body_names: Vec<String>,
    /// Parent body of each body (`parent[0] = 0`, `parent[i] < i`).
    pub parent: Vec<usize>,
    /// Joint of each body (`joints[0]` is a fixed placeholder).
    pub joints: Vec<Joint>,
    /// Spatial inertia of each body in its own frame, fixed-joint children merged in.
    pub inertias: Vec<Inertia>,
    /// Every URDF link as a frame; for MJCF, every body (the world included) and every site.
    pub frames: Vec<Frame>,
    /// Gravity in the world frame (m/s²).
    pub gravity: Vec3,
    /// Lower position limit per coordinate of q (−inf where unbounded).
    pub lower_position_limit: Vec<f64>,
    /// Upper position limit per coordinate of q (+inf where unbounded).
    pub upper_position_limit: Vec<f64>,
    /// Velocity limit per coordinate of v (+inf where none).
    pub velocity_limit: Vec<f64>,
    /// Effort limit per coordinate of v (+inf where none).
    pub effort_limit: Vec<f64>,
    /// Viscous damping per coordinate of v (N·m·s/rad or N·s/m), from URDF `<dynamics>`.
    pub damping: Vec<f64>,
    /// Coulomb friction per coordinate of v (N·m or N), from URDF `<dynamics>`.
    pub friction: Vec<f64>,
    /// Armature (rotor inertia reflected through the gearbox) per coordinate of v (kg·m² or kg),
    /// added to the diagonal of M by RNEA, CRBA and ABA alike; zero unless set (MJCF: the
    /// joint's `armature` plus each joint actuator's `armature × gear²`). A mimic joint's
    /// armature, damping and stiffness are folded into its primary's times `multiplier²`, its
    /// friction times `|multiplier|`, its position and velocity limits intersected with its
    /// primary's (through `q = (q_mimic − offset) / multiplier`); effort limits are the primary's.
    pub armature: Vec<f64>,
    /// Joint spring stiffness per coordinate of v (N·m/rad or N/m; zero unless set, from MJCF
    /// `stiffness`; one value repeated on a ball or free joint's coordinates): the simulator's joint
    /// dynamics apply `−k (q ⊖ q_ref)` ([`crate::simulation::simulate::StepOptions::joint_dynamics`];
    /// ball and free joints as MuJoCo does, see `simulation/joint_springs.rs`), with `q_ref` from
    /// [`Model::spring_reference`].
    pub stiffness: Vec<f64>,
    /// The spring reference per coordinate of q (nq; a configuration): where each joint's spring
    /// is relaxed (MJCF `springref` of a hinge or slide; a free joint's initial pose). The neutral
    /// configuration unless set.
    pub spring_reference: Vec<f64>,
    /// The configuration as the file writes the robot (nq): MJCF's `qpos0` (a hinge's or slide's
    /// `ref`, a free joint's body pose, identity ball joints); the neutral configuration for URDF
    /// and built models. The CLI starts simulations there unless given `--q0`.
    pub initial_configuration: Vec<f64>,
    /// The mimic couplings, `q_tree = G q + o` (see [`mimic`]); `None` for a model whose joints are
    /// all independent (G = I).
    pub coupling: Option<Box<Coupling>>,
    /// Joint (body) owning each coordinate of v_tree ([`Model::coordinate_body`] for v's).
    pub v_body: Vec<usize>,
    /// Featherstone's λ: the parent coordinate of each coordinate of v_tree (the previous coordinate
    /// of the same joint, else the last coordinate of the nearest moving ancestor), or
    /// [`NO_PARENT`]. `parent_dof[k] < k`: the sparsity pattern of M and of its LTDL factor.
    pub parent_dof: Vec<usize>,
    /// Number of coordinates in the subtree of each coordinate of v_tree (itself included); in depth-first
    /// order the subtree of k is the range `k..k + subtree_size[k]`.
    pub subtree_size: Vec<usize>,
    /// (body, index in q of the quaternion's w) of every free-flyer and ball joint, in body order.
    pub quaternions: Vec<(usize, usize)>,
    /// The actuated coordinates: indices into v, ascending, each once. The simulator's and the
    /// rollouts' controllers act on these only (their τ is set to zero on every other coordinate,
    /// see [`Model::mask_unactuated`]). By default every coordinate but a free joint's
    /// ([`Model::default_actuated`]); an MJCF file with `<actuator>`s: the coordinates of the
    /// joints its actuators drive (a mimic joint's: its primary's). Set with
    /// [`Model::set_actuated`].
    pub actuated: Vec<usize>,
    /// The collision geometry (URDF `<collision>` spheres, boxes, cylinders, capsules and
    /// meshes; MJCF colliding sphere, capsule, box, cylinder and mesh geoms), which the
    /// simulator's ground contact reads ([`collision`]).
    pub collision: Vec<CollisionGeom>,
    /// The convex hulls of the collision meshes, which [`Shape::Mesh`] geoms index.
    pub collision_meshes: Vec<CollisionMesh>,
    /// The collision geometry not kept, one line each (file:line, link or geom, what it is and
    /// why: planes, ellipsoids, height fields, meshes that cannot be read, …): ground contact
    /// does not see it, and the simulator warns about it.
    pub collision_skipped: Vec<String>,
    /// The visual geometry ([`visual`]): MJCF geoms of groups 0 to 2 (planes left out), in the
    /// order MuJoCo numbers geoms (body by body, depth first; document order within a body),
    /// each with its body frame's name, carrying body, placement in that frame, shape and rgba.
    /// Empty for URDF and built models.
    pub visual: Vec<VisualGeom>,
    /// The MJCF geoms of groups 0 to 2 not kept in [`Model::visual`] (height fields, SDFs, inline
    /// meshes, primitives fitted to a mesh, mesh geoms naming no mesh asset), one line each
    /// (file:line, geom, what and why); a geom whose `material` names no material asset is
    /// kept in its own rgba and listed here too.
    pub visual_skipped: Vec<String>,
    /// Warnings raised while building the model (mimic joints dropped, …).
    pub warnings: Vec<String>,
    /// Per body, for a joint revolute about a general axis `a` (not +x, +y or +z), the rotation
    /// of `X_up = placement · X_J(q)` as `A + cos q · B + sin q · C`: Rodrigues' formula
    /// multiplied out with the placement's rotation P (`A = P a aᵀ`, `B = P − A`, `C = P [a×]`),
    /// 18 multiply-adds in place of the axis rotation and a 3 × 3 product; zeros for the other
    /// joints. Derived from the joints by the model's builder.
    pub(crate) revolute_terms: Vec<[crate::spatial::Mat3; 3]>,
}

impl Model {
    /// Number of bodies, the fixed root included.
    pub fn n_bodies(&self) -> usize {
        self.body_names.len()
    }
    /// Names of the moving joints, in body order (bodies 1..n_bodies).
    pub fn joint_names(&self) -> Vec<&str> {
        self.joints[1..].iter().map(|j| j.name.as_str()).collect()
    }
    /// Body index of the moving joint named `name`.
    pub fn joint_id(&self, name: &str) -> Result<usize> {
        self.joints
            .iter()
            .skip(1)
            .position(|j| j.name == name)
            .map(|i| i + 1)
            .ok_or_else(|| Error::UnknownName { kind: "joint".into(), name: name.into() })
    }
    /// Index of the frame (URDF link) named `name`.
    pub fn frame_id(&self, name: &str) -> Result<usize> {
        self.frames
            .iter()
            .position(|f| f.name == name)
            .ok_or_else(|| Error::UnknownName { kind: "frame".into(), name: name.into() })
    }
    /// Index of the body named `name`.
    pub fn body_id(&self, name: &str) -> Result<usize> {
        self.body_names
            .iter()
            .position(|b| b == name)
            .ok_or_else(|| Error::UnknownName { kind: "body".into(), name: name.into() })
    }
    /// Total mass (kg).
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|i| i.mass).sum()
    }
    /// True when coordinate `anc` is a strict ancestor of coordinate `k` on the λ chain.
    pub fn is_ancestor_dof(&self, anc: usize, k: usize) -> bool {
        let mut j = self.parent_dof[k];
        while j != NO_PARENT {
            if j == anc {
                return true;
            }
            j = self.parent_dof[j];
        }
        false
    }
    /// Converts wrenches given per frame (each `[n; f]` in that frame) into per-body wrenches in
    /// body frames, written into `out` (`n_bodies` entries, added to what is there).
    pub fn frame_wrenches_to_bodies(&self, wrenches: &[(usize, Force)], out: &mut [Force]) -> Result<()> {
        if out.len() != self.n_bodies() {
            return Err(Error::Dimension { argument: "f_ext".into(), expected: self.n_bodies(), got: out.len() });
        }
        for (fid, w) in wrenches {
            let frame = self.frames.get(*fid).ok_or_else(|| Error::InvalidArgument {
                argument: "f_ext".into(),
                message: format!("frame index {fid} out of range (the model has {} frames)", self.frames.len()),
            })?;
            if !w.is_finite() {
                return Err(Error::NonFinite { argument: format!("f_ext['{}']", frame.name), index: 0 });
            }
            out[frame.body] += frame.placement.act_force(w);
        }
        Ok(())
    }
    /// Sets the armature (nv entries, finite and ≥ 0).
    pub fn set_armature(&mut self, armature: &[f64]) -> Result<()> {
        check_vec("armature", armature, self.nv)?;
        if let Some(k) = armature.iter().position(|&x| x < 0.0) {
            return Err(Error::InvalidArgument {
                argument: "armature".into(),
                message: format!("entry {k} is negative ({})", armature[k]),
            });
        }
        self.armature.copy_from_slice(armature);
        Ok(())
    }
    /// Every coordinate of v but those of free joints (a floating base), ascending: the default
    /// of [`Model::actuated`].
    pub fn default_actuated(&self) -> Vec<usize> {
        let mut out = Vec::with_capacity(self.nv);
        self.for_each_coordinate_joint(|_, j, _, iv| {
            if !matches!(j.model, JointModel::Floating) {
                out.extend(iv..iv + j.nv());
            }
        });
        out.sort_unstable();
        out
    }
    /// Sets [`Model::actuated`] to the velocity coordinates `coords` (indices into v, each in
    /// `0..nv`, no repeats; any order, stored ascending). An index out of range or repeated is an
    /// error naming it.
    pub fn set_actuated(&mut self, coords: &[usize]) -> Result<()> {
        let mut sorted = coords.to_vec();
        sorted.sort_unstable();
        if let Some(&k) = sorted.iter().find(|&&k| k >= self.nv) {
            return Err(Error::InvalidArgument {
                argument: "actuated".into(),
                message: format!("coordinate {k} is out of range (the model has nv = {})", self.nv),
            });
        }
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::InvalidArgument { argument: "actuated".into(), message: format!("coordinate {} is given twice", w[0]) });
        }
        self.actuated = sorted;
        Ok(())
    }
    /// True when velocity coordinate `k` is actuated ([`Model::actuated`]).
    pub fn is_actuated(&self, k: usize) -> bool {
        self.actuated.binary_search(&k).is_ok()
    }
    /// Sets to zero every entry of `tau` (nv) on a coordinate that is not actuated
    /// ([`Model::actuated`]): what the simulator does to a controller's output. No allocation.
    pub fn mask_unactuated(&self, tau: &mut [f64]) {
        let mut next = self.actuated.iter().peekable();
        for (k, x) in tau.iter_mut().enumerate() {
            if next.peek() == Some(&&k) {
                next.next();
            } else {
                *x = 0.0;
            }
        }
    }
    /// Changes gravity (world frame, m/s²).
    pub fn set_gravity(&mut self, g: Vec3) {
        self.gravity = g;
    }
}

/// How far from unit a quaternion in q (free-flyer or ball joint) may be: `|‖quat‖² − 1|` at most
/// this (rounding of stored or single-precision states passes, a forgotten normalisation does not).
pub const QUATERNION_TOLERANCE: f64 = 1e-6;

impl Model {
    /// Checks that `q` has nq finite entries and that every quaternion (free-flyer, ball joint) is
    /// unit to within [`QUATERNION_TOLERANCE`] (`|‖quat‖² − 1| ≤ 1e-6`); a quaternion further off
    /// (zero, or one a caller forgot to normalise) is an error naming the joint, never silently
    /// reinterpreted.
    pub fn check_q(&self, q: &[f64]) -> Result<()> {
        self.check_configuration("q", q)
    }
    /// [`Model::check_q`] for an argument called `name` (`q0`, `q_target`, …).
    pub fn check_configuration(&self, name: &str, q: &[f64]) -> Result<()> {
        check_vec(name, q, self.nq)?;
        self.check_quaternions(name, q, true)
    }
    /// The quaternions (free-flyer, ball joints) of a q of length nq: none may be zero, and with
    /// `unit` each must be unit within [`QUATERNION_TOLERANCE`]; the error names the joint and the
    /// slice.
    pub(crate) fn check_quaternions(&self, name: &str, q: &[f64], unit: bool) -> Result<()> {
        for &(b, iw) in &self.quaternions {
            let s = &q[iw..iw + 4];
            let n2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2] + s[3] * s[3];
            let what = if n2 < 1e-24 {
                "is zero: it has no rotation".to_string()
            } else if unit && (n2 - 1.0).abs() > QUATERNION_TOLERANCE {
                format!(
                    "has norm {:.9}, not 1 (|norm² − 1| must be at most {QUATERNION_TOLERANCE:e}); normalise the \
                     configuration first (normalize(q))",
                    n2.sqrt()
                )
            } else {
                continue;
            };
            let joint = &self.joints[b].name;
            return Err(Error::InvalidArgument {
                argument: name.into(),
                message: format!("the quaternion of joint '{joint}' ({name}[{iw}..{}]) {what}", iw + 4),
            });
        }
        Ok(())
    }
    /// Checks that a velocity-like argument has nv finite entries.
    pub fn check_v(&self, name: &str, v: &[f64]) -> Result<()> {
        check_vec(name, v, self.nv)
    }
    /// The arguments of a dynamics algorithm: q (nq, [`Model::check_q`]), v (nv), a vector `x` of
    /// nv entries called `name` (`a` or `tau`), and the optional external wrenches
    /// ([`Model::check_f_ext`]).
    pub fn check_dynamics_args(&self, q: &[f64], v: &[f64], name: &str, x: &[f64], f_ext: Option<&[Force]>) -> Result<()> {
        self.check_q(q)?;
        self.check_v("v", v)?;
        self.check_v(name, x)?;
        if let Some(f) = f_ext {
            self.check_f_ext(f)?;
        }
        Ok(())
    }
    /// Checks per-body external wrenches: `n_bodies` finite entries.
    pub fn check_f_ext(&self, f_ext: &[Force]) -> Result<()> {
        if f_ext.len() != self.n_bodies() {
            return Err(Error::Dimension { argument: "f_ext".into(), expected: self.n_bodies(), got: f_ext.len() });
        }
        if let Some(index) = f_ext.iter().position(|f| !f.is_finite()) {
            return Err(Error::NonFinite { argument: "f_ext".into(), index });
        }
        Ok(())
    }
    /// The frame with index `frame`, or an error naming the bad index.
    pub fn frame(&self, frame: usize) -> Result<&Frame> {
        self.frames.get(frame).ok_or_else(|| Error::InvalidArgument {
            argument: "frame".into(),
            message: format!("index {frame} out of range (the model has {} frames)", self.frames.len()),
        })
    }
}
