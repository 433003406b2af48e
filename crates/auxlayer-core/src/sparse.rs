//! Compressed sparse rows: the one matrix type of the agent core.
//!
//! Products sum each row's entries in ascending column order, which is the order a dense
//! row-major product uses (its zero terms add nothing), so the results do not depend on
//! the storage. Matrices up to [`SMALL`] x [`SMALL`] also keep their entries row-major
//! for an unrolled product, and a diagonal matrix is multiplied as one. Larger matrices
//! are multiplied from a sliced copy (`Sliced`, built on the first product), whose rows
//! are summed side by side; pair products of large matrices read their vectors in an
//! order of locality (`locality_order`).

use std::sync::OnceLock;

/// Size up to which a fully unrolled product is used.
pub const SMALL: usize = 8;

/// Rows per chunk of the sliced copy (summed side by side).
const CHUNK: usize = 8;
/// Rows sorted by length together before they are cut into chunks.
const WINDOW: usize = 64;
/// Smallest size multiplied from the sliced copy.
const SLICED_MIN: usize = 2 * WINDOW;

/// A square sparse matrix in compressed sparse rows.
#[derive(Debug, Clone)]
pub struct Csr {
    n: usize,
    row_start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
    /// Column-major entries, for `n <= SMALL` (see [`Csr::mul_add_sized`]).
    small: Option<Vec<f64>>,
    /// The diagonal, when every other entry is zero.
    diagonal: Option<Vec<f64>>,
    /// The sliced copy for products, for `n >= SLICED_MIN` (built on first use).
    sliced: OnceLock<Sliced>,
    /// The sliced copy for pair products in an order of locality, when that helps
    /// (decided on first use; `None`: pair products use `sliced`).
    paired: OnceLock<Option<Sliced>>,
}

impl PartialEq for Csr {
    /// The same matrix (the caches are not compared).
    fn eq(&self, other: &Self) -> bool {
        self.n == other.n
            && self.row_start == other.row_start
            && self.col == other.col
            && self.val == other.val
    }
}

/// A sliced copy of a large matrix for its products (the SELL-C-sigma layout): the rows,
/// sorted by length within windows of `WINDOW` rows, are cut into chunks of `CHUNK`
/// rows; a chunk stores its rows' `k`-th entries together, `k = 0 .. width` (its longest
/// row), the shorter rows padded with zeros in their own column. A product sums the rows
/// of a chunk side by side: each row's sum is still taken over its entries in ascending
/// column order, then the padding's exact zeros (`0 x_i`), so the numbers are those of a
/// row at a time; but the chunk's sums are independent chains of additions the processor
/// overlaps, and the loop over a chunk has one length for its rows instead of a
/// mispredicted end per row. Measured on a random geometric graph of 10^4 agents, mean
/// degree 20 (`BENCHMARKS.md`): 1.4x faster than a row at a time with chunks of four
/// rows. Chunks of eight rows keep four independent `[x, z]` sums in flight in the AVX2
/// pair product; compiled from the portable code they were slower (the compiler put
/// shuffles into every chain), hence the hand-written AVX2 kernel.
#[derive(Debug, Clone)]
struct Sliced {
    /// The row of each slot `chunk * CHUNK + r`.
    row: Vec<u32>,
    /// The rows in no chunk (fewer than `CHUNK`), multiplied one at a time.
    rest: Vec<u32>,
    /// For pair products: the vectors' entries in this order (position `q` holds entry
    /// `order[q]`), which the column indices refer to. `None`: the natural order.
    order: Option<Vec<u32>>,
    /// With an order: the slot of each row (`u32::MAX` for the rows in `rest`).
    slot_of: Vec<u32>,
    /// Each chunk's column indices are offsets from its entry here.
    base: Vec<u32>,
    /// Offset of each chunk's entries (one more than the chunks).
    start: Vec<usize>,
    col: Cols,
    val: Values,
}

/// The column indices of the sliced copy, as offsets from their chunk's base: 16 bits
/// wide when every chunk's columns span less than 2^16 (a shorter stream for a product
/// to read), else 32.
#[derive(Debug, Clone)]
enum Cols {
    U16(Vec<u16>),
    U32(Vec<u32>),
}

/// A column index of the sliced copy.
trait Index: Copy {
    fn at(self) -> usize;
}

impl Index for u16 {
    #[inline(always)]
    fn at(self) -> usize {
        usize::from(self)
    }
}

impl Index for u32 {
    #[inline(always)]
    fn at(self) -> usize {
        self as usize
    }
}

/// The entries of the sliced copy: in single precision when every entry is a single
/// precision number (the graph designs' small integers are), which makes the stream read
/// by a product a third shorter. The conversion back to `f64` is exact, so the products'
/// numbers do not change.
#[derive(Debug, Clone)]
enum Values {
    F64(Vec<f64>),
    F32(Vec<f32>),
}

impl Sliced {
    /// The sliced copy of `m`, its rows taken in `order` and its column indices
    /// referring to positions in it (`None`: the natural order).
    fn new(m: &Csr, order: Option<Vec<u32>>) -> Self {
        let chunks = m.n / CHUNK;
        let covered = chunks * CHUNK;
        let seq: Vec<u32> = order.clone().unwrap_or_else(|| (0..m.n as u32).collect());
        let mut pos = Vec::new();
        if let Some(o) = &order {
            pos = vec![0u32; m.n];
            for (q, &i) in o.iter().enumerate() {
                pos[i as usize] = q as u32;
            }
        }
        let at = |j: u32| if pos.is_empty() { j } else { pos[j as usize] };
        let rest = seq[covered..].to_vec();
        let mut row = seq[..covered].to_vec();
        for w in row.chunks_mut(WINDOW) {
            w.sort_by_key(|&i| std::cmp::Reverse(m.row_len(i as usize)));
        }
        let mut start = Vec::with_capacity(chunks + 1);
        start.push(0);
        let mut col = Vec::with_capacity(m.nnz() + m.nnz() / 8);
        let mut val = Vec::with_capacity(m.nnz() + m.nnz() / 8);
        for slots in row.chunks_exact(CHUNK) {
            let width = slots
                .iter()
                .map(|&i| m.row_len(i as usize))
                .max()
                .unwrap_or(0);
            for k in 0..width {
                for &i in slots {
                    let i = i as usize;
                    let e = m.row_start[i] + k;
                    if e < m.row_start[i + 1] {
                        col.push(at(m.col[e]));
                        val.push(m.val[e]);
                    } else {
                        col.push(at(i as u32));
                        val.push(0.0);
                    }
                }
            }
            start.push(col.len());
        }
        // 16-bit indices from each chunk's smallest column when every chunk's columns
        // span less than 2^16 (always up to 2^16 rows; in an order of locality too).
        let bases: Vec<u32> = start
            .windows(2)
            .map(|w| col[w[0]..w[1]].iter().copied().min().unwrap_or(0))
            .collect();
        let narrow = start.windows(2).zip(&bases).all(|(w, &b)| {
            col[w[0]..w[1]]
                .iter()
                .all(|&j| j - b <= u32::from(u16::MAX))
        });
        let (col, base) = if narrow {
            let mut idx = Vec::with_capacity(col.len());
            for (w, &b) in start.windows(2).zip(&bases) {
                idx.extend(col[w[0]..w[1]].iter().map(|&j| (j - b) as u16));
            }
            (Cols::U16(idx), bases)
        } else {
            (Cols::U32(col), vec![0; chunks])
        };
        // (Single precision only for normal numbers and zeros: a subnormal f32 would be
        // flushed where denormals are treated as zero.)
        let single = |v: f64| f64::from(v as f32) == v && (v == 0.0 || (v as f32).is_normal());
        let val = if val.iter().all(|&v| single(v)) {
            Values::F32(val.iter().map(|&v| v as f32).collect())
        } else {
            Values::F64(val)
        };
        let mut slot_of = Vec::new();
        if order.is_some() {
            slot_of = vec![u32::MAX; m.n];
            for (k, &i) in row.iter().enumerate() {
                slot_of[i as usize] = k as u32;
            }
        }
        Sliced {
            row,
            rest,
            order,
            slot_of,
            base,
            start,
            col,
            val,
        }
    }

    /// Rows in chunks.
    fn covered(&self) -> usize {
        self.row.len()
    }

    /// `out[i] += scale * (row i) . x` for the covered rows.
    #[inline]
    fn mul_add(&self, scale: f64, x: &[f64], out: &mut [f64], n: usize) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked above).
            unsafe { self.mul_add_avx2(scale, x, out, n) };
            return;
        }
        self.mul_add_portable(scale, x, out, n);
    }

    /// [`Sliced::mul_add_portable`] compiled for AVX2's wider registers (the same
    /// operations in the same order, without fused multiply-adds: the same numbers).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn mul_add_avx2(&self, scale: f64, x: &[f64], out: &mut [f64], n: usize) {
        self.mul_add_portable(scale, x, out, n);
    }

    #[inline(always)]
    fn mul_add_portable(&self, scale: f64, x: &[f64], out: &mut [f64], n: usize) {
        match (&self.val, &self.col) {
            (Values::F64(v), Cols::U16(c)) => self.mul_add_with(v, c, scale, x, out, n),
            (Values::F64(v), Cols::U32(c)) => self.mul_add_with(v, c, scale, x, out, n),
            (Values::F32(v), Cols::U16(c)) => self.mul_add_with(v, c, scale, x, out, n),
            (Values::F32(v), Cols::U32(c)) => self.mul_add_with(v, c, scale, x, out, n),
        }
    }

    #[inline(always)]
    fn mul_add_with<V: Copy + Into<f64>, C: Index>(
        &self,
        val: &[V],
        col: &[C],
        scale: f64,
        x: &[f64],
        out: &mut [f64],
        n: usize,
    ) {
        let (x, out) = (&x[..n], &mut out[..n]);
        for (c, slots) in self.row.chunks_exact(CHUNK).enumerate() {
            let (a, b) = (self.start[c], self.start[c + 1]);
            let (col, val) = (&col[a..b], &val[a..b]);
            let x = &x[self.base[c] as usize..];
            let mut s = [0.0; CHUNK];
            for (cs, vs) in col.chunks_exact(CHUNK).zip(val.chunks_exact(CHUNK)) {
                for r in 0..CHUNK {
                    // SAFETY: every column (the chunk's base plus the offset) is below n
                    // (asserted when the matrix is built, `from_triplets`; padding uses
                    // the row's own index), and `x` (from the chunk's base) holds entries
                    // base .. n (sliced above).
                    s[r] += vs[r].into() * unsafe { *x.get_unchecked(cs[r].at()) };
                }
            }
            for (r, &i) in slots.iter().enumerate() {
                out[i as usize] += scale * s[r];
            }
        }
    }

    /// The sums `(row i) . x` and `(row i) . z` of the covered rows, put into `out`; `xz`
    /// holds `[x_j, z_j]` at the positions the column indices refer to (entry `j` at
    /// position `j`, or at its position in the order of locality).
    #[inline]
    fn mul_add_pair(&self, xz: &[[f64; 2]], out: &mut PairOut<'_>) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked above).
            unsafe { self.mul_add_pair_avx2(xz, out) };
            return;
        }
        self.mul_add_pair_portable(xz, out);
    }

    /// [`Sliced::mul_add_pair_portable`] written with AVX2 operations: a chunk's eight
    /// rows are four registers of `[x, z]` sums (two rows each), every entry's value is
    /// multiplied with the `[x_j, z_j]` pair of its column and added in the rows' order,
    /// without fused multiply-adds, so the numbers are those of the portable code. The
    /// four sums are independent chains, which the compiler's own vectorisation of the
    /// portable code did not give (it interleaved shuffles into each chain).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn mul_add_pair_avx2(&self, xz: &[[f64; 2]], out: &mut PairOut<'_>) {
        match (&self.val, &self.col) {
            (Values::F64(v), Cols::U16(c)) => {
                self.pair_avx2::<false, _>(v.as_ptr().cast(), c, xz, out)
            }
            (Values::F64(v), Cols::U32(c)) => {
                self.pair_avx2::<false, _>(v.as_ptr().cast(), c, xz, out)
            }
            (Values::F32(v), Cols::U16(c)) => {
                self.pair_avx2::<true, _>(v.as_ptr().cast(), c, xz, out)
            }
            (Values::F32(v), Cols::U32(c)) => {
                self.pair_avx2::<true, _>(v.as_ptr().cast(), c, xz, out)
            }
        }
    }

    /// The AVX2 pair product over the entries at `val` (`f32` when `SINGLE`, else
    /// `f64`, one per column index).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn pair_avx2<const SINGLE: bool, C: Index>(
        &self,
        val: *const u8,
        col: &[C],
        xz: &[[f64; 2]],
        out: &mut PairOut<'_>,
    ) {
        use std::arch::x86_64::*;
        const _: () = assert!(CHUNK == 8, "four registers of two rows");
        let n = self.row.len() + self.rest.len();
        assert!(xz.len() >= n && out.fits(n, self.row.len()));
        let p = xz.as_ptr().cast::<f64>();
        for (c, slots) in self.row.chunks_exact(CHUNK).enumerate() {
            let (a, b) = (self.start[c], self.start[c + 1]);
            let col = &col[a..b];
            let pc = p.add(2 * self.base[c] as usize);
            let mut acc = [_mm256_setzero_pd(); 4];
            let mut k = 0;
            while k < col.len() {
                // SAFETY: `k + CHUNK <= col.len()` (chunks hold whole groups of CHUNK
                // entries), the values have as many entries as the column indices,
                // every column (the chunk's base plus the offset) is below n (asserted
                // when the matrix is built, `from_triplets`; padding uses the row's own
                // index) and `xz` has n pairs (asserted).
                let e = a + k;
                let cs = col.as_ptr().add(k);
                let (v0, v1) = if SINGLE {
                    let v = val.cast::<f32>().add(e);
                    (
                        _mm256_cvtps_pd(_mm_loadu_ps(v)),
                        _mm256_cvtps_pd(_mm_loadu_ps(v.add(4))),
                    )
                } else {
                    let v = val.cast::<f64>().add(e);
                    (_mm256_loadu_pd(v), _mm256_loadu_pd(v.add(4)))
                };
                let vv = [
                    _mm256_permute4x64_pd::<0b01_01_00_00>(v0),
                    _mm256_permute4x64_pd::<0b11_11_10_10>(v0),
                    _mm256_permute4x64_pd::<0b01_01_00_00>(v1),
                    _mm256_permute4x64_pd::<0b11_11_10_10>(v1),
                ];
                for (q, (s, v)) in acc.iter_mut().zip(vv).enumerate() {
                    let lo = _mm_loadu_pd(pc.add(2 * (*cs.add(2 * q)).at()));
                    let hi = _mm_loadu_pd(pc.add(2 * (*cs.add(2 * q + 1)).at()));
                    let pair = _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(lo), hi);
                    *s = _mm256_add_pd(*s, _mm256_mul_pd(v, pair));
                }
                k += CHUNK;
            }
            let mut sums = [[0.0f64; 2]; CHUNK];
            for (q, s) in acc.iter().enumerate() {
                _mm256_storeu_pd(sums.as_mut_ptr().add(2 * q).cast::<f64>(), *s);
            }
            for (r, (&i, sum)) in slots.iter().zip(sums).enumerate() {
                out.put(c * CHUNK + r, i as usize, sum);
            }
        }
    }

    #[inline(always)]
    fn mul_add_pair_portable(&self, xz: &[[f64; 2]], out: &mut PairOut<'_>) {
        match (&self.val, &self.col) {
            (Values::F64(v), Cols::U16(c)) => self.mul_add_pair_with(v, c, xz, out),
            (Values::F64(v), Cols::U32(c)) => self.mul_add_pair_with(v, c, xz, out),
            (Values::F32(v), Cols::U16(c)) => self.mul_add_pair_with(v, c, xz, out),
            (Values::F32(v), Cols::U32(c)) => self.mul_add_pair_with(v, c, xz, out),
        }
    }

    #[inline(always)]
    fn mul_add_pair_with<V: Copy + Into<f64>, C: Index>(
        &self,
        val: &[V],
        col: &[C],
        xz: &[[f64; 2]],
        out: &mut PairOut<'_>,
    ) {
        let n = self.row.len() + self.rest.len();
        assert!(xz.len() >= n && out.fits(n, self.row.len()));
        for (c, slots) in self.row.chunks_exact(CHUNK).enumerate() {
            let (a, b) = (self.start[c], self.start[c + 1]);
            let (col, val) = (&col[a..b], &val[a..b]);
            let xz = &xz[self.base[c] as usize..];
            let mut s = [[0.0; 2]; CHUNK];
            for (cs, vs) in col.chunks_exact(CHUNK).zip(val.chunks_exact(CHUNK)) {
                for r in 0..CHUNK {
                    // SAFETY: every column (the chunk's base plus the offset) is below n
                    // (asserted when the matrix is built, `from_triplets`; padding uses
                    // the row's own index), and `xz` (from the chunk's base) holds pairs
                    // base .. n (n asserted above).
                    let p = unsafe { xz.get_unchecked(cs[r].at()) };
                    let v: f64 = vs[r].into();
                    s[r][0] += v * p[0];
                    s[r][1] += v * p[1];
                }
            }
            for (r, (&i, sum)) in slots.iter().zip(s).enumerate() {
                out.put(c * CHUNK + r, i as usize, sum);
            }
        }
    }
}

/// Where the row sums of a pair product go.
enum PairOut<'a> {
    /// `x[i] += sum_x`, `z[i] += sum_z` for row `i`.
    Add { x: &'a mut [f64], z: &'a mut [f64] },
    /// `x[i] = bx[i] + sum_x`, `z[i] = bz[i] + sum_z` for row `i`.
    Onto {
        bx: &'a [f64],
        bz: &'a [f64],
        x: &'a mut [f64],
        z: &'a mut [f64],
    },
    /// The sums of each slot in slot order (written one after the other, where the rows
    /// of an order of locality are scattered).
    Slots(&'a mut [[f64; 2]]),
}

impl PairOut<'_> {
    /// Whether rows `0 .. n` (or `slots` slots) fit.
    fn fits(&self, n: usize, slots: usize) -> bool {
        match self {
            PairOut::Add { x, z } => x.len() >= n && z.len() >= n,
            PairOut::Onto { bx, bz, x, z } => [bx.len(), bz.len(), x.len(), z.len()]
                .iter()
                .all(|&l| l >= n),
            PairOut::Slots(s) => s.len() >= slots,
        }
    }

    #[inline(always)]
    fn put(&mut self, slot: usize, row: usize, s: [f64; 2]) {
        match self {
            PairOut::Add { x, z } => {
                x[row] += 1.0 * s[0];
                z[row] += 1.0 * s[1];
            }
            PairOut::Onto { bx, bz, x, z } => {
                x[row] = bx[row] + 1.0 * s[0];
                z[row] = bz[row] + 1.0 * s[1];
            }
            PairOut::Slots(out) => out[slot] = s,
        }
    }
}

/// Smallest size for which pair products read their vectors in an order of locality
/// (`[x_j, z_j]` pairs of 512 KiB and more).
const LOCALITY_MIN: usize = 1 << 15;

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
fn locality_order(m: &Csr) -> Option<Vec<u32>> {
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

impl Csr {
    /// An `n x n` matrix from `(row, column, value)` triplets (0-based; duplicates are
    /// summed; exact zeros are dropped).
    ///
    /// # Panics
    /// If a row or column is not below `n` (the products read the vectors without
    /// bounds checks, relying on this), or `n` exceeds `u32::MAX`.
    pub fn from_triplets(n: usize, triplets: &[(usize, usize, f64)]) -> Self {
        assert!(u32::try_from(n).is_ok(), "at most u32::MAX rows");
        assert!(
            triplets.iter().all(|&(i, j, _)| i < n && j < n),
            "every triplet lies within the {n} x {n} matrix"
        );
        let mut t: Vec<(usize, usize, f64)> = triplets.to_vec();
        t.sort_by_key(|e| (e.0, e.1));
        let mut rows: Vec<(usize, usize, f64)> = Vec::with_capacity(t.len());
        for (i, j, v) in t {
            match rows.last_mut() {
                Some(last) if last.0 == i && last.1 == j => last.2 += v,
                _ => rows.push((i, j, v)),
            }
        }
        rows.retain(|e| e.2 != 0.0);
        let mut row_start = vec![0usize; n + 1];
        for &(i, _, _) in &rows {
            row_start[i + 1] += 1;
        }
        for i in 0..n {
            row_start[i + 1] += row_start[i];
        }
        let col = rows.iter().map(|e| e.1 as u32).collect();
        let val = rows.iter().map(|e| e.2).collect();
        Self::assemble(n, row_start, col, val)
    }

    /// A matrix from a row-major dense array (small, hand-written designs).
    pub fn from_row_major(n: usize, data: &[f64]) -> Self {
        let mut trip = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let v = data[i * n + j];
                if v != 0.0 {
                    trip.push((i, j, v));
                }
            }
        }
        Self::from_triplets(n, &trip)
    }

    /// A diagonal matrix.
    pub fn diagonal(d: &[f64]) -> Self {
        let trip: Vec<_> = d.iter().enumerate().map(|(i, &v)| (i, i, v)).collect();
        Self::from_triplets(d.len(), &trip)
    }

    fn assemble(n: usize, row_start: Vec<usize>, col: Vec<u32>, val: Vec<f64>) -> Self {
        let mut m = Csr {
            n,
            row_start,
            col,
            val,
            small: None,
            diagonal: None,
            sliced: OnceLock::new(),
            paired: OnceLock::new(),
        };
        let is_diagonal = (0..n).all(|i| m.row(i).all(|(j, _)| j == i));
        if is_diagonal {
            m.diagonal = Some((0..n).map(|i| m.get(i, i)).collect());
        }
        if n <= SMALL {
            let mut d = vec![0.0; n * n];
            for i in 0..n {
                for (j, v) in m.row(i) {
                    d[j * n + i] = v;
                }
            }
            m.small = Some(d);
        }
        m
    }

    /// Size.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.val.len()
    }

    /// The entries of row `i`: `(column, value)`, columns ascending.
    #[inline]
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (a, b) = (self.row_start[i], self.row_start[i + 1]);
        self.col[a..b]
            .iter()
            .zip(&self.val[a..b])
            .map(|(&c, &v)| (c as usize, v))
    }

    /// Number of entries in row `i`.
    pub fn row_len(&self, i: usize) -> usize {
        self.row_start[i + 1] - self.row_start[i]
    }

    /// Entry `(i, j)`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.row(i).find(|e| e.0 == j).map_or(0.0, |e| e.1)
    }

    /// The transpose.
    pub fn transpose(&self) -> Csr {
        let mut trip = Vec::with_capacity(self.nnz());
        for i in 0..self.n {
            for (j, v) in self.row(i) {
                trip.push((j, i, v));
            }
        }
        Csr::from_triplets(self.n, &trip)
    }

    /// Whether the matrix equals its transpose.
    pub fn is_symmetric(&self) -> bool {
        (0..self.n).all(|i| self.row(i).all(|(j, v)| self.get(j, i) == v))
    }

    /// The diagonal, when the matrix is diagonal.
    pub fn as_diagonal(&self) -> Option<&[f64]> {
        self.diagonal.as_deref()
    }

    /// Row `i` times `x`.
    #[inline]
    pub fn row_dot(&self, i: usize, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (j, v) in self.row(i) {
            s += v * x[j];
        }
        s
    }

    /// `out += scale * self * x`.
    #[inline]
    pub fn mul_add(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        match self.n {
            1 => self.mul_add_sized::<1>(scale, x, out),
            2 => self.mul_add_sized::<2>(scale, x, out),
            3 => self.mul_add_sized::<3>(scale, x, out),
            4 => self.mul_add_sized::<4>(scale, x, out),
            5 => self.mul_add_sized::<5>(scale, x, out),
            6 => self.mul_add_sized::<6>(scale, x, out),
            7 => self.mul_add_sized::<7>(scale, x, out),
            8 => self.mul_add_sized::<8>(scale, x, out),
            _ => self.mul_add_sized::<0>(scale, x, out),
        }
    }

    /// [`Csr::mul_add`] for a size known at compile time (`N = 0`: any size).
    #[inline(always)]
    pub fn mul_add_sized<const N: usize>(&self, scale: f64, x: &[f64], out: &mut [f64]) {
        if let Some(d) = &self.diagonal {
            let n = if N == 0 { self.n } else { N };
            for ((o, di), xi) in out[..n].iter_mut().zip(&d[..n]).zip(&x[..n]) {
                *o += scale * di * xi;
            }
        } else if N != 0 && N <= SMALL {
            let data = self
                .small
                .as_deref()
                .expect("small matrices keep a dense copy");
            let x: &[f64; N] = x[..N].try_into().expect("length checked");
            let out: &mut [f64; N] = (&mut out[..N]).try_into().expect("length checked");
            // Column by column, so that the rows' sums run side by side (vector lanes);
            // each row is still summed from +0.0 over ascending columns, as a row-by-row
            // dot product would (the zeros of the dense copy add nothing to a sum that
            // started at +0.0, whatever its sign).
            let data = &data[..N * N];
            let mut s = [0.0; N];
            for (j, &xj) in x.iter().enumerate() {
                let col: &[f64; N] = data[j * N..(j + 1) * N].try_into().expect("length checked");
                for i in 0..N {
                    s[i] += col[i] * xj;
                }
            }
            for i in 0..N {
                out[i] += scale * s[i];
            }
        } else {
            let n = self.n;
            let (x, out) = (&x[..n], &mut out[..n]);
            if n >= SLICED_MIN {
                let sliced = self.sliced.get_or_init(|| Sliced::new(self, None));
                sliced.mul_add(scale, x, out, n);
                for &i in &sliced.rest {
                    let i = i as usize;
                    out[i] += scale * self.row_dot_each(i, [x])[0];
                }
            } else {
                for (i, o) in out.iter_mut().enumerate() {
                    *o += scale * self.row_dot_each(i, [x])[0];
                }
            }
        }
    }

    /// Row `i` times each of the `V` vectors, in ascending column order.
    #[inline(always)]
    fn row_dot_each<const V: usize>(&self, i: usize, xs: [&[f64]; V]) -> [f64; V] {
        let (a, b) = (self.row_start[i], self.row_start[i + 1]);
        let mut s = [0.0; V];
        for (c, v) in self.col[a..b].iter().zip(&self.val[a..b]) {
            for (sv, x) in s.iter_mut().zip(&xs) {
                *sv += v * x[*c as usize];
            }
        }
        s
    }

    /// `out_x += self * x` and `out_z += self * z` in one pass over the entries (each row
    /// summed in the same order as [`Csr::mul_add`], so the results are the same).
    /// `scratch` holds `x` and `z` interleaved, so that one load fetches both entries of
    /// a column (in the order of locality for large graphs numbered far from it, followed
    /// by the rows' sums); it is kept between calls to save its allocation.
    pub fn mul_add_pair(
        &self,
        x: &[f64],
        z: &[f64],
        scratch: &mut Vec<[f64; 2]>,
        out_x: &mut [f64],
        out_z: &mut [f64],
    ) {
        self.pair_product(x, z, scratch, None, out_x, out_z);
    }

    /// `out_x = base_x + self * x` and `out_z = base_z + self * z`: the numbers of
    /// copying the bases into the outputs and calling [`Csr::mul_add_pair`], without the
    /// two copies.
    #[allow(clippy::too_many_arguments)]
    pub fn mul_pair_onto(
        &self,
        x: &[f64],
        z: &[f64],
        scratch: &mut Vec<[f64; 2]>,
        base_x: &[f64],
        base_z: &[f64],
        out_x: &mut [f64],
        out_z: &mut [f64],
    ) {
        self.pair_product(x, z, scratch, Some((base_x, base_z)), out_x, out_z);
    }

    fn pair_product(
        &self,
        x: &[f64],
        z: &[f64],
        scratch: &mut Vec<[f64; 2]>,
        base: Option<(&[f64], &[f64])>,
        out_x: &mut [f64],
        out_z: &mut [f64],
    ) {
        let n = self.n;
        if self.diagonal.is_some() || n < SLICED_MIN {
            if let Some((bx, bz)) = base {
                out_x[..n].copy_from_slice(&bx[..n]);
                out_z[..n].copy_from_slice(&bz[..n]);
            }
            self.mul_add(1.0, x, out_x);
            self.mul_add(1.0, z, out_z);
            return;
        }
        let (x, z) = (&x[..n], &z[..n]);
        let (out_x, out_z) = (&mut out_x[..n], &mut out_z[..n]);
        let mut out = match base {
            Some((bx, bz)) => PairOut::Onto {
                bx: &bx[..n],
                bz: &bz[..n],
                x: out_x,
                z: out_z,
            },
            None => PairOut::Add { x: out_x, z: out_z },
        };
        let ordered = self
            .paired
            .get_or_init(|| locality_order(self).map(|o| Sliced::new(self, Some(o))));
        let sliced = match ordered {
            Some(sliced) => sliced,
            None => self.sliced.get_or_init(|| Sliced::new(self, None)),
        };
        match &sliced.order {
            None => {
                scratch.clear();
                scratch.extend(x.iter().zip(z).map(|(&a, &b)| [a, b]));
                sliced.mul_add_pair(scratch, &mut out);
            }
            Some(o) => {
                // The vectors in the order of locality; the sums in slot order, then
                // put in place in the rows' own order (sequential writes).
                // (Resized, not refilled: after the first product the length is right.)
                scratch.resize(n + sliced.covered(), [0.0; 2]);
                let (xz, sums) = scratch.split_at_mut(n);
                for (p, &j) in xz.iter_mut().zip(o) {
                    *p = [x[j as usize], z[j as usize]];
                }
                sliced.mul_add_pair(xz, &mut PairOut::Slots(sums));
                for (i, &k) in sliced.slot_of.iter().enumerate() {
                    if k != u32::MAX {
                        out.put(0, i, sums[k as usize]);
                    }
                }
            }
        }
        for &i in &sliced.rest {
            let i = i as usize;
            out.put(0, i, self.row_dot_each(i, [x, z]));
        }
    }

    /// Row-major dense copy (for small matrices, tests and reports).
    pub fn to_row_major(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.n * self.n];
        for i in 0..self.n {
            for (j, v) in self.row(i) {
                d[i * self.n + j] = v;
            }
        }
        d
    }

    /// `self + other`.
    pub fn add(&self, other: &Csr) -> Csr {
        let mut trip = Vec::with_capacity(self.nnz() + other.nnz());
        for m in [self, other] {
            for i in 0..m.n {
                for (j, v) in m.row(i) {
                    trip.push((i, j, v));
                }
            }
        }
        Csr::from_triplets(self.n, &trip)
    }

    /// `scale * self`.
    pub fn scaled(&self, scale: f64) -> Csr {
        let mut m = self.clone();
        for v in &mut m.val {
            *v *= scale;
        }
        Self::assemble(m.n, m.row_start, m.col, m.val)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(locality_order(&band(false, &mut rng)).is_none());
        let m = band(true, &mut rng);
        let order = locality_order(&m).expect("an order of locality");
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
        let s = Sliced::new(&m, None);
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
}
