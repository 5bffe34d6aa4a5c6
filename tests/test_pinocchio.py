"""Oracle tests: treedyn against Pinocchio on robots from example-robot-data, and on models with
ball joints (pybullet's URDF ``spherical``, which Pinocchio's URDF parser refuses: their Pinocchio
models are built by ``treedyn.interop.pinocchio.pinocchio_model_from_urdf``, itself checked
against Pinocchio's parser on the URDFs both read).

Every quantity is compared to a relative tolerance of 1e-9 (1e-10 for the ball-joint models in
``test_ball_joint_models_within_1e_10``):
``max |treedyn - pinocchio| / max(1, max |pinocchio|)``.

Needs the ``pin`` (Pinocchio) and ``example-robot-data`` packages; skipped if Pinocchio is missing.
Set ``TREEDYN_PIN_ERRORS=/some/file.json`` to dump the largest relative error per quantity.
"""

from __future__ import annotations

import functools
import glob
import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

import treedyn as td  # noqa: E402
from treedyn.interop.pinocchio import PinocchioMap, motion_from_pin, motion_to_pin, pinocchio_model_from_urdf  # noqa: E402
from treedyn.models import bundled_model_xml  # noqa: E402

RTOL = 1e-9
N_STATES = 3
# treedyn reference name -> pin.ReferenceFrame member
REFERENCES = {"local": "LOCAL", "world": "WORLD", "local_world_aligned": "LOCAL_WORLD_ALIGNED"}


# --------------------------------------------------------------------------- locating robots


from conftest import robots_dir as _robots_dir  # noqa: E402

ROBOTS_DIR = _robots_dir()

# id -> (path relative to the robots folder, floating base)
ROBOTS = {
    # fixed-base arms
    "panda": ("panda_description/urdf/panda.urdf", False),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", False),
    "kinova": ("kinova_description/robots/kinova.urdf", False),  # continuous joints
    "xarm7": ("xarm_description/urdf/xarm7.urdf", False),
    "z1": ("z1_description/urdf/z1.urdf", False),
    # trees
    "baxter": ("baxter_description/urdf/baxter.urdf", False),  # prismatic grippers
    "tiago_pro": ("tiago_pro_description/robots/tiago_pro.urdf", False),  # continuous + prismatic
    "tiago_dual": ("tiago_description/robots/tiago_dual.urdf", False),
    # floating bases
    "solo12": ("solo_description/robots/solo12.urdf", True),
    "anymal": ("anymal_b_simple_description/robots/anymal.urdf", True),
    "talos_full": ("talos_data/robots/talos_full_v2.urdf", True),
    "g1": ("g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf", True),
    "romeo": ("romeo_description/urdf/romeo.urdf", True),
    "go2": ("go2_description/urdf/go2.urdf", True),
    "kinova_floating": ("kinova_description/robots/kinova.urdf", True),  # free flyer + continuous
    "icub": ("icub_description/robots/icub.urdf", True),  # unaligned revolute axes
    "centauro": ("centauro_description/urdf/centauro.urdf", True),
    "a1": ("a1_description/urdf/a1.urdf", True),
    "double_pendulum_continuous": ("double_pendulum_description/urdf/double_pendulum_continuous.urdf", False),
}


def _random_ball_tree(seed: int, n: int) -> str:
    """A seeded random tree of ``n`` links as URDF: spherical, revolute (aligned and unaligned
    axes), continuous, prismatic and fixed joints, rotated placements, full inertia tensors."""
    rng = np.random.default_rng(seed)
    kinds = ["spherical", "spherical", "revolute", "continuous", "prismatic", "fixed"]
    axes = ["1 0 0", "0 1 0", "0 0 1", None]

    def inertial() -> str:
        m = rng.uniform(0.3, 3.0)
        a, b, c = rng.uniform(0.05, 0.4, 3)
        xyz, rpy = " ".join(map(str, rng.uniform(-0.2, 0.2, 3))), " ".join(map(str, rng.uniform(-1.5, 1.5, 3)))
        return (f'<inertial><origin xyz="{xyz}" rpy="{rpy}"/><mass value="{m}"/><inertia ixx="{m * (b * b + c * c) / 12}" '
                f'iyy="{m * (a * a + c * c) / 12}" izz="{m * (a * a + b * b) / 12}" ixy="0" ixz="0" iyz="0"/></inertial>')

    parts = [f'<robot name="ball_tree_{seed}"><link name="l0">{inertial()}</link>']
    for i in range(1, n):
        kind = kinds[rng.integers(len(kinds))]
        axis = axes[rng.integers(len(axes))] or " ".join(map(str, rng.uniform(-1.0, 1.0, 3)))
        xyz, rpy = " ".join(map(str, rng.uniform(-0.4, 0.4, 3))), " ".join(map(str, rng.uniform(-2.0, 2.0, 3)))
        limit = '<limit lower="-2" upper="2" effort="50" velocity="5"/>' if kind in ("revolute", "prismatic") else ""
        extra = f'<axis xyz="{axis}"/>{limit}' if kind != "spherical" else ""
        parts.append(f'<link name="l{i}">{inertial()}</link><joint name="j{i}" type="{kind}"><parent link="l{rng.integers(i)}"/>'
                     f'<child link="l{i}"/><origin xyz="{xyz}" rpy="{rpy}"/>{extra}</joint>')
    return "".join(parts) + "</robot>"


# id -> (URDF text, floating base): models with ball joints, their Pinocchio models built by
# pinocchio_model_from_urdf
BALL_ROBOTS = {
    "ball_humanoid": (lambda: bundled_model_xml("ball_humanoid"), False),
    "ball_humanoid_floating": (lambda: bundled_model_xml("ball_humanoid"), True),
    "ball_random_tree": (lambda: _random_ball_tree(3, 14), True),
}
ROBOT_IDS = list(ROBOTS) + list(BALL_ROBOTS)


@functools.lru_cache(maxsize=None)
def _load(robot: str):
    """(treedyn model, pinocchio model, PinocchioMap) for a robot id; skips if unavailable."""
    if robot in BALL_ROBOTS:
        xml, floating = BALL_ROBOTS[robot][0](), BALL_ROBOTS[robot][1]
        model = td.Model.from_urdf(xml, floating_base=floating)
        pin_model = pinocchio_model_from_urdf(xml, floating_base=floating)
        return model, pin_model, PinocchioMap(model, pin_model)
    if ROBOTS_DIR is None:
        pytest.skip("example-robot-data not found next to pinocchio")
    rel, floating = ROBOTS[robot]
    matches = glob.glob(os.path.join(ROBOTS_DIR, rel))
    if not matches:
        pytest.skip(f"{rel} is not in this example-robot-data")
    path = matches[0]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # mimic joints: loaded as independent joints (as Pinocchio does)
            model = td.Model.from_urdf(path, floating_base=floating)
    except td.ModelError as e:
        pytest.skip(f"treedyn cannot load {rel}: {e}")
    pin_model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer()) if floating else pin.buildModelFromUrdf(path)
    return model, pin_model, PinocchioMap(model, pin_model)


@pytest.fixture(params=ROBOT_IDS)
def robot(request):
    return _load(request.param)


# --------------------------------------------------------------------------- error bookkeeping

_MAX_ERR: dict[str, float] = {}


@pytest.fixture(scope="module", autouse=True)
def _dump_errors():
    yield
    out = os.environ.get("TREEDYN_PIN_ERRORS")
    if out:
        with open(out, "w") as f:
            json.dump(_MAX_ERR, f, indent=1, sort_keys=True)


def _check(quantity: str, got, ref, rtol: float = RTOL) -> None:
    got = np.asarray(got, dtype=float)
    ref = np.asarray(ref, dtype=float)
    assert got.shape == ref.shape, f"{quantity}: shape {got.shape} != {ref.shape}"
    err = float(np.max(np.abs(got - ref), initial=0.0) / max(1.0, float(np.max(np.abs(ref), initial=0.0))))
    _MAX_ERR[quantity] = max(_MAX_ERR.get(quantity, 0.0), err)
    assert err <= rtol, f"{quantity}: relative error {err:.3e} > {rtol:.0e}"


def _states(model, pmap, seed: int):
    """N_STATES seeded (q, q_pin, v, a, tau) tuples (treedyn v, a, tau)."""
    rng = np.random.default_rng(seed)
    for k in range(N_STATES):
        q = np.asarray(model.random_configuration(seed=1000 * seed + k))
        yield q, pmap.q_to_pin(q), rng.normal(size=model.nv), rng.normal(size=model.nv), rng.normal(size=model.nv)


def _sym_upper(M):
    """Pinocchio fills only the upper triangle of data.M / data.Minv."""
    return np.triu(M) + np.triu(M, 1).T


def _some_frames(model):
    names = list(model.frame_names)
    bodies = list(model.body_names)
    return sorted({names[-1], names[len(names) // 2], bodies[-1]})


# --------------------------------------------------------------------------- dynamics oracles


def test_rnea(robot):
    model, pm, pmap = robot
    pd = pm.createData()
    for q, qp, v, a, _ in _states(model, pmap, 1):
        _check("rnea", model.rnea(q, v, a), pmap.v_from_pin(pin.rnea(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(a))))


def test_crba(robot):
    model, pm, pmap = robot
    pd = pm.createData()
    for q, qp, *_ in _states(model, pmap, 2):
        M_ref = pmap.matrix_from_pin(_sym_upper(pin.crba(pm, pd, qp)))
        _check("crba", model.mass_matrix(q), M_ref)
        _check("mass_matrix_rnea", model.mass_matrix(q, method="rnea"), M_ref)


def test_aba(robot):
    model, pm, pmap = robot
    pd = pm.createData()
    for q, qp, v, _, tau in _states(model, pmap, 3):
        ref = pmap.v_from_pin(pin.aba(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(tau)))
        if not np.all(np.isfinite(ref)):
            # massless subtrees (e.g. romeo's hands): M is singular, Pinocchio returns NaN/inf
            for f in (lambda: model.aba(q, v, tau), lambda: model.forward_dynamics(q, v, tau, method="crba"),
                      lambda: model.inverse_mass_matrix(q)):
                with pytest.raises(td.SingularInertiaError):
                    f()
            continue
        # forward dynamics is as ill-conditioned as M: past 1e-9, allow 1e-4 of the backward-error
        # bound nv·eps·cond(M) (icub reaches cond(M) ~ 1e11 at some states; there both libraries
        # sit far inside the bound but ~1e-8 apart)
        M_pin = pmap.matrix_from_pin(_sym_upper(pin.crba(pm, pd, qp)))
        tol = max(RTOL, 1e-4 * model.nv * np.finfo(float).eps * np.linalg.cond(M_pin))
        _check("aba", model.aba(q, v, tau), ref, tol)
        _check("forward_dynamics_crba", model.forward_dynamics(q, v, tau, method="crba"), ref, tol)
        # M⁻¹: oracle = LAPACK inverse of Pinocchio's M, and Pinocchio's own computeMinverse. On
        # ill-conditioned models (icub, cond(M) ~ 1e9) computeMinverse itself is off by ~1e-9
        # relative (residual |M M⁻¹ - I| ~ 1e-8); there require treedyn's residual to be within the
        # backward-error bound of a stable factorisation, nv·eps·cond(M), and as small as LAPACK's
        # up to a factor 100.
        M = pmap.matrix_from_pin(_sym_upper(pin.crba(pm, pd, qp)))
        Minv = np.asarray(model.inverse_mass_matrix(q))
        _check("inverse_mass_matrix", Minv, np.linalg.inv(M), tol)
        Minv_pin = pmap.matrix_from_pin(_sym_upper(pin.computeMinverse(pm, pd, qp)))
        if np.linalg.cond(M) < 1e8:
            _check("inverse_mass_matrix_pin", Minv, Minv_pin)
        else:
            eye = np.eye(model.nv)
            res = np.max(np.abs(M @ Minv - eye))
            res_lapack = np.max(np.abs(M @ np.linalg.inv(M) - eye))
            assert res <= model.nv * np.finfo(float).eps * np.linalg.cond(M)
            assert res <= 100 * max(res_lapack, np.finfo(float).eps)


def test_gravity_and_nonlinear_effects(robot):
    model, pm, pmap = robot
    pd = pm.createData()
    for q, qp, v, *_ in _states(model, pmap, 4):
        _check("gravity", model.gravity_forces(q), pmap.v_from_pin(pin.computeGeneralizedGravity(pm, pd, qp)))
        _check("nonlinear_effects", model.bias_forces(q, v),
               pmap.v_from_pin(pin.nonLinearEffects(pm, pd, qp, pmap.v_to_pin(v))))


def test_coriolis_matrix(robot):
    model, pm, pmap = robot
    pd = pm.createData()
    for q, qp, v, *_ in _states(model, pmap, 5):
        C_ref = pmap.matrix_from_pin(pin.computeCoriolisMatrix(pm, pd, qp, pmap.v_to_pin(v)))
        _check("coriolis_matrix", model.coriolis_matrix(q, v), C_ref)


def test_rnea_external_wrench_on_link(robot):
    """Wrench [n; f] on a link frame (treedyn dict form) vs Pinocchio's per-joint fext."""
    model, pm, pmap = robot
    pd = pm.createData()
    links = _some_frames(model)
    rng = np.random.default_rng(6)
    for q, qp, v, a, _ in _states(model, pmap, 6):
        wrenches = {name: rng.normal(size=6) for name in links}
        # independent construction from world placements: f_joint = (oMi⁻¹ oMf) · f_link
        pin.framesForwardKinematics(pm, pd, qp)
        fext = [pin.Force.Zero() for _ in range(pm.njoints)]
        for name, w in wrenches.items():
            fid = pm.getFrameId(name, pin.BODY)
            jid = pm.frames[fid].parentJoint
            iMf = pd.oMi[jid].actInv(pd.oMf[fid])
            fext[jid] = fext[jid] + iMf.act(pin.Force(motion_to_pin(w)))
        # the helper builds the same thing from static frame placements
        for f_helper, f_ref in zip(pmap.fext_to_pin(wrenches), fext):
            np.testing.assert_allclose(f_helper.vector, f_ref.vector, rtol=0, atol=1e-12)
        ref = pmap.v_from_pin(pin.rnea(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(a), fext))
        _check("rnea_fext_dict", model.rnea(q, v, a, f_ext=wrenches), ref)


def test_rnea_external_wrench_body_array(robot):
    """(n_bodies, 6) body-frame wrenches: treedyn body k is Pinocchio joint ``joint_names[k-1]``'s frame."""
    model, pm, pmap = robot
    pd = pm.createData()
    rng = np.random.default_rng(7)
    names = list(model.joint_names)
    assert model.n_bodies == len(names) + 1
    for q, qp, v, a, _ in _states(model, pmap, 7):
        W = rng.normal(size=(model.n_bodies, 6))
        W[0] = 0.0  # universe
        fext = [pin.Force.Zero() for _ in range(pm.njoints)]
        for k in range(1, model.n_bodies):
            fext[pm.getJointId(names[k - 1])] = pin.Force(motion_to_pin(W[k]))
        ref = pmap.v_from_pin(pin.rnea(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(a), fext))
        _check("rnea_fext_array", model.rnea(q, v, a, f_ext=W), ref)


# --------------------------------------------------------------------------- derivative oracles


def test_rnea_derivatives(robot):
    """computeRNEADerivatives, with and without external wrenches (tangent-space ∂/∂q in both)."""
    model, pm, pmap = robot
    pd = pm.createData()
    rng = np.random.default_rng(11)
    names = list(model.joint_names)
    for q, qp, v, a, _ in _states(model, pmap, 11):
        dq, dv, M = model.rnea_derivatives(q, v, a)
        ref = pin.computeRNEADerivatives(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(a))
        _check("rnea_derivatives_dq", dq, pmap.matrix_from_pin(ref[0]))
        _check("rnea_derivatives_dv", dv, pmap.matrix_from_pin(ref[1]))
        _check("rnea_derivatives_M", M, pmap.matrix_from_pin(_sym_upper(ref[2])))
        W = rng.normal(size=(model.n_bodies, 6))
        W[0] = 0.0
        fext = [pin.Force.Zero() for _ in range(pm.njoints)]
        for k in range(1, model.n_bodies):
            fext[pm.getJointId(names[k - 1])] = pin.Force(motion_to_pin(W[k]))
        dq, dv, _ = model.rnea_derivatives(q, v, a, f_ext=W)
        ref = pin.computeRNEADerivatives(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(a), fext)
        _check("rnea_derivatives_fext_dq", dq, pmap.matrix_from_pin(ref[0]))
        _check("rnea_derivatives_fext_dv", dv, pmap.matrix_from_pin(ref[1]))


def test_aba_derivatives(robot):
    """computeABADerivatives: ∂q̈/∂q, ∂q̈/∂v and M⁻¹. Past 1e-9, the tolerance follows the
    conditioning as in test_aba, ten times wider: ∂q̈/∂q = −M⁻¹ ∂τ/∂q(q̈) solves with M twice, the
    second time at a q̈ that already carries the first solve's error (icub: cond(M) ~ 1e9 and
    entries ~ 1e7 from its light finger links)."""
    model, pm, pmap = robot
    pd = pm.createData()
    for q, qp, v, _, tau in _states(model, pmap, 12):
        M_pin = pmap.matrix_from_pin(_sym_upper(pin.crba(pm, pd, qp)))
        cond = np.linalg.cond(M_pin)
        if not np.isfinite(cond) or cond > 1e15:
            with pytest.raises(td.SingularInertiaError):
                model.aba_derivatives(q, v, tau)
            continue
        tol = max(RTOL, 1e-3 * model.nv * np.finfo(float).eps * cond)
        dq, dv, Minv = model.aba_derivatives(q, v, tau)
        ref = pin.computeABADerivatives(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(tau))
        _check("aba_derivatives_dq", dq, pmap.matrix_from_pin(ref[0]), tol)
        _check("aba_derivatives_dv", dv, pmap.matrix_from_pin(ref[1]), tol)
        _check("aba_derivatives_Minv", Minv, pmap.matrix_from_pin(_sym_upper(ref[2])), tol)


@pytest.mark.parametrize("reference", list(REFERENCES))
def test_frame_velocity_derivatives(robot, reference):
    """getFrameVelocityDerivatives after computeForwardKinematicsDerivatives.

    LOCAL_WORLD_ALIGNED differs by convention: Pinocchio's is the derivative of the world spatial
    velocity re-expressed at the frame origin held fixed, without the term of the origin's own
    motion; treedyn's is the derivative of the velocity it returns, [ω; ṗ] in world axes
    (tests/test_derivatives.py checks it against finite differences). They differ by
    `−(∂p/∂q_k) × ω` in the linear rows, ∂p/∂q_k being the linear rows of the LWA Jacobian."""
    model, pm, pmap = robot
    pd = pm.createData()
    for q, qp, v, a, _ in _states(model, pmap, 13):
        pin.computeForwardKinematicsDerivatives(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(a))
        for name in _some_frames(model):
            dq, dv = model.frame_velocity_derivatives(q, v, name, reference)
            ref = pin.getFrameVelocityDerivatives(pm, pd, pm.getFrameId(name, pin.BODY), getattr(pin.ReferenceFrame, REFERENCES[reference]))
            ref_dq, ref_dv = pmap.jacobian_from_pin(ref[0]), pmap.jacobian_from_pin(ref[1])
            if reference == "local_world_aligned":
                omega = ref_dv[:3] @ v
                ref_dq = ref_dq.copy()
                ref_dq[3:] -= np.cross(ref_dv[3:].T, omega).T
            _check(f"frame_velocity_derivatives_dq_{reference}", dq, ref_dq)
            _check(f"frame_velocity_derivatives_dv_{reference}", dv, ref_dv)


def test_gravity_derivatives(robot):
    model, pm, pmap = robot
    pd = pm.createData()
    for q, qp, *_ in _states(model, pmap, 14):
        _check("gravity_derivatives", model.gravity_derivatives(q), pmap.matrix_from_pin(pin.computeGeneralizedGravityDerivatives(pm, pd, qp)))


# --------------------------------------------------------------------------- kinematics oracles


def test_frame_placements(robot):
    model, pm, pmap = robot
    pd = pm.createData()
    names = list(model.frame_names)
    fids = [pm.getFrameId(n, pin.BODY) for n in names]
    assert all(f < pm.nframes for f in fids), "a treedyn frame has no Pinocchio BODY frame"
    for q, qp, *_ in _states(model, pmap, 8):
        pin.framesForwardKinematics(pm, pd, qp)
        ref = np.stack([pd.oMf[f].homogeneous for f in fids])
        _check("frame_placements", model.frame_placements(q), ref)
        _check("frame_placement", model.frame_placement(q, names[-1]), ref[-1])


def test_body_placements(robot):
    model, pm, pmap = robot
    pd = pm.createData()
    names = list(model.joint_names)
    for q, qp, *_ in _states(model, pmap, 9):
        pin.forwardKinematics(pm, pd, qp)
        ref = np.stack([np.eye(4)] + [pd.oMi[pm.getJointId(n)].homogeneous for n in names])
        _check("body_placements", model.forward_kinematics(q), ref)


@pytest.mark.parametrize("reference", list(REFERENCES))
def test_frame_jacobians(robot, reference):
    model, pm, pmap = robot
    pd = pm.createData()
    rf = getattr(pin.ReferenceFrame, REFERENCES[reference])
    for q, qp, *_ in _states(model, pmap, 10):
        for name in _some_frames(model):
            fid = pm.getFrameId(name, pin.BODY)
            ref = pmap.jacobian_from_pin(pin.computeFrameJacobian(pm, pd, qp, fid, rf))
            _check(f"jacobian_{reference}", model.jacobian(q, name, reference=reference), ref)


def test_center_of_mass_and_energies(robot):
    """Pinocchio's centerOfMass / computePotentialEnergy skip the links welded to the universe
    (their inertia is pin_model.inertias[0]); treedyn counts every link, so add them back."""
    model, pm, pmap = robot
    pd = pm.createData()
    m0, c0 = pm.inertias[0].mass, np.asarray(pm.inertias[0].lever)
    np.testing.assert_allclose(model.total_mass, m0 + sum(I.mass for I in pm.inertias[1:]), rtol=1e-12)
    for q, qp, v, *_ in _states(model, pmap, 11):
        com_moving = pin.centerOfMass(pm, pd, qp)
        m_moving = pd.mass[0]
        _check("center_of_mass", model.center_of_mass(q), (m_moving * com_moving + m0 * c0) / (m_moving + m0))
        _check("kinetic_energy", model.kinetic_energy(q, v), pin.computeKineticEnergy(pm, pd, qp, pmap.v_to_pin(v)))
        pe_root = -m0 * float(np.dot(pm.gravity.linear, c0))
        _check("potential_energy", model.potential_energy(q), pin.computePotentialEnergy(pm, pd, qp) + pe_root)


# --------------------------------------------------------------------------- the map itself


def test_joint_matching_and_dimensions(robot):
    model, pm, pmap = robot
    assert pmap.nv == pm.nv == model.nv
    assert pmap.pin_nq == pm.nq
    assert sorted(pmap.v_perm.tolist()) == list(range(model.nv))
    for j in pmap.joints:
        assert pm.names[j.pin_id] == j.name
        assert pm.joints[j.pin_id].idx_v == j.pin_iv


def test_q_round_trip(robot):
    model, pm, pmap = robot
    kinds = np.zeros(model.nq, dtype=object)
    for j in pmap.joints:
        kinds[j.td_iq : j.td_iq + j.td_nq] = j.kind
    cont = kinds == "continuous"
    for seed in range(3):
        q = np.asarray(model.random_configuration(seed=seed))
        back = pmap.q_from_pin(pmap.q_to_pin(q))
        np.testing.assert_array_equal(back[~cont], q[~cont])
        # continuous angles come back in (-pi, pi]
        np.testing.assert_allclose(np.angle(np.exp(1j * (back[cont] - q[cont]))), 0.0, atol=1e-12)
        assert np.all(np.abs(back[cont]) <= np.pi)
        # and Pinocchio configurations survive the opposite trip
        qp = pmap.q_to_pin(q)
        np.testing.assert_allclose(pmap.q_to_pin(pmap.q_from_pin(qp)), qp, rtol=0, atol=1e-15)
    # batched input
    Q = np.stack([np.asarray(model.random_configuration(seed=s)) for s in range(4)])
    np.testing.assert_array_equal(pmap.q_to_pin(Q), np.stack([pmap.q_to_pin(x) for x in Q]))


def test_neutral_matches(robot):
    model, pm, pmap = robot
    np.testing.assert_array_equal(pmap.q_to_pin(model.neutral()), pin.neutral(pm))
    np.testing.assert_array_equal(pmap.q_from_pin(pin.neutral(pm)), model.neutral())


def test_v_and_matrix_maps_are_consistent(robot):
    model, pm, pmap = robot
    rng = np.random.default_rng(12)
    v = rng.normal(size=model.nv)
    A = rng.normal(size=(model.nv, model.nv))
    np.testing.assert_array_equal(pmap.v_from_pin(pmap.v_to_pin(v)), v)
    np.testing.assert_array_equal(pmap.matrix_from_pin(pmap.matrix_to_pin(A)), A)
    np.testing.assert_allclose(pmap.matrix_to_pin(A) @ pmap.v_to_pin(v), pmap.v_to_pin(A @ v), atol=1e-12)
    J = rng.normal(size=(6, model.nv))
    np.testing.assert_array_equal(pmap.jacobian_from_pin(pmap.jacobian_to_pin(J)), J)
    np.testing.assert_allclose(pmap.jacobian_to_pin(J) @ pmap.v_to_pin(v), motion_to_pin(J @ v), atol=1e-12)


# --------------------------------------------------------------------------- hand-written models

LINK = '<link name="{n}"><inertial><origin xyz="{c}" rpy="{r}"/><mass value="{m}"/><inertia ixx="{i[0]}" iyy="{i[1]}" izz="{i[2]}" ixy="{i[3]}" ixz="{i[4]}" iyz="{i[5]}"/></inertial></link>'


def _small_urdf(first_type: str, first_axis: str = "0 0 1") -> str:
    """A three-body chain: base --first--> b --revolute y--> c --continuous x--> d."""
    lim = '<limit lower="-2" upper="2" effort="1" velocity="1"/>'
    links = [
        '<link name="base"/>',
        LINK.format(n="b", c="0.1 0.2 0.05", r="0.3 0.2 0.1", m=2, i=(0.1, 0.2, 0.15, 0.01, 0.0, 0.02)),
        LINK.format(n="c", c="0.1 0 0.3", r="0 0 0", m=1, i=(0.05, 0.04, 0.03, 0, 0, 0)),
        LINK.format(n="d", c="0 0.1 0", r="0.5 0 0", m=0.5, i=(0.01, 0.02, 0.02, 0, 0.001, 0)),
        '<link name="tool"/>',
    ]
    joints = [
        f'<joint name="j1" type="{first_type}"><parent link="base"/><child link="b"/>'
        f'<origin xyz="0.5 0.1 0.2" rpy="0.4 0.1 -0.3"/><axis xyz="{first_axis}"/>'
        f'{lim if first_type in ("revolute", "prismatic") else ""}</joint>',
        f'<joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>{lim}</joint>',
        '<joint name="j3" type="continuous"><parent link="c"/><child link="d"/><origin xyz="0 0 0.4" rpy="0 0.2 0"/><axis xyz="1 0 0"/></joint>',
        '<joint name="jt" type="fixed"><parent link="d"/><child link="tool"/><origin xyz="0.1 0.2 0.3" rpy="0.1 0.2 0.3"/></joint>',
    ]
    return '<robot name="small">' + "".join(links + joints) + "</robot>"


@pytest.mark.parametrize("first_type", ["planar", "prismatic", "revolute", "continuous"])
def test_small_chain(first_type):
    urdf = _small_urdf(first_type)
    model = td.Model.from_urdf(urdf)
    pm = pin.buildModelFromXML(urdf)
    pd = pm.createData()
    pmap = PinocchioMap(model, pm)
    for q, qp, v, a, tau in _states(model, pmap, 13):
        np.testing.assert_allclose(pmap.q_from_pin(qp)[:2], q[:2])
        _check("rnea", model.rnea(q, v, a), pmap.v_from_pin(pin.rnea(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(a))))
        _check("aba", model.aba(q, v, tau), pmap.v_from_pin(pin.aba(pm, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(tau))))
        _check("crba", model.mass_matrix(q), pmap.matrix_from_pin(_sym_upper(pin.crba(pm, pd, qp))))
        pin.framesForwardKinematics(pm, pd, qp)
        _check("frame_placement", model.frame_placement(q, "tool"), pd.oMf[pm.getFrameId("tool", pin.BODY)].homogeneous)
        for ref in REFERENCES:
            J = pin.computeFrameJacobian(pm, pd, qp, pm.getFrameId("tool", pin.BODY), getattr(pin.ReferenceFrame, REFERENCES[ref]))
            _check(f"jacobian_{ref}", model.jacobian(q, "tool", reference=ref), pmap.jacobian_from_pin(J))


def test_planar_and_continuous_coordinates():
    model = td.Model.from_urdf(_small_urdf("planar"))
    pmap = PinocchioMap(model, pin.buildModelFromXML(_small_urdf("planar")))
    # td q = (x, y, θ | j2 | j3 angle); pin q = (x, y, cos θ, sin θ | j2 | cos, sin)
    q = np.array([0.3, -0.2, 2.5, 0.7, -3.0])
    np.testing.assert_allclose(pmap.q_to_pin(q), [0.3, -0.2, np.cos(2.5), np.sin(2.5), 0.7, np.cos(-3.0), np.sin(-3.0)])
    np.testing.assert_allclose(pmap.q_from_pin(pmap.q_to_pin(q)), q, atol=1e-15)
    # an angle beyond pi comes back wrapped
    np.testing.assert_allclose(pmap.q_from_pin(pmap.q_to_pin(q + [0, 0, 0, 0, 2 * np.pi]))[-1], -3.0, atol=1e-12)


def test_planar_with_other_normal_is_refused():
    urdf = _small_urdf("planar", first_axis="1 0 0")
    with pytest.raises(NotImplementedError, match="j1"):
        PinocchioMap(td.Model.from_urdf(urdf), pin.buildModelFromXML(urdf))


def test_free_flyer_conventions():
    urdf = _small_urdf("revolute")
    model = td.Model.from_urdf(urdf, floating_base=True)
    pm = pin.buildModelFromXML(urdf, pin.JointModelFreeFlyer())
    pmap = PinocchioMap(model, pm)
    q = np.asarray(model.neutral(), dtype=float)
    q[:7] = [1.0, 2.0, 3.0, 0.5, 0.5, -0.5, 0.5]  # td: x y z qw qx qy qz
    qp = pmap.q_to_pin(q)
    np.testing.assert_array_equal(qp[:7], [1.0, 2.0, 3.0, 0.5, -0.5, 0.5, 0.5])  # pin: x y z qx qy qz qw
    # the quaternion means the same rotation in both libraries
    pd = pm.createData()
    pin.forwardKinematics(pm, pd, qp)
    np.testing.assert_allclose(model.forward_kinematics(q)[1], pd.oMi[1].homogeneous, atol=1e-15)
    v = np.arange(1.0, model.nv + 1)  # td: ω = (1, 2, 3), v = (4, 5, 6)
    np.testing.assert_array_equal(pmap.v_to_pin(v)[:6], [4, 5, 6, 1, 2, 3])
    np.testing.assert_array_equal(motion_to_pin([1, 2, 3, 4, 5, 6]), [4, 5, 6, 1, 2, 3])
    np.testing.assert_array_equal(motion_from_pin(motion_to_pin([1, 2, 3, 4, 5, 6])), [1, 2, 3, 4, 5, 6])


def test_mismatched_models_raise():
    fixed = _small_urdf("revolute")
    with pytest.raises(ValueError, match="root_joint"):
        PinocchioMap(td.Model.from_urdf(fixed), pin.buildModelFromXML(fixed, pin.JointModelFreeFlyer()))
    with pytest.raises(ValueError, match="root_joint"):
        PinocchioMap(td.Model.from_urdf(fixed, floating_base=True), pin.buildModelFromXML(fixed))
    # same names, different joint types
    with pytest.raises(ValueError, match="j1"):
        PinocchioMap(td.Model.from_urdf(_small_urdf("continuous")), pin.buildModelFromXML(_small_urdf("revolute")))
    with pytest.raises(ValueError, match="j1"):
        PinocchioMap(td.Model.from_urdf(_small_urdf("revolute")), pin.buildModelFromXML(_small_urdf("prismatic")))
    pmap = PinocchioMap(td.Model.from_urdf(fixed), pin.buildModelFromXML(fixed))
    with pytest.raises(ValueError):
        pmap.q_to_pin(np.zeros(pmap.nq + 1))
    with pytest.raises(ValueError):
        pmap.matrix_from_pin(np.zeros((pmap.nv, pmap.nv + 1)))
    with pytest.raises(ValueError):
        pmap.jacobian_from_pin(np.zeros((pmap.nv, 6)))
    with pytest.raises(ValueError):
        motion_to_pin(np.zeros(5))


def test_module_does_not_import_pinocchio():
    code = "import sys, treedyn, treedyn.interop.pinocchio; assert 'pinocchio' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)


# --------------------------------------------------------------------------- ball joints


def test_ball_joint_conventions():
    """Pinocchio's JointModelSpherical: q = (qx, qy, qz, qw), v = ω in the child frame, as
    treedyn's (qw, qx, qy, qz) and ω: the same rotation, the velocity unpermuted."""
    model, pm, pmap = _load("ball_humanoid")
    neck = next(j for j in pmap.joints if j.name == "neck")
    assert (neck.kind, neck.td_nq, neck.pin_nq, neck.nv) == ("spherical", 4, 4, 3)
    assert pm.joints[neck.pin_id].shortname() == "JointModelSpherical"
    q = np.asarray(model.neutral(), dtype=float)
    q[neck.td_iq : neck.td_iq + 4] = [0.5, 0.5, -0.5, 0.5]
    qp = pmap.q_to_pin(q)
    np.testing.assert_array_equal(qp[neck.pin_iq : neck.pin_iq + 4], [0.5, -0.5, 0.5, 0.5])
    pd = pm.createData()
    pin.forwardKinematics(pm, pd, qp)
    body = list(model.joint_names).index("neck") + 1
    np.testing.assert_allclose(model.forward_kinematics(q)[body], pd.oMi[pm.getJointId("neck")].homogeneous, atol=1e-15)
    v = np.arange(1.0, model.nv + 1)
    np.testing.assert_array_equal(pmap.v_to_pin(v)[neck.pin_iv : neck.pin_iv + 3], v[neck.td_iv : neck.td_iv + 3])


def test_ball_joint_models_within_1e_10():
    """RNEA, CRBA, ABA, Jacobians, RNEA/ABA derivatives, integrate and difference on the ball-joint
    models against Pinocchio to 1e-10 relative."""
    tol = 1e-10
    for robot in BALL_ROBOTS:
        model, pm, pmap = _load(robot)
        pd = pm.createData()
        frame = model.frame_names[-1]
        fid = pm.getFrameId(frame, pin.BODY)
        for q, qp, v, a, tau in _states(model, pmap, 21):
            vp, ap, tp = pmap.v_to_pin(v), pmap.v_to_pin(a), pmap.v_to_pin(tau)
            _check(f"{robot} rnea", model.rnea(q, v, a), pmap.v_from_pin(pin.rnea(pm, pd, qp, vp, ap)), tol)
            _check(f"{robot} crba", model.mass_matrix(q), pmap.matrix_from_pin(_sym_upper(pin.crba(pm, pd, qp))), tol)
            _check(f"{robot} aba", model.aba(q, v, tau), pmap.v_from_pin(pin.aba(pm, pd, qp, vp, tp)), tol)
            for ref in REFERENCES:
                J = pin.computeFrameJacobian(pm, pd, qp, fid, getattr(pin.ReferenceFrame, REFERENCES[ref]))
                _check(f"{robot} jacobian {ref}", model.jacobian(q, frame, reference=ref), pmap.jacobian_from_pin(J), tol)
            dq, dv, _ = model.rnea_derivatives(q, v, a)
            ref = pin.computeRNEADerivatives(pm, pd, qp, vp, ap)
            _check(f"{robot} rnea_derivatives dq", dq, pmap.matrix_from_pin(ref[0]), tol)
            _check(f"{robot} rnea_derivatives dv", dv, pmap.matrix_from_pin(ref[1]), tol)
            dq, dv, _ = model.aba_derivatives(q, v, tau)
            ref = pin.computeABADerivatives(pm, pd, qp, vp, tp)
            _check(f"{robot} aba_derivatives dq", dq, pmap.matrix_from_pin(ref[0]), tol)
            _check(f"{robot} aba_derivatives dv", dv, pmap.matrix_from_pin(ref[1]), tol)
            # q ⊕ v dt on the same manifold: Pinocchio's integrate lands on treedyn's (as a rotation)
            q1 = model.integrate(q, v, 0.3)
            _check(f"{robot} integrate", pin.difference(pm, pmap.q_to_pin(q1), pin.integrate(pm, qp, 0.3 * vp)), np.zeros(model.nv), tol)
            q2 = model.random_configuration(seed=int(1000 * abs(v[0])))
            _check(f"{robot} difference", model.difference(q, q2), pmap.v_from_pin(pin.difference(pm, qp, pmap.q_to_pin(q2))), tol)


@pytest.mark.parametrize("name", ["arm7", "tree", "planar_base", "panda", "talos_full"])
def test_pinocchio_model_from_urdf_is_pinocchios_parser(name):
    """On URDFs Pinocchio's own parser reads, the model built joint by joint has its dynamics and
    frames (the builder the ball-joint oracles rest on)."""
    if name in ROBOTS:
        if ROBOTS_DIR is None or not glob.glob(os.path.join(ROBOTS_DIR, ROBOTS[name][0])):
            pytest.skip(f"{name} is not in this example-robot-data")
        with open(glob.glob(os.path.join(ROBOTS_DIR, ROBOTS[name][0]))[0]) as f:
            xml, floating = f.read(), ROBOTS[name][1]
    else:
        xml, floating = bundled_model_xml(name), name == "tree"
    built = pinocchio_model_from_urdf(xml, floating_base=floating)
    parsed = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer()) if floating else pin.buildModelFromXML(xml)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = td.Model.from_urdf(xml, floating_base=floating)
    bmap, pmap = PinocchioMap(model, built), PinocchioMap(model, parsed)
    bd, pd = built.createData(), parsed.createData()
    frames = _some_frames(model)
    for q, _, v, a, _ in _states(model, pmap, 22):
        qb, qp = bmap.q_to_pin(q), pmap.q_to_pin(q)
        _check("builder rnea", bmap.v_from_pin(pin.rnea(built, bd, qb, bmap.v_to_pin(v), bmap.v_to_pin(a))),
               pmap.v_from_pin(pin.rnea(parsed, pd, qp, pmap.v_to_pin(v), pmap.v_to_pin(a))), 1e-12)
        _check("builder crba", bmap.matrix_from_pin(_sym_upper(pin.crba(built, bd, qb))),
               pmap.matrix_from_pin(_sym_upper(pin.crba(parsed, pd, qp))), 1e-12)
        pin.framesForwardKinematics(built, bd, qb)
        pin.framesForwardKinematics(parsed, pd, qp)
        for f in frames:
            _check("builder frames", bd.oMf[built.getFrameId(f, pin.BODY)].homogeneous,
                   pd.oMf[parsed.getFrameId(f, pin.BODY)].homogeneous, 1e-12)
    assert built.njoints == parsed.njoints and built.nq == parsed.nq


def test_pinocchio_model_from_urdf_refuses_what_it_cannot_read():
    with pytest.raises(ValueError, match="unknown type 'ball'"):
        pinocchio_model_from_urdf('<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="ball">'
                                  '<parent link="a"/><child link="b"/></joint></robot>')
    with pytest.raises(ValueError, match="one root link"):
        pinocchio_model_from_urdf('<robot name="r"><link name="a"/><link name="b"/></robot>')
    with pytest.raises(ValueError, match="not <robot>"):
        pinocchio_model_from_urdf("<sdf/>")

