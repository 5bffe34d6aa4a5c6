"""Convert states and results between treedyn and `Pinocchio <https://github.com/stack-of-tasks/pinocchio>`_.

This module is meant for users migrating from Pinocchio and for cross-checking the two
libraries. It never imports :mod:`pinocchio` at import time: :class:`PinocchioMap` only reads
attributes of the Pinocchio model object it is given (``names``, ``joints``, ``nq``, ``nv``,
``frames``), and only :meth:`PinocchioMap.fext_to_pin` imports ``pinocchio`` (lazily) to build
``pinocchio.Force`` objects.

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
joint order                 treedyn's                            Pinocchio's (matched by name)
==========================  ==================================  ==================================

Two definitions differ and are *not* converted here: Pinocchio's ``centerOfMass`` and
``computePotentialEnergy`` leave out the links welded to the universe in a fixed-base model
(their inertia is ``pin_model.inertias[0]``), whereas treedyn's ``center_of_mass``,
``potential_energy`` and ``total_mass`` count every link. With ``I0 = pin_model.inertias[0]``,
treedyn's CoM is ``(data.mass[0] * com_pin + I0.mass * I0.lever) / (data.mass[0] + I0.mass)``
and its potential energy is ``pe_pin - I0.mass * gravity · I0.lever``. Floating-base models
agree directly (``I0`` is zero).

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

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

__all__ = ["PinocchioMap", "JointMap", "motion_to_pin", "motion_from_pin"]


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
        kind: ``"revolute"``, ``"prismatic"``, ``"continuous"``, ``"floating"`` or ``"planar"``.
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
}


def _pin_kind(shortname: str) -> str | None:
    """Classify a Pinocchio joint by its ``shortname()`` (e.g. ``JointModelRUBZ``); None if unsupported."""
    s = shortname[len("JointModel"):] if shortname.startswith("JointModel") else shortname
    if s == "FreeFlyer":
        return "floating"
    if s == "Planar":
        return "planar"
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
            dimension in the two models, or the total ``nq``/``nv`` disagree.
        NotImplementedError: a joint type this map cannot convert (e.g. a Pinocchio spherical or
            composite joint, or a treedyn planar joint whose plane normal is not the joint
            frame's z axis, which Pinocchio cannot represent: its URDF parser ignores the axis).

    Attributes:
        td_model, pin_model: the two models.
        joints: list of :class:`JointMap`, in treedyn's joint order.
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

        joints = []
        for name, kind in zip(td_names, td_types):
            pid = pin_index[name]
            pj = pin_model.joints[pid]
            shortname = pj.shortname()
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

        Free-flyer quaternions go from ``(w, x, y, z)`` to ``(x, y, z, w)``; continuous joint angles
        θ become ``(cos θ, sin θ)``; planar ``(x, y, θ)`` becomes ``(x, y, cos θ, sin θ)``.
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
        import pinocchio as pin  # lazy: only needed to create pin.Force objects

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
