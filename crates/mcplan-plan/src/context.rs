//! What planning needs that does not change from one plan to the next, and the scratch it
//! reuses (Pinocchio's `Model` and `Data`): a [`PlanningContext`] is built once for a robot in
//! a scene and shared by every stage and every call; a [`Workspace`] is passed to each call
//! and holds no state between them, so a plan made with a reused workspace is the plan made
//! with a fresh one.

use std::sync::OnceLock;

use mcplan_geometry::{
    CollisionModel, GeometryError, ObstacleId, Proximity, RobotShape, RobotShapeId, ShapeRef, proximity,
};
use mcplan_ik::{IkProblem, IkResult, IkSettings, IkSolver};
use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::shape::Geometry;
use mcplan_model::{BodyId, Data, Kinematics, Model, forward_kinematics};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use nalgebra::DVector;

use crate::PlanError;

/// Which pairs of the robot's own shapes a stage keeps apart or checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SelfPairClass {
    /// The shapes of mirror chains that carry contacts (shanks when kneeling, forearms when
    /// leaning): the thesis's internal collision avoidance for a select set of links, which
    /// the motion IK keeps apart.
    MirrorLimbs,
    /// Every pair on bodies that are not tree neighbours: what the validation checks.
    NonAdjacent,
}

/// Pairs of robot shapes (index order), each apart by more than 5 mm in the home posture:
/// links the model draws overlapping there (a hip's small yaw and roll links) are left out, as
/// collision checkers do with a default matrix.
pub type SelfPairs = Vec<(RobotShapeId, RobotShapeId)>;

/// A robot in a scene, with its collision geometry: built once, shared by every stage.
pub struct PlanningContext<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The scene planned in.
    pub scene: &'a Scene,
    /// The robot's collision shapes, the scene's obstacles (in scene order) and, last, the
    /// ground as a slab under its surface (a heel lifting about the toe must not dig in).
    pub collisions: CollisionModel,
    mirror_pairs: SelfPairs,
    non_adjacent_pairs: SelfPairs,
    /// The robot's exact collision model (mesh hulls), built the first time it is needed.
    exact: OnceLock<Option<CollisionModel>>,
}

impl<'a> PlanningContext<'a> {
    /// The context of `robot` in `scene`.
    pub fn new(robot: &'a Robot, scene: &'a Scene) -> Result<Self, PlanError> {
        let mut collisions = CollisionModel::from_model(&robot.model)?;
        for o in &scene.obstacles {
            collisions
                .add_obstacle(&o.name, o.world_from_box(), &o.geometry())
                .map_err(|source| PlanError::Geometry {
                    context: format!("obstacle {:?}: ", o.name),
                    source,
                })?;
        }
        collisions
            .add_obstacle(
                "ground",
                Iso3::translation(0.0, 0.0, scene.ground.height - 0.5),
                &Geometry::Box {
                    half_extents: Vec3::new(50.0, 50.0, 0.5),
                },
            )
            .map_err(|source| PlanError::Geometry {
                context: "ground: ".into(),
                source,
            })?;
        let mut data = Data::new(&robot.model);
        let mirror_pairs = self_collision_pairs(robot, &collisions, &mut data, SelfPairClass::MirrorLimbs)?;
        let non_adjacent_pairs = self_collision_pairs(robot, &collisions, &mut data, SelfPairClass::NonAdjacent)?;
        Ok(Self {
            robot,
            scene,
            collisions,
            mirror_pairs,
            non_adjacent_pairs,
            exact: OnceLock::new(),
        })
    }

    /// The robot's model.
    pub fn model(&self) -> &'a Model {
        &self.robot.model
    }

    /// The scene's obstacles in the collision model (the ground slab is not one of them).
    pub fn scene_obstacles(&self) -> impl Iterator<Item = ObstacleId> + Clone + use<> {
        (0..self.scene.obstacles.len()).map(ObstacleId)
    }

    /// Every obstacle of the collision model: the scene's, then the ground slab.
    pub fn obstacles(&self) -> impl Iterator<Item = ObstacleId> + Clone + use<> {
        (0..self.collisions.obstacles().len()).map(ObstacleId)
    }

    /// The ground slab's id.
    pub fn ground(&self) -> ObstacleId {
        ObstacleId(self.scene.obstacles.len())
    }

    /// The self-collision pairs of a class.
    pub fn self_pairs(&self, class: SelfPairClass) -> &SelfPairs {
        match class {
            SelfPairClass::MirrorLimbs => &self.mirror_pairs,
            SelfPairClass::NonAdjacent => &self.non_adjacent_pairs,
        }
    }

    /// The signed distance of each robot shape that `shape` accepts to each of `obstacles`,
    /// shape by shape, for the pairs closer than `max_distance` (m; farther ones are rejected
    /// cheaply first): the one scan of every stage that judges penetration or clearance. A
    /// pair whose penetration the query cannot measure (too deep for parry's EPA, pairs not in
    /// closed form) gives its error.
    pub fn obstacle_distances<'s>(
        &'s self,
        kin: &'s Kinematics<'_>,
        shape: impl Fn(&RobotShape) -> bool + 's,
        obstacles: impl Iterator<Item = ObstacleId> + Clone + 's,
        max_distance: f64,
    ) -> impl Iterator<Item = (RobotShapeId, ObstacleId, Result<Proximity, GeometryError>)> + 's {
        let cm = &self.collisions;
        (0..cm.robot_shapes().len())
            .filter(move |&s| shape(&cm.robot_shapes()[s]))
            .flat_map(move |s| obstacles.clone().map(move |o| (RobotShapeId(s), o)))
            .filter_map(move |(s, o)| {
                match proximity(cm, kin, ShapeRef::Robot(s), ShapeRef::Obstacle(o), max_distance) {
                    Ok(None) => None,
                    Ok(Some(p)) => Some((s, o, Ok(p))),
                    Err(e) => Some((s, o, Err(e))),
                }
            })
    }

    /// The robot's exact collision model (mesh hulls), if it has exact geometry that builds.
    pub fn exact_collisions(&self) -> Option<&CollisionModel> {
        self.exact
            .get_or_init(|| CollisionModel::from_model(&self.robot.exact_collision_model()?).ok())
            .as_ref()
    }
}

/// Bodies `a` and `b` are the same or parent and child in the kinematic tree.
pub fn tree_neighbours(model: &Model, a: BodyId, b: BodyId) -> bool {
    a == b || model.bodies[a.0].parent == Some(b) || model.bodies[b.0].parent == Some(a)
}

/// The pairs of `class`, on bodies that are not tree neighbours and apart by more than 5 mm in
/// the home posture.
fn self_collision_pairs(
    robot: &Robot,
    cm: &CollisionModel,
    data: &mut Data,
    class: SelfPairClass,
) -> Result<SelfPairs, PlanError> {
    let model = &robot.model;
    let chain_of_body = |b: BodyId| {
        robot
            .chains
            .iter()
            .position(|c| c.joints.iter().any(|&j| model.joint_body(j) == b))
    };
    let kinds = |c: usize| {
        robot.chains[c]
            .contacts
            .iter()
            .map(|&k| robot.contact(k).kind)
            .collect::<Vec<_>>()
    };
    let carries = |b: BodyId| {
        robot
            .chains
            .iter()
            .flat_map(|c| &c.contacts)
            .any(|&k| model.frame(robot.contact(k).frame).body == b)
    };
    let wanted = |ba: BodyId, bb: BodyId| match class {
        SelfPairClass::NonAdjacent => true,
        SelfPairClass::MirrorLimbs => match (chain_of_body(ba), chain_of_body(bb)) {
            (Some(ca), Some(cb)) => ca != cb && kinds(ca) == kinds(cb) && carries(ba) && carries(bb),
            _ => false,
        },
    };
    let kin = forward_kinematics(model, data, &robot.home)?;
    let shapes = cm.robot_shapes();
    let mut pairs = Vec::new();
    for a in 0..shapes.len() {
        for b in a + 1..shapes.len() {
            let (ba, bb) = (shapes[a].body, shapes[b].body);
            if tree_neighbours(model, ba, bb) || !wanted(ba, bb) {
                continue;
            }
            let (sa, sb) = (ShapeRef::Robot(RobotShapeId(a)), ShapeRef::Robot(RobotShapeId(b)));
            let apart = proximity(cm, &kin, sa, sb, 0.005)?.is_none();
            if apart {
                pairs.push((RobotShapeId(a), RobotShapeId(b)));
            }
        }
    }
    Ok(pairs)
}

/// The scratch a plan reuses: the IK solver's buffers and a kinematics workspace. It carries
/// nothing from one call to the next that changes an answer (every IK solve starts cold).
pub struct Workspace {
    ik: IkSolver,
    /// Forward-kinematics scratch of the stages.
    pub data: Data,
}

impl Workspace {
    /// A workspace for `model`.
    pub fn new(model: &Model) -> Self {
        Self {
            ik: IkSolver::new(model),
            data: Data::new(model),
        }
    }

    /// Solves `problem` from `seed` with the stage's own IK `settings`.
    pub fn solve_ik(
        &mut self,
        ctx: &PlanningContext<'_>,
        settings: &IkSettings,
        problem: &IkProblem,
        seed: &DVector<f64>,
    ) -> Result<IkResult, mcplan_ik::IkError> {
        self.ik.settings = *settings;
        self.ik.solve(ctx.model(), Some(&ctx.collisions), problem, seed)
    }
}
