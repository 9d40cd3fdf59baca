//! `flexlink._core`: the Python skin of the flexlink core. Every function here converts
//! its arguments, delegates to the core library and converts the answer back; the
//! physics, the control and the studies live in the `flexlink` crate only.

#![warn(missing_docs)]

mod arrays;
mod bench;
mod controller;
mod errors;
mod identify;
mod interruptible;
mod plant;
mod result;
mod rig;
mod scenario;
mod study;
mod tune;

use flexlink::numerics::kernel::Kernel;
use pyo3::prelude::*;

/// The compiled copy of the numerical kernels in use: `"avx2+fma"` or `"portable"`
/// (pinned by `FLEXLINK_KERNEL=portable` before the import).
#[pyfunction]
fn kernel() -> &'static str {
    Kernel::active().name()
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // As the CLI: a malformed FLEXLINK_KERNEL fails the import instead of being ignored.
    Kernel::activate_from_env().map_err(errors::invalid)?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<result::PyRunResult>()?;
    m.add_class::<plant::PyPlant>()?;
    m.add_class::<controller::PyController>()?;
    m.add("RunError", m.py().get_type::<errors::RunError>())?;
    m.add_function(wrap_pyfunction!(study::montecarlo_csv, m)?)?;
    m.add_function(wrap_pyfunction!(study::compare_csv, m)?)?;
    m.add_function(wrap_pyfunction!(study::sweep_csv, m)?)?;
    m.add_function(wrap_pyfunction!(bench::time_steps_ns, m)?)?;
    m.add_function(wrap_pyfunction!(kernel, m)?)?;
    m.add_function(wrap_pyfunction!(rig::serve, m)?)?;
    m.add_class::<identify::PyIdentification>()?;
    m.add_function(wrap_pyfunction!(identify::identify_csv, m)?)?;
    m.add_function(wrap_pyfunction!(identify::excite, m)?)?;
    m.add_function(wrap_pyfunction!(identify::default_identify_scenario, m)?)?;
    m.add_function(wrap_pyfunction!(rig::emulate_rig, m)?)?;
    m.add_function(wrap_pyfunction!(tune::tune_spec, m)?)?;
    m.add_function(wrap_pyfunction!(tune::tune_run, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
