//! Robustness against a brute force written from the definitions, on 200 seeded random
//! graphs of 2 to 8 agents.

use auxlayer::graph::Graph;
use auxlayer::robustness::{robustness, robustness_wrt_pinned};
use auxlayer_core::rng::SplitMix64;

/// Whether some agent of `set` has at least `r` neighbours outside it.
fn reachable(adj: &[Vec<bool>], set: &[bool], r: usize) -> bool {
    (0..set.len()).any(|v| set[v] && (0..set.len()).filter(|&u| adj[v][u] && !set[u]).count() >= r)
}

fn subsets(n: usize) -> impl Iterator<Item = Vec<bool>> {
    (1u32..(1 << n)).map(move |m| (0..n).map(|i| m & (1 << i) != 0).collect())
}

/// r-robust: every two disjoint non-empty sets, one r-reachable.
fn is_r_robust(adj: &[Vec<bool>], r: usize) -> bool {
    let n = adj.len();
    subsets(n).all(|a| {
        subsets(n)
            .filter(|b| (0..n).all(|i| !(a[i] && b[i])))
            .all(|b| reachable(adj, &a, r) || reachable(adj, &b, r))
    })
}

fn is_strongly_r_robust(adj: &[Vec<bool>], pinned: &[bool], r: usize) -> bool {
    let n = adj.len();
    subsets(n)
        .filter(|s| (0..n).all(|i| !(s[i] && pinned[i])))
        .all(|s| reachable(adj, &s, r))
}

#[test]
fn robustness_matches_brute_force_on_random_graphs() {
    let mut rng = SplitMix64::new(20261223);
    let mut seen = std::collections::BTreeSet::new();
    for _ in 0..200 {
        let n = 2 + (rng.next_u64() % 7) as usize;
        // A random spanning tree (connected), then each other pair with probability 1/2.
        let mut edges = Vec::new();
        for v in 1..n {
            let u = (rng.next_u64() % v as u64) as usize;
            edges.push([u + 1, v + 1]);
        }
        for a in 0..n {
            for b in a + 1..n {
                if !edges.contains(&[a + 1, b + 1]) && rng.next_u64().is_multiple_of(2) {
                    edges.push([a + 1, b + 1]);
                }
            }
        }
        let g = Graph::from_edges(n, &edges, "edges").unwrap();
        let mut adj = vec![vec![false; n]; n];
        for e in &edges {
            adj[e[0] - 1][e[1] - 1] = true;
            adj[e[1] - 1][e[0] - 1] = true;
        }
        let r = robustness(&g);
        assert!(r.exact);
        let brute = (0..=n)
            .take_while(|&r| is_r_robust(&adj, r))
            .last()
            .unwrap();
        assert_eq!(r.lower, brute, "n = {n}, edges {edges:?}");
        let p = 1 + (rng.next_u64() % (n as u64 - 1)) as usize;
        let pinned: Vec<usize> = (0..p).collect();
        let flags: Vec<bool> = (0..n).map(|i| i < p).collect();
        let s = robustness_wrt_pinned(&g, &pinned);
        let brute_s = (0..=n)
            .take_while(|&r| is_strongly_r_robust(&adj, &flags, r))
            .last()
            .unwrap();
        assert_eq!(s.lower, brute_s, "n = {n}, pinned {p}, edges {edges:?}");
        seen.insert((brute, brute_s));
    }
    // The sample covers more than one value of each figure.
    assert!(seen.len() > 4, "{seen:?}");
}
