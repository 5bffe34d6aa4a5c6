"""LQR on treedyn's linearised step: the bundled 7-DoF arm holds a pose and rejects a push.

    python examples/lqr_push.py [--out lqr_push.png]

1. Linearise one RK4 step (1 ms) at the pose q*, at rest, under the gravity-compensating torque
   τ* = g(q*): (A, B) = td.linearize_step(...), exact derivatives of the step (analytical ABA
   derivatives through the RK4 stages), with δq in the tangent space.
2. Design the discrete LQR gain K for δτ = −K (δq; δv) with td.dlqr.
3. Run the closed loop on the nonlinear step (model.step, the step simulate takes): a 20 N push on
   the last link for 50 ms, then 3 s to settle. Print the figures and plot them.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import treedyn as td


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="lqr_push.png", help="plot file (PNG)")
    ap.add_argument("--force", type=float, default=20.0, help="push, N (default 20)")
    args = ap.parse_args()

    model = td.load("arm7").with_armature(0.1)  # rotor inertia of typical actuators
    nv, dt = model.nv, 1e-3
    q_star = np.array([0.0, 0.6, 0.0, -1.0, 0.0, 0.8, 0.0])
    tau_star = model.gravity_forces(q_star)

    t0 = time.perf_counter()
    A, B = td.linearize_step(model, q_star, np.zeros(nv), tau_star, dt, "rk4")
    t_lin = time.perf_counter() - t0
    K, _ = td.dlqr(A, B, np.diag([100.0] * nv + [1.0] * nv), 0.01 * np.eye(nv))
    rho = np.max(np.abs(np.linalg.eigvals(A - B @ K)))
    print(f"linearised one RK4 step in {t_lin * 1e6:.0f} us; closed-loop spectral radius {rho:.6f}")

    steps, push_steps = 3000, 50
    push = {"link7": np.array([0.0, 0.0, 0.0, 0.8, 0.6, 0.0]) * args.force}  # [n; f] in link7's frame
    q, v = q_star.copy(), np.zeros(nv)
    t = np.arange(steps + 1) * dt
    dev = np.zeros((steps + 1, nv))
    taus = np.zeros((steps, nv))
    for k in range(steps):
        x = np.concatenate([model.difference(q_star, q), v])
        tau = tau_star - K @ x
        taus[k] = tau
        q, v = model.step(q, v, tau, dt, "rk4", f_ext=push if k < push_steps else None)
        dev[k + 1] = model.difference(q_star, q)
    err = np.max(np.abs(dev), axis=1)
    settled = np.nonzero(err > 1e-3)[0]
    t_settle = t[settled[-1] + 1] - push_steps * dt if len(settled) else 0.0
    print(f"push {args.force:g} N for {push_steps * dt * 1e3:.0f} ms: peak joint deviation {err.max():.4f} rad, "
          f"back within 1e-3 rad {t_settle:.3f} s after the push, final deviation {err[-1]:.1e} rad")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for j in range(nv):
        ax1.plot(t, dev[:, j], label=model.joint_names[j])
        ax2.plot(t[:-1], taus[:, j] - tau_star[j])
    for ax in (ax1, ax2):
        ax.axvspan(0, push_steps * dt, color="0.85", label="push" if ax is ax1 else None)
        ax.grid(alpha=0.3)
    ax1.set_ylabel("q - q* (rad)")
    ax2.set_ylabel("tau - g(q*) (N m)")
    ax2.set_xlabel("t (s)")
    ax1.legend(ncol=4, fontsize=8)
    ax1.set_title(f"arm7: LQR on the linearised RK4 step rejects a {args.force:g} N push")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
