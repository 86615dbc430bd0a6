//! DeepMimic motion clips and character files (JSON). The character's `Skeleton.Joints` give
//! the joint tree (parent, `Attach*` offset, type); a motion frame is `[duration, root position
//! (3), root rotation (w, x, y, z), then per joint in ID order: 4 numbers (w, x, y, z) for a
//! spherical joint, 1 angle about local z for a revolute one, none for a fixed one]`. DeepMimic
//! is y up, metres; its quaternions are not always unit, so they are normalised.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use serde::Deserialize;

use crate::MocapError;
use crate::recording::{LengthUnit, OrientationTrack, ReadOptions, Recording, Track, UpAxis};

/// DeepMimic's `humanoid3d` character (MIT, Peng et al. 2018), used when none is given.
pub const HUMANOID3D_CHARACTER: &str = include_str!("../../../../assets/mocap/deepmimic/humanoid3d_character.txt");

fn err(m: impl Into<String>) -> MocapError {
    MocapError::DeepMimic(m.into())
}

#[derive(Deserialize)]
struct CharacterFile {
    #[serde(rename = "Skeleton")]
    skeleton: Skeleton,
}

#[derive(Deserialize)]
struct Skeleton {
    #[serde(rename = "Joints")]
    joints: Vec<JointDef>,
}

#[derive(Deserialize)]
struct JointDef {
    #[serde(rename = "ID")]
    id: i64,
    #[serde(rename = "Name")]
    name: String,
    #[serde(rename = "Type")]
    kind: String,
    #[serde(rename = "Parent")]
    parent: i64,
    #[serde(rename = "AttachX")]
    x: f64,
    #[serde(rename = "AttachY")]
    y: f64,
    #[serde(rename = "AttachZ")]
    z: f64,
}

#[derive(Deserialize)]
struct MotionFile {
    #[serde(rename = "Frames")]
    frames: Vec<Vec<f64>>,
}

/// A joint's degrees of freedom in a motion frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dofs {
    Root,
    Spherical,
    Revolute,
    Fixed,
}

impl Dofs {
    fn width(self) -> usize {
        match self {
            Self::Root => 7,
            Self::Spherical => 4,
            Self::Revolute => 1,
            Self::Fixed => 0,
        }
    }
}

struct Joint {
    name: String,
    parent: Option<usize>,
    offset: Vector3<f64>,
    dofs: Dofs,
}

fn character(text: &str) -> Result<Vec<Joint>, MocapError> {
    let file: CharacterFile =
        serde_json::from_str(text).map_err(|e| err(format!("character file: {}", MocapError::one_line(e))))?;
    let mut joints: Vec<Joint> = Vec::new();
    for (i, j) in file.skeleton.joints.iter().enumerate() {
        if j.id != i as i64 {
            return Err(err(format!(
                "character joint {:?} has ID {}, expected {i}",
                j.name, j.id
            )));
        }
        let parent = match j.parent {
            -1 if i == 0 => None,
            p if p >= 0 && (p as usize) < i => Some(p as usize),
            p => {
                return Err(err(format!(
                    "character joint {:?}: parent {p} is not an earlier joint",
                    j.name
                )));
            }
        };
        let dofs = match (parent, j.kind.as_str()) {
            (None, _) => Dofs::Root,
            (Some(_), "spherical") => Dofs::Spherical,
            (Some(_), "revolute") => Dofs::Revolute,
            (Some(_), "fixed") => Dofs::Fixed,
            (Some(_), k) => return Err(err(format!("character joint {:?}: unsupported type {k:?}", j.name))),
        };
        let offset = Vector3::new(j.x, j.y, j.z);
        if !offset.iter().all(|v| v.is_finite()) {
            return Err(err(format!("character joint {:?}: offset is not finite", j.name)));
        }
        joints.push(Joint {
            name: j.name.clone(),
            parent,
            offset,
            dofs,
        });
    }
    if joints.is_empty() {
        return Err(err("character file has no joint"));
    }
    Ok(joints)
}

fn unit_quaternion(q: &[f64], what: &str, frame: usize) -> Result<UnitQuaternion<f64>, MocapError> {
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    let n = q.norm();
    if !(n.is_finite() && n > 0.5) {
        return Err(err(format!("frame {frame}: {what} quaternion has norm {n}")));
    }
    Ok(UnitQuaternion::from_quaternion(q))
}

/// Reads a DeepMimic motion (`motion` JSON text) on its character (`options.character`, default
/// the shipped `humanoid3d`): world positions and orientations of every joint.
pub fn read_deepmimic(motion: &str, options: &ReadOptions) -> Result<Recording, MocapError> {
    let joints = character(options.character.as_deref().unwrap_or(HUMANOID3D_CHARACTER))?;
    let file: MotionFile = serde_json::from_str(motion).map_err(|e| err(MocapError::one_line(e)))?;
    let width = 1 + joints.iter().map(|j| j.dofs.width()).sum::<usize>();
    if file.frames.is_empty() {
        return Err(err("no frame"));
    }
    let mut times = Vec::with_capacity(file.frames.len());
    let mut t = 0.0;
    for (i, f) in file.frames.iter().enumerate() {
        if f.len() != width {
            return Err(err(format!(
                "frame {i} has {} numbers, the character needs {width}",
                f.len()
            )));
        }
        if let Some(v) = f.iter().find(|v| !v.is_finite()) {
            return Err(err(format!("frame {i}: {v} is not finite")));
        }
        times.push(t);
        // Durations, not a fixed rate: the last one is 0 and clips may mix frame lengths.
        if i + 1 < file.frames.len() && f[0] <= 0.0 {
            return Err(err(format!("frame {i} has duration {} (must be positive)", f[0])));
        }
        t += f[0];
    }
    let n = file.frames.len();
    let mut rec = Recording::new("deepmimic", times);
    rec.points = joints
        .iter()
        .map(|j| Track {
            name: j.name.clone(),
            samples: Vec::with_capacity(n),
        })
        .collect();
    rec.orientations = joints
        .iter()
        .map(|j| OrientationTrack {
            name: j.name.clone(),
            samples: Vec::with_capacity(n),
        })
        .collect();
    let mut world: Vec<(Vector3<f64>, UnitQuaternion<f64>)> = Vec::with_capacity(joints.len());
    for (i, f) in file.frames.iter().enumerate() {
        world.clear();
        let mut k = 1;
        for j in &joints {
            let pose = match j.dofs {
                Dofs::Root => {
                    let p = Vector3::new(f[k], f[k + 1], f[k + 2]) + j.offset;
                    (p, unit_quaternion(&f[k + 3..k + 7], &j.name, i)?)
                }
                d => {
                    let local = match d {
                        Dofs::Spherical => unit_quaternion(&f[k..k + 4], &j.name, i)?,
                        Dofs::Revolute => UnitQuaternion::from_axis_angle(&Vector3::z_axis(), f[k]),
                        _ => UnitQuaternion::identity(),
                    };
                    let (pp, pr) = world[j.parent.unwrap_or(0)];
                    (pp + pr * j.offset, pr * local)
                }
            };
            k += j.dofs.width();
            world.push(pose);
        }
        for (m, (p, r)) in world.iter().enumerate() {
            rec.points[m].samples.push([p.x, p.y, p.z]);
            rec.orientations[m].samples.push([r.i, r.j, r.k, r.w]);
        }
    }
    rec.normalise(
        options.units.unwrap_or(LengthUnit::Metre),
        options.up.unwrap_or(UpAxis::Y),
    );
    rec.validate().map_err(|e| err(e.to_string()))?;
    Ok(rec)
}
