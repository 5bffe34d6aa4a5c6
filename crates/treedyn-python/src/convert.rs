//! Arguments in and results out: float64 arrays of checked shapes, numpy views sharing memory,
//! homogeneous transforms.

use crate::prelude::*;

pub(crate) type Arr<'py> = Bound<'py, numpy::PyArrayDyn<f64>>;

pub(crate) fn write_transforms(ts: &[Transform], o: &mut [f64]) {
    for (k, t) in ts.iter().enumerate() {
        o[k * 16..k * 16 + 16].copy_from_slice(&homogeneous(t));
    }
}

/// A float for a single state (a 0-d result), the (N,) array for a batch.
pub(crate) fn scalar_or_array(py: Python<'_>, arr: Arr<'_>) -> PyResult<Py<PyAny>> {
    if arr.ndim() > 0 {
        Ok(arr.into_any().unbind())
    } else {
        let x: f64 = arr.readonly().as_slice().map_err(|e| PyValueError::new_err(e.to_string()))?[0];
        Ok(x.into_pyobject(py)?.into_any().unbind())
    }
}

/// Reads argument `name` as a float64 vector of length `width` (no batch axis).
pub(crate) fn in1<'py>(obj: &Bound<'py, PyAny>, name: &str, width: usize) -> PyResult<batch::Input<'py>> {
    input(obj, name, width, false)
}

/// Reads argument `name` as a float64 matrix of shape (rows, cols), row-major; `what` says what
/// the rows are, for the error message.
pub(crate) fn in_rows(obj: &Bound<'_, PyAny>, name: &str, rows: usize, cols: usize, what: &str) -> PyResult<Vec<f64>> {
    let arr: PyArrayLike2<'_, f64, AllowTypeChange> = batch::real_array(obj, name)?.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "argument '{name}' must be a 2-D float array of shape ({rows}, {cols}) ({what}), got shape {}",
            shape_of(obj)
        ))
    })?;
    let a = arr.as_array();
    if a.shape() != [rows, cols] {
        return Err(PyValueError::new_err(format!(
            "argument '{name}' has shape ({}, {}), expected ({rows}, {cols}) ({what})",
            a.shape()[0],
            a.shape()[1]
        )));
    }
    Ok(a.iter().copied().collect())
}

pub(crate) fn out1<'py>(py: Python<'py>, x: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, x)
}

pub(crate) fn out2<'py>(py: Python<'py>, x: &[f64], rows: usize, cols: usize) -> Bound<'py, PyArray2<f64>> {
    let a = PyArray2::<f64>::zeros(py, [rows, cols], false);
    // SAFETY: `a` was just created, is C-contiguous and not shared.
    unsafe { a.as_slice_mut().expect("fresh array").copy_from_slice(&x[..rows * cols]) };
    a
}

/// Writes the row-major matrices `a` (rows × wa) and `b` (rows × wb) side by side into `o`
/// (rows × (wa + wb)).
pub(crate) fn side_by_side(o: &mut [f64], a: &[f64], wa: usize, b: &[f64], wb: usize) {
    for ((row, ra), rb) in o.chunks_exact_mut(wa + wb).zip(a.chunks_exact(wa)).zip(b.chunks_exact(wb)) {
        row[..wa].copy_from_slice(ra);
        row[wa..].copy_from_slice(rb);
    }
}

/// The view of `arr` (C-contiguous) with `shape` and `strides` (in elements) from element `offset`,
/// sharing its memory (`arr` is the numpy base object). Made with numpy's C API: indexing from
/// Python, or through ndarray's dynamic-dimension views, costs more than the algorithm on small
/// models.
pub(crate) fn sub_view<'py>(arr: &Arr<'py>, offset: usize, shape: &[usize], strides: &[usize]) -> PyResult<Arr<'py>> {
    use numpy::npyffi::{get_type_object, npy_intp, NpyTypes, NPY_ARRAY_WRITEABLE, PY_ARRAY_API};
    use numpy::{Element, PyArrayDescrMethods};
    let py = arr.py();
    let n = shape.len();
    let last = offset + shape.iter().zip(strides).map(|(d, s)| d.saturating_sub(1) * s).sum::<usize>();
    if n > 4 || n != strides.len() || (shape.iter().all(|&d| d > 0) && last >= arr.len()) {
        return Err(PyValueError::new_err("internal error: view out of bounds")); // (not reachable from Python)
    }
    let mut dims = [0 as npy_intp; 4];
    let mut steps = [0 as npy_intp; 4];
    for k in 0..n {
        dims[k] = shape[k] as npy_intp;
        steps[k] = (strides[k] * std::mem::size_of::<f64>()) as npy_intp;
    }
    // SAFETY: the view lies inside `arr` (checked above), which becomes its base object (the reference
    // passed to SetBaseObject is a new one, which it steals) and so outlives it; the descriptor
    // reference is a new one too, which NewFromDescr steals.
    unsafe {
        let ptr = PY_ARRAY_API.PyArray_NewFromDescr(
            py,
            get_type_object(py, NpyTypes::PyArray_Type),
            f64::get_dtype(py).into_dtype_ptr(),
            n as std::ffi::c_int,
            dims.as_mut_ptr(),
            steps.as_mut_ptr(),
            arr.data().add(offset).cast(),
            NPY_ARRAY_WRITEABLE,
            std::ptr::null_mut(),
        );
        if ptr.is_null() {
            return Err(PyErr::fetch(py));
        }
        let view = Bound::from_owned_ptr(py, ptr);
        if PY_ARRAY_API.PyArray_SetBaseObject(py, ptr.cast(), arr.clone().into_ptr()) != 0 {
            return Err(PyErr::fetch(py));
        }
        Ok(view.cast_into_unchecked())
    }
}

/// The shape and C-order strides (in elements) of `arr`.
pub(crate) fn layout(arr: &Arr<'_>) -> ([usize; 4], [usize; 4], usize) {
    let shape = arr.shape();
    let n = shape.len().min(4);
    let (mut d, mut s) = ([0; 4], [0; 4]);
    let mut step = 1;
    for k in (0..n).rev() {
        d[k] = shape[k];
        s[k] = step;
        step *= shape[k];
    }
    (d, s, n)
}

/// `arr[..., a:b]` (a view).
pub(crate) fn last_axis<'py>(arr: &Arr<'py>, a: usize, b: usize) -> PyResult<Arr<'py>> {
    let (mut d, s, n) = layout(arr);
    d[n - 1] = b - a;
    sub_view(arr, a, &d[..n], &s[..n])
}

/// The three (…, nv, nv) blocks of a (…, 3, nv, nv) array, as views.
pub(crate) fn split3<'py>(arr: &Arr<'py>) -> PyResult<(Arr<'py>, Arr<'py>, Arr<'py>)> {
    let (d, s, n) = layout(arr);
    // drop the axis of length 3
    let (mut dd, mut ss) = ([0; 4], [0; 4]);
    let mut m = 0;
    for k in 0..n {
        if k != n - 3 {
            (dd[m], ss[m]) = (d[k], s[k]);
            m += 1;
        }
    }
    let part = |k: usize| sub_view(arr, k * s[n - 3], &dd[..m], &ss[..m]);
    Ok((part(0)?, part(1)?, part(2)?))
}

pub(crate) fn homogeneous(t: &Transform) -> [f64; 16] {
    let h = t.to_homogeneous();
    let mut o = [0.0; 16];
    for r in 0..4 {
        o[r * 4..r * 4 + 4].copy_from_slice(&h[r]);
    }
    o
}

pub(crate) fn parse_reference(reference: &str) -> PyResult<ReferenceFrame> {
    match reference {
        "local" => Ok(ReferenceFrame::Local),
        "world" => Ok(ReferenceFrame::World),
        "local_world_aligned" => Ok(ReferenceFrame::LocalWorldAligned),
        _ => Err(PyValueError::new_err(format!(
            "argument 'reference' is '{reference}', expected 'local', 'world' or 'local_world_aligned'"
        ))),
    }
}

/// Reads a 1-D float array of any length.
pub(crate) fn in1_any(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let arr: PyArrayLike1<'_, f64, AllowTypeChange> = batch::real_array(obj, name)?
        .extract()
        .map_err(|_| PyValueError::new_err(format!("argument '{name}' must be a 1-D array, got shape {}", shape_of(obj))))?;
    Ok(arr.as_array().to_vec())
}
