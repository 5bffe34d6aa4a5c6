"""Identification of inertial parameters from joint torques.

Inverse dynamics is linear in the inertial parameters π (``Model.inertial_parameters()``: ten per
moving body, ``[m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]`` in the body frame,
about its origin)::

    tau - armature * a = Y(q, v, a) @ pi          # Y = model.torque_regressor(q, v, a)

Some columns of Y are zero or combinations of others for every motion, so only the *base
parameters* β = B π (the identifiable combinations) can be found from torques.
:func:`base_parameters` finds them by QR with column pivoting on regressors stacked over random
states (``W P = Q R``: the first r pivoted columns are independent, ``β = π₁ + R₁₁⁻¹ R₁₂ π₂``).
:func:`fit` estimates β by least squares from (q, v, a, τ) samples, with its covariance from the
residual, and completes it into a full π (the prior's, by default the model's own, changed by the
least amount that gives β̂); :func:`physical_consistency` checks a π body by body (positive mass,
positive-definite rotational inertia about the centre of mass, triangle inequality of its
principal moments); :func:`urdf_with_parameters` writes a model's URDF with a π.

With noisy torques the least-squares π is often not consistent (a light link's inertia cannot
absorb the noise on its small base parameters). :func:`fit_consistent` fits only consistent
bodies: each body's pseudo-inertia (:func:`pseudo_inertia`) in log-Cholesky coordinates
(:func:`log_cholesky`, Rucker & Wensing, RA-L 2022), a nonlinear least squares
(``scipy.optimize.least_squares``) with the geometric distance (:func:`geometric_distance`,
Lee & Park) to the prior as the regulariser of the directions torques cannot see; its
covariance is its own (the Gauss–Newton posterior of that problem at the solution, see
:class:`ConsistentFit`), the least-squares one staying in ``unconstrained``.

Needs scipy (``scipy.linalg.qr`` with pivoting, ``scipy.optimize.least_squares``):
``pip install 'treedyn[identification]'``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from ._optional import require
from ._progress import progress_callback as _progress_callback

__all__ = [
    "BaseParameters",
    "Fit",
    "Consistency",
    "parameter_names",
    "stacked_regressor",
    "base_parameters",
    "fit",
    "ConsistentFit",
    "fit_consistent",
    "pseudo_inertia",
    "parameters_from_pseudo_inertia",
    "log_cholesky",
    "from_log_cholesky",
    "geometric_distance",
    "consistent_prior",
    "physical_consistency",
    "fourier_excitation",
    "urdf_with_parameters",
]

#: the ten parameters of one body, in the order of ``Model.inertial_parameters()``
PARAMETER_LABELS = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")


def _qr_pivoted(w: np.ndarray):
    linalg = require("scipy.linalg", extra="identification", purpose="treedyn.identification")
    return linalg.qr(w, mode="economic", pivoting=True)


def parameter_names(model) -> list[str]:
    """Names of the entries of π, ``"<label>(<body>)"`` (10·(n_bodies − 1) of them)."""
    return [f"{p}({b})" for b in model.body_names[1:] for p in PARAMETER_LABELS]


def stacked_regressor(model, q, v, a) -> np.ndarray:
    """The regressors of N states stacked: (N·nv, 10·(n_bodies − 1)); q (N, nq), v and a (N, nv)."""
    q, v, a = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a))
    y = model.torque_regressor(q, v, a)
    return y.reshape(-1, y.shape[-1])


@dataclass
class BaseParameters:
    """The identifiable combinations of a model's inertial parameters.

    Attributes:
        independent: indices into π (r,) of the base parameters' leading entries (the pivoted
            columns kept, in pivot order).
        dependent: the other indices into π (n − r,).
        matrix: B (r, n) with β = B @ π; ``B[:, independent]`` is the identity.
        names: one label per base parameter, its leading entry plus the others it absorbs, e.g.
            ``"I_zz(link2) + 0.25 m(link3)"`` (coefficients below 1e-9 left out).
        rank: r.
    """

    independent: np.ndarray
    dependent: np.ndarray
    matrix: np.ndarray
    names: list[str]

    @property
    def rank(self) -> int:
        return int(self.independent.size)

    def of(self, pi) -> np.ndarray:
        """β = B π (r,) for a full parameter vector π (n,)."""
        return self.matrix @ np.asarray(pi, dtype=float)

    def regressor(self, y) -> np.ndarray:
        """The base regressor: the independent columns of Y (…, r), with Y π = Y_base β."""
        return np.asarray(y)[..., self.independent]


def base_parameters(model, n_samples: int = 60, seed: int = 0, rtol: float = 1e-10) -> BaseParameters:
    """The base parameters of ``model``, by QR with column pivoting on the regressors of
    ``n_samples`` random states (configurations from ``model.random_configuration``, velocities and
    accelerations uniform in [−2, 2]).

    A pivoted column counts as independent when ``|R_kk| > rtol · |R_00|``; the combination rule
    is exact for the structure of Y (the same for every state) once the samples span it, which a
    few dozen random states do for real robots.
    """
    if n_samples < 1:
        raise ValueError(f"argument 'n_samples' must be at least 1, got {n_samples}")
    rng = np.random.default_rng(seed)
    q = np.array([model.random_configuration(seed=int(s)) for s in rng.integers(0, 2**31, n_samples)])
    v = rng.uniform(-2.0, 2.0, (n_samples, model.nv))
    a = rng.uniform(-2.0, 2.0, (n_samples, model.nv))
    w = stacked_regressor(model, q, v, a)
    # scale the columns (masses, lever arms and inertias differ by orders of magnitude); a column
    # whose norm is rounding (below rtol of the largest: structurally zero) stays zero
    scale = np.linalg.norm(w, axis=0)
    live = scale > rtol * float(np.max(scale, initial=0.0))
    ws = np.where(live, w / np.where(live, scale, 1.0), 0.0)
    _, r, piv = _qr_pivoted(ws)
    diag = np.abs(np.diag(r))
    rank = int(np.sum(diag > rtol * diag[0])) if diag.size and diag[0] > 0 else 0
    ind, dep = piv[:rank], piv[rank:]
    # β = π_ind + K π_dep with K = R₁₁⁻¹ R₁₂ (in the scaled columns, then unscaled)
    k_scaled = np.linalg.solve(r[:rank, :rank], r[:rank, rank:]) if rank else np.zeros((0, dep.size))
    sc = np.where(live, scale, 1.0)
    k = k_scaled * sc[dep][None, :] / sc[ind][:, None]
    k[np.abs(k) < 1e-9 * max(1.0, float(np.max(np.abs(k), initial=0.0)))] = 0.0
    n = w.shape[1]
    b = np.zeros((rank, n))
    b[np.arange(rank), ind] = 1.0
    b[:, dep] = k
    labels = parameter_names(model)
    names = []
    for i in range(rank):
        terms = [labels[ind[i]]] + [f"{k[i, j]:+.6g} {labels[d]}" for j, d in enumerate(dep) if k[i, j] != 0.0]
        names.append(" ".join(terms))
    return BaseParameters(independent=ind, dependent=dep, matrix=b, names=names)


@dataclass
class Consistency:
    """Physical consistency of a parameter vector, body by body.

    Attributes:
        ok: every moving body passes.
        problems: one line per failure, naming the body and the test (empty when ok).
        masses: the masses (n_bodies − 1,).
        principal_moments: (n_bodies − 1, 3), ascending, of each body's rotational inertia about
            its centre of mass (NaN where the mass is not positive).
    """

    ok: bool
    problems: list[str]
    masses: np.ndarray
    principal_moments: np.ndarray


def physical_consistency(model, pi, rtol: float = 1e-9) -> Consistency:
    """Checks π (10·(n_bodies − 1),) body by body: mass > 0, the rotational inertia about the
    centre of mass ``I_c = I_o − m (|c|² 1 − c cᵀ)`` positive definite, and its principal moments
    satisfying the triangle inequality ``I₁ + I₂ ≥ I₃`` (to ``rtol`` of the largest)."""
    pi = np.asarray(pi, dtype=float)
    n = 10 * (model.n_bodies - 1)
    if pi.shape != (n,):
        raise ValueError(f"argument 'pi' has shape {pi.shape}, expected ({n},) (10 per moving body)")
    problems = []
    masses = pi[0::10].copy()
    moments = np.full((n // 10, 3), np.nan)
    for b, name in enumerate(model.body_names[1:]):
        p = pi[10 * b: 10 * b + 10]
        m, h = p[0], p[1:4]
        if not m > 0:
            problems.append(f"body '{name}': mass {m:.6g} is not positive")
            continue
        c = h / m
        i_o = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
        i_c = i_o - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        e = np.linalg.eigvalsh(i_c)
        moments[b] = e
        tol = rtol * max(abs(e[2]), 1e-300)
        if not e[0] > tol:
            problems.append(f"body '{name}': rotational inertia about the centre of mass is not positive definite "
                            f"(principal moments {e[0]:.6g}, {e[1]:.6g}, {e[2]:.6g})")
        elif e[0] + e[1] < e[2] - tol:
            problems.append(f"body '{name}': principal moments {e[0]:.6g} + {e[1]:.6g} < {e[2]:.6g} "
                            "(triangle inequality)")
    return Consistency(ok=not problems, problems=problems, masses=masses, principal_moments=moments)


@dataclass
class Fit:
    """A least-squares fit of the base parameters.

    Attributes:
        base: the :class:`BaseParameters` fitted.
        beta: β̂ (r,), the estimated base parameters.
        covariance: (r, r), ``σ̂² (W_bᵀ W_b)⁻¹`` with ``σ̂² = ‖τ − W_b β̂‖² / (N·nv − r)`` (the
            torque noise taken as white and equal on every coordinate).
        std: the standard deviations of β̂ (r,).
        pi: a full parameter vector (n,) with ``B π = β̂``: the prior changed by the least amount
            (minimum norm) that gives β̂; the parameters the torques cannot see keep the prior's.
        residual_rms: RMS of ``τ − Y π`` over the samples (N·m, N).
        n_samples: N.
        consistency: :func:`physical_consistency` of ``pi``.
    """

    base: BaseParameters
    beta: np.ndarray
    covariance: np.ndarray
    std: np.ndarray
    pi: np.ndarray
    residual_rms: float
    n_samples: int
    consistency: Consistency = field(repr=False)

    #: which fit made it: "least-squares" (:func:`fit`) or "consistent" (:func:`fit_consistent`)
    method: ClassVar[str] = "least-squares"

    def confidence(self, k: float = 3.0) -> np.ndarray:
        """Half-widths ``k · std`` of the intervals around β̂ (r,)."""
        return k * self.std


def fit(model, q, v, a, tau, base: BaseParameters | None = None, prior=None) -> Fit:
    """Least-squares estimate of the base parameters from N samples: q (N, nq), v, a and τ
    (N, nv). The model's armature is taken as known (``armature · a`` is taken off τ);
    joint friction and damping are not modelled. ``base`` defaults to
    ``base_parameters(model)``; ``prior`` (n,) to ``model.inertial_parameters()``.

    The completed π need not be physically consistent (noise on the small base parameters can
    give a light link a negative mass or an impossible inertia); :func:`fit_consistent` fits
    only consistent bodies.
    """
    return _least_squares(model, q, v, a, tau, base, prior)[0]


def _least_squares(model, q, v, a, tau, base, prior):
    """:func:`fit`, and the stacked regressor W (N·nv, n), its base columns W_b (N·nv, r), the
    torques y (N·nv,) it fitted and the residual variance σ̂² (the fit's, per equation)."""
    q, v, a, tau = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a, tau))
    n_s = q.shape[0]
    for name, x, width in (("v", v, model.nv), ("a", a, model.nv), ("tau", tau, model.nv)):
        if x.shape != (n_s, width):
            raise ValueError(f"argument '{name}' has shape {x.shape}, expected ({n_s}, {width}) (one row per sample of q)")
    if base is None:
        base = base_parameters(model)
    prior = model.inertial_parameters() if prior is None else np.asarray(prior, dtype=float)
    if prior.shape != (base.matrix.shape[1],):
        raise ValueError(f"argument 'prior' has shape {prior.shape}, expected ({base.matrix.shape[1]},)")
    r = base.rank
    if n_s * model.nv <= r:
        raise ValueError(f"{n_s} samples give {n_s * model.nv} equations for {r} base parameters: more samples needed")
    w = stacked_regressor(model, q, v, a)
    wb = base.regressor(w)
    y = (tau - model.armature * a).reshape(-1)
    beta, *_ = np.linalg.lstsq(wb, y, rcond=None)
    resid = y - wb @ beta
    dof = wb.shape[0] - r
    sigma2 = float(resid @ resid) / dof
    cov = sigma2 * np.linalg.pinv(wb.T @ wb)
    # the least change of the prior with B π = β̂: π = prior + B⁺ (β̂ − B prior)
    bm = base.matrix
    pi = prior + np.linalg.lstsq(bm, beta - bm @ prior, rcond=None)[0]
    f = Fit(base=base, beta=beta, covariance=cov, std=np.sqrt(np.maximum(np.diag(cov), 0.0)), pi=pi,
            residual_rms=float(np.sqrt(np.mean((y - w @ pi) ** 2))), n_samples=n_s,
            consistency=physical_consistency(model, pi))
    return f, w, wb, y, sigma2


# --- the physically consistent fit ---------------------------------------------------------------
#
# A body's parameters and its pseudo-inertia J = [[Σ, h], [hᵀ, m]] (Σ = ½ tr(I) 1 − I = ∫ r rᵀ dm
# about the frame's origin) are one linear map apart; J ≻ 0 exactly when the body is physically
# consistent. The log-Cholesky coordinates θ of J (Rucker & Wensing, RA-L 2022) reach every
# J ≻ 0 and nothing else, so a nonlinear least squares over θ, without constraints, fits only
# consistent bodies.

# the entries of one body's π in J: π_k = Σ_ij _J_TO_PI[k, i, j] J_ij (and J from π, below)
_J_TO_PI = np.zeros((10, 4, 4))
_J_TO_PI[0, 3, 3] = 1.0
for _k in range(3):
    _J_TO_PI[1 + _k, _k, 3] = 1.0
# I = tr(Σ) 1 − Σ, in the order I_xx, I_xy, I_yy, I_xz, I_yz, I_zz
for _k, (_i, _j) in enumerate([(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)]):
    if _i == _j:
        for _l in range(3):
            if _l != _i:
                _J_TO_PI[4 + _k, _l, _l] = 1.0
    else:
        _J_TO_PI[4 + _k, _i, _j] = -1.0
_IU = np.triu_indices(4)
#: weights of the upper triangle's entries of a symmetric 4×4 matrix M, so that ‖w ∘ M[_IU]‖ = ‖M‖_F
_IU_WEIGHT = np.where(_IU[0] == _IU[1], 1.0, np.sqrt(2.0))


def _body_blocks(pi, name: str = "pi") -> np.ndarray:
    pi = np.asarray(pi, dtype=float)
    if pi.ndim != 1 or pi.size % 10 or not np.all(np.isfinite(pi)):
        raise ValueError(f"argument '{name}' must be a vector of finite values, 10 per body, got shape {pi.shape}")
    return pi.reshape(-1, 10)


def pseudo_inertia(pi) -> np.ndarray:
    """The pseudo-inertias (n_b, 4, 4) of π (10·n_b,): ``J = [[Σ, h], [hᵀ, m]]`` per body, with
    ``Σ = ½ tr(I) 1 − I`` (= ∫ r rᵀ dm for a mass distribution), h = m c and I about the body
    frame's origin. J is linear in π, and positive definite exactly when the body is physically
    consistent: mass > 0, and principal moments about the centre of mass that are positive and
    satisfy the triangle inequality strictly."""
    p = _body_blocks(pi)
    j = np.empty((p.shape[0], 4, 4))
    m, h = p[:, 0], p[:, 1:4]
    i_xx, i_xy, i_yy, i_xz, i_yz, i_zz = p[:, 4:10].T
    half = 0.5 * (i_xx + i_yy + i_zz)
    j[:, 0, 0], j[:, 1, 1], j[:, 2, 2] = half - i_xx, half - i_yy, half - i_zz
    j[:, 0, 1] = j[:, 1, 0] = -i_xy
    j[:, 0, 2] = j[:, 2, 0] = -i_xz
    j[:, 1, 2] = j[:, 2, 1] = -i_yz
    j[:, :3, 3] = j[:, 3, :3] = h
    j[:, 3, 3] = m
    return j


def parameters_from_pseudo_inertia(j) -> np.ndarray:
    """π (10·n_b,) of the pseudo-inertias ``j`` (n_b, 4, 4) (symmetric; the inverse of
    :func:`pseudo_inertia`)."""
    j = np.asarray(j, dtype=float)
    if j.ndim != 3 or j.shape[1:] != (4, 4):
        raise ValueError(f"argument 'j' has shape {j.shape}, expected (n_b, 4, 4)")
    return np.einsum("kij,bij->bk", _J_TO_PI, j).reshape(-1)


def log_cholesky(pi) -> np.ndarray:
    """The log-Cholesky coordinates θ (n_b, 10) of the physically consistent π (10·n_b,):
    ``θ = (α, d₁, d₂, d₃, s₁₂, s₂₃, s₁₃, t₁, t₂, t₃)`` with ``J = U Uᵀ``,
    ``U = e^α [[e^d₁, s₁₂, s₁₃, t₁], [0, e^d₂, s₂₃, t₂], [0, 0, e^d₃, t₃], [0, 0, 0, 1]]``
    (so m = e^{2α} and t is the centre of mass). Raises ValueError naming the first body
    (0-based among the moving ones) whose pseudo-inertia is not positive definite."""
    j = pseudo_inertia(pi)
    # J = U Uᵀ with U upper triangular: the Cholesky factor of J with rows and columns reversed
    rev = j[:, ::-1, ::-1]
    ok = np.all(np.linalg.eigvalsh(rev) > 0.0, axis=1)
    if not np.all(ok):
        b = int(np.argmin(ok))
        raise ValueError(f"body {b}: the pseudo-inertia is not positive definite (not physically consistent): "
                         "no log-Cholesky coordinates")
    u = np.linalg.cholesky(rev)[:, ::-1, ::-1]
    scale = u[:, 3, 3]
    theta = np.empty((j.shape[0], 10))
    theta[:, 0] = np.log(scale)
    theta[:, 1:4] = np.log(np.diagonal(u, axis1=1, axis2=2)[:, :3] / scale[:, None])
    theta[:, 4] = u[:, 0, 1] / scale
    theta[:, 5] = u[:, 1, 2] / scale
    theta[:, 6] = u[:, 0, 2] / scale
    theta[:, 7:10] = u[:, :3, 3] / scale[:, None]
    return theta


def from_log_cholesky(theta, jacobian: bool = False):
    """π (10·n_b,) of log-Cholesky coordinates θ (n_b, 10) (see :func:`log_cholesky`): a
    physically consistent body for every finite θ. With ``jacobian``, also ∂π_b/∂θ_b
    (n_b, 10, 10), body by body (π_b depends on θ_b alone): ``dJ = dU Uᵀ + U dUᵀ``, with
    ∂U/∂α = U, ∂U/∂d_i = e^{α+d_i} E_ii and ∂U/∂(s or t) = e^α E (at its entry)."""
    theta = np.asarray(theta, dtype=float)
    if theta.ndim != 2 or theta.shape[1] != 10 or not np.all(np.isfinite(theta)):
        raise ValueError(f"argument 'theta' must be (n_b, 10) finite values, got shape {theta.shape}")
    nb = theta.shape[0]
    ea = np.exp(theta[:, 0])
    u = np.zeros((nb, 4, 4))
    du = np.zeros((nb, 10, 4, 4))
    for k in range(3):
        u[:, k, k] = ea * np.exp(theta[:, 1 + k])
        du[:, 1 + k, k, k] = u[:, k, k]
    for k, (i, jj) in enumerate([(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]):
        u[:, i, jj] = ea * theta[:, 4 + k]
        du[:, 4 + k, i, jj] = ea
    u[:, 3, 3] = ea
    du[:, 0] = u
    j = u @ np.swapaxes(u, 1, 2)
    pi = parameters_from_pseudo_inertia(j)
    if not jacobian:
        return pi
    dj = du @ np.swapaxes(u, 1, 2)[:, None]
    dj = dj + np.swapaxes(dj, 2, 3)
    dpi = np.einsum("kij,bnij->bkn", _J_TO_PI, dj)
    return pi, dpi


def _sym_log(s):
    """log S of symmetric positive definite S (n_b, 4, 4) and the pieces of its derivative:
    ``S = V diag(l) Vᵀ``; the divided differences G of log (``D log(S)[E] = V (G ∘ Vᵀ E V) Vᵀ``,
    Daleckii–Krein)."""
    l, vec = np.linalg.eigh(s)
    ll = np.log(l)
    logs = (vec * ll[:, None, :]) @ np.swapaxes(vec, 1, 2)
    li, lj = l[:, :, None], l[:, None, :]
    x = (li - lj) / lj
    close = np.abs(x) < 1e-6
    diff = np.where(close, 1.0, li - lj)
    g = np.where(close, 2.0 / (li + lj), np.log1p(np.where(close, 0.0, x)) / diff)
    return logs, vec, g


def geometric_distance(pi, pi0) -> np.ndarray:
    """The affine-invariant (Riemannian) distance of each body's pseudo-inertia from another's
    (n_b,): ``‖log(J₀^{-½} J J₀^{-½})‖_F`` (Lee & Park's geometric distance between rigid
    bodies: the same in every body frame and every unit of length or mass); π and π₀ (10·n_b,)
    both physically consistent."""
    j, j0 = pseudo_inertia(pi), pseudo_inertia(pi0)
    if j.shape != j0.shape:
        raise ValueError(f"arguments 'pi' and 'pi0' differ in length ({j.shape[0] * 10} and {j0.shape[0] * 10})")
    for name, x in (("pi", j), ("pi0", j0)):
        bad = np.linalg.eigvalsh(x)[:, 0] <= 0.0
        if np.any(bad):
            raise ValueError(f"argument '{name}': body {int(np.argmax(bad))} is not physically consistent")
    l0inv = np.linalg.inv(np.linalg.cholesky(j0))
    logs, _, _ = _sym_log(l0inv @ j @ np.swapaxes(l0inv, 1, 2))
    return np.linalg.norm(logs, axis=(1, 2))


#: a body's second moments about its centre of mass (the eigenvalues of Σ_c) are floored at this
#: fraction of its largest by :func:`consistent_prior`
PRIOR_MOMENT_FLOOR = 1e-2


def consistent_prior(pi) -> np.ndarray:
    """π (10·n_b,) with each body that is not physically consistent replaced by a near one that is
    (the prior of :func:`fit_consistent`; consistent bodies are kept as they are):

    - mass > 0: the same mass and centre of mass, and the second moments about the centre of
      mass along its principal axes (the eigenvalues of ``Σ_c = ½ tr(I_c) 1 − I_c``) floored at
      :data:`PRIOR_MOMENT_FLOOR` of the largest (a body whose moments are all ≤ 0 gets a ball of
      1 cm radius of gyration): the principal moments then satisfy the triangle inequality;
    - mass ≤ 0 (a massless link): a small ball at the frame's origin, 10⁻³ of the lightest
      massive body's mass (10⁻³ kg if none) and 1 cm radius of gyration.
    """
    p = _body_blocks(pi).copy()
    masses = p[:, 0]
    light = float(np.min(masses[masses > 0])) if np.any(masses > 0) else 1.0
    j = pseudo_inertia(p.reshape(-1))
    for b in range(p.shape[0]):
        if np.linalg.eigvalsh(j[b])[0] > 0.0:
            continue
        m = masses[b]
        if m > 0:
            c = p[b, 1:4] / m
            sig_c = j[b, :3, :3] - m * np.outer(c, c)
            l, vec = np.linalg.eigh(sig_c)
            top = float(l[-1])
            l = np.maximum(l, PRIOR_MOMENT_FLOOR * top) if top > 0 else np.full(3, m * 1e-4)
            sig_c = (vec * l) @ vec.T
        else:
            m, c, sig_c = 1e-3 * light, np.zeros(3), 1e-3 * light * 1e-4 / 2.0 * np.eye(3)
        j[b, :3, :3] = sig_c + m * np.outer(c, c)
        j[b, :3, 3] = j[b, 3, :3] = m * c
        j[b, 3, 3] = m
        p[b] = parameters_from_pseudo_inertia(j[b: b + 1])
    return p.reshape(-1)


def _projected(j, floor):
    """The nearest (Frobenius) pseudo-inertias with eigenvalues at least ``floor`` (n_b,)."""
    l, vec = np.linalg.eigh(j)
    l = np.maximum(l, floor[:, None])
    return (vec * l[:, None, :]) @ np.swapaxes(vec, 1, 2)


def _objective(x, rw, c, sigma, l0inv, sqrt_w):
    """The residuals of :func:`fit_consistent` at θ = x (10·n_b,) and their Jacobian: the data
    rows ``(R π(θ) − Qᵀ y) / σ`` (R (n, n) = ``rw``, Qᵀ y = ``c``), then per body the prior's
    ``√w · log(L₀⁻¹ J L₀⁻ᵀ)`` upper triangle (off-diagonal entries × √2, so that their squares
    sum to ‖log‖²_F; ``l0inv`` (n_b, 4, 4) = L₀⁻¹). (inf, None) where J is numerically singular."""
    n = rw.shape[1]
    nb = n // 10
    l0inv_t = np.swapaxes(l0inv, 1, 2)
    r_blocks = rw.reshape(n, nb, 10)
    th = x.reshape(nb, 10)
    pi, dpi = from_log_cholesky(th, jacobian=True)
    r_data = (rw @ pi - c) / sigma
    jac_data = np.einsum("nbk,bkl->nbl", r_blocks, dpi).reshape(n, n) / sigma
    s = l0inv @ pseudo_inertia(pi) @ l0inv_t
    l_s = np.linalg.eigvalsh(s) if np.all(np.isfinite(s)) else None
    if l_s is None or np.any(l_s[:, 0] <= 1e-14 * l_s[:, 3]) or not np.all(np.isfinite(r_data)):
        # a trial step to a J that rounding cannot tell from singular (or an overflow): an
        # infinite residual, which the solver answers with a shorter step
        return np.full(n + 10 * nb, np.inf), None
    logs, vec, g = _sym_log(s)
    r_prior = sqrt_w * (logs[:, _IU[0], _IU[1]] * _IU_WEIGHT).reshape(-1)
    # ∂J/∂θ_k = pseudo_inertia(∂π/∂θ_k) (J is linear in π), then ∂ log S by Daleckii–Krein
    dj = pseudo_inertia(np.swapaxes(dpi, 1, 2).reshape(-1)).reshape(nb, 10, 4, 4)
    ds = l0inv[:, None] @ dj @ l0inv_t[:, None]
    vt = np.swapaxes(vec, 1, 2)[:, None]
    dlog = vec[:, None] @ (g[:, None] * (vt @ ds @ vec[:, None])) @ vt
    blocks = sqrt_w * (dlog[:, :, _IU[0], _IU[1]] * _IU_WEIGHT)  # (nb, 10 θ, 10 entries)
    jac_prior = np.zeros((nb, 10, nb, 10))
    jac_prior[np.arange(nb), :, np.arange(nb), :] = np.swapaxes(blocks, 1, 2)
    return np.concatenate([r_data, r_prior]), np.vstack([jac_data, jac_prior.reshape(nb * 10, n)])


#: the largest condition number of a body's prior rows (10 × 10) that the covariance of
#: :func:`fit_consistent` inverts: beyond it fewer than about 4 of double precision's digits are left
COVARIANCE_CONDITION_LIMIT = 1e12


def _posterior_covariance(jac, dpi, bm, wb, sigma, body_names) -> tuple[np.ndarray, np.ndarray]:
    """The covariances of β (r, r) and π (n, n) at θ*, ``B D (JᵀJ)⁻¹ Dᵀ Bᵀ`` and
    ``D (JᵀJ)⁻¹ Dᵀ``, for J = ``jac`` (2n, n), the Jacobian of :func:`_objective`'s residual (n
    data rows, then 10 prior rows per body, which depend on that body's θ alone), D = ∂π/∂θ
    ``dpi`` (n_b, 10, 10), B = ``bm`` (r, n), the base regressor W_b = ``wb`` (N·nv, r) and σ;
    ``body_names`` (n_b,) name a body whose prior rows cannot be inverted.

    J's data rows are W D / σ with W = W_b B, so only the prior rows' blocks P_b are taken
    from ``jac``. In the coordinates z that whiten the prior, π − π* = F z with F =
    blockdiag(D_b P_b⁻¹), the data see only β − β* = H z, H = B F; with Hᵀ = Q R (QR, R (r, r))
    and the SVD ``W_b Rᵀ / σ = U S Vᵀ``, ``(I + Hᵀ A H)⁻¹ = (I − Q Qᵀ) + Q V (I + S²)⁻¹ Vᵀ Qᵀ``
    (A = W_bᵀ W_b / σ²), so that ``Σ_β = Rᵀ V (I + S²)⁻¹ Vᵀ R`` and ``Σ_π = F (…) Fᵀ``. Neither
    JᵀJ (condition: the square of J's, 1e20 when σ is far below the prior's scale) nor Σ_π's
    large unseen directions (the prior's spread, 1/w) enter Σ_β, which has the precision of
    the least-squares covariance for every w."""
    n = jac.shape[1]
    nb = n // 10
    idx = np.arange(nb)
    p_blocks = jac[n:].reshape(nb, 10, nb, 10)[idx, :, idx, :]  # (nb, 10 rows, 10 θ)
    cond = np.linalg.cond(p_blocks)
    bad = ~(cond < COVARIANCE_CONDITION_LIMIT)
    if np.any(bad):
        b = int(np.argmax(bad))
        raise ValueError(f"body '{body_names[b]}': the prior term's Jacobian at the fitted parameters has condition number "
                         f"{cond[b]:.3g} (above {COVARIANCE_CONDITION_LIMIT:.0e}): the consistent fit's covariance cannot be "
                         "resolved in double precision there (a body pushed to a nearly singular pseudo-inertia)")
    f_blocks = dpi @ np.linalg.inv(p_blocks)  # (nb, 10 π, 10 z): the prior's covariance of π_b is F_b F_bᵀ
    f = require("scipy.linalg", extra="identification", purpose="treedyn.identification").block_diag(*f_blocks)
    h = bm @ f
    qh, rh = np.linalg.qr(h.T)  # (n, r), (r, r)
    _, s, vt = np.linalg.svd(wb @ rh.T / sigma, full_matrices=False)
    shrink = 1.0 / np.sqrt(1.0 + s * s)
    t_beta = rh.T @ vt.T * shrink
    cov_beta = t_beta @ t_beta.T
    fq = f @ qh
    t_pi = fq @ vt.T * shrink
    cov_pi = f @ f.T - fq @ fq.T + t_pi @ t_pi.T
    return 0.5 * (cov_beta + cov_beta.T), 0.5 * (cov_pi + cov_pi.T)


@dataclass
class ConsistentFit(Fit):
    """A physically consistent fit (:func:`fit_consistent`): every field of :class:`Fit`, with
    ``pi`` the consistent parameters, ``beta = B pi`` their base parameters and ``residual_rms``
    their torque residual, and its own uncertainty:

    - ``covariance`` (r, r) and ``std`` (r,): the covariance of ``beta`` at the solution θ*, the
      Gauss–Newton (Laplace) approximation of the posterior of the regularised problem. With
      r(θ) the stacked residual that :func:`fit_consistent` minimises (the data rows in units of
      σ, then √w times the prior's log rows) and J = ∂r/∂θ at θ*, ``Σ_θ = (JᵀJ)⁻¹`` and, by the
      delta method through π(θ) (:func:`from_log_cholesky`, ∂π/∂θ = D),
      ``covariance = B D Σ_θ Dᵀ Bᵀ``. It is the posterior covariance of β when the torque
      noise is white Gaussian of standard deviation σ and the prior is the Gaussian that the
      prior term weighs (in the tangent space at J₀: standard deviation 1/√w on each diagonal
      entry of ``log(J₀^{-½} J J₀^{-½})``, 1/√(2w) on each one off it), linearised at θ*: it
      describes the error ``beta − β_true`` when the truth is as likely as the prior says (over
      noise and truths, not over the noise alone for one fixed prior, which would give the
      smaller ``Σ A Σ``, A below, about a biased mean). It is only as right as the prior: along
      directions the prior pins, a prior several of its own standard deviations from the truth
      (a geometric distance of several 1/√w) leaves the truth outside it.
    - ``pi_covariance`` (n, n): the covariance of ``pi``, ``D Σ_θ Dᵀ`` (the URDF is written
      from π). It has full rank: the directions torques cannot see have the prior's spread.

    How it compares with the least-squares one (``unconstrained.covariance``,
    ``σ² (W_bᵀ W_b)⁻¹ = A⁻¹``): J's data rows are ``W D / σ`` and its prior rows ``P D`` (P the
    prior rows' Jacobian in π), so ``Σ_π = (WᵀW/σ² + PᵀP)⁻¹`` and, with W = W_b B,
    ``covariance = (A + ((B (PᵀP)⁻¹ Bᵀ)⁻¹)⁻¹``: the data's information on β plus the prior's
    (the prior's covariance of π seen through B, inverted). So it is never larger than the
    least-squares covariance (σ the same: for noise-free data σ is floored, see ``sigma``, and
    both are rounding), and equal to it up to the relative size of the prior's
    information next to the data's: close where the prior is weak (w small or many samples)
    and the solution is inside the consistent set, away from its boundary (a pseudo-inertia
    far from singular). It is smaller along directions the prior pins (base parameters the
    torques barely excite), and along directions near the boundary of the consistent set: there
    P grows like the inverse of the pseudo-inertia's smallest eigenvalue (the log's
    derivative), so consistency itself pins them. Near that boundary the linearisation is only
    a first approximation (the exact posterior is cut off there, not Gaussian).

    Always of full rank: the prior rows alone are invertible (θ ↦ log(J₀^{-½} J(θ) J₀^{-½}) is a
    diffeomorphism body by body, w > 0), so JᵀJ is positive definite; it is computed in the
    coordinates that whiten the prior (``(I + KᵀK)⁻¹``, K the data rows over the prior rows,
    eigenvalues ≥ 1), never by inverting JᵀJ itself, so σ ≪ the prior's scale loses no
    precision. :func:`fit_consistent` raises ValueError naming the body when a body's prior
    rows are too ill-conditioned at θ* to be inverted in double precision (a pseudo-inverse
    would give such directions a zero variance, the opposite of the truth).

    Attributes:
        unconstrained: the least-squares :class:`Fit` it started from (its ``covariance`` and
            ``std`` are the least-squares ones).
        pi_covariance: the covariance of ``pi`` (n, n) (see above).
        theta: the log-Cholesky coordinates of ``pi`` (n_b, 10) (:func:`log_cholesky`).
        prior: the prior π₀ (n,) it was pulled toward (bodies that were not consistent projected).
        prior_weight: w, the weight of the prior (see :func:`fit_consistent`).
        sigma: σ (N·m or N), the torque noise the data term is divided by.
        moved_chi2: ``‖W_b (β − β̂)‖² / σ²``, how far β moved from the least-squares β̂ in its
            covariance's metric (the growth of the squared torque residual, in units of σ²).
        moved_std: ``max |β − β̂| / std``, the largest move of one base parameter in the
            least-squares standard deviations (``unconstrained.std``).
        prior_distance: :func:`geometric_distance` of each body from the prior (n_b,).
        evaluations: residual evaluations of the solver (both starts).
        start: the start whose solution was kept, ``"prior"`` or ``"least-squares"``.
        message: the solver's (scipy.optimize.least_squares) reason for stopping.
    """

    unconstrained: Fit
    pi_covariance: np.ndarray = field(repr=False)
    theta: np.ndarray
    prior: np.ndarray
    prior_weight: float
    sigma: float
    moved_chi2: float
    moved_std: float
    prior_distance: np.ndarray
    evaluations: int
    start: str
    message: str

    method: ClassVar[str] = "consistent"


_SOLVER = dict(method="dogbox", x_scale=1.0, ftol=1e-12, xtol=1e-12, gtol=1e-10)
_STAGE_FACTOR = 100.0
_NOISE_FLOOR = 1e-7
_START_FLOOR = 0.1


def fit_consistent(model, q, v, a, tau, base: BaseParameters | None = None, prior=None, prior_weight: float = 1.0,
                   max_evaluations: int = 1000, progress=None) -> ConsistentFit:
    """A physically consistent fit of the full parameters π (n,) from N samples: q (N, nq), v, a
    and τ (N, nv) (armature, ``base`` and ``prior`` as in :func:`fit`). Returns a
    :class:`ConsistentFit` whose ``pi`` passes :func:`physical_consistency` and can be written
    by :func:`urdf_with_parameters`.

    Every body's π is written in log-Cholesky coordinates θ (:func:`from_log_cholesky`), which
    give only physically consistent bodies, and θ (n_b, 10) minimises, without constraints
    (``scipy.optimize.least_squares``, its dogbox trust region, the analytic Jacobian)

        ‖τ − armature·a − W π(θ)‖² / σ²  +  w Σ_b ‖log(J₀_b^{-½} J_b(θ) J₀_b^{-½})‖²_F

    - The data term is in units of the noise: σ is the least-squares fit's residual standard
      deviation (at least 10⁻⁷ of the torques' RMS, for noise-free data, where the prior then
      moves the base parameters by ~10⁻¹¹ of the largest).
    - The prior term is the squared geometric distance (:func:`geometric_distance`) of each body
      from the prior's (``prior``, by default the model's parameters, made consistent by
      :func:`consistent_prior` where they are not). It fixes the directions that torques cannot
      see, where it alone acts, and is small next to N·nv data terms elsewhere.
      ``prior_weight`` w = 1 (default) is a Gaussian prior of unit standard deviation on each
      entry of that logarithm, counted like one torque sample's noise: the prior is believed
      to within about a factor e in every mass and second moment, which matters only where the
      data say little.
    - The solve runs σ down from the torques' RMS by factors of 100 (each stage from the last
      one's solution), from two starts: the prior, and the least-squares π (β̂ completed by the
      least change of the prior in the prior term's metric, each body's pseudo-inertia
      projected onto the positive definite ones, its eigenvalues floored at 0.1 of the prior
      body's smallest); the lower objective is kept.

    ``max_evaluations``: the limit of residual evaluations from one start; ``progress`` as in
    :func:`treedyn.simulate` (a bar of the evaluations, shown when the fit lasts over a second).

    The result's ``covariance`` (r, r), ``std`` (r,) and ``pi_covariance`` (n, n) are this
    problem's own, from the Jacobian of the residual above at the solution (see
    :class:`ConsistentFit` for what they are and when they equal the least-squares ones).

    Raises ValueError on arrays of the wrong shape (naming the argument), a weight that is not
    positive, a solver that stopped without converging from either start, or a solution where a
    body's prior rows are too ill-conditioned for its covariance (condition above
    :data:`COVARIANCE_CONDITION_LIMIT`, naming the body).
    """
    optimize = require("scipy.optimize", extra="identification", purpose="treedyn.identification.fit_consistent")
    if not (prior_weight > 0.0 and np.isfinite(prior_weight)):
        raise ValueError(f"argument 'prior_weight' must be a finite number > 0, got {prior_weight}")
    if max_evaluations < 1:
        raise ValueError(f"argument 'max_evaluations' must be at least 1, got {max_evaluations}")
    ls, w, wb, y, sigma2 = _least_squares(model, q, v, a, tau, base, prior)
    base = ls.base
    prior = model.inertial_parameters() if prior is None else np.asarray(prior, dtype=float)
    n = prior.size
    nb = n // 10
    # the data term through the QR of W: ‖W π − y‖² = ‖R π − Qᵀ y‖² + const
    qw, rw = np.linalg.qr(w, mode="reduced")
    c = qw.T @ y
    rms_y = float(np.sqrt(np.mean(y ** 2)))
    sigma = max(float(np.sqrt(sigma2)), _NOISE_FLOOR * rms_y, 1e-300)
    # the prior, made consistent where it is not
    prior = consistent_prior(prior)
    j0 = pseudo_inertia(prior)
    l0 = np.linalg.eigvalsh(j0)
    l0inv = np.linalg.inv(np.linalg.cholesky(j0))
    l0inv_t = np.swapaxes(l0inv, 1, 2)
    # the start: the least-squares β̂ completed into a π by the least change of the prior in the
    # prior term's metric at π₀ (‖M (π − π₀)‖, M the linear map π ↦ L₀⁻¹ J(π) L₀⁻ᵀ's entries:
    # each body changed in proportion to its own size, not in raw units), then each body's
    # pseudo-inertia projected onto the positive definite ones
    unit = pseudo_inertia(np.eye(10).reshape(-1))  # (10, 4, 4): J of each unit π_b
    m_blocks = (l0inv[:, None] @ unit[None] @ l0inv_t[:, None])[:, :, _IU[0], _IU[1]] * _IU_WEIGHT  # (nb, k, entry)
    m_inv = np.linalg.inv(np.swapaxes(m_blocks, 1, 2))  # (nb, 10, 10): entries -> π_b
    m_inv_full = require("scipy.linalg", extra="identification", purpose="treedyn.identification").block_diag(*m_inv)
    bm = base.matrix
    start = prior + m_inv_full @ np.linalg.lstsq(bm @ m_inv_full, ls.beta - bm @ prior, rcond=None)[0]
    theta0 = log_cholesky(parameters_from_pseudo_inertia(_projected(pseudo_inertia(start), _START_FLOOR * l0[:, 0])))
    sqrt_w = np.sqrt(prior_weight)
    cache: dict[str, Any] = {}
    callback, close_bar = _progress_callback(progress, max_evaluations, "fitting", "evaluation")

    def evaluate(x):
        key = (x.tobytes(), cache["sigma"])
        if cache.get("key") == key:
            return cache["r"], cache["jac"]
        r, jac = _objective(x, rw, c, cache["sigma"], l0inv, sqrt_w)
        if jac is None:
            return r, None
        cache.update(key=key, r=r, jac=jac)
        cache["evaluations"] = cache.get("evaluations", 0) + 1
        if callback is not None:
            # both starts together may take more than max_evaluations: the bar stops at its end
            callback(min(1.0, cache["evaluations"] / max_evaluations))
        return r, jac

    # continuation in σ: from the torques' RMS (data and prior about balanced) down to σ by
    # factors of 100, each stage from the last one's solution (a direct start at a small σ leaves
    # the trust region crawling along the data term's steep valley)
    stages = [sigma]
    while stages[-1] * _STAGE_FACTOR < max(sigma, rms_y):
        stages.append(stages[-1] * _STAGE_FACTOR)
    total = 0

    def solve(x, budget):
        nonlocal total
        sol, used = None, 0
        for sig in stages[::-1]:
            cache["sigma"] = sig
            sol = optimize.least_squares(lambda x: evaluate(x)[0], x, jac=lambda x: evaluate(x)[1],
                                         **_SOLVER, max_nfev=max(1, budget - used))
            used += sol.nfev
            x = sol.x
            if sol.status <= 0:
                break
        total += used
        return sol

    # two starts, the lower objective kept: the prior itself, then the projected least-squares
    # solution with at most 3× the evaluations the first took (from the second the trust region
    # can zig-zag for long: 1000 evaluations without converging on the MJCF humanoid, where the
    # prior's start took 21; where both converged they met at the same minimum)
    try:
        first = solve(log_cholesky(prior).reshape(-1), max_evaluations)
        sols = [first, solve(theta0.reshape(-1), min(max_evaluations, 3 * total + 30))]
    finally:
        if callback is not None:
            callback(1.0)
        close_bar()
    good = [s for s in sols if s.status > 0]
    if not good:
        raise ValueError(f"the consistent fit did not converge in {total} evaluations ({sols[-1].message}); "
                         "raise 'max_evaluations'")
    sol = min(good, key=lambda s: s.cost)
    x = sol.x
    start_used = "prior" if sol is sols[0] else "least-squares"
    theta = x.reshape(nb, 10)
    pi = from_log_cholesky(theta)
    beta = base.of(pi)
    d = beta - ls.beta
    moved = float(np.sum((wb @ d) ** 2)) / sigma ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        moved_std = float(np.max(np.where(ls.std > 0, np.abs(d) / ls.std, 0.0), initial=0.0))
    # the covariance at θ*: the Jacobian of the final stage's residual (the data rows in units of σ)
    _, jac = _objective(x, rw, c, sigma, l0inv, sqrt_w)
    if jac is None:
        raise ValueError("the consistent fit's solution has a pseudo-inertia that rounding cannot tell from singular: "
                         "no covariance can be given there")
    cov, pi_cov = _posterior_covariance(jac, from_log_cholesky(theta, jacobian=True)[1], bm, wb, sigma,
                                        model.body_names[1:])
    return ConsistentFit(base=base, beta=beta, covariance=cov, std=np.sqrt(np.maximum(np.diag(cov), 0.0)), pi=pi,
                         residual_rms=float(np.sqrt(np.mean((y - w @ pi) ** 2))), n_samples=ls.n_samples,
                         consistency=physical_consistency(model, pi), unconstrained=ls, pi_covariance=pi_cov,
                         theta=theta, prior=prior,
                         prior_weight=float(prior_weight), sigma=sigma, moved_chi2=moved, moved_std=moved_std,
                         prior_distance=geometric_distance(pi, prior), evaluations=int(total), start=start_used,
                         message=str(sol.message))


_ONE_COORDINATE = {"revolute", "continuous", "prismatic", "hinge", "slide"}


def fourier_excitation(model, t, harmonics: int = 5, base_frequency: float = 0.2, amplitude: float = 0.5,
                       seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A periodic excitation trajectory (Swevers' finite Fourier series) for a model whose joints
    all have one coordinate: per coordinate ``q(t) = q_mid + Σ_k (a_k sin(k ω t) − b_k cos(k ω t)) /
    (k ω)`` with ω = 2π·base_frequency, random coefficients (seeded) scaled so that each joint
    moves at most ``amplitude`` (rad or m) from ``q_mid`` (the middle of its limits, 0 where
    unbounded) and stays inside its limits. Returns (q, v, a), each (N, nv), at times t (N,)."""
    kinds = set(model.joint_types)
    if model.nq != model.nv or not kinds <= _ONE_COORDINATE:
        raise ValueError(f"fourier_excitation needs one-coordinate joints only; this model has {sorted(kinds - _ONE_COORDINATE)}")
    t = np.asarray(t, dtype=float)
    rng = np.random.default_rng(seed)
    lo, hi = model.lower_position_limit, model.upper_position_limit
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi), 0.0)
    room = np.where(np.isfinite(lo) & np.isfinite(hi), 0.45 * (hi - lo), np.inf)
    reach = np.minimum(amplitude, room)
    w = 2.0 * np.pi * base_frequency
    k = np.arange(1, harmonics + 1)
    a_k, b_k = rng.normal(size=(2, model.nv, harmonics))
    # the bound Σ (|a_k| + |b_k|) / (k ω) on |q − q_mid| is scaled to the reach
    bound = np.sum((np.abs(a_k) + np.abs(b_k)) / (k * w), axis=1)
    s = (reach / bound)[:, None]
    a_k, b_k = a_k * s, b_k * s
    phase = w * np.outer(t, k)  # (N, H)
    sin, cos = np.sin(phase), np.cos(phase)
    q = mid + (sin @ (a_k / (k * w)).T) - (cos @ (b_k / (k * w)).T)
    v = cos @ a_k.T + sin @ b_k.T
    a = -(sin @ (a_k * k * w).T) + cos @ (b_k * k * w).T
    return q, v, a


def _fmt(x: float) -> str:
    return repr(float(x))


def urdf_with_parameters(model, pi) -> str:
    """The URDF the model was read from, with the inertial parameters ``pi``
    (10·(n_bodies − 1),): each moving body's parameters go to the ``<inertial>`` of its link (the
    child link of its joint: mass, centre of mass as the origin, the rotational inertia about it in
    the link's axes), the links welded to it get a zero ``<inertial>``; everything else (joints,
    visuals, the root's links) is kept. Loading the text with the model's options (floating_base,
    mimic) gives a model whose ``inertial_parameters()`` equal ``pi`` to rounding.

    Raises ValueError when the model was not read from URDF or a body's parameters cannot be
    written as a URDF inertia (mass not positive, or a rotational inertia about the centre of mass
    that is not positive semi-definite; see :func:`physical_consistency`).
    """
    xml = model.urdf_xml
    if xml is None:
        raise ValueError("urdf_with_parameters needs a model read from URDF (this one was not)")
    pi = np.asarray(pi, dtype=float)
    n = 10 * (model.n_bodies - 1)
    if pi.shape != (n,) or not np.all(np.isfinite(pi)):
        raise ValueError(f"argument 'pi' must be ({n},) finite values (10 per moving body), got shape {pi.shape}")
    root = ET.fromstring(xml)
    links = {el.get("name"): el for el in root.findall("link")}
    frame_body = dict(zip(model.frame_names, model.frame_bodies))
    for b, body in enumerate(model.body_names[1:], start=1):
        p = pi[10 * (b - 1): 10 * b]
        m, h = p[0], p[1:4]
        if not m > 0:
            raise ValueError(f"body '{body}': mass {m:.6g} is not positive: no URDF <inertial> can hold it")
        c = h / m
        i_o = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
        i_c = i_o - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
        e = np.linalg.eigvalsh(i_c)
        if e[0] < -1e-9 * max(abs(e[2]), 1e-300):
            raise ValueError(f"body '{body}': the rotational inertia about the centre of mass is not positive "
                             f"semi-definite (principal moments {e[0]:.6g}, {e[1]:.6g}, {e[2]:.6g})")
        for name, fb in frame_body.items():
            if fb != b or name not in links:
                continue
            link = links[name]
            for old in link.findall("inertial"):
                link.remove(old)
            inertial = ET.Element("inertial")
            if name == body:
                ET.SubElement(inertial, "origin", xyz=" ".join(_fmt(x) for x in c), rpy="0 0 0")
                ET.SubElement(inertial, "mass", value=_fmt(m))
                ET.SubElement(inertial, "inertia", ixx=_fmt(i_c[0, 0]), ixy=_fmt(i_c[0, 1]), ixz=_fmt(i_c[0, 2]),
                              iyy=_fmt(i_c[1, 1]), iyz=_fmt(i_c[1, 2]), izz=_fmt(i_c[2, 2]))
            else:  # welded to the body: its mass is in the body's parameters now
                ET.SubElement(inertial, "mass", value="0")
                ET.SubElement(inertial, "inertia", ixx="0", ixy="0", ixz="0", iyy="0", iyz="0", izz="0")
            link.insert(0, inertial)
    return ET.tostring(root, encoding="unicode")
