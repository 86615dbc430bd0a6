//! The motion artifact (`motion.json`, DESIGN.md §3): what a plan hands to a controller or a
//! simulator. The joint spline, the configuration at `t = 0`, the planned base pose at every
//! waypoint (for validation and viewers; a controller does not command the base) and the
//! contact phases: which contact point supports the robot, on which surface, when.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::{Trajectory, TrajectoryError};

/// A base placement: world position (m) and orientation `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BasePlacement {
    /// World position (m).
    pub position: [f64; 3],
    /// World orientation, unit quaternion `[x, y, z, w]`.
    pub quaternion_xyzw: [f64; 4],
}

/// A configuration as files write it (DESIGN.md §2): base pose and joints by name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NamedConfiguration {
    /// Base pose.
    pub base: BasePlacement,
    /// Joint positions (rad) by name.
    pub joints: BTreeMap<String, f64>,
}

/// One contact point supporting the robot over a time interval.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SupportInterval {
    /// The robot's contact point (`LFoot`, `RElbow` …).
    pub contact: String,
    /// The scene surface it rests on (`ground`, `box.top` …).
    pub surface: String,
    /// Start and end of the support (s), `0 ≤ start ≤ end ≤ duration`.
    pub start: f64,
    /// End of the support (s).
    pub end: f64,
    /// Where the contact point is held (world, m).
    pub position: [f64; 3],
}

/// What a waypoint of the motion is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaypointKind {
    /// A stable key-frame of the contact sequence.
    KeyFrame,
    /// A transition posture: the support for the next contact change, reached at rest.
    Transition,
    /// A control point of an arc of a moving contact (thesis §4.4).
    Arc,
    /// A posture inserted between two others so that no joint moves far in one segment,
    /// projected by IK to hold the contacts both share.
    Interpolated,
}

/// Label of one waypoint: its kind and the contact-sequence state it leads to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct WaypointLabel {
    /// Kind of posture.
    pub kind: WaypointKind,
    /// Index of the contact-sequence state this waypoint belongs to (reached or being reached).
    pub state: usize,
}

/// The format version of `motion.json`.
pub type MotionFormat = mcplan_math::FormatVersion<1, 0>;

/// A planned whole-body motion: `motion.json`. Machine-written: a reader ignores fields it
/// does not know (a newer minor version's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Motion {
    /// The format version.
    #[serde(default)]
    pub schema_version: MotionFormat,
    /// The robot the motion is for (profile name).
    pub robot: String,
    /// Total duration (s), the trajectory's.
    pub duration: f64,
    /// Base pose and joints at `t = 0`.
    pub initial_configuration: NamedConfiguration,
    /// The joint spline: knots (s) and waypoints (rad), exact at any rate.
    pub trajectory: Trajectory,
    /// Planned base pose at each waypoint (blended with the joints between them).
    pub base: Vec<BasePlacement>,
    /// What each waypoint is.
    pub labels: Vec<WaypointLabel>,
    /// The contact phases, ordered by start time.
    pub contact_phases: Vec<SupportInterval>,
}

impl Motion {
    /// Reads `motion.json` and checks it ([`Motion::validate`]).
    pub fn from_json(text: &str) -> Result<Self, TrajectoryError> {
        let motion: Self =
            serde_json::from_str(text).map_err(|e| TrajectoryError::Motion(e.to_string().replace('\n', " ")))?;
        motion.validate()?;
        Ok(motion)
    }

    /// Checks that the parts agree: one base pose and one label per waypoint, unit
    /// quaternions, the duration the trajectory's, phases inside `[0, duration]`.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        let bad = |reason: String| Err(TrajectoryError::Motion(reason));
        self.trajectory.validate()?;
        let n = self.trajectory.waypoints.len();
        if self.base.len() != n || self.labels.len() != n {
            return bad(format!(
                "{} base poses and {} labels for {n} waypoints",
                self.base.len(),
                self.labels.len()
            ));
        }
        if (self.duration - self.trajectory.duration()).abs() > 1e-9 || !self.duration.is_finite() {
            return bad(format!(
                "duration {} differs from the trajectory's {}",
                self.duration,
                self.trajectory.duration()
            ));
        }
        for (k, b) in self.base.iter().chain([&self.initial_configuration.base]).enumerate() {
            let norm = b.quaternion_xyzw.iter().map(|c| c * c).sum::<f64>().sqrt();
            if !b.position.iter().all(|c| c.is_finite()) || (norm - 1.0).abs() > 1e-6 {
                return bad(format!("base pose {k} is not finite with a unit quaternion"));
            }
        }
        for (name, v) in &self.initial_configuration.joints {
            if !v.is_finite() {
                return bad(format!("initial joint {name:?} is not finite"));
            }
        }
        for p in &self.contact_phases {
            let inside = p.start >= 0.0 && p.start <= p.end && p.end <= self.duration + 1e-9;
            if !inside || !p.position.iter().all(|c| c.is_finite()) || p.contact.is_empty() {
                return bad(format!(
                    "contact phase of {:?} on {:?} [{}, {}] is outside [0, {}] or not finite",
                    p.contact, p.surface, p.start, p.end, self.duration
                ));
            }
        }
        Ok(())
    }

    /// The planned base pose at `t`, blended between waypoints in step with the joints
    /// (position linearly, orientation by slerp, both with the segment's cubic blend).
    pub fn base_at(&self, t: f64) -> BasePlacement {
        let Some((k, h)) = self.trajectory.blend_at(t) else {
            return self.base[0];
        };
        let (a, b) = (&self.base[k], &self.base[k + 1]);
        let position = std::array::from_fn(|i| a.position[i] + (b.position[i] - a.position[i]) * h);
        BasePlacement {
            position,
            quaternion_xyzw: slerp(a.quaternion_xyzw, b.quaternion_xyzw, h),
        }
    }

    /// The contact phases active at `t` (start ≤ t ≤ end).
    pub fn supports_at(&self, t: f64) -> impl Iterator<Item = &SupportInterval> {
        self.contact_phases.iter().filter(move |p| p.start <= t && t <= p.end)
    }
}

/// Spherical interpolation of unit quaternions `[x, y, z, w]`, shortest arc.
fn slerp(a: [f64; 4], b: [f64; 4], h: f64) -> [f64; 4] {
    let mut dot: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
    let b = if dot < 0.0 {
        dot = -dot;
        b.map(|c| -c)
    } else {
        b
    };
    let (wa, wb) = if dot > 0.9995 {
        (1.0 - h, h)
    } else {
        let theta = dot.min(1.0).acos();
        let s = theta.sin();
        (((1.0 - h) * theta).sin() / s, (h * theta).sin() / s)
    };
    let q: [f64; 4] = std::array::from_fn(|i| wa * a[i] + wb * b[i]);
    let norm = q.iter().map(|c| c * c).sum::<f64>().sqrt();
    q.map(|c| c / norm)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TrajectorySettings;

    fn motion() -> Motion {
        let traj = Trajectory::through(
            vec!["a".into()],
            vec![vec![0.0], vec![0.1]],
            &TrajectorySettings::default(),
        )
        .unwrap();
        let half = std::f64::consts::FRAC_PI_4.sin();
        let base = vec![
            BasePlacement {
                position: [0.0, 0.0, 0.5],
                quaternion_xyzw: [0.0, 0.0, 0.0, 1.0],
            },
            BasePlacement {
                position: [0.2, 0.0, 0.5],
                quaternion_xyzw: [0.0, 0.0, half, half],
            },
        ];
        Motion {
            schema_version: Default::default(),
            robot: "test".into(),
            duration: traj.duration(),
            initial_configuration: NamedConfiguration {
                base: base[0],
                joints: [("a".to_string(), 0.0)].into(),
            },
            contact_phases: vec![SupportInterval {
                contact: "LFoot".into(),
                surface: "ground".into(),
                start: 0.0,
                end: traj.duration(),
                position: [0.0, 0.1, 0.0],
            }],
            labels: vec![
                WaypointLabel {
                    kind: WaypointKind::KeyFrame,
                    state: 0,
                };
                2
            ],
            base,
            trajectory: traj,
        }
    }

    #[test]
    fn base_follows_the_joint_blend() {
        let m = motion();
        let mut q = [0.0];
        for i in 0..=20 {
            let t = m.duration * i as f64 / 20.0;
            m.trajectory.position_at(t, &mut q);
            let h = q[0] / 0.1;
            let b = m.base_at(t);
            assert!((b.position[0] - 0.2 * h).abs() < 1e-12);
            // Yaw goes 0 → 90° with the same blend.
            let yaw = 2.0 * b.quaternion_xyzw[2].atan2(b.quaternion_xyzw[3]);
            assert!((yaw - std::f64::consts::FRAC_PI_2 * h).abs() < 1e-9, "{yaw} vs {h}");
        }
    }

    #[test]
    fn json_round_trip_and_malformed_input() {
        let m = motion();
        let text = serde_json::to_string(&m).unwrap();
        assert_eq!(Motion::from_json(&text).unwrap(), m);
        let mut short = m.clone();
        short.base.pop();
        let err = Motion::from_json(&serde_json::to_string(&short).unwrap()).unwrap_err();
        assert!(err.to_string().contains("1 base poses"), "{err}");
        let mut late = m.clone();
        late.contact_phases[0].end = m.duration + 1.0;
        assert!(Motion::from_json(&serde_json::to_string(&late).unwrap()).is_err());
        assert!(Motion::from_json("{\"robot\": 3}").is_err());
        assert!(Motion::from_json("").is_err());
        assert_eq!(m.supports_at(0.5 * m.duration).count(), 1);
    }
}
