//! The motions the page plays: configurations sampled at the playback rate, with the CoM, and
//! for the plan the support polygon of the supports held at each sample and the CoM's margin
//! in it (the validation's polygon: `mcplan_plan::validate`).

use mcplan_model::{Data, forward_kinematics};
use mcplan_plan::hold::touch_point;
use mcplan_plan::keyframe::touch_points;
use mcplan_robot::{ContactId, Robot};
use mcplan_scene::{Scene, Surface};
use mcplan_stability::SupportPolygon;
use mcplan_trajectory::Motion;
use nalgebra::{DVector, Vector2};

use crate::ReportError;

/// Configurations over time.
pub struct Samples {
    /// Sample times (s).
    pub times: Vec<f64>,
    /// Configuration `q` at each time (model convention).
    pub q: Vec<DVector<f64>>,
}

/// The sample times `k / rate` over `[0, duration]`, the end included.
pub fn sample_times(duration: f64, rate_hz: f64) -> Vec<f64> {
    let n = (duration * rate_hz).floor() as usize;
    let mut times: Vec<f64> = (0..=n).map(|k| k as f64 / rate_hz).collect();
    if times.last().is_some_and(|&t| duration - t > 1e-9) {
        times.push(duration);
    }
    times
}

/// The planned configuration at each of `times` (`mcplan_sim::planned_configurations`).
pub fn planned(robot: &Robot, motion: &Motion, times: &[f64]) -> Result<Samples, ReportError> {
    let q =
        mcplan_sim::planned_configurations(robot, motion, times).map_err(|e| ReportError::Mismatch(e.to_string()))?;
    Ok(Samples {
        times: times.to_vec(),
        q,
    })
}

/// Every `stride`-th of the simulated configurations (and the last), `stride` the one that
/// comes nearest to `rate_hz`.
pub fn simulated(
    robot: &Robot,
    times: &[f64],
    configurations: &[Vec<f64>],
    rate_hz: f64,
) -> Result<Samples, ReportError> {
    let nq = robot.model.nq();
    if configurations.len() != times.len() || configurations.iter().any(|q| q.len() != nq) {
        return Err(ReportError::Mismatch(format!(
            "the simulation has {} configurations for {} times, or one without {nq} entries",
            configurations.len(),
            times.len()
        )));
    }
    let mut picked: Vec<usize> = Vec::new();
    let mut next = 0.0;
    for (k, &t) in times.iter().enumerate() {
        if t + 1e-9 >= next {
            picked.push(k);
            next = t + 1.0 / rate_hz;
        }
    }
    if let Some(last) = times.len().checked_sub(1)
        && picked.last() != Some(&last)
    {
        picked.push(last);
    }
    Ok(Samples {
        times: picked.iter().map(|&k| times[k]).collect(),
        q: picked
            .iter()
            .map(|&k| DVector::from_column_slice(&configurations[k]))
            .collect(),
    })
}

/// The CoM (world, m) at each sample.
pub fn centres_of_mass(robot: &Robot, samples: &Samples) -> Result<Vec<[f64; 3]>, ReportError> {
    let mut data = Data::new(&robot.model);
    samples
        .q
        .iter()
        .map(|q| {
            let kin =
                forward_kinematics(&robot.model, &mut data, q).map_err(|e| ReportError::Mismatch(e.to_string()))?;
            Ok(kin.com().into())
        })
        .collect()
}

/// The planned supports at each sample: the polygon their touch points span (xy, counter-
/// clockwise) and the CoM's signed margin in it (m, positive inside).
pub struct SupportTrack {
    /// Per sample, the polygon's vertices.
    pub polygons: Vec<Vec<[f64; 2]>>,
    /// Per sample, the CoM's margin.
    pub com_margin: Vec<f64>,
}

/// The supports of `motion`'s phases held at each sample, where the sample's posture puts them.
pub fn planned_supports(
    robot: &Robot,
    scene: &Scene,
    motion: &Motion,
    samples: &Samples,
) -> Result<SupportTrack, ReportError> {
    let phases: Vec<(ContactId, Surface)> = motion
        .contact_phases
        .iter()
        .map(|p| {
            let c = robot.contact_id(&p.contact).ok_or_else(|| {
                ReportError::Mismatch(format!("contact phase of unknown contact point {:?}", p.contact))
            })?;
            let s = scene
                .surface(&p.surface)
                .ok_or_else(|| ReportError::Mismatch(format!("contact phase on unknown surface {:?}", p.surface)))?;
            Ok((c, s))
        })
        .collect::<Result<_, ReportError>>()?;
    let mut data = Data::new(&robot.model);
    let mut track = SupportTrack {
        polygons: Vec::with_capacity(samples.times.len()),
        com_margin: Vec::with_capacity(samples.times.len()),
    };
    for (&t, q) in samples.times.iter().zip(&samples.q) {
        let kin = forward_kinematics(&robot.model, &mut data, q).map_err(|e| ReportError::Mismatch(e.to_string()))?;
        let mut points = Vec::new();
        for (p, (c, surface)) in motion.contact_phases.iter().zip(&phases) {
            if p.start <= t && t <= p.end {
                let cp = robot.contact(*c);
                let at = touch_point(robot, &kin, *c, surface);
                let placement = kin.world_from_frame(cp.frame);
                points.extend(touch_points(cp, placement, at).map(|v| Vector2::new(v.x, v.y)));
            }
        }
        let polygon = SupportPolygon::from_points(&points);
        let com = kin.com();
        track
            .com_margin
            .push(polygon.signed_margin(&Vector2::new(com.x, com.y)));
        track
            .polygons
            .push(polygon.vertices().iter().map(|v| [v.x, v.y]).collect());
    }
    Ok(track)
}

/// The plan's clock at simulation time `t`: it stood still during each landing wait.
pub fn plan_time(t: f64, waits: &[mcplan_sim::LandingWait]) -> f64 {
    t - waits.iter().map(|w| (t - w.start).clamp(0.0, w.duration)).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_times_cover_the_duration_and_end_on_it() {
        assert_eq!(sample_times(1.0, 4.0), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(sample_times(0.6, 4.0), vec![0.0, 0.25, 0.5, 0.6]);
        assert_eq!(sample_times(0.0, 4.0), vec![0.0]);
    }

    #[test]
    fn the_plan_clock_stands_during_a_wait_and_runs_after_it_shifted() {
        let wait = mcplan_sim::LandingWait {
            contact: "LHand".into(),
            planned: 2.0,
            start: 2.0,
            duration: 0.5,
            touched: true,
        };
        let w = [wait];
        assert_eq!(plan_time(1.0, &w), 1.0);
        assert_eq!(plan_time(2.25, &w), 2.0);
        assert_eq!(plan_time(3.0, &w), 2.5);
    }
}
