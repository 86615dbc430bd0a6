//! The built-in COMAN profiles resolve, and their measured quantities make physical sense.

use mcplan_model::configuration::neutral;
use mcplan_model::{Data, forward_kinematics};
use mcplan_robot::{ChainKind, ContactKind, Robot, RobotProfile, builtin, builtin_sources};

#[test]
fn both_builtins_load_with_all_contacts_and_chains() {
    for (name, dof) in [("coman", 23), ("coman29", 29)] {
        let r = builtin(name).unwrap();
        assert_eq!(r.model.joints.len(), dof);
        for c in ["LHand", "RHand", "LElbow", "RElbow", "LKnee", "RKnee", "LFoot", "RFoot"] {
            assert!(r.contact_id(c).is_some(), "{name} lacks {c}");
        }
        for (ch, kind) in [
            ("left_arm", ChainKind::Arm),
            ("right_arm", ChainKind::Arm),
            ("left_leg", ChainKind::Leg),
            ("right_leg", ChainKind::Leg),
        ] {
            assert_eq!(r.chain(ch).map(|c| c.kind), Some(kind), "{name}: {ch}");
        }
        // The hands are on arms, the soles on legs.
        let kind_of = |c: &str| r.chain_of(r.contact_id(c).unwrap()).map(|ch| ch.kind);
        assert_eq!(kind_of("LHand"), Some(ChainKind::Arm));
        assert_eq!(kind_of("RFoot"), Some(ChainKind::Leg));
        assert_eq!(r.contact(r.contact_id("LFoot").unwrap()).kind, ContactKind::Surface);
        assert_eq!(r.impedance_joints.len(), 6);
        assert_eq!(r.self_positioning_joints.len(), 4);
    }
}

#[test]
fn home_posture_stands_on_the_ground() {
    for name in ["coman", "coman29"] {
        let r = builtin(name).unwrap();
        let mut d = Data::new(&r.model);
        let kin = forward_kinematics(&r.model, &mut d, &r.home).unwrap();
        for foot in ["LFoot", "RFoot"] {
            let c = r.contact(r.contact_id(foot).unwrap());
            let pose = kin.world_from_frame(c.frame);
            let zs: Vec<f64> = c
                .vertices
                .iter()
                .map(|v| (pose * nalgebra::Point3::from(*v)).z)
                .collect();
            // Feet flat (hip + knee + ankle pitch = 0) and on z = 0.
            for z in zs {
                assert!(z.abs() < 1e-9, "{name} {foot} vertex at z = {z}");
            }
        }
        let com = kin.com();
        assert!(com.x.abs() < 0.08 && com.z > 0.4, "{name} home CoM {com:?}");
        assert!(mcplan_model::configuration::within_limits(&r.model, &r.home, 0.0));
    }
}

/// Upper bound of a chain's reach: the sum of the constant distances between consecutive
/// joint origins along it, plus the last joint to each contact (triangle inequality).
fn path_length_bound(r: &Robot, chain: &str) -> f64 {
    let ch = r.chain(chain).unwrap();
    let m = &r.model;
    let mut d = Data::new(m);
    let kin = forward_kinematics(m, &mut d, &neutral(m)).unwrap();
    let origin = |j: mcplan_model::JointId| kin.world_from_body(m.joint_body(j)).translation.vector;
    let mut bound = (origin(ch.joints[0]) - kin.world_from_frame(ch.supported_mass_frame).translation.vector).norm();
    for w in ch.joints.windows(2) {
        bound += (origin(w[1]) - origin(w[0])).norm();
    }
    let last = origin(*ch.joints.last().unwrap());
    bound
        + ch.contacts
            .iter()
            .map(|&c| (kin.world_from_frame(r.contact(c).frame).translation.vector - last).norm())
            .fold(0.0, f64::max)
}

#[test]
fn reaches_lie_between_the_zero_posture_and_the_straightened_chain() {
    let r = builtin("coman").unwrap();
    let m = &r.model;
    let mut d = Data::new(m);
    let kin = forward_kinematics(m, &mut d, &neutral(m)).unwrap();
    for ch in &r.chains {
        let root = kin.world_from_frame(ch.supported_mass_frame).translation.vector;
        let at_zero = ch
            .contacts
            .iter()
            .map(|&c| (kin.world_from_frame(r.contact(c).frame).translation.vector - root).norm())
            .fold(0.0, f64::max);
        let bound = path_length_bound(&r, &ch.name);
        assert!(
            ch.reach >= at_zero - 1e-12,
            "{}: reach {} below zero-posture distance {at_zero}",
            ch.name,
            ch.reach
        );
        assert!(
            ch.reach <= bound + 1e-9,
            "{}: reach {} above the path-length bound {bound}",
            ch.name,
            ch.reach
        );
    }
    // Independent check: random sampling of each chain's joints never beats the measured
    // reach, and its best sample comes close to it.
    let mut rng = mcplan_model::testing::SplitMix64::new(99);
    for ch in &r.chains {
        let mut best: f64 = 0.0;
        let mut q = neutral(m);
        for _ in 0..5000 {
            for &j in &ch.joints {
                let jt = m.joint(j);
                q[m.q_index(j)] = rng.range(jt.lower, jt.upper);
            }
            let kin = forward_kinematics(m, &mut d, &q).unwrap();
            let root = kin.world_from_frame(ch.supported_mass_frame).translation.vector;
            for &c in &ch.contacts {
                best = best.max((kin.world_from_frame(r.contact(c).frame).translation.vector - root).norm());
            }
        }
        assert!(
            best <= ch.reach + 1e-9,
            "{}: sampling found {best} > reach {}",
            ch.name,
            ch.reach
        );
        assert!(
            best > 0.97 * ch.reach,
            "{}: sampling best {best} vs reach {}",
            ch.name,
            ch.reach
        );
    }
    let leg = r.chain("left_leg").unwrap().reach;
    // Straight leg from the hip joint's centre (the supported mass): 0.427 m hip–ankle +
    // 0.09 m ankle–sole.
    assert!((0.51..0.525).contains(&leg), "leg reach {leg}");
}

#[test]
fn contact_names_win_over_link_names_and_urdf_prefix_reaches_the_link() {
    let r = builtin("coman").unwrap();
    let sole = r.frame_id("LFoot").unwrap();
    let link = r.frame_id("urdf:LFoot").unwrap();
    assert_ne!(sole, link);
    assert_eq!(
        r.frame_id("l_sole").map(|f| r.model.frame(f).body),
        Some(r.model.frame(sole).body)
    );
    assert!(r.frame_id("nope").is_none());
}

#[test]
fn the_forearm_support_ball_sits_on_the_forearm_axis() {
    // 23-DOF: the hand ball on the rigid forearm's end, the elbow ball on the elbow housing of
    // the same body, so the pair moves rigidly: 0.165 m apart at any elbow angle.
    let r = builtin("coman").unwrap();
    let m = &r.model;
    let mut d = Data::new(m);
    let kin = forward_kinematics(m, &mut d, &neutral(m)).unwrap();
    let p = |n: &str| kin.world_from_frame(r.frame_id(n).unwrap()).translation.vector;
    let (hand, elbow) = (p("LHand"), p("LElbow"));
    let d0 = (hand - elbow).norm();
    assert!((d0 - 0.1646).abs() < 1e-3, "{d0}");
    let mut q = neutral(m);
    q[m.q_index(m.joint_id("LElbj").unwrap())] = -1.2;
    let kin = forward_kinematics(m, &mut d, &q).unwrap();
    let p = |n: &str| kin.world_from_frame(r.frame_id(n).unwrap()).translation.vector;
    assert!(
        ((p("LHand") - p("LElbow")).norm() - d0).abs() < 1e-12,
        "the pair is rigid"
    );
    // The elbow ball is the distal end sphere of the elbow housing's capsule, so a plan that
    // rests the ball on a surface rests the collision model (and the simulated robot) there.
    // (The ball used to enclose the whole capsule: with the forearm flat the housing then
    // hovered 8-14 mm above the box and the simulated arms carried no weight.)
    for side in ["L", "R"] {
        let c = r.contact(r.contact_id(&format!("{side}Elbow")).unwrap());
        let f = m.frame(c.frame);
        let body = &m.bodies[f.body.0];
        let capsule = body
            .collisions
            .iter()
            .find_map(|s| match s.geometry {
                mcplan_model::shape::Geometry::Capsule { radius, half_length } => {
                    Some((s.body_from_shape, radius, half_length))
                }
                _ => None,
            })
            .expect("the elbow link has a capsule");
        let (shape, radius, half_length) = capsule;
        let ball = f.body_from_frame.translation.vector;
        let end = shape
            .transform_point(&nalgebra::Point3::new(0.0, 0.0, -half_length))
            .coords;
        let other = shape
            .transform_point(&nalgebra::Point3::new(0.0, 0.0, half_length))
            .coords;
        let (near, _) = if (end - ball).norm() < (other - ball).norm() {
            (end, other)
        } else {
            (other, end)
        };
        assert!(
            (near - ball).norm() < 1e-3,
            "{side}Elbow ball {ball:?} vs capsule end {near:?}"
        );
        assert!(
            (c.radius - radius).abs() < 1e-3,
            "{side}Elbow radius {} vs {radius}",
            c.radius
        );
        // Distal: the end toward the hand.
        let hand = m.frame(r.contact(r.contact_id(&format!("{side}Hand")).unwrap()).frame);
        assert_eq!(hand.body, f.body);
        let h = hand.body_from_frame.translation.vector;
        assert!((near - h).norm() < (shape.translation.vector - h).norm());
    }
}

fn coman_profile_with(edit: impl Fn(&str) -> String) -> Result<Robot, mcplan_robot::RobotError> {
    let (profile, urdf) = builtin_sources("coman").unwrap();
    Robot::new(RobotProfile::from_toml(&edit(profile))?, urdf, None)
}

#[test]
fn malformed_profiles_are_clear_errors() {
    let e = coman_profile_with(|p| p.replace("LElbj\"]\ncontacts = [\"LElbow\"", "LElbowX\"]\ncontacts = [\"LElbow\""))
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        r#"robot profile "coman": chain "left_arm" names unknown joint "LElbowX""#
    );
    let e = coman_profile_with(|p| p.replace("frame = \"l_wrist\"", "frame = \"l_wirst\"")).unwrap_err();
    assert!(e.to_string().contains(r#"unknown frame "l_wirst""#), "{e}");
    let e = coman_profile_with(|p| p.replace("LKneeSag = 0.4", "LKneeSag = 4.0")).unwrap_err();
    assert!(e.to_string().contains("outside its limits"), "{e}");
    let e = coman_profile_with(|p| p.replace("collision = \"capsules\"", "collision = \"voxels\"")).unwrap_err();
    assert!(
        e.to_string().starts_with("robot profile: unknown variant `voxels`"),
        "{e}"
    );
    assert!(e.to_string().contains("(line 9)"), "{e}");
    // A chain kind that is neither arm nor leg, and one left out.
    let e = coman_profile_with(|p| p.replacen("kind = \"arm\"", "kind = \"tentacle\"", 1)).unwrap_err();
    let (profile, _) = builtin_sources("coman").unwrap();
    let line = 1 + profile.lines().position(|l| l == "kind = \"arm\"").unwrap();
    assert_eq!(
        e.to_string(),
        format!("robot profile: unknown variant `tentacle`, expected `arm` or `leg` (line {line})")
    );
    let e = coman_profile_with(|p| p.replacen("kind = \"leg\"\n", "", 1)).unwrap_err();
    assert!(e.to_string().contains("missing field `kind`"), "{e}");
    assert!(!e.to_string().contains('\n'), "{e}");
    let e = coman_profile_with(|p| format!("{p}\nextra = 1\n")).unwrap_err();
    assert!(e.to_string().contains("unknown field"), "{e}");
    let e = coman_profile_with(|p| p.replace("vertices = [[0.13, 0.05, 0.0], [-0.07, 0.05, 0.0], [-0.07, -0.05, 0.0], [0.13, -0.05, 0.0]]\n\n[[contacts]]\nname = \"RFoot\"", "vertices = [[0.13, 0.05, 0.0]]\n\n[[contacts]]\nname = \"RFoot\"")).unwrap_err();
    assert!(e.to_string().contains("at least 3"), "{e}");
    assert!(RobotProfile::from_toml("not = [toml").is_err());
    assert!(!e.to_string().contains('\n'));
}

#[test]
fn exact_geometry_is_the_same_tree_with_mesh_hulls() {
    for name in ["coman", "coman29"] {
        let r = builtin(name).unwrap();
        let exact = r.exact_collision_model().expect("built-ins carry their meshes");
        assert_eq!(exact.bodies.len(), r.model.bodies.len());
        assert_eq!(exact.frames.len(), r.model.frames.len());
        // Capsules in the model, meshes in the exact geometry, on the waist at least.
        let waist = r
            .model
            .bodies
            .iter()
            .position(|b| b.collisions.iter().any(|s| s.link == "Waist"))
            .unwrap();
        let is_mesh =
            |s: &mcplan_model::shape::CollisionShape| matches!(s.geometry, mcplan_model::shape::Geometry::Mesh { .. });
        assert!(!r.model.bodies[waist].collisions.iter().any(is_mesh));
        assert!(exact.bodies[waist].collisions.iter().any(is_mesh), "{name}");
    }
    // Another robot's tree is refused.
    let coman = builtin("coman").unwrap();
    let (_, urdf29) = builtin_sources("coman29").unwrap();
    let mut no_meshes = |_: &str| -> Result<Vec<u8>, String> { Ok(Vec::new()) };
    let err = coman
        .with_exact_geometry(urdf29, &mut no_meshes)
        .unwrap_err()
        .to_string();
    assert!(err.contains("same bodies and joints"), "{err}");
}
