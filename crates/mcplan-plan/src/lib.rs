//! The planning stages above the IK (DESIGN.md §1): contact sequences, retargeting to a robot
//! and scene, and contact optimisation into stable key-frames (thesis §4.3).

pub mod arc;
mod error;
pub mod hold;
pub mod keyframe;
mod lbfgs;
pub mod motion;
pub mod retarget;
mod settings;
pub mod validate;

pub use error::PlanError;
pub use keyframe::{KeyFramePlanner, KeyFrameSettings, KeyFrameStatus, KeyFrames, Method, StopRule};
pub use mcplan_sequence as sequence;
pub use mcplan_sequence::{Contact, ContactSequence, ContactState, SequenceError, StateLabel};
pub use mcplan_stability::EllipseFit;
pub use motion::{ContactMove, MotionPlan, MotionPlanner, MotionSettings, Transition};
pub use retarget::retarget;
pub use settings::PlanSettings;
pub use validate::{ValidationReport, ValidationSettings, validate};
