//! Re-verification of a solved trajectory on a dense grid, in physical units.
//!
//! The optimizer enforces its limits at grid samples only; this check evaluates every limit at
//! (by default) ten times as many instants and reports the worst excess of each.

use super::limits::LimitKind;
use super::obstacles::{Collider, Obstacle};
use super::problem::Problem;
use super::trajectory::{Sample, Trajectory};
use serde::Serialize;

/// Tolerances of the dense check, in the limits' own units. They are ten or more times tighter
/// than what a downstream checker of the CSV allows (0.1 % rotor speed, 0.01°, 2 mm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative excess allowed on rotor speed and torque limits (of w_max for both speed
    /// limits, of τ_max for the torque).
    pub rotor_rel: f64,
    /// Excess allowed on attitude limits, rad.
    pub angle_rad: f64,
    /// Excess allowed on clearance and workspace, m.
    pub distance_m: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self {
            rotor_rel: 1e-4,
            angle_rad: 1e-3_f64.to_radians(),
            distance_m: 2e-4,
        }
    }
}

/// The worst excess over one limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Excess {
    /// Which limit.
    pub limit: LimitKind,
    /// Time of the worst excess, s.
    pub t_s: f64,
    /// Excess in the limit's unit (rad/s, N·m, rad or m); ≤ 0 means it holds there.
    pub excess: f64,
    /// Excess relative to the limit's size (rotor and angle limits: their bound; distances:
    /// 1 m).
    pub relative: f64,
    /// Excess divided by the tolerance: the limit holds when this is at most 1.
    pub tolerance_ratio: f64,
}

/// The result of the dense check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// Number of instants checked.
    pub samples: usize,
    /// Whether every limit holds within tolerance at every instant.
    pub holds: bool,
    /// The worst excess of each limit kind (negative when the limit holds with margin).
    pub worst: Vec<Excess>,
    /// The instants where some limit failed, for grid refinement.
    #[serde(skip)]
    pub failures: Vec<Failure>,
}

/// An instant of the dense check where some limit failed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Failure {
    /// Time (s).
    pub t_s: f64,
    /// The largest excess at that instant over its tolerance (> 1).
    pub tolerance_ratio: f64,
}

impl Verification {
    /// The largest relative excess over all limits (0 when all hold with margin or exactly).
    pub fn max_violation(&self) -> f64 {
        self.worst
            .iter()
            .map(|e| e.relative)
            .fold(0.0_f64, f64::max)
    }

    /// Combines the checks of consecutive segments; `offsets_s[i]` is the start time of part i.
    pub fn merge(parts: &[(f64, Verification)]) -> Verification {
        let mut merged = Verification {
            samples: 0,
            holds: true,
            worst: Vec::new(),
            failures: Vec::new(),
        };
        for (offset, part) in parts {
            merged.samples += part.samples;
            merged.holds &= part.holds;
            merged
                .failures
                .extend(part.failures.iter().map(|f| Failure {
                    t_s: f.t_s + offset,
                    ..*f
                }));
            for e in &part.worst {
                let shifted = Excess {
                    t_s: e.t_s + offset,
                    ..*e
                };
                match merged.worst.iter_mut().find(|w| w.limit == e.limit) {
                    Some(w) if e.relative > w.relative => *w = shifted,
                    Some(_) => {}
                    None => merged.worst.push(shifted),
                }
            }
        }
        merged.worst.sort_by_key(|e| e.limit);
        merged
    }

    /// The limit with the largest relative excess.
    pub fn worst_limit(&self) -> Option<Excess> {
        self.worst
            .iter()
            .copied()
            .max_by(|a, b| a.tolerance_ratio.total_cmp(&b.tolerance_ratio))
    }
}

struct Tracker {
    worst: Vec<Excess>,
}

impl Tracker {
    /// Records one value; returns its excess over the tolerance (NaN counts as infinite).
    fn record(&mut self, limit: LimitKind, t_s: f64, excess: f64, size: f64, tol: f64) -> f64 {
        let excess = if excess.is_nan() {
            f64::INFINITY
        } else {
            excess
        };
        let e = Excess {
            limit,
            t_s,
            excess,
            relative: excess / size,
            tolerance_ratio: excess / tol,
        };
        match self.worst.iter_mut().find(|w| w.limit == limit) {
            Some(w) if e.excess / size > w.relative => *w = e,
            Some(_) => {}
            None => self.worst.push(e),
        }
        e.tolerance_ratio
    }
}

/// Checks every limit of `problem` on `trajectory` at `samples` evenly spaced instants.
pub fn verify(
    problem: &Problem,
    trajectory: &Trajectory,
    samples: usize,
    tol: &Tolerances,
) -> Verification {
    let colliders: Vec<Collider> = problem.obstacles.iter().map(Obstacle::collider).collect();
    let total = trajectory.duration_s();
    let n = samples.max(2);
    let mut tracker = Tracker { worst: Vec::new() };
    let mut failures = Vec::new();
    for k in 0..n {
        let t = total * k as f64 / (n - 1) as f64;
        let sample = trajectory.sample(t);
        let tolerance_ratio = check_sample(problem, &colliders, &sample, tol, &mut tracker);
        if tolerance_ratio > 1.0 {
            failures.push(Failure {
                t_s: t,
                tolerance_ratio,
            });
        }
    }
    let holds = failures.is_empty() && total.is_finite();
    tracker.worst.sort_by_key(|e| e.limit);
    Verification {
        samples: n,
        holds,
        worst: tracker.worst,
        failures,
    }
}

/// Records every limit at one sample; returns the largest excess over its tolerance (a
/// failure where above 1).
fn check_sample(
    problem: &Problem,
    colliders: &[Collider],
    s: &Sample,
    tol: &Tolerances,
    tracker: &mut Tracker,
) -> f64 {
    let v = &problem.vehicle;
    let mut worst_ratio = f64::NEG_INFINITY;
    for (i, &w) in s.rotor_speed_radps().iter().enumerate() {
        let rotor = i as u8 + 1;
        let (max, min, tau_max) = (
            v.rotor_speed_max_radps,
            v.rotor_speed_min_radps,
            v.torque_max_nm,
        );
        let kind = LimitKind::RotorSpeedMax { rotor };
        worst_ratio =
            worst_ratio.max(tracker.record(kind, s.t_s, w - max, max, tol.rotor_rel * max));
        // Relative to w_max, as the optimizer scales both rotor rows: a share of the small
        // w_min would sit below the optimizer's own feasibility tolerance for that row.
        let kind = LimitKind::RotorSpeedMin { rotor };
        worst_ratio =
            worst_ratio.max(tracker.record(kind, s.t_s, min - w, min, tol.rotor_rel * max));
        let kind = LimitKind::RotorTorque { rotor };
        let excess = s.torque_nm[i].abs() - tau_max;
        worst_ratio =
            worst_ratio.max(tracker.record(kind, s.t_s, excess, tau_max, tol.rotor_rel * tau_max));
    }
    let [alpha, beta, gamma] = s.attitude_rad;
    for (kind, value, limit) in [
        (LimitKind::Yaw, alpha, v.yaw_max_rad),
        (LimitKind::Pitch, beta, v.pitch_max_rad),
        (LimitKind::Roll, gamma, v.roll_max_rad),
    ] {
        worst_ratio =
            worst_ratio.max(tracker.record(kind, s.t_s, value.abs() - limit, limit, tol.angle_rad));
    }
    let ws = problem.workspace;
    let p = s.position_m;
    let ws_excess = (0..3)
        .map(|c| (ws.min[c] - p[c]).max(p[c] - ws.max[c]))
        .fold(f64::NEG_INFINITY, f64::max);
    worst_ratio = worst_ratio.max(tracker.record(
        LimitKind::Workspace,
        s.t_s,
        ws_excess,
        1.0,
        tol.distance_m,
    ));
    for (o, collider) in colliders.iter().enumerate() {
        let excess = problem.vehicle_radius_m - collider.clearance(p).distance_m;
        let kind = LimitKind::Clearance { obstacle: o };
        worst_ratio = worst_ratio.max(tracker.record(kind, s.t_s, excess, 1.0, tol.distance_m));
    }
    worst_ratio
}
