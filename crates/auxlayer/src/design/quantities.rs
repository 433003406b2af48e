//! What a design holds, whichever path built it: [`LayerDesign`] with its sparse rows
//! ([`SparseDesign`]), its norms ([`DesignNorms`], the spectral ones of a dense design
//! computed on first use) and how each quantity was obtained ([`Method`]).

use crate::error::{Error, Result};
use crate::linalg::{spectral_dense, MatrixNorm, DENSE_MAX_ITERATIONS};
use auxlayer_core::Csr;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::sync::OnceLock;

/// Relative tolerance of the Lemma 1 check `||K^T P_x - P_z G|| <= tol * ||K^T P_x||`.
pub const LEMMA1_TOLERANCE: f64 = 1e-9;

/// Largest number of agents whose design is built with dense matrices; `mirror` and
/// `graph` designs above it are built sparse (see [`crate::design`]).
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

pub(super) fn method(
    quantity: &str,
    how: impl Into<String>,
    accuracy: impl Into<String>,
) -> Method {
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

/// The SVD of a design matrix did not converge (its name), cached with the norms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SvdNotConverged {
    matrix: &'static str,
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
    pub(super) methods: Vec<Method>,
    pub(super) frobenius: DesignNorms,
    /// Spectral norms: computed with the design when sparse, on first use when dense.
    pub(super) spectral: OnceLock<std::result::Result<DesignNorms, SvdNotConverged>>,
    pub(super) spectral_method: OnceLock<Method>,
    pub(super) n: usize,
    pub(super) is_sparse: bool,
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

impl LayerDesign {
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
                    let of = |matrix: &'static str, m: &DMatrix<f64>| {
                        spectral_dense(m).ok_or(SvdNotConverged { matrix })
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
                .map_err(|e| Error::Undecided {
                    what: "the spectral norms of the design".into(),
                    detail: format!(
                        "the SVD of {} did not converge within {DENSE_MAX_ITERATIONS} iterations",
                        e.matrix
                    ),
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
