//! Coriolis matrix `C(q, v)` with `C v = c̃ − g` and `Ṁ − 2C` skew-symmetric (the Christoffel-
//! consistent factorisation).
//!
//! With world-frame Jacobians, `C = Σ_i J_iᵀ (I_i J̇_i + B_i J_i)` where
//! `B_i = ½[(V_i×*) I_i + (I_i V_i)×̄* − I_i (V_i×)]` (Echeandia & Wensing, 2021) and
//! `(f ×̄*) m = m ×* f`. Since `I (V×) = −((V×*) I)ᵀ`, `B = ½[X + Xᵀ + (I V)×̄*]` with
//! `X = (V×*) I`, whose only non-zero blocks are 3×3 ([`CoriolisBlock`]).
//! Forward pass: world inertias `I_i`, `B_i`, axes `S_k` and `Ṡ_k = V_i × S_k`.
//! Backward pass: composite sums `I^c`, `B^c` over subtrees. Then for coordinate k (joint of body
//! i) and every ancestor-or-self coordinate l: `C_kl = (I^c_i S_k)·Ṡ_l + (B^cᵀ_i S_k)·S_l`, and
//! for strict ancestors `C_lk = S_l·(I^c_i Ṡ_k + B^c_i S_k)`: three 6-vectors per coordinate, two
//! dot products per pair.

use crate::model::data::Data;
use crate::error::{finite_result, Result};
use crate::algorithms::jacobian::world_axes;
use crate::algorithms::kinematics::forward_kinematics_unchecked;
use crate::model::{Model, NO_PARENT};
use crate::spatial::{Force, Inertia, Mat3, Mat6, Motion, Vec3};

/// The block `B = ½[(V×*) I + (I V)×̄* − I (V×)]` of a rigid body of inertia I moving with twist
/// V (both in one frame), or a sum of such blocks, stored in its exact structure
/// `B = [[A, 0], [−[f]×, 0]]`: with `I V = [n; f]`, `I = [[I_o, [h]×], [[h]×ᵀ, m]]`, `V = [ω; v]`,
/// the angular-linear block `½[ω × h + m v − f]×` and the linear-linear block `½ m(ω× + ω×ᵀ)`
/// vanish identically, and the linear-angular block is `−½[ω × h + m v + f]× = −[f]×`, so that
/// `A = ½([ω]× I_o − I_o [ω]× − h vᵀ − v hᵀ − [n]×) + (v·h) 1` and `f` are all there is (12
/// numbers instead of 36; the structure holds in every frame and is kept by sums).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CoriolisBlock {
    /// The angular-angular block A.
    pub a: Mat3,
    /// The linear part f of `I V`: the linear-angular block is `−[f]×`.
    pub f: Vec3,
}

impl CoriolisBlock {
    /// The zero block.
    pub const ZERO: CoriolisBlock = CoriolisBlock { a: Mat3::ZERO, f: Vec3::ZERO };

    /// B of inertia `i` moving with twist `vw` (one frame).
    #[inline]
    pub fn new(i: &Inertia, vw: &Motion) -> CoriolisBlock {
        CoriolisBlock::with_momentum(i, vw, &i.mul_motion(vw))
    }

    /// [`CoriolisBlock::new`] given the momentum `iv = I V` already computed.
    #[inline]
    pub fn with_momentum(i: &Inertia, vw: &Motion, iv: &Force) -> CoriolisBlock {
        let (w, v, h) = (vw.w, vw.v, i.h);
        // P = [ω]× I_o, column by column; [ω]× I_o − I_o [ω]× = P + Pᵀ (I_o symmetric)
        let pc = [w.cross(&i.i_o.col(0)), w.cross(&i.i_o.col(1)), w.cross(&i.i_o.col(2))];
        let p = |r: usize, c: usize| pc[c][r];
        let vh = v.dot(&h);
        let nx = iv.n.skew();
        let mut a = [[0.0; 3]; 3];
        for r in 0..3 {
            for c in 0..3 {
                let diag = if r == c { vh } else { 0.0 };
                a[r][c] = 0.5 * ((p(r, c) + p(c, r)) - (h[r] * v[c] + v[r] * h[c]) - nx.0[r][c]) + diag;
            }
        }
        CoriolisBlock { a: Mat3(a), f: iv.f }
    }

    /// `B s` for a motion s, as a force: `[A ω_s; ω_s × f]`.
    #[inline]
    pub fn mul_motion(&self, s: &Motion) -> Force {
        Force { n: self.a.mul_vec(&s.w), f: s.w.cross(&self.f) }
    }

    /// `Bᵀ s` for a motion s, as a force: `[Aᵀ ω_s + f × v_s; 0]`.
    #[inline]
    pub fn tr_mul_motion(&self, s: &Motion) -> Force {
        Force { n: self.a.tr_mul_vec(&s.w) + self.f.cross(&s.v), f: Vec3::ZERO }
    }

    /// The dense 6×6 matrix.
    pub fn matrix(&self) -> Mat6 {
        let mut m = Mat6::ZERO;
        m.set_block(0, 0, &self.a);
        m.set_block(3, 0, &(self.f.skew() * -1.0));
        m
    }
}

impl std::ops::AddAssign for CoriolisBlock {
    #[inline]
    fn add_assign(&mut self, o: CoriolisBlock) {
        self.a = self.a + o.a;
        self.f = self.f + o.f;
    }
}

/// The Coriolis matrix C(q, v) (nv × nv, row-major) into `data.c`. With mimic joints,
/// `C = Gᵀ C_tree G` at `(G q + o, G v)`, which keeps `C v = c̃ − g` and `Ṁ − 2C` skew
/// ([`crate::model::mimic`]).
pub fn coriolis_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d [f64]> {
    model.check_q(q)?;
    model.check_v("v", v)?;
    match model.coupling.as_deref() {
        None => coriolis_tree(model, data, q, v),
        Some(c) => data.on_tree(|d, t| {
            c.tree_configuration(q, &mut t.q);
            c.tree_velocity(v, &mut t.v);
            coriolis_tree(model, d, &t.q, &t.v);
            c.reduce_matrix(&d.c, &mut t.c);
        }),
    }
    finite_result("C", &data.c)
}

/// C of the tree at (q_tree, v_tree) (unchecked) into `data.c` (nv_tree²). (Inlined into both
/// paths of [`coriolis_matrix`], as it was before it had a second caller.)
#[inline(always)]
fn coriolis_tree(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) {
    let nb = model.n_bodies();
    let nv = model.nv_tree;
    forward_kinematics_unchecked(model, data, q);
    world_axes(model, data);
    // forward pass: world twists V_i (data.v), world inertias I_i (data.ycrb) and B_i (data.coriolis_b)
    data.v[0] = Motion::ZERO;
    for i in 1..nb {
        let j = &model.joints[i];
        let mut vw = data.v[model.parent[i]];
        for k in j.idx_v..j.idx_v + j.nv() {
            vw += data.s_world[k] * v[k];
        }
        data.v[i] = vw;
        data.ycrb[i] = model.inertias[i].act(&data.o_m[i]);
        data.coriolis_b[i] = CoriolisBlock::new(&data.ycrb[i], &vw);
    }
    // backward pass: composite I^c and B^c over each subtree
    for i in (1..nb).rev() {
        let p = model.parent[i];
        if p > 0 {
            let (yi, bi) = (data.ycrb[i], data.coriolis_b[i]);
            data.ycrb[p] += yi;
            data.coriolis_b[p] += bi;
        }
    }
    data.c.iter_mut().for_each(|x| *x = 0.0);
    for k in 0..nv {
        data.s_dot[k] = data.v[model.v_body[k]].cross(&data.s_world[k]);
    }
    for k in 0..nv {
        let bk = model.v_body[k];
        let (sk, sdk) = (data.s_world[k], data.s_dot[k]);
        let (ic, bc) = (&data.ycrb[bk], &data.coriolis_b[bk]);
        let fk = ic.mul_motion(&sk);
        let gk = bc.tr_mul_motion(&sk).n; // (Bᵀ S has no force part)
        let hk = ic.mul_motion(&sdk) + bc.mul_motion(&sk);
        // the diagonal, then every ancestor coordinate (λ chain)
        data.c[k * nv + k] = sdk.dot(&fk) + sk.w.dot(&gk);
        let mut l = model.parent_dof[k];
        while l != NO_PARENT {
            let (sl, sdl) = (data.s_world[l], data.s_dot[l]);
            data.c[k * nv + l] = sdl.dot(&fk) + sl.w.dot(&gk);
            data.c[l * nv + k] = sl.dot(&hk);
            l = model.parent_dof[l];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Rng;

    fn random_inertia(rng: &mut Rng) -> Inertia {
        let mass = rng.range(0.1, 5.0);
        let com = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        let (a, b, c) = (rng.range(0.01, 0.5), rng.range(0.01, 0.5), rng.range(0.01, 0.5));
        let rot = Mat3::from_rpy(rng.range(-3.0, 3.0), rng.range(-1.5, 1.5), rng.range(-3.0, 3.0));
        let ic = Mat3([[a + b, 0.0, 0.0], [0.0, b + c, 0.0], [0.0, 0.0, a + c]]).rotate(&rot);
        Inertia::from_mass_com_inertia(mass, com, ic)
    }

    #[test]
    fn coriolis_block_is_the_dense_formula() {
        let mut rng = Rng::new(3);
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let i = random_inertia(&mut rng);
            let v = Motion::from_slice(&std::array::from_fn::<f64, 6, _>(|_| rng.range(-3.0, 3.0)));
            // B = ½[(V×*) I + (I V)×̄* − I (V×)], densely
            let im = i.matrix();
            let iv = i.mul_motion(&v);
            let (x, y, z) = (Mat6::force_cross(&v).mul_mat(&im), Mat6::force_cross_bar(&iv), im.mul_mat(&Mat6::motion_cross(&v)));
            let b = CoriolisBlock::new(&i, &v);
            let got = b.matrix();
            let s = Motion::from_slice(&std::array::from_fn::<f64, 6, _>(|_| rng.range(-1.0, 1.0)));
            let (bs, bts) = (b.mul_motion(&s).to_array(), b.tr_mul_motion(&s).to_array());
            let dense = |m: &Mat6| m.mul_vec(&s.to_array());
            for r in 0..6 {
                for c in 0..6 {
                    let want = 0.5 * (x.0[r][c] + y.0[r][c] - z.0[r][c]);
                    worst = worst.max((got.0[r][c] - want).abs());
                }
                worst = worst.max((bs[r] - dense(&got)[r]).abs()).max((bts[r] - dense(&got.transpose())[r]).abs());
            }
        }
        assert!(worst < 1e-12, "worst {worst}");
    }
}
