//! The velocity-limited piecewise cubic through a list of postures, its evaluation, sampling
//! and CSV output.

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use crate::TrajectoryError;

/// Largest number of samples [`Trajectory::sample`] and [`Trajectory::write_csv`] produce:
/// a day at 1 kHz fits, a runaway rate does not.
pub const MAX_SAMPLES: usize = 100_000_000;

/// Peak of the velocity shape `6s(1 − s)` of the rest-to-rest Hermite cubic, at `s = ½`.
const PEAK: f64 = 1.5;

/// How a [`Trajectory`] is timed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectorySettings {
    /// Largest joint velocity (rad/s); the joint with the largest move of a segment reaches
    /// it at mid-segment. 0.05 rad/s on COMAN (thesis §4.5).
    pub max_velocity: f64,
    /// Shortest segment (s), used for segments whose moves are zero or tiny.
    pub min_segment_duration: f64,
}

impl Default for TrajectorySettings {
    fn default() -> Self {
        Self {
            max_velocity: 0.05,
            min_segment_duration: 0.01,
        }
    }
}

impl TrajectorySettings {
    /// Checks that both settings are finite and positive.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        positive("settings.max_velocity", self.max_velocity)?;
        positive("settings.min_segment_duration", self.min_segment_duration)
    }
}

/// A joint-space trajectory: one rest-to-rest cubic per joint and segment between
/// consecutive waypoints (see the crate documentation for the formulas).
///
/// Fields are public for inspection and serialization; deserializing validates them
/// ([`Trajectory::validate`]). Outside `[0, duration]` the trajectory holds its end
/// postures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawTrajectory")]
pub struct Trajectory {
    /// Name of each joint, in column order.
    pub joint_names: Vec<String>,
    /// Time (s) at which each waypoint is reached: `t_0 = 0 < t_1 < … < t_m`.
    pub knots: Vec<f64>,
    /// The `m + 1` postures, each with one position (rad) per joint.
    pub waypoints: Vec<Vec<f64>>,
}

/// The serialized form of a [`Trajectory`], validated on the way in.
#[derive(Deserialize)]
struct RawTrajectory {
    joint_names: Vec<String>,
    knots: Vec<f64>,
    waypoints: Vec<Vec<f64>>,
}

impl TryFrom<RawTrajectory> for Trajectory {
    type Error = TrajectoryError;

    fn try_from(raw: RawTrajectory) -> Result<Self, Self::Error> {
        let traj = Trajectory {
            joint_names: raw.joint_names,
            knots: raw.knots,
            waypoints: raw.waypoints,
        };
        traj.validate()?;
        Ok(traj)
    }
}

impl Trajectory {
    /// The trajectory through `waypoints` (one row of joint positions, in rad, per posture,
    /// in the order of `joint_names`), each reached at rest, timed by `settings`.
    ///
    /// One waypoint gives a trajectory of duration 0 that holds it; a segment whose
    /// waypoints are equal lasts `min_segment_duration`.
    pub fn through(
        joint_names: Vec<String>,
        waypoints: Vec<Vec<f64>>,
        settings: &TrajectorySettings,
    ) -> Result<Self, TrajectoryError> {
        settings.validate()?;
        check_shape(&joint_names, &waypoints)?;
        let mut knots = Vec::with_capacity(waypoints.len());
        knots.push(0.0);
        for (k, pair) in waypoints.windows(2).enumerate() {
            let largest = pair[0]
                .iter()
                .zip(&pair[1])
                .map(|(a, b)| (b - a).abs())
                .fold(0.0, f64::max);
            if !largest.is_finite() {
                return Err(TrajectoryError::NonFinite {
                    field: format!("largest joint move from waypoint {k} to {}", k + 1),
                    value: largest,
                });
            }
            let t_k = knots[k];
            let mut t_next = t_k + (PEAK * largest / settings.max_velocity).max(settings.min_segment_duration);
            // Rounding of the knot times must not shorten a segment past the velocity limit.
            while t_next.is_finite() && PEAK * largest / (t_next - t_k) > settings.max_velocity {
                t_next = t_next.next_up();
            }
            if !t_next.is_finite() {
                return Err(TrajectoryError::NonFinite {
                    field: format!("knot time {}", k + 1),
                    value: t_next,
                });
            }
            knots.push(t_next);
        }
        Ok(Self {
            joint_names,
            knots,
            waypoints,
        })
    }

    /// Checks a trajectory built by hand or read from a file: the shape checks of
    /// [`Trajectory::through`], every number finite, one knot per waypoint, the first at 0
    /// and each later one strictly after its predecessor.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        check_shape(&self.joint_names, &self.waypoints)?;
        if self.knots.len() != self.waypoints.len() {
            return Err(TrajectoryError::InvalidKnots {
                reason: format!(
                    "number {} differs from the number of waypoints {}",
                    self.knots.len(),
                    self.waypoints.len()
                ),
            });
        }
        for (k, &t) in self.knots.iter().enumerate() {
            finite(&format!("knot time {k}"), t)?;
        }
        if self.knots[0] != 0.0 {
            return Err(TrajectoryError::InvalidKnots {
                reason: format!("start at {}, not 0", self.knots[0]),
            });
        }
        if let Some(k) = self.knots.windows(2).position(|w| w[1] <= w[0]) {
            return Err(TrajectoryError::InvalidKnots {
                reason: format!(
                    "{k} and {} are not increasing ({} then {})",
                    k + 1,
                    self.knots[k],
                    self.knots[k + 1]
                ),
            });
        }
        Ok(())
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.joint_names.len()
    }

    /// Time (s) at which the last waypoint is reached; 0 for a single waypoint.
    pub fn duration(&self) -> f64 {
        self.knots.last().copied().unwrap_or(0.0)
    }

    /// Joint positions (rad) at time `t` (s) into `out`, one per joint. `t` is clamped to
    /// `[0, duration]` (NaN counts as 0). Allocation-free.
    ///
    /// # Panics
    ///
    /// If `out.len()` is not [`Trajectory::joint_count`].
    pub fn position_at(&self, t: f64, out: &mut [f64]) {
        self.check_out(out);
        let Some((k, s, _)) = self.locate(t) else {
            if let Some(q) = self.waypoints.first() {
                out.iter_mut().zip(q).for_each(|(o, &q)| *o = q);
            }
            return;
        };
        // h(s) = 3s² − 2s³, measured from the nearer end so both ends are hit exactly.
        let h = s * s * (3.0 - 2.0 * s);
        let (a, b) = (&self.waypoints[k], &self.waypoints[k + 1]);
        for ((o, &q0), &q1) in out.iter_mut().zip(a).zip(b) {
            *o = if h <= 0.5 {
                q0 + (q1 - q0) * h
            } else {
                q1 - (q1 - q0) * (1.0 - h)
            };
        }
    }

    /// Joint velocities (rad/s) at time `t` (s) into `out`, one per joint: zero at every
    /// waypoint and outside `[0, duration]` (NaN counts as 0). Allocation-free.
    ///
    /// # Panics
    ///
    /// If `out.len()` is not [`Trajectory::joint_count`].
    pub fn velocity_at(&self, t: f64, out: &mut [f64]) {
        self.check_out(out);
        let Some((k, s, duration)) = self.locate(t) else {
            out.fill(0.0);
            return;
        };
        // dh/ds = 6s(1 − s), capped at its exact peak so rounding never exceeds the bound.
        let shape = (6.0 * s * (1.0 - s)).min(PEAK);
        let (a, b) = (&self.waypoints[k], &self.waypoints[k + 1]);
        for ((o, &q0), &q1) in out.iter_mut().zip(a).zip(b) {
            *o = (q1 - q0) * shape / duration;
        }
    }

    /// Largest joint speed (rad/s) over the whole trajectory, from the formula: the maximum
    /// over segments and joints of `1.5·|Δq| / T`. Never above the `max_velocity` it was
    /// built with.
    pub fn max_abs_velocity(&self) -> f64 {
        let mut max = 0.0_f64;
        for (pair, knots) in self.waypoints.windows(2).zip(self.knots.windows(2)) {
            let duration = knots[1] - knots[0];
            for (&q0, &q1) in pair[0].iter().zip(&pair[1]) {
                max = max.max(PEAK * (q1 - q0).abs() / duration);
            }
        }
        max
    }

    /// `(time, positions)` at `t = 0, 1/rate_hz, 2/rate_hz, …` up to the duration, plus the
    /// final time when it is not on that grid, so the last sample is the last waypoint.
    pub fn sample(&self, rate_hz: f64) -> Result<Vec<(f64, Vec<f64>)>, TrajectoryError> {
        let times = self.sample_times(rate_hz)?;
        let mut samples = Vec::with_capacity(times.len());
        for t in times.iter() {
            let mut q = vec![0.0; self.joint_count()];
            self.position_at(t, &mut q);
            samples.push((t, q));
        }
        Ok(samples)
    }

    /// Writes the samples of [`Trajectory::sample`] as CSV: a header `time,<joint names>`,
    /// then one row per sample, every number written in full (round-trip) precision.
    pub fn write_csv(&self, rate_hz: f64, out: &mut impl std::io::Write) -> Result<(), TrajectoryError> {
        let times = self.sample_times(rate_hz)?;
        let io = |e: std::io::Error| TrajectoryError::Io(e.to_string().replace('\n', " "));
        let mut line = String::from("time");
        for name in &self.joint_names {
            line.push(',');
            line.push_str(name);
        }
        line.push('\n');
        out.write_all(line.as_bytes()).map_err(io)?;
        let mut q = vec![0.0; self.joint_count()];
        for t in times.iter() {
            self.position_at(t, &mut q);
            line.clear();
            // Writing into a String cannot fail.
            let _ = write!(line, "{t}");
            for v in &q {
                let _ = write!(line, ",{v}");
            }
            line.push('\n');
            out.write_all(line.as_bytes()).map_err(io)?;
        }
        out.flush().map_err(io)
    }

    /// Where `t` (clamped to `[0, duration]`) falls: the segment index `k` and the blend
    /// `h ∈ [0, 1]` of its cubic, so that every joint is `q_k + (q_{k+1} − q_k)·h`. All joints
    /// of a segment share `h`, so anything attached to the waypoints (a base pose) can be
    /// interpolated in step with them. `None` for a single waypoint.
    pub fn blend_at(&self, t: f64) -> Option<(usize, f64)> {
        self.locate(t).map(|(k, s, _)| (k, s * s * (3.0 - 2.0 * s)))
    }

    /// The segment containing `t` (clamped), the phase `s ∈ [0, 1]` in it and its duration;
    /// `None` when there is no segment (a single waypoint).
    fn locate(&self, t: f64) -> Option<(usize, f64, f64)> {
        let m = self.knots.len().min(self.waypoints.len());
        if m < 2 {
            return None;
        }
        // max/min rather than clamp: no panic on a malformed trajectory, and NaN becomes 0.
        let t = t.max(0.0).min(self.knots[m - 1]);
        let k = self.knots[..m]
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(m - 2);
        let duration = self.knots[k + 1] - self.knots[k];
        Some((k, ((t - self.knots[k]) / duration).clamp(0.0, 1.0), duration))
    }

    fn check_out(&self, out: &[f64]) {
        assert_eq!(
            out.len(),
            self.joint_count(),
            "output buffer length differs from the number of joints"
        );
    }

    fn sample_times(&self, rate_hz: f64) -> Result<SampleTimes, TrajectoryError> {
        positive("rate_hz", rate_hz)?;
        let duration = self.duration();
        let too_many = TrajectoryError::TooManySamples {
            duration,
            rate_hz,
            limit: MAX_SAMPLES,
        };
        let steps = (duration * rate_hz).floor();
        if steps.is_nan() || steps >= MAX_SAMPLES as f64 {
            return Err(too_many);
        }
        // Grid points i/rate ≤ duration, even where duration·rate rounded up.
        let mut last = steps as usize;
        while last > 0 && last as f64 / rate_hz > duration {
            last -= 1;
        }
        let end_on_grid = last as f64 / rate_hz == duration;
        let len = last + 1 + usize::from(!end_on_grid);
        if len > MAX_SAMPLES {
            return Err(too_many);
        }
        Ok(SampleTimes { rate_hz, duration, len })
    }
}

/// The sampling grid of a trajectory: `i / rate_hz` for `i < len − 1`, then the final time.
struct SampleTimes {
    rate_hz: f64,
    duration: f64,
    len: usize,
}

impl SampleTimes {
    fn len(&self) -> usize {
        self.len
    }

    fn iter(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.len).map(|i| {
            if i + 1 == self.len {
                self.duration
            } else {
                i as f64 / self.rate_hz
            }
        })
    }
}

/// Shape and finiteness checks shared by [`Trajectory::through`] and
/// [`Trajectory::validate`].
fn check_shape(joint_names: &[String], waypoints: &[Vec<f64>]) -> Result<(), TrajectoryError> {
    let first = waypoints.first().ok_or(TrajectoryError::NoWaypoints)?;
    if let Some((index, row)) = waypoints.iter().enumerate().find(|(_, row)| row.len() != first.len()) {
        return Err(TrajectoryError::RaggedWaypoint {
            index,
            len: row.len(),
            expected: first.len(),
        });
    }
    if joint_names.len() != first.len() {
        return Err(TrajectoryError::JointNameCount {
            names: joint_names.len(),
            columns: first.len(),
        });
    }
    for (j, name) in joint_names.iter().enumerate() {
        let reason = if name.is_empty() {
            "is empty"
        } else if name.contains([',', '"', '\n', '\r']) {
            "contains a comma, quote or line break"
        } else if joint_names[..j].contains(name) {
            "is used twice"
        } else {
            continue;
        };
        return Err(TrajectoryError::InvalidJointName {
            name: name.clone(),
            reason: reason.to_string(),
        });
    }
    for (k, row) in waypoints.iter().enumerate() {
        for (name, &q) in joint_names.iter().zip(row) {
            finite(&format!("waypoint {k} joint {name:?}"), q)?;
        }
    }
    Ok(())
}

fn finite(field: &str, value: f64) -> Result<(), TrajectoryError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(TrajectoryError::NonFinite {
            field: field.to_string(),
            value,
        })
    }
}

fn positive(field: &str, value: f64) -> Result<(), TrajectoryError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(TrajectoryError::NotPositive {
            field: field.to_string(),
            value,
        })
    }
}
