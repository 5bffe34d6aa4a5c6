//! Iterations and residuals of the contact solve (crate::simulation::contact's figures): gymnasium's
//! ant dropped from its initial pose with joint limits and joint damping (2000 steps of 1 ms,
//! friction 1) and five boxes dropped tumbling on their corners (400 steps, friction 0.6). Prints,
//! per run, the sweeps of the steps that took any (mean, median, p99, max), the steps that missed
//! the stated tolerance, the largest residual and the steps/s (recording included).
//!
//! Usage: cargo run --release -p treedyn --example contact_stats -- PATH/TO/ant.xml
//! (gymnasium's envs/mujoco/assets/ant.xml; SKIPANT=1 runs the boxes only)
use std::time::Instant;
use treedyn::io::mjcf::{model_from_mjcf_file, model_from_mjcf_str, MjcfOptions};
use treedyn::*;

fn report(name: &str, tr: &Trajectory, secs: f64) {
    let s: Vec<usize> = tr.contact_sweeps.iter().cloned().filter(|&x| x > 0).collect();
    let mut sorted = s.clone();
    sorted.sort();
    let unconv = tr.contact_converged.iter().filter(|&&c| !c).count();
    let rmax = tr.contact_residual.iter().cloned().fold(0.0, f64::max);
    let mean = s.iter().sum::<usize>() as f64 / s.len().max(1) as f64;
    println!(
        "{name}: steps {} solved {} sweeps mean {:.1} median {} p99 {} max {} unconverged {} max residual {:.2e}  {:.0} steps/s",
        tr.len() - 1, s.len(), mean, sorted.get(sorted.len() / 2).unwrap_or(&0), sorted.get(sorted.len() * 99 / 100).unwrap_or(&0),
        sorted.last().unwrap_or(&0), unconv, rmax, (tr.len() - 1) as f64 / secs
    );
}

fn main() {
    let ant_path = std::env::args().nth(1).unwrap();
    if std::env::var("SKIPANT").is_err() {
    let ant = model_from_mjcf_file(&ant_path, &MjcfOptions::default()).unwrap();
    let q0 = ant.initial_configuration.clone();
    let opts = SimOptions { t1: 2.0, dt: 1e-3, integrator: Integrator::SemiImplicitEuler, joint_dynamics: true, joint_limits: true,
        ground: Some(Ground { height: 0.0, friction: 1.0, restitution: 0.0 }), ..Default::default() };
    let t = Instant::now();
    let tr = simulate(&ant, &q0, &vec![0.0; ant.nv], &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap();
    report("ant", &tr, t.elapsed().as_secs_f64());
    println!("  torso z end {:.4}", tr.q[(tr.len() - 1) * ant.nq + 2]);
    }
    let bx = model_from_mjcf_str(r#"<mujoco><worldbody><body name="b" pos="0 0 1"><freejoint/><geom type="box" size="0.2 0.15 0.1" mass="2"/></body></worldbody></mujoco>"#, "b.xml", &MjcfOptions::default()).unwrap();
    // the tumbling boxes of tests/test_rollout.py (other random draws): 5 drops with random velocities
    let mut seed = 7u64;
    let mut rnd = || { seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407); ((seed >> 11) as f64) / ((1u64 << 53) as f64) };
    for i in 0..5 {
        let q0 = [0.0, 0.0, 0.3 + 0.2 * rnd(), 1.0, 0.0, 0.0, 0.0];
        let v0: Vec<f64> = (0..6).map(|_| 2.0 * rnd() - 1.0).collect();
        let opts = SimOptions { t1: 0.4, dt: 1e-3, integrator: Integrator::SemiImplicitEuler, ground: Some(Ground { height: 0.0, friction: 0.6, restitution: 0.0 }), ..Default::default() };
        let t = Instant::now();
        let tr = simulate(&bx, &q0, &v0, &opts, &mut ZeroTorque, &mut |_| true).map_err(|f| f.error).unwrap();
        report(&format!("box {i}"), &tr, t.elapsed().as_secs_f64());
    }
}
