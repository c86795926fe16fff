//! Nonlinear inequality rows `g(x) ≤ 0` with sparse gradients, stored in blocks of rows that
//! share their columns.
//!
//! The rows of one time sample all read the same control points, motion coefficients and
//! duration (local support: 31 variables of a few hundred), so a block keeps their columns
//! once and each row's coefficients densely over them. Against `(column, value)` pairs row
//! after row this halves the memory the SQP streams through on every pass over the rows (the
//! trust-region reach, constraint generation, second-order corrections: several passes per
//! subproblem over up to 150 000 entries), and a row's product with a vector reads two
//! contiguous arrays. Products sum in column order, entry after entry, so they give the same
//! bits as a plain sparse dot product over the nonzero entries.

/// One row's gradient: its coefficients over its block's columns (zeros may be among them).
#[derive(Debug, Clone, Copy)]
pub struct RowGradient<'a> {
    columns: &'a [u32],
    coefficients: &'a [f64],
}

impl<'a> RowGradient<'a> {
    /// `(variable, ∂g/∂x)` pairs in column order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + 'a {
        self.columns
            .iter()
            .zip(self.coefficients)
            .map(|(&j, &v)| (j as usize, v))
    }

    /// `Σ_j ∂g/∂x_j · d_j` over the columns below `d.len()`, in column order.
    #[inline]
    pub fn dot(&self, d: &[f64]) -> f64 {
        let mut sum = 0.0;
        for (&j, &v) in self.columns.iter().zip(self.coefficients) {
            if let Some(dj) = d.get(j as usize) {
                sum += v * dj;
            }
        }
        sum
    }
}

/// A block of rows over the same columns.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Block {
    /// Start of its columns in [`Rows::columns`], and their count.
    columns: u32,
    width: u32,
    /// Its first row.
    first_row: u32,
    /// Start of its first row's coefficients in [`Rows::coefficients`].
    offset: usize,
}

/// Nonlinear inequality rows `g(x) ≤ 0` with sparse gradients (see the module's notes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rows {
    /// Row values.
    pub values: Vec<f64>,
    /// Block of each row.
    row_block: Vec<u32>,
    blocks: Vec<Block>,
    columns: Vec<u32>,
    /// Row after row, each over its block's columns.
    coefficients: Vec<f64>,
}

impl Rows {
    /// Empty rows with room reserved for `rows` rows and `entries` gradient entries.
    pub fn with_capacity(rows: usize, entries: usize) -> Self {
        Self {
            values: Vec::with_capacity(rows),
            row_block: Vec::with_capacity(rows),
            blocks: Vec::new(),
            columns: Vec::new(),
            coefficients: Vec::with_capacity(entries),
        }
    }

    /// Empty rows with room for `blocks` blocks of `rows_per_block` rows over at most `width`
    /// columns each: filling them then never moves what is already there (at Nm 28 the
    /// coefficients of a few hundred samples are a megabyte or more, copied at each doubling).
    pub fn with_block_capacity(blocks: usize, rows_per_block: usize, width: usize) -> Self {
        let rows = blocks * rows_per_block;
        Self {
            values: Vec::with_capacity(rows),
            row_block: Vec::with_capacity(rows),
            blocks: Vec::with_capacity(blocks),
            columns: Vec::with_capacity(blocks * width),
            coefficients: Vec::with_capacity(rows * width),
        }
    }

    /// Starts a block of rows over `columns` (variable indices); push its rows with
    /// [`Self::push_dense`].
    pub fn start_block(&mut self, columns: impl IntoIterator<Item = usize>) {
        let start = self.columns.len();
        self.columns.extend(columns.into_iter().map(index_u32));
        self.blocks.push(Block {
            columns: index_u32(start),
            width: index_u32(self.columns.len() - start),
            first_row: index_u32(self.values.len()),
            offset: self.coefficients.len(),
        });
    }

    /// Appends a row to the current block: its value and its coefficients, one per column of
    /// the block, in the block's order.
    ///
    /// # Panics
    /// Where no block was started, or the coefficients do not match the block's width: both
    /// are errors of the program, not of its input.
    pub fn push_dense(&mut self, value: f64, coefficients: impl IntoIterator<Item = f64>) {
        let block = self
            .blocks
            .len()
            .checked_sub(1)
            .expect("a block was started");
        let before = self.coefficients.len();
        self.coefficients.extend(coefficients);
        assert_eq!(
            self.coefficients.len() - before,
            self.blocks[block].width as usize,
            "one coefficient per column of the block"
        );
        self.values.push(value);
        self.row_block.push(index_u32(block));
    }

    /// Appends a row with its own sparse gradient, `(variable, ∂g/∂x)` pairs.
    pub fn push(&mut self, value: f64, gradient: impl IntoIterator<Item = (usize, f64)>) {
        let (columns, coefficients): (Vec<usize>, Vec<f64>) = gradient.into_iter().unzip();
        self.start_block(columns);
        self.push_dense(value, coefficients);
    }

    /// Gradient of row `i`.
    #[inline]
    pub fn gradient(&self, i: usize) -> RowGradient<'_> {
        let block = self.blocks[self.row_block[i] as usize];
        let (start, width) = (block.columns as usize, block.width as usize);
        let offset = self.coefficient_offset(i, block);
        RowGradient {
            columns: &self.columns[start..start + width],
            coefficients: &self.coefficients[offset..offset + width],
        }
    }

    /// `G d` for every row, into `out` (of one entry per row): each block's entries of `d`
    /// gathered once, then every row's coefficients run through in column order.
    pub fn products(&self, d: &[f64], out: &mut [f64]) {
        let mut gathered: Vec<f64> = Vec::new();
        for (b, block) in self.blocks.iter().enumerate() {
            let first = block.first_row as usize;
            let end = self
                .blocks
                .get(b + 1)
                .map_or(self.values.len(), |next| next.first_row as usize);
            let (start, width) = (block.columns as usize, block.width as usize);
            let columns = &self.columns[start..start + width];
            if columns.iter().any(|&j| (j as usize) >= d.len()) {
                // A column past d's length adds nothing (see `RowGradient::dot`).
                for (i, slot) in out.iter_mut().enumerate().take(end).skip(first) {
                    *slot = self.gradient(i).dot(d);
                }
                continue;
            }
            gathered.clear();
            gathered.extend(columns.iter().map(|&j| d[j as usize]));
            for (i, slot) in out.iter_mut().enumerate().take(end).skip(first) {
                let offset = self.coefficient_offset(i, *block);
                let mut sum = 0.0;
                for (v, dj) in self.coefficients[offset..offset + width]
                    .iter()
                    .zip(&gathered)
                {
                    sum += v * dj;
                }
                *slot = sum;
            }
        }
    }

    /// Largest row value and its index (`None` when there are no rows).
    pub fn max(&self) -> Option<(usize, f64)> {
        self.values
            .iter()
            .copied()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Total number of stored gradient entries.
    pub fn entry_count(&self) -> usize {
        self.coefficients.len()
    }

    /// Where row `i` (of `block`) has its coefficients: a block's rows follow one another.
    #[inline]
    fn coefficient_offset(&self, i: usize, block: Block) -> usize {
        block.offset + (i - block.first_row as usize) * block.width as usize
    }
}

/// A column or count as the `u32` the blocks store (a problem with four billion variables does
/// not fit in memory anyway).
fn index_u32(v: usize) -> u32 {
    u32::try_from(v).expect("fewer than 2^32 rows, columns and entries")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two sample-like blocks and two rows of their own, one reaching past `d`.
    fn mixed_rows() -> Rows {
        let mut rows = Rows::with_capacity(6, 16);
        rows.start_block([0, 2, 3]);
        rows.push_dense(-0.5, [1.0, 0.0, -2.0]);
        rows.push_dense(0.25, [0.5, 3.0, 1.5]);
        rows.push(1.0, [(1, 4.0), (3, -1.0)]);
        rows.start_block([1, 4]);
        rows.push_dense(-2.0, [2.0, -0.5]);
        rows.push_dense(0.0, [0.0, 1.0]);
        rows.push(-1.0, [(0, 1.0), (7, 9.0)]);
        rows
    }

    #[test]
    fn gradients_come_back_as_pushed() {
        let rows = mixed_rows();
        let gradient = |i: usize| rows.gradient(i).iter().collect::<Vec<_>>();
        assert_eq!(gradient(0), [(0, 1.0), (2, 0.0), (3, -2.0)]);
        assert_eq!(gradient(1), [(0, 0.5), (2, 3.0), (3, 1.5)]);
        assert_eq!(gradient(2), [(1, 4.0), (3, -1.0)]);
        assert_eq!(gradient(3), [(1, 2.0), (4, -0.5)]);
        assert_eq!(gradient(4), [(1, 0.0), (4, 1.0)]);
        assert_eq!(gradient(5), [(0, 1.0), (7, 9.0)]);
        assert_eq!(rows.values, [-0.5, 0.25, 1.0, -2.0, 0.0, -1.0]);
        assert_eq!(rows.entry_count(), 14);
        assert_eq!(rows.max(), Some((2, 1.0)));
    }

    #[test]
    fn products_match_a_sparse_dot_product_bit_for_bit() {
        let rows = mixed_rows();
        let d = [0.1, -0.7, 1.3, 1e-3, 2.5];
        let mut all = vec![f64::NAN; rows.values.len()];
        rows.products(&d, &mut all);
        for (i, &product) in all.iter().enumerate() {
            // The plain sparse product: nonzero entries inside d, in column order.
            let reference: f64 = rows
                .gradient(i)
                .iter()
                .filter(|&(j, v)| j < d.len() && v != 0.0)
                .map(|(j, v)| v * d[j])
                .sum();
            assert_eq!(product.to_bits(), reference.to_bits(), "row {i}");
            assert_eq!(rows.gradient(i).dot(&d).to_bits(), reference.to_bits());
        }
        // Column 7 lies past d: it adds nothing.
        assert_eq!(all[5], 0.1);
    }
}
