"""Batched RNEA / ABA of treedyn against Pinocchio's rneaInParallel / abaInParallel on floating-base
robots that need not be in the benchmark's MODELS (held-out models: go1, go2, a1, b1, ...).

For each model (an example-robot-data URDF read with a free-flyer root): N seeded random states in
treedyn's conventions (q = model.random_configuration(seed=SEED + i); v, a, tau uniform in [-1, 1]),
mapped to Pinocchio's with treedyn.interop.pinocchio.PinocchioMap, then python_api.bench_batched
(the same timings and agreement checks as the report's "Batched (Python)" table) on 2 threads (or
--threads) and on 1. Prints one line per model and call, and the JSON with --out.

Usage: python benches/batched.py [--models go1,go2,...] [--threads N] [--batch N] [--repeats R] [--out FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from models import MODELS, load_pair, model_path  # noqa: E402
from python_api import bench_batched  # noqa: E402

# floating quadrupeds of example-robot-data; solo12 and anymal are also in MODELS, the others are
# held out of the benchmark
QUADRUPEDS = {
    "solo12": "solo_description/robots/solo12.urdf",
    "anymal": "anymal_b_simple_description/robots/anymal.urdf",
    "anymal_c": "anymal_c_simple_description/urdf/anymal.urdf",
    "go1": "go1_description/urdf/go1.urdf",
    "go2": "go2_description/urdf/go2.urdf",
    "a1": "a1_description/urdf/a1.urdf",
    "b1": "b1_description/urdf/b1.urdf",
    "laikago": "laikago_description/urdf/laikago.urdf",
    "hyq": "hyq_description/robots/hyq_no_sensors.urdf",
}


def states(name: str, rel: str, count: int, seed: int) -> dict:
    """A header and states in bench_batched's form (as python_api.read_states returns)."""
    from treedyn.interop.pinocchio import PinocchioMap

    path = model_path(rel)
    td, pm = load_pair(path, "urdf", True)
    pmap = PinocchioMap(td, pm)
    rng = np.random.default_rng(seed)
    q = np.stack([np.asarray(td.random_configuration(seed=seed + i), dtype=np.float64) for i in range(count)])
    v, a, tau = (rng.uniform(-1.0, 1.0, (count, td.nv)) for _ in range(3))
    T = {"q": q, "v": v, "a": a, "tau": tau}
    P = {"q": pmap.q_to_pin(q), "v": pmap.v_to_pin(v), "a": pmap.v_to_pin(a), "tau": pmap.v_to_pin(tau)}
    return {"name": name, "path": path, "format": "urdf", "floating": True, "mimic": False, "nq": int(td.nq),
            "nv": int(td.nv), "pin_nq": int(pm.nq), "count": count, "treedyn": T, "pinocchio": P}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--models", default="solo12,anymal,go1,go2,a1", help=f"comma-separated, of {','.join(QUADRUPEDS)}")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--count", type=int, default=1000, help="distinct states (cycled over the batch)")
    ap.add_argument("--seed", type=int, default=20240601)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    in_bench = {n for n, _, _ in MODELS}
    result = {}
    for name in [n for n in args.models.split(",") if n]:
        if name not in QUADRUPEDS:
            raise SystemExit(f"unknown model {name!r}; known: {', '.join(QUADRUPEDS)}")
        h = states(name, QUADRUPEDS[name], args.count, args.seed)
        for threads in sorted({args.threads, 1}, reverse=True):
            r = bench_batched(h, batch=args.batch, num_threads=threads, repeats=args.repeats)
            result[f"{name} ({threads} threads)"] = r
            ns = r["ns_per_state"]
            for alg in ("rnea", "aba"):
                pin_ns = ns[f"{alg}: pin.{alg}InParallel ({threads} threads)"]
                td_ns = ns[f"{alg}: treedyn model.{alg} batched ({threads} threads)"]
                held = "" if name in in_bench else " (held out)"
                print(f"{name}{held} nv={h['nv']} {alg} {threads} thr: pin {pin_ns:8.1f} ns/state, "
                      f"treedyn {td_ns:8.1f} ns/state, ratio {td_ns / pin_ns:.3f}", flush=True)
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
