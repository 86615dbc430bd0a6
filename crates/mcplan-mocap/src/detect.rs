//! Contact detection (thesis §5.1, Algorithm 1): a contact point touches a surface when
//! `|z − zo| < z_thresh` inside the surface's x–y bounds (step 5), here also slower than a speed
//! gate, with hysteresis and minimum durations so marker noise does not flicker contacts;
//! per-frame contact sets become states labelled G/M/O (step 8), feet are added at the initial
//! and goal states (step 1), and each state gets its action (steps 10–15).

use std::collections::BTreeMap;

use mcplan_math::{quaternion_from_xyzw, xyzw};
use mcplan_scene::{GROUND, Scene, Surface};
use mcplan_sequence::{Contact, ContactSequence, ContactState, StateLabel};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::MocapError;
use crate::mapping::{ContactSample, FrameRef, MappingProfile, ResolvedMapping, SegmentOrientation};
use crate::policy::{self, ActionKind, DemoPolicy, Held, PolicyEntry};
use crate::recording::Recording;
use crate::surfaces::{InferredSurface, PlateauSettings, RestSeries, infer_surfaces};

/// Thresholds of the detection; the defaults suit human demonstrations at 60–120 Hz.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectionSettings {
    /// Contact starts within this height of a surface (m): Algorithm 1's z_thresh.
    pub z_thresh: f64,
    /// An ongoing contact ends beyond this height (m; hysteresis, ≥ `z_thresh`).
    pub z_release: f64,
    /// A point this far below a surface still touches it (m). The thesis's test is symmetric
    /// (`|z − zo| < z_thresh`); below the surface is penetration, not distance, and retargeted
    /// clips sink 4–10 cm into the floor (DeepMimic), so below gets its own, larger bound.
    pub z_below: f64,
    /// Contact starts only slower than this (m/s).
    pub speed_gate: f64,
    /// An ongoing contact ends faster than this (m/s; ≥ `speed_gate`).
    pub speed_release: f64,
    /// Speeds are central differences over ± this (s).
    pub speed_window: f64,
    /// Surface bounds grow by this on every side (m): a hand on the edge still counts.
    pub bounds_margin: f64,
    /// Contacts shorter than this are dropped (s).
    pub min_contact: f64,
    /// Breaks shorter than this inside a contact on one surface are closed (s).
    pub min_break: f64,
    /// States shorter than this merge into their neighbour (s).
    pub min_state: f64,
    /// Gaps up to this long are interpolated linearly; longer ones stay missing (s).
    pub max_interpolated_gap: f64,
    /// Add both feet at the initial and goal states (Algorithm 1 step 1).
    pub add_feet: bool,
    /// Plateau inference, used without a scene.
    pub plateaus: PlateauSettings,
}

impl Default for DetectionSettings {
    fn default() -> Self {
        Self {
            z_thresh: 0.05,
            z_release: 0.07,
            z_below: 0.1,
            speed_gate: 0.5,
            speed_release: 0.8,
            speed_window: 0.025,
            bounds_margin: 0.05,
            min_contact: 0.1,
            min_break: 0.1,
            min_state: 0.1,
            max_interpolated_gap: 0.1,
            add_feet: true,
            plateaus: PlateauSettings::default(),
        }
    }
}

impl DetectionSettings {
    /// Checks ranges: positive thresholds, release ≥ start.
    pub fn validate(&self) -> Result<(), MocapError> {
        let positive = [
            ("z_thresh", self.z_thresh),
            ("z_below", self.z_below),
            ("speed_gate", self.speed_gate),
            ("speed_window", self.speed_window),
            ("plateaus.speed", self.plateaus.speed),
            ("plateaus.bin", self.plateaus.bin),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(MocapError::Detection(format!("{name} must be positive, got {v}")));
            }
        }
        let non_negative = [
            ("bounds_margin", self.bounds_margin),
            ("min_contact", self.min_contact),
            ("min_break", self.min_break),
            ("min_state", self.min_state),
            ("max_interpolated_gap", self.max_interpolated_gap),
            ("plateaus.min_rest", self.plateaus.min_rest),
            ("plateaus.merge", self.plateaus.merge),
            ("plateaus.margin", self.plateaus.margin),
        ];
        for (name, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(MocapError::Detection(format!("{name} must be ≥ 0, got {v}")));
            }
        }
        if !(self.z_release >= self.z_thresh && self.speed_release >= self.speed_gate) {
            return Err(MocapError::Detection(
                "z_release and speed_release must be ≥ z_thresh and speed_gate".into(),
            ));
        }
        Ok(())
    }
}

/// A surface detection used, and where it came from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DetectedSurface {
    /// The surface, in the recording's heights.
    pub surface: Surface,
    /// Its height above the ground surface (m).
    pub height_above_ground: f64,
    /// Found from rest plateaus (no scene), not given.
    pub inferred: bool,
    /// For inferred ones: the evidence.
    pub rest_frames: usize,
}

/// An unbroken contact of one point on one surface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactRun {
    /// Contact point.
    pub link: String,
    /// Surface name.
    pub surface: String,
    /// First and last frame (the file's numbering).
    pub frames: [usize; 2],
    /// Median position over the run (m, world, z on the surface, ground at 0).
    pub position: [f64; 3],
}

/// One detected state: the frames it spans and its contacts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Phase {
    /// First and last frame (the file's numbering).
    pub frames: [usize; 2],
    /// Start and end time (s).
    pub time: [f64; 2],
    /// G, M or O.
    pub label: StateLabel,
    /// `LINK@surface` of each contact.
    pub contacts: Vec<String>,
    /// The action that led here, in words.
    pub action: String,
    /// Pelvis position and orientation (`[x, y, z]`, `[x, y, z, w]`) in the phase's middle
    /// frame, when the mapping has a `pelvis` segment.
    pub pelvis: Option<([f64; 3], Option<[f64; 4]>)>,
}

/// Everything a detection found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Detection {
    /// The planner's input.
    pub sequence: ContactSequence,
    /// The states with their frames.
    pub phases: Vec<Phase>,
    /// The demo policy table.
    pub policy: DemoPolicy,
    /// Every contact run.
    pub runs: Vec<ContactRun>,
    /// The surfaces used.
    pub surfaces: Vec<DetectedSurface>,
    /// Height of the ground in the recording (m); output positions are relative to it.
    pub ground_height: f64,
    /// Contact point → where its orientation comes from.
    pub orientation_sources: BTreeMap<String, String>,
    /// What the reader and the detection decided (units, T-pose, interpolated gaps, …).
    pub notes: Vec<String>,
    /// What a user must know: a point missing where a decision needed it, feet not added.
    pub warnings: Vec<String>,
    /// The demonstrator's leg length (m): hip frame to the same side's foot contact point, the
    /// [`LEG_LENGTH_PERCENTILE`] over the frames where both are tracked (a high percentile, so
    /// bent knees do not shorten it), the mean of the sides measured. The hips are the
    /// mapping's `left_hip`/`right_hip` segments, else its `pelvis`; the feet its `LFoot` and
    /// `RFoot` contacts. `None` (with a warning) when neither side could be measured.
    pub leg_length: Option<f64>,
}

/// The percentile of hip-to-foot distances [`Detection::leg_length`] takes.
pub const LEG_LENGTH_PERCENTILE: f64 = 0.9;

/// One contact point's series over the recording.
struct Series {
    samples: Vec<Option<ContactSample>>,
    speeds: Vec<Option<f64>>,
    /// Frames that stayed missing after interpolation.
    masked: Vec<[usize; 2]>,
}

fn gaps(samples: &[Option<ContactSample>]) -> Vec<[usize; 2]> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < samples.len() {
        if samples[i].is_none() {
            let s = i;
            while i < samples.len() && samples[i].is_none() {
                i += 1;
            }
            out.push([s, i - 1]);
        } else {
            i += 1;
        }
    }
    out
}

fn series(
    rec: &Recording,
    map: &ResolvedMapping,
    c: usize,
    settings: &DetectionSettings,
    notes: &mut Vec<String>,
) -> Series {
    let n = rec.frames();
    let mut samples: Vec<Option<ContactSample>> = (0..n).map(|f| map.contact_sample(rec, c, f)).collect();
    let mut filled = 0;
    let mut masked = Vec::new();
    for [a, b] in gaps(&samples) {
        let interior = a > 0 && b + 1 < n;
        if interior && rec.times[b + 1] - rec.times[a - 1] <= settings.max_interpolated_gap + 1e-9 {
            let (p, q) = (
                samples[a - 1].unwrap_or(zero_sample()),
                samples[b + 1].unwrap_or(zero_sample()),
            );
            let (t0, t1) = (rec.times[a - 1], rec.times[b + 1]);
            for (f, slot) in samples.iter_mut().enumerate().take(b + 1).skip(a) {
                let s = (rec.times[f] - t0) / (t1 - t0);
                *slot = Some(ContactSample {
                    position: p.position.lerp(&q.position, s),
                    height: p.height + s * (q.height - p.height),
                });
            }
            filled += b + 1 - a;
        } else {
            masked.push([a, b]);
        }
    }
    if filled > 0 {
        notes.push(format!(
            "{}: {filled} missing frames interpolated (gaps up to {} s)",
            map.contacts[c].name, settings.max_interpolated_gap
        ));
    }
    let dt = rec.frame_interval().max(1e-9);
    let k = ((settings.speed_window / dt).round() as usize).max(1);
    let speeds = (0..n)
        .map(|f| {
            let (a, b) = (f.saturating_sub(k), (f + k).min(n - 1));
            if a == b {
                return Some(0.0);
            }
            let (p, q) = (samples[a]?, samples[b]?);
            Some((q.position - p.position).norm() / (rec.times[b] - rec.times[a]))
        })
        .collect();
    Series {
        samples,
        speeds,
        masked,
    }
}

fn zero_sample() -> ContactSample {
    ContactSample {
        position: Vector3::zeros(),
        height: 0.0,
    }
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

/// The `q` quantile (0–1, nearest rank) of a non-empty `v`.
fn percentile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let rank = (q * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

/// [`Detection::leg_length`]: per side, the hip (else pelvis) segment's origin to the foot
/// contact point, over the frames where both are recorded (no interpolation).
fn leg_length(
    rec: &Recording,
    map: &ResolvedMapping,
    notes: &mut Vec<String>,
    warnings: &mut Vec<String>,
) -> Option<f64> {
    let segment = |name: &str| map.segments.iter().position(|s| s.name == name);
    let mut sides = Vec::new();
    let mut missing = Vec::new();
    for (hip, foot) in [("left_hip", "LFoot"), ("right_hip", "RFoot")] {
        let Some((k, hip)) = segment(hip)
            .map(|k| (k, hip))
            .or_else(|| segment("pelvis").map(|k| (k, "pelvis")))
        else {
            missing.push(format!("{foot}: the mapping has no {hip} or pelvis segment"));
            continue;
        };
        let Some(c) = map.contacts.iter().position(|m| m.name == foot) else {
            missing.push(format!("{foot}: not in the mapping"));
            continue;
        };
        let d: Vec<f64> = (0..rec.frames())
            .filter_map(|f| {
                let h = map.segment_position(rec, k, f)?;
                let s = map.contact_sample(rec, c, f)?;
                Some((s.position - h).norm())
            })
            .filter(|d| d.is_finite())
            .collect();
        if d.is_empty() {
            missing.push(format!("{hip} and {foot} are never both tracked"));
            continue;
        }
        let frames = d.len();
        let l = percentile(d, LEG_LENGTH_PERCENTILE);
        notes.push(format!(
            "leg length {hip} → {foot}: {l:.3} m ({}th percentile of {frames} frames)",
            (LEG_LENGTH_PERCENTILE * 100.0).round()
        ));
        sides.push(l);
    }
    if sides.is_empty() {
        warnings.push(format!("leg length not measured ({})", missing.join("; ")));
        return None;
    }
    if !missing.is_empty() {
        notes.push(format!("leg length from one side only ({})", missing.join("; ")));
    }
    Some(sides.iter().sum::<f64>() / sides.len() as f64)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Detects contacts in `recording` with `mapping`, on the surfaces of `scene` or, without one,
/// on surfaces inferred from rest plateaus, and builds the contact sequence and demo policy.
pub fn detect(
    recording: &Recording,
    mapping: &MappingProfile,
    scene: Option<&Scene>,
    settings: &DetectionSettings,
) -> Result<Detection, MocapError> {
    settings.validate()?;
    recording.validate()?;
    let map = mapping.resolve(recording)?;
    let n = recording.frames();
    if n < 2 {
        return Err(MocapError::Detection(
            "a recording of one frame has no motion to detect contacts in".into(),
        ));
    }
    let dt = recording.frame_interval();
    let frame_no = |f: usize| f + recording.first_frame;
    let mut notes = recording.notes.clone();
    let mut warnings = Vec::new();
    let leg_length = leg_length(recording, &map, &mut notes, &mut warnings);
    let all: Vec<Series> = (0..map.contacts.len())
        .map(|c| series(recording, &map, c, settings, &mut notes))
        .collect();

    // Surfaces: the scene's, or rest plateaus.
    let (surfaces, ground_height): (Vec<DetectedSurface>, f64) = match scene {
        Some(scene) => {
            let g = scene.ground.height;
            let list = scene
                .surfaces()
                .into_iter()
                .map(|s| DetectedSurface {
                    height_above_ground: s.height - g,
                    surface: s,
                    inferred: false,
                    rest_frames: 0,
                })
                .collect();
            (list, g)
        }
        None => {
            let rest: Vec<RestSeries<'_>> = map
                .contacts
                .iter()
                .zip(&all)
                .map(|(c, s)| RestSeries {
                    name: &c.name,
                    samples: &s.samples,
                    speeds: &s.speeds,
                })
                .collect();
            if !settings
                .plateaus
                .points
                .iter()
                .any(|p| map.contacts.iter().any(|c| &c.name == p))
            {
                return Err(MocapError::Detection(format!(
                    "without a scene, surfaces are inferred from {:?}, none of which the mapping defines",
                    settings.plateaus.points
                )));
            }
            let found: Vec<InferredSurface> = infer_surfaces(&rest, dt, settings.z_thresh, &settings.plateaus);
            let Some(g) = found.first().map(|f| f.surface.height) else {
                return Err(MocapError::Detection(format!(
                    "no scene given and no rest plateau found: no {} rests {} s slower than {} m/s",
                    settings.plateaus.points.join("/"),
                    settings.plateaus.min_rest,
                    settings.plateaus.speed
                )));
            };
            for f in &found[1..] {
                notes.push(format!(
                    "surface {} inferred at {:.3} m above the ground ({} resting frames)",
                    f.surface.name,
                    f.surface.height - g,
                    f.rest_frames
                ));
            }
            let list = found
                .into_iter()
                .map(|f| DetectedSurface {
                    height_above_ground: f.surface.height - g,
                    surface: f.surface,
                    inferred: true,
                    rest_frames: f.rest_frames,
                })
                .collect();
            (list, g)
        }
    };
    let plain: Vec<Surface> = surfaces.iter().map(|s| s.surface.clone()).collect();
    let on: Vec<Vec<Option<usize>>> = all.iter().map(|s| contacts_of(s, &plain, settings, dt)).collect();

    // Runs and their positions; a masked gap next to a contact is reported, not bridged.
    let mut runs: Vec<(usize, [usize; 3], [f64; 3])> = Vec::new();
    for (c, per_frame) in on.iter().enumerate() {
        for r in runs_of(per_frame) {
            let [a, b, k] = r;
            let xs = (a..=b)
                .filter_map(|f| all[c].samples[f])
                .map(|s| s.position.x)
                .collect();
            let ys = (a..=b)
                .filter_map(|f| all[c].samples[f])
                .map(|s| s.position.y)
                .collect();
            runs.push((c, r, [median(xs), median(ys), plain[k].height - ground_height]));
        }
        // Speeds need samples either side, so a contact stops a speed window short of a gap.
        let near = ((settings.speed_window / dt).round() as usize).max(1) + 1;
        for &[a, b] in &all[c].masked {
            let before = per_frame[a.saturating_sub(near)..a].iter().any(Option::is_some);
            let after = per_frame[(b + 1).min(n)..(b + 1 + near).min(n)]
                .iter()
                .any(Option::is_some);
            if before || after {
                warnings.push(format!(
                    "{} missing in frames {}–{} ({:.2} s) next to a contact: treated as not in contact there",
                    map.contacts[c].name,
                    frame_no(a),
                    frame_no(b),
                    recording.times[b] - recording.times[a] + dt
                ));
            }
        }
    }
    let run_at = |c: usize, f: usize| {
        runs.iter()
            .position(|(rc, [a, b, _], _)| *rc == c && *a <= f && f <= *b)
    };

    // Per-frame contact sets → phases; short phases merge into their neighbour.
    let key = |f: usize| -> Vec<usize> { (0..on.len()).filter_map(|c| run_at(c, f)).collect() };
    let mut phases: Vec<(usize, usize, Vec<usize>)> = Vec::new();
    for f in 0..n {
        let k = key(f);
        match phases.last_mut() {
            Some(p) if p.2 == k => p.1 = f,
            _ => phases.push((f, f, k)),
        }
    }
    let min_frames = ((settings.min_state / dt).round() as usize).max(1);
    let mut merged: Vec<(usize, usize, Vec<usize>)> = Vec::new();
    for p in phases {
        let short = p.1 + 1 - p.0 < min_frames;
        let only_one = merged.len() == 1;
        match merged.last_mut() {
            Some(last) if short => last.1 = p.1,
            Some(last) if last.2 == p.2 => last.1 = p.1,
            Some(last) if last.1 + 1 - last.0 < min_frames && only_one => {
                // A short first phase joins the next one.
                *last = (last.0, p.1, p.2);
            }
            _ => merged.push(p),
        }
    }

    // Feet at the initial and goal states (Algorithm 1 step 1).
    let foot_names = ["LFoot", "RFoot"];
    let mut extra: Vec<Vec<Held>> = vec![Vec::new(); merged.len()];
    if settings.add_feet && !merged.is_empty() {
        let last = merged.len() - 1;
        for (state, frame, which) in [(0, 0usize, "initial"), (last, n - 1, "goal")] {
            for foot in foot_names {
                let Some(c) = map.contacts.iter().position(|m| m.name == foot) else {
                    warnings.push(format!("{foot} not in the mapping: not added at the {which} state"));
                    continue;
                };
                // One state is both the initial and the goal state of a short clip: a foot
                // added as the initial one is not added again.
                if merged[state].2.iter().any(|&r| runs[r].0 == c) || extra[state].iter().any(|h| h.link == foot) {
                    continue;
                }
                let Some(s) = all[c].samples[frame] else {
                    warnings.push(format!(
                        "{foot} missing at frame {}: not added at the {which} state",
                        frame_no(frame)
                    ));
                    continue;
                };
                let xy = [s.position.x, s.position.y];
                // The highest surface under the foot that it is not below by more than a
                // contact may penetrate.
                let under = (0..plain.len())
                    .filter(|&k| {
                        plain[k].contains_xy(xy, -settings.bounds_margin)
                            && plain[k].height <= s.height + settings.z_below
                    })
                    .max_by(|&a, &b| plain[a].height.total_cmp(&plain[b].height));
                let Some(k) = under else {
                    warnings.push(format!(
                        "{foot} is over no surface (or more than {} m below one) at frame {}: not added at the {which} state",
                        settings.z_below,
                        frame_no(frame)
                    ));
                    continue;
                };
                notes.push(format!(
                    "{foot} added at the {which} state on {} ({:.2} m above it at frame {})",
                    plain[k].name,
                    s.height - plain[k].height,
                    frame_no(frame)
                ));
                extra[state].push(Held {
                    link: foot.to_string(),
                    surface: plain[k].name.clone(),
                    placement: usize::MAX - state,
                    position: [s.position.x, s.position.y, plain[k].height - ground_height],
                });
            }
        }
    }

    // Orientation sources.
    let mut orientation_sources = BTreeMap::new();
    for def in &map.contacts {
        let source = match def.frame {
            None => "none: surface-aligned, left to the planner".to_string(),
            Some(FrameRef::Joint(j)) => format!(
                "joint {} (rotation from the rig's rest pose)",
                recording.orientations[j].name
            ),
            Some(FrameRef::Segment(k)) => match &map.segments[k].orientation {
                SegmentOrientation::Triad(..) => format!("segment {} (marker triad)", map.segments[k].name),
                SegmentOrientation::Joint(j) => format!(
                    "segment {} (joint {}, from the rest pose)",
                    map.segments[k].name, recording.orientations[*j].name
                ),
                SegmentOrientation::None => format!(
                    "none: segment {} has no orientation; surface-aligned, left to the planner",
                    map.segments[k].name
                ),
            },
        };
        let source = if def.yaw_only && !source.starts_with("none") {
            format!("{source}, heading only: flat on the surface")
        } else {
            source
        };
        orientation_sources.insert(def.name.clone(), source);
    }

    // States, actions, policy.
    let pelvis = map.segments.iter().position(|s| s.name == "pelvis");
    let mut states = Vec::new();
    let mut out_phases = Vec::new();
    let mut policy = DemoPolicy::default();
    let mut prev: Vec<Held> = Vec::new();
    for (i, (a, b, rs)) in merged.iter().enumerate() {
        let mut held: Vec<Held> = rs
            .iter()
            .map(|&r| {
                let (c, [_, _, k], position) = &runs[r];
                Held {
                    link: map.contacts[*c].name.clone(),
                    surface: plain[*k].name.clone(),
                    placement: r,
                    position: *position,
                }
            })
            .collect();
        held.extend(extra[i].iter().cloned());
        held.sort_by(|x, y| x.link.cmp(&y.link));
        if held.is_empty() {
            warnings.push(format!(
                "frames {}–{}: no contact (flight or a missing point); state kept empty-handed out of the sequence",
                frame_no(*a),
                frame_no(*b)
            ));
            continue;
        }
        let on_ground = held.iter().filter(|h| h.surface == GROUND).count();
        let label = if on_ground == held.len() {
            StateLabel::G
        } else if on_ground == 0 {
            StateLabel::O
        } else {
            StateLabel::M
        };
        let (kind, links, distance) = if states.is_empty() {
            (ActionKind::Start, Vec::new(), None)
        } else {
            policy::action(&prev, &held)
        };
        let entry = PolicyEntry {
            state: states.len(),
            label,
            contacts: held.iter().map(|h| format!("{}@{}", h.link, h.surface)).collect(),
            action: kind,
            links: links.clone(),
            distance,
        };
        let on_surfaces: Vec<String> = links
            .iter()
            .filter_map(|l| held.iter().find(|h| &h.link == l).map(|h| h.surface.clone()))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        let action = if kind == ActionKind::Place {
            entry.describe(&on_surfaces)
        } else {
            entry.describe(&[])
        };
        let middle = (a + b) / 2;
        let contacts = held
            .iter()
            .map(|h| {
                let c = map.contacts.iter().position(|m| m.name == h.link).unwrap_or(0);
                let run_frame = if h.placement < runs.len() {
                    let [s, e, _] = runs[h.placement].1;
                    (s + e) / 2
                } else {
                    middle
                };
                Contact {
                    name: h.link.clone(),
                    surface: h.surface.clone(),
                    position: h.position,
                    quaternion_xyzw: map.contact_pose_orientation(recording, c, run_frame).map(|q| xyzw(&q)),
                }
            })
            .collect();
        states.push(ContactState {
            label,
            action: action.clone(),
            contacts,
            posture: None,
            base: None,
        });
        out_phases.push(Phase {
            frames: [frame_no(*a), frame_no(*b)],
            time: [recording.times[*a], recording.times[*b]],
            label,
            contacts: entry.contacts.clone(),
            action,
            pelvis: pelvis.and_then(|k| {
                let p = map.segment_position(recording, k, middle)?;
                let q = map.segment_orientation(recording, k, middle).map(|q| xyzw(&q));
                Some(([p.x, p.y, p.z - ground_height], q))
            }),
        });
        policy.entries.push(entry);
        prev = held;
    }
    if states.is_empty() {
        return Err(MocapError::Detection("no contact detected in any frame".into()));
    }
    let obstacle_height = surfaces
        .iter()
        .filter(|s| s.surface.name != GROUND)
        .filter(|s| {
            states
                .iter()
                .any(|st: &ContactState| st.contacts.iter().any(|c| c.surface == s.surface.name))
        })
        .map(|s| s.height_above_ground)
        .fold(None, |m: Option<f64>, h| Some(m.map_or(h, |m| m.max(h))))
        .filter(|h| *h > 0.0);
    let sequence = ContactSequence {
        schema_version: Default::default(),
        source: format!("{} recording", recording.format),
        description: format!(
            "detected from a {} recording with the {} mapping",
            recording.format, mapping.name
        ),
        scale: 1.0,
        obstacle_height,
        states,
    };
    sequence
        .validate()
        .map_err(|e| MocapError::Detection(format!("the detected sequence is invalid: {e}")))?;
    let runs = runs
        .iter()
        .map(|(c, [a, b, k], p)| ContactRun {
            link: map.contacts[*c].name.clone(),
            surface: plain[*k].name.clone(),
            frames: [frame_no(*a), frame_no(*b)],
            position: *p,
        })
        .collect();
    Ok(Detection {
        sequence,
        phases: out_phases,
        policy,
        runs,
        surfaces,
        ground_height,
        orientation_sources,
        notes,
        warnings,
        leg_length,
    })
}

impl Detection {
    /// The factor that takes this demonstration to a robot whose leg is `robot_leg_length` m
    /// long (hip joint to foot contact point, the robot's counterpart of
    /// [`Detection::leg_length`]): `robot_leg_length / leg_length`, for
    /// [`ContactSequence::scale`]. `None` without a measured leg length, or for a
    /// `robot_leg_length` that is not positive and finite.
    pub fn retarget_scale(&self, robot_leg_length: f64) -> Option<f64> {
        let l = self.leg_length?;
        (robot_leg_length.is_finite() && robot_leg_length > 0.0 && l > 0.0).then(|| robot_leg_length / l)
    }

    /// The sequence with each surface named as `scene` names it, for a planner that retargets
    /// onto that scene: the ground stays `ground`; every other surface (an inferred plateau,
    /// or a top of the scene detection ran on) becomes the `scene` obstacle top nearest in
    /// height above the ground. Positions are unchanged: retargeting projects them.
    pub fn sequence_for_scene(&self, scene: &Scene) -> Result<ContactSequence, MocapError> {
        let tops: Vec<(String, f64)> = scene
            .obstacles
            .iter()
            .map(|o| (o.top().name, o.top_height() - scene.ground.height))
            .collect();
        let mut seq = self.sequence.clone();
        for state in &mut seq.states {
            for c in &mut state.contacts {
                if c.surface == GROUND {
                    continue;
                }
                let h = self
                    .surfaces
                    .iter()
                    .find(|s| s.surface.name == c.surface)
                    .map_or(0.0, |s| s.height_above_ground);
                let nearest = tops
                    .iter()
                    .min_by(|a, b| (a.1 - h).abs().total_cmp(&(b.1 - h).abs()))
                    .ok_or_else(|| {
                        MocapError::Detection(format!(
                            "{} touches {} ({h:.2} m up) but the scene has no obstacle",
                            c.name, c.surface
                        ))
                    })?;
                c.surface = nearest.0.clone();
            }
        }
        Ok(seq)
    }

    /// Moves the detection into the planner's start convention (DESIGN.md §2: on the ground
    /// at the origin, facing +x toward the obstacle): the midpoint of the initial feet goes to
    /// the origin and the direction toward the first contact off the ground (else the initial
    /// feet's mean heading) becomes +x. Only for detections without a scene: a scene's frame
    /// is the recording's. Returns the yaw applied (rad).
    pub fn align_to_start(&mut self) -> Result<f64, MocapError> {
        if self.surfaces.iter().any(|s| !s.inferred) {
            return Err(MocapError::Detection(
                "a detection on a scene is already in the scene's frame".into(),
            ));
        }
        let first = &self.sequence.states[0];
        let feet: Vec<&Contact> = ["LFoot", "RFoot"].iter().filter_map(|f| first.contact(f)).collect();
        if feet.is_empty() {
            return Err(MocapError::Detection(
                "the initial state has no foot to align to".into(),
            ));
        }
        let origin = feet
            .iter()
            .fold([0.0, 0.0], |a, c| [a[0] + c.position[0], a[1] + c.position[1]]);
        let origin = [origin[0] / feet.len() as f64, origin[1] / feet.len() as f64];
        let toward = self
            .sequence
            .states
            .iter()
            .flat_map(|s| &s.contacts)
            .find(|c| c.surface != GROUND)
            .map(|c| (c.position[1] - origin[1]).atan2(c.position[0] - origin[0]));
        let heading = toward.or_else(|| {
            let (sx, sy) = feet
                .iter()
                .filter_map(|c| c.quaternion_xyzw)
                .fold((0.0, 0.0), |(sx, sy), q| {
                    let x = nalgebra::UnitQuaternion::from_quaternion(quaternion_from_xyzw(q)) * Vector3::x();
                    (sx + x.x, sy + x.y)
                });
            (sx.hypot(sy) > 1e-9).then(|| sy.atan2(sx))
        });
        let yaw = -heading.unwrap_or(0.0);
        let r = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        let (sn, cs) = yaw.sin_cos();
        let map_xy = |p: [f64; 2]| {
            let (x, y) = (p[0] - origin[0], p[1] - origin[1]);
            [cs * x - sn * y, sn * x + cs * y]
        };
        for state in &mut self.sequence.states {
            for c in &mut state.contacts {
                let [x, y] = map_xy([c.position[0], c.position[1]]);
                c.position = [x, y, c.position[2]];
                if let Some(q) = c.quaternion_xyzw {
                    let w = r * nalgebra::UnitQuaternion::from_quaternion(quaternion_from_xyzw(q));
                    c.quaternion_xyzw = Some(xyzw(&w));
                }
            }
        }
        for run in &mut self.runs {
            let [x, y] = map_xy([run.position[0], run.position[1]]);
            run.position = [x, y, run.position[2]];
        }
        for phase in &mut self.phases {
            if let Some((p, q)) = &mut phase.pelvis {
                let [x, y] = map_xy([p[0], p[1]]);
                *p = [x, y, p[2]];
                if let Some(q) = q {
                    let w = r * nalgebra::UnitQuaternion::from_quaternion(quaternion_from_xyzw(*q));
                    *q = xyzw(&w);
                }
            }
        }
        for s in &mut self.surfaces {
            if s.surface.is_bounded() {
                s.surface.center_xy = map_xy(s.surface.center_xy);
                s.surface.yaw += yaw;
            }
        }
        self.notes.push(format!(
            "aligned to the start: initial feet at ({:.3}, {:.3}) moved to the origin, turned {:.1}° about z",
            origin[0],
            origin[1],
            yaw.to_degrees()
        ));
        Ok(yaw)
    }
}
