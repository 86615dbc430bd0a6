//! The motion primitive of thesis §4.4: an arc between two contact positions, high enough to
//! clear the obstacle, sampled at control points (eq. 4.29), and pushed along the surface
//! normal where a link comes closer to the obstacle than the path safety distance (eq. 4.30).

use mcplan_model::math::Vec3;
use serde::{Deserialize, Serialize};

/// Parameters of the arc primitive (defaults: the thesis's).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ArcSettings {
    /// Safety height `h_safe` above the obstacle (m, eq. 4.29).
    pub safety_height: f64,
    /// Path safety distance `p_safe` (m, eq. 4.30): the moving links keep this far from the
    /// obstacle along the path.
    pub safety_distance: f64,
    /// Fewest control points of an arc (the thesis: five or more).
    pub min_control_points: usize,
    /// Longest spacing of consecutive control points along the arc (m).
    pub max_spacing: f64,
    /// Offset rounds per control point before giving up (eq. 4.30 applied repeatedly).
    pub max_offset_rounds: usize,
}

impl Default for ArcSettings {
    fn default() -> Self {
        Self {
            safety_height: 0.05,
            safety_distance: 0.01,
            min_control_points: 5,
            max_spacing: 0.04,
            max_offset_rounds: 6,
        }
    }
}

/// An arc from `start` to `end` (world, m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arc {
    /// Start (the contact's current position).
    pub start: Vec3,
    /// End (its target).
    pub end: Vec3,
    /// Height of the apex above the ground (m). Eq. (4.29)'s arc height
    /// `h = max(½‖cp1 − cp2‖, h_obs + h_safe)`, read as Fig. 4.15 draws it: half the distance
    /// is the lift above the chord (a move across the box top rises too), the obstacle term
    /// the height the arc must clear (a top at `h_obs` above the ground, plus `h_safe`); never
    /// below either end.
    pub apex: f64,
}

impl Arc {
    /// The arc of eq. (4.29) between `start` and `end` over an obstacle of top height
    /// `obstacle_height` (m above the ground; 0 when none is near).
    pub fn new(start: Vec3, end: Vec3, obstacle_height: f64, settings: &ArcSettings) -> Self {
        let over_chord = 0.5 * (start.z + end.z) + 0.5 * (end - start).norm();
        let apex = over_chord
            .max(obstacle_height + settings.safety_height)
            .max(start.z)
            .max(end.z);
        Self { start, end, apex }
    }

    /// The point at phase `s ∈ [0, 1]`: the chord plus a parabolic lift `4s(1 − s)·b` that
    /// puts the midpoint at the apex height.
    pub fn point(&self, s: f64) -> Vec3 {
        let chord = self.start + (self.end - self.start) * s;
        let lift = self.apex - 0.5 * (self.start.z + self.end.z);
        chord + Vec3::z() * (4.0 * s * (1.0 - s) * lift)
    }

    /// Length of the arc (m), by 64 chords.
    pub fn length(&self) -> f64 {
        (0..64)
            .map(|k| (self.point((k + 1) as f64 / 64.0) - self.point(k as f64 / 64.0)).norm())
            .sum()
    }

    /// Phases of the control points after the start: `1/n, 2/n, …, 1`, with
    /// `n ≥ min_control_points` and spacing at most `max_spacing`.
    pub fn control_phases(&self, settings: &ArcSettings) -> Vec<f64> {
        let by_length = (self.length() / settings.max_spacing).ceil() as usize;
        let mut n = settings.min_control_points.max(by_length).max(1);
        // The lift makes the phase non-uniform in space: refine until every step is short.
        while n < 10_000
            && (0..n).any(|k| {
                (self.point((k + 1) as f64 / n as f64) - self.point(k as f64 / n as f64)).norm() > settings.max_spacing
            })
        {
            n += 1;
        }
        (1..=n).map(|k| k as f64 / n as f64).collect()
    }
}

/// Eq. (4.30): a control point whose links come within `p_safe` of the obstacle is moved
/// along the surface normal `n` (unit, from the obstacle towards the link) by what is
/// missing: `P ← P + (p_safe − d)·n`.
pub fn offset_point(point: Vec3, distance: f64, normal: Vec3, safety_distance: f64) -> Vec3 {
    if distance >= safety_distance {
        return point;
    }
    point + normal * (safety_distance - distance)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn apex_follows_eq_4_29() {
        let s = ArcSettings::default();
        // A foot from the ground onto the box: the obstacle term wins.
        let a = Arc::new(Vec3::new(0.0, 0.1, 0.0), Vec3::new(0.35, 0.1, 0.0), 0.275, &s);
        assert!((a.apex - 0.325).abs() < 1e-12);
        assert!((a.point(0.5).z - 0.325).abs() < 1e-12);
        // A move across the top rises half its length above the chord (Fig. 4.15).
        let b = Arc::new(Vec3::new(0.5, 0.0, 0.3), Vec3::new(1.5, 0.0, 0.3), 0.275, &s);
        assert!((b.apex - 0.8).abs() < 1e-12);
        let short = Arc::new(Vec3::new(0.5, 0.0, 0.3), Vec3::new(0.6, 0.0, 0.3), 0.275, &s);
        assert!((short.apex - 0.35).abs() < 1e-12);
        // Never below an end.
        let c = Arc::new(Vec3::new(0.0, 0.0, 0.6), Vec3::new(0.2, 0.0, 0.3), 0.275, &s);
        assert!(c.apex >= 0.6);
    }

    proptest! {
        #[test]
        fn control_points_start_after_and_end_at_the_target(
            x0 in -1.0..1.0f64, z0 in 0.0..0.6f64, x1 in -1.0..1.0f64, z1 in 0.0..0.6f64, h in 0.0..0.4f64,
        ) {
            let s = ArcSettings::default();
            let a = Arc::new(Vec3::new(x0, 0.0, z0), Vec3::new(x1, 0.2, z1), h, &s);
            let phases = a.control_phases(&s);
            prop_assert!(phases.len() >= s.min_control_points);
            prop_assert_eq!(*phases.last().unwrap(), 1.0);
            prop_assert!((a.point(1.0) - a.end).norm() < 1e-12 && (a.point(0.0) - a.start).norm() < 1e-12);
            let mut prev = a.start;
            for &p in &phases {
                let x = a.point(p);
                prop_assert!((x - prev).norm() <= s.max_spacing + 1e-12);
                prev = x;
            }
            // The apex is at least h + h_safe above the ground.
            prop_assert!(a.point(0.5).z >= h + s.safety_height - 1e-12);
        }

        #[test]
        fn offset_restores_the_safety_distance(d in -0.05..0.05f64, nx in -1.0..1.0f64, nz in 0.1..1.0f64) {
            let n = Vec3::new(nx, 0.0, nz).normalize();
            let p = Vec3::new(0.2, 0.0, 0.3);
            let q = offset_point(p, d, n, 0.01);
            // Moving the link by the offset along n would put it p_safe away.
            // Nothing moves when already far enough.
            prop_assert!(d < 0.01 || q == p);
            prop_assert!(d + (q - p).dot(&n) >= 0.01 - 1e-12);
        }
    }
}
