//! The URDF and MJCF models bundled with treedyn (`models/` in the repository), compiled in so
//! that every build — a wheel, a Rust binary — carries them.

/// `(name, text)` of every bundled model: URDF, or MJCF for `humanoid` (from `humanoid.xml`);
/// the name is the file name without `.urdf` or `.xml`.
pub const BUNDLED_MODELS: &[(&str, &str)] = &[
    ("arm7", include_str!("../../../../models/arm7.urdf")),
    ("ball_humanoid", include_str!("../../../../models/ball_humanoid.urdf")),
    ("floating_body", include_str!("../../../../models/floating_body.urdf")),
    ("humanoid", include_str!("../../../../models/humanoid.xml")),
    ("pendulum", include_str!("../../../../models/pendulum.urdf")),
    ("planar_base", include_str!("../../../../models/planar_base.urdf")),
    ("tree", include_str!("../../../../models/tree.urdf")),
    ("two_link_planar", include_str!("../../../../models/two_link_planar.urdf")),
];

/// The URDF text of the bundled URDF model `name` (with or without `.urdf`).
pub fn bundled_urdf(name: &str) -> Option<&'static str> {
    let stem = name.strip_suffix(".urdf").unwrap_or(name);
    BUNDLED_MODELS.iter().find(|(n, x)| *n == stem && !crate::io::mjcf::is_mjcf(x)).map(|(_, xml)| *xml)
}

/// The MJCF text of the bundled MJCF model `name` (with or without `.xml`).
pub fn bundled_mjcf(name: &str) -> Option<&'static str> {
    let stem = name.strip_suffix(".xml").unwrap_or(name);
    BUNDLED_MODELS.iter().find(|(n, x)| *n == stem && crate::io::mjcf::is_mjcf(x)).map(|(_, xml)| *xml)
}
