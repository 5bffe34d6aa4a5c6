"""The ``treedyn`` command line: ``treedyn info MODEL`` and ``treedyn check MODEL``."""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

from . import __version__
from ._core import Model, ModelError
from .models import bundled_model_names, load


def _load(args) -> Model:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = load(args.model, floating_base=args.floating_base)
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    return model


def cmd_info(args) -> int:
    model = _load(args)
    print(f"model      {model.name}  ({args.model})")
    print(f"nq, nv     {model.nq}, {model.nv}")
    print(f"bodies     {model.n_bodies} (body 0 '{model.body_names[0]}' fixed)")
    print(f"frames     {len(model.frame_names)} (one per URDF link)")
    print(f"total mass {model.total_mass:.6g} kg")
    g = model.gravity
    print(f"gravity    ({g[0]:g}, {g[1]:g}, {g[2]:g}) m/s^2")
    print()
    lo, hi = model.lower_position_limit, model.upper_position_limit
    eff, vel = model.effort_limit, model.velocity_limit
    masses = model.body_masses
    header = f"{'#':>3}  {'joint':<24} {'type':<10} {'parent -> body':<36} {'q':>4} {'v':>4} {'mass kg':>9}  limits"
    print(header)
    print("-" * len(header))
    for i, name in enumerate(model.joint_names, start=1):
        iq, iv = model.q_index(name), model.v_index(name)
        nq, nv = model.joint_dims(name)
        parent = model.body_names[model.parents[i]]
        link = f"{parent} -> {model.body_names[i]}"
        if nq == 1 and np.isfinite(lo[iq]):
            lim = f"[{lo[iq]:.4g}, {hi[iq]:.4g}]"
        elif nq == 1:
            lim = "unbounded"
        else:
            lim = "-"
        if nv == 1 and np.isfinite(eff[iv]):
            lim += f" effort {eff[iv]:g} vel {vel[iv]:g}"
        qs = f"{iq}" if nq == 1 else f"{iq}:{iq + nq}"
        vs = f"{iv}" if nv == 1 else f"{iv}:{iv + nv}"
        print(f"{i:>3}  {name:<24} {model.joint_types[i - 1]:<10} {link:<36} {qs:>4} {vs:>4} {masses[i]:>9.4g}  {lim}")
    return 0


def cmd_check(args) -> int:
    from .selfcheck import model_warnings, run_checks

    model = _load(args)
    print(f"{model.name}: nq={model.nq} nv={model.nv} bodies={model.n_bodies} mass={model.total_mass:.6g} kg")
    print(f"self-checks on {args.states} random states (seed {args.seed}):")
    t0 = time.perf_counter()
    checks = run_checks(model, states=args.states, seed=args.seed)
    width = max(len(c.name) for c in checks)
    for c in checks:
        status = "ok  " if c.passed else "FAIL"
        print(f"  {status} {c.name:<{width}}  residual {c.residual:.2e}  (tolerance {c.tolerance:.0e})")
    failed = [c for c in checks if not c.passed]
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed ({time.perf_counter() - t0:.2f} s)")
    notes = model_warnings(model, states=args.states, seed=args.seed)
    if notes:
        print("model notes:")
        for n in notes:
            print(f"  - {n}")
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="treedyn",
        description="Rigid-body dynamics of kinematic trees from URDF.",
        epilog=f"bundled models: {', '.join(bundled_model_names())}",
    )
    parser.add_argument("--version", action="version", version=f"treedyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    def add_model_args(p):
        p.add_argument("model", help="a URDF file or the name of a bundled model")
        p.add_argument("--floating-base", action="store_true", help="attach the root link by a free-flyer joint")

    p = sub.add_parser("info", help="print the model's joints, bodies and mass", description="Print a model summary.")
    add_model_args(p)
    p.set_defaults(func=cmd_info)
    p = sub.add_parser(
        "check",
        help="validate a model and run the algorithm cross-checks on random states",
        description="Run the self-checks (CRBA vs RNEA columns, ABA vs Cholesky, RNEA(ABA) = tau, "
        "Coriolis identities, energy rate, Jacobians vs finite differences) on random states.",
    )
    add_model_args(p)
    p.add_argument("--states", type=int, default=5, help="number of random states (default 5)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.set_defaults(func=cmd_check)

    args = parser.parse_args(argv)
    if getattr(args, "states", 1) < 1:
        parser.error("--states must be at least 1")
    try:
        return args.func(args)
    except (ModelError, ValueError, OSError) as e:
        print(f"treedyn {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
