"""Generate the benchmark states, the same ones for treedyn and for Pinocchio.

For each model of models.MODELS: N seeded random states in treedyn's conventions
(q = model.random_configuration(seed=SEED + i); v, a, tau uniform in [-1, 1]) converted to
Pinocchio's conventions with treedyn.interop.pinocchio.PinocchioMap. Written under OUT
(default bench/states, or $TREEDYN_BENCH_STATES):

  <name>.json            flat JSON header (one "key": value per line, no nesting)
  <name>.treedyn.f64     q (count x nq), then v, a, tau (count x nv each); row-major, little-endian float64
  <name>.pinocchio.f64   the same states for Pinocchio: q (count x pin_nq), v, a, tau (count x nv)

Usage: python benches/states.py [--count N] [--seed S] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from models import MIMIC, MODELS, PositionalMap, default_states_dir, load_pair, model_format, model_path, pin_forward_dynamics  # noqa: E402


def import_treedyn():
    """import treedyn, retrying a few times (the extension may be being rebuilt)."""
    for attempt in range(10):
        try:
            import treedyn  # noqa: F401
            from treedyn.interop.pinocchio import PinocchioMap  # noqa: F401

            return treedyn
        except ImportError:
            if attempt == 9:
                raise
            time.sleep(3)


def load_models(name: str, rel: str, floating: bool):
    """(treedyn model, pinocchio model, map between their conventions) of one benchmark model."""
    import_treedyn()
    from treedyn.interop.pinocchio import PinocchioMap

    path = model_path(rel)
    if not os.path.exists(path):
        raise SystemExit(f"{name}: model file not found: {path} (is its wheel installed in this Python?)")
    td, pm = load_pair(path, model_format(rel), floating, name in MIMIC)
    return td, pm, (PositionalMap(td, pm) if model_format(rel) == "mjcf" else PinocchioMap(td, pm))


def jacobian_frame(td, pm) -> str:
    """The frame whose Jacobian is timed: the link moved by treedyn's last joint."""
    import pinocchio as pin

    name = list(td.body_names)[-1]
    if not pm.existFrame(name, pin.FrameType.BODY):
        raise SystemExit(f"frame {name!r} has no BODY frame in the Pinocchio model")
    return name


def generate(name: str, rel: str, floating: bool, order: int, count: int, seed: int, out: str) -> dict:
    import pinocchio as pin

    td, pm, pmap = load_models(name, rel, floating)
    nq, nv, pin_nq = int(td.nq), int(td.nv), int(pm.nq)
    rng = np.random.default_rng(seed)
    q = np.stack([np.asarray(td.random_configuration(seed=seed + i), dtype=np.float64) for i in range(count)])
    v = rng.uniform(-1.0, 1.0, (count, nv))
    a = rng.uniform(-1.0, 1.0, (count, nv))
    tau = rng.uniform(-1.0, 1.0, (count, nv))
    q_pin, v_pin, a_pin, tau_pin = pmap.q_to_pin(q), pmap.v_to_pin(v), pmap.v_to_pin(a), pmap.v_to_pin(tau)

    # the two files hold the same states: RNEA and ABA of a few agree between the libraries
    data = pm.createData()
    for k in range(0, count, max(1, count // 10)):
        t_td = np.asarray(td.rnea(q[k], v[k], a[k]))
        t_pin = pmap.v_from_pin(pin.rnea(pm, data, q_pin[k], v_pin[k], a_pin[k]))
        dd_td = np.asarray(td.aba(q[k], v[k], tau[k]))
        fd = pin_forward_dynamics if name in MIMIC else lambda pin, pm, pd, q, v, t: pin.aba(pm, pd, q, v, t)
        dd_pin = pmap.v_from_pin(fd(pin, pm, data, q_pin[k], v_pin[k], tau_pin[k]))
        err = max(np.abs(t_td - t_pin).max() / (1 + np.abs(t_td).max()), np.abs(dd_td - dd_pin).max() / (1 + np.abs(dd_td).max()))
        if not err < 1e-8:
            raise SystemExit(f"{name}: state {k}: treedyn and Pinocchio disagree (relative error {err:.2e})")

    def write(fname, *arrays):
        with open(os.path.join(out, fname), "wb") as f:
            for x in arrays:
                f.write(np.ascontiguousarray(x, dtype="<f8").tobytes())

    write(f"{name}.treedyn.f64", q, v, a, tau)
    write(f"{name}.pinocchio.f64", q_pin, v_pin, a_pin, tau_pin)
    header = {
        "order": order,
        "name": name,
        "path": model_path(rel),
        "format": model_format(rel),
        "floating": floating,
        "mimic": name in MIMIC,
        "nq": nq,
        "nv": nv,
        "pin_nq": pin_nq,
        "count": count,
        "seed": seed,
        "frame": jacobian_frame(td, pm),
        "treedyn_file": f"{name}.treedyn.f64",
        "pinocchio_file": f"{name}.pinocchio.f64",
        "layout": "q (count x nq, or pin_nq), then v, a, tau (count x nv each); row-major little-endian float64",
    }
    with open(os.path.join(out, f"{name}.json"), "w") as f:
        # flat, one key per line: the Rust and C++ readers parse exactly this
        f.write("{\n" + ",\n".join(f"  {json.dumps(k)}: {json.dumps(v)}" for k, v in header.items()) + "\n}\n")
    return header


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=20240601)
    ap.add_argument("--out", default=default_states_dir())
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    for order, (name, rel, floating) in enumerate(MODELS):
        h = generate(name, rel, floating, order, args.count, args.seed, args.out)
        print(f"{name:<11} nq={h['nq']:<3} nv={h['nv']:<3} pin_nq={h['pin_nq']:<3} frame={h['frame']}", file=sys.stderr)
    print(f"wrote {len(MODELS)} x {args.count} states to {args.out}", file=sys.stderr)


if __name__ == "__main__":
    main()
