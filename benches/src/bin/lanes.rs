//! The four-lane (SIMD across states) RNEA and ABA of `treedyn::simd::lanes` against the
//! single-state calls, on one thread: ns per state, for profiling the batched calls without the
//! Python binding (`perf record` on this binary).
//!
//! Usage: `cargo run --release -p treedyn-benches --bin lanes -- URDF[:fixed] ... [--count N]
//! [--ms MS] [--algs rnea,rnea_lanes,aba,aba_lanes]` (a URDF is read with a free-flyer root unless `:fixed` follows it; N seeded random
//! states, cycled; each timing the minimum of 7 repeats of about MS ms of this thread's CPU time,
//! which other processes sharing the cores do not inflate as much as wall-clock time).

use std::hint::black_box;

use treedyn::simd::lanes::{aba_lanes, rnea_lanes, AbaLaneData, LANES};
use treedyn::urdf::{model_from_urdf_file, UrdfOptions};
use treedyn::{aba, random_configuration, rnea, Data, Rng};

#[repr(C)]
struct Timespec {
    sec: i64,
    nsec: i64,
}

extern "C" {
    fn clock_gettime(clock: i32, ts: *mut Timespec) -> i32;
}

/// This thread's CPU time in seconds (CLOCK_THREAD_CPUTIME_ID).
fn cpu_s() -> f64 {
    let mut ts = Timespec { sec: 0, nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec (two 64-bit fields on 64-bit Linux).
    let rc = unsafe { clock_gettime(3, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime");
    ts.sec as f64 + ts.nsec as f64 * 1e-9
}

/// Minimum over 7 repeats of the CPU ns per state of `f` (one call handles `per_call` states).
fn time(ms: f64, per_call: usize, mut f: impl FnMut(usize)) -> f64 {
    let t0 = cpu_s();
    let mut calls = 0usize;
    while cpu_s() - t0 < 0.002 || calls < 8 {
        f(calls);
        calls += 1;
    }
    let per = (cpu_s() - t0) / calls as f64;
    let n = ((ms * 1e-3 / per) as usize).max(1);
    (0..7)
        .map(|_| {
            let t = cpu_s();
            for k in 0..n {
                f(k);
            }
            (cpu_s() - t) * 1e9 / (n * per_call) as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let mut paths = Vec::new();
    let (mut count, mut ms) = (256usize, 50.0f64);
    let mut algs: Vec<String> = ["rnea", "rnea_lanes", "aba", "aba_lanes"].map(String::from).to_vec();
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--count" => count = args.next().and_then(|x| x.parse().ok()).expect("--count N"),
            "--ms" => ms = args.next().and_then(|x| x.parse().ok()).expect("--ms MS"),
            "--algs" => algs = args.next().expect("--algs KEY,...").split(',').map(String::from).collect(),
            _ => paths.push(a),
        }
    }
    let count = count.div_ceil(LANES) * LANES;
    println!("| model | nv | rnea | rnea_lanes | ratio | aba | aba_lanes | ratio |");
    println!("|---|--:|--:|--:|--:|--:|--:|--:|");
    for p in paths {
        let (path, floating) = match p.strip_suffix(":fixed") {
            Some(x) => (x.to_string(), false),
            None => (p.clone(), true),
        };
        let model = model_from_urdf_file(&path, &UrdfOptions { floating_base: floating, ..Default::default() })
            .unwrap_or_else(|e| panic!("{path}: {e}"));
        let (nq, nv) = (model.nq, model.nv);
        let mut rng = Rng::new(20240601);
        let mut q = vec![0.0; count * nq];
        for k in 0..count {
            random_configuration(&model, &mut rng, &mut q[k * nq..(k + 1) * nq]).unwrap();
        }
        let mut u = |n: usize| -> Vec<f64> { (0..n).map(|_| rng.range(-1.0, 1.0)).collect() };
        let (v, a) = (u(count * nv), u(count * nv));
        let qs = |k: usize| &q[k * nq..(k + 1) * nq];
        let vs = |x: &'static str, k: usize| match x {
            "v" => &v[k * nv..(k + 1) * nv],
            _ => &a[k * nv..(k + 1) * nv],
        };
        let mut d = Data::new(&model);
        let mut ws = AbaLaneData::new(&model);
        let mut out = vec![0.0; LANES * nv];
        let groups = count / LANES;
        let on = |k: &str| algs.iter().any(|a| a == k);
        let t_rnea = on("rnea").then(|| time(ms, 1, |k| {
            let k = k % count;
            black_box(rnea(&model, &mut d, qs(k), vs("v", k), vs("a", k)).unwrap());
        }));
        let t_rnea4 = on("rnea_lanes").then(|| time(ms, LANES, |g| {
            let k0 = (g % groups) * LANES;
            let mut o = out.chunks_mut(nv);
            let o: [&mut [f64]; LANES] = std::array::from_fn(|_| o.next().unwrap());
            rnea_lanes(&model, ws.rnea_data(), std::array::from_fn(|l| qs(k0 + l)), std::array::from_fn(|l| vs("v", k0 + l)), std::array::from_fn(|l| vs("a", k0 + l)), o).unwrap();
            black_box(&out);
        }));
        let t_aba = on("aba").then(|| time(ms, 1, |k| {
            let k = k % count;
            black_box(aba(&model, &mut d, qs(k), vs("v", k), vs("a", k), None).unwrap());
        }));
        let t_aba4 = on("aba_lanes").then(|| time(ms, LANES, |g| {
            let k0 = (g % groups) * LANES;
            let mut o = out.chunks_mut(nv);
            let o: [&mut [f64]; LANES] = std::array::from_fn(|_| o.next().unwrap());
            aba_lanes(&model, &mut ws, std::array::from_fn(|l| qs(k0 + l)), std::array::from_fn(|l| vs("v", k0 + l)), std::array::from_fn(|l| vs("a", k0 + l)), o).unwrap();
            black_box(&out);
        }));
        let name = std::path::Path::new(&path).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let f = |t: Option<f64>| t.map_or("–".to_string(), |t| format!("{t:.0}"));
        let r = |a: Option<f64>, b: Option<f64>| a.zip(b).map_or("–".to_string(), |(a, b)| format!("{:.2}", a / b));
        println!(
            "| {name} | {nv} | {} | {} | {} | {} | {} | {} |",
            f(t_rnea),
            f(t_rnea4),
            r(t_rnea4, t_rnea),
            f(t_aba),
            f(t_aba4),
            r(t_aba4, t_aba)
        );
    }
}
