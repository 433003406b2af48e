//! The validated [`Scenario`], built once from the file: the graph, the design, the
//! attack, the dynamics and the trigger, with the run settings.

use super::checks::{
    finite, matrix, non_negative, norm_square_finite, positive, square_finite, unused, vector,
};
use super::file::{
    AttackFile, BoundedRandomAttack, ConstantAttack, DynamicsFile, LinksAttack, OffsetAttack,
    ScenarioFile, SinusoidAttack,
};
use super::layers::{initial_values, layer_graph};
use super::link_attacks;
use super::parse::parse_file;
use super::rule::build_trigger;
use super::settings::{
    build_hardware, build_output, build_solver, Hardware, Recording, SolverConfig,
};
use super::trigger::{Split, TriggerParams};
use crate::attack::{self, Attack, LinkInjection};
use crate::design::{pinned_system_matrix, DesignNorms, LayerDesign, DENSE_MAX};
use crate::dynamics::{AgentDynamics, SingleIntegrator};
use crate::error::{Error, Result};
use crate::graph::{pinned_vector, Graph, Limits};
use crate::linalg::MatrixNorm;
use crate::protocol::ProtocolSpec;
use crate::robot::{Unicycle, UnicycleFile};
use crate::trigger::RuleKind;
use nalgebra::{DMatrix, DVector};
use std::path::Path;

/// A validated scenario: everything the simulator and the theory need.
#[derive(Debug)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Horizon, seconds.
    pub t_end: f64,
    /// Physical graph.
    pub graph: Graph,
    /// Leader state `x0`.
    pub leader: f64,
    /// Inter-layer gain.
    pub beta: f64,
    /// The design.
    pub design: LayerDesign,
    /// Initial physical states.
    pub initial_x: Vec<f64>,
    /// Initial auxiliary states.
    pub initial_z: Vec<f64>,
    /// `eta(0)`.
    pub eta0: f64,
    /// `nu(0)`.
    pub nu0: f64,
    /// The attack.
    pub attack: Box<dyn Attack>,
    /// The trigger policy.
    pub trigger: RuleKind,
    /// The trigger's parameters.
    pub trigger_params: TriggerParams,
    /// Matrix norm of the thresholds.
    pub norm: MatrixNorm,
    /// The design's norms in that norm.
    pub norms: DesignNorms,
    /// Agent dynamics.
    pub dynamics: Box<dyn AgentDynamics>,
    /// The robots, when the dynamics are unicycles.
    pub robots: Option<Unicycle>,
    /// Hardware effects.
    pub hardware: Hardware,
    /// Solver settings.
    pub solver: SolverConfig,
    /// What the run records (`[output]`).
    pub output: Recording,
    /// The consensus protocol (`[protocol]`).
    pub protocol: ProtocolSpec,
    /// `[network]` as written, for the networked runtime (which validates its keys).
    pub network: Option<toml::Table>,
    /// The file it came from (after overrides).
    pub file: ScenarioFile,
}

impl Scenario {
    /// Reads, overrides and validates a scenario file.
    pub fn from_path(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::Parse {
            path: path.to_path_buf(),
            message: format!("cannot read: {e}"),
        })?;
        let file = parse_file(&text, path, overrides)?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_file(file, &stem).map_err(|e| e.in_file(path, overrides))
    }

    /// Validates parsed data; `default_name` is used when the file has no `name`.
    pub fn from_file(file: ScenarioFile, default_name: &str) -> Result<Self> {
        let name = file
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let t_end = positive("t_end", file.t_end)?;
        let p = &file.physical;
        let limits = Limits {
            max_agents: match p.max_agents {
                Some(0) => {
                    return Err(Error::invalid("physical.max_agents", 0, "a positive count"))
                }
                Some(m) => m,
                None => crate::graph::MAX_AGENTS,
            },
            max_edges: match p.max_edges {
                Some(0) => return Err(Error::invalid("physical.max_edges", 0, "a positive count")),
                Some(m) => m,
                None => crate::graph::MAX_EDGES,
            },
        };
        let initial_len = (p.initial_rule.is_none()).then_some(p.initial.len());
        let graph = layer_graph(
            &p.edges,
            p.agents,
            &p.graph,
            "physical",
            &limits,
            initial_len,
        )?;
        graph.require_connected(if p.graph.is_some() {
            "physical.graph"
        } else {
            "physical.edges"
        })?;
        let n = graph.len();
        let b_vec = pinned_vector(n, &p.pinned, "physical.pinned")?;
        let leader = square_finite("physical.leader", p.leader)?;
        let initial_x = initial_values(
            "physical.initial",
            Some(&p.initial),
            p.initial_rule.as_ref(),
            n,
        )?;
        let sparse = n > DENSE_MAX;
        let (a_dense, a_csr) = if sparse {
            (None, graph.pinned_laplacian_csr(&b_vec).scaled(-1.0))
        } else {
            let a = pinned_system_matrix(&graph.laplacian(), &DVector::from_vec(b_vec.clone()));
            let c = crate::linalg::csr(&a);
            (Some(a), c)
        };
        let b = DVector::from_vec(b_vec.clone());

        let aux = &file.auxiliary;
        let beta = square_finite("auxiliary.beta", non_negative("auxiliary.beta", aux.beta)?)?;
        let initial_z = match (&aux.initial, &aux.initial_rule) {
            (None, None) => vec![0.0; n],
            (list, rule) => initial_values(
                "auxiliary.initial",
                list.as_deref().or(Some(&[])),
                rule.as_ref(),
                n,
            )?,
        };
        let design = match aux.design.as_str() {
            "mirror" => {
                for (k, present, design) in [
                    ("edges", aux.edges.is_some(), "graph"),
                    ("graph", aux.graph.is_some(), "graph"),
                    ("weights", aux.weights.is_some(), "graph"),
                    ("H", aux.h.is_some(), "explicit"),
                    ("K", aux.k.is_some(), "explicit"),
                    ("G", aux.g.is_some(), "explicit"),
                ] {
                    unused(
                        &format!("auxiliary.{k}"),
                        present,
                        &format!("with design = \"{design}\""),
                    )?;
                }
                match &a_dense {
                    Some(a) => LayerDesign::mirror(a.clone(), b.clone())?,
                    None => LayerDesign::mirror_sparse(a_csr.clone(), b_vec.clone())?,
                }
            }
            "graph" => {
                for (k, present) in [
                    ("H", aux.h.is_some()),
                    ("K", aux.k.is_some()),
                    ("G", aux.g.is_some()),
                ] {
                    unused(
                        &format!("auxiliary.{k}"),
                        present,
                        "with design = \"explicit\"",
                    )?;
                }
                let agents = if aux.graph.is_some() { None } else { Some(n) };
                let gz = layer_graph(&aux.edges, agents, &aux.graph, "auxiliary", &limits, None)?;
                if gz.len() != n {
                    return Err(Error::invalid(
                        "auxiliary.graph",
                        gz.len(),
                        format!("{n} virtual agents, one per physical agent"),
                    ));
                }
                gz.require_connected(if aux.graph.is_some() {
                    "auxiliary.graph"
                } else {
                    "auxiliary.edges"
                })?;
                let w = aux.weights.as_ref().ok_or_else(|| {
                    Error::invalid(
                        "auxiliary.weights",
                        "(missing)",
                        format!("{n} pinning weights w_i >= 0 with design = \"graph\""),
                    )
                })?;
                let w = vector("auxiliary.weights", w, n)?;
                if w.iter().any(|&v| v < 0.0) || w.iter().all(|&v| v == 0.0) {
                    return Err(Error::invalid(
                        "auxiliary.weights",
                        if n <= 20 {
                            format!("{w:?}")
                        } else {
                            "(a list)".to_string()
                        },
                        "weights >= 0 with at least one positive",
                    ));
                }
                norm_square_finite("auxiliary.weights", &w)?;
                match &a_dense {
                    Some(a) => LayerDesign::graph(
                        a.clone(),
                        b.clone(),
                        &gz.laplacian(),
                        &DVector::from_vec(w),
                    )?,
                    None => LayerDesign::graph_sparse(
                        a_csr.clone(),
                        b_vec.clone(),
                        gz.pinned_laplacian_csr(&w).scaled(-1.0),
                    )?,
                }
            }
            "explicit" => {
                for (k, present) in [
                    ("edges", aux.edges.is_some()),
                    ("graph", aux.graph.is_some()),
                    ("weights", aux.weights.is_some()),
                ] {
                    unused(
                        &format!("auxiliary.{k}"),
                        present,
                        "with design = \"graph\"",
                    )?;
                }
                let get = |key: &str, m: &Option<Vec<Vec<f64>>>| -> Result<DMatrix<f64>> {
                    let rows = m.as_ref().ok_or_else(|| {
                        Error::invalid(
                            format!("auxiliary.{key}"),
                            "(missing)",
                            format!("a {n} x {n} matrix with design = \"explicit\""),
                        )
                    })?;
                    matrix(&format!("auxiliary.{key}"), rows, n)
                };
                let (h, k, g) = (get("H", &aux.h)?, get("K", &aux.k)?, get("G", &aux.g)?);
                let a = match &a_dense {
                    Some(a) => a.clone(),
                    None => pinned_system_matrix(&graph.laplacian(), &b),
                };
                LayerDesign::explicit(a, b.clone(), h, k, g)?
            }
            other => {
                return Err(Error::invalid(
                    "auxiliary.design",
                    format!("\"{other}\""),
                    "one of \"mirror\", \"graph\", \"explicit\"",
                ));
            }
        };
        drop(a_dense);

        let (trigger, trigger_params, norm, eta0, nu0) =
            build_trigger(&file.trigger, &design, beta, &aux.design)?;
        let norms = design.try_norms(norm)?;
        let senders = if trigger.is_per_agent() { 2 * n } else { 2 };
        let solver = build_solver(&file.solver, file.output.record_dt, t_end, n, senders)?;
        let attack = build_attack(
            &file.attack,
            &graph,
            (&design.sparse.a, &b_vec, leader),
            t_end,
            &solver,
        )?;
        attack_features(&file.attack, t_end, solver.max_breakpoints)?;
        let output = build_output(&file.output, n)?;
        let robots = match &file.dynamics {
            DynamicsFile::SingleIntegrator => None,
            DynamicsFile::Unicycle(u) => Some(build_unicycle(u, n)?),
        };
        let dynamics: Box<dyn AgentDynamics> = match &robots {
            None => Box::new(SingleIntegrator),
            Some(r) => Box::new(r.clone()),
        };
        let hardware = build_hardware(&file.hardware, t_end)?;
        let protocol = ProtocolSpec::from_file(&file.protocol)?;
        if !protocol.is_auxiliary() && !file.hardware.is_default() {
            return Err(Error::invalid(
                "hardware",
                "(given)",
                format!(
                    "no [hardware] effects with protocol.kind = \"{}\": they are modelled for the auxiliary layer only",
                    protocol.kind
                ),
            ));
        }
        Ok(Scenario {
            name,
            t_end,
            graph,
            leader,
            beta,
            design,
            initial_x,
            initial_z,
            eta0,
            nu0,
            attack,
            trigger,
            trigger_params,
            norm,
            norms,
            dynamics,
            robots,
            hardware,
            solver,
            output,
            protocol,
            network: file.network.clone(),
            file,
        })
    }

    /// Number of agents per layer.
    pub fn agents(&self) -> usize {
        self.graph.len()
    }

    /// The distributed trigger's split, when the trigger is distributed.
    pub fn split(&self) -> Option<Split> {
        match &self.trigger_params {
            TriggerParams::Dynamic { split, .. } => *split,
            _ => None,
        }
    }

    /// Initial internal variables `(eta, nu)` of one channel owner: the layer's `(eta0,
    /// nu0)` for a layer-wide rule; each agent's for the distributed rule (`eta0 / N`,
    /// `nu0 / N` with `split = "equal"`, `eta0`, `nu0` with `"per-agent"`).
    pub fn internal_initial(&self) -> (f64, f64) {
        match self.split() {
            Some(split) => {
                let f = split.share(self.agents());
                (self.eta0 * f, self.nu0 * f)
            }
            None => (self.eta0, self.nu0),
        }
    }

    /// The consensus law of both layers as the agent core sees it (sparse rows, at every
    /// size: no dense matrix is made).
    pub fn law(&self) -> auxlayer_core::ConsensusLaw {
        let d = &self.design.sparse;
        auxlayer_core::ConsensusLaw::new(
            d.a.clone(),
            d.h.clone(),
            d.k.clone(),
            d.g.clone(),
            self.design.b.iter().copied().collect(),
            self.beta,
            self.leader,
        )
    }
}

/// The attack of `f`; `(a, b, x0)` are the system matrix, the pinning and the leader
/// (the offset attack's).
fn build_attack(
    f: &AttackFile,
    graph: &Graph,
    (a, b, x0): (&auxlayer_core::Csr, &[f64], f64),
    t_end: f64,
    solver: &SolverConfig,
) -> Result<Box<dyn Attack>> {
    let n = graph.len();
    Ok(match f {
        AttackFile::None => Box::new(attack::NoAttack),
        AttackFile::Offset(OffsetAttack { target }) => Box::new(attack::Offset::new(
            a,
            b,
            x0,
            square_finite("attack.target", *target)?,
        )),
        AttackFile::Constant(ConstantAttack { d }) => {
            let d = vector("attack.d", d, n)?;
            norm_square_finite("attack.d", &d)?;
            Box::new(attack::Constant { d })
        }
        AttackFile::Sinusoid(SinusoidAttack {
            amplitude,
            frequency,
            phase,
        }) => {
            let amplitude = vector("attack.amplitude", amplitude, n)?;
            norm_square_finite("attack.amplitude", &amplitude)?;
            Box::new(attack::Sinusoid {
                amplitude,
                frequency: vector("attack.frequency", frequency, n)?,
                phase: vector("attack.phase", phase, n)?,
            })
        }
        AttackFile::Links(LinksAttack { links }) => {
            let mut out = Vec::with_capacity(links.len());
            for (k, l) in links.iter().enumerate() {
                let field = format!("attack.links[{k}]");
                for agent in [l.from, l.to] {
                    if agent == 0 || agent > n {
                        return Err(Error::AgentOutOfRange { field, agent, n });
                    }
                }
                if !graph.has_edge(l.from - 1, l.to - 1) || l.from == l.to {
                    return Err(Error::invalid(
                        field,
                        format!("{} -> {}", l.from, l.to),
                        "a link along an edge of the physical graph (an attack rides on a communication link)",
                    ));
                }
                out.push(LinkInjection {
                    from: l.from - 1,
                    to: l.to - 1,
                    bias: square_finite(&format!("{field}.bias"), l.bias)?,
                    amplitude: square_finite(&format!("{field}.amplitude"), l.amplitude)?,
                    frequency: finite(&format!("{field}.frequency"), l.frequency)?,
                    phase: finite(&format!("{field}.phase"), l.phase)?,
                });
            }
            let sizes: Vec<f64> = out
                .iter()
                .map(|l| l.bias.abs() + l.amplitude.abs())
                .collect();
            norm_square_finite("attack.links", &sizes)?;
            Box::new(attack::Links { links: out })
        }
        AttackFile::BoundedRandom(BoundedRandomAttack {
            bound,
            period,
            seed,
        }) => Box::new(attack::BoundedRandom {
            bound: square_finite("attack.bound", non_negative("attack.bound", *bound)?)?,
            period: positive("attack.period", *period)?,
            seed: *seed,
        }),
        AttackFile::Replay(f) => link_attacks::replay(f, graph, t_end, solver)?,
        AttackFile::Dos(f) => link_attacks::dos(f, graph, t_end, solver)?,
        AttackFile::Byzantine(f) => link_attacks::byzantine(f, graph)?,
        AttackFile::Ramp(f) => link_attacks::ramp(f, graph)?,
    })
}

/// Refuses an attack that asks the integrator to resolve more than `limit` switches
/// (a piecewise-constant attack: `t_end / period`) or sinusoid periods
/// (`|frequency| t_end / 2 pi`) over the horizon: such a run would not end in any
/// useful time, or would compute noise (a sine of 1e300 t).
fn attack_features(f: &AttackFile, t_end: f64, limit: f64) -> Result<()> {
    let periods = |w: f64| w.abs() * t_end / std::f64::consts::TAU;
    let (key, value, count, what) = match f {
        AttackFile::BoundedRandom(a) => (
            "attack.period".to_string(),
            a.period,
            t_end / a.period,
            "switches",
        ),
        AttackFile::Sinusoid(a) => match a
            .frequency
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.abs().total_cmp(&y.1.abs()))
        {
            Some((i, &w)) => (format!("attack.frequency[{i}]"), w, periods(w), "periods"),
            None => return Ok(()),
        },
        AttackFile::Links(a) => match a
            .links
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.frequency.abs().total_cmp(&y.1.frequency.abs()))
        {
            Some((k, l)) => (
                format!("attack.links[{k}].frequency"),
                l.frequency,
                periods(l.frequency),
                "periods",
            ),
            None => return Ok(()),
        },
        _ => return Ok(()),
    };
    if count > limit {
        return Err(Error::invalid(
            key,
            crate::number::number(value),
            format!(
                "at most solver.max_breakpoints = {} attack {what} over t_end = {} (this gives {}): a slower attack, a shorter horizon, or a larger solver.max_breakpoints",
                crate::number::number(limit),
                crate::number::number(t_end),
                crate::number::number(count)
            ),
        ));
    }
    Ok(())
}

fn build_unicycle(f: &UnicycleFile, n: usize) -> Result<Unicycle> {
    let radii = vector("dynamics.radii", &f.radii, n)?;
    for (i, &r) in radii.iter().enumerate() {
        positive(&format!("dynamics.radii[{i}] (robot {})", i + 1), r)?;
    }
    let max_speed = positive("dynamics.max_speed", f.max_speed)?;
    let max_turn_rate = positive("dynamics.max_turn_rate", f.max_turn_rate)?;
    let wheels = match (f.wheel_base, f.max_wheel_speed) {
        (None, None) => None,
        (Some(b), Some(w)) => Some((
            positive("dynamics.wheel_base", b)?,
            positive("dynamics.max_wheel_speed", w)?,
        )),
        (Some(_), None) => {
            return Err(Error::invalid(
                "dynamics.max_wheel_speed",
                "(missing)",
                "a wheel-speed limit, m/s, with wheel_base",
            ))
        }
        (None, Some(_)) => {
            return Err(Error::invalid(
                "dynamics.wheel_base",
                "(missing)",
                "the distance between the wheels, m, with max_wheel_speed",
            ))
        }
    };
    Ok(Unicycle::new(radii, max_speed, max_turn_rate, wheels))
}
