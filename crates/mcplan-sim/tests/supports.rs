//! A planted support holds its place while the force on it is inside the friction cone.
//!
//! The climb's hands, elbows and knees are the rounded ends of capsules on the box, and the
//! bodies carrying them turn while they are planted (a forearm pivots on its hand ball as
//! the body moves over it). Here a strut (a capsule whose lower end sphere rests on a box) is
//! the robot's root body and is tilted slowly about its planted ball by a horizontal push at
//! its centre of mass, always a small fraction of the friction limit. Without slip the ball
//! only rolls, so the material point of the ball at the contact stays where it is.

use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::{Data, GRAVITY, forward_kinematics};
use mcplan_robot::{Robot, RobotProfile};
use mcplan_scene::Scene;
use mcplan_sim::rapier::RapierEngine;
use mcplan_sim::{Engine, EngineContact, JointCommand, SimulationSettings};
use nalgebra::{DVector, Point3, Quaternion, Rotation3, UnitQuaternion, Vector2};

/// Radius of the strut's capsule, so of its ball end (m).
const RADIUS: f64 = 0.03;
/// Height of the strut's centre of mass above its ball centre, along its axis (m).
const COM_HEIGHT: f64 = 0.15;
/// Scene friction coefficient.
const MU: f64 = 0.8;

/// The strut: its root link's frame is at the centre of the ball end (as a link frame sits
/// at a joint, away from the link's centre of mass), the capsule runs 0.3 m up its z axis,
/// and a light tip on a revolute joint at the top gives the multibody its one joint.
fn strut() -> Robot {
    let urdf = format!(
        r#"<robot name="strut">
  <link name="strut">
    <inertial><origin xyz="0 0 {COM_HEIGHT}"/><mass value="2.0"/>
      <inertia ixx="0.016" iyy="0.016" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.15"/><geometry><cylinder radius="{RADIUS}" length="0.3"/></geometry></collision>
  </link>
  <link name="tip">
    <inertial><origin xyz="0 0 0"/><mass value="0.05"/>
      <inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="tip_joint" type="revolute">
    <parent link="strut"/><child link="tip"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="10"/>
  </joint>
</robot>"#
    );
    let profile = r#"
name = "strut"
urdf = "strut.urdf"
collision = "capsules"
base_frame = "strut"
contacts = []
chains = []
[landmarks]
sole = "strut"
knee = "strut"
hip = "strut"
shoulder = "tip"
[home.joints]
"#;
    Robot::new(RobotProfile::from_toml(profile).unwrap(), &urdf, None).unwrap()
}

/// A 0.2 m box, its top centre at (0.5, 0, 0.2), well clear of the scene start.
fn scene() -> Scene {
    Scene::from_toml(&format!(
        "[ground]\nheight = 0.0\nfriction = {MU}\n\
         [[obstacle]]\nname = \"box\"\ncenter = [0.5, 0.0, 0.1]\nsize = [0.4, 0.4, 0.2]\nyaw = 0.0\nfriction = {MU}\n\
         [start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n"
    ))
    .unwrap()
}

fn base_pose(q: &DVector<f64>) -> Iso3 {
    let quat = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
    mcplan_model::math::iso_from_quat(Vec3::new(q[0], q[1], q[2]), &quat)
}

/// The strut, its ball on the box top, is tilted about its ball from `from` to `to` rad (about
/// the world y axis) over `duration` s by a horizontal push at its centre of mass: the push
/// that balances gravity's moment about the contact plus a PD on the strut's axis toward a
/// smoothstep. Returns (net slip of the ball's material contact point, summed step by step
/// (m), the length of its path (m), final tilt (rad), largest ratio of the push to the normal
/// force the contact carried).
fn tilt_on_planted_ball(from: f64, to: f64, duration: f64) -> (Vector2<f64>, f64, f64, f64) {
    let robot = strut();
    let model = &robot.model;
    let top = 0.2;
    let mut q = mcplan_model::configuration::neutral(model);
    let pose = Iso3::from_parts(
        Vec3::new(0.5, 0.0, top + RADIUS).into(),
        Rotation3::from_axis_angle(&Vec3::y_axis(), from),
    );
    mcplan_model::configuration::set_base_pose(model, &mut q, &pose);
    let settings = SimulationSettings::default();
    let mut engine = RapierEngine::new(&robot, &scene(), &q, &settings).unwrap();
    let dt = engine.timestep();
    let mut data = Data::new(model);
    let weight = model.mass() * GRAVITY;
    // Tilt dynamics about the ball: inertia ≈ m h² + I, the push acts at lever h; a PD of
    // ~3 Hz, critically damped.
    let inertia = 2.0 * COM_HEIGHT * COM_HEIGHT + 0.016;
    let omega = 2.0 * std::f64::consts::PI * 3.0;
    let (kp, kd) = (inertia * omega * omega / COM_HEIGHT, 2.0 * inertia * omega / COM_HEIGHT);
    let hold_tip = [JointCommand {
        stiffness: 5.0,
        damping: 0.5,
        target: 0.0,
        torque: 0.0,
    }];
    let mut v = vec![0.0; model.joints.len()];
    let mut contacts: Vec<EngineContact> = Vec::new();
    let mut slip = Vector2::zeros();
    let mut path = 0.0;
    let mut worst_ratio: f64 = 0.0;
    let mut axis_before: Option<Vec3> = None;
    let settle = 0.5;
    let steps = ((settle + duration) / dt).round() as usize;
    for k in 0..steps {
        let t = k as f64 * dt;
        engine.read_state(&mut q, &mut v);
        let world_from_strut = base_pose(&q);
        let centre = world_from_strut.translation.vector;
        let axis = world_from_strut.rotation * Vec3::z();
        let axis_rate = axis_before.map_or(Vec3::zeros(), |a| (axis - a) / dt);
        axis_before = Some(axis);
        let s = ((t - settle) / duration).clamp(0.0, 1.0);
        let angle = from + (to - from) * s * s * (3.0 - 2.0 * s);
        let reference = Vec3::new(angle.sin(), 0.0, angle.cos());
        let contact = centre - Vec3::z() * RADIUS;
        let com = forward_kinematics(model, &mut data, &q).unwrap().com();
        // Moments about the contact: a horizontal force F at height h cancels gravity's
        // when h F = −M g (com − contact)_xy.
        let balance = -(com - contact).xy() * weight / (com.z - contact.z);
        let push = balance + (reference - axis).xy() * kp - axis_rate.xy() * kd;
        engine.set_commands(&hold_tip);
        engine.apply_force(mcplan_model::BodyId(0), Vec3::new(push.x, push.y, 0.0));
        // The material point of the ball now at the contact, in the strut's frame.
        let material = world_from_strut.inverse() * Point3::from(contact);
        engine.step().unwrap();
        engine.read_state(&mut q, &mut v);
        let moved = (base_pose(&q) * material).coords - contact;
        contacts.clear();
        engine.contacts(&mut contacts);
        let normal: f64 = contacts
            .iter()
            .filter(|c| c.solid == mcplan_sim::Solid::Obstacle(0))
            .map(|c| c.normal_force)
            .sum();
        if t >= settle {
            assert!(
                normal > 0.5 * weight,
                "the ball left the box at {t:.3} s (normal force {normal:.2} N)"
            );
            slip += moved.xy();
            path += moved.xy().norm();
            worst_ratio = worst_ratio.max(push.norm() / normal);
        }
    }
    let axis = base_pose(&q).rotation * Vec3::z();
    (slip, path, axis.x.atan2(axis.z), worst_ratio)
}

/// Tilting the strut by 0.2 rad about its planted ball over 10 s, with the push never more
/// than half the friction limit, slides its contact point less than a millimetre.
///
/// Measured before the fix: 36 mm of slip, and the contact briefly lost. With each of the two
/// causes alone: 29 mm from the root's frame off its centre of mass (rapier moved the robot by
/// ω × (c − o) more than it solved for), 34 mm from contact recycling (friction spent pulling
/// the centre of mass back to where the pair's contacts were last computed). After: 0.004 mm.
#[test]
fn a_ball_support_holds_its_place_while_the_body_turns_on_it() {
    let (from, to) = (0.1, 0.3);
    let (slip, path, tilt, ratio) = tilt_on_planted_ball(from, to, 10.0);
    eprintln!(
        "slip [{:.3} {:.3}] mm (path {:.3} mm), final tilt {tilt:.4} rad, push/normal ≤ {ratio:.3}",
        slip.x * 1e3,
        slip.y * 1e3,
        path * 1e3
    );
    assert!((tilt - to).abs() < 0.01, "the strut did not turn: tilt {tilt}");
    assert!(ratio < 0.5 * MU, "the load is not well inside the cone: {ratio}");
    assert!(path < 1e-3, "the planted ball slid {:.2} mm", path * 1e3);
}
