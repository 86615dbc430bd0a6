//! Whole-body differential inverse kinematics for floating-base robots, one QP per level per
//! iteration (thesis §4.2: the QP-IK every later stage calls).
//!
//! A [`IkProblem`] is a list of [`Task`]s (frame pose, frame position on chosen axes, CoM,
//! posture, base position), each [`Priority::Hard`] or [`Priority::Soft`], plus
//! [`IkConstraints`] (joint limits, a step bound, a [`ComPolygon`], [`Clearance`] pairs). An
//! [`IkSolver`] is the reusable workspace that solves it from a seed configuration into an
//! [`IkResult`]. Frames and joints are ids here; [`spec`] reads the named JSON form.

mod bounded;
mod constraint;
mod error;
mod kernels;
mod nullspace;
mod problem;
mod result;
mod rows;
mod solver;
pub mod spec;
mod stopping;
mod task;
mod trust_region;
mod validate;

pub use constraint::{Clearance, ComPolygon, IkConstraints};
pub use error::IkError;
pub use problem::{IkBudget, IkProblem, IkSettings};
pub use result::{IkResult, IkStatus, IterationRecord};
pub use solver::IkSolver;
pub use task::{Axes, Priority, Task, TaskKind, TaskResidual};
