//! The second step of a move: an arc (thesis eq. 4.29) for each contact the chain makes (or,
//! for a chain that only breaks contact, for each contact it lifts), sampled at control points
//! and solved by IK with Csup held, the CoM kept in Csup's polygon and the pelvis target kept.
//! Where the moving chain comes closer to an obstacle than `p_safe`, the control point is
//! pushed along the obstacle normal (eq. 4.30) and solved again; a control point the IK cannot
//! reach is split in two. The last one puts the new contacts on their surface, in
//! reach-to-support mode (eqs. 4.26-4.27), or as near their targets as the supports allow.

use std::collections::VecDeque;

use mcplan_ik::{Axes, ComPolygon, Task, TaskKind};
use mcplan_model::math::Vec3;
use mcplan_model::{BodyId, forward_kinematics};
use nalgebra::{DVector, Vector2};

use super::shift::WeightShift;
use super::{
    Group, MIN_PHASE_STEP, MotionStage, MoveError, Posture, REACH_ROUNDS, blend, held, pelvis_task, posture_task,
};
use crate::arc::{Arc, offset_point};
use crate::hold::{HeldContact, contact_bodies, touch_point};
use crate::keyframe::supported_mass;
use mcplan_trajectory::{WaypointKind, WaypointLabel};

/// Start and end (world, m) of each arc.
type ArcEnds = Vec<(Vec3, Vec3)>;

/// The arcs of a move and what is held along them.
struct ArcPath<'m> {
    shift: &'m WeightShift,
    group: &'m Group,
    /// The leading contacts (made, or lifted) with their arcs.
    leading: Vec<HeldContact>,
    arcs: Vec<Arc>,
    /// Bodies of the moving chain.
    moving: Vec<BodyId>,
    /// Bodies that may touch while Csup holds.
    touching_sup: Vec<BodyId>,
    /// The key-frame the move leads to.
    q_target: &'m DVector<f64>,
}

/// What the arc has reached so far.
struct ArcState {
    /// The last solved posture.
    q: DVector<f64>,
    /// The path's offset (eq. 4.30), carried on to the next control points.
    shift: Vec3,
    /// The contacts made, where they landed.
    makes: Vec<HeldContact>,
    /// Csup and the contacts made.
    final_supports: Vec<HeldContact>,
    relocations: usize,
    offsets: usize,
    min_clearance: f64,
}

/// The arcs of one move, solved.
pub(super) struct MoveArcs {
    /// The arc postures, the last with the new contacts made.
    pub postures: Vec<Posture>,
    /// The contacts made, where they landed (relocated when out of reach).
    pub makes: Vec<HeldContact>,
    /// The last posture.
    pub q: DVector<f64>,
    /// Arcs made.
    pub arcs: Vec<Arc>,
    /// Control points solved.
    pub control_points: usize,
    /// Control points pushed off an obstacle.
    pub offsets: usize,
    /// Times the contacts made landed short of their targets.
    pub relocations: usize,
    /// The moving chain's closest approach to an obstacle over the intermediate points (m).
    pub min_clearance: f64,
}

impl MotionStage<'_, '_, '_> {
    /// The arcs of `group`'s move from the transition posture of `shift` towards the key-frame
    /// `q_target` of `state`.
    pub(super) fn arcs(
        &mut self,
        shift: &WeightShift,
        group: &Group,
        state: usize,
        q_target: &DVector<f64>,
    ) -> Result<MoveArcs, MoveError> {
        let s = *self.settings;
        let (leading, ends) = self.leading_contacts(&shift.q, group, q_target)?;
        let arcs: Vec<Arc> = ends
            .iter()
            .map(|(p1, p2)| Arc::new(*p1, *p2, self.obstacle_height_near(p1, p2), &s.arc))
            .collect();
        let phases = arcs
            .iter()
            .map(|a| a.control_phases(&s.arc))
            .max_by_key(|p| p.len())
            .unwrap_or_default();
        let path = ArcPath {
            shift,
            group,
            // The moving chain: bodies from the leading contacts' bodies outwards.
            moving: self.moving_bodies(&leading),
            touching_sup: contact_bodies(self.ctx.model(), self.ctx.robot, &shift.csup),
            leading,
            arcs,
            q_target,
        };
        let mut st = ArcState {
            q: shift.q.clone(),
            shift: Vec3::zeros(),
            makes: group.makes.clone(),
            final_supports: shift.csup.iter().chain(&group.makes).cloned().collect(),
            relocations: 0,
            offsets: 0,
            min_clearance: f64::INFINITY,
        };
        let mut postures = Vec::new();
        // Control points to solve; one the IK cannot reach from the last is split in two.
        let mut queue: VecDeque<f64> = phases.iter().copied().collect();
        let mut previous_phase = 0.0;
        let mut solved = 0;
        while let Some(phase) = queue.pop_front() {
            if let Some(reason) = self.control_point(&path, &mut st, phase)? {
                if phase - previous_phase > MIN_PHASE_STEP {
                    queue.push_front(phase);
                    queue.push_front(0.5 * (previous_phase + phase));
                    continue;
                }
                return Err(reason);
            }
            previous_phase = phase;
            solved += 1;
            let last = phase >= 1.0;
            postures.push(Posture {
                q: st.q.clone(),
                label: WaypointLabel {
                    kind: WaypointKind::Arc,
                    state,
                },
                supports: if last {
                    st.final_supports.clone()
                } else {
                    shift.csup.clone()
                },
            });
        }
        Ok(MoveArcs {
            postures,
            makes: st.makes,
            q: st.q,
            arcs: path.arcs,
            control_points: solved,
            offsets: st.offsets,
            relocations: st.relocations,
            min_clearance: st.min_clearance,
        })
    }

    /// The contacts an arc leads, with each arc's start and end (world, m): those the chain
    /// makes, from where they are to their targets; or, when it makes none, those it breaks,
    /// from where they are to where the key-frame `q_target` has them.
    fn leading_contacts(
        &mut self,
        q: &DVector<f64>,
        group: &Group,
        q_target: &DVector<f64>,
    ) -> Result<(Vec<HeldContact>, ArcEnds), MoveError> {
        let robot = self.ctx.robot;
        let model = &robot.model;
        let kin = forward_kinematics(model, &mut self.ws.data, q)?;
        let at = |c: &HeldContact| kin.world_from_frame(robot.contact(c.contact).frame).translation.vector;
        if !group.makes.is_empty() {
            let ends = group.makes.iter().map(|m| (at(m), m.frame_target(robot))).collect();
            return Ok((group.makes.clone(), ends));
        }
        let starts: Vec<Vec3> = group.breaks.iter().map(at).collect();
        let kin_b = forward_kinematics(model, &mut self.ws.data, q_target)?;
        let ends = group
            .breaks
            .iter()
            .zip(starts)
            .map(|(b, p1)| {
                (
                    p1,
                    kin_b
                        .world_from_frame(robot.contact(b.contact).frame)
                        .translation
                        .vector,
                )
            })
            .collect();
        Ok((group.breaks.clone(), ends))
    }

    /// Solves the control point at `phase` of the arcs, updating `st`; the reason it failed,
    /// if it did (the caller splits the step).
    fn control_point(&mut self, path: &ArcPath, st: &mut ArcState, phase: f64) -> Result<Option<MoveError>, MoveError> {
        let robot = self.ctx.robot;
        let model = &robot.model;
        let s = *self.settings;
        let (csup, shift) = (&path.shift.csup, path.shift);
        let last = phase >= 1.0;
        let mut last_offset = Vec3::zeros();
        let mut rounds = 0;
        loop {
            let mut tasks: Vec<Task> = csup.iter().map(|c| c.task(robot)).collect();
            let mut checked = csup.len();
            if last && !st.makes.is_empty() {
                tasks.extend(st.makes.iter().map(|m| m.task(robot)));
                checked += st.makes.len();
            } else {
                for (c, arc) in path.leading.iter().zip(&path.arcs) {
                    // Soft: the supports come first; the link follows the arc as closely as
                    // they allow.
                    tasks.push(Task::soft(
                        TaskKind::FramePosition {
                            frame: robot.contact(c.contact).frame,
                            target: arc.point(phase) + st.shift,
                            axes: Axes::XYZ,
                        },
                        s.path_weight,
                    ));
                }
            }
            tasks.push(pelvis_task(shift.pelvis, s.pelvis_weight));
            tasks.push(posture_task(
                model,
                &blend(model, &shift.q, path.q_target, phase),
                s.posture_weight,
            ));
            let touching: Vec<BodyId> = if last {
                contact_bodies(model, robot, &st.final_supports)
            } else {
                path.touching_sup.clone()
            };
            let com_polygon = &shift.arc_com_polygon;
            let mut problem = self.problem(tasks, Some(com_polygon.clone()), &touching, s.free_clearance, &st.q);
            let mut result = self.solve(&problem, &st.q)?;
            if last && !st.makes.is_empty() && held(&result.residuals[..checked], s.hold_tolerance) {
                // Reach-to-support: re-aimed from each result, as the other tasks pull the
                // supported mass back.
                let fixed = problem.tasks.len();
                for _ in 0..REACH_ROUNDS {
                    let reach = self.reach_to_support(&st.makes, &result.q);
                    if reach.is_empty() {
                        break;
                    }
                    problem.tasks.truncate(fixed);
                    problem.tasks.extend(reach);
                    let r = self.solve(&problem, &result.q)?;
                    if !held(&r.residuals[..checked], s.hold_tolerance) {
                        break;
                    }
                    result = r;
                }
            }
            if last && !st.makes.is_empty() && !held(&result.residuals[..checked], s.hold_tolerance) {
                // The target is out of reach with Csup held: land on the same surface as close
                // to it as the supports allow (a later move of this chain slides it to the
                // target once the other chains have moved).
                if let Some((relocated, r)) =
                    self.relocate(csup, &st.makes, &shift.pelvis, com_polygon, &st.final_supports, &st.q)?
                    && !relocated.iter().any(|m| path.group.breaks.iter().any(|b| b.same_as(m)))
                {
                    st.makes = relocated;
                    st.final_supports = csup.iter().chain(&st.makes).cloned().collect();
                    st.relocations += 1;
                    result = r;
                }
            }
            // A posture with a link pressed into the box is not kept, even with the supports
            // held.
            let clear = self.clear(&result.q, &touching)?;
            let holds = held(&result.residuals[..checked], s.hold_tolerance);
            if !last && rounds > 0 && !(clear && holds) {
                // The offset path asks too much of the supports: back to the last one held.
                st.shift -= last_offset;
                rounds = s.arc.max_offset_rounds;
                continue;
            }
            if !clear {
                return Ok(Some(MoveError::ArcObstructed { phase }));
            }
            if !holds {
                return Ok(Some(if last {
                    MoveError::Unreachable
                } else {
                    MoveError::ArcSlips {
                        phase,
                        residual: result.residuals[..checked].iter().map(|r| r.max()).fold(0.0, f64::max),
                    }
                }));
            }
            st.q = result.q;
            if last {
                return Ok(None);
            }
            // Eq. (4.30): push the path off the obstacle where the moving chain is close.
            match self.closest_obstacle(&st.q, &path.moving)? {
                Some((d, n)) if d < s.arc.safety_distance && rounds < s.arc.max_offset_rounds => {
                    let here = path.arcs[0].point(phase) + st.shift;
                    last_offset = offset_point(here, d, n, s.arc.safety_distance) - here;
                    st.shift += last_offset;
                    st.offsets += 1;
                    rounds += 1;
                }
                Some((d, _)) => {
                    st.min_clearance = st.min_clearance.min(d);
                    return Ok(None);
                }
                None => return Ok(None),
            }
        }
    }

    /// Places `makes` on their surfaces as close to their targets as Csup allows: their
    /// heights hard, their x, y soft; then the reached places (kept inside the surface) as
    /// hard targets. `None` when even that fails.
    fn relocate(
        &mut self,
        csup: &[HeldContact],
        makes: &[HeldContact],
        pelvis: &Vector2<f64>,
        com_polygon: &ComPolygon,
        final_supports: &[HeldContact],
        seed: &DVector<f64>,
    ) -> Result<Option<(Vec<HeldContact>, mcplan_ik::IkResult)>, MoveError> {
        let robot = self.ctx.robot;
        let model = &robot.model;
        let s = *self.settings;
        let touching = contact_bodies(model, robot, final_supports);
        let mut tasks: Vec<Task> = csup.iter().map(|c| c.task(robot)).collect();
        // Aim under the chain's supported mass: the most stable place (thesis §4.2.3, eq. 4.25)
        // and the one that leaves the most room for the moves still to come.
        let kin = forward_kinematics(model, &mut self.ws.data, seed)?;
        let masses: Vec<Vec3> = makes.iter().map(|m| supported_mass(robot, &kin, m.contact)).collect();
        for (m, mass) in makes.iter().zip(masses) {
            let frame = robot.contact(m.contact).frame;
            let height = m.frame_target(robot).z;
            let xy = m.surface.clamp_xy(
                [mass.x, mass.y],
                crate::retarget::EDGE_MARGIN + robot.contact(m.contact).radius,
            );
            let target = Vec3::new(xy[0], xy[1], height);
            tasks.push(Task::hard(TaskKind::FramePosition {
                frame,
                target,
                axes: Axes([false, false, true]),
            }));
            tasks.push(Task::soft(
                TaskKind::FramePosition {
                    frame,
                    target,
                    axes: Axes::XY,
                },
                s.path_weight,
            ));
        }
        tasks.push(pelvis_task(*pelvis, s.pelvis_weight));
        let problem = self.problem(tasks, Some(com_polygon.clone()), &touching, s.free_clearance, seed);
        let result = self.solve(&problem, seed)?;
        let kin = forward_kinematics(model, &mut self.ws.data, &result.q)?;
        let reached: Vec<Vec3> = makes
            .iter()
            .map(|m| touch_point(robot, &kin, m.contact, &m.surface))
            .collect();
        let margin = crate::retarget::EDGE_MARGIN;
        let relocated: Vec<HeldContact> = makes
            .iter()
            .zip(&reached)
            .map(|(m, p)| {
                // The touch point inside the edge margin; a sphere may overhang the edge.
                let xy = m.surface.clamp_xy([p.x, p.y], margin);
                HeldContact {
                    point: Vec3::new(xy[0], xy[1], m.surface.height),
                    ..m.clone()
                }
            })
            .collect();
        // Where they landed, with the supports and heights held, is the answer when it is on
        // the surface; otherwise clamp onto it and solve again.
        let on_surface = relocated.iter().zip(&reached).all(|(r, p)| (p - r.point).norm() < 1e-4);
        let heights = result.residuals[csup.len()..csup.len() + 2 * makes.len()]
            .iter()
            .step_by(2)
            .all(|r| r.max() <= s.hold_tolerance);
        if on_surface && heights && held(&result.residuals[..csup.len()], s.hold_tolerance) {
            return Ok(Some((relocated, result)));
        }
        let mut tasks: Vec<Task> = csup.iter().chain(&relocated).map(|c| c.task(robot)).collect();
        let checked = tasks.len();
        tasks.push(pelvis_task(*pelvis, s.pelvis_weight));
        let problem = self.problem(tasks, Some(com_polygon.clone()), &touching, s.free_clearance, &result.q);
        let result2 = self.solve(&problem, &result.q)?;
        Ok(held(&result2.residuals[..checked], s.hold_tolerance).then_some((relocated, result2)))
    }

    /// Reach-to-support mode at touchdown (thesis §4.2.3, eqs. 4.26-4.27): the chain's
    /// supported mass (shoulder or hip) is pulled, softly, to within the contact angle φ of
    /// the vertical above the contact it lands on, so the new contact can take the load
    /// without sliding. Of a chain landing two contacts at once (a flat forearm) the one
    /// nearer the supported mass decides: the link up to it is the one that carries it.
    fn reach_to_support(&mut self, makes: &[HeldContact], q: &DVector<f64>) -> Vec<Task> {
        let robot = self.ctx.robot;
        let Ok(kin) = forward_kinematics(&robot.model, &mut self.ws.data, q) else {
            return Vec::new();
        };
        let tan_phi = self.settings.reach_angle_deg.to_radians().tan();
        let mut tasks = Vec::new();
        for chain in &robot.chains {
            let mass = kin.world_from_frame(chain.supported_mass_frame).translation.vector;
            let Some(m) = makes
                .iter()
                .filter(|m| chain.contacts.contains(&m.contact))
                .min_by(|a, b| (a.point - mass).norm().total_cmp(&(b.point - mass).norm()))
            else {
                continue;
            };
            let n = m.surface.normal();
            let r = mass - m.point;
            let height = r.dot(&n);
            let lateral = r - n * height;
            let allowed = height.max(0.0) * tan_phi;
            if lateral.norm() <= allowed {
                continue;
            }
            let target = m.point + n * height + lateral * (allowed / lateral.norm());
            tasks.push(Task::soft(
                TaskKind::FramePosition {
                    frame: chain.supported_mass_frame,
                    target,
                    axes: Axes::XY,
                },
                self.settings.path_weight,
            ));
        }
        tasks
    }
}
