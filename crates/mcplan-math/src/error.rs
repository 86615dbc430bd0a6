//! Why a value read from a file is not a pose.

/// A malformed pose or quaternion.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MathError {
    /// A base quaternion `[x, y, z, w]` that is not unit length (to `QUATERNION_TOLERANCE`).
    #[error("base quaternion {0:?} is not unit length (norm must be 1 within 1e-6)")]
    NonUnitQuaternion([f64; 4]),
    /// A NaN or infinite number where a finite one is needed.
    #[error("{0} is not finite")]
    NonFinite(String),
}
