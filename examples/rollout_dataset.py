"""A dataset for learning the dynamics: samples (q, v, τ, q̈) of many rollouts, here or on Ray.

    python examples/rollout_dataset.py --n 1000 --steps 200 --out dataset.npz            # here
    python examples/rollout_dataset.py --n 100000 --steps 1000 --ray auto --out data.npz  # a cluster

1. Random initial states: configurations from ``model.random_configuration`` (seeded, moved
   towards the neutral one by ``--q0-spread``), velocities uniform in ``[-v0-spread, v0-spread]``.
2. Random open-loop torques per run, to excite the dynamics: gravity compensation at the initial
   state plus a sum of three sines per joint (random amplitudes up to ``--tau-scale`` N·m, random
   frequencies up to 5 Hz and phases), seeded.
3. The rollouts: ``td.rollout`` here, ``treedyn.distributed.rollout`` on Ray (``--ray auto`` joins
   the cluster of this machine, ``--ray ray://host:10001`` a remote one, ``--ray local`` starts
   one here); the same arrays either way, bit for bit.
4. q̈ of every recorded state with the torque applied over its step, from ``model.aba`` on all
   of them at once (one batched call, (M, nq) → (M, nv)); the runs that diverged are left out.
   As a check, the mean acceleration of each step, (v[k+1] − v[k]) / dt, agrees with the mean of
   q̈ at its start and at its end (the same torque) to O(dt²).

Writes ``--out`` (npz): ``q`` (M, nq), ``v`` (M, nv), ``tau`` (M, nv), ``qdd`` (M, nv), ``run``
(M,) (the run of each sample), ``t`` (M,) and ``q0``, ``v0`` of the runs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import treedyn as td
from treedyn.rollouts import random_states


def torques(model: td.Model, q0: np.ndarray, steps: int, dt: float, scale: float, seed: int) -> np.ndarray:
    """(N, steps, nv) open-loop torques: gravity compensation at q0 plus three random sines per
    joint."""
    rng = np.random.default_rng(seed)
    n, nv = len(q0), model.nv
    t = np.arange(steps) * dt
    amp = rng.uniform(0, scale, (n, 1, nv, 3))
    freq = rng.uniform(0.2, 5.0, (n, 1, nv, 3))
    phase = rng.uniform(0, 2 * np.pi, (n, 1, nv, 3))
    sines = (amp * np.sin(2 * np.pi * freq * t[None, :, None, None] + phase)).sum(axis=-1)
    return model.gravity_forces(q0)[:, None, :] + sines


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="arm7", help="a bundled model, URDF or MJCF file (default arm7)")
    ap.add_argument("--n", type=int, default=1000, help="runs (default 1000)")
    ap.add_argument("--steps", type=int, default=200, help="steps per run (default 200)")
    ap.add_argument("--dt", type=float, default=1e-3, help="step, s (default 1e-3)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the states and torques (default 0)")
    ap.add_argument("--q0-spread", type=float, default=1.0, help="configurations neutral + s (random - neutral)")
    ap.add_argument("--v0-spread", type=float, default=0.5, help="velocities uniform in [-s, s] (default 0.5)")
    ap.add_argument("--tau-scale", type=float, default=2.0, help="amplitude of each sine, N m (default 2)")
    ap.add_argument("--ray", metavar="auto|ADDRESS|local", help="roll out on Ray")
    ap.add_argument("--shards", type=int, help="with --ray: number of shards")
    ap.add_argument("--out", default="dataset.npz", help="the dataset (npz)")
    args = ap.parse_args(argv)

    model = td.load(args.model)
    q0, v0 = random_states(model, args.n, seed=args.seed, q_spread=args.q0_spread, v_spread=args.v0_spread)
    tau = torques(model, q0, args.steps, args.dt, args.tau_scale, args.seed)
    start = time.perf_counter()
    kw = dict(steps=args.steps, dt=args.dt, integrator="rk4", tau=tau)
    if args.ray is None:
        r = td.rollout(model, q0, v0, **kw)
        where = "here"
    else:
        from treedyn import distributed

        r = distributed.rollout(model, q0, v0, address=None if args.ray == "local" else args.ray, shards=args.shards, **kw)
        where = f"on Ray, {len(r.info['shards'])} shards on {len(set(r.info['nodes']))} nodes"
    wall = time.perf_counter() - start

    # every state at the start of a step, with the torque held over that step, of the runs that finished
    ok = np.flatnonzero(r.ok)
    q = r.q[ok, :-1].reshape(-1, model.nq)
    v = r.v[ok, :-1].reshape(-1, model.nv)
    u = r.tau[ok].reshape(-1, model.nv)
    qdd = model.aba(q, v, u)  # one batched call over all samples
    # the check: the mean acceleration over each step against the trapezoid of q̈ at its two ends
    # (the same torque), which agree to O(dt²)
    qdd_end = model.aba(r.q[ok, 1:].reshape(-1, model.nq), r.v[ok, 1:].reshape(-1, model.nv), u)
    fd = ((r.v[ok, 1:] - r.v[ok, :-1]) / args.dt).reshape(-1, model.nv)
    check = np.abs(fd - (qdd + qdd_end) / 2).max() / max(np.abs(qdd).max(), 1e-12)
    run = np.repeat(ok, args.steps)
    t = np.tile(r.t[:-1], len(ok))
    np.savez(args.out, q=q, v=v, tau=u, qdd=qdd, run=run, t=t, q0=q0, v0=v0)
    print(f"{model.name}: {args.n} runs x {args.steps} steps rolled out {where} in {wall:.2f} s; "
          f"{len(ok)} finished, {args.n - len(ok)} diverged")
    print(f"  {len(q)} samples (q, v, tau, qdd); step mean acceleration vs trapezoid of qdd: {check:.1e} of max |qdd| (O(dt^2))")
    print(f"  wrote {args.out}")


if __name__ == "__main__":
    main()
