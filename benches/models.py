"""The benchmark's robot models: names, file paths (URDFs in the `example-robot-data` wheel, MJCF
files in other wheels' packages) and base type.

Shared by states.py, python_api.py and report.py. Paths are resolved with the running Python's
site-packages, so run these scripts with the venv that has `example-robot-data` and `pin`.
"""

from __future__ import annotations

import os
import sysconfig

# (name, URDF path under .../example-robot-data/robots or .xml (MJCF) path under site-packages,
# floating base: URDF only, an MJCF file declares its free joints)
MODELS = [
    ("panda", "panda_description/urdf/panda.urdf", False),
    ("ur5", "ur_description/urdf/ur5_robot.urdf", False),
    ("tiago_dual", "tiago_description/robots/tiago_dual.urdf", False),
    ("solo12", "solo_description/robots/solo12.urdf", True),
    ("anymal", "anymal_b_simple_description/robots/anymal.urdf", True),
    ("talos_full", "talos_data/robots/talos_full_v2.urdf", True),
    ("g1", "g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf", True),
    # dm_control's humanoid: a free torso, 21 hinges, several in one body (Pinocchio's MJCF
    # parser makes those composite joints)
    ("humanoid_mjcf", "dm_control/suite/humanoid.xml", False),
    # pybullet's xarm6 with its gripper, the five gripper joints mimicking drive_joint, read with
    # mimic=True by both libraries (7 independent coordinates, a 12-joint tree); Pinocchio's ABA and
    # M⁻¹ refuse mimic joints: its forward dynamics is timed as crba + nonLinearEffects + a Cholesky
    # solve of M (M⁻¹ as crba + the Cholesky inverse), and it has no derivatives for them
    ("xarm_gripper_mimic", "pybullet_data/xarm/xarm6_with_gripper.urdf", False),
]

# the models read with mimic=True
MIMIC = {"xarm_gripper_mimic"}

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

# the constraint sets of the constrained-dynamics rows, per model: (kind, frames), each frame a
# point contact ("point", 3 rows) or a weld ("weld", 6 rows), in the world-aligned frame
# (Pinocchio: RigidConstraintModel CONTACT_3D / CONTACT_6D, LOCAL_WORLD_ALIGNED, mu = 0)
CONSTRAINT_SETS = {
    "solo12": ("point", ["FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT"]),
    "anymal": ("point", ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]),
    "talos_full": ("weld", ["left_sole_link", "right_sole_link"]),
}

# (key, label) of the constrained-dynamics rows (only the models of CONSTRAINT_SETS); Pinocchio's
# derivatives need its constraintDynamics at the same state first: the pair is timed
CONSTRAINT_ALGORITHMS = [
    ("constrained_dynamics", "constrained dynamics (constraintDynamics)"),
    ("impulse_dynamics", "impulse dynamics (impulseDynamics)"),
    ("constrained_dynamics_derivatives", "constrained dynamics derivatives (constraintDynamics + computeConstraintDynamicsDerivatives)"),
]

# (key, label) of the regressor rows (every model): treedyn's torque_regressor and energy
# regressors against Pinocchio's computeJointTorqueRegressor, computeKineticEnergyRegressor and
# computePotentialEnergyRegressor
REGRESSOR_ALGORITHMS = [
    ("torque_regressor", "joint-torque regressor (computeJointTorqueRegressor)"),
    ("kinetic_energy_regressor", "kinetic-energy regressor (computeKineticEnergyRegressor)"),
    ("potential_energy_regressor", "potential-energy regressor (computePotentialEnergyRegressor)"),
]

# (key, label) of the centroidal rows (every model); computeCentroidalDynamicsDerivatives also
# gives the derivatives of dh_G/dt, which treedyn's centroidal_momentum_derivatives does not compute
CENTROIDAL_ALGORITHMS = [
    ("com_jacobian", "CoM Jacobian (jacobianCenterOfMass)"),
    ("centroidal_map", "centroidal momentum matrix A_G (computeCentroidalMap)"),
    ("centroidal_momentum", "centroidal momentum h_G (computeCentroidalMomentum)"),
    ("centroidal_map_derivative", "dA_G/dt (computeCentroidalMapTimeVariation)"),
    ("centroidal_derivatives", "dh_G/dq, dh_G/dv (computeCentroidalDynamicsDerivatives, which adds dḣ_G)"),
]

# treedyn only: the derivatives by central finite differences of treedyn's own ABA (4·nv calls),
# the reference for the analytical ones' speed-up
FD_KEY = "aba_fd"


def cmeel_prefix() -> str:
    """`<site-packages>/cmeel.prefix` of the running Python."""
    return os.path.join(sysconfig.get_paths()["purelib"], "cmeel.prefix")


def robots_dir() -> str:
    return os.path.join(cmeel_prefix(), "share", "example-robot-data", "robots")


def model_format(rel: str) -> str:
    """'mjcf' for an .xml file, else 'urdf'."""
    return "mjcf" if rel.endswith(".xml") else "urdf"


def model_path(rel: str) -> str:
    if model_format(rel) == "mjcf" or rel.startswith("pybullet_data/"):
        return os.path.join(sysconfig.get_paths()["purelib"], rel)
    return os.path.join(robots_dir(), rel)


def load_pair(path: str, fmt: str, floating: bool, mimic: bool = False):
    """(treedyn model, Pinocchio model) of one file; with `mimic`, both couple the mimic joints."""
    import warnings

    import pinocchio as pin
    import treedyn

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # mimic joints, tiny inertias, MJCF actuators: reported by treedyn
        if fmt == "mjcf":
            return treedyn.Model.from_mjcf(path, mimic=mimic), pin.buildModelFromMJCF(path)
        td = treedyn.Model.from_urdf(path, floating_base=floating, mimic=mimic)
    root = (pin.JointModelFreeFlyer(),) if floating else ()
    return td, pin.buildModelFromUrdf(path, *root, mimic=mimic)


def pin_forward_dynamics(pin, pm, pd, q, v, tau):
    """q̈ of a Pinocchio model whose ABA refuses mimic joints: M (crba, upper triangle) and the
    bias (nonLinearEffects), then a Cholesky solve of M q̈ = τ − c̃."""
    import numpy as np

    M = pin.crba(pm, pd, q)
    b = pin.nonLinearEffects(pm, pd, q, v)
    c = np.linalg.cholesky(np.triu(M) + np.triu(M, 1).T)
    return np.linalg.solve(c.T, np.linalg.solve(c, tau - b))


def pin_inverse_mass_matrix(pin, pm, pd, q):
    """M⁻¹ of a Pinocchio model whose computeMinverse refuses mimic joints, by Cholesky."""
    import numpy as np

    M = pin.crba(pm, pd, q)
    return np.linalg.inv(np.triu(M) + np.triu(M, 1).T)


class PositionalMap:
    """treedyn ↔ Pinocchio for models whose coordinates are in the same order (MJCF files read by
    both: Pinocchio's composite joints keep the order), with Pinocchio's free-flyer layout: q
    [x y z qx qy qz qw], v [v; ω]. The same methods as treedyn.interop.pinocchio.PinocchioMap."""

    def __init__(self, td, pm):
        import numpy as np

        if (td.nq, td.nv) != (pm.nq, pm.nv):
            raise SystemExit(f"{td.name}: treedyn has (nq, nv) = ({td.nq}, {td.nv}), Pinocchio ({pm.nq}, {pm.nv})")
        self.qp, self.vp = np.arange(td.nq), np.arange(td.nv)
        for name, kind in zip(td.joint_names, td.joint_types):
            if kind == "free":
                iq, iv = td.q_index(name), td.v_index(name)
                self.qp[iq + 3: iq + 7] = [iq + 4, iq + 5, iq + 6, iq + 3]
                self.vp[iv: iv + 6] = [iv + 3, iv + 4, iv + 5, iv, iv + 1, iv + 2]
        self.vinv = np.argsort(self.vp)

    def q_to_pin(self, q):
        return q[..., self.qp]

    def v_to_pin(self, v):
        return v[..., self.vp]

    def v_from_pin(self, v):
        return v[..., self.vinv]


def repo_root() -> str:
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def default_states_dir() -> str:
    return os.environ.get("TREEDYN_BENCH_STATES", os.path.join(repo_root(), "bench", "states"))
