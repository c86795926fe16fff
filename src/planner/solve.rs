//! Planning a whole problem: initial guesses, the SQP, dense re-verification with grid
//! refinement, distinct routes (around obstacles, or to either side of the straight line)
//! solved in parallel, and the honest outcome.

use super::limits::LimitKind;
use super::problem::{sample_limit_values, uniform_grid, Problem, SegmentNlp, SegmentSpec};
use super::routes;
use super::sqp::{self, Nlp, SqpSettings, SqpStatus};
use super::trajectory::{effective_knot_grading, Motion, Path, Segment, Trajectory};
use super::verify::{verify, Failure, Tolerances, Verification};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Settings of a planning run.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSettings {
    /// Settings of each SQP run.
    pub sqp: SqpSettings,
    /// [`SqpSettings::second_order_corrections`] in a warm re-solve (and in the full-size
    /// solve of a continuation, which starts warm, and in every grid refinement round after the
    /// first, which starts at the last round's optimum). A warm start sits next to an optimum
    /// whose limits ride arcs of adjacent samples, where one correction often leaves a step just
    /// over a limit: 3 instead of 1 took 30 edits of example 1 from 995 to 801 iterations and of
    /// example1-quick from 1973 to 1215, T at most 0.1 ms longer; in the refinement rounds (with
    /// [`Self::warm_hessian_interval`]) it took example1-fine from 334 to 187 iterations, the
    /// same T, and 4.3-4.9 s to 2.6-3.1 s (criterion, one thread). The first round of a cold
    /// solve keeps `sqp`'s (1): more there moved example 1 into its other local optimum
    /// (5.9548 s).
    pub warm_second_order_corrections: usize,
    /// [`SqpSettings::hessian_interval`] in a warm re-solve (and in the full-size solve of a
    /// continuation and the refinement rounds after the first). Near the last optimum the
    /// damped-BFGS updates carry the curvature well between evaluations: 3 instead of 1 took
    /// the warm re-solve of example 1 (control point 5 moved 0.5 m) from 64.4 to 47.9 ms
    /// (criterion, one thread) and 26 to 23 iterations, the same T; over 30 edits of example 1
    /// and of example1-quick the mean from 78 to 60 ms and 170 to 138 ms, T within 0.7 ms on
    /// example 1 but up to 0.3 % longer on 4 edits of example1-quick (another local optimum).
    /// The first round of a cold solve keeps `sqp`'s (1): at 3, example1-quick took 77
    /// iterations instead of 43 and example3-free 360 instead of 180, to a worse route
    /// (6.3558 s instead of 6.2906 s).
    pub warm_hessian_interval: usize,
    /// The dense check uses this many times the optimisation grid's samples (at least 10).
    pub verify_factor: usize,
    /// How many times the grid may be refined where the dense check fails.
    pub max_refinements: usize,
    /// Tolerances of the dense check.
    pub tolerances: Tolerances,
    /// Most distinct routes around obstacles to try (free paths only).
    pub max_routes: usize,
    /// Start a free single-segment path without obstacles, given as the straight line, from that
    /// line bowed to either side ([`crate::planner::routes::bowed_paths`]), as two routes, and
    /// keep the better. The straight line can sit between two local optima (example 1 reaches
    /// either, depending on the sample count); the price is about twice the work of a cold
    /// solve (2.7 times the time on one thread, for example 1).
    pub bowed_starts: bool,
    /// Solve routes and segments on several threads.
    pub parallel: bool,
    /// Continuation in the motion profile's size: without a warm start, first solve with this
    /// many free motion control points per segment (fewer than the problem's), then start the
    /// full problem from that solution re-expressed with the full count. Richer profiles started
    /// cold stop in poorer local optima.
    pub coarse_motion_points: Option<usize>,
    /// Where a warm re-solve ends without a verified trajectory, solve cold too and keep the
    /// better. An edit can move the optimum far from the last one; over 36 warm edits of
    /// example1-fine, 6 ended unverified or at a limit, and a cold solve of the same problem
    /// verified 4 of them.
    pub cold_fallback: bool,
    /// In a warm re-solve (and a continuation's full-size solve), the first grid gets samples
    /// so that each of the motion profile's knot spans holds at least this many. On graded
    /// knots the end spans are narrower than the samples' spacing (example1-fine: Nm 28 on 65
    /// samples), and a span without samples leaves its motion coefficients free to drive the
    /// limits far over between the samples (a torque 1282 times its limit): the refinement
    /// rounds then crawl back for hundreds of iterations. 3 took 30 warm edits of example1-fine
    /// from a mean of 1.12 s (worst 4.5 s, 7010 iterations, 3 edits unverified or at the
    /// iteration limit) to 0.44 s (worst 1.4 s, 3157 iterations, every edit verified but the
    /// one pinned below the floor); 1, 2, 4 and 5 did less well. Example 1's edits are
    /// unchanged, example1-quick's 1164 → 1190 iterations. Cold solves keep their uniform first
    /// grid, whose gaps lead example1-fine to its better optimum.
    pub warm_samples_per_knot_span: usize,
}

impl Default for PlanSettings {
    fn default() -> Self {
        Self {
            sqp: SqpSettings::default(),
            warm_second_order_corrections: 3,
            warm_hessian_interval: 3,
            verify_factor: 10,
            max_refinements: 16,
            tolerances: Tolerances::default(),
            max_routes: 6,
            bowed_starts: false,
            parallel: true,
            coarse_motion_points: None,
            cold_fallback: true,
            warm_samples_per_knot_span: 3,
        }
    }
}

/// How planning ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanStatus {
    /// A local optimum that holds every limit on the dense grid.
    Converged,
    /// No feasible trajectory was found; `Plan::binding` names the limit that could not be met.
    Infeasible,
    /// The iteration limit was reached; the trajectory is the best feasible iterate if any.
    IterationLimit,
    /// The time limit was reached; the trajectory is the best feasible iterate if any.
    TimeLimit,
    /// The run was cancelled from another thread.
    Cancelled,
    /// The optimizer converged but the dense check still fails after every refinement.
    NotVerified,
    /// The QP subproblem failed numerically.
    NumericalFailure,
}

impl PlanStatus {
    /// Whether the trajectory is a verified solution.
    pub fn is_success(self) -> bool {
        self == PlanStatus::Converged
    }

    /// Severity order used to combine segment outcomes (higher is worse).
    fn severity(self) -> u8 {
        match self {
            PlanStatus::Converged => 0,
            PlanStatus::NotVerified => 1,
            PlanStatus::IterationLimit => 2,
            PlanStatus::TimeLimit => 3,
            PlanStatus::NumericalFailure => 4,
            PlanStatus::Infeasible => 5,
            PlanStatus::Cancelled => 6,
        }
    }
}

impl std::fmt::Display for PlanStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = match self {
            PlanStatus::Converged => "converged",
            PlanStatus::Infeasible => "infeasible",
            PlanStatus::IterationLimit => "iteration_limit",
            PlanStatus::TimeLimit => "time_limit",
            PlanStatus::Cancelled => "cancelled",
            PlanStatus::NotVerified => "not_verified",
            PlanStatus::NumericalFailure => "numerical_failure",
        };
        f.write_str(s)
    }
}

/// The outcome of planning.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The trajectory (the best one found, whatever the status).
    pub trajectory: Trajectory,
    /// How planning ended.
    pub status: PlanStatus,
    /// SQP iterations over all segments, refinements and routes.
    pub iterations: usize,
    /// Wall-clock time of the whole solve.
    pub solve_time: Duration,
    /// The dense re-verification of `trajectory`.
    pub verification: Verification,
    /// Limits active at the solution (or, when infeasible, the ones that could not be met).
    pub binding: Vec<LimitKind>,
    /// Routes tried (1 without obstacles, unless [`PlanSettings::bowed_starts`]).
    pub routes_tried: usize,
    /// Index of the route kept.
    pub route: usize,
}

/// One observed iterate.
#[derive(Debug, Clone)]
pub struct Progress<'a> {
    /// Route index (0 when there is a single route).
    pub route: usize,
    /// Segment index.
    pub segment: usize,
    /// SQP iteration within the current run.
    pub iteration: usize,
    /// The segment at this iterate.
    pub state: &'a Segment,
    /// Worst normalised constraint violation on the optimisation grid.
    pub violation: f64,
}

/// Cancellation and observation of a run.
#[derive(Clone, Copy, Default)]
pub struct Control<'a> {
    /// Set to true from any thread to stop the run at the next iteration.
    pub cancel: Option<&'a AtomicBool>,
    /// Called with every iterate (from solver threads: it must be `Sync`).
    pub observer: Option<&'a (dyn Fn(&Progress) + Sync)>,
}

impl std::fmt::Debug for Control<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Control")
            .field("cancel", &self.cancel.map(|c| c.load(Ordering::Relaxed)))
            .field("observer", &self.observer.is_some())
            .finish()
    }
}

struct SegmentOutcome {
    segment: Segment,
    status: PlanStatus,
    iterations: usize,
    verification: Verification,
    binding: Vec<LimitKind>,
}

/// Plans `problem`: the best verified trajectory over the candidate routes.
///
/// `warm` is a previous solution to start from (used where its structure matches the problem).
/// Where the warm solve ends without a verified trajectory, a cold solve follows (see
/// [`PlanSettings::cold_fallback`]); the iterations and time reported cover both.
pub fn plan(
    problem: &Problem,
    settings: &PlanSettings,
    warm: Option<&Trajectory>,
    control: Control,
) -> Plan {
    let started = Instant::now();
    let first = plan_from(problem, settings, warm, control, started);
    let warm_failed = warm.is_some_and(|w| structure_matches(problem, w))
        && !first.status.is_success()
        && first.status != PlanStatus::Cancelled;
    if !(warm_failed && settings.cold_fallback) {
        return first;
    }
    let cold = plan_from(problem, settings, None, control, started);
    let (iterations, routes_tried) = (
        first.iterations + cold.iterations,
        first.routes_tried + cold.routes_tried,
    );
    // A cancelled fallback reports the cancel, as any cancelled solve does.
    let mut best = if cold.status == PlanStatus::Cancelled || better(&cold, &first) {
        cold
    } else {
        first
    };
    best.iterations = iterations;
    best.routes_tried = routes_tried;
    best.solve_time = started.elapsed();
    best
}

/// Whether `a` beats `b` (see [`rank_cmp`]).
fn better(a: &Plan, b: &Plan) -> bool {
    rank_cmp(a, b) == std::cmp::Ordering::Less
}

/// Plans in order of preference: verified first, then the milder status, then the shorter T.
fn rank_cmp(a: &Plan, b: &Plan) -> std::cmp::Ordering {
    (!a.status.is_success())
        .cmp(&!b.status.is_success())
        .then(a.status.severity().cmp(&b.status.severity()))
        .then(
            a.trajectory
                .duration_s()
                .total_cmp(&b.trajectory.duration_s()),
        )
}

/// [`plan`] from `warm` (if given) or cold, timed from `started`.
fn plan_from(
    problem: &Problem,
    settings: &PlanSettings,
    warm: Option<&Trajectory>,
    control: Control,
    started: Instant,
) -> Plan {
    if warm.is_none() {
        if let Some(coarse) = settings
            .coarse_motion_points
            .filter(|&k| k >= 1 && problem.segments.iter().all(|s| k < s.motion_free))
        {
            return plan_coarse_to_fine(problem, settings, coarse, control, started);
        }
    }
    let candidates = starting_points(problem, settings, warm);
    let routes_tried = candidates.len();
    let warm_start = warm.is_some_and(|w| structure_matches(problem, w));
    let solve_route_with = |route: usize, starts: &Vec<Segment>, control: Control| -> Plan {
        solve_route(
            problem, settings, route, starts, warm_start, control, started,
        )
    };
    let solve_route =
        |route: usize, starts: &Vec<Segment>| -> Plan { solve_route_with(route, starts, control) };
    let mut plans: Vec<Plan> = if settings.parallel && candidates.len() > 1 {
        let race = RouteRace::new(candidates.len(), settings.sqp.feasibility_tol);
        let race = &race;
        std::thread::scope(|scope| {
            // The caller's cancel reaches every route through the route's own flag.
            let watcher = scope.spawn(move || race.forward_cancel(control.cancel));
            let handles: Vec<_> = candidates
                .iter()
                .enumerate()
                .map(|(route, starts)| {
                    scope.spawn(move || {
                        let observe = |p: &Progress| {
                            if let Some(observer) = control.observer {
                                observer(p);
                            }
                            race.observe(route, p);
                        };
                        let route_control = Control {
                            cancel: Some(&race.stop[route]),
                            observer: Some(&observe),
                        };
                        let plan = solve_route_with(route, starts, route_control);
                        race.finish(route, &plan);
                        plan
                    })
                })
                .collect();
            let plans: Vec<Plan> = handles.into_iter().filter_map(|h| h.join().ok()).collect();
            race.done.store(true, Ordering::Relaxed);
            let _ = watcher.join();
            plans
        })
    } else {
        candidates
            .iter()
            .enumerate()
            .map(|(route, starts)| solve_route(route, starts))
            .collect()
    };
    let iterations = plans.iter().map(|p| p.iterations).sum();
    plans.sort_by(rank_cmp);
    let mut best = match plans.into_iter().next() {
        Some(p) => p,
        None => unreachable!("there is always at least one candidate route"),
    };
    best.iterations = iterations;
    best.routes_tried = routes_tried;
    best.solve_time = started.elapsed();
    best
}

/// Routes solved side by side. Once a route has finished verified, another route is stopped
/// when it has taken twice that route's iterations and still has no feasible iterate shorter
/// than the winner's T: it could at best tie after that. On example 3 the straight line
/// through box A otherwise ran to the iteration limit, five times the winner's iterations.
struct RouteRace {
    /// Per route: asked to stop (by the caller's cancel or by the rule above).
    stop: Vec<AtomicBool>,
    /// Per route: iterates seen and the shortest feasible T among them.
    progress: Mutex<Vec<(usize, f64)>>,
    /// Fewest iterations and T of a verified route.
    winner: Mutex<Option<(usize, f64)>>,
    /// Largest grid violation of an iterate that counts as feasible.
    feasibility_tol: f64,
    /// Every route has finished.
    done: AtomicBool,
}

/// How many times the winner's iterations a losing route may run.
const RACE_PATIENCE: usize = 2;

/// The race's rule: `seen` iterates whose shortest feasible T is `best_s`, against the
/// winner's iterations and T.
fn hopelessly_behind(seen: usize, best_s: f64, winner: Option<(usize, f64)>) -> bool {
    winner.is_some_and(|(iterations, duration_s)| {
        seen > RACE_PATIENCE * iterations && best_s >= duration_s
    })
}

impl RouteRace {
    fn new(routes: usize, feasibility_tol: f64) -> Self {
        Self {
            stop: (0..routes).map(|_| AtomicBool::new(false)).collect(),
            progress: Mutex::new(vec![(0, f64::INFINITY); routes]),
            winner: Mutex::new(None),
            feasibility_tol,
            done: AtomicBool::new(false),
        }
    }

    /// Counts an iterate of `route` and stops the route if it is hopelessly behind.
    fn observe(&self, route: usize, p: &Progress) {
        let Ok(mut progress) = self.progress.lock() else {
            return;
        };
        let (seen, best_s) = &mut progress[route];
        *seen += 1;
        if p.violation <= self.feasibility_tol {
            *best_s = best_s.min(p.state.duration_s);
        }
        let winner = self.winner.lock().ok().and_then(|w| *w);
        if hopelessly_behind(*seen, *best_s, winner) {
            self.stop[route].store(true, Ordering::Relaxed);
        }
    }

    fn finish(&self, route: usize, plan: &Plan) {
        if !plan.status.is_success() {
            return;
        }
        let seen = self.progress.lock().map_or(0, |p| p[route].0);
        if let Ok(mut winner) = self.winner.lock() {
            let t = plan.trajectory.duration_s();
            if winner.is_none_or(|(_, best)| t < best) {
                *winner = Some((seen, t));
            }
        }
    }

    /// Copies the caller's cancel to every route until all have finished.
    fn forward_cancel(&self, cancel: Option<&AtomicBool>) {
        let Some(cancel) = cancel else { return };
        while !self.done.load(Ordering::Relaxed) {
            if cancel.load(Ordering::Relaxed) {
                self.stop
                    .iter()
                    .for_each(|s| s.store(true, Ordering::Relaxed));
                return;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// Plans with `coarse` free motion control points, then the full problem warm from that
/// solution with each motion profile resampled to its full size.
fn plan_coarse_to_fine(
    problem: &Problem,
    settings: &PlanSettings,
    coarse: usize,
    control: Control,
    started: Instant,
) -> Plan {
    let mut coarse_problem = problem.clone();
    for spec in &mut coarse_problem.segments {
        spec.motion_free = coarse;
    }
    let single = PlanSettings {
        coarse_motion_points: None,
        ..settings.clone()
    };
    let first = plan(&coarse_problem, &single, None, control);
    if first.status == PlanStatus::Cancelled {
        return first;
    }
    let mut start = first.trajectory.clone();
    for (segment, spec) in start.segments.iter_mut().zip(&problem.segments) {
        segment.motion = segment
            .motion
            .resampled(spec.motion_free, spec.motion_knot_grading);
    }
    let mut fine = plan(problem, &single, Some(&start), control);
    fine.iterations += first.iterations;
    fine.routes_tried = first.routes_tried;
    fine.route = first.route;
    fine.solve_time = started.elapsed();
    fine
}

/// Starting segments for each candidate route.
fn starting_points(
    problem: &Problem,
    settings: &PlanSettings,
    warm: Option<&Trajectory>,
) -> Vec<Vec<Segment>> {
    let mut candidates = Vec::new();
    if let Some(warm) = warm.filter(|w| structure_matches(problem, w)) {
        let starts = problem
            .segments
            .iter()
            .zip(&warm.segments)
            .map(|(spec, w)| warm_start(problem, warm_segment(spec, w)))
            .collect();
        candidates.push(starts);
        return candidates;
    }
    // On request, a free single-segment straight line without obstacles starts bowed to either
    // side instead, as two routes: the line itself can sit between two optima.
    if let [spec] = problem.segments.as_slice() {
        if settings.bowed_starts && problem.obstacles.is_empty() {
            let bowed = routes::bowed_paths(problem, spec);
            if !bowed.is_empty() {
                return bowed
                    .into_iter()
                    .map(|path| vec![safe_start(problem, spec, path)])
                    .collect();
            }
        }
    }
    let base: Vec<Segment> = problem
        .segments
        .iter()
        .map(|spec| safe_start(problem, spec, spec.path.clone()))
        .collect();
    candidates.push(base);
    // Distinct routes around obstacles for a free single-segment path.
    if let [spec] = problem.segments.as_slice() {
        let has_free_points = !spec.imposed && spec.pinned.iter().skip(1).any(|p| !p);
        if has_free_points && !problem.obstacles.is_empty() && settings.max_routes > 1 {
            for path in routes::candidate_paths(problem, spec, settings.max_routes) {
                candidates.push(vec![safe_start(problem, spec, path)]);
            }
        }
    }
    candidates
}

fn structure_matches(problem: &Problem, warm: &Trajectory) -> bool {
    warm.segments.len() == problem.segments.len()
        && warm.segments.iter().zip(&problem.segments).all(|(w, s)| {
            w.path.control().len() == s.path.control().len()
                && w.motion.free().len() == s.motion_free
                && w.motion.knot_grading() == effective_knot_grading(s.motion_knot_grading)
                && w.duration_s.is_finite()
                && w.duration_s > 0.0
        })
}

/// A warm start: the previous segment, with every fixed control point taken from the spec.
fn warm_segment(spec: &SegmentSpec, warm: &Segment) -> Segment {
    let mut segment = warm.clone();
    let n = spec.path.control().len();
    for i in 0..n {
        let fixed = spec.imposed || i == 0 || i + 1 == n || spec.pinned.get(i) == Some(&true);
        if fixed {
            segment.path.control_mut()[i] = spec.path.control()[i];
        } else {
            // Fixed coordinates (altitude, yaw when not free) come from the spec as well.
            let w = &mut segment.path.control_mut()[i];
            let s = spec.path.control()[i];
            if !spec.yaw_free {
                w[3] = s[3];
            }
        }
    }
    segment
}

/// Largest worst-row value of a warm start that the SQP starts from as it is.
const WARM_VIOLATION_MAX: f64 = 1.0;

/// A warm start: as it is when its worst limit is at most mildly violated (the elastic SQP
/// restores feasibility in a few steps and keeps T close to the previous optimum), else
/// stretched in time until it holds every dynamic limit.
fn warm_start(problem: &Problem, segment: Segment) -> Segment {
    if worst_dynamic_row(problem, &segment) <= WARM_VIOLATION_MAX {
        segment
    } else {
        fit_duration(problem, segment)
    }
}

/// The worst dynamic limit row of `segment` on the problem's grid (NaN counts as +∞).
fn worst_dynamic_row(problem: &Problem, segment: &Segment) -> f64 {
    uniform_grid(problem.samples.max(20))
        .iter()
        .map(|&s| {
            let (dynamic, _, _) =
                sample_limit_values(&problem.vehicle, &[], problem.vehicle_radius_m, segment, s);
            dynamic
                .iter()
                .map(|v| if v.is_nan() { f64::INFINITY } else { *v })
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// The initial guess for a segment along `path`: an evenly spread motion profile and the
/// shortest duration (on a 10 % ladder) at which every dynamic limit holds on the grid.
fn safe_start(problem: &Problem, spec: &SegmentSpec, path: Path) -> Segment {
    let motion = Motion::smoothstep_graded(spec.motion_free, spec.motion_knot_grading);
    let control = path.control();
    let first = control[0];
    let last = control[control.len() - 1];
    let length: f64 = control
        .windows(2)
        .map(|w| {
            (0..3)
                .map(|c| (w[1][c] - w[0][c]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .sum();
    let chord = (0..3)
        .map(|c| (last[c] - first[c]).powi(2))
        .sum::<f64>()
        .sqrt();
    let segment = Segment {
        path,
        motion,
        duration_s: 2.0 * length.max(chord).max(0.5).sqrt() + 1.0,
    };
    fit_duration(problem, segment)
}

/// Rescales the duration of `segment` to the shortest (on a 10 % ladder) at which every dynamic
/// limit holds on the grid, keeping path and motion shape: a feasible start for the SQP.
fn fit_duration(problem: &Problem, mut segment: Segment) -> Segment {
    let margin = -0.01;
    let mut grow = 0;
    let within = |seg: &Segment| worst_dynamic_row(problem, seg) <= margin;
    while !within(&segment) && grow < 60 {
        segment.duration_s *= 1.25;
        grow += 1;
    }
    for _ in 0..30 {
        let mut shorter = segment.clone();
        shorter.duration_s /= 1.1;
        if within(&shorter) {
            segment = shorter;
        } else {
            break;
        }
    }
    segment
}

fn solve_route(
    problem: &Problem,
    settings: &PlanSettings,
    route: usize,
    starts: &[Segment],
    warm: bool,
    control: Control,
    started: Instant,
) -> Plan {
    let solve_one = |segment: usize| -> SegmentOutcome {
        solve_segment(
            problem,
            &problem.segments[segment],
            starts[segment].clone(),
            warm,
            settings,
            route,
            segment,
            control,
        )
    };
    let outcomes: Vec<SegmentOutcome> = if settings.parallel && starts.len() > 1 {
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..starts.len())
                .map(|i| scope.spawn(move || solve_one(i)))
                .collect();
            handles.into_iter().filter_map(|h| h.join().ok()).collect()
        })
    } else {
        (0..starts.len()).map(solve_one).collect()
    };
    let trajectory = Trajectory {
        vehicle: problem.vehicle,
        segments: outcomes.iter().map(|o| o.segment.clone()).collect(),
    };
    let status = outcomes
        .iter()
        .map(|o| o.status)
        .max_by_key(|s| s.severity())
        .unwrap_or(PlanStatus::Converged);
    let mut binding: Vec<LimitKind> = outcomes.iter().flat_map(|o| o.binding.clone()).collect();
    binding.sort();
    binding.dedup();
    // Each segment was checked densely on its own time axis; the whole is their union.
    let mut offset = 0.0;
    let parts: Vec<(f64, Verification)> = outcomes
        .iter()
        .map(|o| {
            let part = (offset, o.verification.clone());
            offset += o.segment.duration_s;
            part
        })
        .collect();
    let verification = Verification::merge(&parts);
    let status = if status == PlanStatus::Converged && !verification.holds {
        PlanStatus::NotVerified
    } else {
        status
    };
    Plan {
        trajectory,
        status,
        iterations: outcomes.iter().map(|o| o.iterations).sum(),
        solve_time: started.elapsed(),
        verification,
        binding,
        routes_tried: 1,
        route,
    }
}

#[allow(clippy::too_many_arguments)]
fn solve_segment(
    problem: &Problem,
    spec: &SegmentSpec,
    start: Segment,
    warm: bool,
    settings: &PlanSettings,
    route: usize,
    index: usize,
    control: Control,
) -> SegmentOutcome {
    let mut grid = uniform_grid(problem.samples);
    let warm_sqp = SqpSettings {
        second_order_corrections: settings.warm_second_order_corrections,
        hessian_interval: settings.warm_hessian_interval,
        ..settings.sqp.clone()
    };
    let mut current = start;
    let mut iterations = 0;
    let single = |segment: &Segment| Trajectory {
        vehicle: problem.vehicle,
        segments: vec![segment.clone()],
    };
    let dense_count = |grid: &[f64]| grid.len() * settings.verify_factor.max(10);
    if let Some(limit) = fixed_point_out_of_bounds(problem, spec, &current) {
        // The formulation keeps every free path's control point inside the workspace and
        // the yaw range (that bounds the whole path); a fixed one outside cannot be moved in.
        let verification = verify(
            problem,
            &single(&current),
            dense_count(&grid),
            &settings.tolerances,
        );
        return SegmentOutcome {
            segment: current,
            status: PlanStatus::Infeasible,
            iterations,
            verification,
            binding: vec![limit],
        };
    }
    // Continuation: with the path frozen, the motion profile and T converge in a few cheap
    // iterations; the joint problem then starts from a tight, feasible point. A warm start is
    // such a point already, and its limit peaks show where the grid needs samples.
    if warm {
        densify_at_peaks(problem, &current, &mut grid, settings.verify_factor);
        sample_every_knot_span(
            &mut grid,
            &current.motion.basis().interior_knots(),
            settings.warm_samples_per_knot_span,
        );
    } else if !spec.imposed {
        let frozen = SegmentSpec {
            imposed: true,
            ..spec.clone()
        };
        let nlp = SegmentNlp::new(problem, &frozen, &current, grid.clone());
        let x0 = nlp.pack(&current);
        let result = sqp::solve(&nlp, &x0, &settings.sqp, control.cancel, &mut |_| {});
        iterations += result.iterations;
        if let Some(best) = result.best_feasible.as_ref() {
            current = nlp.unpack(best);
        }
    }
    let mut outcome: Option<SegmentOutcome> = None;
    let mut margin = 0.0;
    // The last round's active set, as (grid instant, row within its sample) and linear rows.
    let mut active: Option<(Vec<(f64, usize)>, sqp::ActiveHint)> = None;
    for round in 0.. {
        let nlp = SegmentNlp::new(problem, spec, &current, grid.clone()).with_margin(margin);
        let x0 = nlp.pack(&current);
        let mut observe = |it: &sqp::SqpIterate| {
            if let Some(observer) = control.observer {
                let state = nlp.unpack(it.x);
                observer(&Progress {
                    route,
                    segment: index,
                    iteration: it.iteration,
                    state: &state,
                    violation: it.violation,
                });
            }
        };
        let per_sample = nlp.rows_per_sample();
        let hint = match active.take() {
            Some((rows, rest)) => sqp::ActiveHint {
                rows: rows_on_grid(&rows, &grid, per_sample),
                ..rest
            },
            None => sqp::ActiveHint::default(),
        };
        // A refinement round starts at the last round's optimum, next to its own, as a warm
        // re-solve does.
        let sqp_settings = if warm || round > 0 {
            &warm_sqp
        } else {
            &settings.sqp
        };
        let result = sqp::solve_from(&nlp, &x0, hint, sqp_settings, control.cancel, &mut observe);
        iterations += result.iterations;
        active = Some((
            rows_at_instants(&result.active.rows, &grid, per_sample),
            sqp::ActiveHint {
                rows: Vec::new(),
                ..result.active.clone()
            },
        ));
        let status = match result.status {
            SqpStatus::Converged => PlanStatus::Converged,
            SqpStatus::Infeasible => PlanStatus::Infeasible,
            SqpStatus::IterationLimit => PlanStatus::IterationLimit,
            SqpStatus::TimeLimit => PlanStatus::TimeLimit,
            SqpStatus::Cancelled => PlanStatus::Cancelled,
            SqpStatus::NumericalFailure => PlanStatus::NumericalFailure,
        };
        let x = match (&result.status, &result.best_feasible) {
            (SqpStatus::Converged, _) | (_, None) => result.x.clone(),
            (_, Some(best)) => best.clone(),
        };
        current = nlp.unpack(&x);
        let binding = binding_limits(&nlp, &x, status);
        let verification = verify(
            problem,
            &single(&current),
            dense_count(&grid),
            &settings.tolerances,
        );
        let holds = status == PlanStatus::Converged && verification.holds;
        let candidate = SegmentOutcome {
            segment: current.clone(),
            status,
            iterations,
            verification,
            binding,
        };
        if margin > 0.0 {
            // The backed-off solve replaces the one before only where it holds.
            if holds {
                outcome = Some(candidate);
            }
            break;
        }
        let done = status != PlanStatus::Converged || holds;
        let failures = candidate.verification.failures.clone();
        let excess = candidate.verification.max_violation();
        outcome = Some(candidate);
        if done {
            break;
        }
        // A failure that more samples cannot mend (an imposed path that leaves the
        // workspace, say) would otherwise grow the grid every round until the last.
        if round >= settings.max_refinements
            || grid.len() >= MAX_GRID_GROWTH * problem.samples.max(2)
        {
            // No more samples: a peak between them that still exceeds its tolerance by a
            // little is kept in by backing the sampled limits off by a few times its excess.
            if !(excess > 0.0 && excess <= MAX_BACKOFF) {
                break;
            }
            margin = BACKOFF_PER_EXCESS * excess;
            continue;
        }
        // Late rounds whose failures are all small also sample the motion knots beside
        // them (see [`knots_near_failures`]).
        let knots = if round >= KNOT_SAMPLES_FROM_ROUND
            && failures
                .iter()
                .all(|f| f.tolerance_ratio <= KNOT_SAMPLES_MAX_RATIO)
        {
            knots_near_failures(
                &grid,
                &failures,
                current.duration_s,
                &current.motion.basis().interior_knots(),
            )
        } else {
            Vec::new()
        };
        refine(&mut grid, &failures, current.duration_s);
        densify_at_peaks(problem, &current, &mut grid, settings.verify_factor);
        insert_exactly(&mut grid, knots);
    }
    match outcome {
        Some(mut o) => {
            o.iterations = iterations;
            if o.status == PlanStatus::Converged && !o.verification.holds {
                o.status = PlanStatus::NotVerified;
            }
            o
        }
        None => unreachable!("the refinement loop runs at least once"),
    }
}

/// Rows (sample-major, `per_sample` to a sample) as (grid instant, row within its sample).
fn rows_at_instants(rows: &[usize], grid: &[f64], per_sample: usize) -> Vec<(f64, usize)> {
    rows.iter()
        .filter_map(|&i| Some((*grid.get(i / per_sample)?, i % per_sample)))
        .collect()
}

/// The rows of [`rows_at_instants`] on another (sorted) grid; instants it lacks are left out.
fn rows_on_grid(rows: &[(f64, usize)], grid: &[f64], per_sample: usize) -> Vec<usize> {
    rows.iter()
        .filter_map(|&(s, local)| {
            let k = grid.partition_point(|&g| g < s);
            (grid.get(k) == Some(&s)).then_some(k * per_sample + local)
        })
        .collect()
}

/// Largest relative excess (of the limit's size) on the dense check that a final, backed-off
/// solve tries to mend, ten times the rotor-speed tolerance: the back-off costs T, and a
/// larger excess means a grid too coarse for the trajectory, which is reported as it is.
const MAX_BACKOFF: f64 = 5e-3;
/// Back-off of the sampled rows per unit of relative excess: rotor rows are normalised in w²,
/// whose relative excess is twice that of w, and twice again for the peak to move.
const BACKOFF_PER_EXCESS: f64 = 4.0;

/// The limit that a fixed control point (start, goal or pinned) of a free path breaks, if any:
/// the optimizer bounds every control point by the workspace and the yaw range, and it cannot
/// move these.
fn fixed_point_out_of_bounds(
    problem: &Problem,
    spec: &SegmentSpec,
    segment: &Segment,
) -> Option<LimitKind> {
    if spec.imposed {
        return None;
    }
    let control = segment.path.control();
    let ws = problem.workspace;
    let yaw_max = problem.vehicle.yaw_max_rad;
    // A point on the bound, up to rounding, is inside.
    let slack = 1e-9;
    control.iter().enumerate().find_map(|(i, point)| {
        let fixed = i == 0 || i + 1 == control.len() || spec.pinned.get(i) == Some(&true);
        if !fixed {
            return None;
        }
        if (0..3).any(|c| point[c] < ws.min[c] - slack || point[c] > ws.max[c] + slack) {
            Some(LimitKind::Workspace)
        } else if point[3].abs() > yaw_max + slack {
            Some(LimitKind::Yaw)
        } else {
            None
        }
    })
}

/// Refinement stops once the grid holds this many times the scene's samples.
const MAX_GRID_GROWTH: usize = 8;

/// Most pieces one grid interval is split into by a refinement round.
const MAX_SPLIT: usize = 4;

/// Splits every grid interval that holds a failing instant of the dense check. Where an
/// optimum rides its limits at the samples, the excess between them grows with the square of
/// the spacing, so an interval whose worst excess is r times its tolerance is cut into about
/// √r pieces (at least 2, at most [`MAX_SPLIT`]): one round instead of one bisection round per
/// factor of 4. The grid grows only where it fails; the failing peaks themselves come in
/// through [`densify_at_peaks`].
fn refine(grid: &mut Vec<f64>, failures: &[Failure], duration_s: f64) {
    // The worst failure ratio of each failing interval (by its upper grid index).
    let mut intervals: Vec<(usize, f64)> = Vec::new();
    let mut outside = Vec::new();
    for f in failures {
        let s = (f.t_s / duration_s).clamp(0.0, 1.0);
        let k = grid.partition_point(|&g| g <= s);
        if k == 0 || k >= grid.len() {
            outside.push(s);
            continue;
        }
        match intervals.iter_mut().find(|(i, _)| *i == k) {
            Some((_, ratio)) => *ratio = ratio.max(f.tolerance_ratio),
            None => intervals.push((k, f.tolerance_ratio)),
        }
    }
    let mut added = outside;
    for (k, ratio) in intervals {
        let pieces = if ratio.is_finite() {
            (ratio.max(1.0).sqrt().ceil() as usize).clamp(2, MAX_SPLIT)
        } else {
            MAX_SPLIT
        };
        let (a, b) = (grid[k - 1], grid[k]);
        added.extend((1..pieces).map(|i| a + (b - a) * i as f64 / pieces as f64));
    }
    grid.extend(added);
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
}

/// The refinement round from which motion knots beside the failures join the grid. The first
/// grids' gaps act as a relaxation that decides which optimum the solve reaches (knots in
/// every grid moved example1-fine from 5.4396 s to 5.4619 s, and example3-shortest over its
/// 12.96 s bound); from the fourth solve on, the optimum has settled and what fails is the
/// corners below.
const KNOT_SAMPLES_FROM_ROUND: usize = 3;
/// Knots are sampled only where every failure is at most this many times its tolerance: a
/// larger excess is a grid still too coarse, which [`refine`] mends.
const KNOT_SAMPLES_MAX_RATIO: f64 = 10.0;

/// The motion profile's interior knots (in normalised time) inside a failing grid interval or
/// either interval next to it. λ(t) is a quintic spline: its fifth derivative jumps at a knot,
/// so every rotor speed, which follows the snap through the torques, has a corner there. A
/// time-optimal profile presses a rotor's minimum speed into such a corner, and a sample beside
/// it leaves the corner's tip below the limit however close it comes (at Np 9 / Nm 24, 13
/// rounds went by with rotor 3 at 7.5 rad/s, 2.5 below w_min, 30 µs from a knot): only a sample
/// on the knot holds it.
fn knots_near_failures(
    grid: &[f64],
    failures: &[Failure],
    duration_s: f64,
    knots: &[f64],
) -> Vec<f64> {
    let mut near = Vec::new();
    for f in failures {
        let s = (f.t_s / duration_s).clamp(0.0, 1.0);
        let k = grid.partition_point(|&g| g <= s);
        let from = grid[k.saturating_sub(2).min(grid.len() - 1)];
        let to = grid[(k + 1).min(grid.len() - 1)];
        near.extend(knots.iter().copied().filter(|&u| u > from && u < to));
    }
    near.sort_by(f64::total_cmp);
    near.dedup();
    near
}

/// Adds `instants` to the sorted `grid`, each exactly (only an instant already on the grid is
/// left out): [`densify_at_peaks`] drops a sample within a fraction of its spacing of another,
/// which may be the one on a knot.
fn insert_exactly(grid: &mut Vec<f64>, instants: Vec<f64>) {
    if instants.is_empty() {
        return;
    }
    grid.extend(instants);
    grid.sort_by(f64::total_cmp);
    grid.dedup();
}

/// Adds samples to `grid` so that every knot span of the motion profile (`interior_knots`
/// between 0 and 1) holds at least `per_span` of them, evenly spread inside the span.
fn sample_every_knot_span(grid: &mut Vec<f64>, interior_knots: &[f64], per_span: usize) {
    let mut bounds = Vec::with_capacity(interior_knots.len() + 2);
    bounds.push(0.0);
    bounds.extend(
        interior_knots
            .iter()
            .copied()
            .filter(|k| *k > 0.0 && *k < 1.0),
    );
    bounds.push(1.0);
    let mut added = Vec::new();
    for span in bounds.windows(2) {
        let (a, b) = (span[0], span[1]);
        let inside = grid.iter().filter(|&&s| s > a && s < b).count();
        if inside < per_span {
            let count = per_span + 1;
            added.extend((1..count).map(|k| a + (b - a) * k as f64 / count as f64));
        }
    }
    insert_exactly(grid, added);
}

/// Rows within this (normalised) distance of their limit count as near-active for grid
/// densification.
const NEAR_ACTIVE: f64 = 0.02;

/// Adds to `grid` the instants where some limit row of `segment` peaks close to its limit
/// between the grid's samples (found on a grid `factor` times denser). The optimum of a sampled
/// problem pushes such peaks over the limit between samples; putting samples on them up front
/// spares most refinement re-solves.
fn densify_at_peaks(problem: &Problem, segment: &Segment, grid: &mut Vec<f64>, factor: usize) {
    let colliders: Vec<_> = problem.obstacles.iter().map(|o| o.collider()).collect();
    let n = grid.len().max(2) * factor.max(2);
    let values: Vec<Vec<f64>> = (0..n)
        .map(|k| {
            let s = k as f64 / (n - 1) as f64;
            let (dynamic, clearance, _) = sample_limit_values(
                &problem.vehicle,
                &colliders,
                problem.vehicle_radius_m,
                segment,
                s,
            );
            dynamic.iter().copied().chain(clearance).collect()
        })
        .collect();
    let rows = values.first().map_or(0, Vec::len);
    let mut added = Vec::new();
    for (k, window) in values.windows(3).enumerate() {
        let peaks = (0..rows).any(|r| {
            let (a, b, c) = (window[0][r], window[1][r], window[2][r]);
            b >= -NEAR_ACTIVE && b >= a && b > c
        });
        if peaks {
            added.push((k + 1) as f64 / (n - 1) as f64);
        }
    }
    grid.extend(added);
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() < 0.25 / n as f64);
}

/// Limits whose rows are (nearly) active at `x`; for an infeasible end, the violated ones.
fn binding_limits(nlp: &SegmentNlp, x: &[f64], status: PlanStatus) -> Vec<LimitKind> {
    let values = nlp.row_values(x);
    let threshold = if status == PlanStatus::Infeasible {
        (0.5 * values.iter().copied().fold(0.0, f64::max)).max(1e-6)
    } else {
        -1e-4
    };
    let mut kinds: Vec<LimitKind> = values
        .iter()
        .enumerate()
        .filter(|(_, &v)| v >= threshold)
        .filter_map(|(i, _)| nlp.row_kind(i).map(|(k, _)| k))
        .collect();
    kinds.extend(nlp.active_bounds(x));
    kinds.sort();
    kinds.dedup();
    kinds
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_knot_span_gets_its_samples_and_the_grid_keeps_its_own() {
        let mut grid = vec![0.0, 0.5, 1.0];
        let knots = [0.02, 0.05, 0.5, 0.9];
        sample_every_knot_span(&mut grid, &knots, 3);
        assert!(grid.windows(2).all(|w| w[0] < w[1]), "{grid:?}");
        for s in [0.0, 0.5, 1.0] {
            assert!(grid.contains(&s));
        }
        let bounds = [0.0, 0.02, 0.05, 0.5, 0.9, 1.0];
        for span in bounds.windows(2) {
            let inside = grid.iter().filter(|&&s| s > span[0] && s < span[1]).count();
            assert!(inside >= 3, "{span:?}: {inside} in {grid:?}");
        }
        // A span that holds enough already is left alone; zero asks for nothing.
        let mut dense: Vec<f64> = (0..=100).map(|k| k as f64 / 100.0).collect();
        let before = dense.clone();
        sample_every_knot_span(&mut dense, &[0.5], 3);
        assert_eq!(dense, before);
        sample_every_knot_span(&mut grid, &[0.3], 0);
        assert!(!grid.contains(&0.15));
    }

    #[test]
    fn a_route_is_stopped_only_when_long_behind_the_winner() {
        // No winner yet: never.
        assert!(!hopelessly_behind(1000, f64::INFINITY, None));
        // Within twice the winner's iterations: not yet.
        assert!(!hopelessly_behind(100, f64::INFINITY, Some((50, 6.3))));
        // Past it with no feasible iterate, or only longer ones: stopped.
        assert!(hopelessly_behind(101, f64::INFINITY, Some((50, 6.3))));
        assert!(hopelessly_behind(101, 6.7, Some((50, 6.3))));
        // Already shorter than the winner: it may still win.
        assert!(!hopelessly_behind(500, 6.2, Some((50, 6.3))));
    }

    #[test]
    fn active_rows_follow_their_instants_to_a_refined_grid() {
        let coarse = [0.0, 0.25, 0.5, 0.75, 1.0];
        // Row 1 of sample 1, row 0 of sample 3, row 2 of sample 4 (3 rows per sample).
        let rows = rows_at_instants(&[4, 9, 14], &coarse, 3);
        assert_eq!(rows, vec![(0.25, 1), (0.75, 0), (1.0, 2)]);
        // Samples inserted before and between them shift their indices.
        let fine = [0.0, 0.1, 0.25, 0.4, 0.5, 0.6, 0.75, 1.0];
        assert_eq!(rows_on_grid(&rows, &fine, 3), vec![7, 18, 23]);
        // An instant the new grid lacks is left out, not moved to a neighbour.
        assert_eq!(rows_on_grid(&rows, &[0.0, 0.3, 0.75, 1.0], 3), vec![6, 11]);
    }

    #[test]
    fn knots_beside_a_failure_join_the_grid_exactly() {
        let failure = |t_s| Failure {
            t_s,
            tolerance_ratio: 2.0,
        };
        // Samples every 0.125 (T = 10 s); failures at 5.8 and 6 s fall in [0.5, 0.625]:
        // knots in it and in the intervals either side join, the others not.
        let grid = uniform_grid(9);
        let knots = [0.1, 0.3, 0.4, 0.55, 0.7, 0.8];
        let near = knots_near_failures(&grid, &[failure(5.8), failure(6.0)], 10.0, &knots);
        assert_eq!(near, vec![0.4, 0.55, 0.7]);
        // A failure in the first interval reaches only the one after it.
        let near = knots_near_failures(&grid, &[failure(0.5)], 10.0, &knots);
        assert_eq!(near, vec![0.1]);
        // Inserted exactly, even a hair from a sample, and not twice.
        let mut grid = vec![0.0, 0.55 - 1e-7, 1.0];
        insert_exactly(&mut grid, vec![0.55, 0.55, 1.0]);
        assert_eq!(grid, vec![0.0, 0.55 - 1e-7, 0.55, 1.0]);
    }

    #[test]
    fn refinement_splits_the_intervals_that_fail_by_their_excess() {
        // Samples at 0, 0.25, 0.5, 0.75 and 1 (T = 10 s). Failures at 0.3 and 0.4 s fall in
        // one interval (worst 1.5 times the tolerance: bisected), 0.9 s in another (10 times:
        // cut in 4, since the excess falls with the square of the spacing).
        let failure = |t_s, tolerance_ratio| Failure {
            t_s,
            tolerance_ratio,
        };
        let mut grid = uniform_grid(5);
        let failures = [failure(3.0, 1.2), failure(4.0, 1.5), failure(9.0, 10.0)];
        refine(&mut grid, &failures, 10.0);
        let expected = [0.0, 0.25, 0.375, 0.5, 0.75, 0.8125, 0.875, 0.9375, 1.0];
        assert_eq!(grid.len(), expected.len());
        assert!(grid
            .iter()
            .zip(expected)
            .all(|(a, b)| (a - b).abs() < 1e-12));
        // A NaN excess (reported as infinite) gets the finest split.
        let mut grid = uniform_grid(2);
        refine(&mut grid, &[failure(5.0, f64::INFINITY)], 10.0);
        assert_eq!(grid.len(), MAX_SPLIT + 1);
    }
}
