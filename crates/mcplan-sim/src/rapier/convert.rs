//! The boundary between mcplan's nalgebra types and rapier's glam types. Nothing outside
//! the `rapier` module sees a glam type.

use mcplan_model::math::{Iso3, Vec3};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

/// A nalgebra vector as a rapier vector.
pub(crate) fn to_vec(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A rapier vector as a nalgebra vector.
pub(crate) fn from_vec(v: Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// A nalgebra isometry (rotation matrix) as a rapier pose (unit quaternion).
pub(crate) fn to_pose(iso: &Iso3) -> Pose {
    let q = UnitQuaternion::from_rotation_matrix(&iso.rotation);
    let c = q.as_ref().coords; // [i, j, k, w]
    Pose::from_parts(
        to_vec(&iso.translation.vector),
        Rotation::from_xyzw(c[0], c[1], c[2], c[3]).normalize(),
    )
}

/// A rapier pose as a nalgebra isometry.
pub(crate) fn from_pose(pose: &Pose) -> Iso3 {
    let r = pose.rotation;
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z));
    Iso3::from_parts(
        nalgebra::Translation3::from(from_vec(pose.translation)),
        q.to_rotation_matrix(),
    )
}

/// A nalgebra 3×3 matrix as a rapier matrix.
pub(crate) fn to_mat(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

/// A rapier matrix as a nalgebra 3×3 matrix.
pub(crate) fn from_mat(m: &Matrix) -> Matrix3<f64> {
    Matrix3::from_columns(&[from_vec(m.x_axis), from_vec(m.y_axis), from_vec(m.z_axis)])
}

/// The rotation taking the x axis onto `axis` (unit): rapier's revolute multibody joints
/// turn about their frames' x axis, URDF joints about any axis.
pub(crate) fn x_onto(axis: &Vec3) -> Rotation3<f64> {
    Rotation3::rotation_between(&Vec3::x(), axis).unwrap_or_else(|| {
        // `axis` is −x: any half turn about an axis orthogonal to x.
        Rotation3::from_axis_angle(&Vec3::z_axis(), std::f64::consts::PI)
    })
}
