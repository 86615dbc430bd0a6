//! The pipeline as a library: one call from demonstration to validated motion, on a context
//! built once and a workspace that carries nothing from one call to the next.

use mcplan_plan::{ContactSequence, Plan, PlanSettings, PlanningContext, Stage, Workspace, plan};

const DEMO: &str = include_str!("../../../demos/climb_box.toml");

/// Everything of a plan but its wall times.
fn artifacts(p: &Plan) -> impl PartialEq + std::fmt::Debug + '_ {
    (&p.sequence, &p.keyframes, &p.motion, &p.validation, p.stats)
}

#[test]
fn a_reused_workspace_plans_what_a_fresh_one_plans() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let demo = ContactSequence::from_toml(DEMO).unwrap();
    let settings = PlanSettings::default();
    let (scene, other) = (
        mcplan_scene::builtin("thesis_simulation").unwrap(),
        mcplan_scene::builtin("experiment_031").unwrap(),
    );
    let ctx = PlanningContext::new(&robot, &scene).unwrap();
    let fresh = plan(&ctx, &mut Workspace::new(&robot.model), &demo, &settings).unwrap();
    // One workspace through a plan in another scene, then this one twice.
    let mut ws = Workspace::new(&robot.model);
    let elsewhere = plan(
        &PlanningContext::new(&robot, &other).unwrap(),
        &mut ws,
        &demo,
        &settings,
    )
    .unwrap();
    let first = plan(&ctx, &mut ws, &demo, &settings).unwrap();
    let second = plan(&ctx, &mut ws, &demo, &settings).unwrap();
    assert_eq!(artifacts(&first), artifacts(&fresh));
    assert_eq!(artifacts(&second), artifacts(&fresh));
    assert_ne!(
        elsewhere.motion, fresh.motion,
        "another box height plans another motion"
    );
    // Statistics come with each plan, not summed over the workspace's life.
    assert_eq!(second.stats, fresh.stats);
    assert!(fresh.stats.motion_ik_solves > 0 && fresh.stats.keyframe_ik_solves > 0);
    // The moves' own solves are part of the stage's (which adds densifying and rolling).
    let by_moves: usize = fresh
        .motion
        .transitions
        .iter()
        .flat_map(|t| &t.moves)
        .map(|m| m.ik_solves)
        .sum();
    assert_eq!(fresh.stats.motion_ik_solves, fresh.motion.ik_solves);
    assert!(
        by_moves > 0 && by_moves < fresh.stats.motion_ik_solves,
        "{by_moves} {:?}",
        fresh.stats
    );
    // Times are kept apart: one per state and one per move.
    assert_eq!(fresh.timings.keyframe_states_ms.len(), fresh.keyframes.states.len());
    let moves: usize = fresh.motion.transitions.iter().map(|t| t.moves.len()).sum();
    assert_eq!(fresh.timings.moves_ms.len(), moves);
    assert!(fresh.validation.passed, "{:?}", fresh.validation.failures);
}

#[test]
fn a_failure_names_its_stage_and_keeps_what_was_made() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let demo = ContactSequence::from_toml(DEMO).unwrap();
    // Out of reach: the key-frames are made, too few are stable.
    let tall = mcplan_scene::builtin("thesis_simulation")
        .unwrap()
        .with_obstacle_height("box", 1.5)
        .unwrap();
    let ctx = PlanningContext::new(&robot, &tall).unwrap();
    let mut ws = Workspace::new(&robot.model);
    let failure = plan(&ctx, &mut ws, &demo, &PlanSettings::default()).unwrap_err();
    assert_eq!(failure.stage, Stage::KeyFrames);
    assert!(
        failure
            .to_string()
            .starts_with("too few stable key-frames to climb (1 of 8"),
        "{failure}"
    );
    assert_eq!(failure.keyframes.as_ref().map(|k| k.states.len()), Some(8));
    assert!(failure.sequence.is_some());
    // Bad settings stop it before anything runs.
    let mut bad = PlanSettings::default();
    bad.motion.path_weight = -1.0;
    let failure = plan(&ctx, &mut ws, &demo, &bad).unwrap_err();
    assert_eq!(failure.stage, Stage::Settings);
    assert!(failure.to_string().contains("motion.path_weight"), "{failure}");
    assert!(failure.sequence.is_none() && failure.keyframes.is_none());
}
