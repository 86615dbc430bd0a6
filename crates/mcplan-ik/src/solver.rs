//! Iterative differential IK: each iteration solves for a velocity step `Δv` (q ← q ⊕ Δv) in two
//! QPs, the hard level then the soft level (a two-level stack of tasks, as OpenSoT on COMAN).
//!
//! Hard level:  min ½‖J_h Δv − e_h‖² + ½λ‖Δv‖²   s.t. step bounds, CoM polygon, clearance
//! Soft level:  min ½Σ wᵢ‖Jᵢ Δv − eᵢ‖² + ½λ_s‖Δv‖²  s.t. J_h Δv = J_h Δv₁, the same inequalities
//!
//! The hard level is a damped least-squares problem, not a set of linearised equalities, so a
//! rank-deficient hard set (two points of one rigid forearm: 6 rows of rank 5) or conflicting
//! hard tasks still give a bounded step towards the closest reachable configuration. The soft
//! level's equality `J_h Δv = J_h Δv₁` is consistent by construction (its right side is in the
//! range of `J_h`), so it keeps the hard level's progress whatever the rank.

use std::ops::ControlFlow;

use mcplan_geometry::CollisionModel;
use mcplan_model::configuration::{integrate_into, lower_limits, set_base_pose, upper_limits};
use mcplan_model::{Data, Model, forward_kinematics};
use mcplan_qp::{ActiveSet, FallbackSolver, QpBackend, QpProblem, QpSolution, QpSolver, QpStatus};
use nalgebra::{DMatrix, DVector};

use crate::bounded::BoundedLeastSquares;
use crate::nullspace::NullSpace;
use crate::rows::{
    Rows, Scratch, absorb_rounding_high, absorb_rounding_low, assemble_constraint_rows, assemble_tasks,
    linear_model_decrease, rows_met, sized_qp, write_step_bounds,
};
use crate::stopping::{Progress, SoftProgress, verdict};
use crate::trust_region::{HardStepBound, SoftTrustRegion};
use crate::validate::validate;
use crate::{IkError, IkProblem, IkResult, IkSettings, IkStatus, IterationRecord, Priority, TaskResidual};

/// What the rows say about the current configuration (the first step of an iteration).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Evaluation {
    /// Every hard task within tolerance.
    hard_met: bool,
    /// ‖e_hard‖.
    hard_error: f64,
    /// ‖e_soft‖² (weighted).
    soft_cost: f64,
    /// Some inequality row (CoM polygon, clearance) is live.
    rows_live: bool,
}

impl Evaluation {
    /// The exact-penalty merit `‖e_soft‖² + W‖e_hard‖` that judges the soft step.
    fn merit(&self, hard_penalty: f64) -> f64 {
        self.soft_cost + hard_penalty * self.hard_error
    }
}

/// The reusable workspace of the IK (Pinocchio's Data to the [`Model`]): kinematics, Jacobian
/// scratch, the two QPs and their warm starts. Re-solving problems of the same shape allocates
/// only for the result.
#[derive(Clone, Debug)]
pub struct IkSolver {
    /// Numerical settings.
    pub settings: IkSettings,
    qp: FallbackSolver,
    data: Data,
    scratch: Scratch,
    hard: Rows,
    soft: Rows,
    hard_qp: QpProblem,
    sol: QpSolution,
    warm_hard: ActiveSet,
    warm_soft: ActiveSet,
    step: DVector<f64>,
    q_next: DVector<f64>,
    hard_step: DVector<f64>,
    bounded: BoundedLeastSquares,
    soft_needed_qp: bool,
    null_space: NullSpace,
    reduced_qp: QpProblem,
    lower: DVector<f64>,
    upper: DVector<f64>,
}

impl IkSolver {
    /// A solver for `model` with default settings and the active-set QP (clarabel as fallback).
    pub fn new(model: &Model) -> Self {
        let nv = model.nv();
        Self {
            settings: IkSettings::default(),
            qp: FallbackSolver::new(QpBackend::ActiveSet),
            data: Data::new(model),
            scratch: Scratch::new(nv),
            hard: Rows::new(0, nv),
            soft: Rows::new(0, nv),
            hard_qp: sized_qp(nv, 0),
            sol: QpSolution::default(),
            warm_hard: ActiveSet::default(),
            warm_soft: ActiveSet::default(),
            step: DVector::zeros(nv),
            q_next: DVector::zeros(model.nq()),
            hard_step: DVector::zeros(nv),
            bounded: BoundedLeastSquares::default(),
            soft_needed_qp: false,
            null_space: NullSpace::default(),
            reduced_qp: sized_qp(0, 0),
            lower: lower_limits(model),
            upper: upper_limits(model),
        }
    }

    /// Chooses the QP backend (the active set by default; clarabel for comparison).
    pub fn with_backend(mut self, backend: QpBackend) -> Self {
        self.qp.primary = backend;
        self
    }

    /// Solves `problem` from `seed` (length `model.nq()`). `collisions` is needed only when the
    /// problem has clearance constraints.
    ///
    /// Returns `Err` only for a malformed problem; unreachable or conflicting targets end with
    /// [`IkStatus::Closest`], constraints that admit no step with [`IkStatus::Infeasible`].
    ///
    /// With [`IkSettings::demote_unmet_hard`] (the default), hard tasks that cannot all be met
    /// degrade to soft: the unmet hard task with the largest residual becomes soft (weight 1) and
    /// the problem is re-solved from the closest point, until the remaining hard tasks are met.
    /// An unreachable hand target then leaves the feet where they are, instead of sharing the
    /// error with them; `IkResult::demoted` lists the tasks that were demoted.
    pub fn solve(
        &mut self,
        model: &Model,
        collisions: Option<&CollisionModel>,
        problem: &IkProblem,
        seed: &DVector<f64>,
    ) -> Result<IkResult, IkError> {
        validate(model, collisions, problem, seed)?;
        let mut result = self.solve_once(model, collisions, problem, seed)?;
        if !self.settings.demote_unmet_hard || result.status != IkStatus::Closest {
            return Ok(result);
        }
        let mut relaxed = problem.clone();
        let mut demoted = Vec::new();
        let mut iterations = result.iterations;
        while result.status == IkStatus::Closest {
            let worst = result
                .residuals
                .iter()
                .enumerate()
                .filter(|(i, r)| relaxed.tasks[*i].is_hard() && r.met == Some(false))
                .max_by(|a, b| a.1.max().total_cmp(&b.1.max()))
                .map(|(i, _)| i);
            let remaining_hard = relaxed.tasks.iter().filter(|t| t.is_hard()).count();
            let Some(i) = worst else { break };
            if remaining_hard <= 1 {
                break;
            }
            relaxed.tasks[i].priority = Priority::Soft { weight: 1.0 };
            demoted.push(i);
            let q = result.q.clone();
            result = self.solve_once(model, collisions, &relaxed, &q)?;
            iterations += result.iterations;
        }
        for &i in &demoted {
            let r = &mut result.residuals[i];
            r.met = Some(r.max() <= problem.tolerance);
        }
        if !demoted.is_empty() && result.status == IkStatus::Converged {
            // The demoted tasks are unmet: the answer is the closest, not a solution.
            result.status = IkStatus::Closest;
        }
        result.iterations = iterations;
        result.demoted = demoted;
        Ok(result)
    }

    /// One solve of `problem` as given (validated by the caller): from the seed, iterate
    /// evaluate → stopping test → hard step → soft step → integrate.
    fn solve_once(
        &mut self,
        model: &Model,
        collisions: Option<&CollisionModel>,
        problem: &IkProblem,
        seed: &DVector<f64>,
    ) -> Result<IkResult, IkError> {
        self.prepare(model, problem);
        let tol = problem.tolerance;
        let settings = self.settings;
        let mut q = self.start_configuration(model, problem, seed);
        let has_hard = !self.hard.e.is_empty();
        let has_soft = !self.soft.e.is_empty();
        let mut residuals = vec![TaskResidual::default(); problem.tasks.len()];
        let mut soft_region = SoftTrustRegion::new(settings.soft_damping_initial, settings.soft_damping_floor);
        let mut hard_bound = HardStepBound::new(problem.constraints.max_step, settings.step_tolerance);
        let mut soft_progress = SoftProgress::default();
        let mut last_step = f64::INFINITY;
        let mut iterations = 0;
        let mut trace = Vec::new();
        let status = loop {
            let eval = self.evaluate(model, collisions, problem, &q, &mut residuals)?;
            hard_bound.update(eval.hard_error, last_step, tol);
            write_step_bounds(
                model,
                problem,
                &q,
                hard_bound.radius,
                &self.lower,
                &self.upper,
                &mut self.hard_qp,
            );
            // The rows are in step form, l ≤ C Δv ≤ u: the current point meets them when
            // l ≤ 0 ≤ u. Convergence needs this too (a seed can start outside its CoM polygon).
            let constraints_met = rows_met(&self.hard_qp, settings.constraint_tolerance.max(tol));
            let soft_settled = soft_progress.settled(eval.soft_cost, settings.soft_tolerance, tol);
            let merit = eval.merit(settings.hard_penalty);
            soft_region.judge(merit);
            if settings.record_trace {
                trace.push(IterationRecord {
                    hard_error: eval.hard_error,
                    soft_error: eval.soft_cost.sqrt(),
                    soft_damping: soft_region.mu,
                    step: 0.0,
                });
            }
            let progress = Progress {
                hard_met: eval.hard_met,
                constraints_met,
                has_soft,
                soft_settled,
                last_step,
                iterations,
            };
            if let Some(status) = verdict(&progress, problem.max_iterations, settings.step_tolerance) {
                break status;
            }
            if let ControlFlow::Break(status) = self.hard_step(has_hard, eval.rows_live)? {
                break status;
            }
            if has_soft {
                if let ControlFlow::Break(status) = self.soft_step(has_hard, eval.rows_live, soft_region.mu)? {
                    break status;
                }
                soft_region.expect(merit, self.predicted_decrease());
            }
            last_step = self.integrate(model, problem, &mut q)?;
            if let Some(r) = trace.last_mut() {
                r.step = last_step;
            }
            iterations += 1;
        };
        for (r, t) in residuals.iter_mut().zip(&problem.tasks) {
            r.met = t.is_hard().then(|| r.max() <= tol);
        }
        Ok(IkResult {
            status,
            iterations,
            q,
            residuals,
            trace,
            demoted: Vec::new(),
        })
    }

    /// The seed with its base quaternion normalised (every later q comes from integrate, which
    /// keeps it unit) and, with joint limits on, its joints clamped into them.
    fn start_configuration(&self, model: &Model, problem: &IkProblem, seed: &DVector<f64>) -> DVector<f64> {
        let mut q = seed.clone();
        if model.is_floating() {
            let pose = mcplan_model::configuration::base_pose(model, &q);
            set_base_pose(model, &mut q, &pose);
        }
        if problem.constraints.joint_limits {
            let bq = model.base_nq();
            for k in bq..model.nq() {
                q[k] = q[k].clamp(self.lower[k], self.upper[k]);
            }
        }
        q
    }

    /// Forward kinematics at `q`, every task's rows and residual, and the hard QP's inequality
    /// rows. Errs on a non-finite residual.
    fn evaluate(
        &mut self,
        model: &Model,
        collisions: Option<&CollisionModel>,
        problem: &IkProblem,
        q: &DVector<f64>,
        residuals: &mut [TaskResidual],
    ) -> Result<Evaluation, IkError> {
        let kin = forward_kinematics(model, &mut self.data, q)?;
        let hard_met = assemble_tasks(
            &kin,
            q,
            problem,
            &mut self.hard,
            &mut self.soft,
            &mut self.scratch,
            residuals,
        );
        let hard_error = self.hard.e.norm();
        let soft_cost = self.soft.e.norm_squared();
        if !(soft_cost + self.settings.hard_penalty * hard_error).is_finite() {
            return Err(IkError::NonFinite(
                "a task residual (a target too far from the robot for double precision?)".into(),
            ));
        }
        let rows_live = assemble_constraint_rows(collisions, problem, &kin, &mut self.hard_qp, &mut self.scratch)?;
        Ok(Evaluation {
            hard_met,
            hard_error,
            soft_cost,
            rows_live,
        })
    }

    /// The hard level into `hard_step` and `step`: damped least squares within the bounds and
    /// rows, `λ = damping + damping_per_error · ‖e_hard‖²` (zero without hard tasks). Breaks with
    /// the status to end on when it has no solution.
    fn hard_step(&mut self, has_hard: bool, rows_live: bool) -> Result<ControlFlow<IkStatus>, IkError> {
        if has_hard {
            let lambda = self.settings.damping + self.settings.damping_per_error * self.hard.e.norm_squared();
            match self.solve_hard(lambda)? {
                QpStatus::Optimal => {}
                QpStatus::Infeasible if rows_live => return Ok(ControlFlow::Break(IkStatus::Infeasible)),
                _ => return Ok(ControlFlow::Break(IkStatus::Closest)),
            }
        } else {
            self.hard_step.fill(0.0);
        }
        self.step.copy_from(&self.hard_step);
        Ok(ControlFlow::Continue(()))
    }

    /// The soft level into `step`, in the null space of the hard Jacobian so the hard progress
    /// is kept, damped by the trust region's `mu`. A failed soft level keeps the hard step (or
    /// breaks when there is none).
    fn soft_step(&mut self, has_hard: bool, rows_live: bool, mu: f64) -> Result<ControlFlow<IkStatus>, IkError> {
        match self.solve_soft(has_hard, mu)? {
            QpStatus::Optimal => {}
            QpStatus::Infeasible if !has_hard && rows_live => return Ok(ControlFlow::Break(IkStatus::Infeasible)),
            _ if has_hard => {}
            _ => return Ok(ControlFlow::Break(IkStatus::Closest)),
        }
        Ok(ControlFlow::Continue(()))
    }

    /// The decrease of the merit `‖e_soft‖² + W‖e_hard‖` that the linearised tasks predict for
    /// `step` (the trust region compares it with the actual one).
    fn predicted_decrease(&self) -> f64 {
        let (soft_drop, _) = linear_model_decrease(&self.soft, &self.step);
        let (_, hard_after) = linear_model_decrease(&self.hard, &self.step);
        soft_drop + self.settings.hard_penalty * (self.hard.e.norm() - hard_after.sqrt())
    }

    /// `q ← q ⊕ step`, kept inside the joint limits; returns ‖step‖∞. Errs on a non-finite step.
    fn integrate(&mut self, model: &Model, problem: &IkProblem, q: &mut DVector<f64>) -> Result<f64, IkError> {
        integrate_into(model, q, &self.step, &mut self.q_next);
        if problem.constraints.joint_limits {
            // The bounds keep the step inside the limits; this only removes rounding.
            for k in model.base_nq()..model.nq() {
                self.q_next[k] = self.q_next[k].clamp(self.lower[k], self.upper[k]);
            }
        }
        std::mem::swap(q, &mut self.q_next);
        if !self.step.iter().all(|v| v.is_finite()) {
            return Err(IkError::NonFinite("the IK step (numerical breakdown)".into()));
        }
        Ok(self.step.amax())
    }

    /// The hard step into `hard_step`: `min ½‖J Δv − e‖² + ½λ‖Δv‖²` within the bounds and rows
    /// of `hard_qp`. Without live inequality rows (the usual case) a primal active set on the
    /// bounds does it with m × m solves (m the hard rows, 18 for two feet and two hands against
    /// 29 variables); the QP is the fallback and the path for CoM and clearance rows.
    fn solve_hard(&mut self, lambda: f64) -> Result<QpStatus, IkError> {
        let live_rows =
            (0..self.hard_qp.c.nrows()).any(|i| self.hard_qp.l[i].is_finite() || self.hard_qp.u[i].is_finite());
        if !live_rows
            && self
                .bounded
                .solve(&self.hard.j, &self.hard.e, lambda, &self.hard_qp, &mut self.hard_step)
        {
            return Ok(QpStatus::Optimal);
        }
        let (j, e) = (&self.hard.j, &self.hard.e);
        let p = &mut self.hard_qp;
        p.h.gemm_tr(1.0, j, j, 0.0);
        for k in 0..p.h.nrows() {
            p.h[(k, k)] += lambda;
        }
        p.g.gemv_tr(-1.0, j, e, 0.0);
        self.qp.solve_into(p, Some(&self.warm_hard), &mut self.sol)?;
        if self.sol.status == QpStatus::Optimal {
            self.warm_hard.clone_from(&self.sol.active_set);
            self.hard_step.copy_from(&self.sol.x);
        }
        Ok(self.sol.status)
    }

    /// The soft step into `step`: `Δv = Δv₁ + Z z` with `Z` an orthonormal basis of the null
    /// space of the hard Jacobian (rank-revealing, so rank-deficient hard sets are exact), and
    /// `z` minimising the weighted soft residuals plus `½λ_s‖Δv‖²` within the bounds, the rows
    /// and the trust radius around `Δv₁`. A reduced QP in `n − rank` variables.
    fn solve_soft(&mut self, has_hard: bool, mu: f64) -> Result<QpStatus, IkError> {
        let nv = self.step.len();
        if has_hard {
            self.null_space.compute(&self.hard.j, 1e-9);
        } else if self.null_space.basis.shape() != (nv, nv) {
            self.null_space.basis = DMatrix::identity(nv, nv);
        }
        let z = &self.null_space.basis;
        let k = z.ncols();
        if k == 0 {
            return Ok(QpStatus::Optimal);
        }
        let (js, es) = (&self.soft.j, &self.soft.e);
        let lambda = self.settings.soft_damping;
        let hard = &self.hard_qp;
        let m_in = hard.c.nrows();
        let p = &mut self.reduced_qp;
        if p.h.nrows() != k || p.c.nrows() != nv + m_in {
            *p = sized_qp(k, nv + m_in);
            p.lb = None;
            p.ub = None;
            self.warm_soft.constraints.clear();
        }
        // h = (J_s Z)ᵀ (J_s Z) + λ I;  g = (J_s Z)ᵀ (J_s Δv₁ − e_s) + λ Zᵀ Δv₁.
        let jsz = js * z;
        p.h.gemm_tr(1.0, &jsz, &jsz, 0.0);
        // μ is relative to the mean curvature of the soft cost, so it is free of units and weights.
        let scale = (0..k).map(|i| p.h[(i, i)]).sum::<f64>() / k as f64;
        for i in 0..k {
            // ½μ‖Z z‖² = ½μ‖z‖²: the LM term acts on the diagonal only.
            p.h[(i, i)] += lambda + mu * scale;
        }
        let mut r = es.clone();
        r.gemv(1.0, js, &self.hard_step, -1.0);
        p.g.gemv_tr(1.0, &jsz, &r, 0.0);
        p.g.gemv_tr(lambda, z, &self.hard_step, 1.0);
        // Rows: the step bounds, then C.
        let (lb, ub) = (hard.lb.as_ref(), hard.ub.as_ref());
        for i in 0..nv {
            for c in 0..k {
                p.c[(i, c)] = z[(i, c)];
            }
            let x1 = self.hard_step[i];
            let lo = lb.map_or(f64::NEG_INFINITY, |v| v[i]);
            let hi = ub.map_or(f64::INFINITY, |v| v[i]);
            // Δv₁ satisfies them; the clamps only absorb rounding.
            p.l[i] = absorb_rounding_low(lo - x1);
            p.u[i] = absorb_rounding_high(hi - x1);
        }
        if m_in > 0 {
            let cz = &hard.c * z;
            let c1 = &hard.c * &self.hard_step;
            for i in 0..m_in {
                for c in 0..k {
                    p.c[(nv + i, c)] = cz[(i, c)];
                }
                // Without hard tasks Δv₁ = 0 may violate a row (a seed outside its polygon):
                // only rounding is absorbed, a real violation stays for the QP to fix.
                p.l[nv + i] = absorb_rounding_low(hard.l[i] - c1[i]);
                p.u[nv + i] = absorb_rounding_high(hard.u[i] - c1[i]);
            }
        }
        // Unconstrained minimiser first, unless the last soft step needed the QP (then it
        // probably will again: joints resting on their limits).
        let mut solved = false;
        if !self.soft_needed_qp
            && let Some(chol) = p.h.clone().cholesky()
        {
            let zs = -chol.solve(&p.g);
            let rows = &p.c * &zs;
            if (0..rows.len()).all(|i| rows[i] >= p.l[i] - 1e-12 && rows[i] <= p.u[i] + 1e-12) {
                self.sol.x = zs;
                self.sol.status = QpStatus::Optimal;
                solved = true;
            }
        }
        self.soft_needed_qp = !solved;
        if !solved {
            self.qp.solve_into(p, Some(&self.warm_soft), &mut self.sol)?;
            if self.sol.status != QpStatus::Optimal {
                return Ok(self.sol.status);
            }
            self.warm_soft.clone_from(&self.sol.active_set);
        }
        self.step.copy_from(&self.hard_step);
        self.step.gemv(1.0, z, &self.sol.x, 1.0);
        Ok(QpStatus::Optimal)
    }

    /// Sizes the QPs and task rows for `problem` (allocates only when the shape changes).
    fn prepare(&mut self, model: &Model, problem: &IkProblem) {
        let nv = model.nv();
        let (mut m_hard, mut m_soft) = (0, 0);
        for t in &problem.tasks {
            match t.priority {
                Priority::Hard => m_hard += t.kind.dimension(),
                Priority::Soft { .. } => m_soft += t.kind.dimension(),
            }
        }
        let m_in = problem.constraints.com_polygon.as_ref().map_or(0, |p| p.normals.len())
            + problem.constraints.clearance.len();
        if self.hard.e.len() != m_hard || self.hard.j.ncols() != nv {
            self.hard = Rows::new(m_hard, nv);
        }
        if self.soft.e.len() != m_soft || self.soft.j.ncols() != nv {
            self.soft = Rows::new(m_soft, nv);
        }
        let p = &self.hard_qp;
        if p.h.nrows() != nv || p.c.nrows() != m_in {
            self.hard_qp = sized_qp(nv, m_in);
        }
        if self.scratch.jac6.ncols() != nv {
            self.scratch = Scratch::new(nv);
            self.step = DVector::zeros(nv);
            self.hard_step = DVector::zeros(nv);
        }
        if self.q_next.len() != model.nq() {
            self.q_next = DVector::zeros(model.nq());
        }
        self.lower = lower_limits(model);
        self.upper = upper_limits(model);
        // Each solve starts cold, so its answer does not depend on earlier solves.
        self.warm_hard.constraints.clear();
        self.warm_soft.constraints.clear();
        self.bounded.reset();
        self.soft_needed_qp = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spec::{IkProblemSpec, ResolvedProblem};
    use mcplan_model::configuration::difference;
    use mcplan_model::testing::SplitMix64;
    use mcplan_robot::Robot;

    fn coman() -> Robot {
        mcplan_robot::builtin("coman").unwrap()
    }

    fn example(robot: &Robot, text: &str) -> ResolvedProblem {
        IkProblemSpec::from_json(text).unwrap().resolve(robot).unwrap()
    }

    const CROUCH: &str = include_str!("../../../examples/ik/crouch_box.json");
    const KNEEL: &str = include_str!("../../../examples/ik/kneel_box.json");

    /// A solver standing at the start of an iteration at `q`: rows assembled, bounds written.
    fn at(model: &Model, r: &ResolvedProblem, problem: &IkProblem, q: &DVector<f64>) -> (IkSolver, Evaluation) {
        let mut solver = IkSolver::new(model);
        solver.prepare(model, problem);
        let q = solver.start_configuration(model, problem, q);
        let mut residuals = vec![TaskResidual::default(); problem.tasks.len()];
        let eval = solver
            .evaluate(model, r.collisions.as_ref(), problem, &q, &mut residuals)
            .unwrap();
        let (lower, upper) = (solver.lower.clone(), solver.upper.clone());
        write_step_bounds(
            model,
            problem,
            &q,
            problem.constraints.max_step,
            &lower,
            &upper,
            &mut solver.hard_qp,
        );
        (solver, eval)
    }

    /// Seeds around the example's: joints moved at random, each pushed onto a limit with
    /// probability `at_limit`.
    fn seeds(model: &Model, seed: &DVector<f64>, n: usize, at_limit: f64) -> Vec<DVector<f64>> {
        let mut rng = SplitMix64::new(17);
        let (lo, hi) = (lower_limits(model), upper_limits(model));
        (0..n)
            .map(|_| {
                let mut q = seed.clone();
                for k in model.base_nq()..model.nq() {
                    q[k] = (q[k] + rng.range(-0.4, 0.4)).clamp(lo[k], hi[k]);
                    if rng.uniform() < at_limit {
                        q[k] = if rng.uniform() < 0.5 { lo[k] } else { hi[k] };
                    }
                }
                q
            })
            .collect()
    }

    fn assert_within(p: &QpProblem, x: &DVector<f64>, slack: f64, what: &str) {
        for k in 0..x.len() {
            assert!(
                x[k] >= p.lower_bound(k) - slack && x[k] <= p.upper_bound(k) + slack,
                "{what}: Δv[{k}] = {} outside [{}, {}]",
                x[k],
                p.lower_bound(k),
                p.upper_bound(k)
            );
        }
        let cx = &p.c * x;
        for i in 0..cx.len() {
            assert!(
                cx[i] >= p.l[i] - slack && cx[i] <= p.u[i] + slack,
                "{what}: row {i} = {} outside [{}, {}]",
                cx[i],
                p.l[i],
                p.u[i]
            );
        }
    }

    /// The hard step without inequality rows (the bounded least squares): within the bounds,
    /// it reduces the linearised hard error, and it is optimal (the KKT conditions of
    /// `min ½‖J Δv − e‖² + ½λ‖Δv‖²` on a box: zero gradient on free coordinates, a gradient
    /// pointing into the box at an active bound).
    #[test]
    fn hard_step_is_the_bounded_damped_least_squares_optimum() {
        let robot = coman();
        let model = &robot.model;
        let r = example(&robot, CROUCH);
        let mut problem = r.problem.clone();
        problem.constraints.max_step = 0.05; // bounds active
        let mut active = 0;
        for (case, q) in seeds(model, &r.seed, 12, 0.15).iter().enumerate() {
            let (mut solver, eval) = at(model, &r, &problem, q);
            assert!(!eval.rows_live);
            assert_eq!(solver.hard_step(true, false).unwrap(), ControlFlow::Continue(()));
            let x = solver.hard_step.clone();
            assert_eq!(solver.step, x, "the step starts as the hard step");
            let p = &solver.hard_qp;
            assert_within(p, &x, 1e-12, &format!("case {case}"));
            let (j, e) = (&solver.hard.j, &solver.hard.e);
            let after = (e - j * &x).norm();
            assert!(
                after < e.norm(),
                "case {case}: linearised hard error {after} from {}",
                e.norm()
            );
            let lambda = solver.settings.damping + solver.settings.damping_per_error * e.norm_squared();
            let g = j.transpose() * (j * &x - e) + &x * lambda;
            let scale = 1e-9 * (1.0 + (j.transpose() * e).amax());
            for k in 0..x.len() {
                let (lo, hi) = (p.lower_bound(k), p.upper_bound(k));
                if x[k] <= lo + 1e-12 && lo < 0.0 {
                    assert!(
                        g[k] >= -scale,
                        "case {case}: at its lower bound, Δv[{k}] has gradient {}",
                        g[k]
                    );
                    active += 1;
                } else if x[k] >= hi - 1e-12 && hi > 0.0 {
                    assert!(
                        g[k] <= scale,
                        "case {case}: at its upper bound, Δv[{k}] has gradient {}",
                        g[k]
                    );
                    active += 1;
                } else if lo < x[k] && x[k] < hi {
                    assert!(g[k].abs() <= scale, "case {case}: free Δv[{k}] has gradient {}", g[k]);
                }
            }
        }
        assert!(active > 0, "the fixture must exercise the bounds");
    }

    /// The hard step with live CoM-polygon rows (the QP): within the bounds and the rows, and
    /// reducing the linearised hard error.
    #[test]
    fn hard_step_respects_the_com_polygon_rows() {
        let robot = coman();
        let model = &robot.model;
        let r = example(&robot, KNEEL);
        for (case, q) in seeds(model, &r.seed, 8, 0.15).iter().enumerate() {
            let (mut solver, eval) = at(model, &r, &r.problem, q);
            assert!(eval.rows_live);
            match solver.hard_step(true, true).unwrap() {
                ControlFlow::Continue(()) => {}
                // A seed whose CoM no bounded step brings into the polygon.
                ControlFlow::Break(status) => {
                    assert_eq!(status, IkStatus::Infeasible, "case {case}");
                    continue;
                }
            }
            let x = &solver.hard_step;
            assert_within(&solver.hard_qp, x, 1e-9, &format!("case {case}"));
            let (j, e) = (&solver.hard.j, &solver.hard.e);
            assert!((e - j * x).norm() < e.norm(), "case {case}");
        }
    }

    /// The soft step moves only in the null space of the hard Jacobian (the hard level's
    /// linearised progress is kept to 1e-10), stays within the bounds and rows, and does not
    /// raise the soft level's damped cost above the hard step's.
    #[test]
    fn soft_step_lies_in_the_hard_null_space() {
        let robot = coman();
        let model = &robot.model;
        for text in [CROUCH, KNEEL] {
            let r = example(&robot, text);
            let mut moving = 0;
            for (case, q) in seeds(model, &r.seed, 8, 0.0).iter().enumerate() {
                let (mut solver, eval) = at(model, &r, &r.problem, q);
                if solver.hard_step(true, eval.rows_live).unwrap().is_break() {
                    continue;
                }
                let x1 = solver.hard_step.clone();
                assert_eq!(
                    solver.soft_step(true, eval.rows_live, 1e-2).unwrap(),
                    ControlFlow::Continue(())
                );
                let x = solver.step.clone();
                let moved = &x - &x1;
                if moved.amax() > 1e-3 {
                    moving += 1;
                }
                let drift = (&solver.hard.j * &moved).amax();
                assert!(drift <= 1e-10, "case {case}: J_h (Δv − Δv₁) = {drift:e}");
                assert_within(&solver.hard_qp, &x, 1e-9, &format!("case {case}"));
                let lambda = solver.settings.soft_damping;
                let cost =
                    |v: &DVector<f64>| (&solver.soft.j * v - &solver.soft.e).norm_squared() + lambda * v.norm_squared();
                assert!(
                    cost(&x) <= cost(&x1) + 1e-12,
                    "case {case}: soft cost {} from {}",
                    cost(&x),
                    cost(&x1)
                );
            }
            assert!(moving >= 4, "the soft level moved in {moving} of 8 cases only");
        }
    }

    /// The trust region at work: a larger μ gives a shorter soft step (strictly, where no bound
    /// is in the way), and a very large one almost none.
    #[test]
    fn soft_damping_shortens_the_soft_step() {
        let robot = coman();
        let model = &robot.model;
        let r = example(&robot, CROUCH);
        let mut problem = r.problem.clone();
        problem.constraints.joint_limits = false;
        problem.constraints.max_step = 100.0;
        let (mut solver, eval) = at(model, &r, &problem, &r.seed);
        assert!(solver.hard_step(true, eval.rows_live).unwrap().is_continue());
        let x1 = solver.hard_step.clone();
        let mut previous = f64::INFINITY;
        let mut first = None;
        for mu in [1e-4, 1e-2, 1.0, 1e2, 1e6] {
            assert!(solver.soft_step(true, false, mu).unwrap().is_continue());
            let length = (&solver.step - &x1).norm();
            assert!(length < previous, "μ = {mu}: ‖Δv₂‖ = {length} after {previous}");
            previous = length;
            first.get_or_insert(length);
        }
        let first = first.unwrap_or(0.0);
        assert!(
            first > 1.0 && previous < 1e-5 * first,
            "μ = 1e6 still moves {previous} (μ = 1e-4: {first})"
        );
    }

    /// Integration: `q ⊕ step` on the configuration manifold (the difference back is the step),
    /// a unit base quaternion, the joints inside their limits, and ‖step‖∞ returned.
    #[test]
    fn integrate_moves_by_the_step_and_keeps_the_limits() {
        let robot = coman();
        let model = &robot.model;
        let problem = IkProblem::default();
        let mut solver = IkSolver::new(model);
        solver.prepare(model, &problem);
        let mut rng = SplitMix64::new(5);
        let (lo, hi) = (lower_limits(model), upper_limits(model));
        for _ in 0..20 {
            let q0 = mcplan_model::testing::random_configuration(model, &mut rng);
            let step = DVector::from_fn(model.nv(), |k, _| {
                if k < model.base_nv() {
                    rng.range(-0.3, 0.3)
                } else {
                    // Within the limits, as the bounds make it.
                    let i = model.base_nq() + k - model.base_nv();
                    rng.range(lo[i] - q0[i], hi[i] - q0[i]).clamp(-0.3, 0.3)
                }
            });
            solver.step.copy_from(&step);
            let mut q = q0.clone();
            let size = solver.integrate(model, &problem, &mut q).unwrap();
            assert_eq!(size, step.amax());
            assert!((difference(model, &q0, &q).unwrap() - &step).amax() < 1e-12);
            assert!((q.fixed_rows::<4>(3).norm() - 1.0).abs() < 1e-14);
            assert!((model.base_nq()..model.nq()).all(|k| q[k] >= lo[k] && q[k] <= hi[k]));
        }
        solver.step.fill(f64::NAN);
        let mut q = mcplan_model::configuration::neutral(model);
        assert!(matches!(
            solver.integrate(model, &problem, &mut q),
            Err(IkError::NonFinite(_))
        ));
    }
}
