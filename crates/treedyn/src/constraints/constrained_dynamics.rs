//! Constrained forward dynamics: the joint accelerations q̈ and constraint forces λ of
//!
//! ```text
//! M(q) q̈ + c̃(q, v) = τ + Jᵀ λ,      J q̈ + J̇ v = −kd J v − kp e
//! ```
//!
//! (the rows, frames and Baumgarte terms of [`crate::constraints`]), solved on the tree-sparse
//! factorisation of M without forming the (nv + m)² KKT matrix:
//! 1. c̃ = RNEA(q, v, 0), M by CRBA, `M = Lᵀ D L` on the tree's sparsity
//!    ([`crate::forward_dynamics_crba`]'s factors);
//! 2. the world kinematics of the bodies supporting the constraints, J and `J̇ v` (the
//!    accelerations of the constrained points at q̈ = 0);
//! 3. the Delassus matrix `G = J M⁻¹ Jᵀ = Y D⁻¹ Yᵀ` with `Y = L⁻ᵀ Jᵀ`, one sparse solve per row of
//!    J along its supporting chains;
//! 4. `q̈_free = M⁻¹ (τ − c̃)`, then `G λ = −kd J v − kp e − J̇ v − J q̈_free` by Cholesky (or the
//!    proximal iterations, [`ProximalSettings`]);
//! 5. `q̈ = q̈_free + M⁻¹ Jᵀ λ = q̈_free + L⁻¹ D⁻¹ (Y λ)`.

use crate::algorithms::forward_dynamics::factor_mass_matrix;
use crate::algorithms::rnea::rnea_pass;
use crate::algorithms::forward_dynamics::LtdlFactors;
use crate::constraints::{constraint_kinematics, constraint_rows, delassus, factor_delassus, j_times, solve_delassus, ConstraintData, ProximalSettings};
use crate::error::{finite_result, Result};
use crate::model::data::Data;
use crate::model::Model;

/// Constrained forward dynamics at q (nq), v (nv), τ (nv) under the constraints of `cd`
/// ([`ConstraintData::new`]): returns `(q̈, λ)`, q̈ (nv) into `cd.ddq()` and λ (m, stacked in
/// constraint order, world-aligned at each constrained point, the force on the robot) into
/// `cd.lambda()`. Also leaves J (`cd.jacobian()`), `J̇ v` (`cd.drift()`), the Delassus matrix
/// (`cd.delassus()`), the solver's iterations and residual (`cd.iterations()`, `cd.residual()`),
/// c̃ in `data.tau`, M in `data.m` with its factors, and the joint placements in `data.x_up`.
///
/// Errors: wrong lengths or non-finite q, v, τ (naming the argument), invalid `settings`, a
/// workspace made for another model, a singular M (naming the joint), rank-deficient
/// constraints with mu = 0 (naming the constraint, pointing to mu > 0), proximal iterations that
/// do not converge, and results that overflow.
pub fn constrained_dynamics<'c>(
    model: &Model,
    data: &mut Data,
    cd: &'c mut ConstraintData,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    settings: &ProximalSettings,
) -> Result<(&'c [f64], &'c [f64])> {
    settings.check()?;
    cd.check_model(model)?;
    model.check_dynamics_args(q, v, "tau", tau, None)?;
    constrained_dynamics_unchecked(model, data, cd, q, v, tau, settings)?;
    Ok((&cd.ddq, &cd.lambda))
}

/// [`constrained_dynamics()`] without the argument checks.
pub(crate) fn constrained_dynamics_unchecked(
    model: &Model,
    data: &mut Data,
    cd: &mut ConstraintData,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    settings: &ProximalSettings,
) -> Result<()> {
    let nv = model.nv;
    // c̃ = RNEA(q, v, 0) into data.tau, with the joint placements; M by CRBA, M = Lᵀ D L
    rnea_pass(model, data, q, Some(v), None, None, model.gravity);
    finite_result("tau", &data.tau)?;
    factor_mass_matrix(model, data)?;
    // world kinematics of the supporting bodies at q̈ = 0: J, J̇ v, J v, the Baumgarte targets
    constraint_kinematics(model, data, cd, Some(v), None);
    constraint_rows(data, cd, true);
    finite_result("J", &cd.jac)?;
    finite_result("Jdot_v", &cd.gamma)?;
    // G = J M⁻¹ Jᵀ on the factors, and its Cholesky factor
    delassus(&data.factors, cd);
    finite_result("G", &cd.g)?;
    factor_delassus(cd, settings.mu)?;
    // q̈_free = M⁻¹ (τ − c̃); G λ = target − J̇ v − J q̈_free
    for k in 0..nv {
        cd.ddq[k] = tau[k] - data.tau[k];
    }
    data.factors.solve(&mut cd.ddq);
    let mut rhs = std::mem::take(&mut cd.rhs);
    j_times(cd, &cd.ddq, &mut rhs);
    for (r, b) in rhs.iter_mut().enumerate() {
        *b = cd.target[r] - cd.gamma[r] - *b;
    }
    cd.rhs = rhs;
    solve_delassus(cd, settings, false)?;
    // q̈ = q̈_free + M⁻¹ Jᵀ λ = q̈_free + L⁻¹ D⁻¹ (Y λ), Y = L⁻ᵀ Jᵀ of the Delassus matrix
    add_minv_jt(&data.factors, cd);
    finite_result("lambda", &cd.lambda)?;
    finite_result("ddq", &cd.ddq)?;
    Ok(())
}

/// `cd.ddq += L⁻¹ D⁻¹ (Y λ)` (= M⁻¹ Jᵀ λ) with Y of [`delassus`] and the factors `f`: `Y λ` on
/// the supports, then `D⁻¹`, then `L x = z` from the root.
fn add_minv_jt(f: &LtdlFactors, cd: &mut ConstraintData) {
    let z = &mut cd.tmp_nv;
    z.fill(0.0);
    for c in 0..cd.constraints.len() {
        let (r0, rc) = (cd.row_start[c], cd.constraints[c].rows());
        let (y, l) = (&cd.ypack[cd.pack[c]..cd.pack[c + 1]], &cd.lambda[r0..r0 + rc]);
        for (p, &k) in cd.support[cd.support_start[c]..cd.support_start[c + 1]].iter().enumerate() {
            let mut s = 0.0;
            for r in 0..rc {
                s += y[p * rc + r] * l[r];
            }
            z[k] += s;
        }
    }
    for (x, d) in z.iter_mut().zip(&f.d) {
        *x /= d;
    }
    for i in 0..z.len() {
        let mut x = z[i];
        for n in f.row(i) {
            x -= f.l[n] * z[f.chain[n]];
        }
        z[i] = x;
        cd.ddq[i] += x;
    }
}
