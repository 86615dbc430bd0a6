//! The scene file format (TOML, DESIGN.md §3) and its validation.

use std::str::FromStr;

use mcplan_math::{Iso3, Real, Vec3};
use nalgebra::{Rotation3, Translation3};
use serde::{Deserialize, Serialize};

use crate::error::SceneError;
use crate::obstacle::Obstacle;
use crate::surface::Surface;

/// The most obstacles a scene may have (the shipped ones have one; every obstacle is a
/// clearance pair for every link in every IK solve).
pub const MAX_OBSTACLES: usize = 256;
/// Name of the ground surface; no obstacle may use it.
pub const GROUND: &str = "ground";

/// A scene: the ground, cuboid obstacles, the robot's start and an optional goal region.
///
/// Serializes to the same keys as its TOML file (obstacles under `obstacle`), so it can be
/// written into a plan folder as JSON and read back. Values read from anywhere but
/// [`Scene::from_toml`] should be checked with [`Scene::validate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name (`thesis_simulation`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// One line for humans.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The ground plane.
    pub ground: Ground,
    /// Cuboid obstacles, `[[obstacle]]` tables in the file.
    #[serde(rename = "obstacle", default)]
    pub obstacles: Vec<Obstacle>,
    /// Where the robot starts; the origin facing +x when omitted (DESIGN.md §2).
    #[serde(default)]
    pub start: Start,
    /// The region to reach (chapter 5), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal: Option<Goal>,
}

/// The horizontal ground plane.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// z of the plane (m).
    pub height: Real,
    /// Coulomb friction coefficient µ.
    pub friction: Real,
}

/// The robot base's planar start pose on the ground.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Start {
    /// Base position in world x, y (m).
    pub base_xy: [Real; 2],
    /// Heading about world z (rad); 0 faces +x.
    pub yaw: Real,
}

/// A circular goal region on the ground plane seen from above (chapter 5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Goal {
    /// Centre in world x, y (m).
    pub center_xy: [Real; 2],
    /// Radius (m).
    pub radius: Real,
}

impl Goal {
    /// Whether world point `xy` is within the goal radius (boundary included).
    pub fn contains_xy(&self, xy: [Real; 2]) -> bool {
        (xy[0] - self.center_xy[0]).hypot(xy[1] - self.center_xy[1]) <= self.radius
    }
}

impl Scene {
    /// How far (m) the start position must stay outside every obstacle's footprint: about
    /// the radius of the robot's standing footprint around its base (COMAN's toes are
    /// ~0.13 m ahead of the base, its soles' outer edges ~0.12 m to either side), so the
    /// robot does not start standing inside or against a box.
    pub const START_CLEARANCE: Real = 0.15;

    /// Parses a scene from TOML text and validates it ([`Scene::validate`]).
    pub fn from_toml(text: &str) -> Result<Self, SceneError> {
        let scene: Scene = toml::from_str(text).map_err(|e| SceneError::Toml {
            message: one_line(e.message()),
            line: e.span().map(|s| line_of(text, s.start)),
        })?;
        scene.validate()?;
        Ok(scene)
    }

    /// Checks the scene: every number finite; sizes, friction coefficients and the goal
    /// radius positive; obstacle names unique, non-empty, without `.` and not `ground`;
    /// no obstacle below the ground; the start outside every obstacle footprint inflated by
    /// [`Scene::START_CLEARANCE`].
    pub fn validate(&self) -> Result<(), SceneError> {
        finite("ground.height", self.ground.height)?;
        positive("ground.friction", self.ground.friction)?;
        for (i, &v) in self.start.base_xy.iter().enumerate() {
            finite(&format!("start.base_xy[{i}]"), v)?;
        }
        finite("start.yaw", self.start.yaw)?;
        if let Some(goal) = &self.goal {
            for (i, &v) in goal.center_xy.iter().enumerate() {
                finite(&format!("goal.center_xy[{i}]"), v)?;
            }
            positive("goal.radius", goal.radius)?;
        }
        if self.obstacles.len() > MAX_OBSTACLES {
            return Err(SceneError::TooManyObstacles(self.obstacles.len()));
        }
        for (k, o) in self.obstacles.iter().enumerate() {
            check_name(&o.name)?;
            if self.obstacles[..k].iter().any(|p| p.name == o.name) {
                return Err(SceneError::DuplicateObstacle(o.name.clone()));
            }
            let field = |what: &str| format!("obstacle {:?} {what}", o.name);
            for (i, &v) in o.size.iter().enumerate() {
                positive(&field(&format!("size[{i}]")), v)?;
            }
            for (i, &v) in o.center.iter().enumerate() {
                finite(&field(&format!("center[{i}]")), v)?;
            }
            finite(&field("yaw"), o.yaw)?;
            positive(&field("friction"), o.friction)?;
            if o.bottom_height() < self.ground.height - 1e-9 {
                return Err(SceneError::BelowGround {
                    obstacle: o.name.clone(),
                    bottom: o.bottom_height(),
                    ground: self.ground.height,
                });
            }
            if o.footprint_contains_xy(self.start.base_xy, Self::START_CLEARANCE) {
                return Err(SceneError::StartInsideObstacle {
                    obstacle: o.name.clone(),
                    base_xy: self.start.base_xy,
                    clearance: Self::START_CLEARANCE,
                });
            }
        }
        Ok(())
    }

    /// The ground as a contact surface named `ground`.
    pub fn ground_surface(&self) -> Surface {
        Surface {
            name: GROUND.to_string(),
            height: self.ground.height,
            center_xy: [0.0, 0.0],
            half_extents_xy: None,
            yaw: 0.0,
            friction: self.ground.friction,
        }
    }

    /// Every contact surface: the ground first, then each obstacle's top in file order.
    pub fn surfaces(&self) -> Vec<Surface> {
        std::iter::once(self.ground_surface())
            .chain(self.obstacles.iter().map(Obstacle::top))
            .collect()
    }

    /// A surface by name: `ground`, `<obstacle>.top`, or a bare obstacle name for its top.
    pub fn surface(&self, name: &str) -> Option<Surface> {
        if name == GROUND {
            return Some(self.ground_surface());
        }
        let obstacle = name.strip_suffix(".top").unwrap_or(name);
        self.obstacle(obstacle).map(Obstacle::top)
    }

    /// An obstacle by name.
    pub fn obstacle(&self, name: &str) -> Option<&Obstacle> {
        self.obstacles.iter().find(|o| o.name == name)
    }

    /// The robot base's planar start pose: translation (x, y, ground height), rotation
    /// `yaw` about z. Compose a standing posture's base pose (soles at z = 0) with it.
    pub fn world_from_start(&self) -> Iso3 {
        Iso3::from_parts(
            Translation3::new(self.start.base_xy[0], self.start.base_xy[1], self.ground.height),
            Rotation3::from_axis_angle(&Vec3::z_axis(), self.start.yaw),
        )
    }

    /// A copy with obstacle `name` made `height` tall, standing on the ground (centre
    /// z = ground + height / 2) with the same footprint and position; validated.
    pub fn with_obstacle_height(&self, name: &str, height: Real) -> Result<Scene, SceneError> {
        let mut scene = self.clone();
        let ground = scene.ground.height;
        let o = scene
            .obstacles
            .iter_mut()
            .find(|o| o.name == name)
            .ok_or_else(|| SceneError::UnknownObstacle(name.to_string()))?;
        o.size[2] = height;
        o.center[2] = ground + height / 2.0;
        scene.validate()?;
        Ok(scene)
    }
}

impl FromStr for Scene {
    type Err = SceneError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        Scene::from_toml(text)
    }
}

fn check_name(name: &str) -> Result<(), SceneError> {
    let reason = if name == GROUND {
        "is reserved for the ground surface"
    } else if name.trim().is_empty() {
        "is empty"
    } else if name.contains('.') {
        "contains '.', which separates an obstacle from its surface (box.top)"
    } else {
        return Ok(());
    };
    Err(SceneError::InvalidObstacleName {
        name: name.to_string(),
        reason: reason.to_string(),
    })
}

fn finite(field: &str, value: Real) -> Result<(), SceneError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(SceneError::NonFinite {
            field: field.to_string(),
            value,
        })
    }
}

fn positive(field: &str, value: Real) -> Result<(), SceneError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(SceneError::NotPositive {
            field: field.to_string(),
            value,
        })
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}
