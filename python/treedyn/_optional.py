"""Optional dependencies: every import of a package that is not one of treedyn's own dependencies
goes through :func:`require`, which names the extra that installs it when it is missing.

The extras (``pip install 'treedyn[NAME]'``, declared in pyproject.toml):

========== ============================================ =================================================
extra      packages                                     what needs them
========== ============================================ =================================================
plot       matplotlib                                   ``Trajectory.plot``, ``treedyn simulate --plot``
viewer     trimesh, pycollada, fast-simplification      the HTML replay's meshes (``Trajectory.to_html``)
control    scipy                                        ``treedyn.dlqr``, ``treedyn.control.dare``
mujoco     mujoco                                       MuJoCo itself, for ``treedyn.interop.mujoco``
pinocchio  pin                                          ``treedyn.interop.pinocchio``'s Pinocchio objects
ray        ray                                          Ray, to spread rollouts over machines
all        all of the above
========== ============================================ =================================================
"""

from __future__ import annotations

import importlib
from types import ModuleType

#: extra -> the distributions it installs (the same lists as pyproject.toml's optional-dependencies)
EXTRAS: dict[str, tuple[str, ...]] = {
    "plot": ("matplotlib",),
    "viewer": ("trimesh", "pycollada", "fast-simplification"),
    "control": ("scipy",),
    "identification": ("scipy",),
    "mujoco": ("mujoco",),
    "pinocchio": ("pin",),
    "ray": ("ray",),
}


class MissingExtraError(ImportError):
    """An optional dependency is not installed; the message names the extra that installs it
    (``pip install 'treedyn[plot]'``). ``extra`` holds the extra's name."""

    def __init__(self, message: str, *, name: str, extra: str):
        super().__init__(message, name=name)
        self.extra = extra


def install_hint(extra: str) -> str:
    """The command that installs ``extra``: ``pip install 'treedyn[extra]'``."""
    if extra not in EXTRAS:
        raise ValueError(f"unknown extra '{extra}' (extras: {', '.join(EXTRAS)})")
    return f"pip install 'treedyn[{extra}]'"


def require(module: str, extra: str, purpose: str | None = None) -> ModuleType:
    """Imports and returns ``module`` (e.g. ``"matplotlib.pyplot"``); when it cannot be imported,
    raises :class:`MissingExtraError` naming the package, what needed it (``purpose``, e.g.
    ``"Trajectory.plot"``) and ``pip install 'treedyn[extra]'``."""
    hint = install_hint(extra)
    try:
        return importlib.import_module(module)
    except ImportError as e:
        top = module.split(".")[0]
        who = f"{purpose} needs" if purpose else "treedyn needs"
        raise MissingExtraError(
            f"{who} the optional package '{top}', which is not installed ({e}): {hint}", name=top, extra=extra
        ) from e
