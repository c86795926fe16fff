//! The background planner: one thread, one solve at a time, the newest request wins.
//!
//! [`Worker::request`] cancels the running solve and queues a new one; requests that arrive
//! while a solve starts are coalesced, so a burst of edits leaves one solve running: the last.
//! Every iterate streams back as [`WorkerEvent::Iterate`] so the path animates as it converges;
//! [`Worker::poll`] returns the events of the newest request only.

use crate::planner::{plan, Control, Plan, PlanSettings, Problem, Progress, Segment, Trajectory};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

/// Something the worker reports, tagged with the request it belongs to.
#[derive(Debug, Clone)]
pub enum WorkerEvent {
    /// One SQP iterate of the running solve.
    Iterate {
        /// The request this solve answers.
        generation: u64,
        /// Route index (0 with a single route).
        route: usize,
        /// Segment index.
        segment: usize,
        /// SQP iteration within the current run.
        iteration: usize,
        /// Worst normalised violation on the optimisation grid.
        violation: f64,
        /// The segment at this iterate.
        state: Box<Segment>,
    },
    /// The solve ended (converged, infeasible, limits or cancelled).
    Finished {
        /// The request this solve answers.
        generation: u64,
        /// The outcome.
        plan: Box<Plan>,
    },
}

impl WorkerEvent {
    /// The request this event belongs to.
    pub fn generation(&self) -> u64 {
        match self {
            WorkerEvent::Iterate { generation, .. } | WorkerEvent::Finished { generation, .. } => {
                *generation
            }
        }
    }
}

struct Request {
    generation: u64,
    problem: Problem,
    settings: PlanSettings,
    warm: Option<Trajectory>,
}

/// State shared by the UI side and the solver thread.
struct Shared {
    /// The newest request's generation.
    latest: AtomicU64,
    /// The cancel flag of the running solve.
    current_cancel: Mutex<Option<Arc<AtomicBool>>>,
    /// Solves running now (0 or 1).
    running: AtomicUsize,
    /// Most solves ever seen running at once.
    max_running: AtomicUsize,
    /// Solves started since the worker was created.
    started: AtomicUsize,
}

/// Called from the solver thread whenever an event is ready (e.g. to request a repaint).
pub type Waker = Box<dyn Fn() + Send + Sync>;

/// A planner thread with a cancel-and-restart request queue.
pub struct Worker {
    requests: Option<Sender<Request>>,
    events: Receiver<WorkerEvent>,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<()>>,
}

impl Worker {
    /// Starts the thread; `waker` is called after every event sent (may be `None`).
    pub fn new(waker: Option<Waker>) -> Self {
        let (request_tx, request_rx) = channel::<Request>();
        let (event_tx, event_rx) = channel::<WorkerEvent>();
        let shared = Arc::new(Shared {
            latest: AtomicU64::new(0),
            current_cancel: Mutex::new(None),
            running: AtomicUsize::new(0),
            max_running: AtomicUsize::new(0),
            started: AtomicUsize::new(0),
        });
        let thread_shared = Arc::clone(&shared);
        let thread = std::thread::Builder::new()
            .name("quadplan planner".into())
            .spawn(move || run(&request_rx, &event_tx, &thread_shared, waker.as_ref()))
            .ok();
        Self {
            requests: Some(request_tx),
            events: event_rx,
            shared,
            thread,
        }
    }

    /// Cancels the running solve and plans `problem` next, warm from `warm` when given.
    /// Returns the request's generation.
    pub fn request(
        &mut self,
        problem: Problem,
        settings: PlanSettings,
        warm: Option<Trajectory>,
    ) -> u64 {
        let generation = self.shared.latest.fetch_add(1, Ordering::SeqCst) + 1;
        if let Ok(guard) = self.shared.current_cancel.lock() {
            if let Some(flag) = guard.as_ref() {
                flag.store(true, Ordering::SeqCst);
            }
        }
        if let Some(tx) = &self.requests {
            // A send fails only when the thread is gone; the UI then shows no new result.
            let _ = tx.send(Request {
                generation,
                problem,
                settings,
                warm,
            });
        }
        generation
    }

    /// The events that arrived since the last call, for the newest request only.
    pub fn poll(&mut self) -> Vec<WorkerEvent> {
        let latest = self.latest_generation();
        self.events
            .try_iter()
            .filter(|e| e.generation() == latest)
            .collect()
    }

    /// The generation of the newest request (0 before the first).
    pub fn latest_generation(&self) -> u64 {
        self.shared.latest.load(Ordering::SeqCst)
    }

    /// Whether a solve is running now.
    pub fn is_busy(&self) -> bool {
        self.shared.running.load(Ordering::SeqCst) > 0
    }

    /// The most solves ever seen running at the same time (1 once any ran).
    pub fn max_concurrent_solves(&self) -> usize {
        self.shared.max_running.load(Ordering::SeqCst)
    }

    /// Solves started so far (coalesced requests never start one).
    pub fn solves_started(&self) -> usize {
        self.shared.started.load(Ordering::SeqCst)
    }

    /// Whether the solver thread is alive.
    pub fn is_alive(&self) -> bool {
        self.thread.as_ref().is_some_and(|t| !t.is_finished())
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        if let Ok(guard) = self.shared.current_cancel.lock() {
            if let Some(flag) = guard.as_ref() {
                flag.store(true, Ordering::SeqCst);
            }
        }
        // Closing the channel ends the thread's loop after the cancelled solve returns.
        self.requests = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

fn run(
    requests: &Receiver<Request>,
    events: &Sender<WorkerEvent>,
    shared: &Shared,
    waker: Option<&Waker>,
) {
    let wake = || {
        if let Some(w) = waker {
            w();
        }
    };
    while let Ok(mut request) = requests.recv() {
        // Coalesce a burst: only the newest request is worth solving.
        while let Ok(newer) = requests.try_recv() {
            request = newer;
        }
        let cancel = Arc::new(AtomicBool::new(false));
        if let Ok(mut guard) = shared.current_cancel.lock() {
            *guard = Some(Arc::clone(&cancel));
        }
        // A request that came in before the flag was published must still cancel this solve.
        if shared.latest.load(Ordering::SeqCst) != request.generation {
            continue;
        }
        let generation = request.generation;
        let now_running = shared.running.fetch_add(1, Ordering::SeqCst) + 1;
        shared.max_running.fetch_max(now_running, Ordering::SeqCst);
        shared.started.fetch_add(1, Ordering::SeqCst);
        let observer = |progress: &Progress| {
            if shared.latest.load(Ordering::SeqCst) != generation {
                cancel.store(true, Ordering::SeqCst);
                return;
            }
            let _ = events.send(WorkerEvent::Iterate {
                generation,
                route: progress.route,
                segment: progress.segment,
                iteration: progress.iteration,
                violation: progress.violation,
                state: Box::new(progress.state.clone()),
            });
            wake();
        };
        let result = plan(
            &request.problem,
            &request.settings,
            request.warm.as_ref(),
            Control {
                cancel: Some(&cancel),
                observer: Some(&observer),
            },
        );
        shared.running.fetch_sub(1, Ordering::SeqCst);
        let _ = events.send(WorkerEvent::Finished {
            generation,
            plan: Box::new(result),
        });
        wake();
    }
}
