"""Convert states and results between treedyn and `Pinocchio <https://github.com/stack-of-tasks/pinocchio>`_.

This module is meant for users migrating from Pinocchio and for cross-checking the two
libraries. It never imports :mod:`pinocchio` at import time: :class:`PinocchioMap` only reads
attributes of the Pinocchio model object it is given (``names``, ``joints``, ``nq``, ``nv``,
``frames``), and only :meth:`PinocchioMap.fext_to_pin` and :func:`pinocchio_model_from_urdf`
import ``pinocchio`` (lazily) to build Pinocchio objects.

Pinocchio's URDF parser (urdfdom) refuses pybullet's ``type="spherical"`` joints;
:func:`pinocchio_model_from_urdf` builds the Pinocchio model of such a URDF through Pinocchio's
model-building API, a ball joint as ``JointModelSpherical``.

Convention differences handled here:

==========================  ==================================  ==================================
quantity                    treedyn                             Pinocchio
==========================  ==================================  ==================================
spatial vector (twist,      ``[angular; linear]``               ``[linear; angular]``
wrench, Jacobian rows)
free-flyer ``q`` (7,)       ``[x, y, z, qw, qx, qy, qz]``        ``[x, y, z, qx, qy, qz, qw]``
free-flyer ``v``/``τ`` (6,) ``[ω; v]`` / ``[n; f]`` (base frame) ``[v; ω]`` / ``[f; n]`` (base frame)
continuous joint ``q``      1 coordinate: the angle θ            2 coordinates: ``(cos θ, sin θ)``
planar joint ``q``          ``(x, y, θ)``                        ``(x, y, cos θ, sin θ)``
planar joint ``v``          ``(vx, vy, ω)``, child frame         same
ball joint ``q`` (4,)       ``[qw, qx, qy, qz]``                 ``[qx, qy, qz, qw]``
ball joint ``v``/``τ`` (3,) ``ω`` / ``n``, child frame            same
joint order                 treedyn's                            Pinocchio's (matched by name)
==========================  ==================================  ==================================

Two definitions differ and are *not* converted here: Pinocchio's ``centerOfMass`` and
``computePotentialEnergy`` leave out the links welded to the universe in a fixed-base model
(their inertia is ``pin_model.inertias[0]``), whereas treedyn's ``center_of_mass``,
``potential_energy`` and ``total_mass`` count every link. With ``I0 = pin_model.inertias[0]``,
treedyn's CoM is ``(data.mass[0] * com_pin + I0.mass * I0.lever) / (data.mass[0] + I0.mass)``
and its potential energy is ``pe_pin - I0.mass * gravity · I0.lever``. Floating-base models
agree directly (``I0`` is zero).

Mimic joints: a treedyn model loaded with ``mimic=True`` maps to a Pinocchio model built with
``pinocchio.buildModelFromUrdf(path, mimic=True)`` (``JointModelMimic`` joints). Both keep only the
independent coordinates in q and v (a mimic joint has no coordinate of its own in either), so the
maps below are the same permutations; :class:`PinocchioMap` checks that each mimic joint follows
the same primary with the same multiplier (Pinocchio's ``scaling``) and offset in both.

Revolute and prismatic joints map one to one. Velocity-like vectors (``v``, ``a``, ``τ``) only
need a permutation plus the free-flyer half swap, so joint-space matrices (mass matrix, Coriolis
matrix, inverse mass matrix) and Jacobian columns are permuted the same way.

Example::

    import pinocchio as pin
    import treedyn as td
    from treedyn.interop.pinocchio import PinocchioMap

    model = td.Model.from_urdf(path, floating_base=True)
    pin_model = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    pmap = PinocchioMap(model, pin_model)
    q = model.random_configuration(seed=0)
    tau_pin = pin.rnea(pin_model, pin_model.createData(), pmap.q_to_pin(q), pmap.v_to_pin(v), pmap.v_to_pin(a))
    tau = pmap.v_from_pin(tau_pin)        # equals model.rnea(q, v, a)
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from .._optional import require

__all__ = ["PinocchioMap", "JointMap", "motion_to_pin", "motion_from_pin", "pinocchio_model_from_urdf"]

# Constraints (:class:`treedyn.Constraint`) map onto Pinocchio's ``RigidConstraintModel`` in the
# ``LOCAL_WORLD_ALIGNED`` frame: a point is ``CONTACT_3D`` from the frame's joint to the universe
# (``joint2_placement`` the anchor), a weld ``CONTACT_6D`` likewise, a loop ``CONTACT_3D`` with
# ``joint1`` = frame_b's joint and ``joint2`` = frame_a's (Pinocchio's force acts on joint1, as
# treedyn's λ on frame_b). Baumgarte gains are the same scalars. λ rows are the same but for a
# weld's, ``[n; f]`` in treedyn and ``[f; n]`` in Pinocchio (:meth:`PinocchioMap.constraint_rows_from_pin`).


def motion_to_pin(x: Any) -> np.ndarray:
    """Reorder a spatial vector from treedyn's ``[angular; linear]`` to Pinocchio's ``[linear; angular]``.

    Works for twists, accelerations and wrenches (``[n; f]`` -> ``[f; n]``).

    Args:
        x: array of shape ``(..., 6)``.

    Returns:
        New array of shape ``(..., 6)``.
    """
    x = np.asarray(x, dtype=float)
    if x.shape[-1:] != (6,):
        raise ValueError(f"expected a spatial vector with last dimension 6, got shape {x.shape}")
    return np.concatenate([x[..., 3:], x[..., :3]], axis=-1)


def motion_from_pin(x: Any) -> np.ndarray:
    """Reorder a spatial vector from Pinocchio's ``[linear; angular]`` to treedyn's ``[angular; linear]``.

    Works for twists, accelerations and wrenches (``[f; n]`` -> ``[n; f]``).

    Args:
        x: array of shape ``(..., 6)``.

    Returns:
        New array of shape ``(..., 6)``.
    """
    # the half swap is an involution
    return motion_to_pin(x)


@dataclass(frozen=True)
class JointMap:
    """Where one joint lives in both libraries' coordinate vectors.

    Attributes:
        name: joint name (shared by both models).
        kind: ``"revolute"``, ``"prismatic"``, ``"continuous"``, ``"floating"``, ``"planar"`` or
            ``"spherical"``.
        td_iq, td_iv: first index of the joint in treedyn's ``q`` (nq,) and ``v`` (nv,).
        pin_iq, pin_iv: first index of the joint in Pinocchio's ``q`` and ``v``.
        td_nq, pin_nq, nv: the joint's number of coordinates in each library and of velocities.
        pin_id: the joint's index in ``pin_model.joints`` / ``pin_model.names``.
    """

    name: str
    kind: str
    td_iq: int
    td_iv: int
    pin_iq: int
    pin_iv: int
    td_nq: int
    pin_nq: int
    nv: int
    pin_id: int


# (treedyn nq, Pinocchio nq, nv) per joint kind
_DIMS = {
    "revolute": (1, 1, 1),
    "prismatic": (1, 1, 1),
    "continuous": (1, 2, 1),
    "floating": (7, 7, 6),
    "planar": (3, 4, 3),
    "spherical": (4, 4, 3),
}


# MJCF joint types as the URDF kinds of the same motion
_MJCF_KINDS = {"hinge": "revolute", "slide": "prismatic", "ball": "spherical", "free": "floating"}


def _pin_kind(shortname: str) -> str | None:
    """Classify a Pinocchio joint by its ``shortname()`` (e.g. ``JointModelRUBZ``); None if unsupported."""
    s = shortname[len("JointModel"):] if shortname.startswith("JointModel") else shortname
    if s == "FreeFlyer":
        return "floating"
    if s == "Planar":
        return "planar"
    if s == "Spherical":
        return "spherical"
    if s.startswith("RUB") or s.startswith("RevoluteUnbounded"):
        return "continuous"
    if s in ("RX", "RY", "RZ") or s == "RevoluteUnaligned":
        return "revolute"
    if s in ("PX", "PY", "PZ") or s == "PrismaticUnaligned":
        return "prismatic"
    return None


class PinocchioMap:
    """Converts configurations, velocity-like vectors, joint-space matrices and Jacobians.

    Joints are matched by name; the free-flyer root must be called ``root_joint`` in both models
    (which is what ``treedyn.Model.from_urdf(..., floating_base=True)`` and
    ``pinocchio.buildModelFromUrdf(path, pinocchio.JointModelFreeFlyer())`` produce).

    Args:
        td_model: a :class:`treedyn.Model`.
        pin_model: a ``pinocchio.Model`` (only its attributes are read).

    Raises:
        ValueError: a joint exists in one model but not the other, a joint has a different type or
            dimension in the two models, a joint is a mimic joint in one model only or follows
            another primary, multiplier or offset, or the total ``nq``/``nv`` disagree.
        NotImplementedError: a joint type this map cannot convert (e.g. a Pinocchio ZYX spherical
            or composite joint, or a treedyn planar joint whose plane normal is not the joint
            frame's z axis, which Pinocchio cannot represent: its URDF parser ignores the axis).

    Attributes:
        td_model, pin_model: the two models.
        joints: list of :class:`JointMap`, in treedyn's joint order (mimic joints left out: they
            have no coordinates).
        mimic_joints: the names of the mimic joints (checked to agree in both models).
        nq, nv: treedyn's ``nq`` and ``nv``; pin_nq: Pinocchio's ``nq`` (nv is shared).
        v_perm: integer array (nv,) with ``v_pin = v_td[v_perm]`` (free-flyer halves included).
        v_perm_inv: integer array (nv,) with ``v_td = v_pin[v_perm_inv]``.
    """

    def __init__(self, td_model: Any, pin_model: Any) -> None:
        self.td_model = td_model
        self.pin_model = pin_model
        self.nq = int(td_model.nq)
        self.nv = int(td_model.nv)
        self.pin_nq = int(pin_model.nq)

        pin_names = list(pin_model.names)
        pin_index = {n: i for i, n in enumerate(pin_names) if i > 0}  # 0 is "universe"
        td_names = list(td_model.joint_names)
        td_types = list(td_model.joint_types)

        missing_in_pin = [n for n in td_names if n not in pin_index]
        missing_in_td = [n for n in pin_index if n not in set(td_names)]
        if missing_in_pin or missing_in_td:
            raise ValueError(
                "joint sets differ between the treedyn and Pinocchio models: "
                f"only in treedyn: {missing_in_pin}, only in Pinocchio: {missing_in_td} "
                "(load both with the same floating-base choice)"
            )

        td_mimics = {j: (p, m, o) for j, p, m, o in getattr(td_model, "mimic_joints", [])}
        pin_mimics = {}
        for k, jid in enumerate(getattr(pin_model, "mimicking_joints", [])):
            primary = int(pin_model.mimicked_joints[k])
            pj = pin_model.joints[int(jid)].extract()
            pin_mimics[pin_names[int(jid)]] = (pin_names[primary], float(pj.scaling), float(pj.offset))
        self.mimic_joints = sorted(td_mimics)
        joints = []
        for name, kind in zip(td_names, td_types):
            kind = _MJCF_KINDS.get(kind, kind)
            pid = pin_index[name]
            pj = pin_model.joints[pid]
            shortname = pj.shortname()
            if name in td_mimics or name in pin_mimics or shortname == "JointModelMimic":
                self._check_mimic(name, td_mimics.get(name), pin_mimics.get(name))
                continue  # no coordinate of its own in either model
            pkind = _pin_kind(shortname)
            if kind not in _DIMS:
                raise NotImplementedError(f"joint '{name}': treedyn joint type '{kind}' is not supported")
            if pkind is None:
                raise NotImplementedError(f"joint '{name}': Pinocchio joint type {shortname} is not supported")
            if pkind != kind:
                raise ValueError(
                    f"joint '{name}' has type '{kind}' in treedyn but {shortname} ('{pkind}') in Pinocchio"
                )
            td_nq, td_nv = (int(d) for d in td_model.joint_dims(name))
            want_td_nq, want_pin_nq, want_nv = _DIMS[kind]
            if (td_nq, td_nv) != (want_td_nq, want_nv) or (int(pj.nq), int(pj.nv)) != (want_pin_nq, want_nv):
                raise ValueError(
                    f"joint '{name}' ({kind}): dimensions differ: treedyn (nq, nv) = ({td_nq}, {td_nv}), "
                    f"Pinocchio (nq, nv) = ({pj.nq}, {pj.nv}), expected ({want_td_nq}, {want_nv}) and "
                    f"({want_pin_nq}, {want_nv})"
                )
            joints.append(
                JointMap(
                    name=name,
                    kind=kind,
                    td_iq=int(td_model.q_index(name)),
                    td_iv=int(td_model.v_index(name)),
                    pin_iq=int(pj.idx_q),
                    pin_iv=int(pj.idx_v),
                    td_nq=td_nq,
                    pin_nq=want_pin_nq,
                    nv=want_nv,
                    pin_id=pid,
                )
            )
        self.joints = joints

        if sum(j.nv for j in joints) != self.nv or self.nv != int(pin_model.nv):
            raise ValueError(f"nv differs: treedyn {self.nv}, Pinocchio {pin_model.nv}")
        if sum(j.td_nq for j in joints) != self.nq or sum(j.pin_nq for j in joints) != self.pin_nq:
            raise ValueError(f"nq inconsistent: treedyn {self.nq}, Pinocchio {self.pin_nq}")

        perm = np.empty(self.nv, dtype=np.intp)
        for j in joints:
            src = np.arange(j.td_iv, j.td_iv + j.nv)
            if j.kind == "floating":
                src = np.concatenate([src[3:], src[:3]])  # [ω; v] -> [v; ω]
            perm[j.pin_iv : j.pin_iv + j.nv] = src
        if sorted(perm.tolist()) != list(range(self.nv)):
            raise ValueError("velocity indices of the two models do not form a permutation")
        self.v_perm = perm
        self.v_perm_inv = np.argsort(perm)

        for j in joints:
            if j.kind == "planar":
                self._check_planar_normal(j)

    # ------------------------------------------------------------------ helpers

    @staticmethod
    def _check_mimic(name: str, td: tuple | None, pin: tuple | None) -> None:
        """Joint ``name`` is a mimic joint in both models, of the same primary with the same
        multiplier and offset; ValueError naming what differs otherwise."""
        if td is None:
            raise ValueError(
                f"joint '{name}' is a mimic joint in Pinocchio (built with mimic=True) but independent in treedyn: "
                "load the treedyn model with mimic=True too"
            )
        if pin is None:
            raise ValueError(
                f"joint '{name}' is a mimic joint in treedyn (loaded with mimic=True) but not in Pinocchio: build "
                "Pinocchio's with pinocchio.buildModelFromUrdf(path, mimic=True)"
            )
        if td[0] != pin[0] or not np.allclose(td[1:], pin[1:], rtol=1e-12, atol=1e-12):
            raise ValueError(
                f"mimic joint '{name}': treedyn has q = {td[1]:g} q_{td[0]} + {td[2]:g}, Pinocchio "
                f"q = {pin[1]:g} q_{pin[0]} + {pin[2]:g}"
            )

    def _check_planar_normal(self, j: JointMap) -> None:
        """Pinocchio's planar joint always moves in the joint frame's xy plane; check treedyn's does too."""
        m = self.td_model
        names = list(m.joint_names)
        body = list(m.body_names)[names.index(j.name) + 1]  # body k is moved by joint k-1
        jac = np.asarray(m.jacobian(m.neutral(), body, reference="local"))[:, j.td_iv : j.td_iv + 3]
        # columns (vx, vy, ω) as [angular; linear]: x translation, y translation, z rotation
        expected = np.zeros((6, 3))
        expected[3, 0] = expected[4, 1] = expected[2, 2] = 1.0
        if not np.allclose(jac, expected, atol=1e-12):
            raise NotImplementedError(
                f"planar joint '{j.name}': its plane normal is not the joint frame's z axis; Pinocchio's "
                "URDF parser ignores the planar axis, so the two models differ"
            )

    def _check_last(self, x: Any, n: int, what: str) -> np.ndarray:
        """``x`` as a float array of shape ``(..., n)``; ValueError otherwise."""
        x = np.asarray(x, dtype=float)
        if x.ndim == 0 or x.shape[-1] != n:
            raise ValueError(f"{what}: expected last dimension {n}, got shape {x.shape}")
        return x

    # ------------------------------------------------------------ configurations

    def q_to_pin(self, q: Any) -> np.ndarray:
        """treedyn configuration ``(..., nq)`` -> Pinocchio configuration ``(..., pin_nq)``.

        Free-flyer and ball-joint quaternions go from ``(w, x, y, z)`` to ``(x, y, z, w)``;
        continuous joint angles θ become ``(cos θ, sin θ)``; planar ``(x, y, θ)`` becomes
        ``(x, y, cos θ, sin θ)``.
        """
        q = self._check_last(q, self.nq, "q")
        out = np.empty(q.shape[:-1] + (self.pin_nq,))
        for j in self.joints:
            s = q[..., j.td_iq : j.td_iq + j.td_nq]
            d = out[..., j.pin_iq : j.pin_iq + j.pin_nq]
            if j.kind == "floating":
                d[..., :3] = s[..., :3]
                d[..., 3:6] = s[..., 4:7]
                d[..., 6] = s[..., 3]
            elif j.kind == "spherical":
                d[..., :3] = s[..., 1:4]
                d[..., 3] = s[..., 0]
            elif j.kind == "continuous":
                d[..., 0] = np.cos(s[..., 0])
                d[..., 1] = np.sin(s[..., 0])
            elif j.kind == "planar":
                d[..., :2] = s[..., :2]
                d[..., 2] = np.cos(s[..., 2])
                d[..., 3] = np.sin(s[..., 2])
            else:
                d[...] = s
        return out

    def q_from_pin(self, q_pin: Any) -> np.ndarray:
        """Pinocchio configuration ``(..., pin_nq)`` -> treedyn configuration ``(..., nq)``.

        Quaternions go from ``(x, y, z, w)`` to ``(w, x, y, z)`` (not renormalised); ``(cos θ, sin θ)``
        pairs become ``θ = atan2(sin, cos)`` in ``(-π, π]``.
        """
        qp = self._check_last(q_pin, self.pin_nq, "q_pin")
        out = np.empty(qp.shape[:-1] + (self.nq,))
        for j in self.joints:
            s = qp[..., j.pin_iq : j.pin_iq + j.pin_nq]
            d = out[..., j.td_iq : j.td_iq + j.td_nq]
            if j.kind == "floating":
                d[..., :3] = s[..., :3]
                d[..., 3] = s[..., 6]
                d[..., 4:7] = s[..., 3:6]
            elif j.kind == "spherical":
                d[..., 0] = s[..., 3]
                d[..., 1:4] = s[..., :3]
            elif j.kind == "continuous":
                d[..., 0] = np.arctan2(s[..., 1], s[..., 0])
            elif j.kind == "planar":
                d[..., :2] = s[..., :2]
                d[..., 2] = np.arctan2(s[..., 3], s[..., 2])
            else:
                d[...] = s
        return out

    # ------------------------------------------------------- velocity-like vectors

    def v_to_pin(self, v: Any) -> np.ndarray:
        """treedyn velocity, acceleration or generalized force ``(..., nv)`` -> Pinocchio ``(..., nv)``."""
        v = self._check_last(v, self.nv, "v")
        return v[..., self.v_perm]

    def v_from_pin(self, v_pin: Any) -> np.ndarray:
        """Pinocchio velocity, acceleration or generalized force ``(..., nv)`` -> treedyn ``(..., nv)``."""
        v = self._check_last(v_pin, self.nv, "v_pin")
        return v[..., self.v_perm_inv]

    # ----------------------------------------------------------------- matrices

    def _check_square(self, m: Any, what: str) -> np.ndarray:
        """``m`` as a float array of shape ``(nv, nv)``; ValueError otherwise."""
        m = np.asarray(m, dtype=float)
        if m.shape != (self.nv, self.nv):
            raise ValueError(f"{what}: expected shape ({self.nv}, {self.nv}), got {m.shape}")
        return m

    def matrix_to_pin(self, M: Any) -> np.ndarray:
        """treedyn joint-space matrix ``(nv, nv)`` (M, C, M⁻¹, ...) -> Pinocchio ordering ``(nv, nv)``.

        Valid for any matrix mapping velocity-like vectors to velocity-like vectors
        (``τ = M a``, ``τ = C v``, ``a = M⁻¹ τ``): ``M_pin = P M Pᵀ`` with ``v_pin = P v``.
        """
        M = self._check_square(M, "M")
        return M[np.ix_(self.v_perm, self.v_perm)]

    def matrix_from_pin(self, M_pin: Any) -> np.ndarray:
        """Pinocchio joint-space matrix ``(nv, nv)`` -> treedyn ordering ``(nv, nv)``.

        Pinocchio's ``crba`` only fills the upper triangle of ``data.M``: symmetrise it first.
        """
        M = self._check_square(M_pin, "M_pin")
        return M[np.ix_(self.v_perm_inv, self.v_perm_inv)]

    # ---------------------------------------------------------------- Jacobians

    def jacobian_from_pin(self, J_pin: Any) -> np.ndarray:
        """Pinocchio Jacobian ``(6, nv)`` (rows ``[linear; angular]``) -> treedyn ``(6, nv)`` (rows ``[angular; linear]``).

        The reference frame is unchanged: ``pin.LOCAL`` ↔ ``"local"``, ``pin.WORLD`` ↔ ``"world"``,
        ``pin.LOCAL_WORLD_ALIGNED`` ↔ ``"local_world_aligned"``.
        """
        J = np.asarray(J_pin, dtype=float)
        if J.shape != (6, self.nv):
            raise ValueError(f"J_pin: expected shape (6, {self.nv}), got {J.shape}")
        return np.concatenate([J[3:], J[:3]], axis=0)[:, self.v_perm_inv]

    def jacobian_to_pin(self, J: Any) -> np.ndarray:
        """treedyn Jacobian ``(6, nv)`` (rows ``[angular; linear]``) -> Pinocchio ``(6, nv)`` (rows ``[linear; angular]``)."""
        J = np.asarray(J, dtype=float)
        if J.shape != (6, self.nv):
            raise ValueError(f"J: expected shape (6, {self.nv}), got {J.shape}")
        return np.concatenate([J[3:], J[:3]], axis=0)[:, self.v_perm]

    # -------------------------------------------------------------- constraints

    def constraint_models(self, constraints: Any) -> Any:
        """Pinocchio's ``StdVec_RigidConstraintModel`` for a list of :class:`treedyn.Constraint`.

        Each in ``LOCAL_WORLD_ALIGNED``, with the same anchor and Baumgarte gains (a point or weld
        without an anchor is given the identity, which only a ``kp > 0`` would read). Pass the
        result, with one ``createData()`` per model, to ``pin.initConstraintDynamics``,
        ``pin.constraintDynamics``, ``pin.impulseDynamics``,
        ``pin.computeConstraintDynamicsDerivatives``.
        """
        pin = require("pinocchio", extra="pinocchio", purpose="PinocchioMap.constraint_models")

        pm = self.pin_model
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        out = pin.StdVec_RigidConstraintModel()

        def frame(name: str) -> Any:
            if not pm.existFrame(name):
                raise ValueError(f"the Pinocchio model has no frame named '{name}'")
            return pm.frames[pm.getFrameId(name)]

        for c in constraints:
            anchor = c.anchor
            if c.kind == "loop":
                fa, fb = (frame(n) for n in c.frames)
                offset = pin.SE3(np.eye(3), np.asarray(anchor if anchor is not None else np.zeros(3), dtype=float))
                cm = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, pm, fb.parentJoint, fb.placement,
                                              fa.parentJoint, fa.placement * offset, lwa)
            else:
                f = frame(c.frames[0])
                if anchor is None:
                    a = pin.SE3.Identity()
                elif c.kind == "weld":
                    a = pin.SE3(np.asarray(anchor, dtype=float))
                else:
                    a = pin.SE3(np.eye(3), np.asarray(anchor, dtype=float))
                kind = pin.ContactType.CONTACT_6D if c.kind == "weld" else pin.ContactType.CONTACT_3D
                cm = pin.RigidConstraintModel(kind, pm, f.parentJoint, f.placement, 0, a, lwa)
            if c.kp != 0.0 or c.kd != 0.0:
                cm.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(float(c.kp), float(c.kd)))
            out.append(cm)
        return out

    def constraint_rows_from_pin(self, x: Any, constraints: Any) -> np.ndarray:
        """Pinocchio constraint rows (λ, impulses, ``dlambda_d*``: ``(m,)`` or ``(m, nv)``) -> treedyn's.

        A weld's six rows go from ``[f; n]`` to ``[n; f]``; the columns of a 2-D array (tangent
        coordinates) are mapped as :meth:`v_from_pin` maps a vector.
        """
        x = np.asarray(x, dtype=float)
        perm, r = [], 0
        for c in constraints:
            rows = c.rows
            perm.extend(range(r + 3, r + 6) if rows == 6 else ())
            perm.extend(range(r, r + 3))
            r += rows
        if x.shape[0] != r:
            raise ValueError(f"expected {r} constraint rows, got shape {x.shape}")
        out = x[perm]
        if out.ndim == 2:
            if out.shape[1] != self.nv:
                raise ValueError(f"expected {self.nv} columns, got shape {x.shape}")
            out = out[:, self.v_perm_inv]
        return out

    # ---------------------------------------------------------- external forces

    def fext_to_pin(self, wrenches: Mapping[str, Any]) -> list:
        """Build Pinocchio's ``fext`` from treedyn's dict form of external wrenches.

        Args:
            wrenches: ``{link name: wrench (6,)}``, each wrench ``[n; f]`` expressed in that link's
                frame (treedyn's ``f_ext`` dict form).

        Returns:
            A list of ``pinocchio.Force`` of length ``pin_model.njoints``, one per Pinocchio joint,
            each expressed in that joint's frame (entry 0, the universe, stays zero). A link's
            wrench is moved to the frame of its parent joint with the (static) placement of the
            link frame in that joint frame; wrenches on links sharing a joint are summed.

        Raises:
            ValueError: a link name has no Pinocchio ``BODY`` frame, or a wrench is not (6,).
        """
        pin = require("pinocchio", extra="pinocchio", purpose="PinocchioMap.fext_to_pin")  # lazy: for pin.Force

        pm = self.pin_model
        fext = [pin.Force.Zero() for _ in range(pm.njoints)]
        for link, w in wrenches.items():
            w = np.asarray(w, dtype=float)
            if w.shape != (6,):
                raise ValueError(f"wrench on link '{link}': expected shape (6,), got {w.shape}")
            if not pm.existFrame(link, pin.FrameType.BODY):
                raise ValueError(f"link '{link}' has no BODY frame in the Pinocchio model")
            frame = pm.frames[pm.getFrameId(link, pin.FrameType.BODY)]
            jid = frame.parentJoint if hasattr(frame, "parentJoint") else frame.parent  # Pinocchio 3 / 2
            # frame.placement is the link frame in its joint's frame: jXf* maps the link wrench there
            fext[jid] = fext[jid] + frame.placement.act(pin.Force(motion_to_pin(w)))
        return fext


# ------------------------------------------------------------- building a Pinocchio model


def _numbers(el: Any, attr: str, n: int, default: float) -> np.ndarray:
    """``n`` floats of attribute ``attr`` of element ``el`` (``default`` each when absent)."""
    text = el.get(attr) if el is not None else None
    if text is None:
        return np.full(n, default)
    x = np.array([float(t) for t in text.split()])
    if x.shape != (n,):
        raise ValueError(f"URDF: attribute {attr}=\"{text}\" must hold {n} numbers")
    return x


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: ``Rz(yaw) Ry(pitch) Rx(roll)``."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    return rz @ ry @ rx


def pinocchio_model_from_urdf(path_or_xml: str | os.PathLike, floating_base: bool = False) -> Any:
    """The ``pinocchio.Model`` of a URDF, built joint by joint with Pinocchio's model API.

    For URDFs that ``pinocchio.buildModelFromUrdf`` refuses: its parser (urdfdom) does not know
    pybullet's ``type="spherical"``, which becomes a ``JointModelSpherical`` here (the URDF's axis
    and limits of a ball joint are ignored, as :meth:`treedyn.Model.from_urdf` ignores them). The
    other joint types map as Pinocchio's parser maps them: revolute to ``JointModelRX/RY/RZ`` (or
    ``RevoluteUnaligned``), continuous to ``JointModelRUBX/RUBY/RUBZ`` (or
    ``RevoluteUnboundedUnaligned``), prismatic to ``JointModelPX/PY/PZ`` (or
    ``PrismaticUnaligned``), planar to ``JointModelPlanar`` and floating to
    ``JointModelFreeFlyer``; a fixed joint welds its child link to the parent joint's body. Every
    link's inertia is appended to its joint; every link gets a ``BODY`` frame, every moving joint a
    ``JOINT`` frame and every fixed joint a ``FIXED_JOINT`` frame. Joint limits, dynamics and mimic
    couplings are not copied (mimic joints stay independent, as in treedyn).

    Args:
        path_or_xml: a URDF file path or the URDF text.
        floating_base: attach the root link by a ``JointModelFreeFlyer`` named ``root_joint`` (as
            ``treedyn.Model.from_urdf(..., floating_base=True)`` does).

    Returns:
        A ``pinocchio.Model`` with the default gravity (0, 0, -9.81); :class:`PinocchioMap` maps it
        to the treedyn model of the same URDF.

    Raises:
        ValueError: the text is not a URDF robot with exactly one root link, or a joint's type is
            unknown.
    """
    import xml.etree.ElementTree as ET

    pin = require("pinocchio", extra="pinocchio", purpose="pinocchio_model_from_urdf")  # lazy: this function and fext_to_pin

    text = os.fspath(path_or_xml)
    if not text.lstrip("\ufeff \t\r\n").startswith("<"):
        with open(text, encoding="utf-8") as f:
            text = f.read()
    robot = ET.fromstring(text.lstrip("\ufeff"))
    if robot.tag != "robot":
        raise ValueError(f"URDF: the root element is <{robot.tag}>, not <robot>")
    links = {link.get("name"): link for link in robot.findall("link")}
    joints = robot.findall("joint")
    children: dict[str, list] = {name: [] for name in links}
    has_parent = set()
    for j in joints:
        children[j.find("parent").get("link")].append(j)
        has_parent.add(j.find("child").get("link"))
    roots = [name for name in links if name not in has_parent]
    if len(roots) != 1:
        raise ValueError(f"URDF: expected one root link, found {roots}")

    def se3(origin: Any) -> Any:
        return pin.SE3(_rpy_matrix(_numbers(origin, "rpy", 3, 0.0)), _numbers(origin, "xyz", 3, 0.0))

    def inertia(link: Any) -> Any:
        el = link.find("inertial")
        if el is None:
            return None
        mass = float(el.find("mass").get("value", "0")) if el.find("mass") is not None else 0.0
        t = el.find("inertia")
        ((xx, xy, xz), (yy, yz, zz)) = (
            [float(t.get(k, "0")) if t is not None else 0.0 for k in keys] for keys in (("ixx", "ixy", "ixz"), ("iyy", "iyz", "izz"))
        )
        frame = se3(el.find("origin"))
        i_c = frame.rotation @ np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]) @ frame.rotation.T
        return pin.Inertia(mass, frame.translation, i_c)

    def joint_model(kind: str, axis: np.ndarray, name: str) -> Any:
        if kind == "spherical":
            return pin.JointModelSpherical()
        if kind == "floating":
            return pin.JointModelFreeFlyer()
        if kind == "planar":
            return pin.JointModelPlanar()
        unit = [k for k in range(3) if np.array_equal(axis, np.eye(3)[k])]
        prefix = {"revolute": "R", "continuous": "RUB", "prismatic": "P"}.get(kind)
        if prefix is None:
            raise ValueError(f"URDF: joint '{name}' has the unknown type '{kind}'")
        if unit:
            return getattr(pin, f"JointModel{prefix}{'XYZ'[unit[0]]}")()
        unaligned = {"R": "RevoluteUnaligned", "RUB": "RevoluteUnboundedUnaligned", "P": "PrismaticUnaligned"}[prefix]
        return getattr(pin, f"JointModel{unaligned}")(axis)

    model = pin.Model()
    model.name = robot.get("name", "")
    joint, frame = 0, 0
    if floating_base:
        joint = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
        frame = model.addJointFrame(joint, 0)
    # depth first from the root, children in document order, joints numbered when reached (so that
    # every subtree is a contiguous range of joints and of v, as Pinocchio's algorithms assume).
    # Stack entries: (the URDF joint reaching a link, or None for the root; the Pinocchio joint the
    # link hangs from; the placement of that URDF joint's parent link in it; the parent's frame)
    stack: list = [(None, joint, pin.SE3.Identity(), frame)]
    while stack:
        j, joint, placement, parent_frame = stack.pop()
        if j is None:
            name = roots[0]
        else:
            kind, jname, name = j.get("type"), j.get("name"), j.find("child").get("link")
            placement = placement * se3(j.find("origin"))  # the URDF joint frame, the child link's
            if kind == "fixed":
                parent_frame = model.addFrame(pin.Frame(jname, joint, parent_frame, placement, pin.FrameType.FIXED_JOINT), False)
            else:
                axis = _numbers(j.find("axis"), "xyz", 3, 0.0) if j.find("axis") is not None else np.array([1.0, 0.0, 0.0])
                norm = np.linalg.norm(axis)
                axis = axis / norm if norm > 0 else np.array([1.0, 0.0, 0.0])
                joint = model.addJoint(joint, joint_model(kind, axis, jname), placement, jname)
                parent_frame = model.addJointFrame(joint, parent_frame)
                placement = pin.SE3.Identity()
        body_inertia = inertia(links[name])
        if body_inertia is not None:
            model.appendBodyToJoint(joint, body_inertia, placement)
        frame = model.addBodyFrame(name, joint, placement, parent_frame)
        for child in reversed(children[name]):
            stack.append((child, joint, placement, frame))
    return model

