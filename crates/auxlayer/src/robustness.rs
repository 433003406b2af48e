//! Graph robustness, the condition of W-MSR (LeBlanc, Zhang, Koutsoukos and Sundaram,
//! IEEE JSAC 2013; Usevitch and Panagou, IEEE TAC 2020).
//!
//! A set `S` of agents is *`r`-reachable* when one of its agents has at least `r`
//! neighbours outside `S`. The graph is *`r`-robust* when of every two disjoint non-empty
//! sets one is `r`-reachable, and *strongly `r`-robust with respect to the pinned agents*
//! when every non-empty set of unpinned agents is `r`-reachable. Resilient
//! leader-follower consensus under W-MSR with parameter `f` needs strong `(2f+1)`-
//! robustness with respect to the pinned agents when up to `f` neighbours of each agent
//! may be faulty, and `(f+1)` without faults (or the leader's value does not spread past
//! the trimming).
//!
//! Both are computed exactly over every set up to [`EXACT_MAX`] agents (`3^N` pairs of
//! sets for `r`-robustness, `2^(N-p)` sets of unpinned agents for the strong form);
//! above, a lower and an upper bound: 1 for a connected graph (every proper set has a
//! neighbour outside it) and the least over the sets tried (each single agent, each
//! agent's closed neighbourhood, and seeded random sets).

use crate::graph::Graph;
use crate::rng::SplitMix64;
use crate::scenario::Scenario;
use serde::Serialize;

/// The most agents for which robustness is computed exactly.
pub const EXACT_MAX: usize = 16;

/// The most unpinned agents for which strong robustness is computed exactly.
pub const EXACT_UNPINNED_MAX: usize = 22;

/// A robustness figure: exact, or bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Robustness {
    /// A value the figure is at least.
    pub lower: usize,
    /// A value the figure is at most.
    pub upper: usize,
    /// Whether `lower == upper` was computed over every set.
    pub exact: bool,
}

impl Robustness {
    fn exact(r: usize) -> Self {
        Robustness {
            lower: r,
            upper: r,
            exact: true,
        }
    }

    /// The figure in words: `3`, or `between 1 and 4 (bounds)`.
    pub fn describe(&self) -> String {
        if self.exact {
            self.lower.to_string()
        } else {
            format!(
                "between {} and {} (bounds: the graph is too large for every set)",
                self.lower, self.upper
            )
        }
    }
}

/// For each set of agents (a bit mask), the most neighbours outside it of one of its
/// agents (`reach[0] = 0`).
fn reach_table(adj: &[u32], n: usize) -> Vec<u8> {
    let mut reach = vec![0u8; 1 << n];
    for s in 1u32..(1 << n) {
        let mut best = 0u8;
        let mut m = s;
        while m != 0 {
            let v = m.trailing_zeros() as usize;
            best = best.max((adj[v] & !s).count_ones() as u8);
            m &= m - 1;
        }
        reach[s as usize] = best;
    }
    reach
}

fn masks(g: &Graph) -> Vec<u32> {
    let mut adj = vec![0u32; g.len()];
    for &(a, b) in g.edges() {
        adj[a] |= 1 << b;
        adj[b] |= 1 << a;
    }
    adj
}

/// The largest `r` for which `g` is `r`-robust.
pub fn robustness(g: &Graph) -> Robustness {
    let n = g.len();
    if n < 2 {
        return Robustness::exact(0);
    }
    if n <= EXACT_MAX {
        let adj = masks(g);
        let reach = reach_table(&adj, n);
        let full = (1u32 << n) - 1;
        let mut best = u8::MAX;
        for s1 in 1..=full {
            let rest = full & !s1;
            // Every non-empty subset of the rest, each unordered pair once (s2 > s1
            // would miss none: the pair (s1, s2) and (s2, s1) give the same max).
            let mut s2 = rest;
            while s2 != 0 {
                if s2 > s1 {
                    let r = reach[s1 as usize].max(reach[s2 as usize]);
                    best = best.min(r);
                }
                s2 = (s2 - 1) & rest;
            }
        }
        return Robustness::exact(best as usize);
    }
    let nb = g.neighbours();
    let min_degree = nb.iter().map(Vec::len).min().unwrap_or(0);
    // Any robustness is at most ceil(n/2) and at most the least degree (a single agent
    // against the rest of its neighbourhood's complement).
    let upper = min_degree.min(n.div_ceil(2));
    let lower = usize::from(g.unreachable_from_first().is_empty() && n >= 2).min(upper);
    Robustness {
        lower,
        upper,
        exact: lower == upper,
    }
}

/// How many neighbours outside `set` (flags) its most connected member has.
fn reach_of(nb: &[Vec<usize>], set: &[bool], members: &[usize]) -> usize {
    members
        .iter()
        .map(|&v| nb[v].iter().filter(|&&u| !set[u]).count())
        .max()
        .unwrap_or(0)
}

/// The largest `r` for which `g` is strongly `r`-robust with respect to `pinned`
/// (0-based). With no unpinned agent every set condition holds vacuously: the figure is
/// then the graph's size.
pub fn robustness_wrt_pinned(g: &Graph, pinned: &[usize]) -> Robustness {
    let n = g.len();
    let mut is_pinned = vec![false; n];
    for &p in pinned {
        is_pinned[p] = true;
    }
    let free: Vec<usize> = (0..n).filter(|&v| !is_pinned[v]).collect();
    let nb = g.neighbours();
    if free.is_empty() {
        return Robustness::exact(n);
    }
    if free.len() <= EXACT_UNPINNED_MAX {
        let k = free.len();
        let mut best = usize::MAX;
        let mut set = vec![false; n];
        let mut members = Vec::with_capacity(k);
        for m in 1u32..(1 << k) {
            set.fill(false);
            members.clear();
            for (b, &v) in free.iter().enumerate() {
                if m & (1 << b) != 0 {
                    set[v] = true;
                    members.push(v);
                }
            }
            best = best.min(reach_of(&nb, &set, &members));
            if best == 0 {
                break;
            }
        }
        return Robustness::exact(best);
    }
    // Bounds: sets tried give upper bounds; connectivity gives 1.
    let mut upper = usize::MAX;
    let mut set = vec![false; n];
    let mut try_set = |members: &[usize], set: &mut Vec<bool>| {
        set.fill(false);
        for &v in members {
            set[v] = true;
        }
        upper = upper.min(reach_of(&nb, set, members));
    };
    for &v in &free {
        try_set(&[v], &mut set);
        let ball: Vec<usize> = std::iter::once(v)
            .chain(nb[v].iter().copied())
            .filter(|&u| !is_pinned[u])
            .collect();
        try_set(&ball, &mut set);
    }
    try_set(&free, &mut set);
    let mut rng = SplitMix64::new(0x5eed);
    for _ in 0..200 {
        let members: Vec<usize> = free
            .iter()
            .copied()
            .filter(|_| rng.next_u64() & 1 == 1)
            .collect();
        if !members.is_empty() {
            try_set(&members, &mut set);
        }
    }
    let connected = g.unreachable_from_first().is_empty();
    let lower = usize::from(connected).min(upper);
    Robustness {
        lower,
        upper,
        exact: lower == upper,
    }
}

/// What `check` says of W-MSR on a graph.
#[derive(Debug, Clone, Serialize)]
pub struct WMsrCondition {
    /// W-MSR's `f`.
    pub f: usize,
    /// Strong robustness w.r.t. the pinned agents needed with up to `f` faulty
    /// neighbours: `2f + 1`.
    pub needs_with_faults: usize,
    /// Needed without faults: `f + 1`.
    pub needs_without_faults: usize,
    /// Whether the graph meets `2f + 1` (`None`: the bounds do not decide).
    pub holds_with_faults: Option<bool>,
    /// Whether it meets `f + 1` (`None`: undecided).
    pub holds_without_faults: Option<bool>,
    /// Agents (1-based) with at most `f` neighbours: with `f` at least their degree
    /// W-MSR may discard all they receive.
    pub agents_at_most_f_neighbours: Vec<usize>,
}

/// The agents (1-based) with at most `f` neighbours: W-MSR with this `f` may discard all
/// they receive.
pub fn agents_at_most_neighbours(g: &Graph, f: usize) -> Vec<usize> {
    g.neighbours()
        .iter()
        .enumerate()
        .filter(|(_, nb)| nb.len() <= f)
        .map(|(i, _)| i + 1)
        .collect()
}

/// The W-MSR condition for `f` given the strong robustness `r`.
pub fn w_msr_condition(g: &Graph, r: Robustness, f: usize) -> WMsrCondition {
    let decide = |need: usize| {
        if r.lower >= need {
            Some(true)
        } else if r.upper < need {
            Some(false)
        } else {
            None
        }
    };
    let agents = agents_at_most_neighbours(g, f);
    WMsrCondition {
        f,
        needs_with_faults: 2 * f + 1,
        needs_without_faults: f + 1,
        holds_with_faults: decide(2 * f + 1),
        holds_without_faults: decide(f + 1),
        agents_at_most_f_neighbours: agents,
    }
}

/// The graph's robustness and what W-MSR needs of it (`graph` in `check --json`).
#[derive(Debug, Serialize)]
pub struct GraphReport {
    /// The largest `r` for which the physical graph is `r`-robust.
    pub robustness: Robustness,
    /// The largest `r` for which it is strongly `r`-robust w.r.t. the pinned agents.
    pub robustness_wrt_pinned: Robustness,
    /// W-MSR's condition for the scenario's `[protocol] f`.
    pub w_msr: WMsrCondition,
    /// Whether `f` was given (else the default 1).
    pub f_given: bool,
}

/// The graph's robustness for `sc`.
pub fn graph_report(sc: &Scenario) -> GraphReport {
    let pinned: Vec<usize> = sc
        .design
        .b
        .iter()
        .enumerate()
        .filter(|(_, b)| **b != 0.0)
        .map(|(i, _)| i)
        .collect();
    let strong = robustness_wrt_pinned(&sc.graph, &pinned);
    GraphReport {
        robustness: robustness(&sc.graph),
        robustness_wrt_pinned: strong,
        w_msr: w_msr_condition(&sc.graph, strong, sc.protocol.f),
        f_given: sc.protocol.f_given,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn graph(n: usize, edges: &[[usize; 2]]) -> Graph {
        Graph::from_edges(n, edges, "edges").unwrap()
    }

    #[test]
    fn a_path_is_one_robust_and_a_complete_graph_half_its_size() {
        let path = graph(4, &[[1, 2], [2, 3], [3, 4]]);
        assert_eq!(robustness(&path), Robustness::exact(1));
        let k5 = graph(
            5,
            &[
                [1, 2],
                [1, 3],
                [1, 4],
                [1, 5],
                [2, 3],
                [2, 4],
                [2, 5],
                [3, 4],
                [3, 5],
                [4, 5],
            ],
        );
        // K_n is ceil(n/2)-robust.
        assert_eq!(robustness(&k5), Robustness::exact(3));
    }

    #[test]
    fn the_papers_graph_is_strongly_one_robust_with_respect_to_agent_one() {
        let g = graph(5, &[[1, 2], [1, 3], [1, 5], [2, 3], [3, 4]]);
        let r = robustness_wrt_pinned(&g, &[0]);
        assert_eq!(r, Robustness::exact(1));
        let c = w_msr_condition(&g, r, 1);
        assert_eq!(c.holds_without_faults, Some(false));
        assert_eq!(c.agents_at_most_f_neighbours, vec![4, 5]);
    }
}
