//! The first step of a move: the transition posture (thesis eq. 4.28). Every current contact
//! is held (a foot about to lift pivots on its toe), and the pelvis moves until the CoM is in
//! the ellipse fitted to the remaining support Csup and `centring_margin` inside its polygon;
//! where that pull is blocked, the CoM row itself is raised before the contacts break.

use mcplan_ik::{ComPolygon, Task};
use mcplan_model::forward_kinematics;
use mcplan_model::math::Vec3;
use mcplan_stability::{SupportEllipse, SupportPolygon};
use nalgebra::{DVector, Vector2};

use super::{Group, MotionStage, MoveError, MoveFailure, base_xy, held, pelvis_task, posture_task, toe_of};
use crate::hold::{HeldContact, com_constraint, contact_bodies, support_polygon};

/// The transition posture of a move, and what the rest of the move keeps from it.
#[derive(Clone, Debug)]
pub(super) struct WeightShift {
    /// Csup: the current contacts less those the move breaks.
    pub csup: Vec<HeldContact>,
    /// Csup's support polygon.
    pub polygon: SupportPolygon,
    /// The ellipse fitted to it (eq. 4.28).
    pub ellipse: Option<SupportEllipse>,
    /// The contacts held at the transition posture: the current ones, a breaking foot by its toe.
    pub holds: Vec<HeldContact>,
    /// The toes a breaking foot pivots on (they support from the posture the move starts at).
    pub pivots: Vec<HeldContact>,
    /// The transition posture.
    pub q: DVector<f64>,
    /// Its CoM (x, y).
    pub com: Vector2<f64>,
    /// The pelvis target the loop ended with (x, y).
    pub pelvis: Vector2<f64>,
    /// The CoM's margin in the polygon where the pelvis loop stopped (before any raise).
    pub reached: f64,
    /// The CoM row was raised to reach the margin.
    pub raised: bool,
    /// The CoM constraint along the arc: the margin the loop reached, within its bounds
    /// (`com_margin`'s until the margin is judged).
    pub arc_com_polygon: ComPolygon,
}

impl WeightShift {
    /// The CoM's margin in Csup's polygon at the transition posture (m).
    pub fn com_margin(&self) -> f64 {
        self.polygon.signed_margin(&self.com)
    }
}

impl MotionStage<'_, '_, '_> {
    /// The transition posture of `group`'s move from `q_start` holding `current`, its CoM row
    /// raised to `raise_to` where the pelvis loop stops short of `centring_margin`. Fails when
    /// the contacts cannot be held or the CoM stays within `com_margin` of Csup's edge: on
    /// success the CoM is at least `com_margin` (less the IK's 0.1 mm constraint tolerance)
    /// inside Csup's polygon.
    pub(super) fn weight_shift(
        &mut self,
        q_start: &DVector<f64>,
        current: &[HeldContact],
        group: &Group,
        raise_to: f64,
    ) -> Result<WeightShift, MoveFailure> {
        let mut shift = self.transition_posture(q_start, current, group, raise_to)?;
        let s = *self.settings;
        let com_margin = shift.com_margin();
        // The IK meets the CoM row to its constraint tolerance (1e-4 m).
        if com_margin < s.com_margin - 1e-4 {
            return Err(MoveFailure {
                reason: MoveError::ComNearEdge { margin: com_margin },
                raised: shift.raised,
            });
        }
        // The arc keeps the margin the pelvis loop reached, not the raised one: held 19 mm in,
        // the right leg's arc at 0.31 m found no collision-free path and the replanning cost
        // 3 s, for the same simulated climbs at all three heights.
        let arc_margin = (shift.reached - 1e-3).clamp(s.com_margin, s.arc_com_margin.max(s.com_margin));
        if let Some(p) = com_constraint(&shift.polygon, arc_margin) {
            shift.arc_com_polygon = p;
        }
        Ok(shift)
    }

    /// The posture of [`MotionStage::weight_shift`] before its margin is judged.
    fn transition_posture(
        &mut self,
        q_start: &DVector<f64>,
        current: &[HeldContact],
        group: &Group,
        raise_to: f64,
    ) -> Result<WeightShift, MoveError> {
        let robot = self.ctx.robot;
        let model = &robot.model;
        let s = *self.settings;
        let csup: Vec<HeldContact> = current
            .iter()
            .filter(|c| !group.breaks.iter().any(|b| b.same_as(c)))
            .cloned()
            .collect();
        let polygon = support_polygon(robot, &csup);
        if polygon.is_degenerate() {
            return Err(MoveError::NoSupportArea);
        }
        let com_polygon = com_constraint(&polygon, s.com_margin).ok_or(MoveError::NarrowSupport)?;
        // A support with an area always has an ellipse; should the least-squares fit fail
        // numerically (a near-degenerate conic), the inscribed one stands in.
        let ellipse = SupportEllipse::fit(&polygon, s.ellipse_fit).or_else(|| SupportEllipse::inscribed(&polygon));
        let (holds, pivots) = self.pivoting_holds(q_start, current, group)?;
        let mut shift = WeightShift {
            csup,
            polygon,
            ellipse,
            holds,
            pivots,
            q: q_start.clone(),
            com: self.com(q_start)?,
            pelvis: base_xy(model, q_start),
            reached: 0.0,
            raised: false,
            arc_com_polygon: com_polygon.clone(),
        };
        self.centre_com(&mut shift, q_start, &com_polygon)?;
        shift.reached = shift.com_margin();
        if shift.reached < s.centring_margin && raise_to > s.centring_margin {
            self.raise_com(&mut shift, q_start, raise_to)?;
        }
        Ok(shift)
    }

    /// The contacts held while the weight shifts: a foot about to break contact pivots on its
    /// toe (reach-to-support when breaking, §4.3.3), held there, its heel free to lift while the
    /// weight moves off it. Returns the holds and the toes.
    fn pivoting_holds(
        &mut self,
        q_start: &DVector<f64>,
        current: &[HeldContact],
        group: &Group,
    ) -> Result<(Vec<HeldContact>, Vec<HeldContact>), MoveError> {
        let robot = self.ctx.robot;
        let kin = forward_kinematics(&robot.model, &mut self.ws.data, q_start)?;
        let mut pivots = Vec::new();
        let holds = current
            .iter()
            .map(|c| {
                let breaking = group.breaks.iter().any(|b| b.same_as(c));
                match toe_of(robot, c.contact) {
                    Some(toe) if breaking => {
                        let p = kin.world_from_frame(robot.contact(toe).frame).translation.vector;
                        let pivot = HeldContact {
                            contact: toe,
                            point: Vec3::new(p.x, p.y, c.surface.height),
                            ..c.clone()
                        };
                        pivots.push(pivot.clone());
                        pivot
                    }
                    _ => c.clone(),
                }
            })
            .collect();
        Ok((holds, pivots))
    }

    /// The weight shift's tasks: the contacts held, the pelvis towards `pelvis`, the posture.
    fn shift_tasks(&self, holds: &[HeldContact], pelvis: Vector2<f64>, q_start: &DVector<f64>) -> Vec<Task> {
        let robot = self.ctx.robot;
        let s = self.settings;
        let mut tasks: Vec<Task> = holds.iter().map(|c| c.task(robot)).collect();
        tasks.push(pelvis_task(pelvis, s.pelvis_weight));
        tasks.push(posture_task(&robot.model, q_start, s.posture_weight));
        tasks
    }

    /// Eq. (4.28)'s pelvis loop: the pelvis x, y moved until the CoM is in the ellipse and
    /// `centring_margin` inside the polygon, or the iterations run out. Updates the posture,
    /// CoM and pelvis target of `shift`.
    fn centre_com(
        &mut self,
        shift: &mut WeightShift,
        q_start: &DVector<f64>,
        com_polygon: &ComPolygon,
    ) -> Result<(), MoveError> {
        let s = *self.settings;
        let touching = contact_bodies(self.ctx.model(), self.ctx.robot, &shift.holds);
        let n = shift.holds.len();
        for _ in 0..s.pelvis_iterations.max(1) {
            let tasks = self.shift_tasks(&shift.holds, shift.pelvis, q_start);
            let problem = self.problem(tasks, Some(com_polygon.clone()), &touching, s.free_clearance, &shift.q);
            let result = self.solve(&problem, &shift.q)?;
            if !held(&result.residuals[..n], s.hold_tolerance) {
                let c = self.com(&result.q)?;
                return Err(MoveError::ShiftSlips {
                    com: [c.x, c.y],
                    margin: shift.polygon.signed_margin(&c),
                    residual: result.residuals[..n].iter().map(|r| r.max()).fold(0.0, f64::max),
                });
            }
            // An IK stopped short of its clearance rows can press a link into the obstacle:
            // the weight shift ends at the last posture that keeps clear.
            if !self.clear(&result.q, &touching)? {
                break;
            }
            shift.q = result.q;
            shift.com = self.com(&shift.q)?;
            let Some(e) = &shift.ellipse else { break };
            // Eq. (4.28) is met once d_CoM ≤ s; the pelvis keeps centring a CoM that is in
            // the ellipse but near the polygon's edge.
            if e.contains(&shift.com, 0.0) && shift.polygon.signed_margin(&shift.com) >= s.centring_margin {
                break;
            }
            // Move the pelvis target by half the CoM's offset from the ellipse's centre. Where
            // the constraints stop the CoM (the second foot's lift: the swing shank's clearance
            // and the CoM margin bind), the target runs ahead of the pelvis (to x = 1.45 m at
            // 0.275 m, the pelvis at 0.32 m) and pulls it forward through the arc as well. That
            // pull is load-bearing: anchoring the target to the solved pelvis ends the weight
            // shift 10 s earlier with the same 5 mm margin, and the simulated robot falls at
            // the lift (0.25 and 0.275 m, measured 2026-12-24).
            shift.pelvis += 0.5 * (e.center - shift.com);
        }
        Ok(())
    }

    /// Where the loop's pull is blocked (the second foot's lift: the target runs ahead while
    /// the swing shank's clearance stops the pelvis, the CoM 5 mm from the edge between the
    /// left knee and the right elbow), the CoM row itself is raised to `raise_to`, or halfway
    /// there: the IK then finds the sideways shift that the pull towards the ellipse's centre
    /// never asks for. Sets `shift.raised` when a raised posture is kept.
    fn raise_com(&mut self, shift: &mut WeightShift, q_start: &DVector<f64>, raise_to: f64) -> Result<(), MoveError> {
        let s = *self.settings;
        let touching = contact_bodies(self.ctx.model(), self.ctx.robot, &shift.holds);
        let n = shift.holds.len();
        let tasks = self.shift_tasks(&shift.holds, shift.pelvis, q_start);
        for margin in [raise_to, 0.5 * (raise_to + shift.reached)] {
            let Some(raised) = com_constraint(&shift.polygon, margin) else {
                continue;
            };
            // Solved again from its answer when it stops short of the holds (the pivoting
            // toe 1.3 mm off at 0.275 m) or of its clearance rows.
            let mut seed = shift.q.clone();
            for _ in 0..3 {
                let problem = self.problem(tasks.clone(), Some(raised.clone()), &touching, s.free_clearance, &seed);
                let result = self.solve(&problem, &seed)?;
                if held(&result.residuals[..n], s.hold_tolerance) && self.clear(&result.q, &touching)? {
                    shift.q = result.q;
                    shift.com = self.com(&shift.q)?;
                    shift.raised = true;
                    return Ok(());
                }
                seed = result.q;
            }
        }
        Ok(())
    }
}
