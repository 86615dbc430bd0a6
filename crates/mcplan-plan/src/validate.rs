//! Validation of a motion, sampled at a fixed rate (100 Hz by default): joint limits, the
//! velocity limit, the CoM inside the support polygon of the contacts held at that moment,
//! every supporting contact held without slipping (a sole in place, a sphere rolling but not
//! sliding) and on its surface (a sphere rolled or a sole set over an edge is not held), no
//! penetration of the obstacles or the ground
//! other than at contact points, no self-penetration, and the clearance of the free links.

use mcplan_geometry::{CollisionModel, RobotShapeId, ShapeRef, proximity};
use mcplan_model::configuration::set_base_pose;
use mcplan_model::math::pose::QUATERNION_TOLERANCE;
use mcplan_model::math::{Vec3, iso_from_quat, log3, quat_from_xyzw};
use mcplan_model::{BodyId, forward_kinematics};
use mcplan_robot::{ContactId, ContactKind};
use mcplan_scene::Surface;
use mcplan_stability::SupportPolygon;
use mcplan_trajectory::Motion;
use nalgebra::{DVector, Rotation3, Vector2};
use serde::{Deserialize, Serialize};

use crate::PlanError;
use crate::context::{PlanningContext, SelfPairClass, Workspace, tree_neighbours};
use crate::hold::touch_point;
use crate::keyframe::touch_points;

/// Links farther than this from an obstacle are not measured (m); closer ones give the
/// clearance.
const CHECKED_DISTANCE: f64 = 0.2;

/// Depth recorded for a penetration the distance query cannot measure (m).
const UNMEASURED_DEPTH: f64 = 0.05;

/// Thresholds of the validation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationSettings {
    /// Sampling rate (Hz).
    pub rate_hz: f64,
    /// Velocity limit checked (rad/s).
    pub max_velocity: f64,
    /// Largest slip of a supporting contact over its surface (m): a sole's move from where
    /// its phase holds it, a sphere's touch point's move less what its rolling explains.
    pub max_contact_slip: f64,
    /// Penetration tolerated at contact points and links next to them (m). The planner
    /// satisfies it: key-frames within it, the motion's postures within half of it.
    pub contact_penetration: f64,
    /// Penetration tolerated anywhere else, and between the robot's own links (m); the motion's
    /// postures keep within half of it.
    pub penetration: f64,
    /// How far a supporting contact's touch point (a sphere's, or a sole's corner) may lie
    /// outside its surface's edges (m).
    pub off_surface: f64,
}

impl Default for ValidationSettings {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            // The trajectory's own limit: what it is timed for is what is checked.
            max_velocity: mcplan_trajectory::TrajectorySettings::default().max_velocity,
            max_contact_slip: 5e-3,
            contact_penetration: 3e-3,
            penetration: 1e-3,
            off_surface: 1e-3,
        }
    }
}

/// A worst case and when it happens.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Extreme {
    /// The value (units of the check).
    pub value: f64,
    /// Time of the sample (s).
    pub time: f64,
    /// What (a joint, a contact, a pair of links).
    pub what: String,
}

impl Extreme {
    fn new(value: f64) -> Self {
        Self {
            value,
            time: 0.0,
            what: String::new(),
        }
    }

    fn max(&mut self, value: f64, time: f64, what: impl FnOnce() -> String) {
        if value > self.value {
            *self = Self {
                value,
                time,
                what: what(),
            };
        }
    }

    fn min(&mut self, value: f64, time: f64, what: impl FnOnce() -> String) {
        if value < self.value {
            *self = Self {
                value,
                time,
                what: what(),
            };
        }
    }
}

/// What the validation found (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValidationReport {
    /// Samples checked.
    pub samples: usize,
    /// At this rate (Hz).
    pub rate_hz: f64,
    /// Largest joint-limit violation (rad; 0 when within).
    pub joint_limit_violation: Extreme,
    /// Largest joint speed (rad/s).
    pub max_velocity: Extreme,
    /// Smallest CoM margin in the support polygon of the contacts held (m; > 0 inside).
    pub min_com_margin: Extreme,
    /// Largest slip of a supporting contact over its surface (m): for a sole (a surface
    /// contact) its move from where its phase holds it; for a sphere (a point contact) its
    /// touch point's move less what rolling explains (`max_contact_sliding`), since a sphere
    /// that rolls moves its touch point without slipping, and one that turns in place slips.
    pub max_contact_slip: Extreme,
    /// Deepest penetration of an obstacle or the ground by a link not in contact (m).
    pub max_penetration: Extreme,
    /// Deepest penetration at a contact point or a link next to it (m).
    pub max_contact_penetration: Extreme,
    /// Deepest penetration between two of the robot's own links (m): on the convex hulls of
    /// their meshes when the robot has exact geometry, else on the collision model.
    pub max_self_penetration: Extreme,
    /// Deepest overlap of two links' collision capsules (m), whether or not the exact
    /// geometry confirms it (the capsules over-approximate the links).
    #[serde(default = "no_overlap")]
    pub max_capsule_self_overlap: Extreme,
    /// Largest distance a supporting point contact would roll over its surface (m): a sphere
    /// that turns without sliding rolls by `r (Δθ × n)`, integrated over its phase.
    /// Reported, not a pass/fail check.
    #[serde(default = "no_overlap")]
    pub max_contact_rolling: Extreme,
    /// Largest distance a supporting point contact's surface slides over its support (m):
    /// its touch point's move less the rolling. A sphere held at a fixed centre while its
    /// link tilts slides by all of its rolling; one that rolls (the motion stage's
    /// `rolling_supports`, the default) moves its touch point instead. The point contacts'
    /// share of `max_contact_slip`, which is the pass/fail check.
    #[serde(default = "no_overlap")]
    pub max_contact_sliding: Extreme,
    /// Largest turn of a supporting point contact about its surface's normal over its phase
    /// (rad): a sphere spinning in place neither rolls nor slides its touch point, so the two
    /// figures above miss it; a real contact resists it only by friction over its small
    /// patch. Reported, not a pass/fail check.
    #[serde(default = "no_overlap")]
    pub max_contact_spin: Extreme,
    /// Farthest a supporting contact's touch point (a sphere's, or a sole's corner) lies
    /// outside its surface's edges (m; 0 when on it): a sphere that rolls moves its touch
    /// point, and rolled over a box's edge it is no longer held.
    #[serde(default = "no_overlap")]
    pub max_off_surface: Extreme,
    /// Closest approach of a link not in contact to an obstacle (m).
    pub min_clearance: Extreme,
    /// Every check passed.
    pub passed: bool,
    /// One line per failed check.
    pub failures: Vec<String>,
}

/// Checks `motion` for the context's robot in its scene at `settings.rate_hz`: at each sample
/// its joints, its supports, the robot against the obstacles and against itself; then each
/// figure against its limit.
pub fn validate(
    ctx: &PlanningContext<'_>,
    ws: &mut Workspace,
    motion: &Motion,
    settings: &ValidationSettings,
) -> Result<ValidationReport, PlanError> {
    let resolved = resolve(ctx, motion, settings)?;
    let times = sample_times(motion.duration, settings.rate_hz);
    let mut report = ValidationReport::empty(times.len(), settings.rate_hz);
    let mut sampler = Sampler::new(ctx.model(), motion);
    let mut rolling = vec![None; resolved.phases.len()];
    let mut shape_origins = Vec::with_capacity(ctx.collisions.robot_shapes().len());
    for &t in &times {
        let (q, vel) = sampler.at(motion, &resolved.columns, t)?;
        check_joints(&mut report, ctx.model(), motion, &resolved.columns, q, vel, t);
        let kin = forward_kinematics(ctx.model(), &mut ws.data, q).map_err(|source| PlanError::Model {
            context: "validation: ".into(),
            source,
        })?;
        check_supports(&mut report, ctx, motion, &resolved.phases, &kin, &mut rolling, t);
        let touching = touching_bodies(ctx, motion, &resolved.phases, t);
        check_obstacles(&mut report, ctx, &kin, &touching, t);
        check_self_collisions(&mut report, ctx, &kin, &mut shape_origins, t)?;
    }
    judge(&mut report, settings);
    Ok(report)
}

/// What the validation resolves once: the model's `q` index of each trajectory column, and
/// each contact phase's contact point and surface.
struct Resolved {
    columns: Vec<usize>,
    phases: Vec<(ContactId, Surface)>,
}

/// Checks that `motion` fits the context's robot and scene and the settings are usable.
fn resolve(ctx: &PlanningContext<'_>, motion: &Motion, settings: &ValidationSettings) -> Result<Resolved, PlanError> {
    let (robot, scene) = (ctx.robot, ctx.scene);
    let model = &robot.model;
    let invalid = |e: String| PlanError::Invalid(format!("validation: {e}"));
    motion.validate().map_err(|source| PlanError::Trajectory {
        context: "validation: ".into(),
        source,
    })?;
    settings.validate()?;
    if motion.duration * settings.rate_hz > 1e8 {
        return Err(invalid(format!("sampling rate {} Hz is not usable", settings.rate_hz)));
    }
    if motion.trajectory.joint_names.len() != model.joints.len() {
        return Err(invalid(format!(
            "the motion has {} joints, the robot {}",
            motion.trajectory.joint_names.len(),
            model.joints.len()
        )));
    }
    let columns = motion
        .trajectory
        .joint_names
        .iter()
        .map(|n| {
            model
                .joint_id(n)
                .map(|j| model.q_index(j))
                .ok_or_else(|| PlanError::Unknown {
                    state: None,
                    what: "joint",
                    name: n.clone(),
                })
        })
        .collect::<Result<_, _>>()?;
    let phases = motion
        .contact_phases
        .iter()
        .map(|p| {
            let c = robot.contact_id(&p.contact).ok_or_else(|| PlanError::Unknown {
                state: None,
                what: "contact point",
                name: p.contact.clone(),
            })?;
            let s = scene.surface(&p.surface).ok_or_else(|| PlanError::Unknown {
                state: None,
                what: "surface",
                name: p.surface.clone(),
            })?;
            Ok((c, s))
        })
        .collect::<Result<_, PlanError>>()?;
    Ok(Resolved { columns, phases })
}

/// The configuration and joint velocities of a motion at a time, in reused buffers.
struct Sampler<'m> {
    model: &'m mcplan_model::Model,
    joints: Vec<f64>,
    vel: Vec<f64>,
    q: DVector<f64>,
}

impl<'m> Sampler<'m> {
    fn new(model: &'m mcplan_model::Model, motion: &Motion) -> Self {
        let n = motion.trajectory.joint_count();
        Self {
            model,
            joints: vec![0.0; n],
            vel: vec![0.0; n],
            q: DVector::zeros(model.nq()),
        }
    }

    /// `q` and the trajectory's joint velocities at `t`.
    fn at(&mut self, motion: &Motion, columns: &[usize], t: f64) -> Result<(&DVector<f64>, &[f64]), PlanError> {
        motion.trajectory.position_at(t, &mut self.joints);
        motion.trajectory.velocity_at(t, &mut self.vel);
        for (k, &i) in columns.iter().enumerate() {
            self.q[i] = self.joints[k];
        }
        let base = motion.base_at(t);
        let rotation = quat_from_xyzw(base.quaternion_xyzw, QUATERNION_TOLERANCE)
            .ok_or_else(|| PlanError::Invalid("validation: base quaternion".into()))?;
        set_base_pose(
            self.model,
            &mut self.q,
            &iso_from_quat(Vec3::from(base.position), &rotation),
        );
        Ok((&self.q, &self.vel))
    }
}

/// Joint limits and the velocity limit at one sample.
fn check_joints(
    report: &mut ValidationReport,
    model: &mcplan_model::Model,
    motion: &Motion,
    columns: &[usize],
    q: &DVector<f64>,
    vel: &[f64],
    t: f64,
) {
    for (k, &i) in columns.iter().enumerate() {
        let j = &model.joints[i - model.base_nq()];
        let over = (j.lower - q[i]).max(q[i] - j.upper).max(0.0);
        report.joint_limit_violation.max(over, t, || j.name.clone());
        report
            .max_velocity
            .max(vel[k].abs(), t, || motion.trajectory.joint_names[k].clone());
    }
}

/// Per phase of a point contact: its frame's orientation at the last sample, the rolling
/// displacement and the turn about the normal so far.
type Rolling = Option<(Rotation3<f64>, Vec3, f64)>;

/// The supports held at `t`: each one's slip (a sole's move from where its phase holds it, a
/// sphere's sliding, its move less its rolling), its rolling and spin, how far it lies off
/// its surface, and the CoM's margin in the polygon they span.
fn check_supports(
    report: &mut ValidationReport,
    ctx: &PlanningContext<'_>,
    motion: &Motion,
    phases: &[(ContactId, Surface)],
    kin: &mcplan_model::Kinematics<'_>,
    rolling: &mut [Rolling],
    t: f64,
) {
    let robot = ctx.robot;
    let mut points = Vec::new();
    for (k, (p, (c, surface))) in motion.contact_phases.iter().zip(phases).enumerate() {
        if !(p.start <= t && t <= p.end) {
            continue;
        }
        let at = touch_point(robot, kin, *c, surface);
        let moved = at - Vec3::from(p.position);
        let cp = robot.contact(*c);
        let placement = kin.world_from_frame(cp.frame);
        if cp.kind == ContactKind::Point {
            let now = placement.rotation;
            let (before, rolled, spin) = rolling[k].get_or_insert((now, Vec3::zeros(), 0.0));
            let turn = log3(&(now * before.inverse()));
            *rolled += cp.radius * turn.cross(&surface.normal());
            *spin += turn.dot(&surface.normal());
            *before = now;
            report.max_contact_rolling.max(rolled.norm(), t, || p.contact.clone());
            report.max_contact_spin.max(spin.abs(), t, || p.contact.clone());
            // What the sphere's surface slides over the support: its touch point's move less
            // what rolling explains.
            let sliding = (moved - *rolled).norm();
            report.max_contact_sliding.max(sliding, t, || p.contact.clone());
            report.max_contact_slip.max(sliding, t, || p.contact.clone());
        } else {
            report.max_contact_slip.max(moved.norm(), t, || p.contact.clone());
        }
        for v in touch_points(cp, placement, at) {
            let [x, y] = surface.clamp_xy([v.x, v.y], 0.0);
            let off = Vector2::new(v.x - x, v.y - y).norm();
            report.max_off_surface.max(off, t, || p.contact.clone());
            points.push(Vector2::new(v.x, v.y));
        }
    }
    let com = kin.com();
    let margin = SupportPolygon::from_points(&points).signed_margin(&Vector2::new(com.x, com.y));
    report.min_com_margin.min(margin, t, String::new);
}

/// The bodies that may touch an obstacle at `t`: those carrying a contact held during the
/// trajectory's segment at `t` (landing at its end or lifting at its start), and their tree
/// neighbours.
fn touching_bodies(ctx: &PlanningContext<'_>, motion: &Motion, phases: &[(ContactId, Surface)], t: f64) -> Vec<BodyId> {
    let model = ctx.model();
    let knots = &motion.trajectory.knots;
    let (seg_start, seg_end) = match motion.trajectory.blend_at(t) {
        Some((k, _)) => (knots[k], knots[k + 1]),
        None => (t, t),
    };
    let mut touching = Vec::new();
    for (p, (c, _)) in motion.contact_phases.iter().zip(phases) {
        if p.start <= seg_end && p.end >= seg_start {
            let body = model.frame(ctx.robot.contact(*c).frame).body;
            touching.extend(
                (0..model.bodies.len())
                    .map(BodyId)
                    .filter(|&b| tree_neighbours(model, body, b)),
            );
        }
    }
    touching
}

/// Penetration of the obstacles and the ground (at the contacts, and elsewhere) and the free
/// links' clearance from the obstacles at `t`. A penetration too deep for parry's EPA to
/// measure counts as a deep one (pairs not in closed form: mesh hulls, boxes).
fn check_obstacles(
    report: &mut ValidationReport,
    ctx: &PlanningContext<'_>,
    kin: &mcplan_model::Kinematics<'_>,
    touching: &[BodyId],
    t: f64,
) {
    let cm = &ctx.collisions;
    let ground = ctx.ground();
    for (s, o, p) in ctx.obstacle_distances(kin, |_| true, ctx.obstacles(), CHECKED_DISTANCE) {
        let shape = &cm.robot_shapes()[s.0];
        let distance = p.map_or(-UNMEASURED_DEPTH, |p| p.distance);
        let what = || format!("{} / {}", shape.link, cm.obstacles()[o.0].name);
        if touching.contains(&shape.body) {
            report.max_contact_penetration.max(-distance, t, what);
        } else {
            report.max_penetration.max(-distance, t, what);
            if o != ground {
                report.min_clearance.min(distance, t, what);
            }
        }
    }
}

/// The overlap of the robot's own shapes at `t` (capsules), confirmed on the exact geometry
/// (mesh hulls) when the robot has it. `origins` is scratch for each shape's world origin,
/// placed once per sample rather than once per pair (a shape is in up to 20 pairs).
fn check_self_collisions(
    report: &mut ValidationReport,
    ctx: &PlanningContext<'_>,
    kin: &mcplan_model::Kinematics<'_>,
    origins: &mut Vec<Vec3>,
    t: f64,
) -> Result<(), PlanError> {
    let cm = &ctx.collisions;
    origins.clear();
    origins.extend((0..cm.robot_shapes().len()).map(|s| {
        cm.world_from_shape(kin, ShapeRef::Robot(RobotShapeId(s)))
            .translation
            .vector
    }));
    for &(a, b) in ctx.self_pairs(SelfPairClass::NonAdjacent) {
        let (sa, sb) = (ShapeRef::Robot(a), ShapeRef::Robot(b));
        let (ra, rb) = (
            cm.robot_shapes()[a.0].bounding_radius(),
            cm.robot_shapes()[b.0].bounding_radius(),
        );
        if (origins[a.0] - origins[b.0]).norm() > ra + rb {
            continue;
        }
        if let Some(p) = proximity(cm, kin, sa, sb, 0.0)? {
            let (la, lb) = (&cm.robot_shapes()[a.0].link, &cm.robot_shapes()[b.0].link);
            let what = || format!("{la} / {lb}");
            report.max_capsule_self_overlap.max(-p.distance, t, what);
            // Capsules are conservative: confirmed on the exact geometry when there is one.
            let depth = match ctx.exact_collisions() {
                Some(exact) => exact_link_penetration(exact, kin, la, lb)?,
                None => -p.distance,
            };
            report.max_self_penetration.max(depth, t, what);
        }
    }
    Ok(())
}

impl ValidationReport {
    /// Nothing measured yet: every extreme at its neutral value, no failure.
    fn empty(samples: usize, rate_hz: f64) -> Self {
        Self {
            samples,
            rate_hz,
            joint_limit_violation: Extreme::new(0.0),
            max_velocity: Extreme::new(0.0),
            min_com_margin: Extreme::new(f64::INFINITY),
            max_contact_slip: Extreme::new(0.0),
            max_penetration: Extreme::new(0.0),
            max_contact_penetration: Extreme::new(0.0),
            max_self_penetration: Extreme::new(0.0),
            max_capsule_self_overlap: Extreme::new(0.0),
            max_contact_rolling: Extreme::new(0.0),
            max_contact_sliding: Extreme::new(0.0),
            max_contact_spin: Extreme::new(0.0),
            max_off_surface: Extreme::new(0.0),
            min_clearance: Extreme::new(f64::INFINITY),
            passed: true,
            failures: Vec::new(),
        }
    }
}

/// Each figure of `report` against its limit: `failures` lists the ones beyond, `passed` says
/// whether there are none.
pub fn judge(report: &mut ValidationReport, settings: &ValidationSettings) {
    let mut failures = Vec::new();
    let r = &report;
    let check = |failures: &mut Vec<String>, ok: bool, line: String| {
        if !ok {
            failures.push(line);
        }
    };
    check(
        &mut failures,
        r.joint_limit_violation.value <= 1e-6,
        format!(
            "joint {} beyond its limit by {:.2e} rad at {:.2} s",
            r.joint_limit_violation.what, r.joint_limit_violation.value, r.joint_limit_violation.time
        ),
    );
    check(
        &mut failures,
        r.max_velocity.value <= settings.max_velocity * (1.0 + 1e-9),
        format!(
            "joint {} at {:.4} rad/s at {:.2} s",
            r.max_velocity.what, r.max_velocity.value, r.max_velocity.time
        ),
    );
    check(
        &mut failures,
        r.min_com_margin.value > 0.0,
        format!(
            "CoM {:.3} m outside the support polygon at {:.2} s",
            -r.min_com_margin.value, r.min_com_margin.time
        ),
    );
    check(
        &mut failures,
        r.max_contact_slip.value <= settings.max_contact_slip,
        format!(
            "contact {} slips {:.1} mm at {:.2} s",
            r.max_contact_slip.what,
            r.max_contact_slip.value * 1e3,
            r.max_contact_slip.time
        ),
    );
    check(
        &mut failures,
        r.max_off_surface.value <= settings.off_surface,
        format!(
            "contact {} is {:.1} mm off its surface at {:.2} s",
            r.max_off_surface.what,
            r.max_off_surface.value * 1e3,
            r.max_off_surface.time
        ),
    );
    check(
        &mut failures,
        r.max_penetration.value <= settings.penetration,
        format!(
            "{} penetrate by {:.1} mm at {:.2} s",
            r.max_penetration.what,
            r.max_penetration.value * 1e3,
            r.max_penetration.time
        ),
    );
    check(
        &mut failures,
        r.max_contact_penetration.value <= settings.contact_penetration,
        format!(
            "contact {} penetrate by {:.1} mm at {:.2} s",
            r.max_contact_penetration.what,
            r.max_contact_penetration.value * 1e3,
            r.max_contact_penetration.time
        ),
    );
    check(
        &mut failures,
        r.max_self_penetration.value <= settings.penetration,
        format!(
            "links {} penetrate by {:.1} mm at {:.2} s",
            r.max_self_penetration.what,
            r.max_self_penetration.value * 1e3,
            r.max_self_penetration.time
        ),
    );
    report.passed = failures.is_empty();
    report.failures = failures;
}

fn no_overlap() -> Extreme {
    Extreme::new(0.0)
}

/// Deepest penetration (m, 0 when apart) between the exact shapes of links `a` and `b`.
fn exact_link_penetration(
    exact: &CollisionModel,
    kin: &mcplan_model::Kinematics,
    a: &str,
    b: &str,
) -> Result<f64, mcplan_geometry::GeometryError> {
    let mut depth = 0.0f64;
    for (sa, sb) in exact.link_pair_shapes(a, b)? {
        if let Some(p) = proximity(exact, kin, sa, sb, 0.0)? {
            depth = depth.max(-p.distance);
        }
    }
    Ok(depth)
}

/// `0, 1/rate, 2/rate, …` up to `duration`, and `duration` itself.
fn sample_times(duration: f64, rate_hz: f64) -> Vec<f64> {
    let steps = (duration * rate_hz).floor().max(0.0) as usize;
    let mut times: Vec<f64> = (0..=steps)
        .map(|i| i as f64 / rate_hz)
        .filter(|&t| t <= duration)
        .collect();
    if times.last() != Some(&duration) {
        times.push(duration);
    }
    times
}

#[cfg(test)]
mod tests {
    //! Each step of the validation alone, on COMAN standing at the start of the thesis scene.

    use mcplan_model::configuration::{base_pose, set_base_pose};
    use mcplan_model::{Data, forward_kinematics};
    use mcplan_trajectory::{
        BasePlacement, NamedConfiguration, SupportInterval, Trajectory, TrajectorySettings, WaypointKind, WaypointLabel,
    };

    use super::*;

    fn robot_and_scene() -> (mcplan_robot::Robot, mcplan_scene::Scene) {
        (
            mcplan_robot::builtin("coman").unwrap(),
            mcplan_scene::builtin("thesis_simulation").unwrap(),
        )
    }

    /// The home posture with its base moved by `shift` (world, m).
    fn home_shifted(robot: &mcplan_robot::Robot, shift: Vec3) -> DVector<f64> {
        let mut q = robot.home.clone();
        let mut pose = base_pose(&robot.model, &q);
        pose.translation.vector += shift;
        set_base_pose(&robot.model, &mut q, &pose);
        q
    }

    /// The home posture held for a second, the left sole a support where it stands.
    fn standing_motion(robot: &mcplan_robot::Robot) -> Motion {
        let model = &robot.model;
        let names: Vec<String> = model.joints.iter().map(|j| j.name.clone()).collect();
        let joints: Vec<f64> = robot.home.as_slice()[model.base_nq()..].to_vec();
        let mut trajectory = Trajectory::through(
            names.clone(),
            vec![joints.clone(), joints.clone()],
            &TrajectorySettings::default(),
        )
        .unwrap();
        trajectory.knots = vec![0.0, 1.0];
        let pose = base_pose(model, &robot.home);
        let base = BasePlacement {
            position: pose.translation.vector.into(),
            quaternion_xyzw: mcplan_model::math::quat_to_xyzw(&nalgebra::UnitQuaternion::from_rotation_matrix(
                &pose.rotation,
            )),
        };
        let mut data = Data::new(model);
        let kin = forward_kinematics(model, &mut data, &robot.home).unwrap();
        let foot = robot.contact_id("LFoot").unwrap();
        let at = kin.world_from_frame(robot.contact(foot).frame).translation.vector;
        let label = WaypointLabel {
            kind: WaypointKind::KeyFrame,
            state: 0,
        };
        Motion {
            schema_version: Default::default(),
            robot: robot.profile.name.clone(),
            duration: 1.0,
            initial_configuration: NamedConfiguration {
                base,
                joints: names.into_iter().zip(joints).collect(),
            },
            trajectory,
            base: vec![base, base],
            labels: vec![label, label],
            contact_phases: vec![SupportInterval {
                contact: "LFoot".into(),
                surface: "ground".into(),
                start: 0.0,
                end: 1.0,
                position: at.into(),
            }],
        }
    }

    #[test]
    fn the_obstacle_scan_measures_a_sinking_robot_and_an_approaching_box() {
        let (robot, scene) = robot_and_scene();
        let ctx = PlanningContext::new(&robot, &scene).unwrap();
        let mut data = Data::new(&robot.model);
        let scan = |data: &mut Data, shift: Vec3| {
            let q = home_shifted(&robot, shift);
            let kin = forward_kinematics(&robot.model, data, &q).unwrap();
            let mut report = ValidationReport::empty(1, 100.0);
            check_obstacles(&mut report, &ctx, &kin, &[], 0.0);
            report
        };
        let standing = scan(&mut data, Vec3::zeros());
        // Sunk 4 mm into the ground, the deepest link goes 4 mm deeper: a pure vertical move.
        let sunk = scan(&mut data, Vec3::new(0.0, 0.0, -0.004));
        assert!(
            (sunk.max_penetration.value - standing.max_penetration.value.max(0.0) - 0.004).abs() < 1e-9,
            "{:?} then {:?}",
            standing.max_penetration,
            sunk.max_penetration
        );
        assert!(
            sunk.max_penetration.what.ends_with("/ ground"),
            "{:?}",
            sunk.max_penetration
        );
        // Lifted clear of the ground, and 5 cm nearer the box: its clearance shrinks by 5 cm.
        let (far, near) = (
            scan(&mut data, Vec3::new(0.0, 0.0, 0.01)),
            scan(&mut data, Vec3::new(0.05, 0.0, 0.01)),
        );
        assert_eq!(far.max_penetration.value, 0.0, "{:?}", far.max_penetration);
        assert!(far.min_clearance.value < CHECKED_DISTANCE, "{:?}", far.min_clearance);
        assert!(
            (far.min_clearance.value - near.min_clearance.value - 0.05).abs() < 1e-9,
            "{:?} then {:?}",
            far.min_clearance,
            near.min_clearance
        );
        // Links in contact are judged by the contact tolerance instead, and keep no clearance.
        let kin = forward_kinematics(
            &robot.model,
            &mut data,
            &home_shifted(&robot, Vec3::new(0.0, 0.0, -0.004)),
        )
        .unwrap();
        let every_body: Vec<BodyId> = (0..robot.model.bodies.len()).map(BodyId).collect();
        let mut touching = ValidationReport::empty(1, 100.0);
        check_obstacles(&mut touching, &ctx, &kin, &every_body, 0.0);
        assert_eq!(touching.max_penetration.value, 0.0);
        assert_eq!(touching.max_contact_penetration.value, sunk.max_penetration.value);
        assert_eq!(touching.min_clearance.value, f64::INFINITY);
    }

    #[test]
    fn a_sole_that_moves_slips_by_its_move_and_the_support_polygon_moves_with_it() {
        let (robot, scene) = robot_and_scene();
        let ctx = PlanningContext::new(&robot, &scene).unwrap();
        let motion = standing_motion(&robot);
        let resolved = resolve(&ctx, &motion, &ValidationSettings::default()).unwrap();
        let mut data = Data::new(&robot.model);
        let supports = |data: &mut Data, shift: Vec3| {
            let kin = forward_kinematics(&robot.model, data, &home_shifted(&robot, shift)).unwrap();
            let mut report = ValidationReport::empty(1, 100.0);
            let mut rolling = vec![None; 1];
            check_supports(&mut report, &ctx, &motion, &resolved.phases, &kin, &mut rolling, 0.5);
            report
        };
        let (held, moved) = (
            supports(&mut data, Vec3::zeros()),
            supports(&mut data, Vec3::new(0.01, 0.0, 0.0)),
        );
        assert!(held.max_contact_slip.value < 1e-12, "{:?}", held.max_contact_slip);
        assert!(
            (moved.max_contact_slip.value - 0.01).abs() < 1e-12,
            "{:?}",
            moved.max_contact_slip
        );
        assert_eq!(moved.max_contact_slip.what, "LFoot");
        // A rigid move carries the CoM and the polygon together; standing on one sole at home,
        // the CoM is between the feet, outside the left sole.
        assert!((held.min_com_margin.value - moved.min_com_margin.value).abs() < 1e-12);
        assert!(held.min_com_margin.value < 0.0, "{:?}", held.min_com_margin);
        // Outside its phase a support is not judged.
        let kin = forward_kinematics(
            &robot.model,
            &mut data,
            &home_shifted(&robot, Vec3::new(0.01, 0.0, 0.0)),
        )
        .unwrap();
        let mut report = ValidationReport::empty(1, 100.0);
        check_supports(&mut report, &ctx, &motion, &resolved.phases, &kin, &mut [None], 1.5);
        assert_eq!(report.max_contact_slip.value, 0.0);
    }

    #[test]
    fn the_bodies_beside_a_support_may_touch_during_its_segment() {
        let (robot, scene) = robot_and_scene();
        let ctx = PlanningContext::new(&robot, &scene).unwrap();
        let motion = standing_motion(&robot);
        let resolved = resolve(&ctx, &motion, &ValidationSettings::default()).unwrap();
        let touching = touching_bodies(&ctx, &motion, &resolved.phases, 0.5);
        let model = &robot.model;
        let foot = model
            .frame(robot.contact(robot.contact_id("LFoot").unwrap()).frame)
            .body;
        assert!(touching.contains(&foot));
        assert!(
            touching.iter().all(|&b| tree_neighbours(model, foot, b)),
            "{touching:?}"
        );
        assert!(touching.iter().any(|&b| b != foot), "its neighbours too");
        let right = model
            .frame(robot.contact(robot.contact_id("RFoot").unwrap()).frame)
            .body;
        assert!(!touching.contains(&right));
    }

    #[test]
    fn each_figure_fails_just_beyond_its_limit_and_passes_at_it() {
        let settings = ValidationSettings::default();
        let at_limit = |over: f64| {
            let mut r = ValidationReport::empty(1, 100.0);
            r.min_com_margin = Extreme::new(0.01);
            r.min_clearance = Extreme::new(0.01);
            r.max_velocity = Extreme {
                value: settings.max_velocity * (1.0 + over),
                time: 2.0,
                what: "LKneeSag".into(),
            };
            r.max_contact_slip = Extreme::new(settings.max_contact_slip + over);
            r.max_penetration = Extreme::new(settings.penetration + over);
            r.max_contact_penetration = Extreme::new(settings.contact_penetration + over);
            r.max_self_penetration = Extreme::new(settings.penetration + over);
            r.max_off_surface = Extreme::new(settings.off_surface + over);
            judge(&mut r, &settings);
            r
        };
        let ok = at_limit(0.0);
        assert!(ok.passed && ok.failures.is_empty(), "{:?}", ok.failures);
        let bad = at_limit(1e-6);
        assert!(!bad.passed);
        assert_eq!(bad.failures.len(), 6, "{:?}", bad.failures);
        assert!(bad.failures[0].starts_with("joint LKneeSag at"), "{:?}", bad.failures);
        let mut outside = ValidationReport::empty(1, 100.0);
        outside.min_com_margin = Extreme::new(-1e-4);
        judge(&mut outside, &settings);
        assert_eq!(outside.failures.len(), 1, "{:?}", outside.failures);
        assert!(outside.failures[0].contains("outside the support polygon"));
    }
}
