//! A dense primal-dual interior-point solver for the SQP's small convex QPs.
//!
//! ```text
//!   min_x  ½ xᵀP x + qᵀx    s.t.  G x ≤ h,  lo ≤ x ≤ hi
//! ```
//! The SQP's trust-region subproblems have a few dozen variables and up to a few hundred rows,
//! and every row touches most variables (a sample depends on 6 path control points in 4
//! coordinates, the motion and the duration). A sparse LDLᵀ of the (n + m)-square KKT matrix,
//! which is what Clarabel factors, then spends most of its time on bookkeeping for what is in
//! effect a dense n × n Schur complement. Here that complement, the normal matrix
//! `P + Gᵀ W G`, is formed by one matrix product and factored by a dense Cholesky.
//!
//! The method is Mehrotra's predictor-corrector (Nocedal & Wright, *Numerical Optimization*,
//! §16.6) from CVXOPT's starting point. Variables whose bounds coincide are held fixed, and rows
//! are scaled to unit largest coefficient (the returned multipliers are for the rows as given).
//! There is no infeasibility detection: a QP that does not converge within the iteration limit
//! is reported as [`QpError::NotConverged`], and the caller may hand it to a general solver.

use nalgebra::{DMatrix, DMatrixView, DVector};

/// A convex QP with dense data.
#[derive(Debug, Clone, Copy)]
pub struct Qp<'a> {
    /// `P`: symmetric positive semi-definite, dense row-major `n × n`.
    pub hessian: &'a [f64],
    /// `q`, of length `n`.
    pub linear: &'a [f64],
    /// `G`: dense row-major `m × n`.
    pub rows: &'a [f64],
    /// `h`, of length `m`.
    pub rhs: &'a [f64],
    /// Lower bounds (`-∞` for none).
    pub lower: &'a [f64],
    /// Upper bounds (`+∞` for none).
    pub upper: &'a [f64],
}

/// Settings of the interior-point method.
#[derive(Debug, Clone, PartialEq)]
pub struct QpSettings {
    /// Most interior-point iterations.
    pub max_iterations: usize,
    /// Primal and dual residuals, relative to `max(1, ‖h‖∞)` and `max(1, ‖q‖∞)`.
    pub tol_feas: f64,
    /// Duality gap `sᵀz`, absolute.
    pub tol_gap_abs: f64,
    /// Duality gap relative to the objective.
    pub tol_gap_rel: f64,
}

impl Default for QpSettings {
    fn default() -> Self {
        // Clarabel's defaults as the SQP set them.
        Self {
            max_iterations: 60,
            tol_feas: 1e-9,
            tol_gap_abs: 1e-9,
            tol_gap_rel: 1e-8,
        }
    }
}

/// Why a QP has no solution from this solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum QpError {
    /// The data have the wrong lengths, no variables, or are not finite.
    #[error("QP data of inconsistent size or not finite")]
    BadData,
    /// The normal matrix could not be factored even with regularisation.
    #[error("QP normal matrix not positive definite")]
    Numerical,
    /// The iteration limit was reached (the QP may be infeasible or badly scaled).
    #[error("QP did not converge")]
    NotConverged,
    /// The rows and bounds admit no point (found by the active-set solver).
    #[error("QP infeasible")]
    Infeasible,
}

/// A solution and its multipliers.
#[derive(Debug, Clone)]
pub struct QpSolution {
    /// The minimiser.
    pub x: Vec<f64>,
    /// Multipliers `z ≥ 0` of the rows `G x ≤ h`.
    pub row_multipliers: Vec<f64>,
    /// Interior-point iterations taken.
    pub iterations: usize,
}

/// A constraint that is a bound: `sign · x_j ≤ h` with `sign = ±1`.
#[derive(Debug, Clone, Copy)]
struct Bound {
    var: usize,
    sign: f64,
}

/// The scaled problem and the products with its constraint matrix.
struct Scaled {
    n: usize,
    m: usize,
    /// `G` row-major with unit-largest rows; as column-major storage it is `Gᵀ` (`n × m`).
    g: Vec<f64>,
    /// `G` column-major, for `G x` as a sum of columns (it vectorises; row dot products of
    /// a few dozen entries do not, much).
    g_columns: Vec<f64>,
    /// Right-hand sides: the `m` rows, then one per bound.
    h: Vec<f64>,
    bounds: Vec<Bound>,
    fixed: Vec<bool>,
}

impl Scaled {
    fn constraints(&self) -> usize {
        self.m + self.bounds.len()
    }

    /// `G x` over rows and bounds.
    #[inline(always)]
    fn mul(&self, x: &[f64], out: &mut [f64]) {
        let n = self.n;
        let rows = &mut out[..self.m];
        rows.iter_mut().for_each(|o| *o = 0.0);
        for (j, &xj) in x.iter().enumerate().take(n) {
            if xj != 0.0 {
                axpy(xj, &self.g_columns[j * self.m..(j + 1) * self.m], rows);
            }
        }
        for (o, b) in out[self.m..].iter_mut().zip(&self.bounds) {
            *o = b.sign * x[b.var];
        }
    }

    /// `out = Gᵀ v` over rows and bounds.
    #[inline(always)]
    fn mul_transposed(&self, v: &[f64], out: &mut [f64]) {
        let n = self.n;
        out.iter_mut().for_each(|o| *o = 0.0);
        for (i, &vi) in v[..self.m].iter().enumerate() {
            if vi != 0.0 {
                axpy(vi, &self.g[i * n..(i + 1) * n], out);
            }
        }
        for (&vi, b) in v[self.m..].iter().zip(&self.bounds) {
            out[b.var] += b.sign * vi;
        }
    }
}

/// `aᵀb` with four partial sums, so that it vectorises.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut partial = [0.0; 4];
    let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = a4
        .remainder()
        .iter()
        .zip(b4.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in a4.zip(b4) {
        for l in 0..4 {
            partial[l] += x[l] * y[l];
        }
    }
    (partial[0] + partial[1]) + (partial[2] + partial[3]) + tail
}

/// `y += α x`.
#[inline(always)]
fn axpy(alpha: f64, x: &[f64], y: &mut [f64]) {
    for (o, v) in y.iter_mut().zip(x) {
        *o += alpha * v;
    }
}

/// Solves the QP (see the module documentation).
pub fn solve(qp: &Qp, settings: &QpSettings) -> Result<QpSolution, QpError> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { solve_avx2(qp, settings) };
    }
    solve_portable(qp, settings)
}

/// [`solve_portable`] compiled for AVX2: its vector loops (the products with the row matrix,
/// the triangular solves) run four lanes wide instead of two. Without FMA contraction (Rust
/// never contracts on its own) the arithmetic, and so every result, is the same bit for bit.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn solve_avx2(qp: &Qp, settings: &QpSettings) -> Result<QpSolution, QpError> {
    solve_portable(qp, settings)
}

/// The solver itself; every helper it calls is inlined, so that [`solve_avx2`] compiles all of
/// it for AVX2.
#[inline(always)]
fn solve_portable(qp: &Qp, settings: &QpSettings) -> Result<QpSolution, QpError> {
    let (n, m) = validate(qp)?;

    // Scale rows to unit largest coefficient.
    let mut g = qp.rows.to_vec();
    let mut h = qp.rhs.to_vec();
    let mut row_scale = vec![1.0; m];
    for i in 0..m {
        let row = &mut g[i * n..(i + 1) * n];
        let largest = row.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        if largest > 0.0 {
            row.iter_mut().for_each(|v| *v /= largest);
            h[i] /= largest;
            row_scale[i] = 1.0 / largest;
        }
    }
    // Bounds; coinciding ones fix their variable.
    let mut x_base = vec![0.0; n];
    let mut fixed = vec![false; n];
    let mut bounds = Vec::new();
    for j in 0..n {
        let (lo, hi) = (qp.lower[j], qp.upper[j]);
        if bounds_coincide(lo, hi) {
            fixed[j] = true;
            x_base[j] = 0.5 * (lo + hi);
            continue;
        }
        if hi.is_finite() {
            bounds.push(Bound { var: j, sign: 1.0 });
            h.push(hi);
        }
        if lo.is_finite() {
            bounds.push(Bound { var: j, sign: -1.0 });
            h.push(-lo);
        }
    }
    let g_columns = transpose(&g, m, n);
    let problem = Scaled {
        n,
        m,
        g,
        g_columns,
        h,
        bounds,
        fixed,
    };
    let k = problem.constraints();
    let p = DMatrix::from_row_slice(n, n, qp.hessian);
    let q = qp.linear;

    let mut normal = Normal::new(n, m);
    let mut gx = vec![0.0; k];
    let mut work_n = vec![0.0; n];

    // Starting point (CVXOPT): x minimises ½xᵀPx + qᵀx + ½‖Gx − h‖², s = h − Gx and z = −s,
    // each shifted into the positive orthant.
    normal.factor(&p, &problem, &vec![1.0; k])?;
    let mut x = x_base.clone();
    {
        // Residual form around x_base so that fixed variables stay put.
        problem.mul(&x, &mut gx);
        let misfit: Vec<f64> = problem.h.iter().zip(&gx).map(|(h, g)| h - g).collect();
        problem.mul_transposed(&misfit, &mut work_n);
        let px = &p * DVector::from_column_slice(&x);
        let rhs: Vec<f64> = (0..n).map(|j| work_n[j] - px[j] - q[j]).collect();
        let delta = normal.solve(&problem, &rhs);
        for j in 0..n {
            x[j] += delta[j];
        }
    }
    problem.mul(&x, &mut gx);
    let mut s: Vec<f64> = problem.h.iter().zip(&gx).map(|(h, g)| h - g).collect();
    let mut z: Vec<f64> = s.iter().map(|v| -v).collect();
    shift_positive(&mut s);
    shift_positive(&mut z);

    let q_norm = q.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
    let h_norm = problem.h.iter().fold(1.0_f64, |a, v| a.max(v.abs()));
    let mut r_x = vec![0.0; n];
    let mut r_z = vec![0.0; k];
    let mut w = vec![0.0; k];
    for iteration in 0..=settings.max_iterations {
        if x.iter().chain(&s).chain(&z).any(|v| !v.is_finite()) {
            return Err(QpError::Numerical);
        }
        // Residuals: r_x = P x + q + Gᵀz, r_z = G x + s − h.
        let px = &p * DVector::from_column_slice(&x);
        problem.mul_transposed(&z, &mut work_n);
        // Clarabel's scale for the dual residual: its largest term.
        let dual_scale = px.iter().chain(&work_n).fold(q_norm, |a, v| a.max(v.abs()));
        for j in 0..n {
            r_x[j] = if problem.fixed[j] {
                0.0
            } else {
                px[j] + q[j] + work_n[j]
            };
        }
        problem.mul(&x, &mut gx);
        for i in 0..k {
            r_z[i] = gx[i] + s[i] - problem.h[i];
        }
        let gap: f64 = s.iter().zip(&z).map(|(a, b)| a * b).sum();
        let objective: f64 = 0.5 * x.iter().zip(px.iter()).map(|(a, b)| a * b).sum::<f64>()
            + q.iter().zip(&x).map(|(a, b)| a * b).sum::<f64>();
        let primal = r_z.iter().fold(0.0_f64, |a, v| a.max(v.abs())) / h_norm;
        let dual = r_x.iter().fold(0.0_f64, |a, v| a.max(v.abs())) / dual_scale;
        if !(primal.is_finite() && dual.is_finite() && gap.is_finite()) {
            return Err(QpError::Numerical);
        }
        if primal <= settings.tol_feas
            && dual <= settings.tol_feas
            && (gap <= settings.tol_gap_abs || gap <= settings.tol_gap_rel * objective.abs())
        {
            let row_multipliers = z[..m].iter().zip(&row_scale).map(|(z, s)| z * s).collect();
            return Ok(QpSolution {
                x,
                row_multipliers,
                iterations: iteration,
            });
        }
        if iteration == settings.max_iterations {
            break;
        }

        for i in 0..k {
            w[i] = z[i] / s[i];
        }
        normal.factor(&p, &problem, &w)?;
        let mu = gap / k.max(1) as f64;

        // Predictor (affine scaling): r_c = s∘z.
        let r_c: Vec<f64> = s.iter().zip(&z).map(|(a, b)| a * b).collect();
        let (_, ds_a, dz_a) = newton(&normal, &problem, &s, &z, &w, &r_x, &r_z, &r_c);
        let alpha_a = step_to_boundary(&s, &ds_a)
            .min(step_to_boundary(&z, &dz_a))
            .min(1.0);
        let mu_a: f64 = (0..k)
            .map(|i| (s[i] + alpha_a * ds_a[i]) * (z[i] + alpha_a * dz_a[i]))
            .sum::<f64>()
            / k.max(1) as f64;
        let sigma = (mu_a / mu).clamp(0.0, 1.0).powi(3);
        // Corrector: r_c = s∘z + Δs_a∘Δz_a − σμ.
        let r_c: Vec<f64> = (0..k)
            .map(|i| s[i] * z[i] + ds_a[i] * dz_a[i] - sigma * mu)
            .collect();
        let (dx, ds, dz) = newton(&normal, &problem, &s, &z, &w, &r_x, &r_z, &r_c);
        let alpha = (0.99 * step_to_boundary(&s, &ds).min(step_to_boundary(&z, &dz))).min(1.0);
        for j in 0..n {
            x[j] += alpha * dx[j];
        }
        for i in 0..k {
            s[i] += alpha * ds[i];
            z[i] += alpha * dz[i];
        }
    }
    Err(QpError::NotConverged)
}

/// The sizes `(n, m)` of consistent, finite data with at least one variable.
#[inline(always)]
pub(super) fn validate(qp: &Qp) -> Result<(usize, usize), QpError> {
    let n = qp.linear.len();
    let m = qp.rhs.len();
    if n == 0
        || qp.hessian.len() != n * n
        || qp.rows.len() != m * n
        || qp.lower.len() != n
        || qp.upper.len() != n
    {
        return Err(QpError::BadData);
    }
    let finite = |v: &[f64]| all_finite(v);
    if !finite(qp.hessian) || !finite(qp.linear) || !finite(qp.rows) || !finite(qp.rhs) {
        return Err(QpError::BadData);
    }
    if qp
        .lower
        .iter()
        .zip(qp.upper)
        .any(|(l, u)| l > u || l.is_nan())
    {
        return Err(QpError::BadData);
    }
    Ok((n, m))
}

/// Whether the bounds `lo ≤ x ≤ hi` fix `x` (to rounding).
#[inline(always)]
pub(super) fn bounds_coincide(lo: f64, hi: f64) -> bool {
    lo.is_finite() && hi.is_finite() && hi - lo <= 1e-13 * (1.0 + lo.abs().max(hi.abs()))
}

/// Whether every entry is finite. `0 · x` is zero for a finite `x` and NaN otherwise, and NaN
/// survives a sum: four running sums of them vectorise, where a test with an early exit does
/// not (it cost 4 % of the active-set method's time on example1-fine).
#[inline(always)]
pub(super) fn all_finite(v: &[f64]) -> bool {
    let mut sums = [0.0; 4];
    let chunks = v.chunks_exact(4);
    let tail = chunks.remainder();
    for chunk in chunks {
        for (s, x) in sums.iter_mut().zip(chunk) {
            *s += 0.0 * x;
        }
    }
    let total = sums.iter().sum::<f64>() + tail.iter().map(|x| 0.0 * x).sum::<f64>();
    total == 0.0
}

/// Rows per tile of [`transpose`].
const TRANSPOSE_TILE: usize = 8;

/// The column-major copy of the row-major `m × n` matrix `a`, a tile of rows at a time: one
/// column at a time over all rows read a cache line per entry (10 % of the active-set method's
/// time on example1-fine).
#[inline(always)]
pub(super) fn transpose(a: &[f64], m: usize, n: usize) -> Vec<f64> {
    // Written into the spare capacity: zeroing a block that is overwritten whole cost a
    // pass over it (2.1 % of example1-fine's instructions under callgrind).
    let mut out = Vec::with_capacity(m * n);
    let entries = &mut out.spare_capacity_mut()[..m * n];
    for first in (0..m).step_by(TRANSPOSE_TILE) {
        let last = (first + TRANSPOSE_TILE).min(m);
        for j in 0..n {
            let column = &mut entries[j * m + first..j * m + last];
            for (i, o) in (first..last).zip(column) {
                o.write(a[i * n + j]);
            }
        }
    }
    // SAFETY: the tiles cover rows 0..m of every column 0..n, so each of the first m·n entries
    // was written above (a short `a` panics on its index before this line).
    unsafe { out.set_len(m * n) };
    out
}

/// Shifts `v` by a constant so that its smallest entry is at least 1 when it is not already
/// positive (CVXOPT's initialisation).
#[inline(always)]
fn shift_positive(v: &mut [f64]) {
    let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
    let most_negative = v.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(-b));
    if most_negative >= -1e-8 * norm.max(1.0) {
        v.iter_mut().for_each(|a| *a += 1.0 + most_negative);
    }
}

/// Largest `α > 0` with `v + α dv ≥ 0`; 1e10 when no entry of `dv` is negative.
#[inline(always)]
fn step_to_boundary(v: &[f64], dv: &[f64]) -> f64 {
    v.iter()
        .zip(dv)
        .filter(|(_, d)| **d < 0.0)
        .map(|(a, d)| -a / d)
        .fold(1e10, f64::min)
}

/// One Newton direction of the interior-point system for the complementarity residual `r_c`:
/// ```text
///   P dx + Gᵀ dz = −r_x,   G dx + ds = −r_z,   Z ds + S dz = −r_c
/// ```
/// through the normal equations `(P + GᵀWG) dx = −r_x − GᵀW r_z + Gᵀ(r_c/s)`, `W = Z S⁻¹`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn newton(
    normal: &Normal,
    problem: &Scaled,
    s: &[f64],
    z: &[f64],
    w: &[f64],
    r_x: &[f64],
    r_z: &[f64],
    r_c: &[f64],
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = problem.n;
    let k = s.len();
    let t: Vec<f64> = (0..k).map(|i| r_c[i] / s[i] - w[i] * r_z[i]).collect();
    let mut rhs = vec![0.0; n];
    problem.mul_transposed(&t, &mut rhs);
    for j in 0..n {
        rhs[j] -= r_x[j];
    }
    let dx = normal.solve(problem, &rhs);
    let mut gdx = vec![0.0; k];
    problem.mul(&dx, &mut gdx);
    let dz: Vec<f64> = (0..k)
        .map(|i| w[i] * (gdx[i] + r_z[i]) - r_c[i] / s[i])
        .collect();
    let ds: Vec<f64> = (0..k).map(|i| -(r_c[i] + s[i] * dz[i]) / z[i]).collect();
    (dx, ds, dz)
}

/// The normal matrix `P + Gᵀ W G` and its Cholesky factor, with the fixed variables' rows and
/// columns replaced by the identity (their steps are zero).
struct Normal {
    /// `Gᵀ W^{1/2}` as column-major `n × m`.
    scaled: Vec<f64>,
    /// The normal matrix (symmetric, so its column-major storage reads as row-major).
    matrix: DMatrix<f64>,
    /// Lower Cholesky factor, row-major `n × n`.
    lower: Vec<f64>,
    n: usize,
}

impl Normal {
    fn new(n: usize, m: usize) -> Self {
        Self {
            scaled: vec![0.0; n * m],
            matrix: DMatrix::zeros(n, n),
            lower: vec![0.0; n * n],
            n,
        }
    }

    #[inline(always)]
    fn factor(&mut self, p: &DMatrix<f64>, problem: &Scaled, w: &[f64]) -> Result<(), QpError> {
        let (n, m) = (problem.n, problem.m);
        for ((out, row), wi) in self
            .scaled
            .chunks_exact_mut(n)
            .zip(problem.g.chunks_exact(n))
            .zip(&w[..m])
        {
            let root = wi.sqrt();
            for (o, a) in out.iter_mut().zip(row) {
                *o = root * a;
            }
        }
        self.matrix.copy_from(p);
        if m > 0 {
            // Symmetric: the left half of the columns in full, then the lower right block,
            // mirrored (three quarters of the full product's work).
            let gt = DMatrixView::from_slice_with_strides(&self.scaled, n, m, 1, n);
            let g = DMatrixView::from_slice_with_strides(&self.scaled, m, n, n, 1);
            let h = n / 2;
            self.matrix
                .columns_mut(0, h)
                .gemm(1.0, &gt, &g.columns(0, h), 1.0);
            self.matrix.view_mut((h, h), (n - h, n - h)).gemm(
                1.0,
                &gt.rows(h, n - h),
                &g.columns(h, n - h),
                1.0,
            );
            for c in h..n {
                for r in 0..h {
                    self.matrix[(r, c)] = self.matrix[(c, r)];
                }
            }
        }
        for (b, &wb) in problem.bounds.iter().zip(&w[m..]) {
            self.matrix[(b.var, b.var)] += wb;
        }
        for j in (0..n).filter(|&j| problem.fixed[j]) {
            self.matrix.row_mut(j).fill(0.0);
            self.matrix.column_mut(j).fill(0.0);
            self.matrix[(j, j)] = 1.0;
        }
        let largest = self
            .matrix
            .diagonal()
            .iter()
            .fold(1e-300_f64, |a, v| a.max(*v));
        // Shifts only when the factorisation fails (a direction of zero curvature that no
        // constraint weighs): the weights grow without bound on active rows, and a shift
        // relative to them would swamp the curvature.
        for shift in [0.0, 1e-14, 1e-10, 1e-6] {
            if cholesky(self.matrix.as_slice(), shift * largest, n, &mut self.lower) {
                return Ok(());
            }
        }
        Err(QpError::Numerical)
    }

    /// Solves `(normal matrix) x = rhs`.
    #[inline(always)]
    fn solve(&self, problem: &Scaled, rhs: &[f64]) -> Vec<f64> {
        let n = self.n;
        let l = &self.lower;
        let mut y = rhs.to_vec();
        for j in (0..n).filter(|&j| problem.fixed[j]) {
            y[j] = 0.0;
        }
        // L y = b, then Lᵀ x = y (column sweeps along L's rows).
        for i in 0..n {
            y[i] = (y[i] - dot(&l[i * n..i * n + i], &y[..i])) / l[i * n + i];
        }
        for i in (0..n).rev() {
            y[i] /= l[i * n + i];
            let xi = y[i];
            axpy(-xi, &l[i * n..i * n + i], &mut y[..i]);
        }
        y
    }
}

/// Cholesky–Banachiewicz factorisation of the symmetric `a + shift·I` (row-major `n × n`) into
/// `lower`; false when a pivot is not positive.
#[inline(always)]
fn cholesky(a: &[f64], shift: f64, n: usize, lower: &mut [f64]) -> bool {
    for i in 0..n {
        for j in 0..=i {
            let (row_i, row_j) = (i * n, j * n);
            let mut sum = a[row_i + j] - dot(&lower[row_i..row_i + j], &lower[row_j..row_j + j]);
            if i == j {
                sum += shift;
                // Also false on NaN.
                if sum.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return false;
                }
                lower[row_i + i] = sum.sqrt();
            } else {
                lower[row_i + j] = sum / lower[row_j + j];
            }
        }
    }
    true
}

/// Random QPs for the tests of both solvers.
#[cfg(test)]
pub(in crate::planner) mod random {
    use super::Qp;

    /// A random QP of the SQP's shape: a positive semi-definite, often singular P; dense rows
    /// with x = 0 feasible; finite boxes, some variables fixed.
    pub(in crate::planner) struct RandomQp {
        pub n: usize,
        pub m: usize,
        pub p: Vec<f64>,
        pub q: Vec<f64>,
        pub g: Vec<f64>,
        pub h: Vec<f64>,
        pub lower: Vec<f64>,
        pub upper: Vec<f64>,
    }

    impl RandomQp {
        pub fn qp(&self) -> Qp<'_> {
            Qp {
                hessian: &self.p,
                linear: &self.q,
                rows: &self.g,
                rhs: &self.h,
                lower: &self.lower,
                upper: &self.upper,
            }
        }
    }

    /// `count` random QPs; with `curvature > 0`, `P` gains `curvature · I` (strictly convex).
    pub(in crate::planner) fn random_qps(count: usize, curvature: f64) -> Vec<RandomQp> {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        (0..count)
            .map(|case| {
                let n = 3 + case % 9;
                let m = 2 + (case * 7) % 25;
                // P = BᵀB with B of rank at most n − 1 (singular, like the slack's direction).
                let rank = n - 1;
                let b: Vec<f64> = (0..rank * n).map(|_| uniform()).collect();
                let mut p = vec![0.0; n * n];
                for i in 0..n {
                    for j in 0..n {
                        p[i * n + j] = (0..rank).map(|k| b[k * n + i] * b[k * n + j]).sum();
                    }
                    p[i * n + i] += curvature;
                }
                let q: Vec<f64> = (0..n).map(|_| 3.0 * uniform()).collect();
                let g: Vec<f64> = (0..m * n).map(|_| uniform()).collect();
                let h: Vec<f64> = (0..m).map(|_| uniform().abs()).collect();
                let mut lower: Vec<f64> = (0..n).map(|_| -0.1 - uniform().abs()).collect();
                let mut upper: Vec<f64> = (0..n).map(|_| 0.1 + uniform().abs()).collect();
                if case % 5 == 0 {
                    (lower[0], upper[0]) = (0.0, 0.0);
                }
                RandomQp {
                    n,
                    m,
                    p,
                    q,
                    g,
                    h,
                    lower,
                    upper,
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::random::{random_qps, RandomQp};
    use super::*;

    fn solve_default(qp: &Qp) -> QpSolution {
        solve(qp, &QpSettings::default()).expect("solves")
    }

    #[test]
    fn finiteness_and_transposition_of_every_shape() {
        assert!(all_finite(&[]));
        assert!(all_finite(&[1.0, -2.0, 3e300, -0.0, 5.0]));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            for at in 0..7 {
                let mut v = vec![1.5; 7];
                v[at] = bad;
                assert!(!all_finite(&v), "{bad} at {at}");
            }
        }
        for (m, n) in [(0, 3), (1, 1), (7, 3), (8, 5), (13, 4), (17, 9)] {
            let a: Vec<f64> = (0..m * n).map(|k| k as f64).collect();
            let t = transpose(&a, m, n);
            for i in 0..m {
                for j in 0..n {
                    assert_eq!(t[j * m + i], a[i * n + j], "{m} × {n}: ({i}, {j})");
                }
            }
            assert_eq!(t.len(), m * n);
        }
    }

    #[test]
    fn a_bound_constrained_quadratic_lands_on_its_bound() {
        // min (x − 2)² + (y + 1)² with x ≤ 1, y ≥ 0.
        let qp = Qp {
            hessian: &[2.0, 0.0, 0.0, 2.0],
            linear: &[-4.0, 2.0],
            rows: &[],
            rhs: &[],
            lower: &[f64::NEG_INFINITY, 0.0],
            upper: &[1.0, f64::INFINITY],
        };
        let sol = solve_default(&qp);
        assert!((sol.x[0] - 1.0).abs() < 1e-7, "{:?}", sol.x);
        assert!(sol.x[1].abs() < 1e-7, "{:?}", sol.x);
    }

    #[test]
    fn a_linear_program_with_rows_and_multipliers() {
        // min −x − y s.t. x + 2y ≤ 4, 3x + y ≤ 6, x, y ≥ 0: optimum (1.6, 1.2), multipliers
        // from −c = Gᵀz: z = (0.4, 0.2).
        let qp = Qp {
            hessian: &[0.0; 4],
            linear: &[-1.0, -1.0],
            rows: &[1.0, 2.0, 3.0, 1.0],
            rhs: &[4.0, 6.0],
            lower: &[0.0, 0.0],
            upper: &[f64::INFINITY; 2],
        };
        let sol = solve_default(&qp);
        assert!((sol.x[0] - 1.6).abs() < 1e-7 && (sol.x[1] - 1.2).abs() < 1e-7);
        assert!((sol.row_multipliers[0] - 0.4).abs() < 1e-6, "{sol:?}");
        assert!((sol.row_multipliers[1] - 0.2).abs() < 1e-6, "{sol:?}");
    }

    #[test]
    fn coinciding_bounds_fix_a_variable() {
        // min x² + y² − 2x − 2y with y fixed at 0.5 and x + y ≤ 1.
        let qp = Qp {
            hessian: &[2.0, 0.0, 0.0, 2.0],
            linear: &[-2.0, -2.0],
            rows: &[1.0, 1.0],
            rhs: &[1.0],
            lower: &[-10.0, 0.5],
            upper: &[10.0, 0.5],
        };
        let sol = solve_default(&qp);
        assert_eq!(sol.x[1], 0.5);
        assert!((sol.x[0] - 0.5).abs() < 1e-7, "{:?}", sol.x);
        // ∂/∂x: 2x − 2 + z = 0 → z = 1.
        assert!((sol.row_multipliers[0] - 1.0).abs() < 1e-6, "{sol:?}");
    }

    #[test]
    fn bad_data_is_refused() {
        let qp = Qp {
            hessian: &[1.0],
            linear: &[f64::NAN],
            rows: &[],
            rhs: &[],
            lower: &[0.0],
            upper: &[1.0],
        };
        assert_eq!(
            solve(&qp, &QpSettings::default()).err(),
            Some(QpError::BadData)
        );
    }

    #[test]
    fn the_vector_build_gives_the_same_bits() {
        // `solve` runs the AVX2 build where the CPU has it; both builds must agree exactly.
        for random in random_qps(40, 0.0) {
            let qp = random.qp();
            let settings = QpSettings::default();
            let (a, b) = (solve(&qp, &settings), solve_portable(&qp, &settings));
            let (a, b) = (a.expect("solve"), b.expect("portable solve"));
            assert_eq!(a.iterations, b.iterations);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.x), bits(&b.x));
            assert_eq!(bits(&a.row_multipliers), bits(&b.row_multipliers));
        }
    }

    /// Random QPs of the SQP's shape (a positive semi-definite, often singular P; dense rows
    /// with x = 0 feasible; finite boxes, some variables fixed) against Clarabel: the same
    /// optimal objective, a feasible point, and multipliers that satisfy stationarity.
    #[test]
    fn random_qps_match_clarabel() {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT};
        for (case, random) in random_qps(40, 0.0).iter().enumerate() {
            let RandomQp {
                n,
                m,
                ref p,
                ref q,
                ref g,
                ref h,
                ref lower,
                ref upper,
            } = *random;
            let qp = random.qp();
            let dense = solve(&qp, &QpSettings::default()).expect("dense solve");
            let objective = |x: &[f64]| {
                let px: Vec<f64> = (0..n)
                    .map(|i| (0..n).map(|j| p[i * n + j] * x[j]).sum())
                    .collect();
                0.5 * dot(x, &px) + dot(q, x)
            };
            // Clarabel on the same problem, bounds as rows.
            let (mut ti, mut tj, mut tv, mut rhs) = (vec![], vec![], vec![], h.clone());
            for i in 0..m {
                for j in 0..n {
                    ti.push(i);
                    tj.push(j);
                    tv.push(g[i * n + j]);
                }
            }
            for j in 0..n {
                for (sign, bound) in [(1.0, upper[j]), (-1.0, -lower[j])] {
                    ti.push(rhs.len());
                    tj.push(j);
                    tv.push(sign);
                    rhs.push(bound);
                }
            }
            let a = CscMatrix::new_from_triplets(rhs.len(), n, ti, tj, tv);
            let (mut ui, mut uj, mut uv) = (vec![], vec![], vec![]);
            for j in 0..n {
                for i in 0..=j {
                    ui.push(i);
                    uj.push(j);
                    uv.push(p[i * n + j]);
                }
            }
            let pu = CscMatrix::new_from_triplets(n, n, ui, uj, uv);
            let settings = DefaultSettingsBuilder::default()
                .verbose(false)
                .build()
                .expect("settings");
            let cones = [NonnegativeConeT(rhs.len())];
            let mut solver =
                DefaultSolver::new(&pu, q, &a, &rhs, &cones, settings).expect("Clarabel setup");
            solver.solve();
            let reference = objective(&solver.solution.x);
            let found = objective(&dense.x);
            assert!(
                (found - reference).abs() <= 1e-6 * (1.0 + reference.abs()),
                "case {case} (n {n}, m {m}): {found} vs Clarabel {reference}"
            );
            // Feasible, and stationary: P x + q + Gᵀz + (bound multipliers) = 0 where the
            // bound multipliers may only push from active bounds.
            for i in 0..m {
                let gx = dot(&g[i * n..(i + 1) * n], &dense.x);
                assert!(
                    gx <= h[i] + 1e-7,
                    "case {case}: row {i} violated by {}",
                    gx - h[i]
                );
                assert!(dense.row_multipliers[i] >= 0.0);
            }
            for j in 0..n {
                assert!(dense.x[j] >= lower[j] - 1e-7 && dense.x[j] <= upper[j] + 1e-7);
                let residual: f64 = (0..n).map(|k| p[j * n + k] * dense.x[k]).sum::<f64>()
                    + q[j]
                    + (0..m)
                        .map(|i| g[i * n + j] * dense.row_multipliers[i])
                        .sum::<f64>();
                let at_lower = dense.x[j] - lower[j] < 1e-6;
                let at_upper = upper[j] - dense.x[j] < 1e-6;
                // A bound multiplier closes a positive residual at the lower bound and a
                // negative one at the upper.
                let closed = residual.abs() < 1e-5
                    || (at_lower && residual > 0.0)
                    || (at_upper && residual < 0.0);
                assert!(
                    closed,
                    "case {case}: variable {j} stationarity residual {residual}"
                );
            }
        }
    }
}
