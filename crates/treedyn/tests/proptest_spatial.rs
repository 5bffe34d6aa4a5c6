//! Property tests of the spatial algebra: transform composition and inverse, act / inv_act on
//! motions and forces, cross products against their matrices, inertia congruence, and the
//! SO(3) / SE(3) exponential and logarithm round trips.
use proptest::prelude::*;
use treedyn::spatial::{exp3, exp6, log3, log6, Inertia, Mat3, Mat6, SymSpatial};
use treedyn::{Force, Motion, Transform, Vec3};

fn vec3(r: f64) -> impl Strategy<Value = Vec3> {
    prop::array::uniform3(-r..r).prop_map(Vec3)
}
fn motion() -> impl Strategy<Value = Motion> {
    (vec3(2.0), vec3(2.0)).prop_map(|(w, v)| Motion { w, v })
}
fn force() -> impl Strategy<Value = Force> {
    (vec3(2.0), vec3(2.0)).prop_map(|(n, f)| Force { n, f })
}
/// A rotation vector of angle below π − 0.01 (where the logarithm is unique).
fn rotvec() -> impl Strategy<Value = Vec3> {
    (vec3(1.0), 0.0..std::f64::consts::PI - 0.01).prop_map(|(a, t)| {
        let n = a.norm();
        if n < 1e-9 {
            Vec3::ZERO
        } else {
            a * (t / n)
        }
    })
}
fn transform() -> impl Strategy<Value = Transform> {
    (vec3(4.0), vec3(2.0)).prop_map(|(w, p)| Transform::new(exp3(&w), p))
}
/// A physically consistent inertia: a box of random size and mass, rotated and offset.
fn inertia() -> impl Strategy<Value = Inertia> {
    (0.1..5.0f64, prop::array::uniform3(0.05..1.0f64), vec3(4.0), vec3(1.0)).prop_map(|(m, [a, b, c], rot, com)| {
        let i = Mat3([[b * b + c * c, 0.0, 0.0], [0.0, a * a + c * c, 0.0], [0.0, 0.0, a * a + b * b]]) * (m / 12.0);
        Inertia::from_mass_com_inertia(m, com, i.rotate(&exp3(&rot)))
    })
}

fn close(a: &[f64], b: &[f64], tol: f64) -> Result<(), TestCaseError> {
    prop_assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        prop_assert!((x - y).abs() <= tol * (1.0 + y.abs()), "{:?} vs {:?}", a, b);
    }
    Ok(())
}
fn flat(t: &Transform) -> Vec<f64> {
    t.to_homogeneous().concat()
}
fn force_matrix(x: &Transform) -> Mat6 {
    // aXb* = (bXa)ᵀ
    x.inverse().motion_matrix().transpose()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, rng_seed: proptest::test_runner::RngSeed::Fixed(2026), ..ProptestConfig::default() })]

    #[test]
    fn composition_is_associative_and_inverse_undoes(a in transform(), b in transform(), c in transform()) {
        close(&flat(&a.compose(&b).compose(&c)), &flat(&a.compose(&b.compose(&c))), 1e-12)?;
        close(&flat(&a.compose(&a.inverse())), &flat(&Transform::IDENTITY), 1e-12)?;
        close(&flat(&a.inverse().compose(&a)), &flat(&Transform::IDENTITY), 1e-12)?;
        close(&flat(&a.inv_compose(&b)), &flat(&a.inverse().compose(&b)), 1e-12)?;
        close(&flat(&a.compose(&b).inverse()), &flat(&b.inverse().compose(&a.inverse())), 1e-12)?;
        // the rotation stays orthonormal
        let r = a.compose(&b).rot;
        close(&r.mul_mat(&r.transpose()).0.concat(), &Mat3::IDENTITY.0.concat(), 1e-12)?;
    }

    #[test]
    fn act_and_inv_act_are_inverse_and_match_matrices(x in transform(), y in transform(), m in motion(), f in force()) {
        close(&x.inv_act_motion(&x.act_motion(&m)).to_array(), &m.to_array(), 1e-12)?;
        close(&x.inv_act_force(&x.act_force(&f)).to_array(), &f.to_array(), 1e-12)?;
        close(&x.act_motion(&m).to_array(), &x.motion_matrix().mul_vec(&m.to_array()), 1e-12)?;
        close(&x.act_force(&f).to_array(), &force_matrix(&x).mul_vec(&f.to_array()), 1e-12)?;
        close(&x.inv_act_motion(&m).to_array(), &x.inverse().act_motion(&m).to_array(), 1e-12)?;
        // acting by a composition is acting twice
        close(&x.compose(&y).act_motion(&m).to_array(), &x.act_motion(&y.act_motion(&m)).to_array(), 1e-12)?;
        close(&x.compose(&y).act_force(&f).to_array(), &x.act_force(&y.act_force(&f)).to_array(), 1e-12)?;
        // power is frame-independent
        let p = m.dot(&f);
        prop_assert!((x.act_motion(&m).dot(&x.act_force(&f)) - p).abs() <= 1e-12 * (1.0 + p.abs()));
    }

    #[test]
    fn cross_products_match_matrices_and_transform(x in transform(), m1 in motion(), m2 in motion(), f in force()) {
        close(&m1.cross(&m2).to_array(), &Mat6::motion_cross(&m1).mul_vec(&m2.to_array()), 1e-12)?;
        close(&m1.cross_force(&f).to_array(), &Mat6::force_cross(&m1).mul_vec(&f.to_array()), 1e-12)?;
        close(&m1.cross_force(&f).to_array(), &Mat6::force_cross_bar(&f).mul_vec(&m1.to_array()), 1e-12)?;
        close(&m1.cross(&m1).to_array(), &[0.0; 6], 1e-15)?;
        // duality: ⟨m1 × m2, f⟩ = −⟨m2, m1 ×* f⟩
        let (l, r) = (m1.cross(&m2).dot(&f), -m2.dot(&m1.cross_force(&f)));
        prop_assert!((l - r).abs() <= 1e-12 * (1.0 + l.abs()));
        // X (m1 × m2) = (X m1) × (X m2), and likewise for ×*
        close(&x.act_motion(&m1.cross(&m2)).to_array(), &x.act_motion(&m1).cross(&x.act_motion(&m2)).to_array(), 1e-11)?;
        close(&x.act_force(&m1.cross_force(&f)).to_array(), &x.act_motion(&m1).cross_force(&x.act_force(&f)).to_array(), 1e-11)?;
    }

    #[test]
    fn inertia_transforms_by_congruence(i in inertia(), x in transform(), y in transform(), m in motion()) {
        // aI = aXb* bI bXa: the momentum of the same motion, seen in frame a
        let ia = i.act(&x);
        close(&ia.mul_motion(&x.act_motion(&m)).to_array(), &x.act_force(&i.mul_motion(&m)).to_array(), 1e-11)?;
        let dense = force_matrix(&x).mul_mat(&i.matrix()).mul_mat(&x.inverse().motion_matrix());
        close(&ia.matrix().0.concat(), &dense.0.concat(), 1e-11)?;
        close(&i.act(&x.compose(&y)).matrix().0.concat(), &i.act(&y).act(&x).matrix().0.concat(), 1e-11)?;
        // kinetic energy is frame-independent and positive
        let e = i.kinetic_energy(&m);
        prop_assert!(e > 0.0);
        prop_assert!((ia.kinetic_energy(&x.act_motion(&m)) - e).abs() <= 1e-11 * (1.0 + e));
        // the articulated (symmetric) form transforms the same way
        close(&SymSpatial::from_inertia(&i).act(&x).matrix().0.concat(), &ia.matrix().0.concat(), 1e-11)?;
        close(&i.mul_motion(&m).to_array(), &i.matrix().mul_vec(&m.to_array()), 1e-12)?;
    }

    #[test]
    fn exponentials_and_logarithms_round_trip(w in rotvec(), v in vec3(2.0), x in transform()) {
        let r = exp3(&w);
        close(&r.mul_mat(&r.transpose()).0.concat(), &Mat3::IDENTITY.0.concat(), 1e-12)?;
        close(&log3(&r).0, &w.0, 1e-9)?;
        close(&exp3(&log3(&x.rot)).0.concat(), &x.rot.0.concat(), 1e-9)?;
        let t = Motion { w, v };
        close(&log6(&exp6(&t)).to_array(), &t.to_array(), 1e-8)?;
        close(&flat(&exp6(&log6(&x))), &flat(&x), 1e-9)?;
        // exp of a scaled twist composes: exp(s t) exp((1 − s) t) = exp(t)
        let half = Motion { w: w * 0.5, v: v * 0.5 };
        close(&flat(&exp6(&half).compose(&exp6(&half))), &flat(&exp6(&t)), 1e-12)?;
    }
}
