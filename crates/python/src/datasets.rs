//! `fogbench.datasets.open`: a dataset folder in any layout fogbench reads (SceneFlow, KITTI,
//! Middlebury, ETH3D, PixelAccurateDepth, DrivingStereo, FlyingShapes), its samples as dicts
//! of numpy arrays, read the way `fogbench eval` and `fogbench synth` read them.

use crate::arrays;
use crate::error::py_err;
use crate::metrics::json_to_py;
use pyo3::exceptions::{PyIndexError, PyKeyError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use stereo_io::layout::{self, Dataset, LayoutKind, LayoutOptions, Sample, split};
use stereo_io::{Calibration, DisparityMap, Image};

/// Everything read from one sample's files.
struct Loaded {
    left: Image,
    right: Image,
    disp_left: Option<DisparityMap>,
    disp_right: Option<DisparityMap>,
    disp_left_noc: Option<DisparityMap>,
    masks: Option<(Vec<bool>, Vec<bool>)>,
    foreground: Option<Vec<bool>>,
    depth_gt: Option<(usize, usize, Vec<f32>)>,
    calibration: Option<Calibration>,
}

fn load(s: &Sample) -> stereo_io::Result<Loaded> {
    let (left, right) = s.read_pair()?;
    let size = Some((left.width, left.height));
    Ok(Loaded {
        // Depth GT is checked against its own size, not the image's, as `fogbench eval`
        // reads it (PixelAccurateDepth scores depth maps, whatever the images are).
        disp_left: s.read_disp_left(if s.depth_gt.is_some() { None } else { size })?,
        disp_right: s.read_disp_right(size)?,
        disp_left_noc: s.read_disp_left_noc(size)?,
        masks: s.read_masks_left()?,
        foreground: s.read_foreground()?,
        depth_gt: s.read_depth_gt()?,
        // A sample without a calibration is still a sample (fog then needs one given).
        calibration: s.calibration().ok(),
        left,
        right,
    })
}

fn image<'py>(py: Python<'py>, img: Image) -> PyResult<Bound<'py, PyAny>> {
    let pixel = match img.bit_depth {
        stereo_io::image::BitDepth::Eight => arrays::PixelType::U8,
        stereo_io::image::BitDepth::Sixteen => arrays::PixelType::U16,
    };
    let flat = img.channels == 1;
    arrays::image_out(py, img, pixel, flat)
}

fn disparity<'py>(py: Python<'py>, d: Option<DisparityMap>) -> PyResult<Option<Bound<'py, PyAny>>> {
    d.map(|d| arrays::map_out(py, d.width, d.height, d.data))
        .transpose()
}

/// A calibration as a dict (`focal`, `baseline`, `doffs`, `cx`, `cy`, `source`).
pub fn calibration_dict<'py>(py: Python<'py>, c: &Calibration) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("focal", c.focal)?;
    d.set_item("baseline", c.baseline)?;
    d.set_item("doffs", c.doffs)?;
    d.set_item("cx", c.cx)?;
    d.set_item("cy", c.cy)?;
    d.set_item("source", &c.source)?;
    Ok(d)
}

fn path_str(p: &Option<std::path::PathBuf>) -> Option<String> {
    p.as_ref().map(|p| p.display().to_string())
}

fn sample_dict<'py>(py: Python<'py>, s: &Sample, l: Loaded) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let (w, h) = (l.left.width, l.left.height);
    d.set_item("id", &s.id)?;
    d.set_item("left", image(py, l.left)?)?;
    d.set_item("right", image(py, l.right)?)?;
    d.set_item("disp_left", disparity(py, l.disp_left)?)?;
    d.set_item("disp_right", disparity(py, l.disp_right)?)?;
    d.set_item("disp_left_noc", disparity(py, l.disp_left_noc)?)?;
    let (noc, all) = match &l.masks {
        Some((n, a)) => (
            Some(arrays::mask_out(py, w, h, n)?),
            Some(arrays::mask_out(py, w, h, a)?),
        ),
        None => (None, None),
    };
    d.set_item("noc_mask", noc)?;
    d.set_item("all_mask", all)?;
    d.set_item(
        "foreground",
        l.foreground
            .as_ref()
            .map(|f| arrays::mask_out(py, w, h, f))
            .transpose()?,
    )?;
    d.set_item(
        "depth_gt",
        l.depth_gt
            .map(|(dw, dh, z)| arrays::map_out(py, dw, dh, z))
            .transpose()?,
    )?;
    d.set_item(
        "calibration",
        l.calibration
            .as_ref()
            .map(|c| calibration_dict(py, c))
            .transpose()?,
    )?;
    let paths = PyDict::new(py);
    paths.set_item("left", s.left.display().to_string())?;
    paths.set_item("right", s.right.display().to_string())?;
    paths.set_item("disp_left", path_str(&s.disp_left))?;
    paths.set_item("disp_right", path_str(&s.disp_right))?;
    paths.set_item("disp_left_noc", path_str(&s.disp_left_noc))?;
    d.set_item("paths", paths)?;
    Ok(d)
}

/// A dataset opened by fogbench.datasets.open: len(ds), ds[i] or ds["id"] (a sample dict),
/// iteration, ds.ids, ds.layout, ds.root and ds.info() (what `fogbench info --json` prints).
#[pyclass(frozen, name = "Dataset", module = "fogbench.datasets", sequence)]
pub struct PyDataset {
    ds: Dataset,
    /// How it was opened (root, layout, split, pass), for pickling.
    args: (
        std::path::PathBuf,
        Option<String>,
        Option<String>,
        Option<String>,
    ),
}

#[pymethods]
impl PyDataset {
    #[getter]
    fn layout(&self) -> &'static str {
        self.ds.layout.name()
    }

    #[getter]
    fn root(&self) -> String {
        self.ds.root.display().to_string()
    }

    /// Every sample id, in order.
    #[getter]
    fn ids(&self) -> Vec<String> {
        self.ds.samples.iter().map(|s| s.id.clone()).collect()
    }

    fn __len__(&self) -> usize {
        self.ds.samples.len()
    }

    /// A sample by position (negative from the end) or by id.
    fn __getitem__<'py>(
        &self,
        py: Python<'py>,
        key: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.ds.samples.len();
        let s = if let Ok(i) = key.extract::<isize>() {
            let j = if i < 0 { i + n as isize } else { i };
            if j < 0 || j as usize >= n {
                return Err(PyIndexError::new_err(format!(
                    "sample {i} out of range ({n} samples)"
                )));
            }
            &self.ds.samples[j as usize]
        } else if let Ok(id) = key.extract::<String>() {
            self.ds
                .samples
                .iter()
                .find(|s| s.id == id)
                .ok_or_else(|| PyKeyError::new_err(format!("no sample with id {id:?}")))?
        } else {
            return Err(PyTypeError::new_err(
                "index a dataset with an int position or a str sample id",
            ));
        };
        let loaded = py.detach(|| load(s)).map_err(py_err)?;
        sample_dict(py, s, loaded)
    }

    /// The summary `fogbench info --json` prints (sizes, GT kinds, disparity range).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let info = py
            .detach(|| stereo_io::info::summarize(&self.ds, &|| {}))
            .map_err(py_err)?;
        let v = serde_json::to_value(&info)
            .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
        json_to_py(py, &v)
    }

    /// Pickles as how it was opened (DataLoader workers reopen it).
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        (
            std::path::PathBuf,
            Option<String>,
            Option<String>,
            Option<String>,
        ),
    )> {
        let reopen = py.import("fogbench._fogbench")?.getattr("_open_dataset")?;
        Ok((reopen, self.args.clone()))
    }

    fn __repr__(&self) -> String {
        format!(
            "Dataset(root={:?}, layout={:?}, samples={})",
            self.ds.root.display().to_string(),
            self.ds.layout.name(),
            self.ds.samples.len()
        )
    }
}

/// Opens a dataset folder: open(root, layout=None, split=None, *, pass_=None).
///
/// layout: detected unless named ("sceneflow", "kitti2015", "middlebury2014", "eth3d",
///     "pixelaccurate", "drivingstereo", "flyingshapes", …).
/// split: a file of ids or paths, "sceneflow-test", "weather:foggy", "first:N", ….
/// pass_: SceneFlow's "clean" or "final".
#[pyfunction]
#[pyo3(name = "open", signature = (root, layout=None, split=None, *, pass_=None))]
pub fn open_dataset(
    py: Python<'_>,
    root: std::path::PathBuf,
    layout: Option<&str>,
    split: Option<String>,
    pass_: Option<String>,
) -> PyResult<PyDataset> {
    let args = (
        root.clone(),
        layout.map(str::to_string),
        split.clone(),
        pass_.clone(),
    );
    let kind = layout
        .map(LayoutKind::parse)
        .transpose()
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
    if !root.exists() {
        return Err(pyo3::exceptions::PyFileNotFoundError::new_err(format!(
            "{}: no such dataset folder",
            root.display()
        )));
    }
    let opts = LayoutOptions {
        pass: pass_,
        ..Default::default()
    };
    let ds = py
        .detach(|| -> stereo_io::Result<Dataset> {
            let mut ds = layout::discover(&root, kind, &opts)?;
            if let Some(s) = &split {
                split::apply(&mut ds, s)?;
            }
            Ok(ds)
        })
        .map_err(py_err)?;
    Ok(PyDataset { ds, args })
}

/// `open` with every argument positional, for unpickling.
#[pyfunction]
#[pyo3(signature = (root, layout, split, pass_))]
pub fn _open_dataset(
    py: Python<'_>,
    root: std::path::PathBuf,
    layout: Option<&str>,
    split: Option<String>,
    pass_: Option<String>,
) -> PyResult<PyDataset> {
    open_dataset(py, root, layout, split, pass_)
}
