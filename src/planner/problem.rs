//! The planning problem and its transcription into the SQP's [`Nlp`]: which control points are
//! decision variables, how they are scaled, the sample grid and the constraint rows.

use super::ad::{Dual, Scalar};
use super::limits::{
    attitude_rows, clearance_row, dynamic_row_kind, dynamic_rows, LimitKind, ATTITUDE_ROW,
    DYNAMIC_ROWS,
};
use super::model::Vehicle;
use super::obstacles::{Collider, Obstacle};
use super::spline::SUPPORT;
use super::sqp::{Nlp, Rows};
use super::trajectory::{compose, FlatJets, Path, Segment, MOTION_PINNED};

/// Local AD slots of one sample: 6 path control points × 4 outputs, 6 motion points, the duration.
const SLOTS: usize = SUPPORT * 4 + SUPPORT + 1;
type D = Dual<SLOTS>;
const MOTION_SLOT: usize = SUPPORT * 4;
const DURATION_SLOT: usize = SLOTS - 1;

/// The jet entries the rows read: position (clearance), acceleration, jerk and snap (attitude
/// and rotor speeds) of each axis, and yaw with its first two derivatives.
const JET_INPUTS: usize = 15;

/// The entries of `jets` that the rows read, in the order of [`jets_from_inputs`], by
/// reference: a dual number over a sample's slots is 256 bytes, and copies of them cost more
/// than the arithmetic that reads them.
#[inline(always)]
fn jet_inputs<S: Scalar>(jets: &FlatJets<S>) -> [&S; JET_INPUTS] {
    std::array::from_fn(|k| match k {
        0..=2 => &jets.position[k][0],
        3..=11 => &jets.position[(k - 3) / 3][2 + (k - 3) % 3],
        _ => &jets.yaw[k - 12],
    })
}

/// Jets whose read entries are `make(k, inputs[k])` (velocity, which no row reads, is zero).
#[inline(always)]
fn jets_from_inputs<S: Scalar>(
    inputs: &[f64; JET_INPUTS],
    make: impl Fn(usize, f64) -> S,
) -> FlatJets<S> {
    let mut jets = FlatJets {
        position: [[S::cst(0.0); 5]; 3],
        yaw: [S::cst(0.0); 3],
    };
    for (k, &value) in inputs.iter().enumerate() {
        let entry = make(k, value);
        match k {
            0..=2 => jets.position[k][0] = entry,
            3..=11 => jets.position[(k - 3) / 3][2 + (k - 3) % 3] = entry,
            _ => jets.yaw[k - 12] = entry,
        }
    }
    jets
}

/// Which of a sample's dynamic rows carry weight in its Hessian.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DynamicRows {
    /// None of them.
    None,
    /// Only the attitude rows ([`ATTITUDE_ROW`] on).
    Attitude,
    /// Some rotor row: the whole rotor state is needed.
    All,
}

/// The jet entries each kind of row reads ([`jet_inputs`]' order): the attitude rows the
/// acceleration of each axis and the yaw, the other dynamic rows also jerk, snap and the yaw's
/// derivatives, the clearance rows the position.
const ATTITUDE_INPUTS: [usize; 4] = [3, 6, 9, 12];
const DYNAMIC_INPUTS: [usize; 12] = [3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14];
const POSITION_INPUTS: [usize; 3] = [0, 1, 2];
const ALL_INPUTS: [usize; JET_INPUTS] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14];

/// `gradient` at `at`, and its Jacobian by forward differences over the columns `reads` (the
/// others zero), symmetrised.
#[inline(always)]
fn differenced(
    at: &[f64; JET_INPUTS],
    reads: &[usize],
    gradient: impl Fn(&[f64; JET_INPUTS]) -> [f64; JET_INPUTS],
) -> ([f64; JET_INPUTS], [[f64; JET_INPUTS]; JET_INPUTS]) {
    let g0 = gradient(at);
    let mut hessian = [[0.0; JET_INPUTS]; JET_INPUTS];
    for &col in reads {
        let step = 1e-6 * at[col].abs().max(1.0);
        let mut q = *at;
        q[col] += step;
        let g1 = gradient(&q);
        for (row, h) in hessian.iter_mut().enumerate() {
            h[col] = (g1[row] - g0[row]) / step;
        }
    }
    let symmetric =
        std::array::from_fn(|a| std::array::from_fn(|b| 0.5 * (hessian[a][b] + hessian[b][a])));
    (g0, symmetric)
}

/// Scale of the variables in the SQP (physical = scale × scaled): sets the trust-region shape.
const POSITION_SCALE_M: f64 = 0.3;
const YAW_SCALE_RAD: f64 = 0.1;
const MOTION_SCALE: f64 = 0.1;

/// The workspace box for the vehicle centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// Lower corner (m).
    pub min: [f64; 3],
    /// Upper corner (m).
    pub max: [f64; 3],
}

impl Workspace {
    /// Whether a point lies inside (with a tolerance).
    pub fn contains(&self, p: [f64; 3], tol: f64) -> bool {
        (0..3).all(|c| p[c] >= self.min[c] - tol && p[c] <= self.max[c] + tol)
    }
}

/// One rest-to-rest piece to optimise.
#[derive(Debug, Clone, PartialEq)]
pub struct SegmentSpec {
    /// Initial (or imposed) path; first and last control points are the segment's end points.
    pub path: Path,
    /// Whether each path control point is fixed (start and goal always are).
    pub pinned: Vec<bool>,
    /// Whether the path is imposed (no path control point is a variable).
    pub imposed: bool,
    /// Whether yaw control points are variables (when not imposed).
    pub yaw_free: bool,
    /// Number of free motion-profile control points Nm.
    pub motion_free: usize,
    /// Interior-knot grading of the motion profile, in `[0, MAX_KNOT_GRADING]` (0: uniform
    /// knots, as in the paper; see [`crate::planner::spline::BSplineBasis::graded`]). Other
    /// values are clamped into that range
    /// ([`crate::planner::trajectory::effective_knot_grading`]).
    pub motion_knot_grading: f64,
}

/// Everything the optimizer needs to know.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// The vehicle and its limits.
    pub vehicle: Vehicle,
    /// The workspace box.
    pub workspace: Workspace,
    /// Obstacles.
    pub obstacles: Vec<Obstacle>,
    /// Radius of the sphere that must stay clear of obstacles (m).
    pub vehicle_radius_m: f64,
    /// Fixed altitude for planar scenes: z is not a variable.
    pub fixed_altitude_m: Option<f64>,
    /// The segments, flown one after the other (one for a free path).
    pub segments: Vec<SegmentSpec>,
    /// Constraint samples per segment on the optimisation grid.
    pub samples: usize,
}

/// Where each decision variable lives, and its scale.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    path_var: Vec<[Option<usize>; 4]>,
    motion_var: Vec<Option<usize>>,
    duration_var: usize,
    scale: Vec<f64>,
}

/// One segment's transcription.
pub(crate) struct SegmentNlp<'a> {
    problem: &'a Problem,
    colliders: Vec<Collider>,
    layout: Layout,
    /// The path and motion whose non-variable entries stay as they are.
    template: Segment,
    grid: Vec<f64>,
    objective: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    linear: Vec<(Vec<(usize, f64)>, f64)>,
    /// Kind of each row, in row order.
    kinds: Vec<(LimitKind, usize)>,
    /// Added to every sampled row: a back-off from the limits (normalised units).
    margin: f64,
}

impl<'a> SegmentNlp<'a> {
    /// Builds the transcription of `spec` around the starting segment `start`, with `grid`
    /// the normalised sample times.
    pub(crate) fn new(
        problem: &'a Problem,
        spec: &SegmentSpec,
        start: &Segment,
        grid: Vec<f64>,
    ) -> Self {
        let mut scale = Vec::new();
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        let ws = problem.workspace;
        let vehicle = &problem.vehicle;
        let n_path = start.path.control().len();
        let mut path_var = vec![[None; 4]; n_path];
        if !spec.imposed {
            for (i, slot) in path_var.iter_mut().enumerate() {
                if i == 0 || i + 1 == n_path || spec.pinned.get(i).copied().unwrap_or(false) {
                    continue;
                }
                for (c, entry) in slot.iter_mut().enumerate() {
                    let free = match c {
                        2 => problem.fixed_altitude_m.is_none(),
                        3 => spec.yaw_free,
                        _ => true,
                    };
                    if free {
                        *entry = Some(scale.len());
                        let (s, l, h) = if c == 3 {
                            (YAW_SCALE_RAD, -vehicle.yaw_max_rad, vehicle.yaw_max_rad)
                        } else {
                            (POSITION_SCALE_M, ws.min[c], ws.max[c])
                        };
                        scale.push(s);
                        lo.push(l / s);
                        hi.push(h / s);
                    }
                }
            }
        }
        let n_motion = start.motion.control().len();
        let mut motion_var = vec![None; n_motion];
        for entry in motion_var
            .iter_mut()
            .take(n_motion - MOTION_PINNED)
            .skip(MOTION_PINNED)
        {
            *entry = Some(scale.len());
            scale.push(MOTION_SCALE);
            lo.push(0.0);
            hi.push(1.0 / MOTION_SCALE);
        }
        let duration_var = scale.len();
        let duration_scale = start.duration_s.max(0.1);
        scale.push(duration_scale);
        lo.push(1e-3 / duration_scale);
        hi.push(f64::INFINITY);
        let mut objective = vec![0.0; scale.len()];
        objective[duration_var] = 1.0;
        // Monotone motion: c[k] ≤ c[k+1] for consecutive control points, pinned ones included.
        let mut linear = Vec::new();
        let motion = start.motion.control();
        for k in 0..n_motion - 1 {
            let mut row = Vec::new();
            let mut rhs = 0.0;
            match motion_var[k] {
                Some(v) => row.push((v, MOTION_SCALE)),
                None => rhs -= motion[k],
            }
            match motion_var[k + 1] {
                Some(v) => row.push((v, -MOTION_SCALE)),
                None => rhs += motion[k + 1],
            }
            if !row.is_empty() {
                linear.push((row, rhs));
            }
        }
        let colliders = problem.obstacles.iter().map(Obstacle::collider).collect();
        let mut kinds = Vec::new();
        for j in 0..grid.len() {
            for r in 0..DYNAMIC_ROWS {
                kinds.push((dynamic_row_kind(vehicle, r), j));
            }
            for o in 0..problem.obstacles.len() {
                kinds.push((LimitKind::Clearance { obstacle: o }, j));
            }
        }
        Self {
            problem,
            colliders,
            layout: Layout {
                path_var,
                motion_var,
                duration_var,
                scale,
            },
            template: start.clone(),
            grid,
            objective,
            lo,
            hi,
            linear,
            kinds,
            margin: 0.0,
        }
    }

    /// The same transcription with every sampled row backed off its limit by `margin`
    /// (normalised units), so that peaks between the samples stay within it.
    pub(crate) fn with_margin(self, margin: f64) -> Self {
        Self { margin, ..self }
    }

    /// The scaled variable vector of a segment.
    pub(crate) fn pack(&self, segment: &Segment) -> Vec<f64> {
        let l = &self.layout;
        let mut x = vec![0.0; l.scale.len()];
        for (i, vars) in l.path_var.iter().enumerate() {
            for (c, v) in vars.iter().enumerate() {
                if let (Some(v), Some(p)) = (v, segment.path.control().get(i)) {
                    x[*v] = p[c] / l.scale[*v];
                }
            }
        }
        for (k, v) in l.motion_var.iter().enumerate() {
            if let (Some(v), Some(m)) = (v, segment.motion.control().get(k)) {
                x[*v] = m / l.scale[*v];
            }
        }
        x[l.duration_var] = segment.duration_s / l.scale[l.duration_var];
        x
    }

    /// The segment described by a scaled variable vector.
    pub(crate) fn unpack(&self, x: &[f64]) -> Segment {
        let l = &self.layout;
        let mut segment = self.template.clone();
        for (i, vars) in l.path_var.iter().enumerate() {
            for (c, v) in vars.iter().enumerate() {
                if let Some(v) = v {
                    segment.path.control_mut()[i][c] = x[*v] * l.scale[*v];
                }
            }
        }
        let free: Vec<f64> = l
            .motion_var
            .iter()
            .filter_map(|v| v.map(|v| x[v] * l.scale[v]))
            .collect();
        segment.motion.free_mut().copy_from_slice(&free);
        segment.duration_s = x[l.duration_var] * l.scale[l.duration_var];
        segment
    }

    /// What row `i` stands for, and the grid index of its sample.
    pub(crate) fn row_kind(&self, i: usize) -> Option<(LimitKind, usize)> {
        self.kinds.get(i).copied()
    }

    /// Workspace and yaw limits that control points sit on at `x`.
    pub(crate) fn active_bounds(&self, x: &[f64]) -> Vec<LimitKind> {
        let mut kinds = Vec::new();
        for vars in &self.layout.path_var {
            for (c, v) in vars.iter().enumerate() {
                let Some(v) = *v else { continue };
                let span = (self.hi[v] - self.lo[v]).abs().max(1.0);
                let at_bound = (x[v] - self.lo[v]).abs() < 1e-6 * span
                    || (self.hi[v] - x[v]).abs() < 1e-6 * span;
                if at_bound {
                    kinds.push(if c == 3 {
                        LimitKind::Yaw
                    } else {
                        LimitKind::Workspace
                    });
                }
            }
        }
        kinds
    }

    /// The flat outputs' time derivatives at one sample as dual numbers over its local slots,
    /// and the variable behind each slot.
    #[inline(always)]
    fn sample_jets(&self, segment: &Segment, s: f64) -> ([Option<usize>; SLOTS], FlatJets<D>) {
        let l = &self.layout;
        let mut slot_var = [None; SLOTS];
        // Motion profile with its local variables.
        let mb = segment.motion.basis().eval(s);
        let motion_ctrl = segment.motion.control();
        // Built directly rather than through dual arithmetic: each derivative of a spline is
        // linear in its control points, so its gradient is the basis row itself.
        let mut motion_is_var = [false; SUPPORT];
        for (j, is_var) in motion_is_var.iter_mut().enumerate() {
            if let Some(v) = l.motion_var[mb.first + j] {
                slot_var[MOTION_SLOT + j] = Some(v);
                *is_var = true;
            }
        }
        // (Filled in place: `array::from_fn` over 256-byte duals builds each one aside and
        // copies it in.)
        let mut motion = [D::cst(0.0); 5];
        for (k, out) in motion.iter_mut().enumerate() {
            for j in 0..SUPPORT {
                out.v += mb.d[k][j] * motion_ctrl[mb.first + j];
                if motion_is_var[j] {
                    out.d[MOTION_SLOT + j] = mb.d[k][j];
                }
            }
        }
        // Path at λ(s), with its local variables and its dependence on λ.
        let lambda = motion[0];
        let pb = segment.path.basis().eval(lambda.v);
        let path_ctrl = segment.path.control();
        let mut path_is_var = [[false; 4]; SUPPORT];
        for (j, row) in path_is_var.iter_mut().enumerate() {
            for (c, is_var) in row.iter_mut().enumerate() {
                if let Some(v) = l.path_var[pb.first + j][c] {
                    slot_var[4 * j + c] = Some(v);
                    *is_var = true;
                }
            }
        }
        let mut path = [[D::cst(0.0); 4]; 5];
        for (k, outputs) in path.iter_mut().enumerate() {
            for (c, out) in outputs.iter_mut().enumerate() {
                let mut slope = 0.0;
                for j in 0..SUPPORT {
                    let p = path_ctrl[pb.first + j][c];
                    out.v += pb.d[k][j] * p;
                    slope += pb.d[k + 1][j] * p;
                    if path_is_var[j][c] {
                        out.d[4 * j + c] = pb.d[k][j];
                    }
                }
                // dP⁽ᵏ⁾/dλ = P⁽ᵏ⁺¹⁾, chained through λ's dependence on the motion points.
                for j in 0..SUPPORT {
                    out.d[MOTION_SLOT + j] += slope * lambda.d[MOTION_SLOT + j];
                }
            }
        }
        slot_var[DURATION_SLOT] = Some(l.duration_var);
        let duration = D::variable(segment.duration_s, DURATION_SLOT);
        (slot_var, compose(&path, &motion, duration))
    }

    /// Visits the rows of one sample, in order, from its flat outputs' time derivatives (a
    /// visitor rather than a `Vec`: one heap allocation a sample cost more than its pushes).
    #[inline(always)]
    fn visit_jet_rows<S: Scalar>(&self, jets: &FlatJets<S>, mut visit: impl FnMut(S)) {
        for row in dynamic_rows(&self.problem.vehicle, jets) {
            visit(row);
        }
        let position = [
            jets.position[0][0],
            jets.position[1][0],
            jets.position[2][0],
        ];
        for collider in &self.colliders {
            visit(clearance_row(
                collider,
                &position,
                self.problem.vehicle_radius_m,
            ));
        }
    }

    /// `Σ m·row` over the weighted rows, with its gradient with respect to the jet entries
    /// `reads` (the others held constant; their entries of the result are zero), at `inputs`.
    /// Duals only as wide as the entries read: each entry of a dual number is computed from
    /// its own entries alone, so those read come out to the bit as from full-width ones.
    #[inline(always)]
    fn weighted_gradient<const N: usize>(
        &self,
        inputs: &[f64; JET_INPUTS],
        reads: &[usize; N],
        dynamic: DynamicRows,
        weights: &[(usize, f64)],
    ) -> [f64; JET_INPUTS] {
        let jets =
            jets_from_inputs::<Dual<N>>(inputs, |k, v| match reads.iter().position(|&r| r == k) {
                Some(slot) => Dual::variable(v, slot),
                None => Dual::cst(v),
            });
        let vehicle = &self.problem.vehicle;
        let all = (dynamic == DynamicRows::All).then(|| dynamic_rows(vehicle, &jets));
        let attitude = (dynamic == DynamicRows::Attitude).then(|| attitude_rows(vehicle, &jets));
        let position = [
            jets.position[0][0],
            jets.position[1][0],
            jets.position[2][0],
        ];
        let mut g = [0.0; JET_INPUTS];
        for &(local, m) in weights {
            let row = if let Some(o) = local.checked_sub(DYNAMIC_ROWS) {
                clearance_row(&self.colliders[o], &position, self.problem.vehicle_radius_m)
            } else if let Some(rows) = &all {
                rows[local]
            } else if let Some(rows) = attitude.as_ref().filter(|_| local >= ATTITUDE_ROW) {
                rows[local - ATTITUDE_ROW]
            } else {
                continue;
            };
            for (&k, dk) in reads.iter().zip(&row.d) {
                g[k] += m * dk;
            }
        }
        g
    }

    /// Gradient and Hessian of `Σ m·row` (weights `(row within the sample, m)`) with respect to
    /// the jet entries the rows read ([`JET_INPUTS`]), at `jets`: exact gradients by dual
    /// numbers, the Hessian by forward differences of them.
    #[inline(always)]
    fn jet_space_hessian(
        &self,
        jets: &[f64; JET_INPUTS],
        weights: &[(usize, f64)],
    ) -> ([f64; JET_INPUTS], [[f64; JET_INPUTS]; JET_INPUTS]) {
        // Only the weighted rows are evaluated: a sample near one obstacle of a hundred needs
        // one distance query, not a hundred. Each kind of row reads only some entries (the
        // dynamic rows no position, the attitude rows only acceleration and yaw, the clearance
        // rows only position), and only those are differenced: the other columns are zero.
        let dynamic = if weights.iter().any(|&(local, _)| local < ATTITUDE_ROW) {
            DynamicRows::All
        } else if weights.iter().any(|&(local, _)| local < DYNAMIC_ROWS) {
            DynamicRows::Attitude
        } else {
            DynamicRows::None
        };
        let clearance = weights.iter().any(|&(local, _)| local >= DYNAMIC_ROWS);
        match (dynamic, clearance) {
            (DynamicRows::Attitude, false) => differenced(jets, &ATTITUDE_INPUTS, |q| {
                self.weighted_gradient(q, &ATTITUDE_INPUTS, dynamic, weights)
            }),
            (DynamicRows::All, false) => differenced(jets, &DYNAMIC_INPUTS, |q| {
                self.weighted_gradient(q, &DYNAMIC_INPUTS, dynamic, weights)
            }),
            (DynamicRows::None, _) => differenced(jets, &POSITION_INPUTS, |q| {
                self.weighted_gradient(q, &POSITION_INPUTS, dynamic, weights)
            }),
            _ => differenced(jets, &ALL_INPUTS, |q| {
                self.weighted_gradient(q, &ALL_INPUTS, dynamic, weights)
            }),
        }
    }

    /// Rows of one sample, appended to `rows` (gradients in scaled variables).
    #[inline(always)]
    fn sample_rows(&self, segment: &Segment, s: f64, rows: &mut Rows) {
        let scale = &self.layout.scale;
        let (slot_var, jets) = self.sample_jets(segment, s);
        // The slots that are variables, with their scales, once for the sample's rows.
        let mut slots = [(0, 0, 0.0); SLOTS];
        let mut count = 0;
        for (k, v) in slot_var.iter().enumerate() {
            if let Some(v) = *v {
                slots[count] = (k, v, scale[v]);
                count += 1;
            }
        }
        let slots = &slots[..count];
        // One block per sample: its rows read the same slots.
        rows.start_block(slots.iter().map(|&(_, v, _)| v));
        self.visit_jet_rows(&jets, |g: D| {
            rows.push_dense(
                g.v + self.margin,
                slots.iter().map(|&(k, _, scale)| g.d[k] * scale),
            );
        });
    }

    /// Rows per sample.
    pub(crate) fn rows_per_sample(&self) -> usize {
        DYNAMIC_ROWS + self.colliders.len()
    }

    /// Sets scaled variable `v` of `segment` to `value`.
    #[inline(always)]
    fn set_variable(&self, segment: &mut Segment, v: usize, value: f64) {
        let l = &self.layout;
        let physical = value * l.scale[v];
        if v == l.duration_var {
            segment.duration_s = physical;
            return;
        }
        if let Some(k) = l.motion_var.iter().position(|m| *m == Some(v)) {
            segment.motion.free_mut()[k - MOTION_PINNED] = physical;
            return;
        }
        for (i, vars) in l.path_var.iter().enumerate() {
            if let Some(c) = vars.iter().position(|m| *m == Some(v)) {
                segment.path.control_mut()[i][c] = physical;
                return;
            }
        }
    }
}

impl SegmentNlp<'_> {
    /// [`Nlp::rows`] compiled for AVX2: the dual numbers' 32-wide loops run four lanes wide.
    /// Rust never fuses a multiply and an add on its own, so the results are the same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn rows_avx2(&self, x: &[f64]) -> Rows {
        self.rows_portable(x)
    }

    /// The rows; everything on the way to them is inlined, so that [`Self::rows_avx2`]
    /// compiles all of it for AVX2.
    #[inline(always)]
    fn rows_portable(&self, x: &[f64]) -> Rows {
        let segment = self.unpack(x);
        let per_sample = self.rows_per_sample();
        let mut rows = Rows::with_block_capacity(self.grid.len(), per_sample, SLOTS);
        for &s in &self.grid {
            self.sample_rows(&segment, s, &mut rows);
        }
        rows
    }

    /// [`Nlp::row_gradients`] compiled for AVX2 (see [`Self::rows_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn row_gradients_avx2(
        &self,
        x: &[f64],
        rows: &[usize],
    ) -> Vec<Option<Vec<(usize, f64)>>> {
        self.row_gradients_portable(x, rows)
    }

    /// The listed rows' gradients from their samples' rows alone: each sample's rows are
    /// formed on their own, so they come out as [`Self::rows_portable`] gives them, to the bit.
    #[inline(always)]
    fn row_gradients_portable(&self, x: &[f64], rows: &[usize]) -> Vec<Option<Vec<(usize, f64)>>> {
        let segment = self.unpack(x);
        let per_sample = self.rows_per_sample();
        let mut samples: Vec<usize> = rows
            .iter()
            .map(|&i| i / per_sample)
            .filter(|&k| k < self.grid.len())
            .collect();
        samples.sort_unstable();
        samples.dedup();
        let mut sampled = Rows::with_block_capacity(samples.len(), per_sample, SLOTS);
        for &k in &samples {
            self.sample_rows(&segment, self.grid[k], &mut sampled);
        }
        rows.iter()
            .map(|&i| {
                let at = samples.binary_search(&(i / per_sample)).ok()?;
                Some(
                    sampled
                        .gradient(at * per_sample + i % per_sample)
                        .iter()
                        .collect(),
                )
            })
            .collect()
    }

    /// [`Nlp::lagrangian_hessian`] compiled for AVX2 (see [`Self::rows_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn lagrangian_hessian_avx2(
        &self,
        x: &[f64],
        multipliers: &[(usize, f64)],
    ) -> Option<Vec<f64>> {
        self.lagrangian_hessian_portable(x, multipliers)
    }

    /// The Lagrangian Hessian (see [`Nlp::lagrangian_hessian`]), inlined for the AVX2 build.
    #[inline(always)]
    fn lagrangian_hessian_portable(
        &self,
        x: &[f64],
        multipliers: &[(usize, f64)],
    ) -> Option<Vec<f64>> {
        let n = self.dimension();
        let per_sample = self.rows_per_sample();
        let scale = &self.layout.scale;
        let segment = self.unpack(x);
        // Multipliers grouped by sample.
        let mut by_sample: Vec<(usize, Vec<(usize, f64)>)> = Vec::new();
        for &(row, m) in multipliers {
            let (sample, local) = (row / per_sample, row % per_sample);
            match by_sample.last_mut() {
                Some((s, list)) if *s == sample => list.push((local, m)),
                _ => by_sample.push((sample, vec![(local, m)])),
            }
        }
        let mut hessian = vec![0.0; n * n];
        let step = 1e-6;
        let mut perturbed = segment.clone();
        // Buffers shared by every sample's block: each entry the block reads is assigned
        // first, so none needs zeroing or allocating per sample (0.3 % of example1-fine's
        // instructions).
        let mut local = [0.0; SLOTS * SLOTS];
        let mut jacobian: Vec<[f64; JET_INPUTS]> = Vec::with_capacity(SLOTS);
        let mut weighted: Vec<[f64; JET_INPUTS]> = Vec::with_capacity(SLOTS);
        for (sample, weights) in by_sample {
            let s = *self.grid.get(sample)?;
            let (slot_var, jets) = self.sample_jets(&segment, s);
            let inputs = jet_inputs(&jets);
            let values = inputs.map(|d| d.v);
            let (weight, jet_hessian) = self.jet_space_hessian(&values, &weights);
            // Gradient of φ = Σ_k (∂L/∂q_k) q_k over the slots.
            let phi_gradient = |inputs: &[&D; JET_INPUTS]| -> [f64; SLOTS] {
                let mut g = [0.0; SLOTS];
                for (w, q) in weight.iter().zip(inputs) {
                    for (gk, dk) in g.iter_mut().zip(&q.d) {
                        *gk += w * dk;
                    }
                }
                g
            };
            let g0 = phi_gradient(&inputs);
            let active: Vec<(usize, usize)> = slot_var
                .iter()
                .enumerate()
                .filter_map(|(k, v)| v.map(|v| (k, v)))
                .collect();
            let dim = active.len();
            // Jᵀ (∇²_q L) J, in physical slot units.
            jacobian.clear();
            jacobian.extend(active.iter().map(|&(k, _)| inputs.map(|q| q.d[k])));
            weighted.clear();
            weighted.extend(jacobian.iter().map(|j| -> [f64; JET_INPUTS] {
                std::array::from_fn(|b| (0..JET_INPUTS).map(|a| j[a] * jet_hessian[a][b]).sum())
            }));
            for r in 0..dim {
                for c in 0..dim {
                    local[r * dim + c] = (0..JET_INPUTS)
                        .map(|a| weighted[r][a] * jacobian[c][a])
                        .sum();
                }
            }
            // Σ_k (∂L/∂q_k) ∇²q_k: columns of the motion and duration slots, mirrored into
            // their rows; the path-path block is zero.
            for (col, &(k, v)) in active.iter().enumerate() {
                if k < MOTION_SLOT {
                    continue;
                }
                // Perturbed in place and restored: a clone per column cost more than the sample.
                self.set_variable(&mut perturbed, v, x[v] + step);
                let (vars2, jets2) = self.sample_jets(&perturbed, s);
                self.set_variable(&mut perturbed, v, x[v]);
                if vars2 != slot_var {
                    continue; // crossed a knot span; leave this column out
                }
                let g1 = phi_gradient(&jet_inputs(&jets2));
                for (row, &(kr, _)) in active.iter().enumerate() {
                    // In physical units of the row's slot per scaled unit of the column's.
                    let entry = (g1[kr] - g0[kr]) / step / scale[v];
                    if kr < MOTION_SLOT {
                        local[row * dim + col] += entry;
                        local[col * dim + row] += entry;
                    } else {
                        local[row * dim + col] += 0.5 * entry;
                        local[col * dim + row] += 0.5 * entry;
                    }
                }
            }
            for (r, &(_, vr)) in active.iter().enumerate() {
                for (c, &(_, vc)) in active.iter().enumerate() {
                    hessian[vr * n + vc] += local[r * dim + c] * scale[vr] * scale[vc];
                }
            }
        }
        // Symmetric by construction; the SQP makes it positive semi-definite.
        Some(hessian)
    }
}

impl Nlp for SegmentNlp<'_> {
    fn dimension(&self) -> usize {
        self.layout.scale.len()
    }
    fn objective(&self) -> &[f64] {
        &self.objective
    }
    fn bounds(&self) -> (&[f64], &[f64]) {
        (&self.lo, &self.hi)
    }
    fn linear_rows(&self) -> &[(Vec<(usize, f64)>, f64)] {
        &self.linear
    }
    /// Per active sample, the chain rule through the flat outputs' jets q: with
    /// L = Σ m·row(q(x)), ∇²L = Jᵀ (∇²_q L) J + Σ_k (∂L/∂q_k) ∇²q_k, J = ∂q/∂x. The jets are
    /// linear in the path's control points for a fixed motion and duration, so the second term
    /// has no path-path block and needs differences in the motion and duration slots only (7 of
    /// 31); the first needs the rows' Hessian in 15 jet entries. Both come from forward
    /// differences of exact (dual-number) gradients.
    fn lagrangian_hessian(&self, x: &[f64], multipliers: &[(usize, f64)]) -> Option<Vec<f64>> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.lagrangian_hessian_avx2(x, multipliers) };
        }
        self.lagrangian_hessian_portable(x, multipliers)
    }

    fn rows(&self, x: &[f64]) -> Rows {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.rows_avx2(x) };
        }
        self.rows_portable(x)
    }

    fn row_gradients(&self, x: &[f64], rows: &[usize]) -> Vec<Option<Vec<(usize, f64)>>> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            return unsafe { self.row_gradients_avx2(x, rows) };
        }
        self.row_gradients_portable(x, rows)
    }

    fn row_values(&self, x: &[f64]) -> Vec<f64> {
        let segment = self.unpack(x);
        let mut values = Vec::with_capacity(self.grid.len() * self.rows_per_sample());
        for &s in &self.grid {
            let motion = segment.motion.derivatives(s);
            let path = segment.path.derivatives(motion[0]);
            let jets = compose(&path, &motion, segment.duration_s);
            self.visit_jet_rows(&jets, |v: f64| values.push(v + self.margin));
        }
        values
    }
}

/// Values of every row of one sample (f64, no derivatives), for verification and line searches.
pub fn sample_limit_values(
    vehicle: &Vehicle,
    colliders: &[Collider],
    radius_m: f64,
    segment: &Segment,
    s: f64,
) -> ([f64; DYNAMIC_ROWS], Vec<f64>, [f64; 3]) {
    let motion = segment.motion.derivatives(s);
    let path = segment.path.derivatives(motion[0]);
    let jets = compose(&path, &motion, segment.duration_s);
    let dynamic = dynamic_rows(vehicle, &jets);
    let position = [
        jets.position[0][0],
        jets.position[1][0],
        jets.position[2][0],
    ];
    let clearance = colliders
        .iter()
        .map(|c| clearance_row::<f64>(c, &position, radius_m))
        .collect();
    (dynamic, clearance, position)
}

/// The uniform grid of `n` normalised times in `[0, 1]`, both ends included.
pub fn uniform_grid(n: usize) -> Vec<f64> {
    let n = n.max(2);
    (0..n).map(|j| j as f64 / (n - 1) as f64).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::trajectory::{Motion, Path};

    fn problem_with_obstacle() -> Problem {
        let path = Path::straight([1.0, 1.0, 0.5, 0.0], [12.0, 6.0, 9.0, 0.0], 9).unwrap();
        Problem {
            vehicle: Vehicle::default(),
            workspace: Workspace {
                min: [0.0; 3],
                max: [14.0; 3],
            },
            obstacles: vec![Obstacle::Sphere {
                center: [6.0, 3.0, 4.0],
                radius: 1.0,
            }],
            vehicle_radius_m: 0.3,
            fixed_altitude_m: None,
            segments: vec![SegmentSpec {
                path,
                pinned: vec![false; 9],
                imposed: false,
                yaw_free: true,
                motion_free: 4,
                motion_knot_grading: 0.0,
            }],
            samples: 15,
        }
    }

    /// A start off the straight line in every output, with an uneven motion profile.
    fn curved_start(spec: &SegmentSpec) -> Segment {
        let mut path = spec.path.clone();
        for (i, p) in path.control_mut().iter_mut().enumerate() {
            p[0] += 0.3 * (i as f64).sin();
            p[1] -= 0.2 * (i as f64 * 1.3).cos();
            p[2] += 0.4 * (i as f64 * 0.9).cos();
            p[3] = 0.05 * (i as f64 * 0.7).sin();
        }
        Segment {
            path,
            motion: Motion::new(&[0.1, 0.35, 0.6, 0.85]),
            duration_s: 7.0,
        }
    }

    /// A rejected step's curvature pair reads the multiplied rows' gradients alone; they must be
    /// the gradients of all rows, to the bit, or the iterates would depend on which rows hold
    /// multipliers.
    #[test]
    fn listed_row_gradients_are_the_rows_gradients_to_the_bit() {
        let problem = problem_with_obstacle();
        let spec = &problem.segments[0];
        let start = curved_start(spec);
        let nlp = SegmentNlp::new(&problem, spec, &start, uniform_grid(15)).with_margin(0.01);
        let x = nlp.pack(&start);
        let all = nlp.rows(&x);
        let per_sample = nlp.rows_per_sample();
        let count = all.values.len();
        // Out of order, two rows of one sample, the last row and one past the end.
        let listed = [3 * per_sample + 2, 0, count - 1, 3 * per_sample, count];
        let gradients = nlp.row_gradients(&x, &listed);
        assert_eq!(gradients.len(), listed.len());
        let bits =
            |g: &[(usize, f64)]| g.iter().map(|&(j, v)| (j, v.to_bits())).collect::<Vec<_>>();
        for (&i, gradient) in listed.iter().zip(&gradients) {
            if i >= count {
                assert!(gradient.is_none(), "row {i} is past the rows");
                continue;
            }
            let expected: Vec<(usize, f64)> = all.gradient(i).iter().collect();
            assert!(!expected.is_empty());
            let got = gradient.as_ref().expect("a row within the rows");
            assert_eq!(bits(got), bits(&expected), "row {i}");
        }
        assert_eq!(
            nlp.row_gradients_portable(&x, &listed),
            gradients,
            "the AVX2 build differs"
        );
    }

    /// The AVX2 builds of the rows and the Lagrangian Hessian give the portable builds' bits.
    #[test]
    fn the_vector_build_gives_the_same_bits() {
        // `rows` and `lagrangian_hessian` run their AVX2 builds where the CPU has AVX2.
        let problem = problem_with_obstacle();
        let spec = &problem.segments[0];
        let start = curved_start(spec);
        let nlp = SegmentNlp::new(&problem, spec, &start, uniform_grid(15));
        let x = nlp.pack(&start);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let (a, b) = (nlp.rows(&x), nlp.rows_portable(&x));
        assert_eq!(bits(&a.values), bits(&b.values));
        let entries = |r: &Rows| {
            (0..r.values.len())
                .flat_map(|i| r.gradient(i).iter().map(move |(j, g)| (i, j, g.to_bits())))
                .collect::<Vec<_>>()
        };
        assert_eq!(entries(&a), entries(&b));
        let multipliers: Vec<(usize, f64)> =
            (0..a.values.len()).step_by(5).map(|i| (i, 0.3)).collect();
        let (ha, hb) = (
            nlp.lagrangian_hessian(&x, &multipliers).unwrap(),
            nlp.lagrangian_hessian_portable(&x, &multipliers).unwrap(),
        );
        assert_eq!(bits(&ha), bits(&hb));
    }

    /// The values-only rows the SQP judges trial points by are the rows' values, margin included.
    #[test]
    fn row_values_are_the_rows_values() {
        let problem = problem_with_obstacle();
        let spec = &problem.segments[0];
        let start = curved_start(spec);
        let nlp = SegmentNlp::new(&problem, spec, &start, uniform_grid(15)).with_margin(0.01);
        let x = nlp.pack(&start);
        let rows = nlp.rows(&x);
        let values = nlp.row_values(&x);
        assert_eq!(values.len(), rows.values.len());
        for (i, (a, b)) in values.iter().zip(&rows.values).enumerate() {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "row {i}: {a} vs {b}"
            );
        }
    }

    /// Every Jacobian entry (path, motion, duration) against central finite differences.
    #[test]
    fn jacobian_matches_finite_differences() {
        let problem = problem_with_obstacle();
        let spec = &problem.segments[0];
        let start = curved_start(spec);
        let nlp = SegmentNlp::new(&problem, spec, &start, uniform_grid(15));
        let x = nlp.pack(&start);
        let rows = nlp.rows(&x);
        let n = nlp.dimension();
        let m = rows.values.len();
        let h = 1e-6;
        let mut worst = 0.0_f64;
        for v in 0..n {
            let mut xp = x.clone();
            let mut xm = x.clone();
            xp[v] += h;
            xm[v] -= h;
            let (rp, rm) = (nlp.rows(&xp), nlp.rows(&xm));
            for i in 0..m {
                let fd = (rp.values[i] - rm.values[i]) / (2.0 * h);
                let exact: f64 = rows
                    .gradient(i)
                    .iter()
                    .filter(|&(j, _)| j == v)
                    .map(|(_, g)| g)
                    .sum();
                let err = (fd - exact).abs() / (1.0 + exact.abs());
                worst = worst.max(err);
                assert!(
                    err < 1e-5,
                    "row {i} ({:?}) var {v}: fd {fd} exact {exact}",
                    nlp.row_kind(i)
                );
            }
        }
        assert!(worst > 0.0);
    }

    /// The Lagrangian Hessian (built through the jets) against central differences of the exact
    /// gradients of `rows`, every variable pair, on samples with dynamic and clearance rows.
    /// The jet-space Hessian over the entries each kind of row reads (attitude rows alone,
    /// rotor rows, clearance rows, mixtures), with duals only that wide, gives the bits of the
    /// full-width evaluation differenced over every entry.
    #[test]
    fn narrow_jet_hessians_match_the_full_width_one_to_the_bit() {
        let problem = problem_with_obstacle();
        let spec = &problem.segments[0];
        let start = curved_start(spec);
        let nlp = SegmentNlp::new(&problem, spec, &start, uniform_grid(15));
        // Every column differenced, the gradient by full-width duals with the whole rotor
        // state.
        let full = |values: &[f64; JET_INPUTS], weights: &[(usize, f64)]| {
            differenced(values, &ALL_INPUTS, |q| {
                nlp.weighted_gradient(q, &ALL_INPUTS, DynamicRows::All, weights)
            })
        };
        let sphere = DYNAMIC_ROWS;
        let row_sets: [&[usize]; 6] = [
            &[8, 11],
            &[9],
            &[0, 5, 10],
            &[sphere],
            &[2, sphere],
            &[8, sphere],
        ];
        for sample in [2, 7, 12] {
            let (_, jets) = nlp.sample_jets(&start, nlp.grid[sample]);
            let values = jet_inputs(&jets).map(|d| d.v);
            for locals in row_sets {
                let weights: Vec<(usize, f64)> =
                    locals.iter().map(|&l| (l, 0.3 + 0.1 * l as f64)).collect();
                let (g, h) = nlp.jet_space_hessian(&values, &weights);
                let (g_full, h_full) = full(&values, &weights);
                assert!(
                    h.iter().flatten().any(|v| v.abs() > 1e-9),
                    "rows {locals:?} at sample {sample}: a Hessian worth comparing"
                );
                for a in 0..JET_INPUTS {
                    assert_eq!(
                        g[a].to_bits(),
                        g_full[a].to_bits(),
                        "gradient {a} of {locals:?}"
                    );
                    for b in 0..JET_INPUTS {
                        assert_eq!(
                            h[a][b].to_bits(),
                            h_full[a][b].to_bits(),
                            "entry ({a}, {b}) of rows {locals:?} at sample {sample}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn lagrangian_hessian_matches_finite_differences() {
        let problem = problem_with_obstacle();
        let spec = &problem.segments[0];
        let start = curved_start(spec);
        let nlp = SegmentNlp::new(&problem, spec, &start, uniform_grid(15));
        let x = nlp.pack(&start);
        let n = nlp.dimension();
        let per_sample = nlp.rows_per_sample();
        let multipliers: Vec<(usize, f64)> = [3, 7, 11]
            .iter()
            .flat_map(|&sample| {
                (0..per_sample)
                    .map(move |local| (sample * per_sample + local, 0.2 + 0.1 * local as f64))
            })
            .collect();
        let lagrangian_gradient = |x: &[f64]| {
            let rows = nlp.rows(x);
            let mut g = vec![0.0; n];
            for &(i, m) in &multipliers {
                for (j, d) in rows.gradient(i).iter() {
                    g[j] += m * d;
                }
            }
            g
        };
        let hessian = nlp.lagrangian_hessian(&x, &multipliers).unwrap();
        let h = 1e-5;
        let mut reference = vec![0.0; n * n];
        for v in 0..n {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[v] += h;
            xm[v] -= h;
            let (gp, gm) = (lagrangian_gradient(&xp), lagrangian_gradient(&xm));
            for r in 0..n {
                reference[r * n + v] = (gp[r] - gm[r]) / (2.0 * h);
            }
        }
        let largest = reference.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(largest > 1e-3, "a Hessian worth checking: {largest}");
        for r in 0..n {
            for c in 0..n {
                let (exact, fd) = (
                    hessian[r * n + c],
                    0.5 * (reference[r * n + c] + reference[c * n + r]),
                );
                assert!(
                    (exact - fd).abs() < 1e-4 * largest,
                    "entry ({r}, {c}): {exact} against {fd} (largest {largest})"
                );
            }
        }
    }

    #[test]
    fn pack_unpack_round_trip() {
        let problem = problem_with_obstacle();
        let spec = &problem.segments[0];
        let start = Segment {
            path: spec.path.clone(),
            motion: Motion::uniform(4),
            duration_s: 9.0,
        };
        let nlp = SegmentNlp::new(&problem, spec, &start, uniform_grid(5));
        let back = nlp.unpack(&nlp.pack(&start));
        for (a, b) in back.path.control().iter().zip(start.path.control()) {
            assert!((0..4).all(|c| (a[c] - b[c]).abs() < 1e-12));
        }
        for (a, b) in back.motion.control().iter().zip(start.motion.control()) {
            assert!((a - b).abs() < 1e-12);
        }
        assert!((back.duration_s - start.duration_s).abs() < 1e-12);
        // 7 free path points × 4 outputs + 4 motion points + T.
        assert_eq!(nlp.dimension(), 7 * 4 + 4 + 1);
    }
}
