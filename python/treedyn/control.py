"""Control design on treedyn's discrete-time model: linearised steps and the discrete LQR.

``linearize_step`` gives ``(A, B)`` of one integrator step, exact derivatives of the step that
``simulate`` and ``Model.step`` take (analytical ABA derivatives chained through the integrator's
stages), with the state ``x = (δq, δv)`` in the tangent space (δq of size nv, applied by
``integrate(q, δq)``). ``dlqr`` turns ``(A, B)`` and quadratic weights into the optimal feedback
``δτ = -K δx``.
"""

from __future__ import annotations

import numpy as np

from ._core import Model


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


def dare(A, B, Q, R, tol: float = 1e-12, max_iter: int = 100) -> np.ndarray:
    """The stabilising solution P of the discrete algebraic Riccati equation
    ``P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q`` by the structured doubling algorithm (quadratic
    convergence). A (n, n), B (n, m), Q (n, n) symmetric positive semi-definite, R (m, m)
    symmetric positive definite. Raises ValueError when it does not converge (e.g. (A, B) not
    stabilisable) or the residual of the equation is not small."""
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
    Ak = A.copy()
    Gk = B @ np.linalg.solve(R, B.T)
    Hk = 0.5 * (Q + Q.T)
    eye = np.eye(n)
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging iteration is reported below
        P = _doubling(Ak, Gk, Hk, eye, tol, max_iter)
    if P is not None:
        S = R + B.T @ P @ B
        res = A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(S, B.T @ P @ A) + Q - P
        if np.max(np.abs(res)) <= 1e-8 * max(1.0, np.max(np.abs(P))):
            return P
    raise ValueError("the Riccati iteration did not converge: is (A, B) stabilisable and (A, Q) detectable?")


def _doubling(Ak, Gk, Hk, eye, tol: float, max_iter: int):
    """The structured doubling iteration; H_k converges to P (None when it diverges)."""
    for _ in range(max_iter):
        W = eye + Gk @ Hk
        try:
            WA = np.linalg.solve(W, Ak)
            WG = np.linalg.solve(W, Gk)
        except np.linalg.LinAlgError:
            return None
        H_next = Hk + Ak.T @ Hk @ WA
        Gk = Gk + Ak @ WG @ Ak.T
        Ak = Ak @ WA
        H_next = 0.5 * (H_next + H_next.T)
        if not np.all(np.isfinite(H_next)):
            break
        done = np.max(np.abs(H_next - Hk)) <= tol * max(1.0, np.max(np.abs(H_next)))
        Hk = H_next
        if done:
            return Hk
    return None


def dlqr(A, B, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """Discrete-time LQR: the gain K (m, n) minimising ``Σ xᵀQx + uᵀRu`` for ``x⁺ = A x + B u``
    with ``u = −K x``, and the cost-to-go matrix P (n, n) of :func:`dare`."""
    P = dare(A, B, Q, R)
    B = np.asarray(B, dtype=float)
    K = np.linalg.solve(np.asarray(R, dtype=float) + B.T @ P @ B, B.T @ P @ np.asarray(A, dtype=float))
    return K, P
