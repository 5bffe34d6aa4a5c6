"""A quadruped that drops, lands and stands: ANYmal (example-robot-data's anymal_b_simple, primitive
collision shapes) released 10 cm above its standing posture onto a ground with friction 0.8, its
twelve joints under PD to that posture (the floating base is not actuated).

    python examples/quadruped_stand.py [--duration 3] [--out demo/quadruped.npz] [--plot ...] [--html ...]

Prints the settled height, the summed normal force against m g, the deepest penetration and the
wall time; writes the trajectory, a plot with the contact-force panel and the 3D replay.
"""

from __future__ import annotations

import argparse
import os
import sysconfig
import warnings
import xml.etree.ElementTree as ET

import numpy as np

import treedyn as td


def anymal_files() -> tuple[str, str]:
    """The URDF and SRDF of example-robot-data's anymal_b_simple (pip package example-robot-data)."""
    for key in ("purelib", "platlib"):
        d = os.path.join(sysconfig.get_paths()[key], "cmeel.prefix", "share", "example-robot-data", "robots",
                         "anymal_b_simple_description")
        if os.path.isdir(d):
            return os.path.join(d, "robots", "anymal.urdf"), os.path.join(d, "srdf", "anymal.srdf")
    raise FileNotFoundError("example-robot-data is not installed (pip install example-robot-data)")


def standing_posture(model: td.Model, srdf: str) -> np.ndarray:
    """The SRDF's `standing` group state as a treedyn configuration (free-flyer [x y z qw qx qy qz])."""
    q = model.neutral()
    for state in ET.parse(srdf).getroot().iter("group_state"):
        if state.get("name") != "standing":
            continue
        for j in state.iter("joint"):
            values = [float(x) for x in j.get("value").split()]
            if j.get("name") == "root_joint":  # Pinocchio's [x y z qx qy qz qw]
                q[:7] = values[:3] + [values[6]] + values[3:6]
            else:
                q[model.q_index(j.get("name"))] = values[0]
        return q
    raise ValueError(f"{srdf}: no 'standing' group state")


def run(duration: float = 3.0, drop: float = 0.1, kp: float = 300.0, kd: float = 10.0, friction: float = 0.8):
    urdf, srdf = anymal_files()
    model = td.Model.from_urdf(urdf, floating_base=True)
    stand = standing_posture(model, srdf)
    q0 = stand.copy()
    q0[2] += drop
    pd = td.controllers.PD(kp=kp, kd=kd, q_target=stand, gravity_feedforward=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no skipped geometry in this file; keep the run quiet anyway
        traj = td.simulate(model, q0, t_span=duration, dt=1e-3, controller=pd,
                           ground=td.Ground(height=0.0, friction=friction), joint_limits=True)
    return model, traj


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=3.0, help="simulated time, s (default 3)")
    ap.add_argument("--out", help="write the trajectory (.npz)")
    ap.add_argument("--plot", help="write a PNG (with the contact-force panel)")
    ap.add_argument("--html", help="write the 3D replay")
    args = ap.parse_args()
    model, traj = run(args.duration)
    mg = model.total_mass * 9.81
    n_last = max(1, len(traj) // 10)
    print(f"{model.name}: {args.duration:g} s, {len(traj)} samples, {traj.contact_forces.shape[1]} contact candidates, "
          f"wall time {traj.info['wall_time']:.2f} s ({traj.steps / traj.info['wall_time']:.0f} steps/s)")
    print(f"  base height {traj.q[0, 2]:.4f} m -> {traj.q[-1, 2]:.4f} m, base speed at the end "
          f"{np.abs(traj.v[-1, :6]).max():.2e}")
    print(f"  normal force over the last 10 %: {traj.contact_normal_force_total[-n_last:].mean():.3f} N "
          f"(m g = {mg:.3f} N)")
    print(f"  max penetration {traj.max_penetration.max() * 1e3:.3f} mm overall, "
          f"{traj.max_penetration[-n_last:].max() * 1e3:.3f} mm over the last 10 %")
    if args.out:
        os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
        traj.save(args.out)
        print(f"  wrote {args.out}")
    if args.plot:
        traj.plot(args.plot, joint_names=model.joint_names, title=f"{model.name} drops and stands")
        print(f"  wrote {args.plot}")
    if args.html:
        traj.to_html(model, args.html, title=f"{model.name} drops and stands")
        print(f"  wrote {args.html}")


if __name__ == "__main__":
    main()
