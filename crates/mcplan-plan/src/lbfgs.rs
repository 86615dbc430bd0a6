//! The L-BFGS variant of the contact optimisation, on argmin (thesis §4.3.1 used dlib's).

use std::cell::RefCell;

use argmin::core::{CostFunction, Executor, Gradient, State};
use argmin::solver::linesearch::BacktrackingLineSearch;
use argmin::solver::linesearch::condition::ArmijoCondition;
use argmin::solver::quasinewton::LBFGS;

use crate::PlanError;
use crate::keyframe::{Evaluator, StopRule};

/// Memory of the quasi-Newton approximation (pairs of steps kept).
const MEMORY: usize = 5;

/// A cached evaluation: parameters, objective, gradient.
type Evaluation = (Vec<f64>, f64, Vec<f64>);

/// `Ls` for argmin. argmin asks for the cost and the gradient separately; both come from one
/// IK solve, so the last evaluation is cached.
struct Problem<'e, 'p, 'c, 'a> {
    eval: RefCell<&'e mut Evaluator<'p, 'c, 'a>>,
    free: &'e [usize],
    cache: RefCell<Option<Evaluation>>,
    error: RefCell<Option<PlanError>>,
    history: RefCell<Vec<f64>>,
    best: RefCell<Option<(f64, Vec<f64>)>>,
    evaluations: std::cell::Cell<usize>,
    budget: usize,
}

const BUDGET: &str = "evaluation budget spent";

impl Problem<'_, '_, '_, '_> {
    fn evaluate(&self, x: &[f64]) -> Result<(f64, Vec<f64>), argmin::core::Error> {
        let n = self.evaluations.get();
        if n >= self.budget {
            // argmin's backtracking has no evaluation limit of its own; with the fixed-Ŝ
            // gradient it can halve its step forever near the optimum.
            return Err(argmin::core::Error::msg(BUDGET));
        }
        self.evaluations.set(n + 1); // cached repeats count too: a vanishing step repeats x
        if let Some((cx, c, g)) = self.cache.borrow().as_ref()
            && cx.as_slice() == x
        {
            return Ok((*c, g.clone()));
        }
        match self.eval.borrow_mut().evaluate(self.free, x) {
            Ok((c, g, ls)) => {
                // The history keeps Ls at each new best of f (argmin's observers need 'static
                // borrows, so it is recorded here).
                let mut best = self.best.borrow_mut();
                if best.as_ref().is_none_or(|(b, _)| c < *b) {
                    *best = Some((c, x.to_vec()));
                    self.history.borrow_mut().push(ls);
                }
                drop(best);
                *self.cache.borrow_mut() = Some((x.to_vec(), c, g.clone()));
                Ok((c, g))
            }
            Err(e) => {
                let msg = e.to_string();
                *self.error.borrow_mut() = Some(e);
                Err(argmin::core::Error::msg(msg))
            }
        }
    }
}

/// argmin takes its problem by value; this lets it borrow ours.
struct Borrowed<'r, 'e, 'p, 'c, 'a>(&'r Problem<'e, 'p, 'c, 'a>);

impl CostFunction for Borrowed<'_, '_, '_, '_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Self::Param) -> Result<f64, argmin::core::Error> {
        self.0.evaluate(x).map(|(c, _)| c)
    }
}

impl Gradient for Borrowed<'_, '_, '_, '_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, x: &Self::Param) -> Result<Vec<f64>, argmin::core::Error> {
        self.0.evaluate(x).map(|(_, g)| g)
    }
}

/// Minimises `Ls` from `x0`; returns the best contacts and the iterations taken. `history`
/// receives `Ls` at the start and after each iteration.
pub(crate) fn minimise(
    eval: &mut Evaluator<'_, '_, '_>,
    free: &[usize],
    x0: Vec<f64>,
    history: &mut Vec<f64>,
) -> Result<(Vec<f64>, usize), PlanError> {
    let s = eval.settings();
    let problem = Problem {
        eval: RefCell::new(eval),
        free,
        cache: RefCell::new(None),
        error: RefCell::new(None),
        history: RefCell::new(Vec::new()),
        best: RefCell::new(None),
        evaluations: std::cell::Cell::new(0),
        budget: 3 * s.max_iterations + 10,
    };
    let invalid = |e: argmin::core::Error| PlanError::Optimiser(e.to_string());
    let condition = ArmijoCondition::new(1e-4).map_err(invalid)?;
    let linesearch = BacktrackingLineSearch::new(condition).rho(0.5).map_err(invalid)?;
    let (tol_grad, tol_cost) = match s.stop {
        StopRule::GradientNorm => (s.gradient_tolerance, 0.0),
        StopRule::DeltaObjective => (0.0, s.objective_tolerance),
    };
    let solver = LBFGS::new(linesearch, MEMORY)
        .with_tolerance_grad(tol_grad)
        .and_then(|l| l.with_tolerance_cost(tol_cost))
        .map_err(invalid)?;
    let max_iters = s.max_iterations as u64;
    let outcome = Executor::new(Borrowed(&problem), solver)
        .configure(|state| state.param(x0.clone()).max_iters(max_iters))
        .run();
    if let Some(e) = problem.error.borrow_mut().take() {
        return Err(e);
    }
    let best = problem.best.borrow().as_ref().map(|(_, x)| x.clone());
    let (x, iterations) = match outcome {
        Ok(res) => {
            let st = res.state();
            (
                st.get_best_param().cloned().or(best).unwrap_or(x0),
                st.get_iter() as usize,
            )
        }
        // Out of evaluations, or a line search that found no decrease: the best point seen
        // (the thesis's gradient is the fixed-Ŝ approximation of the true one).
        Err(_) => (best.unwrap_or(x0), problem.history.borrow().len().saturating_sub(1)),
    };
    history.extend(problem.history.borrow().iter().copied());
    Ok((x, iterations))
}
