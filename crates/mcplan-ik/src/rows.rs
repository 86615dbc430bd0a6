//! The rows of one IK iteration, linearised at the current configuration: each task's residual
//! `e` and Jacobian `J` (a step `Δv` changes the residual by about `−J Δv`), and the hard QP's
//! step bounds and inequality rows (CoM polygon, clearance) in step form `l ≤ C Δv ≤ u`.

use mcplan_geometry::{CollisionModel, distance_gradient_into, proximity};
use mcplan_model::math::{Vec3, log3};
use mcplan_model::{BodyId, Kinematics, Model};
use mcplan_qp::QpProblem;
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6xX};

use crate::{IkError, IkProblem, Priority, TaskKind, TaskResidual};

/// Stacked task rows `J` (m × nv) and residuals `e` (m), each row scaled by √weight.
#[derive(Clone, Debug)]
pub(crate) struct Rows {
    pub(crate) j: DMatrix<f64>,
    pub(crate) e: DVector<f64>,
}

impl Rows {
    pub(crate) fn new(m: usize, nv: usize) -> Self {
        Self {
            j: DMatrix::zeros(m, nv),
            e: DVector::zeros(m),
        }
    }
}

/// Jacobian scratch of the assembly (one frame's 6 × nv, one point's 3 × nv, one distance
/// gradient), kept in the workspace so that an iteration does not allocate.
#[derive(Clone, Debug)]
pub(crate) struct Scratch {
    pub(crate) jac6: Matrix6xX<f64>,
    pub(crate) jac3: Matrix3xX<f64>,
    pub(crate) grad_row: Vec<f64>,
}

impl Scratch {
    pub(crate) fn new(nv: usize) -> Self {
        Self {
            jac6: Matrix6xX::zeros(nv),
            jac3: Matrix3xX::zeros(nv),
            grad_row: vec![0.0; nv],
        }
    }
}

/// Writes the hard QP's step bounds: `±max_step` on every velocity coordinate, narrowed to the
/// distance to the joint limits (and never excluding `Δv = 0`, so the current point is feasible).
pub(crate) fn write_step_bounds(
    model: &Model,
    problem: &IkProblem,
    q: &DVector<f64>,
    max_step: f64,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
    p: &mut QpProblem,
) {
    let c = &problem.constraints;
    let (bq, bv) = (model.base_nq(), model.base_nv());
    let lb = p.lb.get_or_insert_with(|| DVector::zeros(model.nv()));
    let ub = p.ub.get_or_insert_with(|| DVector::zeros(model.nv()));
    for k in 0..model.nv() {
        let (mut lo, mut hi) = (-max_step, max_step);
        if c.joint_limits && k >= bv {
            let i = bq + (k - bv);
            lo = lo.max(lower[i] - q[i]).min(0.0);
            hi = hi.min(upper[i] - q[i]).max(0.0);
        }
        lb[k] = lo;
        ub[k] = hi;
    }
}

/// Fills the inequality rows of the hard QP (the soft level maps them into the null space):
/// the CoM polygon's half-planes, then one row per clearance pair (all-infinite when the pair
/// is farther apart than the activation distance). Returns whether any row is live.
pub(crate) fn assemble_constraint_rows(
    collisions: Option<&CollisionModel>,
    problem: &IkProblem,
    kin: &Kinematics<'_>,
    p: &mut QpProblem,
    scratch: &mut Scratch,
) -> Result<bool, IkError> {
    let model = kin.model();
    let c = &problem.constraints;
    let Scratch { jac3, grad_row, .. } = scratch;

    let mut row = 0;
    let mut live = false;
    if let Some(poly) = &c.com_polygon {
        kin.com_jacobian_into(jac3);
        let com = kin.com();
        for (n, d) in poly.normals.iter().zip(&poly.offsets) {
            // n · (c + J_c Δv) ≤ d
            for k in 0..model.nv() {
                p.c[(row, k)] = n.x * jac3[(0, k)] + n.y * jac3[(1, k)];
            }
            p.l[row] = f64::NEG_INFINITY;
            p.u[row] = d - (n.x * com.x + n.y * com.y);
            row += 1;
            live = true;
        }
    }
    if !c.clearance.is_empty() {
        let cm = collisions.ok_or(IkError::NoCollisionModel)?;
        for pair in &c.clearance {
            match proximity(cm, kin, pair.a, pair.b, c.clearance_activation.max(pair.margin))? {
                Some(prox) => {
                    // d + ∇d · Δv ≥ margin
                    distance_gradient_into(cm, kin, pair.a, pair.b, &prox, jac3, grad_row);
                    for (k, g) in grad_row.iter().enumerate() {
                        p.c[(row, k)] = *g;
                    }
                    p.l[row] = pair.margin - prox.distance;
                    p.u[row] = f64::INFINITY;
                    live = true;
                }
                None => {
                    p.c.row_mut(row).fill(0.0);
                    p.l[row] = f64::NEG_INFINITY;
                    p.u[row] = f64::INFINITY;
                }
            }
            row += 1;
        }
    }
    Ok(live)
}

/// Whether the current point, `Δv = 0`, meets every inequality row `l ≤ 0 ≤ u` to `tolerance`.
pub(crate) fn rows_met(p: &QpProblem, tolerance: f64) -> bool {
    (0..p.l.len()).all(|i| p.l[i] <= tolerance && p.u[i] >= -tolerance)
}

/// `(‖e‖² − ‖e − J Δv‖², ‖e − J Δv‖²)`: how much the linearised tasks predict `Δv` reduces
/// their squared residual, and the residual they predict after it.
pub(crate) fn linear_model_decrease(rows: &Rows, step: &DVector<f64>) -> (f64, f64) {
    let mut after = 0.0;
    for i in 0..rows.e.len() {
        let mut r = rows.e[i];
        for c in 0..step.len() {
            r -= rows.j[(i, c)] * step[c];
        }
        after += r * r;
    }
    (rows.e.norm_squared() - after, after)
}

/// A lower side `l ≤ 0` up to rounding: tiny positive values (Δv₁ a hair outside) become 0.
pub(crate) fn absorb_rounding_low(l: f64) -> f64 {
    if l > 0.0 && l < 1e-9 { 0.0 } else { l }
}

/// An upper side `u ≥ 0` up to rounding.
pub(crate) fn absorb_rounding_high(u: f64) -> f64 {
    if u < 0.0 && u > -1e-9 { 0.0 } else { u }
}

/// A QP of `nv` variables with room for `m_in` inequality rows and bounds.
pub(crate) fn sized_qp(nv: usize, m_in: usize) -> QpProblem {
    QpProblem::new(DMatrix::identity(nv, nv), DVector::zeros(nv))
        .with_inequalities(
            DMatrix::zeros(m_in, nv),
            DVector::from_element(m_in, f64::NEG_INFINITY),
            DVector::from_element(m_in, f64::INFINITY),
        )
        .with_bounds(DVector::zeros(nv), DVector::zeros(nv))
}

/// Writes every task's rows into `hard` / `soft` and its residual; returns whether all hard tasks
/// are within tolerance.
pub(crate) fn assemble_tasks(
    kin: &Kinematics<'_>,
    q: &DVector<f64>,
    problem: &IkProblem,
    hard: &mut Rows,
    soft: &mut Rows,
    scratch: &mut Scratch,
    residuals: &mut [TaskResidual],
) -> bool {
    let model = kin.model();
    let Scratch { jac6, jac3, .. } = scratch;
    let (mut rh, mut rs) = (0, 0);
    let mut hard_met = true;
    for (task, res) in problem.tasks.iter().zip(residuals.iter_mut()) {
        let (rows, r0, scale) = match task.priority {
            Priority::Hard => (&mut *hard, &mut rh, 1.0),
            Priority::Soft { weight } => (&mut *soft, &mut rs, weight.sqrt()),
        };
        *res = TaskResidual::default();
        let start = *r0;
        match &task.kind {
            TaskKind::FramePose { frame, target } => {
                let x = kin.world_from_frame(*frame);
                kin.frame_jacobian_into(*frame, jac6);
                let ep = target.translation.vector - x.translation.vector;
                // World-axes rotation error: exp(e_r) R = R* (the LWA angular velocity's frame).
                let er = log3(&(target.rotation * x.rotation.inverse()));
                for k in 0..3 {
                    rows.e[start + k] = scale * ep[k];
                    rows.e[start + 3 + k] = scale * er[k];
                }
                for k in 0..6 {
                    for c in 0..model.nv() {
                        rows.j[(start + k, c)] = scale * jac6[(k, c)];
                    }
                }
                *r0 += 6;
                res.position = Some(ep.norm());
                res.rotation = Some(er.norm());
            }
            TaskKind::FramePosition { frame, target, axes } => {
                let x = kin.world_from_frame(*frame).translation.vector;
                kin.point_jacobian_into(*frame, &Vec3::zeros(), jac3);
                write_axes(rows, r0, scale, *axes, &(target - x), jac3, res);
            }
            TaskKind::FrameOrientation { frame, target, axes } => {
                let x = kin.world_from_frame(*frame);
                kin.frame_jacobian_into(*frame, jac6);
                let er = log3(&(target * x.rotation.inverse()));
                let mut sq = 0.0;
                for a in axes.indices() {
                    rows.e[*r0] = scale * er[a];
                    for c in 0..model.nv() {
                        rows.j[(*r0, c)] = scale * jac6[(3 + a, c)];
                    }
                    sq += er[a] * er[a];
                    *r0 += 1;
                }
                res.rotation = Some(sq.sqrt());
            }
            TaskKind::RollingContact {
                frame,
                centre,
                rotation,
                radius,
                normal,
            } => {
                let x = kin.world_from_frame(*frame);
                kin.frame_jacobian_into(*frame, jac6);
                let turn = log3(&(x.rotation * rotation.inverse()));
                let target = centre + *radius * turn.cross(normal);
                let ep = target - x.translation.vector;
                // d(c − r θ×n) = J_v + r [n]× J_ω, with dθ ≈ ω (the steps are small turns).
                let (n, r) = (normal, *radius);
                for k in 0..3 {
                    rows.e[start + k] = scale * ep[k];
                }
                for c in 0..model.nv() {
                    let w = Vec3::new(jac6[(3, c)], jac6[(4, c)], jac6[(5, c)]);
                    let nw = n.cross(&w);
                    for k in 0..3 {
                        rows.j[(start + k, c)] = scale * (jac6[(k, c)] + r * nw[k]);
                    }
                }
                *r0 += 3;
                res.position = Some(ep.norm());
            }
            TaskKind::Com { target, axes } => {
                let x = kin.com();
                kin.com_jacobian_into(jac3);
                write_axes(rows, r0, scale, *axes, &(target - x), jac3, res);
            }
            TaskKind::BasePosition { target, axes } => {
                let x = kin.world_from_body(BodyId(0)).translation.vector;
                kin.body_point_jacobian_into(BodyId(0), &x, jac3);
                write_axes(rows, r0, scale, *axes, &(target - x), jac3, res);
            }
            TaskKind::Posture { target } => {
                let mut sq = 0.0;
                for (i, &(joint, value)) in target.iter().enumerate() {
                    let e = value - q[model.q_index(joint)];
                    sq += e * e;
                    rows.j.row_mut(start + i).fill(0.0);
                    rows.j[(start + i, model.v_index(joint))] = scale;
                    rows.e[start + i] = scale * e;
                }
                *r0 += target.len();
                res.joints = Some(sq.sqrt());
            }
        }
        if task.is_hard() {
            let tol = problem.tolerance;
            hard_met &= res.max() <= tol;
        }
    }
    hard_met
}

fn write_axes(
    rows: &mut Rows,
    r0: &mut usize,
    scale: f64,
    axes: crate::Axes,
    error: &Vec3,
    jac3: &Matrix3xX<f64>,
    res: &mut TaskResidual,
) {
    let mut sq = 0.0;
    for a in axes.indices() {
        rows.e[*r0] = scale * error[a];
        for c in 0..jac3.ncols() {
            rows.j[(*r0, c)] = scale * jac3[(a, c)];
        }
        sq += error[a] * error[a];
        *r0 += 1;
    }
    res.position = Some(sq.sqrt());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::IkProblemSpec;
    use crate::{Axes, ComPolygon, Task};
    use mcplan_model::configuration::integrate;
    use mcplan_model::testing::SplitMix64;
    use mcplan_model::{Data, forward_kinematics};
    use nalgebra::{Rotation3, Vector2};

    /// Residual and rows of every task of `problem` at `q` (hard then soft, as assembled).
    fn rows_at(model: &Model, problem: &IkProblem, q: &DVector<f64>) -> (Rows, Rows, Vec<TaskResidual>) {
        let (mut m_hard, mut m_soft) = (0, 0);
        for t in &problem.tasks {
            match t.priority {
                Priority::Hard => m_hard += t.kind.dimension(),
                Priority::Soft { .. } => m_soft += t.kind.dimension(),
            }
        }
        let (mut hard, mut soft) = (Rows::new(m_hard, model.nv()), Rows::new(m_soft, model.nv()));
        let mut residuals = vec![TaskResidual::default(); problem.tasks.len()];
        let mut data = Data::new(model);
        let kin = forward_kinematics(model, &mut data, q).unwrap();
        assemble_tasks(
            &kin,
            q,
            problem,
            &mut hard,
            &mut soft,
            &mut Scratch::new(model.nv()),
            &mut residuals,
        );
        (hard, soft, residuals)
    }

    /// Every task kind, hard and weighted soft, with targets a little off the placement at `q`
    /// (rotation errors small, where `d log3 ≈ −J_ω`).
    fn every_kind(robot: &mcplan_robot::Robot, q: &DVector<f64>) -> IkProblem {
        let model = &robot.model;
        let mut data = Data::new(model);
        let kin = forward_kinematics(model, &mut data, q).unwrap();
        let f = |n: &str| robot.frame_id(n).unwrap();
        let x = |n: &str| *kin.world_from_frame(f(n));
        let nudge = Rotation3::from_scaled_axis(Vec3::new(2e-4, -1e-4, 1.5e-4));
        let mut hand = x("LHand");
        hand.translation.vector += Vec3::new(0.02, -0.01, 0.03);
        hand.rotation = nudge * hand.rotation;
        let knee = x("LKnee");
        let waist = model.joint_id("WaistSag").unwrap();
        let hip = model.joint_id("RHipSag").unwrap();
        let tasks = vec![
            Task::hard(TaskKind::FramePose {
                frame: f("LHand"),
                target: hand,
            }),
            Task::soft(
                TaskKind::FramePosition {
                    frame: f("RHand"),
                    target: x("RHand").translation.vector + Vec3::new(-0.03, 0.0, 0.01),
                    axes: Axes([true, false, true]),
                },
                4.0,
            ),
            Task::hard(TaskKind::FrameOrientation {
                frame: f("RFoot"),
                target: nudge * x("RFoot").rotation,
                axes: Axes::XY,
            }),
            Task::soft(
                TaskKind::RollingContact {
                    frame: f("LKnee"),
                    centre: knee.translation.vector + Vec3::new(0.01, 0.0, 0.0),
                    rotation: knee.rotation,
                    radius: 0.03,
                    normal: Vec3::z(),
                },
                2.5,
            ),
            Task::hard(TaskKind::Com {
                target: kin.com() + Vec3::new(0.01, 0.02, -0.01),
                axes: Axes::XYZ,
            }),
            Task::soft(
                TaskKind::BasePosition {
                    target: Vec3::new(q[0] + 0.05, q[1], q[2] - 0.02),
                    axes: Axes::XY,
                },
                0.5,
            ),
            Task::soft(
                TaskKind::Posture {
                    target: vec![(waist, 0.3), (hip, -0.2)],
                },
                0.01,
            ),
        ];
        IkProblem {
            tasks,
            ..IkProblem::default()
        }
    }

    /// The rows' defining property: a small step `ε δ` changes the residual by `−ε J δ` to first
    /// order, for every task kind and weight, checked against forward kinematics.
    #[test]
    fn task_rows_are_the_residuals_derivative() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let model = &robot.model;
        let mut rng = SplitMix64::new(21);
        for case in 0..8 {
            let q = mcplan_model::testing::random_configuration(model, &mut rng);
            let problem = every_kind(&robot, &q);
            let (hard, soft, _) = rows_at(model, &problem, &q);
            let delta = DVector::from_fn(model.nv(), |_, _| rng.range(-1.0, 1.0));
            let eps = 1e-6;
            let (hard2, soft2, _) = rows_at(model, &problem, &integrate(model, &q, &(&delta * eps)).unwrap());
            for (name, a, b) in [("hard", &hard, &hard2), ("soft", &soft, &soft2)] {
                let fd = (&a.e - &b.e) / eps;
                let lin = &a.j * &delta;
                for i in 0..fd.len() {
                    let err = (fd[i] - lin[i]).abs();
                    assert!(
                        err <= 2e-3 * lin[i].abs().max(0.05),
                        "case {case}, {name} row {i}: finite difference {} vs J δ {}",
                        fd[i],
                        lin[i]
                    );
                }
            }
        }
    }

    /// The residuals reported are the task errors (unweighted), and the rows carry √weight.
    #[test]
    fn residuals_are_unweighted_and_rows_weighted() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let model = &robot.model;
        let q = mcplan_model::testing::random_configuration(model, &mut SplitMix64::new(4));
        let problem = every_kind(&robot, &q);
        let (hard, soft, residuals) = rows_at(model, &problem, &q);
        // The hand's pose: 2, 1, 3 cm off; the right hand 3 and 1 cm off on x and z (weight 4).
        let expected = Vec3::new(0.02, -0.01, 0.03).norm();
        assert!((residuals[0].position.unwrap() - expected).abs() < 1e-12);
        assert!((hard.e.rows(0, 3).norm() - expected).abs() < 1e-12);
        assert!((residuals[1].position.unwrap() - 0.1f64.hypot(0.3) / 10.0).abs() < 1e-12);
        assert!((soft.e.rows(0, 2).norm() - 2.0 * 0.1f64.hypot(0.3) / 10.0).abs() < 1e-12);
        // Posture: the joint error, its rows the unit vectors scaled by √0.01.
        let posture_rows = soft.j.rows(soft.j.nrows() - 2, 2);
        assert!((posture_rows.row_sum().sum() - 2.0 * 0.1).abs() < 1e-12);
    }

    /// The CoM polygon's rows `n · (c + J_c Δv) ≤ d` and the clearance rows `d + ∇d · Δv ≥
    /// margin`: their linear parts are the derivative of the CoM's and the distance's margins.
    #[test]
    fn constraint_rows_linearise_the_polygon_and_the_distance() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let model = &robot.model;
        let spec = IkProblemSpec::from_json(include_str!("../../../examples/ik/kneel_box.json")).unwrap();
        let r = spec.resolve(&robot).unwrap();
        let mut problem = r.problem.clone();
        problem.constraints.clearance_activation = 10.0; // every pair live
        let polygon = ComPolygon::from_ccw_vertices(
            &[
                Vector2::new(0.3, -0.1),
                Vector2::new(0.6, -0.1),
                Vector2::new(0.6, 0.1),
                Vector2::new(0.3, 0.1),
            ],
            0.0,
        )
        .unwrap();
        problem.constraints.com_polygon = Some(polygon.clone());
        let cm = r.collisions.as_ref().unwrap();
        let m_in = polygon.normals.len() + problem.constraints.clearance.len();
        let assemble = |q: &DVector<f64>| {
            let mut p = sized_qp(model.nv(), m_in);
            let mut data = Data::new(model);
            let kin = forward_kinematics(model, &mut data, q).unwrap();
            let live =
                assemble_constraint_rows(Some(cm), &problem, &kin, &mut p, &mut Scratch::new(model.nv())).unwrap();
            assert!(live);
            p
        };
        // A generic posture over the box (the kneel's seed holds the soles parallel to the box
        // top, where the distance has no derivative).
        let mut rng = SplitMix64::new(9);
        let mut q = mcplan_model::testing::random_configuration(model, &mut rng);
        q[0] = 0.45;
        q[2] = 0.6;
        let p = assemble(&q);
        let delta = DVector::from_fn(model.nv(), |_, _| rng.range(-1.0, 1.0));
        // Central differences: the distances are exact to rounding, not to 1e-12.
        let eps = 1e-5;
        let ahead = assemble(&integrate(model, &q, &(&delta * eps)).unwrap());
        let behind = assemble(&integrate(model, &q, &(&delta * -eps)).unwrap());
        let lin = &p.c * &delta;
        for i in 0..polygon.normals.len() {
            // u = d − n·c: it falls by n·Δc.
            let fd = (behind.u[i] - ahead.u[i]) / (2.0 * eps);
            assert!(
                (fd - lin[i]).abs() <= 1e-4 * lin[i].abs().max(0.01),
                "polygon row {i}: {fd} vs {}",
                lin[i]
            );
            assert!(p.l[i] == f64::NEG_INFINITY);
        }
        for i in polygon.normals.len()..m_in {
            // l = margin − d: it falls by Δd.
            let fd = (behind.l[i] - ahead.l[i]) / (2.0 * eps);
            assert!(
                (fd - lin[i]).abs() <= 1e-4 * lin[i].abs().max(0.01),
                "clearance row {i}: {fd} vs {}",
                lin[i]
            );
            assert!(p.u[i] == f64::INFINITY);
        }
        // Far pairs are switched off entirely.
        problem.constraints.clearance_activation = 0.0;
        problem.constraints.com_polygon = None;
        let mut p = sized_qp(model.nv(), problem.constraints.clearance.len());
        let mut data = Data::new(model);
        let kin = forward_kinematics(model, &mut data, &q).unwrap();
        let live = assemble_constraint_rows(Some(cm), &problem, &kin, &mut p, &mut Scratch::new(model.nv())).unwrap();
        assert!(!live && rows_met(&p, 0.0));
    }

    /// Step bounds hold `Δv = 0`, cap every coordinate at the radius, and keep `q + Δv` inside
    /// the joint limits.
    #[test]
    fn step_bounds_keep_the_joints_inside_their_limits() {
        let robot = mcplan_robot::builtin("coman").unwrap();
        let model = &robot.model;
        let (lower, upper) = (
            mcplan_model::configuration::lower_limits(model),
            mcplan_model::configuration::upper_limits(model),
        );
        let mut rng = SplitMix64::new(2);
        let problem = IkProblem::default();
        for _ in 0..20 {
            let mut q = mcplan_model::testing::random_configuration(model, &mut rng);
            // Some joints at or a little past a limit (a seed the solver has not clamped).
            for k in model.base_nq()..model.nq() {
                if rng.uniform() < 0.3 {
                    q[k] = if rng.uniform() < 0.5 { lower[k] } else { upper[k] + 1e-3 };
                }
            }
            let radius = rng.range(1e-3, 0.5);
            let mut p = sized_qp(model.nv(), 0);
            write_step_bounds(model, &problem, &q, radius, &lower, &upper, &mut p);
            for k in 0..model.nv() {
                let (lo, hi) = (p.lower_bound(k), p.upper_bound(k));
                assert!(lo <= 0.0 && hi >= 0.0 && lo >= -radius && hi <= radius);
                if k >= model.base_nv() {
                    let i = model.base_nq() + k - model.base_nv();
                    if q[i] >= lower[i] && q[i] <= upper[i] {
                        assert!(q[i] + lo >= lower[i] - 1e-15 && q[i] + hi <= upper[i] + 1e-15);
                    }
                }
            }
        }
    }
}
