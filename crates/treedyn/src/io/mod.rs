//! Reading robot models: the URDF importer and the models bundled with treedyn.

pub mod bundled;
pub mod urdf;
