//! Python bindings of taxpolicy's Rust crates. Bindings only: every function converts arrays,
//! releases the GIL around heavy work and maps errors; the logic lives in the crates.

use pyo3::prelude::*;

mod arrays;
mod errors;
mod geometry;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(geometry::procrustes, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::procrustes_batch, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::two_way_procrustes, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::farthest_point_sample, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::voxel_downsample, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::remove_outliers, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::knn, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::detect_keyframes, m)?)?;
    Ok(())
}
