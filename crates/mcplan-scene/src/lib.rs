//! Scenes for multi-contact planning: a ground plane, cuboid obstacles (the boxes the robot
//! climbs), the robot's start pose and an optional goal region, read from TOML
//! (DESIGN.md §3), plus the horizontal contact [`Surface`]s they offer: the ground and each
//! obstacle's top, with the bounds checks and projections contact optimization needs.
//!
//! ```
//! let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
//! let top = scene.surface("box.top").unwrap();
//! assert!((top.height - 0.275).abs() < 1e-12);
//! // A hand target beyond the far edge is pulled back onto the top, 5 cm inside its bounds.
//! let p = top.project(&nalgebra::Vector3::new(1.2, 0.0, 0.3), 0.05);
//! assert!((p.x - 0.98).abs() < 1e-12 && p.z == 0.275);
//! let taller = scene.with_obstacle_height("box", 0.31)?;
//! assert!((taller.obstacle("box").unwrap().top_height() - 0.31).abs() < 1e-12);
//! # Ok::<(), mcplan_scene::SceneError>(())
//! ```
//!
//! This crate knows nothing of robots, contacts or plans.

mod builtin;
mod error;
mod obstacle;
mod scene;
mod surface;

pub use builtin::{BUILTIN_SCENES, builtin, builtin_source};
pub use error::SceneError;
pub use obstacle::Obstacle;
pub use scene::{GROUND, Goal, Ground, MAX_OBSTACLES, Scene, Start};
pub use surface::Surface;
