//! `mcplan plan keyframes|motion|validate`: stage by stage, the plan `climb` makes in one go;
//! a stage run again on an edited artifact; bad folders and files as one-line errors.

mod util;

use std::path::Path;

use util::Sandbox;

fn read(dir: &Path, name: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
}

#[test]
fn stage_by_stage_is_the_climb_and_a_stage_reruns_from_an_edited_artifact() {
    let s = Sandbox::new();
    let (staged, whole) = (s.path("staged"), s.path("whole"));
    let table = s.run(&["plan", "keyframes", "--out", staged.to_str().unwrap()]);
    assert!(table.ok().contains("8 of 8 key-frames stable"), "{}", table.stdout);
    for file in ["contact_sequence.json", "keyframes.json", "scene.toml", "timings.json"] {
        assert!(staged.join(file).is_file(), "no {file}");
    }
    assert!(!staged.join("motion.json").exists());
    let motion = s.run(&["plan", "motion", "--plan", staged.to_str().unwrap()]);
    assert!(motion.ok().starts_with("motion: 7 transitions"), "{}", motion.stdout);
    let checks = s.run(&["plan", "validate", "--plan", staged.to_str().unwrap()]);
    assert!(checks.ok().starts_with("validation at 100 Hz"), "{}", checks.stdout);
    assert_eq!(read(&staged, "validation.json")["passed"], true);
    // The same artifacts as the whole pipeline's.
    s.run(&["climb", "--no-simulate", "--out", whole.to_str().unwrap()])
        .ok();
    for file in [
        "contact_sequence.json",
        "keyframes.json",
        "transitions.json",
        "motion.json",
    ] {
        assert_eq!(read(&staged, file), read(&whole, file), "{file}");
    }
    assert_eq!(
        read(&staged, "validation.json"),
        read(&whole, "summary.json")["validation"]
    );

    // Edited: state 6 (a knee lifted between two kneeling states) marked skipped, the motion
    // goes from state 5 straight to 7, in one transition fewer.
    let edited = s.path("edited");
    std::fs::create_dir_all(&edited).unwrap();
    let mut keyframes = read(&staged, "keyframes.json");
    keyframes["states"][6]["status"] = "skipped".into();
    std::fs::write(edited.join("keyframes.json"), keyframes.to_string()).unwrap();
    std::fs::copy(staged.join("scene.toml"), edited.join("scene.toml")).unwrap();
    s.run(&["plan", "motion", "--plan", edited.to_str().unwrap(), "--json"])
        .ok();
    let transitions = read(&edited, "transitions.json")["transitions"]
        .as_array()
        .unwrap()
        .clone();
    assert_eq!(transitions.len(), 6);
    assert!(
        transitions.iter().all(|t| t["from"] != 6 && t["to"] != 6),
        "{transitions:?}"
    );
    assert!(transitions.iter().any(|t| t["from"] == 5 && t["to"] == 7));
}

#[test]
fn a_failed_validation_prints_its_table_and_exits_1_with_the_failures() {
    let s = Sandbox::new();
    let dir = s.path("plan");
    s.run(&["climb", "--no-simulate", "--out", dir.to_str().unwrap()]).ok();
    let strict = s.write("strict.json", r#"{"validation": {"max_velocity": 0.01}}"#);
    let run = s.run(&[
        "plan",
        "validate",
        "--plan",
        dir.to_str().unwrap(),
        "--plan-settings",
        strict.to_str().unwrap(),
    ]);
    let line = run.failure_line();
    assert!(line.starts_with("mcplan: validation failed: joint "), "{line}");
    assert!(line.contains("rad/s"), "{line}");
    assert!(run.stdout.contains("FAILED"), "{}", run.stdout);
    assert_eq!(read(&dir, "validation.json")["passed"], false);
}

#[test]
fn bad_plan_folders_and_artifacts_are_one_line_errors() {
    let s = Sandbox::new();
    let dir = s.path("plan");
    let stage = |verb: &str, dir: &Path| s.run(&["plan", verb, "--plan", dir.to_str().unwrap()]);
    let line = stage("motion", &dir).error_line().to_string();
    assert!(line.contains("does not exist"), "{line}");
    std::fs::create_dir_all(&dir).unwrap();
    let line = stage("motion", &dir).error_line().to_string();
    assert!(line.contains("has no keyframes.json"), "{line}");
    let line = stage("validate", &dir).error_line().to_string();
    assert!(line.contains("has no motion.json"), "{line}");
    std::fs::write(dir.join("keyframes.json"), "{\"states\": [").unwrap();
    let line = stage("motion", &dir).error_line().to_string();
    assert!(line.contains("keyframes.json is not valid key-frames"), "{line}");
    // A file of another major version is refused by name; one without a robot too.
    let mut k = serde_json::json!({"schema_version": "2.0", "robot": "coman", "settings": {}, "states": []});
    std::fs::write(dir.join("keyframes.json"), k.to_string()).unwrap();
    let line = stage("motion", &dir).error_line().to_string();
    assert!(line.contains("schema_version 2.0 is not readable"), "{line}");
    k["schema_version"] = "1.0".into();
    k["robot"] = "".into();
    std::fs::write(dir.join("keyframes.json"), k.to_string()).unwrap();
    let line = stage("motion", &dir).error_line().to_string();
    assert!(line.contains("does not name its robot"), "{line}");
    // A file of a newer minor version (a field this build does not know) is read; with no
    // stable key-frame there is nothing to climb.
    k["robot"] = "coman".into();
    k["schema_version"] = "1.9".into();
    k["made_by"] = "a later mcplan".into();
    std::fs::write(dir.join("keyframes.json"), k.to_string()).unwrap();
    let line = stage("motion", &dir).error_line().to_string();
    assert!(line.contains("too few stable key-frames"), "{line}");
    let bad_rate = s.run(&["plan", "motion", "--plan", dir.to_str().unwrap(), "--rate", "0"]);
    assert!(bad_rate.error_line().contains("--rate"), "{}", bad_rate.stderr);
    let no_out = s.run(&["plan", "keyframes"]);
    assert_eq!(no_out.code, 2, "{}", no_out.stderr);
    assert!(no_out.stderr.contains("--out") && !no_out.stderr.contains("panicked"));
    let unknown = s.run(&["plan", "keyframes", "--robot", "nao", "--out", dir.to_str().unwrap()]);
    assert!(unknown.error_line().contains("unknown robot"), "{}", unknown.stderr);
}
