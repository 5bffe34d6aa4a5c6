//! Joint models (Featherstone's `jcalc`): joint transform `X_J(q)`, motion subspace `S`, and the
//! configuration-space operations of each joint.
//!
//! Every joint here has a constant motion subspace `S` in the child frame and zero bias `c_J = Ṡ q̇`,
//! so the joint velocity is `v_J = S q̇` and the acceleration term is `S q̈`.
//!
//! | variant | nq | nv | q | v |
//! |---|---|---|---|---|
//! | `RevoluteX/Y/Z`, `Revolute` | 1 | 1 | angle (rad) | rate |
//! | `PrismaticX/Y/Z`, `Prismatic` | 1 | 1 | displacement (m) | rate |
//! | `Planar` | 3 | 3 | (x, y, θ) of the child in the joint plane | `[vx, vy, ω]` in the child frame |
//! | `Floating` | 7 | 6 | `[x, y, z, qw, qx, qy, qz]` | `[ω; v]` in the child frame |
//! | `Spherical` | 4 | 3 | `[qw, qx, qy, qz]`, unit quaternion of the child in the joint frame | `ω` in the child frame |
//!
//! The ball joint's own operations are in [`spherical`], the quaternion arithmetic it shares with
//! the free-flyer in [`quaternion`].

pub mod quaternion;
pub mod spherical;

pub use quaternion::{quaternion_exp, quaternion_mul};

use crate::simd::trig;
use crate::spatial::{exp6, log6, se3_right_jacobian, Force, Mat3, Mat6, Motion, Transform, Vec3};

/// The motion model of one joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointModel {
    /// No motion (only used for the root body, index 0).
    Fixed,
    /// Revolute about the x axis.
    RevoluteX,
    /// Revolute about the y axis.
    RevoluteY,
    /// Revolute about the z axis.
    RevoluteZ,
    /// Revolute about a unit axis.
    Revolute(Vec3),
    /// Prismatic along the x axis.
    PrismaticX,
    /// Prismatic along the y axis.
    PrismaticY,
    /// Prismatic along the z axis.
    PrismaticZ,
    /// Prismatic along a unit axis.
    Prismatic(Vec3),
    /// Planar: translation along `e1`, `e2` and rotation about the unit `normal = e1 × e2`.
    Planar {
        /// The plane normal (rotation axis).
        normal: Vec3,
        /// First in-plane axis.
        e1: Vec3,
        /// Second in-plane axis.
        e2: Vec3,
    },
    /// Free-flyer (6 DoF), unit quaternion w first.
    Floating,
    /// Ball (spherical) joint (3 rotational DoF about the joint origin): `q = [qw, qx, qy, qz]`,
    /// `v = ω` in the child frame, `S = [I₃; 0]` (see [`spherical`]).
    Spherical,
}

impl JointModel {
    /// A revolute joint about `axis` (unit), specialised when the axis is +x, +y or +z.
    pub fn revolute(axis: Vec3) -> JointModel {
        match axis.0 {
            [1.0, 0.0, 0.0] => JointModel::RevoluteX,
            [0.0, 1.0, 0.0] => JointModel::RevoluteY,
            [0.0, 0.0, 1.0] => JointModel::RevoluteZ,
            _ => JointModel::Revolute(axis),
        }
    }
    /// A prismatic joint along `axis` (unit), specialised when the axis is +x, +y or +z.
    pub fn prismatic(axis: Vec3) -> JointModel {
        match axis.0 {
            [1.0, 0.0, 0.0] => JointModel::PrismaticX,
            [0.0, 1.0, 0.0] => JointModel::PrismaticY,
            [0.0, 0.0, 1.0] => JointModel::PrismaticZ,
            _ => JointModel::Prismatic(axis),
        }
    }
    /// A planar joint whose plane has the unit normal `normal`.
    pub fn planar(normal: Vec3) -> JointModel {
        // complete `normal` into a right-handed orthonormal basis (e1, e2, normal)
        let helper = if normal[0].abs() < 0.9 { Vec3::new(1.0, 0.0, 0.0) } else { Vec3::new(0.0, 1.0, 0.0) };
        let e2 = normal.cross(&helper);
        let e2 = e2 * (1.0 / e2.norm());
        let e1 = e2.cross(&normal);
        let (e1, e2) = if normal.0 == [0.0, 0.0, 1.0] { (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)) } else { (e1, e2) };
        JointModel::Planar { normal, e1, e2 }
    }

    /// Number of configuration coordinates.
    #[inline]
    pub fn nq(&self) -> usize {
        match self {
            JointModel::Fixed => 0,
            JointModel::Planar { .. } => 3,
            JointModel::Floating => 7,
            JointModel::Spherical => 4,
            _ => 1,
        }
    }
    /// Number of velocity coordinates.
    #[inline]
    pub fn nv(&self) -> usize {
        match self {
            JointModel::Fixed => 0,
            JointModel::Planar { .. } | JointModel::Spherical => 3,
            JointModel::Floating => 6,
            _ => 1,
        }
    }
    /// The joint's rotation axis or translation direction, for 1-DoF joints.
    pub fn axis(&self) -> Option<Vec3> {
        match *self {
            JointModel::RevoluteX | JointModel::PrismaticX => Some(Vec3::new(1.0, 0.0, 0.0)),
            JointModel::RevoluteY | JointModel::PrismaticY => Some(Vec3::new(0.0, 1.0, 0.0)),
            JointModel::RevoluteZ | JointModel::PrismaticZ => Some(Vec3::new(0.0, 0.0, 1.0)),
            JointModel::Revolute(a) | JointModel::Prismatic(a) => Some(a),
            _ => None,
        }
    }
    /// `Some(k)` when S is the unit vector `e_k` of `[ω; v]` (axis-aligned revolute: 0..3,
    /// prismatic: 3..6), so that products with S select a component.
    #[inline]
    pub fn unit_axis(&self) -> Option<usize> {
        match self {
            JointModel::RevoluteX => Some(0),
            JointModel::RevoluteY => Some(1),
            JointModel::RevoluteZ => Some(2),
            JointModel::PrismaticX => Some(3),
            JointModel::PrismaticY => Some(4),
            JointModel::PrismaticZ => Some(5),
            _ => None,
        }
    }
    /// `Some(c)` when column `k` of S is the unit vector `e_c` of `[ω; v]`: [`JointModel::unit_axis`]
    /// for the 1-DoF joints, `k` for the free-flyer (S = 1) and the ball joint (S = [I₃; 0]).
    #[inline]
    pub fn unit_column(&self, k: usize) -> Option<usize> {
        match self {
            JointModel::Floating | JointModel::Spherical => Some(k),
            _ => self.unit_axis(),
        }
    }
    /// True for revolute variants.
    pub fn is_revolute(&self) -> bool {
        matches!(self, JointModel::RevoluteX | JointModel::RevoluteY | JointModel::RevoluteZ | JointModel::Revolute(_))
    }

    /// Joint transform `X_J(q)`: placement of the child frame in the joint frame. `q` has `nq()` entries.
    #[inline]
    pub fn transform(&self, q: &[f64]) -> Transform {
        self.transform_sc(q, self.angle_sin_cos(q))
    }

    /// `(sin, cos)` of a revolute joint's angle by [`trig::sin_cos`], the one definition every joint
    /// placement uses (so that all algorithms see the same bits); `(0, 1)` for other joints.
    #[inline(always)]
    pub fn angle_sin_cos(&self, q: &[f64]) -> (f64, f64) {
        if self.is_revolute() {
            trig::sin_cos(q[0])
        } else {
            (0.0, 1.0)
        }
    }

    /// [`JointModel::transform`] with a revolute joint's `(sin, cos)` given (ignored by the others).
    #[inline]
    fn transform_sc(&self, q: &[f64], (s, c): (f64, f64)) -> Transform {
        match *self {
            JointModel::Fixed => Transform::IDENTITY,
            JointModel::RevoluteX => Transform::new(Mat3([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]), Vec3::ZERO),
            JointModel::RevoluteY => Transform::new(Mat3([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]), Vec3::ZERO),
            JointModel::RevoluteZ => Transform::new(Mat3([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), Vec3::ZERO),
            JointModel::Revolute(a) => Transform::new(Mat3::from_axis_sin_cos(&a, s, c), Vec3::ZERO),
            JointModel::PrismaticX => Transform::from_translation(Vec3::new(q[0], 0.0, 0.0)),
            JointModel::PrismaticY => Transform::from_translation(Vec3::new(0.0, q[0], 0.0)),
            JointModel::PrismaticZ => Transform::from_translation(Vec3::new(0.0, 0.0, q[0])),
            JointModel::Prismatic(a) => Transform::from_translation(a * q[0]),
            JointModel::Planar { normal, e1, e2 } => {
                Transform::new(Mat3::from_axis_angle(&normal, q[2]), e1 * q[0] + e2 * q[1])
            }
            JointModel::Floating => Transform::new(
                Mat3::from_quaternion(q[3], q[4], q[5], q[6]),
                Vec3::new(q[0], q[1], q[2]),
            ),
            JointModel::Spherical => spherical::transform(q),
        }
    }

    /// `placement · X_J(q)`: the child frame in the parent body frame, with the product specialised
    /// for axis-aligned joints (a rotation about a coordinate axis mixes two columns).
    #[inline]
    pub fn child_placement(&self, placement: &Transform, q: &[f64]) -> Transform {
        let sc = self.angle_sin_cos(q);
        match self.axis_aligned_child_placement(placement, q, sc) {
            Some(x) => x,
            None => self.general_child_placement(placement, q, sc),
        }
    }

    /// `placement · X_J(q)` for the axis-aligned revolute and prismatic joints (`None` for the
    /// others), one arm per axis so that the columns mixed are known at compile time (a run-time
    /// column index sends the matrix through memory); `sc` is a revolute joint's `(sin, cos)`.
    #[inline(always)]
    fn axis_aligned_child_placement(&self, placement: &Transform, q: &[f64], sc: (f64, f64)) -> Option<Transform> {
        Some(match *self {
            JointModel::RevoluteX => rotate_columns::<1, 2>(placement, sc),
            JointModel::RevoluteY => rotate_columns::<2, 0>(placement, sc),
            JointModel::RevoluteZ => rotate_columns::<0, 1>(placement, sc),
            JointModel::PrismaticX => translate_along::<0>(placement, q[0]),
            JointModel::PrismaticY => translate_along::<1>(placement, q[0]),
            JointModel::PrismaticZ => translate_along::<2>(placement, q[0]),
            _ => return None,
        })
    }

    /// [`JointModel::child_placement`] written into `out` and returned, always inlined (for the
    /// algorithms' loops), with a revolute joint's `(sin, cos)` given: the algorithms take them for
    /// all joints at once beforehand ([`trig::joint_sin_cos`]), the same bits as
    /// [`JointModel::angle_sin_cos`]. The joints without a specialised product write `out` out of
    /// line and the result is read back from it, so that the arms meet on plain values: a transform
    /// returned by the out-of-line call would send every arm's result through a stack slot, and the
    /// wide loads that read it back stall store-to-load forwarding on the arms' narrow stores.
    ///
    /// A revolute joint about a general axis takes its rotation from `terms`, the model's
    /// [`crate::Model`] `revolute_terms` of this joint and placement (`A + c B + s C`).
    #[inline(always)]
    pub(crate) fn child_placement_into(&self, placement: &Transform, terms: &[Mat3; 3], q: &[f64], sc: (f64, f64), out: &mut Transform) -> Transform {
        match self.axis_aligned_child_placement(placement, q, sc) {
            Some(x) => {
                *out = x;
                x
            }
            None => {
                self.general_child_placement_into(placement, terms, q, sc, out);
                *out
            }
        }
    }

    /// [`JointModel::child_placement`] of the joints without a specialised product, kept out of
    /// line so that the axis-aligned cases inline into the algorithms' loops.
    #[inline(never)]
    fn general_child_placement(&self, placement: &Transform, q: &[f64], sc: (f64, f64)) -> Transform {
        placement.compose(&self.transform_sc(q, sc))
    }

    /// [`JointModel::general_child_placement`] into `out`; a revolute joint's rotation from
    /// `terms` (`A + c B + s C`, see [`JointModel::child_placement_into`]), a prismatic joint's
    /// origin moved along its axis in the parent (`P a q`) without the 3 × 3 product. Out of line, as the
    /// general product: inlining this arm into the recursions' loops made the default build's
    /// RNEA 8-13 % slower on models without such joints (panda, ur5, solo12).
    #[inline(never)]
    fn general_child_placement_into(&self, placement: &Transform, terms: &[Mat3; 3], q: &[f64], sc: (f64, f64), out: &mut Transform) {
        *out = match self {
            JointModel::Revolute(_) => {
                let ([a, b, c], (s, co)) = (terms, sc);
                let r = Mat3(std::array::from_fn(|x| std::array::from_fn(|y| a.0[x][y] + co * b.0[x][y] + s * c.0[x][y])));
                Transform::new(r, placement.trans)
            }
            JointModel::Prismatic(a) => Transform::new(placement.rot, placement.trans + placement.rot.mul_vec(a) * q[0]),
            _ => placement.compose(&self.transform_sc(q, sc)),
        };
    }

    /// Column `k` of the motion subspace `S` expressed by `x` (`x · S_k`, x a transform from the
    /// child frame): for a unit column of an axis-aligned joint, the free-flyer or a ball joint, a
    /// column of x's rotation (and its moment about x's origin), without the general product.
    #[inline(always)]
    pub(crate) fn s_column_in(&self, k: usize, x: &Transform) -> Motion {
        match self.unit_column(k) {
            Some(c) if c < 3 => {
                let w = x.rot.col(c);
                Motion { w, v: x.trans.cross(&w) }
            }
            Some(c) => Motion { w: Vec3::ZERO, v: x.rot.col(c - 3) },
            None => x.act_motion(&self.s_column(k)),
        }
    }

    /// Column `k` of the motion subspace `S` (in the child frame).
    #[inline]
    pub fn s_column(&self, k: usize) -> Motion {
        let z = Vec3::ZERO;
        match *self {
            JointModel::Fixed => Motion::ZERO,
            JointModel::RevoluteX => Motion { w: Vec3::new(1.0, 0.0, 0.0), v: z },
            JointModel::RevoluteY => Motion { w: Vec3::new(0.0, 1.0, 0.0), v: z },
            JointModel::RevoluteZ => Motion { w: Vec3::new(0.0, 0.0, 1.0), v: z },
            JointModel::Revolute(a) => Motion { w: a, v: z },
            JointModel::PrismaticX => Motion { w: z, v: Vec3::new(1.0, 0.0, 0.0) },
            JointModel::PrismaticY => Motion { w: z, v: Vec3::new(0.0, 1.0, 0.0) },
            JointModel::PrismaticZ => Motion { w: z, v: Vec3::new(0.0, 0.0, 1.0) },
            JointModel::Prismatic(a) => Motion { w: z, v: a },
            JointModel::Planar { normal, e1, e2 } => match k {
                0 => Motion { w: z, v: e1 },
                1 => Motion { w: z, v: e2 },
                _ => Motion { w: normal, v: z },
            },
            JointModel::Floating | JointModel::Spherical => {
                let mut m = [0.0; 6];
                m[k] = 1.0;
                Motion::from_slice(&m)
            }
        }
    }

    /// Joint velocity `S v` (in the child frame); `v` has `nv()` entries.
    #[inline(always)]
    pub fn motion(&self, v: &[f64]) -> Motion {
        let z = Vec3::ZERO;
        match *self {
            JointModel::Fixed => Motion::ZERO,
            JointModel::RevoluteX => Motion { w: Vec3::new(v[0], 0.0, 0.0), v: z },
            JointModel::RevoluteY => Motion { w: Vec3::new(0.0, v[0], 0.0), v: z },
            JointModel::RevoluteZ => Motion { w: Vec3::new(0.0, 0.0, v[0]), v: z },
            JointModel::Revolute(a) => Motion { w: a * v[0], v: z },
            JointModel::PrismaticX => Motion { w: z, v: Vec3::new(v[0], 0.0, 0.0) },
            JointModel::PrismaticY => Motion { w: z, v: Vec3::new(0.0, v[0], 0.0) },
            JointModel::PrismaticZ => Motion { w: z, v: Vec3::new(0.0, 0.0, v[0]) },
            JointModel::Prismatic(a) => Motion { w: z, v: a * v[0] },
            JointModel::Planar { normal, e1, e2 } => Motion { w: normal * v[2], v: e1 * v[0] + e2 * v[1] },
            JointModel::Floating => Motion::from_slice(v),
            JointModel::Spherical => Motion { w: Vec3::new(v[0], v[1], v[2]), v: z },
        }
    }

    /// The coordinates `x` (`nv()` entries) with `S x = m`, for a motion `m` in the span of S
    /// (S has orthonormal columns for every joint here), into `out`.
    #[inline]
    pub fn motion_coordinates(&self, m: &Motion, out: &mut [f64]) {
        let f = Force { n: m.w, f: m.v };
        self.s_transpose_force(&f, out);
    }

    /// The inverse of the right-trivialised exponential differential, to third order, for Lie-group
    /// joints: `u + ½[ξ, u] + (1/12)[ξ, [ξ, u]]` with `[·,·]` the motion cross product. It maps a body
    /// velocity `u` at `q ⊕ ξ` to the rate of the exponential coordinates ξ (RKMK integrators).
    /// Vector-space joints return `u`. `xi`, `u`, `out` have `nv()` entries.
    pub fn dexp_inv(&self, xi: &[f64], u: &[f64], out: &mut [f64]) {
        match self {
            JointModel::Spherical => spherical::dexp_inv(xi, u, out),
            JointModel::Planar { .. } | JointModel::Floating => {
                let x = self.motion(xi);
                let um = self.motion(u);
                let xu = x.cross(&um);
                let r = um + xu * 0.5 + x.cross(&xu) * (1.0 / 12.0);
                self.motion_coordinates(&r, out);
            }
            _ => out[..u.len()].copy_from_slice(u),
        }
    }

    /// The Jacobians of the inverse exponential differential [`JointModel::dexp_inv`]
    /// `r(ξ, u) = u + ½[ξ, u] + (1/12)[ξ, [ξ, u]]`: `d_xi = ∂r/∂ξ` and `d_u = ∂r/∂u`, each an
    /// `nv() × nv()` block (row r, column c) in the top-left of the 6 × 6 arrays. Vector-space joints:
    /// `d_xi = 0`, `d_u = 1`. `xi`, `u` have `nv()` entries.
    pub fn dexp_inv_jacobians(&self, xi: &[f64], u: &[f64], d_xi: &mut [[f64; 6]; 6], d_u: &mut [[f64; 6]; 6]) {
        let n = self.nv();
        match self {
            JointModel::Spherical => spherical::dexp_inv_jacobians(xi, u, d_xi, d_u),
            JointModel::Planar { .. } | JointModel::Floating => {
                let x = self.motion(xi);
                let um = self.motion(u);
                let xu = x.cross(&um);
                let mut col = [0.0; 6];
                for c in 0..n {
                    let e = self.s_column(c);
                    // ∂r/∂u e = e + ½ ξ×e + (1/12) ξ×(ξ×e)
                    let xe = x.cross(&e);
                    self.motion_coordinates(&(e + xe * 0.5 + x.cross(&xe) * (1.0 / 12.0)), &mut col);
                    for r in 0..n {
                        d_u[r][c] = col[r];
                    }
                    // ∂r/∂ξ e = ½ e×u + (1/12)(e×(ξ×u) + ξ×(e×u))
                    let eu = e.cross(&um);
                    self.motion_coordinates(&(eu * 0.5 + (e.cross(&xu) + x.cross(&eu)) * (1.0 / 12.0)), &mut col);
                    for r in 0..n {
                        d_xi[r][c] = col[r];
                    }
                }
            }
            _ => {
                for r in 0..n {
                    for c in 0..n {
                        d_u[r][c] = if r == c { 1.0 } else { 0.0 };
                        d_xi[r][c] = 0.0;
                    }
                }
            }
        }
    }

    /// The Jacobians of `q ⊕ u` ([`JointModel::integrate`] with `dt = 1`) in the tangent spaces,
    /// each an `nv() × nv()` block (row r, column c) in the top-left of the 6 × 6 arrays:
    /// `(q ⊕ δ) ⊕ u ≈ (q ⊕ u) ⊕ (d_q δ)` and `q ⊕ (u + δ) ≈ (q ⊕ u) ⊕ (d_u δ)`. For the Lie-group
    /// joints (`q ⊕ u = q · exp(S u)` on SE(3); planar joints on the SE(2) subgroup, ball joints
    /// on SO(3)) `d_q` is the adjoint of `exp(−S u)` and `d_u` the right Jacobian of the
    /// exponential ([`crate::spatial::se3_right_jacobian`]), both restricted to S; vector-space
    /// joints give 1. The Jacobians do not depend on q. `u` has `nv()` entries.
    pub fn integrate_jacobians(&self, u: &[f64], d_q: &mut [[f64; 6]; 6], d_u: &mut [[f64; 6]; 6]) {
        let n = self.nv();
        match self {
            JointModel::Spherical => spherical::integrate_jacobians(u, d_q, d_u),
            JointModel::Planar { .. } | JointModel::Floating => {
                let x = self.motion(u);
                let ad = exp6(&(-x));
                let jr: Mat6 = se3_right_jacobian(&x);
                let mut col = [0.0; 6];
                for c in 0..n {
                    let e = self.s_column(c);
                    self.motion_coordinates(&ad.act_motion(&e), &mut col);
                    for r in 0..n {
                        d_q[r][c] = col[r];
                    }
                    self.motion_coordinates(&jr.mul_motion_motion(&e), &mut col);
                    for r in 0..n {
                        d_u[r][c] = col[r];
                    }
                }
            }
            _ => {
                for r in 0..n {
                    for c in 0..n {
                        let d = if r == c { 1.0 } else { 0.0 };
                        d_q[r][c] = d;
                        d_u[r][c] = d;
                    }
                }
            }
        }
    }

    /// `Sᵀ f`, written into `out` (`nv()` entries).
    #[inline(always)]
    pub fn s_transpose_force(&self, f: &Force, out: &mut [f64]) {
        match *self {
            JointModel::Fixed => {}
            JointModel::RevoluteX => out[0] = f.n[0],
            JointModel::RevoluteY => out[0] = f.n[1],
            JointModel::RevoluteZ => out[0] = f.n[2],
            JointModel::Revolute(a) => out[0] = a.dot(&f.n),
            JointModel::PrismaticX => out[0] = f.f[0],
            JointModel::PrismaticY => out[0] = f.f[1],
            JointModel::PrismaticZ => out[0] = f.f[2],
            JointModel::Prismatic(a) => out[0] = a.dot(&f.f),
            JointModel::Planar { normal, e1, e2 } => {
                out[0] = e1.dot(&f.f);
                out[1] = e2.dot(&f.f);
                out[2] = normal.dot(&f.n);
            }
            JointModel::Floating => out[..6].copy_from_slice(&f.to_array()),
            JointModel::Spherical => out[..3].copy_from_slice(&f.n.0),
        }
    }

    /// The neutral configuration (zero, identity quaternion) into `q` (`nq()` entries).
    pub fn neutral(&self, q: &mut [f64]) {
        q.iter_mut().for_each(|x| *x = 0.0);
        match self {
            JointModel::Floating => q[3] = 1.0,
            JointModel::Spherical => q[0] = 1.0,
            _ => {}
        }
    }

    /// Index within the joint's `nq()` coordinates of its quaternion's w (the quaternion is the
    /// four coordinates from there): 3 for the free-flyer, 0 for a ball joint, `None` for the
    /// joints without one.
    #[inline]
    pub fn quaternion_index(&self) -> Option<usize> {
        match self {
            JointModel::Floating => Some(3),
            JointModel::Spherical => Some(0),
            _ => None,
        }
    }

    /// `q ⊕ v dt` on the joint's configuration manifold, into `out`.
    pub fn integrate(&self, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) {
        match *self {
            JointModel::Fixed => {}
            JointModel::Planar { .. } => {
                let (x, y, th) = (q[0], q[1], q[2]);
                let (vx, vy, w) = (v[0] * dt, v[1] * dt, v[2] * dt);
                // SE(2) exponential of the body twist (vx, vy, w)
                let (s, c) = w.sin_cos();
                let (a, b) = if w.abs() < 1e-9 { (1.0 - w * w / 6.0, w / 2.0) } else { (s / w, (1.0 - c) / w) };
                let dx = a * vx - b * vy;
                let dy = b * vx + a * vy;
                let (st, ct) = th.sin_cos();
                out[0] = x + ct * dx - st * dy;
                out[1] = y + st * dx + ct * dy;
                out[2] = th + w;
            }
            JointModel::Floating => {
                let m0 = self.transform(q);
                let dm = exp6(&(Motion::from_slice(v) * dt));
                let m1 = m0.compose(&dm);
                out[..3].copy_from_slice(&m1.trans.0);
                // quaternion product keeps the sign continuous with q (no Shepperd re-extraction)
                quaternion::quaternion_integrate(&q[3..7], &(Vec3::new(v[0], v[1], v[2]) * dt), &mut out[3..7]);
            }
            JointModel::Spherical => spherical::integrate(q, v, dt, out),
            _ => out[0] = q[0] + v[0] * dt,
        }
    }

    /// The velocity `v` (`nv()` entries) with `q0 ⊕ v = q1`, into `out`.
    pub fn difference(&self, q0: &[f64], q1: &[f64], out: &mut [f64]) {
        match *self {
            JointModel::Fixed => {}
            JointModel::Planar { .. } => {
                let w = q1[2] - q0[2];
                let (st, ct) = q0[2].sin_cos();
                let (gx, gy) = (q1[0] - q0[0], q1[1] - q0[1]);
                // displacement in the q0 child frame, then inverse of the SE(2) V matrix
                let dx = ct * gx + st * gy;
                let dy = -st * gx + ct * gy;
                let (s, c) = w.sin_cos();
                let (a, b) = if w.abs() < 1e-9 { (1.0 - w * w / 6.0, w / 2.0) } else { (s / w, (1.0 - c) / w) };
                let det = a * a + b * b;
                out[0] = (a * dx + b * dy) / det;
                out[1] = (-b * dx + a * dy) / det;
                out[2] = w;
            }
            JointModel::Floating => {
                let m0 = self.transform(q0);
                let m1 = self.transform(q1);
                let d = log6(&m0.inv_compose(&m1));
                out[..6].copy_from_slice(&d.to_array());
            }
            JointModel::Spherical => spherical::difference(q0, q1, out),
            _ => out[0] = q1[0] - q0[0],
        }
    }

    /// Normalises the quaternion of a free-flyer or ball joint in place (a zero one becomes the
    /// identity); other joints are left unchanged. `q` has `nq()` entries.
    pub fn normalize(&self, q: &mut [f64]) {
        if let Some(iw) = self.quaternion_index() {
            quaternion::quaternion_normalize(&mut q[iw..iw + 4]);
        }
    }
}

/// `placement · R(angle)` for a rotation about a coordinate axis, `(s, c)` the angle's sine and
/// cosine: columns (a, b) = (IA, IB) of the plane of rotation become (c a + s b, −s a + c b).
#[inline(always)]
fn rotate_columns<const IA: usize, const IB: usize>(placement: &Transform, (s, c): (f64, f64)) -> Transform {
    let mut m = placement.rot.0;
    for row in m.iter_mut() {
        let (a, b) = (row[IA], row[IB]);
        row[IA] = c * a + s * b;
        row[IB] = -s * a + c * b;
    }
    Transform { rot: Mat3(m), trans: placement.trans }
}

/// `placement · Trans(d e_K)`: the origin moves by `d` along column K of the rotation.
#[inline(always)]
fn translate_along<const K: usize>(placement: &Transform, d: f64) -> Transform {
    let r = &placement.rot;
    Transform { rot: *r, trans: placement.trans + r.col(K) * d }
}
