//! The dense path (up to `DENSE_MAX` agents, and every `explicit` design): nalgebra's
//! decompositions, each with an iteration cap; `K` and `G` checked invertible before any
//! eigenvalue.

use super::quantities::{
    method, DesignKind, DesignNorms, LayerDesign, SparseDesign, LEMMA1_TOLERANCE,
};
use crate::error::{Error, Result};
use crate::linalg::{
    frobenius_dense, is_symmetric, min_sym_eigenvalue, ones, spectral_abscissa,
    DENSE_MAX_ITERATIONS,
};
use nalgebra::{DMatrix, DVector};
use std::sync::OnceLock;

/// `A = -(L + diag(b))`.
pub fn pinned_system_matrix(laplacian: &DMatrix<f64>, b: &DVector<f64>) -> DMatrix<f64> {
    -(laplacian + DMatrix::from_diagonal(b))
}

fn require_hurwitz(name: &str, m: &DMatrix<f64>) -> Result<f64> {
    let (max_real, eigenvalues) = spectral_abscissa(m).map_err(|solver| Error::Undecided {
        what: format!("whether {name} is Hurwitz"),
        detail: format!(
            "{solver} did not converge within {DENSE_MAX_ITERATIONS} iterations on this {n} x {n} matrix",
            n = m.nrows()
        ),
    })?;
    if max_real < 0.0 {
        Ok(max_real)
    } else {
        Err(Error::NotHurwitz {
            matrix: name.to_string(),
            max_real,
            eigenvalues,
        })
    }
}

/// Fails with [`Error::Singular`] unless `m` is numerically invertible: LU with partial
/// pivoting, every pivot larger than `n eps` times the largest (no eigenvalue needed).
fn require_invertible(name: &str, m: &DMatrix<f64>) -> Result<()> {
    let n = m.nrows();
    let scale = m.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let lu = m.clone().lu();
    let u = lu.u();
    let pivots: Vec<f64> = (0..n).map(|i| u[(i, i)].abs()).collect();
    let largest = pivots.iter().copied().fold(0.0f64, f64::max);
    let smallest = pivots.iter().copied().fold(f64::INFINITY, f64::min);
    let singular = scale == 0.0
        || !scale.is_finite()
        || !(smallest > n as f64 * f64::EPSILON * largest)
        || !smallest.is_finite();
    if singular {
        Err(Error::Singular {
            matrix: name.to_string(),
            det: lu.determinant(),
        })
    } else {
        Ok(())
    }
}

/// The Lyapunov matrix of Zhang et al.: `zeta = M^-1 1`, `chi = M^-T 1`, `P = diag(chi_i / zeta_i)`.
/// Fails unless every ratio is positive and finite.
pub fn zhang_lyapunov(name: &str, m: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = m.nrows();
    let lu = m.clone().lu();
    let det = lu.determinant();
    let singular = || Error::Singular {
        matrix: name.to_string(),
        det,
    };
    let zeta = lu.solve(&ones(n)).ok_or_else(singular)?;
    let chi = m.transpose().lu().solve(&ones(n)).ok_or_else(singular)?;
    let mut p = DMatrix::zeros(n, n);
    for i in 0..n {
        let r = chi[i] / zeta[i];
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::NotPositive {
                matrix: format!("P from {name}"),
                detail: format!(
                    "chi_{i1} / zeta_{i1} = {c} / {z} = {r}; the construction of Zhang et al. needs every ratio positive",
                    i1 = i + 1,
                    c = crate::number::number(chi[i]),
                    z = crate::number::number(zeta[i]),
                    r = crate::number::number(r)
                ),
            });
        }
        p[(i, i)] = r;
    }
    Ok(p)
}

impl LayerDesign {
    /// `H = K = G = A`: the paper's simulation design (dense).
    pub fn mirror(a: DMatrix<f64>, b: DVector<f64>) -> Result<Self> {
        Self::build(DesignKind::Mirror, a.clone(), b, a.clone(), a.clone(), a)
    }

    /// The auxiliary layer's own graph: `H = -(L_z + W)`, `K = H`, `G = P_z^-1 K^T P_x`
    /// (so that Lemma 1 holds by construction). Dense.
    pub fn graph(
        a: DMatrix<f64>,
        b: DVector<f64>,
        lz: &DMatrix<f64>,
        w: &DVector<f64>,
    ) -> Result<Self> {
        let h = pinned_system_matrix(lz, w);
        require_hurwitz("A", &a)?;
        require_hurwitz("H", &h)?;
        let px = zhang_lyapunov("A", &a)?;
        let pz = zhang_lyapunov("H", &h)?;
        let pz_inv = DMatrix::from_diagonal(&pz.diagonal().map(|v| 1.0 / v));
        let g = pz_inv * h.transpose() * &px;
        Self::build(DesignKind::Graph, a, b, h.clone(), h, g)
    }

    /// `H`, `K`, `G` given explicitly (always dense).
    pub fn explicit(
        a: DMatrix<f64>,
        b: DVector<f64>,
        h: DMatrix<f64>,
        k: DMatrix<f64>,
        g: DMatrix<f64>,
    ) -> Result<Self> {
        Self::build(DesignKind::Explicit, a, b, h, k, g)
    }

    fn build(
        kind: DesignKind,
        a: DMatrix<f64>,
        b: DVector<f64>,
        h: DMatrix<f64>,
        k: DMatrix<f64>,
        g: DMatrix<f64>,
    ) -> Result<Self> {
        let n = a.nrows();
        // Invertibility first: a zero or singular K or G is rejected before any
        // eigenvalue is computed.
        require_invertible("K", &k)?;
        require_invertible("G", &g)?;
        let mut abscissa: Vec<(String, Option<f64>)> = Vec::new();
        let mut methods = Vec::new();
        let mut done: Vec<(&DMatrix<f64>, f64)> = Vec::new();
        for (name, m) in [("A", &a), ("H", &h), ("K", &k), ("G", &g)] {
            let value = match done.iter().find(|(d, _)| *d == m) {
                Some(&(_, v)) => v,
                None => {
                    let v = require_hurwitz(name, m)?;
                    done.push((m, v));
                    v
                }
            };
            abscissa.push((name.to_string(), Some(value)));
            methods.push(method(
                &format!("{name} Hurwitz"),
                if is_symmetric(m) {
                    "all eigenvalues, symmetric eigensolver (dense)"
                } else {
                    "all eigenvalues, Schur decomposition (dense)"
                },
                "exact to rounding",
            ));
        }
        let px = zhang_lyapunov("A", &a)?;
        let pz = zhang_lyapunov("H", &h)?;
        methods.push(method(
            "P_x, P_z",
            "Zhang's construction, zeta = M^-1 1 and chi = M^-T 1 by LU (dense)",
            "exact to rounding",
        ));
        let lhs = k.transpose() * &px;
        let lemma1_residual = frobenius_dense(&(&lhs - &pz * &g));
        let scale = frobenius_dense(&lhs).max(f64::MIN_POSITIVE);
        let tolerance = LEMMA1_TOLERANCE * scale;
        if !(lemma1_residual <= tolerance) {
            return Err(Error::Lemma1 {
                residual: lemma1_residual,
                tolerance,
                scale,
            });
        }
        let qx = -(&px * &a + a.transpose() * &px);
        let qz = -(&pz * &h + h.transpose() * &pz);
        let lmin = |name: &str, q: &DMatrix<f64>| {
            min_sym_eigenvalue(q).ok_or_else(|| Error::Undecided {
                what: format!("lmin({name})"),
                detail: format!(
                    "the symmetric eigensolver did not converge within {DENSE_MAX_ITERATIONS} iterations"
                ),
            })
        };
        let lmin_qx = lmin("Q_x", &qx)?;
        let lmin_qz = if qz == qx { lmin_qx } else { lmin("Q_z", &qz)? };
        for (name, l) in [("Q_x", lmin_qx), ("Q_z", lmin_qz)] {
            if !(l > 0.0) {
                return Err(Error::NotPositive {
                    matrix: name.to_string(),
                    detail: format!("its smallest eigenvalue is {}; the Lyapunov argument needs it positive definite", crate::number::number(l)),
                });
            }
        }
        methods.push(method(
            "lmin(Q_x), lmin(Q_z)",
            "symmetric eigensolver (dense)",
            "exact to rounding",
        ));
        let d = &g * ones(n);
        let frobenius = DesignNorms {
            px: frobenius_dense(&px),
            px_k: frobenius_dense(&(&px * &k)),
            pz_g: frobenius_dense(&(&pz * &g)),
        };
        let csr = crate::linalg::csr;
        let sparse = SparseDesign {
            a: csr(&a),
            h: csr(&h),
            k: csr(&k),
            g: csr(&g),
            px: px.diagonal().iter().copied().collect(),
            pz: pz.diagonal().iter().copied().collect(),
        };
        Ok(LayerDesign {
            kind,
            a,
            b,
            h,
            k,
            g,
            d,
            px,
            pz,
            qx,
            qz,
            lmin_qx,
            lmin_qz,
            lemma1_residual,
            lmin_bounds: None,
            sparse,
            spectral_abscissa: abscissa,
            methods,
            frobenius,
            spectral: OnceLock::new(),
            spectral_method: OnceLock::new(),
            n,
            is_sparse: false,
        })
    }
}
