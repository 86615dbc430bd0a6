//! Detection on a constructed recording against a scene: short gaps interpolated, long gaps
//! masked and reported, G/M labels on the scene's box, and mapping errors.

use mcplan_mocap::{DetectionSettings, MappingProfile, ReadOptions, detect, read_bytes};
use mcplan_sequence::StateLabel;

const MAPPING: &str = r#"
name = "test"
[contact.LFoot]
points = ["f"]
[contact.RFoot]
points = ["g"]
"#;

/// 100 Hz, 3 s: the right foot rests on the ground; the left rests on the ground, steps onto
/// the thesis box (top 0.275 m, x 0.23–1.03 m) in frames 100–149 and rests there. Frames
/// `short` and `long` of the left foot are left empty.
fn recording_csv(short: std::ops::Range<usize>, long: std::ops::Range<usize>) -> String {
    let mut s = String::from("time,f_x,f_y,f_z,g_x,g_y,g_z\n");
    for i in 0..300 {
        let u = ((i as f64 - 100.0) / 50.0).clamp(0.0, 1.0);
        let f = [0.63 * u, 0.1, 0.275 * u + 0.1 * (u * std::f64::consts::PI).sin()];
        let cells = if short.contains(&i) || long.contains(&i) {
            ",,".to_string()
        } else {
            format!("{},{},{}", f[0], f[1], f[2])
        };
        s += &format!("{},{cells},0,-0.2,0\n", i as f64 * 0.01);
    }
    s
}

fn detect_on_box(csv: &str) -> mcplan_mocap::Detection {
    let rec = read_bytes("x.csv", csv.as_bytes(), &ReadOptions::default()).unwrap();
    let m = MappingProfile::from_toml(MAPPING).unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    detect(&rec, &m, Some(&scene), &DetectionSettings::default()).unwrap()
}

#[test]
fn a_step_onto_the_box_is_g_then_m_with_actions() {
    let d = detect_on_box(&recording_csv(0..0, 0..0));
    let labels: Vec<StateLabel> = d.sequence.states.iter().map(|s| s.label).collect();
    assert_eq!(labels, [StateLabel::G, StateLabel::G, StateLabel::M], "{:?}", d.phases);
    assert_eq!(d.sequence.states[1].action, "lift LFoot");
    assert_eq!(d.sequence.states[2].action, "place LFoot on box.top");
    let on_box = d.sequence.states[2].contact("LFoot").unwrap();
    assert_eq!(on_box.surface, "box.top");
    assert!((on_box.position[0] - 0.63).abs() < 1e-9 && (on_box.position[2] - 0.275).abs() < 1e-12);
    assert_eq!(d.sequence.obstacle_height, Some(0.275));
    // The mapping has feet only: no hip or pelvis to measure the leg from.
    assert_eq!(d.warnings.len(), 1, "{:?}", d.warnings);
    assert!(d.warnings[0].starts_with("leg length not measured"), "{:?}", d.warnings);
    assert_eq!(d.leg_length, None);
    assert!(d.orientation_sources["LFoot"].starts_with("none"));
    assert!(
        d.sequence.states[2]
            .contacts
            .iter()
            .all(|c| c.quaternion_xyzw.is_none())
    );
}

#[test]
fn short_gaps_are_interpolated_long_ones_masked_and_reported() {
    let d = detect_on_box(&recording_csv(50..55, 200..240));
    assert!(
        d.notes
            .iter()
            .any(|n| n.contains("LFoot: 5 missing frames interpolated")),
        "{:?}",
        d.notes
    );
    // The 5-frame gap changes nothing: the left foot stays on the ground through it.
    let early = d.runs.iter().find(|r| r.link == "LFoot" && r.frames[0] == 0).unwrap();
    assert!(early.frames[1] >= 90, "{early:?}");
    // The 0.4 s gap is a hole in the contact, and said so; never bridged.
    assert!(
        d.warnings.iter().any(|w| w.contains("LFoot missing in frames 200–239")),
        "{:?}",
        d.warnings
    );
    assert!(
        d.runs
            .iter()
            .all(|r| !(r.link == "LFoot" && r.frames[0] <= 220 && 220 <= r.frames[1]))
    );
    let labels: Vec<StateLabel> = d.sequence.states.iter().map(|s| s.label).collect();
    assert_eq!(
        labels,
        [
            StateLabel::G,
            StateLabel::G,
            StateLabel::M,
            StateLabel::G,
            StateLabel::M
        ]
    );
}

#[test]
fn mapping_errors_name_the_culprit() {
    let rec = read_bytes("x.csv", recording_csv(0..0, 0..0).as_bytes(), &ReadOptions::default()).unwrap();
    let settings = DetectionSettings::default();
    let missing = MappingProfile::from_toml(&MAPPING.replace("[\"g\"]", "[\"LWRA\"]")).unwrap();
    let e = detect(&rec, &missing, None, &settings).unwrap_err().to_string();
    assert!(
        e.contains("contact RFoot: point \"LWRA\" is not in the csv recording"),
        "{e}"
    );
    for (text, what) in [
        ("name = \"x\"\n", "missing field `contact`"),
        ("name = \"x\"\n[contact.LFoot]\npoints = []\n", "`points` is empty"),
        (
            "name = \"x\"\n[contact.LFoot]\npoints = [\"a\"]\nradius = 1\n",
            "line 4",
        ),
        (
            "name = \"x\"\n[contact.LFoot]\npoints = [\"a\"]\noffsets = [[0, 0, 1]]\n",
            "need a `frame`",
        ),
    ] {
        let e = MappingProfile::from_toml(text).unwrap_err().to_string();
        assert!(
            e.starts_with("mapping: ") && e.contains(what) && !e.contains('\n'),
            "{e}"
        );
    }
    let bad = DetectionSettings {
        z_release: 0.01,
        ..DetectionSettings::default()
    };
    let m = MappingProfile::from_toml(MAPPING).unwrap();
    assert!(
        detect(&rec, &m, None, &bad)
            .unwrap_err()
            .to_string()
            .contains("z_release")
    );
}

#[test]
fn every_shipped_mapping_parses() {
    for (name, _) in mcplan_mocap::BUILTIN_MAPPINGS {
        let m = MappingProfile::builtin(name).unwrap().unwrap();
        assert_eq!(m.name, name);
        for c in ["LHand", "RHand", "LElbow", "RElbow", "LKnee", "RKnee", "LFoot", "RFoot"] {
            assert!(m.contacts.contains_key(c), "{name}: {c}");
        }
        assert!(m.segments.contains_key("pelvis"), "{name}");
    }
}
