"""Plots of trajectories (matplotlib, headless)."""

from __future__ import annotations

import os

import numpy as np

from ._optional import require


def plot_trajectory(traj, path=None, joint_names=None, title=None):
    """Four panels over time: joint positions, velocities, torques and energy. Writes a PNG when
    ``path`` is given (and returns None), else returns the figure. traj.q (n, nq), traj.v and
    traj.tau (n, nv). Needs matplotlib (``pip install 'treedyn[plot]'``)."""
    matplotlib = require("matplotlib", extra="plot", purpose="Trajectory.plot")
    if path is not None:
        matplotlib.use("Agg", force=True)
    plt = require("matplotlib.pyplot", extra="plot", purpose="Trajectory.plot")

    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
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
    ax.set_xlabel("time (s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    if len(e):
        drift = np.max(np.abs(e - e[0])) / max(abs(e[0]), float(np.max(traj.kinetic_energy)), 1e-300)
        ax.set_title(f"relative energy drift {drift:.2e}", fontsize=9)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is None:
        return fig
    fig.savefig(os.fspath(path), dpi=110)
    plt.close(fig)
    return None
