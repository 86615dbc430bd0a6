//! The whole plan of the thesis climb (COMAN-23, 0.275 m box, the shipped demonstration),
//! demonstration to trajectory, and each stage alone: retargeting, key-frames, transitions and
//! motion with the trajectory, and the 100 Hz validation of the result.

use divan::{Bencher, black_box};
use mcplan_plan::{
    ContactSequence, KeyFramePlanner, KeyFrameSettings, MotionPlanner, MotionSettings, ValidationSettings, retarget,
    validate,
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
    fn keyframes(&self) -> mcplan_plan::KeyFrames {
        let seq = retarget(&self.demo, &self.robot, &self.scene).unwrap();
        KeyFramePlanner::new(&self.robot, &self.scene, KeyFrameSettings::default())
            .unwrap()
            .plan(&seq)
            .unwrap()
    }

    fn motion(&self, keyframes: &mcplan_plan::KeyFrames) -> mcplan_plan::MotionPlan {
        MotionPlanner::new(&self.robot, &self.scene, MotionSettings::default())
            .unwrap()
            .plan(keyframes)
            .unwrap()
    }
}

/// Demonstration to trajectory: retarget, key-frames, transitions, motion, spline.
#[divan::bench(sample_count = 10)]
fn whole_plan(bencher: Bencher) {
    let i = inputs();
    bencher.bench_local(|| black_box(i.motion(&i.keyframes())));
}

#[divan::bench(sample_count = 20)]
fn stage_retarget(bencher: Bencher) {
    let i = inputs();
    bencher.bench_local(|| black_box(retarget(&i.demo, &i.robot, &i.scene).unwrap()));
}

#[divan::bench(sample_count = 10)]
fn stage_keyframes(bencher: Bencher) {
    let i = inputs();
    bencher.bench_local(|| black_box(i.keyframes()));
}

#[divan::bench(sample_count = 10)]
fn stage_motion(bencher: Bencher) {
    let i = inputs();
    let keyframes = i.keyframes();
    let plan = i.motion(&keyframes);
    eprintln!(
        "motion: {} postures, {} IK solves, {} IK iterations, {:.1} s of trajectory",
        plan.motion.trajectory.waypoints.len(),
        plan.ik_solves,
        plan.ik_iterations,
        plan.motion.duration
    );
    bencher.bench_local(|| black_box(i.motion(&keyframes)));
}

#[divan::bench(sample_count = 5)]
fn stage_validation_100hz(bencher: Bencher) {
    let i = inputs();
    let plan = i.motion(&i.keyframes());
    bencher
        .bench_local(|| black_box(validate(&i.robot, &i.scene, &plan.motion, &ValidationSettings::default()).unwrap()));
}
