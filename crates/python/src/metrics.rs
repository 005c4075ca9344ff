//! `fogbench.metrics`: a prediction scored against ground truth under a devkit's protocol, the
//! same code and the same numbers as `fogbench eval --json`, one frame at a time or pooled
//! over a validation loop.

use crate::arrays;
use crate::error::py_err;
use crate::fog::calibration_arg;
use metrics::{EvalSample, Protocol};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::sync::Mutex;

/// JSON (a report) to Python objects; `null` becomes `None` (a metric over nothing is NaN in
/// Rust and `null` in `eval --json`).
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_u64(), n.as_i64()) {
            (Some(u), _) => u.into_pyobject(py)?.into_any(),
            (None, Some(i)) => i.into_pyobject(py)?.into_any(),
            _ => n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(m) => {
            let d = PyDict::new(py);
            for (k, x) in m {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

fn protocol_arg(name: &str) -> PyResult<Protocol> {
    // The CLI picks RAFT-Stereo's validator from the dataset's layout; arrays have none.
    if name == "raft-stereo" {
        return Err(PyValueError::new_err(
            "raft-stereo: name the validator (raft-stereo:kitti, :things, :middlebury or :eth3d)",
        ));
    }
    Protocol::parse(name, None).map_err(py_err)
}

/// Protocols whose ground truth encodes "unknown" as 0 (the devkits' `D_gt > 0`).
fn zero_is_unknown(p: &Protocol) -> bool {
    matches!(
        p,
        Protocol::Kitti2015 { .. }
            | Protocol::Kitti2012
            | Protocol::DrivingStereo
            | Protocol::Dssmd { kitti: true, .. }
    )
}

/// The optional ground-truth companions, from keyword arguments or a sample dict.
#[derive(Default)]
struct Extras<'py> {
    gt_noc: Option<Bound<'py, PyAny>>,
    noc_mask: Option<Bound<'py, PyAny>>,
    all_mask: Option<Bound<'py, PyAny>>,
    foreground: Option<Bound<'py, PyAny>>,
    calibration: Option<Bound<'py, PyAny>>,
    depth_gt: Option<Bound<'py, PyAny>>,
}

fn some<'py>(v: Option<Bound<'py, PyAny>>) -> Option<Bound<'py, PyAny>> {
    v.filter(|v| !v.is_none())
}

/// Builds the sample the protocol scores. `gt` is an array, or a `fogbench.datasets` sample
/// dict whose `disp_left` and companions are used (keyword arguments override them).
#[allow(clippy::too_many_arguments)]
fn sample<'py>(
    protocol: &Protocol,
    pred: &Bound<'py, PyAny>,
    gt: &Bound<'py, PyAny>,
    mut x: Extras<'py>,
    pred_is_depth: bool,
    id: Option<String>,
    default_id: &str,
) -> PyResult<EvalSample> {
    let mut id = id;
    let gt = if let Ok(d) = gt.cast::<PyDict>() {
        let get = |k: &str| -> PyResult<Option<Bound<'py, PyAny>>> { Ok(some(d.get_item(k)?)) };
        x.gt_noc = x.gt_noc.or(get("disp_left_noc")?);
        x.noc_mask = x.noc_mask.or(get("noc_mask")?);
        x.all_mask = x.all_mask.or(get("all_mask")?);
        x.foreground = x.foreground.or(get("foreground")?);
        x.calibration = x.calibration.or(get("calibration")?);
        x.depth_gt = x.depth_gt.or(get("depth_gt")?);
        if id.is_none() {
            id = get("id")?.map(|v| v.extract::<String>()).transpose()?;
        }
        get("disp_left")?.ok_or_else(|| {
            PyValueError::new_err("the sample has no disp_left (ground-truth disparity)")
        })?
    } else {
        gt.clone()
    };
    let mut gt = arrays::disparity(&gt, "gt")?;
    let pred = arrays::disparity(pred, "pred")?;
    let size = (gt.width, gt.height);
    let id = id.unwrap_or_else(|| default_id.into());
    if (pred.width, pred.height) != size {
        return Err(PyValueError::new_err(format!(
            "{id}: pred is {}x{} but gt is {}x{}",
            pred.width, pred.height, size.0, size.1
        )));
    }
    let unknown_zero = zero_is_unknown(protocol);
    if unknown_zero {
        gt.data
            .iter_mut()
            .filter(|v| **v <= 0.0)
            .for_each(|v| *v = f32::NAN);
    }
    let mut e = EvalSample::new(id, pred, gt);
    e.pred_is_depth = pred_is_depth;
    let mask = |v: Option<Bound<'py, PyAny>>, what: &str| -> PyResult<Option<Vec<bool>>> {
        some(v)
            .map(|m| {
                let (h, w, data) = arrays::mask(&m, what)?;
                arrays::same_size(what, (w, h), size)?;
                Ok(data)
            })
            .transpose()
    };
    e.noc_mask = mask(x.noc_mask, "noc_mask")?;
    e.all_mask = mask(x.all_mask, "all_mask")?;
    e.foreground = mask(x.foreground, "foreground")?;
    e.gt_noc = some(x.gt_noc)
        .map(|m| -> PyResult<_> {
            let mut d = arrays::disparity(&m, "gt_noc")?;
            arrays::same_size("gt_noc", (d.width, d.height), size)?;
            if unknown_zero {
                d.data
                    .iter_mut()
                    .filter(|v| **v <= 0.0)
                    .for_each(|v| *v = f32::NAN);
            }
            Ok(d)
        })
        .transpose()?;
    e.calib = some(x.calibration)
        .map(|c| calibration_arg(&c))
        .transpose()?;
    e.depth_gt = some(x.depth_gt)
        .map(|m| -> PyResult<_> {
            let (h, w, d) = arrays::float_map(&m, "depth_gt")?;
            arrays::same_size("depth_gt", (w, h), size)?;
            Ok(d)
        })
        .transpose()?;
    Ok(e)
}

/// Scores one frame under a devkit's protocol: the dict `fogbench eval --json` prints.
///
/// pred: H×W float32/float64 disparity (NaN where the method gives none), or metric depth
///     with pred_is_depth=True (PixelAccurateDepth).
/// gt: H×W ground truth (NaN where unknown), or a fogbench.datasets sample dict (its
///     disp_left, disp_left_noc, masks, calibration and depth_gt are used).
/// protocol: one of fogbench.metrics.protocols(): "sceneflow", "kitti2015", "kitti2012",
///     "middlebury", "eth3d", "raft-stereo:kitti", "pixelaccurate", "drivingstereo", "all", …
/// gt_noc: KITTI's non-occluded ground truth; noc_mask, all_mask: Middlebury/ETH3D masks or
///     SceneFlow's visibility (bool, True = counted); foreground: KITTI 2015's obj_map != 0;
///     calibration: dict with focal and baseline (depth metrics); depth_gt: metric depth.
#[pyfunction]
#[pyo3(signature = (
    pred, gt, protocol="all", *, gt_noc=None, noc_mask=None, all_mask=None, foreground=None,
    calibration=None, depth_gt=None, pred_is_depth=false, id=None
))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate<'py>(
    py: Python<'py>,
    pred: &Bound<'py, PyAny>,
    gt: &Bound<'py, PyAny>,
    protocol: &str,
    gt_noc: Option<Bound<'py, PyAny>>,
    noc_mask: Option<Bound<'py, PyAny>>,
    all_mask: Option<Bound<'py, PyAny>>,
    foreground: Option<Bound<'py, PyAny>>,
    calibration: Option<Bound<'py, PyAny>>,
    depth_gt: Option<Bound<'py, PyAny>>,
    pred_is_depth: bool,
    id: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let p = protocol_arg(protocol)?;
    let extras = Extras {
        gt_noc,
        noc_mask,
        all_mask,
        foreground,
        calibration,
        depth_gt,
    };
    let s = sample(&p, pred, gt, extras, pred_is_depth, id, "sample")?;
    let report = py
        .detach(|| {
            let mut acc = metrics::Accumulator::new(p);
            acc.add(&s)?;
            acc.report()
        })
        .map_err(py_err)?;
    json_to_py(py, &report.to_json())
}

/// Frames scored one at a time and aggregated as the protocol's devkit aggregates them
/// (KITTI's D1 pools pixel counts over frames; Middlebury averages per-frame rates).
///
/// acc = Accumulator("kitti2015"); acc.add(pred, gt, ...) per frame (returns the frame's own
/// metrics; same keywords as evaluate); acc.result() is what `fogbench eval --json` gives
/// for the same frames.
#[pyclass(module = "fogbench.metrics")]
pub struct Accumulator {
    inner: Mutex<metrics::Accumulator>,
}

#[pymethods]
impl Accumulator {
    #[new]
    #[pyo3(signature = (protocol="all"))]
    fn new(protocol: &str) -> PyResult<Self> {
        Ok(Accumulator {
            inner: Mutex::new(metrics::Accumulator::new(protocol_arg(protocol)?)),
        })
    }

    /// Scores one frame and keeps its counts; returns the frame's own metrics.
    #[pyo3(signature = (
        pred, gt, *, gt_noc=None, noc_mask=None, all_mask=None, foreground=None,
        calibration=None, depth_gt=None, pred_is_depth=false, id=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn add<'py>(
        &self,
        py: Python<'py>,
        pred: &Bound<'py, PyAny>,
        gt: &Bound<'py, PyAny>,
        gt_noc: Option<Bound<'py, PyAny>>,
        noc_mask: Option<Bound<'py, PyAny>>,
        all_mask: Option<Bound<'py, PyAny>>,
        foreground: Option<Bound<'py, PyAny>>,
        calibration: Option<Bound<'py, PyAny>>,
        depth_gt: Option<Bound<'py, PyAny>>,
        pred_is_depth: bool,
        id: Option<String>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let p = *self.lock()?.protocol();
        let n = self.lock()?.len();
        let extras = Extras {
            gt_noc,
            noc_mask,
            all_mask,
            foreground,
            calibration,
            depth_gt,
        };
        let s = sample(
            &p,
            pred,
            gt,
            extras,
            pred_is_depth,
            id,
            &format!("frame {n}"),
        )?;
        let scored = py.detach(|| p.score(&s)).map_err(py_err)?;
        let out = PyDict::new(py);
        // As `evaluate` and `result` give them: a metric over nothing is None, not NaN.
        for (k, v) in &scored.metrics {
            out.set_item(k, v.is_finite().then_some(*v))?;
        }
        self.lock()?.push(scored);
        Ok(out)
    }

    /// The aggregate over every frame added so far (`fogbench eval --json`'s keys).
    fn result<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let report = self.lock()?.report().map_err(py_err)?;
        json_to_py(py, &report.to_json())
    }

    #[getter]
    fn protocol(&self) -> PyResult<String> {
        Ok(self.lock()?.protocol().name())
    }

    fn __len__(&self) -> PyResult<usize> {
        Ok(self.lock()?.len())
    }

    fn __repr__(&self) -> PyResult<String> {
        let g = self.lock()?;
        Ok(format!(
            "Accumulator(protocol={:?}, frames={})",
            g.protocol().name(),
            g.len()
        ))
    }
}

impl Accumulator {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, metrics::Accumulator>> {
        self.inner
            .lock()
            .map_err(|_| PyValueError::new_err("the accumulator was poisoned by a panic"))
    }
}

/// The protocol names `evaluate` and `Accumulator` take.
#[pyfunction]
pub fn protocols() -> Vec<&'static str> {
    Protocol::NAMES.to_vec()
}
