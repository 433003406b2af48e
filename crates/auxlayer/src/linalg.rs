//! Small dense linear-algebra helpers over `nalgebra`, and a row-major matrix for the
//! simulator's hot loop (matrix-vector products on a few dozen entries).

use auxlayer_core::Csr as SparseMatrix;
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
    /// The norm of a dense `m` (Frobenius scaled against overflow; spectral by an SVD
    /// with an iteration cap). `None` when the SVD does not converge within its cap.
    pub fn try_of(self, m: &DMatrix<f64>) -> Option<f64> {
        match self {
            MatrixNorm::Frobenius => Some(frobenius_dense(m)),
            MatrixNorm::Spectral => spectral_dense(m),
        }
    }

    /// The norm of `m`; panics when the SVD does not converge (see [`MatrixNorm::try_of`]).
    pub fn of(self, m: &DMatrix<f64>) -> f64 {
        self.try_of(m)
            .expect("the SVD converges within its iteration cap")
    }

    /// Name as written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            MatrixNorm::Frobenius => "frobenius",
            MatrixNorm::Spectral => "spectral",
        }
    }
}

/// Iteration cap of the dense eigenvalue and singular-value solvers (nalgebra's default
/// is no cap; a matrix they cannot handle must end in an error, never a hang).
pub const DENSE_MAX_ITERATIONS: usize = 100_000;

/// `sqrt(sum v^2)` of the values `make()` yields, without overflow or underflow: the
/// plain sum when it is finite and not subnormal, otherwise the sum scaled by the largest
/// magnitude. (`make` is called once or twice, so that no copy of the values is made.)
pub fn scaled_norm_with<I: Iterator<Item = f64>>(make: impl Fn() -> I) -> f64 {
    let plain: f64 = make().map(|v| v * v).sum();
    if plain.is_finite() && plain >= 1e-290 {
        return plain.sqrt();
    }
    let scale = make().fold(0.0f64, |m, v| m.max(v.abs()));
    if !scale.is_finite() {
        return f64::INFINITY;
    }
    if scale == 0.0 {
        return 0.0;
    }
    scale
        * make()
            .map(|v| (v / scale) * (v / scale))
            .sum::<f64>()
            .sqrt()
}

/// [`scaled_norm_with`] of a slice: the Euclidean norm without overflow.
pub fn scaled_norm(values: &[f64]) -> f64 {
    scaled_norm_with(|| values.iter().copied())
}

/// The Frobenius norm of a dense matrix (nalgebra's when it neither overflows nor
/// underflows, so the values of small designs are unchanged; scaled otherwise).
pub fn frobenius_dense(m: &DMatrix<f64>) -> f64 {
    let plain = m.norm();
    if plain.is_finite() && plain >= 1e-145 {
        plain
    } else {
        scaled_norm(m.as_slice())
    }
}

/// The Frobenius norm of a sparse matrix, from its entries (scaled against overflow).
pub fn frobenius_csr(m: &SparseMatrix) -> f64 {
    scaled_norm_with(|| (0..m.n()).flat_map(move |i| m.row(i).map(|(_, v)| v)))
}

/// The largest singular value of a dense matrix (SVD with an iteration cap; the matrix
/// is scaled first when its entries are huge or tiny, so that nothing overflows).
pub fn spectral_dense(m: &DMatrix<f64>) -> Option<f64> {
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if scale == 0.0 {
        return Some(0.0);
    }
    if !scale.is_finite() {
        return Some(f64::INFINITY);
    }
    let rescale = !(1e-100..=1e100).contains(&scale);
    let work = if rescale { m / scale } else { m.clone() };
    let svd = nalgebra::SVD::try_new(work, false, false, f64::EPSILON, DENSE_MAX_ITERATIONS)?;
    let s = svd.singular_values.max();
    Some(if rescale { s * scale } else { s })
}

/// Eigenvalues of a dense matrix: symmetric eigensolver for a symmetric matrix, Schur
/// form otherwise, each with an iteration cap. `Err(solver)` when it does not converge.
pub fn eigenvalues(m: &DMatrix<f64>) -> Result<Vec<nalgebra::Complex<f64>>, &'static str> {
    if is_symmetric(m) {
        let e = nalgebra::SymmetricEigen::try_new(m.clone(), f64::EPSILON, DENSE_MAX_ITERATIONS)
            .ok_or("the symmetric eigensolver")?;
        Ok(e.eigenvalues
            .iter()
            .map(|&v| nalgebra::Complex::new(v, 0.0))
            .collect())
    } else {
        let s = nalgebra::Schur::try_new(m.clone(), f64::EPSILON, DENSE_MAX_ITERATIONS)
            .ok_or("the Schur decomposition")?;
        Ok(s.complex_eigenvalues().iter().copied().collect())
    }
}

/// Whether a dense matrix equals its transpose exactly.
pub fn is_symmetric(m: &DMatrix<f64>) -> bool {
    m.is_square() && (0..m.nrows()).all(|i| (0..i).all(|j| m[(i, j)] == m[(j, i)]))
}

/// Largest real part of the eigenvalues of `m`, and the eigenvalues formatted
/// (symmetric eigensolver for symmetric matrices; every solver capped).
pub fn spectral_abscissa(m: &DMatrix<f64>) -> Result<(f64, String), &'static str> {
    let eig = eigenvalues(m)?;
    let max = eig.iter().map(|c| c.re).fold(f64::NEG_INFINITY, f64::max);
    let text = eig
        .iter()
        .map(|c| {
            if c.im.abs() < 1e-12 {
                crate::number::number(c.re)
            } else {
                let sign = if c.im < 0.0 { '-' } else { '+' };
                format!(
                    "{}{sign}{}i",
                    crate::number::number(c.re),
                    crate::number::number(c.im.abs())
                )
            }
        })
        .collect::<Vec<_>>()
        .join(", ");
    Ok((max, text))
}

/// Smallest eigenvalue of a symmetric matrix (symmetric eigensolver with an iteration
/// cap; `None` when it does not converge).
pub fn min_sym_eigenvalue(m: &DMatrix<f64>) -> Option<f64> {
    nalgebra::SymmetricEigen::try_new(m.clone(), f64::EPSILON, DENSE_MAX_ITERATIONS)
        .map(|e| e.eigenvalues.min())
}

/// What an iterative eigenvalue computation found: the extreme Ritz values of a
/// symmetric matrix and their residual estimates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LanczosResult {
    /// Smallest Ritz value (an upper bound of the smallest eigenvalue).
    pub min: f64,
    /// Residual estimate `||M y - min y||` of its Ritz vector: an eigenvalue of `M` lies
    /// within it of `min`.
    pub min_residual: f64,
    /// Largest Ritz value (a lower bound of the largest eigenvalue).
    pub max: f64,
    /// Residual estimate of the largest Ritz value.
    pub max_residual: f64,
    /// Lanczos steps taken.
    pub iterations: usize,
    /// Whether the Krylov space became invariant (the Ritz values are then eigenvalues,
    /// to rounding).
    pub invariant: bool,
}

/// Accuracy the Lanczos iteration is run to: the residual of each extreme Ritz pair at
/// most this times the largest Ritz value's magnitude (so that both extremes are known
/// to this relative accuracy of `||M||`), and at most [`LANCZOS_MIN_RTOL`] times the
/// smallest one's for `min` (so that a small smallest eigenvalue is known to that
/// relative accuracy, when it can be).
pub const LANCZOS_RTOL: f64 = 1e-10;
/// See [`LANCZOS_RTOL`].
pub const LANCZOS_MIN_RTOL: f64 = 1e-4;
/// Iteration cap of the Lanczos iteration.
pub const LANCZOS_MAX_ITERATIONS: usize = 4000;

/// The extreme eigenvalues of the symmetric matrix `m` by the Lanczos iteration (no
/// reorthogonalisation: the extreme Ritz values converge regardless; seeded start
/// vector, so the result is reproducible). `Err` with the last estimates when the
/// accuracy of [`LANCZOS_RTOL`] is not reached within `max_iterations` steps.
pub fn lanczos_extremes(
    m: &SparseMatrix,
    max_iterations: usize,
) -> Result<LanczosResult, LanczosResult> {
    match UnitOffDiagonal::of(m) {
        Some(op) => lanczos_operator(m.n(), |x, y| op.apply(x, y), max_iterations),
        None => lanczos_operator(
            m.n(),
            |x, y| {
                y.iter_mut().for_each(|v| *v = 0.0);
                m.mul_add(1.0, x, y)
            },
            max_iterations,
        ),
    }
}

/// A symmetric matrix whose off-diagonal entries are all `-1` (a Laplacian plus a
/// diagonal, as `-A` and `-H` of the mirror and graph designs are), applied from its
/// pattern and diagonal only (a third of the memory traffic of general sparse rows), with
/// the agents renumbered in breadth-first order so that neighbours sit close in memory.
/// The renumbering is a symmetric permutation: the eigenvalues are unchanged.
struct UnitOffDiagonal {
    offsets: Vec<usize>,
    targets: Vec<u32>,
    diag: Vec<f64>,
}

impl UnitOffDiagonal {
    fn of(m: &SparseMatrix) -> Option<Self> {
        let n = m.n();
        if (0..n).any(|i| m.row(i).any(|(j, v)| j != i && v != -1.0)) {
            return None;
        }
        // Breadth-first order from agent 0, then from each agent not yet reached.
        let mut order: Vec<u32> = Vec::with_capacity(n);
        let mut new_index = vec![u32::MAX; n];
        for root in 0..n {
            if new_index[root] != u32::MAX {
                continue;
            }
            new_index[root] = order.len() as u32;
            order.push(root as u32);
            let mut head = order.len() - 1;
            while head < order.len() {
                let i = order[head] as usize;
                head += 1;
                for (j, _) in m.row(i) {
                    if new_index[j] == u32::MAX {
                        new_index[j] = order.len() as u32;
                        order.push(j as u32);
                    }
                }
            }
        }
        let mut offsets = Vec::with_capacity(n + 1);
        let mut targets = Vec::with_capacity(m.nnz());
        let mut diag = vec![0.0; n];
        offsets.push(0);
        for (r, d) in diag.iter_mut().enumerate() {
            let i = order[r] as usize;
            for (j, v) in m.row(i) {
                if j == i {
                    *d = v;
                } else {
                    targets.push(new_index[j]);
                }
            }
            offsets.push(targets.len());
        }
        Some(UnitOffDiagonal {
            offsets,
            targets,
            diag,
        })
    }

    /// `y = M x`.
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        for (i, yi) in y.iter_mut().enumerate() {
            let mut s = 0.0;
            for &j in &self.targets[self.offsets[i]..self.offsets[i + 1]] {
                s += x[j as usize];
            }
            *yi = self.diag[i] * x[i] - s;
        }
    }
}

/// [`lanczos_extremes`] for a symmetric operator `apply(x, y)`: `y = M x`.
fn lanczos_operator(
    n: usize,
    mut apply: impl FnMut(&[f64], &mut [f64]),
    max_iterations: usize,
) -> Result<LanczosResult, LanczosResult> {
    let mut rng = crate::rng::SplitMix64::new(0x5eed_1a2c_205e_ed00);
    let mut v: Vec<f64> = (0..n).map(|_| rng.next_f64() - 0.5).collect();
    let nv = norm2(&v).sqrt();
    v.iter_mut().for_each(|x| *x /= nv);
    let mut v_prev = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut alpha: Vec<f64> = Vec::new();
    let mut beta: Vec<f64> = Vec::new();
    let mut last = LanczosResult {
        min: f64::NAN,
        min_residual: f64::INFINITY,
        max: f64::NAN,
        max_residual: f64::INFINITY,
        iterations: 0,
        invariant: false,
    };
    let cap = max_iterations.max(1);
    // The largest Ritz value, once converged (copies of it that appear later, without
    // reorthogonalisation, have large residual estimates of their own for a while).
    let mut hi_done: Option<(f64, f64)> = None;
    for k in 0..cap {
        apply(&v, &mut w);
        let a: f64 = w.iter().zip(&v).map(|(x, y)| x * y).sum();
        let b_prev = if k > 0 { beta[k - 1] } else { 0.0 };
        for i in 0..n {
            w[i] -= a * v[i] + b_prev * v_prev[i];
        }
        alpha.push(a);
        let b = norm2(&w).sqrt();
        let scale = alpha
            .iter()
            .map(|x| x.abs())
            .chain(beta.iter().copied())
            .fold(0.0f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let invariant = b <= 1e-14 * scale || k + 1 == n.max(1) && b <= 1e-10 * scale;
        let check = invariant || k + 1 == cap || k < 20 || k % 10 == 9;
        if check {
            let (lo, lo_last) = tridiagonal_extreme(&alpha, &beta, false);
            let (hi, hi_last) = tridiagonal_extreme(&alpha, &beta, true);
            let (mut hi, mut hi_res) = (hi, if invariant { 0.0 } else { b * hi_last.abs() });
            if let Some((v, r)) = hi_done {
                if hi_res > r && (hi - v).abs() <= 1e-13 * v.abs() {
                    (hi, hi_res) = (v, r);
                }
            }
            last = LanczosResult {
                min: lo,
                min_residual: if invariant { 0.0 } else { b * lo_last.abs() },
                max: hi,
                max_residual: hi_res,
                iterations: k + 1,
                invariant,
            };
            let big = lo.abs().max(hi.abs());
            let ok_hi = last.max_residual <= LANCZOS_RTOL * big;
            if ok_hi {
                hi_done = Some((hi, hi_res));
            }
            let ok_lo = last.min_residual <= LANCZOS_RTOL * big
                && last.min_residual <= (LANCZOS_MIN_RTOL * lo.abs()).max(1e-13 * big);
            if invariant || (ok_hi && ok_lo && k >= 2) {
                return Ok(last);
            }
        }
        beta.push(b);
        std::mem::swap(&mut v_prev, &mut v);
        for i in 0..n {
            v[i] = w[i] / b;
        }
    }
    Err(last)
}

/// The smallest (`largest = false`) or largest eigenvalue of the symmetric tridiagonal
/// matrix with diagonal `alpha` and off-diagonal `beta` (bisection on Sturm counts), and
/// the last component of its normalised eigenvector (inverse iteration).
fn tridiagonal_extreme(alpha: &[f64], beta: &[f64], largest: bool) -> (f64, f64) {
    let k = alpha.len();
    let off = |i: usize| if i < k - 1 { beta[i].abs() } else { 0.0 };
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..k {
        let r = off(i) + if i > 0 { beta[i - 1].abs() } else { 0.0 };
        lo = lo.min(alpha[i] - r);
        hi = hi.max(alpha[i] + r);
    }
    let span = (hi - lo).max(f64::MIN_POSITIVE);
    // Number of eigenvalues below x (Sturm sequence of the LDL^T factorisation).
    let below = |x: f64| {
        let mut count = 0;
        let mut q = alpha[0] - x;
        for i in 0..k {
            if i > 0 {
                let denom = if q == 0.0 { f64::EPSILON * span } else { q };
                q = alpha[i] - x - beta[i - 1] * beta[i - 1] / denom;
            }
            if q < 0.0 {
                count += 1;
            }
        }
        count
    };
    let target = if largest { k } else { 1 };
    let (mut a, mut b) = (lo - 1e-12 * span, hi + 1e-12 * span);
    for _ in 0..200 {
        let mid = 0.5 * (a + b);
        if mid <= a || mid >= b {
            break;
        }
        if below(mid) >= target {
            b = mid;
        } else {
            a = mid;
        }
    }
    let theta = 0.5 * (a + b);
    if k == 1 {
        return (theta, 1.0);
    }
    // Inverse iteration with a slightly shifted theta, Gaussian elimination with partial
    // pivoting on the tridiagonal matrix.
    let shift = theta + if largest { 1.0 } else { -1.0 } * 1e-10 * span;
    let mut y = vec![1.0; k];
    for _ in 0..3 {
        y = solve_tridiagonal(alpha, beta, shift, &y);
        let ny = norm2(&y).sqrt();
        if !(ny.is_finite() && ny > 0.0) {
            return (theta, 1.0);
        }
        y.iter_mut().for_each(|v| *v /= ny);
    }
    (theta, y[k - 1])
}

/// Solves `(T - shift I) y = rhs` for the symmetric tridiagonal `T` (Gaussian elimination
/// with partial pivoting).
fn solve_tridiagonal(alpha: &[f64], beta: &[f64], shift: f64, rhs: &[f64]) -> Vec<f64> {
    let k = alpha.len();
    // Rows of the upper band after elimination: u0 (diagonal), u1, u2.
    let mut d: Vec<f64> = alpha.iter().map(|a| a - shift).collect();
    let mut up: Vec<f64> = (0..k)
        .map(|i| if i + 1 < k { beta[i] } else { 0.0 })
        .collect();
    let mut up2 = vec![0.0; k];
    let mut lower: Vec<f64> = (0..k)
        .map(|i| if i + 1 < k { beta[i] } else { 0.0 })
        .collect();
    let mut b = rhs.to_vec();
    for i in 0..k.saturating_sub(1) {
        // Row i: (d[i], up[i], up2[i]); row i+1: (lower[i], d[i+1], up[i+1]).
        if lower[i].abs() > d[i].abs() {
            // Swap rows i and i+1.
            let (r0, r1, r2) = (lower[i], d[i + 1], up[i + 1]);
            let (s0, s1, s2) = (d[i], up[i], up2[i]);
            d[i] = r0;
            up[i] = r1;
            up2[i] = r2;
            lower[i] = s0;
            d[i + 1] = s1;
            up[i + 1] = s2;
            b.swap(i, i + 1);
        }
        let piv = if d[i] == 0.0 { f64::MIN_POSITIVE } else { d[i] };
        let f = lower[i] / piv;
        d[i + 1] -= f * up[i];
        if i + 1 < k {
            up[i + 1] -= f * up2[i];
        }
        b[i + 1] -= f * b[i];
    }
    let mut y = vec![0.0; k];
    for i in (0..k).rev() {
        let mut s = b[i];
        if i + 1 < k {
            s -= up[i] * y[i + 1];
        }
        if i + 2 < k {
            s -= up2[i] * y[i + 2];
        }
        let piv = if d[i] == 0.0 { f64::MIN_POSITIVE } else { d[i] };
        y[i] = s / piv;
    }
    y
}

/// What a conjugate-gradient solve reached.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CgResult {
    /// Iterations taken.
    pub iterations: usize,
    /// Final relative residual `||b - M x|| / ||b||` (recomputed from `x`).
    pub relative_residual: f64,
}

/// Solves `M x = b` for a symmetric positive definite sparse `M` by conjugate gradients
/// to the relative residual `rtol`, within `max_iterations`. `Err` with the residual
/// reached when it does not converge (or `M` is not positive definite).
pub fn conjugate_gradient(
    m: &SparseMatrix,
    b: &[f64],
    rtol: f64,
    max_iterations: usize,
) -> (Vec<f64>, Result<CgResult, CgResult>) {
    let n = m.n();
    let mut x = vec![0.0; n];
    let mut r = b.to_vec();
    let mut p = r.clone();
    let mut ap = vec![0.0; n];
    let nb = norm2(b).sqrt().max(f64::MIN_POSITIVE);
    let mut rr = norm2(&r);
    let mut it = 0;
    while it < max_iterations && rr.sqrt() > rtol * nb {
        ap.iter_mut().for_each(|v| *v = 0.0);
        m.mul_add(1.0, &p, &mut ap);
        let pap: f64 = p.iter().zip(&ap).map(|(a, b)| a * b).sum();
        if !(pap > 0.0) {
            break;
        }
        let step = rr / pap;
        for i in 0..n {
            x[i] += step * p[i];
            r[i] -= step * ap[i];
        }
        let rr_new = norm2(&r);
        let f = rr_new / rr;
        for i in 0..n {
            p[i] = r[i] + f * p[i];
        }
        rr = rr_new;
        it += 1;
    }
    // The true residual, not the recurrence's.
    let mut res = b.to_vec();
    m.mul_add(-1.0, &x, &mut res);
    let out = CgResult {
        iterations: it,
        relative_residual: norm2(&res).sqrt() / nb,
    };
    let ok = out.relative_residual <= 10.0 * rtol;
    (x, if ok { Ok(out) } else { Err(out) })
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
    fn sparse_product_of_a_dense_matrix_matches_nalgebra() {
        // Sizes on both the unrolled and the general path.
        for n in [1, 3, 5, 8, 9, 13] {
            let m = DMatrix::from_fn(n, n, |i, j| {
                (i as f64 + 1.0) * 0.3 - (j as f64) * 0.7 + ((i * j) % 3) as f64
            });
            let x: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.4).collect();
            let mut out = vec![1.0; n];
            csr(&m).mul_add(2.0, &x, &mut out);
            let expect = DVector::from_element(n, 1.0) + 2.0 * &m * DVector::from_row_slice(&x);
            for i in 0..n {
                assert!((out[i] - expect[i]).abs() < 1e-12, "n = {n}");
            }
        }
    }
}
