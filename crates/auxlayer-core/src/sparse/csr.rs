//! [`Csr`], the matrix type: construction, access and the products, which hand the large
//! ones to the sliced copy.

use std::sync::OnceLock;

use super::locality::locality_order;
use super::rows::Rows;
use super::sliced::{PairOut, Sliced, SLICED_MIN};

/// Size up to which a fully unrolled product is used.
pub const SMALL: usize = 8;

/// A square sparse matrix in compressed sparse rows.
#[derive(Debug, Clone)]
pub struct Csr {
    pub(super) n: usize,
    pub(super) row_start: Vec<usize>,
    pub(super) col: Vec<u32>,
    pub(super) val: Vec<f64>,
    /// Column-major entries, for `n <= SMALL` (see [`Csr::mul_add_sized`]).
    pub(super) small: Option<Vec<f64>>,
    /// The diagonal, when every other entry is zero.
    pub(super) diagonal: Option<Vec<f64>>,
    /// The sliced copy for products, for `n >= SLICED_MIN` (built on first use).
    pub(super) sliced: OnceLock<Sliced>,
    /// The sliced copy for pair products in an order of locality, when that helps
    /// (decided on first use; `None`: pair products use `sliced`).
    pub(super) paired: OnceLock<Option<Sliced>>,
}

impl PartialEq for Csr {
    /// The same matrix (the caches are not compared).
    fn eq(&self, other: &Self) -> bool {
        self.n == other.n
            && self.row_start == other.row_start
            && self.col == other.col
            && self.val == other.val
    }
}

impl Csr {
    /// An `n x n` matrix from `(row, column, value)` triplets (0-based; duplicates are
    /// summed; exact zeros are dropped).
    ///
    /// # Panics
    /// If a row or column is not below `n` (the products read the vectors without
    /// bounds checks, relying on this), or `n` exceeds `u32::MAX`.
    pub fn from_triplets(n: usize, triplets: &[(usize, usize, f64)]) -> Self {
        assert!(u32::try_from(n).is_ok(), "at most u32::MAX rows");
        assert!(
            triplets.iter().all(|&(i, j, _)| i < n && j < n),
            "every triplet lies within the {n} x {n} matrix"
        );
        let mut t: Vec<(usize, usize, f64)> = triplets.to_vec();
        t.sort_by_key(|e| (e.0, e.1));
        let mut rows: Vec<(usize, usize, f64)> = Vec::with_capacity(t.len());
        for (i, j, v) in t {
            match rows.last_mut() {
                Some(last) if last.0 == i && last.1 == j => last.2 += v,
                _ => rows.push((i, j, v)),
            }
        }
        rows.retain(|e| e.2 != 0.0);
        let mut row_start = vec![0usize; n + 1];
        for &(i, _, _) in &rows {
            row_start[i + 1] += 1;
        }
        for i in 0..n {
            row_start[i + 1] += row_start[i];
        }
        let col = rows.iter().map(|e| e.1 as u32).collect();
        let val = rows.iter().map(|e| e.2).collect();
        Self::assemble(n, row_start, col, val)
    }

    /// A matrix from a row-major dense array (small, hand-written designs).
    pub fn from_row_major(n: usize, data: &[f64]) -> Self {
        let mut trip = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let v = data[i * n + j];
                if v != 0.0 {
                    trip.push((i, j, v));
                }
            }
        }
        Self::from_triplets(n, &trip)
    }

    /// A diagonal matrix.
    pub fn diagonal(d: &[f64]) -> Self {
        let trip: Vec<_> = d.iter().enumerate().map(|(i, &v)| (i, i, v)).collect();
        Self::from_triplets(d.len(), &trip)
    }

    fn assemble(n: usize, row_start: Vec<usize>, col: Vec<u32>, val: Vec<f64>) -> Self {
        let mut m = Csr {
            n,
            row_start,
            col,
            val,
            small: None,
            diagonal: None,
            sliced: OnceLock::new(),
            paired: OnceLock::new(),
        };
        let is_diagonal = (0..n).all(|i| m.row(i).all(|(j, _)| j == i));
        if is_diagonal {
            m.diagonal = Some((0..n).map(|i| m.get(i, i)).collect());
        }
        if n <= SMALL {
            let mut d = vec![0.0; n * n];
            for i in 0..n {
                for (j, v) in m.row(i) {
                    d[j * n + i] = v;
                }
            }
            m.small = Some(d);
        }
        m
    }

    /// Size.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.val.len()
    }

    /// Whether the matrix is diagonal and multiplied as one.
    pub(super) fn diagonal_only(&self) -> bool {
        self.diagonal.is_some()
    }

    /// The sliced copy (built on first use; for `n >= SLICED_MIN`).
    pub(super) fn sliced_copy(&self) -> &Sliced {
        self.sliced.get_or_init(|| Sliced::new(self.rows(), None))
    }

    /// The compressed rows, borrowed (what the sliced copy and the order of locality
    /// are built from).
    pub(super) fn rows(&self) -> Rows<'_> {
        Rows {
            n: self.n,
            row_start: &self.row_start,
            col: &self.col,
            val: &self.val,
        }
    }

    /// The entries of row `i`: `(column, value)`, columns ascending.
    #[inline]
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (a, b) = (self.row_start[i], self.row_start[i + 1]);
        self.col[a..b]
            .iter()
            .zip(&self.val[a..b])
            .map(|(&c, &v)| (c as usize, v))
    }

    /// Row `i` as its columns and values (columns ascending), for loops that read a row
    /// without an iterator.
    #[inline]
    pub fn row_parts(&self, i: usize) -> (&[u32], &[f64]) {
        let (a, b) = (self.row_start[i], self.row_start[i + 1]);
        (&self.col[a..b], &self.val[a..b])
    }

    /// Number of entries in row `i`.
    pub fn row_len(&self, i: usize) -> usize {
        self.row_start[i + 1] - self.row_start[i]
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.row(i).find(|e| e.0 == j).map_or(0.0, |e| e.1)
    }

    /// The transpose.
    pub fn transpose(&self) -> Csr {
        let mut trip = Vec::with_capacity(self.nnz());
        for i in 0..self.n {
            for (j, v) in self.row(i) {
                trip.push((j, i, v));
            }
        }
        Csr::from_triplets(self.n, &trip)
    }

    /// Whether the matrix equals its transpose.
    pub fn is_symmetric(&self) -> bool {
        (0..self.n).all(|i| self.row(i).all(|(j, v)| self.get(j, i) == v))
    }

    /// The diagonal, when the matrix is diagonal.
    pub fn as_diagonal(&self) -> Option<&[f64]> {
        self.diagonal.as_deref()
    }

    /// Row `i` times `x`.
    #[inline]
    pub fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (j, v) in self.row(i) {
            s += v * x[j];
        }
        s
    }

    /// `out += scale * self * x`.
    #[inline]
    pub fn mul_add(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        match self.n {
            1 => self.mul_add_sized::<1>(scale, x, out),
            2 => self.mul_add_sized::<2>(scale, x, out),
            3 => self.mul_add_sized::<3>(scale, x, out),
            4 => self.mul_add_sized::<4>(scale, x, out),
            5 => self.mul_add_sized::<5>(scale, x, out),
            6 => self.mul_add_sized::<6>(scale, x, out),
            7 => self.mul_add_sized::<7>(scale, x, out),
            8 => self.mul_add_sized::<8>(scale, x, out),
            _ => self.mul_add_sized::<0>(scale, x, out),
        }
    }

    /// [`Csr::mul_add`] for a size known at compile time (`N = 0`: any size).
    #[inline(always)]
    pub fn mul_add_sized<const N: usize>(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        if let Some(d) = &self.diagonal {
            let n = if N == 0 { self.n } else { N };
            for ((o, di), xi) in out[..n].iter_mut().zip(&d[..n]).zip(&x[..n]) {
                *o += scale * di * xi;
            }
        } else if N != 0 && N <= SMALL {
            let data = self
                .small
                .as_deref()
                .expect("small matrices keep a dense copy");
            let x: &[f64; N] = x[..N].try_into().expect("length checked");
            let out: &mut [f64; N] = (&mut out[..N]).try_into().expect("length checked");
            // Column by column, so that the rows' sums run side by side (vector lanes);
            // each row is still summed from +0.0 over ascending columns, as a row-by-row
            // dot product would (the zeros of the dense copy add nothing to a sum that
            // started at +0.0, whatever its sign).
            let data = &data[..N * N];
            let mut s = [0.0; N];
            for (j, &xj) in x.iter().enumerate() {
                let col: &[f64; N] = data[j * N..(j + 1) * N].try_into().expect("length checked");
                for i in 0..N {
                    s[i] += col[i] * xj;
                }
            }
            for i in 0..N {
                out[i] += scale * s[i];
            }
        } else {
            let n = self.n;
            let (x, out) = (&x[..n], &mut out[..n]);
            if n >= SLICED_MIN {
                let sliced = self.sliced.get_or_init(|| Sliced::new(self.rows(), None));
                sliced.mul_add(scale, x, out, n);
                for &i in &sliced.rest {
                    let i = i as usize;
                    out[i] += scale * self.row_dot_each(i, [x])[0];
                }
            } else {
                for (i, o) in out.iter_mut().enumerate() {
                    *o += scale * self.row_dot_each(i, [x])[0];
                }
            }
        }
    }

    /// Row `i` times each of the `V` vectors, in ascending column order.
    #[inline(always)]
    fn row_dot_each<const V: usize>(&self, i: usize, xs: [&[f64]; V]) -> [f64; V] {
        let (a, b) = (self.row_start[i], self.row_start[i + 1]);
        let mut s = [0.0; V];
        for (c, v) in self.col[a..b].iter().zip(&self.val[a..b]) {
            for (sv, x) in s.iter_mut().zip(&xs) {
                *sv += v * x[*c as usize];
            }
        }
        s
    }

    /// `out_x += self * x` and `out_z += self * z` in one pass over the entries (each row
    /// summed in the same order as [`Csr::mul_add`], so the results are the same).
    /// `scratch` holds `x` and `z` interleaved, so that one load fetches both entries of
    /// a column (in the order of locality for large graphs numbered far from it, followed
    /// by the rows' sums); it is kept between calls to save its allocation.
    pub fn mul_add_pair(
        &self,
        x: &[f64],
        z: &[f64],
        scratch: &mut Vec<[f64; 2]>,
        out_x: &mut [f64],
        out_z: &mut [f64],
    ) {
        self.pair_product(x, z, scratch, None, out_x, out_z);
    }

    /// `out_x = base_x + self * x` and `out_z = base_z + self * z`: the numbers of
    /// copying the bases into the outputs and calling [`Csr::mul_add_pair`], without the
    /// two copies.
    #[allow(clippy::too_many_arguments)]
    pub fn mul_pair_onto(
        &self,
        x: &[f64],
        z: &[f64],
        scratch: &mut Vec<[f64; 2]>,
        base_x: &[f64],
        base_z: &[f64],
        out_x: &mut [f64],
        out_z: &mut [f64],
    ) {
        self.pair_product(x, z, scratch, Some((base_x, base_z)), out_x, out_z);
    }

    fn pair_product(
        &self,
        x: &[f64],
        z: &[f64],
        scratch: &mut Vec<[f64; 2]>,
        base: Option<(&[f64], &[f64])>,
        out_x: &mut [f64],
        out_z: &mut [f64],
    ) {
        let n = self.n;
        if self.diagonal.is_some() || n < SLICED_MIN {
            if let Some((bx, bz)) = base {
                out_x[..n].copy_from_slice(&bx[..n]);
                out_z[..n].copy_from_slice(&bz[..n]);
            }
            self.mul_add(1.0, x, out_x);
            self.mul_add(1.0, z, out_z);
            return;
        }
        let (x, z) = (&x[..n], &z[..n]);
        let (out_x, out_z) = (&mut out_x[..n], &mut out_z[..n]);
        let mut out = match base {
            Some((bx, bz)) => PairOut::Onto {
                bx: &bx[..n],
                bz: &bz[..n],
                x: out_x,
                z: out_z,
            },
            None => PairOut::Add { x: out_x, z: out_z },
        };
        let ordered = self
            .paired
            .get_or_init(|| locality_order(self.rows()).map(|o| Sliced::new(self.rows(), Some(o))));
        let sliced = match ordered {
            Some(sliced) => sliced,
            None => self.sliced.get_or_init(|| Sliced::new(self.rows(), None)),
        };
        match &sliced.order {
            None => {
                scratch.clear();
                scratch.extend(x.iter().zip(z).map(|(&a, &b)| [a, b]));
                sliced.mul_add_pair(scratch, &mut out);
            }
            Some(o) => {
                // The vectors in the order of locality; the sums in slot order, then
                // put in place in the rows' own order (sequential writes).
                // (Resized, not refilled: after the first product the length is right.)
                scratch.resize(n + sliced.covered(), [0.0; 2]);
                let (xz, sums) = scratch.split_at_mut(n);
                for (p, &j) in xz.iter_mut().zip(o) {
                    *p = [x[j as usize], z[j as usize]];
                }
                sliced.mul_add_pair(xz, &mut PairOut::Slots(sums));
                for (i, &k) in sliced.slot_of.iter().enumerate() {
                    if k != u32::MAX {
                        out.put(0, i, sums[k as usize]);
                    }
                }
            }
        }
        for &i in &sliced.rest {
            let i = i as usize;
            out.put(0, i, self.row_dot_each(i, [x, z]));
        }
    }

    /// Row-major dense copy (for small matrices, tests and reports).
    pub fn to_row_major(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.n * self.n];
        for i in 0..self.n {
            for (j, v) in self.row(i) {
                d[i * self.n + j] = v;
            }
        }
        d
    }

    /// `self + other`.
    pub fn add(&self, other: &Csr) -> Csr {
        let mut trip = Vec::with_capacity(self.nnz() + other.nnz());
        for m in [self, other] {
            for i in 0..m.n {
                for (j, v) in m.row(i) {
                    trip.push((i, j, v));
                }
            }
        }
        Csr::from_triplets(self.n, &trip)
    }

    /// `scale * self`.
    pub fn scaled(&self, scale: f64) -> Csr {
        let mut m = self.clone();
        for v in &mut m.val {
            *v *= scale;
        }
        Self::assemble(m.n, m.row_start, m.col, m.val)
    }
}
