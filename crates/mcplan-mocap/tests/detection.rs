//! Contact detection on real recordings, against frame ranges found independently (the shared
//! data README's Python FK pass; `scripts/c3d_floor_contacts.py` for CMU 85_12).

use std::path::{Path, PathBuf};

use mcplan_mocap::{ActionKind, Detection, DetectionSettings, MappingProfile, contact_sequence_from_file};
use mcplan_sequence::StateLabel;

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/mocap")
        .join(name)
}

fn run(file: &str, mapping: &str) -> Detection {
    let m = MappingProfile::builtin(mapping).unwrap().unwrap();
    contact_sequence_from_file(&asset(file), &m, None, &DetectionSettings::default()).unwrap()
}

fn run_on_scene(file: &str, mapping: &str, scene: &mcplan_scene::Scene) -> Detection {
    let m = MappingProfile::builtin(mapping).unwrap().unwrap();
    contact_sequence_from_file(&asset(file), &m, Some(scene), &DetectionSettings::default()).unwrap()
}

/// Fraction of frames `a..=b` in which `link` touches `surface`.
fn on(d: &Detection, link: &str, surface: &str, a: usize, b: usize) -> f64 {
    let hits = (a..=b)
        .filter(|&f| {
            d.runs
                .iter()
                .any(|r| r.link == link && r.surface == surface && r.frames[0] <= f && f <= r.frames[1])
        })
        .count();
    hits as f64 / (b + 1 - a) as f64
}

fn runs_of(d: &Detection, link: &str) -> String {
    d.runs
        .iter()
        .filter(|r| r.link == link)
        .map(|r| format!("{}@{} {}–{}", r.link, r.surface, r.frames[0], r.frames[1]))
        .collect::<Vec<_>>()
        .join(", ")
}

#[test]
fn cmu_85_12_floor_work_hands_elbow_and_knee_on_the_floor() {
    let d = run("cmu_85_12_breakdance_long.c3d", "cmu41_c3d");
    // Independent ranges (lowest marker < 7 cm above z = 0 and slower than 0.5 m/s for
    // ≥ 0.1 s, scripts/c3d_floor_contacts.py): hands 2184–2254, 2416–2460, 3473–3537 (left),
    // 2395–2500, 3343–3432 (right); left elbow 3142–3260; right knee 3832–3854.
    for (link, a, b) in [
        ("LHand", 2190, 2250),
        ("LHand", 2420, 2455),
        ("LHand", 3480, 3530),
        ("RHand", 2400, 2495),
        ("RHand", 3350, 3425),
        ("LElbow", 3150, 3255),
        ("RKnee", 3836, 3852),
    ] {
        let f = on(&d, link, "ground", a, b);
        assert!(
            f >= 0.8,
            "{link} on the floor in {a}–{b}: {f:.2}; runs: {}",
            runs_of(&d, link)
        );
    }
    // And not where the independent pass finds none: no knee or elbow down while dancing
    // upright (the first 2000 frames), no right elbow at all.
    for link in ["LKnee", "RKnee", "LElbow", "RElbow"] {
        assert_eq!(on(&d, link, "ground", 0, 2000), 0.0, "{link}: {}", runs_of(&d, link));
    }
    assert!(d.runs.iter().all(|r| r.link != "RElbow"), "{}", runs_of(&d, "RElbow"));
    assert_eq!(d.surfaces.len(), 1, "only the floor in this take");
    assert!(d.ground_height.abs() < 0.03, "ground at {}", d.ground_height);
    assert!(d.sequence.states.iter().all(|s| s.label == StateLabel::G));
}

#[test]
fn playground_climb_finds_the_steps_and_the_platform_and_puts_the_feet_on_them() {
    let d = run("cmu_01_08_playground_climb_iclone.bvh", "iclone_cc3_bvh");
    let heights: Vec<f64> = d.surfaces.iter().map(|s| s.height_above_ground).collect();
    let find = |h: f64| {
        d.surfaces
            .iter()
            .find(|s| s.inferred && (s.height_above_ground - h).abs() < 0.04)
            .map(|s| s.surface.name.clone())
            .unwrap_or_else(|| panic!("no surface near {h} m: {heights:?}"))
    };
    let (step1, step2, platform) = (find(0.33), find(0.63), find(0.92));
    // README ranges (60 fps): step 1 right foot 221–260; step 2 left 258–307, right 508–556;
    // platform right 309–456, left 351–387 and 437–520.
    for (link, surface, a, b) in [
        ("RFoot", &step1, 221, 260),
        ("LFoot", &step2, 258, 307),
        ("RFoot", &step2, 508, 556),
        ("RFoot", &platform, 309, 456),
        ("LFoot", &platform, 351, 387),
        ("LFoot", &platform, 437, 520),
    ] {
        let f = on(&d, link, surface, a, b);
        assert!(
            f >= 0.9,
            "{link} on {surface} in {a}–{b}: {f:.2}; runs: {}",
            runs_of(&d, link)
        );
    }
    // Ground first, on the obstacle later: the labels go G → M → O.
    let labels: Vec<StateLabel> = d.sequence.states.iter().map(|s| s.label).collect();
    let first_o = labels.iter().position(|l| *l == StateLabel::O).expect("an O state");
    assert_eq!(labels[0], StateLabel::G);
    assert!(labels[..first_o].contains(&StateLabel::M), "{labels:?}");
    assert!(d.sequence.obstacle_height.is_some_and(|h| (h - 0.92).abs() < 0.04));
}

#[test]
fn deepmimic_crawl_alternates_forearm_and_knee_support() {
    let d = run("deepmimic/humanoid3d_crawl.txt", "deepmimic_humanoid3d");
    // README: the left knee lifts 20–72 while the right knee (and, within 9 cm, the left
    // forearm) holds; the right knee lifts 109–157 while the left knee holds; the right elbow
    // is planted 79–110.
    let f = |l, a, b| on(&d, l, "ground", a, b);
    assert!(
        f("RKnee", 30, 70) >= 0.9 && f("LKnee", 30, 70) <= 0.1,
        "{}",
        runs_of(&d, "LKnee")
    );
    assert!(
        f("LKnee", 120, 155) >= 0.9 && f("RKnee", 120, 155) <= 0.1,
        "{}",
        runs_of(&d, "RKnee")
    );
    assert!(
        f("LElbow", 0, 12) >= 0.9 && f("LElbow", 30, 60) >= 0.8,
        "{}",
        runs_of(&d, "LElbow")
    );
    assert!(
        f("RElbow", 90, 110) >= 0.9 && f("RElbow", 30, 60) == 0.0,
        "{}",
        runs_of(&d, "RElbow")
    );
    // The diagonal pairs appear as states: right knee with the left forearm, left knee with
    // the right forearm, each without the other knee.
    let has = |s: &mcplan_sequence::ContactState, n: &str| s.contact(n).is_some();
    assert!(
        d.sequence
            .states
            .iter()
            .any(|s| has(s, "RKnee") && has(s, "LElbow") && !has(s, "LKnee"))
    );
    assert!(
        d.sequence
            .states
            .iter()
            .any(|s| has(s, "LKnee") && has(s, "RElbow") && !has(s, "RKnee"))
    );
}

#[test]
fn deepmimic_getup_face_down_goes_through_hands_and_knees() {
    let d = run("deepmimic/humanoid3d_getup_facedown.txt", "deepmimic_humanoid3d");
    // README: hands and knees in 47–67 (both knees from 60), then the feet come under the body
    // and the person stands on both feet from 136.
    let f = |l, a, b| on(&d, l, "ground", a, b);
    for l in ["LHand", "RHand", "LKnee"] {
        assert!(f(l, 47, 62) >= 0.9, "{l}: {}", runs_of(&d, l));
    }
    assert!(f("RKnee", 60, 63) >= 0.9, "{}", runs_of(&d, "RKnee"));
    let at_60 = d
        .phases
        .iter()
        .find(|p| p.frames[0] <= 60 && 60 <= p.frames[1])
        .unwrap();
    for l in ["LHand", "RHand", "LKnee", "RKnee"] {
        assert!(at_60.contacts.contains(&format!("{l}@ground")), "{:?}", at_60.contacts);
    }
    let last = d.sequence.states.last().unwrap();
    let mut names: Vec<&str> = last.contacts.iter().map(|c| c.name.as_str()).collect();
    names.sort();
    assert_eq!(names, ["LFoot", "RFoot"]);
    assert!(d.phases.last().unwrap().frames[0] <= 140);
}

#[test]
fn the_policy_pairs_every_state_with_its_action() {
    let d = run("cmu_01_08_playground_climb_iclone.bvh", "iclone_cc3_bvh");
    assert_eq!(d.policy.entries.len(), d.sequence.states.len());
    assert_eq!(d.policy.entries[0].action, ActionKind::Start);
    for (k, (e, s)) in d.policy.entries.iter().zip(&d.sequence.states).enumerate() {
        assert_eq!(e.state, k);
        assert_eq!(e.label, s.label);
        assert_eq!(e.contacts.len(), s.contacts.len());
        if k > 0 {
            let prev = &d.sequence.states[k - 1];
            match e.action {
                // A placed link is in contact now and was not (or was elsewhere) before.
                ActionKind::Place => assert!(e.links.iter().all(|l| s.contact(l).is_some())),
                ActionKind::Lift => assert!(
                    e.links
                        .iter()
                        .all(|l| s.contact(l).is_none() && prev.contact(l).is_some())
                ),
                ActionKind::Move => assert!(e.distance.is_some_and(|m| m > 0.0)),
                ActionKind::Start => panic!("start after the first state"),
            }
        }
    }
    // Feet lie flat, turned as demonstrated (heading from a joint triad); hands carry none.
    for c in d.sequence.states.iter().flat_map(|s| &s.contacts) {
        match c.name.as_str() {
            "LFoot" | "RFoot" => {
                let q = c.quaternion_xyzw.expect("a foot heading");
                assert!(q[0].abs() < 1e-12 && q[1].abs() < 1e-12, "{q:?}");
            }
            _ => assert!(c.quaternion_xyzw.is_none()),
        }
    }
    assert!(d.orientation_sources["LFoot"].contains("heading only"));
    // Step 1: feet at the initial and goal states.
    for s in [&d.sequence.states[0], d.sequence.states.last().unwrap()] {
        assert!(s.contact("LFoot").is_some() && s.contact("RFoot").is_some());
    }
}

#[test]
fn inferred_plateaus_can_be_renamed_onto_a_scene() {
    let d = run("cmu_01_08_playground_climb_iclone.bvh", "iclone_cc3_bvh");
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let seq = d.sequence_for_scene(&scene).unwrap();
    let mut aligned = d.clone();
    aligned.align_to_start().unwrap();
    // The feet start at the origin and the first step up lies ahead, on +x.
    let start = &aligned.sequence.states[0];
    let mid =
        |k: usize| (start.contact("LFoot").unwrap().position[k] + start.contact("RFoot").unwrap().position[k]) / 2.0;
    assert!(mid(0).abs() < 1e-9 && mid(1).abs() < 1e-9);
    let up = aligned
        .sequence
        .states
        .iter()
        .flat_map(|s| &s.contacts)
        .find(|c| c.surface != "ground")
        .unwrap();
    assert!(up.position[0] > 0.5 && up.position[1].abs() < 1e-9, "{:?}", up.position);
    let mut with_scene = run_on_scene("cmu_01_08_playground_climb_iclone.bvh", "iclone_cc3_bvh", &scene);
    assert!(with_scene.align_to_start().is_err());
    let surfaces: std::collections::BTreeSet<&str> = seq
        .states
        .iter()
        .flat_map(|s| &s.contacts)
        .map(|c| c.surface.as_str())
        .collect();
    assert_eq!(surfaces.into_iter().collect::<Vec<_>>(), ["box.top", "ground"]);
    let bare = mcplan_scene::Scene::from_toml(
        "[ground]\nheight = 0.0\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n",
    );
    if let Ok(bare) = bare {
        assert!(
            d.sequence_for_scene(&bare)
                .unwrap_err()
                .to_string()
                .contains("no obstacle")
        );
    }
}
