//! The protocol seam: how a follower computes its input from what it receives.
//!
//! A follower `i` receives on each physical link from a neighbour `j` a value `r_ij`
//! (`x_j + d_ij` under attack, or `xhat_j + d_ij` when `j` broadcasts on events), with the
//! link's weight `a_ij`, and it is pinned to the leader with gain `b_i`. Under the paper's
//! auxiliary layer it also holds the virtual agents' samples `zbar`, which enter its input
//! as `beta (K zbar)_i` (docs/MODEL.md (M4a)). A [`Protocol`] turns
//! `(x_i, [(j, a_ij, r_ij)], b_i, x0, beta (K zbar)_i)` (a [`Follower`] and its
//! [`Received`] values) into the input `u_i`; the leader's link is trusted and never
//! trimmed. Nothing here reads a clock or a socket: the simulator and the networked nodes
//! call the same code.
//!
//! Three protocols live here: [`Auxiliary`] (the paper's law: every link used, plus the
//! auxiliary layer's held samples; the virtual agents' own law is
//! [`crate::ConsensusLaw`]), [`Plain`] (leader-follower consensus with no defence, the
//! paper's single layer) and [`WMsr`] (the weighted mean-subsequence-reduced rule of
//! LeBlanc, Zhang, Koutsoukos and Sundaram, IEEE JSAC 2013). Its event-triggered form
//! (Wang and Ishii) is [`WMsr`] with a [`Broadcast`] rule deciding when an agent sends.

use crate::sparse::{Csr, RowExtremes};
use std::fmt::Debug;

/// One value a follower received on a physical link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Received {
    /// The sending neighbour, 0-based.
    pub from: u32,
    /// The link's weight `a_ij`.
    pub weight: f64,
    /// The value received, `r_ij`.
    pub value: f64,
}

/// What a follower knows besides its links: its own state, its pin to the leader and
/// what it holds of the auxiliary layer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Follower {
    /// Its own state `x_i`.
    pub own: f64,
    /// Its pinning gain `b_i`.
    pub pin: f64,
    /// The leader's state `x0`.
    pub leader: f64,
    /// The term of the auxiliary layer's held samples in its input, `beta (K zbar)_i`
    /// (docs/MODEL.md (M4a)); 0 for a protocol without the auxiliary layer. The held
    /// samples enter a follower's input only through this sum, which
    /// [`crate::ConsensusLaw`] keeps per follower and updates in O(degree) per sample.
    pub held: f64,
}

impl Follower {
    /// A follower of a single-layer protocol (`held = 0`).
    pub fn single(own: f64, pin: f64, leader: f64) -> Self {
        Follower {
            own,
            pin,
            leader,
            held: 0.0,
        }
    }
}

/// How a follower computes its input from its own state and what it received.
pub trait Protocol: Debug + Send + Sync {
    /// The name a scenario gives it (`[protocol] kind`).
    fn name(&self) -> &str;

    /// Whether its followers also hold the samples of an auxiliary layer of virtual
    /// agents (the paper's two layers): a run then carries that layer, the event rule of
    /// the links between the layers and [`Follower::held`]. `false` (the default): one
    /// layer, `held = 0`.
    fn auxiliary_layer(&self) -> bool {
        false
    }

    /// Whether its input is `sum_j a_ij (r_ij - x_i) + b_i (x0 - x_i) + held` with every
    /// received value used: a caller may then compute a whole layer's inputs at once in
    /// the aggregated form `A x + B x0 + held + d` (the same numbers summed in another
    /// order), without gathering what each link carries. `false` (the default): the
    /// caller asks [`Protocol::input`] per follower.
    fn aggregated(&self) -> bool {
        false
    }

    /// Marks which received values the follower uses: `keep[k]` for `received[k]`
    /// (all of them unless the protocol discards some). `received` may be reordered;
    /// `keep` is indexed in its order after the call.
    fn select(&self, own: f64, received: &mut [Received], keep: &mut [bool]) {
        let _ = (own, received);
        keep.fill(true);
    }

    /// The input `u_i = sum_{j kept} a_ij (r_ij - x_i) + b_i (x0 - x_i) + held`;
    /// `scratch` has room for one flag per received value.
    fn input(&self, me: Follower, received: &mut [Received], scratch: &mut Vec<bool>) -> f64 {
        scratch.clear();
        scratch.resize(received.len(), true);
        self.select(me.own, received, scratch);
        let mut u = 0.0;
        for (r, &k) in received.iter().zip(scratch.iter()) {
            if k {
                u += r.weight * (r.value - me.own);
            }
        }
        u + me.pin * (me.leader - me.own) + me.held
    }

    /// The rule deciding when an agent broadcasts its state, if the protocol is
    /// event-triggered (`None`: every receiver sees the sender's current state).
    fn broadcast(&self) -> Option<Broadcast> {
        None
    }

    /// [`Protocol::input`] read straight from a row of the link weights, for a caller
    /// that would otherwise gather the row into [`Received`] values: the neighbour in
    /// column `row.cols[k]` (the entry at `row.own` is the follower itself and is
    /// skipped) is received at `v[col] + share` with weight `row.weights[k]`. `None`: the
    /// protocol has no such path, and the caller gathers. An implementation must give
    /// what `input` gives on the gathered values, up to the order of the sum.
    fn input_from_row(&self, me: Follower, row: Row<'_>, v: &[f64], share: f64) -> Option<f64> {
        let _ = (me, row, v, share);
        None
    }

    /// [`Protocol::input_from_row`] of every follower of a layer at once (`held = 0`):
    /// `out[i]` for follower `i` of `layer`, in one pass over the link weights that a
    /// large matrix may run several rows side by side. `false`: the protocol has no such
    /// path, and the caller goes row by row. An implementation must give, for every
    /// follower, exactly the number `input_from_row` gives.
    fn inputs_from_rows(
        &self,
        layer: Rows<'_>,
        scratch: &mut Vec<RowExtremes>,
        out: &mut [f64],
    ) -> bool {
        let _ = (layer, scratch, out);
        false
    }
}

/// A whole layer's followers, as [`Protocol::inputs_from_rows`] reads them: follower `i`
/// has its own state `own[i]`, pin `pins[i]`, the row `i` of `a` (its diagonal skipped),
/// and receives neighbour `j` at `v[j] + share[i]`.
#[derive(Debug, Clone, Copy)]
pub struct Rows<'a> {
    /// The link weights (rows).
    pub a: &'a Csr,
    /// The followers' own states.
    pub own: &'a [f64],
    /// Their pins to the leader.
    pub pins: &'a [f64],
    /// The leader's state.
    pub leader: f64,
    /// What each neighbour sends.
    pub v: &'a [f64],
    /// Added to every value follower `i` receives.
    pub share: &'a [f64],
}

/// One row of the link weights, as [`Protocol::input_from_row`] reads it.
#[derive(Debug, Clone, Copy)]
pub struct Row<'a> {
    /// The neighbours' columns, 0-based.
    pub cols: &'a [u32],
    /// The link weights `a_ij`, one per column.
    pub weights: &'a [f64],
    /// The follower's own column, skipped.
    pub own: usize,
}

/// The sum over a row of every received value, `sum_j a_ij (v_j + share - x_i)` (the
/// follower's own column skipped), in column order.
fn row_sum(own: f64, row: Row<'_>, v: &[f64], share: f64) -> f64 {
    row.cols
        .iter()
        .zip(row.weights)
        .filter(|(&c, _)| c as usize != row.own)
        .map(|(&c, &w)| w * (v[c as usize] + share - own))
        .sum()
}

/// Leader-follower consensus with no defence: every received value is used.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Plain;

impl Protocol for Plain {
    fn name(&self) -> &str {
        "none"
    }

    fn aggregated(&self) -> bool {
        true
    }
}

/// The paper's law on the physical side (docs/MODEL.md (M4a)): every received value is
/// used, as under [`Plain`], and the follower adds what it holds of the auxiliary layer,
/// `u_i = sum_j a_ij (r_ij - x_i) + b_i (x0 - x_i) + beta (K zbar)_i`. With
/// `r_ij = x_j + d_ij` this is row `i` of `A x + beta K zbar + B x0 + d`, the aggregated
/// form the simulator and the nodes compute with [`crate::ConsensusLaw`] (whose held
/// input `cx_i` is `beta (K zbar)_i + b_i x0`). The virtual agents' side, (M4b), and the
/// event rule between the layers are not a follower's: they run beside it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Auxiliary;

impl Protocol for Auxiliary {
    fn name(&self) -> &str {
        "auxiliary"
    }

    fn auxiliary_layer(&self) -> bool {
        true
    }

    fn aggregated(&self) -> bool {
        true
    }

    fn input_from_row(&self, me: Follower, row: Row<'_>, v: &[f64], share: f64) -> Option<f64> {
        Some(row_sum(me.own, row, v, share) + me.pin * (me.leader - me.own) + me.held)
    }
}

/// W-MSR with parameter `f`: of the received values strictly greater than the
/// follower's own state the `f` largest are discarded (all of them if there are fewer
/// than `f`), and likewise of the values strictly smaller the `f` smallest; values equal
/// to its own state are kept. With a [`Broadcast`] rule it is event-triggered W-MSR.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WMsr {
    /// Values discarded on each side.
    pub f: usize,
    /// The broadcast rule of the event-triggered form.
    pub broadcast: Option<Broadcast>,
}

impl WMsr {
    /// The kept values form one run of the sorted received values: `[lo, hi)` after
    /// [`sort_received`].
    pub fn kept_range(f: usize, own: f64, sorted: &[Received]) -> (usize, usize) {
        let below = sorted.partition_point(|r| r.value < own);
        let above = sorted.len() - sorted.partition_point(|r| r.value <= own);
        (below.min(f), sorted.len() - above.min(f))
    }
}

/// Sorts received values by value (ties by sender), O(d log d).
pub fn sort_received(received: &mut [Received]) {
    received.sort_unstable_by(|a, b| a.value.total_cmp(&b.value).then(a.from.cmp(&b.from)));
}

/// Reorders `received` so that W-MSR's kept values are `received[lo..hi]`, in O(d):
/// a three-way partition around `own` (below, equal, above), then a selection of the `f`
/// smallest below and the `f` largest above (values equal to a trimmed one are
/// interchangeable: the sum over the kept ones is the same whichever goes).
pub fn trim(f: usize, own: f64, received: &mut [Received]) -> (usize, usize) {
    let d = received.len();
    // Dutch-flag partition: [0, lt) below, [lt, i) equal, [gt, d) above.
    let (mut lt, mut i, mut gt) = (0, 0, d);
    while i < gt {
        let v = received[i].value;
        if v < own {
            received.swap(lt, i);
            lt += 1;
            i += 1;
        } else if v > own {
            gt -= 1;
            received.swap(i, gt);
        } else {
            i += 1;
        }
    }
    let by_value = |a: &Received, b: &Received| a.value.total_cmp(&b.value);
    let (nb, na) = (lt, d - gt);
    let lo = nb.min(f);
    if lo > 0 && lo < nb {
        received[..nb].select_nth_unstable_by(lo, by_value);
    }
    let cut = na.min(f);
    if cut > 0 && cut < na {
        received[gt..].select_nth_unstable_by(na - cut, by_value);
    }
    (lo, d - cut)
}

/// The largest `f` for which W-MSR finds what it discards in one pass, without
/// reordering what it received (larger `f` partitions: [`trim`]).
pub const STREAM_MAX_F: usize = 4;

/// The positions (in the order received) of the values W-MSR discards, found in one
/// pass for `f <= STREAM_MAX_F`: of the values strictly above `own` the `f` largest (all
/// of them if fewer), of those strictly below the `f` smallest. Among equal values the
/// one received first is discarded first. The comparisons that decide a discard are
/// rarely true after the first few links, so the pass runs without the mispredicted
/// branches of a partition around `own`, and the kept values are then summed in the order received
/// (never as a total minus the discarded ones, which would cancel digits when an
/// attacker's value is large).
#[derive(Debug, Clone, Copy)]
struct Discarded {
    at: [usize; 2 * STREAM_MAX_F],
    len: usize,
}

impl Discarded {
    fn find(f: usize, own: f64, received: &[Received]) -> Option<Self> {
        if f > STREAM_MAX_F {
            return None;
        }
        let mut d = Discarded {
            at: [usize::MAX; 2 * STREAM_MAX_F],
            len: 0,
        };
        if f == 0 {
            return Some(d);
        }
        // `hi`: the f largest above own so far; a value enters when it beats `hi_bar`
        // (own until f are held, then the smallest held, at `hi[hi_min]`). `lo` and
        // `lo_bar` the same below. After the first few links a value rarely enters, so
        // both tests are predictable branches.
        let mut hi = [(0.0f64, 0usize); STREAM_MAX_F];
        let mut lo = [(0.0f64, 0usize); STREAM_MAX_F];
        let (mut nhi, mut nlo, mut hi_min, mut lo_max) = (0, 0, 0, 0);
        let (mut hi_bar, mut lo_bar) = (own, own);
        for (k, r) in received.iter().enumerate() {
            let v = r.value;
            if v > hi_bar {
                if nhi < f {
                    hi[nhi] = (v, k);
                    nhi += 1;
                } else {
                    hi[hi_min] = (v, k);
                }
                if nhi == f {
                    hi_min = extreme(&hi[..f], |a, b| a < b);
                    hi_bar = hi[hi_min].0;
                }
            }
            if v < lo_bar {
                if nlo < f {
                    lo[nlo] = (v, k);
                    nlo += 1;
                } else {
                    lo[lo_max] = (v, k);
                }
                if nlo == f {
                    lo_max = extreme(&lo[..f], |a, b| a > b);
                    lo_bar = lo[lo_max].0;
                }
            }
        }
        for &(_, k) in hi[..nhi].iter().chain(&lo[..nlo]) {
            d.at[d.len] = k;
            d.len += 1;
        }
        Some(d)
    }

    fn contains(&self, k: usize) -> bool {
        self.at[..self.len].contains(&k)
    }
}

/// The position in `set` of the value that is first by `before` (the last such
/// position among equal values, so that the value received first stays discarded).
fn extreme(set: &[(f64, usize)], before: impl Fn(f64, f64) -> bool) -> usize {
    let mut m = 0;
    for (p, &(v, _)) in set.iter().enumerate().skip(1) {
        if !before(set[m].0, v) {
            m = p;
        }
    }
    m
}

impl Protocol for WMsr {
    fn name(&self) -> &str {
        if self.broadcast.is_some() {
            "et-w-msr"
        } else {
            "w-msr"
        }
    }

    fn select(&self, own: f64, received: &mut [Received], keep: &mut [bool]) {
        if let Some(d) = Discarded::find(self.f, own, received) {
            for (k, slot) in keep.iter_mut().enumerate() {
                *slot = !d.contains(k);
            }
            return;
        }
        let (lo, hi) = trim(self.f, own, received);
        for (k, slot) in keep.iter_mut().enumerate() {
            *slot = (lo..hi).contains(&k);
        }
    }

    fn input(&self, me: Follower, received: &mut [Received], _scratch: &mut Vec<bool>) -> f64 {
        let own = me.own;
        let mut u = 0.0;
        if let Some(d) = Discarded::find(self.f, own, received) {
            for (k, r) in received.iter().enumerate() {
                if !d.contains(k) {
                    u += r.weight * (r.value - own);
                }
            }
        } else {
            let (lo, hi) = trim(self.f, own, received);
            for r in &received[lo..hi] {
                u += r.weight * (r.value - own);
            }
        }
        u + me.pin * (me.leader - own) + me.held
    }

    fn broadcast(&self) -> Option<Broadcast> {
        self.broadcast
    }

    /// One pass over the row for `f = 1` (the common case; [`input_f1`]), and the plain
    /// sum for `f = 0`. Larger `f` returns `None`: the caller gathers the row and
    /// [`Protocol::input`] finds the discarded values with `Discarded::find`.
    fn input_from_row(&self, me: Follower, row: Row<'_>, v: &[f64], share: f64) -> Option<f64> {
        let u = match self.f {
            0 => row_sum(me.own, row, v, share),
            1 => input_f1(me.own, row, v, share),
            _ => return None,
        };
        Some(u + me.pin * (me.leader - me.own) + me.held)
    }

    /// For `f = 1`: the first pass of [`input_f1`] over every row at once
    /// ([`Csr::row_extremes`], eight rows side by side on a large matrix), then each
    /// row's end as `input_f1` has it: the same numbers.
    fn inputs_from_rows(
        &self,
        l: Rows<'_>,
        scratch: &mut Vec<RowExtremes>,
        out: &mut [f64],
    ) -> bool {
        if self.f != 1 {
            return false;
        }
        let n = l.a.n();
        scratch.resize(n, RowExtremes::of_row(0.0, &[], &[], 0, &[], 0.0));
        l.a.row_extremes(l.own, l.v, l.share, scratch);
        for (i, o) in out.iter_mut().enumerate().take(n) {
            let (cols, weights) = l.a.row_parts(i);
            let row = Row {
                cols,
                weights,
                own: i,
            };
            let me = Follower::single(l.own[i], l.pins[i], l.leader);
            let u = finish_f1(me.own, scratch[i], row, l.v, l.share[i]);
            *o = u + me.pin * (me.leader - me.own) + me.held;
        }
        true
    }
}

/// [`WMsr::input_from_row`] for `f = 1`, without a branch per link: the largest value
/// above `own` and the smallest below are kept by selects (the first received among
/// equal ones), and start at `own` with weight 0, so that a side with no value
/// contributes nothing.
fn input_f1(own: f64, row: Row<'_>, v: &[f64], share: f64) -> f64 {
    let e = RowExtremes::of_row(own, row.cols, row.weights, row.own, v, share);
    finish_f1(own, e, row, v, share)
}

/// The end of [`input_f1`] after its first pass: the total less the two discarded
/// terms, or, when those outweigh the kept ones (the subtraction would cancel digits),
/// a second pass that sums the kept terms alone.
fn finish_f1(own: f64, e: RowExtremes, row: Row<'_>, v: &[f64], share: f64) -> f64 {
    let RowExtremes {
        total,
        magnitude,
        hi_v,
        hi_w,
        lo_v,
        lo_w,
    } = e;
    let (cut_hi, cut_lo) = (hi_w * (hi_v - own), lo_w * (lo_v - own));
    let cut_magnitude = cut_hi.abs() + cut_lo.abs();
    if cut_magnitude <= magnitude - cut_magnitude {
        return total - (cut_hi + cut_lo);
    }
    // The discarded ones are the first received at the extremes (the selects above keep
    // the first of equal values).
    let (mut skip_hi, mut skip_lo) = (hi_v > own, lo_v < own);
    let mut kept = 0.0;
    for (&c, &w) in row.cols.iter().zip(row.weights) {
        let c = c as usize;
        if c == row.own {
            continue;
        }
        let r = v[c] + share;
        if skip_hi && r == hi_v {
            skip_hi = false;
        } else if skip_lo && r == lo_v {
            skip_lo = false;
        } else {
            kept += w * (r - own);
        }
    }
    kept
}

/// When an agent broadcasts under event-triggered W-MSR: as soon as
/// `|x_j - xhat_j| >= c0 + c1 exp(-alpha t)`, `xhat_j` its last broadcast value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Broadcast {
    /// Constant part of the threshold.
    pub c0: f64,
    /// Decaying part of the threshold at `t = 0`.
    pub c1: f64,
    /// Decay rate of the threshold, 1/s.
    pub alpha: f64,
}

impl Broadcast {
    /// The threshold at time `t`.
    pub fn threshold(&self, t: f64) -> f64 {
        self.c0 + self.c1 * (-self.alpha * t).exp()
    }

    /// The condition's value `|x - xhat| - threshold(t)`: the agent broadcasts when it
    /// is `>= 0`.
    pub fn condition(&self, t: f64, x: f64, xhat: f64) -> f64 {
        (x - xhat).abs() - self.threshold(t)
    }
}

#[cfg(test)]
#[path = "protocol_tests.rs"]
mod tests;
