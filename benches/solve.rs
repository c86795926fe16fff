//! Solve times, release build, one thread (`parallel = false`): cold solves of the example scenes,
//! a warm re-solve after moving one control point by 0.5 m, and how the time grows with the
//! number of path control points, motion control points, samples and obstacles; and example 1
//! with each QP solver, under the allocator settings of the `quadplan` binary
//! ([`quadplan::memory::retain_freed_memory`]).
//!
//! Run with `cargo bench --bench solve` (a group at a time: `cargo bench --bench solve -- warm`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use quadplan::planner::obstacles::Obstacle;
use quadplan::planner::sqp::QpSolver;
use quadplan::planner::{plan, Control, PlanSettings, Problem};
use std::time::Duration;

fn load(name: &str) -> (Problem, PlanSettings) {
    // The allocator settings of the `quadplan` binary, which the solves run under there.
    quadplan::memory::retain_freed_memory();
    let path = format!("{}/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    match quadplan::scene::load(&path) {
        Ok(scene) => {
            let mut settings = scene.plan_settings().clone();
            settings.parallel = false;
            (scene.problem().clone(), settings)
        }
        Err(e) => panic!("{e}"),
    }
}

fn cold(c: &mut Criterion) {
    let mut group = c.benchmark_group("cold");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    for name in [
        "example1",
        "example2",
        "example3-shortest",
        "example1-quick",
    ] {
        let (problem, settings) = load(name);
        group.bench_function(name, |b| {
            b.iter(|| plan(&problem, &settings, None, Control::default()))
        });
    }
    // The fine example 1 (Np 9 / Nm 28) takes most of a second a solve (seconds on a slow
    // host): no warm-up beyond the first run.
    group.warm_up_time(Duration::from_millis(1));
    let (problem, settings) = load("example1-fine");
    group.bench_function("example1-fine", |b| {
        b.iter(|| plan(&problem, &settings, None, Control::default()))
    });
    group.finish();
}

/// The SQP's QP subproblems by the active-set solver (the default), by the dense interior-point
/// solver alone and by Clarabel.
fn qp_solver(c: &mut Criterion) {
    let (problem, settings) = load("example1");
    let mut group = c.benchmark_group("qp solver");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    for (name, qp_solver) in [
        ("dense", QpSolver::Dense),
        ("interior point", QpSolver::InteriorPoint),
        ("clarabel", QpSolver::Clarabel),
    ] {
        let mut settings = settings.clone();
        settings.sqp.qp_solver = qp_solver;
        group.bench_function(format!("example1 {name}"), |b| {
            b.iter(|| plan(&problem, &settings, None, Control::default()))
        });
    }
    group.finish();
}

fn warm(c: &mut Criterion) {
    let (problem, settings) = load("example1");
    let solved = plan(&problem, &settings, None, Control::default()).trajectory;
    // The editor's drag: control point 5 pinned 0.5 m away from where the solution had it.
    let mut moved = problem.clone();
    let spec = &mut moved.segments[0];
    let mut control = solved.segments[0].path.control().to_vec();
    control[5][0] += 0.5;
    spec.path = quadplan::planner::Path::new(control).expect("same size as before");
    spec.pinned[5] = true;
    let mut group = c.benchmark_group("warm");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500));
    group.bench_function("example1 control point moved 0.5 m", |b| {
        b.iter(|| plan(&moved, &settings, Some(&solved), Control::default()))
    });
    group.finish();
}

fn scaling(c: &mut Criterion) {
    let (base, settings) = load("example2");
    let mut group = c.benchmark_group("scaling");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(200));
    for nm in [2, 8, 16] {
        let mut p = base.clone();
        p.segments[0].motion_free = nm;
        group.bench_with_input(BenchmarkId::new("motion control points", nm), &p, |b, p| {
            b.iter(|| plan(p, &settings, None, Control::default()))
        });
    }
    for samples in [30, 60, 120, 240] {
        let mut p = base.clone();
        p.samples = samples;
        group.bench_with_input(BenchmarkId::new("samples", samples), &p, |b, p| {
            b.iter(|| plan(p, &settings, None, Control::default()))
        });
    }
    // Obstacles far from the imposed line: they add rows and distance queries, not difficulty.
    for count in [1, 10, 100] {
        let mut p = base.clone();
        p.obstacles = (0..count)
            .map(|k| Obstacle::Sphere {
                center: [13.0, 0.5 + 13.0 * k as f64 / count as f64, 13.0],
                radius: 0.2,
            })
            .collect();
        group.bench_with_input(BenchmarkId::new("obstacles", count), &p, |b, p| {
            b.iter(|| plan(p, &settings, None, Control::default()))
        });
    }
    let (free, free_settings) = load("example1");
    for np in [6, 9, 12] {
        let mut p = free.clone();
        let spec = &mut p.segments[0];
        let ends = spec.path.control();
        let (a, z) = (ends[0], ends[ends.len() - 1]);
        spec.path = quadplan::planner::Path::straight(a, z, np + 2).expect("np >= 4");
        spec.pinned = vec![false; np + 2];
        group.bench_with_input(BenchmarkId::new("path control points", np), &p, |b, p| {
            b.iter(|| plan(p, &free_settings, None, Control::default()))
        });
    }
    group.finish();
}

criterion_group!(benches, cold, warm, qp_solver, scaling);
criterion_main!(benches);
