//! Simulation throughput: steps per second of `treedyn::simulate` (RK4, zero torque) and the
//! per-step overhead over the 4 ABA evaluations a RK4 step needs.
//!
//! Usage: `cargo run --release -p treedyn-benches --bin simulate -- [URDF[:floating] ...]`
//! (the bundled arm is always included).

use std::time::Instant;
use treedyn::urdf::{model_from_urdf_file, model_from_urdf_str, UrdfOptions};
use treedyn::*;

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(|a, b| a.partial_cmp(b).unwrap());
    x[x.len() / 2]
}

fn bench(name: &str, model: &Model) {
    let mut rng = Rng::new(42);
    let states: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = (0..256)
        .map(|_| {
            let mut q = vec![0.0; model.nq];
            random_configuration(model, &mut rng, &mut q).unwrap();
            let v: Vec<f64> = (0..model.nv).map(|_| rng.range(-1.0, 1.0)).collect();
            let t: Vec<f64> = (0..model.nv).map(|_| rng.range(-1.0, 1.0)).collect();
            (q, v, t)
        })
        .collect();
    let mut data = Data::new(model);
    let calls = 20_000;
    let aba_ns = median(
        (0..7)
            .map(|_| {
                let t0 = Instant::now();
                for k in 0..calls {
                    let (q, v, t) = &states[k % states.len()];
                    std::hint::black_box(aba(model, &mut data, q, v, t, None).unwrap());
                }
                t0.elapsed().as_secs_f64() * 1e9 / calls as f64
            })
            .collect(),
    );
    let mut q0 = vec![0.0; model.nq];
    neutral(model, &mut q0).unwrap();
    let v0 = vec![0.0; model.nv];
    let opts = SimOptions { t1: 2.0, dt: 1e-3, ..Default::default() };
    let mut steps = 0;
    let step_ns = median(
        (0..5)
            .map(|_| {
                let t0 = Instant::now();
                let tr = simulate(model, &q0, &v0, &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap();
                steps = tr.steps;
                t0.elapsed().as_secs_f64() * 1e9 / tr.steps as f64
            })
            .collect(),
    );
    println!(
        "| {name:<22} | {:>3} | {:>9.0} | {:>10.0} | {:>13.0} | {:>8.0} | {:>5.1}% |",
        model.nv,
        aba_ns,
        step_ns,
        1e9 / step_ns,
        step_ns - 4.0 * aba_ns,
        100.0 * (step_ns - 4.0 * aba_ns) / step_ns
    );
    let _ = steps;
}

fn main() {
    println!("RK4 at 1 kHz, zero torque, 2 s per run (median of 5); ABA median of 7 x 20000 calls on 256 random states");
    println!("| model                  |  nv |    ABA ns | ns / step  | steps / s     | overhead | of step |");
    println!("|---|---|---|---|---|---|---|");
    let arm = model_from_urdf_str(treedyn::io::bundled::bundled_urdf("arm7").unwrap(), "arm7", &UrdfOptions::default()).unwrap();
    bench("arm7 (bundled)", &arm);
    for arg in std::env::args().skip(1) {
        let (path, floating) = match arg.strip_suffix(":floating") {
            Some(p) => (p.to_string(), true),
            None => (arg.clone(), false),
        };
        let opts = UrdfOptions { floating_base: floating, ..Default::default() };
        match model_from_urdf_file(&path, &opts) {
            Ok(m) => {
                let name = std::path::Path::new(&path).file_stem().unwrap().to_string_lossy().to_string();
                bench(&format!("{name}{}", if floating { " (free-flyer)" } else { "" }), &m)
            }
            Err(e) => eprintln!("{e}"),
        }
    }
}
