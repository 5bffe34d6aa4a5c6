"""Rollouts: :func:`rollout` runs many simulations in one call (in Rust, over all cores, without
the GIL) and returns a :class:`Rollout` of stacked arrays with a status per run."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from ._core import Model, get_num_threads
from ._progress import progress_callback
from .simulation import _controller_spec

RECORDS = ("q", "v", "tau")
"""The records :func:`rollout` keeps by default."""
CONTACT_RECORDS = ("contact_forces", "contact_normal_force_total", "max_penetration")
"""The records a run with a ground can also keep, as :class:`treedyn.Trajectory` has them:
``contact_forces`` (N, steps + 1, n_c, 3), ``contact_normal_force_total`` and
``max_penetration`` (N, steps + 1) (n_c = ``len(model.contact_candidates)``)."""
ALL_RECORDS = RECORDS + CONTACT_RECORDS
STATUS = ("ok", "diverged", "failed")
"""The run status codes of :attr:`Rollout.status`: 0 ok, 1 diverged (non-finite state or a speed
above ``max_speed``), 2 failed (another error at a state, e.g. a singular inertia)."""

# the record rows one call into Rust writes at most (the chunk's share of memory besides the
# result arrays themselves: copies of its initial states and open-loop input)
CHUNK_BYTES = 64 << 20


@dataclass
class Rollout:
    """N runs of ``steps`` steps: ``t`` (steps + 1,), ``q`` (N, steps + 1, nq), ``v`` (N, steps + 1,
    nv), ``tau`` (N, steps, nv) (the joint forces applied over each step: the controller's τ at
    the step's start, or the open-loop row; joint damping and friction not included), each None
    when not recorded; with a ground, when recorded (:data:`CONTACT_RECORDS`), ``contact_forces``
    (N, steps + 1, n_c, 3) (the ground's force on each contact candidate, world frame, N; zero at
    sample 0), ``contact_normal_force_total`` (N, steps + 1) and ``max_penetration`` (N, steps + 1)
    (m), as in :class:`treedyn.Trajectory`; per run ``status`` (N,) int8 (codes in :data:`STATUS`), ``samples`` (N,)
    (rows recorded: steps + 1 for a finished run, NaN rows after), ``failed_at`` (N,) (the time of
    the failure, NaN for a finished run) and ``message`` (N strings, '' for a finished run)."""

    t: np.ndarray
    q: np.ndarray | None
    v: np.ndarray | None
    tau: np.ndarray | None
    status: np.ndarray
    samples: np.ndarray
    failed_at: np.ndarray
    message: list
    info: dict = field(default_factory=dict)
    contact_forces: np.ndarray | None = None
    contact_normal_force_total: np.ndarray | None = None
    max_penetration: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.status)

    @property
    def ok(self) -> np.ndarray:
        """(N,) bool: the runs that finished."""
        return self.status == 0

    def save(self, path: str | os.PathLike, records: bool = True, **extra) -> None:
        """Writes a ``.npz`` with t, status, samples, failed_at, message, the recorded q, v, tau
        and contact records (unless ``records`` is False: when they are memory maps already on disk) and the arrays of
        ``extra``."""
        arrays = {"t": self.t, "status": self.status, "samples": self.samples, "failed_at": self.failed_at,
                  "message": np.asarray(self.message, dtype=str), **extra}
        for k in ALL_RECORDS:
            if records and getattr(self, k) is not None:
                arrays[k] = getattr(self, k)
        np.savez(os.fspath(path), **arrays)

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Rollout":
        """Reads a file written by :meth:`save`."""
        with np.load(os.fspath(path)) as z:
            get = lambda k: z[k] if k in z.files else None  # noqa: E731
            return cls(t=z["t"], status=z["status"], samples=z["samples"], failed_at=z["failed_at"],
                       message=[str(m) for m in z["message"]], **{k: get(k) for k in ALL_RECORDS})


def random_states(model: Model, n: int, seed: int = 0, q_spread: float = 1.0, v_spread: float = 0.0):
    """``n`` random initial states ``(q0 (n, nq), v0 (n, nv))``: run i's configuration is
    ``model.random_configuration`` with seed i of ``numpy.random.SeedSequence(seed)``, moved
    towards the model's initial configuration ``q_i`` (``model.initial_configuration``: MJCF's
    qpos0, URDF's neutral one) by ``q_spread`` (``q_i ⊕ q_spread · (q ⊖ q_i)``; 1, the default,
    keeps the random configuration as it is; 0 gives q_i); velocities uniform in
    ``[-v_spread, v_spread]`` (default zero)."""
    if not (q_spread >= 0 and np.isfinite(q_spread)) or not (v_spread >= 0 and np.isfinite(v_spread)):
        raise ValueError(f"the spreads must be finite and non-negative, got q_spread={q_spread}, v_spread={v_spread}")
    if n < 1:
        raise ValueError(f"the number of runs must be positive, got {n}")
    seeds = np.random.SeedSequence(seed).generate_state(n, dtype=np.uint64)
    centre = model.initial_configuration
    q0 = np.empty((n, model.nq))
    for i, s in enumerate(seeds):
        q = model.random_configuration(seed=int(s))
        q0[i] = q if q_spread == 1.0 else model.integrate(centre, model.difference(centre, q), q_spread)
    rng = np.random.default_rng(seed)
    v0 = rng.uniform(-v_spread, v_spread, (n, model.nv)) if v_spread > 0 else np.zeros((n, model.nv))
    return q0, v0


def check_run_arguments(model: Model, q0, v0, steps, dt, integrator, tau, controller, ground, joint_limits, record):
    """The arguments of :func:`rollout` (and of ``treedyn.distributed.rollout``), checked:
    ``(integrator, q0 (N, nq), v0 (N, nv), steps, dt, tau, per_run_tau, record)`` with the
    integrator's default (``"semi_implicit_euler"`` with a ground or joint limits, else ``"rk4"``),
    v0 zero when None, tau None or a contiguous float array of (steps, nv) (``per_run_tau``
    False) or (N, steps, nv) (True). A wrong type or shape is a ValueError naming the argument."""
    from .simulation import Ground, default_integrator, warn_ground

    if ground is not None and not isinstance(ground, Ground):
        raise ValueError(f"argument 'ground' must be a treedyn.Ground, got {ground!r}")
    if ground is not None:
        warn_ground(model, stacklevel=4)
    if integrator is None:
        integrator = default_integrator(ground, joint_limits)
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
        raise ValueError(f"argument 'steps' must be a non-negative integer, got {steps!r}")
    steps, dt = int(steps), float(dt)
    record = check_record(record)
    if ground is None and any(r in CONTACT_RECORDS for r in record):
        raise ValueError(f"argument 'record': {', '.join(r for r in record if r in CONTACT_RECORDS)} need a ground "
                         "(ground=treedyn.Ground(...))")
    nq, nv = model.nq, model.nv
    q0 = _states(q0, nq, "q0")
    n = len(q0)
    v0 = np.zeros((n, nv)) if v0 is None else _states(v0, nv, "v0")
    if len(v0) != n:
        raise ValueError(f"'q0' has {n} rows (runs) but 'v0' has {len(v0)}")
    per_run_tau = False
    if tau is not None:
        if controller is not None:
            raise ValueError("give either 'tau' (open loop) or 'controller', not both")
        tau = np.asarray(tau)
        if tau.dtype.kind not in "fiu":
            raise ValueError(f"argument 'tau' must hold real numbers, got dtype {tau.dtype}")
        if tau.shape == (n, steps, nv):
            per_run_tau = True
        elif tau.shape != (steps, nv):
            raise ValueError(f"argument 'tau' has shape {tau.shape}, expected ({steps}, {nv}) (steps, nv) or "
                             f"({n}, {steps}, {nv}) (N, steps, nv)")
        tau = np.ascontiguousarray(tau, dtype=float)
    return integrator, q0, v0, steps, dt, tau, per_run_tau, record


def check_record(record) -> tuple:
    """``record`` (a name or names among :data:`ALL_RECORDS`) as a tuple; an unknown name is a
    ValueError."""
    record = (record,) if isinstance(record, str) else tuple(record)
    unknown = [r for r in record if r not in ALL_RECORDS]
    if unknown:
        raise ValueError(f"argument 'record': unknown {', '.join(map(repr, unknown))} (expected a subset of {ALL_RECORDS})")
    return record


def record_shapes(model: Model, n: int, steps: int, record) -> dict:
    """The shape of each record in ``record`` for ``n`` runs of ``steps`` steps (see
    :class:`Rollout`)."""
    n_c = len(model.contact_candidates) if "contact_forces" in record else 0
    shapes = {"q": (n, steps + 1, model.nq), "v": (n, steps + 1, model.nv), "tau": (n, steps, model.nv),
              "contact_forces": (n, steps + 1, n_c, 3), "contact_normal_force_total": (n, steps + 1),
              "max_penetration": (n, steps + 1)}
    return {k: s for k, s in shapes.items() if k in record}


def _physical_memory() -> float:
    """Bytes of memory of this machine (inf where the system does not say)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return float("inf")


def _states(x, width: int, name: str) -> np.ndarray:
    a = np.asarray(x)
    if a.ndim != 2 or a.shape[1] != width:
        raise ValueError(f"argument '{name}' has shape {a.shape}, expected (N, {width}) (one row per run)")
    if a.dtype.kind not in "fiu":
        raise ValueError(f"argument '{name}' must hold real numbers, got dtype {a.dtype}")
    return np.ascontiguousarray(a, dtype=float)


def _out_arrays(out, shapes: dict) -> dict:
    """The caller's record arrays: a dict (or an object with attributes) of float64, C-contiguous,
    writeable arrays of the expected shapes, or a directory to hold them as ``.npy`` memory maps."""
    if isinstance(out, (str, os.PathLike)):
        os.makedirs(out, exist_ok=True)
        return {k: np.lib.format.open_memmap(os.path.join(out, f"{k}.npy"), mode="w+", dtype=np.float64, shape=s)
                for k, s in shapes.items()}
    arrays = {}
    for k, shape in shapes.items():
        a = out.get(k) if isinstance(out, dict) else getattr(out, k, None)
        if a is None:
            raise ValueError(f"argument 'out' has no '{k}' array (recorded: {', '.join(shapes)}); expected shape {shape}")
        if not isinstance(a, np.ndarray) or a.dtype != np.float64 or a.shape != shape:
            got = getattr(a, "shape", None), getattr(a, "dtype", type(a).__name__)
            raise ValueError(f"argument 'out': '{k}' must be a float64 array of shape {shape}, got shape {got[0]}, dtype {got[1]}")
        if not a.flags.c_contiguous or not a.flags.writeable:
            raise ValueError(f"argument 'out': '{k}' must be C-contiguous and writeable")
        arrays[k] = a
    return arrays


def rollout(
    model: Model,
    q0,
    v0=None,
    *,
    steps: int,
    dt: float,
    integrator: str | None = None,
    tau=None,
    controller=None,
    joint_dynamics: bool = False,
    ground=None,
    joint_limits: bool = False,
    record=RECORDS,
    out=None,
    f_ext=None,
    max_speed: float = 1e6,
    progress=None,
    chunk: int | None = None,
) -> Rollout:
    """Simulates N runs of ``model`` at once, each from a row of ``q0`` (N, nq) and ``v0`` (N, nv)
    (default zero), ``steps`` steps of ``dt`` with a fixed-step ``integrator`` (``"euler"``,
    ``"semi_implicit_euler"``, ``"rk4"``; ``"dopri5"`` is refused: its steps are adaptive, so
    there is no fixed step to roll out on, use :func:`treedyn.simulate` per run). Run i is bit for
    bit ``treedyn.simulate(model, q0[i], v0[i], t_span=(0, steps * dt), dt=dt, ...)`` with the
    same settings, whatever the number of threads. The runs go four at a time through the
    four-lane ABA (SIMD across runs; without ``f_ext``, on models without planar joints).

    Joint forces: ``tau`` open loop, (steps, nv) for every run or (N, steps, nv), row k held over
    step k; or ``controller`` as in :func:`treedyn.simulate` (a name, a :mod:`treedyn.controllers`
    object, or a callable ``f(t, q, v) -> tau``, evaluated at every stage; a callable runs the
    runs one after the other on this thread, holding the GIL, so it is much slower than the
    built-in controllers, which run in parallel); neither: τ = 0. ``joint_dynamics``, ``f_ext``
    and ``max_speed`` as in :func:`treedyn.simulate`. ``ground`` (a :class:`treedyn.Ground`) and
    ``joint_limits`` as in :func:`treedyn.simulate`: they need (and default to) the
    ``"semi_implicit_euler"`` scheme, and the runs then go one by one through the threads (not
    four at a time through the lanes). ``integrator`` defaults to ``"rk4"`` otherwise.

    ``record``: which of ``"q"``, ``"v"``, ``"tau"`` (the default: all three) and, with a ground,
    ``"contact_forces"``, ``"contact_normal_force_total"``, ``"max_penetration"``
    (:data:`CONTACT_RECORDS`) to keep (the others are None in the result; records in memory larger
    than 80% of the machine's memory are refused: use ``out=DIRECTORY``). ``out``: where the
    records go: a dict (or an object with attributes, e.g. an earlier :class:`Rollout`) of float64
    C-contiguous arrays of the shapes in :class:`Rollout` (``q`` (N, steps + 1, nq), ``v`` (N,
    steps + 1, nv), ``tau`` (N, steps, nv), …), written in place (``numpy.memmap`` arrays too), or
    a directory, where ``q.npy``, ``v.npy``, … are created as memory maps (for runs larger than
    RAM). The runs go ``chunk`` at a time into Rust (default: as many as keep a chunk's rows
    under 64 MiB, in groups of four runs, and at least 50 chunks for a long rollout, for the progress
    bar); ``progress``: ``True`` for a tqdm bar on stderr over the runs (shown when stderr is a
    terminal, for calls over a second), a ``tqdm`` object to move, or a callable ``f(fraction)``
    (called after each chunk); None or False: none.

    Returns a :class:`Rollout`. A run that diverges (non-finite state, a speed above
    ``max_speed``) or fails (a singular inertia, …) is marked in ``status`` with the time and the
    message; its rows after the failure are NaN; the other runs go on.
    """
    integrator, q0, v0, steps, dt, tau, per_run_tau, record = check_run_arguments(
        model, q0, v0, steps, dt, integrator, tau, controller, ground, joint_limits, record)
    nq, nv, n = model.nq, model.nv, len(q0)
    spec = None if controller is None else _controller_spec(model, controller)
    shapes = record_shapes(model, n, steps, record)
    if out is None:
        need = 8 * sum(int(np.prod(s)) for s in shapes.values())
        if need > 0.8 * _physical_memory():
            raise ValueError(
                f"the records {', '.join(shapes)} of {n} runs x {steps + 1} samples take {need / 2**30:.1f} GiB, more than "
                f"80% of this machine's {_physical_memory() / 2**30:.1f} GiB of memory: pass out=DIRECTORY (memory-mapped "
                ".npy files) or record fewer arrays (record=)")
        arrays = {k: np.empty(s) for k, s in shapes.items()}
    else:
        arrays = _out_arrays(out, shapes)
    row_bytes = 8 * ((steps + 1) * (nq + nv) + steps * nv * (2 if per_run_tau else 1)
                     + sum(int(np.prod(s[1:])) for k, s in shapes.items() if k in CONTACT_RECORDS))
    if chunk is None:
        # a whole number of groups of four (the lockstep runs), a few per thread
        chunk = max(16 * get_num_threads(), -(-n // 50))
        chunk = max(4, min(CHUNK_BYTES // max(row_bytes, 1), chunk) // 4 * 4)
    elif isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ValueError(f"argument 'chunk' must be a positive integer, got {chunk!r}")
    status = np.zeros(n, dtype=np.int8)
    samples = np.full(n, steps + 1, dtype=np.int64)
    failed_at = np.full(n, np.nan)
    message = [""] * n
    callback, close = progress_callback(progress, n, "rolling out", "run")
    start = time.perf_counter()
    try:
        for a in range(0, n, chunk):
            b = min(n, a + chunk)
            part = tau[a:b] if per_run_tau else tau
            got, failures = model._rollout(q0[a:b], v0[a:b], steps, dt, integrator, spec, part, joint_dynamics, f_ext,
                                           max_speed, *(arrays[k][a:b] if k in arrays else None for k in RECORDS),
                                           ground=None if ground is None else ground.as_tuple(),
                                           joint_limits=bool(joint_limits),
                                           **{f"{k}_out": arrays[k][a:b] for k in CONTACT_RECORDS if k in arrays})
            samples[a:b] = got
            for i, t, kind, msg in failures:
                status[a + i] = STATUS.index(kind)
                failed_at[a + i] = t
                message[a + i] = msg
            if callback is not None:
                callback(b / n)
    finally:
        close()
    for a in arrays.values():
        if isinstance(a, np.memmap):
            a.flush()
    t = np.arange(steps + 1, dtype=float) * dt
    info = {"wall_time": time.perf_counter() - start, "integrator": integrator, "dt": dt, "steps": steps,
            "threads": get_num_threads(), "chunk": chunk}
    return Rollout(t=t, status=status, samples=samples, failed_at=failed_at, message=message, info=info,
                   **{k: arrays.get(k) for k in ALL_RECORDS})
