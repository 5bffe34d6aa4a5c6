//! Joint springs of the joint dynamics: the passive force `τ_k = −k (q ⊖ q_ref)` of every joint with
//! a stiffness ([`Model::stiffness`], [`Model::spring_reference`]), and its derivative along the
//! tangent of q for the linearised step.
//!
//! Per joint kind, with `k` the joint's stiffness (one value per joint, repeated on its coordinates):
//! - one-coordinate joints (revolute, continuous, prismatic): `τ = −k (q − q_ref)`;
//! - ball joints (q = [qw, qx, qy, qz], v = ω in the child frame): `τ = −k log(q_ref⁻¹ q)`, the
//!   rotation vector from the reference to q in the child frame;
//! - free joints (v = [ω; v] in the body frame): MuJoCo's spring, which is not SE(3)'s logarithm but
//!   a rotational spring as for a ball joint plus a translational one on the origin's world position
//!   p: the force `−k (p − p_ref)` in the world frame, i.e. `τ_lin = −k Rᵀ (p − p_ref)` on the body
//!   frame's linear coordinates (R the body's rotation), `τ_ang = −k log(q_ref⁻¹ q)`;
//! - planar joints: no spring (MJCF has none; a stiffness there is ignored).
//!
//! Quaternions need not be unit: their rotations are those of the normalised quaternions (MuJoCo
//! normalises too).

use crate::joints::quaternion::{quaternion_conj_mul, quaternion_log};
use crate::model::Model;
use crate::spatial::{so3_right_jacobian_inv, Mat3, Vec3};
use crate::JointModel;

/// The spring torque of the ball or free joint rotation whose quaternion starts at `q[0]`, relative
/// to `q_ref`'s: `log(q_ref⁻¹ q)` (3,), the rotation vector in the child frame.
#[inline]
fn rotation_difference(q_ref: &[f64], q: &[f64]) -> Vec3 {
    quaternion_log(&quaternion_conj_mul(&[q_ref[0], q_ref[1], q_ref[2], q_ref[3]], &[q[0], q[1], q[2], q[3]]))
}

/// `τ −= k (q ⊖ q_ref)` (nv) for every joint with a stiffness (see the module docs for the free
/// joint's spring); `q` (nq) is the model's configuration.
pub(crate) fn subtract_spring_forces(model: &Model, q: &[f64], tau: &mut [f64]) {
    model.for_each_coordinate_joint(|_, j, iq, iv| {
        let k = model.stiffness[iv];
        if k == 0.0 {
            return;
        }
        let q_ref = &model.spring_reference;
        match j.model {
            JointModel::Spherical => {
                let d = rotation_difference(&q_ref[iq..], &q[iq..]);
                for r in 0..3 {
                    tau[iv + r] -= k * d[r];
                }
            }
            JointModel::Floating => {
                let d = rotation_difference(&q_ref[iq + 3..], &q[iq + 3..]);
                let rot = Mat3::from_quaternion(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]);
                let dp = Vec3::new(q[iq] - q_ref[iq], q[iq + 1] - q_ref[iq + 1], q[iq + 2] - q_ref[iq + 2]);
                let f = rot.transpose().mul_vec(&dp);
                for r in 0..3 {
                    tau[iv + r] -= k * d[r];
                    tau[iv + 3 + r] -= k * f[r];
                }
            }
            JointModel::Planar { .. } => {}
            _ => tau[iv] -= k * (q[iq] - q_ref[iq]),
        }
    });
}

/// `ddq_dq += M⁻¹ ∂τ_spring/∂q` (nv × nv, row-major), the springs' share of `∂q̈/∂q` with `minv`
/// = M⁻¹ (nv × nv, row-major) and ∂/∂q along `integrate(q, δ)`. The spring Jacobian is block
/// diagonal by joint: `−k` for one-coordinate joints, `−k Jr⁻¹(θ)` for a rotation θ = log(q_ref⁻¹ q)
/// (Jr the right Jacobian of SO(3)), and for a free joint's translational spring `−k` along δv
/// (the SE(3) exponential moves p by R δv) and `−k [Rᵀ(p − p_ref)]×` along δω (R moves by exp(δω)).
pub(crate) fn add_spring_derivatives(model: &Model, q: &[f64], minv: &[f64], ddq_dq: &mut [f64]) {
    let nv = model.nv;
    // M⁻¹ times the joint's block `b` (n × n, rows and columns at iv), added to ddq_dq's columns iv..iv+n
    let mut add_block = |iv: usize, n: usize, b: &[[f64; 6]; 6]| {
        for i in 0..nv {
            for c in 0..n {
                let mut s = 0.0;
                for r in 0..n {
                    s += minv[i * nv + iv + r] * b[r][c];
                }
                ddq_dq[i * nv + iv + c] += s;
            }
        }
    };
    model.for_each_coordinate_joint(|_, j, iq, iv| {
        let k = model.stiffness[iv];
        if k == 0.0 {
            return;
        }
        let q_ref = &model.spring_reference;
        let mut b = [[0.0; 6]; 6];
        match j.model {
            JointModel::Spherical => {
                let jr_inv = so3_right_jacobian_inv(&rotation_difference(&q_ref[iq..], &q[iq..]));
                for r in 0..3 {
                    for c in 0..3 {
                        b[r][c] = -k * jr_inv.0[r][c];
                    }
                }
                add_block(iv, 3, &b);
            }
            JointModel::Floating => {
                let jr_inv = so3_right_jacobian_inv(&rotation_difference(&q_ref[iq + 3..], &q[iq + 3..]));
                let rot = Mat3::from_quaternion(q[iq + 3], q[iq + 4], q[iq + 5], q[iq + 6]);
                let dp = Vec3::new(q[iq] - q_ref[iq], q[iq + 1] - q_ref[iq + 1], q[iq + 2] - q_ref[iq + 2]);
                let f_skew = rot.transpose().mul_vec(&dp).skew();
                for r in 0..3 {
                    for c in 0..3 {
                        b[r][c] = -k * jr_inv.0[r][c];
                        b[3 + r][c] = -k * f_skew.0[r][c];
                    }
                    b[3 + r][3 + r] = -k;
                }
                add_block(iv, 6, &b);
            }
            JointModel::Planar { .. } => {}
            _ => {
                b[0][0] = -k;
                add_block(iv, 1, &b);
            }
        }
    });
}
