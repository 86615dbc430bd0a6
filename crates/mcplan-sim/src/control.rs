//! The joint controllers of thesis §4.6 at the control rate: a PID on most joints, the
//! impedance law of eq. 4.31 on torso yaw and roll, knees and elbows (Table 4.5), ankles that
//! self-position (θd = θ, eq. 4.32) once the arms are in contact while their foot is a
//! planned support (returning to the plan over `RETURN_TIME`, 1 s, after), and the gravity
//! feed-forward of DESIGN.md §7 on top (a released ankle's foot counted by its whole sole).

use mcplan_model::math::Vec3;
use mcplan_model::{BodyId, Data, JointId, Model, forward_kinematics};
use mcplan_robot::Robot;
use nalgebra::DVector;

use crate::com_feedback::{ComFeedback, HeldSupport};
use crate::contact_seeking::{ContactSeeking, SeekSupport};
use crate::engine::JointCommand;
use crate::gravity::{GravityWorkspace, gravity_torques};
use crate::{GravityCompensation, SimError, SimulationSettings};

/// How a joint is controlled.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointMode {
    /// PID on position, `τ = Kp e + Kd ė + Ki ∫e`.
    Pid,
    /// Impedance, eq. 4.31: `τ = K(θ′ − θ) + D(θ̇′ − θ̇)`.
    Impedance,
}

/// One joint's constant control law.
#[derive(Clone, Copy, Debug)]
struct JointLaw {
    mode: JointMode,
    stiffness: f64,
    damping: f64,
    integral_gain: f64,
    /// Whether this joint self-positions once released (ankles).
    self_positioning: bool,
}

/// The constant part of the controllers: one law per model joint.
#[derive(Clone, Debug)]
pub struct ControllerLaws {
    laws: Vec<JointLaw>,
    integral_limit: f64,
    gravity: GravityCompensation,
    /// Time constant of the CoM feedback (s; 0: off).
    com_feedback_time: f64,
    /// Speed of the contact seeking (m/s; 0: off).
    contact_seeking_speed: f64,
    /// Gain of its load holding (m/(N·s); 0: off).
    load_holding_gain: f64,
    /// Per body: its sole (a surface contact's frame and polygon) and the most distal
    /// self-positioning joint above it (the ankle), if it has both.
    soles: Vec<Option<Sole>>,
}

/// A foot's sole below a self-positioning ankle.
#[derive(Clone, Debug)]
struct Sole {
    ankle: JointId,
    frame: mcplan_model::FrameId,
    vertices: Vec<Vec3>,
}

/// Time over which a self-positioned joint's reference returns to the plan once its release
/// ends (s): the joint has drifted from the plan meanwhile, and a step in the PID's target
/// would kick the foot.
pub const RETURN_TIME: f64 = 1.0;

/// Torso joints under impedance by their profile names: yaw and roll (thesis Table 4.5).
const TORSO: [&str; 2] = ["WaistYaw", "WaistLat"];

impl ControllerLaws {
    /// The laws for `robot`: its profile's impedance joints get the torso, knee or elbow
    /// gains of Table 4.5 by name (`Waist*`, `*Knee*`, `*Elb*`), every other joint the PID.
    pub fn new(robot: &Robot, settings: &SimulationSettings) -> Result<Self, SimError> {
        let model = &robot.model;
        let g = &settings.gains;
        let mut laws: Vec<JointLaw> = model
            .joints
            .iter()
            .map(|_| JointLaw {
                mode: JointMode::Pid,
                stiffness: g.pid.kp,
                damping: g.pid.kd,
                integral_gain: g.pid.ki,
                self_positioning: false,
            })
            .collect();
        for &j in &robot.impedance_joints {
            let name = &model.joint(j).name;
            let gains = if TORSO.contains(&name.as_str()) || name.starts_with("Waist") {
                g.torso
            } else if name.contains("Knee") {
                g.knees
            } else if name.contains("Elb") {
                g.elbows
            } else {
                return Err(SimError::Settings(format!(
                    "impedance joint {name:?} is not a torso, knee or elbow joint (no gains in Table 4.5)"
                )));
            };
            laws[j.0] = JointLaw {
                mode: JointMode::Impedance,
                stiffness: gains.stiffness,
                damping: gains.damping,
                integral_gain: 0.0,
                self_positioning: false,
            };
        }
        if settings.self_positioning {
            for &j in &robot.self_positioning_joints {
                laws[j.0].self_positioning = true;
            }
        }
        let mut soles: Vec<Option<Sole>> = vec![None; model.bodies.len()];
        for c in &robot.contacts {
            if c.kind == mcplan_robot::ContactKind::Point || c.vertices.is_empty() {
                continue;
            }
            let body = model.frame(c.frame).body;
            let ankle = model.support(body).iter().rev().find(|j| laws[j.0].self_positioning);
            if let Some(&ankle) = ankle {
                soles[body.0] = Some(Sole {
                    ankle,
                    frame: c.frame,
                    vertices: c.vertices.clone(),
                });
            }
        }
        Ok(Self {
            laws,
            integral_limit: g.integral_limit,
            gravity: settings.gravity_compensation,
            com_feedback_time: settings.com_feedback_time,
            contact_seeking_speed: settings.contact_seeking_speed,
            load_holding_gain: settings.load_holding_gain,
            soles,
        })
    }

    /// The damping (N·m·s/rad) of joint `j`'s law.
    pub fn damping(&self, j: JointId) -> f64 {
        self.laws[j.0].damping
    }

    /// The mode of joint `j`.
    pub fn mode(&self, j: JointId) -> JointMode {
        self.laws[j.0].mode
    }
}

/// The mutable controller state: integrators and buffers. The constant laws it runs are a
/// [`ControllerLaws`], passed in at each tick.
#[derive(Clone, Debug)]
pub struct Controller {
    integral: Vec<f64>,
    data: Data,
    gravity_ws: GravityWorkspace,
    feed_forward: Vec<f64>,
    /// The contacts the feed-forward shares the weight among.
    shared_contacts: Vec<(BodyId, Vec3)>,
    /// Per joint: the position it held when its release ended, and how far (0–1) its
    /// reference has returned from there to the plan.
    returning: Vec<(f64, f64)>,
    /// The CoM feedback, when on.
    com_feedback: Option<ComFeedback>,
    /// The contact seeking, when on.
    contact_seeking: Option<ContactSeeking>,
    /// The outer loops' offsets of the joint references, summed (rad).
    offsets: Vec<f64>,
    passive: Vec<bool>,
}

/// What the controller sees at one tick.
pub struct ControlInput<'a> {
    /// Measured configuration.
    pub q: &'a DVector<f64>,
    /// Measured joint velocities.
    pub joint_velocity: &'a [f64],
    /// Reference joint positions.
    pub reference: &'a [f64],
    /// Reference joint velocities.
    pub reference_velocity: &'a [f64],
    /// Per joint: whether it is released (θd = θ); only self-positioning joints heed it.
    pub released: &'a [bool],
    /// Contacts the engine detected at the last step (body, world point).
    pub contacts: &'a [(BodyId, Vec3)],
    /// The planned CoM now (for the CoM feedback).
    pub planned_com: &'a Vec3,
    /// The planned supports now (for the CoM feedback).
    pub supports: &'a [HeldSupport],
    /// The planned supports now and whether they touch (for the contact seeking).
    pub seeking: &'a [SeekSupport],
    /// Control period (s).
    pub dt: f64,
}

impl Controller {
    /// A controller at rest (zero integrators) for `laws`.
    pub fn new(model: &Model, laws: &ControllerLaws) -> Self {
        let com_feedback = (laws.com_feedback_time > 0.0)
            .then(|| ComFeedback::new(laws.com_feedback_time, model.nv(), model.joints.len()));
        let contact_seeking = (laws.contact_seeking_speed > 0.0).then(|| {
            ContactSeeking::new(
                laws.contact_seeking_speed,
                laws.load_holding_gain,
                model.nv(),
                model.joints.len(),
            )
        });
        Self {
            contact_seeking,
            offsets: vec![0.0; model.joints.len()],
            integral: vec![0.0; laws.laws.len()],
            data: Data::new(model),
            gravity_ws: GravityWorkspace::new(model.nv()),
            feed_forward: vec![0.0; model.nv()],
            shared_contacts: Vec::new(),
            returning: vec![(0.0, 1.0); model.joints.len()],
            com_feedback,
            passive: vec![false; model.joints.len()],
        }
    }

    /// Computes the actuator commands of one tick under `laws` (those the controller was made
    /// for) into `out` (one per joint) and returns the CoM of the measured state.
    pub fn command(
        &mut self,
        model: &Model,
        laws: &ControllerLaws,
        input: &ControlInput<'_>,
        out: &mut [JointCommand],
    ) -> Result<Vec3, SimError> {
        let kin = forward_kinematics(model, &mut self.data, input.q).map_err(|e| SimError::Motion {
            robot: model.name.clone(),
            reason: e.to_string(),
        })?;
        let com = kin.com();
        match laws.gravity {
            GravityCompensation::Off => self.feed_forward.fill(0.0),
            GravityCompensation::IgnoreContacts => {
                gravity_torques(&kin, &[], &mut self.gravity_ws, &mut self.feed_forward)
            }
            GravityCompensation::ContactAware | GravityCompensation::PlannedContacts => {
                shared_contacts(
                    &kin,
                    &laws.soles,
                    input.released,
                    input.contacts,
                    &mut self.shared_contacts,
                );
                gravity_torques(
                    &kin,
                    &self.shared_contacts,
                    &mut self.gravity_ws,
                    &mut self.feed_forward,
                );
            }
        }
        for (j, law) in laws.laws.iter().enumerate() {
            self.passive[j] = law.self_positioning && input.released[j];
        }
        self.offsets.fill(0.0);
        if let Some(feedback) = &mut self.com_feedback {
            feedback.update(&kin, input.planned_com, input.supports, &self.passive, input.dt);
            self.offsets
                .iter_mut()
                .zip(feedback.offset())
                .for_each(|(o, f)| *o += f);
        }
        if let Some(seeking) = &mut self.contact_seeking {
            seeking.update(&kin, input.seeking, &self.passive, input.dt);
            self.offsets.iter_mut().zip(seeking.offset()).for_each(|(o, f)| *o += f);
        }
        let base_nv = model.base_nv();
        let base_nq = model.base_nq();
        for (j, law) in laws.laws.iter().enumerate() {
            let planned = input.reference[j] + self.offsets[j];
            let theta = input.q[base_nq + j];
            let gravity = self.feed_forward[base_nv + j];
            let (target, target_velocity, stiffness, integral) = if law.self_positioning && input.released[j] {
                // Eq. 4.32: the reference follows the joint, so only damping and the
                // gravity feed-forward remain; the foot settles onto the terrain.
                self.integral[j] = 0.0;
                self.returning[j] = (theta, 0.0);
                (theta, 0.0, 0.0, 0.0)
            } else {
                // After a release the reference goes back to the plan over RETURN_TIME
                // (smoothstep from the held position), then follows it.
                let (from, progress) = &mut self.returning[j];
                let (reference, reference_velocity) = if *progress < 1.0 {
                    *progress = (*progress + input.dt / RETURN_TIME).min(1.0);
                    let h = *progress * *progress * (3.0 - 2.0 * *progress);
                    (*from + (planned - *from) * h, h * input.reference_velocity[j])
                } else {
                    (planned, input.reference_velocity[j])
                };
                let e = reference - theta;
                if law.integral_gain > 0.0 {
                    let limit = laws.integral_limit;
                    self.integral[j] = (self.integral[j] + e * input.dt).clamp(-limit, limit);
                }
                (
                    reference,
                    reference_velocity,
                    law.stiffness,
                    law.integral_gain * self.integral[j],
                )
            };
            // τ = K(θ′ − θ) + D(θ̇′ − θ̇) + Ki∫e + g. K(θ′ − θ) − Dθ̇ goes to the engine's
            // actuator (implicit where it can); Dθ̇′, the integral and gravity are explicit.
            let explicit = law.damping * target_velocity + integral + gravity;
            out[j] = JointCommand {
                stiffness,
                damping: law.damping,
                target,
                torque: explicit,
            };
        }
        Ok(com)
    }
}

/// The contacts the feed-forward shares the weight among, into `out`: the detected ones,
/// except that a foot whose ankle is released and which touches anything counts with its
/// whole sole (the polygon's vertices where the foot now is). A released ankle exerts what
/// the share gives it, and the detected points alone would make a positive feedback: a foot
/// rocked onto its toe edge is detected only there, the share puts the foot's load at the
/// toe, the ankle torque that carries it presses the toe down and holds the heel up (the
/// thesis climb: a sole on two points for 57 s). With the sole, the ankle torque is that of
/// a centre of pressure inside the foot, and a rocked foot settles back flat.
fn shared_contacts(
    kin: &mcplan_model::Kinematics<'_>,
    soles: &[Option<Sole>],
    released: &[bool],
    contacts: &[(BodyId, Vec3)],
    out: &mut Vec<(BodyId, Vec3)>,
) {
    out.clear();
    let mut feet: Vec<BodyId> = Vec::new();
    for &(body, p) in contacts {
        match &soles[body.0] {
            Some(sole) if released[sole.ankle.0] => {
                if !feet.contains(&body) {
                    feet.push(body);
                }
            }
            _ => out.push((body, p)),
        }
    }
    for body in feet {
        let Some(sole) = &soles[body.0] else { continue };
        let world_from_sole = kin.world_from_frame(sole.frame);
        out.extend(
            sole.vertices
                .iter()
                .map(|v| (body, (world_from_sole * nalgebra::Point3::from(*v)).coords)),
        );
    }
}
