//! Each contact point's samples over the recording: short gaps interpolated, speeds by
//! central differences.

use nalgebra::Vector3;

use super::DetectionSettings;
use crate::mapping::{ContactSample, ResolvedMapping};
use crate::recording::Recording;

/// One contact point's series over the recording.
pub(super) struct Series {
    pub samples: Vec<Option<ContactSample>>,
    pub speeds: Vec<Option<f64>>,
    /// Frames that stayed missing after interpolation.
    pub masked: Vec<[usize; 2]>,
}

/// The speed window in frames: ± `settings.speed_window` at the frame interval `dt`.
pub(super) fn speed_frames(settings: &DetectionSettings, dt: f64) -> usize {
    ((settings.speed_window / dt).round() as usize).max(1)
}

/// `[first, last]` of each run of missing samples.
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

/// Contact point `c`'s series: gaps up to `max_interpolated_gap` filled linearly (noted),
/// longer ones masked.
pub(super) fn series(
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
    let k = speed_frames(settings, rec.frame_interval().max(1e-9));
    let speeds = speeds(&samples, &rec.times, k);
    Series {
        samples,
        speeds,
        masked,
    }
}

/// Speeds (m/s) by central differences over ± `k` frames, shortened at the ends; `None`
/// where a sample either side is missing.
pub(super) fn speeds(samples: &[Option<ContactSample>], times: &[f64], k: usize) -> Vec<Option<f64>> {
    let n = samples.len();
    (0..n)
        .map(|f| {
            let (a, b) = (f.saturating_sub(k), (f + k).min(n - 1));
            if a == b {
                return Some(0.0);
            }
            let (p, q) = (samples[a]?, samples[b]?);
            Some((q.position - p.position).norm() / (times[b] - times[a]))
        })
        .collect()
}

fn zero_sample() -> ContactSample {
    ContactSample {
        position: Vector3::zeros(),
        height: 0.0,
    }
}

#[cfg(test)]
pub(super) mod fixture {
    //! Series built from positions, as the steps' tests use them.

    use super::*;

    /// The frame interval of the fixtures (100 Hz).
    pub const DT: f64 = 0.01;

    /// A series from per-frame positions (`None`: missing), height = z, no gap filled.
    pub fn series_of(positions: &[Option<[f64; 3]>]) -> Series {
        let samples: Vec<Option<ContactSample>> = positions
            .iter()
            .map(|p| {
                p.map(|p| ContactSample {
                    position: Vector3::from(p),
                    height: p[2],
                })
            })
            .collect();
        let times: Vec<f64> = (0..samples.len()).map(|f| f as f64 * DT).collect();
        let speeds = speeds(&samples, &times, speed_frames(&DetectionSettings::default(), DT));
        Series {
            masked: gaps(&samples),
            samples,
            speeds,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::fixture::*;
    use super::*;

    #[test]
    fn speeds_are_the_central_difference_and_none_next_to_a_gap() {
        // 1 m/s along x, with frame 50 missing.
        let mut p: Vec<Option<[f64; 3]>> = (0..100).map(|f| Some([f as f64 * DT, 0.0, 0.0])).collect();
        p[50] = None;
        let s = series_of(&p);
        let k = speed_frames(&DetectionSettings::default(), DT);
        assert_eq!(k, 3);
        // A speed needs only the window's ends: unknown exactly where an end is missing.
        for f in 0..100 {
            match f {
                47 | 53 => assert_eq!(s.speeds[f], None, "frame {f} needs frame 50"),
                _ => assert!(
                    (s.speeds[f].unwrap() - 1.0).abs() < 1e-9,
                    "frame {f}: {:?}",
                    s.speeds[f]
                ),
            }
        }
        assert_eq!(s.masked, [[50, 50]]);
    }
}
