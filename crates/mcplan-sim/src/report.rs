//! The simulation report (`simulation.json`).

use std::io::Write;

use mcplan_model::Model;
use serde::{Deserialize, Serialize};

use crate::{SimError, SimulationSettings};

/// The plan-folder name of [`SimulationReport::write_configurations_csv`]'s file.
pub const CONFIGURATIONS_CSV: &str = "simulation_trajectory.csv";
/// The plan-folder name of [`SimulationReport::write_contact_forces_csv`]'s file.
pub const FORCES_CSV: &str = "simulation_forces.csv";

/// The rows after the header of a CSV whose header must be `header` and whose first column
/// must be `times`, in order (each row's other columns).
fn read_rows(file: &'static str, text: &str, header: &[String], times: &[f64]) -> Result<Vec<Vec<f64>>, SimError> {
    let bad = |line: usize, reason: String| SimError::Csv {
        file,
        reason: format!("line {line}: {reason}"),
    };
    let mut lines = text.lines();
    let found = lines.next().unwrap_or("");
    if found != header.join(",") {
        let shown: String = found.chars().take(80).collect();
        return Err(bad(
            1,
            format!("the header is not the one written for this model ({shown:?}…)"),
        ));
    }
    let mut rows = Vec::with_capacity(times.len());
    for (k, line) in lines.enumerate() {
        let n = k + 2;
        let values: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| bad(n, "a value is not a finite number".into()))?;
        if values.len() != header.len() {
            return Err(bad(n, format!("{} values for {} columns", values.len(), header.len())));
        }
        match times.get(k) {
            Some(&t) if t == values[0] => {}
            Some(&t) => return Err(bad(n, format!("time {} where the report has {t}", values[0]))),
            None => return Err(bad(n, format!("more rows than the report's {} samples", times.len()))),
        }
        rows.push(values[1..].to_vec());
    }
    if rows.len() != times.len() {
        return Err(bad(
            rows.len() + 1,
            format!("{} rows for the report's {} samples", rows.len(), times.len()),
        ));
    }
    Ok(rows)
}
use crate::contact_log::{ContactLoss, ContactRecord, UnplannedContact};
use crate::plan_clock::LandingWait;

/// When and how the robot fell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fall {
    /// Simulated time the threshold was crossed (s).
    pub time: f64,
    /// Base height above the ground then (m).
    pub base_height: f64,
    /// The planned base height then (m).
    pub planned_base_height: f64,
    /// Angle between the base z axis and the planned one then (rad).
    pub tilt: f64,
    /// Which threshold: `base drop` or `tilt`.
    pub reason: String,
}

/// Tracking error of one joint against the planned reference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointTracking {
    /// Joint name.
    pub joint: String,
    /// Control mode (`pid`, `impedance`).
    pub mode: String,
    /// Root-mean-square of reference − measured (rad).
    pub rms: f64,
    /// Largest |reference − measured| (rad).
    pub max: f64,
}

/// Peak actuator torque of one joint.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointTorque {
    /// Joint name.
    pub joint: String,
    /// Largest |τ| commanded (N·m), evaluated at the start of each step.
    pub peak: f64,
    /// When (s).
    pub time: f64,
    /// The URDF effort limit (N·m), if any.
    pub effort_limit: Option<f64>,
}

/// Time series for plots, at the settings' `plot_rate_hz`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSeries {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Base (pelvis) height above the ground (m).
    pub base_height: Vec<f64>,
    /// Signed distance of the CoM xy inside the support polygon of the detected contacts
    /// (m, positive inside); `None` when fewer than three contact points are detected.
    pub com_margin: Vec<Option<f64>>,
    /// Angle between the simulated and the planned base orientation (rad).
    #[serde(default)]
    pub base_tilt_error: Vec<f64>,
    /// Distance of the simulated base from its planned position (m).
    #[serde(default)]
    pub base_position_error: Vec<f64>,
    /// Horizontal distance of the simulated CoM from the planned one (m).
    #[serde(default)]
    pub com_error: Vec<f64>,
    /// Signed margin of the planned CoM in the polygon of the detected contacts (m), as
    /// `com_margin`: where it is small the plan itself leaves no room, where only
    /// `com_margin` is, execution drifted.
    #[serde(default)]
    pub planned_com_margin: Vec<Option<f64>>,
}

/// What happened when a motion was executed: `simulation.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationReport {
    /// Engine name.
    pub engine: String,
    /// Robot name.
    pub robot: String,
    /// The settings the run used.
    pub settings: SimulationSettings,
    /// Planned motion duration (s).
    pub motion_duration: f64,
    /// Simulated time (s): the motion, the plan's waits for late landings and the settling,
    /// or less if it fell.
    pub simulated_time: f64,
    /// Climb succeeded: not fallen, and at the end supported by the obstacle alone (no
    /// ground contact) with the base above the obstacle's top.
    pub success: bool,
    /// One line saying why (not) a success.
    pub outcome: String,
    /// When the self-positioning joints (ankles) were released (θd = θ, eq. 4.32): the start
    /// of the first hand or elbow support phase; `None` if never (or disabled). From then on
    /// an ankle is released only while its foot is a planned support.
    pub self_positioning_from: Option<f64>,
    /// The fall, if the base dropped or tilted past the thresholds.
    pub fell: Option<Fall>,
    /// Base position at the end (m).
    pub final_base_position: [f64; 3],
    /// Every contact point's touching intervals, per surface.
    pub contacts: Vec<ContactRecord>,
    /// Planned supports absent longer than `contact_loss_time`.
    pub contact_losses: Vec<ContactLoss>,
    /// The plan's clock waiting for late landings (`landing_wait`), in the order they
    /// ended; the planned phases and losses are on the simulation's clock, shifted by them.
    #[serde(default)]
    pub landing_waits: Vec<LandingWait>,
    /// Contacts no planned phase explains, longer than `contact_loss_time`.
    pub unplanned_contacts: Vec<UnplannedContact>,
    /// The motion's planned contact phases on the simulation's clock (shifted by the landing
    /// waits), the last ones extended through settling.
    pub planned_phases: Vec<mcplan_trajectory::SupportInterval>,
    /// Per-joint tracking error.
    pub tracking: Vec<JointTracking>,
    /// Largest RMS tracking error over the joints (rad).
    pub tracking_rms_max: f64,
    /// Largest tracking error of any joint at any time (rad).
    pub tracking_max: f64,
    /// Per-joint peak torques.
    pub peak_torques: Vec<JointTorque>,
    /// Time series for the plot.
    pub series: TimeSeries,
    /// The simulated configurations `q` (DESIGN.md §2: base position, base quaternion xyzw,
    /// joints in model order) at the times of `series`. Not part of `simulation.json` (tens
    /// of megabytes as JSON); [`SimulationReport::write_configurations_csv`] writes them.
    #[serde(skip)]
    pub configurations: Vec<Vec<f64>>,
    /// The normal force on each contact point and link at the times of `series`. Not part of
    /// `simulation.json`; [`SimulationReport::write_contact_forces_csv`] writes them.
    #[serde(skip)]
    pub contact_forces: ContactForces,
}

/// How long a run took on the machine it ran on: beside the [`SimulationReport`], which
/// depends only on its inputs and settings.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationTimings {
    /// Wall-clock time of the run (s), from the engine built to the report made.
    pub wall_time: f64,
    /// Simulated time over wall-clock time.
    pub real_time_factor: f64,
}

impl SimulationTimings {
    /// The timings of `simulated_time` (s) run in `wall_time` (s).
    pub fn new(simulated_time: f64, wall_time: f64) -> Self {
        Self {
            wall_time,
            real_time_factor: simulated_time / wall_time.max(1e-9),
        }
    }

    /// One line for a person.
    pub fn summary(&self) -> String {
        format!(
            "  real-time factor {:.1} ({:.1} s wall)\n",
            self.real_time_factor, self.wall_time
        )
    }
}

/// Normal forces per contact point or link over time, summed over the engine's contacts on it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactForces {
    /// Contact point names, then `link:<body>` for touches away from every contact point.
    pub names: Vec<String>,
    /// Per sample: the force on each of `names` after the step (N).
    pub samples: Vec<Vec<f64>>,
}

impl SimulationReport {
    /// The simulated motion as CSV, one row per `series` time: `time`, then the base
    /// (`base_x, base_y, base_z, base_qx, base_qy, base_qz, base_qw`, floating-base models
    /// only), then the joints under their model names, as `trajectory.csv` names them. With
    /// the planned `trajectory.csv` beside it, a replay or a plot compares the two directly.
    pub fn write_configurations_csv(&self, model: &Model, out: &mut impl Write) -> std::io::Result<()> {
        // A report read back from simulation.json has no configurations (they are not kept
        // there): refuse rather than write a header alone.
        if self.configurations.len() != self.series.time.len() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "the report holds {} configurations for {} samples (one read back from JSON has none)",
                    self.configurations.len(),
                    self.series.time.len()
                ),
            ));
        }
        let mut header = vec!["time".to_string()];
        if model.is_floating() {
            header.extend(["base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"].map(String::from));
        }
        header.extend(model.joints.iter().map(|j| j.name.clone()));
        writeln!(out, "{}", header.join(","))?;
        for (t, q) in self.series.time.iter().zip(&self.configurations) {
            if q.len() != model.nq() {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidInput,
                    format!("a configuration has {} entries, the model {}", q.len(), model.nq()),
                ));
            }
            write!(out, "{t}")?;
            for v in q {
                write!(out, ",{v}")?;
            }
            writeln!(out)?;
        }
        Ok(())
    }

    /// The contact forces as CSV, one row per `series` time: `time`, then the normal force
    /// (N) on each contact point or link that carried any, under its name.
    pub fn write_contact_forces_csv(&self, out: &mut impl Write) -> std::io::Result<()> {
        let f = &self.contact_forces;
        if f.samples.len() != self.series.time.len() || f.samples.iter().any(|s| s.len() != f.names.len()) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                format!(
                    "the report holds {} force samples for {} times (one read back from JSON has none)",
                    f.samples.len(),
                    self.series.time.len()
                ),
            ));
        }
        let used: Vec<usize> = (0..f.names.len())
            .filter(|&i| f.samples.iter().any(|s| s[i] > 0.0))
            .collect();
        write!(out, "time")?;
        for &i in &used {
            write!(out, ",{}", f.names[i])?;
        }
        writeln!(out)?;
        for (t, s) in self.series.time.iter().zip(&f.samples) {
            write!(out, "{t}")?;
            for &i in &used {
                write!(out, ",{}", s[i])?;
            }
            writeln!(out)?;
        }
        Ok(())
    }

    /// Reads back what [`SimulationReport::write_configurations_csv`] wrote into
    /// `configurations`: the header must be the one written for `model`, and the rows the
    /// report's `series` times, in order.
    pub fn read_configurations_csv(&mut self, model: &Model, text: &str) -> Result<(), SimError> {
        let mut header = vec!["time".to_string()];
        if model.is_floating() {
            header.extend(["base_x", "base_y", "base_z", "base_qx", "base_qy", "base_qz", "base_qw"].map(String::from));
        }
        header.extend(model.joints.iter().map(|j| j.name.clone()));
        let rows = read_rows(CONFIGURATIONS_CSV, text, &header, &self.series.time)?;
        self.configurations = rows;
        Ok(())
    }

    /// Reads back what [`SimulationReport::write_contact_forces_csv`] wrote into
    /// `contact_forces`: `time`, then one column per contact point or link, at the report's
    /// `series` times.
    pub fn read_contact_forces_csv(&mut self, text: &str) -> Result<(), SimError> {
        let first = text.lines().next().unwrap_or("");
        let header: Vec<String> = first.split(',').map(str::to_string).collect();
        if header.first().map(String::as_str) != Some("time") || header[1..].iter().any(String::is_empty) {
            return Err(SimError::Csv {
                file: FORCES_CSV,
                reason: format!("line 1: expected `time` and a name per column, found {first:?}"),
            });
        }
        let samples = read_rows(FORCES_CSV, text, &header, &self.series.time)?;
        self.contact_forces = ContactForces {
            names: header[1..].to_vec(),
            samples,
        };
        Ok(())
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// A few lines for a person.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "simulation ({}, {} at {:.0} Hz): {}\n  simulated {:.2} s of a {:.2} s motion\n",
            self.engine, self.robot, self.settings.rate_hz, self.outcome, self.simulated_time, self.motion_duration,
        );
        s += &format!(
            "  tracking: worst RMS {:.4} rad, worst error {:.4} rad\n",
            self.tracking_rms_max, self.tracking_max
        );
        if let Some(t) = self.peak_torques.iter().max_by(|a, b| a.peak.total_cmp(&b.peak)) {
            s += &format!("  peak torque: {:.1} N·m ({} at {:.2} s)\n", t.peak, t.joint, t.time);
        }
        let over: Vec<&str> = self
            .peak_torques
            .iter()
            .filter(|t| t.effort_limit.is_some_and(|e| t.peak > e))
            .map(|t| t.joint.as_str())
            .collect();
        if !over.is_empty() {
            s += &format!("  over the URDF effort limit: {}\n", over.join(", "));
        }
        s += &format!(
            "  contact losses: {}, unplanned contacts: {}\n",
            self.contact_losses.len(),
            self.unplanned_contacts.len()
        );
        if !self.landing_waits.is_empty() {
            let waited: f64 = self.landing_waits.iter().map(|w| w.duration).sum();
            let missed = self.landing_waits.iter().filter(|w| !w.touched).count();
            let n = self.landing_waits.len();
            s += &format!(
                "  the plan waited {waited:.2} s for {n} late landing{} ({missed} never came)\n",
                if n == 1 { "" } else { "s" }
            );
        }
        for l in self.contact_losses.iter().take(5) {
            s += &format!(
                "    lost {} on {} from {:.2} s to {:.2} s\n",
                l.contact, l.surface, l.start, l.end
            );
        }
        for u in self.unplanned_contacts.iter().take(5) {
            s += &format!(
                "    unplanned {} on {} from {:.2} s to {:.2} s\n",
                u.contact, u.surface, u.start, u.end
            );
        }
        s
    }
}
