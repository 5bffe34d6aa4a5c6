//! Derivatives of the centroidal momentum `h_G = A_G(q) q̇`: `∂h_G/∂q` along `integrate(q, δ)` and
//! `∂h_G/∂q̇ = A_G`.
//!
//! Moving coordinate k of joint i by δ moves the subtree of i rigidly by the world twist `S⁰_k δ`:
//! its world inertias turn (`δ⁰I = S⁰_k ×* ⁰I − ⁰I S⁰_k ×`) and so do the world axes of its
//! joints, i included (`δS⁰ = S⁰_k × S⁰`), while the joints above stay. Summed over the subtree,
//! with `H_i` its momentum and `Y_i` its inertia about the world origin and `⁰V_λ(i)` the
//! velocity of i's parent, the momentum about the world origin changes by
//! `∂H/∂q_k = S⁰_k ×* H_i + Y_i (⁰V_λ(i) × S⁰_k)`; the CoM moves by `∂c/∂q_k = f_k / m` (`f_k` the
//! linear part of `Y_i S⁰_k`), so about the CoM `∂n_G/∂q_k = ∂n/∂q_k − c × ∂f/∂q_k − ∂c/∂q_k × p`
//! (p the linear momentum). One forward and one backward pass, O(n).

use crate::algorithms::centroidal::{centroidal_pass, Want};
use crate::error::{finite_result, Result};
use crate::model::data::Data;
use crate::model::Model;

/// `(∂h_G/∂q, ∂h_G/∂q̇ = A_G)`, each 6 × nv (row-major, rows [angular; linear] about the CoM of
/// the moving bodies, world axes), of the centroidal momentum at (q (nq), q̇ (nv)), into
/// `data.centroidal.dhg_dq` and `data.centroidal.ag`. `∂/∂q` is along the tangent perturbation of
/// `integrate(q, δ)`. Also writes `h_G`, the mass, the CoM and its velocity and the locked inertia.
/// With mimic joints, `(∂h_G/∂q_tree) G` and `A_tree G` at `(G q + o, G q̇)`.
pub fn centroidal_momentum_derivatives<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<(&'d [f64], &'d [f64])> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    centroidal_pass(model, data, q, Some(v), Want::MomentumDerivatives);
    finite_result("A_G", &data.centroidal.ag)?;
    finite_result("dh_G/dq", &data.centroidal.dhg_dq)?;
    Ok((&data.centroidal.dhg_dq, &data.centroidal.ag))
}
