//! The preallocated workspace of the algorithms. One `Data` per thread; no algorithm allocates.

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, SymSpatial, Transform};

/// Workspace and results of the algorithms, sized for one [`Model`]. Each algorithm documents which
/// fields it writes; results stay there until the next call that writes them.
#[derive(Clone, Debug)]
pub struct Data {
    /// `X_up[i]`: placement of body i in its parent (`parent_M_i`), per body.
    pub x_up: Vec<Transform>,
    /// Placement of each body in the world (`world_M_i`), per body.
    pub o_m: Vec<Transform>,
    /// `sin q_i` (nq) of the revolute joints' coordinates i, taken in one pass before the joint
    /// placements ([`crate::simd::trig`]); other entries unspecified.
    pub sin_q: Vec<f64>,
    /// `cos q_i` (nq), as `sin_q`.
    pub cos_q: Vec<f64>,
    /// Placement of each frame in the world, per frame.
    pub o_mf: Vec<Transform>,
    /// Body spatial velocities `V_i` in body frames.
    pub v: Vec<Motion>,
    /// Body spatial accelerations `A_i` in body frames (with the gravity offset where stated).
    pub a: Vec<Motion>,
    /// Body wrenches `F_i` (transmitted by joint i) in body frames.
    pub f: Vec<Force>,
    /// Joint forces τ (nv).
    pub tau: Vec<f64>,
    /// Joint accelerations q̈ (nv), written by ABA and the joint-space (LTDL) forward dynamics.
    pub ddq: Vec<f64>,
    /// Composite rigid-body inertias (CRBA), per body, in body frames.
    pub ycrb: Vec<Inertia>,
    /// Joint-space inertia matrix M (nv × nv, row-major), full (both triangles). The entries
    /// between coordinates of different branches (neither joint an ancestor of the other) are
    /// structurally zero: set by [`Data::new`] and not written again by [`crate::crba()`], so a
    /// caller that writes into this buffer must put those zeros back (or use a copy).
    pub m: Vec<f64>,
    /// Inverse of M (nv × nv, row-major).
    pub minv: Vec<f64>,
    /// LTDL factors of M = Lᵀ D L (nv × nv, row-major: D on the diagonal, L below it on the tree
    /// pattern).
    pub ltdl: Vec<f64>,
    /// Coriolis matrix C (nv × nv, row-major).
    pub c: Vec<f64>,
    /// Jacobian buffer (6 × nv, row-major, rows [angular; linear]).
    pub j: Vec<f64>,
    /// `∂V/∂q` of a frame velocity (6 × nv, row-major), written by
    /// [`crate::frame_velocity_derivatives()`].
    pub dv_dq: Vec<f64>,
    /// Articulated-body inertias `I^A`, per body.
    pub ia: Vec<SymSpatial>,
    /// Articulated bias forces `p^A`, per body.
    pub pa: Vec<Force>,
    /// `U = I^A S`, one column per coordinate of v.
    pub u_cols: Vec<Force>,
    /// `D⁻¹` rows (up to 6 entries), one per coordinate of v.
    pub d_inv: Vec<[f64; 6]>,
    /// `u = τ − Sᵀ p^A`, per coordinate of v.
    pub u: Vec<f64>,
    /// Joint motion subspace columns in the world frame, per coordinate of v.
    pub s_world: Vec<Motion>,
    /// `Ṡ_k = V_i × S_k` (world frame) per coordinate, for the Coriolis matrix.
    pub(crate) s_dot: Vec<Motion>,
    /// The Coriolis matrix's `B_i` (and their subtree sums), per body, world frame.
    pub coriolis_b: Vec<crate::algorithms::coriolis::CoriolisBlock>,
    /// CRBA's columns `F = I^c S` in structure-of-arrays form (6 × nv: rows n₀ n₁ n₂ f₀ f₁ f₂).
    pub fcols: Vec<f64>,
    /// Bodies supporting a frame, root first (scratch of frame placements and Jacobians, capacity
    /// n_bodies).
    pub chain: Vec<usize>,
    /// Scratch vector (nv).
    pub tmp_v: Vec<f64>,
    /// `∂τ/∂q` of inverse dynamics (nv × nv, row-major; row: τ coordinate, column: tangent
    /// coordinate of q), written by [`crate::rnea_derivatives()`].
    pub dtau_dq: Vec<f64>,
    /// `∂τ/∂v` of inverse dynamics (nv × nv, row-major), written by [`crate::rnea_derivatives()`].
    pub dtau_dv: Vec<f64>,
    /// `∂q̈/∂q` of forward dynamics (nv × nv, row-major), written by [`crate::aba_derivatives()`].
    pub ddq_dq: Vec<f64>,
    /// `∂q̈/∂v` of forward dynamics (nv × nv, row-major), written by [`crate::aba_derivatives()`].
    pub ddq_dv: Vec<f64>,
    /// `A = ∂x⁺/∂x` of one integrator step, x = (q, v) in the tangent space (2nv × 2nv, row-major),
    /// written by [`crate::linearize_step()`] (allocated by its first call).
    pub step_a: Vec<f64>,
    /// `B = ∂x⁺/∂τ` of one integrator step (2nv × nv, row-major), written by
    /// [`crate::linearize_step()`] (allocated with `step_a`).
    pub step_b: Vec<f64>,
    /// Scratch of the RNEA derivatives.
    pub(crate) deriv: crate::derivatives::rnea_derivatives::DerivativeWork,
    /// The LTDL factors of M on the packed λ chains (written by `forward_dynamics_crba` and
    /// `inverse_mass_matrix`; `ltdl` holds them in the dense layout).
    pub(crate) factors: crate::algorithms::forward_dynamics::LtdlFactors,
    /// Scratch of M⁻¹ from the factors.
    pub(crate) minv_work: crate::algorithms::minv::MinvWork,
    /// Scratch of the products with M⁻¹ in `aba_derivatives`: (row, coefficients) of a column.
    pub(crate) deriv_rows: Vec<(usize, f64, f64)>,
    /// Scratch of single steps and their linearisation (allocated by the first call).
    pub(crate) step_work: Option<Box<crate::derivatives::linearize::StepWork>>,
}

impl Data {
    /// Runs `f` with the buffers that `pick` names taken out of `self` (so that `f` may use the
    /// rest of the workspace while writing into them), then puts them back, whatever `f` returns.
    pub(crate) fn with_buffers<const K: usize, R>(&mut self, pick: fn(&mut Data) -> [&mut Vec<f64>; K], f: impl FnOnce(&mut Data, &mut [Vec<f64>; K]) -> R) -> R {
        let mut bufs = pick(self).map(std::mem::take);
        let r = f(self, &mut bufs);
        for (slot, b) in pick(self).into_iter().zip(bufs) {
            *slot = b;
        }
        r
    }
    /// `X_up[i]`, body i's placement in its parent at q (nq, unchecked), into `self.x_up[i]` and
    /// returned; a revolute joint's sin and cos come from the last [`crate::simd::trig`] pass over the
    /// same q (`sin_q`, `cos_q`). Always inlined, for the recursions' loops.
    #[inline(always)]
    pub(crate) fn set_x_up(&mut self, model: &Model, i: usize, q: &[f64]) -> Transform {
        let j = &model.joints[i];
        let sc = (self.sin_q[j.idx_q], self.cos_q[j.idx_q]);
        j.model.child_placement_into(&j.placement, &q[j.idx_q..j.idx_q + j.nq()], sc, &mut self.x_up[i])
    }
    /// Allocates a workspace for `model`.
    pub fn new(model: &Model) -> Data {
        let nb = model.n_bodies();
        let nv = model.nv;
        Data {
            x_up: vec![Transform::IDENTITY; nb],
            o_m: vec![Transform::IDENTITY; nb],
            sin_q: vec![0.0; model.nq],
            cos_q: vec![1.0; model.nq],
            o_mf: vec![Transform::IDENTITY; model.frames.len()],
            v: vec![Motion::ZERO; nb],
            a: vec![Motion::ZERO; nb],
            f: vec![Force::ZERO; nb],
            tau: vec![0.0; nv],
            ddq: vec![0.0; nv],
            ycrb: vec![Inertia::ZERO; nb],
            m: vec![0.0; nv * nv],
            minv: vec![0.0; nv * nv],
            ltdl: vec![0.0; nv * nv],
            c: vec![0.0; nv * nv],
            j: vec![0.0; 6 * nv],
            dv_dq: vec![0.0; 6 * nv],
            ia: vec![SymSpatial::ZERO; nb],
            pa: vec![Force::ZERO; nb],
            u_cols: vec![Force::ZERO; nv],
            d_inv: vec![[0.0; 6]; nv],
            u: vec![0.0; nv],
            s_world: vec![Motion::ZERO; nv],
            s_dot: vec![Motion::ZERO; nv],
            coriolis_b: vec![crate::algorithms::coriolis::CoriolisBlock::ZERO; nb],
            fcols: vec![0.0; 6 * nv],
            chain: Vec::with_capacity(nb),
            tmp_v: vec![0.0; nv],
            dtau_dq: vec![0.0; nv * nv],
            dtau_dv: vec![0.0; nv * nv],
            ddq_dq: vec![0.0; nv * nv],
            ddq_dv: vec![0.0; nv * nv],
            step_a: Vec::new(),
            step_b: Vec::new(),
            deriv: crate::derivatives::rnea_derivatives::DerivativeWork::new(model),
            minv_work: crate::algorithms::minv::MinvWork::new(model),
            deriv_rows: Vec::with_capacity(model.nv),
            factors: crate::algorithms::forward_dynamics::LtdlFactors::new(model),
            step_work: None,
        }
    }
}
