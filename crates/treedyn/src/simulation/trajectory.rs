//! Sampled joint trajectories: interpolation of a reference, and inverse dynamics along a
//! trajectory (Modern Robotics' InverseDynamicsTrajectory, on the configuration manifold and for
//! non-uniform sampling).
//!
//! Derivatives of a sampled q(t) are taken in the tangent space at each sample k: the tangent
//! coordinates `ξ_j = q_k ⊖ q_j` of the five nearest samples are differentiated with Fornberg's
//! finite-difference weights for their (possibly uneven) times, which is 4th-order accurate for
//! q̇ and 3rd-order for q̈ (one-sided windows at the ends). `ξ'(t_k) = v_k` and `ξ''(t_k) = v̇_k` (the
//! body acceleration), so q̈ is taken from q directly rather than by differentiating an estimated v.
//! Measured (noisy) data should be filtered first: finite differences amplify noise.

use crate::model::configuration::{difference, integrate};
use crate::model::data::Data;
use crate::error::{Error, Result};
use crate::model::Model;
use crate::algorithms::rnea::rnea;

/// A reference trajectory sampled at increasing times: q (n × nq), v and a (n × nv), row-major.
/// Between samples, q is interpolated along the manifold and v, a linearly; outside the time range
/// the first or last sample is held (with v and a of that sample).
#[derive(Clone, Debug)]
pub struct Reference {
    t: Vec<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    nq: usize,
    nv: usize,
    tmp: Vec<f64>,
}

impl Reference {
    /// From samples; `v` and `a` are differentiated from q (and v) when not given.
    pub fn new(model: &Model, t: &[f64], q: &[f64], v: Option<&[f64]>, a: Option<&[f64]>) -> Result<Self> {
        let n = t.len();
        check_times(t)?;
        let (nq, nv) = (model.nq, model.nv);
        check_rows("q", q, n, nq)?;
        for k in 0..n {
            model.check_q(&q[k * nq..(k + 1) * nq]).map_err(|e| at_sample(e, "q", k))?;
        }
        let given_v = v.is_some();
        let v = match v {
            Some(v) => {
                check_rows("v", v, n, nv)?;
                v.to_vec()
            }
            None => derivative_q(model, t, q, 1)?,
        };
        let a = match (a, given_v) {
            (Some(a), _) => {
                check_rows("a", a, n, nv)?;
                a.to_vec()
            }
            (None, true) => derivative_v(t, &v, nv),
            (None, false) => derivative_q(model, t, q, 2)?,
        };
        Ok(Reference { t: t.to_vec(), q: q.to_vec(), v, a, nq, nv, tmp: vec![0.0; nv] })
    }
    /// The velocities at the samples (n × nv, row-major): as given, or differentiated from q.
    pub fn velocities(&self) -> &[f64] {
        &self.v
    }
    /// The accelerations at the samples (n × nv, row-major): as given, or differentiated.
    pub fn accelerations(&self) -> &[f64] {
        &self.a
    }
    /// Configuration size.
    pub fn nq(&self) -> usize {
        self.nq
    }
    /// Velocity size.
    pub fn nv(&self) -> usize {
        self.nv
    }
    /// The reference at time `t`: q (nq), v (nv), a (nv) into the outputs.
    pub fn sample(&mut self, model: &Model, t: f64, q: &mut [f64], v: &mut [f64], a: &mut [f64]) -> Result<()> {
        let (nq, nv) = (self.nq, self.nv);
        let n = self.t.len();
        let row_q = |k: usize| k * nq..(k + 1) * nq;
        let row_v = |k: usize| k * nv..(k + 1) * nv;
        if n == 1 || t <= self.t[0] || t >= self.t[n - 1] {
            let k = if n == 1 || t <= self.t[0] { 0 } else { n - 1 };
            q.copy_from_slice(&self.q[row_q(k)]);
            v.copy_from_slice(&self.v[row_v(k)]);
            a.copy_from_slice(&self.a[row_v(k)]);
            return Ok(());
        }
        // the interval [t_k, t_{k+1}] holding t
        let k = self.t.partition_point(|&x| x <= t) - 1;
        let s = (t - self.t[k]) / (self.t[k + 1] - self.t[k]);
        difference(model, &self.q[row_q(k)], &self.q[row_q(k + 1)], &mut self.tmp)?;
        integrate(model, &self.q[row_q(k)], &self.tmp, s, q)?;
        for i in 0..nv {
            v[i] = (1.0 - s) * self.v[k * nv + i] + s * self.v[(k + 1) * nv + i];
            a[i] = (1.0 - s) * self.a[k * nv + i] + s * self.a[(k + 1) * nv + i];
        }
        Ok(())
    }
}

/// Joint forces along a trajectory: τ_k = RNEA(q_k, v_k, a_k) for samples t (n), q (n × nq); v and
/// a (n × nv) are differentiated from the samples when not given. Returns τ (n × nv, row-major).
pub fn inverse_dynamics_trajectory(
    model: &Model,
    data: &mut Data,
    t: &[f64],
    q: &[f64],
    v: Option<&[f64]>,
    a: Option<&[f64]>,
) -> Result<Vec<f64>> {
    let r = Reference::new(model, t, q, v, a)?;
    let (nq, nv) = (model.nq, model.nv);
    let mut tau = vec![0.0; t.len() * nv];
    for k in 0..t.len() {
        let tk = rnea(model, data, &r.q[k * nq..(k + 1) * nq], &r.v[k * nv..(k + 1) * nv], &r.a[k * nv..(k + 1) * nv])
            .map_err(|e| at_sample(e, "state", k))?;
        tau[k * nv..(k + 1) * nv].copy_from_slice(tk);
    }
    Ok(tau)
}

fn check_times(t: &[f64]) -> Result<()> {
    if t.is_empty() {
        return Err(Error::InvalidArgument { argument: "t".into(), message: "is empty".into() });
    }
    if let Some(k) = t.iter().position(|x| !x.is_finite()) {
        return Err(Error::NonFinite { argument: "t".into(), index: k });
    }
    if let Some(k) = (1..t.len()).find(|&k| t[k] <= t[k - 1]) {
        return Err(Error::InvalidArgument {
            argument: "t".into(),
            message: format!("must be strictly increasing (t[{}] = {} ≥ t[{k}] = {})", k - 1, t[k - 1], t[k]),
        });
    }
    Ok(())
}

fn check_rows(name: &str, x: &[f64], n: usize, width: usize) -> Result<()> {
    if x.len() != n * width {
        return Err(Error::InvalidArgument {
            argument: name.into(),
            message: format!("has {} numbers, expected {n} samples × {width} = {}", x.len(), n * width),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite { argument: format!("{name}[{}]", i / width.max(1)), index: i % width.max(1) });
    }
    Ok(())
}

fn at_sample(e: Error, name: &str, k: usize) -> Error {
    e.for_argument(&format!("{name}[{k}]"))
}

/// Finite-difference weights (Fornberg, 1988) at `z` for nodes `x`: `w[j][d]` is the weight of
/// node j in the d-th derivative, d = 0..=2.
fn fornberg(z: f64, x: &[f64], w: &mut [[f64; 3]]) {
    let n = x.len();
    for row in w.iter_mut().take(n) {
        *row = [0.0; 3];
    }
    w[0][0] = 1.0;
    let (mut c1, mut c4) = (1.0, x[0] - z);
    for i in 1..n {
        let mn = i.min(2);
        let (mut c2, c5) = (1.0, c4);
        c4 = x[i] - z;
        for j in 0..i {
            let c3 = x[i] - x[j];
            c2 *= c3;
            if j == i - 1 {
                for k in (1..=mn).rev() {
                    w[i][k] = c1 * (k as f64 * w[i - 1][k - 1] - c5 * w[i - 1][k]) / c2;
                }
                w[i][0] = -c1 * c5 * w[i - 1][0] / c2;
            }
            for k in (1..=mn).rev() {
                w[j][k] = (c4 * w[j][k] - k as f64 * w[j][k - 1]) / c3;
            }
            w[j][0] = c4 * w[j][0] / c3;
        }
        c1 = c2;
    }
}

/// The window of (up to) five samples nearest to sample k.
fn window(n: usize, k: usize) -> std::ops::Range<usize> {
    let m = n.min(5);
    let first = k.saturating_sub(m / 2).min(n - m);
    first..first + m
}

/// First (`order` = 1) or second (`order` = 2) time derivative of q at every sample, in the tangent
/// space at that sample, from the five nearest samples (n × nv).
fn derivative_q(model: &Model, t: &[f64], q: &[f64], order: usize) -> Result<Vec<f64>> {
    let (n, nq, nv) = (t.len(), model.nq, model.nv);
    let mut out = vec![0.0; n * nv];
    if n < order + 1 {
        return Ok(out);
    }
    let mut d = vec![0.0; nv];
    let mut w = [[0.0; 3]; 5];
    for k in 0..n {
        let win = window(n, k);
        fornberg(t[k], &t[win.clone()], &mut w);
        for (j, s) in win.enumerate() {
            if s == k {
                continue; // q_k ⊖ q_k = 0
            }
            difference(model, &q[k * nq..(k + 1) * nq], &q[s * nq..(s + 1) * nq], &mut d)?;
            for i in 0..nv {
                out[k * nv + i] += w[j][order] * d[i];
            }
        }
    }
    Ok(out)
}

/// Time derivative of a sampled vector signal (n × nv) from the five nearest samples.
fn derivative_v(t: &[f64], v: &[f64], nv: usize) -> Vec<f64> {
    let n = t.len();
    let mut out = vec![0.0; n * nv];
    if n < 2 {
        return out;
    }
    let mut w = [[0.0; 3]; 5];
    for k in 0..n {
        let win = window(n, k);
        fornberg(t[k], &t[win.clone()], &mut w);
        for (j, s) in win.enumerate() {
            for i in 0..nv {
                out[k * nv + i] += w[j][1] * v[s * nv + i];
            }
        }
    }
    out
}
