//! Arguments with an optional leading batch axis, and running an algorithm over a batch in
//! parallel (rayon, one `Data` per worker, GIL released), writing into numpy arrays in place.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

use treedyn::simd::lanes::{AbaLaneData, LANES};
use treedyn::{Data, Model};

/// A float64 argument of shape `(width,)` or `(n, width)`: the caller's array itself when it is
/// C-contiguous float64 (read while the GIL is held), else a converted copy.
pub(crate) struct Input<'py> {
    src: Src<'py>,
    /// Number of rows when the argument is batched.
    pub rows: Option<usize>,
    width: usize,
}

enum Src<'py> {
    Direct(Bound<'py, PyArrayDyn<f64>>),
    Owned(Vec<f64>),
}

impl Input<'_> {
    /// Every value, row-major.
    pub fn values(&self) -> &[f64] {
        match &self.src {
            // SAFETY: checked C-contiguous float64 at construction; read only while the GIL is held
            // (the parallel path of `run` reads through atomics instead).
            Src::Direct(a) => unsafe { a.as_slice().expect("checked contiguous") },
            Src::Owned(v) => v,
        }
    }
    /// Row `i` (the whole argument when it is not batched: it is broadcast over the batch).
    pub fn row(&self, i: usize) -> &[f64] {
        match self.rows {
            None => self.values(),
            Some(_) => &self.values()[i * self.width..(i + 1) * self.width],
        }
    }
    /// The memory the argument occupies, to detect an `out=` array overlapping it.
    fn span(&self) -> (usize, usize) {
        let s = self.values();
        (s.as_ptr() as usize, s.as_ptr() as usize + std::mem::size_of_val(s))
    }
}

pub(crate) fn shape_of(obj: &Bound<'_, PyAny>) -> String {
    let py = obj.py();
    match py.import("numpy").and_then(|np| np.call_method1("shape", (obj,))) {
        Ok(s) => s.str().map(|s| s.to_string()).unwrap_or_else(|_| "?".into()),
        Err(_) => format!("not an array ({})", obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()),
    }
}

/// The argument as a numpy array (`numpy.asarray`), refusing numbers that do not convert to
/// float64 without losing meaning: complex (the imaginary part would be dropped), booleans,
/// strings and objects; integers and float32 convert exactly; an unaligned array is copied. What
/// numpy cannot convert at all is returned as it is, for the caller's extraction to report with
/// the shape.
pub(crate) fn real_array<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    let np = obj.py().import("numpy")?;
    let Ok(arr) = np.call_method1("asarray", (obj,)) else { return Ok(obj.clone()) };
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let what = match kind.as_str() {
        // aligned, for the extraction's views of it to be sound
        "f" | "i" | "u" => return np.call_method1("require", (&arr, obj.py().None(), "A")),
        "c" => "complex numbers (the imaginary part would be dropped)",
        "b" => "booleans",
        "U" | "S" => "strings",
        "O" => "Python objects",
        _ => "values that are not real numbers",
    };
    Err(PyValueError::new_err(format!("argument '{name}' must hold real numbers (float or int), got {what}")))
}

/// `obj` itself when it is a C-contiguous, aligned, native-endian float64 numpy array; read from
/// the array's fields, without the type and dtype-equivalence calls of a general extraction, which
/// cost as much as a small algorithm.
fn direct_f64<'py>(obj: &Bound<'py, PyAny>) -> Option<Bound<'py, PyArrayDyn<f64>>> {
    use numpy::npyffi::{PyArray_Check, _PyArray_GET_ITEM_DATA, _PyDataType_GET_ITEM_DATA, NPY_ARRAY_ALIGNED, NPY_ARRAY_C_CONTIGUOUS, NPY_TYPES};
    let p = obj.as_ptr();
    // SAFETY: the fields are read only once `p` is known to be a numpy array.
    unsafe {
        if PyArray_Check(obj.py(), p) == 0 {
            return None;
        }
        let f = &*_PyArray_GET_ITEM_DATA(p.cast());
        let d = &*_PyDataType_GET_ITEM_DATA(f.descr);
        let needed = NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED;
        if d.type_num != NPY_TYPES::NPY_DOUBLE as std::ffi::c_int || d.byteorder as u8 != b'=' || f.flags & needed != needed {
            return None;
        }
        Some(obj.clone().cast_into_unchecked())
    }
}

/// Reads argument `name`: `(width,)`, or `(n, width)` when `batch` is allowed.
pub(crate) fn input<'py>(obj: &Bound<'py, PyAny>, name: &str, width: usize, batch: bool) -> PyResult<Input<'py>> {
    let expected = || if batch { format!("({width},) or (n, {width})") } else { format!("({width},)") };
    // the number of rows when batched, from the array's shape
    let rows_of = |dims: &[usize]| match dims {
        [w] if *w == width => Ok(None),
        [n, w] if batch && *w == width => Ok(Some(*n)),
        _ => Err(PyValueError::new_err(format!("argument '{name}' has shape {}, expected {}", shape_of(obj), expected()))),
    };
    if let Some(a) = direct_f64(obj) {
        let rows = rows_of(a.shape())?;
        return Ok(Input { src: Src::Direct(a), rows, width });
    }
    // anything else numpy converts exactly: a C-contiguous aligned float64 copy
    let np = obj.py().import("numpy")?;
    let arr = real_array(obj, name)?;
    let conv = np.call_method1("require", (&arr, "float64", "CA")).ok();
    let Some(a) = conv.as_ref().and_then(|c| c.cast::<PyArrayDyn<f64>>().ok()) else {
        return Err(PyValueError::new_err(format!(
            "argument '{name}' must be a float array of shape {}, got shape {}",
            expected(),
            shape_of(obj)
        )));
    };
    let rows = rows_of(a.shape())?;
    // SAFETY: `require` returned a C-contiguous aligned float64 array, read while the GIL is held.
    let values = unsafe { a.as_slice() }.map_err(|e| PyValueError::new_err(format!("argument '{name}': {e}")))?.to_vec();
    Ok(Input { src: Src::Owned(values), rows, width })
}

/// The thread pool of batched calls (all cores unless `set_num_threads` said otherwise).
static POOL: Mutex<Option<Arc<rayon::ThreadPool>>> = Mutex::new(None);

/// Sets the number of worker threads of batched calls (0: all cores).
pub(crate) fn set_num_threads(n: usize) -> PyResult<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| PyValueError::new_err(format!("cannot start {n} threads: {e}")))?;
    *POOL.lock().unwrap_or_else(|p| p.into_inner()) = Some(Arc::new(pool));
    Ok(())
}

/// The number of worker threads of batched calls.
pub(crate) fn num_threads() -> usize {
    pool().current_num_threads()
}

pub(crate) fn pool() -> Arc<rayon::ThreadPool> {
    let mut g = POOL.lock().unwrap_or_else(|p| p.into_inner());
    g.get_or_insert_with(|| Arc::new(rayon::ThreadPoolBuilder::new().build().expect("rayon pool"))).clone()
}

/// Batches smaller than this run on the calling thread.
const PARALLEL_MIN: usize = 32;

/// The output array: `out` (checked: float64, C-contiguous, writeable, shape, not overlapping an
/// input) or a new one.
pub(crate) fn output<'py>(py: Python<'py>, out: Option<&Bound<'py, PyAny>>, shape: &[usize], inputs: &[&Input<'py>], spare: Option<&mut Spare>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    match out {
        Some(o) if !o.is_none() => {
            let a = o.cast::<PyArrayDyn<f64>>().map_err(|_| {
                PyValueError::new_err(format!("argument 'out' must be a float64 numpy array of shape {shape:?}"))
            })?;
            if a.shape() != shape {
                return Err(PyValueError::new_err(format!("argument 'out' has shape {:?}, expected {shape:?}", a.shape())));
            }
            if !a.is_c_contiguous() {
                return Err(PyValueError::new_err("argument 'out' must be C-contiguous"));
            }
            // SAFETY: `a` is a numpy array; its flags field is read, not written.
            let flags = unsafe { (*numpy::npyffi::_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags };
            if flags & numpy::npyffi::NPY_ARRAY_WRITEABLE == 0 {
                return Err(PyValueError::new_err("argument 'out' is not writeable"));
            }
            if flags & numpy::npyffi::NPY_ARRAY_ALIGNED == 0 {
                return Err(PyValueError::new_err("argument 'out' is not aligned for float64"));
            }
            let start = a.data() as usize;
            let end = start + a.len() * std::mem::size_of::<f64>();
            if inputs.iter().any(|i| {
                let (s, e) = i.span();
                s < end && start < e
            }) {
                return Err(PyValueError::new_err("argument 'out' overlaps an input"));
            }
            Ok(a.clone())
        }
        _ => {
            if let Some(a) = spare.as_ref().and_then(|s| s.find(py, shape)) {
                return Ok(a);
            }
            // SAFETY: every element is written by the algorithm before the array is returned (or the
            // array is dropped on error).
            let a = unsafe { PyArrayDyn::<f64>::new(py, shape, false) };
            if let Some(s) = spare {
                s.keep(&a);
            }
            Ok(a)
        }
    }
}

/// Results of at most this many elements are kept for reuse.
const SPARE_MAX_LEN: usize = 1 << 14;

/// The arrays last returned to Python (a few, each at most [`SPARE_MAX_LEN`] elements), reused
/// for a new result of the same shape once nothing else refers to them: the reference held here
/// is the array's only one (no variable, view, buffer export or weak reference reaches it), so
/// nobody can see it written again, and the new result costs no allocation. A loop that keeps each
/// result until the next call (`M = model.crba(q)`) alternates between two of them.
pub(crate) struct Spare {
    arrays: [Option<Py<PyArrayDyn<f64>>>; 8],
    next: usize,
}

impl Spare {
    pub(crate) fn new() -> Spare {
        Spare { arrays: Default::default(), next: 0 }
    }

    /// A kept array of `shape` that only this cache refers to, as it was made: its own
    /// C-contiguous, aligned, writeable float64 data.
    fn find<'py>(&self, py: Python<'py>, shape: &[usize]) -> Option<Bound<'py, PyArrayDyn<f64>>> {
        use numpy::npyffi::{NPY_ARRAY_ALIGNED, NPY_ARRAY_C_CONTIGUOUS, NPY_ARRAY_OWNDATA, NPY_ARRAY_WRITEABLE};
        let needed = NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED | NPY_ARRAY_WRITEABLE | NPY_ARRAY_OWNDATA;
        self.arrays.iter().flatten().find_map(|a| {
            let a = a.bind(py);
            // SAFETY: `a` is a live object (this reference), and a numpy array (made by `keep`'s
            // caller); its fields are read, not written.
            if unsafe { pyo3::ffi::Py_REFCNT(a.as_ptr()) } != 1 {
                return None;
            }
            // SAFETY: as above.
            let f = unsafe { &*numpy::npyffi::_PyArray_GET_ITEM_DATA(a.as_array_ptr()) };
            let usable = f.flags & needed == needed && f.weakreflist.is_null() && f.base.is_null() && a.shape() == shape;
            usable.then(|| a.clone())
        })
    }

    /// Keeps `a` (a new result) in place of the oldest kept array.
    fn keep(&mut self, a: &Bound<'_, PyArrayDyn<f64>>) {
        if a.len() <= SPARE_MAX_LEN {
            self.arrays[self.next] = Some(a.clone().unbind());
            self.next = (self.next + 1) % self.arrays.len();
        }
    }
}

/// A model's workspace for calls on one state: the algorithms' [`Data`] and the [`Spare`]
/// result arrays.
pub(crate) struct Work {
    pub data: Data,
    pub spare: Spare,
}

/// Runs `f(model, data, [row i of each input], out_i)` for every state of the batch, in parallel
/// without the GIL for large batches; returns the output array of shape `[n] + item_shape` (or
/// `item_shape` when no input is batched). `data` is this model's workspace for a single state.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run<'py, const K: usize, F>(
    py: Python<'py>,
    model: &Model,
    work: &Mutex<Work>,
    inputs: [&Input<'py>; K],
    names: [&str; K],
    out: Option<&Bound<'py, PyAny>>,
    item_shape: &[usize],
    f: F,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: Fn(&Model, &mut Data, [&[f64]; K], &mut [f64]) -> treedyn::Result<()> + Sync,
{
    run_with_lanes(py, model, work, inputs, names, out, item_shape, f, None::<&NoLanes<K>>)
}

/// A kernel computing [`LANES`] states at once (SIMD across states).
pub(crate) type LaneKernel<'a, const K: usize> =
    dyn Fn(&Model, &mut AbaLaneData, [[&[f64]; LANES]; K], [&mut [f64]; LANES]) -> Result<(), (usize, treedyn::Error)> + Sync + 'a;
type NoLanes<const K: usize> = LaneKernel<'static, K>;

/// [`run`], with the states of large batches taken [`LANES`] at a time by `lane` when given.
#[allow(clippy::too_many_arguments)]
pub(crate) fn run_with_lanes<'py, const K: usize, F>(
    py: Python<'py>,
    model: &Model,
    work: &Mutex<Work>,
    inputs: [&Input<'py>; K],
    names: [&str; K],
    out: Option<&Bound<'py, PyAny>>,
    item_shape: &[usize],
    f: F,
    lane: Option<&LaneKernel<'_, K>>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>>
where
    F: Fn(&Model, &mut Data, [&[f64]; K], &mut [f64]) -> treedyn::Result<()> + Sync,
{
    let mut rows: Option<(usize, &str)> = None;
    for (inp, name) in inputs.iter().zip(names) {
        if let Some(n) = inp.rows {
            match rows {
                Some((m, other)) if m != n => {
                    return Err(PyValueError::new_err(format!(
                        "batch sizes differ: '{other}' has {m} rows, '{name}' has {n}"
                    )))
                }
                _ => rows = Some((n, name)),
            }
        }
    }
    let item: usize = item_shape.iter().product();
    // [n] + item_shape, or item_shape (on the stack: results have at most 3 axes per state)
    let mut dims = [0usize; 4];
    let lead = usize::from(rows.is_some());
    dims[0] = rows.map_or(0, |r| r.0);
    dims[lead..lead + item_shape.len()].copy_from_slice(item_shape);
    let shape = &dims[..lead + item_shape.len()];
    // (another call on this model holds the workspace: one from a controller called back during a
    // simulation, or from another thread while this one released the GIL)
    let n = rows.map(|r| r.0).unwrap_or(1);
    let mut guard = if n < PARALLEL_MIN { work.try_lock().ok() } else { None };
    let arr = output(py, out, shape, &inputs, guard.as_mut().filter(|_| rows.is_none()).map(|w| &mut w.spare))?;
    // SAFETY: `arr` is C-contiguous (checked or new) and overlaps no input (checked).
    let out_s = unsafe { arr.as_slice_mut().map_err(|_| PyValueError::new_err("argument 'out' must be C-contiguous"))? };
    let state = |i: usize| -> [&[f64]; K] { std::array::from_fn(|k| inputs[k].row(i)) };
    let result: Result<(), (usize, treedyn::Error)> = if n < PARALLEL_MIN {
        let mut local;
        let d: &mut Data = match guard.as_mut() {
            Some(w) => &mut w.data,
            None => {
                local = Data::new(model);
                &mut local
            }
        };
        out_s.chunks_mut(item.max(1)).take(n).enumerate().try_for_each(|(i, o)| f(model, d, state(i), o).map_err(|e| (i, e)))
    } else {
        let pool = pool();
        // The workers read the inputs in place, without the GIL, with relaxed atomic loads: another
        // Python thread writing into an input meanwhile gives it unspecified values, never undefined
        // behaviour (a plain read racing with a write would be).
        let src: [(usize, bool, usize); K] =
            std::array::from_fn(|k| (inputs[k].values().as_ptr() as usize, inputs[k].rows.is_some(), inputs[k].width));
        let load = move |k: usize, i: usize, buf: &mut [f64]| {
            let (ptr, batched, w) = src[k];
            let base = if batched { i * w } else { 0 };
            // SAFETY: in bounds of the input checked at construction (row i of n, width w); f64 and
            // AtomicU64 have the same size and alignment.
            let row = unsafe { std::slice::from_raw_parts((ptr as *const AtomicU64).add(base), w) };
            for (dst, x) in buf.iter_mut().zip(row) {
                *dst = f64::from_bits(x.load(Ordering::Relaxed));
            }
        };
        // one contiguous block of states and one workspace per worker (a few blocks more than workers
        // so that an uneven machine still balances)
        let blocks = (pool.current_num_threads() * 4).min(n).max(1);
        let per_block = n.div_ceil(blocks);
        let item1 = item.max(1);
        py.detach(|| {
            pool.install(|| {
                out_s[..n * item1].par_chunks_mut(per_block * item1).enumerate().try_for_each(|(b, block)| {
                    let mut d = Data::new(model);
                    let mut bufs: [Vec<f64>; K] = std::array::from_fn(|k| vec![0.0; src[k].2]);
                    let first = b * per_block;
                    let count = block.len() / item1;
                    let mut done = 0;
                    if let Some(kernel) = lane {
                        // groups of LANES states through the SIMD kernel
                        let mut ws = AbaLaneData::new(model);
                        let mut lbufs: [[Vec<f64>; K]; LANES] =
                            std::array::from_fn(|_| std::array::from_fn(|k| vec![0.0; src[k].2]));
                        while done + LANES <= count {
                            for (l, lb) in lbufs.iter_mut().enumerate() {
                                for (a, buf) in lb.iter_mut().enumerate() {
                                    load(a, first + done + l, buf);
                                }
                            }
                            let ins: [[&[f64]; LANES]; K] = std::array::from_fn(|a| std::array::from_fn(|l| lbufs[l][a].as_slice()));
                            let mut outs = block[done * item1..(done + LANES) * item1].chunks_mut(item1);
                            let outs: [&mut [f64]; LANES] = std::array::from_fn(|_| outs.next().expect("LANES chunks"));
                            kernel(model, &mut ws, ins, outs).map_err(|(l, e)| (first + done + l, e))?;
                            done += LANES;
                        }
                    }
                    for (k, o) in block.chunks_mut(item1).enumerate().skip(done) {
                        let i = first + k;
                        for (a, buf) in bufs.iter_mut().enumerate() {
                            load(a, i, buf);
                        }
                        let s: [&[f64]; K] = std::array::from_fn(|a| bufs[a].as_slice());
                        f(model, &mut d, s, o).map_err(|e| (i, e))?;
                    }
                    Ok(())
                })
            })
        })
    };
    match result {
        Ok(()) => Ok(arr),
        Err((i, e)) => {
            let err = crate::to_py(e);
            if rows.is_some() {
                let msg = format!("state {i} of the batch: {}", err.value(py));
                Err(PyErr::from_type(err.get_type(py), msg))
            } else {
                Err(err)
            }
        }
    }
}

/// Sets the number of worker threads used by batched calls (0: all cores).
#[pyfunction]
#[pyo3(name = "set_num_threads")]
pub(crate) fn py_set_num_threads(n: usize) -> PyResult<()> {
    set_num_threads(n)
}

/// The number of worker threads used by batched calls.
#[pyfunction]
#[pyo3(name = "get_num_threads")]
pub(crate) fn py_get_num_threads() -> usize {
    num_threads()
}
