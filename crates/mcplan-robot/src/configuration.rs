//! Named configurations, the form every file uses (DESIGN.md §2): base pose plus a map of
//! joint angles by name. Dense `q` vectors never leave a stage.

pub use mcplan_math::pose::{BasePose, Configuration, QUATERNION_TOLERANCE};
use mcplan_model::{Model, ModelError, configuration};
use nalgebra::DVector;

/// The dense `q` of a model from the file form of a configuration, and back.
pub trait ModelConfiguration: Sized {
    /// The dense `q` of this configuration for `model`: names checked, quaternion checked.
    fn to_q(&self, model: &Model) -> Result<DVector<f64>, ModelError>;
    /// The named form of a dense `q` (every joint listed).
    fn from_q(model: &Model, q: &DVector<f64>) -> Self;
}

impl ModelConfiguration for Configuration {
    fn to_q(&self, model: &Model) -> Result<DVector<f64>, ModelError> {
        let mut q = configuration::neutral(model);
        if let Some(base) = &self.base {
            configuration::set_base_pose(model, &mut q, &base.to_iso().map_err(ModelError::from)?);
        }
        for (name, &value) in &self.joints {
            let id = model.joint_id(name).ok_or_else(|| ModelError::UnknownJoint {
                name: name.clone(),
                known: model
                    .joints
                    .iter()
                    .map(|j| j.name.as_str())
                    .take(12)
                    .collect::<Vec<_>>()
                    .join(", ")
                    + ", …",
            })?;
            if !value.is_finite() {
                return Err(ModelError::NonFinite(format!("joint {name:?}")));
            }
            q[model.q_index(id)] = value;
        }
        Ok(q)
    }

    fn from_q(model: &Model, q: &DVector<f64>) -> Self {
        let base = model
            .is_floating()
            .then(|| BasePose::from_iso(&configuration::base_pose(model, q)));
        let joints = model
            .joints
            .iter()
            .enumerate()
            .map(|(k, j)| (j.name.clone(), q[model.base_nq() + k]))
            .collect();
        Self { base, joints }
    }
}
