//! The leaf of mcplan's crates: the one math vocabulary (f64 nalgebra aliases, SE(3) exp/log,
//! the only conversions between `[x, y, z, w]` quaternion arrays and nalgebra types), the
//! geometry primitives shapes and obstacles are made of, the file forms of a base pose and a
//! name-keyed configuration, and the format version every artifact carries.
//!
//! It knows nothing of robots, models or files: crates that must not depend on the robot
//! model (the scene, the contact sequence, motion capture) use these types directly, and
//! `mcplan-model` re-exports them as `mcplan_model::math` and `mcplan_model::shape`.

mod error;
mod format;
pub mod geometry;
mod math;
pub mod pose;

pub use error::MathError;
pub use format::FormatVersion;
pub use math::*;
