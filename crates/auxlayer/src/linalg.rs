//! Small dense linear-algebra helpers over `nalgebra`, and a row-major matrix for the
//! simulator's hot loop (matrix-vector products on a few dozen entries).

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// Which matrix norm the trigger thresholds use (vectors always use the Euclidean norm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MatrixNorm {
    /// Frobenius norm, the paper's notation section.
    #[default]
    Frobenius,
    /// Spectral norm (largest singular value): never larger, so thresholds grow and
    /// events become rarer, and the bounds still hold.
    Spectral,
}

impl MatrixNorm {
    /// The norm of `m`.
    pub fn of(self, m: &DMatrix<f64>) -> f64 {
        match self {
            MatrixNorm::Frobenius => m.norm(),
            MatrixNorm::Spectral => m.clone().svd(false, false).singular_values.max(),
        }
    }

    /// Name as written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            MatrixNorm::Frobenius => "frobenius",
            MatrixNorm::Spectral => "spectral",
        }
    }
}

/// Largest real part of the eigenvalues of `m`, and the eigenvalues formatted.
pub fn spectral_abscissa(m: &DMatrix<f64>) -> (f64, String) {
    let eig = m.complex_eigenvalues();
    let max = eig.iter().map(|c| c.re).fold(f64::NEG_INFINITY, f64::max);
    let text = eig
        .iter()
        .map(|c| {
            if c.im.abs() < 1e-12 {
                format!("{:.6}", c.re)
            } else {
                format!("{:.6}{:+.6}i", c.re, c.im)
            }
        })
        .collect::<Vec<_>>()
        .join(", ");
    (max, text)
}

/// Smallest eigenvalue of a symmetric matrix.
pub fn min_sym_eigenvalue(m: &DMatrix<f64>) -> f64 {
    m.clone().symmetric_eigen().eigenvalues.min()
}

/// The non-zero entries of a dense square matrix as compressed sparse rows.
pub fn csr(m: &DMatrix<f64>) -> auxlayer_core::Csr {
    let n = m.nrows();
    let mut trip = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if m[(i, j)] != 0.0 {
                trip.push((i, j, m[(i, j)]));
            }
        }
    }
    auxlayer_core::Csr::from_triplets(n, &trip)
}

/// Ones vector of length n.
pub fn ones(n: usize) -> DVector<f64> {
    DVector::from_element(n, 1.0)
}

/// A square matrix for fast products inside the integrator: row-major (unrolled up to
/// 8 x 8), or compressed rows above that size when at most half of its entries are
/// non-zero (Laplacians of sparse graphs, the diagonal matrices folded attacks leave).
#[derive(Debug, Clone)]
pub struct Dense {
    n: usize,
    data: Vec<f64>,
    sparse: Option<Csr>,
    /// The diagonal, when every other entry is zero.
    diagonal: Option<Vec<f64>>,
}

/// Compressed sparse rows.
#[derive(Debug, Clone)]
struct Csr {
    row_start: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
}

impl Dense {
    /// Copies an `nalgebra` matrix.
    pub fn from_matrix(m: &DMatrix<f64>) -> Self {
        let n = m.nrows();
        let mut data = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                data.push(m[(i, j)]);
            }
        }
        Self::from_row_major(n, data)
    }

    /// Copies a sparse matrix.
    pub fn from_csr(m: &auxlayer_core::Csr) -> Self {
        Self::from_row_major(m.n(), m.to_row_major())
    }

    fn from_row_major(n: usize, data: Vec<f64>) -> Self {
        let nnz = data.iter().filter(|v| **v != 0.0).count();
        // Up to 8 x 8 the unrolled dense product is faster than any sparse one.
        let sparse = (n > 8 && 2 * nnz <= n * n).then(|| {
            let mut csr = Csr {
                row_start: Vec::with_capacity(n + 1),
                col: Vec::with_capacity(nnz),
                val: Vec::with_capacity(nnz),
            };
            for i in 0..n {
                csr.row_start.push(csr.col.len());
                for j in 0..n {
                    let v = data[i * n + j];
                    if v != 0.0 {
                        csr.col.push(j);
                        csr.val.push(v);
                    }
                }
            }
            csr.row_start.push(csr.col.len());
            csr
        });
        let is_diagonal = (0..n).all(|i| (0..n).all(|j| i == j || data[i * n + j] == 0.0));
        let diagonal = is_diagonal.then(|| (0..n).map(|i| data[i * n + i]).collect());
        Dense {
            n,
            data,
            sparse,
            diagonal,
        }
    }

    #[inline(always)]
    fn mul_add_diagonal(d: &[f64], scale: f64, x: &[f64], out: &mut [f64]) {
        for ((o, di), xi) in out.iter_mut().zip(d).zip(x) {
            *o += scale * di * xi;
        }
    }

    #[inline]
    fn mul_add_sparse(csr: &Csr, scale: f64, x: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate().take(csr.row_start.len() - 1) {
            let (a, b) = (csr.row_start[i], csr.row_start[i + 1]);
            let mut s = 0.0;
            for (c, v) in csr.col[a..b].iter().zip(&csr.val[a..b]) {
                s += v * x[*c];
            }
            *o += scale * s;
        }
    }

    /// The entries, row by row.
    pub fn row_major(&self) -> &[f64] {
        &self.data
    }

    /// `out += scale * self * x`.
    #[inline]
    pub fn mul_add(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        if let Some(d) = &self.diagonal {
            return Self::mul_add_diagonal(d, scale, x, out);
        }
        if let Some(csr) = &self.sparse {
            return Self::mul_add_sparse(csr, scale, x, out);
        }
        // Small systems (the common case) get a fully unrolled product.
        match self.n {
            1 => self.mul_add_fixed::<1>(scale, x, out),
            2 => self.mul_add_fixed::<2>(scale, x, out),
            3 => self.mul_add_fixed::<3>(scale, x, out),
            4 => self.mul_add_fixed::<4>(scale, x, out),
            5 => self.mul_add_fixed::<5>(scale, x, out),
            6 => self.mul_add_fixed::<6>(scale, x, out),
            7 => self.mul_add_fixed::<7>(scale, x, out),
            8 => self.mul_add_fixed::<8>(scale, x, out),
            _ => self.mul_add_any(scale, x, out),
        }
    }

    /// [`Dense::mul_add`] for a size known at compile time (`N = 0`: any size).
    #[inline(always)]
    pub fn mul_add_sized<const N: usize>(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        if let Some(d) = &self.diagonal {
            if N == 0 {
                Self::mul_add_diagonal(d, scale, x, out)
            } else {
                Self::mul_add_diagonal(&d[..N], scale, &x[..N], &mut out[..N])
            }
        } else if let Some(csr) = &self.sparse {
            Self::mul_add_sparse(csr, scale, x, out)
        } else if N == 0 {
            self.mul_add_any(scale, x, out)
        } else {
            self.mul_add_fixed::<N>(scale, x, out)
        }
    }

    #[inline(always)]
    fn mul_add_fixed<const N: usize>(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        let x: &[f64; N] = x[..N].try_into().expect("length checked");
        let out: &mut [f64; N] = (&mut out[..N]).try_into().expect("length checked");
        let data: &[f64] = &self.data[..N * N];
        for i in 0..N {
            let row: &[f64; N] = data[i * N..(i + 1) * N].try_into().expect("length checked");
            let mut s = 0.0;
            for j in 0..N {
                s += row[j] * x[j];
            }
            out[i] += scale * s;
        }
    }

    fn mul_add_any(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        let x = &x[..self.n];
        for (o, row) in out.iter_mut().zip(self.data.chunks_exact(self.n)) {
            let mut s = 0.0;
            for (a, b) in row.iter().zip(x) {
                s += a * b;
            }
            *o += scale * s;
        }
    }
}

/// Squared Euclidean distance between two slices.
#[inline]
pub fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// [`dist2`] for a length known at compile time (`N = 0`: any length).
#[inline(always)]
pub fn dist2_sized<const N: usize>(a: &[f64], b: &[f64]) -> f64 {
    if N == 0 {
        return dist2(a, b);
    }
    let a: &[f64; N] = a[..N].try_into().expect("length checked");
    let b: &[f64; N] = b[..N].try_into().expect("length checked");
    let mut s = 0.0;
    for i in 0..N {
        s += (a[i] - b[i]) * (a[i] - b[i]);
    }
    s
}

/// [`dist2`] with an unrolled loop for lengths up to 8.
#[inline]
pub fn dist2_small(a: &[f64], b: &[f64]) -> f64 {
    match a.len() {
        1 => dist2_sized::<1>(a, b),
        2 => dist2_sized::<2>(a, b),
        3 => dist2_sized::<3>(a, b),
        4 => dist2_sized::<4>(a, b),
        5 => dist2_sized::<5>(a, b),
        6 => dist2_sized::<6>(a, b),
        7 => dist2_sized::<7>(a, b),
        8 => dist2_sized::<8>(a, b),
        _ => dist2(a, b),
    }
}

/// Squared Euclidean norm.
#[inline]
pub fn norm2(a: &[f64]) -> f64 {
    a.iter().map(|x| x * x).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spectral_norm_never_exceeds_frobenius() {
        let m = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 3.0, 4.0]);
        assert!(MatrixNorm::Spectral.of(&m) <= MatrixNorm::Frobenius.of(&m));
        assert!((MatrixNorm::Frobenius.of(&m) - 30f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn diagonal_product() {
        let m = DMatrix::from_diagonal(&DVector::from_row_slice(&[1.0, -2.0, 3.0]));
        let dense = Dense::from_matrix(&m);
        assert!(dense.diagonal.is_some());
        let mut out = [1.0; 3];
        dense.mul_add(2.0, &[1.0, 1.0, 2.0], &mut out);
        assert_eq!(out, [3.0, -3.0, 13.0]);
        let mut out = [1.0; 3];
        dense.mul_add_sized::<3>(2.0, &[1.0, 1.0, 2.0], &mut out);
        assert_eq!(out, [3.0, -3.0, 13.0]);
    }

    #[test]
    fn dense_product_matches_nalgebra() {
        // Sizes on both the unrolled and the general path.
        for n in [1, 3, 5, 8, 9, 13] {
            let m = DMatrix::from_fn(n, n, |i, j| {
                (i as f64 + 1.0) * 0.3 - (j as f64) * 0.7 + ((i * j) % 3) as f64
            });
            let x: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.4).collect();
            let mut out = vec![1.0; n];
            Dense::from_matrix(&m).mul_add(2.0, &x, &mut out);
            let expect = DVector::from_element(n, 1.0) + 2.0 * &m * DVector::from_row_slice(&x);
            for i in 0..n {
                assert!((out[i] - expect[i]).abs() < 1e-12, "n = {n}");
            }
        }
    }
}
