//! `mcplan ik`: the example problems solved through the binary (output checked by forward
//! kinematics of the printed configuration), and every kind of bad input failing with one
//! line on stderr and nothing on stdout.

mod util;

use mcplan_robot::ModelConfiguration;
use std::path::PathBuf;

use mcplan_model::{Data, forward_kinematics};
use mcplan_robot::Configuration;
use serde_json::Value;
use util::Sandbox;

fn example(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/ik")).join(format!("{name}.json"))
}

fn lines(out: &str) -> Vec<Value> {
    out.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

/// Checks one output line against its problem file: status, shape of the configuration, and
/// every hard task met, by the printed residuals and by FK of the printed configuration.
fn check_solution(robot: &mcplan_robot::Robot, problem: &Value, line: &Value) {
    let name = line["problem"].as_str().unwrap();
    assert_eq!(line["status"], "converged", "{name}: {line}");
    assert!(line["iterations"].as_u64().unwrap() >= 1, "{name}");
    assert!(line["solve_time_us"].as_f64().unwrap() > 0.0, "{name}");
    let config = &line["configuration"];
    assert_eq!(config["joints"].as_object().unwrap().len(), 23, "{name}");
    assert_eq!(config["base"]["position"].as_array().unwrap().len(), 3);
    let quat: Vec<f64> = config["base"]["quaternion_xyzw"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(quat.len(), 4);
    assert!(
        (quat.iter().map(|v| v * v).sum::<f64>() - 1.0).abs() < 1e-9,
        "{name}: {quat:?}"
    );

    let configuration: Configuration = serde_json::from_value(config.clone()).unwrap();
    let q = configuration.to_q(&robot.model).unwrap();
    let mut data = Data::new(&robot.model);
    let kin = forward_kinematics(&robot.model, &mut data, &q).unwrap();
    let residuals = line["residuals"].as_object().unwrap();
    let tasks = problem["tasks"].as_array().unwrap();
    assert_eq!(residuals.len(), tasks.len(), "{name}: one residual per task");
    for task in tasks {
        let kind = task["kind"].as_str().unwrap();
        let label = match task["frame"].as_str() {
            Some(f) => format!("{kind}:{f}"),
            None => kind.to_string(),
        };
        let r = &residuals[&label];
        assert!(r.is_object(), "{name}: no residual {label} in {residuals:?}");
        if task["priority"] != "hard" {
            assert!(r.get("met").is_none(), "{name}: soft {label} has no met");
            continue;
        }
        assert_eq!(r["met"], true, "{name}: {label} {r}");
        for part in ["position", "rotation", "joints"] {
            if let Some(v) = r.get(part) {
                assert!(v.as_f64().unwrap() <= 1e-6, "{name}: {label} {r}");
            }
        }
        // The printed configuration itself meets the task.
        if let Some(frame) = task["frame"].as_str() {
            let x = kin.world_from_frame(robot.frame_id(frame).unwrap()).translation.vector;
            let target = if kind == "frame_pose" {
                &task["target"]["position"]
            } else {
                &task["target"]
            };
            let axes = task["axes"].as_str().unwrap_or("xyz");
            for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                if axes.contains(axis) {
                    let t = target[k].as_f64().unwrap();
                    assert!((x[k] - t).abs() <= 1e-6, "{name}: {label} {axis} at {} vs {t}", x[k]);
                }
            }
        }
    }
}

#[test]
fn solves_the_example_problems_one_line_each() {
    let s = Sandbox::new();
    let robot = mcplan_robot::builtin("coman").unwrap();
    let names = ["standing", "crouch_box", "kneel_box"];
    let paths: Vec<String> = names.iter().map(|n| example(n).to_str().unwrap().to_string()).collect();
    for count in [2, 3] {
        let mut args = vec!["ik", "--problem"];
        args.extend(paths[..count].iter().map(String::as_str));
        let run = s.run(&args);
        assert!(run.stderr.is_empty(), "{}", run.stderr);
        let out = lines(run.ok());
        assert_eq!(out.len(), count, "one line per problem");
        for (k, line) in out.iter().enumerate() {
            assert_eq!(line["problem"], paths[k], "lines in problem order");
            let problem: Value = serde_json::from_str(&std::fs::read_to_string(&paths[k]).unwrap()).unwrap();
            check_solution(&robot, &problem, line);
        }
    }
}

/// A minimal valid problem file.
const GOOD: &str = r#"{"robot": "coman", "tasks": [
  {"kind": "frame_pose", "frame": "LFoot", "target": {"position": [0.0049, 0.0726, 0.0], "quaternion_xyzw": [0, 0, 0, 1]}, "priority": "hard"},
  {"kind": "frame_position", "frame": "LHand", "target": [0.1, 0.2, 0.5], "priority": "hard"}]}"#;

fn error_of(s: &Sandbox, files: &[(&str, &str)]) -> String {
    let mut args = vec!["ik".to_string(), "--problem".to_string()];
    for (name, text) in files {
        s.write(name, text);
        args.push(name.to_string());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = s.run(&args);
    assert_eq!(run.code, 1, "exit code 1: {}", run.stderr);
    let line = run.error_line().to_string();
    assert!(line.starts_with("mcplan: "), "{line}");
    line
}

#[test]
fn a_good_problem_alone_solves() {
    let s = Sandbox::new();
    s.write("good.json", GOOD);
    let out = lines(s.run(&["ik", "--problem", "good.json"]).ok());
    assert_eq!(out.len(), 1);
    assert_eq!(out[0]["status"], "converged");
    assert_eq!(out[0]["problem"], "good.json");
}

#[test]
fn missing_and_unreadable_files() {
    let s = Sandbox::new();
    let run = s.run(&["ik", "--problem", "missing.json"]);
    assert_eq!(run.code, 1);
    let e = run.error_line();
    assert!(e.starts_with("mcplan: cannot read missing.json"), "{e}");
    std::fs::create_dir(s.path("dir.json")).unwrap();
    let run = s.run(&["ik", "--problem", "dir.json"]);
    assert_eq!(run.code, 1);
    assert!(run.error_line().contains("dir.json"), "{}", run.stderr);
}

#[test]
fn malformed_json() {
    let s = Sandbox::new();
    let e = error_of(&s, &[("bad.json", "{\"robot\": \"coman\", \"tasks\": [")]);
    assert!(e.starts_with("mcplan: bad.json") && e.contains("line"), "{e}");
    let e = error_of(&s, &[("bad.json", "")]);
    assert!(e.starts_with("mcplan: bad.json"), "{e}");
    let e = error_of(
        &s,
        &[("bad.json", &GOOD.replace("\"frame\": \"LHand\"", "\"frme\": \"LHand\""))],
    );
    assert!(e.starts_with("mcplan: bad.json") && e.contains("frme"), "{e}");
}

#[test]
fn unknown_frame_and_robot() {
    let s = Sandbox::new();
    let e = error_of(&s, &[("bad.json", &GOOD.replace("\"LHand\"", "\"LHnad\""))]);
    assert!(
        e.starts_with("mcplan: bad.json") && e.contains("task 1") && e.contains("unknown frame \"LHnad\""),
        "{e}"
    );
    let e = error_of(&s, &[("bad.json", &GOOD.replace("\"coman\"", "\"comann\""))]);
    assert!(
        e.starts_with("mcplan: bad.json") && e.contains("unknown robot \"comann\""),
        "{e}"
    );
}

#[test]
fn out_of_range_number() {
    let s = Sandbox::new();
    let e = error_of(
        &s,
        &[("bad.json", &GOOD.replace("[0.1, 0.2, 0.5]", "[1e999, 0.2, 0.5]"))],
    );
    assert!(
        e.starts_with("mcplan: bad.json") && e.contains("number out of range"),
        "{e}"
    );
}

/// Solve-time errors (a bad `max_step` passes the file checks) also print nothing of the
/// problems solved before.
#[test]
fn solver_errors_print_nothing_either() {
    let s = Sandbox::new();
    let bad = GOOD.replace("\"tasks\"", "\"constraints\": {\"max_step\": 0.0}, \"tasks\"");
    let e = error_of(&s, &[("good.json", GOOD), ("bad.json", &bad)]);
    assert!(e.starts_with("mcplan: bad.json") && e.contains("max_step"), "{e}");
}

#[test]
fn one_bad_problem_of_two_prints_nothing() {
    let s = Sandbox::new();
    let bad = GOOD.replace("\"LHand\"", "\"LHnad\"");
    for files in [
        [("good.json", GOOD), ("bad.json", &bad)],
        [("bad.json", &bad), ("good.json", GOOD)],
    ] {
        let e = error_of(&s, &files);
        assert!(e.starts_with("mcplan: bad.json"), "{e}");
    }
    s.write("good.json", GOOD);
    let run = s.run(&["ik", "--problem", "good.json", "missing.json"]);
    assert_eq!(run.code, 1);
    let e = run.error_line();
    assert!(e.starts_with("mcplan: cannot read missing.json"), "{e}");
}

#[test]
fn no_problem_is_a_usage_error() {
    let s = Sandbox::new();
    for args in [&["ik"][..], &["ik", "--problem"][..]] {
        let run = s.run(args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        assert!(run.stdout.is_empty());
        assert!(run.stderr.contains("--problem"), "{}", run.stderr);
    }
}

/// A target so far away (finite, so the file is valid) that its squared error overflows: the
/// answer must not be a `converged` line full of nulls (NaN printed as `null`, NaN residuals
/// counted as met).
#[test]
fn absurdly_far_target_is_not_reported_converged() {
    let s = Sandbox::new();
    s.write("far.json", &GOOD.replace("[0.1, 0.2, 0.5]", "[1e200, 0.2, 0.5]"));
    let run = s.run(&["ik", "--problem", "far.json"]);
    if run.code != 0 {
        let e = run.error_line();
        assert!(e.starts_with("mcplan: far.json"), "{e}");
        return;
    }
    assert!(!run.stdout.contains("null"), "non-finite numbers in {}", run.stdout);
    let out = lines(&run.stdout);
    assert_ne!(out[0]["status"], "converged", "{}", run.stdout);
}
