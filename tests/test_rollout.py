"""td.rollout against separate td.simulate runs (bit for bit: fixed and floating bases, ball joints,
each controller, open loop, 1 and 2 threads), a diverging run among finished ones, bad arguments,
out= arrays and memory maps written in place."""

import warnings

import numpy as np
import pytest

import treedyn as td

STEPS, DT = 60, 2e-3


def models():
    yield "arm7 fixed", td.load("arm7").with_armature(0.05)
    yield "arm7 floating", td.load("arm7", floating_base=True)
    yield "ball_humanoid floating", td.load("ball_humanoid", floating_base=True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its two motors, not loaded
        yield "mjcf humanoid", td.load("humanoid")


MODELS = dict(models())


def initial_states(model, n, seed):
    rng = np.random.default_rng(seed)
    q0 = np.array([model.random_configuration(seed=seed * 1000 + i) for i in range(n)])
    v0 = rng.uniform(-0.5, 0.5, (n, model.nv))
    return q0, v0


def controllers(model):
    nv = model.nv
    q1 = model.random_configuration(seed=9)
    yield "zero", "zero"
    yield "constant", td.controllers.Constant(np.linspace(-1, 1, nv))
    yield "gravity", td.controllers.GravityCompensation()
    yield "pd", td.controllers.PD(kp=2.0, kd=0.2, q_target=q1)
    yield "computed_torque", td.controllers.ComputedTorque(50.0, 10.0, t=[0.0, 0.1], q=np.stack([model.neutral(), q1]))
    # a Python callable (runs on the calling thread)
    yield "callable", lambda t, q, v: -0.5 * v + np.sin(t)


def assert_bits(a, b, what):
    assert a.shape == b.shape, what
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), what


@pytest.fixture(params=[1, 2])
def threads(request):
    before = td.get_num_threads()
    td.set_num_threads(request.param)
    yield request.param
    td.set_num_threads(before)


@pytest.mark.parametrize("name", list(MODELS))
def test_each_run_is_simulate_bit_for_bit_with_each_controller(name, threads):
    model = MODELS[name]
    n = 5
    q0, v0 = initial_states(model, n, 1)
    base = model
    for cname, ctrl in controllers(base):
        # computed torque on a floating base needs the base actuated (the base's commanded
        # accelerations would otherwise throw the light arm about until it diverges)
        model = base.with_actuated(range(base.nv)) if cname == "computed_torque" else base
        r = td.rollout(model, q0, v0, steps=STEPS, dt=DT, controller=ctrl)
        assert r.q.shape == (n, STEPS + 1, model.nq) and r.v.shape == (n, STEPS + 1, model.nv)
        assert r.tau.shape == (n, STEPS, model.nv) and r.t.shape == (STEPS + 1,)
        assert r.ok.all(), (cname, r.message)
        for i in range(n):
            s = td.simulate(model, q0[i], v0[i], t_span=(0.0, STEPS * DT), dt=DT, controller=ctrl)
            what = f"{name}, {cname}, run {i}, {threads} threads"
            assert_bits(r.t, s.t, what + ": t")
            assert_bits(r.q[i], s.q, what + ": q")
            assert_bits(r.v[i], s.v, what + ": v")
            assert_bits(r.tau[i], s.tau[:-1], what + ": tau")


@pytest.mark.parametrize("integrator", ["euler", "semi_implicit_euler"])
def test_other_schemes_with_joint_dynamics_match_simulate(integrator):
    model = MODELS["mjcf humanoid"]  # damping and armature from the MJCF file
    q0, v0 = initial_states(model, 3, 2)
    kw = dict(dt=1e-3, integrator=integrator, controller="gravity", joint_dynamics=True)
    r = td.rollout(model, q0, v0, steps=40, **kw)
    for i in range(3):
        s = td.simulate(model, q0[i], v0[i], t_span=(0.0, 40 * 1e-3), **kw)
        assert_bits(r.q[i], s.q, f"{integrator} run {i}")
        assert_bits(r.v[i], s.v, f"{integrator} run {i}")


@pytest.mark.parametrize("name", ["arm7 floating", "ball_humanoid floating"])
def test_open_loop_is_a_chain_of_steps(name, threads):
    model = MODELS[name]
    n, nv = 4, model.nv
    q0, v0 = initial_states(model, n, 3)
    rng = np.random.default_rng(4)
    tau = rng.uniform(-2, 2, (n, STEPS, nv))
    t = np.arange(STEPS + 1) * DT
    for per_run in (True, False):
        u = tau if per_run else tau[0]
        r = td.rollout(model, q0, v0, steps=STEPS, dt=DT, tau=u)
        for i in range(n):
            rows = tau[i] if per_run else tau[0]
            assert_bits(r.tau[i], rows, "tau recorded")
            q, v = r.q[i, 0], v0[i]
            assert_bits(r.v[i, 0], v0[i], "v0")
            for k in range(STEPS):
                # simulate's step k is t[k+1] - t[k], the step of its time grid
                q, v = model.step(q, v, rows[k], t[k + 1] - t[k])
                assert_bits(r.q[i, k + 1], q, f"{name} per_run={per_run} run {i} q[{k + 1}]")
                assert_bits(r.v[i, k + 1], v, f"{name} per_run={per_run} run {i} v[{k + 1}]")
    # a constant open-loop input is simulate's constant-torque controller, which acts on the
    # actuated coordinates only
    row = np.zeros(nv)
    row[model.actuated] = tau[0, 0, model.actuated]
    r = td.rollout(model, q0, v0, steps=STEPS, dt=DT, tau=np.tile(row, (STEPS, 1)))
    s = td.simulate(model, q0[2], v0[2], t_span=(0.0, STEPS * DT), dt=DT, controller=td.controllers.Constant(tau[0, 0]))
    assert_bits(r.q[2], s.q, "constant open loop")


def test_the_initial_quaternions_are_normalised_as_simulate_does():
    model = MODELS["ball_humanoid floating"]
    q0, v0 = initial_states(model, 2, 5)
    q0[:, 3:7] *= 1 + 1e-10
    r = td.rollout(model, q0, v0, steps=3, dt=DT)
    s = td.simulate(model, q0[1], v0[1], t_span=(0.0, 3 * DT), dt=DT)
    assert_bits(r.q[1], s.q, "normalised start")
    assert not np.array_equal(r.q[1, 0], q0[1])


def test_a_diverging_run_is_marked_and_the_others_go_on(threads):
    model = MODELS["arm7 fixed"]
    n, nv = 4, model.nv
    q0, v0 = initial_states(model, n, 6)
    tau = np.zeros((n, STEPS, nv))
    tau[2] = 500.0  # run 2 spins up past the speed limit
    r = td.rollout(model, q0, v0, steps=STEPS, dt=DT, tau=tau, max_speed=40.0)
    assert list(r.status) == [0, 0, 1, 0]
    assert td.rollouts.STATUS[r.status[2]] == "diverged"
    assert "speed limit" in r.message[2] and r.message[0] == ""
    k = r.samples[2]
    assert 1 <= k <= STEPS and (r.samples[[0, 1, 3]] == STEPS + 1).all()
    assert r.failed_at[2] == r.t[k] and np.isnan(r.failed_at[[0, 1, 3]]).all()
    assert np.isnan(r.q[2, k:]).all() and np.isnan(r.v[2, k:]).all() and np.isnan(r.tau[2, k:]).all()
    with pytest.raises(td.SimulationError) as e:
        td.simulate(model, q0[2], v0[2], t_span=(0.0, STEPS * DT), dt=DT, controller=td.controllers.Constant(500.0),
                    max_speed=40.0)
    assert str(e.value) == r.message[2]
    assert_bits(r.q[2, :k], e.value.trajectory.q, "the rows before the failure")
    for i in (0, 1, 3):
        s = td.simulate(model, q0[i], v0[i], t_span=(0.0, STEPS * DT), dt=DT, max_speed=40.0)
        assert_bits(r.q[i], s.q, f"run {i} goes on")


def test_bad_arguments_are_named():
    model = MODELS["arm7 floating"]
    nq, nv = model.nq, model.nv
    q0, v0 = initial_states(model, 3, 7)
    kw = dict(steps=5, dt=DT)
    cases = [
        (dict(q0=q0[:, :-1]), f"'q0' has shape (3, {nq - 1}), expected (N, {nq})"),
        (dict(q0=q0[0]), f"'q0' has shape ({nq},), expected (N, {nq})"),
        (dict(v0=v0[:2]), "'q0' has 3 rows (runs) but 'v0' has 2"),
        (dict(v0=v0[:, :3]), f"'v0' has shape (3, 3), expected (N, {nv})"),
        (dict(tau=np.zeros((4, nv))), f"'tau' has shape (4, {nv}), expected (5, {nv}) (steps, nv) or (3, 5, {nv}) (N, steps, nv)"),
        (dict(tau=np.zeros((2, 5, nv))), f"'tau' has shape (2, 5, {nv})"),
        (dict(tau=np.zeros((5, nv)), controller="gravity"), "either 'tau' (open loop) or 'controller'"),
        (dict(integrator="dopri5"), "dopri5 adapts its steps"),
        (dict(integrator="rk5"), "'rk5' is not one of"),
        (dict(ground="plane"), "'ground' must be a treedyn.Ground"),
        (dict(record=("q", "a")), "'record': unknown 'a'"),
        (dict(steps=-1), "'steps' must be a non-negative integer"),
        (dict(dt=0.0), "dt"),
        (dict(out={"q": np.zeros((3, 6, nq))}), "'out' has no 'v' array"),
        (dict(out={"q": np.zeros((3, 6, nq)), "v": np.zeros((3, 5, nv)), "tau": np.zeros((3, 5, nv))}),
         f"'v' must be a float64 array of shape (3, 6, {nv}), got shape (3, 5, {nv})"),
        (dict(chunk=0), "'chunk' must be a positive integer"),
    ]
    for change, message in cases:
        args = dict(q0=q0, v0=v0, **kw)
        args.update(change)
        with pytest.raises(ValueError) as e:
            td.rollout(model, args.pop("q0"), args.pop("v0"), **args)
        assert message in str(e.value), (change, str(e.value))
    bad = q0.copy()
    bad[1, 3:7] = 0.0
    with pytest.raises(ValueError, match=r"q0\[1\]"):
        td.rollout(model, bad, v0, **kw)
    tau = np.zeros((3, 5, nv))
    tau[2, 4, 1] = np.inf
    with pytest.raises(ValueError, match=r"tau\[2\].*step 4, joint coordinate 1"):
        td.rollout(model, q0, v0, tau=tau, **kw)


def test_a_python_controller_error_is_raised():
    model = MODELS["arm7 fixed"]
    q0, v0 = initial_states(model, 2, 8)

    def boom(t, q, v):
        if t > 0.004:
            raise KeyError("from the controller")
        return np.zeros(model.nv)

    with pytest.raises(KeyError, match="from the controller"):
        td.rollout(model, q0, v0, steps=STEPS, dt=DT, controller=boom)
    with pytest.raises(ValueError, match=r"controller\(t, q, v\)"):
        td.rollout(model, q0, v0, steps=STEPS, dt=DT, controller=lambda t, q, v: np.zeros(3))


def test_out_arrays_are_written_in_place_and_record_selects(tmp_path):
    model = MODELS["ball_humanoid floating"]
    n, nq, nv = 7, model.nq, model.nv
    q0, v0 = initial_states(model, n, 9)
    ref = td.rollout(model, q0, v0, steps=STEPS, dt=DT, controller="gravity")
    out = {"q": np.full((n, STEPS + 1, nq), 7.0), "v": np.full((n, STEPS + 1, nv), 7.0), "tau": np.full((n, STEPS, nv), 7.0)}
    ids = {k: id(a) for k, a in out.items()}
    r = td.rollout(model, q0, v0, steps=STEPS, dt=DT, controller="gravity", out=out, chunk=2)
    for k in ("q", "v", "tau"):
        assert getattr(r, k) is out[k] and id(out[k]) == ids[k]
        assert_bits(out[k], getattr(ref, k), f"out {k}")
    # only v recorded, into memory maps in a directory, one run per chunk
    r = td.rollout(model, q0, v0, steps=STEPS, dt=DT, controller="gravity", record=("v",), out=tmp_path / "maps", chunk=1)
    assert r.q is None and r.tau is None and isinstance(r.v, np.memmap)
    on_disk = np.load(tmp_path / "maps" / "v.npy")
    assert_bits(on_disk, ref.v, "memory-mapped v")
    assert not (tmp_path / "maps" / "q.npy").exists()
    # a Rollout saved and loaded
    ref.save(tmp_path / "r.npz")
    back = td.Rollout.load(tmp_path / "r.npz")
    assert_bits(back.q, ref.q, "saved q")
    assert list(back.message) == ref.message and (back.status == ref.status).all()


def test_progress_reaches_one_and_chunks_do_not_change_results():
    model = MODELS["arm7 fixed"]
    q0, v0 = initial_states(model, 9, 10)
    seen = []
    a = td.rollout(model, q0, v0, steps=20, dt=DT, controller="gravity", chunk=4, progress=seen.append)
    assert seen == [4 / 9, 8 / 9, 1.0]
    b = td.rollout(model, q0, v0, steps=20, dt=DT, controller="gravity")
    assert_bits(a.q, b.q, "chunked")
    with pytest.raises(ValueError, match=r"take [0-9.]+ GiB, more than 80% of this machine's .* pass out=DIRECTORY"):
        td.rollout(model, np.repeat(q0[:1], 10**6, axis=0), steps=10**5, dt=DT, record=("v",))
    z = td.rollout(model, q0, v0, steps=0, dt=DT)
    assert z.q.shape == (9, 1, 7) and z.tau.shape == (9, 0, 7) and z.ok.all()


def test_the_gil_is_released_while_the_runs_go():
    import threading
    import time

    model = MODELS["mjcf humanoid"]
    q0, v0 = initial_states(model, 8, 11)
    # a Python thread notes the longest time it went without running (a gap ending after the call
    # began); with the GIL held through the call it could not run at all inside it: one gap as
    # long as the call. Released, its gaps are the scheduler's, however loaded the machine.
    stop, start, longest = threading.Event(), [float("inf")], [0.0]

    def spin():
        last = time.perf_counter()
        while not stop.is_set():
            now = time.perf_counter()
            if now > start[0]:
                longest[0] = max(longest[0], now - last)
            last = now

    threads = td.get_num_threads()
    td.set_num_threads(1)  # one core for the runs, one for the spinning thread
    worker = threading.Thread(target=spin)
    worker.start()
    try:
        time.sleep(0.05)
        start[0] = time.perf_counter()
        # one call into Rust (one chunk) of about half a second on an idle machine
        r = td.rollout(model, q0, v0, steps=8000, dt=1e-3, chunk=8, record=())
        wall = time.perf_counter() - start[0]
        time.sleep(0.02)
    finally:
        stop.set()
        worker.join()
        td.set_num_threads(threads)
    assert r.ok.all()
    assert longest[0] < 0.5 * wall, (longest[0], wall)


def test_a_mimic_model_rolls_out_on_its_independent_coordinates():
    """A gripper whose fingers mimic one joint (mimic=True): the runs take the model's
    independent coordinates and equal td.simulate (which goes through the dense solve of the
    reduced M) bit for bit."""
    xml = """<robot name="g"><link name="base"/>
      <link name="palm"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="left"><inertial><origin xyz="0 0.05 0.05"/><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="right"><inertial><origin xyz="0 -0.05 0.05"/><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="wrist" type="continuous"><parent link="base"/><child link="palm"/><axis xyz="1 0 0"/></joint>
      <joint name="left_finger" type="prismatic"><parent link="palm"/><child link="left"/><axis xyz="0 1 0"/>
        <limit lower="0" upper="0.04" effort="10" velocity="1"/></joint>
      <joint name="right_finger" type="prismatic"><parent link="palm"/><child link="right"/><axis xyz="0 1 0"/>
        <limit lower="-0.04" upper="0" effort="10" velocity="1"/><mimic joint="left_finger" multiplier="-1"/></joint>
    </robot>"""
    model = td.Model.from_urdf(xml, mimic=True)
    assert (model.nq, model.nv, model.nv_tree) == (2, 2, 3)
    q0, v0 = np.array([[0.3, 0.01], [-0.2, 0.02], [1.0, 0.0]]), np.array([[0.5, 0.1], [0.0, -0.1], [1.0, 0.0]])
    r = td.rollout(model, q0, v0, steps=50, dt=1e-3, controller="gravity")
    assert r.ok.all() and r.q.shape == (3, 51, 2)
    for i in range(3):
        s = td.simulate(model, q0[i], v0[i], t_span=(0.0, 50e-3), dt=1e-3, controller="gravity")
        assert np.array_equal(r.q[i], s.q) and np.array_equal(r.v[i], s.v)


# a tumbling box's eight corners are redundant contacts: some steps' solve may stop at the sweep
# cap short of the tolerance (simulate warns; the comparison here is bit for bit either way)
@pytest.mark.filterwarnings("ignore:the contact solve did not reach its tolerance")
def test_rollout_with_ground_and_limits_equals_simulate(tmp_path):
    box = td.Model.from_mjcf("""<mujoco><worldbody><body name="b" pos="0 0 1"><freejoint/>
      <geom type="box" size="0.2 0.15 0.1" mass="2"/></body></worldbody></mujoco>""")
    rng = np.random.default_rng(2)
    q0 = np.tile([0, 0, 0.3, 1, 0, 0, 0.0], (5, 1))
    q0[:, 2] += rng.uniform(0, 0.2, 5)
    v0 = rng.uniform(-1, 1, (5, 6))
    ground = td.Ground(friction=0.6)
    r = td.rollout(box, q0, v0, steps=400, dt=1e-3, ground=ground, record=td.rollouts.ALL_RECORDS)
    assert r.ok.all() and r.info["integrator"] == "semi_implicit_euler"
    assert r.contact_forces.shape == (5, 401, 8, 3) and r.max_penetration.shape == (5, 401)
    for i in range(5):
        s = td.simulate(box, q0[i], v0[i], t_span=0.4, dt=1e-3, ground=ground)
        assert_bits(r.q[i], s.q, f"box run {i}: q")
        assert_bits(r.v[i], s.v, f"box run {i}: v")
        for k in td.rollouts.CONTACT_RECORDS:
            assert_bits(getattr(r, k)[i], getattr(s, k), f"box run {i}: {k}")
    # the boxes land: some samples carry forces
    assert (r.contact_normal_force_total[:, -1] > 0).all()
    # the records go through save/load, and a run without a ground cannot record them
    r.save(tmp_path / "boxes.npz")
    back = td.Rollout.load(tmp_path / "boxes.npz")
    for k in td.rollouts.CONTACT_RECORDS:
        assert_bits(getattr(back, k), getattr(r, k), k)
    with pytest.raises(ValueError, match="max_penetration need a ground"):
        td.rollout(box, q0, v0, steps=3, dt=1e-3, record=("q", "max_penetration"))
    arm = MODELS["arm7 fixed"]
    q0, v0 = initial_states(arm, 3, 4)
    r = td.rollout(arm, q0, v0, steps=200, dt=1e-3, joint_limits=True, controller="gravity")
    for i in range(3):
        s = td.simulate(arm, q0[i], v0[i], t_span=0.2, dt=1e-3, joint_limits=True, controller="gravity")
        assert_bits(r.q[i], s.q, f"arm run {i}: q")
        assert_bits(r.tau[i], s.tau[:-1], f"arm run {i}: tau")
    with pytest.raises(ValueError, match="semi_implicit_euler"):
        td.rollout(box, q0[:1, :7] * 0 + [0, 0, 0.3, 1, 0, 0, 0], steps=3, dt=1e-3, integrator="rk4", ground=ground)

