//! The one form every reader produces: a time axis and named 3-D tracks in metres, world z up
//! (DESIGN.md §2), with missing samples masked as NaN; skeleton formats add each segment's
//! world orientation.

use mcplan_math::{quaternion_from_xyzw, xyzw};
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::MocapError;

/// A length unit a recording may be written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Millimetres (C3D and TRC's usual unit).
    #[serde(rename = "mm")]
    Millimetre,
    /// Centimetres (most BVH exports).
    #[serde(rename = "cm")]
    Centimetre,
    /// Metres.
    #[serde(rename = "m")]
    Metre,
    /// Inches (some BVH conversions).
    #[serde(rename = "in")]
    Inch,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn metres(self) -> f64 {
        match self {
            Self::Millimetre => 1e-3,
            Self::Centimetre => 1e-2,
            Self::Metre => 1.0,
            Self::Inch => 0.0254,
        }
    }

    /// Reads a unit as files spell it (`mm`, `cm`, `m`, `in`, `meters`, …).
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim().trim_matches('\0').to_ascii_lowercase().as_str() {
            "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => Some(Self::Millimetre),
            "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => Some(Self::Centimetre),
            "m" | "meter" | "meters" | "metre" | "metres" => Some(Self::Metre),
            "in" | "inch" | "inches" => Some(Self::Inch),
            _ => None,
        }
    }
}

/// Which file axis points up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum UpAxis {
    /// y up (BVH, TRC, Motive, DeepMimic).
    #[serde(rename = "y")]
    Y,
    /// z up (C3D, our world).
    #[serde(rename = "z")]
    Z,
}

impl UpAxis {
    /// The rotation from file axes to world axes (z up). For y up it is +90° about x,
    /// `(x, y, z) ↦ (x, −z, y)`: a rotation, so handedness is kept and x (the usual forward
    /// axis) stays forward.
    pub fn world_from_file(self) -> UnitQuaternion<f64> {
        match self {
            Self::Z => UnitQuaternion::identity(),
            Self::Y => UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::FRAC_PI_2),
        }
    }
}

/// How a reader should interpret what the file does not say (or says wrongly).
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// Length unit of the file; `None`: as the file declares, or detected.
    pub units: Option<LengthUnit>,
    /// Up axis of the file; `None`: the format's convention.
    pub up: Option<UpAxis>,
    /// Keep a BVH T-pose first frame (by default it is dropped and reported).
    pub keep_t_pose: bool,
    /// DeepMimic character file (JSON text); `None`: the shipped `humanoid3d` character.
    pub character: Option<String>,
}

/// The most samples (tracks × frames, points and orientations) a recording may have:
/// 2²⁵, some 90 times a 10 000-frame CMU BVH (38 points, 31 orientations) and at most about
/// 2 GB of samples. A BVH, whose joints cost no bytes per frame, is checked before its
/// forward kinematics.
pub const MAX_RECORDING_SAMPLES: usize = 1 << 25;

/// One named point over time, metres, world z up; a missing sample is `[NaN; 3]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    /// The recording's name for it (marker label or joint name).
    pub name: String,
    /// One position per frame.
    pub samples: Vec<[f64; 3]>,
}

impl Track {
    /// The sample at `frame`, or `None` where it is missing.
    pub fn at(&self, frame: usize) -> Option<Vector3<f64>> {
        let s = self.samples.get(frame)?;
        s.iter().all(|v| v.is_finite()).then(|| Vector3::new(s[0], s[1], s[2]))
    }

    /// How many samples are missing.
    pub fn missing(&self) -> usize {
        self.samples.iter().filter(|s| !s.iter().all(|v| v.is_finite())).count()
    }
}

/// One named segment's world orientation over time (`world_from_segment`, in the segment's
/// own file axes), `[x, y, z, w]`; a missing sample is `[NaN; 4]`.
#[derive(Clone, Debug, PartialEq)]
pub struct OrientationTrack {
    /// Joint or rigid-body name.
    pub name: String,
    /// One unit quaternion per frame.
    pub samples: Vec<[f64; 4]>,
}

impl OrientationTrack {
    /// The orientation at `frame`, or `None` where it is missing.
    pub fn at(&self, frame: usize) -> Option<UnitQuaternion<f64>> {
        let s = self.samples.get(frame)?;
        s.iter()
            .all(|v| v.is_finite())
            .then(|| UnitQuaternion::from_quaternion(quaternion_from_xyzw(*s)))
    }
}

/// A motion-capture recording in world conventions.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The file format it was read from (`c3d`, `bvh`, …).
    pub format: String,
    /// Sample times (s), strictly increasing, in the file's clock.
    pub times: Vec<f64>,
    /// The file's number of sample 0 (1 when a BVH T-pose frame 0 was dropped): reported
    /// frames are in the file's own numbering.
    pub first_frame: usize,
    /// Named point tracks, all `times.len()` long.
    pub points: Vec<Track>,
    /// Segment orientations, when the format has them (skeletons, rigid bodies).
    pub orientations: Vec<OrientationTrack>,
    /// What the reader decided or noticed (units detected, a T-pose frame dropped, …).
    pub notes: Vec<String>,
}

impl Recording {
    /// An empty recording of `format` on the given time axis.
    pub fn new(format: &str, times: Vec<f64>) -> Self {
        Self {
            format: format.into(),
            times,
            first_frame: 0,
            points: Vec::new(),
            orientations: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.times.len()
    }

    /// Index of the track called `name`: an exact match, else the one whose label is `name`
    /// after a subject prefix (`Male:LTOE` for `LTOE`) and surrounding spaces.
    pub fn point_index(&self, name: &str) -> Option<usize> {
        find(self.points.iter().map(|t| t.name.as_str()), name)
    }

    /// The track called `name` (see [`Recording::point_index`]).
    pub fn point(&self, name: &str) -> Option<&Track> {
        self.point_index(name).map(|i| &self.points[i])
    }

    /// Index of the orientation track called `name` (same matching as points).
    pub fn orientation_index(&self, name: &str) -> Option<usize> {
        find(self.orientations.iter().map(|t| t.name.as_str()), name)
    }

    /// The orientation track called `name`.
    pub fn orientation(&self, name: &str) -> Option<&OrientationTrack> {
        self.orientation_index(name).map(|i| &self.orientations[i])
    }

    /// Median frame interval (s); 0 for fewer than two frames.
    pub fn frame_interval(&self) -> f64 {
        let mut d: Vec<f64> = self.times.windows(2).map(|w| w[1] - w[0]).collect();
        if d.is_empty() {
            return 0.0;
        }
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    }

    /// Scales file units to metres and turns file axes into world axes (z up). Orientations
    /// are conjugated (`C q C⁻¹`), so they stay rotations from the rig's rest pose, now in
    /// world axes: a segment at rest has the identity, whatever the file's up axis.
    pub fn normalise(&mut self, unit: LengthUnit, up: UpAxis) {
        let s = unit.metres();
        let r = up.world_from_file();
        for t in &mut self.points {
            for p in &mut t.samples {
                let v = r * Vector3::new(p[0], p[1], p[2]) * s;
                *p = [v.x, v.y, v.z];
            }
        }
        if up != UpAxis::Z {
            for t in &mut self.orientations {
                for q in &mut t.samples {
                    if q.iter().all(|v| v.is_finite()) {
                        let w = r.quaternion() * quaternion_from_xyzw(*q) * r.inverse().quaternion();
                        *q = xyzw(&w);
                    }
                }
            }
        }
    }

    /// Checks the invariants readers promise: finite, strictly increasing times; every track
    /// as long as the time axis; unique names; at least one frame and one point.
    pub fn validate(&self) -> Result<(), MocapError> {
        let bad = |m: String| Err(MocapError::Detection(format!("{} recording: {m}", self.format)));
        let samples = (self.points.len() + self.orientations.len()).saturating_mul(self.times.len());
        if samples > MAX_RECORDING_SAMPLES {
            return bad(format!(
                "{samples} samples ({} tracks × {} frames), more than the limit of {MAX_RECORDING_SAMPLES}",
                self.points.len() + self.orientations.len(),
                self.times.len()
            ));
        }
        if self.times.is_empty() {
            return bad("no frame".into());
        }
        if self.points.is_empty() {
            return bad("no point".into());
        }
        if let Some(i) = self.times.iter().position(|t| !t.is_finite()) {
            return bad(format!("time of frame {i} is not finite"));
        }
        if let Some(i) = self.times.windows(2).position(|w| w[1] <= w[0]) {
            return bad(format!("times do not increase at frame {}", i + 1));
        }
        let mut names = std::collections::HashSet::new();
        for t in &self.points {
            if t.samples.len() != self.times.len() {
                return bad(format!(
                    "track {:?} has {} samples for {} frames",
                    t.name,
                    t.samples.len(),
                    self.times.len()
                ));
            }
            if !names.insert(t.name.as_str()) {
                return bad(format!("point {:?} appears twice", t.name));
            }
        }
        for t in &self.orientations {
            if t.samples.len() != self.times.len() {
                return bad(format!(
                    "orientation {:?} has {} samples for {} frames",
                    t.name,
                    t.samples.len(),
                    self.times.len()
                ));
            }
        }
        Ok(())
    }
}

fn find<'a>(names: impl Iterator<Item = &'a str> + Clone, name: &str) -> Option<usize> {
    let mut all = names;
    let exact = all.clone().position(|n| n == name);
    exact.or_else(|| all.position(|n| strip_subject(n) == name))
}

/// `Subject:LFHD ` → `LFHD`.
pub(crate) fn strip_subject(label: &str) -> &str {
    let l = label.trim();
    l.rsplit_once(':').map_or(l, |(_, rest)| rest.trim())
}

/// Times `0, dt, 2 dt, …` for `n` frames.
pub(crate) fn uniform_times(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}
