//! Simulation: the stepping loop and its integrators, controllers, and inverse dynamics along a
//! reference trajectory.

pub mod controller;
pub mod simulate;
pub mod trajectory;
