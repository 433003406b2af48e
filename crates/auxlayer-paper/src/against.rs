//! The runs of the report's section "Against W-MSR": `auxlayer compare` (the library's
//! `compare`) on the paper's graph and attack, where W-MSR's condition fails, and on a
//! graph where it holds with a compromised agent. The scenarios are listed once, in
//! [`CASES`].

use crate::error::{Context, Result};
use crate::figures::{state_unit, TIME};
use auxlayer::compare::{compare, default_kinds, Outcome, DEFAULT_BAND};
use auxlayer::robustness::{graph_report, GraphReport};
use auxlayer::scenario::parse_file;
use auxlayer::Scenario;
use auxlayer_plot::{number, Figure, Legend, Panel, Series, Style};
use std::path::Path;

/// What a scenario of the section stands for, and so which claims are checked on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The paper's graph and attack: W-MSR's condition on the graph fails.
    PaperAttack,
    /// A graph where W-MSR's condition holds, with compromised agents.
    ConditionHolds,
}

/// One scenario of the section.
#[derive(Debug, Clone, Copy)]
pub struct Case {
    /// Its path in the repository.
    pub path: &'static str,
    /// Its text (built in).
    pub text: &'static str,
    /// What it stands for.
    pub role: Role,
}

/// The scenarios of the section "Against W-MSR", in the order of the page.
pub const CASES: [Case; 2] = [
    Case {
        path: "scenarios/compare/paper-attack.toml",
        text: include_str!("../../../scenarios/compare/paper-attack.toml"),
        role: Role::PaperAttack,
    },
    Case {
        path: "scenarios/compare/ring10-byzantine.toml",
        text: include_str!("../../../scenarios/compare/ring10-byzantine.toml"),
        role: Role::ConditionHolds,
    },
];

/// The band of the settling time: reaching the leader is staying within it to the end.
pub const BAND: f64 = DEFAULT_BAND;

/// The smallest tracking error drawn on the log axis (an exact zero has no logarithm).
pub const FLOOR: f64 = 1e-16;

/// One scenario under every built-in protocol.
pub struct Compared {
    /// The scenario it ran.
    pub case: Case,
    /// The validated scenario.
    pub sc: Scenario,
    /// Its graph's robustness and W-MSR's condition, as `auxlayer check` reports them.
    pub graph: GraphReport,
    /// One outcome per protocol, in the order of [`default_kinds`].
    pub outcomes: Vec<Outcome>,
}

impl Compared {
    /// The outcome of one protocol.
    pub fn outcome(&self, protocol: &str) -> Option<&Outcome> {
        self.outcomes.iter().find(|o| o.protocol == protocol)
    }
}

/// Runs one scenario of the section under every built-in protocol.
pub fn run_case(case: Case) -> Result<Compared> {
    let origin = Path::new(case.path);
    let stem = origin
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or(case.path);
    let file = parse_file(case.text, origin, &[])
        .with_context(|| format!("the built-in {}", case.path))?;
    let sc = Scenario::from_file(file, stem).with_context(|| format!("scenario {stem}"))?;
    let outcomes = compare(&sc, &default_kinds(), BAND)
        .with_context(|| format!("comparing the protocols on {stem}"))?;
    Ok(Compared {
        case,
        graph: graph_report(&sc),
        sc,
        outcomes,
    })
}

/// Runs every scenario of [`CASES`], in order.
pub fn run() -> Result<Vec<Compared>> {
    CASES.iter().map(|c| run_case(*c)).collect()
}

pub use auxlayer::compare::continuous_links;

/// The tracking error `max_i |x_i - x0|` of each protocol over time, on a log axis
/// labelled `y_label`, with the band (see [`band_note`] for when it is left out, and
/// the axis then linear if the errors stay within a decade). A protocol whose run coincides with an earlier one's (W-MSR under its
/// event-triggered form, whose broadcasts change little) stays visible: every protocol
/// has its own dash, and the ones drawn first are wider, so that a later one runs inside
/// an earlier one.
pub fn error_panel(y_label: &str, outcomes: &[Outcome], band: f64) -> Panel {
    let far = band_note(outcomes, band).is_some();
    // Errors within one decade and no band to show: a linear axis labels them better
    // than a log axis with one tick.
    let (lo, hi) = outcomes
        .iter()
        .flat_map(|o| o.error.iter().copied())
        .filter(|e| e.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(l, h), e| (l.min(e), h.max(e)));
    let log = !(far && lo > 0.0 && hi < 10.0 * lo);
    let mut panel = Panel::new(y_label).log_y(log).legend(Legend::Right);
    for (c, o) in outcomes.iter().enumerate() {
        let y: Vec<f64> = o.error.iter().map(|e| e.max(FLOOR)).collect();
        panel = panel.series(
            Series::line(o.protocol.clone(), o.t.clone(), y)
                .color(c)
                .style(PROTOCOL_STYLES[c % PROTOCOL_STYLES.len()])
                .width(PROTOCOL_WIDTHS[c % PROTOCOL_WIDTHS.len()]),
        );
    }
    if far {
        return panel;
    }
    panel.hline(band, format!("band {}", number(band)))
}

/// When every protocol's tracking error stays above ten times the band, the band is
/// left out of [`error_panel`] (drawn, it would stretch the log axis so far down that the
/// curves fill its top tenth), and this note says so for the panel's title:
/// `band 0.05 below the axis: no error comes below 5.91`.
pub fn band_note(outcomes: &[Outcome], band: f64) -> Option<String> {
    let smallest = outcomes
        .iter()
        .flat_map(|o| o.error.iter().copied())
        .filter(|e| e.is_finite())
        .fold(f64::INFINITY, f64::min);
    (smallest.is_finite() && smallest > 10.0 * band).then(|| {
        format!(
            "band {} below the axis: no error comes below {}",
            number(band),
            number(smallest)
        )
    })
}

/// The line style of each protocol of a panel, in the order of [`default_kinds`]
/// (auxiliary, none, w-msr, et-w-msr).
pub const PROTOCOL_STYLES: [Style; 4] = [Style::Solid, Style::DashDot, Style::Solid, Style::Dashed];

/// The line width of each protocol of a panel (pixels at 1200 px), in the same order.
pub const PROTOCOL_WIDTHS: [u32; 4] = [6, 2, 6, 2];

/// The pairs of protocols (`a and b`) whose tracking errors stay within 5% of each other
/// over the whole run, recorded at the same times.
fn coinciding(outcomes: &[Outcome]) -> Vec<String> {
    let mut out = Vec::new();
    for (i, a) in outcomes.iter().enumerate() {
        for b in &outcomes[i + 1..] {
            let close = a.t.len() == b.t.len()
                && a.error
                    .iter()
                    .zip(&b.error)
                    .all(|(x, y)| (x - y).abs() <= 0.05 * x.abs().max(y.abs()));
            if close {
                out.push(format!("{} and {}", a.protocol, b.protocol));
            }
        }
    }
    out
}

/// The section's figure: one panel per scenario.
pub fn figure(compared: &[Compared]) -> Figure {
    let mut fig = Figure::new(
        "Figure 8. Against W-MSR: tracking error under each protocol",
        TIME,
    );
    for c in compared {
        let y_label = format!("max_i |x_i - x0| [{}]", state_unit(&c.sc));
        let same = coinciding(&c.outcomes);
        let mut title = format!("{}: tracking error of the honest followers", c.sc.name);
        let mut notes = Vec::new();
        if !same.is_empty() {
            notes.push(format!(
                "{}: the curves coincide, the first drawn wide under the other",
                same.join(", ")
            ));
        }
        notes.extend(band_note(&c.outcomes, BAND));
        if !notes.is_empty() {
            title += &format!(" ({})", notes.join("; "));
        }
        fig = fig.panel(error_panel(&y_label, &c.outcomes, BAND).title(title));
    }
    fig
}
