//! A linear or logarithmic axis with readable ticks, used for every coordinate.

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, KeyPointWeight, Ranged};
use std::ops::Range;

use crate::number;
use auxlayer_core::number::{scientific, PLAIN_BELOW, PLAIN_FROM};

/// One axis: its range and whether it is logarithmic (base 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Axis {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

impl Axis {
    pub fn linear(lo: f64, hi: f64) -> Self {
        Axis { lo, hi, log: false }
    }

    pub fn log(lo: f64, hi: f64) -> Self {
        Axis { lo, hi, log: true }
    }

    /// Position of `v` along the axis: 0 at `lo`, 1 at `hi`; NaN when `v` cannot be shown
    /// (non-finite, or not positive on a log axis).
    pub fn frac(&self, v: f64) -> f64 {
        if !v.is_finite() {
            return f64::NAN;
        }
        if self.log {
            if v <= 0.0 {
                return f64::NAN;
            }
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// The major ticks, at most about `n` of them.
    pub fn ticks(&self, n: usize) -> Vec<f64> {
        let n = n.max(2);
        if !self.log {
            return linear_ticks(self.lo, self.hi, n);
        }
        let first = self.lo.log10().floor() as i32;
        let last = self.hi.log10().ceil() as i32;
        let within = |mults: &[f64]| -> Vec<f64> {
            let mut out = Vec::new();
            for k in first..=last {
                for &m in mults {
                    let v = m * pow10(k);
                    if v >= self.lo * (1.0 - 1e-9) && v <= self.hi * (1.0 + 1e-9) {
                        out.push(v);
                    }
                }
            }
            out
        };
        let dense = within(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
        if dense.len() < 3 {
            // Well under a decade: plain ticks read better.
            return linear_ticks(self.lo, self.hi, n.min(6));
        }
        let fits = |t: &Vec<f64>, min: usize, max: usize| t.len() >= min && t.len() <= max;
        let f125 = within(&[1.0, 2.0, 5.0]);
        let f1235 = within(&[1.0, 2.0, 3.0, 5.0]);
        let f13 = within(&[1.0, 3.0]);
        for (t, min, max) in [
            (&f125, 4, n),
            (&f1235, 4, n),
            (&dense, 3, n.min(8)),
            (&f125, 3, n),
            (&f1235, 3, n),
            (&f13, 3, n),
        ] {
            if fits(t, min, max) {
                return t.clone();
            }
        }
        // Many decades: label every one while the labels fit (about twice as many as
        // a linear axis would get), and only then every second or third.
        let powers = within(&[1.0]);
        let stride = powers.len().div_ceil(2 * n).max(1);
        powers.into_iter().step_by(stride).collect()
    }

    /// Minor grid positions.
    pub fn minor_ticks(&self, n: usize) -> Vec<f64> {
        if self.log {
            let (first, last) = (
                self.lo.log10().floor() as i32,
                self.hi.log10().ceil() as i32,
            );
            if last - first > 8 || last - first < 2 {
                return Vec::new();
            }
            let mut out = Vec::new();
            for k in first..last {
                for m in 2..10 {
                    let v = f64::from(m) * pow10(k);
                    if v >= self.lo && v <= self.hi {
                        out.push(v);
                    }
                }
            }
            out
        } else {
            let step = nice_step(self.hi - self.lo, n.max(2));
            let (mag, norm) = split_step(step);
            let minor = if (norm - 2.0).abs() < 1e-9 {
                mag * 0.5
            } else {
                step / 5.0
            };
            linear_ticks_step(self.lo, self.hi, minor)
        }
    }

    /// The text of a major tick, given how many ticks were asked for.
    pub fn format(&self, v: f64, n: usize) -> String {
        if self.log {
            // One axis reads one way: every tick plain (0.005, 0.05, 1) when all of them
            // are plain for `number`, else every tick a power of ten (10⁻⁴, 5×10⁻⁴,
            // 10⁻³), never 0.001 beside 5×10⁻⁴. Ticks are 1, 2, 3 or 5 times a power of
            // ten, so six significant digits never show.
            let plain = |t: f64| (PLAIN_FROM..PLAIN_BELOW).contains(&t.abs());
            if self.ticks(n).into_iter().all(plain) {
                number(v)
            } else {
                scientific(v)
            }
        } else {
            fmt_step(v, nice_step(self.hi - self.lo, n.max(2)))
        }
    }

    /// The texts of the major ticks (used to size label areas).
    pub fn tick_labels(&self, n: usize) -> Vec<String> {
        self.ticks(n)
            .into_iter()
            .map(|v| self.format(v, n))
            .collect()
    }
}

fn pow10(k: i32) -> f64 {
    10f64.powi(k)
}

/// Splits a nice step into its power of ten and its mantissa (1, 2 or 5).
fn split_step(step: f64) -> (f64, f64) {
    let mag = pow10(step.log10().floor() as i32);
    (mag, (step / mag).round())
}

/// A 1-2-5 step giving at most about `n` intervals over `span`.
pub(crate) fn nice_step(span: f64, n: usize) -> f64 {
    let span = if span > 0.0 && span.is_finite() {
        span
    } else {
        1.0
    };
    let raw = span / n.max(1) as f64;
    let mag = pow10(raw.log10().floor() as i32);
    let norm = raw / mag;
    let m = if norm <= 1.0 + 1e-9 {
        1.0
    } else if norm <= 2.0 + 1e-9 {
        2.0
    } else if norm <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    m * mag
}

fn linear_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    linear_ticks_step(lo, hi, nice_step(hi - lo, n))
}

fn linear_ticks_step(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    if step.is_nan() || step <= 0.0 || !lo.is_finite() || !hi.is_finite() {
        return Vec::new();
    }
    let first = (lo / step - 1e-9).ceil();
    let mut out = Vec::new();
    let mut i = 0.0;
    loop {
        let v = (first + i) * step;
        if v > hi + step * 1e-9 || out.len() > 1000 {
            break;
        }
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        i += 1.0;
    }
    out
}

/// Formats a tick value on a grid of spacing `step`.
pub(crate) fn fmt_step(v: f64, step: f64) -> String {
    // Every tick of an axis with the decimals its step needs (`0.0, 0.5, 1.0`; `0, 2.5,
    // 5.0` would read two ways): the step's power of ten, one more for 2.5 or 0.25.
    let mut decimals = (-(step.log10().floor())).max(0.0) as usize;
    let fits = |d: usize| {
        (format!("{:.*}", d.min(9), step)
            .parse::<f64>()
            .unwrap_or(step)
            - step)
            .abs()
            <= step * 1e-3
    };
    if !fits(decimals) {
        decimals += 1;
    }
    let decimals = decimals.min(9);
    if v == 0.0 || v.abs() < step * 1e-6 {
        return if (1e-4..1e6).contains(&step) {
            format!("{:.*}", decimals, 0.0)
        } else {
            "0".into()
        };
    }
    let a = v.abs();
    if !(1e-4..1e6).contains(&a) {
        let digits = (a.log10().floor() - step.log10().floor()).max(0.0) as usize;
        return fmt_exp(v, digits.min(6));
    }
    let s = format!("{:.*}", decimals, v);
    // A value off the grid (not a tick) gets the digit it needs.
    if (s.parse::<f64>().unwrap_or(v) - v).abs() > step * 1e-3 {
        return format!("{:.*}", (decimals + 1).min(9), v);
    }
    s
}

fn fmt_exp(v: f64, digits: usize) -> String {
    let s = format!("{:.*e}", digits, v);
    match s.split_once('e') {
        Some((m, e)) => format!("{}e{}", trim_zeros(m.to_string()), e),
        None => s,
    }
}

fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = self.frac(*value);
        let t = if t.is_finite() {
            t.clamp(-10.0, 10.0)
        } else {
            0.0
        };
        limit.0 + (t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        match hint.weight() {
            KeyPointWeight::Bold => self.ticks(hint.max_num_points()),
            KeyPointWeight::Any => {
                if hint.max_num_points() <= hint.bold_points() {
                    self.ticks(hint.max_num_points())
                } else {
                    self.minor_ticks(hint.bold_points())
                }
            }
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

/// Fits a range to data values: a small margin, a padded range for constant data, and a
/// default when there is nothing to fit.
pub(crate) fn fit_range(lo: f64, hi: f64, log: bool, margin: bool) -> (f64, f64) {
    if log {
        if !(lo > 0.0 && hi.is_finite() && lo.is_finite()) {
            return (1.0, 10.0);
        }
        if hi / lo < 1.000_001 {
            return (lo / 2.0, hi * 2.0);
        }
        if margin {
            let f = (hi / lo).powf(0.05);
            (lo / f, hi * f)
        } else {
            (lo, hi)
        }
    } else {
        if !(lo.is_finite() && hi.is_finite()) {
            return (0.0, 1.0);
        }
        let span = hi - lo;
        if span <= 1e-12 * lo.abs().max(hi.abs()) || span <= f64::MIN_POSITIVE {
            let pad = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
            return (lo - pad, hi + pad);
        }
        if margin {
            (lo - span * 0.05, hi + span * 0.05)
        } else {
            (lo, hi)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_are_nice() {
        let a = Axis::linear(0.0, 10.0);
        assert_eq!(a.ticks(5), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(a.format(4.0, 5), "4");
        let b = Axis::linear(-0.013, 0.021);
        let t = b.ticks(6);
        assert!(t.len() >= 3 && t.len() <= 8, "{t:?}");
        assert_eq!(b.format(0.005, 6), "0.005");
    }

    #[test]
    fn log_ticks_are_written_by_number() {
        let a = Axis::log(1.0, 1e6);
        assert_eq!(a.ticks(8), vec![1.0, 10.0, 100.0, 1e3, 1e4, 1e5, 1e6]);
        // 10⁴ and beyond are powers of ten, so the whole axis is.
        assert_eq!(
            a.tick_labels(8),
            ["10⁰", "10¹", "10²", "10³", "10⁴", "10⁵", "10⁶"]
        );
        let b = Axis::log(2.0, 8.0);
        assert!(b.ticks(8).len() >= 3, "{:?}", b.ticks(8));
        let c = Axis::log(150.0, 3200.0);
        assert_eq!(c.ticks(8), vec![200.0, 500.0, 1000.0, 2000.0]);
        assert_eq!(c.format(2000.0, 8), "2000");
        assert!(a.minor_ticks(8).contains(&20.0));
    }

    #[test]
    fn every_log_axis_follows_one_rule() {
        // The robots' physical events (0.004 to 0.06) and auxiliary events (3e-5 to 0.04),
        // a distributed run's events reaching 1, Fig. 7's eleven decades, Fig. 4's
        // intervals and Fig. 5's event counts: an axis whose ticks are all plain for
        // `number` reads plain, any other reads in powers of ten throughout (never
        // 0.001 beside 5×10⁻⁴, or 3000 beside 10⁴).
        for (lo, hi, want) in [
            (0.0035, 0.06, &["0.005", "0.01", "0.02", "0.05"][..]),
            (3e-5, 0.04, &["10⁻⁴", "10⁻³", "10⁻²"][..]),
            (2e-3, 1.2, &["0.01", "0.1", "1"][..]),
            (3e-13, 0.2, &["10⁻¹²", "10⁻⁴", "10⁻³", "10⁻¹"][..]),
            (8e-5, 2e-3, &["10⁻⁴", "5×10⁻⁴", "10⁻³"][..]),
            (2500.0, 2e4, &["5×10³", "10⁴"][..]),
        ] {
            let a = Axis::log(lo, hi);
            let ticks = a.ticks(8);
            let labels = a.tick_labels(8);
            let plain = ticks.iter().all(|t| (1e-3..1e4).contains(t));
            for (t, l) in ticks.iter().zip(&labels) {
                let want = if plain { number(*t) } else { scientific(*t) };
                assert_eq!(*l, want, "{lo}..{hi}: {labels:?}");
                // A power of ten has a superscript exponent; a plain decimal none.
                let powered = l.chars().any(|c| "⁰¹²³⁴⁵⁶⁷⁸⁹".contains(c));
                assert_eq!(powered, !plain, "{lo}..{hi}: {labels:?}");
            }
            for w in want {
                assert!(
                    labels.iter().any(|l| l == w),
                    "{lo}..{hi}: {w} not in {labels:?}"
                );
            }
        }
    }

    #[test]
    fn formats() {
        assert_eq!(fmt_step(-0.0, 1.0), "0");
        // One way per axis: zero and the whole numbers with the step's decimals.
        assert_eq!(fmt_step(0.0, 0.5), "0.0");
        assert_eq!(fmt_step(1.0, 0.5), "1.0");
        assert_eq!(fmt_step(5.0, 2.5), "5.0");
        assert_eq!(fmt_step(7.5, 2.5), "7.5");
        assert_eq!(fmt_step(2.5e7, 5e6), "2.5e7");
        assert_eq!(fmt_step(0.25, 0.25), "0.25");
    }

    #[test]
    fn ranges_are_padded() {
        assert_eq!(fit_range(3.0, 3.0, false, true), (2.7, 3.3));
        assert_eq!(fit_range(0.0, 0.0, false, true), (-1.0, 1.0));
        assert_eq!(fit_range(5.0, 5.0, true, true), (2.5, 10.0));
        assert_eq!(fit_range(f64::NAN, 1.0, false, true), (0.0, 1.0));
    }
}
