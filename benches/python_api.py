"""Per-call time of treedyn's Python API against Pinocchio's Python bindings, on the benchmark states.

Reads bench/states (or $TREEDYN_BENCH_STATES, or --states), written by states.py, and times each
call with timeit while cycling through the states: a pass calls the function once per state (the
Python loop's own overhead, the same for both libraries, is included); the result is the best
of --repeats repeats, in ns per call. Prints JSON on stdout (and writes it to --out if given).

treedyn                                 Pinocchio
model.forward_kinematics(q)             pin.forwardKinematics(m, d, q)
model.jacobian(q, frame, "local")       pin.computeFrameJacobian(m, d, q, frame_id, pin.LOCAL)
model.rnea(q, v, a)                     pin.rnea(m, d, q, v, a)
model.mass_matrix(q)                    pin.crba(m, d, q)            (upper triangle only)
model.aba(q, v, tau)                    pin.aba(m, d, q, v, tau)
model.bias_forces(q, v)                 pin.nonLinearEffects(m, d, q, v)
model.coriolis_matrix(q, v)             pin.computeCoriolisMatrix(m, d, q, v)
model.inverse_mass_matrix(q)            pin.computeMinverse(m, d, q) (upper triangle only)
model.torque_regressor(q, v, a)         pin.computeJointTorqueRegressor(m, d, q, v, a)
model.kinetic_energy_regressor(q, v)    pin.computeKineticEnergyRegressor(m, d, q, v)
model.potential_energy_regressor(q)     pin.computePotentialEnergyRegressor(m, d, q)

and, on the models of CONSTRAINT_SETS (models.py: solo12 and anymal with four point feet, talos_full
with two welded feet; Pinocchio's RigidConstraintModels in LOCAL_WORLD_ALIGNED, ProximalSettings
with mu = 0 and one iteration):
model.constrained_dynamics(q, v, tau, cs)          pin.constraintDynamics(m, d, q, v, tau, cms, cds, prox)
model.impulse_dynamics(q, v, cs)                   pin.impulseDynamics(m, d, q, v, cms, cds, 0, prox)
model.constrained_dynamics_derivatives(q, v, tau, cs)
                                                   pin.constraintDynamics(...) followed by
                                                   pin.computeConstraintDynamicsDerivatives(m, d, cms, cds, prox)

and the centroidal rows (every model):
model.com_jacobian(q)                              pin.jacobianCenterOfMass(m, d, q, False)
model.centroidal_momentum_matrix(q)                pin.computeCentroidalMap(m, d, q)
model.centroidal_momentum(q, v)                    pin.computeCentroidalMomentum(m, d, q, v)
model.centroidal_momentum_matrix_derivative(q, v)  pin.computeCentroidalMapTimeVariation(m, d, q, v)
model.centroidal_momentum_derivatives(q, v)        pin.computeCentroidalDynamicsDerivatives(m, d, q, v, a)
                                                   (which also gives the derivatives of dh_G/dt)

--algs restricts the rows to some keys (e.g. --algs com_jacobian,centroidal_map).

bench_batched() (--batched, by default panda, solo12, anymal and talos_full) times a 10,000-state batch: Python
loops over pin.rnea / pin.aba and over treedyn's model.rnea / model.aba, pin.rneaInParallel /
pin.abaInParallel, and treedyn's model.rnea / model.aba with a leading batch axis.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import timeit

# numpy's OpenBLAS workers spin for a while after each BLAS call (there are a few in the set-up),
# taking a core from the timed loop on a small machine; neither library's calls use BLAS
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from models import ALGORITHMS, CENTROIDAL_ALGORITHMS, CONSTRAINT_ALGORITHMS, CONSTRAINT_SETS, REGRESSOR_ALGORITHMS, default_states_dir, load_pair, pin_forward_dynamics, pin_inverse_mass_matrix  # noqa: E402
from states import import_treedyn  # noqa: E402


def read_states(states_dir: str, name: str) -> dict:
    """Header and both conventions' arrays (count x n, row-major) of one model."""
    with open(os.path.join(states_dir, f"{name}.json")) as f:
        h = json.load(f)
    c, nv = h["count"], h["nv"]
    out = dict(h)
    for lib, nq in (("treedyn", h["nq"]), ("pinocchio", h["pin_nq"])):
        x = np.fromfile(os.path.join(states_dir, h[f"{lib}_file"]), dtype="<f8")
        sizes = [c * nq, c * nv, c * nv, c * nv]
        if x.size != sum(sizes):
            raise SystemExit(f"{h[f'{lib}_file']}: {x.size} values, expected {sum(sizes)}")
        parts = np.split(x, np.cumsum(sizes)[:-1])
        out[lib] = {
            "q": parts[0].reshape(c, nq),
            "v": parts[1].reshape(c, nv),
            "a": parts[2].reshape(c, nv),
            "tau": parts[3].reshape(c, nv),
        }
    return out


def list_models(states_dir: str) -> list[str]:
    heads = []
    for fn in os.listdir(states_dir):
        if fn.endswith(".json"):
            with open(os.path.join(states_dir, fn)) as f:
                h = json.load(f)
            heads.append((h["order"], h["name"]))
    if not heads:
        raise SystemExit(f"no states in {states_dir} (run benches/states.py first)")
    return [n for _, n in sorted(heads)]


def load(h: dict):
    """(treedyn model, pinocchio model, pinocchio data) for the header h."""
    import_treedyn()
    td, pm = load_pair(h["path"], h["format"], h["floating"], h.get("mimic", False))
    if (td.nq, td.nv, pm.nq, pm.nv) != (h["nq"], h["nv"], h["pin_nq"], h["nv"]):
        raise SystemExit(f"{h['name']}: the models do not match the states' dimensions")
    return td, pm, pm.createData()


def per_call_ns(fn, args: list[tuple], repeats: int, min_s: float) -> float:
    """Best over `repeats` of the mean ns per call of fn(*args[k]), k cycling over all args."""

    def one_pass():
        for x in args:
            fn(*x)

    t0 = time.perf_counter()
    one_pass()  # warm-up
    dt = max(time.perf_counter() - t0, 1e-9)
    number = max(1, int(min_s / dt))
    best = min(timeit.Timer(one_pass).repeat(repeat=repeats, number=number))
    return best / (number * len(args)) * 1e9


def rows(x: np.ndarray, n: int) -> list[np.ndarray]:
    """The first n rows of x as separate contiguous 1-D arrays."""
    return [np.ascontiguousarray(r) for r in x[:n]]


def bench_model(h: dict, count: int, repeats: int, min_s: float, algs: list[str] | None = None) -> dict:
    import pinocchio as pin

    td, pm, pd = load(h)
    n = min(count, h["count"])
    T, P = h["treedyn"], h["pinocchio"]
    tq, tv, ta, tt = (rows(T[k], n) for k in ("q", "v", "a", "tau"))
    pq, pv, pa, pt = (rows(P[k], n) for k in ("q", "v", "a", "tau"))
    frame = h["frame"]
    fid = pm.getFrameId(frame, pin.FrameType.BODY)
    LOCAL = pin.ReferenceFrame.LOCAL

    cases = {
        "fk": (
            lambda q: td.forward_kinematics(q), [(q,) for q in tq],
            lambda q: pin.forwardKinematics(pm, pd, q), [(q,) for q in pq],
        ),
        "jacobian": (
            lambda q: td.jacobian(q, frame, "local"), [(q,) for q in tq],
            lambda q: pin.computeFrameJacobian(pm, pd, q, fid, LOCAL), [(q,) for q in pq],
        ),
        "rnea": (
            td.rnea, list(zip(tq, tv, ta)),
            lambda q, v, a: pin.rnea(pm, pd, q, v, a), list(zip(pq, pv, pa)),
        ),
        "crba": (
            td.mass_matrix, [(q,) for q in tq],
            lambda q: pin.crba(pm, pd, q), [(q,) for q in pq],
        ),
        "aba": (
            td.aba, list(zip(tq, tv, tt)),
            lambda q, v, t: pin.aba(pm, pd, q, v, t), list(zip(pq, pv, pt)),
        ),
        "bias": (
            td.bias_forces, list(zip(tq, tv)),
            lambda q, v: pin.nonLinearEffects(pm, pd, q, v), list(zip(pq, pv)),
        ),
        "coriolis": (
            td.coriolis_matrix, list(zip(tq, tv)),
            lambda q, v: pin.computeCoriolisMatrix(pm, pd, q, v), list(zip(pq, pv)),
        ),
        "minv": (
            td.inverse_mass_matrix, [(q,) for q in tq],
            lambda q: pin.computeMinverse(pm, pd, q), [(q,) for q in pq],
        ),
        "rnea_derivatives": (
            td.rnea_derivatives, list(zip(tq, tv, ta)),
            lambda q, v, a: pin.computeRNEADerivatives(pm, pd, q, v, a), list(zip(pq, pv, pa)),
        ),
        "aba_derivatives": (
            td.aba_derivatives, list(zip(tq, tv, tt)),
            lambda q, v, t: pin.computeABADerivatives(pm, pd, q, v, t), list(zip(pq, pv, pt)),
        ),
    }
    if h.get("mimic"):
        # Pinocchio's ABA, computeMinverse and derivatives refuse mimic joints: forward dynamics
        # by crba + nonLinearEffects + a Cholesky solve, M⁻¹ by crba + an inverse, no derivatives
        cases["aba"] = cases["aba"][:2] + (lambda q, v, t: pin_forward_dynamics(pin, pm, pd, q, v, t), cases["aba"][3])
        cases["minv"] = cases["minv"][:2] + (lambda q: pin_inverse_mass_matrix(pin, pm, pd, q), cases["minv"][3])
        for key in ("rnea_derivatives", "aba_derivatives"):
            cases[key] = cases[key][:2] + (None, None)
    # the regressors in the inertial parameters (every model)
    cases.update({
        "torque_regressor": (
            td.torque_regressor, list(zip(tq, tv, ta)),
            lambda q, v, a: pin.computeJointTorqueRegressor(pm, pd, q, v, a), list(zip(pq, pv, pa)),
        ),
        "kinetic_energy_regressor": (
            td.kinetic_energy_regressor, list(zip(tq, tv)),
            lambda q, v: pin.computeKineticEnergyRegressor(pm, pd, q, v), list(zip(pq, pv)),
        ),
        "potential_energy_regressor": (
            td.potential_energy_regressor, [(q,) for q in tq],
            lambda q: pin.computePotentialEnergyRegressor(pm, pd, q), [(q,) for q in pq],
        ),
    })
    if h.get("mimic"):  # Pinocchio's regressors refuse mimic joints
        for key, _ in REGRESSOR_ALGORITHMS:
            cases[key] = cases[key][:2] + (None, None)
    keys = [k for k, _ in ALGORITHMS]
    if h["name"] in CONSTRAINT_SETS:
        cases.update(constraint_cases(h["name"], td, pm, pd, list(zip(tq, tv, tt)), list(zip(pq, pv, pt))))
        keys += [k for k, _ in CONSTRAINT_ALGORITHMS]
    keys += [k for k, _ in REGRESSOR_ALGORITHMS]
    # centroidal dynamics
    cases.update({
        "com_jacobian": (
            td.com_jacobian, [(q,) for q in tq],
            lambda q: pin.jacobianCenterOfMass(pm, pd, q, False), [(q,) for q in pq],
        ),
        "centroidal_map": (
            td.centroidal_momentum_matrix, [(q,) for q in tq],
            lambda q: pin.computeCentroidalMap(pm, pd, q), [(q,) for q in pq],
        ),
        "centroidal_momentum": (
            td.centroidal_momentum, list(zip(tq, tv)),
            lambda q, v: pin.computeCentroidalMomentum(pm, pd, q, v), list(zip(pq, pv)),
        ),
        "centroidal_map_derivative": (
            td.centroidal_momentum_matrix_derivative, list(zip(tq, tv)),
            lambda q, v: pin.computeCentroidalMapTimeVariation(pm, pd, q, v), list(zip(pq, pv)),
        ),
        "centroidal_derivatives": (
            td.centroidal_momentum_derivatives, list(zip(tq, tv)),
            lambda q, v, a: pin.computeCentroidalDynamicsDerivatives(pm, pd, q, v, a), list(zip(pq, pv, pa)),
        ),
    })
    if h.get("mimic"):
        # Pinocchio's dccrba and centroidal derivatives refuse mimic joints
        for key in ("centroidal_map_derivative", "centroidal_derivatives"):
            cases[key] = cases[key][:2] + (None, None)
    keys += [k for k, _ in CENTROIDAL_ALGORITHMS]
    if algs:
        keys = [k for k in keys if k in algs]
    out = {"nq": h["nq"], "nv": h["nv"], "states": n, "frame": frame, "mimic": bool(h.get("mimic")), "treedyn": {}, "pinocchio": {}}
    for key in keys:
        f_td, a_td, f_pin, a_pin = cases[key]
        out["treedyn"][key] = round(per_call_ns(f_td, a_td, repeats, min_s), 1)
        out["pinocchio"][key] = None if f_pin is None else round(per_call_ns(f_pin, a_pin, repeats, min_s), 1)
    return out


def constraint_cases(name: str, td, pm, pd, td_args: list[tuple], pin_args: list[tuple]) -> dict:
    """The constrained-dynamics cases of one model of CONSTRAINT_SETS: (f_td, args, f_pin, args),
    with the results of both libraries checked against each other on the first state."""
    import pinocchio as pin
    from treedyn.interop.pinocchio import PinocchioMap

    treedyn = import_treedyn()
    kind, frames = CONSTRAINT_SETS[name]
    make = treedyn.Constraint.weld if kind == "weld" else treedyn.Constraint.point
    cs = [make(td, f) for f in frames]
    pmap = PinocchioMap(td, pm)
    cms = pmap.constraint_models(cs)
    cds = pin.StdVec_RigidConstraintData()
    for c in cms:
        cds.append(c.createData())
    pin.initConstraintDynamics(pm, pd, cms, cds)
    prox = pin.ProximalSettings(1e-12, 0.0, 1)

    def forces():
        return pmap.constraint_rows_from_pin(
            np.concatenate([cd.contact_force.vector if kind == "weld" else cd.contact_force.linear for cd in cds]), cs
        )

    # the same results (one state) before timing anything
    (q, v, t), (qp, vp, tp) = td_args[0], pin_args[0]
    a, lam = td.constrained_dynamics(q, v, t, cs)
    a_pin = pmap.v_from_pin(pin.constraintDynamics(pm, pd, qp, vp, tp, cms, cds, prox))
    err = max(np.abs(a - a_pin).max() / (1 + np.abs(a_pin).max()), np.abs(lam - forces()).max() / (1 + np.abs(lam).max()))
    vplus, _ = td.impulse_dynamics(q, v, cs)
    vplus_pin = pmap.v_from_pin(pin.impulseDynamics(pm, pd, qp, vp, cms, cds, 0.0, prox))
    err = max(err, np.abs(vplus - vplus_pin).max() / (1 + np.abs(vplus_pin).max()))
    if not err < 1e-8:
        raise SystemExit(f"{name}: treedyn's and Pinocchio's constrained dynamics disagree (relative error {err:.2e})")

    def pin_derivatives(q, v, t):
        pin.constraintDynamics(pm, pd, q, v, t, cms, cds, prox)
        return pin.computeConstraintDynamicsDerivatives(pm, pd, cms, cds, prox)

    return {
        "constrained_dynamics": (
            lambda q, v, t: td.constrained_dynamics(q, v, t, cs), td_args,
            lambda q, v, t: pin.constraintDynamics(pm, pd, q, v, t, cms, cds, prox), pin_args,
        ),
        "impulse_dynamics": (
            lambda q, v, t: td.impulse_dynamics(q, v, cs), td_args,
            lambda q, v, t: pin.impulseDynamics(pm, pd, q, v, cms, cds, 0.0, prox), pin_args,
        ),
        "constrained_dynamics_derivatives": (
            lambda q, v, t: td.constrained_dynamics_derivatives(q, v, t, cs), td_args,
            pin_derivatives, pin_args,
        ),
    }


# --------------------------------------------------------------------------- batched API

# the floating quadrupeds solo12 and anymal too (issue 16; benches/batched.py times held-out ones)
BATCHED_MODELS = ("panda", "solo12", "anymal", "talos_full")


def bench_batched(h: dict, batch: int = 10_000, num_threads: int | None = None, repeats: int = 3) -> dict:
    """One batch of `batch` states (the model's states, cycled): ms per batch and ns per state.

    Pinocchio: a Python loop over pin.rnea / pin.aba, and pin.rneaInParallel / pin.abaInParallel
    (column-major nq x N / nv x N arrays, a ModelPool of num_threads models). treedyn: a Python
    loop, and model.rnea / model.aba with N x nq / N x nv arrays on num_threads threads.
    Pinocchio's parallel results and treedyn's batched results are checked against the loop.
    """
    import pinocchio as pin

    treedyn = import_treedyn()
    num_threads = num_threads or os.cpu_count() or 1
    td, pm, pd = load(h)
    c = h["count"]
    idx = np.arange(batch) % c
    T = {k: np.ascontiguousarray(h["treedyn"][k][idx]) for k in ("q", "v", "a", "tau")}
    P = {k: np.ascontiguousarray(h["pinocchio"][k][idx]) for k in ("q", "v", "a", "tau")}
    # column-major (n x N) copies for Pinocchio's parallel algorithms
    PF = {k: np.asfortranarray(x.T) for k, x in P.items()}
    pool = pin.ModelPool(pm, num_threads)
    from treedyn.interop.pinocchio import PinocchioMap

    pmap = PinocchioMap(td, pm)
    out = {"batch": batch, "num_threads": num_threads, "ms": {}, "ns_per_state": {}}

    def timed(label, fn):
        fn()  # warm-up, and the result to check
        best = min(timeit.Timer(fn).repeat(repeat=repeats, number=1))
        out["ms"][label] = round(best * 1e3, 3)
        out["ns_per_state"][label] = round(best / batch * 1e9, 1)

    def loop(f, *arrays):
        def run():
            return np.array([f(*xs) for xs in zip(*arrays)])

        return run

    for alg, third in (("rnea", "a"), ("aba", "tau")):
        pin_f = pin.rnea if alg == "rnea" else pin.aba
        ref = loop(lambda q, v, x: pin_f(pm, pd, q, v, x).copy(), P["q"], P["v"], P[third])
        timed(f"{alg}: pin.{alg} Python loop", ref)
        expected = ref()  # batch x nv, Pinocchio's ordering

        res = np.asfortranarray(np.zeros((pm.nv, batch)))
        par = pin.rneaInParallel if alg == "rnea" else pin.abaInParallel

        def run_par():
            par(num_threads, pool, PF["q"], PF["v"], PF[third], res)

        timed(f"{alg}: pin.{alg}InParallel ({num_threads} threads)", run_par)
        err = np.abs(res.T - expected).max() / (1 + np.abs(expected).max())
        if not err < 1e-9:
            raise SystemExit(f"{h['name']}: pin.{alg}InParallel disagrees with pin.{alg} (relative error {err:.2e})")

        td_loop = getattr(td, alg)
        timed(f"{alg}: treedyn model.{alg} Python loop", loop(td_loop, T["q"], T["v"], T[third]))

        # treedyn's batched form: the same method with a leading batch axis (N x nq / N x nv)
        treedyn.set_num_threads(num_threads)
        got = td_loop(T["q"], T["v"], T[third])
        err = np.abs(pmap.v_to_pin(got) - expected).max() / (1 + np.abs(expected).max())
        if not err < 1e-8:
            raise SystemExit(f"{h['name']}: batched treedyn {alg} disagrees with Pinocchio (relative error {err:.2e})")
        label, f = f"{alg}: treedyn model.{alg} batched", td_loop
        timed(f"{label} ({num_threads} threads)", lambda: f(T["q"], T["v"], T[third]))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--states", default=default_states_dir())
    ap.add_argument("--count", type=int, default=1000, help="states per pass (at most the number generated)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--min-ms", type=float, default=20.0, help="minimum duration of one timed repeat")
    ap.add_argument("--only", default=None, help="comma-separated model names")
    ap.add_argument(
        "--batched",
        default="auto",
        help=f"comma-separated models for bench_batched, '' for none; 'auto' (default): {','.join(BATCHED_MODELS)}",
    )
    ap.add_argument("--out", default=None)
    ap.add_argument("--algs", default=None, help="comma-separated algorithm keys (default: all)")
    args = ap.parse_args()

    import pinocchio as pin

    treedyn = import_treedyn()
    names = list_models(args.states)
    if args.only:
        names = [n for n in names if n in args.only.split(",")]
    result = {
        "treedyn_version": getattr(treedyn, "__version__", "?"),
        "pinocchio_version": pin.__version__,
        "numpy_version": np.__version__,
        "python": sys.version.split()[0],
        "repeats": args.repeats,
        "min_ms": args.min_ms,
        "models": {},
        "batched": {},
    }
    for name in names:
        h = read_states(args.states, name)
        result["models"][name] = bench_model(h, args.count, args.repeats, args.min_ms / 1e3,
                                             args.algs.split(",") if args.algs else None)
        print(f"python api: {name} done", file=sys.stderr)
    batched = ",".join(BATCHED_MODELS) if args.batched == "auto" else args.batched
    for name in [n for n in batched.split(",") if n]:
        states = read_states(args.states, name)
        result["batched"][name] = bench_batched(states)
        # the same on one thread (per-state cost without the parallelism)
        result["batched"][f"{name} (1 thread)"] = bench_batched(states, num_threads=1)
        print(f"python batched: {name} done", file=sys.stderr)
    text = json.dumps(result, indent=2)
    if args.out:
        with open(args.out, "w") as f:
            f.write(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
