//! Simulation: the stepping loop and its integrators, controllers, rollouts (many runs in one
//! call), and inverse dynamics along a reference trajectory.

pub mod contact;
pub mod controller;
pub(crate) mod joint_springs;
pub mod rollout;
pub mod simulate;
pub mod trajectory;
