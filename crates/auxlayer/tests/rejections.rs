//! Every rejected input names the field, the offending value and what was expected.
//! Scenarios are built from TOML text through `parse_file` (with overrides) and
//! `Scenario::from_file`.

mod common;

use auxlayer::scenario::parse_file;
use auxlayer::sim::Method;
use auxlayer::Scenario;
use common::*;
use std::path::Path;

/// The rejection message of the paper scenario with `overrides`.
fn reject(overrides: &[&str]) -> String {
    rejection(&paper_text(), overrides)
}

/// Asserts that `msg` contains every one of `parts`.
#[track_caller]
fn has(msg: &str, parts: &[&str]) {
    for p in parts {
        assert!(msg.contains(p), "message lacks {p:?}:\n{msg}");
    }
}

// ---- graphs -------------------------------------------------------------------------

#[test]
fn self_loop() {
    let m = reject(&["physical.edges=[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4], [4, 4]]"]);
    assert_eq!(
        m,
        "`physical.edges`: edge [4, 4] is a self-loop; an agent is not its own neighbour"
    );
}

#[test]
fn duplicate_edge_in_either_direction() {
    let m = reject(&["physical.edges=[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4], [3, 1]]"]);
    has(
        &m,
        &[
            "`physical.edges`",
            "edge [3, 1] is listed twice",
            "[1, 3] are the same edge",
        ],
    );
    let m = reject(&["physical.edges=[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4], [1, 2]]"]);
    has(&m, &["`physical.edges`", "edge [1, 2] is listed twice"]);
}

#[test]
fn out_of_range_agent() {
    // An edge naming an agent beyond `agents`.
    let m = reject(&["physical.agents=4"]);
    assert_eq!(
        m,
        "`physical.edges`: agent 5 is out of range: agents are numbered 1..=4"
    );
    // Agents are numbered from 1.
    let m = reject(&["physical.edges=[[0, 1], [1, 2], [2, 3], [3, 4], [4, 5]]"]);
    has(
        &m,
        &["`physical.edges`", "agent 0 is out of range", "1..=5"],
    );
    // A pinned agent that does not exist.
    let m = reject(&["physical.pinned=[1, 9]"]);
    assert_eq!(
        m,
        "`physical.pinned`: agent 9 is out of range: agents are numbered 1..=5"
    );
}

#[test]
fn disconnected_graph() {
    let m = reject(&["physical.edges=[[1, 2], [1, 3], [2, 3], [4, 5]]"]);
    assert_eq!(
        m,
        "`physical.edges`: the graph is disconnected: agents [4, 5] cannot be reached from agent 1; consensus needs a connected graph"
    );
    // An isolated agent declared through `agents`.
    let m = reject(&[
        "physical.agents=6",
        "physical.initial=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]",
    ]);
    has(&m, &["`physical.edges`", "disconnected: agents [6]"]);
    // Generated graphs name the generator key.
    let m = reject(&[
        "physical.edges={}",
        "physical={graph={kind=\"erdos-renyi\", agents=5, p=0.01, seed=1}, pinned=[1], leader=1.0, initial=[0.0, 0.0, 0.0, 0.0, 0.0]}",
    ]);
    has(&m, &["`physical.graph`", "disconnected"]);
}

#[test]
fn empty_pinned_set() {
    let m = reject(&["physical.pinned=[]"]);
    assert_eq!(
        m,
        "`physical.pinned` is empty: at least one agent must hear the leader (b_i = 1)"
    );
}

#[test]
fn pinned_agent_listed_twice() {
    let m = reject(&["physical.pinned=[1, 1]"]);
    has(
        &m,
        &["`physical.pinned`", "= 1", "each pinned agent listed once"],
    );
}

#[test]
fn edges_and_generator_together() {
    // Both given by overrides: the second does not replace what the first set.
    let m = reject(&[
        "physical.graph={kind=\"ring\", agents=5}",
        "physical.edges=[[1, 2], [2, 3], [3, 4], [4, 5]]",
    ]);
    has(
        &m,
        &["`physical.graph`", "either `edges` or `graph`, not both"],
    );
}

#[test]
fn an_override_of_one_graph_form_replaces_the_file_s_other() {
    let load = |ov: &[&str]| scenario(&paper_text(), ov);
    // The paper's file gives `edges`; a ring generator replaces them.
    let sc = load(&["physical.graph={kind=\"ring\", agents=5}"]);
    assert_eq!(sc.graph.edges().len(), 5);
    let sc = load(&["physical.edges=[[1, 2], [2, 3], [3, 4], [4, 5]]"]);
    assert_eq!(sc.graph.edges().len(), 4);
    // And back: edges given by an override replace a generator an override gave.
    let sc = load(&[
        "physical.graph={kind=\"ring\", agents=5}",
        "physical={pinned=[1], leader=7.33861, initial=[1.0, 2.0, 3.0, 4.0, 5.0], edges=[[1, 2], [2, 3], [3, 4], [4, 5]]}",
    ]);
    assert_eq!(sc.graph.edges().len(), 4);
}

#[test]
fn no_graph_at_all() {
    let m = reject(&["physical={pinned=[1], leader=1.0, initial=[0.0]}"]);
    has(&m, &["`physical.edges`", "(missing)", "an edge list"]);
}

// ---- design -------------------------------------------------------------------------

fn explicit(h: &str, k: &str, g: &str) -> String {
    format!(
        "t_end = 1.0\n{PAPER_PHYSICAL}\n[auxiliary]\nbeta = 1.0\ndesign = \"explicit\"\nH = {h}\nK = {k}\nG = {g}\n[trigger]\nkind = \"continuous\"\n"
    )
}

#[test]
fn explicit_mirror_design_is_accepted() {
    let sc = scenario(&explicit(PAPER_A_ROWS, PAPER_A_ROWS, PAPER_A_ROWS), &[]);
    assert_eq!(sc.design.lemma1_residual, 0.0);
}

#[test]
fn non_hurwitz_explicit_h() {
    let id = "[[1.0, 0.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 0.0, 1.0]]";
    let m = rejection(&explicit(id, PAPER_A_ROWS, PAPER_A_ROWS), &[]);
    has(
        &m,
        &["H is not Hurwitz", "real part 1 >= 0", "eigenvalues: 1, "],
    );
}

/// TOML rows of `scale * A` for the paper's `A`.
fn scaled_a(scale: f64) -> String {
    let sc = scenario(&explicit(PAPER_A_ROWS, PAPER_A_ROWS, PAPER_A_ROWS), &[]);
    let a = &sc.design.a * scale;
    let rows: Vec<String> = (0..a.nrows())
        .map(|i| {
            format!(
                "[{}]",
                (0..a.ncols())
                    .map(|j| format!("{:?}", a[(i, j)]))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
        .collect();
    format!("[{}]", rows.join(", "))
}

#[test]
fn non_hurwitz_explicit_k() {
    let m = rejection(&explicit(PAPER_A_ROWS, &scaled_a(-1.0), PAPER_A_ROWS), &[]);
    has(&m, &["K is not Hurwitz", ">= 0"]);
}

#[test]
fn lemma1_violating_explicit_design() {
    // G = 2A: ||K^T P_x - P_z G||_F = ||A||_F = sqrt(41) = 6.403124.
    let m = rejection(&explicit(PAPER_A_ROWS, PAPER_A_ROWS, &scaled_a(2.0)), &[]);
    has(
        &m,
        &[
            "Lemma 1 fails",
            "||K^T P_x - P_z G||_F = 6.40312 ",
            "exceeds the tolerance",
            "choose G = P_z^-1 K^T P_x",
        ],
    );
}

#[test]
fn non_positive_zhang_lyapunov_matrix() {
    // H = [[-1, -3], [0, -1]] is Hurwitz but H^-1 1 = [2, -1], H^-T 1 = [-1, 2]: ratios -0.5, -2.
    let text = r#"t_end = 1.0
[physical]
edges = [[1, 2]]
pinned = [1]
leader = 1.0
initial = [0.0, 0.0]
[auxiliary]
beta = 1.0
design = "explicit"
H = [[-1.0, -3.0], [0.0, -1.0]]
K = [[-2.0, 1.0], [1.0, -1.0]]
G = [[-2.0, 1.0], [1.0, -1.0]]
[trigger]
kind = "continuous"
"#;
    let m = rejection(text, &[]);
    has(
        &m,
        &[
            "P from H is not positive",
            "chi_1 / zeta_1 = -1 / 2 = -0.5;",
            "needs every ratio positive",
        ],
    );
}

#[test]
fn explicit_matrix_of_wrong_shape() {
    let m = rejection(
        &explicit("[[-1.0, 0.0], [0.0, -1.0]]", PAPER_A_ROWS, PAPER_A_ROWS),
        &[],
    );
    has(
        &m,
        &[
            "`auxiliary.H`",
            "2 rows of lengths [2, 2]",
            "a 5 x 5 matrix",
        ],
    );
}

#[test]
fn explicit_matrix_missing() {
    let m = rejection(
        &explicit(PAPER_A_ROWS, PAPER_A_ROWS, PAPER_A_ROWS).replace("K = ", "# K = "),
        &[],
    );
    has(
        &m,
        &[
            "`auxiliary.K`",
            "(missing)",
            "a 5 x 5 matrix with design = \"explicit\"",
        ],
    );
}

#[test]
fn unknown_design_name() {
    let m = reject(&["auxiliary.design=\"mirrored\""]);
    assert_eq!(
        m,
        "`auxiliary.design` = \"mirrored\": expected one of \"mirror\", \"graph\", \"explicit\""
    );
}

#[test]
fn graph_design_without_weights_or_with_zero_weights() {
    let m = reject(&[
        "auxiliary.design=\"graph\"",
        "auxiliary.edges=[[1, 2], [2, 3], [3, 4], [4, 5]]",
    ]);
    has(
        &m,
        &[
            "`auxiliary.weights`",
            "(missing)",
            "5 pinning weights w_i >= 0",
        ],
    );
    let m = reject(&[
        "auxiliary.design=\"graph\"",
        "auxiliary.edges=[[1, 2], [2, 3], [3, 4], [4, 5]]",
        "auxiliary.weights=[0.0, 0.0, 0.0, 0.0, 0.0]",
    ]);
    has(
        &m,
        &[
            "`auxiliary.weights`",
            "[0.0, 0.0, 0.0, 0.0, 0.0]",
            "at least one positive",
        ],
    );
    let m = reject(&[
        "auxiliary.design=\"graph\"",
        "auxiliary.edges=[[1, 2], [2, 3], [3, 4], [4, 5]]",
        "auxiliary.weights=[1.0, -0.5, 0.0, 0.0, 0.0]",
    ]);
    has(&m, &["`auxiliary.weights`", "-0.5", "weights >= 0"]);
}

#[test]
fn graph_design_disconnected_virtual_graph() {
    let m = reject(&[
        "auxiliary.design=\"graph\"",
        "auxiliary.edges=[[1, 2], [3, 4], [4, 5]]",
        "auxiliary.weights=[1.0, 0.0, 0.0, 0.0, 0.0]",
    ]);
    has(&m, &["`auxiliary.edges`", "disconnected: agents [3, 4, 5]"]);
}

#[test]
fn auxiliary_graph_generator_is_accepted() {
    // `auxiliary.graph` is documented as the alternative to `auxiliary.edges` for design = "graph".
    let text = paper_text();
    let f = parse_file(
        &text,
        Path::new("test.toml"),
        &ov(&[
            "auxiliary.design=\"graph\"",
            "auxiliary.graph={kind=\"ring\", agents=5}",
            "auxiliary.weights=[1.0, 0.0, 0.0, 0.0, 0.0]",
        ]),
    )
    .unwrap();
    match Scenario::from_file(f, "t") {
        Ok(sc) => assert_eq!(sc.design.h[(0, 0)], -3.0),
        Err(e) => panic!("a ring generator for the virtual agents was rejected: {e}"),
    }
}

#[test]
fn auxiliary_graph_generator_of_wrong_size() {
    let m = reject(&[
        "auxiliary.design=\"graph\"",
        "auxiliary.graph={kind=\"ring\", agents=4}",
        "auxiliary.weights=[1.0, 0.0, 0.0, 0.0, 0.0]",
    ]);
    has(
        &m,
        &[
            "`auxiliary.graph`",
            "4",
            "5 virtual agents, one per physical agent",
        ],
    );
}

#[test]
fn keys_of_another_design_name_the_design_that_uses_them() {
    // With design = "mirror", H/K/G belong to "explicit" only, edges/weights to "graph" only.
    let m = reject(&["auxiliary.H=[[1.0]]"]);
    has(
        &m,
        &["`auxiliary.H`", "only used with design = \"explicit\""],
    );
    let m = reject(&["auxiliary.weights=[1.0, 0.0, 0.0, 0.0, 0.0]"]);
    has(
        &m,
        &["`auxiliary.weights`", "only used with design = \"graph\""],
    );
    let m = reject(&[
        "auxiliary.design=\"graph\"",
        "auxiliary.edges=[[1, 2], [2, 3], [3, 4], [4, 5]]",
        "auxiliary.weights=[1.0, 0.0, 0.0, 0.0, 0.0]",
        "auxiliary.K=[[1.0]]",
    ]);
    has(
        &m,
        &["`auxiliary.K`", "only used with design = \"explicit\""],
    );
    let m = rejection(
        &explicit(PAPER_A_ROWS, PAPER_A_ROWS, PAPER_A_ROWS),
        &["auxiliary.weights=[1.0]"],
    );
    has(
        &m,
        &["`auxiliary.weights`", "only used with design = \"graph\""],
    );
}

// ---- vectors and numbers ------------------------------------------------------------

#[test]
fn wrong_length_initial_vectors() {
    // Too few values while an edge names agent 5 (and `agents` is not given): the edge
    // is named.
    let m = reject(&["physical.initial=[1.0, 2.0, 3.0, 4.0]"]);
    assert_eq!(
        m,
        "`physical.edges`: edge [1, 5] names agent 5, but there are 4 agents (`physical.initial` has 4 values); fix the edge, or give 5 initial values or `physical.agents`"
    );
    // Too few values with `agents` given: the values are at fault.
    let m = reject(&["physical.agents=5", "physical.initial=[1.0, 2.0, 3.0, 4.0]"]);
    assert_eq!(
        m,
        "`physical.initial` = [1.0, 2.0, 3.0, 4.0]: expected 5 values, one per agent (got 4)"
    );
    let m = reject(&["physical.initial=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]"]);
    assert_eq!(
        m,
        "`physical.initial` = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]: expected 5 values, one per agent (got 6)"
    );
    let m = reject(&["auxiliary.initial=[0.0, 0.0, 0.0, 0.0, 0.0, 0.0]"]);
    assert_eq!(m, "`auxiliary.initial` = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]: expected 5 values, one per agent (got 6)");
}

#[test]
fn non_finite_values() {
    let m = reject(&["physical.initial=[1.0, 2.0, nan, 4.0, 5.0]"]);
    assert_eq!(
        m,
        "`physical.initial[2] (agent 3)` = NaN: expected a finite number"
    );
    let m = reject(&["t_end=nan"]);
    assert_eq!(m, "`t_end` = NaN: expected a finite positive number");
    let m = reject(&["attack.target=inf"]);
    assert_eq!(m, "`attack.target` = inf: expected a finite number");
    let m = reject(&["physical.leader=-inf"]);
    has(&m, &["`physical.leader`", "-inf", "a finite number"]);
}

#[test]
fn out_of_range_numbers() {
    let m = reject(&["t_end=0.0"]);
    assert_eq!(m, "`t_end` = 0: expected a positive number");
    let m = reject(&["auxiliary.beta=-1.0"]);
    assert_eq!(m, "`auxiliary.beta` = -1: expected a number >= 0");
    let m = reject(&["trigger.c1=0.0"]);
    assert_eq!(m, "`trigger.c1` = 0: expected a positive number");
    let m = reject(&["trigger.sigma2=-1.0"]);
    assert_eq!(m, "`trigger.sigma2` = -1: expected a positive number");
    let m = reject(&["trigger.eta0=-1.0"]);
    assert_eq!(m, "`trigger.eta0` = -1: expected a number >= 0");
    let m = reject(&["trigger.mu=0.0"]);
    assert_eq!(m, "`trigger.mu` = 0: expected a positive number");
    let m = reject(&["trigger={kind=\"periodic\", h=-0.1}"]);
    assert_eq!(m, "`trigger.h` = -0.1: expected a positive number");
}

// ---- parsing and overrides ----------------------------------------------------------

#[test]
fn unknown_key() {
    let m = reject(&["trigger.c4=1"]);
    has(
        &m,
        &[
            "test.toml: ",
            "`trigger.c4`",
            "unknown field `c4`",
            "expected one of `c1`, `c2`, `c3`",
        ],
    );
    let text = paper_text().replace("[trigger]\n", "[trigger]\nc4 = 1\n");
    let m = rejection(&text, &[]);
    has(&m, &["`trigger.c4`", "unknown field `c4`"]);
    let m = reject(&["unknown=1"]);
    has(
        &m,
        &[
            "`unknown`",
            "unknown field `unknown`",
            "expected one of `name`, `t_end`",
        ],
    );
    let m = reject(&["solver.tolerance=1e-6"]);
    has(
        &m,
        &["`solver.tolerance`", "unknown field `tolerance`", "`rtol`"],
    );
    assert!(!m.contains("misspelling"), "{m}");
    // A near miss of a known key: the value written and the key it may have meant.
    let m = reject(&["solver.rtoll=1e-6"]);
    has(
        &m,
        &[
            "`solver.rtoll` = 0.000001: unknown field `rtoll`",
            "; a misspelling of `rtol`?",
        ],
    );
    // Short keys: no hint between keys two edits apart that share no character (`c1`
    // of the dynamic trigger left in a periodic one is no misspelling of `h`), and none
    // at two edits below five characters.
    let m = reject(&["trigger.kind=\"periodic\""]);
    has(&m, &["missing field `h`"]);
    assert!(!m.contains("misspelling"), "{m}");
    let m = reject(&["solver.rtxx=1e-6"]);
    has(&m, &["`solver.rtxx` = 0.000001: unknown field `rtxx`"]);
    assert!(!m.contains("misspelling"), "{m}");
    let m = reject(&["solver.atoll=1e-6"]);
    has(&m, &["; a misspelling of `atol`?"]);
    // A key of another attack kind.
    let m = reject(&["attack.bias=1.0"]);
    has(
        &m,
        &["`attack.bias`", "unknown field `bias`", "expected `target`"],
    );
}

#[test]
fn unknown_trigger_kind() {
    let m = reject(&["trigger.kind=\"sporadic\""]);
    has(
        &m,
        &[
            "`trigger.kind`",
            "\"sporadic\"",
            "expected one of \"continuous\", \"periodic\", \"static\", \"dynamic\"",
        ],
    );
}

#[test]
fn unknown_attack_kind_and_enum_values() {
    let m = reject(&["attack.kind=\"teleport\""]);
    has(
        &m,
        &[
            "`attack.kind`",
            "\"teleport\"",
            "\"offset\"",
            "\"bounded-random\"",
        ],
    );
    let m = reject(&["trigger.norm=\"max\""]);
    has(
        &m,
        &["`trigger.norm`", "`max`", "`frobenius` or `spectral`"],
    );
    let m = reject(&["solver.method=\"rk4\""]);
    assert_eq!(
        m,
        "`solver.method` = \"rk4\": expected \"adaptive\" or \"euler\""
    );
}

#[test]
fn missing_and_mistyped_keys() {
    let m = reject(&["trigger={kind=\"periodic\"}"]);
    has(&m, &["`trigger`", "missing field `h`"]);
    let m = reject(&["t_end=\"long\""]);
    has(&m, &["`t_end`", "string \"long\"", "expected a number"]);
    assert!(!m.contains("f64"), "a Rust type in {m}");
    let m = reject(&["auxiliary.beta=\"abc\""]);
    has(&m, &["`auxiliary.beta`", "expected a number"]);
    let m = reject(&["output.events=2"]);
    has(&m, &["`output.events`", "expected true or false"]);
    let m = reject(&["physical.max_agents=-3"]);
    assert!(
        !m.contains("usize") && !m.contains("u64"),
        "a Rust type in {m}"
    );
}

#[test]
fn invalid_toml() {
    let m = rejection("t_end = = 1", &[]);
    has(&m, &["test.toml: ", "not valid TOML"]);
}

#[test]
fn bad_override_syntax() {
    let m = reject(&["auxiliary.beta"]);
    assert_eq!(
        m,
        "test.toml: override `auxiliary.beta`: expected KEY=VALUE, e.g. auxiliary.beta=2.5"
    );
    let m = reject(&["auxiliary..beta=1"]);
    has(
        &m,
        &[
            "override `auxiliary..beta=1`",
            "the key `auxiliary..beta` has an empty part",
        ],
    );
    let m = reject(&["t_end.x=1"]);
    has(&m, &["override `t_end.x=1`", "not a table"]);
    // No value: said so, with an example, not as a TOML error of nothing.
    for given in ["auxiliary.beta=", "auxiliary.beta=  "] {
        let m = reject(&[given]);
        has(
            &m,
            &[
                "the value is missing after `auxiliary.beta=`",
                "e.g. auxiliary.beta=2.5",
            ],
        );
        assert!(!m.contains("TOML ("), "{m}");
    }
}

#[test]
fn overrides_take_toml_values() {
    let sc = paper(&[
        "auxiliary.beta=2.5",
        "physical.initial=[0.0, 0.0, 0.0, 0.0, 1.0]",
        "name=\"other\"",
    ]);
    assert_eq!(sc.beta, 2.5);
    assert_eq!(sc.initial_x, vec![0.0, 0.0, 0.0, 0.0, 1.0]);
    assert_eq!(sc.name, "other");
}

#[test]
fn unreadable_file() {
    let m = Scenario::from_path(Path::new("/nonexistent/scenario.toml"), &[])
        .unwrap_err()
        .to_string();
    has(&m, &["/nonexistent/scenario.toml: cannot read"]);
}

// ---- triggers -----------------------------------------------------------------------

const STATIC: &str =
    "trigger={kind=\"static\", c1=0.04, c2=0.04, c3=0.1, kappa=0.5, eps=1.0, attack_bound=0.0}";

#[test]
fn kappa_outside_open_unit_interval() {
    for k in ["0.0", "1.0", "1.5", "-0.2"] {
        let t = STATIC.replace("kappa=0.5", &format!("kappa={k}"));
        let m = reject(&[&t]);
        let shown: f64 = k.parse().unwrap();
        assert_eq!(
            m,
            format!("`trigger.kappa` = {shown}: expected a number in (0, 1)")
        );
    }
}

#[test]
fn eps_too_small_for_attack_bound_dynamic() {
    // ||P_x||_F^2 = 5 (P_x = I), Dbar = 10, c3 = 0.1: eps must exceed 5000.
    let text = paper_text().replace("omega = 1.0\n", "eps = 1.0\nattack_bound = 10.0\n");
    let m = rejection(&text, &[]);
    has(
        &m,
        &[
            "`trigger.eps` = 1:",
            "eps > ||P_x||^2 Dbar^2 / c3 = 5000 (with attack_bound = 10,",
            "c3 = 0.1",
            "omega = eps - ||P_x||^2 Dbar^2 / c3 > 0",
        ],
    );
    // The swapped variant: mu carries the attack term.
    let text = paper_text().replace(
        "mu = 0.27775\n",
        "eps = 1.0\nattack_bound = 10.0\nattack_term = \"auxiliary\"\n",
    );
    let m = rejection(&text, &[]);
    has(
        &m,
        &[
            "`trigger.eps` = 1:",
            "eps > ||P_x||^2 Dbar^2 / c3 = 5000 (",
            "mu = eps - ||P_x||^2 Dbar^2 / c3 > 0",
        ],
    );
}

#[test]
fn eps_too_small_for_attack_bound_static() {
    // The static trigger needs eps > ||P_x||^2 Dbar^2 / c3 as well (MODEL.md §5); with
    // Dbar = 1 the bound is 50, so eps = 1 leaves a negative threshold constant.
    let t = STATIC.replace("attack_bound=0.0", "attack_bound=1.0");
    let m = reject(&[&t]);
    has(
        &m,
        &["`trigger.eps` = 1", "eps > ||P_x||^2 Dbar^2 / c3 = 50 ("],
    );
}

#[test]
fn stated_constant_exceeding_eps() {
    let text = paper_text().replace("omega = 1.0\n", "omega = 5.0\neps = 1.0\n");
    let m = rejection(&text, &[]);
    assert_eq!(m, "`trigger.omega` = 5: expected a value <= eps = 1, since omega = eps - ||P_x||^2 Dbar^2 / c3");
}

#[test]
fn constant_carrying_the_attack_term_missing() {
    let text = paper_text().replace("omega = 1.0\n", "");
    let m = rejection(&text, &[]);
    has(
        &m,
        &[
            "`trigger.omega`",
            "(missing)",
            "either `omega` or both `eps` and `attack_bound`",
        ],
    );
    let text = paper_text().replace("omega = 1.0\n", "attack_bound = 1.0\n");
    let m = rejection(&text, &[]);
    has(
        &m,
        &[
            "`trigger.omega`",
            "both `eps` and `attack_bound` in place of `omega`",
        ],
    );
}

// ---- solver -------------------------------------------------------------------------

#[test]
fn solver_dt_beside_adaptive_is_kept_for_method_switching() {
    // A file may keep rtol/atol and dt together, so that solver.method=euler switches methods.
    let sc = paper(&["solver.dt=1e-4"]);
    assert!(
        matches!(sc.solver.method, Method::Adaptive { rtol, atol } if rtol == 1e-10 && atol == 1e-12)
    );
    let sc = paper(&["solver.dt=1e-4", "solver.method=\"euler\""]);
    assert_eq!(sc.solver.method, Method::Euler { dt: 1e-4 });
}

#[test]
fn solver_limits() {
    let m = reject(&["solver.rtol=1e-16"]);
    has(&m, &["`solver.rtol`", "rtol >= 1e-14"]);
    let m = reject(&["solver.atol=0.0"]);
    assert_eq!(m, "`solver.atol` = 0: expected a positive number");
    let m = reject(&["solver.max_events=0"]);
    assert_eq!(m, "`solver.max_events` = 0: expected a positive count");
    let m = reject(&["solver={method=\"euler\", dt=30.0}"]);
    assert_eq!(
        m,
        "`solver.dt` = 30: expected a step no longer than t_end = 20"
    );
    let m = reject(&["solver={method=\"euler\", dt=0.0}"]);
    assert_eq!(m, "`solver.dt` = 0: expected a positive number");
    let m = reject(&["solver.record_dt=1e-9"]);
    has(
        &m,
        &["`solver.record_dt`", "at most 1e7 recorded rows over t_end"],
    );
    let m = reject(&["solver.min_interval=-1.0"]);
    assert_eq!(m, "`solver.min_interval` = -1: expected a number >= 0");
    let m = reject(&["solver.divergence_limit=0.0"]);
    assert_eq!(
        m,
        "`solver.divergence_limit` = 0: expected a positive number"
    );
}

// ---- attacks ------------------------------------------------------------------------

#[test]
fn link_attack_on_a_non_edge() {
    // 1 - 4 is not an edge of the paper's graph.
    let m = reject(&[
        "attack={kind=\"links\", links=[{from=1, to=2, bias=1.0}, {from=1, to=4, bias=1.0}]}",
    ]);
    assert_eq!(
        m,
        "`attack.links[1]` = 1 -> 4: expected a link along an edge of the physical graph (an attack rides on a communication link)"
    );
    let m = reject(&["attack={kind=\"links\", links=[{from=2, to=2, bias=1.0}]}"]);
    has(
        &m,
        &[
            "`attack.links[0]` = 2 -> 2",
            "an edge of the physical graph",
        ],
    );
    let m = reject(&["attack={kind=\"links\", links=[{from=1, to=9, bias=1.0}]}"]);
    assert_eq!(
        m,
        "`attack.links[0]`: agent 9 is out of range: agents are numbered 1..=5"
    );
}

#[test]
fn attack_vectors_of_wrong_length() {
    let m = reject(&["attack={kind=\"constant\", d=[1.0]}"]);
    assert_eq!(
        m,
        "`attack.d` = [1.0]: expected 5 values, one per agent (got 1)"
    );
    let m = reject(&["attack={kind=\"sinusoid\", amplitude=[1.0, 1.0, 1.0, 1.0, 1.0], frequency=[1.0], phase=[0.0, 0.0, 0.0, 0.0, 0.0]}"]);
    assert_eq!(
        m,
        "`attack.frequency` = [1.0]: expected 5 values, one per agent (got 1)"
    );
}

#[test]
fn bounded_random_parameters() {
    let m = reject(&["attack={kind=\"bounded-random\", bound=1.0, period=0.0}"]);
    assert_eq!(m, "`attack.period` = 0: expected a positive number");
    let m = reject(&["attack={kind=\"bounded-random\", bound=-1.0, period=0.5}"]);
    assert_eq!(m, "`attack.bound` = -1: expected a number >= 0");
}

/// A TOML syntax error says where (line, column) and shows the line;
/// a file with CR-only line endings still gets a reason and a position.
#[test]
fn toml_syntax_errors_name_line_column_and_text() {
    let dir = std::env::temp_dir().join(format!("auxlayer-syntax-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\nt_end = 1.0\n[physical\nedges = [[1,2]]\n",
    )
    .unwrap();
    let msg = auxlayer::Scenario::from_path(&bad, &[])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("line 3, column 10"), "{msg}");
    assert!(msg.contains("3 | [physical"), "{msg}");
    let cr = dir.join("cr.toml");
    std::fs::write(&cr, "name = \"x\"\rt_end = [1.0\r").unwrap();
    let msg = auxlayer::Scenario::from_path(&cr, &[])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("line 3, column 1") && msg.contains("expected"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An override that changes a section's kind says so, and which keys
/// of the old kind the section still holds.
#[test]
fn kind_changed_by_an_override_is_named_in_the_error() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/paper-simulation.toml");
    let msg = auxlayer::Scenario::from_path(&path, &["trigger.kind=\"static\"".to_string()])
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("changed trigger.kind from \"dynamic\" to \"static\"")
            && msg.contains("mu, omega, sigma1, sigma2"),
        "{msg}"
    );
}

/// An override to an unknown kind gets the list of kinds, not the note that suggests
/// giving the section whole with the misspelled kind in it.
#[test]
fn an_unknown_kind_from_an_override_is_not_echoed_back_as_advice() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/paper-simulation.toml");
    let msg = auxlayer::Scenario::from_path(&path, &["trigger.kind=\"separat\"".to_string()])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("unknown kind \"separat\""), "{msg}");
    assert!(msg.contains("\"distributed\""), "{msg}");
    assert!(!msg.contains("kind=\"separat\""), "{msg}");
}

/// A value that parses but does not validate names the file it is in, as a parse error
/// does.
#[test]
fn a_validation_error_names_the_file() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/paper-simulation.toml");
    let e = auxlayer::Scenario::from_path(&path, &["t_end=-1".to_string()]).unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("{}: ", path.display())), "{msg}");
    assert!(msg.contains("`t_end` = -1"), "{msg}");
    assert!(
        matches!(e.without_file(), auxlayer::Error::Invalid { field, .. } if field == "t_end"),
        "{e:?}"
    );
}

// ---- attacks the integrator cannot resolve ------------------------------------------

/// A piecewise-constant attack that switches every 1e-9 s (2e10 switches over 20 s) or
/// every 1e-300 s, and a sinusoid of 1e300 rad/s, never ended: refused at start, naming
/// the key, the count and the limit key.
#[test]
fn attacks_with_more_features_than_the_integrator_can_resolve() {
    for period in ["1e-9", "1e-300"] {
        let m = reject(&[&format!(
            "attack={{kind=\"bounded-random\", bound=1.0, period={period}, seed=1}}"
        )]);
        has(
            &m,
            &[
                "`attack.period`",
                "solver.max_breakpoints = 10⁶",
                "switches over t_end = 20",
            ],
        );
    }
    let m = reject(&[
        "attack={kind=\"sinusoid\", amplitude=[1.0, 1.0, 1.0, 1.0, 1.0], frequency=[1.0, 1e300, 1.0, 1.0, 1.0], phase=[0.0, 0.0, 0.0, 0.0, 0.0]}",
    ]);
    has(
        &m,
        &[
            "`attack.frequency[1]` = 10³⁰⁰",
            "periods",
            "max_breakpoints",
        ],
    );
    // Below the limit it runs; the limit is a key.
    let ok = ["attack={kind=\"bounded-random\", bound=1.0, period=1e-4, seed=1}"];
    paper(&ok);
    let m = reject(&[ok[0], "solver.max_breakpoints=1e5"]);
    has(&m, &["`attack.period`", "solver.max_breakpoints = 10⁵"]);
    let m = reject(&["solver.max_breakpoints=0"]);
    has(&m, &["`solver.max_breakpoints`"]);
}

#[test]
fn record_dt_in_two_places_gives_both_values() {
    let m = reject(&["output.record_dt=0.02", "solver.record_dt=0.01"]);
    has(
        &m,
        &[
            "`output.record_dt` = 0.02 and solver.record_dt = 0.01",
            "record_dt in one place",
        ],
    );
}

/// An infinite or NaN gain is refused as not finite, not as out of range.
#[test]
fn an_infinite_gain_is_refused_as_not_finite() {
    for v in ["inf", "nan"] {
        let e = reject(&[&format!("auxiliary.beta={v}")]);
        assert!(e.contains("expected a finite number >= 0"), "{v}: {e}");
    }
    let e = reject(&["auxiliary.beta=-1"]);
    assert!(e.contains("expected a number >= 0"), "{e}");
}
