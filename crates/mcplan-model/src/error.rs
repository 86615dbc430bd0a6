//! Errors of the model layer: everything a user's URDF or configuration can get wrong.

/// Why a URDF could not become a [`crate::Model`], or why an input does not fit one.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The XML could not be parsed as URDF.
    #[error("invalid URDF: {0}")]
    Parse(String),
    /// The document is too large or too deeply nested to parse safely.
    #[error("URDF rejected before parsing: {0}")]
    TooComplex(String),
    /// The URDF has no links.
    #[error("URDF has no links")]
    Empty,
    /// Two links or two joints share a name.
    #[error("duplicate {what} name {name:?}")]
    DuplicateName {
        /// "link" or "joint".
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint {joint:?} has unknown {role} link {link:?}")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// "parent" or "child".
        role: &'static str,
        /// The missing link.
        link: String,
    },
    /// A link is the child of two joints.
    #[error("link {link:?} is the child of two joints ({first:?} and {second:?})")]
    TwoParents {
        /// The link.
        link: String,
        /// One joint.
        first: String,
        /// The other joint.
        second: String,
    },
    /// More than one link has no parent joint.
    #[error("URDF has {count} root links ({names}); a robot is one tree")]
    SeveralRoots {
        /// How many roots.
        count: usize,
        /// Their names, comma separated.
        names: String,
    },
    /// Links that cannot be reached from the root: they form a cycle.
    #[error("kinematic cycle: links {0} are not reachable from the root")]
    Cycle(String),
    /// A joint type mcplan does not model.
    #[error("joint {joint:?} has unsupported type {kind} (the free-flyer is added by mcplan)")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// A moving joint's axis is zero or not finite.
    #[error("joint {0:?} has a zero or non-finite axis")]
    ZeroAxis(String),
    /// A number in the URDF is not allowed (NaN, negative mass, inverted limits …).
    #[error("{0}")]
    InvalidValue(String),
    /// A collision mesh could not be read.
    #[error("mesh {file:?} of link {link:?}: {reason}")]
    Mesh {
        /// The link.
        link: String,
        /// The mesh file name as written in the URDF.
        file: String,
        /// What went wrong.
        reason: String,
    },
    /// A frame name that the model does not have.
    #[error("unknown frame {name:?} (known: {known})")]
    UnknownFrame {
        /// The name asked for.
        name: String,
        /// Some known names.
        known: String,
    },
    /// A joint name that the model does not have.
    #[error("unknown joint {name:?} (known: {known})")]
    UnknownJoint {
        /// The name asked for.
        name: String,
        /// Some known names.
        known: String,
    },
    /// An operational frame whose name is taken.
    #[error("frame {0:?} already exists")]
    DuplicateFrame(String),
    /// A vector of the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    DimensionMismatch {
        /// What the vector is.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A base quaternion that is not unit length.
    #[error("base quaternion {0:?} is not unit length (norm must be 1 within 1e-6)")]
    NonUnitQuaternion([f64; 4]),
    /// A non-finite number in a configuration.
    #[error("{0} is not finite")]
    NonFinite(String),
}

/// Lists up to 12 names for an error message.
pub(crate) fn some_names<'a>(names: impl Iterator<Item = &'a str>) -> String {
    let all: Vec<&str> = names.collect();
    let mut s = all.iter().take(12).copied().collect::<Vec<_>>().join(", ");
    if all.len() > 12 {
        s.push_str(&format!(", … {} more", all.len() - 12));
    }
    s
}

impl From<mcplan_math::MathError> for ModelError {
    fn from(e: mcplan_math::MathError) -> Self {
        match e {
            mcplan_math::MathError::NonUnitQuaternion(q) => Self::NonUnitQuaternion(q),
            mcplan_math::MathError::NonFinite(what) => Self::NonFinite(what),
            // `MathError` is non-exhaustive: a new kind keeps its own message.
            other => Self::NonFinite(other.to_string()),
        }
    }
}
