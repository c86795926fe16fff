//! What the UI knows about planning: the streamed iterates of the running solve, the last
//! finished plan, the convergence history and the status line.

use super::worker::WorkerEvent;
use crate::planner::{Plan, PlanStatus, Trajectory, Vehicle};
use std::time::Instant;

/// The planning state shown by the editor.
#[derive(Default)]
pub struct SolveState {
    /// The last finished plan of the current scene.
    pub plan: Option<Plan>,
    /// The trajectory at the latest iterate (the path animates while it converges).
    pub live: Option<Trajectory>,
    /// `(iterate number, T in s)` for every streamed iterate of the current solve.
    pub history: Vec<[f64; 2]>,
    /// Whether a solve for the current scene is running.
    pub running: bool,
    /// SQP iteration of the latest iterate.
    pub iteration: usize,
    /// Grid violation of the latest iterate.
    pub violation: f64,
    /// Plans finished since the editor started (every finished re-plan counts).
    pub finished_count: usize,
    /// Grows whenever [`SolveState::trajectory`] or the history may have changed (plots and the
    /// drawn path are rebuilt only then).
    pub version: u64,
    started_at: Option<Instant>,
}

impl SolveState {
    /// Forgets everything about the previous scene (another scene was opened); the version
    /// keeps growing.
    pub fn reset(&mut self) {
        *self = SolveState {
            version: self.version + 1,
            finished_count: self.finished_count,
            ..SolveState::default()
        };
    }

    /// A new solve was requested; `warm` is the trajectory it starts from.
    pub fn restart(&mut self, warm: Option<Trajectory>) {
        self.version += 1;
        self.running = true;
        self.history.clear();
        self.iteration = 0;
        self.violation = f64::NAN;
        self.live = warm;
        self.started_at = Some(Instant::now());
    }

    /// Folds in an event of the current request.
    pub fn apply(&mut self, event: WorkerEvent, vehicle: &Vehicle) {
        self.version += 1;
        match event {
            WorkerEvent::Iterate {
                route,
                segment,
                iteration,
                violation,
                state,
                ..
            } => {
                // Several routes run in parallel: animate the first one only.
                if route != 0 {
                    return;
                }
                self.iteration = iteration;
                self.violation = violation;
                let live = self.live.get_or_insert_with(|| Trajectory {
                    vehicle: *vehicle,
                    segments: Vec::new(),
                });
                live.vehicle = *vehicle;
                let count = live.segments.len();
                if let Some(s) = live.segments.get_mut(segment) {
                    *s = *state;
                } else if segment == count {
                    live.segments.push(*state);
                }
                let k = self.history.len() as f64;
                self.history.push([k, live.duration_s()]);
            }
            WorkerEvent::Finished { plan, .. } => {
                self.running = false;
                self.live = None;
                self.finished_count += 1;
                self.plan = Some(*plan);
            }
        }
    }

    /// The trajectory to draw: the live iterate while solving, else the last plan's.
    pub fn trajectory(&self) -> Option<&Trajectory> {
        if self.running {
            self.live
                .as_ref()
                .filter(|t| !t.segments.is_empty())
                .or(self.plan.as_ref().map(|p| &p.trajectory))
        } else {
            self.plan.as_ref().map(|p| &p.trajectory)
        }
    }

    /// The finished solution to warm-start the next solve from.
    pub fn warm_start(&self) -> Option<Trajectory> {
        self.plan.as_ref().map(|p| p.trajectory.clone())
    }

    /// One line: iteration, T, violation, solve time and outcome.
    pub fn status_text(&self) -> String {
        if self.running {
            let elapsed = self.started_at.map_or(0.0, |t| t.elapsed().as_secs_f64());
            let t = self
                .trajectory()
                .map_or(String::from("–"), |t| format!("{:.3} s", t.duration_s()));
            return format!(
                "solving… iteration {}, T = {t}, violation {:.1e}, {elapsed:.1} s",
                self.iteration, self.violation
            );
        }
        let Some(plan) = &self.plan else {
            return "not solved yet".to_owned();
        };
        let outcome = outcome_text(plan);
        format!(
            "{outcome}: T = {:.3} s, {} iterations, violation {:.1e}, solved in {:.2} s",
            plan.trajectory.duration_s(),
            plan.iterations,
            plan.verification.max_violation(),
            plan.solve_time.as_secs_f64()
        )
    }
}

/// "converged", "infeasible (binding: …)" or "stopped (…)".
fn outcome_text(plan: &Plan) -> String {
    let binding = plan
        .binding
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    match plan.status {
        PlanStatus::Converged => "converged".to_owned(),
        PlanStatus::Infeasible if binding.is_empty() => "infeasible".to_owned(),
        PlanStatus::Infeasible => format!("infeasible (binding: {binding})"),
        other => format!("stopped ({other})"),
    }
}
