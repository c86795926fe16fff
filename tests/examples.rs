//! The paper's example scenes: each must converge, hold every limit on the dense re-check, and
//! reach the figure the reference (CasADi + IPOPT on the same model) reached.
//!
//! The bounds are the acceptance figures; the comments give what this planner reaches.

use quadplan::planner::limits::LimitKind;
use quadplan::planner::obstacles::Obstacle;
use quadplan::planner::{plan, Control, Plan, PlanSettings, PlanStatus, Problem};
use quadplan::scene::Scene;

fn load(scene: &str) -> Scene {
    let path = format!("{}/scenes/{scene}.toml", env!("CARGO_MANIFEST_DIR"));
    match quadplan::scene::load(&path) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn solve(scene: &str) -> (Problem, Plan) {
    let scene = load(scene);
    let plan = plan(
        scene.problem(),
        scene.plan_settings(),
        None,
        Control::default(),
    );
    (scene.problem().clone(), plan)
}

/// Distance from `p` to an axis-aligned box (0 inside).
fn distance_to_box(p: [f64; 3], min: [f64; 3], max: [f64; 3]) -> f64 {
    (0..3)
        .map(|c| (min[c] - p[c]).max(p[c] - max[c]).max(0.0).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Checks what every example must satisfy, independently of the planner's own verdict: the
/// trajectory sampled every millisecond (ten times as often as the CLI's CSV by default)
/// holds every limit within the checker's tolerances (rotor speeds and torques 0.1 %,
/// angles 0.01°, clearance and workspace 2 mm).
fn assert_verified(problem: &Problem, plan: &Plan, max_duration_s: f64) {
    assert_eq!(
        plan.status,
        PlanStatus::Converged,
        "{:?}",
        plan.verification
    );
    assert!(plan.verification.holds, "{:?}", plan.verification);
    assert!(plan.verification.samples >= 10 * 60);
    let t = plan.trajectory.duration_s();
    assert!(t <= max_duration_s, "T = {t:.4} s > {max_duration_s} s");
    let vehicle = &plan.trajectory.vehicle;
    let (w_max, w_min) = (vehicle.rotor_speed_max_radps, vehicle.rotor_speed_min_radps);
    for s in plan.trajectory.sample_every(0.001) {
        for w in s.rotor_speed_radps() {
            assert!(w <= w_max * 1.001, "w = {w} at {}", s.t_s);
            assert!(w >= w_min - 0.001 * w_max, "w = {w} at {}", s.t_s);
        }
        for tau in s.torque_nm {
            assert!(tau.abs() <= vehicle.torque_max_nm * 1.001);
        }
        let limit = 10f64.to_radians() + 0.01f64.to_radians();
        for a in s.attitude_rad {
            assert!(a.abs() <= limit, "angle {a} at {}", s.t_s);
        }
        let p = s.position_m;
        let ws = problem.workspace;
        for ((x, lo), hi) in p.iter().zip(ws.min).zip(ws.max) {
            assert!(*x >= lo - 2e-3 && *x <= hi + 2e-3, "outside at {}", s.t_s);
        }
        for o in &problem.obstacles {
            match *o {
                Obstacle::Box {
                    min,
                    max,
                    yaw_rad: 0.0,
                } => {
                    let d = distance_to_box(p, min, max);
                    assert!(
                        d >= problem.vehicle_radius_m - 2e-3,
                        "clearance {d} at {}",
                        s.t_s
                    );
                }
                _ => panic!("the examples' obstacles are axis-aligned boxes"),
            }
        }
    }
}

#[test]
fn example1_free_path_paper_sizes() {
    // Reaches 5.932 s (paper 6.25 s, reference 5.93 s).
    let (problem, plan) = solve("example1");
    assert_verified(&problem, &plan, 5.95);
    assert!(plan
        .binding
        .iter()
        .any(|l| matches!(l, LimitKind::RotorSpeedMax { .. })));
}

#[test]
fn example1_with_bowed_starts_holds_its_figure_at_other_sample_counts() {
    // From the straight line (the default start), 62 and 80 samples reach the other local
    // optimum, 5.9547-5.9548 s; from the line bowed to either side 5.9323-5.9325 s.
    let scene = load("example1");
    let settings = PlanSettings {
        bowed_starts: true,
        ..scene.plan_settings().clone()
    };
    for samples in [62, 80] {
        let mut problem = scene.problem().clone();
        problem.samples = samples;
        let plan = plan(&problem, &settings, None, Control::default());
        assert_eq!(plan.routes_tried, 2);
        assert_verified(&problem, &plan, 5.95);
    }
}

#[test]
fn example2_imposed_line_paper_sizes() {
    // Reaches 6.869 s (paper 7.22 s, reference 6.87 s).
    let (problem, plan) = solve("example2");
    assert_verified(&problem, &plan, 6.90);
}

#[test]
fn example2_fine_within_three_percent_of_the_true_minimum() {
    // True minimum 5.755 s; reaches 5.815 s (+1.0 %) on knots graded 0.5 (5.887 s on uniform
    // knots).
    let (problem, plan) = solve("example2-fine");
    assert_verified(&problem, &plan, 5.755 * 1.03);
}

#[test]
fn example3_shortest_path_resting_at_corners() {
    // Reaches 12.9597 s over four legs (reference 12.96 s, paper 19.41 s).
    let (problem, plan) = solve("example3-shortest");
    assert_verified(&problem, &plan, 12.96);
    assert_eq!(plan.trajectory.segments.len(), 4);
    // The vehicle rests at every corner.
    let mut t = 0.0;
    for segment in &plan.trajectory.segments[..3] {
        t += segment.duration_s;
        assert!(plan.trajectory.sample(t).speed_mps() < 1e-9);
    }
}

#[test]
fn example3_shortest_fine_within_three_percent() {
    // True minimum 12.247 s; reaches 12.384 s (+1.1 %) on knots graded 0.5 (12.410 s uniform).
    let (problem, plan) = solve("example3-shortest-fine");
    assert_verified(&problem, &plan, 12.247 * 1.03);
}

#[test]
fn example3_free_path_finds_the_better_route() {
    // The straight-line start gives the corridor between A and B; the route search finds the
    // one west of A and north of C. Reaches 6.290 s (reference 6.30 s, paper 10.57 s).
    let (problem, plan) = solve("example3-free");
    assert_verified(&problem, &plan, 6.30);
    assert!(plan.routes_tried >= 2);
    for s in plan.trajectory.sample_every(0.01) {
        assert!((s.position_m[2] - 5.0).abs() < 1e-9, "fixed altitude");
    }
}

#[test]
fn torque_limit_binds_when_lowered() {
    let (problem, plan) = solve("torque-limited");
    assert_verified(&problem, &plan, 60.0);
    assert!(
        plan.binding
            .iter()
            .any(|l| matches!(l, LimitKind::RotorTorque { .. })),
        "{:?}",
        plan.binding
    );
}

#[test]
fn example1_fine_within_three_percent_of_the_true_minimum() {
    // Np 9 / Nm 28 on motion knots graded 0.85, 65 samples: reaches 5.440 s (+2.9 %) in about
    // 190 SQP iterations.
    let (problem, plan) = solve("example1-fine");
    assert_verified(&problem, &plan, 5.288 * 1.03);
}

#[test]
fn example1_quick_converges_and_improves_on_the_paper_sizes() {
    // True minimum 5.288 s; Np 9 / Nm 8 reaches 5.568 s (+5.3 %) on motion knots graded 0.7
    // (5.775 s on uniform knots; 5.565 s with bowed starts), well below the paper sizes' 5.95 s.
    let (problem, plan) = solve("example1-quick");
    assert_verified(&problem, &plan, 5.60);
}

#[test]
fn example3_free_fine_goes_below_the_reference() {
    // Nm 16 by continuation from Nm 4 (every route tried at the coarse size), on knots graded
    // 0.3: reaches 6.167 s, below the reference's 6.30 s for the paper sizes and this planner's
    // 6.290 s there.
    let (problem, plan) = solve("example3-free-fine");
    assert_verified(&problem, &plan, 6.19);
    assert!(plan.routes_tried >= 2);
}
