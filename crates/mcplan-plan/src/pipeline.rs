//! The planner as one function (DESIGN.md §1): a demonstration, a robot in a scene and
//! settings in; the retargeted contact sequence, key-frames, transitions, motion and their
//! validation out, as a typed [`Plan`], with each stage's statistics and wall times.
//!
//! The times are kept apart from the artifacts ([`PlanTimings`], `timings.json`), so that the
//! artifacts depend only on the inputs and settings.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::context::{PlanningContext, Workspace};
use crate::keyframe::{KeyFrameStatus, KeyFrames, plan_keyframes};
use crate::motion::{MotionPlan, plan_motion};
use crate::validate::{ValidationReport, validate};
use crate::{ContactSequence, PlanError, PlanSettings, retarget};

/// A stage's artifact and the wall time of each of its items (a state, a move), kept apart.
#[derive(Clone, Debug, PartialEq)]
pub struct Timed<T> {
    /// The artifact.
    pub value: T,
    /// Wall time of each item (ms).
    pub times_ms: Vec<f64>,
}

/// The stages of the pipeline, for errors and times.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Checking the settings, before anything runs.
    Settings,
    /// Scaling and projecting the demonstration onto the robot and scene.
    Retarget,
    /// Contact optimisation into stable key-frames (thesis §4.3).
    KeyFrames,
    /// Transitions, arcs and the trajectory (§4.3.3–4.5).
    Motion,
    /// The checks of the trajectory.
    Validation,
}

/// What each stage spent, counted (deterministic, unlike its time).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlanStats {
    /// IK solves of the key-frame stage (cost evaluations).
    pub keyframe_ik_solves: usize,
    /// Optimisation iterations of the key-frame stage.
    pub keyframe_iterations: usize,
    /// IK solves of the motion stage.
    pub motion_ik_solves: usize,
    /// IK iterations of the motion stage, over all its solves.
    pub motion_ik_iterations: usize,
}

/// The wall times of one plan (ms), for `timings.json`, the only part of a plan folder that
/// changes from run to run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanTimings {
    /// Retargeting.
    pub retarget_ms: f64,
    /// The key-frame stage.
    pub keyframes_ms: f64,
    /// Each key-frame, in state order.
    pub keyframe_states_ms: Vec<f64>,
    /// The motion stage (transitions, arcs, trajectory).
    pub motion_ms: f64,
    /// Each contact move, in the order of the transitions' moves.
    pub moves_ms: Vec<f64>,
    /// The validation.
    pub validation_ms: f64,
}

impl PlanTimings {
    /// The four stages together.
    pub fn total_ms(&self) -> f64 {
        self.retarget_ms + self.keyframes_ms + self.motion_ms + self.validation_ms
    }
}

/// A plan: every artifact of the pipeline, its statistics and its times.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The demonstration retargeted to the robot and scene (`contact_sequence.json`).
    pub sequence: ContactSequence,
    /// One key-frame per state (`keyframes.json`).
    pub keyframes: KeyFrames,
    /// Transitions and motion (`transitions.json`, `motion.json`).
    pub motion: MotionPlan,
    /// The checks of the motion (in `summary.json`).
    pub validation: ValidationReport,
    /// What each stage spent.
    pub stats: PlanStats,
    /// How long each stage took.
    pub timings: PlanTimings,
}

/// Why a plan could not be made, with what was made before the stage that failed.
#[derive(Debug, thiserror::Error)]
#[error("{error}")]
pub struct PlanFailure {
    /// The stage that failed.
    pub stage: Stage,
    /// Why.
    #[source]
    pub error: PlanError,
    /// The retargeted sequence, if retargeting succeeded.
    pub sequence: Option<ContactSequence>,
    /// The key-frames, if that stage succeeded (the table that tells which states were
    /// skipped, and why).
    pub keyframes: Option<KeyFrames>,
    /// The times of the stages that ran.
    pub timings: PlanTimings,
}

/// Milliseconds since `start`.
fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// Plans `demonstration` for the context's robot in its scene: retarget, key-frames (a climb
/// needs its last state and at least half of all states stable), transitions and motion, and
/// the validation of the motion. A validation that fails is a plan with a failed report, not
/// an error.
pub fn plan(
    ctx: &PlanningContext<'_>,
    ws: &mut Workspace,
    demonstration: &ContactSequence,
    settings: &PlanSettings,
) -> Result<Plan, Box<PlanFailure>> {
    plan_observed(ctx, ws, demonstration, settings, &mut |_| {})
}

/// [`plan`], telling `on_stage` as each stage starts (for a progress display).
pub fn plan_observed(
    ctx: &PlanningContext<'_>,
    ws: &mut Workspace,
    demonstration: &ContactSequence,
    settings: &PlanSettings,
    on_stage: &mut dyn FnMut(Stage),
) -> Result<Plan, Box<PlanFailure>> {
    let mut timings = PlanTimings::default();
    let fail = |stage, error, sequence: Option<&ContactSequence>, keyframes: Option<&KeyFrames>, t: &PlanTimings| {
        Box::new(PlanFailure {
            stage,
            error,
            sequence: sequence.cloned(),
            keyframes: keyframes.cloned(),
            timings: t.clone(),
        })
    };
    settings
        .validate()
        .map_err(|e| fail(Stage::Settings, e, None, None, &timings))?;
    on_stage(Stage::Retarget);
    let start = Instant::now();
    let sequence = retarget(demonstration, ctx.robot, ctx.scene);
    timings.retarget_ms = ms_since(start);
    let sequence = sequence.map_err(|e| fail(Stage::Retarget, e, None, None, &timings))?;

    on_stage(Stage::KeyFrames);
    let start = Instant::now();
    let keyframes = plan_keyframes(ctx, ws, &sequence, &settings.keyframes, &settings.validation);
    timings.keyframes_ms = ms_since(start);
    let keyframes = keyframes.map_err(|e| fail(Stage::KeyFrames, e, Some(&sequence), None, &timings))?;
    timings.keyframe_states_ms = keyframes.times_ms;
    let keyframes = keyframes.value;
    check_climbable(&keyframes).map_err(|e| fail(Stage::KeyFrames, e, Some(&sequence), Some(&keyframes), &timings))?;

    on_stage(Stage::Motion);
    let start = Instant::now();
    let motion = plan_motion(ctx, ws, &keyframes, &settings.motion, &settings.validation);
    timings.motion_ms = ms_since(start);
    let motion = motion.map_err(|e| fail(Stage::Motion, e, Some(&sequence), Some(&keyframes), &timings))?;
    timings.moves_ms = motion.times_ms;
    let motion = motion.value;

    on_stage(Stage::Validation);
    let start = Instant::now();
    let validation = validate(ctx, ws, &motion.motion, &settings.validation);
    timings.validation_ms = ms_since(start);
    let validation = validation.map_err(|e| fail(Stage::Validation, e, Some(&sequence), Some(&keyframes), &timings))?;
    let stats = PlanStats {
        keyframe_ik_solves: keyframes.states.iter().map(|k| k.ik_solves).sum(),
        keyframe_iterations: keyframes.states.iter().map(|k| k.iterations).sum(),
        motion_ik_solves: motion.ik_solves,
        motion_ik_iterations: motion.ik_iterations,
    };
    Ok(Plan {
        sequence,
        keyframes,
        motion,
        validation,
        stats,
        timings,
    })
}

/// The climb needs its final state (on the obstacle) and at least half of all states stable.
pub fn check_climbable(k: &KeyFrames) -> Result<(), PlanError> {
    let stable = k.stable().count();
    let last = k.states.last().map(|s| s.status);
    if last == Some(KeyFrameStatus::Stable) && 2 * stable >= k.states.len() {
        return Ok(());
    }
    let reasons: Vec<String> = k
        .states
        .iter()
        .filter_map(|s| s.reason.as_ref().map(|r| format!("state {}: {r}", s.index)))
        .collect();
    Err(PlanError::Unstable(format!(
        "too few stable key-frames to climb ({stable} of {}; the last is {}): {}",
        k.states.len(),
        if last == Some(KeyFrameStatus::Stable) {
            "stable"
        } else {
            "skipped"
        },
        reasons.join("; ")
    )))
}
