//! The second engine (cargo feature `mujoco`): MuJoCo 3.17.0 through mujoco-rs, linked against
//! `libmujoco.so.3.17.0` from the PyPI wheel (`scripts/fetch_mujoco.sh`), never mujoco-rs's
//! auto-download. The same robot model is written as MJCF (`mjcf.rs`): one body per model body
//! under a free joint, hinge joints on the URDF axes, the URDF masses and full inertias, the
//! model's collision shapes, ground and obstacle boxes with their friction.
//!
//! Actuation: each joint's damping is the controller's (from [`crate::ControllerLaws`]) and lives in
//! the model, where the `implicitfast` integrator treats it implicitly — explicit Kd = 20 at
//! 1 kHz is what diverges on light links (DESIGN.md §7); the stiffness term and the rest of the
//! torque are applied as generalized forces. With [`crate::Actuation::Explicit`] the model has no
//! damping and everything is explicit.

use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::{BodyId, JointId};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use mujoco_rs::prelude::*;
use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion};

use crate::engine::{BodyMass, Engine, EngineContact, JointCommand, Solid};
use crate::mjcf;
use crate::{SimError, SimulationSettings};

const NAME: &str = "mujoco";

fn err(reason: impl Into<String>) -> SimError {
    SimError::Build {
        engine: NAME,
        reason: reason.into(),
    }
}

/// A robot and a scene in MuJoCo.
pub struct MujocoEngine {
    data: MjData<Box<MjModel>>,
    /// MuJoCo body id of every model body.
    bodies: Vec<usize>,
    /// qpos and qvel address of every model joint.
    joints: Vec<(usize, usize)>,
    /// Scene solid of every geom (`None` for robot geoms).
    solids: Vec<Option<Solid>>,
    /// Model body of every MuJoCo body (`None` for the world).
    body_of: Vec<Option<BodyId>>,
    /// The damping each joint has in the model (N·m·s/rad).
    built_damping: Vec<f64>,
    commands: Vec<JointCommand>,
    forces: Vec<(BodyId, Vec3)>,
    contact_distance: f64,
    nq_base: usize,
}

impl MujocoEngine {
    /// Builds the robot at configuration `q` (at rest) in `scene`.
    pub fn new(
        robot: &Robot,
        scene: &Scene,
        q: &DVector<f64>,
        settings: &SimulationSettings,
    ) -> Result<Self, SimError> {
        let model = &robot.model;
        let damping = mjcf::joint_damping(robot, settings)?;
        let xml = mjcf::mjcf_document(robot, scene, q, settings, &[])?;
        let mj = MjModel::from_xml_string(&xml).map_err(|e| err(e.to_string()))?;
        let mut data = MjData::new(Box::new(mj));
        let m = data.model();
        let id = |kind: MjtObjBase, name: &str| {
            m.name_to_id(kind, name)
                .ok_or_else(|| err(format!("{name} is missing")))
        };
        let bodies: Vec<usize> = (0..model.bodies.len())
            .map(|b| id(MjtObjBase::mjOBJ_BODY, &mjcf::body_name(b)))
            .collect::<Result<_, _>>()?;
        let mut joints = Vec::with_capacity(model.joints.len());
        for j in &model.joints {
            let k = id(MjtObjBase::mjOBJ_JOINT, &j.name)?;
            joints.push((m.jnt_qposadr()[k] as usize, m.jnt_dofadr()[k] as usize));
        }
        let ngeom = m.ffi().ngeom as usize;
        let mut solids = vec![None; ngeom];
        let scene_solids = std::iter::once(Solid::Ground).chain((0..scene.obstacles.len()).map(Solid::Obstacle));
        for solid in scene_solids {
            solids[id(MjtObjBase::mjOBJ_GEOM, &mjcf::solid_name(solid))?] = Some(solid);
        }
        let nbody = m.ffi().nbody as usize;
        let mut body_of = vec![None; nbody];
        for (b, &mb) in bodies.iter().enumerate() {
            body_of[mb] = Some(BodyId(b));
        }
        {
            let qpos = data.qpos_mut();
            qpos[..3].copy_from_slice(&[q[0], q[1], q[2]]);
            // MuJoCo quaternions are [w, x, y, z].
            qpos[3..7].copy_from_slice(&[q[6], q[3], q[4], q[5]]);
            for (j, &(adr, _)) in joints.iter().enumerate() {
                qpos[adr] = q[model.q_index(JointId(j))];
            }
        }
        data.forward();
        Ok(Self {
            data,
            bodies,
            joints,
            solids,
            body_of,
            built_damping: damping,
            commands: vec![JointCommand::default(); model.joints.len()],
            forces: Vec::new(),
            contact_distance: settings.contact_distance,
            nq_base: model.base_nq(),
        })
    }
}

impl Engine for MujocoEngine {
    fn name(&self) -> &'static str {
        NAME
    }

    fn timestep(&self) -> f64 {
        self.data.model().opt().timestep
    }

    fn time(&self) -> f64 {
        self.data.time()
    }

    fn read_state(&self, q: &mut DVector<f64>, joint_velocity: &mut [f64]) {
        let qpos = self.data.qpos();
        let qvel = self.data.qvel();
        q.fixed_rows_mut::<3>(0).copy_from_slice(&qpos[..3]);
        let unit = UnitQuaternion::from_quaternion(Quaternion::new(qpos[3], qpos[4], qpos[5], qpos[6]));
        let c = unit.as_ref().coords;
        q.fixed_rows_mut::<4>(3).copy_from(&c);
        for (j, &(adr, dof)) in self.joints.iter().enumerate() {
            q[self.nq_base + j] = qpos[adr];
            joint_velocity[j] = qvel[dof];
        }
    }

    fn base_linear_velocity(&self) -> Vec3 {
        // A free joint's first three velocities are the linear velocity in world axes.
        let v = self.data.qvel();
        Vec3::new(v[0], v[1], v[2])
    }

    fn set_commands(&mut self, commands: &[JointCommand]) {
        self.commands.clear();
        self.commands
            .extend_from_slice(&commands[..self.joints.len().min(commands.len())]);
        self.commands.resize(self.joints.len(), JointCommand::default());
    }

    fn apply_force(&mut self, body: BodyId, force: Vec3) {
        self.forces.push((body, force));
    }

    fn step(&mut self) -> Result<(), SimError> {
        let mut tau = vec![0.0; self.joints.len()];
        {
            let qpos = self.data.qpos();
            let qvel = self.data.qvel();
            for (j, &(adr, dof)) in self.joints.iter().enumerate() {
                let c = self.commands[j];
                // The model's damping acts implicitly; whatever the command asks beyond it is
                // explicit.
                tau[j] =
                    c.stiffness * (c.target - qpos[adr]) - (c.damping - self.built_damping[j]) * qvel[dof] + c.torque;
            }
        }
        let dofs: Vec<usize> = self.joints.iter().map(|j| j.1).collect();
        let qfrc = self.data.qfrc_applied_mut();
        qfrc.fill(0.0);
        for (t, dof) in tau.iter().zip(dofs) {
            qfrc[dof] = *t;
        }
        let bodies = self.bodies.clone();
        let xfrc = self.data.xfrc_applied_mut();
        xfrc.iter_mut().for_each(|f| *f = [0.0; 6]);
        for (body, f) in self.forces.drain(..) {
            if let Some(&mb) = bodies.get(body.0) {
                xfrc[mb][..3].copy_from_slice(&[f.x, f.y, f.z]);
            }
        }
        self.data.step();
        let finite = self.data.qpos().iter().chain(self.data.qvel()).all(|v| v.is_finite());
        if !finite || self.data.qpos()[..3].iter().any(|c| c.abs() > 1e3) {
            return Err(SimError::Diverged {
                engine: NAME,
                time: self.time(),
            });
        }
        Ok(())
    }

    fn contacts(&self, out: &mut Vec<EngineContact>) {
        let m = self.data.model();
        let geom_body = m.geom_bodyid();
        for (i, c) in self.data.contact().iter().enumerate() {
            if c.dist > self.contact_distance {
                continue;
            }
            let (g1, g2) = (c.geom[0] as usize, c.geom[1] as usize);
            let (robot, solid) = match (
                self.solids.get(g1).copied().flatten(),
                self.solids.get(g2).copied().flatten(),
            ) {
                (Some(s), None) => (g2, s),
                (None, Some(s)) => (g1, s),
                _ => continue,
            };
            let Some(body) = self.body_of.get(geom_body[robot] as usize).copied().flatten() else {
                continue;
            };
            // MuJoCo's contact point is midway between the surfaces; move it onto the robot's.
            let normal = Vec3::new(c.frame[0], c.frame[1], c.frame[2]);
            let towards_robot = if robot == g2 { 0.5 } else { -0.5 };
            let point = Vec3::new(c.pos[0], c.pos[1], c.pos[2]) + normal * (towards_robot * c.dist);
            out.push(EngineContact {
                body,
                solid,
                point,
                normal_force: self.data.contact_force(i)[0].max(0.0),
            });
        }
    }

    fn body_pose(&self, body: BodyId) -> Iso3 {
        let b = self.bodies[body.0];
        let p = self.data.xpos()[b];
        let r = self.data.xquat()[b];
        let unit = UnitQuaternion::from_quaternion(Quaternion::new(r[0], r[1], r[2], r[3]));
        mcplan_model::math::iso_from_quat(Vec3::new(p[0], p[1], p[2]), &unit)
    }

    fn body_mass(&self, body: BodyId) -> BodyMass {
        let m = self.data.model();
        let b = self.bodies[body.0];
        let (c, r, d) = (m.body_ipos()[b], m.body_iquat()[b], m.body_inertia()[b]);
        let rot = UnitQuaternion::from_quaternion(Quaternion::new(r[0], r[1], r[2], r[3])).to_rotation_matrix();
        let inertia = rot.matrix() * Matrix3::from_diagonal(&Vec3::new(d[0], d[1], d[2])) * rot.matrix().transpose();
        BodyMass {
            mass: m.body_mass()[b],
            com: Vec3::new(c[0], c[1], c[2]),
            inertia,
        }
    }
}

/// The MuJoCo engine as a trait object, for [`crate::simulate`].
pub(crate) fn boxed(
    robot: &Robot,
    scene: &Scene,
    q: &DVector<f64>,
    settings: &SimulationSettings,
) -> Result<Box<dyn Engine>, SimError> {
    Ok(Box::new(MujocoEngine::new(robot, scene, q, settings)?))
}
