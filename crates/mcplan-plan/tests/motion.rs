//! The motion stage on the thesis climb: transitions, arcs, trajectory and validation.

use mcplan_plan::{
    ContactSequence, EllipseFit, KeyFrameSettings, MotionPlan, MotionSettings, ValidationReport, ValidationSettings,
    retarget,
};

mod common;

use common::{keyframes_in, motion_in, validate_in};

const DEMO: &str = include_str!("../../../demos/climb_box.toml");

/// The thesis climb at 0.275 m, planned once for the tests that read it.
fn thesis() -> &'static (MotionPlan, ValidationReport) {
    static PLAN: std::sync::OnceLock<(MotionPlan, ValidationReport)> = std::sync::OnceLock::new();
    PLAN.get_or_init(|| plan("thesis_simulation"))
}

fn plan(scene_name: &str) -> (MotionPlan, ValidationReport) {
    plan_with(scene_name, MotionSettings::default())
}

fn plan_with(scene_name: &str, settings: MotionSettings) -> (MotionPlan, ValidationReport) {
    plan_demo(DEMO, scene_name, settings)
}

fn plan_demo(demo: &str, scene_name: &str, settings: MotionSettings) -> (MotionPlan, ValidationReport) {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin(scene_name).unwrap();
    let seq = retarget(&ContactSequence::from_toml(demo).unwrap(), &robot, &scene).unwrap();
    let keyframes = keyframes_in(&robot, &scene, &seq, KeyFrameSettings::default());
    let t = std::time::Instant::now();
    let plan = motion_in(&robot, &scene, &keyframes, settings);
    let planned = t.elapsed();
    let report = validate_in(&robot, &scene, &plan.motion, &ValidationSettings::default()).unwrap();
    eprintln!(
        "{scene_name}: {} waypoints, {:.1} s, {} IK solves, motion {:.0} ms, validation {:.0} ms",
        plan.motion.trajectory.waypoints.len(),
        plan.motion.duration,
        plan.ik_solves,
        planned.as_secs_f64() * 1e3,
        t.elapsed().as_secs_f64() * 1e3 - planned.as_secs_f64() * 1e3
    );
    for tr in &plan.transitions {
        for m in &tr.moves {
            eprintln!(
                "  {}→{} {}: breaks {:?} makes {:?} cps {} offsets {} clearance {:.3} touchdown {:?} com margin {:.3}",
                tr.from,
                tr.to,
                m.chain,
                m.breaks,
                m.makes,
                m.control_points,
                m.offsets,
                m.min_clearance,
                m.touchdown_angle_deg,
                m.com_margin
            );
        }
    }
    eprintln!("{report:#?}");
    (plan, report)
}

#[test]
fn the_thesis_climb_validates_at_every_sample_at_three_heights() {
    for name in ["experiment_025", "thesis_simulation", "experiment_031"] {
        let owned;
        let (plan, r) = if name == "thesis_simulation" {
            let t = thesis();
            (&t.0, &t.1)
        } else {
            owned = plan(name);
            (&owned.0, &owned.1)
        };
        let s = ValidationSettings::default();
        assert!(r.samples > 1000, "{name}: {} samples", r.samples);
        assert!(
            r.joint_limit_violation.value <= 1e-6,
            "{name}: {:?}",
            r.joint_limit_violation
        );
        assert!(
            r.max_velocity.value <= s.max_velocity * (1.0 + 1e-9),
            "{name}: {:?}",
            r.max_velocity
        );
        assert!(r.min_com_margin.value > 0.0, "{name}: {:?}", r.min_com_margin);
        assert!(
            r.max_contact_slip.value <= s.max_contact_slip,
            "{name}: {:?}",
            r.max_contact_slip
        );
        assert!(
            r.max_penetration.value <= s.penetration,
            "{name}: {:?}",
            r.max_penetration
        );
        assert!(
            r.max_contact_penetration.value <= s.contact_penetration,
            "{name}: {:?}",
            r.max_contact_penetration
        );
        assert!(
            r.max_self_penetration.value <= s.penetration,
            "{name}: {:?}",
            r.max_self_penetration
        );
        assert!(r.passed, "{name}: {:?}", r.failures);
        // The spline passes through every posture, at rest, and respects v_max.
        let traj = &plan.motion.trajectory;
        let mut q = vec![0.0; traj.joint_count()];
        let mut v = vec![0.0; traj.joint_count()];
        for (t, w) in traj.knots.iter().zip(&traj.waypoints) {
            traj.position_at(*t, &mut q);
            traj.velocity_at(*t, &mut v);
            assert!(q.iter().zip(w).all(|(a, b)| (a - b).abs() < 1e-12));
            assert!(v.iter().all(|x| x.abs() < 1e-12));
        }
        assert!(traj.max_abs_velocity() <= 0.05);
        // Every transition posture holds the CoM in the remaining support and in its
        // least-squares ellipse (eq. 4.28), and the moves end on the obstacle: the last contact
        // phases are all on the box.
        // Every contact breaks with the CoM at least `centring_margin` inside what remains:
        // where the pelvis loop stops short (the second foot's lift, 5 mm), the CoM row is
        // raised towards `break_margin`.
        for m in plan.transitions.iter().flat_map(|t| &t.moves) {
            assert!(m.com_margin >= plan.settings.com_margin - 1e-6, "{name}: {m:?}");
            assert!(
                m.com_margin >= plan.settings.centring_margin - 1e-4,
                "{name}: {} -> {}: the CoM {:.4} m inside",
                m.breaks.join("+"),
                m.makes.join("+"),
                m.com_margin
            );
            let e = m.ellipse.as_ref().expect("every Csup of the climb has an area");
            assert!(m.com_in_ellipse, "{name}: {m:?}");
            assert!(m.com_focal_sum.is_some_and(|d| d <= e.string_length), "{name}: {m:?}");
            assert!(m.control_points >= 5, "{name}: {m:?}");
            // Touchdown: a single new contact in reach-to-support mode (θ ≤ φ); a forearm
            // landing elbow and hand together carries its shoulder through the elbow, which
            // lands inside the friction cone (θ ≤ atan µ, no sliding) though not always
            // within φ = 25° (28-32° for the left elbow: the CoM, still on the feet and the
            // other hand, cannot go further forward).
            let phi = plan.settings.reach_angle_deg + 0.5;
            let angles = &m.touchdown_angle_deg;
            match angles.len() {
                0 => {}
                1 => assert!(angles[0] <= phi, "{name}: {m:?}"),
                _ => {
                    let proximal = angles.iter().copied().fold(f64::INFINITY, f64::min);
                    assert!(proximal <= 0.8f64.atan().to_degrees(), "{name}: {m:?}");
                }
            }
        }
        let end = plan.motion.duration;
        let last: Vec<_> = plan.motion.supports_at(end).collect();
        assert!(
            !last.is_empty() && last.iter().all(|p| p.surface.starts_with("box")),
            "{name}: {last:?}"
        );
    }
}

/// The shipped demonstration with the forearms further back and wider and the first knee by
/// the box's edge (COMAN scale: elbows at (0.50, ±0.20) m, hands at (0.68, ±0.14) m, left knee
/// at (0.27, 0.03) m).
fn wide_forearms() -> String {
    DEMO.replace("position = [0.6545, 0.1455, 0.5]", "position = [0.4909, 0.0545, 0.5]")
        .replace("position = [0.6545, -0.1455, 0.5]", "position = [0.6182, -0.1455, 0.5]")
        .replace("position = [0.8, 0.1455, 0.5]", "position = [0.6182, 0.0545, 0.5]")
        .replace("position = [1.2727, 0.2727, 0.5]", "position = [0.9091, 0.3636, 0.5]")
        .replace("position = [1.2727, -0.2727, 0.5]", "position = [0.9091, -0.3636, 0.5]")
        .replace("position = [1.5273, 0.2727, 0.5]", "position = [1.2364, 0.2545, 0.5]")
        .replace("position = [1.5273, -0.2727, 0.5]", "position = [1.2364, -0.2545, 0.5]")
}

/// With the first knee 4 cm from the box's edge at 0.25 m, the IK stops at its iteration limit
/// on some control points of the second knee's arc with the first shank pressed 6.6 mm into
/// the box edge; such a posture is not kept (the control point is split instead), and the
/// plan validates. The wider support also lets the CoM reach even the smaller, inscribed
/// ellipse at every transition posture (the shipped demonstration's second-foot lift does not:
/// there the swing shank's clearance stops the weight shift with the CoM 5 mm inside the
/// polygon and outside the inscribed ellipse, though inside the least-squares one).
#[test]
fn a_shank_by_the_box_edge_is_kept_out_of_it_and_a_wide_support_holds_the_com_in_the_ellipse() {
    let demo = wide_forearms();
    assert_ne!(demo, DEMO);
    let settings = MotionSettings {
        ellipse_fit: EllipseFit::Inscribed,
        ..MotionSettings::default()
    };
    let (plan, r) = plan_demo(&demo, "experiment_025", settings);
    let s = ValidationSettings::default();
    assert!(
        r.max_contact_penetration.value <= s.contact_penetration,
        "{:?}",
        r.max_contact_penetration
    );
    assert!(r.passed, "{:?}", r.failures);
    for m in plan.transitions.iter().flat_map(|t| &t.moves) {
        assert!(m.com_in_ellipse, "{m:?}");
        let e = m.ellipse.as_ref().unwrap();
        assert!(m.com_focal_sum.is_some_and(|d| d <= e.string_length + 1e-9), "{m:?}");
    }
}

/// The knee's straight path from in front of the box onto it would cut through the box's
/// front edge; the arc (eq. 4.29) with the offsets of eq. (4.30) keeps the moving leg at least
/// p_safe away from it at every intermediate control point.
#[test]
fn an_arc_whose_chord_hits_the_box_is_lifted_clear_of_it() {
    let (plan, _) = thesis();
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let knee = robot.contact(robot.contact_id("LKnee").unwrap());
    let p_safe = plan.settings.arc.safety_distance;
    let moves: Vec<_> = plan
        .transitions
        .iter()
        .flat_map(|t| &t.moves)
        .filter(|m| m.makes == ["LKnee"] && m.breaks == ["LFoot"])
        .collect();
    assert_eq!(moves.len(), 1, "{moves:?}");
    let m = moves[0];
    let [start, end] = m.paths[0];
    let (a, b) = (nalgebra::Vector3::from(start), nalgebra::Vector3::from(end));
    let obstacle = &scene.obstacles[0];
    // The knee sphere along the chord enters the box.
    let hits = (0..=100).any(|k| obstacle.contains(&(a + (b - a) * (k as f64 / 100.0)), 0.7 * knee.radius));
    assert!(
        hits,
        "the chord {start:?} → {end:?} does not hit the box: pick another move"
    );
    assert!(m.apex[0] >= obstacle.top_height() + plan.settings.arc.safety_height - 1e-12);
    assert!(m.offsets > 0, "{m:?}");
    assert!(m.min_clearance >= p_safe - 1e-3, "{m:?}");
}

/// Bad input to the motion stage and the validation: one-line errors, no panic.
#[test]
fn bad_settings_and_mismatched_motions_are_errors() {
    let (plan, _) = thesis();
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let mut settings = MotionSettings::default();
    settings.trajectory.max_velocity = 0.0;
    let ctx = mcplan_plan::PlanningContext::new(&robot, &scene).unwrap();
    let mut ws = mcplan_plan::Workspace::new(&robot.model);
    let keyframes = mcplan_plan::KeyFrames {
        schema_version: Default::default(),
        robot: "coman".into(),
        settings: KeyFrameSettings::default(),
        states: Vec::new(),
    };
    let err = mcplan_plan::plan_motion(&ctx, &mut ws, &keyframes, &settings, &ValidationSettings::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("max_velocity") && !err.contains('\n'), "{err}");
    for rate in [0.0, -1.0, f64::NAN, 1e12] {
        let s = ValidationSettings {
            rate_hz: rate,
            ..ValidationSettings::default()
        };
        let err = validate_in(&robot, &scene, &plan.motion, &s).unwrap_err().to_string();
        assert!(err.contains("rate") && !err.contains('\n'), "{rate}: {err}");
    }
    // A motion for another robot (29 DOF) is not validated against this one.
    let other = mcplan_robot::builtin("coman29").unwrap();
    let err = validate_in(&other, &scene, &plan.motion, &ValidationSettings::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("joints"), "{err}");
    // A contact phase naming a surface the scene lacks.
    let mut motion = plan.motion.clone();
    motion.contact_phases[0].surface = "moon".into();
    let err = validate_in(&robot, &scene, &motion, &ValidationSettings::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("moon"), "{err}");
}

#[test]
fn capsule_self_overlap_is_confirmed_on_the_mesh_hulls() {
    // Kneeling on the box with one knee (state 4) the thigh's capsule sinks about 14 mm into
    // the waist's, whose capsule is some 3 cm fatter than the waist at the thighs: the mesh
    // hulls stay apart. Without exact geometry the capsules' depth is what is reported.
    let (plan, r) = thesis();
    assert!(
        r.max_capsule_self_overlap.value > 0.005,
        "{:?}",
        r.max_capsule_self_overlap
    );
    assert!(
        r.max_self_penetration.value < r.max_capsule_self_overlap.value - 0.005,
        "{r:?}"
    );
    let mut capsules_only = mcplan_robot::builtin("coman").unwrap();
    capsules_only.exact_collisions = None;
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let without = validate_in(&capsules_only, &scene, &plan.motion, &ValidationSettings::default()).unwrap();
    assert_eq!(without.max_self_penetration, without.max_capsule_self_overlap);
    assert!((without.max_capsule_self_overlap.value - r.max_capsule_self_overlap.value).abs() < 1e-12);
    assert!(!without.passed);
}

/// `motion` reduced to its first posture held for one segment (two knots), for tests that
/// then move the base.
fn first_posture_held(motion: &mcplan_trajectory::Motion) -> mcplan_trajectory::Motion {
    let mut motion = motion.clone();
    let waypoint = motion.trajectory.waypoints[0].clone();
    motion.trajectory = mcplan_trajectory::Trajectory::through(
        motion.trajectory.joint_names.clone(),
        vec![waypoint.clone(), waypoint],
        &mcplan_trajectory::TrajectorySettings::default(),
    )
    .unwrap();
    motion.duration = motion.trajectory.duration();
    motion.labels.truncate(2);
    motion
}

/// The first posture held, turned rigidly (joints fixed) by `theta` about the world `axis`
/// through the left hand's sphere centre over its one segment, the left hand its one support
/// (on `surface`, where it touches at the start). Returns the motion and the sphere's centre.
fn hand_turned(
    axis: &nalgebra::Unit<mcplan_model::math::Vec3>,
    theta: f64,
    surface: &str,
) -> (mcplan_trajectory::Motion, mcplan_model::math::Vec3) {
    use mcplan_model::configuration::{base_pose, set_base_pose};
    use mcplan_model::math::{Vec3, quat_to_xyzw};
    use nalgebra::{Translation3, UnitQuaternion};

    let (plan, _) = thesis();
    let robot = mcplan_robot::builtin("coman").unwrap();
    let model = &robot.model;
    let cp = robot.contact(robot.contact_id("LHand").unwrap());
    let mut motion = first_posture_held(&plan.motion);
    let mut q = mcplan_model::configuration::neutral(model);
    let b = motion.base[0];
    let rotation = mcplan_model::math::quat_from_xyzw(b.quaternion_xyzw, 1e-9).unwrap();
    set_base_pose(
        model,
        &mut q,
        &mcplan_model::math::iso_from_quat(Vec3::from(b.position), &rotation),
    );
    for (k, v) in motion.trajectory.waypoints[0].iter().enumerate() {
        q[model.base_nq() + k] = *v;
    }
    let mut data = mcplan_model::Data::new(model);
    let kin = mcplan_model::forward_kinematics(model, &mut data, &q).unwrap();
    let centre = kin.world_from_frame(cp.frame).translation.vector;
    let turn =
        Translation3::from(centre) * nalgebra::Rotation3::from_axis_angle(axis, theta) * Translation3::from(-centre);
    let turned = turn * base_pose(model, &q);
    let quat = UnitQuaternion::from_rotation_matrix(&turned.rotation);
    motion.base = vec![
        b,
        mcplan_trajectory::BasePlacement {
            position: turned.translation.vector.into(),
            quaternion_xyzw: quat_to_xyzw(&quat),
        },
    ];
    motion.contact_phases = vec![mcplan_trajectory::SupportInterval {
        contact: "LHand".into(),
        surface: surface.into(),
        start: 0.0,
        end: motion.duration,
        position: (centre - cp.radius * Vec3::z()).into(),
    }];
    (motion, centre)
}

/// A sphere contact whose link tilts by θ about a horizontal axis through its centre cannot
/// stay put without slipping; rolling instead, it travels r·θ. Here the whole robot turns by
/// θ about the world x axis through the left hand's sphere centre, joints fixed: the
/// validation reports the hand rolling r·θ, and, its centre held, slipping by as much.
#[test]
fn a_point_contact_whose_link_tilts_is_reported_rolling_r_theta() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let cp = robot.contact(robot.contact_id("LHand").unwrap());
    let theta = 0.2;
    let (motion, _) = hand_turned(&mcplan_model::math::Vec3::x_axis(), theta, "ground");
    let r = validate_in(&robot, &scene, &motion, &ValidationSettings::default()).unwrap();
    let expected = cp.radius * theta;
    assert!(
        (r.max_contact_rolling.value - expected).abs() < 1e-9,
        "{:?} vs {expected}",
        r.max_contact_rolling
    );
    assert_eq!(r.max_contact_rolling.what, "LHand");
    // A tilt is no spin about the normal.
    assert!(r.max_contact_spin.value < 1e-9, "{:?}", r.max_contact_spin);
    // Position and rotation are interpolated separately between the two bases, so the
    // centre strays a little mid-way, but it is held at both ends: at the end the touch point
    // has not moved and the sphere has turned by θ, so it has slipped by r·θ.
    assert_eq!(r.max_contact_slip, r.max_contact_sliding);
    assert!(r.max_contact_slip.value >= expected - 1e-9, "{:?}", r.max_contact_slip);
    assert!(r.max_contact_slip.value < 0.02, "{:?}", r.max_contact_slip);
}

/// A sphere turning about the surface's normal through its centre neither rolls nor moves
/// its touch point: only the spin figure sees it, as the angle turned.
#[test]
fn a_point_contact_turning_about_the_normal_is_reported_spinning_by_its_angle() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let phi = 0.3;
    let (motion, _) = hand_turned(&mcplan_model::math::Vec3::z_axis(), -phi, "ground");
    let r = validate_in(&robot, &scene, &motion, &ValidationSettings::default()).unwrap();
    assert!(
        (r.max_contact_spin.value - phi).abs() < 1e-9,
        "{:?} vs {phi}",
        r.max_contact_spin
    );
    assert_eq!(r.max_contact_spin.what, "LHand");
    assert!(r.max_contact_rolling.value < 1e-9, "{:?}", r.max_contact_rolling);
}

/// A support whose touch point is beyond its surface's edge is not held, whatever its height:
/// the standing robot's left hand given a phase on the box top, which begins at x = 0.23 m
/// (centre 0.63 m, 0.8 m deep), is off it by 0.23 m less the touch point's x.
#[test]
fn a_support_beyond_its_surfaces_edge_is_refused() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let (motion, centre) = hand_turned(&mcplan_model::math::Vec3::z_axis(), 0.0, "box.top");
    assert!(centre.x < 0.23 && centre.y.abs() < 0.6, "{centre:?}");
    let r = validate_in(&robot, &scene, &motion, &ValidationSettings::default()).unwrap();
    let expected = 0.23 - centre.x;
    assert!(
        (r.max_off_surface.value - expected).abs() < 1e-9,
        "{:?} vs {expected}",
        r.max_off_surface
    );
    assert!(
        !r.passed
            && r.failures
                .iter()
                .any(|f| f.contains("LHand is") && f.contains("off its surface")),
        "{:?}",
        r.failures
    );
    // On the ground, which has no edges, the same hand is on its surface.
    let (motion, _) = hand_turned(&mcplan_model::math::Vec3::z_axis(), 0.0, "ground");
    let r = validate_in(&robot, &scene, &motion, &ValidationSettings::default()).unwrap();
    assert_eq!(r.max_off_surface.value, 0.0, "{:?}", r.max_off_surface);
}

/// The default plan (`rolling_supports`) solves the postures again so that the knee and elbow
/// spheres roll: their touch points move by the rolling, measured independently by the
/// validation's integration of r Δθ × n at 100 Hz, and the sliding left is the spline's
/// interpolation error. Held at fixed centres while their links tilt, their surfaces slide
/// over the box by as much as they would roll (centimetres), and the slip check refuses it.
#[test]
fn rolling_supports_roll_the_knees_and_elbows_instead_of_sliding_them() {
    let (_, rolled) = thesis();
    assert!(
        rolled.max_contact_rolling.value > 0.02,
        "{:?}",
        rolled.max_contact_rolling
    );
    assert!(
        rolled.max_contact_sliding.value < 2e-3,
        "{:?}",
        rolled.max_contact_sliding
    );
    // The slip check is the spheres' sliding (and the soles' moves): the rolled touch points
    // travel centimetres without slipping.
    assert!(rolled.max_contact_slip.value < 2e-3, "{:?}", rolled.max_contact_slip);
    // Every rolled touch point stays on the box top. The left knee turns about the vertical
    // while the right leg swings up (reported; `hold_spin` holds it).
    assert!(rolled.max_off_surface.value == 0.0, "{:?}", rolled.max_off_surface);
    assert!(rolled.max_contact_spin.value > 0.5, "{:?}", rolled.max_contact_spin);
    assert_eq!(rolled.max_contact_spin.what, "LKnee");
    let (_, fixed) = plan_with(
        "thesis_simulation",
        MotionSettings {
            rolling_supports: false,
            ..MotionSettings::default()
        },
    );
    assert!(
        fixed.max_contact_rolling.value > 0.02,
        "{:?}",
        fixed.max_contact_rolling
    );
    assert!(
        (fixed.max_contact_sliding.value - fixed.max_contact_rolling.value).abs() < 5e-3,
        "fixed centres slide by their rolling: {:?} vs {:?}",
        fixed.max_contact_sliding,
        fixed.max_contact_rolling
    );
    assert_eq!(fixed.max_contact_slip, fixed.max_contact_sliding);
    assert!(fixed.max_contact_spin.value > 0.5, "{:?}", fixed.max_contact_spin);
    assert!(
        !fixed.passed && fixed.failures.iter().any(|f| f.contains("slips")),
        "{:?}",
        fixed.failures
    );
}

/// `hold_spin`: a point support alone on its link keeps its turn about the normal as it
/// rolls, so the knee that the default plan turns by 1 rad about the vertical turns by less
/// than a hundredth; the plan still passes validation (the forearms, two supports on one
/// link, have their turn fixed by them and get no extra row).
#[test]
fn held_spin_keeps_a_knee_from_turning_about_the_vertical() {
    let (_, r) = plan_with(
        "thesis_simulation",
        MotionSettings {
            hold_spin: true,
            ..MotionSettings::default()
        },
    );
    assert!(r.passed, "{:?}", r.failures);
    assert!(r.max_contact_spin.value < 0.01, "{:?}", r.max_contact_spin);
    assert!(r.max_contact_rolling.value > 0.02, "{:?}", r.max_contact_rolling);
    assert!(r.max_contact_slip.value < 3e-3, "{:?}", r.max_contact_slip);
}

/// A sole slips by its move: the standing robot translated 1 cm along x, joints fixed, with its
/// left foot's phase held where it started, slips 1 cm at the end, which the check refuses
/// (soles do not roll: the sphere rule does not apply to them).
#[test]
fn a_sole_that_moves_slips_by_its_move() {
    let (plan, _) = thesis();
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let mut motion = first_posture_held(&plan.motion);
    let start = motion.base[0];
    let mut moved = start;
    moved.position[0] += 0.01;
    motion.base = vec![start, moved];
    let foot = motion
        .contact_phases
        .iter()
        .find(|p| p.contact == "LFoot" && p.start == 0.0)
        .cloned()
        .unwrap();
    motion.contact_phases = vec![mcplan_trajectory::SupportInterval {
        start: 0.0,
        end: motion.duration,
        ..foot
    }];
    let r = validate_in(&robot, &scene, &motion, &ValidationSettings::default()).unwrap();
    assert!(
        (r.max_contact_slip.value - 0.01).abs() < 1e-6,
        "{:?}",
        r.max_contact_slip
    );
    assert_eq!(r.max_contact_slip.what, "LFoot");
    assert_eq!(r.max_contact_rolling.value, 0.0, "{:?}", r.max_contact_rolling);
    assert!(
        !r.passed && r.failures.iter().any(|f| f.contains("LFoot slips")),
        "{:?}",
        r.failures
    );
}
