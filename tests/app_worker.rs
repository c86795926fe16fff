//! The planner worker: a burst of requests leaves one solve running, and the last one's result
//! is what comes back.

use quadplan::app::{Worker, WorkerEvent};
use quadplan::scene;
use std::time::{Duration, Instant};

fn wait_for_finish(worker: &mut Worker, timeout: Duration) -> Vec<WorkerEvent> {
    let started = Instant::now();
    let mut events = Vec::new();
    while started.elapsed() < timeout {
        let batch = worker.poll();
        let done = batch
            .iter()
            .any(|e| matches!(e, WorkerEvent::Finished { .. }));
        events.extend(batch);
        if done {
            return events;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    panic!("no result within {timeout:?}");
}

#[test]
fn a_burst_of_requests_solves_only_the_last() {
    let slow = scene::load("scenes/example2-fine.toml").expect("example2-fine loads");
    let fast = scene::load("scenes/example2.toml").expect("example2 loads");
    let mut worker = Worker::new(None);
    for _ in 0..99 {
        worker.request(slow.problem().clone(), slow.plan_settings().clone(), None);
    }
    let last = worker.request(fast.problem().clone(), fast.plan_settings().clone(), None);
    assert_eq!(last, 100);
    let events = wait_for_finish(&mut worker, Duration::from_secs(60));
    assert!(events.iter().all(|e| e.generation() == last));
    assert!(
        events
            .iter()
            .any(|e| matches!(e, WorkerEvent::Iterate { .. })),
        "iterates stream to the UI"
    );
    let Some(WorkerEvent::Finished { plan, .. }) = events.last() else {
        panic!("the last event is the result");
    };
    // example2 has Nm = 2 free motion points, example2-fine 16: the result is the last request's.
    assert_eq!(plan.trajectory.segments[0].motion.free().len(), 2);
    assert!(plan.status.is_success(), "{}", plan.status);
    assert_eq!(worker.max_concurrent_solves(), 1);
    assert!(
        worker.solves_started() < 100,
        "coalesced: {} solves started",
        worker.solves_started()
    );
    std::thread::sleep(Duration::from_millis(50));
    assert!(worker.poll().is_empty(), "nothing after the result");
    assert!(!worker.is_busy());
}

#[test]
fn a_warm_restart_converges() {
    let fast = scene::load("scenes/example2.toml").expect("example2 loads");
    let mut worker = Worker::new(None);
    worker.request(fast.problem().clone(), fast.plan_settings().clone(), None);
    let events = wait_for_finish(&mut worker, Duration::from_secs(60));
    let Some(WorkerEvent::Finished { plan, .. }) = events.last() else {
        panic!("a result");
    };
    let cold_t = plan.trajectory.duration_s();
    worker.request(
        fast.problem().clone(),
        fast.plan_settings().clone(),
        Some(plan.trajectory.clone()),
    );
    let events = wait_for_finish(&mut worker, Duration::from_secs(60));
    let Some(WorkerEvent::Finished { plan, .. }) = events.last() else {
        panic!("a result");
    };
    assert!(plan.status.is_success());
    assert!((plan.trajectory.duration_s() - cold_t).abs() < 1e-3 * cold_t);
}
