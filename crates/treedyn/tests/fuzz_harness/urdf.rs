//! The body of the `urdf` fuzz target (fuzz/fuzz_targets/urdf.rs), shared with the regression test
//! `fuzz_regressions.rs` that replays the inputs kept in `tests/fuzz_regressions/urdf/`.
//!
//! Any text through the URDF reader, with and without a floating base. A panic is a finding, and
//! so is an accepted model that breaks the model's invariants (finite inertias and placements,
//! parents before children, consistent sizes) or, when its numbers are moderate, whose RNEA at the
//! neutral configuration is not finite or whose ABA there is neither finite nor `Error::Singular`.

use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::*;

/// Checks an accepted model; panics on a broken invariant.
fn check_model(m: &Model) {
    let nb = m.n_bodies();
    assert!(nb >= 1 && m.parent.len() == nb && m.joints.len() == nb && m.inertias.len() == nb);
    assert_eq!(m.joints[1..].iter().map(|j| j.nq()).sum::<usize>(), m.nq);
    assert_eq!(m.joints[1..].iter().map(|j| j.nv()).sum::<usize>(), m.nv);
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
    assert!(m.subtree_size.iter().enumerate().all(|(k, &s)| s >= 1 && k + s <= m.nv));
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
    let tau = rnea(m, &mut data, &q, &z, &z).expect("rnea at neutral").to_vec();
    if moderate {
        assert!(tau.iter().all(|x| x.is_finite()), "rnea at neutral: {tau:?}");
    }
    match aba(m, &mut data, &q, &z, &tau, None) {
        Ok(a) => {
            if moderate {
                assert!(a.iter().all(|x| x.is_finite()), "aba at neutral: {a:?}");
            }
        }
        Err(Error::Singular { .. }) => {}
        Err(e) => panic!("aba at neutral: {e}"),
    }
}

/// Reads `bytes` as a URDF (lossy UTF-8) both ways; panics on a finding.
pub fn run(bytes: &[u8]) {
    let xml = String::from_utf8_lossy(bytes);
    for floating_base in [false, true] {
        let opts = UrdfOptions { floating_base, ..Default::default() };
        match model_from_urdf_str(&xml, "fuzz.urdf", &opts) {
            Ok(m) => check_model(&m),
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}
