//! One pass over each row of the link weights that finds, beside the sum of a follower's
//! terms `a_ij (r_ij - x_i)` (and of their magnitudes), the largest value received above
//! its own state and the smallest below, with their weights: all that W-MSR with `f = 1`
//! needs ([`crate::protocol::WMsr`]). Large matrices run it from the sliced copy, eight
//! rows side by side; each row's pass still takes its entries in their order, so the
//! numbers are those of a row at a time.

use super::csr::Csr;
use super::sliced::{Cols, Index, Sliced, Values, CHUNK, SLICED_MIN};

/// What the pass over one row found. The row's own column is skipped; a neighbour `j`
/// is received at `r_j = v[j] + share` with weight `w_j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowExtremes {
    /// `sum_j w_j (r_j - own)`, over the entries in their order.
    pub total: f64,
    /// `sum_j |w_j (r_j - own)|`, in the same order.
    pub magnitude: f64,
    /// The largest `r_j` above `own` (the first received among equal ones), or `own`.
    pub hi_v: f64,
    /// Its weight (0 when no value is above `own`).
    pub hi_w: f64,
    /// The smallest `r_j` below `own` (the first received among equal ones), or `own`.
    pub lo_v: f64,
    /// Its weight (0 when no value is below `own`).
    pub lo_w: f64,
}

impl RowExtremes {
    /// The start of a pass: nothing received yet.
    #[inline(always)]
    fn start(own: f64) -> Self {
        RowExtremes {
            total: 0.0,
            magnitude: 0.0,
            hi_v: own,
            hi_w: 0.0,
            lo_v: own,
            lo_w: 0.0,
        }
    }

    /// Takes one received value `r` of weight `w`, when `take` (else leaves all as it
    /// is: selects, without a branch).
    #[inline(always)]
    fn take(&mut self, take: bool, own: f64, r: f64, w: f64) {
        let term = w * (r - own);
        self.total = if take { self.total + term } else { self.total };
        self.magnitude = if take {
            self.magnitude + term.abs()
        } else {
            self.magnitude
        };
        let up = take && r > self.hi_v;
        self.hi_v = if up { r } else { self.hi_v };
        self.hi_w = if up { w } else { self.hi_w };
        let down = take && r < self.lo_v;
        self.lo_v = if down { r } else { self.lo_v };
        self.lo_w = if down { w } else { self.lo_w };
    }

    /// The pass over one row (`cols`, `weights`; `own_col` skipped).
    pub fn of_row(
        own: f64,
        cols: &[u32],
        weights: &[f64],
        own_col: usize,
        v: &[f64],
        share: f64,
    ) -> Self {
        let mut e = RowExtremes::start(own);
        for (&c, &w) in cols.iter().zip(weights) {
            let c = c as usize;
            if c == own_col {
                continue;
            }
            e.take(true, own, v[c] + share, w);
        }
        e
    }
}

impl Csr {
    /// [`RowExtremes::of_row`] of every row `i`, with `own[i]` and `share[i]`, into
    /// `out[i]`; from the sliced copy (eight rows side by side, the same numbers) when the
    /// matrix is large.
    pub fn row_extremes(&self, own: &[f64], v: &[f64], share: &[f64], out: &mut [RowExtremes]) {
        let n = self.n();
        assert!(own.len() >= n && v.len() >= n && share.len() >= n && out.len() >= n);
        let one = |i: usize| {
            let (cols, weights) = self.row_parts(i);
            RowExtremes::of_row(own[i], cols, weights, i, v, share[i])
        };
        if self.diagonal_only() || n < SLICED_MIN {
            for (i, o) in out.iter_mut().enumerate().take(n) {
                *o = one(i);
            }
            return;
        }
        let sliced = self.sliced_copy();
        sliced.row_extremes(own, v, share, out, n);
        for &i in &sliced.rest {
            out[i as usize] = one(i as usize);
        }
    }
}

impl Sliced {
    /// [`Csr::row_extremes`] of the covered rows.
    fn row_extremes(
        &self,
        own: &[f64],
        v: &[f64],
        share: &[f64],
        out: &mut [RowExtremes],
        n: usize,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2 (checked above).
            unsafe { self.row_extremes_avx2(own, v, share, out, n) };
            return;
        }
        self.row_extremes_portable(own, v, share, out, n);
    }

    /// [`Sliced::row_extremes_portable`] written with AVX2 operations: four rows in the
    /// lanes of one register per running value, the same operations per lane in the
    /// same order (no fused multiply-adds; the selects as blends), so the same numbers.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn row_extremes_avx2(
        &self,
        own: &[f64],
        v: &[f64],
        share: &[f64],
        out: &mut [RowExtremes],
        n: usize,
    ) {
        match (&self.val, &self.col) {
            (Values::F64(w), Cols::U16(c)) => {
                self.extremes_avx2::<false, _>(w.as_ptr().cast(), c, own, v, share, out, n)
            }
            (Values::F64(w), Cols::U32(c)) => {
                self.extremes_avx2::<false, _>(w.as_ptr().cast(), c, own, v, share, out, n)
            }
            (Values::F32(w), Cols::U16(c)) => {
                self.extremes_avx2::<true, _>(w.as_ptr().cast(), c, own, v, share, out, n)
            }
            (Values::F32(w), Cols::U32(c)) => {
                self.extremes_avx2::<true, _>(w.as_ptr().cast(), c, own, v, share, out, n)
            }
        }
    }

    /// The AVX2 pass over the entries at `val` (`f32` when `SINGLE`, else `f64`, one per
    /// column index).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    unsafe fn extremes_avx2<const SINGLE: bool, C: Index>(
        &self,
        val: *const u8,
        col: &[C],
        own: &[f64],
        v: &[f64],
        share: &[f64],
        out: &mut [RowExtremes],
        n: usize,
    ) {
        use std::arch::x86_64::*;
        const LANES: usize = 4;
        const _: () = assert!(CHUNK == 2 * LANES, "two registers of four rows");
        assert!(own.len() >= n && v.len() >= n && share.len() >= n && out.len() >= n);
        let abs = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
        for (c, slots) in self.row.chunks_exact(CHUNK).enumerate() {
            let (a, b) = (self.start[c], self.start[c + 1]);
            let col = &col[a..b];
            let base = self.base[c] as usize;
            let pv = v.as_ptr().add(base);
            for half in 0..2 {
                let lanes = &slots[half * LANES..(half + 1) * LANES];
                let i = [0, 1, 2, 3].map(|r| lanes[r] as usize);
                let lane = |f: &dyn Fn(usize) -> f64| _mm256_set_pd(f(3), f(2), f(1), f(0));
                let x = lane(&|r| own[i[r]]);
                let s = lane(&|r| share[i[r]]);
                // Each row's own column, as an offset from the chunk's base (the
                // diagonal entry and the padding are there; no other entry is).
                let me = _mm256_set_epi64x(
                    i[3] as i64 - base as i64,
                    i[2] as i64 - base as i64,
                    i[1] as i64 - base as i64,
                    i[0] as i64 - base as i64,
                );
                let (mut total, mut magnitude) = (_mm256_setzero_pd(), _mm256_setzero_pd());
                let (mut hi_v, mut hi_w) = (x, _mm256_setzero_pd());
                let (mut lo_v, mut lo_w) = (x, _mm256_setzero_pd());
                let mut k = half * LANES;
                while k < col.len() {
                    // SAFETY: `k + LANES <= col.len()` (chunks hold whole groups of
                    // CHUNK entries), the values have as many entries as the column
                    // indices, every column (the chunk's base plus the offset) is below
                    // n (asserted when the matrix is built; padding uses the row's own
                    // index) and `v` has n entries (asserted).
                    let cs = col.as_ptr().add(k);
                    let j = [0, 1, 2, 3].map(|r| (*cs.add(r)).at());
                    let w = if SINGLE {
                        _mm256_cvtps_pd(_mm_loadu_ps(val.cast::<f32>().add(a + k)))
                    } else {
                        _mm256_loadu_pd(val.cast::<f64>().add(a + k))
                    };
                    let got =
                        _mm256_set_pd(*pv.add(j[3]), *pv.add(j[2]), *pv.add(j[1]), *pv.add(j[0]));
                    let idx = _mm256_set_epi64x(j[3] as i64, j[2] as i64, j[1] as i64, j[0] as i64);
                    let skip = _mm256_castsi256_pd(_mm256_cmpeq_epi64(idx, me));
                    let rv = _mm256_add_pd(got, s);
                    let term = _mm256_mul_pd(w, _mm256_sub_pd(rv, x));
                    total = _mm256_blendv_pd(_mm256_add_pd(total, term), total, skip);
                    magnitude = _mm256_blendv_pd(
                        _mm256_add_pd(magnitude, _mm256_and_pd(term, abs)),
                        magnitude,
                        skip,
                    );
                    let up = _mm256_andnot_pd(skip, _mm256_cmp_pd::<_CMP_GT_OQ>(rv, hi_v));
                    hi_v = _mm256_blendv_pd(hi_v, rv, up);
                    hi_w = _mm256_blendv_pd(hi_w, w, up);
                    let down = _mm256_andnot_pd(skip, _mm256_cmp_pd::<_CMP_LT_OQ>(rv, lo_v));
                    lo_v = _mm256_blendv_pd(lo_v, rv, down);
                    lo_w = _mm256_blendv_pd(lo_w, w, down);
                    k += CHUNK;
                }
                let store = |m: __m256d| {
                    let mut o = [0.0f64; LANES];
                    _mm256_storeu_pd(o.as_mut_ptr(), m);
                    o
                };
                let (t, m) = (store(total), store(magnitude));
                let (hv, hw, lv, lw) = (store(hi_v), store(hi_w), store(lo_v), store(lo_w));
                for r in 0..LANES {
                    out[i[r]] = RowExtremes {
                        total: t[r],
                        magnitude: m[r],
                        hi_v: hv[r],
                        hi_w: hw[r],
                        lo_v: lv[r],
                        lo_w: lw[r],
                    };
                }
            }
        }
    }

    #[inline(always)]
    pub(super) fn row_extremes_portable(
        &self,
        own: &[f64],
        v: &[f64],
        share: &[f64],
        out: &mut [RowExtremes],
        n: usize,
    ) {
        match (&self.val, &self.col) {
            (Values::F64(w), Cols::U16(c)) => self.extremes_with(w, c, own, v, share, out, n),
            (Values::F64(w), Cols::U32(c)) => self.extremes_with(w, c, own, v, share, out, n),
            (Values::F32(w), Cols::U16(c)) => self.extremes_with(w, c, own, v, share, out, n),
            (Values::F32(w), Cols::U32(c)) => self.extremes_with(w, c, own, v, share, out, n),
        }
    }

    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn extremes_with<W: Copy + Into<f64>, C: Index>(
        &self,
        val: &[W],
        col: &[C],
        own: &[f64],
        v: &[f64],
        share: &[f64],
        out: &mut [RowExtremes],
        n: usize,
    ) {
        let v = &v[..n];
        // Four rows side by side (half a chunk at a time): the lanes' nine running
        // values then fit in the vector registers.
        const LANES: usize = CHUNK / 2;
        for (c, slots) in self.row.chunks_exact(CHUNK).enumerate() {
            let (a, b) = (self.start[c], self.start[c + 1]);
            let (col, val) = (&col[a..b], &val[a..b]);
            let base = self.base[c] as usize;
            let vb = &v[base..];
            for half in 0..2 {
                let lanes = &slots[half * LANES..(half + 1) * LANES];
                let mut me = [0usize; LANES];
                let mut x = [0.0; LANES];
                let mut s = [0.0; LANES];
                let mut total = [0.0; LANES];
                let mut magnitude = [0.0; LANES];
                let (mut hi_v, mut hi_w) = ([0.0; LANES], [0.0; LANES]);
                let (mut lo_v, mut lo_w) = ([0.0; LANES], [0.0; LANES]);
                for r in 0..LANES {
                    let i = lanes[r] as usize;
                    me[r] = i;
                    x[r] = own[i];
                    s[r] = share[i];
                    hi_v[r] = own[i];
                    lo_v[r] = own[i];
                }
                for (cs, ws) in col.chunks_exact(CHUNK).zip(val.chunks_exact(CHUNK)) {
                    let (cs, ws) = (&cs[half * LANES..], &ws[half * LANES..]);
                    for r in 0..LANES {
                        let j = base + cs[r].at();
                        // SAFETY: every column (the chunk's base plus the offset) is
                        // below n (asserted when the matrix is built; padding uses the
                        // row's own index), and `vb` holds entries base .. n.
                        let rv = unsafe { *vb.get_unchecked(cs[r].at()) } + s[r];
                        let w: f64 = ws[r].into();
                        // The row's own column (its diagonal entry, and the padding)
                        // is skipped.
                        let take = j != me[r];
                        let term = w * (rv - x[r]);
                        total[r] = if take { total[r] + term } else { total[r] };
                        magnitude[r] = if take {
                            magnitude[r] + term.abs()
                        } else {
                            magnitude[r]
                        };
                        let up = take && rv > hi_v[r];
                        hi_v[r] = if up { rv } else { hi_v[r] };
                        hi_w[r] = if up { w } else { hi_w[r] };
                        let down = take && rv < lo_v[r];
                        lo_v[r] = if down { rv } else { lo_v[r] };
                        lo_w[r] = if down { w } else { lo_w[r] };
                    }
                }
                for r in 0..LANES {
                    out[me[r]] = RowExtremes {
                        total: total[r],
                        magnitude: magnitude[r],
                        hi_v: hi_v[r],
                        hi_w: hi_w[r],
                        lo_v: lo_v[r],
                        lo_w: lo_w[r],
                    };
                }
            }
        }
    }
}
