//! The self-positioning ankles (thesis eq. 4.32): what the gravity feed-forward gives a
//! released ankle, and when an ankle is released.

mod common;

use mcplan_model::math::Vec3;
use mcplan_model::{BodyId, Data, JointId, forward_kinematics};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use mcplan_sim::{ControlInput, Controller, ControllerLaws, JointCommand, SimulationSettings, simulate};
use mcplan_trajectory::SupportInterval;
use nalgebra::DVector;

fn flat() -> Scene {
    Scene::from_toml("[ground]\nheight = 0.0\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n").unwrap()
}

/// The world vertices of the soles of `feet` at `q`, each with its body; `toe_only` keeps
/// only each sole's front edge (the vertices of largest x in the sole frame).
fn sole_points(robot: &Robot, q: &DVector<f64>, feet: &[&str], toe_only: bool) -> Vec<(BodyId, Vec3)> {
    let model = &robot.model;
    let mut data = Data::new(model);
    let kin = forward_kinematics(model, &mut data, q).unwrap();
    let mut out = Vec::new();
    for foot in feet {
        let c = robot.contact(robot.contact_id(foot).unwrap());
        assert!(c.vertices.len() >= 3, "{foot}: {:?}", c.vertices);
        let front = c.vertices.iter().map(|v| v.x).fold(f64::NEG_INFINITY, f64::max);
        let iso = kin.world_from_frame(c.frame);
        let body = model.frame(c.frame).body;
        for v in &c.vertices {
            if toe_only && v.x < front - 1e-9 {
                continue;
            }
            out.push((body, (iso * nalgebra::Point3::from(*v)).coords));
        }
    }
    out
}

fn commands(robot: &Robot, q: &DVector<f64>, released: bool, contacts: &[(BodyId, Vec3)]) -> Vec<JointCommand> {
    let model = &robot.model;
    let nj = model.joints.len();
    let laws = ControllerLaws::new(
        robot,
        &SimulationSettings {
            self_positioning: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mut controller = Controller::new(model, &laws);
    let reference: Vec<f64> = (0..nj).map(|j| q[model.q_index(JointId(j))]).collect();
    let zeros = vec![0.0; nj];
    let released = vec![released; nj];
    let input = ControlInput {
        q,
        joint_velocity: &zeros,
        reference: &reference,
        reference_velocity: &zeros,
        released: &released,
        contacts,
        planned_com: &Vec3::zeros(),
        supports: &[],
        seeking: &[],
        dt: 1e-3,
    };
    let mut out = vec![JointCommand::default(); nj];
    controller.command(model, &laws, &input, &mut out).unwrap();
    out
}

/// A flat foot whose ankle is released gets the feed-forward of its whole sole whatever
/// points of it the engine detected. A foot rocked onto its toe is detected only at the toe;
/// had the share put the foot's load there, the released ankle (which exerts nothing but the
/// feed-forward) would press the toe down and hold the heel up. Position-controlled ankles
/// keep the detected points.
#[test]
fn released_ankle_feed_forward_uses_the_whole_sole_not_the_detected_toe() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let q = common::on_ground(&robot, &robot.home);
    let feet = ["LFoot", "RFoot"];
    let whole = sole_points(&robot, &q, &feet, false);
    let toes = sole_points(&robot, &q, &feet, true);
    assert!(
        toes.len() < whole.len() && toes.len() >= 2,
        "{} of {}",
        toes.len(),
        whole.len()
    );

    let ankles: Vec<JointId> = ["LAnkSag", "LAnkLat", "RAnkSag", "RAnkLat"]
        .iter()
        .map(|n| model.joint_id(n).unwrap())
        .collect();
    let on_sole = commands(&robot, &q, true, &whole);
    let on_toes = commands(&robot, &q, true, &toes);
    for &j in &ankles {
        let (a, b) = (on_sole[j.0], on_toes[j.0]);
        eprintln!("{}: sole {:.4} toes {:.4} N·m", model.joint(j).name, a.torque, b.torque);
        assert_eq!(a.stiffness, 0.0, "released");
        assert!(
            (a.torque - b.torque).abs() < 1e-9,
            "{}: {} vs {}",
            model.joint(j).name,
            a.torque,
            b.torque
        );
    }

    // Tracking ankles: the share follows the detected points, and a toe-only support
    // changes the sagittal ankles' feed-forward (so the check above is not vacuous).
    let held_sole = commands(&robot, &q, false, &whole);
    let held_toes = commands(&robot, &q, false, &toes);
    let sag = model.joint_id("LAnkSag").unwrap();
    eprintln!(
        "tracking LAnkSag: sole {:.4} toes {:.4} N·m",
        held_sole[sag.0].torque, held_toes[sag.0].torque
    );
    assert!(held_sole[sag.0].stiffness > 0.0);
    assert!(
        (held_sole[sag.0].torque - held_toes[sag.0].torque).abs() > 0.1,
        "{} vs {}",
        held_sole[sag.0].torque,
        held_toes[sag.0].torque
    );
}

/// Ankles released from the start (a planned hand support from t = 0) on flat feet, holding
/// home: under the whole-sole feed-forward the feet stay flat, so the ankles stay at home.
#[test]
fn flat_feet_with_released_ankles_stay_flat() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let mut motion = common::hold_home(&robot, 3.0);
    motion.contact_phases.push(SupportInterval {
        contact: "LHand".into(),
        surface: "ground".into(),
        start: 0.0,
        end: motion.duration,
        position: [0.3, 0.2, 0.0],
    });
    let settings = SimulationSettings {
        settle_time: 0.0,
        self_positioning: true,
        ..Default::default()
    };
    let r = simulate(&robot, &flat(), &motion, &settings).unwrap().0;
    eprintln!("{}", r.summary());
    assert_eq!(r.self_positioning_from, Some(0.0));
    assert!(r.fell.is_none(), "{:?}", r.fell);
    for t in r.tracking.iter().filter(|t| t.joint.contains("Ank")) {
        eprintln!("{}: max {:.5} rad", t.joint, t.max);
        assert!(t.max < 0.01, "{} drifted {} rad", t.joint, t.max);
    }
    for foot in ["LFoot", "RFoot"] {
        let rec = r
            .contacts
            .iter()
            .find(|c| c.contact == foot && c.surface == "ground")
            .unwrap();
        assert_eq!(rec.intervals.len(), 1, "{foot}: {:?}", rec.intervals);
    }
}

/// An ankle is released only while its foot is a planned support. Here the hand phase
/// releases the ankles from t = 0, the feet's support phases end at T = 1 s, and after T the
/// plan leans the ankles forward by 0.2 rad: the ankles must come back under position
/// control (over the 1 s return) and track the lean. Released for good, they would ignore it.
#[test]
fn ankle_returns_to_tracking_the_plan_after_its_foot_support_ends() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let home = common::on_ground(&robot, &robot.home);
    let mut lean = robot.home.clone();
    for side in ["L", "R"] {
        lean[model.q_index(model.joint_id(&format!("{side}AnkSag")).unwrap())] -= 0.2;
    }
    let lean = common::on_ground(&robot, &lean);
    let mut motion = common::motion_through(&robot, &[home.clone(), home, lean.clone(), lean], 0.1, 2.0);
    let support_end = 1.0;
    for p in &mut motion.contact_phases {
        p.end = support_end;
    }
    motion.contact_phases.push(SupportInterval {
        contact: "LHand".into(),
        surface: "ground".into(),
        start: 0.0,
        end: motion.duration,
        position: [0.3, 0.2, 0.0],
    });
    let settings = SimulationSettings {
        settle_time: 0.0,
        self_positioning: true,
        ..Default::default()
    };
    let r = simulate(&robot, &flat(), &motion, &settings).unwrap().0;
    eprintln!("{}", r.summary());
    assert!(motion.duration > support_end + 3.0, "{}", motion.duration);
    assert_eq!(r.self_positioning_from, Some(0.0));
    assert!(r.fell.is_none(), "{:?}", r.fell);
    for side in ["L", "R"] {
        let name = format!("{side}AnkSag");
        let t = r.tracking.iter().find(|t| t.joint == name).unwrap();
        eprintln!("{name}: max {:.5} rms {:.5} rad", t.max, t.rms);
        // Released for good the ankle would miss the 0.2 rad lean.
        assert!(t.max < 0.02, "{name} missed the plan by {} rad", t.max);
    }
}

/// When its release ends a self-positioned ankle's target does not jump to the plan: it
/// starts from where the ankle was held and reaches the plan 1 s later, under the PID.
#[test]
fn ankle_target_returns_from_the_held_angle_to_the_plan_over_one_second() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let nj = model.joints.len();
    let mut q = common::on_ground(&robot, &robot.home);
    let ankle = model.joint_id("LAnkSag").unwrap();
    let planned = q[model.q_index(ankle)];
    let held = planned - 0.1;
    q[model.q_index(ankle)] = held;
    let laws = ControllerLaws::new(
        &robot,
        &SimulationSettings {
            self_positioning: true,
            ..Default::default()
        },
    )
    .unwrap();
    let mut controller = Controller::new(model, &laws);
    let mut reference: Vec<f64> = (0..nj).map(|j| q[model.q_index(JointId(j))]).collect();
    reference[ankle.0] = planned;
    let zeros = vec![0.0; nj];
    let contacts = sole_points(&robot, &q, &["LFoot", "RFoot"], false);
    let dt = 1e-3;
    let mut out = vec![JointCommand::default(); nj];
    let mut tick = |released: bool, out: &mut [JointCommand]| {
        let released = vec![released; nj];
        let input = ControlInput {
            q: &q,
            joint_velocity: &zeros,
            reference: &reference,
            reference_velocity: &zeros,
            released: &released,
            contacts: &contacts,
            planned_com: &Vec3::zeros(),
            supports: &[],
            seeking: &[],
            dt,
        };
        controller.command(model, &laws, &input, out).unwrap();
    };
    tick(true, &mut out);
    assert_eq!(out[ankle.0].stiffness, 0.0);
    assert_eq!(out[ankle.0].target, held);
    let mut targets = Vec::new();
    for _ in 0..1200 {
        tick(false, &mut out);
        assert!(out[ankle.0].stiffness > 0.0);
        targets.push(out[ankle.0].target);
    }
    eprintln!(
        "targets at 1 ms {:.5}, 0.5 s {:.5}, 1 s {:.5}",
        targets[0], targets[499], targets[999]
    );
    // First tick: still next to the held angle; half way: half way; after 1 s: the plan.
    assert!((targets[0] - held).abs() < 1e-3, "{}", targets[0]);
    assert!((targets[499] - (held + planned) / 2.0).abs() < 1e-3, "{}", targets[499]);
    assert!(targets.windows(2).all(|w| w[1] >= w[0] - 1e-12), "monotone");
    assert!((targets[999] - planned).abs() < 1e-9, "{}", targets[999]);
    assert!(targets[1000..].iter().all(|t| (t - planned).abs() < 1e-12));
}
