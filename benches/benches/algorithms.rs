//! Criterion benchmarks of treedyn's algorithms on the benchmark states (bench/states, written by
//! benches/states.py; or `$TREEDYN_BENCH_STATES`): one group per algorithm × model, e.g.
//! `rnea/talos_full`, each call taking the next state in turn.
//!
//! `cargo bench -p treedyn-benches --bench algorithms [-- FILTER]`, e.g. `-- 'aba/'`.
//! The fast plain-timing mode used for the comparison table is `--bin algorithms`.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use treedyn_benches::{call, dispatch, read_all_states, states_dir, Bench, ALGORITHMS};

fn bench_one<const A: usize>(c: &mut Criterion, b: &mut Bench) {
    let mut group = c.benchmark_group(format!("{}/{}", ALGORITHMS[A], b.states.name));
    let n = b.states.count;
    let mut k = 0;
    group.bench_function("treedyn", |bencher| {
        bencher.iter(|| {
            let r = call::<A>(b, k);
            k = if k + 1 == n { 0 } else { k + 1 };
            r
        })
    });
    group.finish();
}

fn algorithms(c: &mut Criterion) {
    let all = read_all_states(&states_dir()).unwrap_or_else(|e| panic!("{e}"));
    for states in all {
        let mut b = Bench::new(states).unwrap_or_else(|e| panic!("{e}"));
        let run: Vec<usize> = (0..ALGORITHMS.len()).filter(|&a| b.has(a)).collect();
        for alg in run {
            dispatch!(alg, bench_one(c, &mut b));
        }
    }
}

criterion_group! {
    name = benches;
    // 86 groups (7 models × 11 algorithms, and 3 constrained ones on 3 models): short defaults (override with --warm-up-time / --measurement-time)
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = algorithms
}
criterion_main!(benches);
