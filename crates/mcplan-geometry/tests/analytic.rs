//! Distances and witness points against closed-form values, separated and penetrating, and
//! the normal convention (from `a` towards `b`).

use mcplan_geometry::{CollisionModel, Proximity, ShapeRef, distance_gradient_into, proximity};
use mcplan_model::math::{Iso3, Rot3, Vec3, iso};
use mcplan_model::shape::Geometry;
use mcplan_model::{Data, RootJoint, UrdfOptions, forward_kinematics, model_from_urdf};
use nalgebra::{DVector, Matrix3xX};

/// A fixed base with one prismatic joint along x moving a sphere (r = 0.1) at z = 0.5.
const SLIDER: &str = r#"<robot name="slider">
  <link name="base"/>
  <link name="slider">
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
    <collision><origin xyz="0 0 0.5"/><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="x" type="prismatic"><parent link="base"/><child link="slider"/>
    <axis xyz="1 0 0"/><limit lower="-5" upper="5" effort="1" velocity="1"/></joint>
</robot>"#;

fn slider() -> mcplan_model::Model {
    let options = UrdfOptions {
        root: RootJoint::Fixed(Iso3::identity()),
        cylinders_as_capsules: false,
    };
    model_from_urdf(SLIDER, &options, None).expect("slider URDF")
}

/// A scene of obstacles only: every query is pure geometry.
struct Scene {
    model: mcplan_model::Model,
    cm: CollisionModel,
}

impl Scene {
    fn new() -> Self {
        let model = slider();
        let cm = CollisionModel::from_model(&model).unwrap();
        Self { model, cm }
    }

    fn add(&mut self, name: &str, pose: Iso3, g: Geometry) -> ShapeRef {
        ShapeRef::Obstacle(self.cm.add_obstacle(name, pose, &g).unwrap())
    }

    fn query(&self, a: ShapeRef, b: ShapeRef, max_distance: f64) -> Option<Proximity> {
        let mut data = Data::new(&self.model);
        let q = DVector::zeros(self.model.nq());
        let kin = forward_kinematics(&self.model, &mut data, &q).unwrap();
        proximity(&self.cm, &kin, a, b, max_distance).unwrap()
    }
}

/// A fixed, generic rotation + translation applied to whole scenes.
fn world() -> Iso3 {
    iso(Vec3::new(0.3, -0.7, 1.1), Rot3::from_euler_angles(0.4, -0.9, 2.1))
}

fn at(t: Vec3) -> Iso3 {
    iso(t, Rot3::identity())
}

fn close(a: &Vec3, b: &Vec3, tol: f64) -> bool {
    (a - b).norm() <= tol
}

#[track_caller]
fn check(p: &Proximity, distance: f64, point_a: Vec3, point_b: Vec3, normal: Vec3, tol: f64) {
    assert!(
        (p.distance - distance).abs() <= tol,
        "distance {} vs {distance}",
        p.distance
    );
    assert!(
        close(&p.point_a, &point_a, tol),
        "point_a {:?} vs {point_a:?}",
        p.point_a
    );
    assert!(
        close(&p.point_b, &point_b, tol),
        "point_b {:?} vs {point_b:?}",
        p.point_b
    );
    assert!(close(&p.normal, &normal, tol), "normal {:?} vs {normal:?}", p.normal);
    assert!((p.normal.norm() - 1.0).abs() < 1e-12);
    // The witness relation, separated or penetrating.
    assert!(close(&(p.point_b - p.point_a), &(p.distance * p.normal), tol));
}

#[test]
fn sphere_sphere_separated_penetrating_and_cutoff() {
    let u = Vec3::new(1.0, 2.0, -2.0) / 3.0;
    let ca = Vec3::new(0.1, -0.2, 0.3);
    for (gap, name) in [(1.0, "far"), (0.4, "deep")] {
        let mut s = Scene::new();
        let a = s.add(&format!("a_{name}"), at(ca), Geometry::Sphere { radius: 0.3 });
        let b = s.add(&format!("b_{name}"), at(ca + gap * u), Geometry::Sphere { radius: 0.2 });
        let d = gap - 0.5;
        let p = s.query(a, b, f64::INFINITY).unwrap();
        check(&p, d, ca + 0.3 * u, ca + (gap - 0.2) * u, u, 1e-12);
        // Swapping the shapes swaps the witnesses and flips the normal.
        let q = s.query(b, a, f64::INFINITY).unwrap();
        check(&q, d, ca + (gap - 0.2) * u, ca + 0.3 * u, -u, 1e-12);
        assert!(s.query(a, b, d - 1e-3).is_none());
        assert!(s.query(a, b, d + 1e-3).is_some());
    }
}

#[test]
fn sphere_box_face_corner_and_inside() {
    let w = world();
    let half = Vec3::new(0.5, 0.3, 0.2);
    let r = 0.15;
    let x = w.rotation * Vec3::x();
    // (sphere centre in the box frame, distance, closest point on the box, box-frame normal)
    let corner = Vec3::new(0.3, 0.3, 0.3);
    let cases = [
        (
            Vec3::new(0.9, 0.1, -0.05),
            0.4 - r,
            Vec3::new(0.5, 0.1, -0.05),
            -Vec3::x(),
        ),
        (
            Vec3::new(0.8, 0.6, 0.5),
            corner.norm() - r,
            Vec3::new(0.5, 0.3, 0.2),
            -corner.normalize(),
        ),
        (
            Vec3::new(0.45, 0.0, 0.0),
            -(0.05 + r),
            Vec3::new(0.5, 0.0, 0.0),
            -Vec3::x(),
        ),
    ];
    for (k, (c, d, on_box, n)) in cases.into_iter().enumerate() {
        let mut s = Scene::new();
        let sphere = s.add(&format!("s{k}"), w * at(c), Geometry::Sphere { radius: r });
        let cuboid = s.add(&format!("b{k}"), w, Geometry::Box { half_extents: half });
        let p = s.query(sphere, cuboid, 1.0).unwrap();
        let n_world = w.rotation * n;
        let c_world = w * nalgebra::Point3::from(c);
        let b_world = w * nalgebra::Point3::from(on_box);
        check(&p, d, c_world.coords + r * n_world, b_world.coords, n_world, 1e-9);
        let q = s.query(cuboid, sphere, 1.0).unwrap();
        check(&q, d, b_world.coords, c_world.coords + r * n_world, -n_world, 1e-9);
        if k == 0 {
            assert!(n_world.dot(&x) < -0.999);
        }
    }
}

#[test]
fn capsule_capsule_side_penetrating_and_end_cap() {
    let w = world();
    let along_x = Rot3::from_axis_angle(&Vec3::y_axis(), std::f64::consts::FRAC_PI_2);
    let a_geom = Geometry::Capsule {
        radius: 0.1,
        half_length: 0.5,
    };
    let b_geom = Geometry::Capsule {
        radius: 0.05,
        half_length: 0.4,
    };
    // B runs along x at height z = 0.3, offset in y; A runs along z through the origin.
    let y = Vec3::y();
    let cases = [
        (
            Vec3::new(0.1, 0.5, 0.3),
            0.35,
            Vec3::new(0.0, 0.1, 0.3),
            Vec3::new(0.0, 0.45, 0.3),
            y,
        ),
        (
            Vec3::new(0.1, 0.12, 0.3),
            -0.03,
            Vec3::new(0.0, 0.1, 0.3),
            Vec3::new(0.0, 0.07, 0.3),
            y,
        ),
    ];
    for (k, (cb, d, pa, pb, n)) in cases.into_iter().enumerate() {
        let mut s = Scene::new();
        let a = s.add(&format!("a{k}"), w, a_geom.clone());
        let b = s.add(&format!("b{k}"), w * iso(cb, along_x), b_geom.clone());
        let p = s.query(a, b, 1.0).unwrap();
        let tw = |v: Vec3| (w * nalgebra::Point3::from(v)).coords;
        check(&p, d, tw(pa), tw(pb), w.rotation * n, 1e-12);
    }
    // End cap of A (top at z = 0.5) against the near end of B (x from 0.1 to 0.5 at z = 1.2).
    let mut s = Scene::new();
    let a = s.add("a", w, a_geom);
    let b = s.add(
        "b",
        w * iso(Vec3::new(0.3, 0.0, 1.2), along_x),
        Geometry::Capsule {
            radius: 0.05,
            half_length: 0.2,
        },
    );
    let core = Vec3::new(0.1, 0.0, 0.7);
    let n = core.normalize();
    let p = s.query(a, b, 2.0).unwrap();
    let tw = |v: Vec3| (w * nalgebra::Point3::from(v)).coords;
    check(
        &p,
        core.norm() - 0.15,
        tw(Vec3::new(0.0, 0.0, 0.5) + 0.1 * n),
        tw(Vec3::new(0.1, 0.0, 1.2) - 0.05 * n),
        w.rotation * n,
        1e-12,
    );
}

#[test]
fn capsule_box_separated_tilted_and_penetrating() {
    let w = world();
    let half = Vec3::new(0.5, 0.5, 0.2);
    let capsule = Geometry::Capsule {
        radius: 0.1,
        half_length: 0.3,
    };
    let tilt = Rot3::from_axis_angle(&Vec3::y_axis(), 30f64.to_radians());
    let low_end = Vec3::new(0.0, 0.0, 1.0) - tilt * Vec3::new(0.0, 0.0, 0.3);
    let cases = [
        (
            iso(Vec3::new(0.0, 0.0, 1.0), Rot3::identity()),
            Vec3::new(0.0, 0.0, 0.7),
        ),
        (iso(Vec3::new(0.0, 0.0, 1.0), tilt), low_end),
        (
            iso(Vec3::new(0.1, -0.2, 0.45), Rot3::identity()),
            Vec3::new(0.1, -0.2, 0.15),
        ),
    ];
    let tw = |v: Vec3| (w * nalgebra::Point3::from(v)).coords;
    for (k, (pose, core_point)) in cases.into_iter().enumerate() {
        let mut s = Scene::new();
        let c = s.add(&format!("c{k}"), w * pose, capsule.clone());
        let b = s.add(&format!("b{k}"), w, Geometry::Box { half_extents: half });
        let d = core_point.z - 0.2 - 0.1;
        let n = w.rotation * -Vec3::z();
        let on_box = Vec3::new(core_point.x, core_point.y, 0.2);
        let p = s.query(c, b, 1.0).unwrap();
        check(&p, d, tw(core_point - 0.1 * Vec3::z()), tw(on_box), n, 1e-7);
        let q = s.query(b, c, 1.0).unwrap();
        check(&q, d, tw(on_box), tw(core_point - 0.1 * Vec3::z()), -n, 1e-7);
    }
}

#[test]
fn cylinder_runs_along_z() {
    let w = world();
    let mut s = Scene::new();
    let cyl = s.add(
        "cyl",
        w,
        Geometry::Cylinder {
            radius: 0.2,
            half_length: 0.5,
        },
    );
    let above = s.add(
        "above",
        w * at(Vec3::new(0.05, 0.0, 0.9)),
        Geometry::Sphere { radius: 0.1 },
    );
    let beside = s.add(
        "beside",
        w * at(Vec3::new(0.6, 0.0, 0.3)),
        Geometry::Sphere { radius: 0.1 },
    );
    let p = s.query(cyl, above, 2.0).unwrap();
    assert!((p.distance - 0.3).abs() < 1e-9, "{p:?}");
    assert!(close(&p.normal, &(w.rotation * Vec3::z()), 1e-9));
    let p = s.query(cyl, beside, 2.0).unwrap();
    assert!((p.distance - 0.3).abs() < 1e-9, "{p:?}");
    assert!(close(&p.normal, &(w.rotation * Vec3::x()), 1e-9));
}

#[test]
fn box_box_distance_and_normal() {
    let w = world();
    let mut s = Scene::new();
    let a = s.add(
        "a",
        w,
        Geometry::Box {
            half_extents: Vec3::new(0.2, 0.2, 0.2),
        },
    );
    let b = s.add(
        "b",
        w * at(Vec3::new(0.0, 0.75, 0.05)),
        Geometry::Box {
            half_extents: Vec3::new(0.1, 0.3, 0.1),
        },
    );
    let p = s.query(a, b, 1.0).unwrap();
    assert!((p.distance - 0.25).abs() < 1e-9, "{p:?}");
    assert!(close(&p.normal, &(w.rotation * Vec3::y()), 1e-9));
    let deep = s.add(
        "deep",
        w * at(Vec3::new(0.0, 0.45, 0.0)),
        Geometry::Box {
            half_extents: Vec3::new(0.1, 0.3, 0.1),
        },
    );
    let p = s.query(a, deep, 1.0).unwrap();
    assert!((p.distance + 0.05).abs() < 1e-9, "{p:?}");
    assert!(close(&p.normal, &(w.rotation * Vec3::y()), 1e-9));
}

#[test]
fn robot_shape_moves_with_its_body_and_gradient_sign() {
    let model = slider();
    let mut cm = CollisionModel::from_model(&model).unwrap();
    assert_eq!(cm.robot_shapes().len(), 1);
    let ball = ShapeRef::Robot(cm.shapes_of_link("slider").next().unwrap());
    let wall = ShapeRef::Obstacle(
        cm.add_obstacle(
            "wall",
            at(Vec3::new(2.0, 0.0, 0.5)),
            &Geometry::Box {
                half_extents: Vec3::new(0.1, 1.0, 1.0),
            },
        )
        .unwrap(),
    );
    assert_eq!(
        cm.obstacle_id("wall"),
        Some(match wall {
            ShapeRef::Obstacle(id) => id,
            ShapeRef::Robot(_) => unreachable!(),
        })
    );
    let mut data = Data::new(&model);
    let q = DVector::from_element(1, 0.3);
    let kin = forward_kinematics(&model, &mut data, &q).unwrap();
    let pose = cm.world_from_shape(&kin, ball);
    assert!(close(&pose.translation.vector, &Vec3::new(0.3, 0.0, 0.5), 1e-15));
    let mut scratch = Matrix3xX::zeros(model.nv());
    let mut row = vec![0.0; model.nv()];
    for (a, b) in [(ball, wall), (wall, ball)] {
        let p = proximity(&cm, &kin, a, b, 5.0).unwrap().unwrap();
        assert!((p.distance - 1.5).abs() < 1e-12);
        distance_gradient_into(&cm, &kin, a, b, &p, &mut scratch, &mut row);
        // Sliding towards the wall closes the gap one for one.
        assert!((row[0] + 1.0).abs() < 1e-12, "{row:?}");
    }
}

#[test]
fn collision_model_is_shareable_across_threads() {
    fn shareable<T: Send + Sync + Clone>() {}
    shareable::<CollisionModel>();
    shareable::<Proximity>();
}

/// The early rejections never drop a pair that is within `max_distance`: capsules scattered
/// around a large flat box (the ground slab's shape, whose bounding sphere rejects nothing)
/// are reported exactly when their distance, queried without a cut-off, is within it.
#[test]
fn cut_off_queries_agree_with_the_exact_distance_around_a_large_box() {
    let mut rng = mcplan_model::testing::SplitMix64::new(17);
    let half = Vec3::new(5.0, 5.0, 0.5);
    let mut near = 0;
    for k in 0..400 {
        let mut s = Scene::new();
        let b = s.add(&format!("slab{k}"), world(), Geometry::Box { half_extents: half });
        let centre = Vec3::new(rng.range(-5.5, 5.5), rng.range(-5.5, 5.5), rng.range(0.3, 0.9));
        let tilt = Rot3::from_euler_angles(rng.range(-1.5, 1.5), rng.range(-1.5, 1.5), 0.0);
        let capsule = Geometry::Capsule {
            radius: rng.range(0.02, 0.08),
            half_length: rng.range(0.0, 0.15),
        };
        let c = s.add(&format!("c{k}"), world() * iso(centre, tilt), capsule);
        let exact = s.query(c, b, f64::INFINITY).unwrap().distance;
        let cut = rng.range(0.0, 0.3);
        for (x, y) in [(c, b), (b, c)] {
            let got = s.query(x, y, cut);
            assert_eq!(got.is_some(), exact <= cut, "case {k}: distance {exact}, cut-off {cut}");
            if let Some(p) = got {
                assert!((p.distance - exact).abs() < 1e-9, "case {k}");
            }
        }
        near += usize::from(exact <= cut);
    }
    // Both sides of the cut-off were exercised.
    assert!(near > 40 && near < 360, "{near}");
}
