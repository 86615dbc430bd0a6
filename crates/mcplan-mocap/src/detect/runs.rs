//! The runs step: per contact point, the frames it touches each surface (Algorithm 1 step 5,
//! with a speed gate, hysteresis and minimum durations), as maximal runs.

use mcplan_scene::Surface;

use super::DetectionSettings;
use super::series::{Series, speed_frames};

/// An unbroken contact of one point on one surface.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Run {
    /// Contact point (index in the mapping).
    pub point: usize,
    /// First and last frame (indices).
    pub frames: [usize; 2],
    /// Surface (index).
    pub surface: usize,
    /// Median x, y over the run; z the surface's height above the ground (m).
    pub position: [f64; 3],
}

/// The runs step's result.
pub(super) struct Runs {
    /// Per contact point and frame: the surface it touches.
    pub on: Vec<Vec<Option<usize>>>,
    /// Every run, point by point, each point's in time order.
    pub list: Vec<Run>,
}

impl Runs {
    /// The run of point `c` that holds frame `f`.
    pub fn at(&self, c: usize, f: usize) -> Option<usize> {
        self.list
            .iter()
            .position(|r| r.point == c && r.frames[0] <= f && f <= r.frames[1])
    }
}

/// Each series' contacts on `surfaces` and their runs.
pub(super) fn runs(
    series: &[Series],
    surfaces: &[Surface],
    ground_height: f64,
    settings: &DetectionSettings,
    dt: f64,
) -> Runs {
    let on: Vec<Vec<Option<usize>>> = series.iter().map(|s| contacts_of(s, surfaces, settings, dt)).collect();
    let mut list = Vec::new();
    for (c, per_frame) in on.iter().enumerate() {
        for [a, b, k] in runs_of(per_frame) {
            let at = |axis: fn(&nalgebra::Vector3<f64>) -> f64| {
                median(
                    (a..=b)
                        .filter_map(|f| series[c].samples[f])
                        .map(|s| axis(&s.position))
                        .collect(),
                )
            };
            list.push(Run {
                point: c,
                frames: [a, b],
                surface: k,
                position: [at(|p| p.x), at(|p| p.y), surfaces[k].height - ground_height],
            });
        }
    }
    Runs { on, list }
}

/// Per-frame contact of one point: surface index, after hysteresis and minimum durations.
fn contacts_of(s: &Series, surfaces: &[Surface], settings: &DetectionSettings, dt: f64) -> Vec<Option<usize>> {
    let n = s.samples.len();
    let mut on: Vec<Option<usize>> = vec![None; n];
    let mut current: Option<usize> = None;
    for (slot, (sample, speed)) in on.iter_mut().zip(s.samples.iter().zip(&s.speeds)) {
        let (Some(c), Some(v)) = (*sample, *speed) else {
            current = None; // missing: never guessed (reported by the caller)
            continue;
        };
        let xy = [c.position.x, c.position.y];
        let holds = |k: usize, dz: f64, gate: f64| {
            let sf = &surfaces[k];
            let above = c.height - sf.height;
            sf.contains_xy(xy, -settings.bounds_margin) && above < dz && above > -settings.z_below && v < gate
        };
        current = match current {
            Some(k) if holds(k, settings.z_release, settings.speed_release) => Some(k),
            _ => (0..surfaces.len())
                .filter(|&k| holds(k, settings.z_thresh, settings.speed_gate))
                .min_by(|&a, &b| {
                    (c.height - surfaces[a].height)
                        .abs()
                        .total_cmp(&(c.height - surfaces[b].height).abs())
                }),
        };
        *slot = current;
    }
    let frames = |secs: f64| (secs / dt).round() as usize;
    // Close short breaks between runs on the same surface, then drop short runs.
    let runs = runs_of(&on);
    for w in runs.windows(2) {
        let ([_, e0, k0], [s1, _, k1]) = (w[0], w[1]);
        if k0 == k1 && s1 - e0 - 1 <= frames(settings.min_break) && (e0 + 1..s1).all(|f| s.samples[f].is_some()) {
            for slot in &mut on[e0 + 1..s1] {
                *slot = Some(k0);
            }
        }
    }
    for [a, b, _] in runs_of(&on) {
        if b + 1 - a < frames(settings.min_contact).max(1) {
            for slot in &mut on[a..=b] {
                *slot = None;
            }
        }
    }
    on
}

/// `[first, last, surface]` of each run of equal `Some` values.
fn runs_of(on: &[Option<usize>]) -> Vec<[usize; 3]> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < on.len() {
        match on[i] {
            Some(k) => {
                let s = i;
                while i < on.len() && on[i] == Some(k) {
                    i += 1;
                }
                out.push([s, i - 1, k]);
            }
            None => i += 1,
        }
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A gap left missing next to a contact (within a speed window, since speeds need samples
/// either side): reported, not bridged.
pub(super) fn masked_gaps_next_to_contacts(
    runs: &Runs,
    series: &[Series],
    settings: &DetectionSettings,
    dt: f64,
) -> Vec<(usize, [usize; 2])> {
    let near = speed_frames(settings, dt) + 1;
    let mut out = Vec::new();
    for (c, per_frame) in runs.on.iter().enumerate() {
        let n = per_frame.len();
        for &[a, b] in &series[c].masked {
            let before = per_frame[a.saturating_sub(near)..a].iter().any(Option::is_some);
            let after = per_frame[(b + 1).min(n)..(b + 1 + near).min(n)]
                .iter()
                .any(Option::is_some);
            if before || after {
                out.push((c, [a, b]));
            }
        }
    }
    out
}
