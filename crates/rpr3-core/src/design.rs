//! Design metrics: the numbers a designer compares 3-RPR designs by, for one design or a
//! batch of designs on all cores.
//!
//! Every metric is computed by the module that owns its formula; this module only chooses
//! where to evaluate and how to aggregate:
//!
//! | metric ([`DesignMetrics`]) | unit | from |
//! |---|---|---|
//! | `workspace_area`, `workspace_area_min` | length² | [`Robot::constant_orientation_workspace`] (exact arcs), mean and min over the orientations |
//! | `singularity_free_area` | length² | the exact workspace area times the share of its grid nodes in the largest region of [`WorkspaceMap::singularity_free_regions`] (so never more than the workspace's area), mean over the orientations |
//! | `conditioning_min`, `_mean`, `_quantile` | 1 | [`Robot::workspace_map`]'s conditioning (`σ_min/σ_max` of the unit-free `J_A`) over the grid nodes inside the strokes, pooled over the orientations |
//! | `region_coverage` | 1 | the fraction of a task region's nodes inside the strokes |
//! | `assembly_modes` | count | [`Robot::assembly_modes`] at the leg lengths of a pose |
//! | `cuspidal` | bool | [`Robot::mode_changes`] at those leg lengths, within the strokes |
//! | `task_*` | force, length | a controller tracking a reference on the design ([`crate::scenario::run_scenario`] or [`simulate`]) |
//!
//! [`evaluate_batch`] spreads designs over all cores (the `parallel` feature); the result does
//! not depend on the number of threads, nor on how a caller splits the batch: each design is
//! evaluated on its own, and every reduction runs in a fixed order.

use crate::control::{
    ForceLimits, Gains, JointComputedTorque, LimitedOperational, OperationalComputedTorque,
};
use crate::error::KinematicsError;
use crate::math::{Mat3, Pose, Vec3};
use crate::modes::ModeChangeSettings;
use crate::reference::{Reference, Sampled};
use crate::robot::{
    LegParameters, PlatformParameters, REFERENCE_BASE_SIDE, REFERENCE_PLATFORM_SIDE, Robot,
    RobotDescription, Stroke,
};
use crate::scenario::{SCENARIOS, ScenarioOptions, run_scenario};
use crate::simulate::{ForceSampling, SimulationSettings, simulate};
use crate::singularity::LocusGrid;
use crate::workspace::{Progress, WorkspaceMap, chunked_map};

/// Most orientations per evaluation.
pub const MAX_ORIENTATIONS: usize = 64;
/// Most grid nodes per axis ([`DesignSettings::grid_nodes`], [`TaskRegion::nodes`]).
pub const MAX_GRID_NODES: usize = 1001;
/// Most samples of a task run (`duration / dt`).
pub const MAX_TASK_STEPS: f64 = 1e7;

/// A rectangle of platform positions (at each of the orientations) over which the
/// conditioning statistics are taken instead of the whole workspace.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskRegion {
    /// `(min, max)` of `x`.
    pub x: (f64, f64),
    /// `(min, max)` of `y`.
    pub y: (f64, f64),
    /// Grid nodes per axis (`2..=1001`).
    pub nodes: usize,
}

/// The controller of a task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Controller {
    /// Joint-space computed torque ([`JointComputedTorque`]).
    Joint,
    /// Operational-space computed torque ([`OperationalComputedTorque`]); with
    /// [`Task::force_limit`] the actuator-limited one ([`LimitedOperational`]).
    Operational,
}

/// What a task tracks.
#[derive(Debug, Clone, PartialEq)]
pub enum TaskKind {
    /// One of the report's controller scenarios (`control-*` of
    /// [`crate::scenario::SCENARIOS`]), run on each design with its own home pose.
    Scenario(String),
    /// A reference motion, tracked from rest at its pose at `t = 0`.
    Reference {
        /// The motion.
        reference: Sampled,
        /// The controller.
        controller: Controller,
    },
}

/// A task: a controller tracking a reference on the design, at 1 kHz with a zero-order hold
/// against the minimal-form plant (RK4), as the report's scenarios run. `None` fields take the
/// scenario's default (reference tasks: `dt = 1e-3`, `kp = 20`, `kv = 10`, no force limit;
/// their `duration` is required).
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// What is tracked.
    pub kind: TaskKind,
    /// Control and output step (s).
    pub dt: Option<f64>,
    /// Duration (s).
    pub duration: Option<f64>,
    /// `K_p = kp·I`.
    pub kp: Option<f64>,
    /// `K_v = kv·I`.
    pub kv: Option<f64>,
    /// Symmetric actuator force limit (operational controller only: the QP-limited one).
    pub force_limit: Option<f64>,
}

/// What to compute, and where.
///
/// ```
/// let s = rpr3_core::design::DesignSettings::default();
/// assert_eq!((s.orientations.clone(), s.grid_nodes, s.quantile), (vec![0.0], 41, 0.05));
/// assert!(s.region.is_none() && s.mode_pose.is_none() && s.cuspidal.is_none() && s.task.is_none());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSettings {
    /// Orientations `φ` (rad) of the constant-orientation metrics (default `[0.0]`; at most
    /// [`MAX_ORIENTATIONS`]). Empty: no workspace or conditioning metric (NaN).
    pub orientations: Vec<f64>,
    /// Nodes per axis of the grid over each constant-orientation workspace (its exact bounding
    /// box enlarged by 5 %, [`Robot::workspace_grid`]) for the singularity-free area and the
    /// conditioning statistics (default 41, `2..=1001`).
    pub grid_nodes: usize,
    /// The quantile of the conditioning reported as `conditioning_quantile`, in `[0, 1]`
    /// (default 0.05: 95 % of the nodes are better conditioned).
    pub quantile: f64,
    /// Take the conditioning statistics over this region instead of the workspace (default
    /// `None`).
    pub region: Option<TaskRegion>,
    /// The pose whose leg lengths the assembly modes and the cuspidal test are taken at
    /// (default `None`: the design's home pose).
    pub mode_pose: Option<Pose>,
    /// Run the cuspidal test with these settings (default `None`: not run, `cuspidal` is
    /// `None`). Its cost grows as `nodes³`.
    pub cuspidal: Option<ModeChangeSettings>,
    /// A task to run on every design (default `None`).
    pub task: Option<Task>,
}

impl Default for DesignSettings {
    fn default() -> Self {
        Self {
            orientations: vec![0.0],
            grid_nodes: 41,
            quantile: 0.05,
            region: None,
            mode_pose: None,
            cuspidal: None,
            task: None,
        }
    }
}

/// A design study's failure.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// A setting is out of its range.
    #[error("invalid setting {setting}: {reason}")]
    InvalidSettings {
        /// The setting.
        setting: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// A computation failed on one design of a batch.
    #[error("design {index}: {error}")]
    Design {
        /// The design (0-based in the batch).
        index: usize,
        /// What failed.
        error: KinematicsError,
    },
}

/// The task metrics of one design. Errors are `‖(x̃, ỹ, ℓ·φ̃)‖` (length units, `ℓ` =
/// [`Robot::platform_radius`]), forces in force units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskMetrics {
    /// The run completed its duration (`false`: it stopped early, e.g. a leg left its stroke;
    /// the other fields then cover the samples before the stop).
    pub completed: bool,
    /// Largest actuator force magnitude `max_k max_i |τ_i(t_k)|`.
    pub peak_force: f64,
    /// Root mean square of the actuator forces over samples and legs,
    /// `√(Σ_k Σ_i τ_i(t_k)² / (3N))`.
    pub rms_force: f64,
    /// Largest tracking error.
    pub peak_error: f64,
    /// Root mean square of the tracking error over the samples.
    pub rms_error: f64,
    /// Tracking error at the last sample.
    pub final_error: f64,
}

/// Every metric of one design (see the [module documentation](self)). `NaN` where a metric was
/// not asked for or is undefined (conditioning statistics of an empty workspace).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignMetrics {
    /// Mean over the orientations of the exact constant-orientation workspace area.
    pub workspace_area: f64,
    /// Smallest of those areas.
    pub workspace_area_min: f64,
    /// Mean over the orientations of the area of the largest singularity-free region: the
    /// exact workspace area times the region's share of the workspace's grid nodes (at most
    /// [`DesignMetrics::workspace_area`]).
    pub singularity_free_area: f64,
    /// Smallest conditioning over the nodes.
    pub conditioning_min: f64,
    /// Mean conditioning over the nodes.
    pub conditioning_mean: f64,
    /// The [`DesignSettings::quantile`] of the conditioning over the nodes (linear
    /// interpolation between order statistics).
    pub conditioning_quantile: f64,
    /// Fraction of the task region's nodes inside the strokes (`NaN` without a region).
    pub region_coverage: f64,
    /// Real assembly modes at the leg lengths of the mode pose.
    pub assembly_modes: usize,
    /// A non-singular assembly-mode change exists there within the strokes (`None`: not
    /// asked, or the leg lengths lie outside the searched box).
    pub cuspidal: Option<bool>,
    /// The task's metrics (`None` without a task).
    pub task: Option<TaskMetrics>,
}

/// How a metric's values read ([`DesignMetrics::values`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetricKind {
    /// A real number (`NaN`: not asked for or undefined).
    Real,
    /// A whole count (never `NaN`).
    Count,
    /// A yes/no answer as 1.0 / 0.0 (`NaN`: not asked for).
    Flag,
}

impl MetricKind {
    /// `"real"`, `"count"` or `"flag"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Real => "real",
            Self::Count => "count",
            Self::Flag => "flag",
        }
    }
}

/// One design metric: its column name, unit and definition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Metric {
    /// The column name (a field of [`DesignMetrics`] or, `task_*`, of [`TaskMetrics`]).
    pub name: &'static str,
    /// The unit (`length²`, `length`, `force`, `1`, `count`, `bool`).
    pub unit: &'static str,
    /// How its values read.
    pub kind: MetricKind,
    /// What it is.
    pub definition: &'static str,
}

/// The metric columns of every design table, in order: the one table of their names, units
/// and definitions ([`DesignMetrics::values`] gives a design's values in this order).
///
/// ```
/// use rpr3_core::design::METRICS;
/// assert_eq!(METRICS[0].name, "workspace_area");
/// assert_eq!(METRICS.iter().filter(|m| m.name.starts_with("task_")).count(), 6);
/// ```
pub const METRICS: [Metric; 15] = [
    Metric {
        name: "workspace_area",
        unit: "length²",
        kind: MetricKind::Real,
        definition: "mean over the orientations of the exact area of the constant-orientation workspace (every leg within its stroke; boundary of circular arcs, Green's theorem)",
    },
    Metric {
        name: "workspace_area_min",
        unit: "length²",
        kind: MetricKind::Real,
        definition: "smallest of those areas over the orientations",
    },
    Metric {
        name: "singularity_free_area",
        unit: "length²",
        kind: MetricKind::Real,
        definition: "mean over the orientations of the area of the largest connected part of the workspace where det J_A keeps one sign: the exact workspace area times that part's share of the workspace's nodes on a grid of grid_nodes² over its bounding box enlarged by 5 % (so never more than workspace_area)",
    },
    Metric {
        name: "conditioning_min",
        unit: "1",
        kind: MetricKind::Real,
        definition: "smallest inverse condition number σ_min/σ_max of the unit-free Jacobian J_A·diag(1, 1, 1/ℓ) (ℓ the platform radius) over the grid nodes inside the strokes (of the workspace grid, or of the task region), pooled over the orientations",
    },
    Metric {
        name: "conditioning_mean",
        unit: "1",
        kind: MetricKind::Real,
        definition: "mean of that conditioning over the same nodes",
    },
    Metric {
        name: "conditioning_quantile",
        unit: "1",
        kind: MetricKind::Real,
        definition: "the `quantile` (default 0.05) of that conditioning over the same nodes, linear between order statistics (numpy's default)",
    },
    Metric {
        name: "region_coverage",
        unit: "1",
        kind: MetricKind::Real,
        definition: "fraction of the task region's grid nodes inside the strokes (NaN without a region)",
    },
    Metric {
        name: "assembly_modes",
        unit: "count",
        kind: MetricKind::Count,
        definition: "real assembly modes at the leg lengths of the mode pose (default: home)",
    },
    Metric {
        name: "cuspidal",
        unit: "bool",
        kind: MetricKind::Flag,
        definition: "a non-singular assembly-mode change exists at those leg lengths within the strokes (lattice search of the joint space, `cuspidal` nodes per axis); <NA> when not asked",
    },
    Metric {
        name: "task_completed",
        unit: "bool",
        kind: MetricKind::Flag,
        definition: "the task ran its whole duration (False: it stopped, e.g. a leg left its stroke)",
    },
    Metric {
        name: "task_peak_force",
        unit: "force",
        kind: MetricKind::Real,
        definition: "largest |τ_i| over the task's samples and legs",
    },
    Metric {
        name: "task_rms_force",
        unit: "force",
        kind: MetricKind::Real,
        definition: "root mean square of τ_i over the task's samples and legs",
    },
    Metric {
        name: "task_peak_error",
        unit: "length",
        kind: MetricKind::Real,
        definition: "largest tracking error ‖(x̃, ỹ, ℓ·φ̃)‖ over the task (ℓ the platform radius)",
    },
    Metric {
        name: "task_rms_error",
        unit: "length",
        kind: MetricKind::Real,
        definition: "root mean square of the tracking error over the task",
    },
    Metric {
        name: "task_final_error",
        unit: "length",
        kind: MetricKind::Real,
        definition: "tracking error at the task's last sample",
    },
];

impl DesignMetrics {
    /// The values in [`METRICS`]' order: a count as a float, a flag as 1.0 / 0.0, `NaN` where
    /// a metric was not asked for (no task, no cuspidal test).
    pub fn values(&self) -> [f64; METRICS.len()] {
        let flag = |b: Option<bool>| b.map_or(f64::NAN, |b| if b { 1.0 } else { 0.0 });
        let task = |f: fn(&TaskMetrics) -> f64| self.task.as_ref().map_or(f64::NAN, f);
        [
            self.workspace_area,
            self.workspace_area_min,
            self.singularity_free_area,
            self.conditioning_min,
            self.conditioning_mean,
            self.conditioning_quantile,
            self.region_coverage,
            self.assembly_modes as f64,
            flag(self.cuspidal),
            flag(self.task.map(|t| t.completed)),
            task(|t| t.peak_force),
            task(|t| t.rms_force),
            task(|t| t.peak_error),
            task(|t| t.rms_error),
            task(|t| t.final_error),
        ]
    }
}

/// The reference family of designs: the report's layout
/// ([`RobotDescription::equilateral`]: equilateral base of side `base_side`, equilateral
/// platform of side `platform_side`, origin at its centroid) with strokes `stroke_min …
/// stroke_max` on every leg, each leg a cylinder of length `stroke_max − stroke_min` and a
/// piston of length `stroke_min` (the reference's proportions: 60 and 30 for 30…90). The
/// default is the reference design ([`Robot::reference`]).
///
/// ```
/// use rpr3_core::design::ReferenceFamily;
/// let f = ReferenceFamily::default();
/// assert_eq!((f.base_side, f.platform_side, f.stroke_min, f.stroke_max), (100.0, 10.0, 30.0, 90.0));
/// assert_eq!((f.platform_mass, f.platform_inertia, f.cylinder_mass, f.piston_mass), (3.0, 25.0, 2.0, 1.0));
/// assert_eq!(f.description().unwrap(), rpr3_core::RobotDescription::reference());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceFamily {
    /// Side of the base triangle (length).
    pub base_side: f64,
    /// Side of the platform triangle (length).
    pub platform_side: f64,
    /// Shortest leg length (length).
    pub stroke_min: f64,
    /// Longest leg length (length).
    pub stroke_max: f64,
    /// Platform mass.
    pub platform_mass: f64,
    /// Platform inertia about its centroid.
    pub platform_inertia: f64,
    /// Each leg's cylinder mass.
    pub cylinder_mass: f64,
    /// Each leg's piston mass.
    pub piston_mass: f64,
}

impl Default for ReferenceFamily {
    fn default() -> Self {
        let (leg, platform, stroke) = (
            LegParameters::default(),
            PlatformParameters::default(),
            Stroke::default(),
        );
        Self {
            base_side: REFERENCE_BASE_SIDE,
            platform_side: REFERENCE_PLATFORM_SIDE,
            stroke_min: stroke.min,
            stroke_max: stroke.max,
            platform_mass: platform.mass,
            platform_inertia: platform.inertia,
            cylinder_mass: leg.cylinder_mass,
            piston_mass: leg.piston_mass,
        }
    }
}

impl ReferenceFamily {
    /// The parameters' names, in the fields' order.
    pub const PARAMETERS: [&str; 8] = [
        "base_side",
        "platform_side",
        "stroke_min",
        "stroke_max",
        "platform_mass",
        "platform_inertia",
        "cylinder_mass",
        "piston_mass",
    ];

    /// The parameter `name` (one of [`Self::PARAMETERS`]), or `None`.
    pub fn parameter_mut(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "base_side" => &mut self.base_side,
            "platform_side" => &mut self.platform_side,
            "stroke_min" => &mut self.stroke_min,
            "stroke_max" => &mut self.stroke_max,
            "platform_mass" => &mut self.platform_mass,
            "platform_inertia" => &mut self.platform_inertia,
            "cylinder_mass" => &mut self.cylinder_mass,
            "piston_mass" => &mut self.piston_mass,
            _ => return None,
        })
    }

    /// The member's description (validated by [`Robot::new`]). Errs when a parameter is not
    /// finite or outside the domain ([`crate::domain::MAX_MAGNITUDE`]), or when `stroke_min`
    /// is not below `stroke_max`.
    pub fn description(&self) -> Result<RobotDescription, DesignError> {
        let mut copy = *self;
        for name in Self::PARAMETERS {
            let v = *copy.parameter_mut(name).expect("one of PARAMETERS");
            if !(v.is_finite() && v.abs() <= crate::domain::MAX_MAGNITUDE) {
                return Err(bad(
                    name,
                    format!(
                        "must be finite and within |value| <= {:e}, got {v:?}",
                        crate::domain::MAX_MAGNITUDE
                    ),
                ));
            }
        }
        let (smin, smax) = (self.stroke_min, self.stroke_max);
        if !(smin < smax) {
            return Err(bad(
                "stroke_min",
                format!("must be < stroke_max, got {smin:?} and {smax:?}"),
            ));
        }
        let mut d = RobotDescription::equilateral(self.base_side, self.platform_side);
        d.strokes = [Stroke {
            min: smin,
            max: smax,
        }; 3];
        d.legs = [LegParameters {
            cylinder_length: smax - smin,
            cylinder_mass: self.cylinder_mass,
            piston_length: smin,
            piston_mass: self.piston_mass,
        }; 3];
        d.platform_inertia = PlatformParameters {
            mass: self.platform_mass,
            inertia: self.platform_inertia,
        };
        Ok(d)
    }
}

fn bad(setting: &'static str, reason: String) -> DesignError {
    DesignError::InvalidSettings { setting, reason }
}

fn positive(v: Option<f64>, setting: &'static str) -> Result<(), DesignError> {
    match v {
        Some(v) if !(v.is_finite() && v > 0.0) => {
            Err(bad(setting, format!("must be finite and > 0, got {v}")))
        }
        _ => Ok(()),
    }
}

impl DesignSettings {
    /// Check every setting's range (done once by [`evaluate`] and [`evaluate_batch`]).
    pub fn validate(&self) -> Result<(), DesignError> {
        if self.orientations.len() > MAX_ORIENTATIONS {
            return Err(bad(
                "orientations",
                format!(
                    "at most {MAX_ORIENTATIONS}, got {}",
                    self.orientations.len()
                ),
            ));
        }
        if let Some(p) = self.orientations.iter().find(|p| !p.is_finite()) {
            return Err(bad("orientations", format!("must be finite, got {p}")));
        }
        if !(2..=MAX_GRID_NODES).contains(&self.grid_nodes) {
            return Err(bad(
                "grid_nodes",
                format!("need 2..={MAX_GRID_NODES}, got {}", self.grid_nodes),
            ));
        }
        if !(0.0..=1.0).contains(&self.quantile) {
            return Err(bad(
                "quantile",
                format!("need 0 <= quantile <= 1, got {}", self.quantile),
            ));
        }
        if let Some(r) = &self.region {
            for (name, (lo, hi)) in [("region.x", r.x), ("region.y", r.y)] {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(bad(name, format!("need finite lo < hi, got ({lo}, {hi})")));
                }
            }
            if !(2..=MAX_GRID_NODES).contains(&r.nodes) {
                return Err(bad(
                    "region.nodes",
                    format!("need 2..={MAX_GRID_NODES}, got {}", r.nodes),
                ));
            }
        }
        if let Some(p) = &self.mode_pose {
            if !p.iter().all(|v| v.is_finite()) {
                return Err(bad("mode_pose", format!("must be finite, got {p:?}")));
            }
        }
        if let Some(c) = &self.cuspidal {
            if !(3..=201).contains(&c.nodes) {
                return Err(bad(
                    "cuspidal.nodes",
                    format!("need 3..=201, got {}", c.nodes),
                ));
            }
        }
        if let Some(t) = &self.task {
            positive(t.dt, "task.dt")?;
            positive(t.duration, "task.duration")?;
            positive(t.kp, "task.kp")?;
            positive(t.kv, "task.kv")?;
            positive(t.force_limit, "task.force_limit")?;
            let (dt, duration) = match &t.kind {
                TaskKind::Scenario(name) => {
                    if !(name.starts_with("control-") && SCENARIOS.contains(&name.as_str())) {
                        let known: Vec<&str> = SCENARIOS
                            .iter()
                            .copied()
                            .filter(|s| s.starts_with("control-"))
                            .collect();
                        return Err(bad(
                            "task.scenario",
                            format!(
                                "need a controller scenario ({}), got {name:?}",
                                known.join(", ")
                            ),
                        ));
                    }
                    (t.dt.unwrap_or(1e-3), t.duration.unwrap_or(20.0))
                }
                TaskKind::Reference {
                    reference,
                    controller,
                } => {
                    if t.force_limit.is_some() && *controller == Controller::Joint {
                        return Err(bad(
                            "task.force_limit",
                            "force limits need the operational controller".into(),
                        ));
                    }
                    let _ = reference;
                    match t.duration {
                        Some(d) => (t.dt.unwrap_or(1e-3), d),
                        None => {
                            return Err(bad(
                                "task.duration",
                                "a reference task needs its duration".into(),
                            ));
                        }
                    }
                }
            };
            if duration / dt > MAX_TASK_STEPS {
                return Err(bad(
                    "task.duration",
                    format!(
                        "duration / dt = {} exceeds {MAX_TASK_STEPS:e} steps",
                        duration / dt
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The `q`-quantile of `v` (sorted in place), linear between order statistics; NaN if empty.
fn quantile_sorted(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = (lo + 1).min(v.len() - 1);
    v[lo] + (pos - lo as f64) * (v[hi] - v[lo])
}

fn map_of(robot: &Robot, phi: f64, grid: &LocusGrid) -> Result<WorkspaceMap, KinematicsError> {
    robot.workspace_map(phi, grid, None)
}

fn task_metrics(robot: &Robot, model: &Robot, task: &Task) -> Result<TaskMetrics, KinematicsError> {
    let (pose_error, force, completed) = match &task.kind {
        TaskKind::Scenario(name) => {
            let options = ScenarioOptions {
                dt: task.dt,
                duration: task.duration,
                kp: task.kp,
                kv: task.kv,
                force_limit: task.force_limit,
                model: Some(model.clone()),
                ..Default::default()
            };
            let r = run_scenario(name, robot, &options).map_err(|e| {
                KinematicsError::InvalidSettings {
                    setting: "task",
                    reason: e.0,
                }
            })?;
            let completed = r.outcome == "completed";
            (r.pose_error, r.force, completed)
        }
        TaskKind::Reference {
            reference,
            controller,
        } => {
            let gains = Gains {
                kp: Mat3::identity() * task.kp.unwrap_or(20.0),
                kv: Mat3::identity() * task.kv.unwrap_or(10.0),
            };
            let settings = SimulationSettings {
                dt: task.dt.unwrap_or(1e-3),
                duration: task.duration.unwrap_or(1.0),
                force_sampling: ForceSampling::ZeroOrderHold,
                ..Default::default()
            };
            let x0 = reference.sample(0.0).pose;
            let model = model.clone();
            let run = match (controller, task.force_limit) {
                (Controller::Joint, _) => simulate(
                    robot,
                    &x0,
                    &Vec3::zeros(),
                    JointComputedTorque {
                        model,
                        reference,
                        gains,
                    },
                    &settings,
                ),
                (Controller::Operational, None) => simulate(
                    robot,
                    &x0,
                    &Vec3::zeros(),
                    OperationalComputedTorque {
                        model,
                        reference,
                        gains,
                    },
                    &settings,
                ),
                (Controller::Operational, Some(l)) => simulate(
                    robot,
                    &x0,
                    &Vec3::zeros(),
                    LimitedOperational::new(
                        OperationalComputedTorque {
                            model,
                            reference,
                            gains,
                        },
                        ForceLimits::symmetric(l),
                    ),
                    &settings,
                ),
            };
            let (traj, completed) = match run {
                Ok(t) => (t, true),
                Err(f) => (f.trajectory, false),
            };
            let err = traj
                .t
                .iter()
                .zip(&traj.pose)
                .map(|(&t, x)| reference.sample(t).pose - x)
                .collect();
            (err, traj.force, completed)
        }
    };
    let errs: Vec<f64> = pose_error
        .iter()
        .map(|e| robot.pose_error_norm(e))
        .collect();
    let n = errs.len().max(1) as f64;
    let nf = (3 * force.len()).max(1) as f64;
    Ok(TaskMetrics {
        completed,
        peak_force: force.iter().map(|f| f.abs().max()).fold(0.0, f64::max),
        rms_force: (force.iter().map(|f| f.norm_squared()).sum::<f64>() / nf).sqrt(),
        peak_error: errs.iter().copied().fold(0.0, f64::max),
        rms_error: (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        final_error: errs.last().copied().unwrap_or(0.0),
    })
}

/// Evaluate one design whose settings were validated.
fn evaluate_valid(
    robot: &Robot,
    model: &Robot,
    s: &DesignSettings,
) -> Result<DesignMetrics, KinematicsError> {
    let nan = f64::NAN;
    let (mut area_sum, mut area_min, mut free_sum) = (0.0, f64::INFINITY, 0.0);
    let mut cond: Vec<f64> = Vec::new();
    let (mut covered, mut region_nodes) = (0usize, 0usize);
    for &phi in &s.orientations {
        // (+ 0.0: an empty workspace's area is the empty sum −0.0; report it as 0.)
        let area = robot.constant_orientation_workspace(phi)?.area() + 0.0;
        area_sum += area;
        area_min = area_min.min(area);
        let grid = robot.workspace_grid(phi, s.grid_nodes)?;
        let map = map_of(robot, phi, &grid)?;
        // The exact area times the largest region's share of the workspace's grid nodes: never
        // more than the workspace's area, and the grid's node-count estimate as it refines.
        let inside = map.inside.iter().filter(|b| **b).count();
        let largest = map
            .singularity_free_regions()
            .regions
            .iter()
            .map(|r| r.nodes)
            .max()
            .unwrap_or(0);
        if inside > 0 {
            free_sum += area * largest as f64 / inside as f64;
        }
        let stats = match &s.region {
            None => map,
            Some(r) => {
                let g = LocusGrid {
                    x: r.x,
                    y: r.y,
                    nx: r.nodes,
                    ny: r.nodes,
                };
                let m = map_of(robot, phi, &g)?;
                region_nodes += m.inside.len();
                covered += m.inside.iter().filter(|b| **b).count();
                m
            }
        };
        cond.extend(
            stats
                .inside
                .iter()
                .zip(&stats.conditioning)
                .filter(|(ins, _)| **ins)
                .map(|(_, c)| *c),
        );
    }
    let k = s.orientations.len() as f64;
    let (workspace_area, workspace_area_min, singularity_free_area) = if s.orientations.is_empty() {
        (nan, nan, nan)
    } else {
        (area_sum / k, area_min, free_sum / k)
    };
    let conditioning_mean = if cond.is_empty() {
        nan
    } else {
        cond.iter().sum::<f64>() / cond.len() as f64
    };
    let conditioning_min = if cond.is_empty() {
        nan
    } else {
        cond.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let conditioning_quantile = quantile_sorted(&mut cond, s.quantile);
    let region_coverage = if s.region.is_some() && region_nodes > 0 {
        covered as f64 / region_nodes as f64
    } else {
        nan
    };
    let pose = s.mode_pose.unwrap_or_else(|| robot.home_pose());
    let q = robot.leg_lengths(&pose);
    let assembly_modes = robot.assembly_modes(&q)?.len();
    let cuspidal = match &s.cuspidal {
        None => None,
        Some(c) => match robot.mode_changes(&q, c, None) {
            Ok(mc) => Some(mc.nonsingular_change_exists()),
            // Leg lengths outside the searched box: the test does not apply.
            Err(KinematicsError::InvalidSettings { .. }) => None,
            Err(e) => return Err(e),
        },
    };
    let task = match &s.task {
        None => None,
        Some(t) => Some(task_metrics(robot, model, t)?),
    };
    Ok(DesignMetrics {
        workspace_area,
        workspace_area_min,
        singularity_free_area,
        conditioning_min,
        conditioning_mean,
        conditioning_quantile,
        region_coverage,
        assembly_modes,
        cuspidal,
        task,
    })
}

/// Every metric of one design (see the [module documentation](self)); the task's controller
/// uses `robot` itself as its model.
///
/// ```
/// use rpr3_core::{Robot, design::{DesignSettings, evaluate}};
/// let robot = Robot::reference();
/// let m = evaluate(&robot, &DesignSettings::default()).unwrap();
/// let exact = robot.constant_orientation_workspace(0.0).unwrap().area();
/// assert_eq!(m.workspace_area, exact);
/// // At φ = 0 no singularity crosses the reference workspace: one region, nearly all of it.
/// assert!((m.singularity_free_area - exact).abs() < 0.05 * exact);
/// assert_eq!(m.assembly_modes, 2);
/// assert!(m.conditioning_min > 0.0 && m.conditioning_min <= m.conditioning_quantile);
/// ```
pub fn evaluate(robot: &Robot, settings: &DesignSettings) -> Result<DesignMetrics, DesignError> {
    settings.validate()?;
    evaluate_valid(robot, robot, settings).map_err(|error| DesignError::Design { index: 0, error })
}

/// [`evaluate`] over many designs, spread over all cores with the `parallel` feature, in
/// order. `models[k]`, when given, is the model of design `k`'s controller (a model mismatch:
/// `robots[k]` is the plant); without it each design is its own model. `progress(done,
/// total)` is called from the calling thread after each block of designs.
///
/// ```
/// use rpr3_core::{Robot, RobotDescription, design::{DesignSettings, evaluate, evaluate_batch}};
/// let robots: Vec<Robot> = [80.0, 100.0, 120.0]
///     .iter()
///     .map(|&side| Robot::new(RobotDescription::equilateral(side, 10.0)).unwrap())
///     .collect();
/// let s = DesignSettings::default();
/// let all = evaluate_batch(&robots, None, &s, None).unwrap();
/// // The same numbers as one by one (compared through Debug: the NaN fields are equal there).
/// assert_eq!(format!("{:?}", all[1]), format!("{:?}", evaluate(&robots[1], &s).unwrap()));
/// ```
pub fn evaluate_batch(
    robots: &[Robot],
    models: Option<&[Robot]>,
    settings: &DesignSettings,
    mut progress: Progress<'_>,
) -> Result<Vec<DesignMetrics>, DesignError> {
    settings.validate()?;
    if let Some(m) = models {
        if m.len() != robots.len() {
            return Err(bad(
                "models",
                format!("{} models for {} designs", m.len(), robots.len()),
            ));
        }
    }
    let n = robots.len();
    // Blocks small enough for a progress bar to move, large enough to keep all cores busy.
    let chunk = if settings.task.is_some() || settings.cuspidal.is_some() {
        1
    } else {
        8
    };
    let out = chunked_map(
        n,
        chunk,
        |k| {
            let model = models.map_or(&robots[k], |m| &m[k]);
            evaluate_valid(&robots[k], model, settings)
        },
        &mut progress,
        0,
        n,
    );
    out.into_iter()
        .enumerate()
        .map(|(index, r)| r.map_err(|error| DesignError::Design { index, error }))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantile_is_linear_between_order_statistics() {
        let mut v = vec![3.0, 1.0, 2.0, 4.0];
        assert_eq!(quantile_sorted(&mut v, 0.0), 1.0);
        assert_eq!(quantile_sorted(&mut v, 1.0), 4.0);
        assert!((quantile_sorted(&mut v, 0.5) - 2.5).abs() < 1e-15);
        assert!((quantile_sorted(&mut v, 0.1) - 1.3).abs() < 1e-15);
        assert!(quantile_sorted(&mut [], 0.5).is_nan());
    }

    #[test]
    fn settings_are_checked() {
        let r = Robot::reference();
        let cases: Vec<(DesignSettings, &str)> = vec![
            (
                DesignSettings {
                    orientations: vec![f64::NAN],
                    ..Default::default()
                },
                "orientations",
            ),
            (
                DesignSettings {
                    grid_nodes: 1,
                    ..Default::default()
                },
                "grid_nodes",
            ),
            (
                DesignSettings {
                    quantile: 1.5,
                    ..Default::default()
                },
                "quantile",
            ),
            (
                DesignSettings {
                    region: Some(TaskRegion {
                        x: (1.0, 0.0),
                        y: (0.0, 1.0),
                        nodes: 5,
                    }),
                    ..Default::default()
                },
                "region.x",
            ),
            (
                DesignSettings {
                    task: Some(Task {
                        kind: TaskKind::Scenario("clik-test1".into()),
                        dt: None,
                        duration: None,
                        kp: None,
                        kv: None,
                        force_limit: None,
                    }),
                    ..Default::default()
                },
                "task.scenario",
            ),
            (
                DesignSettings {
                    task: Some(Task {
                        kind: TaskKind::Scenario("control-joint-test1".into()),
                        dt: Some(1e-9),
                        duration: Some(1e9),
                        kp: None,
                        kv: None,
                        force_limit: None,
                    }),
                    ..Default::default()
                },
                "task.duration",
            ),
        ];
        for (s, name) in cases {
            match evaluate(&r, &s) {
                Err(DesignError::InvalidSettings { setting, .. }) => assert_eq!(setting, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let m = vec![Robot::reference()];
        assert!(matches!(
            evaluate_batch(&[], Some(&m), &DesignSettings::default(), None),
            Err(DesignError::InvalidSettings {
                setting: "models",
                ..
            })
        ));
    }

    #[test]
    fn no_orientation_no_workspace_metric() {
        let s = DesignSettings {
            orientations: vec![],
            ..Default::default()
        };
        let m = evaluate(&Robot::reference(), &s).unwrap();
        assert!(m.workspace_area.is_nan() && m.conditioning_mean.is_nan());
        assert_eq!(m.assembly_modes, 2);
    }
}
