"""Rigid constraints from Python: ``td.Constraint.point / weld / loop``, ``model.constrained_dynamics``,
``model.impulse_dynamics``, ``model.constrained_dynamics_derivatives``, ``model.constraint_jacobian``.

Oracles: Pinocchio 4.1 (``RigidConstraintModel`` in ``LOCAL_WORLD_ALIGNED``, ``constraintDynamics``,
``impulseDynamics``, ``computeConstraintDynamicsDerivatives``) on example-robot-data's solo12, anymal and
talos with point and welded feet and a loop: q̈, λ and v⁺ within 1e-9, derivatives within 1e-7
(relative to max(1, max |reference|)). Pinocchio 4.1's ``impulseDynamics`` leaves two-body (loop)
constraints unsatisfied, and its derivatives of a weld with a Baumgarte kp are wrong (they leave out
the rotation of the position error, checked here against finite differences of its own
``constraintDynamics``): loops' impulses are checked against a dense KKT solve, welds' kp derivatives
against central differences. Without Pinocchio: the dynamics residual by RNEA, ``J v⁺ = −r J v⁻``, the
kinetic energy of impacts, batches against single calls, the errors.
"""

from __future__ import annotations

import glob
import os
import warnings

import numpy as np
import pytest

import treedyn as td

MODELS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "models")


def _rel(x, ref) -> float:
    x, ref = np.asarray(x, float), np.asarray(ref, float)
    assert x.shape == ref.shape, f"shape {x.shape} != {ref.shape}"
    return float(np.max(np.abs(x - ref), initial=0.0) / max(1.0, float(np.max(np.abs(ref), initial=0.0))))


def _humanoid():
    return td.Model.from_urdf(os.path.join(MODELS, "ball_humanoid.urdf"), floating_base=True)


def _state(model, seed):
    rng = np.random.default_rng(seed)
    return model.random_configuration(seed=seed), rng.normal(size=model.nv), rng.normal(size=model.nv)


# --------------------------------------------------------------------------- without Pinocchio


def _sets(model):
    q0 = model.random_configuration(seed=99)
    return {
        "welded feet": [td.Constraint.weld(model, "left_foot"), td.Constraint.weld(model, "right_foot")],
        "points and a loop": [
            td.Constraint.point(model, "left_foot", anchor=model.frame_placement(q0, "left_foot")[:3, 3], kp=30.0, kd=4.0),
            td.Constraint.point(model, "right_foot"),
            td.Constraint.loop(model, "left_hand", "right_hand", kd=2.0),
        ],
        "weld with gains": [
            td.Constraint.weld(model, "left_foot", anchor=model.frame_placement(q0, "left_foot"), kp=20.0, kd=3.0),
            td.Constraint.point(model, "head", kd=1.0),
        ],
    }


def _jacobian(model, q, cons):
    """J from model.jacobian (local_world_aligned): the rows of each constraint."""
    rows = []
    for c in cons:
        if c.kind == "loop":
            a, b = (model.jacobian(q, f, "local_world_aligned") for f in c.frames)
            rows.append(b[3:] - a[3:])
        else:
            j = model.jacobian(q, c.frames[0], "local_world_aligned")
            rows.append(j if c.kind == "weld" else j[3:])
    return np.vstack(rows)


@pytest.mark.parametrize("name", ["welded feet", "points and a loop", "weld with gains"])
def test_dynamics_residual_and_constraint_rows(name):
    model = _humanoid()
    cons = _sets(model)[name]
    for seed in range(3):
        q, v, tau = _state(model, seed)
        a, lam, info = model.constrained_dynamics(q, v, tau, cons, info=True)
        assert a.shape == (model.nv,) and lam.shape == (sum(c.rows for c in cons),)
        assert info["iterations"] == 1 and info["residual"] < 1e-9
        J = _jacobian(model, q, cons)
        assert _rel(model.constraint_jacobian(q, cons), J) < 1e-12
        # RNEA(q, v, q̈) = τ + Jᵀ λ
        assert _rel(model.rnea(q, v, a), tau + J.T @ lam) < 1e-10
        # J q̈ + J̇ v = target, J̇ v by central differences of J(q(t)) v along integrate(q, v t)
        h = 1e-5
        Jp, Jm = (_jacobian(model, model.integrate(q, v, s), cons) for s in (h, -h))
        jdv = (Jp - Jm) @ v / (2 * h)
        # a weld's rows are the world twist's derivative moved to the frame origin: add ω̇ × (p(t) − p)
        r = 0
        target = np.zeros_like(lam)
        for c in cons:
            n = c.rows
            if c.kind == "weld":
                p = model.frame_placement(q, c.frames[0])[:3, 3]
                jw = lambda qq: model.jacobian(qq, c.frames[0], "world") @ v  # noqa: E731
                d = (jw(model.integrate(q, v, h)) - jw(model.integrate(q, v, -h))) / (2 * h)
                jdv[r : r + 6] = np.concatenate([d[:3], d[3:] + np.cross(d[:3], p)])
            vel = J[r : r + n] @ v
            e = np.zeros(n)
            if c.kp:
                if c.kind == "weld":
                    om = model.frame_placement(q, c.frames[0])
                    el = -td._core.log6(np.linalg.inv(om) @ c.anchor)
                    e = np.concatenate([om[:3, :3] @ el[:3], om[:3, :3] @ el[3:]])
                elif c.kind == "point":
                    e = model.frame_placement(q, c.frames[0])[:3, 3] - c.anchor
                else:
                    pa, pb = (model.frame_placement(q, f)[:3, 3] for f in c.frames)
                    e = pb - pa
            target[r : r + n] = -c.kd * vel - c.kp * e
            r += n
        assert _rel(J @ a + jdv, target) < 1e-6


@pytest.mark.parametrize("name", ["welded feet", "points and a loop"])
def test_impulses(name):
    model = _humanoid()
    cons = _sets(model)[name]
    q, v, _ = _state(model, 4)
    J = _jacobian(model, q, cons)
    M = model.mass_matrix(q)
    ke = lambda x: 0.5 * x @ M @ x  # noqa: E731
    for r in (0.0, 0.5, 1.0):
        vp, P = model.impulse_dynamics(q, v, cons, restitution=r)
        assert _rel(J @ vp, -r * (J @ v)) < 1e-10
        assert _rel(M @ (vp - v), J.T @ P) < 1e-10
        assert ke(vp) <= ke(v) * (1 + 1e-12)
        if r == 1.0:
            assert abs(ke(vp) - ke(v)) < 1e-10 * (1 + ke(v))


def test_batches_equal_single_calls():
    model = _humanoid()
    cons = _sets(model)["points and a loop"]
    states = [_state(model, s) for s in range(5)]
    Q, V, T = (np.array([s[i] for s in states]) for i in range(3))
    a, lam, info = model.constrained_dynamics(Q, V, T, cons, info=True)
    vp, P = model.impulse_dynamics(Q, V, cons, restitution=0.2)
    D = model.constrained_dynamics_derivatives(Q, V, T, cons)
    Jb = model.constraint_jacobian(Q, cons)
    assert info["iterations"].shape == (5,) and info["residual"].shape == (5,)
    for i, (q, v, t) in enumerate(states):
        a1, l1 = model.constrained_dynamics(q, v, t, cons)
        assert np.array_equal(a[i], a1) and np.array_equal(lam[i], l1)
        v1, p1 = model.impulse_dynamics(q, v, cons, restitution=0.2)
        assert np.array_equal(vp[i], v1) and np.array_equal(P[i], p1)
        for x, y in zip(D, model.constrained_dynamics_derivatives(q, v, t, cons)):
            assert np.array_equal(x[i], y)
        assert np.array_equal(Jb[i], model.constraint_jacobian(q, cons))
    # a 1-D argument is broadcast over the batch
    a2, _ = model.constrained_dynamics(Q, V, T[0], cons)
    assert np.array_equal(a2[3], model.constrained_dynamics(Q[3], V[3], T[0], cons)[0])
    # a large batch (the parallel path) too
    n = 70
    Qn = np.array([model.random_configuration(seed=s) for s in range(n)])
    Vn = np.random.default_rng(1).normal(size=(n, model.nv))
    an, _ = model.constrained_dynamics(Qn, Vn, np.zeros(model.nv), cons)
    for i in (0, 33, n - 1):
        assert np.array_equal(an[i], model.constrained_dynamics(Qn[i], Vn[i], np.zeros(model.nv), cons)[0])


def test_derivatives_match_finite_differences():
    model = _humanoid()
    cons = _sets(model)["weld with gains"]
    q, v, tau = _state(model, 7)
    names = ("ddq_dq", "ddq_dv", "ddq_dtau", "dlam_dq", "dlam_dv", "dlam_dtau")
    D = dict(zip(names, model.constrained_dynamics_derivatives(q, v, tau, cons)))
    eps = 1e-6
    nv = model.nv
    f = lambda q, v, t: np.concatenate(model.constrained_dynamics(q, v, t, cons))  # noqa: E731
    for which in ("q", "v", "tau"):
        fd = np.zeros((nv + sum(c.rows for c in cons), nv))
        for k in range(nv):
            dk = np.zeros(nv)
            dk[k] = eps
            if which == "q":
                fd[:, k] = (f(model.integrate(q, dk), v, tau) - f(model.integrate(q, -dk), v, tau)) / (2 * eps)
            elif which == "v":
                fd[:, k] = (f(q, v + dk, tau) - f(q, v - dk, tau)) / (2 * eps)
            else:
                fd[:, k] = (f(q, v, tau + dk) - f(q, v, tau - dk)) / (2 * eps)
        assert _rel(D[f"ddq_d{which}"], fd[:nv]) < 1e-6, which
        assert _rel(D[f"dlam_d{which}"], fd[nv:]) < 1e-6, which


def test_constraints_do_not_keep_their_model_alive():
    """The model's cache of constraint sets refers to the constraints, and they not to the model
    (a cycle would never be freed): making and using constraints adds no reference to it."""
    import sys

    model = _humanoid()
    before = sys.getrefcount(model)
    cons = _sets(model)["points and a loop"]
    q, v, tau = _state(model, 0)
    model.constrained_dynamics(q, v, tau, cons)
    model.constrained_dynamics_derivatives(q, v, tau, cons)
    assert sys.getrefcount(model) == before


def test_redundant_constraints_need_mu():
    """A planar four-bar: three hinges on z, the tip held at a ground point (its z row is redundant)."""
    link = lambda n, l: (  # noqa: E731
        f'<link name="{n}"><inertial><origin xyz="{l / 2} 0 0"/><mass value="1"/>'
        f'<inertia ixx="0.01" iyy="{l * l / 12}" izz="{l * l / 12}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )
    xml = (
        f'<robot name="four_bar"><link name="ground"/>{link("crank", 0.3)}{link("coupler", 1.0)}{link("rocker", 0.8)}'
        '<link name="tip"/><link name="pivot"/>'
        '<joint name="j1" type="continuous"><parent link="ground"/><child link="crank"/><axis xyz="0 0 1"/></joint>'
        '<joint name="j2" type="continuous"><parent link="crank"/><child link="coupler"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/></joint>'
        '<joint name="j3" type="continuous"><parent link="coupler"/><child link="rocker"/><origin xyz="1.0 0 0"/><axis xyz="0 0 1"/></joint>'
        '<joint name="t" type="fixed"><parent link="rocker"/><child link="tip"/><origin xyz="0.8 0 0"/></joint>'
        '<joint name="p" type="fixed"><parent link="ground"/><child link="pivot"/><origin xyz="0.9 0 0"/></joint></robot>'
    )
    model = td.Model.from_urdf(xml)
    loop = td.Constraint.loop(model, "pivot", "tip")
    q, v, tau = np.array([0.7, 0.5, -0.4]), np.array([1.0, -0.5, 0.3]), np.array([0.2, 0.0, -0.1])
    with pytest.raises(ValueError, match=r"redundant or conflicting.*constraints\[0\].*mu > 0"):
        model.constrained_dynamics(q, v, tau, [loop])
    # (this q does not close the loop; the rows are still consistent: J has rank 2, in the plane)
    a, lam, info = model.constrained_dynamics(q, v, tau, [loop], mu=1e-8, info=True)
    assert 1 <= info["iterations"] < 100 and info["residual"] < 1e-9
    assert abs(lam[2]) < 1e-9 * (1 + np.abs(lam).max())
    a2, _ = model.constrained_dynamics(q, v, tau, [loop], mu=1e-4)
    assert _rel(a, a2) < 1e-9
    with pytest.raises(ValueError, match="did not converge in 3 iterations"):
        model.constrained_dynamics(q, v, tau, [loop], mu=10.0, max_iter=3)


def test_bad_input_names_the_problem():
    model = _humanoid()
    other = _humanoid()
    arm = td.Model.from_urdf(os.path.join(MODELS, "arm7.urdf"))
    q, v, tau = _state(model, 0)
    with pytest.raises(ValueError, match="no frame .* named 'nose'"):
        td.Constraint.point(model, "nose")
    with pytest.raises(ValueError, match="fixed root"):
        td.Constraint.weld(arm, arm.frame_names[0])
    with pytest.raises(ValueError, match="both on body"):
        td.Constraint.loop(model, "left_foot", "left_foot")
    with pytest.raises(ValueError, match="kp = 5 needs an anchor"):
        td.Constraint.point(model, "left_foot", kp=5.0)
    with pytest.raises(ValueError, match="'kd'"):
        td.Constraint.point(model, "left_foot", kd=-1.0)
    with pytest.raises(ValueError, match=r"'anchor' has shape \(4,\), expected \(3,\)"):
        td.Constraint.point(model, "left_foot", anchor=np.zeros(4))
    with pytest.raises(ValueError, match="'anchor'"):
        td.Constraint.weld(model, "left_foot", anchor=np.zeros(3))
    with pytest.raises(ValueError, match="not a rotation matrix"):
        td.Constraint.weld(model, "left_foot", anchor=2 * np.eye(4) - np.diag([0, 0, 0, 1.0]))
    c = td.Constraint.point(model, "left_foot")
    with pytest.raises(ValueError, match="another Model object"):
        other.constrained_dynamics(q, v, tau, [c])
    with pytest.raises(ValueError, match="another Model object"):
        model.with_gravity([0, 0, -1.0]).constrained_dynamics(q, v, tau, [c])
    with pytest.raises(ValueError, match=r"'constraints\[1\]' must be a treedyn.Constraint"):
        model.constrained_dynamics(q, v, tau, [c, "right_foot"])
    with pytest.raises(ValueError, match="'constraints' must be a Constraint or a list"):
        model.constrained_dynamics(q, v, tau, 3)
    with pytest.raises(ValueError, match="'mu'"):
        model.constrained_dynamics(q, v, tau, [c], mu=-1.0)
    with pytest.raises(ValueError, match="'restitution'"):
        model.impulse_dynamics(q, v, [c], restitution=2.0)
    with pytest.raises(ValueError, match=r"'tau' has shape"):
        model.constrained_dynamics(q, v, tau[:-1], [c])
    bad = v.copy()
    bad[3] = np.nan
    with pytest.raises(ValueError, match="'v'"):
        model.constrained_dynamics(q, bad, tau, [c])
    Q = np.array([q, q])
    Q[1, 3:7] = 0.0
    with pytest.raises(ValueError, match="state 1 of the batch.*quaternion"):
        model.constrained_dynamics(Q, v, tau, [c])
    assert repr(c) == "Constraint.point('left_foot')"
    lp = td.Constraint.loop(model, "left_hand", "right_hand", anchor=[0.0, 0.1, 0.0], kp=2.0)
    assert (lp.kind, lp.rows, lp.frames, lp.kp, lp.kd) == ("loop", 3, ["left_hand", "right_hand"], 2.0, 0.0)
    assert np.array_equal(lp.anchor, [0.0, 0.1, 0.0]) and c.anchor is None


# --------------------------------------------------------------------------- against Pinocchio

pin = pytest.importorskip("pinocchio")
from treedyn.interop.pinocchio import PinocchioMap  # noqa: E402


from conftest import robots_dir as _robots_dir  # noqa: E402

ROBOTS = {
    "solo12": ("solo_description/robots/solo12.urdf", ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]),
    "anymal": ("anymal_b_simple_description/robots/anymal.urdf", ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]),
    "talos": ("talos_data/robots/talos_full_v2.urdf", ["left_sole_link", "right_sole_link"]),
}


def _load(name):
    d = _robots_dir()
    if d is None:
        pytest.skip("example-robot-data not found")
    rel, feet = ROBOTS[name]
    paths = glob.glob(os.path.join(d, rel))
    if not paths:
        pytest.skip(f"{rel} is not in this example-robot-data")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # talos' mimic joints: independent joints in both libraries
        model = td.Model.from_urdf(paths[0], floating_base=True)
    pm = pin.buildModelFromUrdf(paths[0], pin.JointModelFreeFlyer())
    return model, pm, PinocchioMap(model, pm), feet


def _pin_sets(name, model):
    """(label, constraints, compare impulses with Pinocchio, compare derivatives with Pinocchio)."""
    feet = ROBOTS[name][1]
    q0 = model.random_configuration(seed=42)
    at = lambda f: model.frame_placement(q0, f)  # noqa: E731
    if name == "talos":
        hands = ["gripper_left_base_link", "gripper_right_base_link"]
        return [
            ("welded feet", [td.Constraint.weld(model, f) for f in feet], True, True),
            ("welded feet, kd", [td.Constraint.weld(model, f, kd=4.0) for f in feet], True, True),
            ("welded feet, kp", [td.Constraint.weld(model, f, anchor=at(f), kp=25.0, kd=4.0) for f in feet], True, False),
            ("point feet and a hand loop", [td.Constraint.point(model, f) for f in feet] + [td.Constraint.loop(model, *hands, kp=5.0, kd=1.0)], False, True),
        ]
    return [
        ("point feet", [td.Constraint.point(model, f) for f in feet], True, True),
        ("point feet, Baumgarte", [td.Constraint.point(model, f, anchor=at(f)[:3, 3], kp=30.0, kd=5.0) for f in feet], True, True),
        ("welded feet", [td.Constraint.weld(model, f) for f in feet[:2]], True, True),
        ("two points and a loop", [td.Constraint.point(model, feet[0]), td.Constraint.point(model, feet[3]), td.Constraint.loop(model, feet[1], feet[2], kd=2.0)], False, True),
    ]


def _pin_forces(cons, cds):
    return np.concatenate([cd.contact_force.vector if c.kind == "weld" else cd.contact_force.linear for c, cd in zip(cons, cds)])


def _pin_run(pm, cms):
    pd = pm.createData()
    cds = pin.StdVec_RigidConstraintData()
    for c in cms:
        cds.append(c.createData())
    pin.initConstraintDynamics(pm, pd, cms, cds)
    return pd, cds


@pytest.mark.parametrize("name", list(ROBOTS))
def test_against_pinocchio(name):
    model, pm, pmap, _ = _load(name)
    prox = pin.ProximalSettings(1e-14, 0.0, 1)
    for label, cons, impulses, derivs in _pin_sets(name, model):
        cms = pmap.constraint_models(cons)
        for seed in range(2):
            q, v, tau = _state(model, seed)
            qp, vp, tp = pmap.q_to_pin(q), pmap.v_to_pin(v), pmap.v_to_pin(tau)
            # constrained dynamics
            pd, cds = _pin_run(pm, cms)
            a_pin = pin.constraintDynamics(pm, pd, qp, vp, tp, cms, cds, prox).copy()
            lam_pin = pmap.constraint_rows_from_pin(_pin_forces(cons, cds), cons)
            a, lam = model.constrained_dynamics(q, v, tau, cons)
            assert _rel(a, pmap.v_from_pin(a_pin)) < 1e-9, f"{label}: q̈"
            assert _rel(lam, lam_pin) < 1e-9, f"{label}: λ"
            # derivatives (after Pinocchio's constraintDynamics at this state)
            D = model.constrained_dynamics_derivatives(q, v, tau, cons)
            if derivs:
                ref = pin.computeConstraintDynamicsDerivatives(pm, pd, cms, cds, prox)
                for k, what in enumerate(("ddq_dq", "ddq_dv", "ddq_dtau")):
                    assert _rel(D[k], pmap.matrix_from_pin(ref[k])) < 1e-7, f"{label}: {what}"
                for k, what in zip((3, 4, 5), ("dlam_dq", "dlam_dv", "dlam_dtau")):
                    assert _rel(D[k], pmap.constraint_rows_from_pin(ref[k], cons)) < 1e-7, f"{label}: {what}"
            else:
                # (Pinocchio's are wrong here) ∂q̈/∂q against central differences of Pinocchio's own
                # constraintDynamics along pin.integrate
                eps = 1e-6
                fd = np.zeros((model.nv, model.nv))
                for k in range(model.nv):
                    dk = np.zeros(model.nv)
                    dk[k] = eps
                    ends = []
                    for sgn in (1, -1):
                        pdk, cdk = _pin_run(pm, cms)
                        ends.append(pin.constraintDynamics(pm, pdk, pin.integrate(pm, qp, sgn * dk), vp, tp, cms, cdk, prox).copy())
                    fd[:, k] = (ends[0] - ends[1]) / (2 * eps)
                assert _rel(D[0], pmap.matrix_from_pin(fd)) < 1e-6, f"{label}: ddq_dq vs FD of Pinocchio"
            # impulses
            vm = np.random.default_rng(seed + 10).normal(size=model.nv)
            vplus, P = model.impulse_dynamics(q, vm, cons, restitution=0.4)
            if impulses:
                pd, cds = _pin_run(pm, cms)
                vplus_pin = pin.impulseDynamics(pm, pd, qp, pmap.v_to_pin(vm), cms, cds, 0.4, prox).copy()
                assert _rel(vplus, pmap.v_from_pin(vplus_pin)) < 1e-9, f"{label}: v⁺"
                assert _rel(P, pmap.constraint_rows_from_pin(_pin_forces(cons, cds), cons)) < 1e-9, f"{label}: P"
            else:
                # a dense KKT solve with J from Pinocchio's getConstraintsJacobian (which reads the
                # constraint placements a constraintDynamics at this q leaves in the data)
                pd, cds = _pin_run(pm, cms)
                pin.constraintDynamics(pm, pd, qp, vp, tp, cms, cds, prox)
                pin.computeJointJacobians(pm, pd, qp)
                Jp = pin.getConstraintsJacobian(pm, pd, cms, cds)
                J = pmap.constraint_rows_from_pin(Jp, cons)
                M = model.mass_matrix(q)
                m = J.shape[0]
                K = np.block([[M, -J.T], [J, np.zeros((m, m))]])
                x = np.linalg.solve(K, np.concatenate([M @ vm, -0.4 * (J @ vm)]))
                assert _rel(vplus, x[: model.nv]) < 1e-9, f"{label}: v⁺ vs the dense KKT solve"
                assert _rel(P, x[model.nv :]) < 1e-9, f"{label}: P vs the dense KKT solve"
