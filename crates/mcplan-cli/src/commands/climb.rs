//! `mcplan climb`: the main job, demonstration to trajectory: retargeting, contact optimisation
//! into stable key-frames, transitions and collision-free motion, the velocity-limited
//! trajectory and its validation at 100 Hz. Simulation joins when its stage lands.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use mcplan_plan::{
    ContactSequence, KeyFramePlanner, KeyFrameSettings, KeyFrameStatus, KeyFrames, Method, MotionPlan, MotionPlanner,
    MotionSettings, PlanSettings, StopRule, ValidationReport, ValidationSettings, retarget, validate,
};
use mcplan_scene::Scene;
use mcplan_trajectory::TrajectorySettings;
use serde::Serialize;

use super::Partial;
use crate::args::{MethodArg, StopArg};

/// The shipped demonstration, compiled in so `mcplan climb` needs no files.
pub(crate) const DEFAULT_DEMO: &str = include_str!("../../../../demos/climb_box.toml");

#[derive(Serialize)]
struct Summary<'a> {
    robot: &'a str,
    scene: String,
    demonstration: String,
    method: Method,
    states: usize,
    stable: usize,
    total_ms: f64,
    /// Wall time of each stage (ms).
    stages_ms: StageTimes,
    keyframes: Vec<Row>,
    transitions: usize,
    moves: usize,
    waypoints: usize,
    duration_s: f64,
    validation: ValidationReport,
    /// The simulated execution (absent with --no-simulate).
    simulation: Option<SimulationSummary>,
}

/// What `summary.json` says of the simulation (the whole report is `simulation.json`).
#[derive(Serialize)]
struct SimulationSummary {
    success: bool,
    outcome: String,
    fell: bool,
    contact_losses: usize,
    unplanned_contacts: usize,
    tracking_rms_max: f64,
    real_time_factor: f64,
}

#[derive(Serialize, Default, Clone, Copy)]
struct StageTimes {
    retarget: f64,
    keyframes: f64,
    motion: f64,
    validation: f64,
    simulation: f64,
}

#[derive(Serialize)]
struct Row {
    state: usize,
    contacts: Vec<String>,
    status: KeyFrameStatus,
    reason: Option<String>,
    cost: f64,
    projection_distances: Vec<(String, f64)>,
    iterations: usize,
    time_ms: f64,
}

/// What `mcplan climb` was asked.
pub struct Options<'a> {
    /// Robot name or profile path.
    pub robot: &'a str,
    /// Scene name or path.
    pub scene: &'a str,
    /// Demonstration path (default: the shipped one).
    pub demo: Option<&'a Path>,
    /// The demonstration is a recording, read with this mapping.
    pub mapping: Option<&'a str>,
    /// Contact optimiser.
    pub method: MethodArg,
    /// Stopping rule.
    pub stop: StopArg,
    /// Iteration limit per state.
    pub max_iterations: usize,
    /// Plan folder.
    pub out: Option<&'a Path>,
    /// Rate of trajectory.csv (Hz).
    pub rate: f64,
    /// Velocity limit of the trajectory (rad/s).
    pub max_velocity: f64,
    /// Point supports held at fixed centres (`MotionSettings::rolling_supports` off).
    pub fixed_supports: bool,
    /// Execute the motion in the simulator.
    pub simulate: bool,
    /// Simulation settings file (JSON), if given.
    pub sim_settings: Option<&'a Path>,
    /// Planner settings file (JSON, a `PlanSettings`), if given: replaces the flags above.
    pub plan_settings: Option<&'a Path>,
    /// JSON summary.
    pub json: bool,
}

/// Plans and reports; fails (non-zero exit) when too few states are stable to climb.
pub fn run(o: &Options) -> Result<String> {
    let (robot_spec, scene_spec, demo, out, json) = (o.robot, o.scene, o.demo, o.out, o.json);
    // Read before planning: a bad file stops the run before anything is written.
    let sim_settings = crate::io::read_simulation_settings(o.sim_settings)?;
    let settings = plan_settings(o)?;
    let robot = crate::io::load_robot(robot_spec)?;
    let scene = crate::io::load_scene(scene_spec)?;
    let (sequence, demo_name) = match (demo, o.mapping) {
        (Some(path), Some(mapping)) => (
            recording_sequence(path, mapping, &robot, &scene)?,
            path.display().to_string(),
        ),
        (Some(path), None) => {
            let text = crate::io::read_text(path)?;
            let seq = if path.extension().is_some_and(|e| e == "json") {
                ContactSequence::from_json(&text)
            } else {
                ContactSequence::from_toml(&text)
            }
            .with_context(|| format!("{}", path.display()))?;
            (seq, path.display().to_string())
        }
        (None, _) => (
            ContactSequence::from_toml(DEFAULT_DEMO)?,
            "demos/climb_box.toml (built in)".to_string(),
        ),
    };
    if !(o.rate.is_finite() && o.rate > 0.0) {
        bail!("--rate must be a positive number of Hz, not {}", o.rate);
    }
    let progress = stage_bar();
    let start = Instant::now();
    let mut times = StageTimes::default();
    progress.set_message("retargeting the demonstration");
    let retargeted = retarget(&sequence, &robot, &scene)?;
    times.retarget = lap(&start, 0.0);
    progress.inc(1);
    progress.set_message("optimising contacts into key-frames");
    let keyframes = KeyFramePlanner::new(&robot, &scene, settings.keyframes)?.plan(&retargeted)?;
    times.keyframes = lap(&start, times.retarget);
    progress.inc(1);
    // A climb that fails from here on still shows its key-frame table (text output): which
    // states were skipped, and why, is what one needs to mend the demonstration.
    let scene_label = scene.name.clone().unwrap_or_else(|| scene_spec.to_string());
    let with_keyframes = |error: anyhow::Error| -> anyhow::Error {
        if json {
            return error;
        }
        let mut output = String::new();
        let rows = keyframe_rows(&keyframes);
        let header = TableHeader {
            robot: &robot.model.name,
            scene: &scene_label,
            demonstration: &demo_name,
            method: settings.keyframes.method,
            total_ms: start.elapsed().as_secs_f64() * 1e3,
        };
        write_keyframes(&mut output, &header, &rows);
        Partial { output, error }.into()
    };
    if let Err(e) = check_climbable(&keyframes) {
        progress.finish_and_clear();
        if let Some(dir) = out {
            write_plan(dir, &retargeted, &keyframes, None)?;
        }
        return Err(with_keyframes(e));
    }
    progress.set_message("transitions and collision-free motion");
    let plan = MotionPlanner::new(&robot, &scene, settings.motion)?.plan(&keyframes);
    times.motion = lap(&start, times.retarget + times.keyframes);
    progress.inc(1);
    let plan = match plan {
        Ok(p) => p,
        Err(e) => {
            progress.finish_and_clear();
            return Err(with_keyframes(e.into()));
        }
    };
    progress.set_message("validating the trajectory at 100 Hz");
    let validation = validate(&robot, &scene, &plan.motion, &settings.validation)?;
    times.validation = lap(&start, times.retarget + times.keyframes + times.motion);
    progress.inc(1);
    let simulation = if o.simulate {
        progress.set_message(format!(
            "simulating {:.0} s at {:.0} Hz ({})",
            plan.motion.duration,
            sim_settings.rate_hz,
            sim_settings.engine.name()
        ));
        let before = times.retarget + times.keyframes + times.motion + times.validation;
        let report = mcplan_sim::simulate(&robot, &scene, &plan.motion, &sim_settings);
        times.simulation = lap(&start, before);
        match report {
            Ok(r) => Some(r),
            Err(e) => {
                progress.finish_and_clear();
                return Err(e.into());
            }
        }
    } else {
        None
    };
    progress.inc(1);
    progress.finish_and_clear();
    let total_ms = start.elapsed().as_secs_f64() * 1e3;

    let summary = summarise(
        &robot.model.name,
        &scene,
        scene_spec,
        demo_name,
        settings.keyframes.method,
        &keyframes,
        &plan,
        validation,
        simulation.as_ref(),
        total_ms,
        times,
    );
    if let Some(dir) = out {
        write_plan(
            dir,
            &retargeted,
            &keyframes,
            Some(Written {
                plan: &plan,
                summary: &summary,
                rate: o.rate,
                scene: &scene,
                simulation: simulation.as_ref(),
                model: &robot.model,
            }),
        )?;
    }
    let text = if json {
        serde_json::to_string_pretty(&summary)? + "\n"
    } else {
        table(&summary)
    };
    Ok(text)
}

/// The contact sequence of a motion-capture recording on the scene's surfaces, scaled to the
/// robot by the ratio of leg lengths (the robot's straight leg from hip joint to sole, over the
/// demonstrator's measured one).
fn recording_sequence(
    path: &Path,
    mapping: &str,
    robot: &mcplan_robot::Robot,
    scene: &Scene,
) -> Result<ContactSequence> {
    let mapping = crate::io::load_mapping(mapping)?;
    let detection = mcplan_mocap::contact_sequence_from_file(
        path,
        &mapping,
        Some(scene),
        &mcplan_mocap::DetectionSettings::default(),
    )
    .with_context(|| format!("{}", path.display()))?;
    // The legs: the chains that end in a sole (a surface contact).
    let robot_leg = robot
        .chains
        .iter()
        .filter(|c| {
            c.contacts
                .iter()
                .any(|&k| robot.contact(k).kind != mcplan_robot::ContactKind::Point)
        })
        .map(|c| c.reach)
        .fold(f64::NAN, f64::max);
    let Some(scale) = detection.retarget_scale(robot_leg) else {
        bail!(
            "{}: the demonstrator's leg length could not be measured (no hip or foot points), so it cannot be scaled to the robot",
            path.display()
        );
    };
    let mut sequence = detection.sequence;
    sequence.scale = scale;
    Ok(sequence)
}

/// A progress bar over the five stages, on stderr (hidden when it is not a terminal).
fn stage_bar() -> ProgressBar {
    let bar = ProgressBar::new(5);
    if let Ok(style) = ProgressStyle::with_template("{bar:20} {pos}/{len} {msg}") {
        bar.set_style(style);
    }
    bar
}

/// Milliseconds since `start`, less what earlier stages took.
fn lap(start: &Instant, before_ms: f64) -> f64 {
    start.elapsed().as_secs_f64() * 1e3 - before_ms
}

/// The climb needs its final state (on the obstacle) and at least half of all states stable.
fn check_climbable(k: &KeyFrames) -> Result<()> {
    let stable = k.stable().count();
    let last = k.states.last().map(|s| s.status);
    if last != Some(KeyFrameStatus::Stable) || 2 * stable < k.states.len() {
        let reasons: Vec<String> = k
            .states
            .iter()
            .filter_map(|s| s.reason.as_ref().map(|r| format!("state {}: {r}", s.index)))
            .collect();
        bail!(
            "too few stable key-frames to climb ({stable} of {}; the last is {}): {}",
            k.states.len(),
            if last == Some(KeyFrameStatus::Stable) {
                "stable"
            } else {
                "skipped"
            },
            reasons.join("; ")
        );
    }
    Ok(())
}

/// The planner's settings: a `--plan-settings` file (keys left out keep their defaults; the
/// validation checks the trajectory's velocity limit unless the file gives it one), or the
/// defaults with the flags.
fn plan_settings(o: &Options) -> Result<PlanSettings> {
    let settings = match o.plan_settings {
        Some(path) => crate::io::read_plan_settings(path)?,
        None => {
            let keyframes = KeyFrameSettings {
                method: match o.method {
                    MethodArg::Lbfgs => Method::Lbfgs,
                    MethodArg::Gd => Method::GradientDescent,
                },
                stop: match o.stop {
                    StopArg::GradientNorm => StopRule::GradientNorm,
                    StopArg::DeltaObjective => StopRule::DeltaObjective,
                },
                max_iterations: o.max_iterations,
                ..KeyFrameSettings::default()
            };
            let trajectory = TrajectorySettings {
                max_velocity: o.max_velocity,
                ..TrajectorySettings::default()
            };
            trajectory.validate().context("--max-velocity")?;
            PlanSettings {
                keyframes,
                motion: MotionSettings {
                    trajectory,
                    rolling_supports: !o.fixed_supports,
                    ..MotionSettings::default()
                },
                validation: ValidationSettings {
                    max_velocity: o.max_velocity,
                    ..ValidationSettings::default()
                },
            }
        }
    };
    Ok(settings)
}

/// What the plan folder holds beyond the key-frames.
struct Written<'a> {
    plan: &'a MotionPlan,
    summary: &'a Summary<'a>,
    rate: f64,
    scene: &'a Scene,
    simulation: Option<&'a mcplan_sim::SimulationReport>,
    model: &'a mcplan_model::Model,
}

fn write_plan(dir: &Path, sequence: &ContactSequence, keyframes: &KeyFrames, motion: Option<Written>) -> Result<()> {
    // Serialise everything first, then write: a failure leaves no half-written folder behind.
    let mut files = vec![
        ("contact_sequence.json", serde_json::to_string_pretty(sequence)? + "\n"),
        ("keyframes.json", serde_json::to_string_pretty(keyframes)? + "\n"),
    ];
    if let Some(w) = motion {
        let mut csv = Vec::new();
        w.plan.motion.trajectory.write_csv(w.rate, &mut csv)?;
        files.push((
            "transitions.json",
            serde_json::to_string_pretty(&w.plan.transitions)? + "\n",
        ));
        files.push(("motion.json", serde_json::to_string_pretty(&w.plan.motion)? + "\n"));
        files.push(("trajectory.csv", String::from_utf8(csv)?));
        // The scene the plan is for, so `mcplan simulate --plan DIR` runs it there.
        files.push(("scene.toml", toml::to_string(w.scene)?));
        if let Some(r) = w.simulation {
            files.push(("simulation.json", r.to_json()));
            files.push(("simulation.svg", mcplan_sim::plot_svg(r)?));
            let mut csv = Vec::new();
            r.write_configurations_csv(w.model, &mut csv)?;
            files.push(("simulation_trajectory.csv", String::from_utf8(csv)?));
            let mut forces = Vec::new();
            r.write_contact_forces_csv(&mut forces)?;
            files.push(("simulation_forces.csv", String::from_utf8(forces)?));
        }
        files.push(("summary.json", serde_json::to_string_pretty(w.summary)? + "\n"));
    }
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn summarise<'a>(
    robot: &'a str,
    scene: &Scene,
    scene_spec: &str,
    demonstration: String,
    method: Method,
    k: &KeyFrames,
    plan: &MotionPlan,
    validation: ValidationReport,
    simulation: Option<&mcplan_sim::SimulationReport>,
    total_ms: f64,
    stages_ms: StageTimes,
) -> Summary<'a> {
    Summary {
        robot,
        scene: scene.name.clone().unwrap_or_else(|| scene_spec.to_string()),
        demonstration,
        method,
        states: k.states.len(),
        stable: k.stable().count(),
        total_ms,
        stages_ms,
        transitions: plan.transitions.len(),
        moves: plan.transitions.iter().map(|t| t.moves.len()).sum(),
        waypoints: plan.motion.trajectory.waypoints.len(),
        duration_s: plan.motion.duration,
        validation,
        simulation: simulation.map(|r| SimulationSummary {
            success: r.success,
            outcome: r.outcome.clone(),
            fell: r.fell.is_some(),
            contact_losses: r.contact_losses.len(),
            unplanned_contacts: r.unplanned_contacts.len(),
            tracking_rms_max: r.tracking_rms_max,
            real_time_factor: r.real_time_factor,
        }),
        keyframes: keyframe_rows(k),
    }
}

fn keyframe_rows(k: &KeyFrames) -> Vec<Row> {
    k.states
        .iter()
        .map(|s| Row {
            state: s.index,
            contacts: s.contacts.iter().map(|c| c.name.clone()).collect(),
            status: s.status,
            reason: s.reason.clone(),
            cost: s.cost_history.last().copied().unwrap_or(0.0),
            projection_distances: s
                .contacts
                .iter()
                .map(|c| (c.name.clone(), c.projection_distance))
                .collect(),
            iterations: s.iterations,
            time_ms: s.time_ms,
        })
        .collect()
}

/// The first line of the table.
struct TableHeader<'a> {
    robot: &'a str,
    scene: &'a str,
    demonstration: &'a str,
    method: Method,
    total_ms: f64,
}

/// The header line and one row per key-frame (with the reason a skipped one was skipped).
fn write_keyframes(t: &mut String, h: &TableHeader, rows: &[Row]) {
    let stable = rows.iter().filter(|r| r.status == KeyFrameStatus::Stable).count();
    let _ = writeln!(
        t,
        "{} on {} from {} ({:?}): {} of {} key-frames stable in {:.1} ms",
        h.robot,
        h.scene,
        h.demonstration,
        h.method,
        stable,
        rows.len(),
        h.total_ms
    );
    let _ = writeln!(
        t,
        "{:>5}  {:<8} {:>8} {:>5} {:>8}  contacts (d, m)",
        "state", "status", "Ls", "iter", "ms"
    );
    for r in rows {
        let d: Vec<String> = r
            .projection_distances
            .iter()
            .map(|(n, d)| format!("{n} {d:.3}"))
            .collect();
        let _ = writeln!(
            t,
            "{:>5}  {:<8} {:>8.4} {:>5} {:>8.2}  {}",
            r.state,
            format!("{:?}", r.status).to_lowercase(),
            r.cost,
            r.iterations,
            r.time_ms,
            d.join(", ")
        );
        if let Some(reason) = &r.reason {
            let _ = writeln!(t, "{:>5}  skipped: {reason}", "");
        }
    }
}

fn table(s: &Summary) -> String {
    let mut t = String::new();
    let header = TableHeader {
        robot: s.robot,
        scene: &s.scene,
        demonstration: &s.demonstration,
        method: s.method,
        total_ms: s.total_ms,
    };
    write_keyframes(&mut t, &header, &s.keyframes);
    let st = &s.stages_ms;
    let _ = writeln!(
        t,
        "motion: {} transitions, {} contact moves, {} postures, {:.1} s of trajectory \
         (stages: retarget {:.1} ms, key-frames {:.1} ms, motion {:.1} ms, validation {:.1} ms)",
        s.transitions, s.moves, s.waypoints, s.duration_s, st.retarget, st.keyframes, st.motion, st.validation
    );
    let v = &s.validation;
    let _ = writeln!(
        t,
        "validation at {} Hz ({} samples): {}",
        v.rate_hz,
        v.samples,
        if v.passed { "passed" } else { "FAILED" }
    );
    let rows = [
        (
            "joint-limit violation",
            v.joint_limit_violation.value,
            "rad",
            &v.joint_limit_violation,
        ),
        ("peak joint speed", v.max_velocity.value, "rad/s", &v.max_velocity),
        ("min CoM margin", v.min_com_margin.value, "m", &v.min_com_margin),
        ("max contact slip", v.max_contact_slip.value, "m", &v.max_contact_slip),
        (
            "max penetration (free links)",
            v.max_penetration.value.max(0.0),
            "m",
            &v.max_penetration,
        ),
        (
            "max penetration (at contacts)",
            v.max_contact_penetration.value.max(0.0),
            "m",
            &v.max_contact_penetration,
        ),
        (
            "max self-penetration",
            v.max_self_penetration.value.max(0.0),
            "m",
            &v.max_self_penetration,
        ),
        (
            "contact rolling (info)",
            v.max_contact_rolling.value,
            "m",
            &v.max_contact_rolling,
        ),
        (
            "contact sliding (spheres)",
            v.max_contact_sliding.value,
            "m",
            &v.max_contact_sliding,
        ),
        (
            "contact spin (info)",
            v.max_contact_spin.value,
            "rad",
            &v.max_contact_spin,
        ),
        (
            "contact off its surface",
            v.max_off_surface.value,
            "m",
            &v.max_off_surface,
        ),
        (
            "capsule self-overlap (info)",
            v.max_capsule_self_overlap.value.max(0.0),
            "m",
            &v.max_capsule_self_overlap,
        ),
        (
            "min clearance (free links)",
            v.min_clearance.value,
            "m",
            &v.min_clearance,
        ),
    ];
    for (name, value, unit, e) in rows {
        let _ = writeln!(
            t,
            "  {name:<30} {value:>10.4} {unit:<5} at {:>7.2} s  {}",
            e.time, e.what
        );
    }
    for f in &v.failures {
        let _ = writeln!(t, "  failed: {f}");
    }
    if let Some(sim) = &s.simulation {
        let _ = writeln!(
            t,
            "simulation (rapier, 1 kHz, {:.1} s): {} — {}; {} contact losses, {} unplanned contacts, worst tracking RMS {:.3} rad, {:.1}× real time",
            st.simulation / 1e3,
            if sim.success { "success" } else { "FAILED" },
            sim.outcome,
            sim.contact_losses,
            sim.unplanned_contacts,
            sim.tracking_rms_max,
            sim.real_time_factor
        );
    }
    t
}
