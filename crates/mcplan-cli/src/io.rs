//! All file access of mcplan: robots from built-in names or profile paths, JSON inputs.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use mcplan_robot::{Robot, RobotProfile, builtin, builtin_sources};

/// The largest text input read (a profile, URDF, scene, mapping, sequence, IK problem,
/// settings file or plan folder's `motion.json`): 64 MiB. The thesis climb's `motion.json` is
/// 0.4 MB; a URDF is further bounded by `MAX_URDF_BYTES`, a recording by its own reader.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;
/// The largest collision mesh read (COMAN's largest STL is 0.7 MB).
pub const MAX_MESH_BYTES: u64 = 64 << 20;

/// The file's size, refused over `limit` bytes with a message naming the limit.
fn checked_size(path: &Path, limit: u64, what: &str) -> Result<()> {
    let meta = std::fs::metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
    if meta.is_dir() {
        bail!("{} is a directory, expected a file", path.display());
    }
    if meta.len() > limit {
        bail!(
            "{} is {} bytes, more than the {} MiB limit for {what}",
            path.display(),
            meta.len(),
            limit >> 20
        );
    }
    Ok(())
}

/// Reads a whole text file, naming it in the error.
pub fn read_text(path: &Path) -> Result<String> {
    checked_size(path, MAX_TEXT_BYTES, "input files (MAX_TEXT_BYTES)")?;
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

/// Reads and parses a JSON file into `T`, with the file name and position in the error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let text = read_text(path)?;
    serde_json::from_str(&text).with_context(|| format!("{what} {} is not valid", path.display()))
}

/// Planner settings from a JSON file (a `PlanSettings`; keys left out keep their defaults,
/// and the validation's velocity limit follows the trajectory's unless given), validated.
pub fn read_plan_settings(path: &Path) -> Result<mcplan_plan::PlanSettings> {
    let value: serde_json::Value = read_json(path, "plan settings")?;
    let settings = mcplan_plan::PlanSettings::from_json_value(value)
        .with_context(|| format!("plan settings {} is not valid", path.display()))?;
    settings
        .validate()
        .with_context(|| format!("plan settings {}", path.display()))?;
    Ok(settings)
}

/// Simulation settings from a JSON file (keys left out keep their defaults), validated; the
/// defaults without one.
pub fn read_simulation_settings(path: Option<&Path>) -> Result<mcplan_sim::SimulationSettings> {
    let settings: mcplan_sim::SimulationSettings = match path {
        Some(path) => read_json(path, "simulation settings")?,
        None => mcplan_sim::SimulationSettings::default(),
    };
    settings.validate()?;
    Ok(settings)
}

/// A robot from a built-in name (`coman`, `coman29`) or a profile path.
pub fn load_robot(spec: &str) -> Result<Robot> {
    Ok(load_robot_sourced(spec)?.value)
}

/// A value read from an input, and the SHA-256 of what it was read from (its provenance).
pub struct Sourced<T> {
    /// The value.
    pub value: T,
    /// Lower-case hex SHA-256 of the input's bytes.
    pub sha256: String,
}

/// Lower-case hex SHA-256 of `parts`, each followed by a NUL byte.
pub fn sha256(parts: &[&[u8]]) -> String {
    use sha2::Digest as _;
    let mut hasher = sha2::Sha256::new();
    for p in parts {
        hasher.update(p);
        hasher.update([0u8]);
    }
    hasher.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// [`load_robot`], with the hash of its profile and URDF texts (meshes not included).
pub fn load_robot_sourced(spec: &str) -> Result<Sourced<Robot>> {
    if let Some((profile, urdf)) = builtin_sources(spec) {
        return Ok(Sourced {
            value: builtin(spec)?,
            sha256: sha256(&[profile.as_bytes(), urdf.as_bytes()]),
        });
    }
    let path = Path::new(spec);
    if !path.exists() && !spec.contains('/') && !spec.ends_with(".toml") {
        bail!("unknown robot {spec:?} (built-in: coman, coman29; or give a profile path)");
    }
    let text = read_text(path)?;
    let profile = RobotProfile::from_toml(&text).with_context(|| format!("in {}", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let (urdf_path, urdf) = (dir.join(&profile.urdf), read_text(&dir.join(&profile.urdf))?);
    let exact = profile.exact_collision_urdf.clone();
    let robot = Robot::new(profile, &urdf, Some(&mut mesh_loader(&urdf_path)))
        .with_context(|| format!("in {}", urdf_path.display()))?;
    let sha256 = sha256(&[text.as_bytes(), urdf.as_bytes()]);
    let Some(exact) = exact else {
        return Ok(Sourced { value: robot, sha256 });
    };
    let exact_path = dir.join(&exact);
    let exact_urdf = read_text(&exact_path)?;
    let value = robot
        .with_exact_geometry(&exact_urdf, &mut mesh_loader(&exact_path))
        .with_context(|| format!("in {}", exact_path.display()))?;
    Ok(Sourced { value, sha256 })
}

/// The visual shapes of a robot loaded by [`load_robot`] from `spec`: a built-in's compiled-in
/// meshes, or the `<visual>` elements of the URDF a profile names, meshes read beside it.
pub fn load_visuals(spec: &str, robot: &Robot) -> Result<Vec<mcplan_model::VisualShape>> {
    if builtin_sources(spec).is_some() {
        return Ok(mcplan_robot::builtin_visuals(spec, robot)?);
    }
    let path = Path::new(spec);
    let text = read_text(path)?;
    let profile = RobotProfile::from_toml(&text).with_context(|| format!("in {}", path.display()))?;
    let urdf_path = path.parent().unwrap_or(Path::new(".")).join(&profile.urdf);
    let urdf = read_text(&urdf_path)?;
    mcplan_model::visual_shapes(&urdf, &robot.model, &mut mesh_loader(&urdf_path))
        .with_context(|| format!("visuals of {}", urdf_path.display()))
}

/// Reads the meshes a URDF at `urdf_path` names.
fn mesh_loader(urdf_path: &Path) -> impl FnMut(&str) -> Result<Vec<u8>, String> {
    let urdf_dir = urdf_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    move |name: &str| {
        let p = resolve_mesh(&urdf_dir, name);
        checked_size(&p, MAX_MESH_BYTES, "meshes (MAX_MESH_BYTES)").map_err(|e| format!("{e:#}"))?;
        std::fs::read(&p).map_err(|e| format!("cannot read {}: {e}", p.display()))
    }
}

/// Mesh names are relative to the URDF, or `package://PKG/rest`, read as `rest` next to it.
fn resolve_mesh(urdf_dir: &Path, name: &str) -> PathBuf {
    let rel = name.strip_prefix("file://").unwrap_or(name);
    let rel = match rel.strip_prefix("package://") {
        Some(r) => r.split_once('/').map_or(r, |(_, rest)| rest),
        None => rel,
    };
    let p = Path::new(rel);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        urdf_dir.join(p)
    }
}

/// A built-in scene name or a scene TOML path.
pub fn load_scene(spec: &str) -> Result<mcplan_scene::Scene> {
    Ok(load_scene_sourced(spec)?.value)
}

/// [`load_scene`], with the hash of its TOML text.
pub fn load_scene_sourced(spec: &str) -> Result<Sourced<mcplan_scene::Scene>> {
    if let (Some(value), Some(text)) = (mcplan_scene::builtin(spec), mcplan_scene::builtin_source(spec)) {
        return Ok(Sourced {
            value,
            sha256: sha256(&[text.as_bytes()]),
        });
    }
    let path = Path::new(spec);
    if !path.exists() && !spec.contains('/') && !spec.ends_with(".toml") {
        anyhow::bail!(
            "unknown scene {spec:?} (built-in: {}; or give a scene TOML path)",
            mcplan_scene::BUILTIN_SCENES.join(", ")
        );
    }
    let text = read_text(path)?;
    let value = mcplan_scene::Scene::from_toml(&text).with_context(|| format!("{}", path.display()))?;
    Ok(Sourced {
        value,
        sha256: sha256(&[text.as_bytes()]),
    })
}

/// A shipped mapping name or a mapping TOML path.
pub fn load_mapping(spec: &str) -> Result<mcplan_mocap::MappingProfile> {
    if let Some(m) = mcplan_mocap::MappingProfile::builtin(spec) {
        return Ok(m?);
    }
    let path = Path::new(spec);
    if !path.exists() && !spec.contains('/') && !spec.ends_with(".toml") {
        let names: Vec<&str> = mcplan_mocap::BUILTIN_MAPPINGS.iter().map(|(n, _)| *n).collect();
        bail!(
            "unknown mapping {spec:?} (built-in: {}; or give a mapping TOML path)",
            names.join(", ")
        );
    }
    let text = read_text(path)?;
    mcplan_mocap::MappingProfile::from_toml(&text).with_context(|| format!("{}", path.display()))
}

/// The text of a mapping named as `load_mapping` takes it (for its provenance).
pub fn mapping_source(spec: &str) -> Result<String> {
    if let Some((_, text)) = mcplan_mocap::BUILTIN_MAPPINGS.iter().find(|(n, _)| *n == spec) {
        return Ok(text.to_string());
    }
    read_text(Path::new(spec))
}
