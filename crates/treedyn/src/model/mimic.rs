//! Mimic joints: a joint whose coordinate follows another's, `q_mimic = multiplier · q_primary +
//! offset` (URDF `<mimic>`, MJCF `<equality><joint polycoef>` with a linear polynomial).
//!
//! **The tree stays the tree.** Every body keeps its joint, and the recursions of the algorithms
//! run on the tree's own coordinates, `q_tree` (`Model::nq_tree`) and `v_tree` (`Model::nv_tree`),
//! one per coordinate of every joint, in body order, exactly as for a model without mimic joints.
//! The model's coordinates q (`Model::nq`) and v (`Model::nv`) are the independent ones: the tree
//! coordinates of every joint but the mimic joints, in body order. The map between them is affine,
//!
//! `q_tree = G q + o`,  `v_tree = G v`,  `a_tree = G a`,
//!
//! with G (nv_tree × nv) a selection matrix scaled by the multipliers: row t of G holds one entry,
//! 1 for a coordinate of an independent joint and the multiplier of a mimic joint in the column of
//! its primary (chains of mimics resolved to the independent primary, their multipliers and offsets
//! composed); o holds the offsets (zero but for mimic joints). Every mimic joint has one coordinate
//! (revolute, continuous, prismatic; hinge, slide), so G acts on q and on v alike and the tangent
//! perturbation of a mimic coordinate is the coordinate itself. By the principle of virtual work
//! the model's joint forces are `τ = Gᵀ τ_tree`, and
//!
//! `M = Gᵀ M_tree G`, `c̃ = Gᵀ c̃_tree`, `C = Gᵀ C_tree G`, `J = J_tree G`,
//! `∂τ/∂q = Gᵀ (∂τ_tree/∂q_tree) G` (and for ∂/∂v), `∂V/∂q = (∂V/∂q_tree) G`,
//!
//! while placements, frames and energies are those of the tree at `q_tree`, `v_tree`. The armature
//! of the model's coordinates (`Model::armature`, nv) is added to `diag(M)` and as `armature_k a_k`
//! to τ after the reduction (G has one entry per row, so `Gᵀ diag(a_tree) G` is diagonal: a mimic
//! joint's armature `a_t` folds into its primary's as `multiplier² a_t` when the model is loaded;
//! damping and springs fold the same way, Coulomb friction as `|multiplier| μ_t`).
//!
//! A model without mimic joints has no [`Coupling`] (`Model::coupling` is `None`, G = I): every
//! public entry point tests that once and runs the tree code directly.
//!
//! **Forward dynamics.** ABA's recursion eliminates one joint at a time from the leaves and cannot
//! carry a coupling between two branches, so for a model with mimic joints [`crate::aba()`],
//! [`crate::forward_dynamics_crba`] and [`crate::inverse_mass_matrix`] solve `M q̈ = τ − c̃` with
//! the reduced M (CRBA on the tree, then `Gᵀ M_tree G` and the armature) and a dense Cholesky
//! factorisation `M = L Lᵀ`, left in `Data::ltdl`.

use crate::model::{Model, NO_PARENT};

/// The entry of [`Coupling::joint_q`] and [`Coupling::joint_v`] for body 0 and for mimic joints,
/// which have no coordinates of their own.
pub const NO_INDEX: usize = usize::MAX;

/// One mimic joint, resolved to its independent primary.
#[derive(Clone, Debug, PartialEq)]
pub struct Mimic {
    /// The body moved by the mimic joint (`Model::joints[joint]` is the joint).
    pub joint: usize,
    /// The body of the independent joint it follows (a chain of mimics resolved to its end).
    pub primary: usize,
    /// `q_mimic = multiplier · q_primary + offset`.
    pub multiplier: f64,
    /// See `multiplier` (rad or m).
    pub offset: f64,
}

/// A coupling as an importer read it, before chains are resolved: joint `joint` (a body) follows
/// joint `primary` (a body, perhaps a mimic joint itself).
#[derive(Clone, Debug)]
pub(crate) struct MimicSpec {
    pub joint: usize,
    pub primary: usize,
    pub multiplier: f64,
    pub offset: f64,
}

/// The map from the model's (independent) coordinates to the tree's: `q_tree[t] = q_scale[t] ·
/// q[q_source[t]] + q_offset[t]`, `v_tree[t] = v_scale[t] · v[v_source[t]]` (see the module
/// documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct Coupling {
    /// The mimic joints, in body order.
    pub mimics: Vec<Mimic>,
    /// Per coordinate of q_tree (nq_tree): the coordinate of q it follows.
    pub q_source: Vec<usize>,
    /// Per coordinate of q_tree: the factor (1 for an independent joint, the multiplier for a
    /// mimic joint).
    pub q_scale: Vec<f64>,
    /// Per coordinate of q_tree: the offset (0 for an independent joint).
    pub q_offset: Vec<f64>,
    /// Per coordinate of v_tree (nv_tree): the coordinate of v it follows.
    pub v_source: Vec<usize>,
    /// Per coordinate of v_tree: the factor (row t of G holds `v_scale[t]` in column
    /// `v_source[t]`).
    pub v_scale: Vec<f64>,
    /// Per body: the first index of its joint's coordinates in q ([`NO_INDEX`] for body 0 and the
    /// mimic joints).
    pub joint_q: Vec<usize>,
    /// Per body: the first index of its joint's coordinates in v ([`NO_INDEX`] for body 0 and
    /// the mimic joints).
    pub joint_v: Vec<usize>,
    /// The body whose joint owns each coordinate of v (nv).
    pub v_body: Vec<usize>,
    /// nv_tree zeros: the armature the tree passes add (the model's is added after the reduction).
    pub(crate) zero_armature: Vec<f64>,
}

impl Coupling {
    /// `q_tree = G q + o` (q: nq, q_tree: nq_tree).
    #[inline]
    pub fn tree_configuration(&self, q: &[f64], q_tree: &mut [f64]) {
        for (t, x) in q_tree.iter_mut().enumerate() {
            *x = self.q_scale[t] * q[self.q_source[t]] + self.q_offset[t];
        }
    }
    /// `v_tree = G v` (v: nv, v_tree: nv_tree), for velocities and accelerations.
    #[inline]
    pub fn tree_velocity(&self, v: &[f64], v_tree: &mut [f64]) {
        for (t, x) in v_tree.iter_mut().enumerate() {
            *x = self.v_scale[t] * v[self.v_source[t]];
        }
    }
    /// `tau = Gᵀ tau_tree` (tau_tree: nv_tree, tau: nv): joint forces (or any row vector).
    #[inline]
    pub fn reduce_forces(&self, tau_tree: &[f64], tau: &mut [f64]) {
        tau.fill(0.0);
        for (t, x) in tau_tree.iter().enumerate() {
            tau[self.v_source[t]] += self.v_scale[t] * x;
        }
    }
    /// `a = Gᵀ a_tree G` (a_tree: nv_tree × nv_tree, a: nv × nv, row-major): M, C, ∂τ/∂q, ∂τ/∂v.
    pub fn reduce_matrix(&self, a_tree: &[f64], a: &mut [f64]) {
        let (nt, n) = (self.v_source.len(), self.v_body.len());
        a.fill(0.0);
        for r in 0..nt {
            let (sr, gr) = (self.v_source[r], self.v_scale[r]);
            let row = &a_tree[r * nt..(r + 1) * nt];
            let out = &mut a[sr * n..(sr + 1) * n];
            for (c, x) in row.iter().enumerate() {
                if *x != 0.0 {
                    out[self.v_source[c]] += gr * self.v_scale[c] * x;
                }
            }
        }
    }
    /// `a = a_tree G` (a_tree: rows × nv_tree, a: rows × nv, row-major): Jacobians, ∂V/∂q.
    pub fn reduce_columns(&self, rows: usize, a_tree: &[f64], a: &mut [f64]) {
        let nt = self.v_source.len();
        let n = a.len() / rows.max(1);
        a.fill(0.0);
        for r in 0..rows {
            let (row, out) = (&a_tree[r * nt..(r + 1) * nt], &mut a[r * n..(r + 1) * n]);
            for (c, x) in row.iter().enumerate() {
                out[self.v_source[c]] += self.v_scale[c] * x;
            }
        }
    }
}

impl Model {
    /// The mimic joints (empty for a model without any).
    pub fn mimic_joints(&self) -> &[Mimic] {
        self.coupling.as_deref().map_or(&[], |c| &c.mimics)
    }
    /// The coupling matrix G of `v_tree = G v` (nv_tree × nv, row-major; the identity without
    /// mimic joints): row t holds the factor of tree coordinate t in the column of the model's
    /// coordinate it follows.
    pub fn coupling_matrix(&self) -> Vec<f64> {
        let (nt, n) = (self.nv_tree, self.nv);
        let mut g = vec![0.0; nt * n];
        match self.coupling.as_deref() {
            Some(c) => (0..nt).for_each(|t| g[t * n + c.v_source[t]] = c.v_scale[t]),
            None => (0..n).for_each(|k| g[k * n + k] = 1.0),
        }
        g
    }
    /// The mimic joint of body `body`, if its joint is one.
    pub fn mimic_of(&self, body: usize) -> Option<&Mimic> {
        self.mimic_joints().iter().find(|m| m.joint == body)
    }
    /// The first index in q of the coordinates of the joint of body `body` (1..n_bodies): its
    /// `idx_q` for a model without mimic joints; an error naming the joint it copies for a mimic
    /// joint, which has no coordinates in q.
    pub fn q_index(&self, body: usize) -> crate::Result<usize> {
        self.coordinate_index(body, "q").map(|(q, _)| q)
    }
    /// The first index in v of the coordinates of the joint of body `body`, as [`Model::q_index`].
    pub fn v_index(&self, body: usize) -> crate::Result<usize> {
        self.coordinate_index(body, "v").map(|(_, v)| v)
    }
    /// `(nq, nv)` of the joint of body `body` (1..n_bodies) in the model's coordinates: (0, 0)
    /// for a mimic joint, whose coordinate is its primary's.
    pub fn joint_dims(&self, body: usize) -> crate::Result<(usize, usize)> {
        let j = self.moving_joint(body)?;
        Ok(if self.mimic_of(body).is_some() { (0, 0) } else { (j.nq(), j.nv()) })
    }
    /// The joint of body `body`, or an error naming the bad index.
    fn moving_joint(&self, body: usize) -> crate::Result<&crate::model::Joint> {
        if body == 0 || body >= self.n_bodies() {
            return Err(crate::Error::InvalidArgument {
                argument: "joint".into(),
                message: format!("body index {body} is not a moving joint (1..{})", self.n_bodies()),
            });
        }
        Ok(&self.joints[body])
    }
    fn coordinate_index(&self, body: usize, what: &str) -> crate::Result<(usize, usize)> {
        let j = self.moving_joint(body)?;
        match self.coupling.as_deref() {
            None => Ok((j.idx_q, j.idx_v)),
            Some(c) if c.joint_q[body] != NO_INDEX => Ok((c.joint_q[body], c.joint_v[body])),
            Some(_) => {
                let m = self.mimic_of(body).expect("a mimic joint");
                Err(crate::Error::InvalidArgument {
                    argument: "joint".into(),
                    message: format!(
                        "joint '{}' is a mimic joint: it has no coordinate in {what}, it copies joint '{}' ({} = {} · {} + {})",
                        j.name, self.joints[m.primary].name, j.name, m.multiplier, self.joints[m.primary].name, m.offset
                    ),
                })
            }
        }
    }
    /// The body whose joint owns coordinate `k` of v (the model's coordinates).
    pub fn coordinate_body(&self, k: usize) -> usize {
        match self.coupling.as_deref() {
            None => self.v_body[k],
            Some(c) => c.v_body[k],
        }
    }
    /// The armature the tree's passes add per coordinate of v_tree: the model's without mimic
    /// joints; zeros with them (the model's armature is added after the reduction).
    #[inline(always)]
    pub(crate) fn tree_armature(&self) -> &[f64] {
        match self.coupling.as_deref() {
            None => &self.armature,
            Some(c) => &c.zero_armature,
        }
    }
    /// Calls `f(body, joint, index in q, index in v)` for every joint with coordinates of its own
    /// (all moving joints but the mimic joints), in body order, with the indices in the model's q
    /// and v.
    #[inline(always)]
    pub(crate) fn for_each_coordinate_joint(&self, mut f: impl FnMut(usize, &crate::model::Joint, usize, usize)) {
        // one loop and one call of f (two would make the compiler call f out of line)
        let c = self.coupling.as_deref();
        for (b, j) in self.joints.iter().enumerate().skip(1) {
            let (iq, iv) = match c {
                None => (j.idx_q, j.idx_v),
                Some(c) if c.joint_q[b] == NO_INDEX => continue,
                Some(c) => (c.joint_q[b], c.joint_v[b]),
            };
            f(b, j, iq, iv);
        }
    }
    /// Couples the joints of `specs` to their primaries (after every body was added and the
    /// per-coordinate vectors were filled in tree coordinates): resolves chains, numbers the
    /// independent coordinates, and rewrites the per-coordinate vectors (limits, joint dynamics,
    /// armature, springs, quaternion indices) for them. `Err((k, message))` names the spec at
    /// fault: a mimic or primary that is not a one-coordinate joint, a joint coupled twice, a cycle.
    /// `Ok` holds the warnings, each with the spec it is about (the importer adds file and line).
    pub(crate) fn couple(&mut self, specs: &[MimicSpec]) -> std::result::Result<Vec<(usize, String)>, (usize, String)> {
        if specs.is_empty() {
            return Ok(Vec::new());
        }
        let nb = self.n_bodies();
        let one = |m: &Model, b: usize| m.joints[b].nq() == 1 && m.joints[b].nv() == 1;
        let mut direct: Vec<Option<usize>> = vec![None; nb];
        for (k, s) in specs.iter().enumerate() {
            let (j, p) = (&self.joints[s.joint], &self.joints[s.primary]);
            if !one(self, s.joint) {
                return Err((k, format!(
                    "is a {} joint with {} coordinates: only one-coordinate joints (revolute, continuous, prismatic; hinge, slide) can mimic another",
                    j.kind,
                    j.nv()
                )));
            }
            if s.primary == 0 || !one(self, s.primary) {
                return Err((k, format!(
                    "mimics joint '{}', a {} joint: only a one-coordinate joint (revolute, continuous, prismatic; hinge, slide) can be mimicked",
                    p.name, p.kind
                )));
            }
            if s.primary == s.joint {
                return Err((k, "mimics itself".into()));
            }
            if !(s.multiplier.is_finite() && s.offset.is_finite()) {
                return Err((k, format!("has a non-finite multiplier {} or offset {}", s.multiplier, s.offset)));
            }
            if let Some(prev) = direct[s.joint] {
                return Err((k, format!("is coupled twice: to joint '{}' and to joint '{}'", self.joints[specs[prev].primary].name, p.name)));
            }
            direct[s.joint] = Some(k);
        }
        // chains resolved to their independent end, multipliers and offsets composed:
        // q_a = m1 q_b + o1 and q_b = m2 q_c + o2 give q_a = (m1 m2) q_c + (m1 o2 + o1)
        let mut mimics = Vec::new();
        for b in 1..nb {
            let Some(k0) = direct[b] else { continue };
            let (mut mult, mut off) = (1.0, 0.0);
            let mut path = vec![b];
            let mut k = k0;
            loop {
                let s = &specs[k];
                off += mult * s.offset;
                mult *= s.multiplier;
                if path.contains(&s.primary) {
                    let names: Vec<String> = path.iter().chain([&s.primary]).map(|&x| format!("'{}'", self.joints[x].name)).collect();
                    return Err((k0, format!(
                        "is part of a cycle of mimic joints ({}): one joint of a coupling must be independent",
                        names.join(" mimics ")
                    )));
                }
                path.push(s.primary);
                match direct[s.primary] {
                    Some(next) => k = next,
                    None => break,
                }
            }
            mimics.push(Mimic { joint: b, primary: *path.last().expect("a primary"), multiplier: mult, offset: off });
        }
        // the independent coordinates, in body order
        let (mut nq, mut nv) = (0, 0);
        let mut joint_q = vec![NO_INDEX; nb];
        let mut joint_v = vec![NO_INDEX; nb];
        let mut independent = Vec::new();
        for b in 1..nb {
            if direct[b].is_none() {
                joint_q[b] = nq;
                joint_v[b] = nv;
                independent.push(b);
                nq += self.joints[b].nq();
                nv += self.joints[b].nv();
            }
        }
        let mimic_of = |b: usize| mimics.iter().find(|m| m.joint == b);
        let (mut q_source, mut q_scale, mut q_offset) = (Vec::new(), Vec::new(), Vec::new());
        let (mut v_source, mut v_scale) = (Vec::new(), Vec::new());
        let mut v_body = Vec::with_capacity(nv);
        for b in 1..nb {
            let j = &self.joints[b];
            match mimic_of(b) {
                Some(m) => {
                    q_source.push(joint_q[m.primary]);
                    q_scale.push(m.multiplier);
                    q_offset.push(m.offset);
                    v_source.push(joint_v[m.primary]);
                    v_scale.push(m.multiplier);
                }
                None => {
                    for k in 0..j.nq() {
                        q_source.push(joint_q[b] + k);
                        q_scale.push(1.0);
                        q_offset.push(0.0);
                    }
                    for k in 0..j.nv() {
                        v_source.push(joint_v[b] + k);
                        v_scale.push(1.0);
                        v_body.push(b);
                    }
                }
            }
        }
        // the per-coordinate vectors of the independent coordinates: the joint's own, with each
        // mimic joint's folded into its primary's
        let pick_q = |x: &[f64]| -> Vec<f64> { independent.iter().flat_map(|&b| (0..self.joints[b].nq()).map(move |k| (b, k))).map(|(b, k)| x[self.joints[b].idx_q + k]).collect() };
        let pick_v = |x: &[f64]| -> Vec<f64> { independent.iter().flat_map(|&b| (0..self.joints[b].nv()).map(move |k| (b, k))).map(|(b, k)| x[self.joints[b].idx_v + k]).collect() };
        let mut lower = pick_q(&self.lower_position_limit);
        let mut upper = pick_q(&self.upper_position_limit);
        let mut velocity = pick_v(&self.velocity_limit);
        let effort = pick_v(&self.effort_limit);
        let mut damping = pick_v(&self.damping);
        let mut friction = pick_v(&self.friction);
        let mut armature = pick_v(&self.armature);
        let mut stiffness = pick_v(&self.stiffness);
        let mut spring_reference = pick_q(&self.spring_reference);
        let initial_configuration = pick_q(&self.initial_configuration);
        // the spring moments Σ m_t k_t (r_t − o_t) of each one-coordinate primary (its own: m = 1,
        // o = 0), for the reference of the folded spring: Σ m_t k_t (m_t q + o_t − r_t) =
        // k (q − r) with k = Σ m_t² k_t and r = Σ m_t k_t (r_t − o_t) / k
        let mut spring_moment = vec![0.0; nv];
        for &b in &independent {
            if self.joints[b].nq() == 1 && self.joints[b].nv() == 1 {
                spring_moment[joint_v[b]] = stiffness[joint_v[b]] * spring_reference[joint_q[b]];
            }
        }
        let mut warnings = Vec::new();
        for m in &mimics {
            let (jt, jp) = (&self.joints[m.joint], &self.joints[m.primary]);
            let (tq, tv) = (jt.idx_q, jt.idx_v);
            let (pq, pv) = (joint_q[m.primary], joint_v[m.primary]);
            let (mu, o) = (m.multiplier, m.offset);
            // position limits: lower ≤ mu q + o ≤ upper, as bounds on q
            if mu != 0.0 {
                let (a, b) = ((self.lower_position_limit[tq] - o) / mu, (self.upper_position_limit[tq] - o) / mu);
                let (lo, hi) = if mu > 0.0 { (a, b) } else { (b, a) };
                let (nlo, nhi) = (lower[pq].max(lo), upper[pq].min(hi));
                if nlo <= nhi {
                    (lower[pq], upper[pq]) = (nlo, nhi);
                } else {
                    let k = specs.iter().position(|s| s.joint == m.joint).expect("the mimic's spec");
                    warnings.push((k, format!(
                        "its position limits [{}, {}] allow no position of joint '{}' within [{}, {}] ({} = {mu} · {} + {o}): only the limits of '{}' are kept",
                        self.lower_position_limit[tq], self.upper_position_limit[tq], jp.name, lower[pq], upper[pq], jt.name, jp.name, jp.name
                    )));
                }
                velocity[pv] = velocity[pv].min(self.velocity_limit[tv] / mu.abs());
            }
            damping[pv] += mu * mu * self.damping[tv];
            friction[pv] += mu.abs() * self.friction[tv];
            armature[pv] += mu * mu * self.armature[tv];
            stiffness[pv] += mu * mu * self.stiffness[tv];
            spring_moment[pv] += mu * self.stiffness[tv] * (self.spring_reference[tq] - o);
        }
        for &b in &independent {
            let j = &self.joints[b];
            if j.nq() == 1 && j.nv() == 1 {
                let (iq, iv) = (joint_q[b], joint_v[b]);
                if stiffness[iv] > 0.0 {
                    spring_reference[iq] = spring_moment[iv] / stiffness[iv];
                }
            }
        }
        self.quaternions = self.quaternions.iter().map(|&(b, iw)| (b, joint_q[b] + (iw - self.joints[b].idx_q))).collect();
        self.lower_position_limit = lower;
        self.upper_position_limit = upper;
        self.velocity_limit = velocity;
        self.effort_limit = effort;
        self.damping = damping;
        self.friction = friction;
        self.armature = armature;
        self.stiffness = stiffness;
        self.spring_reference = spring_reference;
        self.initial_configuration = initial_configuration;
        self.nq = nq;
        self.nv = nv;
        let zero_armature = vec![0.0; self.nv_tree];
        self.coupling = Some(Box::new(Coupling { mimics, q_source, q_scale, q_offset, v_source, v_scale, joint_q, joint_v, v_body, zero_armature }));
        self.actuated = self.default_actuated();
        debug_assert!(self.parent_dof.iter().all(|&p| p == NO_PARENT || p < self.nv_tree));
        Ok(warnings)
    }
}
