//! The planner's settings in one value, as `mcplan climb --plan-settings` reads them from a
//! file, and the checks every stage runs on its own settings before it starts.
//!
//! A file gives only what it changes: `{"motion": {"arc": {"safety_distance": 0.02}}}` keeps
//! every other default (the thesis's). Unknown keys are errors, so a typo cannot pass for a
//! default.

use serde::{Deserialize, Serialize};

use crate::arc::ArcSettings;
use crate::{KeyFrameSettings, MotionSettings, PlanError, ValidationSettings};

/// Settings of the key-frame, motion and validation stages.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanSettings {
    /// Contact optimisation into key-frames (thesis §4.3).
    pub keyframes: KeyFrameSettings,
    /// Transitions, arcs and trajectory timing (§4.3.3–4.5).
    pub motion: MotionSettings,
    /// Checks of the trajectory.
    pub validation: ValidationSettings,
}

impl PlanSettings {
    /// Settings from a JSON value (what `mcplan climb --plan-settings` reads): keys left out
    /// keep their defaults, except the validation's velocity limit, which follows the
    /// trajectory's unless the value gives its own (a faster trajectory is checked against its
    /// own limit, not the thesis's 0.05 rad/s). Not validated: see [`PlanSettings::validate`].
    pub fn from_json_value(value: serde_json::Value) -> Result<Self, serde_json::Error> {
        let own_limit = value.get("validation").and_then(|v| v.get("max_velocity")).is_some();
        let mut settings: PlanSettings = serde_json::from_value(value)?;
        if !own_limit {
            settings.validation.max_velocity = settings.motion.trajectory.max_velocity;
        }
        Ok(settings)
    }

    /// Checks every stage's settings (the first bad value, by its path, e.g.
    /// `motion.arc.safety_distance`).
    pub fn validate(&self) -> Result<(), PlanError> {
        self.keyframes.validate()?;
        self.motion.validate()?;
        self.validation.validate()
    }
}

fn invalid(path: &str, value: impl std::fmt::Display, must: &str) -> PlanError {
    PlanError::setting(path, value, must)
}

/// Finite and > 0.
fn positive(path: &str, x: f64) -> Result<(), PlanError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(invalid(path, x, "a positive number"))
    }
}

/// Finite and ≥ 0.
fn non_negative(path: &str, x: f64) -> Result<(), PlanError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(invalid(path, x, "a non-negative number"))
    }
}

/// In `least..=most`: a count past `most` would only exhaust memory or time (a million
/// control points, a billion iterations), so it is a typo, not a wish.
fn within(path: &str, n: usize, least: usize, most: usize) -> Result<(), PlanError> {
    if (least..=most).contains(&n) {
        Ok(())
    } else {
        Err(invalid(path, n, &format!("between {least} and {most}")))
    }
}

/// Finite and at least `least`.
fn at_least_real(path: &str, x: f64, least: f64) -> Result<(), PlanError> {
    if x.is_finite() && x >= least {
        Ok(())
    } else {
        Err(invalid(path, x, &format!("a number of at least {least}")))
    }
}

/// A positive tolerance and 1–100 000 iterations.
fn ik_budget(path: &str, budget: &mcplan_ik::IkBudget) -> Result<(), PlanError> {
    positive(&format!("{path}.tolerance"), budget.tolerance)?;
    within(&format!("{path}.max_iterations"), budget.max_iterations, 1, 100_000)
}

/// In the open interval (0°, 90°).
fn acute(path: &str, deg: f64) -> Result<(), PlanError> {
    if deg.is_finite() && deg > 0.0 && deg < 90.0 {
        Ok(())
    } else {
        Err(invalid(path, deg, "an angle between 0 and 90 degrees"))
    }
}

impl KeyFrameSettings {
    /// Checks the values (weights and margins finite and non-negative, tolerances and rates
    /// positive, 3–64 friction-cone facets, at most 100 000 iterations).
    pub fn validate(&self) -> Result<(), PlanError> {
        positive("keyframes.weight", self.weight)?;
        positive("keyframes.learning_rate", self.learning_rate)?;
        positive("keyframes.gradient_tolerance", self.gradient_tolerance)?;
        positive("keyframes.objective_tolerance", self.objective_tolerance)?;
        non_negative("keyframes.com_margin", self.com_margin)?;
        non_negative("keyframes.clearance", self.clearance)?;
        non_negative("keyframes.posture_weight", self.posture_weight)?;
        non_negative("keyframes.com_weight", self.com_weight)?;
        non_negative("keyframes.demonstration_weight", self.demonstration_weight)?;
        acute("keyframes.support_angle_deg", self.support_angle_deg)?;
        within("keyframes.max_iterations", self.max_iterations, 0, 100_000)?;
        within("keyframes.cone_facets", self.cone_facets, 3, 64)?;
        ik_budget("keyframes.ik", &self.ik)
    }
}

impl ArcSettings {
    /// Checks the values (heights and distances non-negative, 2–1000 control points, a
    /// spacing of at least 1 mm, at most 100 offset rounds).
    pub fn validate(&self) -> Result<(), PlanError> {
        non_negative("motion.arc.safety_height", self.safety_height)?;
        non_negative("motion.arc.safety_distance", self.safety_distance)?;
        within("motion.arc.min_control_points", self.min_control_points, 2, 1000)?;
        at_least_real("motion.arc.max_spacing", self.max_spacing, 1e-3)?;
        within("motion.arc.max_offset_rounds", self.max_offset_rounds, 0, 100)
    }
}

impl MotionSettings {
    /// Checks the values, the arc's and the trajectory's.
    pub fn validate(&self) -> Result<(), PlanError> {
        acute("motion.reach_angle_deg", self.reach_angle_deg)?;
        self.arc.validate()?;
        non_negative("motion.com_margin", self.com_margin)?;
        non_negative("motion.arc_com_margin", self.arc_com_margin)?;
        non_negative("motion.centring_margin", self.centring_margin)?;
        non_negative("motion.break_margin", self.break_margin)?;
        non_negative("motion.pelvis_weight", self.pelvis_weight)?;
        non_negative("motion.posture_weight", self.posture_weight)?;
        positive("motion.path_weight", self.path_weight)?;
        non_negative("motion.free_clearance", self.free_clearance)?;
        positive("motion.max_joint_step", self.max_joint_step)?;
        within("motion.pelvis_iterations", self.pelvis_iterations, 1, 1000)?;
        ik_budget("motion.ik", &self.ik)?;
        positive("motion.hold_tolerance", self.hold_tolerance)?;
        positive("motion.trajectory.max_velocity", self.trajectory.max_velocity)?;
        positive(
            "motion.trajectory.min_segment_duration",
            self.trajectory.min_segment_duration,
        )?;
        self.trajectory.validate().map_err(|source| PlanError::Trajectory {
            context: "motion.trajectory: ".into(),
            source,
        })
    }
}

impl ValidationSettings {
    /// Checks the values (rate positive and at most 10 kHz, velocity limit positive,
    /// tolerances non-negative).
    pub fn validate(&self) -> Result<(), PlanError> {
        positive("validation.rate_hz", self.rate_hz)?;
        if self.rate_hz > 1e4 {
            return Err(invalid("validation.rate_hz", self.rate_hz, "at most 10000 Hz"));
        }
        positive("validation.max_velocity", self.max_velocity)?;
        non_negative("validation.max_contact_slip", self.max_contact_slip)?;
        non_negative("validation.contact_penetration", self.contact_penetration)?;
        non_negative("validation.penetration", self.penetration)?;
        non_negative("validation.off_surface", self.off_surface)
    }
}
