//! Impulse dynamics: the velocity just after an impact that makes the constraints hold,
//!
//! ```text
//! M(q) (v⁺ − v⁻) = Jᵀ P,      J v⁺ = −r J v⁻
//! ```
//!
//! with the restitution coefficient r (0: a plastic impact, the constrained points stop; 1: their
//! velocities are reversed, kinetic energy kept). P (m) is the impulse the environment applies
//! on the robot, in the frames of λ ([`crate::constraints`]). Solved as the dynamics are: M and
//! its tree-sparse factors `M = Lᵀ D L`, J, the Delassus matrix `G = J M⁻¹ Jᵀ`, then
//! `G P = −(1 + r) J v⁻` and `v⁺ = v⁻ + M⁻¹ Jᵀ P`. Baumgarte gains play no part.

use crate::algorithms::forward_dynamics::factor_mass_matrix;
use crate::algorithms::kinematics::joint_placements;
use crate::constraints::{constraint_kinematics, constraint_rows, delassus, factor_delassus, j_times, jt_times, solve_delassus, ConstraintData, ProximalSettings};
use crate::error::{finite_result, Error, Result};
use crate::model::data::Data;
use crate::model::Model;

/// Impulse dynamics at q (nq) and the velocity v⁻ (nv) before the impact, with the restitution
/// coefficient `restitution` in [0, 1]: returns `(v⁺, P)`, v⁺ (nv) into `cd.v_plus()` and the
/// impulse P (m) into `cd.impulse()`. Also leaves J in `cd.jacobian()`, the solver's iterations
/// and residual (`‖J v⁺ + r J v⁻‖∞`, up to rounding) in `cd.iterations()`, `cd.residual()`, M in
/// `data.m` with its factors, and the joint placements in `data.x_up`. Errors as
/// [`crate::constraints::constrained_dynamics::constrained_dynamics`], and on a restitution outside [0, 1].
pub fn impulse_dynamics<'c>(
    model: &Model,
    data: &mut Data,
    cd: &'c mut ConstraintData,
    q: &[f64],
    v_minus: &[f64],
    restitution: f64,
    settings: &ProximalSettings,
) -> Result<(&'c [f64], &'c [f64])> {
    settings.check()?;
    cd.check_model(model)?;
    model.check_q(q)?;
    model.check_v("v_minus", v_minus)?;
    if !(0.0..=1.0).contains(&restitution) {
        return Err(Error::InvalidArgument { argument: "restitution".into(), message: format!("must be in [0, 1], got {restitution}") });
    }
    let nv = model.nv;
    // M by CRBA on the joint placements, M = Lᵀ D L; J and J v⁻
    joint_placements(model, data, q);
    factor_mass_matrix(model, data)?;
    constraint_kinematics(model, data, cd, None, None);
    constraint_rows(data, cd, false);
    finite_result("J", &cd.jac)?;
    let mut vel = std::mem::take(&mut cd.vel);
    j_times(cd, v_minus, &mut vel);
    cd.vel = vel;
    delassus(&data.factors, cd);
    finite_result("G", &cd.g)?;
    factor_delassus(cd, settings.mu)?;
    // G P = −(1 + r) J v⁻
    for r in 0..cd.rows() {
        cd.rhs[r] = -(1.0 + restitution) * cd.vel[r];
    }
    solve_delassus(cd, settings, true)?;
    // v⁺ = v⁻ + M⁻¹ Jᵀ P
    let p = std::mem::take(&mut cd.impulse);
    jt_times(cd, &p);
    cd.impulse = p;
    data.factors.solve(&mut cd.tmp_nv);
    for k in 0..nv {
        cd.v_plus[k] = v_minus[k] + cd.tmp_nv[k];
    }
    finite_result("impulse", &cd.impulse)?;
    finite_result("v_plus", &cd.v_plus)?;
    Ok((&cd.v_plus, &cd.impulse))
}
