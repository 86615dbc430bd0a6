//! The distance gradient against central finite differences on COMAN: random configurations,
//! random velocity directions, shape pairs against a box obstacle and self pairs.

use std::sync::LazyLock;

use mcplan_geometry::{CollisionModel, ShapeRef, distance_gradient_into, proximity};
use mcplan_model::math::{Rot3, Vec3, iso};
use mcplan_model::shape::Geometry;
use mcplan_model::testing::{SplitMix64, random_configuration};
use mcplan_model::{Data, Model, configuration, forward_kinematics};
use nalgebra::{DVector, Matrix3xX};
use proptest::prelude::*;

static ROBOT: LazyLock<mcplan_robot::Robot> = LazyLock::new(|| mcplan_robot::builtin("coman").expect("coman"));

fn shapes(cm: &CollisionModel, link: &str) -> Vec<ShapeRef> {
    let s: Vec<ShapeRef> = cm.shapes_of_link(link).map(ShapeRef::Robot).collect();
    assert!(!s.is_empty(), "link {link} has no collision shapes");
    s
}

fn distance(model: &Model, cm: &CollisionModel, q: &DVector<f64>, a: ShapeRef, b: ShapeRef) -> f64 {
    let mut data = Data::new(model);
    let kin = forward_kinematics(model, &mut data, q).unwrap();
    proximity(cm, &kin, a, b, f64::INFINITY).unwrap().unwrap().distance
}

/// Checks row·v against the central difference of the distance along v, for one pair whose
/// distance passes `wanted`; returns whether it did.
fn check_pair_where(
    model: &Model,
    cm: &CollisionModel,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: ShapeRef,
    b: ShapeRef,
    wanted: impl Fn(f64) -> bool,
) -> bool {
    let mut data = Data::new(model);
    let kin = forward_kinematics(model, &mut data, q).unwrap();
    let p = proximity(cm, &kin, a, b, f64::INFINITY).unwrap().unwrap();
    if !wanted(p.distance) {
        return false;
    }
    let mut scratch = Matrix3xX::zeros(model.nv());
    let mut row = vec![0.0; model.nv()];
    distance_gradient_into(cm, &kin, a, b, &p, &mut scratch, &mut row);
    let analytic: f64 = row.iter().zip(v.iter()).map(|(r, x)| r * x).sum();
    let eps = 1e-5;
    let plus = configuration::integrate(model, q, &(v * eps)).unwrap();
    let minus = configuration::integrate(model, q, &(v * -eps)).unwrap();
    let fd = (distance(model, cm, &plus, a, b) - distance(model, cm, &minus, a, b)) / (2.0 * eps);
    assert!(
        (fd - analytic).abs() <= 1e-5 * (1.0 + analytic.abs()),
        "pair {a:?}/{b:?} at distance {}: finite difference {fd} vs gradient {analytic}",
        p.distance
    );
    true
}

/// A random configuration and velocity direction of COMAN, its collision model, and the left
/// forearm's capsule with its centre.
struct Setup {
    model: &'static Model,
    rng: SplitMix64,
    q: DVector<f64>,
    v: DVector<f64>,
    cm: CollisionModel,
    forearm: ShapeRef,
    centre: Vec3,
}

fn setup(seed: u64) -> Setup {
    let model = &ROBOT.model;
    let mut rng = SplitMix64::new(seed);
    let q = random_configuration(model, &mut rng);
    let v = DVector::from_fn(model.nv(), |_, _| rng.range(-1.0, 1.0)).normalize();
    let cm = CollisionModel::from_model(model).unwrap();
    let forearm = shapes(&cm, "LForearm")[0];
    let centre = {
        let mut data = Data::new(model);
        let kin = forward_kinematics(model, &mut data, &q).unwrap();
        cm.world_from_shape(&kin, forearm).translation.vector
    };
    Setup {
        model,
        rng,
        q,
        v,
        cm,
        forearm,
        centre,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn gradient_matches_finite_differences(seed in any::<u64>()) {
        let Setup { model, mut rng, q, v, mut cm, centre, .. } = setup(seed);
        // A box obstacle placed 2–20 cm beside the left forearm, randomly oriented.
        let dir = Vec3::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)).normalize();
        let half = Vec3::new(rng.range(0.05, 0.3), rng.range(0.05, 0.3), rng.range(0.05, 0.3));
        let rot = Rot3::from_euler_angles(rng.range(-3.0, 3.0), rng.range(-1.5, 1.5), rng.range(-3.0, 3.0));
        let place = centre + dir * (0.05 + half.norm() + rng.range(0.02, 0.2));
        let boxed = cm.add_obstacle("box", iso(place, rot), &Geometry::Box { half_extents: half }).unwrap();
        let boxed = ShapeRef::Obstacle(boxed);

        let mut pairs = Vec::new();
        for link in ["LForearm", "LElb", "LFoot"] {
            for s in shapes(&cm, link) {
                pairs.push((s, boxed));
                pairs.push((boxed, s));
            }
        }
        for (la, lb) in [("LForearm", "DWYTorso"), ("LElb", "Waist"), ("LForearm", "RForearm"), ("LForearm", "RFoot")] {
            pairs.extend(cm.link_pair_shapes(la, lb).unwrap());
        }
        // Pairs separated by more than 1 mm (the overlaps are the next test's).
        let apart = |d: f64| d > 1e-3;
        let checked = pairs.iter().filter(|(a, b)| check_pair_where(model, &cm, &q, &v, *a, *b, apart)).count();
        prop_assert!(checked > 0);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Overlapping a box (the closed-form capsule–box query, core outside or inside the box),
    /// the IK's clearance rows see the gradient of the depth they push out of.
    #[test]
    fn gradient_matches_finite_differences_in_overlap(seed in any::<u64>()) {
        let Setup { model, mut rng, q, v, mut cm, forearm, centre } = setup(seed);
        // A box whose face is within 2 cm of the forearm capsule's centre, on a random side: the
        // capsule (r 3.4 cm) overlaps it, by more than its radius where the core is inside.
        let half = Vec3::new(rng.range(0.05, 0.3), rng.range(0.05, 0.3), rng.range(0.05, 0.3));
        let rot = Rot3::from_euler_angles(rng.range(-3.0, 3.0), rng.range(-1.5, 1.5), rng.range(-3.0, 3.0));
        let axis = (rng.next_u64() % 3) as usize;
        let sign = if rng.next_u64().is_multiple_of(2) { 1.0 } else { -1.0 };
        let mut local = Vec3::zeros();
        local[axis] = sign * (half[axis] + rng.range(-0.02, 0.02));
        let place = centre - rot * local;
        let boxed = ShapeRef::Obstacle(cm.add_obstacle("box", iso(place, rot), &Geometry::Box { half_extents: half }).unwrap());
        let overlapping = |d: f64| d < -1e-3;
        let checked = check_pair_where(model, &cm, &q, &v, forearm, boxed, overlapping)
            | check_pair_where(model, &cm, &q, &v, boxed, forearm, overlapping);
        prop_assert!(checked, "the forearm does not overlap the box");
    }
}
