//! The body of the `mjcf` fuzz target (fuzz/fuzz_targets/mjcf.rs), shared with the regression
//! test `fuzz_regressions.rs`: any text through the MJCF reader, with and without `strict`, and with
//! `mimic` (equality joint constraints as couplings). A
//! panic is a finding, and so is an accepted model that breaks the model's invariants (the
//! checks of the URDF harness: finite inertias and placements, parents before children,
//! consistent sizes, a finite RNEA and an ABA finite or `Error::Singular` at the neutral
//! configuration when the numbers are moderate).

#![allow(dead_code)] // each fuzz target uses one entry point

use treedyn::io::mjcf::{model_from_mjcf_str, MjcfOptions};

use super::urdf::check_model;

/// Reads `bytes` as an MJCF (lossy UTF-8), lenient, strict and with mimic couplings; panics on a
/// finding.
pub fn run(bytes: &[u8]) {
    let xml = String::from_utf8_lossy(bytes);
    for (strict, mimic) in [(false, false), (true, false), (false, true)] {
        match model_from_mjcf_str(&xml, "fuzz.xml", &MjcfOptions { strict, mimic }) {
            Ok(m) => {
                check_model(&m);
                assert_eq!(m.stiffness.len(), m.nv);
                assert_eq!(m.spring_reference.len(), m.nq);
            }
            Err(e) => assert!(!e.to_string().is_empty()),
        }
    }
}
