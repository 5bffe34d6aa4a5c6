"""Self-checks of a model: the cross-checks between independent algorithms that the test-suite
runs, evaluated on seeded random states of any model, each reported with its residual.

Each check returns a :class:`Check` whose ``residual`` is a relative error (max abs difference over
``max(1, max abs reference)``) and which passes when ``residual <= tolerance``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._core import Model, log6
from ._progress import progress_callback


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


def run_checks(model: Model, states: int = 5, seed: int = 0, progress=None) -> list[Check]:
    """Runs every self-check on ``states`` random states; returns one :class:`Check` each.
    ``progress``: as in :func:`treedyn.simulate` (``True``: a tqdm bar over the states on stderr,
    shown when stderr is a terminal and the checks last over a second)."""
    callback, close = progress_callback(progress, states, "checking", "state")
    try:
        return _run_checks(model, states, seed, callback)
    finally:
        close()


def _run_checks(model: Model, states: int, seed: int, callback) -> list[Check]:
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
    for done, (q, v, tau) in enumerate(random_states(model, states, seed), start=1):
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
        if callback is not None:
            callback(done / states)
    return [Check(name, worst.get(name, 0.0), t) for name, t in tol.items()]


def kinematic_tree(model: Model) -> list[str]:
    """The tree as indented lines: each body under its parent, with the joint that moves it, its
    type and the body's mass (merged fixed links included)."""
    children: dict[int, list[int]] = {}
    for i in range(1, model.n_bodies):
        children.setdefault(model.parents[i], []).append(i)
    masses = model.body_masses
    mimics = {j: (p, m, o) for j, p, m, o in model.mimic_joints}
    lines = [f"{model.body_names[0]}  (fixed, {masses[0]:.4g} kg)"]

    def walk(b: int, prefix: str) -> None:
        kids = children.get(b, [])
        for n, c in enumerate(kids):
            last = n == len(kids) - 1
            joint = model.joint_names[c - 1]
            rule = ""
            if joint in mimics:
                p, m, o = mimics[joint]
                rule = f", mimics {p}: q = {m:g} q_{p} {'+' if o >= 0 else '-'} {abs(o):g}"
            lines.append(
                f"{prefix}{'`-- ' if last else '|-- '}{model.body_names[c]}  "
                f"({joint}: {model.joint_types[c - 1]}{rule}, {masses[c]:.4g} kg)"
            )
            walk(c, prefix + ("    " if last else "|   "))

    walk(0, "")
    return lines


#: A body lighter than this fraction of the robot's mass is reported as tiny.
TINY_MASS = 1e-6
#: A principal moment of inertia below this fraction of m·(size)², with size the robot's
#: largest body-COM offset (or 1 cm), is reported as tiny.
TINY_INERTIA = 1e-8
#: A diagonal entry of M below this fraction of the largest one is reported as near-singular.
TINY_PIVOT = 1e-10


def model_warnings(model: Model, states: int = 5, seed: int = 0) -> list[str]:
    """Findings about the model itself, one line each: what the URDF reader accepted but dropped
    or doubted (``model.warnings``), bodies with zero or tiny mass or inertia, joints without
    position limits, joints along which M is
    singular or nearly so, and the condition number of M at random states."""
    out: list[str] = [f"URDF: {w}" for w in model.warnings]
    masses = model.body_masses
    inertias = model.body_inertias
    total = max(float(model.total_mass), 1e-300)
    size = max(0.01, float(np.abs(model.body_coms).max(initial=0.0)))
    for i in range(1, model.n_bodies):
        who = f"body '{model.body_names[i]}' (joint '{model.joint_names[i - 1]}')"
        m = float(masses[i])
        if m <= 0.0:
            out.append(f"{who} has zero mass")
        elif m < TINY_MASS * total:
            out.append(f"{who} has a tiny mass {m:.3g} kg ({m / total:.1e} of the robot's)")
        # (indefinite tensors and triangle-inequality violations are load errors of the URDF reader)
        lam = np.linalg.eigvalsh(0.5 * (inertias[i] + inertias[i].T))
        if m > 0.0 and lam[0] < TINY_INERTIA * m * size * size:
            out.append(f"{who} has a zero or tiny principal moment of inertia ({lam[0]:.3g} kg m^2)")
    mimic = {j for j, _, _, _ in model.mimic_joints}
    for j, name in enumerate(model.joint_names):
        if name in mimic:
            continue  # no coordinate of its own (its limits narrow its primary's)
        kind = model.joint_types[j]
        iq = model.q_index(name)
        if kind in ("revolute", "prismatic") and not np.isfinite(model.upper_position_limit[iq]):
            out.append(f"joint '{name}' ({kind}) has no position limits")
    conds = []
    worst_pivot: dict[int, float] = {}
    for q, _, _ in random_states(model, states, seed):
        if not model.nv:
            break
        M = model.mass_matrix(q)
        d = np.diag(M)
        for k in range(model.nv):
            worst_pivot[k] = min(worst_pivot.get(k, np.inf), d[k] / max(d.max(), 1e-300))
        conds.append(np.linalg.cond(M))
    for j, name in enumerate(model.joint_names):
        if name in mimic:
            continue
        iv = model.v_index(name)
        nq, nv = model.joint_dims(name)
        r = min((worst_pivot[k] for k in range(iv, iv + nv)), default=1.0)
        if r <= 0.0:
            out.append(f"joint '{name}': M is singular along it (the bodies it moves have no inertia about its motion)")
        elif r < TINY_PIVOT:
            out.append(f"joint '{name}': M is nearly singular along it (diagonal entry {r:.1e} of the largest)")
    if conds:
        out.append(f"condition number of M over {len(conds)} random states: {min(conds):.3g} .. {max(conds):.3g}")
    return out
