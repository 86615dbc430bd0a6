//! Turning a robot [`Model`] and a [`Scene`] into rapier bodies, colliders and one multibody.

use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::shape::Geometry;
use mcplan_model::{BodyId, Data, forward_kinematics};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use nalgebra::DVector;
use rapier3d_f64::prelude::*;

use super::convert::{to_mat, to_pose, to_vec, x_onto};
use super::{NAME, REVOLUTE_COORD, ROBOT_TAG, RapierEngine, SCENE_TAG, check_model};
use crate::engine::{JointCommand, Solid};
use crate::{SimError, SimulationSettings};

/// Robot colliders touch only scene colliders: self-collision between the capsules of
/// neighbouring links would fight the joints (the planner already kept the motion free of
/// self-collision).
const ROBOT_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_1, Group::GROUP_2, InteractionTestMode::And);
const SCENE_GROUPS: InteractionGroups =
    InteractionGroups::new(Group::GROUP_2, Group::GROUP_1, InteractionTestMode::And);

/// Robot friction: with the `Min` rule on both sides the scene's coefficient decides.
const ROBOT_FRICTION: f64 = 2.0;

/// Smallest mass and principal inertia given to a body (kg, kg·m²): a massless link makes
/// the multibody mass matrix singular.
const MIN_MASS: f64 = 1e-4;
const MIN_INERTIA: f64 = 1e-8;

fn err(reason: impl Into<String>) -> SimError {
    SimError::Build {
        engine: NAME,
        reason: reason.into(),
    }
}

pub(super) fn build(
    robot: &Robot,
    scene: &Scene,
    q: &DVector<f64>,
    settings: &SimulationSettings,
) -> Result<RapierEngine, SimError> {
    settings.validate()?;
    let model = &robot.model;
    check_model(model)?;
    if q.len() != model.nq() {
        return Err(err(format!(
            "configuration has {} entries, the model {}",
            q.len(),
            model.nq()
        )));
    }
    let mut data = Data::new(model);
    let kin = forward_kinematics(model, &mut data, q).map_err(|e| err(e.to_string()))?;

    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -mcplan_model::GRAVITY);
    world.integration_parameters.dt = settings.timestep();
    world.integration_parameters.num_solver_iterations = settings.substeps;
    world.integration_parameters.num_internal_pgs_iterations = settings.solver_iterations;
    // Friction in the position-correcting (biased) pass too. Without it (rapier's default)
    // the velocity that pushes contacts out of penetration is free to slide them, and the
    // positions are integrated with that velocity: on a multibody the correction spreads over
    // the joints and the base (first measured: the soles slid 2.5 cm over the first 40 s of
    // the thesis climb without it, with the two effects below still present; with those
    // fixed, 0.7–0.8 mm without it and 0.0 mm with it).
    world.integration_parameters.friction_in_bias_pass = true;
    // Contacts recomputed at every step. Rapier otherwise keeps ("recycles") a pair's contact
    // points while its relative pose stays within 5 cm of where they were computed, and the
    // solver's lever arms with them, frozen in world axes from the body's centre of mass:
    // the friction rows then act at (current centre of mass + frozen arm) and the
    // position-correcting pass pulls that point back to the contact point of the last full
    // update, i.e. pulls the centre of mass back to where it was. For a body turning on a
    // planted contact (a forearm on its hand ball, a shank on its knee) the centre of mass
    // moves while the contact holds, so friction is spent up to the cone's limit against the
    // turn and the contact slides (measured: the left hand's contact point slid 79 mm over
    // 24–40 s of the thesis climb at a tangential/normal ratio ≤ 0.6 < µ = 0.8; 0.0 mm with
    // recycling off, for 1–4 % more run time).
    world.integration_parameters.contact_recycling = false;

    add_scene(&mut world, scene);

    // Rapier integrates the free root of a multibody as the motion of its body frame's origin
    // (its translation coordinates advance by v dt) but takes the same v for the velocity of
    // its centre of mass everywhere else (the body Jacobians of the contact rows and the
    // links' velocities). The two agree only if the root's frame is at its centre of mass;
    // otherwise every point of the robot moves by ω_root × (c − o) more than the solver
    // computed, so contacts the solver holds still slide at that rate (measured: a planted
    // hand slipping 0.1–0.6 mm/s, 9 mm over 24–40 s of the thesis climb, matching ω × (c − o)
    // with COMAN's pelvis centre of mass 5.9 cm from its frame, at every sample). So the
    // root's rapier frame is the model's base frame moved to its centre of mass.
    let root_offset = model.bodies[0].inertia.com;
    let shapes = crate::engine::simulated_shapes(robot, settings.collision_geometry);
    let mut bodies = Vec::with_capacity(model.bodies.len());
    for (b, body) in model.bodies.iter().enumerate() {
        let i = &body.inertia;
        let shift = if b == 0 { root_offset } else { Vec3::zeros() };
        let body_from_rapier = Iso3::from_parts(shift.into(), Default::default());
        let mass = i.mass.max(MIN_MASS);
        let mut rotational = i.rotational;
        for k in 0..3 {
            rotational[(k, k)] = rotational[(k, k)].max(MIN_INERTIA);
        }
        let props = MassProperties::with_inertia_matrix(to_vec(&(i.com - shift)), mass, to_mat(&rotational));
        let rb = RigidBodyBuilder::dynamic()
            .pose(to_pose(&(kin.world_from_body(BodyId(b)) * body_from_rapier)))
            .additional_mass_properties(props)
            .can_sleep(false)
            .build();
        let handle = world.bodies.insert(rb);
        for shape in shapes[b] {
            let Some(builder) = collider(&shape.geometry, &(body_from_rapier.inverse() * shape.body_from_shape)) else {
                return Err(err(format!("collision shape of link {:?} cannot be built", shape.link)));
            };
            let c = builder
                .density(0.0)
                .friction(ROBOT_FRICTION)
                .friction_combine_rule(CoefficientCombineRule::Min)
                .collision_groups(ROBOT_GROUPS)
                .user_data(ROBOT_TAG | b as u128)
                .build();
            world.colliders.insert_with_parent(c, handle, &mut world.bodies);
        }
        // Mass properties are otherwise only assembled at the first step, and the multibody
        // needs the centres of mass for its first forward kinematics.
        world.bodies[handle].recompute_mass_properties_from_colliders(&world.colliders);
        bodies.push(handle);
    }

    let mut axes = Vec::with_capacity(model.joints.len());
    let mut parents = Vec::with_capacity(model.joints.len());
    for (k, joint) in model.joints.iter().enumerate() {
        // Body k + 1's frame is the joint frame (URDF child link frame), so the joint frame
        // seen from the child is the identity up to the axis alignment.
        let align = x_onto(&joint.axis);
        let parent_shift = if joint.parent.0 == 0 {
            root_offset
        } else {
            Vec3::zeros()
        };
        let frame1 = Iso3::from_parts((-parent_shift).into(), Default::default())
            * joint.parent_from_joint
            * Iso3::from_parts(Default::default(), align);
        let frame2 = Iso3::from_parts(Default::default(), align);
        let mut builder = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(to_pose(&frame1))
            .local_frame2(to_pose(&frame2))
            .contacts_enabled(false);
        if joint.kind == mcplan_model::JointKind::Revolute && joint.lower.is_finite() && joint.upper.is_finite() {
            builder = builder.limits(JointAxis::AngX, [joint.lower, joint.upper]);
        }
        let parent = bodies[joint.parent.0];
        world
            .multibody_joints
            .insert(parent, bodies[k + 1], builder.build(), true)
            .ok_or_else(|| err(format!("joint {:?} closes a loop", joint.name)))?;
        axes.push(joint.axis);
        parents.push(joint.parent);
    }

    let root_link = world
        .multibody_joints
        .rigid_body_link(bodies[0])
        .ok_or_else(|| err("the robot has no joint"))?;
    let multibody = root_link.multibody;
    let mut links = Vec::with_capacity(model.joints.len());
    for k in 0..model.joints.len() {
        let link = world
            .multibody_joints
            .rigid_body_link(bodies[k + 1])
            .ok_or_else(|| err("a joint is missing from the multibody"))?;
        if link.multibody != multibody {
            return Err(err("the robot is not one kinematic tree"));
        }
        links.push(link.id);
    }

    // Joint positions of `q`, then the link poses from them.
    let mb = world
        .multibody_joints
        .get_multibody_mut(multibody)
        .ok_or_else(|| err("the multibody vanished"))?;
    let dofs: Vec<usize> = links
        .iter()
        .map(|&l| {
            mb.link(l)
                .map(|l| l.assembly_id())
                .ok_or_else(|| err("bad multibody link"))
        })
        .collect::<Result<_, _>>()?;
    let mut disp = vec![0.0; mb.ndofs()];
    for (k, &dof) in dofs.iter().enumerate() {
        disp[dof] = q[model.q_index(mcplan_model::JointId(k))];
    }
    mb.apply_displacements(&disp);
    for dof in 0..mb.ndofs() {
        mb.armature_mut()[dof] = if dofs.contains(&dof) { settings.armature } else { 0.0 };
        mb.damping_mut()[dof] = 0.0;
    }
    mb.forward_kinematics(&world.bodies, true);
    mb.update_rigid_bodies(&mut world.bodies, true);
    debug_assert!(
        mb.link(links[0])
            .is_some_and(|l| l.joint.coords()[REVOLUTE_COORD].is_finite())
    );

    Ok(RapierEngine {
        world,
        bodies,
        multibody,
        links: links.into_iter().zip(dofs).collect(),
        axes,
        parents,
        commands: vec![JointCommand::default(); model.joints.len()],
        forces: Vec::new(),
        explicit: Vec::new(),
        actuation: settings.actuation,
        contact_distance: settings.contact_distance,
        steps: 0,
        nq_base: model.base_nq(),
        root_offset,
    })
}

/// The ground (solid 0) as a large slab under its height, and every obstacle (solid k + 1)
/// as a fixed cuboid, each with its friction.
fn add_scene(world: &mut PhysicsWorld, scene: &Scene) {
    let ground = world.bodies.insert(RigidBodyBuilder::fixed().build());
    let slab = ColliderBuilder::cuboid(100.0, 100.0, 1.0)
        .translation(Vector::new(0.0, 0.0, scene.ground.height - 1.0))
        .friction(scene.ground.friction)
        .friction_combine_rule(CoefficientCombineRule::Min)
        .collision_groups(SCENE_GROUPS)
        .user_data(SCENE_TAG | Solid::Ground.index() as u128)
        .build();
    world.colliders.insert_with_parent(slab, ground, &mut world.bodies);
    for (k, o) in scene.obstacles.iter().enumerate() {
        let h = o.half_extents();
        let c = ColliderBuilder::cuboid(h.x, h.y, h.z)
            .position(to_pose(&o.world_from_box()))
            .friction(o.friction)
            .friction_combine_rule(CoefficientCombineRule::Min)
            .collision_groups(SCENE_GROUPS)
            .user_data(SCENE_TAG | Solid::Obstacle(k).index() as u128)
            .build();
        world.colliders.insert_with_parent(c, ground, &mut world.bodies);
    }
}

/// A collider for one model shape placed at `body_from_shape`.
fn collider(geometry: &Geometry, body_from_shape: &Iso3) -> Option<ColliderBuilder> {
    let builder = match geometry {
        Geometry::Box { half_extents: h } => ColliderBuilder::cuboid(h.x, h.y, h.z),
        Geometry::Sphere { radius } => ColliderBuilder::ball(*radius),
        Geometry::Capsule { radius, half_length } => ColliderBuilder::capsule_z(*half_length, *radius),
        Geometry::Cylinder { radius, half_length } => {
            // parry cylinders run along y, the model's along z.
            let y_to_z = Iso3::from_parts(
                Default::default(),
                nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), std::f64::consts::FRAC_PI_2),
            );
            return Some(
                ColliderBuilder::cylinder(*half_length, *radius).position(to_pose(&(body_from_shape * y_to_z))),
            );
        }
        Geometry::Mesh { vertices, .. } => {
            let points: Vec<Vector> = vertices.iter().map(to_vec).collect();
            ColliderBuilder::convex_hull(&points)?
        }
    };
    Some(builder.position(to_pose(body_from_shape)))
}
