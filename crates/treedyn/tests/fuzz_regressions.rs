//! Replays every input the fuzzers found a problem with (kept in `tests/fuzz_regressions/<target>/`)
//! through the same harness as the fuzz targets in `fuzz/`: each must now end in a clean `Ok` or
//! `Err`, with the harness's checks (finite results, `Error::Singular` on a singular M) holding.

#[path = "fuzz_harness/algorithms.rs"]
mod algorithms;
#[path = "fuzz_harness/collada.rs"]
mod collada;
#[path = "fuzz_harness/mjcf.rs"]
mod mjcf;
#[path = "fuzz_harness/urdf.rs"]
mod urdf;

use std::path::PathBuf;

fn inputs(target: &str) -> Vec<(String, Vec<u8>)> {
    files(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz_regressions").join(target))
}

fn files(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
        .collect();
    out.sort();
    assert!(!out.is_empty(), "no regression inputs in {}", dir.display());
    out
}

#[test]
fn algorithms_crash_inputs_are_handled() {
    for (name, bytes) in inputs("algorithms") {
        let r = std::panic::catch_unwind(|| algorithms::run(&bytes));
        assert!(r.is_ok(), "fuzz regression input '{name}' fails again");
    }
}

#[test]
fn urdf_tree_crash_inputs_are_handled() {
    for (name, bytes) in inputs("urdf_tree") {
        let r = std::panic::catch_unwind(|| urdf::run_tree(&bytes));
        assert!(r.is_ok(), "fuzz regression input '{name}' fails again");
    }
}

#[test]
fn urdf_harness_passes_on_the_seeds_and_the_malformed_suite() {
    // the harness's own checks hold on the fuzzer's seed corpus and on every suite file
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for dir in [root.join("../../fuzz/seeds/urdf"), root.join("tests/malformed")] {
        for (name, bytes) in files(&dir) {
            let r = std::panic::catch_unwind(|| urdf::run(&bytes));
            assert!(r.is_ok(), "the urdf fuzz harness fails on '{name}'");
        }
    }
}

#[test]
fn mjcf_harness_passes_on_the_seeds_and_the_malformed_suite() {
    // the mjcf fuzz target's checks hold on its seed corpus and on every malformed-MJCF file
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for dir in [root.join("../../fuzz/seeds/mjcf"), root.join("tests/malformed_mjcf")] {
        for (name, bytes) in files(&dir) {
            let r = std::panic::catch_unwind(|| mjcf::run(&bytes));
            assert!(r.is_ok(), "the mjcf fuzz harness fails on '{name}'");
        }
    }
}

#[test]
fn collada_harness_passes_on_the_seeds() {
    // the collada fuzz target's checks hold on its seed corpus, and every seed reads (the
    // malformed-COLLADA suite runs it too: tests/collada.rs)
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let seeds = files(&root.join("../../fuzz/seeds/collada"));
    assert!(seeds.len() >= 3);
    for (name, bytes) in seeds {
        assert!(treedyn::io::collada::parse_collada(&bytes, &name).is_ok(), "seed '{name}' does not read");
        let r = std::panic::catch_unwind(|| collada::run(&bytes));
        assert!(r.is_ok(), "the collada fuzz harness fails on '{name}'");
    }
}

#[test]
fn difference_rejects_a_zero_quaternion() {
    // the first finding of the algorithms fuzzer: difference(q0, q1) with q1 = 0 gave NaN
    let xml = treedyn::io::bundled::bundled_urdf("floating_body").unwrap();
    let opts = treedyn::urdf::UrdfOptions { floating_base: true, ..Default::default() };
    let m = treedyn::urdf::model_from_urdf_str(xml, "floating_body.urdf", &opts).unwrap();
    let mut q0 = vec![0.0; 7];
    treedyn::neutral(&m, &mut q0).unwrap();
    let mut out = vec![0.0; 6];
    let e = treedyn::difference(&m, &q0, &[0.0; 7], &mut out).unwrap_err().to_string();
    assert!(e.contains("argument 'q1'") && e.contains("quaternion of joint 'root_joint'") && e.contains("is zero"), "{e}");
    let e = treedyn::difference(&m, &[0.0; 7], &q0, &mut out).unwrap_err().to_string();
    assert!(e.contains("argument 'q0'"), "{e}");
}
