"""Run the treedyn-vs-Pinocchio benchmark end to end and print one markdown report.

Steps (all outputs under bench/, none of them committed except results.md):
  1. states.py                      -> bench/states/ (the same random states for both libraries)
  2. builds: the Rust fast-mode bin twice (default target and -C target-cpu=native, in
     bench/build/rust-default and bench/build/rust-native), and benches/pinocchio/build.sh
     (Pinocchio "as shipped" and "native", in parallel, skipped when up to date)
  3. runs the four C++/Rust timing programs and python_api.py -> bench/json/*.json
  4. prints the tables and writes them, with machine, versions, flags and date, to bench/results.md

Usage: python benches/report.py [--skip-build] [--skip-run] [--repeats R] [--min-ms MS]
(run it with the venv's Python: it is also the Python whose `pin` wheel build.sh compiles against).

Some rows only: `--only MODEL,... [--algs KEY,...] [--baseline DIR]` times those models (treedyn:
those algorithms; Pinocchio's program has no algorithm filter and times all of the models' rows),
with `--baseline` also the treedyn binaries of another build (DIR/rust-<variant>/release), the
programs interleaved over the rounds as above, and prints the Rust-vs-C++ rows of those algorithms
(the JSON in bench/json/subset/; results.md and the Python API are left alone).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from models import ALGORITHMS, CENTROIDAL_ALGORITHMS, CONSTRAINT_ALGORITHMS, FD_KEY, REGRESSOR_ALGORITHMS, repo_root  # noqa: E402

ROOT = repo_root()
BENCH = os.path.join(ROOT, "bench")
BUILD = os.path.join(BENCH, "build")
JSON_DIR = os.path.join(BENCH, "json")
STATES = os.environ.get("TREEDYN_BENCH_STATES", os.path.join(BENCH, "states"))

RUST_VARIANTS = {  # name -> RUSTFLAGS
    "default": "",
    "native": "-C target-cpu=native",
}


def log(msg: str) -> None:
    print(f"[report {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def run(cmd: list[str], env: dict | None = None, capture: bool = False) -> str:
    log(" ".join(cmd))
    r = subprocess.run(cmd, cwd=ROOT, env=env, text=True, stdout=subprocess.PIPE if capture else None)
    if r.returncode != 0:
        raise SystemExit(f"command failed ({r.returncode}): {' '.join(cmd)}")
    return r.stdout if capture else ""


def rust_bin(variant: str, build: str = BUILD) -> str:
    return os.path.join(build, f"rust-{variant}", "release", "algorithms")


def build(py: str) -> dict:
    """Builds everything; returns the seconds each step took."""
    times = {}
    for variant, flags in RUST_VARIANTS.items():
        env = dict(os.environ, RUSTFLAGS=flags, CARGO_TARGET_DIR=os.path.join(BUILD, f"rust-{variant}"))
        t = time.time()
        run(["cargo", "build", "--release", "--quiet", "-p", "treedyn-benches", "--bin", "algorithms"], env=env)
        times[f"rust {variant}"] = time.time() - t
    t = time.time()
    run(["bash", os.path.join(ROOT, "benches", "pinocchio", "build.sh"), py])
    times["pinocchio C++ (both, in parallel)"] = time.time() - t
    return times


def merge_min(runs: list[dict], leaf_paths) -> dict:
    """The first run, with each timing replaced by its minimum over all runs."""
    out = json.loads(json.dumps(runs[0]))
    for get in leaf_paths(out):
        d, key = get(out)
        # None: a cell a library cannot compute (Pinocchio's ABA of a mimic model)
        d[key] = min((x for x in (get(r)[0][key] for r in runs) if x is not None), default=None)
    return out


def native_leaves(res: dict):
    for m, r in res["models"].items():
        for a in r["ns"]:
            yield lambda x, m=m, a=a: (x["models"][m]["ns"], a)


def python_leaves(res: dict):
    for m, r in res["models"].items():
        for lib in ("treedyn", "pinocchio"):
            for a in r[lib]:
                yield lambda x, m=m, lib=lib, a=a: (x["models"][m][lib], a)
    for m, r in (res.get("batched") or {}).items():
        for part in ("ms", "ns_per_state"):
            for label in r.get(part, {}):
                yield lambda x, m=m, part=part, label=label: (x["batched"][m][part], label)


def run_subset(repeats: int, min_ms: float, rounds: int, only: str, algs: str | None, baseline: str | None) -> dict:
    """The four timing programs on the models `only` (treedyn: the algorithms `algs`), and with
    `baseline` the treedyn binaries of another build (`baseline-<variant>`), `rounds` times
    interleaved; returns {program: merged result} with each cell's minimum over the rounds."""
    out_dir = os.path.join(JSON_DIR, "subset")
    os.makedirs(out_dir, exist_ok=True)
    common = ["--states", STATES, "--repeats", str(repeats), "--min-ms", str(min_ms), "--only", only]
    sel = ["--algs", algs] if algs else []
    programs = [(f"treedyn-{v}", [rust_bin(v), "--variant", v] + sel) for v in RUST_VARIANTS]
    if baseline:
        programs += [(f"baseline-{v}", [rust_bin(v, baseline), "--variant", v] + sel) for v in RUST_VARIANTS]
    programs += [
        (f"pinocchio-{v}", [os.path.join(BUILD, f"pinocchio-timings-{v}"), "--variant", v]) for v in ("shipped", "native")
    ]
    runs: dict[str, list[dict]] = {name: [] for name, _ in programs}
    for r in range(rounds):
        log(f"round {r + 1} of {rounds}")
        for name, cmd in programs:
            runs[name].append(json.loads(run(cmd + common, capture=True)))
    merged = {name: merge_min(rs, native_leaves) for name, rs in runs.items()}
    for name, m in merged.items():
        with open(os.path.join(out_dir, f"{name}.json"), "w") as f:
            json.dump(m, f, indent=2)
    return merged


def subset_table(results: dict, algs: str | None) -> str:
    """The Rust-vs-C++ rows of `run_subset`'s results (the algorithms `algs`, else all), with the
    baseline's ratios first when it was timed."""
    keys = [k for k, _ in ALGORITHMS + CONSTRAINT_ALGORITHMS + REGRESSOR_ALGORITHMS + CENTROIDAL_ALGORITHMS]
    if algs:
        keys = [k for k in keys if k in algs.split(",")]
    get = lambda r, m, a: results[r]["models"].get(m, {}).get("ns", {}).get(a) if r in results else None  # noqa: E731
    base = "baseline-default" in results
    head = "| algorithm | model | treedyn | treedyn native | Pinocchio as shipped | Pinocchio native "
    rule = "|---|---|--:|--:|--:|--:|"
    if base:
        head += "| baseline | baseline native | baseline: default / as shipped | native / native "
        rule += "--:|--:|--:|--:|"
    lines = [head + "| default / as shipped | native / native |", rule + "--:|--:|"]
    for key in keys:
        for m in results["pinocchio-shipped"]["models"]:
            a, b = get("treedyn-default", m, key), get("treedyn-native", m, key)
            c, d = get("pinocchio-shipped", m, key), get("pinocchio-native", m, key)
            if a is None and c is None:
                continue
            row = f"| {key} | {m} | {fmt_ns(a)} | {fmt_ns(b)} | {fmt_ns(c)} | {fmt_ns(d)} "
            if base:
                e, f = get("baseline-default", m, key), get("baseline-native", m, key)
                row += f"| {fmt_ns(e)} | {fmt_ns(f)} | {fmt_ratio(e, c)} | {fmt_ratio(f, d)} "
            lines.append(row + f"| {fmt_ratio(a, c)} | {fmt_ratio(b, d)} |")
    return "\n".join(lines)


def run_all(py: str, repeats: int, min_ms: float, rounds: int) -> None:
    """Runs every timing program `rounds` times, interleaved (so that a burst of load from other
    processes hits one round of one program, not all); keeps each cell's minimum over the rounds."""
    os.makedirs(JSON_DIR, exist_ok=True)
    common = ["--states", STATES, "--repeats", str(repeats), "--min-ms", str(min_ms)]
    programs = [(f"treedyn-{v}", [rust_bin(v), "--variant", v]) for v in RUST_VARIANTS]
    programs += [
        (f"pinocchio-{v}", [os.path.join(BUILD, f"pinocchio-timings-{v}"), "--variant", v]) for v in ("shipped", "native")
    ]
    py_cmd = [py, os.path.join(ROOT, "benches", "python_api.py"), "--states", STATES]
    runs: dict[str, list[dict]] = {name: [] for name, _ in programs}
    runs["python_api"] = []
    for r in range(rounds):
        log(f"round {r + 1} of {rounds}")
        for name, cmd in programs:
            out = run(cmd + common, capture=True)
            runs[name].append(json.loads(out))
            with open(os.path.join(JSON_DIR, f"{name}.round{r + 1}.json"), "w") as f:
                f.write(out)
        # the batched benchmark too: each of its cells keeps its minimum over the rounds
        out = run(py_cmd, capture=True)
        runs["python_api"].append(json.loads(out))
        with open(os.path.join(JSON_DIR, f"python_api.round{r + 1}.json"), "w") as f:
            f.write(out)
    for name, rs in runs.items():
        merged = merge_min(rs, python_leaves if name == "python_api" else native_leaves)
        merged["rounds"] = len(rs)
        with open(os.path.join(JSON_DIR, f"{name}.json"), "w") as f:
            json.dump(merged, f, indent=2)


# ------------------------------------------------------------------------------ report


def sh(cmd: list[str]) -> str:
    try:
        return subprocess.run(cmd, text=True, capture_output=True, check=True).stdout.strip().splitlines()[0]
    except (OSError, subprocess.CalledProcessError, IndexError):
        return "?"


def machine() -> dict:
    cpu = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        cpu = platform.processor() or "?"
    flags = ""
    try:
        with open("/proc/cpuinfo") as f:
            m = re.search(r"^flags\s*:\s*(.*)$", f.read(), re.M)
            if m:
                have = set(m.group(1).split())
                flags = " ".join(x for x in ("avx", "avx2", "fma", "avx512f") if x in have)
    except OSError:
        pass
    return {"cpu": cpu, "simd": flags, "cores": os.cpu_count(), "os": f"{platform.system()} {platform.release()}"}


def load_json(name: str) -> dict:
    with open(os.path.join(JSON_DIR, f"{name}.json")) as f:
        return json.load(f)


def fmt_ns(x: float | None) -> str:
    if x is None:
        return "–"
    return f"{x:,.0f}" if x >= 100 else f"{x:.1f}"


def fmt_ratio(a: float | None, b: float | None) -> str:
    if a is None or b is None or b == 0:
        return "–"
    s = f"{a / b:.2f}"
    return f"**{s}**" if float(s) < 1 else s


def check_consistency(results: dict) -> list[str]:
    """The convention-independent checksums of all programs agree (same models, same states)."""
    problems = []
    ref_name = "pinocchio-shipped"
    ref = results[ref_name]["models"]
    for name, res in results.items():
        for model, m in res["models"].items():
            for key in ("rnea_sum", "aba_sum"):
                a, b = m["check"][key], ref[model]["check"][key]
                if abs(a - b) > 1e-8 * max(1.0, abs(b)):
                    problems.append(f"{name} {model} {key}: {a!r} vs {ref_name} {b!r}")
    return problems


def tables(results: dict, py_api: dict) -> tuple[str, str, str]:
    td_d, td_n = results["treedyn-default"]["models"], results["treedyn-native"]["models"]
    pin_s, pin_n = results["pinocchio-shipped"]["models"], results["pinocchio-native"]["models"]
    models = list(pin_s)

    def get(r, m, a):
        return r.get(m, {}).get("ns", {}).get(a)

    lines = [
        "| algorithm | model | nv | treedyn | treedyn native | Pinocchio as shipped | Pinocchio native "
        "| treedyn / Pinocchio (default / as shipped) | treedyn / Pinocchio (native / native) |",
        "|---|---|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for key, label in ALGORITHMS + CONSTRAINT_ALGORITHMS + REGRESSOR_ALGORITHMS + CENTROIDAL_ALGORITHMS:
        for m in models:
            a, b, c, d = get(td_d, m, key), get(td_n, m, key), get(pin_s, m, key), get(pin_n, m, key)
            if (key, label) in CONSTRAINT_ALGORITHMS and a is None and c is None:
                continue  # (a model without a constraint set)
            lines.append(
                f"| {label} | {m} | {pin_s[m]['nv']} | {fmt_ns(a)} | {fmt_ns(b)} | {fmt_ns(c)} | {fmt_ns(d)} "
                f"| {fmt_ratio(a, c)} | {fmt_ratio(b, d)} |"
            )
    native = "\n".join(lines)

    lines = [
        "| model | nv | analytical ABA derivatives | central differences of ABA | speed-up (default) "
        "| analytical (native) | differences (native) | speed-up (native) |",
        "|---|--:|--:|--:|--:|--:|--:|--:|",
    ]
    for m in models:
        a, b = get(td_d, m, "aba_derivatives"), get(td_d, m, FD_KEY)
        c, d = get(td_n, m, "aba_derivatives"), get(td_n, m, FD_KEY)
        up = lambda x, y: f"{y / x:.1f}×" if x and y else "–"  # noqa: E731
        lines.append(f"| {m} | {pin_s[m]['nv']} | {fmt_ns(a)} | {fmt_ns(b)} | {up(a, b)} | {fmt_ns(c)} | {fmt_ns(d)} | {up(c, d)} |")
    fd = "\n".join(lines)
    native += "\n\nAnalytical derivatives vs finite differences of treedyn's own ABA (ns per call):\n\n" + fd

    lines = [
        "| algorithm | model | treedyn (Python) | Pinocchio (Python) | treedyn / Pinocchio |",
        "|---|---|--:|--:|--:|",
    ]
    for key, label in ALGORITHMS + CONSTRAINT_ALGORITHMS + REGRESSOR_ALGORITHMS + CENTROIDAL_ALGORITHMS:
        for m, r in py_api["models"].items():
            a, b = r["treedyn"].get(key), r["pinocchio"].get(key)
            if (key, label) in CONSTRAINT_ALGORITHMS and a is None and b is None:
                continue
            lines.append(f"| {label} | {m} | {fmt_ns(a)} | {fmt_ns(b)} | {fmt_ratio(a, b)} |")
    python = "\n".join(lines)

    batched = ""
    if py_api.get("batched"):
        lines = ["| model | variant | ms per batch | ns per state |", "|---|---|--:|--:|"]
        for m, r in py_api["batched"].items():
            for label, ms in r["ms"].items():
                lines.append(f"| {m} | {label} | {ms:.2f} | {fmt_ns(r['ns_per_state'][label])} |")
        batched = "\n".join(lines)
    return native, python, batched


def report(build_times: dict, wall: float | None, load_before: str, load_after: str) -> str:
    results = {n: load_json(n) for n in ("treedyn-default", "treedyn-native", "pinocchio-shipped", "pinocchio-native")}
    py_api = load_json("python_api")
    problems = check_consistency(results)
    native, python, batched = tables(results, py_api)
    mach = machine()
    flags_file = os.path.join(BUILD, "pinocchio-flags.txt")
    cxx_flags = open(flags_file).read().strip() if os.path.exists(flags_file) else "?"
    r0 = results["treedyn-default"]
    states = next(iter(results["pinocchio-shipped"]["models"].values()))["count"]
    frames = ", ".join(f"{m}: `{r['frame']}`" for m, r in results["pinocchio-shipped"]["models"].items())

    out = [
        "# treedyn vs Pinocchio",
        "",
        f"Date: {datetime.datetime.now().astimezone().strftime('%Y-%m-%d %H:%M %Z')}. "
        f"Machine: {mach['cpu']}, {mach['cores']} cores ({mach['simd']}), {mach['os']}; "
        f"load average before / after the timings: {load_before} / {load_after}.",
        "",
        f"Versions: treedyn {r0['treedyn_version']}, Pinocchio {results['pinocchio-shipped']['pinocchio_version']} "
        f"(`pin` wheel, Eigen {results['pinocchio-shipped']['eigen_version']}), {sh(['rustc', '--version'])}, "
        f"{sh(['g++', '--version'])}, Python {py_api['python']}, NumPy {py_api['numpy_version']}.",
        "",
        "Flags: treedyn `cargo build --release` (workspace profile: opt-level 3, codegen-units 1, thin LTO), "
        "\"native\" with `RUSTFLAGS='-C target-cpu=native'` "
        f"(target features: default `{r0['target_features'] or 'baseline'}`, native "
        f"`{results['treedyn-native']['target_features']}`). Pinocchio C++ (`benches/pinocchio/build.sh`):",
        "",
        "```",
        cxx_flags,
        "```",
        "",
        f"Method: {states} random states per model (`benches/states.py`, the same states in both conventions); "
        "each timing cycles through all states, repeats lasting ≥ "
        f"{r0['min_ms']:g} ms, median of {r0['repeats']} repeats (Python: best of {py_api['repeats']}); "
        f"each program run {r0.get('rounds', 1)} times, interleaved, keeping the minimum (other processes share "
        "this machine). "
        "ns per call; ratios < 1 (bold): treedyn faster. Pinocchio \"as shipped\" calls the precompiled "
        "`libpinocchio_default.so` (what its Python bindings run), except `computeMinverse(model, data, q)`, "
        "which the wheel does not precompile and is compiled from the headers at -O3. Pinocchio's `crba` and "
        "`computeMinverse` fill only the upper triangle; treedyn's fill the whole matrix. "
        f"Jacobian frames (the link of treedyn's last joint): {frames}.",
        "",
    ]
    mimic = [m for m, r in py_api["models"].items() if r.get("mimic")]
    if mimic:
        out += [
            f"Mimic joints ({', '.join(mimic)}): both libraries read the file with its mimic joints coupled "
            "(treedyn `mimic=True`, Pinocchio `urdf::buildModel(path, model, false, true)`), so that both have the "
            "independent coordinates only. Pinocchio's `aba`, `computeMinverse` and derivatives refuse mimic joints: "
            "its ABA column there times `crba` + `nonLinearEffects` + a Cholesky solve of M (Eigen's LLT; from "
            "Python `numpy.linalg.cholesky` and two solves), its M⁻¹ column `crba` + the Cholesky inverse, and its "
            "derivatives are left out (–). treedyn's `aba` of such a model is its own joint-space solve (CRBA and "
            "RNEA on the tree, the reduction by the coupling, a dense Cholesky).",
            "",
        ]
    if problems:
        out += ["**CHECKSUM MISMATCH** (the programs did not compute the same thing):", ""]
        out += [f"- {p}" for p in problems] + [""]
    else:
        out += ["Check: RNEA and ABA checksums over all states agree between the four programs.", ""]
    out += ["## Rust vs C++", "", native, "", "## Python API", "",
            "Per call from Python, the loop over the states included (same for both).", "", python, ""]
    if batched:
        out += ["## Batched (Python)", "", batched, ""]
    if build_times or wall:
        parts = [f"{k} {v:.0f} s" for k, v in build_times.items()]
        if wall:
            parts.append(f"total {wall:.0f} s")
        out += ["Run time: " + ", ".join(parts) + ".", ""]
    return "\n".join(out)


def loadavg() -> str:
    try:
        return " ".join(open("/proc/loadavg").read().split()[:3])
    except OSError:
        return "?"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--skip-build", action="store_true", help="use the binaries already in bench/build")
    ap.add_argument("--skip-run", action="store_true", help="only rebuild the report from bench/json")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--min-ms", type=float, default=20.0)
    ap.add_argument("--rounds", type=int, default=2, help="runs of every program; each cell keeps its minimum")
    ap.add_argument("--out", default=os.path.join(BENCH, "results.md"))
    ap.add_argument("--only", help="some rows only: these models (comma-separated; see the usage above)")
    ap.add_argument("--algs", help="with --only: these algorithm keys (comma-separated), treedyn's side")
    ap.add_argument("--baseline", help="with --only: also time the treedyn binaries DIR/rust-<variant>/release/algorithms "
                    "(another checkout's bench/build, built as step 2 does), interleaved with the others")
    args = ap.parse_args()
    py = sys.executable
    if args.only:
        if not os.path.isdir(STATES):
            run([py, os.path.join(ROOT, "benches", "states.py"), "--out", STATES])
        if not args.skip_build:
            build(py)
        load = loadavg()
        results = run_subset(args.repeats, args.min_ms, args.rounds, args.only, args.algs, args.baseline)
        print(f"load average before / after: {load} / {loadavg()}; {args.rounds} rounds, interleaved, minima\n")
        print(subset_table(results, args.algs))
        return
    t0 = time.time()
    build_times = {}
    load_before = load_after = "?"
    if not args.skip_run:
        run([py, os.path.join(ROOT, "benches", "states.py"), "--out", STATES])
        if not args.skip_build:
            build_times = build(py)
        load_before = loadavg()
        t = time.time()
        run_all(py, args.repeats, args.min_ms, args.rounds)
        build_times["timings"] = time.time() - t
        load_after = loadavg()
    text = report(build_times, None if args.skip_run else time.time() - t0, load_before, load_after)
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        f.write(text)
    print(text)
    log(f"wrote {args.out}")


if __name__ == "__main__":
    main()
