//! The body of the `urdf` fuzz target (fuzz/fuzz_targets/urdf.rs), shared with the regression test
//! `fuzz_regressions.rs` that replays the inputs kept in `tests/fuzz_regressions/urdf/`.
//!
//! [`run`]: any text through the URDF reader, with and without a floating base and mimic couplings
//! (`UrdfOptions::mimic`). [`run_tree`]: the
//! bytes drive a generator of URDF trees (every joint type, omitted elements, zero, tiny, huge,
//! negative and non-finite numbers), which reaches the model building and the algorithms far more
//! often than mutated text does. A panic is a finding, and
//! so is an accepted model that breaks the model's invariants (finite inertias and placements,
//! parents before children, consistent sizes) or, when its numbers are moderate, whose RNEA at the
//! neutral configuration is not finite or whose ABA there is neither finite nor `Error::Singular`.

#![allow(dead_code)] // each fuzz target uses one entry point

use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::*;

/// Checks an accepted model; panics on a broken invariant.
pub fn check_model(m: &Model) {
    let nb = m.n_bodies();
    assert!(nb >= 1 && m.parent.len() == nb && m.joints.len() == nb && m.inertias.len() == nb);
    assert_eq!(m.joints[1..].iter().map(|j| j.nq()).sum::<usize>(), m.nq_tree);
    assert_eq!(m.joints[1..].iter().map(|j| j.nv()).sum::<usize>(), m.nv_tree);
    // the model's coordinates: every joint's but the mimic joints' (one each)
    assert_eq!((1..nb).map(|i| m.joint_dims(i).unwrap().0).sum::<usize>(), m.nq);
    assert_eq!((1..nb).map(|i| m.joint_dims(i).unwrap().1).sum::<usize>(), m.nv);
    assert_eq!(m.nq_tree - m.nq, m.mimic_joints().len());
    for x in m.mimic_joints() {
        assert!(m.joint_dims(x.primary).unwrap() == (1, 1) && x.multiplier.is_finite() && x.offset.is_finite());
        assert!(m.mimic_of(x.primary).is_none() && m.q_index(x.joint).is_err());
    }
    assert!([m.lower_position_limit.len(), m.upper_position_limit.len(), m.spring_reference.len()].iter().all(|&l| l == m.nq));
    assert!([m.velocity_limit.len(), m.effort_limit.len(), m.damping.len(), m.friction.len(), m.armature.len()].iter().all(|&l| l == m.nv));
    // every free-flyer and ball joint has its quaternion registered (check_q, normalize)
    let with_quaternion: Vec<(usize, usize)> =
        (1..nb).filter_map(|i| m.joints[i].model.quaternion_index().map(|k| (i, m.q_index(i).unwrap() + k))).collect();
    assert_eq!(m.quaternions, with_quaternion);
    for i in 1..nb {
        assert!(m.parent[i] < i, "body {i} has parent {}", m.parent[i]);
        let p = &m.joints[i].placement;
        assert!(p.rot.is_finite() && p.trans.is_finite(), "joint {i} placement");
    }
    for (i, inertia) in m.inertias.iter().enumerate() {
        assert!(inertia.mass >= 0.0 && inertia.mass.is_finite(), "body {i} mass {}", inertia.mass);
        assert!(inertia.h.is_finite() && inertia.i_o.is_finite(), "body {i} inertia");
    }
    for f in &m.frames {
        assert!(f.body < nb && f.placement.rot.is_finite() && f.placement.trans.is_finite(), "frame {}", f.name);
    }
    assert!(m.parent_dof.iter().enumerate().all(|(k, &p)| p == model::NO_PARENT || p < k));
    assert!(m.subtree_size.iter().enumerate().all(|(k, &s)| s >= 1 && k + s <= m.nv_tree));
    for w in &m.warnings {
        assert!(!w.is_empty());
    }
    let moderate = m.inertias.iter().all(|i| i.mass <= 1e6 && i.h.norm() <= 1e6 && i.i_o.0.iter().flatten().all(|x| x.abs() <= 1e6))
        && m.joints.iter().all(|j| j.placement.trans.norm() <= 1e3);
    if m.nv > 64 || nb > 128 {
        return; // Data holds nv × nv matrices: keep the work per input small
    }
    let mut data = Data::new(m);
    let mut q = vec![0.0; m.nq];
    neutral(m, &mut q).expect("neutral");
    let z = vec![0.0; m.nv];
    // τ overflows for absurd (accepted) masses such as 1.7e308 kg: an Overflow error, never inf
    let tau = match rnea(m, &mut data, &q, &z, &z) {
        Ok(t) => {
            assert!(t.iter().all(|x| x.is_finite()), "rnea at neutral returned {t:?}");
            t.to_vec()
        }
        Err(Error::Overflow { .. }) if !moderate => z.clone(),
        Err(e) => panic!("rnea at neutral: {e}"),
    };
    match aba(m, &mut data, &q, &z, &tau, None) {
        Ok(a) => assert!(a.iter().all(|x| x.is_finite()), "aba at neutral returned {a:?}"),
        Err(Error::Singular { .. }) => {}
        Err(Error::Overflow { .. }) if !moderate => {}
        Err(e) => panic!("aba at neutral: {e}"),
    }
}

/// Reads `bytes` as a URDF (lossy UTF-8) with and without a floating base and mimic couplings;
/// panics on a finding.
pub fn run(bytes: &[u8]) {
    let xml = String::from_utf8_lossy(bytes);
    for (floating_base, mimic) in [(false, false), (true, false), (false, true)] {
        let opts = UrdfOptions { floating_base, mimic, ..Default::default() };
        match model_from_urdf_str(&xml, "fuzz.urdf", &opts) {
            Ok(m) => check_model(&m),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}

/// Reads the fuzzer's bytes; zeros once exhausted.
struct Bytes<'a>(&'a [u8]);

impl Bytes<'_> {
    fn byte(&mut self) -> u8 {
        match self.0.split_first() {
            Some((&b, rest)) => {
                self.0 = rest;
                b
            }
            None => 0,
        }
    }
    /// A number as URDF text: ordinary values mostly, now and then an extreme or broken one.
    fn num(&mut self) -> String {
        match self.byte() {
            0..=159 => format!("{}", (self.byte() as i8) as f64 / 32.0),
            160..=199 => format!("{:e}", (self.byte() as f64 + 1.0) * 10f64.powi(self.byte() as i32 % 40 - 20)),
            200 => "0".into(),
            201 => "-0".into(),
            202 => "1e-300".into(),
            203 => "1e300".into(),
            204 => "-1e300".into(),
            205 => "1.7e308".into(),
            206 => "5e-324".into(),
            207 => "nan".into(),
            208 => "inf".into(),
            209 => "1e400".into(),
            210 => "".into(),
            211 => "1,5".into(),
            212 => "${x}".into(),
            213 => format!("{:e}", -((self.byte() as f64) * 10f64.powi(self.byte() as i32 % 20))),
            _ => {
                let mut b = [0u8; 8];
                for x in &mut b {
                    *x = self.byte();
                }
                format!("{:e}", f64::from_le_bytes(b))
            }
        }
    }
    fn vec3(&mut self) -> String {
        if self.byte() == 255 {
            return format!("{} {}", self.num(), self.num()); // wrong count
        }
        format!("{} {} {}", self.num(), self.num(), self.num())
    }
    fn chance(&mut self, in_256: u8) -> bool {
        self.byte() < in_256
    }
}

/// A URDF tree generated from `bytes`.
pub fn generate_tree(bytes: &[u8]) -> (String, bool) {
    let mut b = Bytes(bytes);
    let n = 1 + b.byte() as usize % 10;
    let floating_base = b.chance(64);
    let mut links = Vec::new();
    for i in 0..n {
        let mut l = format!("<link name=\"l{i}\">");
        if b.chance(220) {
            l += "<inertial>";
            if b.chance(128) {
                l += &format!("<origin xyz=\"{}\" rpy=\"{}\"/>", b.vec3(), b.vec3());
            }
            if b.chance(240) {
                l += &format!("<mass value=\"{}\"/>", b.num());
            }
            if b.chance(230) {
                // a box of random size (consistent) or six arbitrary numbers
                if b.chance(160) {
                    let m = (b.byte() as f64 + 1.0) / 16.0;
                    let (x, y, z) = ((b.byte() as f64 + 1.0) / 64.0, (b.byte() as f64 + 1.0) / 64.0, (b.byte() as f64 + 1.0) / 64.0);
                    l += &format!(
                        "<inertia ixx=\"{}\" iyy=\"{}\" izz=\"{}\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/>",
                        m * (y * y + z * z) / 12.0,
                        m * (x * x + z * z) / 12.0,
                        m * (x * x + y * y) / 12.0
                    );
                } else {
                    l += &format!(
                        "<inertia ixx=\"{}\" iyy=\"{}\" izz=\"{}\" ixy=\"{}\" ixz=\"{}\" iyz=\"{}\"/>",
                        b.num(), b.num(), b.num(), b.num(), b.num(), b.num()
                    );
                }
            }
            l += "</inertial>";
        }
        if b.chance(40) {
            l += "<collision><geometry><mesh filename=\"package://p/m.stl\"/></geometry></collision>";
        }
        l += "</link>";
        links.push(l);
    }
    const TYPES: [&str; 8] = ["revolute", "continuous", "prismatic", "fixed", "floating", "planar", "revolute", "spherical"];
    let mut joints = Vec::new();
    for i in 1..n {
        let parent = if b.chance(250) { b.byte() as usize % i } else { b.byte() as usize % n }; // now and then a cycle
        let child = if b.chance(252) { i } else { b.byte() as usize % n };
        let kind = TYPES[b.byte() as usize % TYPES.len()];
        let mut j = format!("<joint name=\"j{i}\" type=\"{kind}\"><parent link=\"l{parent}\"/><child link=\"l{child}\"/>");
        if b.chance(200) {
            j += &format!("<origin xyz=\"{}\" rpy=\"{}\"/>", b.vec3(), b.vec3());
        }
        if b.chance(200) {
            j += &match b.byte() % 4 {
                0 => "<axis xyz=\"0 0 1\"/>".to_string(),
                1 => "<axis xyz=\"1 0 0\"/>".to_string(),
                _ => format!("<axis xyz=\"{}\"/>", b.vec3()),
            };
        }
        if b.chance(180) {
            j += "<limit";
            for attr in ["lower", "upper", "effort", "velocity"] {
                if b.chance(220) {
                    j += &format!(" {attr}=\"{}\"", b.num());
                }
            }
            j += "/>";
        }
        if b.chance(60) {
            j += &format!("<dynamics damping=\"{}\" friction=\"{}\"/>", b.num(), b.num());
        }
        if b.chance(20) {
            j += &format!("<mimic joint=\"j{}\" multiplier=\"{}\"/>", 1 + b.byte() as usize % n, b.num());
        }
        j += "</joint>";
        joints.push(j);
    }
    let mut xml = String::from("<robot name=\"generated\">\n");
    // links first, joints first, or interleaved
    match b.byte() % 3 {
        0 => links.iter().chain(&joints).for_each(|e| xml += &format!("{e}\n")),
        1 => joints.iter().chain(&links).for_each(|e| xml += &format!("{e}\n")),
        _ => {
            for k in 0..links.len().max(joints.len()) {
                for e in [joints.get(k), links.get(k)].into_iter().flatten() {
                    xml += &format!("{e}\n");
                }
            }
        }
    }
    xml += "</robot>\n";
    (xml, floating_base)
}

/// Reads the URDF tree that `bytes` generate; panics on a finding.
pub fn run_tree(bytes: &[u8]) {
    let (xml, floating_base) = generate_tree(bytes);
    for mimic in [false, true] {
        let opts = UrdfOptions { floating_base, mimic, ..Default::default() };
        match model_from_urdf_str(&xml, "tree.urdf", &opts) {
            Ok(m) => check_model(&m),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}
