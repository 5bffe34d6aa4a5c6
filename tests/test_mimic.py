"""Mimic joints (``mimic=True``): the Python API, real files against Pinocchio 4.1's
``buildModelFromUrdf(..., mimic=True)`` (itself first checked against the reduction
``Gᵀ M_full G`` of its own independent-joint model), an MJCF with equality joint couplings
against the same model written as URDF with ``<mimic>``, MuJoCo's soft equality constraints
loosely, and batched calls equal to single ones."""

from __future__ import annotations

import os
import re
import warnings

import numpy as np
import pytest

import treedyn as td

RTOL = 1e-10


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b), initial=0.0) / max(1.0, float(np.max(np.abs(b), initial=0.0))))


def _quiet(f, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return f(*args, **kw)


GRIPPER = """<robot name="gripper">
  <link name="palm"><inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="left"><inertial><origin xyz="0.02 0 0.05"/><mass value="0.1"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="right"><inertial><origin xyz="-0.02 0 0.05"/><mass value="0.1"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tip"><inertial><origin xyz="0 0 0.02"/><mass value="0.05"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="wrist" type="revolute"><parent link="palm"/><child link="left"/><axis xyz="0 0 1"/><origin xyz="0 0.1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="2"/></joint>
  <joint name="finger" type="prismatic"><parent link="palm"/><child link="right"/><axis xyz="1 0 0"/>
    <limit lower="-0.04" upper="0.04" effort="10" velocity="0.1"/><mimic joint="wrist" multiplier="-0.02" offset="0.01"/></joint>
  <joint name="tip_joint" type="revolute"><parent link="right"/><child link="tip"/><axis xyz="0 1 0"/><origin xyz="0 0 0.1"/>
    <limit lower="-3" upper="3" effort="10" velocity="2"/><mimic joint="finger" multiplier="20" offset="-0.1"/></joint>
</robot>"""


# --------------------------------------------------------------------------- the Python API


def test_mimic_false_keeps_independent_joints_with_a_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        m = td.Model.from_urdf(GRIPPER)
    messages = [str(w.message) for w in caught]
    assert len(messages) == 2 and re.search("joint 'finger' mimics joint 'wrist'.*loaded as an independent joint", messages[0])
    assert "joint 'tip_joint' mimics joint 'finger'" in messages[1], messages
    assert (m.nq, m.nv, m.mimic_joints) == (3, 3, [])
    assert (m.nq_tree, m.nv_tree) == (3, 3)
    assert np.array_equal(m.coupling_matrix, np.eye(3))


def test_mimic_true_keeps_the_independent_coordinates():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m = td.Model.from_urdf(GRIPPER, mimic=True)
    # tip_joint mimics finger, which mimics wrist: both resolve to wrist
    # tip = 20 (−0.02 wrist + 0.01) − 0.1 = −0.4 wrist + 0.1
    assert (m.nq, m.nv, m.nq_tree, m.nv_tree) == (1, 1, 3, 3)
    names = [(j, p) for j, p, _, _ in m.mimic_joints]
    assert names == [("finger", "wrist"), ("tip_joint", "wrist")]
    (_, _, m1, o1), (_, _, m2, o2) = m.mimic_joints
    assert (m1, o1) == (-0.02, 0.01) and abs(m2 + 0.4) < 1e-15 and abs(o2 - 0.1) < 1e-15
    assert np.allclose(m.coupling_matrix, [[1.0], [-0.02], [-0.4]], rtol=0, atol=1e-15)
    assert np.allclose(m.tree_configuration([0.5]), [0.5, -0.02 * 0.5 + 0.01, -0.4 * 0.5 + 0.1], rtol=0, atol=1e-15)
    assert m.q_index("wrist") == 0 and m.joint_dims("wrist") == (1, 1) and m.joint_dims("finger") == (0, 0)
    for f in (m.q_index, m.v_index):
        with pytest.raises(ValueError, match="'tip_joint' is a mimic joint: it has no coordinate in [qv], it copies joint 'wrist'"):
            f("tip_joint")
    # the wrist's limits [−2, 2] narrowed by the finger's ([−0.04, 0.04] at −0.02 wrist + 0.01:
    # wrist ∈ [−1.5, 2.5]) and the tip's ([−3, 3] at −0.4 wrist + 0.1: wrist ∈ [−7.25, 7.75])
    assert np.allclose([m.lower_position_limit[0], m.upper_position_limit[0]], [-1.5, 2.0], rtol=0, atol=1e-14)
    # the velocity limits: min(2, 0.1 / 0.02, 2 / 0.4)
    assert m.velocity_limit[0] == 2.0 and m.effort_limit[0] == 10.0
    with pytest.raises(ValueError, match=r"argument 'q' has shape \(3,\), expected \(1,\)"):
        m.rnea(np.zeros(3), np.zeros(1), np.zeros(1))


def test_td_load_and_the_tree_against_the_independent_model():
    """rnea, mass_matrix, bias, jacobians and placements of the coupled model are the independent
    model's reduced by G at q_tree = G q + o (G and o read through the API)."""
    m = td.load(GRIPPER, mimic=True)
    free = _quiet(td.load, GRIPPER)
    G = m.coupling_matrix
    rng = np.random.default_rng(0)
    for k in range(4):
        q = m.random_configuration(seed=k)
        v, a = rng.normal(size=(2, m.nv))
        qt, vt, at = m.tree_configuration(q), G @ v, G @ a
        assert _rel(m.rnea(q, v, a), G.T @ free.rnea(qt, vt, at)) < 1e-13
        assert _rel(m.mass_matrix(q), G.T @ free.mass_matrix(qt) @ G) < 1e-13
        assert _rel(m.bias_forces(q, v), G.T @ free.bias_forces(qt, vt)) < 1e-13
        assert _rel(m.coriolis_matrix(q, v), G.T @ free.coriolis_matrix(qt, vt) @ G) < 1e-13
        for f in m.frame_names:
            assert _rel(m.frame_placement(q, f), free.frame_placement(qt, f)) < 1e-14
            assert _rel(m.jacobian(q, f, "world"), free.jacobian(qt, f, "world") @ G) < 1e-13
        assert _rel(m.aba(q, v, m.rnea(q, v, a)), a) < 1e-9
        assert abs(m.kinetic_energy(q, v) - free.kinetic_energy(qt, vt)) < 1e-13


def test_batched_calls_equal_single_calls_bit_for_bit():
    m = td.Model.from_urdf(GRIPPER, mimic=True, floating_base=True)
    Q = np.array([m.random_configuration(seed=k) for k in range(9)])
    rng = np.random.default_rng(1)
    V, A = rng.normal(size=(2, 9, m.nv))
    for name, batched, single in [
        ("rnea", m.rnea(Q, V, A), [m.rnea(q, v, a) for q, v, a in zip(Q, V, A)]),
        ("aba", m.aba(Q, V, A), [m.aba(q, v, a) for q, v, a in zip(Q, V, A)]),
        ("gravity", m.gravity_forces(Q), [m.gravity_forces(q) for q in Q]),
        ("bias", m.bias_forces(Q, V), [m.bias_forces(q, v) for q, v in zip(Q, V)]),
        ("M", m.mass_matrix(Q), [m.mass_matrix(q) for q in Q]),
        ("Minv", m.inverse_mass_matrix(Q), [m.inverse_mass_matrix(q) for q in Q]),
        ("tree q", m.tree_configuration(Q), [m.tree_configuration(q) for q in Q]),
    ]:
        assert np.array_equal(batched, np.array(single)), name


def test_simulate_and_linearize_on_the_independent_coordinates():
    m = td.Model.from_urdf(GRIPPER, mimic=True)
    traj = td.simulate(m, np.array([0.3]), np.array([0.0]), t_span=(0.0, 0.5), dt=1e-3, integrator="rk4")
    assert traj.q.shape[1] == 1 and traj.energy_drift() < 1e-8
    A, B = td.linearize_step(m, np.array([0.3]), np.array([0.1]), np.array([0.0]), 1e-3, "rk4")
    assert A.shape == (2, 2) and B.shape == (2, 1)


# --------------------------------------------------------------------------- Pinocchio 4.1

pin = pytest.importorskip("pinocchio")
from treedyn.interop.pinocchio import PinocchioMap  # noqa: E402


def _robots_dir() -> str:
    from conftest import robots_dir

    d = robots_dir()
    if d is None:
        pytest.skip("example-robot-data is not installed")
    return d


def _pybullet(rel: str) -> str:
    pybullet_data = pytest.importorskip("pybullet_data")
    return os.path.join(pybullet_data.getDataPath(), rel)


def _robot(rel: str):
    return lambda: os.path.join(_robots_dir(), rel)


# (path, floating base, number of mimic joints): every file of pybullet's and example-robot-data's
# with <mimic> that Pinocchio 4.1 builds with mimic=True
REAL = {
    "xarm6_with_gripper": (lambda: _pybullet("xarm/xarm6_with_gripper.urdf"), False, 5),
    "panda": (_robot("panda_description/urdf/panda.urdf"), False, 1),
    "panda (pybullet)": (lambda: _pybullet("franka_panda/panda.urdf"), False, 1),
    "pr2 floating": (_robot("pr2_description/urdf/pr2.urdf"), True, 10),
    "baxter": (_robot("baxter_description/urdf/baxter.urdf"), False, 2),
    "tiago_pro floating": (_robot("tiago_pro_description/robots/tiago_pro.urdf"), True, 10),
}


def _pin_models(path: str, floating: bool):
    """Pinocchio's models of the file: with mimic joints, and with every joint independent."""
    args = (path, pin.JointModelFreeFlyer()) if floating else (path,)
    return pin.buildModelFromUrdf(*args, mimic=True), pin.buildModelFromUrdf(*args)


def _sym(M):
    return np.triu(M) + np.triu(M, 1).T


@pytest.mark.parametrize("name", sorted(REAL))
def test_pinocchio_mimic_models_are_the_reduction_of_their_independent_models(name):
    """Before trusting Pinocchio's mimic=True results: its M, g and rnea equal Gᵀ (·) G of its own
    independent-joint model, with G and o built here from treedyn's coupling."""
    path_of, floating, n_mimic = REAL[name]
    path = path_of()
    pm, pf = _pin_models(path, floating)
    m = _quiet(td.Model.from_urdf, path, floating_base=floating, mimic=True)
    free = _quiet(td.Model.from_urdf, path, floating_base=floating)
    assert len(m.mimic_joints) == n_mimic and pm.nv == m.nv and pf.nv == m.nv_tree
    mmap, fmap = PinocchioMap(m, pm), PinocchioMap(free, pf)
    # G in Pinocchio's orderings: v_full_pin = P_f G P_mᵀ v_pin
    G = m.coupling_matrix[np.ix_(fmap.v_perm, mmap.v_perm)]
    dm, df = pm.createData(), pf.createData()
    rng = np.random.default_rng(2)
    for k in range(3):
        q = m.random_configuration(seed=k)
        v, a = rng.normal(size=(2, m.nv))
        qm, vm, am = mmap.q_to_pin(q), mmap.v_to_pin(v), mmap.v_to_pin(a)
        qf = fmap.q_to_pin(m.tree_configuration(q))
        assert _rel(_sym(pin.crba(pm, dm, qm)), G.T @ _sym(pin.crba(pf, df, qf)) @ G) < RTOL
        assert _rel(pin.rnea(pm, dm, qm, vm, am), G.T @ pin.rnea(pf, df, qf, G @ vm, G @ am)) < RTOL
        assert _rel(pin.computeGeneralizedGravity(pm, dm, qm), G.T @ pin.computeGeneralizedGravity(pf, df, qf)) < RTOL


@pytest.mark.parametrize("name", sorted(REAL))
def test_real_files_agree_with_pinocchio_mimic(name):
    """RNEA (with f_ext), CRBA, gravity, bias, frame placements and Jacobians within 1e-10 of
    Pinocchio 4.1 with mimic=True; ABA against a solve of Pinocchio's M."""
    path_of, floating, _ = REAL[name]
    path = path_of()
    pm, _ = _pin_models(path, floating)
    m = _quiet(td.Model.from_urdf, path, floating_base=floating, mimic=True)
    pmap = PinocchioMap(m, pm)
    assert sorted(pmap.mimic_joints) == sorted(j for j, _, _, _ in m.mimic_joints)
    pd = pm.createData()
    rng = np.random.default_rng(3)
    links = [f for f in m.frame_names if pm.existFrame(f, pin.FrameType.BODY)]
    for k in range(4):
        q = m.random_configuration(seed=10 + k)
        v, a, tau = rng.normal(size=(3, m.nv))
        qp, vp, ap = pmap.q_to_pin(q), pmap.v_to_pin(v), pmap.v_to_pin(a)
        assert _rel(m.rnea(q, v, a), pmap.v_from_pin(pin.rnea(pm, pd, qp, vp, ap))) < RTOL
        wrench = {links[-1]: rng.normal(size=6), links[len(links) // 2]: rng.normal(size=6)}
        ref = pin.rnea(pm, pd, qp, vp, ap, pmap.fext_to_pin(wrench))
        assert _rel(m.rnea(q, v, a, f_ext=wrench), pmap.v_from_pin(ref)) < RTOL
        M_pin = pmap.matrix_from_pin(_sym(pin.crba(pm, pd, qp)))
        M = m.mass_matrix(q)
        assert _rel(M, M_pin) < RTOL
        assert _rel(m.gravity_forces(q), pmap.v_from_pin(pin.computeGeneralizedGravity(pm, pd, qp))) < RTOL
        b = m.bias_forces(q, v)
        assert _rel(b, pmap.v_from_pin(pin.nonLinearEffects(pm, pd, qp, vp))) < RTOL
        # forward dynamics: Pinocchio's ABA refuses mimic models; a solve of its M instead
        assert _rel(m.aba(q, v, tau), np.linalg.solve(M_pin, tau - b)) < 1e-9
        assert _rel(m.inverse_mass_matrix(q), np.linalg.inv(M_pin)) < 1e-8
        pin.framesForwardKinematics(pm, pd, qp)
        pin.computeJointJacobians(pm, pd, qp)
        for f in links:
            fid = pm.getFrameId(f, pin.FrameType.BODY)
            assert _rel(m.frame_placement(q, f), pd.oMf[fid].homogeneous) < RTOL, f
            for ref_td, ref_pin in [("local", pin.LOCAL), ("world", pin.WORLD), ("local_world_aligned", pin.LOCAL_WORLD_ALIGNED)]:
                J_pin = pin.getFrameJacobian(pm, pd, fid, ref_pin)
                assert _rel(m.jacobian(q, f, ref_td), pmap.jacobian_from_pin(J_pin)) < RTOL, (f, ref_td)


@pytest.mark.parametrize("rel, singular", [("talos_data/robots/talos_full_v2.urdf", None), ("romeo_description/urdf/romeo.urdf", "LHand")])
def test_files_pinocchio_refuses_with_mimic_reduce_its_independent_model(rel, singular):
    """Pinocchio 4.1 refuses these with mimic=True ("The parent joint of the mimic joint is not in
    the kinematic tree"); treedyn couples them, and its model equals Gᵀ (·) G of Pinocchio's
    independent-joint model. (Romeo's hand links are massless: M is singular along the hand's
    drive, which forward dynamics names.)"""
    path = os.path.join(_robots_dir(), rel)
    with pytest.raises(ValueError, match="The parent joint of the mimic joint is not in the kinematic tree"):
        pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer(), mimic=True)
    pf = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    m = _quiet(td.Model.from_urdf, path, floating_base=True, mimic=True)
    free = _quiet(td.Model.from_urdf, path, floating_base=True)
    assert m.mimic_joints and m.nv_tree == pf.nv and m.nv < pf.nv
    fmap = PinocchioMap(free, pf)
    G, df = m.coupling_matrix, pf.createData()
    rng = np.random.default_rng(5)
    for k in range(3):
        q = m.random_configuration(seed=k)
        v, a, tau = rng.normal(size=(3, m.nv))
        qf = fmap.q_to_pin(m.tree_configuration(q))
        Mf = fmap.matrix_from_pin(_sym(pin.crba(pf, df, qf)))
        M = m.mass_matrix(q)
        assert _rel(M, G.T @ Mf @ G) < RTOL
        tf = fmap.v_from_pin(pin.rnea(pf, df, qf, fmap.v_to_pin(G @ v), fmap.v_to_pin(G @ a)))
        assert _rel(m.rnea(q, v, a), G.T @ tf) < RTOL
        b = G.T @ fmap.v_from_pin(pin.nonLinearEffects(pf, df, qf, fmap.v_to_pin(G @ v)))
        if singular:
            with pytest.raises(td.SingularInertiaError, match=f"at joint '{singular}'"):
                m.aba(q, v, tau)
        else:
            assert _rel(m.aba(q, v, tau), np.linalg.solve(G.T @ Mf @ G, tau - b)) < 1e-8


def test_pinocchio_map_refuses_a_mimic_mismatch():
    path = _pybullet("xarm/xarm6_with_gripper.urdf")
    pm, pf = _pin_models(path, False)
    free = _quiet(td.Model.from_urdf, path)
    with pytest.raises(ValueError, match="is a mimic joint in Pinocchio .* but independent in treedyn: load the treedyn model with mimic=True"):
        PinocchioMap(free, pm)
    m = _quiet(td.Model.from_urdf, path, mimic=True)
    with pytest.raises(ValueError, match="is a mimic joint in treedyn .* but not in Pinocchio"):
        PinocchioMap(m, pf)


# --------------------------------------------------------------------------- MJCF equality couplings

# two arms and a slider: b follows a (hinges, b has a ref), c (slide on a's body) follows a, d
# follows c (a chain)
MJCF = """<mujoco model="coupled">
  <compiler angle="radian"/>
  <worldbody>
    <body name="A" pos="0 0 1">
      <joint name="a" axis="0 1 0" range="-2 2"/>
      <inertial pos="0.2 0 0" mass="1.5" diaginertia="0.02 0.03 0.04"/>
      <body name="C" pos="0.4 0 0">
        <joint name="c" type="slide" axis="1 0 0"/>
        <inertial pos="0 0.05 0" mass="0.4" diaginertia="0.002 0.003 0.004"/>
      </body>
    </body>
    <body name="B" pos="0 0.5 1">
      <joint name="b" axis="0 1 0" ref="0.3"/>
      <inertial pos="0.1 0 0.1" mass="0.8" diaginertia="0.01 0.012 0.014"/>
      <body name="D" pos="0.3 0 0">
        <joint name="d" axis="1 0 0"/>
        <inertial pos="0 0 0.1" mass="0.2" diaginertia="0.001 0.001 0.001"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="b" joint2="a" polycoef="0.2 -0.5 0 0 0"/>
    <joint joint1="c" joint2="a" polycoef="0.05 0.1 0 0 0"/>
    <joint joint1="d" joint2="c" polycoef="0 4 0 0 0"/>
  </equality>
</mujoco>"""

# the same model as URDF: MuJoCo's q_b − ref_b = 0.2 − 0.5 q_a gives the offset 0.2 + ref_b, and the
# ref folds into b's placement (a rotation of −ref about y)
URDF = """<robot name="coupled">
  <link name="world"/>
  <link name="A"><inertial><origin xyz="0.2 0 0"/><mass value="1.5"/><inertia ixx="0.02" iyy="0.03" izz="0.04" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="C"><inertial><origin xyz="0 0.05 0"/><mass value="0.4"/><inertia ixx="0.002" iyy="0.003" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="B"><inertial><origin xyz="0.1 0 0.1"/><mass value="0.8"/><inertia ixx="0.01" iyy="0.012" izz="0.014" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="D"><inertial><origin xyz="0 0 0.1"/><mass value="0.2"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="a" type="revolute"><parent link="world"/><child link="A"/><origin xyz="0 0 1"/><axis xyz="0 1 0"/><limit lower="-2" upper="2"/></joint>
  <joint name="c" type="prismatic"><parent link="A"/><child link="C"/><origin xyz="0.4 0 0"/><axis xyz="1 0 0"/>
    <mimic joint="a" multiplier="0.1" offset="0.05"/></joint>
  <joint name="b" type="continuous"><parent link="world"/><child link="B"/><origin xyz="0 0.5 1" rpy="0 -0.3 0"/><axis xyz="0 1 0"/>
    <mimic joint="a" multiplier="-0.5" offset="0.5"/></joint>
  <joint name="d" type="continuous"><parent link="B"/><child link="D"/><origin xyz="0.3 0 0"/><axis xyz="1 0 0"/>
    <mimic joint="c" multiplier="4"/></joint>
</robot>"""


def test_mjcf_equality_couplings_equal_the_urdf_mimic_model():
    mj = td.Model.from_mjcf(MJCF, mimic=True)
    ur = _quiet(td.Model.from_urdf, URDF, mimic=True)
    assert (mj.nq, mj.nv, mj.nq_tree) == (1, 1, 4) == (ur.nq, ur.nv, ur.nq_tree)
    # the couplings, chains resolved: d = 4 c = 4 (0.1 a + 0.05)
    want = {"b": ("a", -0.5, 0.5), "c": ("a", 0.1, 0.05), "d": ("a", 0.4, 0.2)}
    for got in (mj.mimic_joints, ur.mimic_joints):
        assert {j: (p, mu, o) for j, p, mu, o in got}.keys() == want.keys()
        for j, p, mu, o in got:
            assert p == want[j][0] and np.allclose([mu, o], want[j][1:], rtol=0, atol=1e-15), (j, mu, o)
    rng = np.random.default_rng(4)
    for k in range(4):
        q = mj.random_configuration(seed=k)
        v, a = rng.normal(size=(2, 1))
        assert _rel(mj.rnea(q, v, a), ur.rnea(q, v, a)) < 1e-13
        assert _rel(mj.mass_matrix(q), ur.mass_matrix(q)) < 1e-13
        assert _rel(mj.aba(q, v, a), ur.aba(q, v, a)) < 1e-12
        for f in ("A", "B", "C", "D"):
            assert _rel(mj.frame_placement(q, f), ur.frame_placement(q, f)) < 1e-14
            assert _rel(mj.jacobian(q, f, "world"), ur.jacobian(q, f, "world")) < 1e-13
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        free = td.Model.from_mjcf(MJCF)
    messages = [str(w.message) for w in caught]
    assert [re.search(r"couples joint '(\w)' to joint '(\w)' .*loaded as independent joints", w).groups() for w in messages] == [
        ("b", "a"), ("c", "a"), ("d", "c")], messages
    assert free.nq == 4


def test_mjcf_nonlinear_polycoef_is_refused_with_its_line():
    xml = MJCF.replace('polycoef="0 4 0 0 0"', 'polycoef="0 4 0.1 0 0"')
    with pytest.raises(td.ModelError, match=r"<string>:24: <joint>: polycoef '0 4 0.1 0 0' is not linear \(c2 = 0.1\)"):
        td.Model.from_mjcf(xml, mimic=True)


def test_mujoco_soft_equalities_agree_loosely():
    """MuJoCo holds the couplings with soft constraints: at the mapped configuration its equality
    residuals vanish (so the offsets, refs included, are MuJoCo's), and its qacc under gravity
    approaches G q̈ of the mimic model as the constraints are made harder (solimp → 1)."""
    mujoco = pytest.importorskip("mujoco")
    from treedyn.interop.mujoco import MujocoMap

    mj = td.Model.from_mjcf(MJCF, mimic=True)
    with pytest.raises(ValueError, match="the treedyn model has mimic joints"):
        MujocoMap(mj)
    q = np.array([0.4])
    want = mj.coupling_matrix @ mj.aba(q, np.zeros(1), np.zeros(1))
    errors = []
    for imp in [None, "0.99 0.99 0.001", "0.9999 0.9999 0.001"]:
        xml = MJCF if imp is None else MJCF.replace("<joint joint1=", f'<joint solimp="{imp}" joint1=')
        m = mujoco.MjModel.from_xml_string(xml)
        d = mujoco.MjData(m)
        d.qpos[:] = mj.tree_configuration(q)
        mujoco.mj_forward(m, d)
        assert np.abs(d.efc_pos[: m.neq]).max() < 1e-12
        errors.append(_rel(d.qacc, want))
    # measured: 0.23 (MuJoCo's defaults), 0.030, 0.00031
    assert errors[0] > errors[1] > errors[2] and errors[0] < 0.5 and errors[2] < 1e-3, errors


def test_constraints_refuse_a_mimic_model_with_a_message():
    m = td.Model.from_urdf(GRIPPER, mimic=True)
    frame = m.frame_names[-1]
    with pytest.raises(ValueError, match="has mimic joints: constrained and impulse dynamics do not take coupled models yet"):
        m.constrained_dynamics(m.neutral(), np.zeros(m.nv), np.zeros(m.nv), [td.Constraint.point(m, frame)])
