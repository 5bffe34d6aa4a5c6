//! Python exceptions of treedyn, and the mapping of treedyn's errors onto them.

use pyo3::create_exception;

use crate::prelude::*;

create_exception!(_core, ModelError, PyValueError, "A URDF or MJCF file, or a model, that is not a valid kinematic tree.");
create_exception!(
    _core,
    SimulationError,
    PyRuntimeError,
    "A simulation that could not go on (diverged, interrupted); `.trajectory` holds the samples so far."
);
create_exception!(
    _core,
    SingularInertiaError,
    PyValueError,
    "The joint-space inertia is singular or indefinite (a massless body on a moving joint, say)."
);

pub(crate) fn to_py(e: Error) -> PyErr {
    match e {
        Error::Io { .. } | Error::Xml { .. } | Error::Urdf { .. } | Error::Mjcf { .. } | Error::Mesh { .. } => ModelError::new_err(e.to_string()),
        Error::Singular { .. } => SingularInertiaError::new_err(e.to_string()),
        Error::Dimension { argument, expected, got } => {
            PyValueError::new_err(format!("argument '{argument}' has shape ({got},), expected ({expected},)"))
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

