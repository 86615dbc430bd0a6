//! Signed distances with witness points, and their gradient with respect to the velocity.

use mcplan_model::Kinematics;
use mcplan_model::math::{Iso3, Real, Vec3};
use nalgebra::{Matrix3xX, Point3};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Segment, Shape};

use crate::convert::{Primitive, from_parry_vec, is_finite_iso, to_parry_pose, to_parry_vec};
use crate::error::GeometryError;
use crate::model::{CollisionModel, ShapeRef};
use crate::round_box::round_box;
use crate::segment;

/// Signed distance between two shapes with witness points.
///
/// `point_b − point_a = distance · normal` holds both when separated and when penetrating.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Proximity {
    /// Separation (m); negative when the shapes penetrate (minus the penetration depth).
    pub distance: Real,
    /// Witness point on shape `a`, world (m).
    pub point_a: Vec3,
    /// Witness point on shape `b`, world (m).
    pub point_b: Vec3,
    /// Unit normal, world, pointing from `a` towards `b`: with both witness points moving
    /// with their shapes, d(distance)/dt = normal · (v_b(point_b) − v_a(point_a)).
    pub normal: Vec3,
}

impl Proximity {
    /// The same result with the roles of `a` and `b` swapped.
    pub fn flipped(&self) -> Self {
        Self {
            distance: self.distance,
            point_a: self.point_b,
            point_b: self.point_a,
            normal: -self.normal,
        }
    }
}

/// The signed distance between shapes `a` and `b` of `cm` in the configuration of `kin`,
/// with witness points; `None` when they are farther apart than `max_distance` (m; may be
/// infinite, or negative to ask only for penetrations deeper than `−max_distance`).
///
/// Spheres and capsules, against each other or a box, are handled in closed form; other
/// pairs by parry (GJK, and EPA for penetrations). Fails on an unknown shape, kinematics of another model, a
/// non-finite configuration, or a NaN `max_distance`.
pub fn proximity(
    cm: &CollisionModel,
    kin: &Kinematics,
    a: ShapeRef,
    b: ShapeRef,
    max_distance: Real,
) -> Result<Option<Proximity>, GeometryError> {
    if max_distance.is_nan() {
        return Err(GeometryError::InvalidMaxDistance);
    }
    check(cm, kin, a, b)?;
    let failed = |reason: String| GeometryError::QueryFailed { a, b, reason };
    let (pose_a, pose_b) = (cm.world_from_shape(kin, a), cm.world_from_shape(kin, b));
    if !is_finite_iso(&pose_a) || !is_finite_iso(&pose_b) {
        return Err(failed("shape placement is not finite".into()));
    }
    let (da, db) = (cm.data(a), cm.data(b));
    // Early rejection on the bounding spheres.
    let ca = pose_a * Point3::from(da.bound_center);
    let cb = pose_b * Point3::from(db.bound_center);
    if (cb - ca).norm() - da.bound_radius - db.bound_radius > max_distance {
        return Ok(None);
    }
    // A box against the other shape's bounding sphere: the sphere's distance to the box is a
    // lower bound on the shapes' distance (and far tighter than the box's bounding sphere).
    for (box_pose, half, centre, radius) in [
        (&pose_a, da.box_half_extents, cb, db.bound_radius),
        (&pose_b, db.box_half_extents, ca, da.bound_radius),
    ] {
        if let Some(h) = half {
            let local = box_pose.inverse_transform_point(&centre);
            let outside = Vec3::from_fn(|i, _| (local[i].abs() - h[i]).max(0.0)).norm();
            if outside - radius > max_distance {
                return Ok(None);
            }
        }
    }
    let result = match (&da.primitive, &db.primitive) {
        (&Primitive::Round { radius, half_length }, Primitive::Convex { .. }) if db.box_half_extents.is_some() => {
            let half = db.box_half_extents.unwrap_or_default();
            round_box(&pose_a, radius, half_length, &pose_b, &half, max_distance)
        }
        (Primitive::Convex { .. }, &Primitive::Round { radius, half_length }) if da.box_half_extents.is_some() => {
            let half = da.box_half_extents.unwrap_or_default();
            round_box(&pose_b, radius, half_length, &pose_a, &half, max_distance).map(|p| p.flipped())
        }
        (
            &Primitive::Round {
                radius: ra,
                half_length: ha,
            },
            &Primitive::Round {
                radius: rb,
                half_length: hb,
            },
        ) => round_round(&pose_a, ra, ha, &pose_b, rb, hb, max_distance),
        (
            &Primitive::Round { radius, half_length },
            Primitive::Convex {
                shape,
                shape_from_parry,
            },
        ) => round_convex(
            &pose_a,
            radius,
            half_length,
            &(pose_b * shape_from_parry),
            &**shape,
            max_distance,
        )
        .map_err(failed)?,
        (
            Primitive::Convex {
                shape,
                shape_from_parry,
            },
            &Primitive::Round { radius, half_length },
        ) => round_convex(
            &pose_b,
            radius,
            half_length,
            &(pose_a * shape_from_parry),
            &**shape,
            max_distance,
        )
        .map_err(failed)?
        .map(|p| p.flipped()),
        (
            Primitive::Convex {
                shape: sa,
                shape_from_parry: fa,
            },
            Primitive::Convex {
                shape: sb,
                shape_from_parry: fb,
            },
        ) => parry_contact(&(pose_a * fa), &**sa, &(pose_b * fb), &**sb, max_distance).map_err(failed)?,
    };
    if let Some(p) = &result {
        let finite = p.distance.is_finite()
            && p.point_a
                .iter()
                .chain(p.point_b.iter())
                .chain(p.normal.iter())
                .all(|c| c.is_finite());
        if !finite {
            return Err(failed("non-finite result".into()));
        }
    }
    Ok(result)
}

fn check(cm: &CollisionModel, kin: &Kinematics, a: ShapeRef, b: ShapeRef) -> Result<(), GeometryError> {
    for s in [a, b] {
        if !cm.contains(s) {
            return Err(GeometryError::UnknownShape(s));
        }
    }
    let model = kin.model();
    if model.bodies.len() != cm.n_bodies || model.nv() != cm.nv {
        return Err(GeometryError::ModelMismatch {
            expected_bodies: cm.n_bodies,
            expected_nv: cm.nv,
            got_bodies: model.bodies.len(),
            got_nv: model.nv(),
        });
    }
    Ok(())
}

/// The world end points of the core segment of a sphere or capsule.
fn core(pose: &Iso3, half_length: Real) -> (Vec3, Vec3) {
    let c = pose.translation.vector;
    let h = pose.rotation * Vec3::new(0.0, 0.0, half_length);
    (c - h, c + h)
}

fn round_round(
    pose_a: &Iso3,
    ra: Real,
    ha: Real,
    pose_b: &Iso3,
    rb: Real,
    hb: Real,
    max_distance: Real,
) -> Option<Proximity> {
    let (p1, q1) = core(pose_a, ha);
    let (p2, q2) = core(pose_b, hb);
    let (ca, cb) = segment::closest_points(&p1, &q1, &p2, &q2);
    let d = cb - ca;
    let len = d.norm();
    let distance = len - ra - rb;
    if distance > max_distance {
        return None;
    }
    let normal = if len > 1e-12 {
        d / len
    } else {
        // The cores meet: any direction normal to both is as good as another.
        fallback_normal(&(q1 - p1), &(q2 - p2))
    };
    Some(Proximity {
        distance,
        point_a: ca + ra * normal,
        point_b: cb - rb * normal,
        normal,
    })
}

/// A unit vector normal to both directions (either may be zero).
fn fallback_normal(u: &Vec3, v: &Vec3) -> Vec3 {
    let c = u.cross(v);
    if c.norm() > 1e-12 {
        return c.normalize();
    }
    let axis = if u.norm() > 1e-12 {
        *u
    } else if v.norm() > 1e-12 {
        *v
    } else {
        return Vec3::z();
    };
    // Cross with the coordinate axis least aligned with `axis`.
    let e = if axis.x.abs() <= axis.y.abs() && axis.x.abs() <= axis.z.abs() {
        Vec3::x()
    } else if axis.y.abs() <= axis.z.abs() {
        Vec3::y()
    } else {
        Vec3::z()
    };
    axis.cross(&e).normalize()
}

/// A sphere or capsule (`a`) against a convex parry shape (`b`): the core point or segment
/// against the shape with the prediction widened by the radius, then the witness on `a`
/// pushed out along the normal.
fn round_convex(
    pose_a: &Iso3,
    radius: Real,
    half_length: Real,
    pose_b: &Iso3,
    shape_b: &dyn Shape,
    max_distance: Real,
) -> Result<Option<Proximity>, String> {
    let core_result = if half_length == 0.0 {
        parry_contact(pose_a, &Ball::new(0.0), pose_b, shape_b, max_distance + radius)?
    } else {
        let h = to_parry_vec(&Vec3::new(0.0, 0.0, half_length));
        parry_contact(pose_a, &Segment::new(-h, h), pose_b, shape_b, max_distance + radius)?
    };
    Ok(core_result.map(|p| Proximity {
        distance: p.distance - radius,
        point_a: p.point_a + radius * p.normal,
        ..p
    }))
}

fn parry_contact(
    pose_a: &Iso3,
    shape_a: &dyn Shape,
    pose_b: &Iso3,
    shape_b: &dyn Shape,
    max_distance: Real,
) -> Result<Option<Proximity>, String> {
    let (pa, pb) = (to_parry_pose(pose_a), to_parry_pose(pose_b));
    let contact = query::contact(&pa, shape_a, &pb, shape_b, max_distance).map_err(|e| e.to_string())?;
    match contact {
        Some(c) => Ok(Some(Proximity {
            distance: c.dist,
            point_a: from_parry_vec(c.point1),
            point_b: from_parry_vec(c.point2),
            normal: from_parry_vec(c.normal1),
        })),
        None => {
            // Parry reports "no contact" when EPA fails on a penetration: do not pass that
            // off as "far apart".
            if max_distance >= 0.0
                && query::intersection_test(&pa, shape_a, &pb, shape_b)
                    .map(|i| i.intersecting)
                    .unwrap_or(false)
            {
                return Err("penetration depth solver failed on intersecting shapes".into());
            }
            Ok(None)
        }
    }
}

/// Writes the 1×nv row `n·(J_b(point_b) − J_a(point_a))` into `row`: the gradient of
/// `p.distance` with respect to the velocity, with `p` the [`proximity`] of `a` and `b` in
/// the configuration of `kin` (obstacles have a zero Jacobian). `scratch` holds one 3×nv
/// point Jacobian at a time; it is resized (the only allocation) if it is not 3×nv.
///
/// # Panics
/// If `row.len()` is not the model's nv, or `a` or `b` is not a shape of `cm`.
pub fn distance_gradient_into(
    cm: &CollisionModel,
    kin: &Kinematics,
    a: ShapeRef,
    b: ShapeRef,
    p: &Proximity,
    scratch: &mut Matrix3xX<f64>,
    row: &mut [f64],
) {
    let nv = kin.model().nv();
    assert_eq!(row.len(), nv, "distance gradient row must have length nv");
    assert!(cm.contains(a) && cm.contains(b), "shape not in this collision model");
    row.fill(0.0);
    for (s, point, sign) in [(a, &p.point_a, -1.0), (b, &p.point_b, 1.0)] {
        let Some(body) = cm.body_of(s) else {
            continue;
        };
        kin.body_point_jacobian_into(body, point, scratch);
        let n = sign * p.normal;
        for (r, col) in row.iter_mut().zip(scratch.as_slice().chunks_exact(3)) {
            *r += n.x * col[0] + n.y * col[1] + n.z * col[2];
        }
    }
}
