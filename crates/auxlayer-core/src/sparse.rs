//! Compressed sparse rows: the one matrix type of the agent core.
//!
//! Products sum each row's entries in ascending column order, which is the order a dense
//! row-major product uses (its zero terms add nothing), so the results do not depend on
//! the storage. Matrices up to [`SMALL`] x [`SMALL`] also keep their entries row-major
//! for an unrolled product, and a diagonal matrix is multiplied as one.

/// Size up to which a fully unrolled product is used.
pub const SMALL: usize = 8;

/// A square sparse matrix in compressed sparse rows.
#[derive(Debug, Clone, PartialEq)]
pub struct Csr {
    n: usize,
    row_start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
    /// Row-major entries, for `n <= SMALL`.
    small: Option<Vec<f64>>,
    /// The diagonal, when every other entry is zero.
    diagonal: Option<Vec<f64>>,
}

impl Csr {
    /// An `n x n` matrix from `(row, column, value)` triplets (0-based; duplicates are
    /// summed; exact zeros are dropped).
    pub fn from_triplets(n: usize, triplets: &[(usize, usize, f64)]) -> Self {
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
        };
        let is_diagonal = (0..n).all(|i| m.row(i).all(|(j, _)| j == i));
        if is_diagonal {
            m.diagonal = Some((0..n).map(|i| m.get(i, i)).collect());
        }
        if n <= SMALL {
            let mut d = vec![0.0; n * n];
            for i in 0..n {
                for (j, v) in m.row(i) {
                    d[i * n + j] = v;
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

    /// The entries of row `i`: `(column, value)`, columns ascending.
    #[inline]
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (a, b) = (self.row_start[i], self.row_start[i + 1]);
        self.col[a..b]
            .iter()
            .zip(&self.val[a..b])
            .map(|(&c, &v)| (c as usize, v))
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
            for i in 0..N {
                let row: &[f64; N] = data[i * N..(i + 1) * N].try_into().expect("length checked");
                let mut s = 0.0;
                for j in 0..N {
                    s += row[j] * x[j];
                }
                out[i] += scale * s;
            }
        } else {
            let x = &x[..self.n];
            for (i, o) in out.iter_mut().enumerate().take(self.n) {
                let (a, b) = (self.row_start[i], self.row_start[i + 1]);
                let mut s = 0.0;
                for (c, v) in self.col[a..b].iter().zip(&self.val[a..b]) {
                    // SAFETY: every column index is below n (checked when the matrix is
                    // built, `from_triplets`), and x has n entries (sliced above).
                    s += v * unsafe { *x.get_unchecked(*c as usize) };
                }
                *o += scale * s;
            }
        }
    }

    /// `out_x += self * x` and `out_z += self * z` in one pass over the entries (each row
    /// summed in the same order as [`Csr::mul_add`], so the results are the same).
    pub fn mul_add_pair(&self, x: &[f64], z: &[f64], out_x: &mut [f64], out_z: &mut [f64]) {
        let n = self.n;
        if self.diagonal.is_some() || n <= SMALL {
            self.mul_add(1.0, x, out_x);
            self.mul_add(1.0, z, out_z);
            return;
        }
        let (x, z) = (&x[..n], &z[..n]);
        let (out_x, out_z) = (&mut out_x[..n], &mut out_z[..n]);
        for i in 0..n {
            let (a, b) = (self.row_start[i], self.row_start[i + 1]);
            let (mut sx, mut sz) = (0.0, 0.0);
            for (c, v) in self.col[a..b].iter().zip(&self.val[a..b]) {
                let c = *c as usize;
                // SAFETY: as in `mul_add_sized`: c < n = x.len() = z.len().
                unsafe {
                    sx += v * *x.get_unchecked(c);
                    sz += v * *z.get_unchecked(c);
                }
            }
            out_x[i] += 1.0 * sx;
            out_z[i] += 1.0 * sz;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn dense_product(n: usize, d: &[f64], scale: f64, x: &[f64], out: &mut [f64]) {
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += d[i * n + j] * x[j];
            }
            out[i] += scale * s;
        }
    }

    #[test]
    fn products_equal_the_dense_row_major_product_bit_for_bit() {
        for n in [1, 3, 5, 8, 9, 13] {
            let d: Vec<f64> = (0..n * n)
                .map(|k| {
                    let (i, j) = (k / n, k % n);
                    if (i + 2 * j) % 3 == 0 {
                        0.0
                    } else {
                        (i as f64 + 1.0) * 0.3 - (j as f64) * 0.7
                    }
                })
                .collect();
            let m = Csr::from_row_major(n, &d);
            let x: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.4).collect();
            let (mut a, mut b) = (vec![1.0; n], vec![1.0; n]);
            m.mul_add(2.0, &x, &mut a);
            dense_product(n, &d, 2.0, &x, &mut b);
            assert_eq!(a, b, "n = {n}");
            assert_eq!(m.to_row_major(), d);
        }
    }

    #[test]
    fn triplets_sum_duplicates_and_transpose() {
        let m = Csr::from_triplets(3, &[(0, 1, 1.0), (0, 1, 2.0), (2, 0, 5.0), (1, 1, 0.0)]);
        assert_eq!(m.nnz(), 2);
        assert_eq!(m.get(0, 1), 3.0);
        let t = m.transpose();
        assert_eq!((t.get(1, 0), t.get(0, 2)), (3.0, 5.0));
        assert!(!m.is_symmetric());
        assert!(m.add(&t).is_symmetric());
    }

    #[test]
    fn diagonal_product() {
        let m = Csr::diagonal(&[1.0, -2.0, 3.0]);
        assert!(m.as_diagonal().is_some());
        let mut out = [1.0; 3];
        m.mul_add(2.0, &[1.0, 1.0, 2.0], &mut out);
        assert_eq!(out, [3.0, -3.0, 13.0]);
    }
}
