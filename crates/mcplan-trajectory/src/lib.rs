//! Joint-space reference trajectories for the robot's position controllers (thesis §4.5):
//! the postures of a plan (key-frames and the transition postures between them) are joined
//! by one cubic per joint and segment, timed so that no joint exceeds a maximum velocity
//! (0.05 rad/s on COMAN), and sampled at the controller rate (1 kHz).
//!
//! Every waypoint is reached at rest: the cubic of segment `k` is the Hermite cubic with
//! zero end velocities, `q(s) = q_k + (q_{k+1} − q_k)(3s² − 2s³)`, `s = (t − t_k)/T_k`.
//! Its peak velocity is `1.5·|Δq|/T_k`, so the segment lasts
//! `T_k = max(min_segment_duration, 1.5·max_j |Δq_j| / max_velocity)`: the joint with the
//! largest move touches the velocity limit once, at mid-segment, and none exceeds it.
//!
//! ```
//! use mcplan_trajectory::{Trajectory, TrajectorySettings};
//!
//! let names = vec!["hip".to_string(), "knee".to_string()];
//! let postures = vec![vec![0.0, 0.0], vec![0.1, -0.2], vec![0.1, -0.2]];
//! let traj = Trajectory::through(names, postures, &TrajectorySettings::default())?;
//! // Knee moves 0.2 rad at ≤ 0.05 rad/s: 1.5 · 0.2 / 0.05 = 6 s; then a 10 ms hold.
//! assert!((traj.duration() - 6.01).abs() < 1e-12);
//! let mut q = [0.0; 2];
//! traj.position_at(3.0, &mut q);
//! assert!((q[0] - 0.05).abs() < 1e-12 && (q[1] + 0.1).abs() < 1e-12);
//! assert!(traj.max_abs_velocity() <= 0.05);
//! // 1 kHz samples from t = 0, the last one exactly at the final posture.
//! let samples = traj.sample(1000.0)?;
//! assert_eq!(samples[1].0, 0.001);
//! assert_eq!(samples.last().unwrap(), &(traj.duration(), vec![0.1, -0.2]));
//! # Ok::<(), mcplan_trajectory::TrajectoryError>(())
//! ```
//!
//! [`Motion`] is the artifact a plan hands to a controller or simulator (`motion.json`): the
//! spline, the start configuration, the planned base poses and the contact phases. This crate
//! knows nothing of how a plan is made: joints, contacts and surfaces are names and numbers.

mod error;
mod motion;
mod ros2;
mod trajectory;

pub use error::TrajectoryError;
pub use motion::{BasePlacement, Motion, NamedConfiguration, SupportInterval, WaypointKind, WaypointLabel};
pub use trajectory::{MAX_SAMPLES, Trajectory, TrajectorySettings};
