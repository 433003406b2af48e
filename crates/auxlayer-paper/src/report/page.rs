//! `report.html`: the numbers, tables and figures the page shows, as the named slots of
//! its template (`templates/report.html.j2`, which holds the page's prose), and the
//! rendering.

use super::*;
use minijinja::{AutoEscape, Environment, UndefinedBehavior, Value};

/// The page's template: every word of the page, with a slot for each number, table and
/// figure.
pub const TEMPLATE: &str = include_str!("../../templates/report.html.j2");

/// The template's environment: HTML escaping, and a slot the context does not fill is an
/// error (strict undefined behaviour), never an empty string.
pub fn environment() -> Result<Environment<'static>> {
    let mut env = Environment::new();
    env.set_undefined_behavior(UndefinedBehavior::Strict);
    env.set_auto_escape_callback(|_| AutoEscape::Html);
    env.set_trim_blocks(true);
    env.set_lstrip_blocks(true);
    env.set_keep_trailing_newline(true);
    env.add_template("report.html", TEMPLATE)?;
    Ok(env)
}

/// Renders the page from its slots.
pub fn render(slots: &Value) -> Result<String> {
    let env = environment()?;
    Ok(env.get_template("report.html")?.render(slots)?)
}

/// A slot's text, escaped for HTML once here (so the template prints it as it is).
fn text(s: impl std::fmt::Display) -> Value {
    Value::from_safe_string(esc(&s.to_string()))
}

/// A slot holding HTML made here (a table, an inline SVG).
fn html(s: String) -> Value {
    Value::from_safe_string(s)
}

/// A map slot from its fields.
fn slots<const N: usize>(fields: [(&'static str, Value); N]) -> Value {
    Value::from_iter(fields)
}

pub(super) fn claims_html(cl: &[Claim]) -> String {
    let mut s = String::from(
        "<table>\n<thead><tr><th>claim</th><th>claimed by</th><th>holds</th><th>numbers</th></tr></thead>\n<tbody>\n",
    );
    for c in cl {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td>{}</td></tr>",
            esc(&c.claim),
            claimed_by(c),
            c.class(),
            c.verdict(),
            esc(&c.detail)
        );
    }
    s + "</tbody>\n</table>\n"
}

pub(super) fn calibration_table(c: &Calibration) -> Table {
    let euler = format!("Euler dt = {} [s]", dt());
    let mut t = Table::new(&[
        "layer",
        "beta",
        "paper [s]",
        "adaptive [s]",
        "relative",
        &euler,
        "relative",
    ]);
    for l in c.table1() {
        t.row(vec![
            l.layer.to_string(),
            format!("{}", l.beta),
            format!("{}", l.paper),
            num_or_dash(l.adaptive),
            pct(l.adaptive_rel),
            num_or_dash(l.euler),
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
        v.iter().map(|v| number(*v)).collect::<Vec<_>>().join(", ")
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
            number(f.x[i]),
            signed(d.sc.leader - f.x[i]),
            format!("{}%", number(100.0 * r.saturated_fraction[i])),
            format!("{} / {}", number(r.max_abs_w[i]), number(r.turn_limit[i])),
            format!("{} / {}", number(r.max_abs_v[i]), number(u.max_speed)),
        ]);
    }
    t.row(vec![
        "mean (x_avg)".into(),
        "-".into(),
        number(f.x_avg),
        signed(f.leader_minus_avg),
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
            num_or_dash(e.min_interval),
            num_or_dash(e.mean_interval),
            format!("{}{mark}", num_or_dash(bound)),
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

/// The slots of the section "The experiment, in simulation" (none when no robot scenario
/// was run).
fn experiment_slots(res: &Results, experiment: &[ExperimentSvgs]) -> Value {
    let runs = res.experiment();
    let Some(first) = runs.first() else {
        return Value::from(());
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
    let run_slots: Vec<Value> = runs
        .iter()
        .map(|d| {
            let id = &d.job.id;
            let figs = experiment
                .iter()
                .find(|e| e.id == *id)
                .map(|e| e.figures.as_slice())
                .unwrap_or_default();
            let figure = |j: usize| match figs.get(j) {
                Some((title, svg)) => slots([
                    ("title", text(title)),
                    ("svg", html(svg_only(svg).to_string())),
                ]),
                None => Value::from(()),
            };
            let f = &d.summary.final_state;
            slots([
                ("id", text(id)),
                ("beta", text(d.job.beta)),
                (
                    "attack_target",
                    attack_target(&d.sc).map_or(Value::from(()), text),
                ),
                ("plane", figure(0)),
                ("angles", figure(1)),
                ("t_final", text(d.summary.t_final)),
                ("leader_minus_avg", text(signed(f.leader_minus_avg))),
                (
                    "last_tenth",
                    text(f.max_abs_error_last_tenth.map_or("n/a".to_string(), number)),
                ),
                ("scenario", text(&d.job.scenario)),
                ("robot_table", html(robot_table(d).html())),
                ("layer_table", html(layer_table(d).html())),
            ])
        })
        .collect();
    let radius_error = runs
        .iter()
        .filter_map(|d| d.summary.robots.as_ref())
        .flat_map(|r| r.max_radius_error.iter().copied())
        .fold(0.0, f64::max);
    let limits = sc.robots.as_ref().map_or(String::new(), |u| {
        u.turn_limit
            .iter()
            .map(|v| number(*v))
            .collect::<Vec<_>>()
            .join(", ")
    });
    let pinned = sc
        .file
        .physical
        .pinned
        .iter()
        .map(|p| p.to_string())
        .collect::<Vec<_>>()
        .join(", ");
    let attacked = runs.iter().find(|d| d.job.id == "paper-robots-attack");
    let wrapped = res
        .group(Group::WrappedTarget)
        .into_iter()
        .find(|d| d.job.id == WRAPPED_ID);
    let wrapped = match (attacked, wrapped) {
        (Some(a), Some(w)) => {
            let target = attack_target(&a.sc).unwrap_or(f64::NAN);
            let wrapped_target = attack_target(&w.sc).unwrap_or(f64::NAN);
            slots([
                ("target", text(target)),
                ("below", text(number(a.sc.leader - target))),
                ("finals", text(vec_str(&a.summary.final_state.x))),
                ("gaps", text(span(leader_gaps(a), 2))),
                (
                    "leader_minus_avg",
                    text(number(a.summary.final_state.leader_minus_avg)),
                ),
                ("wrapped_target_5", text(number(wrapped_target))),
                ("id", text(WRAPPED_ID)),
                ("wrapped_target", text(wrapped_target)),
                (
                    "wrapped_gaps",
                    text(span(leader_gaps(w).into_iter().map(|g| -g), 2)),
                ),
                ("wrapped_finals", text(vec_str(&w.summary.final_state.x))),
            ])
        }
        _ => Value::from(()),
    };
    let sat = runs.iter().find(|d| d.job.id == "paper-robots-saturation");
    let saturation = match (sat, attacked) {
        (Some(s), Some(a)) => {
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
            slots([
                ("beta", text(s.job.beta)),
                ("saturated", text(frac(s))),
                ("attacked_beta", text(a.job.beta)),
                ("attacked_saturated", text(frac(a))),
                ("worst", text(number(worst(s)))),
                ("attacked_worst", text(number(worst(a)))),
                (
                    "min_interval",
                    text(num_or_dash(s.summary.events.auxiliary.min_interval)),
                ),
                ("events", text(s.summary.events.auxiliary.count)),
                ("t_end", text(s.sc.t_end)),
                (
                    "attacked_min_interval",
                    text(num_or_dash(a.summary.events.auxiliary.min_interval)),
                ),
                (
                    "leader_minus_avg",
                    text(number(s.summary.final_state.leader_minus_avg)),
                ),
                (
                    "attacked_leader_minus_avg",
                    text(number(a.summary.final_state.leader_minus_avg)),
                ),
            ])
        }
        _ => Value::from(()),
    };
    slots([
        ("radii", text(radii)),
        ("leader", text(number(sc.leader))),
        ("t_end", text(sc.t_end)),
        ("runs", Value::from(run_slots)),
        ("radius_error", text(number(radius_error))),
        ("max_speed", text(DEFAULT_MAX_SPEED)),
        ("wheel_base_mm", text(KHEPERA_WHEEL_BASE * 1000.0)),
        ("wheel_base", text(KHEPERA_WHEEL_BASE)),
        ("max_turn_rate", text(format!("{DEFAULT_MAX_TURN_RATE:.2}"))),
        ("turn_limits", text(limits)),
        ("pinned", text(pinned)),
        ("initial", text(vec_str(&sc.file.physical.initial))),
        ("wrapped", wrapped),
        ("saturation", saturation),
    ])
}

/// The table of the section "Parameters".
fn parameters_table(res: &Results) -> Table {
    let p = &res.set.params;
    let sc1 = &euler(res, "beta1").sc;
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
        format!(
            "forward Euler, dt = {} (and adaptive DOPRI5, rtol = {}, atol = {})",
            dt(),
            number(1e-10),
            number(1e-12)
        ),
        "paper (adaptive: ours)".into(),
    ]);
    pt.row(vec![
        "matrix norm".into(),
        format!(
            "Frobenius: ||P_x|| = {}, ||P_x K|| = ||P_z G|| = {}",
            number(sc1.norms.px),
            number(sc1.norms.px_k)
        ),
        "paper's notation section".into(),
    ]);
    for (k, b) in BETAS.iter().enumerate() {
        if let Some(d) = tf(k + 1) {
            pt.row(vec![
                format!("c1, c2, c3 at beta = {b}"),
                format!(
                    "{}, {}, {} (c3 + c1 beta = {}, c2 beta = {}, lmin = {})",
                    number(d.c1),
                    number(d.c2),
                    number(d.c3),
                    number(d.c3 + d.c1 * b),
                    number(d.c2 * b),
                    number(sc1.design.lmin_qx)
                ),
                ours.into(),
            ]);
        }
    }
    let record = res
        .set
        .calibration
        .as_ref()
        .map(|c| c.params.omega)
        .filter(|o| omega_differs(*o, p.omega));
    pt.row(vec![
        "Omega".into(),
        match record {
            Some(o) => format!(
                "{} (<= eps); the calibration record found {}: every figure and table uses the scenarios' {}",
                number(p.omega),
                number(o),
                number(p.omega)
            ),
            None => format!("{} (<= eps)", number(p.omega)),
        },
        ours.into(),
    ]);
    pt.row(vec!["x(0)".into(), vec_str(&p.x_init), ours.into()]);
    pt.row(vec!["z(0)".into(), vec_str(&p.z_init), ours.into()]);
    pt.row(vec![
        "eta0, nu0".into(),
        format!("{}, {}", number(p.eta0), number(p.nu0)),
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
    pt
}

/// Whether a calibration record's `Omega` is not the one of the scenarios in use (a rerun
/// of the calibration beside other scenarios, or scenarios edited after it).
pub fn omega_differs(record: f64, scenarios: f64) -> bool {
    (record - scenarios).abs() > 1e-12 * scenarios.abs().max(1.0)
}

/// The slots of a calibration record, beside the `Omega` of the scenarios in use.
fn calibration_slots(c: &Calibration, scenario_omega: f64) -> Value {
    let diff = max_abs_diff(c);
    slots([
        ("omega", text(number(c.params.omega))),
        ("scenario_omega", text(number(scenario_omega))),
        (
            "omega_differs",
            Value::from(omega_differs(c.params.omega, scenario_omega)),
        ),
        ("command", text(&c.command)),
        ("evaluations", text(c.evaluations)),
        ("seconds", text(number(c.seconds))),
        ("lmin_qx", text(number(c.lmin_qx))),
        ("samples", text(c.samples)),
        ("starts", text(c.starts)),
        ("loss_text", text(crate::calibrate::loss_text(c))),
        ("table", html(calibration_table(c).html())),
        ("max_rel", text(number(100.0 * max_abs_rel(c)))),
        ("max_diff", text(number(diff))),
        (
            "within_one_step",
            Value::from(diff <= 1.0e-5 * (1.0 + 1e-6)),
        ),
    ])
}

/// Every slot of the page.
#[allow(clippy::too_many_arguments)]
pub fn page_slots(
    res: &Results,
    svgs: &[(String, String)],
    experiment: &[ExperimentSvgs],
    scenario_files: &[(String, String)],
    tables: &Tables,
    against: &Value,
    seconds: f64,
    scenarios_dir: &str,
) -> Value {
    let p = &res.set.params;
    let sc1 = &euler(res, "beta1").sc;
    let svg = Value::from_iter(
        svgs.iter()
            .map(|(stem, svg)| (stem.clone(), html(svg_only(svg).to_string()))),
    );
    let svg_of = |stem: &str| {
        svgs.iter()
            .find(|(s, _)| s == stem)
            .map_or(String::new(), |(_, v)| svg_only(v).to_string())
    };
    let fig2: Vec<Value> = NAMES[1..]
        .iter()
        .enumerate()
        .map(|(k, name)| {
            slots([
                ("name", text(name)),
                ("number", text(beta_figure(k))),
                ("beta", text(BETAS[k])),
                ("svg", html(svg_of(&format!("fig2-{name}")))),
            ])
        })
        .collect();
    let th = &tables.theorem1.rows;
    let col = |j: usize| {
        th.iter()
            .map(|r| r[j].clone())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let outside: Vec<String> = th
        .iter()
        .filter(|r| r[7].parse::<f64>().is_ok_and(|v| v >= 1.0))
        .map(|r| format!("beta = {} ({})", r[0], r[7]))
        .collect();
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
    let mut ft = Table::new(&["file", "reproduces"]);
    for (f, w) in scenario_files {
        ft.row(vec![format!("{scenarios_dir}/{f}"), w.clone()]);
    }
    slots([
        ("seconds", text(number(seconds))),
        ("runs", text(res.done.len())),
        (
            "euler_runs",
            text(
                res.done
                    .iter()
                    .filter(|d| d.job.method == paper::Integrator::Euler)
                    .count(),
            ),
        ),
        ("sim_seconds", text(number(res.sim_seconds))),
        ("threads", text(rayon::current_num_threads())),
        ("origin", text(&res.set.origin)),
        ("claims_table", html(claims_html(&tables.claims))),
        ("svg", svg),
        ("fig2", Value::from(fig2)),
        ("dt", text(number(paper::DT))),
        ("sweep_points", text(res.sweep_points)),
        (
            "sweep_limit",
            text(number(sweep_constraint_limit(res).unwrap_or(f64::NAN))),
        ),
        ("static_kappa", text(paper::STATIC_KAPPA)),
        ("table1", html(tables.table1.html())),
        ("sweep_rows", text(tables.sweep.rows.len())),
        ("sweep_table", html(tables.sweep.html())),
        ("static_table", html(tables.statik.html())),
        ("integrators_table", html(tables.integrators.html())),
        ("design_check", text(&tables.design_check)),
        ("parameters_table", html(parameters_table(res).html())),
        (
            "calibration",
            res.set
                .calibration
                .as_ref()
                .map_or(Value::from(()), |c| calibration_slots(c, p.omega)),
        ),
        (
            "shared",
            res.set.shared.as_ref().map_or(Value::from(()), |s| {
                slots([
                    ("command", text(&s.command)),
                    ("loss", text(crate::calibrate::loss(s.euler.loss))),
                    ("max_rel", text(number(100.0 * max_abs_rel(s)))),
                    ("table", html(calibration_table(s).html())),
                ])
            }),
        ),
        ("x_init", text(vec_str(&p.x_init))),
        ("z_init", text(vec_str(&p.z_init))),
        ("eta0", text(number(p.eta0))),
        ("nu0", text(number(p.nu0))),
        ("stated_lmin_qx", text(paper::STATED_LMIN_QX)),
        ("stated_lmin_qz", text(number(paper::STATED_LMIN_QZ))),
        ("lmin_qx", text(number(sc1.design.lmin_qx))),
        (
            "theorem1",
            slots([
                ("max_attack", text(col(1))),
                (
                    "at_consensus",
                    text(number(
                        (attack_target(sc1).unwrap_or(0.0) - sc1.leader).abs()
                            * (sc1.agents() as f64).sqrt(),
                    )),
                ),
                ("needed_eps", text(col(2))),
                ("eps", text(number(paper::EPS))),
                ("covered", text(col(4))),
                ("table", html(tables.theorem1.html())),
                ("outside", text(outside.join(", "))),
                ("g1", text(col(5))),
            ]),
        ),
        (
            "steady",
            slots([
                ("beta1_mean", text(b1_avg)),
                ("rows", text(steady_rows.join("; "))),
            ]),
        ),
        ("experiment", experiment_slots(res, experiment)),
        ("against", against.clone()),
        ("files_table", html(ft.html())),
        ("scenarios_dir", text(scenarios_dir)),
        ("fig5_key", text(tradeoff_key())),
    ])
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
    let against = against_slots(res, svgs, tables);
    let page = render(&page_slots(
        res,
        svgs,
        experiment,
        scenario_files,
        tables,
        &against,
        seconds,
        &out.join("scenarios").display().to_string(),
    ))
    .context("rendering report.html")?;
    write(out, "report.html", &page)
}
