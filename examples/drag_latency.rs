//! Developer tool: how soon the editor's worker shows a re-planned trajectory after a drag.
//!
//! Solves the scene, then asks the worker (as the editor does on releasing a drag) to re-plan
//! with control point 5 moved 0.5 m in x and pinned, warm from the solution, and prints the time
//! to the first streamed iterate and to the verified result. Usage:
//! `cargo run --release --example drag_latency -- scenes/example1.toml`
mod common;

use quadplan::app::{Worker, WorkerEvent};
use quadplan::planner::{plan, Control, Path};
use std::time::{Duration, Instant};

fn main() {
    let file = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenes/example1.toml".into());
    let scene = common::load_or_exit(&file);
    let settings = scene.plan_settings().clone();
    let solved = plan(scene.problem(), &settings, None, Control::default()).trajectory;
    let mut worker = Worker::new(None);
    for round in 0..5 {
        let mut moved = scene.problem().clone();
        let spec = &mut moved.segments[0];
        let mut control = solved.segments[0].path.control().to_vec();
        control[5][0] += 0.5 * if round % 2 == 0 { 1.0 } else { -1.0 };
        let Some(path) = Path::new(control) else {
            eprintln!("bad path");
            std::process::exit(1);
        };
        spec.path = path;
        spec.pinned[5] = true;
        let asked = Instant::now();
        worker.request(moved, settings.clone(), Some(solved.clone()));
        let mut first = None;
        loop {
            let events = worker.poll();
            if first.is_none()
                && events
                    .iter()
                    .any(|e| matches!(e, WorkerEvent::Iterate { .. }))
            {
                first = Some(asked.elapsed());
            }
            if let Some(WorkerEvent::Finished { plan, .. }) = events
                .iter()
                .find(|e| matches!(e, WorkerEvent::Finished { .. }))
            {
                println!(
                    "first iterate {:?}, result {:?} ({}, T {:.4} s, {} iterations)",
                    first.unwrap_or_default(),
                    asked.elapsed(),
                    plan.status,
                    plan.trajectory.duration_s(),
                    plan.iterations
                );
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}
