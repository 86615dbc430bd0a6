//! Mapping profiles (TOML, `assets/mappings/`): which recorded points make each of the
//! planner's contact points (LHand … RFoot) and body frames (pelvis, shoulders, hips), and how
//! to read the recording (units, up axis) when the file does not say.
//!
//! A `[roles]` table names the feet, pelvis and hips when the profile calls them otherwise
//! ([`Roles`]).
//!
//! A contact point is the mean of its candidates: recorded points, or offsets from them in a
//! segment's frame (the DeepMimic knee is a sphere on the shin, 4.5 cm below the joint). Its
//! height for detection is the lowest candidate's, less `standoff`, the distance from that
//! candidate to a surface it touches (a marker centre sits 1–4 cm above the floor).

use std::collections::BTreeMap;

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::MocapError;
use crate::recording::{LengthUnit, ReadOptions, Recording, UpAxis};

/// A mapping profile, as written in TOML.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MappingProfile {
    /// What it maps (a marker set or a skeleton).
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// How to read recordings this profile is for.
    #[serde(default)]
    pub recording: RecordingSettings,
    /// Planner contact point name (`LHand`, …) → its definition.
    #[serde(rename = "contact")]
    pub contacts: BTreeMap<String, ContactPointDef>,
    /// Body frame name (`pelvis`, `left_shoulder`, …) → its definition.
    #[serde(rename = "segment", default)]
    pub segments: BTreeMap<String, SegmentDef>,
    /// Which contact points are the feet and which segments the pelvis and hips.
    #[serde(default)]
    pub roles: Roles,
}

/// A side of the body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The demonstrator's left.
    Left,
    /// The demonstrator's right.
    Right,
}

impl Side {
    /// Left, then right: the order sides are reported in.
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];
}

/// The body parts detection treats specially, by the names the profile gives them: the feet
/// are added at the initial and goal states (Algorithm 1 step 1), define the ground and are
/// the start the detection is aligned to; the hips (else the pelvis) and feet measure the leg;
/// the pelvis gives each phase's body pose. A name left out is the planner's (`LFoot`,
/// `RFoot`) or the conventional segment name (`pelvis`, `left_hip`, `right_hip`), and the role
/// is absent when the profile has no such point or segment; a name given must exist.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Roles {
    /// The left foot's contact point (`[contact.NAME]`).
    #[serde(default)]
    pub left_foot: Option<String>,
    /// The right foot's contact point.
    #[serde(default)]
    pub right_foot: Option<String>,
    /// The pelvis segment (`[segment.NAME]`).
    #[serde(default)]
    pub pelvis: Option<String>,
    /// The left hip segment.
    #[serde(default)]
    pub left_hip: Option<String>,
    /// The right hip segment.
    #[serde(default)]
    pub right_hip: Option<String>,
}

impl Roles {
    /// The contact point that is the `side` foot.
    pub fn foot(&self, side: Side) -> &str {
        match side {
            Side::Left => self.left_foot.as_deref().unwrap_or("LFoot"),
            Side::Right => self.right_foot.as_deref().unwrap_or("RFoot"),
        }
    }

    /// The segment that is the `side` hip.
    pub fn hip(&self, side: Side) -> &str {
        match side {
            Side::Left => self.left_hip.as_deref().unwrap_or("left_hip"),
            Side::Right => self.right_hip.as_deref().unwrap_or("right_hip"),
        }
    }

    /// The pelvis segment.
    pub fn pelvis(&self) -> &str {
        self.pelvis.as_deref().unwrap_or("pelvis")
    }

    /// Both feet, left then right.
    pub fn feet(&self) -> [&str; 2] {
        Side::BOTH.map(|s| self.foot(s))
    }

    /// Every name given explicitly must be one of the profile's contacts (feet) or segments.
    fn validate(&self, profile: &MappingProfile) -> Result<(), MocapError> {
        let contacts = [("left_foot", &self.left_foot), ("right_foot", &self.right_foot)];
        for (role, name) in contacts {
            if let Some(n) = name.as_deref().filter(|n| !profile.contacts.contains_key(*n)) {
                return Err(MocapError::Mapping(format!("roles.{role}: no [contact.{n}]")));
            }
        }
        let segments = [
            ("pelvis", &self.pelvis),
            ("left_hip", &self.left_hip),
            ("right_hip", &self.right_hip),
        ];
        for (role, name) in segments {
            if let Some(n) = name.as_deref().filter(|n| !profile.segments.contains_key(*n)) {
                return Err(MocapError::Mapping(format!("roles.{role}: no [segment.{n}]")));
            }
        }
        Ok(())
    }
}

/// A role resolved against a profile: its name, and its index among the resolved contact
/// points (feet) or segments (pelvis, hips) when the profile has it.
#[derive(Clone, Debug, PartialEq)]
pub struct Role {
    /// The name the profile gives it.
    pub name: String,
    /// Index into [`ResolvedMapping::contacts`] or [`ResolvedMapping::segments`].
    pub index: Option<usize>,
}

/// The roles of a [`ResolvedMapping`].
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedRoles {
    /// Left and right foot (contact points).
    pub feet: [Role; 2],
    /// Left and right hip (segments).
    pub hips: [Role; 2],
    /// The pelvis (segment).
    pub pelvis: Role,
}

impl ResolvedRoles {
    /// The `side` foot.
    pub fn foot(&self, side: Side) -> &Role {
        &self.feet[side as usize]
    }

    /// The `side` hip.
    pub fn hip(&self, side: Side) -> &Role {
        &self.hips[side as usize]
    }
}

/// Overrides for what the file does not say (or says wrongly).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingSettings {
    /// Length unit of the file.
    #[serde(default)]
    pub units: Option<LengthUnit>,
    /// Up axis of the file.
    #[serde(default)]
    pub up: Option<UpAxis>,
    /// Keep a BVH T-pose first frame.
    #[serde(default)]
    pub keep_t_pose: bool,
}

/// One planner contact point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactPointDef {
    /// Recorded point names (markers or joints); the subject prefix may be omitted.
    pub points: Vec<String>,
    /// Offsets (m) from the mean of `points`, in `frame`'s axes at rest (world axes, z up);
    /// when given, they replace `points` as the candidates.
    #[serde(default)]
    pub offsets: Vec<[f64; 3]>,
    /// The segment whose orientation turns `offsets` and gives the contact's orientation: a
    /// `[segment.NAME]` of this profile, or a recorded orientation (skeleton joint).
    #[serde(default)]
    pub frame: Option<String>,
    /// Distance (m) from the lowest candidate to a surface it touches.
    #[serde(default)]
    pub standoff: f64,
    /// Keep only the heading (rotation about world z) of the frame's orientation: the contact
    /// lies flat on the surface, turned as demonstrated. For feet whose frame is pitched (a
    /// triad from the ankle, high, to the toe, low).
    #[serde(default)]
    pub yaw_only: bool,
}

/// Which axis the third triad marker gives.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum ThirdAxis {
    /// The third marker lies toward +z of the segment.
    #[default]
    #[serde(rename = "z")]
    Z,
    /// The third marker lies toward +y of the segment.
    #[serde(rename = "y")]
    Y,
}

/// A body frame: a position and, where the recording allows, an orientation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentDef {
    /// Its origin: the mean of these recorded points.
    pub origin: Vec<String>,
    /// Orientation from a recorded orientation (skeleton joint, rigid body).
    #[serde(default)]
    pub joint: Option<String>,
    /// Orientation from three markers: x from the first toward the second, the third toward
    /// `third_axis` (orthogonalised), right-handed.
    #[serde(default)]
    pub triad: Option<[String; 3]>,
    /// Which axis the third triad marker gives.
    #[serde(default)]
    pub third_axis: ThirdAxis,
}

impl MappingProfile {
    /// Parses and checks a profile.
    pub fn from_toml(text: &str) -> Result<Self, MocapError> {
        let p: Self = toml::from_str(text).map_err(|e| {
            let msg = MocapError::one_line(e.message());
            match e.span() {
                Some(span) => {
                    let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                    MocapError::Mapping(format!("line {line}: {msg}"))
                }
                None => MocapError::Mapping(msg),
            }
        })?;
        p.validate()?;
        Ok(p)
    }

    /// A shipped profile by name (`cmu41_c3d`, `cgspeed_cmu_bvh`, `iclone_cc3_bvh`,
    /// `deepmimic_humanoid3d`).
    pub fn builtin(name: &str) -> Option<Result<Self, MocapError>> {
        BUILTIN_MAPPINGS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, text)| Self::from_toml(text))
    }

    /// Checks what serde cannot: at least one contact, non-empty point lists, finite
    /// numbers, frames that name a segment or are left for the recording to resolve.
    pub fn validate(&self) -> Result<(), MocapError> {
        let bad = |m: String| Err(MocapError::Mapping(m));
        if self.contacts.is_empty() {
            return bad("no [contact.NAME] table".into());
        }
        for (name, c) in &self.contacts {
            if c.points.is_empty() {
                return bad(format!("contact {name}: `points` is empty"));
            }
            if !(c.standoff.is_finite() && c.standoff.abs() < 1.0) {
                return bad(format!("contact {name}: standoff {} m is not plausible", c.standoff));
            }
            if c.offsets.iter().flatten().any(|v| !v.is_finite()) {
                return bad(format!("contact {name}: an offset is not finite"));
            }
            if !c.offsets.is_empty() && c.frame.is_none() {
                return bad(format!("contact {name}: offsets need a `frame`"));
            }
        }
        for (name, s) in &self.segments {
            if s.origin.is_empty() {
                return bad(format!("segment {name}: `origin` is empty"));
            }
            if s.joint.is_some() && s.triad.is_some() {
                return bad(format!("segment {name}: give `joint` or `triad`, not both"));
            }
        }
        self.roles.validate(self)
    }

    /// What the reader should assume for this profile's recordings.
    pub fn read_options(&self) -> ReadOptions {
        ReadOptions {
            units: self.recording.units,
            up: self.recording.up,
            keep_t_pose: self.recording.keep_t_pose,
            character: None,
        }
    }

    /// Resolves every name against `recording` (indices, once), failing on the first name
    /// the recording lacks.
    pub fn resolve(&self, recording: &Recording) -> Result<ResolvedMapping, MocapError> {
        let point = |owner: &str, n: &str| {
            recording.point_index(n).ok_or_else(|| {
                MocapError::Mapping(format!(
                    "{owner}: point {n:?} is not in the {} recording ({} points, e.g. {})",
                    recording.format,
                    recording.points.len(),
                    recording
                        .points
                        .iter()
                        .take(4)
                        .map(|t| t.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })
        };
        let mut segments = Vec::new();
        for (name, s) in &self.segments {
            let owner = format!("segment {name}");
            let origin = s
                .origin
                .iter()
                .map(|n| point(&owner, n))
                .collect::<Result<Vec<_>, _>>()?;
            let orientation = match (&s.joint, &s.triad) {
                (Some(j), _) => SegmentOrientation::Joint(recording.orientation_index(j).ok_or_else(|| {
                    MocapError::Mapping(format!("{owner}: the recording has no orientation for {j:?}"))
                })?),
                (None, Some(t)) => SegmentOrientation::Triad(
                    [point(&owner, &t[0])?, point(&owner, &t[1])?, point(&owner, &t[2])?],
                    s.third_axis,
                ),
                (None, None) => SegmentOrientation::None,
            };
            segments.push(ResolvedSegment {
                name: name.clone(),
                origin,
                orientation,
            });
        }
        let mut contacts = Vec::new();
        for (name, c) in &self.contacts {
            let owner = format!("contact {name}");
            let points = c
                .points
                .iter()
                .map(|n| point(&owner, n))
                .collect::<Result<Vec<_>, _>>()?;
            let frame = match &c.frame {
                None => None,
                Some(f) => Some(match segments.iter().position(|s| &s.name == f) {
                    Some(k) => FrameRef::Segment(k),
                    None => FrameRef::Joint(
                        recording
                            .orientation_index(f)
                            .ok_or_else(|| {
                                MocapError::Mapping(format!(
                                    "{owner}: frame {f:?} is neither a [segment] of the profile nor an orientation in the recording"
                                ))
                            })?,
                    ),
                }),
            };
            contacts.push(ResolvedContact {
                name: name.clone(),
                points,
                offsets: c.offsets.iter().map(|o| Vector3::from(*o)).collect(),
                frame,
                standoff: c.standoff,
                yaw_only: c.yaw_only,
            });
        }
        let contact = |name: &str| Role {
            name: name.to_string(),
            index: contacts.iter().position(|c| c.name == name),
        };
        let segment = |name: &str| Role {
            name: name.to_string(),
            index: segments.iter().position(|s| s.name == name),
        };
        let roles = ResolvedRoles {
            feet: Side::BOTH.map(|s| contact(self.roles.foot(s))),
            hips: Side::BOTH.map(|s| segment(self.roles.hip(s))),
            pelvis: segment(self.roles.pelvis()),
        };
        Ok(ResolvedMapping {
            contacts,
            segments,
            roles,
        })
    }
}

/// The shipped profiles, compiled in.
pub const BUILTIN_MAPPINGS: [(&str, &str); 4] = [
    ("cmu41_c3d", include_str!("../../../assets/mappings/cmu41_c3d.toml")),
    (
        "cgspeed_cmu_bvh",
        include_str!("../../../assets/mappings/cgspeed_cmu_bvh.toml"),
    ),
    (
        "iclone_cc3_bvh",
        include_str!("../../../assets/mappings/iclone_cc3_bvh.toml"),
    ),
    (
        "deepmimic_humanoid3d",
        include_str!("../../../assets/mappings/deepmimic_humanoid3d.toml"),
    ),
];

/// Where a segment's orientation comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum SegmentOrientation {
    /// A recorded orientation track (index).
    Joint(usize),
    /// Three point tracks (indices) and what the third gives.
    Triad([usize; 3], ThirdAxis),
    /// None: the segment has a position only.
    None,
}

/// A segment resolved against a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedSegment {
    /// Its name in the profile.
    pub name: String,
    /// Point tracks whose mean is the origin.
    pub origin: Vec<usize>,
    /// Where the orientation comes from.
    pub orientation: SegmentOrientation,
}

/// A frame a contact point refers to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameRef {
    /// A segment of the profile (index into `segments`).
    Segment(usize),
    /// A recorded orientation track (index).
    Joint(usize),
}

/// A contact point resolved against a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedContact {
    /// Planner contact point name.
    pub name: String,
    /// Point tracks (indices).
    pub points: Vec<usize>,
    /// Offsets in the frame's rest axes (m).
    pub offsets: Vec<Vector3<f64>>,
    /// The frame for offsets and orientation.
    pub frame: Option<FrameRef>,
    /// Distance from the lowest candidate to a touched surface (m).
    pub standoff: f64,
    /// Contact orientation: the frame's heading only.
    pub yaw_only: bool,
}

/// A profile resolved against one recording: indices instead of names.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedMapping {
    /// Contact points, in the profile's (sorted) order.
    pub contacts: Vec<ResolvedContact>,
    /// Body frames.
    pub segments: Vec<ResolvedSegment>,
    /// The feet, hips and pelvis among them.
    pub roles: ResolvedRoles,
}

/// One contact point at one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSample {
    /// Mean of the candidates (m, world).
    pub position: Vector3<f64>,
    /// Lowest candidate's z less the standoff (m).
    pub height: f64,
}

fn mean(rec: &Recording, idx: &[usize], frame: usize) -> Option<Vector3<f64>> {
    let mut sum = Vector3::zeros();
    for &i in idx {
        sum += rec.points[i].at(frame)?;
    }
    Some(sum / idx.len() as f64)
}

impl ResolvedMapping {
    /// World orientation of segment `k` at `frame`, if the recording has it there.
    pub fn segment_orientation(&self, rec: &Recording, k: usize, frame: usize) -> Option<UnitQuaternion<f64>> {
        match &self.segments[k].orientation {
            SegmentOrientation::None => None,
            SegmentOrientation::Joint(j) => rec.orientations[*j].at(frame),
            SegmentOrientation::Triad([a, b, c], third) => {
                let (a, b, c) = (
                    rec.points[*a].at(frame)?,
                    rec.points[*b].at(frame)?,
                    rec.points[*c].at(frame)?,
                );
                let x = (b - a).try_normalize(1e-9)?;
                let t = c - a;
                let t = (t - x * x.dot(&t)).try_normalize(1e-9)?;
                let (y, z) = match third {
                    ThirdAxis::Z => (t.cross(&x), t),
                    ThirdAxis::Y => (t, x.cross(&t)),
                };
                let m = Matrix3::from_columns(&[x, y, z]);
                Some(UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
                    m,
                )))
            }
        }
    }

    /// World position of segment `k` at `frame`.
    pub fn segment_position(&self, rec: &Recording, k: usize, frame: usize) -> Option<Vector3<f64>> {
        mean(rec, &self.segments[k].origin, frame)
    }

    /// The orientation of contact `c`'s frame at `frame`.
    pub fn contact_orientation(&self, rec: &Recording, c: usize, frame: usize) -> Option<UnitQuaternion<f64>> {
        match self.contacts[c].frame? {
            FrameRef::Segment(k) => self.segment_orientation(rec, k, frame),
            FrameRef::Joint(j) => rec.orientations[j].at(frame),
        }
    }

    /// The orientation a contact of point `c` at `frame` is written with: its frame's, or
    /// only that frame's heading (`yaw_only`: the x axis's direction in the x–y plane).
    pub fn contact_pose_orientation(&self, rec: &Recording, c: usize, frame: usize) -> Option<UnitQuaternion<f64>> {
        let q = self.contact_orientation(rec, c, frame)?;
        if !self.contacts[c].yaw_only {
            return Some(q);
        }
        let x = q * Vector3::x();
        let yaw = x.y.atan2(x.x);
        (x.x.hypot(x.y) > 1e-6).then(|| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw))
    }

    /// Contact point `c` at `frame`; `None` where a sample it needs is missing.
    pub fn contact_sample(&self, rec: &Recording, c: usize, frame: usize) -> Option<ContactSample> {
        let def = &self.contacts[c];
        let origin = mean(rec, &def.points, frame)?;
        if def.offsets.is_empty() {
            let mut lowest = f64::INFINITY;
            for &i in &def.points {
                lowest = lowest.min(rec.points[i].at(frame)?.z);
            }
            return Some(ContactSample {
                position: origin,
                height: lowest - def.standoff,
            });
        }
        let r = self.contact_orientation(rec, c, frame)?;
        let mut sum = Vector3::zeros();
        let mut lowest = f64::INFINITY;
        for o in &def.offsets {
            let p = origin + r * o;
            sum += p;
            lowest = lowest.min(p.z);
        }
        Some(ContactSample {
            position: sum / def.offsets.len() as f64,
            height: lowest - def.standoff,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recording() -> Recording {
        let mut rec = Recording::new("csv", vec![0.0, 0.01]);
        for name in ["a", "b", "c"] {
            rec.points.push(crate::recording::Track {
                name: name.into(),
                samples: vec![[0.0; 3]; 2],
            });
        }
        rec
    }

    #[test]
    fn roles_default_to_the_conventional_names_and_may_be_renamed() {
        let base = "name = \"m\"\n[contact.LFoot]\npoints = [\"a\"]\n[contact.sole]\npoints = [\"b\"]\n[segment.pelvis]\norigin = [\"c\"]\n[segment.hip_l]\norigin = [\"a\"]\n";
        let m = MappingProfile::from_toml(base).unwrap().resolve(&recording()).unwrap();
        fn index(r: &Role) -> (&str, Option<usize>) {
            (r.name.as_str(), r.index)
        }
        assert_eq!(index(m.roles.foot(Side::Left)), ("LFoot", Some(0)));
        assert_eq!(
            index(m.roles.foot(Side::Right)),
            ("RFoot", None),
            "absent, not an error"
        );
        assert_eq!(index(&m.roles.pelvis), ("pelvis", Some(1)));
        assert_eq!(index(m.roles.hip(Side::Left)), ("left_hip", None));
        let renamed = format!("{base}[roles]\nright_foot = \"sole\"\nleft_hip = \"hip_l\"\n");
        let m = MappingProfile::from_toml(&renamed)
            .unwrap()
            .resolve(&recording())
            .unwrap();
        assert_eq!(index(m.roles.foot(Side::Right)), ("sole", Some(1)));
        assert_eq!(index(m.roles.hip(Side::Left)), ("hip_l", Some(0)));
        assert_eq!(m.contacts[1].name, "sole");
        assert_eq!(m.segments[0].name, "hip_l");
        // A role given must exist; an unknown role is a typo.
        for (roles, what) in [
            ("left_foot = \"LHand\"", "roles.left_foot: no [contact.LHand]"),
            ("pelvis = \"hip\"", "roles.pelvis: no [segment.hip]"),
            ("right_hip = \"LFoot\"", "roles.right_hip: no [segment.LFoot]"),
            ("head = \"c\"", "unknown field `head`"),
        ] {
            let e = MappingProfile::from_toml(&format!("{base}[roles]\n{roles}\n"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("mapping: ") && e.contains(what) && !e.contains('\n'),
                "{roles}: {e}"
            );
        }
    }

    #[test]
    fn every_shipped_mapping_keeps_its_feet_pelvis_and_hips() {
        for (name, text) in BUILTIN_MAPPINGS {
            let p = MappingProfile::from_toml(text).unwrap();
            assert_eq!(p.roles, Roles::default(), "{name} needs no [roles]");
            assert_eq!(p.roles.feet(), ["LFoot", "RFoot"]);
            assert!(p.roles.feet().iter().all(|f| p.contacts.contains_key(*f)), "{name}");
            for s in [p.roles.pelvis(), p.roles.hip(Side::Left), p.roles.hip(Side::Right)] {
                assert!(p.segments.contains_key(s), "{name}: {s}");
            }
        }
    }
}
