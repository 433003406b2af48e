//! `locality_order`: a breadth-first order of the rows in which a pair product reads its
//! vectors from nearby memory.

use super::rows::Rows;

/// Smallest size for which pair products read their vectors in an order of locality
/// (`[x_j, z_j]` pairs of 512 KiB and more).
pub(super) const LOCALITY_MIN: usize = 1 << 15;

/// An order of the rows in which a row's columns lie close to it (breadth first from
/// the lowest unvisited index, neighbours by ascending number of entries, as
/// Cuthill-McKee), when it brings them at least four times closer on average than the
/// natural order; `None` otherwise (the natural order is already local, as on a ring or
/// a graph numbered cell by cell, or the matrix is small).
///
/// A pair product reads `[x_j, z_j]` for every entry: with the columns of a row far
/// apart (a random geometric graph numbered as drawn), each read is a cache miss. In this
/// order consecutive rows read nearby memory; it costs a gather of the vectors into the
/// order and a pass that puts the sums in place. The sums do not change: each row still
/// adds its entries in ascending column order; only where `x_j` is read from moves.
/// Measured on the random geometric graph of 10^5 agents numbered as drawn (Euler, 10^4
/// steps): 35.5 s without, 29.6 s with (BENCHMARKS.md); at 10^4 agents, whose vectors
/// fit in the processor's second-level cache, it did not pay, hence [`LOCALITY_MIN`].
pub(super) fn locality_order(m: Rows<'_>) -> Option<Vec<u32>> {
    let n = m.n;
    if n < LOCALITY_MIN {
        return None;
    }
    let mut order: Vec<u32> = Vec::with_capacity(n);
    let mut seen = vec![false; n];
    let mut next = Vec::new();
    for s in 0..n {
        if seen[s] {
            continue;
        }
        seen[s] = true;
        let mut head = order.len();
        order.push(s as u32);
        while head < order.len() {
            let i = order[head] as usize;
            head += 1;
            next.clear();
            next.extend(
                m.col[m.row_start[i]..m.row_start[i + 1]]
                    .iter()
                    .map(|&j| j as usize)
                    .filter(|&j| !seen[j]),
            );
            next.sort_by_key(|&j| (m.row_len(j), j));
            for &j in &next {
                seen[j] = true;
                order.push(j as u32);
            }
        }
    }
    let mut pos = vec![0usize; n];
    for (q, &i) in order.iter().enumerate() {
        pos[i as usize] = q;
    }
    let (mut natural, mut ordered) = (0.0, 0.0);
    for i in 0..n {
        for &j in &m.col[m.row_start[i]..m.row_start[i + 1]] {
            let j = j as usize;
            natural += i.abs_diff(j) as f64;
            ordered += pos[i].abs_diff(pos[j]) as f64;
        }
    }
    (4.0 * ordered < natural).then_some(order)
}
