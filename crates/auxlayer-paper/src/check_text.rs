//! The text of `auxlayer check`: a design report and a graph report as the terminal and
//! `design-check.txt` show them. Every number, the scenario's own values too, is written
//! by [`number`] (six significant digits), so that a value reads the same in a condition,
//! in the trigger's line and in the report's tables; the scenario file keeps every digit.
use auxlayer::number::number;
use auxlayer::robustness::GraphReport;
use auxlayer::scenario::TriggerParams;
use auxlayer::theory::DesignReport;
use std::fmt::Write;

/// The report as text.
pub fn format_report(r: &DesignReport) -> String {
    let mut s = String::new();
    let pinned = if r.pinned.len() <= 20 {
        format!("{:?}", r.pinned)
    } else {
        format!("{} agents", r.pinned.len())
    };
    match &r.edges {
        Some(edges) => {
            let _ = writeln!(
                s,
                "scenario {}: {} agents, edges {:?}, pinned {pinned}, leader x0 = {}",
                r.name,
                r.agents,
                edges,
                number(r.leader)
            );
        }
        None => {
            let _ = writeln!(
                s,
                "scenario {}: {} agents, {} edges, pinned {pinned}, leader x0 = {}",
                r.name,
                r.agents,
                r.edge_count,
                number(r.leader)
            );
        }
    }
    let _ = writeln!(
        s,
        "design: {:?}, beta = {}{}",
        r.design,
        number(r.beta),
        if r.sparse {
            " (sparse: no dense matrix above 500 agents)"
        } else {
            ""
        }
    );
    for (m, a) in &r.spectral_abscissa {
        match a {
            Some(a) => {
                let _ = writeln!(
                    s,
                    "  [ ok ] {m} is Hurwitz: largest real part of its eigenvalues {}",
                    number(*a)
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "  [ ok ] {m} is Hurwitz by construction (symmetric negative definite; see methods)"
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "  lmin(Q_x) = {}, lmin(Q_z) = {}",
        number(r.lmin_qx),
        number(r.lmin_qz)
    );
    let list = |v: &[f64]| {
        let cells: Vec<String> = v.iter().map(|v| number(*v)).collect();
        format!("[{}]", cells.join(", "))
    };
    if r.px_diagonal.is_empty() {
        let _ = writeln!(
            s,
            "  P_x = P_z = I ({} agents; D = G 1 not listed)",
            r.agents
        );
    } else {
        let _ = writeln!(s, "  P_x = diag{}", list(&r.px_diagonal));
        let _ = writeln!(s, "  P_z = diag{}", list(&r.pz_diagonal));
        let _ = writeln!(s, "  D = G 1 = {}", list(&r.d));
    }
    let _ = writeln!(
        s,
        "  {} norms: ||P_x|| = {}, ||P_x K|| = {}, ||P_z G|| = {}",
        r.norm,
        number(r.norms.px),
        number(r.norms.px_k),
        number(r.norms.pz_g)
    );
    let _ = writeln!(s, "methods:");
    for m in &r.methods {
        let _ = writeln!(
            s,
            "  {}: {}; accuracy: {}",
            m.quantity, m.method, m.accuracy
        );
    }
    let _ = writeln!(s, "trigger: {}", trigger_line(&r.trigger));
    if let Some(p) = &r.per_agent {
        let _ = writeln!(
            s,
            "  per agent (split = {}): Omega_i = {}, mu_i = {}, eta_i(0) = {}, nu_i(0) = {}; {}",
            p.split,
            number(p.omega_i),
            number(p.mu_i),
            number(p.eta0_i),
            number(p.nu0_i),
            if p.split == "equal" {
                format!("the agents' conditions sum to the layer's, so Theorem 1 holds with the layer's Omega and mu (derivation: {})", auxlayer::theory::DISTRIBUTED_PROOF)
            } else {
                format!(
                    "Theorem 1 holds with N Omega and N mu (derivation: {})",
                    auxlayer::theory::DISTRIBUTED_PROOF
                )
            }
        );
    }
    let hw = &r.hardware;
    let mut effects = Vec::new();
    if let Some(p) = hw.controller_period {
        effects.push(format!(
            "sampled controller at {} Hz (zero-order hold)",
            number(1.0 / p)
        ));
    }
    if hw.noise_std > 0.0 {
        effects.push(format!(
            "measurement noise std {} (seed {})",
            number(hw.noise_std),
            hw.noise_seed
        ));
    }
    if hw.delay > 0.0 {
        effects.push(format!("inter-layer delay {} s", number(hw.delay)));
    }
    let _ = writeln!(
        s,
        "dynamics: {}; hardware effects: {}",
        r.dynamics,
        if effects.is_empty() {
            "none".to_string()
        } else {
            effects.join(", ")
        }
    );
    let _ = writeln!(s, "conditions:");
    for c in &r.conditions {
        let _ = writeln!(
            s,
            "  [{}] {}: {}",
            if c.holds { " ok " } else { "FAIL" },
            c.name,
            c.detail
        );
    }
    let _ = writeln!(s, "bounds:");
    // Both theorems rest on every condition above: when one fails, their bounds are not
    // guaranteed, and each line says so.
    let failed: Vec<&str> = r
        .conditions
        .iter()
        .filter(|c| !c.holds)
        .map(|c| c.name.as_str())
        .collect();
    let caveat = if failed.is_empty() {
        String::new()
    } else {
        format!(
            " (not guaranteed: {} {})",
            failed.join("; "),
            if failed.len() == 1 { "fails" } else { "fail" }
        )
    };
    match r.miet_coefficients {
        Some((cx, cz)) if r.per_agent.is_some() => {
            let _ = writeln!(s, "  Theorem 2, per agent: tau_x,i >= {} / M_x,i, tau_z,i >= {} / M_z,i (M_x,i = max |x_i'|, M_z,i = max |z_i'|; `auxlayer run` reports them with the observed maxima){caveat}", number(cx), number(cz));
        }
        Some((cx, cz)) => {
            let _ = writeln!(s, "  Theorem 2: tau_x >= {} / M_x, tau_z >= {} / M_z (M = max ||x'||, max ||z'||; `auxlayer run` reports them with the observed M){caveat}", number(cx), number(cz));
        }
        None => {
            let line = match &r.trigger {
                // A periodic rule's inter-event time is its period, before any run.
                TriggerParams::Periodic { h } => format!(
                    "  MIET: the period, h = {} s (a periodic rule sends every h)",
                    number(*h)
                ),
                TriggerParams::Continuous => {
                    "  MIET: none (a continuous coupling sends at every solver step)".to_string()
                }
                _ => {
                    "  MIET: see `auxlayer run` (the bound needs the observed M_x, M_z)".to_string()
                }
            };
            let _ = writeln!(s, "{line}");
        }
    }
    match r.ellipse {
        Some((g1, g2)) => {
            let _ = writeln!(
                s,
                "  Theorem 1: the states enter ||x - x0 1||^2/{}^2 + ||z||^2/{}^2 < 1{caveat}",
                number(g1),
                number(g2)
            );
        }
        None => {
            let _ = writeln!(s, "  consensus ellipse: needs attack_bound (or a run: `auxlayer run` uses the largest ||d|| observed)");
        }
    }
    s
}

fn trigger_line(t: &TriggerParams) -> String {
    match t {
        TriggerParams::Continuous => "continuous coupling (no events)".into(),
        TriggerParams::Periodic { h } => format!("periodic, both layers every {} s", number(*h)),
        TriggerParams::Static {
            c1,
            c2,
            c3,
            kappa,
            eps,
            attack_bound,
            omega,
        } => {
            format!(
                "static: c1 = {}, c2 = {}, c3 = {}, kappa = {}, eps = {}, attack_bound = {}, eps - ||P_x||^2 Dbar^2/c3 = {}",
                number(*c1),
                number(*c2),
                number(*c3),
                number(*kappa),
                number(*eps),
                number(*attack_bound),
                number(*omega)
            )
        }
        TriggerParams::Dynamic {
            c1,
            c2,
            c3,
            sigma1,
            sigma2,
            omega,
            mu,
            eps,
            attack_bound,
            attack_term,
            split,
        } => {
            let kind = match split {
                None => "dynamic".to_string(),
                Some(sp) => format!(
                    "distributed (per agent, split = {}; Omega and mu are the layer's)",
                    sp.name()
                ),
            };
            let mut s = format!(
                "{kind}: c1 = {}, c2 = {}, c3 = {}, sigma1 = {}, sigma2 = {}, Omega = {}, mu = {}, attack term in the {attack_term:?} condition",
                number(*c1),
                number(*c2),
                number(*c3),
                number(*sigma1),
                number(*sigma2),
                number(*omega),
                number(*mu)
            );
            if let Some(e) = eps {
                s += &format!(", eps = {}", number(*e));
            }
            if let Some(d) = attack_bound {
                s += &format!(", attack_bound = {}", number(*d));
            }
            s
        }
    }
}

/// The graph part of the report as text.
pub fn format_graph(g: &GraphReport) -> String {
    let w = &g.w_msr;
    let mut s = format!(
        "graph: r-robust with r = {}; strongly r-robust w.r.t. the pinned agents with r = {}\n",
        g.robustness.describe(),
        g.robustness_wrt_pinned.describe()
    );
    let verdict = |h: Option<bool>| match h {
        Some(true) => " ok ",
        Some(false) => "FAIL",
        None => " ?? ",
    };
    let f = format!(
        "f = {}{}",
        w.f,
        if g.f_given {
            ""
        } else {
            ", the default: protocol.f not given"
        }
    );
    s += &format!(
        "  [{}] W-MSR ({f}) without faults needs strongly {}-robust w.r.t. the pinned agents\n",
        verdict(w.holds_without_faults),
        w.needs_without_faults
    );
    s += &format!(
        "  [{}] W-MSR ({f}) with up to f faulty neighbours per agent needs strongly {}-robust\n",
        verdict(w.holds_with_faults),
        w.needs_with_faults
    );
    if !w.agents_at_most_f_neighbours.is_empty() {
        let list = &w.agents_at_most_f_neighbours;
        let shown: Vec<String> = list.iter().take(20).map(|a| a.to_string()).collect();
        s += &format!(
            "  note: agent{} {}{} ha{} at most f = {} neighbours: W-MSR may discard all {} receive{} (the leader's link aside)\n",
            if list.len() > 1 { "s" } else { "" },
            shown.join(", "),
            if list.len() > 20 { ", ..." } else { "" },
            if list.len() > 1 { "ve" } else { "s" },
            w.f,
            if list.len() > 1 { "they" } else { "it" },
            if list.len() > 1 { "" } else { "s" },
        );
    }
    s
}
