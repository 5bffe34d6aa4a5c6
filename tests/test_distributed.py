"""treedyn.distributed.rollout on a local two-node Ray cluster (``ray.cluster_utils.Cluster``, one
CPU per node, so that concurrent shards go to both nodes): bit for bit ``treedyn.rollout``, shards
run on both nodes, a node removed mid-run loses nothing, a run interrupted with an ``out_dir``
resumes without running its finished shards again, and other arguments refuse that ``out_dir``."""

import json
import os
import re
import sys
import time

import numpy as np
import pytest
import ray  # installed by the Makefile's venv step

import treedyn as td
from treedyn import distributed
from treedyn.rollouts import random_states


@pytest.fixture(scope="module")
def cluster():
    from ray.cluster_utils import Cluster

    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "object_store_memory": 80 << 20})
    c.add_node(num_cpus=1, object_store_memory=80 << 20)
    c.wait_for_nodes()
    ray.init(address=c.address, log_to_driver=False)
    warm_up()
    yield c
    ray.shutdown()
    c.shutdown()


def warm_up() -> None:
    """Waits until both nodes' CPUs are seen by the scheduler and each node has run a task (its
    worker process started), so that shards go to both from the first test on."""
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    for _ in range(600):
        if ray.available_resources().get("CPU", 0) >= 2 and len(alive_nodes()) == 2:
            break
        time.sleep(0.1)
    where = ray.remote(lambda: ray.get_runtime_context().get_node_id())
    got = ray.get([where.options(scheduling_strategy=NodeAffinitySchedulingStrategy(n, soft=False)).remote()
                   for n in sorted(alive_nodes())])
    assert sorted(got) == sorted(alive_nodes())


def alive_nodes() -> set:
    return {n["NodeID"] for n in ray.nodes() if n["Alive"]}


@pytest.fixture(scope="module")
def case():
    """The bundled arm, 24 runs of 60 steps from random states, per-run random open-loop τ, and a
    max_speed that some runs exceed (so that statuses, failure times, messages and NaN rows are
    compared too); with the reference td.rollout on this process."""
    model = td.load("arm7")
    q0, v0 = random_states(model, 24, seed=3, v_spread=1.0)
    tau = np.random.default_rng(3).normal(scale=5.0, size=(24, 60, model.nv))
    kw = dict(steps=60, dt=2e-3, integrator="rk4", tau=tau, max_speed=150.0)
    ref = td.rollout(model, q0, v0, **kw)
    assert 0 < (ref.status != 0).sum() < 24
    return model, q0, v0, kw, ref


def assert_identical(r, ref) -> None:
    for k in ("q", "v", "tau", "failed_at"):
        a, b = getattr(r, k), getattr(ref, k)
        assert a.shape == b.shape and np.array_equal(a, b, equal_nan=True), k
    assert np.array_equal(r.status, ref.status) and np.array_equal(r.samples, ref.samples)
    assert r.message == ref.message


def test_bit_identical_to_td_rollout_and_both_nodes_ran_shards(cluster, case):
    model, q0, v0, kw, ref = case
    r = distributed.rollout(model, q0, v0, shards=6, **kw)
    assert_identical(r, ref)
    assert r.info["shards"] == [(0, 4), (4, 8), (8, 12), (12, 16), (16, 20), (20, 24)]
    assert sorted(r.info["ran"]) == list(range(6)) and r.info["skipped"] == []
    assert len(alive_nodes()) == 2 and set(r.info["nodes"]) == alive_nodes()
    # a closed-loop controller, uneven shards, records left out
    ref2 = td.rollout(model, q0, v0, steps=30, dt=1e-3, controller="gravity", record=("q",))
    r2 = distributed.rollout(model, q0, v0, steps=30, dt=1e-3, controller="gravity", record=("q",), shards=5)
    assert r2.v is None and r2.tau is None and np.array_equal(r2.q, ref2.q)
    assert [b - a for a, b in r2.info["shards"]] == [5, 5, 5, 5, 4]
    # the arm against its joint limits (the contact solve's path), semi-implicit Euler by default
    ref3 = td.rollout(model, q0, v0, steps=40, dt=2e-3, joint_limits=True, record=("q",))
    r3 = distributed.rollout(model, q0, v0, steps=40, dt=2e-3, joint_limits=True, record=("q",), shards=3)
    assert np.array_equal(r3.q, ref3.q) and np.array_equal(r3.status, ref3.status)
    # boxes dropped on a ground, with the contact records
    box = td.Model.from_mjcf('<mujoco><worldbody><body pos="0 0 0.2"><freejoint/>'
                             '<geom type="box" size="0.1 0.1 0.05" mass="2"/></body></worldbody></mujoco>')
    bq0, bv0 = random_states(box, 6, seed=1, q_spread=0.0, v_spread=0.5)
    kw4 = dict(steps=300, dt=1e-3, ground=td.Ground(friction=0.5), record=("q",) + td.rollouts.CONTACT_RECORDS)
    ref4 = td.rollout(box, bq0, bv0, **kw4)
    r4 = distributed.rollout(box, bq0, bv0, shards=3, **kw4)
    for k in ("q",) + td.rollouts.CONTACT_RECORDS:
        assert np.array_equal(getattr(r4, k), getattr(ref4, k)), k
    assert r4.contact_forces.shape == (6, 301, 8, 3) and (ref4.contact_normal_force_total[:, -1] > 0).all()


def damping(t, q, v):
    return -2.0 * v


def test_a_node_removed_mid_run_loses_nothing(cluster, case, tmp_path):
    """The worker node is removed while it runs a shard (a slow Python controller: each shard
    takes about 0.2 s; each start leaves a marker file naming its node): that shard runs again on
    the head node and the result is still bit for bit td.rollout's."""
    model, q0, v0, _, _ = case
    marks = tmp_path / "marks"
    marks.mkdir()

    def slow_damping(t, q, v):
        import time
        import uuid

        if t == 0.0:
            node = ray.get_runtime_context().get_node_id()
            (marks / f"{node}-{uuid.uuid4().hex}").touch()
        time.sleep(0.001)
        return -2.0 * v

    kw = dict(steps=20, dt=2e-3, integrator="rk4")
    ref = td.rollout(model, q0, v0, controller=damping, **kw)
    (worker,) = [n for n in cluster.list_all_nodes() if n is not cluster.head_node]
    worker_id = worker.node_id
    fractions = []

    def progress(f):
        # at the first shard back: wait for a shard to start on the worker node, then remove it
        if not fractions:
            before = {m.name for m in marks.iterdir()}
            for _ in range(500):
                if any(m.name.startswith(worker_id) and m.name not in before for m in marks.iterdir()):
                    break
                time.sleep(0.01)
            else:
                raise AssertionError("no shard started on the worker node")
            cluster.remove_node(worker)
        fractions.append(f)

    try:
        r = distributed.rollout(model, q0, v0, controller=slow_damping, shards=12, progress=progress, **kw)
        assert_identical(r, ref)
        assert len(fractions) == 12 and fractions[-1] == 1.0
        assert len(alive_nodes()) == 1
        # runs start twice per shard in this count (each of its 2 runs starts at t = 0): more
        # than 24 starts is a shard that ran again
        starts = list(marks.iterdir())
        assert len(starts) > 24 and any(m.name.startswith(worker_id) for m in starts)
    finally:
        cluster.add_node(num_cpus=1, object_store_memory=80 << 20)
        cluster.wait_for_nodes()
        warm_up()


class Interrupted(Exception):
    pass


def test_resume_from_out_dir_skips_finished_shards(cluster, case, tmp_path):
    model, q0, v0, kw, ref = case
    out_dir = tmp_path / "run"
    seen = []

    def stop_after_three(f):
        seen.append(f)
        if len(seen) == 3:
            raise Interrupted

    with pytest.raises(Interrupted):
        distributed.rollout(model, q0, v0, shards=8, out_dir=out_dir, progress=stop_after_three, **kw)
    manifest = json.loads((out_dir / distributed.MANIFEST).read_text())
    done = [i for i, s in enumerate(manifest["shards"]) if s["done"]]
    assert len(done) == 3 and len(manifest["shards"]) == 8
    stamps = {i: os.stat(out_dir / manifest["shards"][i]["file"]).st_mtime_ns for i in done}
    with pytest.raises(ValueError, match="not done"):
        distributed.load(out_dir)

    r = distributed.rollout(model, q0, v0, out_dir=out_dir, **kw)
    assert_identical(r, ref)
    assert sorted(r.info["skipped"]) == done and sorted(r.info["ran"]) == sorted(set(range(8)) - set(done))
    # the finished shards' files were not written again
    manifest = json.loads((out_dir / distributed.MANIFEST).read_text())
    assert all(s["done"] for s in manifest["shards"])
    assert all(os.stat(out_dir / manifest["shards"][i]["file"]).st_mtime_ns == t for i, t in stamps.items())
    assert_identical(distributed.load(out_dir), ref)
    # all done: a third call runs nothing
    again = distributed.rollout(model, q0, v0, out_dir=out_dir, progress=True, **kw)
    assert again.info["ran"] == [] and len(again.info["skipped"]) == 8
    assert_identical(again, ref)
    # records kept in the files only
    lean = distributed.rollout(model, q0, v0, out_dir=out_dir, gather=False, progress=True, **kw)
    assert lean.q is None and np.array_equal(lean.status, ref.status)


def test_other_arguments_or_model_refuse_the_out_dir(cluster, case, tmp_path):
    model, q0, v0, kw, ref = case
    out_dir = tmp_path / "run"
    distributed.rollout(model, q0[:8], v0[:8], shards=2, out_dir=out_dir, **dict(kw, tau=kw["tau"][:8]))
    before = (out_dir / distributed.MANIFEST).read_text()
    small = dict(kw, tau=kw["tau"][:8])
    with pytest.raises(ValueError, match="different arguments"):
        distributed.rollout(model, q0[:8], v0[:8], out_dir=out_dir, **dict(small, dt=1e-3))
    v1 = v0[:8].copy()
    v1[7, 2] += 1e-12
    with pytest.raises(ValueError, match="different arguments"):
        distributed.rollout(model, q0[:8], v1, out_dir=out_dir, **small)
    with pytest.raises(ValueError, match="different model"):
        distributed.rollout(model.with_armature(0.01), q0[:8], v0[:8], out_dir=out_dir, **small)
    with pytest.raises(ValueError, match="holds 2 shards, not the 4"):
        distributed.rollout(model, q0[:8], v0[:8], out_dir=out_dir, shards=4, **small)
    assert (out_dir / distributed.MANIFEST).read_text() == before


def test_argument_errors_and_missing_ray(case, monkeypatch):
    model, q0, v0, kw, ref = case
    with pytest.raises(ValueError, match=r"'q0' has shape \(24, 6\), expected \(N, 7\)"):
        distributed.rollout(model, q0[:, :6], v0, **kw)
    with pytest.raises(ValueError, match="'shards' must be a positive integer"):
        distributed.shard_ranges(10, 0)
    with pytest.raises(ValueError, match="needs an out_dir"):
        distributed.rollout(model, q0, v0, gather=False, **kw)
    assert distributed.shard_ranges(7, 3) == [(0, 3), (3, 5), (5, 7)]
    assert distributed.shard_ranges(2, 5) == [(0, 1), (1, 2)]
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r"pip install 'treedyn\[ray\]'"):
        distributed.rollout(model, q0, v0, **kw)


def test_cli_rollout_on_ray_resumes_and_matches_the_local_run(cluster, tmp_path, capsys):
    from treedyn.cli import main

    args = ["rollout", "arm7", "--n", "10", "--steps", "25", "--seed", "4", "--v0-spread", "0.5", "--no-progress"]
    assert main(args + ["--out", str(tmp_path / "local")]) == 0
    assert main(args + ["--ray", cluster.address, "--shards", "3", "--out", str(tmp_path / "ray")]) == 0
    out = capsys.readouterr().out
    # (which nodes ran these three tiny shards is Ray's choice: that both run shards is
    # test_bit_identical_to_td_rollout_and_both_nodes_ran_shards's check)
    assert re.search(r"Ray: 3 shards, 3 run on [12] nodes, 0 read back", out) and "with manifest.json" in out, out
    got = distributed.load(tmp_path / "ray")
    for k in ("q", "v", "tau"):
        assert np.array_equal(got.__dict__[k], np.load(tmp_path / "local" / f"{k}.npy")), k
    with np.load(tmp_path / "ray" / "rollout.npz") as z, np.load(tmp_path / "local" / "rollout.npz") as ref:
        assert np.array_equal(z["q0"], ref["q0"]) and np.array_equal(z["status"], ref["status"])
        assert json.loads(str(z["summary"]))["shards"] == 3
    # a rerun reads every shard back; another seed is refused
    assert main(args + ["--ray", cluster.address, "--out", str(tmp_path / "ray")]) == 0
    assert "3 shards, 0 run on 0 nodes, 3 read back" in capsys.readouterr().out
    assert main(args[:7] + ["5"] + args[8:] + ["--ray", cluster.address, "--out", str(tmp_path / "ray")]) == 2
    assert "different arguments" in capsys.readouterr().err
    # an .npz gathers the records; --shards without --ray is refused
    assert main(args + ["--ray", cluster.address, "--shards", "2", "--out", str(tmp_path / "r.npz")]) == 0
    with np.load(tmp_path / "r.npz") as z:
        assert np.array_equal(z["q"], np.load(tmp_path / "local" / "q.npy"))
    assert main(args + ["--shards", "2"]) == 2
    assert "--shards applies to --ray runs only" in capsys.readouterr().err


def test_the_dataset_example_here_and_on_ray(cluster, tmp_path):
    import subprocess
    from pathlib import Path

    script = Path(__file__).resolve().parent.parent / "examples" / "rollout_dataset.py"
    base = [sys.executable, str(script), "--n", "12", "--steps", "30", "--seed", "2"]
    outs = {}
    for name, extra in (("here", []), ("ray", ["--ray", cluster.address, "--shards", "4"])):
        outs[name] = tmp_path / f"{name}.npz"
        r = subprocess.run(base + extra + ["--out", str(outs[name])], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        assert "samples (q, v, tau, qdd)" in r.stdout
    assert "on Ray, 4 shards" in r.stdout
    with np.load(outs["here"]) as a, np.load(outs["ray"]) as b:
        assert sorted(a.files) == sorted(b.files) == ["q", "q0", "qdd", "run", "t", "tau", "v", "v0"]
        for k in a.files:
            assert np.array_equal(a[k], b[k]), k
        q, v, tau, qdd = a["q"], a["v"], a["tau"], a["qdd"]
    model = td.load("arm7")
    assert q.shape == (12 * 30, 7) and qdd.shape == tau.shape == v.shape
    # q̈ is the forward dynamics of each sample: inverse dynamics gives its torque back
    assert np.abs(model.rnea(q, v, qdd) - tau).max() < 1e-8 * max(1.0, np.abs(tau).max())
    # the rows are the runs' steps in order: each run's first sample is its initial state
    with np.load(outs["here"]) as a:
        first = a["t"] == 0.0
        assert np.array_equal(a["run"][first], np.arange(12))
        assert np.array_equal(q[first], a["q0"]) and np.array_equal(v[first], a["v0"])
