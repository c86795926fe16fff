//! Observing and cancelling a solve from another thread, warm starts and infeasible problems.

use quadplan::planner::obstacles::Obstacle;
use quadplan::planner::{
    plan, Control, Path, PlanSettings, PlanStatus, Problem, SegmentSpec, Vehicle, Workspace,
};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

fn straight_problem(motion_free: usize, imposed: bool) -> Problem {
    let path = Path::straight([1.0, 1.0, 0.0, 0.0], [12.0, 6.0, 9.0, 0.0], 11).unwrap();
    Problem {
        vehicle: Vehicle::default(),
        workspace: Workspace {
            min: [0.0; 3],
            max: [14.0; 3],
        },
        obstacles: Vec::new(),
        vehicle_radius_m: 0.3,
        fixed_altitude_m: None,
        segments: vec![SegmentSpec {
            path,
            pinned: vec![false; 11],
            imposed,
            yaw_free: true,
            motion_free,
            motion_knot_grading: 0.0,
        }],
        samples: 60,
    }
}

#[test]
fn every_iterate_is_observed_and_durations_improve() {
    let problem = straight_problem(4, true);
    let seen = Mutex::new(Vec::new());
    let observer = |p: &quadplan::planner::Progress| {
        if let Ok(mut s) = seen.lock() {
            s.push((p.iteration, p.state.duration_s, p.violation));
        }
    };
    let result = plan(
        &problem,
        &PlanSettings::default(),
        None,
        Control {
            cancel: None,
            observer: Some(&observer),
        },
    );
    assert_eq!(result.status, PlanStatus::Converged);
    let seen = seen.into_inner().unwrap();
    assert!(
        seen.len() >= result.iterations,
        "{} < {}",
        seen.len(),
        result.iterations
    );
    let first = seen.first().unwrap().1;
    assert!(
        result.trajectory.duration_s() < first,
        "the solve shortened T"
    );
}

#[test]
fn a_solve_can_be_cancelled_from_another_thread() {
    let problem = straight_problem(9, false);
    let cancel = AtomicBool::new(false);
    let calls = AtomicUsize::new(0);
    let observer = |_: &quadplan::planner::Progress| {
        // Cancel once the solve is under way, as the editor does when the user edits.
        if calls.fetch_add(1, Ordering::SeqCst) == 3 {
            cancel.store(true, Ordering::SeqCst);
        }
    };
    let result = std::thread::scope(|scope| {
        scope
            .spawn(|| {
                plan(
                    &problem,
                    &PlanSettings::default(),
                    None,
                    Control {
                        cancel: Some(&cancel),
                        observer: Some(&observer),
                    },
                )
            })
            .join()
            .unwrap()
    });
    assert_eq!(result.status, PlanStatus::Cancelled);
    assert!(
        result.iterations < 20,
        "stopped early: {}",
        result.iterations
    );
}

#[test]
fn cancelling_stops_every_route_of_a_parallel_solve() {
    // Example 3's free path: several routes around the boxes, solved on their own threads.
    let scene = quadplan::scene::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenes/example3-free.toml"
    ))
    .expect("scene");
    let mut settings = scene.plan_settings().clone();
    settings.parallel = true;
    let cancel = AtomicBool::new(false);
    let calls = AtomicUsize::new(0);
    let observer = |_: &quadplan::planner::Progress| {
        if calls.fetch_add(1, Ordering::SeqCst) == 5 {
            cancel.store(true, Ordering::SeqCst);
        }
    };
    let result = plan(
        scene.problem(),
        &settings,
        None,
        Control {
            cancel: Some(&cancel),
            observer: Some(&observer),
        },
    );
    assert!(result.routes_tried >= 2);
    assert_eq!(result.status, PlanStatus::Cancelled);
    // Every route stopped within a few iterates of the cancel (uncancelled: hundreds).
    assert!(
        result.iterations < 60,
        "stopped early: {}",
        result.iterations
    );
}

#[test]
fn a_warm_start_converges_from_the_previous_solution() {
    let problem = straight_problem(6, true);
    let settings = PlanSettings::default();
    let cold = plan(&problem, &settings, None, Control::default());
    assert_eq!(cold.status, PlanStatus::Converged);
    let warm = plan(
        &problem,
        &settings,
        Some(&cold.trajectory),
        Control::default(),
    );
    assert_eq!(warm.status, PlanStatus::Converged);
    assert!(warm.iterations <= cold.iterations);
    assert!((warm.trajectory.duration_s() - cold.trajectory.duration_s()).abs() < 1e-3);
}

#[test]
fn a_knot_grading_out_of_range_still_warm_starts_from_its_own_solution() {
    // A spec built in code may ask for a grading the profile cannot have: the profile gets
    // the clamped one, and the warm start's structure check must compare that, or every
    // re-solve of such a problem starts cold.
    for grading in [2.0, f64::NAN] {
        let mut problem = straight_problem(6, true);
        problem.segments[0].motion_knot_grading = grading;
        let settings = PlanSettings::default();
        let cold = plan(&problem, &settings, None, Control::default());
        assert_eq!(cold.status, PlanStatus::Converged, "grading {grading}");
        // The first iterate shows where the solve started: at the cold solution when warm,
        // at a slow safe guess when cold.
        let first_duration_s = Mutex::new(None);
        let observer = |p: &quadplan::planner::Progress| {
            if let Ok(mut first) = first_duration_s.lock() {
                first.get_or_insert(p.state.duration_s);
            }
        };
        let warm = plan(
            &problem,
            &settings,
            Some(&cold.trajectory),
            Control {
                observer: Some(&observer),
                ..Control::default()
            },
        );
        assert_eq!(warm.status, PlanStatus::Converged, "grading {grading}");
        let start_s = first_duration_s.lock().ok().and_then(|f| *f);
        let cold_s = cold.trajectory.duration_s();
        assert!(
            start_s.is_some_and(|t| (t - cold_s).abs() < 1e-3),
            "grading {grading}: started at T = {start_s:?}, the cold solution's is {cold_s}"
        );
        assert!(
            warm.iterations < cold.iterations,
            "grading {grading}: warm {} iterations, cold {}",
            warm.iterations,
            cold.iterations
        );
        let change_s = warm.trajectory.duration_s() - cold.trajectory.duration_s();
        assert!(
            change_s.abs() < 1e-3,
            "grading {grading}: T moved by {change_s}"
        );
    }
}

#[test]
fn an_impossible_clearance_is_reported_infeasible_with_its_limit() {
    // An imposed line through a sphere: no motion profile can keep clear of it.
    let mut problem = straight_problem(2, true);
    problem.obstacles = vec![Obstacle::Sphere {
        center: [6.5, 3.5, 4.5],
        radius: 1.0,
    }];
    let result = plan(&problem, &PlanSettings::default(), None, Control::default());
    assert_eq!(result.status, PlanStatus::Infeasible);
    assert!(!result.verification.holds);
    assert!(
        result.binding.iter().any(|l| matches!(
            l,
            quadplan::planner::limits::LimitKind::Clearance { obstacle: 0 }
        )),
        "{:?}",
        result.binding
    );
}

/// Sets coordinate `axis` of path control point `index` of the first segment to `value`.
fn move_control_point(problem: &mut Problem, index: usize, axis: usize, value: f64) {
    let spec = &mut problem.segments[0];
    let mut control = spec.path.control().to_vec();
    control[index][axis] = value;
    spec.path = Path::new(control).unwrap();
}

#[test]
fn a_pinned_point_outside_the_workspace_is_reported_infeasible_at_once() {
    // As after dragging control point 2 of a free path below the floor (z < 0) and letting go.
    let mut problem = straight_problem(2, false);
    move_control_point(&mut problem, 2, 2, -0.2);
    problem.segments[0].pinned[2] = true;
    let result = plan(&problem, &PlanSettings::default(), None, Control::default());
    assert_eq!(result.status, PlanStatus::Infeasible);
    assert_eq!(result.iterations, 0);
    assert_eq!(
        result.binding,
        vec![quadplan::planner::limits::LimitKind::Workspace]
    );
    // Inside the workspace the same pin solves.
    move_control_point(&mut problem, 2, 2, 0.2);
    let result = plan(&problem, &PlanSettings::default(), None, Control::default());
    assert_eq!(result.status, PlanStatus::Converged, "{:?}", result.binding);
}

#[test]
fn a_failure_more_samples_cannot_mend_stops_the_refinement() {
    // An imposed spline whose control polygon dips below the floor: the path leaves the
    // workspace whatever the motion, so every dense check fails there. The grid must stop
    // growing at its cap (8x the scene's samples) and the plan say it is not verified.
    let mut problem = straight_problem(2, true);
    move_control_point(&mut problem, 1, 2, -2.0);
    let settings = PlanSettings::default();
    let result = plan(&problem, &settings, None, Control::default());
    assert_eq!(result.status, PlanStatus::NotVerified);
    assert_eq!(
        result.verification.worst_limit().map(|w| w.limit),
        Some(quadplan::planner::limits::LimitKind::Workspace)
    );
    let dense_per_sample = settings.verify_factor.max(10);
    // The last grid may overshoot the cap by one round's splits (at most 4 pieces each).
    let cap = 4 * 8 * problem.samples * dense_per_sample;
    assert!(
        result.verification.samples <= cap,
        "{} dense samples",
        result.verification.samples
    );
}

#[test]
fn a_small_excess_left_at_the_refinement_cap_is_backed_off() {
    // example2-fine on 60 samples with one refinement: the dense check still fails by 2.2e-3
    // of a limit (not verified at 5.8149 s when the back-off is disabled); a final solve with
    // every sampled limit backed off by four times that excess holds, and costs T.
    let scene = quadplan::scene::load("scenes/example2-fine.toml").unwrap();
    let settings = PlanSettings {
        parallel: false,
        max_refinements: 1,
        ..scene.plan_settings().clone()
    };
    let mut problem = scene.problem().clone();
    problem.samples = 60;
    let result = plan(&problem, &settings, None, Control::default());
    assert_eq!(
        result.status,
        PlanStatus::Converged,
        "{:?}",
        result.verification.worst_limit()
    );
    assert!(result.verification.holds);
    let duration_s = result.trajectory.duration_s();
    assert!((5.816..5.87).contains(&duration_s), "T {duration_s}");
}

#[test]
fn a_warm_re_solve_of_example1_quick_on_uniform_knots_holds() {
    // A warm re-solve that once ended at the grid cap with a rotor-speed peak between samples
    // 1.2e-4 over w_max (found with uniform motion knots; it no longer needs the back-off).
    let scene = quadplan::scene::load("scenes/example1-quick.toml").unwrap();
    let settings = PlanSettings {
        parallel: false,
        ..scene.plan_settings().clone()
    };
    let mut uniform = scene.problem().clone();
    uniform.segments[0].motion_knot_grading = 0.0;
    let edit = Edit::of(uniform, settings, 7);
    let warm = plan(
        &edit.moved,
        &edit.settings,
        Some(&edit.cold.trajectory),
        Control::default(),
    );
    assert_eq!(
        warm.status,
        PlanStatus::Converged,
        "{:?}",
        warm.verification.worst_limit()
    );
    assert!(warm.verification.holds);
    let duration_s = warm.trajectory.duration_s();
    assert!((5.70..5.78).contains(&duration_s), "T {duration_s}");
}

/// Solves `problem` cold, then moves its solved path's control point `point` by `offset_m`
/// along `axis` and pins it, as the editor does on a drag: the cold plan and the edited problem.
fn solve_and_drag(
    problem: Problem,
    settings: &PlanSettings,
    point: usize,
    axis: usize,
    offset_m: f64,
) -> (quadplan::planner::Plan, Problem) {
    let cold = plan(&problem, settings, None, Control::default());
    let mut control = cold.trajectory.segments[0].path.control().to_vec();
    control[point][axis] += offset_m;
    let mut moved = problem;
    moved.segments[0].path = Path::new(control).expect("a valid path");
    moved.segments[0].pinned[point] = true;
    (cold, moved)
}

/// example1-fine (Np 9 / Nm 28, the default scene) as shipped, on one thread.
fn rich_scene() -> (Problem, PlanSettings) {
    let path = format!("{}/scenes/example1-fine.toml", env!("CARGO_MANIFEST_DIR"));
    let scene = quadplan::scene::load(&path).expect("example1-fine loads");
    let settings = PlanSettings {
        parallel: false,
        ..scene.plan_settings().clone()
    };
    (scene.problem().clone(), settings)
}

struct Edit {
    settings: PlanSettings,
    cold: quadplan::planner::Plan,
    moved: Problem,
}

impl Edit {
    fn new(
        scene_file: &str,
        point: usize,
        settings: impl Fn(PlanSettings) -> PlanSettings,
    ) -> Self {
        let scene = quadplan::scene::load(scene_file).unwrap();
        let settings = settings(PlanSettings {
            parallel: false,
            ..scene.plan_settings().clone()
        });
        Self::of(scene.problem().clone(), settings, point)
    }

    /// [`Edit::new`] for a problem and settings taken as they are.
    fn of(problem: Problem, settings: PlanSettings, point: usize) -> Self {
        let (cold, moved) = solve_and_drag(problem, &settings, point, 0, 0.5);
        assert_eq!(cold.status, PlanStatus::Converged);
        Self {
            settings,
            cold,
            moved,
        }
    }

    /// The warm re-solve under changed settings; it must converge and hold (`label` names the
    /// change in a failure).
    fn re_solve(
        &self,
        label: usize,
        change: impl Fn(PlanSettings) -> PlanSettings,
    ) -> quadplan::planner::Plan {
        let warm = plan(
            &self.moved,
            &change(self.settings.clone()),
            Some(&self.cold.trajectory),
            Control::default(),
        );
        assert_eq!(warm.status, PlanStatus::Converged, "{label}");
        assert!(warm.verification.holds, "{label}");
        warm
    }
}

#[test]
fn more_second_order_corrections_save_a_warm_re_solve_iterations() {
    // example1-quick, control point 1 moved 0.5 m along x and pinned: with one correction
    // per step the warm re-solve took 186 iterations, with three 46, to the same T. (With the
    // Hessian evaluated at every accepted step: at every third, one correction took 134
    // iterations to another optimum, 5.6445 s, and three 66 to the same 5.6508 s.)
    let edit = Edit::new("scenes/example1-quick.toml", 1, |s| PlanSettings {
        warm_hessian_interval: 1,
        ..s
    });
    assert_eq!(edit.settings.warm_second_order_corrections, 3);
    let re_solve = |corrections: usize| {
        edit.re_solve(corrections, |s| PlanSettings {
            warm_second_order_corrections: corrections,
            ..s
        })
    };
    let (one, three) = (re_solve(1), re_solve(3));
    assert!(
        2 * three.iterations < one.iterations,
        "{} vs {} iterations",
        three.iterations,
        one.iterations
    );
    let change_s = three.trajectory.duration_s() - one.trajectory.duration_s();
    assert!(change_s.abs() < 1e-3, "T changed by {change_s} s");
}

#[test]
fn a_tiny_step_from_inflated_curvature_is_not_taken_for_convergence() {
    // On knots graded 0.75, example2-fine's first step is rejected and its damped-BFGS update
    // inflates the curvature model so much that the next step is 3e-6 long: the solve used to
    // report "converged" there, at T = 7.24 s with no limit binding. The Lagrangian gradient
    // left at that point gives it away; the model restarts and the solve goes on.
    let scene = quadplan::scene::load("scenes/example2-fine.toml").unwrap();
    let mut problem = scene.problem().clone();
    problem.segments[0].motion_knot_grading = 0.75;
    let result = plan(&problem, scene.plan_settings(), None, Control::default());
    assert_eq!(result.status, PlanStatus::Converged);
    assert!(result.verification.holds);
    let duration_s = result.trajectory.duration_s();
    assert!(duration_s < 5.85, "T {duration_s}");
    assert!(!result.binding.is_empty());
}

/// The active-set QP solver (the default), the dense interior-point one and Clarabel lead the
/// SQP to the same verified optimum (on the imposed path, whose few variables keep the
/// Clarabel run short).
#[test]
fn every_qp_solver_reaches_the_same_optimum() {
    use quadplan::planner::sqp::QpSolver;
    let problem = straight_problem(4, true);
    let solve_with = |qp_solver| {
        let mut settings = PlanSettings::default();
        settings.sqp.qp_solver = qp_solver;
        plan(&problem, &settings, None, Control::default())
    };
    let plans = [
        solve_with(QpSolver::Dense),
        solve_with(QpSolver::InteriorPoint),
        solve_with(QpSolver::Clarabel),
    ];
    for p in &plans {
        assert_eq!(
            p.status,
            PlanStatus::Converged,
            "{:?}",
            p.verification.worst_limit()
        );
        assert!(p.verification.holds);
    }
    let t: Vec<f64> = plans.iter().map(|p| p.trajectory.duration_s()).collect();
    for other in &t[1..] {
        assert!((t[0] - other).abs() < 1e-4 * other, "T by solver: {t:?}");
    }
}

#[test]
fn a_warm_re_solve_evaluates_the_hessian_every_third_step_to_the_same_t() {
    // The criterion benchmark's edit: example 1, control point 5 moved 0.5 m along x and
    // pinned. Every third evaluation took it from 26 to 23 iterations, to the same T.
    let edit = Edit::new("scenes/example1.toml", 5, |s| s);
    assert_eq!(edit.settings.warm_hessian_interval, 3);
    let re_solve = |interval: usize| {
        edit.re_solve(interval, |s| PlanSettings {
            warm_hessian_interval: interval,
            ..s
        })
    };
    let (every, third) = (re_solve(1), re_solve(3));
    let change_s = third.trajectory.duration_s() - every.trajectory.duration_s();
    assert!(change_s.abs() < 1e-3, "T changed by {change_s} s");
    assert!(
        third.iterations <= every.iterations,
        "{} vs {} iterations",
        third.iterations,
        every.iterations
    );
}

#[test]
fn a_warm_start_that_fails_falls_back_to_a_cold_solve() {
    // A warm start the SQP cannot use (a NaN control point from a corrupted previous solution)
    // ends unverified; the fallback solves cold and returns that verified result instead.
    let problem = straight_problem(4, false);
    let settings = PlanSettings {
        parallel: false,
        ..PlanSettings::default()
    };
    let cold = plan(&problem, &settings, None, Control::default());
    assert_eq!(cold.status, PlanStatus::Converged);
    let mut broken = cold.trajectory.clone();
    broken.segments[0].path.control_mut()[5] = [f64::NAN; 4];
    let without = PlanSettings {
        cold_fallback: false,
        ..settings.clone()
    };
    let failed = plan(&problem, &without, Some(&broken), Control::default());
    assert!(!failed.status.is_success(), "{:?}", failed.status);
    let rescued = plan(&problem, &settings, Some(&broken), Control::default());
    assert_eq!(rescued.status, PlanStatus::Converged);
    assert!(rescued.verification.holds);
    assert!(
        (rescued.trajectory.duration_s() - cold.trajectory.duration_s()).abs() < 1e-9,
        "{} vs {}",
        rescued.trajectory.duration_s(),
        cold.trajectory.duration_s()
    );
    assert!(rescued.iterations >= cold.iterations);
}

#[test]
fn a_warm_edit_of_the_rich_scene_keeps_a_positive_duration() {
    // Moving example1-fine's control point 9 up by 0.5 m once gave a QP step of −8960 on the
    // duration (bounded below by −1): a huge row value had set the active-set method's
    // tolerance, so its answer passed the method's check; the SQP took it, reached T = −76151 s
    // and the dense check panicked. Bounds are now held to their own size. (The scene had 80
    // samples then; it is solved at that count here, where the defect showed.)
    let (problem, settings) = rich_scene();
    let problem = Problem {
        samples: 80,
        ..problem
    };
    let (cold, moved) = solve_and_drag(problem, &settings, 9, 2, 0.5);
    let warm = plan(
        &moved,
        &settings,
        Some(&cold.trajectory),
        Control::default(),
    );
    let duration = warm.trajectory.duration_s();
    assert!(
        duration.is_finite() && duration > 1.0,
        "T = {duration} ({:?})",
        warm.status
    );
    assert!(!warm.status.is_success() || warm.verification.holds);
}

#[test]
fn a_warm_edit_of_the_rich_scene_samples_every_knot_span_and_converges() {
    // Moving example1-fine's control point 5 by −0.5 m in x: from a first grid with no sample
    // in the narrow end spans of its graded profile, the warm re-solve's first round reached
    // T = 4.958 s with a rotor torque 1282 times its limit between samples, and the refinement
    // rounds (and then the cold fallback) ended at the iteration limit after 969 iterations.
    let (problem, settings) = rich_scene();
    let (cold, moved) = solve_and_drag(problem, &settings, 5, 0, -0.5);
    let warm = plan(
        &moved,
        &settings,
        Some(&cold.trajectory),
        Control::default(),
    );
    assert_eq!(
        warm.status,
        PlanStatus::Converged,
        "{:?}",
        warm.verification.worst_limit()
    );
    assert!(warm.verification.holds);
    // The edit costs a little time, not the 3 % of an optimum lost.
    let duration = warm.trajectory.duration_s();
    assert!((5.288..5.288 * 1.04).contains(&duration), "T = {duration}");
}
