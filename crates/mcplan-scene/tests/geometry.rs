//! Surfaces and obstacles: bounds, clamping, projection and containment, axis-aligned and
//! yawed, checked against hand computations and brute-force rotated-rectangle tests.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, SQRT_2};

use mcplan_scene::{Obstacle, Scene, Surface, builtin};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;

fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
}

fn rect(center_xy: [f64; 2], half: [f64; 2], yaw: f64) -> Surface {
    Surface {
        name: "r.top".into(),
        height: 0.3,
        center_xy,
        half_extents_xy: Some(half),
        yaw,
        friction: 0.5,
    }
}

fn obstacle(center: [f64; 3], size: [f64; 3], yaw: f64) -> Obstacle {
    Obstacle {
        name: "o".into(),
        center,
        size,
        yaw,
        friction: 0.5,
    }
}

/// Signed distances of `p` inside the edge lines of a rectangle built from its corners,
/// counter-clockwise: all positive inside. Independent of the crate's frame transforms.
fn edge_distances(s: &Surface, margin: f64, p: [f64; 2]) -> [f64; 4] {
    let [a, b] = s.half_extents_xy.unwrap().map(|h| h - margin);
    let (u, v) = ([s.yaw.cos(), s.yaw.sin()], [-s.yaw.sin(), s.yaw.cos()]);
    let c = s.center_xy;
    let corner = |i: f64, j: f64| [c[0] + i * a * u[0] + j * b * v[0], c[1] + i * a * u[1] + j * b * v[1]];
    let k = [
        corner(-1.0, -1.0),
        corner(1.0, -1.0),
        corner(1.0, 1.0),
        corner(-1.0, 1.0),
    ];
    std::array::from_fn(|e| {
        let (p0, p1) = (k[e], k[(e + 1) % 4]);
        let (ex, ey) = (p1[0] - p0[0], p1[1] - p0[1]);
        (ex * (p[1] - p0[1]) - ey * (p[0] - p0[0])) / ex.hypot(ey)
    })
}

#[test]
fn scene_lists_ground_then_tops_and_finds_them_by_name() {
    let scene = builtin("thesis_simulation").unwrap();
    let names: Vec<String> = scene.surfaces().into_iter().map(|s| s.name).collect();
    assert_eq!(names, ["ground", "box.top"]);
    let ground = scene.surface("ground").unwrap();
    assert_eq!(ground.half_extents_xy, None);
    assert!(!ground.is_bounded());
    assert_eq!(ground.normal(), Vector3::z());
    assert_eq!(
        scene.surface("box"),
        scene.surface("box.top"),
        "bare obstacle name means its top"
    );
    let top = scene.surface("box.top").unwrap();
    assert_eq!(top.half_extents_xy, Some([0.4, 0.6]));
    assert_eq!(top.center_xy, [0.63, 0.0]);
    assert_eq!(top.normal(), Vector3::z());
    assert!(scene.surface("box.side").is_none());
    assert!(scene.surface("crate").is_none());
    assert!(scene.obstacle("crate").is_none());
}

#[test]
fn ground_is_unbounded() {
    let ground = builtin("thesis_simulation").unwrap().ground_surface();
    assert!(ground.contains_xy([1e6, -1e6], 10.0));
    assert_eq!(ground.clamp_xy([12.5, -3.0], 0.1), [12.5, -3.0]);
    assert_eq!(
        ground.project(&Vector3::new(2.0, 3.0, 0.4), 0.1),
        Vector3::new(2.0, 3.0, 0.0)
    );
    assert_eq!(ground.vertices_ccw(), None);
    assert_eq!(ground.height_above(&Vector3::new(0.0, 0.0, 0.4)), 0.4);
}

#[test]
fn axis_aligned_top_clamps_and_projects_inside_the_margin() {
    let top = builtin("thesis_simulation").unwrap().surface("box.top").unwrap();
    // x ∈ [0.23, 1.03], y ∈ [-0.6, 0.6]; shrunk by 0.05: x ∈ [0.28, 0.98], y ∈ [-0.55, 0.55].
    assert!(top.contains_xy([0.3, 0.0], 0.05));
    assert!(!top.contains_xy([0.25, 0.0], 0.05));
    assert!(top.contains_xy([0.25, 0.0], 0.0));
    assert!(top.contains_xy([0.23, 0.6], 0.0), "boundary included");
    assert!(!top.contains_xy([0.1, 0.0], 0.0));
    assert!(close(top.clamp_xy([0.0, 0.0], 0.05), [0.28, 0.0]));
    assert!(close(top.clamp_xy([2.0, -2.0], 0.05), [0.98, -0.55]));
    assert_eq!(top.clamp_xy([0.5, 0.1], 0.05), [0.5, 0.1], "inside points stay put");
    let p = top.project(&Vector3::new(0.1, 0.7, 0.5), 0.05);
    assert!((p - Vector3::new(0.28, 0.55, 0.275)).norm() < 1e-12);
    // A margin wider than the half depth collapses that side to the centre line.
    assert!(close(top.clamp_xy([0.0, 0.2], 0.5), [0.63, 0.1]));
    assert!(!top.contains_xy([0.63, 0.0], 0.5));
}

#[test]
fn yawed_top_clamps_onto_its_rotated_edge() {
    // A 2 × 2 square turned 45°: corners at (±√2, 0), (0, ±√2).
    let s = rect([0.0, 0.0], [1.0, 1.0], FRAC_PI_4);
    assert!(
        s.contains_xy([1.3, 0.0], 0.0),
        "inside the diamond, outside the unturned square's x"
    );
    assert!(
        !s.contains_xy([0.8, 0.8], 0.0),
        "inside the unturned square, outside the diamond"
    );
    // Straight out from the middle of an edge: lands on the edge midpoint.
    assert!(close(s.clamp_xy([2.0, 2.0], 0.0), [FRAC_PI_4.cos(), FRAC_PI_4.sin()]));
    // Beyond a corner: lands on the corner.
    assert!(close(s.clamp_xy([3.0, 0.0], 0.0), [SQRT_2, 0.0]));
    // With a margin: the edge moves inward by the margin along its normal.
    let m = 0.2;
    let q = s.clamp_xy([2.0, 2.0], m);
    assert!(close(q, [(1.0 - m) * FRAC_PI_4.cos(), (1.0 - m) * FRAC_PI_4.sin()]));
    // A non-square box turned 90°: its 0.8 depth now runs along world y.
    let t = rect([1.0, 0.0], [0.4, 0.6], FRAC_PI_2);
    assert!(close(t.clamp_xy([1.0, 2.0], 0.0), [1.0, 0.4]));
    assert!(close(t.clamp_xy([3.0, 3.0], 0.0), [1.6, 0.4]));
    assert!(t.contains_xy([1.55, 0.0], 0.0) && !t.contains_xy([1.0, 0.45], 0.0));
    let p = t.project(&Vector3::new(3.0, 3.0, -1.0), 0.0);
    assert!((p - Vector3::new(1.6, 0.4, 0.3)).norm() < 1e-12);
}

#[test]
fn vertices_run_counter_clockwise_around_the_rectangle() {
    let s = rect([0.5, -0.2], [0.4, 0.6], 0.7);
    let v = s.vertices_ccw().unwrap();
    let area2: f64 = (0..4)
        .map(|i| v[i][0] * v[(i + 1) % 4][1] - v[(i + 1) % 4][0] * v[i][1])
        .sum();
    assert!((area2 / 2.0 - 0.8 * 1.2).abs() < 1e-12, "positive area {}", area2 / 2.0);
    for c in v {
        assert!(s.contains_xy(c, -1e-12) && !s.contains_xy(c, 1e-9));
    }
    let axis_aligned = rect([0.0, 0.0], [1.0, 2.0], 0.0).vertices_ccw().unwrap();
    assert_eq!(axis_aligned, [[-1.0, -2.0], [1.0, -2.0], [1.0, 2.0], [-1.0, 2.0]]);
}

#[test]
fn surface_frame_sits_on_the_plane_along_the_sides() {
    let s = rect([0.5, -0.2], [0.4, 0.6], FRAC_PI_2);
    let f = s.world_from_surface();
    let corner = f * Point3::new(0.4, 0.6, 0.0);
    assert!((corner - Point3::new(-0.1, 0.2, 0.3)).norm() < 1e-12);
    assert!((f.rotation * Vector3::z() - s.normal()).norm() < 1e-12);
}

#[test]
fn obstacle_frame_and_shape() {
    let o = obstacle([1.0, 2.0, 0.5], [2.0, 0.2, 1.0], FRAC_PI_2);
    assert_eq!(o.half_extents(), Vector3::new(1.0, 0.1, 0.5));
    assert_eq!(
        o.geometry(),
        mcplan_math::geometry::Geometry::Box {
            half_extents: Vector3::new(1.0, 0.1, 0.5)
        }
    );
    let corner = o.world_from_box() * Point3::new(1.0, 0.1, 0.5);
    assert!((corner - Point3::new(0.9, 3.0, 1.0)).norm() < 1e-12);
    let top = o.top();
    assert_eq!(top.name, "o.top");
    assert_eq!(top.height, 1.0);
    assert_eq!(top.yaw, FRAC_PI_2);
    assert_eq!(o.bottom_height(), 0.0);
}

#[test]
fn yawed_obstacle_contains_points_along_its_turned_axes() {
    // 2 m long along its own x, turned 90°: the long side runs along world y.
    let o = obstacle([0.0, 0.0, 0.5], [2.0, 0.2, 1.0], FRAC_PI_2);
    assert!(o.contains(&Vector3::new(0.0, 0.9, 0.5), 0.0));
    assert!(!o.contains(&Vector3::new(0.9, 0.0, 0.5), 0.0));
    assert!(!o.contains(&Vector3::new(0.15, 0.0, 0.5), 0.0));
    assert!(o.contains(&Vector3::new(0.15, 0.0, 0.5), 0.1), "inside when inflated");
    assert!(!o.contains(&Vector3::new(0.0, 0.0, 1.05), 0.0));
    assert!(o.contains(&Vector3::new(0.0, 0.0, 1.05), 0.1));
    assert!(
        !o.contains(&Vector3::new(0.0, 0.95, 0.5), -0.1),
        "a negative margin shrinks"
    );
    assert!(o.footprint_contains_xy([0.0, 0.9], 0.0));
    assert!(!o.footprint_contains_xy([0.9, 0.0], 0.0));
    assert!(o.footprint_contains_xy([0.15, 0.0], 0.1));
    // 45°: a 2 × 2 × 2 cube's diamond footprint.
    let d = obstacle([0.0, 0.0, 1.0], [2.0, 2.0, 2.0], FRAC_PI_4);
    assert!(d.contains(&Vector3::new(1.3, 0.0, 1.0), 0.0));
    assert!(!d.contains(&Vector3::new(0.8, 0.8, 1.0), 0.0));
}

#[test]
fn start_pose_is_planar_on_the_ground() {
    let mut scene: Scene = builtin("thesis_simulation").unwrap();
    scene.start.base_xy = [-0.3, 0.2];
    scene.start.yaw = FRAC_PI_2;
    scene.ground.height = 0.1;
    let w = scene.world_from_start();
    assert!((w.translation.vector - Vector3::new(-0.3, 0.2, 0.1)).norm() < 1e-12);
    assert!(
        (w.rotation * Vector3::x() - Vector3::y()).norm() < 1e-12,
        "yaw 90° faces +y"
    );
    assert_eq!(
        builtin("experiment_025").unwrap().world_from_start(),
        nalgebra::IsometryMatrix3::identity()
    );
}

#[test]
fn with_obstacle_height_keeps_footprint_and_stands_on_the_ground() {
    let scene = builtin("thesis_simulation").unwrap();
    let taller = scene.with_obstacle_height("box", 0.31).unwrap();
    let experiment = builtin("experiment_031").unwrap();
    assert_eq!(taller.obstacles, experiment.obstacles, "the 0.31 m experiment's box");
    assert_eq!((&taller.ground, &taller.start), (&experiment.ground, &experiment.start));
    let b = taller.obstacle("box").unwrap();
    assert_eq!(b.size[2], 0.31);
    assert!(b.bottom_height().abs() < 1e-12);
    assert_eq!(&b.size[..2], &[0.8, 1.2]);
    assert_eq!(&b.center[..2], &[0.63, 0.0]);
    assert!((taller.surface("box.top").unwrap().height - 0.31).abs() < 1e-12);
    assert_eq!(
        scene.obstacle("box").unwrap().size[2],
        0.275,
        "the original is unchanged"
    );

    let mut raised = scene.clone();
    raised.ground.height = 0.5;
    raised.obstacles[0].center[2] += 0.5;
    let b = raised.with_obstacle_height("box", 0.1).unwrap().obstacles[0].clone();
    assert!((b.center[2] - 0.55).abs() < 1e-12 && (b.top_height() - 0.6).abs() < 1e-12);

    let e = scene.with_obstacle_height("crate", 0.3).unwrap_err();
    assert_eq!(e.to_string(), r#"scene: no obstacle named "crate""#);
    for bad in [0.0, -0.1, f64::NAN] {
        let e = scene.with_obstacle_height("box", bad).unwrap_err().to_string();
        assert!(e.contains(r#"obstacle "box" size[2]"#), "{e}");
    }
}

fn surface_strategy() -> impl Strategy<Value = Surface> {
    ((-2.0..2.0, -2.0..2.0), (0.05..1.0, 0.05..1.0), -7.0..7.0f64)
        .prop_map(|((cx, cy), (hx, hy), yaw)| rect([cx, cy], [hx, hy], yaw))
}

proptest! {
    #[test]
    fn contains_xy_agrees_with_a_brute_force_rotated_rectangle(
        s in surface_strategy(),
        p in (-4.0..4.0, -4.0..4.0f64),
        margin in -0.1..0.04f64,
    ) {
        let p = [p.0, p.1];
        let d = edge_distances(&s, margin, p);
        let inside = d.iter().all(|&d| d >= 0.0);
        prop_assume!(d.iter().all(|d| d.abs() > 1e-9));
        prop_assert_eq!(s.contains_xy(p, margin), inside);
    }

    #[test]
    fn clamp_xy_gives_the_closest_point_of_the_shrunk_rectangle(
        s in surface_strategy(),
        p in (-4.0..4.0, -4.0..4.0f64),
        margin in 0.0..0.04f64,
        others in prop::collection::vec((-1.0..=1.0, -1.0..=1.0f64), 32),
    ) {
        let p = [p.0, p.1];
        let q = s.clamp_xy(p, margin);
        prop_assert!(s.contains_xy(q, margin - 1e-9), "clamped point {:?} inside", q);
        if s.contains_xy(p, margin) {
            prop_assert!(close(p, q));
        } else {
            prop_assert!(!s.contains_xy(q, margin + 1e-9), "clamped point {:?} on the boundary", q);
        }
        // No point of the shrunk rectangle is closer to p.
        let [a, b] = s.half_extents_xy.unwrap().map(|h| h - margin);
        let (c, sn) = (s.yaw.cos(), s.yaw.sin());
        let dq = (p[0] - q[0]).hypot(p[1] - q[1]);
        for (i, j) in others {
            let (i, j): (f64, f64) = (i, j);
            let r: [f64; 2] = [s.center_xy[0] + i * a * c - j * b * sn, s.center_xy[1] + i * a * sn + j * b * c];
            prop_assert!(dq <= (p[0] - r[0]).hypot(p[1] - r[1]) + 1e-12);
        }
        let projected = s.project(&Vector3::new(p[0], p[1], 5.0), margin);
        prop_assert!(close([projected.x, projected.y], q) && projected.z == s.height);
    }

    #[test]
    fn obstacle_top_and_footprint_agree(
        s in surface_strategy(),
        p in (-4.0..4.0, -4.0..4.0f64),
        margin in -0.1..0.04f64,
    ) {
        let [hx, hy] = s.half_extents_xy.unwrap();
        let o = obstacle([s.center_xy[0], s.center_xy[1], 0.25], [2.0 * hx, 2.0 * hy, 0.5], s.yaw);
        let p = [p.0, p.1];
        prop_assume!(edge_distances(&s, margin, p).iter().all(|d| d.abs() > 1e-9));
        prop_assert_eq!(o.top().contains_xy(p, margin), s.contains_xy(p, margin));
        prop_assert_eq!(o.footprint_contains_xy(p, -margin), s.contains_xy(p, margin));
        prop_assert_eq!(o.contains(&Vector3::new(p[0], p[1], 0.25), -margin), s.contains_xy(p, margin));
    }
}
