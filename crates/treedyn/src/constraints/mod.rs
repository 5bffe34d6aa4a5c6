//! Rigid (bilateral) constraints: feet on the ground, welded frames, closed kinematic loops.
//!
//! A [`Constraint`] holds `rows()` scalar constraints on the motion of one frame (a point: 3 rows;
//! a weld: 6 rows) or of one frame relative to another (a loop: 3 rows). All rows are expressed
//! in the *world-aligned* frame at the constrained point (origin at the point, axes of the world,
//! Pinocchio's `LOCAL_WORLD_ALIGNED`):
//!
//! - **point** on frame f: the frame origin's velocity `ṗ = J v` (3 rows). Its acceleration rows
//!   are the classical acceleration `p̈ = J a + J̇ v` of the origin (with the `ω × ṗ` term).
//! - **weld** of frame f: `[ω; ṗ]` of the frame (6 rows, `[angular; linear]`). Its acceleration
//!   rows are the frame's spatial acceleration at its origin in world axes, `[ω̇; a₀ + ω̇ × p]`
//!   (`(ω̇, a₀)` the spatial acceleration at the world origin), the time derivative of the world
//!   twist moved to the frame origin: for a welded frame (`ω = 0`) the classical acceleration.
//! - **loop** of frame_b on frame_a: the velocity of frame_b's origin relative to the point of
//!   frame_a's body where it is held (frame_a's origin unless an anchor moves it), `ṗ_b − ṗ_a`
//!   (3 rows); acceleration rows `p̈_b − p̈_a`, both classical. One of the two frames may be on the
//!   fixed root.
//!
//! The constraint force λ (stacked in constraint order) is in the same world-aligned frame at the
//! point: the force (and for a weld the moment) that the environment applies on the robot at
//! the constrained frame's origin; for a loop the force on frame_b's body at frame_b's origin,
//! frame_a's body receiving `−λ` at its own point. The dynamics read `M a + c̃ = τ + Jᵀ λ`.
//!
//! **Baumgarte stabilisation.** With gains `kp`, `kd` (≥ 0) the acceleration rows are driven to
//! `J a + J̇ v = −kd · J v − kp · e` instead of 0, with the position error e in the same frame:
//! for a point `e = p − anchor` (the anchor a world point), for a loop `e = p_b − p_a`, for a weld
//! `e = R (−log6(c₁Mc₂))` (each half rotated into world axes by the frame's rotation R, with
//! `c₁Mc₂ = oMf⁻¹ · anchor` the anchor placement seen from the frame), as Pinocchio's
//! `BaumgarteCorrectorParameters`.
//!
//! Files: this one holds the constraint models, the workspace [`ConstraintData`] and what the
//! algorithms share (constraint kinematics, the Delassus matrix `G = J M⁻¹ Jᵀ` on the tree-sparse
//! factors of M, its solve); [`constrained_dynamics()`], [`impulse_dynamics()`] and
//! [`constrained_dynamics_derivatives()`] the three algorithms.

/// Runs `f(args)` compiled for AVX2 (its twin `f_avx2`, made by `avx2_twin!`) when the processor
/// has it (chosen at run time; without FMA, so that the results are the same on every
/// processor), else the portable build.
macro_rules! dispatch_avx2 {
    ($f:ident, $twin:ident ( $($a:expr),* )) => {{
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor has AVX2 (checked above).
                unsafe { $twin($($a),*) }
            } else {
                $f($($a),*)
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            $f($($a),*)
        }
    }};
}

/// Defines `$twin`, `$f` compiled for AVX2.
macro_rules! avx2_twin {
    ($twin:ident, $f:ident ( $($a:ident : $t:ty),* )) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        unsafe fn $twin($($a: $t),*) {
            $f($($a),*)
        }
    };
}

pub mod constrained_dynamics;
pub mod constrained_dynamics_derivatives;
pub mod impulse_dynamics;

pub use constrained_dynamics::constrained_dynamics;
pub use constrained_dynamics_derivatives::constrained_dynamics_derivatives;
pub use impulse_dynamics::impulse_dynamics;

use crate::algorithms::forward_dynamics::LtdlFactors;
use crate::error::{Error, Result};
use crate::model::data::Data;
use crate::model::Model;
use crate::spatial::{log6, Motion, Transform, Vec3};

/// What a [`Constraint`] holds fixed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintKind {
    /// The origin of one frame (3 rows).
    Point,
    /// The placement of one frame: its rotation and origin (6 rows, `[angular; linear]`).
    Weld,
    /// The origin of frame_b held at a point of frame_a's body (3 rows).
    Loop,
}

/// One rigid constraint of the robot (see the [module documentation](self) for the rows, the
/// frames and the sign of the force). Built for one [`Model`] by [`Constraint::point`],
/// [`Constraint::weld`] or `Constraint::r#loop`, with optional Baumgarte gains
/// ([`Constraint::with_baumgarte`]) and an anchor ([`Constraint::with_anchor`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Constraint {
    kind: ConstraintKind,
    /// The constrained frame (point, weld), frame_b (loop): the side that receives `+λ`.
    frame: usize,
    /// frame_a of a loop.
    other: Option<usize>,
    /// Point, weld: the world placement the frame is held to (None: no position error, kp must
    /// be 0); loop: the placement in frame_a of the point where frame_b's origin is held (the
    /// identity: frame_a's origin).
    anchor: Option<Transform>,
    kp: f64,
    kd: f64,
    /// `point on frame 'foot'`, for messages.
    label: String,
}

impl Constraint {
    /// A point constraint (3 rows) on the origin of frame `frame` (an index into `model.frames`).
    /// Errors on an index out of range and on a frame of the fixed root (which cannot move).
    pub fn point(model: &Model, frame: usize) -> Result<Constraint> {
        Self::single(model, frame, ConstraintKind::Point, "point")
    }

    /// A weld (6 rows, `[angular; linear]`) of frame `frame`: its rotation and origin. Errors as
    /// [`Constraint::point`].
    pub fn weld(model: &Model, frame: usize) -> Result<Constraint> {
        Self::single(model, frame, ConstraintKind::Weld, "weld")
    }

    /// A loop closure (3 rows): the origin of `frame_b` held at the origin of `frame_a` (or at the
    /// anchor point of frame_a's body, [`Constraint::with_anchor`]), for closed chains
    /// (four-bars, parallel mechanisms, two hands on one tool). λ is the force on frame_b's body.
    /// Errors on an index out of range and when both frames are on one body (the fixed root
    /// included); one of them may be on the fixed root.
    pub fn r#loop(model: &Model, frame_a: usize, frame_b: usize) -> Result<Constraint> {
        let (fa, fb) = (frame_of(model, "frame_a", frame_a)?, frame_of(model, "frame_b", frame_b)?);
        if fa.body == fb.body {
            return Err(Error::InvalidArgument {
                argument: "frame_b".into(),
                message: format!(
                    "frames '{}' and '{}' are both on body '{}': a loop between them has no effect; join frames of two different bodies",
                    fa.name, fb.name, model.body_names[fa.body]
                ),
            });
        }
        Ok(Constraint {
            kind: ConstraintKind::Loop,
            frame: frame_b,
            other: Some(frame_a),
            anchor: Some(Transform::IDENTITY),
            kp: 0.0,
            kd: 0.0,
            label: format!("loop of frame '{}' on frame '{}'", fb.name, fa.name),
        })
    }

    fn single(model: &Model, frame: usize, kind: ConstraintKind, what: &str) -> Result<Constraint> {
        let f = frame_of(model, "frame", frame)?;
        if f.body == 0 {
            return Err(Error::InvalidArgument {
                argument: "frame".into(),
                message: format!(
                    "frame '{}' is attached to the fixed root ('{}'): it cannot move, so a {what} constraint on it has no effect; constrain a frame of a moving body",
                    f.name, model.body_names[0]
                ),
            });
        }
        Ok(Constraint { kind, frame, other: None, anchor: None, kp: 0.0, kd: 0.0, label: format!("{what} on frame '{}'", f.name) })
    }

    /// The same constraint with Baumgarte gains: the acceleration rows become
    /// `J a + J̇ v = −kd · (J v) − kp · e` (e the position error of the module documentation).
    /// Both finite and ≥ 0; a point or weld with `kp > 0` needs an anchor.
    pub fn with_baumgarte(mut self, kp: f64, kd: f64) -> Result<Constraint> {
        for (name, x) in [("kp", kp), ("kd", kd)] {
            if !(x >= 0.0) || !x.is_finite() {
                return Err(Error::InvalidArgument { argument: name.into(), message: format!("must be finite and ≥ 0, got {x}") });
            }
        }
        self.kp = kp;
        self.kd = kd;
        Ok(self)
    }

    /// The same constraint with an anchor: for a point, the world point its origin is held at
    /// (the translation of `anchor`; the rotation is not used); for a weld, the world placement
    /// of the frame; for a loop, the placement in frame_a of the point of frame_a's body where
    /// frame_b's origin is held (its translation). Must be finite with an orthonormal rotation.
    pub fn with_anchor(mut self, anchor: Transform) -> Result<Constraint> {
        if !anchor.trans.is_finite() || !anchor.rot.is_finite() {
            return Err(Error::InvalidArgument { argument: "anchor".into(), message: "holds a non-finite value (NaN or inf)".into() });
        }
        let rrt = anchor.rot.mul_mat_tr(&anchor.rot);
        let mut off = 0.0f64;
        for i in 0..3 {
            for j in 0..3 {
                off = off.max((rrt.0[i][j] - if i == j { 1.0 } else { 0.0 }).abs());
            }
        }
        let det = anchor.rot.col(0).dot(&anchor.rot.col(1).cross(&anchor.rot.col(2)));
        if off > 1e-9 || det < 0.0 {
            return Err(Error::InvalidArgument { argument: "anchor".into(), message: format!("its rotation is not a rotation matrix (max |R Rᵀ − I| = {off:e}, det R = {det})") });
        }
        self.anchor = Some(anchor);
        Ok(self)
    }

    /// What the constraint holds.
    pub fn kind(&self) -> ConstraintKind {
        self.kind
    }
    /// Number of rows: 3 (point, loop) or 6 (weld).
    pub fn rows(&self) -> usize {
        if self.kind == ConstraintKind::Weld { 6 } else { 3 }
    }
    /// The constrained frame (point, weld) or frame_b (loop): the side that receives `+λ`.
    pub fn frame(&self) -> usize {
        self.frame
    }
    /// frame_a of a loop (None for a point or weld).
    pub fn frame_a(&self) -> Option<usize> {
        self.other
    }
    /// The anchor ([`Constraint::with_anchor`]); a loop's is the identity unless set.
    pub fn anchor(&self) -> Option<Transform> {
        self.anchor
    }
    /// The Baumgarte gains `(kp, kd)`.
    pub fn baumgarte(&self) -> (f64, f64) {
        (self.kp, self.kd)
    }
    /// A description for messages, e.g. `point on frame 'FL_FOOT'`.
    pub fn label(&self) -> &str {
        &self.label
    }
}

fn frame_of<'m>(model: &'m Model, argument: &str, frame: usize) -> Result<&'m crate::model::Frame> {
    model.frames.get(frame).ok_or_else(|| Error::InvalidArgument {
        argument: argument.into(),
        message: format!("frame index {frame} out of range (the model has {} frames)", model.frames.len()),
    })
}

/// The settings of the solve for λ.
///
/// With `mu = 0` the Delassus system `G λ = b` (`G = J M⁻¹ Jᵀ`) is solved by a Cholesky
/// factorisation, and a rank-deficient G (redundant constraints, such as the out-of-plane rows
/// of a planar four-bar) is an error. With `mu > 0` the proximal iterations
/// `(G + mu I) λ_{k+1} = b + mu λ_k` (from `λ_0 = 0`) run until the constraint residual
/// `‖G λ − b‖∞` (the acceleration error of the rows, J a + J̇ v minus the Baumgarte target) is at
/// most `tolerance · (1 + ‖b‖∞)`, at most `max_iter` times; for redundant but consistent
/// constraints they converge to the least-norm λ. Not converging is an error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProximalSettings {
    /// The proximal damping (≥ 0, finite; 0: a plain Cholesky solve).
    pub mu: f64,
    /// The most proximal iterations (≥ 1; only with `mu > 0`).
    pub max_iter: usize,
    /// The relative residual at which the iterations stop (> 0).
    pub tolerance: f64,
}

impl Default for ProximalSettings {
    /// `mu = 0` (a plain Cholesky solve), `max_iter = 100`, `tolerance = 1e-12`.
    fn default() -> Self {
        ProximalSettings { mu: 0.0, max_iter: 100, tolerance: 1e-12 }
    }
}

impl ProximalSettings {
    /// Checks the settings: mu finite and ≥ 0, max_iter ≥ 1, tolerance finite and > 0.
    pub fn check(&self) -> Result<()> {
        if !(self.mu >= 0.0) || !self.mu.is_finite() {
            return Err(Error::InvalidArgument { argument: "mu".into(), message: format!("must be finite and ≥ 0, got {}", self.mu) });
        }
        if self.max_iter == 0 {
            return Err(Error::InvalidArgument { argument: "max_iter".into(), message: "must be at least 1".into() });
        }
        if !(self.tolerance > 0.0) || !self.tolerance.is_finite() {
            return Err(Error::InvalidArgument { argument: "tolerance".into(), message: format!("must be finite and > 0, got {}", self.tolerance) });
        }
        Ok(())
    }
}

/// One side of a constraint: a point of a body (body 0: a fixed world point).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Side {
    /// The body.
    pub(crate) body: usize,
    /// The point's placement in the body frame (frame placement, anchor applied for a loop's
    /// frame_a side).
    pub(crate) local: Transform,
    /// +1 for the constrained frame (frame_b of a loop), −1 for frame_a of a loop.
    pub(crate) sign: f64,
}

/// The workspace and results of the constraint algorithms for one [`Model`] and one set of
/// [`Constraint`]s (m rows in all, `m = Σ rows()`), allocated once by [`ConstraintData::new`]:
/// no algorithm allocates afterwards. Results stay until the next call that writes them.
#[derive(Clone, Debug)]
pub struct ConstraintData {
    nv: usize,
    n_bodies: usize,
    n_frames: usize,
    constraints: Vec<Constraint>,
    /// First row of each constraint (len + 1 entries).
    pub(crate) row_start: Vec<usize>,
    /// The sides of each constraint: `sides[2c]` the constrained frame, `sides[2c + 1]` frame_a
    /// of a loop or the world anchor (body 0).
    pub(crate) sides: Vec<Side>,
    /// Coordinates of v that move each constraint (the union of its sides' supporting chains),
    /// descending, packed: constraint c's are `support[support_start[c]..support_start[c + 1]]`.
    pub(crate) support: Vec<usize>,
    pub(crate) support_start: Vec<usize>,
    /// Where constraint c's packed blocks start (`pack[c]`, len + 1 entries): a block holds, for
    /// each coordinate of its support (in support order, position p), the constraint's rows
    /// (entry `p · rows + r`). J and Y are held so, without the zeros off the support.
    pub(crate) pack: Vec<usize>,
    /// (coordinate, position in the support) of each side's chain in `for_chain` order, packed:
    /// side n's are `side_cols[side_cols_start[n]..side_cols_start[n + 1]]`.
    pub(crate) side_cols: Vec<(usize, usize)>,
    pub(crate) side_cols_start: Vec<usize>,
    /// For each support entry (flattened as `support`), where its ancestors' positions in the
    /// support start in `anc_pos` (nearest first, the order of the LTDL factors' rows; len + 1).
    pub(crate) anc_start: Vec<usize>,
    pub(crate) anc_pos: Vec<usize>,
    /// For each pair of constraints c₂ < c₁, the positions (p₁, p₂) of the coordinates both
    /// supports share: `pairs[pair_start[c₁ · n + c₂]..pair_start[c₁ · n + c₂ + 1]]`.
    pub(crate) pairs: Vec<(usize, usize)>,
    pub(crate) pair_start: Vec<usize>,
    /// J and `Y = L⁻ᵀ Jᵀ` in the packed blocks, and `D⁻¹ Y`.
    pub(crate) jpack: Vec<f64>,
    pub(crate) ypack: Vec<f64>,
    pub(crate) ydpack: Vec<f64>,
    /// Bodies supporting any constraint, ascending.
    pub(crate) bodies: Vec<usize>,
    /// World placement of each constrained point (2 per constraint).
    pub(crate) points: Vec<Transform>,
    /// Spatial velocities of the bodies in the world frame (at the world origin), per body.
    pub(crate) v0: Vec<Motion>,
    /// Spatial accelerations of the bodies in the world frame, gravity not included: at a = 0
    /// (the bias) after the dynamics, at the solution in the derivatives.
    pub(crate) a0: Vec<Motion>,
    /// The constraint Jacobian J (m × nv, row-major).
    pub(crate) jac: Vec<f64>,
    /// `J̇ v` (m): the constraint accelerations at a = 0.
    pub(crate) gamma: Vec<f64>,
    /// The constraint velocities `J v` (m).
    pub(crate) vel: Vec<f64>,
    /// The position errors e (m; zero where kp = 0).
    pub(crate) err: Vec<f64>,
    /// The Baumgarte targets `−kd J v − kp e` (m).
    pub(crate) target: Vec<f64>,
    /// The Delassus matrix `G = J M⁻¹ Jᵀ` (m × m).
    pub(crate) g: Vec<f64>,
    /// The Cholesky factor of `G + mu I` (m × m, lower triangle).
    pub(crate) chol: Vec<f64>,
    /// Scratch (m) ×3, (nv).
    pub(crate) rhs: Vec<f64>,
    pub(crate) tmp_m: Vec<f64>,
    pub(crate) tmp_nv: Vec<f64>,
    /// Results: q̈ (nv), λ (m), v⁺ (nv), the impulse P (m).
    pub(crate) ddq: Vec<f64>,
    pub(crate) lambda: Vec<f64>,
    pub(crate) v_plus: Vec<f64>,
    pub(crate) impulse: Vec<f64>,
    pub(crate) iterations: usize,
    pub(crate) residual: f64,
    /// Derivatives' workspace and results.
    pub(crate) deriv: crate::constraints::constrained_dynamics_derivatives::DerivativeWork,
}

impl ConstraintData {
    /// The workspace for `constraints` on `model` (each made for this model). Errors on a model
    /// with mimic joints (not supported yet), on a
    /// constraint whose frames are out of range for the model, and on a point or weld with
    /// `kp > 0` but no anchor (naming the constraint by its position in the list).
    pub fn new(model: &Model, constraints: &[Constraint]) -> Result<ConstraintData> {
        if model.coupling.is_some() {
            // the solve runs on the tree's sparse factors, which a mimic coupling does not have
            return Err(Error::InvalidArgument {
                argument: "model".into(),
                message: format!(
                    "'{}' has mimic joints: constrained and impulse dynamics do not take coupled models yet (load it with mimic=False, or hold the coupled joints with the constraints)",
                    model.name
                ),
            });
        }
        let (nv, nb) = (model.nv, model.n_bodies());
        let mut row_start = vec![0];
        let mut sides = Vec::with_capacity(2 * constraints.len());
        let mut support = Vec::new();
        let mut support_start = vec![0];
        let mut on_chain = vec![false; nb];
        for (c, k) in constraints.iter().enumerate() {
            let bad = |message: String| Error::InvalidArgument { argument: format!("constraints[{c}]"), message };
            let f = model.frames.get(k.frame).ok_or_else(|| bad(format!("{}: frame index {} out of range for this model ({} frames): was it made for another model?", k.label, k.frame, model.frames.len())))?;
            if k.kp > 0.0 && k.anchor.is_none() {
                return Err(bad(format!("{}: kp = {} needs an anchor (where the frame is held); give one, or kp = 0", k.label, k.kp)));
            }
            sides.push(Side { body: f.body, local: f.placement, sign: 1.0 });
            let second = match k.other {
                Some(fa) => {
                    let a = model.frames.get(fa).ok_or_else(|| bad(format!("{}: frame index {fa} out of range for this model ({} frames)", k.label, model.frames.len())))?;
                    Side { body: a.body, local: a.placement.compose(&k.anchor.unwrap_or(Transform::IDENTITY)), sign: -1.0 }
                }
                None => Side { body: 0, local: k.anchor.unwrap_or(Transform::IDENTITY), sign: -1.0 },
            };
            sides.push(second);
            if f.body >= nb || second.body >= nb {
                return Err(bad(format!("{}: body index out of range for this model: was it made for another model?", k.label)));
            }
            // the union of the two chains, descending
            let mut mark = vec![false; nv];
            for s in [f.body, second.body] {
                let mut b = s;
                while b > 0 {
                    on_chain[b] = true;
                    let j = &model.joints[b];
                    for x in j.idx_v..j.idx_v + j.nv() {
                        mark[x] = true;
                    }
                    b = model.parent[b];
                }
            }
            support.extend((0..nv).rev().filter(|&x| mark[x]));
            support_start.push(support.len());
            row_start.push(row_start[c] + k.rows());
        }
        let m = *row_start.last().unwrap_or(&0);
        let bodies = (1..nb).filter(|&b| on_chain[b]).collect();
        let nc = constraints.len();
        // the packed blocks, the sides' columns, the ancestors' positions, the shared coordinates
        let mut pack = vec![0];
        let mut side_cols = Vec::new();
        let mut side_cols_start = vec![0];
        let mut anc_start = vec![0];
        let mut anc_pos = Vec::new();
        let mut pos = vec![usize::MAX; nv];
        for c in 0..nc {
            let sup = &support[support_start[c]..support_start[c + 1]];
            pack.push(pack[c] + sup.len() * constraints[c].rows());
            pos.fill(usize::MAX);
            for (p, &k) in sup.iter().enumerate() {
                pos[k] = p;
            }
            for n in [2 * c, 2 * c + 1] {
                let mut b = sides[n].body;
                while b > 0 {
                    let j = &model.joints[b];
                    side_cols.extend((j.idx_v..j.idx_v + j.nv()).map(|k| (k, pos[k])));
                    b = model.parent[b];
                }
                side_cols_start.push(side_cols.len());
            }
            for &k in sup {
                let mut a = model.parent_dof[k];
                while a != crate::model::NO_PARENT {
                    anc_pos.push(pos[a]);
                    a = model.parent_dof[a];
                }
                anc_start.push(anc_pos.len());
            }
        }
        let mut pairs = Vec::new();
        let mut pair_start = vec![0; nc * nc + 1];
        for c1 in 0..nc {
            for c2 in 0..nc {
                if c2 < c1 {
                    let (s1, s2) = (&support[support_start[c1]..support_start[c1 + 1]], &support[support_start[c2]..support_start[c2 + 1]]);
                    for (p1, k) in s1.iter().enumerate() {
                        if let Some(p2) = s2.iter().position(|x| x == k) {
                            pairs.push((p1, p2));
                        }
                    }
                }
                pair_start[c1 * nc + c2 + 1] = pairs.len();
            }
        }
        let np = *pack.last().unwrap_or(&0);
        Ok(ConstraintData {
            nv,
            n_bodies: nb,
            n_frames: model.frames.len(),
            constraints: constraints.to_vec(),
            row_start,
            sides,
            support,
            support_start,
            pack,
            side_cols,
            side_cols_start,
            anc_start,
            anc_pos,
            pairs,
            pair_start,
            jpack: vec![0.0; np],
            ypack: vec![0.0; np],
            ydpack: vec![0.0; np],
            bodies,
            points: vec![Transform::IDENTITY; 2 * nc],
            v0: vec![Motion::ZERO; nb],
            a0: vec![Motion::ZERO; nb],
            jac: vec![0.0; m * nv],
            gamma: vec![0.0; m],
            vel: vec![0.0; m],
            err: vec![0.0; m],
            target: vec![0.0; m],
            g: vec![0.0; m * m],
            chol: vec![0.0; m * m],
            rhs: vec![0.0; m],
            tmp_m: vec![0.0; m],
            tmp_nv: vec![0.0; nv],
            ddq: vec![0.0; nv],
            lambda: vec![0.0; m],
            v_plus: vec![0.0; nv],
            impulse: vec![0.0; m],
            iterations: 0,
            residual: 0.0,
            deriv: crate::constraints::constrained_dynamics_derivatives::DerivativeWork::new(model, m),
        })
    }

    /// The constraints, in the order of the rows.
    pub fn constraints(&self) -> &[Constraint] {
        &self.constraints
    }
    /// Total number of rows m.
    pub fn rows(&self) -> usize {
        *self.row_start.last().unwrap_or(&0)
    }
    /// The first row of each constraint (one entry per constraint, then m).
    pub fn row_offsets(&self) -> &[usize] {
        &self.row_start
    }
    /// The constraint Jacobian J (m × nv, row-major) of the last call.
    pub fn jacobian(&self) -> &[f64] {
        &self.jac
    }
    /// `J̇ v` (m) of the last call of [`constrained_dynamics()`]: the constraint accelerations at
    /// a = 0.
    pub fn drift(&self) -> &[f64] {
        &self.gamma
    }
    /// The Delassus matrix `G = J M⁻¹ Jᵀ` (m × m, row-major) of the last call.
    pub fn delassus(&self) -> &[f64] {
        &self.g
    }
    /// q̈ (nv) of the last [`constrained_dynamics()`].
    pub fn ddq(&self) -> &[f64] {
        &self.ddq
    }
    /// λ (m) of the last [`constrained_dynamics()`].
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }
    /// v⁺ (nv) of the last [`impulse_dynamics()`].
    pub fn v_plus(&self) -> &[f64] {
        &self.v_plus
    }
    /// The impulse P (m) of the last [`impulse_dynamics()`].
    pub fn impulse(&self) -> &[f64] {
        &self.impulse
    }
    /// Proximal iterations of the last solve for λ (1 for a plain Cholesky solve with mu = 0).
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// The constraint residual `‖G λ − b‖∞` of the last solve for λ (acceleration units for the
    /// dynamics, velocity units for impulses).
    pub fn residual(&self) -> f64 {
        self.residual
    }

    /// Checks that this workspace was made for a model of `model`'s sizes.
    pub(crate) fn check_model(&self, model: &Model) -> Result<()> {
        if self.nv != model.nv || self.n_bodies != model.n_bodies() || self.n_frames != model.frames.len() {
            return Err(Error::InvalidArgument {
                argument: "constraint data".into(),
                message: format!(
                    "made for a model with nv = {}, {} bodies and {} frames, used with one with nv = {}, {} bodies and {} frames",
                    self.nv, self.n_bodies, self.n_frames, model.nv, model.n_bodies(), model.frames.len()
                ),
            });
        }
        Ok(())
    }
}

/// The constraint Jacobian J (m × nv, row-major: the rows of [`constrained_dynamics()`],
/// world-aligned at each constrained point) of the constraints of `cd` at q (nq), into
/// `cd.jacobian()`; also leaves the placements of the bodies that support the constraints in
/// `data.o_m` and the joint placements in `data.x_up`.
pub fn constraint_jacobian<'c>(model: &Model, data: &mut Data, cd: &'c mut ConstraintData, q: &[f64]) -> Result<&'c [f64]> {
    cd.check_model(model)?;
    model.check_q(q)?;
    crate::algorithms::kinematics::joint_placements(model, data, q);
    constraint_kinematics(model, data, cd, None, None);
    constraint_rows(data, cd, false);
    crate::error::finite_result("J", &cd.jac)?;
    Ok(&cd.jac)
}

/// The classical acceleration's and velocity's linear part at world point p of a spatial motion
/// given at the world origin: `x.v + x.w × p`.
#[inline(always)]
pub(crate) fn at(x: &Motion, p: &Vec3) -> Vec3 {
    x.v + x.w.cross(p)
}

/// The world kinematics of the bodies supporting the constraints, from the joint placements in
/// `data.x_up`: their placements into `data.o_m`, the world axes of their coordinates into
/// `data.s_world`, the world placements of the constrained points into `cd.points`, and with
/// `Some(v)` their spatial velocities (world frame, at the world origin) into `cd.v0` and
/// accelerations (gravity not included) into `cd.a0`, at the joint accelerations `a` (None: zero,
/// the bias accelerations).
pub(crate) fn constraint_kinematics(model: &Model, data: &mut Data, cd: &mut ConstraintData, v: Option<&[f64]>, a: Option<&[f64]>) {
    for &i in &cd.bodies {
        let p = model.parent[i];
        let j = &model.joints[i];
        let om = if p == 0 { data.x_up[i] } else { data.o_m[p].compose(&data.x_up[i]) };
        data.o_m[i] = om;
        for k in j.idx_v..j.idx_v + j.nv() {
            data.s_world[k] = j.model.s_column_in(k - j.idx_v, &om);
        }
        let Some(v) = v else { continue };
        // v_i = v_λ + Σ S_k v_k, a_i = a_λ + Σ S_k a_k + v_λ × (Σ S_k v_k): S constant in the child
        // frame, so d/dt(S_k) = v_i × S_k, and v_i × v_J = v_λ × v_J
        let mut vj = Motion::ZERO;
        let mut aj = Motion::ZERO;
        for k in j.idx_v..j.idx_v + j.nv() {
            let s = data.s_world[k];
            vj += s * v[k];
            if let Some(a) = a {
                aj += s * a[k];
            }
        }
        let (vp, ap) = (cd.v0[p], cd.a0[p]);
        cd.v0[i] = vp + vj;
        cd.a0[i] = ap + aj + vp.cross(&vj);
    }
    for (n, s) in cd.sides.iter().enumerate() {
        cd.points[n] = if s.body == 0 { s.local } else { data.o_m[s.body].compose(&s.local) };
    }
}

/// The constraint rows at the kinematics of [`constraint_kinematics`] (at a = 0): J into
/// `cd.jpack` and `cd.jac` (its entries off the supports stay zero), and when `full` (the
/// kinematics with velocities) `J̇ v` into `cd.gamma`, `J v` into `cd.vel`, the position errors
/// into `cd.err` and the Baumgarte targets into `cd.target`.
pub(crate) fn constraint_rows(data: &Data, cd: &mut ConstraintData, full: bool) {
    for c in 0..cd.constraints.len() {
        let r0 = cd.row_start[c];
        let k = &cd.constraints[c];
        let (kp, kd) = (k.kp, k.kd);
        let (p0, p1) = (cd.pack[c], cd.pack[c + 1]);
        match k.kind {
            ConstraintKind::Weld => {
                let s = cd.sides[2 * c];
                let om = cd.points[2 * c];
                let p = om.trans;
                let (vb, ab) = (cd.v0[s.body], cd.a0[s.body]);
                let jp = &mut cd.jpack[p0..p1];
                for &(x, q) in &cd.side_cols[cd.side_cols_start[2 * c]..cd.side_cols_start[2 * c + 1]] {
                    let sx = data.s_world[x];
                    let lin = at(&sx, &p);
                    jp[q * 6..q * 6 + 3].copy_from_slice(&sx.w.0);
                    jp[q * 6 + 3..q * 6 + 6].copy_from_slice(&lin.0);
                }
                if !full {
                    dense_rows(cd, c);
                    continue;
                }
                let (g_lin, v_lin) = (at(&ab, &p), at(&vb, &p));
                let e = if kp != 0.0 {
                    // e = R (−log6(c₁Mc₂)), each half in world axes
                    let anchor = k.anchor.unwrap_or(Transform::IDENTITY);
                    let el = -log6(&om.inv_compose(&anchor));
                    Motion { w: om.rot.mul_vec(&el.w), v: om.rot.mul_vec(&el.v) }
                } else {
                    Motion::ZERO
                };
                for i in 0..3 {
                    cd.gamma[r0 + i] = ab.w[i];
                    cd.gamma[r0 + 3 + i] = g_lin[i];
                    cd.vel[r0 + i] = vb.w[i];
                    cd.vel[r0 + 3 + i] = v_lin[i];
                    cd.err[r0 + i] = e.w[i];
                    cd.err[r0 + 3 + i] = e.v[i];
                }
            }
            ConstraintKind::Point | ConstraintKind::Loop => {
                let (mut g, mut vel) = (Vec3::ZERO, Vec3::ZERO);
                let jp = &mut cd.jpack[p0..p1];
                jp.fill(0.0); // a loop's shared coordinates take both sides
                for n in [2 * c, 2 * c + 1] {
                    let s = cd.sides[n];
                    if s.body == 0 {
                        continue;
                    }
                    let p = cd.points[n].trans;
                    let (vb, ab) = (cd.v0[s.body], cd.a0[s.body]);
                    for &(x, q) in &cd.side_cols[cd.side_cols_start[n]..cd.side_cols_start[n + 1]] {
                        let lin = at(&data.s_world[x], &p) * s.sign;
                        for i in 0..3 {
                            jp[q * 3 + i] += lin[i];
                        }
                    }
                    if !full {
                        continue;
                    }
                    // classical acceleration of the point: a(p) + ω × ṗ
                    let pd = at(&vb, &p);
                    g += (at(&ab, &p) + vb.w.cross(&pd)) * s.sign;
                    vel += pd * s.sign;
                }
                if !full {
                    dense_rows(cd, c);
                    continue;
                }
                let e = if kp != 0.0 { cd.points[2 * c].trans - cd.points[2 * c + 1].trans } else { Vec3::ZERO };
                for i in 0..3 {
                    cd.gamma[r0 + i] = g[i];
                    cd.vel[r0 + i] = vel[i];
                    cd.err[r0 + i] = e[i];
                }
            }
        }
        let rc = k.rows();
        dense_rows(cd, c);
        for r in r0..r0 + rc {
            cd.target[r] = -kd * cd.vel[r] - kp * cd.err[r];
        }
    }
}

/// The dense rows of J of constraint c (m × nv, `cd.jac`), from its packed block, on its support.
fn dense_rows(cd: &mut ConstraintData, c: usize) {
    let (nv, r0, rc) = (cd.nv, cd.row_start[c], cd.constraints[c].rows());
    let jp = &cd.jpack[cd.pack[c]..cd.pack[c + 1]];
    for (q, &x) in cd.support[cd.support_start[c]..cd.support_start[c + 1]].iter().enumerate() {
        for r in 0..rc {
            cd.jac[(r0 + r) * nv + x] = jp[q * rc + r];
        }
    }
}

/// The Delassus matrix `G = J M⁻¹ Jᵀ = Yᵀ D⁻¹ Y` with `Y = L⁻ᵀ Jᵀ` into `cd.g` (m × m), with the
/// factors of M in `f`: per constraint, the sparse solve `Lᵀ Y = Jᵀ` from the leaves on its
/// support (closed under ancestors: row k of L is k's ancestors), all its rows at once, then the
/// blocks `G_c₁c₂ = Σ Y_c₁ᵀ D⁻¹ Y_c₂` over the coordinates the two supports share.
pub(crate) fn delassus(f: &LtdlFactors, cd: &mut ConstraintData) {
    dispatch_avx2!(delassus_body, delassus_avx2(f, cd))
}
avx2_twin!(delassus_avx2, delassus_body(f: &LtdlFactors, cd: &mut ConstraintData));

#[inline(always)]
fn delassus_body(f: &LtdlFactors, cd: &mut ConstraintData) {
    let nc = cd.constraints.len();
    for c in 0..nc {
        match cd.constraints[c].rows() {
            6 => solve_y::<6>(f, cd, c),
            _ => solve_y::<3>(f, cd, c),
        }
    }
    for c1 in 0..nc {
        for c2 in 0..=c1 {
            match (cd.constraints[c1].rows(), cd.constraints[c2].rows()) {
                (3, 3) => g_block::<3, 3>(cd, c1, c2),
                (3, _) => g_block::<3, 6>(cd, c1, c2),
                (_, 3) => g_block::<6, 3>(cd, c1, c2),
                _ => g_block::<6, 6>(cd, c1, c2),
            }
        }
    }
}

/// `Lᵀ Y = Jᵀ` for constraint c (R rows) in its packed block, and `D⁻¹ Y`.
#[inline(always)]
fn solve_y<const R: usize>(f: &LtdlFactors, cd: &mut ConstraintData, c: usize) {
    let (p0, p1) = (cd.pack[c], cd.pack[c + 1]);
    let s0 = cd.support_start[c];
    let sup = &cd.support[s0..cd.support_start[c + 1]];
    let y = &mut cd.ypack[p0..p1];
    y.copy_from_slice(&cd.jpack[p0..p1]);
    for (i, &k) in sup.iter().enumerate() {
        let yk: [f64; R] = y[i * R..i * R + R].try_into().expect("R rows");
        let anc = &cd.anc_pos[cd.anc_start[s0 + i]..cd.anc_start[s0 + i + 1]];
        for (&p, &l) in anc.iter().zip(&f.l[f.row(k)]) {
            let yp = &mut y[p * R..p * R + R];
            for r in 0..R {
                yp[r] -= l * yk[r];
            }
        }
    }
    let yd = &mut cd.ydpack[p0..p1];
    for (i, &k) in sup.iter().enumerate() {
        let dinv = 1.0 / f.d[k];
        for r in 0..R {
            yd[i * R + r] = y[i * R + r] * dinv;
        }
    }
}

/// The block `G_c₁c₂` (R1 × R2) and its mirror, over the coordinates shared by the supports.
#[inline(always)]
fn g_block<const R1: usize, const R2: usize>(cd: &mut ConstraintData, c1: usize, c2: usize) {
    let m = cd.rows();
    let mut acc = [[0.0f64; R2]; R1];
    let (yd1, y2) = (&cd.ydpack[cd.pack[c1]..cd.pack[c1 + 1]], &cd.ypack[cd.pack[c2]..cd.pack[c2 + 1]]);
    if c1 == c2 {
        for (a, b) in yd1.chunks_exact(R1).zip(y2.chunks_exact(R2)) {
            for r in 0..R1 {
                for s in 0..R2 {
                    acc[r][s] += a[r] * b[s];
                }
            }
        }
    } else {
        let nc = cd.constraints.len();
        for &(p1, p2) in &cd.pairs[cd.pair_start[c1 * nc + c2]..cd.pair_start[c1 * nc + c2 + 1]] {
            let (a, b) = (&yd1[p1 * R1..p1 * R1 + R1], &y2[p2 * R2..p2 * R2 + R2]);
            for r in 0..R1 {
                for s in 0..R2 {
                    acc[r][s] += a[r] * b[s];
                }
            }
        }
    }
    let (r1, r2) = (cd.row_start[c1], cd.row_start[c2]);
    for r in 0..R1 {
        for s in 0..R2 {
            cd.g[(r1 + r) * m + r2 + s] = acc[r][s];
            cd.g[(r2 + s) * m + r1 + r] = acc[r][s];
        }
    }
}

/// Factorises `G + mu I = C Cᵀ` (C lower triangular) into `cd.chol`, with `1 / C_ii` in place of
/// the diagonal. With mu = 0 a pivot at or
/// below `1e-11 · max G_ii` is an error naming the constraint of that row and pointing to mu > 0.
pub(crate) fn factor_delassus(cd: &mut ConstraintData, mu: f64) -> Result<()> {
    let m = cd.rows();
    let scale = (0..m).map(|r| cd.g[r * m + r]).fold(0.0, f64::max);
    let floor = if mu > 0.0 { f64::MIN_POSITIVE } else { (1e-11 * scale).max(f64::MIN_POSITIVE) };
    let c = &mut cd.chol;
    for i in 0..m {
        let (done, rest) = c.split_at_mut(i * m);
        let ci = &mut rest[..m];
        for j in 0..=i {
            let mut s = cd.g[i * m + j];
            if j < i {
                let cj = &done[j * m..j * m + j];
                for (a, b) in ci[..j].iter().zip(cj) {
                    s -= a * b;
                }
                ci[j] = s * done[j * m + j];
            } else {
                s += mu;
                for a in &ci[..i] {
                    s -= a * a;
                }
                if !(s > floor) || !s.is_finite() {
                    return Err(rank_deficient(cd, i, s, scale, mu));
                }
                ci[i] = 1.0 / s.sqrt();
            }
        }
    }
    Ok(())
}

#[cold]
fn rank_deficient(cd: &ConstraintData, row: usize, pivot: f64, scale: f64, mu: f64) -> Error {
    let c = cd.row_start.partition_point(|&s| s <= row) - 1;
    let k = &cd.constraints[c];
    let what = if mu > 0.0 {
        format!("the damped Delassus matrix G + mu I is not positive definite at row {row} (pivot {pivot:e}): an input is too large for double precision")
    } else {
        format!(
            "the constraints are redundant or conflicting: the Delassus matrix G = J M⁻¹ Jᵀ is rank deficient at row {row} (row {} of constraints[{c}], {}; pivot {pivot:e}, largest diagonal entry {scale:e}). \
             Pass mu > 0 (e.g. 1e-8) for the proximal solve, which handles redundant constraints",
            row - cd.row_start[c],
            k.label
        )
    };
    Error::InvalidArgument { argument: "constraints".into(), message: what }
}

/// Solves `C Cᵀ x = b` in place with the factor of [`factor_delassus`] in `chol` (m × m).
pub(crate) fn chol_solve(chol: &[f64], m: usize, x: &mut [f64]) {
    for i in 0..m {
        let mut s = x[i];
        for (c, xk) in chol[i * m..i * m + i].iter().zip(&x[..i]) {
            s -= c * xk;
        }
        x[i] = s * chol[i * m + i];
    }
    for i in (0..m).rev() {
        let xi = x[i] * chol[i * m + i];
        x[i] = xi;
        // (column i of C, below the diagonal, against the entries solved already)
        for k in 0..i {
            x[k] -= chol[i * m + k] * xi;
        }
    }
}

/// `‖G x − b‖∞`.
pub(crate) fn delassus_residual(g: &[f64], m: usize, x: &[f64], b: &[f64]) -> f64 {
    let mut r = 0.0f64;
    for i in 0..m {
        let mut s = -b[i];
        for j in 0..m {
            s += g[i * m + j] * x[j];
        }
        r = r.max(s.abs());
    }
    r
}

/// Solves `G x = b` (b in `cd.rhs`) into `out` with the factor of [`factor_delassus`]: directly
/// with mu = 0, by the proximal iterations with mu > 0 (see [`ProximalSettings`]); records the
/// iterations and the residual in `cd`. Not converging is an error.
pub(crate) fn solve_delassus(cd: &mut ConstraintData, settings: &ProximalSettings, out_is_impulse: bool) -> Result<()> {
    let m = cd.rows();
    let out = if out_is_impulse { &mut cd.impulse } else { &mut cd.lambda };
    let bnorm = cd.rhs.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if settings.mu == 0.0 {
        out.copy_from_slice(&cd.rhs);
        chol_solve(&cd.chol, m, out);
        cd.iterations = 1;
        cd.residual = delassus_residual(&cd.g, m, out, &cd.rhs);
        return Ok(());
    }
    let mu = settings.mu;
    out.fill(0.0);
    let bound = settings.tolerance * (1.0 + bnorm);
    for it in 1..=settings.max_iter {
        // (G + mu I) λ_{k+1} = b + mu λ_k
        for i in 0..m {
            cd.tmp_m[i] = cd.rhs[i] + mu * out[i];
        }
        chol_solve(&cd.chol, m, &mut cd.tmp_m);
        out.copy_from_slice(&cd.tmp_m);
        let r = delassus_residual(&cd.g, m, out, &cd.rhs);
        cd.iterations = it;
        cd.residual = r;
        if r <= bound {
            return Ok(());
        }
        if !r.is_finite() {
            break;
        }
    }
    Err(Error::InvalidArgument {
        argument: "constraints".into(),
        message: format!(
            "the proximal iterations (mu = {mu:e}) did not converge in {} iterations: the constraint residual is {:e} (tolerance {:e}); \
             the constraints may be conflicting (no motion satisfies them all), or raise max_iter",
            settings.max_iter, cd.residual, bound
        ),
    })
}

/// `cd.tmp_nv = Jᵀ x` (x of m entries), on the supports.
pub(crate) fn jt_times(cd: &mut ConstraintData, x: &[f64]) {
    cd.tmp_nv.fill(0.0);
    for c in 0..cd.constraints.len() {
        let (r0, rc) = (cd.row_start[c], cd.constraints[c].rows());
        let jp = &cd.jpack[cd.pack[c]..cd.pack[c + 1]];
        for (q, &k) in cd.support[cd.support_start[c]..cd.support_start[c + 1]].iter().enumerate() {
            let mut s = 0.0;
            for r in 0..rc {
                s += jp[q * rc + r] * x[r0 + r];
            }
            cd.tmp_nv[k] += s;
        }
    }
}

/// `out = J x` (x of nv entries), on the supports.
pub(crate) fn j_times(cd: &ConstraintData, x: &[f64], out: &mut [f64]) {
    for c in 0..cd.constraints.len() {
        let (r0, rc) = (cd.row_start[c], cd.constraints[c].rows());
        let jp = &cd.jpack[cd.pack[c]..cd.pack[c + 1]];
        out[r0..r0 + rc].fill(0.0);
        for (q, &k) in cd.support[cd.support_start[c]..cd.support_start[c + 1]].iter().enumerate() {
            for r in 0..rc {
                out[r0 + r] += jp[q * rc + r] * x[k];
            }
        }
    }
}
