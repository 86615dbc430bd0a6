//! A valid clip gives a valid sequence, or an error that is not the detector's own: short
//! clips (one detected state, which is both the initial and the goal state), a contact near two
//! surfaces, a scene whose box is under the recording's feet. `detect` checks the sequence it
//! builds, so "the detected sequence is invalid" is a detector bug, whatever the input.

use mcplan_mocap::{DetectionSettings, MappingProfile, ReadOptions, Recording, detect, read_bytes, read_file};
use mcplan_scene::Scene;
use proptest::prelude::*;

fn asset(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/mocap")
        .join(rel)
}

/// The first `n` frames of `rec`.
fn first_frames(rec: &Recording, n: usize) -> Recording {
    let mut r = rec.clone();
    r.times.truncate(n);
    for t in &mut r.points {
        t.samples.truncate(n);
    }
    for t in &mut r.orientations {
        t.samples.truncate(n);
    }
    r
}

/// Detects, and fails the test on an invalid detected sequence (other errors are the input's).
fn detect_checked(rec: &Recording, m: &MappingProfile, scene: Option<&Scene>, what: &str) -> Option<usize> {
    match detect(rec, m, scene, &DetectionSettings::default()) {
        Ok(d) => {
            d.sequence.validate().unwrap();
            Some(d.sequence.states.len())
        }
        Err(e) => {
            let e = e.to_string();
            assert!(!e.contains("detected sequence is invalid"), "{what}: {e}");
            None
        }
    }
}

#[test]
fn the_first_frames_of_every_shipped_clip_give_a_valid_sequence() {
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    for (file, mapping) in [
        ("cmu_85_12_breakdance_long.c3d", "cmu41_c3d"),
        ("cmu_01_08_playground_climb_iclone.bvh", "iclone_cc3_bvh"),
        ("cmu_05_11_dance_dazfriendly.bvh", "cgspeed_cmu_bvh"),
        ("deepmimic/humanoid3d_crawl.txt", "deepmimic_humanoid3d"),
    ] {
        let m = MappingProfile::builtin(mapping).unwrap().unwrap();
        let rec = read_file(&asset(file), &m.read_options()).unwrap();
        let mut one_state = 0;
        for n in [2, 3, 5, 10, 30] {
            let r = first_frames(&rec, n);
            let what = format!("{file}, {n} frames");
            // With the scene each of these clips is one state: both feet added once each.
            if detect_checked(&r, &m, Some(&scene), &what) == Some(1) {
                one_state += 1;
            }
            detect_checked(&r, &m, None, &what);
        }
        assert!(one_state > 0, "{file}: no one-state clip, the case this test is for");
    }
}

const FEET: &str = r#"
name = "feet"
[contact.LFoot]
points = ["l"]
[contact.RFoot]
points = ["r"]
"#;

/// `n` frames at 100 Hz of two still feet at `l` and `r` (world, metres) as a generic CSV.
fn still_feet_csv(n: usize, l: [f64; 3], r: [f64; 3]) -> String {
    let mut s = String::from("time,l_x,l_y,l_z,r_x,r_y,r_z\n");
    for i in 0..n {
        s += &format!(
            "{},{},{},{},{},{},{}\n",
            i as f64 * 0.01,
            l[0],
            l[1],
            l[2],
            r[0],
            r[1],
            r[2]
        );
    }
    s
}

/// The same clip as a TRC file (y up, mm), the reader's own conventions.
fn still_feet_trc(n: usize, l: [f64; 3], r: [f64; 3]) -> String {
    let mut s = String::from("PathFileType\t4\t(X/Y/Z)\tx.trc\n");
    s += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n";
    s += &format!("100\t100\t{n}\t2\tmm\n");
    s += "Frame#\tTime\tl\t\t\tr\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n";
    // World z up is file y up: world (x, y, z) = file (x, -z, y).
    let file = |p: [f64; 3]| [p[0] * 1e3, p[2] * 1e3, -p[1] * 1e3];
    for i in 0..n {
        let (a, b) = (file(l), file(r));
        s += &format!(
            "{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\n",
            i + 1,
            i as f64 * 0.01,
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2]
        );
    }
    s
}

#[test]
fn a_one_state_clip_adds_each_foot_once_in_csv_and_trc() {
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let m = MappingProfile::from_toml(FEET).unwrap();
    // Feet 8 cm above the ground (beyond z_thresh) for 10 frames: no contact is detected, so
    // the one state is made of the feet added at the initial state, and it is the goal state.
    let (l, r) = ([0.0, 0.1, 0.08], [0.0, -0.1, 0.08]);
    for (name, text) in [("x.csv", still_feet_csv(10, l, r)), ("x.trc", still_feet_trc(10, l, r))] {
        let rec = read_bytes(name, text.as_bytes(), &ReadOptions::default()).unwrap();
        let d = detect(&rec, &m, Some(&scene), &DetectionSettings::default()).unwrap();
        assert_eq!(d.sequence.states.len(), 1, "{name}: {:?}", d.phases);
        let names: Vec<&str> = d.sequence.states[0].contacts.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["LFoot", "RFoot"], "{name}");
        // Added from the initial frame, on the ground under it.
        let lf = d.sequence.states[0].contact("LFoot").unwrap();
        assert_eq!(lf.surface, "ground");
        assert!((lf.position[1] - 0.1).abs() < 1e-9, "{name}: {:?}", lf.position);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Short still or stepping clips with feet anywhere near the thesis box: on the ground
    /// beside it, on the ground *under* it (the box of the scene where the recording has
    /// none), on its top, across its edge (near two surfaces), or hovering between.
    #[test]
    fn short_clips_near_the_box_give_valid_sequences(
        n in 2usize..40,
        l in (-0.2f64..1.2, -0.8f64..0.8, prop::sample::select(vec![0.0, 0.02, 0.05, 0.15, 0.25, 0.275, 0.3])),
        r in (-0.2f64..1.2, -0.8f64..0.8, prop::sample::select(vec![0.0, 0.02, 0.05, 0.15, 0.25, 0.275, 0.3])),
        step in (0usize..40, -0.3f64..0.3, -0.3f64..0.3),
    ) {
        let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
        let m = MappingProfile::from_toml(FEET).unwrap();
        let (l, r) = ([l.0, l.1, l.2], [r.0, r.1, r.2]);
        // The left foot jumps by `step` at frame `step.0` (a step across the box edge).
        let mut text = String::from("time,l_x,l_y,l_z,r_x,r_y,r_z\n");
        for i in 0..n {
            let (dx, dz) = if i >= step.0 { (step.1, step.2) } else { (0.0, 0.0) };
            text += &format!("{},{},{},{},{},{},{}\n", i as f64 * 0.01, l[0] + dx, l[1], (l[2] + dz).max(-0.05), r[0], r[1], r[2]);
        }
        let rec = read_bytes("x.csv", text.as_bytes(), &ReadOptions::default()).unwrap();
        detect_checked(&rec, &m, Some(&scene), &text);
    }
}
