//! `fogbench.models.load`: any model of the registry (`sgm`, `cfdnet:WEIGHTS`,
//! `raft-stereo:FILE.pth`, `ffa:W+sgm`, `preds:DIR`, …) behind one `predict`.

use crate::arrays::{self, Held};
use crate::error::py_err;
use matcher::{Matcher, StereoInput};
use pyo3::prelude::*;

/// A ready model: model.predict(left, right, *, max_disp=None, clean=None, id=None) gives the
/// left view's disparity; model.name names it with every parameter (the cache identity adds
/// the weight files' hashes).
#[pyclass(frozen, name = "Model", module = "fogbench.models")]
pub struct PyModel {
    model: Box<dyn Matcher>,
    spec: String,
}

#[pymethods]
impl PyModel {
    /// The model's name with every parameter, as tables name it (caches add its weight files'
    /// hashes).
    #[getter]
    fn name(&self) -> String {
        self.model.name()
    }

    #[getter]
    fn spec(&self) -> &str {
        &self.spec
    }

    /// Whether `predict` needs the clean pair too (the CFDNet teacher).
    #[getter]
    fn needs_clean_pair(&self) -> bool {
        self.model.needs_clean_pair()
    }

    /// The left view's disparity (H×W float32, NaN where the model gives none).
    #[pyo3(signature = (left, right, *, max_disp=None, clean=None, id=None))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        left: &Bound<'py, PyAny>,
        right: &Bound<'py, PyAny>,
        max_disp: Option<usize>,
        clean: Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>,
        id: Option<String>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let held = [Held::new(left, "left")?, Held::new(right, "right")?];
        let views = [held[0].view("left")?, held[1].view("right")?];
        let clean_held = clean
            .map(|(cl, cr)| -> PyResult<_> {
                Ok([
                    Held::new(&cl, "clean left")?,
                    Held::new(&cr, "clean right")?,
                ])
            })
            .transpose()?;
        let clean_views = match &clean_held {
            Some(h) => Some([h[0].view("clean left")?, h[1].view("clean right")?]),
            None => None,
        };
        // The clean pair the size of the foggy one, every view with the left one's channels
        // (the right view's size is checked with the library's own message, below).
        for v in views.iter().chain(clean_views.iter().flatten()) {
            v.ensure_fits("an input view")?;
        }
        let left_v = &views[0];
        let others = [("right", &views[1])].into_iter().chain(
            clean_views
                .iter()
                .flat_map(|[a, b]| [("clean left", a), ("clean right", b)]),
        );
        for (what, v) in others {
            let size_differs =
                what != "right" && (v.width, v.height) != (left_v.width, left_v.height);
            if size_differs || v.channels != left_v.channels {
                return Err(pyo3::exceptions::PyValueError::new_err(format!(
                    "{what} is {}x{} with {} channel(s) but left is {}x{} with {}",
                    v.width, v.height, v.channels, left_v.width, left_v.height, left_v.channels
                )));
            }
        }
        let model = &self.model;
        let d = py.detach(|| {
            let (l, r) = rayon::join(|| views[0].image("left"), || views[1].image("right"));
            let (l, r) = (l?, r?);
            let clean = match &clean_views {
                Some([a, b]) => {
                    let (a, b) = rayon::join(|| a.image("clean left"), || b.image("clean right"));
                    Some((a?, b?))
                }
                None => None,
            };
            let mut input = StereoInput::new(&l, &r);
            input.max_disp = max_disp;
            input.id = id.as_deref();
            input.clean = clean.as_ref().map(|(a, b)| (a, b));
            input.check_sizes().map_err(py_err)?;
            model.predict(&input).map_err(py_err)
        })?;
        arrays::map_out(py, d.width, d.height, d.data)
    }

    /// Pickles as its spec (DataLoader workers load the model again).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String,))> {
        let load = py.import("fogbench._fogbench")?.getattr("load")?;
        Ok((load, (self.spec.clone(),)))
    }

    fn __repr__(&self) -> String {
        format!("Model({:?})", self.model.name())
    }
}

/// Builds a model from a registry spec, as `--model` takes it: "sgm", "sgm:disp=128",
/// "cfdnet:WEIGHTS.cfd", "raft-stereo:FILE.pth", "ffa:W+sgm", "preds:DIR", "cmd:…".
#[pyfunction]
pub fn load(py: Python<'_>, spec: String) -> PyResult<PyModel> {
    let model = py.detach(|| models::build_str(&spec)).map_err(py_err)?;
    Ok(PyModel { model, spec })
}

/// The registry's model names and what each takes.
#[pyfunction]
pub fn names() -> Vec<(String, String)> {
    models::describe()
}
