//! Developer tool: how close richer splines bring example 1 to its true minimum time (5.288 s).
//!
//! Solves `scenes/example1-quick.toml` as shipped, then the same scene with `NP` path control
//! points, `NM` free motion control points on knots graded by `GRADING` and `SAMPLES` samples,
//! started from the shipped solution: its path refitted by least squares to `NP` points and its
//! motion profile resampled (Schoenberg) to `NM`. The resampled profile no longer holds the
//! limits at the shipped T, so the planner first slows it down until it does. Prints status, T,
//! iterations and solve time of both. Usage:
//! `cargo run --release --example richer_splines -- NP NM GRADING SAMPLES`
//! (for example `17 24 0.9 120`).
mod common;

use nalgebra::DMatrix;
use quadplan::planner::spline::BSplineBasis;
use quadplan::planner::*;

/// Least-squares fit of `path` by a path of `count` control points with the same end points.
fn refit(path: &Path, count: usize) -> Option<Path> {
    let basis = BSplineBasis::new(count)?;
    let first = *path.control().first()?;
    let last = *path.control().last()?;
    let samples = 40 * count;
    let interior = count - 2;
    let mut a = DMatrix::<f64>::zeros(samples, interior);
    let mut rhs = DMatrix::<f64>::zeros(samples, 4);
    for r in 0..samples {
        let u = r as f64 / (samples - 1) as f64;
        let b = basis.eval(u);
        let target = path.derivatives(u)[0];
        let mut known = [0.0; 4];
        for (j, &w) in b.d[0].iter().enumerate() {
            match b.first + j {
                0 => (0..4).for_each(|c| known[c] += w * first[c]),
                i if i == count - 1 => (0..4).for_each(|c| known[c] += w * last[c]),
                i => a[(r, i - 1)] = w,
            }
        }
        for c in 0..4 {
            rhs[(r, c)] = target[c] - known[c];
        }
    }
    let x = a.svd(true, true).solve(&rhs, 1e-12).ok()?;
    let mut control = vec![first];
    control.extend((0..interior).map(|i| [x[(i, 0)], x[(i, 1)], x[(i, 2)], x[(i, 3)]]));
    control.push(last);
    Path::new(control)
}

fn report(label: &str, plan: &Plan) {
    println!(
        "{label}: {:?} T {:.4} s, {} iterations, {:.2} s, worst dense-check excess {:.2e}",
        plan.status,
        plan.trajectory.duration_s(),
        plan.iterations,
        plan.solve_time.as_secs_f64(),
        plan.verification.max_violation()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parsed = (
        args.first().and_then(|v| v.parse::<usize>().ok()),
        args.get(1).and_then(|v| v.parse::<usize>().ok()),
        args.get(2).and_then(|v| v.parse::<f64>().ok()),
        args.get(3).and_then(|v| v.parse::<usize>().ok()),
    );
    let (Some(np), Some(nm), Some(grading), Some(samples)) = parsed else {
        eprintln!("usage: richer_splines NP NM GRADING SAMPLES (for example 17 24 0.9 120)");
        std::process::exit(2);
    };
    let scene = common::load_or_exit("scenes/example1-quick.toml");
    let mut settings = scene.plan_settings().clone();
    settings.parallel = false;
    let problem = scene.problem().clone();
    let shipped = plan(&problem, &settings, None, Control::default());
    report("shipped sizes", &shipped);
    let Some(solved) = shipped.trajectory.segments.first() else {
        return;
    };
    let ends = (solved.path.control().first(), solved.path.control().last());
    let (Some(&start), Some(&goal), Some(path)) = (ends.0, ends.1, refit(&solved.path, np)) else {
        eprintln!("NP must be at least 6");
        std::process::exit(2);
    };
    let mut richer = problem.clone();
    let Some(spec) = richer.segments.first_mut() else {
        return;
    };
    spec.path = match Path::straight(start, goal, np) {
        Some(p) => p,
        None => return,
    };
    spec.pinned = vec![false; np];
    spec.motion_free = nm;
    spec.motion_knot_grading = grading;
    richer.samples = samples;
    let warm = Trajectory {
        vehicle: shipped.trajectory.vehicle,
        segments: vec![Segment {
            path,
            motion: solved.motion.resampled(nm, grading),
            duration_s: solved.duration_s,
        }],
    };
    let result = plan(&richer, &settings, Some(&warm), Control::default());
    report(
        &format!("Np {np}, Nm {nm}, grading {grading}, {samples} samples"),
        &result,
    );
}
