//! Reading robot models: the URDF and MJCF importers and the models bundled with treedyn.

pub mod bundled;
pub mod mjcf;
pub mod urdf;
