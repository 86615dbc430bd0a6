//! Shared helpers of the IK integration tests: the COMAN-23 robot, forward kinematics read
//! back independently of the solver, seeds and residual checks.
#![allow(dead_code, missing_docs)]

use std::sync::OnceLock;

use mcplan_ik::spec::{IkProblemSpec, ResolvedProblem};
use mcplan_ik::{IkProblem, IkResult, Task, TaskKind};
use mcplan_model::configuration::{lower_limits, upper_limits};
use mcplan_model::math::{Iso3, Vec3, log3};
use mcplan_model::testing::SplitMix64;
use mcplan_model::{Data, FrameId, Model, forward_kinematics};
use mcplan_robot::Robot;
use nalgebra::{DVector, Vector2};

/// COMAN-23, loaded once per test binary.
pub fn coman() -> &'static Robot {
    static ROBOT: OnceLock<Robot> = OnceLock::new();
    ROBOT.get_or_init(|| mcplan_robot::builtin("coman").expect("built-in coman loads"))
}

/// The frame of a contact point or link, by name.
pub fn frame(robot: &Robot, name: &str) -> FrameId {
    robot.frame_id(name).unwrap_or_else(|| panic!("frame {name}"))
}

/// World placement of `frame` at `q`, by forward kinematics.
pub fn placement(model: &Model, q: &DVector<f64>, frame: FrameId) -> Iso3 {
    let mut data = Data::new(model);
    *forward_kinematics(model, &mut data, q).unwrap().world_from_frame(frame)
}

/// World position of `frame`'s origin at `q`.
pub fn position(model: &Model, q: &DVector<f64>, frame: FrameId) -> Vec3 {
    placement(model, q, frame).translation.vector
}

/// Whole-body centre of mass at `q`.
pub fn com(model: &Model, q: &DVector<f64>) -> Vec3 {
    let mut data = Data::new(model);
    forward_kinematics(model, &mut data, q).unwrap().com()
}

/// `(position error, rotation angle)` between `x` and `target`.
pub fn pose_error(x: &Iso3, target: &Iso3) -> (f64, f64) {
    let p = (target.translation.vector - x.translation.vector).norm();
    let r = log3(&(target.rotation * x.rotation.inverse())).norm();
    (p, r)
}

/// The residual of `task` at `q`, recomputed from forward kinematics (the largest part: position
/// norm, rotation angle or joint-error norm), independent of the solver's own bookkeeping.
pub fn task_error(model: &Model, q: &DVector<f64>, task: &Task) -> f64 {
    let masked = |err: Vec3, axes: mcplan_ik::Axes| axes.indices().map(|k| err[k] * err[k]).sum::<f64>().sqrt();
    match &task.kind {
        TaskKind::FramePose { frame, target } => {
            let (p, r) = pose_error(&placement(model, q, *frame), target);
            p.max(r)
        }
        TaskKind::FramePosition { frame, target, axes } => masked(target - position(model, q, *frame), *axes),
        TaskKind::FrameOrientation { frame, target, axes } => {
            masked(log3(&(target * placement(model, q, *frame).rotation.inverse())), *axes)
        }
        TaskKind::RollingContact {
            frame,
            centre,
            rotation,
            radius,
            normal,
        } => {
            let x = placement(model, q, *frame);
            let turn = log3(&(x.rotation * rotation.inverse()));
            (centre + *radius * turn.cross(normal) - x.translation.vector).norm()
        }
        TaskKind::Com { target, axes } => masked(target - com(model, q), *axes),
        TaskKind::BasePosition { target, axes } => masked(target - Vec3::new(q[0], q[1], q[2]), *axes),
        TaskKind::Posture { target } => target
            .iter()
            .map(|&(j, v)| (v - q[model.q_index(j)]).powi(2))
            .sum::<f64>()
            .sqrt(),
    }
}

/// Asserts every hard task of `problem` is within `tol` at `result.q`, both by the solver's
/// residuals and by forward kinematics recomputed here.
pub fn assert_hard_met(model: &Model, problem: &IkProblem, result: &IkResult, tol: f64, what: &str) {
    assert_eq!(
        result.residuals.len(),
        problem.tasks.len(),
        "{what}: one residual per task"
    );
    for (i, (task, r)) in problem.tasks.iter().zip(&result.residuals).enumerate() {
        if !task.is_hard() {
            assert_eq!(r.met, None, "{what}: soft task {i} has no `met`");
            continue;
        }
        assert_eq!(
            r.met,
            Some(true),
            "{what}: hard task {i} ({}) not met: {r:?}",
            task.kind.kind_name()
        );
        assert!(r.max() <= tol, "{what}: task {i} reported residual {r:?}");
        let e = task_error(model, &result.q, task);
        assert!(
            e <= tol,
            "{what}: task {i} ({}) recomputed residual {e:e}",
            task.kind.kind_name()
        );
    }
}

/// `q` with every joint moved by up to `±joint_amplitude` and the base position by up to
/// `±base_amplitude` on each axis (uniformly), joints clamped into their limits.
pub fn perturb(
    model: &Model,
    q: &DVector<f64>,
    rng: &mut SplitMix64,
    joint_amplitude: f64,
    base_amplitude: f64,
) -> DVector<f64> {
    let mut out = q.clone();
    if model.is_floating() {
        for k in 0..3 {
            out[k] += rng.range(-base_amplitude, base_amplitude);
        }
    }
    let (lo, hi) = (lower_limits(model), upper_limits(model));
    for k in model.base_nq()..model.nq() {
        out[k] = (out[k] + rng.range(-joint_amplitude, joint_amplitude)).clamp(lo[k], hi[k]);
    }
    out
}

/// Hard 6-D pose tasks holding both soles where they are at `q`.
pub fn feet_at(robot: &Robot, q: &DVector<f64>) -> Vec<Task> {
    ["LFoot", "RFoot"]
        .iter()
        .map(|name| {
            let f = frame(robot, name);
            Task::hard(TaskKind::FramePose {
                frame: f,
                target: placement(&robot.model, q, f),
            })
        })
        .collect()
}

/// The corners of both sole contact polygons at `q`, projected on the ground plane.
pub fn sole_corners(robot: &Robot, q: &DVector<f64>) -> Vec<Vector2<f64>> {
    let mut out = Vec::new();
    for name in ["LFoot", "RFoot"] {
        let c = robot.contact(robot.contact_id(name).unwrap());
        let x = placement(&robot.model, q, c.frame);
        for v in &c.vertices {
            let w = x * nalgebra::Point3::from(*v);
            out.push(Vector2::new(w.x, w.y));
        }
    }
    out
}

/// Counter-clockwise corners of the axis-aligned rectangle bounding `points`.
pub fn bounding_rectangle(points: &[Vector2<f64>]) -> [Vector2<f64>; 4] {
    let (mut lo, mut hi) = (Vector2::repeat(f64::INFINITY), Vector2::repeat(f64::NEG_INFINITY));
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    [
        Vector2::new(lo.x, lo.y),
        Vector2::new(hi.x, lo.y),
        Vector2::new(hi.x, hi.y),
        Vector2::new(lo.x, hi.y),
    ]
}

/// The example problem `examples/ik/<name>.json`, parsed and resolved against COMAN.
pub fn example(name: &str) -> ResolvedProblem {
    let path = format!("{}/../../examples/ik/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let spec = IkProblemSpec::from_json(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    spec.resolve(coman()).unwrap_or_else(|e| panic!("{path}: {e}"))
}
