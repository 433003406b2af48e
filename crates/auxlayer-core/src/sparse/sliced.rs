//! `Sliced`, the SELL-8-64 copy of a large matrix its products run on, with its portable
//! and AVX2 kernels, and `PairOut`, where the sums of a pair product go.

use super::rows::Rows;

/// Rows per chunk of the sliced copy (summed side by side).
pub(super) const CHUNK: usize = 8;
/// Rows sorted by length together before they are cut into chunks.
pub(super) const WINDOW: usize = 64;
/// Smallest size multiplied from the sliced copy.
pub(super) const SLICED_MIN: usize = 2 * WINDOW;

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
pub(super) struct Sliced {
    /// The row of each slot `chunk * CHUNK + r`.
    pub(super) row: Vec<u32>,
    /// The rows in no chunk (fewer than `CHUNK`), multiplied one at a time.
    pub(super) rest: Vec<u32>,
    /// For pair products: the vectors' entries in this order (position `q` holds entry
    /// `order[q]`), which the column indices refer to. `None`: the natural order.
    pub(super) order: Option<Vec<u32>>,
    /// With an order: the slot of each row (`u32::MAX` for the rows in `rest`).
    pub(super) slot_of: Vec<u32>,
    /// Each chunk's column indices are offsets from its entry here.
    pub(super) base: Vec<u32>,
    /// Offset of each chunk's entries (one more than the chunks).
    pub(super) start: Vec<usize>,
    pub(super) col: Cols,
    pub(super) val: Values,
}

/// The column indices of the sliced copy, as offsets from their chunk's base: 16 bits
/// wide when every chunk's columns span less than 2^16 (a shorter stream for a product
/// to read), else 32.
#[derive(Debug, Clone)]
pub(super) enum Cols {
    U16(Vec<u16>),
    U32(Vec<u32>),
}

/// A column index of the sliced copy.
pub(super) trait Index: Copy {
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
pub(super) enum Values {
    F64(Vec<f64>),
    F32(Vec<f32>),
}

impl Sliced {
    /// The sliced copy of `m`, its rows taken in `order` and its column indices
    /// referring to positions in it (`None`: the natural order).
    pub(super) fn new(m: Rows<'_>, order: Option<Vec<u32>>) -> Self {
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
    pub(super) fn covered(&self) -> usize {
        self.row.len()
    }

    /// `out[i] += scale * (row i) . x` for the covered rows.
    #[inline]
    pub(super) fn mul_add(&self, scale: f64, x: &[f64], out: &mut [f64], n: usize) {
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
    pub(super) fn mul_add_portable(&self, scale: f64, x: &[f64], out: &mut [f64], n: usize) {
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
    pub(super) fn mul_add_pair(&self, xz: &[[f64; 2]], out: &mut PairOut<'_>) {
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
    pub(super) fn mul_add_pair_portable(&self, xz: &[[f64; 2]], out: &mut PairOut<'_>) {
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
pub(super) enum PairOut<'a> {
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
    pub(super) fn fits(&self, n: usize, slots: usize) -> bool {
        match self {
            PairOut::Add { x, z } => x.len() >= n && z.len() >= n,
            PairOut::Onto { bx, bz, x, z } => [bx.len(), bz.len(), x.len(), z.len()]
                .iter()
                .all(|&l| l >= n),
            PairOut::Slots(s) => s.len() >= slots,
        }
    }

    #[inline(always)]
    pub(super) fn put(&mut self, slot: usize, row: usize, s: [f64; 2]) {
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
