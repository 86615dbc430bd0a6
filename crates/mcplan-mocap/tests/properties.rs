//! Property tests: BVH write/read round trips and FK against rotation matrices on random
//! hierarchies; random and mutated bytes never panic a reader; generic CSV round trips.

use mcplan_mocap::readers::bvh::{Bvh, BvhJoint, Channel, parse_bvh};
use mcplan_mocap::{ReadOptions, read_bytes};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

const CHANNELS: [Channel; 6] = [
    Channel::Xposition,
    Channel::Yposition,
    Channel::Zposition,
    Channel::Xrotation,
    Channel::Yrotation,
    Channel::Zrotation,
];

/// A random hierarchy: joint k's parent is any earlier joint, channel sets in random orders
/// (the root has at least one: a BVH without channels has empty frame rows), some leaves end
/// sites; `frames` rows of random values.
fn hierarchy() -> impl Strategy<Value = Bvh> {
    (1usize..12, 1usize..4)
        .prop_flat_map(|(n, frames)| {
            let joints = (0..n)
                .map(|k| {
                    (
                        0..k.max(1),
                        prop::array::uniform3(-50.0f64..50.0),
                        Just(CHANNELS.to_vec()).prop_shuffle(),
                        0usize..7,
                        prop::bool::weighted(0.2),
                    )
                        .prop_map(move |(parent, offset, chans, count, end)| BvhJoint {
                            name: format!("j{k}"),
                            parent: (k > 0).then_some(parent),
                            offset,
                            channels: if k > 0 && end {
                                Vec::new()
                            } else {
                                chans[..count.max(usize::from(k == 0))].to_vec()
                            },
                            end_site: k > 0 && end,
                        })
                })
                .collect::<Vec<_>>();
            (joints, Just(frames))
        })
        .prop_flat_map(|(mut joints, frames)| {
            // End sites have no children: re-parent any child of an end site onto the root.
            for k in 0..joints.len() {
                if let Some(p) = joints[k].parent
                    && joints[p].end_site
                {
                    joints[k].parent = Some(0);
                }
            }
            // The writer emits depth first, so order the joints that way.
            let order = depth_first(&joints);
            let remap: Vec<usize> = {
                let mut r = vec![0; joints.len()];
                for (new, &old) in order.iter().enumerate() {
                    r[old] = new;
                }
                r
            };
            let mut sorted: Vec<BvhJoint> = order.iter().map(|&o| joints[o].clone()).collect();
            for j in &mut sorted {
                j.parent = j.parent.map(|p| remap[p]);
                if j.end_site {
                    j.name = format!("{}_End", "x");
                }
            }
            // End-site names follow their parent, as the reader names them.
            for k in 0..sorted.len() {
                if sorted[k].end_site {
                    let base = format!("{}_End", sorted[sorted[k].parent.unwrap()].name);
                    let mut name = base.clone();
                    let mut i = 2;
                    while sorted[..k].iter().any(|o| o.name == name) {
                        name = format!("{base}{i}");
                        i += 1;
                    }
                    sorted[k].name = name;
                }
            }
            let width: usize = sorted.iter().map(|j| j.channels.len()).sum();
            (
                Just(sorted),
                prop::collection::vec(prop::collection::vec(-180.0f64..180.0, width), frames),
                0.001f64..0.1,
            )
        })
        .prop_map(|(joints, motion, frame_time)| Bvh {
            joints,
            frame_time,
            motion,
        })
}

fn depth_first(joints: &[BvhJoint]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut stack = vec![0usize];
    while let Some(j) = stack.pop() {
        out.push(j);
        let mut children: Vec<usize> = (0..joints.len()).filter(|&c| joints[c].parent == Some(j)).collect();
        children.reverse();
        stack.extend(children);
    }
    out
}

fn axis_matrix(c: Channel, deg: f64) -> Matrix3<f64> {
    let (s, co) = deg.to_radians().sin_cos();
    match c {
        Channel::Xrotation => Matrix3::new(1.0, 0.0, 0.0, 0.0, co, -s, 0.0, s, co),
        Channel::Yrotation => Matrix3::new(co, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, co),
        Channel::Zrotation => Matrix3::new(co, -s, 0.0, s, co, 0.0, 0.0, 0.0, 1.0),
        _ => Matrix3::identity(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn bvh_round_trips_and_fk_matches_rotation_matrices(bvh in hierarchy()) {
        let text = bvh.to_text();
        let back = parse_bvh(&text).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        prop_assert_eq!(&back, &bvh);
        for f in 0..bvh.motion.len() {
            let poses = bvh.world_poses(f);
            let mut world: Vec<(Vector3<f64>, Matrix3<f64>)> = Vec::new();
            let mut k = 0;
            for j in &bvh.joints {
                let mut t = Vector3::from(j.offset);
                let mut r = Matrix3::identity();
                for &c in &j.channels {
                    let v = bvh.motion[f][k];
                    k += 1;
                    match c {
                        Channel::Xposition => t.x += v,
                        Channel::Yposition => t.y += v,
                        Channel::Zposition => t.z += v,
                        _ => r *= axis_matrix(c, v),
                    }
                }
                world.push(match j.parent {
                    None => (t, r),
                    Some(p) => (world[p].0 + world[p].1 * t, world[p].1 * r),
                });
            }
            for ((p, q), (wp, wr)) in poses.iter().zip(&world) {
                prop_assert!((p - wp).norm() < 1e-9 * (1.0 + wp.norm()));
                prop_assert!((q.to_rotation_matrix().matrix() - wr).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn random_bytes_never_panic_a_reader(bytes in prop::collection::vec(any::<u8>(), 0..2048), ext in 0usize..6) {
        let name = ["x.c3d", "x.bvh", "x.trc", "x.csv", "x.txt", "x.json"][ext];
        let _ = read_bytes(name, &bytes, &ReadOptions::default());
    }

    #[test]
    fn random_text_with_format_keywords_never_panics(
        words in prop::collection::vec(prop::sample::select(vec![
            "HIERARCHY", "ROOT", "JOINT", "End", "Site", "{", "}", "OFFSET", "CHANNELS", "3", "6", "0",
            "Xrotation", "Zposition", "MOTION", "Frames:", "Frame", "Time:", "1", "0.1", "-2.5", "\n", "nan",
        ]), 0..80)
    ) {
        let text = words.join(" ");
        let _ = read_bytes("x.bvh", text.as_bytes(), &ReadOptions::default());
    }

    #[test]
    fn mutated_c3d_headers_and_parameters_never_panic(
        edits in prop::collection::vec((0usize..14_336, any::<u8>()), 1..8),
        cut in prop::option::of(512usize..40_000),
    ) {
        let mut bytes = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/mocap/ezc3d_vicon_sample.c3d")).unwrap();
        for (i, b) in edits {
            bytes[i] = b;
        }
        if let Some(c) = cut {
            bytes.truncate(c);
        }
        let _ = read_bytes("x.c3d", &bytes, &ReadOptions::default());
    }

    #[test]
    fn generic_csv_round_trips(
        names in prop::collection::btree_set("[A-Za-z][A-Za-z0-9]{0,6}", 1..5),
        rows in prop::collection::vec(prop::collection::vec(prop::option::weighted(0.9, -10.0f64..10.0), 15), 1..20),
    ) {
        let names: Vec<String> = names.into_iter().collect();
        let mut text = String::from("time");
        for n in &names {
            text += &format!(",{n}_x,{n}_y,{n}_z");
        }
        text.push('\n');
        for (i, r) in rows.iter().enumerate() {
            text += &format!("{}", i as f64 * 0.01);
            for cell in &r[..3 * names.len()] {
                text += &cell.map_or(",".to_string(), |v| format!(",{v}"));
            }
            text.push('\n');
        }
        let rec = read_bytes("x.csv", text.as_bytes(), &ReadOptions::default()).unwrap();
        prop_assert_eq!(rec.frames(), rows.len());
        for (m, n) in names.iter().enumerate() {
            let t = rec.point(n).unwrap();
            for (i, r) in rows.iter().enumerate() {
                let cells = [r[3 * m], r[3 * m + 1], r[3 * m + 2]];
                match t.at(i) {
                    Some(p) => prop_assert_eq!([Some(p.x), Some(p.y), Some(p.z)], cells),
                    None => prop_assert!(cells.iter().any(Option::is_none)),
                }
            }
        }
    }
}
