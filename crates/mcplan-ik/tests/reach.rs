//! Whole-body IK on COMAN-23 against independently recomputed forward kinematics: reachable
//! targets are met, joint limits, the CoM polygon and clearance constraints hold, unreachable,
//! rank-deficient and conflicting hard sets end at their least-squares compromise, the clarabel
//! backend agrees with the active set, and the example problems converge.

mod common;

use common::*;
use mcplan_geometry::{CollisionModel, ShapeRef, proximity};
use mcplan_ik::{Axes, Clearance, ComPolygon, IkProblem, IkResult, IkSolver, IkStatus, Task, TaskKind};
use mcplan_model::configuration::{lower_limits, upper_limits, within_limits};
use mcplan_model::math::{Iso3, Vec3, log3};
use mcplan_model::shape::Geometry;
use mcplan_model::testing::{SplitMix64, random_configuration};
use mcplan_model::{Data, Model, forward_kinematics};
use mcplan_qp::QpBackend;
use nalgebra::{DVector, Vector2};
use proptest::prelude::*;

fn hard_position(frame: mcplan_model::FrameId, target: Vec3) -> Task {
    Task::hard(TaskKind::FramePosition {
        frame,
        target,
        axes: Axes::XYZ,
    })
}

fn problem(tasks: Vec<Task>) -> IkProblem {
    IkProblem {
        tasks,
        ..IkProblem::default()
    }
}

fn assert_finite(q: &DVector<f64>, what: &str) {
    assert!(q.iter().all(|v| v.is_finite()), "{what}: non-finite q {q}");
}

/// Largest distance of any joint to the nearer of its limits, negative inside (m or rad).
fn worst_limit_excess(model: &Model, q: &DVector<f64>) -> f64 {
    let (lo, hi) = (lower_limits(model), upper_limits(model));
    (model.base_nq()..model.nq())
        .map(|k| (lo[k] - q[k]).max(q[k] - hi[k]))
        .fold(f64::NEG_INFINITY, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, failure_persistence: None, ..ProptestConfig::default() })]

    /// Both soles (6-D) and both hands (3-D) at the forward kinematics of a random configuration,
    /// from a seed 0.3 rad / 5 cm away: met to 1e-6, by the solver's residuals and by FK here.
    #[test]
    fn targets_from_forward_kinematics_are_reached(seed in any::<u64>()) {
        let robot = coman();
        let model = &robot.model;
        let mut rng = SplitMix64::new(seed);
        let q_star = random_configuration(model, &mut rng);
        let mut tasks = feet_at(robot, &q_star);
        for hand in ["LHand", "RHand"] {
            let f = frame(robot, hand);
            tasks.push(hard_position(f, position(model, &q_star, f)));
        }
        let problem = problem(tasks);
        let seed_q = perturb(model, &q_star, &mut rng, 0.3, 0.05);
        let before = problem.tasks.iter().map(|t| task_error(model, &seed_q, t)).fold(0.0, f64::max);
        prop_assume!(before > 1e-3); // the perturbation moved something (always, in practice)

        let result = IkSolver::new(model).solve(model, None, &problem, &seed_q).unwrap();
        prop_assert_eq!(result.status, IkStatus::Converged, "seed {}: {:?}", seed, result.residuals);
        assert_hard_met(model, &problem, &result, 1e-6, &format!("seed {seed}"));
        prop_assert!(within_limits(model, &result.q, 1e-9), "seed {}: {:e}", seed, worst_limit_excess(model, &result.q));
        prop_assert!(result.iterations >= 1);
    }
}

/// A link's tilt held about the world x and y axes (as a resting sphere is kept from rolling),
/// its spin left free: from random seeds the tilt reaches a target 0.3 rad off, checked by
/// forward kinematics here, while the spin about z goes wherever the other tasks take it.
#[test]
fn a_frame_orientation_task_holds_the_tilt_and_leaves_the_spin_free() {
    let robot = coman();
    let model = &robot.model;
    let knee = frame(robot, "LLowLeg");
    let mut rng = SplitMix64::new(5);
    let mut spins = Vec::new();
    for case in 0..6 {
        let q_star = random_configuration(model, &mut rng);
        // The right sole held: the left leg and the base are free to tilt the left shank.
        let mut tasks = feet_at(robot, &q_star);
        tasks.remove(0);
        let tilt = nalgebra::Rotation3::from_scaled_axis(Vec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), 0.0));
        let target = tilt * placement(model, &q_star, knee).rotation;
        tasks.push(Task::hard(TaskKind::FrameOrientation {
            frame: knee,
            target,
            axes: Axes([true, true, false]),
        }));
        // A soft spin target the other way: the free axis follows it.
        let spin = nalgebra::Rotation3::from_scaled_axis(Vec3::new(0.0, 0.0, rng.range(-0.5, 0.5)));
        tasks.push(Task::soft(
            TaskKind::FrameOrientation {
                frame: knee,
                target: spin * target,
                axes: Axes::XYZ,
            },
            1.0,
        ));
        let p = problem(tasks);
        let result = IkSolver::new(model).solve(model, None, &p, &q_star).unwrap();
        assert_eq!(
            result.status,
            IkStatus::Converged,
            "case {case}: {:?}",
            result.residuals
        );
        assert_hard_met(model, &p, &result, 1e-6, &format!("case {case}"));
        let reached = placement(model, &result.q, knee).rotation;
        let err = log3(&(target * reached.inverse()));
        assert!(err.x.abs() < 1e-6 && err.y.abs() < 1e-6, "case {case}: {err}");
        spins.push(err.z.abs());
    }
    // The spin was free to move: it did, by more than the tilt tolerance.
    assert!(spins.iter().any(|&s| s > 1e-2), "{spins:?}");
}

/// A knee sphere (r = 0.0609 m) on level ground, its shank tilted about a fixed horizontal
/// axis in steps, each solved with a rolling-contact task from the step before: the centre
/// stays at the sphere's height and moves by the rolled arc r·α along axis × n, measured by
/// forward kinematics here, whether the turn is taken in one step or in ten.
#[test]
fn a_rolling_contact_task_rolls_the_sphere_by_its_arc_length() {
    let robot = coman();
    let model = &robot.model;
    let knee = frame(robot, "LLowLeg");
    let (radius, normal) = (0.0609, Vec3::z());
    let mut rng = SplitMix64::new(11);
    for case in 0..4 {
        let q0 = random_configuration(model, &mut rng);
        let heading = rng.range(-std::f64::consts::PI, std::f64::consts::PI);
        let axis = Vec3::new(heading.cos(), heading.sin(), 0.0);
        let alpha: f64 = rng.range(0.15, 0.3) * if case % 2 == 0 { 1.0 } else { -1.0 };
        let start = placement(model, &q0, knee);
        let mut ends = Vec::new();
        for steps in [1, 10] {
            let mut q = q0.clone();
            for k in 1..=steps {
                let before = placement(model, &q, knee);
                let turn = nalgebra::Rotation3::from_scaled_axis(axis * (alpha * k as f64 / steps as f64));
                let mut tasks = feet_at(robot, &q0);
                tasks.remove(0); // the left leg and the base free
                tasks.push(Task::hard(TaskKind::RollingContact {
                    frame: knee,
                    centre: before.translation.vector,
                    rotation: before.rotation,
                    radius,
                    normal,
                }));
                tasks.push(Task::hard(TaskKind::FrameOrientation {
                    frame: knee,
                    target: turn * start.rotation,
                    axes: Axes::XYZ,
                }));
                let p = problem(tasks);
                let result = IkSolver::new(model).solve(model, None, &p, &q).unwrap();
                assert_eq!(
                    result.status,
                    IkStatus::Converged,
                    "case {case}: {:?}",
                    result.residuals
                );
                assert_hard_met(model, &p, &result, 1e-6, &format!("case {case}, step {k}/{steps}"));
                q = result.q;
            }
            ends.push(position(model, &q, knee));
        }
        let expected = start.translation.vector + radius * alpha * axis.cross(&normal);
        for (end, steps) in ends.iter().zip([1, 10]) {
            // Each step meets its tasks to 1e-6; the errors add up over the steps.
            let err = (end - expected).norm();
            assert!(
                err < 2e-6 * steps as f64,
                "case {case}, {steps} steps: centre {end} expected {expected} ({err:.1e})"
            );
        }
        // It did move (by the arc, several centimetres at these angles).
        assert!((ends[0] - start.translation.vector).norm() > 0.009, "case {case}");
    }
}

/// A left-hand target 1.2 m from the shoulder in eight directions, feet hard at home: the arm
/// is pulled as far as it goes, and no joint ever leaves its range (while without limits the
/// same problems do leave it, so the bounds are what keeps them in).
#[test]
fn joint_limits_hold_when_the_target_pulls_past_them() {
    let robot = coman();
    let model = &robot.model;
    let home = &robot.home;
    let hand = frame(robot, "LHand");
    let shoulder = position(model, home, frame(robot, "LShp"));
    let mut rng = SplitMix64::new(11);
    let mut solver = IkSolver::new(model);
    let (mut at_limit, mut unconstrained_outside) = (0, 0);
    for case in 0..8 {
        let dir = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-0.5, 1.0)).normalize();
        let target = shoulder + 1.2 * dir;
        for hard in [true, false] {
            let mut tasks = feet_at(robot, home);
            tasks.push(if hard {
                hard_position(hand, target)
            } else {
                Task::soft(
                    TaskKind::FramePosition {
                        frame: hand,
                        target,
                        axes: Axes::XYZ,
                    },
                    1.0,
                )
            });
            let mut p = problem(tasks);
            if hard {
                // Never met (Closest after the limit): 60 iterations show the limits as well as 200.
                p.max_iterations = 60;
            }
            let seed_q = perturb(model, home, &mut rng, 0.3, 0.0);
            let what = format!("case {case} (hard {hard}) towards {dir:?}");
            let r = solver.solve(model, None, &p, &seed_q).unwrap();
            assert_finite(&r.q, &what);
            assert!(
                within_limits(model, &r.q, 1e-9),
                "{what}: {:?} left the limits by {:e}",
                r.status,
                worst_limit_excess(model, &r.q)
            );
            if worst_limit_excess(model, &r.q) > -1e-9 {
                at_limit += 1;
            }
            let reached = (position(model, &r.q, hand) - target).norm();
            if hard {
                assert_eq!(r.status, IkStatus::Closest, "{what}");
            } else {
                // The soft target cannot move the (hard) feet: the hand stays short of it.
                assert!(
                    reached > 0.05,
                    "{what}: a target 1.2 m from the shoulder is out of reach ({reached})"
                );
                assert_hard_met(model, &p, &r, 1e-6, &what);
            }

            p.constraints.joint_limits = false;
            p.max_iterations = 60;
            let free = solver.solve(model, None, &p, &seed_q).unwrap();
            assert_finite(&free.q, &what);
            if !within_limits(model, &free.q, 1e-6) {
                unconstrained_outside += 1;
            }
        }
    }
    assert!(at_limit >= 8, "the limits were active in only {at_limit} of 16 solves");
    assert!(
        unconstrained_outside >= 4,
        "without limits only {unconstrained_outside} of 16 solves left them: the test does not exercise them"
    );
}

/// Feet hard at home, a soft CoM target 30 cm ahead: with the feet rectangle (shrunk by 1 cm)
/// as the CoM polygon the CoM ends on its edge, inside; without it, well outside.
#[test]
fn com_polygon_holds_against_a_soft_com_target_outside_it() {
    let robot = coman();
    let model = &robot.model;
    let home = &robot.home;
    let rect = bounding_rectangle(&sole_corners(robot, home));
    let polygon = ComPolygon::from_ccw_vertices(&rect, 0.01).expect("ccw rectangle");
    let mut tasks = feet_at(robot, home);
    tasks.push(Task::soft(
        TaskKind::Com {
            target: Vec3::new(0.3, 0.0, 0.0),
            axes: Axes::XY,
        },
        1.0,
    ));
    let mut p = problem(tasks);
    let mut solver = IkSolver::new(model);

    let free = solver.solve(model, None, &p, home).unwrap();
    let c = com(model, &free.q);
    let outside = polygon.signed_distance(&Vector2::new(c.x, c.y));
    assert!(
        outside > 0.05,
        "without the polygon the CoM goes for x = 0.3: {c:?} ({outside})"
    );
    assert_hard_met(model, &p, &free, 1e-6, "without polygon");

    p.constraints.com_polygon = Some(polygon.clone());
    let r = solver.solve(model, None, &p, home).unwrap();
    assert_eq!(r.status, IkStatus::Converged, "{:?}", r.residuals);
    assert_hard_met(model, &p, &r, 1e-6, "with polygon");
    let c = com(model, &r.q);
    let d = polygon.signed_distance(&Vector2::new(c.x, c.y));
    assert!(d <= 1e-5, "CoM {c:?} outside the polygon by {d:e}");
    // The soft target pulls it to the front edge (x = toe − 1 cm), not merely somewhere inside.
    assert!(d > -1e-3, "CoM {c:?} stops short of the front edge ({d:e})");
    assert!((c.x - (rect[1].x - 0.01)).abs() < 1e-3, "CoM {c:?}");
}

/// Left hand hard at 2 m ahead of where it is, feet hard: `Closest`, the hand closer than at
/// the seed by more than 10 cm, and the reported residual is the true distance.
#[test]
fn unreachable_hand_target_ends_closest() {
    let robot = coman();
    let model = &robot.model;
    let home = &robot.home;
    let hand = frame(robot, "LHand");
    let target = position(model, home, hand) + Vec3::new(2.0, 0.0, 0.0);
    let mut tasks = feet_at(robot, home);
    tasks.push(hard_position(hand, target));
    let p = problem(tasks);
    let r = IkSolver::new(model).solve(model, None, &p, home).unwrap();
    assert_finite(&r.q, "unreachable");
    assert_eq!(r.status, IkStatus::Closest);
    let res = r.residuals[2];
    assert_eq!(res.met, Some(false));
    let actual = (position(model, &r.q, hand) - target).norm();
    let reported = res.position.expect("a position residual");
    assert!((reported - actual).abs() < 1e-9, "reported {reported} vs FK {actual}");
    assert!(actual < 2.0 - 0.1, "the hand got only to {actual} m from the target");
    assert!(within_limits(model, &r.q, 1e-9));
}

/// The other hard tasks keep their targets while one is out of reach: an unreachable hand must
/// not drag the soles off their placement. (One least-squares level over all hard rows would
/// trade sole error for hand progress, sliding both soles tens of centimetres; soles are
/// contacts and must not slide.)
#[test]
fn unreachable_hand_target_leaves_the_feet_in_place() {
    let robot = coman();
    let model = &robot.model;
    let home = &robot.home;
    let hand = frame(robot, "LHand");
    let target = position(model, home, hand) + Vec3::new(2.0, 0.0, 0.0);
    let mut tasks = feet_at(robot, home);
    tasks.push(hard_position(hand, target));
    let p = problem(tasks);
    let r = IkSolver::new(model).solve(model, None, &p, home).unwrap();
    assert_eq!(r.status, IkStatus::Closest);
    assert_eq!(r.demoted, vec![2], "the hand task is the one demoted");
    for (k, foot) in ["LFoot", "RFoot"].iter().enumerate() {
        assert_eq!(
            r.residuals[k].met,
            Some(true),
            "{foot} dragged off: {:?}",
            r.residuals[k]
        );
        let e = task_error(model, &r.q, &p.tasks[k]);
        assert!(e <= 1e-6, "{foot} off its target by {e}");
    }
}

/// The elbow and hand points of one rigid forearm, hard (6 rows of rank 5): met when
/// consistent; when the hand target is 4 cm farther along the forearm than it can be, the
/// least-squares hard level (demotion off) splits the 4 cm between them, and with demotion (the
/// default) one target is met and the other, demoted to soft, is 4 cm off.
#[test]
fn rank_deficient_hard_set_converges_or_splits_the_error() {
    let robot = coman();
    let model = &robot.model;
    let (elbow, hand) = (frame(robot, "LElbow"), frame(robot, "LHand"));
    let mut solver = IkSolver::new(model);
    for seed in 0..8u64 {
        let mut rng = SplitMix64::new(1000 + seed);
        let q_star = random_configuration(model, &mut rng);
        let (pe, ph) = (position(model, &q_star, elbow), position(model, &q_star, hand));
        let seed_q = perturb(model, &q_star, &mut rng, 0.3, 0.05);
        let consistent = problem(vec![hard_position(elbow, pe), hard_position(hand, ph)]);
        let r = solver.solve(model, None, &consistent, &seed_q).unwrap();
        assert_eq!(r.status, IkStatus::Converged, "seed {seed}: {:?}", r.residuals);
        assert_hard_met(model, &consistent, &r, 1e-6, &format!("seed {seed}"));

        let along = (ph - pe).normalize();
        let stretched = problem(vec![hard_position(elbow, pe), hard_position(hand, ph + 0.04 * along)]);
        solver.settings.demote_unmet_hard = true;
        let d = solver.solve(model, None, &stretched, &seed_q).unwrap();
        assert_eq!(d.status, IkStatus::Closest, "seed {seed}: {:?}", d.residuals);
        assert_eq!(d.demoted.len(), 1, "seed {seed}");
        let kept = 1 - d.demoted[0];
        let ed: Vec<f64> = stretched.tasks.iter().map(|t| task_error(model, &d.q, t)).collect();
        assert!(ed[kept] <= 1e-6, "seed {seed}: the kept task is off by {}", ed[kept]);
        assert!((ed[d.demoted[0]] - 0.04).abs() < 2e-3, "seed {seed}: demoted {ed:?}");
        assert_eq!(d.residuals[kept].met, Some(true));
        assert_eq!(d.residuals[d.demoted[0]].met, Some(false));

        solver.settings.demote_unmet_hard = false;
        let r = solver.solve(model, None, &stretched, &seed_q).unwrap();
        assert_finite(&r.q, "stretched");
        assert_eq!(r.status, IkStatus::Closest, "seed {seed}: {:?}", r.residuals);
        let e: Vec<f64> = stretched.tasks.iter().map(|t| task_error(model, &r.q, t)).collect();
        for (k, res) in r.residuals.iter().enumerate() {
            assert_eq!(res.met, Some(false), "seed {seed}: task {k}");
            assert!(
                (res.position.unwrap() - e[k]).abs() < 1e-9,
                "seed {seed}: task {k} {res:?} vs {}",
                e[k]
            );
        }
        assert!(
            (e[0] + e[1] - 0.04).abs() < 2e-3,
            "seed {seed}: residuals {e:?} should sum to 4 cm"
        );
        assert!(
            (e[0] - e[1]).abs() < 2e-3,
            "seed {seed}: residuals {e:?} should be about equal"
        );
        assert!(within_limits(model, &r.q, 1e-9));
    }
}

/// Two hard position tasks on the left hand, 2 cm apart: as one least-squares level the hand
/// ends midway, 1 cm from each; with demotion one is met and the other is 2 cm off.
#[test]
fn conflicting_hard_tasks_meet_halfway() {
    let robot = coman();
    let model = &robot.model;
    let home = &robot.home;
    let hand = frame(robot, "LHand");
    let mut rng = SplitMix64::new(5);
    for case in 0..4 {
        let p0 = position(model, home, hand) + Vec3::new(rng.range(-0.05, 0.05), 0.0, rng.range(-0.05, 0.05));
        let dir = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).normalize();
        let p = problem(vec![hard_position(hand, p0), hard_position(hand, p0 + 0.02 * dir)]);
        let d = IkSolver::new(model).solve(model, None, &p, home).unwrap();
        assert_eq!(d.status, IkStatus::Closest);
        assert_eq!(d.demoted.len(), 1);
        let kept = 1 - d.demoted[0];
        assert!(task_error(model, &d.q, &p.tasks[kept]) <= 1e-6);
        assert!((task_error(model, &d.q, &p.tasks[d.demoted[0]]) - 0.02).abs() < 1e-4);

        let mut solver = IkSolver::new(model);
        solver.settings.demote_unmet_hard = false;
        let r = solver.solve(model, None, &p, home).unwrap();
        assert_finite(&r.q, "conflicting");
        assert_eq!(r.status, IkStatus::Closest, "case {case}: {:?}", r.residuals);
        for (k, res) in r.residuals.iter().enumerate() {
            let e = task_error(model, &r.q, &p.tasks[k]);
            assert_eq!(res.met, Some(false));
            assert!((e - 0.01).abs() < 1e-4, "case {case}: task {k} at {e}");
            assert!((res.position.unwrap() - e).abs() < 1e-9);
        }
    }
}

/// Every collision shape on the body carrying the `LHand` contact (the elbow link and the
/// rigid forearm fixed to it).
fn hand_shapes(robot: &mcplan_robot::Robot, cm: &CollisionModel) -> Vec<ShapeRef> {
    let body = robot.model.frame(frame(robot, "LHand")).body;
    let shapes: Vec<ShapeRef> = (0..cm.robot_shapes().len())
        .map(|k| ShapeRef::Robot(mcplan_geometry::RobotShapeId(k)))
        .filter(|s| cm.body_of(*s) == Some(body))
        .collect();
    assert!(
        shapes
            .iter()
            .any(|s| matches!(s, ShapeRef::Robot(id) if cm.robot_shapes()[id.0].link == "LForearm")),
        "the forearm capsule is on the hand's body"
    );
    shapes
}

fn distances(model: &Model, cm: &CollisionModel, q: &DVector<f64>, pairs: &[(ShapeRef, ShapeRef)]) -> Vec<f64> {
    let mut data = Data::new(model);
    let kin = forward_kinematics(model, &mut data, q).unwrap();
    pairs
        .iter()
        .map(|&(a, b)| proximity(cm, &kin, a, b, f64::INFINITY).unwrap().unwrap().distance)
        .collect()
}

/// A box in front of the left hand and a soft hand target 5 cm inside it, feet hard: with
/// clearance rows (margin 2 cm) between the forearm shapes and the box the forearm stays 2 cm
/// out; without them it goes in.
#[test]
fn clearance_keeps_the_forearm_out_of_a_box() {
    let robot = coman();
    let model = &robot.model;
    let home = &robot.home;
    let hand = frame(robot, "LHand");
    let p_hand = position(model, home, hand);
    let mut cm = CollisionModel::from_model(model).unwrap();
    // A 20 cm cube whose near face is 10 cm in front of the hand.
    let centre = p_hand + Vec3::new(0.2, 0.0, 0.0);
    let boxed = cm
        .add_obstacle(
            "box",
            Iso3::translation(centre.x, centre.y, centre.z),
            &Geometry::Box {
                half_extents: Vec3::repeat(0.1),
            },
        )
        .unwrap();
    let pairs: Vec<(ShapeRef, ShapeRef)> = hand_shapes(robot, &cm)
        .into_iter()
        .map(|s| (s, ShapeRef::Obstacle(boxed)))
        .collect();
    let target = p_hand + Vec3::new(0.15, 0.0, 0.0);
    let mut tasks = feet_at(robot, home);
    tasks.push(Task::soft(
        TaskKind::FramePosition {
            frame: hand,
            target,
            axes: Axes::XYZ,
        },
        1.0,
    ));
    let mut p = problem(tasks);
    let mut solver = IkSolver::new(model);

    let free = solver.solve(model, Some(&cm), &p, home).unwrap();
    let d_free = distances(model, &cm, &free.q, &pairs);
    assert!(
        d_free.iter().any(|&d| d < 0.0),
        "without clearance the hand enters the box: {d_free:?}"
    );
    assert!((position(model, &free.q, hand) - target).norm() < 1e-3);

    p.constraints.clearance = pairs.iter().map(|&(a, b)| Clearance { a, b, margin: 0.02 }).collect();
    let r = solver.solve(model, Some(&cm), &p, home).unwrap();
    assert_ne!(r.status, IkStatus::Infeasible);
    assert_hard_met(model, &p, &r, 1e-6, "clearance");
    let d = distances(model, &cm, &r.q, &pairs);
    assert!(d.iter().all(|&d| d >= 0.02 - 1e-3), "clearance violated: {d:?}");
    // The soft target still pulls the forearm up against the margin.
    assert!(d.iter().any(|&d| d < 0.03), "the forearm stays far from the box: {d:?}");
}

fn soft_cost(model: &Model, problem: &IkProblem, q: &DVector<f64>) -> f64 {
    problem
        .tasks
        .iter()
        .filter_map(|t| match t.priority {
            mcplan_ik::Priority::Soft { weight } => Some(weight * task_error(model, q, t).powi(2)),
            mcplan_ik::Priority::Hard => None,
        })
        .sum()
}

/// `examples/ik/crouch_box.json` with the active-set QP and with clarabel: both converge to
/// the same configuration. Both backends solve each QP to ~1e-9 and the iterate path is
/// contractive, so the two runs take the same steps up to that accuracy.
#[test]
fn clarabel_backend_gives_the_same_crouch() {
    let robot = coman();
    let model = &robot.model;
    let ex = example("crouch_box");
    let a = IkSolver::new(model).solve(model, None, &ex.problem, &ex.seed).unwrap();
    let b = IkSolver::new(model)
        .with_backend(QpBackend::Clarabel)
        .solve(model, None, &ex.problem, &ex.seed)
        .unwrap();
    for (name, r) in [("active set", &a), ("clarabel", &b)] {
        assert_eq!(
            r.status,
            IkStatus::Converged,
            "{name}: {} iterations, {:?}",
            r.iterations,
            r.residuals
        );
        assert_hard_met(model, &ex.problem, r, 1e-6, name);
    }
    let diff = (&a.q - &b.q).amax();
    let (ca, cb) = (soft_cost(model, &ex.problem, &a.q), soft_cost(model, &ex.problem, &b.q));
    assert!(
        diff < 1e-4,
        "configurations differ by {diff:e} (soft costs {ca} vs {cb})"
    );
    assert!((ca - cb).abs() <= 1e-6 * ca.max(1e-12), "soft costs {ca} vs {cb}");
}

fn solve_example(name: &str) -> (mcplan_ik::spec::ResolvedProblem, IkResult) {
    let robot = coman();
    let ex = example(name);
    let r = IkSolver::new(&robot.model)
        .solve(&robot.model, ex.collisions.as_ref(), &ex.problem, &ex.seed)
        .unwrap();
    assert_eq!(r.status, IkStatus::Converged, "{name}: {:?}", r.residuals);
    assert_hard_met(&robot.model, &ex.problem, &r, 1e-6, name);
    assert!(within_limits(&robot.model, &r.q, 1e-9), "{name} left the joint limits");
    (ex, r)
}

#[test]
fn standing_example_converges() {
    solve_example("standing");
}

#[test]
fn crouch_box_example_converges() {
    solve_example("crouch_box");
}

/// Kneeling on the box: also the CoM inside the knee–elbow polygon and the feet 1 cm clear.
#[test]
fn kneel_box_example_converges_inside_its_constraints() {
    let robot = coman();
    let model = &robot.model;
    let (ex, r) = solve_example("kneel_box");
    let polygon = ex
        .problem
        .constraints
        .com_polygon
        .as_ref()
        .expect("kneel_box has a CoM polygon");
    let c = com(model, &r.q);
    let d = polygon.signed_distance(&Vector2::new(c.x, c.y));
    assert!(d <= 1e-5, "CoM {c:?} outside by {d:e}");
    let cm = ex.collisions.as_ref().expect("kneel_box has clearance");
    let pairs: Vec<(ShapeRef, ShapeRef)> = ex.problem.constraints.clearance.iter().map(|c| (c.a, c.b)).collect();
    assert!(!pairs.is_empty());
    for c in &ex.problem.constraints.clearance {
        assert_eq!(c.margin, 0.01);
    }
    let d = distances(model, cm, &r.q, &pairs);
    assert!(d.iter().all(|&d| d >= 0.01 - 1e-3), "feet–box clearance {d:?}");
}

/// One solver reused across problems of different shapes (with and without clearance rows,
/// soft tasks, a CoM polygon) gives the answers of fresh solvers: nothing of one solve leaks
/// into the next.
#[test]
fn a_reused_solver_answers_like_a_fresh_one() {
    let robot = coman();
    let model = &robot.model;
    let names = [
        "crouch_box",
        "kneel_box",
        "standing",
        "crouch_box",
        "standing",
        "kneel_box",
    ];
    let mut reused = IkSolver::new(model);
    for name in names {
        let ex = example(name);
        let fresh = IkSolver::new(model)
            .solve(model, ex.collisions.as_ref(), &ex.problem, &ex.seed)
            .unwrap();
        let again = reused
            .solve(model, ex.collisions.as_ref(), &ex.problem, &ex.seed)
            .unwrap();
        assert_eq!(again.status, fresh.status, "{name}");
        let diff = (&again.q - &fresh.q).amax();
        assert!(diff < 1e-9, "{name}: the reused solver's answer differs by {diff:e}");
    }
}
