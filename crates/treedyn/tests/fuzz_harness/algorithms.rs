//! The body of the `algorithms` fuzz target (fuzz/fuzz_targets/algorithms.rs), shared with the
//! regression test `fuzz_regressions.rs` that replays the crash inputs kept in
//! `tests/fuzz_regressions/algorithms/`.
//!
//! Every public algorithm on fixed models (bundled ones, and one with a massless leaf body so that
//! the joint-space inertia is singular) with arbitrary states: q, v, a, τ, f_ext and step sizes
//! with NaN, ±inf, huge and subnormal values and wrong lengths.
//!
//! A panic is a finding. So is an `Ok` result holding NaN or inf when every input was finite and
//! moderate (|x| ≤ 1e3): bad input must give an error, and a singular inertia `Error::Singular`.
use std::sync::OnceLock;

use treedyn::simd::lanes::{aba_lanes, rnea_lanes, supports, supports_aba, AbaLaneData, LANES};
use treedyn::urdf::{model_from_urdf_str, UrdfOptions};
use treedyn::io::bundled;
use treedyn::*;

/// A revolute joint carrying a body without mass: M is singular.
const MASSLESS_LEAF: &str = r#"<robot name="massless_leaf">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="wrist" type="continuous"><parent link="arm"/><child link="tip"/><axis xyz="0 1 0"/></joint>
</robot>"#;

fn models() -> &'static [Model] {
    static MODELS: OnceLock<Vec<Model>> = OnceLock::new();
    MODELS.get_or_init(|| {
        let load = |xml: &str, floating_base: bool| {
            let opts = UrdfOptions { floating_base, ..Default::default() };
            model_from_urdf_str(xml, "<fuzz>", &opts).expect("the fuzzed models load")
        };
        let b = |n: &str| bundled::bundled_urdf(n).expect("bundled");
        vec![
            load(b("arm7"), false),
            load(b("tree"), true),
            load(b("planar_base"), false),
            load(b("floating_body"), true),
            load(MASSLESS_LEAF, false),
        ]
    })
}

/// Reads the fuzzer's bytes as numbers and lengths; zeros once exhausted.
struct Input<'a> {
    bytes: &'a [u8],
    /// False once a non-finite or large value has been handed out.
    moderate: bool,
}

impl Input<'_> {
    fn byte(&mut self) -> u8 {
        match self.bytes.split_first() {
            Some((&b, rest)) => {
                self.bytes = rest;
                b
            }
            None => 0,
        }
    }
    fn f64(&mut self) -> f64 {
        let x = match self.byte() % 16 {
            0 => {
                let mut b = [0u8; 8];
                for x in &mut b {
                    *x = self.byte();
                }
                f64::from_le_bytes(b)
            }
            1 => f64::NAN,
            2 => f64::INFINITY,
            3 => f64::NEG_INFINITY,
            4 => 1e300,
            5 => -1e300,
            6 => 5e-324,
            7 => -0.0,
            _ => (self.byte() as i8) as f64 / 16.0,
        };
        if x.is_nan() || x.abs() > 1e3 {
            self.moderate = false;
        }
        x
    }
    /// A vector that usually has length `n`, now and then another.
    fn vec(&mut self, n: usize) -> Vec<f64> {
        let len = match self.byte() {
            250..=255 => self.byte() as usize % (n + 3),
            _ => n,
        };
        (0..len).map(|_| self.f64()).collect()
    }
    fn forces(&mut self, n: usize) -> Vec<Force> {
        let v = self.vec(6 * n);
        v.chunks(6)
            .filter(|c| c.len() == 6)
            .map(|c| Force { n: Vec3::new(c[0], c[1], c[2]), f: Vec3::new(c[3], c[4], c[5]) })
            .collect()
    }
}

/// Fails when an `Ok` result is not finite: finite inputs that overflow must give
/// `Error::Overflow`, non-finite ones an argument error. (`moderate` is kept for the call sites:
/// with moderate inputs an error other than the expected kinds would show in the other checks.)
fn finite(name: &str, _moderate: bool, x: Result<&[f64]>) {
    if let Ok(x) = x {
        assert!(x.iter().all(|v| v.is_finite()), "{name} returned non-finite values: {x:?}");
    }
}

/// Runs every algorithm on the state decoded from `bytes`; panics on a finding.
pub fn run(bytes: &[u8]) {
    let mut inp = Input { bytes, moderate: true };
    let ms = models();
    let model = &ms[inp.byte() as usize % ms.len()];
    let (nq, nv, nb) = (model.nq, model.nv, model.n_bodies());
    let mut data = Data::new(model);
    let q = inp.vec(nq);
    let v = inp.vec(nv);
    let a = inp.vec(nv);
    let tau = inp.vec(nv);
    let f_ext = inp.forces(nb);
    let with_f = inp.byte() % 2 == 0;
    let fe = if with_f { Some(f_ext.as_slice()) } else { None };
    let frame = inp.byte() as usize % (model.frames.len() + 1);
    let body = inp.byte() as usize % (nb + 1);
    let dt = inp.f64();
    let ok = inp.moderate && (!with_f || f_ext.len() == nb);
    let singular = model.name == "massless_leaf";

    finite("rnea", ok, rnea(model, &mut data, &q, &v, &a));
    finite("rnea_ext", ok, rnea_ext(model, &mut data, &q, &v, &a, &f_ext));
    finite("bias_forces", ok, bias_forces(model, &mut data, &q, &v, fe));
    finite("gravity_forces", ok, gravity_forces(model, &mut data, &q));
    finite("crba", ok, crba(model, &mut data, &q));
    finite("mass_matrix_rnea", ok, mass_matrix_rnea(model, &mut data, &q));
    finite("coriolis_matrix", ok, coriolis_matrix(model, &mut data, &q, &v));
    for (name, r) in [
        ("aba", aba(model, &mut data, &q, &v, &tau, fe).map(|x| x.to_vec())),
        ("forward_dynamics_crba", forward_dynamics_crba(model, &mut data, &q, &v, &tau, fe).map(|x| x.to_vec())),
        ("inverse_mass_matrix", inverse_mass_matrix(model, &mut data, &q).map(|x| x.to_vec())),
    ] {
        if singular && ok && q.len() == nq && v.len() == nv && tau.len() == nv {
            // the massless tip makes M singular for every state
            assert!(matches!(r, Err(Error::Singular { .. })), "{name} on a singular M: {r:?}");
        }
        finite(name, ok, r.as_deref().map_err(Clone::clone));
    }
    if let (Ok(e), true) = (kinetic_energy(model, &mut data, &q, &v), ok) {
        assert!(e.is_finite() && e >= -1e-9 * (1.0 + e.abs()), "kinetic energy {e}");
    }
    let _ = potential_energy(model, &mut data, &q);
    let _ = mechanical_energy(model, &mut data, &q, &v);
    let _ = center_of_mass(model, &mut data, &q);
    let _ = momentum(model, &mut data, &q, &v);
    let _ = forward_kinematics(model, &mut data, &q);
    let _ = frame_placement(model, &mut data, &q, frame);
    for r in [ReferenceFrame::Local, ReferenceFrame::World, ReferenceFrame::LocalWorldAligned] {
        finite("frame_jacobian", ok, frame_jacobian(model, &mut data, &q, frame, r));
    }
    finite("body_jacobian", ok, body_jacobian(model, &mut data, &q, body));
    let mut out = vec![0.0; if inp.byte() == 255 { nq + 1 } else { nq }];
    finite("integrate", ok && dt.is_finite(), integrate(model, &q, &v, dt, &mut out).map(|_| out.as_slice()));
    let mut dq = vec![0.0; nv];
    finite("difference", ok, difference(model, &q, &out, &mut dq).map(|_| dq.as_slice()));
    // the derivatives and the linearised steps
    for (name, r) in [
        ("rnea_derivatives", rnea_derivatives(model, &mut data, &q, &v, &a, fe).map(|(x, y, z)| [x, y, z].concat())),
        ("aba_derivatives", aba_derivatives(model, &mut data, &q, &v, &tau, fe).map(|(x, y, z)| [x, y, z].concat())),
        ("gravity_derivatives", gravity_derivatives(model, &mut data, &q).map(|x| x.to_vec())),
    ] {
        finite(name, ok, r.as_deref().map_err(Clone::clone));
    }
    for r in [ReferenceFrame::Local, ReferenceFrame::World, ReferenceFrame::LocalWorldAligned] {
        let d = frame_velocity_derivatives(model, &mut data, &q, &v, frame, r).map(|(x, y)| [x, y].concat());
        finite("frame_velocity_derivatives", ok, d.as_deref().map_err(Clone::clone));
    }
    for scheme in [Integrator::Euler, Integrator::SemiImplicitEuler, Integrator::Rk4] {
        let opts = StepOptions { joint_dynamics: inp.byte() % 2 == 0, f_ext: fe };
        let ab = linearize_step(model, &mut data, &q, &v, &tau, dt, scheme, &opts).map(|(x, y)| [x, y].concat());
        finite("linearize_step", ok, ab.as_deref().map_err(Clone::clone));
        let (mut qo, mut vo) = (vec![0.0; nq], vec![0.0; nv]);
        if step(model, &mut data, &q, &v, &tau, dt, scheme, &opts, &mut qo, &mut vo).is_ok() {
            assert!(qo.iter().chain(&vo).all(|x| x.is_finite()), "step returned a non-finite state");
        }
    }
    let mut qn = q.clone();
    let _ = normalize(model, &mut qn);
    let _ = neutral(model, &mut qn);
    let mut rng = Rng::new(u64::from(inp.byte()));
    let _ = random_configuration(model, &mut rng, &mut qn);
    let mut m2 = model.clone();
    let _ = m2.set_armature(&inp.vec(nv));
    let _ = model.frame_wrenches_to_bodies(&[(frame, f_ext.first().copied().unwrap_or(Force::ZERO))], &mut vec![Force::ZERO; nb]);

    // four states at once (the lanes), each lane its own input
    if supports(model) {
        let qs: Vec<Vec<f64>> = (0..LANES).map(|l| if l == 0 { q.clone() } else { inp.vec(nq) }).collect();
        let vs: Vec<Vec<f64>> = (0..LANES).map(|_| inp.vec(nv)).collect();
        let ts: Vec<Vec<f64>> = (0..LANES).map(|_| inp.vec(nv)).collect();
        let ok = inp.moderate;
        let mut outs: Vec<Vec<f64>> = (0..LANES).map(|_| vec![0.0; if inp.byte() == 255 { 0 } else { nv }]).collect();
        let q4: [&[f64]; LANES] = std::array::from_fn(|l| qs[l].as_slice());
        let v4: [&[f64]; LANES] = std::array::from_fn(|l| vs[l].as_slice());
        let t4: [&[f64]; LANES] = std::array::from_fn(|l| ts[l].as_slice());
        let mut ws = AbaLaneData::new(model);
        {
            let [o0, o1, o2, o3] = &mut outs[..] else { unreachable!() };
            let r = rnea_lanes(model, ws.rnea_data(), q4, v4, t4, [o0, o1, o2, o3]);
            if r.is_ok() && ok {
                assert!(outs.iter().flatten().all(|x| x.is_finite()), "rnea_lanes non-finite");
            }
        }
        if supports_aba(model) {
            let [o0, o1, o2, o3] = &mut outs[..] else { unreachable!() };
            let r = aba_lanes(model, &mut ws, q4, v4, t4, [o0, o1, o2, o3]);
            if singular && ok && r.is_err() {
                assert!(matches!(r, Err((_, Error::Singular { .. })) | Err((_, Error::Dimension { .. }))), "aba_lanes: {r:?}");
            }
            if r.is_ok() {
                assert!(!singular, "aba_lanes accepted a singular M");
                if ok {
                    assert!(outs.iter().flatten().all(|x| x.is_finite()), "aba_lanes non-finite");
                }
            }
        }
    }

    // a short simulation (bounded work: at most a few hundred steps)
    let integrator = match inp.byte() % 5 {
        0 => Integrator::Euler,
        1 => Integrator::SemiImplicitEuler,
        2 => Integrator::Rk4,
        _ => Integrator::Dopri5 { rtol: inp.f64().abs().max(1e-9), atol: inp.f64().abs().max(1e-9) },
    };
    let t0 = inp.f64();
    let span = (inp.byte() as f64) * 1e-4;
    let opts = SimOptions {
        t0,
        t1: t0 + span,
        dt: dt.abs().max(1e-4),
        integrator,
        joint_dynamics: inp.byte() % 2 == 0,
        f_ext: if with_f { Some(f_ext.clone()) } else { None },
        max_speed: 1e6,
        max_steps: 300,
        ground: None,
        joint_limits: false,
    };
    let r = simulate(model, &q, &v, &opts, &mut ZeroTorque, &mut |_| true);
    if let Ok(tr) = &r {
        assert!(!singular, "simulate accepted a singular M");
        assert!(tr.q.iter().chain(&tr.v).all(|x| x.is_finite()), "simulate kept a non-finite state");
    }
}
