//! Why a recording, a mapping profile or a detection was rejected.

/// Every failure of this crate: one line, lower case, naming the offending input.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MocapError {
    /// The file could not be read at all.
    #[error("cannot read {path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// What the OS said.
        reason: String,
    },
    /// The file's extension (or content) matches no reader.
    #[error("{0}")]
    UnknownFormat(String),
    /// A C3D file is malformed or truncated.
    #[error("c3d: {0}")]
    C3d(String),
    /// A BVH file is malformed.
    #[error("bvh: {0}")]
    Bvh(String),
    /// A TRC file is malformed.
    #[error("trc: {0}")]
    Trc(String),
    /// An OptiTrack Motive CSV export is malformed.
    #[error("motive csv: {0}")]
    Motive(String),
    /// A generic CSV file is malformed.
    #[error("csv: {0}")]
    Csv(String),
    /// A DeepMimic motion or character file is malformed.
    #[error("deepmimic: {0}")]
    DeepMimic(String),
    /// A mapping profile is malformed or names points the recording lacks.
    #[error("mapping: {0}")]
    Mapping(String),
    /// Detection settings out of range, or a recording detection cannot use.
    #[error("detection: {0}")]
    Detection(String),
}

impl MocapError {
    /// Collapses a multi-line message (serde, toml) into one line.
    pub(crate) fn one_line(text: impl std::fmt::Display) -> String {
        text.to_string()
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join(" ")
    }
}
