//! Composite-Rigid-Body Algorithm: the joint-space inertia matrix `M(q)` of `τ = M(q) q̈ + c̃(q, q̇)`
//! (Featherstone, Table 6.2).
//!
//! Backward pass: composite inertias `I^c_p(i) += X_up[i]* I^c_i X_up[i]⁻¹`; for each joint i,
//! `F = I^c_i S_i`, `M_ii = S_iᵀ F`, then `F` is carried towards the root and `M_ij = S_jᵀ F` for
//! every ancestor joint j. Body-frame coordinates keep the entries of light distal bodies accurate
//! wherever the robot is in the world (a world-frame variant loses ~1e-9 relative on ill-conditioned
//! humanoids).

use crate::model::data::Data;
use crate::error::{finite_result, Result};
use crate::algorithms::kinematics::joint_placements;
use crate::model::Model;
use crate::spatial::{RotationKind, Transform};

/// Mass matrix M(q) (nv × nv, row-major, symmetric: both triangles filled) into `data.m`.
/// Also leaves the composite inertias (body frames) in `data.ycrb` and the joint placements in
/// `data.x_up`. With mimic joints, `M = Gᵀ M_tree G + diag(armature)` from the tree's CRBA at
/// `q_tree = G q + o` ([`crate::model::mimic`]).
pub fn crba<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    if let Some(c) = model.coupling.as_deref() {
        coupled_mass_matrix(model, c, data, q)?;
        return Ok(&data.m);
    }
    joint_placements(model, data, q);
    if crba_unchecked(model, data) != 0.0 {
        finite_result("M", &data.m)?;
    }
    Ok(&data.m)
}

/// The reduced M of a model with mimic joints (q checked): CRBA on the tree at `q_tree = G q + o`,
/// then `Gᵀ M_tree G + diag(armature)` into `data.m` (finite, else [`crate::Error::Overflow`]).
pub(crate) fn coupled_mass_matrix(model: &Model, c: &crate::model::mimic::Coupling, data: &mut Data, q: &[f64]) -> Result<()> {
    data.on_tree(|d, t| {
        c.tree_configuration(q, &mut t.q);
        joint_placements(model, d, &t.q);
        crba_unchecked(model, d);
        reduce_mass_matrix(model, c, &d.m, &mut t.m);
    });
    finite_result("M", &data.m).map(|_| ())
}

/// CRBA on the joint placements already in `data.x_up`, on the tree (`data.m` nv_tree², the
/// tree's armature).
///
/// The columns `F = I^c S` travel towards the root as one block per body: the coordinates of a
/// subtree are contiguous, so body i carries the columns `iv..iv + subtree_size` to its parent with
/// one transform applied to a structure-of-arrays block (`data.fcols`, six component rows), a loop
/// the compiler vectorises. The arithmetic per column is that of a column carried alone.
///
/// Returns `Σ 0·M_kc` over the entries written: 0 when all are finite, NaN when one overflowed
/// (a check on the fly, cheaper than a scan of all nv² entries).
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data) -> f64 {
    let mut check = 0.0;
    let nb = model.n_bodies();
    let nv = model.nv_tree;
    let armature = model.tree_armature();
    data.ycrb.copy_from_slice(&model.inertias);
    for i in (1..nb).rev() {
        let ji = &model.joints[i];
        let (iv, nvi) = (ji.idx_v, ji.nv());
        let end = iv + model.subtree_size[iv];
        // the joint's own columns F = I^c S
        for k in iv..iv + nvi {
            let f = match ji.model.unit_column(k - iv) {
                Some(c) => data.ycrb[i].column(c),
                None => data.ycrb[i].mul_motion(&ji.model.s_column(k - iv)),
            };
            for (r, x) in f.to_array().iter().enumerate() {
                data.fcols[r * nv + k] = *x;
            }
        }
        // rows of M: M_kc = S_kᵀ F_c for the joint's coordinates k and the subtree's columns c ≥ k
        for k in iv..iv + nvi {
            let s = ji.model.s_column(k - iv).to_array();
            let axis = ji.model.unit_column(k - iv);
            for c in k..end {
                let x = match axis {
                    Some(a) => data.fcols[a * nv + c],
                    None => {
                        let mut x = 0.0;
                        for (r, sr) in s.iter().enumerate() {
                            if *sr != 0.0 {
                                x += sr * data.fcols[r * nv + c];
                            }
                        }
                        x
                    }
                };
                data.m[k * nv + c] = x;
                data.m[c * nv + k] = x;
                check += x * 0.0;
            }
            data.m[k * nv + k] += armature[k];
        }
        let p = model.parent[i];
        if p > 0 {
            carry_block(&mut data.fcols, nv, iv, end, &data.x_up[i], ji.up_rotation);
            let yp = data.ycrb[i].act_kind_inlined(&data.x_up[i], ji.up_rotation);
            data.ycrb[p] += yp;
        }
    }
    check
}

/// `m = Gᵀ m_tree G + diag(armature)` (nv × nv) for a model with mimic joints.
pub(crate) fn reduce_mass_matrix(model: &Model, c: &crate::model::mimic::Coupling, m_tree: &[f64], m: &mut [f64]) {
    c.reduce_matrix(m_tree, m);
    let nv = model.nv;
    for k in 0..nv {
        m[k * nv + k] += model.armature[k];
    }
}

/// `F_c ← X* F_c` (the arithmetic of `Transform::act_force_kind`) for the columns `a..b` of the
/// structure-of-arrays block `fc` (rows n₀ n₁ n₂ f₀ f₁ f₂ of `nv` columns each).
fn carry_block(fc: &mut [f64], nv: usize, a: usize, b: usize, x: &Transform, kind: RotationKind) {
    let (n, f) = fc[..6 * nv].split_at_mut(3 * nv);
    let (n0, n12) = n.split_at_mut(nv);
    let (n1, n2) = n12.split_at_mut(nv);
    let (f0, f12) = f.split_at_mut(nv);
    let (f1, f2) = f12.split_at_mut(nv);
    let (n0, n1, n2, f0, f1, f2) = (&mut n0[a..b], &mut n1[a..b], &mut n2[a..b], &mut f0[a..b], &mut f1[a..b], &mut f2[a..b]);
    let m = &x.rot.0;
    let [p0, p1, p2] = x.trans.0;
    // R v with R of the given kind, the order of Mat3::mul_vec / plane_apply. Columns go four at a
    // time, then two, then one, as lanes the compiler packs into vectors: blocks are short, and a
    // loop vectorised over the whole block would leave most of them to its scalar remainder.
    macro_rules! carry {
        (|$x:ident, $y:ident, $z:ident| $rot:expr) => {{
            let len = n0.len();
            let mut c = 0;
            // columns c..c + W
            macro_rules! lanes {
                ($w:literal) => {{
                    let ld = |v: &[f64]| -> [f64; $w] { v[c..c + $w].try_into().expect("$w columns") };
                    let (fx, fy, fz, nx, ny, nz) = (ld(f0), ld(f1), ld(f2), ld(n0), ld(n1), ld(n2));
                    let mut out = [[0.0; $w]; 6];
                    for l in 0..$w {
                        let ($x, $y, $z) = (fx[l], fy[l], fz[l]);
                        let (g0, g1, g2) = $rot;
                        let ($x, $y, $z) = (nx[l], ny[l], nz[l]);
                        let (r0, r1, r2) = $rot;
                        out[0][l] = r0 + (p1 * g2 - p2 * g1);
                        out[1][l] = r1 + (p2 * g0 - p0 * g2);
                        out[2][l] = r2 + (p0 * g1 - p1 * g0);
                        (out[3][l], out[4][l], out[5][l]) = (g0, g1, g2);
                    }
                    for (dst, o) in [&mut *n0, &mut *n1, &mut *n2, &mut *f0, &mut *f1, &mut *f2].into_iter().zip(&out) {
                        dst[c..c + $w].copy_from_slice(o);
                    }
                }};
            }
            while c + 4 <= len {
                lanes!(4);
                c += 4;
            }
            if c + 2 <= len {
                lanes!(2);
                c += 2;
            }
            if c < len {
                lanes!(1);
            }
        }};
    }
    match kind {
        RotationKind::General => carry!(|x, y, z| (
            m[0][0] * x + m[0][1] * y + m[0][2] * z,
            m[1][0] * x + m[1][1] * y + m[1][2] * z,
            m[2][0] * x + m[2][1] * y + m[2][2] * z
        )),
        RotationKind::Identity => carry!(|x, y, z| (x, y, z)),
        RotationKind::AboutX => {
            let (cs, sn) = (m[1][1], m[2][1]);
            carry!(|x, y, z| (x, cs * y - sn * z, sn * y + cs * z))
        }
        RotationKind::AboutY => {
            let (cs, sn) = (m[2][2], m[0][2]);
            carry!(|x, y, z| (sn * z + cs * x, y, cs * z - sn * x))
        }
        RotationKind::AboutZ => {
            let (cs, sn) = (m[0][0], m[1][0]);
            carry!(|x, y, z| (cs * x - sn * y, sn * x + cs * y, z))
        }
    }
}
