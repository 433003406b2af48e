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
        // inf and NaN are numbers too: the message says why they are refused.
        let what = if v.is_finite() {
            "a positive number"
        } else {
            "a finite positive number"
        };
        Err(Error::invalid(field, v, what))
    }
}

pub(super) fn non_negative(field: &str, v: f64) -> Result<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        let what = if v.is_finite() {
            "a number >= 0"
        } else {
            "a finite number >= 0"
        };
        Err(Error::invalid(field, v, what))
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
            crate::number::number(v),
            "a number whose square is finite (|value| < 1.3×10¹⁵⁴): the bounds use its square",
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
            format!("a vector of norm {}", crate::number::number(norm)),
            "values whose norm squared is finite (||v|| < 1.3×10¹⁵⁴): the bounds and ||d|| use it",
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The field an `Error::Invalid` names.
    fn field_of(e: Error) -> String {
        match e {
            Error::Invalid { field, .. } => field,
            other => panic!("expected Error::Invalid, got {other:?}"),
        }
    }

    #[test]
    fn ranges_reject_nan_and_the_boundary() {
        assert!(positive("p", 0.0).is_err());
        assert!(positive("p", f64::NAN).is_err());
        assert_eq!(positive("p", 2.5).unwrap(), 2.5);
        assert_eq!(non_negative("n", 0.0).unwrap(), 0.0);
        assert!(non_negative("n", -1e-300).is_err());
        assert!(finite("f", f64::INFINITY).is_err());
    }

    #[test]
    fn vector_names_the_agent_of_a_bad_value() {
        assert!(vector("v", &[1.0, 2.0], 3).is_err());
        let e = vector("v", &[1.0, f64::NAN, 3.0], 3).unwrap_err();
        assert_eq!(field_of(e), "v[1] (agent 2)");
        assert_eq!(vector("v", &[1.0, 2.0], 2).unwrap(), vec![1.0, 2.0]);
    }

    #[test]
    fn matrix_is_read_by_rows_and_needs_its_shape() {
        let m = matrix("m", &[vec![1.0, 2.0], vec![3.0, 4.0]], 2).unwrap();
        assert_eq!(m[(0, 1)], 2.0);
        assert_eq!(m[(1, 0)], 3.0);
        assert!(matrix("m", &[vec![1.0, 2.0], vec![3.0]], 2).is_err());
        let e = matrix("m", &[vec![1.0, 2.0], vec![f64::NAN, 4.0]], 2).unwrap_err();
        assert_eq!(field_of(e), "m[1][0] (row 2, column 1)");
    }

    #[test]
    fn squares_must_stay_finite() {
        // f64::MAX is about 1.797e308: 1e154 squared fits, 2e154 squared does not.
        assert_eq!(square_finite("s", 1e154).unwrap(), 1e154);
        assert!(square_finite("s", -2e154).is_err());
        assert!(norm_square_finite("d", &[3.0, 4.0]).is_ok());
        // Each entry squares finitely, the sum of the squares (2e308) does not.
        assert!(norm_square_finite("d", &[1e154, 1e154]).is_err());
    }

    #[test]
    fn unused_fails_only_when_present() {
        assert!(unused("k", false, "with x").is_ok());
        assert_eq!(field_of(unused("k", true, "with x").unwrap_err()), "k");
    }
}
