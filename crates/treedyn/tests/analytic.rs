//! Closed-form dynamics of the lecture's 2-link planar arm and of a pendulum.
mod common;
use common::*;
use treedyn::*;

#[test]
fn two_link_planar_arm_matches_closed_form() {
    let mut model = bundled("two_link_planar.urdf", false);
    let g0 = 9.81;
    model.set_gravity(Vec3::new(0.0, -g0, 0.0));
    let mut data = Data::new(&model);
    let (m1, l1, lc1, i1) = (1.0, 1.0, 0.5, 1.0 / 12.0);
    let (m2, lc2) = (0.7, 0.4);
    let i2 = 0.7 * 0.8 * 0.8 / 12.0;
    let mut rng = Rng::new(5);
    for _ in 0..20 {
        let (q1, q2) = (rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
        let (d1, d2) = (rng.range(-2.0, 2.0), rng.range(-2.0, 2.0));
        let (c2, s2) = (q2.cos(), q2.sin());
        let m11 = m1 * lc1 * lc1 + i1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i2;
        let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let m22 = m2 * lc2 * lc2 + i2;
        let h = m2 * l1 * lc2 * s2;
        let cor = [-h * (2.0 * d1 * d2 + d2 * d2), h * d1 * d1];
        let grav = [
            (m1 * lc1 + m2 * l1) * g0 * q1.cos() + m2 * lc2 * g0 * (q1 + q2).cos(),
            m2 * lc2 * g0 * (q1 + q2).cos(),
        ];
        let q = [q1, q2];
        let m = crba(&model, &mut data, &q).unwrap();
        assert!(rel_err(m, &[m11, m12, m12, m22]) < 1e-12, "M {m:?}");
        let g = gravity_forces(&model, &mut data, &q).unwrap();
        assert!(rel_err(g, &grav) < 1e-12, "g {g:?} vs {grav:?}");
        let b = bias_forces(&model, &mut data, &q, &[d1, d2], None).unwrap();
        let expect = [cor[0] + grav[0], cor[1] + grav[1]];
        assert!(rel_err(b, &expect) < 1e-12, "c̃ {b:?} vs {expect:?}");
        // the lecture's Coriolis factorisation: C = h [[-q̇2, -(q̇1+q̇2)], [q̇1, 0]] (Christoffel form)
        let c = coriolis_matrix(&model, &mut data, &q, &[d1, d2]).unwrap();
        let expect_c = [-h * d2, -h * (d1 + d2), h * d1, 0.0];
        assert!(rel_err(c, &expect_c) < 1e-12, "C {c:?} vs {expect_c:?}");
    }
}

#[test]
fn pendulum_gravity_torque_and_period_term() {
    let model = bundled("pendulum.urdf", false);
    let mut data = Data::new(&model);
    for &q in &[-2.0, -0.3, 0.0, 0.7, 3.0] {
        let g = gravity_forces(&model, &mut data, &[q]).unwrap()[0];
        assert!((g - 9.81 * q.sin()).abs() < 1e-12);
        let m = crba(&model, &mut data, &[q]).unwrap()[0];
        assert!((m - (1.0 + 1e-6)).abs() < 1e-12);
        // free swing: q̈ = −(g/l) sin q / (1 + 1e-6)
        let a = aba(&model, &mut data, &[q], &[0.3], &[0.0], None).unwrap()[0];
        assert!((a + 9.81 * q.sin() / (1.0 + 1e-6)).abs() < 1e-12);
        let u = potential_energy(&model, &mut data, &[q]).unwrap();
        assert!((u + 9.81 * q.cos()).abs() < 1e-12);
    }
}

#[test]
fn floating_body_falls_freely_and_gyroscopic_terms_match_euler() {
    let model = bundled("floating_body.urdf", true);
    assert_eq!((model.nq, model.nv), (7, 6));
    let mut data = Data::new(&model);
    let mut rng = Rng::new(6);
    let (q, v, _) = random_state(&model, &mut rng);
    // no force: the COM accelerates at g, the rotation obeys Euler's equations about the COM
    let a = aba(&model, &mut data, &q, &v, &[0.0; 6], None).unwrap().to_vec();
    let inertia = model.inertias[1];
    let c = inertia.com();
    let w = Vec3::new(v[0], v[1], v[2]);
    let lin = Vec3::new(v[3], v[4], v[5]);
    let dw = Vec3::new(a[0], a[1], a[2]);
    let dv = Vec3::new(a[3], a[4], a[5]);
    // body-frame acceleration of the COM point: v̇ + ω̇ × c + ω × (v + ω × c)
    let acc_c = dv + dw.cross(&c) + w.cross(&(lin + w.cross(&c)));
    let r = data.x_up[1].rot; // body 1 hangs from the world: X_up is its placement
    let g_body = r.tr_mul_vec(&model.gravity);
    assert!(rel_err(&acc_c.0, &g_body.0) < 1e-12, "{acc_c:?} vs {g_body:?}");
    let ic = inertia.inertia_about_com();
    let euler = ic.mul_vec(&dw) + w.cross(&ic.mul_vec(&w));
    assert!(euler.norm() < 1e-12, "Euler residual {euler:?}");
}
