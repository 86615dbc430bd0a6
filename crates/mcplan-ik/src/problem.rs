//! An IK problem and the numerical settings of its solver.

use crate::{IkConstraints, Task};

/// Tasks, constraints and stopping rules. Seeds are passed to the solver separately, so one
/// problem can be re-solved from many starts.
#[derive(Clone, Debug, PartialEq)]
pub struct IkProblem {
    /// Tasks, hard and soft, in any order.
    pub tasks: Vec<Task>,
    /// Step constraints.
    pub constraints: IkConstraints,
    /// Hard tasks are met when every position error is ≤ this (m) and every rotation error ≤ this (rad).
    pub tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

/// How far an IK solve goes: its hard tasks are met within `tolerance` (m for positions, rad
/// for rotations), and it stops after `max_iterations`. Every stage that solves IK keeps one in
/// its settings.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IkBudget {
    /// Hard-task tolerance (m, rad).
    pub tolerance: f64,
    /// Iteration limit.
    pub max_iterations: usize,
}

impl IkProblem {
    /// A problem of `tasks` under `constraints`, solved within `budget`.
    pub fn new(tasks: Vec<Task>, constraints: IkConstraints, budget: IkBudget) -> Self {
        Self {
            tasks,
            constraints,
            tolerance: budget.tolerance,
            max_iterations: budget.max_iterations,
        }
    }
}

impl Default for IkProblem {
    fn default() -> Self {
        Self {
            tasks: Vec::new(),
            constraints: IkConstraints::default(),
            tolerance: 1e-6,
            max_iterations: 200,
        }
    }
}

/// Numerical settings, rarely changed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkSettings {
    /// Regularisation of the hard level, `λ = damping + damping_per_error · ‖e_hard‖²`
    /// (Levenberg–Marquardt in Sugihara's form): bounded steps near singularities and for
    /// unreachable targets, vanishing as the error does.
    pub damping: f64,
    /// See `damping`.
    pub damping_per_error: f64,
    /// Regularisation of the soft level.
    pub soft_damping: f64,
    /// Weight `W` of the hard residual norm in the merit `‖e_soft‖² + W‖e_hard‖` that sizes the
    /// soft step's trust region; it must exceed the hard level's multipliers.
    pub hard_penalty: f64,
    /// Initial Levenberg–Marquardt damping of the soft step, relative to the mean diagonal of
    /// the soft cost's Hessian in the hard null space (×4 after a disappointing step, ÷3 after a
    /// good one).
    pub soft_damping_initial: f64,
    /// Smallest relative soft damping.
    pub soft_damping_floor: f64,
    /// With the hard tasks met, stop when an iteration changes the soft cost by less than this
    /// fraction of it.
    pub soft_tolerance: f64,
    /// Hard tasks that cannot all be met degrade to soft one at a time, worst first (default);
    /// off, the hard level stays one least-squares problem and the error is shared.
    pub demote_unmet_hard: bool,
    /// How far (m) a CoM or clearance row may be violated at convergence: their linearisation
    /// leaves second-order violations that a task tolerance of 1e-6 would call infeasible.
    pub constraint_tolerance: f64,
    /// Record an [`IterationRecord`](crate::IterationRecord) per iteration in the result.
    pub record_trace: bool,
    /// Stop when the largest step entry falls below this (rad or m).
    pub step_tolerance: f64,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            damping: 1e-8,
            damping_per_error: 1e-3,
            soft_damping: 1e-3,
            step_tolerance: 1e-6,
            record_trace: false,
            constraint_tolerance: 1e-4,
            demote_unmet_hard: true,
            hard_penalty: 10.0,
            soft_damping_initial: 1.0,
            soft_damping_floor: 1e-4,
            soft_tolerance: 1e-4,
        }
    }
}
