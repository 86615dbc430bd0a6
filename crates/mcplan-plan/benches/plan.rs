//! The whole plan of the thesis climb (COMAN-23, 0.275 m box, the shipped demonstration),
//! demonstration to validated trajectory through `mcplan_plan::plan` on one context and
//! workspace, and each stage alone: retargeting, key-frames, transitions and motion with the
//! trajectory, and the 100 Hz validation of the result.

use divan::{Bencher, black_box};
use mcplan_plan::{
    ContactSequence, KeyFrameSettings, MotionSettings, PlanSettings, PlanningContext, ValidationSettings, Workspace,
    plan, plan_keyframes, plan_motion, retarget, validate,
};

const DEMO: &str = include_str!("../../../demos/climb_box.toml");

fn main() {
    divan::main();
}

struct Inputs {
    robot: mcplan_robot::Robot,
    scene: mcplan_scene::Scene,
    demo: ContactSequence,
}

fn inputs() -> Inputs {
    Inputs {
        robot: mcplan_robot::builtin("coman").unwrap(),
        scene: mcplan_scene::builtin("thesis_simulation").unwrap(),
        demo: ContactSequence::from_toml(DEMO).unwrap(),
    }
}

impl Inputs {
    fn context(&self) -> PlanningContext<'_> {
        PlanningContext::new(&self.robot, &self.scene).unwrap()
    }

    fn keyframes(&self, ctx: &PlanningContext, ws: &mut Workspace) -> mcplan_plan::KeyFrames {
        let seq = retarget(&self.demo, &self.robot, &self.scene).unwrap();
        plan_keyframes(
            ctx,
            ws,
            &seq,
            &KeyFrameSettings::default(),
            &ValidationSettings::default(),
        )
        .unwrap()
        .value
    }

    fn motion(&self, ctx: &PlanningContext, ws: &mut Workspace, k: &mcplan_plan::KeyFrames) -> mcplan_plan::MotionPlan {
        plan_motion(ctx, ws, k, &MotionSettings::default(), &ValidationSettings::default())
            .unwrap()
            .value
    }
}

/// Demonstration to validated trajectory: retarget, key-frames, transitions, motion, spline,
/// validation, on a context and workspace made once.
#[divan::bench(sample_count = 10)]
fn whole_plan(bencher: Bencher) {
    let i = inputs();
    let ctx = i.context();
    let mut ws = Workspace::new(&i.robot.model);
    let settings = PlanSettings::default();
    bencher.bench_local(|| black_box(plan(&ctx, &mut ws, &i.demo, &settings).unwrap()));
}

/// The planning context (collision model, self-collision pairs) of the thesis climb.
#[divan::bench(sample_count = 10)]
fn context(bencher: Bencher) {
    let i = inputs();
    bencher.bench_local(|| black_box(i.context()));
}

#[divan::bench(sample_count = 20)]
fn stage_retarget(bencher: Bencher) {
    let i = inputs();
    bencher.bench_local(|| black_box(retarget(&i.demo, &i.robot, &i.scene).unwrap()));
}

#[divan::bench(sample_count = 10)]
fn stage_keyframes(bencher: Bencher) {
    let i = inputs();
    let ctx = i.context();
    let mut ws = Workspace::new(&i.robot.model);
    bencher.bench_local(|| black_box(i.keyframes(&ctx, &mut ws)));
}

#[divan::bench(sample_count = 10)]
fn stage_motion(bencher: Bencher) {
    let i = inputs();
    let ctx = i.context();
    let mut ws = Workspace::new(&i.robot.model);
    let keyframes = i.keyframes(&ctx, &mut ws);
    let plan = i.motion(&ctx, &mut ws, &keyframes);
    eprintln!(
        "motion: {} postures, {} IK solves, {} IK iterations, {:.1} s of trajectory",
        plan.motion.trajectory.waypoints.len(),
        plan.ik_solves,
        plan.ik_iterations,
        plan.motion.duration
    );
    bencher.bench_local(|| black_box(i.motion(&ctx, &mut ws, &keyframes)));
}

#[divan::bench(sample_count = 5)]
fn stage_validation_100hz(bencher: Bencher) {
    let i = inputs();
    let ctx = i.context();
    let mut ws = Workspace::new(&i.robot.model);
    let keyframes = i.keyframes(&ctx, &mut ws);
    let plan = i.motion(&ctx, &mut ws, &keyframes);
    bencher.bench_local(|| black_box(validate(&ctx, &mut ws, &plan.motion, &ValidationSettings::default()).unwrap()));
}
