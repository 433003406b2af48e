//! The paper's claims, checked on the runs, and the verdict `reproduce` ends with.

use super::*;

/// One checked claim: of the paper, or of this report (the section "Against W-MSR").
#[derive(Debug, Clone)]
pub struct Claim {
    /// What is claimed.
    pub claim: String,
    /// Whether the paper makes the claim; when not, it is this report's own.
    pub paper: bool,
    /// Whether our runs show it.
    pub holds: bool,
    /// The numbers.
    pub detail: String,
    /// For a theorem: whether every condition it rests on holds in the runs. When one
    /// fails, what the runs show is consistent with it but not guaranteed by it.
    pub guaranteed: bool,
}

/// Who makes a claim, as the tables say it: `the paper` or `this report`.
pub(super) fn claimed_by(c: &Claim) -> &'static str {
    if c.paper {
        "the paper"
    } else {
        "this report"
    }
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
    pub(super) fn class(&self) -> &'static str {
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
        paper: true,
        guaranteed: true,
        claim: "Without the auxiliary layer every agent goes to x_ad = -5".into(),
        holds: dev < 1e-3,
        detail: format!("max_i |x_i(t_end) - x_ad| = {}", number(dev)),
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
        paper: true,
        guaranteed: true,
        claim: "|x0 - x_avg| becomes smaller as beta grows (beta = 0, 1, 2.5, 5)".into(),
        holds: strictly(&finals, true) && strictly(&tails, true),
        detail: format!(
            "at t_end: {}; mean over the last tenth: {}",
            finals
                .iter()
                .map(|v| number(*v))
                .collect::<Vec<_>>()
                .join(", "),
            tails
                .iter()
                .map(|v| number(*v))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let sweep = res.sweep();
    let sweep_tail: Vec<f64> = sweep.iter().map(|d| tail_error(d).abs()).collect();
    let ff = falling_fraction(&sweep_tail);
    out.push(Claim {
        paper: true,
        guaranteed: true,
        claim: format!("|x0 - x_avg| falls with beta over the sweep ({} values in [0, 6])", sweep.len()),
        holds: ff > 0.9,
        detail: format!("{}% of the pairs beta_i < beta_j have a smaller mean |x0 - x_avg| over the last tenth at beta_j", number(100.0 * ff)),
    });
    for layer in Layer::BOTH {
        let counts: Vec<f64> = main[1..]
            .iter()
            .map(|d| layer_events(&d.summary, layer).count as f64)
            .collect();
        out.push(Claim {
            paper: true,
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
            paper: true,
            guaranteed: true,
            claim: format!(
                "The smallest {} inter-event time falls as beta grows (Table I)",
                layer.name()
            ),
            holds: strictly(&mins, true),
            detail: mins
                .iter()
                .map(|v| format!("{} s", number(*v)))
                .collect::<Vec<_>>()
                .join(", "),
        });
        let sweep_counts: Vec<f64> = sweep[1..]
            .iter()
            .map(|d| -(layer_events(&d.summary, layer).count as f64))
            .collect();
        let f = falling_fraction(&sweep_counts);
        out.push(Claim {
            paper: true,
            guaranteed: true,
            claim: format!(
                "More {} events as beta grows over the sweep (beta > 0)",
                layer.name()
            ),
            holds: f > 0.9,
            detail: format!(
                "{}% of the pairs beta_i < beta_j have more events at beta_j",
                number(100.0 * f)
            ),
        });
    }
    let osc: Vec<f64> = main[1..].iter().map(|d| oscillation(d)).collect();
    out.push(Claim {
        paper: true,
        guaranteed: true,
        claim: "More oscillation as beta grows (beta = 1, 2.5, 5)".into(),
        holds: strictly(&osc, false),
        detail: format!(
            "total variation of x_avg per second over the second half: {}",
            osc.iter()
                .map(|v| number(*v))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    });
    let respects = main[1..].iter().all(|d| {
        d.summary.events.physical.respects_miet != Some(false)
            && d.summary.events.auxiliary.respects_miet != Some(false)
    });
    out.push(Claim {
        paper: true,
        guaranteed: main[1..].iter().all(|d| bound_caveat(&d.summary).is_none()),
        claim: "Theorem 2: no two events of a layer closer than its MIET bound (with the observed M_x, M_z)".into(),
        holds: respects,
        detail: main[1..]
            .iter()
            .map(|d| {
                format!(
                    "beta = {}: {} >= {}, {} >= {}",
                    d.job.beta,
                    num_or_dash(d.summary.events.physical.min_interval),
                    num_or_dash(d.summary.bounds.miet_physical),
                    num_or_dash(d.summary.events.auxiliary.min_interval),
                    num_or_dash(d.summary.bounds.miet_auxiliary)
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
            + &caveats_once(&main[1..]),
    });
    let ell: Vec<Option<f64>> = main[1..]
        .iter()
        .map(|d| d.summary.final_state.ellipse_value)
        .collect();
    out.push(Claim {
        paper: true,
        guaranteed: true,
        claim: "Theorem 1: the states end inside the ellipse ||xt||^2/g1^2 + ||z||^2/g2^2 < 1 (g1, g2 from eps + mu)".into(),
        holds: ell.iter().all(|v| v.is_some_and(|v| v < 1.0)),
        detail: format!(
            "value at t_end for beta = 1, 2.5, 5: {}",
            ell.iter().map(|v| v.map_or("-".into(), number)).collect::<Vec<_>>().join(", ")
        ),
    });
    out.extend(against_claims(&res.against));
    out
}

/// The one-line verdict `reproduce` ends with: how many of the paper's claims hold and,
/// when the only failure is Theorem 1's ellipse while its assumption on `eps` fails, why
/// that failure is expected.
pub fn verdict(res: &Results, claims: &[Claim]) -> String {
    let failed: Vec<&Claim> = claims.iter().filter(|c| !c.holds).collect();
    let n = claims.len();
    let hold = claims.iter().filter(|c| c.confirmed()).count();
    let by = whose(claims);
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
            format!("verdict: all {n} checked claims hold in these runs{by}.")
        } else {
            format!("verdict: {hold} of {n} claims hold{by}{open}.")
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
        let uncovered: Vec<Coverage> = main
            .iter()
            .filter_map(|d| coverage(d))
            .filter(|c| c.covered < c.reached)
            .collect();
        return format!(
            "verdict: {hold} of {n} claims hold{by}{open}; the [FAIL] on Theorem 1 is expected: the paper's own example violates the theorem's assumption eps > ||P_x||^2 Dbar^2 / c3 ({}), so the theorem does not apply to it (report.html, \"Where this differs from the paper\").",
            coverage_text(&uncovered)
        );
    }
    format!(
        "verdict: {} of {n} claims FAIL unexpectedly ({}){by}{open}; see report.html and claims.csv.",
        failed.len(),
        failed
            .iter()
            .map(|c| c.claim.as_str())
            .collect::<Vec<_>>()
            .join("; ")
    )
}

/// The runs' caveats on their bounds, each said once with the gains it applies to:
/// `; beta = 1, 2.5, 5: not guaranteed: <condition> fails` when every run has the same.
fn caveats_once(runs: &[&Done]) -> String {
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    for d in runs {
        let Some(c) = bound_caveat(&d.summary) else {
            continue;
        };
        let beta = format!("{}", d.job.beta);
        match groups.iter_mut().find(|(text, _)| *text == c) {
            Some((_, betas)) => betas.push(beta),
            None => groups.push((c, vec![beta])),
        }
    }
    groups
        .iter()
        .map(|(c, betas)| format!("; beta = {}: {c}", betas.join(", ")))
        .collect()
}

/// Whose claims the verdict counts, from the claims themselves: ` (10 of the paper's 12,
/// 4 of this report's own 4)`, with the number that hold of each; empty without claims.
fn whose(claims: &[Claim]) -> String {
    let part = |paper: bool, name: &str| {
        let of: Vec<&Claim> = claims.iter().filter(|c| c.paper == paper).collect();
        let hold = of.iter().filter(|c| c.confirmed()).count();
        (!of.is_empty()).then(|| format!("{hold} of {name} {}", of.len()))
    };
    let parts: Vec<String> = [part(true, "the paper's"), part(false, "this report's own")]
        .into_iter()
        .flatten()
        .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!(" ({})", parts.join(", "))
    }
}

/// What the `eps` of a run under the dynamic trigger covers (Assumption 1 and Theorem 1:
/// `eps > ||P_x||^2 Dbar^2 / c3` holds for `Dbar < sqrt(eps c3) / ||P_x||`) beside what
/// its attack reached, both of the same run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coverage {
    /// The run's gain.
    pub beta: f64,
    /// The layer's `eps` (`theory::layer_constants`).
    pub eps: f64,
    /// The largest `||d||` that `eps` covers, `sqrt(eps c3 / ||P_x||^2)`.
    pub covered: f64,
    /// The largest `||d||` the attack reached along the run.
    pub reached: f64,
}

/// The coverage of a run's `eps`, or `None` when its trigger states no `eps`.
pub fn coverage(d: &Done) -> Option<Coverage> {
    let auxlayer::scenario::TriggerParams::Dynamic { c3, .. } = &d.sc.trigger_params else {
        return None;
    };
    let eps = auxlayer::theory::layer_constants(&d.sc)?.2?;
    let px2 = d.sc.norms.px.powi(2);
    Some(Coverage {
        beta: d.job.beta,
        eps,
        covered: (eps * c3 / px2).sqrt(),
        reached: d.summary.attack.max_norm,
    })
}

/// The runs' coverages in words, each `||d||` that `eps` covers beside what the attack
/// reached in the same run: `eps = 186.394 covers attacks up to ||d|| = 2.37092 at
/// beta = 1, where the offset attack reaches 18.2322; 0.543342 at beta = 5, where it
/// reaches 23.6771`. The `eps` is written once when every run has the same.
pub fn coverage_text(runs: &[Coverage]) -> String {
    let shared = runs.windows(2).all(|w| w[0].eps == w[1].eps);
    let parts: Vec<String> = runs
        .iter()
        .enumerate()
        .map(|(k, c)| {
            let lead = if k == 0 || !shared {
                format!("eps = {} covers attacks up to ||d|| = ", number(c.eps))
            } else {
                String::new()
            };
            let it = if k == 0 { "the offset attack" } else { "it" };
            format!(
                "{lead}{} at beta = {}, where {it} reaches {}",
                number(c.covered),
                number(c.beta),
                number(c.reached)
            )
        })
        .collect();
    parts.join("; ")
}

/// Table I and the claims as the terminal shows them, one line each.
pub fn overview(res: &Results) -> Vec<String> {
    let mut lines = vec![
        format!("Table I (smallest inter-event time, Euler dt = {}):", dt()),
        format!(
            "  {:<10} {:>5} {:>9} {:>9} {:>10}",
            "layer", "beta", "paper", "ours", "rel"
        ),
    ];
    for layer in Layer::BOTH {
        let table = match layer {
            Layer::Physical => TABLE1_PHYSICAL,
            Layer::Auxiliary => TABLE1_AUXILIARY,
        };
        for (k, name) in NAMES[1..].iter().enumerate() {
            let m = layer_events(&euler(res, name).summary, layer).min_interval;
            lines.push(format!(
                "  {:<10} {:>5} {:>9} {:>9} {:>10}",
                layer.name(),
                BETAS[k],
                number(table[k]),
                num_or_dash(m),
                pct(m.map(|v| v / table[k] - 1.0))
            ));
        }
    }
    for c in claims(res) {
        lines.push(format!("  [{}] {}: {}", c.tag(), c.claim, c.detail));
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::{coverage_text, Coverage};

    /// Each run's coverage stands beside its own attack, at its own beta; `eps` is
    /// written once when the runs share it and per run when they do not.
    #[test]
    fn each_coverage_is_set_beside_the_attack_of_its_run() {
        let run = |beta, eps, covered, reached| Coverage {
            beta,
            eps,
            covered,
            reached,
        };
        let shared = [
            run(1.0, 186.39439, 2.370_92, 18.2322),
            run(5.0, 186.39439, 0.543_342, 23.6771),
        ];
        assert_eq!(
            coverage_text(&shared),
            "eps = 186.394 covers attacks up to ||d|| = 2.37092 at beta = 1, where the offset attack reaches 18.2322; 0.543342 at beta = 5, where it reaches 23.6771"
        );
        let own = [run(1.0, 100.0, 2.0, 18.0), run(2.5, 50.0, 1.0, 20.0)];
        assert_eq!(
            coverage_text(&own),
            "eps = 100 covers attacks up to ||d|| = 2 at beta = 1, where the offset attack reaches 18; eps = 50 covers attacks up to ||d|| = 1 at beta = 2.5, where it reaches 20"
        );
    }
}
