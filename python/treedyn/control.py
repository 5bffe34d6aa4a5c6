"""Control design on treedyn's discrete-time model: linearised steps and the discrete LQR.

``linearize_step`` gives ``(A, B)`` of one integrator step, exact derivatives of the step that
``simulate`` and ``Model.step`` take (analytical ABA derivatives chained through the integrator's
stages), with the state ``x = (δq, δv)`` in the tangent space (δq of size nv, applied by
``integrate(q, δq)``). ``dlqr`` turns ``(A, B)`` and quadratic weights into the optimal feedback
``δτ = -K δx``; the Riccati equation is solved by SciPy (the ``control`` extra).
"""

from __future__ import annotations

import numpy as np

from ._core import Model
from ._optional import require


def linearize_step(
    model: Model, q, v, tau, dt: float, integrator: str = "rk4", joint_dynamics: bool = False, f_ext=None
) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of one step ``x⁺ = f(x, τ)`` of a fixed-step integrator ('euler',
    'semi_implicit_euler', 'rk4') under constant τ: A (2nv, 2nv), B (2nv, nv), with
    ``(δq⁺; δv⁺) = A (δq; δv) + B δτ``; batched over a leading axis like every state function.
    Same as ``model.linearize_step(...)``."""
    return model.linearize_step(q, v, tau, dt, integrator, joint_dynamics, f_ext)


def _square(x, n: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (n, n):
        raise ValueError(f"argument '{name}' has shape {a.shape}, expected ({n}, {n})")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"argument '{name}' holds a non-finite value")
    return a


def dare(A, B, Q, R) -> np.ndarray:
    """The stabilising solution P (n, n) of the discrete algebraic Riccati equation
    ``P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q``, by SciPy's
    :func:`scipy.linalg.solve_discrete_are` (the ``control`` extra: ``pip install
    'treedyn[control]'``). A (n, n), B (n, m), Q (n, n) symmetric positive semi-definite (its
    symmetric part is used), R (m, m) symmetric positive definite. Raises ValueError naming the
    argument for a wrong shape, a non-finite value or an R that is not positive definite, and
    when there is no stabilising solution (e.g. (A, B) not stabilisable) or the residual of the
    equation is not small."""
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"argument 'A' has shape {A.shape}, expected a square matrix")
    n = A.shape[0]
    A = _square(A, n, "A")
    B = np.asarray(B, dtype=float)
    if B.ndim != 2 or B.shape[0] != n:
        raise ValueError(f"argument 'B' has shape {B.shape}, expected ({n}, m)")
    m = B.shape[1]
    Q = _square(Q, n, "Q")
    R = _square(R, m, "R")
    try:
        np.linalg.cholesky(0.5 * (R + R.T))
    except np.linalg.LinAlgError:
        raise ValueError("argument 'R' must be symmetric positive definite") from None
    linalg = require("scipy.linalg", extra="control", purpose="treedyn.control.dare (and dlqr)")
    try:
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # a failure is reported below
            P = linalg.solve_discrete_are(A, B, 0.5 * (Q + Q.T), 0.5 * (R + R.T))
    except (np.linalg.LinAlgError, ValueError):
        P = None
    if P is not None and np.all(np.isfinite(P)):
        P = 0.5 * (P + P.T)
        S = R + B.T @ P @ B
        res = A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(S, B.T @ P @ A) + Q - P
        # stabilising: the closed loop A − B K has its eigenvalues inside the unit circle
        K = np.linalg.solve(S, B.T @ P @ A)
        stable = n == 0 or np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1.0
        if stable and np.max(np.abs(res), initial=0.0) <= 1e-8 * max(1.0, np.max(np.abs(P), initial=0.0)):
            return P
    raise ValueError("the Riccati iteration did not converge: is (A, B) stabilisable and (A, Q) detectable?")


def dlqr(A, B, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """Discrete-time LQR: the gain K (m, n) minimising ``Σ xᵀQx + uᵀRu`` for ``x⁺ = A x + B u``
    with ``u = −K x``, and the cost-to-go matrix P (n, n) of :func:`dare`. A (n, n), B (n, m),
    Q (n, n), R (m, m). Needs SciPy (``pip install 'treedyn[control]'``; without it
    :class:`treedyn.MissingExtraError`, an ImportError, says so); the errors are :func:`dare`'s."""
    P = dare(A, B, Q, R)
    B = np.asarray(B, dtype=float)
    K = np.linalg.solve(np.asarray(R, dtype=float) + B.T @ P @ B, B.T @ P @ np.asarray(A, dtype=float))
    return K, P
