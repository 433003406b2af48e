//! The protocols' unit tests: W-MSR's trimming on hand-made neighbourhoods, its
//! one-pass, partition and row paths against each other and against sorting, and the
//! auxiliary and plain laws per follower.

use super::*;

fn rx(values: &[f64]) -> Vec<Received> {
    values
        .iter()
        .enumerate()
        .map(|(k, &value)| Received {
            from: k as u32,
            weight: 1.0,
            value,
        })
        .collect()
}

fn kept(f: usize, own: f64, values: &[f64]) -> Vec<f64> {
    let mut r = rx(values);
    let mut keep = vec![false; r.len()];
    WMsr { f, broadcast: None }.select(own, &mut r, &mut keep);
    let mut v: Vec<f64> = r
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(r, _)| r.value)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

#[test]
fn w_msr_trims_the_f_extremes_on_each_side_of_its_own_value() {
    assert_eq!(
        kept(1, 0.0, &[3.0, -1.0, 2.0, -4.0, 1.0]),
        vec![-1.0, 1.0, 2.0]
    );
    assert_eq!(kept(2, 0.0, &[3.0, -1.0, 2.0, -4.0, 1.0]), vec![1.0]);
}

#[test]
fn w_msr_discards_all_of_one_side_when_it_holds_fewer_than_f() {
    // Above 0: only 5 (fewer than f = 2): discarded. Below: -1, -2, -3: -3, -2 go.
    assert_eq!(kept(2, 0.0, &[5.0, -1.0, -2.0, -3.0]), vec![-1.0]);
}

#[test]
fn w_msr_keeps_ties_with_its_own_value() {
    assert_eq!(kept(1, 2.0, &[2.0, 2.0, 2.0]), vec![2.0, 2.0, 2.0]);
    assert_eq!(kept(1, 2.0, &[2.0, 9.0, 2.0, -9.0]), vec![2.0, 2.0]);
    assert_eq!(kept(5, 2.0, &[2.0, 9.0]), vec![2.0]);
}

#[test]
fn w_msr_input_sums_the_kept_links_and_the_trusted_leader() {
    let p = WMsr {
        f: 1,
        broadcast: None,
    };
    let mut r = rx(&[10.0, 1.0, 0.5]);
    // own 0: above are 10, 1, 0.5 -> the largest (10) goes; kept 1, 0.5.
    let u = p.input(Follower::single(0.0, 2.0, 3.0), &mut r, &mut Vec::new());
    assert_eq!(u, 0.5 + 1.0 + 2.0 * 3.0);
    // The default `input` (through `select`) agrees with the sorted fast path.
    let mut r2 = rx(&[10.0, 1.0, 0.5]);
    let mut keep = Vec::new();
    keep.resize(3, true);
    p.select(0.0, &mut r2, &mut keep);
    let slow: f64 = r2
        .iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(r, _)| r.value)
        .sum();
    assert_eq!(slow + 6.0, u);
}

/// The O(d) trimming keeps the same multiset as sorting and cutting, on seeded
/// random neighbourhoods with ties.
#[test]
fn trimming_in_linear_time_keeps_what_sorting_keeps() {
    let mut rng = crate::rng::SplitMix64::new(7);
    for _ in 0..2000 {
        let d = (rng.next_u64() % 12) as usize;
        let f = (rng.next_u64() % 4) as usize;
        let vals: Vec<f64> = (0..d).map(|_| (rng.next_u64() % 7) as f64 - 3.0).collect();
        let own = (rng.next_u64() % 7) as f64 - 3.0;
        let mut a = rx(&vals);
        let (lo, hi) = trim(f, own, &mut a);
        let mut fast: Vec<f64> = a[lo..hi].iter().map(|r| r.value).collect();
        fast.sort_by(f64::total_cmp);
        let mut b = rx(&vals);
        sort_received(&mut b);
        let (lo, hi) = WMsr::kept_range(f, own, &b);
        let slow: Vec<f64> = b[lo..hi].iter().map(|r| r.value).collect();
        assert_eq!(fast, slow, "f = {f}, own = {own}, values {vals:?}");
    }
}

/// The one-pass search discards the same multiset as sorting and cutting, on seeded
/// random neighbourhoods with ties, and the input it gives equals the partitioned
/// one's up to the order of the sum.
#[test]
fn the_one_pass_discard_keeps_what_sorting_keeps() {
    let mut rng = crate::rng::SplitMix64::new(11);
    for _ in 0..4000 {
        let d = (rng.next_u64() % 14) as usize;
        let f = (rng.next_u64() % (STREAM_MAX_F as u64 + 1)) as usize;
        let vals: Vec<f64> = (0..d).map(|_| (rng.next_u64() % 7) as f64 - 3.0).collect();
        let own = (rng.next_u64() % 7) as f64 - 3.0;
        let a = rx(&vals);
        let disc = Discarded::find(f, own, &a).expect("f <= STREAM_MAX_F");
        let mut fast: Vec<f64> = (0..d)
            .filter(|&k| !disc.contains(k))
            .map(|k| vals[k])
            .collect();
        fast.sort_by(f64::total_cmp);
        let mut b = rx(&vals);
        sort_received(&mut b);
        let (lo, hi) = WMsr::kept_range(f, own, &b);
        let slow: Vec<f64> = b[lo..hi].iter().map(|r| r.value).collect();
        assert_eq!(fast, slow, "f = {f}, own = {own}, values {vals:?}");
        // Both sides of the input agree.
        let p = WMsr { f, broadcast: None };
        let u = p.input(
            Follower::single(own, 1.0, 0.5),
            &mut rx(&vals),
            &mut Vec::new(),
        );
        let want: f64 = slow.iter().map(|v| v - own).sum::<f64>() + (0.5 - own);
        assert!(
            (u - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "{u} vs {want}"
        );
    }
    // Above STREAM_MAX_F the partition decides.
    assert!(Discarded::find(STREAM_MAX_F + 1, 0.0, &rx(&[1.0])).is_none());
}

/// A huge attacked value is discarded without cancelling the digits of the others.
#[test]
fn a_huge_discarded_value_leaves_the_kept_sum_exact() {
    let p = WMsr {
        f: 1,
        broadcast: None,
    };
    let u = p.input(
        Follower::single(0.0, 0.0, 0.0),
        &mut rx(&[1e300, 0.1, 0.2]),
        &mut Vec::new(),
    );
    assert_eq!(u, 0.1 + 0.2);
}

/// Reading the row directly gives what gathering and `input` give, up to the order
/// of the sum, on seeded random rows with ties, a self entry, a share and huge
/// attacked values (the second pass).
#[test]
fn input_from_a_row_equals_input_on_the_gathered_values() {
    let mut rng = crate::rng::SplitMix64::new(5);
    for case in 0..4000 {
        let n = 1 + (rng.next_u64() % 14) as usize;
        let i = (rng.next_u64() % n as u64) as usize;
        let f = (rng.next_u64() % (STREAM_MAX_F as u64 + 1)) as usize;
        let cols: Vec<u32> = (0..n as u32).filter(|_| rng.next_u64() % 3 != 0).collect();
        let weights: Vec<f64> = cols
            .iter()
            .map(|_| 0.5 + (rng.next_u64() % 3) as f64)
            .collect();
        let mut v: Vec<f64> = (0..n).map(|_| (rng.next_u64() % 7) as f64 - 3.0).collect();
        if case % 5 == 0 {
            v[(rng.next_u64() % n as u64) as usize] = 1e12;
        }
        let share = if case % 2 == 0 { 0.25 } else { 0.0 };
        let own = v[i];
        let p = WMsr { f, broadcast: None };
        let row = Row {
            cols: &cols,
            weights: &weights,
            own: i,
        };
        let Some(fast) = p.input_from_row(Follower::single(own, 1.0, 2.0), row, &v, share) else {
            assert!(f >= 2, "f = {f} has a row path");
            continue;
        };
        let mut gathered: Vec<Received> = cols
            .iter()
            .zip(&weights)
            .filter(|(&c, _)| c as usize != i)
            .map(|(&c, &w)| Received {
                from: c,
                weight: w,
                value: v[c as usize] + share,
            })
            .collect();
        let slow = p.input(
            Follower::single(own, 1.0, 2.0),
            &mut gathered,
            &mut Vec::new(),
        );
        let scale: f64 = 1.0
            + cols
                .iter()
                .zip(&weights)
                .filter(|(&c, _)| c as usize != i)
                .map(|(&c, &w)| (w * (v[c as usize] + share - own)).abs())
                .filter(|t| *t < 1e9)
                .sum::<f64>();
        assert!(
            (fast - slow).abs() <= 1e-12 * scale,
            "case {case}: {fast} vs {slow}"
        );
    }
    let row = Row {
        cols: &[0],
        weights: &[1.0],
        own: 0,
    };
    assert!(WMsr {
        f: STREAM_MAX_F + 1,
        broadcast: None
    }
    .input_from_row(Follower::single(0.0, 0.0, 0.0), row, &[0.0], 0.0)
    .is_none());
}

#[test]
fn plain_uses_every_value() {
    let mut r = rx(&[10.0, 1.0, 0.5]);
    let u = Plain.input(Follower::single(1.0, 1.0, 0.0), &mut r, &mut Vec::new());
    assert_eq!(u, 9.0 + 0.0 - 0.5 - 1.0);
}

/// The auxiliary law as a follower sees it: every link used, plus the held term; it
/// is row `i` of `A x + beta K zbar + B x0` (the paper's ring of five, the mirror
/// design), gathered or read from the row, and `Plain` with `held = 0`.
#[test]
fn the_auxiliary_law_per_follower_is_the_row_of_the_aggregated_law() {
    let l = [
        [3., -1., -1., 0., -1.],
        [-1., 2., -1., 0., 0.],
        [-1., -1., 3., -1., 0.],
        [0., 0., -1., 1., 0.],
        [-1., 0., 0., 0., 1.],
    ];
    let b = [1., 0., 0., 0., 0.];
    let mut dense = Vec::new();
    for (i, row) in l.iter().enumerate() {
        for (j, &lij) in row.iter().enumerate() {
            dense.push(-lij - if i == j { b[i] } else { 0.0 });
        }
    }
    let a = crate::Csr::from_row_major(5, &dense);
    let (beta, x0) = (1.5, 2.0);
    let law = crate::ConsensusLaw::new(a.clone(), a.clone(), a.clone(), a, b.to_vec(), beta, x0);
    let x = [0.3, -1.0, 2.5, 4.0, -0.5];
    let zbar = [0.1, 0.2, -0.7, 1.0, 0.0];
    let mut cx = [0.0; 5];
    law.held_physical(&zbar, &mut cx);
    assert!(Auxiliary.auxiliary_layer() && Auxiliary.aggregated());
    assert!(!Plain.auxiliary_layer() && Plain.aggregated());
    for i in 0..5 {
        let want = law.physical_input(i, &x, cx[i]);
        let me = Follower {
            own: x[i],
            pin: b[i],
            leader: x0,
            held: cx[i] - b[i] * x0,
        };
        let mut received: Vec<Received> = law
            .a
            .row(i)
            .filter(|&(j, _)| j != i)
            .map(|(j, w)| Received {
                from: j as u32,
                weight: w,
                value: x[j],
            })
            .collect();
        let gathered = Auxiliary.input(me, &mut received, &mut Vec::new());
        assert!(
            (gathered - want).abs() < 1e-12,
            "agent {i}: {gathered} vs {want}"
        );
        let (cols, weights) = law.a.row_parts(i);
        let row = Row {
            cols,
            weights,
            own: i,
        };
        let direct = Auxiliary.input_from_row(me, row, &x, 0.0).unwrap();
        assert!(
            (direct - want).abs() < 1e-12,
            "agent {i}: {direct} vs {want}"
        );
        let plain = Plain.input(Follower { held: 0.0, ..me }, &mut received, &mut Vec::new());
        assert_eq!(plain + me.held, gathered);
    }
}

#[test]
fn broadcast_threshold_decays_to_c0() {
    let b = Broadcast {
        c0: 0.001,
        c1: 0.5,
        alpha: 0.5,
    };
    assert_eq!(b.threshold(0.0), 0.501);
    assert!((b.threshold(100.0) - 0.001).abs() < 1e-12);
    assert!(b.condition(0.0, 0.6, 0.0) > 0.0);
    assert!(b.condition(0.0, 0.4, 0.0) < 0.0);
}
