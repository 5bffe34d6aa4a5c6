//! Shared helpers for the integration tests: bundled models, seeded random trees and states.
#![allow(dead_code)]

use treedyn::urdf::{model_from_urdf_file, model_from_urdf_str, UrdfOptions};
use treedyn::{Model, Rng};

/// Path of a bundled model in `models/`.
pub fn model_path(name: &str) -> String {
    format!("{}/../../models/{}", env!("CARGO_MANIFEST_DIR"), name)
}

/// Loads a bundled model.
pub fn bundled(name: &str, floating_base: bool) -> Model {
    let opts = UrdfOptions { floating_base, ..Default::default() };
    model_from_urdf_file(&model_path(name), &opts).unwrap()
}

fn inertial(rng: &mut Rng) -> String {
    let m = rng.range(0.2, 3.0);
    let (a, b, c) = (rng.range(0.05, 0.4), rng.range(0.05, 0.4), rng.range(0.05, 0.4));
    // box inertia (satisfies the triangle inequality), rotated by a random rpy
    let (ixx, iyy, izz) = (m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0);
    format!(
        r#"<inertial><origin xyz="{} {} {}" rpy="{} {} {}"/><mass value="{m}"/>
        <inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial>"#,
        rng.range(-0.2, 0.2),
        rng.range(-0.2, 0.2),
        rng.range(-0.2, 0.2),
        rng.range(-3.0, 3.0),
        rng.range(-1.5, 1.5),
        rng.range(-3.0, 3.0)
    )
}

/// A random kinematic tree with `n` links as URDF: revolute (axis-aligned and arbitrary axes),
/// continuous, prismatic, fixed, spherical (ball) and (when `planar`) planar joints, random
/// placements and inertias.
pub fn random_tree_urdf(seed: u64, n: usize, planar: bool) -> String {
    let mut rng = Rng::new(seed);
    let mut s = String::from("<robot name=\"random\">\n<link name=\"l0\">");
    s += &inertial(&mut rng);
    s += "</link>\n";
    for i in 1..n {
        let parent = (rng.uniform() * i as f64) as usize;
        let r = rng.uniform();
        let kind = if r < 0.15 {
            "fixed"
        } else if r < 0.25 {
            "prismatic"
        } else if r < 0.35 {
            "continuous"
        } else if planar && r < 0.42 {
            "planar"
        } else if (0.42..0.56).contains(&r) {
            "spherical"
        } else {
            "revolute"
        };
        let axis = match (rng.uniform() * 5.0) as usize {
            0 => "1 0 0".to_string(),
            1 => "0 1 0".to_string(),
            2 => "0 0 1".to_string(),
            3 => "0 0 -1".to_string(),
            _ => format!("{} {} {}", rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(0.1, 1.0)),
        };
        s += &format!("<link name=\"l{i}\">{}</link>\n", inertial(&mut rng));
        // many real joints have no rotation in their origin, or one about a single axis (the
        // cheap transforms' cases)
        let u = rng.uniform();
        let rpy = if u < 0.4 {
            "0 0 0".to_string()
        } else if u < 0.6 {
            let mut rpy = [0.0; 3];
            rpy[(rng.uniform() * 3.0) as usize % 3] = rng.range(-3.0, 3.0);
            format!("{} {} {}", rpy[0], rpy[1], rpy[2])
        } else {
            format!("{} {} {}", rng.range(-3.0, 3.0), rng.range(-1.5, 1.5), rng.range(-3.0, 3.0))
        };
        s += &format!(
            r#"<joint name="j{i}" type="{kind}"><parent link="l{parent}"/><child link="l{i}"/>
            <origin xyz="{} {} {}" rpy="{rpy}"/><axis xyz="{axis}"/>
            <limit lower="-2" upper="2" effort="100" velocity="5"/></joint>
"#,
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
        );
    }
    s += "</robot>\n";
    s
}

/// Loads a random tree.
pub fn random_tree(seed: u64, n: usize, floating_base: bool, planar: bool) -> Model {
    let opts = UrdfOptions { floating_base, ..Default::default() };
    model_from_urdf_str(&random_tree_urdf(seed, n, planar), "<random>", &opts).unwrap()
}

/// Every test model: random trees (fixed and floating) and the bundled models.
pub fn test_models() -> Vec<(String, Model)> {
    let mut v = Vec::new();
    for seed in 0..6u64 {
        let mut m = random_tree(seed, 4 + 2 * seed as usize, false, true);
        if seed % 2 == 1 {
            // rotor inertias on every coordinate
            let arm: Vec<f64> = (0..m.nv).map(|k| 0.01 * (k + 1) as f64).collect();
            m.set_armature(&arm).unwrap();
        }
        v.push((format!("random fixed {seed}"), m));
        v.push((format!("random floating {seed}"), random_tree(100 + seed, 3 + 2 * seed as usize, true, seed % 2 == 0)));
    }
    for name in ["arm7.urdf", "tree.urdf", "two_link_planar.urdf", "pendulum.urdf", "planar_base.urdf"] {
        v.push((name.to_string(), bundled(name, false)));
    }
    v.push(("one-axis placements".into(), one_axis_placements()));
    v.push(("arm7.urdf floating".into(), bundled("arm7.urdf", true)));
    v.push(("floating_body.urdf".into(), bundled("floating_body.urdf", true)));
    v.push(("ball_humanoid.urdf".into(), bundled("ball_humanoid.urdf", false)));
    v.push(("ball_humanoid.urdf floating".into(), bundled("ball_humanoid.urdf", true)));
    v
}

/// A chain whose joint placements rotate about one coordinate axis: about the joint's own axis
/// (revolute and continuous), about another (revolute), and rotating prismatic joints; these are
/// the placements that keep cheap rotation kinds (`Model::joints[i].up_rotation`).
pub fn one_axis_placements() -> Model {
    let mut rng = Rng::new(21);
    let joints = [
        ("prismatic", "0 0 1", "0 0 0.7"),
        ("revolute", "0 1 0", "0 0.4 0"),
        ("revolute", "0 0 1", "1.5708 0 0"),
        ("continuous", "1 0 0", "-0.9 0 0"),
        ("prismatic", "0 1 0", "2.1 0 0"),
        ("revolute", "0 0 1", "0 0 -2.5"),
        ("prismatic", "1 0 0", "0 -1.2 0"),
    ];
    let mut s = format!("<robot name=\"one_axis\">\n<link name=\"l0\">{}</link>\n", inertial(&mut rng));
    for (i, (kind, axis, rpy)) in joints.iter().enumerate() {
        let (c, p) = (i + 1, i);
        s += &format!(
            r#"<link name="l{c}">{}</link>
            <joint name="j{c}" type="{kind}"><parent link="l{p}"/><child link="l{c}"/>
            <origin xyz="0.1 -0.2 0.3" rpy="{rpy}"/><axis xyz="{axis}"/>
            <limit lower="-2" upper="2" effort="100" velocity="5"/></joint>
"#,
            inertial(&mut rng)
        );
    }
    s += "</robot>\n";
    model_from_urdf_str(&s, "<one axis>", &UrdfOptions::default()).unwrap()
}

/// A random state (q, v, a) of `model`.
pub fn random_state(model: &Model, rng: &mut Rng) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut q = vec![0.0; model.nq];
    treedyn::random_configuration(model, rng, &mut q).unwrap();
    let v: Vec<f64> = (0..model.nv).map(|_| rng.range(-2.0, 2.0)).collect();
    let a: Vec<f64> = (0..model.nv).map(|_| rng.range(-3.0, 3.0)).collect();
    (q, v, a)
}

/// max |x − y| relative to max(1, max |y|).
pub fn rel_err(x: &[f64], y: &[f64]) -> f64 {
    assert_eq!(x.len(), y.len());
    let scale = y.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    x.iter().zip(y).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / scale
}

/// A coupling as written in the test's URDF: (joint, primary, multiplier, offset).
pub type Spec = (String, String, f64, f64);

/// `common::random_tree_urdf` with `<mimic>` added to about 40 % of its one-coordinate joints,
/// each naming another one-coordinate joint (earlier or later, a mimic itself at times: chains),
/// without cycles; multipliers ±[0.3, 1.7], offsets in [−0.4, 0.4].
pub fn mimic_tree_urdf(seed: u64, n: usize) -> (String, Vec<Spec>) {
    let mut xml = random_tree_urdf(seed, n, true);
    let mut rng = Rng::new(1000 + seed);
    let mut one = Vec::new();
    for i in 1..n {
        let tag = format!("<joint name=\"j{i}\" type=\"");
        let at = xml.find(&tag).unwrap() + tag.len();
        let kind = &xml[at..at + xml[at..].find('"').unwrap()];
        if ["revolute", "continuous", "prismatic"].contains(&kind) {
            one.push(format!("j{i}"));
        }
    }
    let mut specs: Vec<Spec> = Vec::new();
    let primary_of = |specs: &[Spec], j: &str| specs.iter().find(|s| s.0 == j).map(|s| s.1.clone());
    for j in &one {
        if one.len() < 2 || rng.uniform() > 0.4 {
            continue;
        }
        for _ in 0..10 {
            let p = &one[(rng.uniform() * one.len() as f64) as usize];
            // no cycle: p's chain must not come back to j
            let mut x = Some(p.clone());
            let mut cycle = false;
            while let Some(y) = x {
                if &y == j {
                    cycle = true;
                    break;
                }
                x = primary_of(&specs, &y);
            }
            if !cycle {
                let m = rng.range(0.3, 1.7) * if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                specs.push((j.clone(), p.clone(), m, rng.range(-0.4, 0.4)));
                break;
            }
        }
    }
    for (j, p, m, o) in &specs {
        let tag = format!("<joint name=\"{j}\" type=\"");
        let start = xml.find(&tag).unwrap();
        let end = start + xml[start..].find("</joint>").unwrap();
        xml.insert_str(end, &format!("<mimic joint=\"{p}\" multiplier=\"{m}\" offset=\"{o}\"/>"));
    }
    (xml, specs)
}

/// Random trees with mimic joints (`mimic_tree_urdf`), loaded with the couplings, fixed and
/// floating, with armature on some.
pub fn mimic_models() -> Vec<(String, Model)> {
    let mut v = Vec::new();
    for seed in 0..4u64 {
        let (xml, specs) = mimic_tree_urdf(seed, 6 + seed as usize);
        let opts = UrdfOptions { floating_base: seed % 2 == 1, mimic: true, ..Default::default() };
        let mut m = model_from_urdf_str(&xml, "<mimic>", &opts).unwrap();
        if seed % 2 == 0 {
            let arm: Vec<f64> = (0..m.nv).map(|k| 0.01 * (k + 1) as f64).collect();
            m.set_armature(&arm).unwrap();
        }
        v.push((format!("mimic tree {seed} ({} mimics)", specs.len()), m));
    }
    v
}
