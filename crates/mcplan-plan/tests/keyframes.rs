//! Contact sequences, retargeting and key-frames on the shipped demonstration and scenes.

use mcplan_geometry::{CollisionModel, ObstacleId, RobotShapeId, ShapeRef, proximity};
use mcplan_model::{Data, forward_kinematics};
use mcplan_plan::{ContactSequence, KeyFrameSettings, KeyFrameStatus, retarget};
use mcplan_robot::ModelConfiguration;
use mcplan_scene::Scene;
use mcplan_stability::SupportPolygon;
use nalgebra::Vector2;

mod common;

use common::keyframes_in;

const DEMO: &str = include_str!("../../../demos/climb_box.toml");

fn demo() -> ContactSequence {
    ContactSequence::from_toml(DEMO).unwrap()
}

#[test]
fn the_shipped_demonstration_says_it_is_authored() {
    let d = demo();
    assert_eq!(d.source, "authored");
    assert_eq!(d.states.len(), 8);
    assert!(DEMO.contains("AUTHORED, NOT RECORDED"));
    // Feet, then hands, then elbows, then knees one at a time, ending on knees and forearms.
    let names = |i: usize| d.states[i].contacts.iter().map(|c| c.name.as_str()).collect::<Vec<_>>();
    assert_eq!(names(0), ["LFoot", "RFoot"]);
    assert!(names(4).contains(&"LKnee") && names(4).contains(&"RFoot"));
    let last = names(7);
    assert!(["LKnee", "RKnee", "LElbow", "RElbow"].iter().all(|c| last.contains(c)));
    assert!(!last.contains(&"LFoot") && !last.contains(&"RFoot"));
}

#[test]
fn malformed_sequences_are_one_line_errors() {
    let base = "source = \"authored\"\n[[state]]\nlabel = \"G\"\n[[state.contact]]\nname = \"LFoot\"\nsurface = \"ground\"\nposition = [0.0, 0.1, 0.0]\n";
    assert!(ContactSequence::from_toml(base).is_ok());
    let cases = [
        (base.replace("label = \"G\"", "label = \"G\"\ncolour = 1"), "colour"),
        (base.replace("[0.0, 0.1, 0.0]", "[nan, 0.1, 0.0]"), "not finite"),
        (
            base.replace("source = \"authored\"", "source = \"authored\"\nscale = -1.0"),
            "scale",
        ),
        (base.replace("label = \"G\"", "label = \"X\""), "line"),
        (
            format!("{base}[[state.contact]]\nname = \"LFoot\"\nsurface = \"ground\"\nposition = [0.0, 0.0, 0.0]\n"),
            "twice",
        ),
        (
            base.replace(
                "position = [0.0, 0.1, 0.0]",
                "position = [0.0, 0.1, 0.0]\nquaternion_xyzw = [0.0, 0.0, 0.0, 2.0]",
            ),
            "unit",
        ),
        ("source = \"authored\"\nstate = []\n".to_string(), "no state"),
        ("source = \"authored\"\n[[state]\n".to_string(), "line"),
    ];
    for (text, needle) in cases {
        let e = ContactSequence::from_toml(&text).expect_err(needle).to_string();
        assert!(e.contains(needle), "{e:?} should mention {needle:?}");
        assert!(!e.contains('\n'), "{e:?}");
    }
    assert!(ContactSequence::from_json("{\"source\": 1}").is_err());
}

#[test]
fn retargeting_puts_every_contact_on_its_surface_at_every_height() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    for name in mcplan_scene::BUILTIN_SCENES {
        let scene = mcplan_scene::builtin(name).unwrap();
        let r = retarget(&demo(), &robot, &scene).unwrap();
        assert_eq!(r.scale, 1.0);
        for (i, s) in r.states.iter().enumerate() {
            for c in &s.contacts {
                let surface = scene.surface(&c.surface).unwrap();
                assert!(
                    (c.position[2] - surface.height).abs() < 1e-12,
                    "{name} state {i} {}",
                    c.name
                );
                assert!(
                    surface.contains_xy([c.position[0], c.position[1]], 0.0),
                    "{name} state {i} {}",
                    c.name
                );
            }
        }
        // The demonstration's hand on a 0.5 m box lands on this box's top, scaled by 0.55.
        let hand = r.states[1].contact("LHand").unwrap();
        let demo_hand = demo().states[1].contact("LHand").unwrap().position;
        assert!((hand.position[0] - 0.55 * demo_hand[0]).abs() < 1e-9);
        assert_eq!(hand.position[2], scene.obstacle("box").unwrap().top_height());
    }
}

#[test]
fn retargeting_rejects_unknown_contacts_and_surfaces() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let mut d = demo();
    d.states[1].contacts[0].name = "LTail".into();
    let e = retarget(&d, &robot, &scene).unwrap_err().to_string();
    assert!(e.contains("LTail") && !e.contains('\n'), "{e}");
    let mut d = demo();
    d.states[1].contacts[2].surface = "table".into();
    let e = retarget(&d, &robot, &scene).unwrap_err().to_string();
    assert!(e.contains("table"), "{e}");
}

/// Every stable key-frame is checked here independently of the planner's own certificate.
fn check_stable_keyframes(scene: &Scene) -> (usize, usize) {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let seq = retarget(&demo(), &robot, scene).unwrap();
    let k = keyframes_in(&robot, scene, &seq, KeyFrameSettings::default());
    assert_eq!(k.states.len(), 8);
    assert_eq!(k.states[0].status, KeyFrameStatus::Stable, "{:?}", k.states[0].reason);
    let model = &robot.model;
    let mut cm = CollisionModel::from_model(model).unwrap();
    for o in &scene.obstacles {
        cm.add_obstacle(&o.name, o.world_from_box(), &o.geometry()).unwrap();
    }
    let mut data = Data::new(model);
    for f in &k.states {
        if f.status == KeyFrameStatus::Skipped {
            assert!(
                f.reason.as_ref().is_some_and(|r| !r.is_empty()),
                "state {} skipped without a reason",
                f.index
            );
            continue;
        }
        assert!(f.reason.is_none());
        let q = f.configuration.to_q(model).unwrap();
        let kin = forward_kinematics(model, &mut data, &q).unwrap();
        let mut support = Vec::new();
        for c in &f.contacts {
            let s = scene.surface(&c.surface).unwrap();
            assert!(
                (c.position[2] - s.height).abs() <= 1e-3,
                "state {} {} off its surface",
                f.index,
                c.name
            );
            assert!(
                s.contains_xy([c.position[0], c.position[1]], -1e-3),
                "state {} {}",
                f.index,
                c.name
            );
            let cp = robot.contact(robot.contact_id(&c.name).unwrap());
            if cp.vertices.is_empty() {
                support.push(Vector2::new(c.position[0], c.position[1]));
            } else {
                let x = kin.world_from_frame(cp.frame);
                for v in &cp.vertices {
                    let p = x * nalgebra::Point3::from(*v);
                    support.push(Vector2::new(p.x, p.y));
                }
            }
        }
        let com = kin.com();
        let margin = SupportPolygon::from_points(&support).signed_margin(&Vector2::new(com.x, com.y));
        assert!(
            margin > 0.0,
            "state {}: CoM outside the support polygon by {}",
            f.index,
            -margin
        );
        assert!((margin - f.support_margin).abs() < 1e-9);
        assert!(
            f.equilibrium.feasible && f.equilibrium.margin > 0.0,
            "state {}",
            f.index
        );
        for s in 0..cm.robot_shapes().len() {
            for o in 0..cm.obstacles().len() {
                let (a, b) = (ShapeRef::Robot(RobotShapeId(s)), ShapeRef::Obstacle(ObstacleId(o)));
                if let Some(p) = proximity(&cm, &kin, a, b, 0.0).unwrap() {
                    assert!(
                        p.distance >= -mcplan_plan::ValidationSettings::default().contact_penetration,
                        "state {}: {} penetrates",
                        f.index,
                        cm.robot_shapes()[s].link
                    );
                }
            }
        }
    }
    (k.stable().count(), k.states.len())
}

#[test]
fn stable_keyframes_are_certified_on_every_shipped_box() {
    for name in mcplan_scene::BUILTIN_SCENES {
        let scene = mcplan_scene::builtin(name).unwrap();
        let (stable, total) = check_stable_keyframes(&scene);
        // The thesis found 6 of its 8 states stable at 0.25 m.
        assert!(stable >= 6, "{name}: {stable} of {total} stable");
    }
}

#[test]
fn a_box_out_of_reach_skips_its_states_with_reasons() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation")
        .unwrap()
        .with_obstacle_height("box", 1.5)
        .unwrap();
    let seq = retarget(&demo(), &robot, &scene).unwrap();
    let k = keyframes_in(&robot, &scene, &seq, KeyFrameSettings::default());
    assert_eq!(k.states[0].status, KeyFrameStatus::Stable);
    for f in &k.states[1..] {
        assert_eq!(f.status, KeyFrameStatus::Skipped, "state {} on a 1.5 m box", f.index);
        assert!(f.reason.as_ref().unwrap().contains("reached"), "{:?}", f.reason);
    }
}

#[test]
fn lbfgs_needs_no_more_iterations_than_gradient_descent_on_the_forearm_state() {
    // State 3 (both forearms placed: four new contacts' worth of search).
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let seq = retarget(&demo(), &robot, &scene).unwrap();
    let run = |method| {
        let settings = KeyFrameSettings {
            method,
            ..KeyFrameSettings::default()
        };
        keyframes_in(&robot, &scene, &seq, settings)
    };
    let (gd, lbfgs) = (
        run(mcplan_plan::Method::GradientDescent),
        run(mcplan_plan::Method::Lbfgs),
    );
    let (g, l) = (&gd.states[3], &lbfgs.states[3]);
    assert_eq!((g.status, l.status), (KeyFrameStatus::Stable, KeyFrameStatus::Stable));
    // The curvature model pays off on longer searches; this one is two steps for both since
    // the elbow ball became the housing capsule's end (it was 5 vs 11 before).
    assert!(
        l.iterations <= g.iterations,
        "L-BFGS {} vs gradient descent {} iterations",
        l.iterations,
        g.iterations
    );
    // Same quality: the final Ls agree to a centimetre-weighted tolerance.
    let (cg, cl) = (g.cost_history.last().unwrap(), l.cost_history.last().unwrap());
    assert!((cg - cl).abs() < 0.05, "Ls {cg} vs {cl}");
}
