//! `mcplan climb`: the main job, demonstration to trajectory: retargeting, contact optimisation
//! into stable key-frames, transitions and collision-free motion, the velocity-limited
//! trajectory and its validation at 100 Hz. Simulation joins when its stage lands.

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use mcplan_plan::{
    ContactSequence, KeyFrameSettings, KeyFrames, Method, MotionPlan, MotionSettings, Plan, PlanFailure, PlanSettings,
    PlanStats, PlanTimings, PlanningContext, Stage, StopRule, ValidationReport, ValidationSettings, Workspace,
    plan_observed,
};
use mcplan_scene::Scene;
use mcplan_trajectory::TrajectorySettings;
use serde::Serialize;

use super::Partial;
use super::folder::{Files, Timings};
use super::tables::{Row, TableHeader, keyframe_rows, write_keyframes, write_validation};
use crate::args::{MethodArg, StopArg};

/// The shipped demonstration, compiled in so `mcplan climb` needs no files.
pub(crate) const DEFAULT_DEMO: &str = include_str!("../../../../demos/climb_box.toml");

/// The format version of `summary.json`.
type SummaryFormat = mcplan_model::math::FormatVersion<1, 0>;

#[derive(Serialize)]
struct Summary<'a> {
    schema_version: SummaryFormat,
    robot: &'a str,
    scene: String,
    demonstration: String,
    method: Method,
    states: usize,
    stable: usize,
    keyframes: Vec<Row>,
    transitions: usize,
    moves: usize,
    waypoints: usize,
    duration_s: f64,
    /// IK solves and iterations of each stage.
    stats: PlanStats,
    validation: ValidationReport,
    /// The simulated execution (absent with --no-simulate).
    simulation: Option<SimulationSummary>,
    /// What made this plan: mcplan's build, the settings, the inputs.
    provenance: Provenance,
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
}

/// What made a plan.
#[derive(Serialize)]
struct Provenance {
    /// mcplan's version and the commit it was built from.
    mcplan: Build,
    /// The planner's settings.
    settings: PlanSettings,
    /// The simulation's settings (absent with --no-simulate).
    simulation_settings: Option<mcplan_sim::SimulationSettings>,
    /// SHA-256 of each input: the robot's profile and URDF texts, the scene's TOML, the
    /// demonstration's file (and the mapping's, for a recording).
    inputs: Inputs,
}

#[derive(Serialize)]
struct Build {
    version: &'static str,
    commit: &'static str,
}

#[derive(Serialize)]
struct Inputs {
    robot: Input,
    scene: Input,
    demonstration: Input,
    #[serde(skip_serializing_if = "Option::is_none")]
    mapping: Option<Input>,
}

/// An input as named on the command line, and the hash of what was read.
#[derive(Serialize)]
struct Input {
    name: String,
    sha256: String,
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

/// The demonstration to plan from, its display name and its provenance.
pub(crate) struct Demonstration {
    pub(crate) sequence: ContactSequence,
    pub(crate) name: String,
    input: Input,
    mapping: Option<Input>,
}

/// Reads the demonstration: a recording with its mapping, a contact sequence file, or the
/// shipped one.
pub(crate) fn demonstration(
    demo: Option<&Path>,
    mapping: Option<&str>,
    robot: &mcplan_robot::Robot,
    scene: &Scene,
) -> Result<Demonstration> {
    let named = |name: String, bytes: &[u8]| Input {
        sha256: crate::io::sha256(&[bytes]),
        name,
    };
    Ok(match (demo, mapping) {
        (Some(path), Some(mapping)) => {
            let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
            let mapping_input = Input {
                name: mapping.to_string(),
                sha256: crate::io::sha256(&[crate::io::mapping_source(mapping)?.as_bytes()]),
            };
            Demonstration {
                sequence: recording_sequence(path, mapping, robot, scene)?,
                name: path.display().to_string(),
                input: named(path.display().to_string(), &bytes),
                mapping: Some(mapping_input),
            }
        }
        (Some(path), None) => {
            let text = crate::io::read_text(path)?;
            let seq = if path.extension().is_some_and(|e| e == "json") {
                ContactSequence::from_json(&text)
            } else {
                ContactSequence::from_toml(&text)
            }
            .with_context(|| format!("{}", path.display()))?;
            Demonstration {
                sequence: seq,
                name: path.display().to_string(),
                input: named(path.display().to_string(), text.as_bytes()),
                mapping: None,
            }
        }
        (None, _) => Demonstration {
            sequence: ContactSequence::from_toml(DEFAULT_DEMO)?,
            name: "demos/climb_box.toml (built in)".to_string(),
            input: named("demos/climb_box.toml (built in)".into(), DEFAULT_DEMO.as_bytes()),
            mapping: None,
        },
    })
}

/// Plans and reports; fails (non-zero exit) when too few states are stable to climb.
pub fn run(o: &Options) -> Result<String> {
    let (out, json) = (o.out, o.json);
    let run_start = Instant::now();
    // Read before planning: a bad file stops the run before anything is written.
    let sim_settings = crate::io::read_simulation_settings(o.sim_settings)?;
    let settings = plan_settings(o)?;
    let robot = crate::io::load_robot_sourced(o.robot)?;
    let scene = crate::io::load_scene_sourced(o.scene)?;
    let demo = demonstration(o.demo, o.mapping, &robot.value, &scene.value)?;
    if !(o.rate.is_finite() && o.rate > 0.0) {
        bail!("--rate must be a positive number of Hz, not {}", o.rate);
    }
    let (robot_input, scene_input) = (
        Input {
            name: o.robot.to_string(),
            sha256: robot.sha256,
        },
        Input {
            name: o.scene.to_string(),
            sha256: scene.sha256,
        },
    );
    let (robot, scene) = (robot.value, scene.value);
    let scene_label = scene.name.clone().unwrap_or_else(|| o.scene.to_string());
    let header = |keyframes_ms: f64| TableHeader {
        robot: &robot.profile.name,
        scene: &scene_label,
        demonstration: &demo.name,
        method: settings.keyframes.method,
        keyframes_ms,
    };
    let progress = stage_bar();
    let ctx = PlanningContext::new(&robot, &scene)?;
    let mut ws = Workspace::new(&robot.model);
    let planned = plan_observed(&ctx, &mut ws, &demo.sequence, &settings, &mut |stage| {
        progress.set_position(stage as u64);
        progress.set_message(match stage {
            Stage::Settings | Stage::Retarget => "retargeting the demonstration",
            Stage::KeyFrames => "optimising contacts into key-frames",
            Stage::Motion => "transitions and collision-free motion",
            Stage::Validation => "validating the trajectory at 100 Hz",
        });
    });
    let plan = match planned {
        Ok(plan) => plan,
        Err(failure) => {
            progress.finish_and_clear();
            return Err(failed(o, failure, &header));
        }
    };
    let simulation = if o.simulate {
        progress.set_position(4);
        progress.set_message(format!(
            "simulating {:.0} s at {:.0} Hz ({})",
            plan.motion.motion.duration,
            sim_settings.rate_hz,
            sim_settings.engine.name()
        ));
        let start = Instant::now();
        let report = mcplan_sim::simulate(&robot, &scene, &plan.motion.motion, &sim_settings);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        match report {
            Ok((r, t)) => Some((r, ms, t)),
            Err(e) => {
                progress.finish_and_clear();
                return Err(e.into());
            }
        }
    } else {
        None
    };
    progress.finish_and_clear();

    let provenance = Provenance {
        mcplan: BUILD,
        settings,
        simulation_settings: o.simulate.then(|| sim_settings.clone()),
        inputs: Inputs {
            robot: robot_input,
            scene: scene_input,
            demonstration: demo.input,
            mapping: demo.mapping,
        },
    };
    let summary = summarise(
        &robot.profile.name,
        scene_label.clone(),
        demo.name.clone(),
        &plan,
        simulation.as_ref().map(|(r, _, _)| r),
        provenance,
    );
    let timings = Timings {
        simulation_ms: simulation.as_ref().map(|(_, ms, _)| *ms),
        real_time_factor: simulation.as_ref().map(|(_, _, t)| t.real_time_factor),
        ..Timings::planned(run_start.elapsed().as_secs_f64() * 1e3, &plan.timings)
    };
    if let Some(dir) = out {
        write_plan(
            dir,
            &plan.sequence,
            &plan.keyframes,
            &timings,
            Some(Written {
                plan: &plan.motion,
                summary: &summary,
                rate: o.rate,
                scene: &scene,
                simulation: simulation.as_ref().map(|(r, _, _)| r),
                model: &robot.model,
            }),
        )?;
        super::report::write(dir, dir)?;
    }
    let text = if json {
        serde_json::to_string_pretty(&summary)? + "\n"
    } else {
        table(
            &summary,
            &plan.timings,
            &header(plan.timings.keyframes_ms),
            &sim_settings,
            &timings,
        )
    };
    Ok(text)
}

/// mcplan's version and commit.
const BUILD: Build = Build {
    version: env!("CARGO_PKG_VERSION"),
    commit: env!("MCPLAN_COMMIT"),
};

/// The error of a plan that failed: after the key-frame table (text output) when the
/// key-frames were made, since which states were skipped, and why, is what one needs to mend
/// the demonstration. Too few stable key-frames still writes them to the plan folder.
fn failed<'h>(o: &Options, failure: Box<PlanFailure>, header: &dyn Fn(f64) -> TableHeader<'h>) -> anyhow::Error {
    let Some(keyframes) = &failure.keyframes else {
        return failure.error.into();
    };
    if failure.stage == Stage::KeyFrames
        && let (Some(dir), Some(sequence)) = (o.out, &failure.sequence)
    {
        let timings = Timings::planned(failure.timings.total_ms(), &failure.timings);
        if let Err(e) = write_plan(dir, sequence, keyframes, &timings, None) {
            return e;
        }
    }
    let error = anyhow::Error::from(failure.error);
    if o.json {
        return error;
    }
    let mut output = String::new();
    let times = &failure.timings.keyframe_states_ms;
    write_keyframes(
        &mut output,
        &header(failure.timings.keyframes_ms),
        &keyframe_rows(keyframes),
        times,
    );
    Partial { output, error }.into()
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
    let robot_leg = robot
        .chains
        .iter()
        .filter(|c| c.kind == mcplan_robot::ChainKind::Leg)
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

fn write_plan(
    dir: &Path,
    sequence: &ContactSequence,
    keyframes: &KeyFrames,
    timings: &Timings,
    motion: Option<Written>,
) -> Result<()> {
    let mut files = Files::default();
    files.keyframes(sequence, keyframes)?.json("timings.json", timings)?;
    if let Some(w) = motion {
        files.motion(w.plan, w.rate, w.scene)?;
        if let Some(r) = w.simulation {
            files.text("simulation.json", r.to_json());
            files.text("simulation.svg", mcplan_sim::plot_svg(r)?);
            let mut csv = Vec::new();
            r.write_configurations_csv(w.model, &mut csv)?;
            files.text("simulation_trajectory.csv", String::from_utf8(csv)?);
            let mut forces = Vec::new();
            r.write_contact_forces_csv(&mut forces)?;
            files.text("simulation_forces.csv", String::from_utf8(forces)?);
        }
        files.json("summary.json", w.summary)?;
    }
    files.write(dir)
}

fn summarise<'a>(
    robot: &'a str,
    scene: String,
    demonstration: String,
    plan: &Plan,
    simulation: Option<&mcplan_sim::SimulationReport>,
    provenance: Provenance,
) -> Summary<'a> {
    let (k, motion) = (&plan.keyframes, &plan.motion);
    Summary {
        schema_version: SummaryFormat::CURRENT,
        robot,
        scene,
        demonstration,
        method: k.settings.method,
        states: k.states.len(),
        stable: k.stable().count(),
        transitions: motion.transitions.len(),
        moves: motion.transitions.iter().map(|t| t.moves.len()).sum(),
        waypoints: motion.motion.trajectory.waypoints.len(),
        duration_s: motion.motion.duration,
        stats: plan.stats,
        validation: plan.validation.clone(),
        simulation: simulation.map(|r| SimulationSummary {
            success: r.success,
            outcome: r.outcome.clone(),
            fell: r.fell.is_some(),
            contact_losses: r.contact_losses.len(),
            unplanned_contacts: r.unplanned_contacts.len(),
            tracking_rms_max: r.tracking_rms_max,
        }),
        keyframes: keyframe_rows(k),
        provenance,
    }
}

fn table(
    s: &Summary,
    st: &PlanTimings,
    header: &TableHeader,
    sim_settings: &mcplan_sim::SimulationSettings,
    timings: &Timings,
) -> String {
    let mut t = String::new();
    write_keyframes(&mut t, header, &s.keyframes, &st.keyframe_states_ms);
    let _ = writeln!(
        t,
        "motion: {} transitions, {} contact moves, {} postures, {:.1} s of trajectory \
         (stages: retarget {:.1} ms, key-frames {:.1} ms, motion {:.1} ms, validation {:.1} ms)",
        s.transitions,
        s.moves,
        s.waypoints,
        s.duration_s,
        st.retarget_ms,
        st.keyframes_ms,
        st.motion_ms,
        st.validation_ms
    );
    write_validation(&mut t, &s.validation);
    if let Some(sim) = &s.simulation {
        let _ = writeln!(
            t,
            "simulation ({}, {} Hz, {:.1} s): {} — {}; {} contact losses, {} unplanned contacts, worst tracking RMS {:.3} rad, {:.1}× real time",
            sim_settings.engine.name(),
            sim_settings.rate_hz,
            timings.simulation_ms.unwrap_or(0.0) / 1e3,
            if sim.success { "success" } else { "FAILED" },
            sim.outcome,
            sim.contact_losses,
            sim.unplanned_contacts,
            sim.tracking_rms_max,
            timings.real_time_factor.unwrap_or(0.0)
        );
    }
    t
}
