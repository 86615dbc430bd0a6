//! Executing a motion: the 1 kHz loop of reference → controllers → engine step → contact
//! log, fall detection and statistics.

use std::time::Instant;

use mcplan_model::math::Vec3;
use mcplan_model::{BodyId, JointId};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use mcplan_stability::SupportPolygon;
use mcplan_trajectory::Motion;
use nalgebra::{DVector, Vector2};

use crate::com_feedback::HeldSupport;
use crate::contact_log::{ContactLog, ContactNamer, contact_losses, contact_points, supported_at, unplanned_contacts};
use crate::contact_seeking::SeekSupport;
use crate::control::{ControlInput, Controller, ControllerLaws, JointMode};
use crate::engine::{Engine, EngineContact, JointCommand};
use crate::plan_clock::PlanClock;
use crate::report::{Fall, JointTorque, JointTracking, SimulationReport, TimeSeries};
use crate::{EngineKind, GravityCompensation, SimError, SimulationSettings};

/// Longest run accepted (s): an hour of a quasi-static plan at 0.05 rad/s is far beyond any
/// climb, and a bound keeps a corrupt duration from looping for days.
const MAX_SIMULATED_TIME: f64 = 3600.0;

/// Time simulated after a fall is detected, so the report shows where it ends up (s).
const AFTER_FALL: f64 = 0.2;

/// The model configuration at the start of `motion`, checked against `robot`.
pub fn initial_configuration(robot: &Robot, motion: &Motion) -> Result<DVector<f64>, SimError> {
    let model = &robot.model;
    let bad = |reason: String| SimError::Motion {
        robot: robot.profile.name.clone(),
        reason,
    };
    let mut q = mcplan_model::configuration::neutral(model);
    let base = &motion.initial_configuration.base;
    let quat = mcplan_model::math::quat_from_xyzw(base.quaternion_xyzw, 1e-6)
        .ok_or_else(|| bad("initial base quaternion is not a unit quaternion".into()))?;
    let pose = mcplan_model::math::iso_from_quat(Vec3::from(base.position), &quat);
    mcplan_model::configuration::set_base_pose(model, &mut q, &pose);
    for (name, v) in &motion.initial_configuration.joints {
        let j = model
            .joint_id(name)
            .ok_or_else(|| bad(format!("initial configuration names unknown joint {name:?}")))?;
        q[model.q_index(j)] = *v;
    }
    Ok(q)
}

/// The planned configuration at each of `times`: the joint spline where the motion names a
/// joint (the others hold their initial value, as in [`simulate`]) and the planned base pose
/// ([`Motion::base_at`]). For viewers and exports; the 1 kHz loop reads the spline itself.
pub fn planned_configurations(robot: &Robot, motion: &Motion, times: &[f64]) -> Result<Vec<DVector<f64>>, SimError> {
    let model = &robot.model;
    let bad = |reason: String| SimError::Motion {
        robot: robot.profile.name.clone(),
        reason,
    };
    let initial = initial_configuration(robot, motion)?;
    let columns: Vec<usize> = motion
        .trajectory
        .joint_names
        .iter()
        .map(|n| {
            model
                .joint_id(n)
                .map(|j| model.q_index(j))
                .ok_or_else(|| bad(format!("the motion names unknown joint {n:?}")))
        })
        .collect::<Result<_, _>>()?;
    let mut joints = vec![0.0; columns.len()];
    let mut out = Vec::with_capacity(times.len());
    for &t in times {
        let mut q = initial.clone();
        motion.trajectory.position_at(t, &mut joints);
        for (k, &i) in columns.iter().enumerate() {
            q[i] = joints[k];
        }
        let base = motion.base_at(t);
        let quat = mcplan_model::math::quat_from_xyzw(base.quaternion_xyzw, 1e-6)
            .ok_or_else(|| bad(format!("the planned base at {t} s is not a unit quaternion")))?;
        let pose = mcplan_model::math::iso_from_quat(Vec3::from(base.position), &quat);
        mcplan_model::configuration::set_base_pose(model, &mut q, &pose);
        out.push(q);
    }
    Ok(out)
}

/// The longest motion [`simulate`] runs (s): an hour of simulated time, nine times the thesis
/// climb (392 s), about 15 minutes of computing at the climb's five times real time.
pub const MAX_SIMULATED_DURATION: f64 = 3600.0;

/// Runs `motion` for `robot` in `scene` with `settings` and reports the outcome.
///
/// The motion's joint spline is the reference at every control tick (exact at any rate);
/// joints it does not name hold their initial value. After the motion the last posture is
/// held for `settle_time`. Errors only on bad input (settings, a motion naming joints the
/// robot lacks) or a numerical blow-up; a fall is an outcome, not an error.
pub fn simulate(
    robot: &Robot,
    scene: &Scene,
    motion: &Motion,
    settings: &SimulationSettings,
) -> Result<SimulationReport, SimError> {
    settings.validate()?;
    if motion.duration.is_nan() || motion.duration > MAX_SIMULATED_DURATION {
        return Err(SimError::Motion {
            robot: robot.profile.name.clone(),
            reason: format!(
                "it lasts {} s, more than the {MAX_SIMULATED_DURATION} s a simulation may run (MAX_SIMULATED_DURATION)",
                motion.duration
            ),
        });
    }
    let q0 = initial_configuration(robot, motion)?;
    let mut engine: Box<dyn Engine> = match settings.engine {
        EngineKind::Rapier => crate::rapier::boxed(robot, scene, &q0, settings)?,
        #[cfg(feature = "mujoco")]
        EngineKind::Mujoco => crate::mujoco::boxed(robot, scene, &q0, settings)?,
    };
    run(engine.as_mut(), robot, scene, motion, settings, &q0)
}

/// Per-joint statistics.
#[derive(Clone, Debug, Default)]
struct JointStats {
    sum_sq: f64,
    max_err: f64,
    peak: f64,
    peak_time: f64,
}

fn run(
    engine: &mut dyn Engine,
    robot: &Robot,
    scene: &Scene,
    motion: &Motion,
    settings: &SimulationSettings,
    q0: &DVector<f64>,
) -> Result<SimulationReport, SimError> {
    let start_wall = Instant::now();
    let model = &robot.model;
    let nj = model.joints.len();
    let bad = |reason: String| SimError::Motion {
        robot: robot.profile.name.clone(),
        reason,
    };

    // Reference: spline joints into model order; the rest hold q0.
    let traj = &motion.trajectory;
    let mut map = Vec::with_capacity(traj.joint_names.len());
    for name in &traj.joint_names {
        let j = model
            .joint_id(name)
            .ok_or_else(|| bad(format!("trajectory names unknown joint {name:?}")))?;
        map.push(j);
    }
    let mut spline_q = vec![0.0; traj.joint_count()];
    let mut spline_v = vec![0.0; traj.joint_count()];
    let mut reference: Vec<f64> = (0..nj).map(|j| q0[model.q_index(JointId(j))]).collect();
    let mut reference_velocity = vec![0.0; nj];

    // Self-positioning starts with the first arm support (thesis §4.6).
    let release_time = motion
        .contact_phases
        .iter()
        .filter(|p| is_arm_contact(robot, &p.contact))
        .map(|p| p.start)
        .fold(f64::INFINITY, f64::min);

    // A self-positioning joint is released only while a contact below it (its foot) is a
    // planned support: a foot the plan lifts is positioned again (its ankle would otherwise
    // dangle, and the swing would start from wherever the free ankle drifted).
    let laws = ControllerLaws::new(robot, settings)?;
    let below: Vec<Vec<[f64; 2]>> = (0..nj)
        .map(|j| {
            motion
                .contact_phases
                .iter()
                .filter(|p| {
                    robot.contact_id(&p.contact).is_some_and(|c| {
                        let body = model.frame(robot.contact(c).frame).body;
                        model.support(body).contains(&JointId(j))
                    })
                })
                .map(|p| [p.start, p.end])
                .collect()
        })
        .collect();
    let mut released = vec![false; nj];

    let mut pushes = Vec::new();
    for p in &settings.pushes {
        let f = model
            .frame_id(&p.link)
            .ok_or_else(|| SimError::Settings(format!("push on unknown link {:?}", p.link)))?;
        pushes.push((model.frame(f).body, Vec3::from(p.force), p.start, p.start + p.duration));
    }

    let modes: Vec<JointMode> = (0..nj).map(|j| laws.mode(JointId(j))).collect();
    let mut controller = Controller::new(model, laws);
    let namer = ContactNamer::new(robot, scene);
    // Per robot contact point, the one its support counts as (a toe's is its sole).
    let sole: Vec<usize> = (0..robot.contacts.len())
        .map(|k| crate::contact_log::sole_of(robot, k).unwrap_or(k))
        .collect();
    // Per robot contact point (a toe's phases are its sole's): its planned support intervals.
    let mut supports: Vec<Vec<[f64; 2]>> = vec![Vec::new(); robot.contacts.len()];
    for p in &motion.contact_phases {
        if let Some(k) = robot.contacts.iter().position(|c| c.name == p.contact) {
            supports[sole[k]].push([p.start, p.end]);
        }
    }
    let mut log = ContactLog::new(settings.contact_gap);

    let dt = engine.timestep();
    // The reference runs on the plan's clock, which waits for late landings.
    let mut clock = PlanClock::new(&supports, dt, settings.landing_wait);
    let total = motion.duration + settings.settle_time + clock.max_delay();
    if total > MAX_SIMULATED_TIME {
        return Err(bad(format!(
            "{total:.0} s of motion, landing waits and settling is more than the simulator's {MAX_SIMULATED_TIME:.0} s"
        )));
    }
    // Bounds the loop: the motion with every wait run out, then the settling.
    let max_steps = (total / dt).round() as u64;
    let settle_steps = (settings.settle_time / dt).round() as u64;
    let mut motion_end: Option<u64> = None;
    let mut touching = vec![false; robot.contacts.len()];
    let mut support_force = vec![0.0; robot.contacts.len()];
    let plot_every = ((1.0 / settings.plot_rate_hz) / dt).round().max(1.0) as u64;

    let mut q = q0.clone();
    let mut q_planned = q0.clone();
    let mut plan_data = mcplan_model::Data::new(model);
    let mut qd = vec![0.0; nj];
    let mut commands = vec![JointCommand::default(); nj];
    let mut contacts: Vec<EngineContact> = Vec::new();
    let mut points: Vec<(BodyId, Vec3)> = Vec::new();
    let mut support_points: Vec<(BodyId, Vec3)> = Vec::new();
    let mut held: Vec<HeldSupport> = Vec::new();
    let mut seeking: Vec<SeekSupport> = Vec::new();
    let seek = settings.contact_seeking_speed > 0.0;
    let feedback = settings.com_feedback_time > 0.0;
    let mut planned_com = Vec3::zeros();
    let mut named: Vec<(usize, &str)> = Vec::new();
    let mut seen: Vec<(usize, &str)> = Vec::new();
    let mut stats = vec![JointStats::default(); nj];
    let mut series = TimeSeries::default();
    let mut configurations = Vec::new();
    let mut contact_forces = crate::report::ContactForces {
        names: namer.names().to_vec(),
        samples: Vec::new(),
    };
    let mut fell: Option<Fall> = None;
    let mut tracked_steps = 0u64;
    let ground = scene.ground.height;

    for k in 0..max_steps {
        let t = k as f64 * dt;
        let plan_time = clock.time();
        if plan_time >= motion.duration - 0.5 * dt && motion_end.is_none() {
            motion_end = Some(k);
        }
        if motion_end.is_some_and(|end| k >= end + settle_steps) {
            break;
        }
        engine.read_state(&mut q, &mut qd);
        let tr = plan_time.min(motion.duration);
        traj.position_at(tr, &mut spline_q);
        if motion_end.is_none() {
            traj.velocity_at(tr, &mut spline_v);
        } else {
            spline_v.fill(0.0);
        }
        for (i, j) in map.iter().enumerate() {
            reference[j.0] = spline_q[i];
            reference_velocity[j.0] = spline_v[i];
        }
        contact_points(&contacts, &mut points);
        // The contacts that share the weight in the feed-forward: all detected ones, or only
        // those the plan has as supports now (a hand still touching where the plan lifts it,
        // or landing early, is not made to carry the robot).
        support_points.clear();
        for (&(k, _), p) in named.iter().zip(&points) {
            let planned = supports
                .get(k)
                .is_some_and(|phases| supported_at(phases, tr, motion.duration));
            if planned || settings.gravity_compensation != GravityCompensation::PlannedContacts {
                support_points.push(*p);
            }
        }
        if support_points.is_empty() {
            // Touching only where the plan has no support: those carry it, as they must.
            support_points.extend_from_slice(&points);
        }
        // The CoM feedback needs the planned supports and CoM at every tick; the plot needs
        // the planned CoM at its own rate.
        let planned = motion.base_at(tr);
        let plot_tick = k % plot_every == 0;
        if feedback {
            held.clear();
            for (c, phases) in robot.contacts.iter().zip(&supports) {
                if supported_at(phases, tr, motion.duration) {
                    held.push(HeldSupport {
                        frame: c.frame,
                        surface: c.kind != mcplan_robot::ContactKind::Point,
                    });
                }
            }
        }
        if feedback || plot_tick {
            // The planned configuration's CoM: base from the plan, joints from the spline.
            let quat = mcplan_model::math::quat_from_xyzw(planned.quaternion_xyzw, 1e-3)
                .unwrap_or_else(nalgebra::UnitQuaternion::identity);
            let pose = mcplan_model::math::iso_from_quat(Vec3::from(planned.position), &quat);
            mcplan_model::configuration::set_base_pose(model, &mut q_planned, &pose);
            for (j, r) in reference.iter().enumerate() {
                q_planned[model.q_index(JointId(j))] = *r;
            }
            planned_com = mcplan_model::forward_kinematics(model, &mut plan_data, &q_planned)
                .map(|k| k.com())
                .map_err(|e| bad(e.to_string()))?;
        }
        for (j, r) in released.iter_mut().enumerate() {
            // The planned supports run on while the last posture is held.
            *r = tr >= release_time && below[j].iter().any(|p| p[0] <= tr && tr <= p[1]);
        }
        if seek {
            // Supports are on horizontal tops (ground, box tops): the inward normal is −z.
            seeking.clear();
            for (k, phases) in supports.iter().enumerate() {
                if supported_at(phases, tr, motion.duration) {
                    seeking.push(SeekSupport {
                        frame: robot.contacts[k].frame,
                        normal: Vec3::z(),
                        touching: touching[k],
                        force: support_force[k],
                        point: robot.contacts[k].kind == mcplan_robot::ContactKind::Point,
                    });
                }
            }
        }
        let input = ControlInput {
            q: &q,
            joint_velocity: &qd,
            reference: &reference,
            reference_velocity: &reference_velocity,
            released: &released,
            contacts: &support_points,
            planned_com: &planned_com,
            supports: &held,
            seeking: &seeking,
            dt,
        };
        let com = controller.command(model, &input, &mut commands)?;

        // Statistics of this state.
        if fell.is_none() {
            tracked_steps += 1;
            for j in 0..nj {
                let theta = q[model.q_index(JointId(j))];
                let e = (reference[j] - theta).abs();
                let s = &mut stats[j];
                s.sum_sq += e * e;
                s.max_err = s.max_err.max(e);
                let tau = commands[j].torque_at(theta, qd[j]).abs();
                if tau > s.peak {
                    s.peak = tau;
                    s.peak_time = t;
                }
            }
        }
        let base_height = q[2] - ground;
        let tilt = tilt_from(&q, &planned.quaternion_xyzw);
        let drop = planned.position[2] - q[2];
        if plot_tick {
            configurations.push(q.as_slice().to_vec());
            // The forces of the last step, on the contacts named after it.
            let mut forces = vec![0.0; contact_forces.names.len()];
            for (&(c, _), e) in named.iter().zip(&contacts) {
                forces[c] += e.normal_force;
            }
            contact_forces.samples.push(forces);
            series.time.push(t);
            series.base_height.push(base_height);
            series.com_margin.push(com_margin(&points, &com));
            series.base_tilt_error.push(tilt);
            series
                .base_position_error
                .push((Vec3::new(q[0], q[1], q[2]) - Vec3::from(planned.position)).norm());
            series.com_error.push((planned_com - com).xy().norm());
            series.planned_com_margin.push(com_margin(&points, &planned_com));
        }
        if fell.is_none() && (drop > settings.fall_drop || tilt > settings.fall_tilt) {
            let reason = if drop > settings.fall_drop { "base drop" } else { "tilt" };
            fell = Some(Fall {
                time: t,
                base_height,
                planned_base_height: planned.position[2] - ground,
                tilt,
                reason: reason.into(),
            });
        }
        if let Some(f) = &fell
            && t > f.time + AFTER_FALL
        {
            break;
        }

        engine.set_commands(&commands);
        for (body, force, from, to) in &pushes {
            if t >= *from && t < *to {
                engine.apply_force(*body, *force);
            }
        }
        engine.step()?;
        contacts.clear();
        engine.contacts(&mut contacts);
        // Each engine contact's (contact point, surface), once: for the log now and the
        // feed-forward's support choice at the next tick.
        named.clear();
        named.extend(contacts.iter().map(|c| namer.name(&engine.body_pose(c.body), c)));
        if !named.is_empty() {
            let te = engine.time();
            seen.clear();
            seen.extend_from_slice(&named);
            seen.sort_unstable();
            seen.dedup();
            for &(c, surface) in &seen {
                log.touch(namer.contact_name(c), surface, te, dt);
            }
        }
        // Per support (a toe's is its sole's; named contacts past the contact points are
        // links): touching, and the normal force on it, for the clock now and the seeking at
        // the next tick.
        touching.fill(false);
        support_force.fill(0.0);
        for (&(c, _), e) in named.iter().zip(&contacts) {
            if let Some(&k) = sole.get(c) {
                touching[k] = true;
                support_force[k] += e.normal_force;
            }
        }
        clock.advance(engine.time(), |k| touching[k]);
    }

    engine.read_state(&mut q, &mut qd);
    let simulated_time = engine.time();
    let records = log.records();
    // The planned phases on the simulation's clock; those planned to the end of the motion
    // go on while its last posture is held.
    let mut planned = motion.contact_phases.clone();
    for p in &mut planned {
        let to_end = p.end >= motion.duration - 1e-9;
        p.start = clock.time_left(p.start);
        p.end = if to_end {
            clock.time_reached(motion.duration) + settings.settle_time
        } else {
            clock.time_reached(p.end)
        };
        // A planned toe pivot is support by the sole.
        if let Some(k) = robot.contacts.iter().position(|c| c.name == p.contact)
            && let Some(sole) = crate::contact_log::sole_of(robot, k)
        {
            p.contact = robot.contacts[sole].name.clone();
        }
    }
    let landing_waits = clock.waits(simulated_time, |k| robot.contacts[k].name.clone());
    let losses = contact_losses(&records, &planned, simulated_time, settings.contact_loss_time);
    let unplanned = unplanned_contacts(&records, &planned, settings.contact_loss_time);
    let (success, outcome) = judge(scene, &q, &contacts, &fell);

    let n = tracked_steps.max(1) as f64;
    let tracking: Vec<JointTracking> = stats
        .iter()
        .enumerate()
        .map(|(j, s)| JointTracking {
            joint: model.joints[j].name.clone(),
            mode: match modes[j] {
                JointMode::Pid => "pid".into(),
                JointMode::Impedance => "impedance".into(),
            },
            rms: (s.sum_sq / n).sqrt(),
            max: s.max_err,
        })
        .collect();
    let peak_torques = stats
        .iter()
        .enumerate()
        .map(|(j, s)| JointTorque {
            joint: model.joints[j].name.clone(),
            peak: s.peak,
            time: s.peak_time,
            effort_limit: Some(model.joints[j].effort_limit).filter(|e| e.is_finite()),
        })
        .collect();
    let wall_time = start_wall.elapsed().as_secs_f64();
    Ok(SimulationReport {
        engine: engine.name().into(),
        robot: robot.profile.name.clone(),
        settings: settings.clone(),
        motion_duration: motion.duration,
        simulated_time,
        success,
        outcome,
        self_positioning_from: Some(clock.time_reached(release_time))
            .filter(|t| settings.self_positioning && *t <= simulated_time && !robot.self_positioning_joints.is_empty()),
        fell,
        final_base_position: [q[0], q[1], q[2]],
        contacts: records,
        contact_losses: losses,
        landing_waits,
        unplanned_contacts: unplanned,
        planned_phases: planned,
        tracking_rms_max: tracking.iter().map(|t| t.rms).fold(0.0, f64::max),
        tracking_max: tracking.iter().map(|t| t.max).fold(0.0, f64::max),
        tracking,
        peak_torques,
        real_time_factor: simulated_time / wall_time.max(1e-9),
        wall_time,
        series,
        configurations,
        contact_forces,
    })
}

/// Whether a contact point belongs to an arm chain (a hand or elbow support).
fn is_arm_contact(robot: &Robot, contact: &str) -> bool {
    robot
        .contact_id(contact)
        .and_then(|c| robot.chain_of(c))
        .is_some_and(|chain| chain.name.contains("arm"))
}

/// Angle between the z axes of the base in `q` and of the planned base `planned` ([x, y, z, w]).
fn tilt_from(q: &DVector<f64>, planned: &[f64; 4]) -> f64 {
    let z_axis = |x: f64, y: f64, z: f64, w: f64| {
        Vec3::new(
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        )
    };
    let a = z_axis(q[3], q[4], q[5], q[6]);
    let b = z_axis(planned[0], planned[1], planned[2], planned[3]);
    (a.dot(&b) / (a.norm() * b.norm())).clamp(-1.0, 1.0).acos()
}

/// Signed margin of the CoM xy in the hull of the contact points, if they span an area.
fn com_margin(points: &[(BodyId, Vec3)], com: &Vec3) -> Option<f64> {
    if points.len() < 3 {
        return None;
    }
    let xy: Vec<Vector2<f64>> = points.iter().map(|(_, p)| Vector2::new(p.x, p.y)).collect();
    let polygon = SupportPolygon::from_points(&xy);
    if polygon.is_degenerate() {
        return None;
    }
    Some(polygon.signed_margin(&Vector2::new(com.x, com.y)))
}

/// Success: not fallen, and at the end touching only obstacles (no ground) with the base
/// above the highest obstacle top touched.
fn judge(scene: &Scene, q: &DVector<f64>, contacts: &[EngineContact], fell: &Option<Fall>) -> (bool, String) {
    if let Some(f) = fell {
        return (false, format!("fell at {:.2} s ({})", f.time, f.reason));
    }
    if scene.obstacles.is_empty() {
        return (false, "stood to the end (no obstacle to climb)".into());
    }
    if contacts.iter().any(|c| c.solid == 0) {
        return (false, "did not fall, but still touches the ground at the end".into());
    }
    let top = contacts
        .iter()
        .filter(|c| c.solid > 0)
        .map(|c| scene.obstacles[c.solid - 1].top_height())
        .reduce(f64::max);
    let Some(top) = top else {
        return (false, "no contact at the end".into());
    };
    if q[2] <= top {
        return (
            false,
            format!(
                "on the obstacle but the base ({:.3} m) is not above its top ({top:.3} m)",
                q[2]
            ),
        );
    }
    (
        true,
        "supported by the obstacle alone at the end, base above its top".into(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilt_is_the_angle_between_base_z_axes() {
        let (s, c) = (0.3f64.sin(), 0.3f64.cos()); // half of 0.6 rad about y
        let q = DVector::from_vec(vec![0.0, 0.0, 0.5, 0.0, s, 0.0, c]);
        assert!((tilt_from(&q, &[0.0, 0.0, 0.0, 1.0]) - 0.6).abs() < 1e-12);
        assert!(tilt_from(&q, &[0.0, s, 0.0, c]).abs() < 1e-6);
        // Yaw does not tilt.
        let yaw = [0.0, 0.0, 0.5f64.sin(), 0.5f64.cos()];
        assert!(tilt_from(&DVector::from_vec(vec![0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0]), &yaw).abs() < 1e-6);
    }
}
