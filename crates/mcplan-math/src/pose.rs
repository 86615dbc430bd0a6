//! The file forms of a base placement and of a configuration (DESIGN.md §2): a base pose and a
//! map of joint values by name. The dense `q` of a model is built from them by
//! `mcplan_robot::ModelConfiguration`, which knows the model.

use std::collections::BTreeMap;

use nalgebra::UnitQuaternion;
use serde::{Deserialize, Serialize};

use crate::{Iso3, MathError, Vec3, iso_from_quat, quat_from_xyzw, quat_to_xyzw};

/// Norm tolerance for quaternions read from files.
pub const QUATERNION_TOLERANCE: f64 = 1e-6;

/// A base placement in a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BasePose {
    /// World position of the base (m).
    pub position: [f64; 3],
    /// World orientation of the base, `[x, y, z, w]`, unit.
    pub quaternion_xyzw: [f64; 4],
}

impl BasePose {
    /// The pose as an isometry; fails on a non-finite position or a non-unit quaternion.
    pub fn to_iso(&self) -> Result<Iso3, MathError> {
        if !self.position.iter().all(|c| c.is_finite()) {
            return Err(MathError::NonFinite(format!("base position {:?}", self.position)));
        }
        let q = quat_from_xyzw(self.quaternion_xyzw, QUATERNION_TOLERANCE)
            .ok_or(MathError::NonUnitQuaternion(self.quaternion_xyzw))?;
        Ok(iso_from_quat(Vec3::from(self.position), &q))
    }

    /// The file form of an isometry.
    pub fn from_iso(pose: &Iso3) -> Self {
        let q = UnitQuaternion::from_rotation_matrix(&pose.rotation);
        let t = pose.translation.vector;
        Self {
            position: [t.x, t.y, t.z],
            quaternion_xyzw: quat_to_xyzw(&q),
        }
    }
}

/// A robot configuration as files write it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Configuration {
    /// Base pose; absent means the world origin with identity orientation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<BasePose>,
    /// Joint angles (rad) or positions (m) by name; missing joints are 0.
    #[serde(default)]
    pub joints: BTreeMap<String, f64>,
}
