//! The figures of a run (states, auxiliary states, events), shared by `auxlayer run` and
//! `auxlayer reproduce`, built from the simulator's output as plain plot data.

use auxlayer::metrics::{transmission_times, Summary};
use auxlayer::scenario::AttackFile;
use auxlayer::trigger::Layer;
use auxlayer::{Run, Scenario};
use auxlayer_plot::{number, Figure, Legend, Panel, Series, Style};

/// Label of the time axis.
pub const TIME: &str = "time t [s]";
/// Palette index of black (`x_avg`, reference quantities).
pub const BLACK: usize = 6;

/// Layer colours: physical blue, auxiliary vermillion.
pub fn layer_color(layer: Layer) -> usize {
    match layer {
        Layer::Physical => 0,
        Layer::Auxiliary => 1,
    }
}

/// The attacker's target `x_ad` of the offset attack.
pub fn attack_target(sc: &Scenario) -> Option<f64> {
    match &sc.file.attack {
        AttackFile::Offset(o) => Some(o.target),
        _ => None,
    }
}

/// `x_avg(t) = mean_i x_i(t)` at the recorded rows, over every agent (recorded or not).
pub fn x_avg(sc: &Scenario, run: &Run) -> Vec<f64> {
    auxlayer::metrics::x_avg(sc, run)
}

/// The recorded agents, 0-based, in the order of the rows' columns (`[output] agents`).
pub fn recorded(run: &Run) -> &[usize] {
    &run.trajectory.columns.agents
}

/// Column `j` of the recorded rows.
pub fn column(run: &Run, j: usize) -> Vec<f64> {
    run.trajectory.y.iter().map(|y| y[j]).collect()
}

/// Event times (after t = 0) and the inter-event time ending at each: the time since the
/// layer's previous transmission.
pub fn inter_event(run: &Run, layer: Layer) -> (Vec<f64>, Vec<f64>) {
    let times = transmission_times(run, layer);
    times.windows(2).map(|w| (w[1], w[1] - w[0])).unzip()
}

/// Per-agent rules: each transmission's time and the time since the same agent's
/// previous transmission (every agent's first interval starts at t = 0), the intervals
/// whose smallest is the summary's `min_interval`.
pub fn own_inter_event(run: &Run, layer: Layer) -> (Vec<f64>, Vec<f64>) {
    let mut last: Vec<f64> = Vec::new();
    run.events
        .iter()
        .filter(|e| e.layer == layer)
        .map(|e| {
            let i = e.agent.map_or(0, |a| a.index());
            if last.len() <= i {
                last.resize(i + 1, 0.0);
            }
            let iv = e.t - last[i];
            last[i] = e.t;
            (e.t, iv)
        })
        .unzip()
}

/// The unit of the states: radians for robots (angular positions), none otherwise.
pub fn state_unit(sc: &Scenario) -> &'static str {
    if sc.robots.is_some() {
        "rad"
    } else {
        "-"
    }
}

/// A value for a legend or a title, by the one rule of [`number`] (six significant
/// digits: `5.78319` for 5.783185307179586, `-5`).
pub fn legend_value(v: f64) -> String {
    number(v)
}

/// The physical states with `x_avg` dash-dotted, the leader and the attacker's target.
pub fn states_panel(sc: &Scenario, run: &Run) -> Panel {
    let t = &run.trajectory.t;
    let unit = state_unit(sc);
    let mut p =
        Panel::new(format!("physical state x_i [{unit}]")).title("Physical layer: states x_i");
    // Each recorded agent under its own number and colour.
    for (k, &i) in recorded(run).iter().enumerate() {
        p = p.series(Series::line(format!("x{}", i + 1), t.clone(), column(run, k)).color(i % 6));
    }
    // x_avg is every agent's mean, recorded or not: the legend says so when some are
    // left out.
    let avg = if recorded(run).len() < sc.agents() {
        format!("x_avg (mean of all {} agents)", sc.agents())
    } else {
        "x_avg".to_string()
    };
    p = p.series(
        Series::line(avg, t.clone(), x_avg(sc, run))
            .style(Style::DashDot)
            .color(BLACK)
            .width(3),
    );
    // The reference lines are drawn as labelled series so that the legend names them
    // (a reference line's own label can sit under the legend).
    let span = vec![0.0, t.last().copied().unwrap_or(sc.t_end)];
    p = p.series(
        Series::line(
            format!(
                "leader x0 = {}{}",
                legend_value(sc.leader),
                unit_suffix(unit)
            ),
            span.clone(),
            vec![sc.leader; 2],
        )
        .style(Style::Dashed)
        .color(BLACK)
        .width(1),
    );
    if let Some(target) = attack_target(sc) {
        p = p.series(
            Series::line(
                format!(
                    "attacker's target x_ad = {}{}",
                    legend_value(target),
                    unit_suffix(unit)
                ),
                span,
                vec![target; 2],
            )
            .style(Style::Dotted)
            .color(BLACK)
            .width(2),
        );
    }
    // The y range is fitted to the states, the leader and the target; the legend goes
    // beside the plot, so it hides none of them.
    p.legend(Legend::Right)
}

/// The auxiliary states.
pub fn aux_panel(sc: &Scenario, run: &Run) -> Panel {
    let agents = recorded(run);
    let n = agents.len();
    let t = &run.trajectory.t;
    let unit = state_unit(sc);
    let mut p =
        Panel::new(format!("auxiliary state z_i [{unit}]")).title("Auxiliary layer: states z_i");
    for (k, &i) in agents.iter().enumerate() {
        p = p.series(
            Series::line(format!("z{}", i + 1), t.clone(), column(run, n + k)).color(i % 6),
        );
    }
    p.legend(Legend::Right)
}

/// ` rad` after a value in radians, nothing after a value without a unit (`-`).
pub fn unit_suffix(unit: &str) -> String {
    if unit == "-" {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// The names of the theory's conditions that failed for a run.
pub fn failed_conditions(s: &Summary) -> Vec<&str> {
    s.conditions
        .iter()
        .filter(|c| !c.holds)
        .map(|c| c.name.as_str())
        .collect()
}

/// What to write beside a MIET bound of a run some of whose theorem conditions failed:
/// the bound is then not guaranteed (`None` when every condition holds).
pub fn bound_caveat(s: &Summary) -> Option<String> {
    let failed = failed_conditions(s);
    (!failed.is_empty()).then(|| {
        format!(
            "not guaranteed: {} {}",
            failed.join("; "),
            if failed.len() == 1 { "fails" } else { "fail" }
        )
    })
}

/// The short form of [`bound_caveat`] for figures: `" (not guaranteed)"` or nothing.
pub fn bound_mark(s: &Summary) -> &'static str {
    if failed_conditions(s).is_empty() {
        ""
    } else {
        " (not guaranteed)"
    }
}

/// The name of the lower bound on the inter-event times of a layer (Theorem 2 of the
/// paper, with the observed `M_x`, `M_z`), the same in every figure that draws it.
pub const BOUND_NAME: &str = "Theorem 2 bound";

/// A duration in seconds, by the one rule of [`number`], so that the numbers of one
/// title read alike.
pub fn seconds(v: f64) -> String {
    format!("{} s", number(v))
}

/// How an event panel draws the inter-event times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventAxis {
    /// Linear, as the paper draws them; the bound is given in the title (it sits near
    /// zero on this axis).
    Linear,
    /// Logarithmic, with the bound drawn as a line.
    Log,
}

/// One panel per layer (one for both when a single condition drives them): a stem at
/// each event whose height is the inter-event time. The title gives the count, the
/// smallest interval and (on a linear axis) the MIET bound; on a logarithmic axis the
/// bound is drawn. A bound whose theorem conditions failed is marked "not guaranteed".
pub fn event_panels(sc: &Scenario, run: &Run, s: &Summary, axis: EventAxis) -> Vec<Panel> {
    let coupled = sc.trigger.is_coupled();
    let layers: &[Layer] = if coupled {
        &[Layer::Physical]
    } else {
        &Layer::BOTH
    };
    let mark = bound_mark(s);
    let mut out = Vec::new();
    let per_agent = sc.trigger.is_per_agent();
    for &layer in layers {
        let (t, iv) = if per_agent {
            own_inter_event(run, layer)
        } else {
            inter_event(run, layer)
        };
        if t.is_empty() {
            continue;
        }
        let ev = match layer {
            Layer::Physical => &s.events.physical,
            Layer::Auxiliary => &s.events.auxiliary,
        };
        let name = if coupled {
            "Both layers (one condition)"
        } else {
            match layer {
                Layer::Physical => "Physical layer (sends x)",
                Layer::Auxiliary => "Auxiliary layer (sends z)",
            }
        };
        let bound = match layer {
            Layer::Physical => s.bounds.miet_physical,
            Layer::Auxiliary => s.bounds.miet_auxiliary,
        };
        let bound_name = if coupled {
            "appendix bound"
        } else {
            BOUND_NAME
        };
        let direct = s.bounds.miet_static_direct.filter(|_| coupled);
        let interval = if per_agent {
            "smallest interval between two sends of one agent"
        } else {
            "smallest interval"
        };
        let mut title = format!(
            "{name}: {} events, {interval} {}",
            ev.count,
            ev.min_interval.map_or("-".into(), seconds)
        );
        if axis == EventAxis::Linear {
            if let Some(b) = bound {
                title += &format!(", {bound_name} {}{mark}", seconds(b));
            }
            if let Some(b) = direct {
                title += &format!(", direct bound {}{mark}", seconds(b));
            }
        }
        let label = if coupled { "both layers" } else { layer.name() };
        let (y_label, label) = if per_agent {
            (
                "time since the agent's previous send [s]",
                format!("{label}, each agent's own"),
            )
        } else {
            ("inter-event time [s]", label.to_string())
        };
        let mut p = Panel::new(y_label)
            .title(title)
            .legend(Legend::Right)
            .series(Series::stems(label, t, iv).color(layer_color(layer)));
        if axis == EventAxis::Log {
            p = p.log_y(true);
            for (b, what) in [(bound, bound_name), (direct, "direct bound")] {
                if let Some(b) = b.filter(|b| *b > 0.0 && b.is_finite()) {
                    p = p.hline(b, format!("{what} {}{mark}", seconds(b)));
                }
            }
        }
        out.push(p);
    }
    out
}

/// The figures `auxlayer run` writes: `states` (x and z) and, when there are events,
/// `events` (one panel per layer).
pub fn run_figures(sc: &Scenario, run: &Run, s: &Summary) -> Vec<(&'static str, Figure)> {
    let title = format!(
        "{}: beta = {}, {} trigger, {} integrator",
        s.name, s.beta, s.trigger, s.method
    );
    let mut figs = vec![(
        "states",
        Figure::new(title.clone(), TIME)
            .panel(states_panel(sc, run))
            .panel(aux_panel(sc, run)),
    )];
    let events = event_panels(sc, run, s, EventAxis::Log);
    if !events.is_empty() {
        let mut f = Figure::new(format!("{title}: events"), TIME).x_range(0.0, sc.t_end);
        for p in events {
            f = f.panel(p);
        }
        figs.push(("events", f));
    }
    figs
}
