//! `[physical]` and `[auxiliary]`: the two layers' sections as written (the key `initial`
//! takes a list, a number or a generator), the graph each gives and its initial states.

use super::checks::{finite, unused, vector};
use super::defaults;
use super::tagged::FIELD_MARK;
use crate::error::{Error, Result};
use crate::graph::{Generator, Graph, Limits};
use serde::{Deserialize, Serialize};

/// `[physical]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PhysicalRaw", into = "PhysicalRaw")]
pub struct PhysicalFile {
    /// Undirected edges, agents numbered from 1 (or use `graph`).
    pub edges: Option<Vec<[usize; 2]>>,
    /// Number of agents with `edges` (default: the largest agent named).
    pub agents: Option<usize>,
    /// A generated graph in place of `edges`.
    pub graph: Option<Generator>,
    /// Agents that hear the leader (numbered from 1).
    pub pinned: Vec<usize>,
    /// Leader state `x0`.
    pub leader: f64,
    /// Initial physical states as a list, one per agent (empty when `initial_rule` is
    /// given: the file wrote a scalar or a generator).
    pub initial: Vec<f64>,
    /// `initial` written as one number for every agent or as a seeded generator.
    pub initial_rule: Option<InitialRule>,
    /// Most agents a scenario may have (default [`crate::graph::MAX_AGENTS`]).
    pub max_agents: Option<usize>,
    /// Most edges a generated graph may have (default [`crate::graph::MAX_EDGES`]).
    pub max_edges: Option<usize>,
}

/// `[physical]` as written (the key `initial` takes a list, a number or a generator).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PhysicalRaw {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    edges: Option<Vec<[usize; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    agents: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    graph: Option<Generator>,
    pinned: Vec<usize>,
    leader: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    initial: Option<toml::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_agents: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_edges: Option<usize>,
}

/// `initial` written as something other than a list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum InitialRule {
    /// The same value for every agent.
    Scalar(f64),
    /// `x_i = low + (high - low) u_i`, `u_i` the `i`-th draw of SplitMix64(seed) (agent order).
    Uniform {
        /// Lower end.
        low: f64,
        /// Upper end.
        high: f64,
        /// Seed.
        seed: u64,
    },
}

pub(super) const INITIAL_FORMS: &str = "a list with one value per agent, one number for every agent, or { kind = \"uniform\", low, high, seed }";

/// Reads `initial` as written: a list (returned as values), a number or a generator.
/// An error inside a layer section, with the key it is about: displayed as the parser
/// reads it back (the path between two [`FIELD_MARK`]s, then the message), so that the
/// scenario's error names the whole key.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    /// The key inside the section, e.g. `initial.low`.
    pub path: String,
    /// What is wrong with it.
    pub message: String,
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{FIELD_MARK}{}{FIELD_MARK}{}", self.path, self.message)
    }
}

fn read_initial(
    v: toml::Value,
) -> std::result::Result<(Vec<f64>, Option<InitialRule>), FieldError> {
    let num = |v: &toml::Value| match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    };
    let err = |path: &str, message: String| FieldError {
        path: path.to_string(),
        message,
    };
    match v {
        toml::Value::Array(a) => {
            let mut out = Vec::with_capacity(a.len());
            for (i, x) in a.iter().enumerate() {
                out.push(num(x).ok_or_else(|| {
                    err(
                        &format!("initial[{i}]"),
                        format!("invalid type: {} `{x}`, expected a number", x.type_str()),
                    )
                })?);
            }
            Ok((out, None))
        }
        toml::Value::Float(_) | toml::Value::Integer(_) => Ok((
            Vec::new(),
            Some(InitialRule::Scalar(num(&v).expect("a number"))),
        )),
        toml::Value::Table(mut t) => {
            match t.remove("kind") {
                Some(toml::Value::String(k)) if k == "uniform" => {}
                Some(other) => {
                    return Err(err(
                        "initial.kind",
                        format!("unknown kind {other}: expected \"uniform\""),
                    ))
                }
                None => {
                    return Err(err(
                        "initial",
                        format!("a table needs kind = \"uniform\": expected {INITIAL_FORMS}"),
                    ))
                }
            }
            let mut missing = Vec::new();
            let mut get = |key: &str| match t.remove(key) {
                Some(x) => num(&x).ok_or_else(|| {
                    err(
                        &format!("initial.{key}"),
                        format!("invalid type: {} `{x}`, expected a number", x.type_str()),
                    )
                }),
                None => {
                    missing.push(key.to_string());
                    Ok(0.0)
                }
            };
            let low = get("low")?;
            let high = get("high")?;
            let seed = match t.remove("seed") {
                None => defaults::SEED,
                Some(toml::Value::Integer(i)) if i >= 0 => i as u64,
                Some(x) => {
                    return Err(err(
                        "initial.seed",
                        format!("`{x}`: expected a non-negative integer"),
                    ))
                }
            };
            if !missing.is_empty() {
                let list: Vec<String> = missing.iter().map(|k| format!("`{k}`")).collect();
                return Err(err(
                    "initial",
                    format!(
                        "missing {} {} of the uniform generator (the range of the initial states)",
                        if missing.len() == 1 {
                            "field"
                        } else {
                            "fields"
                        },
                        list.join(", ")
                    ),
                ));
            }
            if let Some(k) = t.keys().next() {
                return Err(err(
                    &format!("initial.{k}"),
                    "unknown field: the uniform generator takes `low`, `high` and `seed`"
                        .to_string(),
                ));
            }
            Ok((Vec::new(), Some(InitialRule::Uniform { low, high, seed })))
        }
        other => Err(err(
            "initial",
            format!(
                "invalid type: {} `{other}`, expected {INITIAL_FORMS}",
                other.type_str()
            ),
        )),
    }
}

fn write_initial(list: Vec<f64>, rule: Option<InitialRule>) -> toml::Value {
    match rule {
        None => toml::Value::Array(list.into_iter().map(toml::Value::Float).collect()),
        Some(InitialRule::Scalar(v)) => toml::Value::Float(v),
        Some(InitialRule::Uniform { low, high, seed }) => {
            let mut t = toml::Table::new();
            t.insert("kind".into(), toml::Value::String("uniform".into()));
            t.insert("low".into(), toml::Value::Float(low));
            t.insert("high".into(), toml::Value::Float(high));
            t.insert(
                "seed".into(),
                toml::Value::Integer(seed.min(i64::MAX as u64) as i64),
            );
            toml::Value::Table(t)
        }
    }
}

impl TryFrom<PhysicalRaw> for PhysicalFile {
    type Error = FieldError;
    fn try_from(r: PhysicalRaw) -> std::result::Result<Self, FieldError> {
        let (initial, initial_rule) = match r.initial {
            Some(v) => read_initial(v)?,
            None => (Vec::new(), None),
        };
        Ok(PhysicalFile {
            edges: r.edges,
            agents: r.agents,
            graph: r.graph,
            pinned: r.pinned,
            leader: r.leader,
            initial,
            initial_rule,
            max_agents: r.max_agents,
            max_edges: r.max_edges,
        })
    }
}

impl From<PhysicalFile> for PhysicalRaw {
    fn from(f: PhysicalFile) -> Self {
        let initial = (!f.initial.is_empty() || f.initial_rule.is_some())
            .then(|| write_initial(f.initial, f.initial_rule));
        PhysicalRaw {
            edges: f.edges,
            agents: f.agents,
            graph: f.graph,
            pinned: f.pinned,
            leader: f.leader,
            initial,
            max_agents: f.max_agents,
            max_edges: f.max_edges,
        }
    }
}

/// `[auxiliary]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "AuxiliaryRaw", into = "AuxiliaryRaw")]
pub struct AuxiliaryFile {
    /// Inter-layer gain `beta >= 0` (0: no auxiliary layer).
    pub beta: f64,
    /// `"mirror"`, `"graph"` or `"explicit"`.
    pub design: String,
    /// Initial auxiliary states as a list (default: zeros; `None` also when
    /// `initial_rule` is given).
    pub initial: Option<Vec<f64>>,
    /// `initial` written as one number for every agent or as a seeded generator.
    pub initial_rule: Option<InitialRule>,
    /// `design = "graph"`: the virtual agents' edges (or `graph`).
    pub edges: Option<Vec<[usize; 2]>>,
    /// `design = "graph"`: a generated graph in place of `edges`.
    pub graph: Option<Generator>,
    /// `design = "graph"`: pinning weights `w_i >= 0`, at least one positive.
    pub weights: Option<Vec<f64>>,
    /// `design = "explicit"`: `H`, rows.
    pub h: Option<Vec<Vec<f64>>>,
    /// `design = "explicit"`: `K`, rows.
    pub k: Option<Vec<Vec<f64>>>,
    /// `design = "explicit"`: `G`, rows.
    pub g: Option<Vec<Vec<f64>>>,
}

/// `[auxiliary]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct AuxiliaryRaw {
    beta: f64,
    design: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    initial: Option<toml::Value>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    edges: Option<Vec<[usize; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    graph: Option<Generator>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    weights: Option<Vec<f64>>,
    #[serde(default, rename = "H", skip_serializing_if = "Option::is_none")]
    h: Option<Vec<Vec<f64>>>,
    #[serde(default, rename = "K", skip_serializing_if = "Option::is_none")]
    k: Option<Vec<Vec<f64>>>,
    #[serde(default, rename = "G", skip_serializing_if = "Option::is_none")]
    g: Option<Vec<Vec<f64>>>,
}

impl TryFrom<AuxiliaryRaw> for AuxiliaryFile {
    type Error = FieldError;
    fn try_from(r: AuxiliaryRaw) -> std::result::Result<Self, FieldError> {
        let (initial, initial_rule) = match r.initial {
            Some(v) => {
                let (list, rule) = read_initial(v)?;
                (rule.is_none().then_some(list), rule)
            }
            None => (None, None),
        };
        Ok(AuxiliaryFile {
            beta: r.beta,
            design: r.design,
            initial,
            initial_rule,
            edges: r.edges,
            graph: r.graph,
            weights: r.weights,
            h: r.h,
            k: r.k,
            g: r.g,
        })
    }
}

impl From<AuxiliaryFile> for AuxiliaryRaw {
    fn from(f: AuxiliaryFile) -> Self {
        let initial = match (f.initial, f.initial_rule) {
            (None, None) => None,
            (list, rule) => Some(write_initial(list.unwrap_or_default(), rule)),
        };
        AuxiliaryRaw {
            beta: f.beta,
            design: f.design,
            initial,
            edges: f.edges,
            graph: f.graph,
            weights: f.weights,
            h: f.h,
            k: f.k,
            g: f.g,
        }
    }
}

/// The physical layer's agents as the file gives them, checked against the size limit
/// before anything of that size is allocated, and against the number of initial values.
pub(super) fn layer_graph(
    edges: &Option<Vec<[usize; 2]>>,
    agents: Option<usize>,
    graph: &Option<Generator>,
    section: &str,
    limits: &Limits,
    initial_len: Option<usize>,
) -> Result<Graph> {
    match (edges, graph) {
        (Some(_), Some(_)) => Err(Error::invalid(
            format!("{section}.graph"),
            format!("a generator, with `{section}.edges` given too"),
            "either `edges` or `graph`, not both",
        )),
        (None, None) => Err(Error::invalid(
            format!("{section}.edges"),
            "(missing)",
            "an edge list like [[1, 2], [2, 3]] or a generator like graph = { kind = \"ring\", agents = 8 }",
        )),
        (Some(e), None) => {
            let field = format!("{section}.edges");
            if let Some(n) = agents {
                limits.check_agents(&format!("{section}.agents"), n)?;
            }
            // The largest agent named, and the first edge that names it.
            let widest = e.iter().max_by_key(|[a, b]| (*a).max(*b)).copied();
            if let Some([a, b]) = widest {
                let named = a.max(b);
                // (With `agents` given and smaller, the edge is out of range instead.)
                let within_agents = match agents {
                    Some(n) => named <= n,
                    None => true,
                };
                if named > limits.max_agents && within_agents {
                    return Err(Error::invalid(
                        &field,
                        format!("[{a}, {b}]"),
                        format!(
                            "agents numbered at most {}, the limit `physical.max_agents` (edge [{a}, {b}] names agent {named}; raise the limit to allow more agents)",
                            limits.max_agents
                        ),
                    ));
                }
                if let (None, Some(m)) = (agents, initial_len) {
                    if named > m && m > 0 {
                        return Err(Error::EdgeBeyondAgents {
                            field,
                            a,
                            b,
                            agent: named,
                            n: m,
                            initial: format!("{section}.initial"),
                            agents_key: format!("{section}.agents"),
                        });
                    }
                }
            }
            let n = agents.unwrap_or_else(|| e.iter().flatten().copied().max().unwrap_or(0));
            Graph::from_edges(n, e, &field)
        }
        (None, Some(g)) => {
            unused(&format!("{section}.agents"), agents.is_some(), "with `edges`")?;
            Graph::generate_within(g, &format!("{section}.graph"), limits)
        }
    }
}

/// The initial states of one layer: a list (`list`), one number for every agent, or the
/// uniform generator. `missing` describes what to say when there is none.
pub(super) fn initial_values(
    field: &str,
    list: Option<&[f64]>,
    rule: Option<&InitialRule>,
    n: usize,
) -> Result<Vec<f64>> {
    match (rule, list) {
        (Some(InitialRule::Scalar(v)), _) => Ok(vec![finite(field, *v)?; n]),
        (Some(InitialRule::Uniform { low, high, seed }), _) => {
            let low = finite(&format!("{field}.low"), *low)?;
            let high = finite(&format!("{field}.high"), *high)?;
            if !(low <= high) || !(high - low).is_finite() {
                return Err(Error::invalid(
                    format!("{field}.high"),
                    high,
                    format!("a number >= low = {low} (with a finite high - low)"),
                ));
            }
            let mut rng = crate::rng::SplitMix64::new(*seed);
            Ok((0..n)
                .map(|_| low + (high - low) * rng.next_f64())
                .collect())
        }
        (None, Some(v)) if !v.is_empty() => vector(field, v, n),
        (None, _) => Err(Error::invalid(
            field,
            "(missing)",
            format!("{n} values, one per agent: {INITIAL_FORMS}"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(s: &str) -> std::result::Result<(Vec<f64>, Option<InitialRule>), String> {
        let mut t: toml::Table = toml::from_str(&format!("v = {s}")).unwrap();
        read_initial(t.remove("v").unwrap()).map_err(|e| e.to_string())
    }

    #[test]
    fn initial_forms() {
        assert_eq!(read("[1, 2.5]").unwrap(), (vec![1.0, 2.5], None));
        assert_eq!(read("3").unwrap(), (vec![], Some(InitialRule::Scalar(3.0))));
        assert_eq!(
            read("{ kind = \"uniform\", low = -1, high = 1 }").unwrap(),
            (
                vec![],
                Some(InitialRule::Uniform {
                    low: -1.0,
                    high: 1.0,
                    seed: 0
                })
            )
        );
    }

    #[test]
    fn initial_errors_name_the_key_inside() {
        let e = read("[1, \"a\"]").unwrap_err();
        assert!(
            e.starts_with(&format!("{FIELD_MARK}initial[1]{FIELD_MARK}")),
            "{e}"
        );
        let e = read("{ kind = \"uniform\", low = 0 }").unwrap_err();
        assert!(e.contains("missing field `high`"), "{e}");
        let e = read("{ kind = \"uniform\", low = 0, high = 1, step = 2 }").unwrap_err();
        assert!(
            e.starts_with(&format!("{FIELD_MARK}initial.step{FIELD_MARK}")),
            "{e}"
        );
        let e = read("{ kind = \"normal\" }").unwrap_err();
        assert!(e.contains("expected \"uniform\""), "{e}");
    }

    #[test]
    fn written_initial_reads_back() {
        for rule in [
            InitialRule::Scalar(-0.5),
            InitialRule::Uniform {
                low: 1.0,
                high: 2.0,
                seed: 7,
            },
        ] {
            let v = write_initial(vec![], Some(rule.clone()));
            assert_eq!(read_initial(v).unwrap(), (vec![], Some(rule)));
        }
        let v = write_initial(vec![1.0, 2.0], None);
        assert_eq!(read_initial(v).unwrap(), (vec![1.0, 2.0], None));
    }

    #[test]
    fn initial_values_of_each_form() {
        let scalar = InitialRule::Scalar(2.0);
        assert_eq!(
            initial_values("i", None, Some(&scalar), 3).unwrap(),
            vec![2.0; 3]
        );
        let uniform = InitialRule::Uniform {
            low: 1.0,
            high: 3.0,
            seed: 42,
        };
        let v = initial_values("i", None, Some(&uniform), 50).unwrap();
        assert!(v.iter().all(|&x| (1.0..3.0).contains(&x)), "{v:?}");
        let backwards = InitialRule::Uniform {
            low: 3.0,
            high: 1.0,
            seed: 0,
        };
        assert!(initial_values("i", None, Some(&backwards), 2).is_err());
        assert!(initial_values("i", Some(&[]), None, 2).is_err());
        assert!(initial_values("i", Some(&[1.0]), None, 2).is_err());
    }

    #[test]
    fn edges_and_graph_are_exclusive() {
        let limits = Limits {
            max_agents: 10,
            max_edges: 100,
        };
        let edges = Some(vec![[1, 2], [2, 3]]);
        let g = layer_graph(&edges, None, &None, "physical", &limits, Some(3)).unwrap();
        assert_eq!(g.len(), 3);
        assert!(layer_graph(&None, None, &None, "physical", &limits, None).is_err());
        // An edge naming agent 3 with two initial values.
        match layer_graph(&edges, None, &None, "physical", &limits, Some(2)) {
            Err(Error::EdgeBeyondAgents { agent: 3, n: 2, .. }) => {}
            other => panic!("expected EdgeBeyondAgents, got {other:?}"),
        }
        // Agent 11 is beyond max_agents = 10.
        let wide = Some(vec![[1, 11]]);
        assert!(layer_graph(&wide, None, &None, "physical", &limits, None).is_err());
    }
}
