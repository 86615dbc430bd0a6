//! Why a simulation could not run.

/// Errors of the simulator: bad settings, a motion that does not fit the robot, or an
/// engine that could not be built. Messages are one line, lower case, naming the culprit.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A setting is out of range.
    #[error("invalid simulation settings: {0}")]
    Settings(String),
    /// The motion names joints the robot does not have, or has a non-finite value.
    #[error("motion does not fit robot {robot:?}: {reason}")]
    Motion {
        /// The robot's name.
        robot: String,
        /// What is wrong.
        reason: String,
    },
    /// The robot or scene could not be turned into engine bodies.
    #[error("cannot build the {engine} model: {reason}")]
    Build {
        /// Engine name.
        engine: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The engine produced a non-finite state (a numerical blow-up).
    #[error("the {engine} simulation diverged at t = {time:.3} s")]
    Diverged {
        /// Engine name.
        engine: &'static str,
        /// Simulated time of the blow-up (s).
        time: f64,
    },
    /// A simulation CSV (`simulation_trajectory.csv`, `simulation_forces.csv`) does not fit
    /// its report or its model.
    #[error("{file}: {reason}")]
    Csv {
        /// The file's role, as its plan-folder name.
        file: &'static str,
        /// What is wrong, with the line.
        reason: String,
    },
    /// Writing the plot failed.
    #[error("cannot draw the plot: {0}")]
    Plot(String),
}
