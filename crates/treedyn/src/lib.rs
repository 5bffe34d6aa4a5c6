//! # treedyn
//!
//! Rigid-body dynamics for robots whose links form a kinematic tree, following the lecture
//! "Dynamics of Open Chains" and Featherstone's spatial algebra:
//!
//! - inverse dynamics by the Recursive Newton-Euler Algorithm ([`rnea()`]),
//! - the analytical form `τ = M(q) q̈ + c̃(q, q̇)`: mass matrix by CRBA ([`crba()`]) and by RNEA columns
//!   ([`mass_matrix_rnea`]), bias forces, gravity, Coriolis matrix, Jacobians,
//! - forward dynamics by the Articulated-Body Algorithm ([`aba()`]) and by the sparse LTDL
//!   factorisation of M ([`forward_dynamics_crba`]), and M⁻¹ ([`inverse_mass_matrix`]),
//! - analytical derivatives of inverse and forward dynamics ([`rnea_derivatives()`],
//!   [`aba_derivatives()`]) and the linearisation of one integrator step ([`linearize_step()`]),
//! - rigid constraints (points, welds, closed loops, [`constraints`]): constrained dynamics
//!   ([`constrained_dynamics()`]), impacts ([`impulse_dynamics()`]) and their analytical
//!   derivatives ([`constrained_dynamics_derivatives()`]),
//! - the regressors of the joint torques ([`torque_regressor()`]) and energies
//!   ([`kinetic_energy_regressor()`], [`potential_energy_regressor()`]) in the inertial parameters
//!   ([`Model::inertial_parameters`]).
//!
//! Mimic joints (URDF `<mimic>`, MJCF equality joint couplings) are honoured by every algorithm
//! when loaded with `mimic: true`: the model's coordinates are then the independent ones
//! ([`model::mimic`]).
//!
//! An immutable [`Model`] (built from URDF by [`io::urdf`]) and a preallocated [`Data`] workspace;
//! algorithms are free functions that write into `Data` and return a view of their result.
//! Conventions: spatial vectors `[angular; linear]`, body quantities in body frames, free-flyer
//! `q = [x, y, z, qw, qx, qy, qz]`, `v = [ω; v]` in the base frame (see `docs/conventions.md`).
//!
//! ```
//! use treedyn::{urdf, Data, rnea};
//! let xml = r#"<robot name="p"><link name="base"/>
//!   <link name="bob"><inertial><origin xyz="0 0 -1"/><mass value="1"/>
//!     <inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>
//!   <joint name="hinge" type="continuous"><parent link="base"/><child link="bob"/>
//!     <axis xyz="0 1 0"/></joint></robot>"#;
//! let model = urdf::model_from_urdf_str(xml, "<string>", &Default::default()).unwrap();
//! let mut data = Data::new(&model);
//! let q = [0.5];
//! let tau = rnea(&model, &mut data, &q, &[0.0], &[0.0]).unwrap();
//! // holding the pendulum still takes m g l sin(q)
//! assert!((tau[0] - 9.81 * 0.5f64.sin()).abs() < 1e-9);
//! ```
#![warn(missing_docs)]
// Index loops read next to the book's equations (rows, columns, joint coordinates), and the
// negated comparisons `!(x > tol)` are deliberate: they also reject NaN.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod algorithms;
pub mod constraints;
pub mod derivatives;
pub mod error;
pub mod io;
pub mod joints;
pub mod model;
pub mod simd;
pub mod simulation;
pub mod spatial;

pub use io::urdf;

pub use algorithms::aba::aba;
pub use algorithms::centroidal::{
    centroidal_momentum, centroidal_momentum_matrix, centroidal_momentum_matrix_derivative, com_jacobian, locked_inertia, Centroidal,
};
pub use algorithms::coriolis::coriolis_matrix;
pub use algorithms::crba::crba;
pub use constraints::constrained_dynamics::constrained_dynamics;
pub use constraints::constrained_dynamics_derivatives::{constrained_dynamics_derivatives, ConstraintDerivatives};
pub use constraints::impulse_dynamics::impulse_dynamics;
pub use constraints::{Constraint, ConstraintData, ConstraintKind, ProximalSettings};
pub use algorithms::energy_regressor::{kinetic_energy_regressor, potential_energy_regressor};
pub use algorithms::regressor::{torque_regressor, PARAMETERS_PER_BODY};
pub use algorithms::energy::{center_of_mass, kinetic_energy, mechanical_energy, momentum, potential_energy};
pub use algorithms::forward_dynamics::forward_dynamics_crba;
pub use algorithms::jacobian::{body_jacobian, frame_jacobian, ReferenceFrame};
pub use algorithms::kinematics::{forward_kinematics, frame_placement, update_frame_placements};
pub use algorithms::minv::{inverse_mass_matrix, inverse_mass_matrix_into};
pub use algorithms::rnea::{bias_forces, gravity_forces, mass_matrix_rnea, rnea, rnea_ext};
pub use derivatives::aba_derivatives::{aba_derivatives, aba_derivatives_into};
pub use derivatives::centroidal_derivatives::centroidal_momentum_derivatives;
pub use derivatives::kinematics_derivatives::frame_velocity_derivatives;
pub use derivatives::linearize::linearize_step;
pub use derivatives::rnea_derivatives::{gravity_derivatives, rnea_derivatives, rnea_derivatives_into};
pub use error::{Error, Result};
pub use joints::JointModel;
pub use model::configuration::{difference, integrate, integrate_jacobians, neutral, normalize, random_configuration, Rng};
pub use model::data::Data;
pub use model::{CollisionGeom, CollisionMesh, ContactCandidate, Frame, Joint, Model, Shape};
pub use simulation::contact::{ContactWork, Ground};
pub use simulation::controller::{ComputedTorque, ConstantTorque, Controller, GravityCompensation, Pd, ZeroTorque};
pub use simulation::rollout::{
    check_initial_states, check_open_loop, lanes_apply, rollout, rollout_lanes, rollout_run, Inputs, LaneInputs, LaneWork, RolloutOptions, RolloutWork,
    RunOutcome, RunRecord,
};
pub use simulation::simulate::{simulate, step, Integrator, SimFailure, SimOptions, StepOptions, Trajectory};
pub use simulation::trajectory::{inverse_dynamics_trajectory, Reference};
pub use spatial::{Force, Inertia, Mat3, Motion, Transform, Vec3};
