//! Python bindings of rpr3 (`rpr3._rpr3`): array conversion, error mapping, GIL release.
//! No mechanics here: everything is computed by `rpr3-core`.

// `!(x > 0.0)` rejects NaN with the out-of-range values: deliberate.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// pyo3 functions return tuples of arrays to Python.
#![allow(clippy::type_complexity)]

mod control;
mod convert;
mod design;
mod errors;
mod family;
mod family_dynamics;
mod files;
mod ident;
mod log;
mod robot;
mod simulate;
mod workspace;

use pyo3::prelude::*;

/// rpr3's compiled core. Use the `rpr3` package, which re-exports it.
#[pymodule]
fn _rpr3(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<robot::PyRobot>()?;
    errors::register(m)?;
    m.add_class::<simulate::PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(planar_mobility, m)?)?;
    m.add_function(wrap_pyfunction!(defaults, m)?)?;
    control::register(m)?;
    ident::register(m)?;
    workspace::register(m)?;
    log::register(m)?;
    files::register(m)?;
    design::register(m)?;
    family::register(m)?;
    Ok(())
}

/// Grübler–Kutzbach mobility of a planar mechanism, 3·b − 2·j1 − j2 (b moving bodies,
/// j1 one-degree-of-freedom joints, j2 two-degree-of-freedom joints).
#[pyfunction]
#[pyo3(signature = (moving_bodies, one_dof_joints, two_dof_joints=0))]
fn planar_mobility(moving_bodies: u32, one_dof_joints: u32, two_dof_joints: u32) -> i64 {
    rpr3_core::planar_mobility(moving_bodies, one_dof_joints, two_dof_joints)
}

/// The core's defaults that the Python package shows in its own signatures and options, a
/// dict: ``design_orientations`` (tuple of float, rad), ``design_grid_nodes`` (int),
/// ``design_quantile`` (float) of ``rpr3.design.evaluate``; ``live_host`` (str),
/// ``live_port`` (int), ``live_speed`` (float) of ``rpr3.LiveServer``; ``live_wait`` (float,
/// s) of ``LiveServer.wait_for_client``.
#[pyfunction]
fn defaults(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    let design = rpr3_core::design::DesignSettings::default();
    let live = rpr3_core::log::LiveSettings::default();
    let d = pyo3::types::PyDict::new(py);
    d.set_item(
        "design_orientations",
        pyo3::types::PyTuple::new(py, &design.orientations)?,
    )?;
    d.set_item("design_grid_nodes", design.grid_nodes)?;
    d.set_item("design_quantile", design.quantile)?;
    d.set_item("live_host", live.host)?;
    d.set_item("live_port", live.port)?;
    d.set_item("live_speed", live.speed)?;
    d.set_item(
        "live_wait",
        rpr3_core::log::LiveServer::CLIENT_TIMEOUT.as_secs_f64(),
    )?;
    Ok(d)
}
