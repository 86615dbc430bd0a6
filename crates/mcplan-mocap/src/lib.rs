//! Motion capture → contact sequences (thesis §5.1; DESIGN.md §1 "detect").
//!
//! Readers for C3D, BVH, TRC, OptiTrack Motive CSV, a generic CSV and DeepMimic clips produce
//! one [`Recording`] (metres, world z up, missing samples masked); a [`MappingProfile`] names
//! the recorded points that make the planner's contact points and body frames; [`detect`]
//! runs Algorithm 1 on the surfaces of a scene (or on rest plateaus it infers) and returns a
//! [`Detection`]: the [`ContactSequence`](mcplan_sequence::ContactSequence), its phases, the
//! demo policy and what it had to report.
//!
//! ```no_run
//! use mcplan_mocap::{DetectionSettings, MappingProfile, contact_sequence_from_file};
//! let mapping = MappingProfile::builtin("cmu41_c3d").unwrap()?;
//! let d = contact_sequence_from_file("85_12.c3d".as_ref(), &mapping, None, &DetectionSettings::default())?;
//! println!("{} states", d.sequence.states.len());
//! # Ok::<(), mcplan_mocap::MocapError>(())
//! ```
//!
//! This crate knows nothing of robots or planning.

mod detect;
mod error;
mod mapping;
mod policy;
pub mod readers;
mod recording;
mod surfaces;

use std::path::Path;

pub use detect::{ContactRun, DetectedSurface, Detection, DetectionSettings, LEG_LENGTH_PERCENTILE, Phase, detect};
pub use error::MocapError;
pub use mapping::{
    BUILTIN_MAPPINGS, ContactPointDef, ContactSample, FrameRef, MappingProfile, RecordingSettings, ResolvedContact,
    ResolvedMapping, ResolvedRoles, ResolvedSegment, Role, Roles, SegmentDef, SegmentOrientation, Side, ThirdAxis,
};
pub use policy::{ActionKind, DemoPolicy, PolicyEntry};
pub use readers::{Format, read_bytes, read_file};
pub use recording::{LengthUnit, MAX_RECORDING_SAMPLES, OrientationTrack, ReadOptions, Recording, Track, UpAxis};
pub use surfaces::{InferredSurface, PlateauSettings, RestSeries, infer_surfaces};

use mcplan_scene::Scene;

/// Reads `path` with the mapping's reading settings and detects its contact sequence: what
/// `mcplan detect` and `mcplan climb --demo FILE --mapping M` call. The sequence's `source`
/// is the file name.
pub fn contact_sequence_from_file(
    path: &Path,
    mapping: &MappingProfile,
    scene: Option<&Scene>,
    settings: &DetectionSettings,
) -> Result<Detection, MocapError> {
    let recording = read_file(path, &mapping.read_options())?;
    let mut d = detect(&recording, mapping, scene, settings)?;
    d.sequence.source = path
        .file_name()
        .map_or_else(|| path.display().to_string(), |n| n.to_string_lossy().into_owned());
    Ok(d)
}
