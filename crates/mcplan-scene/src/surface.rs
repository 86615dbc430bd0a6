//! Horizontal contact surfaces: the unbounded ground plane and the (possibly yawed)
//! rectangular tops of obstacles.

use mcplan_math::{Iso3, Real, Vec3};
use nalgebra::{Rotation3, Translation3};
use serde::{Deserialize, Serialize};

/// A horizontal planar surface the robot can make contact with.
///
/// Bounded surfaces are rectangles of half sizes `half_extents_xy` along their own x and y
/// axes, centred at `center_xy` and turned by `yaw` about world z; the ground is unbounded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    /// `ground`, or `<obstacle>.top`.
    pub name: String,
    /// z of the plane (m).
    pub height: Real,
    /// Centre of the rectangle in world x, y (m); `[0, 0]` for the ground.
    pub center_xy: [Real; 2],
    /// Half sizes along the surface's own x and y axes (m); `None` for the unbounded ground.
    pub half_extents_xy: Option<[Real; 2]>,
    /// Rotation of the rectangle about world z (rad).
    pub yaw: Real,
    /// Coulomb friction coefficient µ.
    pub friction: Real,
}

impl Surface {
    /// The outward normal, world +z.
    pub fn normal(&self) -> Vec3 {
        Vec3::z()
    }

    /// Whether the surface is bounded (an obstacle top) rather than the ground.
    pub fn is_bounded(&self) -> bool {
        self.half_extents_xy.is_some()
    }

    /// The surface frame: origin at the rectangle's centre on the plane, x and y along the
    /// rectangle's sides, z along the normal.
    pub fn world_from_surface(&self) -> Iso3 {
        Iso3::from_parts(
            Translation3::new(self.center_xy[0], self.center_xy[1], self.height),
            Rotation3::from_axis_angle(&Vec3::z_axis(), self.yaw),
        )
    }

    /// Whether world point `xy` lies inside the rectangle shrunk by `margin` on every side
    /// (boundary included; a negative margin grows it). Always true for the unbounded ground.
    pub fn contains_xy(&self, xy: [Real; 2], margin: Real) -> bool {
        match self.half_extents_xy {
            None => true,
            Some(h) => {
                let l = to_local(xy, self.center_xy, self.yaw);
                l[0].abs() <= h[0] - margin && l[1].abs() <= h[1] - margin
            }
        }
    }

    /// The point of the rectangle shrunk by `margin` closest to world point `xy`; `xy`
    /// itself for the unbounded ground. When the margin exceeds a half size, the shrunk
    /// rectangle degenerates to the centre line (or centre point) along that side.
    pub fn clamp_xy(&self, xy: [Real; 2], margin: Real) -> [Real; 2] {
        match self.half_extents_xy {
            None => xy,
            Some(h) => {
                let l = to_local(xy, self.center_xy, self.yaw);
                let hx = (h[0] - margin).max(0.0);
                let hy = (h[1] - margin).max(0.0);
                to_world([l[0].clamp(-hx, hx), l[1].clamp(-hy, hy)], self.center_xy, self.yaw)
            }
        }
    }

    /// `p` projected onto the surface: x, y clamped as [`Surface::clamp_xy`], z = the plane.
    pub fn project(&self, p: &Vec3, margin: Real) -> Vec3 {
        let [x, y] = self.clamp_xy([p.x, p.y], margin);
        Vec3::new(x, y, self.height)
    }

    /// Signed height of `p` above the plane (m).
    pub fn height_above(&self, p: &Vec3) -> Real {
        p.z - self.height
    }

    /// The rectangle's corners in world x, y, counter-clockwise seen from above, starting at
    /// the local (−x, −y) corner; `None` for the unbounded ground.
    pub fn vertices_ccw(&self) -> Option<[[Real; 2]; 4]> {
        let [hx, hy] = self.half_extents_xy?;
        Some([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]].map(|l| to_world(l, self.center_xy, self.yaw)))
    }
}

/// World x, y → coordinates in a frame at `center` turned by `yaw`.
pub(crate) fn to_local(xy: [Real; 2], center: [Real; 2], yaw: Real) -> [Real; 2] {
    let (s, c) = yaw.sin_cos();
    let dx = xy[0] - center[0];
    let dy = xy[1] - center[1];
    [c * dx + s * dy, -s * dx + c * dy]
}

/// Coordinates in a frame at `center` turned by `yaw` → world x, y.
pub(crate) fn to_world(l: [Real; 2], center: [Real; 2], yaw: Real) -> [Real; 2] {
    let (s, c) = yaw.sin_cos();
    [center[0] + c * l[0] - s * l[1], center[1] + s * l[0] + c * l[1]]
}
