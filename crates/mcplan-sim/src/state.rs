//! The simulator as an API, in Pinocchio's Model/Data spirit: a constant
//! [`SimulationContext`] (the robot, scene, motion and settings, and what is derived from them
//! once: the controller laws, the reference's joint map, the support schedule, the contact
//! names) and a mutable [`SimulationState`] (the engine, the controller's integrators, the
//! plan clock, what was last measured), advanced one control tick at a time.
//!
//! A tick is two halves: [`SimulationState::control`] measures the state, evaluates the
//! reference on the plan's clock and computes the actuator commands, moving nothing; the
//! [`Commanded`] it returns shows all of that and, with [`Commanded::step`], sends the commands,
//! steps the engine, senses the contacts and advances the plan clock. A driver that does not
//! look in between calls [`SimulationState::tick`].

use mcplan_model::BodyId;
use mcplan_model::math::{Vec3, quat_from_xyzw};
use mcplan_robot::{ContactKind, Robot};
use mcplan_scene::Scene;
use mcplan_trajectory::Motion;
use nalgebra::{DVector, UnitQuaternion};

use crate::com_feedback::HeldSupport;
use crate::contact_log::ContactNamer;
use crate::contact_seeking::SeekSupport;
use crate::control::{ControlInput, Controller, ControllerLaws};
use crate::engine::{Engine, JointCommand};
use crate::plan_clock::PlanClock;
use crate::reference::{MotionReference, PlannedCom, Reference};
use crate::schedule::SupportSchedule;
use crate::sensed::SensedContacts;
use crate::{EngineKind, GravityCompensation, SimError, SimulationSettings};

/// Longest run accepted (s): an hour of a quasi-static plan at 0.05 rad/s is far beyond any
/// climb, and a bound keeps a corrupt duration from looping for days.
pub const MAX_SIMULATED_TIME: f64 = 3600.0;

/// What a run needs that does not change while it runs.
pub struct SimulationContext<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The scene.
    pub scene: &'a Scene,
    /// The motion executed.
    pub motion: &'a Motion,
    /// The settings.
    pub settings: &'a SimulationSettings,
    q0: DVector<f64>,
    dt: f64,
    laws: ControllerLaws,
    reference: MotionReference,
    pub(crate) schedule: SupportSchedule,
    pub(crate) namer: ContactNamer,
    pushes: Vec<PushOn>,
    /// Bounds the run: the motion with every landing wait run out, then the settling.
    max_steps: u64,
    settle_steps: u64,
}

/// A push of the settings on its body, over `[start, end)` (s).
struct PushOn {
    body: BodyId,
    force: Vec3,
    start: f64,
    end: f64,
}

impl<'a> SimulationContext<'a> {
    /// The context of running `motion` for `robot` in `scene` with `settings`; an error on
    /// bad settings, a motion that does not fit the robot, or one too long to simulate.
    pub fn new(
        robot: &'a Robot,
        scene: &'a Scene,
        motion: &'a Motion,
        settings: &'a SimulationSettings,
    ) -> Result<Self, SimError> {
        settings.validate()?;
        let model = &robot.model;
        let q0 = crate::run::initial_configuration(robot, motion)?;
        let reference = MotionReference::new(robot, motion)?;
        let laws = ControllerLaws::new(robot, settings)?;
        let pushes = settings
            .pushes
            .iter()
            .map(|p| {
                let f = model
                    .frame_id(&p.link)
                    .ok_or_else(|| SimError::Settings(format!("push on unknown link {:?}", p.link)))?;
                Ok(PushOn {
                    body: model.frame(f).body,
                    force: Vec3::from(p.force),
                    start: p.start,
                    end: p.start + p.duration,
                })
            })
            .collect::<Result<_, SimError>>()?;
        let schedule = SupportSchedule::new(robot, motion);
        let dt = settings.timestep();
        let total = motion.duration + settings.settle_time + schedule.clock(dt, settings.landing_wait).max_delay();
        if total.is_nan() || total > MAX_SIMULATED_TIME {
            return Err(SimError::Motion {
                robot: robot.profile.name.clone(),
                reason: format!(
                    "{total:.0} s of motion, landing waits and settling is more than the simulator's {MAX_SIMULATED_TIME:.0} s"
                ),
            });
        }
        Ok(Self {
            robot,
            scene,
            motion,
            settings,
            q0,
            dt,
            laws,
            reference,
            schedule,
            namer: ContactNamer::new(robot, scene),
            pushes,
            max_steps: (total / dt).round() as u64,
            settle_steps: (settings.settle_time / dt).round() as u64,
        })
    }

    /// The control and integration step (s).
    pub fn timestep(&self) -> f64 {
        self.dt
    }

    /// The configuration the run starts at (the motion's initial one).
    pub fn initial_configuration(&self) -> &DVector<f64> {
        &self.q0
    }

    /// The controllers' constant laws.
    pub fn laws(&self) -> &ControllerLaws {
        &self.laws
    }
}

/// What changes while a run runs: the engine, the controller, the plan clock, and what was
/// measured and commanded at the last tick.
pub struct SimulationState {
    engine: Box<dyn Engine>,
    controller: Controller,
    clock: PlanClock,
    /// Ticks run (engine steps taken).
    ticks: u64,
    /// The tick at which the plan's clock reached the end of the motion.
    motion_end: Option<u64>,
    /// Measured configuration and joint velocities.
    q: DVector<f64>,
    qd: Vec<f64>,
    reference: Reference,
    /// The reference's time (s): the plan clock's, held at the end of the motion.
    plan_time: f64,
    /// Per robot contact point: whether the plan has it as a support now.
    planned: Vec<bool>,
    /// Per joint: released (θd = θ, eq. 4.32).
    released: Vec<bool>,
    commands: Vec<JointCommand>,
    /// CoM of the measured state.
    com: Vec3,
    /// Angle between the measured and the planned base's z axes (rad).
    base_tilt: f64,
    /// The planned CoM, for the CoM feedback (when on).
    planned_com: Option<(PlannedCom, Vec3)>,
    /// The contact points the feed-forward shares the weight among.
    support_points: Vec<(BodyId, Vec3)>,
    held: Vec<HeldSupport>,
    seeking: Vec<SeekSupport>,
    /// The contacts after the last step.
    sensed: SensedContacts,
}

impl SimulationState {
    /// The state at the start of `context`'s run: the engine its settings name, built with
    /// the robot at rest in the motion's initial configuration.
    pub fn new(context: &SimulationContext<'_>) -> Result<Self, SimError> {
        let (robot, scene, settings, q0) = (context.robot, context.scene, context.settings, &context.q0);
        let engine: Box<dyn Engine> = match settings.engine {
            EngineKind::Rapier => crate::rapier::boxed(robot, scene, q0, settings)?,
            #[cfg(feature = "mujoco")]
            EngineKind::Mujoco => crate::mujoco::boxed(robot, scene, q0, settings)?,
        };
        if engine.timestep() != context.dt {
            return Err(SimError::Build {
                engine: engine.name(),
                reason: format!("it steps {} s, the settings ask {} s", engine.timestep(), context.dt),
            });
        }
        let model = &robot.model;
        let nj = model.joints.len();
        let settings = context.settings;
        let mut state = Self {
            engine,
            controller: Controller::new(model, &context.laws),
            clock: context.schedule.clock(context.dt, settings.landing_wait),
            ticks: 0,
            motion_end: None,
            q: q0.clone(),
            qd: vec![0.0; nj],
            reference: context.reference.initial(model, context.motion, q0),
            plan_time: 0.0,
            planned: Vec::new(),
            released: vec![false; nj],
            commands: vec![JointCommand::default(); nj],
            com: Vec3::zeros(),
            base_tilt: 0.0,
            planned_com: (settings.com_feedback_time > 0.0).then(|| (PlannedCom::new(model), Vec3::zeros())),
            support_points: Vec::new(),
            held: Vec::new(),
            seeking: Vec::new(),
            sensed: SensedContacts::none(robot.contacts.len()),
        };
        state.note_motion_end(context);
        Ok(state)
    }

    /// Whether the run is over: the motion and the settling after it are done, or the bound
    /// on its length is reached.
    pub fn finished(&self, context: &SimulationContext<'_>) -> bool {
        self.ticks >= context.max_steps
            || self
                .motion_end
                .is_some_and(|end| self.ticks >= end + context.settle_steps)
    }

    /// Measures the state and computes this tick's commands; nothing moves until
    /// [`Commanded::step`]. Once per tick.
    pub fn control<'s>(&'s mut self, context: &'s SimulationContext<'s>) -> Result<Commanded<'s>, SimError> {
        let (robot, motion, settings) = (context.robot, context.motion, context.settings);
        let model = &robot.model;
        self.engine.read_state(&mut self.q, &mut self.qd);
        let t = self.clock.time().min(motion.duration);
        self.plan_time = t;
        context
            .reference
            .evaluate(motion, t, self.motion_end.is_none(), &mut self.reference);
        context.schedule.planned_at(t, &mut self.planned);
        self.choose_support_points(settings.gravity_compensation);
        if self.planned_com.is_some() {
            self.hold_planned_supports(robot)?;
        }
        context.schedule.released_at(t, &mut self.released);
        self.seeking.clear();
        if settings.contact_seeking_speed > 0.0 {
            self.seek_planned_supports(robot);
        }
        let planned_com = self.planned_com.as_ref().map_or_else(Vec3::zeros, |(_, c)| *c);
        let input = ControlInput {
            q: &self.q,
            joint_velocity: &self.qd,
            reference: &self.reference.position,
            reference_velocity: &self.reference.velocity,
            released: &self.released,
            contacts: &self.support_points,
            planned_com: &planned_com,
            supports: &self.held,
            seeking: &self.seeking,
            dt: context.dt,
        };
        self.com = self
            .controller
            .command(model, &context.laws, &input, &mut self.commands)?;
        // q's base quaternion, [x, y, z, w] at 3..7 (DESIGN.md §2); the engine keeps it unit.
        let q = &self.q;
        let measured = quat_from_xyzw([q[3], q[4], q[5], q[6]], 1e-3).ok_or_else(|| SimError::Diverged {
            engine: self.engine.name(),
            time: self.engine.time(),
        })?;
        self.base_tilt = tilt_between(&measured, &self.reference.base_rotation());
        Ok(Commanded { state: self, context })
    }

    /// One whole tick: [`Self::control`], then [`Commanded::step`]. Returns the contacts after
    /// the step.
    pub fn tick<'s>(&'s mut self, context: &'s SimulationContext<'s>) -> Result<&'s SensedContacts, SimError> {
        self.control(context)?.step()
    }

    /// The contacts the feed-forward shares the weight among: all those sensed, or with
    /// `PlannedContacts` only those the plan has as supports now (a hand still touching where
    /// the plan lifts it, or landing early, is not made to carry the robot); touching only
    /// where the plan has no support, those carry it, as they must.
    fn choose_support_points(&mut self, gravity: GravityCompensation) {
        self.support_points.clear();
        for (n, p) in self.sensed.named().iter().zip(self.sensed.points()) {
            let planned = self.planned.get(n.contact).copied().unwrap_or(false);
            if planned || gravity != GravityCompensation::PlannedContacts {
                self.support_points.push(p);
            }
        }
        if self.support_points.is_empty() {
            self.support_points.extend(self.sensed.points());
        }
    }

    /// For the CoM feedback: the planned supports it holds still, and the planned CoM.
    fn hold_planned_supports(&mut self, robot: &Robot) -> Result<(), SimError> {
        self.held.clear();
        for (c, _) in robot.contacts.iter().zip(&self.planned).filter(|(_, p)| **p) {
            self.held.push(HeldSupport {
                frame: c.frame,
                surface: c.kind != ContactKind::Point,
            });
        }
        if let Some((planned_com, value)) = &mut self.planned_com {
            *value = planned_com.com(robot, &self.reference)?;
        }
        Ok(())
    }

    /// For the contact seeking: the planned supports, whether they touch and what they carry.
    /// Supports are on horizontal tops (ground, box tops): the inward normal is −z.
    fn seek_planned_supports(&mut self, robot: &Robot) {
        for (k, c) in robot.contacts.iter().enumerate().filter(|&(k, _)| self.planned[k]) {
            self.seeking.push(SeekSupport {
                frame: c.frame,
                normal: Vec3::z(),
                touching: self.sensed.touching(k),
                force: self.sensed.force(k),
                point: c.kind == ContactKind::Point,
            });
        }
    }

    /// Records the tick at which the plan's clock reaches the end of the motion.
    fn note_motion_end(&mut self, context: &SimulationContext<'_>) {
        if self.motion_end.is_none() && self.clock.time() >= context.motion.duration - 0.5 * context.dt {
            self.motion_end = Some(self.ticks);
        }
    }

    /// Ticks run.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.engine.time()
    }

    /// The engine.
    pub fn engine(&self) -> &dyn Engine {
        self.engine.as_ref()
    }

    /// The configuration now, read from the engine.
    pub fn configuration(&self) -> DVector<f64> {
        let mut q = self.q.clone();
        let mut qd = self.qd.clone();
        self.engine.read_state(&mut q, &mut qd);
        q
    }

    /// The contacts after the last step.
    pub fn sensed(&self) -> &SensedContacts {
        &self.sensed
    }

    /// The plan's clock.
    pub(crate) fn plan_clock(&self) -> &PlanClock {
        &self.clock
    }
}

/// A tick measured and commanded, not yet stepped: what the controllers saw and decided.
pub struct Commanded<'s> {
    state: &'s mut SimulationState,
    context: &'s SimulationContext<'s>,
}

impl<'s> Commanded<'s> {
    /// The tick's index (ticks run before it).
    pub fn tick(&self) -> u64 {
        self.state.ticks
    }

    /// Simulated time of the measured state (s).
    pub fn time(&self) -> f64 {
        self.state.ticks as f64 * self.context.dt
    }

    /// The reference's time on the plan's clock (s).
    pub fn plan_time(&self) -> f64 {
        self.state.plan_time
    }

    /// Measured configuration.
    pub fn q(&self) -> &DVector<f64> {
        &self.state.q
    }

    /// Measured joint velocities.
    pub fn joint_velocity(&self) -> &[f64] {
        &self.state.qd
    }

    /// The reference tracked.
    pub fn reference(&self) -> &Reference {
        &self.state.reference
    }

    /// The actuator commands, one per joint.
    pub fn commands(&self) -> &[JointCommand] {
        &self.state.commands
    }

    /// CoM of the measured state.
    pub fn com(&self) -> Vec3 {
        self.state.com
    }

    /// Angle between the measured and the planned base's z axes (rad).
    pub fn base_tilt(&self) -> f64 {
        self.state.base_tilt
    }

    /// The contacts sensed after the previous step, which the controllers used.
    pub fn sensed(&self) -> &SensedContacts {
        &self.state.sensed
    }

    /// Sends the commands (and the settings' pushes due now), steps the engine, senses the
    /// contacts and advances the plan clock; returns the contacts after the step.
    pub fn step(self) -> Result<&'s SensedContacts, SimError> {
        let t = self.time();
        let (state, context) = (self.state, self.context);
        state.engine.set_commands(&state.commands);
        for p in &context.pushes {
            if t >= p.start && t < p.end {
                state.engine.apply_force(p.body, p.force);
            }
        }
        state.engine.step()?;
        state
            .sensed
            .sense(state.engine.as_ref(), &context.namer, &context.schedule);
        let sensed = &state.sensed;
        state.clock.advance(sensed.time, |k| sensed.touching(k));
        state.ticks += 1;
        state.note_motion_end(context);
        Ok(&state.sensed)
    }
}

/// Angle between the z axes of two base orientations (rad): the tilt, whatever the yaw.
fn tilt_between(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> f64 {
    (a * Vec3::z()).angle(&(b * Vec3::z()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilt_is_the_angle_between_base_z_axes() {
        let q = |xyzw: [f64; 4]| quat_from_xyzw(xyzw, 1e-12).unwrap();
        let (s, c) = (0.3f64.sin(), 0.3f64.cos()); // half of 0.6 rad about y
        let pitched = q([0.0, s, 0.0, c]);
        assert!((tilt_between(&pitched, &UnitQuaternion::identity()) - 0.6).abs() < 1e-12);
        assert!(tilt_between(&pitched, &pitched).abs() < 1e-6);
        // Yaw does not tilt, whichever base is yawed.
        let yaw = q([0.0, 0.0, 0.5f64.sin(), 0.5f64.cos()]);
        assert!(tilt_between(&UnitQuaternion::identity(), &yaw).abs() < 1e-6);
        assert!((tilt_between(&(yaw * pitched), &UnitQuaternion::identity()) - 0.6).abs() < 1e-12);
    }
}
