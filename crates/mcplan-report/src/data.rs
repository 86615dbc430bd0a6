//! Everything the page shows, as one serializable value: the robot's joint tree and meshes, the
//! scene, the sampled motions and the plots.

use mcplan_model::math::Iso3;
use mcplan_model::shape::Geometry;
use mcplan_model::{JointId, JointKind, RootJoint};
use mcplan_robot::Robot;
use mcplan_sim::{ContactLoss, ContactRecord, LandingWait, SimulationReport, UnplannedContact};
use mcplan_trajectory::{SupportInterval, WaypointKind};
use nalgebra::UnitQuaternion;
use serde::Serialize;

use crate::encode::Packed;
use crate::mesh::{CompactMesh, compact};
use crate::playback::{self, Samples};
use crate::plots::{self, Arrays, Plot};
use crate::{ReportError, ReportInputs, ReportSettings};

/// A placement: position (m) and quaternion `[x, y, z, w]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Placement {
    /// Position (m).
    pub position: [f64; 3],
    /// Orientation.
    pub quaternion_xyzw: [f64; 4],
}

impl From<&Iso3> for Placement {
    fn from(iso: &Iso3) -> Self {
        let q = UnitQuaternion::from_rotation_matrix(&iso.rotation);
        Self {
            position: iso.translation.vector.into(),
            quaternion_xyzw: [q.i, q.j, q.k, q.w],
        }
    }
}

/// The joint that moves a body.
#[derive(Serialize)]
pub struct JointData {
    /// Its name.
    pub name: String,
    /// `revolute` (and continuous) or `prismatic`.
    pub kind: &'static str,
    /// Axis in the joint frame.
    pub axis: [f64; 3],
    /// The joint frame in the parent body's frame.
    pub origin: Placement,
    /// Its entry of `q`.
    pub q_index: usize,
}

/// A body of the joint tree.
#[derive(Serialize)]
pub struct BodyData {
    /// The URDF link that starts it.
    pub name: String,
    /// Parent body (`None` for the root).
    pub parent: Option<usize>,
    /// The joint moving it (`None` for the root).
    pub joint: Option<JointData>,
}

/// A visual's geometry.
#[derive(Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ShapeData {
    /// A compacted triangle mesh.
    Mesh(CompactMesh),
    /// A box of these full sizes (m).
    Box {
        /// Sizes.
        size: [f64; 3],
    },
    /// A sphere.
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// A cylinder (`capsule: false`) or a capsule along z.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Length of the axis (m).
        length: f64,
        /// Rounded ends.
        capsule: bool,
    },
}

/// A visual placed on a body.
#[derive(Serialize)]
pub struct VisualData {
    /// The body.
    pub body: usize,
    /// In the body frame.
    pub origin: Placement,
    /// Colour.
    pub rgba: [f64; 4],
    /// Shape.
    pub shape: ShapeData,
}

/// A contact point of the robot's profile.
#[derive(Serialize)]
pub struct ContactData {
    /// Its name (`LHand` …): the page's scene graph names its frame `contact:NAME`.
    pub name: String,
    /// The body it is on.
    pub body: usize,
    /// Its frame in the body frame.
    pub origin: Placement,
    /// The sphere's radius (m; 0 for a surface contact).
    pub radius: f64,
}

/// The robot as the page builds it: FK from the joint tree.
#[derive(Serialize)]
pub struct RobotData {
    /// Profile name.
    pub name: String,
    /// Length of `q`.
    pub nq: usize,
    /// Whether `q` starts with a free-flyer (position, quaternion x y z w).
    pub floating: bool,
    /// Bodies, parents first.
    pub bodies: Vec<BodyData>,
    /// Visual shapes.
    pub visuals: Vec<VisualData>,
    /// Contact points.
    pub contacts: Vec<ContactData>,
}

/// A box of the scene.
#[derive(Serialize)]
pub struct ObstacleData {
    /// Name.
    pub name: String,
    /// Centre (m).
    pub center: [f64; 3],
    /// Full sizes (m).
    pub size: [f64; 3],
    /// Rotation about z (rad).
    pub yaw: f64,
}

/// The scene.
#[derive(Serialize)]
pub struct SceneData {
    /// Ground height (m).
    pub ground_height: f64,
    /// Boxes.
    pub obstacles: Vec<ObstacleData>,
}

/// A sampled motion (indices into the report's arrays).
#[derive(Serialize)]
pub struct Playback {
    /// Samples.
    pub count: usize,
    /// Times (f64).
    pub times: usize,
    /// `count × nq` configurations (f32).
    pub q: usize,
    /// `count × 3` CoM positions (f32).
    pub com: usize,
    /// `count + 1` offsets into `polygon_xy` of each sample's support polygon (plan only).
    pub polygon_offsets: Option<usize>,
    /// Polygon vertices, x y per vertex (f32; plan only).
    pub polygon_xy: Option<usize>,
}

/// The simulated execution.
#[derive(Serialize)]
pub struct SimulationData {
    /// The simulated configurations (absent when the report holds none).
    pub playback: Option<Playback>,
    /// Touching intervals.
    pub contacts: Vec<ContactRecord>,
    /// Planned supports lost.
    pub losses: Vec<ContactLoss>,
    /// Contacts no plan explains.
    pub unplanned: Vec<UnplannedContact>,
    /// The plan clock's waits: plan time = simulation time less the waits so far.
    pub waits: Vec<LandingWait>,
    /// The planned phases on the simulation's clock.
    pub planned_phases: Vec<SupportInterval>,
    /// One line.
    pub outcome: String,
    /// Climb succeeded.
    pub success: bool,
    /// Engine.
    pub engine: String,
}

/// A key-frame to jump to.
#[derive(Serialize)]
pub struct KeyFrameMark {
    /// Contact-sequence state.
    pub state: usize,
    /// Time on the plan's clock (s).
    pub time: f64,
}

/// A transition move's fitted ellipse (eq. 4.28) over the move's time span.
#[derive(Serialize)]
pub struct EllipseSpan {
    /// Start (plan clock, s).
    pub start: f64,
    /// End (plan clock, s).
    pub end: f64,
    /// Centre (world x, y).
    pub center: [f64; 2],
    /// Semi-axes (m), major first.
    pub semi_axes: [f64; 2],
    /// Major axis from world x (rad).
    pub angle: f64,
    /// The supports Csup.
    pub supports: Vec<String>,
}

/// Everything the page shows.
#[derive(Serialize)]
pub struct ReportData {
    /// Title.
    pub title: String,
    /// Lines of the header (validation and simulation outcomes).
    pub summary: Vec<String>,
    /// The robot.
    pub robot: RobotData,
    /// The scene.
    pub scene: SceneData,
    /// Duration of the planned motion (s).
    pub duration: f64,
    /// The planned motion.
    pub plan: Playback,
    /// The planned contact phases (plan clock).
    pub phases: Vec<SupportInterval>,
    /// The simulation, if any.
    pub simulation: Option<SimulationData>,
    /// The key-frames of the motion.
    pub keyframes: Vec<KeyFrameMark>,
    /// The transitions' ellipses.
    pub ellipses: Vec<EllipseSpan>,
    /// Numeric arrays, base64.
    pub arrays: Arrays,
    /// Plots.
    pub plots: Vec<Plot>,
}

/// The robot's joint tree, visuals and contact points for the page.
pub fn robot_data(robot: &Robot, visuals: &[mcplan_model::VisualShape], max_triangles: usize) -> RobotData {
    let model = &robot.model;
    let bodies = model
        .bodies
        .iter()
        .enumerate()
        .map(|(b, body)| BodyData {
            name: body.name.clone(),
            parent: body.parent.map(|p| p.0),
            joint: (b > 0).then(|| {
                let j = &model.joints[b - 1];
                JointData {
                    name: j.name.clone(),
                    kind: if j.kind == JointKind::Prismatic {
                        "prismatic"
                    } else {
                        "revolute"
                    },
                    axis: j.axis.into(),
                    origin: (&j.parent_from_joint).into(),
                    q_index: model.q_index(JointId(b - 1)),
                }
            }),
        })
        .collect();
    let visuals = visuals
        .iter()
        .filter_map(|v| {
            let shape = match &v.geometry {
                Geometry::Mesh { vertices, triangles } => ShapeData::Mesh(compact(vertices, triangles, max_triangles)?),
                Geometry::Box { half_extents } => ShapeData::Box {
                    size: (2.0 * half_extents).into(),
                },
                Geometry::Sphere { radius } => ShapeData::Sphere { radius: *radius },
                Geometry::Cylinder { radius, half_length } => ShapeData::Cylinder {
                    radius: *radius,
                    length: 2.0 * half_length,
                    capsule: false,
                },
                Geometry::Capsule { radius, half_length } => ShapeData::Cylinder {
                    radius: *radius,
                    length: 2.0 * half_length,
                    capsule: true,
                },
            };
            Some(VisualData {
                body: v.body.0,
                origin: (&v.body_from_shape).into(),
                rgba: v.rgba.unwrap_or([0.6, 0.6, 0.65, 1.0]),
                shape,
            })
        })
        .collect();
    let contacts = robot
        .contacts
        .iter()
        .map(|c| {
            let f = model.frame(c.frame);
            ContactData {
                name: c.name.clone(),
                body: f.body.0,
                origin: (&f.body_from_frame).into(),
                radius: c.radius,
            }
        })
        .collect();
    RobotData {
        name: robot.profile.name.clone(),
        nq: model.nq(),
        floating: model.root == RootJoint::FreeFlyer,
        bodies,
        visuals,
        contacts,
    }
}

/// Adds a sampled motion's arrays.
fn pack_playback(robot: &Robot, samples: &Samples, arrays: &mut Arrays) -> Result<Playback, ReportError> {
    let flat: Vec<f64> = samples.q.iter().flat_map(|q| q.iter().copied()).collect();
    let com: Vec<f64> = playback::centres_of_mass(robot, samples)?
        .into_iter()
        .flatten()
        .collect();
    Ok(Playback {
        count: samples.times.len(),
        times: arrays.push(Packed::f64(&samples.times)),
        q: arrays.push(Packed::f32(&flat)),
        com: arrays.push(Packed::f32(&com)),
        polygon_offsets: None,
        polygon_xy: None,
    })
}

/// The key-frames' times: the knot of each key-frame waypoint.
fn keyframe_marks(inputs: &ReportInputs) -> Vec<KeyFrameMark> {
    let m = inputs.motion;
    m.labels
        .iter()
        .zip(&m.trajectory.knots)
        .filter(|(l, _)| l.kind == WaypointKind::KeyFrame)
        .map(|(l, &time)| KeyFrameMark { state: l.state, time })
        .collect()
}

/// Each transition move's ellipse over the knots of its waypoints.
fn ellipses(inputs: &ReportInputs) -> Vec<EllipseSpan> {
    let knots = &inputs.motion.trajectory.knots;
    let Some(transitions) = inputs.transitions else {
        return Vec::new();
    };
    transitions
        .iter()
        .flat_map(|t| &t.moves)
        .filter_map(|m| {
            let e = m.ellipse?;
            let [first, last] = m.waypoints;
            Some(EllipseSpan {
                start: *knots.get(first)?,
                end: *knots.get(last)?,
                center: e.center,
                semi_axes: e.semi_axes,
                angle: e.angle,
                supports: m.supports.clone(),
            })
        })
        .collect()
}

/// The header lines.
fn summary(inputs: &ReportInputs) -> Vec<String> {
    let mut lines = vec![format!(
        "{}: {:.1} s of motion, {} postures, {} contact phases",
        inputs.robot.profile.name,
        inputs.motion.duration,
        inputs.motion.trajectory.waypoints.len(),
        inputs.motion.contact_phases.len()
    )];
    if let Some(k) = inputs.keyframes {
        lines.push(format!(
            "key-frames: {} of {} stable",
            k.stable().count(),
            k.states.len()
        ));
    }
    if let Some(v) = inputs.validation {
        let verdict = if v.passed {
            "passed".to_string()
        } else {
            format!("FAILED: {}", v.failures.join("; "))
        };
        lines.push(format!(
            "validation at {} Hz: {verdict}; min CoM margin {:.4} m at {:.2} s",
            v.rate_hz, v.min_com_margin.value, v.min_com_margin.time
        ));
    }
    match inputs.simulation {
        Some(r) => lines.push(format!("simulation ({}): {}", r.engine, r.outcome)),
        None => lines.push("not simulated".into()),
    }
    lines
}

/// The simulated joints' error against the plan (plan clock shifted by the waits), per joint
/// of the model, at the simulated samples.
fn joint_errors(inputs: &ReportInputs, sim: &Samples, waits: &[LandingWait]) -> Result<Vec<Vec<f64>>, ReportError> {
    let model = &inputs.robot.model;
    let plan_times: Vec<f64> = sim.times.iter().map(|&t| playback::plan_time(t, waits)).collect();
    let planned = playback::planned(inputs.robot, inputs.motion, &plan_times)?;
    Ok((0..model.joints.len())
        .map(|j| {
            let i = model.q_index(JointId(j));
            planned.q.iter().zip(&sim.q).map(|(p, s)| p[i] - s[i]).collect()
        })
        .collect())
}

/// The simulation's data and plots.
fn simulation(
    inputs: &ReportInputs,
    r: &SimulationReport,
    settings: &ReportSettings,
    arrays: &mut Arrays,
    plots_out: &mut Vec<Plot>,
) -> Result<SimulationData, ReportError> {
    let robot = inputs.robot;
    let playback = if r.configurations.is_empty() {
        None
    } else {
        let samples = playback::simulated(robot, &r.series.time, &r.configurations, settings.rate_hz)?;
        let packed = pack_playback(robot, &samples, arrays)?;
        let errors = joint_errors(inputs, &samples, &r.landing_waits)?;
        let names: Vec<String> = robot.model.joints.iter().map(|j| j.name.clone()).collect();
        plots_out.push(plots::joint_errors(&names, packed.times, &errors, arrays));
        Some(packed)
    };
    Ok(SimulationData {
        playback,
        contacts: r.contacts.clone(),
        losses: r.contact_losses.clone(),
        unplanned: r.unplanned_contacts.clone(),
        waits: r.landing_waits.clone(),
        planned_phases: r.planned_phases.clone(),
        outcome: r.outcome.clone(),
        success: r.success,
        engine: r.engine.clone(),
    })
}

/// The report's data from its inputs.
pub fn report_data(inputs: &ReportInputs, settings: &ReportSettings) -> Result<ReportData, ReportError> {
    settings.validate()?;
    inputs
        .motion
        .validate()
        .map_err(|e| ReportError::Mismatch(e.to_string()))?;
    let robot = inputs.robot;
    if inputs.motion.robot != robot.profile.name {
        return Err(ReportError::Mismatch(format!(
            "the motion is for robot {:?}, not {:?}",
            inputs.motion.robot, robot.profile.name
        )));
    }
    if let Some(b) = inputs.visuals.iter().find(|v| v.body.0 >= robot.model.bodies.len()) {
        return Err(ReportError::Mismatch(format!(
            "visual of link {:?} is on no body of the robot",
            b.link
        )));
    }
    let mut arrays = Arrays::default();
    let times = playback::sample_times(inputs.motion.duration, settings.rate_hz);
    let samples = playback::planned(robot, inputs.motion, &times)?;
    let supports = playback::planned_supports(robot, inputs.scene, inputs.motion, &samples)?;
    let mut plan = pack_playback(robot, &samples, &mut arrays)?;
    let mut offsets = vec![0u32];
    let mut xy = Vec::new();
    for p in &supports.polygons {
        xy.extend(p.iter().flatten());
        offsets.push((xy.len() / 2) as u32);
    }
    plan.polygon_offsets = Some(arrays.push(Packed::indices(&offsets)));
    plan.polygon_xy = Some(arrays.push(Packed::f32(&xy)));

    let mut plots = Vec::new();
    if let Some(k) = inputs.keyframes {
        plots.push(plots::keyframes(k, &mut arrays));
    }
    let sim_time = inputs.simulation.map(|r| (r, arrays.push(Packed::f64(&r.series.time))));
    plots.push(plots::com_margin(
        plan.times,
        &supports.com_margin,
        sim_time,
        &mut arrays,
    ));
    plots.push(plots::contact_timeline(
        &inputs.motion.contact_phases,
        inputs.simulation,
    ));
    let simulation = match sim_time {
        Some((r, time)) => {
            if !r.contact_forces.names.is_empty() {
                plots.push(plots::forces(r, time, &mut arrays));
            }
            plots.push(plots::base_errors(r, time, &mut arrays));
            plots.extend(plots::joint_bars(r));
            Some(simulation(inputs, r, settings, &mut arrays, &mut plots)?)
        }
        None => None,
    };
    let scene = SceneData {
        ground_height: inputs.scene.ground.height,
        obstacles: inputs
            .scene
            .obstacles
            .iter()
            .map(|o| ObstacleData {
                name: o.name.clone(),
                center: o.center,
                size: o.size,
                yaw: o.yaw,
            })
            .collect(),
    };
    Ok(ReportData {
        title: inputs.title.to_string(),
        summary: summary(inputs),
        robot: robot_data(robot, inputs.visuals, settings.max_mesh_triangles),
        scene,
        duration: inputs.motion.duration,
        plan,
        phases: inputs.motion.contact_phases.clone(),
        simulation,
        keyframes: keyframe_marks(inputs),
        ellipses: ellipses(inputs),
        arrays,
        plots,
    })
}
