//! The plan folder: its files serialised whole before any is written (a failure leaves no
//! half-written folder behind), the scene a plan was made for, and `timings.json`.

use std::path::Path;

use anyhow::{Context, Result};
use mcplan_plan::{ContactSequence, KeyFrames, MotionPlan, PlanTimings, TransitionsFile};
use mcplan_scene::Scene;
use serde::Serialize;

/// The scene used when neither the plan folder nor `--scene` gives one.
pub const DEFAULT_SCENE: &str = "thesis_simulation";

/// The format version of `timings.json`.
type TimingsFormat = mcplan_model::math::FormatVersion<1, 0>;

/// `timings.json`: every wall time of the run, and nothing else (the rest of the folder
/// depends only on the inputs and settings).
#[derive(Serialize)]
pub struct Timings<'a> {
    pub schema_version: TimingsFormat,
    /// The whole run (ms).
    pub total_ms: f64,
    /// The planning stages that ran.
    pub plan: &'a PlanTimings,
    /// The simulation (ms), if it ran.
    pub simulation_ms: Option<f64>,
    /// Simulated over wall time, if it ran.
    pub real_time_factor: Option<f64>,
}

impl<'a> Timings<'a> {
    /// The times of a run that planned and did not simulate.
    pub fn planned(total_ms: f64, plan: &'a PlanTimings) -> Self {
        Self {
            schema_version: TimingsFormat::CURRENT,
            total_ms,
            plan,
            simulation_ms: None,
            real_time_factor: None,
        }
    }
}

/// Files of a plan folder, serialised, to write together.
#[derive(Default)]
pub struct Files(Vec<(&'static str, String)>);

impl Files {
    /// `value` as pretty JSON in `name`.
    pub fn json(&mut self, name: &'static str, value: &impl Serialize) -> Result<&mut Self> {
        self.0.push((name, serde_json::to_string_pretty(value)? + "\n"));
        Ok(self)
    }

    /// `text` in `name`.
    pub fn text(&mut self, name: &'static str, text: String) -> &mut Self {
        self.0.push((name, text));
        self
    }

    /// The key-frame stage's artifacts: the retargeted sequence and the key-frames.
    pub fn keyframes(&mut self, sequence: &ContactSequence, keyframes: &KeyFrames) -> Result<&mut Self> {
        self.json("contact_sequence.json", sequence)?
            .json("keyframes.json", keyframes)
    }

    /// The motion stage's artifacts: transitions, motion, the trajectory sampled at `rate`
    /// (Hz), and the scene it was planned for (so `mcplan simulate --plan DIR` runs it there).
    pub fn motion(&mut self, plan: &MotionPlan, rate: f64, scene: &Scene) -> Result<&mut Self> {
        let mut csv = Vec::new();
        plan.motion.trajectory.write_csv(rate, &mut csv)?;
        let transitions = TransitionsFile {
            schema_version: Default::default(),
            transitions: plan.transitions.clone(),
        };
        self.json("transitions.json", &transitions)?
            .json("motion.json", &plan.motion)?
            .text("trajectory.csv", String::from_utf8(csv)?)
            .scene(scene)
    }

    /// The scene a plan is for.
    pub fn scene(&mut self, scene: &Scene) -> Result<&mut Self> {
        Ok(self.text("scene.toml", toml::to_string(scene)?))
    }

    /// Writes every file into `dir`, creating it.
    pub fn write(&self, dir: &Path) -> Result<()> {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        for (name, text) in &self.0 {
            let path = dir.join(name);
            std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        }
        Ok(())
    }
}

/// The scene of a plan folder, and where it came from: the folder's own `scene.toml` (what
/// it was planned for), else `--scene`, else [`DEFAULT_SCENE`].
pub fn plan_scene(dir: &Path, spec: Option<&str>) -> Result<(Scene, String)> {
    let own = dir.join("scene.toml");
    if own.is_file() {
        let text = crate::io::read_text(&own)?;
        let scene = Scene::from_toml(&text).with_context(|| format!("{}", own.display()))?;
        let note = if spec.is_some() {
            " (--scene ignored: the plan folder has its own)"
        } else {
            ""
        };
        return Ok((scene, format!("{}{note}", own.display())));
    }
    let spec = spec.unwrap_or(DEFAULT_SCENE);
    Ok((crate::io::load_scene(spec)?, spec.to_string()))
}

/// The file `name` of the plan folder `dir`, which must exist: its text.
pub fn read_artifact(dir: &Path, name: &str) -> Result<String> {
    if !dir.exists() {
        anyhow::bail!("plan folder {} does not exist", dir.display());
    }
    if !dir.is_dir() {
        anyhow::bail!("plan folder {} is not a directory", dir.display());
    }
    let path = dir.join(name);
    if !path.is_file() {
        anyhow::bail!("plan folder {} has no {name}", dir.display());
    }
    crate::io::read_text(&path)
}
