//! The embedded engine: rapier3d-f64 with the robot as one multibody (reduced coordinates).
//!
//! Rapier's impulse joints make a humanoid collapse while only holding its pose (DESIGN.md
//! §6), so every robot joint is a multibody joint. The actuator PD is integrated implicitly
//! through rapier's multibody joint springs (`dt²K` on the mass-matrix diagonal) and joint
//! damping (`dt·D`), the rest of the torque is applied as a couple on the joint's two bodies.

mod build;
mod convert;

use mcplan_model::math::Vec3;
use mcplan_model::{BodyId, Model};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use nalgebra::DVector;
use rapier3d_f64::prelude::*;

use crate::engine::{BodyMass, Engine, EngineContact, JointCommand, Solid};
use crate::{Actuation, SimError, SimulationSettings};
use convert::{from_mat, from_pose, from_vec, to_vec};

/// Engine name in reports.
const NAME: &str = "rapier";

/// Collider user data: robot colliders carry `ROBOT_TAG | body`, scene ones `SCENE_TAG | solid`.
const ROBOT_TAG: u128 = 1 << 64;
const SCENE_TAG: u128 = 2 << 64;
const INDEX_MASK: u128 = (1 << 64) - 1;

/// Rapier's multibody coordinate of a revolute joint (angular x of the joint frame).
const REVOLUTE_COORD: usize = 3;

/// A robot and a scene in rapier.
pub struct RapierEngine {
    world: PhysicsWorld,
    /// The rigid body of every model body.
    bodies: Vec<RigidBodyHandle>,
    /// The multibody holding the robot.
    multibody: MultibodyIndex,
    /// For every model joint: the multibody link it moves and its index in the generalized
    /// velocity.
    links: Vec<(usize, usize)>,
    /// For every model joint: its axis in the child body frame.
    axes: Vec<Vec3>,
    /// For every model joint: the parent body.
    parents: Vec<BodyId>,
    /// Commands of the next step.
    commands: Vec<JointCommand>,
    /// External forces of the next step.
    forces: Vec<(BodyId, Vec3)>,
    /// Explicit joint torques of the step (a reused buffer).
    explicit: Vec<f64>,
    actuation: Actuation,
    /// A manifold point closer than this is a contact (m).
    contact_distance: f64,
    steps: u64,
    nq_base: usize,
    /// The root body's rapier frame in its model frame: a translation to its centre of mass
    /// (see `build`).
    root_offset: Vec3,
}

impl RapierEngine {
    /// Builds the robot at configuration `q` (at rest) in `scene`.
    pub fn new(
        robot: &Robot,
        scene: &Scene,
        q: &DVector<f64>,
        settings: &SimulationSettings,
    ) -> Result<Self, SimError> {
        build::build(robot, scene, q, settings)
    }

    fn model_nj(&self) -> usize {
        self.links.len()
    }

    /// The world placement of model body `b`'s frame.
    fn model_pose(&self, b: BodyId) -> mcplan_model::math::Iso3 {
        let pose = from_pose(self.world.bodies[self.bodies[b.0]].position());
        if b.0 == 0 {
            pose * mcplan_model::math::Iso3::from_parts((-self.root_offset).into(), Default::default())
        } else {
            pose
        }
    }
}

impl Engine for RapierEngine {
    fn name(&self) -> &'static str {
        NAME
    }

    fn timestep(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    fn time(&self) -> f64 {
        self.steps as f64 * self.timestep()
    }

    fn read_state(&self, q: &mut DVector<f64>, joint_velocity: &mut [f64]) {
        let base = self.model_pose(BodyId(0));
        let quat = nalgebra::UnitQuaternion::from_rotation_matrix(&base.rotation);
        q.fixed_rows_mut::<3>(0).copy_from(&base.translation.vector);
        let c = quat.as_ref().coords;
        q.fixed_rows_mut::<4>(3).copy_from(&c);
        let mb = &self.world.multibody_joints[self.multibody];
        let v = mb.generalized_velocity();
        for (j, &(link, dof)) in self.links.iter().enumerate() {
            q[self.nq_base + j] = mb.link(link).map_or(0.0, |l| l.joint.coords()[REVOLUTE_COORD]);
            joint_velocity[j] = v[dof];
        }
    }

    fn base_linear_velocity(&self) -> Vec3 {
        let rb = &self.world.bodies[self.bodies[0]];
        let origin = to_vec(&self.model_pose(BodyId(0)).translation.vector);
        from_vec(rb.velocity_at_point(origin))
    }

    fn set_commands(&mut self, commands: &[JointCommand]) {
        self.commands.clear();
        self.commands
            .extend_from_slice(&commands[..self.model_nj().min(commands.len())]);
        self.commands.resize(self.model_nj(), JointCommand::default());
    }

    fn apply_force(&mut self, body: BodyId, force: Vec3) {
        self.forces.push((body, force));
    }

    fn step(&mut self) -> Result<(), SimError> {
        for &h in &self.bodies {
            let rb = &mut self.world.bodies[h];
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        let implicit = self.actuation == Actuation::Implicit;
        // Explicit torques need the state at the start of the step.
        let mut explicit = std::mem::take(&mut self.explicit);
        explicit.resize(self.links.len(), 0.0);
        {
            let Some(mb) = self.world.multibody_joints.get_multibody_mut(self.multibody) else {
                return Err(SimError::Diverged {
                    engine: NAME,
                    time: self.time(),
                });
            };
            for (j, &(link, dof)) in self.links.iter().enumerate() {
                let c = self.commands[j];
                let Some(l) = mb.link_mut(link) else { continue };
                if implicit {
                    l.joint.set_spring(REVOLUTE_COORD, c.stiffness, c.target);
                    explicit[j] = c.torque;
                } else {
                    l.joint.set_spring(REVOLUTE_COORD, 0.0, 0.0);
                    let theta = l.joint.coords()[REVOLUTE_COORD];
                    explicit[j] = c.torque_at(theta, mb.generalized_velocity()[dof]);
                }
                mb.damping_mut()[dof] = if implicit { c.damping } else { 0.0 };
            }
        }
        for (j, &tau) in explicit.iter().enumerate() {
            if tau == 0.0 {
                continue;
            }
            // A couple on the joint's two bodies: J_childᵀ and J_parentᵀ cancel on every
            // degree of freedom but this joint's, so it is exactly a joint torque.
            let child = self.bodies[j + 1];
            let axis = self.world.bodies[child].position().rotation * to_vec(&self.axes[j]);
            self.world.bodies[child].add_torque(axis * tau, true);
            self.world.bodies[self.bodies[self.parents[j].0]].add_torque(-axis * tau, true);
        }
        self.explicit = explicit;
        for (body, f) in self.forces.drain(..) {
            if let Some(&h) = self.bodies.get(body.0) {
                self.world.bodies[h].add_force(to_vec(&f), true);
            }
        }
        self.world.step();
        self.steps += 1;
        let base = self.world.bodies[self.bodies[0]].position();
        let mb = &self.world.multibody_joints[self.multibody];
        let finite = base.translation.is_finite() && mb.generalized_velocity().iter().all(|v| v.is_finite());
        if !finite || base.translation.length() > 1e3 {
            return Err(SimError::Diverged {
                engine: NAME,
                time: self.time(),
            });
        }
        Ok(())
    }

    fn contacts(&self, out: &mut Vec<EngineContact>) {
        let threshold = self.contact_distance;
        let dt = self.timestep();
        for pair in self.world.narrow_phase.contact_pairs() {
            let (Some(c1), Some(c2)) = (
                self.world.colliders.get(pair.collider1),
                self.world.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            let (robot_is_1, robot, scene) = match (c1.user_data & !INDEX_MASK, c2.user_data & !INDEX_MASK) {
                (ROBOT_TAG, SCENE_TAG) => (true, c1, c2),
                (SCENE_TAG, ROBOT_TAG) => (false, c2, c1),
                _ => continue,
            };
            let body = BodyId((robot.user_data & INDEX_MASK) as usize);
            let solid = Solid::from_index((scene.user_data & INDEX_MASK) as usize);
            for manifold in pair.manifolds() {
                for p in &manifold.points {
                    if p.dist > threshold {
                        continue;
                    }
                    let local = if robot_is_1 { p.local_p1 } else { p.local_p2 };
                    out.push(EngineContact {
                        body,
                        solid,
                        point: from_vec(robot.position().transform_point(local)),
                        normal_force: p.data.impulse.max(0.0) / dt,
                    });
                }
            }
        }
    }

    fn body_pose(&self, body: BodyId) -> mcplan_model::math::Iso3 {
        self.model_pose(body)
    }

    fn body_mass(&self, body: BodyId) -> BodyMass {
        let m = &self.world.bodies[self.bodies[body.0]].mass_properties().local_mprops;
        let shift = if body.0 == 0 { self.root_offset } else { Vec3::zeros() };
        BodyMass {
            mass: m.mass(),
            com: from_vec(m.local_com) + shift,
            inertia: from_mat(&m.reconstruct_inertia_matrix()),
        }
    }
}

/// The rapier engine as a trait object, for [`crate::simulate`].
pub(crate) fn boxed(
    robot: &Robot,
    scene: &Scene,
    q: &DVector<f64>,
    settings: &SimulationSettings,
) -> Result<Box<dyn Engine>, SimError> {
    Ok(Box::new(RapierEngine::new(robot, scene, q, settings)?))
}

/// Whether the model is one this engine can build (revolute and continuous joints under a
/// free-flyer).
pub(crate) fn check_model(model: &Model) -> Result<(), SimError> {
    if !model.is_floating() {
        return Err(SimError::Build {
            engine: NAME,
            reason: "the robot model must have a free-flyer root".into(),
        });
    }
    if let Some(j) = model
        .joints
        .iter()
        .find(|j| j.kind == mcplan_model::JointKind::Prismatic)
    {
        return Err(SimError::Build {
            engine: NAME,
            reason: format!("prismatic joint {:?} is not supported", j.name),
        });
    }
    Ok(())
}
