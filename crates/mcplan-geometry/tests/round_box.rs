//! The closed-form sphere/capsule–box query against parry (an independent GJK/EPA) and
//! against a dense sampling of the capsule's core, over random placements.

use mcplan_geometry::{CollisionModel, Proximity, ShapeRef, proximity};
use mcplan_model::math::{Iso3, Rot3, Vec3, iso};
use mcplan_model::shape::Geometry;
use mcplan_model::{Data, RootJoint, UrdfOptions, forward_kinematics, model_from_urdf};
use nalgebra::DVector;
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Capsule, Cuboid, Shape};
use proptest::prelude::*;

const EMPTY: &str = r#"<robot name="empty"><link name="base"/></robot>"#;

fn query_pair(capsule: (Iso3, f64, f64), cuboid: (Iso3, Vec3)) -> (Option<Proximity>, Option<Proximity>) {
    let options = UrdfOptions {
        root: RootJoint::Fixed(Iso3::identity()),
        cylinders_as_capsules: false,
    };
    let model = model_from_urdf(EMPTY, &options, None).unwrap();
    let mut cm = CollisionModel::from_model(&model).unwrap();
    let (pose, radius, half_length) = capsule;
    let g = if half_length == 0.0 {
        Geometry::Sphere { radius }
    } else {
        Geometry::Capsule { radius, half_length }
    };
    let a = ShapeRef::Obstacle(cm.add_obstacle("round", pose, &g).unwrap());
    let b = ShapeRef::Obstacle(
        cm.add_obstacle("box", cuboid.0, &Geometry::Box { half_extents: cuboid.1 })
            .unwrap(),
    );
    let mut data = Data::new(&model);
    let kin = forward_kinematics(&model, &mut data, &DVector::zeros(model.nq())).unwrap();
    (
        proximity(&cm, &kin, a, b, f64::INFINITY).unwrap(),
        proximity(&cm, &kin, b, a, f64::INFINITY).unwrap(),
    )
}

fn signed_distance_to_box(x: &Vec3, pose: &Iso3, half: &Vec3) -> f64 {
    let l = pose.inverse_transform_point(&nalgebra::Point3::from(*x)).coords;
    let e = Vec3::from_fn(|i, _| l[i].abs() - half[i]);
    let out = Vec3::from_fn(|i, _| e[i].max(0.0)).norm();
    if out > 0.0 { out } else { e.max() }
}

fn placement() -> impl Strategy<Value = Iso3> {
    (
        -0.6f64..0.6,
        -0.6f64..0.6,
        -0.6f64..0.6,
        -3.2f64..3.2,
        -1.6f64..1.6,
        -3.2f64..3.2,
    )
        .prop_map(|(x, y, z, r, p, w)| iso(Vec3::new(x, y, z), Rot3::from_euler_angles(r, p, w)))
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn capsule_box_agrees_with_parry_and_with_sampling(
        pose_a in placement(),
        radius in 0.01f64..0.1,
        half_length in prop_oneof![Just(0.0), 0.0f64..0.3],
        pose_b in placement(),
        hx in 0.02f64..0.4, hy in 0.02f64..0.4, hz in 0.02f64..0.4,
        // Axis-aligned cases (a capsule lying along a face) are where the witness is flat.
        aligned in any::<bool>(),
    ) {
        let half = Vec3::new(hx, hy, hz);
        let pose_a = if aligned { iso(pose_a.translation.vector, pose_b.rotation) } else { pose_a };
        let (ours, flipped) = query_pair((pose_a, radius, half_length), (pose_b, half));
        let p = ours.expect("no cut-off: always a result");
        let q = flipped.expect("no cut-off: always a result");
        // Witness relation and symmetry.
        prop_assert!((p.normal.norm() - 1.0).abs() < 1e-9);
        prop_assert!(((p.point_b - p.point_a) - p.distance * p.normal).norm() < 1e-9);
        prop_assert!((q.distance - p.distance).abs() < 1e-12 && (q.normal + p.normal).norm() < 1e-12);
        // point_b is on the box surface; point_a on the capsule's.
        prop_assert!(signed_distance_to_box(&p.point_b, &pose_b, &half).abs() < 1e-9);
        let axis = pose_a.rotation * Vec3::new(0.0, 0.0, half_length);
        let (c0, c1) = (pose_a.translation.vector - axis, pose_a.translation.vector + axis);
        let core_gap = |x: &Vec3| {
            let d = c1 - c0;
            let t = if d.norm_squared() > 0.0 { ((x - c0).dot(&d) / d.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
            (x - (c0 + t * d)).norm()
        };
        // (Where they overlap, a witness r from the core's deepest point may be nearer another.)
        if p.distance > 0.0 {
            prop_assert!((core_gap(&p.point_a) - radius).abs() < 1e-9);
        } else {
            prop_assert!(core_gap(&p.point_a) <= radius + 1e-9);
        }
        // Against a dense sampling of the core: min_t sd(x(t)) − r (sd is 1-Lipschitz, so the
        // sampled minimum is at most half a spacing above the true one).
        let n = 4000;
        let sampled = (0..=n)
            .map(|k| signed_distance_to_box(&(c0 + (k as f64 / n as f64) * (c1 - c0)), &pose_b, &half))
            .fold(f64::INFINITY, f64::min)
            - radius;
        let spacing = (c1 - c0).norm() / n as f64;
        prop_assert!(p.distance <= sampled + 1e-12, "{} > sampled {}", p.distance, sampled);
        let core_inside = sampled + radius < 0.0;
        if !core_inside {
            prop_assert!(p.distance >= sampled - 0.5 * spacing - 1e-12, "{} < sampled {}", p.distance, sampled);
        }
        // Against parry: equal to parry's tolerance, apart or overlapping. (The sampling above
        // bounds the depth from below only when the core is inside: the least separating
        // translation is at least the deepest point's depth.)
        let round: Box<dyn Shape> = if half_length == 0.0 {
            Box::new(Ball::new(radius))
        } else {
            Box::new(Capsule::new_z(half_length, radius))
        };
        let to_parry = |p: &Iso3| {
            let q = nalgebra::UnitQuaternion::from_rotation_matrix(&p.rotation);
            let c = q.as_ref().coords;
            let t = p.translation.vector;
            Pose::from_parts(Vector::new(t.x, t.y, t.z), Rotation::from_xyzw(c[0], c[1], c[2], c[3]).normalize())
        };
        // (Where parry's EPA fails on an overlap there is nothing to compare: the sampling above
        // still checks ours.)
        if let Ok(Some(c)) = query::contact(&to_parry(&pose_a), &*round, &to_parry(&pose_b), &Cuboid::new(Vector::new(half.x, half.y, half.z)), 10.0) {
            if p.distance + radius > 1e-6 {
                // Ours is a distance reached at a point of the core, so never below the true
                // one; parry's GJK stops within its tolerance (~1e-5 m) above it.
                prop_assert!(p.distance <= c.dist + 1e-9 && c.dist - p.distance < 1e-4, "parry {} vs {}", c.dist, p.distance);
            } else {
                // The core in the box: both are the least separating translation (EPA to its
                // tolerance, ~1e-5 m).
                prop_assert!((p.distance - c.dist).abs() < 1e-4, "depth {} vs parry's {}", -p.distance, -c.dist);
            }
        }
    }
}

#[test]
fn a_capsule_lying_on_a_face_is_witnessed_at_the_middle_of_its_overlap() {
    // A capsule along x, 2 cm above a box top, half of it over the box.
    let half = Vec3::new(0.2, 0.2, 0.1);
    let along_x = Rot3::from_axis_angle(&Vec3::y_axis(), std::f64::consts::FRAC_PI_2);
    let pose = iso(Vec3::new(0.2, 0.0, 0.1 + 0.05 + 0.02), along_x);
    let (p, _) = query_pair((pose, 0.05, 0.2), (Iso3::identity(), half));
    let p = p.unwrap();
    assert!((p.distance - 0.02).abs() < 1e-12, "{}", p.distance);
    // The overlap of core x ∈ [0, 0.4] with the box's x ∈ [−0.2, 0.2] is [0, 0.2].
    assert!((p.point_b - Vec3::new(0.1, 0.0, 0.1)).norm() < 1e-12, "{:?}", p.point_b);
    assert!((p.normal + Vec3::z()).norm() < 1e-12);
}

/// A capsule along a face but tilted off its plane by rounding (as forward kinematics leaves
/// it) is witnessed at the same middle: not at whichever end the sign of the tilt picks.
#[test]
fn a_capsule_tilted_by_rounding_is_witnessed_at_the_same_middle() {
    let half = Vec3::new(0.2, 0.2, 0.1);
    for tilt in [-1e-15, -3e-16, -1e-16, 1e-16, 3e-16, 1e-15] {
        let along_x = Rot3::from_axis_angle(&Vec3::y_axis(), tilt)
            * Rot3::from_axis_angle(&Vec3::x_axis(), tilt)
            * Rot3::from_axis_angle(&Vec3::y_axis(), std::f64::consts::FRAC_PI_2);
        let pose = iso(Vec3::new(0.2, 0.0, 0.1 + 0.05 + 0.02), along_x);
        let (p, _) = query_pair((pose, 0.05, 0.2), (Iso3::identity(), half));
        let p = p.unwrap();
        assert!((p.distance - 0.02).abs() < 1e-12, "tilt {tilt}: {}", p.distance);
        assert!(
            (p.point_b - Vec3::new(0.1, 0.0, 0.1)).norm() < 1e-9,
            "tilt {tilt}: {:?}",
            p.point_b
        );
    }
}

/// A core across a box's corner region is as deep as the least translation that separates it
/// (along an edge–segment axis), not as deep as its deepest point below a face.
#[test]
fn a_core_across_the_box_is_as_deep_as_its_least_separating_translation() {
    let half = Vec3::new(1.0, 1.0, 3.0);
    // Along the diagonal of the xy square, through the centre of a tall box: the deepest point
    // (the centre) is 1 below the side faces, but the core leaves only by √2, along (±1, ∓1, 0).
    let diagonal = Rot3::rotation_between(&Vec3::z(), &Vec3::new(1.0, 1.0, 0.0)).unwrap();
    let half_length = 0.9 * 2f64.sqrt();
    let (p, q) = query_pair(
        (iso(Vec3::zeros(), diagonal), 0.1, half_length),
        (Iso3::identity(), half),
    );
    let (p, q) = (p.unwrap(), q.unwrap());
    assert!((p.distance + 2f64.sqrt() + 0.1).abs() < 1e-12, "{}", p.distance);
    assert!((q.distance - p.distance).abs() < 1e-12);
    assert!(
        p.normal.z.abs() < 1e-12 && (p.normal.x + p.normal.y).abs() < 1e-12,
        "{:?}",
        p.normal
    );
    // Witnessed at the core's middle against a box edge along z.
    assert!(
        (p.point_b.x.abs() - 1.0).abs() < 1e-9 && (p.point_b.y.abs() - 1.0).abs() < 1e-9,
        "{:?}",
        p.point_b
    );
    assert!(((p.point_b - p.point_a) - p.distance * p.normal).norm() < 1e-9);
    // A point (sphere centre) inside: the nearest face, by the depth below it.
    let (p, _) = query_pair(
        (iso(Vec3::new(0.7, 0.2, -0.1), Rot3::identity()), 0.1, 0.0),
        (Iso3::identity(), half),
    );
    let p = p.unwrap();
    assert!((p.distance + 0.3 + 0.1).abs() < 1e-12, "{}", p.distance);
    assert!((p.normal + Vec3::x()).norm() < 1e-12, "{:?}", p.normal);
    assert!(
        (p.point_b - Vec3::new(1.0, 0.2, -0.1)).norm() < 1e-12,
        "{:?}",
        p.point_b
    );
}

/// A capsule of radius `r` around the core from `p0` to `p1`.
fn core(p0: Vec3, p1: Vec3) -> (Iso3, f64) {
    let d = p1 - p0;
    let rot = Rot3::rotation_between(&Vec3::z(), &d).unwrap_or_else(Rot3::identity);
    (iso(0.5 * (p0 + p1), rot), 0.5 * d.norm())
}

/// A core lying through a box, parallel to its top, in a coordinate plane (where the edge axes
/// equal face normals) and tilted by rounding: as deep as it is below the top, witnessed at the
/// middle of its stretch over the face (a case found by review; the witness was an end).
#[test]
fn a_core_lying_through_a_box_touches_at_the_middle_of_its_stretch() {
    let r = 0.01;
    let half = Vec3::new(0.2, 0.2, 0.1);
    for (z, distance) in [(0.05, -0.05 - r), (0.02, -0.08 - r)] {
        for tilt in [-1e-15, 0.0, 1e-15] {
            let (pose, hl) = core(Vec3::new(-0.3, 0.0, z), Vec3::new(0.1, 0.0, z + tilt));
            let p = query_pair((pose, r, hl), (Iso3::identity(), half)).0.unwrap();
            assert!(
                (p.distance - distance).abs() < 1e-12,
                "z {z} tilt {tilt}: {}",
                p.distance
            );
            assert!(
                (p.point_b - Vec3::new(-0.05, 0.0, 0.1)).norm() < 1e-9,
                "z {z} tilt {tilt}: {:?}",
                p.point_b
            );
            assert!(
                (p.normal + Vec3::z()).norm() < 1e-9,
                "z {z} tilt {tilt}: {:?}",
                p.normal
            );
        }
    }
}
