//! Rolling supports: the postures solved again so that every point contact rolls over its
//! surface instead of sliding.
//!
//! The transitions hold a point contact's sphere centre where it landed while its link tilts
//! (the shank as the hips move over a knee, the forearm as the shoulders move over an elbow).
//! A sphere that turns about a fixed centre slides on its surface; one that does not slide
//! rolls, its centre moving by `r (Δθ × n)`; on the thesis climb the knees and elbows would
//! roll 12–40 mm, and the support polygon moves with them. (The simulated base's 1.3 cm drift
//! over the knee-up is not this: it stays when the plan rolls.) This pass walks the postures in order
//! and solves each again, the point contacts it shares with the posture before rolling on from
//! where that one left them (`TaskKind::RollingContact`), a new contact held where it lands, a
//! surface contact (a sole) held by its pose, and the posture itself as the soft reference.

use mcplan_ik::{Axes, Task, TaskKind};
use mcplan_model::configuration::{base_pose, set_base_pose};
use mcplan_model::forward_kinematics;
use mcplan_model::math::Vec3;
use mcplan_robot::ContactKind;
use nalgebra::Vector2;

use super::{MotionStage, Posture, posture_task};
use crate::PlanError;
use crate::hold::{HeldContact, com_constraint, contact_bodies, support_polygon, touch_point};

impl MotionStage<'_, '_, '_> {
    /// Re-poses `postures[1..]` so that their point supports roll without slipping. A
    /// posture whose contacts the IK cannot all hold keeps its closest answer; validation
    /// reports the slip.
    pub(super) fn roll_supports(&mut self, postures: &mut [Posture]) -> Result<(), PlanError> {
        let robot = self.ctx.robot;
        let model = &robot.model;
        let s = *self.settings;
        // How far the rolling has moved the base from the plan so far (seeds the next solve).
        let mut base_shift = Vec3::zeros();
        for k in 1..postures.len() {
            let (prev, posture, next) = (&postures[k - 1], &postures[k], postures.get(k + 1));
            let kin = forward_kinematics(model, &mut self.ws.data, &prev.q)?;
            let mut tasks = Vec::with_capacity(posture.supports.len() + 2);
            let mut rolled: Vec<HeldContact> = Vec::with_capacity(posture.supports.len());
            let mut any_rolling = false;
            for c in &posture.supports {
                let cp = robot.contact(c.contact);
                let carried = cp.kind == ContactKind::Point && prev.supports.iter().any(|p| p.same_as(c));
                if carried {
                    let x = kin.world_from_frame(cp.frame);
                    tasks.push(Task::hard(TaskKind::RollingContact {
                        frame: cp.frame,
                        centre: x.translation.vector,
                        rotation: x.rotation,
                        radius: cp.radius,
                        normal: c.surface.normal(),
                    }));
                    // Nor does it spin about the normal: a knee is a shank lying along the
                    // box, whose line contact turns only by sliding its length over it (the
                    // plan turned the left one 1 rad about its knee while the right leg swung
                    // up, and the simulated knee ended 8 cm from its planned place). A link
                    // with two supports on the surface (a forearm on its elbow and hand) has
                    // its spin fixed by them already; a third row would over-determine it.
                    let body = model.frame(cp.frame).body;
                    let alone = || {
                        !posture
                            .supports
                            .iter()
                            .any(|o| o.contact != c.contact && model.frame(robot.contact(o.contact).frame).body == body)
                    };
                    if s.hold_spin && alone() {
                        tasks.push(Task::hard(TaskKind::FrameOrientation {
                            frame: cp.frame,
                            target: x.rotation,
                            axes: Axes([false, false, true]),
                        }));
                    }
                    let point = touch_point(robot, &kin, c.contact, &c.surface);
                    rolled.push(HeldContact { point, ..c.clone() });
                    any_rolling = true;
                } else {
                    tasks.push(c.task(robot));
                    rolled.push(c.clone());
                }
            }
            if !any_rolling && base_shift.norm() == 0.0 {
                continue;
            }
            let planned = &posture.q;
            tasks.push(posture_task(model, planned, 1.0));
            tasks.push(Task::soft(
                TaskKind::BasePosition {
                    target: base_pose(model, planned).translation.vector + base_shift,
                    axes: Axes::XYZ,
                },
                1.0,
            ));
            // The CoM keeps the margin the planned posture had (up to `arc_com_margin`, at
            // least half `com_margin`) in the supports of the segments on both sides of it
            // (those held by this posture and the one before, and by this one and the next):
            // where a foot lifts, the CoM must already be over what remains.
            let com = forward_kinematics(model, &mut self.ws.data, planned)?.com();
            let com = Vector2::new(com.x, com.y);
            let mut constraint: Option<mcplan_ik::ComPolygon> = None;
            for neighbour in [Some(prev), next].into_iter().flatten() {
                let shared: Vec<usize> = (0..posture.supports.len())
                    .filter(|&i| neighbour.supports.iter().any(|p| p.same_as(&posture.supports[i])))
                    .collect();
                let pick = |from: &[HeldContact]| shared.iter().map(|&i| from[i].clone()).collect::<Vec<_>>();
                let planned_polygon = support_polygon(robot, &pick(&posture.supports));
                if planned_polygon.is_degenerate() {
                    continue;
                }
                let margin = (planned_polygon.signed_margin(&com) - 2e-4)
                    .min(s.arc_com_margin.max(s.com_margin))
                    .max(0.5 * s.com_margin);
                if let Some(half_planes) = com_constraint(&support_polygon(robot, &pick(&rolled)), margin) {
                    match &mut constraint {
                        Some(c) => {
                            c.normals.extend(half_planes.normals);
                            c.offsets.extend(half_planes.offsets);
                        }
                        None => constraint = Some(half_planes),
                    }
                }
            }
            let touching = contact_bodies(model, robot, &posture.supports);
            let mut seed = planned.clone();
            let mut pose = base_pose(model, &seed);
            pose.translation.vector += base_shift;
            set_base_pose(model, &mut seed, &pose);
            let problem = self.problem(tasks.clone(), constraint.clone(), &touching, s.free_clearance, &seed);
            let mut result = self.solve(&problem, &seed)?;
            // An IK stopped at its iteration limit can leave a link pressed into an obstacle
            // (a planted knee's shank into the box edge, 8.7 mm): solved again from its last
            // answer (fresh iterations, the rows of the links near an obstacle there) up to
            // five times, the answer pressing least kept. (Progress comes in steps: 8.7, 3.9,
            // 3.9, then 0.5 mm on the wide-forearm demonstration.)
            let mut depth = self.excess_penetration(&result.q, &touching)?;
            let mut last = result.q.clone();
            for _ in 0..5 {
                if depth <= 0.0 {
                    break;
                }
                let problem = self.problem(tasks.clone(), constraint.clone(), &touching, s.free_clearance, &last);
                let again = self.solve(&problem, &last)?;
                let pressed = self.excess_penetration(&again.q, &touching)?;
                last = again.q.clone();
                if pressed < depth {
                    (result, depth) = (again, pressed);
                }
            }
            base_shift = base_pose(model, &result.q).translation.vector - base_pose(model, planned).translation.vector;
            postures[k].q = result.q;
        }
        Ok(())
    }
}
