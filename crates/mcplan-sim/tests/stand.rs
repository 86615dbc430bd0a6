//! Standing, crouching and being pushed over: the simulator against motions built by hand.

mod common;

use mcplan_scene::Scene;
use mcplan_sim::{GravityCompensation, Push, SimulationReport, SimulationSettings, simulate};

fn flat() -> Scene {
    Scene::from_toml("[ground]\nheight = 0.0\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n").unwrap()
}

fn series_range(v: &[f64]) -> (f64, f64) {
    v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
        (lo.min(*x), hi.max(*x))
    })
}

fn knee_error(r: &SimulationReport) -> f64 {
    r.tracking
        .iter()
        .filter(|t| t.joint.contains("Knee"))
        .map(|t| t.max)
        .fold(0.0, f64::max)
}

#[test]
fn home_posture_held_for_five_seconds_stands_on_both_feet() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::hold_home(&robot, 5.0);
    let settings = SimulationSettings {
        settle_time: 0.0,
        ..Default::default()
    };
    let r = simulate(&robot, &flat(), &motion, &settings).unwrap().0;
    eprintln!("{}", r.summary());
    assert!(r.fell.is_none(), "{:?}", r.fell);
    assert!(r.contact_losses.is_empty(), "{:?}", r.contact_losses);
    assert!(r.unplanned_contacts.is_empty(), "{:?}", r.unplanned_contacts);
    // The pelvis stays within a centimetre of where it started after the first settling.
    let (lo, hi) = series_range(&r.series.base_height[20..]);
    eprintln!("base height {lo:.4}..{hi:.4}");
    assert!(hi - lo < 0.01, "base height {lo}..{hi}");
    assert!(r.tracking_max < 0.05, "tracking {}", r.tracking_max);
    // Both feet logged on the ground from start to end.
    for foot in ["LFoot", "RFoot"] {
        let rec = r
            .contacts
            .iter()
            .find(|c| c.contact == foot && c.surface == "ground")
            .unwrap();
        assert_eq!(rec.intervals.len(), 1, "{foot}: {:?}", rec.intervals);
    }
    assert!(!r.success, "no obstacle: not a climb");
    let svg = mcplan_sim::plot_svg(&r).unwrap();
    assert!(
        svg.contains("<svg") && svg.contains("LFoot / ground"),
        "{}",
        &svg[..svg.len().min(300)]
    );
    let back: mcplan_sim::SimulationReport = serde_json::from_str(&r.to_json()).unwrap();
    assert_eq!(back.contacts, r.contacts);
    // The configurations are not in the JSON: read back, the report refuses to write a CSV of
    // a header alone; the simulated one writes a row per sample.
    let mut csv = Vec::new();
    let e = back.write_configurations_csv(&robot.model, &mut csv).unwrap_err();
    assert!(e.to_string().contains("0 configurations"), "{e}");
    r.write_configurations_csv(&robot.model, &mut csv).unwrap();
    assert_eq!(String::from_utf8(csv).unwrap().lines().count(), r.series.time.len() + 1);
    // The contact forces likewise.
    let mut forces = Vec::new();
    let e = back.write_contact_forces_csv(&mut forces).unwrap_err();
    assert!(e.to_string().contains("0 force samples"), "{e}");
    assert!(forces.is_empty());
    r.write_contact_forces_csv(&mut forces).unwrap();
    let forces = String::from_utf8(forces).unwrap();
    assert_eq!(forces.lines().count(), r.series.time.len() + 1);
    // Read back, the CSVs give the report's configurations and forces exactly.
    let csv = {
        let mut c = Vec::new();
        r.write_configurations_csv(&robot.model, &mut c).unwrap();
        String::from_utf8(c).unwrap()
    };
    let mut again = back.clone();
    again.read_configurations_csv(&robot.model, &csv).unwrap();
    again.read_contact_forces_csv(&forces).unwrap();
    assert_eq!(again.configurations, r.configurations);
    let used: Vec<usize> = (0..r.contact_forces.names.len())
        .filter(|&i| r.contact_forces.samples.iter().any(|s| s[i] > 0.0))
        .collect();
    assert_eq!(again.contact_forces.names.len(), used.len());
    for (k, &i) in used.iter().enumerate() {
        assert_eq!(again.contact_forces.names[k], r.contact_forces.names[i]);
        for (a, b) in again.contact_forces.samples.iter().zip(&r.contact_forces.samples) {
            assert_eq!(a[k], b[i]);
        }
    }
    // Malformed files: one line naming the file and the line.
    let lines: Vec<&str> = csv.lines().collect();
    let header = lines[0];
    let short = lines[..lines.len() - 1].join("\n");
    let mut fields: Vec<&str> = lines[1].split(',').collect();
    fields[1] = "nan";
    let not_a_number = csv.replacen(lines[1], &fields.join(","), 1);
    let shifted = csv.replacen(&format!("\n{}", lines[2]), &format!("\n9{}", lines[2]), 1);
    let cases = [
        (String::new(), "line 1"),
        (csv.replacen("base_x", "x", 1), "line 1"),
        (short, "rows for the report's"),
        (format!("{csv}{}\n", lines[1]), "more rows"),
        (not_a_number, "not a finite number"),
        (shifted, "where the report has"),
        (format!("{header}\n0,1\n"), "values for"),
    ];
    for (text, expected) in cases {
        let e = back
            .clone()
            .read_configurations_csv(&robot.model, &text)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("simulation_trajectory.csv: line ") && e.contains(expected),
            "{expected}: {e}"
        );
        assert!(!e.contains('\n'), "{e}");
    }
    for text in ["", "LFoot,time\n", "time,,x\n"] {
        let e = back.clone().read_contact_forces_csv(text).unwrap_err().to_string();
        assert!(e.starts_with("simulation_forces.csv: line 1"), "{e}");
    }
}

#[test]
fn pushed_over_is_detected_as_fallen_with_the_time() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::hold_home(&robot, 4.0);
    let settings = SimulationSettings {
        pushes: vec![Push {
            link: "DWYTorso".into(),
            force: [250.0, 0.0, 0.0],
            start: 1.0,
            duration: 0.3,
        }],
        ..Default::default()
    };
    let r = simulate(&robot, &flat(), &motion, &settings).unwrap().0;
    eprintln!("{}", r.summary());
    let fall = r.fell.expect("a 250 N push for 0.3 s must topple it");
    assert!(fall.time > 1.0 && fall.time < 3.0, "{fall:?}");
    assert!(!r.success);
    // The feet lost the ground (or something else touched it) after the push.
    assert!(!r.contact_losses.is_empty() || !r.unplanned_contacts.is_empty());
}

#[test]
fn crouch_and_return_is_tracked_and_gravity_compensation_matters() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::crouch(&robot, 0.9, 0.2);
    let with = simulate(&robot, &flat(), &motion, &SimulationSettings::default())
        .unwrap()
        .0;
    eprintln!("with compensation:\n{}", with.summary());
    assert!(with.fell.is_none(), "{:?}", with.fell);
    assert!(with.contact_losses.is_empty(), "{:?}", with.contact_losses);
    // Measured 0.0003 rad RMS and 0.0005 rad worst (knees under impedance, K = 61.2).
    assert!(with.tracking_rms_max < 0.005, "rms {}", with.tracking_rms_max);
    assert!(with.tracking_max < 0.01, "max {}", with.tracking_max);
    // The pelvis went down and came back: the crouch really happened.
    let (lo, hi) = series_range(&with.series.base_height);
    assert!(hi - lo > 0.03, "pelvis range {lo}..{hi}");

    let without = SimulationSettings {
        gravity_compensation: GravityCompensation::Off,
        ..Default::default()
    };
    let off = simulate(&robot, &flat(), &motion, &without).unwrap().0;
    eprintln!("thesis gains alone:\n{}", off.summary());
    eprintln!(
        "knee error with {:.4}, without {:.4}",
        knee_error(&with),
        knee_error(&off)
    );
    // Measured: the thesis gains alone let the knees sag ~0.29 rad and it falls (~1.7 s).
    assert!(knee_error(&off) > 0.1, "{}", knee_error(&off));
    assert!(off.fell.is_some());
}

/// Once an arm support phase begins the ankles self-position (eq. 4.32): here the planned
/// hand support never happens, which the report must call a contact loss, and the ankles
/// (no stiffness, damping and gravity feed-forward only) let the feet stay flat.
#[test]
fn ankles_self_position_after_an_arm_phase_and_a_missing_hand_is_a_loss() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let mut motion = common::hold_home(&robot, 3.0);
    motion.contact_phases.push(mcplan_trajectory::SupportInterval {
        contact: "LHand".into(),
        surface: "ground".into(),
        start: 1.0,
        end: motion.duration,
        position: [0.3, 0.2, 0.0],
    });
    // A light shove after the release: free ankles give, position-controlled ones do not.
    let settings = SimulationSettings {
        settle_time: 0.0,
        self_positioning: true,
        pushes: vec![Push {
            link: "DWYTorso".into(),
            force: [15.0, 0.0, 0.0],
            start: 1.5,
            duration: 0.2,
        }],
        ..Default::default()
    };
    let r = simulate(&robot, &flat(), &motion, &settings).unwrap().0;
    let held = simulate(
        &robot,
        &flat(),
        &motion,
        &SimulationSettings {
            self_positioning: false,
            ..settings.clone()
        },
    )
    .unwrap()
    .0;
    eprintln!("{}", r.summary());
    let ankle = |r: &SimulationReport| r.tracking.iter().find(|t| t.joint == "LAnkSag").unwrap().max;
    eprintln!(
        "ankle pitch error: self-positioning {:.4}, held {:.4}",
        ankle(&r),
        ankle(&held)
    );
    assert_eq!(r.self_positioning_from, Some(1.0));
    assert_eq!(held.self_positioning_from, None);
    assert!(ankle(&r) > 2.0 * ankle(&held));
    assert!(r.fell.is_none() && held.fell.is_none());
    // The hand never comes: the plan's clock waits for it `landing_wait`, then goes on, and
    // the hand is lost from then to the end.
    let wait = settings.landing_wait;
    assert_eq!(r.landing_waits.len(), 1, "{:?}", r.landing_waits);
    let w = &r.landing_waits[0];
    assert!(!w.touched && (w.duration - wait).abs() < 2e-3, "{w:?}");
    let loss = r
        .contact_losses
        .iter()
        .find(|l| l.contact == "LHand")
        .expect("hand loss");
    assert!(
        (loss.start - 1.0 - wait).abs() < 2e-3 && (loss.end - motion.duration - wait).abs() < 2e-3,
        "{loss:?}"
    );
    assert_eq!(r.contact_losses.len(), 1, "{:?}", r.contact_losses);
}

/// Standing on the box of the thesis scene is what the end of a climb looks like: a success.
#[test]
fn standing_on_the_box_is_a_success_and_on_the_ground_is_not() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let box_ = scene.obstacle("box").unwrap();
    let mut motion = common::hold_home(&robot, 1.0);
    let lift = |p: &mut [f64; 3]| {
        p[0] = box_.center[0];
        p[1] = box_.center[1];
        p[2] += box_.top_height();
    };
    lift(&mut motion.initial_configuration.base.position);
    motion.base.iter_mut().for_each(|b| lift(&mut b.position));
    for p in &mut motion.contact_phases {
        p.surface = box_.top().name;
    }
    let r = simulate(&robot, &scene, &motion, &SimulationSettings::default())
        .unwrap()
        .0;
    eprintln!("{}", r.summary());
    assert!(r.success, "{}", r.outcome);
    assert!(
        r.contact_losses.is_empty() && r.unplanned_contacts.is_empty(),
        "{:?} {:?}",
        r.contact_losses,
        r.unplanned_contacts
    );

    let on_ground = simulate(
        &robot,
        &scene,
        &common::hold_home(&robot, 1.0),
        &SimulationSettings::default(),
    )
    .unwrap()
    .0;
    assert!(!on_ground.success);
    assert!(on_ground.outcome.contains("ground"), "{}", on_ground.outcome);
}

/// Leaning forward over the toes, holding, and back, both feet planted: the soles must not
/// creep, so the base comes back where it started. (The creep measured on the thesis climb,
/// 2.5 cm in its first 40 s with rapier's default of no friction in the position-correcting
/// pass, does not show in this short lean with or without that fix; this pins the behaviour,
/// the climb is the evidence for the fix.)
#[test]
fn leaning_forward_and_back_leaves_the_feet_where_they_were() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let home = common::on_ground(&robot, &robot.home);
    let mut lean = robot.home.clone();
    for side in ["L", "R"] {
        let ankle = model.q_index(model.joint_id(&format!("{side}AnkSag")).unwrap());
        lean[ankle] -= 0.2;
    }
    let lean = common::on_ground(&robot, &lean);
    let motion = common::motion_through(&robot, &[home.clone(), lean.clone(), lean, home.clone()], 0.05, 5.0);
    let r = simulate(&robot, &flat(), &motion, &SimulationSettings::default())
        .unwrap()
        .0;
    eprintln!("{}", r.summary());
    assert!(r.fell.is_none());
    let dx = r.final_base_position[0] - home[0];
    let dy = r.final_base_position[1] - home[1];
    eprintln!("base displaced by ({dx:.4}, {dy:.4}) m");
    assert!(dx.abs() < 1.5e-3 && dy.abs() < 1.5e-3, "({dx}, {dy})");
    assert!(r.contact_losses.is_empty(), "{:?}", r.contact_losses);
}

/// A steady 20 N push on the torso, standing: the joint controllers give way (the impedance
/// knees have no integral term), and the CoM settles off its planned place; the CoM feedback
/// through the supports brings it back, to a fraction of the error, with both feet down.
#[test]
fn com_feedback_holds_the_com_against_a_steady_push() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::hold_home(&robot, 6.0);
    let run = |feedback: f64| {
        let settings = SimulationSettings {
            settle_time: 0.0,
            com_feedback_time: feedback,
            pushes: vec![Push {
                link: "DWYTorso".into(),
                force: [20.0, 0.0, 0.0],
                start: 1.0,
                duration: 5.0,
            }],
            ..Default::default()
        };
        let r = simulate(&robot, &flat(), &motion, &settings).unwrap().0;
        assert!(r.fell.is_none() && r.contact_losses.is_empty(), "{}", r.summary());
        // The CoM error over the last second of the push.
        let last: Vec<f64> = r
            .series
            .time
            .iter()
            .zip(&r.series.com_error)
            .filter(|(t, _)| **t > 5.0)
            .map(|(_, e)| *e)
            .collect();
        last.iter().fold(0.0, |m: f64, e| m.max(*e))
    };
    let (without, with) = (run(0.0), run(0.5));
    eprintln!(
        "CoM error under the push: {:.2} mm without feedback, {:.2} mm with",
        without * 1e3,
        with * 1e3
    );
    assert!(without > 2e-3, "the push moves the CoM: {without}");
    assert!(with < 0.25 * without, "{with} vs {without}");
}
