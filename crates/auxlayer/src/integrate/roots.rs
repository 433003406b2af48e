//! [`RootIsolator`]: the first root on `[0, 1]` of a polynomial of degree <= [`DEGREE`]
//! given by samples, through its Bernstein coefficients.

use nalgebra::DMatrix;

/// Degree of the trigger polynomials along a step: quadratic in a quartic dense output.
pub const DEGREE: usize = 8;

/// Finds the first root of a polynomial of degree <= [`DEGREE`] on `[0, 1]` from its values
/// at fixed nodes, by conversion to the Bernstein basis: where all Bernstein coefficients
/// are negative the polynomial is negative (convex-hull property), so no crossing is
/// missed; intervals with one sign change are refined by Newton's method with bisection.
#[derive(Debug, Clone)]
pub struct RootIsolator {
    nodes: [f64; DEGREE + 1],
    /// The interior rows `1..DEGREE` of the inverse collocation matrix, stored by sample:
    /// `by_sample[j].0[k - 1]` is entry `(k, j)`. The end rows are not needed, the end
    /// coefficients being the end samples.
    by_sample: [Column; DEGREE + 1],
    /// `1 / (t[i + k] - t[i])` for `k = 1, 2, 3` (zero past the last node): the
    /// divided differences of a cubic through four neighbouring nodes
    /// ([`Self::refine_hint`]).
    gaps: [[f64; 3]; DEGREE],
}

/// The `DEGREE - 1` interior entries of a column of the inverse collocation matrix, and one
/// of padding (zero), aligned: a column is four aligned vector registers, each multiplied
/// straight from memory. (Seven unaligned lanes took more instructions than eight aligned
/// ones; the padding lane's products are never read.)
#[derive(Debug, Clone, Copy, Default)]
#[repr(align(16))]
struct Column([f64; DEGREE]);

impl Default for RootIsolator {
    fn default() -> Self {
        Self::new()
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

impl RootIsolator {
    /// Chebyshev–Lobatto nodes on `[0, 1]` and the inverse Bernstein collocation matrix.
    pub fn new() -> Self {
        let m = DEGREE;
        let mut nodes = [0.0; DEGREE + 1];
        for (j, node) in nodes.iter_mut().enumerate() {
            *node = 0.5 * (1.0 - (std::f64::consts::PI * j as f64 / m as f64).cos());
        }
        nodes[0] = 0.0;
        nodes[m] = 1.0;
        let v = DMatrix::from_fn(m + 1, m + 1, |j, k| {
            binomial(m, k) * nodes[j].powi(k as i32) * (1.0 - nodes[j]).powi((m - k) as i32)
        });
        let inv = v
            .try_inverse()
            .expect("Bernstein collocation matrix is invertible");
        let mut by_sample = [Column::default(); DEGREE + 1];
        for (j, column) in by_sample.iter_mut().enumerate() {
            for (k, e) in column.0.iter_mut().enumerate().take(DEGREE - 1) {
                *e = inv[(k + 1, j)];
            }
        }
        let gaps = std::array::from_fn(|i| {
            std::array::from_fn(|k| {
                if i + k < DEGREE {
                    1.0 / (nodes[i + k + 1] - nodes[i])
                } else {
                    0.0
                }
            })
        });
        RootIsolator {
            nodes,
            by_sample,
            gaps,
        }
    }

    /// The sample nodes in `[0, 1]` (first 0, last 1).
    pub fn nodes(&self) -> &[f64; DEGREE + 1] {
        &self.nodes
    }

    /// Bernstein coefficients of the polynomial through `samples` at [`Self::nodes`].
    ///
    /// Each interior coefficient `k` is the sum of `m[k][j] * samples[j]` over `j` in
    /// ascending order, the first product being the start (a sum started from `-0.0`, as
    /// `Iterator::sum` does, gives the same bits: `-0.0 + p == p` for every `p`). The
    /// matrix is stored by sample, so the interior coefficients are accumulated side by
    /// side, a column at a time (as vector lanes); the end coefficients are the end
    /// samples themselves.
    #[inline]
    pub fn bernstein(&self, samples: &[f64; DEGREE + 1]) -> [f64; DEGREE + 1] {
        let mut acc = [0.0; DEGREE];
        for (a, &m) in acc.iter_mut().zip(&self.by_sample[0].0) {
            *a = m * samples[0];
        }
        for (column, &s) in self.by_sample[1..].iter().zip(&samples[1..]) {
            for (a, &m) in acc.iter_mut().zip(&column.0) {
                *a += m * s;
            }
        }
        let mut b = [0.0; DEGREE + 1];
        b[0] = samples[0];
        b[1..DEGREE].copy_from_slice(&acc[..DEGREE - 1]);
        b[DEGREE] = samples[DEGREE];
        b
    }

    /// A lower bound of the first root, without locating it: `None` when the polynomial
    /// is negative on `[0, 1]` (every Bernstein coefficient negative), `Some(0)` when it
    /// starts at or above zero, else `-b_0 / s` with `s` the largest slope from the first
    /// coefficient to another (the polynomial lies below `b_0 + s theta`).
    pub fn root_lower_bound(&self, samples: &[f64; DEGREE + 1]) -> Option<f64> {
        if samples[0] >= 0.0 {
            return Some(0.0);
        }
        Self::lower_bound_of(&self.bernstein(samples))
    }

    /// Whether the polynomial with Bernstein coefficients `b` can be `>= 0` somewhere
    /// on `[0, 1]` (not every coefficient negative): exactly when
    /// [`Self::lower_bound_of`] is `Some`.
    #[inline]
    pub fn may_cross(b: &[f64; DEGREE + 1]) -> bool {
        !b.iter().all(|&c| c < 0.0)
    }

    /// [`Self::root_lower_bound`] from the Bernstein coefficients ([`Self::bernstein`]).
    pub fn lower_bound_of(b: &[f64; DEGREE + 1]) -> Option<f64> {
        if b[0] >= 0.0 {
            return Some(0.0);
        }
        if b.iter().all(|&c| c < 0.0) {
            return None;
        }
        // The largest slope by compare-and-select, `if v > m { v } else { m }`: the same
        // number as `f64::max` (a NaN slope is skipped by both, and no slope is `-0`:
        // `b[k] - b[0]` is `+0` when they are equal).
        // Dividing by 1, 2, 4 or 8 is multiplying by its exact inverse (the same number):
        // four divisions fewer.
        const INV: [f64; DEGREE + 1] = [0.0, 1.0, 0.5, 0.0, 0.25, 0.0, 0.0, 0.0, 0.125];
        let slope = (1..=DEGREE)
            .map(|k| {
                let v = (b[k] - b[0]) * DEGREE as f64;
                if k.is_power_of_two() {
                    v * INV[k]
                } else {
                    v / k as f64
                }
            })
            .fold(f64::NEG_INFINITY, |m, v| if v > m { v } else { m });
        Some((-b[0] / slope).clamp(0.0, 1.0))
    }

    /// The smallest `theta` in `[0, 1]` where the polynomial is `>= 0`, if any, to within a
    /// few units in the last place.
    pub fn first_root(&self, samples: &[f64; DEGREE + 1]) -> Option<f64> {
        if samples[0] >= 0.0 {
            return Some(0.0);
        }
        self.first_root_of(samples, &self.bernstein(samples))
    }

    /// [`Self::first_root`] with the samples' Bernstein coefficients `b` already taken
    /// ([`Self::bernstein`]), so that a caller who screened them ([`Self::may_cross`],
    /// [`Self::lower_bound_of`]) does not convert twice.
    pub fn first_root_of(&self, samples: &[f64; DEGREE + 1], b: &[f64; DEGREE + 1]) -> Option<f64> {
        if samples[0] >= 0.0 {
            return Some(0.0);
        }
        if b.iter().all(|&c| c < 0.0) {
            return None;
        }
        // A starting guess for Newton: from the secant between the first pair of samples
        // that changes sign, the root of the cubic through the four samples around it (a
        // crossing between nodes has no such pair; then the secant of the end values is
        // used). On the paper scenario the guess is close enough for one pass of Newton's
        // method on the whole polynomial in nine roots of ten; from the secant alone it
        // took three.
        let hint = (1..=DEGREE).find(|&j| samples[j] >= 0.0).map(|j| {
            let (t0, t1) = (self.nodes[j - 1], self.nodes[j]);
            let (s0, s1) = (samples[j - 1], samples[j]);
            if s0 < 0.0 && s1 > s0 {
                let secant = t0 + (t1 - t0) * (-s0 / (s1 - s0));
                self.refine_hint(samples, j, secant)
            } else {
                t1
            }
        });
        search(b, 0.0, 1.0, 0, hint)
    }

    /// A starting guess for Newton's method on the whole polynomial: the root of the cubic
    /// through the four samples around the first sign change (between nodes `j - 1` and
    /// `j`), by two Newton steps from `secant`. A guess outside `[t[j - 1], t[j]]`, or not
    /// finite, gives `secant` back; the search that uses it is safeguarded either way.
    #[inline]
    fn refine_hint(&self, samples: &[f64; DEGREE + 1], j: usize, secant: f64) -> f64 {
        let a = j.saturating_sub(2).min(DEGREE - 3);
        let t = &self.nodes[a..a + 4];
        let g = &samples[a..a + 4];
        let r = &self.gaps;
        // Divided differences of the cubic in Newton form.
        let d01 = (g[1] - g[0]) * r[a][0];
        let d12 = (g[2] - g[1]) * r[a + 1][0];
        let d23 = (g[3] - g[2]) * r[a + 2][0];
        let d012 = (d12 - d01) * r[a][1];
        let d123 = (d23 - d12) * r[a + 1][1];
        let d0123 = (d123 - d012) * r[a][2];
        let mut x = secant;
        for _ in 0..2 {
            let (u0, u1, u2) = (x - t[0], x - t[1], x - t[2]);
            let q2 = d012 + u2 * d0123;
            let q1 = d01 + u1 * q2;
            let p = g[0] + u0 * q1;
            let dp = q1 + u0 * (q2 + u1 * d0123);
            x -= p / dp;
        }
        if x >= self.nodes[j - 1] && x <= self.nodes[j] {
            x
        } else {
            secant
        }
    }
}

fn split(c: &[f64; DEGREE + 1]) -> ([f64; DEGREE + 1], [f64; DEGREE + 1]) {
    let mut w = *c;
    let mut left = [0.0; DEGREE + 1];
    let mut right = [0.0; DEGREE + 1];
    left[0] = w[0];
    right[DEGREE] = w[DEGREE];
    for r in 1..=DEGREE {
        for i in 0..=DEGREE - r {
            w[i] = 0.5 * (w[i] + w[i + 1]);
        }
        left[r] = w[0];
        right[DEGREE - r] = w[DEGREE - r];
    }
    (left, right)
}

fn search(c: &[f64; DEGREE + 1], lo: f64, hi: f64, depth: u32, hint: Option<f64>) -> Option<f64> {
    if c[0] >= 0.0 {
        return Some(lo);
    }
    if c.iter().all(|&v| v < 0.0) {
        return None;
    }
    let variations = c
        .windows(2)
        .filter(|w| (w[0] < 0.0) != (w[1] < 0.0))
        .count();
    if variations == 1 {
        // c[0] < 0 and a single change of sign: exactly one root, c[DEGREE] >= 0.
        return Some(lo + (hi - lo) * newton_bisect(c, hint.map(|h| (h - lo) / (hi - lo))));
    }
    if depth >= 52 {
        return Some(hi);
    }
    let mid = 0.5 * (lo + hi);
    let (l, r) = split(c);
    search(&l, lo, mid, depth + 1, None).or_else(|| search(&r, mid, hi, depth + 1, None))
}

/// Value and derivative of a Bernstein polynomial at `s` (the reference loop's).
#[cfg(test)]
fn value_and_slope(c: &[f64; DEGREE + 1], s: f64) -> (f64, f64) {
    let (f, df, _) = value_slope_curvature(c, s);
    (f, df)
}

/// Value, derivative and second derivative of a Bernstein polynomial at `s` (one de
/// Casteljau pass; `f'' = DEGREE (DEGREE - 1) (w_2 - 2 w_1 + w_0)` at the level before
/// the last two).
///
/// Each level is computed from a copy of the one before, over all `DEGREE` entries: its
/// entries do not depend on each other, so a level runs as a few vector operations. The
/// entries a level needs (`0..=DEGREE - r`) are the same numbers as in the triangle
/// computed in place; those past it are convex combinations of the coefficients (finite,
/// never read for the result).
#[inline]
fn value_slope_curvature(c: &[f64; DEGREE + 1], s: f64) -> (f64, f64, f64) {
    let t = 1.0 - s;
    let mut w = *c;
    for _ in 1..DEGREE - 1 {
        let prev = w;
        for i in 0..DEGREE {
            w[i] = t * prev[i] + s * prev[i + 1];
        }
    }
    let d2f = (DEGREE * (DEGREE - 1)) as f64 * (w[2] - 2.0 * w[1] + w[0]);
    let prev = w;
    for i in 0..DEGREE {
        w[i] = t * prev[i] + s * prev[i + 1];
    }
    (t * w[0] + s * w[1], DEGREE as f64 * (w[1] - w[0]), d2f)
}

/// Root of a Bernstein polynomial on [0, 1] with `f(0) < 0 <= f(1)` by Newton's method
/// safeguarded with bisection (the bracket always holds the root).
fn newton_bisect(c: &[f64; DEGREE + 1], hint: Option<f64>) -> f64 {
    let (mut a, mut b) = (0.0_f64, 1.0_f64);
    let (fa, fb) = (c[0], c[DEGREE]);
    let secant = if fb > fa { -fa / (fb - fa) } else { 0.5 };
    let mut s = hint.filter(|h| *h > 0.0 && *h < 1.0).unwrap_or(secant);
    // Below this the polynomial's value is rounding noise (a few ulps of its coefficients).
    // The largest magnitude taken as `if a > m { a } else { m }`: the same number as
    // `m.max(a)` from `m = 0` (a NaN is skipped by both, and no magnitude is `-0`), in one
    // compare-and-select each instead of `f64::max`'s NaN handling.
    let largest = c.iter().fold(0.0_f64, |m, v| {
        let a = v.abs();
        if a > m {
            a
        } else {
            m
        }
    });
    let noise = 16.0 * f64::EPSILON * largest;
    for _ in 0..60 {
        let (f, df, d2f) = value_slope_curvature(c, s);
        if f.abs() <= noise {
            return s;
        }
        if f > 0.0 {
            b = s;
        } else {
            a = s;
        }
        let step = f / df;
        if step.abs() <= 1e-14 {
            return s - step;
        }
        let mut next = s - step;
        let newton = next > a && next < b;
        if !newton {
            next = 0.5 * (a + b);
        }
        if b - a <= 1e-15 {
            return next;
        }
        // After a small Newton step the value is about `f'' step^2 / 2` (the step
        // removed the linear term): when that is below half the noise level, the next
        // pass would find `|f(next)| <= noise` and return `next`, so it is returned
        // without that pass. The higher terms are below a quarter of the noise level
        // only for steps up to about 1.6e-6 (the cubic one is at most
        // `2688 max|c| |step|^3 / 6`), so larger steps (near an inflection, where `f''`
        // vanishes) always take the pass.
        if newton && step.abs() <= 1e-6 && (d2f * step * step).abs() <= noise {
            return next;
        }
        s = next;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::testing::{same_bits, Rng};

    #[test]
    fn root_isolator_finds_first_root_and_misses_none() {
        let iso = RootIsolator::new();
        let sample = |p: &dyn Fn(f64) -> f64| {
            let mut s = [0.0; DEGREE + 1];
            for (v, &th) in s.iter_mut().zip(iso.nodes()) {
                *v = p(th);
            }
            s
        };
        // Two roots at 0.3 and 0.35, both inside the step, negative at both ends.
        let p = |t: f64| -(t - 0.3) * (t - 0.35) * (1.0 + t * t);
        let r = iso.first_root(&sample(&p)).unwrap();
        assert!((r - 0.3).abs() < 1e-12, "{r}");
        assert!(p(r).abs() < 1e-15);
        // Never non-negative.
        let q = |t: f64| -1e-3 - (t - 0.5) * (t - 0.5);
        assert_eq!(iso.first_root(&sample(&q)), None);
        // A single crossing at 0.7 with a degree-8 polynomial.
        let w = |t: f64| (t - 0.7) * (1.0 + t.powi(7));
        let r = iso.first_root(&sample(&w)).unwrap();
        assert!((r - 0.7).abs() < 1e-12, "{r}");
    }
    #[test]
    fn root_lower_bound_is_a_bound_and_exact_on_a_line() {
        let iso = RootIsolator::new();
        let sample = |p: &dyn Fn(f64) -> f64| {
            let mut s = [0.0; DEGREE + 1];
            for (v, &th) in s.iter_mut().zip(iso.nodes()) {
                *v = p(th);
            }
            s
        };
        // A line through 0.4: every Bernstein slope is the line's, the bound is the root.
        let line = |t: f64| 2.5 * (t - 0.4);
        let b = iso.root_lower_bound(&sample(&line)).unwrap();
        assert!((b - 0.4).abs() < 1e-12, "{b}");
        // Curved: below the first root, and not far below it.
        let w = |t: f64| (t - 0.7) * (1.0 + t.powi(7));
        let b = iso.root_lower_bound(&sample(&w)).unwrap();
        assert!(b <= 0.7 && b > 0.2, "{b}");
        assert_eq!(
            iso.root_lower_bound(&sample(&|t: f64| t - 1e-3 + 1.0)),
            Some(0.0)
        );
        assert_eq!(iso.root_lower_bound(&sample(&|t: f64| -1.0 - t)), None);
    }

    #[test]
    fn bernstein_is_the_row_sums_bit_for_bit() {
        let iso = RootIsolator::new();
        // The full inverse collocation matrix, rebuilt as `RootIsolator::new` builds it.
        let nodes = *iso.nodes();
        let v = DMatrix::from_fn(DEGREE + 1, DEGREE + 1, |j, k| {
            binomial(DEGREE, k)
                * nodes[j].powi(k as i32)
                * (1.0 - nodes[j]).powi((DEGREE - k) as i32)
        });
        let inv = v.try_inverse().unwrap();
        let mut rng = Rng(12345);
        for _ in 0..2000 {
            let samples: [f64; DEGREE + 1] = std::array::from_fn(|_| rng.value());
            let mut b = [0.0; DEGREE + 1];
            for (k, bk) in b.iter_mut().enumerate() {
                *bk = (0..=DEGREE).map(|j| inv[(k, j)] * samples[j]).sum();
            }
            b[0] = samples[0];
            b[DEGREE] = samples[DEGREE];
            assert!(same_bits(&iso.bernstein(&samples), &b), "{samples:?}");
        }
    }

    /// Root finding as it was written: `f64::max` for the noise level, and a last pass
    /// that confirms `|f(next)| <= noise` where the code under test stops on the
    /// predicted value `f'' step^2 / 2`.
    fn newton_bisect_reference(c: &[f64; DEGREE + 1], hint: Option<f64>) -> f64 {
        let (mut a, mut b) = (0.0_f64, 1.0_f64);
        let (fa, fb) = (c[0], c[DEGREE]);
        let secant = if fb > fa { -fa / (fb - fa) } else { 0.5 };
        let mut s = hint.filter(|h| *h > 0.0 && *h < 1.0).unwrap_or(secant);
        let noise = 16.0 * f64::EPSILON * c.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for _ in 0..60 {
            let (f, df) = value_and_slope(c, s);
            if f.abs() <= noise {
                return s;
            }
            if f > 0.0 {
                b = s;
            } else {
                a = s;
            }
            let step = f / df;
            if step.abs() <= 1e-14 {
                return s - step;
            }
            let mut next = s - step;
            if !(next > a && next < b) {
                next = 0.5 * (a + b);
            }
            if b - a <= 1e-15 {
                return next;
            }
            s = next;
        }
        s
    }

    /// The secant between the samples around the first sign change, and the sign change's
    /// node index (as `first_root_of` takes them).
    fn secant_hint(iso: &RootIsolator, s: &[f64; DEGREE + 1]) -> (usize, f64) {
        let j = (1..=DEGREE).find(|&j| s[j] >= 0.0).expect("a sign change");
        let (t0, t1) = (iso.nodes[j - 1], iso.nodes[j]);
        (j, t0 + (t1 - t0) * (-s[j - 1] / (s[j] - s[j - 1])))
    }

    #[test]
    fn the_refined_hint_is_the_root_of_a_cubic() {
        // Cubics with one root in [0, 1], increasing there, curved both ways: the refined
        // hint (two Newton steps on the cubic through four samples, which is the cubic
        // itself) is far closer to the root than the secant it starts from. (Two steps
        // from a secant off by e leave about (f'' / 2 f')^3 e^4: here below 1e-6, and
        // below e / 1000.)
        let iso = RootIsolator::new();
        let mut rng = Rng(4242);
        let mut checked = 0;
        for _ in 0..2000 {
            let r = 0.02 + 0.96 * rng.next();
            let (b, c) = (2.0 * rng.next() - 1.0, 0.5 * rng.next() - 0.25);
            let p = |t: f64| (t - r) * (1.0 + b * (t - r) + c * (t - r) * (t - r));
            if (0..=100).any(|k| {
                let t = k as f64 / 100.0;
                1.0 + 2.0 * b * (t - r) + 3.0 * c * (t - r) * (t - r) <= 0.1
            }) {
                continue; // not clearly increasing on [0, 1]
            }
            let s = iso.nodes().map(p);
            let (j, secant) = secant_hint(&iso, &s);
            let hint = iso.refine_hint(&s, j, secant);
            assert!(hint >= iso.nodes[j - 1] && hint <= iso.nodes[j]);
            let (e_sec, e_hint) = ((secant - r).abs(), (hint - r).abs());
            assert!(
                e_hint <= 1e-6 && e_hint <= 1e-3 * e_sec.max(1e-9),
                "root {r}: secant off by {e_sec:e}, hint by {e_hint:e}"
            );
            checked += 1;
        }
        assert!(checked > 1000, "{checked}");
    }

    #[test]
    fn the_refined_hint_is_two_newton_steps_on_the_cubic_through_the_four_samples() {
        // An independent reference: the cubic through nodes a..=a + 3 around the sign
        // change in Lagrange form (a = j - 2, kept inside the nodes), two Newton steps on
        // it from the secant, the gap's fallback. Smooth polynomials of degree 6 with one
        // root, so that the four nodes taken decide the cubic.
        let iso = RootIsolator::new();
        let mut rng = Rng(2024);
        let t = iso.nodes;
        let mut checked = 0;
        for _ in 0..2000 {
            let r = 0.01 + 0.98 * rng.next();
            let (b, c, d) = (
                rng.next() - 0.5,
                2.0 * rng.next() - 1.0,
                4.0 * rng.next() - 2.0,
            );
            let f = |x: f64| {
                let u = x - r;
                u * (1.0 + b * u + c * u.powi(3) + d * u.powi(5))
            };
            let s = t.map(f);
            let Some(j) = (1..=DEGREE).find(|&j| s[j] >= 0.0) else {
                continue;
            };
            if !(s[j - 1] < 0.0 && s[j] > s[j - 1]) {
                continue;
            }
            let (_, secant) = secant_hint(&iso, &s);
            let a = j.saturating_sub(2).min(DEGREE - 3);
            let lagrange = |x: f64| {
                let (mut p, mut dp) = (0.0, 0.0);
                for i in a..a + 4 {
                    let others: Vec<usize> = (a..a + 4).filter(|&k| k != i).collect();
                    let den: f64 = others.iter().map(|&k| t[i] - t[k]).product();
                    let num: f64 = others.iter().map(|&k| x - t[k]).product();
                    let dnum: f64 = others
                        .iter()
                        .map(|&m| {
                            others
                                .iter()
                                .filter(|&&k| k != m)
                                .map(|&k| x - t[k])
                                .product::<f64>()
                        })
                        .sum();
                    p += s[i] * num / den;
                    dp += s[i] * dnum / den;
                }
                (p, dp)
            };
            let mut x = secant;
            for _ in 0..2 {
                let (p, dp) = lagrange(x);
                x -= p / dp;
            }
            let reference = if x >= t[j - 1] && x <= t[j] {
                x
            } else {
                secant
            };
            let hint = iso.refine_hint(&s, j, secant);
            assert!(
                (hint - reference).abs() <= 1e-12,
                "root {r}, gap {j}: hint {hint}, reference {reference}"
            );
            checked += 1;
        }
        assert!(checked > 1500, "{checked}");
    }

    #[test]
    fn the_refined_hint_stays_in_its_gap_and_moves_the_root_by_rounding_only() {
        // Random samples with a sign change, some with special values: the hint never
        // leaves the gap of the sign change, and the root found from it is the root found
        // from the secant to within the polynomial's rounding (the search is safeguarded:
        // the hint only decides where Newton's method starts).
        let iso = RootIsolator::new();
        let mut rng = Rng(99);
        let mut specials = [f64::NAN, f64::INFINITY, -f64::INFINITY, -0.0, 0.0]
            .into_iter()
            .cycle();
        let mut special_in_window = 0;
        for round in 0..3000 {
            let mut s: [f64; DEGREE + 1] = std::array::from_fn(|_| rng.value());
            s[0] = -s[0].abs() - 1e-3;
            s[DEGREE] = s[DEGREE].abs() + 1e-3;
            let (j, secant) = secant_hint(&iso, &s);
            if !(s[j - 1] < 0.0 && s[j] > s[j - 1]) {
                continue; // first_root_of takes the node itself, not a secant
            }
            if round % 3 == 0 {
                // A special value among the cubic's four samples, away from the two that
                // bracket the sign change (which the secant is taken from).
                let a = j.saturating_sub(2).min(DEGREE - 3);
                if let Some(k) = (a..a + 4).find(|&k| k != j - 1 && k != j) {
                    s[k] = specials.next().expect("cycled");
                    special_in_window += 1;
                }
            }
            let hint = iso.refine_hint(&s, j, secant);
            assert!(
                hint >= iso.nodes[j - 1] && hint <= iso.nodes[j],
                "{hint} outside gap {j} of {s:?}"
            );
            let b = iso.bernstein(&s);
            if b.iter().any(|v| !v.is_finite()) {
                continue;
            }
            let variations = b
                .windows(2)
                .filter(|w| (w[0] < 0.0) != (w[1] < 0.0))
                .count();
            if variations != 1 {
                continue; // bisected before Newton's method, without the hint
            }
            let (from_hint, from_secant) = (
                newton_bisect(&b, Some(hint)),
                newton_bisect(&b, Some(secant)),
            );
            let largest = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let value = |x: f64| value_slope_curvature(&b, x).0.abs();
            assert!(
                value(from_hint) <= 64.0 * f64::EPSILON * largest
                    || (from_hint - from_secant).abs() <= 1e-12,
                "{s:?}: {from_hint} vs {from_secant}"
            );
        }
        assert!(special_in_window > 500, "{special_in_window}");
    }

    #[test]
    fn newton_near_an_inflection_takes_its_confirming_pass() {
        // f'' vanishes at s = 0.5, where the first Newton step (0.1) is large: the
        // predicted value f'' step^2 / 2 is rounding only, and the step must not be
        // taken as the root.
        let f = |s: f64| (s - 0.5).powi(3) + 0.01 * (s - 0.5) + 0.001;
        let iso = RootIsolator::new();
        let b = iso.bernstein(&iso.nodes().map(f));
        let (mut lo, mut hi) = (0.0_f64, 0.5_f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let r = newton_bisect(&b, Some(0.5));
        assert!((r - hi).abs() < 1e-12, "root {r}, expected {hi}");
    }

    #[test]
    fn root_search_matches_f64_max_bit_for_bit() {
        let mut rng = Rng(777);
        let mut specials = [f64::NAN, f64::INFINITY, -f64::INFINITY, -0.0, 0.0].into_iter();
        for round in 0..3000 {
            // Negative first, one or more changes of sign after; now and then a special value.
            let mut c: [f64; DEGREE + 1] = std::array::from_fn(|_| rng.value());
            c[0] = -c[0].abs() - 1e-3;
            c[DEGREE] = c[DEGREE].abs();
            if round % 7 == 0 {
                let k = 1 + (rng.next() * (DEGREE - 1) as f64) as usize;
                c[k] = specials.next().unwrap_or(c[k]);
            }
            let hint = Some(rng.next());
            let (x, y) = (newton_bisect(&c, hint), newton_bisect_reference(&c, hint));
            assert_eq!(x.to_bits(), y.to_bits(), "{c:?}");
            let reference = if c.iter().all(|&v| v < 0.0) {
                None
            } else {
                let slope = (1..=DEGREE)
                    .map(|k| (c[k] - c[0]) * DEGREE as f64 / k as f64)
                    .fold(f64::NEG_INFINITY, f64::max);
                Some((-c[0] / slope).clamp(0.0, 1.0))
            };
            let bound = RootIsolator::lower_bound_of(&c);
            assert_eq!(
                bound.map(f64::to_bits),
                reference.map(f64::to_bits),
                "{c:?}"
            );
        }
    }
}
