//! Goldfarb & Idnani's dual active-set method for strictly convex QPs, in the form of
//! [`super::qp`]:
//!
//! ```text
//!   min_x  ½ xᵀP x + qᵀx    s.t.  G x ≤ h,  lo ≤ x ≤ hi      (P positive definite)
//! ```
//! It starts at the unconstrained minimiser and adds one violated constraint at a time, dropping
//! any whose multiplier would turn negative, so that every iterate is dual feasible and the
//! first primal feasible one is optimal (Goldfarb & Idnani, *Math. Programming* 27, 1983; the
//! factor updates follow Powell's and Turlach's `quadprog`). The SQP's subproblems end at
//! vertex-like points, with about as many active rows as variables: each addition costs one
//! pass over the rows and `O(n²)` for the factors, where an interior-point iteration forms and
//! factors an `n × n` normal matrix from every row, and needs about twenty of them. Started from
//! the previous subproblem's active set ([`ActiveSet`]), a solve takes a handful of steps.
//!
//! The result is checked before it is returned (feasibility, signs of the multipliers,
//! stationarity). Where the check fails, the method starts once more from the active set it
//! ended at, with fresh factors (their updates lose accuracy over many steps on nearly
//! dependent rows); where that fails too, or the factors lose rank, the caller gets an error
//! and can fall back to the interior-point method.

use super::qp::{bounds_coincide, transpose, validate, Qp, QpError, QpSolution};

/// One constraint, `nᵀx ≥ b` in the method's convention.
#[derive(Debug, Clone, Copy)]
enum Constraint {
    /// Row `i` of `G x ≤ h`: `n = −g_i`, `b = −h_i` (scaled).
    Row(usize),
    /// `x_j ≤ hi_j`: `n = −e_j`.
    Upper(usize),
    /// `x_j ≥ lo_j`: `n = e_j`.
    Lower(usize),
}

/// The problem over the free variables, rows scaled to unit largest coefficient.
struct Reduced {
    n: usize,
    /// `G` over the free variables, row-major `m × n`.
    g: Vec<f64>,
    /// The same, column-major: `G z` as a sum of columns vectorises.
    columns: Vec<f64>,
    /// Per column, the rows `[first, end)` outside which it is zero. A sampled row depends
    /// on the few control points whose support holds its instant, and the rows come sorted by
    /// instant, so a column's nonzeros are a band of rows (a motion control point's spans a
    /// few of the profile's knot spans).
    bands: Vec<(usize, usize)>,
    h: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Reduced {
    /// `nᵀx − b`: how far the constraint holds (negative when violated).
    #[inline(always)]
    fn slack(&self, c: Constraint, x: &[f64]) -> f64 {
        match c {
            Constraint::Row(i) => self.h[i] - dot(&self.g[i * self.n..(i + 1) * self.n], x),
            Constraint::Upper(j) => self.hi[j] - x[j],
            Constraint::Lower(j) => x[j] - self.lo[j],
        }
    }

    /// `out = h − G x`: every row's slack.
    #[inline(always)]
    fn row_slacks(&self, x: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&self.h);
        self.add_product(-1.0, x, out);
    }

    /// `out += scale · G z`.
    #[inline(always)]
    fn add_product(&self, scale: f64, z: &[f64], out: &mut [f64]) {
        let m = out.len();
        if m == 0 {
            return;
        }
        // Each row still takes its columns' terms in order; the terms skipped are exact
        // zeros, so the sums are those of the full columns to the bit.
        for ((column, zj), &(first, end)) in self.columns.chunks_exact(m).zip(z).zip(&self.bands) {
            let a = scale * zj;
            if a != 0.0 {
                for (o, g) in out[first..end].iter_mut().zip(&column[first..end]) {
                    *o += a * g;
                }
            }
        }
    }

    /// `b` of `nᵀx ≥ b`.
    #[inline(always)]
    fn bound(&self, c: Constraint) -> f64 {
        match c {
            Constraint::Row(i) => -self.h[i],
            Constraint::Upper(j) => -self.hi[j],
            Constraint::Lower(j) => self.lo[j],
        }
    }

    /// `Jᵀ n` for the column-major `n × n` matrix `j`.
    #[inline(always)]
    fn project(&self, c: Constraint, j: &[f64], out: &mut [f64]) {
        let n = self.n;
        match c {
            Constraint::Row(i) => {
                let row = &self.g[i * n..(i + 1) * n];
                for (k, o) in out.iter_mut().enumerate() {
                    *o = -dot(&j[k * n..(k + 1) * n], row);
                }
            }
            Constraint::Upper(v) | Constraint::Lower(v) => {
                let sign = if matches!(c, Constraint::Upper(_)) {
                    -1.0
                } else {
                    1.0
                };
                for (k, o) in out.iter_mut().enumerate() {
                    *o = sign * j[k * n + v];
                }
            }
        }
    }

    /// Adds `scale · n` to `out`.
    #[inline(always)]
    fn add_normal(&self, c: Constraint, scale: f64, out: &mut [f64]) {
        let n = self.n;
        match c {
            Constraint::Row(i) => {
                for (o, g) in out.iter_mut().zip(&self.g[i * n..(i + 1) * n]) {
                    *o -= scale * g;
                }
            }
            Constraint::Upper(j) => out[j] -= scale,
            Constraint::Lower(j) => out[j] += scale,
        }
    }
}

/// `aᵀb` in four interleaved partial sums, which vectorise (a single running sum does not).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let len = a.len().min(b.len());
    let (a, b) = (&a[..len], &b[..len]);
    let mut sums = [0.0; 4];
    let body = len - len % 4;
    // (Indexed, not a zip of two `chunks_exact`: that zip's constructor, a division by the
    // chunk size included, was left out of line once this ran inside a longer function.)
    for i in (0..body).step_by(4) {
        for k in 0..4 {
            sums[k] += a[i + k] * b[i + k];
        }
    }
    let tail: f64 = a[body..].iter().zip(&b[body..]).map(|(x, y)| x * y).sum();
    (sums[0] + sums[2]) + (sums[1] + sums[3]) + tail
}

/// A plane rotation that maps `(a, b)` to `(hypot(a, b), 0)`: `(c, s)` with `c a + s b = r`.
#[inline(always)]
fn rotation(a: f64, b: f64) -> (f64, f64) {
    // `√(a² + b²)` where the squares can neither overflow nor lose their precision below the
    // normal range, libm's slower, guarded `hypot` elsewhere (2 % of example1-fine's time).
    let squares = a * a + b * b;
    let r = if (1e-280..1e280).contains(&squares) {
        squares.sqrt()
    } else {
        a.hypot(b)
    };
    (a / r, b / r)
}

/// The entries `[first, end)` of `column` outside which it is zero (`(0, 0)` if it is all zero).
#[inline(always)]
fn nonzero_band(column: &[f64]) -> (usize, usize) {
    let nonzero = |v: &f64| *v != 0.0;
    match (
        column.iter().position(nonzero),
        column.iter().rposition(nonzero),
    ) {
        (Some(first), Some(last)) => (first, last + 1),
        _ => (0, 0),
    }
}

/// Rotates columns `k` and `k + 1` of the column-major `n`-row matrix `j`.
#[inline(always)]
fn rotate_columns(j: &mut [f64], n: usize, k: usize, c: f64, s: f64) {
    let (left, right) = j[k * n..(k + 2) * n].split_at_mut(n);
    for (a, b) in left.iter_mut().zip(right.iter_mut()) {
        let (x, y) = (*a, *b);
        *a = c * x + s * y;
        *b = -s * x + c * y;
    }
}

/// Most constraint additions and drops, per variable and constraint.
const MAX_STEPS_PER_CONSTRAINT: usize = 3;
/// Smallest factor by which a row's scaled feasibility tolerance is tightened for its own units
/// (see `thresholds` in [`solve_portable`]).
const ROW_TOLERANCE_FLOOR: f64 = 1e-4;
/// Feasibility tolerance of a constraint, relative to its own size: a bound's (or 1), a row's
/// right-hand side (or the largest bound).
const FEASIBILITY_TOLERANCE: f64 = 1e-10;

/// The constraints active at a solution, as indices of the QP: rows of `G x ≤ h`, and variables
/// at their upper or lower bound. A solve may start from a guess of them.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ActiveSet {
    /// Rows of `G x ≤ h` that hold with equality.
    pub rows: Vec<usize>,
    /// Variables at their upper bound.
    pub upper: Vec<usize>,
    /// Variables at their lower bound.
    pub lower: Vec<usize>,
}

/// Solves the QP by the dual active-set method; `P` must be positive definite on the variables
/// that are not fixed by coinciding bounds. Multipliers are those of [`super::qp::solve`]
/// (exactly zero on inactive rows); the active set is returned with them.
///
/// `guess` (say, the previous subproblem's active set) is where the method starts: its
/// independent members are made active, and those whose multipliers come out negative are
/// released, before the usual additions. A good guess leaves a handful of steps to take; any
/// guess gives the same answer.
pub fn solve(qp: &Qp, guess: &ActiveSet) -> Result<(QpSolution, ActiveSet), QpError> {
    solve_with_factors(qp, guess, None).map(|(solution, active, _)| (solution, active))
}

/// The factors a solve ended with, kept for a next solve of a QP with the same Hessian, the
/// same fixed variables and the same constraints active at its start (a second-order
/// correction, whose QP differs only in its right-hand sides, or a re-solve with rows added):
/// that solve starts from them instead of factoring `P` and adding its guess one constraint at
/// a time (on example1-fine, 57 additions of `O(n²)` each for 8 further steps).
#[derive(Debug, Clone)]
pub struct Factorization {
    /// The free variables and `P` over them, which the factors belong to.
    free: Vec<usize>,
    hessian: Vec<f64>,
    /// `P = L Lᵀ` (row-major), for a restart with fresh factors.
    cholesky: Vec<f64>,
    /// `J` and `R` (see [`Factors`]).
    j: Vec<f64>,
    r: Vec<f64>,
    /// The active constraints in the order of `R`'s columns: a row by its scaled
    /// coefficients (an offset into `row_coefficients`), a bound by its free variable.
    active: Vec<Normal>,
    row_coefficients: Vec<f64>,
}

/// An active constraint of a [`Factorization`], by what identifies it in another QP.
#[derive(Debug, Clone, Copy)]
enum Normal {
    Row(usize),
    Upper(usize),
    Lower(usize),
}

/// [`solve`], started from the factors of an earlier solve where they fit this QP (the same
/// Hessian and fixed variables, every constraint they hold active present in this QP among
/// the guess), and returning its own factors for the next one. Where they do not fit, the
/// solve factors afresh: the answer is the same either way.
pub fn solve_with_factors(
    qp: &Qp,
    guess: &ActiveSet,
    previous: Option<&Factorization>,
) -> Result<(QpSolution, ActiveSet, Option<Factorization>), QpError> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { solve_avx2(qp, guess, previous) };
    }
    solve_portable(qp, guess, previous)
}

/// [`solve_portable`] compiled for AVX2 (four lanes instead of two in its sweeps over rows and
/// columns); without FMA contraction the results are the same bit for bit.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn solve_avx2(
    qp: &Qp,
    guess: &ActiveSet,
    previous: Option<&Factorization>,
) -> Result<(QpSolution, ActiveSet, Option<Factorization>), QpError> {
    solve_portable(qp, guess, previous)
}

/// The solver itself; everything it calls is inlined, so that [`solve_avx2`] compiles all of
/// it for AVX2.
#[inline(always)]
fn solve_portable(
    qp: &Qp,
    guess: &ActiveSet,
    previous: Option<&Factorization>,
) -> Result<(QpSolution, ActiveSet, Option<Factorization>), QpError> {
    let (n_all, m) = validate(qp)?;
    // Variables whose bounds coincide are substituted out.
    let fixed: Vec<bool> = (0..n_all)
        .map(|j| bounds_coincide(qp.lower[j], qp.upper[j]))
        .collect();
    let free: Vec<usize> = (0..n_all).filter(|&j| !fixed[j]).collect();
    let n = free.len();
    let mut x_all: Vec<f64> = (0..n_all)
        .map(|j| {
            if fixed[j] {
                0.5 * (qp.lower[j] + qp.upper[j])
            } else {
                0.0
            }
        })
        .collect();
    let fixed_list: Vec<usize> = (0..n_all).filter(|&j| fixed[j]).collect();
    let fixed_part = |row: &[f64]| -> f64 { fixed_list.iter().map(|&j| row[j] * x_all[j]).sum() };
    // q over the free variables, with the fixed ones' cross terms.
    let q: Vec<f64> = free
        .iter()
        .map(|&r| qp.linear[r] + fixed_part(&qp.hessian[r * n_all..(r + 1) * n_all]))
        .collect();
    // (Built by pushes, every entry written once: a zeroed `m × n` block first costs a pass
    // over memory, and fresh pages, for nothing.)
    let mut g = Vec::with_capacity(m * n);
    let mut h = vec![0.0; m];
    let mut row_scale = vec![1.0; m];
    // Where each row, and each free variable's bounds, sit in `constraints`.
    let mut row_position = vec![usize::MAX; m];
    let mut constraints: Vec<Constraint> = Vec::with_capacity(m + 2 * n);
    for i in 0..m {
        let full = &qp.rows[i * n_all..(i + 1) * n_all];
        let rhs = qp.rhs[i] - fixed_part(full);
        g.extend(free.iter().map(|&j| full[j]));
        let row = &mut g[i * n..(i + 1) * n];
        let largest = row.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        if largest == 0.0 {
            if rhs < 0.0 {
                return Err(QpError::Infeasible);
            }
            continue;
        }
        let inverse = 1.0 / largest;
        row.iter_mut().for_each(|v| *v *= inverse);
        h[i] = rhs * inverse;
        row_scale[i] = inverse;
        row_position[i] = constraints.len();
        constraints.push(Constraint::Row(i));
    }
    let lo: Vec<f64> = free.iter().map(|&j| qp.lower[j]).collect();
    let hi: Vec<f64> = free.iter().map(|&j| qp.upper[j]).collect();
    let mut free_index = vec![usize::MAX; n_all];
    let mut upper_position = vec![usize::MAX; n];
    let mut lower_position = vec![usize::MAX; n];
    for (k, &j) in free.iter().enumerate() {
        free_index[j] = k;
        if hi[k].is_finite() {
            upper_position[k] = constraints.len();
            constraints.push(Constraint::Upper(k));
        }
        if lo[k].is_finite() {
            lower_position[k] = constraints.len();
            constraints.push(Constraint::Lower(k));
        }
    }
    let columns = transpose(&g, m, n);
    let bands = if m == 0 {
        vec![(0, 0); n]
    } else {
        columns.chunks_exact(m).map(nonzero_band).collect()
    };
    let problem = Reduced {
        n,
        g,
        columns,
        bands,
        h,
        lo,
        hi,
    };
    // Each constraint is held to a tolerance of its own size, never to that of another: one
    // huge row value (a broken warm start of example1-fine: 8.6e14) would otherwise let a step
    // leave a bound of −1 by thousands and still pass the check. A row's slack carries the
    // round-off of its product with x, which the bounds keep to their size.
    let bound_norm = problem
        .lo
        .iter()
        .chain(&problem.hi)
        .filter(|v| v.is_finite())
        .fold(1.0_f64, |a, v| a.max(v.abs()));
    // A row scaled down by a large coefficient would hold to its tolerance in scaled units
    // while missing its own limit by far more (a rotor row at the end of a graded profile has
    // coefficients near 1e5): rows are held to the tolerance in the units they were given,
    // down to a floor that round-off in the scaled slacks cannot reach.
    let thresholds: Vec<f64> = constraints
        .iter()
        .map(|&c| match c {
            Constraint::Row(i) => {
                FEASIBILITY_TOLERANCE
                    * problem.h[i].abs().max(bound_norm)
                    * row_scale[i].clamp(ROW_TOLERANCE_FLOOR, 1.0)
            }
            Constraint::Upper(k) => FEASIBILITY_TOLERANCE * problem.hi[k].abs().max(1.0),
            Constraint::Lower(k) => FEASIBILITY_TOLERANCE * problem.lo[k].abs().max(1.0),
        })
        .collect();

    let mut x = vec![0.0; n];
    let mut multipliers: Vec<(Constraint, f64)> = Vec::new();
    let mut iterations = 0;
    let mut kept = None;
    if n > 0 {
        // P = L Lᵀ; J = L⁻ᵀ (column-major), so that J Jᵀ = P⁻¹.
        let mut p = vec![0.0; n * n];
        for (a, &r) in free.iter().enumerate() {
            for (b, &c) in free.iter().enumerate() {
                p[a * n + b] = qp.hessian[r * n_all + c];
            }
        }
        let lookup = |table: &[usize], i: usize| table.get(i).copied().unwrap_or(usize::MAX);
        let mut start: Vec<usize> = guess
            .rows
            .iter()
            .map(|&i| lookup(&row_position, i))
            .chain(
                guess
                    .upper
                    .iter()
                    .map(|&v| lookup(&upper_position, lookup(&free_index, v))),
            )
            .chain(
                guess
                    .lower
                    .iter()
                    .map(|&v| lookup(&lower_position, lookup(&free_index, v))),
            )
            .filter(|&c| c != usize::MAX)
            .collect();
        let reused = previous.and_then(|f| {
            f.fit(
                &problem,
                &free,
                &p,
                &constraints,
                &start,
                &upper_position,
                &lower_position,
            )
        });
        let (l, mut factors) = match reused {
            Some(fit) => fit,
            None => {
                let l = cholesky(&p, n).ok_or(QpError::Numerical)?;
                let j = inverse_transpose_lower(&l, n);
                (l, Factors::new(n, j))
            }
        };
        let max_steps = MAX_STEPS_PER_CONSTRAINT * (n + constraints.len());
        for restart in [false, true] {
            iterations += dual_active_set(
                &problem,
                &constraints,
                &q,
                &start,
                &mut factors,
                &mut x,
                &mut multipliers,
                &thresholds,
                max_steps,
            )?;
            let checked = check(
                &problem,
                &p,
                &q,
                &x,
                &multipliers,
                &constraints,
                &thresholds,
            );
            if checked.is_ok() || restart {
                checked?;
                kept = Some(Factorization::keep(
                    &problem,
                    free.clone(),
                    p,
                    l,
                    factors,
                    &constraints,
                ));
                break;
            }
            // The factors' updates lose accuracy over many steps on nearly dependent rows, but
            // the active set they end at is still a near-perfect guess: start from it once
            // more, with fresh factors.
            start = multipliers
                .iter()
                .map(|&(c, _)| match c {
                    Constraint::Row(i) => row_position[i],
                    Constraint::Upper(k) => upper_position[k],
                    Constraint::Lower(k) => lower_position[k],
                })
                .collect();
            factors = Factors::new(n, inverse_transpose_lower(&l, n));
            multipliers.clear();
        }
    }
    // With every variable fixed (n = 0) there is nothing left to check: a row has no free
    // coefficient then, so it was settled by its sign above, and no bound is a constraint.

    for (&j, &v) in free.iter().zip(&x) {
        x_all[j] = v;
    }
    let mut row_multipliers = vec![0.0; m];
    let mut active = ActiveSet::default();
    for &(c, u) in &multipliers {
        match c {
            Constraint::Row(i) => {
                row_multipliers[i] = u * row_scale[i];
                active.rows.push(i);
            }
            Constraint::Upper(k) => active.upper.push(free[k]),
            Constraint::Lower(k) => active.lower.push(free[k]),
        }
    }
    let solution = QpSolution {
        x: x_all,
        row_multipliers,
        iterations,
    };
    Ok((solution, active, kept))
}

/// The method's factors: `J = L⁻ᵀ Q` (column-major `n × n`) and the upper-triangular `R`
/// (column-major, its first `q` columns in use), with `L⁻¹ N = Q [R; 0]` for the active normals
/// `N`.
struct Factors {
    n: usize,
    j: Vec<f64>,
    r: Vec<f64>,
    /// Indices into the constraints, in the order of `R`'s columns.
    active: Vec<usize>,
}

impl Factors {
    /// No constraint active: `J = L⁻ᵀ` as given.
    fn new(n: usize, j: Vec<f64>) -> Self {
        Self {
            n,
            j,
            r: vec![0.0; n * n],
            active: Vec::with_capacity(n),
        }
    }

    /// Makes the constraint whose projection is `d = Jᵀ n` active: rotates `d₂` onto its first
    /// entry and appends `d₁` to `R`.
    #[inline(always)]
    fn add(&mut self, index: usize, d: &mut [f64]) {
        let (n, q) = (self.n, self.active.len());
        for k in (q + 1..n).rev() {
            if d[k] != 0.0 {
                let (c, s) = rotation(d[k - 1], d[k]);
                d[k - 1] = c * d[k - 1] + s * d[k];
                d[k] = 0.0;
                rotate_columns(&mut self.j, n, k - 1, c, s);
            }
        }
        self.r[q * n..q * n + q + 1].copy_from_slice(&d[..=q]);
        self.active.push(index);
    }

    /// Releases the active constraint at position `at` and restores `R`'s triangle.
    #[inline(always)]
    fn drop(&mut self, at: usize) -> usize {
        let (n, q) = (self.n, self.active.len());
        let r = &mut self.r;
        for c in at..q - 1 {
            r.copy_within((c + 1) * n..(c + 1) * n + c + 2, c * n);
        }
        for k in at..q - 1 {
            if r[k * n + k + 1] == 0.0 {
                continue;
            }
            let (c, s) = rotation(r[k * n + k], r[k * n + k + 1]);
            for col in k..q - 1 {
                let (a, b) = (r[col * n + k], r[col * n + k + 1]);
                r[col * n + k] = c * a + s * b;
                r[col * n + k + 1] = -s * a + c * b;
            }
            rotate_columns(&mut self.j, n, k, c, s);
        }
        self.active.remove(at)
    }

    /// `y = R⁻¹ v` on the first `q` entries.
    #[inline(always)]
    fn solve_r(&self, v: &[f64], y: &mut [f64]) {
        let (n, q) = (self.n, self.active.len());
        // By columns: each solved entry is taken out of those above it, down `R`'s contiguous
        // column. (By rows, each entry's sum strides across the columns and waits on one
        // serial chain of additions: 13 % of this method's time on example1-fine.)
        y[..q].copy_from_slice(&v[..q]);
        for k in (0..q).rev() {
            let column = &self.r[k * n..k * n + k + 1];
            let yk = y[k] / column[k];
            y[k] = yk;
            for (yi, rik) in y[..k].iter_mut().zip(&column[..k]) {
                *yi -= rik * yk;
            }
        }
    }

    /// The minimiser with every active constraint held as an equality, and its multipliers:
    /// `x = −J₂J₂ᵀq + J₁R⁻ᵀb`, `u = R⁻¹(R⁻ᵀb + J₁ᵀq)`.
    #[inline(always)]
    fn equality_point(
        &self,
        problem: &Reduced,
        constraints: &[Constraint],
        linear: &[f64],
        x: &mut [f64],
        u: &mut Vec<f64>,
    ) {
        let (n, q) = (self.n, self.active.len());
        let jq: Vec<f64> = (0..n)
            .map(|k| dot(&self.j[k * n..(k + 1) * n], linear))
            .collect();
        // w = R⁻ᵀ b by forward substitution.
        let mut w = vec![0.0; q];
        for k in 0..q {
            let b = problem.bound(constraints[self.active[k]]);
            let sum = dot(&self.r[k * n..k * n + k], &w[..k]);
            w[k] = (b - sum) / self.r[k * n + k];
        }
        x.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..n {
            let weight = if k < q { w[k] } else { -jq[k] };
            for (xi, jik) in x.iter_mut().zip(&self.j[k * n..(k + 1) * n]) {
                *xi += weight * jik;
            }
        }
        let v: Vec<f64> = (0..q).map(|k| w[k] + jq[k]).collect();
        u.resize(q, 0.0);
        self.solve_r(&v, u);
    }
}

impl Factorization {
    /// The factors a solve ended with, and what identifies its active constraints in another
    /// QP.
    fn keep(
        problem: &Reduced,
        free: Vec<usize>,
        hessian: Vec<f64>,
        cholesky: Vec<f64>,
        factors: Factors,
        constraints: &[Constraint],
    ) -> Self {
        let n = problem.n;
        let mut row_coefficients = Vec::new();
        let active = factors
            .active
            .iter()
            .map(|&index| match constraints[index] {
                Constraint::Row(i) => {
                    let offset = row_coefficients.len();
                    row_coefficients.extend_from_slice(&problem.g[i * n..(i + 1) * n]);
                    Normal::Row(offset)
                }
                Constraint::Upper(k) => Normal::Upper(k),
                Constraint::Lower(k) => Normal::Lower(k),
            })
            .collect();
        Self {
            free,
            hessian,
            cholesky,
            j: factors.j,
            r: factors.r,
            active,
            row_coefficients,
        }
    }

    /// The factors for this QP, with `L`, where they fit it: the same free variables and `P`,
    /// and each active constraint found among the `start` constraints (a row with the same
    /// scaled coefficients, a bound of the same variable). `None` where anything differs.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn fit(
        &self,
        problem: &Reduced,
        free: &[usize],
        hessian: &[f64],
        constraints: &[Constraint],
        start: &[usize],
        upper_position: &[usize],
        lower_position: &[usize],
    ) -> Option<(Vec<f64>, Factors)> {
        let n = problem.n;
        if self.free != free || self.hessian != hessian {
            return None;
        }
        let mut unmatched: Vec<usize> = start
            .iter()
            .copied()
            .filter(|&c| matches!(constraints[c], Constraint::Row(_)))
            .collect();
        let mut active = Vec::with_capacity(self.active.len());
        for &normal in &self.active {
            let index = match normal {
                Normal::Row(offset) => {
                    let coefficients = &self.row_coefficients[offset..offset + n];
                    let at = unmatched.iter().position(|&c| match constraints[c] {
                        Constraint::Row(i) => &problem.g[i * n..(i + 1) * n] == coefficients,
                        _ => false,
                    })?;
                    unmatched.swap_remove(at)
                }
                Normal::Upper(k) => *upper_position.get(k).filter(|&&c| c != usize::MAX)?,
                Normal::Lower(k) => *lower_position.get(k).filter(|&&c| c != usize::MAX)?,
            };
            active.push(index);
        }
        let factors = Factors {
            n,
            j: self.j.clone(),
            r: self.r.clone(),
            active,
        };
        Some((self.cholesky.clone(), factors))
    }
}

/// The method proper, with `J = L⁻ᵀ`; `start` are constraints to try first. On return `x` is the
/// minimiser and `multipliers` holds the active constraints and their multipliers; the count of
/// steps is returned.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn dual_active_set(
    problem: &Reduced,
    constraints: &[Constraint],
    linear: &[f64],
    start: &[usize],
    factors: &mut Factors,
    x: &mut [f64],
    multipliers: &mut Vec<(Constraint, f64)>,
    thresholds: &[f64],
    max_steps: usize,
) -> Result<usize, QpError> {
    let n = problem.n;
    let mut u: Vec<f64> = Vec::with_capacity(n);
    // The factors may come with constraints active already (see [`Factorization`]).
    let mut is_active = vec![false; constraints.len()];
    for &index in &factors.active {
        is_active[index] = true;
    }
    let mut d = vec![0.0; n];
    let mut z = vec![0.0; n];
    let mut dual = vec![0.0; n];
    let mut steps = 0;
    // h − G x, recomputed before each choice of a violated constraint (partial steps need
    // only the chosen one's).
    let mut row_slack = vec![0.0; problem.h.len()];
    let slack_of = |c: Constraint, x: &[f64], row_slack: &[f64]| match c {
        Constraint::Row(i) => row_slack[i],
        _ => problem.slack(c, x),
    };

    // The guess: its independent members as equalities, then release the ones whose
    // multipliers are negative, one at a time (a dual-feasible start for the method).
    for &index in start {
        if is_active[index] || factors.active.len() == n {
            continue;
        }
        problem.project(constraints[index], &factors.j, &mut d);
        let q = factors.active.len();
        let along: f64 = d[q..].iter().map(|v| v * v).sum();
        let total: f64 = d.iter().map(|v| v * v).sum();
        if along > 1e-10 * total {
            factors.add(index, &mut d);
            is_active[index] = true;
        }
    }
    loop {
        factors.equality_point(problem, constraints, linear, x, &mut u);
        let most_negative = (0..u.len()).min_by(|&a, &b| u[a].total_cmp(&u[b]));
        match most_negative {
            Some(k) if u[k] < 0.0 => {
                is_active[factors.drop(k)] = false;
                steps += 1;
            }
            _ => break,
        }
    }
    problem.row_slacks(x, &mut row_slack);
    let mut stale = false;

    loop {
        // The most violated constraint.
        if stale {
            problem.row_slacks(x, &mut row_slack);
            stale = false;
        }
        let mut worst = (usize::MAX, 0.0);
        for (index, &c) in constraints.iter().enumerate() {
            if is_active[index] {
                continue;
            }
            let s = slack_of(c, x, &row_slack);
            if s < -thresholds[index] && s < worst.1 {
                worst = (index, s);
            }
        }
        let (index, mut slack) = worst;
        if index == usize::MAX {
            // Recompute the point from the factors: it removes the drift of the steps.
            factors.equality_point(problem, constraints, linear, x, &mut u);
            u.iter_mut().for_each(|v| *v = v.max(0.0));
            multipliers.clear();
            multipliers.extend(
                factors
                    .active
                    .iter()
                    .map(|&i| constraints[i])
                    .zip(u.iter().copied()),
            );
            return Ok(steps);
        }
        let p = constraints[index];
        let mut u_p = 0.0;
        loop {
            steps += 1;
            if steps > max_steps {
                return Err(QpError::NotConverged);
            }
            let q = factors.active.len();
            problem.project(p, &factors.j, &mut d);
            // Primal direction z = J₂ d₂ and dual direction R⁻¹ d₁.
            z.iter_mut().for_each(|v| *v = 0.0);
            for (column, dk) in factors.j.chunks_exact(n).zip(&d).skip(q) {
                for (zi, jik) in z.iter_mut().zip(column) {
                    *zi += jik * dk;
                }
            }
            factors.solve_r(&d, &mut dual);
            let along: f64 = d[q..].iter().map(|v| v * v).sum();
            let total: f64 = d.iter().map(|v| v * v).sum();
            // Partial step: the first active multiplier to reach zero.
            let mut partial = (usize::MAX, f64::INFINITY);
            for k in 0..q {
                if dual[k] > 0.0 {
                    let t = u[k] / dual[k];
                    if t < partial.1 {
                        partial = (k, t);
                    }
                }
            }
            // Full step: the violated constraint becomes active. (After a partial step p may
            // hold to round-off: then it joins at once.)
            let full = if along > 1e-14 * total.max(f64::MIN_POSITIVE) {
                (-slack).max(0.0) / along
            } else {
                f64::INFINITY
            };
            let t = partial.1.min(full);
            if !t.is_finite() {
                return Err(QpError::Infeasible);
            }
            if full.is_finite() && t > 0.0 {
                for (xi, zi) in x.iter_mut().zip(&z) {
                    *xi += t * zi;
                }
                stale = true;
            }
            for k in 0..q {
                // (The blocking multiplier lands on zero; round-off must not leave it below.)
                u[k] = (u[k] - t * dual[k]).max(0.0);
            }
            u_p += t;
            if full <= partial.1 {
                factors.add(index, &mut d);
                u.push(u_p);
                is_active[index] = true;
                break;
            }
            is_active[factors.drop(partial.0)] = false;
            u.remove(partial.0);
            slack = problem.slack(p, x);
        }
    }
}

/// Checks the answer: constraints hold, multipliers are non-negative, and the gradient of the
/// Lagrangian vanishes (relative to the terms it is made of).
#[inline(always)]
fn check(
    problem: &Reduced,
    p: &[f64],
    q: &[f64],
    x: &[f64],
    multipliers: &[(Constraint, f64)],
    constraints: &[Constraint],
    thresholds: &[f64],
) -> Result<(), QpError> {
    let n = problem.n;
    if x.iter().any(|v| !v.is_finite()) {
        return Err(QpError::Numerical);
    }
    if constraints
        .iter()
        .zip(thresholds)
        .any(|(&c, &t)| problem.slack(c, x) < -10.0 * t)
    {
        return Err(QpError::NotConverged);
    }
    if multipliers.iter().any(|&(_, u)| u.is_nan() || u < 0.0) {
        return Err(QpError::NotConverged);
    }
    // ∇f − N u = P x + q − Σ u n.
    let mut residual: Vec<f64> = (0..n)
        .map(|a| dot(&p[a * n..(a + 1) * n], x) + q[a])
        .collect();
    let scale = residual
        .iter()
        .chain(q)
        .fold(1.0_f64, |m, v| m.max(v.abs()))
        .max(multipliers.iter().fold(0.0_f64, |m, &(_, u)| m.max(u)));
    for &(c, u) in multipliers {
        problem.add_normal(c, -u, &mut residual);
    }
    let worst = residual.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if worst > 1e-9 * scale {
        return Err(QpError::NotConverged);
    }
    Ok(())
}

/// Lower Cholesky factor (row-major) of the symmetric row-major `a`, or `None` when `a` is not
/// positive definite.
#[inline(always)]
fn cholesky(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut l = vec![0.0; n * n];
    for i in 0..n {
        for k in 0..=i {
            let sum = a[i * n + k] - dot(&l[i * n..i * n + k], &l[k * n..k * n + k]);
            if i == k {
                if sum.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                    return None;
                }
                l[i * n + i] = sum.sqrt();
            } else {
                l[i * n + k] = sum / l[k * n + k];
            }
        }
    }
    Some(l)
}

/// `L⁻ᵀ` as a column-major matrix, from the row-major lower-triangular `l`: column `k` of the
/// result is row `k` of `L⁻¹`.
#[inline(always)]
fn inverse_transpose_lower(l: &[f64], n: usize) -> Vec<f64> {
    // Row k of L⁻¹ solves yᵀ L = e_kᵀ, i.e. Lᵀ y = e_k (back substitution, y_i = 0 for i > k):
    // y_i = (δ_ik − Σ_{c = i+1..=k} l_ci y_c) / l_ii. Every k at once, entry i after entry i,
    // with the sum taken over c in the same order for each k: the same bits as one k at a time,
    // but the inner loop runs over k (contiguous in `rows`, vectorised) instead of being one
    // chain of dependent subtractions.
    // rows[c * n + k] = (row k of L⁻¹)_c, nonzero for c ≤ k only.
    let mut rows = vec![0.0; n * n];
    let mut acc = vec![0.0; n];
    for i in (0..n).rev() {
        acc[i..].iter_mut().for_each(|v| *v = 0.0);
        acc[i] = 1.0;
        for c in i + 1..n {
            let lci = l[c * n + i];
            let (acc_tail, y_tail) = (&mut acc[c..], &rows[c * n + c..(c + 1) * n]);
            for (a, y) in acc_tail.iter_mut().zip(y_tail) {
                *a -= lci * y;
            }
        }
        let pivot = l[i * n + i];
        for (out, a) in rows[i * n + i..(i + 1) * n].iter_mut().zip(&acc[i..]) {
            *out = a / pivot;
        }
    }
    transpose(&rows, n, n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::qp::random::random_qps;
    use crate::planner::qp::{self, QpSettings};

    #[test]
    fn random_qps_match_the_interior_point_method() {
        let mut active_rows = 0;
        for (case, random) in random_qps(60, 0.05).iter().enumerate() {
            let qp = random.qp();
            let (exact, active) =
                solve(&qp, &ActiveSet::default()).unwrap_or_else(|e| panic!("case {case}: {e}"));
            // Started from its own active set, or from a wrong guess, it gives the same answer.
            let (again, same) = solve(&qp, &active).expect("from the solution");
            assert_eq!(same, active, "case {case}");
            let wrong = ActiveSet {
                rows: (0..random.m).step_by(2).collect(),
                upper: (0..random.n).step_by(3).collect(),
                lower: (1..random.n).step_by(3).collect(),
            };
            let (guessed, _) = solve(&qp, &wrong).expect("from a wrong guess");
            for (a, b) in [(&again, &exact), (&guessed, &exact)] {
                for (x, y) in a.x.iter().zip(&b.x) {
                    assert!((x - y).abs() <= 1e-9, "case {case}: {x} against {y}");
                }
            }
            let interior = qp::solve(&qp, &QpSettings::default()).expect("interior point");
            let objective = |x: &[f64]| {
                let n = random.n;
                (0..n)
                    .map(|i| x[i] * (0.5 * dot(&random.p[i * n..(i + 1) * n], x) + random.q[i]))
                    .sum::<f64>()
            };
            let (a, b) = (objective(&exact.x), objective(&interior.x));
            assert!(
                (a - b).abs() <= 1e-7 * (1.0 + b.abs()),
                "case {case}: objective {a} against {b}"
            );
            for (j, (x, y)) in exact.x.iter().zip(&interior.x).enumerate() {
                assert!((x - y).abs() <= 1e-5, "case {case}: x[{j}] {x} against {y}");
            }
            for (i, (z, w)) in exact
                .row_multipliers
                .iter()
                .zip(&interior.row_multipliers)
                .enumerate()
            {
                assert!(
                    (z - w).abs() <= 1e-5 * (1.0 + w.abs()),
                    "case {case}: z[{i}] {z} against {w}"
                );
            }
            active_rows += exact.row_multipliers.iter().filter(|&&z| z > 0.0).count();
            assert_eq!(exact.x.len(), random.n);
            assert_eq!(exact.row_multipliers.len(), random.m);
        }
        // The cases must exercise rows, not only bounds.
        assert!(active_rows > 60, "{active_rows} active rows");
    }

    /// A second-order correction's QP (other right-hand sides, a row more) solved from the
    /// first QP's factors gives the fresh solve's answer; where nothing needs to change, the
    /// factors come back untouched (they were used, not rebuilt), and factors of another
    /// Hessian are not used at all.
    #[test]
    fn a_solve_from_earlier_factors_matches_a_fresh_one() {
        let mut reused = 0;
        for (case, random) in random_qps(60, 0.05).iter().enumerate() {
            let (n, m) = (random.n, random.m);
            let (_, active, factors) =
                solve_with_factors(&random.qp(), &ActiveSet::default(), None).expect("first");
            let factors = factors.expect("factors of a QP with free variables");
            // Right-hand sides moved by up to 1 %, and a row appended that the point keeps.
            let mut g = random.g.clone();
            g.extend((0..n).map(|j| 0.5 * (random.g[j] - random.g[n + j])));
            let mut h: Vec<f64> = random
                .h
                .iter()
                .enumerate()
                .map(|(i, v)| v * (1.0 + 0.01 * ((i % 3) as f64 - 1.0)))
                .collect();
            h.push(1e3);
            let corrected = Qp {
                rows: &g,
                rhs: &h,
                ..random.qp()
            };
            let (fresh, fresh_active) = solve(&corrected, &active).expect("fresh");
            let (warm, warm_active, again) =
                solve_with_factors(&corrected, &active, Some(&factors)).expect("warm");
            for (x, y) in warm.x.iter().zip(&fresh.x) {
                assert!((x - y).abs() <= 1e-9, "case {case}: {x} against {y}");
            }
            for (z, w) in warm.row_multipliers.iter().zip(&fresh.row_multipliers) {
                assert!((z - w).abs() <= 1e-8 * (1.0 + w.abs()), "case {case}");
            }
            assert_eq!(warm.row_multipliers.len(), m + 1);
            if warm.iterations == 0 && warm_active == active {
                let again = again.expect("factors");
                assert_eq!(again.j, factors.j, "case {case}: rebuilt, not reused");
                assert_eq!(again.r, factors.r, "case {case}");
                reused += 1;
            }
            assert_eq!(
                (warm_active.rows.len(), warm_active.upper.len()),
                (fresh_active.rows.len(), fresh_active.upper.len()),
                "case {case}"
            );
            // Another Hessian: the old factors must not be used.
            let p: Vec<f64> = random.p.iter().map(|v| 2.0 * v).collect();
            let steeper = Qp {
                hessian: &p,
                ..corrected
            };
            let (fresh, _) = solve(&steeper, &active).expect("fresh, other Hessian");
            let (warm, _, _) =
                solve_with_factors(&steeper, &active, Some(&factors)).expect("warm, other Hessian");
            for (x, y) in warm.x.iter().zip(&fresh.x) {
                assert!((x - y).abs() <= 1e-9, "case {case}: {x} against {y}");
            }
        }
        assert!(reused > 20, "{reused} of 60 reused their factors");
    }

    #[test]
    fn the_vector_build_gives_the_same_bits() {
        // `solve` runs the AVX2 build where the CPU has it; both builds must agree exactly.
        for random in random_qps(40, 0.05) {
            let qp = random.qp();
            let none = ActiveSet::default();
            let (a, a_set) = solve(&qp, &none).expect("solve");
            let (b, b_set, _) = solve_portable(&qp, &none, None).expect("portable solve");
            assert_eq!(a_set, b_set);
            assert_eq!(a.iterations, b.iterations);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a.x), bits(&b.x));
            assert_eq!(bits(&a.row_multipliers), bits(&b.row_multipliers));
        }
    }

    #[test]
    fn banded_products_match_full_columns_to_the_bit() {
        // Rows that depend on a moving window of columns (as sampled rows depend on the
        // control points whose support holds their instant), a dense last column (the
        // duration), an all-zero column, and a zero inside a band.
        let (m, n) = (23, 9);
        let mut g = vec![0.0; m * n];
        for i in 0..m {
            let first = i * (n - 3) / m;
            for j in first..(first + 3).min(n - 2) {
                g[i * n + j] = ((i * 7 + j * 3) % 11) as f64 / 3.0 - 1.7;
            }
            g[i * n + n - 1] = 0.1 * i as f64 - 1.0;
        }
        g[5 * n + 1] = 0.0;
        let columns = transpose(&g, m, n);
        let bands: Vec<(usize, usize)> = columns.chunks_exact(m).map(nonzero_band).collect();
        assert_eq!(
            bands[n - 2],
            (0, 0),
            "the all-zero column has an empty band"
        );
        assert!(
            bands[0].1 < m && bands[n - 3].0 > 0,
            "the bands are narrower than the rows"
        );
        let problem = Reduced {
            n,
            g,
            columns,
            bands,
            h: (0..m).map(|i| 0.3 * i as f64 - 2.0).collect(),
            lo: vec![-1.0; n],
            hi: vec![1.0; n],
        };
        let x: Vec<f64> = (0..n).map(|j| 0.37 * j as f64 - 1.1).collect();
        let mut banded = vec![0.0; m];
        problem.row_slacks(&x, &mut banded);
        let mut full = problem.h.clone();
        for (column, xj) in problem.columns.chunks_exact(m).zip(&x) {
            let a = -xj;
            for (o, g) in full.iter_mut().zip(column) {
                *o += a * g;
            }
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&banded), bits(&full));
    }

    #[test]
    fn a_repeated_row_and_fixed_variable_are_handled() {
        // min (x − 2)² + (y − 2)² + z², x + y ≤ 1 twice, z fixed at 0.5.
        let qp = Qp {
            hessian: &[2.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0],
            linear: &[-4.0, -4.0, 0.0],
            rows: &[1.0, 1.0, 0.0, 2.0, 2.0, 0.0],
            rhs: &[1.0, 2.0],
            lower: &[-10.0, -10.0, 0.5],
            upper: &[10.0, 10.0, 0.5],
        };
        let (s, active) = solve(&qp, &ActiveSet::default()).expect("solves");
        assert_eq!(active.rows.len(), 1, "{active:?}");
        assert!((s.x[0] - 0.5).abs() < 1e-12 && (s.x[1] - 0.5).abs() < 1e-12);
        assert_eq!(s.x[2], 0.5);
        // Stationarity: 2(x − 2) + z₁ + 2 z₂ = 0, so z₁ + 2 z₂ = 3.
        let z = &s.row_multipliers;
        assert!((z[0] + 2.0 * z[1] - 3.0).abs() < 1e-10, "{z:?}");
        assert!(z.iter().all(|&v| v >= 0.0));
    }

    #[test]
    fn every_variable_fixed_is_decided_by_the_rows_at_the_fixed_point() {
        // x = 1 and y = 2 fixed; x + y ≤ h holds for h = 3 and fails for h = 2.9.
        let qp = |rhs: &'static [f64]| Qp {
            hessian: &[1.0, 0.0, 0.0, 1.0],
            linear: &[0.0, 0.0],
            rows: &[1.0, 1.0],
            rhs,
            lower: &[1.0, 2.0],
            upper: &[1.0, 2.0],
        };
        let (s, active) = solve(&qp(&[3.0]), &ActiveSet::default()).expect("feasible");
        assert_eq!(s.x, vec![1.0, 2.0]);
        assert!(active.rows.is_empty() && s.row_multipliers == vec![0.0]);
        assert!(matches!(
            solve(&qp(&[2.9]), &ActiveSet::default()),
            Err(QpError::Infeasible)
        ));
    }

    #[test]
    fn a_row_with_large_coefficients_holds_in_its_own_units() {
        // min ½x² − x (minimiser x = 1) with 1e7·x ≤ 1e7 − 1e-4: the row misses its limit by
        // 1e-4 at x = 1, which is only 1e-11 once the row is scaled to a unit coefficient, under
        // the scaled tolerance. The SQP's rotor rows at the end of a graded profile look like
        // this, and a QP that let them off ended a solve as "infeasible" with the trust region
        // shrunk to nothing.
        let qp = Qp {
            hessian: &[1.0],
            linear: &[-1.0],
            rows: &[1e7],
            rhs: &[1e7 - 1e-4],
            lower: &[f64::NEG_INFINITY],
            upper: &[f64::INFINITY],
        };
        let (s, active) = solve(&qp, &ActiveSet::default()).expect("solves");
        let residual = 1e7 * s.x[0] - (1e7 - 1e-4);
        assert!(residual <= 1e-9, "row missed by {residual:e}");
        assert_eq!(active.rows, vec![0]);
        assert!((s.row_multipliers[0] * 1e7 - 1e-11).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn a_constraint_holds_beside_a_huge_right_hand_side() {
        // min ½x² − 10x (minimiser x = 10) with x ≤ 1, as a bound or as a row, beside a far-off
        // row x ≤ 1e15. A tolerance taken from the largest right-hand side (1e-10 · 1e15 =
        // 1e5) would let x = 10 pass as feasible; a broken SQP iterate produced such a row and
        // a step far past its bounds.
        let as_bound = Qp {
            hessian: &[1.0],
            linear: &[-10.0],
            rows: &[1.0],
            rhs: &[1e15],
            lower: &[f64::NEG_INFINITY],
            upper: &[1.0],
        };
        let as_row = Qp {
            rows: &[1.0, 1.0],
            rhs: &[1.0, 1e15],
            upper: &[f64::INFINITY],
            ..as_bound
        };
        for (qp, bound) in [(as_bound, true), (as_row, false)] {
            let (s, active) = solve(&qp, &ActiveSet::default()).expect("solves");
            assert!(s.x[0] <= 1.0 + 1e-9, "x = {} (bound: {bound})", s.x[0]);
            let held = if bound { &active.upper } else { &active.rows };
            assert_eq!(held, &vec![0]);
        }
    }

    #[test]
    fn bounds_alone_clip_the_unconstrained_minimiser() {
        // min (x − 2)² + (y + 3)² on the box [−1, 1]²: no rows at all.
        let qp = Qp {
            hessian: &[2.0, 0.0, 0.0, 2.0],
            linear: &[-4.0, 6.0],
            rows: &[],
            rhs: &[],
            lower: &[-1.0, -1.0],
            upper: &[1.0, 1.0],
        };
        let (s, active) = solve(&qp, &ActiveSet::default()).expect("solves");
        assert_eq!(s.x, vec![1.0, -1.0]);
        assert_eq!((active.upper, active.lower), (vec![0], vec![1]));
    }

    #[test]
    fn infeasible_rows_are_reported() {
        // x ≤ −1 and −x ≤ −1 (x ≥ 1).
        let qp = Qp {
            hessian: &[1.0],
            linear: &[0.0],
            rows: &[1.0, -1.0],
            rhs: &[-1.0, -1.0],
            lower: &[f64::NEG_INFINITY],
            upper: &[f64::INFINITY],
        };
        assert_eq!(
            solve(&qp, &ActiveSet::default()).err(),
            Some(QpError::Infeasible)
        );
        // A singular P is refused, not solved wrongly.
        let singular = Qp {
            hessian: &[0.0],
            ..qp
        };
        assert_eq!(
            solve(&singular, &ActiveSet::default()).err(),
            Some(QpError::Numerical)
        );
    }
}
