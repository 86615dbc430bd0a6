//! `mcplan sweep`: malformed input, and a plan executed on a box 5 cm higher than planned is
//! reported for what it is.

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
    ] {
        let run = s.run(&args);
        let line = run.error_line().to_string();
        assert!(line.contains(needle), "{args:?}: {line}");
    }
    let run = s.run(&["sweep", "--box-offsets", "high"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(!run.stderr.contains("panicked"));
}

#[test]
fn a_box_five_centimetres_higher_than_planned_is_reported_honestly() {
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
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "{text}");
    for r in &rows {
        assert_eq!(r.len(), 9, "{r:?}");
        assert_eq!(r[2], "true", "planned: {r:?}");
        // Whatever happens, it is said consistently: success, or a fall time or a reason.
        let success = r[3] == "true";
        assert!(success || !r[4].is_empty() || !r[8].is_empty(), "{r:?}");
        assert!(r[7].parse::<f64>().unwrap() > 0.0, "{r:?}");
    }
}
