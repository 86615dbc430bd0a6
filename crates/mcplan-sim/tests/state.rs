//! The simulator driven tick by tick through its API ([`SimulationContext`],
//! [`SimulationState`]): each piece against the physics it must obey.

mod common;

use mcplan_model::{Data, GRAVITY, JointId, forward_kinematics};
use mcplan_robot::Robot;
use mcplan_sim::{GravityCompensation, JointMode, SimulationContext, SimulationSettings, SimulationState, simulate};
use mcplan_trajectory::Motion;
use nalgebra::DVector;

fn com(robot: &Robot, q: &DVector<f64>) -> nalgebra::Vector3<f64> {
    let mut data = Data::new(&robot.model);
    forward_kinematics(&robot.model, &mut data, q).unwrap().com()
}

/// The home posture held for `seconds` with the soles `height` above the ground.
fn home_above_ground(robot: &Robot, height: f64, seconds: f64) -> Motion {
    let mut q = common::on_ground(robot, &robot.home);
    q[2] += height;
    common::motion_through(robot, &[q.clone(), q], 0.05, seconds)
}

#[test]
fn a_tick_without_contacts_falls_by_one_gravity_step() {
    // In the air, with no feed-forward to bend the joints: only gravity moves the CoM. The
    // engine integrates semi-implicitly (v += g·dt, then x += v·dt), so after n ticks from
    // rest the CoM has dropped g·dt²·n(n+1)/2 (the exact g·t²/2 plus g·dt·t/2) and not moved
    // sideways.
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = home_above_ground(&robot, 1.0, 1.0);
    let settings = SimulationSettings {
        gravity_compensation: GravityCompensation::Off,
        ..Default::default()
    };
    let scene = common::flat_ground();
    let context = SimulationContext::new(&robot, &scene, &motion, &settings).unwrap();
    let mut state = SimulationState::new(&context).unwrap();
    let dt = context.timestep();
    let start = com(&robot, &state.configuration());
    for n in 1..=50u32 {
        let sensed = state.tick(&context).unwrap();
        assert!(sensed.contacts.is_empty(), "tick {n}: {:?}", sensed.contacts);
        assert_eq!(sensed.time, f64::from(n) * dt);
        let now = com(&robot, &state.configuration());
        let expected = GRAVITY * dt * dt * f64::from(n * (n + 1)) / 2.0;
        let drop = start.z - now.z;
        assert!(
            (drop - expected).abs() < 1e-6 * expected,
            "tick {n}: dropped {drop} m, gravity gives {expected} m"
        );
        assert!((now.xy() - start.xy()).norm() < 1e-9, "tick {n}: moved sideways");
    }
    assert_eq!(state.ticks(), 50);
}

#[test]
fn standing_the_sensed_contacts_carry_the_weight_on_both_soles() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::hold_home(&robot, 1.0);
    let settings = SimulationSettings::default();
    let scene = common::flat_ground();
    let context = SimulationContext::new(&robot, &scene, &motion, &settings).unwrap();
    let mut state = SimulationState::new(&context).unwrap();
    let weight = robot.model.mass() * GRAVITY;
    let (left, right) = (
        robot.contact_id("LFoot").unwrap().0,
        robot.contact_id("RFoot").unwrap().0,
    );
    let (mut total, mut on_left, mut ticks) = (0.0, 0.0, 0);
    while !state.finished(&context) {
        let sensed = state.tick(&context).unwrap();
        // Averaged over the last half second: the engine's impulses jitter step to step.
        if sensed.time > 0.5 {
            assert!(sensed.touching(left) && sensed.touching(right), "at {} s", sensed.time);
            let sum: f64 = sensed.contacts.iter().map(|c| c.normal_force).sum();
            assert!(
                (sensed.force(left) + sensed.force(right) - sum).abs() < 1e-9 * sum,
                "the soles' forces are all the contacts' at {} s",
                sensed.time
            );
            total += sum;
            on_left += sensed.force(left);
            ticks += 1;
        }
    }
    let mean = total / f64::from(ticks);
    assert!(
        (mean - weight).abs() < 0.02 * weight,
        "the soles carry {mean:.1} N of the robot's {weight:.1} N"
    );
    // Home is symmetric: each sole carries about half.
    let share = on_left / total;
    assert!(
        (0.35..0.65).contains(&share),
        "the left sole carries {share:.2} of the weight"
    );
}

#[test]
fn control_commands_the_reference_and_moves_nothing_until_the_step() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = common::crouch(&robot, 0.9, 0.2);
    let settings = SimulationSettings {
        contact_seeking_speed: 0.0,
        ..Default::default()
    };
    let scene = common::flat_ground();
    let context = SimulationContext::new(&robot, &scene, &motion, &settings).unwrap();
    let mut by_halves = SimulationState::new(&context).unwrap();
    let mut whole = SimulationState::new(&context).unwrap();
    let model = &robot.model;
    let (knee, hip) = (model.joint_id("LKneeSag").unwrap(), model.joint_id("LHipSag").unwrap());
    let mut spline = vec![0.0; motion.trajectory.joint_count()];
    let spline_index = |j: JointId| {
        motion
            .trajectory
            .joint_names
            .iter()
            .position(|n| *n == model.joint(j).name)
            .unwrap()
    };
    for k in 0..1000u64 {
        let before = by_halves.configuration();
        let tick = by_halves.control(&context).unwrap();
        assert_eq!(tick.tick(), k);
        // Nothing moved yet: the measured state is the engine's, the time the tick's.
        assert_eq!(tick.q(), &before);
        assert_eq!(tick.time(), k as f64 * context.timestep());
        // No landing waits here: the plan's clock is the simulation's.
        assert!((tick.plan_time() - tick.time()).abs() < 1e-9);
        motion.trajectory.position_at(tick.plan_time(), &mut spline);
        for j in [knee, hip] {
            assert_eq!(tick.reference().position[j.0], spline[spline_index(j)]);
        }
        // The hip runs the PID (Kp toward the reference); the knee the impedance law.
        assert_eq!(context.laws().mode(hip), JointMode::Pid);
        assert_eq!(context.laws().mode(knee), JointMode::Impedance);
        let command = tick.commands()[hip.0];
        assert_eq!(command.stiffness, settings.gains.pid.kp);
        assert_eq!(command.target, tick.reference().position[hip.0]);
        tick.step().unwrap();
        // A whole tick is the two halves.
        whole.tick(&context).unwrap();
        assert_eq!(whole.configuration(), by_halves.configuration(), "tick {k}");
    }
    // The knee followed its reference down.
    let q = by_halves.configuration();
    let home = robot.home[model.q_index(knee)];
    let bent = q[model.q_index(knee)] - home;
    let asked = spline[spline_index(knee)] - home;
    assert!(asked > 0.05, "the reference bent the knee {asked} rad");
    assert!(
        (bent - asked).abs() < 0.05 * asked,
        "the knee bent {bent} rad of {asked}"
    );
}

#[test]
fn a_dropped_robot_is_fallen_once_its_base_has_dropped_fall_drop() {
    // Planned standing 1 m up: the base falls from rest and is fallen the first tick it is
    // fall_drop below the plan, at √(2·drop/g) (to the integrator's dt·t/2), long before it
    // lands. The run stops after AFTER_FALL (0.2 s), before stepping the tick that passed it.
    let robot = mcplan_robot::builtin("coman").unwrap();
    let motion = home_above_ground(&robot, 1.0, 2.0);
    let settings = SimulationSettings {
        gravity_compensation: GravityCompensation::Off,
        ..Default::default()
    };
    let (r, timings) = simulate(&robot, &common::flat_ground(), &motion, &settings).unwrap();
    let fall = r.fell.as_ref().expect("a robot in the air falls");
    assert_eq!(fall.reason, "base drop");
    let dt = settings.timestep();
    let expected = (2.0 * settings.fall_drop / GRAVITY).sqrt();
    assert!(
        (fall.time - expected).abs() < 2.0 * dt,
        "fallen at {} s, not {expected} s",
        fall.time
    );
    assert!(
        (fall.planned_base_height - fall.base_height - settings.fall_drop).abs() < GRAVITY * expected * dt,
        "{fall:?}"
    );
    let after = r.simulated_time - fall.time;
    assert!(after > 0.2 && after <= 0.2 + 1.5 * dt, "ran {after} s past the fall");
    assert!(r.contacts.is_empty(), "it never landed: {:?}", r.contacts);
    assert!(!r.success && r.outcome.contains("fell"));
    assert!(timings.wall_time > 0.0 && timings.real_time_factor > 0.0);
}
