//! Developer tool: cold solve, then a warm re-solve after moving control point 5 by 0.5 m.
use quadplan::planner::*;
fn main() {
    let scene = quadplan::scene::load("scenes/example1.toml").expect("scene");
    let mut settings = scene.plan_settings().clone();
    settings.parallel = false;
    let problem = scene.problem().clone();
    let cold = plan(&problem, &settings, None, Control::default());
    println!(
        "cold {:?} T {:.4} its {} {:?}",
        cold.status,
        cold.trajectory.duration_s(),
        cold.iterations,
        cold.solve_time
    );
    let mut moved = problem.clone();
    let mut control = cold.trajectory.segments[0].path.control().to_vec();
    control[5][0] += 0.5;
    moved.segments[0].path = Path::new(control).expect("path");
    moved.segments[0].pinned[5] = true;
    let seen = std::sync::Mutex::new(Vec::new());
    let obs = |p: &Progress| {
        seen.lock()
            .unwrap()
            .push((p.iteration, p.state.duration_s, p.violation));
    };
    let warm = plan(
        &moved,
        &settings,
        Some(&cold.trajectory),
        Control {
            cancel: None,
            observer: Some(&obs),
        },
    );
    println!(
        "warm {:?} T {:.4} its {} {:?}",
        warm.status,
        warm.trajectory.duration_s(),
        warm.iterations,
        warm.solve_time
    );
    for (i, t, v) in seen.lock().unwrap().iter().step_by(5) {
        print!("[{i} {t:.3} {v:.1e}] ");
    }
    println!();
}
