//! Figure 5, the trade-off over the sweep of beta, from plain numbers, and the key of its
//! caption: which line stands for what, written from the same table the figure is drawn
//! with, so that the caption says what the figure shows.

use super::*;

/// The sweep's numbers Figure 5 draws, one entry per beta.
#[derive(Debug, Clone, Default)]
pub struct Tradeoff {
    /// The gains.
    pub betas: Vec<f64>,
    /// Events of the physical layer.
    pub physical: Vec<f64>,
    /// Events of the auxiliary layer.
    pub auxiliary: Vec<f64>,
    /// `|x0 - x_avg|` at `t_end`.
    pub at_end: Vec<f64>,
    /// Its mean over the last tenth of the horizon.
    pub last_tenth: Vec<f64>,
    /// `|x0 - mean x*|` of the continuous-coupling equilibrium.
    pub equilibrium: Vec<f64>,
    /// The beta beyond which the constraints fail, drawn when inside the sweep.
    pub limit: Option<f64>,
    /// The horizon in seconds.
    pub t_end: f64,
}

/// One line of Figure 5: its legend label, what the caption calls it, its colour, dash
/// and marker.
#[derive(Debug, Clone, Copy)]
pub struct Line {
    /// Legend label.
    pub label: &'static str,
    /// What the caption calls it.
    pub what: &'static str,
    /// Palette index.
    pub color: usize,
    /// Dash.
    pub style: Style,
    /// Marker.
    pub marker: Option<Marker>,
}

const fn line(
    label: &'static str,
    what: &'static str,
    color: usize,
    style: Style,
    marker: Marker,
) -> Line {
    Line {
        label,
        what,
        color,
        style,
        marker: Some(marker),
    }
}

/// The lines of the top panel (events).
pub const EVENT_LINES: [Line; 2] = [
    line(
        "physical layer",
        "the physical layer's events",
        0,
        Style::Solid,
        Marker::Circle,
    ),
    line(
        "auxiliary layer",
        "the auxiliary layer's events",
        1,
        Style::Solid,
        Marker::Square,
    ),
];

/// The lines of the middle panel (distance from the leader).
pub const ERROR_LINES: [Line; 3] = [
    line(
        "at t = t_end",
        "|x0 - x_avg| at t_end",
        0,
        Style::Solid,
        Marker::Circle,
    ),
    line(
        "mean over the last tenth",
        "its mean over the last tenth of the horizon",
        2,
        Style::Dashed,
        Marker::Square,
    ),
    line(
        "continuous-coupling equilibrium x*",
        "the equilibrium x* of the attacked system with continuous coupling",
        BLACK,
        Style::Dotted,
        Marker::Triangle,
    ),
];

/// The lines of the bottom panel (differences from the equilibrium).
pub const DIFFERENCE_LINES: [Line; 2] = [
    line(
        "at t = t_end, minus x*",
        "the first minus x*",
        0,
        Style::Solid,
        Marker::Circle,
    ),
    line(
        "last-tenth mean, minus x*",
        "the second minus x*",
        2,
        Style::Dashed,
        Marker::Square,
    ),
];

/// How the reference lines are drawn, in every panel: the limit of the constraints
/// first (so dashed), then the bottom panel's zero, which is x* itself (so dotted, as x*
/// is above).
pub const LIMIT_STYLE: Style = Style::Dashed;
/// See [`LIMIT_STYLE`].
pub const ZERO_STYLE: Style = Style::Dotted;
/// The legend label of the bottom panel's zero line.
pub const ZERO_LABEL: &str = "x* (difference 0)";

fn series(l: &Line, x: &[f64], y: &[f64]) -> Series {
    let s = Series::line(l.label, x.to_vec(), y.to_vec())
        .color(l.color)
        .style(l.style);
    match l.marker {
        Some(m) => s.marker(m),
        None => s,
    }
}

/// Figure 5.
pub fn tradeoff_figure(t: &Tradeoff) -> Figure {
    let b = &t.betas;
    let mut ev = Panel::new(format!("events in {} s [-]", number(t.t_end)))
        .title("Inter-layer events (c1, c2, c3 of Table\u{a0}I's beta = 5 column for every beta)")
        .log_y(true)
        .legend(Legend::Right);
    let mut er = Panel::new("|x0 - x_avg| [-]")
        .title("Distance of the mean state from the leader")
        .legend(Legend::Right);
    let mut diff = Panel::new("difference from x* [-]")
        .title("The curves above minus the equilibrium's: they coincide to this scale")
        .legend(Legend::Right);
    // The limit first in every panel: reference lines take their dash in order.
    if let Some(l) = t.limit.filter(|l| b.last().is_some_and(|hi| l < hi)) {
        ev = ev.vline(l, format!("constraints fail beyond beta = {}", number(l)));
        er = er.vline(l, "");
        diff = diff.vline(l, "");
    }
    for (l, y) in EVENT_LINES.iter().zip([&t.physical, &t.auxiliary]) {
        ev = ev.series(series(l, b, y));
    }
    for (l, y) in ERROR_LINES
        .iter()
        .zip([&t.at_end, &t.last_tenth, &t.equilibrium])
    {
        er = er.series(series(l, b, y));
    }
    let minus =
        |a: &[f64]| -> Vec<f64> { a.iter().zip(&t.equilibrium).map(|(a, s)| a - s).collect() };
    for (l, y) in DIFFERENCE_LINES
        .iter()
        .zip([minus(&t.at_end), minus(&t.last_tenth)])
    {
        diff = diff.series(series(l, b, &y));
    }
    diff = diff.hline(0.0, ZERO_LABEL);
    Figure::new(
        format!(
            "Figure 5. Trade-off: events and accuracy against beta ({} values, adaptive integrator)",
            b.len()
        ),
        "inter-layer gain beta [-]",
    )
    .panel(ev)
    .panel(er)
    .panel(diff)
    .x_label_each(true)
    .size(1200, 1450)
}

/// A line's look in words: `solid, circles`.
pub fn look_words(style: Style, marker: Option<Marker>) -> String {
    let dash = match style {
        Style::Solid => "solid",
        Style::Dashed => "dashed",
        Style::DashDot => "dash-dotted",
        Style::Dotted => "dotted",
        Style::Markers => "markers only",
        Style::Stems => "stems",
    };
    match marker {
        Some(m) => format!(
            "{dash}, {}",
            match m {
                Marker::Circle => "circles",
                Marker::Square => "squares",
                Marker::Triangle => "triangles",
                Marker::Diamond => "diamonds",
            }
        ),
        None => dash.to_string(),
    }
}

/// The key of Figure 5's caption, from the tables the figure is drawn with.
pub fn tradeoff_key() -> String {
    let list = |lines: &[Line]| {
        lines
            .iter()
            .map(|l| format!("{} ({})", l.what, look_words(l.style, l.marker)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "Top: {}. Middle: {}. Bottom: {}, x* itself the {} zero line. The {} vertical line marks the beta beyond which the constraints fail",
        list(&EVENT_LINES),
        list(&ERROR_LINES),
        list(&DIFFERENCE_LINES),
        look_words(ZERO_STYLE, None),
        look_words(LIMIT_STYLE, None),
    )
}

/// Figure 5's numbers from the sweep's runs.
pub fn tradeoff(res: &Results) -> Tradeoff {
    let sweep = res.sweep();
    let count = |layer: Layer| -> Vec<f64> {
        sweep
            .iter()
            .map(|d| layer_events(&d.summary, layer).count as f64)
            .collect()
    };
    Tradeoff {
        betas: sweep.iter().map(|d| d.job.beta).collect(),
        physical: count(Layer::Physical),
        auxiliary: count(Layer::Auxiliary),
        at_end: sweep
            .iter()
            .map(|d| d.summary.final_state.leader_minus_avg.abs())
            .collect(),
        last_tenth: sweep.iter().map(|d| tail_error(d).abs()).collect(),
        equilibrium: sweep
            .iter()
            .map(|d| {
                steady_state(&d.sc, d.job.beta).map_or(f64::NAN, |x| {
                    (d.sc.leader - x.iter().sum::<f64>() / x.len() as f64).abs()
                })
            })
            .collect(),
        limit: sweep_constraint_limit(res),
        t_end: res.set.params.t_end,
    }
}
