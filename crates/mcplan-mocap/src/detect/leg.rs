//! [`Detection::leg_length`](super::Detection::leg_length): the demonstrator's hip to foot.

use super::{LEG_LENGTH_PERCENTILE, Log};
use crate::mapping::{ResolvedMapping, Side};
use crate::recording::Recording;

/// The `q` quantile (0–1, nearest rank) of a non-empty `v`.
fn percentile(mut v: Vec<f64>, q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let rank = (q * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

/// Per side, the hip (else pelvis) segment's origin to the foot contact point, over the
/// frames where both are recorded (no interpolation); the mean of the sides measured.
pub(super) fn leg_length(rec: &Recording, map: &ResolvedMapping, log: &mut Log) -> Option<f64> {
    let pelvis = &map.roles.pelvis;
    let mut sides = Vec::new();
    let mut missing = Vec::new();
    for side in Side::BOTH {
        let (hip, foot) = (map.roles.hip(side), &map.roles.foot(side).name);
        let Some((k, hip)) = hip
            .index
            .map(|k| (k, &hip.name))
            .or_else(|| pelvis.index.map(|k| (k, &pelvis.name)))
        else {
            missing.push(format!(
                "{foot}: the mapping has no {} or {} segment",
                hip.name, pelvis.name
            ));
            continue;
        };
        let Some(c) = map.roles.foot(side).index else {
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
        log.notes.push(format!(
            "leg length {hip} → {foot}: {l:.3} m ({}th percentile of {frames} frames)",
            (LEG_LENGTH_PERCENTILE * 100.0).round()
        ));
        sides.push(l);
    }
    if sides.is_empty() {
        log.warnings
            .push(format!("leg length not measured ({})", missing.join("; ")));
        return None;
    }
    if !missing.is_empty() {
        log.notes
            .push(format!("leg length from one side only ({})", missing.join("; ")));
    }
    Some(sides.iter().sum::<f64>() / sides.len() as f64)
}
