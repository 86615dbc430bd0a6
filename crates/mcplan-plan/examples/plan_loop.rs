//! The pipeline called N times in a loop on one context and workspace (the way replanning and
//! a learned policy call it): each call's wall time and the process's resident memory after
//! it, to show that memory stays flat and a call takes as long as the first.
//!
//! `cargo run --release -p mcplan-plan --example plan_loop -- 100`

use std::time::Instant;

use mcplan_plan::{ContactSequence, PlanSettings, PlanningContext, Workspace, plan};

/// Resident set size (KiB), from /proc/self/statm (0 where there is none).
fn rss_kib() -> u64 {
    let pages = std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|p| p.parse::<u64>().ok()))
        .unwrap_or(0);
    pages * 4
}

fn main() {
    let n: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(100);
    let robot = mcplan_robot::builtin("coman").expect("built-in robot");
    let scene = mcplan_scene::builtin("thesis_simulation").expect("built-in scene");
    let demo = ContactSequence::from_toml(include_str!("../../../demos/climb_box.toml")).expect("shipped demo");
    let settings = PlanSettings::default();
    let ctx = PlanningContext::new(&robot, &scene).expect("context");
    let mut ws = Workspace::new(&robot.model);
    let mut first = None;
    println!("call,ms,rss_kib,duration_s,keyframe_ms,motion_ms,validation_ms,motion_ik_solves,motion_ik_iterations");
    for call in 0..n {
        let start = Instant::now();
        let p = plan(&ctx, &mut ws, &demo, &settings).expect("the thesis climb plans");
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let duration = p.motion.motion.duration;
        let reference = *first.get_or_insert(duration);
        assert_eq!(duration, reference, "call {call} planned another motion");
        let (t, s) = (&p.timings, &p.stats);
        println!(
            "{call},{ms:.1},{},{duration},{:.1},{:.1},{:.1},{},{}",
            rss_kib(),
            t.keyframes_ms,
            t.motion_ms,
            t.validation_ms,
            s.motion_ik_solves,
            s.motion_ik_iterations
        );
    }
}
