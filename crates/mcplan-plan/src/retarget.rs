//! Retargeting a demonstrated contact sequence to a robot in a scene: scale positions from the
//! demonstrator to the robot, express them in the scene's start frame, and project each contact
//! onto its surface (z on the plane, x–y inside its bounds), so a demonstration made on one
//! obstacle height adapts to another (the thesis's 0.275 m box against COMAN's 0.291 m knee).

use mcplan_model::math::Vec3;
use mcplan_robot::{BasePose, Robot};
use mcplan_scene::Scene;

use crate::{ContactSequence, PlanError};

/// Contacts are kept this far inside a bounded surface's edges (m), plus the contact's radius.
pub const EDGE_MARGIN: f64 = 0.01;

/// The sequence at robot scale on the scene's surfaces (`scale` becomes 1).
///
/// Fails on a contact name the robot does not have or a surface the scene does not have.
pub fn retarget(sequence: &ContactSequence, robot: &Robot, scene: &Scene) -> Result<ContactSequence, PlanError> {
    let world_from_start = scene.world_from_start();
    let mut out = sequence.clone();
    out.scale = 1.0;
    out.obstacle_height = None;
    out.source = format!("{} (retargeted to {})", sequence.source, robot.model.name);
    for (i, state) in out.states.iter_mut().enumerate() {
        for c in &mut state.contacts {
            let id = robot.contact_id(&c.name).ok_or_else(|| {
                PlanError::Invalid(format!(
                    "state {i}: {:?} is not a contact point of {} (known: {})",
                    c.name,
                    robot.model.name,
                    robot
                        .contacts
                        .iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            let surface = scene.surface(&c.surface).ok_or_else(|| {
                PlanError::Invalid(format!(
                    "state {i}: contact {:?} is on surface {:?}, which the scene does not have",
                    c.name, c.surface
                ))
            })?;
            let scaled = Vec3::from(c.position) * sequence.scale;
            let world = world_from_start * nalgebra::Point3::from(scaled);
            let radius = robot.contact(id).radius;
            let on = surface.project(&world.coords, EDGE_MARGIN + radius);
            c.position = [on.x, on.y, on.z];
            c.surface = surface.name.clone();
            if let Some(q) = c.quaternion_xyzw {
                let r = mcplan_model::math::quat_from_xyzw(q, 1e-6)
                    .ok_or_else(|| PlanError::Invalid(format!("state {i}: contact {:?} quaternion", c.name)))?;
                let world_rot = world_from_start.rotation * r.to_rotation_matrix();
                let uq = nalgebra::UnitQuaternion::from_rotation_matrix(&world_rot);
                c.quaternion_xyzw = Some(mcplan_model::math::quat_to_xyzw(&uq));
            }
        }
        if let Some(base) = &mut state.base {
            let p = world_from_start * nalgebra::Point3::from(Vec3::from(base.position) * sequence.scale);
            let pose = base.to_iso().map_err(|e| PlanError::Model {
                context: format!("state {i}: base: "),
                source: e.into(),
            })?;
            let rotated = world_from_start.rotation * pose.rotation;
            *base = BasePose::from_iso(&mcplan_model::math::Iso3::from_parts(
                nalgebra::Translation3::from(p.coords),
                rotated,
            ));
        }
    }
    Ok(out)
}
