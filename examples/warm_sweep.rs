//! Developer tool: how warm re-solves fare after many small edits.
//!
//! Solves the scene cold, then re-solves it warm after moving every other free path control
//! point by ±0.5 m along each axis (pinning it, as the editor does on a drag), and prints the
//! mean and worst solve time, the iterations and how many did not converge. Usage:
//! `cargo run --release --example warm_sweep -- scenes/example1.toml [-v]`
mod common;

use quadplan::planner::*;
use std::time::Duration;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let file = args.get(1).map_or("scenes/example1.toml", String::as_str);
    let verbose = args.iter().any(|a| a == "-v");
    let scene = common::load_or_exit(file);
    let mut settings = scene.plan_settings().clone();
    settings.parallel = false;
    let problem = scene.problem().clone();
    let cold = plan(&problem, &settings, None, Control::default());
    let solved = cold.trajectory.segments[0].path.control().to_vec();
    let (mut total, mut worst) = (Duration::ZERO, Duration::ZERO);
    let (mut iterations, mut count, mut unconverged) = (0, 0, 0);
    for point in (1..solved.len().saturating_sub(1)).step_by(2) {
        for axis in 0..3 {
            for sign in [-1.0, 1.0] {
                let mut moved = problem.clone();
                let mut control = solved.clone();
                control[point][axis] += 0.5 * sign;
                let Some(path) = Path::new(control) else {
                    eprintln!("bad path");
                    std::process::exit(1);
                };
                moved.segments[0].path = path;
                moved.segments[0].pinned[point] = true;
                let warm = plan(
                    &moved,
                    &settings,
                    Some(&cold.trajectory),
                    Control::default(),
                );
                total += warm.solve_time;
                worst = worst.max(warm.solve_time);
                iterations += warm.iterations;
                count += 1;
                if warm.status != PlanStatus::Converged {
                    unconverged += 1;
                }
                if verbose {
                    println!(
                        "point {point} axis {axis} {sign:+}: {:?} T {:.4} s, {} iterations, \
                         {:?}, worst {:?}",
                        warm.status,
                        warm.trajectory.duration_s(),
                        warm.iterations,
                        warm.solve_time,
                        warm.verification
                            .worst_limit()
                            .map(|w| (w.limit, w.relative))
                    );
                }
            }
        }
    }
    println!(
        "cold {:?} ({} iterations); {count} warm re-solves: mean {:?}, worst {:?}, {iterations} \
         iterations, {unconverged} not converged",
        cold.solve_time,
        cold.iterations,
        total / count.max(1) as u32,
        worst
    );
}
