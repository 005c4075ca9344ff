//! Python bindings: fogbench's fog, metrics, datasets and models on numpy arrays, for
//! researchers who train in PyTorch and want the CLI's fog inside their data loader and the
//! devkits' exact metrics inside their validation loop.
//!
//! The module `fogbench._fogbench` is wrapped by the pure-Python package in `python/fogbench`
//! (docstrings, `fogbench.metrics`, `fogbench.datasets`, `fogbench.models`, `fogbench.io`).
//! Every function calls the same library code as the CLI, releases the GIL while it works and
//! raises Python exceptions carrying the library's message. It is not a second implementation
//! of anything, and it adds no training: models are loaded and run, not trained, from Python.
#![warn(missing_docs)]

mod arrays;
mod datasets;
mod error;
mod fog;
mod io;
mod metrics;
mod models;

use pyo3::prelude::*;

// The binary's allocator: a fogged KITTI pair allocates ~30 MB of buffers per call, which the
// system allocator returns to the kernel and faults in again on the next call (3× the fog
// math's own time in a loop); mimalloc keeps them.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[pymodule]
fn _fogbench(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(fog::fog, m)?)?;
    m.add_function(wrap_pyfunction!(fog::imagenet_c_fog, m)?)?;
    m.add_class::<fog::FogSampler>()?;
    m.add_function(wrap_pyfunction!(fog::_sampler_from_json, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(metrics::protocols, m)?)?;
    m.add_class::<metrics::Accumulator>()?;
    m.add_function(wrap_pyfunction!(datasets::open_dataset, m)?)?;
    m.add_class::<datasets::PyDataset>()?;
    m.add_function(wrap_pyfunction!(datasets::_open_dataset, m)?)?;
    m.add_function(wrap_pyfunction!(models::load, m)?)?;
    m.add_function(wrap_pyfunction!(models::names, m)?)?;
    m.add_class::<models::PyModel>()?;
    m.add_function(wrap_pyfunction!(io::read_image, m)?)?;
    m.add_function(wrap_pyfunction!(io::read_disparity, m)?)?;
    Ok(())
}
