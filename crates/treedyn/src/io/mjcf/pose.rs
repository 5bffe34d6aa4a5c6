//! Poses as MJCF writes them: a position and a unit quaternion (w, x, y, z), the orientation
//! alternatives (`axisangle`, `euler`, `xyaxes`, `zaxis`) turned into quaternions, and the
//! composition of frames, in the order of operations MuJoCo's compiler uses.

use crate::spatial::{Mat3, Transform, Vec3};

/// MuJoCo's `mjEPS`: below it a norm counts as zero, and a norm within it of 1 is left as it is.
pub(crate) const EPS: f64 = 1e-14;

/// A position and a unit quaternion (w, x, y, z): a frame in its parent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Pose {
    /// Origin in the parent frame.
    pub pos: [f64; 3],
    /// Orientation in the parent frame (unit, w first).
    pub quat: [f64; 4],
}

impl Pose {
    /// The identity.
    pub const IDENTITY: Pose = Pose { pos: [0.0; 3], quat: [1.0, 0.0, 0.0, 0.0] };
    /// A pure translation.
    pub fn at(pos: [f64; 3]) -> Pose {
        Pose { pos, quat: [1.0, 0.0, 0.0, 0.0] }
    }
    /// `self ∘ child`: the child frame, given in `self`, expressed in `self`'s parent.
    pub fn then(&self, child: &Pose) -> Pose {
        let d = rotate(&self.quat, &child.pos);
        Pose { pos: [self.pos[0] + d[0], self.pos[1] + d[1], self.pos[2] + d[2]], quat: mul(&self.quat, &child.quat) }
    }
    /// As a treedyn transform (rotation matrix of the quaternion).
    pub fn transform(&self) -> Transform {
        Transform::new(matrix(&self.quat), Vec3(self.pos))
    }
}

/// `v / |v|` in place, returning `|v|`: left as it is when the norm is within [`EPS`] of 1, and
/// zero (untouched) when `|v|² < EPS` (MuJoCo's normalisation).
pub(crate) fn normalize<const N: usize>(v: &mut [f64; N]) -> f64 {
    let n2: f64 = v.iter().map(|x| x * x).sum();
    if n2 < EPS {
        return 0.0;
    }
    let n = n2.sqrt();
    if (n - 1.0).abs() > EPS {
        v.iter_mut().for_each(|x| *x /= n);
    }
    n
}

/// Hamilton product `a b`, normalised.
pub(crate) fn mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let mut r = [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ];
    normalize(&mut r);
    r
}

/// The rotation matrix of a unit quaternion, as MuJoCo computes it.
pub(crate) fn matrix(q: &[f64; 4]) -> Mat3 {
    Mat3::from_unit_quaternion(q)
}

/// `R(q) v`.
pub(crate) fn rotate(q: &[f64; 4], v: &[f64; 3]) -> [f64; 3] {
    if *v == [0.0; 3] {
        return [0.0; 3];
    }
    matrix(q).mul_vec(&Vec3(*v)).0
}

/// The quaternion of a rotation by `angle` (rad) about the unit `axis`.
pub(crate) fn axis_angle(axis: &[f64; 3], angle: f64) -> [f64; 4] {
    let (s, c) = (angle / 2.0).sin_cos();
    [c, s * axis[0], s * axis[1], s * axis[2]]
}

/// The quaternion of a rotation matrix whose columns are the unit axes `x`, `y`, `z`.
pub(crate) fn from_axes(x: &[f64; 3], y: &[f64; 3], z: &[f64; 3]) -> [f64; 4] {
    let m = Mat3([[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]);
    let mut q = m.to_quaternion();
    normalize(&mut q);
    q
}

/// The smallest rotation taking +z to the direction `v` (a half turn about x when `v` is −z).
pub(crate) fn z_to(v: &[f64; 3]) -> [f64; 4] {
    let mut axis = [-v[1], v[0], 0.0]; // z × v
    let s = normalize(&mut axis);
    if s < 1e-10 {
        axis = [1.0, 0.0, 0.0];
    }
    let angle = s.atan2(v[2]);
    axis_angle(&axis, angle)
}

/// One of MJCF's alternatives to `quat`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Alternative {
    /// Axis (any length) and angle (compiler angle units).
    AxisAngle([f64; 4]),
    /// The frame's x and y axes (y orthogonalised against x).
    XyAxes([f64; 6]),
    /// The frame's z axis; the smallest rotation taking +z there.
    ZAxis([f64; 3]),
    /// Three angles (compiler angle units) about the axes of the compiler's `eulerseq`.
    Euler([f64; 3]),
}

impl Alternative {
    /// The unit quaternion; `degree` says whether angles are in degrees, `seq` is the Euler
    /// sequence (lowercase: axes moving with the frame, uppercase: fixed axes). `Err` names what
    /// is degenerate.
    pub fn quaternion(&self, degree: bool, seq: &[u8; 3]) -> std::result::Result<[f64; 4], String> {
        let to_rad = |a: f64| if degree { a / 180.0 * std::f64::consts::PI } else { a };
        match *self {
            Alternative::AxisAngle(a) => {
                let mut axis = [a[0], a[1], a[2]];
                if normalize(&mut axis) < EPS {
                    return Err("axisangle has a zero axis".into());
                }
                Ok(axis_angle(&axis, to_rad(a[3])))
            }
            Alternative::XyAxes(a) => {
                let mut x = [a[0], a[1], a[2]];
                if normalize(&mut x) < EPS {
                    return Err("xyaxes has a zero x axis".into());
                }
                let mut y = [a[3], a[4], a[5]];
                let d = x[0] * y[0] + x[1] * y[1] + x[2] * y[2];
                for k in 0..3 {
                    y[k] -= x[k] * d;
                }
                if normalize(&mut y) < EPS {
                    return Err("xyaxes has a y axis parallel to its x axis (or zero)".into());
                }
                let mut z = [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]];
                if normalize(&mut z) < EPS {
                    return Err("xyaxes gives a zero z axis".into());
                }
                Ok(from_axes(&x, &y, &z))
            }
            Alternative::ZAxis(a) => {
                let mut z = a;
                if normalize(&mut z) < EPS {
                    return Err("zaxis is the zero vector".into());
                }
                Ok(z_to(&z))
            }
            Alternative::Euler(a) => {
                let mut q = [1.0, 0.0, 0.0, 0.0];
                for i in 0..3 {
                    let axis = match seq[i].to_ascii_lowercase() {
                        b'x' => [1.0, 0.0, 0.0],
                        b'y' => [0.0, 1.0, 0.0],
                        _ => [0.0, 0.0, 1.0],
                    };
                    let r = axis_angle(&axis, to_rad(a[i]));
                    // moving axes post-multiply, fixed axes pre-multiply
                    q = if seq[i].is_ascii_lowercase() { mul(&q, &r) } else { mul(&r, &q) };
                }
                normalize(&mut q);
                Ok(q)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Mat3, b: &Mat3) -> bool {
        a.0.iter().flatten().zip(b.0.iter().flatten()).all(|(x, y)| (x - y).abs() < 1e-14)
    }

    #[test]
    fn euler_sequences_are_intrinsic_in_lowercase_and_extrinsic_in_uppercase() {
        let (a, b, c) = (0.3, -0.7, 1.1);
        let rx = |t: f64| Mat3::from_axis_angle(&Vec3::new(1.0, 0.0, 0.0), t);
        let ry = |t: f64| Mat3::from_axis_angle(&Vec3::new(0.0, 1.0, 0.0), t);
        let rz = |t: f64| Mat3::from_axis_angle(&Vec3::new(0.0, 0.0, 1.0), t);
        let e = Alternative::Euler([a, b, c]);
        // intrinsic x-y-z: R = Rx(a) Ry(b) Rz(c)
        let q = e.quaternion(false, b"xyz").unwrap();
        assert!(close(&matrix(&q), &rx(a).mul_mat(&ry(b)).mul_mat(&rz(c))));
        // extrinsic X-Y-Z (URDF rpy): R = Rz(c) Ry(b) Rx(a)
        let q = e.quaternion(false, b"XYZ").unwrap();
        assert!(close(&matrix(&q), &Mat3::from_rpy(a, b, c)));
        // mixed zyx vs ZYX, in degrees
        let d = Alternative::Euler([a.to_degrees(), b.to_degrees(), c.to_degrees()]);
        let q = d.quaternion(true, b"zYx").unwrap();
        assert!(close(&matrix(&q), &ry(b).mul_mat(&rz(a)).mul_mat(&rx(c))));
    }

    #[test]
    fn axisangle_xyaxes_and_zaxis_give_their_rotations() {
        let axis = Vec3::new(1.0, 2.0, -2.0);
        let unit = axis * (1.0 / 3.0);
        let q = Alternative::AxisAngle([1.0, 2.0, -2.0, 30.0]).quaternion(true, b"xyz").unwrap();
        assert!(close(&matrix(&q), &Mat3::from_axis_angle(&unit, 30f64.to_radians())));
        // x along (0, 1, 0), y given off-orthogonal: y is orthogonalised, z = x × y
        let q = Alternative::XyAxes([0.0, 2.0, 0.0, -1.0, 5.0, 0.0]).quaternion(false, b"xyz").unwrap();
        let r = matrix(&q);
        assert!(close(&r, &Mat3([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])), "{r:?}");
        // zaxis: the column z of R is the unit direction, and the rotation is the smallest one
        let q = Alternative::ZAxis([1.0, 0.0, 1.0]).quaternion(false, b"xyz").unwrap();
        let r = matrix(&q);
        let h = 0.5f64.sqrt();
        assert!(close(&r, &Mat3::from_axis_angle(&Vec3::new(0.0, 1.0, 0.0), std::f64::consts::FRAC_PI_4)));
        assert!((r.col(2).0[0] - h).abs() < 1e-15 && (r.col(2).0[2] - h).abs() < 1e-15);
        // −z: a half turn about x
        let q = Alternative::ZAxis([0.0, 0.0, -3.0]).quaternion(false, b"xyz").unwrap();
        assert!(close(&matrix(&q), &Mat3([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])));
        assert!(Alternative::ZAxis([0.0; 3]).quaternion(false, b"xyz").is_err());
        assert!(Alternative::XyAxes([1.0, 0.0, 0.0, 2.0, 0.0, 0.0]).quaternion(false, b"xyz").is_err());
    }

    #[test]
    fn composing_poses_is_composing_transforms() {
        let a = Pose { pos: [0.1, -0.2, 0.3], quat: axis_angle(&[0.0, 0.6, 0.8], 0.9) };
        let b = Pose { pos: [1.0, 2.0, -0.5], quat: axis_angle(&[1.0, 0.0, 0.0], -0.4) };
        let ab = a.then(&b).transform();
        let want = a.transform().compose(&b.transform());
        assert!(close(&ab.rot, &want.rot));
        assert!((ab.trans - want.trans).norm() < 1e-14);
    }
}
