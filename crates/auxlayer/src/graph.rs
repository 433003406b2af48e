//! Undirected follower graphs: edge lists, generators, validation and Laplacians.
//!
//! Agents are numbered from 1 in scenario files (as in the paper) and from 0 inside the
//! library. Every constructor validates; a [`Graph`] is always simple (no self-loops,
//! no duplicate edges) and its edges name existing agents. Connectivity is checked by
//! [`Graph::require_connected`], which the scenario validation calls.

use crate::error::{Error, Result};
use crate::rng::SplitMix64;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// A simple undirected graph on `n` agents (0-based inside the library).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Graph {
    n: usize,
    edges: Vec<(usize, usize)>,
}

/// A graph generator, as written in a scenario (`graph = { kind = "ring", agents = 8 }`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Generator {
    /// Every pair of agents is linked.
    Complete {
        /// Number of agents.
        agents: usize,
    },
    /// 1 - 2 - ... - n.
    Path {
        /// Number of agents.
        agents: usize,
    },
    /// 1 - 2 - ... - n - 1 (needs at least 3 agents).
    Ring {
        /// Number of agents.
        agents: usize,
    },
    /// Agent 1 linked to every other agent.
    Star {
        /// Number of agents.
        agents: usize,
    },
    /// A `rows x cols` lattice, agents numbered row by row.
    Grid {
        /// Rows of the lattice.
        rows: usize,
        /// Columns of the lattice.
        cols: usize,
    },
    /// Erdős–Rényi G(n, p), seeded. Up to [`ER_PAIRS_MAX_AGENTS`] agents every pair is
    /// drawn in order (`(1, 2), (1, 3), ..., (2, 3), ...`), one draw each; above, the
    /// pairs are visited by geometric skipping (Batagelj and Brandes, 2005), O(N + edges):
    /// the same distribution, but not the same edge set as the pairwise draws would give
    /// for that seed.
    ErdosRenyi {
        /// Number of agents.
        agents: usize,
        /// Probability of each edge, in (0, 1].
        p: f64,
        /// Seed of the generator.
        seed: u64,
    },
    /// Random geometric graph: agents uniform in the unit square (agent `i` at the `2i`-th
    /// and `2i+1`-th draws of the seeded generator), linked when `dx^2 + dy^2 < radius^2`.
    /// Pairs are found through a grid of cells no smaller than `radius`, O(N + edges);
    /// the edge set is the one a comparison of all pairs gives.
    RandomGeometric {
        /// Number of agents.
        agents: usize,
        /// Connection radius, in (0, sqrt 2].
        radius: f64,
        /// Seed of the generator.
        seed: u64,
        /// How the agents are numbered (the same geometric graph either way).
        #[serde(default, skip_serializing_if = "Numbering::is_draw")]
        numbering: Numbering,
    },
}

/// How a random geometric graph numbers its agents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Numbering {
    /// Agent `i` is the `i`-th point drawn (neighbours have unrelated numbers).
    #[default]
    Draw,
    /// Agents numbered cell by cell of the pair-finding grid (cells row by row, points
    /// in a cell in draw order), so that neighbours have nearby numbers and the state
    /// entries an agent reads lie close in memory: the same graph, relabelled.
    Cells,
}

impl Numbering {
    fn is_draw(&self) -> bool {
        *self == Numbering::Draw
    }
}

/// Default of `physical.max_agents`: the most agents a scenario may have unless it raises
/// the limit (memory grows as O(N + edges)).
pub const MAX_AGENTS: usize = 2_000_000;
/// Default of `physical.max_edges`: the most edges a generated graph may have.
pub const MAX_EDGES: usize = 20_000_000;
/// Erdős–Rényi graphs up to this many agents draw every pair (see [`Generator::ErdosRenyi`]).
pub const ER_PAIRS_MAX_AGENTS: usize = 10_000;

/// Size limits, checked before anything of that size is allocated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most agents.
    pub max_agents: usize,
    /// Most edges of a generated graph.
    pub max_edges: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_agents: MAX_AGENTS,
            max_edges: MAX_EDGES,
        }
    }
}

impl Limits {
    /// Fails unless `n` agents are within the limit; `field` names the key that gave `n`.
    pub fn check_agents(&self, field: &str, n: usize) -> Result<()> {
        if n > self.max_agents {
            Err(Error::invalid(
                field,
                n,
                format!(
                    "at most {} agents, the limit `physical.max_agents` (raise it to allow more; memory grows as O(N + edges))",
                    self.max_agents
                ),
            ))
        } else {
            Ok(())
        }
    }

    fn check_edges(&self, field: &str, what: &str, value: impl ToString, edges: f64) -> Result<()> {
        if edges > self.max_edges as f64 {
            Err(Error::invalid(
                field,
                value,
                format!(
                    "a graph of at most {} edges, the limit `physical.max_edges` (this {what} would have about {edges:.3e}; raise the limit to allow it)",
                    self.max_edges
                ),
            ))
        } else {
            Ok(())
        }
    }
}

impl Graph {
    /// Builds a graph from 1-based edges, rejecting self-loops, duplicates and
    /// out-of-range agents. `field` names the scenario key in error messages.
    pub fn from_edges(n: usize, edges: &[[usize; 2]], field: &str) -> Result<Self> {
        if n == 0 {
            return Err(Error::invalid(field, "[]", "at least one agent"));
        }
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::with_capacity(edges.len());
        for &[a, b] in edges {
            for agent in [a, b] {
                if agent == 0 || agent > n {
                    return Err(Error::AgentOutOfRange {
                        field: field.to_string(),
                        agent,
                        n,
                    });
                }
            }
            if a == b {
                return Err(Error::SelfLoop {
                    field: field.to_string(),
                    agent: a,
                });
            }
            let key = (a.min(b) - 1, a.max(b) - 1);
            if !seen.insert(key) {
                return Err(Error::DuplicateEdge {
                    field: field.to_string(),
                    a,
                    b,
                });
            }
            out.push(key);
        }
        Ok(Graph { n, edges: out })
    }

    /// Builds a graph from a generator with the default [`Limits`].
    pub fn generate(spec: &Generator, field: &str) -> Result<Self> {
        Self::generate_within(spec, field, &Limits::default())
    }

    /// Builds a graph from a generator. `field` names the scenario key in error messages;
    /// the sizes are checked against `limits` before anything is allocated.
    pub fn generate_within(spec: &Generator, field: &str, limits: &Limits) -> Result<Self> {
        let need = |agents: usize, min: usize| -> Result<()> {
            if agents < min {
                Err(Error::invalid(
                    format!("{field}.agents"),
                    agents,
                    format!("at least {min} agents"),
                ))
            } else {
                limits.check_agents(&format!("{field}.agents"), agents)
            }
        };
        let pairs = |n: usize| n as f64 * (n as f64 - 1.0) / 2.0;
        let mut edges = Vec::new();
        let n = match *spec {
            Generator::Complete { agents } => {
                need(agents, 1)?;
                limits.check_edges(
                    &format!("{field}.agents"),
                    "complete graph",
                    agents,
                    pairs(agents),
                )?;
                edges.reserve(pairs(agents) as usize);
                for i in 0..agents {
                    for j in i + 1..agents {
                        edges.push((i, j));
                    }
                }
                agents
            }
            Generator::Path { agents } => {
                need(agents, 1)?;
                edges.extend((1..agents).map(|i| (i - 1, i)));
                agents
            }
            Generator::Ring { agents } => {
                need(agents, 3)?;
                edges.extend((1..agents).map(|i| (i - 1, i)));
                edges.push((0, agents - 1));
                agents
            }
            Generator::Star { agents } => {
                need(agents, 1)?;
                edges.extend((1..agents).map(|i| (0, i)));
                agents
            }
            Generator::Grid { rows, cols } => {
                if rows == 0 || cols == 0 {
                    return Err(Error::invalid(
                        format!("{field}.rows/cols"),
                        format!("{rows} x {cols}"),
                        "at least 1 x 1",
                    ));
                }
                let n = rows.saturating_mul(cols);
                limits.check_agents(&format!("{field}.rows/cols ({rows} x {cols})"), n)?;
                for r in 0..rows {
                    for c in 0..cols {
                        let i = r * cols + c;
                        if c + 1 < cols {
                            edges.push((i, i + 1));
                        }
                        if r + 1 < rows {
                            edges.push((i, i + cols));
                        }
                    }
                }
                rows * cols
            }
            Generator::ErdosRenyi { agents, p, seed } => {
                need(agents, 1)?;
                if !(p > 0.0 && p <= 1.0) {
                    return Err(Error::invalid(
                        format!("{field}.p"),
                        p,
                        "a probability in (0, 1]",
                    ));
                }
                limits.check_edges(&format!("{field}.p"), "graph", p, p * pairs(agents))?;
                let mut rng = SplitMix64::new(seed);
                if agents <= ER_PAIRS_MAX_AGENTS {
                    for i in 0..agents {
                        for j in i + 1..agents {
                            if rng.next_f64() < p {
                                edges.push((i, j));
                            }
                        }
                    }
                } else {
                    erdos_renyi_skipping(agents, p, &mut rng, &mut edges);
                }
                agents
            }
            Generator::RandomGeometric {
                agents,
                radius,
                seed,
                numbering,
            } => {
                need(agents, 1)?;
                if !(radius > 0.0 && radius.is_finite()) {
                    return Err(Error::invalid(
                        format!("{field}.radius"),
                        radius,
                        "a positive radius",
                    ));
                }
                let area = (std::f64::consts::PI * radius * radius).min(1.0);
                limits.check_edges(
                    &format!("{field}.radius"),
                    "random geometric graph",
                    radius,
                    area * pairs(agents),
                )?;
                let mut rng = SplitMix64::new(seed);
                let mut pts: Vec<(f64, f64)> = (0..agents)
                    .map(|_| (rng.next_f64(), rng.next_f64()))
                    .collect();
                if numbering == Numbering::Cells {
                    let (_, cell) = cells(&pts, radius);
                    let mut order: Vec<usize> = (0..agents).collect();
                    order.sort_by_key(|&i| cell[i]);
                    pts = order.iter().map(|&i| pts[i]).collect();
                }
                random_geometric_edges(&pts, radius, limits, field, &mut edges)?;
                agents
            }
        };
        Ok(Graph { n, edges })
    }

    /// Number of agents.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the graph has no agents (never true for a validated graph).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Undirected edges, 0-based, each once with the smaller index first.
    pub fn edges(&self) -> &[(usize, usize)] {
        &self.edges
    }

    /// Whether `i` and `j` (0-based) are neighbours.
    pub fn has_edge(&self, i: usize, j: usize) -> bool {
        let key = (i.min(j), i.max(j));
        self.edges.contains(&key)
    }

    /// Neighbour lists, 0-based.
    pub fn neighbours(&self) -> Vec<Vec<usize>> {
        let mut adj = vec![Vec::new(); self.n];
        for &(a, b) in &self.edges {
            adj[a].push(b);
            adj[b].push(a);
        }
        adj
    }

    /// Neighbour lists in compressed form: agent `i`'s neighbours are
    /// `targets[offsets[i]..offsets[i + 1]]` (O(N + edges)), ascending when the edges are
    /// sorted (generated graphs).
    pub fn adjacency(&self) -> (Vec<usize>, Vec<u32>) {
        let mut offsets = vec![0usize; self.n + 1];
        for &(a, b) in &self.edges {
            offsets[a + 1] += 1;
            offsets[b + 1] += 1;
        }
        for i in 0..self.n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut targets = vec![0u32; 2 * self.edges.len()];
        for &(a, b) in &self.edges {
            targets[fill[a]] = b as u32;
            fill[a] += 1;
            targets[fill[b]] = a as u32;
            fill[b] += 1;
        }
        (offsets, targets)
    }

    /// Agents (1-based) not reachable from agent 1; empty when connected.
    pub fn unreachable_from_first(&self) -> Vec<usize> {
        if self.n == 0 {
            return Vec::new();
        }
        let (offsets, targets) = self.adjacency();
        let mut seen = vec![false; self.n];
        let mut stack = vec![0];
        seen[0] = true;
        while let Some(i) = stack.pop() {
            for &j in &targets[offsets[i]..offsets[i + 1]] {
                let j = j as usize;
                if !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        (0..self.n).filter(|&i| !seen[i]).map(|i| i + 1).collect()
    }

    /// Fails with [`Error::Disconnected`] unless the graph is connected (the message
    /// counts the unreachable agents and lists the first few).
    pub fn require_connected(&self, field: &str) -> Result<()> {
        let mut unreachable = self.unreachable_from_first();
        if unreachable.is_empty() {
            Ok(())
        } else {
            let count = unreachable.len();
            unreachable.truncate(crate::error::UNREACHABLE_SHOWN);
            Err(Error::Disconnected {
                field: field.to_string(),
                unreachable,
                count,
            })
        }
    }

    /// The graph Laplacian `L = D - Adj` (unit weights) as sparse rows, O(N + edges).
    pub fn laplacian_csr(&self) -> auxlayer_core::Csr {
        self.pinned_laplacian_csr(&vec![0.0; self.n])
    }

    /// `L + diag(w)` as sparse rows, O(N + edges) (the entries are produced in row order,
    /// so that the sparse assembly's sort has nothing to reorder).
    pub fn pinned_laplacian_csr(&self, w: &[f64]) -> auxlayer_core::Csr {
        let (offsets, targets) = self.adjacency();
        let mut trip = Vec::with_capacity(self.n + targets.len());
        for i in 0..self.n {
            // Each row's neighbours are ascending (edges are sorted, see `adjacency`).
            let row = &targets[offsets[i]..offsets[i + 1]];
            let degree = row.len() as f64;
            let split = row.partition_point(|&j| (j as usize) < i);
            trip.extend(row[..split].iter().map(|&j| (i, j as usize, -1.0)));
            trip.push((i, i, degree + w[i]));
            trip.extend(row[split..].iter().map(|&j| (i, j as usize, -1.0)));
        }
        auxlayer_core::Csr::from_triplets(self.n, &trip)
    }

    /// The graph Laplacian `L = D - Adj` (unit weights).
    pub fn laplacian(&self) -> DMatrix<f64> {
        let mut l = DMatrix::zeros(self.n, self.n);
        for &(a, b) in &self.edges {
            l[(a, b)] -= 1.0;
            l[(b, a)] -= 1.0;
            l[(a, a)] += 1.0;
            l[(b, b)] += 1.0;
        }
        l
    }

    /// Edges 1-based, as a scenario file writes them.
    pub fn edges_one_based(&self) -> Vec<[usize; 2]> {
        self.edges.iter().map(|&(a, b)| [a + 1, b + 1]).collect()
    }
}

/// Erdős–Rényi edges by geometric skipping (Batagelj and Brandes, 2005): the gap to the
/// next edge among the pairs `(w, v)`, `w < v`, in order is geometric with parameter `p`.
fn erdos_renyi_skipping(n: usize, p: f64, rng: &mut SplitMix64, edges: &mut Vec<(usize, usize)>) {
    if p >= 1.0 {
        for v in 1..n {
            for w in 0..v {
                edges.push((w, v));
            }
        }
        edges.sort_unstable();
        return;
    }
    let log_q = (1.0 - p).ln();
    let (mut v, mut w): (usize, i64) = (1, -1);
    while v < n {
        let r = rng.next_f64();
        let skip = ((1.0 - r).ln() / log_q).floor();
        w += 1 + if skip.is_finite() {
            skip.min(4e18) as i64
        } else {
            i64::MAX / 4
        };
        while w >= v as i64 && v < n {
            w -= v as i64;
            v += 1;
        }
        if v < n {
            edges.push((w as usize, v));
        }
    }
    edges.sort_unstable();
}

/// The pair-finding grid of a random geometric graph: cells per side, and each point's
/// cell (row by row). Cells are no smaller than `radius` (slightly larger, so that
/// rounding cannot hide a pair) and there are no more than about `N` of them.
fn cells(pts: &[(f64, f64)], radius: f64) -> (usize, Vec<usize>) {
    let n = pts.len();
    let width = radius * (1.0 + 1e-9);
    let per_side =
        ((1.0 / width).floor() as usize).clamp(1, ((n as f64).sqrt().ceil() as usize).max(1));
    let cell_of = |x: f64| ((x * per_side as f64) as usize).min(per_side - 1);
    let cell = pts
        .iter()
        .map(|&(x, y)| cell_of(y) * per_side + cell_of(x))
        .collect();
    (per_side, cell)
}

/// Edges of the random geometric graph on `pts`: `dx^2 + dy^2 < radius^2`, with
/// `dx = x_i - x_j`, `i < j`, as a comparison of all pairs computes them; pairs are only
/// compared within neighbouring cells of a grid whose cells are no smaller than
/// `radius` (slightly larger, so that rounding cannot hide a pair), then sorted.
fn random_geometric_edges(
    pts: &[(f64, f64)],
    radius: f64,
    limits: &Limits,
    field: &str,
    edges: &mut Vec<(usize, usize)>,
) -> Result<()> {
    let n = pts.len();
    let r2 = radius * radius;
    let (per_side, cell) = cells(pts, radius);
    let cells = per_side * per_side;
    let mut start = vec![0usize; cells + 1];
    for &c in &cell {
        start[c + 1] += 1;
    }
    for c in 0..cells {
        start[c + 1] += start[c];
    }
    let mut fill = start.clone();
    let mut order = vec![0u32; n];
    for (i, &c) in cell.iter().enumerate() {
        order[fill[c]] = i as u32;
        fill[c] += 1;
    }
    for i in 0..n {
        let (cx, cy) = (cell[i] % per_side, cell[i] / per_side);
        for ny in cy.saturating_sub(1)..=(cy + 1).min(per_side - 1) {
            for nx in cx.saturating_sub(1)..=(cx + 1).min(per_side - 1) {
                let c = ny * per_side + nx;
                for &j in &order[start[c]..start[c + 1]] {
                    let j = j as usize;
                    if j <= i {
                        continue;
                    }
                    let (dx, dy) = (pts[i].0 - pts[j].0, pts[i].1 - pts[j].1);
                    if dx * dx + dy * dy < r2 {
                        edges.push((i, j));
                    }
                }
            }
        }
        if edges.len() > limits.max_edges {
            return Err(Error::invalid(
                format!("{field}.radius"),
                radius,
                format!(
                    "a graph of at most {} edges, the limit `physical.max_edges` (this random geometric graph has more; raise the limit to allow it)",
                    limits.max_edges
                ),
            ));
        }
    }
    edges.sort_unstable();
    Ok(())
}

/// Validates a 1-based pinned list into the 0/1 vector `b`.
pub fn pinned_vector(n: usize, pinned: &[usize], field: &str) -> Result<Vec<f64>> {
    if pinned.is_empty() {
        return Err(Error::NoPinned {
            field: field.to_string(),
        });
    }
    let mut b = vec![0.0; n];
    for &p in pinned {
        if p == 0 || p > n {
            return Err(Error::AgentOutOfRange {
                field: field.to_string(),
                agent: p,
                n,
            });
        }
        if b[p - 1] == 1.0 {
            return Err(Error::invalid(field, p, "each pinned agent listed once"));
        }
        b[p - 1] = 1.0;
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    const F: &str = "physical.edges";

    #[test]
    fn paper_laplacian() {
        let g = Graph::from_edges(5, &[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4]], F).unwrap();
        let l = g.laplacian();
        let expect = [
            [3., -1., -1., 0., -1.],
            [-1., 2., -1., 0., 0.],
            [-1., -1., 3., -1., 0.],
            [0., 0., -1., 1., 0.],
            [-1., 0., 0., 0., 1.],
        ];
        for i in 0..5 {
            for j in 0..5 {
                assert_eq!(l[(i, j)], expect[i][j]);
            }
        }
    }

    #[test]
    fn rejects_self_loop() {
        let e = Graph::from_edges(3, &[[1, 2], [2, 2]], F).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`physical.edges`: edge [2, 2] is a self-loop; an agent is not its own neighbour"
        );
    }

    #[test]
    fn rejects_duplicate_edge_in_either_direction() {
        let e = Graph::from_edges(3, &[[1, 2], [2, 1]], F).unwrap_err();
        assert!(e.to_string().contains("edge [2, 1] is listed twice"), "{e}");
    }

    #[test]
    fn rejects_out_of_range_agent() {
        let e = Graph::from_edges(3, &[[1, 4]], F).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`physical.edges`: agent 4 is out of range: agents are numbered 1..=3"
        );
        let e = Graph::from_edges(3, &[[0, 1]], F).unwrap_err();
        assert!(e.to_string().contains("agent 0 is out of range"), "{e}");
    }

    #[test]
    fn rejects_disconnected() {
        let g = Graph::from_edges(4, &[[1, 2], [3, 4]], F).unwrap();
        let e = g.require_connected(F).unwrap_err();
        assert!(e.to_string().contains("disconnected: agents [3, 4]"), "{e}");
    }

    #[test]
    fn rejects_empty_pinned() {
        let e = pinned_vector(3, &[], "physical.pinned").unwrap_err();
        assert_eq!(
            e.to_string(),
            "`physical.pinned` is empty: at least one agent must hear the leader (b_i = 1)"
        );
        let e = pinned_vector(3, &[5], "physical.pinned").unwrap_err();
        assert!(e.to_string().contains("agent 5 is out of range"), "{e}");
    }

    #[test]
    fn generators_have_expected_edge_counts() {
        let count = |g: Generator| Graph::generate(&g, "g").unwrap().edges().len();
        assert_eq!(count(Generator::Complete { agents: 5 }), 10);
        assert_eq!(count(Generator::Path { agents: 5 }), 4);
        assert_eq!(count(Generator::Ring { agents: 5 }), 5);
        assert_eq!(count(Generator::Star { agents: 5 }), 4);
        assert_eq!(count(Generator::Grid { rows: 2, cols: 3 }), 7);
        let er = Generator::ErdosRenyi {
            agents: 30,
            p: 0.3,
            seed: 7,
        };
        assert_eq!(
            Graph::generate(&er, "g").unwrap(),
            Graph::generate(&er, "g").unwrap()
        );
        let ring = Graph::generate(&Generator::Ring { agents: 2 }, "physical.graph").unwrap_err();
        assert!(ring.to_string().contains("physical.graph.agents"), "{ring}");
    }

    #[test]
    fn numbering_by_cells_relabels_the_same_graph_with_near_numbers() {
        let spec = |numbering| Generator::RandomGeometric {
            agents: 2000,
            radius: 0.05,
            seed: 5,
            numbering,
        };
        let draw = Graph::generate(&spec(Numbering::Draw), "g").unwrap();
        let by_cells = Graph::generate(&spec(Numbering::Cells), "g").unwrap();
        assert_eq!(draw.len(), by_cells.len());
        assert_eq!(draw.edges().len(), by_cells.edges().len());
        // The same graph: equal degree sequences, and the relabelling found from the
        // points maps one edge set onto the other.
        let degrees = |g: &Graph| {
            let mut d = vec![0usize; g.len()];
            for &(i, j) in g.edges() {
                d[i] += 1;
                d[j] += 1;
            }
            d
        };
        let mut rng = SplitMix64::new(5);
        let pts: Vec<(f64, f64)> = (0..2000)
            .map(|_| (rng.next_f64(), rng.next_f64()))
            .collect();
        let (_, cell) = cells(&pts, 0.05);
        let mut order: Vec<usize> = (0..2000).collect();
        order.sort_by_key(|&i| cell[i]);
        let mut new_of = vec![0; 2000];
        for (new, &old) in order.iter().enumerate() {
            new_of[old] = new;
        }
        let mut mapped: Vec<(usize, usize)> = draw
            .edges()
            .iter()
            .map(|&(i, j)| {
                let (a, b) = (new_of[i], new_of[j]);
                (a.min(b), a.max(b))
            })
            .collect();
        mapped.sort_unstable();
        assert_eq!(mapped, by_cells.edges());
        let mut dd = degrees(&draw);
        let mut dc = degrees(&by_cells);
        dd.sort_unstable();
        dc.sort_unstable();
        assert_eq!(dd, dc);
        // Neighbours' numbers: far apart when drawn, close when numbered by cells.
        let spread = |g: &Graph| {
            g.edges().iter().map(|&(i, j)| j - i).sum::<usize>() as f64 / g.edges().len() as f64
        };
        assert!(
            spread(&draw) > 500.0 && spread(&by_cells) < 100.0,
            "{} {}",
            spread(&draw),
            spread(&by_cells)
        );
    }

    #[test]
    fn random_geometric_is_seeded() {
        let spec = Generator::RandomGeometric {
            agents: 20,
            radius: 0.4,
            seed: 3,
            numbering: Numbering::Draw,
        };
        let a = Graph::generate(&spec, "g").unwrap();
        assert_eq!(a, Graph::generate(&spec, "g").unwrap());
        let other = Generator::RandomGeometric {
            agents: 20,
            radius: 0.4,
            seed: 4,
            numbering: Numbering::Draw,
        };
        assert_ne!(a, Graph::generate(&other, "g").unwrap());
    }
}
