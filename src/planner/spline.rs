//! Clamped B-splines on `[0, 1]` with uniform or graded interior knots.
//!
//! Both the path `P(λ)` and the motion profile `λ(s)` are clamped quintic B-splines. Local support
//! means that only `degree + 1` control points act on any parameter value; [`BSplineBasis::eval`]
//! returns exactly those, with all their derivatives, in O(degree²). The basis is built once by
//! Piegl & Tiller's algorithm A2.3 at the start of each knot span, as the Taylor coefficients of
//! that span's polynomials (exact: the fifth derivative is the last non-zero one); `eval` then
//! only runs Horner's rule (about 110 instructions a call against 650 for the recursion, and
//! the planner evaluates bases at every sample of every iterate).

use std::sync::Arc;

/// Degree of every spline in the planner (quintic: continuous snap, so continuous β̈ and γ̈).
pub const DEGREE: usize = 5;
/// Number of control points acting on one parameter value.
pub const SUPPORT: usize = DEGREE + 1;
/// Highest derivative order returned by [`BSplineBasis::eval`] (the path needs `P'''''` for the
/// sensitivity of the snap with respect to λ).
pub const MAX_DERIV: usize = 5;

/// The clamped knot vector and basis of a spline with `n` control points on `[0, 1]`.
#[derive(Debug, Clone, PartialEq)]
pub struct BSplineBasis {
    control_count: usize,
    knots: Vec<f64>,
    /// Per knot span, `taylor[span][k][l][j]`: the coefficient of `tˡ` in the k-th derivative of
    /// the basis function of control point `first + j`, `t = u − knots[DEGREE + span]`. Shared
    /// between clones: it never changes, and a spline is cloned with each iterate the planner
    /// unpacks (a 23-span profile's table is 33 KB: 0.8 % of example1-fine's instructions
    /// went to copying it).
    taylor: Arc<[SpanPolynomials]>,
}

/// Coefficients `[k][l][j]` of the derivatives of the basis polynomials on one span.
type SpanPolynomials = [[[f64; SUPPORT]; SUPPORT]; MAX_DERIV + 1];

/// The non-zero basis functions at one parameter value.
#[derive(Debug, Clone, Copy)]
pub struct BasisValues {
    /// Index of the first active control point; the active ones are `first..first + SUPPORT`.
    pub first: usize,
    /// `d[k][j]` is the k-th derivative (with respect to the spline parameter) of the basis
    /// function of control point `first + j`.
    pub d: [[f64; SUPPORT]; MAX_DERIV + 1],
}

impl BSplineBasis {
    /// A clamped basis with `control_count` control points and uniform interior knots.
    ///
    /// Returns `None` when `control_count < SUPPORT` (a quintic needs six control points).
    pub fn new(control_count: usize) -> Option<Self> {
        Self::graded(control_count, 0.0)
    }

    /// A clamped basis whose interior knots crowd towards both ends: the uniform knot `s` moves
    /// to `s − g sin(2πs) / 2π`, so the end spans are `1 − g` and the middle ones `1 + g` times
    /// the uniform width. `grading = 0` is [`Self::new`]. A time-optimal motion profile
    /// changes fastest at its pinned ends (attitude ramps at full thrust), where knots buy the
    /// most time.
    ///
    /// Returns `None` when `control_count < SUPPORT` or `grading` is not in `[0, 1)`.
    pub fn graded(control_count: usize, grading: f64) -> Option<Self> {
        if control_count < SUPPORT || !(0.0..1.0).contains(&grading) {
            return None;
        }
        let interior = control_count - SUPPORT;
        let segments = interior + 1;
        let mut knots = Vec::with_capacity(control_count + SUPPORT);
        knots.extend(std::iter::repeat_n(0.0, SUPPORT));
        knots.extend((1..=interior).map(|i| {
            let s = i as f64 / segments as f64;
            s - grading * (std::f64::consts::TAU * s).sin() / std::f64::consts::TAU
        }));
        knots.extend(std::iter::repeat_n(1.0, SUPPORT));
        let mut basis = Self {
            control_count,
            knots,
            taylor: Arc::from([]),
        };
        basis.taylor = (0..segments)
            .map(|segment| {
                let span = DEGREE + segment;
                // Right derivatives at the span's start: the span's own polynomials.
                let start = basis.eval_recursive(span, basis.knots[span]);
                let mut poly = [[[0.0; SUPPORT]; SUPPORT]; MAX_DERIV + 1];
                for (k, derivative) in poly.iter_mut().enumerate() {
                    // d^k/du^k Σ_l c_l t^l / l! has the coefficient c_{l+k} / l! for t^l.
                    let mut factorial = 1.0;
                    for (l, (coefficients, source)) in
                        derivative.iter_mut().zip(&start.d[k..]).enumerate()
                    {
                        if l > 0 {
                            factorial *= l as f64;
                        }
                        for (c, d) in coefficients.iter_mut().zip(source) {
                            *c = d / factorial;
                        }
                    }
                }
                poly
            })
            .collect();
        Some(basis)
    }

    /// Number of control points.
    pub fn control_count(&self) -> usize {
        self.control_count
    }

    /// Number of polynomial segments (knot spans of non-zero length).
    pub fn segment_count(&self) -> usize {
        self.control_count - DEGREE
    }

    /// The full knot vector (clamped: `DEGREE + 1` repeated end knots).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The distinct interior knots, in increasing order: where the spline's fifth derivative may
    /// jump, so that its fourth derivative, and whatever depends on it (snap, hence the rotor
    /// speeds), may have a kink.
    pub fn interior_knots(&self) -> Vec<f64> {
        let mut knots: Vec<f64> = self.knots[DEGREE + 1..self.knots.len() - DEGREE - 1].to_vec();
        knots.dedup();
        knots
    }

    /// Greville abscissae: the parameter "position" of each control point. Control points set to
    /// `f(greville[i])` for a linear `f` reproduce `f` exactly.
    pub fn greville(&self) -> Vec<f64> {
        (0..self.control_count)
            .map(|i| self.knots[i + 1..=i + DEGREE].iter().sum::<f64>() / DEGREE as f64)
            .collect()
    }

    /// Knot span index `k` with `knots[k] <= u < knots[k + 1]` (the last span for `u = 1`).
    #[inline(always)]
    fn span(&self, u: f64) -> usize {
        let last = self.control_count - 1;
        if u >= self.knots[last + 1] {
            return last;
        }
        if u <= self.knots[DEGREE] {
            return DEGREE;
        }
        // The uniform knots' direct index, then a walk: graded knots sit at most
        // `g · segments / 2π` spans from their uniform places.
        let segments = self.segment_count() as f64;
        let mut k = DEGREE + ((u * segments).floor() as usize).min(self.segment_count() - 1);
        while k > DEGREE && u < self.knots[k] {
            k -= 1;
        }
        while k < last && u >= self.knots[k + 1] {
            k += 1;
        }
        k
    }

    /// Non-zero basis functions and their derivatives up to [`MAX_DERIV`] at `u` (clamped to
    /// `[0, 1]`).
    #[inline(always)]
    pub fn eval(&self, u: f64) -> BasisValues {
        let u = if u.is_nan() { 0.0 } else { u.clamp(0.0, 1.0) };
        let span = self.span(u);
        let t = u - self.knots[span];
        let poly = &self.taylor[span - DEGREE];
        let mut d = [[0.0_f64; SUPPORT]; MAX_DERIV + 1];
        for (k, (out, coefficients)) in d.iter_mut().zip(poly).enumerate() {
            // Horner over the powers of t, for all six functions at once.
            *out = coefficients[MAX_DERIV - k];
            for l in (0..MAX_DERIV - k).rev() {
                for (o, c) in out.iter_mut().zip(&coefficients[l]) {
                    *o = *o * t + c;
                }
            }
        }
        BasisValues {
            first: span - DEGREE,
            d,
        }
    }

    /// Piegl & Tiller's algorithm A2.3 at `u` in knot span `span`.
    fn eval_recursive(&self, span: usize, u: f64) -> BasisValues {
        let p = DEGREE;
        let knots = &self.knots;
        // ndu[j][r]: basis functions (upper triangle incl. diagonal) and knot differences (lower).
        let mut ndu = [[0.0_f64; SUPPORT]; SUPPORT];
        let mut left = [0.0_f64; SUPPORT];
        let mut right = [0.0_f64; SUPPORT];
        ndu[0][0] = 1.0;
        for j in 1..=p {
            left[j] = u - knots[span + 1 - j];
            right[j] = knots[span + j] - u;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = ndu[r][j - 1] / ndu[j][r];
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        let mut d = [[0.0_f64; SUPPORT]; MAX_DERIV + 1];
        for j in 0..=p {
            d[0][j] = ndu[j][p];
        }
        let mut a = [[0.0_f64; SUPPORT]; 2];
        for r in 0..=p {
            let (mut s1, mut s2) = (0usize, 1usize);
            a[0] = [0.0; SUPPORT];
            a[0][0] = 1.0;
            for k in 1..=MAX_DERIV.min(p) {
                let mut dv = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                a[s2] = [0.0; SUPPORT];
                if r >= k {
                    a[s2][0] = a[s1][0] / ndu[pk + 1][rk as usize];
                    dv = a[s2][0] * ndu[rk as usize][pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if r as isize - 1 <= pk as isize {
                    k - 1
                } else {
                    p - r
                };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][idx];
                    dv += a[s2][j] * ndu[idx][pk];
                }
                if r <= pk {
                    a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                    dv += a[s2][k] * ndu[r][pk];
                }
                d[k][r] = dv;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let mut factor = p as f64;
        for (k, row) in d.iter_mut().enumerate().skip(1) {
            for v in row.iter_mut() {
                *v *= factor;
            }
            factor *= (p - k) as f64;
        }
        BasisValues { first: span - p, d }
    }
}

impl BasisValues {
    /// Derivative `order` of the scalar spline with the given control values.
    pub fn combine(&self, order: usize, control: &[f64]) -> f64 {
        (0..SUPPORT)
            .map(|j| self.d[order][j] * control[self.first + j])
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cox–de Boor recursion straight from the definition: slow but independent.
    fn cox_de_boor(knots: &[f64], i: usize, p: usize, u: f64) -> f64 {
        if p == 0 {
            let last = knots[knots.len() - 1];
            let inside = knots[i] <= u && u < knots[i + 1];
            // Right end: the last non-empty span is closed.
            let at_end = u == last && knots[i] < knots[i + 1] && knots[i + 1] == last;
            return if inside || at_end { 1.0 } else { 0.0 };
        }
        let mut value = 0.0;
        let d1 = knots[i + p] - knots[i];
        if d1 > 0.0 {
            value += (u - knots[i]) / d1 * cox_de_boor(knots, i, p - 1, u);
        }
        let d2 = knots[i + p + 1] - knots[i + 1];
        if d2 > 0.0 {
            value += (knots[i + p + 1] - u) / d2 * cox_de_boor(knots, i + 1, p - 1, u);
        }
        value
    }

    fn spline_value(basis: &BSplineBasis, control: &[f64], u: f64) -> f64 {
        (0..basis.control_count())
            .map(|i| control[i] * cox_de_boor(basis.knots(), i, DEGREE, u))
            .sum()
    }

    fn test_control(n: usize) -> Vec<f64> {
        (0..n)
            .map(|i| ((i * 7 + 3) % 11) as f64 * 0.3 - 1.0)
            .collect()
    }

    #[test]
    fn too_few_control_points_are_refused() {
        assert!(BSplineBasis::new(5).is_none());
        assert!(BSplineBasis::new(6).is_some());
    }

    #[test]
    fn out_of_range_gradings_are_refused() {
        assert!(BSplineBasis::graded(10, 1.0).is_none());
        assert!(BSplineBasis::graded(10, -0.1).is_none());
        assert!(BSplineBasis::graded(10, f64::NAN).is_none());
        assert_eq!(BSplineBasis::graded(10, 0.0), BSplineBasis::new(10));
    }

    #[test]
    fn values_match_cox_de_boor() {
        for (n, grading) in [
            (6, 0.0),
            (7, 0.0),
            (11, 0.0),
            (23, 0.0),
            (11, 0.7),
            (40, 0.9),
        ] {
            let basis = BSplineBasis::graded(n, grading).unwrap();
            let control = test_control(n);
            for k in 0..=200 {
                let u = k as f64 / 200.0;
                let fast = basis.eval(u).combine(0, &control);
                let slow = spline_value(&basis, &control, u);
                assert!(
                    (fast - slow).abs() < 1e-12,
                    "n={n} g={grading} u={u}: {fast} vs {slow}"
                );
            }
        }
    }

    #[test]
    fn every_derivative_matches_the_recursion() {
        for (n, grading) in [
            (6, 0.0),
            (9, 0.0),
            (16, 0.0),
            (40, 0.0),
            (16, 0.7),
            (40, 0.9),
        ] {
            let basis = BSplineBasis::graded(n, grading).unwrap();
            for k in 0..=397 {
                let u = k as f64 / 397.0;
                let fast = basis.eval(u);
                let span = basis.span(u);
                assert!(basis.knots[span] <= u && (u < basis.knots[span + 1] || u == 1.0));
                let slow = basis.eval_recursive(span, u);
                assert_eq!(fast.first, slow.first);
                for order in 0..=MAX_DERIV {
                    // Derivatives grow with the number of spans to the power of their order
                    // (graded end spans are narrower by up to 1 − g).
                    let scale = (n as f64 / (1.0 - grading)).powi(order as i32);
                    for j in 0..SUPPORT {
                        let (a, b) = (fast.d[order][j], slow.d[order][j]);
                        assert!(
                            (a - b).abs() <= 1e-12 * scale,
                            "n={n} u={u} order {order} j {j}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn partition_of_unity_and_local_support() {
        let basis = BSplineBasis::new(15).unwrap();
        for k in 0..=97 {
            let u = k as f64 / 97.0;
            let b = basis.eval(u);
            let sum: f64 = b.d[0].iter().sum();
            assert!((sum - 1.0).abs() < 1e-12);
            for order in 1..=MAX_DERIV {
                let dsum: f64 = b.d[order].iter().sum();
                assert!(
                    dsum.abs() < 1e-6 * 15f64.powi(order as i32),
                    "order {order}: {dsum}"
                );
            }
            assert!(b.first + SUPPORT <= 15);
            // Each active function must agree with the independent evaluation.
            for j in 0..SUPPORT {
                let slow = cox_de_boor(basis.knots(), b.first + j, DEGREE, u);
                assert!((b.d[0][j] - slow).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let n = 12;
        let basis = BSplineBasis::new(n).unwrap();
        let control = test_control(n);
        let h = 1e-5;
        // Stay away from knots where the 5th derivative jumps.
        for k in 0..40 {
            let u = 0.013 + k as f64 * 0.0243;
            for order in 1..=MAX_DERIV {
                let plus = basis.eval(u + h).combine(order - 1, &control);
                let minus = basis.eval(u - h).combine(order - 1, &control);
                let fd = (plus - minus) / (2.0 * h);
                let exact = basis.eval(u).combine(order, &control);
                let scale = 1.0 + exact.abs();
                assert!(
                    (fd - exact).abs() < 2e-4 * scale * 7f64.powi(order as i32),
                    "order {order} at {u}: fd {fd} exact {exact}"
                );
            }
        }
    }

    #[test]
    fn greville_reproduces_lines() {
        let basis = BSplineBasis::new(9).unwrap();
        let control: Vec<f64> = basis.greville().iter().map(|g| 2.0 + 3.0 * g).collect();
        for k in 0..=50 {
            let u = k as f64 / 50.0;
            let b = basis.eval(u);
            assert!((b.combine(0, &control) - (2.0 + 3.0 * u)).abs() < 1e-12);
            assert!((b.combine(1, &control) - 3.0).abs() < 1e-9);
            assert!(b.combine(2, &control).abs() < 1e-7);
        }
    }

    #[test]
    fn clamped_end_derivatives_depend_on_first_points_only() {
        // λ, λ', λ'', λ''' at 0 depend on the first 4 control points only: pinning them pins those.
        let basis = BSplineBasis::new(10).unwrap();
        let b = basis.eval(0.0);
        for order in 0..=3 {
            for j in (order + 1)..SUPPORT {
                assert_eq!(b.d[order][j], 0.0, "order {order} j {j}");
            }
        }
        let e = basis.eval(1.0);
        assert_eq!(e.first, 4);
        for order in 0..=3 {
            for j in 0..(SUPPORT - order - 1) {
                assert!(e.d[order][j].abs() < 1e-9, "order {order} j {j}");
            }
        }
    }
}
