//! `mcplan simulate --plan DIR`: bad plan folders are one-line errors; a good one writes
//! simulation.json, simulation.svg and simulation_trajectory.csv.

mod util;

use mcplan_trajectory::{
    BasePlacement, Motion, NamedConfiguration, SupportInterval, Trajectory, TrajectorySettings, WaypointKind,
    WaypointLabel,
};
use util::Sandbox;

const FLAT: &str = "[ground]\nheight = 0.0\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n";

/// COMAN's home posture held for `seconds`, both feet planned on the ground.
fn hold_home(seconds: f64) -> Motion {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
    let q = &robot.home;
    let joints: Vec<f64> = q.as_slice()[model.base_nq()..].to_vec();
    let settings = TrajectorySettings {
        max_velocity: 0.05,
        min_segment_duration: seconds,
    };
    let trajectory = Trajectory::through(names.clone(), vec![joints.clone(), joints.clone()], &settings).unwrap();
    let base = BasePlacement {
        position: [q[0], q[1], q[2]],
        quaternion_xyzw: [q[3], q[4], q[5], q[6]],
    };
    let duration = trajectory.duration();
    Motion {
        schema_version: Default::default(),
        robot: "coman".into(),
        duration,
        initial_configuration: NamedConfiguration {
            base,
            joints: names.into_iter().zip(joints).collect(),
        },
        trajectory,
        base: vec![base; 2],
        labels: vec![
            WaypointLabel {
                kind: WaypointKind::KeyFrame,
                state: 0
            };
            2
        ],
        contact_phases: ["LFoot", "RFoot"]
            .iter()
            .map(|c| SupportInterval {
                contact: c.to_string(),
                surface: "ground".into(),
                start: 0.0,
                end: duration,
                position: [0.0; 3],
            })
            .collect(),
    }
}

#[test]
fn missing_or_malformed_plan_folders_are_one_line_errors() {
    let s = Sandbox::new();
    let line = s.run(&["simulate", "--plan", "nowhere"]).error_line().to_string();
    assert!(line.starts_with("mcplan: plan folder nowhere does not exist"), "{line}");

    let file = s.write("file.txt", "x");
    let line = s
        .run(&["simulate", "--plan", file.to_str().unwrap()])
        .error_line()
        .to_string();
    assert!(line.contains("is not a directory"), "{line}");

    std::fs::create_dir_all(s.path("empty")).unwrap();
    let line = s.run(&["simulate", "--plan", "empty"]).error_line().to_string();
    assert!(line.contains("has no motion.json"), "{line}");

    s.write("bad/motion.json", "{\"robot\": \"coman\", \"duration\": ");
    let line = s.run(&["simulate", "--plan", "bad"]).error_line().to_string();
    assert!(line.contains("is not a valid motion"), "{line}");

    let mut wrong = hold_home(0.2);
    wrong.robot = "asimo".into();
    s.write("wrong_robot/motion.json", &serde_json::to_string(&wrong).unwrap());
    let line = s.run(&["simulate", "--plan", "wrong_robot"]).error_line().to_string();
    assert!(line.contains("unknown robot \"asimo\""), "{line}");

    let mut joint = hold_home(0.2);
    joint.trajectory.joint_names[0] = "Tail".into();
    s.write("wrong_joint/motion.json", &serde_json::to_string(&joint).unwrap());
    let line = s.run(&["simulate", "--plan", "wrong_joint"]).error_line().to_string();
    assert!(line.contains("unknown joint \"Tail\""), "{line}");

    s.write("ok/motion.json", &serde_json::to_string(&hold_home(0.2)).unwrap());
    let line = s
        .run(&["simulate", "--plan", "ok", "--engine", "ode"])
        .error_line()
        .to_string();
    assert!(line.contains("unknown engine \"ode\""), "{line}");
    let line = s
        .run(&["simulate", "--plan", "ok", "--scene", "moon"])
        .error_line()
        .to_string();
    assert!(line.contains("unknown scene \"moon\""), "{line}");
    s.write(
        "bad_scene/motion.json",
        &serde_json::to_string(&hold_home(0.2)).unwrap(),
    );
    s.write("bad_scene/scene.toml", &FLAT.replace("friction = 0.8", "friction = -1"));
    let line = s.run(&["simulate", "--plan", "bad_scene"]).error_line().to_string();
    assert!(line.contains("friction"), "{line}");

    // Settings out of range or of the wrong type: one line naming the setting.
    for (file, text, needles) in [
        ("bad_settings.json", "{\"rate_hz\": -5}", &["rate_hz"][..]),
        (
            "bad_feedback.json",
            "{\"com_feedback_time\": -0.5}",
            &["com_feedback_time"],
        ),
        (
            "bad_seeking.json",
            "{\"contact_seeking_speed\": \"fast\"}",
            &["settings", "expected f64"],
        ),
        (
            "negative_seeking.json",
            "{\"contact_seeking_speed\": -0.01}",
            &["contact_seeking_speed"],
        ),
        (
            "bad_holding.json",
            "{\"load_holding_gain\": -1e-3}",
            &["load_holding_gain"],
        ),
        ("infinite_holding.json", "{\"load_holding_gain\": 1e999}", &["settings"]),
        ("bad_wait.json", "{\"landing_wait\": -1}", &["landing_wait"]),
        (
            "bad_geometry.json",
            "{\"collision_geometry\": \"spheres\"}",
            &["spheres", "capsules"],
        ),
    ] {
        let bad = s.write(file, text);
        let line = s
            .run(&["simulate", "--plan", "ok", "--settings", bad.to_str().unwrap()])
            .error_line()
            .to_string();
        assert!(needles.iter().all(|n| line.contains(n)), "{file}: {line}");
    }
    // Longer than a simulation may run (issue 23; 3601 s and the 1 s of settling): refused
    // before the engine is built.
    s.write("long/motion.json", &serde_json::to_string(&hold_home(3601.0)).unwrap());
    let line = s.run(&["simulate", "--plan", "long"]).error_line().to_string();
    assert!(
        line.contains("3602 s of motion, landing waits and settling is more than the simulator's 3600 s"),
        "{line}"
    );
    assert!(!s.path("long/simulation.json").exists());
    let typo = s.write("typo_settings.json", "{\"gravity\": \"off\"}");
    let line = s
        .run(&["simulate", "--plan", "ok", "--settings", typo.to_str().unwrap()])
        .error_line()
        .to_string();
    assert!(line.contains("settings") && line.contains("gravity"), "{line}");
}

#[test]
fn a_plan_folder_is_simulated_and_its_results_written() {
    let s = Sandbox::new();
    s.write("plan/motion.json", &serde_json::to_string(&hold_home(0.5)).unwrap());
    s.write("plan/scene.toml", FLAT);
    let out = s
        .run(&["simulate", "--plan", "plan", "--out", "results"])
        .ok()
        .to_string();
    assert!(out.contains("stood to the end"), "{out}");
    assert!(out.contains("scene: plan/scene.toml"), "{out}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(s.path("results/simulation.json")).unwrap()).unwrap();
    assert!(json["fell"].is_null(), "{}", json["fell"]);
    assert_eq!(json["success"], false);
    assert_eq!(json["contact_losses"].as_array().unwrap().len(), 0);
    let svg = std::fs::read_to_string(s.path("results/simulation.svg")).unwrap();
    assert!(svg.contains("<svg"));

    // The simulated configurations: one row per plotted time, base then joints by name.
    let csv = std::fs::read_to_string(s.path("results/simulation_trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let robot = mcplan_robot::builtin("coman").unwrap();
    let names: Vec<&str> = robot.model.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        header[..8],
        [
            "time", "base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"
        ]
    );
    assert_eq!(header[8..], names[..]);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let times = json["series"]["time"].as_array().unwrap();
    assert_eq!(rows.len(), times.len());
    for (row, t) in rows.iter().zip(times) {
        assert_eq!(row.len(), header.len());
        assert_eq!(row[0], t.as_f64().unwrap());
        let quat = (row[4] * row[4] + row[5] * row[5] + row[6] * row[6] + row[7] * row[7]).sqrt();
        assert!((quat - 1.0).abs() < 1e-9, "{quat}");
    }
    // It ends where the report says the base ended, and the robot held its home posture.
    let last = rows.last().unwrap();
    let end = json["final_base_position"].as_array().unwrap();
    for k in 0..3 {
        assert!(
            (last[1 + k] - end[k].as_f64().unwrap()).abs() < 1e-3,
            "{last:?} vs {end:?}"
        );
    }
    let home = &robot.home.as_slice()[robot.model.base_nq()..];
    // The first row is the initial configuration, base and joints each in its named column
    // (home's joint angles are distinct enough that a shuffled column would show).
    let first = &rows[0];
    let q0 = robot.home.as_slice();
    let off = first[1..]
        .iter()
        .zip(q0)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(
        off < 1e-3,
        "the first row is {off} from the initial configuration: {first:?}"
    );
    let worst = last[8..]
        .iter()
        .zip(home)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.01, "the joints left home by {worst} rad");

    // The contact forces: one row per plotted time, a column per contact that carried any;
    // standing still, the soles carry the robot's weight.
    let csv = std::fs::read_to_string(s.path("results/simulation_forces.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    assert!(header.contains(&"LFoot") && header.contains(&"RFoot"), "{header:?}");
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), times.len());
    let late: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] > 0.25)
        .map(|r| r[1..].iter().sum())
        .collect();
    let mean = late.iter().sum::<f64>() / late.len() as f64;
    let weight = robot.model.mass() * 9.81;
    assert!(
        (mean - weight).abs() < 0.02 * weight,
        "{mean} N carried, weight {weight} N"
    );
}

#[test]
fn settings_switch_off_gravity_compensation_and_the_thesis_gains_alone_fall() {
    let s = Sandbox::new();
    s.write("plan/motion.json", &serde_json::to_string(&hold_home(2.5)).unwrap());
    s.write("plan/scene.toml", FLAT);
    let off = s.write("off.json", "{\"gravity_compensation\": \"off\", \"settle_time\": 0.0}");
    let out = s
        .run(&["simulate", "--plan", "plan", "--settings", off.to_str().unwrap()])
        .ok()
        .to_string();
    assert!(out.contains("fell at"), "{out}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(s.path("plan/simulation.json")).unwrap()).unwrap();
    assert_eq!(json["settings"]["gravity_compensation"], "off");
    assert!(json["fell"]["time"].as_f64().unwrap() < 2.5);
}
