//! When the IK iteration stops, and how it ended.

use crate::IkStatus;

/// Whether the soft level has settled: an iteration changed its cost by a negligible fraction
/// (its Gauss–Newton steps circle the optimum rather than stop dead), or the cost is within
/// tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SoftProgress {
    previous_cost: f64,
}

impl Default for SoftProgress {
    fn default() -> Self {
        Self {
            previous_cost: f64::INFINITY,
        }
    }
}

impl SoftProgress {
    /// Records the soft cost `‖e_soft‖²` of this iteration and says whether it settled: a change
    /// of at most `relative_tolerance` of it since the last, or a residual within `tolerance`.
    pub(crate) fn settled(&mut self, cost: f64, relative_tolerance: f64, tolerance: f64) -> bool {
        let settled = (self.previous_cost - cost).abs() <= relative_tolerance * cost || cost <= tolerance * tolerance;
        self.previous_cost = cost;
        settled
    }
}

/// What the stopping test sees at the start of an iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Progress {
    /// Every hard task within tolerance.
    pub(crate) hard_met: bool,
    /// The current point meets every inequality row.
    pub(crate) constraints_met: bool,
    /// The problem has soft tasks.
    pub(crate) has_soft: bool,
    /// The soft level has settled ([`SoftProgress::settled`]).
    pub(crate) soft_settled: bool,
    /// ‖Δv‖∞ of the last step (∞ before the first).
    pub(crate) last_step: f64,
    /// Steps taken so far.
    pub(crate) iterations: usize,
}

/// The stopping rule. Converged: the hard tasks and the constraints met and the soft level
/// settled (or nothing left to settle, or stalled). Otherwise, out of iterations or stalled:
/// converged if met, infeasible if the constraints are not met (they cannot be from here),
/// else the closest found. `None`: go on.
pub(crate) fn verdict(p: &Progress, max_iterations: usize, step_tolerance: f64) -> Option<IkStatus> {
    let stalled = p.last_step <= step_tolerance;
    let done = p.hard_met && p.constraints_met;
    if done && (!p.has_soft || p.soft_settled || stalled) {
        return Some(IkStatus::Converged);
    }
    if p.iterations == max_iterations || stalled {
        return Some(if done {
            IkStatus::Converged
        } else if !p.constraints_met {
            IkStatus::Infeasible
        } else {
            IkStatus::Closest
        });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Converged only with the hard tasks and constraints met; infeasible only with the
        /// constraints violated; stopping without convergence only when out of iterations or
        /// stalled; going on only while iterations remain, not stalled, and not settled.
        #[test]
        fn the_verdict_is_consistent(
            hard_met: bool,
            constraints_met: bool,
            has_soft: bool,
            soft_settled: bool,
            last_step in prop_oneof![Just(f64::INFINITY), 1e-9f64..1.0],
            iterations in 0usize..12,
        ) {
            let (max_iterations, step_tolerance) = (10, 1e-6);
            let p = Progress { hard_met, constraints_met, has_soft, soft_settled, last_step, iterations };
            let stalled = last_step <= step_tolerance;
            let out_of_steps = iterations == max_iterations;
            match verdict(&p, max_iterations, step_tolerance) {
                Some(IkStatus::Converged) => {
                    prop_assert!(hard_met && constraints_met);
                    prop_assert!(!has_soft || soft_settled || stalled || out_of_steps);
                }
                Some(IkStatus::Infeasible) => {
                    prop_assert!(!constraints_met && (stalled || out_of_steps));
                }
                Some(IkStatus::Closest) => {
                    prop_assert!(constraints_met && !hard_met && (stalled || out_of_steps));
                }
                None => {
                    prop_assert!(!stalled && !out_of_steps);
                    prop_assert!(!(hard_met && constraints_met && (!has_soft || soft_settled)));
                }
            }
        }
    }

    #[test]
    fn soft_progress_settles_on_a_small_relative_change() {
        let mut s = SoftProgress::default();
        assert!(
            !s.settled(1.0, 1e-4, 1e-6),
            "the first cost has nothing to compare with"
        );
        assert!(!s.settled(0.5, 1e-4, 1e-6));
        assert!(s.settled(0.5 * (1.0 - 0.5e-4), 1e-4, 1e-6));
        assert!(!s.settled(0.4, 1e-4, 1e-6));
        // A cost within tolerance² is settled whatever its change.
        assert!(s.settled(1e-13, 1e-4, 1e-6));
    }
}
