"""The Python API: shapes, aliases, argument checks and errors (no crash on any input)."""

import pathlib
import threading

import warnings

import numpy as np
import pytest

import treedyn as td

MODELS = pathlib.Path(__file__).resolve().parent.parent / "models"


def test_model_summary(arm):
    assert (arm.nq, arm.nv, arm.n_bodies) == (7, 7, 8)
    assert arm.joint_names == [f"joint{i}" for i in range(1, 8)]
    assert arm.body_names[0] == "base_link"
    assert "tool" in arm.frame_names and "flange" in arm.frame_names
    assert arm.total_mass == pytest.approx(17.3)
    assert arm.q_index("joint3") == 2 and arm.v_index("joint3") == 2
    assert arm.joint_dims("joint3") == (1, 1)
    np.testing.assert_allclose(arm.gravity, [0, 0, -9.81])
    assert np.all(arm.lower_position_limit < arm.upper_position_limit)
    assert arm.damping.shape == (7,) and arm.friction.shape == (7,)
    assert "treedyn_arm7" in repr(arm)


def test_floating_base_dims(floating_arm):
    m = floating_arm
    assert (m.nq, m.nv) == (14, 13)
    assert m.joint_names[0] == "root_joint" and m.joint_types[0] == "floating"
    q = m.neutral()
    np.testing.assert_array_equal(q[:7], [0, 0, 0, 1, 0, 0, 0])
    # a URDF writes no initial state: the configuration as written is the neutral one
    np.testing.assert_array_equal(m.initial_configuration, q)
    q = m.random_configuration(seed=3)
    assert np.linalg.norm(q[3:7]) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_array_equal(q, m.random_configuration(seed=3))


def test_shapes_and_aliases(arm):
    q = arm.random_configuration(seed=1)
    v = np.linspace(-1, 1, 7)
    a = np.linspace(1, -1, 7)
    tau = arm.rnea(q, v, a)
    assert tau.shape == (7,) and tau.dtype == np.float64
    np.testing.assert_array_equal(tau, arm.inverse_dynamics(q, v, a))
    M = arm.mass_matrix(q)
    assert M.shape == (7, 7)
    np.testing.assert_allclose(M, arm.mass_matrix(q, method="rnea"), atol=1e-12)
    np.testing.assert_allclose(tau, M @ a + arm.bias_forces(q, v), atol=1e-10)
    np.testing.assert_allclose(arm.aba(q, v, tau), a, atol=1e-9)
    np.testing.assert_allclose(arm.forward_dynamics(q, v, tau, method="crba"), a, atol=1e-9)
    np.testing.assert_allclose(arm.inverse_mass_matrix(q) @ M, np.eye(7), atol=1e-9)
    assert arm.coriolis_matrix(q, v).shape == (7, 7)
    assert arm.forward_kinematics(q).shape == (8, 4, 4)
    fk = arm.forward_kinematics(q, as_dict=True)
    assert set(fk) == set(arm.body_names)
    assert arm.frame_placements(q).shape == (len(arm.frame_names), 4, 4)
    T = arm.frame_placement(q, "tool")
    np.testing.assert_allclose(T[3], [0, 0, 0, 1])
    for ref in ("local", "world", "local_world_aligned"):
        assert arm.jacobian(q, "tool", ref).shape == (6, 7)
    assert arm.body_jacobian(q, "link7").shape == (6, 7)
    assert arm.center_of_mass(q).shape == (3,)
    assert arm.momentum(q, v).shape == (6,)
    assert arm.kinetic_energy(q, v) == pytest.approx(0.5 * v @ M @ v)
    assert isinstance(arm.potential_energy(q), float)


def test_lists_and_integer_arrays_are_accepted(arm):
    q = [0.1] * 7
    ref = arm.rnea(np.full(7, 0.1), np.zeros(7), np.zeros(7))
    np.testing.assert_array_equal(arm.rnea(q, [0] * 7, np.zeros(7, dtype=int)), ref)
    # non-contiguous views are copied, not misread
    big = np.zeros((7, 2))
    big[:, 0] = 0.1
    np.testing.assert_array_equal(arm.rnea(big[:, 0], np.zeros(7), np.zeros(7)), ref)


def test_external_wrench_dict_and_array_agree(arm):
    q = arm.random_configuration(seed=2)
    v = np.zeros(7)
    a = np.zeros(7)
    w = np.array([0.1, -0.2, 0.3, 1.0, 2.0, -3.0])
    # "tool" is merged into link7's body by fixed joints: the dict form carries the wrench over
    tau_dict = arm.rnea(q, v, a, f_ext={"tool": w})
    T_body = arm.forward_kinematics(q)[7]
    T_tool = arm.frame_placement(q, "tool")
    X = np.linalg.inv(T_body) @ T_tool  # body_M_tool
    R, p = X[:3, :3], X[:3, 3]
    f = R @ w[3:]
    n = R @ w[:3] + np.cross(p, f)
    arr = np.zeros((arm.n_bodies, 6))
    arr[7] = np.concatenate([n, f])
    np.testing.assert_allclose(tau_dict, arm.rnea(q, v, a, f_ext=arr), atol=1e-12)
    # τ = RNEA − Jᵀ F_ext (the lecture's analytical form), J the tool's local Jacobian
    J = arm.jacobian(q, "tool", "local")
    np.testing.assert_allclose(tau_dict, arm.rnea(q, v, a) - J.T @ w, atol=1e-10)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda m, q, v: m.rnea(q[:3], v, v), r"argument 'q' has shape \(3,\), expected \(7,\) or \(n, 7\)"),
        (lambda m, q, v: m.rnea(q, v[:2], v), r"argument 'v' has shape \(2,\), expected \(7,\) or \(n, 7\)"),
        (lambda m, q, v: m.aba(q, v, np.ones(8)), r"argument 'tau' has shape \(8,\), expected \(7,\) or \(n, 7\)"),
        (lambda m, q, v: m.rnea(np.zeros((2, 5)), v, v), r"argument 'q' has shape \(2, 5\), expected \(7,\) or \(n, 7\)"),
        (lambda m, q, v: m.rnea(np.zeros((2, 3, 7)), v, v), r"argument 'q' has shape \(2, 3, 7\)"),
        (lambda m, q, v: m.rnea(np.zeros((2, 7)), np.zeros((3, 7)), v), r"batch sizes differ: 'q' has 2 rows, 'v' has 3"),
        (lambda m, q, v: m.rnea(q, v, "abc"), r"argument 'a'"),
        (lambda m, q, v: m.rnea(q * np.nan, v, v), r"argument 'q' holds a non-finite value .* index 0"),
        (lambda m, q, v: m.aba(q, v, np.r_[v[:6], np.inf]), r"argument 'tau' holds a non-finite value .* index 6"),
        (lambda m, q, v: m.jacobian(q, "nope"), r"no frame \(link\) named 'nope'"),
        (lambda m, q, v: m.jacobian(q, "tool", "global"), r"argument 'reference' is 'global'"),
        (lambda m, q, v: m.mass_matrix(q, method="lu"), r"argument 'method' is 'lu'"),
        (lambda m, q, v: m.q_index("nope"), r"no joint named 'nope'"),
        (lambda m, q, v: m.rnea(q, v, v, f_ext={"tool": [1, 2]}), r"argument 'f_ext\['tool'\]' has shape \(2,\), expected \(6,\)"),
        (lambda m, q, v: m.rnea(q, v, v, f_ext={"nope": np.zeros(6)}), r"no frame \(link\) named 'nope'"),
        (lambda m, q, v: m.rnea(q, v, v, f_ext=np.zeros((3, 6))), r"argument 'f_ext' has shape \(3, 6\), expected \(8, 6\)"),
        (lambda m, q, v: m.rnea(q, v, v, f_ext={"tool": [np.nan] * 6}), r"non-finite"),
        (lambda m, q, v: m.integrate(q, v, float("nan")), r"argument 'dt'"),
    ],
)
def test_bad_arguments_raise_value_errors(arm, call, match):
    q = arm.neutral()
    v = np.zeros(7)
    with pytest.raises(ValueError, match=match):
        call(arm, q, v)


def test_quaternions_must_be_unit_to_within_the_tolerance(floating_arm):
    m = floating_arm
    q = m.random_configuration(seed=1)
    v = np.zeros(m.nv)
    bad = q.copy()
    bad[3:7] = 0.0
    with pytest.raises(ValueError, match=r"quaternion of joint 'root_joint' \(q\[3\.\.7\]\) is zero"):
        m.rnea(bad, v, v)
    scaled = q.copy()
    scaled[3:7] *= 3.0
    for call in (lambda x: m.rnea(x, v, v), m.crba, lambda x: m.aba(x, v, v), m.forward_kinematics):
        with pytest.raises(ValueError, match=r"has norm 3\.0+, not 1 .*normalize\(q\)"):
            call(scaled)
    with pytest.raises(ValueError, match=r"argument 'q0': the quaternion of joint 'root_joint' \(q0\[3\.\.7\]\)"):
        m.difference(scaled, q)
    # rounding (float32 storage, say) is within the tolerance and means the normalised rotation
    rounded = q.copy()
    rounded[3:7] *= 1.0 + 4e-7
    np.testing.assert_allclose(m.rnea(rounded, v, v), m.rnea(q, v, v), atol=1e-12)
    np.testing.assert_allclose(m.rnea(q.astype(np.float32), v, v), m.rnea(q.astype(np.float32).astype(float), v, v))
    # normalize is how to repair one
    np.testing.assert_allclose(m.normalize(scaled), q, atol=1e-15)


def test_inexact_dtypes_are_refused(arm):
    q = arm.neutral()
    v = np.zeros(arm.nv)
    for bad, what in ((q.astype(complex), "complex"), (q > 0, "booleans"), (["x"] * arm.nq, "strings")):
        with pytest.raises(ValueError, match=f"argument 'q' must hold real numbers .*{what}"):
            arm.rnea(bad, v, v)
    np.testing.assert_array_equal(arm.rnea(np.zeros(arm.nq, dtype=np.int32), v, v), arm.rnea(q, v, v))
    # matrices and free-length vectors too
    with pytest.raises(ValueError, match="argument 'f_ext' must hold real numbers .*complex"):
        arm.rnea(q, v, v, f_ext=np.zeros((arm.n_bodies, 6), dtype=complex))
    with pytest.raises(ValueError, match="argument 'gravity' must hold real numbers .*booleans"):
        arm.with_gravity(np.array([True, False, True]))


def test_overflow_is_an_error_not_garbage(floating_arm):
    m = floating_arm
    q = m.neutral()
    huge = np.full(m.nv, 1e200)
    zero = np.zeros(m.nv)
    with pytest.raises(ValueError, match=r"the result 'tau' is not finite .*overflow"):
        m.rnea(q, huge, zero)
    with pytest.raises(ValueError, match=r"the result 'ddq' is not finite .*overflow"):
        m.aba(q, huge, zero)
    with pytest.raises(ValueError, match=r"state 2 of the batch: the result 'ddq' is not finite"):
        vs = np.zeros((40, m.nv))
        vs[2] = huge
        m.aba(np.tile(q, (40, 1)), vs, np.zeros((40, m.nv)))
    with pytest.raises(ValueError, match=r"the result 'kinetic energy' is not finite"):
        m.kinetic_energy(q, huge)
    # a far-away base does not overflow the mass matrix: it is computed in body frames
    far = q.copy()
    far[0] = 1e300
    np.testing.assert_allclose(m.crba(far), m.crba(q), rtol=1e-13, atol=1e-13)


def test_urdf_errors_are_model_errors(tmp_path):
    with pytest.raises(td.ModelError, match="several root links"):
        td.Model.from_urdf('<robot name="x"><link name="a"/><link name="b"/></robot>')
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x">\n<link name="a">\n</robot>\n')
    with pytest.raises(td.ModelError, match=r"bad.urdf:3: malformed XML"):
        td.Model.from_urdf(bad)
    with pytest.raises(td.ModelError, match="cannot read"):
        td.Model.from_urdf(str(tmp_path / "missing.urdf"))
    assert issubclass(td.ModelError, ValueError)


def test_urdf_text_with_a_byte_order_mark_is_read_as_text(tmp_path):
    """A URDF string that starts with a byte-order mark is XML, not a path (as a file with one is)."""
    xml = td.bundled_model_xml("pendulum")
    for text in ("\ufeff" + xml, "\ufeff  \n" + xml.split("?>", 1)[1]):
        assert td.Model.from_urdf(text).nv == 1
    f = tmp_path / "bom.urdf"
    f.write_bytes(b"\xef\xbb\xbf" + xml.encode())
    assert td.Model.from_urdf(f).nv == 1


def test_mimic_joint_warns():
    xml = """<robot name="m"><link name="a"/><link name="b"><inertial><mass value="1"/>
      <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="finger" type="revolute"><parent link="a"/><child link="b"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/><mimic joint="other"/></joint></robot>"""
    with pytest.warns(UserWarning, match="joint 'finger' mimics joint 'other'"):
        m = td.Model.from_urdf(xml)
    assert m.nv == 1


def test_singular_inertia_names_the_joint():
    xml = """<robot name="s"><link name="a"/><link name="b"/>
      <joint name="massless" type="revolute"><parent link="a"/><child link="b"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""
    m = td.Model.from_urdf(xml)
    with pytest.raises(td.SingularInertiaError, match="joint 'massless'"):
        m.aba([0.0], [0.0], [1.0])
    with pytest.raises(td.SingularInertiaError, match="joint 'massless'"):
        m.forward_dynamics([0.0], [0.0], [1.0], method="crba")
    with pytest.raises(td.SingularInertiaError, match="joint 'massless'"):
        m.inverse_mass_matrix([0.0])


def test_configuration_ops_on_the_manifold(floating_arm):
    m = floating_arm
    q0 = m.random_configuration(seed=5)
    q1 = m.random_configuration(seed=6)
    d = m.difference(q0, q1)
    assert d.shape == (m.nv,)
    q1b = m.integrate(q0, d)
    np.testing.assert_allclose(m.difference(q1, q1b), 0.0, atol=1e-9)
    np.testing.assert_allclose(m.difference(q0, m.integrate(q0, d, 0.3)), 0.3 * d, atol=1e-9)


def test_bundled_models_load_by_name():
    for name in td.bundled_model_names():
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            m = td.load(name)
        assert m.nq >= 0
        # only the MJCF humanoid warns: its actuators (a motor adds only armature × gear² to M)
        messages = [str(w.message) for w in caught]
        assert len(messages) == (1 if name == "humanoid" else 0), (name, messages)
        assert all("2 actuators (their armature and damping loaded on their joints, which are the model's actuated coordinates)" in w for w in messages), messages
    with pytest.raises(ValueError, match="no bundled model named 'nope'"):
        td.load("nope")


def test_threads_share_a_model(floating_arm):
    """8 Python threads × 1,000 calls on one Model (mixed algorithms, the shared workspace
    contended) give exactly the serial results."""
    m = floating_arm
    rng = np.random.default_rng(0)
    states = [(m.random_configuration(seed=s), rng.normal(size=m.nv), rng.normal(size=m.nv)) for s in range(250)]
    calls = [
        lambda q, v, a: m.rnea(q, v, a),
        lambda q, v, a: m.aba(q, v, a),
        lambda q, v, a: m.mass_matrix(q),
        lambda q, v, a: m.jacobian(q, "link7", "world"),
    ]

    def work(k):
        return [calls[(i + k) % 4](*states[i % 250]) for i in range(1000)]

    serial = {k: work(k) for k in range(4)}  # thread k's sequence depends on k % 4 only
    out = {}

    def run(k):
        out[k] = work(k)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for k in range(8):
        assert len(out[k]) == 1000
        for a, b in zip(out[k], serial[k % 4]):
            np.testing.assert_array_equal(a, b)


def test_batched_calls_match_single_calls(floating_arm):
    m = floating_arm
    rng = np.random.default_rng(0)
    for n in (1, 5, 100):  # below and above the parallel threshold
        Q = np.array([m.random_configuration(seed=k) for k in range(n)])
        V = rng.uniform(-1, 1, (n, m.nv))
        A = rng.uniform(-1, 1, (n, m.nv))
        cases = [
            (m.rnea(Q, V, A), [m.rnea(q, v, a) for q, v, a in zip(Q, V, A)]),
            (m.aba(Q, V, A), [m.aba(q, v, a) for q, v, a in zip(Q, V, A)]),
            (m.mass_matrix(Q), [m.mass_matrix(q) for q in Q]),
            (m.coriolis_matrix(Q, V), [m.coriolis_matrix(q, v) for q, v in zip(Q, V)]),
            (m.jacobian(Q, "tool", "world"), [m.jacobian(q, "tool", "world") for q in Q]),
            (m.frame_placement(Q, "tool"), [m.frame_placement(q, "tool") for q in Q]),
            (m.forward_kinematics(Q), [m.forward_kinematics(q) for q in Q]),
            (m.kinetic_energy(Q, V), [m.kinetic_energy(q, v) for q, v in zip(Q, V)]),
            (m.integrate(Q, V, 0.1), [m.integrate(q, v, 0.1) for q, v in zip(Q, V)]),
            (m.rnea(Q, np.zeros(m.nv), A), [m.rnea(q, np.zeros(m.nv), a) for q, a in zip(Q, A)]),  # broadcast
        ]
        for batched, singles in cases:
            assert batched.shape == (n,) + np.shape(singles[0])
            np.testing.assert_array_equal(batched, np.array(singles))


def test_out_arrays_are_written_in_place(arm):
    Q = np.array([arm.random_configuration(seed=k) for k in range(64)])
    out = np.empty((64, 7))
    res = arm.rnea(Q, np.zeros(7), np.zeros(7), out=out)
    assert res is out
    np.testing.assert_array_equal(out, arm.gravity_forces(Q))
    single = np.empty(7)
    assert arm.gravity_forces(Q[0], out=single) is single
    with pytest.raises(ValueError, match=r"argument 'out' has shape \[7\], expected \[64, 7\]"):
        arm.rnea(Q, np.zeros(7), np.zeros(7), out=single)
    with pytest.raises(ValueError, match="argument 'out' must be a float64"):
        arm.gravity_forces(Q[0], out=np.empty(7, dtype=np.float32))
    frozen = np.zeros(7)
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="argument 'out' is not writeable"):
        arm.gravity_forces(Q[0], out=frozen)
    assert not frozen.any()
    with pytest.raises(ValueError, match="argument 'out' overlaps an input"):
        arm.gravity_forces(Q[0], out=Q[0])
    with pytest.raises(ValueError, match="argument 'out' must be C-contiguous"):
        arm.gravity_forces(Q[0], out=np.empty(14)[::2])
    unaligned = np.frombuffer(bytearray(8 * 7 + 1), dtype=np.float64, offset=1)
    with pytest.raises(ValueError, match="argument 'out' is not aligned"):
        arm.gravity_forces(Q[0], out=unaligned)


def test_any_float64_layout_reads_the_same(arm):
    """Unaligned, byte-swapped, strided, float32, integer and list inputs give the same result as a
    plain float64 array (copied where they cannot be read in place, never a panic)."""
    q = arm.random_configuration(seed=3)
    v = np.linspace(-1.0, 1.0, 7)
    want = arm.rnea(q, v, v)

    def unaligned(x):
        buf = np.frombuffer(bytearray(x.nbytes + 1), dtype=np.uint8)
        out = buf[1:].view(np.float64)
        out[...] = x
        assert not out.flags.aligned
        return out

    strided = np.empty((7, 2))
    strided[:, 0] = q
    for qq in (unaligned(q), q.astype(">f8"), strided[:, 0], list(q)):
        np.testing.assert_array_equal(arm.rnea(qq, v, v), want)
    np.testing.assert_array_equal(arm.rnea(q, unaligned(v), v), want)
    Q = np.array([q, q])
    np.testing.assert_array_equal(arm.rnea(unaligned(Q.ravel()).reshape(2, 7), v, v), [want, want])
    z = np.zeros(7, dtype=np.int64)
    np.testing.assert_array_equal(arm.rnea(z, z, z.astype(np.float32)), arm.rnea(np.zeros(7), np.zeros(7), np.zeros(7)))


def test_batch_errors_name_the_state(arm):
    Q = np.zeros((50, 7))
    Q[17, 2] = np.nan
    with pytest.raises(ValueError, match=r"state 17 of the batch: argument 'q' holds a non-finite value .* index 2"):
        arm.rnea(Q, np.zeros(7), np.zeros(7))


def test_thread_count_can_be_set():
    from treedyn import _core

    _core.set_num_threads(1)
    assert _core.get_num_threads() == 1
    _core.set_num_threads(0)
    assert _core.get_num_threads() >= 1


def test_log6_inverts_the_exponential_of_a_twist():
    from treedyn import _core

    c, s = np.cos(0.3), np.sin(0.3)
    T = np.array([[c, -s, 0, 1.0], [s, c, 0, 0], [0, 0, 1, 0.5], [0, 0, 0, 1]])
    w = _core.log6(T)
    assert w[:3] == pytest.approx([0, 0, 0.3])
    # the translation of exp([ω; v]) for ω about z: V(ω) v
    V = np.array([[s / 0.3, -(1 - c) / 0.3, 0], [(1 - c) / 0.3, s / 0.3, 0], [0, 0, 1]])
    np.testing.assert_allclose(V @ w[3:], T[:3, 3], atol=1e-12)
    with pytest.raises(ValueError, match=r"argument 'placement' has shape \(3, 3\)"):
        _core.log6(np.eye(3))


def test_results_are_never_shared(arm):
    """A result is reused for a later call only once nothing refers to it: a result, a view of it, a
    buffer export or a weak reference kept by the caller never changes under a later call."""
    import weakref

    q1, q2, q3 = (arm.random_configuration(seed=s) for s in (1, 2, 3))
    want1, want2 = arm.crba(q1).copy(), arm.crba(q2).copy()
    # results kept in variables, across more calls than there are kept arrays
    kept = [arm.crba(q1) for _ in range(20)]
    arm.crba(q2)
    for k in kept:
        np.testing.assert_array_equal(k, want1)
    assert len({id(k) for k in kept}) == len(kept)
    # a view, a memoryview, a weak reference: each keeps its array's values
    view = arm.crba(q1)[2:4]
    mem = memoryview(arm.crba(q1))
    ref = weakref.ref(arm.crba(q1))
    for _ in range(20):
        np.testing.assert_array_equal(arm.crba(q2), want2)
    np.testing.assert_array_equal(view, want1[2:4])
    np.testing.assert_array_equal(np.asarray(mem), want1)
    np.testing.assert_array_equal(ref(), want1)
    # a dropped result reshaped, made read-only or resized by the caller is not handed out again as
    # it is
    a = arm.crba(q1)
    a.shape = (-1,)
    b = arm.crba(q1)
    b.flags.writeable = False
    del a, b
    for _ in range(20):
        m = arm.crba(q3)
        assert m.shape == (7, 7) and m.flags.writeable and m.flags.c_contiguous
    # the loop `x = f(q)` (each result kept until the next call) still gives each call its values
    prev = None
    for q in (q1, q2, q1, q2, q3):
        m = arm.crba(q)
        if prev is not None:
            assert m is not prev
            np.testing.assert_array_equal(prev_want, prev)
        prev, prev_want = m, m.copy()
    # the derivatives' three results are views of one array
    dq, dv, M = arm.rnea_derivatives(q1, q1, q1)
    w = (dq.copy(), dv.copy(), M.copy())
    for _ in range(20):
        arm.rnea_derivatives(q2, q2, q2)
    for x, y in zip((dq, dv, M), w):
        np.testing.assert_array_equal(x, y)
