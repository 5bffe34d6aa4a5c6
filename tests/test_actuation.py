"""Actuated coordinates: Model.actuated and with_actuated, MJCF <actuator>s, and controllers
acting on the actuated coordinates only (a floating robot under gravity compensation falls as a
free body does, by Pinocchio's centre of mass; td.rollout still equals td.simulate bit for bit)."""

import numpy as np
import pinocchio as pin
import pytest

import treedyn as td
from conftest import MODELS

MJCF = """<mujoco model="act"><worldbody>
  <body name="base" pos="0 0 1"><freejoint name="root"/><geom type="box" size="0.2 0.1 0.05" mass="3"/>
    <body name="a" pos="0.2 0 0"><joint name="hip" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="0.5"/>
      <body name="b" pos="0 0 -0.3"><joint name="knee" type="hinge" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.03" mass="0.4"/></body></body></body>
</worldbody>%s</mujoco>"""


def test_defaults_and_with_actuated(arm, floating_arm):
    assert arm.actuated == list(range(7))
    assert floating_arm.actuated == list(range(6, 13))
    names = floating_arm.joint_names
    m = floating_arm.with_actuated([names[3], 6])
    assert m.actuated == [6, 8]
    assert floating_arm.actuated == list(range(6, 13))  # a copy
    assert floating_arm.with_actuated([]).actuated == []
    with pytest.raises(ValueError, match="out of range"):
        floating_arm.with_actuated([13])
    with pytest.raises(ValueError, match="given twice"):
        floating_arm.with_actuated([6, names[1]])
    with pytest.raises(ValueError, match="negative"):
        floating_arm.with_actuated([-1])
    with pytest.raises(ValueError, match="nope"):
        floating_arm.with_actuated(["nope"])


def test_mjcf_actuators_name_the_actuated_joints():
    assert td.Model.from_mjcf(MJCF % "").actuated == [6, 7]
    m = td.Model.from_mjcf(MJCF % '<actuator><motor joint="knee"/></actuator>')
    assert m.actuated == [7]


def test_a_floating_robot_under_gravity_compensation_falls_freely(floating_arm):
    model = floating_arm
    rng = np.random.default_rng(3)
    q0 = np.array(model.neutral())
    q0[7:] = rng.uniform(-1, 1, 7)
    v0 = np.concatenate([rng.uniform(-0.3, 0.3, 6), np.zeros(7)])
    calls = []

    def gravity(t, q, v):  # a callable: masked too
        calls.append(t)
        return model.gravity_forces(q)

    for ctrl in ("gravity", gravity):
        tr = td.simulate(model, q0, v0, t_span=0.2, dt=2.5e-4, controller=ctrl)
        assert np.all(tr.tau[:, :6] == 0.0)
        assert np.any(tr.tau[:, 6:] != 0.0)
        # Pinocchio's centre of mass of each sample: c0 + ċ0 t + g t² / 2
        pm = pin.buildModelFromUrdf(str(MODELS / "arm7.urdf"), pin.JointModelFreeFlyer())
        pd = pm.createData()
        com = []
        for q, v in zip(tr.q[::100], tr.v[::100]):
            pq = np.concatenate([q[:3], q[4:7], q[3:4], q[7:]])  # [x y z qx qy qz qw]
            pv = np.concatenate([v[3:6], v[:3], v[6:]])  # [v; ω]
            pin.centerOfMass(pm, pd, pq, pv)
            com.append((pd.com[0].copy(), pd.vcom[0].copy()))
        c0, vc0 = com[0]
        for (c, _), t in zip(com, tr.t[::100]):
            want = c0 + vc0 * t + 0.5 * np.array([0, 0, -9.81]) * t * t
            assert np.abs(c - want).max() < 1e-7, (t, c - want)
    assert calls


def test_rollout_equals_simulate_with_the_base_unactuated(floating_arm):
    model = floating_arm
    rng = np.random.default_rng(5)
    q0 = np.tile(model.neutral(), (5, 1))
    q0[:, 7:] = rng.uniform(-1, 1, (5, 7))
    v0 = rng.uniform(-0.5, 0.5, (5, model.nv))
    kp, kd = np.full(model.nv, 2.0), np.full(model.nv, 0.2)
    pd = td.controllers.PD(kp=kp, kd=kd, q_target=model.neutral())
    r = td.rollout(model, q0, v0, steps=40, dt=1e-3, controller=pd)
    for i in range(5):
        tr = td.simulate(model, q0[i], v0[i], t_span=0.04, dt=1e-3, controller=pd)
        assert np.array_equal(r.q[i], tr.q)
        assert np.array_equal(r.tau[i], tr.tau[:-1])
    assert np.all(r.tau[:, :, :6] == 0.0)
