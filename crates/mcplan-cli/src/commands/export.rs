//! `mcplan export`: a plan folder's motion for the tools people use.
//!
//! `--mjcf DIR` writes `DIR/climb.xml`, the scene and the robot as MuJoCo MJCF (the simulation's
//! collision shapes, the URDF's masses and inertias, the controllers' joint damping), with
//! each stable key-frame of `keyframes.json` as a `<key>` (named `state<N>`, timed at its
//! waypoint of the motion), and `DIR/trajectory_qpos.csv`, the planned motion at `--rate` in
//! MuJoCo's qpos order: `time`, `root_x, root_y, root_z, root_qw, root_qx, root_qy, root_qz`,
//! then every joint under its name in model order. `python -m mujoco.viewer --mjcf
//! DIR/climb.xml` opens it.
//!
//! `--ros2 FILE` writes the joint trajectory as a `trajectory_msgs/msg/JointTrajectory` YAML
//! message (one point per waypoint, at rest: `mcplan_trajectory`'s ROS 2 writer).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, bail};
use mcplan_plan::KeyFrameStatus;
use mcplan_robot::ModelConfiguration;
use mcplan_sim::{MjcfKey, SimulationSettings, mjcf_document, mjcf_qpos, mjcf_qpos_names};
use mcplan_trajectory::WaypointKind;

use super::report::PlanFolder;

/// What `mcplan export` was asked.
pub struct Options<'a> {
    /// The plan folder.
    pub plan: &'a Path,
    /// Where to write the MJCF and its trajectory.
    pub mjcf: Option<&'a Path>,
    /// Where to write the ROS 2 message.
    pub ros2: Option<&'a Path>,
    /// Rate of `trajectory_qpos.csv` (Hz).
    pub rate: f64,
}

/// The stable key-frames as MJCF keys, at the time the motion reaches each; without
/// `keyframes.json`, the motion's own key-frame waypoints.
fn keys(folder: &PlanFolder) -> Result<Vec<MjcfKey>> {
    let motion = &folder.motion;
    let knot_of = |state: usize| {
        motion
            .labels
            .iter()
            .zip(&motion.trajectory.knots)
            .find(|(l, _)| l.kind == WaypointKind::KeyFrame && l.state == state)
            .map(|(_, &t)| t)
    };
    let model = &folder.robot.model;
    match &folder.keyframes {
        Some(k) => k
            .states
            .iter()
            .filter(|s| s.status == KeyFrameStatus::Stable)
            .map(|s| {
                let q = s
                    .configuration
                    .to_q(model)
                    .with_context(|| format!("keyframes.json: state {}", s.index))?;
                Ok(MjcfKey {
                    name: format!("state{}", s.index),
                    time: knot_of(s.index).unwrap_or(0.0),
                    q,
                })
            })
            .collect(),
        None => {
            let marks: Vec<(usize, f64)> = motion
                .labels
                .iter()
                .zip(&motion.trajectory.knots)
                .filter(|(l, _)| l.kind == WaypointKind::KeyFrame)
                .map(|(l, &t)| (l.state, t))
                .collect();
            let times: Vec<f64> = marks.iter().map(|m| m.1).collect();
            let q = mcplan_sim::planned_configurations(&folder.robot, motion, &times)?;
            Ok(marks
                .iter()
                .zip(q)
                .map(|(&(state, time), q)| MjcfKey {
                    name: format!("state{state}"),
                    time,
                    q,
                })
                .collect())
        }
    }
}

/// `trajectory_qpos.csv`: the planned motion at `rate` in MuJoCo's qpos order.
fn qpos_csv(folder: &PlanFolder, rate: f64) -> Result<String> {
    let model = &folder.robot.model;
    let duration = folder.motion.duration;
    let n = (duration * rate).floor() as usize;
    let mut times: Vec<f64> = (0..=n).map(|k| k as f64 / rate).collect();
    if times.last().is_some_and(|&t| duration - t > 1e-9) {
        times.push(duration);
    }
    let q = mcplan_sim::planned_configurations(&folder.robot, &folder.motion, &times)?;
    let mut csv = format!("time,{}\n", mjcf_qpos_names(model).join(","));
    for (t, q) in times.iter().zip(&q) {
        let row: Vec<String> = mjcf_qpos(model, q).iter().map(f64::to_string).collect();
        let _ = writeln!(csv, "{t},{}", row.join(","));
    }
    Ok(csv)
}

/// Runs the export and says what it wrote.
pub fn run(o: &Options) -> Result<String> {
    if o.mjcf.is_none() && o.ros2.is_none() {
        bail!("nothing to export: give --mjcf DIR and/or --ros2 FILE");
    }
    if !(o.rate.is_finite() && o.rate > 0.0 && o.rate <= 10_000.0) {
        bail!("--rate must be a positive number of Hz up to 10000, not {}", o.rate);
    }
    let folder = PlanFolder::read(o.plan, None)?;
    // Everything is made before anything is written.
    let mut files: Vec<(std::path::PathBuf, String)> = Vec::new();
    if let Some(dir) = o.mjcf {
        let q0 = mcplan_sim::initial_configuration(&folder.robot, &folder.motion)?;
        let xml = mjcf_document(
            &folder.robot,
            &folder.scene,
            &q0,
            &SimulationSettings::default(),
            &keys(&folder)?,
        )?;
        files.push((dir.join("climb.xml"), xml));
        files.push((dir.join("trajectory_qpos.csv"), qpos_csv(&folder, o.rate)?));
    }
    if let Some(path) = o.ros2 {
        files.push((
            path.to_path_buf(),
            folder.motion.trajectory.ros2_joint_trajectory_yaml(),
        ));
    }
    let mut text = String::new();
    for (path, body) in &files {
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
        }
        std::fs::write(path, body).with_context(|| format!("cannot write {}", path.display()))?;
        let _ = writeln!(text, "wrote {}", path.display());
    }
    Ok(text)
}
