//! Forward dynamics by the joint-space equation `M(q) q̈ = τ − c̃(q, v)` (the lecture's
//! `q̈ = M⁻¹(τ − c̃)`), with Featherstone's sparse factorisation `M = Lᵀ D L` (Table 6.3).
//!
//! L is unit lower triangular with the sparsity of the tree: row k holds only the ancestor
//! coordinates of k (the λ chain, `model.parent_dof`), so the factorisation costs
//! O(Σ depth²) instead of the dense O(n³), and each solve O(Σ depth).
//! Steps: CRBA for M, RNEA(q, v, 0) for c̃, LTDL of M, back-substitution.
//!
//! A model with mimic joints has the reduced `M = Gᵀ M_tree G + diag(armature)` and `c̃ = Gᵀ c̃_tree`
//! ([`crate::model::mimic`]); a coupling between two branches of the tree puts entries in M off
//! the tree's pattern, so its M is factorised densely, `M = L Lᵀ` (Cholesky, O(nv³/6)), and
//! [`crate::aba()`] takes this path too.

use crate::algorithms::crba::{crba_unchecked, reduce_mass_matrix};
use crate::model::data::Data;
use crate::error::{finite_result, Error, Result};
use crate::model::mimic::Coupling;
use crate::model::{Model, NO_PARENT};
use crate::algorithms::rnea::rnea_pass;
use crate::simd::simd4::{sub_scaled, W};
use crate::spatial::Force;

/// Up to this many coordinates the factorisation (and M⁻¹, [`crate::algorithms::minv`]) work on small arrays on
/// the stack.
pub(crate) const SMALL: usize = 3 * W;

/// Joint accelerations q̈ (nv) into `data.ddq` by solving `M q̈ = τ − c̃` with the LTDL factors;
/// also leaves c̃ in `data.tau`, M in `data.m`, its factors in `data.ltdl` and the joint placements
/// in `data.x_up`. Errors with [`Error::Singular`] naming the joint of the first vanishing pivot,
/// and with [`Error::Overflow`] when c̃, M or q̈ overflow. With mimic joints, the reduced M and c̃
/// and a dense Cholesky factorisation (its factor L, `M = L Lᵀ`, in `data.ltdl`): see the module
/// documentation.
pub fn forward_dynamics_crba<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d [f64]> {
    model.check_dynamics_args(q, v, "tau", tau, f_ext)?;
    if let Some(c) = model.coupling.as_deref() {
        return forward_dynamics_coupled(model, c, data, q, v, tau, f_ext);
    }
    // c̃ = RNEA(q, v, 0) into data.tau, with the joint placements
    rnea_pass(model, data, q, Some(v), None, f_ext, model.gravity);
    finite_result("tau", &data.tau)?;
    factor_mass_matrix(model, data)?;
    data.factors.unpack(model.nv, &mut data.ltdl);
    for k in 0..model.nv {
        data.ddq[k] = tau[k] - data.tau[k];
    }
    data.factors.solve(&mut data.ddq);
    finite_result("ddq", &data.ddq)
}

/// Forward dynamics of a model with mimic joints (arguments checked): `c̃ = Gᵀ c̃_tree` into
/// `data.tau`, `M = Gᵀ M_tree G + diag(armature)` into `data.m`, its Cholesky factor into
/// `data.ltdl`, `q̈ = M⁻¹ (τ − c̃)` into `data.ddq`; the tree's joint placements in `data.x_up`.
pub(crate) fn forward_dynamics_coupled<'d>(
    model: &Model,
    c: &Coupling,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    f_ext: Option<&[Force]>,
) -> Result<&'d [f64]> {
    data.on_tree(|d, t| {
        c.tree_configuration(q, &mut t.q);
        c.tree_velocity(v, &mut t.v);
        // c̃_tree = RNEA_tree(q_tree, v_tree, 0), with the joint placements, then M_tree by CRBA
        rnea_pass(model, d, &t.q, Some(&t.v), None, f_ext, model.gravity);
        c.reduce_forces(&d.tau, &mut t.tau);
        crba_unchecked(model, d);
        reduce_mass_matrix(model, c, &d.m, &mut t.m);
    });
    finite_result("tau", &data.tau)?;
    finite_result("M", &data.m)?;
    cholesky(model, &data.m, &mut data.ltdl)?;
    for k in 0..model.nv {
        data.ddq[k] = tau[k] - data.tau[k];
    }
    cholesky_solve(model.nv, &data.ltdl, &mut data.ddq);
    finite_result("ddq", &data.ddq)
}

/// The dense Cholesky factorisation `M = L Lᵀ` of the model's M (nv × nv, row-major): L into the
/// lower triangle of `l` (its strict upper triangle zeroed). A pivot `L_kk²` at or below
/// `1e-14 · M_kk` or the smallest normal f64 (or not finite) is [`Error::Singular`] naming the
/// joint of coordinate k (the test of [`ltdl`]).
pub(crate) fn cholesky(model: &Model, m: &[f64], l: &mut [f64]) -> Result<()> {
    let n = model.nv;
    for i in 0..n {
        for j in 0..=i {
            let mut s = m[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            if i == j {
                if !(s > (1e-14 * m[i * n + i].abs()).max(f64::MIN_POSITIVE)) || !s.is_finite() {
                    return Err(Error::Singular { joint: model.joints[model.coordinate_body(i)].name.clone(), pivot: s });
                }
                l[i * n + i] = s.sqrt();
            } else {
                l[i * n + j] = s / l[j * n + j];
            }
        }
        l[i * n + i + 1..(i + 1) * n].fill(0.0);
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place with the factor of [`cholesky`] (n × n).
pub(crate) fn cholesky_solve(n: usize, l: &[f64], b: &mut [f64]) {
    cholesky_solve_strided(n, l, b, 0, 1);
}

/// [`cholesky_solve`] on the entries `x[offset + k · stride]`, k < n.
fn cholesky_solve_strided(n: usize, l: &[f64], x: &mut [f64], offset: usize, stride: usize) {
    // L y = b, from the first row
    for i in 0..n {
        let mut s = x[offset + i * stride];
        for k in 0..i {
            s -= l[i * n + k] * x[offset + k * stride];
        }
        x[offset + i * stride] = s / l[i * n + i];
    }
    // Lᵀ x = y, from the last row
    for i in (0..n).rev() {
        let mut s = x[offset + i * stride];
        for k in i + 1..n {
            s -= l[k * n + i] * x[offset + k * stride];
        }
        x[offset + i * stride] = s / l[i * n + i];
    }
}

/// `M⁻¹` (n × n, row-major, symmetric: the upper triangle mirrored) from the factor of
/// [`cholesky`], column by column.
pub(crate) fn cholesky_inverse(n: usize, l: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for c in 0..n {
        out[c * n + c] = 1.0;
        cholesky_solve_strided(n, l, out, c, n);
    }
    for r in 0..n {
        for c in r + 1..n {
            out[c * n + r] = out[r * n + c];
        }
    }
}

/// M by CRBA on the joint placements in `data.x_up` (into `data.m`), factorised into
/// `data.factors`: an overflowing M is [`Error::Overflow`], a vanishing pivot [`Error::Singular`].
pub(crate) fn factor_mass_matrix(model: &Model, data: &mut Data) -> Result<()> {
    if crba_unchecked(model, data) != 0.0 {
        finite_result("M", &data.m)?;
    }
    data.factors.factor(model, &data.m)
}

/// Factorises `M = Lᵀ D L` (M row-major nv_tree × nv_tree, symmetric, on the tree's pattern: nv × nv
/// for a model without mimic joints) into `h`: D on the diagonal, L
/// strictly below it (entries off the λ chains are not touched and not read). A pivot at or
/// below `1e-14 · M_kk` or the smallest normal f64 (or not finite) is reported as singular at the
/// joint owning that coordinate. Allocates its packed workspace ([`Data`] holds one for the
/// algorithms).
pub fn ltdl(model: &Model, m: &[f64], h: &mut [f64]) -> Result<()> {
    let mut f = LtdlFactors::new(model);
    f.factor(model, m)?;
    f.unpack(model.nv_tree, h);
    Ok(())
}

/// The λ chain of every coordinate packed row after row (nearest ancestor first), with the LTDL
/// factors on it: row k of L restricted to its chain is `l[row(k)]` at the coordinates
/// `chain[row(k)]`. The chain of an ancestor i of k is a suffix of k's, so every update of the
/// factorisation is a contiguous row operation. Each row is stored at the end of whole blocks of
/// [`W`] entries (`start[k]..start[k + 1]`, a multiple of W long; the entries before `row(k)` are
/// padding), so that the suffixes line up block for block and the updates run on whole blocks.
#[derive(Clone, Debug)]
pub(crate) struct LtdlFactors {
    /// Offsets of the padded rows (nv + 1).
    pub(crate) start: Vec<usize>,
    /// Offset of the first entry of each row (nv).
    first: Vec<usize>,
    /// Ancestor coordinates of each row (0 on the padding).
    pub(crate) chain: Vec<usize>,
    /// L on the chains.
    pub(crate) l: Vec<f64>,
    /// D (nv).
    pub(crate) d: Vec<f64>,
}

impl LtdlFactors {
    pub(crate) fn new(model: &Model) -> LtdlFactors {
        let mut start = Vec::with_capacity(model.nv_tree + 1);
        let mut first = Vec::with_capacity(model.nv_tree);
        let mut chain = Vec::new();
        let mut anc = Vec::new();
        start.push(0);
        for k in 0..model.nv_tree {
            anc.clear();
            let mut i = model.parent_dof[k];
            while i != NO_PARENT {
                anc.push(i);
                i = model.parent_dof[i];
            }
            chain.resize(chain.len() + anc.len().div_ceil(W) * W - anc.len(), 0);
            first.push(chain.len());
            chain.extend_from_slice(&anc);
            start.push(chain.len());
        }
        let n = chain.len();
        LtdlFactors { start, first, chain, l: vec![0.0; n], d: vec![0.0; model.nv_tree] }
    }

    /// The entries of row k (in `chain` and `l`).
    pub(crate) fn row(&self, k: usize) -> std::ops::Range<usize> {
        self.first[k]..self.start[k + 1]
    }

    /// Factorises M (row-major nv × nv, symmetric; only the tree pattern of the lower triangle is
    /// read); the pivot test of [`ltdl`]. On x86-64 processors with AVX2 the row updates run on
    /// four lanes per instruction (chosen at run time), with the same operations as without.
    pub(crate) fn factor(&mut self, model: &Model, m: &[f64]) -> Result<()> {
        let small = model.nv_tree <= SMALL;
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the processor has AVX2 (checked above).
                return unsafe { if small { self.factor_small_avx2(model, m) } else { self.factor_avx2(model, m) } };
            }
        }
        if small {
            self.factor_small_any(model, m)
        } else {
            // SAFETY: without AVX2 instructions.
            unsafe { self.factor_general::<false>(model, m) }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn factor_avx2(&mut self, model: &Model, m: &[f64]) -> Result<()> {
        // SAFETY: the processor has AVX2 (the caller's check).
        unsafe { self.factor_general::<true>(model, m) }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn factor_small_avx2(&mut self, model: &Model, m: &[f64]) -> Result<()> {
        self.factor_small_any(model, m)
    }

    /// [`Self::factor_small`] on the smallest array that holds nv ≤ [`SMALL`] coordinates.
    #[inline(always)]
    fn factor_small_any(&mut self, model: &Model, m: &[f64]) -> Result<()> {
        if model.nv_tree <= 2 * W {
            self.factor_small::<{ 2 * W }>(model, m)
        } else {
            self.factor_small::<SMALL>(model, m)
        }
    }

    /// [`Self::factor`] on the packed rows (any nv).
    ///
    /// # Safety
    /// With `AVX`, the processor must have AVX2.
    #[inline(always)]
    unsafe fn factor_general<const AVX: bool>(&mut self, model: &Model, m: &[f64]) -> Result<()> {
        let nv = model.nv_tree;
        self.load(nv, m);
        // from the leaves to the root: for each ancestor i of k (the n-th), row i on its chain
        // (k's chain after i) −= (L_ki / D_k) · row k; on whole blocks of the padded rows, which
        // end together: the entries of row i come from those of row k after i, its padding from
        // the entries before (never read as factors)
        for k in (0..nv).rev() {
            let dk = self.d[k];
            check_pivot(model, m, k, dk)?;
            let (sk, fk) = (self.start[k], self.first[k]);
            let (rows_above, from_k) = self.l.split_at_mut(sk);
            let lk = &mut from_k[..self.start[k + 1] - sk];
            for n in fk - sk..lk.len() {
                let i = self.chain[sk + n];
                let a = lk[n] / dk;
                self.d[i] -= a * lk[n];
                let li = &mut rows_above[self.start[i]..self.start[i + 1]];
                let src = &lk[lk.len() - li.len()..];
                // SAFETY: AVX2 when AVX (the caller's contract).
                unsafe { sub_scaled::<AVX>(li, src, a) };
            }
            // L_ki = M'_ki / D_k, once row k has been used (storing each as it is taken would
            // make the next update's wide load of row k wait for that narrow store)
            for x in &mut lk[fk - sk..] {
                *x /= dk;
            }
        }
        Ok(())
    }

    /// [`Self::factor`] for nv ≤ `S`: the same updates on the lower triangle of M in an `S × S`
    /// array on the stack, whole rows at a time (row i −= (L_ki / D_k) · row k, the entries of row
    /// i on its chain and its diagonal from row k's; the rest of row i, never read, takes the rest of
    /// row k), without the packed rows' bookkeeping, which costs more than the arithmetic on
    /// matrices this small. The same operations on the factors: the same bits.
    #[inline(always)]
    fn factor_small<const S: usize>(&mut self, model: &Model, m: &[f64]) -> Result<()> {
        let nv = model.nv_tree;
        let mut a = [[0.0f64; S]; S];
        for (k, row) in a.iter_mut().enumerate().take(nv) {
            row[k] = m[k * nv + k];
            for n in self.row(k) {
                row[self.chain[n]] = m[k * nv + self.chain[n]];
            }
        }
        for k in (0..nv).rev() {
            let dk = a[k][k];
            check_pivot(model, m, k, dk)?;
            let (above, from_k) = a.split_at_mut(k);
            let rk = &from_k[0];
            for n in self.row(k) {
                let i = self.chain[n];
                let c = rk[i] / dk;
                for (x, y) in above[i].iter_mut().zip(rk) {
                    *x -= c * y;
                }
            }
            self.d[k] = dk;
            for n in self.row(k) {
                self.l[n] = rk[self.chain[n]] / dk;
            }
        }
        Ok(())
    }

    /// Reads the diagonal and the chains' entries below it of a dense nv × nv matrix (M, or factors
    /// in the layout of [`ltdl`]) into `d` and `l`.
    pub(crate) fn load(&mut self, nv: usize, m: &[f64]) {
        for k in 0..nv {
            self.d[k] = m[k * nv + k];
            self.l[self.start[k]..self.first[k]].fill(0.0);
            for n in self.row(k) {
                self.l[n] = m[k * nv + self.chain[n]];
            }
        }
    }

    /// The factors in the dense layout of [`ltdl`] (D on the diagonal, L on the chains below it).
    pub(crate) fn unpack(&self, nv: usize, h: &mut [f64]) {
        for k in 0..nv {
            h[k * nv + k] = self.d[k];
            for n in self.row(k) {
                h[k * nv + self.chain[n]] = self.l[n];
            }
        }
    }

    /// Solves `Lᵀ D L x = b` in place.
    pub(crate) fn solve(&self, b: &mut [f64]) {
        let nv = self.d.len();
        // Lᵀ z = b, from the leaves
        for i in (0..nv).rev() {
            let bi = b[i];
            for n in self.row(i) {
                b[self.chain[n]] -= self.l[n] * bi;
            }
        }
        for i in 0..nv {
            b[i] /= self.d[i];
        }
        // L x = D⁻¹ z, from the root
        for i in 0..nv {
            let mut x = b[i];
            for n in self.row(i) {
                x -= self.l[n] * b[self.chain[n]];
            }
            b[i] = x;
        }
    }
}

/// The pivot test of [`ltdl`] for coordinate k: `D_k` above `1e-14 · M_kk` and never below the
/// smallest normal f64 (so that 1/D_k is finite), else [`Error::Singular`] naming k's joint.
#[inline(always)]
fn check_pivot(model: &Model, m: &[f64], k: usize, dk: f64) -> Result<()> {
    let nv = model.nv_tree;
    if !(dk > (1e-14 * m[k * nv + k].abs()).max(f64::MIN_POSITIVE)) || !dk.is_finite() {
        return Err(singular(model, k, dk));
    }
    Ok(())
}

#[cold]
#[inline(never)]
fn singular(model: &Model, k: usize, dk: f64) -> Error {
    Error::Singular { joint: model.joints[model.v_body[k]].name.clone(), pivot: dk }
}

/// Solves `Lᵀ D L x = b` in place (`b` becomes x) with the factors from [`ltdl`]. Allocates the
/// packed form of the factors, as [`ltdl`] does.
pub fn ltdl_solve(model: &Model, h: &[f64], b: &mut [f64]) {
    let mut f = LtdlFactors::new(model);
    f.load(model.nv_tree, h);
    f.solve(b);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::simd4::tests::{avx2, random_q, same_bits, trees};

    /// The portable factorisation and the AVX2 one give the same factors to the bit, and so does
    /// the small path, and `Lᵀ D L` rebuilds M.
    #[test]
    fn portable_and_avx2_factors_agree_bit_for_bit() {
        for model in trees() {
            let nv = model.nv_tree;
            let mut data = Data::new(&model);
            let q = random_q(&model, 4);
            let m = crate::crba(&model, &mut data, &q).unwrap().to_vec();
            let mut a = LtdlFactors::new(&model);
            if nv <= SMALL {
                a.factor_small_any(&model, &m).unwrap();
            } else {
                // SAFETY: no AVX2 instructions.
                unsafe { a.factor_general::<false>(&model, &m) }.unwrap();
            }
            // the general updates on every size: the same factors as the small path's where it runs
            let mut g = LtdlFactors::new(&model);
            // SAFETY: no AVX2 instructions.
            unsafe { g.factor_general::<false>(&model, &m) }.unwrap();
            // D and L on the chains (the padding is not part of the factors)
            let factors = |f: &LtdlFactors| -> Vec<f64> { f.d.iter().copied().chain((0..nv).flat_map(|k| f.row(k).map(|n| f.l[n]))).collect() };
            assert!(same_bits(&factors(&a), &factors(&g)), "nv {nv}: the general factors");
            if avx2() {
                let mut b = LtdlFactors::new(&model);
                // SAFETY: the processor has AVX2 (checked).
                unsafe { b.factor_general::<true>(&model, &m) }.unwrap();
                assert!(same_bits(&factors(&a), &factors(&b)), "nv {nv}: the AVX2 factors");
            }
            // M = Lᵀ D L with L unit lower triangular on the chains
            let mut l = vec![0.0; nv * nv];
            for k in 0..nv {
                l[k * nv + k] = 1.0;
                for n in a.row(k) {
                    l[k * nv + a.chain[n]] = a.l[n];
                }
            }
            for r in 0..nv {
                for c in 0..nv {
                    let x: f64 = (0..nv).map(|k| l[k * nv + r] * a.d[k] * l[k * nv + c]).sum();
                    assert!((x - m[r * nv + c]).abs() <= 1e-12 * (1.0 + m[r * nv + c].abs()), "nv {nv}: (LᵀDL)[{r}, {c}] = {x} vs {}", m[r * nv + c]);
                }
            }
        }
    }
}
