//! Contact optimisation of the shipped demonstration into key-frames, COMAN-23 on the thesis's
//! 0.275 m box, with L-BFGS and with the thesis's gradient descent (all 8 states per sample).

use divan::{Bencher, black_box};
use mcplan_plan::{
    ContactSequence, KeyFrameSettings, Method, PlanningContext, ValidationSettings, Workspace, plan_keyframes, retarget,
};

const DEMO: &str = include_str!("../../../demos/climb_box.toml");

fn main() {
    divan::main();
}

fn bench(bencher: Bencher, method: Method) {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let sequence = retarget(&ContactSequence::from_toml(DEMO).unwrap(), &robot, &scene).unwrap();
    let settings = KeyFrameSettings {
        method,
        ..KeyFrameSettings::default()
    };
    let ctx = PlanningContext::new(&robot, &scene).unwrap();
    let mut ws = Workspace::new(&robot.model);
    let report = plan_keyframes(&ctx, &mut ws, &sequence, &settings, &ValidationSettings::default()).unwrap();
    for (k, ms) in report.value.states.iter().zip(&report.times_ms) {
        eprintln!(
            "{method:?} state {}: {:?}, {} iterations, {} IK solves, {ms:.1} ms",
            k.index, k.status, k.iterations, k.ik_solves
        );
    }
    bencher.bench_local(|| {
        black_box(plan_keyframes(&ctx, &mut ws, &sequence, &settings, &ValidationSettings::default()).unwrap())
    });
}

#[divan::bench(sample_count = 10)]
fn all_states_lbfgs(bencher: Bencher) {
    bench(bencher, Method::Lbfgs);
}

#[divan::bench(sample_count = 10)]
fn all_states_gradient_descent(bencher: Bencher) {
    bench(bencher, Method::GradientDescent);
}
