"""The ``treedyn`` command line: ``info``, ``check``, ``simulate``, ``rollout``, ``inverse-dynamics`` and
``identify``, on a URDF or MJCF file or a bundled model."""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

from . import __version__
from ._core import Model, ModelError, SimulationError
from ._optional import MissingExtraError, require
from .models import bundled_model_names, load


def _load(args) -> Model:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = load(args.model, floating_base=args.floating_base, strict=args.strict, mimic=args.mimic)
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    armature = getattr(args, "armature", None)
    if armature is not None:
        model = model.with_armature(armature[0] if len(armature) == 1 else armature)
    return model


def _controller(args, default_target):
    """The controller of --controller, --kp, --kd, --target (PD's target: --target, else
    `default_target`)."""
    from . import controllers

    if args.controller in controllers.BY_NAME:
        return controllers.BY_NAME[args.controller]()
    kp = args.kp[0] if len(args.kp) == 1 else np.array(args.kp)
    kd = args.kd[0] if len(args.kd) == 1 else np.array(args.kd)
    target = np.array(args.target) if args.target is not None else default_target
    return controllers.PD(kp, kd, q_target=target)


def _progress(args, desc: str, unit: str):
    """``(progress, done)``: the ``progress=`` argument of --progress (a tqdm bar in any case),
    --no-progress (none) or neither (a bar when stderr is a terminal), and what ends it."""
    if args.no_progress:
        return False, lambda: None
    if args.progress:
        from tqdm import tqdm

        bar = tqdm(desc=desc, unit=unit, file=sys.stderr, leave=False, disable=False)
        return bar, bar.close
    return True, lambda: None


def _numbers(text: str) -> list[float]:
    """Comma-separated numbers, for --q0, --v0, --kp, ..."""
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a comma-separated list of numbers") from None


def _positive(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not a number") from None
    if not (x > 0 and np.isfinite(x)):
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return x


def cmd_simulate(args) -> int:
    from .simulation import simulate

    if args.plot:  # before the run, not after it
        require("matplotlib.pyplot", extra="plot", purpose="--plot")
    model = _load(args)
    q0 = np.array(args.q0) if args.q0 is not None else model.initial_configuration
    v0 = np.array(args.v0) if args.v0 is not None else np.zeros(model.nv)
    ctrl = _controller(args, q0)
    ground = _ground(args)
    progress, done = _progress(args, "simulating", "step" if args.integrator != "dopri5" else "sample")
    try:
        traj = simulate(model, q0, v0, t_span=(0.0, args.duration), dt=args.dt, integrator=args.integrator,
                        controller=ctrl, joint_dynamics=args.joint_dynamics, rtol=args.rtol, atol=args.atol,
                        progress=progress, ground=ground, joint_limits=args.joint_limits)
    finally:
        done()
    wall = traj.info["wall_time"]
    print(f"{model.name}: {args.duration:g} s simulated with {args.integrator} (dt {args.dt:g} s), controller {args.controller}")
    print(f"  samples {len(traj)}, integrator steps {traj.steps}" + (f" ({traj.rejected_steps} rejected)" if traj.rejected_steps else ""))
    print(f"  wall time {wall:.3f} s, real-time factor {args.duration / max(wall, 1e-12):.1f}x, "
          f"{traj.steps / max(wall, 1e-12):.0f} steps/s")
    conservative = args.controller == "zero" and not args.joint_dynamics and ground is None and not args.joint_limits
    if conservative:
        print(f"  relative energy drift {traj.energy_drift():.3e} (max |E - E0| / max(|E0|, max T))")
    else:
        e = traj.energy
        print(f"  energy {e[0]:.6g} J -> {e[-1]:.6g} J (not conservative: controller, joint friction, contact or limits)")
    if ground is not None:
        print(f"  ground: {traj.contact_forces.shape[1]} contact candidates, final normal force "
              f"{traj.contact_normal_force_total[-1]:.6g} N (m g = {model.total_mass * 9.81:.6g} N), "
              f"max penetration {traj.max_penetration.max() * 1e3:.3f} mm (final {traj.max_penetration[-1] * 1e3:.3f} mm)")
    for out in args.out or []:
        traj.save(out)
        print(f"  wrote {out}")
    if args.plot:
        traj.plot(args.plot, joint_names=model.joint_names, title=f"{model.name}: {args.integrator}, dt {args.dt:g} s")
        print(f"  wrote {args.plot}")
    if args.html:
        for w in traj.to_html(model, args.html, title=f"{model.name} ({args.duration:g} s)"):
            print(f"warning: {w}", file=sys.stderr)
        print(f"  wrote {args.html}")
    return 0


def cmd_rollout(args) -> int:
    import json
    import os

    from ._core import get_num_threads, set_num_threads
    from .rollouts import STATUS, check_record, random_states, rollout

    model = _load(args)
    if args.threads is not None:
        set_num_threads(args.threads)
    q0, v0 = random_states(model, args.n, seed=args.seed, q_spread=args.q0_spread, v_spread=args.v0_spread)
    ctrl = _controller(args, None)
    to_dir = args.out is not None and not args.out.endswith(".npz")
    # without --out nothing is kept but the status of each run
    record = check_record(tuple(r for r in args.record.split(",") if r))
    record = record if args.out is not None else ()
    ground = _ground(args)
    common = dict(steps=args.steps, dt=args.dt, integrator=args.integrator, controller=ctrl,
                  joint_dynamics=args.joint_dynamics, max_speed=args.max_speed, record=record, ground=ground,
                  joint_limits=args.joint_limits)
    if args.ray is None and args.shards is not None:
        raise ValueError("--shards applies to --ray runs only")
    progress, done = _progress(args, "rolling out", "run")
    try:
        if args.ray is None:
            r = rollout(model, q0, v0, out=args.out if to_dir else None, progress=progress, **common)
        else:
            # on Ray: a directory --out holds the shards and their manifest (a rerun resumes), an .npz
            # the gathered records
            from .distributed import rollout as ray_rollout

            r = ray_rollout(model, q0, v0, address=None if args.ray == "local" else args.ray, shards=args.shards,
                            out_dir=args.out if to_dir else None, gather=not to_dir, threads=args.threads or 1,
                            progress=progress, **common)
    finally:
        done()
    wall = r.info["wall_time"]
    counts = {name: int((r.status == code).sum()) for code, name in enumerate(STATUS)}
    state_steps = int(np.sum(r.samples - 1))
    summary = {"model": model.name, "source": args.model, "n": args.n, "steps": args.steps, "dt": args.dt,
               "integrator": args.integrator, "controller": args.controller, "seed": args.seed,
               "q0_spread": args.q0_spread, "v0_spread": args.v0_spread, "threads": get_num_threads(),
               "wall_time": wall, "state_steps": state_steps, **counts}
    print(f"{model.name}: {args.n} runs x {args.steps} steps of {args.dt:g} s with {args.integrator}, "
          f"controller {args.controller}, {get_num_threads()} threads")
    print(f"  wall time {wall:.3f} s, {state_steps / max(wall, 1e-12):.0f} state-steps/s "
          f"({1e6 * wall / max(state_steps, 1):.3f} us per state-step)")
    print(f"  finished {counts['ok']}, diverged {counts['diverged']}, failed {counts['failed']}")
    if args.ray is not None:
        nodes = {x for x in r.info["nodes"] if x is not None}
        print(f"  Ray: {len(r.info['shards'])} shards, {len(r.info['ran'])} run on {len(nodes)} nodes, "
              f"{len(r.info['skipped'])} read back (done before)")
        summary.update(shards=len(r.info["shards"]), shards_run=len(r.info["ran"]), ray=args.ray)
    for i in np.flatnonzero(r.status)[:5]:
        print(f"  run {i}: {STATUS[r.status[i]]} at t = {r.failed_at[i]:g} s: {r.message[i]}")
    if args.out is not None:
        extra = {"q0": q0, "v0": v0, "summary": np.asarray(json.dumps(summary))}
        if to_dir:
            path = os.path.join(args.out, "rollout.npz")
            r.save(path, records=False, **extra)
            wrote = (f"{len(r.info['shards'])} shards (shard-*.npz: {', '.join(record)}) with manifest.json"
                     if args.ray is not None else ", ".join(os.path.join(args.out, k + ".npy") for k in record))
            print(f"  wrote {wrote} and {path}")
        else:
            r.save(args.out, **extra)
            print(f"  wrote {args.out}")
    return 0


def cmd_inverse_dynamics(args) -> int:
    from .simulation import read_arrays

    model = _load(args)
    arr = read_arrays(args.trajectory)
    # the file's v and a when asked (a wrong shape is reported by inverse_dynamics_trajectory)
    v, a = (arr.get("v"), arr.get("a")) if args.use_velocities else (None, None)
    tau = model.inverse_dynamics_trajectory(arr["t"], arr["q"], v, a)
    out = args.out
    if out.endswith(".npz"):
        np.savez(out, t=arr["t"], tau=tau)
    elif out.endswith(".csv"):
        header = ",".join(["t"] + [f"tau{i}" for i in range(model.nv)])
        np.savetxt(out, np.column_stack([arr["t"], tau]), delimiter=",", header=header, comments="", fmt="%.17g")
    else:
        raise ValueError(f"cannot write '{out}': the extension must be .csv or .npz")
    how = "given v and a" if v is not None and a is not None else "finite differences of q on the manifold"
    print(f"{model.name}: tau for {len(arr['t'])} samples ({how}); max |tau| {np.abs(tau).max():.6g}; wrote {out}")
    return 0


def cmd_info(args) -> int:
    model = _load(args)
    print(f"model      {model.name}  ({args.model})")
    mimics = {j: (p, m, o) for j, p, m, o in model.mimic_joints}
    if mimics:
        print(f"nq, nv     {model.nq}, {model.nv} independent ({len(mimics)} mimic joint{'s' if len(mimics) > 1 else ''}; "
              f"the tree's {model.nq_tree}, {model.nv_tree})")
    else:
        print(f"nq, nv     {model.nq}, {model.nv}")
    print(f"bodies     {model.n_bodies} (body 0 '{model.body_names[0]}' fixed)")
    per = "MJCF body and site" if model.source_format == "mjcf" else "URDF link"
    print(f"frames     {len(model.frame_names)} (one per {per})")
    print(f"total mass {model.total_mass:.6g} kg")
    g = model.gravity
    print(f"gravity    ({g[0]:g}, {g[1]:g}, {g[2]:g}) m/s^2")
    print()
    lo, hi = model.lower_position_limit, model.upper_position_limit
    eff, vel = model.effort_limit, model.velocity_limit
    masses = model.body_masses
    header = f"{'#':>3}  {'joint':<24} {'type':<10} {'parent -> body':<36} {'q':>5} {'v':>5} {'mass kg':>9}  limits"
    print(header)
    print("-" * len(header))
    for i, name in enumerate(model.joint_names, start=1):
        parent = model.body_names[model.parents[i]]
        link = f"{parent} -> {model.body_names[i]}"
        if name in mimics:
            # no coordinate of its own: it follows its primary's
            p, m, o = mimics[name]
            rule = f"= {m:g} * {p}" + (f" {'+' if o >= 0 else '-'} {abs(o):g}" if o != 0 else "")
            print(f"{i:>3}  {name:<24} {model.joint_types[i - 1]:<10} {link:<36} {'-':>5} {'-':>5} {masses[i]:>9.4g}  mimic: q {rule}")
            continue
        iq, iv = model.q_index(name), model.v_index(name)
        nq, nv = model.joint_dims(name)
        if nq == 1 and np.isfinite(lo[iq]):
            lim = f"[{lo[iq]:.4g}, {hi[iq]:.4g}]"
        elif nq == 1:
            lim = "unbounded"
        else:
            lim = ""
        # effort and velocity limits, when every coordinate of the joint has the same (a ball joint's)
        if np.isfinite(eff[iv]) and len({(eff[k], vel[k]) for k in range(iv, iv + nv)}) == 1:
            lim += f" effort {eff[iv]:g} vel {vel[iv]:g}" + (" (each)" if nv > 1 else "")
        lim = lim.strip() or "-"
        qs = f"{iq}" if nq == 1 else f"{iq}:{iq + nq}"
        vs = f"{iv}" if nv == 1 else f"{iv}:{iv + nv}"
        print(f"{i:>3}  {name:<24} {model.joint_types[i - 1]:<10} {link:<36} {qs:>5} {vs:>5} {masses[i]:>9.4g}  {lim}")
    return 0


def cmd_check(args) -> int:
    from . import SingularInertiaError
    from .selfcheck import kinematic_tree, model_warnings, run_checks

    model = _load(args)
    print(f"{model.name}: nq={model.nq} nv={model.nv} bodies={model.n_bodies} mass={model.total_mass:.6g} kg")
    print("tree:")
    for line in kinematic_tree(model):
        print(f"  {line}")
    notes = model_warnings(model, states=args.states, seed=args.seed)
    if notes:
        print("model notes:")
        for n in notes:
            print(f"  - {n}")
    print(f"self-checks on {args.states} random states (seed {args.seed}):")
    t0 = time.perf_counter()
    progress, done = _progress(args, "checking", "state")
    try:
        checks = run_checks(model, states=args.states, seed=args.seed, progress=progress)
    except SingularInertiaError as e:
        print(f"  FAIL the forward dynamics are undefined: {e}")
        return 1
    finally:
        done()
    width = max(len(c.name) for c in checks)
    for c in checks:
        status = "ok  " if c.passed else "FAIL"
        print(f"  {status} {c.name:<{width}}  residual {c.residual:.2e}  (tolerance {c.tolerance:.0e})")
    failed = [c for c in checks if not c.passed]
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed ({time.perf_counter() - t0:.2f} s)")
    return 1 if failed else 0


# --- identify (treedyn.identification) ---------------------------------------------------------


def cmd_identify(args) -> int:
    import os

    from . import identification as ident
    from .simulation import read_arrays

    model = _load(args)
    if not args.no_urdf and model.urdf_xml is None:
        raise ValueError(f"'{args.model}' was not read from URDF: a URDF with the fitted parameters can only be "
                         "written for a URDF model (pass --no-urdf for the parameters alone)")
    arr = read_arrays(args.data)
    for key in ("t", "q", "tau"):
        if key not in arr:
            raise ValueError(f"'{args.data}' has no array '{key}' (needed: t (N,), q (N, nq), tau (N, nv); v and a optional)")
    t, q, tau = (np.asarray(arr[k], dtype=float) for k in ("t", "q", "tau"))
    if "v" in arr and "a" in arr:
        v, a, how = np.asarray(arr["v"], dtype=float), np.asarray(arr["a"], dtype=float), "the file's v and a"
        keep = slice(None)
    else:
        v, a = model.differentiate_trajectory(t, q)
        how = "v and a differentiated from q (first and last two samples left out)"
        keep = slice(2, -2) if len(t) > 8 else slice(None)
    base = ident.base_parameters(model, seed=args.seed)
    if args.fit == "consistent":
        progress, done = _progress(args, "fitting", "evaluation")
        try:
            fit = ident.fit_consistent(model, q[keep], v[keep], a[keep], tau[keep], base=base,
                                       prior_weight=args.prior_weight, progress=progress)
        finally:
            done()
        ls = fit.unconstrained
    else:
        fit = ls = ident.fit(model, q[keep], v[keep], a[keep], tau[keep], base=base)
    stem = os.path.splitext(args.data)[0]
    out = args.out or stem + "_identified.npz"
    extra = {}
    if fit is not ls:
        extra = dict(pi_least_squares=ls.pi, beta_least_squares=ls.beta, residual_rms_least_squares=ls.residual_rms,
                     moved_chi2=fit.moved_chi2, moved_std=fit.moved_std, prior_distance=fit.prior_distance,
                     prior_weight=fit.prior_weight, theta=fit.theta, pi_covariance=fit.pi_covariance,
                     beta_std_least_squares=ls.std)
    np.savez(out, pi=fit.pi, beta=fit.beta, beta_std=fit.std, base_names=np.array(base.names),
             base_matrix=base.matrix, independent=base.independent, parameter_names=np.array(ident.parameter_names(model)),
             prior=model.inertial_parameters(), residual_rms=fit.residual_rms, fit=fit.method,
             consistent=fit.consistency.ok, **extra)
    print(f"{model.name}: {fit.n_samples} samples ({how}), {base.rank} base parameters of {fit.pi.size}")
    if fit is ls:
        print(f"  fit: least squares of the base parameters; torque residual RMS {fit.residual_rms:.6g}; wrote {out}")
    else:
        grow = 100.0 * (fit.residual_rms / ls.residual_rms - 1.0) if ls.residual_rms > 0 else 0.0
        print(f"  fit: consistent (log-Cholesky, prior weight {fit.prior_weight:g}); torque residual RMS "
              f"{fit.residual_rms:.6g}, {grow:+.3g} % of the least squares' {ls.residual_rms:.6g} (whose parameters are "
              f"{'' if ls.consistency.ok else 'not '}physically consistent)")
        print(f"  moved from the least-squares fit by chi2 {fit.moved_chi2:.3g} (the growth of the squared torque "
              f"residual in noise variances), at most {fit.moved_std:.3g} sigma on one base parameter; wrote {out}")
    order = np.argsort(-np.abs(fit.beta))
    print(f"  base parameters ± 3 std ({'the consistent' if fit is not ls else 'the least-squares'} fit's own covariance):")
    for k in order[: args.show]:
        print(f"  {fit.beta[k]:+.6g} ± {fit.confidence(3.0)[k]:.2g}  {base.names[k][:90]}")
    if len(order) > args.show:
        print(f"  ... ({len(order) - args.show} more in {out})")
    if not fit.consistency.ok:
        print("  not physically consistent:\n    " + "\n    ".join(fit.consistency.problems), file=sys.stderr)
    if args.no_urdf:
        return 0
    urdf = args.urdf or stem + "_identified.urdf"
    if not fit.consistency.ok:
        print(f"treedyn identify: no URDF written: the least-squares parameters are not physically consistent "
              f"(--fit consistent fits only consistent ones); the parameters are in {out}", file=sys.stderr)
        return 1
    text = ident.urdf_with_parameters(model, fit.pi)
    with open(urdf, "w") as f:
        f.write(text)
    print(f"  wrote {urdf}")
    return 0


def add_contact_args(p) -> None:
    """--ground, --friction, --restitution, --ground-height, --joint-limits (simulate, rollout)."""
    p.add_argument("--ground", action="store_true",
                   help="a ground plane the collision geometry stands on (contact with Coulomb friction)")
    p.add_argument("--friction", type=float, default=0.8, help="ground friction coefficient (default 0.8)")
    p.add_argument("--restitution", type=float, default=0.0, help="ground restitution in [0, 1] (default 0)")
    p.add_argument("--ground-height", type=float, default=0.0, help="height of the ground plane, m (default 0)")
    p.add_argument("--joint-limits", action="store_true", help="hold the joints' position limits")


def _ground(args):
    """The Ground of --ground (None without it); also sets ``args.integrator`` to
    :func:`treedyn.simulation.default_integrator`'s choice when --integrator is not given (the
    progress bar and the run read it)."""
    from .simulation import Ground, default_integrator

    ground = Ground(args.ground_height, args.friction, args.restitution) if args.ground else None
    args.integrator = args.integrator or default_integrator(ground, args.joint_limits)
    return ground


def build_parser() -> argparse.ArgumentParser:
    """The command line's parser (also read by the documentation's CLI page)."""
    parser = argparse.ArgumentParser(
        prog="treedyn",
        description="Rigid-body dynamics of kinematic trees from URDF or MJCF (MuJoCo XML).",
        epilog=f"bundled models: {', '.join(bundled_model_names())}",
    )
    parser.add_argument("--version", action="version", version=f"treedyn {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    def add_model_args(p):
        p.add_argument("model", help="a URDF or MJCF (.xml) file, or the name of a bundled model")
        p.add_argument("--floating-base", action="store_true",
                       help="attach the root link by a free-flyer joint (URDF only: MJCF declares its free joints)")
        p.add_argument("--strict", action="store_true",
                       help="refuse what is otherwise loaded with a warning (URDF: link inertias breaking the triangle "
                            "inequality, reversed limits, stray dots in numbers; MJCF: what treedyn does not read)")
        p.add_argument("--mimic", action="store_true",
                       help="couple mimic joints to their primaries (URDF <mimic>; MJCF equality joint constraints "
                            "with a linear polycoef): q and v hold the independent coordinates only")

    def add_progress_args(p):
        g = p.add_mutually_exclusive_group()
        g.add_argument("--progress", action="store_true",
                       help="show the progress bar (tqdm, on stderr) even when stderr is not a terminal")
        g.add_argument("--no-progress", action="store_true",
                       help="no progress bar (by default one is shown on a terminal for runs over a second)")

    def add_controller_args(p, default_target):
        p.add_argument("--controller", default="zero", choices=["zero", "gravity", "pd"],
                       help=f"zero torque, gravity compensation, or PD to --target (default {default_target}) "
                            "with gravity feed-forward")
        p.add_argument("--kp", type=_numbers, default=[100.0], help="PD stiffness, one value or nv comma-separated")
        p.add_argument("--kd", type=_numbers, default=[20.0], help="PD damping, one value or nv comma-separated")
        p.add_argument("--target", type=_numbers, help=f"PD target configuration (nq comma-separated; default {default_target})")

    p = sub.add_parser("info", help="print the model's joints, bodies and mass", description="Print a model summary.")
    add_model_args(p)
    p.set_defaults(func=cmd_info)
    p = sub.add_parser(
        "check",
        help="validate a model and run the algorithm cross-checks on random states",
        description="Run the self-checks (CRBA vs RNEA columns, ABA vs the LTDL solve of M, RNEA(ABA) = tau, "
        "Coriolis identities, energy rate, Jacobians vs finite differences) on random states.",
    )
    add_model_args(p)
    p.add_argument("--states", type=int, default=5, help="number of random states (default 5)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    add_progress_args(p)
    p.set_defaults(func=cmd_check)

    p = sub.add_parser(
        "simulate",
        help="simulate the model from initial conditions and write the trajectory, plot and 3D replay",
        description="Integrate the equations of motion from (q0, v0); print steps, wall time, real-time "
        "factor and energy drift; write npz/csv, a PNG plot and a self-contained HTML replay.",
    )
    add_model_args(p)
    p.add_argument("--duration", type=_positive, default=5.0, help="simulated time in s (default 5)")
    p.add_argument("--dt", type=_positive, default=1e-3, help="step (or output interval for dopri5), s (default 1e-3)")
    p.add_argument("--integrator", default=None, choices=["euler", "semi_implicit_euler", "rk4", "dopri5"],
                   help="default rk4, or semi_implicit_euler with --ground or --joint-limits (which need it)")
    p.add_argument("--rtol", type=_positive, default=1e-8, help="dopri5 relative tolerance (default 1e-8)")
    p.add_argument("--atol", type=_positive, default=1e-10, help="dopri5 absolute tolerance (default 1e-10)")
    add_controller_args(p, "q0")
    p.add_argument("--q0", type=_numbers, help="initial configuration, nq comma-separated numbers (default: the model's as written: MJCF qpos0, URDF neutral)")
    p.add_argument("--v0", type=_numbers, help="initial velocity, nv comma-separated numbers (default zero)")
    p.add_argument("--armature", type=_numbers, help="rotor inertia per joint: one value or nv comma-separated")
    p.add_argument("--joint-dynamics", action="store_true",
                   help="apply the joints' damping, Coulomb friction and springs (URDF <dynamics>; MJCF damping, "
                        "frictionloss, stiffness and springref)")
    add_contact_args(p)
    p.add_argument("--out", action="append", help="write the trajectory (.npz or .csv); repeatable")
    p.add_argument("--plot", help="write a PNG of positions, velocities, torques and energy")
    p.add_argument("--html", help="write a self-contained HTML 3D replay")
    add_progress_args(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser(
        "rollout",
        help="simulate many runs from random initial states in one call and write them",
        description="N runs of --steps fixed steps from random configurations (random_configuration, moved "
        "towards the model's initial one (MJCF qpos0, URDF neutral) by --q0-spread) and random velocities (--v0-spread), in parallel; print the "
        "wall time, state-steps per second and how many runs finished or diverged; write an npz, or a "
        "directory of .npy memory maps (q, v, tau) with rollout.npz (t, status, samples, failed_at, message, "
        "q0, v0, summary).",
    )
    add_model_args(p)
    p.add_argument("--n", type=int, default=1000, help="number of runs (default 1000)")
    p.add_argument("--steps", type=int, default=1000, help="steps per run (default 1000)")
    p.add_argument("--dt", type=_positive, default=1e-3, help="step, s (default 1e-3)")
    p.add_argument("--integrator", default=None, choices=["euler", "semi_implicit_euler", "rk4"],
                   help="default rk4, or semi_implicit_euler with --ground or --joint-limits (which need it)")
    p.add_argument("--seed", type=int, default=0, help="random seed of the initial states (default 0)")
    p.add_argument("--q0-spread", type=float, default=1.0,
                   help="initial configurations q_i + s (random - q_i) on the manifold, q_i the model's initial "
                        "configuration (default 1: random)")
    p.add_argument("--v0-spread", type=float, default=0.0, help="initial velocities uniform in [-s, s] (default 0)")
    add_controller_args(p, "neutral")
    p.add_argument("--armature", type=_numbers, help="rotor inertia per joint: one value or nv comma-separated")
    p.add_argument("--joint-dynamics", action="store_true", help="apply the joints' damping, friction and springs")
    p.add_argument("--max-speed", type=_positive, default=1e6, help="speed above which a run diverges (default 1e6)")
    add_contact_args(p)
    p.add_argument("--record", default="q,v,tau", help="what --out keeps, comma-separated among q, v, tau (default: these "
                   "three) and, with --ground, contact_forces, contact_normal_force_total, max_penetration")
    p.add_argument("--threads", type=int, help="worker threads (default: all cores)")
    p.add_argument("--out", help="an .npz file, or a directory for .npy memory maps and rollout.npz (with --ray: "
                   "for the shards, shard-*.npz, their manifest.json, and rollout.npz; a rerun resumes)")
    p.add_argument("--ray", metavar="auto|ADDRESS|local",
                   help="run on Ray (pip install 'treedyn[ray]'): 'auto' joins this machine's cluster, ADDRESS "
                   "(ray://host:10001, host:6379) another, 'local' starts one here; --threads is then per shard")
    p.add_argument("--shards", type=int, help="with --ray: number of shards (default: 4 per CPU of the cluster)")
    add_progress_args(p)
    p.set_defaults(func=cmd_rollout)

    p = sub.add_parser(
        "inverse-dynamics",
        help="joint torques along a trajectory file (csv or npz with t and q)",
        description="tau(t) = RNEA(q, v, a) along a sampled trajectory; v and a are taken from the file "
        "with --use-velocities, else differentiated from q on the configuration manifold.",
    )
    add_model_args(p)
    p.add_argument("trajectory", help="a .csv (columns t, q0, q1, ...) or .npz (arrays t, q)")
    p.add_argument("--out", required=True, help="output .csv or .npz")
    p.add_argument("--use-velocities", action="store_true", help="use the file's v and a instead of differentiating q")
    p.add_argument("--armature", type=_numbers, help="rotor inertia per joint: one value or nv comma-separated")
    p.set_defaults(func=cmd_inverse_dynamics)

    # --- identify (treedyn.identification)
    p = sub.add_parser(
        "identify",
        help="fit inertial parameters to measured torques (npz with t, q, tau)",
        description="Fit the inertial parameters to the torques of a run (npz with t (N,), q (N, nq), tau (N, nv); "
        "v and a (N, nv) are differentiated from q when absent): by default a physically consistent fit of the "
        "full parameters (treedyn.identification.fit_consistent), or the least-squares fit of the base parameters "
        "completed from the model's own; prints the largest base parameters ± 3 standard deviations of the fit "
        "made (the consistent fit's own covariance, the posterior of its regularised problem; beta_std in the npz, "
        "beta_std_least_squares beside it); writes them (npz) and the model's URDF with them. Exit 2 for bad input, "
        "1 when --fit least-squares gives parameters that no URDF can hold.",
    )
    add_model_args(p)
    p.add_argument("data", help="an .npz file with arrays t, q, tau (and optionally v, a)")
    p.add_argument("--out", help="fitted parameters (.npz; default DATA_identified.npz)")
    p.add_argument("--urdf", help="the URDF with the fitted parameters (default DATA_identified.urdf)")
    p.add_argument("--no-urdf", action="store_true", help="write the parameters only")
    p.add_argument("--show", type=int, default=12, help="base parameters printed (default 12, largest first)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random states that find the base parameters")
    p.add_argument("--fit", choices=["consistent", "least-squares"], default="consistent",
                   help="consistent: every body physically consistent, pulled toward the model's parameters where the "
                        "torques say nothing (default); least-squares: the base parameters by least squares")
    p.add_argument("--prior-weight", type=_positive, default=1.0,
                   help="--fit consistent: weight of the model's parameters as the prior (default 1)")
    add_progress_args(p)
    p.set_defaults(func=cmd_identify)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "states", 1) < 1:
        parser.error("--states must be at least 1")
    try:
        return args.func(args)
    except (ModelError, SimulationError, ValueError, OSError, ImportError) as e:
        # one line, no traceback (a missing optional package names the extra that installs it)
        print(f"treedyn {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        # Ctrl-C: one line, the shell's code for SIGINT (a directory --out with --ray resumes on a rerun)
        print(f"treedyn {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
