//! The planning stages above the IK (DESIGN.md §1): retargeting a demonstration to a robot
//! and scene, contact optimisation into stable key-frames (thesis §4.3), transitions and
//! collision-free motion (§4.3.3–4.5), and the validation of the result; and [`plan`], the
//! pipeline through all of them on a [`PlanningContext`] and a reusable [`Workspace`].

pub mod arc;
pub mod context;
mod error;
pub mod hold;
pub mod keyframe;
mod lbfgs;
pub mod motion;
mod pipeline;
pub mod retarget;
mod settings;
pub mod validate;

pub use context::{PlanningContext, SelfPairClass, Workspace};
pub use error::PlanError;
pub use keyframe::{KeyFrameSettings, KeyFrameStatus, KeyFrames, Method, StopRule, plan_keyframes};
pub use mcplan_sequence as sequence;
pub use mcplan_sequence::{Contact, ContactSequence, ContactState, SequenceError, StateLabel};
pub use mcplan_stability::EllipseFit;
pub use motion::{ContactMove, MotionPlan, MotionSettings, Transition, TransitionsFile, plan_motion};
pub use pipeline::{Plan, PlanFailure, PlanStats, PlanTimings, Stage, Timed, check_climbable, plan, plan_observed};
pub use retarget::retarget;
pub use settings::PlanSettings;
pub use validate::{ValidationReport, ValidationSettings, validate};
