//! What the IK is asked to achieve: tasks, each a residual `e(q)` with a Jacobian `J(q)` such that
//! a step `Δv` changes the residual by about `−J Δv`, and a priority.

use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::{FrameId, JointId};
use nalgebra::Rotation3;
use serde::{Deserialize, Serialize};

/// Which Cartesian axes (world x, y, z) a position task constrains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Axes(pub [bool; 3]);

impl Axes {
    /// All three axes.
    pub const XYZ: Axes = Axes([true; 3]);
    /// The horizontal plane (the usual CoM task).
    pub const XY: Axes = Axes([true, true, false]);

    /// The number of constrained axes.
    pub fn count(self) -> usize {
        self.0.iter().filter(|&&a| a).count()
    }

    /// Indices of the constrained axes.
    pub fn indices(self) -> impl Iterator<Item = usize> {
        (0..3).filter(move |&k| self.0[k])
    }
}

/// What a task regulates.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskKind {
    /// The full 6-D placement of a frame (position in m, orientation error in rad).
    FramePose {
        /// The frame.
        frame: FrameId,
        /// Its target placement in the world.
        target: Iso3,
    },
    /// The world position of a frame's origin, on chosen axes.
    FramePosition {
        /// The frame.
        frame: FrameId,
        /// Target position (world, m); only `axes` entries matter.
        target: Vec3,
        /// Constrained axes.
        axes: Axes,
    },
    /// The orientation of a frame about chosen world axes (the error is the world-axes
    /// rotation vector of `target · R⁻¹`): `Axes::XY` holds a link's tilt and leaves its spin
    /// about the vertical free, which is how a sphere resting on a level surface is kept from
    /// rolling.
    FrameOrientation {
        /// The frame.
        frame: FrameId,
        /// Its target orientation in the world.
        target: Rotation3<f64>,
        /// Constrained world axes.
        axes: Axes,
    },
    /// A sphere of `radius` on `frame` resting on a plane of unit `normal` that rolls over it
    /// without slipping from the placement (`centre`, `rotation`) it had before: its centre
    /// must be at `centre + radius (θ × normal)`, θ the world-axes rotation vector of
    /// `R · rotation⁻¹` (a sphere's contact point has zero velocity when `ċ = r ω × n`).
    /// Holding the centre alone (`FramePosition`) while the link tilts makes the sphere
    /// slide on its surface. Chained from posture to posture it follows the rolling along a
    /// path.
    RollingContact {
        /// The frame at the sphere's centre.
        frame: FrameId,
        /// The centre's previous position (world, m).
        centre: Vec3,
        /// The frame's previous orientation.
        rotation: Rotation3<f64>,
        /// Sphere radius (m).
        radius: f64,
        /// Unit normal of the surface it rolls on.
        normal: Vec3,
    },
    /// The whole-body centre of mass, on chosen axes (xy or xyz).
    Com {
        /// Target CoM (world, m); only `axes` entries matter.
        target: Vec3,
        /// Constrained axes.
        axes: Axes,
    },
    /// Joint positions towards a reference posture (the demonstrated one, later).
    Posture {
        /// Reference value of each listed joint (rad or m).
        target: Vec<(JointId, f64)>,
    },
    /// The floating base (root body origin) position, on chosen axes.
    BasePosition {
        /// Target position (world, m).
        target: Vec3,
        /// Constrained axes.
        axes: Axes,
    },
}

impl TaskKind {
    /// Rows this task contributes.
    pub fn dimension(&self) -> usize {
        match self {
            TaskKind::FramePose { .. } => 6,
            TaskKind::RollingContact { .. } => 3,
            TaskKind::FramePosition { axes, .. }
            | TaskKind::FrameOrientation { axes, .. }
            | TaskKind::Com { axes, .. }
            | TaskKind::BasePosition { axes, .. } => axes.count(),
            TaskKind::Posture { target } => target.len(),
        }
    }

    /// Short kind name, as problem files spell it.
    pub fn kind_name(&self) -> &'static str {
        match self {
            TaskKind::FramePose { .. } => "frame_pose",
            TaskKind::FramePosition { .. } => "frame_position",
            TaskKind::FrameOrientation { .. } => "frame_orientation",
            TaskKind::RollingContact { .. } => "rolling_contact",
            TaskKind::Com { .. } => "com",
            TaskKind::Posture { .. } => "posture",
            TaskKind::BasePosition { .. } => "base_position",
        }
    }
}

/// Hard tasks are met first (in the least-squares sense, so rank-deficient or conflicting hard
/// sets still give the closest answer); soft ones are minimised without disturbing them.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Priority {
    /// Must be met to `tolerance`.
    Hard,
    /// Weighted least squares: `weight` multiplies the squared residual.
    Soft {
        /// Positive weight.
        weight: f64,
    },
}

/// One IK task.
#[derive(Clone, Debug, PartialEq)]
pub struct Task {
    /// What is regulated.
    pub kind: TaskKind,
    /// How strictly.
    pub priority: Priority,
}

impl Task {
    /// A hard task.
    pub fn hard(kind: TaskKind) -> Self {
        Self {
            kind,
            priority: Priority::Hard,
        }
    }

    /// A soft task of the given weight.
    pub fn soft(kind: TaskKind, weight: f64) -> Self {
        Self {
            kind,
            priority: Priority::Soft { weight },
        }
    }

    /// Whether the task is hard.
    pub fn is_hard(&self) -> bool {
        matches!(self.priority, Priority::Hard)
    }
}

/// How far a task is from its target at the returned configuration.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub struct TaskResidual {
    /// Euclidean norm of the position error (m), for Cartesian tasks.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub position: Option<f64>,
    /// Rotation error angle (rad), for `frame_pose`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation: Option<f64>,
    /// Euclidean norm of the joint error (rad or m), for `posture`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joints: Option<f64>,
    /// For hard tasks: whether every part is within tolerance. Soft tasks: `None`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub met: Option<bool>,
}

impl TaskResidual {
    /// The largest of the parts (NaN if any part is NaN, so it is never within a tolerance).
    pub fn max(&self) -> f64 {
        [self.position, self.rotation, self.joints]
            .into_iter()
            .flatten()
            .fold(0.0, |m, v| if v.is_nan() || m.is_nan() { f64::NAN } else { m.max(v) })
    }
}
