"""Simulation: :func:`simulate` integrates the equations of motion in Rust and returns a
:class:`Trajectory` (arrays, energies, save/load, plots, 3D replay)."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from . import controllers as _controllers
from ._core import Model, SimulationError

ARRAYS = ("t", "q", "v", "a", "tau", "kinetic_energy", "potential_energy")


@dataclass
class Trajectory:
    """A simulated (or loaded) trajectory of n samples: ``t`` (n,), ``q`` (n, nq), ``v``, ``a``,
    ``tau`` (n, nv) (controller torques, joint friction not included), ``kinetic_energy`` and
    ``potential_energy`` (n,)."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    tau: np.ndarray
    kinetic_energy: np.ndarray
    potential_energy: np.ndarray
    steps: int = 0
    rejected_steps: int = 0
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.t)

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy (n,), J."""
        return self.kinetic_energy + self.potential_energy

    def energy_drift(self) -> float:
        """max |E(t) − E(0)| / max(|E(0)|, max kinetic energy): the relative drift of a run that
        should conserve energy."""
        e = self.energy
        if len(e) == 0:
            return 0.0
        scale = max(abs(e[0]), float(np.max(self.kinetic_energy)), 1e-300)
        return float(np.max(np.abs(e - e[0])) / scale)

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike) -> None:
        """Writes ``.npz`` (arrays t, q, v, a, tau, kinetic_energy, potential_energy) or ``.csv``
        (columns t, q0…, v0…, a0…, tau0…, kinetic_energy, potential_energy)."""
        path = os.fspath(path)
        if path.endswith(".npz"):
            np.savez(path, **{k: getattr(self, k) for k in ARRAYS})
        elif path.endswith(".csv"):
            nq, nv = self.q.shape[1], self.v.shape[1]
            header = (["t"] + [f"q{i}" for i in range(nq)] + [f"v{i}" for i in range(nv)]
                      + [f"a{i}" for i in range(nv)] + [f"tau{i}" for i in range(nv)]
                      + ["kinetic_energy", "potential_energy"])
            table = np.column_stack([self.t, self.q, self.v, self.a, self.tau, self.kinetic_energy,
                                     self.potential_energy])
            np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.17g")
        else:
            raise ValueError(f"cannot save '{path}': the extension must be .npz or .csv")

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Trajectory":
        """Reads a file written by :meth:`save`; a file with only t and q (and optionally v, a) is
        accepted too (missing arrays are empty)."""
        arrays = read_arrays(path)
        n = len(arrays["t"])
        empty = np.zeros((n, 0))
        return cls(**{k: arrays.get(k, empty if k in ("v", "a", "tau") else np.zeros(n)) for k in ARRAYS})

    # ------------------------------------------------------------------ pictures
    def plot(self, path: str | os.PathLike | None = None, joint_names=None, title=None):
        """A PNG (or the matplotlib figure when ``path`` is None) of positions, velocities, torques
        and energy over time."""
        from .plots import plot_trajectory

        return plot_trajectory(self, path, joint_names=joint_names, title=title)

    def to_html(self, model: Model, path: str | os.PathLike, **kwargs) -> list[str]:
        """A self-contained HTML file replaying the motion in 3D; returns warnings (meshes not
        found, …)."""
        from .replay import write_html

        return write_html(model, self, os.fspath(path), **kwargs)


def read_arrays(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Arrays t, q and, when present, v, a, tau, kinetic_energy, potential_energy from a ``.npz``
    or a ``.csv`` with columns t, q0…, v0…, … as :meth:`Trajectory.save` writes them."""
    path = os.fspath(path)
    if path.endswith(".npz"):
        with np.load(path) as z:
            out = {k: np.asarray(z[k], float) for k in z.files}
    elif path.endswith(".csv"):
        with open(path) as f:
            header = f.readline().strip().split(",")
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
        if data.shape[1] != len(header):
            raise ValueError(f"{path}: {data.shape[1]} columns but {len(header)} names in the header")
        out = {}
        for key in ("t", "kinetic_energy", "potential_energy"):
            if key in header:
                out[key] = data[:, header.index(key)]
        for prefix in ("q", "v", "a", "tau"):
            cols = [i for i, h in enumerate(header) if h.startswith(prefix) and h[len(prefix):].isdigit()]
            cols.sort(key=lambda i: int(header[i][len(prefix):]))
            if cols:
                out[prefix] = data[:, cols]
    else:
        raise ValueError(f"cannot read '{path}': the extension must be .npz or .csv")
    for key in ("t", "q"):
        if key not in out:
            raise ValueError(f"{path}: no '{key}' array/column")
    if out["q"].ndim != 2 or len(out["q"]) != len(out["t"]):
        raise ValueError(f"{path}: q must have one row per time in t")
    return out


class ProgressBar:
    """A progress bar on stderr that appears only for runs longer than ``delay`` seconds."""

    def __init__(self, label: str = "simulating", delay: float = 1.0, stream=None):
        self.label, self.delay = label, delay
        self.stream = stream or sys.stderr
        self.start = time.perf_counter()
        self.last = 0.0
        self.shown = False

    def __call__(self, fraction: float) -> None:
        now = time.perf_counter()
        if now - self.start < self.delay or now - self.last < 0.1:
            return
        self.last = now
        self.shown = True
        width = 30
        filled = int(width * fraction)
        eta = (now - self.start) * (1 - fraction) / max(fraction, 1e-9)
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {100 * fraction:5.1f}%  eta {eta:5.1f} s")
        self.stream.flush()

    def close(self) -> None:
        if self.shown:
            self.stream.write("\r" + " " * 70 + "\r")
            self.stream.flush()


def _controller_spec(model: Model, controller):
    if isinstance(controller, str):
        try:
            controller = _controllers.BY_NAME[controller]()
        except KeyError:
            raise ValueError(
                f"unknown controller '{controller}' (names: {', '.join(_controllers.BY_NAME)}; "
                "or pass a treedyn.controllers object or a callable f(t, q, v) -> tau)"
            ) from None
    if hasattr(controller, "spec"):
        return controller.spec(model)
    if callable(controller):
        return controller
    raise ValueError("argument 'controller' must be a name, a treedyn.controllers object or a callable")


def simulate(
    model: Model,
    q0=None,
    v0=None,
    t_span=(0.0, 5.0),
    dt: float = 1e-3,
    integrator: str = "rk4",
    controller="zero",
    f_ext=None,
    joint_dynamics: bool = False,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_speed: float = 1e6,
    progress=None,
) -> Trajectory:
    """Simulates ``model`` from ``q0`` (nq,, default neutral) and ``v0`` (nv,, default zero) over
    ``t_span = (t0, t1)``.

    ``integrator``: ``"euler"``, ``"semi_implicit_euler"``, ``"rk4"`` (fixed step ``dt``) or
    ``"dopri5"`` (adaptive under ``rtol``/``atol``, samples every ``dt``). ``controller``: ``"zero"``,
    ``"gravity"``, a :mod:`treedyn.controllers` object, or a callable ``f(t, q, v) -> tau``; it
    acts on ``model.actuated`` only (its τ is set to zero on the other coordinates, a floating
    base's by default, and ``tau`` records what was applied).
    ``f_ext``: constant external wrenches (dict {link: [n; f]} or (n_bodies, 6)).
    ``joint_dynamics``: apply the URDF damping and Coulomb friction. ``progress``: a callable
    ``f(fraction)`` or ``True`` for a bar on stderr (shown for runs over a second).

    Returns a :class:`Trajectory` with one sample every ``dt``. Raises
    :class:`treedyn.SimulationError` (with ``.trajectory`` up to the failure) when the state
    becomes non-finite or faster than ``max_speed``.
    """
    q0 = model.neutral() if q0 is None else q0
    v0 = np.zeros(model.nv) if v0 is None else v0
    try:
        t0, t1 = (0.0, float(t_span)) if np.isscalar(t_span) else (float(t_span[0]), float(t_span[1]))
    except (TypeError, IndexError, ValueError):
        raise ValueError(f"argument 't_span' must be (t0, t1) or a duration, got {t_span!r}") from None
    bar = ProgressBar() if progress is True else None
    callback = bar if bar is not None else (progress or None)
    start = time.perf_counter()
    try:
        out = model._simulate(q0, v0, t0, t1, float(dt), integrator, rtol, atol, _controller_spec(model, controller),
                              f_ext=f_ext, joint_dynamics=joint_dynamics, max_speed=max_speed, progress=callback)
    except SimulationError as e:
        e.trajectory = Trajectory(**getattr(e, "trajectory"))
        raise
    finally:
        if bar is not None:
            bar.close()
    traj = Trajectory(**out)
    traj.info.update(wall_time=time.perf_counter() - start, integrator=integrator, dt=float(dt))
    return traj


def inverse_dynamics_trajectory(model: Model, t, q, v=None, a=None) -> np.ndarray:
    """τ (n, nv) along a sampled trajectory t (n,), q (n, nq); v, a (n, nv) are differentiated on
    the configuration manifold when not given (Modern Robotics' InverseDynamicsTrajectory)."""
    return model.inverse_dynamics_trajectory(t, q, v, a)
