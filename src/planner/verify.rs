//! Re-verification of a solved trajectory on a dense grid, in physical units.
//!
//! The optimizer enforces its limits at grid samples only; this check evaluates every limit at
//! (by default) ten times as many instants and reports the worst excess of each.

use super::limits::LimitKind;
use super::obstacles::{Collider, Obstacle};
use super::problem::Problem;
use super::trajectory::{Sample, Trajectory};
use serde::Serialize;

/// Tolerances of the dense check, in the limits' own units: half of what a downstream checker of
/// the CSV allows (0.1 % rotor speed, 0.01°, 2 mm). The other half covers the instants between
/// the check's samples, where a CSV's rows fall: since the check samples every kink exactly, the
/// excess there grows with the square of the spacing (measured: the shipped scenes resampled
/// every 0.1 ms stay within these tolerances).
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
            rotor_rel: 5e-4,
            angle_rad: 5e-3_f64.to_radians(),
            distance_m: 1e-3,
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
        let mut worst = Tracker::default();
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
                worst.keep(Excess {
                    t_s: e.t_s + offset,
                    ..*e
                });
            }
        }
        merged.worst = worst.into_sorted();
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

/// The worst excess of each limit seen so far.
#[derive(Default)]
struct Tracker {
    worst: Vec<Excess>,
    /// Per [`slot`] of a limit, its index in `worst` (`usize::MAX` while unseen): a search of
    /// `worst` on every value took a quarter of a solve among 100 obstacles.
    index: Vec<usize>,
}

/// A dense index per limit: the rotors' 12 first, then the angles and the workspace, then one
/// per obstacle.
fn slot(limit: LimitKind) -> usize {
    let rotor = |r: u8| usize::from(r.clamp(1, 4)) - 1;
    match limit {
        LimitKind::RotorSpeedMax { rotor: r } => rotor(r),
        LimitKind::RotorSpeedMin { rotor: r } => 4 + rotor(r),
        LimitKind::RotorTorque { rotor: r } => 8 + rotor(r),
        LimitKind::Pitch => 12,
        LimitKind::Roll => 13,
        LimitKind::Yaw => 14,
        LimitKind::Workspace => 15,
        LimitKind::Clearance { obstacle } => 16 + obstacle,
    }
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
        self.keep(e);
        e.tolerance_ratio
    }

    /// Keeps `e` where it is its limit's first or largest relative excess.
    fn keep(&mut self, e: Excess) {
        let k = slot(e.limit);
        if k >= self.index.len() {
            self.index.resize(k + 1, usize::MAX);
        }
        // A rotor numbered outside 1..=4 shares a slot: only there is the search needed.
        let found = match self.index[k] {
            usize::MAX => None,
            i if self.worst[i].limit == e.limit => Some(i),
            _ => self.worst.iter().position(|w| w.limit == e.limit),
        };
        match found {
            Some(i) if e.relative > self.worst[i].relative => self.worst[i] = e,
            Some(_) => {}
            None => {
                self.index[k] = self.worst.len();
                self.worst.push(e);
            }
        }
    }

    /// Each limit's worst excess, in the limits' order.
    fn into_sorted(mut self) -> Vec<Excess> {
        self.worst.sort_by_key(|e| e.limit);
        self.worst
    }
}

/// Checks every limit of `problem` on `trajectory` at `samples` evenly spaced instants, and
/// besides at both ends of every segment (the rotor speeds jump at a rest between two segments,
/// so each side is checked) and at every instant where the rotor speeds may have a kink
/// ([`Segment::kinks_s`]): a limit that peaks there sharply would otherwise be seen only to
/// within the spacing's first power.
///
/// [`Segment::kinks_s`]: super::trajectory::Segment::kinks_s
pub fn verify(
    problem: &Problem,
    trajectory: &Trajectory,
    samples: usize,
    tol: &Tolerances,
) -> Verification {
    let colliders: Vec<Collider> = problem.obstacles.iter().map(Obstacle::collider).collect();
    let total = trajectory.duration_s();
    let n = samples.max(2);
    let uniform = |k: usize| total * k as f64 / (n - 1) as f64;
    let mut tracker = Tracker::default();
    let mut failures = Vec::new();
    let mut checked = 0;
    let mut check = |sample: &Sample| {
        checked += 1;
        let tolerance_ratio = check_sample(problem, &colliders, sample, tol, &mut tracker);
        if tolerance_ratio > 1.0 {
            failures.push(Failure {
                t_s: sample.t_s,
                tolerance_ratio,
            });
        }
    };
    if trajectory.segments.is_empty() {
        for k in 0..n {
            check(&trajectory.sample(uniform(k)));
        }
    }
    let mut offset_s = 0.0;
    let mut next = 0;
    let last = trajectory.segments.len().saturating_sub(1);
    for (i, segment) in trajectory.segments.iter().enumerate() {
        let end_s = offset_s + segment.duration_s;
        // The even instants within this segment (the last segment takes the rest, so that a
        // broken duration still checks every instant somewhere), its ends and its kinks.
        let mut instants = vec![offset_s, end_s];
        while next < n && (uniform(next) <= end_s || i == last) {
            instants.push(uniform(next));
            next += 1;
        }
        instants.extend(
            segment
                .kinks_s()
                .iter()
                .map(|s| offset_s + s * segment.duration_s),
        );
        instants.sort_by(f64::total_cmp);
        instants.dedup();
        for t_s in instants {
            let mut sample = segment.sample(&trajectory.vehicle, t_s - offset_s);
            sample.t_s = t_s;
            sample.segment = i;
            check(&sample);
        }
        offset_s = end_s;
    }
    let holds = failures.is_empty() && total.is_finite();
    Verification {
        samples: checked,
        holds,
        worst: tracker.into_sorted(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::model::Vehicle;
    use crate::planner::problem::{SegmentSpec, Workspace};
    use crate::planner::trajectory::{Motion, Path, Segment};

    fn problem(vehicle: Vehicle, path: &Path) -> Problem {
        Problem {
            vehicle,
            workspace: Workspace {
                min: [-100.0; 3],
                max: [100.0; 3],
            },
            obstacles: Vec::new(),
            vehicle_radius_m: 0.3,
            fixed_altitude_m: None,
            segments: vec![SegmentSpec {
                path: path.clone(),
                pinned: vec![false; path.control().len()],
                imposed: true,
                yaw_free: false,
                motion_free: 4,
                motion_knot_grading: 0.0,
            }],
            samples: 20,
        }
    }

    fn highest_rotor_speed(samples: impl Iterator<Item = Sample>) -> (f64, f64) {
        samples
            .flat_map(|s| s.rotor_speed_radps().map(|w| (w, s.t_s)))
            .fold(
                (f64::NEG_INFINITY, 0.0),
                |a, b| if b.0 > a.0 { b } else { a },
            )
    }

    /// Puts w_max between the highest rotor speed at `samples` even instants (sampled as the
    /// trajectory's own `sample` does) and the highest on a scan 5000 times as fine within each
    /// segment, ends included; the dense check must find the excess, where the scan found it.
    fn assert_caught_between_even_samples(trajectory: &Trajectory, samples: usize) -> f64 {
        let total = trajectory.duration_s();
        let even = (0..samples).map(|k| trajectory.sample(total * k as f64 / (samples - 1) as f64));
        let (even_max, _) = highest_rotor_speed(even);
        let mut offset = 0.0;
        let mut fine = Vec::new();
        for segment in &trajectory.segments {
            let n = 5000 * samples;
            fine.extend((0..=n).map(|k| {
                let t = segment.duration_s * k as f64 / n as f64;
                let mut s = segment.sample(&trajectory.vehicle, t);
                s.t_s = offset + t;
                s
            }));
            offset += segment.duration_s;
        }
        let (fine_max, t_max) = highest_rotor_speed(fine.into_iter());
        // The premise: the peak lies between the even instants, by a clear margin.
        assert!(fine_max > even_max + 1e-3, "{fine_max} vs {even_max}");
        let mut vehicle = trajectory.vehicle;
        vehicle.rotor_speed_max_radps = 0.5 * (even_max + fine_max);
        vehicle.pitch_max_rad = 1.0;
        vehicle.roll_max_rad = 1.0;
        let checked = Trajectory {
            vehicle,
            segments: trajectory.segments.clone(),
        };
        let tol = Tolerances {
            rotor_rel: 1e-12,
            ..Tolerances::default()
        };
        let v = verify(
            &problem(vehicle, &trajectory.segments[0].path),
            &checked,
            samples,
            &tol,
        );
        assert!(!v.holds);
        let worst = v.worst_limit().expect("some limit");
        assert!(matches!(worst.limit, LimitKind::RotorSpeedMax { .. }));
        // Within the scan's spacing of the scan's peak, and at least as high.
        assert!((worst.t_s - t_max).abs() <= total / (5000 * samples) as f64 + 1e-12);
        assert!(worst.excess >= fine_max - vehicle.rotor_speed_max_radps - 1e-9);
        worst.t_s
    }

    #[test]
    fn a_peak_on_a_kink_between_the_even_samples_is_found() {
        // Along a straight line the acceleration is the line times λ''/T², and the snap's
        // λ'''' is piecewise linear: the differential rotor speeds peak on the motion's knots.
        let path = Path::straight([0.0, 0.0, 5.0, 0.0], [6.0, 0.0, 5.0, 0.0], 6).unwrap();
        let segment = Segment {
            path,
            motion: Motion::new(&[0.05, 0.3, 0.7, 0.95]),
            duration_s: 4.0,
        };
        let kinks: Vec<f64> = segment.kinks_s().iter().map(|s| s * 4.0).collect();
        let trajectory = Trajectory {
            vehicle: Vehicle::default(),
            segments: vec![segment],
        };
        let t = assert_caught_between_even_samples(&trajectory, 20);
        assert!(kinks.iter().any(|k| (k - t).abs() < 1e-12), "{t} {kinks:?}");
    }

    #[test]
    fn both_sides_of_a_rest_between_segments_are_checked() {
        // A gentle leg, then a brisk one: the rotor speeds jump at the rest between them (the
        // snap does), and the brisk leg's first instant is where they peak; the trajectory's own
        // `sample` gives the gentle leg's last instant there.
        let gentle = Path::straight([0.0, 0.0, 5.0, 0.0], [1.0, 0.0, 5.0, 0.0], 6).unwrap();
        let brisk = Path::straight([1.0, 0.0, 5.0, 0.0], [1.0, 3.0, 5.0, 0.0], 6).unwrap();
        let trajectory = Trajectory {
            vehicle: Vehicle::default(),
            segments: vec![
                Segment {
                    path: gentle,
                    motion: Motion::smoothstep(4),
                    duration_s: 4.0,
                },
                Segment {
                    path: brisk,
                    motion: Motion::new(&[0.2, 0.4, 0.7, 0.9]),
                    duration_s: 4.0,
                },
            ],
        };
        let t = assert_caught_between_even_samples(&trajectory, 20);
        assert_eq!(t, 4.0);
    }
}
