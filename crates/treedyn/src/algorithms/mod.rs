//! The rigid-body algorithms on a [`crate::Model`] and its [`crate::Data`], one file each:
//! forward kinematics, Jacobians, inverse dynamics (RNEA), the mass matrix (CRBA), the Coriolis
//! matrix, forward dynamics (ABA, and the sparse LTDL factorisation of M), M⁻¹, the energies, the
//! centroidal quantities, and the regressors of the joint torques and energies in the inertial
//! parameters.

pub mod aba;
pub mod centroidal;
pub mod coriolis;
pub mod crba;
pub mod energy;
pub mod energy_regressor;
pub mod forward_dynamics;
pub mod jacobian;
pub mod kinematics;
pub mod minv;
pub mod regressor;
pub mod rnea;
