//! The malformed-URDF suite (`tests/malformed/`, one small file per error and per warning of the
//! reader, each stating its expected message on its first lines): every file gives its message,
//! quickly, and every warning the reader can raise is asserted by some file.

#[path = "malformed_check/mod.rs"]
mod malformed_check;

use std::time::Duration;

use malformed_check::{cases, check, suite_dir};

#[test]
fn every_malformed_file_gives_its_message_within_a_second() {
    let cases = cases(&suite_dir()).unwrap();
    assert!(cases.len() >= 40, "the suite lost files: {}", cases.len());
    let mut failures = Vec::new();
    for case in &cases {
        match check(case) {
            Ok(o) if o.elapsed > Duration::from_secs(1) => {
                failures.push(format!("{}: took {:?}", case.path.display(), o.elapsed))
            }
            Ok(_) => {}
            Err(e) => failures.push(e),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

/// The literal text of every `warnings.push(format!("…"` in `src/io/urdf.rs`, split at its `{…}`
/// placeholders; the longest piece identifies the warning.
fn warning_templates() -> Vec<String> {
    let src = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/src/io/urdf.rs")).unwrap();
    let mut out = Vec::new();
    let mut rest = src.as_str();
    while let Some(k) = rest.find("warnings.push(format!(") {
        rest = &rest[k..];
        let open = rest.find('"').unwrap();
        let close = open + 1 + rest[open + 1..].find('"').unwrap();
        let template = &rest[open + 1..close];
        let mut pieces = Vec::new();
        let mut s = template;
        while let Some(a) = s.find('{') {
            pieces.push(&s[..a]);
            s = &s[s[a..].find('}').map(|b| a + b + 1).unwrap_or(s.len())..];
        }
        pieces.push(s);
        out.push(pieces.into_iter().max_by_key(|p| p.len()).unwrap().to_string());
        rest = &rest[close..];
    }
    out
}

#[test]
fn every_warning_of_the_reader_is_asserted_by_the_suite() {
    let templates = warning_templates();
    assert!(templates.len() >= 7, "found only {templates:?}");
    // the warnings that the suite produced, each matched by an expectation (check() insists on that)
    let mut produced = Vec::new();
    for case in cases(&suite_dir()).unwrap().iter().filter(|c| !c.warnings.is_empty()) {
        produced.extend(check(case).unwrap().messages);
    }
    for t in &templates {
        assert!(
            produced.iter().any(|w| w.contains(t.as_str())),
            "no file in tests/malformed/ asserts the warning containing {t:?}"
        );
    }
}

#[test]
fn the_real_world_file_loads_with_its_defaults() {
    let path = suite_dir().join("real_world.urdf");
    let m = treedyn::urdf::model_from_urdf_file(path.to_str().unwrap(), &Default::default()).unwrap();
    assert_eq!(m.joint_names(), vec!["shoulder", "elbow"]);
    assert_eq!(m.body_names, vec!["world", "shoulder", "elbow_link"]);
    // the world link carries base_link through the fixed joint
    assert_eq!(m.frames[m.frame_id("base_link").unwrap()].body, 0);
    assert_eq!(m.frames[m.frame_id("base_link").unwrap()].placement.trans.0, [0.0, 0.0, 0.5]);
    // no <axis>: x; an axis split over lines: z
    assert_eq!(m.joints[1].model, treedyn::JointModel::RevoluteX);
    assert_eq!(m.joints[2].model, treedyn::JointModel::RevoluteZ);
    // no <origin>: identity (below base_link's 0.5 m); rpy without xyz
    assert_eq!(m.joints[1].placement.trans.0, [0.0, 0.0, 0.5]);
    assert_eq!(m.joints[2].placement.trans.0, [0.0, 0.0, 0.0]);
    assert!((m.joints[2].placement.rot.0[1][0] - 1.0).abs() < 1e-15);
    // exponents, signs and whitespace in numbers
    assert_eq!((m.lower_position_limit[0], m.upper_position_limit[0]), (-1.5, 1.5));
    assert_eq!((m.effort_limit[0], m.velocity_limit[0], m.damping[0]), (120.0, 0.5, 0.01));
    // masses: world 0 + base 5 on body 0, shoulder 2.5, elbow + tool 1
    assert_eq!(m.inertias.iter().map(|i| i.mass).collect::<Vec<_>>(), vec![5.0, 2.5, 1.0]);
    // the link named like a joint is a frame of its own
    assert_eq!(m.frames[m.frame_id("shoulder").unwrap()].body, 1);
    assert_eq!(m.frames[m.frame_id("tool").unwrap()].placement.trans.0, [0.2, 0.0, 0.0]);
}

#[test]
fn axes_with_huge_components_are_normalised() {
    // |axis|² overflowed to inf, so the axis was scaled to zero and the joint moved nothing
    let h = 0.5f64.sqrt();
    for (xyz, expect) in [("1e300 1e300 0", [h, h, 0.0]), ("0 -1e200 1e200", [0.0, -h, h]), ("0 0 1.7e308", [0.0, 0.0, 1.0])] {
        let xml = format!(
            r#"<robot name="r"><link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1"/></inertial></link>
            <joint name="j" type="continuous"><parent link="a"/><child link="b"/><axis xyz="{xyz}"/></joint></robot>"#
        );
        let m = treedyn::urdf::model_from_urdf_str(&xml, "axis.urdf", &Default::default()).unwrap();
        let s = m.joints[1].model.s_column(0);
        for (got, want) in s.w.0.iter().zip(expect) {
            assert!((got - want).abs() < 1e-15, "{xyz}: {:?}", s.w);
        }
    }
}

#[test]
fn a_long_chain_loads_in_linear_time() {
    // 60 000 moving links: checking the merged inertias used to compare every body with every
    // link (3.6·10⁹ steps, seconds); loading is now linear (about 0.5 s)
    let n = 60_000;
    let mut xml = String::from("<robot name=\"chain\"><link name=\"l0\"/>\n");
    for i in 1..n {
        xml += &format!(
            "<link name=\"l{i}\"><inertial><mass value=\"1\"/><inertia ixx=\"1\" iyy=\"1\" izz=\"1\"/></inertial></link>\
             <joint name=\"j{i}\" type=\"continuous\"><parent link=\"l{}\"/><child link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/></joint>\n",
            i - 1
        );
    }
    xml += "</robot>";
    let start = std::time::Instant::now();
    let m = treedyn::urdf::model_from_urdf_str(&xml, "chain.urdf", &Default::default()).unwrap();
    let took = start.elapsed();
    assert_eq!(m.nv, n - 1);
    assert!(took < Duration::from_secs(3), "took {took:?}");
}
