//! A sphere or capsule against a box, in closed form.
//!
//! Every obstacle and the ground slab are boxes and most robot shapes are capsules, so this
//! pair is most of the IK's clearance rows and of the validation. Parry answers it with GJK,
//! and with EPA when the two overlap, which can fail on an overlap ("penetration depth solver
//! failed"); here it is exact and cannot fail.
//!
//! With the capsule's core segment `x(t) = p₀ + t (p₁ − p₀)`, `t ∈ [0, 1]`, in the box frame,
//! the shapes' signed distance is the core's signed distance to the box less the radius r.
//! - **Core apart from the box**: the distance is `min_t sd(x(t))`, `sd` the box's distance.
//!   Between the `t` where a coordinate crosses a face plane, `sd²` is a quadratic in `t` (the
//!   sum of the squared excesses of the coordinates past their faces), so the minimum is the
//!   least of a few clamped vertices. Where it is flat (a capsule lying along a face) the
//!   witness is the middle of the flat stretch, so it moves smoothly with the shapes.
//! - **Core in the box**: the penetration depth, the least translation that separates the
//!   core from the box, by separating axes: for a segment and a box the candidates are the
//!   box's three face normals and the cross products of its three edge directions with the
//!   segment. The witness on the core is where the core, moved out by the depth, touches the
//!   box: its end lowest along the face normal (the middle of its stretch over the face when
//!   it lies parallel to it), or its point nearest the box edge of an edge axis. So the
//!   distance's gradient `n·(v_b − v_a)` is that of the depth.
//!
//! Known limit (review of 2026-12-24): flatness is judged on squared distances, to rounding of
//! their terms, so on a very short piece beside an edge a slope of under a micrometre can pass
//! for flat (distance off by up to ~3e-7 m), and a core within a millimetre of a face may be
//! witnessed at an end of its flat stretch rather than its middle. Judging distances instead
//! (tried) fixes both but moves the IK's witnesses on near-flat forearms and shanks enough to
//! lengthen the thesis plan by 15 % (450 s, 382 postures) for the same simulated outcome, so
//! it waits for multi-point rows on flat contacts.

use crate::Proximity;
use mcplan_model::math::{Iso3, Real, Vec3};

/// Sphere (`half_length` 0) or capsule `a` (core along its z axis) against the box of half
/// extents `half` centred on `pose_b`; `None` when farther apart than `max_distance`.
pub(crate) fn round_box(
    pose_a: &Iso3,
    radius: Real,
    half_length: Real,
    pose_b: &Iso3,
    half: &Vec3,
    max_distance: Real,
) -> Option<Proximity> {
    let axis = pose_a.rotation * Vec3::new(0.0, 0.0, half_length);
    let centre = pose_a.translation.vector;
    let p0 = pose_b.inverse_transform_vector(&(centre - axis - pose_b.translation.vector));
    let p1 = pose_b.inverse_transform_vector(&(centre + axis - pose_b.translation.vector));
    let d = p1 - p0;
    let (core_distance, x, on_box, normal) = match clip(&p0, &d, half) {
        Clip::Apart(breaks) => {
            let t = outside_minimum(&p0, &d, half, breaks.as_slice());
            let x = p0 + t * d;
            let on_box = Vec3::from_fn(|i, _| x[i].clamp(-half[i], half[i]));
            let gap = on_box - x;
            let len = gap.norm();
            // Touching to rounding: into the face the point is on (or nearest to).
            let normal = if len > 0.0 {
                gap / len
            } else {
                -nearest_face_normal(&x, half)
            };
            (len, x, on_box, normal)
        }
        Clip::Meets => {
            let tol = ulps(&p0, &d, half);
            let (depth, escape, axis) = penetration(&p0, &d, half, tol);
            let t = match axis {
                Axis::Face(i) => face_contact(&p0, &d, half, i, &escape, tol),
                Axis::Edge(i) => edge_contact(&p0, &d, half, i, &escape),
            };
            let x = p0 + t * d;
            (-depth, x, x + depth * escape, -escape)
        }
    };
    let distance = core_distance - radius;
    if distance > max_distance {
        return None;
    }
    let to_world = |v: Vec3| pose_b.rotation * v + pose_b.translation.vector;
    let normal = pose_b.rotation * normal;
    Some(Proximity {
        distance,
        point_a: to_world(x) + radius * normal,
        point_b: to_world(on_box),
        normal,
    })
}

/// Up to 8 sorted break points of `t`.
struct Breaks {
    t: [Real; 8],
    n: usize,
}

impl Breaks {
    fn as_slice(&self) -> &[Real] {
        &self.t[..self.n]
    }
}

/// Whether the segment `p₀ + t d`, `t ∈ [0, 1]`, meets the box.
enum Clip {
    /// It misses: the `t` where a coordinate crosses a face plane, with 0 and 1, sorted.
    Apart(Breaks),
    /// It meets it.
    Meets,
}

/// Where coordinate `i` of `p₀ + t d` crosses its two face planes (`dᵢ ≠ 0`), in either order.
fn slab(p0: &Vec3, d: &Vec3, half: &Vec3, i: usize) -> (Real, Real) {
    ((-half[i] - p0[i]) / d[i], (half[i] - p0[i]) / d[i])
}

/// Slab clipping of the segment against the box, with the face-plane crossings on the way.
fn clip(p0: &Vec3, d: &Vec3, half: &Vec3) -> Clip {
    // Fixed arrays: this runs in every clearance row of the IK.
    let mut breaks = Breaks { t: [0.0; 8], n: 0 };
    let (mut enter, mut leave) = (0.0f64, 1.0f64);
    for i in 0..3 {
        if d[i] != 0.0 {
            let (a, b) = slab(p0, d, half, i);
            for t in [a, b] {
                if t > 0.0 && t < 1.0 {
                    breaks.t[breaks.n] = t;
                    breaks.n += 1;
                }
            }
            enter = enter.max(a.min(b));
            leave = leave.min(a.max(b));
        } else if p0[i].abs() > half[i] {
            (enter, leave) = (1.0, 0.0);
        }
    }
    if enter <= leave {
        return Clip::Meets;
    }
    breaks.t[breaks.n] = 0.0;
    breaks.t[breaks.n + 1] = 1.0;
    breaks.n += 2;
    breaks.t[..breaks.n].sort_by(Real::total_cmp);
    Clip::Apart(breaks)
}

/// The separating axis of a penetration: a face normal, or the cross product of the edge
/// direction `e_i` with the segment.
#[derive(Clone, Copy)]
enum Axis {
    Face(usize),
    Edge(usize),
}

/// Penetration depth of the segment `p₀ + t d` in the box, the unit direction that moves the
/// segment out by it, and its axis: the separating axis of least overlap among the face normals
/// and the edge–segment cross products (for two convex polytopes these are all the face
/// normals of their Minkowski difference, so the least overlap is the depth).
/// Axes that beat the best by no more than `tol` do not replace it.
fn penetration(p0: &Vec3, d: &Vec3, half: &Vec3, tol: Real) -> (Real, Vec3, Axis) {
    let p1 = p0 + d;
    let mut best = (Real::INFINITY, Vec3::z(), Axis::Face(2));
    let mut try_axis = |u: Vec3, axis: Axis| {
        let (s0, s1) = (u.dot(p0), u.dot(&p1));
        let r = half.x * u.x.abs() + half.y * u.y.abs() + half.z * u.z.abs();
        // Out along +u: the lowest point must rise to r; out along −u: the highest fall to −r.
        let (up, down) = (r - s0.min(s1), s0.max(s1) + r);
        let (depth, escape) = if up <= down { (up, u) } else { (down, -u) };
        // Less by more than rounding: ties keep the earlier axis, the faces' (listed first). An
        // edge axis equal to a face normal (a segment in a coordinate plane) names no edge.
        if depth < best.0 - tol {
            best = (depth, escape, axis);
        }
    };
    for i in 0..3 {
        try_axis(unit(i), Axis::Face(i));
    }
    for i in 0..3 {
        // Its components are ±d's, exact: only an edge exactly parallel to the segment has
        // none (and adds no axis the faces do not give).
        let c = unit(i).cross(d);
        let n = c.norm();
        if n > 0.0 {
            try_axis(c / n, Axis::Edge(i));
        }
    }
    best
}

fn unit(i: usize) -> Vec3 {
    let mut e = Vec3::zeros();
    e[i] = 1.0;
    e
}

/// Where on the core a face-axis penetration touches face `i` once moved out along `escape`:
/// the core's lowest point along `escape`, an end (the facet of least depth holds the foot of
/// the perpendicular, so that end lies within the face), or, with the core parallel to the
/// face (its rise over the stretch within `tol`), the middle of its stretch over the face.
fn face_contact(p0: &Vec3, d: &Vec3, half: &Vec3, i: usize, escape: &Vec3, tol: Real) -> Real {
    // The stretch over the face: clipped by the other two slabs only.
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for j in (0..3).filter(|&j| j != i) {
        if d[j] != 0.0 {
            let (a, b) = slab(p0, d, half, j);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
    }
    if lo > hi {
        // Rounding at a corner: the nearer end.
        return if escape.dot(d) >= 0.0 { 0.0 } else { 1.0 };
    }
    let rise = escape.dot(d) * (hi - lo);
    if rise.abs() <= tol {
        0.5 * (lo + hi)
    } else if rise > 0.0 {
        lo
    } else {
        hi
    }
}

/// Where on the core an edge-axis penetration touches the box edge along `e_i` that is
/// extreme along `escape`: the closest points of the core's line and the edge's.
fn edge_contact(p0: &Vec3, d: &Vec3, half: &Vec3, i: usize, escape: &Vec3) -> Real {
    let corner = Vec3::from_fn(|j, _| if j == i { 0.0 } else { half[j].copysign(escape[j]) });
    let r = p0 - corner;
    // min |r + t d − s e_i|: (d·d) t − dᵢ s = −d·r, dᵢ t − s = −rᵢ.
    let denom = d.norm_squared() - d[i] * d[i];
    if denom <= 0.0 {
        return 0.5;
    }
    ((d[i] * r[i] - d.dot(&r)) / denom).clamp(0.0, 1.0)
}

/// A few units in the last place of the problem's lengths: distances that differ by less are
/// equal to rounding.
fn ulps(p0: &Vec3, d: &Vec3, half: &Vec3) -> Real {
    16.0 * Real::EPSILON * (p0.amax() + d.amax() + half.amax())
}

/// The outward normal of the face nearest to `x` (on or inside the box).
fn nearest_face_normal(x: &Vec3, half: &Vec3) -> Vec3 {
    let i = (0..3)
        .max_by(|&i, &j| (x[i].abs() - half[i]).total_cmp(&(x[j].abs() - half[j])))
        .unwrap_or(0);
    let mut n = Vec3::zeros();
    n[i] = if x[i] < 0.0 { -1.0 } else { 1.0 };
    n
}

/// `q(t) = a t² + b t + c`, the squared distance over one piece of the segment.
#[derive(Clone, Copy, Default)]
struct Quadratic {
    a: Real,
    b: Real,
    c: Real,
}

impl Quadratic {
    fn at(&self, t: Real) -> Real {
        (self.a * t + self.b) * t + self.c
    }

    /// Where on `[lo, hi]` q is least, and its value there: a stretch `(lo, hi)` where q is
    /// flat to rounding (a capsule along a face, even one tilted off its plane by rounding),
    /// else one point (q is convex: `a ≥ 0`).
    fn minimum(&self, lo: Real, hi: Real) -> (Real, Real, Real) {
        let (q_lo, q_hi) = (self.at(lo), self.at(hi));
        let t = if self.a > 0.0 {
            (-self.b / (2.0 * self.a)).clamp(lo, hi)
        } else if q_lo <= q_hi {
            lo
        } else {
            hi
        };
        let v = self.at(t).min(q_lo).min(q_hi).max(0.0);
        // The rounding of q's terms (t ∈ [0, 1]), with room for a direction tilted by rounding
        // off a face's plane (the rotations of forward kinematics, ~1e-16).
        let rounding = 1e-13 * (self.c.abs() + self.a + self.b.abs() + 1e-12);
        if q_lo.max(q_hi) - v <= rounding {
            (lo, hi, v)
        } else {
            (t, t, v)
        }
    }
}

/// The segment misses the box: between consecutive `breaks` (sorted, 0 and 1 included)
/// `sd²` is the quadratic of the coordinates past their faces.
fn outside_minimum(p0: &Vec3, d: &Vec3, half: &Vec3, breaks: &[Real]) -> Real {
    let mut best = Real::INFINITY;
    let (mut lo, mut hi) = (0.0, 0.0);
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b < a {
            continue;
        }
        // Which side of its faces each coordinate is on over (a, b), from the middle.
        let mid = p0 + 0.5 * (a + b) * d;
        let mut q = Quadratic::default();
        for i in 0..3 {
            let face = if mid[i] > half[i] {
                half[i]
            } else if mid[i] < -half[i] {
                -half[i]
            } else {
                continue;
            };
            // (p0ᵢ + t dᵢ − face)²
            let e = p0[i] - face;
            q.a += d[i] * d[i];
            q.b += 2.0 * e * d[i];
            q.c += e * e;
        }
        let (t_lo, t_hi, v) = q.minimum(a, b);
        // Squared distances equal to rounding: one stretch of minimisers (`sd` is convex along
        // the segment), witnessed at its middle.
        let tol = 1e-12 * best.min(v) + 1e-24;
        if v < best - tol {
            best = v;
            (lo, hi) = (t_lo, t_hi);
        } else if v <= best + tol {
            lo = lo.min(t_lo);
            hi = hi.max(t_hi);
            best = best.min(v);
        }
    }
    0.5 * (lo + hi)
}
