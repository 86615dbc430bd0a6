//! Motions built by hand for the simulator tests and benches: holding a posture, and a
//! crouch-and-return, both standing on the ground with both feet.

#![allow(dead_code)]

use mcplan_model::{Data, forward_kinematics};
use mcplan_robot::Robot;
use mcplan_trajectory::{
    BasePlacement, Motion, NamedConfiguration, SupportInterval, Trajectory, TrajectorySettings, WaypointKind,
    WaypointLabel,
};
use nalgebra::DVector;

/// `q` with its base lowered or raised so the left sole rests at z = 0.
pub fn on_ground(robot: &Robot, q: &DVector<f64>) -> DVector<f64> {
    let mut data = Data::new(&robot.model);
    let sole = robot.model.frame_id("l_sole").unwrap();
    let z = forward_kinematics(&robot.model, &mut data, q)
        .unwrap()
        .world_from_frame(sole)
        .translation
        .z;
    let mut q = q.clone();
    q[2] -= z;
    q
}

fn base_of(q: &DVector<f64>) -> BasePlacement {
    BasePlacement {
        position: [q[0], q[1], q[2]],
        quaternion_xyzw: [q[3], q[4], q[5], q[6]],
    }
}

/// A motion through `postures` (full configurations on the ground) at `max_velocity`,
/// with both feet planned on the ground throughout.
pub fn motion_through(robot: &Robot, postures: &[DVector<f64>], max_velocity: f64, min_segment: f64) -> Motion {
    let model = &robot.model;
    let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let waypoints: Vec<Vec<f64>> = postures
        .iter()
        .map(|q| q.as_slice()[model.base_nq()..].to_vec())
        .collect();
    let settings = TrajectorySettings {
        max_velocity,
        min_segment_duration: min_segment,
    };
    let trajectory = Trajectory::through(names.clone(), waypoints, &settings).unwrap();
    let duration = trajectory.duration();
    let q0 = &postures[0];
    let phases = ["LFoot", "RFoot"]
        .iter()
        .map(|c| ground_phase(c, 0.0, duration))
        .collect();
    Motion {
        schema_version: Default::default(),
        robot: robot.profile.name.clone(),
        duration,
        initial_configuration: NamedConfiguration {
            base: base_of(q0),
            joints: names
                .iter()
                .cloned()
                .zip(q0.as_slice()[model.base_nq()..].iter().copied())
                .collect(),
        },
        base: postures.iter().map(base_of).collect(),
        labels: postures
            .iter()
            .map(|_| WaypointLabel {
                kind: WaypointKind::KeyFrame,
                state: 0,
            })
            .collect(),
        contact_phases: phases,
        trajectory,
    }
}

/// A support of `contact` on the ground over `[start, end]` (s).
pub fn ground_phase(contact: &str, start: f64, end: f64) -> SupportInterval {
    SupportInterval {
        contact: contact.into(),
        surface: "ground".into(),
        start,
        end,
        position: [0.0, 0.0, 0.0],
    }
}

/// Flat ground at z = 0.
pub fn flat_ground() -> mcplan_scene::Scene {
    mcplan_scene::Scene::from_toml("[ground]\nheight = 0.0\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n")
        .unwrap()
}

/// The home posture held for `seconds`.
pub fn hold_home(robot: &Robot, seconds: f64) -> Motion {
    let q = on_ground(robot, &robot.home);
    motion_through(robot, &[q.clone(), q], 0.05, seconds)
}

/// Home → knees at `knee` rad with hips and ankles keeping the feet flat and the trunk
/// upright (hip = ankle = −knee/2) → home, at `max_velocity`.
pub fn crouch(robot: &Robot, knee: f64, max_velocity: f64) -> Motion {
    let model = &robot.model;
    let mut low = robot.home.clone();
    for side in ["L", "R"] {
        low[model.q_index(model.joint_id(&format!("{side}KneeSag")).unwrap())] = knee;
        low[model.q_index(model.joint_id(&format!("{side}HipSag")).unwrap())] = -knee / 2.0;
        low[model.q_index(model.joint_id(&format!("{side}AnkSag")).unwrap())] = -knee / 2.0;
    }
    let home = on_ground(robot, &robot.home);
    let low = on_ground(robot, &low);
    motion_through(robot, &[home.clone(), low, home], max_velocity, 0.01)
}

/// COMAN on the ground with its left elbow bent square (forearm forward, upper arm down).
/// Returns the configuration, the upper arm's body, the lowest heights of its capsule and of
/// its mesh (m), and the horizontal place under the capsule's lowest point.
pub fn upper_arm_down(robot: &Robot) -> (DVector<f64>, mcplan_model::BodyId, [f64; 2], [f64; 2]) {
    use mcplan_model::shape::Geometry;
    let model = &robot.model;
    let mut q = robot.home.clone();
    q[model.q_index(model.joint_id("LElbj").unwrap())] = -std::f64::consts::FRAC_PI_2;
    let q = on_ground(robot, &q);
    let arm = model.frame(model.frame_id("LShy").unwrap()).body;
    let mut data = Data::new(model);
    let kin = forward_kinematics(model, &mut data, &q).unwrap();
    let world_from_body = kin.world_from_body(arm);
    let mut capsule = (f64::INFINITY, nalgebra::Vector3::zeros());
    for s in &model.bodies[arm.0].collisions {
        if let Geometry::Capsule { radius, half_length } = s.geometry {
            for end in [-half_length, half_length] {
                let p = world_from_body * s.body_from_shape * nalgebra::Point3::new(0.0, 0.0, end);
                if p.z - radius < capsule.0 {
                    capsule = (p.z - radius, p.coords);
                }
            }
        }
    }
    let exact = robot.exact_collisions.as_ref().expect("COMAN has its meshes");
    let mut mesh = f64::INFINITY;
    for s in &exact[arm.0] {
        if let Geometry::Mesh { vertices, .. } = &s.geometry {
            for v in vertices {
                mesh = mesh.min((world_from_body * s.body_from_shape * nalgebra::Point3::from(*v)).z);
            }
        }
    }
    (q, arm, [capsule.0, mesh], [capsule.1.x, capsule.1.y])
}

/// A box on the ground with its top at `top`, reaching back from 5 mm in front of `under`
/// (the forearm of [`upper_arm_down`] starts 2 cm further forward).
pub fn box_behind(under: [f64; 2], top: f64) -> mcplan_scene::Scene {
    let (x, y) = (under[0] + 0.005 - 0.05, under[1]);
    mcplan_scene::Scene::from_toml(&format!(
        "[ground]\nheight = 0.0\nfriction = 0.8\n\
         [[obstacle]]\nname = \"box\"\ncenter = [{x}, {y}, {}]\nsize = [0.1, 0.06, {top}]\nyaw = 0.0\nfriction = 0.8\n\
         [start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n",
        0.5 * top
    ))
    .unwrap()
}

/// Whether `body` touches the scene's first obstacle after one step of `engine`.
pub fn touches_obstacle_after_a_step(engine: &mut dyn mcplan_sim::Engine, body: mcplan_model::BodyId) -> bool {
    engine.step().unwrap();
    let mut contacts = Vec::new();
    engine.contacts(&mut contacts);
    contacts
        .iter()
        .any(|c| c.body == body && c.solid == mcplan_sim::Solid::Obstacle(0))
}
