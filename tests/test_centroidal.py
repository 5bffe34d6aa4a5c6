"""Centroidal dynamics (com_jacobian, centroidal_momentum_matrix A_G, centroidal_momentum h_G,
centroidal_momentum_matrix_derivative dA_G/dt, locked_inertia, centroidal_momentum_derivatives):
the Python API (shapes, batches equal to single calls, errors), identities and finite differences
on the bundled models, and Pinocchio 4.1 (``jacobianCenterOfMass``, ``ccrba``, ``computeCentroidalMap``,
``computeCentroidalMomentum``, ``computeCentroidalMapTimeVariation``, ``dccrba``,
``computeCentroidalDynamicsDerivatives``) on example-robot-data robots, fixed and floating, a
random tree with ball joints and a mimic gripper, within 1e-9 relative.
"""

from __future__ import annotations

import glob
import os
import warnings

import numpy as np
import pytest

import treedyn as td
from treedyn.models import bundled_model_xml

RTOL = 1e-9


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, (a.shape, b.shape)
    return float(np.max(np.abs(a - b), initial=0.0) / max(1.0, float(np.max(np.abs(b), initial=0.0))))


def _state(model, seed):
    rng = np.random.default_rng(seed)
    return np.asarray(model.random_configuration(seed=seed)), rng.normal(size=model.nv), rng.normal(size=model.nv)


# --------------------------------------------------------------------------- the Python API


@pytest.mark.parametrize("floating", [False, True])
def test_shapes_batches_and_identities(floating):
    model = td.Model.from_urdf(bundled_model_xml("ball_humanoid"), floating_base=floating)
    nv = model.nv
    Q = np.stack([model.random_configuration(seed=s) for s in range(5)])
    V = np.random.default_rng(0).normal(size=(5, nv))
    single = {
        "com_jacobian": [model.com_jacobian(q) for q in Q],
        "centroidal_momentum_matrix": [model.centroidal_momentum_matrix(q) for q in Q],
        "locked_inertia": [model.locked_inertia(q) for q in Q],
    }
    for name, rows in single.items():
        batch = getattr(model, name)(Q)
        assert batch.shape == (5,) + rows[0].shape and np.array_equal(batch, np.stack(rows)), name
    assert single["com_jacobian"][0].shape == (3, nv) and single["centroidal_momentum_matrix"][0].shape == (6, nv)
    for name in ("centroidal_momentum", "centroidal_momentum_matrix_derivative"):
        rows = [getattr(model, name)(q, v) for q, v in zip(Q, V)]
        assert np.array_equal(getattr(model, name)(Q, V), np.stack(rows)), name
    dq, dv = model.centroidal_momentum_derivatives(Q, V)
    assert dq.shape == dv.shape == (5, 6, nv)
    for k in range(5):
        dq1, dv1 = model.centroidal_momentum_derivatives(Q[k], V[k])
        assert np.array_equal(dq1, dq[k]) and np.array_equal(dv1, dv[k])
        Ag = single["centroidal_momentum_matrix"][k]
        assert _rel(dv1, Ag) < 1e-13
        h = model.centroidal_momentum(Q[k], V[k])
        assert _rel(Ag @ V[k], h) < 1e-13
        # the linear rows are m J_com; the momentum about the world origin moved to the CoM
        m = model.locked_inertia(Q[k])[5, 5]
        assert _rel(Ag[3:], m * single["com_jacobian"][k]) < 1e-13
        if floating:
            c = model.center_of_mass(Q[k])
            h0 = model.momentum(Q[k], V[k])
            assert _rel(h, np.concatenate([h0[:3] - np.cross(c, h0[3:]), h0[3:]])) < 1e-13
    # out=
    out = np.empty((5, 6, nv))
    assert model.centroidal_momentum_matrix(Q, out=out) is out


def test_finite_differences_on_the_manifold():
    model = td.Model.from_urdf(bundled_model_xml("ball_humanoid"), floating_base=True)
    q, v, a = _state(model, 3)
    eps = 1e-6
    step = lambda d, t: model.integrate(q, d, t)  # noqa: E731
    # dA_G/dt along q ⊕ t v; dh_G/dt = A_G a + dA_G v along (q ⊕ t v, v + t a)
    dAg = model.centroidal_momentum_matrix_derivative(q, v)
    fd = (model.centroidal_momentum_matrix(step(v, eps)) - model.centroidal_momentum_matrix(step(v, -eps))) / (2 * eps)
    assert _rel(dAg, fd) < 1e-7
    fd = (model.centroidal_momentum(step(v, eps), v + eps * a) - model.centroidal_momentum(step(v, -eps), v - eps * a)) / (2 * eps)
    assert _rel(model.centroidal_momentum_matrix(q) @ a + dAg @ v, fd) < 1e-7
    # dh_G/dq and the CoM Jacobian along integrate(q, δ e_k)
    dq, _ = model.centroidal_momentum_derivatives(q, v)
    E = np.eye(model.nv)
    fd_h = np.stack([(model.centroidal_momentum(step(e, eps), v) - model.centroidal_momentum(step(e, -eps), v)) / (2 * eps) for e in E], 1)
    assert _rel(dq, fd_h) < 1e-7
    fd_c = np.stack([(model.center_of_mass(step(e, eps)) - model.center_of_mass(step(e, -eps))) / (2 * eps) for e in E], 1)
    assert _rel(model.com_jacobian(q), fd_c) < 1e-7


def test_bad_arguments_name_the_problem():
    model = td.Model.from_urdf(bundled_model_xml("arm7"))
    with pytest.raises(ValueError, match="'q'"):
        model.centroidal_momentum_matrix(np.zeros(3))
    with pytest.raises(ValueError, match="'v'"):
        model.centroidal_momentum(np.zeros(model.nq), np.zeros(model.nv + 1))
    v = np.zeros(model.nv)
    v[2] = np.nan
    with pytest.raises(ValueError, match="'v'"):
        model.centroidal_momentum_derivatives(np.zeros(model.nq), v)
    with pytest.raises(ValueError, match="'q'"):
        model.com_jacobian(np.zeros((2, model.nq + 1)))


# --------------------------------------------------------------------------- against Pinocchio

pin = pytest.importorskip("pinocchio")
from treedyn.interop.pinocchio import PinocchioMap, pinocchio_model_from_urdf  # noqa: E402


from conftest import robots_dir as _robots_dir  # noqa: E402

ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", False),
    "tiago_dual": ("tiago_description/robots/tiago_dual.urdf", False),
    "kinova": ("kinova_description/robots/kinova.urdf", False),
    "solo12": ("solo_description/robots/solo12.urdf", True),
    "talos_full": ("talos_data/robots/talos_full_v2.urdf", True),
    "icub": ("icub_description/robots/icub.urdf", True),
}
BALL = {"ball_humanoid": False, "ball_humanoid_floating": True}


def _load(name):
    if name in BALL:
        xml = bundled_model_xml("ball_humanoid")
        model = td.Model.from_urdf(xml, floating_base=BALL[name])
        pm = pinocchio_model_from_urdf(xml, floating_base=BALL[name])
        return model, pm, PinocchioMap(model, pm)
    d = _robots_dir()
    if d is None:
        pytest.skip("example-robot-data not found")
    rel, floating = ROBOTS[name]
    paths = glob.glob(os.path.join(d, rel))
    if not paths:
        pytest.skip(f"{rel} is not in this example-robot-data")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # mimic joints: independent joints in both libraries
        model = td.Model.from_urdf(paths[0], floating_base=floating)
    pm = pin.buildModelFromUrdf(paths[0], pin.JointModelFreeFlyer()) if floating else pin.buildModelFromUrdf(paths[0])
    return model, pm, PinocchioMap(model, pm)


def _rows(A):
    """Pinocchio's [linear; angular] rows -> treedyn's [angular; linear]."""
    return np.concatenate([A[3:], A[:3]], axis=0)


def _compare(model, pm, pmap, seeds=range(3), tree=None):
    """Every centroidal quantity of `model` against Pinocchio's `pm`; for a model with mimic joints
    (whose dccrba and centroidal derivatives Pinocchio refuses) dA_G/dt and dh_G/dq against those
    of Pinocchio's independent-joint model `tree = (pf, fmap)` at (q_tree, G v), times G."""
    pd = pm.createData()
    for s in seeds:
        q, v, a = _state(model, s)
        qp, vp, ap = pmap.q_to_pin(q), pmap.v_to_pin(v), pmap.v_to_pin(a)
        # CoM Jacobian (of the moving bodies, as treedyn's)
        Jc = np.asarray(pin.jacobianCenterOfMass(pm, pd, qp))[:, pmap.v_perm_inv]
        assert _rel(model.com_jacobian(q), Jc) < RTOL, "com_jacobian"
        # ccrba: A_G, h_G, I_G
        Ag = pmap.jacobian_from_pin(pin.ccrba(pm, pd, qp, vp))
        assert _rel(model.centroidal_momentum_matrix(q), Ag) < RTOL, "ccrba A_G"
        assert _rel(model.centroidal_momentum(q, v), _rows(np.asarray(pd.hg.vector))) < RTOL, "ccrba h_G"
        Ig = np.asarray(pd.Ig.matrix())
        Ig = Ig[np.ix_([3, 4, 5, 0, 1, 2], [3, 4, 5, 0, 1, 2])]
        assert _rel(model.locked_inertia(q), Ig) < RTOL, "I_G"
        assert _rel(model.centroidal_momentum_matrix(q), pmap.jacobian_from_pin(pin.computeCentroidalMap(pm, pd, qp))) < RTOL
        h = pin.computeCentroidalMomentum(pm, pd, qp, vp)
        assert _rel(model.centroidal_momentum(q, v), _rows(np.asarray(h.vector))) < RTOL, "computeCentroidalMomentum"
        dAg = model.centroidal_momentum_matrix_derivative(q, v)
        dq, dv = model.centroidal_momentum_derivatives(q, v)
        assert _rel(dv, Ag) < RTOL
        if tree is None:
            # dccrba and computeCentroidalMapTimeVariation: dA_G/dt
            assert _rel(dAg, pmap.jacobian_from_pin(pin.dccrba(pm, pd, qp, vp))) < RTOL, "dccrba"
            assert _rel(dAg, pmap.jacobian_from_pin(pin.computeCentroidalMapTimeVariation(pm, pd, qp, vp))) < RTOL
            # dh_G/dq of computeCentroidalDynamicsDerivatives
            dh_dq, _, _, _ = pin.computeCentroidalDynamicsDerivatives(pm, pd, qp, vp, ap)
            assert _rel(dq, pmap.jacobian_from_pin(np.asarray(dh_dq))) < RTOL, "dh_dq"
        else:
            pf, fmap = tree
            pdf, G = pf.createData(), model.coupling_matrix
            qf, vf, af = fmap.q_to_pin(model.tree_configuration(q)), fmap.v_to_pin(G @ v), fmap.v_to_pin(G @ a)
            assert _rel(dAg, fmap.jacobian_from_pin(pin.dccrba(pf, pdf, qf, vf)) @ G) < RTOL, "dccrba (tree)"
            dh_dq, _, _, _ = pin.computeCentroidalDynamicsDerivatives(pf, pdf, qf, vf, af)
            assert _rel(dq, fmap.jacobian_from_pin(np.asarray(dh_dq)) @ G) < RTOL, "dh_dq (tree)"


@pytest.mark.parametrize("name", list(ROBOTS) + list(BALL))
def test_against_pinocchio(name):
    _compare(*_load(name))


def test_a_mimic_gripper_against_pinocchio():
    """pybullet's xarm6 with its gripper (five mimic joints) against Pinocchio's mimic=True model
    (CoM Jacobian, ccrba, computeCentroidalMap, computeCentroidalMomentum) and its model with
    independent joints (dccrba, computeCentroidalDynamicsDerivatives, which refuse mimic joints)."""
    pybullet = pytest.importorskip("pybullet_data")
    path = os.path.join(pybullet.getDataPath(), "xarm", "xarm6_with_gripper.urdf")
    if not os.path.exists(path):
        pytest.skip("pybullet_data has no xarm6_with_gripper.urdf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = td.Model.from_urdf(path, mimic=True)
    assert len(model.mimic_joints) == 5
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        free = td.Model.from_urdf(path)
    pm, pf = pin.buildModelFromUrdf(path, mimic=True), pin.buildModelFromUrdf(path)
    assert free.nv == model.nv_tree == pf.nv
    _compare(model, pm, PinocchioMap(model, pm), tree=(pf, PinocchioMap(free, pf)))
