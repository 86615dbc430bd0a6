//! A sphere or capsule against a box, in closed form.
//!
//! Every obstacle and the ground slab are boxes and most robot shapes are capsules, so this
//! pair is most of the IK's clearance rows and of the validation. Parry answers it with GJK,
//! and with EPA when the two overlap, which can fail on an overlap ("penetration depth solver
//! failed"); here it is exact and cannot fail.
//!
//! With the capsule's core segment `x(t) = p₀ + t (p₁ − p₀)`, `t ∈ [0, 1]`, in the box frame and
//! `sd` the box's signed distance (negative inside), the shapes' signed distance is
//! `min_t sd(x(t)) − r`. `sd` is convex, so this is a one-dimensional convex minimisation, and
//! its pieces are simple:
//! - outside the box, `sd²` is, between the `t` where a coordinate crosses a face plane, a
//!   quadratic in `t` (the sum of the squared excesses of the coordinates past their faces);
//! - inside it, `sd = maxᵢ (|xᵢ| − hᵢ)` is piecewise linear, least at a crossing of two of its
//!   pieces, a zero of a coordinate, or where the segment enters or leaves the box.
//!
//! Where the minimum is flat (a capsule lying along a face), the witness is the middle of the
//! flat stretch, so it moves smoothly with the shapes.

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
    let t = deepest_point(&p0, &d, half);
    let x = p0 + t * d;
    let outside = Vec3::from_fn(|i, _| x[i].clamp(-half[i], half[i]));
    let gap = outside - x;
    let len = gap.norm();
    let (core_distance, on_box, normal) = if len > 1e-12 {
        (len, outside, gap / len)
    } else {
        // Inside: out through the nearest face.
        let i = (0..3)
            .max_by(|&i, &j| (x[i].abs() - half[i]).total_cmp(&(x[j].abs() - half[j])))
            .unwrap_or(0);
        let s = if x[i] < 0.0 { -1.0 } else { 1.0 };
        let mut on_box = x;
        on_box[i] = s * half[i];
        let mut normal = Vec3::zeros();
        normal[i] = -s;
        (x[i].abs() - half[i], on_box, normal)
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

/// Signed distance of `x` to the box `half` (negative inside).
fn signed_distance(x: &Vec3, half: &Vec3) -> Real {
    let excess = Vec3::from_fn(|i, _| x[i].abs() - half[i]);
    let outside = Vec3::from_fn(|i, _| excess[i].max(0.0)).norm();
    if outside > 0.0 { outside } else { excess.max() }
}

/// The `t ∈ [0, 1]` minimising `sd(p₀ + t d)`, the middle of the minimisers where they form
/// a stretch.
fn deepest_point(p0: &Vec3, d: &Vec3, half: &Vec3) -> Real {
    if d.norm_squared() == 0.0 {
        return 0.0;
    }
    // Where each coordinate crosses its two face planes, and the segment's stretch inside
    // the box (slab clipping).
    let mut breaks: Vec<Real> = Vec::with_capacity(8);
    let (mut enter, mut leave) = (0.0f64, 1.0f64);
    for i in 0..3 {
        if d[i] != 0.0 {
            let (a, b) = ((-half[i] - p0[i]) / d[i], (half[i] - p0[i]) / d[i]);
            breaks.extend([a, b].into_iter().filter(|t| *t > 0.0 && *t < 1.0));
            enter = enter.max(a.min(b));
            leave = leave.min(a.max(b));
        } else if p0[i].abs() > half[i] {
            (enter, leave) = (1.0, 0.0);
        }
    }
    if enter <= leave {
        inside_minimum(p0, d, half, enter, leave)
    } else {
        breaks.extend([0.0, 1.0]);
        breaks.sort_by(Real::total_cmp);
        outside_minimum(p0, d, half, &breaks)
    }
}

/// The segment meets the box on `[enter, leave]`, where `sd = maxᵢ (|xᵢ| − hᵢ)`.
fn inside_minimum(p0: &Vec3, d: &Vec3, half: &Vec3, enter: Real, leave: Real) -> Real {
    let mut candidates: Vec<Real> = vec![enter, leave];
    for i in 0..3 {
        if d[i] != 0.0 {
            candidates.push(-p0[i] / d[i]);
        }
        for j in (i + 1)..3 {
            // |xᵢ| − hᵢ = |xⱼ| − hⱼ with each sign choice: sᵢ xᵢ − hᵢ = sⱼ xⱼ − hⱼ.
            for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let slope = si * d[i] - sj * d[j];
                if slope != 0.0 {
                    candidates.push((half[i] - half[j] - si * p0[i] + sj * p0[j]) / slope);
                }
            }
        }
    }
    let value = |t: Real| signed_distance(&(p0 + t * d), half);
    let inside: Vec<Real> = candidates
        .into_iter()
        .filter(|t| t.is_finite())
        .map(|t| t.clamp(enter, leave))
        .collect();
    let best = inside.iter().map(|&t| value(t)).fold(Real::INFINITY, Real::min);
    // A flat minimum (a segment parallel to the nearest face): its middle.
    let tol = 1e-12 * (1.0 + best.abs());
    let flat = inside.iter().filter(|&&t| value(t) <= best + tol);
    let (lo, hi) = flat.fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), &t| {
        (lo.min(t), hi.max(t))
    });
    0.5 * (lo + hi)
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
        let (mut qa, mut qb, mut qc) = (0.0, 0.0, 0.0);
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
            qa += d[i] * d[i];
            qb += 2.0 * e * d[i];
            qc += e * e;
        }
        let (t_lo, t_hi) = if qa > 0.0 {
            let t = (-qb / (2.0 * qa)).clamp(a, b);
            (t, t)
        } else if qb > 0.0 {
            (a, a)
        } else if qb < 0.0 {
            (b, b)
        } else {
            (a, b)
        };
        let value = |t: Real| qa * t * t + qb * t + qc;
        let v = value(t_lo).min(value(t_hi)).max(0.0);
        // Squared distances: equal to rounding.
        let tol = 1e-9 * best.min(v) + 1e-24;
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
