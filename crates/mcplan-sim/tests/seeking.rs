//! Contact seeking: a planned support that hovers above its surface is brought down onto it.
//!
//! COMAN stands in its home posture with a small box under its left hand, the hand ball 1 cm
//! above the box top, and the plan has the hand on the box throughout. The joint controllers
//! alone hold the hand where the joints put it; with contact seeking the hand comes down and
//! stays, and the feet keep their ground.

mod common;

use mcplan_model::{Data, forward_kinematics};
use mcplan_scene::Scene;
use mcplan_sim::{SimulationReport, SimulationSettings, simulate};
use mcplan_trajectory::SupportInterval;

/// Gap between the hand ball and the box top at the start (m).
const GAP: f64 = 0.01;

fn hovering_hand(speed: f64) -> SimulationReport {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let mut motion = common::hold_home(&robot, 4.0);
    let q = common::on_ground(&robot, &robot.home);
    let hand = robot.contact(robot.contact_id("LHand").unwrap());
    let mut data = Data::new(&robot.model);
    let p = forward_kinematics(&robot.model, &mut data, &q)
        .unwrap()
        .world_from_frame(hand.frame)
        .translation
        .vector;
    let top = p.z - hand.radius - GAP;
    let scene = Scene::from_toml(&format!(
        "[ground]\nheight = 0.0\nfriction = 0.8\n\
         [[obstacle]]\nname = \"box\"\ncenter = [{}, {}, {}]\nsize = [0.1, 0.1, {top}]\nyaw = 0.0\nfriction = 0.8\n\
         [start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n",
        p.x,
        p.y + 0.02,
        0.5 * top
    ))
    .unwrap();
    motion.contact_phases.push(SupportInterval {
        contact: "LHand".into(),
        surface: "box.top".into(),
        start: 0.0,
        end: motion.duration,
        position: [p.x, p.y, top],
    });
    let settings = SimulationSettings {
        contact_seeking_speed: speed,
        settle_time: 0.0,
        ..Default::default()
    };
    let r = simulate(&robot, &scene, &motion, &settings).unwrap();
    eprintln!("seeking at {speed} m/s:\n{}", r.summary());
    r
}

fn hand_on_box(r: &SimulationReport) -> Vec<[f64; 2]> {
    r.contacts
        .iter()
        .find(|c| c.contact == "LHand" && c.surface == "box.top")
        .map_or_else(Vec::new, |c| c.intervals.clone())
}

#[test]
fn a_hovering_hand_stays_up_without_seeking_and_comes_down_with_it() {
    let without = hovering_hand(0.0);
    assert!(hand_on_box(&without).is_empty(), "{:?}", hand_on_box(&without));
    assert!(
        without.contact_losses.iter().any(|l| l.contact == "LHand"),
        "{:?}",
        without.contact_losses
    );

    let with = hovering_hand(0.01);
    assert!(with.fell.is_none(), "{:?}", with.fell);
    // 1 cm at 1 cm/s, plus the arm's lag behind its reference: down within 2 s, then held.
    let on = hand_on_box(&with);
    assert_eq!(on.len(), 1, "{on:?}");
    assert!(on[0][0] < 2.0, "{on:?}");
    assert!(on[0][1] > with.simulated_time - 0.01, "{on:?}");
    let losses: Vec<_> = with.contact_losses.iter().filter(|l| l.contact != "LHand").collect();
    assert!(losses.is_empty(), "{losses:?}");
}
