//! The preallocated workspace of the algorithms. One `Data` per thread; no algorithm allocates.

use crate::model::Model;
use crate::spatial::{Force, Inertia, Motion, SymSpatial, Transform};

/// Workspace and results of the algorithms, sized for one [`Model`]. Each algorithm documents which
/// fields it writes; results stay there until the next call that writes them. Results (τ, q̈, M,
/// M⁻¹, C, J, the derivatives) are in the model's coordinates (nv); the per-coordinate scratch of
/// the recursions is in the tree's (`nv_tree`, see [`crate::model::mimic`]).
#[derive(Clone, Debug)]
pub struct Data {
    /// `X_up[i]`: placement of body i in its parent (`parent_M_i`), per body.
    pub x_up: Vec<Transform>,
    /// Placement of each body in the world (`world_M_i`), per body.
    pub o_m: Vec<Transform>,
    /// `sin q_i` (nq_tree) of the revolute joints' coordinates i of q_tree, taken in one pass
    /// before the joint placements ([`crate::simd::trig`]); other entries unspecified.
    pub sin_q: Vec<f64>,
    /// `cos q_i` (nq_tree), as `sin_q`.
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
    /// caller that writes into this buffer must put those zeros back (or use a copy). (For a model
    /// with mimic joints every entry is written.)
    pub m: Vec<f64>,
    /// Inverse of M (nv × nv, row-major).
    pub minv: Vec<f64>,
    /// LTDL factors of M = Lᵀ D L (nv × nv, row-major: D on the diagonal, L below it on the tree
    /// pattern). For a model with mimic joints, the dense Cholesky factor of M = L Lᵀ instead (L
    /// on and below the diagonal; see [`crate::model::mimic`]).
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
    /// `U = I^A S`, one column per coordinate of v_tree.
    pub u_cols: Vec<Force>,
    /// `D⁻¹` rows (up to 6 entries), one per coordinate of v_tree.
    pub d_inv: Vec<[f64; 6]>,
    /// `u = τ − Sᵀ p^A`, per coordinate of v_tree.
    pub u: Vec<f64>,
    /// Joint motion subspace columns in the world frame, per coordinate of v_tree.
    pub s_world: Vec<Motion>,
    /// `Ṡ_k = V_i × S_k` (world frame) per coordinate, for the Coriolis matrix.
    pub(crate) s_dot: Vec<Motion>,
    /// The Coriolis matrix's `B_i` (and their subtree sums), per body, world frame.
    pub coriolis_b: Vec<crate::algorithms::coriolis::CoriolisBlock>,
    /// CRBA's columns `F = I^c S` in structure-of-arrays form (6 × nv_tree: rows n₀ n₁ n₂ f₀ f₁ f₂).
    pub fcols: Vec<f64>,
    /// Bodies supporting a frame, root first (scratch of frame placements and Jacobians, capacity
    /// n_bodies).
    pub chain: Vec<usize>,
    /// Scratch vector (nv_tree).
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
    /// The joint-torque regressor Y (nv × 10·(n_bodies − 1), row-major), written by
    /// [`crate::torque_regressor()`] (allocated by its first call). Its structural zeros (a
    /// coordinate and a body off its subtree) are set at allocation and not written again (see
    /// `m`).
    pub regressor: Vec<f64>,
    /// The tree's regressor of a model with mimic joints (nv_tree × 10·(n_bodies − 1); allocated
    /// by the first call).
    pub(crate) regressor_tree: Vec<f64>,
    /// The kinetic-energy regressor (10·(n_bodies − 1)), written by
    /// [`crate::kinetic_energy_regressor()`] (allocated by its first call).
    pub kinetic_regressor: Vec<f64>,
    /// The potential-energy regressor (10·(n_bodies − 1)), written by
    /// [`crate::potential_energy_regressor()`] (allocated by its first call).
    pub potential_regressor: Vec<f64>,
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
    /// The centroidal quantities (CoM Jacobian, `A_G`, `h_G`, `Ȧ_G`, the locked inertia, `∂h_G/∂q`),
    /// written by [`crate::algorithms::centroidal`] and [`crate::centroidal_momentum_derivatives()`].
    pub centroidal: crate::algorithms::centroidal::Centroidal,
    /// For a model with mimic joints: the tree's arguments and results (see [`TreeData`]); `None`
    /// otherwise.
    pub(crate) tree: Option<Box<TreeData>>,
}

/// The tree's side of a model with mimic joints ([`crate::model::mimic`]): the arguments mapped
/// to the tree (`q_tree = G q + o`, `v_tree = G v`, `a_tree = G a`) and tree-sized twins of the
/// result buffers that the recursions write (τ, M, C, J, ∂V/∂q, ∂τ/∂q, ∂τ/∂v). During a pass on
/// the tree ([`Data::on_tree`]) the twins and `Data`'s buffers trade places, so that the recursions
/// write tree-sized results where they always do, and the reduction writes the model's results
/// into the buffers that go back into `Data`.
#[derive(Clone, Debug)]
pub(crate) struct TreeData {
    /// `q_tree` (nq_tree).
    pub q: Vec<f64>,
    /// `v_tree` (nv_tree).
    pub v: Vec<f64>,
    /// `a_tree` (nv_tree), or `q̈_tree`.
    pub a: Vec<f64>,
    /// τ (nv_tree; nv while on the tree).
    pub tau: Vec<f64>,
    /// M (nv_tree², with the tree's structural zeros; nv² while on the tree).
    pub m: Vec<f64>,
    /// C (nv_tree²; nv² while on the tree).
    pub c: Vec<f64>,
    /// J (6 × nv_tree; 6 × nv while on the tree).
    pub j: Vec<f64>,
    /// ∂V/∂q (6 × nv_tree; 6 × nv while on the tree).
    pub dv_dq: Vec<f64>,
    /// ∂τ/∂q of the tree (nv_tree², always the tree's).
    pub dtau_dq: Vec<f64>,
    /// ∂τ/∂v of the tree (nv_tree², always the tree's).
    pub dtau_dv: Vec<f64>,
}

impl TreeData {
    fn new(model: &Model) -> TreeData {
        let (nq, nv) = (model.nq_tree, model.nv_tree);
        TreeData {
            q: vec![0.0; nq],
            v: vec![0.0; nv],
            a: vec![0.0; nv],
            tau: vec![0.0; nv],
            m: vec![0.0; nv * nv],
            c: vec![0.0; nv * nv],
            j: vec![0.0; 6 * nv],
            dv_dq: vec![0.0; 6 * nv],
            dtau_dq: vec![0.0; nv * nv],
            dtau_dv: vec![0.0; nv * nv],
        }
    }
    fn trade(&mut self, d: &mut Data) {
        std::mem::swap(&mut self.tau, &mut d.tau);
        std::mem::swap(&mut self.m, &mut d.m);
        std::mem::swap(&mut self.c, &mut d.c);
        std::mem::swap(&mut self.j, &mut d.j);
        std::mem::swap(&mut self.dv_dq, &mut d.dv_dq);
    }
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
        j.model.child_placement_into(&j.placement, &model.revolute_terms[i], &q[j.idx_q..j.idx_q + j.nq()], sc, &mut self.x_up[i])
    }
    /// Runs `f` on the tree of a model with mimic joints: while it runs, `Data`'s τ, M, C, J and
    /// ∂V/∂q buffers are the tree-sized twins (which the recursions write), and the [`TreeData`]
    /// given to `f` holds the model's (nv-sized) ones, into which `f` writes the reduced results;
    /// they are traded back afterwards, whatever `f` returns. Panics when `self` was not made for a
    /// model with mimic joints (a `Data` serves the model it was made for).
    pub(crate) fn on_tree<R>(&mut self, f: impl FnOnce(&mut Data, &mut TreeData) -> R) -> R {
        let mut t = self.tree.take().expect("a Data made for this model (with mimic joints)");
        t.trade(self);
        let r = f(self, &mut t);
        t.trade(self);
        self.tree = Some(t);
        r
    }
    /// Allocates a workspace for `model`.
    pub fn new(model: &Model) -> Data {
        let nb = model.n_bodies();
        let nv = model.nv;
        let nvt = model.nv_tree;
        Data {
            x_up: vec![Transform::IDENTITY; nb],
            o_m: vec![Transform::IDENTITY; nb],
            sin_q: vec![0.0; model.nq_tree],
            cos_q: vec![1.0; model.nq_tree],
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
            u_cols: vec![Force::ZERO; nvt],
            d_inv: vec![[0.0; 6]; nvt],
            u: vec![0.0; nvt],
            s_world: vec![Motion::ZERO; nvt],
            s_dot: vec![Motion::ZERO; nvt],
            coriolis_b: vec![crate::algorithms::coriolis::CoriolisBlock::ZERO; nb],
            fcols: vec![0.0; 6 * nvt],
            chain: Vec::with_capacity(nb),
            tmp_v: vec![0.0; nvt],
            dtau_dq: vec![0.0; nv * nv],
            dtau_dv: vec![0.0; nv * nv],
            ddq_dq: vec![0.0; nv * nv],
            ddq_dv: vec![0.0; nv * nv],
            step_a: Vec::new(),
            step_b: Vec::new(),
            regressor: Vec::new(),
            regressor_tree: Vec::new(),
            kinetic_regressor: Vec::new(),
            potential_regressor: Vec::new(),
            deriv: crate::derivatives::rnea_derivatives::DerivativeWork::new(model),
            minv_work: crate::algorithms::minv::MinvWork::new(model),
            deriv_rows: Vec::with_capacity(model.nv_tree),
            factors: crate::algorithms::forward_dynamics::LtdlFactors::new(model),
            step_work: None,
            centroidal: crate::algorithms::centroidal::Centroidal::new(model),
            tree: model.coupling.as_ref().map(|_| Box::new(TreeData::new(model))),
        }
    }
}
