//! Mimic joints (`UrdfOptions::mimic`): a closed form, and every algorithm on seeded random trees
//! with mimic couplings (chains included) against the independent-joint tree reduced by a G built
//! here from the URDF's couplings, against finite differences on the independent coordinates, and
//! against the algorithms' own identities (CRBA = RNEA columns, ABA inverts RNEA, M⁻¹ M = I,
//! C v = c̃ − g, Ṁ − 2C skew, dE/dt = τ·v); batched = single; the configuration operations.
#![allow(clippy::needless_range_loop)]
mod common;
use common::*;
use treedyn::simd::lanes::{aba_lanes, rnea_lanes, AbaLaneData, LANES};
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::*;

const STATES: usize = 3;

fn mimic_opts(floating_base: bool) -> UrdfOptions {
    UrdfOptions { floating_base, mimic: true, ..Default::default() }
}

/// A coupled model, the same tree with independent joints, and the G and o of `q_tree = G q + o`
/// built here from the specs (chains resolved by hand): G is nv_tree × nv row-major.
struct Case {
    name: String,
    model: Model,
    tree: Model,
    g: Vec<f64>,
    o: Vec<f64>,
}

impl Case {
    fn new(name: String, xml: &str, specs: &[Spec], floating_base: bool) -> Case {
        let model = model_from_urdf_str(xml, "<mimic>", &mimic_opts(floating_base)).unwrap();
        let tree = model_from_urdf_str(xml, "<mimic>", &UrdfOptions { floating_base, ..Default::default() }).unwrap();
        // resolve each mimic to its independent primary
        let resolve = |j: &str| -> Option<(String, f64, f64)> {
            let (mut mult, mut off, mut at) = (1.0, 0.0, j.to_string());
            let mut any = false;
            while let Some(s) = specs.iter().find(|s| s.0 == at) {
                off += mult * s.3;
                mult *= s.2;
                at = s.1.clone();
                any = true;
            }
            any.then_some((at, mult, off))
        };
        // independent columns: joints in body order, mimics left out
        let mut col = vec![usize::MAX; tree.n_bodies()];
        let mut n = 0;
        for b in 1..tree.n_bodies() {
            if resolve(&tree.joints[b].name).is_none() {
                col[b] = n;
                n += tree.joints[b].nv();
            }
        }
        assert_eq!(n, model.nv, "{name}: nv");
        assert_eq!(tree.nv, model.nv_tree);
        let gm = model.coupling_matrix(); // (checked against g below)
        let (nt, mut g, mut o) = (tree.nv, vec![0.0; tree.nv * n], vec![0.0; tree.nq]);
        for b in 1..tree.n_bodies() {
            let j = &tree.joints[b];
            match resolve(&j.name) {
                Some((p, m, off)) => {
                    let pb = tree.joint_id(&p).unwrap();
                    g[j.idx_v * n + col[pb]] = m;
                    o[j.idx_q] = off;
                }
                None => {
                    for k in 0..j.nv() {
                        g[(j.idx_v + k) * n + col[b] + k] = 1.0;
                    }
                }
            }
        }
        let _ = nt;
        assert!(rel_err(&gm, &g) < 1e-15, "{name}: coupling_matrix");
        Case { name, model, tree, g, o }
    }
    fn nt(&self) -> usize {
        self.tree.nv
    }
    /// q_tree = G q + o, the free-flyer's and ball joints' quaternions copied (G is one there).
    fn q_tree(&self, q: &[f64]) -> Vec<f64> {
        let (n, tree) = (self.model.nv, &self.tree);
        let mut qt = self.o.clone();
        let mut k = 0; // position in q
        for b in 1..tree.n_bodies() {
            let j = &tree.joints[b];
            if self.model.mimic_of(b).is_none() {
                qt[j.idx_q..j.idx_q + j.nq()].copy_from_slice(&q[k..k + j.nq()]);
                k += j.nq();
            }
        }
        for b in 1..tree.n_bodies() {
            let j = &tree.joints[b];
            if self.model.mimic_of(b).is_some() {
                let c = (0..n).find(|&c| self.g[j.idx_v * n + c] != 0.0).unwrap();
                let qc = self.model.q_index(self.model.coordinate_body(c)).unwrap();
                qt[j.idx_q] = self.g[j.idx_v * n + c] * q[qc] + self.o[j.idx_q];
            }
        }
        qt
    }
    fn g_mul(&self, v: &[f64]) -> Vec<f64> {
        let n = self.model.nv;
        (0..self.nt()).map(|t| (0..n).map(|c| self.g[t * n + c] * v[c]).sum()).collect()
    }
    fn gt_mul(&self, x: &[f64]) -> Vec<f64> {
        let n = self.model.nv;
        (0..n).map(|c| (0..self.nt()).map(|t| self.g[t * n + c] * x[t]).sum()).collect()
    }
    /// Gᵀ A G for A nt × nt.
    fn reduce(&self, a: &[f64]) -> Vec<f64> {
        let (n, nt) = (self.model.nv, self.nt());
        let mut out = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                let mut s = 0.0;
                for t in 0..nt {
                    for u in 0..nt {
                        s += self.g[t * n + r] * a[t * nt + u] * self.g[u * n + c];
                    }
                }
                out[r * n + c] = s;
            }
        }
        out
    }
    /// A G for A rows × nt.
    fn columns(&self, rows: usize, a: &[f64]) -> Vec<f64> {
        let (n, nt) = (self.model.nv, self.nt());
        (0..rows * n).map(|i| (0..nt).map(|t| a[(i / n) * nt + t] * self.g[t * n + i % n]).sum()).collect()
    }
}

/// Random trees with mimic joints, fixed and floating, with armature on the coupled model.
fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for seed in 0..8u64 {
        let (xml, specs) = mimic_tree_urdf(seed, 6 + seed as usize);
        if specs.is_empty() {
            continue;
        }
        let mut c = Case::new(format!("mimic tree {seed} ({} mimics)", specs.len()), &xml, &specs, seed % 2 == 1);
        let arm: Vec<f64> = (0..c.model.nv).map(|k| 0.02 * (k % 3) as f64).collect();
        c.model.set_armature(&arm).unwrap();
        v.push(c);
    }
    assert!(v.len() >= 6 && v.iter().any(|c| c.model.mimic_joints().len() >= 2), "the generator made too few couplings");
    // chains: some mimic's written primary is itself a mimic
    v
}

fn mat_vec(m: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..m.len() / n).map(|i| (0..n).map(|j| m[i * n + j] * x[j]).sum()).collect()
}

/// Solves A x = b by Gaussian elimination with partial pivoting (A n × n).
fn solve(a: &[f64], b: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut m: Vec<Vec<f64>> = (0..n).map(|i| a[i * n..(i + 1) * n].iter().copied().chain([b[i]]).collect()).collect();
    for c in 0..n {
        let p = (c..n).max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs())).unwrap();
        m.swap(c, p);
        for r in c + 1..n {
            let f = m[r][c] / m[c][c];
            for k in c..=n {
                m[r][k] -= f * m[c][k];
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        x[r] = (m[r][n] - (r + 1..n).map(|k| m[r][k] * x[k]).sum::<f64>()) / m[r][r];
    }
    x
}

#[test]
fn random_trees_have_chains_and_couplings_across_branches() {
    let mut chains = 0;
    for c in cases() {
        for m in c.model.mimic_joints() {
            let written = c.model.joints[m.joint].name.clone();
            let urdf_primary = c.tree.warnings.iter().find(|w| w.contains(&format!("joint '{written}' mimics"))).expect("the independent load warns");
            if !urdf_primary.contains(&format!("mimics joint '{}'", c.model.joints[m.primary].name)) {
                chains += 1;
            }
            assert!(c.model.mimic_of(m.primary).is_none(), "{}: a primary is independent", c.name);
        }
        assert_eq!(c.model.nq_tree, c.tree.nq);
        assert_eq!(c.model.nv_tree - c.model.nv, c.model.mimic_joints().len());
        assert!(c.model.warnings.iter().all(|w| !w.contains("mimics")), "{}: {:?}", c.name, c.model.warnings);
    }
    assert!(chains > 0, "no chain of mimics among the cases");
}

/// A two-link arm turning about y whose second joint mimics the first with multiplier −1 and an
/// offset: the second link keeps the orientation R_y(offset) and its centre of mass moves on a
/// circle of radius l1, so M = I1 + m1 c1² + m2 l1² (constant, no Coriolis) and gravity
/// g(q) = −9.81 (m1 c1 + m2 l1) cos q.
#[test]
fn two_link_arm_with_a_counter_rotating_mimic_is_a_parallelogram() {
    let (m1, c1, i1, m2, c2, i2, l1, off) = (1.3, 0.35, 0.02, 0.7, 0.25, 0.01, 0.8, 0.3);
    let xml = format!(
        r#"<robot name="parallelogram"><link name="base"/>
        <link name="a"><inertial><origin xyz="{c1} 0 0"/><mass value="{m1}"/><inertia ixx="0.01" iyy="{i1}" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
        <link name="b"><inertial><origin xyz="{c2} 0 0"/><mass value="{m2}"/><inertia ixx="0.01" iyy="{i2}" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
        <joint name="shoulder" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 1 0"/></joint>
        <joint name="elbow" type="continuous"><parent link="a"/><child link="b"/><origin xyz="{l1} 0 0"/><axis xyz="0 1 0"/>
          <mimic joint="shoulder" multiplier="-1" offset="{off}"/></joint></robot>"#
    );
    let model = model_from_urdf_str(&xml, "<parallelogram>", &mimic_opts(false)).unwrap();
    assert_eq!((model.nq, model.nv, model.nq_tree, model.nv_tree), (1, 1, 2, 2));
    assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    let mut data = Data::new(&model);
    let m_want = i1 + m1 * c1 * c1 + m2 * l1 * l1;
    let b = model.body_id("b").unwrap();
    for &q in &[-2.0, -0.4, 0.0, 0.9, 2.7] {
        let g_want = -9.81 * (m1 * c1 + m2 * l1) * f64::cos(q);
        let m = crba(&model, &mut data, &[q]).unwrap()[0];
        assert!((m - m_want).abs() < 1e-14, "M {m} vs {m_want}");
        let g = gravity_forces(&model, &mut data, &[q]).unwrap()[0];
        assert!((g - g_want).abs() < 1e-13, "g {g} vs {g_want}");
        for &(v, a) in &[(0.0, 0.0), (1.7, -0.6), (-3.0, 2.0)] {
            let tau = rnea(&model, &mut data, &[q], &[v], &[a]).unwrap()[0];
            assert!((tau - (m_want * a + g_want)).abs() < 1e-12, "τ at q {q}, v {v}, a {a}: {tau}");
            let c = coriolis_matrix(&model, &mut data, &[q], &[v]).unwrap()[0];
            assert!(c.abs() < 1e-13, "C {c}");
            let qdd = aba(&model, &mut data, &[q], &[v], &[tau], None).unwrap()[0];
            assert!((qdd - a).abs() < 1e-12);
            let ke = kinetic_energy(&model, &mut data, &[q], &[v]).unwrap();
            assert!((ke - 0.5 * m_want * v * v).abs() < 1e-13);
        }
        // the second link keeps its orientation R_y(offset); its origin is on the circle of radius l1
        forward_kinematics(&model, &mut data, &[q]).unwrap();
        let want = Transform::new(Mat3::from_rpy(0.0, off, 0.0), Vec3::new(l1 * f64::cos(q), 0.0, -l1 * f64::sin(q)));
        let got = data.o_m[b];
        for (x, y) in got.to_homogeneous().iter().flatten().zip(want.to_homogeneous().iter().flatten()) {
            assert!((x - y).abs() < 1e-14, "placement of b at q {q}");
        }
        // the world Jacobian of b: no rotation, its origin moving at l1 q̇ tangentially
        let j = frame_jacobian(&model, &mut data, &[q], model.frame_id("b").unwrap(), ReferenceFrame::LocalWorldAligned).unwrap();
        let want = [0.0, 0.0, 0.0, -l1 * f64::sin(q), 0.0, -l1 * f64::cos(q)];
        assert!(rel_err(j, &want) < 1e-14, "J {j:?} vs {want:?}");
    }
    // the mimic joint has no coordinate of its own
    let e = model.q_index(b).unwrap_err().to_string();
    assert!(e.contains("'elbow' is a mimic joint") && e.contains("copies joint 'shoulder'"), "{e}");
    assert_eq!(model.joint_dims(b).unwrap(), (0, 0));
    assert_eq!(model.mimic_joints(), &[model::Mimic { joint: b, primary: 1, multiplier: -1.0, offset: off }]);
    // body 0 and indices past the bodies are no joints: errors, not panics
    for bad in [0, 3] {
        let e = model.joint_dims(bad).unwrap_err().to_string();
        assert!(e.contains(&format!("body index {bad} is not a moving joint")), "{e}");
        assert!(model.q_index(bad).is_err() && model.v_index(bad).is_err());
    }
}

#[test]
fn chains_of_mimics_resolve_to_the_independent_primary() {
    let link = |n: &str| format!(r#"<link name="{n}"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>"#);
    let xml = format!(
        r#"<robot name="chain">{}{}{}{}
        <joint name="c" type="revolute"><parent link="l0"/><child link="l1"/><mimic joint="b" multiplier="3" offset="0.5"/><limit lower="-1" upper="1"/></joint>
        <joint name="b" type="revolute"><parent link="l0"/><child link="l2"/><mimic joint="a" multiplier="-2" offset="0.25"/><limit lower="-1" upper="1"/></joint>
        <joint name="a" type="prismatic"><parent link="l0"/><child link="l3"/><limit lower="-1" upper="1"/></joint></robot>"#,
        link("l0"),
        link("l1"),
        link("l2"),
        link("l3")
    );
    let model = model_from_urdf_str(&xml, "<chain>", &mimic_opts(false)).unwrap();
    let (a, b, c) = (model.joint_id("a").unwrap(), model.joint_id("b").unwrap(), model.joint_id("c").unwrap());
    // c = 3 b + 0.5 = 3 (−2 a + 0.25) + 0.5 = −6 a + 1.25
    assert_eq!(model.mimic_joints(), &[model::Mimic { joint: c, primary: a, multiplier: -6.0, offset: 1.25 }, model::Mimic { joint: b, primary: a, multiplier: -2.0, offset: 0.25 }]);
    assert_eq!((model.nq, model.nv), (1, 1));
    // a's limits narrowed by b's (−1 ≤ −2a + 0.25 ≤ 1: a ∈ [−0.375, 0.625]) and c's
    // (−1 ≤ −6a + 1.25 ≤ 1: a ∈ [0.041666…, 0.375])
    assert!((model.lower_position_limit[0] - 0.25 / 6.0).abs() < 1e-15 && (model.upper_position_limit[0] - 0.375).abs() < 1e-15);
    let mut data = Data::new(&model);
    forward_kinematics(&model, &mut data, &[0.2]).unwrap();
    // c's body turned by −6 · 0.2 + 1.25 about x
    let r = data.o_m[c].rot;
    assert!((r.0[1][1] - f64::cos(0.05)).abs() < 1e-15 && (r.0[2][1] - f64::sin(0.05)).abs() < 1e-15);
}

#[test]
fn tree_configuration_and_placements_follow_the_primaries() {
    for c in cases() {
        let (mut d, mut dt) = (Data::new(&c.model), Data::new(&c.tree));
        let mut rng = Rng::new(3);
        for _ in 0..STATES {
            let (q, _, _) = random_state(&c.model, &mut rng);
            let qt = c.q_tree(&q);
            let mut got = vec![0.0; c.model.nq_tree];
            c.model.coupling.as_ref().unwrap().tree_configuration(&q, &mut got);
            assert!(rel_err(&got, &qt) < 1e-15, "{}: q_tree", c.name);
            // the tree's coordinates stay within the mimic joints' own limits
            for b in 1..c.tree.n_bodies() {
                let j = &c.tree.joints[b];
                if j.nq() == 1 {
                    let (lo, hi) = (c.tree.lower_position_limit[j.idx_q], c.tree.upper_position_limit[j.idx_q]);
                    assert!(qt[j.idx_q] >= lo - 1e-12 && qt[j.idx_q] <= hi + 1e-12, "{}: joint {} at {} outside [{lo}, {hi}]", c.name, j.name, qt[j.idx_q]);
                }
            }
            forward_kinematics(&c.model, &mut d, &q).unwrap();
            update_frame_placements(&c.model, &mut d);
            forward_kinematics(&c.tree, &mut dt, &qt).unwrap();
            update_frame_placements(&c.tree, &mut dt);
            let placements = d.o_mf.clone();
            for (k, (x, y)) in placements.iter().zip(&dt.o_mf).enumerate() {
                let e = rel_err(&x.to_homogeneous().concat(), &y.to_homogeneous().concat());
                assert!(e < 1e-14, "{}: frame {k}: {e}", c.name);
                let one = frame_placement(&c.model, &mut d, &q, k).unwrap();
                assert!(rel_err(&one.to_homogeneous().concat(), &y.to_homogeneous().concat()) < 1e-14);
            }
        }
    }
}

#[test]
fn dynamics_are_the_tree_reduced_by_g() {
    for c in cases() {
        let (n, nt) = (c.model.nv, c.nt());
        let (mut d, mut dt) = (Data::new(&c.model), Data::new(&c.tree));
        let mut rng = Rng::new(5);
        for _ in 0..STATES {
            let (q, v, a) = random_state(&c.model, &mut rng);
            let (qt, vt, at) = (c.q_tree(&q), c.g_mul(&v), c.g_mul(&a));
            let arm = &c.model.armature;
            // RNEA (with f_ext), bias, gravity: Gᵀ τ_tree (+ armature a)
            let fext: Vec<Force> = (0..c.model.n_bodies()).map(|_| Force::from_slice(&std::array::from_fn::<f64, 6, _>(|_| rng.range(-2.0, 2.0)))).collect();
            let mut want = c.gt_mul(rnea_ext(&c.tree, &mut dt, &qt, &vt, &at, &fext).unwrap());
            for k in 0..n {
                want[k] += arm[k] * a[k];
            }
            let got = rnea_ext(&c.model, &mut d, &q, &v, &a, &fext).unwrap().to_vec();
            assert!(rel_err(&got, &want) < 1e-12, "{}: rnea_ext {}", c.name, rel_err(&got, &want));
            let want = c.gt_mul(bias_forces(&c.tree, &mut dt, &qt, &vt, None).unwrap());
            assert!(rel_err(bias_forces(&c.model, &mut d, &q, &v, None).unwrap(), &want) < 1e-12, "{}: bias", c.name);
            let want = c.gt_mul(gravity_forces(&c.tree, &mut dt, &qt).unwrap());
            assert!(rel_err(gravity_forces(&c.model, &mut d, &q).unwrap(), &want) < 1e-12, "{}: gravity", c.name);
            // M = Gᵀ M_tree G + diag(armature), CRBA = RNEA columns, symmetric
            let mut want = c.reduce(crba(&c.tree, &mut dt, &qt).unwrap());
            for k in 0..n {
                want[k * n + k] += arm[k];
            }
            let m = crba(&c.model, &mut d, &q).unwrap().to_vec();
            assert!(rel_err(&m, &want) < 1e-12, "{}: M {}", c.name, rel_err(&m, &want));
            assert!(rel_err(mass_matrix_rnea(&c.model, &mut d, &q).unwrap(), &m) < 1e-12, "{}: RNEA columns", c.name);
            assert!((0..n).all(|r| (0..n).all(|s| m[r * n + s] == m[s * n + r])), "{}: M symmetric", c.name);
            // C = Gᵀ C_tree G
            let want = c.reduce(coriolis_matrix(&c.tree, &mut dt, &qt, &vt).unwrap());
            assert!(rel_err(coriolis_matrix(&c.model, &mut d, &q, &v).unwrap(), &want) < 1e-12, "{}: C", c.name);
            // Jacobians = J_tree G, in every reference and for bodies
            for f in [c.model.frames.len() - 1, c.model.frames.len() / 2] {
                for r in [ReferenceFrame::Local, ReferenceFrame::World, ReferenceFrame::LocalWorldAligned] {
                    let want = c.columns(6, frame_jacobian(&c.tree, &mut dt, &qt, f, r).unwrap());
                    assert!(rel_err(frame_jacobian(&c.model, &mut d, &q, f, r).unwrap(), &want) < 1e-13, "{}: J {r:?}", c.name);
                    // ∂V/∂q = (∂V/∂q_tree) G
                    let (dvt, jt) = frame_velocity_derivatives(&c.tree, &mut dt, &qt, &vt, f, r).unwrap();
                    let (want_dv, want_j) = (c.columns(6, dvt), c.columns(6, jt));
                    let (dv, j) = frame_velocity_derivatives(&c.model, &mut d, &q, &v, f, r).unwrap();
                    assert!(rel_err(dv, &want_dv) < 1e-12 && rel_err(j, &want_j) < 1e-13, "{}: dV/dq {r:?}", c.name);
                }
            }
            let want = c.columns(6, body_jacobian(&c.tree, &mut dt, &qt, c.model.n_bodies() - 1).unwrap());
            assert!(rel_err(body_jacobian(&c.model, &mut d, &q, c.model.n_bodies() - 1).unwrap(), &want) < 1e-13);
            // the RNEA derivatives: Gᵀ D G
            let (dq, dv, mt) = rnea_derivatives(&c.tree, &mut dt, &qt, &vt, &at, Some(&fext)).unwrap();
            let (want_q, want_v, mut want_m) = (c.reduce(dq), c.reduce(dv), c.reduce(mt));
            for k in 0..n {
                want_m[k * n + k] += arm[k];
            }
            let (gq, gv, gm) = rnea_derivatives(&c.model, &mut d, &q, &v, &a, Some(&fext)).unwrap();
            assert!(rel_err(gq, &want_q) < 1e-11 && rel_err(gv, &want_v) < 1e-11 && rel_err(gm, &want_m) < 1e-11, "{}: rnea derivatives", c.name);
            assert!(rel_err(gravity_derivatives(&c.model, &mut d, &q).unwrap(), &c.reduce(gravity_derivatives(&c.tree, &mut dt, &qt).unwrap())) < 1e-11);
            // energies are the tree's
            let (t, u) = mechanical_energy(&c.model, &mut d, &q, &v).unwrap();
            let (tt, ut) = mechanical_energy(&c.tree, &mut dt, &qt, &vt).unwrap();
            let rotors: f64 = (0..n).map(|k| 0.5 * arm[k] * v[k] * v[k]).sum();
            assert!((t - tt - rotors).abs() < 1e-12 * (1.0 + t.abs()) && (u - ut).abs() < 1e-12 * (1.0 + u.abs()), "{}: energies", c.name);
            assert!((t - 0.5 * v.iter().zip(mat_vec(&m, &v)).map(|(a, b)| a * b).sum::<f64>()).abs() < 1e-11 * (1.0 + t), "{}: ½ vᵀ M v", c.name);
            let (h, ht) = (momentum(&c.model, &mut d, &q, &v).unwrap(), momentum(&c.tree, &mut dt, &qt, &vt).unwrap());
            assert!(rel_err(&h.to_array(), &ht.to_array()) < 1e-13);
            let (com, comt) = (center_of_mass(&c.model, &mut d, &q).unwrap(), center_of_mass(&c.tree, &mut dt, &qt).unwrap());
            assert!(rel_err(&com.0, &comt.0) < 1e-14);
            assert!((potential_energy(&c.model, &mut d, &q).unwrap() - ut).abs() < 1e-12 * (1.0 + ut.abs()));
            let _ = nt;
        }
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    for c in cases() {
        let n = c.model.nv;
        let mut d = Data::new(&c.model);
        let mut rng = Rng::new(8);
        for _ in 0..STATES {
            let (q, v, a) = random_state(&c.model, &mut rng);
            let tau = rnea(&c.model, &mut d, &q, &v, &a).unwrap().to_vec();
            let qdd = aba(&c.model, &mut d, &q, &v, &tau, None).unwrap().to_vec();
            assert!(rel_err(&qdd, &a) < 1e-9, "{}: aba(rnea(a)) {}", c.name, rel_err(&qdd, &a));
            let qdd2 = forward_dynamics_crba(&c.model, &mut d, &q, &v, &tau, None).unwrap().to_vec();
            assert!(rel_err(&qdd2, &a) < 1e-9, "{}: forward_dynamics_crba", c.name);
            // against a solve of M by elimination here
            let m = crba(&c.model, &mut d, &q).unwrap().to_vec();
            let b = bias_forces(&c.model, &mut d, &q, &v, None).unwrap().to_vec();
            let rhs: Vec<f64> = tau.iter().zip(&b).map(|(t, b)| t - b).collect();
            assert!(rel_err(&qdd, &solve(&m, &rhs)) < 1e-9, "{}: aba vs solve(M)", c.name);
            // with external wrenches
            let fext: Vec<Force> = (0..c.model.n_bodies()).map(|_| Force::from_slice(&std::array::from_fn::<f64, 6, _>(|_| rng.range(-2.0, 2.0)))).collect();
            let tau = rnea_ext(&c.model, &mut d, &q, &v, &a, &fext).unwrap().to_vec();
            assert!(rel_err(aba(&c.model, &mut d, &q, &v, &tau, Some(&fext)).unwrap(), &a) < 1e-9);
            // M⁻¹ M = I
            let minv = inverse_mass_matrix(&c.model, &mut d, &q).unwrap().to_vec();
            for r in 0..n {
                for s in 0..n {
                    let x: f64 = (0..n).map(|k| minv[r * n + k] * m[k * n + s]).sum();
                    assert!((x - if r == s { 1.0 } else { 0.0 }).abs() < 1e-9, "{}: (M⁻¹ M)[{r}, {s}] = {x}", c.name);
                }
            }
        }
    }
}

/// `q ⊕ (h e_k)`.
fn nudge(model: &Model, q: &[f64], k: usize, h: f64) -> Vec<f64> {
    let mut e = vec![0.0; model.nv];
    e[k] = h;
    let mut out = vec![0.0; model.nq];
    integrate(model, q, &e, 1.0, &mut out).unwrap();
    out
}

#[test]
fn derivatives_and_jacobians_agree_with_finite_differences_on_the_independent_coordinates() {
    let h = 1e-6;
    for c in cases() {
        let (model, n) = (&c.model, c.model.nv);
        let mut d = Data::new(model);
        let mut rng = Rng::new(11);
        let (q, v, a) = random_state(model, &mut rng);
        let tau = rnea(model, &mut d, &q, &v, &a).unwrap().to_vec();
        let (dq, dv, _) = rnea_derivatives(model, &mut d, &q, &v, &a, None).unwrap();
        let (dq, dv) = (dq.to_vec(), dv.to_vec());
        let (ddq, ddv, minv) = aba_derivatives(model, &mut d, &q, &v, &tau, None).unwrap();
        let (ddq, ddv, minv) = (ddq.to_vec(), ddv.to_vec(), minv.to_vec());
        let f = model.frames.len() - 1;
        let j = frame_jacobian(model, &mut d, &q, f, ReferenceFrame::LocalWorldAligned).unwrap().to_vec();
        let (dvdq, _) = frame_velocity_derivatives(model, &mut d, &q, &v, f, ReferenceFrame::LocalWorldAligned).unwrap();
        let dvdq = dvdq.to_vec();
        let mut worst = [0.0f64; 5];
        for k in 0..n {
            let (qp, qm) = (nudge(model, &q, k, h), nudge(model, &q, k, -h));
            let fd = |f: &mut dyn FnMut(&[f64]) -> Vec<f64>| -> Vec<f64> { f(&qp).iter().zip(f(&qm)).map(|(p, m)| (p - m) / (2.0 * h)).collect() };
            let col = |m: &[f64], rows: usize| -> Vec<f64> { (0..rows).map(|r| m[r * n + k]).collect() };
            let t = fd(&mut |x| rnea(model, &mut d, x, &v, &a).unwrap().to_vec());
            worst[0] = worst[0].max(rel_err(&col(&dq, n), &t));
            let t = fd(&mut |x| aba(model, &mut d, x, &v, &tau, None).unwrap().to_vec());
            worst[1] = worst[1].max(rel_err(&col(&ddq, n), &t));
            // the frame origin's velocity and the frame's rotation in world axes
            let p = fd(&mut |x| frame_placement(model, &mut d, x, f).unwrap().trans.0.to_vec());
            let (rp, rm) = (frame_placement(model, &mut d, &qp, f).unwrap().rot, frame_placement(model, &mut d, &qm, f).unwrap().rot);
            let dr = rp.mul_mat(&rm.transpose());
            let w = [(dr.0[2][1] - dr.0[1][2]) / (4.0 * h), (dr.0[0][2] - dr.0[2][0]) / (4.0 * h), (dr.0[1][0] - dr.0[0][1]) / (4.0 * h)];
            let jc = col(&j, 6);
            worst[2] = worst[2].max(rel_err(&jc, &[w[0], w[1], w[2], p[0], p[1], p[2]]));
            let t = fd(&mut |x| {
                let jx = frame_jacobian(model, &mut d, x, f, ReferenceFrame::LocalWorldAligned).unwrap().to_vec();
                mat_vec(&jx, &v)
            });
            worst[3] = worst[3].max(rel_err(&col(&dvdq, 6), &t));
            // ∂/∂v
            let mut vp = v.clone();
            vp[k] += h;
            let mut vm = v.clone();
            vm[k] -= h;
            let tp = rnea(model, &mut d, &q, &vp, &a).unwrap().to_vec();
            let tm = rnea(model, &mut d, &q, &vm, &a).unwrap().to_vec();
            let t: Vec<f64> = tp.iter().zip(&tm).map(|(p, m)| (p - m) / (2.0 * h)).collect();
            worst[4] = worst[4].max(rel_err(&col(&dv, n), &t));
            let ap = aba(model, &mut d, &q, &vp, &tau, None).unwrap().to_vec();
            let am = aba(model, &mut d, &q, &vm, &tau, None).unwrap().to_vec();
            let t: Vec<f64> = ap.iter().zip(&am).map(|(p, m)| (p - m) / (2.0 * h)).collect();
            worst[4] = worst[4].max(rel_err(&col(&ddv, n), &t));
        }
        // ∂q̈/∂τ = M⁻¹
        let m = crba(model, &mut d, &q).unwrap().to_vec();
        let x: Vec<f64> = (0..n * n).map(|i| (0..n).map(|k| minv[(i / n) * n + k] * m[k * n + i % n]).sum()).collect();
        let eye: Vec<f64> = (0..n * n).map(|i| if i / n == i % n { 1.0 } else { 0.0 }).collect();
        assert!(rel_err(&x, &eye) < 1e-9, "{}: M⁻¹", c.name);
        assert!(worst.iter().all(|&w| w < 2e-6), "{}: worst (∂τ/∂q, ∂q̈/∂q, J, ∂V/∂q, ∂/∂v) {worst:?}", c.name);
    }
}

#[test]
fn coriolis_identities_and_energy_rate() {
    let h = 1e-6;
    for c in cases() {
        let (model, n) = (&c.model, c.model.nv);
        let mut d = Data::new(model);
        let mut rng = Rng::new(13);
        for _ in 0..STATES {
            let (q, v, _) = random_state(model, &mut rng);
            // C v = c̃ − g
            let cm = coriolis_matrix(model, &mut d, &q, &v).unwrap().to_vec();
            let b = bias_forces(model, &mut d, &q, &v, None).unwrap().to_vec();
            let g = gravity_forces(model, &mut d, &q).unwrap().to_vec();
            let want: Vec<f64> = b.iter().zip(&g).map(|(b, g)| b - g).collect();
            assert!(rel_err(&mat_vec(&cm, &v), &want) < 1e-11, "{}: C v", c.name);
            // Ṁ − 2C skew, Ṁ by central differences along v
            let mut qp = vec![0.0; model.nq];
            let mut qm = vec![0.0; model.nq];
            integrate(model, &q, &v, h, &mut qp).unwrap();
            integrate(model, &q, &v, -h, &mut qm).unwrap();
            let mp = crba(model, &mut d, &qp).unwrap().to_vec();
            let mm = crba(model, &mut d, &qm).unwrap().to_vec();
            let scale = cm.iter().fold(1.0f64, |a, x| a.max(x.abs()));
            for r in 0..n {
                for s in 0..n {
                    let md = |r: usize, s: usize| (mp[r * n + s] - mm[r * n + s]) / (2.0 * h);
                    let x = md(r, s) - 2.0 * cm[r * n + s] + md(s, r) - 2.0 * cm[s * n + r];
                    assert!(x.abs() < 1e-6 * scale, "{}: (Ṁ − 2C) not skew at [{r}, {s}]: {x}", c.name);
                }
            }
            // dE/dt = τ·v along q̈ = ABA(τ): E at the states a time h before and after
            let tau: Vec<f64> = (0..n).map(|_| rng.range(-5.0, 5.0)).collect();
            let qdd = aba(model, &mut d, &q, &v, &tau, None).unwrap().to_vec();
            let energy = |d: &mut Data, s: f64| {
                let u: Vec<f64> = v.iter().zip(&qdd).map(|(v, a)| s * v + 0.5 * s * s * a).collect();
                let mut qs = vec![0.0; model.nq];
                integrate(model, &q, &u, 1.0, &mut qs).unwrap();
                let vs: Vec<f64> = v.iter().zip(&qdd).map(|(v, a)| v + s * a).collect();
                let (t, u) = mechanical_energy(model, d, &qs, &vs).unwrap();
                t + u
            };
            let rate = (energy(&mut d, h) - energy(&mut d, -h)) / (2.0 * h);
            let power: f64 = tau.iter().zip(&v).map(|(t, v)| t * v).sum();
            assert!((rate - power).abs() < 1e-5 * (1.0 + power.abs()), "{}: dE/dt {rate} vs τ·v {power}", c.name);
        }
    }
}

#[test]
fn batched_lanes_equal_single_calls_bit_for_bit() {
    for c in cases() {
        let model = &c.model;
        assert!(!simd::lanes::supports(model), "coupled models take the single-state path");
        let mut d = Data::new(model);
        let mut ws = AbaLaneData::new(model);
        let mut rng = Rng::new(17);
        let states: Vec<_> = (0..LANES).map(|_| random_state(model, &mut rng)).collect();
        let q: [&[f64]; LANES] = std::array::from_fn(|l| states[l].0.as_slice());
        let v: [&[f64]; LANES] = std::array::from_fn(|l| states[l].1.as_slice());
        let a: [&[f64]; LANES] = std::array::from_fn(|l| states[l].2.as_slice());
        let mut out = vec![vec![0.0; model.nv]; LANES];
        {
            let [o0, o1, o2, o3] = &mut out[..] else { unreachable!() };
            rnea_lanes(model, ws.rnea_data(), q, v, a, [o0, o1, o2, o3]).unwrap();
        }
        for l in 0..LANES {
            let want = rnea(model, &mut d, q[l], v[l], a[l]).unwrap();
            assert!(out[l].iter().zip(want).all(|(x, y)| x.to_bits() == y.to_bits()), "{}: rnea lane {l}", c.name);
        }
        {
            let [o0, o1, o2, o3] = &mut out[..] else { unreachable!() };
            aba_lanes(model, &mut ws, q, v, a, [o0, o1, o2, o3]).unwrap();
        }
        for l in 0..LANES {
            let want = aba(model, &mut d, q[l], v[l], a[l], None).unwrap();
            assert!(out[l].iter().zip(want).all(|(x, y)| x.to_bits() == y.to_bits()), "{}: aba lane {l}", c.name);
        }
    }
}

#[test]
fn configuration_operations_work_on_the_independent_coordinates() {
    for c in cases() {
        let model = &c.model;
        let mut rng = Rng::new(19);
        let (q0, v, _) = random_state(model, &mut rng);
        let mut q1 = vec![0.0; model.nq];
        integrate(model, &q0, &v, 0.3, &mut q1).unwrap();
        let mut back = vec![0.0; model.nv];
        difference(model, &q0, &q1, &mut back).unwrap();
        let want: Vec<f64> = v.iter().map(|x| 0.3 * x).collect();
        assert!(rel_err(&back, &want) < 1e-10, "{}: difference(integrate)", c.name);
        // integrating the model moves each mimic joint by multiplier × its primary's motion: the
        // tree's q_tree(q1) is q_tree(q0) integrated by G v
        let (qt0, qt1, vt) = (c.q_tree(&q0), c.q_tree(&q1), c.g_mul(&v));
        let mut want = vec![0.0; c.tree.nq];
        integrate(&c.tree, &qt0, &vt, 0.3, &mut want).unwrap();
        assert!(rel_err(&qt1, &want) < 1e-12, "{}: integrate on the tree", c.name);
        let mut n = vec![0.0; model.nq];
        neutral(model, &mut n).unwrap();
        let mut nt = vec![0.0; c.tree.nq];
        neutral(&c.tree, &mut nt).unwrap();
        let ot = c.q_tree(&n);
        for b in 1..c.tree.n_bodies() {
            let j = &c.tree.joints[b];
            let want = if model.mimic_of(b).is_some() { ot[j.idx_q] } else { nt[j.idx_q] };
            assert_eq!(ot[j.idx_q], want);
            match model.mimic_of(b) {
                Some(m) => {
                    assert_eq!(model.joint_dims(b).unwrap(), (0, 0));
                    let e = model.v_index(b).unwrap_err().to_string();
                    assert!(e.contains(&format!("copies joint '{}'", model.joints[m.primary].name)), "{e}");
                }
                None => assert_eq!(model.joint_dims(b).unwrap(), (j.nq(), j.nv())),
            }
        }
        let mut qn = q1.clone();
        normalize(model, &mut qn).unwrap();
        assert!(rel_err(&qn, &q1) < 1e-12);
    }
}

#[test]
fn step_and_its_linearisation_take_the_coupled_dynamics() {
    for c in cases().into_iter().take(4) {
        let (model, n) = (&c.model, c.model.nv);
        let mut d = Data::new(model);
        let mut rng = Rng::new(23);
        let (q, v, _) = random_state(model, &mut rng);
        let tau: Vec<f64> = (0..n).map(|_| rng.range(-2.0, 2.0)).collect();
        let dt = 1e-3;
        let (mut q1, mut v1) = (vec![0.0; model.nq], vec![0.0; n]);
        step(model, &mut d, &q, &v, &tau, dt, Integrator::Euler, &StepOptions::default(), &mut q1, &mut v1).unwrap();
        let qdd = aba(model, &mut d, &q, &v, &tau, None).unwrap().to_vec();
        let want_v: Vec<f64> = v.iter().zip(&qdd).map(|(v, a)| v + dt * a).collect();
        let mut want_q = vec![0.0; model.nq];
        integrate(model, &q, &v, dt, &mut want_q).unwrap();
        assert!(rel_err(&v1, &want_v) < 1e-14 && rel_err(&q1, &want_q) < 1e-14, "{}: Euler step", c.name);
        // the linearised RK4 step against central differences of the step
        let (a_mat, b_mat) = linearize_step(model, &mut d, &q, &v, &tau, dt, Integrator::Rk4, &StepOptions::default()).unwrap();
        let (a_mat, b_mat) = (a_mat.to_vec(), b_mat.to_vec());
        let h = 1e-6;
        let mut base = (vec![0.0; model.nq], vec![0.0; n]);
        step(model, &mut d, &q, &v, &tau, dt, Integrator::Rk4, &StepOptions::default(), &mut base.0, &mut base.1).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..2 * n {
            let run = |d: &mut Data, s: f64| -> Vec<f64> {
                let (mut qs, mut vs) = (q.clone(), v.clone());
                if k < n {
                    qs = nudge(model, &q, k, s);
                } else {
                    vs[k - n] += s;
                }
                let (mut q1, mut v1) = (vec![0.0; model.nq], vec![0.0; n]);
                step(model, d, &qs, &vs, &tau, dt, Integrator::Rk4, &StepOptions::default(), &mut q1, &mut v1).unwrap();
                let mut dq = vec![0.0; n];
                difference(model, &base.0, &q1, &mut dq).unwrap();
                dq.into_iter().chain(v1.iter().zip(&base.1).map(|(a, b)| a - b)).collect()
            };
            let (p, m) = (run(&mut d, h), run(&mut d, -h));
            let fd: Vec<f64> = p.iter().zip(&m).map(|(p, m)| (p - m) / (2.0 * h)).collect();
            let col: Vec<f64> = (0..2 * n).map(|r| a_mat[r * 2 * n + k]).collect();
            worst = worst.max(rel_err(&col, &fd));
        }
        assert!(worst < 1e-6, "{}: linearize_step A vs finite differences {worst}", c.name);
        assert_eq!(b_mat.len(), 2 * n * n);
    }
}
