//! A small synthetic demonstration for the steps' tests: at 100 Hz for 4 s, the right foot
//! stands on the ground; the left foot starts 0.2 m up, drops to the ground by frame 50,
//! and steps onto a box top at `BOX` m (frames 150–200) where it stays; the left hand
//! hangs still in the air, then rests on the box in frames 250–330; the pelvis stands at
//! 0.9 m.

use nalgebra::Vector3;

use super::DetectionSettings;
use super::series::{Series, series};
use crate::mapping::{MappingProfile, ResolvedMapping};
use crate::recording::{Recording, Track};

/// Frames of the fixture.
pub const N: usize = 400;
/// Height of the box top the left foot and hand rest on (m).
pub const BOX: f64 = 0.3;
/// Where the left foot rests on the box.
pub const FOOT_ON_BOX: [f64; 3] = [0.6, 0.1, BOX];
/// Where the hand rests on the box.
pub const HAND_ON_BOX: [f64; 3] = [0.7, 0.3, BOX];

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
