//! Shared code of the integration tests: the paper scenario, scenario construction from
//! TOML text with overrides, and small vector functions.
#![allow(dead_code)]

pub mod reference;

use auxlayer::metrics::{summarize, Summary};
use auxlayer::scenario::parse_file;
use auxlayer::{simulate, Run, Scenario, ScenarioFile};
use std::path::{Path, PathBuf};

/// The scenario contract: the paper's simulation example.
pub fn paper_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-simulation.toml")
}

/// Text of the paper scenario.
pub fn paper_text() -> String {
    std::fs::read_to_string(paper_path()).expect("the paper scenario is readable")
}

/// Owned override strings.
pub fn ov(overrides: &[&str]) -> Vec<String> {
    overrides.iter().map(|s| s.to_string()).collect()
}

/// Parses scenario text with overrides (panics with the message on error).
pub fn file(text: &str, overrides: &[&str]) -> ScenarioFile {
    parse_file(text, Path::new("test.toml"), &ov(overrides))
        .unwrap_or_else(|e| panic!("parse: {e}"))
}

/// Parses and validates scenario text with overrides (panics with the message on error).
pub fn scenario(text: &str, overrides: &[&str]) -> Scenario {
    Scenario::from_file(file(text, overrides), "test").unwrap_or_else(|e| panic!("validate: {e}"))
}

/// Parses and validates scenario text with overrides, returning the error message.
pub fn rejection(text: &str, overrides: &[&str]) -> String {
    match parse_file(text, Path::new("test.toml"), &ov(overrides)) {
        Err(e) => e.to_string(),
        Ok(f) => match Scenario::from_file(f, "test") {
            Err(e) => e.to_string(),
            Ok(_) => panic!(
                "the scenario was accepted, but a rejection was expected (overrides {overrides:?})"
            ),
        },
    }
}

/// The paper scenario with overrides.
pub fn paper(overrides: &[&str]) -> Scenario {
    Scenario::from_path(&paper_path(), &ov(overrides))
        .unwrap_or_else(|e| panic!("paper scenario: {e}"))
}

/// Simulates the paper scenario with overrides, requires that the run completes, and
/// returns the scenario, the run and its summary.
pub fn run_paper(overrides: &[&str]) -> (Scenario, Run, Summary) {
    let sc = paper(overrides);
    let run = simulate(&sc);
    assert!(
        run.termination.completed(),
        "{overrides:?}: {}",
        run.termination.describe()
    );
    let s = summarize(&sc, &run);
    (sc, run, s)
}

/// Largest absolute difference of two slices of equal length.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Euclidean norm.
pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Rounds to `digits` significant digits.
pub fn sig(v: f64, digits: usize) -> f64 {
    format!("{:.*e}", digits - 1, v).parse().unwrap()
}

/// The paper's physical graph and pinning, for hand-written scenarios.
pub const PAPER_PHYSICAL: &str = r#"
[physical]
edges = [[1, 2], [1, 3], [1, 5], [2, 3], [3, 4]]
pinned = [1]
leader = 7.33861
initial = [1.0, 2.0, 3.0, 4.0, 5.0]
"#;

/// `A = -(L_x + B)` of the paper, as TOML rows.
pub const PAPER_A_ROWS: &str =
    "[[-4.0, 1.0, 1.0, 0.0, 1.0], [1.0, -2.0, 1.0, 0.0, 0.0], [1.0, 1.0, -3.0, 1.0, 0.0], [0.0, 0.0, 1.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0, -1.0]]";

/// A trigger as scenario data (written to TOML and read by the reference).
#[derive(Debug, Clone, PartialEq)]
pub enum TriggerSpec {
    /// `kind = "periodic"`.
    Periodic {
        /// Period.
        h: f64,
    },
    /// `kind = "static"`.
    Static {
        /// c1.
        c1: f64,
        /// c2.
        c2: f64,
        /// c3.
        c3: f64,
        /// kappa.
        kappa: f64,
        /// eps.
        eps: f64,
        /// Dbar.
        attack_bound: f64,
        /// Matrix norm.
        norm: &'static str,
    },
    /// `kind = "dynamic"` (or `"distributed"` with `split`).
    Dynamic {
        /// c1.
        c1: f64,
        /// c2.
        c2: f64,
        /// c3.
        c3: f64,
        /// sigma1.
        sigma1: f64,
        /// sigma2.
        sigma2: f64,
        /// Omega.
        omega: f64,
        /// mu.
        mu: f64,
        /// eta(0).
        eta0: f64,
        /// nu(0).
        nu0: f64,
        /// Matrix norm.
        norm: &'static str,
        /// `Some(split)`: the per-agent `kind = "distributed"` (docs/DISTRIBUTED.md).
        split: Option<&'static str>,
    },
}

/// A scenario as data: written to TOML for the simulator and turned into the reference's
/// model, so that both read the same numbers.
#[derive(Debug, Clone)]
pub struct Spec {
    /// Horizon.
    pub t_end: f64,
    /// Physical edges (1-based).
    pub edges: Vec<[usize; 2]>,
    /// Pinned agents (1-based).
    pub pinned: Vec<usize>,
    /// Leader.
    pub leader: f64,
    /// Initial physical states.
    pub x: Vec<f64>,
    /// Initial auxiliary states.
    pub z: Vec<f64>,
    /// beta.
    pub beta: f64,
    /// `design = "graph"` with these virtual edges and weights; `None`: mirror.
    pub aux_graph: Option<(Vec<[usize; 2]>, Vec<f64>)>,
    /// The attack.
    pub attack: reference::Attack,
    /// The trigger.
    pub trigger: TriggerSpec,
    /// Lines of `[solver]`.
    pub solver: String,
    /// Lines of `[hardware]` (empty: none).
    pub hardware: String,
}

fn list<T: std::fmt::Debug>(v: &[T]) -> String {
    format!("{v:?}")
}

impl Spec {
    /// The paper scenario (`scenarios/paper-simulation.toml`) as data.
    pub fn paper() -> Spec {
        Spec {
            t_end: 20.0,
            edges: vec![[1, 2], [1, 3], [1, 5], [2, 3], [3, 4]],
            pinned: vec![1],
            leader: 7.33861,
            x: vec![1.0, 2.0, 3.0, 4.0, 5.0],
            z: vec![0.0; 5],
            beta: 1.0,
            aux_graph: None,
            attack: reference::Attack::Offset { target: -5.0 },
            trigger: TriggerSpec::Dynamic {
                c1: 0.04,
                c2: 0.04,
                c3: 0.1,
                sigma1: 1.0,
                sigma2: 1.0,
                omega: 1.0,
                mu: 0.27775,
                eta0: 0.0,
                nu0: 0.0,
                norm: "frobenius",
                split: None,
            },
            solver: "method = \"adaptive\"\nrtol = 1e-10\natol = 1e-12\n".into(),
            hardware: String::new(),
        }
    }

    /// A ring of `n` agents, agent 1 pinned, no attack, the paper's dynamic constants.
    pub fn ring(n: usize) -> Spec {
        let mut edges: Vec<[usize; 2]> = (1..n).map(|i| [i, i + 1]).collect();
        edges.push([1, n]);
        Spec {
            edges,
            x: (0..n).map(|i| (i as f64 * 1.7).sin() * 2.0).collect(),
            z: vec![0.0; n],
            leader: 1.0,
            attack: reference::Attack::None,
            ..Spec::paper()
        }
    }

    /// The scenario as TOML text.
    pub fn text(&self) -> String {
        use std::fmt::Write;
        let mut s = format!(
            "name = \"generated\"\nt_end = {:?}\n\n[physical]\n",
            self.t_end
        );
        let _ = writeln!(s, "edges = {}", list(&self.edges));
        let _ = writeln!(s, "pinned = {}", list(&self.pinned));
        let _ = writeln!(s, "leader = {:?}", self.leader);
        let _ = writeln!(s, "initial = {}\n\n[auxiliary]", list(&self.x));
        let _ = writeln!(s, "beta = {:?}", self.beta);
        let _ = writeln!(s, "initial = {}", list(&self.z));
        match &self.aux_graph {
            None => s.push_str("design = \"mirror\"\n"),
            Some((e, w)) => {
                let _ = writeln!(
                    s,
                    "design = \"graph\"\nedges = {}\nweights = {}",
                    list(e),
                    list(w)
                );
            }
        }
        s.push_str("\n[attack]\n");
        match &self.attack {
            reference::Attack::None => s.push_str("kind = \"none\"\n"),
            reference::Attack::Offset { target } => {
                let _ = writeln!(s, "kind = \"offset\"\ntarget = {target:?}");
            }
            reference::Attack::Constant(d) => {
                let _ = writeln!(s, "kind = \"constant\"\nd = {}", list(d));
            }
            reference::Attack::Links(links) => {
                s.push_str("kind = \"links\"\nlinks = [\n");
                for l in links {
                    let _ = writeln!(
                        s,
                        "  {{ from = {}, to = {}, bias = {:?}, amplitude = {:?}, frequency = {:?}, phase = {:?} }},",
                        l.from, l.to, l.bias, l.amplitude, l.frequency, l.phase
                    );
                }
                s.push_str("]\n");
            }
        }
        s.push_str("\n[trigger]\n");
        match &self.trigger {
            TriggerSpec::Periodic { h } => {
                let _ = writeln!(s, "kind = \"periodic\"\nh = {h:?}");
            }
            TriggerSpec::Static {
                c1,
                c2,
                c3,
                kappa,
                eps,
                attack_bound,
                norm,
            } => {
                let _ = writeln!(
                    s,
                    "kind = \"static\"\nc1 = {c1:?}\nc2 = {c2:?}\nc3 = {c3:?}\nkappa = {kappa:?}\neps = {eps:?}\nattack_bound = {attack_bound:?}\nnorm = \"{norm}\""
                );
            }
            TriggerSpec::Dynamic {
                c1,
                c2,
                c3,
                sigma1,
                sigma2,
                omega,
                mu,
                eta0,
                nu0,
                norm,
                split,
            } => {
                let kind = if split.is_some() {
                    "distributed"
                } else {
                    "dynamic"
                };
                let _ = writeln!(
                    s,
                    "kind = \"{kind}\"\nc1 = {c1:?}\nc2 = {c2:?}\nc3 = {c3:?}\nsigma1 = {sigma1:?}\nsigma2 = {sigma2:?}\nomega = {omega:?}\nmu = {mu:?}\neta0 = {eta0:?}\nnu0 = {nu0:?}\nnorm = \"{norm}\""
                );
                if let Some(split) = split {
                    let _ = writeln!(s, "split = \"{split}\"");
                }
            }
        }
        let _ = write!(s, "\n[solver]\n{}", self.solver);
        if !self.hardware.is_empty() {
            let _ = write!(s, "\n[hardware]\n{}", self.hardware);
        }
        s
    }

    /// The validated scenario, with overrides.
    pub fn scenario(&self, overrides: &[&str]) -> Scenario {
        scenario(&self.text(), overrides)
    }

    /// The reference's model of the same numbers.
    pub fn model(&self) -> reference::Model {
        let m = reference::Model::mirror(
            &self.edges,
            &self.pinned,
            self.leader,
            self.beta,
            &self.x,
            &self.z,
        )
        .attacked(self.attack.clone());
        match &self.aux_graph {
            None => m,
            Some((e, w)) => m.graph_design(e, w),
        }
    }

    /// The reference's rule with the constants of MODEL.md §5 and §6.
    pub fn rule(&self) -> reference::Rule {
        let m = self.model();
        match self.trigger {
            TriggerSpec::Periodic { h } => reference::Rule::Periodic { h },
            TriggerSpec::Static {
                c1,
                c2,
                c3,
                kappa,
                eps,
                attack_bound,
                norm,
            } => reference::static_rule(&m, c1, c2, c3, kappa, eps, attack_bound, norm),
            TriggerSpec::Dynamic {
                c1,
                c2,
                sigma1,
                sigma2,
                omega,
                mu,
                eta0,
                nu0,
                norm,
                split,
                ..
            } => match split {
                None => {
                    reference::dynamic_rule(&m, c1, c2, sigma1, sigma2, omega, mu, eta0, nu0, norm)
                }
                Some(split) => reference::distributed_rule(
                    &m, c1, c2, sigma1, sigma2, omega, mu, eta0, nu0, norm, split,
                ),
            },
        }
    }

    /// Sets the solver lines.
    pub fn with_solver(mut self, lines: &str) -> Spec {
        self.solver = lines.to_string();
        self
    }
}

/// Event times of one layer of a simulator run.
pub fn layer_times(run: &Run, layer: auxlayer::trigger::Layer) -> Vec<f64> {
    run.events
        .iter()
        .filter(|e| e.layer == layer)
        .map(|e| e.t)
        .collect()
}

/// Runs the simulator on `spec` and the RK4 reference with step `h`, and asserts equal
/// event counts per layer, event times within `time_tol` and final `[x, z, eta, nu]`
/// within `state_tol`. Returns both runs.
pub fn assert_matches_reference(
    what: &str,
    spec: &Spec,
    h: f64,
    delay: f64,
    time_tol: f64,
    state_tol: f64,
) -> (Run, reference::Run) {
    use auxlayer::trigger::Layer;
    let sc = spec.scenario(&[]);
    let run = simulate(&sc);
    assert!(
        run.termination.completed(),
        "{what}: {}",
        run.termination.describe()
    );
    let r = reference::simulate(
        &spec.model(),
        &spec.rule(),
        reference::Options::new(h, spec.t_end).delayed(delay),
    );
    for (layer, side) in [
        (Layer::Physical, reference::Side::Physical),
        (Layer::Auxiliary, reference::Side::Auxiliary),
    ] {
        let (ts, tr) = (layer_times(&run, layer), r.times(side));
        let first_diff = ts
            .iter()
            .zip(&tr)
            .enumerate()
            .find(|(_, (a, b))| (*a - *b).abs() > time_tol)
            .map(|(k, (a, b))| format!("event {k}: simulator {a:.15}, reference {b:.15}"));
        assert_eq!(
            ts.len(),
            tr.len(),
            "{what}: {} events: simulator {}, reference {} (first difference: {first_diff:?})",
            layer.name(),
            ts.len(),
            tr.len()
        );
        assert!(
            first_diff.is_none(),
            "{what}: {} {}",
            layer.name(),
            first_diff.unwrap()
        );
    }
    let n = spec.x.len();
    let d = max_abs_diff(&run.y_final[..2 * n + 2], &r.y_final[..2 * n + 2]);
    assert!(
        d <= state_tol,
        "{what}: final state differs by {d:e} (tolerance {state_tol:e})"
    );
    (run, r)
}
