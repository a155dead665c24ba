//! One refinement by Levenberg-Marquardt: steps solve (J^T J + lambda diag J^T J) dz = -J^T r
//! by Cholesky, lambda by Nielsen's rule, each step at most [`MAX_STEP`] in any coordinate.

use super::search::{Evaluation, Search};

/// Iterations of one refinement at most.
const MAX_ITERATIONS: usize = 2000;
/// Largest change of one search coordinate in one step.
const MAX_STEP: f64 = 2.0;
/// Iterations between two readings of the cost's progress.
const STALL_WINDOW: usize = 100;
/// A refinement whose cost falls by less than this share of itself over [`STALL_WINDOW`]
/// iterations has stopped making progress: at a saturated corner (a logistic coordinate past
/// 25) it can creep on like this for thousands of iterations, spending the budget that a
/// start from the grid needs.
const STALL_DECREASE: f64 = 1e-8;

/// How one refinement ended.
pub(super) struct Refined {
    pub(super) evaluation: Evaluation,
    pub(super) iterations: usize,
    pub(super) converged: bool,
    pub(super) termination: &'static str,
}

/// Levenberg-Marquardt from z.
pub(super) fn refine(problem: &Search<'_>, start: Vec<f64>) -> Option<Refined> {
    let mut z = start;
    let (mut current, mut jz) = problem.at(&z)?;
    let p = z.len();
    let mut lambda: Option<f64> = None;
    let mut nu = 2.0;
    let mut checkpoint = current.cost;
    for iteration in 1..=MAX_ITERATIONS {
        if iteration % STALL_WINDOW == 0 {
            if checkpoint - current.cost <= STALL_DECREASE * checkpoint {
                return Some(Refined {
                    evaluation: current,
                    iterations: iteration - 1,
                    converged: true,
                    termination: "the cost fell by less than 1e-8 of itself in 100 iterations",
                });
            }
            checkpoint = current.cost;
        }
        if let Some(termination) = problem.stop() {
            return Some(Refined {
                evaluation: current,
                iterations: iteration - 1,
                converged: false,
                termination,
            });
        }
        let a = jz.transpose() * &jz;
        let g = jz.transpose() * &current.residuals;
        let scale = a.diagonal().max().max(f64::MIN_POSITIVE);
        let lam = *lambda.get_or_insert(1e-3 * scale);
        if current.cost == 0.0 || g.amax() == 0.0 {
            return Some(Refined {
                evaluation: current,
                iterations: iteration - 1,
                converged: true,
                termination: "the residuals vanish",
            });
        }
        // Close enough for the problem's purpose (a profile's re-fit): the undamped step's
        // predicted decrease, g^T (J^T J)^-1 g / 2, is at most `enough`.
        if problem.enough > 0.0 {
            if let Some(gauss_newton) = a.clone().cholesky() {
                let remaining = 0.5 * g.dot(&gauss_newton.solve(&g));
                if remaining <= problem.enough {
                    return Some(Refined {
                        evaluation: current,
                        iterations: iteration - 1,
                        converged: true,
                        termination: "the decrease still predicted is below the re-fit's need",
                    });
                }
            }
        }
        let mut damped = a.clone();
        for i in 0..p {
            damped[(i, i)] += lam * a[(i, i)].max(1e-12 * scale);
        }
        let Some(cholesky) = damped.cholesky() else {
            lambda = Some(lam * nu);
            nu *= 2.0;
            continue;
        };
        let mut step = cholesky.solve(&(-&g));
        // At most a factor e^2 per step in any coordinate: a far jump lands in a degenerate
        // region (e0 -> 0, gamma -> 0) more often than near the minimum.
        let longest = step.amax();
        if longest > MAX_STEP {
            step *= MAX_STEP / longest;
        }
        let size = z.iter().map(|v| v.abs()).fold(1.0f64, f64::max);
        if step.amax() <= 1e-12 * size {
            return Some(Refined {
                evaluation: current,
                iterations: iteration - 1,
                converged: true,
                termination: "the step fell below 1e-12 of the parameters",
            });
        }
        let trial: Vec<f64> = z.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
        let predicted = -(step.dot(&g) + 0.5 * step.dot(&(&a * &step)));
        match problem.at(&trial) {
            Some((next, next_jz)) if next.cost < current.cost => {
                let actual = current.cost - next.cost;
                let rho = if predicted > 0.0 {
                    actual / predicted
                } else {
                    1.0
                };
                lambda = Some(lam * (1.0f64 / 3.0).max(1.0 - (2.0 * rho - 1.0).powi(3)));
                nu = 2.0;
                let small = actual <= 1e-15 * current.cost;
                let small_step = step.amax() <= 1e-10 * size;
                z = trial;
                current = next;
                jz = next_jz;
                if small && small_step {
                    return Some(Refined {
                        evaluation: current,
                        iterations: iteration,
                        converged: true,
                        termination: "the cost stopped decreasing (relative change below 1e-15)",
                    });
                }
            }
            _ => {
                // A failed step that promises nothing above rounding: a minimum, found without
                // raising lambda a dozen more times (each raise costs an evaluation).
                if predicted <= 1e-12 * current.cost.max(f64::MIN_POSITIVE) {
                    return Some(Refined {
                        evaluation: current,
                        iterations: iteration,
                        converged: true,
                        termination: "no step decreases the cost further (a minimum to rounding)",
                    });
                }
                lambda = Some(lam * nu);
                nu *= 2.0;
                if lam > 1e20 * scale.max(1.0) {
                    return Some(Refined {
                        evaluation: current,
                        iterations: iteration,
                        converged: false,
                        termination: "no step decreases the cost (the search stalled)",
                    });
                }
            }
        }
    }
    Some(Refined {
        evaluation: current,
        iterations: MAX_ITERATIONS,
        converged: false,
        termination: "the iteration limit of a refined start (2000) was reached",
    })
}
