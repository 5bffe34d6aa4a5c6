"""Ball (spherical) joints from Python: joint types and coordinates, batched calls (the leading
axis, through the four-lane paths) against single calls, the configuration operations, bad
quaternions named by joint, the URDF warning, the CLI and the self-checks on the bundled
ball_humanoid. (Against Pinocchio: tests/test_pinocchio.py; finite differences of the derivatives:
tests/test_derivatives.py.)"""

from __future__ import annotations

import numpy as np
import pytest

import treedyn as td
from treedyn.cli import main
from treedyn.selfcheck import run_checks


@pytest.fixture(params=[False, True], ids=["fixed", "floating"])
def humanoid(request):
    return td.load("ball_humanoid", floating_base=request.param)


def test_joint_types_and_coordinates(humanoid):
    m = humanoid
    floating = m.joint_types[0] == "floating"
    assert (m.nq, m.nv) == ((43, 34) if floating else (36, 28))
    assert m.joint_types.count("spherical") == 8 and m.joint_types.count("revolute") == 4
    assert m.joint_dims("neck") == (4, 3)
    q = m.neutral()
    iq = m.q_index("neck")
    np.testing.assert_array_equal(q[iq : iq + 4], [1.0, 0.0, 0.0, 0.0])
    assert not m.warnings


def test_batched_calls_equal_single_calls(humanoid):
    m = humanoid
    rng = np.random.default_rng(0)
    frame = "left_foot"
    for n in (1, 5, 100):  # below and above the parallel threshold; 4 lanes and a remainder
        Q = np.array([m.random_configuration(seed=k) for k in range(n)])
        Q2 = np.array([m.random_configuration(seed=1000 + k) for k in range(n)])
        V = rng.uniform(-1, 1, (n, m.nv))
        A = rng.uniform(-1, 1, (n, m.nv))
        cases = [
            (m.rnea(Q, V, A), [m.rnea(q, v, a) for q, v, a in zip(Q, V, A)]),
            (m.aba(Q, V, A), [m.aba(q, v, a) for q, v, a in zip(Q, V, A)]),
            (m.forward_dynamics(Q, V, A, method="crba"), [m.forward_dynamics(q, v, a, method="crba") for q, v, a in zip(Q, V, A)]),
            (m.gravity_forces(Q), [m.gravity_forces(q) for q in Q]),
            (m.bias_forces(Q, V), [m.bias_forces(q, v) for q, v in zip(Q, V)]),
            (m.mass_matrix(Q), [m.mass_matrix(q) for q in Q]),
            (m.inverse_mass_matrix(Q), [m.inverse_mass_matrix(q) for q in Q]),
            (m.coriolis_matrix(Q, V), [m.coriolis_matrix(q, v) for q, v in zip(Q, V)]),
            (m.jacobian(Q, frame, "local_world_aligned"), [m.jacobian(q, frame, "local_world_aligned") for q in Q]),
            (m.frame_placement(Q, frame), [m.frame_placement(q, frame) for q in Q]),
            (m.integrate(Q, V, 0.1), [m.integrate(q, v, 0.1) for q, v in zip(Q, V)]),
            (m.difference(Q, Q2), [m.difference(q, q2) for q, q2 in zip(Q, Q2)]),
            (m.kinetic_energy(Q, V), [m.kinetic_energy(q, v) for q, v in zip(Q, V)]),
        ]
        for batched, singles in cases:
            assert batched.shape == (n,) + np.shape(singles[0])
            np.testing.assert_array_equal(batched, np.array(singles))
        # ABA and RNEA agree (the lanes path inverts the lanes path)
        np.testing.assert_allclose(m.rnea(Q, V, m.aba(Q, V, A)), A, rtol=0, atol=1e-9)


def test_configuration_round_trips_and_normalize():
    m = td.load("ball_humanoid")
    iq = m.q_index("left_ankle")
    for seed in range(5):
        q0, q1 = m.random_configuration(seed=seed), m.random_configuration(seed=seed + 50)
        d = m.difference(q0, q1)
        # q0 ⊕ (q1 ⊖ q0) is q1 as a configuration (a quaternion may come back negated)
        np.testing.assert_allclose(m.difference(q1, m.integrate(q0, d)), 0.0, atol=1e-13)
        assert np.all(np.abs(d[m.v_index("left_ankle") : m.v_index("left_ankle") + 3]) <= np.pi)
        q = m.integrate(q0, np.random.default_rng(seed).normal(size=m.nv), 3.0)
        np.testing.assert_allclose(np.linalg.norm(q[iq : iq + 4]), 1.0, rtol=0, atol=1e-15)
    q = m.neutral()
    q[iq : iq + 4] = [2.0, 0.0, 2.0, 0.0]
    np.testing.assert_allclose(m.normalize(q)[iq : iq + 4], [2**-0.5, 0.0, 2**-0.5, 0.0], rtol=0, atol=2e-16)


def test_a_bad_ball_quaternion_is_an_error_naming_the_joint():
    m = td.load("ball_humanoid")
    iq = m.q_index("right_hip")
    q = m.neutral()
    q[iq : iq + 4] = [0.8, 0.0, 0.0, 0.0]
    with pytest.raises(ValueError, match=rf"the quaternion of joint 'right_hip' \(q\[{iq}\.\.{iq + 4}\]\) has norm 0\.8"):
        m.rnea(q, np.zeros(m.nv), np.zeros(m.nv))
    Q = np.stack([m.neutral()] * 6)
    Q[4] = q
    with pytest.raises(ValueError, match=r"state 4 of the batch: .*quaternion of joint 'right_hip'"):
        m.aba(Q, np.zeros(m.nv), np.zeros(m.nv))
    q[iq : iq + 4] = 0.0
    with pytest.raises(ValueError, match=r"the quaternion of joint 'right_hip' .* is zero"):
        m.normalize(q)


def test_spherical_axis_and_limits_are_ignored_with_a_warning():
    urdf = """<robot name="r"><link name="a"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <link name="b"><inertial><origin xyz="0 0 -0.5"/><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="ball" type="spherical"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="3"/></joint></robot>"""
    with pytest.warns(UserWarning, match=r"joint 'ball' \(spherical\): <axis> and <limit> lower/upper/twist ignored"):
        m = td.Model.from_urdf(urdf)
    assert m.joint_types == ["spherical"] and (m.nq, m.nv) == (4, 3)
    assert np.all(np.isinf(m.lower_position_limit)) and np.all(m.effort_limit == 5.0)


def test_self_checks_pass(humanoid):
    checks = run_checks(humanoid, states=3)
    assert all(c.passed for c in checks), [(c.name, c.residual) for c in checks if not c.passed]


def test_cli_info_check_and_simulate(capsys, tmp_path):
    assert main(["info", "ball_humanoid"]) == 0
    out = capsys.readouterr().out
    assert "nq, nv     36, 28" in out and "spherical" in out and "effort 300 vel 6 (each)" in out
    assert main(["check", "ball_humanoid", "--floating-base", "--states", "2"]) == 0
    out = capsys.readouterr().out
    assert "0 failed" in out and "(left_ankle: spherical, 1 kg)" in out
    npz = tmp_path / "run.npz"
    v0 = ",".join(["0.5"] * 28)
    assert main(["simulate", "ball_humanoid", "--duration", "0.3", "--v0", v0, "--out", str(npz), "--no-progress"]) == 0
    out = capsys.readouterr().out
    drift = float(out.split("relative energy drift ")[1].split()[0])
    assert "samples 301" in out and drift < 1e-9
    data = np.load(npz)
    m = td.load("ball_humanoid")
    for k in (m.q_index("waist"), m.q_index("right_ankle")):
        np.testing.assert_allclose(np.linalg.norm(data["q"][:, k : k + 4], axis=1), 1.0, rtol=0, atol=1e-14)
