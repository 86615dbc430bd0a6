//! Transitions and collision-free motion between stable key-frames (thesis §4.3.3–4.4), and
//! the velocity-limited trajectory through the result (§4.5).
//!
//! Between consecutive stable key-frames the contacts that change are grouped by kinematic
//! chain (a forearm lands elbow and hand together; a leg lifts the foot as the knee lands)
//! and moved one chain at a time, in the order whose remaining support Csup holds the CoM
//! best. Each move is:
//!
//! 1. a **transition posture**: every current contact held, the pelvis moved (soft task,
//!    eq. 4.28) until the CoM lies in the ellipse fitted to Csup's support polygon and is
//!    `centring_margin` inside the polygon (or the iterations run out);
//! 2. an **arc** (eq. 4.29) for each contact the chain makes (or, for a chain that only breaks
//!    contact, for the contact it lifts), sampled at ≥ 5 control points and solved by IK with
//!    Csup held, the CoM kept in Csup's polygon and the pelvis target kept; where the moving
//!    chain comes closer to an obstacle than `p_safe`, the control point is pushed along the
//!    surface normal (eq. 4.30) and solved again;
//! 3. the last control point puts the new contacts on their surface.
//!
//! Segments in which a joint would move more than `max_joint_step` are split, the inserted
//! postures projected by IK onto the contacts both ends hold, so that the joint-space
//! interpolation of the trajectory keeps the contacts in place. The trajectory is then the
//! rest-to-rest cubic through every posture at ≤ `v_max` (mcplan-trajectory).

use mcplan_geometry::{ShapeRef, proximity};
use mcplan_ik::{Axes, ComPolygon, IkBudget, IkConstraints, IkProblem, IkSettings, Task, TaskKind};
use mcplan_model::configuration::{base_pose, set_base_pose};
use mcplan_model::math::Vec3;
use mcplan_model::{BodyId, JointId, Model, forward_kinematics};
use mcplan_robot::{ModelConfiguration, Robot};
use mcplan_stability::{EllipseFit, PhaseLimits, contact_stability};
use mcplan_trajectory::{
    BasePlacement, Motion, NamedConfiguration, SupportInterval, Trajectory, TrajectorySettings, WaypointKind,
    WaypointLabel,
};
use nalgebra::{DVector, UnitQuaternion, Vector2};
use serde::{Deserialize, Serialize};

mod arcs;
mod rolling;
mod shift;

use self::arcs::MoveArcs;
use self::shift::WeightShift;
use crate::arc::ArcSettings;
use crate::context::{PlanningContext, SelfPairClass, Workspace};
use crate::hold::{
    HeldContact, SELF_CLEARANCE, clearance_rows, com_constraint, contact_bodies, self_clearance_rows, support_polygon,
    touch_point,
};
use crate::keyframe::{KeyFrame, KeyFrames, supported_mass};
use crate::{PlanError, Timed, ValidationSettings};

/// Parameters of the transition, motion and trajectory stages (defaults: the thesis's where
/// it gives them).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionSettings {
    /// Contact angle φ of a contact being made or broken (deg, eq. 4.27): a made contact
    /// touches down in reach-to-support mode, θ ≤ φ.
    pub reach_angle_deg: f64,
    /// The arc primitive.
    pub arc: ArcSettings,
    /// The ellipse of eq. (4.28) fitted to Csup's support polygon: the thesis's least-squares
    /// fit to the hull (default) or the inscribed one (see `mcplan_stability::EllipseFit`).
    pub ellipse_fit: EllipseFit,
    /// The CoM is kept this far inside the support polygon of the held contacts (m).
    pub com_margin: f64,
    /// Once the CoM is in the ellipse, the pelvis keeps centring it while it is closer than
    /// this to the polygon's edge (m): the least-squares ellipse crosses the polygon's edges,
    /// and where the second foot lifts on the thesis climb, stopping at the ellipse
    /// left the CoM by the left knee's corner of the polygon and the simulated robot fell.
    pub centring_margin: f64,
    /// Where the pelvis loop stops short of `centring_margin` (its pull towards the
    /// ellipse's centre blocked), the CoM row itself is raised to this margin, or halfway
    /// to it, before the contacts break (m; at most `centring_margin` turns it off): the
    /// raise finds the sideways shift the loop's pull never asks for. What it buys in
    /// simulation: BENCHMARKS.md, "Design findings per crate".
    pub break_margin: f64,
    /// Along a move's arc the CoM keeps the margin it reached at the transition posture, up
    /// to this (m): the moving limb's weight would otherwise drag it to `com_margin` from
    /// the edge, where a simulated robot tips at the first tracking error.
    pub arc_com_margin: f64,
    /// Weight of the soft pelvis task (eq. 4.28).
    pub pelvis_weight: f64,
    /// Weight of the soft posture task (towards the next key-frame along a move).
    pub posture_weight: f64,
    /// Weight of the soft task putting the moving link on its arc.
    pub path_weight: f64,
    /// Distance the IK keeps links not in contact from the obstacles and the ground (m): the
    /// joint-space interpolation between postures cuts corners by a few millimetres.
    pub free_clearance: f64,
    /// Largest joint move (rad) between consecutive postures of the trajectory.
    pub max_joint_step: f64,
    /// Pelvis updates of eq. (4.28) per transition posture.
    pub pelvis_iterations: usize,
    /// Each IK solve: its hard-task tolerance (m, rad) and iteration limit (a control point
    /// that needs more is split in two: shorter steps converge in fewer).
    pub ik: IkBudget,
    /// A posture holds its contacts when every contact task is within this (m, rad); the
    /// validation allows 5 mm of slip.
    pub hold_tolerance: f64,
    /// Point supports roll over their surfaces as their links tilt instead of turning about
    /// a fixed centre, which slides them (see `motion/rolling.rs`). On by default: a knee or
    /// an elbow turning in place slides 3–4 cm on the thesis climb, which the validation's
    /// slip check refuses and a simulated knee does not do (it rolls forward 2–3.5 cm while
    /// the second foot pivots on its toe, and the robot rocks off a forearm). Costs one IK
    /// solve per posture; the simulated comparison is in BENCHMARKS.md.
    pub rolling_supports: bool,
    /// With `rolling_supports`, a point support alone on its link (a knee) does not turn
    /// about the surface's normal either: a knee is the shank lying along the box, a line
    /// contact that turns only by sliding its length over it. Off by default: held, the
    /// last knee lands better but the forearms rock more at the second foot's lift
    /// (BENCHMARKS.md, "Design findings per crate").
    pub hold_spin: bool,
    /// Timing of the trajectory (v_max = 0.05 rad/s).
    pub trajectory: TrajectorySettings,
}

impl Default for MotionSettings {
    fn default() -> Self {
        Self {
            reach_angle_deg: 25.0,
            arc: ArcSettings::default(),
            ellipse_fit: EllipseFit::LeastSquares,
            com_margin: 0.005,
            centring_margin: 0.01,
            break_margin: 0.02,
            arc_com_margin: 0.03,
            pelvis_weight: 1.0,
            posture_weight: 0.05,
            path_weight: 10.0,
            free_clearance: 0.005,
            max_joint_step: 0.05,
            pelvis_iterations: 12,
            // 100, not the IK's default 200: about 12 % of the thesis climb's solves circle
            // (the trust region takes every step; BENCHMARKS.md) until the limit, and took
            // 84 % of its iterations. Their answer at 100 holds as well: the three shipped
            // scenes validate and simulate to success (BENCHMARKS.md, "whole thesis plan").
            ik: IkBudget {
                tolerance: 1e-5,
                max_iterations: 100,
            },
            hold_tolerance: 1e-3,
            rolling_supports: true,
            hold_spin: false,
            trajectory: TrajectorySettings::default(),
        }
    }
}

/// The ellipse fitted to a support polygon, as written to `transitions.json`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EllipseRecord {
    /// Centre (world x, y).
    pub center: [f64; 2],
    /// Semi-axes (m), major first.
    pub semi_axes: [f64; 2],
    /// Angle of the major axis from world x (rad).
    pub angle: f64,
    /// String length `s` (sum of the focal distances of any point on it, eq. 4.28).
    pub string_length: f64,
}

/// One chain's contact change (a step of a transition).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContactMove {
    /// The kinematic chain that moves (or the contact, for contacts on no chain).
    pub chain: String,
    /// Contacts broken.
    pub breaks: Vec<String>,
    /// Contacts made.
    pub makes: Vec<String>,
    /// The contacts made were out of reach at their targets and landed as near as the
    /// supports allow; a later move of the chain slides them to the targets.
    pub relocated: bool,
    /// Csup: the contacts holding the robot during the move.
    pub supports: Vec<String>,
    /// The ellipse fitted to Csup's support polygon (`None` only if no fit succeeded).
    pub ellipse: Option<EllipseRecord>,
    /// CoM's focal distance sum `d_CoM` at the transition posture (eq. 4.28; ≤ `s` inside).
    pub com_focal_sum: Option<f64>,
    /// CoM margin in Csup's support polygon at the transition posture (m).
    pub com_margin: f64,
    /// Pelvis x, y chosen by eq. (4.28).
    pub pelvis_target: [f64; 2],
    /// Arc control points solved.
    pub control_points: usize,
    /// Control points pushed off the obstacle by eq. (4.30).
    pub offsets: usize,
    /// Closest approach of the moving chain to an obstacle over the intermediate control
    /// points (m; infinite if none is near).
    pub min_clearance: f64,
    /// Contact angle θ (deg) of each made contact at touchdown (reach-to-support: ≤ φ).
    pub touchdown_angle_deg: Vec<f64>,
    /// The CoM reached the ellipse at the transition posture (`d_CoM ≤ s`); when not, the
    /// pelvis task stopped at the polygon's margin.
    pub com_in_ellipse: bool,
    /// Start and end (world, m) of each arc, for the contacts made (or lifted).
    pub paths: Vec<[[f64; 3]; 2]>,
    /// Apex height of each arc (m, eq. 4.29).
    pub apex: Vec<f64>,
    /// Range of motion waypoints of this move (first, last).
    pub waypoints: [usize; 2],
    /// IK solves of this move, failed attempts of other orders included.
    pub ik_solves: usize,
}

/// The transition between two consecutive stable key-frames.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Transition {
    /// Index of the state it leaves.
    pub from: usize,
    /// Index of the state it reaches.
    pub to: usize,
    /// Its moves, in order.
    pub moves: Vec<ContactMove>,
}

/// The motion stage's output: the transitions (`transitions.json`) and the motion
/// (`motion.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionPlan {
    /// Settings used.
    pub settings: MotionSettings,
    /// One per pair of consecutive stable key-frames.
    pub transitions: Vec<Transition>,
    /// The motion through every posture.
    pub motion: Motion,
    /// IK solves spent.
    pub ik_solves: usize,
    /// IK iterations spent (over all solves).
    pub ik_iterations: usize,
}

/// A posture of the plan with what holds the robot there.
#[derive(Clone, Debug)]
struct Posture {
    q: DVector<f64>,
    label: WaypointLabel,
    supports: Vec<HeldContact>,
}

/// The transitions file (`transitions.json`). Files written before the format version were
/// the bare array of transitions; they read as version 1.0.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TransitionsFile {
    /// The format version.
    #[serde(default)]
    pub schema_version: TransitionsFormat,
    /// One per pair of consecutive stable key-frames.
    pub transitions: Vec<Transition>,
}

/// The format version of `transitions.json`.
pub type TransitionsFormat = mcplan_model::math::FormatVersion<1, 0>;

impl<'de> Deserialize<'de> for TransitionsFile {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        struct Versioned {
            #[serde(default)]
            schema_version: TransitionsFormat,
            transitions: Vec<Transition>,
        }
        let value = serde_json::Value::deserialize(d)?;
        let file = if value.is_array() {
            Versioned {
                schema_version: TransitionsFormat::CURRENT,
                transitions: serde_json::from_value(value).map_err(serde::de::Error::custom)?,
            }
        } else {
            serde_json::from_value(value).map_err(serde::de::Error::custom)?
        };
        Ok(Self {
            schema_version: file.schema_version,
            transitions: file.transitions,
        })
    }
}

/// The motion stage's IK settings: supports that cannot be held reject the posture (and split
/// the control point), so the IK need not re-solve with them demoted.
fn ik_settings() -> IkSettings {
    IkSettings {
        demote_unmet_hard: false,
        ..IkSettings::default()
    }
}

/// Transitions, motion and trajectory through the stable key-frames of `keyframes`, and the
/// wall time of each move (ms, in the order of the transitions' moves). Its postures keep
/// within half of what the validation's `tolerances` allow.
pub fn plan_motion(
    ctx: &PlanningContext<'_>,
    ws: &mut Workspace,
    keyframes: &KeyFrames,
    settings: &MotionSettings,
    tolerances: &ValidationSettings,
) -> Result<Timed<MotionPlan>, PlanError> {
    settings.validate()?;
    tolerances.validate()?;
    let mut stage = MotionStage {
        ctx,
        ws,
        settings,
        tolerances,
        ik: ik_settings(),
        ik_solves: 0,
        ik_iterations: 0,
        move_times_ms: Vec::new(),
    };
    let plan = stage.plan(keyframes)?;
    Ok(Timed {
        value: plan,
        times_ms: stage.move_times_ms,
    })
}

/// The motion stage of one call: its context, workspace and settings, and what it has spent.
pub(crate) struct MotionStage<'c, 'a, 'w> {
    ctx: &'c PlanningContext<'a>,
    ws: &'w mut Workspace,
    settings: &'c MotionSettings,
    tolerances: &'c ValidationSettings,
    ik: IkSettings,
    ik_solves: usize,
    ik_iterations: usize,
    move_times_ms: Vec<f64>,
}

/// Why one chain's move could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MoveError {
    /// Without the contacts it breaks, the chain's support Csup spans no area.
    #[error("the remaining contacts have no support area")]
    NoSupportArea,
    /// Csup's polygon shrunk by the CoM margin is empty.
    #[error("the remaining support is narrower than the CoM margin")]
    NarrowSupport,
    /// The weight shift's IK cannot hold the current contacts.
    #[error(
        "the contacts cannot be held while shifting the weight (CoM {:.3}, {:.3}, margin {margin:.3}, residual {residual:.1e})",
        com[0],
        com[1]
    )]
    ShiftSlips {
        /// Where the CoM went (x, y).
        com: [f64; 2],
        /// Its margin in Csup's polygon (m).
        margin: f64,
        /// The worst contact residual (m, rad).
        residual: f64,
    },
    /// The transition posture leaves the CoM closer than the CoM margin to Csup's edge.
    #[error("the CoM stays {margin:.3} m from the remaining support's edge")]
    ComNearEdge {
        /// The margin reached (m).
        margin: f64,
    },
    /// A link presses into an obstacle at a control point that cannot be split further.
    #[error("a link cannot be kept out of the obstacles along the arc (phase {phase:.2})")]
    ArcObstructed {
        /// The arc's phase (0 to 1).
        phase: f64,
    },
    /// Csup slips at a control point that cannot be split further.
    #[error("the supports cannot be held along the arc (phase {phase:.2}, residual {residual:.1e})")]
    ArcSlips {
        /// The arc's phase (0 to 1).
        phase: f64,
        /// The worst support residual (m, rad).
        residual: f64,
    },
    /// The new contacts cannot be made with Csup held, even relocated.
    #[error("the new contacts cannot be reached with the others held")]
    Unreachable,
    /// The robot model refused a posture.
    #[error(transparent)]
    Model(#[from] mcplan_model::ModelError),
    /// A distance query failed.
    #[error(transparent)]
    Geometry(#[from] mcplan_geometry::GeometryError),
    /// The IK refused a problem.
    #[error("IK: {0}")]
    Ik(#[from] mcplan_ik::IkError),
}

/// Why no move could be made between two key-frames.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TransitionError {
    /// Each chain that could move, and why it could not.
    #[error("{}", .0.iter().map(|(chain, e)| format!("{chain}: {e}")).collect::<Vec<_>>().join("; "))]
    NoMove(Vec<(String, MoveError)>),
    /// Relocated contacts keep adding moves.
    #[error("the contact changes do not converge (contacts keep landing short of their targets)")]
    NotConverging,
    /// The transition itself failed (a posture the model refused).
    #[error(transparent)]
    Move(#[from] MoveError),
}

/// A move that failed, and whether its transition posture had its CoM row raised (a raised
/// move is planned again lower: its arc, not its margin, may be what failed).
#[derive(Debug)]
pub(crate) struct MoveFailure {
    reason: MoveError,
    raised: bool,
}

impl From<MoveError> for MoveFailure {
    fn from(reason: MoveError) -> Self {
        Self { reason, raised: false }
    }
}

/// A move that was made: its postures, its record, and the toes that pivot from the posture
/// it starts at.
struct PlannedMove {
    postures: Vec<Posture>,
    record: ContactMove,
    pivots: Vec<HeldContact>,
}

impl MotionStage<'_, '_, '_> {
    /// Transitions, motion and trajectory through the stable key-frames of `keyframes`.
    fn plan(&mut self, keyframes: &KeyFrames) -> Result<MotionPlan, PlanError> {
        let (robot, scene) = (self.ctx.robot, self.ctx.scene);
        let model = &robot.model;
        let stable: Vec<&KeyFrame> = keyframes.stable().collect();
        let Some(first) = stable.first() else {
            return Err(PlanError::Unstable("no stable key-frame to start from".into()));
        };
        let held = |k: &KeyFrame| -> Result<Vec<HeldContact>, PlanError> {
            k.contacts
                .iter()
                .map(|c| HeldContact::from_keyframe(robot, scene, c))
                .collect()
        };
        let config = |k: &KeyFrame| {
            k.configuration.to_q(model).map_err(|source| PlanError::Model {
                context: format!("key-frame {}: ", k.index),
                source,
            })
        };
        let mut postures = vec![Posture {
            q: config(first)?,
            label: WaypointLabel {
                kind: WaypointKind::KeyFrame,
                state: first.index,
            },
            supports: held(first)?,
        }];
        let mut transitions = Vec::new();
        for pair in stable.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let (target, q_b) = (held(b)?, config(b)?);
            let moves = self
                .transition(&mut postures, b.index, &target, &q_b)
                .map_err(|source| PlanError::Transition {
                    from: a.index,
                    to: b.index,
                    source,
                })?;
            postures.push(Posture {
                q: q_b,
                label: WaypointLabel {
                    kind: WaypointKind::KeyFrame,
                    state: b.index,
                },
                supports: target,
            });
            transitions.push(Transition {
                from: a.index,
                to: b.index,
                moves,
            });
        }
        let (mut postures, map) = self.densify(postures)?;
        if self.settings.rolling_supports {
            self.roll_supports(&mut postures)?;
        }
        for m in transitions.iter_mut().flat_map(|t| t.moves.iter_mut()) {
            m.waypoints = [map[m.waypoints[0]], map[m.waypoints[1]]];
        }
        let motion = self.motion(&postures)?;
        Ok(MotionPlan {
            settings: *self.settings,
            transitions,
            motion,
            ik_solves: self.ik_solves,
            ik_iterations: self.ik_iterations,
        })
    }

    /// Moves from the last posture's contacts to `target`, one chain at a time.
    fn transition(
        &mut self,
        postures: &mut Vec<Posture>,
        state: usize,
        target: &[HeldContact],
        q_target: &DVector<f64>,
    ) -> Result<Vec<ContactMove>, TransitionError> {
        let mut moves: Vec<ContactMove> = Vec::new();
        let mut budget = 0;
        loop {
            let current = postures.last().map(|p| p.supports.clone()).unwrap_or_default();
            let groups = self.changes(&current, target);
            if groups.is_empty() {
                return Ok(moves);
            }
            // Relocated contacts add moves; a transition that keeps relocating makes no progress.
            budget += 1;
            if budget > 2 * groups.len() + 4 {
                return Err(TransitionError::NotConverging);
            }
            // Try the chains in the order whose Csup holds the current CoM best.
            let q = postures.last().map(|p| p.q.clone()).unwrap_or_default();
            let com = self.com(&q)?;
            let mut scored: Vec<(f64, Group)> = groups
                .into_iter()
                .map(|g| {
                    let csup: Vec<HeldContact> = current
                        .iter()
                        .filter(|c| !g.breaks.iter().any(|b| b.same_as(c)))
                        .cloned()
                        .collect();
                    let polygon = support_polygon(self.ctx.robot, &csup);
                    let score = if polygon.is_degenerate() {
                        f64::NEG_INFINITY
                    } else {
                        polygon.signed_margin(&com)
                    };
                    // A chain that just landed short waits for the others.
                    let just_moved = moves.last().is_some_and(|m| m.chain == g.chain);
                    (if just_moved { score - 1e3 } else { score }, g)
                })
                .collect();
            scored.sort_by(|a, b| b.0.total_cmp(&a.0));
            let mut reasons = Vec::new();
            let mut done = None;
            let (started, solves_before) = (std::time::Instant::now(), self.ik_solves);
            for (_, group) in &scored {
                // From a posture with its CoM raised to `break_margin` the arc may not hold
                // its supports (the right leg at 0.31 m): planned again raised halfway to
                // `centring_margin`, then not at all.
                let s = *self.settings;
                let mut result = self.plan_move(&q, &current, group, state, q_target, s.break_margin);
                for lower in [0.5 * (s.break_margin + s.centring_margin), 0.0] {
                    match &result {
                        Err(f) if f.raised => {}
                        _ => break,
                    }
                    result = self.plan_move(&q, &current, group, state, q_target, lower);
                }
                match result {
                    Ok(result) => {
                        done = Some(result);
                        break;
                    }
                    Err(f) => reasons.push((group.chain.clone(), f.reason)),
                }
            }
            let Some(PlannedMove {
                postures: new_postures,
                mut record,
                pivots,
            }) = done
            else {
                return Err(TransitionError::NoMove(reasons));
            };
            // A pivoting toe supports from the posture the move starts at.
            if let Some(last) = postures.last_mut() {
                last.supports.extend(pivots);
            }
            let first = postures.len();
            postures.extend(new_postures);
            record.waypoints = [first, postures.len() - 1];
            record.ik_solves = self.ik_solves - solves_before;
            self.move_times_ms.push(started.elapsed().as_secs_f64() * 1e3);
            moves.push(record);
        }
    }

    /// The contact changes from `current` to `target`, grouped by chain.
    fn changes(&self, current: &[HeldContact], target: &[HeldContact]) -> Vec<Group> {
        let robot = self.ctx.robot;
        let chain_name = |c: &HeldContact| {
            robot
                .chain_of(c.contact)
                .map(|ch| ch.name.clone())
                .unwrap_or_else(|| robot.contact(c.contact).name.clone())
        };
        let mut groups: Vec<Group> = Vec::new();
        let mut entry = |name: String| -> usize {
            if let Some(i) = groups.iter().position(|g| g.chain == name) {
                i
            } else {
                groups.push(Group {
                    chain: name,
                    breaks: Vec::new(),
                    makes: Vec::new(),
                });
                groups.len() - 1
            }
        };
        let mut breaks = Vec::new();
        for c in current.iter().filter(|c| !target.iter().any(|t| t.same_as(c))) {
            breaks.push((entry(chain_name(c)), c.clone()));
        }
        let mut makes = Vec::new();
        for t in target.iter().filter(|t| !current.iter().any(|c| c.same_as(t))) {
            makes.push((entry(chain_name(t)), t.clone()));
        }
        for (i, c) in breaks {
            groups[i].breaks.push(c);
        }
        for (i, c) in makes {
            groups[i].makes.push(c);
        }
        groups
    }

    /// One chain's move: the transition posture (its CoM row raised to `raise_to` where the
    /// pelvis loop stops short of `centring_margin`), then the arcs to the new contacts.
    fn plan_move(
        &mut self,
        q_start: &DVector<f64>,
        current: &[HeldContact],
        group: &Group,
        state: usize,
        q_target: &DVector<f64>,
        raise_to: f64,
    ) -> Result<PlannedMove, MoveFailure> {
        let shift = self.weight_shift(q_start, current, group, raise_to)?;
        let arcs = self
            .arcs(&shift, group, state, q_target)
            .map_err(|reason| MoveFailure {
                reason,
                raised: shift.raised,
            })?;
        let record = self.move_record(&shift, group, &arcs).map_err(|reason| MoveFailure {
            reason,
            raised: shift.raised,
        })?;
        let mut postures = vec![Posture {
            q: shift.q.clone(),
            label: WaypointLabel {
                kind: WaypointKind::Transition,
                state,
            },
            supports: shift.holds.clone(),
        }];
        postures.extend(arcs.postures);
        Ok(PlannedMove {
            postures,
            record,
            pivots: shift.pivots,
        })
    }

    /// The record of a move (`transitions.json`), with the contact angle of each contact made
    /// at touchdown (reach-to-support: θ ≤ φ; thesis §4.2.3, eq. 4.27).
    fn move_record(&mut self, shift: &WeightShift, group: &Group, arcs: &MoveArcs) -> Result<ContactMove, MoveError> {
        let robot = self.ctx.robot;
        let kin = forward_kinematics(&robot.model, &mut self.ws.data, &arcs.q)?;
        let touchdown_angle_deg = arcs
            .makes
            .iter()
            .map(|m| {
                let point = touch_point(robot, &kin, m.contact, &m.surface);
                let mass = supported_mass(robot, &kin, m.contact);
                let limits = PhaseLimits::from_friction(m.surface.friction);
                contact_stability(&point, &mass, &m.surface.normal(), &limits)
                    .angle_rad
                    .to_degrees()
            })
            .collect();
        let name = |c: &HeldContact| robot.contact(c.contact).name.clone();
        let ellipse = shift.ellipse.as_ref();
        Ok(ContactMove {
            chain: group.chain.clone(),
            breaks: group.breaks.iter().map(name).collect(),
            makes: arcs.makes.iter().map(name).collect(),
            relocated: arcs.relocations > 0,
            supports: shift.csup.iter().map(name).collect(),
            ellipse: ellipse.map(|e| EllipseRecord {
                center: [e.center.x, e.center.y],
                semi_axes: e.semi_axes,
                angle: e.angle,
                string_length: e.string_length(),
            }),
            com_focal_sum: ellipse.map(|e| e.focal_distance_sum(&shift.com)),
            com_margin: shift.com_margin(),
            pelvis_target: [shift.pelvis.x, shift.pelvis.y],
            control_points: arcs.control_points,
            offsets: arcs.offsets,
            min_clearance: arcs.min_clearance,
            touchdown_angle_deg,
            com_in_ellipse: ellipse.is_some_and(|e| e.contains(&shift.com, 1e-9)),
            paths: arcs.arcs.iter().map(|a| [a.start.into(), a.end.into()]).collect(),
            apex: arcs.arcs.iter().map(|a| a.apex).collect(),
            waypoints: [0, 0],
            ik_solves: 0,
        })
    }

    /// Splits segments with large joint moves, projecting the inserted postures onto the
    /// contacts both ends hold.
    fn densify(&mut self, postures: Vec<Posture>) -> Result<(Vec<Posture>, Vec<usize>), PlanError> {
        let model = &self.ctx.robot.model;
        let mut out: Vec<Posture> = Vec::with_capacity(postures.len() * 2);
        // Where each given posture lands in the output.
        let mut map = Vec::with_capacity(postures.len());
        let mut iter = postures.into_iter();
        let Some(first) = iter.next() else {
            return Ok((out, map));
        };
        map.push(0);
        out.push(first);
        for next in iter {
            let prev = out
                .last()
                .cloned()
                .ok_or_else(|| PlanError::Invalid("empty plan".into()))?;
            let step = (model.base_nq()..model.nq())
                .map(|i| (next.q[i] - prev.q[i]).abs())
                .fold(0.0, f64::max);
            let pieces = (step / self.settings.max_joint_step).ceil() as usize;
            if pieces > 1 {
                let shared: Vec<HeldContact> = prev
                    .supports
                    .iter()
                    .filter(|c| next.supports.iter().any(|n| n.same_as(c)))
                    .cloned()
                    .collect();
                let touching = contact_bodies(model, self.ctx.robot, &shared);
                let polygon = support_polygon(self.ctx.robot, &shared);
                let com_polygon = com_constraint(&polygon, 0.5 * self.settings.com_margin);
                let mut q = prev.q.clone();
                for k in 1..pieces {
                    let reference = blend(model, &prev.q, &next.q, k as f64 / pieces as f64);
                    let mut tasks: Vec<Task> = shared.iter().map(|c| c.task(self.ctx.robot)).collect();
                    tasks.push(posture_task(model, &reference, 1.0));
                    tasks.push(Task::soft(
                        TaskKind::BasePosition {
                            target: base_pose(model, &reference).translation.vector,
                            axes: Axes::XYZ,
                        },
                        1.0,
                    ));
                    let problem = self.problem(
                        tasks,
                        com_polygon.clone(),
                        &touching,
                        self.settings.free_clearance,
                        &reference,
                    );
                    let result = self.solve(&problem, &reference)?;
                    q = if held(&result.residuals[..shared.len()], self.settings.hold_tolerance) {
                        result.q
                    } else {
                        // Keep the interpolated posture; validation reports any slip.
                        reference
                    };
                    out.push(Posture {
                        q: q.clone(),
                        label: WaypointLabel {
                            kind: WaypointKind::Interpolated,
                            state: next.label.state,
                        },
                        supports: shared.clone(),
                    });
                }
                let _ = q;
            }
            map.push(out.len());
            out.push(next);
        }
        Ok((out, map))
    }

    /// The motion artifact from the postures.
    fn motion(&self, postures: &[Posture]) -> Result<Motion, PlanError> {
        let robot = self.ctx.robot;
        let model = &robot.model;
        let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
        let waypoints: Vec<Vec<f64>> = postures
            .iter()
            .map(|p| p.q.as_slice()[model.base_nq()..].to_vec())
            .collect();
        let trajectory = Trajectory::through(names.clone(), waypoints, &self.settings.trajectory)?;
        let base: Vec<BasePlacement> = postures.iter().map(|p| base_placement(model, &p.q)).collect();
        // Support intervals: maximal runs of postures holding the same contact.
        let mut phases: Vec<SupportInterval> = Vec::new();
        let mut open: Vec<(HeldContact, usize)> = Vec::new();
        for (i, p) in postures.iter().enumerate() {
            let mut still = Vec::new();
            for (c, start) in open.drain(..) {
                if p.supports.iter().any(|s| s.same_as(&c)) {
                    still.push((c, start));
                } else {
                    phases.push(interval(robot, &c, trajectory.knots[start], trajectory.knots[i - 1]));
                }
            }
            for s in &p.supports {
                if !still.iter().any(|(c, _)| c.same_as(s)) {
                    still.push((s.clone(), i));
                }
            }
            open = still;
        }
        let end = trajectory.duration();
        for (c, start) in open {
            phases.push(interval(robot, &c, trajectory.knots[start], end));
        }
        phases.sort_by(|a, b| a.start.total_cmp(&b.start).then(a.contact.cmp(&b.contact)));
        let first = &postures[0].q;
        Ok(Motion {
            schema_version: Default::default(),
            robot: robot.profile.name.clone(),
            duration: end,
            initial_configuration: NamedConfiguration {
                base: base_placement(model, first),
                joints: names
                    .iter()
                    .enumerate()
                    .map(|(k, n)| (n.clone(), first[model.base_nq() + k]))
                    .collect(),
            },
            labels: postures.iter().map(|p| p.label).collect(),
            base,
            trajectory,
            contact_phases: phases,
        })
    }

    fn problem(
        &mut self,
        tasks: Vec<Task>,
        com_polygon: Option<ComPolygon>,
        touching: &[BodyId],
        margin: f64,
        seed: &DVector<f64>,
    ) -> IkProblem {
        // Self pairs that are apart at the seed and near enough to meet in one solve: the IK
        // keeps them apart (pairs the key-frames already overlap would make it infeasible).
        let mut self_rows = Vec::new();
        if let Ok(kin) = forward_kinematics(&self.ctx.robot.model, &mut self.ws.data, seed) {
            for &(a, b) in self.ctx.self_pairs(SelfPairClass::MirrorLimbs) {
                let (sa, sb) = (ShapeRef::Robot(a), ShapeRef::Robot(b));
                if let Ok(Some(p)) = proximity(&self.ctx.collisions, &kin, sa, sb, 0.1)
                    && p.distance > SELF_CLEARANCE
                {
                    self_rows.extend(self_clearance_rows(&[(a, b)], SELF_CLEARANCE));
                }
            }
        }
        // Obstacle rows of shapes near an obstacle at the seed: one solve moves a link a few
        // centimetres, so the others cannot reach it, and measuring them at every iteration
        // (against the ground slab no bounding sphere rejects) is most of the cost.
        let mut rows = clearance_rows(
            &self.ctx.collisions,
            touching,
            margin,
            -0.5 * self.tolerances.penetration,
        );
        if let Ok(kin) = forward_kinematics(&self.ctx.robot.model, &mut self.ws.data, seed) {
            rows.retain(|r| !matches!(proximity(&self.ctx.collisions, &kin, r.a, r.b, NEAR_OBSTACLE), Ok(None)));
        }
        let constraints = IkConstraints {
            com_polygon,
            // Links next to a contact may touch, to less than validation tolerates elsewhere.
            clearance: rows.into_iter().chain(self_rows).collect(),
            clearance_activation: 0.05,
            ..IkConstraints::default()
        };
        IkProblem::new(tasks, constraints, self.settings.ik)
    }

    fn solve(&mut self, problem: &IkProblem, seed: &DVector<f64>) -> Result<mcplan_ik::IkResult, MoveError> {
        self.ik_solves += 1;
        let result = self.ws.solve_ik(self.ctx, &self.ik, problem, seed)?;
        self.ik_iterations += result.iterations;
        Ok(result)
    }

    fn com(&mut self, q: &DVector<f64>) -> Result<Vector2<f64>, MoveError> {
        let kin = forward_kinematics(&self.ctx.robot.model, &mut self.ws.data, q)?;
        let c = kin.com();
        Ok(Vector2::new(c.x, c.y))
    }

    /// Top height of the highest obstacle near the path (0 when none is).
    fn obstacle_height_near(&self, a: &Vec3, b: &Vec3) -> f64 {
        let reach = 0.5 * (b - a).norm() + 0.1;
        self.ctx
            .scene
            .obstacles
            .iter()
            .filter(|o| o.footprint_contains_xy([a.x, a.y], reach) || o.footprint_contains_xy([b.x, b.y], reach))
            .map(|o| o.top_height() - self.ctx.scene.ground.height)
            .fold(0.0, f64::max)
    }

    /// The bodies of the moving chain: those carrying the leading contacts and every body
    /// below them in the tree (thesis §4.4: the knee and the foot below it).
    fn moving_bodies(&self, leading: &[HeldContact]) -> Vec<BodyId> {
        let model = &self.ctx.robot.model;
        let roots: Vec<BodyId> = leading
            .iter()
            .map(|c| model.frame(self.ctx.robot.contact(c.contact).frame).body)
            .collect();
        (0..model.bodies.len())
            .map(BodyId)
            .filter(|&b| {
                let mut cur = Some(b);
                while let Some(c) = cur {
                    if roots.contains(&c) {
                        return true;
                    }
                    cur = model.bodies[c.0].parent;
                }
                false
            })
            .collect()
    }

    /// Distance and normal (from the obstacle towards the robot) of the moving chain's
    /// closest approach to an obstacle, within 0.1 m.
    /// Whether `q` keeps every link out of the obstacles to half of what validation tolerates:
    /// the IK can stop at its iteration limit with a link pressed into the box. (Mirror chains
    /// are left to validation, which confirms a capsule overlap on the mesh hulls.)
    fn clear(&mut self, q: &DVector<f64>, touching: &[BodyId]) -> Result<bool, MoveError> {
        Ok(self.excess_penetration(q, touching)? <= 0.0)
    }

    /// The deepest penetration of an obstacle beyond what a posture may keep (half of what
    /// validation tolerates), over the robot's shapes (m; ≤ 0 when clear, infinite when too
    /// deep to measure).
    fn excess_penetration(&mut self, q: &DVector<f64>, touching: &[BodyId]) -> Result<f64, MoveError> {
        let kin = forward_kinematics(&self.ctx.robot.model, &mut self.ws.data, q)?;
        let shapes = self.ctx.collisions.robot_shapes();
        let worst = self
            .ctx
            .obstacle_distances(&kin, |_| true, self.ctx.obstacles(), 0.0)
            .map(|(s, _, p)| {
                let allowed = if touching.contains(&shapes[s.0].body) {
                    0.5 * self.tolerances.contact_penetration
                } else {
                    0.5 * self.tolerances.penetration
                };
                match p {
                    Ok(p) => -p.distance - allowed,
                    // Too deep for parry's EPA to measure (pairs not in closed form: meshes, boxes).
                    Err(_) => f64::INFINITY,
                }
            })
            .fold(f64::NEG_INFINITY, f64::max);
        Ok(worst)
    }

    fn closest_obstacle(&mut self, q: &DVector<f64>, moving: &[BodyId]) -> Result<Option<(f64, Vec3)>, MoveError> {
        let kin = forward_kinematics(&self.ctx.robot.model, &mut self.ws.data, q)?;
        let mut best: Option<(f64, Vec3)> = None;
        let nearby = self
            .ctx
            .obstacle_distances(&kin, |shape| moving.contains(&shape.body), self.ctx.obstacles(), 0.1);
        for (_, _, p) in nearby {
            let p = p?;
            if best.is_none_or(|(d, _)| p.distance < d) {
                best = Some((p.distance, -p.normal));
            }
        }
        Ok(best)
    }
}

/// Obstacle rows of an IK problem are kept for shapes this close to an obstacle at the seed (m).
const NEAR_OBSTACLE: f64 = 0.15;

/// Smallest phase step of an arc after splitting control points the IK cannot reach.
const MIN_PHASE_STEP: f64 = 1.0 / 64.0;

/// Solves re-aiming the reach-to-support task at a touchdown.
const REACH_ROUNDS: usize = 3;

/// A chain's contact changes.
#[derive(Clone, Debug)]
struct Group {
    chain: String,
    breaks: Vec<HeldContact>,
    makes: Vec<HeldContact>,
}

/// The toe of a surface contact: a radius-0 point contact on the same frame.
fn toe_of(robot: &Robot, contact: mcplan_robot::ContactId) -> Option<mcplan_robot::ContactId> {
    let cp = robot.contact(contact);
    if cp.kind == mcplan_robot::ContactKind::Point {
        return None;
    }
    let body = robot.model.frame(cp.frame).body;
    robot.profile.contacts.iter().find_map(|spec| {
        let id = robot.contact_id(&spec.name)?;
        let other = robot.contact(id);
        (id != contact
            && other.kind == mcplan_robot::ContactKind::Point
            && other.radius == 0.0
            && robot.model.frame(other.frame).body == body)
            .then_some(id)
    })
}

/// Every contact task within `tolerance` (m, rad).
fn held(residuals: &[mcplan_ik::TaskResidual], tolerance: f64) -> bool {
    residuals.iter().all(|r| r.max() <= tolerance)
}

fn pelvis_task(xy: Vector2<f64>, weight: f64) -> Task {
    Task::soft(
        TaskKind::BasePosition {
            target: Vec3::new(xy.x, xy.y, 0.0),
            axes: Axes::XY,
        },
        weight,
    )
}

fn posture_task(model: &Model, reference: &DVector<f64>, weight: f64) -> Task {
    let target = (0..model.joints.len())
        .map(|k| (JointId(k), reference[model.base_nq() + k]))
        .collect();
    Task::soft(TaskKind::Posture { target }, weight)
}

fn base_xy(model: &Model, q: &DVector<f64>) -> Vector2<f64> {
    let t = base_pose(model, q).translation.vector;
    Vector2::new(t.x, t.y)
}

fn base_placement(model: &Model, q: &DVector<f64>) -> BasePlacement {
    let pose = base_pose(model, q);
    let uq = UnitQuaternion::from_rotation_matrix(&pose.rotation);
    let t = pose.translation.vector;
    BasePlacement {
        position: [t.x, t.y, t.z],
        quaternion_xyzw: mcplan_model::math::quat_to_xyzw(&uq),
    }
}

/// `(1 − h)·a + h·b` for joints and base position, slerp for the base orientation.
fn blend(model: &Model, a: &DVector<f64>, b: &DVector<f64>, h: f64) -> DVector<f64> {
    let mut q = a + (b - a) * h;
    if model.is_floating() {
        let (pa, pb) = (base_pose(model, a), base_pose(model, b));
        let ra = UnitQuaternion::from_rotation_matrix(&pa.rotation);
        let rb = UnitQuaternion::from_rotation_matrix(&pb.rotation);
        let r = ra.try_slerp(&rb, h, 1e-9).unwrap_or(ra);
        let t = pa.translation.vector + (pb.translation.vector - pa.translation.vector) * h;
        set_base_pose(model, &mut q, &mcplan_model::math::iso_from_quat(t, &r));
    }
    q
}

fn interval(robot: &Robot, c: &HeldContact, start: f64, end: f64) -> SupportInterval {
    SupportInterval {
        contact: robot.contact(c.contact).name.clone(),
        surface: c.surface.name.clone(),
        start,
        end,
        position: [c.point.x, c.point.y, c.point.z],
    }
}

#[cfg(test)]
mod tests {
    //! The steps of a move alone, on the first move of the thesis climb (state 0 to 1: the
    //! left hand onto the box, both feet held): each checked for what it must leave true.

    use super::*;
    use crate::{ContactSequence, KeyFrameSettings, plan_keyframes, retarget};

    /// Runs `f` on a motion stage over the thesis climb's key-frames, with the first move's
    /// start posture, contacts, chain group and target key-frame.
    fn first_move<R>(f: impl FnOnce(&mut MotionStage, &DVector<f64>, &[HeldContact], &Group, &DVector<f64>) -> R) -> R {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
        let demo = ContactSequence::from_toml(include_str!("../../../demos/climb_box.toml")).unwrap();
        let ctx = PlanningContext::new(&robot, &scene).unwrap();
        let mut ws = Workspace::new(&robot.model);
        let tolerances = ValidationSettings::default();
        let seq = retarget(&demo, &robot, &scene).unwrap();
        let keyframes = plan_keyframes(&ctx, &mut ws, &seq, &KeyFrameSettings::default(), &tolerances)
            .unwrap()
            .value;
        let held = |k: &KeyFrame| -> Vec<HeldContact> {
            k.contacts
                .iter()
                .map(|c| HeldContact::from_keyframe(&robot, &scene, c).unwrap())
                .collect()
        };
        let (a, b) = (&keyframes.states[0], &keyframes.states[1]);
        let (current, target) = (held(a), held(b));
        let (q_a, q_b) = (
            a.configuration.to_q(&robot.model).unwrap(),
            b.configuration.to_q(&robot.model).unwrap(),
        );
        let settings = MotionSettings::default();
        let mut stage = MotionStage {
            ctx: &ctx,
            ws: &mut ws,
            settings: &settings,
            tolerances: &tolerances,
            ik: ik_settings(),
            ik_solves: 0,
            ik_iterations: 0,
            move_times_ms: Vec::new(),
        };
        let groups = stage.changes(&current, &target);
        assert_eq!(groups.len(), 1, "one chain moves: {groups:?}");
        assert_eq!(groups[0].makes.len(), 1);
        f(&mut stage, &q_a, &current, &groups[0], &q_b)
    }

    /// The worst error (m) of the contacts `holds` at `q`.
    fn hold_error(stage: &mut MotionStage, q: &DVector<f64>, holds: &[HeldContact]) -> f64 {
        let robot = stage.ctx.robot;
        let kin = forward_kinematics(&robot.model, &mut stage.ws.data, q).unwrap();
        holds
            .iter()
            .map(|h| {
                (kin.world_from_frame(robot.contact(h.contact).frame).translation.vector - h.frame_target(robot)).norm()
            })
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_weight_shift_holds_every_contact_and_leaves_the_com_inside_the_remaining_support() {
        first_move(|stage, q, current, group, _| {
            let s = *stage.settings;
            let shift = stage.weight_shift(q, current, group, s.break_margin).unwrap();
            // The CoM is inside Csup's polygon by the margin (to the IK's row tolerance), and the
            // pelvis loop's goal is met: in the ellipse and centred or raised.
            assert!(shift.com_margin() >= s.com_margin - 1e-4, "{}", shift.com_margin());
            assert!(
                shift.com_margin() >= s.centring_margin - 1e-4 || shift.raised,
                "{}",
                shift.com_margin()
            );
            let com = stage.com(&shift.q).unwrap();
            assert!((com - shift.com).norm() < 1e-12, "the recorded CoM is the posture's");
            // Every current contact is where it was.
            assert!(
                hold_error(stage, &shift.q, &shift.holds) <= s.hold_tolerance,
                "contacts moved"
            );
            assert!(
                hold_error(stage, q, &shift.holds) <= s.hold_tolerance,
                "the holds are the start's"
            );
            // The hand is yet to land: Csup is every current contact (the feet), and the move's
            // arc keeps at least the margin the loop reached.
            assert_eq!(shift.csup.len(), current.len());
            assert!(
                stage
                    .clear(
                        &shift.q,
                        &contact_bodies(&stage.ctx.robot.model, stage.ctx.robot, &shift.holds)
                    )
                    .unwrap()
            );
        });
    }

    #[test]
    fn the_arc_keeps_the_supports_and_its_clearance_and_lands_the_contact() {
        first_move(|stage, q, current, group, q_target| {
            let s = *stage.settings;
            let shift = stage.weight_shift(q, current, group, s.break_margin).unwrap();
            let arcs = stage.arcs(&shift, group, 1, q_target).unwrap();
            assert!(
                arcs.control_points >= s.arc.min_control_points,
                "{}",
                arcs.control_points
            );
            assert_eq!(arcs.postures.len(), arcs.control_points);
            // Along the arc Csup stays put and the CoM in its polygon by the arc's margin.
            for p in &arcs.postures {
                assert!(hold_error(stage, &p.q, &shift.csup) <= s.hold_tolerance);
                let margin = shift.polygon.signed_margin(&stage.com(&p.q).unwrap());
                assert!(margin >= s.com_margin - 1e-4, "{margin}");
            }
            // The moving chain passed no obstacle nearer than p_safe (eq. 4.30), and no link
            // pressed into one.
            assert!(
                arcs.min_clearance >= s.arc.safety_distance - 1e-3,
                "{}",
                arcs.min_clearance
            );
            let touching = contact_bodies(&stage.ctx.robot.model, stage.ctx.robot, &shift.csup);
            for p in &arcs.postures[..arcs.postures.len() - 1] {
                assert!(stage.excess_penetration(&p.q, &touching).unwrap() <= 0.0);
            }
            // The last posture puts the hand on the box where it was to land.
            let last = arcs.postures.last().unwrap();
            assert_eq!(last.supports.len(), shift.csup.len() + 1);
            assert!(hold_error(stage, &last.q, &arcs.makes) <= s.hold_tolerance);
            if arcs.relocations == 0 {
                assert!(arcs.makes[0].same_as(&group.makes[0]), "landed where planned");
            }
        });
    }
}
