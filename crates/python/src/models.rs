//! `fogbench.models.load`: any model of the registry (`sgm`, `cfdnet:WEIGHTS`,
//! `raft-stereo:FILE.pth`, `ffa:W+sgm`, `preds:DIR`, …) behind one `predict`.

use crate::arrays::{self, Held};
use crate::error::py_err;
use matcher::{Matcher, StereoInput};
use pyo3::prelude::*;

/// A ready model: model.predict(left, right, *, max_disp=None, clean=None, id=None) gives the
/// left view's disparity; model.name is its identity (parameters and weight files).
#[pyclass(frozen, name = "Model", module = "fogbench.models")]
pub struct PyModel {
    model: Box<dyn Matcher>,
    spec: String,
}

#[pymethods]
impl PyModel {
    /// The model's identity (its parameters and weight files), as tables and caches name it.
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
        let model = &self.model;
        let d = py
            .detach(|| {
                let (l, r) = rayon::join(|| views[0].image(), || views[1].image());
                let clean = clean_views
                    .as_ref()
                    .map(|[a, b]| rayon::join(|| a.image(), || b.image()));
                let mut input = StereoInput::new(&l, &r);
                input.max_disp = max_disp;
                input.id = id.as_deref();
                input.clean = clean.as_ref().map(|(a, b)| (a, b));
                input.check_sizes()?;
                model.predict(&input)
            })
            .map_err(py_err)?;
        arrays::map_out(py, d.width, d.height, d.data)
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
pub fn names() -> Vec<(&'static str, &'static str)> {
    models::describe()
}
