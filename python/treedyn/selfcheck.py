"""Self-checks of a model: the cross-checks between independent algorithms that the test-suite
runs, evaluated on seeded random states of any model, each reported with its residual.

Each check returns a :class:`Check` whose ``residual`` is a relative error (max abs difference over
``max(1, max abs reference)``) and which passes when ``residual <= tolerance``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._core import Model, log6


@dataclass
class Check:
    """One self-check: what was compared, the worst relative residual over the states, the
    tolerance it must stay under."""

    name: str
    residual: float
    tolerance: float

    @property
    def passed(self) -> bool:
        return bool(self.residual <= self.tolerance)


def _rel(x, ref) -> float:
    x, ref = np.asarray(x, float), np.asarray(ref, float)
    return float(np.max(np.abs(x - ref), initial=0.0) / max(1.0, float(np.max(np.abs(ref), initial=0.0))))


def random_states(model: Model, n: int, seed: int = 0):
    """``n`` seeded random states (q, v, tau) of ``model``."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        q = model.random_configuration(seed=seed * 1000 + k)
        yield q, rng.uniform(-1.0, 1.0, model.nv), rng.uniform(-1.0, 1.0, model.nv)


def run_checks(model: Model, states: int = 5, seed: int = 0) -> list[Check]:
    """Runs every self-check on ``states`` random states; returns one :class:`Check` each."""
    worst: dict[str, float] = {}
    tol = {
        "CRBA = RNEA columns": 1e-10,
        "M symmetric": 1e-14,
        "M positive definite (min eigenvalue > 0)": 0.0,
        "ABA = LTDL solve of M a = tau - c": 1e-8,
        "RNEA(ABA(tau)) = tau": 1e-8,
        "M^-1 M = I": 1e-8,
        "1/2 v'Mv = kinetic energy": 1e-10,
        "C v = bias - gravity": 1e-10,
        "Mdot - 2C skew-symmetric (finite differences)": 1e-5,
        "dE/dt = tau.v under free motion (finite differences)": 1e-5,
        "Jacobians = finite differences of kinematics": 1e-5,
    }

    def note(name: str, r: float) -> None:
        worst[name] = max(worst.get(name, 0.0), r)

    h = 1e-6
    for q, v, tau in random_states(model, states, seed):
        M = model.mass_matrix(q)
        note("CRBA = RNEA columns", _rel(M, model.mass_matrix(q, method="rnea")))
        note("M symmetric", _rel(M, M.T))
        lam = np.linalg.eigvalsh(M) if model.nv else np.ones(1)
        note("M positive definite (min eigenvalue > 0)", 0.0 if lam.min() > 0 else float(-lam.min()) + 1.0)
        a = model.aba(q, v, tau)
        note("ABA = LTDL solve of M a = tau - c", _rel(a, model.forward_dynamics(q, v, tau, method="crba")))
        note("RNEA(ABA(tau)) = tau", _rel(model.rnea(q, v, a), tau))
        note("M^-1 M = I", _rel(model.inverse_mass_matrix(q) @ M, np.eye(model.nv)))
        note("1/2 v'Mv = kinetic energy", _rel(model.kinetic_energy(q, v), 0.5 * v @ M @ v))
        C = model.coriolis_matrix(q, v)
        note("C v = bias - gravity", _rel(C @ v, model.bias_forces(q, v) - model.gravity_forces(q)))
        Md = (model.mass_matrix(model.integrate(q, v, h)) - model.mass_matrix(model.integrate(q, v, -h))) / (2 * h)
        S = Md - 2 * C
        note("Mdot - 2C skew-symmetric (finite differences)", _rel(S + S.T, np.zeros_like(S)) / max(1.0, np.abs(C).max()))

        def energy(t: float) -> float:
            qt = model.integrate(q, v, t)
            return model.kinetic_energy(qt, v + t * a) + model.potential_energy(qt)

        dE = (energy(h) - energy(-h)) / (2 * h)
        note("dE/dt = tau.v under free motion (finite differences)", _rel(dE, tau @ v))
        T0s = model.frame_placements(q)
        Tps = model.frame_placements(model.integrate(q, v, h))
        Tms = model.frame_placements(model.integrate(q, v, -h))
        for k, name in enumerate(model.frame_names):
            inv = np.linalg.inv(T0s[k])
            fd = (log6(inv @ Tps[k]) - log6(inv @ Tms[k])) / (2 * h)
            note("Jacobians = finite differences of kinematics", _rel(model.jacobian(q, name, "local") @ v, fd))
    return [Check(name, worst.get(name, 0.0), t) for name, t in tol.items()]


def model_warnings(model: Model, states: int = 5, seed: int = 0) -> list[str]:
    """Findings about the model itself: massless moving bodies, joints without limits, the
    condition number of M at random states."""
    out: list[str] = []
    masses = model.body_masses
    for i in range(1, model.n_bodies):
        if masses[i] <= 0.0:
            out.append(f"body '{model.body_names[i]}' (joint '{model.joint_names[i - 1]}') has zero mass")
    for j, name in enumerate(model.joint_names):
        kind = model.joint_types[j]
        iq = model.q_index(name)
        if kind in ("revolute", "prismatic") and not np.isfinite(model.upper_position_limit[iq]):
            out.append(f"joint '{name}' ({kind}) has no position limits")
    conds = []
    for q, _, _ in random_states(model, states, seed):
        conds.append(np.linalg.cond(model.mass_matrix(q)) if model.nv else 1.0)
    if conds:
        out.append(f"condition number of M over {len(conds)} random states: {min(conds):.3g} .. {max(conds):.3g}")
    return out
