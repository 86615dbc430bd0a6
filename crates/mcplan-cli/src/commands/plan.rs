//! `mcplan plan keyframes|motion|validate`: one planning stage at a time (DESIGN.md §4), each
//! from the previous stage's artifact in a plan folder, so a stage can be run again on an
//! edited artifact (the motion from a hand-mended `keyframes.json`, say).
//!
//! - `keyframes` retargets a demonstration and writes `contact_sequence.json`,
//!   `keyframes.json` and `scene.toml` into `--out`.
//! - `motion` reads `keyframes.json` (and the folder's `scene.toml`) and writes
//!   `transitions.json`, `motion.json`, `trajectory.csv` and `scene.toml`.
//! - `validate` reads `motion.json` and writes `validation.json`; a motion that fails its
//!   checks prints the table and exits 1 with the failures on one line.
//!
//! Each writes its wall times to `timings.json` and nothing else there.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use mcplan_plan::{
    KeyFrames, PlanSettings, PlanTimings, PlanningContext, Workspace, check_climbable, plan_keyframes, plan_motion,
    retarget, validate,
};
use mcplan_trajectory::Motion;

use super::Partial;
use super::folder::{Files, Timings, plan_scene, read_artifact};
use super::tables::{TableHeader, keyframe_rows, write_keyframes, write_validation};

/// What `mcplan plan keyframes` was asked.
pub struct KeyFramesOptions<'a> {
    /// Robot name or profile path.
    pub robot: &'a str,
    /// Scene name or path.
    pub scene: &'a str,
    /// Demonstration path (default: the shipped one).
    pub demo: Option<&'a Path>,
    /// The demonstration is a recording, read with this mapping.
    pub mapping: Option<&'a str>,
    /// Planner settings file (JSON), if given.
    pub plan_settings: Option<&'a Path>,
    /// Plan folder.
    pub out: &'a Path,
    /// Print the key-frames as JSON instead of the table.
    pub json: bool,
}

/// What `mcplan plan motion` and `mcplan plan validate` were asked.
pub struct StageOptions<'a> {
    /// The plan folder the stage reads.
    pub plan: &'a Path,
    /// Scene when the folder has no `scene.toml`.
    pub scene: Option<&'a str>,
    /// Planner settings file (JSON), if given.
    pub plan_settings: Option<&'a Path>,
    /// Where to write (default: the plan folder).
    pub out: Option<&'a Path>,
    /// Rate of `trajectory.csv` (Hz).
    pub rate: f64,
    /// Print JSON instead of the table.
    pub json: bool,
}

fn settings(path: Option<&Path>) -> Result<PlanSettings> {
    match path {
        Some(path) => crate::io::read_plan_settings(path),
        None => Ok(PlanSettings::default()),
    }
}

/// Milliseconds since `start`.
fn ms(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

/// Retargeting and key-frames.
pub fn keyframes(o: &KeyFramesOptions) -> Result<String> {
    let start = Instant::now();
    let settings = settings(o.plan_settings)?;
    let robot = crate::io::load_robot(o.robot)?;
    let scene = crate::io::load_scene(o.scene)?;
    let demo = super::climb::demonstration(o.demo, o.mapping, &robot, &scene)?;
    let ctx = PlanningContext::new(&robot, &scene)?;
    let mut ws = Workspace::new(&robot.model);
    let mut timings = PlanTimings::default();
    let t = Instant::now();
    let sequence = retarget(&demo.sequence, &robot, &scene)?;
    timings.retarget_ms = ms(t);
    let t = Instant::now();
    let keyframes = plan_keyframes(&ctx, &mut ws, &sequence, &settings.keyframes, &settings.validation)?;
    timings.keyframes_ms = ms(t);
    timings.keyframe_states_ms = keyframes.times_ms;
    let keyframes = keyframes.value;
    Files::default()
        .keyframes(&sequence, &keyframes)?
        .scene(&scene)?
        .json("timings.json", &Timings::planned(ms(start), &timings))?
        .write(o.out)?;
    if o.json {
        return Ok(serde_json::to_string_pretty(&keyframes)? + "\n");
    }
    let scene_label = scene.name.clone().unwrap_or_else(|| o.scene.to_string());
    let header = TableHeader {
        robot: &robot.profile.name,
        scene: &scene_label,
        demonstration: &demo.name,
        method: settings.keyframes.method,
        keyframes_ms: timings.keyframes_ms,
    };
    let mut text = String::new();
    write_keyframes(
        &mut text,
        &header,
        &keyframe_rows(&keyframes),
        &timings.keyframe_states_ms,
    );
    if let Err(e) = check_climbable(&keyframes) {
        text += &format!("not climbable: {e}\n");
    }
    Ok(text)
}

/// The key-frames of a plan folder, and their robot.
fn read_keyframes(dir: &Path) -> Result<(KeyFrames, mcplan_robot::Robot)> {
    let path = dir.join("keyframes.json");
    let text = read_artifact(dir, "keyframes.json")?;
    let keyframes: KeyFrames =
        serde_json::from_str(&text).with_context(|| format!("{} is not valid key-frames", path.display()))?;
    if keyframes.robot.is_empty() {
        bail!("{} does not name its robot", path.display());
    }
    let robot = crate::io::load_robot(&keyframes.robot).with_context(|| format!("robot of {}", path.display()))?;
    Ok((keyframes, robot))
}

/// Transitions, motion and trajectory from a folder's key-frames.
pub fn motion(o: &StageOptions) -> Result<String> {
    let start = Instant::now();
    if !(o.rate.is_finite() && o.rate > 0.0) {
        bail!("--rate must be a positive number of Hz, not {}", o.rate);
    }
    let settings = settings(o.plan_settings)?;
    let (keyframes, robot) = read_keyframes(o.plan)?;
    let (scene, _) = plan_scene(o.plan, o.scene)?;
    check_climbable(&keyframes)?;
    let ctx = PlanningContext::new(&robot, &scene)?;
    let mut ws = Workspace::new(&robot.model);
    let t = Instant::now();
    let plan = plan_motion(&ctx, &mut ws, &keyframes, &settings.motion, &settings.validation)?;
    let timings = PlanTimings {
        motion_ms: ms(t),
        moves_ms: plan.times_ms,
        ..PlanTimings::default()
    };
    let plan = plan.value;
    Files::default()
        .motion(&plan, o.rate, &scene)?
        .json("timings.json", &Timings::planned(ms(start), &timings))?
        .write(o.out.unwrap_or(o.plan))?;
    let moves: usize = plan.transitions.iter().map(|t| t.moves.len()).sum();
    if o.json {
        return Ok(serde_json::to_string_pretty(&serde_json::json!({
            "transitions": plan.transitions.len(),
            "moves": moves,
            "waypoints": plan.motion.trajectory.waypoints.len(),
            "duration_s": plan.motion.duration,
            "ik_solves": plan.ik_solves,
            "ik_iterations": plan.ik_iterations,
        }))? + "\n");
    }
    Ok(format!(
        "motion: {} transitions, {} contact moves, {} postures, {:.1} s of trajectory in {:.1} ms\n",
        plan.transitions.len(),
        moves,
        plan.motion.trajectory.waypoints.len(),
        plan.motion.duration,
        timings.motion_ms
    ))
}

/// The validation of a folder's motion.
pub fn validation(o: &StageOptions) -> Result<String> {
    let start = Instant::now();
    let settings = settings(o.plan_settings)?;
    let path = o.plan.join("motion.json");
    let text = read_artifact(o.plan, "motion.json")?;
    let motion = Motion::from_json(&text).with_context(|| format!("{} is not a valid motion", path.display()))?;
    let robot = crate::io::load_robot(&motion.robot).with_context(|| format!("robot of {}", path.display()))?;
    let (scene, _) = plan_scene(o.plan, o.scene)?;
    let ctx = PlanningContext::new(&robot, &scene)?;
    let mut ws = Workspace::new(&robot.model);
    let t = Instant::now();
    let report = validate(&ctx, &mut ws, &motion, &settings.validation)?;
    let timings = PlanTimings {
        validation_ms: ms(t),
        ..PlanTimings::default()
    };
    Files::default()
        .json("validation.json", &report)?
        .json("timings.json", &Timings::planned(ms(start), &timings))?
        .write(o.out.unwrap_or(o.plan))?;
    let output = if o.json {
        serde_json::to_string_pretty(&report)? + "\n"
    } else {
        let mut t = String::new();
        write_validation(&mut t, &report);
        t
    };
    if report.passed {
        return Ok(output);
    }
    let error = anyhow::anyhow!("validation failed: {}", report.failures.join("; "));
    Err(Partial { output, error }.into())
}
