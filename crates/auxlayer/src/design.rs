//! The layer design: the physical matrix `A = -(L_x + B)`, the auxiliary-layer matrices
//! `H, K, G`, the vector `D = G 1`, the Lyapunov matrices of Zhang et al. and the
//! quantities the theorems use (SPEC sections 1 and 3).
//!
//! Two paths compute the same quantities:
//!
//! - **dense** (up to [`DENSE_MAX`] agents, and every `explicit` design): nalgebra's
//!   decompositions, each with an iteration cap (a matrix they cannot handle ends in
//!   [`Error::Undecided`], never a hang); a symmetric matrix goes to the symmetric
//!   eigensolver; `K` and `G` are checked invertible before any eigenvalue is computed;
//! - **sparse** (`mirror` and `graph` designs above [`DENSE_MAX`] agents): no `n x n`
//!   dense matrix is allocated. `A = -(L_x + B)` and `H = -(L_z + W)` are symmetric
//!   negative definite by construction (irreducibly diagonally dominant, checked on
//!   their entries in O(nnz)), hence Hurwitz and invertible, and `-A`, `-H` are
//!   nonsingular M-matrices: `zeta = A^-1 1` has no zero entry and `chi = A^-T 1 = zeta`,
//!   so Zhang's `P_x = P_z = I` exactly. `lmin(Q_x) = 2 lmin(-A)` and the spectral
//!   norms `||K||_2 = lmax(-K)` come from the Lanczos iteration (capped; the residual is
//!   reported); Frobenius norms are computed exactly from the entries.
//!
//! Every design states how each quantity was obtained ([`LayerDesign::methods`]).

use crate::error::{Error, Result};
use crate::linalg::{
    frobenius_csr, frobenius_dense, is_symmetric, lanczos_extremes, min_sym_eigenvalue, ones,
    spectral_abscissa, spectral_dense, LanczosResult, MatrixNorm, DENSE_MAX_ITERATIONS,
    LANCZOS_MAX_ITERATIONS, LANCZOS_MIN_RTOL, LANCZOS_RTOL,
};
use auxlayer_core::Csr;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::sync::OnceLock;

/// Relative tolerance of the Lemma 1 check `||K^T P_x - P_z G|| <= tol * ||K^T P_x||`.
pub const LEMMA1_TOLERANCE: f64 = 1e-9;

/// Largest number of agents whose design is built with dense matrices; `mirror` and
/// `graph` designs above it are built sparse (see the module documentation).
pub const DENSE_MAX: usize = 500;

/// How the auxiliary layer was designed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum DesignKind {
    /// `H = K = G = A` (the paper's simulation).
    Mirror,
    /// `H = -(L_z + W)`, `K = H`, `G = P_z^-1 K^T P_x`.
    Graph,
    /// `H`, `K`, `G` given.
    Explicit,
}

/// How one design quantity was obtained, and how accurate it is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Method {
    /// The quantity, e.g. `lmin(Q_x)` or `A Hurwitz`.
    pub quantity: String,
    /// The method, e.g. `symmetric eigensolver` or `Lanczos, 412 iterations`.
    pub method: String,
    /// Its accuracy, e.g. `exact to rounding` or `residual 3.1e-12`.
    pub accuracy: String,
}

fn method(quantity: &str, how: impl Into<String>, accuracy: impl Into<String>) -> Method {
    Method {
        quantity: quantity.to_string(),
        method: how.into(),
        accuracy: accuracy.into(),
    }
}

/// The design as sparse rows: what the simulator and the attack use, at every size.
#[derive(Debug, Clone)]
pub struct SparseDesign {
    /// `A = -(L_x + B)`.
    pub a: Csr,
    /// `H`.
    pub h: Csr,
    /// `K`.
    pub k: Csr,
    /// `G`.
    pub g: Csr,
    /// Diagonal of `P_x`.
    pub px: Vec<f64>,
    /// Diagonal of `P_z`.
    pub pz: Vec<f64>,
}

/// A validated two-layer design with every derived quantity.
///
/// The dense matrices (`a`, `h`, `k`, `g`, `px`, `pz`, `qx`, `qz`) are kept up to
/// [`DENSE_MAX`] agents; above it they are empty (`0 x 0`) and [`LayerDesign::sparse`]
/// holds the design ([`LayerDesign::is_sparse`]). `b`, `d` and the scalars exist at
/// every size.
#[derive(Debug, Clone)]
pub struct LayerDesign {
    /// How it was built.
    pub kind: DesignKind,
    /// `A = -(L_x + B)` (dense; empty when sparse).
    pub a: DMatrix<f64>,
    /// Pinning vector `b` (1 where an agent hears the leader).
    pub b: DVector<f64>,
    /// Auxiliary-layer matrix `H` (dense; empty when sparse).
    pub h: DMatrix<f64>,
    /// Auxiliary-to-physical coupling `K` (dense; empty when sparse).
    pub k: DMatrix<f64>,
    /// Physical-to-auxiliary coupling `G` (dense; empty when sparse).
    pub g: DMatrix<f64>,
    /// `D = G 1`.
    pub d: DVector<f64>,
    /// `P_x = diag(chi_i / zeta_i)` for `A` (dense; empty when sparse).
    pub px: DMatrix<f64>,
    /// `P_z`, the same construction for `H` (dense; empty when sparse).
    pub pz: DMatrix<f64>,
    /// `Q_x = -(P_x A + A^T P_x)` (dense; empty when sparse).
    pub qx: DMatrix<f64>,
    /// `Q_z = -(P_z H + H^T P_z)` (dense; empty when sparse).
    pub qz: DMatrix<f64>,
    /// Smallest eigenvalue of `Q_x`.
    pub lmin_qx: f64,
    /// Smallest eigenvalue of `Q_z`.
    pub lmin_qz: f64,
    /// `||K^T P_x - P_z G||_F`.
    pub lemma1_residual: f64,
    /// `Some((lower, upper))` when `lmin(Q_x)`, `lmin(Q_z)` are known only within bounds
    /// (sparse path, the Lanczos iteration not converged within its cap): `lmin_qx`,
    /// `lmin_qz` are then the upper bounds (Ritz values) and the lower bound is 0 (the
    /// matrices are positive definite by construction). `None`: known to the accuracy in
    /// [`LayerDesign::methods`].
    pub lmin_bounds: Option<[(f64, f64); 2]>,
    /// The design as sparse rows (at every size).
    pub sparse: SparseDesign,
    /// Largest real part of the eigenvalues of `A`, `H`, `K`, `G`, where computed
    /// (`None`: Hurwitz by construction, see [`LayerDesign::methods`]).
    pub spectral_abscissa: Vec<(String, Option<f64>)>,
    /// How each quantity was obtained (the norms' method is added by
    /// [`LayerDesign::methods`]).
    methods: Vec<Method>,
    frobenius: DesignNorms,
    /// Spectral norms: computed with the design when sparse, on first use when dense.
    spectral: OnceLock<std::result::Result<DesignNorms, String>>,
    spectral_method: OnceLock<Method>,
    n: usize,
    is_sparse: bool,
}

/// The matrix norms the triggers need, in one norm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignNorms {
    /// `||P_x||`.
    pub px: f64,
    /// `||P_x K||`.
    pub px_k: f64,
    /// `||P_z G||`.
    pub pz_g: f64,
}

/// `A = -(L + diag(b))`.
pub fn pinned_system_matrix(laplacian: &DMatrix<f64>, b: &DVector<f64>) -> DMatrix<f64> {
    -(laplacian + DMatrix::from_diagonal(b))
}

/// `A = -(L + diag(b))` as sparse rows, from the sparse Laplacian.
pub fn pinned_system_csr(laplacian: &Csr, b: &[f64]) -> Csr {
    laplacian.add(&Csr::diagonal(b)).scaled(-1.0)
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
                    "chi_{i1} / zeta_{i1} = {c:.6e} / {z:.6e} = {r:.6e}; the construction of Zhang et al. needs every ratio positive",
                    i1 = i + 1,
                    c = chi[i],
                    z = zeta[i]
                ),
            });
        }
        p[(i, i)] = r;
    }
    Ok(p)
}

/// Checks that `-m` is symmetric, irreducibly diagonally dominant with a positive
/// diagonal and non-positive off-diagonal entries (so `m` is symmetric negative definite:
/// Hurwitz, invertible, and `-m` a nonsingular M-matrix). O(nnz).
fn certify_negative_definite(name: &str, m: &Csr) -> Result<String> {
    let n = m.n();
    let fail = |why: String| {
        Error::Undecided {
        what: format!("whether {name} is Hurwitz without eigenvalues"),
        detail: format!("{why}; the sparse path certifies only -(L + W) with a connected graph and some w_i > 0"),
    }
    };
    if !m.is_symmetric() {
        return Err(fail(format!("{name} is not symmetric")));
    }
    let mut strict = false;
    for i in 0..n {
        let mut diag = 0.0;
        let mut off = 0.0;
        for (j, v) in m.row(i) {
            if j == i {
                diag = -v;
            } else if v < 0.0 {
                return Err(fail(format!(
                    "{name}[{i1}][{j1}] = {v} < 0",
                    i1 = i + 1,
                    j1 = j + 1
                )));
            } else {
                off += v;
            }
        }
        if !(diag >= off) || !diag.is_finite() {
            return Err(fail(format!(
                "row {} of -{name} is not diagonally dominant",
                i + 1
            )));
        }
        strict |= diag > off;
    }
    if !strict {
        return Err(fail(format!(
            "no row of -{name} is strictly dominant (no pinned agent)"
        )));
    }
    // Irreducible: the pattern is connected.
    let mut seen = vec![false; n];
    let mut stack = vec![0usize];
    seen[0] = true;
    let mut count = 1;
    while let Some(i) = stack.pop() {
        for (j, _) in m.row(i) {
            if !seen[j] {
                seen[j] = true;
                count += 1;
                stack.push(j);
            }
        }
    }
    if count < n {
        return Err(fail(format!("the graph of {name} is not connected")));
    }
    Ok(format!(
        "{name} = -(L + W) is symmetric with -{name} irreducibly diagonally dominant (connected graph, a pinned agent), so {name} is symmetric negative definite: Hurwitz and invertible"
    ))
}

/// The extreme eigenvalues of the symmetric positive definite `-m` (Lanczos) and whether
/// the smallest converged (when only the largest did, the smallest Ritz value is an upper
/// bound); [`Error::Undecided`] when not even the largest converged.
fn lanczos_of_negated(name: &str, m: &Csr) -> Result<(LanczosResult, bool)> {
    let neg = m.scaled(-1.0);
    match lanczos_extremes(&neg, LANCZOS_MAX_ITERATIONS) {
        Ok(r) => Ok((r, true)),
        Err(last) if last.max_residual <= LANCZOS_RTOL * last.max.abs() => Ok((last, false)),
        Err(last) => Err(Error::Undecided {
            what: format!("||{name}||_2 to the stated accuracy"),
            detail: format!(
                "the Lanczos iteration on -{name} did not reach residual {LANCZOS_RTOL:.0e} x ||{name}|| within {LANCZOS_MAX_ITERATIONS} iterations: last estimates lmin = {:.6e} (residual {:.1e}), lmax = {:.6e} (residual {:.1e})",
                last.min, last.min_residual, last.max, last.max_residual
            ),
        }),
    }
}

fn lanczos_text(r: &LanczosResult) -> String {
    if r.invariant {
        format!(
            "Lanczos, {} iterations (invariant Krylov space)",
            r.iterations
        )
    } else {
        format!("Lanczos, {} iterations (seeded start)", r.iterations)
    }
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
                    detail: format!("its smallest eigenvalue is {l:.6e}; the Lyapunov argument needs it positive definite"),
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

    /// `H = K = G = A` from sparse rows: no dense matrix (see the module documentation).
    pub fn mirror_sparse(a: Csr, b: Vec<f64>) -> Result<Self> {
        Self::build_sparse(DesignKind::Mirror, a.clone(), b, a)
    }

    /// `H = -(L_z + W)`, `K = G = H` (Zhang's `P_x = P_z = I` for these symmetric
    /// matrices, so `G = P_z^-1 K^T P_x = H`) from sparse rows.
    pub fn graph_sparse(a: Csr, b: Vec<f64>, h: Csr) -> Result<Self> {
        Self::build_sparse(DesignKind::Graph, a, b, h)
    }

    fn build_sparse(kind: DesignKind, a: Csr, b: Vec<f64>, h: Csr) -> Result<Self> {
        let n = a.n();
        let mut methods = Vec::new();
        let why_a = certify_negative_definite("A", &a)?;
        let same = kind == DesignKind::Mirror || h == a;
        let why_h = if same {
            why_a
                .replace("A = -(L + W)", "H = A")
                .replace("so A", "so H")
        } else {
            certify_negative_definite("H", &h)?
        };
        methods.push(method(
            "A Hurwitz",
            format!("by construction: {why_a}"),
            "exact",
        ));
        methods.push(method(
            "H Hurwitz",
            format!("by construction: {why_h}"),
            "exact",
        ));
        methods.push(method(
            "K, G Hurwitz and invertible",
            "by construction: K = G = H",
            "exact",
        ));
        methods.push(method(
            "P_x, P_z",
            "by construction: A and H are symmetric, so chi = M^-T 1 = M^-1 1 = zeta, and -M is a nonsingular M-matrix, so zeta has no zero entry: P = diag(chi_i / zeta_i) = I",
            "exact",
        ));
        let (la, conv_a) = lanczos_of_negated("A", &a)?;
        let (lh, conv_h) = if same {
            (la, conv_a)
        } else {
            lanczos_of_negated("H", &h)?
        };
        let converged = conv_a && conv_h;
        let lmin_qx = 2.0 * la.min;
        let lmin_qz = 2.0 * lh.min;
        for (name, l) in [("Q_x", lmin_qx), ("Q_z", lmin_qz)] {
            if !(l > 0.0 && l.is_finite()) {
                return Err(Error::Undecided {
                    what: format!("lmin({name})"),
                    detail: format!("the Lanczos estimate is {l:.6e}, but the construction makes {name} positive definite: the matrix is too ill-conditioned for the iteration"),
                });
            }
        }
        // `which = "min"`: lmin(Q) = 2 lmin(-M), so the residual doubles; "max": ||M||_2.
        let acc = |r: &LanczosResult, which: &str| {
            let (v, res, f) = if which == "min" {
                (r.min, r.min_residual, 2.0)
            } else {
                (r.max, r.max_residual, 1.0)
            };
            let conv = if which == "min" {
                res <= LANCZOS_RTOL * r.max.abs()
                    && res <= (LANCZOS_MIN_RTOL * v.abs()).max(1e-13 * r.max.abs())
            } else {
                true
            };
            if !conv {
                return format!(
                    "not converged within {LANCZOS_MAX_ITERATIONS} iterations: only bounds are known, 0 < lmin <= {:.6e} (positive definite by construction; the Ritz value is an upper bound; residual {:.1e})",
                    f * v,
                    f * res
                );
            }
            format!(
                "{} bound; an eigenvalue lies within {:.1e} (relative {:.1e}) of it",
                if which == "min" {
                    "an upper"
                } else {
                    "a lower"
                },
                f * res,
                res / v.abs().max(f64::MIN_POSITIVE)
            )
        };
        methods.push(method(
            "lmin(Q_x) = 2 lmin(-A)",
            format!(
                "{} on -A (Q_x = -(A + A^T) = -2A, positive definite by construction)",
                lanczos_text(&la)
            ),
            acc(&la, "min"),
        ));
        methods.push(method(
            "lmin(Q_z) = 2 lmin(-H)",
            if same {
                "the same as lmin(Q_x) (H = A)".to_string()
            } else {
                format!("{} on -H", lanczos_text(&lh))
            },
            acc(&lh, "min"),
        ));
        let (k, g) = (h.clone(), h.clone());
        let lemma1_residual = 0.0; // K^T P_x - P_z G = H^T - H = 0 for the symmetric H.
        methods.push(method(
            "Lemma 1",
            "by construction: K^T P_x = H^T = H = P_z G",
            "exact",
        ));
        let frobenius = DesignNorms {
            px: (n as f64).sqrt(),
            px_k: frobenius_csr(&k),
            pz_g: frobenius_csr(&g),
        };
        let spectral = DesignNorms {
            px: 1.0,
            px_k: lh.max,
            pz_g: lh.max,
        };
        let spectral_method = method(
            "||P_x||_2 = 1, ||P_x K||_2 = ||P_z G||_2 = lmax(-H)",
            format!("{} on -H (symmetric positive definite)", lanczos_text(&lh)),
            acc(&lh, "max"),
        );
        let d: Vec<f64> = (0..n).map(|i| g.row(i).map(|(_, v)| v).sum()).collect();
        let empty = DMatrix::zeros(0, 0);
        Ok(LayerDesign {
            kind,
            a: empty.clone(),
            b: DVector::from_vec(b),
            h: empty.clone(),
            k: empty.clone(),
            g: empty.clone(),
            d: DVector::from_vec(d),
            px: empty.clone(),
            pz: empty.clone(),
            qx: empty.clone(),
            qz: empty,
            lmin_qx,
            lmin_qz,
            lemma1_residual,
            lmin_bounds: (!converged).then_some([(0.0, lmin_qx), (0.0, lmin_qz)]),
            sparse: SparseDesign {
                a,
                h,
                k,
                g,
                px: vec![1.0; n],
                pz: vec![1.0; n],
            },
            spectral_abscissa: ["A", "H", "K", "G"]
                .iter()
                .map(|m| (m.to_string(), None))
                .collect(),
            methods,
            frobenius,
            spectral: OnceLock::from(Ok(spectral)),
            spectral_method: OnceLock::from(spectral_method),
            n,
            is_sparse: true,
        })
    }

    /// Number of agents.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether there are no agents (never for a validated design).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Whether the design was built sparse (the dense fields are then empty).
    pub fn is_sparse(&self) -> bool {
        self.is_sparse
    }

    /// The norms the trigger thresholds use. The dense spectral norms are computed on
    /// first use (SVD with an iteration cap); [`Error::Undecided`] when it fails.
    pub fn try_norms(&self, norm: MatrixNorm) -> Result<DesignNorms> {
        match norm {
            MatrixNorm::Frobenius => Ok(self.frobenius),
            MatrixNorm::Spectral => self
                .spectral
                .get_or_init(|| {
                    let of = |name: &str, m: &DMatrix<f64>| {
                        spectral_dense(m).ok_or_else(|| {
                            format!("the SVD of {name} did not converge within {DENSE_MAX_ITERATIONS} iterations")
                        })
                    };
                    let r = (|| {
                        Ok(DesignNorms {
                            px: of("P_x", &self.px)?,
                            px_k: of("P_x K", &(&self.px * &self.k))?,
                            pz_g: of("P_z G", &(&self.pz * &self.g))?,
                        })
                    })();
                    let _ = self.spectral_method.set(method(
                        "||P_x||_2, ||P_x K||_2, ||P_z G||_2",
                        "largest singular value, SVD (dense)",
                        "exact to rounding",
                    ));
                    r
                })
                .clone()
                .map_err(|detail| Error::Undecided {
                    what: "the spectral norms of the design".into(),
                    detail,
                }),
        }
    }

    /// The norms the trigger thresholds use; panics when [`LayerDesign::try_norms`]
    /// fails (a validated scenario has called it already).
    pub fn norms(&self, norm: MatrixNorm) -> DesignNorms {
        self.try_norms(norm)
            .unwrap_or_else(|e| panic!("design norms: {e}"))
    }

    /// How every quantity was obtained, with the norms in `norm`.
    pub fn methods(&self, norm: MatrixNorm) -> Vec<Method> {
        let mut out = self.methods.clone();
        match norm {
            MatrixNorm::Frobenius => out.push(method(
                "||P_x||_F, ||P_x K||_F, ||P_z G||_F",
                if self.is_sparse {
                    "from the entries (sparse; P_x = P_z = I, ||P_x||_F = sqrt(N))"
                } else {
                    "from the entries (dense)"
                },
                "exact to rounding (scaled against overflow)",
            )),
            MatrixNorm::Spectral => {
                let _ = self.try_norms(norm);
                if let Some(m) = self.spectral_method.get() {
                    out.push(m.clone());
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;

    fn paper_a() -> (DMatrix<f64>, DVector<f64>) {
        let g = Graph::from_edges(5, &[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4]], "e").unwrap();
        let b = DVector::from_row_slice(&[1., 0., 0., 0., 0.]);
        (pinned_system_matrix(&g.laplacian(), &b), b)
    }

    #[test]
    fn paper_mirror_design_quantities() {
        let (a, b) = paper_a();
        let d = LayerDesign::mirror(a, b).unwrap();
        // P_x = P_z = I for a symmetric A.
        assert!((&d.px - DMatrix::identity(5, 5)).norm() < 1e-12);
        // D = A 1 = -b.
        assert_eq!(d.d.as_slice(), &[-1.0, 0.0, 0.0, 0.0, 0.0]);
        // Both smallest eigenvalues are 0.30900 (SPEC 8: the paper's 0.48967 for Q_x is inconsistent).
        assert!((d.lmin_qx - 0.30900).abs() < 5e-6, "{}", d.lmin_qx);
        assert!((d.lmin_qz - d.lmin_qx).abs() < 1e-12);
        assert_eq!(d.lemma1_residual, 0.0);
    }

    #[test]
    fn graph_design_satisfies_lemma1_by_construction() {
        let (a, b) = paper_a();
        let lz = Graph::generate(&crate::graph::Generator::Ring { agents: 5 }, "g")
            .unwrap()
            .laplacian();
        let w = DVector::from_row_slice(&[0.5, 0., 0., 1.0, 0.]);
        let d = LayerDesign::graph(a, b, &lz, &w).unwrap();
        assert!(d.lemma1_residual < 1e-12);
    }

    #[test]
    fn rejects_non_hurwitz_h() {
        let (a, b) = paper_a();
        let h = DMatrix::identity(5, 5);
        let e = LayerDesign::explicit(a.clone(), b, h, a.clone(), a).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.starts_with(
                "design: H is not Hurwitz: it has an eigenvalue with real part 1.000000e0"
            ),
            "{msg}"
        );
    }

    #[test]
    fn rejects_lemma1_violation_with_numbers() {
        let (a, b) = paper_a();
        let k = a.clone();
        let g = &a * 2.0;
        let e = LayerDesign::explicit(a.clone(), b, a, k, g).unwrap_err();
        assert!(
            e.to_string().starts_with(
                "design: Lemma 1 fails for auxiliary.K and auxiliary.G: ||K^T P_x - P_z G||_F = "
            ),
            "{e}"
        );
    }

    #[test]
    fn rejects_non_positive_lyapunov_ratio() {
        // Hurwitz but with A^-1 1 of mixed signs: P of Zhang et al. is not positive.
        let h = DMatrix::from_row_slice(2, 2, &[-1.0, -3.0, 0.0, -1.0]);
        let e = zhang_lyapunov("H", &h).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("design: P from H is not positive: chi_"),
            "{e}"
        );
    }

    #[test]
    fn a_zero_k_is_not_invertible_before_any_eigenvalue() {
        let (a, b) = paper_a();
        let e =
            LayerDesign::explicit(a.clone(), b, a.clone(), DMatrix::zeros(5, 5), a).unwrap_err();
        assert_eq!(
            e.to_string(),
            "design: K is singular (|det| = 0.000e0); it must be invertible"
        );
    }

    #[test]
    fn sparse_mirror_equals_dense_on_the_paper_graph() {
        let (a, b) = paper_a();
        let dense = LayerDesign::mirror(a.clone(), b.clone()).unwrap();
        let sparse =
            LayerDesign::mirror_sparse(crate::linalg::csr(&a), b.iter().copied().collect())
                .unwrap();
        assert!(sparse.is_sparse() && !dense.is_sparse());
        assert!((sparse.lmin_qx - dense.lmin_qx).abs() < 1e-9 * dense.lmin_qx);
        for norm in [MatrixNorm::Frobenius, MatrixNorm::Spectral] {
            let (s, d) = (sparse.norms(norm), dense.norms(norm));
            for (x, y) in [(s.px, d.px), (s.px_k, d.px_k), (s.pz_g, d.pz_g)] {
                assert!((x - y).abs() <= 1e-9 * y, "{norm:?}: {x} vs {y}");
            }
        }
        assert_eq!(sparse.d.as_slice(), dense.d.as_slice());
    }
}
