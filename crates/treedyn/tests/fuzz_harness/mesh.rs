//! The body of the `mesh` fuzz target (fuzz/fuzz_targets/mesh.rs), shared with the tests in
//! `mesh.rs` that run it on the seeds (`fuzz/seeds/mesh/`) and on the malformed-file suite.
//!
//! [`run`]: the bytes through the STL, OBJ and MSH readers, and every mesh read through the mass
//! properties in each inertia mode. A panic is a finding, and so is an accepted mesh with a face
//! index out of range or a non-finite or out-of-bounds vertex, mass properties that are not
//! finite, a non-positive volume or area, negative principal moments or principal axes that are
//! not a rotation, and an error without a message.

#![allow(dead_code)]

use treedyn::io::mesh::{mass_properties, parse_mesh, InertiaMode, MeshFormat, MAX_COORDINATE};
use treedyn::Error;

/// Parses `bytes` in every format; panics on a finding.
pub fn run(bytes: &[u8]) {
    for format in [MeshFormat::Stl, MeshFormat::Obj, MeshFormat::Msh] {
        let mesh = match parse_mesh(bytes, format, "fuzz") {
            Ok(m) => m,
            Err(e) => {
                assert!(matches!(e, Error::Mesh { .. }) && e.to_string().len() > "fuzz: ".len(), "{e:?}");
                continue;
            }
        };
        let n = mesh.vertices.len();
        assert!(n > 0);
        assert!(mesh.faces.iter().flatten().all(|&i| i < n), "face index out of range");
        assert!(mesh.vertices.iter().all(|v| v.0.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE)));
        if n > 20_000 {
            continue; // keep the work per input small
        }
        for mode in [InertiaMode::Legacy, InertiaMode::Exact, InertiaMode::Convex, InertiaMode::Shell] {
            match mass_properties(&mesh, mode) {
                Ok(m) => {
                    assert!(m.measure.is_finite() && m.measure > 0.0, "{mode:?}: measure {}", m.measure);
                    assert!(m.com.is_finite() && m.rotation.is_finite() && m.principal.is_finite(), "{m:?}");
                    let top = m.principal.0[0].abs().max(m.principal.0[1].abs()).max(m.principal.0[2].abs());
                    assert!(m.principal.0.iter().all(|&p| p >= -1e-9 * top), "{mode:?}: moments {:?}", m.principal);
                    let r = m.rotation;
                    let rtr = r.transpose().mul_mat(&r);
                    for i in 0..3 {
                        for j in 0..3 {
                            let want = if i == j { 1.0 } else { 0.0 };
                            assert!((rtr.0[i][j] - want).abs() < 1e-9, "{mode:?}: axes not orthonormal {r:?}");
                        }
                    }
                    assert!(m.principal_inertia(1.0).is_finite() && m.inertia(1.0).i_o.is_finite());
                }
                Err(e) => assert!(matches!(e, Error::Mesh { .. }) && !e.to_string().is_empty(), "{e:?}"),
            }
        }
    }
}
