//! `mcplan sweep`: malformed input. (A plan executed on a box 5 cm higher than planned is in
//! tests/execution.rs, beside the other simulations, so that they share the cores.)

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
