//! Shared code of the treedyn-vs-Pinocchio benchmarks: reading the states written by
//! `benches/states.py`, the list of timed algorithms and one call of each.
//!
//! States directory: `$TREEDYN_BENCH_STATES`, else `bench/states` of the repository.

use std::path::{Path, PathBuf};

use treedyn::io::mjcf::{model_from_mjcf_file, MjcfOptions};
use treedyn::urdf::{model_from_urdf_file, UrdfOptions};
use treedyn::{Constraint, ConstraintData, Data, Model, ProximalSettings, ReferenceFrame};

/// One model's benchmark states in treedyn's conventions (row-major, `count` rows each).
pub struct States {
    pub name: String,
    /// The model file, and its format (`urdf` or `mjcf`).
    pub path: String,
    pub format: String,
    pub floating: bool,
    /// Read with the mimic couplings (`UrdfOptions::mimic`, `MjcfOptions::mimic`).
    pub mimic: bool,
    pub order: i64,
    pub nq: usize,
    pub nv: usize,
    pub count: usize,
    /// The frame whose Jacobian is timed.
    pub frame: String,
    pub q: Vec<f64>,
    pub v: Vec<f64>,
    pub a: Vec<f64>,
    pub tau: Vec<f64>,
}

impl States {
    #[inline(always)]
    pub fn q(&self, k: usize) -> &[f64] {
        &self.q[k * self.nq..(k + 1) * self.nq]
    }
    #[inline(always)]
    pub fn v(&self, k: usize) -> &[f64] {
        &self.v[k * self.nv..(k + 1) * self.nv]
    }
    #[inline(always)]
    pub fn a(&self, k: usize) -> &[f64] {
        &self.a[k * self.nv..(k + 1) * self.nv]
    }
    #[inline(always)]
    pub fn tau(&self, k: usize) -> &[f64] {
        &self.tau[k * self.nv..(k + 1) * self.nv]
    }
}

/// `$TREEDYN_BENCH_STATES`, else `<repo>/bench/states`.
pub fn states_dir() -> PathBuf {
    match std::env::var_os("TREEDYN_BENCH_STATES") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("bench").join("states"),
    }
}

/// Value of `key` in the flat JSON header written by states.py (one `"key": value` per line).
fn json_value(text: &str, key: &str) -> Result<String, String> {
    let pat = format!("\"{key}\":");
    let start = text.find(&pat).ok_or_else(|| format!("key '{key}' missing"))? + pat.len();
    let rest = text[start..].trim_start();
    if let Some(s) = rest.strip_prefix('"') {
        let mut out = String::new();
        let mut chars = s.chars();
        while let Some(c) = chars.next() {
            match c {
                '"' => return Ok(out),
                '\\' => out.extend(chars.next()),
                c => out.push(c),
            }
        }
        Err(format!("unterminated string for '{key}'"))
    } else {
        let end = rest.find([',', '\n', '}']).unwrap_or(rest.len());
        Ok(rest[..end].trim().to_string())
    }
}

fn read_f64(bytes: &[u8], offset: &mut usize, n: usize, path: &Path) -> Result<Vec<f64>, String> {
    let end = *offset + 8 * n;
    if bytes.len() < end {
        return Err(format!("{} is too short", path.display()));
    }
    let out = bytes[*offset..end].chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
    *offset = end;
    Ok(out)
}

/// Reads one model's states (`<name>.json` and its treedyn binary file).
pub fn read_states(header: &Path) -> Result<States, String> {
    let err = |e: String| format!("{}: {e}", header.display());
    let text = std::fs::read_to_string(header).map_err(|e| err(e.to_string()))?;
    let get = |k: &str| json_value(&text, k).map_err(err);
    let num = |k: &str| -> Result<usize, String> { get(k)?.parse().map_err(|e| err(format!("{k}: {e}"))) };
    let (nq, nv, count) = (num("nq")?, num("nv")?, num("count")?);
    let bin = header.with_file_name(get("treedyn_file")?);
    let bytes = std::fs::read(&bin).map_err(|e| format!("{}: {e}", bin.display()))?;
    let mut off = 0;
    Ok(States {
        name: get("name")?,
        path: get("path")?,
        format: get("format")?,
        floating: get("floating")? == "true",
        mimic: json_value(&text, "mimic").is_ok_and(|x| x == "true"),
        order: get("order")?.parse().map_err(|e| err(format!("order: {e}")))?,
        nq,
        nv,
        count,
        frame: get("frame")?,
        q: read_f64(&bytes, &mut off, count * nq, &bin)?,
        v: read_f64(&bytes, &mut off, count * nv, &bin)?,
        a: read_f64(&bytes, &mut off, count * nv, &bin)?,
        tau: read_f64(&bytes, &mut off, count * nv, &bin)?,
    })
}

/// All models' states of `dir`, in the order of states.py's model list.
pub fn read_all_states(dir: &Path) -> Result<Vec<States>, String> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e} (run `python benches/states.py` first)", dir.display()))?;
    let mut all = Vec::new();
    for e in entries {
        let p = e.map_err(|e| e.to_string())?.path();
        if p.extension().is_some_and(|x| x == "json") {
            all.push(read_states(&p)?);
        }
    }
    if all.is_empty() {
        return Err(format!("no states in {} (run `python benches/states.py` first)", dir.display()));
    }
    all.sort_by_key(|s| s.order);
    Ok(all)
}

/// A model loaded for benchmarking, with its workspace and states.
pub struct Bench {
    pub model: Model,
    pub data: Data,
    pub states: States,
    pub frame: usize,
    /// Scratch of the finite-difference baseline.
    pub fd: FdScratch,
    /// The workspace of the model's constraint set ([`CONSTRAINT_SETS`]), if it has one.
    pub constraints: Option<ConstraintData>,
}

/// The constraint sets of the constrained-dynamics rows, per model: (model, kind, frames), each
/// frame a point contact (`point`, 3 rows) or a weld (`weld`, 6 rows); as `CONSTRAINT_SETS` of
/// benches/models.py and benches/pinocchio/timings.cpp.
pub const CONSTRAINT_SETS: [(&str, &str, &[&str]); 3] = [
    ("solo12", "point", &["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]),
    ("anymal", "point", &["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]),
    ("talos_full", "weld", &["left_sole_link", "right_sole_link"]),
];

/// The workspace of `model`'s constraint set, if [`CONSTRAINT_SETS`] has one for `name`.
fn constraint_data(name: &str, model: &Model) -> Result<Option<ConstraintData>, String> {
    let Some((_, kind, frames)) = CONSTRAINT_SETS.iter().find(|(n, _, _)| *n == name) else { return Ok(None) };
    let mut cs = Vec::new();
    for f in frames.iter() {
        let id = model.frame_id(f).map_err(|e| format!("{name}: {e}"))?;
        cs.push(if *kind == "weld" { Constraint::weld(model, id) } else { Constraint::point(model, id) }.map_err(|e| format!("{name}: {e}"))?);
    }
    ConstraintData::new(model, &cs).map(Some).map_err(|e| format!("{name}: {e}"))
}

/// Scratch of [`aba_central_differences`].
pub struct FdScratch {
    /// Perturbed q (nq) and v (nv), the tangent step (nv), ABA at ±ε (nv each).
    q: Vec<f64>,
    v: Vec<f64>,
    d: Vec<f64>,
    plus: Vec<f64>,
    /// `[∂q̈/∂q  ∂q̈/∂v]` (nv × 2nv, row-major).
    pub jac: Vec<f64>,
}

impl FdScratch {
    pub fn new(model: &Model) -> FdScratch {
        let (nq, nv) = (model.nq, model.nv);
        FdScratch { q: vec![0.0; nq], v: vec![0.0; nv], d: vec![0.0; nv], plus: vec![0.0; nv], jac: vec![0.0; 2 * nv * nv] }
    }
}

/// The baseline of the analytical ABA derivatives: `∂q̈/∂q` and `∂q̈/∂v` by central differences of
/// treedyn's own ABA (4·nv ABA calls, q perturbed on the manifold by `integrate`), into `fd.jac`.
pub fn aba_central_differences(model: &Model, data: &mut Data, fd: &mut FdScratch, q: &[f64], v: &[f64], tau: &[f64]) {
    const EPS: f64 = 1e-6;
    let nv = model.nv;
    fd.d.iter_mut().for_each(|x| *x = 0.0);
    fd.v.copy_from_slice(v);
    for k in 0..nv {
        // ∂/∂q_k: ABA at q ⊕ (±ε e_k)
        for (sign, first) in [(1.0, true), (-1.0, false)] {
            fd.d[k] = sign * EPS;
            treedyn::integrate(model, q, &fd.d, 1.0, &mut fd.q).unwrap();
            let a = treedyn::aba(model, data, &fd.q, v, tau, None).unwrap();
            if first {
                fd.plus.copy_from_slice(a);
            } else {
                for (r, (p, m)) in fd.plus.iter().zip(a).enumerate() {
                    fd.jac[r * 2 * nv + k] = (p - m) / (2.0 * EPS);
                }
            }
        }
        fd.d[k] = 0.0;
        // ∂/∂v_k: ABA at v ± ε e_k
        for (sign, first) in [(1.0, true), (-1.0, false)] {
            fd.v[k] = v[k] + sign * EPS;
            let a = treedyn::aba(model, data, q, &fd.v, tau, None).unwrap();
            if first {
                fd.plus.copy_from_slice(a);
            } else {
                for (r, (p, m)) in fd.plus.iter().zip(a).enumerate() {
                    fd.jac[r * 2 * nv + nv + k] = (p - m) / (2.0 * EPS);
                }
            }
        }
        fd.v[k] = v[k];
    }
}

impl Bench {
    pub fn new(states: States) -> Result<Bench, String> {
        let model = match states.format.as_str() {
            "mjcf" => model_from_mjcf_file(&states.path, &MjcfOptions { mimic: states.mimic, ..Default::default() }),
            _ => model_from_urdf_file(&states.path, &UrdfOptions { floating_base: states.floating, mimic: states.mimic, ..Default::default() }),
        }
        .map_err(|e| e.to_string())?;
        if model.nq != states.nq || model.nv != states.nv {
            return Err(format!(
                "{}: the states have (nq, nv) = ({}, {}) but the model ({}, {})",
                states.name, states.nq, states.nv, model.nq, model.nv
            ));
        }
        let frame = model.frame_id(&states.frame).map_err(|e| e.to_string())?;
        let data = Data::new(&model);
        let fd = FdScratch::new(&model);
        let constraints = constraint_data(&states.name, &model)?;
        Ok(Bench { model, data, states, frame, fd, constraints })
    }

    /// Sums of RNEA's τ and of ABA's q̈ over all states: independent of the coordinate order, so
    /// comparable with Pinocchio's (a check that both programs run the same model on the same states).
    pub fn checksums(&mut self) -> (f64, f64) {
        let (mut r, mut a) = (0.0, 0.0);
        for k in 0..self.states.count {
            let s = &self.states;
            r += treedyn::rnea(&self.model, &mut self.data, s.q(k), s.v(k), s.a(k)).unwrap().iter().sum::<f64>();
            a += treedyn::aba(&self.model, &mut self.data, s.q(k), s.v(k), s.tau(k), None).unwrap().iter().sum::<f64>();
        }
        (r, a)
    }

    /// Whether algorithm `alg` runs on this model (the constrained ones need a constraint set).
    pub fn has(&self, alg: usize) -> bool {
        !(CONSTRAINED_DYNAMICS..=CONSTRAINED_DYNAMICS_DERIVATIVES).contains(&alg) || self.constraints.is_some()
    }
}

/// The timed algorithms, by the key used in every result file (the labels of the report are in
/// benches/models.py; `aba_fd` is treedyn's own finite-difference baseline of the ABA derivatives;
/// the constrained three only on the models of [`CONSTRAINT_SETS`], see [`Bench::has`]; the
/// regressors and the centroidal ones on every model).
pub const ALGORITHMS: [&str; 22] = [
    "fk",
    "jacobian",
    "rnea",
    "crba",
    "aba",
    "bias",
    "coriolis",
    "minv",
    "rnea_derivatives",
    "aba_derivatives",
    "aba_fd",
    "constrained_dynamics",
    "impulse_dynamics",
    "constrained_dynamics_derivatives",
    // the regressors in the inertial parameters (every model)
    "torque_regressor",
    "kinetic_energy_regressor",
    "potential_energy_regressor",
    // centroidal dynamics (every model)
    "com_jacobian",
    "centroidal_map",
    "centroidal_momentum",
    "centroidal_map_derivative",
    "centroidal_derivatives",
];

pub const FK: usize = 0;
pub const JACOBIAN: usize = 1;
pub const RNEA: usize = 2;
pub const CRBA: usize = 3;
pub const ABA: usize = 4;
pub const BIAS: usize = 5;
pub const CORIOLIS: usize = 6;
pub const MINV: usize = 7;
pub const RNEA_DERIVATIVES: usize = 8;
pub const ABA_DERIVATIVES: usize = 9;
pub const ABA_FD: usize = 10;
pub const CONSTRAINED_DYNAMICS: usize = 11;
pub const IMPULSE_DYNAMICS: usize = 12;
pub const CONSTRAINED_DYNAMICS_DERIVATIVES: usize = 13;
pub const TORQUE_REGRESSOR: usize = 14;
pub const KINETIC_ENERGY_REGRESSOR: usize = 15;
pub const POTENTIAL_ENERGY_REGRESSOR: usize = 16;
pub const COM_JACOBIAN: usize = 17;
pub const CENTROIDAL_MAP: usize = 18;
pub const CENTROIDAL_MOMENTUM: usize = 19;
pub const CENTROIDAL_MAP_DERIVATIVE: usize = 20;
pub const CENTROIDAL_DERIVATIVES: usize = 21;

/// One call of algorithm `A` on state `k`; returns one entry of the result (to keep it observable).
#[inline(always)]
pub fn call<const A: usize>(b: &mut Bench, k: usize) -> f64 {
    let (m, d, s) = (&b.model, &mut b.data, &b.states);
    match A {
        FK => {
            treedyn::forward_kinematics(m, d, s.q(k)).unwrap();
            d.o_m[m.n_bodies() - 1].trans.0[0]
        }
        JACOBIAN => treedyn::frame_jacobian(m, d, s.q(k), b.frame, ReferenceFrame::Local).unwrap()[0],
        RNEA => treedyn::rnea(m, d, s.q(k), s.v(k), s.a(k)).unwrap()[0],
        CRBA => treedyn::crba(m, d, s.q(k)).unwrap()[0],
        ABA => treedyn::aba(m, d, s.q(k), s.v(k), s.tau(k), None).unwrap()[0],
        BIAS => treedyn::bias_forces(m, d, s.q(k), s.v(k), None).unwrap()[0],
        CORIOLIS => treedyn::coriolis_matrix(m, d, s.q(k), s.v(k)).unwrap()[0],
        MINV => treedyn::inverse_mass_matrix(m, d, s.q(k)).unwrap()[0],
        RNEA_DERIVATIVES => treedyn::rnea_derivatives(m, d, s.q(k), s.v(k), s.a(k), None).unwrap().0[0],
        ABA_DERIVATIVES => treedyn::aba_derivatives(m, d, s.q(k), s.v(k), s.tau(k), None).unwrap().0[0],
        ABA_FD => {
            aba_central_differences(m, d, &mut b.fd, s.q(k), s.v(k), s.tau(k));
            b.fd.jac[0]
        }
        CONSTRAINED_DYNAMICS => {
            let cd = b.constraints.as_mut().expect("a constraint set");
            treedyn::constrained_dynamics(m, d, cd, s.q(k), s.v(k), s.tau(k), &ProximalSettings::default()).unwrap().0[0]
        }
        IMPULSE_DYNAMICS => {
            let cd = b.constraints.as_mut().expect("a constraint set");
            treedyn::impulse_dynamics(m, d, cd, s.q(k), s.v(k), 0.0, &ProximalSettings::default()).unwrap().0[0]
        }
        CONSTRAINED_DYNAMICS_DERIVATIVES => {
            let cd = b.constraints.as_mut().expect("a constraint set");
            treedyn::constrained_dynamics_derivatives(m, d, cd, s.q(k), s.v(k), s.tau(k), &ProximalSettings::default()).unwrap().ddq_dq[0]
        }
        TORQUE_REGRESSOR => treedyn::torque_regressor(m, d, s.q(k), s.v(k), s.a(k)).unwrap()[0],
        KINETIC_ENERGY_REGRESSOR => treedyn::kinetic_energy_regressor(m, d, s.q(k), s.v(k)).unwrap()[0],
        POTENTIAL_ENERGY_REGRESSOR => treedyn::potential_energy_regressor(m, d, s.q(k)).unwrap()[0],
        COM_JACOBIAN => treedyn::com_jacobian(m, d, s.q(k)).unwrap()[0],
        CENTROIDAL_MAP => treedyn::centroidal_momentum_matrix(m, d, s.q(k)).unwrap()[0],
        CENTROIDAL_MOMENTUM => treedyn::centroidal_momentum(m, d, s.q(k), s.v(k)).unwrap().n.0[0],
        CENTROIDAL_MAP_DERIVATIVE => treedyn::centroidal_momentum_matrix_derivative(m, d, s.q(k), s.v(k)).unwrap()[0],
        CENTROIDAL_DERIVATIVES => treedyn::centroidal_momentum_derivatives(m, d, s.q(k), s.v(k)).unwrap().0[0],
        _ => unreachable!(),
    }
}

/// Calls `f(A)` with `A` the const index of algorithm `alg` (so that each algorithm gets its own
/// monomorphised loop, with no dispatch inside it).
#[macro_export]
macro_rules! dispatch {
    ($alg:expr, $f:ident ( $($args:expr),* )) => {
        match $alg {
            $crate::FK => $f::<{ $crate::FK }>($($args),*),
            $crate::JACOBIAN => $f::<{ $crate::JACOBIAN }>($($args),*),
            $crate::RNEA => $f::<{ $crate::RNEA }>($($args),*),
            $crate::CRBA => $f::<{ $crate::CRBA }>($($args),*),
            $crate::ABA => $f::<{ $crate::ABA }>($($args),*),
            $crate::BIAS => $f::<{ $crate::BIAS }>($($args),*),
            $crate::CORIOLIS => $f::<{ $crate::CORIOLIS }>($($args),*),
            $crate::MINV => $f::<{ $crate::MINV }>($($args),*),
            $crate::RNEA_DERIVATIVES => $f::<{ $crate::RNEA_DERIVATIVES }>($($args),*),
            $crate::ABA_DERIVATIVES => $f::<{ $crate::ABA_DERIVATIVES }>($($args),*),
            $crate::ABA_FD => $f::<{ $crate::ABA_FD }>($($args),*),
            $crate::CONSTRAINED_DYNAMICS => $f::<{ $crate::CONSTRAINED_DYNAMICS }>($($args),*),
            $crate::IMPULSE_DYNAMICS => $f::<{ $crate::IMPULSE_DYNAMICS }>($($args),*),
            $crate::CONSTRAINED_DYNAMICS_DERIVATIVES => $f::<{ $crate::CONSTRAINED_DYNAMICS_DERIVATIVES }>($($args),*),
            $crate::TORQUE_REGRESSOR => $f::<{ $crate::TORQUE_REGRESSOR }>($($args),*),
            $crate::KINETIC_ENERGY_REGRESSOR => $f::<{ $crate::KINETIC_ENERGY_REGRESSOR }>($($args),*),
            $crate::POTENTIAL_ENERGY_REGRESSOR => $f::<{ $crate::POTENTIAL_ENERGY_REGRESSOR }>($($args),*),
            $crate::COM_JACOBIAN => $f::<{ $crate::COM_JACOBIAN }>($($args),*),
            $crate::CENTROIDAL_MAP => $f::<{ $crate::CENTROIDAL_MAP }>($($args),*),
            $crate::CENTROIDAL_MOMENTUM => $f::<{ $crate::CENTROIDAL_MOMENTUM }>($($args),*),
            $crate::CENTROIDAL_MAP_DERIVATIVE => $f::<{ $crate::CENTROIDAL_MAP_DERIVATIVE }>($($args),*),
            $crate::CENTROIDAL_DERIVATIVES => $f::<{ $crate::CENTROIDAL_DERIVATIVES }>($($args),*),
            _ => unreachable!(),
        }
    };
}

/// CPU features the crate was compiled for (shows whether `-C target-cpu=native` was used).
pub fn target_features() -> Vec<&'static str> {
    let mut f = Vec::new();
    if cfg!(target_feature = "sse4.2") {
        f.push("sse4.2");
    }
    if cfg!(target_feature = "avx") {
        f.push("avx");
    }
    if cfg!(target_feature = "avx2") {
        f.push("avx2");
    }
    if cfg!(target_feature = "fma") {
        f.push("fma");
    }
    if cfg!(target_feature = "avx512f") {
        f.push("avx512f");
    }
    if cfg!(target_feature = "neon") {
        f.push("neon");
    }
    f
}
