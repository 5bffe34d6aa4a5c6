//! Ground contact with Coulomb friction and joint position limits in the simulator: a
//! time-stepping (velocity-level) scheme with a cone-complementarity solve per step.
//!
//! Each step of length h from (q, v), with q̈_free = ABA(q, v, τ) the smooth acceleration (the
//! controller, joint dynamics and external wrenches included, exactly as the semi-implicit Euler
//! step of [`crate::simulate`] computes it):
//! 1. `v_f = v + h q̈_free` (the free velocity);
//! 2. the active rows: each contact candidate ([`crate::model::collision`]) whose lowest point is
//!    at height φ above the ground with `φ + h·v_n < ACTIVE_GAP` (3 rows, world-aligned:
//!    normal z, tangents x and y, `J` the velocity of the body's material point there), and each
//!    one-coordinate joint with a finite limit whose distance φ to it has `φ + h·q̇ < ACTIVE_GAP`
//!    (1 row, ±e_k);
//! 3. the impulses p (≥ 0 along the normals and limits, the tangential ones in the cone
//!    ‖p_t‖ ≤ μ p_n) solving the cone complementarity problem on the Delassus matrix
//!    `G = J M⁻¹ Jᵀ`: with `w = G p + b`, `b = J v_f + s`, `0 ≤ p_n ⟂ w_n ≥ 0`, the tangential
//!    velocity zero where the contact sticks and opposed to the impulse where it slides. The
//!    target s keeps the gap: `s = φ / h` for φ ≥ 0 (the point may approach the ground by φ in
//!    this step but not pass it: speculative contact, no penetration from a fall) and
//!    `s = max(β φ / h, −MAX_CORRECTION_SPEED)` for φ < 0 (Baumgarte-like correction of a
//!    penetration, β = [`BAUMGARTE`], at most [`MAX_CORRECTION_SPEED`]);
//!    restitution r asks `v_n⁺ ≥ −r v_n⁻` of a point that hits the ground within the step;
//! 4. `v⁺ = v_f + M⁻¹ Jᵀ p`, `q⁺ = q ⊕ h v⁺` (the semi-implicit Euler update).
//!
//! A step without an active row is the semi-implicit Euler step bit for bit.
//!
//! **The solver** is projected Gauss–Seidel over the contacts' 3×3 blocks (and the limits' 1×1),
//! warm-started with the previous step's impulses: per contact, the normal impulse from its row
//! (`p_n ← max(0, p_n − w_n / G_nn)`), then the tangential pair from its 2×2 block, projected on
//! the disk of radius μ p_n, with an **active-set polish** after [`POLISH_FIRST`] sweeps and
//! then each time the sweeps done have quadrupled. The polish reads the active set off the
//! iterate (a row carrying an impulse or approaching; a contact sticks when its projection's
//! argument `ρ⁻¹ p_t − w_t` is inside the disk, else slides along that argument's direction d),
//! imposes those rows with equality (sticking: w = 0 on all three rows; sliding: w_n = 0 with
//! `p_t = μ p_n d`; a limit: w = 0) and moves p by the least-norm change that satisfies them
//! (`δ = Aᵀ y`, `A Aᵀ y = −e`, by a Cholesky of `A Aᵀ` that skips the zero pivots of a redundant
//! set, which the consistent equations allow); three passes, each re-reading the set, then p is
//! projected back on the cone; if that misses the tolerance, each contact in turn is made to
//! slide (a contact on the rim with almost no slip, where all-sticking is inconsistent). The
//! polished p is kept only if its residual is lower. Why: G is small, dense and only positive
//! semi-definite (four corners of a resting box give 12 rows of rank 6), which Gauss–Seidel
//! handles without regularisation and the least-norm step handles without pivoting choices;
//! Gauss–Seidel finds the active set in a few sweeps but then converges linearly, slowly where
//! sliding friction couples the rows, which the polish finishes in one solve. Measured
//! (`cargo run --release -p treedyn --example contact_stats -- ant.xml`, gymnasium's ant dropped
//! with its limits for 2000 steps of 1 ms, friction 1): plain Gauss–Seidel to 1e-11 m/s missed
//! the tolerance in 431 steps (mean 1110 sweeps); to this tolerance (1e-10) it reaches it in
//! every step with mean 35.1, p99 183, max 1622 sweeps; with the polish mean 5.7, p99 11, max 45
//! sweeps (steps whose warm start already meets the tolerance take 0 sweeps and are not in these
//! figures). Over-relaxation (ω = 1.3 … 1.8) did not help (ω = 1.3: 186 of 2000 steps missed
//! 1e-11; ω ≥ 1.6 diverged on some steps). On five tumbling boxes (400 steps each, eight corners,
//! μ = 0.6) 0, 2, 0, 1 and 1 steps still miss the tolerance (1, 1, 0, 1, 1 without the polish) (residuals 5e-9 to 1e-5 m/s: a
//! contact on the rim near zero slip whose active set the polish does not find); those steps
//! are reported ([`ContactWork::converged`]) and warned about. The quadruped demo (ANYmal, 492
//! candidates, `examples/quadruped_stand.py`, 3 s) reaches the tolerance in all 3000 steps, at
//! most 8 sweeps. Steps/s (`python benches/contact.py`, the ant, best of 3, recording included):
//! 9.8k with the old stop on impulse changes, 64k with the residual stop and the polish, 67-73k
//! with the velocity screening of the candidates (MuJoCo's `mj_step` 98-140k in the same runs,
//! on a shared 2-core machine). ADMM on the cone (Pinocchio 4's
//! `ADMMContactSolver`) was not tried. The frictionless part is Gauss–Seidel on a positive
//! semi-definite LCP, which converges; with friction the normal/tangential splitting converges
//! in practice (as in ODE, Bullet and Pinocchio 4's PGS) but is not guaranteed. The cone is the
//! true Coulomb cone, not a pyramid: friction is isotropic (a pyramid's facets make a box slide
//! preferentially along its edges) and ‖f_t‖ ≤ μ f_n holds exactly after every projection.
//!
//! **Convergence.** The solve stops on the problem's own residual, not on the impulses' changes
//! (on redundant contacts the impulses are not unique and creep along G's null space while the
//! velocities, which are unique, have converged). Per block, with ρ = 1/G_aa for a normal or
//! limit row and ρ = 1/λ_max(G_tt) for the tangent pair, the natural residual
//! `ρ⁻¹ ‖p − Π(p − ρ w)‖` in velocity units (m/s; rad/s on a limit): for a normal or a limit
//! `|min(ρ⁻¹ p_n, w_n)|` (a pushing impulse with the point separating, or the point approaching
//! the ground through its target); for the tangents `‖w_t‖` where the contact sticks and, where it
//! slides, how far p_t is from the cone's rim opposed to w_t. It is zero exactly at a solution of
//! the problem above. A step is **converged** when the largest over the rows is at most
//! `TOLERANCE_ABS + TOLERANCE_REL · max_a |b_a|` = 1e-10 m/s + 1e-10 × the largest free
//! velocity or target (about 1e-10 m/s for a robot walking or resting, 1e-9 m/s for a body
//! hitting the ground at 10 m/s). What it means for a step of length h: each contact point's and
//! limited joint's velocity after the step is within about that of the exact solution's, so its
//! position within h × 1e-10 m (1e-13 m at h = 1 ms); a body of mass m resting on the contacts
//! has its summed normal force within about m × 1e-10 / h N of m g (2e-7 N, 1e-8 relative, for a
//! 2 kg box at 1 ms), and the impulses p do work of at most about |p| × 1e-10 J on it in a step
//! (2e-12 J for that box; 1e-9 m/s let it gain 1.8e-11 J in a step of tests/contact.rs's drop,
//! more than that energy check's 1e-12 relative allows). Tighter is not reachable everywhere:
//! on gymnasium's ant with its four feet sliding the residual stalls near 2.5e-11 m/s, under
//! Gauss–Seidel and the polish alike (the polish's equations there are singular and off by
//! 8e-11; the cause was not pinned down).
//! A step that does not reach the tolerance within [`MAX_SWEEPS`] sweeps keeps its last
//! impulses (in the cone: every projection keeps them there), reports
//! [`ContactWork::converged`] false and its residual ([`ContactWork::residual`], recorded per
//! step in [`crate::Trajectory::contact_residual`] and `contact_converged`), and `td.simulate`
//! warns. The sweeps keep w = G p + b up to date as they change p, so the residual costs O(rows)
//! per sweep.

use crate::algorithms::crba::crba;
use crate::algorithms::energy::velocities_from_placements;
use crate::algorithms::forward_dynamics::{cholesky, cholesky_solve, factor_mass_matrix};
use crate::algorithms::jacobian::{body_jacobian, local_jacobian};
use crate::algorithms::kinematics::{forward_kinematics, joint_placements};
use crate::error::{finite_result, Error, Result};
use crate::model::collision::ContactCandidate;
use crate::model::data::Data;
use crate::model::Model;
use crate::spatial::{Transform, Vec3};

/// A candidate or a limit enters the solve when its gap after a free step, `φ + h·v_n`, is under
/// this (m, or rad for a limit).
pub const ACTIVE_GAP: f64 = 2e-3;
/// The fraction of a penetration corrected per step (the `s = β φ / h` target).
pub const BAUMGARTE: f64 = 0.2;
/// The fastest a penetration is corrected (m/s, or rad/s for a limit): a body started deep in the
/// ground comes out at this speed instead of being thrown out (`s ≥ −MAX_CORRECTION_SPEED`).
pub const MAX_CORRECTION_SPEED: f64 = 0.5;
/// Most Gauss–Seidel sweeps per step.
pub const MAX_SWEEPS: usize = 5000;
/// The absolute part of the stated tolerance on the solve's residual (m/s, or rad/s for a limit;
/// see "Convergence" in the [module documentation](self)).
pub const TOLERANCE_ABS: f64 = 1e-10;
/// The relative part of the stated tolerance: a step's tolerance is
/// `TOLERANCE_ABS + TOLERANCE_REL · max_a |b_a|`, with b the rows' free velocities and targets.
pub const TOLERANCE_REL: f64 = 1e-10;
/// Sweeps before the first active-set polish of a step (then after 4×, 16×, … as many).
pub const POLISH_FIRST: usize = 8;
/// Passes of one polish (each re-reads the active set and the slip directions).
const POLISH_PASSES: usize = 3;
/// Restitution applies to a point hitting the ground faster than this (m/s).
pub const RESTITUTION_SPEED: f64 = 1e-3;

/// A horizontal ground plane `z = height` (world frame) with Coulomb friction and restitution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// Height of the plane (m).
    pub height: f64,
    /// Coulomb friction coefficient μ (≥ 0).
    pub friction: f64,
    /// Restitution coefficient r (0 = no bounce, 1 = elastic), in [0, 1].
    pub restitution: f64,
}

impl Default for Ground {
    fn default() -> Self {
        Ground { height: 0.0, friction: 0.8, restitution: 0.0 }
    }
}

impl Ground {
    /// Checks the values: finite height, friction ≥ 0 and finite, restitution in [0, 1].
    pub fn check(&self) -> Result<()> {
        let bad = |message: String| Err(Error::InvalidArgument { argument: "ground".into(), message });
        if !self.height.is_finite() {
            return bad(format!("height must be finite, got {}", self.height));
        }
        if !(self.friction >= 0.0 && self.friction.is_finite()) {
            return bad(format!("friction must be finite and ≥ 0, got {}", self.friction));
        }
        if !(0.0..=1.0).contains(&self.restitution) {
            return bad(format!("restitution must be in [0, 1], got {}", self.restitution));
        }
        Ok(())
    }
}

/// What a row holds fixed.
#[derive(Clone, Copy, Debug)]
enum Row {
    /// Contact candidate c: rows (normal, tangent x, tangent y).
    Contact(usize),
    /// Limit l: one row.
    Limit(usize),
}

/// The contact solve of one model with its workspace, allocated once ([`ContactWork::new`]),
/// except for its rows × rows buffers, which grow to the most active rows a step has had:
/// [`ContactWork::solve`] allocates only in a step with more active rows than every step before
/// (and is reused from run to run in a rollout). What [`crate::simulate`] runs each step with
/// a ground or joint limits.
pub struct ContactWork {
    pub(crate) ground: Option<Ground>,
    joint_limits: bool,
    pub(crate) candidates: Vec<ContactCandidate>,
    /// (v index, q index, sign): +1 for a lower limit, −1 for an upper one.
    limits: Vec<(usize, usize, f64)>,
    data: Data,
    chol: Vec<f64>,
    blocks: Vec<(Row, usize)>,
    j: Vec<f64>,
    w: Vec<f64>,
    g: Vec<f64>,
    b: Vec<f64>,
    p: Vec<f64>,
    /// w = G p + b at the current p (rows), kept up to date by the sweeps.
    vel: Vec<f64>,
    /// Per row, the scale ρ⁻¹ of the residual (G_aa for a normal or limit row, the tangential
    /// 2×2 block's largest eigenvalue for both tangent rows).
    scale: Vec<f64>,
    /// The polish's workspace: its unknowns (first row, rows, coefficients), equations (rows), A
    /// (k × k), A Aᵀ and its factor, the right-hand side; p and w before it.
    cols: Vec<(usize, usize, [f64; 3])>,
    eqs: Vec<usize>,
    pa: Vec<f64>,
    paat: Vec<f64>,
    pe: Vec<f64>,
    p_save: Vec<f64>,
    w_save: Vec<f64>,
    p_best: Vec<f64>,
    w_best: Vec<f64>,
    warm_contact: Vec<[f64; 3]>,
    warm_limit: Vec<f64>,
    /// Per candidate, the force of the last step (world frame, N).
    pub(crate) forces: Vec<[f64; 3]>,
    /// Gauss–Seidel sweeps of the last step.
    pub(crate) sweeps: usize,
    /// The residual of the last step's solution (m/s; 0 without an active row).
    pub(crate) residual: f64,
    /// Active rows of the last step.
    rows: usize,
    /// Whether the last step's residual reached the stated tolerance (true without an active row).
    pub(crate) converged: bool,
}

impl ContactWork {
    /// The contact candidates (n_c), in the order of [`ContactWork::forces`].
    pub fn candidates(&self) -> &[ContactCandidate] {
        &self.candidates
    }
    /// The ground's force on each candidate over the last [`ContactWork::solve`] (n_c, world
    /// frame `[x, y, z]`, N; zero for a candidate not in contact).
    pub fn forces(&self) -> &[[f64; 3]] {
        &self.forces
    }
    /// The sum of the normal (z) components of [`ContactWork::forces`] (N).
    pub fn normal_force_total(&self) -> f64 {
        self.forces.iter().fold(0.0, |s, f| s + f[2])
    }
    /// Gauss–Seidel sweeps of the last solve (0 when no contact or limit was active, or when the
    /// warm start already met the tolerance).
    pub fn sweeps(&self) -> usize {
        self.sweeps
    }
    /// The active rows of the last solve: 3 per contact candidate in the solve, 1 per limit (0 when
    /// none was active).
    pub fn rows(&self) -> usize {
        self.rows
    }
    /// The residual of the last solve's impulses (m/s, or rad/s on a limit row; the largest over
    /// the rows, see "Convergence" in the [module documentation](self); 0 when no contact or
    /// limit was active).
    pub fn residual(&self) -> f64 {
        self.residual
    }
    /// Whether the last solve reached the stated tolerance `TOLERANCE_ABS + TOLERANCE_REL ·
    /// max |b|` within [`MAX_SWEEPS`] sweeps (true when no contact or limit was active).
    pub fn converged(&self) -> bool {
        self.converged
    }
    /// Forgets the warm start and the last forces, as at the start of a run.
    pub fn reset(&mut self) {
        self.warm_contact.iter_mut().for_each(|p| *p = [0.0; 3]);
        self.warm_limit.iter_mut().for_each(|p| *p = 0.0);
        self.forces.iter_mut().for_each(|f| *f = [0.0; 3]);
        self.sweeps = 0;
        self.residual = 0.0;
        self.converged = true;
        self.rows = 0;
    }
    /// True when this solve was set up for `ground` and `joint_limits`.
    pub(crate) fn is_for(&self, ground: Option<Ground>, joint_limits: bool) -> bool {
        self.ground == ground && self.joint_limits == joint_limits
    }
}

impl ContactWork {
    /// The solve for `model` against `ground` (its contact candidates,
    /// [`Model::contact_candidates`]) and, with `joint_limits`, the finite position limits of its
    /// one-coordinate joints.
    pub fn new(model: &Model, ground: Option<Ground>, joint_limits: bool) -> ContactWork {
        let nv = model.nv;
        let candidates = if ground.is_some() { model.contact_candidates() } else { Vec::new() };
        let mut limits = Vec::new();
        if joint_limits {
            // the one-coordinate joints (with mimic joints, the independent ones)
            model.for_each_coordinate_joint(|_, j, iq, k| {
                if j.nq() == 1 && j.nv() == 1 {
                    if model.lower_position_limit[iq].is_finite() {
                        limits.push((k, iq, 1.0));
                    }
                    if model.upper_position_limit[iq].is_finite() {
                        limits.push((k, iq, -1.0));
                    }
                }
            });
        }
        let rows = 3 * candidates.len() + limits.len();
        ContactWork {
            ground,
            joint_limits,
            warm_limit: vec![0.0; limits.len()],
            limits,
            data: Data::new(model),
            chol: vec![0.0; nv * nv],
            blocks: Vec::with_capacity(candidates.len() + rows),
            j: vec![0.0; rows * nv],
            w: vec![0.0; rows * nv],
            g: Vec::new(),
            b: vec![0.0; rows],
            p: vec![0.0; rows],
            vel: vec![0.0; rows],
            scale: vec![0.0; rows],
            cols: Vec::with_capacity(rows),
            eqs: Vec::with_capacity(rows),
            pa: Vec::new(),
            paat: Vec::new(),
            pe: vec![0.0; rows],
            p_save: vec![0.0; rows],
            w_save: vec![0.0; rows],
            p_best: vec![0.0; rows],
            w_best: vec![0.0; rows],
            warm_contact: vec![[0.0; 3]; candidates.len()],
            forces: vec![[0.0; 3]; candidates.len()],
            sweeps: 0,
            residual: 0.0,
            converged: true,
            rows: 0,
            candidates,
        }
    }

    /// The deepest penetration of a candidate below the ground at q (m, ≥ 0; 0 without a
    /// ground), and with `Some(points)` the world position of each candidate's lowest point
    /// appended to it (3 per candidate).
    pub(crate) fn points(&mut self, model: &Model, q: &[f64], mut points: Option<&mut Vec<f64>>) -> Result<f64> {
        let Some(gr) = self.ground else { return Ok(0.0) };
        forward_kinematics(model, &mut self.data, q)?;
        let mut deepest: f64 = 0.0;
        for c in &self.candidates {
            let p = lowest_point(&self.data, c);
            if let Some(points) = points.as_deref_mut() {
                points.extend_from_slice(&p.0);
            }
            deepest = deepest.max(gr.height - p.0[2]);
        }
        Ok(deepest)
    }

    /// Grows the rows × rows buffers (G, the polish's A and A Aᵀ) to `rows` active rows: they
    /// hold the most rows a step has had, since a model may have thousands of candidates (mesh
    /// hulls) of which a few dozen are active; so a step allocates only when it has more active
    /// rows than every step before.
    fn reserve_rows(&mut self, rows: usize) {
        if self.g.len() < rows * rows {
            for buf in [&mut self.g, &mut self.pa, &mut self.paat] {
                buf.resize(rows * rows, 0.0);
            }
        }
    }

    /// Steps 2–4 of the [module documentation](self) for a step of length `h`: from q (nq) and
    /// v (nv) at the step's start and the free velocity `vf` (nv, `v + h q̈_free`), writes v⁺
    /// into `vf`; the forces per candidate are then in [`ContactWork::forces`]. (q⁺ = q ⊕ h v⁺
    /// is the caller's.) The arguments are not checked (the simulator checks them once).
    pub fn solve(&mut self, model: &Model, q: &[f64], v: &[f64], vf: &mut [f64], h: f64) -> Result<()> {
        let nv = model.nv;
        self.blocks.clear();
        self.forces.iter_mut().for_each(|f| *f = [0.0; 3]);
        self.sweeps = 0;
        self.residual = 0.0;
        self.converged = true;
        self.rows = 0;
        let mut rows = 0;
        // contact rows
        if let Some(gr) = self.ground {
            forward_kinematics(model, &mut self.data, q)?;
            // without mimic joints, the body velocities at v_f (body frames) from one pass, which
            // tell a candidate's free normal velocity without its Jacobian: the Jacobians are
            // then built for the bodies with a candidate in the solve only
            let screen = model.coupling.is_none();
            if screen {
                velocities_from_placements(model, &mut self.data, vf);
            }
            let mut last_body = usize::MAX;
            for ci in 0..self.candidates.len() {
                let c = self.candidates[ci];
                let o = self.data.o_m[c.body];
                let low = lowest_point(&self.data, &c);
                let phi = low.0[2] - gr.height;
                if phi > 0.5 {
                    self.warm_contact[ci] = [0.0; 3];
                    continue;
                }
                // the material point at the lowest point, in body coordinates
                let r = o.rot.transpose().mul_vec(&(low - o.trans));
                if screen {
                    // the material point's velocity v + ω × r (body frame), its world z; a margin
                    // of 1e-9 m keeps the rounding of this and J v_f from deciding
                    let bv = self.data.v[c.body];
                    let vn = o.rot.mul_vec(&(bv.v + bv.w.cross(&r))).0[2];
                    if phi + h * vn >= ACTIVE_GAP + 1e-9 {
                        self.warm_contact[ci] = [0.0; 3];
                        continue;
                    }
                }
                // the body Jacobian into data.j: without mimic joints from the joint placements the
                // forward kinematics above left in data.x_up
                if c.body != last_body {
                    if screen {
                        if !local_jacobian(model, &mut self.data, None, c.body, Transform::IDENTITY) {
                            finite_result("J", &self.data.j)?;
                        }
                    } else {
                        body_jacobian(model, &mut self.data, q, c.body)?;
                    }
                    last_body = c.body;
                }
                let (rot, jb) = (o.rot, &self.data.j);
                let row0 = rows * nv;
                // J_p = R (J_v − [r]× J_ω), rows x, y, z of the world
                for k in 0..nv {
                    let jw = Vec3::new(jb[k], jb[nv + k], jb[2 * nv + k]);
                    let jv = Vec3::new(jb[3 * nv + k], jb[4 * nv + k], jb[5 * nv + k]);
                    let lin = rot.mul_vec(&(jv + jw.cross(&r)));
                    // rows: normal (z), tangents (x, y)
                    self.j[row0 + k] = lin.0[2];
                    self.j[row0 + nv + k] = lin.0[0];
                    self.j[row0 + 2 * nv + k] = lin.0[1];
                }
                let vn_free = dot(&self.j[row0..row0 + nv], vf);
                if phi + h * vn_free >= ACTIVE_GAP {
                    self.warm_contact[ci] = [0.0; 3];
                    continue;
                }
                let vn_before = dot(&self.j[row0..row0 + nv], v);
                let mut s = gap_target(phi, h);
                if gr.restitution > 0.0 && vn_before < -RESTITUTION_SPEED && phi + h * vn_before < 0.0 {
                    s = s.min(gr.restitution * vn_before);
                }
                self.b[rows] = vn_free + s;
                self.b[rows + 1] = dot(&self.j[row0 + nv..row0 + 2 * nv], vf);
                self.b[rows + 2] = dot(&self.j[row0 + 2 * nv..row0 + 3 * nv], vf);
                self.p[rows..rows + 3].copy_from_slice(&self.warm_contact[ci]);
                self.blocks.push((Row::Contact(ci), rows));
                rows += 3;
            }
        }
        // limit rows
        for li in 0..self.limits.len() {
            let (k, iq, sign) = self.limits[li];
            let phi = if sign > 0.0 { q[iq] - model.lower_position_limit[iq] } else { model.upper_position_limit[iq] - q[iq] };
            let vn_free = sign * vf[k];
            if phi + h * vn_free >= ACTIVE_GAP {
                self.warm_limit[li] = 0.0;
                continue;
            }
            let row = &mut self.j[rows * nv..(rows + 1) * nv];
            row.iter_mut().for_each(|x| *x = 0.0);
            row[k] = sign;
            self.b[rows] = vn_free + gap_target(phi, h);
            self.p[rows] = self.warm_limit[li];
            self.blocks.push((Row::Limit(li), rows));
            rows += 1;
        }
        self.rows = rows;
        if rows == 0 {
            return Ok(());
        }
        self.reserve_rows(rows);
        // M factorised as the constraint solvers do (M = Lᵀ D L on the tree's sparsity; with mimic
        // joints the reduced M's dense Cholesky), W = M⁻¹ Jᵀ (row a of w is M⁻¹ J_aᵀ), G = J W
        let coupled = model.coupling.is_some();
        if coupled {
            crba(model, &mut self.data, q)?;
            cholesky(model, &self.data.m, &mut self.chol)?;
        } else {
            // the joint placements: the forward kinematics of the contact rows left them in
            // data.x_up; a solve of joint limits only computes them here
            if self.ground.is_none() {
                joint_placements(model, &mut self.data, q);
            }
            factor_mass_matrix(model, &mut self.data)?;
        }
        for a in 0..rows {
            let (src, dst) = (&self.j[a * nv..(a + 1) * nv], &mut self.w[a * nv..(a + 1) * nv]);
            dst.copy_from_slice(src);
            if coupled {
                cholesky_solve(nv, &self.chol, dst);
            } else {
                self.data.factors.solve(dst);
            }
        }
        for a in 0..rows {
            for c in a..rows {
                let x = dot(&self.j[a * nv..(a + 1) * nv], &self.w[c * nv..(c + 1) * nv]);
                self.g[a * rows + c] = x;
                self.g[c * rows + a] = x;
            }
        }
        let mu = self.ground.map_or(0.0, |g| g.friction);
        self.pgs(rows, mu);
        // v⁺ = v_f + W p, the forces, the warm start of the next step
        for a in 0..rows {
            let pa = self.p[a];
            if pa != 0.0 {
                for k in 0..nv {
                    vf[k] += self.w[a * nv + k] * pa;
                }
            }
        }
        for &(row, a) in &self.blocks {
            match row {
                Row::Contact(ci) => {
                    let p = [self.p[a], self.p[a + 1], self.p[a + 2]];
                    self.warm_contact[ci] = p;
                    // world frame [x, y, z]
                    self.forces[ci] = [p[1] / h, p[2] / h, p[0] / h];
                }
                Row::Limit(li) => self.warm_limit[li] = self.p[a],
            }
        }
        Ok(())
    }

    /// The solve of `w = G p + b` (see the module documentation): projected Gauss–Seidel sweeps
    /// with an active-set polish after [`POLISH_FIRST`] sweeps and then every time the sweeps done
    /// have quadrupled, until the residual reaches the stated tolerance or [`MAX_SWEEPS`] sweeps.
    fn pgs(&mut self, rows: usize, mu: f64) {
        let (g, b, p, w, scale) = (&self.g, &self.b, &self.p, &mut self.vel, &mut self.scale);
        // the residual's scales and w at the warm start
        for &(row, a) in &self.blocks {
            scale[a] = g[a * rows + a];
            if let Row::Contact(_) = row {
                let (t1, t2) = (a + 1, a + 2);
                let (g11, g12, g22) = (g[t1 * rows + t1], g[t1 * rows + t2], g[t2 * rows + t2]);
                let lmax = 0.5 * (g11 + g22) + (0.25 * (g11 - g22) * (g11 - g22) + g12 * g12).sqrt();
                scale[t1] = lmax;
                scale[t2] = lmax;
            }
        }
        delassus_apply(g, b, p, w, rows);
        let vmax = b[..rows].iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let tol = TOLERANCE_ABS + TOLERANCE_REL * vmax;
        let mut res = residual(&self.blocks, &self.p, &self.vel, &self.scale, mu);
        let mut sweeps = 0;
        let mut next_polish = POLISH_FIRST;
        while res > tol && sweeps < MAX_SWEEPS {
            self.sweep(rows, mu);
            sweeps += 1;
            res = residual(&self.blocks, &self.p, &self.vel, &self.scale, mu);
            if res > tol && sweeps == next_polish {
                next_polish *= 4;
                self.p_save[..rows].copy_from_slice(&self.p[..rows]);
                self.w_save[..rows].copy_from_slice(&self.vel[..rows]);
                // the active set read off p and w; if that misses the tolerance, each contact in
                // turn made to slide (a degenerate step: a contact on the rim with nearly no slip,
                // where all-sticking is inconsistent); the best p is kept
                let mut best = res;
                self.p_best[..rows].copy_from_slice(&self.p_save[..rows]);
                self.w_best[..rows].copy_from_slice(&self.w_save[..rows]);
                for bi in 0..=self.blocks.len() {
                    let slide = match bi.checked_sub(1).map(|i| self.blocks[i]) {
                        None => usize::MAX,
                        Some((Row::Contact(_), a)) => a,
                        Some(_) => continue,
                    };
                    self.p[..rows].copy_from_slice(&self.p_save[..rows]);
                    self.vel[..rows].copy_from_slice(&self.w_save[..rows]);
                    let polished = self.polish(rows, mu, slide);
                    if polished < best {
                        best = polished;
                        self.p_best[..rows].copy_from_slice(&self.p[..rows]);
                        self.w_best[..rows].copy_from_slice(&self.vel[..rows]);
                    }
                    if best <= tol {
                        break;
                    }
                }
                res = best;
                self.p[..rows].copy_from_slice(&self.p_best[..rows]);
                self.vel[..rows].copy_from_slice(&self.w_best[..rows]);
            }
        }
        self.sweeps = sweeps;
        self.residual = res;
        self.converged = res <= tol;
    }

    /// One projected Gauss–Seidel sweep over the blocks, keeping w = G p + b.
    fn sweep(&mut self, rows: usize, mu: f64) {
        let (g, p, w, scale) = (&self.g, &mut self.p, &mut self.vel, &self.scale);
        // w += G_{·a} d after p_a changed by d (G symmetric: its row a)
        let update = |w: &mut [f64], a: usize, d: f64| {
            if d != 0.0 {
                for (wi, gi) in w[..rows].iter_mut().zip(&g[a * rows..(a + 1) * rows]) {
                    *wi += gi * d;
                }
            }
        };
        for &(row, a) in &self.blocks {
            match row {
                Row::Limit(_) => {
                    let new = (p[a] - w[a] / scale[a]).max(0.0);
                    update(w, a, new - p[a]);
                    p[a] = new;
                }
                Row::Contact(_) => {
                    // normal
                    let pn = (p[a] - w[a] / scale[a]).max(0.0);
                    update(w, a, pn - p[a]);
                    p[a] = pn;
                    // tangents: a step of 1/λ_max of their 2×2 block, then the disk of radius
                    // μ p_n (a scalar step: where the disk binds, the fixed point has the impulse
                    // opposed to the slip velocity w_t, Coulomb's maximal dissipation; the
                    // block's inverse would tilt it)
                    let (t1, t2) = (a + 1, a + 2);
                    let step = 1.0 / scale[t1].max(1e-300);
                    let (x, y) = disk(p[t1] - w[t1] * step, p[t2] - w[t2] * step, mu * pn);
                    update(w, t1, x - p[t1]);
                    update(w, t2, y - p[t2]);
                    p[t1] = x;
                    p[t2] = y;
                }
            }
        }
    }

    /// The active-set polish of the module documentation: from the current p (and w = G p + b),
    /// the rows that carry an impulse or approach their constraint are made to hold with equality
    /// (sticking contacts w = 0 on their three rows; sliding ones w_n = 0 with p_t = μ p_n d on
    /// the rim, d opposed to the slip; limits w = 0), and p moved by the smallest change that
    /// solves those equations: δ = Aᵀ y with A Aᵀ y = −e (A the equations' rows of G on the
    /// unknowns' columns, e their values), A Aᵀ factorised by a Cholesky that skips the null
    /// pivots of a redundant set (A Aᵀ y = −e is consistent: any solution gives the least-norm δ).
    /// Repeated [`POLISH_PASSES`] times (the slip directions and the active set follow p); the polished p
    /// is projected back on the cone. Returns the residual at the new p; the caller keeps it or
    /// restores the old p.
    fn polish(&mut self, rows: usize, mu: f64, slide: usize) -> f64 {
        let (g, b, p, w, scale) = (&self.g, &self.b, &mut self.p, &mut self.vel, &self.scale);
        let (cols, eqs, a, aat, e) = (&mut self.cols, &mut self.eqs, &mut self.pa, &mut self.paat, &mut self.pe);
        for _ in 0..POLISH_PASSES {
            cols.clear();
            eqs.clear();
            for &(row, r) in &self.blocks {
                let active = p[r] > 0.0 || w[r] < 0.0;
                if !active {
                    continue;
                }
                eqs.push(r);
                match row {
                    Row::Limit(_) => cols.push((r, 1, [1.0, 0.0, 0.0])),
                    Row::Contact(_) => {
                        let (t1, t2) = (r + 1, r + 2);
                        // the disk projection's argument s p_t − w_t (s = ρ⁻¹): inside the disk
                        // of radius μ s p_n the contact sticks, else it slides along it
                        let st = scale[t1];
                        let (ux, uy) = (st * p[t1] - w[t1], st * p[t2] - w[t2]);
                        let un = (ux * ux + uy * uy).sqrt();
                        if mu > 0.0 && un < mu * st * p[r] && r != slide {
                            // sticking: three unknowns, three equations
                            cols.push((r, 1, [1.0, 0.0, 0.0]));
                            cols.push((t1, 1, [1.0, 0.0, 0.0]));
                            cols.push((t2, 1, [1.0, 0.0, 0.0]));
                            eqs.push(t1);
                            eqs.push(t2);
                        } else {
                            // sliding (or frictionless): p_t = μ p_n d, d that argument's direction
                            // (opposed to the slip where there is one)
                            let (dx, dy) = if un > 0.0 { (ux / un, uy / un) } else { (0.0, 0.0) };
                            cols.push((r, 3, [1.0, mu * dx, mu * dy]));
                        }
                    }
                }
            }
            let k = cols.len();
            if k == 0 {
                break;
            }
            // p on the columns' shape (a sliding contact's p_t = μ p_n d), then w = G p + b
            for &(r, len, c) in cols.iter() {
                if len == 3 {
                    p[r + 1] = c[1] * p[r].max(0.0);
                    p[r + 2] = c[2] * p[r].max(0.0);
                }
            }
            delassus_apply(g, b, p, w, rows);
            // A (k × k) and e
            for (i, &ri) in eqs.iter().enumerate() {
                let gi = &g[ri * rows..(ri + 1) * rows];
                for (j, &(r, len, c)) in cols.iter().enumerate() {
                    let mut x = 0.0;
                    for m in 0..len {
                        x += c[m] * gi[r + m];
                    }
                    a[i * k + j] = x;
                }
                e[i] = -w[ri];
            }
            // A Aᵀ, its Cholesky skipping null pivots (the lower triangle holds L)
            let mut dmax: f64 = 0.0;
            for i in 0..k {
                for j in 0..=i {
                    let x = dot(&a[i * k..(i + 1) * k], &a[j * k..(j + 1) * k]);
                    aat[i * k + j] = x;
                }
                dmax = dmax.max(aat[i * k + i]);
            }
            let floor = 1e-13 * dmax;
            for j in 0..k {
                let mut d = aat[j * k + j];
                for m in 0..j {
                    d -= aat[j * k + m] * aat[j * k + m];
                }
                if d <= floor {
                    for i in j..k {
                        aat[i * k + j] = 0.0;
                    }
                    continue;
                }
                let l = d.sqrt();
                aat[j * k + j] = l;
                for i in j + 1..k {
                    let mut x = aat[i * k + j];
                    for m in 0..j {
                        x -= aat[i * k + m] * aat[j * k + m];
                    }
                    aat[i * k + j] = x / l;
                }
            }
            // L z = e, Lᵀ y = z (a skipped pivot's component is 0)
            for i in 0..k {
                let l = aat[i * k + i];
                if l == 0.0 {
                    e[i] = 0.0;
                    continue;
                }
                let mut x = e[i];
                for m in 0..i {
                    x -= aat[i * k + m] * e[m];
                }
                e[i] = x / l;
            }
            for i in (0..k).rev() {
                let l = aat[i * k + i];
                if l == 0.0 {
                    e[i] = 0.0;
                    continue;
                }
                let mut x = e[i];
                for m in i + 1..k {
                    x -= aat[m * k + i] * e[m];
                }
                e[i] = x / l;
            }
            // δ = Aᵀ y on the columns, p += S δ
            for (j, &(r, len, c)) in cols.iter().enumerate() {
                let mut d = 0.0;
                for i in 0..k {
                    d += a[i * k + j] * e[i];
                }
                for m in 0..len {
                    p[r + m] += c[m] * d;
                }
            }
            // back on the cone
            for &(row, r) in &self.blocks {
                p[r] = p[r].max(0.0);
                if let Row::Contact(_) = row {
                    let (x, y) = disk(p[r + 1], p[r + 2], mu * p[r]);
                    p[r + 1] = x;
                    p[r + 2] = y;
                }
            }
            delassus_apply(g, b, p, w, rows);
        }
        residual(&self.blocks, p, w, scale, mu)
    }
}

/// (x, y) projected on the disk of radius r ≥ 0 about the origin.
fn disk(x: f64, y: f64, r: f64) -> (f64, f64) {
    let norm = (x * x + y * y).sqrt();
    if norm > r {
        let s = if norm > 0.0 { r / norm } else { 0.0 };
        (x * s, y * s)
    } else {
        (x, y)
    }
}

/// The natural residual of the cone complementarity problem at p with w = G p + b, in velocity
/// units: per block, `ρ⁻¹ ‖p − Π(p − ρ w)‖` with ρ = 1 / `scale` (Π: p_n, a limit's p ≥ 0; p_t
/// in the disk of radius μ p_n), the largest over the blocks. Zero exactly at a solution.
/// `w = G p + b` on the first `rows` rows (G row-major, `rows` wide): the constraint-space
/// velocities of the impulses p.
fn delassus_apply(g: &[f64], b: &[f64], p: &[f64], w: &mut [f64], rows: usize) {
    for i in 0..rows {
        w[i] = b[i] + dot(&g[i * rows..(i + 1) * rows], &p[..rows]);
    }
}

fn residual(blocks: &[(Row, usize)], p: &[f64], w: &[f64], scale: &[f64], mu: f64) -> f64 {
    let mut r: f64 = 0.0;
    for &(row, a) in blocks {
        // |min(ρ⁻¹ p, w)|: the normal (or limit) complementarity
        r = r.max((scale[a] * p[a]).min(w[a]).abs());
        if let Row::Contact(_) = row {
            // sticking: ‖w_t‖; sliding: p_t on the rim, opposed to w_t
            let (t1, t2) = (a + 1, a + 2);
            let s = scale[t1];
            let (x, y) = (s * p[t1], s * p[t2]);
            let (px, py) = disk(x - w[t1], y - w[t2], mu * s * p[a]);
            r = r.max(((x - px) * (x - px) + (y - py) * (y - py)).sqrt());
        }
    }
    r
}

/// The velocity target s of a row at gap φ over a step h (see the module documentation): φ / h
/// for φ ≥ 0 (approach the ground by φ at most), `max(β φ / h, −MAX_CORRECTION_SPEED)` for a
/// penetration.
fn gap_target(phi: f64, h: f64) -> f64 {
    if phi >= 0.0 {
        phi / h
    } else {
        (BAUMGARTE * phi / h).max(-MAX_CORRECTION_SPEED)
    }
}

/// The world position of a candidate's lowest point, from `data.o_m`.
fn lowest_point(data: &Data, c: &ContactCandidate) -> Vec3 {
    let p = data.o_m[c.body].act_point(&c.point);
    Vec3::new(p.0[0], p.0[1], p.0[2] - c.radius)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    //! The solver on random small problems, against an independent reference: frictionless LCPs
    //! (limit rows) with G = J M⁻¹ Jᵀ of rank below its size, against the solution found by
    //! enumerating the active sets (w = G p + b is unique even where p is not); frictional ones
    //! against the conditions themselves, checked here from G and p alone.
    use super::*;
    use crate::io::mjcf::{model_from_mjcf_str, MjcfOptions};

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// A solve with room for 24 rows (a box's eight corners), its problem then set by hand.
    fn work() -> ContactWork {
        let xml = r#"<mujoco><worldbody><body name="b"><freejoint/><geom type="box" size="0.2 0.15 0.1" mass="2"/></body></worldbody></mujoco>"#;
        let m = model_from_mjcf_str(xml, "b.xml", &MjcfOptions::default()).unwrap();
        ContactWork::new(&m, Some(Ground::default()), false)
    }

    /// G = J Jᵀ / (a few masses) with J (rows × nv) random: rank min(rows, nv).
    fn delassus(rng: &mut Rng, rows: usize, nv: usize) -> Vec<f64> {
        let j: Vec<f64> = (0..rows * nv).map(|_| rng.next()).collect();
        let minv: Vec<f64> = (0..nv).map(|_| 0.2 + rng.next().abs()).collect();
        let mut g = vec![0.0; rows * rows];
        for a in 0..rows {
            for c in 0..rows {
                g[a * rows + c] = (0..nv).map(|k| j[a * nv + k] * minv[k] * j[c * nv + k]).sum();
            }
        }
        g
    }

    /// x solving A x = r (n × n) by Gaussian elimination with partial pivoting; None when A is
    /// singular (a pivot under 1e-10 of the largest entry).
    fn gauss(mut a: Vec<f64>, mut r: Vec<f64>, n: usize) -> Option<Vec<f64>> {
        let big = a.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        for c in 0..n {
            let piv = (c..n).max_by(|&x, &y| a[x * n + c].abs().total_cmp(&a[y * n + c].abs())).unwrap();
            if a[piv * n + c].abs() < 1e-10 * big {
                return None;
            }
            for k in 0..n {
                a.swap(c * n + k, piv * n + k);
            }
            r.swap(c, piv);
            for i in c + 1..n {
                let f = a[i * n + c] / a[c * n + c];
                for k in c..n {
                    a[i * n + k] -= f * a[c * n + k];
                }
                r[i] -= f * r[c];
            }
        }
        for c in (0..n).rev() {
            let s: f64 = (c + 1..n).map(|k| a[c * n + k] * r[k]).sum();
            r[c] = (r[c] - s) / a[c * n + c];
        }
        Some(r)
    }

    fn gp_plus_b(g: &[f64], p: &[f64], b: &[f64], rows: usize) -> Vec<f64> {
        (0..rows).map(|a| b[a] + (0..rows).map(|c| g[a * rows + c] * p[c]).sum::<f64>()).collect()
    }

    #[test]
    fn frictionless_problems_match_the_enumerated_lcp_solution() {
        let mut rng = Rng(3);
        let mut cw = work();
        let mut checked = 0;
        for trial in 0..300 {
            let rows = 2 + trial % 6;
            // nv under rows in two thirds of the trials: redundant rows, G singular
            let nv = if trial % 3 == 0 { rows } else { 1 + trial % (rows - 1).max(1) };
            let g = delassus(&mut rng, rows, nv);
            // b = w₀ − G p₀ with p₀ ≥ 0, w₀ ≥ 0 complementary: the problem has a solution (with
            // w = w₀, unique), as every contact problem has
            let p0: Vec<f64> = (0..rows).map(|_| rng.next().max(0.0)).collect();
            let w0: Vec<f64> = (0..rows).map(|a| if p0[a] > 0.0 { 0.0 } else { rng.next().abs() }).collect();
            let gp0 = gp_plus_b(&g, &p0, &vec![0.0; rows], rows);
            let b: Vec<f64> = (0..rows).map(|a| w0[a] - gp0[a]).collect();
            cw.blocks.clear();
            for a in 0..rows {
                cw.blocks.push((Row::Limit(a), a));
                cw.p[a] = 0.0;
                cw.b[a] = b[a];
            }
            cw.reserve_rows(rows);
            cw.g[..rows * rows].copy_from_slice(&g);
            cw.pgs(rows, 0.0);
            assert!(cw.converged, "trial {trial}: residual {}", cw.residual);
            let w = gp_plus_b(&g, &cw.p, &b, rows);
            // the reference: an active set S with G_SS regular, p_S = −G_SS⁻¹ b_S ≥ 0, w ≥ 0 off S
            let mut found = None;
            for mask in 0u32..(1 << rows) {
                let s: Vec<usize> = (0..rows).filter(|&a| mask & (1 << a) != 0).collect();
                let n = s.len();
                let gs: Vec<f64> = s.iter().flat_map(|&a| s.iter().map(move |&c| (a, c))).map(|(a, c)| g[a * rows + c]).collect();
                let Some(ps) = gauss(gs, s.iter().map(|&a| -b[a]).collect(), n) else { continue };
                let mut p = vec![0.0; rows];
                for (i, &a) in s.iter().enumerate() {
                    p[a] = ps[i];
                }
                let wr = gp_plus_b(&g, &p, &b, rows);
                if p.iter().all(|&x| x >= -1e-12) && wr.iter().all(|&x| x >= -1e-12) {
                    found = Some(wr);
                    break;
                }
            }
            let wr = found.expect("a solvable PSD LCP has a basic solution");
            for a in 0..rows {
                assert!((w[a] - wr[a]).abs() < 1e-8, "trial {trial} ({rows} rows, rank {nv}): w {w:?}, reference {wr:?}");
                assert!((w[a] - w0[a]).abs() < 1e-8, "trial {trial}: w {w:?}, planted {w0:?}");
            }
            checked += 1;
        }
        assert_eq!(checked, 300);
    }

    #[test]
    fn frictional_problems_meet_the_coulomb_conditions() {
        let mut rng = Rng(5);
        let mut cw = work();
        let mut sliding = 0;
        let mut sticking = 0;
        let mut unconverged = 0;
        for trial in 0..300 {
            let contacts = 1 + trial % 4;
            let rows = 3 * contacts;
            let nv = if trial % 2 == 0 { 6 } else { rows.min(6 + trial % 5) };
            let g = delassus(&mut rng, rows, nv);
            let mu = 0.2 + rng.next().abs();
            // pressing down (b_n < 0) with random sliding velocities
            let b: Vec<f64> = (0..rows).map(|a| if a % 3 == 0 { -rng.next().abs() } else { 0.5 * rng.next() }).collect();
            cw.blocks.clear();
            for c in 0..contacts {
                cw.blocks.push((Row::Contact(c), 3 * c));
            }
            cw.p[..rows].iter_mut().for_each(|x| *x = 0.0);
            cw.b[..rows].copy_from_slice(&b);
            cw.reserve_rows(rows);
            cw.g[..rows * rows].copy_from_slice(&g);
            cw.pgs(rows, mu);
            let tol = TOLERANCE_ABS + TOLERANCE_REL * b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let w = gp_plus_b(&g, &cw.p, &b, rows);
            let p = &cw.p;
            if !cw.converged {
                unconverged += 1;
                continue;
            }
            // Coulomb, checked from G, p and b: p_n ≥ 0, w_n ≥ 0, p_n w_n = 0; ‖p_t‖ ≤ μ p_n;
            // sticking (inside) → w_t = 0; sliding (on the rim) → p_t = −μ p_n w_t / ‖w_t‖
            let slack = 1e3 * tol;
            for c in 0..contacts {
                let (n, t1, t2) = (3 * c, 3 * c + 1, 3 * c + 2);
                assert!(p[n] >= 0.0 && w[n] >= -slack && (p[n] * w[n]).abs() <= slack * (1.0 + p[n]), "trial {trial}");
                let pt = (p[t1] * p[t1] + p[t2] * p[t2]).sqrt();
                let wt = (w[t1] * w[t1] + w[t2] * w[t2]).sqrt();
                assert!(pt <= mu * p[n] * (1.0 + 1e-12) + 1e-15, "trial {trial}: outside the cone");
                if p[n] > 1e-6 && pt < mu * p[n] * (1.0 - 1e-6) {
                    sticking += 1;
                    assert!(wt <= slack, "trial {trial}: sticking but slipping at {wt}");
                } else if p[n] > 1e-6 && wt > 1e-6 {
                    sliding += 1;
                    let cos = -(p[t1] * w[t1] + p[t2] * w[t2]) / (pt * wt);
                    assert!(cos > 1.0 - 1e-6, "trial {trial}: friction not opposed to the slip ({cos})");
                }
            }
        }
        assert!(sliding > 50 && sticking > 50, "{sliding} sliding, {sticking} sticking contacts checked");
        // random problems are harder than the simulator's (10 of these 300 miss the tolerance at
        // the sweep cap when this was written): the converged ones are checked above, and the
        // share that is not may not grow
        assert!(unconverged <= 12, "{unconverged} of 300 problems unconverged");
    }
}
