//! Unit quaternions `(w, x, y, z)`, w first, for the rotations of the free-flyer and of ball joints:
//! exponential, logarithm, product, the integration step `q ⊗ exp(ω dt)` and normalisation.

use crate::spatial::Vec3;

/// Unit quaternion (w, x, y, z) of the rotation vector `w`.
pub fn quaternion_exp(w: &Vec3) -> [f64; 4] {
    let th = w.norm();
    let half = 0.5 * th;
    let s = if th < 1e-8 { 0.5 - th * th / 48.0 } else { half.sin() / th };
    [half.cos(), w[0] * s, w[1] * s, w[2] * s]
}

/// Hamilton product of quaternions (w, x, y, z).
pub fn quaternion_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// `conj(a) ⊗ b` (w, x, y, z): for unit quaternions, the rotation from a to b in a's frame.
pub fn quaternion_conj_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    quaternion_mul(&[a[0], -a[1], -a[2], -a[3]], b)
}

/// The rotation vector (3 entries, angle in [0, π]) of the quaternion `q` (w, x, y, z; any
/// non-zero norm: the rotation of `q / ‖q‖`), the shortest of the two rotations that `q` and `−q`
/// stand for. The angle is `2 atan2(‖(x, y, z)‖, |w|)`, accurate at every angle (near 0, where
/// `acos w` loses half the digits, and near π).
pub fn quaternion_log(q: &[f64; 4]) -> Vec3 {
    // the shortest rotation: w ≥ 0
    let sgn = if q[0] < 0.0 { -1.0 } else { 1.0 };
    let (w, u) = (sgn * q[0], Vec3::new(sgn * q[1], sgn * q[2], sgn * q[3]));
    let s = u.norm();
    if s < 1e-8 * w {
        // θ/s = 2 atan(s/w)/s = (2/w)(1 − (s/w)²/3 + …): the correction is below 1e-16 relative
        return u * (2.0 / w);
    }
    u * (2.0 * s.atan2(w) / s)
}

/// `q ⊗ exp(ω)` normalised, into `out` (4 entries): the rotation `q` (4 entries, w first) turned
/// by the rotation vector `ω` in its own (moving) frame. The product keeps the sign continuous
/// with q (no re-extraction from a rotation matrix, whose quaternion would flip to w ≥ 0).
pub fn quaternion_integrate(q: &[f64], w: &Vec3, out: &mut [f64]) {
    let dq = quaternion_exp(w);
    let p = quaternion_mul(&[q[0], q[1], q[2], q[3]], &dq);
    let n = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]).sqrt();
    for k in 0..4 {
        out[k] = p[k] / n;
    }
}

/// Normalises the quaternion `q` (4 entries) in place; a zero quaternion becomes the identity.
pub fn quaternion_normalize(q: &mut [f64]) {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n > 0.0 {
        for x in &mut q[..4] {
            *x /= n;
        }
    } else {
        q[0] = 1.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::{exp3, Mat3};

    fn rotation(q: &[f64; 4]) -> Mat3 {
        Mat3::from_quaternion(q[0], q[1], q[2], q[3])
    }

    fn max_diff(a: &Mat3, b: &Mat3) -> f64 {
        (0..9).map(|k| (a.0[k / 3][k % 3] - b.0[k / 3][k % 3]).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn exp_is_the_rotation_of_exp3_and_log_inverts_it() {
        let mut rng = crate::Rng::new(11);
        for k in 0..2000 {
            // angles from 1e-12 up to just below π
            let th = match k % 4 {
                0 => 10f64.powf(rng.range(-12.0, -3.0)),
                1 => std::f64::consts::PI - 10f64.powf(rng.range(-9.0, -1.0)),
                _ => rng.range(0.0, std::f64::consts::PI),
            };
            let axis = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
            let w = axis * (th / axis.norm());
            let q = quaternion_exp(&w);
            assert!(max_diff(&rotation(&q), &exp3(&w)) < 1e-15, "{w:?}");
            // the log back, and the same rotation from −q
            for sign in [1.0, -1.0] {
                let l = quaternion_log(&q.map(|x| sign * x));
                let err = (l - w).norm() / th;
                assert!(err < 2e-15, "θ {th}: relative error {err:e}");
            }
        }
        assert_eq!(quaternion_log(&[1.0, 0.0, 0.0, 0.0]).0, [0.0; 3]);
    }

    #[test]
    fn log_takes_the_shortest_rotation_and_ignores_the_norm() {
        // a rotation by 1.5π about z is −0.5π about z
        let q = quaternion_exp(&Vec3::new(0.0, 0.0, 1.5 * std::f64::consts::PI));
        let l = quaternion_log(&q);
        assert!((l - Vec3::new(0.0, 0.0, -0.5 * std::f64::consts::PI)).norm() < 1e-15, "{l:?}");
        let scaled = quaternion_log(&q.map(|x| 3.0 * x));
        assert!((scaled - l).norm() < 1e-15);
    }

    #[test]
    fn product_is_the_product_of_rotations() {
        let mut rng = crate::Rng::new(12);
        for _ in 0..200 {
            let mut r = || Vec3::new(rng.range(-2.0, 2.0), rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
            let (a, b) = (quaternion_exp(&r()), quaternion_exp(&r()));
            assert!(max_diff(&rotation(&quaternion_mul(&a, &b)), &rotation(&a).mul_mat(&rotation(&b))) < 1e-15);
            assert!(max_diff(&rotation(&quaternion_conj_mul(&a, &b)), &rotation(&a).transpose().mul_mat(&rotation(&b))) < 1e-15);
            let mut out = [0.0; 4];
            let w = r();
            quaternion_integrate(&a, &w, &mut out);
            assert!(max_diff(&rotation(&out), &rotation(&a).mul_mat(&exp3(&w))) < 1e-15);
            let n2: f64 = out.iter().map(|x| x * x).sum();
            assert!((n2 - 1.0).abs() < 1e-15);
        }
        let mut z = [0.0; 4];
        quaternion_normalize(&mut z);
        assert_eq!(z, [1.0, 0.0, 0.0, 0.0]);
        let mut q = [2.0, 0.0, 0.0, 0.0];
        quaternion_normalize(&mut q);
        assert_eq!(q, [1.0, 0.0, 0.0, 0.0]);
    }
}
