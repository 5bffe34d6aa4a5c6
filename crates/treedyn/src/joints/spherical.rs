//! The ball (spherical) joint, [`JointModel::Spherical`]: three rotational degrees of freedom
//! about the joint frame's origin. `q = [qw, qx, qy, qz]` (4) is the unit quaternion of the child
//! frame's rotation in the joint frame, `v = ω` (3) the child's angular velocity in the child frame
//! (MuJoCo's `ball` joint; Pinocchio's `JointModelSpherical` with its q as `[qx, qy, qz, qw]`), and
//! `S = [I₃; 0]` (6 × 3): its columns are the unit vectors `e_0`, `e_1`, `e_2` of `[ω; v]`.
//!
//! The configuration space is SO(3) with `q ⊕ u = q ⊗ exp(u)` (the rotation vector u turns the
//! child in its own frame), the rotational half of the free-flyer's SE(3); the operations here are
//! those of [`JointModel::Floating`] restricted to rotations, written on 3-vectors.
//!
//! [`JointModel::Spherical`]: super::JointModel::Spherical
//! [`JointModel::Floating`]: super::JointModel::Floating

use super::quaternion::{quaternion_conj_mul, quaternion_integrate, quaternion_log};
use crate::spatial::{exp3, so3_right_jacobian, Mat3, Transform, Vec3};

/// `X_J(q)`: the rotation of the quaternion `q` (4 entries, w first; a non-unit one gives the
/// rotation of its normalised version), no translation.
#[inline]
pub(crate) fn transform(q: &[f64]) -> Transform {
    Transform::new(Mat3::from_quaternion(q[0], q[1], q[2], q[3]), Vec3::ZERO)
}

/// `q ⊗ exp(v dt)`, renormalised, into `out` (4 entries); `v` has 3.
pub(crate) fn integrate(q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) {
    quaternion_integrate(q, &(Vec3::new(v[0], v[1], v[2]) * dt), out);
}

/// `log(q0⁻¹ q1)` into `out` (3 entries): the rotation vector in q0's child frame of the shortest
/// rotation from q0 to q1 (angle in [0, π]), so that `integrate(q0, out, 1)` is q1's rotation.
pub(crate) fn difference(q0: &[f64], q1: &[f64], out: &mut [f64]) {
    let p = quaternion_conj_mul(&[q0[0], q0[1], q0[2], q0[3]], &[q1[0], q1[1], q1[2], q1[3]]);
    out[..3].copy_from_slice(&quaternion_log(&p).0);
}

/// The inverse right-trivialised differential of the SO(3) exponential to third order,
/// `u + ½ ξ × u + (1/12) ξ × (ξ × u)`, into `out`; `xi`, `u`, `out` have 3 entries.
pub(crate) fn dexp_inv(xi: &[f64], u: &[f64], out: &mut [f64]) {
    let (x, u) = (Vec3::new(xi[0], xi[1], xi[2]), Vec3::new(u[0], u[1], u[2]));
    let xu = x.cross(&u);
    let r = u + xu * 0.5 + x.cross(&xu) * (1.0 / 12.0);
    out[..3].copy_from_slice(&r.0);
}

/// The Jacobians of [`dexp_inv`] `r(ξ, u)`, into the top-left 3 × 3 of `d_xi` and `d_u`:
/// `∂r/∂u = 1 + ½[ξ]× + (1/12)[ξ]×²` and `∂r/∂ξ = −½[u]× − (1/12)([ξ × u]× + [ξ]×[u]×)`.
pub(crate) fn dexp_inv_jacobians(xi: &[f64], u: &[f64], d_xi: &mut [[f64; 6]; 6], d_u: &mut [[f64; 6]; 6]) {
    let (x, u) = (Vec3::new(xi[0], xi[1], xi[2]), Vec3::new(u[0], u[1], u[2]));
    let (kx, ku) = (x.skew(), u.skew());
    let du = Mat3::IDENTITY + kx * 0.5 + kx.mul_mat(&kx) * (1.0 / 12.0);
    let dx = ku * -0.5 - (x.cross(&u).skew() + kx.mul_mat(&ku)) * (1.0 / 12.0);
    write_block(&du, d_u);
    write_block(&dx, d_xi);
}

/// The Jacobians of `q ⊕ u` in the tangent spaces, into the top-left 3 × 3 of `d_q` and `d_u`:
/// `(q ⊕ δ) ⊕ u ≈ (q ⊕ u) ⊕ (d_q δ)` with `d_q = exp(−[u]×) = exp(u)ᵀ` (the adjoint of
/// `exp(−u)` on SO(3)), and `q ⊕ (u + δ) ≈ (q ⊕ u) ⊕ (d_u δ)` with `d_u` the right Jacobian of
/// the SO(3) exponential ([`so3_right_jacobian`]). `u` has 3 entries.
pub(crate) fn integrate_jacobians(u: &[f64], d_q: &mut [[f64; 6]; 6], d_u: &mut [[f64; 6]; 6]) {
    let u = Vec3::new(u[0], u[1], u[2]);
    write_block(&exp3(&-u), d_q);
    write_block(&so3_right_jacobian(&u), d_u);
}

/// `m` into the top-left 3 × 3 of `out`.
fn write_block(m: &Mat3, out: &mut [[f64; 6]; 6]) {
    for r in 0..3 {
        out[r][..3].copy_from_slice(&m.0[r]);
    }
}
