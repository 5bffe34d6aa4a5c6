"""Analytical derivatives, linearised steps and the LQR helpers, from Python: against central finite
differences on the manifold, batched against single calls, and the Riccati solution against its
equation. (Pinocchio's computeRNEADerivatives/computeABADerivatives: tests/test_pinocchio.py.)"""

from __future__ import annotations

import re

import numpy as np
import pytest

import treedyn as td

H = 1e-6


def _rel(x, ref) -> float:
    return float(np.max(np.abs(x - ref)) / max(1.0, np.max(np.abs(ref))))


def _fd_q(model, f, q):
    """Central differences of f along integrate(q, ±h e_k), one column per tangent direction."""
    return np.column_stack(
        [(f(model.integrate(q, e * H)) - f(model.integrate(q, -e * H))) / (2 * H) for e in np.eye(model.nv)]
    )


def _fd_x(f, x):
    return np.column_stack([(f(x + e * H) - f(x - e * H)) / (2 * H) for e in np.eye(len(x))])


@pytest.fixture(params=["arm7", "arm7_floating", "planar_base", "tree", "ball_humanoid_floating"])
def model(request):
    if request.param == "arm7_floating":
        return td.load("arm7", floating_base=True).with_armature(0.05)
    if request.param == "ball_humanoid_floating":
        return td.load("ball_humanoid", floating_base=True)
    return td.load(request.param)


def _state(model, seed):
    rng = np.random.default_rng(seed)
    return model.random_configuration(seed=seed), rng.normal(size=model.nv), rng.normal(size=model.nv)


def test_rnea_derivatives_match_finite_differences(model):
    q, v, a = _state(model, 1)
    W = np.random.default_rng(2).normal(size=(model.n_bodies, 6))
    for f_ext in (None, W):
        dq, dv, M = model.rnea_derivatives(q, v, a, f_ext=f_ext)
        assert _rel(dq, _fd_q(model, lambda x: model.rnea(x, v, a, f_ext=f_ext), q)) < 1e-6
        assert _rel(dv, _fd_x(lambda x: model.rnea(q, x, a, f_ext=f_ext), v)) < 1e-6
        np.testing.assert_allclose(M, model.crba(q), rtol=0, atol=1e-12)


def test_aba_derivatives_match_finite_differences(model):
    q, v, tau = _state(model, 3)
    dq, dv, Minv = model.aba_derivatives(q, v, tau)
    assert _rel(dq, _fd_q(model, lambda x: model.aba(x, v, tau), q)) < 1e-6
    assert _rel(dv, _fd_x(lambda x: model.aba(q, x, tau), v)) < 1e-6
    np.testing.assert_array_equal(Minv, model.inverse_mass_matrix(q))
    # the identity the derivation rests on, from independent pieces: dq̈/dq = -M⁻¹ dτ/dq at q̈
    a = model.aba(q, v, tau)
    np.testing.assert_allclose(dq, -Minv @ model.rnea_derivatives(q, v, a)[0], rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("reference", ["local", "world", "local_world_aligned"])
def test_frame_velocity_derivatives_match_finite_differences(model, reference):
    q, v, _ = _state(model, 6)
    name = model.frame_names[-1]
    dq, dv = model.frame_velocity_derivatives(q, v, name, reference)
    np.testing.assert_allclose(dv, model.jacobian(q, name, reference), rtol=0, atol=1e-14)
    assert _rel(dq, _fd_q(model, lambda x: model.jacobian(x, name, reference) @ v, q)) < 1e-6


def test_gravity_derivatives_match_finite_differences(model):
    q = model.random_configuration(seed=9)
    assert _rel(model.gravity_derivatives(q), _fd_q(model, model.gravity_forces, q)) < 1e-6


def test_batched_derivatives_equal_single_calls(model):
    n = 40  # above the parallel threshold
    Q = np.stack([model.random_configuration(seed=s) for s in range(n)])
    rng = np.random.default_rng(4)
    V, T = rng.normal(size=(n, model.nv)), rng.normal(size=(n, model.nv))
    for batched, single in (
        (model.rnea_derivatives(Q, V, T), lambda k: model.rnea_derivatives(Q[k], V[k], T[k])),
        (model.aba_derivatives(Q, V, T), lambda k: model.aba_derivatives(Q[k], V[k], T[k])),
        (model.linearize_step(Q, V, T, 1e-3), lambda k: model.linearize_step(Q[k], V[k], T[k], 1e-3)),
        (model.step(Q, V, T, 1e-3), lambda k: model.step(Q[k], V[k], T[k], 1e-3)),
    ):
        for k in (0, 17, n - 1):
            for x, y in zip(batched, single(k)):
                np.testing.assert_array_equal(x[k], y)


@pytest.mark.parametrize("integrator", ["euler", "semi_implicit_euler", "rk4"])
def test_linearize_step_matches_finite_differences_of_step(model, integrator):
    q, v, tau = _state(model, 5)
    dt = 0.01
    nv = model.nv
    A, B = td.linearize_step(model, q, v, tau, dt, integrator)
    assert A.shape == (2 * nv, 2 * nv) and B.shape == (2 * nv, nv)
    q1, v1 = model.step(q, v, tau, dt, integrator)

    def x_next(dx, dtau=np.zeros(nv)):
        qn, vn = model.step(model.integrate(q, dx[:nv]), v + dx[nv:], tau + dtau, dt, integrator)
        return np.concatenate([model.difference(q1, qn), vn - v1])

    assert _rel(A, _fd_x(x_next, np.zeros(2 * nv))) < 1e-6
    assert _rel(B, _fd_x(lambda u: x_next(np.zeros(2 * nv), u), np.zeros(nv))) < 1e-6


def test_step_is_the_step_of_simulate():
    m = td.load("arm7").with_armature(0.1)
    q0 = m.random_configuration(seed=7)
    traj = td.simulate(m, q0, np.zeros(m.nv), t_span=(0.0, 0.01), dt=1e-3, integrator="rk4")
    q, v = q0, np.zeros(m.nv)
    for k in range(1, len(traj.t)):
        q, v = m.step(q, v, np.zeros(m.nv), traj.t[k] - traj.t[k - 1], "rk4")
    np.testing.assert_array_equal(q, traj.q[-1])
    np.testing.assert_array_equal(v, traj.v[-1])


def test_derivative_arguments_are_checked():
    m = td.load("arm7")
    q, z = m.neutral(), np.zeros(m.nv)
    with pytest.raises(ValueError, match=r"argument 'v' has shape \(3,\), expected \(7,\) or \(n, 7\)"):
        m.rnea_derivatives(q, z[:3], z)
    with pytest.raises(ValueError, match="argument 'tau' holds a non-finite value"):
        m.aba_derivatives(q, z, z + np.nan)
    with pytest.raises(ValueError, match="fixed-step integrator"):
        m.linearize_step(q, z, z, 0.01, "dopri5")
    with pytest.raises(ValueError, match="'midpoint' is not one of"):
        m.step(q, z, z, 0.01, "midpoint")


def test_dlqr_solves_the_riccati_equation():
    rng = np.random.default_rng(8)
    n, m_ = 6, 2
    A = rng.normal(size=(n, n)) * 0.6
    B = rng.normal(size=(n, m_))
    Q, R = np.eye(n), np.diag([0.5, 2.0])
    K, P = td.dlqr(A, B, Q, R)
    res = A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A) + Q - P
    assert np.max(np.abs(res)) < 1e-9 * np.max(np.abs(P))
    assert np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1.0
    # the same P by plain value iteration of the Riccati recursion (independent, slow)
    X = Q.copy()
    for _ in range(5000):
        X = A.T @ X @ A - A.T @ X @ B @ np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A) + Q
    np.testing.assert_allclose(P, X, rtol=1e-8)


def test_dlqr_refuses_what_it_cannot_stabilise():
    """Every message of dlqr (and dare), word for word those of the former doubling iteration."""
    A = np.diag([1.5, 0.5])
    B = np.array([[0.0], [1.0]])  # the unstable mode is not actuated
    no = "the Riccati iteration did not converge: is (A, B) stabilisable and (A, Q) detectable?"
    with pytest.raises(ValueError, match=re.escape(no)):
        td.dlqr(A, B, np.eye(2), np.eye(1))
    with pytest.raises(ValueError, match=re.escape(no)):  # a unit-circle mode that no input reaches
        td.dlqr(np.diag([1.0, 0.5]), B, np.eye(2), np.eye(1))
    with pytest.raises(ValueError, match="^argument 'R' must be symmetric positive definite$"):
        td.dlqr(np.eye(2), np.eye(2), np.eye(2), -np.eye(2))
    with pytest.raises(ValueError, match=r"^argument 'Q' has shape \(3, 3\), expected \(2, 2\)$"):
        td.dlqr(np.eye(2), np.eye(2), np.eye(3), np.eye(2))
    with pytest.raises(ValueError, match=r"^argument 'A' has shape \(2, 3\), expected a square matrix$"):
        td.dlqr(np.ones((2, 3)), np.eye(2), np.eye(2), np.eye(2))
    with pytest.raises(ValueError, match=r"^argument 'B' has shape \(3, 1\), expected \(2, m\)$"):
        td.dlqr(np.eye(2), np.ones((3, 1)), np.eye(2), np.eye(1))
    with pytest.raises(ValueError, match=r"^argument 'R' has shape \(2, 2\), expected \(1, 1\)$"):
        td.dlqr(np.eye(2), np.ones((2, 1)), np.eye(2), np.eye(2))
    with pytest.raises(ValueError, match="^argument 'A' holds a non-finite value$"):
        td.dlqr(np.diag([1.0, np.nan]), np.eye(2), np.eye(2), np.eye(2))
    with pytest.raises(ValueError, match="^argument 'Q' holds a non-finite value$"):
        td.control.dare(np.eye(2), np.eye(2), np.diag([1.0, np.inf]), np.eye(2))


def _dare_by_doubling(A, B, Q, R, tol=1e-12, max_iter=100):
    """The structured doubling iteration that treedyn.control.dare ran before it called SciPy
    (kept here as the reference): H_k converges quadratically to the stabilising P."""
    Ak, Gk, Hk, eye = A.copy(), B @ np.linalg.solve(R, B.T), 0.5 * (Q + Q.T), np.eye(len(A))
    for _ in range(max_iter):
        W = eye + Gk @ Hk
        WA, WG = np.linalg.solve(W, Ak), np.linalg.solve(W, Gk)
        H_next = Hk + Ak.T @ Hk @ WA
        Gk = Gk + Ak @ WG @ Ak.T
        Ak = Ak @ WA
        H_next = 0.5 * (H_next + H_next.T)
        done = np.max(np.abs(H_next - Hk)) <= tol * max(1.0, np.max(np.abs(H_next)))
        Hk = H_next
        if done:
            return Hk
    raise AssertionError("the reference doubling iteration did not converge")


def test_dlqr_equals_the_former_doubling_iteration_on_the_lqr_example():
    """examples/lqr_push.py's design (arm7 holding a pose, one RK4 step of 1 ms, 14 states) and a
    random system: K and P of SciPy's solver equal those of the former doubling iteration."""
    m = td.load("arm7").with_armature(0.1)
    nv = m.nv
    q_star = np.array([0.0, 0.6, 0.0, -1.0, 0.0, 0.8, 0.0])
    A, B = td.linearize_step(m, q_star, np.zeros(nv), m.gravity_forces(q_star), 1e-3, "rk4")
    rng = np.random.default_rng(3)
    cases = [(A, B, np.diag([100.0] * nv + [1.0] * nv), 0.01 * np.eye(nv)),
             (rng.normal(size=(5, 5)), rng.normal(size=(5, 2)), np.eye(5), np.diag([0.5, 2.0]))]
    for A, B, Q, R in cases:
        K, P = td.dlqr(A, B, Q, R)
        P_ref = _dare_by_doubling(A, B, Q, R)
        K_ref = np.linalg.solve(R + B.T @ P_ref @ B, B.T @ P_ref @ A)
        assert _rel(P, P_ref) < 1e-9 and _rel(K, K_ref) < 1e-9, (_rel(P, P_ref), _rel(K, K_ref))
        np.testing.assert_array_equal(P, P.T)


def test_lqr_holds_an_arm_against_a_push():
    """The closed loop of the example: the linearised model's LQR, run on the nonlinear step,
    rejects a push and settles back on the pose."""
    m = td.load("arm7").with_armature(0.1)
    nv, dt = m.nv, 1e-3
    q_star = np.array([0.0, 0.6, 0.0, -1.0, 0.0, 0.8, 0.0])
    tau_star = m.gravity_forces(q_star)
    A, B = td.linearize_step(m, q_star, np.zeros(nv), tau_star, dt, "rk4")
    K, _ = td.dlqr(A, B, np.diag([100.0] * nv + [1.0] * nv), 0.01 * np.eye(nv))
    assert np.max(np.abs(np.linalg.eigvals(A - B @ K))) < 1.0
    q, v = q_star.copy(), np.zeros(nv)
    push = {"link7": np.array([0.0, 0.0, 0.0, 16.0, 12.0, 0.0])}  # 20 N across the link for 50 ms
    peak = 0.0
    for k in range(3000):
        x = np.concatenate([m.difference(q_star, q), v])
        tau = tau_star - K @ x
        q, v = m.step(q, v, tau, dt, "rk4", f_ext=push if k < 50 else None)
        peak = max(peak, np.max(np.abs(x[:nv])))
    assert 1e-3 < peak < 0.5  # it moved, and not far
    assert np.max(np.abs(m.difference(q_star, q))) < 1e-4 and np.max(np.abs(v)) < 1e-3


def test_the_lqr_example_runs(tmp_path):
    pytest.importorskip("matplotlib")
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parent.parent / "examples" / "lqr_push.py"
    out = tmp_path / "lqr.png"
    r = subprocess.run([sys.executable, str(script), "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "closed-loop spectral radius" in r.stdout and "final deviation" in r.stdout
    assert out.stat().st_size > 10_000
