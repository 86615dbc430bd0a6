//! The tables the planning verbs print: one row per key-frame, one line per validation figure.

use std::fmt::Write as _;

use mcplan_plan::{KeyFrameStatus, KeyFrames, Method, ValidationReport};
use serde::Serialize;

/// A key-frame as the summary and the table show it.
#[derive(Serialize)]
pub(crate) struct Row {
    pub(crate) state: usize,
    pub(crate) contacts: Vec<String>,
    pub(crate) status: KeyFrameStatus,
    pub(crate) reason: Option<String>,
    pub(crate) cost: f64,
    pub(crate) projection_distances: Vec<(String, f64)>,
    pub(crate) iterations: usize,
}

/// The rows of `k`.
pub(crate) fn keyframe_rows(k: &KeyFrames) -> Vec<Row> {
    k.states
        .iter()
        .map(|s| Row {
            state: s.index,
            contacts: s.contacts.iter().map(|c| c.name.clone()).collect(),
            status: s.status,
            reason: s.reason.clone(),
            cost: s.cost_history.last().copied().unwrap_or(0.0),
            projection_distances: s
                .contacts
                .iter()
                .map(|c| (c.name.clone(), c.projection_distance))
                .collect(),
            iterations: s.iterations,
        })
        .collect()
}

/// The first line of the table.
pub(crate) struct TableHeader<'a> {
    pub(crate) robot: &'a str,
    pub(crate) scene: &'a str,
    pub(crate) demonstration: &'a str,
    pub(crate) method: Method,
    /// The key-frame stage's time (ms).
    pub(crate) keyframes_ms: f64,
}

/// The header line and one row per key-frame (with the reason a skipped one was skipped).
/// `times_ms` is each state's time, when known.
pub(crate) fn write_keyframes(t: &mut String, h: &TableHeader, rows: &[Row], times_ms: &[f64]) {
    let stable = rows.iter().filter(|r| r.status == KeyFrameStatus::Stable).count();
    let _ = writeln!(
        t,
        "{} on {} from {} ({:?}): {} of {} key-frames stable in {:.1} ms",
        h.robot,
        h.scene,
        h.demonstration,
        h.method,
        stable,
        rows.len(),
        h.keyframes_ms
    );
    let _ = writeln!(
        t,
        "{:>5}  {:<8} {:>8} {:>5} {:>8}  contacts (d, m)",
        "state", "status", "Ls", "iter", "ms"
    );
    for (k, r) in rows.iter().enumerate() {
        let d: Vec<String> = r
            .projection_distances
            .iter()
            .map(|(n, d)| format!("{n} {d:.3}"))
            .collect();
        let _ = writeln!(
            t,
            "{:>5}  {:<8} {:>8.4} {:>5} {:>8.2}  {}",
            r.state,
            format!("{:?}", r.status).to_lowercase(),
            r.cost,
            r.iterations,
            times_ms.get(k).copied().unwrap_or(f64::NAN),
            d.join(", ")
        );
        if let Some(reason) = &r.reason {
            let _ = writeln!(t, "{:>5}  skipped: {reason}", "");
        }
    }
}

/// The validation's verdict and one line per figure, then each failure.
pub(crate) fn write_validation(t: &mut String, v: &ValidationReport) {
    let _ = writeln!(
        t,
        "validation at {} Hz ({} samples): {}",
        v.rate_hz,
        v.samples,
        if v.passed { "passed" } else { "FAILED" }
    );
    let rows = [
        (
            "joint-limit violation",
            v.joint_limit_violation.value,
            "rad",
            &v.joint_limit_violation,
        ),
        ("peak joint speed", v.max_velocity.value, "rad/s", &v.max_velocity),
        ("min CoM margin", v.min_com_margin.value, "m", &v.min_com_margin),
        ("max contact slip", v.max_contact_slip.value, "m", &v.max_contact_slip),
        (
            "max penetration (free links)",
            v.max_penetration.value.max(0.0),
            "m",
            &v.max_penetration,
        ),
        (
            "max penetration (at contacts)",
            v.max_contact_penetration.value.max(0.0),
            "m",
            &v.max_contact_penetration,
        ),
        (
            "max self-penetration",
            v.max_self_penetration.value.max(0.0),
            "m",
            &v.max_self_penetration,
        ),
        (
            "contact rolling (info)",
            v.max_contact_rolling.value,
            "m",
            &v.max_contact_rolling,
        ),
        (
            "contact sliding (spheres)",
            v.max_contact_sliding.value,
            "m",
            &v.max_contact_sliding,
        ),
        (
            "contact spin (info)",
            v.max_contact_spin.value,
            "rad",
            &v.max_contact_spin,
        ),
        (
            "contact off its surface",
            v.max_off_surface.value,
            "m",
            &v.max_off_surface,
        ),
        (
            "capsule self-overlap (info)",
            v.max_capsule_self_overlap.value.max(0.0),
            "m",
            &v.max_capsule_self_overlap,
        ),
        (
            "min clearance (free links)",
            v.min_clearance.value,
            "m",
            &v.min_clearance,
        ),
    ];
    for (name, value, unit, e) in rows {
        let _ = writeln!(
            t,
            "  {name:<30} {value:>10.4} {unit:<5} at {:>7.2} s  {}",
            e.time, e.what
        );
    }
    for f in &v.failures {
        let _ = writeln!(t, "  failed: {f}");
    }
}
