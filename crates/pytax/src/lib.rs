//! Python bindings of taxpolicy's Rust crates. Bindings only: every function converts arrays,
//! releases the GIL around heavy work and maps errors; the logic lives in the crates.

use pyo3::prelude::*;

// mimalloc keeps freed pages for reuse. glibc's malloc gives each render's image buffers back to
// the kernel and faults them in again: a third to a half of the five cameras' time on two threads
// (docs/performance.md, 2026-12-23). Rust's allocations only; numpy and torch keep the C library's.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

mod arrays;
mod cli;
mod dicts;
mod episode;
mod errors;
mod geometry;
mod phases;
mod robot;
mod samples;
mod sim;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_function(wrap_pyfunction!(geometry::procrustes, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::procrustes_batch, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::two_way_procrustes, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::farthest_point_sample, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::voxel_downsample, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::remove_outliers, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::downsample, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::knn, m)?)?;
    m.add_function(wrap_pyfunction!(geometry::detect_keyframes, m)?)?;
    m.add_class::<episode::PyEpisode>()?;
    m.add_function(wrap_pyfunction!(episode::read_episode, m)?)?;
    m.add_function(wrap_pyfunction!(episode::episode_summary, m)?)?;
    m.add_function(wrap_pyfunction!(samples::keyframe_samples, m)?)?;
    m.add_function(wrap_pyfunction!(samples::split_action_anchor, m)?)?;
    m.add_function(wrap_pyfunction!(episode::synthetic_episode, m)?)?;
    m.add_class::<robot::PyPanda>()?;
    m.add_class::<sim::PyEnv>()?;
    m.add_function(wrap_pyfunction!(sim::tasks, m)?)?;
    m.add("DEFAULT_CAMERAS", sim::default_cameras())?;
    m.add_function(wrap_pyfunction!(sim::run_expert, m)?)?;
    m.add_function(wrap_pyfunction!(sim::generate_demos, m)?)?;
    m.add_function(wrap_pyfunction!(cli::taxsim_main, m)?)?;
    Ok(())
}
