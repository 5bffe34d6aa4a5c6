//! PyO3 binding of treedyn, built by maturin into `treedyn._core`: argument conversion and
//! checks, numpy results, errors mapped to Python exceptions. No dynamics here.
//!
//! One file per area of the core crate, each adding its methods to the `Model` class (pyo3's
//! `multiple-pymethods`); this file only registers them.

// multiple-pymethods registers the methods through the `inventory` crate, whose macro tests
// `target_os = "qnx"`, a value this rustc does not list
#![allow(unexpected_cfgs)]

mod algorithms;
mod batch;
mod centroidal;
mod configuration;
mod constraints;
mod convert;
mod derivatives;
mod errors;
mod io;
mod model;
mod prelude;
mod regressor;
mod rollout;
mod simulation;
mod spatial;

use prelude::*;

/// treedyn's compiled core.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_class::<constraints::PyConstraint>()?;
    m.add_function(wrap_pyfunction!(io::bundled_models, m)?)?;
    m.add_function(wrap_pyfunction!(io::mesh_inertia, m)?)?;
    m.add_function(wrap_pyfunction!(spatial::log6, m)?)?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add("SingularInertiaError", m.py().get_type::<SingularInertiaError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // the contact solve's sweep cap
    m.add("CONTACT_MAX_SWEEPS", treedyn::simulation::contact::MAX_SWEEPS)?;
    // the contact solve's stated tolerance on its residual (m/s): TOLERANCE_ABS + TOLERANCE_REL·max|b|
    m.add("CONTACT_TOLERANCE_ABS", treedyn::simulation::contact::TOLERANCE_ABS)?;
    m.add("CONTACT_TOLERANCE_REL", treedyn::simulation::contact::TOLERANCE_REL)?;
    m.add_function(wrap_pyfunction!(batch::py_set_num_threads, m)?)?;
    m.add_function(wrap_pyfunction!(batch::py_get_num_threads, m)?)?;
    Ok(())
}
