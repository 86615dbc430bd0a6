//! The same plan executed by both engines (cargo feature `mujoco`; see
//! scripts/fetch_mujoco.sh): rapier and MuJoCo must agree on success and on the contact
//! sequence, the order in which the planned supports first touch their surfaces.
#![cfg(feature = "mujoco")]

mod util;

use mcplan_sim::SimulationReport;
use mcplan_trajectory::Motion;
use util::Sandbox;

/// Each planned support's first touch of its planned surface (from a little before its phase,
/// as a contact may land early): (planned start, contact@surface, time).
fn landings(motion: &Motion, r: &SimulationReport) -> Vec<(f64, String, f64)> {
    motion
        .contact_phases
        .iter()
        .filter(|p| p.start > 0.0 && p.end > p.start)
        .filter_map(|p| {
            let contact = p.contact.replace("Toe", "Foot");
            r.contacts
                .iter()
                .filter(|c| c.contact == contact && c.surface.starts_with(&p.surface))
                .flat_map(|c| &c.intervals)
                .map(|i| i[0])
                .filter(|&t| t >= p.start - 10.0 && t <= p.end)
                .reduce(f64::min)
                .map(|t| (p.start, format!("{contact}@{}", p.surface), t))
        })
        .collect()
}

/// The planned steps (contacts landing together in one move share a start) in the order the
/// engine made them: each step's contacts, the steps ordered by their first touch.
fn sequence(mut l: Vec<(f64, String, f64)>) -> Vec<Vec<String>> {
    l.sort_by(|a, b| a.2.total_cmp(&b.2));
    let mut steps: Vec<(f64, Vec<String>)> = Vec::new();
    for (start, name, _) in l {
        match steps.iter_mut().find(|s| (s.0 - start).abs() < 1e-6) {
            Some(s) => s.1.push(name),
            None => steps.push((start, vec![name])),
        }
    }
    steps
        .into_iter()
        .map(|(_, mut names)| {
            names.sort();
            names
        })
        .collect()
}

#[test]
fn rapier_and_mujoco_agree_on_the_thesis_climb() {
    let s = Sandbox::new();
    let plan = s.path("plan");
    s.run(&["climb", "--no-simulate", "--out", plan.to_str().unwrap()]).ok();
    let motion = Motion::from_json(&std::fs::read_to_string(plan.join("motion.json")).unwrap()).unwrap();
    // The engines are compared under the thesis's controllers alone: contact seeking reacts to
    // each engine's own contact detections (a hand 1 mm apart in one is pushed down), so with it
    // on, MuJoCo also lands the last knee, which rapier does not (its left foot rests on the
    // box top from 384 s), and lifts its left foot for 0.15 s at 177 s. With the defaults both
    // must still succeed.
    let thesis = s.write("thesis_controllers.json", "{\"contact_seeking_speed\": 0}");
    let run = |engine: &str, settings: Option<&std::path::Path>| -> SimulationReport {
        let mut args = vec!["simulate", "--plan", plan.to_str().unwrap(), "--engine", engine];
        if let Some(path) = settings {
            args.extend(["--settings", path.to_str().unwrap()]);
        }
        s.run(&args).ok();
        serde_json::from_str(&std::fs::read_to_string(plan.join("simulation.json")).unwrap()).unwrap()
    };
    let (rapier, mujoco) = (run("rapier", None), run("mujoco", None));
    assert!(
        rapier.success && mujoco.success,
        "{} / {}",
        rapier.outcome,
        mujoco.outcome
    );
    let (rapier, mujoco) = (run("rapier", Some(&thesis)), run("mujoco", Some(&thesis)));
    assert_eq!((rapier.engine.as_str(), mujoco.engine.as_str()), ("rapier", "mujoco"));
    assert_eq!(
        rapier.success, mujoco.success,
        "{} / {}",
        rapier.outcome, mujoco.outcome
    );
    let (a, b) = (
        sequence(landings(&motion, &rapier)),
        sequence(landings(&motion, &mujoco)),
    );
    assert!(a.len() >= 6, "{a:?}");
    assert_eq!(a, b, "rapier {a:?}\nmujoco {b:?}");
}
