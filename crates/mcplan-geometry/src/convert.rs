//! The boundary between mcplan's nalgebra types and parry's glam types, and the translation
//! of a [`Geometry`] into the internal [`Primitive`] the queries work on.
//!
//! Nothing outside this module and `query` sees a glam type.

use mcplan_model::math::{Iso3, Real, Rot3, Vec3};
use mcplan_model::shape::Geometry;
use nalgebra::UnitQuaternion;
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::shape::{ConvexPolyhedron, SharedShape};

/// A nalgebra vector as a parry vector.
pub(crate) fn to_parry_vec(v: &Vec3) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// A parry vector as a nalgebra vector.
pub(crate) fn from_parry_vec(v: Vector) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// A nalgebra isometry (rotation matrix) as a parry pose (unit quaternion).
pub(crate) fn to_parry_pose(iso: &Iso3) -> Pose {
    let q = UnitQuaternion::from_rotation_matrix(&iso.rotation);
    let c = q.as_ref().coords; // [i, j, k, w]
    Pose::from_parts(
        to_parry_vec(&iso.translation.vector),
        Rotation::from_xyzw(c[0], c[1], c[2], c[3]).normalize(),
    )
}

/// Why a placement is unusable, or `None` if it is a finite rigid transform.
pub(crate) fn placement_problem(iso: &Iso3) -> Option<String> {
    if !iso.translation.vector.iter().all(|c| c.is_finite()) {
        return Some("translation is not finite".into());
    }
    let r = iso.rotation.matrix();
    if !r.iter().all(|c| c.is_finite()) {
        return Some("rotation is not finite".into());
    }
    let err = (r.transpose() * r - nalgebra::Matrix3::identity()).norm();
    if err > 1e-6 || r.determinant() <= 0.0 {
        return Some(format!("rotation matrix is not orthonormal (|RᵀR − I| = {err:.2e})"));
    }
    None
}

/// Whether every coordinate of an isometry is finite (cheap check before a query).
pub(crate) fn is_finite_iso(iso: &Iso3) -> bool {
    iso.translation.vector.iter().all(|c| c.is_finite()) && iso.rotation.matrix().iter().all(|c| c.is_finite())
}

/// A shape as the queries see it, in the shape frame.
#[derive(Clone, Debug)]
pub(crate) enum Primitive {
    /// Every point within `radius` of the segment from `(0, 0, −half_length)` to
    /// `(0, 0, half_length)`: a sphere when `half_length = 0`, otherwise a capsule.
    /// Handled with closed-form segment distances, or as core + radius against convex shapes.
    Round {
        /// Radius (m).
        radius: Real,
        /// Half length of the core segment along z (m).
        half_length: Real,
    },
    /// A convex parry shape placed at `shape_from_parry` in the shape frame.
    Convex {
        /// The parry shape (cuboid, cylinder or convex polyhedron).
        shape: SharedShape,
        /// Placement of the parry shape's frame in the shape frame (parry cylinders are along y).
        shape_from_parry: Iso3,
    },
}

/// A [`Primitive`] with a bounding sphere for early rejection of far pairs.
#[derive(Clone, Debug)]
pub(crate) struct ShapeData {
    /// The geometry.
    pub(crate) primitive: Primitive,
    /// Centre of a sphere enclosing the shape, in the shape frame.
    pub(crate) bound_center: Vec3,
    /// Radius of that sphere (m).
    pub(crate) bound_radius: Real,
    /// Half extents of a box centred on the shape frame: the ground slab and obstacles are
    /// far larger than their robot neighbours, so their bounding spheres reject nothing, but
    /// the distance of a robot shape's sphere to the box itself does.
    pub(crate) box_half_extents: Option<Vec3>,
}

fn positive(what: &str, x: Real) -> Result<Real, String> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("{what} must be finite and positive, got {x}"))
    }
}

/// Builds the query representation of a geometry, or says why it is unusable.
///
/// Meshes become their convex hull so that penetration depths are defined.
pub(crate) fn shape_data(geometry: &Geometry) -> Result<ShapeData, String> {
    match geometry {
        Geometry::Sphere { radius } => {
            let radius = positive("sphere radius", *radius)?;
            Ok(round(radius, 0.0))
        }
        Geometry::Capsule { radius, half_length } => {
            let radius = positive("capsule radius", *radius)?;
            if !(half_length.is_finite() && *half_length >= 0.0) {
                return Err(format!(
                    "capsule half length must be finite and non-negative, got {half_length}"
                ));
            }
            Ok(round(radius, *half_length))
        }
        Geometry::Box { half_extents } => {
            let h = half_extents;
            for k in 0..3 {
                positive("box half extent", h[k])?;
            }
            Ok(ShapeData {
                primitive: Primitive::Convex {
                    shape: SharedShape::cuboid(h.x, h.y, h.z),
                    shape_from_parry: Iso3::identity(),
                },
                bound_center: Vec3::zeros(),
                bound_radius: h.norm(),
                box_half_extents: Some(*h),
            })
        }
        Geometry::Cylinder { radius, half_length } => {
            let radius = positive("cylinder radius", *radius)?;
            let half_length = positive("cylinder half length", *half_length)?;
            // Parry's cylinder runs along y; +90° about x takes y onto z.
            let shape_from_parry = Iso3::from_parts(
                nalgebra::Translation3::identity(),
                Rot3::from_axis_angle(&Vec3::x_axis(), std::f64::consts::FRAC_PI_2),
            );
            Ok(ShapeData {
                primitive: Primitive::Convex {
                    shape: SharedShape::cylinder(half_length, radius),
                    shape_from_parry,
                },
                bound_center: Vec3::zeros(),
                bound_radius: radius.hypot(half_length),
                box_half_extents: None,
            })
        }
        Geometry::Mesh { vertices, triangles } => convex_hull(vertices, triangles),
    }
}

fn round(radius: Real, half_length: Real) -> ShapeData {
    ShapeData {
        primitive: Primitive::Round { radius, half_length },
        bound_center: Vec3::zeros(),
        bound_radius: radius + half_length,
        box_half_extents: None,
    }
}

/// The convex hull of the vertices a triangle mesh uses, as a parry convex polyhedron.
fn convex_hull(vertices: &[Vec3], triangles: &[[u32; 3]]) -> Result<ShapeData, String> {
    if triangles.is_empty() {
        return Err("mesh has no triangles".into());
    }
    let mut used = vec![false; vertices.len()];
    for t in triangles {
        for &i in t {
            let slot = used
                .get_mut(i as usize)
                .ok_or_else(|| format!("triangle index {i} out of range ({} vertices)", vertices.len()))?;
            *slot = true;
        }
    }
    let points: Vec<Vec3> = vertices
        .iter()
        .zip(&used)
        .filter_map(|(v, u)| u.then_some(*v))
        .collect();
    if !points.iter().all(|p| p.iter().all(|c| c.is_finite())) {
        return Err("mesh has a non-finite vertex".into());
    }
    check_spans_3d(&points)?;
    let parry_points: Vec<Vector> = points.iter().map(to_parry_vec).collect();
    // Parry's hull code asserts on some degenerate inputs: keep a panic in there from
    // escaping as ours (bad geometry must give an error).
    let hull = std::panic::catch_unwind(|| parry3d_f64::transformation::try_convex_hull(&parry_points))
        .map_err(|_| "convex hull computation failed".to_string())?
        .map_err(|e| format!("convex hull failed: {e}"))?;
    let (hull_vertices, hull_triangles) = hull;
    let volume: Real = hull_triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| hull_vertices.get(i as usize).copied().unwrap_or(Vector::ZERO));
            a.dot(b.cross(c)) / 6.0
        })
        .sum();
    let diameter = diameter_bound(&points);
    // Every vertex is finite here, so the volume is too.
    if volume.abs() <= 1e-9 * diameter.powi(3) {
        return Err(format!("mesh is flat (convex hull volume {volume:.3e} m³)"));
    }
    let centroid = hull_vertices
        .iter()
        .fold(Vec3::zeros(), |acc, v| acc + from_parry_vec(*v))
        / hull_vertices.len() as Real;
    let bound_radius = hull_vertices
        .iter()
        .map(|v| (from_parry_vec(*v) - centroid).norm())
        .fold(0.0, Real::max);
    let polyhedron = ConvexPolyhedron::from_convex_mesh(hull_vertices, &hull_triangles)
        .ok_or_else(|| "convex hull is not a valid polyhedron".to_string())?;
    Ok(ShapeData {
        primitive: Primitive::Convex {
            shape: SharedShape::new(polyhedron),
            shape_from_parry: Iso3::identity(),
        },
        bound_center: centroid,
        bound_radius,
        box_half_extents: None,
    })
}

/// The diagonal of the axis-aligned box of `points`.
fn diameter_bound(points: &[Vec3]) -> Real {
    let mut lo = Vec3::repeat(Real::INFINITY);
    let mut hi = Vec3::repeat(Real::NEG_INFINITY);
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (hi - lo).norm()
}

/// Rejects point sets that lie (nearly) on a point, line or plane: their hull has no volume.
fn check_spans_3d(points: &[Vec3]) -> Result<(), String> {
    if points.len() < 4 {
        return Err(format!("mesh has {} distinct vertices, a solid needs 4", points.len()));
    }
    let size = diameter_bound(points);
    if size <= 0.0 {
        return Err("mesh vertices all coincide".into());
    }
    let tol = 1e-9 * size;
    let p0 = points[0];
    let farthest = |f: &dyn Fn(&Vec3) -> Real| {
        points
            .iter()
            .map(|p| (f(p), *p))
            .fold((Real::NEG_INFINITY, p0), |best, x| if x.0 > best.0 { x } else { best })
    };
    let (d1, p1) = farthest(&|p| (p - p0).norm());
    if d1 <= tol {
        return Err("mesh vertices all coincide".into());
    }
    let axis = (p1 - p0) / d1;
    let (d2, p2) = farthest(&|p| (p - p0).cross(&axis).norm());
    if d2 <= tol {
        return Err("mesh vertices are collinear".into());
    }
    let normal = (p1 - p0).cross(&(p2 - p0)).normalize();
    let (d3, _) = farthest(&|p| (p - p0).dot(&normal).abs());
    if d3 <= tol {
        return Err("mesh vertices are coplanar".into());
    }
    Ok(())
}
