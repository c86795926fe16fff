use quadplan::planner::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let np: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(9);
    let nm: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2);
    let samples: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(60);
    let imposed = args.get(4).map(|s| s == "imposed").unwrap_or(false);
    let path = Path::straight([1.0, 1.0, 0.0, 0.0], [12.0, 6.0, 9.0, 0.0], np + 2).unwrap();
    let problem = Problem {
        vehicle: Vehicle::default(),
        workspace: Workspace { min: [0.0; 3], max: [14.0; 3] },
        obstacles: vec![],
        vehicle_radius_m: 0.3,
        fixed_altitude_m: None,
        segments: vec![SegmentSpec { pinned: vec![false; np + 2], path, imposed, yaw_free: true, motion_free: nm }],
        samples,
    };
    let mut settings = PlanSettings::default();
    settings.parallel = false;
    let obs = |p: &Progress| { if p.iteration % 10 == 0 { eprintln!("it {} T {:.4} viol {:.2e}", p.iteration, p.state.duration_s, p.violation); } };
    let plan = plan(&problem, &settings, None, Control { cancel: None, observer: Some(&obs) });
    println!("status {:?} T {:.4} its {} time {:?} holds {} maxviol {:.2e} binding {:?}", plan.status, plan.trajectory.duration_s(), plan.iterations, plan.solve_time, plan.verification.holds, plan.verification.max_violation(), plan.binding);
    println!("worst {:?}", plan.verification.worst_limit());
    println!("motion {:?}", plan.trajectory.segments[0].motion.free());
    for c in plan.trajectory.segments[0].path.control() { println!("{:.3?}", c); }
    for k in 0..=20 { let s = plan.trajectory.sample(plan.trajectory.duration_s()*k as f64/20.0); println!("t {:.2} w {:.1?} att {:.2?}", s.t_s, s.rotor_speed_radps(), s.attitude_rad.map(|a| a.to_degrees())); }
}
#[allow(dead_code)]
fn unused() {}
