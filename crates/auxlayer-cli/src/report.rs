//! The outputs of `auxlayer reproduce`: the figures, the tables (CSV, Markdown, HTML), the
//! design checks, the checks of the paper's claims, the experiment's numbers and
//! `report.html`.

use crate::calibrate::Calibration;
use crate::check::format_report;
use crate::figures::{
    self, attack_target, bound_caveat, bound_mark, event_panels, x_avg, EventAxis, BLACK, TIME,
};
use crate::paper::{self, BETAS, TABLE1_AUXILIARY, TABLE1_PHYSICAL};
use crate::reproduce::{steady_state, Done, Group, Results, EXPERIMENT_TITLES, NAMES, WRAPPED_ID};
use anyhow::{Context, Result};
use auxlayer::metrics::{LayerEvents, Summary};
use auxlayer::robot::{DEFAULT_MAX_SPEED, DEFAULT_MAX_TURN_RATE, KHEPERA_WHEEL_BASE};
use auxlayer::scenario::TriggerFile;
use auxlayer::theory::design_report;
use auxlayer::trigger::Layer;
use auxlayer_plot::{Figure, Legend, Marker, Panel, Series, Style};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// Number of figures `reproduce` draws.
pub const FIGURE_COUNT: usize = 9;

// ---------------------------------------------------------------------------------------
// Small formatting helpers.

fn s5(v: Option<f64>) -> String {
    match v {
        Some(v) if v.abs() >= 1e-3 || v == 0.0 => format!("{v:.5}"),
        Some(v) => format!("{v:.3e}"),
        None => "-".into(),
    }
}

fn pct(v: Option<f64>) -> String {
    crate::calibrate::percent(v)
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

/// Whether a run's MIET bounds are guaranteed: `yes`, or `no (<condition> fails)`.
fn guaranteed(s: &Summary) -> String {
    bound_caveat(s).map_or("yes".into(), |c| {
        format!("no ({})", c.trim_start_matches("not guaranteed: "))
    })
}

fn esc(s: &str) -> String {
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
    fn new(header: &[&str]) -> Self {
        Table {
            header: header.iter().map(|s| s.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    fn row(&mut self, cells: Vec<String>) {
        self.rows.push(cells);
    }

    /// CSV text.
    pub fn csv(&self) -> String {
        let cell = |c: &String| {
            if c.contains([',', '"', '\n']) {
                format!("\"{}\"", c.replace('"', "\"\""))
            } else {
                c.clone()
            }
        };
        let mut s = String::new();
        for r in std::iter::once(&self.header).chain(&self.rows) {
            s += &r.iter().map(cell).collect::<Vec<_>>().join(",");
            s.push('\n');
        }
        s
    }

    /// Markdown text.
    pub fn md(&self) -> String {
        let line = |r: &Vec<String>| format!("| {} |\n", r.join(" | "));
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

fn layer_events(s: &Summary, layer: Layer) -> &LayerEvents {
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
fn grid(d: &Done) -> HashMap<i64, &[f64]> {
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

fn strictly(v: &[f64], falling: bool) -> bool {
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

/// One checked claim of the paper.
#[derive(Debug, Clone)]
pub struct Claim {
    /// What the paper says.
    pub claim: String,
    /// Whether our runs show it.
    pub holds: bool,
    /// The numbers.
    pub detail: String,
    /// For a theorem: whether every condition it rests on holds in the runs. When one
    /// fails, what the runs show is consistent with it but not guaranteed by it.
    pub guaranteed: bool,
}

impl Claim {
    /// The verdict as the numbers give it: `yes`, `no`, or `not guaranteed` (observed,
    /// while a condition of the theorem fails).
    pub fn verdict(&self) -> &'static str {
        match (self.holds, self.guaranteed) {
            (false, _) => "no",
            (true, false) => "not guaranteed",
            (true, true) => "yes",
        }
    }

    /// Whether the claim is confirmed by the runs.
    pub fn confirmed(&self) -> bool {
        self.holds && self.guaranteed
    }

    /// The tag printed before a claim on the terminal.
    pub fn tag(&self) -> &'static str {
        match (self.holds, self.guaranteed) {
            (false, _) => "FAIL",
            (true, false) => "n.g.",
            (true, true) => " ok ",
        }
    }

    /// The CSS class of the verdict on the page.
    fn class(&self) -> &'static str {
        match (self.holds, self.guaranteed) {
            (false, _) => "fail",
            (true, false) => "warn",
            (true, true) => "ok",
        }
    }
}

/// The paper's qualitative claims, checked on the Euler runs and on the sweep.
pub fn claims(res: &Results) -> Vec<Claim> {
    let mut out = Vec::new();
    let b0 = res.get("beta0-euler");
    let n = b0.sc.agents();
    let target = attack_target(&b0.sc).unwrap_or(f64::NAN);
    let dev = b0.run.y_final[..n]
        .iter()
        .map(|x| (x - target).abs())
        .fold(0.0, f64::max);
    out.push(Claim {
        guaranteed: true,
        claim: "Without the auxiliary layer every agent goes to x_ad = -5".into(),
        holds: dev < 1e-3,
        detail: format!("max_i |x_i(t_end) - x_ad| = {dev:.3e}"),
    });
    let main: Vec<&Done> = NAMES
        .iter()
        .map(|n| res.get(&format!("{n}-euler")))
        .collect();
    let finals: Vec<f64> = main
        .iter()
        .map(|d| d.summary.final_state.leader_minus_avg.abs())
        .collect();
    let tails: Vec<f64> = main.iter().map(|d| tail_error(d).abs()).collect();
    out.push(Claim {
        guaranteed: true,
        claim: "|x0 - x_avg| becomes smaller as beta grows (beta = 0, 1, 2.5, 5)".into(),
        holds: strictly(&finals, true) && strictly(&tails, true),
        detail: format!(
            "at t_end: {}; mean over the last tenth: {}",
            finals
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(", "),
            tails
                .iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let sweep = res.sweep();
    let sweep_tail: Vec<f64> = sweep.iter().map(|d| tail_error(d).abs()).collect();
    let ff = falling_fraction(&sweep_tail);
    out.push(Claim {
        guaranteed: true,
        claim: format!("|x0 - x_avg| falls with beta over the sweep ({} values in [0, 6])", sweep.len()),
        holds: ff > 0.9,
        detail: format!("{:.1}% of the pairs beta_i < beta_j have a smaller mean |x0 - x_avg| over the last tenth at beta_j", 100.0 * ff),
    });
    for layer in Layer::BOTH {
        let counts: Vec<f64> = main[1..]
            .iter()
            .map(|d| layer_events(&d.summary, layer).count as f64)
            .collect();
        out.push(Claim {
            guaranteed: true,
            claim: format!(
                "More {} events as beta grows (beta = 1, 2.5, 5)",
                layer.name()
            ),
            holds: strictly(&counts, false),
            detail: counts
                .iter()
                .map(|v| format!("{v}"))
                .collect::<Vec<_>>()
                .join(", "),
        });
        let mins: Vec<f64> = main[1..]
            .iter()
            .map(|d| {
                layer_events(&d.summary, layer)
                    .min_interval
                    .unwrap_or(f64::NAN)
            })
            .collect();
        out.push(Claim {
            guaranteed: true,
            claim: format!(
                "The smallest {} inter-event time falls as beta grows (Table I)",
                layer.name()
            ),
            holds: strictly(&mins, true),
            detail: mins
                .iter()
                .map(|v| format!("{v:.5} s"))
                .collect::<Vec<_>>()
                .join(", "),
        });
        let sweep_counts: Vec<f64> = sweep[1..]
            .iter()
            .map(|d| -(layer_events(&d.summary, layer).count as f64))
            .collect();
        let f = falling_fraction(&sweep_counts);
        out.push(Claim {
            guaranteed: true,
            claim: format!(
                "More {} events as beta grows over the sweep (beta > 0)",
                layer.name()
            ),
            holds: f > 0.9,
            detail: format!(
                "{:.1}% of the pairs beta_i < beta_j have more events at beta_j",
                100.0 * f
            ),
        });
    }
    let osc: Vec<f64> = main[1..].iter().map(|d| oscillation(d)).collect();
    out.push(Claim {
        guaranteed: true,
        claim: "More oscillation as beta grows (beta = 1, 2.5, 5)".into(),
        holds: strictly(&osc, false),
        detail: format!(
            "total variation of x_avg per second over the second half: {}",
            osc.iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let respects = main[1..].iter().all(|d| {
        d.summary.events.physical.respects_miet != Some(false)
            && d.summary.events.auxiliary.respects_miet != Some(false)
    });
    out.push(Claim {
        guaranteed: main[1..].iter().all(|d| bound_caveat(&d.summary).is_none()),
        claim: "Theorem 2: no two events of a layer closer than its MIET bound (with the observed M_x, M_z)".into(),
        holds: respects,
        detail: main[1..]
            .iter()
            .map(|d| {
                format!(
                    "beta = {}: {} >= {}, {} >= {}",
                    d.job.beta,
                    s5(d.summary.events.physical.min_interval),
                    s5(d.summary.bounds.miet_physical),
                    s5(d.summary.events.auxiliary.min_interval),
                    s5(d.summary.bounds.miet_auxiliary)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
            + &main[1..]
                .iter()
                .filter_map(|d| {
                    bound_caveat(&d.summary).map(|c| format!("; beta = {}: {c}", d.job.beta))
                })
                .collect::<String>(),
    });
    let ell: Vec<Option<f64>> = main[1..]
        .iter()
        .map(|d| d.summary.final_state.ellipse_value)
        .collect();
    out.push(Claim {
        guaranteed: true,
        claim: "Theorem 1: the states end inside the ellipse ||xt||^2/g1^2 + ||z||^2/g2^2 < 1 (g1, g2 from eps + mu)".into(),
        holds: ell.iter().all(|v| v.is_some_and(|v| v < 1.0)),
        detail: format!(
            "value at t_end for beta = 1, 2.5, 5: {}",
            ell.iter().map(|v| v.map_or("-".into(), |v| format!("{v:.4}"))).collect::<Vec<_>>().join(", ")
        ),
    });
    out
}

// ---------------------------------------------------------------------------------------
// Figures.

fn euler<'a>(res: &'a Results, name: &str) -> &'a Done {
    res.get(&format!("{name}-euler"))
}

fn beta_color(k: usize) -> usize {
    [BLACK, 0, 2, 1][k]
}

/// All figures, as (file stem, figure).
pub fn figures(res: &Results) -> Result<Vec<(String, Figure)>> {
    let mut out = Vec::new();
    // 1. No auxiliary layer.
    let b0 = euler(res, "beta0");
    out.push((
        "fig1-no-auxiliary-layer".to_string(),
        Figure::new(
            "Figure 1. No auxiliary layer (beta = 0): physical states under the offset attack",
            TIME,
        )
        .panel(
            figures::states_panel(&b0.sc, &b0.run)
                .title("Physical states x_i; all agents go to the attacker's target"),
        )
        .size(1200, 650),
    ));
    // 2. beta = 1, 2.5, 5.
    for name in &NAMES[1..] {
        let d = euler(res, name);
        let mut f = Figure::new(
            format!(
                "Figure 2. beta = {}: physical states, auxiliary states and events (dynamic trigger, Euler dt = 1e-5)",
                d.job.beta
            ),
            TIME,
        )
        .panel(figures::states_panel(&d.sc, &d.run))
        .panel(figures::aux_panel(&d.sc, &d.run))
        .x_range(0.0, d.sc.t_end)
        .size(1200, 2300);
        for p in event_panels(&d.sc, &d.run, &d.summary, EventAxis::Linear) {
            f = f.panel(p);
        }
        out.push((format!("fig2-{name}"), f));
    }
    // 3. Error against beta.
    let mut p =
        Panel::new("x0 - x_avg(t) [-]").title("Error between the leader and the mean state");
    for (k, name) in NAMES.iter().enumerate() {
        let d = euler(res, name);
        let e: Vec<f64> = x_avg(&d.sc, &d.run)
            .iter()
            .map(|a| d.sc.leader - a)
            .collect();
        p = p.series(
            Series::line(
                format!("beta = {}", d.job.beta),
                d.run.trajectory.t.clone(),
                e,
            )
            .color(beta_color(k))
            .style([Style::DashDot, Style::Solid, Style::Dashed, Style::Solid][k]),
        );
    }
    out.push((
        "fig3-error".to_string(),
        Figure::new(
            "Figure 3. x0 - x_avg for beta = 0, 1, 2.5, 5 (Euler dt = 1e-5)",
            TIME,
        )
        .panel(p.hline(0.0, ""))
        .size(1200, 650),
    ));
    // 4. Table I.
    let betas = BETAS.to_vec();
    let mark = bound_mark(&euler(res, NAMES[1]).summary);
    let mut p = Panel::new("smallest inter-event time [s]")
        .title(format!(
            "Smallest inter-event time: Table I, ours, and the Theorem 2 bounds{mark}"
        ))
        .log_y(true)
        .legend(Legend::Right);
    for (layer, table, c) in [
        (Layer::Physical, TABLE1_PHYSICAL, 0),
        (Layer::Auxiliary, TABLE1_AUXILIARY, 1),
    ] {
        let ours: Vec<f64> = NAMES[1..]
            .iter()
            .map(|n| {
                layer_events(&euler(res, n).summary, layer)
                    .min_interval
                    .unwrap_or(f64::NAN)
            })
            .collect();
        let bound: Vec<f64> = NAMES[1..]
            .iter()
            .map(|n| {
                let b = &euler(res, n).summary.bounds;
                match layer {
                    Layer::Physical => b.miet_physical,
                    Layer::Auxiliary => b.miet_auxiliary,
                }
                .unwrap_or(f64::NAN)
            })
            .collect();
        p = p
            .series(
                Series::markers(
                    format!("paper, {}", layer.name()),
                    betas.clone(),
                    table.to_vec(),
                )
                .color(c)
                .width(7),
            )
            .series(
                Series::line(format!("ours, {}", layer.name()), betas.clone(), ours)
                    .color(c)
                    .marker(Marker::Square),
            )
            .series(
                Series::line(
                    format!("Theorem 2 bound, {}", layer.name()),
                    betas.clone(),
                    bound,
                )
                .color(c)
                .style(Style::Dotted)
                .marker(Marker::Triangle),
            );
    }
    out.push((
        "fig4-table1".to_string(),
        Figure::new(
            "Figure 4. Table I: smallest inter-event time against beta",
            "inter-layer gain beta [-]",
        )
        .panel(p)
        .x_range(0.8, 5.2)
        .size(1200, 650),
    ));
    // 5. Trade-off.
    let sweep = res.sweep();
    let sb: Vec<f64> = sweep.iter().map(|d| d.job.beta).collect();
    let limit = sweep_constraint_limit(res);
    let mut ev = Panel::new(format!("events in {} s [-]", res.set.params.t_end))
        .title("Inter-layer events (c1, c2, c3 of Table I's beta = 5 column for every beta)")
        .log_y(true)
        .legend(Legend::Right);
    for (layer, marker) in Layer::BOTH
        .into_iter()
        .zip([Marker::Circle, Marker::Square])
    {
        let c: Vec<f64> = sweep
            .iter()
            .map(|d| layer_events(&d.summary, layer).count as f64)
            .collect();
        ev = ev.series(
            Series::line(format!("{} layer", layer.name()), sb.clone(), c)
                .color(figures::layer_color(layer))
                .marker(marker),
        );
    }
    let fin: Vec<f64> = sweep
        .iter()
        .map(|d| d.summary.final_state.leader_minus_avg.abs())
        .collect();
    let tail: Vec<f64> = sweep.iter().map(|d| tail_error(d).abs()).collect();
    let star: Vec<f64> = sweep
        .iter()
        .map(|d| {
            steady_state(&d.sc, d.job.beta).map_or(f64::NAN, |x| {
                (d.sc.leader - x.iter().sum::<f64>() / x.len() as f64).abs()
            })
        })
        .collect();
    // The three curves coincide to the width of a line: markers tell them apart, and the
    // panel below shows their differences.
    let minus = |a: &[f64]| -> Vec<f64> { a.iter().zip(&star).map(|(a, b)| a - b).collect() };
    let diff = Panel::new("difference from x* [-]")
        .title("The curves above minus the equilibrium's: they coincide to this scale")
        .legend(Legend::Right)
        .series(
            Series::line("at t = t_end, minus x*", sb.clone(), minus(&fin))
                .color(0)
                .marker(Marker::Circle),
        )
        .series(
            Series::line("last-tenth mean, minus x*", sb.clone(), minus(&tail))
                .color(2)
                .style(Style::Dashed)
                .marker(Marker::Square),
        )
        .hline(0.0, "");
    let mut er = Panel::new("|x0 - x_avg| [-]")
        .title("Distance of the mean state from the leader")
        .legend(Legend::Right)
        .series(
            Series::line("at t = t_end", sb.clone(), fin)
                .color(0)
                .marker(Marker::Circle),
        )
        .series(
            Series::line("mean over the last tenth", sb.clone(), tail)
                .color(2)
                .style(Style::Dashed)
                .marker(Marker::Square),
        )
        .series(
            Series::line(
                "continuous-coupling equilibrium x*",
                sb.clone(),
                star.clone(),
            )
            .color(BLACK)
            .style(Style::Dotted)
            .marker(Marker::Triangle),
        );
    let mut diff = diff;
    if let Some(l) = limit.filter(|l| *l < 6.0) {
        ev = ev.vline(l, format!("constraints fail beyond beta = {l:.2}"));
        er = er.vline(l, "");
        diff = diff.vline(l, "");
    }
    out.push((
        "fig5-tradeoff".to_string(),
        Figure::new(
            format!("Figure 5. Trade-off: events and accuracy against beta ({} values, adaptive integrator)", sweep.len()),
            "inter-layer gain beta [-]",
        )
        .panel(ev)
        .panel(er)
        .panel(diff)
        .x_label_each(true)
        .size(1200, 1450),
    ));
    // 6. Static against dynamic.
    let mut err = Panel::new("x0 - x_avg(t) [-]")
        .title("Error: static trigger (dashed, hollow markers) and dynamic trigger (solid)")
        .legend(Legend::Right);
    let mut gap = Panel::new("difference [-]")
        .title("Error of the static trigger minus that of the dynamic one (the curves above nearly coincide)")
        .legend(Legend::Right)
        .hline(0.0, "");
    let mut counts = Panel::new("events [-]")
        .title("Cumulative inter-layer events: static (both layers at once), dynamic (physical + auxiliary)")
        .log_y(true)
        .legend(Legend::Right);
    let mut gaps = Vec::new();
    for (k, b) in BETAS.iter().enumerate() {
        let dy = euler(res, NAMES[k + 1]);
        let st = res.get(&format!("static-beta{b}-euler"));
        for (d, dynamic) in [(dy, true), (st, false)] {
            let what = if dynamic { "dynamic" } else { "static" };
            let line = |label: String, t: Vec<f64>, y: Vec<f64>| {
                let s = Series::line(label, t, y).color(beta_color(k + 1));
                if dynamic {
                    s.width(4)
                } else {
                    s.style(Style::Dashed).marker(Marker::Circle)
                }
            };
            let e: Vec<f64> = x_avg(&d.sc, &d.run)
                .iter()
                .map(|a| d.sc.leader - a)
                .collect();
            err = err.series(line(
                format!("{what}, beta = {b}"),
                d.run.trajectory.t.clone(),
                e,
            ));
            let (t, c) = cumulative_events(d);
            if !t.is_empty() {
                counts = counts.series(line(format!("{what}, beta = {b}"), t, c));
            }
        }
        // (x0 - x_avg,static) - (x0 - x_avg,dynamic) = x_avg,dynamic - x_avg,static.
        let (t, dd) = mean_difference(dy, st);
        gaps.push(Series::line(format!("beta = {b}"), t, dd).color(beta_color(k + 1)));
    }
    // The widest curve first, so that each narrower one is drawn over it (beta = 1's
    // small difference would otherwise hide under beta = 5's oscillation).
    gaps.sort_by(|a, b| spread(&b.y).total_cmp(&spread(&a.y)));
    for s in gaps {
        gap = gap.series(s);
    }
    let st1 = res.get("static-beta1-euler");
    let mut f6 = Figure::new(
        "Figure 6. Static trigger beside the dynamic trigger (Euler dt = 1e-5)",
        TIME,
    )
    .panel(err)
    .panel(gap)
    .panel(counts)
    .x_range(0.0, st1.sc.t_end)
    .size(1200, 1750);
    for p in event_panels(&st1.sc, &st1.run, &st1.summary, EventAxis::Log) {
        f6 = f6.panel(p.title(format!(
            "Static trigger, beta = 1: {} events (both layers at once), smallest interval {}",
            st1.summary.events.physical.count,
            st1.summary.events.physical.min_interval.map_or("-".into(), figures::seconds),
        )));
    }
    out.push(("fig6-static-trigger".to_string(), f6));
    // 7. Integrators.
    let mut diff = Panel::new("max_i |x_i,Euler - x_i,adaptive| [-]")
        .title("State difference between the integrators (recorded every 0.01 s)")
        .log_y(true)
        .legend(Legend::Right);
    let mut avg = Panel::new("x_avg,Euler - x_avg,adaptive [-]")
        .title("Difference of the mean state x_avg between the integrators")
        .legend(Legend::Right);
    for (k, name) in NAMES.iter().enumerate() {
        let e = euler(res, name);
        let a = res.get(&format!("{name}-adaptive"));
        let sd = state_difference(e, a);
        // Exact agreement (t = 0) has no place on a logarithmic axis.
        let (t, dx): (Vec<f64>, Vec<f64>) = sd
            .iter()
            .map(|r| (r.0, if r.1 > 0.0 { r.1 } else { f64::NAN }))
            .unzip();
        diff =
            diff.series(Series::line(format!("beta = {}", e.job.beta), t, dx).color(beta_color(k)));
        let (t, da) = mean_difference(e, a);
        avg =
            avg.series(Series::line(format!("beta = {}", e.job.beta), t, da).color(beta_color(k)));
    }
    out.push((
        "fig7-integrators".to_string(),
        Figure::new("Figure 7. The paper's Euler (dt = 1e-5) against the adaptive Dormand-Prince integrator", TIME)
            .panel(diff)
            .panel(avg),
    ));
    debug_assert_eq!(out.len(), FIGURE_COUNT);
    Ok(out)
}

/// The range of the finite values of a series.
pub fn spread(y: &[f64]) -> f64 {
    let (lo, hi) = y
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if hi >= lo {
        hi - lo
    } else {
        0.0
    }
}

/// Cumulative count of transmissions (all layers) against time.
fn cumulative_events(d: &Done) -> (Vec<f64>, Vec<f64>) {
    // A coupled trigger records both layers at each event: count each instant once.
    let coupled = d.sc.trigger.is_coupled();
    let mut t = Vec::new();
    let mut c = Vec::new();
    let mut k = 0.0;
    for e in &d.run.events {
        if coupled && e.layer == Layer::Auxiliary {
            continue;
        }
        k += 1.0;
        t.push(e.t);
        c.push(k);
    }
    (t, c)
}

// ---------------------------------------------------------------------------------------
// Tables.

/// The tables, already written as files, kept for the HTML page.
pub struct Tables {
    /// Table I.
    pub table1: Table,
    /// The sweep.
    pub sweep: Table,
    /// Static against dynamic.
    pub statik: Table,
    /// Euler against adaptive.
    pub integrators: Table,
    /// The steady state of the offset attack.
    pub steady: Table,
    /// Theorem 1's ellipse and the attack.
    pub theorem1: Table,
    /// Checked claims.
    pub claims: Vec<Claim>,
    /// The design checks, as text.
    pub design_check: String,
    /// The experiment's robots (`experiment.csv`).
    pub experiment: Table,
}

fn write(out: &Path, name: &str, text: &str) -> Result<()> {
    let p = out.join(name);
    std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))
}

/// Writes table1.csv/md, sweep.csv, static.csv/md, integrators.csv/md, steady-state.csv,
/// design-check.txt and claims.csv; returns them for the page.
pub fn write_tables(out: &Path, res: &Results) -> Result<Tables> {
    // Table I.
    let mut t1 = Table::new(&[
        "layer",
        "beta",
        "paper smallest inter-event time [s]",
        "ours, Euler dt = 1e-5 [s]",
        "relative difference",
        "ours, adaptive [s]",
        "events (Euler)",
        "events (adaptive)",
        "Theorem 2 bound [s]",
        "M (observed max norm of the derivative)",
        "bound guaranteed",
    ]);
    for layer in Layer::BOTH {
        let table = match layer {
            Layer::Physical => TABLE1_PHYSICAL,
            Layer::Auxiliary => TABLE1_AUXILIARY,
        };
        for (k, name) in NAMES[1..].iter().enumerate() {
            let e = euler(res, name);
            let a = res.get(&format!("{name}-adaptive"));
            let (le, la) = (
                layer_events(&e.summary, layer),
                layer_events(&a.summary, layer),
            );
            let (bound, m) = match layer {
                Layer::Physical => (
                    e.summary.bounds.miet_physical,
                    e.summary.bounds.observed_max_dx,
                ),
                Layer::Auxiliary => (
                    e.summary.bounds.miet_auxiliary,
                    e.summary.bounds.observed_max_dz,
                ),
            };
            t1.row(vec![
                layer.name().into(),
                format!("{}", BETAS[k]),
                format!("{}", table[k]),
                s5(le.min_interval),
                pct(le.min_interval.map(|v| v / table[k] - 1.0)),
                s5(la.min_interval),
                le.count.to_string(),
                la.count.to_string(),
                s5(bound),
                format!("{m:.4}"),
                guaranteed(&e.summary),
            ]);
        }
    }
    write(out, "table1.csv", &t1.csv())?;
    write(
        out,
        "table1.md",
        &format!(
            "# Table I: smallest inter-event time against beta\n\nOurs: the dynamic trigger (one triggering condition per layer) on the calibrated paper scenarios (scenarios/), forward Euler with dt = 1e-5 as in the paper, and the adaptive integrator. Relative difference = ours (Euler) / paper - 1. Theorem 2 bound with the observed M_x = max ||x'||, M_z = max ||z'|| of the Euler run; it is guaranteed only when every condition of the theorems holds (column \"bound guaranteed\").\n\n{}",
            t1.md()
        ),
    )?;

    // Sweep.
    let mut sw = Table::new(&[
        "beta",
        "events_physical",
        "events_auxiliary",
        "final_abs_x0_minus_x_avg",
        "tail_mean_abs_x0_minus_x_avg",
        "equilibrium_abs_x0_minus_mean_xstar",
        "min_interval_physical",
        "min_interval_auxiliary",
        "constraints_hold",
        "completed",
    ]);
    for d in res.sweep() {
        let xs = steady_state(&d.sc, d.job.beta)
            .map(|x| (d.sc.leader - x.iter().sum::<f64>() / x.len() as f64).abs());
        let holds = d
            .summary
            .conditions
            .iter()
            .filter(|c| c.name.starts_with("c3 + c1") || c.name.starts_with("c2*beta"))
            .all(|c| c.holds);
        sw.row(vec![
            format!("{}", d.job.beta),
            d.summary.events.physical.count.to_string(),
            d.summary.events.auxiliary.count.to_string(),
            format!("{:.6}", d.summary.final_state.leader_minus_avg.abs()),
            format!("{:.6}", tail_error(d).abs()),
            xs.map_or("-".into(), |v| format!("{v:.6}")),
            d.summary
                .events
                .physical
                .min_interval
                .map_or("-".into(), |v| format!("{v:.6e}")),
            d.summary
                .events
                .auxiliary
                .min_interval
                .map_or("-".into(), |v| format!("{v:.6e}")),
            if d.job.beta == 0.0 {
                "n/a".to_string()
            } else {
                yes(holds).into()
            },
            yes(d.run.termination.completed()).into(),
        ]);
    }
    write(out, "sweep.csv", &sw.csv())?;

    // Static against dynamic.
    let mut st = Table::new(&[
        "beta",
        "trigger",
        "events physical",
        "events auxiliary",
        "smallest interval physical [s]",
        "smallest interval auxiliary [s]",
        "x0 - x_avg at t_end",
        "MIET bound, paper (appendix / Theorem 2) [s]",
        "respected",
        "MIET bound, direct (static) [s]",
        "respected",
        "bounds guaranteed",
    ]);
    for (k, b) in BETAS.iter().enumerate() {
        for d in [
            euler(res, NAMES[k + 1]),
            res.get(&format!("static-beta{b}-euler")),
        ] {
            let s = &d.summary;
            let min_all = [
                s.events.physical.min_interval,
                s.events.auxiliary.min_interval,
            ]
            .into_iter()
            .flatten()
            .reduce(f64::min);
            let paper_ok = match (s.bounds.miet_physical, s.bounds.miet_auxiliary) {
                (Some(_), Some(_)) => yes(s.events.physical.respects_miet != Some(false)
                    && s.events.auxiliary.respects_miet != Some(false))
                .to_string(),
                _ => "-".into(),
            };
            let direct = s.bounds.miet_static_direct;
            st.row(vec![
                format!("{b}"),
                s.trigger.clone(),
                s.events.physical.count.to_string(),
                s.events.auxiliary.count.to_string(),
                s5(s.events.physical.min_interval),
                s5(s.events.auxiliary.min_interval),
                format!("{:.4}", s.final_state.leader_minus_avg),
                if s.trigger == "static" {
                    s5(s.bounds.miet_physical)
                } else {
                    format!(
                        "{} / {}",
                        s5(s.bounds.miet_physical),
                        s5(s.bounds.miet_auxiliary)
                    )
                },
                paper_ok,
                s5(direct),
                match (direct, min_all) {
                    (Some(b), Some(m)) => yes(m >= b).into(),
                    _ => "-".into(),
                },
                guaranteed(s),
            ]);
        }
    }
    write(out, "static.csv", &st.csv())?;
    write(
        out,
        "static.md",
        &format!("# The static (state-based) trigger beside the dynamic trigger (Euler dt = 1e-5)\n\nThe static trigger fires both layers at once, so its two event counts are equal. The appendix bound is the paper's; the direct bound is `1 / sqrt(M_x^2/a^2 + M_z^2/b^2)` from `||e_x|| <= M_x tau`, `||e_z|| <= M_z tau`.\n\n{}", st.md()),
    )?;

    // Integrators.
    let mut it = Table::new(&[
        "scenario",
        "events physical (Euler / adaptive)",
        "events auxiliary (Euler / adaptive)",
        "smallest interval physical [s] (Euler / adaptive)",
        "smallest interval auxiliary [s] (Euler / adaptive)",
        "largest |x difference|",
        "largest |z difference|",
        "x0 - x_avg at t_end (Euler / adaptive)",
        "run time [s] (Euler / adaptive)",
        "steps (Euler / adaptive)",
    ]);
    let mut pairs: Vec<String> = NAMES.iter().map(|n| n.to_string()).collect();
    pairs.extend(BETAS.iter().map(|b| format!("static-beta{b}")));
    for name in &pairs {
        let e = res.get(&format!("{name}-euler"));
        let a = res.get(&format!("{name}-adaptive"));
        let sd = state_difference(e, a);
        let mx = sd.iter().map(|r| r.1).fold(0.0, f64::max);
        let mz = sd.iter().map(|r| r.2).fold(0.0, f64::max);
        let (se, sa) = (&e.summary, &a.summary);
        it.row(vec![
            name.clone(),
            format!(
                "{} / {}",
                se.events.physical.count, sa.events.physical.count
            ),
            format!(
                "{} / {}",
                se.events.auxiliary.count, sa.events.auxiliary.count
            ),
            format!(
                "{} / {}",
                s5(se.events.physical.min_interval),
                s5(sa.events.physical.min_interval)
            ),
            format!(
                "{} / {}",
                s5(se.events.auxiliary.min_interval),
                s5(sa.events.auxiliary.min_interval)
            ),
            format!("{mx:.3e}"),
            format!("{mz:.3e}"),
            format!(
                "{:.5} / {:.5}",
                se.final_state.leader_minus_avg, sa.final_state.leader_minus_avg
            ),
            format!("{:.3} / {:.3}", e.seconds, a.seconds),
            format!("{} / {}", se.stats.steps, sa.stats.steps),
        ]);
    }
    write(out, "integrators.csv", &it.csv())?;
    write(
        out,
        "integrators.md",
        &format!("# Forward Euler (dt = 1e-5, the paper's) against adaptive Dormand-Prince 5(4) with exact event location\n\nState differences on the common 0.01 s grid. Run times are wall times of one simulation while the runs share the machine's cores.\n\n{}", it.md()),
    )?;

    // Steady state.
    let mut ss = Table::new(&[
        "beta",
        "mean of x* (continuous coupling)",
        "x0 - mean x*",
        "x0 - x_avg, mean over the last tenth (Euler, event-triggered)",
        "x*",
    ]);
    for name in NAMES {
        let d = euler(res, name);
        if let Some(x) = steady_state(&d.sc, d.job.beta) {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            ss.row(vec![
                format!("{}", d.job.beta),
                format!("{m:.5}"),
                format!("{:.5}", d.sc.leader - m),
                format!("{:.5}", tail_error(d)),
                format!(
                    "[{}]",
                    x.iter()
                        .map(|v| format!("{v:.4}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ]);
        }
    }
    write(out, "steady-state.csv", &ss.csv())?;

    // Theorem 1 and the attack.
    let mut th = Table::new(&[
        "beta",
        "observed max ||d||",
        "||P_x||^2 max||d||^2 / c3",
        "eps (stated)",
        "||d|| that eps covers",
        "g1",
        "g2",
        "final ||xt||^2/g1^2 + ||z||^2/g2^2",
    ]);
    for name in &NAMES[1..] {
        let d = euler(res, name);
        let TriggerFile::Dynamic(dy) = &d.job.file.trigger else {
            continue;
        };
        let px2 = d.sc.norms.px.powi(2);
        let dmax = d.summary.attack.max_norm;
        th.row(vec![
            format!("{}", d.job.beta),
            format!("{dmax:.4}"),
            format!("{:.1}", px2 * dmax * dmax / dy.c3),
            format!("{}", paper::EPS),
            format!("{:.4}", (paper::EPS * dy.c3 / px2).sqrt()),
            s5(d.summary.bounds.g1),
            s5(d.summary.bounds.g2),
            d.summary
                .final_state
                .ellipse_value
                .map_or("-".into(), |v| format!("{v:.4}")),
        ]);
    }

    // Design checks.
    let mut dc = String::new();
    let mut checked: Vec<&Done> = NAMES.iter().map(|n| euler(res, n)).collect();
    checked.extend(
        BETAS
            .iter()
            .map(|b| res.get(&format!("static-beta{b}-euler"))),
    );
    for d in checked {
        let _ = writeln!(
            dc,
            "==== {} (scenarios/{}.toml) ====",
            d.job.id, d.job.scenario
        );
        dc += &format_report(&design_report(&d.sc));
        let _ = writeln!(
            dc,
            "after the run (observed max ||d|| = {:.6}, M_x = {:.4}, M_z = {:.4}):",
            d.summary.attack.max_norm,
            d.summary.bounds.observed_max_dx,
            d.summary.bounds.observed_max_dz
        );
        for c in &d.summary.conditions {
            let _ = writeln!(
                dc,
                "  [{}] {}: {}",
                if c.holds { " ok " } else { "FAIL" },
                c.name,
                c.detail
            );
        }
        if let Some(c) = bound_caveat(&d.summary) {
            let _ = writeln!(dc, "  => the MIET bounds of this run are {c}");
        }
        let (c1, c3) = match &d.job.file.trigger {
            TriggerFile::Dynamic(t) => (t.c1, t.c3),
            TriggerFile::Static(t) => (t.c1, t.c3),
            _ => (0.0, 0.0),
        };
        if c1 > 0.0 {
            let _ = writeln!(
                dc,
                "  with the paper's stated lmin(Q_x) = {}: c3 + c1*beta = {:.6} < {} ({}); computed lmin(Q_x) = {:.6}",
                paper::STATED_LMIN_QX,
                c3 + c1 * d.job.beta,
                paper::STATED_LMIN_QX,
                if c3 + c1 * d.job.beta < paper::STATED_LMIN_QX { "holds" } else { "fails" },
                d.sc.design.lmin_qx
            );
        }
        dc.push('\n');
    }
    write(out, "design-check.txt", &dc)?;

    let ex = experiment_table(res);
    write(out, "experiment.csv", &ex.csv())?;

    let cl = claims(res);
    let mut ct = Table::new(&["claim", "holds", "detail"]);
    for c in &cl {
        ct.row(vec![c.claim.clone(), c.verdict().into(), c.detail.clone()]);
    }
    write(out, "claims.csv", &ct.csv())?;

    Ok(Tables {
        table1: t1,
        sweep: sw,
        statik: st,
        integrators: it,
        steady: ss,
        theorem1: th,
        claims: cl,
        design_check: dc,
        experiment: ex,
    })
}

/// One row per robot of every experiment run (the three scenarios and the attacked one
/// with the wrapped target): final position, saturation, commanded inputs and limits.
fn experiment_table(res: &Results) -> Table {
    let mut t = Table::new(&[
        "scenario",
        "beta",
        "attack_target",
        "robot",
        "radius_m",
        "x_final_rad",
        "x0_minus_x_final_rad",
        "saturated_fraction",
        "max_commanded_w_rad_s",
        "w_limit_rad_s",
        "max_commanded_v_m_s",
        "v_limit_m_s",
        "max_radius_error_m",
        "events_physical",
        "events_auxiliary",
        "min_interval_physical_s",
        "min_interval_auxiliary_s",
    ]);
    let mut runs = res.experiment();
    runs.extend(res.group(Group::WrappedTarget));
    for d in runs {
        let (Some(r), Some(u)) = (&d.summary.robots, &d.sc.robots) else {
            continue;
        };
        let s = &d.summary;
        for i in 0..r.radii.len() {
            let x = s.final_state.x[i];
            t.row(vec![
                d.job.id.clone(),
                format!("{}", d.job.beta),
                attack_target(&d.sc).map_or("-".into(), |v| format!("{v}")),
                format!("{}", i + 1),
                format!("{}", r.radii[i]),
                format!("{x:.6}"),
                format!("{:.6}", d.sc.leader - x),
                format!("{:.6}", r.saturated_fraction[i]),
                format!("{:.6}", r.max_abs_w[i]),
                format!("{:.6}", r.turn_limit[i]),
                format!("{:.6}", r.max_abs_v[i]),
                format!("{}", u.max_speed),
                format!("{:.3e}", r.max_radius_error[i]),
                s.events.physical.count.to_string(),
                s.events.auxiliary.count.to_string(),
                s.events
                    .physical
                    .min_interval
                    .map_or("-".into(), |v| format!("{v:.6e}")),
                s.events
                    .auxiliary
                    .min_interval
                    .map_or("-".into(), |v| format!("{v:.6e}")),
            ]);
        }
    }
    t
}

/// The one-line verdict `reproduce` ends with: how many of the paper's claims hold and,
/// when the only failure is Theorem 1's ellipse while its assumption on `eps` fails, why
/// that failure is expected.
pub fn verdict(res: &Results, claims: &[Claim]) -> String {
    let failed: Vec<&Claim> = claims.iter().filter(|c| !c.holds).collect();
    let n = claims.len();
    let hold = claims.iter().filter(|c| c.confirmed()).count();
    let open: Vec<&str> = claims
        .iter()
        .filter(|c| c.holds && !c.guaranteed)
        .map(|c| c.claim.split(':').next().unwrap_or(&c.claim))
        .collect();
    let open = match open.len() {
        0 => String::new(),
        1 => format!(
            ", {} is observed but not guaranteed (a condition it rests on fails)",
            open[0]
        ),
        k => format!(
            ", {k} are observed but not guaranteed ({}: a condition they rest on fails)",
            open.join(", ")
        ),
    };
    if failed.is_empty() {
        return if open.is_empty() {
            format!("verdict: all {n} checked claims of the paper hold in these runs.")
        } else {
            format!("verdict: {hold} of {n} claims hold{open}.")
        };
    }
    let main: Vec<&Done> = NAMES[1..].iter().map(|n| euler(res, n)).collect();
    let eps_fails = main.iter().any(|d| {
        d.summary
            .conditions
            .iter()
            .any(|c| c.name.starts_with("eps >") && !c.holds)
    });
    if failed.len() == 1 && failed[0].claim.starts_with("Theorem 1") && eps_fails {
        let dmax = main
            .iter()
            .map(|d| d.summary.attack.max_norm)
            .fold(0.0, f64::max);
        let covered = main
            .iter()
            .filter_map(|d| match &d.job.file.trigger {
                TriggerFile::Dynamic(t) => Some((paper::EPS * t.c3).sqrt() / d.sc.norms.px),
                _ => None,
            })
            .fold(0.0, f64::max);
        return format!(
            "verdict: {hold} of {n} claims hold{open}; the [FAIL] on Theorem 1 is expected: the paper's own example violates the theorem's assumption eps > ||P_x||^2 Dbar^2 / c3 (eps = {} covers attacks up to ||d|| = {covered:.2}, the offset attack reaches up to {dmax:.2}), so the theorem does not apply to it (report.html, \"Where this differs from the paper\").",
            paper::EPS
        );
    }
    format!(
        "verdict: {} of {n} claims FAIL unexpectedly ({}){open}; see report.html and claims.csv.",
        failed.len(),
        failed
            .iter()
            .map(|c| c.claim.as_str())
            .collect::<Vec<_>>()
            .join("; ")
    )
}

/// Prints Table I and the claims.
pub fn print_overview(res: &Results) {
    println!("Table I (smallest inter-event time, Euler dt = 1e-5):");
    println!(
        "  {:<10} {:>5} {:>9} {:>9} {:>9}",
        "layer", "beta", "paper", "ours", "rel"
    );
    for layer in Layer::BOTH {
        let table = match layer {
            Layer::Physical => TABLE1_PHYSICAL,
            Layer::Auxiliary => TABLE1_AUXILIARY,
        };
        for (k, name) in NAMES[1..].iter().enumerate() {
            let m = layer_events(&euler(res, name).summary, layer).min_interval;
            println!(
                "  {:<10} {:>5} {:>9.5} {:>9} {:>9}",
                layer.name(),
                BETAS[k],
                table[k],
                s5(m),
                pct(m.map(|v| v / table[k] - 1.0))
            );
        }
    }
    for c in claims(res) {
        println!("  [{}] {}: {}", c.tag(), c.claim, c.detail);
    }
}

// ---------------------------------------------------------------------------------------
// The page.

const CSS: &str = "body{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.7em}h2{margin-top:2em;border-bottom:1px solid #ccc;padding-bottom:.2em}
figure{margin:1.5em 0;break-inside:avoid;page-break-inside:avoid}figure svg{width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:.92em;color:#444;margin-top:.4em}
table{border-collapse:collapse;margin:1em 0;font-size:.88em;display:block;overflow-x:auto;max-width:100%}td,th{border:1px solid #bbb;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f2f2f2}pre{background:#f7f7f7;padding:.8em;font-size:.8em;white-space:pre-wrap;overflow-wrap:anywhere}
code{background:#f2f2f2;padding:0 .2em}.ok{color:#067d3a;font-weight:bold}.fail{color:#b00020;font-weight:bold}.warn{color:#8a5a00;font-weight:bold}
h2,h3{break-after:avoid;page-break-after:avoid}
figure.plane{max-width:900px;margin-left:auto;margin-right:auto}";

fn figure_html(svgs: &[(String, String)], stem: &str, caption: &str) -> String {
    let svg = svgs
        .iter()
        .find(|(s, _)| s == stem)
        .map(|(_, v)| v.trim_start_matches(|c| c != '<').to_string())
        .unwrap_or_default();
    let svg = match svg.find("<svg") {
        Some(i) => svg[i..].to_string(),
        None => svg,
    };
    format!(
        "<figure id=\"{stem}\">\n{svg}\n<figcaption>{caption} Files: <code>{stem}.png</code>, <code>{stem}.svg</code>.</figcaption>\n</figure>\n"
    )
}

fn claims_html(cl: &[Claim]) -> String {
    let mut s = String::from(
        "<table>\n<thead><tr><th>claim</th><th>holds</th><th>numbers</th></tr></thead>\n<tbody>\n",
    );
    for c in cl {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td class=\"{}\">{}</td><td>{}</td></tr>",
            esc(&c.claim),
            c.class(),
            c.verdict(),
            esc(&c.detail)
        );
    }
    s + "</tbody>\n</table>\n"
}

fn calibration_table(c: &Calibration) -> Table {
    let mut t = Table::new(&[
        "layer",
        "beta",
        "paper [s]",
        "adaptive [s]",
        "relative",
        "Euler dt = 1e-5 [s]",
        "relative",
    ]);
    for l in c.table1() {
        t.row(vec![
            l.layer.to_string(),
            format!("{}", l.beta),
            format!("{}", l.paper),
            s5(l.adaptive),
            pct(l.adaptive_rel),
            s5(l.euler),
            pct(l.euler_rel),
        ]);
    }
    t
}

fn max_abs_rel(c: &Calibration) -> f64 {
    c.euler
        .relative_errors()
        .iter()
        .flatten()
        .map(|v| v.map_or(f64::INFINITY, f64::abs))
        .fold(0.0, f64::max)
}

fn max_abs_diff(c: &Calibration) -> f64 {
    let e = &c.euler;
    (0..3)
        .flat_map(|k| {
            [
                e.physical[k].map(|v| (v - TABLE1_PHYSICAL[k]).abs()),
                e.auxiliary[k].map(|v| (v - TABLE1_AUXILIARY[k]).abs()),
            ]
        })
        .map(|v| v.unwrap_or(f64::INFINITY))
        .fold(0.0, f64::max)
}

fn vec_str(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|x| format!("{x:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// The inline SVG figures of one robot scenario of the experiment.
pub struct ExperimentSvgs {
    /// The run's id, also its folder under `experiment/`.
    pub id: String,
    /// (title, SVG document): the plane view, then the angular positions with the events.
    pub figures: Vec<(String, String)>,
}

/// The robots of one experiment run: final positions, saturation, inputs against limits.
fn robot_table(d: &Done) -> Table {
    let mut t = Table::new(&[
        "robot",
        "circle radius [m]",
        "x_i(t_end) [rad]",
        "x0 - x_i(t_end) [rad]",
        "time saturated",
        "largest commanded |w| / limit [rad/s]",
        "largest commanded |v| / limit [m/s]",
    ]);
    let (Some(r), Some(u)) = (&d.summary.robots, &d.sc.robots) else {
        return t;
    };
    let f = &d.summary.final_state;
    for i in 0..r.radii.len() {
        t.row(vec![
            format!("robot {}", i + 1),
            format!("{}", r.radii[i]),
            format!("{:.4}", f.x[i]),
            format!("{:+.4}", d.sc.leader - f.x[i]),
            format!("{:.1}%", 100.0 * r.saturated_fraction[i]),
            format!("{:.3} / {:.3}", r.max_abs_w[i], r.turn_limit[i]),
            format!("{:.3} / {}", r.max_abs_v[i], u.max_speed),
        ]);
    }
    t.row(vec![
        "mean (x_avg)".into(),
        "-".into(),
        format!("{:.4}", f.x_avg),
        format!("{:+.4}", f.leader_minus_avg),
        "-".into(),
        "-".into(),
        "-".into(),
    ]);
    t
}

/// The events of both layers of one experiment run.
fn layer_table(d: &Done) -> Table {
    let mut t = Table::new(&[
        "layer",
        "events",
        "smallest interval [s]",
        "mean interval [s]",
        "Theorem 2 bound [s] (observed M)",
    ]);
    let mark = bound_mark(&d.summary);
    for layer in Layer::BOTH {
        let e = layer_events(&d.summary, layer);
        let bound = match layer {
            Layer::Physical => d.summary.bounds.miet_physical,
            Layer::Auxiliary => d.summary.bounds.miet_auxiliary,
        };
        t.row(vec![
            layer.name().into(),
            e.count.to_string(),
            s5(e.min_interval),
            s5(e.mean_interval),
            format!("{}{mark}", s5(bound)),
        ]);
    }
    t
}

/// Smallest and largest of some values, written as `a to b` with `digits` decimals.
fn span(v: impl IntoIterator<Item = f64>, digits: usize) -> String {
    let (lo, hi) = v
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    format!("{lo:.digits$} to {hi:.digits$}")
}

/// `x0 - x_i(t_end)` of each robot.
fn leader_gaps(d: &Done) -> Vec<f64> {
    d.summary
        .final_state
        .x
        .iter()
        .map(|x| d.sc.leader - x)
        .collect()
}

fn svg_only(svg: &str) -> &str {
    svg.find("<svg").map_or(svg, |i| &svg[i..])
}

/// The section "The experiment, in simulation".
fn experiment_html(res: &Results, experiment: &[ExperimentSvgs]) -> String {
    let mut h = String::from("<h2 id=\"experiment\">The experiment, in simulation</h2>\n");
    let runs = res.experiment();
    let Some(first) = runs.first() else {
        return h + "<p>No robot scenario was run.</p>\n";
    };
    let sc = &first.sc;
    let radii = sc
        .robots
        .as_ref()
        .map(|u| {
            u.radii
                .iter()
                .map(|r| format!("{r}"))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .unwrap_or_default();
    let _ = writeln!(
        h,
        "<p>The paper's Section \"Experiments\" runs the same scheme on three Khepera IV robots, each held on its own circle (radii {radii} m) by <code>v_i = r_i w_i</code> with heading <code>th_i = x_i + pi/2</code>, so that consensus of the headings is consensus of the angular positions <code>x_i</code>; all-to-all graph, leader set-point <code>x0 = 2 pi - 0.5 = {:.5}</code> rad, the mirror design and the dynamic trigger of the simulation section. Here the robots are simulated: unicycle kinematics <code>p' = v [cos th, sin th]</code>, <code>th' = w</code> as agent dynamics of the library, the commanded turn rate saturated at the robots' limits, {} s with the adaptive integrator. Each scenario's files (what <code>auxlayer run</code> writes: <code>plane.png</code>/<code>.svg</code>, <code>angles.png</code>/<code>.svg</code>, <code>robots.gif</code>, <code>robots.csv</code>, <code>trajectory.csv</code>, <code>events.csv</code>, <code>summary.json</code>) are in <code>experiment/&lt;scenario&gt;/</code>, the scenario files in <code>scenarios/</code>, and every robot's numbers in <code>experiment.csv</code>.</p>",
        sc.leader,
        sc.t_end
    );
    for (k, d) in runs.iter().enumerate() {
        let id = &d.job.id;
        let attack = attack_target(&d.sc).map_or(String::new(), |t| format!(", x_ad = {t}"));
        let _ = writeln!(
            h,
            "<h3 id=\"experiment-{id}\">{} (beta = {}{attack})</h3>",
            EXPERIMENT_TITLES.get(k).copied().unwrap_or("Scenario"),
            d.job.beta
        );
        let figs = experiment
            .iter()
            .find(|e| e.id == *id)
            .map(|e| e.figures.as_slice())
            .unwrap_or_default();
        let figure = |j: usize| -> String {
            let Some((title, svg)) = figs.get(j) else {
                return String::new();
            };
            let (stem, what) = if j == 0 {
                ("plane", "The three circles, each robot's path from its start pose (hollow arrow) to its end pose (filled arrow; arrows show the headings) and the leader's ray from the centre at angle <code>x0</code>.")
            } else {
                ("angles", "Top: the angular positions <code>x_i</code>, real-valued (not wrapped), with the leader's value and, under attack, the attacker's target; below: a stem at each event of each layer whose height is the inter-event time (logarithmic), with the Theorem 2 bound.")
            };
            format!(
                "<figure id=\"experiment-{id}-{stem}\"{}>\n{}\n<figcaption>{}. {what} Files: <code>experiment/{id}/{stem}.png</code>, <code>experiment/{id}/{stem}.svg</code>.</figcaption>\n</figure>\n",
                if j == 0 { " class=\"plane\"" } else { "" },
                svg_only(svg),
                esc(title)
            )
        };
        let f = &d.summary.final_state;
        // One column: the plane view at a readable size, then the numbers.
        h += &figure(0);
        let _ = writeln!(
            h,
            "<p>At <code>t = {}</code> s: <code>x0 - x_avg = {:+.4}</code> rad; largest <code>|x_i - x0|</code> over the last tenth {} rad. Animation of the robots on their circles, with the time shown: <a href=\"experiment/{id}/robots.gif\">experiment/{id}/robots.gif</a>. Rerun: <code>auxlayer run scenarios/{}.toml</code>.</p>",
            d.summary.t_final,
            f.leader_minus_avg,
            f.max_abs_error_last_tenth.map_or("n/a".to_string(), |v| format!("{v:.4}")),
            d.job.scenario
        );
        h += &robot_table(d).html();
        h += &layer_table(d).html();
        h += &figure(1);
    }

    // What differs from the paper's experiment, with the numbers of these runs.
    h += "<h3 id=\"experiment-differences\">What differs from the paper's experiment</h3>\n<ul>\n";
    let mut li = |s: String| {
        h += &format!("<li>{s}</li>\n");
    };
    let radius_error = runs
        .iter()
        .filter_map(|d| d.summary.robots.as_ref())
        .flat_map(|r| r.max_radius_error.iter().copied())
        .fold(0.0, f64::max);
    li(format!("<b>No hardware.</b> The paper runs the physical layer and the motion capture on one PC, the auxiliary layer on a second PC linked through a router, and commands the robots over Wi-Fi. Here both layers are one simulation: the inputs act continuously, the positions are known without error (the robots stay on their circles to {radius_error:.1e} m), and nothing is sampled, noisy or delayed. Those effects are options of a scenario, all off here: <code>[hardware] controller_rate</code> (zero-order hold), <code>measurement_noise</code> (seeded) and <code>delay</code> (on the inter-layer messages)."));
    let limits = sc.robots.as_ref().map_or(String::new(), |u| {
        u.turn_limit
            .iter()
            .map(|w| format!("{w:.3}"))
            .collect::<Vec<_>>()
            .join(", ")
    });
    li(format!("<b>Speed limits.</b> The paper says large beta saturates the actuators but gives no limits. We use the Khepera IV defaults from K-Team's specification: top speed {DEFAULT_MAX_SPEED} m/s and wheel base {} mm, so <code>|v| &lt;= {DEFAULT_MAX_SPEED}</code> m/s and <code>|w| &lt;= 2 * {DEFAULT_MAX_SPEED} / {KHEPERA_WHEEL_BASE} = {DEFAULT_MAX_TURN_RATE:.2}</code> rad/s (turning on the spot). On a circle <code>v = r w</code>, so the speed limit binds first: <code>|w_i| &lt;= {DEFAULT_MAX_SPEED} / r_i</code> = {limits} rad/s for the three robots. The tables give the largest commanded input (before saturation) against these limits.", KHEPERA_WHEEL_BASE * 1000.0));
    let pinned = sc
        .file
        .physical
        .pinned
        .iter()
        .map(|p| p.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    li(format!("<b>Pinning and other values the paper does not give.</b> The paper does not say which robots hear the set-point; we pin robot {pinned} only, as in its simulation section (<code>--set physical.pinned=[1,2,3]</code> pins all). Also ours: <code>c1, c2, c3</code> (within the constraints for this graph), <code>Omega</code>, the initial positions <code>x(0) = {}</code> and the horizon ({} s).", vec_str(&sc.file.physical.initial), sc.t_end));
    let attacked = runs.iter().find(|d| d.job.id == "paper-robots-attack");
    let wrapped = res
        .group(Group::WrappedTarget)
        .into_iter()
        .find(|d| d.job.id == WRAPPED_ID);
    if let (Some(a), Some(w)) = (attacked, wrapped) {
        let target = attack_target(&a.sc).unwrap_or(f64::NAN);
        li(format!("<b>The attacker's target.</b> The paper reports the attacked robots ending near <code>x0</code>. With <code>x_ad = {target}</code> read on the real line, as the paper's consensus law does, the target lies <code>x0 - x_ad = {:.4}</code> rad below <code>x0</code>, and the robots settle at <code>x_i(t_end)</code> = {}, that is {} rad below <code>x0</code> (<code>x0 - x_avg = {:.3}</code>). A controller that wraps angle differences to <code>(-pi, pi]</code> sees the target 1 rad ahead of <code>x0</code> instead; with <code>x_ad = 0.5 + 2 pi = {:.5}</code> (run <code>experiment/{WRAPPED_ID}/</code>, numbers only; alone: <code>auxlayer run scenarios/paper-robots-attack.toml --set attack.target={}</code>) the robots end {} rad ahead of <code>x0</code> (<code>x_i(t_end)</code> = {}), nearer to what the paper shows. Which reading the paper's controller used, it does not say.",
            a.sc.leader - target,
            vec_str(&a.summary.final_state.x),
            span(leader_gaps(a), 2),
            a.summary.final_state.leader_minus_avg,
            attack_target(&w.sc).unwrap_or(f64::NAN),
            attack_target(&w.sc).unwrap_or(f64::NAN),
            span(leader_gaps(w).into_iter().map(|g| -g), 2),
            vec_str(&w.summary.final_state.x)
        ));
    }
    let sat = runs.iter().find(|d| d.job.id == "paper-robots-saturation");
    if let (Some(s), Some(a)) = (sat, attacked) {
        let frac = |d: &Done| {
            d.summary.robots.as_ref().map_or(String::new(), |r| {
                span(r.saturated_fraction.iter().map(|f| 100.0 * f), 0)
            })
        };
        let worst = |d: &Done| {
            d.summary.robots.as_ref().map_or(f64::NAN, |r| {
                r.max_abs_w
                    .iter()
                    .zip(&r.turn_limit)
                    .map(|(w, l)| w / l)
                    .fold(0.0, f64::max)
            })
        };
        li(format!("<b>Large beta saturates, as the paper says.</b> At beta = {} the robots' inputs are at their limits {}% of the time (at beta = {}: {}%), the commanded turn rate reaches {:.0} times the limit (at beta = {}: {:.0} times), and the auxiliary layer's smallest inter-event time is {} s ({} events in {} s) against {} s at beta = {}: far below one cycle of a controller running at, say, 100 Hz, the \"practical Zeno\" behaviour the paper names. The error to the leader is smaller at large beta (<code>x0 - x_avg = {:.3}</code> against {:.3}), as in the simulation section.",
            s.job.beta,
            frac(s),
            a.job.beta,
            frac(a),
            worst(s),
            a.job.beta,
            worst(a),
            s5(s.summary.events.auxiliary.min_interval),
            s.summary.events.auxiliary.count,
            s.sc.t_end,
            s5(a.summary.events.auxiliary.min_interval),
            a.job.beta,
            s.summary.final_state.leader_minus_avg,
            a.summary.final_state.leader_minus_avg
        ));
    }
    h += "</ul>\n";
    h
}

/// Writes `report.html`.
pub fn write_html(
    out: &Path,
    res: &Results,
    svgs: &[(String, String)],
    experiment: &[ExperimentSvgs],
    scenario_files: &[(String, String)],
    tables: &Tables,
    seconds: f64,
) -> Result<()> {
    let p = &res.set.params;
    let sc1 = &euler(res, "beta1").sc;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>auxlayer: reproduction of the simulation section</title>\n<style>{CSS}</style>\n</head>\n<body>\n"
    );
    let _ = write!(
        h,
        "<h1>Event-triggered resilient consensus with an auxiliary layer: the paper's simulation section, reproduced</h1>\n\
<p>Purohit and Jain, \"On Event-Triggered Resilient Consensus Using Auxiliary Layer\", Section \"Simulation Example\". \
Five followers on the paper's graph, leader <code>x0 = 7.33861</code>, the offset attack with <code>x_ad = -5</code>, the mirror design <code>H = K = G = A</code>, \
the dynamic trigger (one triggering condition per layer, each with its internal variable) with <code>sigma1 = sigma2 = 1</code>, <code>eps = 186.39439</code>, <code>mu = 0.27775</code>, and forward Euler with <code>dt = 1e-5</code>, as in the paper; \
every run is repeated with the adaptive Dormand-Prince 5(4) integrator with exact event location. \
The values the paper does not give were calibrated (section <a href=\"#calibration\">Calibration</a>). \
The paper's experiment, three robots on circles, is simulated in the section <a href=\"#experiment\">The experiment, in simulation</a>.</p>\n\
<p>Written by <code>auxlayer reproduce</code> in {seconds:.2} s ({} runs, {} of them with Euler at <code>dt = 1e-5</code> over 20 s; simulations {:.2} s on {} threads). Paper scenarios: {}. \
Everything on this page is in the output folder as files: figures (PNG, SVG), <code>table1.csv</code>, <code>table1.md</code>, <code>sweep.csv</code>, <code>static.csv</code>, <code>integrators.csv</code>, <code>steady-state.csv</code>, <code>claims.csv</code>, <code>design-check.txt</code>, \
<code>runs/&lt;run&gt;/</code> (trajectory.csv, events.csv, summary.json, scenario.toml), <code>experiment.csv</code>, <code>experiment/&lt;scenario&gt;/</code> and <code>scenarios/</code>.</p>\n",
        res.done.len(),
        res.done.iter().filter(|d| d.job.method == paper::Integrator::Euler).count(),
        res.sim_seconds,
        rayon::current_num_threads(),
        esc(&res.set.origin)
    );
    h += "<h2 id=\"claims\">The paper's claims, checked</h2>\n";
    h += &claims_html(&tables.claims);

    h += "<h2 id=\"figures\">Figures</h2>\n";
    h += &figure_html(svgs, "fig1-no-auxiliary-layer", "Figure 1 (paper Fig. \"single_layer\"): without the auxiliary layer the attack <code>d = -A x + 1 x_ad - x - B x0</code> cancels the consensus law, <code>x_i' = x_ad - x_i</code>, and every agent goes to -5. Rerun: <code>auxlayer run scenarios/beta0.toml</code>.");
    for (k, name) in NAMES[1..].iter().enumerate() {
        let paper_fig = [
            "paper Fig. \"Sim_1\"",
            "paper Fig. \"Sim_25\"",
            "no figure in the paper; Table I's third column",
        ][k];
        h += &figure_html(
            svgs,
            &format!("fig2-{name}"),
            &format!("Figure 2, beta = {} ({paper_fig}): (a) physical states with <code>x_avg</code> dash-dotted, the leader and the attacker's target; (b) auxiliary states; (c) a stem at each event whose height is the inter-event time, one row per layer. Rerun: <code>auxlayer run scenarios/{name}.toml</code>.", BETAS[k]),
        );
    }
    h += &figure_html(svgs, "fig3-error", "Figure 3 (paper Fig. \"Error\"): <code>x0 - x_avg(t)</code> for beta = 0, 1, 2.5 and 5. The error shrinks as beta grows, as the paper says; it does not vanish: see <a href=\"#steady\">the steady state</a>.");
    h += &figure_html(svgs, "fig4-table1", "Figure 4: Table I drawn: the paper's smallest inter-event times (large markers), ours (lines) and the Theorem 2 lower bounds with the observed <code>M_x</code>, <code>M_z</code> (dotted).");
    h += &figure_html(svgs, "fig5-tradeoff", &format!("Figure 5 (the remark on the selection of beta): event counts of both layers and the final <code>|x0 - x_avg|</code> against beta, {} values in [0, 6], adaptive integrator, the constants <code>c1, c2, c3</code> of Table I's beta = 5 column for every beta (they satisfy the constraints for beta up to {:.2}; beyond, marked, the theorem no longer applies), at beta = 0 no inter-layer link. The dotted line is the equilibrium of the attacked system with continuous coupling. Rerun one point: <code>auxlayer run scenarios/sweep.toml --set auxiliary.beta=BETA</code>.", res.sweep_points, sweep_constraint_limit(res).unwrap_or(f64::NAN)));
    h += &figure_html(svgs, "fig6-static-trigger", &format!("Figure 6: the static, state-based trigger (one condition for both layers, so that both send at once, <code>kappa = {}</code>, the same <code>c1, c2, c3</code>, <code>eps</code> as stated and the <code>Dbar</code> that gives the same <code>Omega</code>) beside the dynamic one: error, cumulative events, and the static trigger's events at beta = 1 with its two MIET bounds. Rerun: <code>auxlayer run scenarios/static-beta1.toml</code>.", paper::STATIC_KAPPA));
    h += &figure_html(svgs, "fig7-integrators", "Figure 7: the paper's forward Euler (<code>dt = 1e-5</code>) against the adaptive integrator: the largest state difference over time and the difference of their mean states <code>x_avg</code>.");

    h += "<h2 id=\"table1\">Table I: smallest inter-event time against beta</h2>\n";
    h += "<p>Ours with the paper's Euler (<code>dt = 1e-5</code>) and with the adaptive integrator, the relative difference to the paper, event counts and the Theorem 2 bounds <code>tau_x >= (1/(2 M_x)) sqrt(c2 Omega / (beta ||P_z G||^2 + sigma1 c2))</code>, <code>tau_z >= (1/(2 M_z)) sqrt(c1 mu / (beta ||P_x K||^2 + sigma2 c1))</code> with the observed maxima <code>M</code>. The bounds are guaranteed only when every condition of the theorems holds; where one fails (here the assumption on <code>eps</code>, see <a href=\"#differences\">below</a>) they are marked <em>not guaranteed</em> (column \"bound guaranteed\"), and what the runs show is only that they were not violated. The paper's numbers are reached because the calibration fitted them: they confirm that the paper's simulation is consistent with its stated model, not that the model predicts them. (<code>table1.csv</code>, <code>table1.md</code>)</p>\n";
    h += &tables.table1.html();

    h += "<h2 id=\"tradeoff\">The trade-off over beta</h2>\n<p>The numbers of Figure 5 (<code>sweep.csv</code>).</p>\n";
    let _ = writeln!(
        h,
        "<details><summary>{} rows</summary>\n{}</details>",
        tables.sweep.rows.len(),
        tables.sweep.html()
    );

    h += "<h2 id=\"static\">The static trigger beside the dynamic one</h2>\n";
    h += "<p>The appendix derives <code>tau &gt;= (a^2 + b^2) / (2 (M_x a + M_z b))</code> with <code>a^2 = c2 kappa Omega / (beta ||P_z G||^2)</code>, <code>b^2 = c1 kappa Omega / (beta ||P_x K||^2)</code>. Its last step is not sound: from <code>||e_x||^2 &lt;= a^2</code> and <code>||e_z||^2 &lt;= b^2</code> (upper bounds) it concludes <code>a^2 + b^2 &lt;= rho tau</code>, but at the event only <code>||e_x||^2/a^2 + ||e_z||^2/b^2 = 1</code> holds, which gives <code>||e_x||^2 + ||e_z||^2 &gt;= min(a^2, b^2)</code>, not <code>a^2 + b^2</code>. \
The bound that does follow, from <code>||e_x|| &lt;= M_x tau</code>, <code>||e_z|| &lt;= M_z tau</code> and the threshold being at least <code>kappa Omega</code> (with the constraints holding), is <code>tau &gt;= 1 / sqrt(M_x^2/a^2 + M_z^2/b^2)</code> (<code>bounds.miet_static_direct</code>): this one is sound. With these numbers the appendix's value happens to lie below the direct one (for <code>a = b</code> it is <code>a/(M_x + M_z)</code> against <code>a/sqrt(M_x^2 + M_z^2)</code>), so both hold here; but it is not implied by its premises: with <code>a = 1</code>, <code>b = 100</code>, <code>M_x = 1</code>, <code>M_z = 0.01</code> it gives 2500 while <code>e_x</code> reaches its threshold at <code>tau = 1</code>. Both are listed with whether the run respects them. (<code>static.csv</code>, <code>static.md</code>)</p>\n";
    h += &tables.statik.html();

    h += "<h2 id=\"integrators\">The two integrators</h2>\n<p>Forward Euler checks the trigger after each step, so its inter-event times are multiples of <code>dt = 1e-5</code> and each event comes up to one step late; the adaptive integrator locates each event as the root of the trigger function on its dense output. The event sequences are close but not identical, and since every event changes the held samples, trajectories separate slowly. (<code>integrators.csv</code>, <code>integrators.md</code>)</p>\n";
    h += &tables.integrators.html();

    h += "<h2 id=\"design\">Design checks</h2>\n<p>The output of <code>auxlayer check</code> for each scenario, then the conditions once more with what the run observed, and the constraint with the paper's stated <code>lmin(Q_x)</code>. (<code>design-check.txt</code>)</p>\n";
    let _ = writeln!(h, "<pre>{}</pre>", esc(&tables.design_check));

    h += "<h2 id=\"parameters\">Parameters</h2>\n";
    let mut pt = Table::new(&["parameter", "value", "source"]);
    let given = "paper";
    let ours = "not in the paper: calibrated (auxlayer calibrate)";
    let tf = |k: usize| match &res.set.files[k].trigger {
        TriggerFile::Dynamic(d) => Some(d.clone()),
        _ => None,
    };
    pt.row(vec![
        "N, L_x, b".into(),
        format!(
            "5 agents, edges {:?}, pinned [1]",
            sc1.graph.edges_one_based()
        ),
        given.into(),
    ]);
    pt.row(vec![
        "x0, x_ad".into(),
        format!("{}, {}", sc1.leader, attack_target(sc1).unwrap_or(f64::NAN)),
        given.into(),
    ]);
    pt.row(vec![
        "design".into(),
        "mirror: H = K = G = A, P_x = P_z = I, D = A 1 = -b".into(),
        given.into(),
    ]);
    pt.row(vec![
        "sigma1, sigma2, eps, mu".into(),
        format!("1, 1, {}, {}", paper::EPS, paper::MU),
        given.into(),
    ]);
    pt.row(vec![
        "integrator".into(),
        "forward Euler, dt = 1e-5 (and adaptive DOPRI5, rtol = 1e-10, atol = 1e-12)".into(),
        "paper (adaptive: ours)".into(),
    ]);
    pt.row(vec![
        "matrix norm".into(),
        format!(
            "Frobenius: ||P_x|| = {:.5}, ||P_x K|| = ||P_z G|| = {:.5}",
            sc1.norms.px, sc1.norms.px_k
        ),
        "paper's notation section".into(),
    ]);
    for (k, b) in BETAS.iter().enumerate() {
        if let Some(d) = tf(k + 1) {
            pt.row(vec![
                format!("c1, c2, c3 at beta = {b}"),
                format!(
                    "{:.6}, {:.6}, {:.6} (c3 + c1 beta = {:.4}, c2 beta = {:.4}, lmin = {:.5})",
                    d.c1,
                    d.c2,
                    d.c3,
                    d.c3 + d.c1 * b,
                    d.c2 * b,
                    sc1.design.lmin_qx
                ),
                ours.into(),
            ]);
        }
    }
    pt.row(vec![
        "Omega".into(),
        format!("{:.6} (<= eps)", p.omega),
        ours.into(),
    ]);
    pt.row(vec!["x(0)".into(), vec_str(&p.x_init), ours.into()]);
    pt.row(vec!["z(0)".into(), vec_str(&p.z_init), ours.into()]);
    pt.row(vec![
        "eta0, nu0".into(),
        format!("{:.6}, {:.6}", p.eta0, p.nu0),
        ours.into(),
    ]);
    pt.row(vec![
        "horizon".into(),
        format!("{} s", p.t_end),
        "not in the paper: ours".into(),
    ]);
    pt.row(vec!["static trigger".into(), format!("kappa = {}, Dbar = sqrt((eps - Omega) c3) / ||P_x|| (same Omega as the dynamic trigger)", paper::STATIC_KAPPA), "not in the paper (it simulates only the dynamic trigger): ours".into()]);
    pt.row(vec![
        "recording".into(),
        "every 0.01 s and at every event".into(),
        "ours".into(),
    ]);
    h += &pt.html();

    h += "<h2 id=\"calibration\">Calibration</h2>\n";
    match &res.set.calibration {
        Some(c) => {
            let _ = writeln!(
                h,
                "<p>Command: <code>{}</code> (seeded, reproducible; {} evaluations in {:.0} s). It searches <code>c1 beta</code> and <code>c2 beta</code> log-uniformly in [0.001, 0.98] times <code>lmin</code> (so <code>c1 beta, c2 beta &lt; lmin(Q_x) = lmin(Q_z) = {:.5}</code> computed from <code>A</code>), sets <code>c3 = (lmin(Q_x) - c1 beta)/2</code> (half of the room left; <code>c3</code> does not enter the dynamic trigger when <code>Omega</code> is given, only the conditions), <code>Omega</code> log-uniformly in [1e-4 eps, eps], <code>x_i(0)</code> in [-10, 15], <code>z_i(0)</code> in [-10, 10], <code>eta0, nu0</code> in [0, 100]; loss = sum over the six numbers of <code>ln(ours/paper)^2</code>; {} random candidates, then Nelder-Mead from the best {} with the adaptive integrator; the finalists are confirmed with Euler <code>dt = 1e-5</code>. {}.</p>",
                esc(&c.command),
                c.evaluations,
                c.seconds,
                c.lmin_qx,
                c.samples,
                c.starts,
                esc(&crate::calibrate::loss_text(c))
            );
            h += &calibration_table(c).html();
            let diff = max_abs_diff(c);
            let _ = writeln!(
                h,
                "<p>Largest relative error of the six numbers (Euler): {:.2}%; largest absolute difference {diff:.1e} s{}.</p>",
                100.0 * max_abs_rel(c),
                if diff <= 1.0e-5 * (1.0 + 1e-6) {
                    ", at most one Euler step (1e-5 s), the resolution of the paper's numbers"
                } else {
                    ""
                }
            );
        }
        None => h += "<p>No calibration record was found beside the scenarios.</p>\n",
    }
    if let Some(s) = &res.set.shared {
        let _ = writeln!(
            h,
            "<p><b>One set for all three gains?</b> The paper says <code>c1, c2, c3</code> \"are selected randomly to satisfy the condition\", which involves beta, and does not say whether one set served all three gains. With one set (it must then satisfy the constraints at beta = 5, so <code>c1, c2 &lt; lmin/5</code>), <code>{}</code> reaches at best a loss of {}, largest relative error {:.0}%: with fixed <code>c1</code>, the auxiliary layer's smallest interval falls with beta much faster than the paper's (about as beta^-1.5, from the threshold <code>c1 (nu + mu) / (beta ||P_x K||^2 + sigma2 c1)</code> and <code>||z'||</code> growing with beta, against about beta^-0.8 in Table I). So we read the paper as choosing the constants per gain, and ship the per-gain set.</p>",
            esc(&s.command),
            crate::calibrate::loss(s.euler.loss),
            100.0 * max_abs_rel(s)
        );
        h += &calibration_table(s).html();
    }

    h += "<h2 id=\"differences\">Where this differs from the paper</h2>\n<ul>\n";
    let mut li = |s: String| {
        h += &format!("<li>{s}</li>\n");
    };
    li(format!("<b>Values the paper does not give</b>, and our choice: <code>c1, c2, c3</code> for each beta, <code>Omega</code>, the initial states <code>x(0) = {}</code>, <code>z(0) = {}</code>, <code>eta0 = {:.4}</code>, <code>nu0 = {:.4}</code> (all calibrated to Table I, see above); the horizon (20 s); the static trigger's <code>kappa = {}</code> and <code>Dbar</code>; the run without the auxiliary layer uses continuous coupling (with beta = 0 no inter-layer link carries anything). The calibrated initial states and <code>eta0, nu0</code> are one solution among many: the six numbers do not determine them.", vec_str(&p.x_init), vec_str(&p.z_init), p.eta0, p.nu0, paper::STATIC_KAPPA));
    li(format!("<b><code>lmin(Q_x)</code></b>: the paper states <code>lmin(Q_x) = {}</code> and <code>lmin(Q_z) = {:.5}</code>, but with <code>H = A</code> and <code>P_x = P_z = I</code> the matrices <code>Q_x = Q_z = -2A</code> are equal; computed, both are {:.5}. We use the computed value in every constraint; with the stated one, <code>c3 + c1 beta</code> could go up to 0.48967 and the theorem would not hold.", paper::STATED_LMIN_QX, paper::STATED_LMIN_QZ, sc1.design.lmin_qx));
    let th = &tables.theorem1.rows;
    let col = |j: usize| {
        th.iter()
            .map(|r| r[j].clone())
            .collect::<Vec<_>>()
            .join(", ")
    };
    li(format!(
        "<b><code>eps</code> against the attack</b>: Assumption 1 with Theorem 1 needs <code>eps &gt; ||P_x||^2 Dbar^2 / c3</code>. Along the runs at beta = 1, 2.5, 5 the attack reaches max <code>||d||</code> = {} (at consensus, <code>x = x0 1</code>, it would be <code>|x_ad - x0| sqrt(5) = {:.2}</code>), so <code>||P_x||^2 max||d||^2 / c3</code> = {} against <code>eps = {}</code>, which covers only <code>||d||</code> up to {}. The theorem's guarantee therefore does not cover the paper's own example; the design checks report it as a failed condition. The dynamic trigger still runs, with <code>Omega</code> given directly (the paper gives <code>eps</code> and not <code>Dbar</code>, so <code>Omega</code> is free in (0, eps]).</p>{}<p>",
        col(1),
        (attack_target(sc1).unwrap_or(0.0) - sc1.leader).abs() * (sc1.agents() as f64).sqrt(),
        col(2),
        paper::EPS,
        col(4),
        tables.theorem1.html()
    ));
    let outside: Vec<String> = th
        .iter()
        .filter(|r| r[7].parse::<f64>().is_ok_and(|v| v >= 1.0))
        .map(|r| format!("beta = {} ({})", r[0], r[7]))
        .collect();
    li(if outside.is_empty() {
        format!("<b>Theorem 1's ellipse</b> (<code>g1, g2</code> from <code>eps + mu</code>, table above) contains the final states at every beta; with <code>eps = {}</code> it is so large (<code>g1</code> = {}) that it says little about consensus.", paper::EPS, col(5))
    } else {
        format!("<b>Theorem 1's conclusion fails here</b>: the final states lie outside the ellipse <code>||xt||^2/g1^2 + ||z||^2/g2^2 &lt; 1</code> (<code>g1, g2</code> from <code>eps + mu</code>, table above) at {}, as can happen when its assumption on <code>eps</code> fails.", outside.join(", "))
    });
    let steady_rows: Vec<String> = tables
        .steady
        .rows
        .iter()
        .map(|r| {
            format!(
                "beta = {}: x0 - mean x* = {}, simulated {}",
                r[0], r[2], r[3]
            )
        })
        .collect();
    let b1_avg = tables
        .steady
        .rows
        .iter()
        .find(|r| r[0] == "1")
        .map(|r| r[1].clone())
        .unwrap_or_default();
    li(format!("<b id=\"steady\">The steady state is far from the leader for small beta.</b> With continuous coupling the attacked system has the equilibrium <code>x* = (I - beta^2 A)^-1 (x_ad 1 + beta^2 b x0)</code> (mirror design; from <code>x' = x_ad 1 - x + beta A z</code>, <code>z' = A z - beta A x - beta b x0</code>, since the attack cancels <code>A x + B x0</code>), which tends to <code>x0 1</code> only as beta grows (<code>A^-1 b = -1</code>), like 1/beta^2. At beta = 1 its mean is {b1_avg}: the agents settle closer to the attacker's target than to the leader, and the auxiliary states settle at <code>z* = beta (x* - x0 1)</code>, not at 0. The event-triggered runs oscillate around it: {}. The paper's claim that the error shrinks with beta holds; the claim of practical consensus at <code>x0</code> holds only in the loose sense of Theorem 1. (<code>steady-state.csv</code>)", steady_rows.join("; ")));
    li("<b>The appendix's MIET bound for the static trigger</b> is not sound (see <a href=\"#static\">above</a>); we report it beside the direct bound, which is.".into());
    li("<b>Theorem 2's bounds</b> need <code>M_x &gt;= ||x'||</code>, <code>M_z &gt;= ||z'||</code>, \"arbitrarily large constants\" in the paper; we use the maxima observed along each run, which makes the bounds as large as they can soundly be for that run.".into());
    li("<b>Typos we read through</b> in the paper: the single-layer system's equation, written with the Laplacian entry <code>l_ij</code>, is anti-consensus, the intent is the adjacency weight <code>a_ij</code>; the bound on the derivative of the auxiliary layer's squared sampling error should read <code>2 ||e_z|| M_z</code>; the <code>Dbar</code> terms are written inconsistently (<code>Dbar</code> or <code>Dbar^2</code>, <code>||P_x||</code> or <code>||P_z G||</code>), we use <code>||P_x||^2 Dbar^2 / c3</code>, the one the proof supports.".into());
    li("<b>beta = 5</b> appears in Table I but the paper shows figures only for beta = 1 and 2.5; Figure 2 here has all three.".into());
    li("<b>The integrator</b>: the paper's forward Euler detects events only at step ends, so each inter-event time is rounded up to a multiple of <code>dt</code>; Table I's five significant digits are at that resolution (1e-5 s). The adaptive integrator agrees on the smallest intervals to about that resolution (table above).".into());
    li("<b>Oscillation</b>: the paper's \"more oscillation with beta\" is checked with the total variation of <code>x_avg</code> per second over the second half of the run.".into());
    h += "</ul>\n";

    h += &experiment_html(res, experiment);

    h += "<h2 id=\"files\">Scenario files</h2>\n<p>Each figure reruns alone with <code>auxlayer run</code> (the files are in <code>scenarios/</code> of the output folder; the built-in paper scenarios are in the repository's <code>scenarios/paper/</code>).</p>\n";
    let mut ft = Table::new(&["file", "reproduces"]);
    for (f, w) in scenario_files {
        ft.row(vec![format!("scenarios/{f}"), w.clone()]);
    }
    h += &ft.html();
    h += "</body>\n</html>\n";
    write(out, "report.html", &h)
}
