//! Contact optimisation into stable key-frames (thesis §4.3, eqs 4.19–4.25).
//!
//! For each state of a retargeted contact sequence, the contacts it shares with the last stable
//! key-frame stay where they were; its new contacts start at the demonstrated references and
//! move on their surfaces to minimise `Ls = ω Σ ‖Xᵢ − Ŝᵢ‖`, the distance from each new contact
//! to the projection of its chain's supported mass (shoulder or hip), by the thesis's loop
//! QP-IK → FK → Ŝ → update X → QP-IK … with gradient descent or L-BFGS. The result is then
//! certified: CoM inside the support polygon, a static equilibrium with Coulomb friction, no
//! penetration of the obstacles. A state with no such solution is skipped with its reason.

use mcplan_robot::ModelConfiguration;
use std::time::Instant;

use mcplan_geometry::ShapeRef;
use mcplan_ik::{Clearance, IkBudget, IkConstraints, IkProblem, IkSettings, IkStatus, Task, TaskKind};
use mcplan_model::math::{Iso3, Vec3, quat_to_xyzw};
use mcplan_model::{BodyId, forward_kinematics};
use mcplan_robot::{Configuration, ContactKind, Robot};
use mcplan_scene::Surface;
use mcplan_stability::{
    ContactForcePoint, ContactPhase, EquilibriumSettings, PhaseLimits, SupportPolygon, contact_stability,
    static_equilibrium,
};
use nalgebra::{DVector, Rotation3, Translation3, UnitQuaternion, Vector2};
use serde::{Deserialize, Serialize};

use crate::context::{PlanningContext, Workspace, tree_neighbours};
use crate::{ContactSequence, ContactState, PlanError, Timed, ValidationSettings};

/// How the new contacts are moved.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Gradient descent `X ← X − α∇Ls` with a backtracking line search (thesis Algorithm 1).
    GradientDescent,
    /// L-BFGS (argmin) with a backtracking Armijo line search.
    Lbfgs,
}

/// When the optimisation of one state stops (besides `max_iterations`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopRule {
    /// ‖∇Ls‖ below `gradient_tolerance`.
    GradientNorm,
    /// |ΔLs| between iterations below `objective_tolerance` (the thesis found it can stop early).
    DeltaObjective,
}

/// Parameters of the key-frame stage (defaults: the thesis's).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KeyFrameSettings {
    /// Optimiser.
    pub method: Method,
    /// Stopping rule.
    pub stop: StopRule,
    /// Weight ω of the weighted norm (eq. 4.25).
    pub weight: f64,
    /// Learning rate α of gradient descent (eq. 4.23).
    pub learning_rate: f64,
    /// Gradient-norm threshold (m).
    pub gradient_tolerance: f64,
    /// Objective-change threshold.
    pub objective_tolerance: f64,
    /// Iteration limit per state.
    pub max_iterations: usize,
    /// The CoM is kept this far inside the support polygon (m).
    pub com_margin: f64,
    /// Links not in contact keep this distance from obstacles (m).
    pub clearance: f64,
    /// Weight of the soft posture task (towards the demonstrated posture, or the last key-frame).
    pub posture_weight: f64,
    /// Weight of the soft task pulling the CoM to the support polygon's centroid.
    pub com_weight: f64,
    /// Weight λ of `½λ‖X − D‖²`, which keeps a new contact near its demonstrated place `D`:
    /// without it the supported mass follows the contact through the IK (a twist of the torso
    /// brings the shoulder over the hand) and a hand can drift across to the other side.
    pub demonstration_weight: f64,
    /// Contact angle below which a contact is in the support phase (deg).
    pub support_angle_deg: f64,
    /// Friction cone facets in the equilibrium test.
    pub cone_facets: usize,
    /// Each IK solve of a cost evaluation.
    pub ik: IkBudget,
}

impl Default for KeyFrameSettings {
    fn default() -> Self {
        Self {
            method: Method::GradientDescent,
            stop: StopRule::GradientNorm,
            weight: 5.0,
            learning_rate: 0.1,
            gradient_tolerance: 1e-3,
            objective_tolerance: 1e-6,
            max_iterations: 50,
            com_margin: 0.01,
            clearance: 0.01,
            posture_weight: 0.01,
            com_weight: 1.0,
            demonstration_weight: 0.5,
            support_angle_deg: 5.0,
            cone_facets: 8,
            ik: IkBudget {
                tolerance: 1e-5,
                max_iterations: 100,
            },
        }
    }
}

/// Stable, or skipped with a reason.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KeyFrameStatus {
    /// Certified: contacts on their surfaces, CoM inside the support polygon, static
    /// equilibrium with friction, no penetration.
    Stable,
    /// No such posture was found; the next state starts from the last stable one.
    Skipped,
}

/// A contact of a key-frame, measured on the final posture.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyFrameContact {
    /// Contact point name.
    pub name: String,
    /// Surface name.
    pub surface: String,
    /// The contact point on the surface (m).
    pub position: [f64; 3],
    /// Orientation of the contact frame.
    pub quaternion_xyzw: [f64; 4],
    /// Distance from the contact to the projection of its chain's supported mass (m, eq. 4.17).
    pub projection_distance: f64,
    /// Contact angle θ, l·sinθ = d (deg).
    pub angle_deg: f64,
    /// Support, reach-to-support or sliding.
    pub phase: ContactPhase,
    /// Whether it moved in this state's optimisation (a new contact).
    pub optimised: bool,
}

/// The equilibrium certificate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EquilibriumReport {
    /// Contact forces inside the friction cones balance gravity at the CoM.
    pub feasible: bool,
    /// Robustness margin (dimensionless, see `mcplan_stability::Equilibrium`).
    pub margin: f64,
}

/// One state's key-frame (DESIGN.md: `keyframes.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyFrame {
    /// Index of the state in the sequence.
    pub index: usize,
    /// Stable or skipped.
    pub status: KeyFrameStatus,
    /// Why it was skipped (`None` when stable).
    pub reason: Option<String>,
    /// The posture (also for skipped states: the best found, for inspection).
    pub configuration: Configuration,
    /// Contacts as achieved.
    pub contacts: Vec<KeyFrameContact>,
    /// Centre of mass (m).
    pub com: [f64; 3],
    /// Signed distance of the CoM's projection to the support polygon's boundary (m, > 0 inside).
    pub support_margin: f64,
    /// Static equilibrium with friction.
    pub equilibrium: EquilibriumReport,
    /// `Ls` after each iteration (the first entry at the demonstrated references).
    pub cost_history: Vec<f64>,
    /// Optimisation iterations.
    pub iterations: usize,
    /// IK solves (cost evaluations).
    pub ik_solves: usize,
}

/// The format version of `keyframes.json`.
pub type KeyFramesFormat = mcplan_model::math::FormatVersion<1, 0>;

/// All key-frames of a sequence (`keyframes.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KeyFrames {
    /// The format version.
    #[serde(default)]
    pub schema_version: KeyFramesFormat,
    /// The robot they are for (its profile's name; empty in files older than the field).
    #[serde(default)]
    pub robot: String,
    /// The settings used.
    pub settings: KeyFrameSettings,
    /// One per state.
    pub states: Vec<KeyFrame>,
}

impl KeyFrames {
    /// The stable ones.
    pub fn stable(&self) -> impl Iterator<Item = &KeyFrame> {
        self.states.iter().filter(|k| k.status == KeyFrameStatus::Stable)
    }
}

/// A contact of the state being optimised, resolved.
#[derive(Clone, Debug)]
struct Held {
    name: String,
    contact: mcplan_robot::ContactId,
    surface: Surface,
    /// Contact point on the surface (for point contacts the sphere touches it here).
    point: Vec3,
    /// Orientation target of a surface contact.
    rotation: Rotation3<f64>,
    /// Where the (retargeted) demonstration put it.
    demonstrated: Vec3,
    /// Moved by the optimiser.
    free: bool,
    /// Only the height is imposed: a second contact of a chain that already has one in this
    /// state (the hand of a forearm whose elbow is down), placed by the IK on the surface.
    height_only: bool,
}

/// The key-frame stage's IK settings: an unreachable new contact must not drag the kept ones:
/// it degrades to soft, reaches as close as it can, and the optimiser's reach term then pulls
/// its reference there (the thesis: "the QP forces the solution to search only within the
/// reachable reference").
fn ik_settings() -> IkSettings {
    IkSettings {
        demote_unmet_hard: true,
        ..IkSettings::default()
    }
}

/// Key-frames for every state of `sequence` (already retargeted to the context's robot and
/// scene), and the wall time of each state (ms). A key-frame penetrates an obstacle by at most
/// what the validation's `tolerances` allow at a contact.
pub fn plan_keyframes(
    ctx: &PlanningContext<'_>,
    ws: &mut Workspace,
    sequence: &ContactSequence,
    settings: &KeyFrameSettings,
    tolerances: &ValidationSettings,
) -> Result<Timed<KeyFrames>, PlanError> {
    settings.validate()?;
    tolerances.validate()?;
    let stage = KeyFrameStage {
        ctx,
        settings,
        tolerances,
        ik: ik_settings(),
    };
    let mut states = Vec::with_capacity(sequence.states.len());
    let mut times_ms = Vec::with_capacity(sequence.states.len());
    // The last stable key-frame: its posture and where its contacts are.
    let mut last: Option<(DVector<f64>, Vec<Held>)> = None;
    for (index, state) in sequence.states.iter().enumerate() {
        let start = Instant::now();
        let (frame, held, q) = stage.plan_state(ws, index, state, last.as_ref())?;
        times_ms.push(start.elapsed().as_secs_f64() * 1e3);
        if frame.status == KeyFrameStatus::Stable {
            last = Some((q, held));
        } else if index == 0 {
            return Err(PlanError::Unstable(format!(
                "the start state is not stable: {}",
                frame.reason.clone().unwrap_or_default()
            )));
        }
        states.push(frame);
    }
    Ok(Timed {
        value: KeyFrames {
            schema_version: KeyFramesFormat::CURRENT,
            robot: ctx.robot.profile.name.clone(),
            settings: *settings,
            states,
        },
        times_ms,
    })
}

/// The key-frame stage of one call: its context and settings.
struct KeyFrameStage<'c, 'a> {
    ctx: &'c PlanningContext<'a>,
    settings: &'c KeyFrameSettings,
    tolerances: &'c ValidationSettings,
    ik: IkSettings,
}

impl KeyFrameStage<'_, '_> {
    fn plan_state(
        &self,
        ws: &mut Workspace,
        index: usize,
        state: &ContactState,
        last: Option<&(DVector<f64>, Vec<Held>)>,
    ) -> Result<(KeyFrame, Vec<Held>, DVector<f64>), PlanError> {
        let robot = self.ctx.robot;
        let model = &robot.model;
        // Resolve contacts: kept ones at the last key-frame's placement, new ones at the references.
        let mut held = Vec::with_capacity(state.contacts.len());
        for c in &state.contacts {
            let contact = robot.contact_id(&c.name).ok_or_else(|| PlanError::Unknown {
                state: Some(index),
                what: "contact point",
                name: c.name.clone(),
            })?;
            let surface = self.ctx.scene.surface(&c.surface).ok_or_else(|| PlanError::Unknown {
                state: Some(index),
                what: "surface",
                name: c.surface.clone(),
            })?;
            // Kept: held by the last stable key-frame at the same demonstrated place (a contact
            // the demonstration moves is placed anew).
            let demonstrated = Vec3::from(c.position);
            let kept = last.and_then(|(_, h)| {
                h.iter().find(|k| {
                    k.name == c.name
                        && k.surface.name == surface.name
                        && (k.demonstrated - demonstrated).norm() < KEPT_DISTANCE
                })
            });
            let rotation = match (kept, c.quaternion_xyzw) {
                (Some(k), _) => k.rotation,
                (None, Some(q)) => mcplan_model::math::quat_from_xyzw(q, 1e-6)
                    .map(|u| u.to_rotation_matrix())
                    .unwrap_or_else(Rotation3::identity),
                (None, None) => Rotation3::from_axis_angle(&Vec3::z_axis(), self.ctx.scene.start.yaw),
            };
            held.push(match kept {
                Some(k) => Held {
                    free: false,
                    height_only: false,
                    ..k.clone()
                },
                None => Held {
                    name: c.name.clone(),
                    contact,
                    demonstrated,
                    point: surface.project(&Vec3::from(c.position), 0.0),
                    surface,
                    rotation,
                    // The first state is the robot's stance as given: nothing to optimise.
                    free: index > 0,
                    height_only: false,
                },
            });
        }
        // Two new point contacts on one chain (elbow and forearm end): the one nearer the
        // supported mass is optimised, the other only kept on the surface, so the pair never
        // asks for a forearm of the wrong length.
        for i in 0..held.len() {
            for j in 0..held.len() {
                let (ci, cj) = (held[i].contact, held[j].contact);
                let same_chain = i != j
                    && robot
                        .chain_of(ci)
                        .zip(robot.chain_of(cj))
                        .is_some_and(|(a, b)| a.name == b.name);
                if same_chain && held[i].free && held[j].free && !held[j].height_only {
                    let order = robot.chain_of(ci).map(|c| &c.contacts);
                    let pos = |c| order.and_then(|o| o.iter().position(|&x| x == c)).unwrap_or(0);
                    // Profiles list a chain's contacts from the supported mass out (elbow, then
                    // hand; knee, then foot): the later one only keeps to the surface.
                    if pos(ci) > pos(cj) {
                        held[i].height_only = true;
                        held[i].free = false;
                    }
                }
            }
        }

        let demonstrated = match state.configuration() {
            Some(c) => Some(c.to_q(model).map_err(|source| PlanError::Model {
                context: format!("state {index}: posture: "),
                source,
            })?),
            None => None,
        };
        let seed = match (last, &demonstrated) {
            // A demonstrated posture seeds the IK in the demonstration's homotopy class (a knee
            // lifted over the box edge cannot be reached by local IK from the standing posture).
            (_, Some(demo)) if state.base.is_some() => demo.clone(),
            (Some((q, _)), _) => q.clone(),
            (None, _) => {
                let mut q = robot.home.clone();
                let start = self.ctx.scene.world_from_start();
                let base = start * mcplan_model::configuration::base_pose(model, &q);
                mcplan_model::configuration::set_base_pose(model, &mut q, &base);
                q
            }
        };
        // The posture task pulls the demonstrated joints to their values, the rest to the seed.
        let mut posture_ref = seed.clone();
        if let (Some(demo), Some(joints)) = (&demonstrated, &state.posture) {
            for j in joints.keys().filter_map(|name| model.joint_id(name)) {
                posture_ref[model.q_index(j)] = demo[model.q_index(j)];
            }
        }

        let mut eval = Evaluator {
            stage: self,
            ws,
            held: held.clone(),
            posture_ref,
            q: seed,
            ik_solves: 0,
            last_status: IkStatus::Closest,
        };
        let free: Vec<usize> = (0..held.len()).filter(|&i| held[i].free).collect();
        let x0: Vec<f64> = free.iter().flat_map(|&i| [held[i].point.x, held[i].point.y]).collect();
        let mut history = Vec::new();
        let (x, iterations) = if free.is_empty() {
            let (_, _, ls) = eval.evaluate(&free, &x0)?;
            history.push(ls);
            (x0, 0)
        } else {
            let method = self.settings.method;
            match method {
                Method::GradientDescent => gradient_descent(&mut eval, &free, x0, &mut history)?,
                Method::Lbfgs => crate::lbfgs::minimise(&mut eval, &free, x0, &mut history)?,
            }
        };
        // Final evaluation at the answer (so q matches x).
        let x = eval.clamp(&free, &x);
        let (_, _, ls) = eval.evaluate(&free, &x)?;
        if history.last() != Some(&ls) {
            history.push(ls);
        }
        let ik_status = eval.last_status;
        let ik_solves = eval.ik_solves;
        let q = eval.q.clone();
        let mut held = eval.held.clone();
        // Contacts placed by the IK alone are where it put them (for the next states).
        let kin = forward_kinematics(model, &mut ws.data, &q)?;
        for h in held.iter_mut().filter(|h| h.height_only) {
            let cp = robot.contact(h.contact);
            let p = kin.world_from_frame(cp.frame).translation.vector;
            h.point = Vec3::new(p.x, p.y, h.surface.height);
        }
        let mut frame = self.certify(ws, index, &held, &q, ik_status)?;
        frame.cost_history = history;
        frame.iterations = iterations;
        frame.ik_solves = ik_solves;
        Ok((frame, held, q))
    }

    /// Measures and certifies the posture `q` holding `held`.
    fn certify(
        &self,
        ws: &mut Workspace,
        index: usize,
        held: &[Held],
        q: &DVector<f64>,
        ik_status: IkStatus,
    ) -> Result<KeyFrame, PlanError> {
        let robot = self.ctx.robot;
        let model = &robot.model;
        let kin = forward_kinematics(model, &mut ws.data, q)?;
        let com = kin.com();
        let mut contacts = Vec::with_capacity(held.len());
        let mut support_points = Vec::new();
        let mut force_points = Vec::new();
        let mut reasons = Vec::new();
        if ik_status != IkStatus::Converged {
            reasons.push(format!("the contacts cannot all be reached (IK {ik_status:?})").to_lowercase());
        }
        for h in held {
            let cp = robot.contact(h.contact);
            let x = kin.world_from_frame(cp.frame);
            let n = h.surface.normal();
            let point = match cp.kind {
                ContactKind::Point => x.translation.vector - cp.radius * n,
                _ => x.translation.vector,
            };
            let height = point.z - h.surface.height;
            if height.abs() > 1e-3 || !h.surface.contains_xy([point.x, point.y], -1e-3) {
                reasons.push(format!("{} is not on {}", h.name, h.surface.name));
            }
            let limits = PhaseLimits {
                support_angle: self.settings.support_angle_deg.to_radians(),
                ..PhaseLimits::from_friction(h.surface.friction)
            };
            let mass = supported_mass(robot, &kin, h.contact);
            let s = contact_stability(&point, &mass, &n, &limits);
            let uq = UnitQuaternion::from_rotation_matrix(&x.rotation);
            contacts.push(KeyFrameContact {
                name: h.name.clone(),
                surface: h.surface.name.clone(),
                position: [point.x, point.y, point.z],
                quaternion_xyzw: quat_to_xyzw(&uq),
                projection_distance: s.projection_distance,
                angle_deg: s.angle_rad.to_degrees(),
                phase: s.phase,
                optimised: h.free,
            });
            for p in touch_points(cp, x, point) {
                support_points.push(Vector2::new(p.x, p.y));
                force_points.push(ContactForcePoint {
                    position: p,
                    normal: n,
                    friction: h.surface.friction,
                });
            }
        }
        let polygon = SupportPolygon::from_points(&support_points);
        let support_margin = polygon.signed_margin(&Vector2::new(com.x, com.y));
        if support_margin <= 0.0 {
            reasons.push(format!(
                "the CoM is {:.3} m outside the support polygon",
                -support_margin
            ));
        }
        let eq_settings = EquilibriumSettings {
            facets: self.settings.cone_facets,
            ..EquilibriumSettings::default()
        };
        let equilibrium = static_equilibrium(&force_points, &com, model.mass(), &eq_settings)
            .map_err(|source| PlanError::Equilibrium { state: index, source })?;
        if !equilibrium.feasible {
            reasons.push("no contact forces inside the friction cones balance gravity".into());
        }
        // Penetration of the scene's obstacles (not the ground) by any robot shape (touching
        // contacts allowed to 3 mm).
        // The first shape that does, for each obstacle.
        let cm = &self.ctx.collisions;
        let mut first: Vec<Option<(mcplan_geometry::RobotShapeId, f64)>> = vec![None; cm.obstacles().len()];
        for (s, o, p) in self
            .ctx
            .obstacle_distances(&kin, |_| true, self.ctx.scene_obstacles(), 0.0)
        {
            let p = p?;
            if p.distance < -self.tolerances.contact_penetration && first[o.0].is_none() {
                first[o.0] = Some((s, -p.distance));
            }
        }
        for (o, hit) in first.iter().enumerate() {
            if let Some((s, depth)) = hit {
                reasons.push(format!(
                    "{} penetrates {} by {:.1} mm",
                    cm.robot_shapes()[s.0].link,
                    cm.obstacles()[o].name,
                    depth * 1e3
                ));
            }
        }
        let stable = reasons.is_empty();
        Ok(KeyFrame {
            index,
            status: if stable {
                KeyFrameStatus::Stable
            } else {
                KeyFrameStatus::Skipped
            },
            reason: (!stable).then(|| reasons.join("; ")),
            configuration: Configuration::from_q(model, q),
            contacts,
            com: [com.x, com.y, com.z],
            support_margin,
            equilibrium: EquilibriumReport {
                feasible: equilibrium.feasible,
                margin: equilibrium.margin,
            },
            cost_history: Vec::new(),
            iterations: 0,
            ik_solves: 0,
        })
    }
}

/// Where the mass a contact supports is: its chain's shoulder or hip (thesis §4.2.3), or the
/// base for a contact on no chain.
pub(crate) fn supported_mass(
    robot: &Robot,
    kin: &mcplan_model::Kinematics<'_>,
    contact: mcplan_robot::ContactId,
) -> Vec3 {
    match robot.chain_of(contact) {
        Some(chain) => kin.world_from_frame(chain.supported_mass_frame).translation.vector,
        None => kin.world_from_body(BodyId(0)).translation.vector,
    }
}

/// The world points where a contact touches its surface: the point itself for a point contact,
/// the polygon's corners (placed by `placement`, the contact frame) for a surface contact.
pub fn touch_points<'c>(
    cp: &'c mcplan_robot::ContactPoint,
    placement: &'c Iso3,
    point: Vec3,
) -> impl Iterator<Item = Vec3> + 'c {
    let corners = cp
        .vertices
        .iter()
        .map(move |v| (placement * nalgebra::Point3::from(*v)).coords);
    let single = (cp.kind == ContactKind::Point).then_some(point);
    single
        .into_iter()
        .chain(corners.filter(move |_| cp.kind != ContactKind::Point))
}

/// A contact the demonstration moves by less than this between states is kept in place (m).
pub const KEPT_DISTANCE: f64 = 0.02;

/// Evaluates `Ls` and its thesis gradient at contact positions `x` by one warm-started IK solve.
pub(crate) struct Evaluator<'p, 'c, 'a> {
    stage: &'p KeyFrameStage<'c, 'a>,
    ws: &'p mut Workspace,
    held: Vec<Held>,
    posture_ref: DVector<f64>,
    /// The last IK solution (the next solve's seed).
    pub(crate) q: DVector<f64>,
    pub(crate) ik_solves: usize,
    pub(crate) last_status: IkStatus,
}

impl Evaluator<'_, '_, '_> {
    /// `x` clamped to the bounds of each free contact's surface.
    pub(crate) fn clamp(&self, free: &[usize], x: &[f64]) -> Vec<f64> {
        let mut out = x.to_vec();
        for (k, &i) in free.iter().enumerate() {
            let s = &self.held[i].surface;
            let radius = self.stage.ctx.robot.contact(self.held[i].contact).radius;
            let c = s.clamp_xy([x[2 * k], x[2 * k + 1]], crate::retarget::EDGE_MARGIN + radius);
            out[2 * k] = c[0];
            out[2 * k + 1] = c[1];
        }
        out
    }

    /// The key-frame settings.
    pub(crate) fn settings(&self) -> KeyFrameSettings {
        *self.stage.settings
    }

    /// One evaluation at contact positions `x` (x, y of each free contact): one warm-started IK
    /// solve, then FK for the supported masses Ŝ and the reached contacts R.
    ///
    /// Returns `(f, ∇f, Ls)`: `Ls = ω Σ ‖Xᵢ − Ŝᵢ‖` (eq. 4.25) at the clamped `X`, and the smooth
    /// objective the optimisers minimise, `f = ¼ Σ (‖X − Ŝ‖² + ‖X − R‖²) + ½ρ‖x − X‖²` with
    /// `X = clamp(x)` to the surface bounds (eq. 4.21): its gradient with Ŝ and R held fixed is
    /// the thesis's eq. (4.24) up to scale, the `R` term keeps the search within reach (the
    /// thesis: "the QP forces the solution to search only within the reachable reference"), and
    /// the ρ term is a soft wall for optimisers without bounds. Unit Hessian for fixed Ŝ, R.
    pub(crate) fn evaluate(&mut self, free: &[usize], x: &[f64]) -> Result<(f64, Vec<f64>, f64), PlanError> {
        const WALL: f64 = 10.0;
        let w = self.stage.settings.weight;
        let clamped = self.clamp(free, x);
        for (k, &i) in free.iter().enumerate() {
            let height = self.held[i].surface.height;
            self.held[i].point = Vec3::new(clamped[2 * k], clamped[2 * k + 1], height);
        }
        self.solve_ik()?;
        let robot = self.stage.ctx.robot;
        let kin = forward_kinematics(&robot.model, &mut self.ws.data, &self.q)?;
        let (mut f, mut ls) = (0.0, 0.0);
        let mut grad = vec![0.0; x.len()];
        for (k, &i) in free.iter().enumerate() {
            let h = &self.held[i];
            let cp = robot.contact(h.contact);
            let s = supported_mass(robot, &kin, h.contact);
            let r = kin.world_from_frame(cp.frame).translation.vector;
            let mut d_s2 = 0.0;
            let lambda = self.stage.settings.demonstration_weight;
            for a in 0..2 {
                let xa = clamped[2 * k + a];
                let (ds, dr, dc) = (xa - s[a], xa - r[a], x[2 * k + a] - xa);
                let dd = xa - h.demonstrated[a];
                grad[2 * k + a] = 0.5 * (ds + dr) + WALL * dc + lambda * dd;
                f += 0.25 * (ds * ds + dr * dr) + 0.5 * WALL * dc * dc + 0.5 * lambda * dd * dd;
                d_s2 += ds * ds;
            }
            ls += w * d_s2.sqrt();
        }
        Ok((f, grad, ls))
    }

    fn solve_ik(&mut self) -> Result<(), PlanError> {
        let ctx = self.stage.ctx;
        let robot = ctx.robot;
        let model = &robot.model;
        let s = self.stage.settings;
        let mut tasks = Vec::with_capacity(self.held.len() + 2);
        let mut support = Vec::new();
        let mut contact_bodies: Vec<BodyId> = Vec::new();
        for h in &self.held {
            let cp = robot.contact(h.contact);
            contact_bodies.push(model.frame(cp.frame).body);
            let n = h.surface.normal();
            match cp.kind {
                ContactKind::Point if h.height_only => {
                    tasks.push(Task::hard(TaskKind::FramePosition {
                        frame: cp.frame,
                        target: h.point + cp.radius * n,
                        axes: mcplan_ik::Axes([false, false, true]),
                    }));
                }
                ContactKind::Point => {
                    tasks.push(Task::hard(TaskKind::FramePosition {
                        frame: cp.frame,
                        target: h.point + cp.radius * n,
                        axes: mcplan_ik::Axes::XYZ,
                    }));
                    support.push(Vector2::new(h.point.x, h.point.y));
                }
                _ => {
                    let target = Iso3::from_parts(Translation3::from(h.point), h.rotation);
                    tasks.push(Task::hard(TaskKind::FramePose {
                        frame: cp.frame,
                        target,
                    }));
                    support.extend(touch_points(cp, &target, h.point).map(|p| Vector2::new(p.x, p.y)));
                }
            }
        }
        let polygon = SupportPolygon::from_points(&support);
        if let Some(c) = polygon.centroid() {
            tasks.push(Task::soft(
                TaskKind::Com {
                    target: Vec3::new(c.x, c.y, 0.0),
                    axes: mcplan_ik::Axes::XY,
                },
                s.com_weight,
            ));
        }
        let posture: Vec<_> = (0..model.joints.len())
            .map(|k| (mcplan_model::JointId(k), self.posture_ref[model.base_nq() + k]))
            .collect();
        tasks.push(Task::soft(TaskKind::Posture { target: posture }, s.posture_weight));
        let com_polygon = crate::hold::com_constraint(&polygon, s.com_margin);
        let mut clearance = Vec::new();
        let cm = &ctx.collisions;
        // Bodies carrying a contact, and their neighbours in the tree, touch the obstacle.
        let near_contact = |b: BodyId| contact_bodies.iter().any(|&c| tree_neighbours(model, c, b));
        // The scene's obstacles only: the key-frames keep no clearance from the ground slab.
        for (k, shape) in cm.robot_shapes().iter().enumerate() {
            let in_contact = near_contact(shape.body);
            for o in ctx.scene_obstacles() {
                clearance.push(Clearance {
                    a: ShapeRef::Robot(mcplan_geometry::RobotShapeId(k)),
                    b: ShapeRef::Obstacle(o),
                    // Bodies in contact touch the obstacle; the others keep clear of it.
                    margin: if in_contact {
                        -0.5 * self.stage.tolerances.contact_penetration
                    } else {
                        s.clearance
                    },
                });
            }
        }
        let constraints = IkConstraints {
            com_polygon,
            clearance,
            clearance_activation: 0.05,
            ..IkConstraints::default()
        };
        let problem = IkProblem::new(tasks, constraints, s.ik);
        let result = self.ws.solve_ik(ctx, &self.stage.ik, &problem, &self.q)?;
        self.ik_solves += 1;
        self.last_status = result.status;
        self.q = result.q;
        Ok(())
    }
}

/// Thesis Algorithm 1 with eq. (4.23): `X ← X − α∇Ls`, `∇Ls = 2ω Σ (X − Ŝ)` (plus the reach
/// term), projected onto the surface bounds; α (0.1) halved until the objective decreases.
fn gradient_descent(
    eval: &mut Evaluator<'_, '_, '_>,
    free: &[usize],
    mut x: Vec<f64>,
    history: &mut Vec<f64>,
) -> Result<(Vec<f64>, usize), PlanError> {
    let s = eval.settings();
    let (mut f, mut grad, ls) = eval.evaluate(free, &x)?;
    history.push(ls);
    let mut iterations = 0;
    while iterations < s.max_iterations {
        let gnorm = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
        if s.stop == StopRule::GradientNorm && gnorm < s.gradient_tolerance {
            break;
        }
        // ∇f is ∇Ls / (4ω) for fixed Ŝ: the thesis's step is α · 4ω · ∇f.
        let mut alpha = s.learning_rate * 4.0 * s.weight;
        let mut accepted = None;
        let q_before = eval.q.clone();
        for _ in 0..8 {
            let trial: Vec<f64> = x.iter().zip(&grad).map(|(xi, gi)| xi - alpha * gi).collect();
            let trial = eval.clamp(free, &trial);
            let (ft, gt, lt) = eval.evaluate(free, &trial)?;
            if ft < f {
                accepted = Some((trial, ft, gt, lt));
                break;
            }
            eval.q.copy_from(&q_before);
            alpha *= 0.5;
        }
        iterations += 1;
        let Some((trial, ft, gt, lt)) = accepted else { break };
        let delta = f - ft;
        x = trial;
        f = ft;
        grad = gt;
        history.push(lt);
        if s.stop == StopRule::DeltaObjective && delta < s.objective_tolerance {
            break;
        }
    }
    Ok((x, iterations))
}
