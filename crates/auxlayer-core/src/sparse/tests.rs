//! The products against a row at a time and a dense row-major product, bit for bit; the
//! sliced copy's layout; construction.

use super::csr::Csr;
use super::locality::{locality_order, LOCALITY_MIN};
use super::sliced::{Cols, PairOut, Sliced, Values, CHUNK, SLICED_MIN, WINDOW};

fn dense_product(n: usize, d: &[f64], scale: f64, x: &[f64], out: &mut [f64]) {
    for i in 0..n {
        let mut s = 0.0;
        for j in 0..n {
            s += d[i * n + j] * x[j];
        }
        out[i] += scale * s;
    }
}

#[test]
fn products_equal_the_dense_row_major_product_bit_for_bit() {
    for n in [1, 3, 5, 8, 9, 13] {
        let d: Vec<f64> = (0..n * n)
            .map(|k| {
                let (i, j) = (k / n, k % n);
                if (i + 2 * j) % 3 == 0 {
                    0.0
                } else {
                    (i as f64 + 1.0) * 0.3 - (j as f64) * 0.7
                }
            })
            .collect();
        let m = Csr::from_row_major(n, &d);
        let x: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 - 0.4).collect();
        let (mut a, mut b) = (vec![1.0; n], vec![1.0; n]);
        m.mul_add(2.0, &x, &mut a);
        dense_product(n, &d, 2.0, &x, &mut b);
        assert_eq!(a, b, "n = {n}");
        assert_eq!(m.to_row_major(), d);
    }
}

/// A row at a time in ascending column order: the reference for the sliced copy.
fn row_at_a_time(m: &Csr, scale: f64, x: &[f64], out: &mut [f64]) {
    for (i, o) in out.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, v) in m.row(i) {
            s += v * x[j];
        }
        *o += scale * s;
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
    /// The sliced copy (sizes from `SLICED_MIN` up, rows of any length, empty rows,
    /// sizes not a multiple of `CHUNK` or `WINDOW`, entries in double precision or
    /// small integers kept in single precision) gives the numbers of a row at a
    /// time, for one vector and for two, by the code chosen at run time and by the
    /// portable code.
    #[test]
    fn sliced_products_equal_a_row_at_a_time_bit_for_bit(
        n in SLICED_MIN - 3..SLICED_MIN + 300,
        density in 0.0f64..0.2,
        seed in 0u64..1 << 40,
        integers in proptest::bool::ANY,
    ) {
        let mut rng = crate::rng::SplitMix64::new(seed);
        let mut trip = Vec::new();
        for i in 0..n {
            // Some rows empty, some long.
            let p = if i % 17 == 3 { 0.0 } else if i % 29 == 5 { 0.9 } else { density };
            for j in 0..n {
                if rng.next_f64() < p {
                    let v = rng.next_normal();
                    trip.push((i, j, if integers { (4.0 * v).round() } else { v }));
                }
            }
        }
        let m = Csr::from_triplets(n, &trip);
        let x: Vec<f64> = (0..n).map(|_| rng.next_normal()).collect();
        let z: Vec<f64> = (0..n).map(|_| rng.next_normal() * 1e3).collect();
        let start: Vec<f64> = (0..n).map(|_| rng.next_normal()).collect();
        let (mut a, mut b) = (start.clone(), start.clone());
        m.mul_add(-1.5, &x, &mut a);
        row_at_a_time(&m, -1.5, &x, &mut b);
        proptest::prop_assert_eq!(&a, &b);
        let (mut px, mut pz) = (start.clone(), start.clone());
        let (mut rx, mut rz) = (start.clone(), start);
        m.mul_add_pair(&x, &z, &mut Vec::new(), &mut px, &mut pz);
        row_at_a_time(&m, 1.0, &x, &mut rx);
        row_at_a_time(&m, 1.0, &z, &mut rz);
        proptest::prop_assert_eq!(&px, &rx);
        proptest::prop_assert_eq!(&pz, &rz);
        if let Some(sl) = m.sliced.get() {
            proptest::prop_assert!(m.paired.get().unwrap().is_none());
            let single = matches!(sl.val, Values::F32(_));
            proptest::prop_assert!(single == integers || (!integers && m.nnz() == 0));
            // The portable code (on a processor with AVX2 the dispatch never runs it).
            let xz: Vec<[f64; 2]> = x.iter().zip(&z).map(|(&a, &b)| [a, b]).collect();
            let (mut qx, mut qz) = (vec![0.0; n], vec![0.0; n]);
            let c = sl.covered();
            sl.mul_add_pair_portable(&xz, &mut PairOut::Add { x: &mut qx, z: &mut qz });
            let (mut sx, mut sz) = (vec![0.0; n], vec![0.0; n]);
            row_at_a_time(&m, 1.0, &x, &mut sx);
            row_at_a_time(&m, 1.0, &z, &mut sz);
            proptest::prop_assert_eq!(&qx[..c], &sx[..c]);
            proptest::prop_assert_eq!(&qz[..c], &sz[..c]);
            let mut q = vec![0.0; n];
            sl.mul_add_portable(1.0, &x, &mut q, n);
            proptest::prop_assert_eq!(&q[..c], &sx[..c]);
        }
        // Onto bases: the same numbers as a copy and the addition.
        let (bx, bz): (Vec<f64>, Vec<f64>) = (x.iter().map(|v| v * 0.5).collect(), z.clone());
        let (mut ox, mut oz) = (vec![f64::NAN; n], vec![f64::NAN; n]);
        m.mul_pair_onto(&x, &z, &mut Vec::new(), &bx, &bz, &mut ox, &mut oz);
        let (mut cx, mut cz) = (bx.clone(), bz.clone());
        m.mul_add_pair(&x, &z, &mut Vec::new(), &mut cx, &mut cz);
        proptest::prop_assert_eq!(ox, cx);
        proptest::prop_assert_eq!(oz, cz);
    }
}

/// A banded matrix with its rows and columns relabelled at random: the natural
/// order is far from local, the breadth-first one is, and the pair product in it
/// (sums in slot order, put in place afterwards) gives the numbers of a row at a
/// time. A band in its own order keeps the natural order.
#[test]
fn pair_products_in_an_order_of_locality_equal_a_row_at_a_time_bit_for_bit() {
    let n = LOCALITY_MIN + 37;
    let mut rng = crate::rng::SplitMix64::new(11);
    let mut label: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        label.swap(i, (rng.next_f64() * (i + 1) as f64) as usize % (i + 1));
    }
    let band = |relabel: bool, rng: &mut crate::rng::SplitMix64| {
        let mut trip = Vec::new();
        for i in 0..n {
            for j in i.saturating_sub(4)..(i + 5).min(n) {
                if j == i || rng.next_f64() < 0.7 {
                    let (a, b) = if relabel {
                        (label[i], label[j])
                    } else {
                        (i, j)
                    };
                    trip.push((a, b, rng.next_normal()));
                }
            }
        }
        Csr::from_triplets(n, &trip)
    };
    assert!(locality_order(band(false, &mut rng).rows()).is_none());
    let m = band(true, &mut rng);
    let order = locality_order(m.rows()).expect("an order of locality");
    let mut sorted = order.clone();
    sorted.sort_unstable();
    assert_eq!(sorted, (0..n as u32).collect::<Vec<_>>());
    let x: Vec<f64> = (0..n).map(|_| rng.next_normal()).collect();
    let z: Vec<f64> = (0..n).map(|_| rng.next_normal() * 1e3).collect();
    let base: Vec<f64> = (0..n).map(|_| rng.next_normal()).collect();
    let (mut rx, mut rz) = (base.clone(), base.clone());
    row_at_a_time(&m, 1.0, &x, &mut rx);
    row_at_a_time(&m, 1.0, &z, &mut rz);
    let (mut px, mut pz) = (base.clone(), base.clone());
    m.mul_add_pair(&x, &z, &mut Vec::new(), &mut px, &mut pz);
    assert_eq!(px, rx);
    assert_eq!(pz, rz);
    // The portable code, sums in slot order (the dispatch runs the AVX2 code here).
    let sl = m.paired.get().unwrap().as_ref().unwrap();
    let o = sl.order.as_ref().expect("built in the order of locality");
    let xz: Vec<[f64; 2]> = o.iter().map(|&j| [x[j as usize], z[j as usize]]).collect();
    let mut sums = vec![[f64::NAN; 2]; sl.covered()];
    sl.mul_add_pair_portable(&xz, &mut PairOut::Slots(&mut sums));
    for (k, &i) in sl.row.iter().enumerate() {
        let i = i as usize;
        assert_eq!(base[i] + 1.0 * sums[k][0], rx[i]);
        assert_eq!(base[i] + 1.0 * sums[k][1], rz[i]);
    }
    let (mut ox, mut oz) = (vec![f64::NAN; n], vec![f64::NAN; n]);
    m.mul_pair_onto(&x, &z, &mut Vec::new(), &base, &base, &mut ox, &mut oz);
    assert_eq!(ox, rx);
    assert_eq!(oz, rz);
}

/// Above 2^16 rows: 32-bit column indices where a chunk's columns span 2^16 or more
/// (a ring's first chunk reaches its last agent; a relabelled band as numbered),
/// 16-bit offsets from each chunk's base where they do not (the band in its order of
/// locality); products as a row at a time in every case.
#[test]
fn column_indices_of_any_width_give_the_numbers_of_a_row_at_a_time() {
    let n = (1 << 17) + 9;
    let mut rng = crate::rng::SplitMix64::new(5);
    let ring = |i: usize| {
        [
            (i, i, -3.1),
            (i, (i + 1) % n, 1.0),
            (i, (i + n - 1) % n, 1.0),
        ]
    };
    // A symmetric band (a ring with second neighbours) with its agents relabelled at
    // random: far apart as numbered, close in the breadth-first order.
    let mut label: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        label.swap(i, (rng.next_f64() * (i + 1) as f64) as usize % (i + 1));
    }
    let band = |i: usize| {
        [0, 1, 2, n - 1, n - 2].map(|d| {
            (
                label[i],
                label[(i + d) % n],
                if d == 0 { -4.0 } else { 1.0 },
            )
        })
    };
    let cases: [(Vec<_>, bool); 2] = [
        ((0..n).flat_map(ring).collect(), false),
        ((0..n).flat_map(band).collect(), true),
    ];
    let x: Vec<f64> = (0..n).map(|_| rng.next_normal()).collect();
    let z: Vec<f64> = (0..n).map(|_| rng.next_normal()).collect();
    for (trip, reordered) in cases {
        let m = Csr::from_triplets(n, &trip);
        let (mut a, mut rx) = (vec![0.5; n], vec![0.5; n]);
        m.mul_add(1.0, &x, &mut a);
        row_at_a_time(&m, 1.0, &x, &mut rx);
        assert_eq!(a, rx);
        assert!(matches!(m.sliced.get().unwrap().col, Cols::U32(_)));
        let (mut px, mut pz) = (vec![0.5; n], vec![0.5; n]);
        m.mul_add_pair(&x, &z, &mut Vec::new(), &mut px, &mut pz);
        let mut rz = vec![0.5; n];
        row_at_a_time(&m, 1.0, &z, &mut rz);
        assert_eq!(px, rx);
        assert_eq!(pz, rz);
        let ordered = m.paired.get().unwrap().as_ref();
        assert_eq!(ordered.is_some(), reordered);
        let used = ordered.or(m.sliced.get()).unwrap();
        assert_eq!(matches!(used.col, Cols::U16(_)), reordered);
        // The portable code with both outputs (the dispatch runs the AVX2 code here).
        if !reordered {
            let xz: Vec<[f64; 2]> = x.iter().zip(&z).map(|(&a, &b)| [a, b]).collect();
            let (mut ox, mut oz) = (vec![f64::NAN; n], vec![f64::NAN; n]);
            let half = vec![0.5; n];
            let mut out = PairOut::Onto {
                bx: &half,
                bz: &half,
                x: &mut ox,
                z: &mut oz,
            };
            used.mul_add_pair_portable(&xz, &mut out);
            for &i in &used.row {
                let i = i as usize;
                assert_eq!((ox[i], oz[i]), (rx[i], rz[i]));
            }
        }
    }
}

#[test]
fn sliced_copy_pads_every_chunk_to_its_longest_row_and_covers_whole_chunks() {
    let n = 2 * WINDOW + 3;
    let trip: Vec<_> = (0..n)
        .flat_map(|i| (0..=i % 7).map(move |k| (i, (i + k) % n, 1.0 + k as f64)))
        .collect();
    let m = Csr::from_triplets(n, &trip);
    let s = Sliced::new(m.rows(), None);
    assert_eq!(s.covered(), n / CHUNK * CHUNK);
    // Every row appears once; sorted by length within each window.
    let mut rows = s.row.clone();
    rows.sort_unstable();
    assert_eq!(rows, (0..s.covered() as u32).collect::<Vec<_>>());
    for w in s.row.chunks(WINDOW) {
        assert!(w
            .windows(2)
            .all(|p| m.row_len(p[0] as usize) >= m.row_len(p[1] as usize)));
    }
    for (c, slots) in s.row.chunks_exact(CHUNK).enumerate() {
        let width = slots.iter().map(|&i| m.row_len(i as usize)).max().unwrap();
        assert_eq!(s.start[c + 1] - s.start[c], width * CHUNK);
    }
    // The cache is not part of equality.
    let fresh = Csr::from_triplets(n, &trip);
    m.mul_add(1.0, &vec![1.0; n], &mut vec![0.0; n]);
    assert_eq!(m, fresh);
}

#[test]
fn triplets_sum_duplicates_and_transpose() {
    let m = Csr::from_triplets(3, &[(0, 1, 1.0), (0, 1, 2.0), (2, 0, 5.0), (1, 1, 0.0)]);
    assert_eq!(m.nnz(), 2);
    assert_eq!(m.get(0, 1), 3.0);
    let t = m.transpose();
    assert_eq!((t.get(1, 0), t.get(0, 2)), (3.0, 5.0));
    assert!(!m.is_symmetric());
    assert!(m.add(&t).is_symmetric());
}

#[test]
fn diagonal_product() {
    let m = Csr::diagonal(&[1.0, -2.0, 3.0]);
    assert!(m.as_diagonal().is_some());
    let mut out = [1.0; 3];
    m.mul_add(2.0, &[1.0, 1.0, 2.0], &mut out);
    assert_eq!(out, [3.0, -3.0, 13.0]);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
    /// The pass that finds each row's extremes ([`Csr::row_extremes`]) gives, from the
    /// sliced copy and from its portable code, the numbers of a row at a time, bit for
    /// bit: sizes below and above `SLICED_MIN`, empty rows, received values on a coarse
    /// grid so that ties with the own state and between neighbours occur.
    #[test]
    fn row_extremes_equal_a_row_at_a_time_bit_for_bit(
        n in 1usize..SLICED_MIN + 300,
        density in 0.0f64..0.2,
        seed in 0u64..1 << 40,
        integers in proptest::bool::ANY,
    ) {
        use super::extremes::RowExtremes;
        let mut rng = crate::rng::SplitMix64::new(seed);
        let mut trip = Vec::new();
        for i in 0..n {
            let p = if i % 17 == 3 { 0.0 } else if i % 29 == 5 { 0.9 } else { density };
            trip.push((i, i, -3.0));
            for j in 0..n {
                if j != i && rng.next_f64() < p {
                    let w = rng.next_f64() + 0.25;
                    trip.push((i, j, if integers { 1.0 } else { w }));
                }
            }
        }
        let m = Csr::from_triplets(n, &trip);
        let grid = |r: &mut crate::rng::SplitMix64| (4.0 * r.next_normal()).round() * 0.5;
        let v: Vec<f64> = (0..n).map(|_| grid(&mut rng)).collect();
        let own: Vec<f64> = (0..n).map(|_| grid(&mut rng)).collect();
        let share: Vec<f64> = (0..n).map(|k| if k % 3 == 0 { 0.0 } else { 0.25 }).collect();
        let start = RowExtremes::of_row(0.0, &[], &[], 0, &[], 0.0);
        let mut got = vec![start; n];
        m.row_extremes(&own, &v, &share, &mut got);
        let want: Vec<RowExtremes> = (0..n)
            .map(|i| {
                let (c, w) = m.row_parts(i);
                RowExtremes::of_row(own[i], c, w, i, &v, share[i])
            })
            .collect();
        let bits = |e: &RowExtremes| {
            [e.total, e.magnitude, e.hi_v, e.hi_w, e.lo_v, e.lo_w].map(f64::to_bits)
        };
        for i in 0..n {
            proptest::prop_assert_eq!(bits(&got[i]), bits(&want[i]), "row {}", i);
        }
        if let Some(sl) = m.sliced.get() {
            let mut portable = vec![start; n];
            sl.row_extremes_portable(&own, &v, &share, &mut portable, n);
            for &i in &sl.row {
                let i = i as usize;
                proptest::prop_assert_eq!(bits(&portable[i]), bits(&want[i]), "row {}", i);
            }
        }
    }
}
