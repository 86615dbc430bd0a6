//! Collision geometry of robots and scenes: signed distances, witness points and distance
//! gradients (parry3d underneath, nalgebra at the interface).
//!
//! A [`CollisionModel`] is built once from a [`mcplan_model::Model`] (one shape per
//! collision shape; meshes become their convex hull) plus world-fixed obstacles. Queries take
//! the [`mcplan_model::Kinematics`] of a configuration:
//!
//! - [`proximity`]: signed distance (negative when penetrating), witness points and the
//!   normal from `a` to `b`;
//! - [`distance_gradient_into`]: the row `∂distance/∂v` for velocity-level constraints.
//!
//! ```
//! use mcplan_geometry::{CollisionModel, ShapeRef, proximity};
//! use mcplan_model::math::{Iso3, Vec3};
//! use mcplan_model::shape::Geometry;
//! use mcplan_model::{Data, configuration, forward_kinematics};
//! let robot = mcplan_robot::builtin("coman").unwrap();
//! let mut cm = CollisionModel::from_model(&robot.model)?;
//! let wall = cm.add_obstacle(
//!     "wall",
//!     Iso3::translation(2.0, 0.0, 0.5),
//!     &Geometry::Box { half_extents: Vec3::new(0.1, 1.0, 1.0) },
//! )?;
//! let hand = cm.shapes_of_link("LForearm").next().unwrap();
//! let mut data = Data::new(&robot.model);
//! let kin = forward_kinematics(&robot.model, &mut data, &robot.home).unwrap();
//! let p = proximity(&cm, &kin, ShapeRef::Robot(hand), ShapeRef::Obstacle(wall), 10.0)?.unwrap();
//! assert!(p.distance > 1.0 && p.normal.x > 0.9);
//! # Ok::<(), mcplan_geometry::GeometryError>(())
//! ```

mod convert;
mod error;
mod model;
mod query;
mod round_box;
mod segment;

pub use error::GeometryError;
pub use model::{CollisionModel, Obstacle, ObstacleId, RobotShape, RobotShapeId, ShapeRef};
pub use query::{Proximity, distance_gradient_into, proximity};
