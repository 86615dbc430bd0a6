//! The simulator interface: what the controllers and the report need from a physics engine,
//! so a second engine (MuJoCo, DESIGN.md §6) fits behind the same [`simulate`](crate::simulate).
//!
//! The interface speaks the [`mcplan_model::Model`] conventions (DESIGN.md §2): a
//! configuration `q` is `[base position, base quaternion xyzw, joints…]` with joints in
//! model order, bodies are [`BodyId`]s, and every vector is nalgebra.

use mcplan_model::BodyId;
use mcplan_model::math::Vec3;
use nalgebra::DVector;

use crate::SimError;

/// What one joint's actuator is told for the next step:
/// `τ = stiffness · (target − θ) − damping · θ̇ + torque`.
///
/// Engines that can integrate the stiffness and damping implicitly (rapier's multibody
/// springs and damping, MuJoCo's position actuators) do so: explicit PD with Kd = 20 at 1 kHz
/// diverges on the light links of a humanoid (DESIGN.md §7). An engine that cannot must treat
/// the two gains explicitly and rely on joint armature.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointCommand {
    /// Position gain (N·m/rad), ≥ 0.
    pub stiffness: f64,
    /// Velocity gain (N·m·s/rad), ≥ 0.
    pub damping: f64,
    /// Position the stiffness pulls toward (rad).
    pub target: f64,
    /// Explicit torque added on top (N·m): feed-forward, integral and desired-velocity terms.
    pub torque: f64,
}

impl JointCommand {
    /// The torque this command produces at joint position `theta` and velocity `theta_dot`
    /// (what the actuator delivers at the start of the step).
    pub fn torque_at(&self, theta: f64, theta_dot: f64) -> f64 {
        self.stiffness * (self.target - theta) - self.damping * theta_dot + self.torque
    }
}

/// A solid of the scene: the ground, or one of its obstacles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Solid {
    /// The ground.
    Ground,
    /// The scene's obstacle `k` (`scene.obstacles[k]`).
    Obstacle(usize),
}

impl Solid {
    /// The solid the engines number `index`: 0 the ground, `k + 1` obstacle `k` (their
    /// collider tags and MJCF geom names).
    pub(crate) fn from_index(index: usize) -> Self {
        match index {
            0 => Solid::Ground,
            k => Solid::Obstacle(k - 1),
        }
    }

    /// The engines' number of this solid (see [`Solid::from_index`]).
    pub(crate) fn index(self) -> usize {
        match self {
            Solid::Ground => 0,
            Solid::Obstacle(k) => k + 1,
        }
    }
}

/// A touching point between a robot body and a scene surface, as the engine sees it after a
/// step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EngineContact {
    /// The robot body.
    pub body: BodyId,
    /// The scene solid it touches.
    pub solid: Solid,
    /// World position of the contact point on the robot body (m).
    pub point: Vec3,
    /// Normal force the contact carried during the last step (N, ≥ 0).
    pub normal_force: f64,
}

/// Mass properties of a simulated body, in its body frame (for cross-checks against the URDF).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyMass {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vec3,
    /// Rotational inertia about the centre of mass, body axes (kg·m²).
    pub inertia: nalgebra::Matrix3<f64>,
}

/// A physics engine simulating one robot in one scene.
pub trait Engine {
    /// Short engine name for reports (`rapier`, `mujoco`).
    fn name(&self) -> &'static str;

    /// Integration step (s).
    fn timestep(&self) -> f64;

    /// Simulated time since the start (s).
    fn time(&self) -> f64;

    /// Writes the current configuration (length `model.nq()`) and joint velocities
    /// (length `model.joints.len()`).
    fn read_state(&self, q: &mut DVector<f64>, joint_velocity: &mut [f64]);

    /// Linear velocity of the base (world axes, m/s).
    fn base_linear_velocity(&self) -> Vec3;

    /// Sets the actuator commands for the next step, one per model joint.
    fn set_commands(&mut self, commands: &[JointCommand]);

    /// Applies a world force (N) at the centre of mass of `body` during the next step only.
    fn apply_force(&mut self, body: BodyId, force: Vec3);

    /// Advances one step.
    fn step(&mut self) -> Result<(), SimError>;

    /// Appends the robot–scene contacts after the last step to `out`.
    fn contacts(&self, out: &mut Vec<EngineContact>);

    /// World placement of `body`'s frame after the last step.
    fn body_pose(&self, body: BodyId) -> mcplan_model::math::Iso3;

    /// Mass properties the engine simulates for `body`.
    fn body_mass(&self, body: BodyId) -> BodyMass;
}

/// Per model body, the collision shapes an engine gives it under `geometry`
/// ([`CollisionGeometry`](crate::CollisionGeometry)).
pub(crate) fn simulated_shapes(
    robot: &mcplan_robot::Robot,
    geometry: crate::CollisionGeometry,
) -> Vec<&[mcplan_model::shape::CollisionShape]> {
    let model = &robot.model;
    let carriers: Vec<usize> = robot.contacts.iter().map(|c| model.frame(c.frame).body.0).collect();
    let parent = |b: usize| model.bodies[b].parent.map(|p| p.0);
    (0..model.bodies.len())
        .map(|b| {
            // Beside a contact: a tree neighbour of a body that carries one, carrying none.
            let beside =
                !carriers.contains(&b) && carriers.iter().any(|&c| parent(c) == Some(b) || parent(b) == Some(c));
            match &robot.exact_collisions {
                Some(exact) if geometry == crate::CollisionGeometry::MeshesBesideContacts && beside => &exact[b][..],
                _ => &model.bodies[b].collisions[..],
            }
        })
        .collect()
}
