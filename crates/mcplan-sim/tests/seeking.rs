//! Contact seeking: a planned support that hovers above its surface is brought down onto it,
//! and load holding presses an unloading one in.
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
    let settings = SimulationSettings {
        contact_seeking_speed: speed,
        settle_time: 0.0,
        ..Default::default()
    };
    let r = hand_over_box(GAP, &settings);
    eprintln!("seeking at {speed} m/s:\n{}", r.summary());
    r
}

/// COMAN at home for 4 s with its left hand planned on a box whose top is `gap` below the
/// hand ball (negative: the ball presses into it).
fn hand_over_box(gap: f64, settings: &SimulationSettings) -> SimulationReport {
    hand_landing_on_box(gap, 0.0, settings)
}

/// As [`hand_over_box`], the hand planned on the box from `landing` (s).
fn hand_landing_on_box(gap: f64, landing: f64, settings: &SimulationSettings) -> SimulationReport {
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
    let top = p.z - hand.radius - gap;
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
        start: landing,
        end: motion.duration,
        position: [p.x, p.y, top],
    });
    simulate(&robot, &scene, &motion, settings).unwrap().0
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

/// Event-based execution: a hand planned to land at 1 s hovers 1 cm above the box. The plan's
/// clock stands at 1 s while the seeking brings the hand down, and goes on once it touches:
/// the landing is late, not lost, and everything after it runs later by the wait. On the
/// plan's own clock the same hand is a support lost from 1 s until it touches.
#[test]
fn the_plan_waits_for_a_late_landing_and_then_goes_on() {
    let landing = 1.0;
    let waiting = SimulationSettings {
        settle_time: 0.0,
        landing_wait: 3.0,
        ..Default::default()
    };
    let r = hand_landing_on_box(GAP, landing, &waiting);
    eprintln!("waiting:\n{}", r.summary());
    assert!(r.fell.is_none(), "{:?}", r.fell);
    assert_eq!(r.landing_waits.len(), 1, "{:?}", r.landing_waits);
    let w = &r.landing_waits[0];
    assert!(w.touched && w.contact == "LHand", "{w:?}");
    assert_eq!(w.planned, landing);
    assert!((w.start - landing).abs() < 2e-3, "{w:?}");
    // 1 cm at 1 cm/s, and the arm's lag behind the seeking's reference.
    assert!(w.duration > 0.5 && w.duration < 2.0, "{w:?}");
    // It touched when the clock went on, and the rest of the motion ran after the wait.
    let on = hand_on_box(&r);
    assert!(!on.is_empty(), "{on:?}");
    assert!((on[0][0] - (w.start + w.duration)).abs() < 0.02, "{on:?} vs {w:?}");
    assert!(
        (r.simulated_time - (4.0 + w.duration)).abs() < 2e-3,
        "{}",
        r.simulated_time
    );
    let phase = r.planned_phases.iter().find(|p| p.contact == "LHand").unwrap();
    assert!((phase.start - (w.start + w.duration)).abs() < 2e-3, "{phase:?}");
    assert!(r.contact_losses.is_empty(), "{:?}", r.contact_losses);

    let own_clock = hand_landing_on_box(
        GAP,
        landing,
        &SimulationSettings {
            landing_wait: 0.0,
            ..waiting
        },
    );
    assert!(own_clock.landing_waits.is_empty());
    assert!((own_clock.simulated_time - 4.0).abs() < 2e-3);
    let loss = own_clock.contact_losses.iter().find(|l| l.contact == "LHand");
    let loss = loss.unwrap_or_else(|| panic!("{:?}", own_clock.contact_losses));
    let touched = hand_on_box(&own_clock)[0][0];
    assert!(
        (loss.start - landing).abs() < 1e-9 && (loss.end - touched).abs() < 0.02,
        "{loss:?}, touched at {touched}"
    );
}

/// Load holding, on the kinematics alone: a touching hand whose force drops to an eighth of
/// what it carried, or that carries nothing, is pressed down at `gain × (½ F_recent − F)`
/// (capped), while the other hand and the soles stay where they are; a steady or rising force
/// presses nothing.
#[test]
fn load_holding_presses_an_unloading_hand_in_and_holds_the_rest() {
    use mcplan_sim::contact_seeking::{ContactSeeking, LOAD_TIME, MAX_PRESS_SPEED, PRELOAD, SeekSupport};
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    // Elbows bent, as on the box (a hanging, straight arm is near singular along itself).
    let mut bent = robot.home.clone();
    for elbow in ["LElbj", "RElbj"] {
        bent[model.q_index(model.joint_id(elbow).unwrap())] = -1.2;
    }
    let q0 = common::on_ground(&robot, &bent);
    let frame = |name: &str| robot.contact(robot.contact_id(name).unwrap()).frame;
    let gain = 1e-3;
    let dt = 1e-3;
    let mut seeking = ContactSeeking::new(0.01, gain, model.nv(), model.joints.len());
    let mut without = ContactSeeking::new(0.01, 0.0, model.nv(), model.joints.len());
    let passive = vec![false; model.joints.len()];
    let mut data = Data::new(model);
    let supports = |hand_force: f64| {
        [
            ("LHand", hand_force, true),
            ("RHand", 40.0, true),
            ("LFoot", 100.0, false),
            ("RFoot", 100.0, false),
        ]
        .map(|(name, force, point)| SeekSupport {
            frame: frame(name),
            normal: nalgebra::Vector3::z(),
            touching: true,
            force,
            point,
        })
    };
    let with_offsets = |offset: &[f64]| {
        let mut q = q0.clone();
        for (j, o) in offset.iter().enumerate() {
            q[model.base_nq() + j] += o;
        }
        q
    };
    let positions = |data: &mut Data, q: &nalgebra::DVector<f64>| {
        let kin = forward_kinematics(model, data, q).unwrap();
        ["LHand", "RHand", "LFoot", "RFoot"].map(|n| kin.world_from_frame(frame(n)).translation.vector)
    };
    // Steady at 50 N, rising to 80 N over 3 s, steady again until the loop's low-passes have
    // settled: nothing is pressed.
    let settle = (10.0 * LOAD_TIME / dt) as usize;
    for k in 0..(6000 + settle) {
        let force = 50.0 + 30.0 * ((k as f64 - 3000.0) / 3000.0).clamp(0.0, 1.0);
        let kin = forward_kinematics(model, &mut data, &q0).unwrap();
        seeking.update(&kin, &supports(force), &passive, dt);
        without.update(&kin, &supports(force), &passive, dt);
    }
    assert!(seeking.offset().iter().all(|o| *o == 0.0), "{:?}", seeking.offset());
    // The hand's force drops to 10 N: pressed in.
    let before = positions(&mut data, &q0);
    let ticks = 100;
    let mut expected = 0.0;
    let (mut fast, mut load) = (80.0, 80.0);
    for _ in 0..ticks {
        let q = with_offsets(seeking.offset());
        let kin = forward_kinematics(model, &mut data, &q).unwrap();
        seeking.update(&kin, &supports(10.0), &passive, dt);
        without.update(&kin, &supports(10.0), &passive, dt);
        fast += (10.0 - fast) * dt / mcplan_sim::contact_seeking::FORCE_TIME;
        load += (10.0 - load) * dt / LOAD_TIME;
        expected += (gain * ((0.5 * load).max(PRELOAD) - fast)).clamp(0.0, MAX_PRESS_SPEED) * dt;
    }
    assert!(
        without.offset().iter().all(|o| *o == 0.0),
        "no load holding: {:?}",
        without.offset()
    );
    // A hand touching with nothing on it is pressed towards the preload, at gain × PRELOAD.
    let mut unloaded = ContactSeeking::new(0.01, gain, model.nv(), model.joints.len());
    let kin = forward_kinematics(model, &mut data, &q0).unwrap();
    unloaded.update(&kin, &supports(0.0), &passive, dt);
    let pressed = before[0].z - positions(&mut data, &with_offsets(unloaded.offset()))[0].z;
    let asked = gain * PRELOAD * dt;
    assert!(
        pressed > 0.9 * asked && pressed < 1.01 * asked,
        "preload press {pressed} m, asked {asked} m"
    );
    let after = positions(&mut data, &with_offsets(seeking.offset()));
    let down = before[0].z - after[0].z;
    assert!(expected > 5e-4, "expected press {expected}");
    assert!(
        down > 0.9 * expected && down < 1.01 * expected,
        "pressed {down} m, asked {expected} m"
    );
    let slid = (after[0].xy() - before[0].xy()).norm();
    assert!(slid < 0.02 * down, "the hand slid {slid} m");
    for k in 1..4 {
        let moved = (after[k] - before[k]).norm();
        assert!(moved < 0.02 * down, "support {k} moved {moved} m");
    }
}
