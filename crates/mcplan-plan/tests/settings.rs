//! Planner settings as a file: partial files keep the defaults, bad values are named by
//! their path, and each stage refuses bad settings before it starts.

use mcplan_plan::{
    ContactSequence, KeyFrames, PlanSettings, PlanningContext, ValidationSettings, Workspace, plan_keyframes,
    plan_motion,
};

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
    // The ellipse fit by name; a name that is none of them says which there are.
    let s: PlanSettings = serde_json::from_str(r#"{"motion": {"ellipse_fit": "inscribed"}}"#).unwrap();
    assert_eq!(s.motion.ellipse_fit, mcplan_plan::EllipseFit::Inscribed);
    assert_eq!(
        PlanSettings::default().motion.ellipse_fit,
        mcplan_plan::EllipseFit::LeastSquares
    );
    let e = serde_json::from_str::<PlanSettings>(r#"{"motion": {"ellipse_fit": "circle"}}"#).unwrap_err();
    assert!(
        e.to_string().contains("least_squares") && e.to_string().contains("inscribed"),
        "{e}"
    );
}

#[test]
fn the_validation_limit_follows_the_trajectory_unless_given() {
    let read = |text: &str| PlanSettings::from_json_value(serde_json::from_str(text).unwrap()).unwrap();
    let fast = read(r#"{"motion": {"trajectory": {"max_velocity": 0.1}}}"#);
    assert_eq!(fast.validation.max_velocity, 0.1);
    let own = read(r#"{"motion": {"trajectory": {"max_velocity": 0.1}}, "validation": {"max_velocity": 0.05}}"#);
    assert_eq!(own.validation.max_velocity, 0.05);
    assert_eq!(read("{}"), PlanSettings::default());
    let typo = serde_json::from_str(r#"{"motion": {"trajectry": {}}}"#).unwrap();
    assert!(PlanSettings::from_json_value(typo).is_err());
}

#[test]
fn bad_values_are_named_and_refused_by_the_stages() {
    type Spoil = fn(&mut PlanSettings);
    // Each case: the path its error must name (the key as a file spells it), and what it must
    // say the value should be.
    let cases: [(&str, &str, Spoil); 20] = [
        ("keyframes.learning_rate", "positive", |s| {
            s.keyframes.learning_rate = 0.0
        }),
        ("keyframes.clearance", "non-negative", |s| {
            s.keyframes.clearance = f64::NAN
        }),
        ("keyframes.support_angle_deg", "between 0 and 90", |s| {
            s.keyframes.support_angle_deg = 90.0
        }),
        ("keyframes.cone_facets", "between 3 and 64", |s| {
            s.keyframes.cone_facets = 1_000_000
        }),
        ("keyframes.max_iterations", "between 0 and 100000", |s| {
            s.keyframes.max_iterations = usize::MAX
        }),
        ("keyframes.ik.tolerance", "positive", |s| s.keyframes.ik.tolerance = 0.0),
        ("motion.ik.tolerance", "positive", |s| s.motion.ik.tolerance = f64::NAN),
        ("motion.arc.min_control_points", "between 2 and 1000", |s| {
            s.motion.arc.min_control_points = 1
        }),
        ("motion.arc.min_control_points", "between 2 and 1000", |s| {
            s.motion.arc.min_control_points = 1_000_000_000_000_000_000
        }),
        ("motion.arc.max_spacing", "at least 0.001", |s| {
            s.motion.arc.max_spacing = 1e-300
        }),
        ("motion.arc.max_offset_rounds", "between 0 and 100", |s| {
            s.motion.arc.max_offset_rounds = 1 << 40
        }),
        ("motion.centring_margin", "non-negative", |s| {
            s.motion.centring_margin = -0.01
        }),
        ("motion.break_margin", "non-negative", |s| s.motion.break_margin = -0.02),
        ("motion.free_clearance", "non-negative", |s| {
            s.motion.free_clearance = -1e-3
        }),
        ("motion.ik.max_iterations", "between 1 and 100000", |s| {
            s.motion.ik.max_iterations = 0
        }),
        ("motion.trajectory.min_segment_duration", "positive", |s| {
            s.motion.trajectory.min_segment_duration = f64::INFINITY
        }),
        ("motion.trajectory.max_velocity", "positive", |s| {
            s.motion.trajectory.max_velocity = 0.0
        }),
        ("validation.max_contact_slip", "non-negative", |s| {
            s.validation.max_contact_slip = -0.1
        }),
        ("validation.off_surface", "non-negative", |s| {
            s.validation.off_surface = f64::NAN
        }),
        ("validation.rate_hz", "at most 10000", |s| s.validation.rate_hz = 1e9),
    ];
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    // The defaults pass every stage's check (so a refusal below is the spoiled value's).
    let defaults = PlanSettings::default();
    defaults.validate().unwrap();
    // Each stage checks its settings before it reads its input: given none, it returns an
    // empty answer or its own complaint about the input.
    let ctx = PlanningContext::new(&robot, &scene).unwrap();
    let mut ws = Workspace::new(&robot.model);
    let mut empty = ContactSequence::from_toml(include_str!("../../../demos/climb_box.toml")).unwrap();
    empty.states.clear();
    let no_keyframes = KeyFrames {
        schema_version: Default::default(),
        robot: "coman".into(),
        settings: defaults.keyframes,
        states: Vec::new(),
    };
    assert!(
        plan_keyframes(
            &ctx,
            &mut ws,
            &empty,
            &defaults.keyframes,
            &ValidationSettings::default()
        )
        .is_ok()
    );
    let e = plan_motion(
        &ctx,
        &mut ws,
        &no_keyframes,
        &defaults.motion,
        &ValidationSettings::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("no stable key-frame"), "{e}");
    for (path, must, spoil) in cases {
        let mut s = PlanSettings::default();
        spoil(&mut s);
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains(&format!("setting {path} must be")), "{path}: {e}");
        assert!(e.contains(must), "{path}: {e}");
        if path.starts_with("keyframes") {
            let e = plan_keyframes(&ctx, &mut ws, &empty, &s.keyframes, &ValidationSettings::default())
                .expect_err(path)
                .to_string();
            assert!(e.contains(path), "{path}: {e}");
        }
        if path.starts_with("motion") {
            let e = plan_motion(&ctx, &mut ws, &no_keyframes, &s.motion, &ValidationSettings::default())
                .expect_err(path)
                .to_string();
            assert!(e.contains(path), "{path}: {e}");
        }
        if path.starts_with("validation") {
            assert!(s.validation.validate().is_err(), "{path}");
        }
    }
}

/// `transitions.json` as written before the format version (a bare array) reads as 1.0; a
/// file of another major version is refused by name.
#[test]
fn transitions_files_of_every_1_x_form_read() {
    use mcplan_plan::TransitionsFile;
    let bare: TransitionsFile = serde_json::from_str("[]").unwrap();
    let versioned: TransitionsFile = serde_json::from_str(r#"{"schema_version": "1.0", "transitions": []}"#).unwrap();
    assert_eq!(bare, versioned);
    let newer: TransitionsFile =
        serde_json::from_str(r#"{"schema_version": "1.3", "transitions": [], "added_later": 1}"#).unwrap();
    assert_eq!(newer, bare);
    let e = serde_json::from_str::<TransitionsFile>(r#"{"schema_version": "2.0", "transitions": []}"#).unwrap_err();
    assert!(e.to_string().contains("schema_version 2.0 is not readable"), "{e}");
}
