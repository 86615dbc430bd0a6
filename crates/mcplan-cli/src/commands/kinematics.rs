//! `mcplan kinematics --robot ROBOT --config C.json [--frames a,b,…]`.

use mcplan_robot::ModelConfiguration;
use std::path::Path;

use anyhow::{Result, bail};
use mcplan_model::math::quat_to_xyzw;
use mcplan_model::{Data, forward_kinematics};
use mcplan_robot::Configuration;
use nalgebra::UnitQuaternion;
use serde::Serialize;

#[derive(Serialize)]
struct Output {
    robot: String,
    /// Names of the Jacobian columns (the generalized velocity, DESIGN.md §2).
    columns: Vec<String>,
    frames: Vec<FrameOut>,
    com: [f64; 3],
    /// 3 × nv, rows x, y, z.
    com_jacobian: Vec<Vec<f64>>,
}

#[derive(Serialize)]
struct FrameOut {
    name: String,
    position: [f64; 3],
    quaternion_xyzw: [f64; 4],
    /// 6 × nv: rows linear then angular velocity, world axes, at the frame origin.
    jacobian: Vec<Vec<f64>>,
}

/// Evaluates the requested frames at a configuration and prints JSON.
pub fn run(robot_spec: &str, config: &Path, frames: &[String]) -> Result<String> {
    let robot = crate::io::load_robot(robot_spec)?;
    let configuration: Configuration = crate::io::read_json(config, "configuration")?;
    let q = configuration.to_q(&robot.model)?;
    let names: Vec<String> = if frames.is_empty() {
        robot.contacts.iter().map(|c| c.name.clone()).collect()
    } else {
        frames.to_vec()
    };
    let mut ids = Vec::with_capacity(names.len());
    for n in &names {
        let n = n.trim();
        match robot.frame_id(n) {
            Some(id) => ids.push(id),
            None => {
                let contacts: Vec<&str> = robot.contacts.iter().map(|c| c.name.as_str()).collect();
                bail!(
                    "unknown frame {n:?} (contact points: {}; or any URDF link)",
                    contacts.join(", ")
                )
            }
        }
    }
    let m = &robot.model;
    let mut data = Data::new(m);
    let kin = forward_kinematics(m, &mut data, &q)?;
    let rows = |mat: &dyn Fn(usize, usize) -> f64, r: usize| -> Vec<Vec<f64>> {
        (0..r).map(|i| (0..m.nv()).map(|j| mat(i, j)).collect()).collect()
    };
    let frames_out = names
        .iter()
        .zip(&ids)
        .map(|(name, &id)| {
            let pose = kin.world_from_frame(id);
            let jac = kin.frame_jacobian(id);
            let t = pose.translation.vector;
            FrameOut {
                name: name.trim().to_string(),
                position: [t.x, t.y, t.z],
                quaternion_xyzw: quat_to_xyzw(&UnitQuaternion::from_rotation_matrix(&pose.rotation)),
                jacobian: rows(&|i, j| jac[(i, j)], 6),
            }
        })
        .collect();
    let jc = kin.com_jacobian();
    let com = kin.com();
    let out = Output {
        robot: robot.profile.name.clone(),
        columns: m.velocity_names(),
        frames: frames_out,
        com: [com.x, com.y, com.z],
        com_jacobian: rows(&|i, j| jc[(i, j)], 3),
    };
    Ok(serde_json::to_string_pretty(&out)? + "\n")
}
