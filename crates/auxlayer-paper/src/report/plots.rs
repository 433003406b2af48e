//! The figures of `reproduce`, as plot data.

use super::*;

pub(super) fn euler<'a>(res: &'a Results, name: &str) -> &'a Done {
    res.get(&format!("{name}-euler"))
}

pub(super) fn beta_color(k: usize) -> usize {
    [BLACK, 0, 2, 1][k]
}

/// The number of the figure of Table I's column `k` (beta = `BETAS[k]`): "2.1", "2.2",
/// "2.3". Figure 2 is one figure per gain; its panels are the paper's parts (a), (b), (c).
pub fn beta_figure(k: usize) -> String {
    format!("2.{}", k + 1)
}

/// The name of the zero line of Figure 3: an error of zero is the mean state at the
/// leader.
pub const ZERO_ERROR: &str = "zero error: x_avg = x0";

/// The name of the zero line of Figure 6's difference panel.
pub const NO_DIFFERENCE: &str = "no difference";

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
    for (k, name) in NAMES[1..].iter().enumerate() {
        let d = euler(res, name);
        let mut f = Figure::new(
            format!(
                "Figure {}. beta = {}: both layers' states and events (dynamic trigger, Euler dt = {})",
                beta_figure(k),
                number(d.job.beta),
                number(paper::DT)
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
            format!(
                "Figure 3. x0 - x_avg for beta = 0, 1, 2.5, 5 (Euler dt = {})",
                number(paper::DT)
            ),
            TIME,
        )
        .panel(p.hline(0.0, ZERO_ERROR))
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
    out.push(("fig5-tradeoff".to_string(), tradeoff_figure(&tradeoff(res))));
    // 6. Static against dynamic.
    let mut err = Panel::new("x0 - x_avg(t) [-]")
        .title("Error: static trigger (dashed, hollow markers) and dynamic trigger (solid)")
        .legend(Legend::Right);
    let mut gap = Panel::new("difference [-]")
        .title("Error of the static trigger minus that of the dynamic one (the curves above nearly coincide)")
        .legend(Legend::Right)
        .hline(0.0, NO_DIFFERENCE);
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
            let look = |s: Series| {
                let s = s.color(beta_color(k + 1));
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
            err = err.series(look(Series::line(
                format!("{what}, beta = {b}"),
                d.run.trajectory.t.clone(),
                e,
            )));
            let (t, c) = cumulative_events(d);
            if !t.is_empty() {
                let until = d.sc.t_end;
                counts = counts.series(look(Series::steps(
                    format!("{what}, beta = {b}"),
                    t,
                    c,
                    until,
                )));
            }
        }
        // (x0 - x_avg,static) - (x0 - x_avg,dynamic) = x_avg,dynamic - x_avg,static.
        let (t, dd) = mean_difference(dy, st);
        gaps.push(Series::line(format!("beta = {b}"), t, dd).color(beta_color(k + 1)));
    }
    // The widest curve first, so that each narrower one is drawn over it (beta = 1's
    // small difference would otherwise hide under beta = 5's oscillation).
    // The legend keeps the gains' order of the panels above.
    let mut by_spread: Vec<usize> = (0..gaps.len()).collect();
    by_spread.sort_by(|&a, &b| spread(&gaps[a].y).total_cmp(&spread(&gaps[b].y)));
    for (s, depth) in gaps.iter().zip(0..) {
        let rank = by_spread
            .iter()
            .position(|&k| k == depth as usize)
            .unwrap_or(0);
        gap = gap.series(s.clone().depth(rank as i32));
    }
    let st1 = res.get("static-beta1-euler");
    let mut f6 = Figure::new(
        format!(
            "Figure 6. Static trigger beside the dynamic trigger (Euler dt = {})",
            number(paper::DT)
        ),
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
        Figure::new(format!("Figure 7. The paper's Euler (dt = {}) against the adaptive Dormand-Prince integrator", number(paper::DT)), TIME)
            .panel(diff)
            .panel(avg),
    ));
    out.push((
        AGAINST_FIGURE.to_string(),
        crate::against::figure(&res.against),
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
pub(super) fn cumulative_events(d: &Done) -> (Vec<f64>, Vec<f64>) {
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
