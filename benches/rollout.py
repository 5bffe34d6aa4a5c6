"""Rollout throughput: time per state-step of td.rollout against mujoco.rollout on the same MJCF
models, against a Python loop of td.simulate, with 1 and 2 threads -> bench/rollout.md.

Both libraries run the same N initial states (random_states: random configurations, velocities
uniform in [-0.5, 0.5]; MuJoCo's qvel converted from treedyn's v by treedyn.interop.mujoco) for the
same steps of RK4 at dt = 1 ms, with zero joint forces and the same rigid-body dynamics only:
MuJoCo with its constraints (contacts, limits, equalities) and contact detection, springs, dampers
and actuators disabled (m.opt.disableflags), treedyn without joint dynamics. Both keep every state
(treedyn q, v, tau; MuJoCo its full physics state). Each figure is the best of --repeats timed
calls after one warm-up call. The final states are compared as a check that both ran the same
dynamics (the two RK4s differ on the quaternions, so they agree to the integration error, not to
the bit).

Last, treedyn.distributed.rollout on a local Ray of 1 and 2 worker CPUs against td.rollout with as
many threads (--ray-workers; needs ray).

Usage: python benches/rollout.py [--n 128] [--steps 500] [--repeats 3] [--ray-workers 1,2] [--out bench/rollout.md]
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import time
import warnings

import numpy as np

import treedyn as td
from treedyn.interop.mujoco import MujocoMap

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def model_files():
    yield "treedyn humanoid (models/humanoid.xml)", os.path.join(ROOT, "models", "humanoid.xml")
    try:
        import gymnasium

        assets = os.path.join(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets")
        yield "gymnasium humanoid.xml", os.path.join(assets, "humanoid.xml")
        yield "gymnasium ant.xml", os.path.join(assets, "ant.xml")
    except ImportError:
        print("gymnasium not installed: its models skipped", file=sys.stderr)


def best(f, repeats):
    f()  # warm-up (threads started, pages touched)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return min(times)


def bench_model(label, path, n, steps, dt, repeats, python_runs):
    import mujoco
    from mujoco import rollout as mj_rollout

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # what treedyn does not load (actuators, ...) is named in a warning
        model = td.Model.from_mjcf(path)
    m = mujoco.MjModel.from_xml_path(path)
    D = mujoco.mjtDisableBit
    m.opt.disableflags |= D.mjDSBL_CONSTRAINT | D.mjDSBL_CONTACT | D.mjDSBL_SPRING | D.mjDSBL_DAMPER | D.mjDSBL_ACTUATION
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    m.opt.timestep = dt
    mmap = MujocoMap(model, m)
    q0, v0 = td.rollouts.random_states(model, n, seed=0, v_spread=0.5)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    nstate = mujoco.mj_stateSize(m, spec)
    d = mujoco.MjData(m)
    init = np.empty((n, nstate))
    for i in range(n):
        mujoco.mj_resetData(m, d)
        d.qpos[:] = q0[i]
        d.qvel[:] = mmap.v_to_mujoco(q0[i], v0[i])
        mujoco.mj_getState(m, d, init[i], spec)
    control = np.zeros((n, steps, m.nu))
    mj_state = np.empty((n, steps, nstate))
    rows = []
    for threads in (1, 2):
        td.set_num_threads(threads)
        out = {"q": np.empty((n, steps + 1, model.nq)), "v": np.empty((n, steps + 1, model.nv)),
               "tau": np.empty((n, steps, model.nv))}
        t_td = best(lambda: td.rollout(model, q0, v0, steps=steps, dt=dt, out=out), repeats)
        datas = [mujoco.MjData(m) for _ in range(threads)]
        with mj_rollout.Rollout(nthread=threads) as r:
            t_mj = best(lambda: r.rollout(m, datas, init, control, state=mj_state), repeats)
        rows.append((threads, t_td / (n * steps), t_mj / (n * steps)))
    # the same dynamics: final configurations of both (qpos follows time in state[1:1+nq])
    res = td.rollout(model, q0, v0, steps=steps, dt=dt)
    qpos_end = mj_state[:, -1, 1:1 + m.nq]
    diff = float(np.max(np.abs(res.q[:, -1] - qpos_end)))
    diverged = int((~res.ok).sum())
    # a Python loop of td.simulate, one call per run (1 thread: simulate is single-threaded)
    td.set_num_threads(1)
    k = min(python_runs, n)

    def loop():
        for i in range(k):
            td.simulate(model, q0[i], v0[i], t_span=(0.0, steps * dt), dt=dt)

    t_loop = best(loop, repeats) / (k * steps)
    return {"label": label, "nq": model.nq, "nv": model.nv, "rows": rows, "loop": t_loop, "diff": diff,
            "diverged": diverged}


def bench_ray(path, n, steps, dt, repeats, workers):
    """Time per state-step of treedyn.distributed.rollout on a local Ray of w worker CPUs (w in
    ``workers``, 1 thread per task, 4 shards per worker), against td.rollout with 1 and w threads,
    on the same runs; and whether the Ray arrays are bit-identical to td.rollout's."""
    import ray

    from treedyn import distributed

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = td.Model.from_mjcf(path)
    q0, v0 = td.rollouts.random_states(model, n, seed=0, v_spread=0.5)
    rows = []
    for w in workers:
        td.set_num_threads(w)
        ref = td.rollout(model, q0, v0, steps=steps, dt=dt)
        t_local = best(lambda: td.rollout(model, q0, v0, steps=steps, dt=dt), repeats)
        ray.init(num_cpus=w, include_dashboard=False, log_to_driver=False)
        try:
            got = {}

            def call():
                got["r"] = distributed.rollout(model, q0, v0, steps=steps, dt=dt, shards=4 * w, threads=1)

            t_ray = best(call, repeats)
        finally:
            ray.shutdown()
        r = got["r"]
        same = all(np.array_equal(getattr(r, k), getattr(ref, k), equal_nan=True) for k in ("q", "v", "tau"))
        rows.append((w, t_local / (n * steps), t_ray / (n * steps), same))
    return rows


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n", type=int, default=128, help="runs (default 128)")
    p.add_argument("--steps", type=int, default=500, help="steps per run (default 500)")
    p.add_argument("--dt", type=float, default=1e-3)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--python-runs", type=int, default=16, help="runs of the td.simulate loop (default 16)")
    p.add_argument("--out", default=os.path.join(ROOT, "bench", "rollout.md"))
    p.add_argument("--ray-workers", default="1,2",
                   help="Ray worker counts of the treedyn.distributed rows, comma-separated ('' for none; default 1,2)")
    args = p.parse_args()
    import mujoco

    threads_before = td.get_num_threads()
    results = [bench_model(label, path, args.n, args.steps, args.dt, args.repeats, args.python_runs)
               for label, path in model_files()]
    workers = [int(w) for w in args.ray_workers.split(",") if w]
    ray_rows = []
    if workers:
        try:
            import ray  # noqa: F401
        except ImportError:
            print("ray not installed: the treedyn.distributed rows skipped", file=sys.stderr)
            workers = []
    if workers:
        ray_rows = bench_ray(os.path.join(ROOT, "models", "humanoid.xml"), args.n, args.steps, args.dt, args.repeats, workers)
    td.set_num_threads(threads_before)
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    lines = [
        "# Rollouts: td.rollout vs mujoco.rollout",
        "",
        f"{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} CPUs, load average before the run {load[0]:.2f}; treedyn {td.__version__}, mujoco {mujoco.__version__}.",
        f"`python benches/rollout.py --n {args.n} --steps {args.steps} --repeats {args.repeats}`: {args.n} runs x "
        f"{args.steps} steps of RK4 at dt = {args.dt:g} s, zero joint forces, rigid-body dynamics only (MuJoCo: "
        "constraints, contact, springs, dampers, actuation disabled). Time per state-step (one run advanced by one step), "
        f"best of {args.repeats}; the Python loop is {args.python_runs} td.simulate calls, one per run, 1 thread.",
        "",
        "| model | nq / nv | threads | td.rollout µs | mujoco.rollout µs | td / mujoco | td.simulate loop µs | max abs q diff at the end |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        for threads, t_td, t_mj in r["rows"]:
            loop = f"{1e6 * r['loop']:.3f}" if threads == 1 else ""
            lines.append(f"| {r['label']} | {r['nq']} / {r['nv']} | {threads} | {1e6 * t_td:.3f} | {1e6 * t_mj:.3f} | "
                         f"{t_td / t_mj:.2f} | {loop} | {r['diff']:.1e} |")
    lines.append("")
    for r in results:
        scale_td = r["rows"][0][1] / r["rows"][1][1]
        scale_mj = r["rows"][0][2] / r["rows"][1][2]
        lines.append(f"- {r['label']}: 2-thread speed-up td {scale_td:.2f}x, mujoco {scale_mj:.2f}x; "
                     f"td.rollout vs the td.simulate loop (1 thread) {r['loop'] / r['rows'][0][1]:.2f}x faster; "
                     f"runs diverged {r['diverged']}")
    if ray_rows:
        lines += [
            "",
            "## treedyn.distributed.rollout on a local Ray",
            "",
            f"The treedyn humanoid, the same {args.n} runs x {args.steps} steps: td.rollout with w threads against "
            f"treedyn.distributed.rollout on `ray.init(num_cpus=w)` (4 shards per worker, 1 thread per task; Ray "
            "started before the timed calls), time per state-step, best of "
            f"{args.repeats} after a warm-up call.",
            "",
            "| workers / threads w | td.rollout µs | distributed.rollout µs | Ray / local | bit-identical |",
            "|---|---|---|---|---|",
        ]
        for w, t_local, t_ray, same in ray_rows:
            lines.append(f"| {w} | {1e6 * t_local:.3f} | {1e6 * t_ray:.3f} | {t_ray / t_local:.2f} | {'yes' if same else 'NO'} |")
    text = "\n".join(lines) + "\n"
    print(text)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as f:
        f.write(text)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
