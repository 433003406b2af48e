//! The sparse path (`mirror` and `graph` designs above `DENSE_MAX` agents): no `n x n`
//! matrix; `A` and `H` certified symmetric negative definite on their entries, so
//! `P_x = P_z = I`, and the smallest eigenvalues and spectral norms from a capped
//! Lanczos iteration.

use super::quantities::{method, DesignKind, DesignNorms, LayerDesign, SparseDesign};
use crate::error::{Error, Result};
use crate::linalg::{
    frobenius_csr, lanczos_extremes, LanczosResult, LANCZOS_MAX_ITERATIONS, LANCZOS_MIN_RTOL,
    LANCZOS_RTOL,
};
use auxlayer_core::number::number;
use auxlayer_core::Csr;
use nalgebra::{DMatrix, DVector};
use std::sync::OnceLock;

/// `A = -(L + diag(b))` as sparse rows, from the sparse Laplacian.
pub fn pinned_system_csr(laplacian: &Csr, b: &[f64]) -> Csr {
    laplacian.add(&Csr::diagonal(b)).scaled(-1.0)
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
                "the Lanczos iteration on -{name} did not reach residual {} x ||{name}|| within {LANCZOS_MAX_ITERATIONS} iterations: last estimates lmin = {} (residual {}), lmax = {} (residual {})",
                number(LANCZOS_RTOL),
                number(last.min),
                number(last.min_residual),
                number(last.max),
                number(last.max_residual)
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
    /// `H = K = G = A` from sparse rows: no dense matrix (see [`crate::design`]).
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
                    detail: format!("the Lanczos estimate is {}, but the construction makes {name} positive definite: the matrix is too ill-conditioned for the iteration", number(l)),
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
                    "not converged within {LANCZOS_MAX_ITERATIONS} iterations: only bounds are known, 0 < lmin <= {} (positive definite by construction; the Ritz value is an upper bound; residual {})",
                    number(f * v),
                    number(f * res)
                );
            }
            format!(
                "{} bound; an eigenvalue lies within {} (relative {}) of it",
                if which == "min" {
                    "an upper"
                } else {
                    "a lower"
                },
                number(f * res),
                number(res / v.abs().max(f64::MIN_POSITIVE))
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
}
