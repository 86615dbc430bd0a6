//! Malformed problems are errors, never panics: each is rejected with a one-line message that
//! names the culprit, both for [`IkProblem`]s built in code and for JSON problem files.

mod common;

use common::*;
use mcplan_geometry::{CollisionModel, ObstacleId, RobotShapeId, ShapeRef};
use mcplan_ik::spec::IkProblemSpec;
use mcplan_ik::{Axes, Clearance, ComPolygon, IkError, IkProblem, IkSolver, IkStatus, Task, TaskKind};
use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::{FrameId, JointId};
use nalgebra::{DVector, Vector2};
use serde_json::{Value, json};

/// A valid problem: both soles where they are at home, the left hand 5 cm forward.
fn valid() -> IkProblem {
    let robot = coman();
    let hand = frame(robot, "LHand");
    let mut tasks = feet_at(robot, &robot.home);
    tasks.push(Task::hard(TaskKind::FramePosition {
        frame: hand,
        target: position(&robot.model, &robot.home, hand) + Vec3::new(0.05, 0.0, 0.0),
        axes: Axes::XYZ,
    }));
    IkProblem {
        tasks,
        ..IkProblem::default()
    }
}

fn solve(problem: &IkProblem, seed: &DVector<f64>, cm: Option<&CollisionModel>) -> Result<IkStatus, IkError> {
    let model = &coman().model;
    IkSolver::new(model).solve(model, cm, problem, seed).map(|r| r.status)
}

/// The error of `problem` from home, checked to be one line mentioning every `culprits` entry.
fn error_of(problem: &IkProblem, cm: Option<&CollisionModel>, culprits: &[&str]) -> IkError {
    let e = solve(problem, &coman().home, cm).expect_err("a malformed problem is an error");
    check_message(&e.to_string(), culprits);
    e
}

fn check_message(message: &str, culprits: &[&str]) {
    assert!(!message.is_empty());
    assert_eq!(message.lines().count(), 1, "one-line message: {message:?}");
    for c in culprits {
        assert!(message.contains(c), "{message:?} should mention {c:?}");
    }
}

#[test]
fn the_valid_problem_solves() {
    assert_eq!(solve(&valid(), &coman().home, None).unwrap(), IkStatus::Converged);
}

#[test]
fn no_tasks() {
    let p = IkProblem::default();
    let e = error_of(&p, None, &["no task"]);
    assert!(matches!(e, IkError::NoTasks), "{e:?}");
}

#[test]
fn non_finite_targets() {
    let robot = coman();
    let hand = frame(robot, "LHand");
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut p = valid();
        p.tasks[2].kind = TaskKind::FramePosition {
            frame: hand,
            target: Vec3::new(0.1, bad, 0.2),
            axes: Axes::XYZ,
        };
        let e = error_of(&p, None, &["task 2", "frame_position", "target", "not finite"]);
        assert!(matches!(e, IkError::NonFinite(_)), "{e:?}");

        let mut p = valid();
        let TaskKind::FramePose { target, .. } = &mut p.tasks[1].kind else {
            unreachable!()
        };
        target.translation.vector.z = bad;
        let e = error_of(&p, None, &["task 1", "frame_pose", "target", "not finite"]);
        assert!(matches!(e, IkError::NonFinite(_)), "{e:?}");

        let mut p = valid();
        p.tasks.push(Task::soft(
            TaskKind::Posture {
                target: vec![(JointId(0), 0.1), (JointId(3), bad)],
            },
            1.0,
        ));
        let joint = coman().model.joint(JointId(3)).name.clone();
        let e = error_of(&p, None, &["task 3", "posture", &joint, "not finite"]);
        assert!(matches!(e, IkError::NonFinite(_)), "{e:?}");

        let mut p = valid();
        p.tasks.push(Task::soft(
            TaskKind::Com {
                target: Vec3::new(bad, 0.0, 0.0),
                axes: Axes::XY,
            },
            1.0,
        ));
        error_of(&p, None, &["task 3", "com", "not finite"]);

        let mut p = valid();
        p.tasks.push(Task::soft(
            TaskKind::BasePosition {
                target: Vec3::new(0.0, 0.0, bad),
                axes: Axes::XYZ,
            },
            1.0,
        ));
        error_of(&p, None, &["task 3", "base_position", "not finite"]);
    }
}

#[test]
fn non_finite_target_orientation() {
    let mut p = valid();
    let TaskKind::FramePose { target, .. } = &mut p.tasks[0].kind else {
        unreachable!()
    };
    let mut m = *target.rotation.matrix();
    m[(0, 1)] = f64::NAN;
    target.rotation = nalgebra::Rotation3::from_matrix_unchecked(m);
    let e = error_of(&p, None, &["task 0", "orientation", "not finite"]);
    assert!(matches!(e, IkError::NonFinite(_)), "{e:?}");
}

/// A rolling contact with a negative radius, a normal that is not unit or a non-finite
/// centre is refused with a message naming it.
#[test]
fn rolling_contact_tasks_are_checked() {
    let mut p = valid();
    let TaskKind::FramePose { frame, target } = p.tasks[0].kind.clone() else {
        unreachable!()
    };
    let rolling = |radius: f64, normal: Vec3, centre: Vec3| {
        Task::hard(TaskKind::RollingContact {
            frame,
            centre,
            rotation: target.rotation,
            radius,
            normal,
        })
    };
    let c = target.translation.vector;
    p.tasks.push(rolling(-0.01, Vec3::z(), c));
    error_of(&p, None, &["rolling_contact", "radius"]);
    *p.tasks.last_mut().unwrap() = rolling(0.05, Vec3::new(0.0, 0.0, 2.0), c);
    error_of(&p, None, &["rolling_contact", "normal"]);
    *p.tasks.last_mut().unwrap() = rolling(0.05, Vec3::z(), Vec3::new(f64::NAN, 0.0, 0.0));
    let e = error_of(&p, None, &["not finite"]);
    assert!(matches!(e, IkError::NonFinite(_)), "{e:?}");
    *p.tasks.last_mut().unwrap() = rolling(0.05, Vec3::z(), c);
    assert!(
        mcplan_ik::IkSolver::new(&coman().model)
            .solve(&coman().model, None, &p, &coman().home)
            .is_ok()
    );
}

/// The orientation task checks its frame, target and axes like the others.
#[test]
fn frame_orientation_tasks_are_checked_in_code_and_in_files() {
    let mut p = valid();
    let TaskKind::FramePose { frame, target } = p.tasks[0].kind.clone() else {
        unreachable!()
    };
    let mut m = *target.rotation.matrix();
    m[(2, 2)] = f64::INFINITY;
    p.tasks.push(Task::hard(TaskKind::FrameOrientation {
        frame,
        target: nalgebra::Rotation3::from_matrix_unchecked(m),
        axes: Axes::XYZ,
    }));
    let e = error_of(&p, None, &["orientation", "not finite"]);
    assert!(matches!(e, IkError::NonFinite(_)), "{e:?}");
    if let TaskKind::FrameOrientation { target: t, axes, .. } = &mut p.tasks.last_mut().unwrap().kind {
        *t = target.rotation;
        *axes = Axes([false, false, false]);
    }
    error_of(&p, None, &["frame_orientation", "no axis"]);

    let task = |q: Value, axes: &str| {
        let mut v = spec();
        v["tasks"]
            .as_array_mut()
            .unwrap()
            .push(json!({"kind": "frame_orientation", "frame": "LLowLeg", "quaternion_xyzw": q, "axes": axes, "priority": "soft", "weight": 1.0}));
        v
    };
    spec_error(&task(json!([0, 0, 0, 2]), "xy"), &["task 5", "not unit"]);
    spec_error(&task(json!([0, 0, 0, 1]), "xw"), &["task 5", "axes"]);
    let r = IkProblemSpec::from_json(&task(json!([0, 0, 0, 1]), "xy").to_string())
        .unwrap()
        .resolve(coman())
        .unwrap();
    assert_eq!(r.labels[5], "frame_orientation:LLowLeg");
    assert!(matches!(
        r.problem.tasks[5].kind,
        TaskKind::FrameOrientation {
            axes: Axes([true, true, false]),
            ..
        }
    ));
}

#[test]
fn seed_of_the_wrong_length() {
    let model = &coman().model;
    for len in [0, model.nq() - 1, model.nq() + 1] {
        let seed = DVector::zeros(len);
        let e = solve(&valid(), &seed, None).expect_err("wrong seed length");
        check_message(&e.to_string(), &["seed", &model.nq().to_string(), &len.to_string()]);
        assert!(matches!(e, IkError::Model(_)), "{e:?}");
    }
}

#[test]
fn non_finite_seed() {
    let home = &coman().home;
    for k in [0, 3, 7, home.len() - 1] {
        for bad in [f64::NAN, f64::INFINITY] {
            let mut seed = home.clone();
            seed[k] = bad;
            let e = solve(&valid(), &seed, None).expect_err("non-finite seed");
            check_message(&e.to_string(), &["seed", &format!("entry {k}"), "not finite"]);
            assert!(matches!(e, IkError::NonFinite(_)), "{e:?}");
        }
    }
}

#[test]
fn bad_soft_weights() {
    let robot = coman();
    for w in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let mut p = valid();
        p.tasks.push(Task::soft(
            TaskKind::Com {
                target: Vec3::zeros(),
                axes: Axes::XY,
            },
            w,
        ));
        let e = error_of(&p, None, &["task 3", "com", "weight"]);
        assert!(matches!(e, IkError::Invalid(_)), "{e:?}");
    }
    // The weight is checked whatever the kind.
    let mut p = valid();
    p.tasks[2] = Task::soft(p.tasks[2].kind.clone(), -0.5);
    error_of(&p, None, &["task 2", "frame_position", "weight", "-0.5"]);
    let _ = robot;
}

#[test]
fn bad_max_step_tolerance_and_activation() {
    for s in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let mut p = valid();
        p.constraints.max_step = s;
        let e = error_of(&p, None, &["max_step"]);
        assert!(matches!(e, IkError::Invalid(_)), "{e:?}");
    }
    for t in [0.0, -1e-6, f64::NAN] {
        let mut p = valid();
        p.tolerance = t;
        error_of(&p, None, &["tolerance"]);
    }
    for a in [-0.1, f64::NAN] {
        let mut p = valid();
        p.constraints.clearance_activation = a;
        error_of(&p, None, &["clearance_activation"]);
    }
}

#[test]
fn ids_out_of_range() {
    let model = &coman().model;
    let mut p = valid();
    let bad = model.frames.len();
    p.tasks[2].kind = TaskKind::FramePosition {
        frame: FrameId(bad),
        target: Vec3::zeros(),
        axes: Axes::XYZ,
    };
    error_of(&p, None, &["task 2", "frame id", &bad.to_string(), "out of range"]);

    let mut p = valid();
    p.tasks[0].kind = TaskKind::FramePose {
        frame: FrameId(usize::MAX),
        target: Iso3::identity(),
    };
    error_of(&p, None, &["task 0", "frame id", "out of range"]);

    let mut p = valid();
    let bad = model.joints.len();
    p.tasks.push(Task::soft(
        TaskKind::Posture {
            target: vec![(JointId(bad), 0.0)],
        },
        1.0,
    ));
    error_of(&p, None, &["task 3", "joint id", &bad.to_string(), "out of range"]);
}

#[test]
fn empty_axes_and_posture() {
    let robot = coman();
    let mut p = valid();
    p.tasks[2].kind = TaskKind::FramePosition {
        frame: frame(robot, "LHand"),
        target: Vec3::zeros(),
        axes: Axes([false; 3]),
    };
    error_of(&p, None, &["task 2", "no axis"]);
    let mut p = valid();
    p.tasks.push(Task::soft(
        TaskKind::Com {
            target: Vec3::zeros(),
            axes: Axes([false; 3]),
        },
        1.0,
    ));
    error_of(&p, None, &["task 3", "com", "no axis"]);
    let mut p = valid();
    p.tasks.push(Task::soft(TaskKind::Posture { target: vec![] }, 1.0));
    error_of(&p, None, &["task 3", "posture", "no joint"]);
}

#[test]
fn clearance_problems() {
    let model = &coman().model;
    let mut cm = CollisionModel::from_model(model).unwrap();
    let boxed = cm
        .add_obstacle(
            "box",
            Iso3::translation(1.0, 0.0, 0.5),
            &mcplan_model::shape::Geometry::Box {
                half_extents: Vec3::repeat(0.1),
            },
        )
        .unwrap();
    let forearm = ShapeRef::Robot(cm.shapes_of_link("LForearm").next().unwrap());
    let pair = |a, b, margin| Clearance { a, b, margin };

    let mut p = valid();
    p.constraints.clearance = vec![pair(forearm, ShapeRef::Obstacle(boxed), 0.02)];
    let e = error_of(&p, None, &["clearance", "collision model"]);
    assert!(matches!(e, IkError::NoCollisionModel), "{e:?}");
    // With the model it solves.
    assert_eq!(solve(&p, &coman().home, Some(&cm)).unwrap(), IkStatus::Converged);

    let mut p = valid();
    p.constraints.clearance = vec![pair(forearm, ShapeRef::Obstacle(boxed), f64::NAN)];
    error_of(&p, Some(&cm), &["clearance margin", "not finite"]);

    let mut p = valid();
    p.constraints.clearance = vec![pair(forearm, ShapeRef::Obstacle(ObstacleId(7)), 0.02)];
    error_of(
        &p,
        Some(&cm),
        &["clearance shape", "Obstacle", "7", "not in the collision model"],
    );
    let mut p = valid();
    let n = cm.robot_shapes().len();
    p.constraints.clearance = vec![pair(ShapeRef::Robot(RobotShapeId(n)), forearm, 0.02)];
    error_of(
        &p,
        Some(&cm),
        &["clearance shape", &n.to_string(), "not in the collision model"],
    );
}

#[test]
fn non_finite_com_polygon() {
    let mut polygon = ComPolygon::from_ccw_vertices(
        &[
            Vector2::new(-0.1, -0.1),
            Vector2::new(0.1, -0.1),
            Vector2::new(0.0, 0.1),
        ],
        0.0,
    )
    .unwrap();
    polygon.offsets[1] = f64::NAN;
    let mut p = valid();
    p.constraints.com_polygon = Some(polygon.clone());
    error_of(&p, None, &["com polygon", "not finite"]);
    polygon.offsets.pop();
    p.constraints.com_polygon = Some(polygon);
    error_of(&p, None, &["com polygon", "length"]);
}

#[test]
fn com_polygon_construction_rejects_bad_loops() {
    let v = |x, y| Vector2::new(x, y);
    let ccw = [v(0.0, 0.0), v(1.0, 0.0), v(1.0, 1.0), v(0.0, 1.0)];
    let p = ComPolygon::from_ccw_vertices(&ccw, 0.1).expect("a ccw square");
    assert!((p.signed_distance(&v(0.5, 0.5)) + 0.4).abs() < 1e-12);
    assert!(p.contains(&v(0.85, 0.5), 1e-12) && !p.contains(&v(0.95, 0.5), 1e-12));
    let mut cw = ccw;
    cw.reverse();
    assert_eq!(ComPolygon::from_ccw_vertices(&cw, 0.0), None, "clockwise");
    assert_eq!(ComPolygon::from_ccw_vertices(&ccw[..2], 0.0), None, "two vertices");
    assert_eq!(ComPolygon::from_ccw_vertices(&[], 0.0), None, "empty");
    let repeated = [v(0.0, 0.0), v(1.0, 0.0), v(1.0, 0.0), v(0.0, 1.0)];
    assert_eq!(ComPolygon::from_ccw_vertices(&repeated, 0.0), None, "zero-length edge");
    let bowtie = [v(0.0, 0.0), v(1.0, 1.0), v(1.0, 0.0), v(0.0, 1.0)];
    assert_eq!(ComPolygon::from_ccw_vertices(&bowtie, 0.0), None, "self-intersecting");
    let nan = [v(0.0, 0.0), v(f64::NAN, 0.0), v(0.0, 1.0)];
    assert_eq!(ComPolygon::from_ccw_vertices(&nan, 0.0), None, "NaN vertex");
}

// ---- Problem files ----

/// A valid problem file, as JSON to be broken.
fn spec() -> Value {
    json!({
        "robot": "coman",
        "obstacles": [{"name": "box", "size": [0.2, 0.2, 0.2], "position": [0.6, 0.0, 0.1]}],
        "tasks": [
            {"kind": "frame_pose", "frame": "LFoot", "target": {"position": [0.0049, 0.0726, 0.0], "quaternion_xyzw": [0, 0, 0, 1]}, "priority": "hard"},
            {"kind": "frame_position", "frame": "LHand", "target": [0.1, 0.2, 0.5], "axes": "xz", "priority": "hard"},
            {"kind": "com", "target": [0.0, 0.0], "priority": "soft", "weight": 1.0},
            {"kind": "posture", "target": {"WaistSag": 0.0}, "priority": "soft", "weight": 0.01},
            {"kind": "base_position", "target": [0.0, 0.0, 0.5], "axes": "z", "priority": "soft", "weight": 1.0}
        ],
        "constraints": {
            "com_polygon": [[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]],
            "clearance": [{"a": "LForearm", "b": "box", "margin": 0.02}]
        }
    })
}

/// The parse or resolve error of `v`, checked to be one line mentioning every `culprits` entry.
fn spec_error(v: &Value, culprits: &[&str]) -> String {
    let text = v.to_string();
    let message = match IkProblemSpec::from_json(&text) {
        Err(e) => e.to_string(),
        Ok(s) => s
            .resolve(coman())
            .expect_err("a malformed problem file is an error")
            .to_string(),
    };
    check_message(&message, culprits);
    message
}

fn with(path: &[&str], value: Value) -> Value {
    let mut v = spec();
    let mut at = &mut v;
    for key in path {
        at = match key.parse::<usize>() {
            Ok(i) => &mut at[i],
            Err(_) => &mut at[*key],
        };
    }
    *at = value;
    v
}

#[test]
fn the_valid_file_resolves_and_solves() {
    let robot = coman();
    let r = IkProblemSpec::from_json(&spec().to_string())
        .unwrap()
        .resolve(robot)
        .unwrap();
    assert_eq!(
        r.labels,
        [
            "frame_pose:LFoot",
            "frame_position:LHand",
            "com",
            "posture",
            "base_position"
        ]
    );
    assert_eq!(r.problem.tasks.len(), 5);
    assert_eq!(r.problem.constraints.clearance.len(), 1);
    assert!(matches!(
        r.problem.tasks[1].kind,
        TaskKind::FramePosition {
            axes: Axes([true, false, true]),
            ..
        }
    ));
    assert_eq!(r.seed, robot.home);
    let model = &robot.model;
    IkSolver::new(model)
        .solve(model, r.collisions.as_ref(), &r.problem, &r.seed)
        .unwrap();
}

#[test]
fn unknown_names() {
    spec_error(
        &with(&["tasks", "1", "frame"], json!("LHnad")),
        &["task 1", "unknown frame", "LHnad"],
    );
    spec_error(
        &with(&["tasks", "3", "target"], json!({"WaistSagg": 0.1})),
        &["task 3", "unknown joint", "WaistSagg"],
    );
    spec_error(
        &with(&["constraints", "clearance", "0", "b"], json!("boxx")),
        &["clearance[0]", "boxx"],
    );
    spec_error(
        &with(&["constraints", "clearance", "0", "a"], json!("LForarm")),
        &["clearance[0]", "LForarm"],
    );
    // A link without collision shapes cannot be kept clear either.
    spec_error(
        &with(&["constraints", "clearance", "0", "a"], json!("l_wrist")),
        &["clearance[0]", "l_wrist"],
    );
    spec_error(
        &with(&["seed"], json!({"joints": {"LKneeSagg": 0.3}})),
        &["seed", "LKneeSagg"],
    );
}

#[test]
fn unknown_keys_and_kinds() {
    let mut v = spec();
    let task = v["tasks"][1].as_object_mut().unwrap();
    let f = task.remove("frame").unwrap();
    task.insert("frme".into(), f);
    spec_error(&v, &["frme"]);
    spec_error(&with(&["tasks", "0", "targett"], json!(1)), &["targett"]);
    spec_error(
        &with(&["tasks", "0", "target", "orientation"], json!(1)),
        &["orientation"],
    );
    spec_error(&with(&["tasks", "2", "kind"], json!("momentum")), &["momentum"]);
    spec_error(&with(&["tasks", "2", "priority"], json!("medium")), &["medium"]);
    spec_error(&with(&["constraints", "joint_limit"], json!(false)), &["joint_limit"]);
    spec_error(&with(&["obstacles", "0", "colour"], json!("red")), &["colour"]);
    // Unknown top-level keys are ignored (ids, descriptions).
    let v = with(&["comment"], json!("fine"));
    IkProblemSpec::from_json(&v.to_string())
        .unwrap()
        .resolve(coman())
        .unwrap();
}

#[test]
fn priorities_and_weights() {
    let mut v = spec();
    v["tasks"][2].as_object_mut().unwrap().remove("weight");
    spec_error(&v, &["task 2", "soft", "weight"]);
    spec_error(
        &with(&["tasks", "0", "weight"], json!(1.0)),
        &["task 0", "hard", "weight"],
    );
    for w in [json!(0.0), json!(-2.0)] {
        spec_error(&with(&["tasks", "3", "weight"], w), &["task 3", "weight"]);
    }
}

#[test]
fn bad_axes() {
    for axes in ["xq", "", "xx", "X", "x y"] {
        let m = spec_error(&with(&["tasks", "1", "axes"], json!(axes)), &["task 1", "axes"]);
        if !axes.is_empty() {
            assert!(m.contains(&format!("{axes:?}")), "{m}");
        }
    }
    spec_error(&with(&["tasks", "4", "axes"], json!("w")), &["task 4", "axes", "\"w\""]);
}

#[test]
fn bad_targets() {
    for n in [0, 1, 4] {
        spec_error(
            &with(&["tasks", "2", "target"], json!(vec![0.0; n])),
            &["task 2", "com target", &format!("{n} entries")],
        );
    }
    // serde names no field inside a tagged task, only the position in the text.
    spec_error(
        &with(&["tasks", "1", "target"], json!([0.1, 0.2])),
        &["invalid length 2", "column"],
    );
    spec_error(&with(&["tasks", "1", "target"], json!("up")), &["up"]);
    spec_error(
        &with(&["tasks", "0", "target", "quaternion_xyzw"], json!([0, 0, 0, 2])),
        &["task 0", "quaternion", "not unit"],
    );
    spec_error(
        &with(&["tasks", "0", "target", "quaternion_xyzw"], json!([0, 0, 0, 0])),
        &["task 0", "quaternion", "not unit"],
    );
    spec_error(
        &with(&["tasks", "3", "target"], json!({})),
        &["task 3", "posture", "no joint"],
    );
}

#[test]
fn bad_com_polygons() {
    spec_error(
        &with(&["constraints", "com_polygon"], json!([[0, 0], [1, 0]])),
        &["com_polygon", "≥ 3"],
    );
    spec_error(
        &with(&["constraints", "com_polygon"], json!([[0, 0], [0, 1], [1, 1], [1, 0]])),
        &["com_polygon", "counter-clockwise"],
    );
    // A three-entry vertex: serde_json reports the extra entry as "trailing characters" at its
    // position (misleading wording, but one line with a position).
    spec_error(
        &with(&["constraints", "com_polygon"], json!([[0, 0, 0]])),
        &["line 1 column"],
    );
    spec_error(
        &with(&["constraints", "com_polygon"], json!([[0, 0], [1], [0, 1]])),
        &["invalid length 1"],
    );
    spec_error(&with(&["constraints", "com_margin"], json!("wide")), &["wide"]);
}

#[test]
fn bad_obstacles() {
    spec_error(
        &with(&["obstacles", "0", "size"], json!([0.2, 0.0, 0.2])),
        &["obstacle", "box", "size"],
    );
    spec_error(
        &with(&["obstacles", "0", "quaternion_xyzw"], json!([1, 1, 0, 0])),
        &["obstacle", "box", "quaternion", "not unit"],
    );
    let mut v = spec();
    let dup = v["obstacles"][0].clone();
    v["obstacles"].as_array_mut().unwrap().push(dup);
    spec_error(&v, &["box"]);
}

#[test]
fn malformed_json() {
    for (text, culprit) in [
        ("", "EOF"),
        ("{", "EOF"),
        ("[1, 2]", "invalid type"),
        ("{\"robot\": \"coman\"}", "tasks"),
        ("{\"robot\": \"coman\", \"tasks\": [}", "line 1"),
        (
            "{\"robot\": \"coman\", \"tasks\": [{\"kind\": \"com\", \"target\": [1e999], \"priority\": \"hard\"}]}",
            "number out of range",
        ),
    ] {
        let e = IkProblemSpec::from_json(text).expect_err(text).to_string();
        check_message(&e, &[culprit]);
    }
}

/// Files that parse and resolve but cannot be solved fail at solve time, with the reason.
#[test]
fn solver_rejects_what_resolve_lets_through() {
    let robot = coman();
    let model = &robot.model;
    for (v, culprit) in [
        (with(&["constraints", "max_step"], json!(0.0)), "max_step"),
        (with(&["constraints", "max_step"], json!(-1.0)), "max_step"),
        (with(&["tolerance"], json!(0.0)), "tolerance"),
        (with(&["tasks"], json!([])), "no task"),
    ] {
        let r = IkProblemSpec::from_json(&v.to_string())
            .unwrap()
            .resolve(robot)
            .unwrap();
        let e = IkSolver::new(model)
            .solve(model, r.collisions.as_ref(), &r.problem, &r.seed)
            .expect_err(culprit);
        check_message(&e.to_string(), &[culprit]);
    }
}
