//! The tables `reproduce` writes (CSV, Markdown) and the design checks.

use super::*;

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
    /// Every protocol on the scenarios of the section "Against W-MSR"
    /// (`against-wmsr.csv`).
    pub against: Table,
}

pub(super) fn write(out: &Path, name: &str, text: &str) -> Result<()> {
    let p = out.join(name);
    std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))
}

/// Writes table1.csv/md, sweep.csv, static.csv/md, integrators.csv/md, steady-state.csv,
/// design-check.txt, claims.csv and against-wmsr.csv/md; returns them for the page.
pub fn write_tables(out: &Path, res: &Results) -> Result<Tables> {
    // Table I.
    let ours = format!("ours, Euler dt = {} [s]", dt());
    let mut t1 = Table::new(&[
        "layer",
        "beta",
        "paper smallest inter-event time [s]",
        &ours,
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
                number(table[k]),
                num_or_dash(le.min_interval),
                pct(le.min_interval.map(|v| v / table[k] - 1.0)),
                num_or_dash(la.min_interval),
                le.count.to_string(),
                la.count.to_string(),
                num_or_dash(bound),
                number(m),
                guaranteed(&e.summary),
            ]);
        }
    }
    write(out, "table1.csv", &t1.csv())?;
    write(
        out,
        "table1.md",
        &format!(
            "# Table I: smallest inter-event time against beta\n\nOurs: the dynamic trigger (one triggering condition per layer) on the calibrated paper scenarios (scenarios/), forward Euler with dt = {} as in the paper, and the adaptive integrator. Relative difference = ours (Euler) / paper - 1. Theorem 2 bound with the observed M_x = max ||x'||, M_z = max ||z'|| of the Euler run; it is guaranteed only when every condition of the theorems holds (column \"bound guaranteed\").\n\n{}",
            dt(),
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
            number(d.summary.final_state.leader_minus_avg.abs()),
            number(tail_error(d).abs()),
            xs.map_or("-".into(), number),
            d.summary
                .events
                .physical
                .min_interval
                .map_or("-".into(), number),
            d.summary
                .events
                .auxiliary
                .min_interval
                .map_or("-".into(), number),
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
        "MIET bound, Theorem 2, physical (dynamic) [s]",
        "MIET bound, Theorem 2, auxiliary (dynamic) [s]",
        "MIET bound, appendix (static) [s]",
        "respected (Theorem 2 or appendix)",
        "MIET bound, direct (static) [s]",
        "respected (direct)",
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
            let mut row = vec![
                format!("{b}"),
                s.trigger.clone(),
                s.events.physical.count.to_string(),
                s.events.auxiliary.count.to_string(),
                num_or_dash(s.events.physical.min_interval),
                num_or_dash(s.events.auxiliary.min_interval),
                number(s.final_state.leader_minus_avg),
            ];
            // The static trigger has one bound for both layers (the appendix's), the
            // dynamic trigger one per layer (Theorem 2): each in its own column.
            if s.trigger == "static" {
                row.extend(["-".into(), "-".into(), num_or_dash(s.bounds.miet_physical)]);
            } else {
                row.extend([
                    num_or_dash(s.bounds.miet_physical),
                    num_or_dash(s.bounds.miet_auxiliary),
                    "-".into(),
                ]);
            }
            row.extend([
                paper_ok,
                num_or_dash(direct),
                match (direct, min_all) {
                    (Some(b), Some(m)) => yes(m >= b).into(),
                    _ => "-".into(),
                },
                guaranteed(s),
            ]);
            st.row(row);
        }
    }
    write(out, "static.csv", &st.csv())?;
    write(
        out,
        "static.md",
        &format!("# The static (state-based) trigger beside the dynamic trigger (Euler dt = {})\n\nThe static trigger fires both layers at once, so its two event counts are equal. The paper's bounds: Theorem 2's, one per layer, for the dynamic trigger; the appendix's, one for both layers, for the static trigger (the column \"respected (Theorem 2 or appendix)\" is for them). The direct bound (static trigger only) is `1 / sqrt(M_x^2/a^2 + M_z^2/b^2)` from `||e_x|| <= M_x tau`, `||e_z|| <= M_z tau`.\n\n{}", dt(), st.md()),
    )?;

    // Integrators.
    // One row per scenario and integrator, so that each cell holds one number; the
    // two differences are between the scenario's two runs and appear on both rows.
    let mut it = Table::new(&[
        "scenario",
        "integrator",
        "events physical",
        "events auxiliary",
        "smallest interval physical [s]",
        "smallest interval auxiliary [s]",
        "x0 - x_avg at t_end",
        "run time [s]",
        "steps",
        "largest |x difference| between the integrators",
        "largest |z difference| between the integrators",
    ]);
    let mut pairs: Vec<String> = NAMES.iter().map(|n| n.to_string()).collect();
    pairs.extend(BETAS.iter().map(|b| format!("static-beta{b}")));
    for name in &pairs {
        let e = res.get(&format!("{name}-euler"));
        let a = res.get(&format!("{name}-adaptive"));
        let sd = state_difference(e, a);
        let mx = sd.iter().map(|r| r.1).fold(0.0, f64::max);
        let mz = sd.iter().map(|r| r.2).fold(0.0, f64::max);
        for (integrator, run) in [("Euler", e), ("adaptive", a)] {
            let s = &run.summary;
            it.row(vec![
                name.clone(),
                integrator.to_string(),
                s.events.physical.count.to_string(),
                s.events.auxiliary.count.to_string(),
                num_or_dash(s.events.physical.min_interval),
                num_or_dash(s.events.auxiliary.min_interval),
                number(s.final_state.leader_minus_avg),
                number(run.seconds),
                s.stats.steps.to_string(),
                number(mx),
                number(mz),
            ]);
        }
    }
    write(out, "integrators.csv", &it.csv())?;
    write(
        out,
        "integrators.md",
        &format!("# Forward Euler (dt = {}, the paper's) against adaptive Dormand-Prince 5(4) with exact event location\n\nState differences on the common 0.01 s grid. Run times are wall times of one simulation while the runs share the machine's cores.\n\n{}", dt(), it.md()),
    )?;

    // Steady state.
    let mut ss = Table::new(&[
        "beta",
        "mean of x* (continuous coupling)",
        "x0 - mean x*",
        "x0 - x_avg, mean over the last tenth (Euler, event-triggered)",
        "x*",
    ]);
    // The CSV has a column per agent's x*, where the page's table lists them in a cell.
    let mut ss_csv = Table::default();
    for name in NAMES {
        let d = euler(res, name);
        if let Some(x) = steady_state(&d.sc, d.job.beta) {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            let cells = vec![
                format!("{}", d.job.beta),
                number(m),
                number(d.sc.leader - m),
                number(tail_error(d)),
            ];
            let each: Vec<String> = x.iter().map(|v| number(*v)).collect();
            if ss_csv.header.is_empty() {
                ss_csv.header = ss.header[..cells.len()]
                    .iter()
                    .cloned()
                    .chain((1..=x.len()).map(|i| format!("x*_{i}")))
                    .collect();
            }
            ss_csv.row(cells.iter().cloned().chain(each.iter().cloned()).collect());
            ss.row(
                cells
                    .into_iter()
                    .chain([format!("[{}]", each.join(", "))])
                    .collect(),
            );
        }
    }
    write(out, "steady-state.csv", &ss_csv.csv())?;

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
        let Some(cov) = coverage(d) else {
            continue;
        };
        let px2 = d.sc.norms.px.powi(2);
        let dmax = cov.reached;
        th.row(vec![
            format!("{}", d.job.beta),
            number(dmax),
            number(px2 * dmax * dmax / dy.c3),
            number(cov.eps),
            number(cov.covered),
            num_or_dash(d.summary.bounds.g1),
            num_or_dash(d.summary.bounds.g2),
            d.summary
                .final_state
                .ellipse_value
                .map_or("-".into(), number),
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
            "after the run (observed max ||d|| = {}, M_x = {}, M_z = {}):",
            number(d.summary.attack.max_norm),
            number(d.summary.bounds.observed_max_dx),
            number(d.summary.bounds.observed_max_dz)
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
                "  with the paper's stated lmin(Q_x) = {}: c3 + c1*beta = {} < {} ({}); computed lmin(Q_x) = {}",
                number(paper::STATED_LMIN_QX),
                number(c3 + c1 * d.job.beta),
                number(paper::STATED_LMIN_QX),
                if c3 + c1 * d.job.beta < paper::STATED_LMIN_QX { "holds" } else { "fails" },
                number(d.sc.design.lmin_qx)
            );
        }
        dc.push('\n');
    }
    write(out, "design-check.txt", &dc)?;

    let ex = experiment_table(res);
    write(out, "experiment.csv", &ex.csv())?;

    let cl = claims(res);
    let mut ct = Table::new(&["claim", "holds", "detail", "claimed by"]);
    for c in &cl {
        ct.row(vec![
            c.claim.clone(),
            c.verdict().into(),
            c.detail.clone(),
            claimed_by(c).into(),
        ]);
    }
    write(out, "claims.csv", &ct.csv())?;

    let ag = against_table(&res.against);
    write(
        out,
        "against-wmsr.csv",
        &super::against::against_csv_table(&res.against).csv(),
    )?;
    write(out, "against-wmsr.md", &ag.md())?;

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
        against: ag,
    })
}

/// One row per robot of every experiment run (the three scenarios and the attacked one
/// with the wrapped target): final position, saturation, commanded inputs and limits.
pub(super) fn experiment_table(res: &Results) -> Table {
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
                number(x),
                number(d.sc.leader - x),
                number(r.saturated_fraction[i]),
                number(r.max_abs_w[i]),
                number(r.turn_limit[i]),
                number(r.max_abs_v[i]),
                format!("{}", u.max_speed),
                number(r.max_radius_error[i]),
                s.events.physical.count.to_string(),
                s.events.auxiliary.count.to_string(),
                s.events.physical.min_interval.map_or("-".into(), number),
                s.events.auxiliary.min_interval.map_or("-".into(), number),
            ]);
        }
    }
    t
}
