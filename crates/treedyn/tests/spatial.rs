//! Identities of the spatial algebra, checked against the dense 6×6 forms.
use treedyn::spatial::{exp3, exp6, log3, log6, Inertia, Mat3, Mat6, RotationKind, SymSpatial};
use treedyn::{Force, Motion, Rng, Transform, Vec3};

fn rv(rng: &mut Rng) -> Vec3 {
    Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0))
}
fn rm(rng: &mut Rng) -> Motion {
    Motion { w: rv(rng), v: rv(rng) }
}
fn rf(rng: &mut Rng) -> Force {
    Force { n: rv(rng), f: rv(rng) }
}
fn rt(rng: &mut Rng) -> Transform {
    Transform::new(exp3(&(rv(rng) * 2.0)), rv(rng))
}
fn rin(rng: &mut Rng) -> Inertia {
    let (a, b, c) = (rng.range(0.1, 1.0), rng.range(0.1, 1.0), rng.range(0.1, 1.0));
    let m = rng.range(0.5, 3.0);
    let i = Mat3([[b * b + c * c, 0.0, 0.0], [0.0, a * a + c * c, 0.0], [0.0, 0.0, a * a + b * b]]) * (m / 12.0);
    Inertia::from_mass_com_inertia(m, rv(rng), i.rotate(&exp3(&rv(rng))))
}
fn close(a: &[f64], b: &[f64], tol: f64) {
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() < tol, "{a:?} vs {b:?}");
    }
}

#[test]
fn cross_products_are_dual_and_match_matrices() {
    let mut rng = Rng::new(1);
    for _ in 0..100 {
        let (m1, m2, f) = (rm(&mut rng), rm(&mut rng), rf(&mut rng));
        // ⟨m1 × m2, f⟩ = −⟨m2, m1 ×* f⟩
        let lhs = m1.cross(&m2).dot(&f);
        let rhs = -m2.dot(&m1.cross_force(&f));
        assert!((lhs - rhs).abs() < 1e-12);
        close(&m1.cross(&m2).to_array(), &Mat6::motion_cross(&m1).mul_vec(&m2.to_array()), 1e-12);
        close(&m1.cross_force(&f).to_array(), &Mat6::force_cross(&m1).mul_vec(&f.to_array()), 1e-12);
        close(&Mat6::force_cross(&m1).0.concat(), &(Mat6::motion_cross(&m1).transpose() * -1.0).0.concat(), 1e-15);
        close(&m2.cross_force(&f).to_array(), &Mat6::force_cross_bar(&f).mul_vec(&m2.to_array()), 1e-12);
        // m × m = 0
        close(&m1.cross(&m1).to_array(), &[0.0; 6], 1e-15);
    }
}

#[test]
fn transforms_act_compose_and_preserve_power() {
    let mut rng = Rng::new(2);
    for _ in 0..100 {
        let (x, y) = (rt(&mut rng), rt(&mut rng));
        let (m, m2, f) = (rm(&mut rng), rm(&mut rng), rf(&mut rng));
        // power invariant under change of frame
        assert!((x.act_motion(&m).dot(&x.act_force(&f)) - m.dot(&f)).abs() < 1e-12);
        // inverse act undoes act; inverse() agrees
        close(&x.inv_act_motion(&x.act_motion(&m)).to_array(), &m.to_array(), 1e-12);
        close(&x.inv_act_force(&x.act_force(&f)).to_array(), &f.to_array(), 1e-12);
        close(&x.inverse().act_motion(&m).to_array(), &x.inv_act_motion(&m).to_array(), 1e-12);
        // composition
        close(&x.compose(&y).act_motion(&m).to_array(), &x.act_motion(&y.act_motion(&m)).to_array(), 1e-12);
        close(&x.inv_compose(&y).act_motion(&m).to_array(), &x.inverse().compose(&y).act_motion(&m).to_array(), 1e-12);
        // X (m × m2) = (X m) × (X m2)
        close(&x.act_motion(&m.cross(&m2)).to_array(), &x.act_motion(&m).cross(&x.act_motion(&m2)).to_array(), 1e-12);
        close(&x.act_force(&m.cross_force(&f)).to_array(), &x.act_motion(&m).cross_force(&x.act_force(&f)).to_array(), 1e-12);
        // dense matrix form
        close(&x.act_motion(&m).to_array(), &x.motion_matrix().mul_vec(&m.to_array()), 1e-12);
    }
}

#[test]
fn inertia_products_transforms_and_definiteness() {
    let mut rng = Rng::new(3);
    for _ in 0..100 {
        let (i, x, m) = (rin(&mut rng), rt(&mut rng), rm(&mut rng));
        close(&i.mul_motion(&m).to_array(), &i.matrix().mul_vec(&m.to_array()), 1e-12);
        // aXb* I bXa m
        let lhs = i.act(&x).mul_motion(&m);
        let rhs = x.act_force(&i.mul_motion(&x.inv_act_motion(&m)));
        close(&lhs.to_array(), &rhs.to_array(), 1e-12);
        let s = SymSpatial::from_inertia(&i);
        close(&s.act(&x).mul_motion(&m).to_array(), &rhs.to_array(), 1e-12);
        assert!(i.kinetic_energy(&m) > 0.0);
        // the COM inertia round-trips
        let back = Inertia::from_mass_com_inertia(i.mass, i.com(), i.inertia_about_com());
        close(&back.i_o.0.concat(), &i.i_o.0.concat(), 1e-12);
        let e = i.inertia_about_com().symmetric_eigenvalues();
        assert!(e[0] > 0.0 && e[0] + e[1] >= e[2] - 1e-12);
    }
}

/// The special cases of `RotationKind` (rotations about one axis, the identity) give the products
/// of the general 3×3 ones, and the conjugate of a symmetric matrix is exactly symmetric.
#[test]
fn rotation_kinds_match_the_general_products() {
    let mut rng = Rng::new(4);
    let axes = [(RotationKind::AboutX, 0), (RotationKind::AboutY, 1), (RotationKind::AboutZ, 2)];
    for _ in 0..50 {
        let angle = rng.range(-3.0, 3.0);
        let (v, g) = (rv(&mut rng), Mat3(std::array::from_fn(|_| rv(&mut rng).0)));
        let sym = g + g.transpose();
        let mut kinds: Vec<(RotationKind, Mat3)> = vec![(RotationKind::Identity, Mat3::IDENTITY)];
        kinds.extend(axes.iter().map(|&(k, a)| {
            let mut e = Vec3::ZERO;
            e.0[a] = 1.0;
            (k, Mat3::from_axis_angle(&e, angle))
        }));
        for (kind, r) in kinds {
            close(&kind.apply(&r, &v).0, &r.mul_vec(&v).0, 1e-14);
            close(&kind.apply_transpose(&r, &v).0, &r.tr_mul_vec(&v).0, 1e-14);
            close(&kind.conjugate(&r, &g, false).0.concat(), &g.rotate(&r).0.concat(), 1e-13);
            let c = kind.conjugate(&r, &sym, true);
            close(&c.0.concat(), &sym.rotate_symmetric(&r).0.concat(), 1e-13);
            assert_eq!(c, c.transpose(), "{kind:?}");
        }
    }
}

#[test]
fn exponentials_and_logarithms_round_trip() {
    let mut rng = Rng::new(4);
    for k in 0..200 {
        let mut w = rv(&mut rng);
        w = w * (rng.range(0.0, 3.0) / w.norm());
        if k % 20 == 0 {
            w = w * 1e-9;
        }
        if k % 20 == 1 {
            w = w * (std::f64::consts::PI * 0.999_999_9 / w.norm());
        }
        close(&log3(&exp3(&w)).0, &w.0, 1e-6);
        let t = Motion { w, v: rv(&mut rng) };
        let back = log6(&exp6(&t));
        if w.norm() < 3.1 {
            close(&back.to_array(), &t.to_array(), 1e-9);
        }
        let r = exp3(&w);
        let qu = r.to_quaternion();
        close(&Mat3::from_quaternion(qu[0], qu[1], qu[2], qu[3]).0.concat(), &r.0.concat(), 1e-12);
    }
}

#[test]
fn logarithm_is_accurate_near_zero_and_pi_and_exponential_near_zero() {
    let mut rng = Rng::new(17);
    let mut worst_log: f64 = 0.0;
    let mut worst_exp: f64 = 0.0;
    for _ in 0..200 {
        let axis = rv(&mut rng);
        let axis = axis * (1.0 / axis.norm());
        // angles approaching 0 and π, where the angle from the trace alone (acos) loses digits
        for k in 1..=9 {
            let d = 10f64.powi(-k);
            for theta in [d, std::f64::consts::PI - d] {
                let r = exp3(&(axis * theta));
                let back = exp3(&log3(&r));
                let e = (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).map(|(i, j)| (back.0[i][j] - r.0[i][j]).abs()).fold(0.0, f64::max);
                worst_log = worst_log.max(e);
                if theta < 1.0 {
                    let w = log3(&r);
                    worst_log = worst_log.max((w - axis * theta).norm() / theta);
                }
            }
            // exp of a small twist: the translation's second-order term (θ − sin θ)/θ³
            let t = Motion { w: axis * d, v: rv(&mut rng) };
            let half = Motion { w: t.w * 0.5, v: t.v * 0.5 };
            let (a, b) = (exp6(&t), exp6(&half).compose(&exp6(&half)));
            worst_exp = worst_exp.max((a.trans - b.trans).norm());
        }
    }
    assert!(worst_log < 1e-13, "log3: {worst_log:e}");
    assert!(worst_exp < 1e-14, "exp6: {worst_exp:e}");
}
