//! Developer tool: solve a scene file and print a summary with rotor speeds along the way.
mod common;

use quadplan::planner::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = common::load_or_exit(args.get(1).map_or("scenes/example1.toml", String::as_str));
    let settings = scene.plan_settings().clone();
    let plan = plan(scene.problem(), &settings, None, Control::default());
    println!(
        "status {:?} T {:.4} its {} time {:?} holds {} maxviol {:.2e} routes {} kept {} binding {:?}",
        plan.status,
        plan.trajectory.duration_s(),
        plan.iterations,
        plan.solve_time,
        plan.verification.holds,
        plan.verification.max_violation(),
        plan.routes_tried,
        plan.route,
        plan.binding
    );
    println!("worst {:?}", plan.verification.worst_limit());
    if args.len() > 2 {
        per_segment(scene.problem(), &settings);
    }
    for seg in &plan.trajectory.segments {
        println!("segment T {:.4}", seg.duration_s);
        if std::env::var_os("DEV_CONTROL").is_some() {
            for p in seg.path.control() {
                println!(
                    "  path {:8.4} {:8.4} {:8.4} yaw {:8.4}",
                    p[0], p[1], p[2], p[3]
                );
            }
            println!("  motion {:?}", seg.motion.control());
        }
    }
}

/// Solve each segment of a multi-segment scene alone (debugging aid).
#[allow(dead_code)]
pub fn per_segment(problem: &Problem, settings: &PlanSettings) {
    for (i, spec) in problem.segments.iter().enumerate() {
        let single = Problem {
            segments: vec![spec.clone()],
            ..problem.clone()
        };
        let p = plan(&single, settings, None, Control::default());
        println!(
            "seg {i}: {:?} T {:.4} its {} holds {} worst {:?}",
            p.status,
            p.trajectory.duration_s(),
            p.iterations,
            p.verification.holds,
            p.verification.worst_limit().map(|w| (w.limit, w.relative))
        );
    }
}
