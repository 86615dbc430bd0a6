//! Golden plans: the plan folders of the three shipped scenes (`mcplan climb --no-simulate
//! --rate 1 --scene S --out DIR`, the shipped demonstration, COMAN-23) compared field by field
//! with the folders stored under `tests/golden/S/`. Every file of the folder is compared but
//! `timings.json`, which holds every wall time and nothing else.
//!
//! Tolerances, per kind of field:
//! - object keys, array lengths, strings, booleans, integers and nulls: equal;
//! - floating-point numbers (JSON and CSV cells): within 1e-9, absolute or relative. On one
//!   machine a plan is bit-identical from run to run and between build profiles; the tolerance
//!   only admits another platform's last bits;
//! - text files (`scene.toml`): equal;
//! - the build's identity (`provenance.mcplan` in `summary.json`: version and commit): not
//!   compared, since it names the binary, not the plan.
//!
//! A change that moves a plan on purpose regenerates the goldens with
//! `MCPLAN_BLESS=1 cargo test -p mcplan-cli --test golden` (or `scripts/bless_goldens.sh`),
//! and its commit says what changed in the plans and why.

mod util;

use std::path::{Path, PathBuf};

use serde_json::Value;
use util::Sandbox;

const SCENES: [&str; 3] = ["thesis_simulation", "experiment_025", "experiment_031"];

/// The files the goldens leave out: wall times, and the report, a view of the artifacts
/// compared here (its own determinism is tested in tests/report.rs).
const LEFT_OUT: [&str; 2] = ["timings.json", "report.html"];

/// Relative tolerance of numbers (and absolute, below 1).
const TOLERANCE: f64 = 1e-9;

fn golden_dir(scene: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden").join(scene)
}

/// Where two values differ, as `path: golden vs new`, at most `limit` of them.
fn compare(path: &str, golden: &Value, new: &Value, out: &mut Vec<String>) {
    if out.len() >= 20 {
        return;
    }
    match (golden, new) {
        (Value::Object(a), Value::Object(b)) => {
            let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
            for k in keys {
                let p = format!("{path}.{k}");
                if p == "summary.json.provenance.mcplan" {
                    continue;
                }
                match (a.get(k), b.get(k)) {
                    (Some(x), Some(y)) => compare(&p, x, y, out),
                    (x, y) => {
                        let show = |v: Option<&Value>| v.map_or("(absent)".to_string(), Value::to_string);
                        out.push(format!("{p}: {} vs {}", show(x), show(y)));
                    }
                }
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            if a.len() != b.len() {
                out.push(format!("{path}: {} items vs {}", a.len(), b.len()));
                return;
            }
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                compare(&format!("{path}[{i}]"), x, y, out);
            }
        }
        (Value::Number(a), Value::Number(b)) if a.is_f64() || b.is_f64() => {
            let (x, y) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            if !numbers_agree(x, y) {
                out.push(format!("{path}: {x} vs {y}"));
            }
        }
        (a, b) if a != b => out.push(format!("{path}: {a} vs {b}")),
        _ => {}
    }
}

fn numbers_agree(x: f64, y: f64) -> bool {
    x == y || (x - y).abs() <= TOLERANCE * x.abs().max(y.abs()).max(1.0)
}

/// Cell by cell, numbers within the tolerance.
fn compare_csv(name: &str, golden: &str, new: &str, out: &mut Vec<String>) {
    let (a, b): (Vec<&str>, Vec<&str>) = (golden.lines().collect(), new.lines().collect());
    if a.len() != b.len() {
        out.push(format!("{name}: {} lines vs {}", a.len(), b.len()));
        return;
    }
    for (row, (x, y)) in a.iter().zip(&b).enumerate() {
        let (xs, ys): (Vec<&str>, Vec<&str>) = (x.split(',').collect(), y.split(',').collect());
        let same = xs.len() == ys.len()
            && xs
                .iter()
                .zip(&ys)
                .all(|(p, q)| match (p.parse::<f64>(), q.parse::<f64>()) {
                    (Ok(p), Ok(q)) => numbers_agree(p, q),
                    _ => p == q,
                });
        if !same {
            out.push(format!("{name} line {}: {x} vs {y}", row + 1));
            if out.len() >= 20 {
                return;
            }
        }
    }
}

fn files(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !LEFT_OUT.contains(&n.as_str()))
        .collect();
    names.sort();
    names
}

/// The differences between the folder `new` and the golden one.
fn differences(golden: &Path, new: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let (a, b) = (files(golden), files(new));
    if a != b {
        out.push(format!("files: {a:?} vs {b:?}"));
        return out;
    }
    for name in a {
        let read = |d: &Path| std::fs::read_to_string(d.join(&name)).unwrap();
        let (x, y) = (read(golden), read(new));
        if name.ends_with(".json") {
            let parse = |t: &str| serde_json::from_str::<Value>(t).unwrap_or_else(|e| panic!("{name}: {e}"));
            compare(&name, &parse(&x), &parse(&y), &mut out);
        } else if name.ends_with(".csv") {
            compare_csv(&name, &x, &y, &mut out);
        } else if x != y {
            out.push(format!("{name}: the text differs"));
        }
    }
    out
}

fn plan_folder(s: &Sandbox, scene: &str) -> PathBuf {
    let out = s.path(scene);
    s.run(&[
        "climb",
        "--no-simulate",
        "--rate",
        "1",
        "--scene",
        scene,
        "--out",
        out.to_str().unwrap(),
    ])
    .ok();
    out
}

#[test]
fn the_shipped_scenes_plan_as_their_goldens() {
    let s = Sandbox::new();
    // The three plans at once: each is a process of its own.
    let folders: Vec<PathBuf> = std::thread::scope(|scope| {
        let handles: Vec<_> = SCENES
            .iter()
            .map(|scene| scope.spawn(|| plan_folder(&s, scene)))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    if std::env::var_os("MCPLAN_BLESS").is_some() {
        for (scene, folder) in SCENES.iter().zip(&folders) {
            let golden = golden_dir(scene);
            let _ = std::fs::remove_dir_all(&golden);
            std::fs::create_dir_all(&golden).unwrap();
            for name in files(folder) {
                std::fs::copy(folder.join(&name), golden.join(&name)).unwrap();
            }
        }
        eprintln!("goldens written under tests/golden/: say in the commit what changed and why");
        return;
    }
    let mut report = Vec::new();
    for (scene, folder) in SCENES.iter().zip(&folders) {
        let found = differences(&golden_dir(scene), folder);
        if !found.is_empty() {
            report.push(format!("{scene}:\n  {}", found.join("\n  ")));
        }
    }
    assert!(
        report.is_empty(),
        "plans differ from their goldens (if on purpose: MCPLAN_BLESS=1 cargo test -p mcplan-cli --test golden):\n{}",
        report.join("\n")
    );
}

/// The comparison itself: a number moved by more than the tolerance, a string changed, an
/// item added, a key missing, and a CSV cell moved are each reported; a number within the
/// tolerance and the build identity are not.
#[test]
fn the_comparison_reports_what_it_must_and_nothing_else() {
    let golden = serde_json::json!({
        "a": 1.0, "b": "x", "c": [1, 2], "d": {"e": true},
        "provenance": {"mcplan": {"commit": "abc"}}
    });
    let mut out = Vec::new();
    let same = serde_json::json!({
        "a": 1.0 + 1e-12, "b": "x", "c": [1, 2], "d": {"e": true},
        "provenance": {"mcplan": {"commit": "def"}}
    });
    compare("summary.json", &golden, &same, &mut out);
    assert!(out.is_empty(), "{out:?}");
    let changed = serde_json::json!({
        "a": 1.001, "b": "y", "c": [1, 2, 3], "provenance": {"mcplan": {"commit": "abc"}}
    });
    compare("summary.json", &golden, &changed, &mut out);
    assert_eq!(out.len(), 4, "{out:?}");
    assert!(out[0].starts_with("summary.json.a: 1 vs 1.001"), "{out:?}");
    let mut csv = Vec::new();
    compare_csv("t.csv", "t,x\n0,1.5\n", "t,x\n0,1.5000000000001\n", &mut csv);
    assert!(csv.is_empty(), "{csv:?}");
    compare_csv("t.csv", "t,x\n0,1.5\n", "t,x\n0,1.6\n", &mut csv);
    assert_eq!(csv, ["t.csv line 2: 0,1.5 vs 0,1.6"]);
}
