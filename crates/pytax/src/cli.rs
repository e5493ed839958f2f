//! The `taxsim` command line for the wheel's console script (`pytax._cli`).

use std::ffi::OsString;

use pyo3::prelude::*;

/// Runs the `taxsim` command line on `argv` (argv[0] is the program name shown in `--help`)
/// and returns its exit code. The GIL is released for the whole run: demos take minutes and
/// use worker threads.
#[pyfunction]
pub fn taxsim_main(py: Python<'_>, argv: Vec<OsString>) -> u8 {
    py.detach(|| taxsim::cli::run(argv))
}
