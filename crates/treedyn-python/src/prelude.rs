//! What every file of the binding uses: pyo3, numpy, treedyn's types, and the binding's own
//! conversions (`convert`), errors (`errors`), batching (`batch`) and the `Model` class (`model`).

pub(crate) use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArray3, PyArrayLike1, PyArrayLike2, PyArrayMethods, PyUntypedArrayMethods};
pub(crate) use pyo3::exceptions::{PyRuntimeError, PyUserWarning, PyValueError};
pub(crate) use pyo3::prelude::*;
pub(crate) use pyo3::types::{PyDict, PyString};
pub(crate) use treedyn::{Data, Error, Force, Model, ReferenceFrame, Rng, Transform, Vec3};

pub(crate) use crate::batch::{self, input, run, shape_of, Input, Spare, Work};
pub(crate) use crate::convert::*;
pub(crate) use crate::errors::*;
pub(crate) use crate::model::PyModel;
