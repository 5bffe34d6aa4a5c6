//! Reading robot models: the URDF and MJCF importers, the models bundled with treedyn, and mesh
//! files with their mass properties.

pub mod bundled;
pub mod mesh;
pub mod mjcf;
pub mod urdf;
