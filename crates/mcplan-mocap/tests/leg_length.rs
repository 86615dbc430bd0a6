//! The demonstrator's leg length (`Detection::leg_length`) and the retargeting scale from it,
//! on the shipped recordings against `scripts/leg_length_oracle.py` (pure Python on the raw
//! files: its own C3D reader, BVH and DeepMimic forward kinematics; no mcplan code), and on
//! constructed recordings.

use std::path::{Path, PathBuf};

use mcplan_mocap::{
    Detection, DetectionSettings, MappingProfile, ReadOptions, contact_sequence_from_file, detect, read_bytes,
};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets/mocap")
        .join(name)
}

fn run(file: &str, mapping: &str) -> Detection {
    let m = MappingProfile::builtin(mapping).unwrap().unwrap();
    contact_sequence_from_file(&asset(file), &m, None, &DetectionSettings::default()).unwrap()
}

/// `file`'s leg length is within 5 mm of the oracle's and inside `range`.
fn check(file: &str, mapping: &str, oracle: f64, range: [f64; 2]) -> Detection {
    let d = run(file, mapping);
    let l = d
        .leg_length
        .unwrap_or_else(|| panic!("{file}: no leg length: {:?}", d.warnings));
    assert!((l - oracle).abs() < 0.005, "{file}: {l:.4} m, oracle {oracle:.4} m");
    assert!(range[0] <= l && l <= range[1], "{file}: {l:.4} m outside {range:?}");
    assert!(
        !d.warnings.iter().any(|w| w.contains("leg length")),
        "{file}: {:?}",
        d.warnings
    );
    assert_eq!(
        d.notes.iter().filter(|n| n.starts_with("leg length")).count(),
        2,
        "both sides measured: {:?}",
        d.notes
    );
    d
}

#[test]
fn cmu_85_12_c3d_waist_markers_to_feet() {
    // Oracle: L 0.9929, R 0.9903 (4499 frames each) → 0.9916 m. The hip points are the
    // waist markers (mean of xFWT and xBWT), which sit some 5–10 cm above the hip joint
    // centre, so this is an adult's leg (hip joint to sole ≈ 0.85–0.95 m) plus that.
    check("cmu_85_12_breakdance_long.c3d", "cmu41_c3d", 0.9916, [0.85, 1.05]);
}

#[test]
fn cmu_bvh_skeletons_thigh_joint_to_feet() {
    // Playground (CC3 character, not the actor's proportions): oracle L 0.9605, R 0.9825 →
    // 0.9715 m; the rig's straight leg (offsets only, thigh joint to mean of foot and toe
    // base) is 1.041 m, which the 90th percentile must stay under.
    check(
        "cmu_01_08_playground_climb_iclone.bvh",
        "iclone_cc3_bvh",
        0.9715,
        [0.85, 1.041],
    );
    // cgspeed CMU 05_11 (cm, T-pose frame 0 dropped): oracle L 0.7988, R 0.8184 → 0.8086 m;
    // straight leg 0.838 m.
    check(
        "cmu_05_11_dance_dazfriendly.bvh",
        "cgspeed_cmu_bvh",
        0.8086,
        [0.75, 0.838],
    );
}

#[test]
fn deepmimic_humanoid3d_hip_to_foot_box_centre() {
    // The character (humanoid3d_character.txt): hip → knee 0.4215 m, knee → ankle 0.4099 m,
    // foot box centre (0.045, -0.0225, 0) from the ankle: 0.855 m with the leg straight and
    // the ankle neutral, at most 0.8314 + 0.0503 = 0.882 m with the toes pointed.
    // Oracle: crawl L 0.8448, R 0.8331 → 0.8389 m; get-up L 0.8742, R 0.8611 → 0.8677 m.
    let crawl = check(
        "deepmimic/humanoid3d_crawl.txt",
        "deepmimic_humanoid3d",
        0.8389,
        [0.8, 0.882],
    );
    let getup = check(
        "deepmimic/humanoid3d_getup_facedown.txt",
        "deepmimic_humanoid3d",
        0.8677,
        [0.8, 0.882],
    );
    // One character: the two clips agree to a few per cent.
    let (a, b) = (crawl.leg_length.unwrap(), getup.leg_length.unwrap());
    assert!((a - b).abs() / b < 0.05, "crawl {a:.4} m, get-up {b:.4} m");
}

#[test]
fn retarget_scale_is_robot_over_demonstrator_and_serialises() {
    let d = run("deepmimic/humanoid3d_getup_facedown.txt", "deepmimic_humanoid3d");
    let l = d.leg_length.unwrap();
    let s = d.retarget_scale(0.6).unwrap();
    assert!((s - 0.6 / l).abs() < 1e-12 && s < 1.0);
    assert_eq!(d.retarget_scale(l), Some(1.0));
    for bad in [0.0, -0.5, f64::NAN, f64::INFINITY] {
        assert_eq!(d.retarget_scale(bad), None, "robot leg {bad}");
    }
    let json = serde_json::to_value(&d).unwrap();
    assert_eq!(json["leg_length"].as_f64(), Some(l));
}

/// 100 Hz, 1 s: a hip point `h` 0.9 m above a left foot `f` standing still, the knee bent
/// (hip 0.6 m up) in frames 20–79; the right foot `g` in place, no right hip.
fn standing_csv() -> String {
    let mut s = String::from("time,h_x,h_y,h_z,f_x,f_y,f_z,g_x,g_y,g_z\n");
    for i in 0..100 {
        let z = if (20..80).contains(&i) { 0.6 } else { 0.9 };
        s += &format!("{},0,0.1,{z},0,0.1,0,0,-0.1,0\n", i as f64 * 0.01);
    }
    s
}

fn detect_csv(mapping: &str) -> Detection {
    let rec = read_bytes("x.csv", standing_csv().as_bytes(), &ReadOptions::default()).unwrap();
    let m = MappingProfile::from_toml(mapping).unwrap();
    detect(&rec, &m, None, &DetectionSettings::default()).unwrap()
}

const FEET: &str = r#"
name = "test"
[contact.LFoot]
points = ["f"]
[contact.RFoot]
points = ["g"]
"#;

#[test]
fn bent_knees_do_not_shorten_the_leg_and_a_missing_hip_is_one_side_only() {
    // 60 of 100 frames bent: the median would be 0.6 m; the 90th percentile is the straight
    // leg.
    let d = detect_csv(&format!("{FEET}[segment.left_hip]\norigin = [\"h\"]\n"));
    assert_eq!(d.leg_length, Some(0.9), "{:?}", d.notes);
    assert!(
        d.notes
            .iter()
            .any(|n| n.starts_with("leg length from one side only") && n.contains("RFoot")),
        "{:?}",
        d.notes
    );
    assert!(d.warnings.iter().all(|w| !w.contains("leg length")), "{:?}", d.warnings);
}

#[test]
fn without_hips_the_pelvis_is_used_for_both_sides() {
    // Pelvis at the hip point: left 0.9 m; right foot 0.2 m to the side: √(0.9² + 0.2²).
    let d = detect_csv(&format!("{FEET}[segment.pelvis]\norigin = [\"h\"]\n"));
    let right = 0.9f64.hypot(0.2);
    let l = d.leg_length.unwrap();
    assert!((l - (0.9 + right) / 2.0).abs() < 1e-12, "{l}; {:?}", d.notes);
    assert!(
        d.notes.iter().any(|n| n.starts_with("leg length pelvis → RFoot")),
        "{:?}",
        d.notes
    );
}

#[test]
fn without_hips_or_pelvis_there_is_no_leg_length_and_a_warning() {
    let d = detect_csv(FEET);
    assert_eq!(d.leg_length, None);
    assert_eq!(d.retarget_scale(0.7), None);
    assert!(
        d.warnings.iter().any(|w| w.starts_with("leg length not measured")),
        "{:?}",
        d.warnings
    );
    assert!(serde_json::to_value(&d).unwrap()["leg_length"].is_null());
}
