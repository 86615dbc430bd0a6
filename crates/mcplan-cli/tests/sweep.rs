//! `mcplan sweep`: malformed input, and settings files reaching the plans and the simulations.
//! (A plan executed on a box 5 cm higher than planned is in tests/execution.rs, beside the
//! other simulations, so that they share the cores.)

mod util;

use util::Sandbox;

#[test]
fn malformed_sweeps_are_one_line_errors() {
    let s = Sandbox::new();
    for (args, needle) in [
        (vec!["sweep", "--frictions=0"], "--frictions"),
        (vec!["sweep", "--frictions=-1"], "--frictions"),
        (vec!["sweep", "--heights=nan"], "--heights"),
        (vec!["sweep", "--heights=-0.2"], "height"),
        (vec!["sweep", "--scene", "moon"], "moon"),
        (vec!["sweep", "--start-offsets=0.5"], "start-offsets"),
        // Negative lists as written (not only with `=`): parsed, then the height is refused.
        (
            vec!["sweep", "--box-offsets", "-0.03,0.03", "--heights", "-0.2"],
            "height",
        ),
        (
            vec!["sweep", "--start-offsets", "-0.05", "--heights", "-0.2,0.3"],
            "height",
        ),
    ] {
        let run = s.run(&args);
        let line = run.error_line().to_string();
        assert!(line.contains(needle), "{args:?}: {line}");
    }
    let run = s.run(&["sweep", "--box-offsets", "high"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(!run.stderr.contains("panicked"));
    // Settings files: missing, not JSON, an unknown key, a bad value; the error names the file
    // (and the key), and nothing is written.
    let out = s.path("sweep.csv");
    s.write("bad.json", "{ not json");
    s.write("typo.json", r#"{"motion": {"com_margn": 0.01}}"#);
    s.write("negative.json", r#"{"motion": {"com_margin": -0.01}}"#);
    s.write("sim_typo.json", r#"{"rate": 1000}"#);
    for (flag, file, needle) in [
        ("--plan-settings", "missing.json", "missing.json"),
        ("--plan-settings", "bad.json", "bad.json"),
        ("--plan-settings", "typo.json", "com_margn"),
        ("--plan-settings", "negative.json", "motion.com_margin"),
        ("--sim-settings", "missing.json", "missing.json"),
        ("--sim-settings", "sim_typo.json", "rate"),
    ] {
        let path = s.path(file);
        let run = s.run(&["sweep", flag, path.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let line = run.error_line().to_string();
        assert!(line.contains(needle), "{flag} {file}: {line}");
        assert!(!out.exists(), "{flag} {file}: wrote {}", out.display());
    }
}

/// `mcplan sweep` of the unperturbed cases at `heights` with a settings file (`flag`, JSON
/// `text`): the table and the CSV's rows.
fn sweep_with(heights: &str, flag: &str, text: &str) -> (String, Vec<std::collections::BTreeMap<String, String>>) {
    let s = Sandbox::new();
    let settings = s.write("settings.json", text);
    let csv = s.path("sweep.csv");
    let run = s.run(&[
        "sweep",
        &format!("--heights={heights}"),
        "--frictions",
        "--start-offsets",
        "--box-offsets",
        flag,
        settings.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ]);
    let table = run.ok().to_string();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("height_m,perturbation,planned,validated,success,fell_at_s,contact_losses,lost_s,waited_s,"),
        "{text}"
    );
    (table, util::csv_rows(&text))
}

/// The plan settings reach the planner: a CoM margin no support of the climb has leaves every
/// height unplanned, with the reason, and nothing simulated.
#[test]
fn plan_settings_reach_every_plan_of_the_sweep() {
    let (table, rows) = sweep_with("0.25,0.31", "--plan-settings", r#"{"motion": {"com_margin": 0.08}}"#);
    assert!(table.starts_with("0 of 2 cases succeed"), "{table}");
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r["planned"], "false", "{r:?}");
        assert!(
            r["note"].starts_with("not planned:") && r["note"].contains("margin 0.080"),
            "{r:?}"
        );
        assert_eq!(r["real_time_factor"], "0.00", "nothing simulated: {r:?}");
    }
}

/// The simulation settings reach every case: a 400 N shove at 1 s topples the robot that the
/// plan (unchanged) would otherwise carry onto the box, and the row says when it fell.
#[test]
fn simulation_settings_reach_every_case_of_the_sweep() {
    let shove = r#"{"pushes": [{"link": "DWYTorso", "force": [0, 400, 0], "start": 1.0, "duration": 0.5}]}"#;
    let (table, rows) = sweep_with("0.275", "--sim-settings", shove);
    assert!(table.starts_with("0 of 1 cases succeed"), "{table}");
    assert_eq!(rows.len(), 1);
    let r = &rows[0];
    assert_eq!(r["planned"], "true", "{r:?}");
    let fell: f64 = r["fell_at_s"].parse().unwrap_or_else(|_| panic!("no fall time: {r:?}"));
    assert!((1.0..5.0).contains(&fell), "{r:?}");
    assert!(r["lost_s"].parse::<f64>().unwrap() >= 0.0, "{r:?}");
}

/// Issue 23: the same sweep on one thread and on two gives the same CSV, save its one timing
/// column, `real_time_factor` (wall clock). Kept cheap: one plan, two cases (as planned and
/// friction 0.5), each shoved over in its first seconds so the simulations end early.
#[test]
fn one_thread_and_two_give_the_same_sweep() {
    let s = Sandbox::new();
    let shove = s.write(
        "shove.json",
        r#"{"pushes": [{"link": "DWYTorso", "force": [0, 400, 0], "start": 1.0, "duration": 0.5}]}"#,
    );
    let sweep = |jobs: &str| {
        let csv = s.path(&format!("sweep{jobs}.csv"));
        s.run(&[
            "sweep",
            "--heights=0.275",
            "--frictions=0.5",
            "--start-offsets",
            "--box-offsets",
            "--sim-settings",
            shove.to_str().unwrap(),
            "--jobs",
            jobs,
            "--out",
            csv.to_str().unwrap(),
        ])
        .ok();
        let text = std::fs::read_to_string(&csv).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let timing = header.iter().position(|h| *h == "real_time_factor").unwrap();
        text.lines()
            .map(|l| {
                let mut cells: Vec<&str> = l.split(',').collect();
                cells.remove(timing);
                cells.join(",")
            })
            .collect::<Vec<_>>()
    };
    let (one, two) = (sweep("1"), sweep("2"));
    assert_eq!(one.len(), 3, "{one:?}");
    assert_eq!(one, two);
}
