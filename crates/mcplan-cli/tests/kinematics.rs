//! `mcplan kinematics`: output checked against the library and finite differences, and
//! every kind of bad input.

mod util;

use util::Sandbox;

const CONFIG: &str = r#"{"base": {"position": [0.1, -0.2, 0.5], "quaternion_xyzw": [0.0, 0.0, 0.38268343236508984, 0.9238795325112867]},
  "joints": {"LKneeSag": 0.6, "LHipSag": -0.4, "WaistLat": 0.2, "RElbj": -1.0}}"#;

fn kin(s: &Sandbox, config: &str, frames: Option<&str>) -> serde_json::Value {
    let c = s.write("c.json", config);
    let mut args = vec!["kinematics", "--robot", "coman", "--config", c.to_str().unwrap()];
    if let Some(f) = frames {
        args.extend(["--frames", f]);
    }
    serde_json::from_str(s.run(&args).ok()).unwrap()
}

#[test]
fn prints_placements_jacobians_com_and_columns() {
    let s = Sandbox::new();
    let v = kin(&s, CONFIG, Some("LHand,l_sole,urdf:LFoot"));
    let cols = v["columns"].as_array().unwrap();
    assert_eq!(cols.len(), 29);
    assert_eq!(cols[0], "base_vx");
    assert_eq!(cols[5], "base_wz");
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 3);
    for f in frames {
        let j = f["jacobian"].as_array().unwrap();
        assert_eq!(j.len(), 6);
        assert!(j.iter().all(|r| r.as_array().unwrap().len() == 29));
        let q = f["quaternion_xyzw"].as_array().unwrap();
        let n: f64 = q.iter().map(|c| c.as_f64().unwrap().powi(2)).sum();
        assert!((n - 1.0).abs() < 1e-12);
    }
    assert_eq!(v["com_jacobian"].as_array().unwrap().len(), 3);
    // The left-knee column of the l_sole Jacobian is the knee axis crossed with the lever arm:
    // check it against a finite difference through the CLI itself.
    let knee = cols.iter().position(|c| c == "LKneeSag").unwrap();
    let h = 1e-6;
    let bumped = CONFIG.replace("\"LKneeSag\": 0.6", &format!("\"LKneeSag\": {}", 0.6 + h));
    let v2 = kin(&s, &bumped, Some("l_sole"));
    for axis in 0..3 {
        let fd =
            (v2["frames"][0]["position"][axis].as_f64().unwrap() - frames[1]["position"][axis].as_f64().unwrap()) / h;
        let an = frames[1]["jacobian"][axis][knee].as_f64().unwrap();
        assert!((fd - an).abs() < 1e-5, "axis {axis}: fd {fd} vs {an}");
        let fd = (v2["com"][axis].as_f64().unwrap() - v["com"][axis].as_f64().unwrap()) / h;
        let an = v["com_jacobian"][axis][knee].as_f64().unwrap();
        assert!((fd - an).abs() < 1e-5, "com axis {axis}: fd {fd} vs {an}");
    }
}

#[test]
fn default_frames_are_the_contact_points() {
    let s = Sandbox::new();
    let v = kin(&s, r#"{"joints": {}}"#, None);
    let names: Vec<&str> = v["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "LHand", "RHand", "LElbow", "RElbow", "LKnee", "RKnee", "LFoot", "RFoot", "LToe", "RToe"
        ]
    );
}

fn error_of(s: &Sandbox, config: &str, extra: &[&str]) -> String {
    let c = s.write("c.json", config);
    let mut args = vec!["kinematics", "--robot", "coman", "--config", c.to_str().unwrap()];
    args.extend(extra);
    s.run(&args).error_line().to_string()
}

#[test]
fn unknown_joint() {
    let s = Sandbox::new();
    let e = error_of(&s, r#"{"joints": {"LKneeSagg": 0.1}}"#, &[]);
    assert!(e.starts_with(r#"mcplan: unknown joint "LKneeSagg""#), "{e}");
}

#[test]
fn non_unit_quaternion() {
    let s = Sandbox::new();
    let e = error_of(
        &s,
        r#"{"base": {"position": [0,0,0], "quaternion_xyzw": [0, 0, 0, 2]}}"#,
        &[],
    );
    assert!(e.contains("is not unit length"), "{e}");
}

#[test]
fn unknown_frame() {
    let s = Sandbox::new();
    let e = error_of(&s, r#"{}"#, &["--frames", "LHnad"]);
    assert!(
        e.starts_with(r#"mcplan: unknown frame "LHnad" (contact points: LHand"#),
        "{e}"
    );
}

#[test]
fn malformed_and_missing_config() {
    let s = Sandbox::new();
    let e = error_of(&s, r#"{"joints": {"LKneeSag": "a lot"}}"#, &[]);
    assert!(
        e.starts_with("mcplan: configuration") && e.contains("is not valid"),
        "{e}"
    );
    let e = error_of(&s, "{", &[]);
    assert!(e.contains("is not valid"), "{e}");
    let e = s
        .run(&["kinematics", "--robot", "coman", "--config", "missing.json"])
        .error_line()
        .to_string();
    assert!(e.starts_with("mcplan: cannot read missing.json"), "{e}");
}

fn broken_urdf_robot(s: &Sandbox, urdf: &str) -> String {
    s.write("r/robot.urdf", urdf);
    let (profile, _) = mcplan_profile();
    let p = s.write(
        "r/robot.toml",
        &profile.replace("coman_no_forearms_capsules.urdf", "robot.urdf"),
    );
    let c = s.write("c.json", "{}");
    s.run(&[
        "kinematics",
        "--robot",
        p.to_str().unwrap(),
        "--config",
        c.to_str().unwrap(),
    ])
    .error_line()
    .to_string()
}

fn mcplan_profile() -> (String, String) {
    let dir = util::assets().join("models/coman");
    (
        std::fs::read_to_string(dir.join("coman.toml")).unwrap(),
        std::fs::read_to_string(dir.join("coman_no_forearms_capsules.urdf")).unwrap(),
    )
}

#[test]
fn malformed_urdfs_through_the_cli() {
    let s = Sandbox::new();
    let (_, urdf) = mcplan_profile();
    let cases = [
        (urdf.replacen("<parent link=\"Waist\"/>", "<parent link=\"Wasit\"/>", 1), "unknown parent link \"Wasit\""),
        (urdf.replacen("<axis xyz=\"0 1 0\"/>", "<axis xyz=\"0 0 0\"/>", 1), "zero or non-finite axis"),
        (urdf.replacen("<robot name=\"coman\">", "<robot name=\"coman\"><link name=\"stray\"/>", 1), "root links"),
        (
            urdf.replacen(
                "</robot>",
                "<link name=\"x\"/><link name=\"y\"/><joint name=\"jx\" type=\"fixed\"><parent link=\"y\"/><child link=\"x\"/></joint><joint name=\"jy\" type=\"fixed\"><parent link=\"x\"/><child link=\"y\"/></joint></robot>",
                1,
            ),
            "cycle",
        ),
        ("<robot".to_string(), "invalid URDF"),
    ];
    for (text, expect) in cases {
        let e = broken_urdf_robot(&s, &text);
        assert!(e.contains(expect), "expected {expect:?} in {e}");
    }
}

#[test]
fn a_mesh_that_cannot_be_read() {
    let s = Sandbox::new();
    let urdf = std::fs::read_to_string(util::assets().join("models/coman/coman_no_forearms.urdf")).unwrap();
    s.write("r/robot.urdf", &urdf); // no meshes folder next to it
    let (profile, _) = mcplan_profile();
    let p = s.write(
        "r/robot.toml",
        &profile
            .replace("coman_no_forearms_capsules.urdf", "robot.urdf")
            .replace("collision = \"capsules\"", "collision = \"meshes\""),
    );
    let c = s.write("c.json", "{}");
    let e = s
        .run(&[
            "kinematics",
            "--robot",
            p.to_str().unwrap(),
            "--config",
            c.to_str().unwrap(),
        ])
        .error_line()
        .to_string();
    assert!(
        e.contains("mesh \"meshes/simple/Waist.STL\" of link \"Waist\": cannot read"),
        "{e}"
    );
}
