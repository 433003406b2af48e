//! `report.html`: the page, its figures, tables and prose.

use super::*;

pub(super) const CSS: &str = "body{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.7em}h2{margin-top:2em;border-bottom:1px solid #ccc;padding-bottom:.2em}
figure{margin:1.5em 0;break-inside:avoid;page-break-inside:avoid}figure svg{width:100%;height:auto;border:1px solid #eee}
figcaption{font-size:.92em;color:#444;margin-top:.4em}
table{border-collapse:collapse;margin:1em 0;font-size:.88em;display:block;overflow-x:auto;max-width:100%}td,th{border:1px solid #bbb;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f2f2f2}pre{background:#f7f7f7;padding:.8em;font-size:.8em;white-space:pre-wrap;overflow-wrap:anywhere}
code{background:#f2f2f2;padding:0 .2em}.ok{color:#067d3a;font-weight:bold}.fail{color:#b00020;font-weight:bold}.warn{color:#8a5a00;font-weight:bold}
h2,h3{break-after:avoid;page-break-after:avoid}
figure.plane{max-width:900px;margin-left:auto;margin-right:auto}";

pub(super) fn figure_html(svgs: &[(String, String)], stem: &str, caption: &str) -> String {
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

pub(super) fn claims_html(cl: &[Claim]) -> String {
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

pub(super) fn calibration_table(c: &Calibration) -> Table {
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

pub(super) fn max_abs_rel(c: &Calibration) -> f64 {
    c.euler
        .relative_errors()
        .iter()
        .flatten()
        .map(|v| v.map_or(f64::INFINITY, f64::abs))
        .fold(0.0, f64::max)
}

pub(super) fn max_abs_diff(c: &Calibration) -> f64 {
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

pub(super) fn vec_str(v: &[f64]) -> String {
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
pub(super) fn robot_table(d: &Done) -> Table {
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
pub(super) fn layer_table(d: &Done) -> Table {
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
pub(super) fn span(v: impl IntoIterator<Item = f64>, digits: usize) -> String {
    let (lo, hi) = v
        .into_iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    format!("{lo:.digits$} to {hi:.digits$}")
}

/// `x0 - x_i(t_end)` of each robot.
pub(super) fn leader_gaps(d: &Done) -> Vec<f64> {
    d.summary
        .final_state
        .x
        .iter()
        .map(|x| d.sc.leader - x)
        .collect()
}

pub(super) fn svg_only(svg: &str) -> &str {
    svg.find("<svg").map_or(svg, |i| &svg[i..])
}

/// The section "The experiment, in simulation".
pub(super) fn experiment_html(res: &Results, experiment: &[ExperimentSvgs]) -> String {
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
