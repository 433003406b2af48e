//! The layer design: the physical matrix `A = -(L_x + B)`, the auxiliary-layer matrices
//! `H, K, G`, the vector `D = G 1`, the Lyapunov matrices of Zhang et al. and the
//! quantities the theorems use (the paper's Section II: `[sys_single_vector]`,
//! `[system_init]`, `[lyap_matrix]` and Lemma 1, `[condition_matrices]`).
//!
//! Two paths compute the same quantities:
//!
//! - **dense** (up to [`DENSE_MAX`] agents, and every `explicit` design): nalgebra's
//!   decompositions, each with an iteration cap (a matrix they cannot handle ends in
//!   [`crate::Error::Undecided`], never a hang); a symmetric matrix goes to the symmetric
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

mod dense;
mod quantities;
mod sparse;
#[cfg(test)]
mod tests;

pub use dense::{pinned_system_matrix, zhang_lyapunov};
pub use quantities::{
    DesignKind, DesignNorms, LayerDesign, Method, SparseDesign, DENSE_MAX, LEMMA1_TOLERANCE,
};
pub use sparse::pinned_system_csr;
