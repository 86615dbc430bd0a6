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

use mcplan_geometry::{CollisionModel, distance_gradient_into, proximity};
use mcplan_model::configuration::{integrate_into, lower_limits, set_base_pose, upper_limits};
use mcplan_model::math::{Vec3, log3};
use mcplan_model::{BodyId, Data, Kinematics, Model, forward_kinematics};
use mcplan_qp::{ActiveSet, FallbackSolver, QpBackend, QpProblem, QpSolution, QpSolver, QpStatus};
use nalgebra::{DMatrix, DVector, Matrix3xX, Matrix6xX};

use crate::bounded::BoundedLeastSquares;
use crate::nullspace::NullSpace;
use crate::{
    IkError, IkProblem, IkResult, IkSettings, IkStatus, IterationRecord, Priority, Task, TaskKind, TaskResidual,
};

/// Stacked task rows `J` (m × nv) and residuals `e` (m), each row scaled by √weight.
#[derive(Clone, Debug)]
struct Rows {
    j: DMatrix<f64>,
    e: DVector<f64>,
}

impl Rows {
    fn new(m: usize, nv: usize) -> Self {
        Self {
            j: DMatrix::zeros(m, nv),
            e: DVector::zeros(m),
        }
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
    jac6: Matrix6xX<f64>,
    jac3: Matrix3xX<f64>,
    hard: Rows,
    soft: Rows,
    hard_qp: QpProblem,
    sol: QpSolution,
    warm_hard: ActiveSet,
    warm_soft: ActiveSet,
    grad_row: Vec<f64>,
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
            jac6: Matrix6xX::zeros(nv),
            jac3: Matrix3xX::zeros(nv),
            hard: Rows::new(0, nv),
            soft: Rows::new(0, nv),
            hard_qp: sized_qp(nv, 0),
            sol: QpSolution::default(),
            warm_hard: ActiveSet::default(),
            warm_soft: ActiveSet::default(),
            grad_row: vec![0.0; nv],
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

    /// One solve of `problem` as given (validated by the caller).
    fn solve_once(
        &mut self,
        model: &Model,
        collisions: Option<&CollisionModel>,
        problem: &IkProblem,
        seed: &DVector<f64>,
    ) -> Result<IkResult, IkError> {
        self.prepare(model, problem);
        let tol = problem.tolerance;

        let mut q = seed.clone();
        if model.is_floating() {
            // Normalise the base quaternion once; every later q comes from integrate.
            let pose = mcplan_model::configuration::base_pose(model, &q);
            set_base_pose(model, &mut q, &pose);
        }
        if problem.constraints.joint_limits {
            let bq = model.base_nq();
            for k in bq..model.nq() {
                q[k] = q[k].clamp(self.lower[k], self.upper[k]);
            }
        }

        let has_hard = !self.hard.e.is_empty();
        let has_soft = !self.soft.e.is_empty();
        let mut residuals = vec![TaskResidual::default(); problem.tasks.len()];
        let mut status = IkStatus::Closest;
        let mut last_step = f64::INFINITY;
        // Levenberg–Marquardt damping μ of the soft part of the step, ½μ‖Δv₂ − Δv₁‖², adapted
        // from the ratio of actual to predicted decrease of the exact-penalty merit
        // ‖e_soft‖² + W‖e_hard‖ (a trust region in LM form, which keeps the soft QP free of
        // extra constraints). Gauss–Newton on the soft level ignores the curvature of the hard
        // constraints, so undamped it circles the lexicographic optimum at ±max_step, trading
        // hard drift for soft progress that the next hard step takes back.
        let mut mu = self.settings.soft_damping_initial;
        let mut pending: Option<(f64, f64, f64)> = None; // merit before, predicted decrease, soft step
        let mut prev_soft2 = f64::INFINITY;
        // Step bound of the hard level: halved when an iteration failed to reduce the hard
        // error, regrown when it halved it. With constraint rows that switch on near contact
        // (clearance), a full step can jump in and out of the obstacle forever otherwise.
        let mut hard_radius = problem.constraints.max_step;
        let mut prev_hard = f64::INFINITY;
        let mut iterations = 0;
        let mut trace = Vec::new();
        loop {
            let kin = forward_kinematics(model, &mut self.data, &q)?;
            let hard_met = assemble_tasks(
                &kin,
                &q,
                problem,
                &mut self.hard,
                &mut self.soft,
                &mut self.jac6,
                &mut self.jac3,
                &mut residuals,
            );
            let penalty = self.settings.hard_penalty;
            let merit = self.soft.e.norm_squared() + penalty * self.hard.e.norm();
            let hard_now = self.hard.e.norm();
            if last_step.is_finite() && hard_now > tol {
                if hard_now >= prev_hard {
                    hard_radius = (0.5 * last_step).max(self.settings.step_tolerance);
                } else if hard_now < 0.5 * prev_hard {
                    hard_radius = (2.0 * hard_radius).min(problem.constraints.max_step);
                }
            }
            prev_hard = hard_now;
            if !merit.is_finite() {
                return Err(IkError::NonFinite(
                    "a task residual (a target too far from the robot for double precision?)".into(),
                ));
            }
            let inequalities = assemble_constraints(
                model,
                collisions,
                problem,
                &kin,
                &q,
                hard_radius,
                &self.lower,
                &self.upper,
                &mut self.hard_qp,
                &mut self.jac3,
                &mut self.grad_row,
            )?;
            // The rows are in step form, l ≤ C Δv ≤ u: the current point meets them when
            // l ≤ 0 ≤ u. Convergence needs this too (a seed can start outside its CoM polygon).
            let rows = &self.hard_qp;
            let ctol = self.settings.constraint_tolerance.max(tol);
            let constraints_met = (0..rows.l.len()).all(|i| rows.l[i] <= ctol && rows.u[i] >= -ctol);
            let soft2 = self.soft.e.norm_squared();
            // The soft level has settled when an iteration changed its cost by a negligible
            // fraction (its Gauss–Newton steps circle the optimum rather than stop dead).
            let soft_settled = (prev_soft2 - soft2).abs() <= self.settings.soft_tolerance * soft2 || soft2 <= tol * tol;
            prev_soft2 = soft2;
            if let Some((before, predicted, _soft_step)) = pending.take() {
                let rho = (before - merit) / predicted.max(f64::MIN_POSITIVE);
                if rho < 0.25 {
                    mu *= 4.0;
                } else if rho > 0.9 {
                    mu = (mu / 10.0).max(self.settings.soft_damping_floor);
                } else if rho > 0.75 {
                    mu = (mu / 3.0).max(self.settings.soft_damping_floor);
                }
            }
            if self.settings.record_trace {
                trace.push(IterationRecord {
                    hard_error: self.hard.e.norm(),
                    soft_error: soft2.sqrt(),
                    soft_damping: mu,
                    step: 0.0,
                });
            }
            let done = hard_met && constraints_met;
            if done && (!has_soft || soft_settled || last_step <= self.settings.step_tolerance) {
                status = IkStatus::Converged;
                break;
            }
            if iterations == problem.max_iterations || last_step <= self.settings.step_tolerance {
                // Out of iterations, or stalled short of the hard targets: the closest found;
                // stalled outside the constraints: they cannot be met from here.
                status = if done {
                    IkStatus::Converged
                } else if !constraints_met {
                    IkStatus::Infeasible
                } else {
                    IkStatus::Closest
                };
                break;
            }

            // Hard level: damped least squares within the constraints.
            if has_hard {
                let lambda = self.settings.damping + self.settings.damping_per_error * self.hard.e.norm_squared();
                match self.solve_hard(lambda)? {
                    QpStatus::Optimal => {}
                    QpStatus::Infeasible if inequalities => {
                        status = IkStatus::Infeasible;
                        break;
                    }
                    _ => break,
                }
            } else {
                self.hard_step.fill(0.0);
            }
            self.step.copy_from(&self.hard_step);

            // Soft level, in the null space of the hard Jacobian so the hard progress is kept.
            if has_soft {
                match self.solve_soft(has_hard, mu)? {
                    QpStatus::Optimal => {}
                    QpStatus::Infeasible if !has_hard && inequalities => {
                        status = IkStatus::Infeasible;
                        break;
                    }
                    // A failed soft level keeps the hard step (or stops when there is none).
                    _ if has_hard => {}
                    _ => break,
                }
            }

            if has_soft {
                let soft_step = self
                    .step
                    .iter()
                    .zip(self.hard_step.iter())
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                let (soft_drop, _) = linear_model_decrease(&self.soft, &self.step);
                let (_, hard_after) = linear_model_decrease(&self.hard, &self.step);
                let predicted = soft_drop + penalty * (self.hard.e.norm() - hard_after.sqrt());
                pending = Some((merit, predicted, soft_step));
            }
            integrate_into(model, &q, &self.step, &mut self.q_next);
            if problem.constraints.joint_limits {
                // The bounds keep the step inside the limits; this only removes rounding.
                for k in model.base_nq()..model.nq() {
                    self.q_next[k] = self.q_next[k].clamp(self.lower[k], self.upper[k]);
                }
            }
            std::mem::swap(&mut q, &mut self.q_next);
            if !self.step.iter().all(|v| v.is_finite()) {
                return Err(IkError::NonFinite("the IK step (numerical breakdown)".into()));
            }
            last_step = self.step.amax();
            if let Some(r) = trace.last_mut() {
                r.step = last_step;
            }
            iterations += 1;
        }
        for (r, t) in residuals.iter_mut().zip(&problem.tasks) {
            if !t.is_hard() {
                r.met = None;
            } else {
                r.met = Some(r.max() <= tol);
            }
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
        if self.jac6.ncols() != nv {
            self.jac6 = Matrix6xX::zeros(nv);
            self.jac3 = Matrix3xX::zeros(nv);
            self.grad_row = vec![0.0; nv];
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

/// Fills the step bounds and inequality rows of the hard QP (the soft level maps them into the
/// null space).
/// Returns whether any general inequality row is live.
#[allow(clippy::too_many_arguments)]
fn assemble_constraints(
    model: &Model,
    collisions: Option<&CollisionModel>,
    problem: &IkProblem,
    kin: &Kinematics<'_>,
    q: &DVector<f64>,
    max_step: f64,
    lower: &DVector<f64>,
    upper: &DVector<f64>,
    p: &mut QpProblem,
    jac3: &mut Matrix3xX<f64>,
    grad_row: &mut [f64],
) -> Result<bool, IkError> {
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

/// `(‖e‖² − ‖e − J Δv‖², ‖e − J Δv‖²)`: how much the linearised tasks predict `Δv` reduces
/// their squared residual, and the residual they predict after it.
fn linear_model_decrease(rows: &Rows, step: &DVector<f64>) -> (f64, f64) {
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
fn absorb_rounding_low(l: f64) -> f64 {
    if l > 0.0 && l < 1e-9 { 0.0 } else { l }
}

/// An upper side `u ≥ 0` up to rounding.
fn absorb_rounding_high(u: f64) -> f64 {
    if u < 0.0 && u > -1e-9 { 0.0 } else { u }
}

/// A QP of `nv` variables with room for `m_in` inequality rows and bounds.
fn sized_qp(nv: usize, m_in: usize) -> QpProblem {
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
#[allow(clippy::too_many_arguments)]
fn assemble_tasks(
    kin: &Kinematics<'_>,
    q: &DVector<f64>,
    problem: &IkProblem,
    hard: &mut Rows,
    soft: &mut Rows,
    jac6: &mut Matrix6xX<f64>,
    jac3: &mut Matrix3xX<f64>,
    residuals: &mut [TaskResidual],
) -> bool {
    let model = kin.model();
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

/// Coordinates beyond this (m) are treated as malformed: a kilometre-scale target is a unit or
/// frame mistake, and squared residuals of 1e155 m overflow.
const MAX_COORDINATE: f64 = 1e6;

/// Rejects problems the solver cannot attempt, with a message naming the culprit.
fn validate(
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
