//! Scaling with depth: RNEA, ABA and CRBA on serial chains of 10, 100 and 1,000 links (revolute
//! joints about alternating axes, random link placements and inertias), ns per call and per link.
//! RNEA and ABA are O(n): their time per link should stay flat; CRBA is O(n·depth) = O(n²) on a
//! chain.
//!
//! Usage: `cargo run --release -p treedyn-benches --bin scaling`

use std::time::Instant;
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::*;

fn chain_urdf(n: usize, rng: &mut Rng) -> String {
    let mut s = String::from("<robot name=\"chain\"><link name=\"l0\"/>\n");
    for i in 1..=n {
        let axis = ["1 0 0", "0 1 0", "0 0 1"][i % 3];
        let m = rng.range(0.5, 2.0);
        s += &format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"{} 0 0\"/><mass value=\"{m}\"/>\
             <inertia ixx=\"{}\" iyy=\"{}\" izz=\"{}\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>\n\
             <joint name=\"j{i}\" type=\"continuous\"><parent link=\"l{}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"{} {} {}\"/><axis xyz=\"{axis}\"/></joint>\n",
            rng.range(0.0, 0.1),
            0.01 * m,
            0.012 * m,
            0.015 * m,
            i - 1,
            rng.range(0.05, 0.2),
            rng.range(-0.02, 0.02),
            rng.range(-0.02, 0.02),
        );
    }
    s + "</robot>"
}

fn median(mut x: Vec<f64>) -> f64 {
    x.sort_by(|a, b| a.partial_cmp(b).unwrap());
    x[x.len() / 2]
}

fn main() {
    let mut rng = Rng::new(7);
    println!("| links | RNEA ns | RNEA ns/link | ABA ns | ABA ns/link | CRBA ns | CRBA ns/link | CRBA ns/link² |");
    println!("|--:|--:|--:|--:|--:|--:|--:|--:|");
    for n in [10usize, 100, 1000] {
        let model = model_from_urdf_str(&chain_urdf(n, &mut rng), "chain", &UrdfOptions::default()).unwrap();
        let mut data = Data::new(&model);
        let states: Vec<(Vec<f64>, Vec<f64>, Vec<f64>)> = (0..16)
            .map(|_| {
                let mut q = vec![0.0; model.nq];
                random_configuration(&model, &mut rng, &mut q).unwrap();
                let v = (0..model.nv).map(|_| rng.range(-1.0, 1.0)).collect();
                let a = (0..model.nv).map(|_| rng.range(-1.0, 1.0)).collect();
                (q, v, a)
            })
            .collect();
        let calls = (200_000 / n).max(20);
        let mut time = |f: &mut dyn FnMut(&mut Data, &(Vec<f64>, Vec<f64>, Vec<f64>))| {
            median(
                (0..7)
                    .map(|_| {
                        let t0 = Instant::now();
                        for k in 0..calls {
                            f(&mut data, &states[k % states.len()]);
                        }
                        t0.elapsed().as_secs_f64() * 1e9 / calls as f64
                    })
                    .collect(),
            )
        };
        let r = time(&mut |d, (q, v, a)| {
            std::hint::black_box(rnea(&model, d, q, v, a).unwrap());
        });
        let ab = time(&mut |d, (q, v, a)| {
            std::hint::black_box(aba(&model, d, q, v, a, None).unwrap());
        });
        let c = time(&mut |d, (q, _, _)| {
            std::hint::black_box(crba(&model, d, q).unwrap());
        });
        let nf = n as f64;
        println!(
            "| {n} | {r:.0} | {:.1} | {ab:.0} | {:.1} | {c:.0} | {:.1} | {:.3} |",
            r / nf,
            ab / nf,
            c / nf,
            c / (nf * nf)
        );
    }
}
