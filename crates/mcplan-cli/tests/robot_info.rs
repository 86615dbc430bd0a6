//! `mcplan robot info`.

mod util;

use util::Sandbox;

#[test]
fn text_info_of_the_23_dof_coman() {
    let s = Sandbox::new();
    let r = s.run(&["robot", "info", "coman"]);
    let out = r.ok();
    assert!(out.contains("23 joints + free-flyer (nq = 30, nv = 29)"), "{out}");
    assert!(out.contains("28.893 kg"));
    assert!(out.contains("knee 0.2910 m, hip 0.5168 m"));
    for c in ["LHand", "RHand", "LElbow", "RElbow", "LKnee", "RKnee", "LFoot", "RFoot"] {
        assert!(out.contains(c), "{c} missing");
    }
}

#[test]
fn json_info_of_both_robots() {
    let s = Sandbox::new();
    for (name, dof) in [("coman", 23), ("coman29", 29)] {
        let v: serde_json::Value = serde_json::from_str(s.run(&["robot", "info", name, "--json"]).ok()).unwrap();
        assert_eq!(v["dof"], dof);
        assert_eq!(v["chains"].as_array().unwrap().len(), 4);
        assert!(v["chains"][0]["reach"].as_f64().unwrap() > 0.3);
        assert_eq!(
            v["contacts"].as_array().unwrap().len(),
            10,
            "eight contact points and two toes"
        );
    }
}

#[test]
fn a_profile_path_works_and_meshes_load() {
    let s = Sandbox::new();
    let profile = util::assets().join("models/coman/coman.toml");
    let out = s.run(&["robot", "info", profile.to_str().unwrap()]);
    assert!(out.ok().contains("28.893 kg"));
    // The same robot with STL collision meshes (negative scales included).
    let text = std::fs::read_to_string(&profile)
        .unwrap()
        .replace("coman_no_forearms_capsules.urdf", "coman_no_forearms.urdf")
        .replace("collision = \"capsules\"", "collision = \"meshes\"");
    let copy = util::assets().join("models/coman");
    let p = s.write(
        "meshes.toml",
        &text.replace("urdf = \"", &format!("urdf = \"{}/", copy.display())),
    );
    assert!(
        s.run(&["robot", "info", p.to_str().unwrap()])
            .ok()
            .contains("28.893 kg")
    );
}

#[test]
fn unknown_robot_and_missing_profile() {
    let s = Sandbox::new();
    let line = s.run(&["robot", "info", "asimo"]).error_line().to_string();
    assert_eq!(
        line,
        r#"mcplan: unknown robot "asimo" (built-in: coman, coman29; or give a profile path)"#
    );
    let line = s.run(&["robot", "info", "nowhere/robot.toml"]).error_line().to_string();
    assert!(line.starts_with("mcplan: cannot read nowhere/robot.toml"), "{line}");
}

#[test]
fn malformed_profile() {
    let s = Sandbox::new();
    let p = s.write("bad.toml", "name = \"x\"\nurdf = 3\n");
    let line = s.run(&["robot", "info", p.to_str().unwrap()]).error_line().to_string();
    assert!(line.contains("robot profile: invalid type"), "{line}");
    assert!(line.contains("line 2"), "{line}");
}

#[test]
fn usage_errors_exit_2() {
    let s = Sandbox::new();
    let r = s.run(&["robot"]);
    assert_eq!(r.code, 2);
    let r = s.run(&["frobnicate"]);
    assert_eq!(r.code, 2);
}

#[test]
fn a_missing_or_mismatched_exact_geometry_is_a_clear_error() {
    let s = Sandbox::new();
    let dir = util::assets().join("models/coman");
    let text = std::fs::read_to_string(dir.join("coman.toml"))
        .unwrap()
        .replace("urdf = \"", &format!("urdf = \"{}/", dir.display()));
    let run = |file: &str, urdf: &str| {
        let p = s.write(file, &text.replace("coman_no_forearms.urdf\"", &format!("{urdf}\"")));
        s.run(&["robot", "info", p.to_str().unwrap()]).error_line().to_string()
    };
    let line = run("missing.toml", "nowhere.urdf");
    assert!(
        line.starts_with("mcplan: cannot read") && line.contains("nowhere.urdf"),
        "{line}"
    );
    // The 29-DOF robot's meshes are not this robot's tree.
    let line = run("other.toml", "coman_no_xtion.urdf");
    assert!(line.contains("same bodies and joints"), "{line}");
}

/// Issue 23: a URDF whose link has a negative inertia was printed and exited 0.
#[test]
fn a_negative_inertia_is_refused() {
    let s = Sandbox::new();
    let dir = util::assets().join("models/coman");
    let urdf = std::fs::read_to_string(dir.join("coman_no_forearms_capsules.urdf"))
        .unwrap()
        .replacen(r#"ixx="0.0051032982""#, r#"ixx="-0.0051032982""#, 1);
    s.write("neg.urdf", &urdf);
    let profile = std::fs::read_to_string(dir.join("coman.toml"))
        .unwrap()
        .replace("coman_no_forearms_capsules.urdf", "neg.urdf")
        .replace(
            "exact_collision_urdf = \"",
            &format!("exact_collision_urdf = \"{}/", dir.display()),
        );
    let p = s.write("neg.toml", &profile);
    let r = s.run(&["robot", "info", p.to_str().unwrap()]);
    assert_eq!(r.code, 1);
    let line = r.error_line();
    assert!(
        line.contains("has an impossible inertia") && line.contains("not positive definite"),
        "{line}"
    );
}
