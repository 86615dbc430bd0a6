//! `mcplan report DIR`: (re)builds a plan folder's `report.html` from its artifacts, read
//! through their types. `climb --out` and `simulate` call [`write()`] after writing theirs.
//!
//! Only `motion.json` is required. `keyframes.json`, `transitions.json`, `summary.json` (its
//! validation), `scene.toml` and the simulation (`simulation.json` with
//! `simulation_trajectory.csv` and `simulation_forces.csv`) are used when present; one that is
//! present but unreadable is an error, and nothing is written.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use mcplan_plan::{KeyFrames, Transition, TransitionsFile, ValidationReport};
use mcplan_robot::Robot;
use mcplan_scene::Scene;
use mcplan_sim::{CONFIGURATIONS_CSV, FORCES_CSV, SimulationReport};
use mcplan_trajectory::Motion;
use serde::Deserialize;

/// The file `write` makes.
pub const REPORT_HTML: &str = "report.html";

/// The part of `summary.json` a report shows.
#[derive(Deserialize)]
struct Summary {
    validation: ValidationReport,
}

/// A plan folder's artifacts, typed.
pub struct PlanFolder {
    /// `motion.json`.
    pub motion: Motion,
    /// The robot it names.
    pub robot: Robot,
    /// `scene.toml`, else the built-in `thesis_simulation`.
    pub scene: Scene,
    /// `keyframes.json`.
    pub keyframes: Option<KeyFrames>,
    /// `transitions.json`.
    pub transitions: Option<Vec<Transition>>,
    /// `summary.json`'s validation.
    pub validation: Option<ValidationReport>,
    /// `simulation.json` with its CSVs read back.
    pub simulation: Option<SimulationReport>,
}

/// Reads `dir/name` as `T` from JSON when the file exists.
fn optional_json<T: serde::de::DeserializeOwned>(dir: &Path, name: &str) -> Result<Option<T>> {
    let path = dir.join(name);
    if !path.exists() {
        return Ok(None);
    }
    Ok(Some(crate::io::read_json(&path, name)?))
}

impl PlanFolder {
    /// Reads the plan artifacts from `plan` and, with `results`, the simulation's from there.
    pub fn read(plan: &Path, results: Option<&Path>) -> Result<Self> {
        if !plan.is_dir() {
            bail!("plan folder {} does not exist or is not a directory", plan.display());
        }
        let motion_path = plan.join("motion.json");
        if !motion_path.is_file() {
            bail!("plan folder {} has no motion.json", plan.display());
        }
        let motion = Motion::from_json(&crate::io::read_text(&motion_path)?)
            .with_context(|| format!("{} is not a valid motion", motion_path.display()))?;
        let robot =
            crate::io::load_robot(&motion.robot).with_context(|| format!("robot of {}", motion_path.display()))?;
        let scene_path = plan.join("scene.toml");
        let scene = if scene_path.exists() {
            Scene::from_toml(&crate::io::read_text(&scene_path)?)
                .with_context(|| format!("{}", scene_path.display()))?
        } else {
            crate::io::load_scene(super::folder::DEFAULT_SCENE)?
        };
        let keyframes = optional_json(plan, "keyframes.json")?;
        let transitions = optional_json::<TransitionsFile>(plan, "transitions.json")?.map(|f| f.transitions);
        let validation = optional_json::<Summary>(plan, "summary.json")?.map(|s| s.validation);
        let simulation = match results {
            Some(dir) => read_simulation(dir, &robot)?,
            None => None,
        };
        Ok(Self {
            motion,
            robot,
            scene,
            keyframes,
            transitions,
            validation,
            simulation,
        })
    }
}

/// `simulation.json` with the configurations and forces of its CSVs, when it exists.
fn read_simulation(dir: &Path, robot: &Robot) -> Result<Option<SimulationReport>> {
    let Some(mut report) = optional_json::<SimulationReport>(dir, "simulation.json")? else {
        return Ok(None);
    };
    let configurations = dir.join(CONFIGURATIONS_CSV);
    if configurations.exists() {
        report.read_configurations_csv(&robot.model, &crate::io::read_text(&configurations)?)?;
    }
    let forces = dir.join(FORCES_CSV);
    if forces.exists() {
        report.read_contact_forces_csv(&crate::io::read_text(&forces)?)?;
    }
    Ok(Some(report))
}

/// Writes `results/report.html` from the plan in `plan` and the simulation in `results`.
pub fn write(plan: &Path, results: &Path) -> Result<PathBuf> {
    let folder = PlanFolder::read(plan, Some(results))?;
    let visuals = crate::io::load_visuals(&folder.motion.robot, &folder.robot)?;
    let title = format!(
        "mcplan: {} on {}",
        folder.robot.profile.name,
        folder.scene.name.as_deref().unwrap_or("the plan folder's scene")
    );
    let inputs = mcplan_report::ReportInputs {
        title: &title,
        robot: &folder.robot,
        visuals: &visuals,
        scene: &folder.scene,
        motion: &folder.motion,
        keyframes: folder.keyframes.as_ref(),
        transitions: folder.transitions.as_deref(),
        validation: folder.validation.as_ref(),
        simulation: folder.simulation.as_ref(),
    };
    let html = mcplan_report::render(&inputs, &mcplan_report::ReportSettings::default())?;
    std::fs::create_dir_all(results).with_context(|| format!("cannot create {}", results.display()))?;
    let path = results.join(REPORT_HTML);
    std::fs::write(&path, html).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(path)
}

/// `mcplan report DIR`.
pub fn run(dir: &Path) -> Result<String> {
    let path = write(dir, dir)?;
    let size = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
    Ok(format!("wrote {} ({:.1} MB)\n", path.display(), size as f64 / 1e6))
}
