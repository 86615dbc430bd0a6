//! `mcplan simulate --plan DIR`: execute a plan folder's `motion.json` in the physics
//! simulator and write `simulation.json`, `simulation.svg`, `simulation_trajectory.csv` (the
//! simulated configurations, laid out as `trajectory.csv` with the base in front) and
//! `simulation_forces.csv` (the normal force on each contact point and link that carried any).
//!
//! The scene is, in order: the plan folder's own `scene.toml` (what the motion was planned
//! for), else `--scene` (a built-in name or a TOML path), else the built-in
//! `thesis_simulation`. A plan folder carries its scene so a replay cannot silently run in
//! another world; the summary says which scene was used.

use std::path::Path;

use anyhow::{Context, Result, bail};
use mcplan_sim::{EngineKind, SimulationSettings, plot_svg, simulate};
use mcplan_trajectory::Motion;

use super::folder::{plan_scene, read_artifact};

/// What `mcplan simulate` was asked.
pub struct Options<'a> {
    /// The plan folder (holds `motion.json`).
    pub plan: &'a Path,
    /// Engine name.
    pub engine: &'a str,
    /// `--scene`, if given.
    pub scene: Option<&'a str>,
    /// Where to write the results (default: the plan folder).
    pub out: Option<&'a Path>,
    /// A settings file (JSON), if given.
    pub settings: Option<&'a Path>,
}

/// Runs the simulation and returns the summary to print.
pub fn run(o: &Options) -> Result<String> {
    let engine = match EngineKind::from_name(o.engine) {
        Some(e) => e,
        None if o.engine == "mujoco" => bail!("engine \"mujoco\" needs a build with the `mujoco` feature"),
        None => bail!("unknown engine {:?} (available: rapier, mujoco)", o.engine),
    };
    let motion_path = o.plan.join("motion.json");
    let text = read_artifact(o.plan, "motion.json")?;
    let motion =
        Motion::from_json(&text).with_context(|| format!("{} is not a valid motion", motion_path.display()))?;
    let robot = crate::io::load_robot(&motion.robot).with_context(|| format!("robot of {}", motion_path.display()))?;
    let (scene, scene_source) = plan_scene(o.plan, o.scene)?;

    let base: SimulationSettings = match o.settings {
        Some(path) => crate::io::read_json(path, "settings")?,
        None => SimulationSettings::default(),
    };
    let settings = SimulationSettings { engine, ..base };
    settings.validate()?;
    let (report, timings) = simulate(&robot, &scene, &motion, &settings)?;
    let svg = plot_svg(&report)?;
    let mut csv = Vec::new();
    report.write_configurations_csv(&robot.model, &mut csv)?;
    let mut forces = Vec::new();
    report.write_contact_forces_csv(&mut forces)?;

    let out = o.out.unwrap_or(o.plan);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let json_path = out.join("simulation.json");
    let svg_path = out.join("simulation.svg");
    let csv_path = out.join("simulation_trajectory.csv");
    let forces_path = out.join("simulation_forces.csv");
    std::fs::write(&json_path, report.to_json()).with_context(|| format!("cannot write {}", json_path.display()))?;
    std::fs::write(&svg_path, svg).with_context(|| format!("cannot write {}", svg_path.display()))?;
    std::fs::write(&csv_path, csv).with_context(|| format!("cannot write {}", csv_path.display()))?;
    std::fs::write(&forces_path, forces).with_context(|| format!("cannot write {}", forces_path.display()))?;

    let page = super::report::write(o.plan, out)?;
    let mut text = format!("scene: {scene_source}\n");
    text += &report.summary();
    text += &timings.summary();
    text += &format!(
        "wrote {}, {}, {} and {}\n",
        json_path.display(),
        svg_path.display(),
        csv_path.display(),
        forces_path.display()
    );
    text += &format!("wrote {}\n", page.display());
    Ok(text)
}
