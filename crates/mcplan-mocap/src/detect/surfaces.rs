//! The surfaces step: the surfaces contacts are sought on, the scene's or, without one, those
//! inferred from rest plateaus, and the ground's height in the recording.

use mcplan_scene::{Scene, Surface};

use super::series::Series;
use super::{DetectedSurface, DetectionSettings};
use crate::MocapError;
use crate::mapping::ResolvedMapping;
use crate::surfaces::{InferredSurface, RestSeries, infer_surfaces};

/// The surfaces step's result.
pub(super) struct Surfaces {
    /// Ground first.
    pub detected: Vec<DetectedSurface>,
    /// The same surfaces, as the later steps test them.
    pub plain: Vec<Surface>,
    /// Height of the ground in the recording (m).
    pub ground_height: f64,
}

impl Surfaces {
    fn new(detected: Vec<DetectedSurface>, ground_height: f64) -> Self {
        let plain = detected.iter().map(|s| s.surface.clone()).collect();
        Self {
            detected,
            plain,
            ground_height,
        }
    }
}

/// The scene's surfaces, or the rest plateaus of the mapping's points (`points` of the
/// plateau settings, else the feet).
pub(super) fn surfaces(
    scene: Option<&Scene>,
    map: &ResolvedMapping,
    series: &[Series],
    settings: &DetectionSettings,
    dt: f64,
    notes: &mut Vec<String>,
) -> Result<Surfaces, MocapError> {
    match scene {
        Some(scene) => Ok(scene_surfaces(scene)),
        None => inferred(map, series, settings, dt, notes),
    }
}

fn scene_surfaces(scene: &Scene) -> Surfaces {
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
    Surfaces::new(list, g)
}

/// The names of the points whose rests define surfaces.
fn plateau_points<'a>(map: &'a ResolvedMapping, settings: &'a DetectionSettings) -> Vec<&'a str> {
    match &settings.plateaus.points {
        Some(points) => points.iter().map(String::as_str).collect(),
        None => map.roles.feet.iter().map(|f| f.name.as_str()).collect(),
    }
}

fn inferred(
    map: &ResolvedMapping,
    series: &[Series],
    settings: &DetectionSettings,
    dt: f64,
    notes: &mut Vec<String>,
) -> Result<Surfaces, MocapError> {
    let points = plateau_points(map, settings);
    let rest: Vec<RestSeries<'_>> = map
        .contacts
        .iter()
        .zip(series)
        .filter(|(c, _)| points.contains(&c.name.as_str()))
        .map(|(c, s)| RestSeries {
            name: &c.name,
            samples: &s.samples,
            speeds: &s.speeds,
        })
        .collect();
    if rest.is_empty() {
        return Err(MocapError::Detection(format!(
            "without a scene, surfaces are inferred from {points:?}, none of which the mapping defines"
        )));
    }
    let found: Vec<InferredSurface> = infer_surfaces(&rest, dt, settings.z_thresh, &settings.plateaus);
    let Some(g) = found.first().map(|f| f.surface.height) else {
        return Err(MocapError::Detection(format!(
            "no scene given and no rest plateau found: no {} rests {} s slower than {} m/s",
            points.join("/"),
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
    Ok(Surfaces::new(list, g))
}

#[cfg(test)]
mod tests {
    use super::super::fixture::*;
    use super::*;

    #[test]
    fn a_box_top_is_found_at_the_height_the_foot_rests_at() {
        let f = fixture();
        let s = f.surfaces();
        assert_eq!(
            s.detected.len(),
            2,
            "ground and the box, not the hand resting in the air"
        );
        assert!(
            s.ground_height.abs() < 1e-3,
            "the feet stand at z = 0: {}",
            s.ground_height
        );
        let top = &s.detected[1];
        assert!(top.inferred && top.surface.name != mcplan_scene::GROUND);
        assert!(
            (top.height_above_ground - BOX).abs() < 1e-3,
            "{}",
            top.height_above_ground
        );
        assert!(top.surface.contains_xy([FOOT_ON_BOX[0], FOOT_ON_BOX[1]], 0.0));
        assert!(
            !top.surface.contains_xy([0.0, -0.1], 0.0),
            "the standing foot is not on the box"
        );
        // The left foot rests on the box from frame 200 to the end (minus the speed window).
        assert!(top.rest_frames >= 190 && top.rest_frames <= 200, "{}", top.rest_frames);
        assert_eq!(s.plain.len(), 2);
        assert_eq!(s.plain[1], top.surface);
    }

    #[test]
    fn the_feet_are_found_by_their_roles_not_their_names() {
        let renamed = r#"
            name = "renamed"
            [contact.left_sole]
            points = ["lf"]
            [contact.right_sole]
            points = ["rf"]
            [contact.LHand]
            points = ["lh"]
            [roles]
            left_foot = "left_sole"
            right_foot = "right_sole"
        "#;
        let s = fixture_with(renamed).surfaces();
        assert_eq!(s.detected.len(), 2);
        assert!((s.detected[1].height_above_ground - BOX).abs() < 1e-3);
        // Without the roles, the mapping has no feet to infer surfaces from.
        let f = fixture_with(renamed.split("[roles]").next().unwrap());
        let e = surfaces(
            None,
            &f.map,
            &f.series,
            &DetectionSettings::default(),
            0.01,
            &mut Vec::new(),
        )
        .err()
        .unwrap();
        assert!(
            e.to_string()
                .contains("[\"LFoot\", \"RFoot\"], none of which the mapping defines"),
            "{e}"
        );
    }

    #[test]
    fn a_scene_gives_its_surfaces_and_ground() {
        let f = fixture();
        let scene = mcplan_scene::builtin("thesis_simulation").unwrap();
        let s = surfaces(
            Some(&scene),
            &f.map,
            &f.series,
            &DetectionSettings::default(),
            0.01,
            &mut Vec::new(),
        )
        .unwrap();
        assert_eq!(s.ground_height, scene.ground.height);
        assert_eq!(s.plain, scene.surfaces());
        for d in &s.detected {
            assert!(!d.inferred);
            assert_eq!(d.height_above_ground, d.surface.height - scene.ground.height);
        }
        assert!(
            s.detected
                .iter()
                .any(|d| d.surface.name == "box.top" && (d.height_above_ground - 0.275).abs() < 1e-12)
        );
    }
}
