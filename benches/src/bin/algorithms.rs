//! Fast plain-timing mode of the treedyn-vs-Pinocchio benchmark: ns per call of each algorithm on
//! each model, as JSON on stdout. Same scheme as benches/pinocchio/timings.cpp: after a warm-up
//! pass, each repeat cycles through all the states enough times to last about `--min-ms` ms; the
//! result is the median over `--repeats` repeats.
//!
//! Usage: `cargo run --release -p treedyn-benches --bin algorithms -- [--states DIR]
//! [--variant NAME] [--repeats R] [--min-ms MS] [--only MODEL,...] [--algs KEY,...]`
//! (states: `--states`, else `$TREEDYN_BENCH_STATES`, else `bench/states` of the repository).

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use treedyn_benches::{call, dispatch, read_all_states, states_dir, target_features, Bench, ALGORITHMS};

/// ns per call of algorithm `A`, cycling over all states.
fn time_algorithm<const A: usize>(b: &mut Bench, repeats: usize, min_ms: f64) -> f64 {
    let n = b.states.count;
    let t0 = Instant::now();
    for k in 0..n {
        black_box(call::<A>(b, k)); // warm-up pass
    }
    let pass_ns = (t0.elapsed().as_secs_f64() * 1e9).max(1.0);
    let passes = ((min_ms * 1e6 / pass_ns) as usize).max(1);
    let mut per_call: Vec<f64> = (0..repeats)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..passes {
                for k in 0..n {
                    black_box(call::<A>(b, k));
                }
            }
            t.elapsed().as_secs_f64() * 1e9 / (passes * n) as f64
        })
        .collect();
    per_call.sort_by(|x, y| x.partial_cmp(y).unwrap());
    per_call[per_call.len() / 2]
}

fn main() {
    let mut dir: Option<PathBuf> = None;
    let mut variant = String::from("treedyn");
    let mut repeats = 7usize;
    let mut min_ms = 20.0f64;
    let mut only: Option<Vec<String>> = None;
    let mut algs: Option<Vec<String>> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| panic!("missing value after {a}"));
        match a.as_str() {
            "--states" => dir = Some(PathBuf::from(value())),
            "--variant" => variant = value(),
            "--repeats" => repeats = value().parse().expect("--repeats"),
            "--min-ms" => min_ms = value().parse().expect("--min-ms"),
            "--only" => only = Some(value().split(',').map(String::from).collect()),
            "--algs" => algs = Some(value().split(',').map(String::from).collect()),
            _ => {
                eprintln!("usage: algorithms [--states DIR] [--variant NAME] [--repeats R] [--min-ms MS] [--only MODEL,...] [--algs KEY,...]");
                std::process::exit(2);
            }
        }
    }
    let dir = dir.unwrap_or_else(states_dir);
    let all = read_all_states(&dir).unwrap_or_else(|e| {
        eprintln!("{e}");
        std::process::exit(1)
    });

    println!("{{\n  \"library\": \"treedyn\",\n  \"variant\": \"{variant}\",");
    println!("  \"treedyn_version\": \"{}\",", env!("CARGO_PKG_VERSION"));
    println!("  \"target_features\": \"{}\",", target_features().join(" "));
    println!("  \"repeats\": {repeats},\n  \"min_ms\": {min_ms},\n  \"models\": {{");
    let mut first = true;
    for states in all {
        if only.as_ref().is_some_and(|o| !o.contains(&states.name)) {
            continue;
        }
        let mut b = Bench::new(states).unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
        let (rnea_sum, aba_sum) = b.checksums();
        let s = &b.states;
        println!(
            "{}    \"{}\": {{\n      \"nq\": {}, \"nv\": {}, \"count\": {}, \"frame\": \"{}\",",
            if first { "" } else { ",\n" },
            s.name,
            s.nq,
            s.nv,
            s.count,
            s.frame
        );
        first = false;
        println!("      \"check\": {{\"rnea_sum\": {rnea_sum:.12e}, \"aba_sum\": {aba_sum:.12e}}},");
        let run: Vec<usize> = (0..ALGORITHMS.len()).filter(|&alg| b.has(alg)).collect();
        let ns: Vec<String> = run
            .into_iter()
            .filter(|&alg| algs.as_ref().is_none_or(|a| a.iter().any(|k| k == ALGORITHMS[alg])))
            .map(|alg| {
                let t = dispatch!(alg, time_algorithm(&mut b, repeats, min_ms));
                format!("\"{}\": {t:.2}", ALGORITHMS[alg])
            })
            .collect();
        print!("      \"ns\": {{{}}}\n    }}", ns.join(", "));
        eprintln!("{variant}: {} done", b.states.name);
    }
    println!("\n  }}\n}}");
}
