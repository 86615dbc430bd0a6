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
    /// Checks every stage's settings (the first bad value, by its path, e.g.
    /// `motion.arc.safety_distance`).
    pub fn validate(&self) -> Result<(), PlanError> {
        self.keyframes.validate()?;
        self.motion.validate()?;
        self.validation.validate()
    }
}

fn invalid(path: &str, value: impl std::fmt::Display, must: &str) -> PlanError {
    PlanError::Invalid(format!("setting {path} must be {must}, not {value}"))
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

fn at_least(path: &str, n: usize, least: usize) -> Result<(), PlanError> {
    if n >= least {
        Ok(())
    } else {
        Err(invalid(path, n, &format!("at least {least}")))
    }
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
    /// positive, at least three friction-cone facets).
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
        at_least("keyframes.cone_facets", self.cone_facets, 3)
    }
}

impl ArcSettings {
    /// Checks the values (heights and distances non-negative, at least two control points,
    /// a positive spacing).
    pub fn validate(&self) -> Result<(), PlanError> {
        non_negative("motion.arc.safety_height", self.safety_height)?;
        non_negative("motion.arc.safety_distance", self.safety_distance)?;
        at_least("motion.arc.min_control_points", self.min_control_points, 2)?;
        positive("motion.arc.max_spacing", self.max_spacing)
    }
}

impl MotionSettings {
    /// Checks the values, the arc's and the trajectory's.
    pub fn validate(&self) -> Result<(), PlanError> {
        acute("motion.reach_angle_deg", self.reach_angle_deg)?;
        self.arc.validate()?;
        non_negative("motion.com_margin", self.com_margin)?;
        non_negative("motion.arc_com_margin", self.arc_com_margin)?;
        non_negative("motion.pelvis_weight", self.pelvis_weight)?;
        non_negative("motion.posture_weight", self.posture_weight)?;
        positive("motion.path_weight", self.path_weight)?;
        non_negative("motion.free_clearance", self.free_clearance)?;
        positive("motion.max_joint_step", self.max_joint_step)?;
        at_least("motion.pelvis_iterations", self.pelvis_iterations, 1)?;
        positive("motion.ik_tolerance", self.ik_tolerance)?;
        positive("motion.hold_tolerance", self.hold_tolerance)?;
        at_least("motion.ik_max_iterations", self.ik_max_iterations, 1)?;
        self.trajectory
            .validate()
            .map_err(|e| PlanError::Invalid(format!("motion.trajectory: {e}")))
    }
}

impl ValidationSettings {
    /// Checks the values (rate and velocity limit positive, tolerances non-negative).
    pub fn validate(&self) -> Result<(), PlanError> {
        positive("validation.rate_hz", self.rate_hz)?;
        positive("validation.max_velocity", self.max_velocity)?;
        non_negative("validation.max_contact_slip", self.max_contact_slip)?;
        non_negative("validation.contact_penetration", self.contact_penetration)?;
        non_negative("validation.penetration", self.penetration)
    }
}
