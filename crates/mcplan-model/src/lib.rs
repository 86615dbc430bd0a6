//! Floating-base rigid-body kinematics for humanoids, after Pinocchio: a constant [`Model`]
//! built from URDF, a reusable [`Data`] workspace, and algorithms as free functions.
//!
//! ```
//! use mcplan_model::{model_from_urdf, Data, UrdfOptions, forward_kinematics, configuration};
//! let urdf = r#"<robot name="r"><link name="a"/><link name="b">
//!   <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
//!   <joint name="j" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 1"/>
//!   <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
//! let model = model_from_urdf(urdf, &UrdfOptions::floating(), None)?;
//! let mut data = Data::new(&model);
//! let q = configuration::neutral(&model);
//! let kin = forward_kinematics(&model, &mut data, &q)?;
//! let b = model.frame_id("b").unwrap();
//! assert!((kin.world_from_frame(b).translation.z - 1.0).abs() < 1e-12);
//! # Ok::<(), mcplan_model::ModelError>(())
//! ```
//!
//! This crate knows nothing of contacts, scenes, files or serialization.

pub mod configuration;
mod data;
mod error;
mod kinematics;
mod model;
mod plausibility;
pub mod shape;
pub mod testing;
mod urdf;

pub use data::Data;
pub use error::ModelError;
pub use kinematics::{Kinematics, forward_kinematics};
/// The math vocabulary (`mcplan-math`), re-exported for the crates above the model.
pub use mcplan_math as math;
pub use model::{
    Body, BodyId, Frame, FrameId, FrameKind, GRAVITY, Inertia, Joint, JointId, JointKind, Model, RootJoint,
};
pub use urdf::{MAX_URDF_BYTES, MAX_XML_DEPTH, MeshLoader, UrdfOptions, VisualShape, model_from_urdf, visual_shapes};
