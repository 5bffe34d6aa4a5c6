//! Reading robot models: the URDF importer, the models bundled with treedyn, and mesh files with
//! their mass properties.

pub mod bundled;
pub mod mesh;
pub mod urdf;
