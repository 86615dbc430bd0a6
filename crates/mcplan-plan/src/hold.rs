//! Holding contacts in an IK problem: the hard tasks that keep a set of contacts where they
//! are, their support polygon, and the clearance rows that keep the other links off the
//! obstacles. Shared by the transition and motion stages.

use mcplan_geometry::{CollisionModel, ObstacleId, RobotShapeId, ShapeRef};
use mcplan_ik::{Axes, Clearance, Task, TaskKind};
use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::{BodyId, Kinematics, Model};
use mcplan_robot::{ContactId, ContactKind, Robot};
use mcplan_scene::{Scene, Surface};
use mcplan_stability::SupportPolygon;
use nalgebra::{Rotation3, Translation3, Vector2};

use crate::PlanError;
use crate::context::tree_neighbours;
use crate::keyframe::{KeyFrameContact, touch_points};

/// Two holds of one contact point on one surface closer than this are the same contact (m): a
/// support the motion keeps from one posture to the next, not a contact broken and made again.
pub const SAME_CONTACT: f64 = 5e-3;

/// A contact held on a surface: the point where it touches and, for surface contacts
/// (feet), the contact frame's orientation.
#[derive(Clone, Debug)]
pub struct HeldContact {
    /// The robot's contact point.
    pub contact: ContactId,
    /// The surface it rests on.
    pub surface: Surface,
    /// Where it touches the surface (world, m).
    pub point: Vec3,
    /// Orientation of the contact frame.
    pub rotation: Rotation3<f64>,
}

impl HeldContact {
    /// A key-frame's contact, resolved against the robot and the scene.
    pub fn from_keyframe(robot: &Robot, scene: &Scene, c: &KeyFrameContact) -> Result<Self, PlanError> {
        let contact = robot.contact_id(&c.name).ok_or_else(|| PlanError::Unknown {
            state: None,
            what: "contact point",
            name: c.name.clone(),
        })?;
        let surface = scene.surface(&c.surface).ok_or_else(|| PlanError::Unknown {
            state: None,
            what: "surface",
            name: c.surface.clone(),
        })?;
        let rotation = mcplan_model::math::quat_from_xyzw(c.quaternion_xyzw, 1e-6)
            .map(|u| u.to_rotation_matrix())
            .ok_or_else(|| PlanError::Invalid(format!("contact {:?}: non-unit quaternion", c.name)))?;
        Ok(Self {
            contact,
            surface,
            point: Vec3::from(c.position),
            rotation,
        })
    }

    /// Same contact point on the same surface at the same place (within [`SAME_CONTACT`]).
    pub fn same_as(&self, other: &HeldContact) -> bool {
        self.contact == other.contact
            && self.surface.name == other.surface.name
            && (self.point - other.point).norm() <= SAME_CONTACT
    }

    /// Where the contact frame's origin is when the contact touches at `point`: the sphere's
    /// centre for a point contact, the frame itself for a surface contact.
    pub fn frame_target(&self, robot: &Robot) -> Vec3 {
        let cp = robot.contact(self.contact);
        match cp.kind {
            ContactKind::Point => self.point + cp.radius * self.surface.normal(),
            _ => self.point,
        }
    }

    /// The hard task holding it.
    pub fn task(&self, robot: &Robot) -> Task {
        let cp = robot.contact(self.contact);
        match cp.kind {
            ContactKind::Point => Task::hard(TaskKind::FramePosition {
                frame: cp.frame,
                target: self.frame_target(robot),
                axes: Axes::XYZ,
            }),
            _ => Task::hard(TaskKind::FramePose {
                frame: cp.frame,
                target: Iso3::from_parts(Translation3::from(self.point), self.rotation),
            }),
        }
    }

    /// Where the contact touches its surface in the posture of `kin` (the sphere's lowest
    /// point along the surface normal for a point contact).
    pub fn touch_point(&self, robot: &Robot, kin: &Kinematics<'_>) -> Vec3 {
        touch_point(robot, kin, self.contact, &self.surface)
    }
}

/// Where contact `contact` touches `surface` in the posture of `kin`.
pub fn touch_point(robot: &Robot, kin: &Kinematics<'_>, contact: ContactId, surface: &Surface) -> Vec3 {
    let cp = robot.contact(contact);
    let x = kin.world_from_frame(cp.frame).translation.vector;
    match cp.kind {
        ContactKind::Point => x - cp.radius * surface.normal(),
        _ => x,
    }
}

/// The support polygon of `held` as placed (surface contacts by their corners).
pub fn support_polygon(robot: &Robot, held: &[HeldContact]) -> SupportPolygon {
    let mut points = Vec::new();
    for h in held {
        let cp = robot.contact(h.contact);
        let placement = Iso3::from_parts(Translation3::from(h.point), h.rotation);
        points.extend(touch_points(cp, &placement, h.point).map(|p| Vector2::new(p.x, p.y)));
    }
    SupportPolygon::from_points(&points)
}

/// The IK's CoM constraint for `polygon` shrunk by `margin`; `None` when nothing of the
/// polygon is left (or it is a segment or a point).
pub fn com_constraint(polygon: &SupportPolygon, margin: f64) -> Option<mcplan_ik::ComPolygon> {
    polygon.shrunk(margin).filter(|p| !p.is_degenerate()).map(|p| {
        let (normals, offsets) = p.half_planes();
        mcplan_ik::ComPolygon { normals, offsets }
    })
}

/// Bodies that may touch an obstacle: those carrying a held contact and their tree
/// neighbours.
pub fn contact_bodies(model: &Model, robot: &Robot, held: &[HeldContact]) -> Vec<BodyId> {
    let mut bodies: Vec<BodyId> = Vec::new();
    for h in held {
        let b = model.frame(robot.contact(h.contact).frame).body;
        for candidate in model.bodies.iter().enumerate().map(|(i, _)| BodyId(i)) {
            if tree_neighbours(model, b, candidate) && !bodies.contains(&candidate) {
                bodies.push(candidate);
            }
        }
    }
    bodies
}

/// Clearance rows: every robot shape against every obstacle, `margin` (m) for free links,
/// `touching_margin` (≤ 0: touching allowed) for `touching` bodies.
pub fn clearance_rows(cm: &CollisionModel, touching: &[BodyId], margin: f64, touching_margin: f64) -> Vec<Clearance> {
    let mut rows = Vec::new();
    for (k, shape) in cm.robot_shapes().iter().enumerate() {
        let touches = touching.contains(&shape.body);
        for o in 0..cm.obstacles().len() {
            rows.push(Clearance {
                a: ShapeRef::Robot(RobotShapeId(k)),
                b: ShapeRef::Obstacle(ObstacleId(o)),
                margin: if touches { touching_margin } else { margin },
            });
        }
    }
    rows
}

/// Distance kept between the shapes of mirror chains (m).
pub const SELF_CLEARANCE: f64 = 0.0;

/// Clearance rows keeping each pair at least `margin` apart.
pub fn self_clearance_rows(
    pairs: &[(RobotShapeId, RobotShapeId)],
    margin: f64,
) -> impl Iterator<Item = Clearance> + '_ {
    pairs.iter().map(move |&(a, b)| Clearance {
        a: ShapeRef::Robot(a),
        b: ShapeRef::Robot(b),
        margin,
    })
}
