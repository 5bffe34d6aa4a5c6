"""Interoperability with other rigid-body libraries (see :mod:`treedyn.interop.pinocchio` and
:mod:`treedyn.interop.mujoco`)."""
