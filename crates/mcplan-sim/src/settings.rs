//! Simulation settings: engine, rate, controller gains (thesis §4.6, Table 4.5), the two
//! engineering switches of DESIGN.md §7 (gravity compensation, implicit actuation), fall
//! thresholds and contact-log tolerances. Serializable so a report can say how it was made.

use serde::{Deserialize, Serialize};

use crate::SimError;

/// Which physics engine runs the simulation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EngineKind {
    /// rapier3d-f64 0.36 with multibody (reduced-coordinate) joints, embedded.
    #[default]
    Rapier,
    /// MuJoCo 3.17.0 (cargo feature `mujoco`).
    #[cfg(feature = "mujoco")]
    Mujoco,
}

impl EngineKind {
    /// Parses an engine name (`rapier`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "rapier" => Some(Self::Rapier),
            #[cfg(feature = "mujoco")]
            "mujoco" => Some(Self::Mujoco),
            _ => None,
        }
    }

    /// The engine's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rapier => "rapier",
            #[cfg(feature = "mujoco")]
            Self::Mujoco => "mujoco",
        }
    }
}

/// Gravity feed-forward added to every joint's torque (DESIGN.md §7).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GravityCompensation {
    /// None: the thesis gains alone.
    Off,
    /// The joint torques that hold the current posture against gravity as if the robot hung
    /// from its base (`∂U/∂θ`), ignoring what the contacts carry. Measured in MuJoCo to make
    /// the robot fall; kept to show it.
    IgnoreContacts,
    /// `∂U/∂θ` at the current state less the share of gravity the detected contacts carry
    /// (vertical contact forces balancing the weight and its moment about the CoM).
    ContactAware,
    /// As `ContactAware`, but only contacts the plan has as supports at the time carry a
    /// share: a hand that touches down a little early (joint tracking errors put contacts
    /// 1-3 cm off) is not made to lift the robot before its planned load transfer.
    #[default]
    PlannedContacts,
}

/// The robot's collision shapes in the engine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionGeometry {
    /// The planner's model on every link (COMAN: the upstream capsules, each enclosing its
    /// link's mesh).
    Capsules,
    /// The links beside a contact (tree neighbours of a link that carries a contact point,
    /// carrying none themselves) collide with their collision meshes' convex hulls (the
    /// profile's `exact_collision_urdf`); every other link keeps the planner's shape. The plan
    /// lets exactly those links touch a surface beside a contact, and a capsule encloses its
    /// mesh with room to spare where the mesh ends flat: COMAN's upper-arm capsule reaches
    /// 16 mm below the mesh at the elbow, so with the forearm on the box it lay beside the
    /// planned elbow and took 40–80 N the real arm never would. Contact links keep the
    /// capsules their contact spheres are defined on; the others keep clear in the plan, and
    /// hulls on them too cost 13 % of the run time (their bounding boxes are recomputed over
    /// some 5000 hull vertices per step). Capsules everywhere for a robot without meshes.
    #[default]
    MeshesBesideContacts,
}

/// How the PD part of each controller is integrated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Actuation {
    /// Stiffness and damping inside the engine's implicit integration (rapier: multibody
    /// joint springs and damping on the mass-matrix diagonal, `dt²K + dt·D`).
    #[default]
    Implicit,
    /// Every torque computed from the state at the start of the step and applied as is;
    /// stable only with armature ≥ Kd·dt/2 (DESIGN.md §7).
    Explicit,
}

/// Gains of a joint PID controller (thesis §4.6: Ziegler–Nichols, Kp 200, Kd 20, Ki 3).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PidGains {
    /// Proportional gain (N·m/rad).
    pub kp: f64,
    /// Derivative gain (N·m·s/rad).
    pub kd: f64,
    /// Integral gain (N·m/(rad·s)).
    pub ki: f64,
}

/// Gains of an impedance controller, eq. 4.31: `τ = K(θ′ − θ) + D(θ̇′ − θ̇)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceGains {
    /// Stiffness K (N·m/rad).
    pub stiffness: f64,
    /// Damping D (N·m·s/rad).
    pub damping: f64,
}

/// The controller gains of thesis §4.6 and Table 4.5.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerGains {
    /// PID of every joint not listed below.
    pub pid: PidGains,
    /// Torso yaw and roll (`WaistYaw`, `WaistLat`): 68.41 / 15.5.
    pub torso: ImpedanceGains,
    /// Knees: 61.2 / 12.0.
    pub knees: ImpedanceGains,
    /// Elbows: 62 / 11.45.
    pub elbows: ImpedanceGains,
    /// Limit of the PID integral term's state |∫e dt| (rad·s), against wind-up.
    pub integral_limit: f64,
}

impl Default for ControllerGains {
    fn default() -> Self {
        Self {
            pid: PidGains {
                kp: 200.0,
                kd: 20.0,
                ki: 3.0,
            },
            torso: ImpedanceGains {
                stiffness: 68.41,
                damping: 15.5,
            },
            knees: ImpedanceGains {
                stiffness: 61.2,
                damping: 12.0,
            },
            elbows: ImpedanceGains {
                stiffness: 62.0,
                damping: 11.45,
            },
            integral_limit: 0.5,
        }
    }
}

/// A push: a constant world force on one link over a time window (disturbance tests).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Push {
    /// A model frame (URDF link) on the pushed body, e.g. `DWYTorso`.
    pub link: String,
    /// World force (N), applied at the body's centre of mass.
    pub force: [f64; 3],
    /// Start (s).
    pub start: f64,
    /// Duration (s).
    pub duration: f64,
}

/// Everything [`simulate`](crate::simulate) needs besides the robot, scene and motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationSettings {
    /// The engine.
    pub engine: EngineKind,
    /// Control and integration rate (Hz); the thesis streams references at 1 kHz.
    pub rate_hz: f64,
    /// Time simulated after the motion ends, holding its last posture (s), so the outcome is
    /// judged at rest.
    pub settle_time: f64,
    /// Controller gains.
    pub gains: ControllerGains,
    /// Gravity feed-forward.
    pub gravity_compensation: GravityCompensation,
    /// Implicit or explicit PD.
    pub actuation: Actuation,
    /// The robot's collision shapes.
    pub collision_geometry: CollisionGeometry,
    /// Reflected rotor inertia added to every joint (kg·m²). COMAN's geared motors have
    /// some; with explicit actuation it must be ≥ Kd·dt/2 = 0.01 at Kd 20, 1 kHz.
    pub armature: f64,
    /// Ankles self-position (θd = θ, eq. 4.32) once a hand or elbow support phase of the
    /// motion has begun (thesis §4.6). Off by default: a released ankle holds no moment
    /// beyond its feed-forward, so a foot carries the robot only under its ankle and the
    /// planned sole polygon is not there; measured on the thesis climb at 0.275 m, the left
    /// foot unloads and rolls onto its edge at 53-55 s with 4 cm of planned CoM margin left
    /// and the robot tips 0.2 rad (with the arcs of eq. 4.29 over the box top it falls at
    /// 48.6 s); with the ankles under PID the same plans end on the box at 0.25, 0.275 and
    /// 0.31 m. The thesis released them on the real robot, whose contacts were uncertain.
    pub self_positioning: bool,
    /// Fallen when the base is this much lower than the motion's planned base at the same
    /// time (m). Relative to the plan, so kneeling or crawling onto a box, planned, is not a
    /// fall.
    pub fall_drop: f64,
    /// Fallen when the base z axis is tilted more than this from the planned base's z axis
    /// (rad).
    pub fall_tilt: f64,
    /// A robot point closer than this to a scene solid is in contact (m).
    pub contact_distance: f64,
    /// Contact-log gaps shorter than this are bridged (s): one support that chatters at the
    /// solver's rate is one interval.
    pub contact_gap: f64,
    /// A planned support absent longer than this is a loss; an unplanned contact longer
    /// than this is reported (s).
    pub contact_loss_time: f64,
    /// Rate of the time series kept for the plot (Hz).
    pub plot_rate_hz: f64,
    /// Substeps per step (rapier: `num_solver_iterations`). Rapier rebuilds the dense
    /// multibody mass matrix at every substep (75 % of the run time on COMAN), and 1 kHz is
    /// fine-grained enough already, so one.
    pub substeps: usize,
    /// Constraint-solver (PGS) iterations per substep (rapier: `num_internal_pgs_iterations`).
    pub solver_iterations: usize,
    /// Disturbances.
    pub pushes: Vec<Push>,
    /// Time constant (s) of the CoM feedback through the supports ([`crate::com_feedback`]),
    /// an outer loop beyond the thesis's joint control that offsets the joint references so
    /// the CoM stays over its planned place; 0 turns it off (the thesis controllers alone).
    /// Off by default: at 0.5 s on the thesis climb it holds the CoM within 0.4 mm of the plan
    /// (1 cm without), but the base tilts to do it and the right forearm then lands late (a
    /// support lost for 72 s), and the forearm lost at the second foot's lift is lost still.
    pub com_feedback_time: f64,
    /// Speed (m/s) at which a planned support that is not touching its surface is moved
    /// towards it ([`crate::contact_seeking`]), an outer loop beyond the thesis's joint
    /// control; 0 turns it off (the thesis controllers alone). On by default at 1 cm/s: on
    /// the thesis climb it cuts the time planned supports are lost from 35 / 95 / 167 s to
    /// 4.1 / 5.9 / 12.3 s at 0.25 / 0.275 / 0.31 m (every climb still ends on the box). Not
    /// together with `com_feedback_time`: the two loops fight, and the climb falls.
    pub contact_seeking_speed: f64,
    /// Gain (m/(N·s)) of the contact seeking's load holding
    /// ([`crate::contact_seeking`]): a touching hand, elbow or knee whose force falls below
    /// half its recent load (or below 8 N) is pressed in at this gain times the shortfall,
    /// before it lifts; 0 turns it off, and it acts only with the seeking on. On by default
    /// at 1e-3: on the thesis climb (with the upper arms' capsules then on the box) the
    /// supports were lost for 0.2 / 0 / 2.8 s against 1.9 / 1.3 / 3.6 s without, at
    /// 0.25 / 0.275 / 0.31 m.
    pub load_holding_gain: f64,
    /// Longest the plan's clock waits at a planned landing for the support to touch (s;
    /// [`crate::LandingWait`]), event-based execution beyond the thesis's open-loop timing:
    /// the reference stands while the contact seeking moves the support in, so the plan does
    /// not shift weight onto a hand that is not there yet. 0: the plan's own clock.
    pub landing_wait: f64,
}

impl Default for SimulationSettings {
    fn default() -> Self {
        Self {
            engine: EngineKind::Rapier,
            rate_hz: 1000.0,
            settle_time: 1.0,
            gains: ControllerGains::default(),
            gravity_compensation: GravityCompensation::PlannedContacts,
            actuation: Actuation::Implicit,
            collision_geometry: CollisionGeometry::MeshesBesideContacts,
            armature: 0.01,
            self_positioning: false,
            fall_drop: 0.2,
            fall_tilt: 0.8,
            contact_distance: 0.002,
            contact_gap: 0.01,
            contact_loss_time: 0.05,
            plot_rate_hz: 100.0,
            substeps: 1,
            solver_iterations: 4,
            pushes: Vec::new(),
            com_feedback_time: 0.0,
            contact_seeking_speed: 0.01,
            load_holding_gain: 1e-3,
            landing_wait: 1.0,
        }
    }
}

impl SimulationSettings {
    /// Checks every number is finite and in range.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |what: &str, v: f64| Err(SimError::Settings(format!("{what} = {v} is out of range")));
        let positive = [
            ("rate_hz", self.rate_hz),
            ("fall_tilt", self.fall_tilt),
            ("plot_rate_hz", self.plot_rate_hz),
        ];
        for (what, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(what, v);
            }
        }
        if self.rate_hz < 100.0 {
            return bad("rate_hz (at least 100)", self.rate_hz);
        }
        let g = &self.gains;
        let non_negative = [
            ("settle_time", self.settle_time),
            ("armature", self.armature),
            ("fall_drop", self.fall_drop),
            ("contact_distance", self.contact_distance),
            ("contact_gap", self.contact_gap),
            ("contact_loss_time", self.contact_loss_time),
            ("gains.pid.kp", g.pid.kp),
            ("gains.pid.kd", g.pid.kd),
            ("gains.pid.ki", g.pid.ki),
            ("gains.torso.stiffness", g.torso.stiffness),
            ("gains.torso.damping", g.torso.damping),
            ("gains.knees.stiffness", g.knees.stiffness),
            ("gains.knees.damping", g.knees.damping),
            ("gains.elbows.stiffness", g.elbows.stiffness),
            ("gains.elbows.damping", g.elbows.damping),
            ("gains.integral_limit", g.integral_limit),
            ("com_feedback_time", self.com_feedback_time),
            ("contact_seeking_speed", self.contact_seeking_speed),
            ("load_holding_gain", self.load_holding_gain),
            ("landing_wait", self.landing_wait),
        ];
        for (what, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return bad(what, v);
            }
        }
        if self.solver_iterations == 0 || self.solver_iterations > 100 {
            return bad("solver_iterations", self.solver_iterations as f64);
        }
        if self.substeps == 0 || self.substeps > 100 {
            return bad("substeps", self.substeps as f64);
        }
        for p in &self.pushes {
            let finite = p.force.iter().all(|f| f.is_finite()) && p.start.is_finite() && p.duration.is_finite();
            if !finite || p.start < 0.0 || p.duration < 0.0 {
                return Err(SimError::Settings(format!(
                    "push on {:?} is not finite and non-negative",
                    p.link
                )));
            }
        }
        Ok(())
    }

    /// Integration step (s).
    pub fn timestep(&self) -> f64 {
        1.0 / self.rate_hz
    }
}
