//! The MuJoCo engine (cargo feature `mujoco`) against the URDF model and the rapier results.
//! Run: `scripts/fetch_mujoco.sh`, set the printed variables, then
//! `cargo test -p mcplan-sim --features mujoco --test mujoco`.
#![cfg(feature = "mujoco")]

mod common;

use mcplan_model::testing::SplitMix64;
use mcplan_model::{BodyId, Data, forward_kinematics};
use mcplan_scene::Scene;
use mcplan_sim::mujoco::MujocoEngine;
use mcplan_sim::{CollisionGeometry, Engine, EngineKind, GravityCompensation, SimulationSettings, simulate};

fn flat(height: f64) -> Scene {
    Scene::from_toml(&format!(
        "[ground]\nheight = {height}\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n"
    ))
    .unwrap()
}

fn mujoco() -> SimulationSettings {
    SimulationSettings {
        engine: EngineKind::Mujoco,
        ..Default::default()
    }
}

#[test]
fn mujoco_model_masses_inertias_and_link_poses_are_the_urdf_ones() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let mut rng = SplitMix64::new(5);
    let mut data = Data::new(model);
    let mut q = mcplan_model::testing::random_configuration(model, &mut rng);
    q[2] += 2.0;
    let engine = MujocoEngine::new(&robot, &flat(-10.0), &q, &mujoco()).unwrap();
    let kin = forward_kinematics(model, &mut data, &q).unwrap();
    for (b, body) in model.bodies.iter().enumerate() {
        let m = engine.body_mass(BodyId(b));
        assert!((m.mass - body.inertia.mass).abs() < 1e-9, "{}", body.name);
        assert!((m.com - body.inertia.com).norm() < 1e-9, "{}", body.name);
        let scale = body.inertia.rotational.norm().max(1e-6);
        assert!(
            (m.inertia - body.inertia.rotational).norm() < 1e-6 * scale,
            "{}: {} vs {}",
            body.name,
            m.inertia,
            body.inertia.rotational
        );
        let (ours, theirs) = (kin.world_from_body(BodyId(b)), engine.body_pose(BodyId(b)));
        let dp = (ours.translation.vector - theirs.translation.vector).norm();
        let dr = (ours.rotation.matrix() - theirs.rotation.matrix()).norm();
        assert!(dp < 1e-9 && dr < 1e-9, "body {}: {dp} m, {dr}", body.name);
    }
}

#[test]
fn mujoco_stands_crouches_and_falls_without_compensation_as_measured() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let hold = simulate(&robot, &flat(0.0), &common::hold_home(&robot, 3.0), &mujoco())
        .unwrap()
        .0;
    eprintln!("hold:\n{}", hold.summary());
    assert!(
        hold.fell.is_none() && hold.contact_losses.is_empty(),
        "{:?} {:?}",
        hold.fell,
        hold.contact_losses
    );
    let crouch = simulate(&robot, &flat(0.0), &common::crouch(&robot, 0.9, 0.2), &mujoco())
        .unwrap()
        .0;
    eprintln!("crouch:\n{}", crouch.summary());
    assert!(crouch.fell.is_none(), "{:?}", crouch.fell);
    assert!(crouch.tracking_max < 0.02, "{}", crouch.tracking_max);
    for (name, g) in [
        ("off", GravityCompensation::Off),
        ("ignoring contacts", GravityCompensation::IgnoreContacts),
    ] {
        let settings = SimulationSettings {
            gravity_compensation: g,
            ..mujoco()
        };
        let r = simulate(&robot, &flat(0.0), &common::hold_home(&robot, 3.0), &settings)
            .unwrap()
            .0;
        eprintln!("compensation {name}: {:?}", r.fell);
        assert!(r.fell.is_some(), "compensation {name} held up in MuJoCo");
    }
}

/// As in rapier (`tests/engine.rs`): the upper arm collides as its mesh's hull, placed where
/// the URDF puts it (a box 5 mm below its lowest point is clear, 5 mm above is touched), and
/// as its capsule on request.
#[test]
fn mujoco_collides_a_link_without_contacts_as_its_mesh() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let (q, arm, [_, mesh], under) = common::upper_arm_down(&robot);
    let touches = |geometry: CollisionGeometry, top: f64| {
        let settings = SimulationSettings {
            collision_geometry: geometry,
            ..mujoco()
        };
        let mut engine = MujocoEngine::new(&robot, &common::box_behind(under, top), &q, &settings).unwrap();
        common::touches_obstacle_after_a_step(&mut engine, arm)
    };
    assert!(touches(CollisionGeometry::Capsules, mesh - 0.005));
    assert!(!touches(CollisionGeometry::MeshesBesideContacts, mesh - 0.005));
    assert!(touches(CollisionGeometry::MeshesBesideContacts, mesh + 0.005));
}
