"""Rollouts on a Ray cluster: :func:`rollout` takes :func:`treedyn.rollout`'s arguments, cuts the
runs into shards, runs each shard as a Ray task (``treedyn.rollout`` on its rows) and puts the
results back in order, bit for bit those of one ``treedyn.rollout`` call; with ``out_dir`` each
shard is also written to a file, with a manifest from which an interrupted run resumes.

Ray is an optional dependency (``pip install 'treedyn[ray]'``), imported on the first call. A
cluster is started with ``ray start --head`` on one machine and ``ray start --address=HEAD:6379``
on each of the others; ``address="auto"`` then joins it from any of its machines.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import time

import numpy as np

from ._core import Model
from .rollouts import ALL_RECORDS, RECORDS, STATUS, Rollout, _out_arrays, _physical_memory, check_run_arguments, record_shapes
from ._progress import progress_callback

MANIFEST = "manifest.json"
"""The name of the manifest in ``out_dir``."""

# the manifest's layout; a manifest of another version is refused
_VERSION = 1


def _ray():
    """The ``ray`` module; an ImportError saying how to install it when it is missing."""
    try:
        import ray
    except ImportError as e:
        raise ImportError("treedyn.distributed needs Ray, which is not installed: pip install 'treedyn[ray]' "
                          "(or pip install ray)") from e
    return ray


def _run_shard(model, q0, v0, tau, kwargs, threads):
    """A shard, in a Ray worker: ``treedyn.rollout`` on its rows with ``threads`` threads; returns
    its arrays (the recorded q, v, tau, status, samples, failed_at, message) and the id of the node
    and the process that ran it."""
    import ray

    from . import _core
    from .rollouts import rollout as local_rollout

    if threads is not None:
        _core.set_num_threads(threads)
    r = local_rollout(model, q0, v0, tau=tau, **kwargs)
    out = {k: getattr(r, k) for k in ALL_RECORDS if getattr(r, k) is not None}
    out.update(status=r.status, samples=r.samples, failed_at=r.failed_at, message=np.asarray(r.message, dtype=str))
    ctx = ray.get_runtime_context()
    return out, {"node": ctx.get_node_id(), "pid": os.getpid()}


def shard_ranges(n: int, shards: int) -> list[tuple[int, int]]:
    """``shards`` consecutive ranges ``(start, stop)`` covering ``0..n``, their sizes differing by
    at most one (the first ones the larger)."""
    if isinstance(shards, bool) or not isinstance(shards, (int, np.integer)) or shards < 1:
        raise ValueError(f"argument 'shards' must be a positive integer, got {shards!r}")
    shards = min(int(shards), n)
    size, extra = divmod(n, shards)
    out, a = [], 0
    for i in range(shards):
        b = a + size + (i < extra)
        out.append((a, b))
        a = b
    return out


def _digest(*parts) -> str:
    """sha256 (hex) of the parts: arrays by dtype, shape and bytes, the rest by their pickle."""
    h = hashlib.sha256()
    for p in parts:
        if isinstance(p, np.ndarray):
            h.update(f"array {p.dtype.str} {p.shape}".encode())
            h.update(np.ascontiguousarray(p).tobytes())
        elif p is None:
            h.update(b"none")
        else:
            h.update(b"object")
            h.update(_pickle(p))
    return h.hexdigest()


def _pickle(x) -> bytes:
    try:
        return pickle.dumps(x, protocol=4)
    except Exception:
        # a lambda or a local function (a controller): Ray's cloudpickle, as Ray sends it
        return _ray().cloudpickle.dumps(x, protocol=4)


def model_hash(model: Model) -> str:
    """sha256 (hex) of what makes the model: its source text, the files an MJCF read (their
    bytes), the load options, gravity, armature and the masses and inertias it came out with (not
    where the files were)."""
    _, (state,) = model.__reduce__()
    return _digest(state["format"], state["xml"], [b for _, b in state["files"]], state["floating_base"], state["strict"],
                   state["mimic"], state["gravity"], state["armature"], state["fingerprint"])


def _write_atomic(path: str, write) -> None:
    """Calls ``write(file)`` on a temporary file next to ``path``, then renames it to ``path``: a
    reader finds the old file or the whole new one, never part of one."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        write(f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _read_manifest(out_dir: str):
    path = os.path.join(out_dir, MANIFEST)
    if not os.path.exists(path):
        return None
    with open(path, encoding="utf-8") as f:
        m = json.load(f)
    if m.get("version") != _VERSION:
        raise ValueError(f"out_dir '{out_dir}': {MANIFEST} is of version {m.get('version')!r}; this treedyn writes version {_VERSION}")
    return m


def _write_manifest(out_dir: str, manifest: dict) -> None:
    _write_atomic(os.path.join(out_dir, MANIFEST), lambda f: f.write(json.dumps(manifest, indent=1).encode()))


def load(out_dir: str | os.PathLike) -> Rollout:
    """Reads the shards of a finished :func:`rollout` from ``out_dir`` into one :class:`Rollout`
    (arrays (N, …) as :func:`treedyn.rollout` returns them); a ValueError when a shard is
    missing."""
    out_dir = os.fspath(out_dir)
    m = _read_manifest(out_dir)
    if m is None:
        raise ValueError(f"out_dir '{out_dir}' has no {MANIFEST}: not written by treedyn.distributed.rollout")
    missing = [s["file"] for s in m["shards"] if not s["done"]]
    if missing:
        raise ValueError(f"out_dir '{out_dir}': {len(missing)} of {len(m['shards'])} shards are not done "
                         f"(first: {missing[0]}); run treedyn.distributed.rollout again with the same arguments to finish")
    parts = []
    for s in m["shards"]:
        with np.load(os.path.join(out_dir, s["file"])) as z:
            parts.append({k: z[k] for k in z.files})
    cat = lambda k: np.concatenate([p[k] for p in parts]) if k in parts[0] else None  # noqa: E731
    return Rollout(t=np.arange(m["steps"] + 1, dtype=float) * m["dt"], status=cat("status"), samples=cat("samples"),
                   failed_at=cat("failed_at"), message=[str(x) for x in cat("message")], info={"out_dir": out_dir},
                   **{k: cat(k) for k in ALL_RECORDS})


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
    address: str | None = None,
    shards: int | None = None,
    out_dir: str | os.PathLike | None = None,
    gather: bool = True,
    threads: int | None = 1,
    max_retries: int = 3,
    task_options: dict | None = None,
) -> Rollout:
    """:func:`treedyn.rollout` on a Ray cluster: the same arguments (``model``, ``q0`` (N, nq),
    ``v0`` (N, nv), ``steps``, ``dt``, ``integrator``, ``tau`` (steps, nv) or (N, steps, nv),
    ``controller``, ``joint_dynamics``, ``ground``, ``joint_limits``, ``record``, ``out``, ``f_ext``,
    ``max_speed``, ``chunk``) and the same result, bit for bit: a :class:`treedyn.Rollout` with
    ``q`` (N, steps + 1, nq), ``v`` (N, steps + 1, nv), ``tau`` (N, steps, nv) and, with a
    ground, the contact records (those in ``record``), ``status``, ``samples``, ``failed_at`` (N,) and ``message`` (N strings), rows in
    the order of ``q0``, in ``out`` when given (as for ``treedyn.rollout``: a dict of arrays or a
    directory of ``.npy`` memory maps), else in new arrays.

    ``address``: None starts a local Ray (unless Ray is initialised already in this process:
    then that one is used); ``"auto"`` joins the cluster this machine is part of; ``"ray://HOST:10001"``
    a remote one through Ray Client. Ray stays up after the call, for the next one.

    The model goes into Ray's object store once (models pickle from their source: see
    ``Model.__reduce__``). The runs are cut into ``shards`` consecutive ranges (default: four per
    CPU of the cluster, over ``threads``); each shard is a Ray task running ``treedyn.rollout`` on
    its rows with ``threads`` threads (``num_cpus=threads``), retried up to ``max_retries`` times
    when its worker or node dies; the results come back to this process as the shards finish. The
    tasks are spread over the nodes (Ray's ``scheduling_strategy="SPREAD"``); ``task_options``
    (a dict) adds to or replaces the options of each task (Ray's ``.options(...)``: ``resources``,
    ``scheduling_strategy``, ``runtime_env``, …).
    ``progress``: as for :func:`treedyn.rollout` (True for a tqdm bar on a terminal, a tqdm
    object, or a callable ``f(fraction)``), moved as each shard comes back (fraction of the runs
    done).

    ``out_dir``: each finished shard is also written there, ``shard-00000.npz`` … (the arrays of
    its rows, as :meth:`Rollout.save` writes them, keys ``q``, ``v``, ``tau``, ``status``,
    ``samples``, ``failed_at``, ``message``), each file written whole or not at all, and
    ``manifest.json`` (the hashes of the model and of the arguments, the shard ranges and which
    shards are done) is updated after each. A call with an ``out_dir`` holding a manifest of the
    same model and arguments runs only the shards not done (their ranges from the manifest; the
    others are read back from their files); one of another model or other arguments is a
    ValueError. ``gather=False`` (with ``out_dir``) leaves the records in the shard files
    (``q``, ``v``, ``tau`` of the result are None; :func:`load` reads them), for datasets larger
    than memory.

    ``info`` of the result: ``shards`` (their ranges), ``ran`` (the indices of the shards run by
    this call), ``skipped`` (those read back from ``out_dir``), ``nodes`` (the Ray node id that
    ran each shard, None for a skipped one), ``wall_time``.
    """
    t_start = time.perf_counter()
    # the arguments, checked here before anything goes to the cluster
    integrator, q0, v0, steps, dt, tau, per_run_tau, record = check_run_arguments(
        model, q0, v0, steps, dt, integrator, tau, controller, ground, joint_limits, record)
    n = len(q0)
    if n < 1:
        raise ValueError("argument 'q0' has no rows (runs)")
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1):
        raise ValueError(f"argument 'threads' must be a positive integer or None, got {threads!r}")
    if isinstance(max_retries, bool) or not isinstance(max_retries, (int, np.integer)) or max_retries < 0:
        raise ValueError(f"argument 'max_retries' must be a non-negative integer, got {max_retries!r}")
    if not gather and out_dir is None:
        raise ValueError("gather=False keeps the records in the shard files only: it needs an out_dir")
    kwargs = dict(steps=steps, dt=dt, integrator=integrator, controller=controller, joint_dynamics=joint_dynamics,
                  ground=ground, joint_limits=bool(joint_limits),
                  record=record, f_ext=f_ext, max_speed=max_speed, chunk=chunk)

    # the result arrays
    shapes = record_shapes(model, n, steps, record) if gather else {}
    if out is None:
        need = 8 * sum(int(np.prod(s)) for s in shapes.values())
        if need > 0.8 * _physical_memory():
            raise ValueError(
                f"the records {', '.join(shapes)} of {n} runs x {steps + 1} samples take {need / 2**30:.1f} GiB, more than "
                f"80% of this machine's {_physical_memory() / 2**30:.1f} GiB of memory: pass out=DIRECTORY (memory-mapped "
                ".npy files), out_dir with gather=False, or record fewer arrays (record=)")
        arrays = {k: np.empty(s) for k, s in shapes.items()}
    else:
        arrays = _out_arrays(out, shapes)
    status = np.zeros(n, dtype=np.int8)
    samples = np.full(n, steps + 1, dtype=np.int64)
    failed_at = np.full(n, np.nan)
    message = [""] * n

    def put(a: int, b: int, part: dict) -> None:
        for k in arrays:
            arrays[k][a:b] = part[k]
        status[a:b] = part["status"]
        samples[a:b] = part["samples"]
        failed_at[a:b] = part["failed_at"]
        message[a:b] = [str(m) for m in part["message"]]

    ray = _ray()
    if not ray.is_initialized():
        ray.init(address=address, log_to_driver=False)

    # the shards, and what out_dir holds of them
    manifest = None
    if out_dir is not None:
        out_dir = os.fspath(out_dir)
        os.makedirs(out_dir, exist_ok=True)
        mh = model_hash(model)
        ah = _digest(q0, v0, tau, steps, dt, integrator, controller, joint_dynamics,
                     None if ground is None else ground.as_tuple(), bool(joint_limits), tuple(sorted(record)),
                     f_ext if not isinstance(f_ext, dict) else sorted((k, np.asarray(w, dtype=float)) for k, w in f_ext.items()),
                     float(max_speed))
        manifest = _read_manifest(out_dir)
        if manifest is not None:
            for what, h, old in (("model", mh, manifest["model_hash"]), ("arguments", ah, manifest["arguments_hash"])):
                if h != old:
                    raise ValueError(
                        f"out_dir '{out_dir}' holds shards of a rollout with a different {what} (its {MANIFEST} has {what} hash "
                        f"{old[:12]}…, this call's is {h[:12]}…): use another out_dir, or remove this one to start again")
            ranges = [tuple(s["range"]) for s in manifest["shards"]]
            if shards is not None and ranges != shard_ranges(n, shards):
                raise ValueError(f"out_dir '{out_dir}' holds {len(ranges)} shards, not the {shards} asked for: leave "
                                 "'shards' out (or give the same number) to resume it")
            for s in manifest["shards"]:
                if s["done"] and not os.path.exists(os.path.join(out_dir, s["file"])):
                    s["done"] = False
        else:
            if shards is None:
                shards = _default_shards(ray, n, threads)
            ranges = shard_ranges(n, shards)
            manifest = {"version": _VERSION, "model": model.name, "model_hash": mh, "arguments_hash": ah, "n": n,
                        "steps": steps, "dt": dt, "integrator": integrator, "record": list(record),
                        "shards": [{"range": [a, b], "file": f"shard-{i:05d}.npz", "done": False}
                                   for i, (a, b) in enumerate(ranges)]}
            _write_manifest(out_dir, manifest)
    else:
        ranges = shard_ranges(n, shards if shards is not None else _default_shards(ray, n, threads))

    # progress across the shards (treedyn._progress: True, a tqdm bar or a callable)
    callback, close_bar = progress_callback(progress, n, "rolling out", "run")
    done_runs = 0
    nodes: list = [None] * len(ranges)
    skipped, todo = [], []
    for i, (a, b) in enumerate(ranges):
        if manifest is not None and manifest["shards"][i]["done"]:
            with np.load(os.path.join(out_dir, manifest["shards"][i]["file"])) as z:
                put(a, b, {k: z[k] for k in z.files})
            skipped.append(i)
            done_runs += b - a
        else:
            todo.append(i)

    options = dict(num_cpus=threads or 1, max_retries=max_retries, retry_exceptions=False, scheduling_strategy="SPREAD")
    options.update(task_options or {})
    task = ray.remote(_run_shard).options(**options)
    pending = {}
    try:
        if todo:
            model_ref = ray.put(model)
            for i in todo:
                a, b = ranges[i]
                part = tau[a:b] if per_run_tau else tau
                pending[task.remote(model_ref, q0[a:b], v0[a:b], part, kwargs, threads)] = i
        if callback is not None and done_runs:
            callback(done_runs / n)
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            for ref in ready:
                i = pending.pop(ref)
                part, where = ray.get(ref)
                a, b = ranges[i]
                put(a, b, part)
                nodes[i] = where["node"]
                if manifest is not None:
                    s = manifest["shards"][i]
                    _write_atomic(os.path.join(out_dir, s["file"]), lambda f: np.savez(f, **part))
                    s["done"] = True
                    s["node"] = where["node"]
                    _write_manifest(out_dir, manifest)
                done_runs += b - a
                if callback is not None:
                    callback(done_runs / n)
    finally:
        for ref in pending:
            ray.cancel(ref)
        close_bar()
    for a in arrays.values():
        if isinstance(a, np.memmap):
            a.flush()
    t = np.arange(steps + 1, dtype=float) * dt
    info = {"wall_time": time.perf_counter() - t_start, "integrator": integrator, "dt": dt, "steps": steps,
            "shards": ranges, "ran": todo, "skipped": skipped, "nodes": nodes, "threads": threads,
            "out_dir": out_dir}
    return Rollout(t=t, status=status, samples=samples, failed_at=failed_at, message=message, info=info,
                   **{k: arrays.get(k) for k in ALL_RECORDS})


def _default_shards(ray, n: int, threads) -> int:
    """Four shards per task slot of the cluster (its CPUs over ``threads``), at most one per run."""
    cpus = int(ray.cluster_resources().get("CPU", 1))
    return max(1, min(n, 4 * max(1, cpus // (threads or 1))))


__all__ = ["rollout", "load", "shard_ranges", "model_hash", "MANIFEST", "STATUS"]
