"""Contact simulation throughput: treedyn's td.simulate with a ground against MuJoCo's mj_step on
the same MJCF model (gymnasium's ant.xml: a free torso on four two-hinge legs, capsules and a
sphere), both dropping the ant from its initial pose and letting it settle under zero control.

treedyn: semi-implicit Euler time stepping with the ground contact solve (ground friction 1, the
ant's geoms' default) and the joint limits and joint damping the file sets (as MuJoCo applies
them), dt = 1 ms, recording every sample (q, v, a, τ, energies, contact arrays).
MuJoCo: the same model with timestep 1 ms, its semi-implicit Euler, elliptic friction cones (like
treedyn's cone) and everything else as the file sets it (its floor plane, contact solver,
actuators idle). Each figure is the best of --repeats runs of --steps steps. Prints a table and,
with --out, writes it as markdown. The two simulators differ in their contact models (MuJoCo's
soft constraints against treedyn's hard ones), so the settled heights agree only roughly; they
are printed as a check that both ran a drop of the same robot.

Usage: python benches/contact.py [--steps 2000] [--repeats 3] [--out bench/contact.md]
"""

from __future__ import annotations

import argparse
import os
import platform
import time
import warnings

import numpy as np

import treedyn as td


def ant_path() -> str:
    import gymnasium

    return os.path.join(os.path.dirname(gymnasium.__file__), "envs", "mujoco", "assets", "ant.xml")


def initial_pose(path: str) -> np.ndarray:
    """MuJoCo's qpos0 (the torso at its written pose): treedyn's q has the same layout for this
    model (a free joint [x y z qw qx qy qz], then the hinges in document order)."""
    import mujoco

    return np.array(mujoco.MjModel.from_xml_path(path).qpos0)


def time_treedyn(path: str, steps: int, repeats: int):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = td.Model.from_mjcf(path)
        q0 = initial_pose(path)
        assert len(q0) == model.nq
        best, tr = np.inf, None
        for _ in range(repeats):
            t0 = time.perf_counter()
            tr = td.simulate(model, q0, t_span=steps * 1e-3, dt=1e-3, joint_dynamics=True, joint_limits=True,
                             ground=td.Ground(height=0.0, friction=1.0))
            best = min(best, time.perf_counter() - t0)
    missed = int((~tr.contact_converged).sum())
    return best, tr.q[-1, 2], len(model.contact_candidates), tr.max_penetration.max(), missed, float(tr.contact_residual.max())


def time_mujoco(path: str, steps: int, repeats: int):
    import mujoco

    m = mujoco.MjModel.from_xml_path(path)
    m.opt.timestep = 1e-3
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    m.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    d = mujoco.MjData(m)
    best = np.inf
    for _ in range(repeats):
        mujoco.mj_resetData(m, d)
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        best = min(best, time.perf_counter() - t0)
    return best, d.qpos[2]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", help="write the table (markdown)")
    args = ap.parse_args()
    path = ant_path()
    t_td, z_td, n_c, pen, missed, residual = time_treedyn(path, args.steps, args.repeats)
    t_mj, z_mj = time_mujoco(path, args.steps, args.repeats)
    lines = [
        f"# Contact simulation: gymnasium ant.xml dropped, {args.steps} steps of 1 ms, best of {args.repeats}",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, {platform.python_implementation()} {platform.python_version()}; "
        f"treedyn {td.__version__}.",
        "",
        "| simulator | steps/s | µs/step | torso z at the end (m) |",
        "|---|---:|---:|---:|",
        f"| treedyn td.simulate, ground ({n_c} candidates) and joint limits, semi-implicit Euler | {args.steps / t_td:,.0f} | "
        f"{1e6 * t_td / args.steps:.1f} | {z_td:.4f} |",
        f"| MuJoCo mj_step (Python loop), Euler, elliptic cones | {args.steps / t_mj:,.0f} | "
        f"{1e6 * t_mj / args.steps:.1f} | {z_mj:.4f} |",
        "",
        f"treedyn's deepest penetration: {pen * 1e3:.3f} mm; its contact solve missed its tolerance in {missed} of "
        f"{args.steps} steps (largest residual {residual:.2e} m/s). MuJoCo's loop pays one Python call per step; "
        "td.simulate runs its loop in Rust and records every sample.",
    ]
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)


if __name__ == "__main__":
    main()
