//! The named, serialisable form of an IK problem (DESIGN.md §3) and its result, resolved against
//! a [`Robot`] into ids. Reading files is the caller's job; this module parses text.

use mcplan_robot::ModelConfiguration;
use std::collections::BTreeMap;

use mcplan_geometry::{CollisionModel, ShapeRef};
use mcplan_model::math::{Iso3, Vec3, quat_from_xyzw};
use mcplan_model::shape::Geometry;
use mcplan_robot::{Configuration, QUATERNION_TOLERANCE, Robot};
use nalgebra::{DVector, Translation3, Vector2};
use serde::{Deserialize, Serialize};

use crate::{
    Axes, Clearance, ComPolygon, IkConstraints, IkProblem, IkResult, IkStatus, Priority, Task, TaskKind, TaskResidual,
};

/// Why a problem file could not be turned into an [`IkProblem`]. One line each.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SpecError {
    /// Not valid JSON, or not the problem format.
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    /// A name or value that does not fit the robot.
    #[error("{0}")]
    Invalid(String),
}

/// A target placement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position (m).
    pub position: [f64; 3],
    /// Orientation as a unit quaternion `[x, y, z, w]`.
    pub quaternion_xyzw: [f64; 4],
}

/// `"hard"` or `"soft"`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PrioritySpec {
    /// Met first, to tolerance.
    Hard,
    /// Weighted least squares after the hard level.
    Soft,
}

/// One task as files write it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TaskSpec {
    /// 6-D pose of a frame.
    FramePose {
        /// Frame name (URDF link/frame or contact point).
        frame: String,
        /// Target placement.
        target: PoseSpec,
        /// Priority.
        priority: PrioritySpec,
        /// Weight (soft tasks only).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weight: Option<f64>,
    },
    /// Position of a frame.
    FramePosition {
        /// Frame name.
        frame: String,
        /// Target position (m).
        target: [f64; 3],
        /// Constrained axes, e.g. `"xyz"` (default), `"xy"`, `"z"`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        axes: Option<String>,
        /// Priority.
        priority: PrioritySpec,
        /// Weight (soft tasks only).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weight: Option<f64>,
    },
    /// Orientation of a frame about chosen world axes (`"xy"` holds its tilt, leaves its spin).
    FrameOrientation {
        /// Frame name.
        frame: String,
        /// Target orientation (unit quaternion, x, y, z, w).
        quaternion_xyzw: [f64; 4],
        /// Constrained world axes (default `"xyz"`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        axes: Option<String>,
        /// Priority.
        priority: PrioritySpec,
        /// Weight (soft tasks only).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weight: Option<f64>,
    },
    /// Centre of mass: a 2-entry target constrains x, y; a 3-entry one x, y, z.
    Com {
        /// Target (m).
        target: Vec<f64>,
        /// Priority.
        priority: PrioritySpec,
        /// Weight (soft tasks only).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weight: Option<f64>,
    },
    /// Reference joint posture (only the listed joints).
    Posture {
        /// Joint name to value (rad or m).
        target: BTreeMap<String, f64>,
        /// Priority.
        priority: PrioritySpec,
        /// Weight (soft tasks only).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weight: Option<f64>,
    },
    /// Base (pelvis) position.
    BasePosition {
        /// Target position (m).
        target: [f64; 3],
        /// Constrained axes (default `"xyz"`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        axes: Option<String>,
        /// Priority.
        priority: PrioritySpec,
        /// Weight (soft tasks only).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        weight: Option<f64>,
    },
}

/// A box obstacle the clearance constraints may name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSpec {
    /// Name used by `clearance` entries.
    pub name: String,
    /// Full side lengths (m).
    pub size: [f64; 3],
    /// Centre (m).
    pub position: [f64; 3],
    /// Orientation (default identity).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub quaternion_xyzw: Option<[f64; 4]>,
}

/// Keep every shape of `a` at least `margin` from every shape of `b` (URDF link or obstacle names).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClearanceSpec {
    /// Link or obstacle name.
    pub a: String,
    /// Link or obstacle name.
    pub b: String,
    /// Minimum distance (m).
    pub margin: f64,
}

/// Step constraints as files write them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSpec {
    /// Respect joint limits (default true).
    #[serde(default = "yes")]
    pub joint_limits: bool,
    /// Step bound per iteration (rad or m, default 0.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_step: Option<f64>,
    /// Support polygon for the CoM: counter-clockwise vertices `[x, y]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub com_polygon: Option<Vec<[f64; 2]>>,
    /// Shrink the polygon by this much (m).
    #[serde(default)]
    pub com_margin: f64,
    /// Shape pairs to keep apart.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub clearance: Vec<ClearanceSpec>,
}

impl Default for ConstraintsSpec {
    fn default() -> Self {
        Self {
            joint_limits: true,
            max_step: None,
            com_polygon: None,
            com_margin: 0.0,
            clearance: Vec::new(),
        }
    }
}

fn yes() -> bool {
    true
}

/// An IK problem file. Unknown top-level keys (an id, a description) are ignored; unknown keys
/// inside tasks and constraints are errors.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkProblemSpec {
    /// Built-in robot name or profile path.
    pub robot: String,
    /// Start configuration (default: the robot's home posture).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<Configuration>,
    /// Tasks.
    pub tasks: Vec<TaskSpec>,
    /// Constraints.
    #[serde(default)]
    pub constraints: ConstraintsSpec,
    /// Box obstacles.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<ObstacleSpec>,
    /// Hard-task tolerance (default 1e-6).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// Iteration limit (default 200).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<usize>,
    /// When the hard tasks cannot all be met, demote the worst to soft one at a time (default
    /// true); false keeps the least-squares compromise among them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demote_unmet_hard: Option<bool>,
}

/// A problem resolved against a robot: ready for [`IkSolver::solve`](crate::IkSolver::solve).
#[derive(Clone, Debug)]
pub struct ResolvedProblem {
    /// The problem in ids.
    pub problem: IkProblem,
    /// The seed `q`.
    pub seed: DVector<f64>,
    /// One label per task (`frame_pose:l_sole`, `com`, …), unique.
    pub labels: Vec<String>,
    /// The collision model, when the problem has clearance constraints.
    pub collisions: Option<CollisionModel>,
    /// The problem's choice for [`IkSettings::demote_unmet_hard`](crate::IkSettings::demote_unmet_hard).
    pub demote_unmet_hard: bool,
}

/// The JSON result of one problem.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IkResultSpec {
    /// How it ended.
    pub status: IkStatus,
    /// Iterations taken.
    pub iterations: usize,
    /// The configuration reached.
    pub configuration: Configuration,
    /// Residual of each task by label.
    pub residuals: BTreeMap<String, TaskResidual>,
    /// Labels of hard tasks that could not be met with the others and were solved as soft.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub demoted: Vec<String>,
    /// Wall time of the solve alone (µs).
    pub solve_time_us: f64,
}

impl IkResultSpec {
    /// The named form of `result`.
    pub fn new(robot: &Robot, resolved: &ResolvedProblem, result: &IkResult, solve_time_us: f64) -> Self {
        Self {
            status: result.status,
            iterations: result.iterations,
            configuration: Configuration::from_q(&robot.model, &result.q),
            residuals: resolved
                .labels
                .iter()
                .cloned()
                .zip(result.residuals.iter().copied())
                .collect(),
            demoted: result.demoted.iter().map(|&i| resolved.labels[i].clone()).collect(),
            solve_time_us,
        }
    }
}

impl IkProblemSpec {
    /// Parses a problem from JSON text.
    pub fn from_json(text: &str) -> Result<Self, SpecError> {
        Ok(serde_json::from_str(text)?)
    }

    /// Resolves names against `robot`.
    pub fn resolve(&self, robot: &Robot) -> Result<ResolvedProblem, SpecError> {
        let invalid = |m: String| SpecError::Invalid(m);
        let model = &robot.model;
        let seed = match &self.seed {
            Some(c) => c.to_q(model).map_err(|e| invalid(format!("seed: {e}")))?,
            None => robot.home.clone(),
        };
        let mut tasks = Vec::with_capacity(self.tasks.len());
        let mut labels: Vec<String> = Vec::with_capacity(self.tasks.len());
        for (i, t) in self.tasks.iter().enumerate() {
            let (task, label) = resolve_task(robot, t).map_err(|m| invalid(format!("task {i}: {m}")))?;
            let mut unique = label.clone();
            let mut k = 2;
            while labels.contains(&unique) {
                unique = format!("{label}#{k}");
                k += 1;
            }
            labels.push(unique);
            tasks.push(task);
        }

        let c = &self.constraints;
        let mut constraints = IkConstraints {
            joint_limits: c.joint_limits,
            ..IkConstraints::default()
        };
        if let Some(s) = c.max_step {
            constraints.max_step = s;
        }
        if let Some(vertices) = &c.com_polygon {
            let v: Vec<Vector2<f64>> = vertices.iter().map(|p| Vector2::new(p[0], p[1])).collect();
            if !v.iter().all(|p| p.iter().all(|x| x.is_finite())) || !c.com_margin.is_finite() {
                return Err(invalid("constraints.com_polygon: coordinates must be finite".into()));
            }
            constraints.com_polygon = Some(ComPolygon::from_ccw_vertices(&v, c.com_margin).ok_or_else(|| {
                invalid("constraints.com_polygon: needs ≥ 3 counter-clockwise vertices of a convex polygon".into())
            })?);
        }

        let collisions = if c.clearance.is_empty() {
            None
        } else {
            let mut cm = CollisionModel::from_model(model).map_err(|e| invalid(format!("collision model: {e}")))?;
            for o in &self.obstacles {
                let pose = obstacle_pose(o).map_err(|m| invalid(format!("obstacle {:?}: {m}", o.name)))?;
                let geometry = Geometry::Box {
                    half_extents: Vec3::from(o.size) / 2.0,
                };
                cm.add_obstacle(&o.name, pose, &geometry)
                    .map_err(|e| invalid(format!("obstacle {:?}: {e}", o.name)))?;
            }
            for (i, pair) in c.clearance.iter().enumerate() {
                let a = shapes_named(&cm, &pair.a).ok_or_else(|| {
                    invalid(format!(
                        "constraints.clearance[{i}]: no link or obstacle named {:?} with collision shapes",
                        pair.a
                    ))
                })?;
                let b = shapes_named(&cm, &pair.b).ok_or_else(|| {
                    invalid(format!(
                        "constraints.clearance[{i}]: no link or obstacle named {:?} with collision shapes",
                        pair.b
                    ))
                })?;
                for &sa in &a {
                    for &sb in &b {
                        constraints.clearance.push(Clearance {
                            a: sa,
                            b: sb,
                            margin: pair.margin,
                        });
                    }
                }
            }
            Some(cm)
        };
        let defaults = IkProblem::default();
        Ok(ResolvedProblem {
            problem: IkProblem {
                tasks,
                constraints,
                tolerance: self.tolerance.unwrap_or(defaults.tolerance),
                max_iterations: self.max_iterations.unwrap_or(defaults.max_iterations),
            },
            seed,
            labels,
            collisions,
            demote_unmet_hard: self.demote_unmet_hard.unwrap_or(true),
        })
    }
}

fn shapes_named(cm: &CollisionModel, name: &str) -> Option<Vec<ShapeRef>> {
    if let Some(o) = cm.obstacle_id(name) {
        return Some(vec![ShapeRef::Obstacle(o)]);
    }
    let shapes: Vec<ShapeRef> = cm.shapes_of_link(name).map(ShapeRef::Robot).collect();
    (!shapes.is_empty()).then_some(shapes)
}

fn obstacle_pose(o: &ObstacleSpec) -> Result<Iso3, String> {
    if !o.size.iter().all(|s| s.is_finite() && *s > 0.0) {
        return Err("size must be positive".into());
    }
    if !o.position.iter().all(|s| s.is_finite()) {
        return Err("position must be finite".into());
    }
    let rotation = match o.quaternion_xyzw {
        Some(q) => rotation_of(q)?,
        None => nalgebra::Rotation3::identity(),
    };
    Ok(Iso3::from_parts(Translation3::from(Vec3::from(o.position)), rotation))
}

fn rotation_of(q: [f64; 4]) -> Result<nalgebra::Rotation3<f64>, String> {
    match quat_from_xyzw(q, QUATERNION_TOLERANCE) {
        Some(u) => Ok(u.to_rotation_matrix()),
        None => Err(format!(
            "quaternion {q:?} is not unit (norm {})",
            q.iter().map(|v| v * v).sum::<f64>().sqrt()
        )),
    }
}

fn priority_of(p: PrioritySpec, weight: Option<f64>) -> Result<Priority, String> {
    match (p, weight) {
        (PrioritySpec::Hard, None) => Ok(Priority::Hard),
        (PrioritySpec::Hard, Some(_)) => Err("a hard task takes no weight".into()),
        (PrioritySpec::Soft, Some(w)) if w.is_finite() && w > 0.0 => Ok(Priority::Soft { weight: w }),
        (PrioritySpec::Soft, Some(w)) => Err(format!("weight must be positive, got {w}")),
        (PrioritySpec::Soft, None) => Err("a soft task needs a weight".into()),
    }
}

fn axes_of(axes: &Option<String>) -> Result<Axes, String> {
    let Some(s) = axes else { return Ok(Axes::XYZ) };
    let mut out = [false; 3];
    for ch in s.chars() {
        let k = match ch {
            'x' => 0,
            'y' => 1,
            'z' => 2,
            _ => return Err(format!("axes {s:?}: use letters x, y, z")),
        };
        if out[k] {
            return Err(format!("axes {s:?}: {ch} repeated"));
        }
        out[k] = true;
    }
    if s.is_empty() {
        return Err("axes is empty".into());
    }
    Ok(Axes(out))
}

fn finite(v: &[f64], what: &str) -> Result<(), String> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("{what} is not finite"))
    }
}

fn frame_of(robot: &Robot, name: &str) -> Result<mcplan_model::FrameId, String> {
    robot.frame_id(name).ok_or_else(|| {
        format!(
            "unknown frame {name:?} (not a contact point, link or frame of {})",
            robot.model.name
        )
    })
}

fn resolve_task(robot: &Robot, t: &TaskSpec) -> Result<(Task, String), String> {
    let (kind, priority, label) = match t {
        TaskSpec::FramePose {
            frame,
            target,
            priority,
            weight,
        } => {
            let id = frame_of(robot, frame)?;
            finite(&target.position, "target position")?;
            let rotation = rotation_of(target.quaternion_xyzw).map_err(|m| format!("target: {m}"))?;
            let target = Iso3::from_parts(Translation3::from(Vec3::from(target.position)), rotation);
            (
                TaskKind::FramePose { frame: id, target },
                priority_of(*priority, *weight)?,
                format!("frame_pose:{frame}"),
            )
        }
        TaskSpec::FramePosition {
            frame,
            target,
            axes,
            priority,
            weight,
        } => {
            let id = frame_of(robot, frame)?;
            finite(target, "target")?;
            (
                TaskKind::FramePosition {
                    frame: id,
                    target: Vec3::from(*target),
                    axes: axes_of(axes)?,
                },
                priority_of(*priority, *weight)?,
                format!("frame_position:{frame}"),
            )
        }
        TaskSpec::FrameOrientation {
            frame,
            quaternion_xyzw,
            axes,
            priority,
            weight,
        } => {
            let id = frame_of(robot, frame)?;
            let target = rotation_of(*quaternion_xyzw).map_err(|m| format!("target: {m}"))?;
            (
                TaskKind::FrameOrientation {
                    frame: id,
                    target,
                    axes: axes_of(axes)?,
                },
                priority_of(*priority, *weight)?,
                format!("frame_orientation:{frame}"),
            )
        }
        TaskSpec::Com {
            target,
            priority,
            weight,
        } => {
            finite(target, "target")?;
            let (v, axes) = match target.as_slice() {
                [x, y] => (Vec3::new(*x, *y, 0.0), Axes::XY),
                [x, y, z] => (Vec3::new(*x, *y, *z), Axes::XYZ),
                _ => {
                    return Err(format!(
                        "com target has {} entries; give [x, y] or [x, y, z]",
                        target.len()
                    ));
                }
            };
            (
                TaskKind::Com { target: v, axes },
                priority_of(*priority, *weight)?,
                "com".to_string(),
            )
        }
        TaskSpec::Posture {
            target,
            priority,
            weight,
        } => {
            if target.is_empty() {
                return Err("posture target lists no joint".into());
            }
            let mut joints = Vec::with_capacity(target.len());
            for (name, &value) in target {
                let id = robot
                    .model
                    .joint_id(name)
                    .ok_or_else(|| format!("unknown joint {name:?} in posture target"))?;
                finite(&[value], &format!("posture target of {name}"))?;
                joints.push((id, value));
            }
            (
                TaskKind::Posture { target: joints },
                priority_of(*priority, *weight)?,
                "posture".to_string(),
            )
        }
        TaskSpec::BasePosition {
            target,
            axes,
            priority,
            weight,
        } => {
            if !robot.model.is_floating() {
                return Err("base_position needs a floating base".into());
            }
            finite(target, "target")?;
            (
                TaskKind::BasePosition {
                    target: Vec3::from(*target),
                    axes: axes_of(axes)?,
                },
                priority_of(*priority, *weight)?,
                "base_position".to_string(),
            )
        }
    };
    Ok((Task { kind, priority }, label))
}
