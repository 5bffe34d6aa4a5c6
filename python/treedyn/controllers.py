"""Controllers for :func:`treedyn.simulate`, evaluated inside the Rust stepping loop.

Each is a small description turned into a Rust controller at the start of a run; a plain Python
callable ``f(t, q, v) -> tau`` works too, for anything else (slower: one Python call per
integrator stage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def _per_joint(x, nv: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        return np.full(nv, float(a))
    if a.shape != (nv,):
        raise ValueError(f"argument '{name}' has shape {a.shape}, expected a scalar or ({nv},)")
    return a


@dataclass
class Zero:
    """τ = 0: free motion."""

    def spec(self, model):
        return ("zero",)


@dataclass
class Constant:
    """A constant τ (nv,)."""

    tau: object

    def spec(self, model):
        return ("constant", _per_joint(self.tau, model.nv, "tau"))


@dataclass
class GravityCompensation:
    """τ = g(q): holds the robot still where it is."""

    def spec(self, model):
        return ("gravity",)


@dataclass
class PD:
    """τ = Kp (q_target ⊖ q) + Kd (v_target − v) [+ g(q)]: PD to a target with gravity feed-forward.

    ``kp``, ``kd``: scalars or (nv,); ``q_target`` (nq,) defaults to the neutral configuration,
    ``v_target`` (nv,) to zero.
    """

    kp: object = 100.0
    kd: object = 20.0
    q_target: object = None
    v_target: object = None
    gravity_feedforward: bool = True

    def spec(self, model):
        q = model.neutral() if self.q_target is None else np.asarray(self.q_target, float)
        v = np.zeros(model.nv) if self.v_target is None else np.asarray(self.v_target, float)
        return ("pd", _per_joint(self.kp, model.nv, "kp"), _per_joint(self.kd, model.nv, "kd"), q, v,
                bool(self.gravity_feedforward))


@dataclass
class ComputedTorque:
    """τ = RNEA(q, v, a_ref + Kd (v_ref − v) + Kp (q_ref ⊖ q)): tracks a reference sampled at times
    ``t`` (n,) with ``q`` (n, nq) and optionally ``v``, ``a`` (n, nv) (else differentiated)."""

    kp: object
    kd: object
    t: object
    q: object
    v: object = None
    a: object = None

    def spec(self, model):
        return ("computed_torque", _per_joint(self.kp, model.nv, "kp"), _per_joint(self.kd, model.nv, "kd"),
                np.asarray(self.t, float), np.asarray(self.q, float),
                None if self.v is None else np.asarray(self.v, float),
                None if self.a is None else np.asarray(self.a, float))


BY_NAME = {"zero": Zero, "gravity": GravityCompensation}
