//! A trust-region SQP for problems with a linear objective and many sampled inequality
//! constraints (Sℓ∞QP: Fletcher's elastic SQP with an ℓ∞ penalty, Yuan's trust-region variant).
//!
//! Each iteration solves the QP subproblem
//! ```text
//!   min_{d, s}  cᵀd + ½ dᵀ B d + μ s
//!   s.t.        g_i(x) + ∇g_i(x)ᵀ d ≤ s     (screened nonlinear rows)
//!               A (x + d) ≤ b                (linear rows, kept exact)
//!               max(lo − x, −Δ) ≤ d ≤ min(hi − x, Δ),  s ≥ 0
//! ```
//! The elastic slack `s` makes every subproblem feasible, so feasibility restoration is built in:
//! from an infeasible point the step minimises the linearised worst violation. Steps are accepted
//! on the merit `φ(x) = cᵀx + μ max(0, max_i g_i(x))`; `B` is the problem's Lagrangian Hessian with
//! its negative eigenvalues clipped (or a damped-BFGS approximation when it has none, and between
//! its evaluations when [`SqpSettings::hessian_interval`] spaces them out). Rows that
//! cannot reach zero within the trust region (`g_i + ‖∇g_i‖₁ Δ < 0`) are left out of the
//! subproblem, which does not change its solution; of the others, the QP starts from the ones
//! near activity and takes in any row its step would violate (constraint generation), so each
//! QP sees tens of rows rather than hundreds. The QP goes first, with `s = 0`, to a dual
//! active-set method started from the last subproblem's active set ([`super::active_set`]);
//! where that QP is infeasible the elastic one goes to the same method, and only where the
//! rows must relax against the penalty (or the method fails) to an interior-point method
//! ([`super::qp`], or Clarabel); see [`QpSolver`].

use super::active_set::{ActiveSet, Factorization};
use super::qp::QpSolution;
pub use super::rows::Rows;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Largest penalty weight: beyond it the problem is treated as infeasible.
const MAX_PENALTY: f64 = 1e8;
/// A step is taken when it gains more than this share of what the model promised.
const ACCEPT_RATIO: f64 = 0.1;
/// Accepted steps over which progress is judged for convergence.
const STALL_WINDOW: usize = 5;
/// Least curvature of the model relative to its largest diagonal entry. Clipping the
/// Lagrangian's negative eigenvalues leaves directions of zero curvature beside ones of up to
/// 1e5-1e6, and the dual active-set QP works with the inverse Cholesky factor of the model: at
/// a condition number of 1e11 and more its stepped point drifts and the point recomputed from
/// its factors breaks rows by 1e2-1e10 times their tolerance, so the QP's check rejects it and
/// the step goes to the interior-point method (at Np 11 / Nm 32, 333 of some 865 QPs). Bounding
/// the condition number near 1e8 (at most n times that: the largest diagonal entry is at least
/// the largest eigenvalue over n) lets the active-set method take nearly all of them. There the
/// floor is about 3e-4 (largest diagonal 3e4 at the median), which adds at most about 1e-5 to a
/// step's model value in a trust region of 0.03, against predicted decreases of 1e-4-1e-3; on
/// the shipped paper-size and fine scenes it stays below the absolute floor (their largest
/// diagonal entries are 4-6), so their iterates are unchanged.
const RELATIVE_CURVATURE_FLOOR: f64 = 1e-8;
/// Diagonal of the curvature model before the first curvature pair sizes it.
const INITIAL_CURVATURE: f64 = 1e-4;
/// Largest Lagrangian gradient, relative to the objective's, at a converged interior step. At
/// genuine optima of the shipped scenes it is at most 5e-4.
const KKT_RESIDUAL_MAX: f64 = 1e-2;

/// The problem the SQP solves: minimise `cᵀx` subject to `g(x) ≤ 0`, `A x ≤ b`, `lo ≤ x ≤ hi`.
pub trait Nlp {
    /// Number of variables.
    fn dimension(&self) -> usize;
    /// The objective gradient `c` (the objective is linear).
    fn objective(&self) -> &[f64];
    /// Variable bounds `(lo, hi)`; use infinities for none.
    fn bounds(&self) -> (&[f64], &[f64]);
    /// Linear rows `a_jᵀ x ≤ b_j` as sparse rows.
    fn linear_rows(&self) -> &[(Vec<(usize, f64)>, f64)];
    /// Nonlinear rows at `x`, with gradients. Row `i` must mean the same constraint at every `x`.
    fn rows(&self, x: &[f64]) -> Rows;
    /// The values of [`Nlp::rows`] alone: the SQP judges trial points by them and needs the
    /// gradients only where it moves. Override when values come cheaper than gradients.
    fn row_values(&self, x: &[f64]) -> Vec<f64> {
        self.rows(x).values
    }
    /// The gradients of the listed rows at `x`, in the order listed, each as
    /// `rows(x).gradient(i)` gives it (`None` for an index past the rows): the curvature pair
    /// of a rejected step needs only the rows with multipliers. Override when a few rows come
    /// cheaper than all.
    fn row_gradients(&self, x: &[f64], rows: &[usize]) -> Vec<Option<Vec<(usize, f64)>>> {
        let all = self.rows(x);
        rows.iter()
            .map(|&i| (i < all.values.len()).then(|| all.gradient(i).iter().collect()))
            .collect()
    }
    /// The Lagrangian Hessian `Σ m_i ∇²g_i(x)` for the given row multipliers, symmetric, dense
    /// row-major `n × n` (it may be indefinite: the SQP convexifies it); `None` to let the SQP use
    /// quasi-Newton updates instead.
    fn lagrangian_hessian(&self, _x: &[f64], _multipliers: &[(usize, f64)]) -> Option<Vec<f64>> {
        None
    }
}

/// Settings of the SQP.
#[derive(Debug, Clone, PartialEq)]
pub struct SqpSettings {
    /// Largest number of iterations.
    pub max_iterations: usize,
    /// Wall-clock limit.
    pub time_limit: Duration,
    /// A point is feasible when `max g ≤ feasibility_tol`.
    pub feasibility_tol: f64,
    /// Converged when feasible steps change the objective by less than this (relative, per
    /// accepted step, averaged over a few steps).
    pub optimality_tol: f64,
    /// Initial trust-region radius (in the variables' units; scale them beforehand).
    pub initial_radius: f64,
    /// Largest trust-region radius.
    pub max_radius: f64,
    /// Initial penalty weight μ.
    pub initial_penalty: f64,
    /// Which solver takes the QP subproblems.
    pub qp_solver: QpSolver,
    /// Most second-order corrections of one step. The first is tried on every step whose ratio
    /// is below 0.75; each further one, started from the last corrected point, only while the
    /// step would still be rejected, and it replaces the step only where that makes it
    /// acceptable. Near an optimum whose limits ride arcs of adjacent samples, one correction
    /// often leaves such a row just over its limit and the step is rejected.
    pub second_order_corrections: usize,
    /// The Lagrangian Hessian is evaluated at every this-many accepted iterates (1: at each);
    /// between evaluations the damped-BFGS update of each step carries it. It is the largest
    /// single cost of an iteration.
    pub hessian_interval: usize,
}

/// The solver of the SQP's QP subproblems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum QpSolver {
    /// The dual active-set method of [`super::active_set`] on the QP with every row hard,
    /// warm-started from the last subproblem's active set, and on the elastic QP where that
    /// one is infeasible; the elastic QP by the dense interior-point method of [`super::qp`]
    /// where the rows must relax against the penalty or the active-set method fails, and
    /// Clarabel where that does not converge.
    #[default]
    Dense,
    /// The dense interior-point method for every subproblem (Clarabel where it does not
    /// converge).
    InteriorPoint,
    /// Clarabel alone (sparse interior point).
    Clarabel,
}

impl Default for SqpSettings {
    fn default() -> Self {
        Self {
            max_iterations: 300,
            time_limit: Duration::from_secs(30),
            feasibility_tol: 1e-6,
            optimality_tol: 1e-5,
            initial_radius: 0.5,
            max_radius: 5.0,
            initial_penalty: 1.0,
            qp_solver: QpSolver::Dense,
            second_order_corrections: 1,
            hessian_interval: 1,
        }
    }
}

/// How an SQP run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SqpStatus {
    /// A feasible point where no step improves the model: a KKT point up to tolerance.
    Converged,
    /// No step reduces the worst violation: a stationary point of the infeasibility.
    Infeasible,
    /// The iteration limit was reached.
    IterationLimit,
    /// The time limit was reached.
    TimeLimit,
    /// Another thread asked to stop.
    Cancelled,
    /// The QP subproblem failed numerically.
    NumericalFailure,
}

/// One iterate, as reported to an observer.
#[derive(Debug, Clone)]
pub struct SqpIterate<'a> {
    /// Iteration number (0 = the starting point).
    pub iteration: usize,
    /// Current point.
    pub x: &'a [f64],
    /// Objective `cᵀx`.
    pub objective: f64,
    /// Worst row violation `max(0, max g)`.
    pub violation: f64,
    /// Index of the row with the largest value.
    pub worst_row: Option<usize>,
    /// Trust-region radius.
    pub radius: f64,
}

/// Result of an SQP run.
#[derive(Debug, Clone)]
pub struct SqpResult {
    /// How the run ended.
    pub status: SqpStatus,
    /// The final iterate.
    pub x: Vec<f64>,
    /// The best feasible iterate seen (lowest objective), if any.
    pub best_feasible: Option<Vec<f64>>,
    /// Iterations done.
    pub iterations: usize,
    /// Worst violation at `x`.
    pub violation: f64,
    /// Row multipliers of the last subproblem (indexed like `rows`), zero for rows left out.
    pub multipliers: Vec<f64>,
    /// The constraints active in the last subproblem.
    pub active: ActiveHint,
}

/// Runs the SQP from `x0` (which must satisfy the bounds and linear rows).
///
/// `observe` sees every accepted iterate; `cancel` is polled every iteration.
pub fn solve(
    nlp: &dyn Nlp,
    x0: &[f64],
    settings: &SqpSettings,
    cancel: Option<&AtomicBool>,
    observe: &mut dyn FnMut(&SqpIterate),
) -> SqpResult {
    solve_from(nlp, x0, ActiveHint::default(), settings, cancel, observe)
}

/// [`solve`], with the first subproblem's active-set solve started from `hint` (say, the
/// active set a solve on a coarser grid ended with, in this problem's row numbering). Only the
/// time taken depends on the hint.
pub fn solve_from(
    nlp: &dyn Nlp,
    x0: &[f64],
    mut hint: ActiveHint,
    settings: &SqpSettings,
    cancel: Option<&AtomicBool>,
    observe: &mut dyn FnMut(&SqpIterate),
) -> SqpResult {
    let n = nlp.dimension();
    let c = nlp.objective().to_vec();
    let (lo, hi) = nlp.bounds();
    let started = Instant::now();
    let mut x: Vec<f64> = x0
        .iter()
        .zip(lo.iter().zip(hi))
        .map(|(&v, (&l, &h))| v.clamp(l, h))
        .collect();
    let mut rows = nlp.rows(&x);
    let mut hessian = DenseSym::scaled_identity(n, INITIAL_CURVATURE);
    let mut scaled_initial_hessian = false;
    // Whether `hessian` was reset at this iterate (see the stationarity check).
    let mut hessian_fresh = false;
    let hessian_floor = 1e-6;
    // Share of the convexified curvature the model uses. Clipping the indefinite Lagrangian
    // overstates curvature where its parts cancel; that shows as interior steps that gain about
    // twice what the model promised (a linear tail). Each such step halves the share; an
    // interior step that gains less than half of its promise restores it fourfold.
    let mut curvature_share = 1.0_f64;
    let mut radius = settings.initial_radius;
    let mut penalty = settings.initial_penalty;
    let mut multipliers = vec![0.0; rows.values.len()];
    let mut best_feasible: Option<(f64, Vec<f64>)> = None;
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
    let violation_of = |r: &Rows| worst_violation(&r.values);

    let status;
    let mut iteration = 0;
    let mut history: Vec<f64> = Vec::new();
    // Accepted steps so far (for the Hessian's interval).
    let mut accepted = 0_usize;
    loop {
        let objective = dot(&c, &x);
        let violation = violation_of(&rows);
        if violation <= settings.feasibility_tol
            && best_feasible.as_ref().is_none_or(|(f, _)| objective < *f)
        {
            best_feasible = Some((objective, x.clone()));
        }
        observe(&SqpIterate {
            iteration,
            x: &x,
            objective,
            violation,
            worst_row: rows.max().map(|(i, _)| i),
            radius,
        });
        if cancel.is_some_and(|flag| flag.load(Ordering::Relaxed)) {
            status = SqpStatus::Cancelled;
            break;
        }
        if iteration >= settings.max_iterations {
            status = SqpStatus::IterationLimit;
            break;
        }
        if started.elapsed() > settings.time_limit {
            status = SqpStatus::TimeLimit;
            break;
        }
        iteration += 1;

        let scaling = region_scaling(&rows, n);
        let reach = unit_reach(&rows, &scaling);
        let region = Region {
            nlp,
            x: &x,
            hessian: &hessian,
            radius,
            scaling: &scaling,
            reach: &reach,
            penalty,
            lo,
            hi,
            qp_solver: settings.qp_solver,
            hint: &hint,
            factors: None,
        };
        let Some(mut step) = solve_subproblem(&region, &rows, &[]) else {
            // Try a smaller region once before giving up.
            radius *= 0.1;
            if radius < 1e-10 {
                status = SqpStatus::NumericalFailure;
                break;
            }
            continue;
        };
        let model_decrease = penalty * violation
            - (dot(&c, &step.d) + 0.5 * hessian.quad(&step.d) + penalty * step.slack);
        let step_norm = step
            .d
            .iter()
            .zip(&scaling)
            .fold(0.0_f64, |m, (v, s)| m.max(v.abs() / s));
        // Penalty update: a step that stays inside the trust region yet keeps some elastic slack
        // means the penalty is too small to make feasibility worth its cost in objective.
        let inside_region = step_norm < 0.99 * radius;
        if step.slack > settings.feasibility_tol && inside_region && penalty < MAX_PENALTY {
            penalty = (penalty * 10.0).min(MAX_PENALTY);
            continue;
        }
        // A feasible point whose model optimum lies inside the region and promises less than
        // the tolerance is stationary to that tolerance; elsewhere a small promise may only mean
        // a small region, so it must be far smaller.
        let interior_feasible = violation <= settings.feasibility_tol && inside_region;
        let converged_model = model_decrease
            <= settings.optimality_tol
                * (1.0 + objective.abs())
                * if interior_feasible { 1.0 } else { 1e-3 };
        // With the largest penalty, a step that cannot lower the linearised violation means the
        // iterate is a stationary point of the infeasibility.
        let stuck_infeasible = penalty >= MAX_PENALTY
            && violation > settings.feasibility_tol
            && step.slack >= violation - 1e-9 * (1.0 + violation);
        // A small model decrease means stationarity only when the curvature behind it is real.
        // Inside the region `B d` is the Lagrangian gradient the QP's multipliers leave; a large
        // one means `B` is inflated (a damped-BFGS update from a rejected step taken at large
        // multipliers) and the step is tiny only because of it. Such a point is not a KKT point:
        // restart the curvature model there once instead of stopping (a graded-knot example2
        // stopped at T = 7.24 s, 2 iterations, no limit binding).
        if converged_model
            && inside_region
            && !hessian_fresh
            && violation <= settings.feasibility_tol
            && curvature_is_inflated(&hessian, &step.d, &c)
        {
            hessian = DenseSym::scaled_identity(n, INITIAL_CURVATURE);
            scaled_initial_hessian = false;
            curvature_share = 1.0;
            hessian_fresh = true;
            continue;
        }
        if converged_model || step_norm < 1e-10 || stuck_infeasible {
            store_multipliers(&mut multipliers, &step.row_multipliers);
            if violation <= settings.feasibility_tol {
                status = SqpStatus::Converged;
                break;
            }
            if !stuck_infeasible && penalty < MAX_PENALTY {
                // Nothing left to gain in the objective but still slightly infeasible: weigh
                // feasibility more and go on.
                penalty = (penalty * 10.0).min(MAX_PENALTY);
                continue;
            }
            status = SqpStatus::Infeasible;
            break;
        }

        let mut trial: Vec<f64> = x.iter().zip(&step.d).map(|(a, b)| a + b).collect();
        let trial_values = nlp.row_values(&trial);
        let merit = |obj: f64, viol: f64| obj + penalty * viol;
        let mut ratio = (merit(objective, violation)
            - merit(dot(&c, &trial), worst_violation(&trial_values)))
            / model_decrease;
        let mut d = step.d.clone();
        if ratio < 0.75 {
            // Second-order correction (Fletcher): re-solve with the constraint values at the
            // trial point, linearised back to x. It removes the curvature error that would
            // otherwise reject good steps (the Maratos effect) and stall the trust region.
            // Each further correction starts from the last corrected point.
            let mut base_d = d.clone();
            let mut base_values = trial_values;
            // A correction's QP differs from the one it corrects only in the rows' values, so
            // it starts from that one's active set (the region's is an iteration older).
            let mut soc_hint = step.active.clone();
            // For the same reason its QP starts from that one's factors.
            let mut soc_factors = step.factors.take();
            for round in 0..settings.second_order_corrections {
                let mut corrected = vec![0.0; rows.values.len()];
                rows.products(&base_d, &mut corrected);
                for (c, v) in corrected.iter_mut().zip(&base_values) {
                    *c = v - *c;
                }
                let soc_region = Region {
                    hint: &soc_hint,
                    factors: soc_factors.as_ref(),
                    ..region
                };
                // The corrected rows share the iterate's gradients: swap their values in for
                // the solve instead of copying every gradient.
                std::mem::swap(&mut rows.values, &mut corrected);
                let soc = solve_subproblem(&soc_region, &rows, &step.working);
                std::mem::swap(&mut rows.values, &mut corrected);
                let Some(soc) = soc else {
                    break;
                };
                let soc_trial: Vec<f64> = x.iter().zip(&soc.d).map(|(a, b)| a + b).collect();
                let soc_values = nlp.row_values(&soc_trial);
                let soc_ratio = (merit(objective, violation)
                    - merit(dot(&c, &soc_trial), worst_violation(&soc_values)))
                    / model_decrease;
                if soc_ratio > ratio && (round == 0 || soc_ratio > ACCEPT_RATIO) {
                    ratio = soc_ratio;
                    trial = soc_trial;
                    d = soc.d.clone();
                }
                if ratio > ACCEPT_RATIO {
                    break;
                }
                base_d = soc.d;
                base_values = soc_values;
                soc_hint = soc.active;
                soc_factors = soc.factors;
            }
        }
        hint = step.active.clone();
        let accept = ratio > ACCEPT_RATIO;
        // Gradients only at the chosen trial point: every row's at the next iterate, only the
        // multiplied rows' for the curvature pair of a rejected step.
        let trial_rows = accept.then(|| nlp.rows(&trial));
        let trial_gradients = if accept {
            Vec::new()
        } else {
            let multiplied: Vec<usize> = step.row_multipliers.iter().map(|&(i, _)| i).collect();
            nlp.row_gradients(&trial, &multiplied)
        };
        // Damped BFGS on the Lagrangian gradient difference (the objective is linear, so only
        // the constraint curvature enters). Rejected steps carry curvature information too.
        let mut y = vec![0.0; n];
        for (k, &(row, m)) in step.row_multipliers.iter().enumerate() {
            let added = match &trial_rows {
                Some(trial_rows) if row < trial_rows.values.len() => {
                    for (j, g) in trial_rows.gradient(row).iter() {
                        y[j] += m * g;
                    }
                    true
                }
                Some(_) => false,
                None => match trial_gradients.get(k) {
                    Some(Some(gradient)) => {
                        for &(j, g) in gradient {
                            y[j] += m * g;
                        }
                        true
                    }
                    _ => false,
                },
            };
            if added {
                for (j, g) in rows.gradient(row).iter() {
                    y[j] -= m * g;
                }
            }
        }
        if !scaled_initial_hessian {
            // Shanno-Phua: size the initial matrix from the first curvature pair.
            let yy: f64 = y.iter().map(|v| v * v).sum();
            let sy: f64 = d.iter().zip(&y).map(|(a, b)| a * b).sum();
            if sy > 1e-14 {
                hessian = DenseSym::scaled_identity(n, (yy / sy).clamp(1e-6, 1e6));
                scaled_initial_hessian = true;
            }
        }
        hessian.damped_bfgs_update(&d, &y);
        if inside_region {
            if ratio > 1.5 {
                curvature_share = (curvature_share * 0.5).max(1e-3);
            } else if ratio < 0.5 {
                curvature_share = (curvature_share * 4.0).min(1.0);
            }
        }
        if let Some(trial_rows) = trial_rows {
            let trial_objective = dot(&c, &trial);
            let trial_violation = violation_of(&trial_rows);
            x = trial;
            rows = trial_rows;
            hessian_fresh = false;
            // Between evaluations (the first accepted step evaluates) the damped-BFGS update
            // above carries the curvature.
            if accepted % settings.hessian_interval.max(1) == 0 {
                if let Some(exact) = nlp
                    .lagrangian_hessian(&x, &step.row_multipliers)
                    .filter(|h| h.iter().all(|v| v.is_finite()))
                {
                    hessian = model_hessian(n, exact, hessian_floor);
                    hessian.scale(curvature_share);
                }
            }
            accepted += 1;
            store_multipliers(&mut multipliers, &step.row_multipliers);
            if ratio > 0.75 && step_norm > 0.9 * radius {
                radius = (radius * 2.0).min(settings.max_radius);
            }
            // Converged when the last few accepted feasible steps together barely moved the
            // objective (the tail of a trust-region SQP on many sampled constraints is slow).
            if trial_violation <= settings.feasibility_tol {
                history.push(trial_objective);
                // Back at a feasible point, a penalty raised during restoration only makes
                // every step's small linearisation error cost more than its gain, and the
                // region stalls (a warm re-solve of example1-quick took 178 iterations at
                // μ = 10). Twice the multipliers' sum keeps the penalty exact.
                let multiplier_sum: f64 = step.row_multipliers.iter().map(|(_, m)| m).sum();
                penalty = penalty.min(settings.initial_penalty.max(2.0 * multiplier_sum));
            } else {
                history.clear();
            }
            if history.len() > STALL_WINDOW {
                let then = history[history.len() - 1 - STALL_WINDOW];
                let change = (then - trial_objective).abs() / (1.0 + then.abs());
                if change < settings.optimality_tol * STALL_WINDOW as f64 {
                    status = SqpStatus::Converged;
                    break;
                }
            }
        } else {
            radius = 0.25 * step_norm.min(radius);
            if radius < 1e-9 {
                status = if violation <= settings.feasibility_tol {
                    SqpStatus::Converged
                } else {
                    SqpStatus::Infeasible
                };
                break;
            }
        }
    }
    let violation = violation_of(&rows);
    SqpResult {
        status,
        x,
        best_feasible: best_feasible.map(|(_, x)| x),
        iterations: iteration,
        violation,
        multipliers,
        active: hint,
    }
}

/// `max(0, max_i g_i)`: the worst violation of rows with these values (NaN counts as the worst).
fn worst_violation(values: &[f64]) -> f64 {
    values
        .iter()
        .map(|&v| if v.is_nan() { f64::INFINITY } else { v })
        .fold(0.0, f64::max)
}

/// The curvature model from an exact Lagrangian Hessian: [`convexify`]d, then every eigenvalue
/// raised by `floor` or by [`RELATIVE_CURVATURE_FLOOR`] times the largest diagonal entry,
/// whichever is more.
fn model_hessian(n: usize, exact: Vec<f64>, floor: f64) -> DenseSym {
    let convex = convexify(n, exact);
    let largest = (0..n).map(|i| convex[i * n + i]).fold(0.0_f64, f64::max);
    DenseSym::from_dense(n, convex, floor.max(RELATIVE_CURVATURE_FLOOR * largest))
}

/// A positive semi-definite matrix from the (possibly indefinite) Lagrangian Hessian `h`: its
/// negative eigenvalues clipped to zero, so that every subproblem stays convex. (Clipping the
/// whole Lagrangian, not each sample's part, keeps the cancellations between samples.)
fn convexify(n: usize, h: Vec<f64>) -> Vec<f64> {
    let matrix = || nalgebra::DMatrix::from_row_slice(n, n, &h);
    let mut eig = nalgebra::SymmetricEigen::new(matrix());
    let mut shift = 0.0;
    if eig.eigenvalues.iter().any(|e| !e.is_finite()) {
        // nalgebra's QR iteration can underflow to NaN on sparse matrices (an arrowhead with
        // a zero diagonal does it); the shifted matrix has the same eigenvectors and none.
        shift = h.iter().fold(0.0_f64, |m, v| m.max(v.abs())) + f64::MIN_POSITIVE;
        eig = nalgebra::SymmetricEigen::new(
            matrix() + nalgebra::DMatrix::<f64>::identity(n, n) * shift,
        );
    }
    let eigenvalues = eig.eigenvalues.map(|e| e - shift);
    if eigenvalues.iter().all(|&e| e >= 0.0) {
        return h;
    }
    let clipped = eigenvalues.map(|e| e.max(0.0));
    // V·diag(clipped) by scaling V's columns: the same bits as the product with the dense
    // diagonal matrix (each entry one non-zero term), without an n³ multiplication.
    let mut scaled = eig.eigenvectors.clone();
    for (mut column, &e) in scaled.column_iter_mut().zip(clipped.iter()) {
        column *= e;
    }
    let psd = scaled * eig.eigenvectors.transpose();
    let mut out = vec![0.0; n * n];
    for r in 0..n {
        for c in 0..n {
            out[r * n + c] = 0.5 * (psd[(r, c)] + psd[(c, r)]);
        }
    }
    out
}

/// Per row, `Σ_j |∂g/∂x_j| · scaling_j`: the most the row's linearisation can move in a trust
/// region of unit radius. A subproblem and its second-order corrections share it (the same
/// gradients and scaling), so it is formed once per iterate.
fn unit_reach(rows: &Rows, scaling: &[f64]) -> Vec<f64> {
    (0..rows.values.len())
        .map(|i| {
            rows.gradient(i)
                .iter()
                .map(|(j, v)| v.abs() * scaling.get(j).copied().unwrap_or(1.0))
                .sum::<f64>()
        })
        .collect()
}

/// Per-variable trust-region scaling: variables that move the near-active constraints strongly
/// get a proportionally smaller box, so that one sensitive variable does not cap every step.
fn region_scaling(rows: &Rows, n: usize) -> Vec<f64> {
    let mut norms = vec![0.0_f64; n];
    for (i, &g) in rows.values.iter().enumerate() {
        if g < -0.2 {
            continue;
        }
        for (j, v) in rows.gradient(i).iter() {
            if j < n {
                norms[j] = norms[j].max(v.abs());
            }
        }
    }
    let mut sorted: Vec<f64> = norms.iter().copied().filter(|v| *v > 0.0).collect();
    if sorted.is_empty() {
        return vec![1.0; n];
    }
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    norms
        .iter()
        .map(|&c| {
            if c > 0.0 {
                (median / c).clamp(0.05, 20.0)
            } else {
                20.0
            }
        })
        .collect()
}

fn store_multipliers(all: &mut [f64], sparse: &[(usize, f64)]) {
    all.iter_mut().for_each(|m| *m = 0.0);
    for &(i, m) in sparse {
        if let Some(slot) = all.get_mut(i) {
            *slot = m;
        }
    }
}

struct Step {
    d: Vec<f64>,
    slack: f64,
    /// Multipliers of the nonlinear rows in the subproblem: (row index, multiplier ≥ 0).
    row_multipliers: Vec<(usize, f64)>,
    /// The rows the last QP held, sorted (a second-order correction starts from them).
    working: Vec<usize>,
    /// The constraints active at the step (where the solver reports them).
    active: ActiveHint,
    /// The factors of its hard QP's active-set solve, for a QP that differs from it only in
    /// the right-hand sides or by added rows (see [`Factorization`]).
    factors: Option<Factorization>,
}

/// The constraints active at a subproblem's solution, by their indices in the NLP: the next
/// subproblem's active-set solve starts from them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ActiveHint {
    /// Nonlinear rows (indices into [`Rows`]).
    pub rows: Vec<usize>,
    /// Linear rows (indices into [`Nlp::linear_rows`]).
    pub linear: Vec<usize>,
    /// Step components at their upper bound (trust region or variable bound).
    pub upper: Vec<usize>,
    /// Step components at their lower bound.
    pub lower: Vec<usize>,
}

impl ActiveHint {
    /// A hint of the rows alone: those with a multiplier (an interior-point solution names no
    /// bounds as active).
    fn of_rows(row_multipliers: &[(usize, f64)]) -> Self {
        Self {
            rows: row_multipliers.iter().map(|&(i, _)| i).collect(),
            ..Self::default()
        }
    }
}

/// Rows farther from activity than this share of their trust-region reach start outside the
/// working set of the subproblem; they join it only if the step would violate them.
const WORKING_SET_REACH: f64 = 0.02;
/// Most re-solves of one subproblem while its working set grows.
const WORKING_SET_ROUNDS: usize = 8;

/// What a trust-region subproblem at one iterate is made of, besides its rows.
struct Region<'a> {
    nlp: &'a dyn Nlp,
    /// The iterate.
    x: &'a [f64],
    hessian: &'a DenseSym,
    radius: f64,
    /// Per-variable share of the radius (see [`region_scaling`]).
    scaling: &'a [f64],
    /// Per row, how far the row can move per unit of radius (see [`unit_reach`]).
    reach: &'a [f64],
    /// The elastic slack's weight μ.
    penalty: f64,
    lo: &'a [f64],
    hi: &'a [f64],
    qp_solver: QpSolver,
    /// Where the subproblem's active-set solve starts.
    hint: &'a ActiveHint,
    /// Factors to start the active-set solve from, where they fit its QP.
    factors: Option<&'a Factorization>,
}

impl Region<'_> {
    /// Bounds `(lower, upper)` of step component `j`: the trust region within the variable's
    /// bounds (0 is always inside: the iterate satisfies its bounds).
    fn step_bounds(&self, j: usize) -> (f64, f64) {
        let r = self.radius * self.scaling[j];
        let upper = (self.hi[j] - self.x[j]).min(r).max(0.0);
        let lower = (self.lo[j] - self.x[j]).max(-r).min(0.0);
        (lower, upper)
    }

    /// Right-hand side of the linear row `a (x + d) ≤ b` as a row on the step: `a d ≤ b − a x`
    /// (at least 0: the iterate satisfies its linear rows).
    fn linear_step_rhs(&self, a: &[(usize, f64)], rhs: f64) -> f64 {
        let ax: f64 = a.iter().map(|&(j, v)| v * self.x[j]).sum();
        (rhs - ax).max(0.0)
    }
}

/// Solves the trust-region QP subproblem by constraint generation: a QP over the rows likely to
/// be active (and the `seed` rows), re-solved with any row the step violates, until none is.
/// Interior-point cost grows with the rows, and at most a few dozen of the hundreds of sampled
/// rows are ever near activity.
fn solve_subproblem(region: &Region, rows: &Rows, seed: &[usize]) -> Option<Step> {
    let Region { x, radius, .. } = *region;
    // Rows that can become active within the trust region, and how near they are.
    let mut candidates = Vec::new();
    let mut working = Vec::new();
    for (i, (&g, &unit_reach)) in rows.values.iter().zip(region.reach).enumerate() {
        let reach = unit_reach * radius;
        if g + reach < -1e-9 {
            continue;
        }
        if g + WORKING_SET_REACH * reach >= 0.0 || seed.binary_search(&i).is_ok() {
            working.push(i);
        } else {
            candidates.push(i);
        }
    }
    let n = x.len();
    // A re-solve with more rows starts from the last solve's factors (the first from the
    // region's, if any).
    let solve_round = |working: &[usize], hint: &ActiveHint, factors: Option<&Factorization>| {
        let round = Region {
            factors: factors.or(region.factors),
            ..*region
        };
        solve_qp(&round, rows, working, hint)
    };
    let mut hint = region.hint.clone();
    let mut factors: Option<Factorization> = None;
    for _ in 0..WORKING_SET_ROUNDS {
        let mut step = solve_round(&working, &hint, factors.as_ref())?;
        hint = step.active.clone();
        let tolerance = 1e-9 * (1.0 + step.slack);
        let before = candidates.len();
        candidates.retain(|&i| {
            let linear = rows.values[i] + rows.gradient(i).dot(&step.d[..n]);
            if linear > step.slack + tolerance {
                working.push(i);
                false
            } else {
                true
            }
        });
        if candidates.len() == before {
            working.sort_unstable();
            return Some(Step { working, ..step });
        }
        factors = step.factors.take();
    }
    // Still growing after every round: solve once with every candidate.
    working.extend(candidates);
    working.sort_unstable();
    let step = solve_round(&working, &hint, factors.as_ref())?;
    Some(Step { working, ..step })
}

/// One QP over the nonlinear rows `kept` (indices into `rows`), by the solvers `qp_solver`
/// names (see [`QpSolver`]); the active-set solve starts from `hint`.
fn solve_qp(region: &Region, rows: &Rows, kept: &[usize], hint: &ActiveHint) -> Option<Step> {
    match region.qp_solver {
        QpSolver::Dense => solve_qp_dense(region, rows, kept, Some(hint))
            .or_else(|| solve_qp_clarabel(region, rows, kept)),
        QpSolver::InteriorPoint => solve_qp_dense(region, rows, kept, None)
            .or_else(|| solve_qp_clarabel(region, rows, kept)),
        QpSolver::Clarabel => solve_qp_clarabel(region, rows, kept),
    }
}

/// The subproblem with dense rows: the `kept` nonlinear rows, then the linear ones; the trust
/// region and the variable bounds as bounds.
///
/// It is first solved with every row hard (no elastic slack) by the dual active-set method,
/// which is exact and cheap at the vertex-like points the SQP ends at. Where that QP is
/// infeasible, the elastic QP goes to the same method (with a little curvature on the slack);
/// where its row multipliers sum to more than the penalty (so that the elastic problem would
/// relax the rows), or either active-set solve fails, it goes to the interior-point method.
fn solve_qp_dense(
    region: &Region,
    rows: &Rows,
    kept: &[usize],
    hint: Option<&ActiveHint>,
) -> Option<Step> {
    let Region {
        nlp,
        x,
        hessian,
        penalty,
        ..
    } = *region;
    let n = x.len();
    let linear = nlp.linear_rows();
    let m = kept.len() + linear.len();
    // Rows over the step; the elastic QP's, with a last column for the slack, are built from
    // them only where it is solved (most subproblems end with the hard QP).
    let mut hard = vec![0.0; m * n];
    let mut h = Vec::with_capacity(m);
    for (r, &i) in kept.iter().enumerate() {
        let row = &mut hard[r * n..(r + 1) * n];
        for (j, v) in rows.gradient(i).iter() {
            row[j] += v;
        }
        h.push(-rows.values[i]);
    }
    for (r, (a, rhs)) in linear.iter().enumerate() {
        let row = &mut hard[(kept.len() + r) * n..(kept.len() + r + 1) * n];
        for &(j, v) in a {
            row[j] += v;
        }
        h.push(region.linear_step_rhs(a, *rhs));
    }
    let (mut lower, mut upper): (Vec<f64>, Vec<f64>) =
        (0..n).map(|j| region.step_bounds(j)).unzip();
    let q = nlp.objective();
    // The hint in the QP's own indices.
    let guess = hint.map(|hint| local_guess(hint, kept, rows.values.len()));
    // Whether the elastic QP goes to the active-set method too: where the hard QP is
    // infeasible. Where the hard solve failed numerically the elastic one fails as well (21
    // of 24 times on example1-fine, at several milliseconds each).
    let mut elastic_active_set = false;

    if let Some(guess) = &guess {
        let hard_qp = super::qp::Qp {
            hessian: &hessian.a,
            linear: q,
            rows: &hard,
            rhs: &h,
            lower: &lower,
            upper: &upper,
        };
        match super::active_set::solve_with_factors(&hard_qp, guess, region.factors) {
            Ok((solution, active, factors)) => {
                let z = &solution.row_multipliers[..kept.len()];
                if z.iter().sum::<f64>() <= penalty {
                    let step = active_set_step(solution, active, kept, n);
                    return Some(Step { factors, ..step });
                }
            }
            Err(super::qp::QpError::Infeasible) => elastic_active_set = true,
            Err(_) => {}
        }
    }

    let width = n + 1;
    let mut g = vec![0.0; m * width];
    for r in 0..m {
        g[r * width..r * width + n].copy_from_slice(&hard[r * n..(r + 1) * n]);
        if r < kept.len() {
            g[r * width + n] = -1.0;
        }
    }
    lower.push(0.0);
    upper.push(f64::INFINITY);
    let mut p = vec![0.0; width * width];
    for i in 0..n {
        p[i * width..i * width + n].copy_from_slice(&hessian.a[i * n..(i + 1) * n]);
    }
    let mut q = q.to_vec();
    q.push(penalty);
    let qp = super::qp::Qp {
        hessian: &p,
        linear: &q,
        rows: &g,
        rhs: &h,
        lower: &lower,
        upper: &upper,
    };
    if let Some(guess) = guess.filter(|_| elastic_active_set) {
        // ε s² adds ε s to the penalty's weight: at most 1 % of it for slacks up to the
        // larger of today's violation and 1 % (rows are normalised to their limits). The floor
        // keeps the curvature within the model's own range (see `hessian_floor`).
        let violation = kept.iter().map(|&i| rows.values[i]).fold(0.0_f64, f64::max);
        let largest = (0..n).map(|i| p[i * width + i]).fold(0.0_f64, f64::max);
        let epsilon = (0.01 * penalty / violation.max(0.01)).max(1e-6 * largest);
        let mut curved = p.clone();
        curved[n * width + n] = epsilon;
        // The curvature makes the step that of the penalty μ + ε s. A proximal correction,
        // ε (s − s₀)² / 2 about the last slack s₀ (the linear term μ − ε s₀), takes the error
        // to ε |s − s₀|; each correction starts from the last active set.
        let mut shifted = q.clone();
        let mut solved = None;
        let mut guess = guess;
        for _ in 0..MAX_PROXIMAL_CORRECTIONS {
            let elastic = super::qp::Qp {
                hessian: &curved,
                linear: &shifted,
                ..qp
            };
            let Ok((solution, active)) = super::active_set::solve(&elastic, &guess) else {
                // An uncorrected answer answers to a penalty up to 1 % off: not kept.
                solved = None;
                break;
            };
            let slack = solution.x[n];
            let previous = penalty - shifted[n];
            let settled = epsilon * (slack - previous).abs() <= PROXIMAL_TOLERANCE * penalty;
            shifted[n] = penalty - epsilon * slack;
            guess = active.clone();
            solved = Some((solution, active));
            if settled {
                break;
            }
        }
        // The slack can gain the objective at most what the trust region allows: beyond that
        // the answer is numerically broken.
        let gain: f64 = (0..n)
            .map(|j| q[j].abs() * lower[j].abs().max(upper[j].abs()))
            .sum();
        let most_slack = (violation + gain / penalty) * (1.0 + 1e-6) + 1e-9;
        if let Some((solution, active)) = solved.filter(|(solution, _)| solution.x[n] <= most_slack)
        {
            return Some(active_set_step(solution, active, kept, n));
        }
    }
    let solution = super::qp::solve(&qp, &super::qp::QpSettings::default()).ok()?;
    let d = solution.x[..n].to_vec();
    let z = &solution.row_multipliers[..kept.len()];
    let row_multipliers = significant_multipliers(kept, z);
    Some(Step {
        d,
        slack: solution.x[n].max(0.0),
        active: ActiveHint::of_rows(&row_multipliers),
        row_multipliers,
        working: kept.to_vec(),
        factors: None,
    })
}

/// Most solves of the elastic QP by the active-set method (one, then proximal corrections).
const MAX_PROXIMAL_CORRECTIONS: usize = 4;
/// The proximal corrections stop once the penalty the step answers to is this close to μ.
const PROXIMAL_TOLERANCE: f64 = 1e-7;

/// `hint` in the indices of the QP over the nonlinear rows `kept` (of `row_count`), then the
/// linear ones.
fn local_guess(hint: &ActiveHint, kept: &[usize], row_count: usize) -> ActiveSet {
    let mut local = vec![usize::MAX; row_count];
    for (r, &i) in kept.iter().enumerate() {
        local[i] = r;
    }
    ActiveSet {
        rows: hint
            .rows
            .iter()
            .filter_map(|&i| local.get(i).copied().filter(|&r| r != usize::MAX))
            .chain(hint.linear.iter().map(|&r| kept.len() + r))
            .collect(),
        upper: hint.upper.clone(),
        lower: hint.lower.clone(),
    }
}

/// The step of an active-set solution of the QP over the nonlinear rows `kept`, then the
/// linear ones; its variables past the `n` of the step are the elastic slack, if any.
fn active_set_step(solution: QpSolution, active: ActiveSet, kept: &[usize], n: usize) -> Step {
    let z = &solution.row_multipliers[..kept.len()];
    let (nonlinear, linear): (Vec<usize>, Vec<usize>) =
        active.rows.iter().partition(|&&r| r < kept.len());
    Step {
        d: solution.x[..n].to_vec(),
        slack: solution.x.get(n).map_or(0.0, |s| s.max(0.0)),
        row_multipliers: significant_multipliers(kept, z),
        working: kept.to_vec(),
        factors: None,
        active: ActiveHint {
            rows: nonlinear.into_iter().map(|r| kept[r]).collect(),
            linear: linear.into_iter().map(|r| r - kept.len()).collect(),
            upper: active.upper.into_iter().filter(|&j| j < n).collect(),
            lower: active.lower.into_iter().filter(|&j| j < n).collect(),
        },
    }
}

/// Interior-point multipliers of inactive rows are tiny but not zero: keep the ones that
/// matter, so that the Lagrangian Hessian is built from the active samples only (the
/// active-set method's are exactly zero off its active set).
fn significant_multipliers(kept: &[usize], z: &[f64]) -> Vec<(usize, f64)> {
    let largest = z.iter().copied().fold(0.0_f64, f64::max);
    kept.iter()
        .zip(z)
        .filter(|(_, &z)| z > 1e-7 * largest && z > 1e-12)
        .map(|(&i, &z)| (i, z))
        .collect()
}

/// The subproblem through Clarabel, every bound a row.
fn solve_qp_clarabel(region: &Region, rows: &Rows, kept: &[usize]) -> Option<Step> {
    let Region {
        nlp,
        x,
        hessian,
        penalty,
        ..
    } = *region;
    let n = x.len();
    let slack = n; // index of the elastic slack variable
    let mut tri_i = Vec::new();
    let mut tri_j = Vec::new();
    let mut tri_v = Vec::new();
    let mut b = Vec::new();
    let mut push_row = |entries: &mut dyn Iterator<Item = (usize, f64)>, rhs: f64| {
        let r = b.len();
        for (j, v) in entries {
            tri_i.push(r);
            tri_j.push(j);
            tri_v.push(v);
        }
        b.push(rhs);
        r
    };
    for &i in kept {
        let mut entries = rows
            .gradient(i)
            .iter()
            .filter(|&(_, v)| v != 0.0)
            .chain(std::iter::once((slack, -1.0)));
        push_row(&mut entries, -rows.values[i]);
    }
    let nonlinear_count = kept.len();
    for (a, rhs) in nlp.linear_rows() {
        let mut entries = a.iter().copied();
        push_row(&mut entries, region.linear_step_rhs(a, *rhs));
    }
    for j in 0..n {
        let (lower, upper) = region.step_bounds(j);
        push_row(&mut std::iter::once((j, 1.0)), upper);
        push_row(&mut std::iter::once((j, -1.0)), -lower);
    }
    push_row(&mut std::iter::once((slack, -1.0)), 0.0);
    let m = b.len();
    let a = csc_from_row_major(m, n + 1, &tri_i, &tri_j, &tri_v);
    let p = hessian.to_csc_upper(n + 1);
    let mut q = nlp.objective().to_vec();
    q.push(penalty);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .max_iter(100)
        .iterative_refinement_enable(false)
        .tol_gap_abs(1e-9)
        .tol_gap_rel(1e-8)
        .tol_feas(1e-9)
        .build()
        .ok()?;
    let cones = [NonnegativeConeT(m)];
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        _ => return None,
    }
    let sol = &solver.solution;
    let d = sol.x[..n].to_vec();
    if d.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let row_multipliers = significant_multipliers(kept, &sol.z[..nonlinear_count]);
    Some(Step {
        d,
        slack: sol.x[n].max(0.0),
        active: ActiveHint::of_rows(&row_multipliers),
        row_multipliers,
        working: kept.to_vec(),
        factors: None,
    })
}

/// A compressed-column matrix from entries pushed in row order (`rows` non-decreasing): a
/// counting sort by column keeps each column's rows in order, which is the matrix
/// `CscMatrix::new_from_triplets` builds, without its comparison sort (a few per cent of a
/// solve, at a few thousand entries per QP).
fn csc_from_row_major(
    m: usize,
    n: usize,
    rows: &[usize],
    cols: &[usize],
    values: &[f64],
) -> CscMatrix<f64> {
    let mut colptr = vec![0; n + 1];
    for &j in cols {
        colptr[j + 1] += 1;
    }
    for j in 0..n {
        colptr[j + 1] += colptr[j];
    }
    let mut next = colptr.clone();
    let mut rowval = vec![0; values.len()];
    let mut nzval = vec![0.0; values.len()];
    for ((&i, &j), &v) in rows.iter().zip(cols).zip(values) {
        rowval[next[j]] = i;
        nzval[next[j]] = v;
        next[j] += 1;
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// A dense symmetric positive-definite matrix (the Hessian approximation).
#[derive(Debug, Clone)]
struct DenseSym {
    n: usize,
    a: Vec<f64>,
}

/// Whether an interior QP step `d` is small only because the curvature model `B` is inflated:
/// the Lagrangian gradient it leaves, `B d`, is not small against the objective's gradient.
fn curvature_is_inflated(hessian: &DenseSym, d: &[f64], objective: &[f64]) -> bool {
    max_abs(&hessian.mul(d)) > KKT_RESIDUAL_MAX * max_abs(objective).max(f64::MIN_POSITIVE)
}

/// Largest absolute entry (0 for an empty slice).
fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

impl DenseSym {
    fn scaled_identity(n: usize, scale: f64) -> Self {
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            a[i * n + i] = scale;
        }
        Self { n, a }
    }

    /// A matrix from dense row-major data, with `floor` added on the diagonal.
    fn from_dense(n: usize, mut a: Vec<f64>, floor: f64) -> Self {
        for i in 0..n {
            a[i * n + i] += floor;
        }
        Self { n, a }
    }

    fn scale(&mut self, factor: f64) {
        self.a.iter_mut().for_each(|v| *v *= factor);
    }

    fn mul(&self, v: &[f64]) -> Vec<f64> {
        (0..self.n)
            .map(|i| {
                self.a[i * self.n..(i + 1) * self.n]
                    .iter()
                    .zip(v)
                    .map(|(a, b)| a * b)
                    .sum()
            })
            .collect()
    }

    fn quad(&self, v: &[f64]) -> f64 {
        self.mul(v).iter().zip(v).map(|(a, b)| a * b).sum()
    }

    /// Powell's damped BFGS update: keeps the matrix positive definite.
    fn damped_bfgs_update(&mut self, s: &[f64], y: &[f64]) {
        // A trial point outside the model's domain (a NaN row) teaches nothing, and one NaN
        // would poison every later subproblem.
        if s.iter().chain(y).any(|v| !v.is_finite()) {
            return;
        }
        let bs = self.mul(s);
        let sbs: f64 = s.iter().zip(&bs).map(|(a, b)| a * b).sum();
        if sbs <= 1e-16 {
            return;
        }
        let sy: f64 = s.iter().zip(y).map(|(a, b)| a * b).sum();
        let theta = if sy >= 0.2 * sbs {
            1.0
        } else {
            0.8 * sbs / (sbs - sy)
        };
        let r: Vec<f64> = y
            .iter()
            .zip(&bs)
            .map(|(yi, bi)| theta * yi + (1.0 - theta) * bi)
            .collect();
        let sr: f64 = s.iter().zip(&r).map(|(a, b)| a * b).sum();
        if sr <= 1e-16 {
            return;
        }
        let n = self.n;
        for i in 0..n {
            for j in 0..n {
                self.a[i * n + j] += -bs[i] * bs[j] / sbs + r[i] * r[j] / sr;
            }
        }
    }

    /// Upper triangle as a CSC matrix of size `size` (extra rows/columns are zero).
    fn to_csc_upper(&self, size: usize) -> CscMatrix<f64> {
        let n = self.n;
        let mut colptr = Vec::with_capacity(size + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        colptr.push(0);
        for j in 0..size {
            if j < n {
                for i in 0..=j {
                    let v = self.a[i * n + j];
                    if v != 0.0 {
                        rowval.push(i);
                        nzval.push(v);
                    }
                }
            }
            colptr.push(rowval.len());
        }
        CscMatrix::new(size, size, colptr, rowval, nzval)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Minimise x + y subject to x² + y² ≤ 1: optimum (−1/√2, −1/√2).
    struct Disk {
        lo: Vec<f64>,
        hi: Vec<f64>,
        linear: Vec<(Vec<(usize, f64)>, f64)>,
    }

    impl Nlp for Disk {
        fn dimension(&self) -> usize {
            2
        }
        fn objective(&self) -> &[f64] {
            &[1.0, 1.0]
        }
        fn bounds(&self) -> (&[f64], &[f64]) {
            (&self.lo, &self.hi)
        }
        fn linear_rows(&self) -> &[(Vec<(usize, f64)>, f64)] {
            &self.linear
        }
        fn rows(&self, x: &[f64]) -> Rows {
            let mut r = Rows::with_capacity(1, 2);
            r.push(
                x[0] * x[0] + x[1] * x[1] - 1.0,
                [(0, 2.0 * x[0]), (1, 2.0 * x[1])],
            );
            r
        }
    }

    fn disk(linear: Vec<(Vec<(usize, f64)>, f64)>) -> Disk {
        Disk {
            lo: vec![-10.0; 2],
            hi: vec![10.0; 2],
            linear,
        }
    }

    #[test]
    fn solves_a_curved_problem_from_an_infeasible_start() {
        let problem = disk(vec![]);
        let r = solve(
            &problem,
            &[3.0, 0.5],
            &SqpSettings::default(),
            None,
            &mut |_| {},
        );
        assert_eq!(r.status, SqpStatus::Converged, "{r:?}");
        let s = -std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (r.x[0] - s).abs() < 1e-5 && (r.x[1] - s).abs() < 1e-5,
            "{r:?}"
        );
    }

    /// [`Disk`] with its exact Lagrangian Hessian (`2 Σm · I`), counting the evaluations.
    struct CountingDisk {
        disk: Disk,
        evaluations: std::cell::Cell<usize>,
    }

    impl Nlp for CountingDisk {
        fn dimension(&self) -> usize {
            self.disk.dimension()
        }
        fn objective(&self) -> &[f64] {
            self.disk.objective()
        }
        fn bounds(&self) -> (&[f64], &[f64]) {
            self.disk.bounds()
        }
        fn linear_rows(&self) -> &[(Vec<(usize, f64)>, f64)] {
            self.disk.linear_rows()
        }
        fn rows(&self, x: &[f64]) -> Rows {
            self.disk.rows(x)
        }
        fn lagrangian_hessian(&self, _x: &[f64], multipliers: &[(usize, f64)]) -> Option<Vec<f64>> {
            self.evaluations.set(self.evaluations.get() + 1);
            let m: f64 = multipliers.iter().map(|(_, m)| m).sum();
            Some(vec![2.0 * m, 0.0, 0.0, 2.0 * m])
        }
    }

    #[test]
    fn the_hessian_interval_skips_evaluations_and_keeps_the_optimum() {
        let run = |interval: usize| {
            let problem = CountingDisk {
                disk: disk(vec![]),
                evaluations: std::cell::Cell::new(0),
            };
            let settings = SqpSettings {
                hessian_interval: interval,
                ..SqpSettings::default()
            };
            let r = solve(&problem, &[3.0, 0.5], &settings, None, &mut |_| {});
            assert_eq!(r.status, SqpStatus::Converged, "{interval}: {r:?}");
            // The objective is what the stall test judges; along the circle it is flat to
            // second order, so the point itself is held more loosely.
            let objective = r.x[0] + r.x[1];
            assert!(
                (objective + std::f64::consts::SQRT_2).abs() < 1e-6,
                "{interval}: {r:?}"
            );
            let s = -std::f64::consts::FRAC_1_SQRT_2;
            assert!(
                (r.x[0] - s).abs() < 1e-3 && (r.x[1] - s).abs() < 1e-3,
                "{interval}: {r:?}"
            );
            (problem.evaluations.get(), r.iterations)
        };
        let (every, iterations) = run(1);
        assert!(every >= 3, "{every} evaluations in {iterations} iterations");
        let (third, iterations) = run(3);
        // The first accepted step evaluates, then every third: at most ⌈accepted / 3⌉.
        assert!(
            third >= 1 && third <= iterations.div_ceil(3),
            "{third} evaluations in {iterations} iterations"
        );
    }

    #[test]
    fn inflated_curvature_is_told_from_a_stationary_point() {
        let c = [1.0, 0.0];
        // A huge model leaves the objective's whole gradient unbalanced at a tiny step.
        let inflated = DenseSym::scaled_identity(2, 1e6);
        let tiny = [-1e-6, 0.0];
        assert!(curvature_is_inflated(&inflated, &tiny, &c));
        // At a KKT point the rows' multipliers balance c, and the remaining step is tiny
        // against moderate curvature.
        let moderate = DenseSym::scaled_identity(2, 10.0);
        assert!(!curvature_is_inflated(&moderate, &[1e-6, -2e-6], &c));
        assert!(!curvature_is_inflated(&inflated, &[0.0, 0.0], &[0.0, 0.0]));
    }

    #[test]
    fn row_major_entries_make_the_triplet_matrix() {
        let rows = [0, 0, 1, 2, 2, 2, 4];
        let cols = [1, 3, 0, 0, 1, 3, 2];
        let values = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        let ours = csc_from_row_major(5, 4, &rows, &cols, &values);
        let theirs =
            CscMatrix::new_from_triplets(5, 4, rows.to_vec(), cols.to_vec(), values.to_vec());
        assert_eq!(
            (&ours.colptr, &ours.rowval, &ours.nzval),
            (&theirs.colptr, &theirs.rowval, &theirs.nzval)
        );
    }

    #[test]
    fn respects_linear_rows() {
        // Add x ≥ 0 (−x ≤ 0): optimum (0, −1).
        let problem = disk(vec![(vec![(0, -1.0)], 0.0)]);
        let r = solve(
            &problem,
            &[0.5, 0.5],
            &SqpSettings::default(),
            None,
            &mut |_| {},
        );
        assert_eq!(r.status, SqpStatus::Converged);
        assert!(
            r.x[0].abs() < 1e-6 && (r.x[1] + 1.0).abs() < 1e-5,
            "{:?}",
            r.x
        );
    }

    #[test]
    fn reports_infeasibility() {
        // x ≥ 2 and x² + y² ≤ 1 cannot both hold.
        let problem = disk(vec![(vec![(0, -1.0)], -2.0)]);
        let r = solve(
            &problem,
            &[2.0, 0.0],
            &SqpSettings::default(),
            None,
            &mut |_| {},
        );
        assert_eq!(r.status, SqpStatus::Infeasible, "{r:?}");
        assert!(r.best_feasible.is_none());
    }

    /// Minimise x + y inside a polygon of many tangent rows around the unit disk (nonlinear
    /// rows in name only), so that most rows are far from the step.
    struct Polygon {
        lo: Vec<f64>,
        hi: Vec<f64>,
        sides: usize,
    }

    impl Nlp for Polygon {
        fn dimension(&self) -> usize {
            2
        }
        fn objective(&self) -> &[f64] {
            &[1.0, 1.0]
        }
        fn bounds(&self) -> (&[f64], &[f64]) {
            (&self.lo, &self.hi)
        }
        fn linear_rows(&self) -> &[(Vec<(usize, f64)>, f64)] {
            &[]
        }
        fn rows(&self, x: &[f64]) -> Rows {
            let mut r = Rows::with_capacity(self.sides, 2 * self.sides);
            for k in 0..self.sides {
                let a = 2.0 * std::f64::consts::PI * k as f64 / self.sides as f64;
                let (c, s) = (a.cos(), a.sin());
                r.push(c * x[0] + s * x[1] - 1.0, [(0, c), (1, s)]);
            }
            r
        }
    }

    /// The working-set subproblem gives the step of the QP with every row in it.
    #[test]
    fn constraint_generation_matches_the_full_subproblem() {
        let problem = Polygon {
            lo: vec![-10.0; 2],
            hi: vec![10.0; 2],
            sides: 400,
        };
        let x = [0.3, -0.2];
        let rows = problem.rows(&x);
        let hessian = DenseSym::scaled_identity(2, 0.05);
        let scaling = [1.0, 1.0];
        let reach = unit_reach(&rows, &scaling);
        let (lo, hi) = problem.bounds();
        for radius in [0.05, 0.5, 3.0] {
            let region = Region {
                nlp: &problem,
                x: &x,
                hessian: &hessian,
                radius,
                scaling: &scaling,
                reach: &reach,
                penalty: 1.0,
                lo,
                hi,
                qp_solver: QpSolver::Dense,
                hint: &ActiveHint::default(),
                factors: None,
            };
            let all: Vec<usize> = (0..rows.values.len()).collect();
            let full = solve_qp(&region, &rows, &all, &ActiveHint::default()).expect("full QP");
            let generated = solve_subproblem(&region, &rows, &[]).expect("working-set QP");
            for (a, b) in full.d.iter().zip(&generated.d) {
                assert!(
                    (a - b).abs() < 1e-6,
                    "radius {radius}: {:?} vs {:?}",
                    full.d,
                    generated.d
                );
            }
            // The binding rows are the same and few.
            assert!(
                generated.row_multipliers.len() <= 4,
                "{:?}",
                generated.row_multipliers
            );
        }
    }

    /// The dense interior-point QP and Clarabel give the same step, slack and multipliers, from
    /// a feasible point and from one outside the polygon (where the elastic slack is positive).
    #[test]
    fn dense_and_clarabel_subproblems_agree() {
        let problem = Polygon {
            lo: vec![-10.0; 2],
            hi: vec![0.4, 10.0],
            sides: 60,
        };
        let hessian = DenseSym::from_dense(2, vec![0.3, 0.1, 0.1, 0.05], 0.0);
        let scaling = [1.0, 0.5];
        let (lo, hi) = problem.bounds();
        for x in [[0.3, -0.2], [0.4, 1.6]] {
            let rows = problem.rows(&x);
            let reach = unit_reach(&rows, &scaling);
            for (radius, penalty) in [(0.05, 1.0), (0.5, 10.0), (3.0, 1.0)] {
                let region = Region {
                    nlp: &problem,
                    x: &x,
                    hessian: &hessian,
                    radius,
                    scaling: &scaling,
                    reach: &reach,
                    penalty,
                    lo,
                    hi,
                    qp_solver: QpSolver::Dense,
                    hint: &ActiveHint::default(),
                    factors: None,
                };
                let all: Vec<usize> = (0..rows.values.len()).collect();
                let dense = solve_qp_dense(&region, &rows, &all, Some(&ActiveHint::default()))
                    .expect("dense QP");
                let clarabel = solve_qp_clarabel(&region, &rows, &all).expect("Clarabel QP");
                let context = format!("x {x:?} radius {radius}");
                for (a, b) in dense.d.iter().zip(&clarabel.d) {
                    assert!(
                        (a - b).abs() < 1e-6,
                        "{context}: {:?} vs {:?}",
                        dense.d,
                        clarabel.d
                    );
                }
                assert!((dense.slack - clarabel.slack).abs() < 1e-6, "{context}");
                let total = |s: &Step| s.row_multipliers.iter().map(|(_, m)| m).sum::<f64>();
                assert!(
                    (total(&dense) - total(&clarabel)).abs() < 1e-5 * (1.0 + total(&clarabel)),
                    "{context}: {:?} vs {:?}",
                    dense.row_multipliers,
                    clarabel.row_multipliers
                );
            }
        }
    }

    /// An arrowhead Hessian (only the duration's row and column set) on which nalgebra's
    /// eigen-solver returns NaN: the clipped matrix must still be finite and right.
    #[test]
    fn convexify_survives_a_sparse_arrowhead() {
        let n = 13;
        let mut h = vec![0.0; n * n];
        for (i, v) in [(0, -0.02912375828169375), (11, 0.029123438912492194)] {
            h[i * n + 12] = v;
            h[12 * n + i] = v;
        }
        h[12 * n + 12] = 0.014981966220758935;
        let out = convexify(n, h.clone());
        assert!(out.iter().all(|v| v.is_finite()), "{out:?}");
        // The reference: this matrix's nonzero part is the 3×3 arrowhead on rows 0, 11, 12.
        let idx = [0, 11, 12];
        let small = nalgebra::DMatrix::from_fn(3, 3, |r, c| h[idx[r] * n + idx[c]]);
        let eig = nalgebra::SymmetricEigen::new(small);
        let clipped = &eig.eigenvectors
            * nalgebra::DMatrix::from_diagonal(&eig.eigenvalues.map(|e| e.max(0.0)))
            * eig.eigenvectors.transpose();
        for r in 0..n {
            for c in 0..n {
                let expected = match (
                    idx.iter().position(|&i| i == r),
                    idx.iter().position(|&i| i == c),
                ) {
                    (Some(a), Some(b)) => clipped[(a, b)],
                    _ => 0.0,
                };
                assert!((out[r * n + c] - expected).abs() < 1e-12, "({r}, {c})");
            }
        }
    }

    #[test]
    fn the_model_hessian_keeps_its_condition_number_bounded() {
        // Eigenvalues 1e5, 0 and −3 in a rotated basis: clipping alone leaves a singular model.
        let n = 3;
        let (c, s) = (0.6_f64, 0.8_f64);
        let basis = nalgebra::Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        let exact =
            basis * nalgebra::Matrix3::from_diagonal(&[1e5, 0.0, -3.0].into()) * basis.transpose();
        let dense: Vec<f64> = (0..n * n).map(|k| exact[(k / n, k % n)]).collect();
        let model = model_hessian(n, dense, 1e-6);
        let matrix = nalgebra::DMatrix::from_row_slice(n, n, &model.a);
        let eigenvalues = nalgebra::SymmetricEigen::new(matrix).eigenvalues;
        let smallest = eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
        let largest = eigenvalues.iter().copied().fold(0.0, f64::max);
        let largest_diagonal = (0..n).map(|i| model.a[i * n + i]).fold(0.0, f64::max);
        assert!(smallest >= 0.99 * RELATIVE_CURVATURE_FLOOR * (largest_diagonal - smallest));
        // The largest diagonal entry is at least the largest eigenvalue over n.
        assert!(
            largest / smallest <= n as f64 / RELATIVE_CURVATURE_FLOOR,
            "{eigenvalues}"
        );
        assert!(largest / smallest > 0.1 / RELATIVE_CURVATURE_FLOOR);
        // The large curvature is kept as it is.
        assert!((largest - 1e5).abs() < 1e-3 * 1e5);
        // A small model keeps the absolute floor.
        let tiny = model_hessian(1, vec![-1.0], 1e-6);
        assert_eq!(tiny.a, vec![1e-6]);
    }

    #[test]
    fn can_be_cancelled_and_observed() {
        let problem = disk(vec![]);
        let flag = AtomicBool::new(true);
        let mut seen = 0;
        let r = solve(
            &problem,
            &[3.0, 0.5],
            &SqpSettings::default(),
            Some(&flag),
            &mut |_| seen += 1,
        );
        assert_eq!(r.status, SqpStatus::Cancelled);
        assert_eq!(seen, 1);
    }
}
