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

Needs scipy (``scipy.linalg.qr`` with pivoting): ``pip install 'treedyn[identification]'``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._optional import require

__all__ = [
    "BaseParameters",
    "Fit",
    "Consistency",
    "parameter_names",
    "stacked_regressor",
    "base_parameters",
    "fit",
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

    def confidence(self, k: float = 3.0) -> np.ndarray:
        """Half-widths ``k · std`` of the intervals around β̂ (r,)."""
        return k * self.std


def fit(model, q, v, a, tau, base: BaseParameters | None = None, prior=None) -> Fit:
    """Least-squares estimate of the base parameters from N samples: q (N, nq), v, a and τ
    (N, nv). The model's armature is taken as known (``armature · a`` is taken off τ);
    joint friction and damping are not modelled. ``base`` defaults to
    ``base_parameters(model)``; ``prior`` (n,) to ``model.inertial_parameters()``.
    """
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
    return Fit(base=base, beta=beta, covariance=cov, std=np.sqrt(np.maximum(np.diag(cov), 0.0)), pi=pi,
               residual_rms=float(np.sqrt(np.mean((y - w @ pi) ** 2))), n_samples=n_s,
               consistency=physical_consistency(model, pi))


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
