"""Simulation: :func:`simulate` integrates the equations of motion in Rust and returns a
:class:`Trajectory` (arrays, energies, save/load, plots, 3D replay)."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from . import controllers as _controllers
from ._core import Model, SimulationError
from ._progress import progress_callback

ARRAYS = ("t", "q", "v", "a", "tau", "kinetic_energy", "potential_energy")
# the arrays of a run with a ground (saved in npz when present)
CONTACT_ARRAYS = ("contact_points", "contact_forces", "contact_normal_force_total", "max_penetration")


@dataclass(frozen=True)
class Ground:
    """A horizontal ground plane ``z = height`` (world frame, m) with Coulomb friction ``friction``
    (μ ≥ 0) and ``restitution`` (0: no bounce … 1: elastic), for :func:`simulate`."""

    height: float = 0.0
    friction: float = 0.8
    restitution: float = 0.0

    def as_tuple(self) -> tuple[float, float, float]:
        return (float(self.height), float(self.friction), float(self.restitution))


@dataclass
class Trajectory:
    """A simulated (or loaded) trajectory of n samples: ``t`` (n,), ``q`` (n, nq), ``v``, ``a``,
    ``tau`` (n, nv) (controller torques, joint friction not included), ``kinetic_energy`` and
    ``potential_energy`` (n,). ``a`` is q̈ of the smooth dynamics at each sample (ABA at
    (q, v, τ)); with a ground or joint limits the contact and limit impulses are not in it (step k
    changes v by ``h a[k-1] + M⁻¹ Jᵀ p``; ``contact_forces`` holds ``p / h``).

    With a ground (``simulate(..., ground=...)``; else None): ``contact_points`` (n, n_c, 3), the
    world position of each contact candidate's lowest point (``model.contact_candidates`` gives
    the n_c candidates); ``contact_forces`` (n, n_c, 3), the ground's force on each over the step
    that ended at the sample (world frame, N; zero at sample 0); ``contact_normal_force_total``
    (n,), their summed normal (z) component; ``max_penetration`` (n,), the deepest candidate below
    the ground (m, ≥ 0); ``ground`` the :class:`Ground`.

    With a ground or joint limits: ``contact_sweeps`` (n,), the solver's sweeps in the step that
    ended at each sample; ``contact_residual`` (n,), the residual of that step's contact and limit
    solve (m/s: the largest natural residual of the cone complementarity problem over its rows);
    ``contact_converged`` (n,) bool, whether it reached the stated tolerance
    ``_core.CONTACT_TOLERANCE_ABS + _core.CONTACT_TOLERANCE_REL · max |b|`` (all three 0, 0 and
    True at sample 0 and in steps without an active contact or limit). :func:`simulate` warns when
    a step did not converge."""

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
    contact_points: np.ndarray | None = None
    contact_forces: np.ndarray | None = None
    contact_normal_force_total: np.ndarray | None = None
    max_penetration: np.ndarray | None = None
    ground: Ground | None = None
    contact_sweeps: np.ndarray | None = None
    contact_residual: np.ndarray | None = None
    contact_converged: np.ndarray | None = None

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
        """Writes ``.npz`` (arrays t, q, v, a, tau, kinetic_energy, potential_energy; with a ground
        also contact_points, contact_forces, contact_normal_force_total, max_penetration and
        ground = [height, friction, restitution]) or ``.csv`` (columns t, q0…, v0…, a0…, tau0…,
        kinetic_energy, potential_energy; no contact columns)."""
        path = os.fspath(path)
        if path.endswith(".npz"):
            arrays = {k: getattr(self, k) for k in ARRAYS}
            if self.ground is not None:
                arrays.update({k: getattr(self, k) for k in CONTACT_ARRAYS})
                arrays["ground"] = np.array(self.ground.as_tuple())
                # every candidate at every sample, the forces mostly zero: compressed (3 s of
                # ANYmal's 492 candidates: 72.7 MB -> 26.8 MB)
                np.savez_compressed(path, **arrays)
            else:
                np.savez(path, **arrays)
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
        out = cls(**{k: arrays.get(k, empty if k in ("v", "a", "tau") else np.zeros(n)) for k in ARRAYS})
        if "ground" in arrays:
            out.ground = Ground(*(float(x) for x in arrays["ground"]))
            for k in CONTACT_ARRAYS:
                setattr(out, k, arrays.get(k))
        return out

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


def default_integrator(ground, joint_limits: bool) -> str:
    """The integrator a run takes unless told: ``semi_implicit_euler`` with a ground or joint
    limits (the contact solve sits between its velocity and position updates), else ``rk4``."""
    return "semi_implicit_euler" if (ground is not None or joint_limits) else "rk4"


def warn_ground(model: Model, stacklevel: int = 2) -> None:
    """The warnings of a run with a ground: the collision geometry it cannot use (meshes, …:
    ``model.collision_skipped``), and a model with no contact candidates at all (nothing of it
    touches the ground: e.g. MJCF geoms with contype="0" conaffinity="0")."""
    import warnings

    skipped = model.collision_skipped
    if skipped:
        warnings.warn(f"ground contact skips {len(skipped)} collision geometr{'y' if len(skipped) == 1 else 'ies'} "
                      f"it cannot use: {'; '.join(skipped[:5])}{' …' if len(skipped) > 5 else ''}", stacklevel=stacklevel)
    if not model.contact_candidates:
        warnings.warn(f"model '{model.name}' has no collision geometry that can touch the ground (no contact "
                      "candidates): the ground carries nothing and the model falls through it", stacklevel=stacklevel)


def _warn_unconverged_contact(traj: "Trajectory") -> None:
    """A warning when the contact and limit solve of some steps did not reach its stated tolerance
    within ``CONTACT_MAX_SWEEPS`` sweeps: those steps' impulses are approximate."""
    from ._core import CONTACT_MAX_SWEEPS

    c = traj.contact_converged
    if c is None or not len(c):
        return
    bad = np.flatnonzero(~np.asarray(c, dtype=bool))
    if len(bad):
        import warnings

        warnings.warn(f"the contact solve did not reach its tolerance within {CONTACT_MAX_SWEEPS} sweeps in "
                      f"{len(bad)} of {len(c) - 1} steps (first at t = {traj.t[bad[0]]:g} s, largest residual "
                      f"{np.max(traj.contact_residual[bad]):.3g} m/s): the contact and limit forces of those steps "
                      "are approximate (trajectory.contact_residual and contact_converged have them per step)",
                      RuntimeWarning, stacklevel=3)


def simulate(
    model: Model,
    q0=None,
    v0=None,
    t_span=(0.0, 5.0),
    dt: float = 1e-3,
    integrator: str | None = None,
    controller="zero",
    f_ext=None,
    joint_dynamics: bool = False,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_speed: float = 1e6,
    progress=None,
    ground: Ground | None = None,
    joint_limits: bool = False,
) -> Trajectory:
    """Simulates ``model`` from ``q0`` (nq,, default neutral) and ``v0`` (nv,, default zero) over
    ``t_span = (t0, t1)``.

    ``integrator``: ``"euler"``, ``"semi_implicit_euler"``, ``"rk4"`` (fixed step ``dt``) or
    ``"dopri5"`` (adaptive under ``rtol``/``atol``, samples every ``dt``); default ``"rk4"``, or
    ``"semi_implicit_euler"`` with a ground or joint limits, which need it (the other schemes are
    refused there): contact is time-stepped at the velocity level, ``v⁺ = v + dt·q̈_free +
    M⁻¹Jᵀp`` with the impulses p of a projected Gauss–Seidel solve on the Coulomb cone, then
    ``q⁺ = q ⊕ dt·v⁺``; a step without contact is the plain semi-implicit Euler step.
    ``ground``: a :class:`Ground` the model's collision geometry (``model.contact_candidates``:
    spheres, capsules, box corners, cylinder rims) stands on, with friction and restitution;
    geometry it cannot use (meshes, …: ``model.collision_skipped``) is named in a warning.
    ``joint_limits``: hold the position limits of one-coordinate joints (unilateral, in the same
    solve). ``controller``: ``"zero"``,
    ``"gravity"``, a :mod:`treedyn.controllers` object, or a callable ``f(t, q, v) -> tau``; it
    acts on ``model.actuated`` only (its τ is set to zero on the other coordinates, a floating
    base's by default, and ``tau`` records what was applied).
    ``f_ext``: constant external wrenches (dict {link: [n; f]} or (n_bodies, 6)).
    ``joint_dynamics``: apply the URDF damping and Coulomb friction. ``progress``: ``True`` for a
    tqdm bar on stderr over the run's steps (shown when stderr is a terminal, for runs over a
    second), a ``tqdm`` object to move (e.g. ``tqdm(disable=False)`` to show it in any case), or a
    callable ``f(fraction)``; None or False: none.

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
    if integrator is None:
        integrator = default_integrator(ground, joint_limits)
    if ground is not None:
        if not isinstance(ground, Ground):
            raise ValueError(f"argument 'ground' must be a treedyn.Ground, got {ground!r}")
        warn_ground(model, stacklevel=3)
    # the bar counts the output samples (one per dt; the steps of a fixed-step integrator)
    samples = max(1, int(round((t1 - t0) / float(dt)))) if float(dt) > 0 and np.isfinite(t1 - t0) else 1
    spec = _controller_spec(model, controller)
    callback, close = progress_callback(progress, samples, "simulating", "step" if integrator != "dopri5" else "sample")
    start = time.perf_counter()
    try:
        out = model._simulate(q0, v0, t0, t1, float(dt), integrator, rtol, atol, spec,
                              f_ext=f_ext, joint_dynamics=joint_dynamics, max_speed=max_speed, progress=callback,
                              ground=None if ground is None else ground.as_tuple(), joint_limits=bool(joint_limits))
        if callback is not None:
            callback(1.0)
    except SimulationError as e:
        e.trajectory = _trajectory(getattr(e, "trajectory"))
        raise
    finally:
        close()
    traj = _trajectory(out)
    _warn_unconverged_contact(traj)
    traj.info.update(wall_time=time.perf_counter() - start, integrator=integrator, dt=float(dt),
                     joint_limits=bool(joint_limits))
    return traj


def _trajectory(out: dict) -> Trajectory:
    """A Trajectory from the binding's dict (contact arrays reshaped to (n, n_c, 3))."""
    out = dict(out)
    g = out.pop("ground", None)
    n = len(out["t"])
    for k in ("contact_points", "contact_forces"):
        if k in out:
            out[k] = out[k].reshape(n, -1, 3)
    if "contact_converged" in out:
        out["contact_converged"] = np.asarray(out["contact_converged"]) != 0
    traj = Trajectory(**out)
    if g is not None:
        traj.ground = Ground(*g)
    return traj


def inverse_dynamics_trajectory(model: Model, t, q, v=None, a=None) -> np.ndarray:
    """τ (n, nv) along a sampled trajectory t (n,), q (n, nq); v, a (n, nv) are differentiated on
    the configuration manifold when not given (Modern Robotics' InverseDynamicsTrajectory)."""
    return model.inverse_dynamics_trajectory(t, q, v, a)
