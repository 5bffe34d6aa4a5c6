//! The body of the `collada` fuzz target (fuzz/fuzz_targets/collada.rs), shared with the tests in
//! `collada.rs` that run it on the seeds (`fuzz/seeds/collada/`) and on the malformed-file suite.
//!
//! [`run`]: the bytes through the COLLADA reader, and
//! every mesh read through the convex hull of its vertices. A panic is a finding, and so is an
//! accepted mesh with no faces, a face index out of range, a non-finite or out-of-bounds vertex,
//! a hull vertex that is not a vertex of the mesh, and an error that is not an `Error::Mesh` with
//! a message.

#![allow(dead_code)]

use treedyn::io::collada::parse_collada;
use treedyn::io::mesh::{convex_hull_vertices, MAX_COORDINATE};
use treedyn::Error;

/// Parses `bytes` as a COLLADA file; panics on a finding.
pub fn run(bytes: &[u8]) {
    let mesh = match parse_collada(bytes, "fuzz") {
        Ok(m) => m,
        Err(e) => {
            assert!(matches!(e, Error::Mesh { .. }) && e.to_string().len() > "fuzz: ".len(), "{e:?}");
            return;
        }
    };
    let n = mesh.vertices.len();
    assert!(n > 0 && !mesh.faces.is_empty());
    assert!(mesh.faces.iter().flatten().all(|&i| i < n), "face index out of range");
    assert!(mesh.vertices.iter().all(|v| v.0.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE)));
    if n > 20_000 {
        return; // keep the work per input small
    }
    match convex_hull_vertices(&mesh.vertices, "fuzz") {
        Ok(h) => assert!(h.iter().all(|v| mesh.vertices.contains(v)), "a hull vertex that is not a mesh vertex"),
        Err(e) => assert!(matches!(e, Error::Mesh { .. }) && !e.to_string().is_empty(), "{e:?}"),
    }
}
