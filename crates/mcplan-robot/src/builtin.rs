//! The robots shipped inside the binary: COMAN 23-DOF (`coman`) and 29-DOF (`coman29`).
//! Their capsule URDFs and profiles are compiled in, so they need no files at run time; so
//! are the mesh URDFs and the simplified collision meshes (840 KB) of their exact geometry,
//! and the visual meshes (5.4 MB) for viewers, linked in only by a program that asks for them.

use crate::error::RobotError;
use crate::profile::RobotProfile;
use crate::robot::Robot;

/// Names of the built-in robots.
pub const BUILTIN_ROBOTS: [&str; 2] = ["coman", "coman29"];

const COMAN_PROFILE: &str = include_str!("../../../assets/models/coman/coman.toml");
const COMAN_URDF: &str = include_str!("../../../assets/models/coman/coman_no_forearms_capsules.urdf");
const COMAN29_PROFILE: &str = include_str!("../../../assets/models/coman/coman29.toml");
const COMAN29_URDF: &str = include_str!("../../../assets/models/coman/coman_no_xtion_capsules.urdf");

const COMAN_EXACT_URDF: &str = include_str!("../../../assets/models/coman/coman_no_forearms.urdf");
const COMAN29_EXACT_URDF: &str = include_str!("../../../assets/models/coman/coman_no_xtion.urdf");

macro_rules! simple_meshes {
    ($($name:literal),* $(,)?) => {
        /// The simplified collision meshes the mesh URDFs name (`meshes/simple/NAME`).
        const SIMPLE_MESHES: &[(&str, &[u8])] = &[
            $(($name, include_bytes!(concat!("../../../assets/models/coman/meshes/simple/", $name)))),*
        ];
    };
}
simple_meshes!(
    "Arm0.STL",
    "Arm1.STL",
    "Arm2.STL",
    "Elbow.STL",
    "Forearm0.STL",
    "Forearm1.STL",
    "Forearm2.STL",
    "ForearmOld.STL",
    "Leg0.STL",
    "Leg1.STL",
    "Leg2.STL",
    "Leg3.STL",
    "Leg4.STL",
    "SoftHandOpen.STL",
    "Torso1.STL",
    "Torso2.STL",
    "Torso3.STL",
    "Waist.STL",
);

macro_rules! visual_meshes {
    ($($name:literal),* $(,)?) => {
        /// The visual meshes the mesh URDFs name (`meshes/NAME`).
        const VISUAL_MESHES: &[(&str, &[u8])] = &[
            $(($name, include_bytes!(concat!("../../../assets/models/coman/meshes/", $name)))),*
        ];
    };
}
visual_meshes!(
    "Arm0.STL",
    "Arm1.STL",
    "Arm2.STL",
    "Elbow.STL",
    "Forearm0.STL",
    "Forearm1.STL",
    "Forearm2.STL",
    "ForearmOld.STL",
    "Leg0.STL",
    "Leg1.STL",
    "Leg2.STL",
    "Leg3.STL",
    "Leg4.STL",
    "SoftHandOpen.STL",
    "Torso1.STL",
    "Torso2.STL",
    "Torso3.STL",
    "Waist.STL",
);

/// A compiled-in visual mesh by the name a built-in mesh URDF gives it.
fn builtin_visual_mesh(name: &str) -> Result<Vec<u8>, String> {
    let file = name.strip_prefix("meshes/").unwrap_or(name);
    VISUAL_MESHES
        .iter()
        .find(|(n, _)| *n == file)
        .map(|(_, bytes)| bytes.to_vec())
        .ok_or_else(|| format!("visual mesh {name:?} is not compiled in"))
}

/// The visual shapes of a built-in robot (its mesh URDF's `<visual>` elements, meshes
/// compiled in), placed on the bodies of `robot`'s model.
pub fn builtin_visuals(name: &str, robot: &Robot) -> Result<Vec<mcplan_model::VisualShape>, RobotError> {
    let urdf = match name {
        "coman" => COMAN_EXACT_URDF,
        "coman29" => COMAN29_EXACT_URDF,
        _ => return Err(RobotError::UnknownBuiltin(name.to_string())),
    };
    Ok(mcplan_model::visual_shapes(
        urdf,
        &robot.model,
        &mut builtin_visual_mesh,
    )?)
}

/// A compiled-in collision mesh by the name a built-in mesh URDF gives it.
fn builtin_mesh(name: &str) -> Result<Vec<u8>, String> {
    let file = name.strip_prefix("meshes/simple/").unwrap_or(name);
    SIMPLE_MESHES
        .iter()
        .find(|(n, _)| *n == file)
        .map(|(_, bytes)| bytes.to_vec())
        .ok_or_else(|| format!("mesh {name:?} is not compiled in"))
}

/// The profile text and URDF text of a built-in robot.
pub fn builtin_sources(name: &str) -> Option<(&'static str, &'static str)> {
    match name {
        "coman" => Some((COMAN_PROFILE, COMAN_URDF)),
        "coman29" => Some((COMAN29_PROFILE, COMAN29_URDF)),
        _ => None,
    }
}

/// Loads a built-in robot by name.
pub fn builtin(name: &str) -> Result<Robot, RobotError> {
    let (profile, urdf) = builtin_sources(name).ok_or_else(|| RobotError::UnknownBuiltin(name.to_string()))?;
    let robot = Robot::new(RobotProfile::from_toml(profile)?, urdf, None)?;
    let exact = match name {
        "coman" => COMAN_EXACT_URDF,
        _ => COMAN29_EXACT_URDF,
    };
    robot.with_exact_geometry(exact, &mut builtin_mesh)
}
