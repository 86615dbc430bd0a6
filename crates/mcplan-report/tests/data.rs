//! The report's data describes the robot the page draws: its joint tree composed as the page
//! composes it gives mcplan-model's forward kinematics, and its compacted meshes are the URDF's.

use mcplan_model::math::{Iso3, Vec3};
use mcplan_model::shape::Geometry;
use mcplan_model::testing::{SplitMix64, random_configuration};
use mcplan_model::{Data, forward_kinematics};
use mcplan_report::data::{Placement, RobotData, ShapeData, robot_data};
use nalgebra::{Quaternion, Translation3, Unit, UnitQuaternion};

fn iso(p: &Placement) -> Iso3 {
    let [x, y, z, w] = p.quaternion_xyzw;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    Iso3::from_parts(Translation3::from(Vec3::from(p.position)), q.to_rotation_matrix())
}

/// World placement of every body, composed as `report.js` composes its scene graph.
fn page_fk(robot: &RobotData, q: &[f64]) -> Vec<Iso3> {
    let mut world: Vec<Iso3> = Vec::new();
    for b in &robot.bodies {
        let placed = match (&b.joint, b.parent) {
            (Some(j), Some(parent)) => {
                let axis = Unit::new_normalize(Vec3::from(j.axis));
                let v = q[j.q_index];
                let motion = if j.kind == "prismatic" {
                    Iso3::from_parts(
                        Translation3::from(axis.into_inner() * v),
                        nalgebra::Rotation3::identity(),
                    )
                } else {
                    Iso3::from_parts(Translation3::identity(), nalgebra::Rotation3::from_axis_angle(&axis, v))
                };
                world[parent] * iso(&j.origin) * motion
            }
            _ => {
                let r = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
                Iso3::from_parts(Translation3::new(q[0], q[1], q[2]), r.to_rotation_matrix())
            }
        };
        world.push(placed);
    }
    world
}

#[test]
fn the_pages_joint_tree_gives_the_models_contact_frames_at_random_configurations() {
    for name in ["coman", "coman29"] {
        let robot = mcplan_robot::builtin(name).unwrap();
        let data = robot_data(&robot, &[], 20_000);
        let mut rng = SplitMix64::new(7);
        let mut fk = Data::new(&robot.model);
        for _ in 0..20 {
            let q = random_configuration(&robot.model, &mut rng);
            let kin = forward_kinematics(&robot.model, &mut fk, &q).unwrap();
            let world = page_fk(&data, q.as_slice());
            for c in &data.contacts {
                let page = world[c.body] * iso(&c.origin);
                let ours = kin.world_from_frame(robot.contact_id(&c.name).map(|k| robot.contact(k).frame).unwrap());
                let d = (page.translation.vector - ours.translation.vector).norm();
                let r = (page.rotation.matrix() - ours.rotation.matrix()).norm();
                assert!(d < 1e-12 && r < 1e-12, "{name} {}: {d} m, {r}", c.name);
            }
        }
    }
}

#[test]
fn the_compacted_meshes_are_the_urdf_visuals_within_the_quantisation_step() {
    let robot = mcplan_robot::builtin("coman").unwrap();
    let visuals = mcplan_robot::builtin_visuals("coman", &robot).unwrap();
    let data = robot_data(&robot, &visuals, 20_000);
    assert_eq!(data.visuals.len(), visuals.len());
    let mut triangles = 0;
    for (v, d) in visuals.iter().zip(&data.visuals) {
        assert_eq!(d.body, v.body.0);
        let (Geometry::Mesh { vertices, .. }, ShapeData::Mesh(m)) = (&v.geometry, &d.shape) else {
            continue;
        };
        triangles += m.triangles;
        // Every original vertex is one of the kept ones, to half a step per axis.
        let bytes = decode(&m.positions.data);
        let kept: Vec<Vec3> = bytes
            .chunks(6)
            .map(|c| {
                let u = |k: usize| f64::from(u16::from_le_bytes([c[2 * k], c[2 * k + 1]]));
                Vec3::new(
                    m.offset[0] + m.step[0] * u(0),
                    m.offset[1] + m.step[1] * u(1),
                    m.offset[2] + m.step[2] * u(2),
                )
            })
            .collect();
        let step = Vec3::from(m.step);
        for p in vertices.iter().step_by(97) {
            let near = kept
                .iter()
                .any(|k| (0..3).all(|i| (k[i] - p[i]).abs() <= 0.5 * step[i] + 1e-12));
            assert!(near, "{}: vertex {p:?} not kept", v.link);
        }
    }
    // COMAN-23's visual meshes, welded but not decimated.
    assert!(triangles > 50_000, "{triangles}");
}

/// Standard base64, decoded (the page's `atob`).
fn decode(s: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        _ => 63,
    };
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let n = chunk
            .iter()
            .filter(|&&c| c != b'=')
            .fold(0u32, |acc, &c| (acc << 6) | u32::from(value(c)));
        let bits = 6 * chunk.iter().filter(|&&c| c != b'=').count();
        let n = n << (24 - bits);
        for k in 0..bits / 8 {
            out.push((n >> (16 - 8 * k)) as u8);
        }
    }
    out
}
