//! Cross-checks of the rapier model against the URDF model and against physics.

mod common;

use mcplan_model::testing::SplitMix64;
use mcplan_model::{BodyId, Data, GRAVITY, forward_kinematics};
use mcplan_scene::Scene;
use mcplan_sim::rapier::RapierEngine;
use mcplan_sim::{CollisionGeometry, Engine, GravityCompensation, JointCommand, SimulationSettings};

fn scene_with_ground_at(height: f64) -> Scene {
    Scene::from_toml(&format!(
        "[ground]\nheight = {height}\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n"
    ))
    .unwrap()
}

#[test]
fn simulated_masses_and_inertias_are_the_urdf_ones() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let engine = RapierEngine::new(
        &robot,
        &scene_with_ground_at(0.0),
        &robot.home,
        &SimulationSettings::default(),
    )
    .unwrap();
    let mut total = 0.0;
    for (b, body) in robot.model.bodies.iter().enumerate() {
        let m = engine.body_mass(BodyId(b));
        let urdf = &body.inertia;
        assert!(
            (m.mass - urdf.mass).abs() < 1e-12,
            "{}: {} vs {}",
            body.name,
            m.mass,
            urdf.mass
        );
        assert!((m.com - urdf.com).norm() < 1e-12, "{}", body.name);
        let scale = urdf.rotational.norm();
        assert!(
            (m.inertia - urdf.rotational).norm() < 1e-9 * scale.max(1e-6),
            "{}: {} vs {}",
            body.name,
            m.inertia,
            urdf.rotational
        );
        total += m.mass;
    }
    assert!((total - robot.model.mass()).abs() < 1e-9);
}

/// Rapier's link poses at a random configuration are our forward kinematics, and reading
/// the state back gives the configuration: joint axes, signs and frames agree.
#[test]
fn engine_configuration_and_link_poses_match_forward_kinematics() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let mut rng = SplitMix64::new(3);
    let mut data = Data::new(model);
    for _ in 0..5 {
        let mut q = mcplan_model::testing::random_configuration(model, &mut rng);
        q[2] += 2.0; // well above the ground
        let engine =
            RapierEngine::new(&robot, &scene_with_ground_at(-10.0), &q, &SimulationSettings::default()).unwrap();
        let mut back = q.clone();
        let mut v = vec![1.0; model.joints.len()];
        engine.read_state(&mut back, &mut v);
        // The quaternion may come back with the opposite sign.
        let sign = if back.rows(3, 4).dot(&q.rows(3, 4)) < 0.0 {
            -1.0
        } else {
            1.0
        };
        for i in 0..model.nq() {
            let (a, b) = (q[i], if (3..7).contains(&i) { sign * back[i] } else { back[i] });
            assert!((a - b).abs() < 1e-9, "q[{i}]: {a} vs {b}");
        }
        assert!(v.iter().all(|x| *x == 0.0));
        let kin = forward_kinematics(model, &mut data, &q).unwrap();
        for b in 0..model.bodies.len() {
            let ours = kin.world_from_body(BodyId(b));
            let theirs = engine.body_pose(BodyId(b));
            let dp = (ours.translation.vector - theirs.translation.vector).norm();
            let dr = (ours.rotation.matrix() - theirs.rotation.matrix()).norm();
            assert!(
                dp < 1e-9 && dr < 1e-9,
                "body {}: {dp} m, {dr} rad",
                model.bodies[b].name
            );
        }
    }
}

/// With no actuation and nothing below, the CoM falls as g t²/2 (within one step's
/// discretisation, g t dt).
#[test]
fn free_fall_follows_g_t_squared_over_two() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let settings = SimulationSettings {
        armature: 0.0,
        gravity_compensation: GravityCompensation::Off,
        ..Default::default()
    };
    let mut engine = RapierEngine::new(&robot, &scene_with_ground_at(-100.0), &robot.home, &settings).unwrap();
    let mut data = Data::new(model);
    let com0 = forward_kinematics(model, &mut data, &robot.home).unwrap().com();
    let commands = vec![JointCommand::default(); model.joints.len()];
    let mut q = robot.home.clone();
    let mut v = vec![0.0; model.joints.len()];
    for _ in 0..500 {
        engine.set_commands(&commands);
        engine.step().unwrap();
    }
    engine.read_state(&mut q, &mut v);
    let com = forward_kinematics(model, &mut data, &q).unwrap().com();
    let t = engine.time();
    let drop = com0.z - com.z;
    let expected = 0.5 * GRAVITY * t * t;
    assert!(
        (drop - expected).abs() < GRAVITY * t * engine.timestep(),
        "drop {drop} vs {expected}"
    );
    assert!((com.xy() - com0.xy()).norm() < 1e-6, "drifted sideways");
    let vz = engine.base_linear_velocity().z;
    // Rapier's link velocities lag the multibody's by at most one step.
    let tolerance = 1.01 * GRAVITY * engine.timestep();
    assert!(
        (vz + GRAVITY * t).abs() < tolerance,
        "base velocity {vz} vs {}",
        -GRAVITY * t
    );
}

/// Internal forces cannot move the centre of mass: swinging the arms in free fall turns the
/// base, and the CoM still falls straight down as g t²/2.
///
/// Measured before the root's rapier frame was put at its centre of mass: the CoM drifted
/// 2.9 mm sideways in 0.6 s, with ω_base × (c − o), the base's frame o being 5.9 cm from its
/// centre of mass c (rapier integrated the root as the motion of o but solved for the motion
/// of c). After: 0.17 mm, the integrator's second-order error (0.045 mm at half the swing).
#[test]
fn swinging_the_arms_in_free_fall_leaves_the_centre_of_mass_on_its_parabola() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let settings = SimulationSettings {
        gravity_compensation: GravityCompensation::Off,
        ..Default::default()
    };
    let mut engine = RapierEngine::new(&robot, &scene_with_ground_at(-100.0), &robot.home, &settings).unwrap();
    let mut data = Data::new(model);
    let com0 = forward_kinematics(model, &mut data, &robot.home).unwrap().com();
    let swing: Vec<usize> = ["LShSag", "RShSag", "LShLat", "WaistSag"]
        .iter()
        .map(|n| model.joint_id(n).unwrap().0)
        .collect();
    let mut commands = vec![
        JointCommand {
            stiffness: 200.0,
            damping: 20.0,
            ..Default::default()
        };
        model.joints.len()
    ];
    for (j, c) in commands.iter_mut().enumerate() {
        c.target = robot.home[model.q_index(mcplan_model::JointId(j))];
    }
    let mut q = robot.home.clone();
    let mut v = vec![0.0; model.joints.len()];
    let mut turned: f64 = 0.0;
    let base0 = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
    for k in 0..600 {
        let t = k as f64 * engine.timestep();
        for &j in &swing {
            let home = robot.home[model.q_index(mcplan_model::JointId(j))];
            commands[j].target = home + 0.8 * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
        }
        engine.set_commands(&commands);
        engine.step().unwrap();
        engine.read_state(&mut q, &mut v);
        let base = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[6], q[3], q[4], q[5]));
        turned = turned.max(base0.angle_to(&base));
    }
    let com = forward_kinematics(model, &mut data, &q).unwrap().com();
    let t = engine.time();
    let drift = (com.xy() - com0.xy()).norm();
    let drop = com0.z - com.z;
    eprintln!(
        "base turned up to {turned:.3} rad; CoM drifted {:.3} mm, dropped {drop:.4} m",
        drift * 1e3
    );
    assert!(turned > 0.05, "the base hardly turned ({turned} rad): no test");
    assert!(drift < 5e-4, "the CoM drifted sideways by {:.2} mm", drift * 1e3);
    assert!(
        (drop - 0.5 * GRAVITY * t * t).abs() < GRAVITY * t * engine.timestep() + 5e-4,
        "drop {drop} vs {}",
        0.5 * GRAVITY * t * t
    );
}

/// A link beside a contact collides as its mesh by default, as the planner's
/// capsule on request: COMAN's upper arm, elbow bent, its capsule 16 mm below its mesh at the
/// elbow, over a box whose top is 5 mm below or above the mesh's lowest point.
#[test]
fn a_link_without_contacts_collides_as_its_mesh_and_as_its_capsule_on_request() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let (q, arm, [capsule, mesh], under) = common::upper_arm_down(&robot);
    eprintln!("upper arm's lowest point: capsule {capsule:.4} m, mesh {mesh:.4} m");
    assert!(mesh > capsule + 0.012, "mesh {mesh}, capsule {capsule}");
    let touches = |geometry: CollisionGeometry, top: f64| {
        let settings = SimulationSettings {
            collision_geometry: geometry,
            ..Default::default()
        };
        let mut engine = RapierEngine::new(&robot, &common::box_behind(under, top), &q, &settings).unwrap();
        common::touches_obstacle_after_a_step(&mut engine, arm)
    };
    assert!(touches(CollisionGeometry::Capsules, mesh - 0.005));
    assert!(!touches(CollisionGeometry::MeshesBesideContacts, mesh - 0.005));
    assert!(touches(CollisionGeometry::MeshesBesideContacts, mesh + 0.005));
}
