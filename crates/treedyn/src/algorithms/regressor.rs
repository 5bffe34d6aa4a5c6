//! The joint-torque regressor: inverse dynamics is linear in the inertial parameters,
//! `τ = Y(q, v, a) π + armature · a`.
//!
//! Each moving body i has ten parameters `π_i = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz,
//! I_yz, I_zz]` (mass, first moment of mass, rotational inertia about the body frame's origin, in
//! the body frame: [`crate::Inertia::to_parameters`]); π stacks them in body order (bodies
//! 1..n_bodies), so Y is nv × 10·(n_bodies − 1) with one block of ten columns per body.
//!
//! Forward pass (RNEA's): body velocities `V_i = X_up[i]⁻¹ V_p(i) + S_i q̇_i` and accelerations
//! `A_i = X_up[i]⁻¹ A_p(i) + S_i q̈_i + V_i × S_i q̇_i` with `A_0 = −g`.
//! Body regressor: the body wrench `F_i = I_i A_i + V_i ×* I_i V_i` is linear in π_i,
//! `F_i = Y_b(V_i, A_i) π_i` (6 × 10, below).
//! Backward pass: the wrench of body i reaches every joint j on its path to the root as
//! `jX_i* F_i`, so the rows of joint j in body i's block are `S_jᵀ jX_i* Y_b`, taken as
//! `(0X_j S_j)ᵀ (0X_i* Y_b)` in the world frame (each body's ten columns moved once, each
//! coordinate's column once, then a 6-vector dot product per entry).
//!
//! The armature (rotor inertia, a joint property, not a body's) is not in π: `Y π = τ −
//! armature · a`, equal to [`crate::rnea()`] when the armature is zero. External wrenches have no
//! part in it. With mimic joints, `Y = Gᵀ Y_tree` on the tree at `(G q + o, G v, G a)`
//! ([`crate::model::mimic`]).

use crate::error::{finite_result, Result};
use crate::model::data::Data;
use crate::model::Model;
use crate::spatial::{Motion, Vec3};
#[cfg(test)]
use crate::spatial::Force;

/// Number of inertial parameters per moving body.
pub const PARAMETERS_PER_BODY: usize = 10;

/// The joint-torque regressor Y (nv × 10·(n_bodies − 1), row-major) at q (nq), v (nv), a (nv):
/// `Y π = rnea(q, v, a) − armature · a` for π = [`Model::inertial_parameters`]. Result in
/// `data.regressor` (allocated by the first call); leaves body velocities and accelerations
/// (gravity included) in `data.v`, `data.a`, the world placements in `data.o_m` and the motion
/// subspace columns in the world frame in `data.s_world` (the tree's for a model with mimic
/// joints). The entries
/// of a coordinate and a body it does not carry (a body off the coordinate's subtree) are
/// structurally zero: set when the buffer is allocated and not written again, so a caller that
/// writes into `data.regressor` must put those zeros back (as for `data.m`).
pub fn torque_regressor<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64], a: &[f64]) -> Result<&'d [f64]> {
    model.check_dynamics_args(q, v, "a", a, None)?;
    let cols = PARAMETERS_PER_BODY * (model.n_bodies() - 1);
    if data.regressor.len() != model.nv * cols {
        data.regressor = vec![0.0; model.nv * cols];
    }
    match model.coupling.as_deref() {
        None => {
            let mut y = std::mem::take(&mut data.regressor);
            let finite = regressor_pass(model, data, q, v, a, &mut y);
            data.regressor = y;
            if finite {
                // every entry written is finite and the others are zeros: no scan of the whole
                // matrix (8 % of the time on solo12)
                return Ok(&data.regressor);
            }
        }
        Some(c) => {
            let mut yt = std::mem::take(&mut data.regressor_tree);
            if yt.len() != model.nv_tree * cols {
                yt = vec![0.0; model.nv_tree * cols];
            }
            data.on_tree(|d, t| {
                c.tree_configuration(q, &mut t.q);
                c.tree_velocity(v, &mut t.v);
                c.tree_velocity(a, &mut t.a);
                regressor_pass(model, d, &t.q, &t.v, &t.a, &mut yt);
            });
            // Y = Gᵀ Y_tree: row t of the tree's goes, scaled, to the row of the coordinate it follows
            let y = &mut data.regressor;
            y.fill(0.0);
            for (t, row) in yt.chunks_exact(cols).enumerate() {
                let (r, g) = (c.v_source[t], c.v_scale[t]);
                for (o, x) in y[r * cols..(r + 1) * cols].iter_mut().zip(row) {
                    *o += g * x;
                }
            }
            data.regressor_tree = yt;
        }
    }
    finite_result("regressor", &data.regressor)
}

/// The ten columns of the body regressor `Y_b(V, A)` (`F = I A + V ×* I V = Y_b π_b`), as forces.
/// With `V = [ω; v]`, `A = [ω̇; a]` and `α = a + ω × v` (the origin's classical acceleration):
/// mass `[0; α]`; first moment h (column k: `e_k`) `[e_k × α; ω̇ × e_k + ω × (ω × e_k)]`;
/// rotational inertia `[L(ω̇) + ω × L(ω); 0]` with `I x = L(x) [I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`.
/// (The passes use [`WorldBodyRegressor`]; this form is its reference in the tests.)
#[cfg(test)]
fn body_regressor(vel: &Motion, acc: &Motion) -> [Force; PARAMETERS_PER_BODY] {
    let (w, dw) = (vel.w, acc.w);
    let alpha = acc.v + w.cross(&vel.v);
    let e = [Vec3([1.0, 0.0, 0.0]), Vec3([0.0, 1.0, 0.0]), Vec3([0.0, 0.0, 1.0])];
    let h = |k: usize| Force { n: e[k].cross(&alpha), f: dw.cross(&e[k]) + w.cross(&w.cross(&e[k])) };
    // I x for the unit entries of the symmetric I (order xx, xy, yy, xz, yz, zz)
    let l = |x: &Vec3, k: usize| -> Vec3 {
        let x = x.0;
        Vec3(match k {
            0 => [x[0], 0.0, 0.0],
            1 => [x[1], x[0], 0.0],
            2 => [0.0, x[1], 0.0],
            3 => [x[2], 0.0, x[0]],
            4 => [0.0, x[2], x[1]],
            _ => [0.0, 0.0, x[2]],
        })
    };
    let rot = |k: usize| Force { n: l(&dw, k) + w.cross(&l(&w, k)), f: Vec3::ZERO };
    [Force { n: Vec3::ZERO, f: alpha }, h(0), h(1), h(2), rot(0), rot(1), rot(2), rot(3), rot(4), rot(5)]
}

/// The body regressor `Y_b(V, A)` (`F = I A + V ×* I V = Y_b π_b`) moved to the world frame, `0X_i* Y_b`, computed there from the world
/// vectors `Rω`, `Rω̇`, `Rα` and the body's axes `r_k` (the columns of R) rather than by ten
/// force transforms, with its zeros kept out of the arithmetic (a product with a literal 0.0 is
/// not folded away by the compiler): mass `[p × Rα; Rα]`; first moment
/// `[r_k × Rα + p × f_k; f_k]`, `f_k = Rω̇ × r_k + Rω × (Rω × r_k)`; rotational inertia
/// `[R L(ω̇) + Rω × R L(ω); 0]` with `R L(x)` a sum of one or two `x_a r_b`.
struct WorldBodyRegressor {
    /// Moments of the mass and first-moment columns about the world origin, by coordinate (x, y,
    /// z) then column: each row entry is a short sum of products over columns (vectorised).
    n: [[f64; 4]; 3],
    /// Their forces.
    f: [[f64; 4]; 3],
    /// Moments of the six rotational-inertia columns (their forces are zero).
    n_rot: [[f64; 6]; 3],
}

impl WorldBodyRegressor {
    #[inline(always)]
    fn new(vel: &Motion, acc: &Motion, o: &crate::spatial::Transform) -> WorldBodyRegressor {
        let (r, p) = (&o.rot, o.trans);
        let (w, dw) = (r.mul_vec(&vel.w), r.mul_vec(&acc.w));
        let alpha = r.mul_vec(&(acc.v + vel.w.cross(&vel.v)));
        let (r0, r1, r2) = (r.col(0), r.col(1), r.col(2));
        let h = |rk: Vec3| {
            let f = dw.cross(&rk) + w.cross(&w.cross(&rk));
            (rk.cross(&alpha) + p.cross(&f), f)
        };
        let (h0, h1, h2) = (h(r0), h(r1), h(r2));
        let n = [p.cross(&alpha), h0.0, h1.0, h2.0];
        let f = [alpha, h0.1, h1.1, h2.1];
        // R L(x) for the entries xx, xy, yy, xz, yz, zz of I (x in body coordinates)
        let rl = |x: &[f64; 3]| -> [Vec3; 6] {
            [r0 * x[0], r0 * x[1] + r1 * x[0], r1 * x[1], r0 * x[2] + r2 * x[0], r1 * x[2] + r2 * x[1], r2 * x[2]]
        };
        let (ld, lw) = (rl(&acc.w.0), rl(&vel.w.0));
        let n_rot: [Vec3; 6] = std::array::from_fn(|k| ld[k] + w.cross(&lw[k]));
        WorldBodyRegressor {
            n: std::array::from_fn(|d| std::array::from_fn(|c| n[c][d])),
            f: std::array::from_fn(|d| std::array::from_fn(|c| f[c][d])),
            n_rot: std::array::from_fn(|d| std::array::from_fn(|c| n_rot[c][d])),
        }
    }
    /// The ten entries `sᵀ (0X_i* Y_b)` of a world motion-subspace column s into `row`.
    #[inline(always)]
    fn row(&self, s: &Motion, row: &mut [f64; PARAMETERS_PER_BODY]) {
        let (w, v) = (&s.w.0, &s.v.0);
        let (n, f, nr) = (&self.n, &self.f, &self.n_rot);
        for c in 0..4 {
            row[c] = w[0] * n[0][c] + w[1] * n[1][c] + w[2] * n[2][c] + v[0] * f[0][c] + v[1] * f[1][c] + v[2] * f[2][c];
        }
        for c in 0..6 {
            row[4 + c] = w[0] * nr[0][c] + w[1] * nr[1][c] + w[2] * nr[2][c];
        }
    }
}

/// The passes on the tree (q: nq_tree, v and a: nv_tree, unchecked) into `y` (nv_tree × 10·(n_bodies −
/// 1), row-major): the entries of each coordinate and the bodies it carries are written, the others
/// (structural zeros) are left as they are. Returns whether every entry written is finite.
fn regressor_pass(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64], y: &mut [f64]) -> bool {
    let nb = model.n_bodies();
    let cols = PARAMETERS_PER_BODY * (nb - 1);
    crate::simd::trig::joint_sin_cos(model, q, &mut data.sin_q, &mut data.cos_q);
    data.v[0] = Motion::ZERO;
    data.a[0] = Motion { w: Vec3::ZERO, v: -model.gravity };
    // forward pass: body velocities V_i and accelerations A_i (gravity as A_0 = −g), the world
    // placements and the motion subspace columns in the world frame
    for i in 1..nb {
        let j = &model.joints[i];
        let p = model.parent[i];
        let (iv, nv) = (j.idx_v, j.nv());
        let x = data.set_x_up(model, i, q);
        let vj = j.model.motion(&v[iv..iv + nv]);
        data.v[i] = x.inv_act_motion_kind(&data.v[p], j.up_rotation) + vj;
        data.a[i] = x.inv_act_motion_kind(&data.a[p], j.up_rotation) + data.v[i].cross(&vj) + j.model.motion(&a[iv..iv + nv]);
        data.o_m[i] = if p == 0 { x } else { data.o_m[p].compose(&x) };
        for c in 0..nv {
            data.s_world[iv + c] = j.model.s_column_in(c, &data.o_m[i]);
        }
    }
    // backward pass: body i's regressor Y_b in the world frame, 0X_i* Y_b, and the rows of every
    // coordinate k on its path to the root, S_kᵀ kX_i* Y_b = (0X_k S_k)ᵀ 0X_i* Y_b (the other
    // entries, coordinates off the path of body i, are structurally zero: set when the buffer was
    // allocated and never written)
    let mut check = [0.0; PARAMETERS_PER_BODY];
    for i in 1..nb {
        let yw = WorldBodyRegressor::new(&data.v[i], &data.a[i], &data.o_m[i]);
        let col = PARAMETERS_PER_BODY * (i - 1);
        let j = &model.joints[i];
        let mut k = j.idx_v + j.nv() - 1;
        loop {
            let sk = data.s_world[k];
            let row: &mut [f64; PARAMETERS_PER_BODY] = (&mut y[k * cols + col..k * cols + col + PARAMETERS_PER_BODY]).try_into().expect("ten columns");
            yw.row(&sk, row);
            // x · 0 is 0 for finite x, NaN otherwise: the sums stay 0 while every entry is finite
            for (c, x) in row.iter().enumerate() {
                check[c] += x * 0.0;
            }
            k = model.parent_dof[k];
            if k == crate::model::NO_PARENT {
                break;
            }
        }
    }
    check.iter().all(|c| *c == 0.0)
}

impl Model {
    /// The inertial parameters π (10·(n_bodies − 1)): per moving body, in body order, `[m, m c_x,
    /// m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]` in its body frame, the rotational inertia
    /// about the frame's origin (merged fixed links included); the columns of
    /// [`crate::torque_regressor()`].
    pub fn inertial_parameters(&self) -> Vec<f64> {
        self.inertias[1..].iter().flat_map(|i| i.to_parameters()).collect()
    }
    /// Sets the moving bodies' inertias from π (10·(n_bodies − 1), the layout of
    /// [`Model::inertial_parameters`]). Values must be finite; they are not checked for physical
    /// consistency (a fitted π need not be: `treedyn.identification.physical_consistency` says),
    /// and the links' own inertias in [`crate::Frame::inertia`] are left as loaded. The root's
    /// (body 0's) inertia is unchanged.
    pub fn set_inertial_parameters(&mut self, pi: &[f64]) -> Result<()> {
        crate::error::check_vec("pi", pi, PARAMETERS_PER_BODY * (self.n_bodies() - 1))?;
        for (inertia, p) in self.inertias[1..].iter_mut().zip(pi.chunks_exact(PARAMETERS_PER_BODY)) {
            *inertia = crate::spatial::Inertia::from_parameters(p.try_into().expect("ten parameters"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::{Mat3, Transform};

    #[test]
    fn world_body_regressor_is_the_moved_body_regressor() {
        let mut rng = crate::Rng::new(11);
        for _ in 0..100 {
            let mut r = || rng.range(-2.0, 2.0);
            let vel = Motion { w: Vec3([r(), r(), r()]), v: Vec3([r(), r(), r()]) };
            let acc = Motion { w: Vec3([r(), r(), r()]), v: Vec3([r(), r(), r()]) };
            let axis = Vec3([r(), r(), r()]);
            let o = Transform::new(Mat3::from_axis_angle(&(axis * (1.0 / axis.norm())), r()), Vec3([r(), r(), r()]));
            let s = Motion { w: Vec3([r(), r(), r()]), v: Vec3([r(), r(), r()]) };
            let mut row = [0.0; PARAMETERS_PER_BODY];
            WorldBodyRegressor::new(&vel, &acc, &o).row(&s, &mut row);
            for (c, f) in body_regressor(&vel, &acc).iter().enumerate() {
                let want = s.dot(&o.act_force(f));
                assert!((row[c] - want).abs() < 1e-12 * (1.0 + want.abs()), "column {c}: {} vs {want}", row[c]);
            }
        }
    }
}
