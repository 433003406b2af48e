//! The per-agent held-input updates of [`ConsensusLaw`] against dense products, on
//! non-symmetric `K` and `G` (on a symmetric matrix a row and a column are the same, so
//! reading the wrong one goes unnoticed there).

use auxlayer_core::{ConsensusLaw, Csr};

const N: usize = 4;

/// Dense row-major `n x n` matrices with no symmetry: `K` upper and `G` lower triangular
/// with a few extra entries (their transposes have a different sparsity pattern).
fn matrices() -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    #[rustfmt::skip]
    let a = vec![
        -2.0,  1.0,  0.0,  0.0,
         1.0, -2.0,  1.0,  0.0,
         0.0,  1.0, -2.0,  1.0,
         0.0,  0.0,  1.0, -1.0,
    ];
    #[rustfmt::skip]
    let k = vec![
        -2.0,  1.0,  0.5,  0.0,
         0.0, -3.0,  0.0,  2.0,
         0.0,  0.0, -1.0,  0.7,
         0.0,  0.0,  0.0, -1.5,
    ];
    #[rustfmt::skip]
    let g = vec![
        -1.5,  0.0,  0.0,  0.0,
         0.7, -2.0,  0.0,  0.0,
         0.3,  0.4, -1.0,  0.0,
         0.0,  1.2,  0.0, -2.5,
    ];
    (a, k, g)
}

const B: [f64; N] = [1.0, 0.0, 0.0, 0.0];
const BETA: f64 = 1.3;
const X0: f64 = 0.8;

fn law() -> ConsensusLaw {
    let (a, k, g) = matrices();
    ConsensusLaw::new(
        Csr::from_row_major(N, &a),
        Csr::from_row_major(N, &a),
        Csr::from_row_major(N, &k),
        Csr::from_row_major(N, &g),
        B.to_vec(),
        BETA,
        X0,
    )
}

/// `beta M v + b x0` (sign `+1`, for `cx`) or `-beta M v + beta (M 1) x0` (sign `-1`, for
/// `cz`), dense, written from the law's formulas.
fn dense(m: &[f64], v: &[f64], physical: bool) -> Vec<f64> {
    (0..N)
        .map(|i| {
            let mv: f64 = (0..N).map(|j| m[i * N + j] * v[j]).sum();
            if physical {
                BETA * mv + B[i] * X0
            } else {
                let row_sum: f64 = (0..N).map(|j| m[i * N + j]).sum();
                -BETA * mv + BETA * row_sum * X0
            }
        })
        .collect()
}

fn assert_close(what: &str, got: &[f64], want: &[f64]) {
    for i in 0..N {
        assert!(
            (got[i] - want[i]).abs() < 1e-12,
            "{what}: entry {i}: per-agent update {got:?}, dense product {want:?}"
        );
    }
}

/// Catches a per-agent update of `cx = beta K zbar + b x0` (or of `cz`) that reads row
/// `j` of `K` (or `G`) instead of column `j`: after each single-agent change the held
/// inputs must equal the dense product with the new held vector, and the count of
/// touched entries must be the entries of column `j`.
#[test]
fn per_agent_updates_use_column_j_of_non_symmetric_k_and_g() {
    let (_, k, g) = matrices();
    let law = law();
    let mut zbar = vec![0.5, -1.0, 2.0, 0.25];
    let mut cx = vec![0.0; N];
    law.held_physical(&zbar, &mut cx);
    assert_close("cx initially", &cx, &dense(&k, &zbar, true));
    let mut xbar = vec![1.0, 3.0, -0.5, 2.0];
    let mut cz = vec![0.0; N];
    law.held_auxiliary(&xbar, &mut cz);
    assert_close("cz initially", &cz, &dense(&g, &xbar, false));
    // Every agent in turn, twice, with values that differ from the held ones.
    for step in 0..2 * N {
        let j = step % N;
        let new = 1.0 + 0.75 * step as f64 - j as f64;
        let touched = law.update_held_physical(j, zbar[j], new, &mut cx);
        zbar[j] = new;
        assert_close(
            &format!("cx after zbar[{j}] = {new}"),
            &cx,
            &dense(&k, &zbar, true),
        );
        let col_k = (0..N).filter(|&i| k[i * N + j] != 0.0).count();
        assert_eq!(touched, col_k, "entries of column {j} of K");

        let new = -2.0 + 0.5 * step as f64 + j as f64;
        let touched = law.update_held_auxiliary(j, xbar[j], new, &mut cz);
        xbar[j] = new;
        assert_close(
            &format!("cz after xbar[{j}] = {new}"),
            &cz,
            &dense(&g, &xbar, false),
        );
        let col_g = (0..N).filter(|&i| g[i * N + j] != 0.0).count();
        assert_eq!(touched, col_g, "entries of column {j} of G");
    }
}
