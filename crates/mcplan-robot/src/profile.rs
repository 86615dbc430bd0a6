//! The robot profile file format (TOML, DESIGN.md §3): what a planner needs to know about a
//! robot beyond its URDF. Plain data; [`crate::Robot`] resolves it against a model.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

/// A robot profile as written in its TOML file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotProfile {
    /// Short name (`coman`).
    pub name: String,
    /// One line for humans.
    #[serde(default)]
    pub description: String,
    /// URDF path, relative to the profile file.
    pub urdf: String,
    /// Which collision shapes to use.
    pub collision: CollisionRepresentation,
    /// A URDF of the same kinematic tree whose collision elements are the links' meshes
    /// (relative to the profile file). Capsules over-approximate some links by centimetres
    /// (COMAN's waist capsule by 3 cm at the thighs), so a self-collision between capsules is
    /// confirmed on the convex hulls of these meshes before it is reported.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact_collision_urdf: Option<String>,
    /// The URDF's root link, the floating base.
    pub base_frame: String,
    /// Frames used to report heights.
    pub landmarks: Landmarks,
    /// The home standing posture.
    pub home: HomePosture,
    /// Named contact points.
    pub contacts: Vec<ContactPointSpec>,
    /// Kinematic chains.
    pub chains: Vec<ChainSpec>,
    /// Joints run under impedance control.
    #[serde(default)]
    pub impedance_joints: Vec<String>,
    /// Joints that self-position (θd = θ) once the arms are in contact.
    #[serde(default)]
    pub self_positioning_joints: Vec<String>,
}

/// How collision geometry is read from the URDF.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CollisionRepresentation {
    /// Every `<cylinder>` is read as a capsule (the `*_capsules.urdf` files).
    Capsules,
    /// Collision meshes are loaded (STL).
    Meshes,
    /// Shapes as the URDF writes them, meshes skipped.
    Urdf,
}

/// Frames whose heights `mcplan robot info` reports.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Landmarks {
    /// A sole frame: heights are measured above it.
    pub sole: String,
    /// The knee joint.
    pub knee: String,
    /// The hip joint.
    pub hip: String,
    /// The shoulder joint.
    pub shoulder: String,
}

/// Home posture: joint angles (rad); the base height puts the soles on the ground.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HomePosture {
    /// Joint angles by name; missing joints are 0.
    pub joints: BTreeMap<String, f64>,
}

/// What kind of contact a point makes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactKind {
    /// A sphere (possibly of zero radius) touching a surface: 3-D position contact.
    Point,
    /// A flat face lying on a surface: 6-D contact.
    Surface,
}

/// A contact point of the profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactPointSpec {
    /// Name (`LHand`, `LFoot` …), also the name of the frame added to the model.
    pub name: String,
    /// URDF link or frame it is attached to.
    pub frame: String,
    /// Position in `frame` (m): a point contact's sphere centre, a surface contact's origin.
    pub offset: [f64; 3],
    /// Point or surface.
    pub kind: ContactKind,
    /// Sphere radius of a point contact (m).
    #[serde(default)]
    pub radius: f64,
    /// Outward normal of a surface contact, in `frame` axes.
    #[serde(default)]
    pub normal: Option<[f64; 3]>,
    /// Polygon of a surface contact, in `frame` coordinates (m).
    #[serde(default)]
    pub vertices: Vec<[f64; 3]>,
}

/// What a kinematic chain is, for the roles that depend on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ChainKind {
    /// An arm: its supports are hands and forearms.
    Arm,
    /// A leg: it ends in a sole.
    Leg,
}

/// A kinematic chain of the profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainSpec {
    /// Name (`left_arm` …).
    pub name: String,
    /// What the chain is (`arm`, `leg`): the simulator releases the ankles once an arm
    /// supports, and the legs' reach scales a demonstration to the robot.
    pub kind: ChainKind,
    /// Its joints, root to tip.
    pub joints: Vec<String>,
    /// Its contact points, nearest the root first.
    pub contacts: Vec<String>,
    /// Frame at the chain's supported mass (shoulder, hip; thesis §4.2.3).
    pub supported_mass_frame: String,
}

impl RobotProfile {
    /// Parses a profile from TOML text.
    pub fn from_toml(text: &str) -> Result<Self, crate::RobotError> {
        toml::from_str(text).map_err(|e| crate::RobotError::Profile {
            message: one_line(e.message()),
            line: e.span().map(|s| line_of(text, s.start)),
        })
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}
