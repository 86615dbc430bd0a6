//! Volume tests: random feasible strictly convex QPs, Goldfarb–Idnani
//! against clarabel.

mod common;

use common::{Dims, Rng, kkt_rel, max_diff, random_dims, random_problem};
use mcplan_qp::{ClarabelQp, GoldfarbIdnani, QpProblem, QpSolution, QpSolver, QpStatus, kkt_residuals};
use proptest::prelude::*;

/// Solves with both backends and checks agreement; returns a description of
/// the first failure.
fn check(
    p: &QpProblem,
    gi: &mut GoldfarbIdnani,
    cl: &mut ClarabelQp,
    gi_sol: &mut QpSolution,
    cl_sol: &mut QpSolution,
) -> Result<(), String> {
    gi.solve_into(p, None, gi_sol).map_err(|e| e.to_string())?;
    if gi_sol.status != QpStatus::Optimal {
        return Err(format!("gi status {:?}", gi_sol.status));
    }
    let k = kkt_rel(p, gi_sol);
    if k > 1e-8 {
        return Err(format!("gi kkt {k:e}: {:?}", kkt_residuals(p, gi_sol)));
    }
    cl.solve_into(p, None, cl_sol).map_err(|e| e.to_string())?;
    match cl_sol.status {
        QpStatus::Optimal => {
            let dx = max_diff(&gi_sol.x, &cl_sol.x);
            if dx > 1e-6 {
                return Err(format!("|dx| = {dx:e}"));
            }
        }
        // The oracle's own numerical trouble (clarabel's interior point
        // reports NumericalFailure on roughly one in a few thousand random
        // problems). The problems are strictly convex, so GI's KKT residual
        // above already certifies the unique optimum; nothing to compare.
        QpStatus::NumericalFailure => {}
        s => return Err(format!("clarabel status {s:?}")),
    }
    Ok(())
}

#[test]
fn seeded_random_qps_agree_with_clarabel() {
    let mut rng = Rng::new(0x5EED_0001);
    let (mut gi, mut cl) = (GoldfarbIdnani::default(), ClarabelQp::default());
    let (mut s1, mut s2) = (QpSolution::default(), QpSolution::default());
    let count = 2000;
    let mut failures = Vec::new();
    for case in 0..count {
        let dims = random_dims(&mut rng, 40);
        let p = random_problem(&mut rng, dims);
        if let Err(e) = check(&p, &mut gi, &mut cl, &mut s1, &mut s2) {
            failures.push(format!("case {case} {dims:?}: {e}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn seeded_small_qps_agree_with_clarabel() {
    // Many tiny problems: the corner cases (n = 1, 2, all rows tight) are
    // most frequent here.
    let mut rng = Rng::new(0x5EED_0002);
    let (mut gi, mut cl) = (GoldfarbIdnani::default(), ClarabelQp::default());
    let (mut s1, mut s2) = (QpSolution::default(), QpSolution::default());
    let mut failures = Vec::new();
    for case in 0..1000 {
        let dims = random_dims(&mut rng, 5);
        let p = random_problem(&mut rng, dims);
        if let Err(e) = check(&p, &mut gi, &mut cl, &mut s1, &mut s2) {
            failures.push(format!("case {case} {dims:?}: {e}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn proptest_random_qps_agree(
        seed in any::<u64>(),
        n in 1usize..=30,
        eq_frac in 0.0f64..=0.5,
        in_frac in 0.0f64..=2.0,
        bounds in any::<bool>(),
    ) {
        let dims = Dims {
            n,
            m_eq: (eq_frac * n as f64) as usize,
            m_in: (in_frac * n as f64) as usize,
            bounds,
        };
        let mut rng = Rng::new(seed);
        let p = random_problem(&mut rng, dims);
        let (mut gi, mut cl) = (GoldfarbIdnani::default(), ClarabelQp::default());
        let (mut s1, mut s2) = (QpSolution::default(), QpSolution::default());
        let r = check(&p, &mut gi, &mut cl, &mut s1, &mut s2);
        prop_assert!(r.is_ok(), "{:?}: {:?}", dims, r);
    }

    #[test]
    fn proptest_warm_start_matches_cold(
        seed in any::<u64>(),
        n in 1usize..=25,
        bounds in any::<bool>(),
    ) {
        let mut rng = Rng::new(seed);
        let dims = Dims { n, m_eq: n / 4, m_in: 2 * n, bounds };
        let p = random_problem(&mut rng, dims);
        let mut gi = GoldfarbIdnani::default();
        let cold = gi.solve(&p, None).unwrap();
        prop_assert_eq!(cold.status, QpStatus::Optimal);
        let warm = gi.solve(&p, Some(&cold.active_set)).unwrap();
        prop_assert_eq!(warm.status, QpStatus::Optimal);
        prop_assert!(max_diff(&cold.x, &warm.x) <= 1e-9, "dx {}", max_diff(&cold.x, &warm.x));
        prop_assert!(warm.iterations <= cold.iterations);
        // A perturbed problem warm-started from the old active set.
        let mut q = p.clone();
        for v in q.g.iter_mut() {
            *v += rng.range(-0.5, 0.5);
        }
        let cold_q = gi.solve(&q, None).unwrap();
        let warm_q = gi.solve(&q, Some(&cold.active_set)).unwrap();
        prop_assert_eq!(warm_q.status, QpStatus::Optimal);
        prop_assert!(max_diff(&cold_q.x, &warm_q.x) <= 1e-8);
        prop_assert!(kkt_rel(&q, &warm_q) <= 1e-8);
    }
}

/// The random problem on which clarabel reported NumericalFailure in CI
/// (proptest case): GI must still solve it to a KKT point.
#[test]
fn problem_that_broke_the_oracle_is_solved_to_a_kkt_point() {
    let dims = Dims {
        n: 28,
        m_eq: 12,
        m_in: 12,
        bounds: false,
    };
    let mut rng = Rng::new(6_257_746_048_603_939_186);
    let p = random_problem(&mut rng, dims);
    let sol = GoldfarbIdnani::default().solve(&p, None).unwrap();
    assert_eq!(sol.status, QpStatus::Optimal);
    assert!(kkt_rel(&p, &sol) <= 1e-10, "kkt {:e}", kkt_rel(&p, &sol));
}
