//! Mass properties of geoms as MuJoCo's compiler computes them, and a body's inertia from its
//! geoms: one geom is copied, several are summed about their common centre of mass
//! (parallel-axis rule) and diagonalised.
//!
//! Each primitive has a solid form (uniform density) and, with `shellinertia`, a thin shell of
//! uniform surface density; `mass` overrides `density × volume` (or area). Every moment here is
//! about the geom's centre along its own axes (its z axis is the axis of a capsule or cylinder):
//! - sphere (r): V = 4/3 π r³, I = 2/5 m r² (shell: A = 4π r², I = 2/3 m r²);
//! - box (half sizes a, b, c): V = 8abc, I_x = m (b² + c²)/3 (shell: the six faces as plates);
//! - cylinder (r, half length h): V = 2π r² h, I_x = m (3r² + 4h²)/12, I_z = m r²/2 (shell: the
//!   side as a tube and two disks);
//! - ellipsoid (a, b, c): V = 4/3 π abc, I_x = m (b² + c²)/5 (shell: the difference of two
//!   solids 1e-6 apart, as MuJoCo approximates it; area by Thomsen's formula);
//! - capsule (r, half length h): a cylinder and two hemispheres, the hemispheres' moment about
//!   the centre written as MuJoCo writes it (`m_s L (3r + 2L)/8` with L = 2h, which is the exact
//!   `m_s (h² + 3hr/4)`) so that the results agree with MuJoCo to the last bits (shell: the tube
//!   and a spherical shell split at the tube's ends).

use super::pose::{self, EPS};
use crate::spatial::{Mat3, Vec3};

/// A geom shape with its size (MJCF `size` after `fromto`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Shape {
    /// Radius.
    Sphere(f64),
    /// Radius, half length.
    Capsule(f64, f64),
    /// Radius, half length.
    Cylinder(f64, f64),
    /// Semi-axes.
    Ellipsoid([f64; 3]),
    /// Half sizes.
    Box([f64; 3]),
}

use std::f64::consts::PI;

impl Shape {
    /// The volume, or with `shell` the surface area.
    pub fn volume(&self, shell: bool) -> f64 {
        match *self {
            Shape::Sphere(r) => {
                if shell {
                    4.0 * PI * r * r
                } else {
                    4.0 * PI * r * r * r / 3.0
                }
            }
            Shape::Capsule(r, h) => {
                let l = 2.0 * h;
                if shell {
                    4.0 * PI * r * r + 2.0 * PI * r * l
                } else {
                    PI * (r * r * l + 4.0 * r * r * r / 3.0)
                }
            }
            Shape::Cylinder(r, h) => {
                let l = 2.0 * h;
                if shell {
                    2.0 * PI * r * r + 2.0 * PI * r * l
                } else {
                    PI * r * r * l
                }
            }
            Shape::Ellipsoid(s) => {
                if shell {
                    // Thomsen's approximation of the area
                    let p = 1.6075;
                    let t = (s[0] * s[1]).powf(p) + (s[1] * s[2]).powf(p) + (s[2] * s[0]).powf(p);
                    4.0 * PI * (t / 3.0).powf(1.0 / p)
                } else {
                    4.0 * PI * s[0] * s[1] * s[2] / 3.0
                }
            }
            Shape::Box(s) => {
                if shell {
                    8.0 * (s[0] * s[1] + s[1] * s[2] + s[2] * s[0])
                } else {
                    s[0] * s[1] * s[2] * 8.0
                }
            }
        }
    }

    /// The principal moments of mass `m` about the centre, along the geom's axes.
    pub fn moments(&self, m: f64, shell: bool) -> [f64; 3] {
        match *self {
            Shape::Sphere(r) => {
                let i = if shell { 2.0 * m * r * r / 3.0 } else { 2.0 * m * r * r / 5.0 };
                [i, i, i]
            }
            Shape::Capsule(r, h) => {
                let l = 2.0 * h;
                if shell {
                    let a_sphere = 4.0 * PI * r * r;
                    let a_tube = 2.0 * PI * r * l;
                    let ms = m * a_sphere / (a_sphere + a_tube);
                    let mc = m - ms;
                    let mut ix = mc * (6.0 * r * r + l * l) / 12.0;
                    let mut iz = mc * r * r;
                    // the spherical shell split in two, each half's centre r/2 past the tube's end
                    let is = 2.0 * ms * r * r / 3.0;
                    let (com, at) = (r / 2.0, h + r / 2.0);
                    ix += is + ms * (at * at - com * com);
                    iz += is;
                    [ix, ix, iz]
                } else {
                    let ms = m * 4.0 * r / (4.0 * r + 3.0 * l);
                    let mc = m - ms;
                    let mut ix = mc * (3.0 * r * r + l * l) / 12.0;
                    let mut iz = mc * r * r / 2.0;
                    let is = 2.0 * ms * r * r / 5.0;
                    ix += is + ms * l * (3.0 * r + 2.0 * l) / 8.0;
                    iz += is;
                    [ix, ix, iz]
                }
            }
            Shape::Cylinder(r, h) => {
                let l = 2.0 * h;
                if shell {
                    let a_disk = PI * r * r;
                    let a_tube = 2.0 * PI * r * l;
                    let md = m * a_disk / (2.0 * a_disk + a_tube);
                    let mc = m - 2.0 * md;
                    let ix = mc * (6.0 * r * r + l * l) / 12.0 + 2.0 * (md * r * r / 4.0 + md * h * h);
                    let iz = mc * r * r + 2.0 * (md * r * r / 2.0);
                    [ix, ix, iz]
                } else {
                    let ix = m * (3.0 * r * r + l * l) / 12.0;
                    [ix, ix, m * r * r / 2.0]
                }
            }
            Shape::Ellipsoid(s) => {
                let solid = |m: f64, a: f64, b: f64, c: f64| [m * (b * b + c * c) / 5.0, m * (a * a + c * c) / 5.0, m * (a * a + b * b) / 5.0];
                if shell {
                    let eps = 1e-6;
                    let va = 4.0 * PI * s[0] * s[1] * s[2] / 3.0;
                    let (a, b, c) = (s[0] + eps, s[1] + eps, s[2] + eps);
                    let vb = 4.0 * PI * a * b * c / 3.0;
                    let rho = m / (vb - va);
                    let ia = solid(va * rho, s[0], s[1], s[2]);
                    let ib = solid(vb * rho, a, b, c);
                    [ib[0] - ia[0], ib[1] - ia[1], ib[2] - ia[2]]
                } else {
                    solid(m, s[0], s[1], s[2])
                }
            }
            Shape::Box(s) => {
                let (s00, s11, s22) = (s[0] * s[0], s[1] * s[1], s[2] * s[2]);
                if shell {
                    let (lx, ly, lz) = (2.0 * s[0], 2.0 * s[1], 2.0 * s[2]);
                    let (a0, a1, a2) = (lx * ly, ly * lz, lz * lx);
                    let total = 2.0 * (a0 + a1 + a2);
                    // faces normal to z (area a0), x (a1) and y (a2), each a plate about its centre
                    let (m0, m1, m2) = (m * a0 / total, m * a1 / total, m * a2 / total);
                    let (ix0, iy0, iz0) = (m0 * ly * ly / 12.0, m0 * lx * lx / 12.0, m0 * (lx * lx + ly * ly) / 12.0);
                    let (ix1, iy1, iz1) = (m1 * (ly * ly + lz * lz) / 12.0, m1 * lz * lz / 12.0, m1 * ly * ly / 12.0);
                    let (ix2, iy2, iz2) = (m2 * lz * lz / 12.0, m2 * (lx * lx + lz * lz) / 12.0, m2 * lx * lx / 12.0);
                    [
                        2.0 * (m0 * s22 + m2 * s11 + ix0 + ix1 + ix2),
                        2.0 * (m0 * s22 + m1 * s00 + iy0 + iy1 + iy2),
                        2.0 * (m1 * s00 + m2 * s11 + iz0 + iz1 + iz2),
                    ]
                } else {
                    [m * (s11 + s22) / 3.0, m * (s00 + s22) / 3.0, m * (s00 + s11) / 3.0]
                }
            }
        }
    }
}

/// Mass properties in a body frame: mass, centre `pos`, principal axes `quat` (w, x, y, z) and
/// principal moments `diag` about the centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MassProps {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame.
    pub pos: [f64; 3],
    /// Orientation of the principal axes in the body frame.
    pub quat: [f64; 4],
    /// Principal moments (kg·m²).
    pub diag: [f64; 3],
}

impl MassProps {
    /// The rotational inertia about the centre, in body axes: `R diag Rᵀ`.
    pub fn tensor(&self) -> Mat3 {
        let r = pose::matrix(&self.quat);
        let d = Mat3([[self.diag[0], 0.0, 0.0], [0.0, self.diag[1], 0.0], [0.0, 0.0, self.diag[2]]]);
        r.mul_mat(&d).mul_mat_tr(&r)
    }
}

/// The inertia of several geoms (each with mass > 0) about their common centre of mass, in
/// principal form; `None` when their masses sum to (nearly) zero.
pub(crate) fn combine(parts: &[MassProps]) -> Option<MassProps> {
    if parts.len() == 1 {
        return Some(parts[0]);
    }
    let mass: f64 = parts.iter().map(|p| p.mass).sum();
    if mass < EPS {
        return None;
    }
    let mut c = [0.0; 3];
    for p in parts {
        for k in 0..3 {
            c[k] += p.mass * p.pos[k];
        }
    }
    let com = [c[0] / mass, c[1] / mass, c[2] / mass];
    let mut total = Mat3::ZERO;
    for p in parts {
        let d = Vec3::new(p.pos[0] - com[0], p.pos[1] - com[1], p.pos[2] - com[2]);
        total = total + p.tensor() + (Mat3::diag(d.dot(&d)) - d.outer(&d)) * p.mass;
    }
    let (quat, diag) = principal_axes(&total);
    Some(MassProps { mass, pos: com, quat, diag })
}

/// Principal axes (a unit quaternion whose rotation's columns are the axes) and moments,
/// largest first, of a symmetric 3 × 3 tensor, with the axes MuJoCo's compiler takes (its
/// `body_iquat`, which is the frame of a free body aligned to its inertial frame, so that such a
/// body's q is MuJoCo's qpos): the rotation is accumulated as a quaternion from the identity, one
/// Jacobi rotation per step on the largest off-diagonal entry (ties to the earlier of (0, 1),
/// (0, 2), (1, 2)), its angle the smaller root of the 2 × 2 Schur problem; then the moments are
/// ordered largest first by up to three swaps of neighbours (0-1, 1-2, 0-1), each a quarter turn
/// about the third axis, only where the two differ by more than 1e-12 of the tensor's largest
/// entry. The sign of every axis follows from that sequence (another Jacobi ordering gives the
/// same moments and a frame turned by a half turn, as this reader's did before).
pub(crate) fn principal_axes(t: &Mat3) -> ([f64; 4], [f64; 3]) {
    let a = &t.0;
    let scale = a.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    // converged when the largest off-diagonal entry is at the rounding level of the tensor
    let tol = scale * 4e-15;
    let mut quat = [1.0, 0.0, 0.0, 0.0];
    let mut moments = [a[0][0], a[1][1], a[2][2]];
    for _ in 0..500 {
        // D = Vᵀ A V with V the rotation of the quaternion so far
        let v = pose::matrix(&quat);
        let d = v.transpose().mul_mat(t).mul_mat(&v).0;
        moments = [d[0][0], d[1][1], d[2][2]];
        let (r, c, axis) = if d[0][1].abs() > d[0][2].abs() && d[0][1].abs() > d[1][2].abs() {
            (0, 1, 2)
        } else if d[0][2].abs() > d[1][2].abs() {
            (0, 2, 1)
        } else {
            (1, 2, 0)
        };
        if d[r][c].abs() <= tol {
            break;
        }
        // tan of the rotation angle (the root of t² + 2τt − 1 = 0 of least magnitude), then the
        // quaternion of the rotation about `axis` by its half-angle tangent (accurate when small)
        let tau = (d[c][c] - d[r][r]) / (2.0 * d[r][c]);
        let tan = if tau >= 0.0 { 1.0 / (tau + (1.0 + tau * tau).sqrt()) } else { -1.0 / (-tau + (1.0 + tau * tau).sqrt()) };
        let half = tan / (1.0 + (1.0 + tan * tan).sqrt());
        let w = 1.0 / (1.0 + half * half).sqrt();
        let mut step = [w, 0.0, 0.0, 0.0];
        // the rotation in the (r, c) plane that zeroes D[r][c]: about +y for the (0, 2) plane,
        // about −z and −x for the others (the plane's orientation against the axis)
        step[axis + 1] = if axis == 1 { half } else { -half } * w;
        quat = pose::mul(&quat, &step);
    }
    // largest moment first: swaps of neighbours, each a quarter turn about the remaining axis
    let eps = scale * 1e-12;
    let c45 = std::f64::consts::FRAC_1_SQRT_2;
    for j in 0..3 {
        let k = j % 2;
        if moments[k] + eps < moments[k + 1] {
            moments.swap(k, k + 1);
            let mut step = [c45, 0.0, 0.0, 0.0];
            step[(k + 2) % 3 + 1] = c45;
            quat = pose::mul(&quat, &step);
        }
    }
    (quat, moments)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Moments of a solid sampled on a fine grid (midpoint rule) inside `inside`, of total mass `m`.
    fn sampled(m: f64, half: [f64; 3], n: usize, inside: impl Fn(f64, f64, f64) -> bool) -> [f64; 3] {
        let mut acc = [0.0; 3];
        let mut count = 0usize;
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let x = -half[0] + (i as f64 + 0.5) * 2.0 * half[0] / n as f64;
                    let y = -half[1] + (j as f64 + 0.5) * 2.0 * half[1] / n as f64;
                    let z = -half[2] + (k as f64 + 0.5) * 2.0 * half[2] / n as f64;
                    if inside(x, y, z) {
                        acc[0] += y * y + z * z;
                        acc[1] += x * x + z * z;
                        acc[2] += x * x + y * y;
                        count += 1;
                    }
                }
            }
        }
        acc.map(|a| m * a / count as f64)
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    #[test]
    fn solid_moments_are_the_closed_forms() {
        let m = 2.5;
        let i = Shape::Sphere(0.3).moments(m, false);
        assert_eq!(i, [0.4 * m * 0.09; 3]);
        let i = Shape::Box([0.1, 0.2, 0.3]).moments(m, false);
        assert!(rel(i[0], m * (0.04 + 0.09) / 3.0) < 1e-15 && rel(i[2], m * (0.01 + 0.04) / 3.0) < 1e-15);
        let i = Shape::Cylinder(0.2, 0.5).moments(m, false);
        assert!(rel(i[0], m * (3.0 * 0.04 + 1.0) / 12.0) < 1e-15 && rel(i[2], m * 0.02) < 1e-15);
        let i = Shape::Ellipsoid([0.1, 0.2, 0.3]).moments(m, false);
        assert!(rel(i[1], m * (0.01 + 0.09) / 5.0) < 1e-15);
        assert!((Shape::Sphere(0.3).volume(false) - 4.0 / 3.0 * PI * 0.027).abs() < 1e-16);
        assert!((Shape::Box([0.1, 0.2, 0.3]).volume(false) - 0.048).abs() < 1e-16);
        assert!((Shape::Capsule(0.1, 0.2).volume(false) - (PI * 0.01 * 0.4 + 4.0 / 3.0 * PI * 0.001)).abs() < 1e-16);
    }

    #[test]
    fn solid_capsule_matches_a_sampled_capsule() {
        // the exact solid capsule: within the sampling error
        let (r, h, m) = (0.1, 0.15, 3.0);
        let i = Shape::Capsule(r, h).moments(m, false);
        let s = sampled(m, [r, r, h + r], 120, |x, y, z| {
            let zc = z.abs() - h;
            x * x + y * y <= r * r && (zc <= 0.0 || x * x + y * y + zc * zc <= r * r)
        });
        assert!(rel(i[0], s[0]) < 0.01 && rel(i[2], s[2]) < 0.01, "{i:?} vs {s:?}");
        // the cylinder part alone is exact: a capsule of zero radius share is a cylinder
        let e = sampled(m, [r, r, h], 120, |x, y, _| x * x + y * y <= r * r);
        let c = Shape::Cylinder(r, h).moments(m, false);
        assert!(rel(c[0], e[0]) < 0.005 && rel(c[2], e[2]) < 0.005, "{c:?} vs {e:?}");
    }

    #[test]
    fn shell_moments_are_the_thin_shell_closed_forms() {
        let m = 1.7;
        // spherical shell 2/3 m r²
        assert!(rel(Shape::Sphere(0.4).moments(m, true)[0], 2.0 / 3.0 * m * 0.16) < 1e-15);
        // a cube's shell of six plates: I = 5/18 m s² for side s = 2a
        let a = 0.3;
        let i = Shape::Box([a; 3]).moments(m, true);
        assert!(i.iter().all(|x| rel(*x, 5.0 / 18.0 * m * 4.0 * a * a) < 1e-14), "{i:?}");
        // an open tube of radius r and length l has I_z = m r²; with the two disks (area ratio):
        // cylinder shell I_z = m_t r² + 2 m_d r²/2
        let (r, h) = (0.2, 0.5);
        let i = Shape::Cylinder(r, h).moments(m, true);
        let (ad, at) = (PI * r * r, 2.0 * PI * r * 2.0 * h);
        let md = m * ad / (2.0 * ad + at);
        assert!(rel(i[2], (m - 2.0 * md) * r * r + md * r * r) < 1e-15);
        // the thin ellipsoid shell of a sphere approaches the spherical shell
        let e = Shape::Ellipsoid([0.4; 3]).moments(m, true);
        assert!(rel(e[0], 2.0 / 3.0 * m * 0.16) < 1e-5, "{e:?}");
    }

    #[test]
    fn combining_two_geoms_is_the_parallel_axis_rule() {
        // two point-like spheres on the x axis: I_yy = I_zz = Σ m d² about the centre
        let p = |x: f64, m: f64| MassProps { mass: m, pos: [x, 0.0, 0.0], quat: [1.0, 0.0, 0.0, 0.0], diag: [1e-6; 3] };
        let c = combine(&[p(-2.0, 1.0), p(1.0, 2.0)]).unwrap();
        assert!((c.mass - 3.0).abs() < 1e-15 && c.pos[0].abs() < 1e-15);
        let t = c.tensor();
        assert!((t.0[1][1] - (4.0 + 2.0 + 2e-6)).abs() < 1e-13 && (t.0[0][0] - 2e-6).abs() < 1e-15);
        // a rotated box keeps its tensor: principal axes of R D Rᵀ give it back
        let q = pose::axis_angle(&[0.0, 0.6, 0.8], 0.7);
        let b = MassProps { mass: 1.0, pos: [0.0; 3], quat: q, diag: [3.0, 2.0, 1.5] };
        let (q2, d2) = principal_axes(&b.tensor());
        assert!(d2.iter().zip([3.0, 2.0, 1.5]).all(|(x, y)| (x - y).abs() < 1e-14), "{d2:?}");
        let back = MassProps { quat: q2, diag: d2, ..b }.tensor();
        assert!(back.0.iter().flatten().zip(b.tensor().0.iter().flatten()).all(|(x, y)| (x - y).abs() < 1e-14));
    }
}
