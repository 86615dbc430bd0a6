//! Robot descriptions for planning: profiles (contact points, kinematic chains, home
//! posture, controller roles) resolved against a [`mcplan_model::Model`], named
//! configurations, and the built-in COMAN robots.
//!
//! ```
//! let coman = mcplan_robot::builtin("coman")?;
//! assert_eq!(coman.model.joints.len(), 23);
//! let hand = coman.contact_id("LHand").unwrap();
//! assert!(coman.chain_of(hand).unwrap().reach > 0.3);
//! # Ok::<(), mcplan_robot::RobotError>(())
//! ```

mod builtin;
mod configuration;
mod error;
mod profile;
mod robot;

pub use builtin::{BUILTIN_ROBOTS, builtin, builtin_sources, builtin_visuals};
pub use configuration::{BasePose, Configuration, ModelConfiguration, QUATERNION_TOLERANCE};
pub use error::RobotError;
pub use profile::{
    ChainKind, ChainSpec, CollisionRepresentation, ContactKind, ContactPointSpec, HomePosture, Landmarks, RobotProfile,
};
pub use robot::{CONTACT_FRAME_PREFIX, Chain, ContactId, ContactPoint, Robot};
