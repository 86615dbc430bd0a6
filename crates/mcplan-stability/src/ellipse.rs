//! The support ellipse of thesis §4.3.3 (eq. 4.28): transition postures keep the CoM inside an
//! ellipse approximating the support polygon of the contacts that stay.
//!
//! Fit used here: the polygon's area-moment (inertia) ellipse, scaled to the largest copy that
//! is inscribed in the polygon. It is closed-form, follows the polygon under any affine map,
//! and, being inscribed, certifies: a CoM inside the ellipse is inside the polygon. (A
//! least-squares fit to the hull's vertices, the thesis's description, bulges out of the
//! polygon between vertices and certifies nothing. `scripts/thesis_ellipse_check.py` measures a
//! plan against both: on the thesis climb every transition's CoM is inside the least-squares
//! ellipse, and one, where the second foot lifts, is outside this one.)

use nalgebra::{Matrix2, Vector2};

use crate::SupportPolygon;

/// An ellipse `{c + R(angle) diag(a, b) u : ‖u‖ ≤ 1}` with `a ≥ b ≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportEllipse {
    /// Centre (the polygon's area centroid).
    pub center: Vector2<f64>,
    /// Semi-axes `[a, b]`, major first; `b = 0` for a segment, both 0 for a point.
    pub semi_axes: [f64; 2],
    /// Direction of the major axis (rad, from +x).
    pub angle: f64,
}

impl SupportEllipse {
    /// The inscribed moment ellipse of `polygon`; `None` for an empty polygon. A segment gives
    /// the segment itself (`b = 0`), a point a point.
    pub fn fit(polygon: &SupportPolygon) -> Option<Self> {
        let v = polygon.vertices();
        let center = polygon.centroid()?;
        match v.len() {
            1 => {
                return Some(Self {
                    center,
                    semi_axes: [0.0, 0.0],
                    angle: 0.0,
                });
            }
            2 => {
                let d = v[1] - v[0];
                return Some(Self {
                    center,
                    semi_axes: [0.5 * d.norm(), 0.0],
                    angle: d.y.atan2(d.x),
                });
            }
            _ => {}
        }
        // Second moment of area about the centroid, by a fan of triangles:
        // ∫ x xᵀ dA over a triangle (p0, p1, p2) = A/12 (Σ pᵢpᵢᵀ + (Σpᵢ)(Σpᵢ)ᵀ).
        let mut m = Matrix2::zeros();
        let mut area = 0.0;
        let p0 = v[0] - center;
        for i in 1..v.len() - 1 {
            let (p1, p2) = (v[i] - center, v[i + 1] - center);
            let a = 0.5 * ((p1 - p0).x * (p2 - p0).y - (p1 - p0).y * (p2 - p0).x);
            let s = p0 + p1 + p2;
            m += a / 12.0 * (p0 * p0.transpose() + p1 * p1.transpose() + p2 * p2.transpose() + s * s.transpose());
            area += a;
        }
        if area.is_nan() || area <= 0.0 || !m.iter().all(|x| x.is_finite()) {
            return None;
        }
        let cov = m / area;
        // Closed-form eigen decomposition of the symmetric 2 × 2 covariance.
        let (p, q, r) = (cov[(0, 0)], cov[(0, 1)], cov[(1, 1)]);
        let mean = 0.5 * (p + r);
        let radius = (0.25 * (p - r) * (p - r) + q * q).sqrt();
        let (l1, l2) = (mean + radius, (mean - radius).max(0.0));
        let angle = 0.5 * (2.0 * q).atan2(p - r);
        let (ca, sa) = (angle.cos(), angle.sin());
        let (u1, u2) = (Vector2::new(ca, sa), Vector2::new(-sa, ca));
        let (s1, s2) = (l1.sqrt(), l2.sqrt());
        // Largest scale keeping the ellipse in every half-plane n·x ≤ d:
        // n·c + k ‖diag(s)ᵀ Rᵀ n‖ ≤ d.
        let (normals, offsets) = polygon.half_planes();
        let mut k = f64::INFINITY;
        for (n, d) in normals.iter().zip(&offsets) {
            let support = ((s1 * n.dot(&u1)).powi(2) + (s2 * n.dot(&u2)).powi(2)).sqrt();
            if support > 0.0 {
                k = k.min((d - n.dot(&center)) / support);
            }
        }
        if !k.is_finite() || k < 0.0 {
            return None;
        }
        Some(Self {
            center,
            semi_axes: [k * s1, k * s2],
            angle,
        })
    }

    /// The two foci (equal to the centre for a circle).
    pub fn foci(&self) -> [Vector2<f64>; 2] {
        let [a, b] = self.semi_axes;
        let c = (a * a - b * b).max(0.0).sqrt();
        let u = Vector2::new(self.angle.cos(), self.angle.sin());
        [self.center + c * u, self.center - c * u]
    }

    /// The string length `s = 2a` of eq. (4.28): every point of the ellipse has this sum of
    /// distances to the foci.
    pub fn string_length(&self) -> f64 {
        2.0 * self.semi_axes[0]
    }

    /// `d_CoM` of eq. (4.28): the sum of the distances from `p` to the foci (≤ the string
    /// length exactly when `p` is inside).
    pub fn focal_distance_sum(&self, p: &Vector2<f64>) -> f64 {
        let [f1, f2] = self.foci();
        (p - f1).norm() + (p - f2).norm()
    }

    /// Whether `p` is inside, to `tolerance` (m) measured along the string length.
    pub fn contains(&self, p: &Vector2<f64>, tolerance: f64) -> bool {
        self.focal_distance_sum(p) <= self.string_length() + tolerance
    }
}
