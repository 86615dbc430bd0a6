//! One module per verb; each returns the text to print.

mod climb;
mod detect;
mod export;
mod folder;
mod ik;
mod kinematics;
mod plan;
pub(crate) mod report;
mod robot;
mod simulate;
mod sweep;
mod tables;

use anyhow::Result;
use std::fmt;

use crate::args::{Cli, Command, PlanCommand, RobotCommand};

/// A command that failed after it had something to show: `output` goes to stdout before the
/// one-line error on stderr (the key-frame table of a climb whose motion cannot be planned:
/// which states were skipped is what one needs to mend the demonstration).
#[derive(Debug)]
pub struct Partial {
    /// Printed on stdout.
    pub output: String,
    /// The failure.
    pub error: anyhow::Error,
}

impl fmt::Display for Partial {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:#}", self.error)
    }
}

impl std::error::Error for Partial {}

/// Runs a parsed command line and returns what to print on stdout.
pub fn run(cli: &Cli) -> Result<String> {
    match &cli.command {
        Command::Robot {
            command: RobotCommand::Info { robot, json },
        } => robot::info(robot, *json),
        Command::Kinematics { robot, config, frames } => kinematics::run(robot, config, frames),
        Command::Plan { stage } => plan_stage(stage),
        Command::Ik { problem, trace } => ik::run(problem, *trace),
        Command::Report { dir } => report::run(dir),
        Command::Export { plan, mjcf, ros2, rate } => export::run(&export::Options {
            plan,
            mjcf: mjcf.as_deref(),
            ros2: ros2.as_deref(),
            rate: *rate,
        }),
        Command::Sweep {
            robot,
            scene,
            demo,
            heights,
            box_offsets,
            frictions,
            start_offsets,
            plan_settings,
            sim_settings,
            jobs,
            out,
        } => sweep::run(&sweep::Options {
            robot,
            scene,
            demo: demo.as_deref(),
            heights,
            box_offsets,
            frictions,
            start_offsets,
            plan_settings: plan_settings.as_deref(),
            sim_settings: sim_settings.as_deref(),
            jobs: *jobs,
            out: out.as_deref(),
        }),
        Command::Detect {
            mocap,
            mapping,
            scene,
            out,
        } => detect::run(&detect::Options {
            mocap,
            mapping,
            scene: scene.as_deref(),
            out: out.as_deref(),
        }),
        Command::Simulate {
            plan,
            engine,
            scene,
            out,
            settings,
        } => simulate::run(&simulate::Options {
            plan,
            engine,
            scene: scene.as_deref(),
            out: out.as_deref(),
            settings: settings.as_deref(),
        }),
        Command::Climb {
            robot,
            scene,
            demo,
            mapping,
            method,
            stop,
            max_iterations,
            out,
            rate,
            max_velocity,
            fixed_supports,
            no_simulate,
            sim_settings,
            plan_settings,
            json,
        } => climb::run(&climb::Options {
            sim_settings: sim_settings.as_deref(),
            plan_settings: plan_settings.as_deref(),
            rate: *rate,
            max_velocity: *max_velocity,
            fixed_supports: *fixed_supports,
            simulate: !*no_simulate,
            robot,
            scene,
            demo: demo.as_deref(),
            mapping: mapping.as_deref(),
            method: *method,
            stop: *stop,
            max_iterations: *max_iterations,
            out: out.as_deref(),
            json: *json,
        }),
    }
}

fn plan_stage(stage: &PlanCommand) -> Result<String> {
    match stage {
        PlanCommand::Keyframes {
            robot,
            scene,
            demo,
            mapping,
            plan_settings,
            out,
            json,
        } => plan::keyframes(&plan::KeyFramesOptions {
            robot,
            scene,
            demo: demo.as_deref(),
            mapping: mapping.as_deref(),
            plan_settings: plan_settings.as_deref(),
            out,
            json: *json,
        }),
        PlanCommand::Motion { stage, rate } => plan::motion(&stage_options(stage, *rate)),
        PlanCommand::Validate { stage } => plan::validation(&stage_options(stage, 100.0)),
    }
}

fn stage_options(a: &crate::args::StageArgs, rate: f64) -> plan::StageOptions<'_> {
    plan::StageOptions {
        plan: &a.plan,
        scene: a.scene.as_deref(),
        plan_settings: a.plan_settings.as_deref(),
        out: a.out.as_deref(),
        rate,
        json: a.json,
    }
}
