//! Cuboid obstacles.

use mcplan_math::geometry::Geometry;
use mcplan_math::{Iso3, Real, Vec3};
use nalgebra::{Point3, Rotation3, Translation3};
use serde::{Deserialize, Serialize};

use crate::surface::{Surface, to_local};

/// A cuboid obstacle standing in the scene (a box to climb), turned about world z only.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Unique name; its top surface is `<name>.top`.
    pub name: String,
    /// Centre of the box in the world (m).
    pub center: [Real; 3],
    /// Full lengths along the box's own x (depth), y (width), z (height) (m).
    pub size: [Real; 3],
    /// Rotation about world z (rad); 0 when omitted.
    #[serde(default)]
    pub yaw: Real,
    /// Coulomb friction coefficient µ of its surfaces.
    pub friction: Real,
}

impl Obstacle {
    /// The box frame: origin at the centre, axes along the box's sides.
    pub fn world_from_box(&self) -> Iso3 {
        Iso3::from_parts(
            Translation3::new(self.center[0], self.center[1], self.center[2]),
            Rotation3::from_axis_angle(&Vec3::z_axis(), self.yaw),
        )
    }

    /// Half sizes along the box's own axes (m).
    pub fn half_extents(&self) -> Vec3 {
        Vec3::from(self.size) / 2.0
    }

    /// The collision shape in the box frame ([`Obstacle::world_from_box`]).
    pub fn geometry(&self) -> Geometry {
        Geometry::Box {
            half_extents: self.half_extents(),
        }
    }

    /// z of the top face (m).
    pub fn top_height(&self) -> Real {
        self.center[2] + self.size[2] / 2.0
    }

    /// z of the bottom face (m).
    pub fn bottom_height(&self) -> Real {
        self.center[2] - self.size[2] / 2.0
    }

    /// The top face as a contact surface named `<name>.top`.
    pub fn top(&self) -> Surface {
        Surface {
            name: format!("{}.top", self.name),
            height: self.top_height(),
            center_xy: [self.center[0], self.center[1]],
            half_extents_xy: Some([self.size[0] / 2.0, self.size[1] / 2.0]),
            yaw: self.yaw,
            friction: self.friction,
        }
    }

    /// Whether world point `p` lies inside the box inflated by `margin` on every side
    /// (boundary included; a negative margin shrinks it).
    pub fn contains(&self, p: &Vec3, margin: Real) -> bool {
        let l = self.world_from_box().inverse_transform_point(&Point3::from(*p));
        let h = self.half_extents();
        (0..3).all(|i| l[i].abs() <= h[i] + margin)
    }

    /// Whether world point `xy` lies inside the box's footprint (its rectangle seen from
    /// above) inflated by `margin` on every side.
    pub fn footprint_contains_xy(&self, xy: [Real; 2], margin: Real) -> bool {
        let l = to_local(xy, [self.center[0], self.center[1]], self.yaw);
        l[0].abs() <= self.size[0] / 2.0 + margin && l[1].abs() <= self.size[1] / 2.0 + margin
    }
}
