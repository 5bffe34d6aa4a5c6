//! Spatial algebra: 3-vectors, rotations, twists, wrenches, rigid transforms and inertias.
//!
//! Conventions (see `docs/conventions.md`):
//! - spatial vectors are stacked **[angular; linear]**: a [`Motion`] is `[ω; v]`, a [`Force`] is
//!   `[n; f]`, where `v` is the velocity of the point at the frame origin and `n` the moment about it;
//! - a [`Transform`] `aMb` is the placement of frame *b* in frame *a*: rotation `R` (columns are
//!   b's axes in a) and translation `p` (b's origin in a). [`Transform::act_motion`] maps b-coordinates
//!   to a-coordinates, [`Transform::inv_act_motion`] the other way (Featherstone's `aXb` and `bXa`);
//! - an [`Inertia`] is stored as (mass `m`, first moment `h = m c`, rotational inertia about the
//!   frame origin `I_o`), so that `I v = [I_o ω + h × v; m v − h × ω]` costs a handful of flops.
//!
//! No 6×6 matrix is formed by these operations; [`Mat6`] exists only for the few algorithms that
//! genuinely need a dense spatial matrix (the Coriolis matrix) and for tests.

use std::ops::{Add, AddAssign, Index, IndexMut, Mul, Neg, Sub, SubAssign};

/// A 3-vector of `f64`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec3(pub [f64; 3]);

impl Vec3 {
    /// The zero vector.
    pub const ZERO: Vec3 = Vec3([0.0; 3]);
    /// Builds a vector from its components.
    #[inline(always)]
    pub const fn new(x: f64, y: f64, z: f64) -> Self {
        Vec3([x, y, z])
    }
    /// Dot product.
    #[inline(always)]
    pub fn dot(&self, o: &Vec3) -> f64 {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    /// Cross product `self × o`.
    #[inline(always)]
    pub fn cross(&self, o: &Vec3) -> Vec3 {
        let a = &self.0;
        let b = &o.0;
        Vec3([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
    }
    /// Euclidean norm.
    #[inline]
    pub fn norm(&self) -> f64 {
        self.dot(self).sqrt()
    }
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|x| x.is_finite())
    }
    /// The skew matrix `[self]×` with `[a]× b = a × b`.
    pub fn skew(&self) -> Mat3 {
        let [x, y, z] = self.0;
        Mat3([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    }
    /// Outer product `self oᵀ`.
    pub fn outer(&self, o: &Vec3) -> Mat3 {
        let mut m = [[0.0; 3]; 3];
        for (i, row) in m.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = self.0[i] * o.0[j];
            }
        }
        Mat3(m)
    }
}

impl Index<usize> for Vec3 {
    type Output = f64;
    #[inline(always)]
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}
impl IndexMut<usize> for Vec3 {
    #[inline(always)]
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.0[i]
    }
}
impl Add for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn add(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
}
impl AddAssign for Vec3 {
    #[inline(always)]
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
}
impl SubAssign for Vec3 {
    #[inline(always)]
    fn sub_assign(&mut self, o: Vec3) {
        *self = *self - o;
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn neg(self) -> Vec3 {
        Vec3([-self.0[0], -self.0[1], -self.0[2]])
    }
}
impl Mul<f64> for Vec3 {
    type Output = Vec3;
    #[inline(always)]
    fn mul(self, s: f64) -> Vec3 {
        Vec3([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
}

/// A 3×3 matrix, row-major.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Mat3(pub [[f64; 3]; 3]);

impl Mat3 {
    /// The identity.
    pub const IDENTITY: Mat3 = Mat3([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
    /// The zero matrix.
    pub const ZERO: Mat3 = Mat3([[0.0; 3]; 3]);

    /// `s · I`.
    pub fn diag(s: f64) -> Mat3 {
        Mat3([[s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s]])
    }
    /// Transpose.
    #[inline(always)]
    pub fn transpose(&self) -> Mat3 {
        let m = &self.0;
        Mat3([[m[0][0], m[1][0], m[2][0]], [m[0][1], m[1][1], m[2][1]], [m[0][2], m[1][2], m[2][2]]])
    }
    /// `self · v`.
    #[inline(always)]
    pub fn mul_vec(&self, v: &Vec3) -> Vec3 {
        let m = &self.0;
        let v = &v.0;
        Vec3([
            m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
        ])
    }
    /// `selfᵀ · v`.
    #[inline(always)]
    pub fn tr_mul_vec(&self, v: &Vec3) -> Vec3 {
        let m = &self.0;
        let v = &v.0;
        Vec3([
            m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
        ])
    }
    /// Matrix product `self · o`.
    #[inline]
    pub fn mul_mat(&self, o: &Mat3) -> Mat3 {
        let mut r = [[0.0; 3]; 3];
        for (i, row) in r.iter_mut().enumerate() {
            for (j, e) in row.iter_mut().enumerate() {
                *e = self.0[i][0] * o.0[0][j] + self.0[i][1] * o.0[1][j] + self.0[i][2] * o.0[2][j];
            }
        }
        Mat3(r)
    }
    /// `self · oᵀ`.
    #[inline]
    pub fn mul_mat_tr(&self, o: &Mat3) -> Mat3 {
        self.mul_mat(&o.transpose())
    }
    /// `R · self · Rᵀ` (rotates a tensor into another frame).
    #[inline]
    pub fn rotate(&self, r: &Mat3) -> Mat3 {
        r.mul_mat(self).mul_mat_tr(r)
    }
    /// `R · self · Rᵀ` for a symmetric `self`: only the upper triangle is computed, then mirrored.
    #[inline]
    pub fn rotate_symmetric(&self, r: &Mat3) -> Mat3 {
        let t = r.mul_mat(self);
        let (t, r) = (&t.0, &r.0);
        let e = |i: usize, j: usize| t[i][0] * r[j][0] + t[i][1] * r[j][1] + t[i][2] * r[j][2];
        let (a00, a01, a02, a11, a12, a22) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
        Mat3([[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]])
    }
    /// The coordinate axis a (0, 1, 2 for x, y, z) of a rotation about it, written exactly in the
    /// form that [`RotationKind`]'s rotations about an axis read: row and column a are the unit
    /// vector `e_a` and, in the plane (I, J) of a, `R[I][I] = R[J][J]` and `R[J][I] = −R[I][J]`.
    /// `None` for any other matrix, and for the identity.
    pub fn coordinate_axis(&self) -> Option<usize> {
        if *self == Mat3::IDENTITY {
            return None;
        }
        let r = &self.0;
        (0..3).find(|&a| {
            let (i, j) = ((a + 1) % 3, (a + 2) % 3);
            let unit = |k: usize| if k == a { 1.0 } else { 0.0 };
            (0..3).all(|k| r[a][k] == unit(k) && r[k][a] == unit(k)) && r[i][i] == r[j][j] && r[j][i] == -r[i][j]
        })
    }
    /// Trace.
    pub fn trace(&self) -> f64 {
        self.0[0][0] + self.0[1][1] + self.0[2][2]
    }
    /// Column `j`.
    pub fn col(&self, j: usize) -> Vec3 {
        Vec3([self.0[0][j], self.0[1][j], self.0[2][j]])
    }
    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().flatten().all(|x| x.is_finite())
    }
    /// Rotation from roll-pitch-yaw (URDF: `R = Rz(yaw) Ry(pitch) Rx(roll)`).
    pub fn from_rpy(roll: f64, pitch: f64, yaw: f64) -> Mat3 {
        let (sr, cr) = roll.sin_cos();
        let (sp, cp) = pitch.sin_cos();
        let (sy, cy) = yaw.sin_cos();
        Mat3([
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ])
    }
    /// Rotation of angle `angle` about the unit axis `axis` (Rodrigues).
    pub fn from_axis_angle(axis: &Vec3, angle: f64) -> Mat3 {
        let (s, c) = angle.sin_cos();
        Mat3::from_axis_sin_cos(axis, s, c)
    }
    /// Rotation about the unit axis `axis` by the angle of sine `s` and cosine `c` (Rodrigues).
    pub fn from_axis_sin_cos(axis: &Vec3, s: f64, c: f64) -> Mat3 {
        let t = 1.0 - c;
        let [x, y, z] = axis.0;
        Mat3([
            [t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c],
        ])
    }
    /// Rotation matrix of the quaternion (w, x, y, z); a non-unit quaternion gives the rotation of
    /// its normalised version (the caller ensures it is not zero).
    pub fn from_quaternion(w: f64, x: f64, y: f64, z: f64) -> Mat3 {
        let s = 2.0 / (w * w + x * x + y * y + z * z);
        Mat3([
            [1.0 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)],
            [s * (x * y + w * z), 1.0 - s * (x * x + z * z), s * (y * z - w * x)],
            [s * (x * z - w * y), s * (y * z + w * x), 1.0 - s * (x * x + y * y)],
        ])
    }
    /// The rotation of a unit quaternion `[w, x, y, z]` as MuJoCo's `quat2mat` computes it:
    /// without normalising (the products of the entries, not `1 − 2(y² + z²)`), and exactly the
    /// identity for `[1, 0, 0, 0]`. The MJCF and mesh readers use it, so that their frames have
    /// MuJoCo's bits.
    pub fn from_unit_quaternion(q: &[f64; 4]) -> Mat3 {
        if *q == [1.0, 0.0, 0.0, 0.0] {
            return Mat3::IDENTITY;
        }
        let [w, x, y, z] = *q;
        Mat3([
            [w * w + x * x - y * y - z * z, 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)],
            [2.0 * (x * y + w * z), w * w - x * x + y * y - z * z, 2.0 * (y * z - w * x)],
            [2.0 * (x * z - w * y), 2.0 * (y * z + w * x), w * w - x * x - y * y + z * z],
        ])
    }
    /// Unit quaternion (w, x, y, z) with w ≥ 0 of a rotation matrix (Shepperd's method).
    pub fn to_quaternion(&self) -> [f64; 4] {
        let m = &self.0;
        let tr = self.trace();
        let q = if tr > m[0][0].max(m[1][1]).max(m[2][2]) {
            let s = (1.0 + tr).sqrt() * 2.0;
            [0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s]
        } else if m[0][0] >= m[1][1] && m[0][0] >= m[2][2] {
            let s = (1.0 + m[0][0] - m[1][1] - m[2][2]).sqrt() * 2.0;
            [(m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s]
        } else if m[1][1] >= m[2][2] {
            let s = (1.0 + m[1][1] - m[0][0] - m[2][2]).sqrt() * 2.0;
            [(m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s]
        } else {
            let s = (1.0 + m[2][2] - m[0][0] - m[1][1]).sqrt() * 2.0;
            [(m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s]
        };
        let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
        let sgn = if q[0] < 0.0 { -1.0 } else { 1.0 };
        [sgn * q[0] / n, sgn * q[1] / n, sgn * q[2] / n, sgn * q[3] / n]
    }
    /// Symmetric eigenvalues, ascending (Jacobi iterations; for validation, not hot loops).
    pub fn symmetric_eigenvalues(&self) -> [f64; 3] {
        let mut a = self.0;
        for _ in 0..50 {
            let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
            if off < 1e-300 {
                break;
            }
            for (p, q) in [(0usize, 1usize), (0, 2), (1, 2)] {
                if a[p][q].abs() < 1e-300 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                let mut b = a;
                for k in 0..3 {
                    b[k][p] = c * a[k][p] - s * a[k][q];
                    b[k][q] = s * a[k][p] + c * a[k][q];
                }
                let b2 = b;
                for k in 0..3 {
                    b[p][k] = c * b2[p][k] - s * b2[q][k];
                    b[q][k] = s * b2[p][k] + c * b2[q][k];
                }
                a = b;
            }
        }
        let mut e = [a[0][0], a[1][1], a[2][2]];
        e.sort_by(|x, y| x.partial_cmp(y).unwrap_or(std::cmp::Ordering::Equal));
        e
    }
}

impl Add for Mat3 {
    type Output = Mat3;
    fn add(self, o: Mat3) -> Mat3 {
        let mut r = self.0;
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] += o.0[i][j];
            }
        }
        Mat3(r)
    }
}
impl Sub for Mat3 {
    type Output = Mat3;
    fn sub(self, o: Mat3) -> Mat3 {
        let mut r = self.0;
        for i in 0..3 {
            for j in 0..3 {
                r[i][j] -= o.0[i][j];
            }
        }
        Mat3(r)
    }
}
impl Mul<f64> for Mat3 {
    type Output = Mat3;
    fn mul(self, s: f64) -> Mat3 {
        let mut r = self.0;
        r.iter_mut().flatten().for_each(|x| *x *= s);
        Mat3(r)
    }
}

/// The structure of a rotation, known ahead for the transforms `X_up` of a joint: cheap special
/// cases of the general 3×3 products.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RotationKind {
    /// Any rotation.
    General,
    /// The identity (a pure translation).
    Identity,
    /// A rotation about the x axis.
    AboutX,
    /// A rotation about the y axis.
    AboutY,
    /// A rotation about the z axis.
    AboutZ,
}

/// `R v` (or `Rᵀ v` when `T`) for R a rotation in the coordinate plane (I, J):
/// `R[I][I] = R[J][J] = c`, `R[J][I] = s = −R[I][J]`.
#[inline(always)]
pub(crate) fn plane_apply<const I: usize, const J: usize, const T: bool>(r: &Mat3, v: &Vec3) -> Vec3 {
    let (c, s) = (r.0[I][I], if T { -r.0[J][I] } else { r.0[J][I] });
    let mut o = *v;
    o.0[I] = c * v.0[I] - s * v.0[J];
    o.0[J] = s * v.0[I] + c * v.0[J];
    o
}

/// `R M Rᵀ` for R a rotation in the coordinate plane (I, J) and M symmetric: the entries of
/// [`plane_conjugate`] on and above the diagonal (the same operations), mirrored below it.
#[inline(always)]
fn plane_conjugate_symmetric<const I: usize, const J: usize>(r: &Mat3, m: &Mat3) -> Mat3 {
    let (c, s) = (r.0[I][I], r.0[J][I]);
    let k = 3 - I - J;
    let m = &m.0;
    let (a, b, d) = (m[I][I], m[I][J], m[J][J]);
    // the plane's entries of the rows of R M, then R M Rᵀ from them
    let (u, w) = (c * a - s * b, c * b - s * d);
    let (x, y) = (s * a + c * b, s * b + c * d);
    let mut t = *m;
    t[I][I] = c * u - s * w;
    t[I][J] = s * u + c * w;
    t[J][I] = t[I][J];
    t[J][J] = s * x + c * y;
    t[I][k] = c * m[I][k] - s * m[J][k];
    t[J][k] = s * m[I][k] + c * m[J][k];
    t[k][I] = t[I][k];
    t[k][J] = t[J][k];
    Mat3(t)
}

/// `R M Rᵀ` for R a rotation in the coordinate plane (I, J).
#[inline(always)]
fn plane_conjugate<const I: usize, const J: usize>(r: &Mat3, m: &Mat3) -> Mat3 {
    let (c, s) = (r.0[I][I], r.0[J][I]);
    let mut t = m.0;
    for k in 0..3 {
        let (a, b) = (t[I][k], t[J][k]);
        t[I][k] = c * a - s * b;
        t[J][k] = s * a + c * b;
    }
    for row in t.iter_mut() {
        let (a, b) = (row[I], row[J]);
        row[I] = c * a - s * b;
        row[J] = s * a + c * b;
    }
    Mat3(t)
}

impl RotationKind {
    /// `R v` with R of this kind.
    #[inline(always)]
    pub fn apply(self, r: &Mat3, v: &Vec3) -> Vec3 {
        match self {
            RotationKind::General => r.mul_vec(v),
            RotationKind::Identity => *v,
            RotationKind::AboutX => plane_apply::<1, 2, false>(r, v),
            RotationKind::AboutY => plane_apply::<2, 0, false>(r, v),
            RotationKind::AboutZ => plane_apply::<0, 1, false>(r, v),
        }
    }
    /// `Rᵀ v` with R of this kind.
    #[inline(always)]
    pub fn apply_transpose(self, r: &Mat3, v: &Vec3) -> Vec3 {
        match self {
            RotationKind::General => r.tr_mul_vec(v),
            RotationKind::Identity => *v,
            RotationKind::AboutX => plane_apply::<1, 2, true>(r, v),
            RotationKind::AboutY => plane_apply::<2, 0, true>(r, v),
            RotationKind::AboutZ => plane_apply::<0, 1, true>(r, v),
        }
    }
    /// `R M Rᵀ` with R of this kind (`symmetric`: M is, which all but the identity exploit).
    #[inline(always)]
    pub fn conjugate(self, r: &Mat3, m: &Mat3, symmetric: bool) -> Mat3 {
        match self {
            RotationKind::General if symmetric => m.rotate_symmetric(r),
            RotationKind::General => m.rotate(r),
            RotationKind::Identity => *m,
            RotationKind::AboutX if symmetric => plane_conjugate_symmetric::<1, 2>(r, m),
            RotationKind::AboutY if symmetric => plane_conjugate_symmetric::<2, 0>(r, m),
            RotationKind::AboutZ if symmetric => plane_conjugate_symmetric::<0, 1>(r, m),
            RotationKind::AboutX => plane_conjugate::<1, 2>(r, m),
            RotationKind::AboutY => plane_conjugate::<2, 0>(r, m),
            RotationKind::AboutZ => plane_conjugate::<0, 1>(r, m),
        }
    }
}

/// A spatial motion vector (twist or spatial acceleration), `[ω; v]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    /// Angular part ω.
    pub w: Vec3,
    /// Linear part v: velocity of the point at the frame origin.
    pub v: Vec3,
}

/// A spatial force vector (wrench), `[n; f]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    /// Moment about the frame origin.
    pub n: Vec3,
    /// Force.
    pub f: Vec3,
}

impl Motion {
    /// The zero motion.
    pub const ZERO: Motion = Motion { w: Vec3::ZERO, v: Vec3::ZERO };
    /// From the 6 numbers `[ωx, ωy, ωz, vx, vy, vz]`.
    pub fn from_slice(s: &[f64]) -> Motion {
        Motion { w: Vec3([s[0], s[1], s[2]]), v: Vec3([s[3], s[4], s[5]]) }
    }
    /// The 6 numbers `[ω; v]`.
    pub fn to_array(&self) -> [f64; 6] {
        [self.w[0], self.w[1], self.w[2], self.v[0], self.v[1], self.v[2]]
    }
    /// Motion cross product `self × m = [ω×ω₂; ω×v₂ + v×ω₂]`.
    #[inline(always)]
    pub fn cross(&self, m: &Motion) -> Motion {
        Motion { w: self.w.cross(&m.w), v: self.w.cross(&m.v) + self.v.cross(&m.w) }
    }
    /// Force cross product `self ×* f = [ω×n + v×f; ω×f]`.
    #[inline(always)]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force { n: self.w.cross(&f.n) + self.v.cross(&f.f), f: self.w.cross(&f.f) }
    }
    /// Power pairing `⟨self, f⟩ = ω·n + v·f`.
    #[inline(always)]
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.w.is_finite() && self.v.is_finite()
    }
}

impl Force {
    /// The zero force.
    pub const ZERO: Force = Force { n: Vec3::ZERO, f: Vec3::ZERO };
    /// From the 6 numbers `[nx, ny, nz, fx, fy, fz]`.
    pub fn from_slice(s: &[f64]) -> Force {
        Force { n: Vec3([s[0], s[1], s[2]]), f: Vec3([s[3], s[4], s[5]]) }
    }
    /// The 6 numbers `[n; f]`.
    pub fn to_array(&self) -> [f64; 6] {
        [self.n[0], self.n[1], self.n[2], self.f[0], self.f[1], self.f[2]]
    }
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.n.is_finite() && self.f.is_finite()
    }
}

macro_rules! spatial_ops {
    ($t:ident, $a:ident, $b:ident) => {
        impl Add for $t {
            type Output = $t;
            #[inline(always)]
            fn add(self, o: $t) -> $t {
                $t { $a: self.$a + o.$a, $b: self.$b + o.$b }
            }
        }
        impl AddAssign for $t {
            #[inline(always)]
            fn add_assign(&mut self, o: $t) {
                self.$a += o.$a;
                self.$b += o.$b;
            }
        }
        impl Sub for $t {
            type Output = $t;
            #[inline(always)]
            fn sub(self, o: $t) -> $t {
                $t { $a: self.$a - o.$a, $b: self.$b - o.$b }
            }
        }
        impl SubAssign for $t {
            #[inline(always)]
            fn sub_assign(&mut self, o: $t) {
                self.$a -= o.$a;
                self.$b -= o.$b;
            }
        }
        impl Neg for $t {
            type Output = $t;
            #[inline(always)]
            fn neg(self) -> $t {
                $t { $a: -self.$a, $b: -self.$b }
            }
        }
        impl Mul<f64> for $t {
            type Output = $t;
            #[inline(always)]
            fn mul(self, s: f64) -> $t {
                $t { $a: self.$a * s, $b: self.$b * s }
            }
        }
    };
}
spatial_ops!(Motion, w, v);
spatial_ops!(Force, n, f);

/// A rigid transform `aMb`: the placement of frame b in frame a.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Rotation: columns are b's axes expressed in a.
    pub rot: Mat3,
    /// Translation: b's origin expressed in a.
    pub trans: Vec3,
}

impl Default for Transform {
    fn default() -> Self {
        Transform::IDENTITY
    }
}

impl Transform {
    /// The identity placement.
    pub const IDENTITY: Transform = Transform { rot: Mat3::IDENTITY, trans: Vec3::ZERO };

    /// From a rotation and a translation.
    pub fn new(rot: Mat3, trans: Vec3) -> Self {
        Transform { rot, trans }
    }
    /// A pure translation.
    pub fn from_translation(trans: Vec3) -> Self {
        Transform { rot: Mat3::IDENTITY, trans }
    }
    /// URDF `<origin xyz rpy>`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Transform { rot: Mat3::from_rpy(rpy[0], rpy[1], rpy[2]), trans: Vec3(xyz) }
    }
    /// Composition `aMb · bMc = aMc`.
    #[inline]
    pub fn compose(&self, o: &Transform) -> Transform {
        Transform { rot: self.rot.mul_mat(&o.rot), trans: self.trans + self.rot.mul_vec(&o.trans) }
    }
    /// Inverse `bMa`.
    #[inline]
    pub fn inverse(&self) -> Transform {
        let rt = self.rot.transpose();
        Transform { rot: rt, trans: -rt.mul_vec(&self.trans) }
    }
    /// `aMb⁻¹ · aMc = bMc`.
    #[inline]
    pub fn inv_compose(&self, o: &Transform) -> Transform {
        Transform {
            rot: self.rot.transpose().mul_mat(&o.rot),
            trans: self.rot.tr_mul_vec(&(o.trans - self.trans)),
        }
    }
    /// `aMc · bMc⁻¹ = aMb`.
    #[inline]
    pub fn compose_inverse(&self, o: &Transform) -> Transform {
        let rot = self.rot.mul_mat_tr(&o.rot);
        Transform { trans: self.trans - rot.mul_vec(&o.trans), rot }
    }
    /// Maps a point from b-coordinates to a-coordinates.
    #[inline]
    pub fn act_point(&self, p: &Vec3) -> Vec3 {
        self.trans + self.rot.mul_vec(p)
    }
    /// Maps a motion from b-coordinates to a-coordinates (`aXb m`).
    #[inline(always)]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rot.mul_vec(&m.w);
        Motion { w, v: self.rot.mul_vec(&m.v) + self.trans.cross(&w) }
    }
    /// [`Transform::inv_act_motion`] for a rotation of known kind.
    #[inline(always)]
    pub fn inv_act_motion_kind(&self, m: &Motion, k: RotationKind) -> Motion {
        Motion {
            w: k.apply_transpose(&self.rot, &m.w),
            v: k.apply_transpose(&self.rot, &(m.v - self.trans.cross(&m.w))),
        }
    }
    /// [`Transform::act_force`] for a rotation of known kind.
    #[inline(always)]
    pub fn act_force_kind(&self, f: &Force, k: RotationKind) -> Force {
        let ff = k.apply(&self.rot, &f.f);
        Force { n: k.apply(&self.rot, &f.n) + self.trans.cross(&ff), f: ff }
    }
    /// Maps a motion from a-coordinates to b-coordinates (`bXa m`).
    #[inline(always)]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion { w: self.rot.tr_mul_vec(&m.w), v: self.rot.tr_mul_vec(&(m.v - self.trans.cross(&m.w))) }
    }
    /// Maps a force from b-coordinates to a-coordinates (`aXb* f`).
    #[inline(always)]
    pub fn act_force(&self, f: &Force) -> Force {
        let ff = self.rot.mul_vec(&f.f);
        Force { n: self.rot.mul_vec(&f.n) + self.trans.cross(&ff), f: ff }
    }
    /// Maps a force from a-coordinates to b-coordinates (`bXa* f`).
    #[inline(always)]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force { n: self.rot.tr_mul_vec(&(f.n - self.trans.cross(&f.f))), f: self.rot.tr_mul_vec(&f.f) }
    }
    /// The 4×4 homogeneous matrix, row-major.
    pub fn to_homogeneous(&self) -> [[f64; 4]; 4] {
        let r = &self.rot.0;
        let t = &self.trans.0;
        [
            [r[0][0], r[0][1], r[0][2], t[0]],
            [r[1][0], r[1][1], r[1][2], t[1]],
            [r[2][0], r[2][1], r[2][2], t[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }
    /// The 6×6 motion transform matrix `aXb` (for tests and dense algorithms).
    pub fn motion_matrix(&self) -> Mat6 {
        let mut x = Mat6::ZERO;
        let pr = self.trans.skew().mul_mat(&self.rot);
        x.set_block(0, 0, &self.rot);
        x.set_block(3, 3, &self.rot);
        x.set_block(3, 0, &pr);
        x
    }
}

/// The SO(3) exponential: rotation matrix of the rotation vector `w`.
pub fn exp3(w: &Vec3) -> Mat3 {
    let th = w.norm();
    if th < 1e-12 {
        // second-order series
        let k = w.skew();
        return Mat3::IDENTITY + k + k.mul_mat(&k) * 0.5;
    }
    Mat3::from_axis_angle(&(*w * (1.0 / th)), th)
}

/// The SO(3) logarithm: rotation vector of a rotation matrix, angle in [0, π].
pub fn log3(r: &Mat3) -> Vec3 {
    let m = &r.0;
    let cos_t = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let vee = Vec3([m[2][1] - m[1][2], m[0][2] - m[2][0], m[1][0] - m[0][1]]);
    // the angle from both its sine (the skew part) and cosine (the trace): exact to rounding at
    // every angle, where acos of the trace alone loses half the digits near 0 and π
    let sin_t = 0.5 * vee.norm();
    let t = sin_t.atan2(cos_t);
    if t < 1e-6 {
        // sin t / t ≈ 1 - t²/6
        return vee * (0.5 / (1.0 - t * t / 6.0));
    }
    if t > std::f64::consts::PI - 0.1 {
        // near π: axis from the symmetric part, sign from the skew part (the skew part's direction
        // loses ~eps/(π − θ) as it vanishes; the symmetric part is exact to rounding above π/2)
        let mut best = 0;
        for i in 1..3 {
            if m[i][i] > m[best][best] {
                best = i;
            }
        }
        let mut axis = Vec3::ZERO;
        let d = ((m[best][best] - cos_t) / (1.0 - cos_t)).max(0.0).sqrt();
        axis[best] = d;
        for j in 0..3 {
            if j != best {
                axis[j] = (m[best][j] + m[j][best]) / (2.0 * (1.0 - cos_t) * d);
            }
        }
        if axis.dot(&vee) < 0.0 {
            axis = -axis;
        }
        let n = axis.norm();
        return axis * (t / n);
    }
    vee * (t / (2.0 * sin_t))
}

/// Left Jacobian-like matrix `V(w) = I + a [w]× + b [w]×²` of SE(3): `exp6([w; v]).trans = V(w) v`;
/// the right Jacobian of SO(3) at −w (with its series below θ = 0.1, where the closed form of
/// b = (θ − sin θ)/θ³ loses ~6 eps/θ² relative).
fn se3_v(w: &Vec3) -> Mat3 {
    so3_right_jacobian(&-*w)
}

/// The SE(3) exponential of a twist `[w; v]` (expressed in the moving frame).
pub fn exp6(m: &Motion) -> Transform {
    Transform { rot: exp3(&m.w), trans: se3_v(&m.w).mul_vec(&m.v) }
}

/// The coefficients of the SO(3) exponential's series at angle `th`: `a = (1 − cos θ)/θ²`,
/// `b = (θ − sin θ)/θ³` and their derivatives divided by θ, `a'/θ`, `b'/θ` (Taylor series below
/// θ = 0.1, where the closed forms cancel).
fn so3_coefficients(th: f64) -> (f64, f64, f64, f64) {
    if th < 0.1 {
        let t2 = th * th;
        (
            0.5 - t2 / 24.0 + t2 * t2 / 720.0 - t2 * t2 * t2 / 40320.0,
            1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362880.0,
            -1.0 / 12.0 + t2 / 180.0 - t2 * t2 / 6720.0 + t2 * t2 * t2 / 453600.0,
            -1.0 / 60.0 + t2 / 1260.0 - t2 * t2 / 60480.0 + t2 * t2 * t2 / 4989600.0,
        )
    } else {
        let (s, c) = th.sin_cos();
        let t2 = th * th;
        (
            (1.0 - c) / t2,
            (th - s) / (t2 * th),
            (th * s - 2.0 * (1.0 - c)) / (t2 * t2),
            (th * (1.0 - c) - 3.0 * (th - s)) / (t2 * t2 * th),
        )
    }
}

/// The right Jacobian of the SO(3) exponential, `Jr(w) = I − a [w]× + b [w]×²`
/// (a, b of [`exp3`]'s series): `exp3(w + δ) = exp3(w) · exp3(Jr(w) δ)` to first order in δ.
pub fn so3_right_jacobian(w: &Vec3) -> Mat3 {
    let (a, b, _, _) = so3_coefficients(w.norm());
    so3_right_jacobian_of(&w.skew(), a, b)
}

/// The inverse of [`so3_right_jacobian`], `Jr⁻¹(w) = I + ½ [w]× + c [w]×²` with
/// `c = (1 − (θ/2) cot(θ/2)) / θ²` (its Taylor series below θ = 0.1, where the closed form cancels):
/// `log3(exp3(w) · exp3(δ)) = w + Jr⁻¹(w) δ` to first order in δ. Finite for θ < 2π.
pub fn so3_right_jacobian_inv(w: &Vec3) -> Mat3 {
    let th = w.norm();
    let c = if th < 0.1 {
        let t2 = th * th;
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0 + t2 * t2 * t2 / 1209600.0
    } else {
        let h = 0.5 * th;
        (1.0 - h * h.cos() / h.sin()) / (th * th)
    };
    let k = w.skew();
    Mat3::IDENTITY + k * 0.5 + k.mul_mat(&k) * c
}

/// `I − a K + b K²` with `K = [w]×` and the series coefficients a, b of [`so3_coefficients`].
fn so3_right_jacobian_of(k: &Mat3, a: f64, b: f64) -> Mat3 {
    Mat3::IDENTITY - *k * a + k.mul_mat(k) * b
}

/// The right Jacobian of the SE(3) exponential of a twist `ξ = [w; v]` (6 × 6, rows and columns
/// `[angular; linear]`): `exp6(ξ + δ) = exp6(ξ) · exp6(Jr(ξ) δ)` to first order in δ, the
/// perturbation on the right expressed in the frame moved by `exp6(ξ)`.
///
/// `Jr = [[Jr₃(w), 0], [Rᵀ ∂(V(w) v)/∂w, Jr₃(w)]]` with `R = exp3(w)` and `V(w) v` the translation of
/// `exp6(ξ)`, where
/// `∂(V v)/∂w = −a [v]× + b((w·v) I + w vᵀ − 2 v wᵀ) + (a'/θ)(w × v) wᵀ + (b'/θ)(w × (w × v)) wᵀ`.
pub fn se3_right_jacobian(xi: &Motion) -> Mat6 {
    let (w, v) = (xi.w, xi.v);
    let th = w.norm();
    let (a, b, da, db) = so3_coefficients(th);
    let jr = so3_right_jacobian_of(&w.skew(), a, b);
    let wv = w.dot(&v);
    let wxv = w.cross(&v);
    let wxwxv = w.cross(&wxv);
    let mut d = v.skew() * (-a) + (Mat3::diag(wv) + w.outer(&v) - v.outer(&w) * 2.0) * b;
    d = d + wxv.outer(&w) * da + wxwxv.outer(&w) * db;
    let lower = exp3(&w).transpose().mul_mat(&d);
    let mut j = Mat6::ZERO;
    j.set_block(0, 0, &jr);
    j.set_block(3, 3, &jr);
    j.set_block(3, 0, &lower);
    j
}

/// The SE(3) logarithm: the twist `[w; v]` with `exp6(log6(M)) = M`.
pub fn log6(t: &Transform) -> Motion {
    let w = log3(&t.rot);
    let th = w.norm();
    let k = w.skew();
    let k2 = k.mul_mat(&k);
    // V⁻¹ = I − ½K + (1/θ²)(1 − (θ/2) cot(θ/2)) K²
    let c = if th < 1e-6 {
        1.0 / 12.0 + th * th / 720.0
    } else {
        (1.0 - (th / 2.0) / (th / 2.0).tan()) / (th * th)
    };
    let vinv = Mat3::IDENTITY - k * 0.5 + k2 * c;
    Motion { w, v: vinv.mul_vec(&t.trans) }
}

/// A rigid-body spatial inertia `(m, h = m c, I_o)`, all in one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Inertia {
    /// Mass (kg).
    pub mass: f64,
    /// First moment of mass `m c` (kg·m), `c` the centre of mass.
    pub h: Vec3,
    /// Rotational inertia about the frame origin (kg·m²), symmetric.
    pub i_o: Mat3,
}

impl Inertia {
    /// The zero inertia (a massless body).
    pub const ZERO: Inertia = Inertia { mass: 0.0, h: Vec3::ZERO, i_o: Mat3::ZERO };

    /// From mass, centre of mass `c` and rotational inertia `i_c` about the centre of mass.
    pub fn from_mass_com_inertia(mass: f64, c: Vec3, i_c: Mat3) -> Self {
        // I_o = I_c + m (|c|² 1 − c cᵀ)   (parallel-axis theorem)
        let i_o = i_c + (Mat3::diag(c.dot(&c)) - c.outer(&c)) * mass;
        Inertia { mass, h: c * mass, i_o }
    }
    /// Centre of mass (the origin when the mass is zero).
    pub fn com(&self) -> Vec3 {
        if self.mass > 0.0 {
            self.h * (1.0 / self.mass)
        } else {
            Vec3::ZERO
        }
    }
    /// Rotational inertia about the centre of mass.
    pub fn inertia_about_com(&self) -> Mat3 {
        if self.mass > 0.0 {
            let c = self.com();
            self.i_o - (Mat3::diag(c.dot(&c)) - c.outer(&c)) * self.mass
        } else {
            self.i_o
        }
    }
    /// Momentum `I m = [I_o ω + h × v; m v − h × ω]`.
    #[inline(always)]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force { n: self.i_o.mul_vec(&m.w) + self.h.cross(&m.v), f: m.v * self.mass - self.h.cross(&m.w) }
    }
    /// Column `k` of the 6×6 matrix (`self · e_k`), as a force: `[I_o e_k; −h × e_k]` for an
    /// angular unit vector, `[h × e_j; m e_j]` for a linear one.
    ///
    /// One arm per column with the entries written out: an index into the matrix at run time
    /// sends an inertia held in registers through memory (a store and a stalled reload: 12 % of
    /// `A_G`'s backward pass on panda).
    #[inline(always)]
    pub fn column(&self, k: usize) -> Force {
        let (i, h, m) = (&self.i_o.0, self.h.0, self.mass);
        let (n, f) = match k {
            0 => ([i[0][0], i[1][0], i[2][0]], [0.0, -h[2], h[1]]),
            1 => ([i[0][1], i[1][1], i[2][1]], [h[2], 0.0, -h[0]]),
            2 => ([i[0][2], i[1][2], i[2][2]], [-h[1], h[0], 0.0]),
            3 => ([0.0, h[2], -h[1]], [m, 0.0, 0.0]),
            4 => ([-h[2], 0.0, h[0]], [0.0, m, 0.0]),
            _ => ([h[1], -h[0], 0.0], [0.0, 0.0, m]),
        };
        Force { n: Vec3(n), f: Vec3(f) }
    }
    /// Kinetic energy `½ mᵀ I m`.
    pub fn kinetic_energy(&self, m: &Motion) -> f64 {
        0.5 * m.dot(&self.mul_motion(m))
    }
    /// Expresses in frame a an inertia given in frame b, with `x = aMb` (`aXb* I bXa`).
    #[inline]
    pub fn act(&self, x: &Transform) -> Inertia {
        self.act_kind(x, RotationKind::General)
    }
    /// [`Inertia::act`] for a rotation of known kind.
    #[inline]
    pub fn act_kind(&self, x: &Transform, kind: RotationKind) -> Inertia {
        self.act_kind_inlined(x, kind)
    }
    /// [`Inertia::act_kind`], always inlined: the result stays in registers for the caller (one
    /// returned through memory by an out-of-line call is stored as scalars and read back as
    /// vectors, which stalls store-to-load forwarding).
    #[inline(always)]
    pub(crate) fn act_kind_inlined(&self, x: &Transform, kind: RotationKind) -> Inertia {
        let r = &x.rot;
        let p = x.trans;
        let h = kind.apply(r, &self.h);
        let mut i_o = kind.conjugate(r, &self.i_o, true);
        // shift the origin from b's to a's: I_o' = I + (2 p·h + m|p|²) 1 − p (m p + h)ᵀ − h pᵀ
        let k = h + p * self.mass;
        let d = p.dot(&h) + p.dot(&k);
        for i in 0..3 {
            for j in i..3 {
                let s = if i == j { d } else { 0.0 } - p[i] * k[j] - h[i] * p[j];
                i_o.0[i][j] += s;
                if i != j {
                    i_o.0[j][i] += s;
                }
            }
        }
        Inertia { mass: self.mass, h: k, i_o }
    }
    /// The ten inertial parameters `[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`
    /// (kg, kg·m, kg·m²), the rotational inertia about the frame's origin (Pinocchio's
    /// `toDynamicParameters` order): the layout of [`crate::torque_regressor()`]'s columns.
    pub fn to_parameters(&self) -> [f64; 10] {
        let (h, i) = (&self.h.0, &self.i_o.0);
        [self.mass, h[0], h[1], h[2], i[0][0], i[0][1], i[1][1], i[0][2], i[1][2], i[2][2]]
    }
    /// The inertia of ten parameters in the order of [`Inertia::to_parameters`] (any values: no
    /// physical-consistency check).
    pub fn from_parameters(p: &[f64; 10]) -> Inertia {
        Inertia {
            mass: p[0],
            h: Vec3([p[1], p[2], p[3]]),
            i_o: Mat3([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]]),
        }
    }
    /// The dense 6×6 matrix (for tests and dense algorithms).
    pub fn matrix(&self) -> Mat6 {
        let mut m = Mat6::ZERO;
        let hx = self.h.skew();
        m.set_block(0, 0, &self.i_o);
        m.set_block(0, 3, &hx);
        m.set_block(3, 0, &hx.transpose());
        m.set_block(3, 3, &Mat3::diag(self.mass));
        m
    }
}

impl Add for Inertia {
    type Output = Inertia;
    fn add(self, o: Inertia) -> Inertia {
        Inertia { mass: self.mass + o.mass, h: self.h + o.h, i_o: self.i_o + o.i_o }
    }
}
impl AddAssign for Inertia {
    fn add_assign(&mut self, o: Inertia) {
        *self = *self + o;
    }
}

/// A symmetric 6×6 spatial matrix in 3×3 blocks `[[A, B], [Bᵀ, C]]` mapping motions to forces:
/// the articulated-body inertia `I^A` of Featherstone's ABA.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SymSpatial {
    /// Angular-angular block (symmetric).
    pub a: Mat3,
    /// Angular-linear block.
    pub b: Mat3,
    /// Linear-linear block (symmetric).
    pub c: Mat3,
}

impl SymSpatial {
    /// The zero matrix.
    pub const ZERO: SymSpatial = SymSpatial { a: Mat3::ZERO, b: Mat3::ZERO, c: Mat3::ZERO };

    /// From a rigid-body inertia.
    pub fn from_inertia(i: &Inertia) -> Self {
        SymSpatial { a: i.i_o, b: i.h.skew(), c: Mat3::diag(i.mass) }
    }
    /// The largest magnitude on the diagonal: the scale against which a vanishing pivot is judged.
    #[inline]
    pub fn diagonal_scale(&self) -> f64 {
        let (a, c) = (&self.a.0, &self.c.0);
        a[0][0].abs().max(a[1][1].abs()).max(a[2][2].abs()).max(c[0][0].abs()).max(c[1][1].abs()).max(c[2][2].abs())
    }
    /// `self · m`.
    #[inline(always)]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            n: self.a.mul_vec(&m.w) + self.b.mul_vec(&m.v),
            f: self.b.tr_mul_vec(&m.w) + self.c.mul_vec(&m.v),
        }
    }
    /// Subtracts the outer product `f gᵀ` (of two 6-vectors); ABA sums it over the pairs of columns
    /// of `U D⁻¹ Uᵀ`, which keeps the total symmetric.
    #[inline]
    pub fn sub_outer(&mut self, f: &Force, g: &Force) {
        // block [n; f][n'; f']ᵀ
        self.a = self.a - f.n.outer(&g.n);
        self.b = self.b - f.n.outer(&g.f);
        self.c = self.c - f.f.outer(&g.f);
    }
    /// Expresses in frame a a matrix given in frame b, with `x = aMb` (`aXb* M bXa`): rotate the
    /// blocks, then shift the reference point by `p`, with `P = [p]×`:
    /// `A = A' − B'P + P B'ᵀ − P C' P`, `B = B' + P C'`, `C = C'`, each product with P a cross product.
    #[inline]
    pub fn act(&self, x: &Transform) -> SymSpatial {
        self.act_kind(x, RotationKind::General)
    }
    /// [`SymSpatial::act`] for a rotation of known kind.
    #[inline]
    pub fn act_kind(&self, x: &Transform, kind: RotationKind) -> SymSpatial {
        let r = &x.rot;
        let p = x.trans;
        let a1 = kind.conjugate(r, &self.a, true);
        let b1 = kind.conjugate(r, &self.b, false);
        let c1 = kind.conjugate(r, &self.c, true);
        let mut bp = [[0.0; 3]; 3]; // B'P: row i is (row i of B') × p
        let mut pc = [[0.0; 3]; 3]; // PC': column j is p × (column j of C')
        for i in 0..3 {
            bp[i] = Vec3(b1.0[i]).cross(&p).0;
            let c = p.cross(&c1.col(i));
            for k in 0..3 {
                pc[k][i] = c[k];
            }
        }
        let mut a = a1;
        let mut b = b1;
        for i in 0..3 {
            let pcp = Vec3(pc[i]).cross(&p); // row i of P C' P
            for k in 0..3 {
                a.0[i][k] -= bp[i][k] + bp[k][i] + pcp[k];
                b.0[i][k] += pc[i][k];
            }
        }
        SymSpatial { a, b, c: c1 }
    }
    /// Column `k` of the 6×6 matrix (`self · e_k`), as a force.
    #[inline(always)]
    pub fn column(&self, k: usize) -> Force {
        if k < 3 {
            Force { n: self.a.col(k), f: Vec3(self.b.0[k]) }
        } else {
            Force { n: self.b.col(k - 3), f: self.c.col(k - 3) }
        }
    }

    /// The dense 6×6 matrix.
    pub fn matrix(&self) -> Mat6 {
        let mut m = Mat6::ZERO;
        m.set_block(0, 0, &self.a);
        m.set_block(0, 3, &self.b);
        m.set_block(3, 0, &self.b.transpose());
        m.set_block(3, 3, &self.c);
        m
    }
}

impl Add for SymSpatial {
    type Output = SymSpatial;
    fn add(self, o: SymSpatial) -> SymSpatial {
        SymSpatial { a: self.a + o.a, b: self.b + o.b, c: self.c + o.c }
    }
}
impl AddAssign for SymSpatial {
    fn add_assign(&mut self, o: SymSpatial) {
        *self = *self + o;
    }
}

/// A dense 6×6 matrix, row-major; used by the Coriolis matrix and by tests, never in RNEA/CRBA/ABA.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat6(pub [[f64; 6]; 6]);

impl Default for Mat6 {
    fn default() -> Self {
        Mat6::ZERO
    }
}

impl Mat6 {
    /// The zero matrix.
    pub const ZERO: Mat6 = Mat6([[0.0; 6]; 6]);
    /// Writes a 3×3 block at (r, c).
    pub fn set_block(&mut self, r: usize, c: usize, b: &Mat3) {
        for i in 0..3 {
            for j in 0..3 {
                self.0[r + i][c + j] = b.0[i][j];
            }
        }
    }
    /// Transpose.
    pub fn transpose(&self) -> Mat6 {
        let mut t = Mat6::ZERO;
        for i in 0..6 {
            for j in 0..6 {
                t.0[i][j] = self.0[j][i];
            }
        }
        t
    }
    /// Product with a 6-vector.
    pub fn mul_vec(&self, x: &[f64; 6]) -> [f64; 6] {
        let mut y = [0.0; 6];
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = (0..6).map(|j| self.0[i][j] * x[j]).sum();
        }
        y
    }
    /// Product with a motion, read as a 6-vector `[ω; v]`, giving a motion (for matrices mapping
    /// motions to motions: adjoints, exponential Jacobians).
    pub fn mul_motion_motion(&self, m: &Motion) -> Motion {
        Motion::from_slice(&self.mul_vec(&m.to_array()))
    }
    /// Product with a motion, read as a 6-vector `[ω; v]`, giving a force.
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force::from_slice(&self.mul_vec(&m.to_array()))
    }
    /// Matrix product.
    pub fn mul_mat(&self, o: &Mat6) -> Mat6 {
        let mut r = Mat6::ZERO;
        for i in 0..6 {
            for k in 0..6 {
                let a = self.0[i][k];
                if a != 0.0 {
                    for j in 0..6 {
                        r.0[i][j] += a * o.0[k][j];
                    }
                }
            }
        }
        r
    }
    /// The matrix of `m ×` (motion cross product).
    pub fn motion_cross(m: &Motion) -> Mat6 {
        let mut x = Mat6::ZERO;
        let w = m.w.skew();
        x.set_block(0, 0, &w);
        x.set_block(3, 3, &w);
        x.set_block(3, 0, &m.v.skew());
        x
    }
    /// The matrix of `m ×*` (force cross product), `−(m×)ᵀ`.
    pub fn force_cross(m: &Motion) -> Mat6 {
        let mut x = Mat6::ZERO;
        let w = m.w.skew();
        x.set_block(0, 0, &w);
        x.set_block(3, 3, &w);
        x.set_block(0, 3, &m.v.skew());
        x
    }
    /// The matrix `f ×̄*` with `(f ×̄*) m = m ×* f`.
    pub fn force_cross_bar(f: &Force) -> Mat6 {
        let mut x = Mat6::ZERO;
        let n = f.n.skew() * -1.0;
        let ff = f.f.skew() * -1.0;
        x.set_block(0, 0, &n);
        x.set_block(0, 3, &ff);
        x.set_block(3, 0, &ff);
        x
    }
}

impl Add for Mat6 {
    type Output = Mat6;
    fn add(self, o: Mat6) -> Mat6 {
        let mut r = self;
        for i in 0..6 {
            for j in 0..6 {
                r.0[i][j] += o.0[i][j];
            }
        }
        r
    }
}
impl AddAssign for Mat6 {
    fn add_assign(&mut self, o: Mat6) {
        *self = *self + o;
    }
}
impl Mul<f64> for Mat6 {
    type Output = Mat6;
    fn mul(self, s: f64) -> Mat6 {
        let mut r = self;
        r.0.iter_mut().flatten().for_each(|x| *x *= s);
        r
    }
}
