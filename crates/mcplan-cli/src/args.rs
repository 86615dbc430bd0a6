//! Command-line arguments (DESIGN.md §4 is the contract).

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Multi-contact motion planning for humanoid robots from human demonstrations.
#[derive(Debug, Parser)]
#[command(name = "mcplan", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// The main job: plan the climb (key-frames, transitions, collision-free motion, trajectory,
    /// validation) on the embedded
    /// defaults (COMAN-23, the thesis's 0.275 m box, the shipped demonstration) and print a
    /// summary table; writes the plan folder with --out.
    Climb {
        /// A built-in robot (coman, coman29) or a profile path.
        #[arg(long, default_value = "coman")]
        robot: String,
        /// A built-in scene (thesis_simulation, experiment_025, experiment_031) or a scene TOML.
        #[arg(long, default_value = "thesis_simulation")]
        scene: String,
        /// A contact sequence (TOML or JSON), or with --mapping a motion-capture recording;
        /// default: the shipped demonstration.
        #[arg(long)]
        demo: Option<PathBuf>,
        /// The --demo file is a recording (C3D, BVH, TRC, Motive CSV, CSV, DeepMimic): detect its
        /// contacts with this mapping (a shipped name or a TOML path) on the scene's surfaces,
        /// scaled to the robot by the leg-length ratio.
        #[arg(long, requires = "demo")]
        mapping: Option<String>,
        /// Contact optimisation: the thesis's gradient descent (default: as good here and faster) or L-BFGS.
        #[arg(long, value_enum, default_value = "gd")]
        method: MethodArg,
        /// When a state's contact optimisation stops (besides --max-iterations).
        #[arg(long, value_enum, default_value = "gradient-norm")]
        stop: StopArg,
        /// Iteration limit of each state's contact optimisation.
        #[arg(long, default_value_t = mcplan_plan::KeyFrameSettings::default().max_iterations)]
        max_iterations: usize,
        /// Write the plan folder here (contact_sequence.json, keyframes.json, transitions.json,
        /// motion.json, trajectory.csv, summary.json).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Sampling rate of trajectory.csv (Hz); the spline in motion.json is exact at any rate.
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
        /// Largest joint velocity of the trajectory (rad/s).
        #[arg(long, default_value_t = mcplan_trajectory::TrajectorySettings::default().max_velocity)]
        max_velocity: f64,
        /// Hold knees and elbows at fixed centres as their links tilt (which slides them over
        /// their surfaces, and the validation's slip check refuses it) instead of rolling
        /// them (the default).
        #[arg(long)]
        fixed_supports: bool,
        /// Stop after planning: do not execute the motion in the simulator.
        #[arg(long)]
        no_simulate: bool,
        /// Simulation settings (JSON, as `simulate --settings`; keys left out keep their
        /// defaults), e.g. {"contact_seeking_speed": 0} for the thesis controllers alone.
        #[arg(long, conflicts_with = "no_simulate")]
        sim_settings: Option<PathBuf>,
        /// Planner settings (JSON; keys left out keep their defaults, the thesis's, and the
        /// validation's velocity limit follows the trajectory's unless given):
        /// {"keyframes": {...}, "motion": {..., "arc": {...}, "trajectory": {...}},
        /// "validation": {...}}, e.g. {"motion": {"arc": {"safety_height": 0.08}}}. Replaces
        /// --method, --stop, --max-iterations, --max-velocity and --fixed-supports.
        #[arg(
            long,
            conflicts_with_all = ["method", "stop", "max_iterations", "max_velocity", "fixed_supports"]
        )]
        plan_settings: Option<PathBuf>,
        /// Print the summary as JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Execute a plan folder's motion.json in the physics simulator with the thesis's
    /// controllers; writes simulation.json, simulation.svg, simulation_trajectory.csv and
    /// simulation_forces.csv and prints a summary.
    /// One planning stage at a time, from the previous stage's artifact in a plan folder
    /// (e.g. the motion from an edited keyframes.json).
    Plan {
        #[command(subcommand)]
        stage: PlanCommand,
    },
    Simulate {
        /// The plan folder (holds motion.json; its scene.toml, if any, is the scene).
        #[arg(long)]
        plan: PathBuf,
        /// Physics engine: rapier, or mujoco in a build with the `mujoco` feature.
        #[arg(long, default_value = "rapier")]
        engine: String,
        /// Scene when the plan folder has no scene.toml: a built-in name or a TOML path
        /// (default: thesis_simulation).
        #[arg(long)]
        scene: Option<String>,
        /// Where to write the results (default: the plan folder).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Simulation settings (JSON; keys left out keep their defaults), e.g.
        /// {"gravity_compensation": "off"} or {"pushes": [...]}.
        #[arg(long)]
        settings: Option<PathBuf>,
    },
    /// Plan at several box heights and execute each plan under perturbations (the box higher
    /// or lower than planned, another friction, the robot started off), in parallel; prints a
    /// success table and writes it as CSV with --out.
    Sweep {
        /// A built-in robot (coman, coman29) or a profile path.
        #[arg(long, default_value = "coman")]
        robot: String,
        /// A built-in scene or a scene TOML (its first obstacle is the box).
        #[arg(long, default_value = "thesis_simulation")]
        scene: String,
        /// A contact sequence (TOML or JSON); default: the shipped demonstration.
        #[arg(long)]
        demo: Option<PathBuf>,
        /// Planned box heights (m), comma-separated; default: the scene's.
        #[arg(long, value_delimiter = ',')]
        heights: Vec<f64>,
        /// Executed minus planned box height (m), comma-separated (the flag alone: none).
        #[arg(long, value_delimiter = ',', num_args = 0.., allow_negative_numbers = true, default_values_t = [-0.03, 0.03])]
        box_offsets: Vec<f64>,
        /// Executed friction coefficients of the ground and the box, comma-separated (the flag
        /// alone: none).
        #[arg(long, value_delimiter = ',', num_args = 0.., default_values_t = [0.5])]
        frictions: Vec<f64>,
        /// Executed start offsets (m; positive: nearer the box), comma-separated (the flag
        /// alone: none).
        #[arg(long, value_delimiter = ',', num_args = 0.., allow_negative_numbers = true, default_values_t = [-0.05, 0.05])]
        start_offsets: Vec<f64>,
        /// Planner settings (JSON, as `climb --plan-settings`; keys left out keep their
        /// defaults) for every plan of the sweep.
        #[arg(long)]
        plan_settings: Option<PathBuf>,
        /// Simulation settings (JSON, as `simulate --settings`; keys left out keep their
        /// defaults) for every case of the sweep.
        #[arg(long)]
        sim_settings: Option<PathBuf>,
        /// Worker threads (0: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// Write the table as CSV here.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Rebuild a plan folder's report.html: the self-contained page (no network) that plays the
    /// planned and, when present, the simulated motion in 3-D with the thesis's plots.
    Report {
        /// The plan folder (motion.json required; keyframes.json, transitions.json,
        /// summary.json, scene.toml and the simulation's files used when present).
        dir: PathBuf,
    },
    /// Export a plan folder's motion for other tools: a MuJoCo model with the key-frames as
    /// `<key>`s and the trajectory in qpos order (--mjcf), a ROS 2 JointTrajectory (--ros2).
    Export {
        /// The plan folder (holds motion.json; keyframes.json and scene.toml when present).
        #[arg(long, default_value = ".")]
        plan: PathBuf,
        /// Write climb.xml (MJCF: scene, robot, key-frames) and trajectory_qpos.csv here.
        #[arg(long)]
        mjcf: Option<PathBuf>,
        /// Write the trajectory as a trajectory_msgs/msg/JointTrajectory YAML file here.
        #[arg(long)]
        ros2: Option<PathBuf>,
        /// Sampling rate of trajectory_qpos.csv (Hz).
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
    },
    /// Facts about a robot: DOF, mass, heights, contact points, chains and their reach.
    Robot {
        #[command(subcommand)]
        command: RobotCommand,
    },
    /// Forward kinematics of a configuration: frame placements, Jacobians, CoM (JSON).
    Kinematics {
        /// A built-in robot (coman, coman29) or a path to a robot profile (TOML).
        #[arg(long)]
        robot: String,
        /// Configuration file (JSON): {"base": {"position", "quaternion_xyzw"}, "joints": {...}}.
        #[arg(long)]
        config: PathBuf,
        /// Comma-separated frames: profile contact points or URDF links (`urdf:NAME` forces
        /// the link). Default: every contact point.
        #[arg(long, value_delimiter = ',')]
        frames: Vec<String>,
    },
    /// Whole-body inverse kinematics of one or more problem files (DESIGN.md §3): one JSON
    /// result per problem, one per line, in order.
    Ik {
        /// Problem files (JSON).
        #[arg(long, num_args = 1.., required = true)]
        problem: Vec<PathBuf>,
        /// Add each problem's per-iteration record (hard and soft error, damping, step).
        #[arg(long)]
        trace: bool,
    },
    /// Detect the contact sequence of a motion-capture recording (C3D, BVH, TRC, Motive CSV,
    /// CSV, DeepMimic): print it as a table and write it with --out.
    Detect {
        /// The recording.
        #[arg(long)]
        mocap: PathBuf,
        /// A shipped mapping (cmu41_c3d, cgspeed_cmu_bvh, iclone_cc3_bvh, deepmimic_humanoid3d)
        /// or a mapping TOML path.
        #[arg(long)]
        mapping: String,
        /// A built-in scene or a scene TOML; default: surfaces inferred from rest plateaus.
        #[arg(long)]
        scene: Option<String>,
        /// Write the sequence here (.json or .toml).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// One planning stage, from the previous stage's artifact in a plan folder.
#[derive(Debug, Subcommand)]
pub enum PlanCommand {
    /// Retarget a demonstration and optimise its key-frames: writes contact_sequence.json,
    /// keyframes.json, scene.toml and timings.json into --out.
    Keyframes {
        /// A built-in robot (coman, coman29) or a profile path.
        #[arg(long, default_value = "coman")]
        robot: String,
        /// A built-in scene or a scene TOML.
        #[arg(long, default_value = "thesis_simulation")]
        scene: String,
        /// A contact sequence (TOML or JSON), or a recording with --mapping; default: the
        /// shipped demonstration.
        #[arg(long)]
        demo: Option<PathBuf>,
        /// Read --demo as a motion-capture recording with this mapping.
        #[arg(long)]
        mapping: Option<String>,
        /// Planner settings (JSON; keys left out keep the defaults).
        #[arg(long)]
        plan_settings: Option<PathBuf>,
        /// The plan folder to write.
        #[arg(long)]
        out: PathBuf,
        /// Print the key-frames as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Transitions, motion and trajectory from a folder's keyframes.json: writes
    /// transitions.json, motion.json, trajectory.csv, scene.toml and timings.json.
    Motion {
        #[command(flatten)]
        stage: StageArgs,
        /// Sampling rate of trajectory.csv (Hz).
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
    },
    /// Validate a folder's motion.json: prints the checks, writes validation.json; exits 1
    /// when a check fails.
    Validate {
        #[command(flatten)]
        stage: StageArgs,
    },
}

/// What `plan motion` and `plan validate` read and write.
#[derive(Debug, clap::Args)]
pub struct StageArgs {
    /// The plan folder (holds the previous stage's artifact; its scene.toml, if any, is the
    /// scene).
    #[arg(long)]
    pub plan: PathBuf,
    /// Scene when the plan folder has no scene.toml (default: thesis_simulation).
    #[arg(long)]
    pub scene: Option<String>,
    /// Planner settings (JSON; keys left out keep the defaults).
    #[arg(long)]
    pub plan_settings: Option<PathBuf>,
    /// Where to write (default: the plan folder).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Print the robot's description.
    Info {
        /// A built-in robot (coman, coman29) or a path to a robot profile (TOML).
        robot: String,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

/// `--method`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum MethodArg {
    /// L-BFGS (argmin).
    Lbfgs,
    /// Gradient descent with line search (thesis Algorithm 1).
    Gd,
}

/// `--stop`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum StopArg {
    /// The gradient norm falls below 1 mm.
    GradientNorm,
    /// The objective changes by less than 1e-6 between iterations.
    DeltaObjective,
}

/// The flags that take a comma-separated list of numbers.
const NUMBER_LISTS: [&str; 4] = ["--heights", "--box-offsets", "--frictions", "--start-offsets"];

/// The arguments with a number list that starts with a minus sign joined to its flag
/// (`--box-offsets -0.03,0.03` becomes `--box-offsets=-0.03,0.03`), so that every list flag
/// takes negative values as written: the parser would read `-0.03,0.03` as short flags.
pub fn negative_lists_joined(args: impl IntoIterator<Item = std::ffi::OsString>) -> Vec<std::ffi::OsString> {
    let mut out: Vec<std::ffi::OsString> = Vec::new();
    for arg in args {
        let negative_list = arg
            .to_str()
            .is_some_and(|a| a.starts_with('-') && a.split(',').all(|v| !v.is_empty() && v.parse::<f64>().is_ok()));
        match out.last_mut() {
            Some(flag) if negative_list && flag.to_str().is_some_and(|f| NUMBER_LISTS.contains(&f)) => {
                flag.push("=");
                flag.push(&arg);
            }
            _ => out.push(arg),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::negative_lists_joined;

    fn joined(args: &[&str]) -> Vec<String> {
        negative_lists_joined(args.iter().map(|a| a.into()))
            .into_iter()
            .map(|a| a.into_string().unwrap())
            .collect()
    }

    #[test]
    fn a_negative_number_list_joins_its_flag_and_nothing_else_moves() {
        assert_eq!(
            joined(&["mcplan", "sweep", "--box-offsets", "-0.03,0.03", "--heights", "-1e-2"]),
            ["mcplan", "sweep", "--box-offsets=-0.03,0.03", "--heights=-1e-2"]
        );
        let kept = [
            "mcplan",
            "sweep",
            "--frictions",
            "--start-offsets",
            "0.05",
            "--out",
            "-x",
        ];
        assert_eq!(joined(&kept), kept);
        assert_eq!(
            joined(&["mcplan", "ik", "--problem", "-1"]),
            ["mcplan", "ik", "--problem", "-1"]
        );
        assert_eq!(
            joined(&["mcplan", "sweep", "--heights", "-0.1,x"]),
            ["mcplan", "sweep", "--heights", "-0.1,x"]
        );
    }
}
