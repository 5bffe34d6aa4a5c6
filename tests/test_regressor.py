"""The regressors of the joint torques and energies in the inertial parameters, from Python.

Against Pinocchio 4.1 on example-robot-data robots (fixed and floating, as in test_pinocchio.py):
``inertial_parameters`` against each joint's ``Inertia.toDynamicParameters()``,
``torque_regressor`` against ``computeJointTorqueRegressor`` (rows through
``PinocchioMap.v_perm_inv``: Pinocchio's free-flyer rows are [f; n]; column blocks matched by
joint name), the energy regressors against ``computeKineticEnergyRegressor`` and
``computePotentialEnergyRegressor``, each within 1e-9 relative. Without Pinocchio: Y π = rnea on
the bundled models (ball joints, mimic joints, armature), batches equal single calls, and the errors.
"""

from __future__ import annotations

import numpy as np
import pytest

import treedyn as td

RTOL = 1e-9


def _rel(got, ref) -> float:
    got, ref = np.asarray(got, float), np.asarray(ref, float)
    assert got.shape == ref.shape, (got.shape, ref.shape)
    return float(np.max(np.abs(got - ref), initial=0.0) / max(1.0, float(np.max(np.abs(ref), initial=0.0))))


def _states(model, seed: int, n: int = 3):
    rng = np.random.default_rng(seed)
    for k in range(n):
        yield model.random_configuration(seed=100 * seed + k), rng.normal(size=model.nv), rng.normal(size=model.nv)


# --------------------------------------------------------------------------- without Pinocchio

# two fingers coupled to a wrist (a mimic chain: finger follows wrist, tip follows finger)
COUPLED = """<robot name="coupled">
  <link name="palm"><inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="a"><inertial><origin xyz="0.03 0 0.05"/><mass value="0.2"/><inertia ixx="0.002" iyy="0.001" izz="0.0015" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><origin xyz="-0.02 0.01 0.05"/><mass value="0.1"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="c"><inertial><origin xyz="0 0 0.02"/><mass value="0.05"/><inertia ixx="0.0001" iyy="0.0002" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="wrist" type="revolute"><parent link="palm"/><child link="a"/><axis xyz="0 1 1"/><origin xyz="0 0.1 0" rpy="0.3 0 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="finger" type="prismatic"><parent link="palm"/><child link="b"/><axis xyz="1 0 0"/>
    <limit lower="-0.04" upper="0.04" effort="10" velocity="0.1"/><mimic joint="wrist" multiplier="-0.02" offset="0.01"/></joint>
  <joint name="tip" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 1 0"/><origin xyz="0 0 0.1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/><mimic joint="finger" multiplier="20" offset="-0.1"/></joint>
</robot>"""

MODELS = {
    "arm7": lambda: td.load("arm7"),
    "arm7 floating": lambda: td.load("arm7", floating_base=True),
    "ball_humanoid floating": lambda: td.load("ball_humanoid", floating_base=True),
    "tree": lambda: td.load("tree"),
    "planar_base": lambda: td.load("planar_base"),
    "mimic chain": lambda: td.Model.from_urdf(COUPLED, mimic=True),
}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_torque_regressor_times_parameters_is_rnea(name):
    model = MODELS[name]().with_armature(0.05)
    pi = model.inertial_parameters()
    assert pi.shape == (10 * (model.n_bodies - 1),)
    rng = np.random.default_rng(3)
    pi_random = pi + rng.uniform(-0.2, 0.2, pi.shape)  # a perturbed model (linearity in π)
    other = model.with_inertial_parameters(pi_random)
    np.testing.assert_array_equal(other.inertial_parameters(), pi_random)
    for q, v, a in _states(model, 1):
        Y = model.torque_regressor(q, v, a)
        assert Y.shape == (model.nv, pi.size)
        assert _rel(Y @ pi, model.rnea(q, v, a) - model.armature * a) < 1e-11
        assert _rel(Y @ pi_random, other.rnea(q, v, a) - other.armature * a) < 1e-11
        T = model.kinetic_energy(q, v) - 0.5 * np.sum(model.armature * v * v)
        assert abs(model.kinetic_energy_regressor(q, v) @ pi - T) < 1e-11 * max(1.0, abs(T))


def test_potential_regressor_leaves_out_the_root():
    # a fixed-base model whose root carries mass: row · π = U − U(root alone)
    model = td.load("arm7")
    zero = model.with_inertial_parameters(np.zeros(10 * (model.n_bodies - 1)))
    for q, _, _ in _states(model, 2):
        U = model.potential_energy(q) - zero.potential_energy(q)
        assert abs(model.potential_energy_regressor(q) @ model.inertial_parameters() - U) < 1e-11 * max(1.0, abs(U))


def test_batches_equal_single_calls():
    model = td.load("ball_humanoid", floating_base=True)
    states = list(_states(model, 4, n=5))
    Q, V, A = (np.array([s[k] for s in states]) for k in range(3))
    Y = model.torque_regressor(Q, V, A)
    K, P = model.kinetic_energy_regressor(Q, V), model.potential_energy_regressor(Q)
    n = 10 * (model.n_bodies - 1)
    assert Y.shape == (5, model.nv, n) and K.shape == (5, n) and P.shape == (5, n)
    for i, (q, v, a) in enumerate(states):
        np.testing.assert_array_equal(Y[i], model.torque_regressor(q, v, a))
        np.testing.assert_array_equal(K[i], model.kinetic_energy_regressor(q, v))
        np.testing.assert_array_equal(P[i], model.potential_energy_regressor(q))


def test_errors_name_the_argument():
    model = td.load("arm7")
    z = np.zeros(model.nv)
    with pytest.raises(ValueError, match="'a'"):
        model.torque_regressor(z, z, np.zeros(3))
    with pytest.raises(ValueError, match="pi"):
        model.with_inertial_parameters(np.zeros(5))
    bad = model.inertial_parameters()
    bad[4] = np.nan
    with pytest.raises(ValueError, match="pi"):
        model.with_inertial_parameters(bad)
    with pytest.raises(ValueError, match="'v'"):
        model.kinetic_energy_regressor(z, np.zeros(2))


# --------------------------------------------------------------------------- against Pinocchio 4.1

pin = pytest.importorskip("pinocchio")
from test_pinocchio import BALL_ROBOTS, ROBOTS, _load  # noqa: E402  (the same robots and loader)

PIN_ROBOTS = [r for r in ROBOTS] + list(BALL_ROBOTS)


def _column_blocks(model, pin_model):
    """Index array: treedyn's columns in Pinocchio's column order (blocks matched by joint name)."""
    pin_names = list(pin_model.names)
    cols = np.empty(10 * (model.n_bodies - 1), dtype=np.intp)
    for b, name in enumerate(model.joint_names):
        pid = pin_names.index(name)
        cols[10 * (pid - 1): 10 * pid] = np.arange(10 * b, 10 * b + 10)
    return np.argsort(cols)  # y_td[:, k] = y_pin[:, perm[k]]


@pytest.mark.parametrize("robot", PIN_ROBOTS)
def test_against_pinocchio(robot):
    model, pin_model, pmap = _load(robot)
    data = pin_model.createData()
    perm = _column_blocks(model, pin_model)
    pin_pi = np.concatenate([pin_model.inertias[j].toDynamicParameters() for j in range(1, pin_model.njoints)])
    assert _rel(model.inertial_parameters(), pin_pi[perm]) < RTOL
    for q, v, a in _states(model, 7):
        qp, vp, ap = pmap.q_to_pin(q), pmap.v_to_pin(v), pmap.v_to_pin(a)
        Yp = pin.computeJointTorqueRegressor(pin_model, data, qp, vp, ap)
        assert _rel(model.torque_regressor(q, v, a), Yp[pmap.v_perm_inv][:, perm]) < RTOL
        kp = pin.computeKineticEnergyRegressor(pin_model, data, qp, vp)
        assert _rel(model.kinetic_energy_regressor(q, v), np.ravel(kp)[perm]) < RTOL
        pp = pin.computePotentialEnergyRegressor(pin_model, data, qp)
        assert _rel(model.potential_energy_regressor(q), np.ravel(pp)[perm]) < RTOL
