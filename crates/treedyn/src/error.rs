//! The error type of treedyn: every error names what was wrong and where.

use std::fmt;

/// Everything that can go wrong in treedyn, each variant naming the offending item.
#[derive(Clone, Debug, PartialEq)]
pub enum Error {
    /// A file could not be read.
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The model file (URDF or MJCF) is not well-formed XML.
    Xml {
        /// The file name, or `<string>`.
        source: String,
        /// The line of the error (1-based).
        line: u32,
        /// The XML parser's message.
        message: String,
    },
    /// The URDF is well-formed XML but not a valid robot model.
    Urdf {
        /// The file name, or `<string>`.
        source: String,
        /// The line of the offending element (1-based), when known.
        line: Option<u32>,
        /// The offending element, e.g. `joint 'knee'`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// The MJCF (MuJoCo XML) is well-formed XML but not a model treedyn can build: the file (the
    /// main file or the included one the element is in), line and element, as for [`Error::Urdf`].
    Mjcf {
        /// The file name, or `<string>`.
        source: String,
        /// The line of the offending element (1-based), when known.
        line: Option<u32>,
        /// The offending element, e.g. `joint 'knee'` or `<geom>`.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A mesh file (STL, OBJ, MSH, COLLADA) that cannot be read, or a mesh whose volume or inertia cannot
    /// be computed (too few vertices, zero volume, inconsistent face orientation, …).
    Mesh {
        /// The file name, or the name the mesh was given.
        source: String,
        /// What is wrong, with the line (text formats) or the triangle, face or byte count (binary
        /// formats) when known.
        message: String,
    },
    /// An argument has the wrong length.
    Dimension {
        /// The argument's name, e.g. `q`.
        argument: String,
        /// The expected length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// An argument holds NaN or ±inf.
    NonFinite {
        /// The argument's name.
        argument: String,
        /// The index of the first non-finite entry.
        index: usize,
    },
    /// A name that the model does not have.
    UnknownName {
        /// `joint`, `frame`, `link` or `body`.
        kind: String,
        /// The name asked for.
        name: String,
    },
    /// The joint-space inertia is singular or indefinite.
    Singular {
        /// The joint whose pivot vanished.
        joint: String,
        /// The pivot found.
        pivot: f64,
    },
    /// A result is NaN or ±inf although every input was finite: the inputs are too large for
    /// double precision (e.g. velocities near 1e154, whose squares overflow).
    Overflow {
        /// The result, e.g. `tau` or `M`.
        result: String,
        /// The index of its first non-finite entry.
        index: usize,
    },
    /// A simulation diverged (non-finite or exploding state, step size underflow).
    Diverged {
        /// Simulation time where it happened (s).
        time: f64,
        /// What happened.
        message: String,
    },
    /// A simulation was stopped by its progress callback (e.g. Ctrl-C).
    Interrupted {
        /// Simulation time where it stopped (s).
        time: f64,
    },
    /// Any other invalid argument.
    InvalidArgument {
        /// The argument's name.
        argument: String,
        /// What is wrong.
        message: String,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Io { path, message } => write!(f, "cannot read '{path}': {message}"),
            Error::Xml { source, line, message } => {
                write!(f, "{source}:{line}: malformed XML: {message}")
            }
            Error::Urdf { source, line, element, message } | Error::Mjcf { source, line, element, message } => match line {
                Some(l) => write!(f, "{source}:{l}: {element}: {message}"),
                None => write!(f, "{source}: {element}: {message}"),
            },
            Error::Mesh { source, message } => write!(f, "{source}: {message}"),
            Error::Dimension { argument, expected, got } => {
                write!(f, "argument '{argument}' has length {got}, expected {expected}")
            }
            Error::NonFinite { argument, index } => {
                write!(f, "argument '{argument}' holds a non-finite value (NaN or inf) at index {index}")
            }
            Error::UnknownName { kind, name } => write!(f, "the model has no {kind} named '{name}'"),
            Error::Singular { joint, pivot } => write!(
                f,
                "the joint-space inertia is singular or indefinite at joint '{joint}' (pivot {pivot:e}): \
                 a body on or beyond this joint has (near-)zero mass or inertia along its motion"
            ),
            Error::InvalidArgument { argument, message } => write!(f, "argument '{argument}': {message}"),
            Error::Overflow { result, index } => write!(
                f,
                "the result '{result}' is not finite (NaN or inf at index {index}) although every input is: \
                 the inputs are too large for double precision (overflow)"
            ),
            Error::Diverged { time, message } => write!(f, "the simulation diverged at t = {time} s: {message}"),
            Error::Interrupted { time } => write!(f, "the simulation was interrupted at t = {time} s"),
        }
    }
}

impl std::error::Error for Error {}

impl Error {
    /// The same error about an argument, reported under another name (`q` checked as `q0`, as
    /// `q[17]`, …); errors not about an argument are unchanged.
    pub(crate) fn for_argument(self, argument: &str) -> Error {
        match self {
            Error::Dimension { expected, got, .. } => Error::Dimension { argument: argument.into(), expected, got },
            Error::NonFinite { index, .. } => Error::NonFinite { argument: argument.into(), index },
            Error::InvalidArgument { message, .. } => Error::InvalidArgument { argument: argument.into(), message },
            other => other,
        }
    }
}

/// Shorthand for `Result<T, treedyn::Error>`.
pub type Result<T> = std::result::Result<T, Error>;

/// `Ok(x)` when every entry of the result `x` is finite, else [`Error::Overflow`] naming it. The
/// scan has no early exit (eight independent accumulators of `x·0`, which is NaN exactly for a
/// non-finite x) so that it vectorises: a few percent of the cheapest algorithm at most.
#[inline]
pub(crate) fn finite_result<'a>(result: &str, x: &'a [f64]) -> Result<&'a [f64]> {
    let mut acc = [0.0f64; 8];
    let chunks = x.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            acc[k] += c[k] * 0.0;
        }
    }
    for (k, &r) in rest.iter().enumerate() {
        acc[k] += r * 0.0;
    }
    if acc.iter().all(|a| *a == 0.0) {
        return Ok(x);
    }
    let index = x.iter().position(|v| !v.is_finite()).unwrap_or(0);
    Err(Error::Overflow { result: result.to_string(), index })
}

/// Checks the length of an argument (or output buffer).
pub(crate) fn check_len(argument: &str, got: usize, expected: usize) -> Result<()> {
    if got != expected {
        return Err(Error::Dimension { argument: argument.into(), expected, got });
    }
    Ok(())
}

/// Checks the length of an argument and that it is finite.
pub(crate) fn check_vec(argument: &str, x: &[f64], expected: usize) -> Result<()> {
    check_len(argument, x.len(), expected)?;
    if let Some(index) = x.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite { argument: argument.to_string(), index });
    }
    Ok(())
}
