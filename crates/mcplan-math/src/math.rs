//! The one math vocabulary of mcplan: f64 nalgebra aliases, SE(3) exp/log and the only
//! conversions between `[x, y, z, w]` quaternion arrays and nalgebra types.
//!
//! Internally poses are [`Iso3`] (rotation matrix + translation): composing and applying
//! them is cheaper than with unit quaternions, and that is what forward kinematics does most.

use nalgebra::{Matrix3, Quaternion, Rotation3, Translation3, Unit, UnitQuaternion, Vector3, Vector6};

/// The scalar type.
pub type Real = f64;
/// A 3-vector (m, rad, m/s … as the name of the variable says).
pub type Vec3 = Vector3<Real>;
/// A 6-vector; twists are `[linear, angular]`.
pub type Vec6 = Vector6<Real>;
/// A 3×3 matrix.
pub type Mat3 = Matrix3<Real>;
/// A rotation matrix.
pub type Rot3 = Rotation3<Real>;
/// A rigid transform stored as rotation matrix + translation. Name variables `a_from_b`.
pub type Iso3 = nalgebra::IsometryMatrix3<Real>;

/// The quaternion of `[x, y, z, w]` (mcplan's order, and nalgebra's storage order, though
/// `Quaternion::new` takes w first: this and [`xyzw`] are the only places that know it).
pub fn quaternion_from_xyzw(xyzw: [Real; 4]) -> Quaternion<Real> {
    Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2])
}

/// `[x, y, z, w]` of a quaternion (a unit quaternion derefs to one), as stored: no sign
/// canonicalisation (see [`quat_to_xyzw`] for the canonical file form).
pub fn xyzw(q: &Quaternion<Real>) -> [Real; 4] {
    [q.i, q.j, q.k, q.w]
}

/// Builds a unit quaternion from `[x, y, z, w]`, the order of every mcplan file.
///
/// Returns `None` unless the four numbers are finite and their norm is within `tolerance`
/// of 1 (files must hold unit quaternions; mcplan never normalises one silently).
pub fn quat_from_xyzw(xyzw: [Real; 4], tolerance: Real) -> Option<UnitQuaternion<Real>> {
    if xyzw.iter().any(|c| !c.is_finite()) {
        return None;
    }
    let q = quaternion_from_xyzw(xyzw);
    if (q.norm() - 1.0).abs() > tolerance {
        return None;
    }
    Some(UnitQuaternion::new_normalize(q))
}

/// Writes a unit quaternion as `[x, y, z, w]`, with w ≥ 0 so the output is canonical.
pub fn quat_to_xyzw(q: &UnitQuaternion<Real>) -> [Real; 4] {
    let c = xyzw(q);
    let s = if c[3] < 0.0 { -1.0 } else { 1.0 };
    [s * c[0], s * c[1], s * c[2], s * c[3]]
}

/// The rotation matrix of a URDF `rpy` triple (fixed-axis roll about x, then pitch about y,
/// then yaw about z: R = Rz(yaw) Ry(pitch) Rx(roll)).
pub fn rot_from_rpy(rpy: [Real; 3]) -> Rot3 {
    Rot3::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

/// An [`Iso3`] from a translation and a rotation matrix.
pub fn iso(translation: Vec3, rotation: Rot3) -> Iso3 {
    Iso3::from_parts(Translation3::from(translation), rotation)
}

/// An [`Iso3`] from a translation and a unit quaternion.
pub fn iso_from_quat(translation: Vec3, rotation: &UnitQuaternion<Real>) -> Iso3 {
    iso(translation, rotation.to_rotation_matrix())
}

/// The skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation of `angle` rad about the unit `axis` (Rodrigues), with the axis-aligned
/// cases special-cased because almost every humanoid joint is one of them.
#[inline]
pub fn rot_about_axis(axis: &Vec3, angle: Real) -> Rot3 {
    let (s, c) = angle.sin_cos();
    let m = if axis.x == 1.0 && axis.y == 0.0 && axis.z == 0.0 {
        Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    } else if axis.x == 0.0 && axis.y == 1.0 && axis.z == 0.0 {
        Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    } else if axis.x == 0.0 && axis.y == 0.0 && axis.z == 1.0 {
        Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    } else {
        let t = 1.0 - c;
        let (x, y, z) = (axis.x, axis.y, axis.z);
        Mat3::new(
            t * x * x + c,
            t * x * y - s * z,
            t * x * z + s * y,
            t * x * y + s * z,
            t * y * y + c,
            t * y * z - s * x,
            t * x * z - s * y,
            t * y * z + s * x,
            t * z * z + c,
        )
    };
    Rot3::from_matrix_unchecked(m)
}

/// SO(3) exponential: the rotation of the rotation vector `w` (axis × angle).
pub fn exp3(w: &Vec3) -> Rot3 {
    let theta = w.norm();
    if theta < 1e-12 {
        // First order is exact to machine precision here.
        return Rot3::from_matrix_unchecked(Mat3::identity() + skew(w));
    }
    rot_about_axis(&(w / theta), theta)
}

/// SO(3) logarithm: the rotation vector of `r`, with angle in [0, π].
pub fn log3(r: &Rot3) -> Vec3 {
    UnitQuaternion::from_rotation_matrix(r).scaled_axis()
}

/// The left Jacobian of SO(3) and its inverse, used by the SE(3) exp/log below.
fn so3_left_jacobian(w: &Vec3) -> Mat3 {
    let theta = w.norm();
    let k = skew(w);
    if theta < 1e-6 {
        return Mat3::identity() + 0.5 * k + k * k / 6.0;
    }
    let t2 = theta * theta;
    Mat3::identity() + (1.0 - theta.cos()) / t2 * k + (theta - theta.sin()) / (t2 * theta) * k * k
}

fn so3_left_jacobian_inverse(w: &Vec3) -> Mat3 {
    let theta = w.norm();
    let k = skew(w);
    if theta < 1e-6 {
        return Mat3::identity() - 0.5 * k + k * k / 12.0;
    }
    let half = 0.5 * theta;
    let coef = (1.0 - half * half.cos() / half.sin()) / (theta * theta);
    Mat3::identity() - 0.5 * k + coef * k * k
}

/// SE(3) exponential of the body twist `[v, ω]` (Pinocchio's `exp6`): the displacement
/// reached by moving with constant body velocity for unit time.
pub fn exp6(twist: &Vec6) -> Iso3 {
    let v = twist.fixed_rows::<3>(0).into_owned();
    let w = twist.fixed_rows::<3>(3).into_owned();
    iso(so3_left_jacobian(&w) * v, exp3(&w))
}

/// SE(3) logarithm (inverse of [`exp6`]): the body twist `[v, ω]` with `exp6(log6(m)) = m`.
pub fn log6(m: &Iso3) -> Vec6 {
    let w = log3(&m.rotation);
    let v = so3_left_jacobian_inverse(&w) * m.translation.vector;
    Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z)
}

/// A unit vector along `v`, or `None` for a zero or non-finite vector.
pub fn unit(v: Vec3) -> Option<Unit<Vec3>> {
    if !v.iter().all(|c| c.is_finite()) {
        return None;
    }
    Unit::try_new(v, 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xyzw_round_trip_and_order() {
        let q = quat_from_xyzw([0.0, 0.0, (0.5f64).sin(), (0.5f64).cos()], 1e-9).unwrap();
        // A rotation of 1 rad about z.
        assert!((q.angle() - 1.0).abs() < 1e-12);
        assert!((q.axis().unwrap().z - 1.0).abs() < 1e-12);
        let back = quat_to_xyzw(&q);
        assert!((back[2] - (0.5f64).sin()).abs() < 1e-15 && (back[3] - (0.5f64).cos()).abs() < 1e-15);
        assert!(quat_from_xyzw([0.0, 0.0, 0.0, 2.0], 1e-6).is_none());
        assert!(quat_from_xyzw([f64::NAN, 0.0, 0.0, 1.0], 1e-6).is_none());
    }

    #[test]
    fn exp_log_round_trip() {
        for k in 0..200 {
            let a = k as f64 * 0.37;
            let t = Vec6::new(
                a.sin(),
                0.3 * a.cos(),
                -0.2,
                0.9 * (1.3 * a).sin(),
                0.7 * a.cos(),
                0.5 * (0.7 * a).sin(),
            );
            let t = t * (k as f64 / 200.0); // includes tiny twists near zero
            let back = log6(&exp6(&t));
            assert!((back - t).norm() < 1e-9, "k={k} {back:?} vs {t:?}");
        }
    }

    #[test]
    fn rot_about_axis_matches_nalgebra() {
        let axis = Vec3::new(0.93969262078, 0.0, 0.34202014332).normalize();
        for &angle in &[0.0, 0.3, -1.2, 3.0] {
            let ours = rot_about_axis(&axis, angle);
            let theirs = Rot3::from_axis_angle(&Unit::new_normalize(axis), angle);
            assert!((ours.matrix() - theirs.matrix()).norm() < 1e-14);
            for e in [Vec3::x(), Vec3::y(), Vec3::z(), -Vec3::x()] {
                let ours = rot_about_axis(&e, angle);
                let theirs = Rot3::from_axis_angle(&Unit::new_normalize(e), angle);
                assert!((ours.matrix() - theirs.matrix()).norm() < 1e-14);
            }
        }
    }

    #[test]
    fn rpy_is_fixed_axis_xyz() {
        let r = rot_from_rpy([0.1, 0.2, 0.3]);
        let expect = Rot3::from_axis_angle(&Vec3::z_axis(), 0.3)
            * Rot3::from_axis_angle(&Vec3::y_axis(), 0.2)
            * Rot3::from_axis_angle(&Vec3::x_axis(), 0.1);
        assert!((r.matrix() - expect.matrix()).norm() < 1e-14);
    }
}
