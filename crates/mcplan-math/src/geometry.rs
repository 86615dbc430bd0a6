//! Geometry primitives in their own frame: the shapes of links and obstacles as plain data.
//! Distances are computed elsewhere (`mcplan-geometry`).

use crate::{Real, Vec3};

/// A collision geometry in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// An axis-aligned box centred at the origin.
    Box {
        /// Half sizes along x, y, z (m).
        half_extents: Vec3,
    },
    /// A sphere centred at the origin.
    Sphere {
        /// Radius (m).
        radius: Real,
    },
    /// A cylinder along z, centred at the origin.
    Cylinder {
        /// Radius (m).
        radius: Real,
        /// Half the length along z (m).
        half_length: Real,
    },
    /// A segment along z of length `2 half_length`, centred at the origin, swept by `radius`.
    Capsule {
        /// Radius (m).
        radius: Real,
        /// Half the segment length (m).
        half_length: Real,
    },
    /// A triangle mesh, already scaled; triangles wind counter-clockwise seen from outside.
    Mesh {
        /// Vertices (m).
        vertices: Vec<Vec3>,
        /// Vertex indices of each triangle.
        triangles: Vec<[u32; 3]>,
    },
}
