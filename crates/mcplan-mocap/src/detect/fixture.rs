//! A small synthetic demonstration for the steps' tests: at 100 Hz for 4 s, the right foot
//! stands on the ground; the left foot starts 0.2 m up, drops to the ground by frame 50,
//! and steps onto a box top at `BOX` m (frames 150–200) where it stays; the left hand
//! hangs still in the air, then rests on the box in frames 250–330; the pelvis stands at
//! 0.9 m.

use nalgebra::Vector3;

use super::feet::feet;
use super::phases::{PhaseSpan, phases};
use super::runs::{Runs, runs};
use super::series::{Series, series};
use super::surfaces::{Surfaces, surfaces};
use super::{Context, DetectionSettings, Log};
use crate::mapping::{MappingProfile, ResolvedMapping};
use crate::policy::Held;
use crate::recording::{Recording, Track};

/// Frames of the fixture.
pub const N: usize = 400;
/// Height of the box top the left foot and hand rest on (m).
pub const BOX: f64 = 0.3;
/// Where the left foot rests on the box.
pub const FOOT_ON_BOX: [f64; 3] = [0.6, 0.1, BOX];
/// Where the hand rests on the box.
pub const HAND_ON_BOX: [f64; 3] = [0.65, 0.15, BOX];

const MAPPING: &str = r#"
name = "fixture"
[contact.LFoot]
points = ["lf"]
[contact.RFoot]
points = ["rf"]
[contact.LHand]
points = ["lh"]
[segment.pelvis]
origin = ["pv"]
"#;

/// Along a piecewise-linear path through `(frame, position)` knots, held before the first
/// and after the last.
fn path(knots: &[(usize, [f64; 3])]) -> Vec<[f64; 3]> {
    (0..N)
        .map(|f| {
            let i = knots.iter().rposition(|k| k.0 <= f).unwrap_or(0);
            let (f0, a) = knots[i];
            let Some(&(f1, b)) = knots.get(i + 1) else {
                return a;
            };
            let s = ((f as f64 - f0 as f64) / (f1 - f0) as f64).clamp(0.0, 1.0);
            Vector3::from(a).lerp(&Vector3::from(b), s).into()
        })
        .collect()
}

/// The recording, its resolved mapping and the contact points' series.
pub struct Fixture {
    pub rec: Recording,
    pub map: ResolvedMapping,
    pub series: Vec<Series>,
}

/// The fixture with `mapping` (a TOML profile naming the tracks `lf`, `rf`, `lh` and `pv`).
pub fn fixture_with(mapping: &str) -> Fixture {
    let mut rec = Recording::new("csv", (0..N).map(|f| f as f64 * 0.01).collect());
    let air = [0.2, 0.3, 1.0];
    let tracks = [
        (
            "lf",
            path(&[
                (0, [0.0, 0.1, 0.2]),
                (50, [0.0, 0.1, 0.0]),
                (150, [0.0, 0.1, 0.0]),
                (200, FOOT_ON_BOX),
            ]),
        ),
        ("rf", path(&[(0, [0.0, -0.1, 0.0])])),
        (
            "lh",
            path(&[(0, air), (220, air), (250, HAND_ON_BOX), (330, HAND_ON_BOX), (360, air)]),
        ),
        ("pv", path(&[(0, [0.0, 0.0, 0.9]), (200, [0.4, 0.0, 1.1])])),
    ];
    for (name, samples) in tracks {
        rec.points.push(Track {
            name: name.into(),
            samples,
        });
    }
    let map = MappingProfile::from_toml(mapping).unwrap().resolve(&rec).unwrap();
    let settings = DetectionSettings::default();
    let series = (0..map.contacts.len())
        .map(|c| series(&rec, &map, c, &settings, &mut Vec::new()))
        .collect();
    Fixture { rec, map, series }
}

/// The fixture with its own mapping.
pub fn fixture() -> Fixture {
    fixture_with(MAPPING)
}

/// The contact point index of `name` in the fixture's mapping.
pub fn point(f: &Fixture, name: &str) -> usize {
    f.map.contacts.iter().position(|c| c.name == name).unwrap()
}

impl Fixture {
    /// The steps' context with `settings`.
    pub fn cx<'a>(&'a self, settings: &'a DetectionSettings) -> Context<'a> {
        Context {
            rec: &self.rec,
            map: &self.map,
            series: &self.series,
            settings,
        }
    }

    /// The inferred surfaces (default settings).
    pub fn surfaces(&self) -> Surfaces {
        let settings = DetectionSettings::default();
        surfaces(None, &self.map, &self.series, &settings, 0.01, &mut Vec::new()).unwrap()
    }

    /// The runs on the inferred surfaces.
    pub fn runs(&self, surfaces: &Surfaces) -> Runs {
        runs(
            &self.series,
            &surfaces.plain,
            surfaces.ground_height,
            &DetectionSettings::default(),
            0.01,
        )
    }

    /// The phases of the runs.
    pub fn phases(&self, runs: &Runs) -> Vec<PhaseSpan> {
        phases(runs, N, &DetectionSettings::default(), 0.01)
    }

    /// Every step up to the feet, with `settings`: surfaces, runs, phases, the feet added, and
    /// what the feet step logged.
    pub fn through_feet(&self, settings: &DetectionSettings) -> (Surfaces, Runs, Vec<PhaseSpan>, Vec<Vec<Held>>, Log) {
        let (surfaces, mut log) = (
            self.surfaces(),
            Log {
                notes: Vec::new(),
                warnings: Vec::new(),
            },
        );
        let runs = self.runs(&surfaces);
        let phases = self.phases(&runs);
        let extra = feet(&self.cx(settings), &phases, &runs, &surfaces, &mut log);
        (surfaces, runs, phases, extra, log)
    }
}
