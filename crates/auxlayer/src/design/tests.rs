//! The paper's design quantities, the rejections with their messages, and the sparse
//! path against the dense one.

use super::dense::{pinned_system_matrix, zhang_lyapunov};
use super::quantities::LayerDesign;
use crate::graph::Graph;
use crate::linalg::MatrixNorm;
use nalgebra::{DMatrix, DVector};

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
    // Both smallest eigenvalues are 0.30900 (the paper's simulation section gives 0.48967
    // for Q_x, which cannot be: with H = A, Q_x = Q_z).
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
        msg.starts_with("design: H is not Hurwitz: it has an eigenvalue with real part 1 >= 0"),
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
    let e = LayerDesign::explicit(a.clone(), b, a.clone(), DMatrix::zeros(5, 5), a).unwrap_err();
    assert_eq!(
        e.to_string(),
        "design: K is singular (|det| = 0); it must be invertible"
    );
}

#[test]
fn sparse_mirror_equals_dense_on_the_paper_graph() {
    let (a, b) = paper_a();
    let dense = LayerDesign::mirror(a.clone(), b.clone()).unwrap();
    let sparse =
        LayerDesign::mirror_sparse(crate::linalg::csr(&a), b.iter().copied().collect()).unwrap();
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
