//! `mcplan climb`: bad input, and a box out of reach.

mod util;

use util::Sandbox;

fn scene_with_height(h: f64) -> String {
    let text = mcplan_scene::builtin_source("thesis_simulation").unwrap();
    text.replace("size = [0.8, 1.2, 0.275]", &format!("size = [0.8, 1.2, {h}]"))
        .replace(
            "center = [0.63, 0.0, 0.1375]",
            &format!("center = [0.63, 0.0, {}]", h / 2.0),
        )
}

#[test]
fn a_box_out_of_reach_is_a_one_line_failure_naming_the_reasons() {
    let s = Sandbox::new();
    let text = scene_with_height(1.5);
    assert!(text.contains("1.5"), "the scene file changed shape; update this test");
    let scene = s.write("tall.toml", &text);
    let run = s.run(&["climb", "--scene", scene.to_str().unwrap(), "--method", "gd"]);
    let line = run.failure_line();
    assert!(
        line.starts_with("mcplan: too few stable key-frames to climb (1 of 8"),
        "{line}"
    );
    assert!(line.contains("cannot all be reached"), "{line}");
    // The key-frame table still shows which states were skipped, and why.
    assert!(run.stdout.contains("1 of 8 key-frames stable"), "{}", run.stdout);
    assert_eq!(run.stdout.matches("skipped:").count(), 7, "{}", run.stdout);
}

/// A climb whose motion cannot be planned fails with one line naming the transition, after
/// the key-frame table (text output only: `--json` prints nothing but the error).
#[test]
fn a_transition_that_cannot_be_planned_fails_after_the_keyframe_table() {
    let s = Sandbox::new();
    // A CoM margin no support of the climb can give.
    let settings = s.write("margin.json", r#"{"motion": {"com_margin": 0.08}}"#);
    let args = ["climb", "--no-simulate", "--plan-settings", settings.to_str().unwrap()];
    let run = s.run(&args);
    let line = run.failure_line();
    assert!(line.starts_with("mcplan: transition from state "), "{line}");
    assert!(line.contains("margin 0.080"), "{line}");
    let rows = run
        .stdout
        .lines()
        .filter(|l| l.split_whitespace().nth(1) == Some("stable"))
        .count();
    assert!(run.stdout.contains("8 of 8 key-frames stable"), "{}", run.stdout);
    assert_eq!(rows, 8, "{}", run.stdout);
    assert!(!run.stdout.contains("validation"), "{}", run.stdout);
    let json = s.run(&[&args[..], &["--json"]].concat());
    assert_eq!(json.error_line(), line);
}

#[test]
fn malformed_scenes_and_demonstrations_are_one_line_errors() {
    let s = Sandbox::new();
    let bad_scene = s.write(
        "bad.toml",
        &scene_with_height(1.5).replace("friction = 0.8", "friction = -1.0"),
    );
    let line = s
        .run(&["climb", "--scene", bad_scene.to_str().unwrap()])
        .error_line()
        .to_string();
    assert!(line.contains("friction"), "{line}");
    let line = s.run(&["climb", "--scene", "moon"]).error_line().to_string();
    assert!(line.contains("unknown scene \"moon\""), "{line}");
    let bad_demo = s.write("demo.toml", "source = \"authored\"\n[[state]]\nlabel = \"G\"\n");
    let line = s
        .run(&["climb", "--demo", bad_demo.to_str().unwrap()])
        .error_line()
        .to_string();
    assert!(line.contains("no contact"), "{line}");
    let line = s.run(&["climb", "--demo", "missing.toml"]).error_line().to_string();
    assert!(line.contains("missing.toml"), "{line}");
    let wrong_contact = s.write(
        "demo2.toml",
        "source = \"authored\"\n[[state]]\nlabel = \"G\"\n[[state.contact]]\nname = \"LTail\"\nsurface = \"ground\"\nposition = [0.0, 0.0, 0.0]\n",
    );
    let line = s
        .run(&["climb", "--demo", wrong_contact.to_str().unwrap()])
        .error_line()
        .to_string();
    assert!(line.contains("LTail"), "{line}");
    for bad in [
        ["--method", "newton"],
        ["--stop", "sometimes"],
        ["--max-iterations", "-1"],
    ] {
        let run = s.run(&["climb", bad[0], bad[1]]);
        assert_eq!(run.code, 2, "{bad:?}: {}", run.stderr);
        assert!(run.stdout.is_empty() && !run.stderr.contains("panicked"));
    }
    // A recording as the demonstration: the mapping needs --demo, must exist, and the file
    // must be a recording.
    let run = s.run(&["climb", "--mapping", "cmu41_c3d"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    let line = s
        .run(&[
            "climb",
            "--demo",
            bad_demo.to_str().unwrap(),
            "--mapping",
            "no_such_mapping",
        ])
        .error_line()
        .to_string();
    assert!(line.contains("no_such_mapping"), "{line}");
    let line = s
        .run(&["climb", "--demo", bad_demo.to_str().unwrap(), "--mapping", "cmu41_c3d"])
        .error_line()
        .to_string();
    assert!(line.starts_with("mcplan: "), "{line}");
    // Values clap accepts but the planner does not: one line, exit 1, nothing written.
    let out = s.path("never");
    for bad in ["--rate=0", "--rate=nan", "--max-velocity=-1", "--max-velocity=0"] {
        let run = s.run(&["climb", bad, "--out", out.to_str().unwrap()]);
        assert_eq!(run.code, 1, "{bad:?}: {}", run.stderr);
        assert_eq!(run.stderr.lines().count(), 1, "{bad:?}: {}", run.stderr);
        assert!(!out.exists(), "{bad:?} wrote a plan folder");
    }
    // Simulation settings are read before planning: a bad file is one line and writes nothing.
    let negative = s.write("negative.json", "{\"contact_seeking_speed\": -1}");
    let not_json = s.write("not.json", "{contact_seeking_speed = 0}");
    for (file, needle) in [
        (negative.to_str().unwrap(), "contact_seeking_speed"),
        (not_json.to_str().unwrap(), "simulation settings"),
        ("missing.json", "missing.json"),
    ] {
        let run = s.run(&["climb", "--sim-settings", file, "--out", out.to_str().unwrap()]);
        assert_eq!(run.code, 1, "{file}: {}", run.stderr);
        assert_eq!(run.stderr.lines().count(), 1, "{file}: {}", run.stderr);
        assert!(run.stderr.contains(needle), "{file}: {}", run.stderr);
        assert!(!out.exists(), "{file} wrote a plan folder");
    }
    // It needs the simulation.
    let run = s.run(&["climb", "--no-simulate", "--sim-settings", negative.to_str().unwrap()]);
    assert_eq!(run.code, 2, "{}", run.stderr);

    // Planner settings, likewise: checked before planning, named by their path.
    for (text, needle) in [
        (
            r#"{"motion": {"arc": {"safety_distance": -0.01}}}"#,
            "motion.arc.safety_distance",
        ),
        (r#"{"keyframes": {"cone_facets": 2}}"#, "keyframes.cone_facets"),
        (r#"{"validation": {"rate_hz": 0}}"#, "validation.rate_hz"),
        (r#"{"motion": {"trajectory": {"max_velocity": 0}}}"#, "max_velocity"),
        (r#"{"motion": {"arc": {"p_safe": 0.02}}}"#, "unknown field"),
        (r#"{"motion": {"free_clearance": "1cm"}}"#, "plan settings"),
        ("[motion]", "plan settings"),
    ] {
        let file = s.write("plan.json", text);
        let run = s.run(&[
            "climb",
            "--no-simulate",
            "--plan-settings",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(run.code, 1, "{text}: {}", run.stderr);
        assert_eq!(run.stderr.lines().count(), 1, "{text}: {}", run.stderr);
        assert!(run.stderr.contains(needle), "{text}: {}", run.stderr);
        assert!(!out.exists(), "{text} wrote a plan folder");
    }
    let run = s.run(&["climb", "--no-simulate", "--plan-settings", "missing.json"]);
    assert!(run.code == 1 && run.stderr.contains("missing.json"), "{}", run.stderr);
    // The file replaces the planner flags.
    let file = s.write("plan.json", "{}");
    let run = s.run(&[
        "climb",
        "--no-simulate",
        "--plan-settings",
        file.to_str().unwrap(),
        "--method",
        "lbfgs",
    ]);
    assert_eq!(run.code, 2, "{}", run.stderr);
}

/// A `--plan-settings` file reaches the stages: a doubled velocity limit halves the
/// trajectory's duration and the validation checks the new limit; a stricter validation limit
/// than the trajectory's is reported as exceeded.
#[test]
fn plan_settings_reach_the_trajectory_and_the_validation() {
    let s = Sandbox::new();
    let plan = |settings: Option<&str>| -> serde_json::Value {
        let mut args = vec!["climb", "--json", "--no-simulate"];
        let file;
        if let Some(text) = settings {
            file = s.write("plan.json", text);
            args.extend(["--plan-settings", file.to_str().unwrap()]);
        }
        let run = s.run(&args);
        serde_json::from_str(&run.stdout).unwrap_or_else(|e| panic!("{e}: {}", run.stderr))
    };
    let duration = |v: &serde_json::Value| v["duration_s"].as_f64().unwrap();
    let default = plan(None);
    let fast = plan(Some(r#"{"motion": {"trajectory": {"max_velocity": 0.1}}}"#));
    let ratio = duration(&fast) / duration(&default);
    assert!((ratio - 0.5).abs() < 0.01, "duration ratio {ratio}");
    assert_eq!(fast["validation"]["passed"], true, "{}", fast["validation"]);
    let peak = fast["validation"]["max_velocity"]["value"].as_f64().unwrap();
    assert!(peak > 0.099 && peak <= 0.1 + 1e-9, "{peak}");
    let strict = plan(Some(
        r#"{"motion": {"trajectory": {"max_velocity": 0.1}}, "validation": {"max_velocity": 0.05}}"#,
    ));
    assert_eq!(strict["validation"]["passed"], false);
    let failures = strict["validation"]["failures"].to_string();
    assert!(failures.contains("rad/s"), "{failures}");
}

#[test]
fn the_default_climb_writes_its_plan_folder_and_honours_the_stopping_flags() {
    let s = Sandbox::new();
    let out = s.path("plan");
    let run = s.run(&[
        "climb",
        "--json",
        "--stop",
        "delta-objective",
        "--max-iterations",
        "3",
        "--no-simulate",
        "--out",
        out.to_str().unwrap(),
    ]);
    let summary: serde_json::Value = serde_json::from_str(run.ok()).unwrap();
    assert_eq!(summary["states"], 8);
    assert!(summary["stable"].as_u64().unwrap() >= 6, "{summary}");
    let k: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("keyframes.json")).unwrap()).unwrap();
    for state in k["states"].as_array().unwrap() {
        assert!(state["iterations"].as_u64().unwrap() <= 3);
        for key in [
            "index",
            "status",
            "configuration",
            "contacts",
            "com",
            "support_margin",
            "equilibrium",
            "cost_history",
        ] {
            assert!(state.get(key).is_some(), "keyframes.json state lacks {key}");
        }
        // Wall times are timings.json's alone, so the artifacts depend only on their inputs.
        assert!(state.get("time_ms").is_none(), "{state}");
    }
    assert_eq!(k["schema_version"], "1.0");
    let timings: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("timings.json")).unwrap()).unwrap();
    let state_times = timings["plan"]["keyframe_states_ms"].as_array().unwrap();
    assert_eq!(state_times.len(), 8, "{timings}");
    assert!(state_times.iter().all(|t| t.as_f64().unwrap() > 0.0), "{timings}");
    assert!(timings["plan"]["motion_ms"].as_f64().unwrap() > 0.0, "{timings}");
    assert!(
        summary.get("total_ms").is_none() && summary.get("stages_ms").is_none(),
        "{summary}"
    );
    assert!(out.join("contact_sequence.json").exists());
    // Demonstration to executed motion: the motion, its samples, validation and simulation.
    let motion =
        mcplan_trajectory::Motion::from_json(&std::fs::read_to_string(out.join("motion.json")).unwrap()).unwrap();
    assert!(motion.duration > 10.0 && !motion.contact_phases.is_empty());
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(header.starts_with("time,") && header.split(',').count() == 1 + motion.trajectory.joint_count());
    // 100 Hz by default, the last row at the final time.
    let rows = csv.lines().count() - 1;
    assert!(
        (rows as f64 - (motion.duration * 100.0).floor()).abs() <= 2.0,
        "{rows} rows for {} s",
        motion.duration
    );
    let transitions: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("transitions.json")).unwrap()).unwrap();
    assert_eq!(transitions["schema_version"], "1.0");
    let moves = transitions["transitions"].as_array().unwrap();
    assert!(!moves.is_empty());
    let move_count: usize = moves.iter().map(|t| t["moves"].as_array().unwrap().len()).sum();
    assert_eq!(timings["plan"]["moves_ms"].as_array().unwrap().len(), move_count);
    assert_eq!(summary["validation"]["rate_hz"], 100.0);
    assert!(
        summary["validation"]["min_com_margin"]["value"].as_f64().unwrap() > 0.0,
        "{summary}"
    );
    for file in ["summary.json", "scene.toml"] {
        assert!(out.join(file).exists(), "no {file}");
    }
    // The simulation stage is tests/execution.rs's (at three heights).
    assert!(!out.join("simulation.json").exists());
    let scene = mcplan_scene::Scene::from_toml(&std::fs::read_to_string(out.join("scene.toml")).unwrap()).unwrap();
    assert_eq!(Some(scene), mcplan_scene::builtin("thesis_simulation"));
}

/// The knees and elbows roll by default (centimetres) and hardly slide, as the validation
/// measures it; `--fixed-supports` reaches the motion stage: they turn in place, slide by
/// their rolling, and the validation refuses the slip (reported, the exit still 0).
#[test]
fn supports_roll_unless_fixed_supports_is_given() {
    let s = Sandbox::new();
    let args = ["climb", "--json", "--no-simulate", "--scene", "experiment_031"];
    let rolled: serde_json::Value = serde_json::from_str(s.run(&args).ok()).unwrap();
    let v = &rolled["validation"];
    assert!(v["max_contact_rolling"]["value"].as_f64().unwrap() > 0.02, "{v}");
    assert!(v["max_contact_sliding"]["value"].as_f64().unwrap() < 2e-3, "{v}");
    assert_eq!(v["passed"], true, "{v}");
    let fixed: serde_json::Value =
        serde_json::from_str(s.run(&[&args[..], &["--fixed-supports"]].concat()).ok()).unwrap();
    let v = &fixed["validation"];
    assert!(v["max_contact_sliding"]["value"].as_f64().unwrap() > 0.02, "{v}");
    assert_eq!(v["passed"], false, "{v}");
    assert!(v["failures"].to_string().contains("slips"), "{v}");
    // A settings file replaces the flag: both at once is a usage error, not a silent choice.
    let settings = s.write("p.json", "{}");
    let both = s.run(
        &[
            &args[..],
            &["--fixed-supports", "--plan-settings", settings.to_str().unwrap()],
        ]
        .concat(),
    );
    assert_eq!(both.code, 2, "{}", both.stderr);
    assert!(
        both.stderr.contains("--fixed-supports") && !both.stderr.contains("panicked"),
        "{}",
        both.stderr
    );
}

/// Issue 23: the same inputs and settings give the same plan folder, byte for byte, save
/// `timings.json` (every wall time is there and nowhere else). Three key-frame iterations
/// keep it cheap; the whole pipeline still runs.
#[test]
fn two_runs_write_byte_identical_plan_folders_but_for_their_timings() {
    let s = Sandbox::new();
    let run = |dir: &str| {
        let out = s.path(dir);
        s.run(&[
            "climb",
            "--stop",
            "delta-objective",
            "--max-iterations",
            "3",
            "--no-simulate",
            "--out",
            out.to_str().unwrap(),
        ])
        .ok();
        let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                (
                    p.file_name().unwrap().to_string_lossy().into_owned(),
                    std::fs::read(&p).unwrap(),
                )
            })
            .collect();
        files.sort();
        files
    };
    let (a, b) = (run("a"), run("b"));
    let names: Vec<&str> = a.iter().map(|(n, _)| n.as_str()).collect();
    assert!(
        names.contains(&"timings.json") && names.contains(&"motion.json"),
        "{names:?}"
    );
    assert_eq!(names, b.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        if name != "timings.json" {
            assert!(x == y, "{name} differs between two runs");
        }
    }
}
