//! Why a planning stage could not run, typed by cause and carrying its source. A state
//! without a stable posture is not an error: it is skipped with its reason. The pipeline adds
//! the stage ([`crate::PlanFailure`]); the CLI turns both into its one-line message.

use mcplan_geometry::GeometryError;
use mcplan_ik::IkError;
use mcplan_model::ModelError;
use mcplan_stability::StabilityError;
use mcplan_trajectory::TrajectoryError;

use crate::motion::TransitionError;

/// A planning failure.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// A setting outside its range, named by its path (`motion.arc.safety_distance`).
    #[error("setting {path} must be {must}, not {value}")]
    Setting {
        /// The setting's path.
        path: String,
        /// What it must be.
        must: String,
        /// What it is.
        value: String,
    },
    /// A name the robot or the scene does not know.
    #[error("{}unknown {what} {name:?}", at(*.state))]
    Unknown {
        /// The state of the sequence that names it, if one does.
        state: Option<usize>,
        /// What kind of name: "contact point", "surface", "joint".
        what: &'static str,
        /// The name.
        name: String,
    },
    /// Inputs that do not fit together: the message names what and where.
    #[error("{0}")]
    Invalid(String),
    /// A malformed contact sequence.
    #[error(transparent)]
    Sequence(#[from] crate::SequenceError),
    /// The robot model refused a configuration (`context` says whose).
    #[error("{context}{source}")]
    Model {
        /// Where: "state 3: posture: ", "key-frame 2: ", or nothing.
        context: String,
        /// Why.
        #[source]
        source: ModelError,
    },
    /// A collision query or a collision shape failed.
    #[error("{context}{source}")]
    Geometry {
        /// Where: `obstacle "box": `, or nothing.
        context: String,
        /// Why.
        #[source]
        source: GeometryError,
    },
    /// The IK refused a problem.
    #[error("IK: {0}")]
    Ik(#[from] IkError),
    /// The equilibrium test of a key-frame failed to run.
    #[error("state {state}: equilibrium: {source}")]
    Equilibrium {
        /// The state.
        state: usize,
        /// Why.
        #[source]
        source: StabilityError,
    },
    /// A trajectory or a motion that does not hold together.
    #[error("{context}{source}")]
    Trajectory {
        /// Where: "validation: ", or nothing.
        context: String,
        /// Why.
        #[source]
        source: TrajectoryError,
    },
    /// The contact optimiser (argmin's L-BFGS) failed.
    #[error("L-BFGS: {0}")]
    Optimiser(String),
    /// The plan cannot go on: the start is unstable, too few states are stable.
    #[error("{0}")]
    Unstable(String),
    /// No chain's move could be made between two key-frames.
    #[error("transition from state {from} to {to}: {source}")]
    Transition {
        /// The state it leaves.
        from: usize,
        /// The state it reaches.
        to: usize,
        /// Why each chain could not move.
        #[source]
        source: TransitionError,
    },
}

/// `"state {i}: "`, or nothing.
fn at(state: Option<usize>) -> String {
    state.map(|i| format!("state {i}: ")).unwrap_or_default()
}

impl From<ModelError> for PlanError {
    fn from(source: ModelError) -> Self {
        Self::Model {
            context: String::new(),
            source,
        }
    }
}

impl From<GeometryError> for PlanError {
    fn from(source: GeometryError) -> Self {
        Self::Geometry {
            context: String::new(),
            source,
        }
    }
}

impl From<TrajectoryError> for PlanError {
    fn from(source: TrajectoryError) -> Self {
        Self::Trajectory {
            context: String::new(),
            source,
        }
    }
}

impl PlanError {
    /// A setting at `path` that must be `must` and is `value`.
    pub(crate) fn setting(path: &str, value: impl std::fmt::Display, must: &str) -> Self {
        Self::Setting {
            path: path.to_string(),
            must: must.to_string(),
            value: value.to_string(),
        }
    }
}

impl From<crate::motion::MoveError> for PlanError {
    fn from(e: crate::motion::MoveError) -> Self {
        use crate::motion::MoveError;
        match e {
            MoveError::Model(source) => source.into(),
            MoveError::Geometry(source) => source.into(),
            MoveError::Ik(source) => Self::Ik(source),
            other => Self::Unstable(other.to_string()),
        }
    }
}
