//! `fogbench.fog` (one pair, fixed fog, as `fogbench fog`) and `fogbench.FogSampler` (each
//! sample's fog drawn from a preset or ranges by (seed, sample id), as `fogbench synth`).

use crate::arrays::{self, Held, OutPixels};
use crate::error::py_err;
use fogsynth::params::{FogOptions, FogParams, parse_guided, visibility_from_beta};
use fogsynth::plan::BetaSource;
use fogsynth::spec::{Airlight, Amount};
use fogsynth::{FogPlan, FogSpec, PairInput};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use stereo_io::{Calibration, DisparityMap};

/// A pair borrowed from numpy: images as views (converted without the GIL), disparities read.
struct InPair<'py> {
    held: [Held<'py>; 2],
    disp_left: DisparityMap,
    disp_right: Option<DisparityMap>,
}

fn read_pair<'py>(
    left: &Bound<'py, PyAny>,
    right: &Bound<'py, PyAny>,
    disp_left: &Bound<'py, PyAny>,
    disp_right: Option<&Bound<'py, PyAny>>,
) -> PyResult<InPair<'py>> {
    let held = [Held::new(left, "left")?, Held::new(right, "right")?];
    let (l, r) = (held[0].view("left")?, held[1].view("right")?);
    l.ensure_fits("left")?;
    r.ensure_fits("right")?;
    let size = (l.width, l.height);
    arrays::same_size("right", (r.width, r.height), size)?;
    if l.pixel() != r.pixel() || l.channels != r.channels {
        return Err(PyValueError::new_err(format!(
            "left and right differ in kind: {:?} with {} channel(s) against {:?} with {}",
            l.pixel(),
            l.channels,
            r.pixel(),
            r.channels
        )));
    }
    let disp_left = arrays::disparity(disp_left, "disp_left")?;
    arrays::same_size("disp_left", (disp_left.width, disp_left.height), size)?;
    let disp_right = disp_right
        .map(|d| arrays::disparity(d, "disp_right"))
        .transpose()?;
    if let Some(d) = &disp_right {
        arrays::same_size("disp_right", (d.width, d.height), size)?;
    }
    drop((l, r));
    Ok(InPair {
        held,
        disp_left,
        disp_right,
    })
}

/// A fogged pair, quantised, with its transmissions.
struct OutPair {
    left: (OutPixels, [usize; 3]),
    right: (OutPixels, [usize; 3]),
    t: (Vec<f32>, Vec<f32>),
    size: (usize, usize),
}

/// The fog to apply: what `fog_pair` takes besides the pair.
struct Fog<'a> {
    calib: &'a Calibration,
    params: FogParams,
    opts: &'a FogOptions,
    salt: u64,
}

/// Converts the pair, fogs it and quantises the result, all without the GIL. Contiguous 8-bit
/// grey or RGB pairs under the one-pass options go straight from bytes to bytes
/// (`fogsynth::fog_pair_u8`, the same bytes); everything else through float images.
fn fog_without_gil(py: Python<'_>, pair: &InPair<'_>, fog: &Fog<'_>) -> PyResult<(OutPair, bool)> {
    let (l, r) = (pair.held[0].view("left")?, pair.held[1].view("right")?);
    let (pixel, flat) = (l.pixel(), l.flat);
    let (dl, dr) = (&pair.disp_left, pair.disp_right.as_ref());
    let size = (dl.width, dl.height);
    py.detach(|| -> PyResult<(OutPair, bool)> {
        if let (Some(ls), Some(rs)) = (l.bytes(), r.bytes())
            && let Some(f) =
                fogsynth::fog_pair_u8(ls, rs, l.channels, dl, dr, fog.calib, &fog.params, fog.opts)
                    .map_err(py_err)?
        {
            let dims = [size.1, size.0, l.channels];
            return Ok((
                OutPair {
                    left: (OutPixels::U8(f.left), dims),
                    right: (OutPixels::U8(f.right), dims),
                    t: (f.t_left, f.t_right),
                    size,
                },
                flat,
            ));
        }
        let (li, ri) = rayon::join(|| l.image("left"), || r.image("right"));
        let input = PairInput {
            left: &li?,
            right: &ri?,
            disp_left: dl,
            disp_right: dr,
            calib: fog.calib,
        };
        let f = fogsynth::fog_pair(&input, &fog.params, fog.opts, fog.salt).map_err(py_err)?;
        let (left, right) = rayon::join(
            || arrays::quantise(f.left, pixel),
            || arrays::quantise(f.right, pixel),
        );
        Ok((
            OutPair {
                left,
                right,
                t: (f.t_left, f.t_right),
                size,
            },
            flat,
        ))
    })
}

/// The fogged pair as numpy (in the input's sample type), with the transmissions if asked.
fn pair_out<'py>(
    py: Python<'py>,
    (out, flat): (OutPair, bool),
    transmission: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    let (w, h) = out.size;
    let mut items = vec![
        arrays::pixels_out(py, out.left, flat)?,
        arrays::pixels_out(py, out.right, flat)?,
    ];
    if transmission {
        items.push(arrays::map_out(py, w, h, out.t.0)?);
        items.push(arrays::map_out(py, w, h, out.t.1)?);
    }
    PyTuple::new(py, items)
}

/// A guided-filter argument: `(radius, eps)` or `"R,EPS"`.
fn guided_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(usize, f32)>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(s) = obj.extract::<String>() {
        return parse_guided(&s)
            .map(Some)
            .map_err(|e| PyValueError::new_err(e.to_string()));
    }
    let (r, eps): (usize, f32) = obj.extract().map_err(|_| {
        PyTypeError::new_err("guided takes (radius, eps) or \"R,EPS\", e.g. (20, 1e-3)")
    })?;
    parse_guided(&format!("{r},{eps}"))
        .map(Some)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The string form of a guided-filter argument, as a config writes it.
fn guided_string(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<String>> {
    Ok(guided_arg(obj)?.map(|(r, eps)| format!("{r},{eps}")))
}

/// An airlight argument: a grey value or an (r, g, b) triple.
fn airlight_arg(obj: &Bound<'_, PyAny>) -> PyResult<[f32; 3]> {
    // The decimal a Python float prints, parsed to f32 as the CLI parses `--airlight` (going
    // through f64 could round twice).
    let f32_of = |v: f64| format!("{v}").parse::<f32>().unwrap_or(v as f32);
    if let Ok(v) = obj.extract::<f64>() {
        return Ok([f32_of(v); 3]);
    }
    let c: (f64, f64, f64) = obj.extract().map_err(|_| {
        PyTypeError::new_err("airlight takes a grey value or an (r, g, b) triple in [0, 1]")
    })?;
    Ok([f32_of(c.0), f32_of(c.1), f32_of(c.2)])
}

/// Fogs a stereo pair: I = J·T + A·(1 − T), T = exp(−∫β dz), each view with its own depth.
///
/// The same result, byte for byte, as `fogbench fog` on the same pixels.
///
/// left, right: H×W, H×W×1, H×W×3 arrays of uint8, uint16 or float32 (in [0, 1]); the
///     fogged pair comes back in the same type and shape. H×W×2 and H×W×4 (with alpha) are
///     fogged as grey and RGB, alpha dropped as the file readers drop it.
/// disp_left: H×W float disparity of the left view (NaN, inf or ≤ 0 is invalid: see sky).
/// disp_right: the right view's; without it the left map is forward-warped.
/// focal, baseline, doffs: depth Z = focal·baseline / (d + doffs).
/// principal: (cx, cy), for distance="ray" and height fog (default: the image centre).
/// beta: attenuation in 1/m; or visibility in m (β = ln 20 / V). One of the two.
/// airlight: grey value or (r, g, b) in [0, 1] (default 1).
/// sky: "infinite" (T = 0), "clamp:D" (the first author's rule, D = 0.1 px) or "nearest".
/// linear: blend in linear light (decode sRGB first, encode after).
/// distance: "planar" (depth) or "ray" (length of the viewing ray).
/// guided: (radius, eps) guided filter of T on the clean image (Foggy Cityscapes: (20, 1e-3)).
/// profile: "homogeneous", "height:scale=H,camera_height=h[,pitch=DEG]" or
///     "noise:scale=S[,amp=A][,octaves=N][,step=S]".
/// seed: seed of the noise profile's field.
/// return_transmission: also return both views' transmission maps (H×W float32).
///
/// Returns (left, right) or (left, right, t_left, t_right).
#[pyfunction]
#[pyo3(signature = (
    left, right, disp_left, disp_right=None, *, focal, baseline, doffs=0.0, principal=None,
    beta=None, visibility=None, airlight=None, sky="infinite", linear=false, distance="planar",
    guided=None, profile=None, seed=0, return_transmission=false
))]
#[allow(clippy::too_many_arguments)]
pub fn fog<'py>(
    py: Python<'py>,
    left: &Bound<'py, PyAny>,
    right: &Bound<'py, PyAny>,
    disp_left: &Bound<'py, PyAny>,
    disp_right: Option<&Bound<'py, PyAny>>,
    focal: f64,
    baseline: f64,
    doffs: f64,
    principal: Option<(f64, f64)>,
    beta: Option<f64>,
    visibility: Option<f64>,
    airlight: Option<&Bound<'py, PyAny>>,
    sky: &str,
    linear: bool,
    distance: &str,
    guided: Option<&Bound<'py, PyAny>>,
    profile: Option<&str>,
    seed: u64,
    return_transmission: bool,
) -> PyResult<Bound<'py, PyTuple>> {
    // One pair's fog goes through the same rules as the CLI's flags and the configs.
    let spec = FogSpec {
        beta: beta.map(Amount::Value),
        visibility: visibility.map(Amount::Value),
        sky: Some(sky.to_string()),
        linear,
        distance: Some(distance.to_string()),
        guided: guided_string(guided)?,
        beta_profile: profile.map(str::to_string),
        ..Default::default()
    };
    let plan = spec.plan(seed).map_err(py_err)?;
    let BetaSource::Fixed(beta) = plan.beta else {
        return Err(PyValueError::new_err(
            "beta and visibility take one number here",
        ));
    };
    let mut calib = Calibration::new(focal, baseline, doffs, "arguments");
    if let Some((cx, cy)) = principal {
        if !(cx.is_finite() && cy.is_finite()) {
            return Err(PyValueError::new_err(
                "principal: (cx, cy) must be finite pixel coordinates",
            ));
        }
        calib.cx = cx;
        calib.cy = cy;
    }
    calib.validate().map_err(py_err)?;
    let params = FogParams {
        beta,
        airlight: match airlight {
            Some(a) if !a.is_none() => airlight_arg(a)?,
            _ => [1.0; 3],
        },
    };
    params.validate().map_err(py_err)?;
    let opts = plan.opts;
    let pair = read_pair(left, right, disp_left, disp_right)?;
    let out = fog_without_gil(
        py,
        &pair,
        &Fog {
            calib: &calib,
            params,
            opts: &opts,
            salt: seed,
        },
    )?;
    pair_out(py, out, return_transmission)
}

/// A β or visibility argument: a number, `"LO:HI"` or a `(lo, hi)` pair.
fn amount_arg(obj: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Amount>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(Some(Amount::Value(v)));
    }
    if let Ok(s) = obj.extract::<String>() {
        return Ok(Some(Amount::Range(s)));
    }
    let (lo, hi): (f64, f64) = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{what} takes a number, \"LO:HI\" or a (lo, hi) pair"
        ))
    })?;
    Ok(Some(Amount::Range(format!("{lo}:{hi}"))))
}

/// An airlight argument for a sampler: grey, (r, g, b), `"LO:HI"` or a grey (lo, hi) range.
fn sampler_airlight(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Airlight>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(Some(Airlight::Grey(v)));
    }
    if let Ok(s) = obj.extract::<String>() {
        return Ok(Some(Airlight::Range(s)));
    }
    if let Ok((r, g, b)) = obj.extract::<(f64, f64, f64)>() {
        return Ok(Some(Airlight::Colour([r, g, b])));
    }
    let (lo, hi): (f64, f64) = obj.extract().map_err(|_| {
        PyTypeError::new_err(
            "airlight takes a grey value, an (r, g, b) triple, \"LO:HI\" or a (lo, hi) range",
        )
    })?;
    Ok(Some(Airlight::Range(format!("{lo}:{hi}"))))
}

/// A calibration dict (`focal`, `baseline`, optional `doffs`, `cx`, `cy`), as
/// `fogbench.datasets` samples carry.
pub fn calibration_arg(obj: &Bound<'_, PyAny>) -> PyResult<Calibration> {
    let d = obj.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(
            "calibration takes a dict with focal and baseline (and optionally doffs, cx, cy)",
        )
    })?;
    let num = |k: &str, default: Option<f64>| -> PyResult<f64> {
        match d.get_item(k)? {
            Some(v) if !v.is_none() => v
                .extract::<f64>()
                .map_err(|_| PyTypeError::new_err(format!("calibration[{k:?}] must be a number"))),
            _ => default.ok_or_else(|| PyValueError::new_err(format!("calibration needs {k:?}"))),
        }
    };
    let mut c = Calibration::new(
        num("focal", None)?,
        num("baseline", None)?,
        num("doffs", Some(0.0))?,
        "calibration dict",
    );
    c.cx = num("cx", Some(f64::NAN))?;
    c.cy = num("cy", Some(f64::NAN))?;
    c.validate().map_err(py_err)?;
    Ok(c)
}

/// Each sample's fog drawn from (seed, sample id) exactly as `fogbench synth --seed` draws it,
/// so fog made on the fly in a data loader reproduces a `synth` run.
///
/// FogSampler(preset=None, *, beta=None, visibility=None, airlight=None, calibration=None,
///            focal=None, baseline=None, sky=None, linear=False, distance=None, guided=None,
///            profile=None, seed=0)
///
/// preset: "dssmd-sceneflow", "dssmd-kitti" (the CFDNet first author's β and airlight sets,
///     with their fixed focal and baseline) or "fitted:FILE" (a `fogbench fit-fog` manifest).
/// beta, visibility: a number, "LO:HI" or (lo, hi) (uniform; visibility in metres).
/// airlight: grey, (r, g, b), "LO:HI" or (lo, hi).
/// calibration: "preset" (a preset's f and B, the default) or "dataset" (each sample's own);
///     focal and baseline fix both for every sample.
/// sky, linear, distance, guided, profile: as in fogbench.fog (a preset sets its own sky).
///
/// sampler.params(sample_id) gives the drawn β, visibility and airlight;
/// sampler(sample_id, left, right, disp_left, disp_right=None, calibration=None) fogs a pair
/// (calibration: the sample's own dict, as fogbench.datasets gives it).
#[pyclass(frozen, module = "fogbench")]
pub struct FogSampler {
    plan: FogPlan,
    spec: FogSpec,
}

#[pymethods]
impl FogSampler {
    #[new]
    #[pyo3(signature = (
        preset=None, *, beta=None, visibility=None, airlight=None, calibration=None, focal=None,
        baseline=None, sky=None, linear=false, distance=None, guided=None, profile=None, seed=0
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        preset: Option<String>,
        beta: Option<&Bound<'_, PyAny>>,
        visibility: Option<&Bound<'_, PyAny>>,
        airlight: Option<&Bound<'_, PyAny>>,
        calibration: Option<String>,
        focal: Option<f64>,
        baseline: Option<f64>,
        sky: Option<String>,
        linear: bool,
        distance: Option<String>,
        guided: Option<&Bound<'_, PyAny>>,
        profile: Option<String>,
        seed: u64,
    ) -> PyResult<Self> {
        if let Some(file) = preset.as_deref().and_then(|p| p.strip_prefix("fitted:"))
            && !std::path::Path::new(file).exists()
        {
            return Err(pyo3::exceptions::PyFileNotFoundError::new_err(format!(
                "fitted fog {file}: no such file (a fogbench fit-fog fitted.csv)"
            )));
        }
        let spec = FogSpec {
            preset,
            beta: amount_arg(beta, "beta")?,
            visibility: amount_arg(visibility, "visibility")?,
            airlight: sampler_airlight(airlight)?,
            calibration,
            focal,
            baseline,
            sky,
            distance,
            linear,
            guided: guided_string(guided)?,
            beta_profile: profile,
            median_transmission: None,
            imagenet_c: None,
        };
        let plan = spec.plan(seed).map_err(py_err)?;
        plan.validate().map_err(py_err)?;
        Ok(FogSampler { plan, spec })
    }

    /// The fog drawn for `sample_id`: β (1/m), visibility (m), airlight (r, g, b) and the salt
    /// of a noise profile's field.
    fn params<'py>(&self, py: Python<'py>, sample_id: &str) -> PyResult<Bound<'py, PyDict>> {
        let d = self.plan.draw(sample_id);
        let out = PyDict::new(py);
        out.set_item("beta", d.params.beta)?;
        out.set_item("visibility", visibility_from_beta(d.params.beta))?;
        // The f32 airlight as its shortest decimal (0.99, not 0.9900000095…), as the manifest
        // writes it.
        let a = d
            .params
            .airlight
            .map(|v| format!("{v}").parse::<f64>().unwrap_or(f64::from(v)));
        out.set_item("airlight", (a[0], a[1], a[2]))?;
        out.set_item("salt", d.salt)?;
        Ok(out)
    }

    /// The focal length and baseline the sampler imposes on every sample (a preset's), if any.
    #[getter]
    fn fixed_calibration(&self) -> Option<(f64, f64)> {
        self.plan.calib
    }

    /// Fogs one sample's pair with its drawn fog; `calibration` is the sample's own (a dict
    /// with focal and baseline), needed unless the sampler fixes one.
    #[pyo3(signature = (sample_id, left, right, disp_left, disp_right=None, calibration=None, *, return_transmission=false))]
    #[allow(clippy::too_many_arguments)]
    fn __call__<'py>(
        &self,
        py: Python<'py>,
        sample_id: &str,
        left: &Bound<'py, PyAny>,
        right: &Bound<'py, PyAny>,
        disp_left: &Bound<'py, PyAny>,
        disp_right: Option<&Bound<'py, PyAny>>,
        calibration: Option<&Bound<'py, PyAny>>,
        return_transmission: bool,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let own = match calibration {
            Some(c) if !c.is_none() => Some(calibration_arg(c)?),
            _ => None,
        };
        let pair = read_pair(left, right, disp_left, disp_right)?;
        // What `FogPlan::fog` does, in the two steps the 8-bit path needs.
        let calib = self.plan.calibration_for(own).map_err(py_err)?;
        let d = self.plan.draw(sample_id);
        let out = fog_without_gil(
            py,
            &pair,
            &Fog {
                calib: &calib,
                params: d.params,
                opts: &self.plan.opts,
                salt: d.salt,
            },
        )?;
        pair_out(py, out, return_transmission)
    }

    /// Pickles as its configuration (DataLoader workers started by spawn or forkserver get
    /// the same sampler).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (String, u64))> {
        let rebuild = py
            .import("fogbench._fogbench")?
            .getattr("_sampler_from_json")?;
        let json =
            serde_json::to_string(&self.spec).map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((rebuild, (json, self.plan.seed)))
    }

    fn __repr__(&self) -> String {
        format!(
            "FogSampler({}, seed={})",
            serde_json::to_string(&self.spec).unwrap_or_default(),
            self.plan.seed
        )
    }
}

/// A sampler from its pickled configuration.
#[pyfunction]
pub fn _sampler_from_json(json: &str, seed: u64) -> PyResult<FogSampler> {
    let spec: FogSpec =
        serde_json::from_str(json).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let plan = spec.plan(seed).map_err(py_err)?;
    Ok(FogSampler { plan, spec })
}

/// ImageNet-C's depth-agnostic fog, byte for byte the ``imagecorruptions`` package's
/// ``np.random.seed(seed); corrupt(image, corruption_name='fog', severity=severity)``.
///
/// image: uint8 H×W or H×W×3 (at least 32×32), as the package takes it.
/// severity: 1–5.
/// seed: numpy's legacy seed, 0 … 2**32 − 1.
///
/// Returns a uint8 H×W×3 array (grey images come back with three equal channels, as from
/// ``corrupt``).
#[pyfunction]
#[pyo3(signature = (image, severity, seed=0))]
pub fn imagenet_c_fog<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    severity: u32,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let held = Held::new(image, "image")?;
    let view = held.view("image")?;
    if view.pixel() != arrays::PixelType::U8 || !(view.channels == 1 || view.channels == 3) {
        return Err(PyTypeError::new_err(format!(
            "image: expected uint8 H×W or H×W×3 (as imagecorruptions takes it), got {}",
            arrays::describe(image)
        )));
    }
    view.ensure_fits("image")?;
    let (w, h) = (view.width, view.height);
    let img = view.image("image")?;
    let out =
        py.detach(move || fogsynth::imagenet_c::fog_rgb8(&img.to_rgb8(), w, h, severity, seed));
    let out = out.map_err(|e| PyValueError::new_err(e.to_string()))?;
    arrays::pixels_out(py, (OutPixels::U8(out), [h, w, 3]), false)
}
