//! Building a [`Model`] body by body, for the importers (URDF, MJCF): the placeholder of the fixed
//! root, bodies appended parent first with their joint, coordinates, limits and joint dynamics,
//! and the topology derived at the end (λ, subtree sizes). The importers add inertias and frames
//! themselves.

use crate::joints::JointModel;
use crate::model::{Joint, Model, NO_PARENT};
use crate::spatial::{Inertia, Mat3, RotationKind, Transform, Vec3};

/// A moving joint as an importer read it.
#[derive(Clone, Debug)]
pub(crate) struct JointSpec {
    /// The joint's name.
    pub name: String,
    /// The type as the file writes it (`revolute`, `hinge`, …), kept in [`Joint::kind`].
    pub kind: String,
    /// Motion model.
    pub model: JointModel,
    /// Placement of the joint frame in the parent body frame.
    pub placement: Transform,
    /// Position limits of a one-coordinate joint (±inf where unbounded; ignored by the others,
    /// whose coordinates are unbounded).
    pub lower: f64,
    /// See `lower`.
    pub upper: f64,
    /// Effort limit of each velocity coordinate (+inf where none).
    pub effort: f64,
    /// Velocity limit of each velocity coordinate (+inf where none).
    pub velocity: f64,
    /// Viscous damping of each velocity coordinate.
    pub damping: f64,
    /// Coulomb friction of each velocity coordinate.
    pub friction: f64,
    /// Armature of each velocity coordinate.
    pub armature: f64,
}

impl JointSpec {
    /// A joint without limits, joint dynamics or armature.
    pub fn free(name: &str, kind: &str, model: JointModel, placement: Transform) -> JointSpec {
        JointSpec {
            name: name.into(),
            kind: kind.into(),
            model,
            placement,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            effort: f64::INFINITY,
            velocity: f64::INFINITY,
            damping: 0.0,
            friction: 0.0,
            armature: 0.0,
        }
    }
}

impl Model {
    /// A model with only its fixed root, body 0, named `root` (its placeholder joint too).
    pub(crate) fn with_root(name: &str, root: &str, gravity: Vec3, warnings: Vec<String>) -> Model {
        Model {
            name: name.into(),
            nq: 0,
            nv: 0,
            nq_tree: 0,
            nv_tree: 0,
            body_names: vec![root.into()],
            parent: vec![0],
            joints: vec![Joint {
                name: root.into(),
                kind: "fixed".into(),
                model: JointModel::Fixed,
                placement: Transform::IDENTITY,
                idx_q: 0,
                idx_v: 0,
                up_rotation: RotationKind::Identity,
            }],
            inertias: vec![Inertia::ZERO],
            frames: Vec::new(),
            gravity,
            lower_position_limit: Vec::new(),
            upper_position_limit: Vec::new(),
            velocity_limit: Vec::new(),
            effort_limit: Vec::new(),
            damping: Vec::new(),
            friction: Vec::new(),
            armature: Vec::new(),
            stiffness: Vec::new(),
            spring_reference: Vec::new(),
            initial_configuration: Vec::new(),
            coupling: None,
            v_body: Vec::new(),
            quaternions: Vec::new(),
            parent_dof: Vec::new(),
            subtree_size: Vec::new(),
            actuated: Vec::new(),
            collision: Vec::new(),
            collision_meshes: Vec::new(),
            collision_skipped: Vec::new(),
            visual: Vec::new(),
            visual_skipped: Vec::new(),
            warnings,
            revolute_terms: vec![[Mat3::ZERO; 3]],
        }
    }

    /// Appends body `name`, moved by joint `j` from body `parent` (which must already exist:
    /// bodies are numbered parent first, in depth-first order, so that every subtree is a
    /// contiguous range of bodies and of coordinates). Its inertia starts at zero. Returns the
    /// body's index.
    pub(crate) fn add_body(&mut self, parent: usize, name: &str, j: &JointSpec) -> usize {
        let model = j.model;
        let b = self.body_names.len();
        self.body_names.push(name.into());
        self.parent.push(parent);
        self.inertias.push(Inertia::ZERO);
        self.joints.push(Joint {
            name: j.name.clone(),
            kind: j.kind.clone(),
            model,
            placement: j.placement,
            idx_q: self.nq_tree,
            idx_v: self.nv_tree,
            up_rotation: up_rotation(&model, &j.placement),
        });
        self.revolute_terms.push(revolute_terms(&model, &j.placement));
        let (nq, nv) = (model.nq(), model.nv());
        // the free-flyer's and ball joints' quaternions, for check_q and normalize
        if let Some(iw) = model.quaternion_index() {
            self.quaternions.push((b, self.nq_tree + iw));
        }
        let one_dof = nq == 1;
        let mut relaxed = [0.0; 7];
        model.neutral(&mut relaxed[..nq]);
        self.spring_reference.extend_from_slice(&relaxed[..nq]);
        self.initial_configuration.extend_from_slice(&relaxed[..nq]);
        for _ in 0..nq {
            self.lower_position_limit.push(if one_dof { j.lower } else { f64::NEG_INFINITY });
            self.upper_position_limit.push(if one_dof { j.upper } else { f64::INFINITY });
        }
        // λ: the coordinate before this joint's first is the parent body's last (bodies are numbered
        // parent first, so that is the parent joint's idx_v + nv − 1)
        let pj = &self.joints[parent];
        let mut prev = if parent == 0 { NO_PARENT } else { pj.idx_v + pj.nv() - 1 };
        for k in 0..nv {
            self.parent_dof.push(prev);
            prev = self.nv_tree + k;
        }
        for _ in 0..nv {
            self.velocity_limit.push(j.velocity);
            self.effort_limit.push(j.effort);
            self.damping.push(j.damping);
            self.friction.push(j.friction);
            self.armature.push(j.armature);
            self.stiffness.push(0.0);
            self.v_body.push(b);
        }
        self.nq += nq;
        self.nv += nv;
        self.nq_tree += nq;
        self.nv_tree += nv;
        debug_assert!(self.coupling.is_none(), "bodies are added before the mimic joints are coupled");
        b
    }

    /// Derives what follows from the bodies added: the subtree size of every coordinate, and the
    /// default [`Model::actuated`] (recomputed when mimic joints are coupled; an importer that
    /// knows better sets it afterwards).
    pub(crate) fn finish_topology(&mut self) {
        self.actuated = self.default_actuated();
        self.subtree_size = vec![1; self.nv_tree];
        for k in (0..self.nv_tree).rev() {
            let p = self.parent_dof[k];
            if p != NO_PARENT {
                self.subtree_size[p] += self.subtree_size[k];
            }
        }
    }
}

/// [`Model::revolute_terms`] of a joint with this placement.
fn revolute_terms(model: &JointModel, placement: &Transform) -> [Mat3; 3] {
    match *model {
        JointModel::Revolute(a) => {
            let p = &placement.rot;
            let t_a = p.mul_vec(&a).outer(&a);
            [t_a, *p - t_a, p.mul_mat(&a.skew())]
        }
        _ => [Mat3::ZERO; 3],
    }
}

/// The structure of `X_up`'s rotation for a joint with this placement: the joint's rotation
/// (none for a prismatic joint) after the placement's (none, or about one coordinate axis, exactly
/// as [`Mat3::coordinate_axis`] reads it). A rotation about one axis when both turn about the
/// same axis or only one of them turns.
fn up_rotation(model: &JointModel, placement: &Transform) -> RotationKind {
    const ABOUT: [RotationKind; 3] = [RotationKind::AboutX, RotationKind::AboutY, RotationKind::AboutZ];
    let joint_axis = match model {
        JointModel::RevoluteX => Some(0),
        JointModel::RevoluteY => Some(1),
        JointModel::RevoluteZ => Some(2),
        JointModel::PrismaticX | JointModel::PrismaticY | JointModel::PrismaticZ | JointModel::Prismatic(_) => None,
        _ => return RotationKind::General,
    };
    let placement_axis = match placement.rot.coordinate_axis() {
        Some(a) => Some(a),
        None if placement.rot == Mat3::IDENTITY => None,
        None => return RotationKind::General,
    };
    match (placement_axis, joint_axis) {
        (None, None) => RotationKind::Identity,
        (Some(a), None) | (None, Some(a)) => ABOUT[a],
        (Some(a), Some(b)) if a == b => ABOUT[a],
        _ => RotationKind::General,
    }
}
