//! Rejects IK problems the solver cannot attempt, with a message naming the culprit.

use mcplan_geometry::CollisionModel;
use mcplan_model::Model;
use mcplan_model::math::Vec3;
use nalgebra::DVector;

use crate::{IkError, IkProblem, Priority, Task, TaskKind};

/// Coordinates beyond this (m) are treated as malformed: a kilometre-scale target is a unit or
/// frame mistake, and squared residuals of 1e155 m overflow.
const MAX_COORDINATE: f64 = 1e6;

/// Rejects problems the solver cannot attempt, with a message naming the culprit.
pub(crate) fn validate(
    model: &Model,
    collisions: Option<&CollisionModel>,
    problem: &IkProblem,
    seed: &DVector<f64>,
) -> Result<(), IkError> {
    if problem.tasks.is_empty() {
        return Err(IkError::NoTasks);
    }
    if seed.len() != model.nq() {
        return Err(mcplan_model::ModelError::DimensionMismatch {
            what: "seed configuration",
            expected: model.nq(),
            got: seed.len(),
        }
        .into());
    }
    if let Some(k) = seed.iter().position(|v| !v.is_finite() || v.abs() > MAX_COORDINATE) {
        return Err(IkError::NonFinite(format!("seed entry {k} ({})", seed[k])));
    }
    if model.is_floating() {
        let norm = seed.rows(3, 4).norm();
        if !(1e-6..=1e6).contains(&norm) {
            return Err(IkError::Invalid(format!(
                "seed base quaternion has norm {norm}; it must be unit"
            )));
        }
    }
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(IkError::Invalid(format!("{what} must be positive and finite, got {v}")))
        }
    };
    positive("tolerance", problem.tolerance)?;
    positive("max_step", problem.constraints.max_step)?;
    if problem.constraints.clearance_activation.is_nan() || problem.constraints.clearance_activation < 0.0 {
        return Err(IkError::Invalid("clearance_activation must be ≥ 0".into()));
    }
    for (i, t) in problem.tasks.iter().enumerate() {
        validate_task(model, i, t)?;
    }
    if let Some(p) = &problem.constraints.com_polygon {
        if p.normals.len() != p.offsets.len() {
            return Err(IkError::Invalid(
                "com polygon: normals and offsets differ in length".into(),
            ));
        }
        let finite =
            p.normals.iter().all(|n| n.iter().all(|v| v.is_finite())) && p.offsets.iter().all(|d| d.is_finite());
        if !finite {
            return Err(IkError::NonFinite("com polygon".into()));
        }
    }
    if !problem.constraints.clearance.is_empty() {
        let cm = collisions.ok_or(IkError::NoCollisionModel)?;
        for c in &problem.constraints.clearance {
            if !c.margin.is_finite() {
                return Err(IkError::NonFinite("clearance margin".into()));
            }
            for s in [c.a, c.b] {
                if !cm.contains(s) {
                    return Err(IkError::Invalid(format!(
                        "clearance shape {s:?} is not in the collision model"
                    )));
                }
            }
        }
    }
    Ok(())
}

fn validate_task(model: &Model, index: usize, task: &Task) -> Result<(), IkError> {
    let name = || format!("task {index} ({})", task.kind.kind_name());
    if let Priority::Soft { weight } = task.priority
        && !(weight.is_finite() && weight > 0.0)
    {
        return Err(IkError::Invalid(format!(
            "{}: weight must be positive and finite, got {weight}",
            name()
        )));
    }
    let frame_ok = |f: mcplan_model::FrameId| {
        if f.0 < model.frames.len() {
            Ok(())
        } else {
            Err(IkError::Invalid(format!("{}: frame id {} out of range", name(), f.0)))
        }
    };
    let finite3 = |v: &Vec3| {
        if v.iter().all(|x| x.is_finite() && x.abs() <= MAX_COORDINATE) {
            Ok(())
        } else {
            Err(IkError::NonFinite(format!(
                "{}: target (or beyond {MAX_COORDINATE} m)",
                name()
            )))
        }
    };
    match &task.kind {
        TaskKind::FramePose { frame, target } => {
            frame_ok(*frame)?;
            finite3(&target.translation.vector)?;
            if !target.rotation.matrix().iter().all(|x| x.is_finite()) {
                return Err(IkError::NonFinite(format!("{}: target orientation", name())));
            }
        }
        TaskKind::FramePosition { frame, target, axes } => {
            frame_ok(*frame)?;
            finite3(target)?;
            no_axes(*axes, &name)?;
        }
        TaskKind::FrameOrientation { frame, target, axes } => {
            frame_ok(*frame)?;
            if !target.matrix().iter().all(|x| x.is_finite()) {
                return Err(IkError::NonFinite(format!("{}: target orientation", name())));
            }
            no_axes(*axes, &name)?;
        }
        TaskKind::RollingContact {
            frame,
            centre,
            rotation,
            radius,
            normal,
        } => {
            frame_ok(*frame)?;
            finite3(centre)?;
            if !rotation.matrix().iter().all(|x| x.is_finite()) {
                return Err(IkError::NonFinite(format!("{}: previous orientation", name())));
            }
            if !(radius.is_finite() && *radius >= 0.0) {
                return Err(IkError::Invalid(format!("{}: radius {radius} is not ≥ 0", name())));
            }
            let unit = (normal.norm() - 1.0).abs() <= 1e-6;
            if !unit {
                return Err(IkError::Invalid(format!(
                    "{}: the surface normal is not a unit vector",
                    name()
                )));
            }
        }
        TaskKind::Com { target, axes } => {
            finite3(target)?;
            no_axes(*axes, &name)?;
        }
        TaskKind::BasePosition { target, axes } => {
            if !model.is_floating() {
                return Err(IkError::Invalid(format!("{}: the model has a fixed base", name())));
            }
            finite3(target)?;
            no_axes(*axes, &name)?;
        }
        TaskKind::Posture { target } => {
            if target.is_empty() {
                return Err(IkError::Invalid(format!("{}: no joint", name())));
            }
            for &(j, v) in target {
                if j.0 >= model.joints.len() {
                    return Err(IkError::Invalid(format!("{}: joint id {} out of range", name(), j.0)));
                }
                if !v.is_finite() {
                    return Err(IkError::NonFinite(format!(
                        "{}: target of {}",
                        name(),
                        model.joint(j).name
                    )));
                }
            }
        }
    }
    Ok(())
}

fn no_axes(axes: crate::Axes, name: &dyn Fn() -> String) -> Result<(), IkError> {
    if axes.count() == 0 {
        Err(IkError::Invalid(format!("{}: no axis selected", name())))
    } else {
        Ok(())
    }
}
