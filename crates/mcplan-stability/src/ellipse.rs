//! The support ellipse of thesis §4.3.3 (eq. 4.28): transition postures keep the CoM inside an
//! ellipse approximating the support polygon of the contacts that stay.
//!
//! Two fits, chosen by [`EllipseFit`]:
//! - [`EllipseFit::LeastSquares`] (the default, the thesis's): "data points of the polygon's
//!   convex hull" fitted to an ellipse. The data are the hull's whole boundary, weighted by
//!   length (a continuous version of densely sampled hull points, so the fit does not depend
//!   on how many vertices a sole contributes), and the fit is Fitzgibbon, Pilu & Fisher's
//!   direct least squares (the conic minimising the algebraic error subject to
//!   `4AC − B² = 1`, which makes it an ellipse), solved in Halíř & Flusser's reduced 3 × 3
//!   form. The ellipse passes between the vertices and the edges: it leaves the polygon near
//!   the edges' middles, so it certifies nothing; the CoM's distance from the polygon's edges
//!   is a hard constraint of its own (`com_margin`).
//! - [`EllipseFit::Inscribed`]: the polygon's area-moment (inertia) ellipse scaled to the
//!   largest copy inscribed in the polygon. Closed-form, affine-covariant, and a CoM inside it
//!   is inside the polygon; but it is smaller, and on the thesis climb eq. (4.28) cannot bring
//!   the CoM into it where the second foot lifts (the swing shank's clearance binds first).

use nalgebra::{Matrix2, Matrix3, Matrix6, Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::SupportPolygon;

/// Which ellipse approximates a support polygon.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EllipseFit {
    /// Direct least-squares fit to the hull's boundary (thesis §4.3.3).
    #[default]
    LeastSquares,
    /// The inscribed moment ellipse.
    Inscribed,
}

/// An ellipse `{c + R(angle) diag(a, b) u : ‖u‖ ≤ 1}` with `a ≥ b ≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportEllipse {
    /// Centre.
    pub center: Vector2<f64>,
    /// Semi-axes `[a, b]`, major first; `b = 0` for a segment, both 0 for a point.
    pub semi_axes: [f64; 2],
    /// Direction of the major axis (rad, from +x, in (−π/2, π/2]).
    pub angle: f64,
}

impl SupportEllipse {
    /// The ellipse of `polygon` by `method`; `None` for an empty polygon. A segment (two
    /// vertices: collinear points) gives the segment itself (`b = 0`), a point a point.
    pub fn fit(polygon: &SupportPolygon, method: EllipseFit) -> Option<Self> {
        match method {
            EllipseFit::LeastSquares => Self::least_squares(polygon),
            EllipseFit::Inscribed => Self::inscribed(polygon),
        }
    }

    /// The degenerate supports, shared by both fits: a point or a segment.
    fn degenerate(polygon: &SupportPolygon) -> Option<Option<Self>> {
        let v = polygon.vertices();
        match v.len() {
            0 => Some(None),
            1 => Some(Some(Self {
                center: v[0],
                semi_axes: [0.0, 0.0],
                angle: 0.0,
            })),
            2 => {
                let d = v[1] - v[0];
                Some(Some(Self {
                    center: 0.5 * (v[0] + v[1]),
                    semi_axes: [0.5 * d.norm(), 0.0],
                    angle: d.y.atan2(d.x),
                }))
            }
            _ => None,
        }
    }

    /// The direct least-squares ellipse of the polygon's boundary (see the module docs).
    pub fn least_squares(polygon: &SupportPolygon) -> Option<Self> {
        if let Some(e) = Self::degenerate(polygon) {
            return e;
        }
        let v = polygon.vertices();
        // Centred and scaled to unit RMS radius, so the scatter's entries are of one order.
        let centroid = v.iter().sum::<Vector2<f64>>() / v.len() as f64;
        let scale = (v.iter().map(|p| (p - centroid).norm_squared()).sum::<f64>() / v.len() as f64).sqrt();
        if !scale.is_finite() || scale <= 0.0 {
            return None;
        }
        let scatter = boundary_scatter(v.iter().map(|p| (p - centroid) / scale));
        let [a, b, c, d, e, f] = direct_conic_fit(&scatter)?;
        let (center, semi_axes, angle) = conic_ellipse([a, b, c, d, e, f])?;
        Some(Self {
            center: centroid + scale * center,
            semi_axes: semi_axes.map(|s| scale * s),
            angle,
        })
    }

    /// The inscribed moment ellipse of `polygon` (see the module docs).
    pub fn inscribed(polygon: &SupportPolygon) -> Option<Self> {
        if let Some(e) = Self::degenerate(polygon) {
            return e;
        }
        let v = polygon.vertices();
        let center = polygon.centroid()?;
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
        let (l1, l2, angle) = symmetric_eigen2(cov[(0, 0)], cov[(0, 1)], cov[(1, 1)]);
        let (ca, sa) = (angle.cos(), angle.sin());
        let (u1, u2) = (Vector2::new(ca, sa), Vector2::new(-sa, ca));
        let (s1, s2) = (l1.sqrt(), l2.max(0.0).sqrt());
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

/// Eigenvalues `(λ₁ ≥ λ₂)` of the symmetric `[[p, q], [q, r]]` and the direction of λ₁'s
/// eigenvector (rad from +x, in (−π/2, π/2]), in closed form. λ₂ is the determinant over λ₁
/// when λ₁ > 0: `mean − radius` cancels to nothing for a thin shape.
fn symmetric_eigen2(p: f64, q: f64, r: f64) -> (f64, f64, f64) {
    let mean = 0.5 * (p + r);
    let radius = (0.25 * (p - r) * (p - r) + q * q).sqrt();
    let l1 = mean + radius;
    let l2 = if l1 > 0.0 { (p * r - q * q) / l1 } else { mean - radius };
    (l1, l2, 0.5 * (2.0 * q).atan2(p - r))
}

/// `∫ D(x) D(x)ᵀ ds` over the closed polygon through `vertices`, with the conic's monomials
/// `D = [x², xy, y², x, y, 1]`: degree 4 along each edge, so 3-point Gauss–Legendre is exact.
fn boundary_scatter(vertices: impl Iterator<Item = Vector2<f64>>) -> Matrix6<f64> {
    let v: Vec<Vector2<f64>> = vertices.collect();
    let r = 0.5 * (0.6f64).sqrt();
    let nodes = [(0.5 - r, 5.0 / 18.0), (0.5, 8.0 / 18.0), (0.5 + r, 5.0 / 18.0)];
    let mut s = Matrix6::zeros();
    for (i, &p0) in v.iter().enumerate() {
        let p1 = v[(i + 1) % v.len()];
        let length = (p1 - p0).norm();
        for (t, w) in nodes {
            let p = p0 + t * (p1 - p0);
            let d = Vector6::new(p.x * p.x, p.x * p.y, p.y * p.y, p.x, p.y, 1.0);
            s += (w * length) * d * d.transpose();
        }
    }
    s
}

/// Fitzgibbon's direct ellipse fit, `min aᵀ S a` subject to `4AC − B² = 1`, by Halíř and
/// Flusser's reduction: the linear coefficients `a₂ = T a₁` with `T = −S₃⁻¹ S₂ᵀ` leave
/// `min a₁ᵀ M a₁` subject to `a₁ᵀ C a₁ = 1`, `M = S₁ + S₂ T` (a Schur complement, positive
/// definite unless the data lie on a conic: a polygon's edges never do exactly, but a polygon
/// of thousands of vertices on an ellipse does to rounding, and then M is regularised by a
/// hair of its trace). With `M = L Lᵀ` that is the symmetric eigenproblem
/// `L⁻¹ C L⁻ᵀ b = μ b`, whose one positive eigenvalue (C has inertia (1, 2)) is the ellipse.
fn direct_conic_fit(scatter: &Matrix6<f64>) -> Option<[f64; 6]> {
    let s1: Matrix3<f64> = scatter.fixed_view::<3, 3>(0, 0).into_owned();
    let s2: Matrix3<f64> = scatter.fixed_view::<3, 3>(0, 3).into_owned();
    let s3: Matrix3<f64> = scatter.fixed_view::<3, 3>(3, 3).into_owned();
    let t = -s3.cholesky()?.solve(&s2.transpose());
    let m = s1 + s2 * t;
    let m = 0.5 * (m + m.transpose());
    let l = match m.cholesky() {
        Some(c) => c.l(),
        None => (m + Matrix3::identity() * (1e-12 * m.trace())).cholesky()?.l(),
    };
    let l_inv = l.try_inverse()?;
    let c = Matrix3::new(0.0, 0.0, 2.0, 0.0, -1.0, 0.0, 2.0, 0.0, 0.0);
    let k = l_inv * c * l_inv.transpose();
    let eig = (0.5 * (k + k.transpose())).symmetric_eigen();
    let (i, mu) = eig
        .eigenvalues
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(&b.1))?;
    if mu.is_nan() || mu <= 0.0 {
        return None;
    }
    let a1: Vector3<f64> = l_inv.transpose() * eig.eigenvectors.column(i);
    let a2 = t * a1;
    let a = [a1.x, a1.y, a1.z, a2.x, a2.y, a2.z];
    a.iter().all(|x| x.is_finite()).then_some(a)
}

/// Centre, semi-axes (major first) and major-axis angle of the ellipse
/// `A x² + B xy + C y² + D x + E y + F = 0`; `None` unless it is a real ellipse.
fn conic_ellipse(conic: [f64; 6]) -> Option<(Vector2<f64>, [f64; 2], f64)> {
    let sign = if conic[0] < 0.0 { -1.0 } else { 1.0 };
    let [a, b, c, d, e, f] = conic.map(|x| sign * x);
    let q = Matrix2::new(a, 0.5 * b, 0.5 * b, c);
    let center = q.try_inverse()? * Vector2::new(-0.5 * d, -0.5 * e);
    // The conic's value at its centre: (x − c)ᵀ Q (x − c) = −f₀ on the ellipse.
    let f0 = f + 0.5 * (d * center.x + e * center.y);
    let (l1, l2, angle) = symmetric_eigen2(a, 0.5 * b, c);
    if l2.is_nan() || l2 <= 0.0 || f0.is_nan() || f0 >= 0.0 {
        return None;
    }
    // The major axis is along the smaller eigenvalue's eigenvector.
    let semi_axes = [(-f0 / l2).sqrt(), (-f0 / l1).sqrt()];
    let angle = angle + std::f64::consts::FRAC_PI_2;
    let angle = if angle > std::f64::consts::FRAC_PI_2 {
        angle - std::f64::consts::PI
    } else {
        angle
    };
    semi_axes
        .iter()
        .all(|s| s.is_finite())
        .then_some((center, semi_axes, angle))
}
