"""Plots of trajectories (matplotlib, headless)."""

from __future__ import annotations

import os

import numpy as np

from ._optional import require


def plot_trajectory(traj, path=None, joint_names=None, title=None):
    """Four panels over time: joint positions, velocities, torques and energy, and a fifth with the
    contact forces (the summed normal force and the deepest penetration) for a run with a ground.
    Writes a PNG when ``path`` is given (and returns None), else returns the figure. traj.q (n, nq),
    traj.v and traj.tau (n, nv). Needs matplotlib (``pip install 'treedyn[plot]'``)."""
    matplotlib = require("matplotlib", extra="plot", purpose="Trajectory.plot")
    if path is not None:
        matplotlib.use("Agg", force=True)
    plt = require("matplotlib.pyplot", extra="plot", purpose="Trajectory.plot")

    contact = getattr(traj, "ground", None) is not None and traj.contact_normal_force_total is not None
    rows = 5 if contact else 4
    fig, axes = plt.subplots(rows, 1, figsize=(10, 11 + 2.5 * (rows - 4)), sharex=True)
    t = traj.t
    panels = [(traj.q, "position (rad or m)", "q"), (traj.v, "velocity (rad/s or m/s)", "v"),
              (traj.tau, "torque (N·m or N)", "τ")]
    for ax, (x, label, sym) in zip(axes, panels):
        n = x.shape[1] if x.ndim == 2 else 0
        for i in range(n):
            name = joint_names[i] if joint_names is not None and i < len(joint_names) else f"{sym}{i}"
            ax.plot(t, x[:, i], lw=1.2, label=name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if 0 < n <= 14:
            ax.legend(loc="upper right", fontsize=7, ncol=min(n, 7))
    ax = axes[3]
    ax.plot(t, traj.kinetic_energy, label="kinetic", lw=1.2)
    ax.plot(t, traj.potential_energy, label="potential", lw=1.2)
    e = traj.kinetic_energy + traj.potential_energy
    ax.plot(t, e, label="total", lw=1.6, color="black")
    ax.set_ylabel("energy (J)")
    if contact:
        _contact_panel(axes[4], traj)
    axes[-1].set_xlabel("time (s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    if len(e) and (contact or traj.info.get("joint_limits")):
        # impacts at the ground and the limits dissipate energy: a change, not an integration drift
        ax.set_title(f"energy {e[0]:.4g} J -> {e[-1]:.4g} J (not conserved: impacts at the ground and the joint limits, and any controller)", fontsize=9)
    elif len(e):
        drift = np.max(np.abs(e - e[0])) / max(abs(e[0]), float(np.max(traj.kinetic_energy)), 1e-300)
        ax.set_title(f"relative energy drift {drift:.2e}", fontsize=9)
    if title:
        fig.suptitle(title)
    if contact:
        axes[3].set_xlabel("")
    fig.tight_layout()
    if path is None:
        return fig
    fig.savefig(os.fspath(path), dpi=110)
    plt.close(fig)
    return None


def _contact_panel(ax, traj):
    """The summed normal contact force (N) and, on a second axis, the deepest penetration (mm)."""
    t = traj.t
    ax.plot(t, traj.contact_normal_force_total, lw=1.2, color="tab:blue", label="Σ normal force")
    ax.set_ylabel("contact force (N)")
    ax.grid(alpha=0.3)
    pen = ax.twinx()
    pen.plot(t, 1e3 * traj.max_penetration, lw=1.0, color="tab:red", label="max penetration")
    pen.set_ylabel("penetration (mm)", color="tab:red")
    g = traj.ground
    ax.set_title(f"ground: height {g.height:g} m, friction {g.friction:g}, restitution {g.restitution:g}", fontsize=9)
    lines = ax.get_lines() + pen.get_lines()
    ax.legend(lines, [line.get_label() for line in lines], loc="upper right", fontsize=8)
