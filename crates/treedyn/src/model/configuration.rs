//! Configuration-space operations on the joint manifolds (nq ≠ nv for free-flyers, planar and ball
//! joints): neutral, integrate, difference, random, normalize. Never add `v·dt` to q by hand.
//!
//! All of them work on the model's coordinates (q: nq, v: nv): with mimic joints, the independent
//! ones ([`crate::model::mimic`]); a mimic joint moves with its primary
//! ([`crate::model::mimic::Coupling::tree_configuration`] gives the tree's configuration).

use crate::error::{check_len, check_vec, finite_result, Error, Result};
use crate::model::Model;

/// The neutral configuration (zero angles and displacements, identity quaternions) into `q` (nq).
pub fn neutral(model: &Model, q: &mut [f64]) -> Result<()> {
    check_len("q", q.len(), model.nq)?;
    model.for_each_coordinate_joint(|_, j, iq, _| j.model.neutral(&mut q[iq..iq + j.nq()]));
    Ok(())
}

/// `out = q ⊕ v·dt` (nq): moves each joint along its manifold for time `dt` at constant velocity
/// `v` (free-flyer: SE(3) exponential of the body twist; planar: SE(2); ball joint:
/// `quat ⊗ exp(ω dt)`, ω in the child frame).
pub fn integrate(model: &Model, q: &[f64], v: &[f64], dt: f64, out: &mut [f64]) -> Result<()> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    if !dt.is_finite() {
        return Err(Error::NonFinite { argument: "dt".into(), index: 0 });
    }
    check_len("out", out.len(), model.nq)?;
    model.for_each_coordinate_joint(|_, j, iq, iv| j.model.integrate(&q[iq..iq + j.nq()], &v[iv..iv + j.nv()], dt, &mut out[iq..iq + j.nq()]));
    finite_result("integrate(q, v, dt)", out)?;
    Ok(())
}

/// The Jacobians of `q' = integrate(q, v, dt)` in the tangent spaces (each nv × nv, row-major,
/// block diagonal by joint), the analogue of Pinocchio's `dIntegrate`:
/// `d_q` with `integrate(q ⊕ δ, v, dt) ≈ q' ⊕ (d_q δ)` and `d_v` with
/// `integrate(q, v + δ, dt) ≈ q' ⊕ (d_v δ)`, perturbations `δ ∈ ℝ^nv` applied by
/// `integrate(·, δ, 1)`. For a free-flyer (SE(3)), planar joint (SE(2)) or ball joint (SO(3)) with
/// `u = v·dt`, the blocks are `Ad(exp(−u))` and `dt · Jr(u)` (right Jacobian of the exponential);
/// for the other joints `1` and `dt`. They do not depend on q (checked only for its size and finiteness).
pub fn integrate_jacobians(model: &Model, q: &[f64], v: &[f64], dt: f64, d_q: &mut [f64], d_v: &mut [f64]) -> Result<()> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    if !dt.is_finite() {
        return Err(Error::NonFinite { argument: "dt".into(), index: 0 });
    }
    let nv = model.nv;
    check_len("d_q", d_q.len(), nv * nv)?;
    check_len("d_v", d_v.len(), nv * nv)?;
    d_q.iter_mut().for_each(|x| *x = 0.0);
    d_v.iter_mut().for_each(|x| *x = 0.0);
    let (mut bq, mut bu) = ([[0.0; 6]; 6], [[0.0; 6]; 6]);
    let mut u = [0.0; 6];
    model.for_each_coordinate_joint(|_, j, _, iv| {
        let n = j.nv();
        for k in 0..n {
            u[k] = v[iv + k] * dt;
        }
        j.model.integrate_jacobians(&u[..n], &mut bq, &mut bu);
        for r in 0..n {
            for c in 0..n {
                d_q[(iv + r) * nv + iv + c] = bq[r][c];
                d_v[(iv + r) * nv + iv + c] = dt * bu[r][c];
            }
        }
    });
    Ok(())
}

/// `out = q1 ⊖ q0` (nv): the velocity that moves q0 to q1 in unit time, `integrate(q0, out, 1) = q1`.
/// Angles are subtracted without wrapping; a free-flyer's or ball joint's rotation is the shortest
/// one (angle in [0, π]), so `integrate(q0, out, 1)` is q1 up to the quaternion's sign. A zero
/// quaternion in either is an error.
pub fn difference(model: &Model, q0: &[f64], q1: &[f64], out: &mut [f64]) -> Result<()> {
    model.check_configuration("q0", q0)?;
    model.check_configuration("q1", q1)?;
    check_len("out", out.len(), model.nv)?;
    model.for_each_coordinate_joint(|_, j, iq, iv| j.model.difference(&q0[iq..iq + j.nq()], &q1[iq..iq + j.nq()], &mut out[iv..iv + j.nv()]));
    finite_result("difference(q0, q1)", out)?;
    Ok(())
}

/// Normalises every quaternion (free-flyer, ball joint) of `q` in place. A zero quaternion has no
/// rotation to keep: an error naming the joint.
pub fn normalize(model: &Model, q: &mut [f64]) -> Result<()> {
    check_vec("q", q, model.nq)?;
    model.check_quaternions("q", q, false)?;
    model.for_each_coordinate_joint(|_, j, iq, _| j.model.normalize(&mut q[iq..iq + j.nq()]));
    Ok(())
}

/// A random configuration into `q` (nq): uniform within finite position limits (with mimic
/// joints, the primary's limits intersected with those its mimic joints imply); angles without
/// limits in [−π, π], displacements and free-flyer positions without limits in [−1, 1] m, uniformly
/// random orientations (Shoemake) for free-flyers and ball joints.
pub fn random_configuration(model: &Model, rng: &mut Rng, q: &mut [f64]) -> Result<()> {
    check_len("q", q.len(), model.nq)?;
    model.for_each_coordinate_joint(|_, j, iq, _| {
        if let crate::JointModel::Spherical = j.model {
            uniform_rotation(rng, &mut q[iq..iq + 4]);
            return;
        }
        for k in 0..j.nq() {
            let (lo, hi) = (model.lower_position_limit[iq + k], model.upper_position_limit[iq + k]);
            let angular = j.model.is_revolute() || (matches!(j.model, crate::JointModel::Planar { .. }) && k == 2);
            let d = if angular { std::f64::consts::PI } else { 1.0 };
            let lo = if lo.is_finite() { lo } else if hi.is_finite() { hi - 2.0 * d } else { -d };
            let hi = if hi.is_finite() { hi } else { lo + 2.0 * d };
            q[iq + k] = lo + (hi - lo) * rng.uniform();
        }
        if let crate::JointModel::Floating = j.model {
            uniform_rotation(rng, &mut q[iq + 3..iq + 7]);
        }
    });
    Ok(())
}

/// Shoemake's uniform random rotation: a unit quaternion (w, x, y, z) into `quat` (4 entries).
fn uniform_rotation(rng: &mut Rng, quat: &mut [f64]) {
    let (u1, u2, u3) = (rng.uniform(), rng.uniform(), rng.uniform());
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    quat[0] = b * (tau * u3).cos();
    quat[1] = a * (tau * u2).sin();
    quat[2] = a * (tau * u2).cos();
    quat[3] = b * (tau * u3).sin();
}


/// A small seeded pseudo-random generator (xoshiro256**, seeded by SplitMix64): reproducible
/// random states for tests and self-checks.
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Rng {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        Rng { s: [next(), next(), next(), next()] }
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let r = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        r
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}
