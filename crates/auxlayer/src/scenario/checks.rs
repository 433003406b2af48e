//! The checks every section's validation uses: finite, positive and sized values, and
//! values whose squares the theory can take.

use crate::error::{Error, Result};
use nalgebra::DMatrix;

pub(super) fn finite(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(field, v, "a finite number"))
    }
}

pub(super) fn positive(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::invalid(field, v, "a positive number"))
    }
}

pub(super) fn non_negative(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(Error::invalid(field, v, "a number >= 0"))
    }
}

pub(super) fn vector(field: &str, v: &[f64], n: usize) -> Result<Vec<f64>> {
    if v.len() != n {
        return Err(Error::invalid(
            field,
            format!("{v:?}"),
            format!("{n} values, one per agent (got {})", v.len()),
        ));
    }
    for (i, &x) in v.iter().enumerate() {
        finite(&format!("{field}[{i}] (agent {})", i + 1), x)?;
    }
    Ok(v.to_vec())
}

pub(super) fn matrix(field: &str, rows: &[Vec<f64>], n: usize) -> Result<DMatrix<f64>> {
    if rows.len() != n || rows.iter().any(|r| r.len() != n) {
        let shape = format!(
            "{} rows of lengths {:?}",
            rows.len(),
            rows.iter().map(Vec::len).collect::<Vec<_>>()
        );
        return Err(Error::invalid(
            field,
            shape,
            format!("a {n} x {n} matrix (a list of {n} rows)"),
        ));
    }
    let mut m = DMatrix::zeros(n, n);
    for (i, r) in rows.iter().enumerate() {
        for (j, &v) in r.iter().enumerate() {
            m[(i, j)] = finite(
                &format!("{field}[{i}][{j}] (row {}, column {})", i + 1, j + 1),
                v,
            )?;
        }
    }
    Ok(m)
}

pub(super) fn unused(field: &str, present: bool, when: &str) -> Result<()> {
    if present {
        Err(Error::invalid(
            field,
            "(given)",
            format!("only used {when}; remove it"),
        ))
    } else {
        Ok(())
    }
}

/// Fails unless `v^2` is finite: the theory squares every attack value and bound.
pub(super) fn square_finite(field: &str, v: f64) -> Result<f64> {
    let v = finite(field, v)?;
    if (v * v).is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(
            field,
            format!("{v:e}"),
            "a number whose square is finite (|value| < 1.3e154): the bounds use its square",
        ))
    }
}

/// Fails unless the vector's squared norm is finite (computed without overflow).
pub(super) fn norm_square_finite(field: &str, v: &[f64]) -> Result<()> {
    let norm = crate::linalg::scaled_norm(v);
    if (norm * norm).is_finite() {
        Ok(())
    } else {
        Err(Error::invalid(
            field,
            format!("a vector of norm {norm:.3e}"),
            "values whose norm squared is finite (||v|| < 1.3e154): the bounds and ||d|| use it",
        ))
    }
}
