"""The MJCF importer against MuJoCo (the oracle) and Pinocchio's MJCF parser, on every MJCF file of
gymnasium's MuJoCo assets and dm_control's suite; the MuJoCo map; loading and warnings.

The oracle: MuJoCo with constraints, passive forces and actuation disabled, at seeded states:
M (mj_fullM, armature included), gravity (qfrc_bias at v = 0), inverse dynamics (mj_inverse) and
forward dynamics (qacc under qfrc_applied), converted with treedyn.interop.mujoco.MujocoMap; each
within 1e-9 of MuJoCo's, relative to the largest entry (1e-6 for inertia from meshes).
"""

from __future__ import annotations

import glob
import os
import pathlib
import warnings

import mujoco
import numpy as np
import pytest

import treedyn as td
from treedyn.interop.mujoco import MujocoMap

SITE = pathlib.Path(mujoco.__file__).resolve().parent.parent
MODELS = pathlib.Path(__file__).resolve().parent.parent / "models"

# Every MJCF file of the two packages and what treedyn does with it: "oracle" (compared with
# MuJoCo at 1e-9) or ("error", fragment of the message). A file that appears, disappears or
# changes outcome fails test_the_corpus_is_the_listed_files or the oracle test.
CORPUS: dict[str, object] = {
    "dm_control/suite/acrobot.xml": "oracle",
    "dm_control/suite/ball_in_cup.xml": "oracle",
    "dm_control/suite/cartpole.xml": "oracle",
    "dm_control/suite/cheetah.xml": "oracle",
    "dm_control/suite/dog.xml": "oracle (meshes)",
    "dm_control/suite/finger.xml": "oracle",
    "dm_control/suite/fish.xml": "oracle",
    "dm_control/suite/hopper.xml": "oracle",
    "dm_control/suite/humanoid.xml": "oracle",
    "dm_control/suite/humanoid_CMU.xml": "oracle",
    "dm_control/suite/lqr.xml": "oracle",
    "dm_control/suite/manipulator.xml": "oracle",
    "dm_control/suite/pendulum.xml": "oracle",
    "dm_control/suite/point_mass.xml": "oracle",
    "dm_control/suite/quadruped.xml": "oracle",
    "dm_control/suite/reacher.xml": "oracle",
    "dm_control/suite/stacker.xml": "oracle",
    "dm_control/suite/swimmer.xml": "oracle",
    "dm_control/suite/walker.xml": "oracle",
    "gymnasium/envs/mujoco/assets/ant.xml": "oracle",
    "gymnasium/envs/mujoco/assets/half_cheetah.xml": "oracle",
    "gymnasium/envs/mujoco/assets/hopper.xml": "oracle",
    "gymnasium/envs/mujoco/assets/humanoid.xml": "oracle",
    "gymnasium/envs/mujoco/assets/humanoidstandup.xml": "oracle",
    "gymnasium/envs/mujoco/assets/inverted_double_pendulum.xml": "oracle",
    "gymnasium/envs/mujoco/assets/inverted_pendulum.xml": "oracle",
    "gymnasium/envs/mujoco/assets/point.xml": "oracle",
    "gymnasium/envs/mujoco/assets/pusher.xml": "oracle",
    "gymnasium/envs/mujoco/assets/pusher_v5.xml": "oracle",
    "gymnasium/envs/mujoco/assets/reacher.xml": "oracle",
    "gymnasium/envs/mujoco/assets/swimmer.xml": "oracle",
    "gymnasium/envs/mujoco/assets/walker2d.xml": "oracle",
    "gymnasium/envs/mujoco/assets/walker2d_v5.xml": "oracle",
}
ORACLE = [f for f, x in CORPUS.items() if str(x).startswith("oracle")]
RTOL = 1e-9
RTOL_MESH = 1e-6  # inertia from meshes
N_STATES = 4


def _corpus_files() -> list[str]:
    found = glob.glob(str(SITE / "gymnasium/envs/mujoco/assets/*.xml")) + glob.glob(str(SITE / "dm_control/suite/*.xml"))
    return sorted(os.path.relpath(f, SITE) for f in found)


def test_the_corpus_is_the_listed_files():
    assert _corpus_files() == sorted(CORPUS), "the packages' MJCF files changed: update CORPUS"
    for rel in CORPUS:  # every listed file compiles in MuJoCo
        mujoco.MjModel.from_xml_path(str(SITE / rel))


def _load(path: str) -> td.Model:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return td.Model.from_mjcf(path)


def _oracle_model(path: str):
    m = mujoco.MjModel.from_xml_path(path)
    D = mujoco.mjtDisableBit
    m.opt.disableflags |= D.mjDSBL_CONSTRAINT | D.mjDSBL_SPRING | D.mjDSBL_DAMPER | D.mjDSBL_ACTUATION
    return m


def _random_q(model: td.Model, m, rng) -> np.ndarray:
    q = m.qpos0 + 0.4 * rng.normal(size=m.nq)
    for j in range(m.njnt):
        if m.jnt_type[j] in (0, 1):  # free, ball: unit quaternions
            a = m.jnt_qposadr[j] + (3 if m.jnt_type[j] == 0 else 0)
            q[a: a + 4] /= np.linalg.norm(q[a: a + 4])
    return q


def _rel(got, ref) -> float:
    got, ref = np.asarray(got), np.asarray(ref)
    assert got.shape == ref.shape
    return float(np.max(np.abs(got - ref), initial=0.0) / max(float(np.max(np.abs(ref), initial=0.0)), 1e-12))


@pytest.mark.parametrize("rel", ORACLE)
def test_dynamics_agree_with_mujoco(rel):
    path = str(SITE / rel)
    model = _load(path)
    m = _oracle_model(path)
    assert (model.nq, model.nv) == (m.nq, m.nv)
    mmap = MujocoMap(model, m)  # also checks joint names, types and addresses
    # the configuration as written is MuJoCo's qpos0 (ref, free bodies' poses)
    assert np.abs(model.initial_configuration - m.qpos0).max(initial=0.0) < 1e-12
    if m.nv == 0:
        return
    d = mujoco.MjData(m)
    rng = np.random.default_rng(sum(map(ord, rel)))
    worst = {}
    for _ in range(N_STATES):
        q = _random_q(model, m, rng)
        qvel, qacc, qfrc = rng.normal(size=(3, m.nv))
        v = mmap.v_from_mujoco(q, qvel)
        a = mmap.a_from_mujoco(q, qvel, qacc)
        d.qpos[:], d.qvel[:], d.qfrc_applied[:] = q, qvel, 0
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        worst["M"] = max(worst.get("M", 0), _rel(mmap.matrix_to_mujoco(q, model.mass_matrix(q)), M))
        d.qacc[:] = qacc
        mujoco.mj_inverse(m, d)
        worst["inverse"] = max(worst.get("inverse", 0), _rel(mmap.tau_to_mujoco(q, model.rnea(q, v, a)), d.qfrc_inverse))
        d.qvel[:] = 0
        mujoco.mj_forward(m, d)
        g = mmap.tau_to_mujoco(q, model.gravity_forces(q))
        worst["gravity"] = max(worst.get("gravity", 0), _rel(g, d.qfrc_bias) if np.abs(d.qfrc_bias).max() > 0 else np.abs(g).max())
        d.qvel[:], d.qfrc_applied[:] = qvel, qfrc
        mujoco.mj_forward(m, d)
        a_td = model.aba(q, v, mmap.tau_from_mujoco(q, qfrc))
        worst["qacc"] = max(worst.get("qacc", 0), _rel(mmap.a_to_mujoco(q, v, a_td), d.qacc))
    rtol = RTOL_MESH if CORPUS[rel] == "oracle (meshes)" else RTOL
    assert all(e <= rtol for e in worst.values()), f"{rel}: {worst}"


SPRINGS_XML = """<mujoco><worldbody>
  <body name="base" pos="0.1 -0.2 0.8" euler="10 -20 30">
    <joint name="root" type="free" stiffness="3" damping="0.4"/><geom type="box" size="0.2 0.1 0.05" mass="4"/>
    <body name="shoulder" pos="0.2 0 0" quat="0.9 0.1 -0.3 0.2">
      <joint name="ball" type="ball" stiffness="2" damping="0.3"/><geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.04"/>
      <body name="elbow" pos="0.3 0 0">
        <joint name="hinge" type="hinge" axis="0 1 0" stiffness="5" springref="20" damping="0.2"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.25" size="0.03"/>
        <body name="tip" pos="0 0 -0.25"><joint name="slide" type="slide" axis="1 1 0" stiffness="7" springref="0.05"/>
          <geom type="sphere" size="0.05"/></body></body></body></body>
</worldbody></mujoco>"""


@pytest.mark.parametrize("source", ["springs", "gymnasium/envs/mujoco/assets/humanoid.xml"])
def test_joint_springs_and_dampers_agree_with_mujoco(source):
    # MuJoCo's qfrc_passive (springs on free, ball, hinge and slide joints, dampers) against the
    # joint forces of treedyn's joint dynamics, read off one explicit Euler step of length 1:
    # v⁺ = v + M⁻¹(τ_joint − c̃), so τ_joint = rnea(q, v, v⁺ − v)
    if source == "springs":
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the contacts of the geoms
            model = td.Model.from_mjcf(SPRINGS_XML)
        m = mujoco.MjModel.from_xml_string(SPRINGS_XML)
    else:
        model, m = _load(str(SITE / source)), mujoco.MjModel.from_xml_path(str(SITE / source))
    assert np.abs(m.jnt_stiffness).max() > 0 and np.all(m.dof_frictionloss == 0)
    mmap = MujocoMap(model, m)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(11)
    worst = 0.0
    for _ in range(N_STATES):
        q = _random_q(model, m, rng)
        qvel = rng.normal(size=m.nv)
        d.qpos[:], d.qvel[:] = q, qvel
        mujoco.mj_forward(m, d)
        v = mmap.v_from_mujoco(q, qvel)
        _, v_plus = model.step(q, v, np.zeros(model.nv), 1.0, "euler", joint_dynamics=True)
        tau_joint = model.rnea(q, v, v_plus - v)
        worst = max(worst, _rel(mmap.tau_to_mujoco(q, tau_joint), d.qfrc_passive))
        if source == "springs":  # the free and ball joints' springs are part of what is compared
            assert np.abs(d.qfrc_spring[:9]).min() > 1e-3
    assert worst < 1e-9, f"{source}: {worst:.2e}"


def test_files_treedyn_refuses_say_why():
    for rel in (f for f in CORPUS if f not in ORACLE):
        _, fragment = CORPUS[rel]
        with pytest.raises(td.ModelError, match=fragment):
            _load(str(SITE / rel))


def test_frames_and_jacobians_agree_with_mujoco():
    # bodies and sites are frames at MuJoCo's xpos/xquat (site_xpos), Jacobians map by J T
    path = str(SITE / "dm_control/suite/humanoid_CMU.xml")
    model, m = _load(path), _oracle_model(path)
    mmap = MujocoMap(model, m)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(7)
    q = _random_q(model, m, rng)
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    X = model.frame_placements(q)
    names = model.frame_names
    for b in range(1, m.nbody):
        x = X[names.index(m.body(b).name)]
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, d.xquat[b])
        assert np.abs(x[:3, 3] - d.xpos[b]).max() < 1e-12 and np.abs(x[:3, :3] - R.reshape(3, 3)).max() < 1e-12
    for s in range(m.nsite):
        x = X[names.index(m.site(s).name)]
        assert np.abs(x[:3, 3] - d.site_xpos[s]).max() < 1e-12
        assert np.abs(x[:3, :3] - d.site_xmat[s].reshape(3, 3)).max() < 1e-12
    site = m.site(m.nsite - 1).name
    J = mmap.jacobian_to_mujoco(q, model.jacobian(q, site, "local_world_aligned"))
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, d, jacp, jacr, m.nsite - 1)
    assert _rel(J[3:], jacp) < 1e-12 and _rel(J[:3], jacr) < 1e-12
    assert np.abs(mmap.jacobian_from_mujoco(q, J) - model.jacobian(q, site, "local_world_aligned")).max() < 1e-12


def test_the_mujoco_map_round_trips():
    model = _load(str(SITE / "dm_control/suite/humanoid.xml"))
    mmap = MujocoMap(model)
    rng = np.random.default_rng(3)
    q = model.random_configuration(seed=1)
    v, a, tau = rng.normal(size=(3, model.nv))
    assert np.allclose(mmap.v_from_mujoco(q, mmap.v_to_mujoco(q, v)), v, atol=1e-14)
    assert np.allclose(mmap.a_from_mujoco(q, mmap.v_to_mujoco(q, v), mmap.a_to_mujoco(q, v, a)), a, atol=1e-14)
    assert np.allclose(mmap.tau_from_mujoco(q, mmap.tau_to_mujoco(q, tau)), tau, atol=1e-14)
    M = model.mass_matrix(q)
    assert np.allclose(mmap.matrix_from_mujoco(q, mmap.matrix_to_mujoco(q, M)), M, atol=1e-12)
    # the same power: τ·v in both coordinates
    assert np.isclose(mmap.tau_to_mujoco(q, tau) @ mmap.v_to_mujoco(q, v), tau @ v, rtol=1e-13)
    assert (mmap.q_to_mujoco(q) == q).all()
    with pytest.raises(ValueError, match="shape"):
        mmap.v_to_mujoco(q, v[:-1])


def test_the_mujoco_map_refuses_models_that_do_not_line_up():
    model = _load(str(SITE / "dm_control/suite/humanoid.xml"))
    with pytest.raises(ValueError, match="nq="):
        MujocoMap(model, mujoco.MjModel.from_xml_path(str(SITE / "dm_control/suite/walker.xml")))
    with pytest.raises(ValueError, match="planar"):
        MujocoMap(td.load("planar_base"))


# ------------------------------------------------------------------------------------ Pinocchio

# Pinocchio 4.1's buildModelFromMJCF on the same files: "agrees" (M, RNEA and gravity within 1e-9
# of treedyn's, so of MuJoCo's), or what it does instead (checked, so that a change is noticed).
PINOCCHIO = {
    "dm_control/suite/acrobot.xml": "differs",  # masses of the default class' geoms
    "dm_control/suite/dog.xml": "other sizes",
    "dm_control/suite/ball_in_cup.xml": "other sizes",  # one composite joint for the two trees
    "dm_control/suite/cartpole.xml": "differs",
    "dm_control/suite/cheetah.xml": "differs",  # settotalmass ignored
    "dm_control/suite/finger.xml": "other sizes",
    "dm_control/suite/fish.xml": "gravity differs",  # <flag gravity="disable"/> ignored
    "dm_control/suite/hopper.xml": "agrees",
    "dm_control/suite/humanoid.xml": "agrees",
    "dm_control/suite/humanoid_CMU.xml": "agrees",
    "dm_control/suite/lqr.xml": "refused",
    "dm_control/suite/manipulator.xml": "other sizes",
    "dm_control/suite/pendulum.xml": "agrees",
    "dm_control/suite/point_mass.xml": "agrees",
    "dm_control/suite/quadruped.xml": "refused",
    "dm_control/suite/reacher.xml": "agrees",
    "dm_control/suite/stacker.xml": "other sizes",
    "dm_control/suite/swimmer.xml": "differs",
    "dm_control/suite/walker.xml": "agrees",
    "gymnasium/envs/mujoco/assets/ant.xml": "agrees",
    "gymnasium/envs/mujoco/assets/half_cheetah.xml": "differs",  # settotalmass ignored
    "gymnasium/envs/mujoco/assets/hopper.xml": "agrees",
    "gymnasium/envs/mujoco/assets/humanoid.xml": "agrees",
    "gymnasium/envs/mujoco/assets/humanoidstandup.xml": "agrees",
    "gymnasium/envs/mujoco/assets/inverted_double_pendulum.xml": "gravity differs",  # <option gravity> ignored
    "gymnasium/envs/mujoco/assets/inverted_pendulum.xml": "agrees",
    "gymnasium/envs/mujoco/assets/point.xml": "agrees",
    "gymnasium/envs/mujoco/assets/pusher.xml": "other sizes",
    "gymnasium/envs/mujoco/assets/pusher_v5.xml": "other sizes",
    "gymnasium/envs/mujoco/assets/reacher.xml": "other sizes",
    "gymnasium/envs/mujoco/assets/swimmer.xml": "differs",
    "gymnasium/envs/mujoco/assets/walker2d.xml": "agrees",
    "gymnasium/envs/mujoco/assets/walker2d_v5.xml": "agrees",
}


def _pinocchio_outcome(path: str, model: td.Model) -> str:
    pin = pytest.importorskip("pinocchio")
    try:
        pm = pin.buildModelFromMJCF(path)
    except Exception:  # noqa: BLE001 - any refusal counts
        return "refused"
    if (pm.nq, pm.nv) != (model.nq, model.nv):
        return "other sizes"
    # Pinocchio's free flyer: q [x y z qx qy qz qw], v [v; ω]
    qp, vp = np.arange(model.nq), np.arange(model.nv)
    for name, kind in zip(model.joint_names, model.joint_types):
        if kind == "free":
            iq, iv = model.q_index(name), model.v_index(name)
            qp[iq + 3: iq + 7] = [iq + 4, iq + 5, iq + 6, iq + 3]
            vp[iv: iv + 6] = [iv + 3, iv + 4, iv + 5, iv, iv + 1, iv + 2]
    pd = pm.createData()
    rng = np.random.default_rng(11)
    e_m = e_tau = e_g = 0.0
    for _ in range(3):
        q = model.random_configuration(seed=int(rng.integers(1 << 30)))
        v, a = rng.normal(size=(2, model.nv))
        Mp = pin.crba(pm, pd, q[qp])
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        e_m = max(e_m, _rel(model.mass_matrix(q)[np.ix_(vp, vp)], Mp))
        e_tau = max(e_tau, _rel(model.rnea(q, v, a)[vp], pin.rnea(pm, pd, q[qp], v[vp], a[vp])))
        e_g = max(e_g, _rel(model.gravity_forces(q)[vp], pin.computeGeneralizedGravity(pm, pd, q[qp])))
    if max(e_m, e_tau, e_g) <= RTOL:
        return "agrees"
    return "gravity differs" if e_m <= RTOL else "differs"


@pytest.mark.parametrize("rel", sorted(PINOCCHIO))
def test_pinocchio_mjcf_parser_on_the_corpus(rel):
    model = _load(str(SITE / rel))
    assert _pinocchio_outcome(str(SITE / rel), model) == PINOCCHIO[rel]


# --------------------------------------------------------------------------- loading and warnings

SMALL = """<mujoco model="small">
  <worldbody>
    <body name="a" pos="0 0 1">
      <joint name="j" axis="0 1 0" range="-90 90"/>
      <geom type="capsule" fromto="0 0 0 0 0 -0.5" size="0.05"/>
      <site name="tip" pos="0 0 -0.5"/>
    </body>
  </worldbody>
  <equality><joint joint1="j" polycoef="0 1 0 0 0"/></equality>
  <actuator><motor joint="j" gear="2" armature="0.1"/></actuator>
</mujoco>"""


def test_strings_paths_and_load_agree(tmp_path):
    with pytest.warns(UserWarning) as rec:
        a = td.Model.from_mjcf(SMALL)
    messages = [str(w.message) for w in rec]
    assert any("loaded as independent joints" in w and "<string>:9" in w for w in messages), messages
    assert any("not loaded" in w and "1 actuator" in w and "collision geom" not in w for w in messages), messages
    f = tmp_path / "small.xml"
    f.write_text(SMALL)
    with pytest.warns(UserWarning):
        b = td.Model.from_mjcf(f)
        c = td.load(str(f))
        d = td.load(SMALL)
    for m in (b, c, d):
        assert m.source_format == "mjcf" and m.joint_names == ["j"] and np.allclose(m.armature, a.armature)
    assert b.source_path == str(f) and a.source_path is None and a.source_xml == SMALL
    assert a.urdf_xml is None and td.xml_format(SMALL) == "mjcf"
    assert np.allclose(a.armature, [0.1 * 4]) and np.allclose(a.upper_position_limit, [np.pi / 2])
    assert "tip" in a.frame_names and "a" in a.frame_names and "world" in a.frame_names
    with pytest.raises(ValueError, match="floating_base applies to URDF only"):
        td.load(str(f), floating_base=True)
    with pytest.warns(UserWarning):
        g = td.load(str(f), gravity=[0, 0, -1.62])
    assert np.allclose(g.gravity, [0, 0, -1.62])


def test_strict_refuses_what_the_default_warns_about():
    with pytest.raises(td.ModelError, match=r"<string>:9: <joint>: .*loaded as independent joints.*\(refused: strict\)"):
        td.Model.from_mjcf(SMALL, strict=True)
    clean = """<mujoco><worldbody><body><joint/><geom size="0.1" contype="0" conaffinity="0"/></body></worldbody></mujoco>"""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert td.Model.from_mjcf(clean, strict=True).nv == 1


def test_errors_name_the_file_line_and_element(tmp_path):
    bad = tmp_path / "bad.xml"
    bad.write_text('<mujoco>\n<worldbody>\n<body>\n<joint type="ball" range="10 20" limited="true"/>\n<geom size="1"/>\n</body>\n</worldbody>\n</mujoco>\n')
    with pytest.raises(td.ModelError, match=r"bad.xml:4: <joint>: range\[0\] of a ball joint must be 0"):
        td.Model.from_mjcf(str(bad))
    with pytest.raises(td.ModelError, match="expected <mujoco>"):
        td.Model.from_mjcf('<robot name="r"><link name="a"/></robot>')


OUR_FILES = [MODELS / "humanoid.xml", MODELS.parent / "fuzz/seeds/mjcf/classes_replicate.xml",
             MODELS.parent / "fuzz/seeds/mjcf/ball_joints.xml"]


@pytest.mark.parametrize("path", OUR_FILES, ids=lambda p: p.name)
def test_our_mjcf_files_agree_with_mujoco(path):
    # the bundled humanoid (multi-joint hips and shoulders, ref, childclass, actuator armature) and
    # the fuzz seed (radian, zyx, frame, replicate, xyaxes, zaxis, axisangle, fullinertia, shell
    # box, boundmass, balanceinertia, inertiafromgeom true, slide ref, a loose free body)
    path = str(path)
    model, m = _load(path), _oracle_model(path)
    mmap = MujocoMap(model, m)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(5)
    for _ in range(N_STATES):
        q = _random_q(model, m, rng)
        qvel, qacc = rng.normal(size=(2, m.nv))
        d.qpos[:], d.qvel[:] = q, qvel
        mujoco.mj_forward(m, d)
        M = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, M)
        assert _rel(mmap.matrix_to_mujoco(q, model.mass_matrix(q)), M) < RTOL
        d.qacc[:] = qacc
        mujoco.mj_inverse(m, d)
        tau = model.rnea(q, mmap.v_from_mujoco(q, qvel), mmap.a_from_mujoco(q, qvel, qacc))
        assert _rel(mmap.tau_to_mujoco(q, tau), d.qfrc_inverse) < RTOL
    if path.endswith("humanoid.xml"):
        assert np.allclose(model.stiffness[model.v_index("left_knee")], 2.0)
        assert np.isclose(model.armature[model.v_index("left_knee")], 0.01 + 1e-4 * 40**2)


def test_aligned_free_body_collision_geoms_sit_where_mujoco_has_them():
    """A free body with ``align="true"`` takes its inertial frame as its frame: its collision
    geoms are re-expressed in it, so at the initial configuration the box's contact corners are
    MuJoCo's (geom_xpos + geom_xmat · (±size) at qpos0), and the same as without alignment."""
    xml = """<mujoco><worldbody><body name="b" pos="0.1 -0.2 0.5" euler="10 20 30">
      <freejoint align="{align}"/>
      <geom name="big" type="box" size="0.2 0.1 0.05" pos="0.3 0 0" euler="0 0 25" mass="3"/>
      <geom name="small" type="sphere" size="0.04" pos="-0.1 0.2 0.05" mass="1"/>
    </body></worldbody></mujoco>"""
    corners = {}
    for align in ("true", "false"):
        text = xml.replace("{align}", align)
        model = td.Model.from_mjcf(text)
        q0 = np.asarray(model.initial_configuration)
        frames = np.asarray(model.frame_placements(q0))
        names = list(model.frame_names)
        world = frames[names.index("b")]
        pts = np.array([world[:3, :3] @ p + world[:3, 3] for body, p, r in model.contact_candidates if r == 0.0])
        corners[align] = pts
        mj = mujoco.MjModel.from_xml_string(text)
        d = mujoco.MjData(mj)
        mujoco.mj_kinematics(mj, d)
        g = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_GEOM, "big")
        xm = d.geom_xmat[g].reshape(3, 3)
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        want = d.geom_xpos[g] + (signs * mj.geom_size[g]) @ xm.T
        assert len(pts) == 8
        dist = np.linalg.norm(pts[:, None, :] - want[None, :, :], axis=2)
        assert dist.min(axis=1).max() < 1e-9, (align, dist.min(axis=1))
    np.testing.assert_allclose(corners["true"], corners["false"], atol=1e-9)


def test_aligned_free_bodies_take_mujocos_frame():
    """A free body aligned to its inertial frame takes MuJoCo's principal axes (its body_iquat,
    from mju_eig3's Jacobi): treedyn's initial configuration is MuJoCo's qpos0 (the quaternion up
    to sign) on seeded random bodies of two to four geoms, and the MuJoCo map maps them; a MuJoCo
    model whose qpos0 is not treedyn's initial configuration (the body moved) is refused, naming
    the joint."""
    rng = np.random.default_rng(21)
    # first the body whose axes this reader's earlier Jacobi signed otherwise (a half turn about x)
    fixed = ('<geom type="box" size="0.2 0.1 0.05" pos="0.3 0 0" euler="0 0 25" mass="3"/>'
             '<geom type="sphere" size="0.04" pos="-0.1 0.2 0.05" mass="1"/>')
    for case in range(13):
        geoms = [] if case else [fixed]
        for g in range(int(rng.integers(2, 5)) if case else 0):
            kind = ["box", "sphere", "capsule", "ellipsoid"][int(rng.integers(4))]
            size = {"box": 3, "sphere": 1, "capsule": 2, "ellipsoid": 3}[kind]
            geoms.append(f'<geom type="{kind}" size="{" ".join(f"{x:.3f}" for x in rng.uniform(0.02, 0.2, size))}" '
                         f'pos="{" ".join(f"{x:.3f}" for x in rng.uniform(-0.3, 0.3, 3))}" '
                         f'euler="{" ".join(f"{x:.1f}" for x in rng.uniform(-90, 90, 3))}" mass="{rng.uniform(0.2, 3):.3f}"/>')
        euler = " ".join(f"{x:.1f}" for x in rng.uniform(-90, 90, 3)) if case else "10 20 30"
        xml = (f'<mujoco><worldbody><body name="b" pos="0.1 -0.2 0.5" euler="{euler}">'
               f'<freejoint name="root" align="true"/>{"".join(geoms)}</body></worldbody></mujoco>')
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = td.Model.from_mjcf(xml)
        mj = mujoco.MjModel.from_xml_string(xml)
        q_td, q_mj = np.asarray(model.initial_configuration), np.asarray(mj.qpos0)
        np.testing.assert_allclose(q_td[:3], q_mj[:3], atol=1e-12, err_msg=str(case))
        turn = min(np.abs(q_td[3:] - q_mj[3:]).max(), np.abs(q_td[3:] + q_mj[3:]).max())
        assert turn < 1e-9, (case, q_td[3:], q_mj[3:])
        MujocoMap(model, mj)
    moved = mujoco.MjModel.from_xml_string(xml.replace('pos="0.1 -0.2 0.5"', 'pos="0.1 -0.2 0.6"', 1))
    with pytest.raises(ValueError, match="free joint 'root'.*qpos0"):
        MujocoMap(model, moved)
