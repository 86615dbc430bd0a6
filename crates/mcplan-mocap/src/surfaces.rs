//! Surfaces without a scene: heights where contact points rest repeatedly (rest plateaus).
//!
//! The README's method, automated: keep the frames where a point moves slower than a gate,
//! histogram its height, take the local maxima, and keep those a point rests at for a
//! continuous stretch; the lowest is the ground, the others are bounded by the footprint of
//! the points resting on them.

use mcplan_scene::Surface;
use serde::{Deserialize, Serialize};

use crate::mapping::ContactSample;

/// How plateaus are sought.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlateauSettings {
    /// Contact points whose rests define surfaces; `None`: the mapping's feet
    /// ([`Roles`](crate::Roles)). The feet by default because hands and knees also rest in
    /// the air (hands hanging at the hips or gripping bars, a shin marker 25 cm up while
    /// standing), which would make false surfaces.
    pub points: Option<Vec<String>>,
    /// A resting sample moves slower than this (m/s).
    pub speed: f64,
    /// Histogram bin (m).
    pub bin: f64,
    /// A plateau needs one point resting on it this long without a break (s).
    pub min_rest: f64,
    /// Plateaus closer than this are one (m).
    pub merge: f64,
    /// Growth of a plateau's footprint on each side (m).
    pub margin: f64,
    /// Friction given to inferred surfaces (unknown from kinematics).
    pub friction: f64,
}

impl Default for PlateauSettings {
    fn default() -> Self {
        Self {
            points: None,
            speed: 0.25,
            bin: 0.02,
            min_rest: 0.3,
            merge: 0.1,
            margin: 0.1,
            friction: 0.8,
        }
    }
}

/// A surface found from rest plateaus.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InferredSurface {
    /// The surface (`ground` unbounded; `plateau1`, … bounded by their footprints).
    pub surface: Surface,
    /// Resting frames within the contact threshold of its height, over all points.
    pub rest_frames: usize,
    /// The longest unbroken rest on it (s).
    pub longest_rest: f64,
}

/// One point's series as plateau inference sees it.
pub struct RestSeries<'a> {
    /// Contact point name.
    pub name: &'a str,
    /// Samples per frame (`None`: missing).
    pub samples: &'a [Option<ContactSample>],
    /// Speeds per frame (m/s).
    pub speeds: &'a [Option<f64>],
}

/// Finds rest plateaus of `series` (the points chosen to define surfaces; `points` of the
/// settings is the caller's to apply). `dt` is the frame interval, `z_thresh` the contact
/// height tolerance that decides which samples rest on a plateau. The result is sorted by
/// height, ground first; empty when nothing rests long enough.
pub fn infer_surfaces(
    series: &[RestSeries<'_>],
    dt: f64,
    z_thresh: f64,
    settings: &PlateauSettings,
) -> Vec<InferredSurface> {
    let chosen: Vec<&RestSeries<'_>> = series.iter().collect();
    let resting = |s: &RestSeries<'_>, i: usize| -> Option<ContactSample> {
        let v = s.speeds[i]?;
        (v < settings.speed).then_some(s.samples[i]?)
    };
    let heights: Vec<f64> = chosen
        .iter()
        .flat_map(|s| (0..s.samples.len()).filter_map(|i| resting(s, i)).map(|c| c.height))
        .collect();
    if heights.is_empty() {
        return Vec::new();
    }
    let lo = heights.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = heights.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let bins = (((hi - lo) / settings.bin).ceil() as usize + 1).min(100_000);
    let mut count = vec![0usize; bins];
    for h in &heights {
        count[(((h - lo) / settings.bin) as usize).min(bins - 1)] += 1;
    }
    let at = |i: isize| {
        if i < 0 || i as usize >= bins {
            0
        } else {
            count[i as usize]
        }
    };
    let smooth: Vec<usize> = (0..bins as isize).map(|i| at(i - 1) + 2 * at(i) + at(i + 1)).collect();
    let s_at = |i: isize| {
        if i < 0 || i as usize >= bins {
            0
        } else {
            smooth[i as usize]
        }
    };
    let mut peaks: Vec<(usize, f64)> = (0..bins as isize)
        .filter(|&i| s_at(i) > 0 && s_at(i) >= s_at(i - 1) && s_at(i) > s_at(i + 1))
        .map(|i| (smooth[i as usize], lo + (i as f64 + 0.5) * settings.bin))
        .collect();
    peaks.sort_by_key(|p| std::cmp::Reverse(p.0));
    let min_frames = (settings.min_rest / dt).ceil().max(1.0) as usize;
    let mut found: Vec<InferredSurface> = Vec::new();
    for (_, centre) in peaks {
        // Refine on the samples near the peak: their median is the plateau's height.
        let mut near: Vec<f64> = heights
            .iter()
            .copied()
            .filter(|h| (h - centre).abs() <= 1.5 * settings.bin)
            .collect();
        if near.is_empty() {
            continue;
        }
        near.sort_by(f64::total_cmp);
        let height = near[near.len() / 2];
        if found.iter().any(|f| (f.surface.height - height).abs() < settings.merge) {
            continue;
        }
        let mut longest = 0usize;
        let mut rest_frames = 0usize;
        let (mut xmin, mut xmax, mut ymin, mut ymax) =
            (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
        for s in &chosen {
            let mut run = 0usize;
            for i in 0..s.samples.len() {
                match resting(s, i) {
                    Some(c) if (c.height - height).abs() < z_thresh => {
                        run += 1;
                        rest_frames += 1;
                        longest = longest.max(run);
                        xmin = xmin.min(c.position.x);
                        xmax = xmax.max(c.position.x);
                        ymin = ymin.min(c.position.y);
                        ymax = ymax.max(c.position.y);
                    }
                    _ => run = 0,
                }
            }
        }
        if longest < min_frames {
            continue;
        }
        found.push(InferredSurface {
            surface: Surface {
                name: String::new(),
                height,
                center_xy: [(xmin + xmax) / 2.0, (ymin + ymax) / 2.0],
                half_extents_xy: Some([
                    (xmax - xmin) / 2.0 + settings.margin,
                    (ymax - ymin) / 2.0 + settings.margin,
                ]),
                yaw: 0.0,
                friction: settings.friction,
            },
            rest_frames,
            longest_rest: longest as f64 * dt,
        });
    }
    found.sort_by(|a, b| a.surface.height.total_cmp(&b.surface.height));
    for (k, f) in found.iter_mut().enumerate() {
        if k == 0 {
            f.surface.name = mcplan_scene::GROUND.to_string();
            f.surface.center_xy = [0.0, 0.0];
            f.surface.half_extents_xy = None;
        } else {
            f.surface.name = format!("plateau{k}");
        }
    }
    found
}
