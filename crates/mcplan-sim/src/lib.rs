//! Executes a planned [`Motion`](mcplan_trajectory::Motion) in a physics simulator with the
//! controllers of thesis §4.6 and reports what happened: falls, contacts against the planned
//! contact phases, tracking error, torques, speed.
//!
//! ```no_run
//! // A plan folder written by `mcplan climb --out plan`.
//! let motion = mcplan_trajectory::Motion::from_json(&std::fs::read_to_string("plan/motion.json")?)?;
//! let robot = mcplan_robot::builtin("coman")?;
//! let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
//! let (report, timings) = mcplan_sim::simulate(&robot, &scene, &motion, &Default::default())?;
//! println!("{}{}", report.summary(), timings.summary());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Measured here (tests in `tests/ablation.rs`, `tests/stand.rs`, `tests/mujoco.rs`), COMAN-23
//! at 1 kHz: with the thesis gains alone (no gravity feed-forward) the knees sag ~0.26 rad and
//! the robot falls within 2 s even holding its home posture (rapier 1.74 s, MuJoCo 1.53 s);
//! feed-forward that ignores what the contacts carry falls as fast; the contact-aware
//! feed-forward holds home with 0.3 mrad error and tracks a 0.9 rad knee crouch within
//! 0.5 mrad. Explicit PD (Kd 20) without armature diverges within 10 ms; with armature
//! Kd·dt/2 = 0.01 kg·m² it stands.
//!
//! [`simulate`] is a loop over the simulator's API: a constant [`SimulationContext`] and a
//! mutable [`SimulationState`] advanced one control tick at a time
//! ([`SimulationState::control`], then [`Commanded::step`]), which a layer above can drive
//! itself. The [`Engine`] trait is the physics interface; [`rapier::RapierEngine`] the
//! embedded backend (rapier3d-f64, multibody joints).

pub mod com_feedback;
mod contact_log;
pub mod contact_seeking;
mod control;
mod engine;
mod error;
pub mod gravity;
mod mjcf;
#[cfg(feature = "mujoco")]
pub mod mujoco;
mod outcome;
mod plan_clock;
mod plot;
pub mod rapier;
mod reference;
mod report;
mod run;
mod sampler;
mod schedule;
mod sensed;
mod settings;
mod state;

// The unit tests build their motions with the integration tests' helpers, which name this
// crate by its name.
#[cfg(test)]
extern crate self as mcplan_sim;
#[cfg(test)]
#[path = "../tests/common/mod.rs"]
mod test_motions;

pub use contact_log::{ContactLoss, ContactRecord, UnplannedContact};
pub use control::{ControlInput, Controller, ControllerLaws, JointMode};
pub use engine::{BodyMass, Engine, EngineContact, JointCommand, Solid};
pub use error::SimError;
pub use mjcf::{MjcfKey, mjcf_document, mjcf_qpos, mjcf_qpos_names};
pub use plan_clock::LandingWait;
pub use plot::plot_svg;
pub use reference::Reference;
pub use report::{
    CONFIGURATIONS_CSV, ContactForces, FORCES_CSV, Fall, JointTorque, JointTracking, SimulationReport,
    SimulationTimings, TimeSeries,
};
pub use run::{initial_configuration, planned_configurations, simulate};
pub use sensed::SensedContacts;
pub use settings::{
    Actuation, CollisionGeometry, ControllerGains, EngineKind, GravityCompensation, ImpedanceGains, PidGains, Push,
    SimulationSettings,
};
pub use state::{Commanded, MAX_SIMULATED_TIME, SimulationContext, SimulationState};
