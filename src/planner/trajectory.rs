//! The trajectory `𝔍(t) = P(λ(t))` (eq. 14): a path `P(λ)` in the flat outputs (x, y, z, α) composed
//! with a monotone motion profile `λ(t)` on `[0, T]`.
//!
//! Time derivatives of the composition follow from Faà di Bruno's formula. The motion profile is a
//! spline in normalised time `s = t / T`, so a time derivative of order k carries a factor `T⁻ᵏ`.

use super::ad::{Jet2, Scalar};
use super::model::Vehicle;
use super::spline::{BSplineBasis, BasisValues, SUPPORT};

/// Number of motion-profile control points pinned at each end (λ, λ', λ'', λ''' fixed).
pub const MOTION_PINNED: usize = 4;
/// Largest interior-knot grading of a motion profile: its end spans are then a tenth of the
/// uniform width.
pub const MAX_KNOT_GRADING: f64 = 0.9;

/// The geometric path `P(λ) = (x, y, z, α)(λ)`, λ ∈ [0, 1], a clamped quintic B-spline.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    basis: BSplineBasis,
    /// Control points `(x, y, z, α)` in m and rad; the first is the start, the last the goal.
    control: Vec<[f64; 4]>,
}

impl Path {
    /// A path through the given control points (at least six).
    pub fn new(control: Vec<[f64; 4]>) -> Option<Self> {
        let basis = BSplineBasis::new(control.len())?;
        Some(Self { basis, control })
    }

    /// The straight line from `start` to `goal` with `count` control points at the Greville
    /// abscissae, so that `P(λ) = start + λ (goal − start)` exactly.
    pub fn straight(start: [f64; 4], goal: [f64; 4], count: usize) -> Option<Self> {
        let basis = BSplineBasis::new(count)?;
        let control = basis
            .greville()
            .iter()
            .map(|&g| std::array::from_fn(|c| start[c] + g * (goal[c] - start[c])))
            .collect();
        Some(Self { basis, control })
    }

    /// Control points `(x, y, z, α)`.
    pub fn control(&self) -> &[[f64; 4]] {
        &self.control
    }

    /// Mutable control points (the basis is unchanged).
    pub fn control_mut(&mut self) -> &mut [[f64; 4]] {
        &mut self.control
    }

    /// The spline basis.
    pub fn basis(&self) -> &BSplineBasis {
        &self.basis
    }

    /// `d^k P / dλ^k` for k = 0..=4 at λ.
    #[inline(always)]
    pub fn derivatives(&self, lambda: f64) -> [[f64; 4]; 5] {
        let b = self.basis.eval(lambda);
        path_derivatives(&b, &self.control)
    }
}

#[inline(always)]
fn path_derivatives(b: &BasisValues, control: &[[f64; 4]]) -> [[f64; 4]; 5] {
    std::array::from_fn(|k| {
        std::array::from_fn(|c| {
            (0..SUPPORT)
                .map(|j| b.d[k][j] * control[b.first + j][c])
                .sum()
        })
    })
}

/// The grading a motion profile really gets for a requested `knot_grading`: clamped into
/// `[0, MAX_KNOT_GRADING]`, and 0 (uniform knots) for NaN or an infinity. Whatever compares a
/// requested grading with a profile's (a warm start's structure check) goes through this.
pub fn effective_knot_grading(knot_grading: f64) -> f64 {
    if knot_grading.is_finite() {
        knot_grading.clamp(0.0, MAX_KNOT_GRADING)
    } else {
        0.0
    }
}

/// The motion profile `λ(s)`, s = t/T ∈ [0, 1]: a clamped quintic B-spline whose first and last
/// [`MOTION_PINNED`] control points are 0 and 1, and whose control points never decrease (so λ is
/// monotone and λ, λ', λ'', λ''' vanish at both ends, except λ = 1 at the end).
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    basis: BSplineBasis,
    control: Vec<f64>,
    /// Interior-knot grading of `basis` (see [`BSplineBasis::graded`]).
    knot_grading: f64,
}

impl Motion {
    /// A motion profile with the given free (interior) control values, in order, on uniform
    /// knots.
    pub fn new(free: &[f64]) -> Self {
        Self::graded(free, 0.0)
    }

    /// A motion profile with the given free control values on knots graded towards both ends
    /// by `knot_grading` (see [`BSplineBasis::graded`]); values outside
    /// `[0, MAX_KNOT_GRADING]` are clamped into it, and NaN gives uniform knots.
    pub fn graded(free: &[f64], knot_grading: f64) -> Self {
        let knot_grading = effective_knot_grading(knot_grading);
        let mut control = vec![0.0; MOTION_PINNED];
        control.extend_from_slice(free);
        control.extend(std::iter::repeat_n(1.0, MOTION_PINNED));
        // MOTION_PINNED * 2 >= SUPPORT and the grading is in range, so the basis always exists.
        let basis = match BSplineBasis::graded(control.len(), knot_grading) {
            Some(b) => b,
            None => unreachable!("a motion profile always has at least 8 control points"),
        };
        Self {
            basis,
            control,
            knot_grading,
        }
    }

    /// A smooth rest-to-rest profile with `free_count` free control points evenly spread.
    pub fn uniform(free_count: usize) -> Self {
        let free: Vec<f64> = (1..=free_count)
            .map(|i| i as f64 / (free_count + 1) as f64)
            .collect();
        Self::new(&free)
    }

    /// The septic smoothstep `35s⁴ − 84s⁵ + 70s⁶ − 20s⁷` sampled at the Greville abscissae: the
    /// lowest-order polynomial with first three derivatives zero at both ends, a good starting shape for
    /// any number of control points (an evenly spread profile crams the acceleration into the
    /// pinned ends as the count grows).
    pub fn smoothstep(free_count: usize) -> Self {
        Self::smoothstep_graded(free_count, 0.0)
    }

    /// [`Self::smoothstep`] on knots graded by `knot_grading`.
    pub fn smoothstep_graded(free_count: usize, knot_grading: f64) -> Self {
        let smoothstep = |s: f64| {
            let s2 = s * s;
            s2 * s2 * (35.0 - 84.0 * s + 70.0 * s2 - 20.0 * s2 * s)
        };
        Self::sampled(free_count, knot_grading, smoothstep)
    }

    /// This profile re-expressed with `free_count` free control points on knots graded by
    /// `knot_grading`: its values at the new basis's Greville abscissae (Schoenberg's
    /// quasi-interpolant, exact for straight pieces). The values of a non-decreasing λ at
    /// increasing abscissae never decrease, so the result is a valid (monotone) profile close to
    /// this one: the start of a finer solve from a coarse one.
    pub fn resampled(&self, free_count: usize, knot_grading: f64) -> Self {
        Self::sampled(free_count, knot_grading, |s| self.derivatives(s)[0])
    }

    /// A profile whose free control points are `f` at their Greville abscissae, clamped to
    /// `[0, 1]` and made non-decreasing (rounding can undo the order by an ulp).
    fn sampled(free_count: usize, knot_grading: f64, f: impl Fn(f64) -> f64) -> Self {
        // The basis is built once: its abscissae place the values, then it carries them.
        let mut motion = Self::graded(&vec![0.0; free_count], knot_grading);
        let greville = motion.basis.greville();
        let interior = MOTION_PINNED..greville.len() - MOTION_PINNED;
        let mut previous = 0.0_f64;
        for (value, &s) in motion.control[interior.clone()]
            .iter_mut()
            .zip(&greville[interior])
        {
            previous = previous.max(f(s).clamp(0.0, 1.0));
            *value = previous;
        }
        motion
    }

    /// The interior-knot grading (0 for uniform knots).
    pub fn knot_grading(&self) -> f64 {
        self.knot_grading
    }

    /// All control points, pinned ones included.
    pub fn control(&self) -> &[f64] {
        &self.control
    }

    /// The free control points.
    pub fn free(&self) -> &[f64] {
        &self.control[MOTION_PINNED..self.control.len() - MOTION_PINNED]
    }

    /// Mutable free control points.
    pub fn free_mut(&mut self) -> &mut [f64] {
        let n = self.control.len();
        &mut self.control[MOTION_PINNED..n - MOTION_PINNED]
    }

    /// The spline basis.
    pub fn basis(&self) -> &BSplineBasis {
        &self.basis
    }

    /// `d^k λ / ds^k` for k = 0..=4 at normalised time s.
    #[inline(always)]
    pub fn derivatives(&self, s: f64) -> [f64; 5] {
        let b = self.basis.eval(s);
        std::array::from_fn(|k| b.combine(k, &self.control))
    }
}

/// Flat outputs and their time derivatives at one instant.
#[derive(Debug, Clone, Copy)]
pub struct FlatJets<S> {
    /// `position[c][k]`: k-th time derivative (0..=4) of world axis c (x, y, z).
    pub position: [[S; 5]; 3],
    /// Yaw α and its first two time derivatives.
    pub yaw: [S; 3],
}

/// Composes path derivatives `P^(k)(λ)` (k = 0..=4, per flat output) with motion derivatives
/// `λ^(k)(s)` (k = 0..=4) and the duration into time derivatives (Faà di Bruno to fourth order).
#[inline(always)]
pub fn compose<S: Scalar>(path: &[[S; 4]; 5], motion: &[S; 5], duration_s: S) -> FlatJets<S> {
    let [_, l1, l2, l3, l4] = *motion;
    let l1_2 = l1 * l1;
    let inv_t = S::cst(1.0) / duration_s;
    let inv_t2 = inv_t * inv_t;
    let inv_t3 = inv_t2 * inv_t;
    let inv_t4 = inv_t2 * inv_t2;
    // Motion-only factors, once for the four coordinates, each with its power of 1/T: m_jk
    // multiplies the k-th path derivative in the j-th time derivative.
    let m11 = l1 * inv_t;
    let m22 = l1_2 * inv_t2;
    let m21 = l2 * inv_t2;
    let m33 = l1_2 * l1 * inv_t3;
    let m32 = l1 * l2 * 3.0 * inv_t3;
    let m31 = l3 * inv_t3;
    let m44 = l1_2 * l1_2 * inv_t4;
    let m43 = l1_2 * l2 * 6.0 * inv_t4;
    let m42 = (l2 * l2 * 3.0 + l1 * l3 * 4.0) * inv_t4;
    let m41 = l4 * inv_t4;
    let time_derivs = |c: usize| -> [S; 5] {
        let p = |k: usize| path[k][c];
        let d1 = p(1) * m11;
        let d2 = p(2) * m22 + p(1) * m21;
        let d3 = p(3) * m33 + p(2) * m32 + p(1) * m31;
        let d4 = p(4) * m44 + p(3) * m43 + p(2) * m42 + p(1) * m41;
        [p(0), d1, d2, d3, d4]
    };
    let yaw = time_derivs(3);
    FlatJets {
        position: [time_derivs(0), time_derivs(1), time_derivs(2)],
        yaw: [yaw[0], yaw[1], yaw[2]],
    }
}

impl<S: Scalar> FlatJets<S> {
    /// Acceleration jets (acceleration, jerk, snap) per axis, as the model takes them.
    #[inline(always)]
    pub fn accel_jets(&self) -> [Jet2<S>; 3] {
        std::array::from_fn(|c| {
            let p = &self.position[c];
            Jet2::new(p[2], p[3], p[4])
        })
    }

    /// Yaw jet (α, α̇, α̈).
    #[inline(always)]
    pub fn yaw_jet(&self) -> Jet2<S> {
        Jet2::new(self.yaw[0], self.yaw[1], self.yaw[2])
    }
}

/// One rest-to-rest piece of a trajectory: a path, a motion profile and a duration.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// The path `P(λ)`.
    pub path: Path,
    /// The motion profile `λ(t/T)`.
    pub motion: Motion,
    /// The duration T in s.
    pub duration_s: f64,
}

/// Everything about the vehicle at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time since the start in s.
    pub t_s: f64,
    /// Position in the world frame, m.
    pub position_m: [f64; 3],
    /// Velocity in the world frame, m/s.
    pub velocity_mps: [f64; 3],
    /// Acceleration in the world frame, m/s².
    pub acceleration_mps2: [f64; 3],
    /// Yaw α, pitch β, roll γ in rad.
    pub attitude_rad: [f64; 3],
    /// Equivalent inputs u1..u4 (eq. 7).
    pub inputs: [f64; 4],
    /// Squared rotor speeds, rad²/s² (may be negative on an infeasible trajectory).
    pub rotor_speed_sq: [f64; 4],
    /// Rotor torques τ1..τ4 in N·m (eq. 6).
    pub torque_nm: [f64; 4],
    /// Path parameter λ and its time derivative.
    pub lambda: [f64; 2],
    /// Index of the segment this sample belongs to.
    pub segment: usize,
}

impl Sample {
    /// Rotor speeds in rad/s (negative squared speeds, which no rotor can produce, map to minus
    /// the root so that a violation stays visible).
    pub fn rotor_speed_radps(&self) -> [f64; 4] {
        self.rotor_speed_sq
            .map(|w2| if w2 >= 0.0 { w2.sqrt() } else { -(-w2).sqrt() })
    }

    /// Speed in m/s.
    pub fn speed_mps(&self) -> f64 {
        self.velocity_mps.iter().map(|v| v * v).sum::<f64>().sqrt()
    }
}

impl Segment {
    /// The state at time `t_s` since the start of this segment.
    pub fn sample(&self, vehicle: &Vehicle, t_s: f64) -> Sample {
        let s = if self.duration_s > 0.0 {
            (t_s / self.duration_s).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let motion = self.motion.derivatives(s);
        let path = self.path.derivatives(motion[0]);
        let jets = compose(&path, &motion, self.duration_s);
        let rotor = vehicle.rotor_state(jets.accel_jets(), jets.yaw_jet());
        Sample {
            t_s,
            position_m: std::array::from_fn(|c| jets.position[c][0]),
            velocity_mps: std::array::from_fn(|c| jets.position[c][1]),
            acceleration_mps2: std::array::from_fn(|c| jets.position[c][2]),
            attitude_rad: [jets.yaw[0], rotor.pitch.v, rotor.roll.v],
            inputs: rotor.u,
            rotor_speed_sq: rotor.rotor_speed_sq,
            torque_nm: vehicle.rotor_torques(rotor.rotor_speed_sq),
            lambda: [motion[0], motion[1] / self.duration_s],
            segment: 0,
        }
    }

    /// Normalised instants `s = t / T` in `(0, 1)` where the rotor speeds and torques may have a
    /// kink: the motion profile's interior knots, and the instants where `λ(s)` crosses one of
    /// the path's interior knots. The rotor speeds depend on the snap, whose derivative jumps
    /// there, so a limit can peak sharply at such an instant, where the excess between samples
    /// falls only linearly with their spacing; a dense check samples them exactly.
    pub fn kinks_s(&self) -> Vec<f64> {
        let mut kinks = self.motion.basis().interior_knots();
        for knot in self.path.basis().interior_knots() {
            // λ is non-decreasing with λ(0) = 0 and λ(1) = 1: bisect for the first s with
            // λ(s) ≥ knot (to 2.2e-16 in s, some 52 halvings).
            let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
            if self.motion.derivatives(hi)[0] < knot {
                continue;
            }
            while hi - lo > f64::EPSILON {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                if self.motion.derivatives(mid)[0] < knot {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            kinks.push(hi);
        }
        kinks.retain(|s| *s > 0.0 && *s < 1.0);
        kinks.sort_by(f64::total_cmp);
        kinks.dedup();
        kinks
    }
}

/// A whole trajectory: segments flown one after the other, each from rest to rest.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The vehicle that flies it.
    pub vehicle: Vehicle,
    /// The segments in time order.
    pub segments: Vec<Segment>,
}

impl Trajectory {
    /// Total duration in s.
    pub fn duration_s(&self) -> f64 {
        self.segments.iter().map(|s| s.duration_s).sum()
    }

    /// The state at time `t_s` (clamped to `[0, T]`).
    pub fn sample(&self, t_s: f64) -> Sample {
        let mut offset = 0.0;
        let last = self.segments.len().saturating_sub(1);
        for (i, segment) in self.segments.iter().enumerate() {
            if t_s <= offset + segment.duration_s || i == last {
                let mut sample = segment.sample(&self.vehicle, t_s - offset);
                // (`max`/`min`, not `clamp`: a broken duration must not panic here.)
                sample.t_s = t_s.min(self.duration_s()).max(0.0);
                sample.segment = i;
                return sample;
            }
            offset += segment.duration_s;
        }
        // No segments: a vehicle resting at the origin.
        Sample {
            t_s: 0.0,
            position_m: [0.0; 3],
            velocity_mps: [0.0; 3],
            acceleration_mps2: [0.0; 3],
            attitude_rad: [0.0; 3],
            inputs: [self.vehicle.gravity_mps2, 0.0, 0.0, 0.0],
            rotor_speed_sq: [self.vehicle.hover_rotor_speed_radps().powi(2); 4],
            torque_nm: self
                .vehicle
                .rotor_torques([self.vehicle.hover_rotor_speed_radps().powi(2); 4]),
            lambda: [0.0, 0.0],
            segment: 0,
        }
    }

    /// Samples every `dt_s` from 0, with the last sample exactly at T.
    pub fn sample_every(&self, dt_s: f64) -> Vec<Sample> {
        let total = self.duration_s();
        let steps = if dt_s > 0.0 {
            (total / dt_s - 1e-9).ceil().max(1.0) as usize
        } else {
            1
        };
        (0..=steps)
            .map(|k| self.sample((k as f64 * dt_s).min(total)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::ad::Dual;

    fn test_segment() -> Segment {
        let mut path = Path::straight([1.0, 1.0, 0.0, 0.0], [12.0, 6.0, 9.0, 0.1], 9).unwrap();
        path.control_mut()[3] = [4.0, 0.5, 3.5, 0.05];
        path.control_mut()[5] = [8.0, 5.0, 5.0, -0.1];
        Segment {
            path,
            motion: Motion::new(&[0.1, 0.3, 0.45, 0.8]),
            duration_s: 6.0,
        }
    }

    #[test]
    fn kinks_are_the_motion_knots_and_where_lambda_crosses_the_path_knots() {
        let segment = test_segment();
        let kinks = segment.kinks_s();
        let motion_knots = segment.motion.basis().interior_knots();
        let path_knots = segment.path.basis().interior_knots();
        // 9 path control points: 4 spans; 4 free motion points + 8 pinned: 7 spans.
        assert_eq!(path_knots, vec![0.25, 0.5, 0.75]);
        assert_eq!(motion_knots.len(), 6);
        assert_eq!(kinks.len(), motion_knots.len() + path_knots.len());
        assert!(kinks.windows(2).all(|w| w[0] < w[1]));
        for k in &motion_knots {
            assert!(kinks.contains(k));
        }
        let lambda = |s: f64| segment.motion.derivatives(s)[0];
        for knot in path_knots {
            // The first s (to an ulp) at which λ reaches the knot.
            let s = kinks
                .iter()
                .copied()
                .find(|&s| !motion_knots.contains(&s) && (lambda(s) - knot).abs() < 1e-9)
                .unwrap_or_else(|| panic!("no kink for path knot {knot}"));
            assert!(lambda(s) >= knot);
            assert!(lambda(s - 4.0 * f64::EPSILON) < knot + 1e-15);
        }
    }

    #[test]
    fn motion_is_pinned_at_both_ends() {
        let m = Motion::new(&[0.2, 0.7]);
        let start = m.derivatives(0.0);
        let end = m.derivatives(1.0);
        assert_eq!(start[0], 0.0);
        assert!((end[0] - 1.0).abs() < 1e-12);
        for k in 1..=3 {
            assert!(start[k].abs() < 1e-9 && end[k].abs() < 1e-9, "order {k}");
        }
        // Monotone control points give a monotone profile.
        let mut last = 0.0;
        for i in 0..=400 {
            let l = m.derivatives(i as f64 / 400.0)[0];
            assert!(l >= last - 1e-12);
            last = l;
        }
    }

    #[test]
    fn resampled_motion_is_monotone_and_close() {
        let coarse = Motion::new(&[0.05, 0.7]);
        for grading in [0.0, 0.7] {
            let fine = coarse.resampled(16, grading);
            assert_eq!(fine.free().len(), 16);
            assert_eq!(fine.knot_grading(), grading);
            assert!(fine.control().windows(2).all(|w| w[1] >= w[0]));
            let worst = (0..=100)
                .map(|k| {
                    let s = k as f64 / 100.0;
                    (fine.derivatives(s)[0] - coarse.derivatives(s)[0]).abs()
                })
                .fold(0.0_f64, f64::max);
            assert!(worst < 0.02, "λ differs by {worst} at grading {grading}");
            assert!(worst > 0.0, "a different basis cannot match exactly here");
        }
    }

    #[test]
    fn graded_motion_knots_crowd_towards_the_ends_and_keep_the_pinned_ends() {
        let m = Motion::smoothstep_graded(8, 0.7);
        let knots = m.basis().knots();
        let interior = &knots[SUPPORT..knots.len() - SUPPORT];
        let widths: Vec<f64> = std::iter::once(0.0)
            .chain(interior.iter().copied())
            .chain(std::iter::once(1.0))
            .collect::<Vec<_>>()
            .windows(2)
            .map(|w| w[1] - w[0])
            .collect();
        let uniform = 1.0 / widths.len() as f64;
        assert!(widths.iter().all(|&w| w > 0.0));
        assert!(widths[0] < 0.5 * uniform && widths[widths.len() - 1] < 0.5 * uniform);
        assert!(widths[widths.len() / 2] > 1.5 * uniform, "{widths:?}");
        // Symmetric about the middle.
        for (a, b) in widths.iter().zip(widths.iter().rev()) {
            assert!((a - b).abs() < 1e-12);
        }
        let start = m.derivatives(0.0);
        let end = m.derivatives(1.0);
        assert!(start[..4].iter().all(|v| v.abs() < 1e-12), "{start:?}");
        assert!((end[0] - 1.0).abs() < 1e-12 && end[1..4].iter().all(|v| v.abs() < 1e-9));
        // Out-of-range gradings are clamped, never a panic.
        assert_eq!(Motion::graded(&[0.5], 2.0).knot_grading(), MAX_KNOT_GRADING);
        assert_eq!(Motion::graded(&[0.5], f64::NAN).knot_grading(), 0.0);
    }

    #[test]
    fn straight_path_is_linear() {
        let p = Path::straight([1.0, 2.0, 3.0, 0.0], [4.0, 6.0, 3.0, 0.2], 8).unwrap();
        let d = p.derivatives(0.3);
        assert!((d[0][0] - 1.9).abs() < 1e-12 && (d[0][1] - 3.2).abs() < 1e-12);
        assert!((d[1][0] - 3.0).abs() < 1e-9 && d[2][0].abs() < 1e-7);
    }

    #[test]
    fn time_derivatives_match_finite_differences() {
        let seg = test_segment();
        let vehicle = Vehicle::default();
        let h = 1e-4;
        for k in 1..30 {
            let t = k as f64 * 0.2;
            let s0 = seg.sample(&vehicle, t);
            let sp = seg.sample(&vehicle, t + h);
            let sm = seg.sample(&vehicle, t - h);
            for c in 0..3 {
                let v_fd = (sp.position_m[c] - sm.position_m[c]) / (2.0 * h);
                let a_fd = (sp.velocity_mps[c] - sm.velocity_mps[c]) / (2.0 * h);
                assert!((v_fd - s0.velocity_mps[c]).abs() < 1e-6, "vel t={t} c={c}");
                assert!(
                    (a_fd - s0.acceleration_mps2[c]).abs() < 1e-5,
                    "acc t={t} c={c}"
                );
            }
        }
    }

    #[test]
    fn jerk_snap_and_attitude_rates_match_finite_differences() {
        let seg = test_segment();
        let vehicle = Vehicle::default();
        let jets_at = |t: f64| {
            let s = t / seg.duration_s;
            let m = seg.motion.derivatives(s);
            let p = seg.path.derivatives(m[0]);
            compose(&p, &m, seg.duration_s)
        };
        let h = 1e-3;
        for k in 1..20 {
            let t = 0.13 + k as f64 * 0.29;
            let (j0, jp, jm) = (jets_at(t), jets_at(t + h), jets_at(t - h));
            for c in 0..3 {
                for order in 3..=4 {
                    let fd = (jp.position[c][order - 1] - jm.position[c][order - 1]) / (2.0 * h);
                    let exact = j0.position[c][order];
                    assert!(
                        (fd - exact).abs() < 1e-4 * (1.0 + exact.abs()),
                        "order {order} t={t}: fd {fd} exact {exact}"
                    );
                }
            }
            // β̇ and β̈ from the jets match differences of β.
            let r = |j: &FlatJets<f64>| vehicle.rotor_state(j.accel_jets(), j.yaw_jet());
            let (r0, rp, rm) = (r(&j0), r(&jp), r(&jm));
            let pitch_rate_fd = (rp.pitch.v - rm.pitch.v) / (2.0 * h);
            let roll_acc_fd = (rp.roll.d1 - rm.roll.d1) / (2.0 * h);
            assert!(
                (pitch_rate_fd - r0.pitch.d1).abs() < 1e-5 * (1.0 + r0.pitch.d1.abs()),
                "t={t}: {pitch_rate_fd} vs {}",
                r0.pitch.d1
            );
            assert!((roll_acc_fd - r0.roll.d2).abs() < 1e-4 * (1.0 + r0.roll.d2.abs()));
        }
    }

    #[test]
    fn rest_at_both_ends() {
        let seg = test_segment();
        let vehicle = Vehicle::default();
        for t in [0.0, seg.duration_s] {
            let s = seg.sample(&vehicle, t);
            assert!(s.speed_mps() < 1e-9);
            assert!(s.acceleration_mps2.iter().all(|a| a.abs() < 1e-9));
            // Thrust equals weight; single rotors differ by the snap-driven angular
            // acceleration, which pinning lambda up to its third derivative does not remove.
            let hover_sq = vehicle.hover_rotor_speed_radps().powi(2);
            let mean_sq = s.rotor_speed_sq.iter().sum::<f64>() / 4.0;
            assert!((mean_sq - hover_sq).abs() < 1e-6 * hover_sq, "t={t}");
        }
    }

    #[test]
    fn compose_is_differentiable_in_the_duration() {
        let seg = test_segment();
        let m = seg.motion.derivatives(0.4);
        let p = seg.path.derivatives(m[0]);
        let lift = |x: f64| Dual::<1>::cst(x);
        let pd: [[Dual<1>; 4]; 5] = p.map(|row| row.map(lift));
        let md = m.map(lift);
        let j = compose(&pd, &md, Dual::variable(seg.duration_s, 0));
        let h = 1e-6;
        let plus = compose(&p, &m, seg.duration_s + h).position[0][4];
        let minus = compose(&p, &m, seg.duration_s - h).position[0][4];
        let fd = (plus - minus) / (2.0 * h);
        assert!((j.position[0][4].d[0] - fd).abs() < 1e-6 * (1.0 + fd.abs()));
    }

    #[test]
    fn sample_every_ends_exactly_at_t() {
        let traj = Trajectory {
            vehicle: Vehicle::default(),
            segments: vec![test_segment()],
        };
        let rows = traj.sample_every(0.01);
        assert_eq!(rows[0].t_s, 0.0);
        assert_eq!(rows.last().map(|r| r.t_s), Some(6.0));
        assert_eq!(rows.len(), 601);
    }
}
