//! The paper's simulation example as data: the numbers it states (Table I, `eps`, `mu`,
//! `dt`, its `lmin(Q_x)`), the parameters it leaves out ([`PaperParams`], found by
//! `auxlayer calibrate`), and the scenario files built from them.

use crate::error::{bail, Context, Result};
use auxlayer::scenario::{self, AttackTerm, DynamicTrigger, ScenarioFile, SolverFile, TriggerFile};
use auxlayer::Scenario;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The inter-layer gains of Table I.
pub const BETAS: [f64; 3] = [1.0, 2.5, 5.0];
/// Table I, physical layer: smallest inter-event time (s) for beta = 1, 2.5, 5.
pub const TABLE1_PHYSICAL: [f64; 3] = [0.01243, 0.00449, 0.00201];
/// Table I, auxiliary layer.
pub const TABLE1_AUXILIARY: [f64; 3] = [0.00566, 0.00301, 0.00155];
/// `eps` as stated.
pub const EPS: f64 = 186.39439;
/// `mu` as stated.
pub const MU: f64 = 0.27775;
/// `lmin(Q_x)` as stated (the value computed from `A` is 0.30900).
pub const STATED_LMIN_QX: f64 = 0.48967;
/// `lmin(Q_z)` as stated.
pub const STATED_LMIN_QZ: f64 = 0.30900;
/// The paper's Euler step, seconds.
pub const DT: f64 = 1e-5;
/// `kappa` of the static trigger (the paper simulates only the dynamic one).
pub const STATIC_KAPPA: f64 = 0.5;

/// The scenario the paper's example starts from (graph, leader, attack, design).
pub const BASE_SCENARIO: &str = include_str!("../../../scenarios/paper-simulation.toml");

/// The calibrated paper scenarios shipped in `scenarios/paper/`, as (file name, text).
pub const SHIPPED: [(&str, &str); 6] = [
    (
        "beta0.toml",
        include_str!("../../../scenarios/paper/beta0.toml"),
    ),
    (
        "beta1.toml",
        include_str!("../../../scenarios/paper/beta1.toml"),
    ),
    (
        "beta2.5.toml",
        include_str!("../../../scenarios/paper/beta2.5.toml"),
    ),
    (
        "beta5.toml",
        include_str!("../../../scenarios/paper/beta5.toml"),
    ),
    (
        "calibration.json",
        include_str!("../../../scenarios/paper/calibration.json"),
    ),
    (
        "calibration-shared.json",
        include_str!("../../../scenarios/paper/calibration-shared.json"),
    ),
];

/// The paper's experiment (SPEC 9) as the robot scenarios shipped in `scenarios/`, as
/// (file name, text): without attack, under attack, and with a large beta (saturation).
pub const EXPERIMENT: [(&str, &str); 3] = [
    (
        "paper-robots-no-attack.toml",
        include_str!("../../../scenarios/paper-robots-no-attack.toml"),
    ),
    (
        "paper-robots-attack.toml",
        include_str!("../../../scenarios/paper-robots-attack.toml"),
    ),
    (
        "paper-robots-saturation.toml",
        include_str!("../../../scenarios/paper-robots-saturation.toml"),
    ),
];

/// The attacked experiment's target read modulo 2 pi: `x_ad = 0.5 + 2 pi`, 1 rad ahead of
/// `x0 = 2 pi - 0.5` (what a controller that wraps angle differences to `(-pi, pi]` sees).
pub const WRAPPED_ATTACK_TARGET: f64 = 0.5 + std::f64::consts::TAU;

/// The parameters the paper does not give, for the three gains of Table I.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperParams {
    /// `c1` for beta = 1, 2.5, 5.
    pub c1: [f64; 3],
    /// `c2` for beta = 1, 2.5, 5.
    pub c2: [f64; 3],
    /// `c3` for beta = 1, 2.5, 5.
    pub c3: [f64; 3],
    /// `Omega` (the paper gives `eps` and not `Dbar`, so `Omega <= eps` is free).
    pub omega: f64,
    /// Initial physical states.
    pub x_init: Vec<f64>,
    /// Initial auxiliary states.
    pub z_init: Vec<f64>,
    /// `eta(0)`.
    pub eta0: f64,
    /// `nu(0)`.
    pub nu0: f64,
    /// Horizon, seconds.
    pub t_end: f64,
}

/// Which integrator a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// Forward Euler with `dt = 1e-5` (the paper's).
    Euler,
    /// Dormand-Prince 5(4) with exact event location.
    Adaptive,
}

impl Integrator {
    /// Name as written in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Integrator::Euler => "euler",
            Integrator::Adaptive => "adaptive",
        }
    }
}

/// Parses the base scenario text.
pub fn base_file() -> Result<ScenarioFile> {
    scenario::parse_file(
        BASE_SCENARIO,
        Path::new("scenarios/paper-simulation.toml"),
        &[],
    )
    .context("the built-in paper scenario does not parse")
}

/// The solver section for an integrator (`dt` and tolerances left at their defaults:
/// `dt = 1e-5`, `rtol = 1e-10`, `atol = 1e-12`).
pub fn solver(method: Integrator) -> SolverFile {
    SolverFile {
        method: method.name().into(),
        ..SolverFile::default()
    }
}

/// Sets the integrator of a scenario file, dropping the other method's keys.
pub fn with_integrator(mut f: ScenarioFile, method: Integrator) -> ScenarioFile {
    let keep = f.solver.clone();
    f.solver = SolverFile {
        record_dt: keep.record_dt,
        max_events: keep.max_events,
        min_interval: keep.min_interval,
        divergence_limit: keep.divergence_limit,
        ..solver(method)
    };
    f
}

/// The dynamic-trigger scenario of Table I's column `k` (beta = `BETAS[k]`).
pub fn dynamic_file(
    base: &ScenarioFile,
    p: &PaperParams,
    k: usize,
    method: Integrator,
) -> ScenarioFile {
    let mut f = base.clone();
    let beta = BETAS[k];
    f.name = Some(format!("paper-beta{beta}"));
    f.t_end = p.t_end;
    f.physical.initial = p.x_init.clone();
    f.auxiliary.beta = beta;
    f.auxiliary.initial = Some(p.z_init.clone());
    f.trigger = TriggerFile::Dynamic(DynamicTrigger {
        c1: p.c1[k],
        c2: p.c2[k],
        c3: p.c3[k],
        sigma1: 1.0,
        sigma2: 1.0,
        omega: Some(p.omega),
        mu: Some(MU),
        eps: Some(EPS),
        attack_bound: None,
        attack_term: AttackTerm::Physical,
        eta0: p.eta0,
        nu0: p.nu0,
        norm: Default::default(),
    });
    f.solver = solver(method);
    f
}

/// The example without the auxiliary layer (beta = 0): continuous coupling, since with
/// beta = 0 no inter-layer link carries anything.
pub fn no_aux_file(base: &ScenarioFile, p: &PaperParams, method: Integrator) -> ScenarioFile {
    let mut f = dynamic_file(base, p, 0, method);
    f.name = Some("paper-beta0".into());
    f.auxiliary.beta = 0.0;
    f.trigger = TriggerFile::Continuous;
    f
}

/// Reads the parameters back from the four shipped scenario files (as parsed files).
pub fn params_from_files(files: &[ScenarioFile; 4]) -> Result<PaperParams> {
    let mut p = PaperParams {
        c1: [0.0; 3],
        c2: [0.0; 3],
        c3: [0.0; 3],
        omega: 0.0,
        x_init: files[1].physical.initial.clone(),
        z_init: files[1]
            .auxiliary
            .initial
            .clone()
            .unwrap_or_else(|| vec![0.0; files[1].physical.initial.len()]),
        eta0: 0.0,
        nu0: 0.0,
        t_end: files[1].t_end,
    };
    for (k, f) in files[1..].iter().enumerate() {
        match &f.trigger {
            TriggerFile::Dynamic(d) => {
                p.c1[k] = d.c1;
                p.c2[k] = d.c2;
                p.c3[k] = d.c3;
                p.omega = d.omega.unwrap_or(0.0);
                p.eta0 = d.eta0;
                p.nu0 = d.nu0;
            }
            _ => bail!(
                "the paper scenario for beta = {} must use the dynamic trigger",
                BETAS[k]
            ),
        }
        if (f.auxiliary.beta - BETAS[k]).abs() > 1e-12 {
            bail!(
                "the paper scenario file {} has beta = {}, expected {}",
                k + 1,
                f.auxiliary.beta,
                BETAS[k]
            );
        }
    }
    Ok(p)
}

/// Writes a scenario file as TOML with a comment header.
pub fn scenario_text(f: &ScenarioFile, header: &str) -> Result<String> {
    let body = toml::to_string(f).context("serializing a scenario")?;
    let mut s = String::new();
    for line in header.lines() {
        s.push_str("# ");
        s.push_str(line);
        s.push('\n');
    }
    s.push_str(&body);
    Ok(s)
}

/// Validates a scenario file (with a name for messages).
pub fn validate(f: &ScenarioFile) -> Result<Scenario> {
    let name = f.name.clone().unwrap_or_else(|| "scenario".into());
    Scenario::from_file(f.clone(), &name).with_context(|| format!("scenario {name}"))
}
