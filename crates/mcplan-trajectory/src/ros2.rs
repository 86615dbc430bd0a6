//! The trajectory as a ROS 2 `trajectory_msgs/msg/JointTrajectory` in YAML, the form
//! `ros2 topic pub TOPIC trajectory_msgs/msg/JointTrajectory "$(cat FILE)"` reads.
//!
//! One point per waypoint, at rest (velocities 0) at its knot: each segment of the trajectory
//! is the rest-to-rest Hermite cubic, which is exactly what a cubic interpolation between
//! points with given positions and velocities (ros2_control's joint_trajectory_controller)
//! makes of them. The base is not part of it: a controller does not command a floating base.

use std::fmt::Write as _;

use crate::Trajectory;

/// `t` (s) as ROS's `builtin_interfaces/Duration` seconds and nanoseconds.
fn duration(t: f64) -> (i64, u32) {
    let mut sec = t.floor() as i64;
    let mut nanosec = ((t - t.floor()) * 1e9).round() as u64;
    if nanosec >= 1_000_000_000 {
        sec += 1;
        nanosec -= 1_000_000_000;
    }
    (sec, nanosec as u32)
}

/// A YAML flow list of numbers, each written so it parses back to the same `f64`.
fn list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// A YAML single-quoted scalar.
fn quoted(s: &str) -> String {
    format!("'{}'", s.replace('\'', "''"))
}

impl Trajectory {
    /// The `JointTrajectory` message (YAML): header with an empty `frame_id` and a zero stamp
    /// (start now), the joint names, one point per waypoint.
    pub fn ros2_joint_trajectory_yaml(&self) -> String {
        let mut y = String::new();
        let names: Vec<String> = self.joint_names.iter().map(|n| quoted(n)).collect();
        let _ = writeln!(y, "header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''");
        let _ = writeln!(y, "joint_names: [{}]", names.join(", "));
        let _ = writeln!(y, "points:");
        let rest = vec![0.0; self.joint_names.len()];
        for (t, w) in self.knots.iter().zip(&self.waypoints) {
            let (sec, nanosec) = duration(*t);
            let _ = writeln!(y, "- positions: {}", list(w));
            let _ = writeln!(y, "  velocities: {}", list(&rest));
            let _ = writeln!(y, "  accelerations: []\n  effort: []");
            let _ = writeln!(y, "  time_from_start:\n    sec: {sec}\n    nanosec: {nanosec}");
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn durations_split_into_seconds_and_nanoseconds_with_carry() {
        assert_eq!(duration(0.0), (0, 0));
        assert_eq!(duration(1.25), (1, 250_000_000));
        assert_eq!(duration(2.9999999999), (3, 0));
    }

    #[test]
    fn names_with_quotes_stay_one_yaml_scalar() {
        assert_eq!(quoted("it's"), "'it''s'");
        assert_eq!(list(&[0.1, -2.0]), "[0.1, -2.0]");
    }
}
