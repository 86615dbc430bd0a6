//! Report generation for the shipped climb (COMAN-23, the thesis's 0.275 m box, 392 s of
//! motion), without simulation: `cargo bench -p mcplan-report`.

use mcplan_plan::{PlanSettings, PlanningContext, Workspace};
use mcplan_report::{ReportInputs, ReportSettings, render};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 10)]
fn render_the_shipped_climb(bencher: divan::Bencher) {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let visuals = mcplan_robot::builtin_visuals("coman", &robot).unwrap();
    let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
    let demo = mcplan_plan::ContactSequence::from_toml(include_str!("../../../demos/climb_box.toml")).unwrap();
    let ctx = PlanningContext::new(&robot, &scene).unwrap();
    let mut ws = Workspace::new(&robot.model);
    let plan = mcplan_plan::plan(&ctx, &mut ws, &demo, &PlanSettings::default()).unwrap();
    let inputs = ReportInputs {
        title: "bench",
        robot: &robot,
        visuals: &visuals,
        scene: &scene,
        motion: &plan.motion.motion,
        keyframes: Some(&plan.keyframes),
        transitions: Some(&plan.motion.transitions),
        validation: Some(&plan.validation),
        simulation: None,
    };
    let settings = ReportSettings::default();
    bencher.bench(|| render(&inputs, &settings).unwrap().len());
}
