//! The scale-ready model: graph
//! generators in O(N + edges) with the edge sets of the all-pairs loops, sparse designs
//! against the dense ones, no hang on designs that used to hang, size limits before any
//! allocation, bounded messages, finite norms, the distributed trigger's keys and
//! theory, initial states, `[output]`, the new solver and hardware keys.

mod common;

use auxlayer::design::{pinned_system_matrix, LayerDesign, DENSE_MAX};
use auxlayer::graph::{Generator, Graph};
use auxlayer::linalg::MatrixNorm;
use auxlayer::rng::SplitMix64;
use auxlayer::scenario::Split;
use auxlayer::sim::AgentEvents;
use auxlayer::trigger::Scope;
use auxlayer::Scenario;
use common::*;
use nalgebra::DVector;
use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

/// Runs `f` on a thread and fails if it takes longer than `limit` (a hang, not a timing).
fn within<T: Send + 'static>(limit: Duration, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    rx.recv_timeout(limit)
        .expect("finished within the time bound (a hang otherwise)")
}

fn bench(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/bench/{name}.toml"))
}

/// A scenario on a generated graph (mirror design, distributed trigger by default).
fn generated(graph: &str, trigger: &str) -> String {
    format!(
        "t_end = 1.0\n[physical]\ngraph = {graph}\npinned = [1]\nleader = 1.0\ninitial = 0.5\n[auxiliary]\nbeta = 1.0\ndesign = \"mirror\"\n[trigger]\n{trigger}\n"
    )
}

const DISTRIBUTED: &str = "kind = \"distributed\"\nc1 = 0.02\nc2 = 0.02\nc3 = 0.1\nsigma1 = 1.0\nsigma2 = 1.0\nomega = 2.0\nmu = 3.0\neta0 = 4.0\nnu0 = 8.0\nnorm = \"spectral\"";

// ---- graph generators ---------------------------------------------------------------

#[test]
fn random_geometric_cells_give_the_all_pairs_edge_set() {
    for (agents, radius, seed) in [
        (1, 0.3, 1),
        (50, 0.3, 3),
        (400, 0.08, 7),
        (2000, 0.03, 11),
        (300, 0.9, 2),
        (200, 1e-4, 5),
    ] {
        let g = Graph::generate(
            &Generator::RandomGeometric {
                agents,
                radius,
                seed,
                numbering: Default::default(),
            },
            "g",
        )
        .unwrap();
        let mut rng = SplitMix64::new(seed);
        let pts: Vec<(f64, f64)> = (0..agents)
            .map(|_| (rng.next_f64(), rng.next_f64()))
            .collect();
        let mut all_pairs = Vec::new();
        for i in 0..agents {
            for j in i + 1..agents {
                let (dx, dy) = (pts[i].0 - pts[j].0, pts[i].1 - pts[j].1);
                if dx * dx + dy * dy < radius * radius {
                    all_pairs.push((i, j));
                }
            }
        }
        assert_eq!(g.edges(), &all_pairs[..], "n = {agents}, r = {radius}");
    }
}

#[test]
fn erdos_renyi_draws_every_pair_below_the_threshold_and_skips_above() {
    let (agents, p, seed) = (300, 0.05, 9);
    let g = Graph::generate(&Generator::ErdosRenyi { agents, p, seed }, "g").unwrap();
    let mut rng = SplitMix64::new(seed);
    let mut pairs = Vec::new();
    for i in 0..agents {
        for j in i + 1..agents {
            if rng.next_f64() < p {
                pairs.push((i, j));
            }
        }
    }
    assert_eq!(g.edges(), &pairs[..]);
    // Geometric skipping: the expected number of edges, within 5 standard deviations.
    let (agents, p) = (20_000usize, 1e-3);
    let g = Graph::generate(&Generator::ErdosRenyi { agents, p, seed }, "g").unwrap();
    let m = (agents * (agents - 1) / 2) as f64;
    let (mean, sd) = (p * m, (p * (1.0 - p) * m).sqrt());
    let got = g.edges().len() as f64;
    assert!(
        (got - mean).abs() < 5.0 * sd,
        "{got} edges, expected {mean} +- {sd}"
    );
    assert!(g.edges().windows(2).all(|w| w[0] < w[1] && w[0].0 < w[0].1));
}

// ---- sparse designs against the dense ones ------------------------------------------

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn sparse_designs_agree_with_the_dense_ones_where_both_apply() {
    for spec in [
        Generator::Ring { agents: 30 },
        Generator::Grid { rows: 6, cols: 7 },
        Generator::RandomGeometric {
            agents: 80,
            radius: 0.3,
            seed: 1,
            numbering: Default::default(),
        },
    ] {
        let g = Graph::generate(&spec, "g").unwrap();
        g.require_connected("g").unwrap();
        let n = g.len();
        let mut b = vec![0.0; n];
        b[0] = 1.0;
        b[n / 2] = 1.0;
        let a = pinned_system_matrix(&g.laplacian(), &DVector::from_vec(b.clone()));
        let a_csr = g.pinned_laplacian_csr(&b).scaled(-1.0);
        assert_eq!(a_csr.to_row_major(), a.transpose().as_slice().to_vec());
        let dense = LayerDesign::mirror(a.clone(), DVector::from_vec(b.clone())).unwrap();
        let sparse = LayerDesign::mirror_sparse(a_csr.clone(), b.clone()).unwrap();
        assert!(sparse.is_sparse() && sparse.a.nrows() == 0);
        assert!(sparse.lmin_bounds.is_none());
        assert!(rel(sparse.lmin_qx, dense.lmin_qx) < 1e-8, "{spec:?}");
        assert!(rel(sparse.lmin_qz, dense.lmin_qz) < 1e-8, "{spec:?}");
        for norm in [MatrixNorm::Frobenius, MatrixNorm::Spectral] {
            let (s, d) = (sparse.norms(norm), dense.norms(norm));
            for (x, y) in [(s.px, d.px), (s.px_k, d.px_k), (s.pz_g, d.pz_g)] {
                assert!(rel(x, y) < 1e-9, "{spec:?} {norm:?}: {x} vs {y}");
            }
        }
        assert_eq!(sparse.d.as_slice(), dense.d.as_slice());
        assert_eq!(sparse.sparse.px, dense.sparse.px);
        // The graph design: a second graph for the virtual agents, weights on two agents.
        let gz = Graph::generate(&Generator::Path { agents: n }, "g").unwrap();
        let mut w = vec![0.0; n];
        w[1] = 0.5;
        w[n - 1] = 2.0;
        let dense_g = LayerDesign::graph(
            a,
            DVector::from_vec(b.clone()),
            &gz.laplacian(),
            &DVector::from_vec(w.clone()),
        )
        .unwrap();
        let sparse_g =
            LayerDesign::graph_sparse(a_csr, b, gz.pinned_laplacian_csr(&w).scaled(-1.0)).unwrap();
        assert!(rel(sparse_g.lmin_qz, dense_g.lmin_qz) < 1e-8, "{spec:?}");
        for norm in [MatrixNorm::Frobenius, MatrixNorm::Spectral] {
            let (s, d) = (sparse_g.norms(norm), dense_g.norms(norm));
            for (x, y) in [(s.px, d.px), (s.px_k, d.px_k), (s.pz_g, d.pz_g)] {
                assert!(rel(x, y) < 1e-9, "graph {spec:?} {norm:?}: {x} vs {y}");
            }
        }
    }
}

#[test]
fn above_the_threshold_the_scenario_is_sparse_and_states_its_methods() {
    let text = generated("{ kind = \"grid\", rows = 25, cols = 25 }", DISTRIBUTED);
    let sc = scenario(&text, &[]);
    assert!(sc.agents() > DENSE_MAX);
    assert!(sc.design.is_sparse());
    let law = sc.law();
    assert_eq!(law.n(), 625);
    // The same quantities from the dense construction.
    let g = Graph::generate(&Generator::Grid { rows: 25, cols: 25 }, "g").unwrap();
    let mut b = vec![0.0; 625];
    b[0] = 1.0;
    let dense = LayerDesign::mirror(
        pinned_system_matrix(&g.laplacian(), &DVector::from_vec(b.clone())),
        DVector::from_vec(b),
    )
    .unwrap();
    assert!(rel(sc.design.lmin_qx, dense.lmin_qx) < 1e-6);
    assert!(rel(sc.norms.pz_g, dense.norms(MatrixNorm::Spectral).pz_g) < 1e-9);
    let report = auxlayer::theory::design_report(&sc);
    let methods: Vec<String> = report
        .methods
        .iter()
        .map(|m| format!("{}: {} ({})", m.quantity, m.method, m.accuracy))
        .collect();
    let all = methods.join("\n");
    for part in [
        "A Hurwitz: by construction",
        "P = diag(chi_i / zeta_i) = I",
        "lmin(Q_x) = 2 lmin(-A): Lanczos",
        "an eigenvalue lies within",
        "||P_x||_2 = 1",
    ] {
        assert!(all.contains(part), "{part:?} not in\n{all}");
    }
    // Its numbers are written as `check` writes every other (`auxlayer::number`), not
    // in Rust's `e` notation.
    let chars: Vec<char> = all.chars().collect();
    let e_notation = chars
        .windows(3)
        .any(|w| w[0].is_ascii_digit() && w[1] == 'e' && (w[2] == '-' || w[2].is_ascii_digit()));
    assert!(!e_notation, "{all}");
    assert!(all.contains("×10⁻"), "{all}");
    assert!(report.spectral_abscissa.iter().all(|(_, v)| v.is_none()));
    assert!(report.edges.is_none() && report.edge_count == 1200);
}

// ---- no hang ------------------------------------------------------------------------

#[test]
fn complete_and_star_graphs_validate_without_hanging() {
    for graph in [
        "{ kind = \"complete\", agents = 11 }",
        "{ kind = \"complete\", agents = 18 }",
        "{ kind = \"complete\", agents = 20 }",
        "{ kind = \"complete\", agents = 38 }",
        "{ kind = \"complete\", agents = 41 }",
        "{ kind = \"star\", agents = 42 }",
    ] {
        let text = generated(graph, "kind = \"continuous\"");
        let sc = within(Duration::from_secs(60), move || {
            Scenario::from_file(file(&text, &[]), "t").map(|sc| sc.design.lmin_qx)
        });
        let l = sc.unwrap_or_else(|e| panic!("{graph}: {e}"));
        assert!(l > 0.0, "{graph}");
    }
}

#[test]
fn a_zero_k_is_rejected_as_not_invertible_without_hanging() {
    let text = "t_end = 1.0\n[physical]\nedges = [[1, 2], [2, 3]]\npinned = [1]\nleader = 1.0\ninitial = [0.0, 0.0, 0.0]\n[auxiliary]\nbeta = 1.0\ndesign = \"explicit\"\nH = [[-2.0, 1.0, 0.0], [1.0, -2.0, 1.0], [0.0, 1.0, -1.0]]\nK = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]\nG = [[-2.0, 1.0, 0.0], [1.0, -2.0, 1.0], [0.0, 1.0, -1.0]]\n[trigger]\nkind = \"continuous\"\n".to_string();
    let m = within(Duration::from_secs(60), move || rejection(&text, &[]));
    assert_eq!(
        m,
        "design: K is singular (|det| = 0); it must be invertible"
    );
}

// ---- size limits before allocation --------------------------------------------------

#[test]
fn huge_sizes_are_rejected_before_anything_is_allocated() {
    let m = within(Duration::from_secs(30), || {
        reject_paper(&["physical.edges=[[1, 2], [2, 4294967296]]"])
    });
    assert_eq!(
        m,
        "`physical.edges` = [2, 4294967296]: expected agents numbered at most 2000000, the limit `physical.max_agents` (edge [2, 4294967296] names agent 4294967296; raise the limit to allow more agents)"
    );
    let m = within(Duration::from_secs(30), || {
        reject_paper(&["physical.edges=[[1, 9223372036854775807]]"])
    });
    assert!(
        m.contains("names agent 9223372036854775807") && m.contains("`physical.max_agents`"),
        "{m}"
    );
    let ring =
        "physical={graph={kind=\"ring\", agents=1000000000}, pinned=[1], leader=1.0, initial=0.0}";
    let m = within(Duration::from_secs(30), move || reject_paper(&[ring]));
    assert_eq!(
        m,
        "`physical.graph.agents` = 1000000000: expected at most 2000000 agents, the limit `physical.max_agents` (raise it to allow more; memory grows as O(N + edges))"
    );
    let m = reject_paper(&["physical.agents=100000000"]);
    assert!(
        m.starts_with("`physical.agents` = 100000000: expected at most 2000000 agents"),
        "{m}"
    );
    // A complete graph of many agents: the edge limit.
    let m = reject_paper(&[
        "physical={graph={kind=\"complete\", agents=100000}, pinned=[1], leader=1.0, initial=0.0}",
    ]);
    assert!(
        m.contains("`physical.max_edges`") && m.contains("complete graph"),
        "{m}"
    );
    let m = reject_paper(&["physical={graph={kind=\"grid\", rows=4294967296, cols=4294967296}, pinned=[1], leader=1.0, initial=0.0}"]);
    assert!(m.contains("`physical.max_agents`"), "{m}");
}

fn reject_paper(overrides: &[&str]) -> String {
    rejection(&paper_text(), overrides)
}

#[test]
fn the_agent_limit_is_raisable() {
    let text = generated("{ kind = \"path\", agents = 20 }", "kind = \"continuous\"");
    let m = rejection(&text, &["physical.max_agents=10"]);
    assert!(m.contains("at most 10 agents"), "{m}");
    scenario(&text, &["physical.max_agents=20"]);
}

// ---- bounded messages ---------------------------------------------------------------

#[test]
fn unreachable_agents_are_counted_and_the_first_few_shown() {
    let m = reject_paper(&["physical.agents=3000", "physical.initial=0.0"]);
    assert_eq!(
        m,
        "`physical.edges`: the graph is disconnected: 2995 agents (the first 10: 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, ...) cannot be reached from agent 1; consensus needs a connected graph"
    );
}

#[test]
fn an_edge_beyond_the_initial_values_names_the_edge() {
    let m = reject_paper(&["physical.edges=[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4], [5, 9]]"]);
    assert_eq!(
        m,
        "`physical.edges`: edge [5, 9] names agent 9, but there are 5 agents (`physical.initial` has 5 values); fix the edge, or give 9 initial values or `physical.agents`"
    );
}

// ---- finite norms and attack values -------------------------------------------------

#[test]
fn overflowing_design_norms_and_attack_values_are_rejected_with_the_key() {
    let m = reject_paper(&[
        "auxiliary.design=\"graph\"",
        "auxiliary.edges=[[1, 2], [2, 3], [3, 4], [4, 5]]",
        "auxiliary.weights=[1.0, 1e300, 1.0, 1.0, 1.0]",
    ]);
    assert!(m.starts_with("`auxiliary.weights`"), "{m}");
    let m = reject_paper(&["attack={kind=\"constant\", d=[1e160, 0.0, 0.0, 0.0, 0.0]}"]);
    assert!(
        m.starts_with(
            "`attack.d` = a vector of norm 10¹⁶⁰: expected values whose norm squared is finite"
        ),
        "{m}"
    );
    let m = reject_paper(&["attack.target=1e200"]);
    assert!(
        m.starts_with("`attack.target` = 10²⁰⁰: expected a number whose square is finite (|value| < 1.3×10¹⁵⁴)"),
        "{m}"
    );
    // Big but representable values still pass, and norms are computed without overflow.
    assert!(rel(auxlayer::linalg::scaled_norm(&[3e200, 4e200]), 5e200) < 1e-15);
    assert!(rel(auxlayer::linalg::scaled_norm(&[3e-200, 4e-200]), 5e-200) < 1e-15);
    assert_eq!(auxlayer::linalg::scaled_norm(&[3.0, 4.0]), 5.0);
}

// ---- missing keys -------------------------------------------------------------------

#[test]
fn every_missing_key_of_a_section_is_reported_at_once() {
    let m = rejection(
        &format!("t_end = 1.0\n{PAPER_PHYSICAL}\n[auxiliary]\nbeta = 1.0\ndesign = \"mirror\"\n[trigger]\nkind = \"static\"\nc1 = 0.04\nc2 = 0.04\nc3 = 0.1\nkappa = 0.5\n"),
        &[],
    );
    assert_eq!(
        m,
        "test.toml: `trigger`: missing field `eps` (a positive number > ||P_x||^2 Dbar^2 / c3), missing field `attack_bound` (Dbar, the designer's bound on ||d||: a number >= 0)"
    );
    let m = rejection(
        &format!("t_end = 1.0\n{PAPER_PHYSICAL}\n[trigger]\nkind = \"continuous\"\n"),
        &[],
    );
    assert_eq!(
        m,
        "test.toml: section `[auxiliary]` is missing: it needs `beta` (the inter-layer gain beta >= 0), `design` (\"mirror\", \"graph\" or \"explicit\")"
    );
    let m = rejection(
        "t_end = 1.0\n[physical]\ngraph = { kind = \"ring\", agents = 8 }\n[auxiliary]\ndesign = \"mirror\"\n[trigger]\nkind = \"continuous\"\n",
        &[],
    );
    assert!(m.contains("`physical`: missing field `pinned`"), "{m}");
    assert!(m.contains("missing field `leader`"), "{m}");
    assert!(
        m.contains("missing field `initial` (8 values, one per agent: a list"),
        "{m}"
    );
    assert!(m.contains("`auxiliary`: missing field `beta`"), "{m}");
}

// ---- initial states -----------------------------------------------------------------

#[test]
fn initial_states_take_a_list_a_scalar_or_a_seeded_generator() {
    let text = generated("{ kind = \"ring\", agents = 6 }", "kind = \"continuous\"");
    let sc = scenario(&text, &[]);
    assert_eq!(sc.initial_x, vec![0.5; 6]);
    assert_eq!(sc.initial_z, vec![0.0; 6]);
    let sc = scenario(
        &text,
        &[
            "physical.initial={kind=\"uniform\", low=-1.0, high=1.0, seed=7}",
            "auxiliary.initial=2",
        ],
    );
    let mut rng = SplitMix64::new(7);
    let expect: Vec<f64> = (0..6).map(|_| -1.0 + 2.0 * rng.next_f64()).collect();
    assert_eq!(sc.initial_x, expect);
    assert_eq!(sc.initial_z, vec![2.0; 6]);
    // The effective scenario writes the generator back as it was given.
    let back = toml::to_string(&sc.file).unwrap();
    assert!(back.contains("kind = \"uniform\""), "{back}");
    let m = rejection(&text, &["physical.initial={kind=\"uniform\", low=1.0}"]);
    assert!(
        m.contains("`physical.initial`: missing field `high`"),
        "{m}"
    );
    let m = rejection(
        &text,
        &["physical.initial={kind=\"normal\", low=1.0, high=2.0}"],
    );
    assert!(m.contains("`physical.initial.kind`"), "{m}");
    let m = rejection(&text, &["physical.initial=\"zero\""]);
    assert!(
        m.contains("`physical.initial`") && m.contains("one number for every agent"),
        "{m}"
    );
}

// ---- [output], solver and hardware keys, [network] ----------------------------------

#[test]
fn output_section_solver_keys_hardware_events_and_network() {
    let text = generated("{ kind = \"ring\", agents = 100 }", DISTRIBUTED);
    let sc = scenario(
        &text,
        &[
            "output.agents=[1, 100]",
            "output.record_events=false",
            "output.events=false",
            "output.max_bytes=1000",
            "output.record_dt=0.5",
            "solver.event_rtol=1e-8",
            "solver.max_steps=10",
            "solver.max_wall_s=5.0",
            "network.peers=[\"a\", \"b\"]",
        ],
    );
    assert_eq!(sc.output.agents, Some(vec![0, 99]));
    assert!(!sc.output.record_events && !sc.output.events);
    assert_eq!(sc.output.max_bytes, 1000);
    assert_eq!(sc.solver.record_dt, 0.5);
    assert_eq!(sc.solver.event_rtol, 1e-8);
    assert_eq!((sc.solver.max_steps, sc.solver.max_wall_s), (10, 5.0));
    assert_eq!(sc.solver.agent_events, AgentEvents::Batched);
    assert!(sc.network.as_ref().unwrap().contains_key("peers"));
    let small = paper(&[]);
    assert_eq!(small.solver.agent_events, AgentEvents::Exact);
    assert_eq!(small.output, auxlayer::sim::Recording::default());
    assert_eq!(small.solver.event_rtol, 1e-6);
    let m = rejection(&text, &["output.agents=[101]"]);
    assert_eq!(
        m,
        "`output.agents`: agent 101 is out of range: agents are numbered 1..=100"
    );
    let m = rejection(&text, &["output.record_dt=0.5", "solver.record_dt=0.5"]);
    assert!(m.contains("record_dt in one place"), "{m}");
    let m = rejection(&text, &["solver.event_rtol=1.0"]);
    assert_eq!(
        m,
        "`solver.event_rtol` = 1: expected a relative accuracy in (0, 1)"
    );
    let m = rejection(&text, &["solver.agent_events=\"sometimes\""]);
    assert!(m.contains("\"exact\", \"batched\" or \"auto\""), "{m}");
    let m = rejection(&text, &["hardware.events=\"ticks\""]);
    assert!(
        m.contains("`hardware.events`") && m.contains("controller_rate"),
        "{m}"
    );
    let sc = scenario(
        &text,
        &[
            "hardware.events=\"ticks\"",
            "hardware.controller_rate=100.0",
        ],
    );
    assert!(sc.hardware.events_at_ticks);
}

// ---- the distributed trigger --------------------------------------------------------

#[test]
fn distributed_trigger_shares_the_constants_as_split_says() {
    let text = generated("{ kind = \"ring\", agents = 10 }", DISTRIBUTED);
    for (split, share) in [("equal", 0.1), ("per-agent", 1.0)] {
        let sc = scenario(&text, &[&format!("trigger.split=\"{split}\"")]);
        let rule = sc.trigger.as_dynamic().expect("dynamic rule");
        assert_eq!(rule.scope, Scope::Agent);
        assert!((rule.omega - 2.0 * share).abs() < 1e-15 && (rule.mu - 3.0 * share).abs() < 1e-15);
        let (eta, nu) = sc.internal_initial();
        assert!((eta - 4.0 * share).abs() < 1e-15 && (nu - 8.0 * share).abs() < 1e-15);
        assert_eq!((sc.eta0, sc.nu0), (4.0, 8.0));
        let report = auxlayer::theory::design_report(&sc);
        let p = report.per_agent.expect("per-agent constants");
        assert_eq!(p.split, split);
        let conds: Vec<String> = report
            .conditions
            .iter()
            .map(|c| format!("{}: {}", c.name, c.detail))
            .collect();
        let all = conds.join("\n");
        assert!(all.contains(auxlayer::theory::DISTRIBUTED_PROOF), "{all}");
        if split == "per-agent" {
            assert_eq!(sc.split(), Some(Split::PerAgent));
            assert!(all.contains("N Omega = 20, N mu = 30"), "{all}");
        } else {
            assert!(
                all.contains("Theorem 1 holds with Omega = 2, mu = 3"),
                "{all}"
            );
        }
        // Per-agent MIET bounds: C / M_i, with C from Omega_i.
        let (cx, cz) = auxlayer::theory::miet_coefficients(&sc).unwrap();
        let b = auxlayer::theory::miet_per_agent(&sc, &[1.0, 2.0], &[4.0, 0.0]);
        assert_eq!(b.physical, vec![Some(cx), Some(cx / 2.0)]);
        assert_eq!(b.auxiliary, vec![Some(cz / 4.0), None]);
    }
    // The default split is equal; the layer rule has no split.
    assert_eq!(scenario(&text, &[]).split(), Some(Split::Equal));
    assert_eq!(paper(&[]).split(), None);
    assert_eq!(
        paper(&[]).internal_initial(),
        (paper(&[]).eta0, paper(&[]).nu0)
    );
    // The ellipse uses N Omega and N mu with split = "per-agent".
    let e = scenario(
        &text,
        &[
            "trigger.split=\"per-agent\"",
            "trigger.c3=0.001",
            "trigger.c1=0.0001",
            "trigger.c2=0.0001",
        ],
    );
    let eq = scenario(
        &text,
        &["trigger.c3=0.001", "trigger.c1=0.0001", "trigger.c2=0.0001"],
    );
    let (ge, gq) = (
        auxlayer::theory::ellipse(&e, Some(0.0)).unwrap(),
        auxlayer::theory::ellipse(&eq, Some(0.0)).unwrap(),
    );
    assert!((ge.0 / gq.0 - 10f64.sqrt()).abs() < 1e-12, "{ge:?} {gq:?}");
}

#[test]
fn shipped_bench_scenarios_validate() {
    for name in ["ring10-distributed", "rgg-1e3", "ring-1e3"] {
        let sc = Scenario::from_path(&bench(name), &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(sc.trigger.is_per_agent(), "{name}");
    }
}

/// Validation time and memory at 10^5 agents (run with `--ignored --nocapture`; peak
/// memory with `/usr/bin/time -v`).
#[test]
#[ignore]
fn validate_rgg_1e5() {
    let t = std::time::Instant::now();
    let sc = Scenario::from_path(&bench("rgg-1e5"), &[]).expect("valid");
    println!(
        "rgg-1e5: {} agents, {} edges, validated in {:.2} s",
        sc.agents(),
        sc.graph.edges().len(),
        t.elapsed().as_secs_f64()
    );
}
