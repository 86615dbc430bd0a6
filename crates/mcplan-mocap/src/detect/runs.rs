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

#[cfg(test)]
mod tests {
    use super::super::fixture::*;
    use super::super::series::fixture::{DT, series_of};
    use super::*;

    /// Checks what the runs step promises: each point's runs are maximal, disjoint, in time
    /// order, at least `min_contact` long, match the per-frame contacts, and hold the contact
    /// test (within the release bounds of their surface's height, in its bounds, slow) at
    /// their ends and but for breaks up to `min_break` long.
    fn check(runs: &Runs, series: &[Series], surfaces: &[Surface], ground_height: f64) {
        let s = DetectionSettings::default();
        let min = (s.min_contact / DT).round() as usize;
        for (c, on) in runs.on.iter().enumerate() {
            let mine: Vec<&Run> = runs.list.iter().filter(|r| r.point == c).collect();
            for w in mine.windows(2) {
                assert!(w[0].frames[1] < w[1].frames[0], "overlap or disorder: {w:?}");
            }
            for (f, k) in on.iter().enumerate() {
                let covering = mine.iter().filter(|r| r.frames[0] <= f && f <= r.frames[1]).count();
                assert_eq!(covering, usize::from(k.is_some()), "point {c} frame {f}");
            }
            for r in &mine {
                let [a, b] = r.frames;
                assert!(b + 1 - a >= min, "{r:?} is shorter than min_contact");
                assert!(on[a..=b].iter().all(|k| *k == Some(r.surface)));
                assert!(a == 0 || on[a - 1] != Some(r.surface), "{r:?} is not maximal");
                assert!(
                    b + 1 == on.len() || on[b + 1] != Some(r.surface),
                    "{r:?} is not maximal"
                );
                let sf = &surfaces[r.surface];
                assert_eq!(r.position[2], sf.height - ground_height);
                let holds = |f: usize| {
                    let (Some(x), Some(v)) = (series[c].samples[f], series[c].speeds[f]) else {
                        return false;
                    };
                    let above = x.height - sf.height;
                    above < s.z_release
                        && above > -s.z_below
                        && v < s.speed_release
                        && sf.contains_xy([x.position.x, x.position.y], -s.bounds_margin)
                };
                assert!(holds(a) && holds(b), "{r:?}");
                let mut broken = 0;
                for f in a..=b {
                    broken = if holds(f) { 0 } else { broken + 1 };
                    assert!(broken <= (s.min_break / DT).round() as usize, "{r:?} at frame {f}");
                }
            }
        }
    }

    #[test]
    fn the_fixtures_runs_are_the_rests_on_ground_and_box() {
        let f = fixture();
        let surfaces = f.surfaces();
        let runs = f.runs(&surfaces);
        check(&runs, &f.series, &surfaces.plain, surfaces.ground_height);
        let of = |name: &str| -> Vec<([usize; 2], usize)> {
            let c = point(&f, name);
            runs.list
                .iter()
                .filter(|r| r.point == c)
                .map(|r| (r.frames, r.surface))
                .collect()
        };
        assert_eq!(of("RFoot"), [([0, N - 1], 0)], "standing all along");
        let left = of("LFoot");
        assert_eq!(left.len(), 2, "{left:?}");
        assert_eq!(left[0].1, 0, "first on the ground");
        // Coming down at 0.4 m/s, it touches below z_thresh (0.05 m) from frame 38.
        assert_eq!(left[0].0[0], 38, "{left:?}");
        assert!((150..=153).contains(&left[0].0[1]), "{left:?}");
        assert_eq!((left[1].0[1], left[1].1), (N - 1, 1), "then on the box to the end");
        // It lands at frame 200, and is slow enough within the speed window (3 frames).
        assert!((200..=203).contains(&left[1].0[0]), "{left:?}");
        let hand = of("LHand");
        assert_eq!(hand.len(), 1, "on the box only, not resting in the air: {hand:?}");
        assert!(hand[0].0[0] >= 240 && hand[0].0[1] <= 340 && hand[0].1 == 1, "{hand:?}");
        let on_box = runs
            .list
            .iter()
            .find(|r| r.point == point(&f, "LFoot") && r.surface == 1)
            .unwrap();
        assert!(
            (on_box.position[0] - FOOT_ON_BOX[0]).abs() < 1e-9 && (on_box.position[1] - FOOT_ON_BOX[1]).abs() < 1e-9
        );
    }

    #[test]
    fn a_short_break_is_closed_and_a_short_touch_dropped() {
        let ground = [Surface {
            name: mcplan_scene::GROUND.into(),
            height: 0.0,
            center_xy: [0.0, 0.0],
            half_extents_xy: None,
            yaw: 0.0,
            friction: 0.8,
        }];
        // On the ground with a 2-frame hop at frames 40–41: the speed gate breaks the contact
        // for 8 frames, shorter than min_break.
        let hop: Vec<Option<[f64; 3]>> = (0..100)
            .map(|f| Some([0.0, 0.0, if (40..42).contains(&f) { 0.2 } else { 0.0 }]))
            .collect();
        // In the air but for frames 60–69 on the ground: slow for 4 frames only.
        let touch: Vec<Option<[f64; 3]>> = (0..100)
            .map(|f| Some([0.0, 0.0, if (60..70).contains(&f) { 0.0 } else { 0.3 }]))
            .collect();
        // A 0.3 s gap in a rest: never bridged (the samples are missing).
        let gap: Vec<Option<[f64; 3]>> = (0..100)
            .map(|f| (!(40..70).contains(&f)).then_some([0.0, 0.0, 0.0]))
            .collect();
        let series = [series_of(&hop), series_of(&touch), series_of(&gap)];
        let runs = runs(&series, &ground, 0.0, &DetectionSettings::default(), DT);
        check(&runs, &series, &ground, 0.0);
        let frames: Vec<(usize, [usize; 2])> = runs.list.iter().map(|r| (r.point, r.frames)).collect();
        assert_eq!(frames, [(0, [0, 99]), (2, [0, 36]), (2, [73, 99])]);
        // The gap is next to both of its runs: reported.
        assert_eq!(
            masked_gaps_next_to_contacts(&runs, &series, &DetectionSettings::default(), DT),
            [(2, [40, 69])]
        );
    }
}
