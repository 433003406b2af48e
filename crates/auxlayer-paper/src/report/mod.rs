//! The outputs of `auxlayer reproduce`: the figures, the tables (CSV, Markdown, HTML), the
//! design checks, the checks of the paper's claims, the experiment's numbers and
//! `report.html`.

use crate::calibrate::Calibration;
use crate::check_text::format_report;
use crate::error::{Context, Result};
use crate::figures::{
    self, attack_target, bound_caveat, bound_mark, event_panels, x_avg, EventAxis, BLACK, TIME,
};
use crate::paper::{self, BETAS, TABLE1_AUXILIARY, TABLE1_PHYSICAL};
use crate::runs::{steady_state, Done, Group, Results, NAMES, WRAPPED_ID};
use auxlayer::metrics::{LayerEvents, Summary};
use auxlayer::robot::{DEFAULT_MAX_SPEED, DEFAULT_MAX_TURN_RATE, KHEPERA_WHEEL_BASE};
use auxlayer::scenario::TriggerFile;
use auxlayer::theory::design_report;
use auxlayer::trigger::Layer;
use auxlayer_plot::{ascii_exponents, number, Figure, Legend, Marker, Panel, Series, Style};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

mod against;
mod claims;
mod page;
mod plots;
mod tables;
mod tradeoff;

pub use against::{
    against_claims, against_csv_table, against_table, wmsr_remark, FIGURE as AGAINST_FIGURE,
};
use claims::claimed_by;
pub use claims::{claims, coverage, coverage_text, overview, verdict, Claim, Coverage};
pub use page::{environment, page_slots, render, write_html, ExperimentSvgs, TEMPLATE};
pub use plots::{beta_figure, figures, spread, NO_DIFFERENCE, ZERO_ERROR};
pub use tables::{write_tables, Tables};
pub use tradeoff::{
    look_words, tradeoff, tradeoff_figure, tradeoff_key, Line, Tradeoff, DIFFERENCE_LINES,
    ERROR_LINES, EVENT_LINES, LIMIT_STYLE, ZERO_LABEL, ZERO_STYLE,
};

#[allow(unused_imports)]
use {against::*, claims::*, page::*, plots::*, tables::*, tradeoff::*};

/// Number of figures `reproduce` draws.
pub const FIGURE_COUNT: usize = 10;

// ---------------------------------------------------------------------------------------
// Small formatting helpers.

/// A number of a table cell or a figure's text, written by the one rule of
/// [`auxlayer_plot::number`] (six significant digits), or `-` for none.
pub(super) fn num_or_dash(v: Option<f64>) -> String {
    v.map_or("-".into(), number)
}

/// The paper's Euler step as every text of the report writes it (`10⁻⁵`; a CSV file's
/// header reads `1e-5`, [`ascii_exponents`]).
pub(super) fn dt() -> String {
    number(paper::DT)
}

/// [`number`] with a `+` before a positive value.
pub(super) fn signed(v: f64) -> String {
    if v > 0.0 {
        format!("+{}", number(v))
    } else {
        number(v)
    }
}

/// A relative difference as a signed percentage, or `-` for none: the one rule of
/// [`crate::calibrate::percent`], which the terminal of `calibrate` uses too.
pub(super) fn pct(v: Option<f64>) -> String {
    crate::calibrate::percent(v)
}

pub(super) fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// Whether a run's MIET bounds are guaranteed: `yes`, or `no (<condition> fails)`.
pub(super) fn guaranteed(s: &Summary) -> String {
    bound_caveat(s).map_or("yes".into(), |c| {
        format!("no ({})", c.trim_start_matches("not guaranteed: "))
    })
}

pub(super) fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A table written as CSV, Markdown and HTML from the same cells.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    fn new<S: AsRef<str>>(header: &[S]) -> Self {
        Table {
            header: header.iter().map(|s| s.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// CSV text for a program: the cells as shown, with their powers of ten in the `e`
    /// notation a program reads ([`ascii_exponents`]), and
    /// - a cell with no value (`-`, `n/a`) empty (pandas reads NaN);
    /// - a column of percentages plain numbers (`+0.497512%` is `0.497512`), its header
    ///   marked `[%]`;
    /// - a column of `yes` / `no` alone `true` / `false` (pandas reads booleans).
    pub fn csv(&self) -> String {
        let blank = |c: &str| c.is_empty() || c == "-" || c == "n/a";
        // A column whose cells all pass `test` (blanks aside), and at least one does.
        let column = |j: usize, test: &dyn Fn(&str) -> bool| {
            let mut any = false;
            self.rows.iter().all(|r| {
                let c = r.get(j).map_or("", String::as_str);
                blank(c) || {
                    any = true;
                    test(c)
                }
            }) && any
        };
        let percent: Vec<bool> = (0..self.header.len())
            .map(|j| {
                column(j, &|c| {
                    c.strip_suffix('%').is_some_and(|n| {
                        ascii_exponents(n.trim_start_matches('+'))
                            .parse::<f64>()
                            .is_ok()
                    })
                })
            })
            .collect();
        // A column of yes / no alone is a column of booleans for a program.
        let boolean: Vec<bool> = (0..self.header.len())
            .map(|j| column(j, &|c| c == "yes" || c == "no"))
            .collect();
        let quote = |c: String| {
            if c.contains([',', '"', '\n']) {
                format!("\"{}\"", c.replace('"', "\"\""))
            } else {
                c
            }
        };
        let cell = |j: usize, c: &str| {
            let c = if blank(c) {
                String::new()
            } else if boolean[j] {
                (c == "yes").to_string()
            } else if percent[j] {
                ascii_exponents(c.trim_end_matches('%').trim_start_matches('+'))
            } else {
                ascii_exponents(c)
            };
            quote(c)
        };
        let header = self.header.iter().enumerate().map(|(j, h)| {
            if percent[j] && !h.contains('%') {
                quote(format!("{h} [%]"))
            } else {
                quote(ascii_exponents(h))
            }
        });
        let mut s = header.collect::<Vec<_>>().join(",");
        s.push('\n');
        for r in &self.rows {
            s += &r
                .iter()
                .enumerate()
                .map(|(j, c)| cell(j, c))
                .collect::<Vec<_>>()
                .join(",");
            s.push('\n');
        }
        s
    }

    /// Markdown text; a `|` inside a cell (a norm, `||P_x||`) is escaped, so that every
    /// row has the header's cells.
    pub fn md(&self) -> String {
        let line = |r: &Vec<String>| {
            let cells: Vec<String> = r.iter().map(|c| c.replace('|', "\\|")).collect();
            format!("| {} |\n", cells.join(" | "))
        };
        let mut s = line(&self.header);
        s += &format!("|{}\n", "---|".repeat(self.header.len()));
        for r in &self.rows {
            s += &line(r);
        }
        s
    }

    /// HTML text.
    pub fn html(&self) -> String {
        let mut s = String::from("<table>\n<thead><tr>");
        for h in &self.header {
            let _ = write!(s, "<th>{}</th>", esc(h));
        }
        s += "</tr></thead>\n<tbody>\n";
        for r in &self.rows {
            s += "<tr>";
            for c in r {
                let _ = write!(s, "<td>{}</td>", esc(c));
            }
            s += "</tr>\n";
        }
        s + "</tbody>\n</table>\n"
    }
}

// ---------------------------------------------------------------------------------------
// Derived numbers.

pub(super) fn layer_events(s: &Summary, layer: Layer) -> &LayerEvents {
    match layer {
        Layer::Physical => &s.events.physical,
        Layer::Auxiliary => &s.events.auxiliary,
    }
}

/// Mean of `x0 - x_avg` over the last tenth of the horizon.
pub fn tail_error(d: &Done) -> f64 {
    let avg = x_avg(&d.sc, &d.run);
    let t = &d.run.trajectory.t;
    let start = 0.9 * d.sc.t_end;
    let v: Vec<f64> = t
        .iter()
        .zip(&avg)
        .filter(|(t, _)| **t >= start)
        .map(|(_, a)| d.sc.leader - a)
        .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Total variation of `x_avg` per second over the second half of the horizon (a measure
/// of the oscillation the paper describes).
pub fn oscillation(d: &Done) -> f64 {
    let avg = x_avg(&d.sc, &d.run);
    let t = &d.run.trajectory.t;
    let half = 0.5 * d.sc.t_end;
    let mut tv = 0.0;
    for k in 1..t.len() {
        if t[k - 1] >= half {
            tv += (avg[k] - avg[k - 1]).abs();
        }
    }
    tv / (d.sc.t_end - half)
}

/// Rows of the recorded grid (`t = k record_dt`), keyed by `k`.
pub(super) fn grid(d: &Done) -> HashMap<i64, &[f64]> {
    let dt = d.sc.solver.record_dt;
    let mut m = HashMap::new();
    for (t, y) in d.run.trajectory.t.iter().zip(&d.run.trajectory.y) {
        let k = (t / dt).round();
        if (t / dt - k).abs() < 1e-6 {
            m.insert(k as i64, y);
        }
    }
    m
}

/// `(t, max_i |x_i^a - x_i^b|, max_i |z_i^a - z_i^b|)` on the common recorded grid.
pub fn state_difference(a: &Done, b: &Done) -> Vec<(f64, f64, f64)> {
    let n = a.sc.agents();
    let (ga, gb) = (grid(a), grid(b));
    let mut keys: Vec<i64> = ga.keys().filter(|k| gb.contains_key(k)).copied().collect();
    keys.sort_unstable();
    keys.into_iter()
        .map(|k| {
            let (ya, yb) = (ga[&k], gb[&k]);
            let dx = (0..n).map(|i| (ya[i] - yb[i]).abs()).fold(0.0, f64::max);
            let dz = (n..2 * n)
                .map(|i| (ya[i] - yb[i]).abs())
                .fold(0.0, f64::max);
            (k as f64 * a.sc.solver.record_dt, dx, dz)
        })
        .collect()
}

/// `(t, x_avg^a - x_avg^b)` on the common recorded grid.
pub fn mean_difference(a: &Done, b: &Done) -> (Vec<f64>, Vec<f64>) {
    let n = a.sc.agents() as f64;
    let (ga, gb) = (grid(a), grid(b));
    let mut keys: Vec<i64> = ga.keys().filter(|k| gb.contains_key(k)).copied().collect();
    keys.sort_unstable();
    let m = a.sc.agents();
    keys.into_iter()
        .map(|k| {
            let d: f64 = (0..m).map(|i| ga[&k][i] - gb[&k][i]).sum::<f64>() / n;
            (k as f64 * a.sc.solver.record_dt, d)
        })
        .unzip()
}

/// Fraction of pairs `i < j` with `v[j] < v[i]` (1: strictly falling, 0: rising).
pub fn falling_fraction(v: &[f64]) -> f64 {
    let mut pairs = 0usize;
    let mut falling = 0usize;
    for i in 0..v.len() {
        for j in i + 1..v.len() {
            pairs += 1;
            falling += usize::from(v[j] < v[i]);
        }
    }
    falling as f64 / pairs.max(1) as f64
}

pub(super) fn strictly(v: &[f64], falling: bool) -> bool {
    v.windows(2)
        .all(|w| if falling { w[1] < w[0] } else { w[1] > w[0] })
}

/// The beta beyond which the sweep's constants break `c3 + c1 beta < lmin(Q_x)` or
/// `c2 beta < lmin(Q_z)`.
pub fn sweep_constraint_limit(res: &Results) -> Option<f64> {
    let TriggerFile::Dynamic(d) = &res.set.files[3].trigger else {
        return None;
    };
    let sc = &res.get("beta5-euler").sc;
    Some(((sc.design.lmin_qx - d.c3) / d.c1).min(sc.design.lmin_qz / d.c2))
}

#[cfg(test)]
mod tests {
    use super::Table;

    /// A norm in a cell (`||P_x||`) is escaped: every Markdown row has the header's
    /// number of cells, as a Markdown reader splits them.
    #[test]
    fn a_bar_in_a_cell_keeps_the_markdown_table_whole() {
        let mut t = Table::new(&["condition", "holds"]);
        t.row(vec!["eps > ||P_x||^2 max||d||^2 / c3".into(), "no".into()]);
        let md = t.md();
        for line in md.lines() {
            let unescaped = line.replace("\\|", "");
            assert_eq!(unescaped.matches('|').count(), 3, "{line}");
        }
        assert!(md.contains("eps > \\|\\|P_x\\|\\|^2"), "{md}");
    }

    /// Two values equal as written give 0%, not a rounding residue; any other
    /// difference is signed and has `number`'s digits, in the report as in `calibrate`.
    #[test]
    fn equal_values_differ_by_zero_percent() {
        // Table I's beta = 2.5 row printed -1.33227x10^-13 %.
        assert_eq!(super::pct(Some(-1.33227e-15)), "0%");
        assert_eq!(super::pct(Some(0.004975)), "+0.4975%");
        assert_eq!(super::pct(Some(0.004_975_124_378)), "+0.497512%");
        assert_eq!(super::pct(Some(-3.110_6e-4)), "-0.031106%");
        assert_eq!(super::pct(Some(-2.0e-8)), "-2×10⁻⁶%");
        assert_eq!(super::pct(None), "-");
        // `calibrate` wrote `+0.00%` and `-0.00%` for these.
        assert_eq!(crate::calibrate::percent(Some(1e-13)), "0%");
        assert_eq!(crate::calibrate::percent(Some(-4.0e-13)), "0%");
    }

    /// The CSV is for a program: no-value marks are empty cells, a column of
    /// percentages plain numbers under a header marked `[%]`, powers of ten in `e`
    /// notation; a text column keeps its words.
    #[test]
    fn a_csv_cell_is_a_value_a_program_reads() {
        let mut t = Table::new(&["layer", "smallest [s]", "relative difference", "holds"]);
        t.row(vec![
            "physical".into(),
            "9.65×10⁻⁴".into(),
            "+0.497512%".into(),
            "yes".into(),
        ]);
        t.row(vec![
            "auxiliary".into(),
            "-".into(),
            "0%".into(),
            "n/a".into(),
        ]);
        t.row(vec![
            "both".into(),
            "0.5".into(),
            "-2×10⁻⁶%".into(),
            "no (it fails)".into(),
        ]);
        assert_eq!(
            t.csv(),
            "layer,smallest [s],relative difference [%],holds\n\
             physical,9.65e-4,0.497512,yes\n\
             auxiliary,,0,\n\
             both,0.5,-2e-6,no (it fails)\n"
        );
        // Not every cell a percentage: the column is text, as written.
        let mut t = Table::new(&["note"]);
        t.row(vec!["5%".into()]);
        t.row(vec!["most".into()]);
        assert_eq!(t.csv(), "note\n5%\nmost\n");
        // A column of yes / no alone (blanks aside): booleans.
        let mut t = Table::new(&["beta", "completed"]);
        t.row(vec!["0".into(), "yes".into()]);
        t.row(vec!["1".into(), "n/a".into()]);
        t.row(vec!["2".into(), "no".into()]);
        assert_eq!(t.csv(), "beta,completed\n0,true\n1,\n2,false\n");
    }
}
