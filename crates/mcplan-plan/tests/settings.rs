//! Planner settings as a file: partial files keep the defaults, bad values are named by
//! their path, and each stage refuses bad settings before it starts.

use mcplan_plan::{KeyFramePlanner, MotionPlanner, PlanSettings};

#[test]
fn a_partial_file_keeps_every_other_default() {
    let s: PlanSettings = serde_json::from_str(r#"{"motion": {"arc": {"safety_height": 0.08}}}"#).unwrap();
    let mut expected = PlanSettings::default();
    expected.motion.arc.safety_height = 0.08;
    assert_eq!(s, expected);
    s.validate().unwrap();
    // What is written reads back the same.
    let text = serde_json::to_string(&s).unwrap();
    assert_eq!(serde_json::from_str::<PlanSettings>(&text).unwrap(), s);
    assert!(serde_json::from_str::<PlanSettings>(r#"{"keyframes": {"learning_rat": 0.1}}"#).is_err());
}

#[test]
fn bad_values_are_named_and_refused_by_the_stages() {
    type Spoil = fn(&mut PlanSettings);
    let cases: [(&str, Spoil); 8] = [
        ("keyframes.learning_rate", |s| s.keyframes.learning_rate = 0.0),
        ("keyframes.clearance", |s| s.keyframes.clearance = f64::NAN),
        ("keyframes.support_angle_deg", |s| s.keyframes.support_angle_deg = 90.0),
        ("motion.arc.min_control_points", |s| s.motion.arc.min_control_points = 1),
        ("motion.free_clearance", |s| s.motion.free_clearance = -1e-3),
        ("motion.ik_max_iterations", |s| s.motion.ik_max_iterations = 0),
        ("motion.trajectory", |s| {
            s.motion.trajectory.min_segment_duration = f64::INFINITY
        }),
        ("validation.max_contact_slip", |s| s.validation.max_contact_slip = -0.1),
    ];
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    for (path, spoil) in cases {
        let mut s = PlanSettings::default();
        spoil(&mut s);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains(path), "{path}: {e}");
        if path.starts_with("keyframes") {
            assert!(KeyFramePlanner::new(&robot, &scene, s.keyframes).is_err(), "{path}");
        }
        if path.starts_with("motion") {
            assert!(MotionPlanner::new(&robot, &scene, s.motion).is_err(), "{path}");
        }
    }
}
