//! Real-time factor of the embedded simulator on COMAN-23 at 1 kHz: holding the home
//! posture for 10 s, and a crouch-and-return (knees 0.4 → 0.9 → 0.4 rad at 0.2 rad/s,
//! 7.5 s plus 1 s settling). Real-time factor = simulated time / median time.
//! Run on one core: `taskset -c 1 cargo bench -p mcplan-sim`.

use divan::Bencher;
use mcplan_scene::Scene;
use mcplan_sim::{SimulationSettings, simulate};

#[path = "../tests/common/mod.rs"]
mod common;

fn main() {
    divan::main();
}

fn flat() -> Scene {
    Scene::from_toml("[ground]\nheight = 0.0\nfriction = 0.8\n[start]\nbase_xy = [0.0, 0.0]\nyaw = 0.0\n").unwrap()
}

/// 10 s of standing at home (simulated time 10 s).
#[divan::bench(sample_count = 3, sample_size = 1)]
fn hold_home_10s(bencher: Bencher) {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::hold_home(&robot, 10.0);
    let settings = SimulationSettings {
        settle_time: 0.0,
        ..Default::default()
    };
    let scene = flat();
    bencher.bench_local(|| {
        let (r, timings) = simulate(&robot, &scene, &motion, &settings).unwrap();
        assert!(r.fell.is_none());
        timings.real_time_factor
    });
}

/// Crouch and return (simulated time 8.5 s).
#[divan::bench(sample_count = 3, sample_size = 1)]
fn crouch_and_return(bencher: Bencher) {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::crouch(&robot, 0.9, 0.2);
    let settings = SimulationSettings::default();
    let scene = flat();
    bencher.bench_local(|| {
        let (r, timings) = simulate(&robot, &scene, &motion, &settings).unwrap();
        assert!(r.fell.is_none());
        timings.real_time_factor
    });
}

/// The same crouch in MuJoCo (cargo feature `mujoco`).
#[cfg(feature = "mujoco")]
#[divan::bench(sample_count = 3, sample_size = 1)]
fn crouch_and_return_mujoco(bencher: Bencher) {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::crouch(&robot, 0.9, 0.2);
    let settings = SimulationSettings {
        engine: mcplan_sim::EngineKind::Mujoco,
        ..Default::default()
    };
    let scene = flat();
    bencher.bench_local(|| {
        let (r, timings) = simulate(&robot, &scene, &motion, &settings).unwrap();
        assert!(r.fell.is_none());
        timings.real_time_factor
    });
}

/// Holding home in MuJoCo (cargo feature `mujoco`).
#[cfg(feature = "mujoco")]
#[divan::bench(sample_count = 3, sample_size = 1)]
fn hold_home_10s_mujoco(bencher: Bencher) {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::hold_home(&robot, 10.0);
    let settings = SimulationSettings {
        engine: mcplan_sim::EngineKind::Mujoco,
        settle_time: 0.0,
        ..Default::default()
    };
    let scene = flat();
    bencher.bench_local(|| {
        let (r, timings) = simulate(&robot, &scene, &motion, &settings).unwrap();
        assert!(r.fell.is_none());
        timings.real_time_factor
    });
}
