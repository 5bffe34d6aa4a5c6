//! Analytical derivatives: of inverse dynamics (RNEA), forward dynamics (ABA), frame velocities,
//! and the linearisation of one integrator step.

pub mod aba_derivatives;
pub mod centroidal_derivatives;
pub mod kinematics_derivatives;
pub mod linearize;
pub mod rnea_derivatives;
