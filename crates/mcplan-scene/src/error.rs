//! Errors of the scene layer. Every message is one line and names the culprit.

/// Why a scene could not be read or used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SceneError {
    /// The TOML is malformed: a syntax error, an unknown or missing key, a wrong type.
    #[error("scene: {message}{}", line.map(|l| format!(" (line {l})")).unwrap_or_default())]
    Toml {
        /// What the TOML parser said.
        message: String,
        /// Line of the problem, when known.
        line: Option<usize>,
    },
    /// A number is NaN or infinite.
    #[error("scene: {field} = {value} is not a finite number")]
    NonFinite {
        /// Which number (`obstacle "box" center[2]`, `ground.height` …).
        field: String,
        /// Its value.
        value: f64,
    },
    /// A size, friction coefficient or radius is zero or negative.
    #[error("scene: {field} = {value} must be positive")]
    NotPositive {
        /// Which number (`obstacle "box" size[0]`, `goal.radius` …).
        field: String,
        /// Its value.
        value: f64,
    },
    /// More obstacles than [`crate::MAX_OBSTACLES`].
    #[error("scene: {0} obstacles, more than the limit of {limit}", limit = crate::MAX_OBSTACLES)]
    TooManyObstacles(usize),
    /// Two obstacles have the same name.
    #[error("scene: two obstacles are named {0:?}")]
    DuplicateObstacle(String),
    /// An obstacle name is unusable as a surface name.
    #[error("scene: obstacle name {name:?} {reason}")]
    InvalidObstacleName {
        /// The name.
        name: String,
        /// Why (`is reserved for the ground surface` …).
        reason: String,
    },
    /// An obstacle's bottom face is below the ground plane.
    #[error("scene: obstacle {obstacle:?} reaches down to z = {bottom}, below the ground at z = {ground}")]
    BelowGround {
        /// The obstacle's name.
        obstacle: String,
        /// z of its bottom face (m).
        bottom: f64,
        /// z of the ground (m).
        ground: f64,
    },
    /// The robot would start inside (or within the start clearance of) an obstacle.
    #[error(
        "scene: start base_xy = [{}, {}] is inside obstacle {obstacle:?} (footprint inflated by {clearance} m)",
        base_xy[0], base_xy[1]
    )]
    StartInsideObstacle {
        /// The obstacle's name.
        obstacle: String,
        /// The start position (m).
        base_xy: [f64; 2],
        /// The clearance the footprint was inflated by (m), [`crate::Scene::START_CLEARANCE`].
        clearance: f64,
    },
    /// No obstacle has this name.
    #[error("scene: no obstacle named {0:?}")]
    UnknownObstacle(String),
}
