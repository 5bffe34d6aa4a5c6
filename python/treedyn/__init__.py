"""treedyn: rigid-body dynamics for robots whose links form a kinematic tree.

Load a URDF or MJCF (MuJoCo XML) and compute inverse dynamics (RNEA), the mass matrix (CRBA), bias forces, gravity,
the Coriolis matrix, Jacobians and forward dynamics (ABA), with numpy arrays in and out::

    import treedyn as td
    model = td.Model.from_urdf("robot.urdf")       # or td.Model.from_mjcf("robot.xml"), td.load(...)
    q = model.neutral()
    tau = model.rnea(q, v, a)

Rigid constraints (feet on the ground, welds, closed loops)::

    feet = [td.Constraint.point(model, f) for f in ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")]
    ddq, lam = model.constrained_dynamics(q, v, tau, feet)      # M ddq + c = tau + J^T lam
    v_plus, P = model.impulse_dynamics(q, v_minus, feet, restitution=0.0)

Conventions (docs/conventions.md): spatial vectors [angular; linear], body quantities in body
frames, free-flyer q = [x, y, z, qw, qx, qy, qz] and v = [ω; v] in the base frame, gravity
(0, 0, -9.81) m/s² by default, SI units.
"""

from . import control, controllers
from ._core import Constraint, Model, ModelError, SimulationError, SingularInertiaError, __version__, get_num_threads, mesh_inertia, set_num_threads
from ._optional import MissingExtraError
from .control import dlqr, linearize_step
from .models import bundled_model_names, bundled_model_xml, load, xml_format
from .rollouts import Rollout, rollout
from .simulation import Ground, Trajectory, inverse_dynamics_trajectory, simulate

__all__ = [
    "Model",
    "Constraint",
    "ModelError",
    "SingularInertiaError",
    "SimulationError",
    "MissingExtraError",
    "Trajectory",
    "Ground",
    "control",
    "controllers",
    "dlqr",
    "linearize_step",
    "inverse_dynamics_trajectory",
    "simulate",
    "Rollout",
    "rollout",
    "set_num_threads",
    "get_num_threads",
    "__version__",
    "bundled_model_xml",
    "bundled_model_names",
    "load",
    "xml_format",
    "mesh_inertia",
]
