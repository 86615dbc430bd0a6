//! The robot model and scene as an MJCF document: what the MuJoCo engine loads, and what
//! `mcplan export --mjcf` writes (with the plan's key-frames as `<key>`s) for a MuJoCo user.
//! Part of the default build: writing MJCF needs no MuJoCo.

use std::fmt::Write;

use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::shape::{CollisionShape, Geometry};
use mcplan_model::{BodyId, JointId, Model, RootJoint};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use nalgebra::{DVector, UnitQuaternion};

use crate::control::ControllerLaws;
use crate::engine::Solid;
use crate::{Actuation, SimError, SimulationSettings};

fn err(reason: impl Into<String>) -> SimError {
    SimError::Build {
        engine: "mujoco",
        reason: reason.into(),
    }
}

/// A named configuration of the model written as an MJCF `<key>`.
#[derive(Clone, Debug, PartialEq)]
pub struct MjcfKey {
    /// The key's name.
    pub name: String,
    /// Its time (s), e.g. when the motion reaches it.
    pub time: f64,
    /// The configuration `q` in the model's convention (DESIGN.md §2).
    pub q: DVector<f64>,
}

/// The robot (with the simulation's collision shapes, masses, armature and the controllers'
/// joint damping), the scene and `keys` as an MJCF document, the robot placed at `q`.
pub fn mjcf_document(
    robot: &Robot,
    scene: &Scene,
    q: &DVector<f64>,
    settings: &SimulationSettings,
    keys: &[MjcfKey],
) -> Result<String, SimError> {
    let damping = joint_damping(robot, settings)?;
    let shapes = crate::engine::simulated_shapes(robot, settings.collision_geometry);
    write(&robot.model, &shapes, scene, q, settings, &damping, keys)
}

/// Each joint's damping in the model (N·m·s/rad): the controller's, which `implicitfast`
/// then treats implicitly; none with [`Actuation::Explicit`]. Checks the settings and model.
pub(crate) fn joint_damping(robot: &Robot, settings: &SimulationSettings) -> Result<Vec<f64>, SimError> {
    settings.validate()?;
    crate::rapier::check_model(&robot.model)?;
    let laws = ControllerLaws::new(robot, settings)?;
    Ok((0..robot.model.joints.len())
        .map(|j| match settings.actuation {
            Actuation::Implicit => laws.damping(JointId(j)),
            Actuation::Explicit => 0.0,
        })
        .collect())
}

/// The names of MuJoCo's `qpos` entries of the written model, in order: for a free-flying
/// root `root_x, root_y, root_z, root_qw, root_qx, root_qy, root_qz` (MuJoCo's quaternion is
/// w first), then the joints under their model names in model order (the MJCF's body tree is
/// the model's, depth first).
pub fn mjcf_qpos_names(model: &Model) -> Vec<String> {
    let mut names = Vec::with_capacity(model.nq());
    if model.root == RootJoint::FreeFlyer {
        names.extend(["root_x", "root_y", "root_z", "root_qw", "root_qx", "root_qy", "root_qz"].map(String::from));
    }
    names.extend(model.joints.iter().map(|j| j.name.clone()));
    names
}

/// `q` (DESIGN.md §2: base position, quaternion x y z w, joints) as MuJoCo's `qpos` of the
/// written model, ordered as [`mjcf_qpos_names`].
pub fn mjcf_qpos(model: &Model, q: &DVector<f64>) -> Vec<f64> {
    let mut qpos: Vec<f64> = q.iter().copied().collect();
    if model.root == RootJoint::FreeFlyer && qpos.len() >= 7 {
        let w = qpos[6];
        qpos.copy_within(3..6, 4);
        qpos[3] = w;
    }
    qpos
}

/// MJCF name of model body `b`.
pub(crate) fn body_name(b: usize) -> String {
    format!("body{b}")
}

/// MJCF name of a scene solid (`solid0` the ground, `solid{k + 1}` obstacle `k`).
pub(crate) fn solid_name(solid: Solid) -> String {
    format!("solid{}", solid.index())
}

fn v3(v: &Vec3) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

/// `pos` and `quat` (MuJoCo's w x y z) of a placement.
fn placement(iso: &Iso3) -> String {
    let q = UnitQuaternion::from_rotation_matrix(&iso.rotation);
    format!(
        "pos=\"{}\" quat=\"{} {} {} {}\"",
        v3(&iso.translation.vector),
        q.w,
        q.i,
        q.j,
        q.k
    )
}

/// Robot geoms collide only with scene geoms (contype 1 / conaffinity 2 against 2 / 1), and
/// carry no friction of their own: MuJoCo takes the larger coefficient of a pair, so the
/// scene's decides.
const ROBOT_GEOM: &str = "contype=\"1\" conaffinity=\"2\" friction=\"0 0.005 0.0001\"";

/// Smallest mass and principal inertia given to a body (as in the rapier backend).
const MIN_MASS: f64 = 1e-4;
const MIN_INERTIA: f64 = 1e-8;

fn write(
    model: &Model,
    shapes: &[&[CollisionShape]],
    scene: &Scene,
    q: &DVector<f64>,
    settings: &SimulationSettings,
    damping: &[f64],
    keys: &[MjcfKey],
) -> Result<String, SimError> {
    if q.len() != model.nq() {
        return Err(err(format!(
            "configuration has {} entries, the model {}",
            q.len(),
            model.nq()
        )));
    }
    let mut x = String::new();
    let w = |e: std::fmt::Error| err(e.to_string());
    writeln!(x, "<mujoco model=\"{}\">", model.name.replace('"', "'")).map_err(w)?;
    // Masses and inertias are the URDF's, never from geoms; balanceinertia only fixes URDF
    // inertias that violate the triangle inequality (none on COMAN).
    writeln!(
        x,
        "<compiler angle=\"radian\" inertiafromgeom=\"false\" balanceinertia=\"true\"/>"
    )
    .map_err(w)?;
    writeln!(
        x,
        "<option timestep=\"{}\" gravity=\"0 0 {}\" integrator=\"implicitfast\" iterations=\"{}\"/>",
        settings.timestep(),
        -mcplan_model::GRAVITY,
        settings.solver_iterations.max(10)
    )
    .map_err(w)?;
    // Mesh collision shapes as assets: MuJoCo collides a mesh geom as its convex hull.
    let meshes: Vec<(usize, usize, &Vec<Vec3>)> = shapes
        .iter()
        .enumerate()
        .flat_map(|(b, list)| {
            list.iter().enumerate().filter_map(move |(k, s)| match &s.geometry {
                Geometry::Mesh { vertices, .. } => Some((b, k, vertices)),
                _ => None,
            })
        })
        .collect();
    if !meshes.is_empty() {
        writeln!(x, "<asset>").map_err(w)?;
        for (b, k, vertices) in meshes {
            let list: Vec<String> = vertices.iter().map(v3).collect();
            writeln!(x, "<mesh name=\"{}\" vertex=\"{}\"/>", mesh_name(b, k), list.join(" ")).map_err(w)?;
        }
        writeln!(x, "</asset>").map_err(w)?;
    }
    writeln!(x, "<worldbody>").map_err(w)?;
    writeln!(
        x,
        "<geom name=\"{}\" type=\"box\" size=\"100 100 1\" pos=\"0 0 {}\" friction=\"{} 0.005 0.0001\" contype=\"2\" conaffinity=\"1\"/>",
        solid_name(Solid::Ground),
        scene.ground.height - 1.0,
        scene.ground.friction
    )
    .map_err(w)?;
    for (k, o) in scene.obstacles.iter().enumerate() {
        writeln!(
            x,
            "<geom name=\"{}\" type=\"box\" size=\"{}\" {} friction=\"{} 0.005 0.0001\" contype=\"2\" conaffinity=\"1\"/>",
            solid_name(Solid::Obstacle(k)),
            v3(&o.half_extents()),
            placement(&o.world_from_box()),
            o.friction
        )
        .map_err(w)?;
    }
    let base = mcplan_model::configuration::base_pose(model, q);
    write_body(&mut x, model, shapes, BodyId(0), &base, settings, damping)?;
    writeln!(x, "</worldbody>").map_err(w)?;
    write_keys(&mut x, model, keys)?;
    writeln!(x, "</mujoco>").map_err(w)?;
    Ok(x)
}

/// `<keyframe>` with one `<key>` per configuration (none when `keys` is empty).
fn write_keys(x: &mut String, model: &Model, keys: &[MjcfKey]) -> Result<(), SimError> {
    if keys.is_empty() {
        return Ok(());
    }
    let w = |e: std::fmt::Error| err(e.to_string());
    writeln!(x, "<keyframe>").map_err(w)?;
    for k in keys {
        if k.q.len() != model.nq() || !k.q.iter().all(|v| v.is_finite()) || !k.time.is_finite() {
            return Err(err(format!(
                "key {:?} has {} entries (the model {}) or a non-finite value",
                k.name,
                k.q.len(),
                model.nq()
            )));
        }
        let qpos: Vec<String> = mjcf_qpos(model, &k.q).iter().map(f64::to_string).collect();
        writeln!(
            x,
            "<key name=\"{}\" time=\"{}\" qpos=\"{}\"/>",
            k.name.replace(['"', '<', '>', '&'], "_"),
            k.time,
            qpos.join(" ")
        )
        .map_err(w)?;
    }
    writeln!(x, "</keyframe>").map_err(w)?;
    Ok(())
}

/// MJCF name of the mesh of collision shape `k` of body `b`.
fn mesh_name(b: usize, k: usize) -> String {
    format!("mesh{b}_{k}")
}

fn write_body(
    x: &mut String,
    model: &Model,
    shapes: &[&[CollisionShape]],
    b: BodyId,
    parent_from_body: &Iso3,
    settings: &SimulationSettings,
    damping: &[f64],
) -> Result<(), SimError> {
    let w = |e: std::fmt::Error| err(e.to_string());
    let body = &model.bodies[b.0];
    writeln!(x, "<body name=\"{}\" {}>", body_name(b.0), placement(parent_from_body)).map_err(w)?;
    if b.0 == 0 {
        writeln!(x, "<freejoint name=\"root\"/>").map_err(w)?;
    } else {
        let k = b.0 - 1;
        let j = &model.joints[k];
        let range = if j.kind == mcplan_model::JointKind::Revolute && j.lower.is_finite() && j.upper.is_finite() {
            format!("limited=\"true\" range=\"{} {}\"", j.lower, j.upper)
        } else {
            "limited=\"false\"".into()
        };
        writeln!(
            x,
            "<joint name=\"{}\" type=\"hinge\" axis=\"{}\" {range} armature=\"{}\" damping=\"{}\"/>",
            j.name.replace('"', "'"),
            v3(&j.axis),
            settings.armature,
            damping[k]
        )
        .map_err(w)?;
    }
    let i = &body.inertia;
    let r = &i.rotational;
    writeln!(
        x,
        "<inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
        v3(&i.com),
        i.mass.max(MIN_MASS),
        r[(0, 0)].max(MIN_INERTIA),
        r[(1, 1)].max(MIN_INERTIA),
        r[(2, 2)].max(MIN_INERTIA),
        r[(0, 1)],
        r[(0, 2)],
        r[(1, 2)]
    )
    .map_err(w)?;
    for (k, s) in shapes[b.0].iter().enumerate() {
        let shape = match &s.geometry {
            Geometry::Box { half_extents } => format!("type=\"box\" size=\"{}\"", v3(half_extents)),
            Geometry::Sphere { radius } => format!("type=\"sphere\" size=\"{radius}\""),
            Geometry::Capsule { radius, half_length } => format!("type=\"capsule\" size=\"{radius} {half_length}\""),
            Geometry::Cylinder { radius, half_length } => {
                format!("type=\"cylinder\" size=\"{radius} {half_length}\"")
            }
            Geometry::Mesh { .. } => format!("type=\"mesh\" mesh=\"{}\"", mesh_name(b.0, k)),
        };
        writeln!(
            x,
            "<geom {shape} {} {ROBOT_GEOM} density=\"0\"/>",
            placement(&s.body_from_shape)
        )
        .map_err(w)?;
    }
    for (k, j) in model.joints.iter().enumerate() {
        if j.parent == b {
            write_body(x, model, shapes, BodyId(k + 1), &j.parent_from_joint, settings, damping)?;
        }
    }
    writeln!(x, "</body>").map_err(w)?;
    Ok(())
}
