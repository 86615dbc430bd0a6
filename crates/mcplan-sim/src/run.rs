//! Executing a motion: [`simulate`] runs the tick loop of [`crate::state`] to the end with
//! the recorders beside it (the contact log, the tracking statistics, the fall watch and the
//! plot-rate sampler), then writes the report.

use std::time::Instant;

use mcplan_model::math::Vec3;
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use mcplan_trajectory::Motion;
use nalgebra::DVector;

use crate::contact_log::{ContactLog, contact_losses, unplanned_contacts};
use crate::outcome::{FallWatch, TrackingLog, judge};
use crate::report::{SimulationReport, SimulationTimings};
use crate::sampler::Sampler;
use crate::state::{Commanded, SimulationContext, SimulationState};
use crate::{SimError, SimulationSettings};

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

/// Runs `motion` for `robot` in `scene` with `settings` and reports the outcome, with the
/// run's wall-clock timings beside it (the report depends only on the inputs and settings).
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
) -> Result<(SimulationReport, SimulationTimings), SimError> {
    let context = SimulationContext::new(robot, scene, motion, settings)?;
    let mut state = SimulationState::new(&context)?;
    let start = Instant::now();
    let mut recorders = Recorders::new(&context);
    while !state.finished(&context) {
        let tick = state.control(&context)?;
        recorders.record(&context, &tick)?;
        // Stopped before the step: the report ends at the state it judged.
        if recorders.fall.seen_enough(tick.time()) {
            break;
        }
        let sensed = tick.step()?;
        recorders.contacts.record(sensed, &context.namer, context.timestep());
    }
    let report = recorders.report(&context, &state);
    let timings = SimulationTimings::new(report.simulated_time, start.elapsed().as_secs_f64());
    Ok((report, timings))
}

/// What a run records beside the state.
struct Recorders {
    contacts: ContactLog,
    tracking: TrackingLog,
    fall: FallWatch,
    sampler: Sampler,
}

impl Recorders {
    fn new(context: &SimulationContext<'_>) -> Self {
        let s = context.settings;
        Self {
            contacts: ContactLog::new(s.contact_gap),
            tracking: TrackingLog::new(&context.robot.model),
            fall: FallWatch::new(s.fall_drop, s.fall_tilt, context.scene.ground.height),
            sampler: Sampler::new(context),
        }
    }

    /// Records a commanded tick: its tracking until a fall, the fall watch, the plot sample.
    fn record(&mut self, context: &SimulationContext<'_>, tick: &Commanded<'_>) -> Result<(), SimError> {
        if self.fall.fall().is_none() {
            self.tracking.record(&context.robot.model, tick);
        }
        self.sampler.record(context, tick)?;
        self.fall.check(tick);
        Ok(())
    }

    /// The report of the run that ended in `state`.
    fn report(self, context: &SimulationContext<'_>, state: &SimulationState) -> SimulationReport {
        let (robot, motion, settings) = (context.robot, context.motion, context.settings);
        let q = state.configuration();
        let simulated_time = state.time();
        let records = self.contacts.records();
        let clock = state.plan_clock();
        let planned = context
            .schedule
            .on_simulation_clock(robot, motion, clock, settings.settle_time);
        let landing_waits = clock.waits(simulated_time, |k| robot.contacts[k].name.clone());
        let losses = contact_losses(&records, &planned, simulated_time, settings.contact_loss_time);
        let unplanned = unplanned_contacts(&records, &planned, settings.contact_loss_time);
        let (success, outcome) = judge(context.scene, &q, &state.sensed().contacts, self.fall.fall());
        let (tracking, peak_torques) = self.tracking.finish(&robot.model, context.laws());
        let samples = self.sampler.finish();
        SimulationReport {
            engine: state.engine().name().into(),
            robot: robot.profile.name.clone(),
            settings: settings.clone(),
            motion_duration: motion.duration,
            simulated_time,
            success,
            outcome,
            self_positioning_from: Some(clock.time_reached(context.schedule.release_time())).filter(|t| {
                settings.self_positioning && *t <= simulated_time && !robot.self_positioning_joints.is_empty()
            }),
            fell: self.fall.finish(),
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
            series: samples.series,
            configurations: samples.configurations,
            contact_forces: samples.contact_forces,
        }
    }
}
