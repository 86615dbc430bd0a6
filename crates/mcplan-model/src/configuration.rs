//! Operations on configurations: the neutral one, q ⊕ v, q₁ ⊖ q₀, and joint limits.
//!
//! The free-flyer moves on SE(3): q ⊕ v composes the base pose with `exp6` of the base twist
//! (expressed in the base frame), like Pinocchio's `integrate`, so quaternions stay unit.

use nalgebra::{DVector, UnitQuaternion};

use crate::error::ModelError;
use crate::math::{Iso3, Real, Vec3, Vec6, exp6, iso_from_quat, log6, quaternion_from_xyzw, xyzw};
use crate::model::{JointId, Model, RootJoint};

/// The configuration with the base at the world origin (identity orientation) and every
/// joint at zero.
pub fn neutral(model: &Model) -> DVector<Real> {
    let mut q = DVector::zeros(model.nq());
    if model.is_floating() {
        q[6] = 1.0;
    }
    q
}

/// The world placement of the base encoded in `q` (identity-free for a fixed base: its
/// fixed placement).
pub fn base_pose(model: &Model, q: &DVector<Real>) -> Iso3 {
    match model.root {
        RootJoint::FreeFlyer => {
            let quat = UnitQuaternion::new_normalize(quaternion_from_xyzw([q[3], q[4], q[5], q[6]]));
            iso_from_quat(Vec3::new(q[0], q[1], q[2]), &quat)
        }
        RootJoint::Fixed(p) => p,
    }
}

/// Writes the base placement `world_from_base` into `q` (free-flyer only; no-op otherwise).
pub fn set_base_pose(model: &Model, q: &mut DVector<Real>, world_from_base: &Iso3) {
    if model.is_floating() {
        let t = world_from_base.translation.vector;
        let c = xyzw(&UnitQuaternion::from_rotation_matrix(&world_from_base.rotation));
        q.fixed_rows_mut::<3>(0).copy_from(&t);
        q.fixed_rows_mut::<4>(3).copy_from_slice(&c);
    }
}

fn check(model: &Model, q: &DVector<Real>, v: Option<&DVector<Real>>) -> Result<(), ModelError> {
    if q.len() != model.nq() {
        return Err(ModelError::DimensionMismatch {
            what: "configuration",
            expected: model.nq(),
            got: q.len(),
        });
    }
    if let Some(v) = v
        && v.len() != model.nv()
    {
        return Err(ModelError::DimensionMismatch {
            what: "velocity",
            expected: model.nv(),
            got: v.len(),
        });
    }
    Ok(())
}

/// q ⊕ v: the configuration reached from `q` moving with velocity `v` for unit time.
pub fn integrate(model: &Model, q: &DVector<Real>, v: &DVector<Real>) -> Result<DVector<Real>, ModelError> {
    check(model, q, Some(v))?;
    let mut out = q.clone();
    integrate_into(model, q, v, &mut out);
    Ok(out)
}

/// [`integrate`] into a preallocated `out` (same length as `q`; no allocation).
pub fn integrate_into(model: &Model, q: &DVector<Real>, v: &DVector<Real>, out: &mut DVector<Real>) {
    let (bq, bv) = (model.base_nq(), model.base_nv());
    if model.is_floating() {
        let twist = Vec6::from_iterator(v.iter().take(6).copied());
        let moved = base_pose(model, q) * exp6(&twist);
        set_base_pose(model, out, &moved);
    }
    for k in 0..model.joints.len() {
        out[bq + k] = q[bq + k] + v[bv + k];
    }
}

/// q₁ ⊖ q₀: the velocity `v` with q₀ ⊕ v = q₁ (base part through `log6`).
pub fn difference(model: &Model, q0: &DVector<Real>, q1: &DVector<Real>) -> Result<DVector<Real>, ModelError> {
    check(model, q0, None)?;
    check(model, q1, None)?;
    let (bq, bv) = (model.base_nq(), model.base_nv());
    let mut v = DVector::zeros(model.nv());
    if model.is_floating() {
        let rel = base_pose(model, q0).inverse() * base_pose(model, q1);
        v.fixed_rows_mut::<6>(0).copy_from(&log6(&rel));
    }
    for k in 0..model.joints.len() {
        v[bv + k] = q1[bq + k] - q0[bq + k];
    }
    Ok(v)
}

/// Lower position limits of every configuration entry (−∞ for the base).
pub fn lower_limits(model: &Model) -> DVector<Real> {
    let mut l = DVector::from_element(model.nq(), Real::NEG_INFINITY);
    for (k, j) in model.joints.iter().enumerate() {
        l[model.base_nq() + k] = j.lower;
    }
    l
}

/// Upper position limits of every configuration entry (+∞ for the base).
pub fn upper_limits(model: &Model) -> DVector<Real> {
    let mut u = DVector::from_element(model.nq(), Real::INFINITY);
    for (k, j) in model.joints.iter().enumerate() {
        u[model.base_nq() + k] = j.upper;
    }
    u
}

/// A joint outside its limits.
#[derive(Clone, Debug, PartialEq)]
pub struct LimitViolation {
    /// The joint.
    pub joint: JointId,
    /// Its position.
    pub value: Real,
    /// Its lower limit.
    pub lower: Real,
    /// Its upper limit.
    pub upper: Real,
}

/// The joints of `q` that lie outside their limits by more than `tolerance`.
pub fn limit_violations(model: &Model, q: &DVector<Real>, tolerance: Real) -> Vec<LimitViolation> {
    model
        .joints
        .iter()
        .enumerate()
        .filter_map(|(k, j)| {
            let value = q[model.base_nq() + k];
            (value < j.lower - tolerance || value > j.upper + tolerance || value.is_nan()).then_some(LimitViolation {
                joint: JointId(k),
                value,
                lower: j.lower,
                upper: j.upper,
            })
        })
        .collect()
}

/// Whether every joint of `q` is within its limits (up to `tolerance`).
pub fn within_limits(model: &Model, q: &DVector<Real>, tolerance: Real) -> bool {
    limit_violations(model, q, tolerance).is_empty()
}

/// `q` with every joint clamped into its limits.
pub fn clamp_to_limits(model: &Model, q: &DVector<Real>) -> DVector<Real> {
    let mut out = q.clone();
    for (k, j) in model.joints.iter().enumerate() {
        let i = model.base_nq() + k;
        out[i] = out[i].clamp(j.lower, j.upper);
    }
    out
}
