//! `mcplan sweep`: plan the climb at several obstacle heights and execute each plan under the
//! perturbations a user meets — the box 1–3 cm higher or lower than planned (the thesis's real
//! box varied by 1–3 cm), another friction, the robot started a few centimetres off — in
//! parallel, with a progress bar; prints a success table and writes it as CSV.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use mcplan_plan::{ContactSequence, Plan, PlanSettings, PlanningContext, Workspace};
use mcplan_scene::Scene;
use mcplan_sim::{SimulationSettings, simulate};
use rayon::prelude::*;

/// What `mcplan sweep` was asked.
pub struct Options<'a> {
    /// Robot name or profile path.
    pub robot: &'a str,
    /// Scene name or path (the box is the first obstacle).
    pub scene: &'a str,
    /// Demonstration (contact sequence) path; default: the shipped one.
    pub demo: Option<&'a Path>,
    /// Planned box heights (m); empty: the scene's.
    pub heights: &'a [f64],
    /// Executed box height minus planned (m).
    pub box_offsets: &'a [f64],
    /// Executed friction coefficients (ground and box).
    pub frictions: &'a [f64],
    /// Executed start offsets along the approach (m): the robot this much nearer the box.
    pub start_offsets: &'a [f64],
    /// Planner settings file (JSON), if given; else the defaults.
    pub plan_settings: Option<&'a Path>,
    /// Simulation settings file (JSON), if given; else the defaults.
    pub sim_settings: Option<&'a Path>,
    /// Worker threads (0: one per core).
    pub jobs: usize,
    /// CSV output path.
    pub out: Option<&'a Path>,
}

/// One executed case.
#[derive(Clone, Debug)]
struct Case {
    perturbation: String,
    scene: Scene,
}

/// One row of the result.
struct Row {
    height: f64,
    perturbation: String,
    planned: bool,
    /// The plan passed its validation.
    validated: bool,
    success: bool,
    fell: Option<f64>,
    contact_losses: usize,
    /// Total time planned supports were absent (s).
    lost: f64,
    /// Total time the plan's clock waited for late landings (s).
    waited: f64,
    unplanned: usize,
    real_time_factor: f64,
    note: String,
}

/// Plans and simulates every case; fails only on bad input.
pub fn run(o: &Options) -> Result<String> {
    // Read before planning: a bad file stops the sweep before anything runs.
    let settings = match o.plan_settings {
        Some(path) => crate::io::read_plan_settings(path)?,
        None => PlanSettings::default(),
    };
    let sim_settings = crate::io::read_simulation_settings(o.sim_settings)?;
    let robot = crate::io::load_robot(o.robot)?;
    let base = crate::io::load_scene(o.scene)?;
    let Some(obstacle) = base.obstacles.first() else {
        bail!("scene {}: a sweep needs an obstacle to vary", o.scene);
    };
    let box_name = obstacle.name.clone();
    for (flag, values) in [("--heights", o.heights), ("--box-offsets", o.box_offsets)] {
        if let Some(v) = values.iter().find(|v| !v.is_finite()) {
            bail!("{flag}: {v} is not a number of metres");
        }
    }
    if let Some(v) = o.frictions.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        bail!("--frictions: {v} is not a positive friction coefficient");
    }
    if let Some(v) = o.start_offsets.iter().find(|v| !v.is_finite()) {
        bail!("--start-offsets: {v} is not a number of metres");
    }
    let sequence = match o.demo {
        Some(path) => {
            let text = crate::io::read_text(path)?;
            if path.extension().is_some_and(|e| e == "json") {
                ContactSequence::from_json(&text)
            } else {
                ContactSequence::from_toml(&text)
            }
            .with_context(|| format!("{}", path.display()))?
        }
        None => ContactSequence::from_toml(super::climb::DEFAULT_DEMO)?,
    };
    let heights: Vec<f64> = if o.heights.is_empty() {
        vec![obstacle.top_height() - base.ground.height]
    } else {
        o.heights.to_vec()
    };
    // The planned scenes, and every executed case of each.
    let mut planned = Vec::new();
    for &h in &heights {
        let scene = base
            .with_obstacle_height(&box_name, h)
            .with_context(|| format!("--heights {h}"))?;
        let mut cases = vec![Case {
            perturbation: "as planned".into(),
            scene: scene.clone(),
        }];
        for &d in o.box_offsets {
            let executed = scene
                .with_obstacle_height(&box_name, h + d)
                .with_context(|| format!("--box-offsets {d} at height {h}"))?;
            cases.push(Case {
                perturbation: format!("box {:+.0} mm", d * 1e3),
                scene: executed,
            });
        }
        for &mu in o.frictions {
            let mut executed = scene.clone();
            executed.ground.friction = mu;
            executed.obstacles.iter_mut().for_each(|b| b.friction = mu);
            cases.push(Case {
                perturbation: format!("friction {mu:.2}"),
                scene: executed,
            });
        }
        for &dx in o.start_offsets {
            // The robot `dx` nearer the box is the box `dx` nearer the robot.
            let mut executed = scene.clone();
            executed.obstacles.iter_mut().for_each(|b| b.center[0] -= dx);
            executed
                .validate()
                .with_context(|| format!("--start-offsets {dx} at height {h}"))?;
            cases.push(Case {
                perturbation: format!("start {:+.0} mm", dx * 1e3),
                scene: executed,
            });
        }
        planned.push((h, scene, cases));
    }
    let total: usize = planned.iter().map(|(_, _, c)| c.len()).sum();
    let bar = ProgressBar::new(total as u64);
    if let Ok(style) = ProgressStyle::with_template("{bar:30} {pos}/{len} cases {msg} ({elapsed})") {
        bar.set_style(style);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(o.jobs)
        .build()
        .context("cannot start the worker threads")?;
    let rows: Vec<Row> = pool.install(|| {
        planned
            .par_iter()
            .flat_map(|(h, scene, cases)| {
                // One plan per height, executed under each perturbation.
                let plan = plan(&robot, scene, &sequence, &settings);
                cases
                    .par_iter()
                    .map(|case| {
                        let row = execute(&robot, *h, case, plan.as_ref(), &sim_settings);
                        bar.inc(1);
                        row
                    })
                    .collect::<Vec<_>>()
            })
            .collect()
    });
    bar.finish_and_clear();
    let csv = to_csv(&rows);
    if let Some(path) = o.out {
        std::fs::write(path, &csv).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(table(&rows))
}

/// The plan at one height, through the whole pipeline (a plan that fails its validation is
/// still executed, and the row says so).
fn plan(
    robot: &mcplan_robot::Robot,
    scene: &Scene,
    sequence: &ContactSequence,
    settings: &PlanSettings,
) -> Result<Plan, String> {
    let ctx = PlanningContext::new(robot, scene).map_err(|e| e.to_string())?;
    let mut ws = Workspace::new(&robot.model);
    mcplan_plan::plan(&ctx, &mut ws, sequence, settings).map_err(|e| e.to_string())
}

fn execute(
    robot: &mcplan_robot::Robot,
    height: f64,
    case: &Case,
    plan: Result<&Plan, &String>,
    settings: &SimulationSettings,
) -> Row {
    let mut row = Row {
        height,
        perturbation: case.perturbation.clone(),
        planned: plan.is_ok(),
        validated: plan.is_ok_and(|p| p.validation.passed),
        success: false,
        fell: None,
        contact_losses: 0,
        lost: 0.0,
        waited: 0.0,
        unplanned: 0,
        real_time_factor: 0.0,
        note: String::new(),
    };
    match plan {
        Err(reason) => row.note = format!("not planned: {reason}"),
        Ok(plan) => match simulate(robot, &case.scene, &plan.motion.motion, settings) {
            Ok((r, timings)) => {
                row.success = r.success;
                row.fell = r.fell.as_ref().map(|f| f.time);
                row.contact_losses = r.contact_losses.len();
                row.lost = time_lost(&r.contact_losses);
                row.waited = r.landing_waits.iter().fold(0.0, |a, w| a + w.duration);
                row.unplanned = r.unplanned_contacts.len();
                row.real_time_factor = timings.real_time_factor;
                row.note = r.outcome;
            }
            Err(e) => row.note = format!("simulation failed: {e}"),
        },
    }
    row.note = row.note.replace(['\n', ','], " ");
    row
}

fn to_csv(rows: &[Row]) -> String {
    let mut t = String::from(
        "height_m,perturbation,planned,validated,success,fell_at_s,contact_losses,lost_s,waited_s,unplanned_contacts,real_time_factor,note\n",
    );
    for r in rows {
        let _ = writeln!(
            t,
            "{},{},{},{},{},{},{},{:.2},{:.2},{},{:.2},{}",
            r.height,
            r.perturbation,
            r.planned,
            r.validated,
            r.success,
            r.fell.map(|t| format!("{t:.2}")).unwrap_or_default(),
            r.contact_losses,
            r.lost,
            r.waited,
            r.unplanned,
            r.real_time_factor,
            r.note
        );
    }
    t
}

fn table(rows: &[Row]) -> String {
    let ok = rows.iter().filter(|r| r.success).count();
    let mut t = format!("{ok} of {} cases succeed\n", rows.len());
    let _ = writeln!(
        t,
        "{:>7}  {:<15} {:<8} {:<9} {:<8} {:>8} {:>6} {:>8} {:>10} {:>10} {:>6}  outcome",
        "height",
        "executed",
        "planned",
        "validated",
        "success",
        "fell (s)",
        "losses",
        "lost (s)",
        "waited (s)",
        "unplanned",
        "RTF"
    );
    for r in rows {
        let _ = writeln!(
            t,
            "{:>7.3}  {:<15} {:<8} {:<9} {:<8} {:>8} {:>6} {:>8.1} {:>10.1} {:>10} {:>6.1}  {}",
            r.height,
            r.perturbation,
            r.planned,
            r.validated,
            r.success,
            r.fell.map(|t| format!("{t:.1}")).unwrap_or_else(|| "-".into()),
            r.contact_losses,
            r.lost,
            r.waited,
            r.unplanned,
            r.real_time_factor,
            r.note
        );
    }
    t
}

/// Total time planned supports were absent (s). A fold from +0: an empty `f64` sum is −0,
/// which the table and the CSV would print as "-0.0".
fn time_lost(losses: &[mcplan_sim::ContactLoss]) -> f64 {
    losses.iter().fold(0.0, |a, l| a + (l.end - l.start))
}

#[cfg(test)]
mod tests {
    use super::time_lost;

    #[test]
    fn no_loss_is_zero_time_lost_and_prints_without_a_sign() {
        assert_eq!(format!("{:.1}", time_lost(&[])), "0.0");
        let loss = |start: f64, end: f64| mcplan_sim::ContactLoss {
            contact: "LHand".into(),
            surface: "box.top".into(),
            planned: [0.0, 10.0],
            start,
            end,
        };
        assert!((time_lost(&[loss(1.0, 1.5), loss(2.0, 4.25)]) - 2.75).abs() < 1e-12);
    }
}
