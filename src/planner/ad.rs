//! Forward-mode automatic differentiation.
//!
//! Two number types, both generic over a [`Scalar`]:
//! - [`Dual`]: a value and its gradient with respect to `N` local decision variables (the
//!   control points acting on one sample, and the duration). Gives exact, sparse Jacobian rows.
//! - [`Jet2`]: a truncated Taylor series in time (value, first, second time derivative). The
//!   flatness map needs β̇, β̈, γ̇, γ̈ from jerk and snap; jets carry them through atan2/asin.
//!
//! The model code is written once over `S: Scalar` and runs on `f64` (evaluation, verification)
//! and on `Dual<N>` (Jacobians).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The numbers the model is generic over.
pub trait Scalar:
    Copy
    + std::fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (no derivative).
    fn cst(value: f64) -> Self;
    /// The value part.
    fn value(&self) -> f64;
    /// `f(self)` given `f(v)` and `f'(v)` at `v = self.value()`.
    fn map(self, f: f64, df: f64) -> Self;
    /// A value whose derivative is `Σ partial_k · d(inputs_k)`: for quantities computed outside
    /// the AD (for example a signed distance from parry) whose gradient is known.
    fn chain(value: f64, inputs: &[Self], partials: &[f64]) -> Self;

    /// Square root.
    #[inline(always)]
    fn sqrt(self) -> Self {
        let r = self.value().sqrt();
        self.map(r, 0.5 / r)
    }
    /// Sine.
    #[inline(always)]
    fn sin(self) -> Self {
        let v = self.value();
        self.map(v.sin(), v.cos())
    }
    /// Cosine.
    #[inline(always)]
    fn cos(self) -> Self {
        let v = self.value();
        self.map(v.cos(), -v.sin())
    }
    /// Arc sine.
    #[inline(always)]
    fn asin(self) -> Self {
        let v = self.value();
        self.map(v.asin(), 1.0 / (1.0 - v * v).sqrt())
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn cst(value: f64) -> Self {
        value
    }
    #[inline(always)]
    fn value(&self) -> f64 {
        *self
    }
    #[inline(always)]
    fn map(self, f: f64, _df: f64) -> Self {
        f
    }
    #[inline(always)]
    fn chain(value: f64, _inputs: &[Self], _partials: &[f64]) -> Self {
        value
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline(always)]
    fn cos(self) -> Self {
        f64::cos(self)
    }
    #[inline(always)]
    fn asin(self) -> Self {
        f64::asin(self)
    }
}

/// A value with its gradient with respect to `N` local variables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub v: f64,
    /// `∂v/∂x_k` for each local variable `k`.
    pub d: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// The independent variable number `slot` with the given value.
    #[inline(always)]
    pub fn variable(value: f64, slot: usize) -> Self {
        let mut d = [0.0; N];
        d[slot] = 1.0;
        Self { v: value, d }
    }
}

impl<const N: usize> Scalar for Dual<N> {
    #[inline(always)]
    fn cst(value: f64) -> Self {
        Self {
            v: value,
            d: [0.0; N],
        }
    }
    #[inline(always)]
    fn value(&self) -> f64 {
        self.v
    }
    #[inline(always)]
    fn map(self, f: f64, df: f64) -> Self {
        let mut d = self.d;
        d.iter_mut().for_each(|x| *x *= df);
        Self { v: f, d }
    }
    #[inline(always)]
    fn chain(value: f64, inputs: &[Self], partials: &[f64]) -> Self {
        let mut d = [0.0; N];
        for (input, &p) in inputs.iter().zip(partials) {
            for (dk, ik) in d.iter_mut().zip(&input.d) {
                *dk += p * ik;
            }
        }
        Self { v: value, d }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        self.d.iter_mut().zip(&o.d).for_each(|(a, b)| *a += b);
        self
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: Self) -> Self {
        self.v -= o.v;
        self.d.iter_mut().zip(&o.d).for_each(|(a, b)| *a -= b);
        self
    }
}
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(mut self, o: Self) -> Self {
        for k in 0..N {
            self.d[k] = self.d[k] * o.v + self.v * o.d[k];
        }
        self.v *= o.v;
        self
    }
}
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(mut self, o: Self) -> Self {
        let q = self.v / o.v;
        let inv = 1.0 / o.v;
        for k in 0..N {
            self.d[k] = (self.d[k] - q * o.d[k]) * inv;
        }
        self.v = q;
        self
    }
}
impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self * -1.0
    }
}
impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(mut self, o: f64) -> Self {
        self.v += o;
        self
    }
}
impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(mut self, o: f64) -> Self {
        self.v -= o;
        self
    }
}
impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(mut self, o: f64) -> Self {
        self.v *= o;
        self.d.iter_mut().for_each(|a| *a *= o);
        self
    }
}
impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self * (1.0 / o)
    }
}

/// A quantity and its first two time derivatives: `(q, q̇, q̈)`.
#[derive(Clone, Copy, Debug)]
pub struct Jet2<S> {
    /// Value.
    pub v: S,
    /// First time derivative.
    pub d1: S,
    /// Second time derivative.
    pub d2: S,
}

impl<S: Scalar> Jet2<S> {
    /// A jet from its three coefficients.
    #[inline(always)]
    pub fn new(v: S, d1: S, d2: S) -> Self {
        Self { v, d1, d2 }
    }

    /// A time-constant jet.
    #[inline(always)]
    pub fn constant(v: S) -> Self {
        let zero = S::cst(0.0);
        Self {
            v,
            d1: zero,
            d2: zero,
        }
    }

    /// `f(self)` from `f`, `f'` and `f''` evaluated at the value (chain rule to second order).
    #[inline(always)]
    fn compose(self, f: S, df: S, ddf: S) -> Self {
        Self {
            v: f,
            d1: df * self.d1,
            d2: ddf * self.d1 * self.d1 + df * self.d2,
        }
    }

    /// Sine.
    #[inline(always)]
    pub fn sin(self) -> Self {
        let (s, c) = (self.v.sin(), self.v.cos());
        self.compose(s, c, -s)
    }

    /// Cosine.
    #[inline(always)]
    pub fn cos(self) -> Self {
        let (s, c) = (self.v.sin(), self.v.cos());
        self.compose(c, -s, -c)
    }

    /// Square root (of a positive quantity).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        let r = self.v.sqrt();
        let dr = S::cst(0.5) / r;
        let ddr = -dr / (self.v * 2.0);
        self.compose(r, dr, ddr)
    }

    /// Arc sine (of a quantity in (-1, 1)).
    #[inline(always)]
    pub fn asin(self) -> Self {
        let one_minus = S::cst(1.0) - self.v * self.v;
        let df = S::cst(1.0) / one_minus.sqrt();
        let ddf = self.v * df / one_minus;
        self.compose(self.v.asin(), df, ddf)
    }

    /// `atan2(y, x)` with its time derivatives, valid wherever `(x, y) ≠ 0`.
    #[inline(always)]
    pub fn atan2(y: Self, x: Self) -> Self {
        let angle = atan2(y.v, x.v);
        let r2 = x.v * x.v + y.v * y.v;
        let num = x.v * y.d1 - y.v * x.d1;
        let d1 = num / r2;
        let num_dot = x.v * y.d2 - y.v * x.d2;
        let r2_dot = (x.v * x.d1 + y.v * y.d1) * 2.0;
        let d2 = (num_dot - d1 * r2_dot) / r2;
        Self { v: angle, d1, d2 }
    }
}

/// `atan2(y, x)` of two scalars, with its derivative (the value part of [`Jet2::atan2`]).
#[inline(always)]
pub fn atan2<S: Scalar>(y: S, x: S) -> S {
    S::chain(
        y.value().atan2(x.value()),
        &[y, x],
        &atan2_partials(y.value(), x.value()),
    )
}

#[inline(always)]
fn atan2_partials(y: f64, x: f64) -> [f64; 2] {
    let r2 = x * x + y * y;
    [x / r2, -y / r2]
}

impl<S: Scalar> Add for Jet2<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.v + o.v, self.d1 + o.d1, self.d2 + o.d2)
    }
}
impl<S: Scalar> Sub for Jet2<S> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.v - o.v, self.d1 - o.d1, self.d2 - o.d2)
    }
}
impl<S: Scalar> Mul for Jet2<S> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.v * o.v,
            self.d1 * o.v + self.v * o.d1,
            self.d2 * o.v + self.d1 * o.d1 * 2.0 + self.v * o.d2,
        )
    }
}
impl<S: Scalar> Div for Jet2<S> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let q = self.v / o.v;
        let d1 = (self.d1 - q * o.d1) / o.v;
        let d2 = (self.d2 - d1 * o.d1 * 2.0 - q * o.d2) / o.v;
        Self::new(q, d1, d2)
    }
}
impl<S: Scalar> Add<f64> for Jet2<S> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Self::new(self.v + o, self.d1, self.d2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type D2 = Dual<2>;

    fn fd<F: Fn(f64) -> f64>(f: F, x: f64) -> f64 {
        let h = 1e-6;
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    #[test]
    fn dual_arithmetic_matches_finite_differences() {
        let f = |x: D2, y: D2| ((x * y + x.sin()) / (y.cos() + 2.0)).sqrt() + (x * 0.3).asin();
        let (x0, y0) = (0.7, -0.4);
        let r = f(D2::variable(x0, 0), D2::variable(y0, 1));
        let fx = fd(|x| f(D2::cst(x), D2::cst(y0)).v, x0);
        let fy = fd(|y| f(D2::cst(x0), D2::cst(y)).v, y0);
        assert!((r.d[0] - fx).abs() < 1e-8, "{} vs {fx}", r.d[0]);
        assert!((r.d[1] - fy).abs() < 1e-8, "{} vs {fy}", r.d[1]);
    }

    /// A jet of `g(t)` built from the analytic derivatives of a test function.
    fn jet_of(f: impl Fn(f64) -> f64, t: f64) -> Jet2<f64> {
        let h = 1e-4;
        Jet2::new(
            f(t),
            (f(t + h) - f(t - h)) / (2.0 * h),
            (f(t + h) - 2.0 * f(t) + f(t - h)) / (h * h),
        )
    }

    #[test]
    fn jet_derivatives_match_finite_differences() {
        let a = |t: f64| 0.3 + 0.2 * t.sin();
        let b = |t: f64| 1.5 + t * t;
        let combined = |t: f64| (a(t).atan2(b(t))) * (a(t) / b(t)).asin() + (b(t)).sqrt().cos();
        let t0 = 0.37;
        let ja = jet_of(a, t0);
        let jb = jet_of(b, t0);
        let j = Jet2::atan2(ja, jb) * (ja / jb).asin() + jb.sqrt().cos();
        let reference = jet_of(combined, t0);
        assert!((j.v - reference.v).abs() < 1e-9);
        assert!(
            (j.d1 - reference.d1).abs() < 1e-5,
            "{} {}",
            j.d1,
            reference.d1
        );
        assert!(
            (j.d2 - reference.d2).abs() < 1e-3,
            "{} {}",
            j.d2,
            reference.d2
        );
    }

    #[test]
    fn jets_over_duals_carry_variable_sensitivities() {
        // q(t; p) = atan2(p t², 1 + p): check ∂q̈/∂p against a finite difference in p.
        let build = |p: D2| {
            let y = Jet2::new(p * 0.64, p * 1.6, p * 2.0); // p t² at t = 0.8
            let x = Jet2::constant(p + 1.0);
            Jet2::atan2(y, x)
        };
        let p0 = 0.9;
        let j = build(D2::variable(p0, 0));
        let h = 1e-6;
        let fd2 = (build(D2::cst(p0 + h)).d2.v - build(D2::cst(p0 - h)).d2.v) / (2.0 * h);
        assert!((j.d2.d[0] - fd2).abs() < 1e-7, "{} vs {fd2}", j.d2.d[0]);
    }
}
