//! Bindings of `rpr3_core::design`: `rpr3._rpr3.evaluate_designs`, the batch path that
//! `rpr3.design` calls (serially or in the chunks it sends to Dask workers).

use crate::errors::{design as design_err, value};
use crate::robot::PyRobot;
use numpy::IntoPyArray;
use numpy::ndarray::Array1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rpr3_core as core;
use rpr3_core::design::{
    Controller, DesignError, DesignMetrics, DesignSettings, METRICS, MetricKind, ReferenceFamily,
    Task, TaskKind, TaskRegion, evaluate_batch,
};
use rpr3_core::{ModeChangeSettings, Pose};

use crate::convert::Arr;

/// Add this family's functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(evaluate_designs, m)?)?;
    m.add_function(wrap_pyfunction!(design_metrics, m)?)?;
    m.add_function(wrap_pyfunction!(reference_family, m)?)?;
    Ok(())
}

fn robots_of(seq: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<core::Robot>> {
    let items: Vec<Bound<'_, PyAny>> = seq
        .extract()
        .map_err(|_| value(format!("{name} must be a sequence of rpr3.Robot")))?;
    items
        .iter()
        .enumerate()
        .map(|(k, o)| {
            o.cast::<PyRobot>()
                .map(|r| r.get().inner.clone())
                .map_err(|_| value(format!("{name}[{k}] must be an rpr3.Robot")))
        })
        .collect()
}

fn opt_f64(d: &Bound<'_, PyDict>, key: &str) -> PyResult<Option<f64>> {
    match d.get_item(key)? {
        None => Ok(None),
        Some(v) if v.is_none() => Ok(None),
        Some(v) => v
            .extract::<f64>()
            .map(Some)
            .map_err(|_| value(format!("task[{key:?}] must be a number"))),
    }
}

/// The task dict: `{"scenario": name}` or `{"reference": (t, poses), "controller": "joint" |
/// "operational"}`, with optional `dt`, `duration`, `kp`, `kv`, `force_limit`.
fn task_of(d: &Bound<'_, PyDict>) -> PyResult<Task> {
    for key in d.keys() {
        let k: String = key.extract()?;
        if ![
            "scenario",
            "reference",
            "controller",
            "dt",
            "duration",
            "kp",
            "kv",
            "force_limit",
        ]
        .contains(&k.as_str())
        {
            return Err(value(format!("task: unknown key {k:?}")));
        }
    }
    let kind = match (d.get_item("scenario")?, d.get_item("reference")?) {
        (Some(s), None) => TaskKind::Scenario(
            s.extract()
                .map_err(|_| value("task[\"scenario\"] must be a scenario name"))?,
        ),
        (None, Some(r)) => {
            let (t, poses): (Vec<f64>, Arr<'_>) = r
                .extract()
                .map_err(|_| value("task[\"reference\"] must be (t, poses)"))?;
            let rows = crate::convert::rows3(&poses, "task[\"reference\"] poses")?;
            let reference = core::reference::Sampled::new(t, rows.rows)
                .map_err(|e| value(format!("task[\"reference\"]: {e}")))?;
            let controller = match d.get_item("controller")? {
                None => Controller::Operational,
                Some(c) => match c.extract::<String>()?.as_str() {
                    "joint" => Controller::Joint,
                    "operational" => Controller::Operational,
                    other => {
                        return Err(value(format!(
                            "task[\"controller\"] must be \"joint\" or \"operational\", got {other:?}"
                        )));
                    }
                },
            };
            TaskKind::Reference {
                reference,
                controller,
            }
        }
        _ => {
            return Err(value(
                "task needs exactly one of \"scenario\" and \"reference\"",
            ));
        }
    };
    Ok(Task {
        kind,
        dt: opt_f64(d, "dt")?,
        duration: opt_f64(d, "duration")?,
        kp: opt_f64(d, "kp")?,
        kv: opt_f64(d, "kv")?,
        force_limit: opt_f64(d, "force_limit")?,
    })
}

/// `progress`: None, or a callable `(done, total)`.
fn progress_of(p: Option<Bound<'_, PyAny>>) -> PyResult<Option<Py<PyAny>>> {
    match p {
        None => Ok(None),
        Some(p) if p.is_none() => Ok(None),
        Some(p) if p.is_callable() => Ok(Some(p.unbind())),
        Some(p) => Err(value(format!(
            "progress must be a callable (done, total), got {}",
            p.get_type().name()?
        ))),
    }
}

/// The metrics as columns, in the core's order ([`METRICS`]): name → (N,) float64 (int64
/// for a count); NaN where a metric was not asked for (a flag is 1.0/0.0/NaN).
fn columns<'py>(py: Python<'py>, ms: &[DesignMetrics]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let values: Vec<_> = ms.iter().map(DesignMetrics::values).collect();
    for (k, m) in METRICS.iter().enumerate() {
        let col = Array1::from_iter(values.iter().map(|v| v[k]));
        if m.kind == MetricKind::Count {
            d.set_item(m.name, col.mapv(|v| v as i64).into_pyarray(py))?;
        } else {
            d.set_item(m.name, col.into_pyarray(py))?;
        }
    }
    Ok(d)
}

/// The core's design metrics, in the columns' order: a list of dicts ``{"name", "unit",
/// "kind" ("real" | "count" | "flag"), "definition"}``.
#[pyfunction]
fn design_metrics(py: Python<'_>) -> PyResult<Vec<Bound<'_, PyDict>>> {
    METRICS
        .iter()
        .map(|m| {
            let d = PyDict::new(py);
            d.set_item("name", m.name)?;
            d.set_item("unit", m.unit)?;
            d.set_item("kind", m.kind.name())?;
            d.set_item("definition", m.definition)?;
            Ok(d)
        })
        .collect()
}

/// The member of the core's reference family with ``params`` (a mapping of parameter name
/// to number; the missing ones at the reference design's values). Raises ValueError for an
/// unknown parameter, a value that is not a number, ``stroke_min >= stroke_max`` or an
/// invalid design.
#[pyfunction]
fn reference_family(params: &Bound<'_, PyAny>) -> PyResult<PyRobot> {
    let items: Vec<(String, Bound<'_, PyAny>)> = params
        .call_method0("items")
        .and_then(|i| i.try_iter()?.map(|kv| kv?.extract()).collect())
        .map_err(|_| value("params must be a mapping of parameter name to number"))?;
    let mut family = ReferenceFamily::default();
    let mut unknown: Vec<&str> = items
        .iter()
        .map(|(k, _)| k.as_str())
        .filter(|k| !ReferenceFamily::PARAMETERS.contains(k))
        .collect();
    if !unknown.is_empty() {
        unknown.sort_unstable();
        let mut known = ReferenceFamily::PARAMETERS;
        known.sort_unstable();
        return Err(value(
            format!("unknown parameters {unknown:?}; known: {known:?}").replace('"', "'"),
        ));
    }
    for (k, v) in &items {
        let v: f64 = v
            .extract()
            .map_err(|_| value(format!("params[{k:?}] must be a number")))?;
        *family.parameter_mut(k).expect("checked above") = v;
    }
    let description = family.description().map_err(|e| match e {
        DesignError::InvalidSettings { setting, reason } => value(format!("{setting} {reason}")),
        other => design_err(other),
    })?;
    core::Robot::new(description)
        .map(|inner| PyRobot { inner })
        .map_err(|e| crate::errors::model(&e))
}

/// Every design metric of many designs on all cores (the GIL released); see
/// `rpr3.design.evaluate` for the definitions and units. Returns a dict of (N,) arrays.
#[pyfunction]
#[pyo3(signature = (robots, *, models=None, orientations=DesignSettings::default().orientations, grid_nodes=DesignSettings::default().grid_nodes, quantile=DesignSettings::default().quantile, region=None, mode_pose=None, cuspidal=None, cuspidal_ranges=None, task=None, threads=None, progress=None), text_signature = "(robots, *, models=None, orientations=[0.0], grid_nodes=41, quantile=0.05, region=None, mode_pose=None, cuspidal=None, cuspidal_ranges=None, task=None, threads=None, progress=None)")]
#[allow(clippy::too_many_arguments)]
fn evaluate_designs<'py>(
    py: Python<'py>,
    robots: Bound<'py, PyAny>,
    models: Option<Bound<'py, PyAny>>,
    orientations: Vec<f64>,
    grid_nodes: usize,
    quantile: f64,
    region: Option<(f64, f64, f64, f64, usize)>,
    mode_pose: Option<Arr<'py>>,
    cuspidal: Option<usize>,
    cuspidal_ranges: Option<[(f64, f64); 3]>,
    task: Option<Bound<'py, PyDict>>,
    threads: Option<usize>,
    progress: Option<Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let plants = robots_of(&robots, "robots")?;
    let models = match models {
        Some(m) if !m.is_none() => Some(robots_of(&m, "models")?),
        _ => None,
    };
    let mode_pose: Option<Pose> = match mode_pose {
        Some(p) => Some(crate::convert::vec3(&p, "mode_pose")?),
        None => None,
    };
    if cuspidal_ranges.is_some() && cuspidal.is_none() {
        return Err(value("cuspidal_ranges needs cuspidal (nodes per axis)"));
    }
    let settings = DesignSettings {
        orientations,
        grid_nodes,
        quantile,
        region: region.map(|(x0, x1, y0, y1, nodes)| TaskRegion {
            x: (x0, x1),
            y: (y0, y1),
            nodes,
        }),
        mode_pose,
        cuspidal: cuspidal.map(|nodes| ModeChangeSettings {
            joint_ranges: cuspidal_ranges,
            nodes,
        }),
        task: match task {
            Some(t) => Some(task_of(&t)?),
            None => None,
        },
    };
    settings.validate().map_err(design_err)?;
    if let Some(t) = threads {
        if t == 0 {
            return Err(value("threads must be >= 1"));
        }
    }
    let cb = progress_of(progress)?;
    let mut failure: Option<PyErr> = None;
    let out = py.detach(|| {
        let run = |progress: core::Progress<'_>| {
            evaluate_batch(&plants, models.as_deref(), &settings, progress)
        };
        let mut with_cb = || match &cb {
            None => run(None),
            Some(cb) => {
                let mut call = |done: usize, total: usize| {
                    if failure.is_none() {
                        if let Err(e) = Python::attach(|py| cb.call1(py, (done, total)).map(|_| ()))
                        {
                            failure = Some(e);
                        }
                    }
                };
                run(Some(&mut call))
            }
        };
        match threads {
            None => Ok(with_cb()),
            Some(t) => rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map(|pool| pool.install(with_cb))
                .map_err(|e| e.to_string()),
        }
    });
    if let Some(e) = failure {
        return Err(e);
    }
    let metrics = out
        .map_err(|e| value(format!("threads: {e}")))?
        .map_err(design_err)?;
    columns(py, &metrics)
}
