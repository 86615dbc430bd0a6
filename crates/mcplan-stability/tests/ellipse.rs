//! The support ellipses: the least-squares fit (optimal, similarity-covariant, exact on a
//! square, recovering an ellipse from its polygon), the inscribed one (inscribed, tight), foci
//! and string length, degenerate supports for both.

use mcplan_stability::{EllipseFit, SupportEllipse, SupportPolygon};
use nalgebra::Vector2;
use proptest::prelude::*;

fn boundary(e: &SupportEllipse, k: usize) -> Vec<Vector2<f64>> {
    let (ca, sa) = (e.angle.cos(), e.angle.sin());
    (0..k)
        .map(|i| {
            let t = i as f64 / k as f64 * std::f64::consts::TAU;
            let (x, y) = (e.semi_axes[0] * t.cos(), e.semi_axes[1] * t.sin());
            e.center + Vector2::new(ca * x - sa * y, sa * x + ca * y)
        })
        .collect()
}

#[test]
fn a_rectangle_gets_its_inscribed_axis_aligned_ellipse() {
    let p = SupportPolygon::from_points(
        &[(1.0, 0.5), (-1.0, 0.5), (-1.0, -0.5), (1.0, -0.5)].map(|(x, y)| Vector2::new(x, y)),
    );
    let e = SupportEllipse::inscribed(&p).unwrap();
    assert!(
        (e.semi_axes[0] - 1.0).abs() < 1e-12 && (e.semi_axes[1] - 0.5).abs() < 1e-12,
        "{e:?}"
    );
    assert!(e.center.norm() < 1e-12);
    assert!(e.angle.sin().abs() < 1e-12);
    let c = (1.0f64 - 0.25).sqrt();
    let f = e.foci();
    assert!(((f[0] - f[1]).norm() - 2.0 * c).abs() < 1e-12);
    assert!((e.string_length() - 2.0).abs() < 1e-12);
    assert!(e.contains(&Vector2::new(0.9, 0.0), 0.0) && !e.contains(&Vector2::new(0.9, 0.4), 0.0));
}

#[test]
fn degenerate_supports_give_no_nan() {
    for fit in [EllipseFit::LeastSquares, EllipseFit::Inscribed] {
        let seg = SupportPolygon::from_points(&[Vector2::new(0.0, 0.0), Vector2::new(0.4, 0.3)]);
        let e = SupportEllipse::fit(&seg, fit).unwrap();
        assert_eq!(e.semi_axes[1], 0.0);
        assert!((e.semi_axes[0] - 0.25).abs() < 1e-12);
        assert!(e.foci().iter().all(|f| f.iter().all(|v| v.is_finite())));
        assert!(e.contains(&Vector2::new(0.2, 0.15), 1e-12));
        assert!(!e.contains(&Vector2::new(0.2, 0.25), 1e-6));
        let point = SupportEllipse::fit(&SupportPolygon::from_points(&[Vector2::new(0.1, 0.2)]), fit).unwrap();
        assert_eq!(point.semi_axes, [0.0, 0.0]);
        assert!(point.contains(&Vector2::new(0.1, 0.2), 1e-12));
        // Collinear points are a segment.
        let line = SupportPolygon::from_points(&[0.0, 0.1, 0.3].map(|x| Vector2::new(x, 2.0 * x)));
        let e = SupportEllipse::fit(&line, fit).unwrap();
        assert!(e.semi_axes.iter().all(|a| a.is_finite()) && e.semi_axes[1] == 0.0);
        assert!(SupportEllipse::fit(&SupportPolygon::from_points(&[]), fit).is_none());
        // A sliver: an ellipse or none, never NaN.
        let sliver =
            SupportPolygon::from_points(&[(0.0, 0.0), (1.0, 1e-9), (2.0, 0.0)].map(|(x, y)| Vector2::new(x, y)));
        if let Some(e) = SupportEllipse::fit(&sliver, fit) {
            assert!(
                e.center
                    .iter()
                    .chain(&e.semi_axes)
                    .chain([&e.angle])
                    .all(|x| x.is_finite()),
                "{e:?}"
            );
        }
    }
}

/// A square of half-width h: by symmetry the least-squares conic is x² + y² − ρ with ρ the
/// boundary's mean squared radius, h² (1 + 1/3).
#[test]
fn a_square_gets_the_circle_of_its_boundarys_mean_squared_radius() {
    let h = 0.3;
    let p =
        SupportPolygon::from_points(&[(h, h), (-h, h), (-h, -h), (h, -h)].map(|(x, y)| Vector2::new(x + 2.0, y - 1.0)));
    let e = SupportEllipse::least_squares(&p).unwrap();
    let r = h * (4.0f64 / 3.0).sqrt();
    assert!(
        (e.semi_axes[0] - r).abs() < 1e-12 && (e.semi_axes[1] - r).abs() < 1e-12,
        "{e:?}"
    );
    assert!((e.center - Vector2::new(2.0, -1.0)).norm() < 1e-12);
    // Between the inscribed and the circumscribed circle: it leaves the square at the edges'
    // middles, where the inscribed one touches.
    let inscribed = SupportEllipse::inscribed(&p).unwrap();
    assert!((inscribed.semi_axes[0] - h).abs() < 1e-12);
    assert!(r > h && r < h * 2f64.sqrt());
}

/// An ellipse's inscribed polygon gives the ellipse back, the finer the closer; at 20 000
/// vertices the boundary lies on a conic to rounding (the reduced scatter is singular) and the
/// fit still stands.
#[test]
fn an_ellipses_fine_polygon_gives_back_the_ellipse() {
    let turned = SupportEllipse {
        center: Vector2::new(0.4, -0.2),
        semi_axes: [0.3, 0.12],
        angle: 0.7,
    };
    let level = SupportEllipse { angle: 0.0, ..turned };
    for (truth, n, tolerance) in [(turned, 400, 1e-4), (level, 20_000, 1e-7)] {
        let p = SupportPolygon::from_points(&boundary(&truth, n));
        let e = SupportEllipse::least_squares(&p).unwrap_or_else(|| panic!("{n} vertices: no ellipse"));
        assert!((e.center - truth.center).norm() < tolerance, "{n}: {e:?}");
        for k in 0..2 {
            assert!((e.semi_axes[k] - truth.semi_axes[k]).abs() < tolerance, "{n}: {e:?}");
        }
        assert!((e.angle - truth.angle).abs() < 10.0 * tolerance, "{n}: {e:?}");
    }
}

fn perimeter(poly: &SupportPolygon) -> f64 {
    let v = poly.vertices();
    (0..v.len()).map(|i| (v[(i + 1) % v.len()] - v[i]).norm()).sum()
}

/// Conic coefficients `[A, B, C, D, E, F]` of an ellipse, scaled to `4AC − B² = 1`.
fn conic(e: &SupportEllipse) -> [f64; 6] {
    let (ca, sa) = (e.angle.cos(), e.angle.sin());
    let [a, b] = e.semi_axes;
    // (x − c)ᵀ R diag(1/a², 1/b²) Rᵀ (x − c) = 1.
    let (ia, ib) = (1.0 / (a * a), 1.0 / (b * b));
    let qa = ca * ca * ia + sa * sa * ib;
    let qb = 2.0 * ca * sa * (ia - ib);
    let qc = sa * sa * ia + ca * ca * ib;
    let (cx, cy) = (e.center.x, e.center.y);
    let raw = [
        qa,
        qb,
        qc,
        -2.0 * qa * cx - qb * cy,
        -2.0 * qc * cy - qb * cx,
        qa * cx * cx + qb * cx * cy + qc * cy * cy - 1.0,
    ];
    normalised(raw)
}

fn normalised(c: [f64; 6]) -> [f64; 6] {
    let k = (4.0 * c[0] * c[2] - c[1] * c[1]).sqrt();
    c.map(|x| x / k)
}

/// The algebraic error Σ (Dᵀa)² ds over the boundary, by a dense midpoint rule.
fn algebraic_error(poly: &SupportPolygon, a: &[f64; 6]) -> f64 {
    let v = poly.vertices();
    let n = 2000;
    let mut sum = 0.0;
    for i in 0..v.len() {
        let (p0, p1) = (v[i], v[(i + 1) % v.len()]);
        let ds = (p1 - p0).norm() / n as f64;
        for k in 0..n {
            let p = p0 + (k as f64 + 0.5) / n as f64 * (p1 - p0);
            let r = a[0] * p.x * p.x + a[1] * p.x * p.y + a[2] * p.y * p.y + a[3] * p.x + a[4] * p.y + a[5];
            sum += r * r * ds;
        }
    }
    sum
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn the_ellipse_is_inscribed_and_touches(points in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 3..12),
                                             stretch in 0.1f64..3.0) {
        let pts: Vec<Vector2<f64>> = points.iter().map(|&(x, y)| Vector2::new(stretch * x, y)).collect();
        let poly = SupportPolygon::from_points(&pts);
        prop_assume!(poly.vertices().len() >= 3 && poly.area() > 1e-3);
        let e = SupportEllipse::inscribed(&poly).unwrap();
        let rim = boundary(&e, 720);
        let worst = rim.iter().map(|p| poly.signed_margin(p)).fold(f64::INFINITY, f64::min);
        prop_assert!(worst >= -1e-9, "the ellipse leaves the polygon by {}", -worst);
        prop_assert!(worst <= 1e-3, "the ellipse does not touch the polygon (gap {worst})");
        prop_assert!(poly.contains(&e.center, 0.0));
        for p in &rim {
            prop_assert!((e.focal_distance_sum(p) - e.string_length()).abs() < 1e-9);
        }
        prop_assert!(e.contains(&e.center, 0.0));
    }

    /// The fit is the constrained least-squares optimum: no nearby ellipse, scaled to the same
    /// constraint, has a smaller algebraic error.
    #[test]
    fn the_least_squares_ellipse_is_optimal(points in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 3..12),
                                            stretch in 0.2f64..3.0,
                                            dirs in prop::collection::vec(prop::array::uniform6(-1.0f64..1.0), 8)) {
        let pts: Vec<Vector2<f64>> = points.iter().map(|&(x, y)| Vector2::new(stretch * x, y)).collect();
        let poly = SupportPolygon::from_points(&pts);
        prop_assume!(poly.vertices().len() >= 3 && poly.area() > 1e-2);
        let e = SupportEllipse::least_squares(&poly).unwrap();
        prop_assert!(e.semi_axes[0] >= e.semi_axes[1] && e.semi_axes[1] > 0.0, "{e:?}");
        let a = conic(&e);
        let best = algebraic_error(&poly, &a);
        // Small steps both ways along each direction: at the optimum neither side is better to
        // first order (the midpoint rule is the exact error of a nearby discrete problem,
        // whose optimum is within ~1e-6 of this one).
        let size = a.iter().map(|x| x.abs()).fold(0.0, f64::max);
        for d in &dirs {
            for sign in [-1.0, 1.0] {
                let mut other = a;
                for k in 0..6 {
                    other[k] += sign * 1e-4 * size * d[k];
                }
                if 4.0 * other[0] * other[2] - other[1] * other[1] <= 0.0 {
                    continue;
                }
                let worse = algebraic_error(&poly, &normalised(other));
                prop_assert!(worse >= best * (1.0 - 1e-9), "{worse} < {best} for {e:?}");
            }
        }
    }

    /// Moving, turning and scaling the polygon moves, turns and scales its fit alike.
    #[test]
    fn the_least_squares_ellipse_follows_similarities(points in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0), 3..12),
                                                      turn in -3.0f64..3.0, scale in 0.05f64..5.0,
                                                      shift in (-3.0f64..3.0, -3.0f64..3.0)) {
        let pts: Vec<Vector2<f64>> = points.iter().map(|&(x, y)| Vector2::new(x, y)).collect();
        let poly = SupportPolygon::from_points(&pts);
        // Not slivers: a thin triangle's boundary nearly lies on a double line, a degenerate
        // conic, and its ellipse is determined only to ~1e-5 (still found, see
        // `degenerate_supports_give_no_nan`).
        prop_assume!(poly.vertices().len() >= 3 && poly.area() > 0.01 * perimeter(&poly).powi(2));
        let (c, s) = (turn.cos(), turn.sin());
        let map = |p: &Vector2<f64>| scale * Vector2::new(c * p.x - s * p.y, s * p.x + c * p.y) + Vector2::new(shift.0, shift.1);
        let e = SupportEllipse::least_squares(&poly).unwrap();
        let moved = SupportEllipse::least_squares(&SupportPolygon::from_points(&pts.iter().map(map).collect::<Vec<_>>())).unwrap();
        for a in [e.angle, moved.angle] {
            prop_assert!(a > -std::f64::consts::FRAC_PI_2 && a <= std::f64::consts::FRAC_PI_2, "angle {a}");
        }
        prop_assert!((moved.center - map(&e.center)).norm() < 1e-9 * (1.0 + scale), "{e:?} -> {moved:?}");
        for k in 0..2 {
            prop_assert!((moved.semi_axes[k] - scale * e.semi_axes[k]).abs() < 1e-9 * (1.0 + scale));
        }
        // The axis turns with the polygon, modulo π (a near-circle has no axis to speak of).
        if e.semi_axes[0] - e.semi_axes[1] > 1e-3 * e.semi_axes[0] {
            let d = (moved.angle - e.angle - turn).rem_euclid(std::f64::consts::PI);
            prop_assert!(d.min(std::f64::consts::PI - d) < 1e-6, "{e:?} -> {moved:?}");
        }
    }
}
