//! The fixed-size Euler loop (`solver.kernel = "auto"`, N <= 8, layer-wide dynamic rule,
//! affine right-hand side) and the one-pass Euler step of per-agent rules compute
//! exactly what the general step computes (`solver.kernel = "general"`): the same
//! events, trajectory and maxima, bit for bit.
use auxlayer::{simulate, Scenario};

fn paper(overrides: &[&str]) -> Scenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/paper-simulation.toml");
    let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scenario::from_path(&path, &ov).unwrap()
}

#[test]
fn fixed_size_euler_loop_equals_the_general_step() {
    for beta in ["1.0", "2.5"] {
        let base = ["solver.method=\"euler\"", "solver.dt=1e-4", "t_end=3.0"];
        let beta = format!("auxiliary.beta={beta}");
        let mut fast_o = base.to_vec();
        fast_o.push(&beta);
        let mut general_o = fast_o.clone();
        general_o.push("solver.kernel=\"general\"");
        let fast = simulate(&paper(&fast_o));
        let general = simulate(&paper(&general_o));
        assert!(!fast.events.is_empty());
        assert_eq!(fast.events, general.events, "{beta}");
        assert_eq!(fast.y_final, general.y_final, "{beta}");
        assert_eq!(fast.trajectory.t, general.trajectory.t);
        assert_eq!(fast.trajectory.y, general.trajectory.y);
        assert_eq!(fast.observed.max_dx, general.observed.max_dx);
        assert_eq!(fast.observed.max_dz, general.observed.max_dz);
        assert_eq!(fast.observed.min_internal, general.observed.min_internal);
        assert_eq!(fast.stats.steps, general.stats.steps);
    }
}

/// The divergence guard of the fixed-size loop (which sums `||y||^2` only when a bound
/// on `||y||` nears the limit) stops at the step where the general step's guard stops,
/// with the same state, for limits crossed early and late.
#[test]
fn fixed_size_euler_loop_diverges_where_the_general_step_does() {
    // With d = 1e6 the state moves about 100 a step: limits between two steps' norms,
    // some just under the step's norm (within 1%), test the bound's margin.
    let fast_crossings = [905.0, 947.0, 985.0, 993.0, 998.5, 1003.0, 1097.0];
    let cases = fast_crossings
        .iter()
        .map(|l| ("1e6".to_string(), format!("{l:?}")))
        .chain([("50.0", "12.0"), ("3.0", "9.0")].map(|(d, l)| (d.to_string(), l.to_string())));
    for (d, limit) in cases {
        let base = [
            "solver.method=\"euler\"".to_string(),
            "solver.dt=1e-4".to_string(),
            "t_end=20.0".to_string(),
            format!("attack={{kind=\"constant\", d=[{d}, 0.0, 0.0, 0.0, 0.0]}}"),
            format!("solver.divergence_limit={limit}"),
        ];
        let base: Vec<&str> = base.iter().map(String::as_str).collect();
        let mut general_o = base.clone();
        general_o.push("solver.kernel=\"general\"");
        let fast = simulate(&paper(&base));
        let general = simulate(&paper(&general_o));
        assert_eq!(fast.termination, general.termination, "d = {d}");
        assert!(
            matches!(
                fast.termination,
                auxlayer::sim::Termination::Diverged { .. }
            ),
            "d = {d}: {:?}",
            fast.termination
        );
        assert_eq!(fast.y_final, general.y_final, "d = {d}");
        assert_eq!(fast.stats.steps, general.stats.steps, "d = {d}");
        assert_eq!(fast.events, general.events, "d = {d}");
    }
}

/// The per-agent Euler step as the products and one pass over the agents (internal
/// rates, update, conditions) gives the general step's events, states and maxima bit for
/// bit: a random geometric graph of 1000 agents (whole blocks of the pass's 8 lanes) and
/// of 1003 (a remainder of 3), with and without recorded rows at events, and with a
/// transport delay (held inputs change at deliveries between steps).
#[test]
fn one_pass_agent_step_equals_the_general_step() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/bench/rgg-1e3.toml");
    for (agents, record_events, delay) in [
        ("1000", "false", "0.0"),
        ("1003", "true", "0.0"),
        ("1000", "false", "0.0025"),
    ] {
        let ov = |general: bool| -> Scenario {
            let mut o = vec![
                "t_end=1.5".to_string(),
                format!("physical.graph.agents={agents}"),
                format!("output.record_events={record_events}"),
                format!("hardware.delay={delay}"),
            ];
            if general {
                o.push("solver.kernel=\"general\"".into());
            }
            Scenario::from_path(&path, &o).unwrap()
        };
        let (fast_sc, general_sc) = (ov(false), ov(true));
        // The one-pass step applies to this scenario (else this compares the general
        // step with itself).
        let sim = auxlayer::sim::Simulator::new(&fast_sc);
        assert!(sim.per_agent() && sim.system().products_then_agents(sim.held()));
        let fast = simulate(&fast_sc);
        let general = simulate(&general_sc);
        assert!(fast.events.len() > 1000, "{}", fast.events.len());
        assert_eq!(fast.events, general.events, "N = {agents}");
        assert_eq!(fast.y_final, general.y_final, "N = {agents}");
        assert_eq!(fast.trajectory.t, general.trajectory.t);
        assert_eq!(fast.trajectory.y, general.trajectory.y);
        assert_eq!(fast.observed.max_dx, general.observed.max_dx);
        assert_eq!(fast.observed.max_dz, general.observed.max_dz);
        assert_eq!(fast.observed.min_internal, general.observed.min_internal);
        assert_eq!(fast.senders.count, general.senders.count);
        assert_eq!(fast.senders.min_interval, general.senders.min_interval);
        assert_eq!(fast.stats.steps, general.stats.steps);
    }
}

/// Progress times and events as an observer sees them.
#[derive(Default)]
struct Seen {
    progress: Vec<f64>,
    events: Vec<f64>,
}

impl auxlayer::sim::Observer for Seen {
    fn progress(&mut self, t: f64) {
        self.progress.push(t);
    }
    fn event(&mut self, e: &auxlayer::sim::Event) {
        self.events.push(e.t);
    }
}

/// The fixed-size loop runs most steps in an inner loop between the steps at which a row
/// is recorded, progress is reported or a guard can act: it stops at `max_steps` and
/// records where the general step does, and reports progress on its own grid of steps,
/// whatever falls on which step.
#[test]
fn fixed_size_euler_loop_records_reports_and_stops_where_the_general_step_does() {
    let cases = [
        ("30000", "0.01"),
        ("1", "0.01"),
        ("1023", "0.01"),
        ("1024", "0.0037"),
        ("1025", "1e-4"),
        ("2049", "2e-4"),
        ("29999", "0.05"),
    ];
    for (max_steps, record_dt) in cases {
        let base = [
            "solver.method=\"euler\"".to_string(),
            "solver.dt=1e-4".to_string(),
            "t_end=3.0".to_string(),
            format!("solver.max_steps={max_steps}"),
            format!("solver.record_dt={record_dt}"),
        ];
        let base: Vec<&str> = base.iter().map(String::as_str).collect();
        let mut general_o = base.clone();
        general_o.push("solver.kernel=\"general\"");
        let (mut seen_fast, mut seen_general) = (Seen::default(), Seen::default());
        let fast = auxlayer::simulate_with(&paper(&base), &mut seen_fast);
        let general = auxlayer::simulate_with(&paper(&general_o), &mut seen_general);
        let case = format!("max_steps = {max_steps}, record_dt = {record_dt}");
        assert_eq!(fast.termination, general.termination, "{case}");
        assert_eq!(fast.stats.steps, general.stats.steps, "{case}");
        assert_eq!(fast.t_final, general.t_final, "{case}");
        assert_eq!(fast.y_final, general.y_final, "{case}");
        assert_eq!(fast.events, general.events, "{case}");
        assert_eq!(fast.trajectory.t, general.trajectory.t, "{case}");
        assert_eq!(fast.trajectory.y, general.trajectory.y, "{case}");
        assert_eq!(seen_fast.events, seen_general.events, "{case}");
        // The fixed-size loop reports progress every (steps / 200) = 150 steps.
        assert_eq!(seen_fast.progress.len(), fast.stats.steps / 150, "{case}");
        for (k, t) in seen_fast.progress.iter().enumerate() {
            assert!(
                (t - (k + 1) as f64 * 150.0 * 1e-4).abs() < 1e-9,
                "{case}: {t}"
            );
        }
    }
}
