//! The fixed-size Euler loop (`solver.kernel = "auto"`, N <= 8, layer-wide dynamic rule,
//! affine right-hand side) computes exactly what the general step computes
//! (`solver.kernel = "general"`): the same events, trajectory and maxima, bit for bit.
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
