//! The two step-size rules of the IK iteration: the Levenberg–Marquardt damping of the soft step
//! (a trust region judged by the ratio of actual to predicted decrease of a merit function), and
//! the step bound of the hard level (halved when the hard error did not fall).

/// Levenberg–Marquardt damping μ of the soft part of the step, `½μ‖Δv₂ − Δv₁‖²`, adapted from the
/// ratio ρ of actual to predicted decrease of the exact-penalty merit `‖e_soft‖² + W‖e_hard‖`
/// (a trust region in LM form, which keeps the soft QP free of extra constraints). Gauss–Newton
/// on the soft level ignores the curvature of the hard constraints, so undamped it circles the
/// lexicographic optimum at ±max_step, trading hard drift for soft progress that the next hard
/// step takes back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SoftTrustRegion {
    /// The damping of the next soft step, relative to the soft cost's mean curvature.
    pub(crate) mu: f64,
    floor: f64,
    /// The merit before the last step and the decrease its linear model predicted.
    pending: Option<(f64, f64)>,
}

impl SoftTrustRegion {
    pub(crate) fn new(initial: f64, floor: f64) -> Self {
        Self {
            mu: initial,
            floor,
            pending: None,
        }
    }

    /// Records a step taken from a point of `merit`, whose linear model predicts `decrease`.
    pub(crate) fn expect(&mut self, merit: f64, decrease: f64) {
        self.pending = Some((merit, decrease));
    }

    /// Judges the last step by the merit it reached: ρ < 0.25 damps ×4, ρ > 0.75 undamps ÷3 and
    /// ρ > 0.9 ÷10 (down to the floor), in between μ stays. Without a pending step, nothing.
    pub(crate) fn judge(&mut self, merit: f64) {
        if let Some((before, predicted)) = self.pending.take() {
            let rho = (before - merit) / predicted.max(f64::MIN_POSITIVE);
            if rho < 0.25 {
                self.mu *= 4.0;
            } else if rho > 0.9 {
                self.mu = (self.mu / 10.0).max(self.floor);
            } else if rho > 0.75 {
                self.mu = (self.mu / 3.0).max(self.floor);
            }
        }
    }
}

/// The step bound of the hard level: halved (from the last step's size) when an iteration
/// failed to reduce the hard error, regrown ×2 up to `max_step` when it halved it. With
/// constraint rows that switch on near contact (clearance), a full step can jump in and out of
/// the obstacle forever otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct HardStepBound {
    /// The bound of the next step (rad, or m for the base).
    pub(crate) radius: f64,
    max_step: f64,
    min_step: f64,
    previous_error: f64,
}

impl HardStepBound {
    /// Starts at `max_step`; never shrinks below `min_step`.
    pub(crate) fn new(max_step: f64, min_step: f64) -> Self {
        Self {
            radius: max_step,
            max_step,
            min_step,
            previous_error: f64::INFINITY,
        }
    }

    /// Updates the bound from the hard error ‖e_hard‖ reached by a step of size `last_step`
    /// (∞ before the first step: no change); a met hard level (error ≤ `tolerance`) keeps it.
    pub(crate) fn update(&mut self, hard_error: f64, last_step: f64, tolerance: f64) {
        if last_step.is_finite() && hard_error > tolerance {
            if hard_error >= self.previous_error {
                self.radius = (0.5 * last_step).max(self.min_step);
            } else if hard_error < 0.5 * self.previous_error {
                self.radius = (2.0 * self.radius).min(self.max_step);
            }
        }
        self.previous_error = hard_error;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The ratio rule: μ grows ×4 after a step that gained less than a quarter of its
        /// prediction, shrinks ÷3 or ÷10 (not below the floor) after a good one, else stays.
        #[test]
        fn soft_damping_follows_the_ratio_rule(
            mu in 1e-4f64..1e3,
            before in 0.1f64..10.0,
            predicted in 1e-6f64..1.0,
            rho in -2.0f64..2.0,
        ) {
            let floor = 1e-4;
            let mut region = SoftTrustRegion::new(mu, floor);
            let after = before - rho * predicted;
            region.expect(before, predicted);
            region.judge(after);
            let actual_rho = (before - after) / predicted;
            let expected = if actual_rho < 0.25 {
                4.0 * mu
            } else if actual_rho > 0.9 {
                (mu / 10.0).max(floor)
            } else if actual_rho > 0.75 {
                (mu / 3.0).max(floor)
            } else {
                mu
            };
            prop_assert!((region.mu - expected).abs() <= 1e-12 * expected, "rho {actual_rho}: {} vs {expected}", region.mu);
            prop_assert!(region.mu >= floor);
            // Judged once: a second look without a new step changes nothing.
            let judged = region.mu;
            region.judge(after - 1.0);
            prop_assert_eq!(region.mu, judged);
        }
    }

    #[test]
    fn soft_damping_named_cases() {
        let step = |rho: f64| {
            let mut r = SoftTrustRegion::new(1.0, 1e-4);
            r.expect(2.0, 1.0);
            r.judge(2.0 - rho);
            r.mu
        };
        assert_eq!(step(-1.0), 4.0, "a step that raised the merit");
        assert_eq!(step(0.1), 4.0);
        assert_eq!(step(0.5), 1.0);
        assert_eq!(step(0.8), 1.0 / 3.0);
        assert_eq!(step(1.0), 0.1);
        // A zero prediction with no change is a disappointing step, not a division by zero.
        let mut r = SoftTrustRegion::new(1.0, 1e-4);
        r.expect(2.0, 0.0);
        r.judge(2.0);
        assert_eq!(r.mu, 4.0);
        // The floor holds.
        let mut r = SoftTrustRegion::new(2e-4, 1e-4);
        r.expect(2.0, 1.0);
        r.judge(1.0);
        assert_eq!(r.mu, 1e-4);
    }

    #[test]
    fn hard_bound_halves_after_a_failed_step_and_regrows_after_a_good_one() {
        let mut b = HardStepBound::new(0.3, 1e-6);
        b.update(1.0, f64::INFINITY, 1e-6);
        assert_eq!(b.radius, 0.3, "the first evaluation has no step to judge");
        // The error rose after a step of 0.2: the next bound is half that step.
        b.update(1.2, 0.2, 1e-6);
        assert_eq!(b.radius, 0.1);
        // It fell, but by less than half: unchanged.
        b.update(0.9, 0.1, 1e-6);
        assert_eq!(b.radius, 0.1);
        // Halved: doubled, then capped at max_step.
        b.update(0.4, 0.1, 1e-6);
        assert_eq!(b.radius, 0.2);
        b.update(0.1, 0.2, 1e-6);
        assert_eq!(b.radius, 0.3);
        // Met: kept, even though the error "did not fall" below a met previous one.
        b.update(1e-7, 0.3, 1e-6);
        b.update(1e-7, 0.3, 1e-6);
        assert_eq!(b.radius, 0.3);
        // Never below the smallest step.
        b.update(1.0, 1e-9, 1e-6);
        assert_eq!(b.radius, 1e-6);
    }
}
