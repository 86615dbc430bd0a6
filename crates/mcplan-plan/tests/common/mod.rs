//! Stages on a fresh context and workspace, for the tests that look at one stage.
#![allow(dead_code)]

use mcplan_plan::{
    ContactSequence, KeyFrameSettings, KeyFrames, MotionPlan, MotionSettings, PlanError, PlanningContext,
    ValidationReport, ValidationSettings, Workspace, plan_keyframes, plan_motion, validate,
};
use mcplan_robot::Robot;
use mcplan_scene::Scene;

/// The key-frames of `seq`.
pub fn keyframes_in(robot: &Robot, scene: &Scene, seq: &ContactSequence, settings: KeyFrameSettings) -> KeyFrames {
    let ctx = PlanningContext::new(robot, scene).unwrap();
    plan_keyframes(
        &ctx,
        &mut Workspace::new(&robot.model),
        seq,
        &settings,
        &ValidationSettings::default(),
    )
    .unwrap()
    .value
}

/// The motion through `keyframes`.
pub fn motion_in(robot: &Robot, scene: &Scene, keyframes: &KeyFrames, settings: MotionSettings) -> MotionPlan {
    let ctx = PlanningContext::new(robot, scene).unwrap();
    plan_motion(
        &ctx,
        &mut Workspace::new(&robot.model),
        keyframes,
        &settings,
        &ValidationSettings::default(),
    )
    .unwrap()
    .value
}

/// The validation of `motion`.
pub fn validate_in(
    robot: &Robot,
    scene: &Scene,
    motion: &mcplan_trajectory::Motion,
    settings: &ValidationSettings,
) -> Result<ValidationReport, PlanError> {
    let ctx = PlanningContext::new(robot, scene)?;
    validate(&ctx, &mut Workspace::new(&robot.model), motion, settings)
}
