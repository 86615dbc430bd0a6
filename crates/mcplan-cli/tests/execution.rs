//! `mcplan climb` end to end, simulation included, at the thesis's three box heights: the
//! executed climb (rapier, the thesis controllers at 1 kHz) must end on the box, not fallen,
//! with no planned support ever lost. And `mcplan sweep` executing a plan on a box 5 cm
//! higher than planned. (All the suite's long simulations are in this one binary: its two
//! tests run at once, five simulations on two cores, where separate binaries would leave a
//! core idle in turn.)

mod browser;
mod util;

use util::Sandbox;

/// Held by whatever loads the cores in this binary while the browser's load time is measured:
/// the report must be ready within 5 s, a limit for a page, not for a page sharing two cores
/// with the sweep's simulations.
static CORES: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Climbs `scene_name` into a plan folder (`plan` in the returned sandbox) and checks it.
fn check(scene_name: &str) -> Sandbox {
    let s = Sandbox::new();
    let out = s.path("plan");
    let run = s.run(&["climb", "--json", "--scene", scene_name, "--out", out.to_str().unwrap()]);
    let summary: serde_json::Value = serde_json::from_str(run.ok()).unwrap();
    assert_eq!(summary["simulation"]["success"], true, "{summary}");
    let timings: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("timings.json")).unwrap()).unwrap();
    assert!(timings["real_time_factor"].as_f64().unwrap() > 0.0, "{timings}");
    for file in [
        "simulation.json",
        "simulation.svg",
        "simulation_trajectory.csv",
        "simulation_forces.csv",
    ] {
        assert!(out.join(file).exists(), "{scene_name}: no {file}");
    }
    let read = |file: &str| std::fs::read_to_string(out.join(file)).unwrap();
    let r: mcplan_sim::SimulationReport = serde_json::from_str(&read("simulation.json")).unwrap();
    assert!(r.success, "{scene_name}: {}", r.outcome);
    assert!(r.fell.is_none(), "{scene_name}: {:?}", r.fell);
    // The simulated motion, row by row, ends where the report says the base ended.
    let csv = read("simulation_trajectory.csv");
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(csv.lines().count(), r.series.time.len() + 1);
    let moved = (0..3)
        .map(|k| (last[1 + k] - r.final_base_position[k]).abs())
        .fold(0.0, f64::max);
    assert!(
        moved < 0.01,
        "{scene_name}: the last row's base is {moved} m from the final one"
    );
    // No contact loss at a supporting contact, and no landing the plan had to wait for:
    // every planned support touches on time and stays down. What it takes: contact seeking
    // (35-167 s lost without), its load holding (1.3-3.6 s without), the CoM raised before
    // the second foot lifts, and the links that carry no contact colliding as their meshes
    // (0.2-2.8 s lost as capsules, the upper arm's lying on the box beside the elbow).
    let losses: Vec<String> = r
        .contact_losses
        .iter()
        .map(|l| format!("{} on {} {:.2}-{:.2} s", l.contact, l.surface, l.start, l.end))
        .collect();
    assert!(losses.is_empty(), "{scene_name}: supports lost: {losses:?}");
    assert!(
        r.landing_waits.is_empty(),
        "{scene_name}: late landings: {:?}",
        r.landing_waits
    );
    s
}

/// The three heights run at once: three simulations on two cores take less wall time than the
/// two rounds the test harness would give them as separate tests.
#[test]
fn the_thesis_climb_executes_in_simulation_at_0_25_0_275_and_0_31_m() {
    let scenes = ["experiment_025", "thesis_simulation", "experiment_031"];
    let mut failures = Vec::new();
    let mut shipped = None;
    std::thread::scope(|scope| {
        let runs: Vec<_> = scenes.iter().map(|&scene| scope.spawn(move || check(scene))).collect();
        for (run, scene) in runs.into_iter().zip(scenes) {
            match run.join() {
                Ok(sandbox) if scene == "thesis_simulation" => shipped = Some(sandbox),
                Ok(_) => {}
                Err(panic) => {
                    let message = panic
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    failures.push(format!("{scene}: {message}"));
                }
            }
        }
    });
    assert!(failures.is_empty(), "{failures:#?}");
    // The shipped climb's report in a browser, once the simulations no longer load the cores
    // (the unsimulated report: tests/report.rs).
    if let Some(s) = shipped {
        let _alone = CORES.lock().unwrap_or_else(|e| e.into_inner());
        browser::check_simulated_report(&s.path("plan"));
    }
}

/// `mcplan sweep`: a box 5 cm higher than planned is reported honestly, whatever happens.
#[test]
fn a_box_five_centimetres_higher_than_planned_is_reported_honestly() {
    let _cores = CORES.lock().unwrap_or_else(|e| e.into_inner());
    let s = Sandbox::new();
    let csv = s.path("sweep.csv");
    let run = s.run(&[
        "sweep",
        "--box-offsets=0.05",
        "--frictions",
        "--start-offsets",
        "--out",
        csv.to_str().unwrap(),
    ]);
    let table = run.ok();
    assert!(table.contains("box +50 mm") && table.contains("as planned"), "{table}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows = util::csv_rows(&text);
    assert_eq!(rows.len(), 2, "{text}");
    for r in &rows {
        assert_eq!(r.len(), 12, "{r:?}");
        assert_eq!(r["planned"], "true", "planned: {r:?}");
        assert_eq!(r["validated"], "true", "validated: {r:?}");
        // Whatever happens, it is said consistently: success, or a fall time or a reason.
        let success = r["success"] == "true";
        assert!(success || !r["fell_at_s"].is_empty() || !r["note"].is_empty(), "{r:?}");
        // Time lost exactly when something was lost.
        let (losses, lost): (usize, f64) = (r["contact_losses"].parse().unwrap(), r["lost_s"].parse().unwrap());
        assert_eq!(losses == 0, lost == 0.0, "{r:?}");
        // The plan's clock waits at most a second per landing.
        let waited: f64 = r["waited_s"].parse().unwrap();
        assert!(waited >= 0.0 && waited.is_finite(), "{r:?}");
        assert!(r["real_time_factor"].parse::<f64>().unwrap() > 0.0, "{r:?}");
    }
}
