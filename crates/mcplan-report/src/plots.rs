//! The plots a reader of the thesis expects, as data the page draws: each series names its x
//! and y arrays in [`Arrays`] (so series share a time axis without copies).

use mcplan_plan::KeyFrames;
use mcplan_sim::SimulationReport;
use mcplan_trajectory::SupportInterval;
use serde::Serialize;

use crate::encode::Packed;

/// The report's numeric arrays; plots and playback name them by index.
#[derive(Default, Serialize)]
#[serde(transparent)]
pub struct Arrays(pub Vec<Packed>);

impl Arrays {
    /// Adds `a` and returns its index.
    pub fn push(&mut self, a: Packed) -> usize {
        self.0.push(a);
        self.0.len() - 1
    }
}

/// How a plot is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlotKind {
    /// Lines over time, with the slider's time as a cursor.
    Time,
    /// Points per key-frame (x: the state index), the current key-frame marked.
    KeyFrames,
    /// Intervals per row over time (a Gantt chart).
    Gantt,
    /// Bars per category.
    Bars,
}

/// One line: `y[i]` at `x[i]` (indices into [`Arrays`]).
#[derive(Serialize)]
pub struct Series {
    /// Legend.
    pub name: String,
    /// The x array.
    pub x: usize,
    /// The y array (NaN: no value).
    pub y: usize,
    /// Drawn dashed.
    pub dashed: bool,
}

/// A bar of a Gantt row.
#[derive(Serialize)]
pub struct Interval {
    /// Row index into [`Plot::rows`].
    pub row: usize,
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
    /// `planned`, `touching`, `lost` or `unplanned`.
    pub state: &'static str,
}

/// A group of bars: one value per category of [`Plot::rows`].
#[derive(Serialize)]
pub struct BarGroup {
    /// Legend.
    pub name: String,
    /// One per row (NaN: none).
    pub values: Vec<f64>,
}

/// A plot.
#[derive(Serialize)]
pub struct Plot {
    /// Stable name (tests and links use it).
    pub id: &'static str,
    /// Title.
    pub title: String,
    /// How it is drawn.
    pub kind: PlotKind,
    /// Axis labels.
    pub x_label: String,
    /// Axis labels.
    pub y_label: String,
    /// Lines (time and key-frame plots).
    pub series: Vec<Series>,
    /// Row or category names (Gantt and bar plots).
    pub rows: Vec<String>,
    /// Gantt bars.
    pub intervals: Vec<Interval>,
    /// Bars.
    pub bars: Vec<BarGroup>,
}

impl Plot {
    fn new(id: &'static str, title: &str, kind: PlotKind, x_label: &str, y_label: &str) -> Self {
        Self {
            id,
            title: title.into(),
            kind,
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            rows: Vec::new(),
            intervals: Vec::new(),
            bars: Vec::new(),
        }
    }

    fn line(&mut self, name: impl Into<String>, x: usize, y: usize, dashed: bool) {
        self.series.push(Series {
            name: name.into(),
            x,
            y,
            dashed,
        });
    }

    fn row(&mut self, name: &str) -> usize {
        match self.rows.iter().position(|r| r == name) {
            Some(k) => k,
            None => {
                self.rows.push(name.to_string());
                self.rows.len() - 1
            }
        }
    }
}

/// `Ls` (the last of each state's cost history) and each contact's projection distance per
/// key-frame (eq. 4.17), exact.
pub fn keyframes(k: &KeyFrames, arrays: &mut Arrays) -> Plot {
    let mut plot = Plot::new(
        "keyframes",
        "Key-frames: cost Ls and projection distances d",
        PlotKind::KeyFrames,
        "state",
        "m",
    );
    let states: Vec<f64> = k.states.iter().map(|s| s.index as f64).collect();
    let cost: Vec<f64> = k
        .states
        .iter()
        .map(|s| s.cost_history.last().copied().unwrap_or(f64::NAN))
        .collect();
    let x = arrays.push(Packed::f64(&states));
    let y = arrays.push(Packed::f64(&cost));
    plot.line("Ls", x, y, false);
    let mut names: Vec<&str> = Vec::new();
    for s in &k.states {
        for c in &s.contacts {
            if !names.contains(&c.name.as_str()) {
                names.push(&c.name);
            }
        }
    }
    for name in names {
        let (xs, ys): (Vec<f64>, Vec<f64>) = k
            .states
            .iter()
            .filter_map(|s| {
                s.contacts
                    .iter()
                    .find(|c| c.name == name)
                    .map(|c| (s.index as f64, c.projection_distance))
            })
            .unzip();
        let (x, y) = (arrays.push(Packed::f64(&xs)), arrays.push(Packed::f64(&ys)));
        plot.line(format!("d {name}"), x, y, true);
    }
    plot
}

/// The CoM's margin in the support polygon over time: the plan's in its planned supports, and
/// when simulated the simulated and the planned CoM's in the detected contacts' polygon.
pub fn com_margin(
    plan_time: usize,
    plan_margin: &[f64],
    sim: Option<(&SimulationReport, usize)>,
    arrays: &mut Arrays,
) -> Plot {
    let mut plot = Plot::new(
        "com_margin",
        "CoM margin in the support polygon",
        PlotKind::Time,
        "time (s)",
        "m",
    );
    let finite: Vec<f64> = plan_margin
        .iter()
        .map(|&m| if m.is_finite() { m } else { f64::NAN })
        .collect();
    let y = arrays.push(Packed::f32(&finite));
    plot.line("planned CoM, planned supports", plan_time, y, false);
    if let Some((r, time)) = sim {
        let as_nan = |v: &[Option<f64>]| v.iter().map(|m| m.unwrap_or(f64::NAN)).collect::<Vec<_>>();
        let y = arrays.push(Packed::f32(&as_nan(&r.series.com_margin)));
        plot.line("simulated CoM, detected contacts", time, y, false);
        let y = arrays.push(Packed::f32(&as_nan(&r.series.planned_com_margin)));
        plot.line("planned CoM, detected contacts", time, y, true);
    }
    plot
}

/// Planned supports against executed contacts: touching intervals, losses (red), and contacts
/// no plan explains.
pub fn contact_timeline(planned: &[SupportInterval], sim: Option<&SimulationReport>) -> Plot {
    let mut plot = Plot::new(
        "contacts",
        "Contacts: planned against executed",
        PlotKind::Gantt,
        "time (s)",
        "",
    );
    let phases = sim.map_or(planned, |r| &r.planned_phases);
    for p in phases {
        let row = plot.row(&p.contact);
        plot.intervals.push(Interval {
            row,
            start: p.start,
            end: p.end,
            state: "planned",
        });
    }
    if let Some(r) = sim {
        for c in &r.contacts {
            let row = plot.row(&c.contact);
            for &[start, end] in &c.intervals {
                plot.intervals.push(Interval {
                    row,
                    start,
                    end,
                    state: "touching",
                });
            }
        }
        for l in &r.contact_losses {
            let row = plot.row(&l.contact);
            plot.intervals.push(Interval {
                row,
                start: l.start,
                end: l.end,
                state: "lost",
            });
        }
        for u in &r.unplanned_contacts {
            let row = plot.row(&u.contact);
            plot.intervals.push(Interval {
                row,
                start: u.start,
                end: u.end,
                state: "unplanned",
            });
        }
    }
    plot
}

/// The normal force on each contact point and link over time (simulated).
pub fn forces(r: &SimulationReport, time: usize, arrays: &mut Arrays) -> Plot {
    let mut plot = Plot::new("forces", "Contact normal forces", PlotKind::Time, "time (s)", "N");
    let f = &r.contact_forces;
    for (i, name) in f.names.iter().enumerate() {
        let y: Vec<f64> = f.samples.iter().map(|s| s[i]).collect();
        let y = arrays.push(Packed::f32(&y));
        plot.line(name.clone(), time, y, false);
    }
    plot
}

/// How far the simulated base and CoM were from the planned ones over time.
pub fn base_errors(r: &SimulationReport, time: usize, arrays: &mut Arrays) -> Plot {
    let mut plot = Plot::new(
        "base_errors",
        "Base and CoM against the plan",
        PlotKind::Time,
        "time (s)",
        "m, rad",
    );
    for (name, v) in [
        ("CoM horizontal error (m)", &r.series.com_error),
        ("base position error (m)", &r.series.base_position_error),
        ("base tilt error (rad)", &r.series.base_tilt_error),
    ] {
        if v.len() == r.series.time.len() {
            let y = arrays.push(Packed::f32(v));
            plot.line(name, time, y, false);
        }
    }
    plot
}

/// Each joint's planned minus simulated angle over time.
pub fn joint_errors(names: &[String], time: usize, errors: &[Vec<f64>], arrays: &mut Arrays) -> Plot {
    let mut plot = Plot::new(
        "joint_errors",
        "Joint tracking error (planned − simulated)",
        PlotKind::Time,
        "time (s)",
        "rad",
    );
    for (name, e) in names.iter().zip(errors) {
        let y = arrays.push(Packed::f32(e));
        plot.line(name.clone(), time, y, false);
    }
    plot
}

/// Per joint: the tracking RMS and worst error, and the peak torque against the URDF's limit.
pub fn joint_bars(r: &SimulationReport) -> [Plot; 2] {
    let mut tracking = Plot::new("tracking", "Joint tracking error", PlotKind::Bars, "joint", "rad");
    tracking.rows = r.tracking.iter().map(|t| t.joint.clone()).collect();
    tracking.bars = vec![
        BarGroup {
            name: "RMS".into(),
            values: r.tracking.iter().map(|t| t.rms).collect(),
        },
        BarGroup {
            name: "max".into(),
            values: r.tracking.iter().map(|t| t.max).collect(),
        },
    ];
    let mut torques = Plot::new("torques", "Peak joint torques", PlotKind::Bars, "joint", "N·m");
    torques.rows = r.peak_torques.iter().map(|t| t.joint.clone()).collect();
    torques.bars = vec![
        BarGroup {
            name: "peak |τ|".into(),
            values: r.peak_torques.iter().map(|t| t.peak).collect(),
        },
        BarGroup {
            name: "URDF effort limit".into(),
            values: r
                .peak_torques
                .iter()
                .map(|t| t.effort_limit.unwrap_or(f64::NAN))
                .collect(),
        },
    ];
    [tracking, torques]
}
