"""Identify the inertial parameters of the bundled 7-DoF arm from a noisy excitation trajectory.

    python examples/identify_arm.py [--samples 2000] [--noise 0.05] [--seed 0]

1. Find the arm's base parameters (the combinations of its 70 inertial parameters that joint
   torques can see) by QR with column pivoting on regressors of random states.
2. Simulate an excitation run: a finite Fourier series in every joint (20 s, inside the joint
   limits), the torques that drive the arm along it (inverse dynamics of the true arm), measured
   with Gaussian noise of --noise N·m on every joint.
3. Fit the base parameters by least squares from a wrong starting model (every parameter off by up
   to 30 %), print them beside the true ones with their 3σ intervals, and check the completed
   parameters for physical consistency.
4. Fit again with every body kept physically consistent (identification.fit_consistent), print
   its base parameters beside the least-squares ones, and compare the two fits' torque residuals.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import treedyn as td
from treedyn import identification as ident



def print_table(base, truth, second, estimate, sigma3, inside) -> None:
    """One line per base parameter, largest first: the truth, a second column, the estimate ±
    its 3σ, marked when outside, and the parameter's name."""
    for k in np.argsort(-np.abs(truth)):
        name = base.names[k]
        name = name if len(name) <= 60 else name[:57] + "..."
        print(f"  {truth[k]:+11.5f}  {second[k]:+11.5f}  {estimate[k]:+11.5f} ± {sigma3[k]:.5f}"
              f"{'' if inside[k] else '  (outside)'}  {name}")

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=2000, help="samples of the 20 s run (default 2000)")
    ap.add_argument("--noise", type=float, default=0.05, help="torque noise, N·m standard deviation (default 0.05)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    truth = td.load("arm7")
    rng = np.random.default_rng(args.seed)
    pi_true = truth.inertial_parameters()

    t0 = time.perf_counter()
    base = ident.base_parameters(truth, seed=args.seed)
    print(f"{truth.name}: {pi_true.size} inertial parameters, {base.rank} base parameters "
          f"({time.perf_counter() - t0:.2f} s)")

    # the excitation run and its measured torques
    t = np.linspace(0.0, 20.0, args.samples)
    q, v, a = ident.fourier_excitation(truth, t, harmonics=5, base_frequency=0.1, amplitude=1.0, seed=args.seed)
    tau = truth.rnea(q, v, a) + rng.normal(scale=args.noise, size=(t.size, truth.nv))

    # a wrong starting model: the fit sees only its geometry (and uses its parameters as the prior)
    start = truth.with_inertial_parameters(pi_true * (1.0 + 0.3 * rng.uniform(-1.0, 1.0, pi_true.size)))
    t0 = time.perf_counter()
    fit = ident.fit(start, q, v, a, tau, base=base)
    print(f"fitted from {t.size} samples in {time.perf_counter() - t0:.2f} s; torque residual RMS "
          f"{fit.residual_rms:.4f} N·m (noise {args.noise} N·m)")

    beta_true = base.of(pi_true)
    beta_start = base.of(start.inertial_parameters())
    inside = np.abs(fit.beta - beta_true) <= fit.confidence(3.0)
    print(f"\nbase parameters (true, starting model, recovered ± 3σ):")
    print_table(base, beta_true, beta_start, fit.beta, fit.confidence(3.0), inside)
    err = np.max(np.abs(fit.beta - beta_true))
    print(f"\nrecovered {int(inside.sum())} of {base.rank} base parameters within 3σ; largest error {err:.2e} "
          f"(starting model's {np.max(np.abs(beta_start - beta_true)):.2e})")
    ok = fit.consistency
    print("completed parameters physically consistent" if ok.ok else
          "completed parameters not physically consistent (torques fix only the base parameters, and the noise on the "
          "small ones is larger than what the light links' inertias allow):\n  " + "\n  ".join(ok.problems))

    # the consistent fit: every body a possible mass distribution, the starting model as the prior
    t0 = time.perf_counter()
    cfit = ident.fit_consistent(start, q, v, a, tau, base=base)
    print(f"\nconsistent fit in {time.perf_counter() - t0:.2f} s ({cfit.evaluations} evaluations): torque residual RMS "
          f"{cfit.residual_rms:.4f} N·m, {100 * (cfit.residual_rms / fit.residual_rms - 1):+.3f} % of the least squares'")
    c_inside = np.abs(cfit.beta - beta_true) <= cfit.confidence(3.0)
    print(f"base parameters (true, least squares, consistent ± the consistent fit's own 3σ):")
    print_table(base, beta_true, fit.beta, cfit.beta, cfit.confidence(3.0), c_inside)
    print(f"consistent: {int(c_inside.sum())} of {base.rank} within its own 3σ (at most "
          f"{np.max(cfit.std / fit.std):.2f}, median {np.median(cfit.std / fit.std):.2f} of the least squares' std), largest error "
          f"{np.max(np.abs(cfit.beta - beta_true)):.2e}; moved from the least squares by chi2 {cfit.moved_chi2:.3g}")
    print("consistent parameters physically consistent" if cfit.consistency.ok else
          "consistent parameters not consistent:\n  " + "\n  ".join(cfit.consistency.problems))

if __name__ == "__main__":
    main()
