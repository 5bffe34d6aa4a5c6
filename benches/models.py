"""The benchmark's robot models: names, URDF paths (in the `example-robot-data` wheel) and base type.

Shared by states.py, python_api.py and report.py. Paths are resolved with the running Python's
site-packages, so run these scripts with the venv that has `example-robot-data` and `pin`.
"""

from __future__ import annotations

import os
import sysconfig

# (name, URDF path under .../example-robot-data/robots, floating base)
MODELS = [
    ("panda", "panda_description/urdf/panda.urdf", False),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", False),
    ("tiago_dual", "tiago_description/robots/tiago_dual.urdf", False),
    ("solo12", "solo_description/robots/solo12.urdf", True),
    ("anymal", "anymal_b_simple_description/robots/anymal.urdf", True),
    ("talos_full", "talos_data/robots/talos_full_v2.urdf", True),
    ("g1", "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf", True),
]

# (key, label) in table order; the keys are the names used in every JSON result
ALGORITHMS = [
    ("fk", "forward kinematics"),
    ("jacobian", "frame Jacobian (LOCAL)"),
    ("rnea", "RNEA"),
    ("crba", "CRBA"),
    ("aba", "ABA"),
    ("bias", "bias forces / NLE"),
    ("coriolis", "Coriolis matrix"),
    ("minv", "inverse mass matrix"),
    ("rnea_derivatives", "RNEA derivatives (∂τ/∂q, ∂τ/∂v, M)"),
    ("aba_derivatives", "ABA derivatives (∂q̈/∂q, ∂q̈/∂v, M⁻¹)"),
]

# treedyn only: the derivatives by central finite differences of treedyn's own ABA (4·nv calls),
# the reference for the analytical ones' speed-up
FD_KEY = "aba_fd"


def cmeel_prefix() -> str:
    """`<site-packages>/cmeel.prefix` of the running Python."""
    return os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")


def robots_dir() -> str:
    return os.path.join(cmeel_prefix(), "share", "example-robot-data", "robots")


def urdf_path(rel: str) -> str:
    return os.path.join(robots_dir(), rel)


def repo_root() -> str:
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def default_states_dir() -> str:
    return os.environ.get("TREEDYN_BENCH_STATES", os.path.join(repo_root(), "bench", "states"))
