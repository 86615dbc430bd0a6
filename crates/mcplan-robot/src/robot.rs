//! A profile resolved against its model: names become ids once, here.

use mcplan_model::math::{Iso3, Vec3, iso};
use mcplan_model::shape::CollisionShape;
use mcplan_model::testing::SplitMix64;
use mcplan_model::{
    Data, FrameId, JointId, Model, RootJoint, UrdfOptions, configuration, forward_kinematics, model_from_urdf,
};
use nalgebra::{DVector, Rotation3};
use std::sync::Arc;

use crate::error::RobotError;
use crate::profile::{ChainKind, CollisionRepresentation, ContactKind, RobotProfile};

/// Prefix of the model frames that contact points add (`contact:LHand`).
pub const CONTACT_FRAME_PREFIX: &str = "contact:";

/// Index of a contact point in [`Robot::contacts`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ContactId(pub usize);

/// A contact point resolved to a model frame.
#[derive(Clone, Debug)]
pub struct ContactPoint {
    /// Name (`LHand` …).
    pub name: String,
    /// The operational frame added to the model at the contact (a point contact's sphere
    /// centre; a surface contact's origin, axes of its parent frame).
    pub frame: FrameId,
    /// Point or surface.
    pub kind: ContactKind,
    /// Sphere radius of a point contact (m); 0 for surfaces.
    pub radius: f64,
    /// Outward unit normal of a surface contact, in the contact frame.
    pub normal: Option<Vec3>,
    /// Polygon of a surface contact, in the contact frame (m).
    pub vertices: Vec<Vec3>,
}

/// A kinematic chain resolved to ids.
#[derive(Clone, Debug)]
pub struct Chain {
    /// Name (`left_arm` …).
    pub name: String,
    /// Arm or leg.
    pub kind: ChainKind,
    /// Joints, root to tip.
    pub joints: Vec<JointId>,
    /// Contact points on the chain.
    pub contacts: Vec<ContactId>,
    /// Frame at the chain's supported mass (shoulder or hip).
    pub supported_mass_frame: FrameId,
    /// Maximum distance from the supported-mass frame to any of the chain's contact
    /// points over the chain's joint ranges (m), measured from the model.
    pub reach: f64,
}

/// A robot: its constant model (with contact frames added) and its resolved profile.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The profile as read.
    pub profile: RobotProfile,
    /// The kinematic model; contact points are operational frames of it.
    pub model: Model,
    /// Contact points, in profile order.
    pub contacts: Vec<ContactPoint>,
    /// Chains, in profile order.
    pub chains: Vec<Chain>,
    /// Home standing posture (soles on z = 0, base above the world origin).
    pub home: DVector<f64>,
    /// Joints under impedance control.
    pub impedance_joints: Vec<JointId>,
    /// Joints that self-position.
    pub self_positioning_joints: Vec<JointId>,
    /// Landmark frames: sole, knee, hip, shoulder.
    pub landmarks: [FrameId; 4],
    /// The links' exact collision shapes (meshes), per body in [`Model::bodies`] order, when
    /// the profile names an `exact_collision_urdf` (see [`Robot::with_exact_geometry`]).
    pub exact_collisions: Option<Arc<Vec<Vec<CollisionShape>>>>,
}

impl Robot {
    /// Builds a robot from its profile and the text of the URDF it names. `meshes` supplies
    /// mesh files when the profile asks for mesh collisions.
    pub fn new(
        profile: RobotProfile,
        urdf: &str,
        meshes: Option<&mut mcplan_model::MeshLoader<'_>>,
    ) -> Result<Self, RobotError> {
        let options = UrdfOptions {
            root: RootJoint::FreeFlyer,
            cylinders_as_capsules: profile.collision == CollisionRepresentation::Capsules,
        };
        let meshes = if profile.collision == CollisionRepresentation::Meshes {
            meshes
        } else {
            None
        };
        let mut model = model_from_urdf(urdf, &options, meshes)?;
        let invalid = |message: String| RobotError::Invalid {
            profile: profile.name.clone(),
            message,
        };
        if model.frames.first().map(|f| f.name.as_str()) != Some(profile.base_frame.as_str()) {
            return Err(invalid(format!(
                "base_frame {:?} is not the URDF's root link",
                profile.base_frame
            )));
        }
        let frame = |model: &Model, name: &str, what: &str| {
            model
                .frame_id(name)
                .ok_or_else(|| invalid(format!("{what} names unknown frame {name:?}")))
        };
        let joint = |model: &Model, name: &str, what: &str| {
            model
                .joint_id(name)
                .ok_or_else(|| invalid(format!("{what} names unknown joint {name:?}")))
        };
        let finite = |v: &[f64]| v.iter().all(|c| c.is_finite());

        let mut contacts = Vec::new();
        for c in &profile.contacts {
            if contacts.iter().any(|k: &ContactPoint| k.name == c.name) {
                return Err(invalid(format!("contact {:?} is defined twice", c.name)));
            }
            let parent = frame(&model, &c.frame, &format!("contact {:?}", c.name))?;
            if !finite(&c.offset) || !c.radius.is_finite() || c.radius < 0.0 {
                return Err(invalid(format!(
                    "contact {:?} has a non-finite offset or a negative radius",
                    c.name
                )));
            }
            let (normal, vertices) = match c.kind {
                ContactKind::Point => (None, Vec::new()),
                ContactKind::Surface => {
                    let n = c
                        .normal
                        .ok_or_else(|| invalid(format!("surface contact {:?} needs a normal", c.name)))?;
                    let n = mcplan_model::math::unit(Vec3::from(n))
                        .ok_or_else(|| invalid(format!("contact {:?} has a zero normal", c.name)))?;
                    if c.vertices.len() < 3 || !c.vertices.iter().all(|v| finite(v)) {
                        return Err(invalid(format!(
                            "surface contact {:?} needs at least 3 finite vertices",
                            c.name
                        )));
                    }
                    let offset = Vec3::from(c.offset);
                    (
                        Some(n.into_inner()),
                        c.vertices.iter().map(|v| Vec3::from(*v) - offset).collect(),
                    )
                }
            };
            let placement: Iso3 = iso(Vec3::from(c.offset), Rotation3::identity());
            // Contact names may equal link names (COMAN's LFoot is both the ankle link and
            // the sole contact), so the model frame gets a prefix; `frame_id` resolves both.
            let id = model
                .add_frame(&format!("{CONTACT_FRAME_PREFIX}{}", c.name), parent, placement)
                .map_err(|_| invalid(format!("contact {:?} clashes with a frame name", c.name)))?;
            contacts.push(ContactPoint {
                name: c.name.clone(),
                frame: id,
                kind: c.kind,
                radius: c.radius,
                normal,
                vertices,
            });
        }

        let mut chains = Vec::new();
        for ch in &profile.chains {
            let what = format!("chain {:?}", ch.name);
            let joints = ch
                .joints
                .iter()
                .map(|j| joint(&model, j, &what))
                .collect::<Result<Vec<_>, _>>()?;
            let chain_contacts = ch
                .contacts
                .iter()
                .map(|n| {
                    contacts
                        .iter()
                        .position(|c| &c.name == n)
                        .map(ContactId)
                        .ok_or_else(|| invalid(format!("{what} names unknown contact {n:?}")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            if chain_contacts.is_empty() {
                return Err(invalid(format!("{what} has no contact points")));
            }
            let supported_mass_frame = frame(&model, &ch.supported_mass_frame, &what)?;
            chains.push(Chain {
                name: ch.name.clone(),
                kind: ch.kind,
                joints,
                contacts: chain_contacts,
                supported_mass_frame,
                reach: 0.0,
            });
        }
        let joint_list = |names: &[String], what: &str| {
            names
                .iter()
                .map(|j| joint(&model, j, what))
                .collect::<Result<Vec<_>, _>>()
        };
        let impedance_joints = joint_list(&profile.impedance_joints, "impedance_joints")?;
        let self_positioning_joints = joint_list(&profile.self_positioning_joints, "self_positioning_joints")?;
        let l = &profile.landmarks;
        let landmarks = [
            frame(&model, &l.sole, "landmarks.sole")?,
            frame(&model, &l.knee, "landmarks.knee")?,
            frame(&model, &l.hip, "landmarks.hip")?,
            frame(&model, &l.shoulder, "landmarks.shoulder")?,
        ];

        let mut home = configuration::neutral(&model);
        for (name, &value) in &profile.home.joints {
            let id = joint(&model, name, "home")?;
            let j = model.joint(id);
            if !value.is_finite() || value < j.lower || value > j.upper {
                return Err(invalid(format!(
                    "home angle of {name:?} ({value}) is outside its limits [{}, {}]",
                    j.lower, j.upper
                )));
            }
            home[model.q_index(id)] = value;
        }
        // Put the lowest sole-contact vertex (or contact point) on the ground under the origin.
        let mut data = Data::new(&model);
        let lowest = {
            let kin = forward_kinematics(&model, &mut data, &home)?;
            contacts
                .iter()
                .filter(|c| c.kind == ContactKind::Surface)
                .flat_map(|c| {
                    c.vertices
                        .iter()
                        .map(move |v| (kin.world_from_frame(c.frame) * nalgebra::Point3::from(*v)).z)
                })
                .fold(f64::INFINITY, f64::min)
        };
        if lowest.is_finite() {
            home[2] = -lowest;
        }

        let mut robot = Robot {
            profile,
            model,
            contacts,
            chains,
            home,
            impedance_joints,
            self_positioning_joints,
            landmarks,
            exact_collisions: None,
        };
        for k in 0..robot.chains.len() {
            robot.chains[k].reach = measure_reach(&robot, k)?;
        }
        Ok(robot)
    }

    /// Adds the exact collision geometry read from `urdf` (the profile's
    /// `exact_collision_urdf`, collision meshes supplied by `meshes`). Its tree must be this
    /// robot's: the same bodies in the same order and the same joints.
    pub fn with_exact_geometry(
        mut self,
        urdf: &str,
        meshes: &mut mcplan_model::MeshLoader<'_>,
    ) -> Result<Self, RobotError> {
        let options = UrdfOptions {
            root: RootJoint::FreeFlyer,
            cylinders_as_capsules: false,
        };
        let exact = model_from_urdf(urdf, &options, Some(meshes))?;
        let same_tree = exact.bodies.len() == self.model.bodies.len()
            && exact
                .bodies
                .iter()
                .zip(&self.model.bodies)
                .all(|(a, b)| a.name == b.name && a.parent == b.parent)
            && exact.joints.len() == self.model.joints.len()
            && exact
                .joints
                .iter()
                .zip(&self.model.joints)
                .all(|(a, b)| a.name == b.name);
        if !same_tree {
            return Err(RobotError::Invalid {
                profile: self.profile.name.clone(),
                message: "exact_collision_urdf does not have the same bodies and joints as the URDF".into(),
            });
        }
        self.exact_collisions = Some(Arc::new(exact.bodies.into_iter().map(|b| b.collisions).collect()));
        Ok(self)
    }

    /// The model with its exact collision shapes in place of the profile's, if it has them:
    /// the same frames and joints, so [`Kinematics`](mcplan_model::Kinematics) of one are the
    /// kinematics of the other.
    pub fn exact_collision_model(&self) -> Option<Model> {
        let shapes = self.exact_collisions.as_ref()?;
        let mut model = self.model.clone();
        for (body, s) in model.bodies.iter_mut().zip(shapes.iter()) {
            body.collisions = s.clone();
        }
        Some(model)
    }

    /// Resolves a frame name given by a user: a contact point name first (`LFoot` is the
    /// sole contact), then a URDF link; `urdf:NAME` forces the URDF link.
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        if let Some(link) = name.strip_prefix("urdf:") {
            return self.model.frame_id(link);
        }
        self.contact_id(name)
            .map(|c| self.contacts[c.0].frame)
            .or_else(|| self.model.frame_id(name))
    }

    /// Looks a contact point up by name.
    pub fn contact_id(&self, name: &str) -> Option<ContactId> {
        self.contacts.iter().position(|c| c.name == name).map(ContactId)
    }

    /// The contact point with this id.
    pub fn contact(&self, id: ContactId) -> &ContactPoint {
        &self.contacts[id.0]
    }

    /// Looks a chain up by name.
    pub fn chain(&self, name: &str) -> Option<&Chain> {
        self.chains.iter().find(|c| c.name == name)
    }

    /// The chain a contact point belongs to.
    pub fn chain_of(&self, contact: ContactId) -> Option<&Chain> {
        self.chains.iter().find(|c| c.contacts.contains(&contact))
    }
}

/// Maximum distance from a chain's supported-mass frame to its contact points over the
/// chain's joint ranges: coordinate ascent over a grid of each joint's range from several
/// seeds, then a pattern search (deterministic). The distance does not depend on the joints above the chain.
fn measure_reach(robot: &Robot, chain: usize) -> Result<f64, RobotError> {
    let model = &robot.model;
    let ch = &robot.chains[chain];
    let mut data = Data::new(model);
    let mut distance = |q: &DVector<f64>| -> Result<f64, RobotError> {
        let kin = forward_kinematics(model, &mut data, q)?;
        let root = kin.world_from_frame(ch.supported_mass_frame).translation.vector;
        Ok(ch
            .contacts
            .iter()
            .map(|&c| (kin.world_from_frame(robot.contacts[c.0].frame).translation.vector - root).norm())
            .fold(0.0, f64::max))
    };
    let mut rng = SplitMix64::new(0x5eed);
    let mut best = 0.0f64;
    const GRID: usize = 24;
    for seed in 0..6 {
        let mut q = configuration::neutral(model);
        for &j in &ch.joints {
            let jt = model.joint(j);
            let (lo, hi) = (jt.lower.max(-std::f64::consts::PI), jt.upper.min(std::f64::consts::PI));
            q[model.q_index(j)] = if seed == 0 {
                0.0f64.clamp(lo, hi)
            } else {
                rng.range(lo, hi)
            };
        }
        let mut current = distance(&q)?;
        for _sweep in 0..4 {
            for &j in &ch.joints {
                let jt = model.joint(j);
                let (lo, hi) = (jt.lower.max(-std::f64::consts::PI), jt.upper.min(std::f64::consts::PI));
                let i = model.q_index(j);
                let keep = q[i];
                let mut best_value = keep;
                for g in 0..=GRID {
                    q[i] = lo + (hi - lo) * g as f64 / GRID as f64;
                    let d = distance(&q)?;
                    if d > current {
                        current = d;
                        best_value = q[i];
                    }
                }
                q[i] = best_value;
            }
        }
        // Pattern search from the grid optimum: halve the step until it is sub-micro-radian.
        let mut step = std::f64::consts::PI / GRID as f64;
        while step > 1e-8 {
            let mut improved = false;
            for &j in &ch.joints {
                let jt = model.joint(j);
                let i = model.q_index(j);
                for dir in [-1.0, 1.0] {
                    let keep = q[i];
                    q[i] = (keep + dir * step).clamp(jt.lower, jt.upper);
                    let d = distance(&q)?;
                    if d > current {
                        current = d;
                        improved = true;
                    } else {
                        q[i] = keep;
                    }
                }
            }
            if !improved {
                step *= 0.5;
            }
        }
        best = best.max(current);
    }
    Ok(best)
}
