//! `report.html`: one self-contained page per plan folder that needs nothing installed and no
//! network. It plays the planned motion and, when there is one, the simulated motion on the
//! robot's meshes in the scene (three.js, embedded), with the contacts coloured by state, the
//! support polygon, the transitions' fitted ellipse and the CoM's projection; and draws the
//! plots of thesis ch. 4 linked to its time slider: the key-frames' cost Ls and projection
//! distances, the CoM margin, the contact timeline planned against executed, the contact
//! forces, the tracking errors and the torques.
//!
//! [`render`] takes the typed artifacts (no files: the CLI reads them) and returns the page.
//! Forward kinematics runs in the page from the URDF's joint tree ([`RobotData`]), on
//! configurations sampled at [`ReportSettings::rate_hz`].

pub mod data;
mod encode;
pub mod mesh;
mod page;
mod playback;
mod plots;

pub use data::{ReportData, RobotData, report_data};
pub use encode::{Packed, base64};
pub use page::{THREE_FILES, render};
pub use plots::PlotKind;

use mcplan_model::VisualShape;
use mcplan_plan::{KeyFrames, Transition, ValidationReport};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use mcplan_sim::SimulationReport;
use mcplan_trajectory::Motion;

/// Why a report could not be made. Messages are one line, lower case.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The artifacts do not fit each other or the robot.
    #[error("the plan folder's artifacts do not fit together: {0}")]
    Mismatch(String),
    /// A setting is out of range.
    #[error("invalid report settings: {0}")]
    Settings(String),
}

/// What a report shows: a plan folder's artifacts, typed. Only the motion is required.
#[derive(Clone, Copy)]
pub struct ReportInputs<'a> {
    /// Shown at the top.
    pub title: &'a str,
    /// The robot the motion is for.
    pub robot: &'a Robot,
    /// Its visual shapes (meshes placed on the robot's bodies).
    pub visuals: &'a [VisualShape],
    /// The scene the motion was planned in.
    pub scene: &'a Scene,
    /// `motion.json`.
    pub motion: &'a Motion,
    /// `keyframes.json`.
    pub keyframes: Option<&'a KeyFrames>,
    /// `transitions.json`.
    pub transitions: Option<&'a [Transition]>,
    /// The validation (`summary.json`).
    pub validation: Option<&'a ValidationReport>,
    /// `simulation.json`, with `configurations` and `contact_forces` read back from its CSVs
    /// (without them, the simulated robot is not played and the forces are not drawn).
    pub simulation: Option<&'a SimulationReport>,
}

/// How a report is made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReportSettings {
    /// Rate of the embedded configurations (Hz); the page interpolates between them.
    pub rate_hz: f64,
    /// Triangles allowed per mesh before it is decimated.
    pub max_mesh_triangles: usize,
}

impl Default for ReportSettings {
    fn default() -> Self {
        Self {
            rate_hz: 25.0,
            max_mesh_triangles: 20_000,
        }
    }
}

impl ReportSettings {
    /// Checks the ranges.
    pub fn validate(&self) -> Result<(), ReportError> {
        if !(self.rate_hz.is_finite() && self.rate_hz >= 1.0 && self.rate_hz <= 1000.0) {
            return Err(ReportError::Settings(format!(
                "rate_hz {} is not in [1, 1000]",
                self.rate_hz
            )));
        }
        if self.max_mesh_triangles < 12 {
            return Err(ReportError::Settings("max_mesh_triangles must be at least 12".into()));
        }
        Ok(())
    }
}
