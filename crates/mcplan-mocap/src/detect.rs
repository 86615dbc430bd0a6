//! Contact detection (thesis §5.1, Algorithm 1), in steps with typed results between them:
//! surfaces, runs, phases, feet and states, one module each. A contact point touches a surface when
//! `|z − zo| < z_thresh` inside the surface's x–y bounds (step 5), here also slower than a speed
//! gate, with hysteresis and minimum durations so marker noise does not flicker contacts;
//! per-frame contact sets become states labelled G/M/O (step 8), feet are added at the initial
//! and goal states (step 1), and each state gets its action (steps 10–15).

use std::collections::BTreeMap;

use mcplan_math::{quaternion_from_xyzw, xyzw};
use mcplan_scene::{GROUND, Scene, Surface};
use mcplan_sequence::{Contact, ContactSequence, StateLabel};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::MocapError;
use crate::mapping::{FrameRef, MappingProfile, ResolvedMapping, SegmentOrientation};
use crate::policy::DemoPolicy;
use crate::recording::Recording;
use crate::surfaces::PlateauSettings;

mod feet;
#[cfg(test)]
mod fixture;
mod leg;
mod phases;
mod runs;
mod series;
mod states;
mod surfaces;

use series::Series;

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
    /// frame, when the mapping has a pelvis segment ([`Roles`](crate::Roles)).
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
    /// mapping's hip segments, else its pelvis; the feet its foot contacts ([`Roles`](crate::Roles): by
    /// default `left_hip`/`right_hip`, `pelvis`, `LFoot` and `RFoot`). `None` (with a warning)
    /// when neither side could be measured.
    pub leg_length: Option<f64>,
    /// The contact points that are the left and right foot ([`Roles`](crate::Roles)).
    pub feet: [String; 2],
}

/// The percentile of hip-to-foot distances [`Detection::leg_length`] takes.
pub const LEG_LENGTH_PERCENTILE: f64 = 0.9;

/// What the steps decided (notes) and what a user must know (warnings), in the order found.
pub(crate) struct Log {
    notes: Vec<String>,
    warnings: Vec<String>,
}

/// What every step may read: the recording, the mapping resolved on it, each contact point's
/// series and the settings.
pub(crate) struct Context<'a> {
    rec: &'a Recording,
    map: &'a ResolvedMapping,
    series: &'a [Series],
    settings: &'a DetectionSettings,
}

/// Detects contacts in `recording` with `mapping`, on the surfaces of `scene` or, without one,
/// on surfaces inferred from rest plateaus, and builds the contact sequence and demo policy.
///
/// The steps: each contact point's series, the surfaces, each point's contact runs on them,
/// the phases of equal contacts, the feet added at the initial and goal states, and the
/// states with their actions (each a module of `detect/`).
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
    let mut log = Log {
        notes: recording.notes.clone(),
        warnings: Vec::new(),
    };
    let leg_length = leg::leg_length(recording, &map, &mut log);
    let series: Vec<Series> = (0..map.contacts.len())
        .map(|c| series::series(recording, &map, c, settings, &mut log.notes))
        .collect();
    let cx = Context {
        rec: recording,
        map: &map,
        series: &series,
        settings,
    };
    let surfaces = surfaces::surfaces(scene, &map, &series, settings, dt, &mut log.notes)?;
    let runs = runs::runs(&series, &surfaces.plain, surfaces.ground_height, settings, dt);
    for (c, [a, b]) in runs::masked_gaps_next_to_contacts(&runs, &series, settings, dt) {
        log.warnings.push(format!(
            "{} missing in frames {}–{} ({:.2} s) next to a contact: treated as not in contact there",
            map.contacts[c].name,
            a + recording.first_frame,
            b + recording.first_frame,
            recording.times[b] - recording.times[a] + dt
        ));
    }
    let phases = phases::phases(&runs, n, settings, dt);
    let feet = feet::feet(&cx, &phases, &runs, &surfaces, &mut log);
    let orientation_sources = orientation_sources(recording, &map);
    let states = states::states(&cx, &phases, &runs, &feet, &surfaces, &mut log.warnings);
    let sequence = states::sequence(&cx, states.states, &surfaces, &mapping.name)?;
    let runs = runs
        .list
        .iter()
        .map(|r| ContactRun {
            link: map.contacts[r.point].name.clone(),
            surface: surfaces.plain[r.surface].name.clone(),
            frames: r.frames.map(|f| f + recording.first_frame),
            position: r.position,
        })
        .collect();
    Ok(Detection {
        sequence,
        phases: states.phases,
        policy: states.policy,
        runs,
        surfaces: surfaces.detected,
        ground_height: surfaces.ground_height,
        orientation_sources,
        notes: log.notes,
        warnings: log.warnings,
        leg_length,
        feet: map.roles.feet.clone().map(|f| f.name),
    })
}

/// Contact point → where its orientation comes from, in words.
fn orientation_sources(recording: &Recording, map: &ResolvedMapping) -> BTreeMap<String, String> {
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
    orientation_sources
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
        let feet: Vec<&Contact> = self.feet.iter().filter_map(|f| first.contact(f)).collect();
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
