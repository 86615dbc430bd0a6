//! Every reader on every shipped recording, and malformed files: one-line errors, no panic.

use std::path::{Path, PathBuf};

use mcplan_mocap::readers::bvh::parse_bvh;
use mcplan_mocap::{LengthUnit, MocapError, ReadOptions, Recording, read_bytes, read_file};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/mocap")
        .join(name)
}

fn read(name: &str) -> Recording {
    read_file(&asset(name), &ReadOptions::default()).unwrap()
}

fn bytes(name: &str) -> Vec<u8> {
    std::fs::read(asset(name)).unwrap()
}

fn text(name: &str) -> String {
    std::fs::read_to_string(asset(name)).unwrap()
}

/// A clear error: one line, lower-case start after the format prefix, naming `what`.
fn one_line(e: MocapError, what: &str) -> String {
    let m = e.to_string();
    assert!(!m.contains('\n'), "one line: {m:?}");
    assert!(m.contains(what), "{m:?} should mention {what:?}");
    m
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= tol)
}

#[test]
fn c3d_cmu_85_12_markers_in_metres_z_up_with_prefixed_labels() {
    let r = read("cmu_85_12_breakdance_long.c3d");
    assert_eq!(r.format, "c3d");
    assert_eq!((r.frames(), r.points.len()), (4499, 41));
    assert!((r.times[1] - 1.0 / 120.0).abs() < 1e-9);
    assert!(r.points[0].name.starts_with("Male:"), "{}", r.points[0].name);
    let head = r.point("LFHD").expect("prefix-free lookup");
    let toe = r.point("Male:LTOE").expect("exact lookup");
    let (h, t) = (head.at(0).unwrap(), toe.at(0).unwrap());
    assert!(
        (1.4..2.0).contains(&h.z) && t.z.abs() < 0.1,
        "head {h:?} toe {t:?} (mm → m, z up)"
    );
    assert!(r.points.iter().all(|p| p.missing() == 0), "the CMU files have no gaps");
}

#[test]
fn c3d_vicon_sample_with_analog_channels_masks_negative_residuals() {
    let r = read("ezc3d_vicon_sample.c3d");
    assert_eq!((r.frames(), r.points.len()), (580, 51));
    assert!((r.times[1] - 0.01).abs() < 1e-9);
    let missing: usize = r.points.iter().map(|p| p.missing()).sum();
    let share = missing as f64 / (580.0 * 51.0);
    assert!((0.002..0.05).contains(&share), "about 1 % missing, got {share}");
    assert!(r.notes.iter().any(|n| n.contains("missing")));
    assert!(r.point("boite:").is_none() && r.points.iter().any(|p| p.name.starts_with("boite:")));
}

#[test]
fn c3d_truncated_inflated_and_broken_headers_are_errors() {
    let good = bytes("cmu_85_12_breakdance_long.c3d");
    let opts = ReadOptions::default();
    for cut in [good.len() - 1, good.len() / 2, 600, 100] {
        let e = read_bytes("t.c3d", &good[..cut], &opts).unwrap_err();
        one_line(e, "truncated");
    }
    // Inflated counts: 65535 markers × 65535 frames would make c3dio allocate ~100 GB.
    let mut inflated = good.clone();
    inflated[2..4].copy_from_slice(&u16::MAX.to_le_bytes());
    inflated[8..10].copy_from_slice(&u16::MAX.to_le_bytes());
    one_line(read_bytes("t.c3d", &inflated, &opts).unwrap_err(), "truncated");
    let mut no_key = good.clone();
    no_key[1] = 0;
    one_line(read_bytes("t.c3d", &no_key, &opts).unwrap_err(), "not a C3D");
    let mut block0 = good.clone();
    block0[0] = 0;
    one_line(read_bytes("t.c3d", &block0, &opts).unwrap_err(), "parameter section");
    let mut backwards = good.clone();
    backwards[6..8].copy_from_slice(&10u16.to_le_bytes());
    backwards[8..10].copy_from_slice(&5u16.to_le_bytes());
    one_line(
        read_bytes("t.c3d", &backwards, &opts).unwrap_err(),
        "before first frame",
    );
    let mut data_first = good.clone();
    data_first[16..18].copy_from_slice(&1u16.to_le_bytes());
    one_line(read_bytes("t.c3d", &data_first, &opts).unwrap_err(), "data section");
}

#[test]
fn bvh_cgspeed_drops_the_t_pose_and_matches_an_independent_fk() {
    let r = read("cmu_05_11_dance_dazfriendly.bvh");
    assert_eq!((r.frames(), r.first_frame), (591, 1));
    assert!(r.notes.iter().any(|n| n.contains("T-pose")), "{:?}", r.notes);
    assert!(r.notes.iter().any(|n| n.contains("Centimetre")), "{:?}", r.notes);
    // scripts/bvh_fk_oracle.py (rotation matrices, file axes, cm): file frame 1 and 300.
    // World = (x, −z, y) / 100.
    let world = |p: [f64; 3]| [p[0] / 100.0, -p[2] / 100.0, p[1] / 100.0];
    for (frame, name, oracle) in [
        (1, "lFoot", [29.351517, 7.896099, 169.911727]),
        (1, "rHand", [28.806024, 125.011380, 83.470154]),
        (1, "lFoot_End", [18.327537, 2.653005, 166.388818]),
        (300, "head", [-32.357746, 144.491492, 91.678970]),
        (300, "lFoot_End", [-46.271277, 5.334097, 107.979430]),
    ] {
        let got = r.point(name).unwrap().samples[frame - 1];
        assert!(
            close(got, world(oracle), 1e-7),
            "{name} at {frame}: {got:?} vs {:?}",
            world(oracle)
        );
    }
    let kept = read_file(
        &asset("cmu_05_11_dance_dazfriendly.bvh"),
        &ReadOptions {
            keep_t_pose: true,
            ..ReadOptions::default()
        },
    )
    .unwrap();
    assert_eq!((kept.frames(), kept.first_frame), (592, 0));
}

#[test]
fn bvh_iclone_playground_all_zyx_in_cm() {
    let r = read_file(
        &asset("cmu_01_08_playground_climb_iclone.bvh"),
        &ReadOptions {
            units: Some(LengthUnit::Centimetre),
            ..ReadOptions::default()
        },
    )
    .unwrap();
    assert_eq!((r.frames(), r.first_frame), (1305, 0));
    assert!((r.times[1] - 0.016667).abs() < 1e-9);
    let world = |p: [f64; 3]| [p[0] / 100.0, -p[2] / 100.0, p[1] / 100.0];
    for (frame, name, oracle) in [
        (0, "CC_Base_L_Foot", [16.347653, 16.600525, 13.994793]),
        (400, "CC_Base_L_Foot", [-107.378348, 109.029027, 265.140878]),
        (400, "CC_Base_R_Hand", [-101.061430, 184.952427, 195.401388]),
    ] {
        let got = r.point(name).unwrap().samples[frame];
        assert!(close(got, world(oracle), 1e-7), "{name} at {frame}: {got:?}");
    }
    // Orientations are rotations from the rest pose in world axes: bone directions agree.
    let (hip, knee, ankle) = (
        r.point("CC_Base_L_Thigh").unwrap(),
        r.point("CC_Base_L_Calf").unwrap(),
        r.point("CC_Base_L_Foot").unwrap(),
    );
    let q = r.orientation("CC_Base_L_Calf").unwrap().at(400).unwrap();
    let bone = ankle.at(400).unwrap() - knee.at(400).unwrap();
    let rest = parse_bvh(&text("cmu_01_08_playground_climb_iclone.bvh")).unwrap();
    let off = rest.joints.iter().find(|j| j.name == "CC_Base_L_Foot").unwrap().offset;
    let rest_world = nalgebra::Vector3::new(off[0], -off[2], off[1]) / 100.0;
    assert!((q * rest_world - bone).norm() < 1e-9);
    assert!(hip.at(0).is_some());
}

#[test]
fn bvh_malformed_files_name_the_line() {
    let good = text("cmu_05_11_dance_dazfriendly.bvh");
    let opts = ReadOptions::default();
    // One value short on the first frame row.
    let lines: Vec<&str> = good.lines().collect();
    let first = lines.iter().position(|l| l.starts_with("Frame Time")).unwrap() + 1;
    let mut short = lines.clone();
    let trimmed = short[first].trim_end().rsplit_once(' ').unwrap().0.to_string();
    short[first] = &trimmed;
    let e = read_bytes("x.bvh", short.join("\n").as_bytes(), &opts).unwrap_err();
    let m = one_line(e, "channels");
    assert!(m.contains(&format!("line {}", first + 1)), "{m}");
    // A wrong CHANNELS count shifts the hierarchy: the next token is not a joint keyword.
    let wrong = good.replacen(
        "CHANNELS 3 Zrotation Xrotation Yrotation",
        "CHANNELS 2 Zrotation Xrotation Yrotation",
        1,
    );
    one_line(read_bytes("x.bvh", wrong.as_bytes(), &opts).unwrap_err(), "line");
    let truncated = &good[..good.len() - 4000];
    one_line(read_bytes("x.bvh", truncated.as_bytes(), &opts).unwrap_err(), "bvh");
    for (bad, what) in [
        ("", "HIERARCHY"),
        (
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Qrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n",
            "unknown channel",
        ),
        ("HIERARCHY\nROOT a\n{\nOFFSET 0 0 nan\n", "not a finite number"),
        (
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0\n",
            "truncated",
        ),
        (
            "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION\nFrames: 1\nFrame Time: 0\n\n",
            "Frame Time",
        ),
    ] {
        one_line(read_bytes("x.bvh", bad.as_bytes(), &opts).unwrap_err(), what);
    }
}

#[test]
fn trc_opensim_walk() {
    let r = read("opensim_gait2392_subject01_walk1.trc");
    assert_eq!((r.frames(), r.points.len()), (151, 41));
    assert!((r.times[1] - 1.0 / 60.0).abs() < 1e-3, "times are written to the ms");
    let asis = r.point("R.ASIS").unwrap().at(0).unwrap();
    // File (617, 1055, 171) mm, y up → world (0.617, −0.171, 1.055) m.
    assert!(
        close([asis.x, asis.y, asis.z], [0.61724762, -0.17078198, 1.05527502], 1e-9),
        "{asis:?}"
    );
    let toe = r.point("L.Toe.Tip").unwrap();
    assert!(toe.samples.iter().all(|p| p[2] > -0.05 && p[2] < 0.3));
    let bad = text("opensim_gait2392_subject01_walk1.trc").replacen("\t41\tmm", "\t40\tmm", 1);
    one_line(
        read_bytes("x.trc", bad.as_bytes(), &ReadOptions::default()).unwrap_err(),
        "NumMarkers",
    );
    let mut lines: Vec<String> = text("opensim_gait2392_subject01_walk1.trc")
        .lines()
        .map(String::from)
        .collect();
    lines.truncate(100);
    one_line(
        read_bytes("x.trc", lines.join("\n").as_bytes(), &ReadOptions::default()).unwrap_err(),
        "NumFrames",
    );
}

#[test]
fn motive_csv_rigid_body_markers_and_untracked_cells() {
    let r = read("optitrack_motive_v121_sample_take.csv");
    assert_eq!(r.format, "motive");
    assert_eq!(r.frames(), 250);
    assert!(r.point("Rigid Body 1").is_some() && r.orientation("Rigid Body 1").is_some());
    assert!(r.point("Rigid Body 1_1").is_some());
    let never = r.points.iter().filter(|p| p.missing() == p.samples.len()).count();
    assert_eq!(never, 3, "3 markers have no data at all");
    assert!(r.notes.iter().any(|n| n.contains("never tracked")));
    // Unlabeled:108 at (−0.724, 0.717, 2.824) m y up → (−0.724, −2.824, 0.717).
    let u = r.point("Unlabeled:108").unwrap().at(0).unwrap();
    assert!(close([u.x, u.y, u.z], [-0.724127, -2.824065, 0.716956], 1e-9), "{u:?}");
    // The header rows missing: only the metadata and the data.
    let full = text("optitrack_motive_v121_sample_take.csv");
    let lines: Vec<&str> = full.lines().collect();
    let frame_row = lines.iter().position(|l| l.starts_with("Frame,")).unwrap();
    let mut cut: Vec<&str> = vec![lines[0]];
    cut.extend(&lines[frame_row + 1..]);
    one_line(
        read_bytes("x.csv", cut.join("\n").as_bytes(), &ReadOptions::default()).unwrap_err(),
        "Frame",
    );
    let mut partial: Vec<&str> = vec![lines[0]];
    partial.extend(&lines[frame_row - 1..]);
    one_line(
        read_bytes("x.csv", partial.join("\n").as_bytes(), &ReadOptions::default()).unwrap_err(),
        "header rows",
    );
}

#[test]
fn generic_csv_reads_points_and_rejects_ragged_rows() {
    let csv = "time,LFoot_x,LFoot_y,LFoot_z,note\n0.0,1,2,3,a\n0.1,1.5,2,,b\n0.2,2,2,3,c\n";
    let r = read_bytes("x.csv", csv.as_bytes(), &ReadOptions::default()).unwrap();
    assert_eq!((r.frames(), r.points.len()), (3, 1));
    assert_eq!(r.points[0].at(0).map(|p| [p.x, p.y, p.z]), Some([1.0, 2.0, 3.0]));
    assert!(r.points[0].at(1).is_none(), "an empty cell is a missing sample");
    let opts = ReadOptions::default();
    one_line(
        read_bytes("x.csv", b"time,a_x,a_y,a_z\n0,1,2,3\n1,2,3\n", &opts).unwrap_err(),
        "line 3",
    );
    one_line(
        read_bytes("x.csv", b"t,a_x,a_y,a_z\n0,1,2,3\n", &opts).unwrap_err(),
        "time",
    );
    one_line(read_bytes("x.csv", b"time,a_x,a_y\n0,1,2\n", &opts).unwrap_err(), "a_z");
    one_line(
        read_bytes("x.csv", b"time,a_x,a_y,a_z\n0,1,2,3\n0,1,2,3\n", &opts).unwrap_err(),
        "increase",
    );
}

#[test]
fn deepmimic_clips_have_constant_bones_and_times_from_durations() {
    for clip in [
        "deepmimic/humanoid3d_crawl.txt",
        "deepmimic/humanoid3d_getup_facedown.txt",
    ] {
        let r = read(clip);
        assert_eq!(r.points.len(), 15);
        let (knee, ankle) = (r.point("left_knee").unwrap(), r.point("left_ankle").unwrap());
        for f in 0..r.frames() {
            let d = (ankle.at(f).unwrap() - knee.at(f).unwrap()).norm();
            assert!((d - 0.40987).abs() < 1e-9, "{clip} frame {f}: shin {d}");
        }
        assert!((r.times[1] - 0.016666).abs() < 1e-9);
    }
    let crawl = read("deepmimic/humanoid3d_crawl.txt");
    assert_eq!(crawl.frames(), 177);
    // y up → z up: the pelvis is 0.17–0.40 m above the floor.
    let root = crawl.point("root").unwrap();
    assert!(root.samples.iter().all(|p| (0.1..0.45).contains(&p[2])));
    let opts = ReadOptions::default();
    one_line(
        read_bytes("x.txt", b"{\"Frames\": [[0.1, 1, 2]]}", &opts).unwrap_err(),
        "needs 44",
    );
    one_line(read_bytes("x.txt", b"{\"Frames\": [", &opts).unwrap_err(), "deepmimic");
    let zero_q = format!("{{\"Frames\": [[0.1, 0, 0, 0, 0, 0, 0, 0{}]]}}", ", 1".repeat(36));
    one_line(read_bytes("x.txt", zero_q.as_bytes(), &opts).unwrap_err(), "norm");
}

#[test]
fn unknown_extensions_and_missing_files_are_errors() {
    let opts = ReadOptions::default();
    one_line(read_bytes("x.fbx", b"", &opts).unwrap_err(), "unknown recording format");
    one_line(
        read_file(Path::new("/nonexistent/x.c3d"), &opts).unwrap_err(),
        "cannot read",
    );
}

#[test]
fn y_up_becomes_z_up_by_a_rotation_keeping_x() {
    let r = mcplan_mocap::UpAxis::Y.world_from_file();
    let m = r.to_rotation_matrix().into_inner();
    assert!((m.determinant() - 1.0).abs() < 1e-12, "right-handed");
    assert!((r * nalgebra::Vector3::y() - nalgebra::Vector3::z()).norm() < 1e-12);
    assert!((r * nalgebra::Vector3::x() - nalgebra::Vector3::x()).norm() < 1e-12);
    for (text, unit) in [
        ("mm", LengthUnit::Millimetre),
        ("Meters", LengthUnit::Metre),
        ("cm\0", LengthUnit::Centimetre),
    ] {
        assert_eq!(LengthUnit::parse(text), Some(unit));
    }
    assert_eq!(LengthUnit::parse("furlong"), None);
}

/// Issue 23: a short row or an unknown length unit is an error in every reader that has rows
/// or units (generic CSV: `generic_csv_reads_points_and_rejects_ragged_rows`; BVH:
/// `bvh_malformed_files_name_the_line`; DeepMimic: a frame of the wrong width).
#[test]
fn short_rows_and_unknown_units_are_errors() {
    let opts = ReadOptions::default();
    // Motive: frame 5 with 9 of its 49 cells; Length Units "Cubits"; no Length Units at all.
    let motive = text("optitrack_motive_v121_sample_take.csv");
    let mut lines: Vec<String> = motive.lines().map(String::from).collect();
    let frame_row = lines.iter().position(|l| l.starts_with("Frame,")).unwrap();
    let row = &mut lines[frame_row + 1 + 5];
    *row = row.split(',').take(9).collect::<Vec<_>>().join(",");
    let m = one_line(
        read_bytes("x.csv", lines.join("\n").as_bytes(), &opts).unwrap_err(),
        "9 of the 49 cells",
    );
    assert!(m.contains(&format!("line {}", frame_row + 1 + 5 + 1)), "{m}");
    let cubits = motive.replacen("Length Units,Meters", "Length Units,Cubits", 1);
    one_line(read_bytes("x.csv", cubits.as_bytes(), &opts).unwrap_err(), "\"Cubits\"");
    let told = ReadOptions {
        units: Some(LengthUnit::Metre),
        ..ReadOptions::default()
    };
    assert_eq!(read_bytes("x.csv", cubits.as_bytes(), &told).unwrap().frames(), 250);
    let more = motive.replacen("Total Exported Frames,250", "Total Exported Frames,251", 1);
    one_line(
        read_bytes("x.csv", more.as_bytes(), &opts).unwrap_err(),
        "Total Exported Frames is 251",
    );
    let unsaid = motive.replacen("Length Units,Meters,", "", 1);
    let r = read_bytes("x.csv", unsaid.as_bytes(), &opts).unwrap();
    assert!(r.notes.iter().any(|n| n.contains("no Length Units")), "{:?}", r.notes);
    // TRC: a row cut after 9 cells; Units "cubits".
    let trc = text("opensim_gait2392_subject01_walk1.trc");
    let mut lines: Vec<String> = trc.lines().map(String::from).collect();
    lines[10] = lines[10].split('\t').take(9).collect::<Vec<_>>().join("\t");
    one_line(
        read_bytes("x.trc", lines.join("\n").as_bytes(), &opts).unwrap_err(),
        "line 11: 9 cells, 41 markers need 125",
    );
    let cubits = trc.replacen("\t41\tmm", "\t41\tcubits", 1);
    one_line(read_bytes("x.trc", cubits.as_bytes(), &opts).unwrap_err(), "\"cubits\"");
    // C3D: POINT:UNITS "cu" instead of "mm".
    let mut c3d = bytes("cmu_85_12_breakdance_long.c3d");
    let at = c3d.windows(5).position(|w| w == b"UNITS").unwrap();
    let mm = at + c3d[at..].windows(2).position(|w| w == b"mm").unwrap();
    c3d[mm..mm + 2].copy_from_slice(b"cu");
    one_line(read_bytes("x.c3d", &c3d, &opts).unwrap_err(), "POINT:UNITS \"cu\"");
}

/// `levels` JOINT blocks nested in each other (`width` = 1) or side by side under the root.
fn bvh_of(levels: usize, nested: bool) -> String {
    let mut s = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n");
    for k in 0..levels {
        s += &format!("JOINT j{k}\n{{\nOFFSET 0 0.001 0\nCHANNELS 0\nEnd Site\n{{\nOFFSET 0 0 0\n}}\n");
        if !nested {
            s += "}\n";
        }
    }
    if nested {
        s += &"}\n".repeat(levels);
    }
    s + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n"
}

/// Issue 23: 100 000 nested JOINT blocks got no answer in 20 s (each name was compared with
/// every earlier one). Now the nesting stops at a limit with a message, and the same count of
/// joints side by side parses (linear; `benches/detect.rs` measures the scaling).
#[test]
fn bvh_nesting_has_a_limit_and_many_joints_parse() {
    let e = parse_bvh(&bvh_of(100_000, true)).unwrap_err();
    one_line(
        e,
        &format!("nested deeper than {}", mcplan_mocap::readers::bvh::MAX_BVH_DEPTH),
    );
    let deepest = parse_bvh(&bvh_of(mcplan_mocap::readers::bvh::MAX_BVH_DEPTH - 1, true)).unwrap();
    assert_eq!(deepest.joints.len(), 1 + 2 * 255);
    let wide = parse_bvh(&bvh_of(100_000, false)).unwrap();
    assert_eq!(wide.joints.len(), 1 + 200_000);
    assert_eq!(wide.joints[2].name, "j0_End");
    // Many end sites of one joint get distinct names, one joint named like one of them is
    // still a duplicate.
    let mut sites = String::from("HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n");
    sites += &"End Site\n{\nOFFSET 0 0 0\n}\n".repeat(3);
    let three = parse_bvh(&(sites.clone() + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n")).unwrap();
    let names: Vec<&str> = three.joints.iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["r", "r_End", "r_End2", "r_End3"]);
    let clash = sites + "JOINT r_End2\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0\n";
    one_line(parse_bvh(&clash).unwrap_err(), "\"r_End2\" defined twice");
}
