"""Convert states and results between treedyn and `MuJoCo <https://mujoco.org>`_.

A model read from MJCF (:meth:`treedyn.Model.from_mjcf`) has MuJoCo's coordinates in MuJoCo's
order: ``q`` is ``qpos`` exactly, and ``v`` is ``qvel`` for every joint but the free joint.
Only the free joint's velocity-like vectors differ, and their conversion depends on the body's
orientation ``R`` (read from ``q``), so every conversion of a velocity-like quantity takes ``q``:

==========================  ======================================  =================================
quantity (free joint, 6)    treedyn                                 MuJoCo
==========================  ======================================  =================================
``q`` (7,)                  ``[x, y, z, qw, qx, qy, qz]`` (world)    same (``qpos``)
``v`` (6,)                  ``[ω; v_b]``, body frame                 ``[v_w; ω]``: ``v_w = R v_b`` world,
                                                                    ω body frame (``qvel``)
``a`` = dv/dt (6,)          ``[ω̇; v̇_b]``                           ``[a_w; ω̇]`` with
                                                                    ``a_w = R (v̇_b + ω × v_b)`` (``qacc``)
``τ`` (6,)                  ``[n; f_b]``, body frame                 ``[f_w; n]``: ``f_w = R f_b`` (``qfrc_*``)
hinge, slide, ball          same                                    same
==========================  ======================================  =================================

With ``T(q)`` the matrix of ``v = T qvel`` (identity but for the free joints' blocks), joint-space
matrices map as ``M_mj = Tᵀ M T`` (the mass matrix, ``mj_fullM``, armature included) and
Jacobian columns as ``J_mj = J T``. Applied to treedyn's ``frame_jacobian(q, frame,
"local_world_aligned")`` (rows ``[ω; v]`` in world axes of a frame's origin), rows 3:6 and 0:3 of
:meth:`MujocoMap.jacobian_to_mujoco` are MuJoCo's ``mj_jac`` ``jacp`` and ``jacr`` at that point.

This module never imports :mod:`mujoco`: :class:`MujocoMap` only reads attributes of the MuJoCo
model it may be given (``nq``, ``nv``, ``njnt``, ``jnt_type``, ``jnt_qposadr``, ``jnt_dofadr``,
``joint(i).name``) to check that the two models line up.

Example::

    import mujoco
    import treedyn as td
    from treedyn.interop.mujoco import MujocoMap

    model = td.Model.from_mjcf("humanoid.xml")
    m = mujoco.MjModel.from_xml_path("humanoid.xml")
    mmap = MujocoMap(model, m)
    d = mujoco.MjData(m)
    d.qpos[:] = q                      # treedyn's q is qpos
    d.qvel[:] = mmap.v_to_mujoco(q, v)
    d.qacc[:] = mmap.a_to_mujoco(q, v, a)
    mujoco.mj_inverse(m, d)            # (passive forces and constraints disabled)
    tau = mmap.tau_from_mujoco(q, d.qfrc_inverse)   # equals model.rnea(q, v, a)
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["MujocoMap"]


def _rotation(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion (w, x, y, z), normalised first (as MuJoCo does)."""
    w, x, y, z = np.asarray(quat, dtype=np.float64) / np.linalg.norm(quat)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


# MuJoCo's mjtJoint values
_MJ_TYPES = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}


class MujocoMap:
    """Converts states, joint forces, joint-space matrices and Jacobians of a model read from MJCF.

    Args:
        td_model: a :class:`treedyn.Model` read by :meth:`treedyn.Model.from_mjcf`.
        mj_model: optionally, the ``mujoco.MjModel`` of the same file, checked to line up
            (same nq and nv, joint by joint the same type, name and addresses).

    Raises:
        ValueError: the treedyn model has joint types MuJoCo does not (a URDF planar joint), or
            mimic joints (loaded with ``mimic=True``: its q and v hold the independent
            coordinates only, MuJoCo's qpos and qvel every joint), or the two models do not line
            up (naming the first joint that differs, or a free joint whose initial configuration is not
            MuJoCo's ``qpos0``, where q would not be qpos).

    Attributes:
        td_model, mj_model: the models.
        nq, nv: the sizes (shared by both).
        free: list of ``(iq, iv)``, the first q and v index of every free joint.
    """

    def __init__(self, td_model: Any, mj_model: Any = None) -> None:
        self.td_model = td_model
        self.mj_model = mj_model
        self.nq, self.nv = int(td_model.nq), int(td_model.nv)
        mimics = list(getattr(td_model, "mimic_joints", []))
        if mimics:
            raise ValueError(
                f"the treedyn model has mimic joints ({', '.join(repr(m[0]) for m in mimics)}): its q (nq={self.nq}) and "
                f"v (nv={self.nv}) are the independent coordinates, MuJoCo's qpos and qvel hold every joint "
                f"(nq_tree={td_model.nq_tree}); map them yourself with qpos = model.tree_configuration(q), "
                "qvel = model.coupling_matrix @ v and M = Gᵀ M_mj G (G = model.coupling_matrix), or load "
                "the MJCF without mimic=True"
            )
        names, types = list(td_model.joint_names), list(td_model.joint_types)
        self.free: list[tuple[int, int]] = []
        for name, kind in zip(names, types):
            if kind not in ("hinge", "slide", "ball", "free", "revolute", "continuous", "prismatic", "floating"):
                raise ValueError(f"joint '{name}' is a {kind} joint, which MuJoCo has not")
            if kind in ("free", "floating"):
                self.free.append((td_model.q_index(name), td_model.v_index(name)))
        if mj_model is None:
            return
        if (int(mj_model.nq), int(mj_model.nv)) != (self.nq, self.nv):
            raise ValueError(f"the MuJoCo model has nq={mj_model.nq}, nv={mj_model.nv}; treedyn's nq={self.nq}, nv={self.nv}")
        if int(mj_model.njnt) != len(names):
            raise ValueError(f"the MuJoCo model has {mj_model.njnt} joints, treedyn's {len(names)}")
        td_kind = {"revolute": "hinge", "continuous": "hinge", "prismatic": "slide", "floating": "free"}
        # q is qpos only where both place a free body's frame alike (another file, or a free body
        # aligned to its inertial frame whose principal axes were signed otherwise: the reader
        # takes MuJoCo's, this check says so if they ever differ); `difference` takes q and −q alike
        q0 = np.asarray(td_model.initial_configuration, dtype=float)
        dq0 = np.asarray(td_model.difference(q0, np.asarray(mj_model.qpos0, dtype=float))) if self.free else None
        for j, (name, kind) in enumerate(zip(names, types)):
            mj_name = mj_model.joint(j).name or f"joint{j}"
            mj_kind = _MJ_TYPES.get(int(mj_model.jnt_type[j]), "?")
            iq, iv = td_model.q_index(name), td_model.v_index(name)
            if (mj_name, mj_kind, int(mj_model.jnt_qposadr[j]), int(mj_model.jnt_dofadr[j])) != (
                name, td_kind.get(kind, kind), iq, iv
            ):
                raise ValueError(
                    f"joint {j}: MuJoCo's is '{mj_name}' ({mj_kind}, qpos {mj_model.jnt_qposadr[j]}, dof "
                    f"{mj_model.jnt_dofadr[j]}), treedyn's '{name}' ({kind}, q {iq}, v {iv})"
                )
            if kind in ("free", "floating") and np.abs(dq0[iv:iv + 6]).max() > 1e-9:
                ours, theirs = q0[iq:iq + 7], np.asarray(mj_model.qpos0, dtype=float)[iq:iq + 7]
                raise ValueError(
                    f"free joint '{name}': treedyn's initial configuration {np.round(ours, 6).tolist()} is not MuJoCo's "
                    f"qpos0 {np.round(theirs, 6).tolist()}: the two place its body's frame differently (another file, or "
                    "a body aligned to its inertial frame, align=\"true\" or compiler alignfree, whose principal axes "
                    "the two sign differently), so q is not qpos for it"
                )

    def _vec(self, x: Any, n: int, what: str) -> np.ndarray:
        a = np.array(x, dtype=np.float64)
        if a.shape != (n,):
            raise ValueError(f"{what} must have shape ({n},), got {a.shape}")
        return a

    def _rotations(self, q: Any) -> list[np.ndarray]:
        q = self._vec(q, self.nq, "q")
        return [_rotation(q[iq + 3: iq + 7]) for iq, _ in self.free]

    def transform(self, q: Any) -> np.ndarray:
        """``T(q)`` (nv, nv) with ``v = T qvel``: the identity but for each free joint's block
        ``[[0, I], [Rᵀ, 0]]``."""
        t = np.eye(self.nv)
        for (_, iv), r in zip(self.free, self._rotations(q)):
            t[iv: iv + 6, iv: iv + 6] = 0.0
            t[iv: iv + 3, iv + 3: iv + 6] = np.eye(3)
            t[iv + 3: iv + 6, iv: iv + 3] = r.T
        return t

    def q_to_mujoco(self, q: Any) -> np.ndarray:
        """qpos (nq,) of treedyn's q (nq,): the same numbers."""
        return self._vec(q, self.nq, "q")

    def q_from_mujoco(self, qpos: Any) -> np.ndarray:
        """treedyn's q (nq,) of qpos (nq,): the same numbers."""
        return self._vec(qpos, self.nq, "qpos")

    def _to_mujoco(self, q: Any, x: Any, name: str) -> np.ndarray:
        """A free joint's ``[angular; linear_b]`` (body frame) as MuJoCo's ``[R linear_b; angular]``."""
        out = self._vec(x, self.nv, name)
        src = out.copy()
        for (_, iv), r in zip(self.free, self._rotations(q)):
            out[iv: iv + 3] = r @ src[iv + 3: iv + 6]
            out[iv + 3: iv + 6] = src[iv: iv + 3]
        return out

    def _from_mujoco(self, q: Any, x: Any, name: str) -> np.ndarray:
        """MuJoCo's ``[linear_w; angular]`` of a free joint as treedyn's ``[angular; Rᵀ linear_w]``."""
        out = self._vec(x, self.nv, name)
        src = out.copy()
        for (_, iv), r in zip(self.free, self._rotations(q)):
            out[iv: iv + 3] = src[iv + 3: iv + 6]
            out[iv + 3: iv + 6] = r.T @ src[iv: iv + 3]
        return out

    def v_to_mujoco(self, q: Any, v: Any) -> np.ndarray:
        """qvel (nv,) of treedyn's v (nv,) at q: a free joint's ``[ω; v_b]`` becomes ``[R v_b; ω]``."""
        return self._to_mujoco(q, v, "v")

    def v_from_mujoco(self, q: Any, qvel: Any) -> np.ndarray:
        """treedyn's v (nv,) of qvel (nv,) at q: a free joint's ``[v_w; ω]`` becomes ``[ω; Rᵀ v_w]``."""
        return self._from_mujoco(q, qvel, "qvel")

    def a_to_mujoco(self, q: Any, v: Any, a: Any) -> np.ndarray:
        """qacc (nv,) of treedyn's a = dv/dt (nv,) at (q, v): a free joint's linear part is
        ``R (v̇_b + ω × v_b)`` (the body frame turns)."""
        v = self._vec(v, self.nv, "v")
        out = self._vec(a, self.nv, "a")
        src = out.copy()
        for (_, iv), r in zip(self.free, self._rotations(q)):
            w, vb = v[iv: iv + 3], v[iv + 3: iv + 6]
            out[iv: iv + 3] = r @ (src[iv + 3: iv + 6] + np.cross(w, vb))
            out[iv + 3: iv + 6] = src[iv: iv + 3]
        return out

    def a_from_mujoco(self, q: Any, qvel: Any, qacc: Any) -> np.ndarray:
        """treedyn's a (nv,) of qacc (nv,) at (q, qvel): a free joint's linear part is
        ``Rᵀ a_w − ω × v_b``."""
        qvel = self._vec(qvel, self.nv, "qvel")
        out = self._vec(qacc, self.nv, "qacc")
        src = out.copy()
        for (_, iv), r in zip(self.free, self._rotations(q)):
            w, vb = qvel[iv + 3: iv + 6], r.T @ qvel[iv: iv + 3]
            out[iv: iv + 3] = src[iv + 3: iv + 6]
            out[iv + 3: iv + 6] = r.T @ src[iv: iv + 3] - np.cross(w, vb)
        return out

    def tau_to_mujoco(self, q: Any, tau: Any) -> np.ndarray:
        """MuJoCo's joint forces (qfrc, nv) of treedyn's τ (nv,) at q: a free joint's
        ``[n; f_b]`` becomes ``[R f_b; n]`` (the same power with qvel)."""
        return self._to_mujoco(q, tau, "tau")

    def tau_from_mujoco(self, q: Any, qfrc: Any) -> np.ndarray:
        """treedyn's τ (nv,) of MuJoCo's joint forces (nv,) at q: ``[f_w; n]`` becomes ``[n; Rᵀ f_w]``."""
        return self._from_mujoco(q, qfrc, "qfrc")

    def _square(self, m: Any, what: str) -> np.ndarray:
        a = np.asarray(m, dtype=np.float64)
        if a.shape != (self.nv, self.nv):
            raise ValueError(f"{what} must have shape ({self.nv}, {self.nv}), got {a.shape}")
        return a

    def matrix_to_mujoco(self, q: Any, m: Any) -> np.ndarray:
        """A joint-space matrix (nv, nv) such as M in MuJoCo's coordinates at q: ``Tᵀ M T``."""
        t = self.transform(q)
        return t.T @ self._square(m, "M") @ t

    def matrix_from_mujoco(self, q: Any, m_mj: Any) -> np.ndarray:
        """A joint-space matrix (nv, nv) from MuJoCo's coordinates at q: ``T⁻ᵀ M_mj T⁻¹``."""
        ti = np.linalg.inv(self.transform(q))
        return ti.T @ self._square(m_mj, "M_mj") @ ti

    def jacobian_to_mujoco(self, q: Any, jac: Any) -> np.ndarray:
        """A Jacobian (rows, nv) on treedyn's v into one on qvel at q: ``J T`` (rows unchanged)."""
        j = np.asarray(jac, dtype=np.float64)
        if j.ndim != 2 or j.shape[1] != self.nv:
            raise ValueError(f"the Jacobian must have shape (rows, {self.nv}), got {j.shape}")
        return j @ self.transform(q)

    def jacobian_from_mujoco(self, q: Any, jac_mj: Any) -> np.ndarray:
        """A Jacobian (rows, nv) on qvel into one on treedyn's v at q: ``J_mj T⁻¹``."""
        j = np.asarray(jac_mj, dtype=np.float64)
        if j.ndim != 2 or j.shape[1] != self.nv:
            raise ValueError(f"the Jacobian must have shape (rows, {self.nv}), got {j.shape}")
        return j @ np.linalg.inv(self.transform(q))
