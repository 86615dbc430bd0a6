//! Errors of the trajectory layer. Every message is one line and names the culprit.

/// Why a trajectory could not be built, sampled or written.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// The list of waypoints is empty.
    #[error("trajectory: no waypoint given")]
    NoWaypoints,
    /// A waypoint has a different number of joint positions than the first one.
    #[error("trajectory: waypoint {index} has {len} joint positions, waypoint 0 has {expected}")]
    RaggedWaypoint {
        /// Index of the offending waypoint.
        index: usize,
        /// Its number of joint positions.
        len: usize,
        /// The number of joint positions of waypoint 0.
        expected: usize,
    },
    /// The number of joint names differs from the number of joint positions per waypoint.
    #[error("trajectory: {names} joint names for {columns} joint positions per waypoint")]
    JointNameCount {
        /// Number of joint names.
        names: usize,
        /// Number of joint positions per waypoint.
        columns: usize,
    },
    /// A joint name is unusable (empty, duplicated, or would break the CSV header).
    #[error("trajectory: joint name {name:?} {reason}")]
    InvalidJointName {
        /// The name.
        name: String,
        /// Why (`is empty`, `is used twice` …).
        reason: String,
    },
    /// A number is NaN or infinite.
    #[error("trajectory: {field} = {value} is not a finite number")]
    NonFinite {
        /// Which number (`waypoint 2 joint "knee"`, `settings.max_velocity` …).
        field: String,
        /// Its value.
        value: f64,
    },
    /// A setting or a sampling rate is zero or negative.
    #[error("trajectory: {field} = {value} must be positive")]
    NotPositive {
        /// Which number (`settings.max_velocity`, `rate_hz` …).
        field: String,
        /// Its value.
        value: f64,
    },
    /// The knot times of a deserialized trajectory are inconsistent.
    #[error("trajectory: knots {reason}")]
    InvalidKnots {
        /// What is wrong (`start at 0.5, not 0` …).
        reason: String,
    },
    /// Sampling would produce more samples than [`crate::MAX_SAMPLES`].
    #[error("trajectory: sampling {duration:?} s at {rate_hz:?} Hz gives more than {limit} samples")]
    TooManySamples {
        /// Duration of the trajectory (s).
        duration: f64,
        /// The requested rate (Hz).
        rate_hz: f64,
        /// The limit, [`crate::MAX_SAMPLES`].
        limit: usize,
    },
    /// A motion's parts disagree or its file is malformed.
    #[error("motion: {0}")]
    Motion(String),
    /// Writing the CSV output failed.
    #[error("trajectory: writing CSV failed: {0}")]
    Io(String),
}
