//! The integrators: an embedded Runge-Kutta method with error control and dense output
//! (Dormand-Prince 5(4), Hairer's continuous extension of order 4), and exact first-root
//! isolation of polynomial trigger functions along a step.
//!
//! Nothing here knows about layers or triggers: [`Dopri5`] advances `y' = f(t, y)` one
//! step at a time and interpolates inside the last step; [`RootIsolator`] finds the first
//! `theta` in `[0, 1]` where a polynomial of degree <= 8, given by samples, becomes `>= 0`.

use nalgebra::DMatrix;

/// Dormand-Prince 5(4) with FSAL and a 4th-order dense output.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    dim: usize,
    /// Stage derivatives `k1..k7`; `k[0]` holds `f(t, y)` at the start of the next step.
    pub k: [Vec<f64>; 7],
    ytmp: Vec<f64>,
    /// Solution at the end of the last attempted step.
    pub ynew: Vec<f64>,
    /// Dense-output coefficients, five per component, stored by coefficient: the `j`-th of
    /// component `i` is `rcont[j][i]`. [`Self::dense`] then reads each coefficient of
    /// neighbouring components from contiguous, aligned memory and evaluates them in the
    /// lanes of a vector register (stored per component, they took a load per lane).
    rcont: [AlignedRow; 5],
    /// Embedded error estimate of each component in the last attempted step
    /// (5th- minus 4th-order solution).
    pub err: Vec<f64>,
    /// Start time of the last accepted step.
    pub t_old: f64,
    /// Length of the last accepted step.
    pub h_old: f64,
}

// Butcher tableau of Dormand & Prince (1980).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
// Error coefficients b - b_hat.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Dense output (Hairer, Norsett & Wanner, Solving ODEs I, II.6).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

use aligned::AlignedRow;

/// Storage for the dense-output coefficients, in a module of its own so that the length
/// of its buffer, which its `unsafe` relies on, is set in one place.
mod aligned {
    /// `len` numbers stored in pairs aligned to 16 bytes, read and written as a slice of
    /// `f64`.
    ///
    /// A loop over aligned slices, vectorised two lanes at a time, takes its operands
    /// straight from memory (with SSE2 an arithmetic instruction reads memory only at an
    /// aligned address; an unaligned operand needs a load of its own). [`super::Dopri5::dense`],
    /// called at every isolation node of every step, reads five such rows: 12 instructions
    /// for a pair of components instead of 16.
    #[derive(Debug, Clone)]
    pub(super) struct AlignedRow {
        /// `len.div_ceil(2)` pairs, set by [`AlignedRow::zeros`] and never resized; the
        /// second lane of the last pair is unused when `len` is odd.
        pairs: Vec<Pair>,
        len: usize,
    }

    /// Two `f64` side by side, aligned to 16 bytes (one vector register).
    #[derive(Debug, Clone, Copy)]
    #[repr(C, align(16))]
    struct Pair([f64; 2]);

    impl AlignedRow {
        pub(super) fn zeros(len: usize) -> Self {
            AlignedRow {
                pairs: vec![Pair([0.0; 2]); len.div_ceil(2)],
                len,
            }
        }

        #[inline(always)]
        pub(super) fn as_slice(&self) -> &[f64] {
            let p = self.pairs.as_ptr().cast::<f64>();
            // SAFETY: `Pair` is `repr(C)` around `[f64; 2]`, 16 bytes without padding, so
            // the `pairs` are `2 * pairs.len() >= len` initialised `f64` in a row, borrowed
            // for as long as `self` is. Their address is a multiple of
            // `align_of::<Pair>() == 16`, as a `Vec`'s pointer is aligned for its element
            // type (also when it holds none).
            unsafe {
                std::hint::assert_unchecked(p.addr() % std::mem::align_of::<Pair>() == 0);
                std::slice::from_raw_parts(p, self.len)
            }
        }

        #[inline(always)]
        pub(super) fn as_mut_slice(&mut self) -> &mut [f64] {
            let p = self.pairs.as_mut_ptr().cast::<f64>();
            // SAFETY: as in `as_slice`, borrowed mutably for as long as `self` is.
            unsafe {
                std::hint::assert_unchecked(p.addr() % std::mem::align_of::<Pair>() == 0);
                std::slice::from_raw_parts_mut(p, self.len)
            }
        }
    }
}

/// Order of the error estimator used in step-size control.
pub const ERROR_ORDER: f64 = 5.0;

impl Dopri5 {
    /// Work space for a system of dimension `dim`.
    pub fn new(dim: usize) -> Self {
        let v = || vec![0.0; dim];
        Dopri5 {
            dim,
            k: [v(), v(), v(), v(), v(), v(), v()],
            ytmp: v(),
            ynew: v(),
            err: v(),
            rcont: std::array::from_fn(|_| AlignedRow::zeros(dim)),
            t_old: 0.0,
            h_old: 0.0,
        }
    }

    /// Attempts one step of size `h` from `(t, y)`, with `self.k[0] = f(t, y)` already set.
    /// Writes the 5th-order solution to `self.ynew` and `f(t + h, ynew)` to `self.k[6]`,
    /// and returns the scaled RMS error estimate (accept when `<= 1`).
    pub fn attempt<F: FnMut(f64, &[f64], &mut [f64])>(
        &mut self,
        f: &mut F,
        t: f64,
        y: &[f64],
        h: f64,
        rtol: f64,
        atol: f64,
    ) -> f64 {
        let n = self.dim;
        // Every slice cut to `n` up front, so that the loops below run without bounds
        // checks (and are vectorised); each component's arithmetic is unchanged.
        let y = &y[..n];
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let (k1, k2, k3, k4, k5, k6, k7) = (
            &mut k1[..n],
            &mut k2[..n],
            &mut k3[..n],
            &mut k4[..n],
            &mut k5[..n],
            &mut k6[..n],
            &mut k7[..n],
        );
        let yt = &mut self.ytmp[..n];
        // `h * A21 * k1[i]` is `(h * A21) * k1[i]`: the product taken once is the same.
        let h21 = h * A21;
        for (o, (&y, &k)) in yt.iter_mut().zip(y.iter().zip(k1.iter())) {
            *o = y + h21 * k;
        }
        f(t + C2 * h, yt, k2);
        stage(yt, y, h, [A31, A32], [k1, k2]);
        f(t + C3 * h, yt, k3);
        stage(yt, y, h, [A41, A42, A43], [k1, k2, k3]);
        f(t + C4 * h, yt, k4);
        stage(yt, y, h, [A51, A52, A53, A54], [k1, k2, k3, k4]);
        f(t + C5 * h, yt, k5);
        stage(yt, y, h, [A61, A62, A63, A64, A65], [k1, k2, k3, k4, k5]);
        f(t + h, yt, k6);
        let yn = &mut self.ynew[..n];
        stage(yn, y, h, [A71, A73, A74, A75, A76], [k1, k3, k4, k5, k6]);
        f(t + h, yn, k7);
        // The scaled squares `(e / sc)^2` into `ytmp` (free now) in one vectorised pass,
        // then summed from `0.0` in the order of the components, as one loop did.
        let q = yt;
        error_terms(
            &mut self.err[..n],
            q,
            (y, yn),
            h,
            (rtol, atol),
            [k1, k3, k4, k5, k6, k7],
        );
        let err = q.iter().fold(0.0, |acc, &q| acc + q);
        (err / n as f64).sqrt()
    }

    /// Prepares the dense output of the step just attempted (call after accepting it).
    pub fn accept(&mut self, t: f64, y: &[f64], h: f64) {
        let n = self.dim;
        let [k1, _k2, k3, k4, k5, k6, k7] = &self.k;
        let (k1, k3, k4, k5, k6, k7) = (&k1[..n], &k3[..n], &k4[..n], &k5[..n], &k6[..n], &k7[..n]);
        let (y, ynew) = (&y[..n], &self.ynew[..n]);
        let [r0, r1, r2, r3, r4] = &mut self.rcont;
        dense_coefficients(
            &mut r0.as_mut_slice()[..n],
            r1.as_mut_slice(),
            r2.as_mut_slice(),
            r3.as_mut_slice(),
            r4.as_mut_slice(),
            (y, ynew),
            h,
            [k1, k3, k4, k5, k6, k7],
        );
        self.t_old = t;
        self.h_old = h;
    }

    /// Interpolates components `0..out.len()` at `theta = (t - t_old) / h_old` in `[0, 1]`.
    ///
    /// The coefficient rows are zipped rather than cut to a length (one comparison each
    /// instead of a bounds check); the loop runs over neighbouring components as vector
    /// lanes.
    #[inline]
    pub fn dense(&self, theta: f64, out: &mut [f64]) {
        let t1 = 1.0 - theta;
        let [r0, r1, r2, r3, r4] = &self.rcont;
        let (r0, r1, r2, r3, r4) = (
            r0.as_slice(),
            r1.as_slice(),
            r2.as_slice(),
            r3.as_slice(),
            r4.as_slice(),
        );
        let rows = r0.iter().zip(r1).zip(r2).zip(r3).zip(r4);
        for (o, ((((a, b), c), d), e)) in out.iter_mut().zip(rows) {
            *o = a + theta * (b + t1 * (c + theta * (d + t1 * e)));
        }
    }

    /// [`Self::dense`] of every component at each of `thetas`, into consecutive rows of
    /// `out` (`K` rows of `stride >= dim` numbers; the same numbers as `K` calls). The
    /// rows do not depend on each other, and one loop over them, with nothing between,
    /// lets the processor overlap their chains of eight dependent operations.
    #[inline]
    pub fn dense_nodes<const K: usize>(&self, thetas: &[f64; K], out: &mut [f64], stride: usize) {
        assert!(
            stride >= self.dim && out.len() >= K * stride,
            "room for K rows of the state"
        );
        for (row, &theta) in out.chunks_exact_mut(stride).zip(thetas) {
            self.dense(theta, &mut row[..self.dim]);
        }
    }

    /// Interpolates component `i` at `theta` in `[0, 1]`.
    #[inline]
    pub fn dense_component(&self, theta: f64, i: usize) -> f64 {
        let t1 = 1.0 - theta;
        let [r0, r1, r2, r3, r4] = &self.rcont;
        let (r0, r1, r2, r3, r4) = (
            r0.as_slice(),
            r1.as_slice(),
            r2.as_slice(),
            r3.as_slice(),
            r4.as_slice(),
        );
        r0[i] + theta * (r1[i] + t1 * (r2[i] + theta * (r3[i] + t1 * r4[i])))
    }

    /// Moves the end-of-step derivative into `k[0]` (first same as last).
    pub fn fsal(&mut self) {
        let (first, rest) = self.k.split_at_mut(1);
        first[0].copy_from_slice(&rest[5]);
    }
}

/// `a[0] * k[0][i] + a[1] * k[1][i] + ...`, summed from the left: a row of the tableau
/// as written out in full, `A41 * k1[i] + A42 * k2[i] + A43 * k3[i]`.
#[inline(always)]
fn weighted<const S: usize>(a: &[f64; S], k: &[&[f64]; S], i: usize) -> f64 {
    let mut sum = a[0] * k[0][i];
    for s in 1..S {
        sum += a[s] * k[s][i];
    }
    sum
}

/// The slices cut to length `n`, so that indexing them below `n` needs no bounds checks.
#[inline(always)]
fn cut<const S: usize>(mut k: [&[f64]; S], n: usize) -> [&[f64]; S] {
    for ks in &mut k {
        *ks = &ks[..n];
    }
    k
}

/// A stage's argument, `out[i] = y[i] + h * (a[0] * k[0][i] + ...)`.
///
/// A function of its own so that `out`, a parameter, is known not to overlap the stages
/// it is computed from: the loop is vectorised without run-time overlap checks.
#[inline(always)]
fn stage<const S: usize>(out: &mut [f64], y: &[f64], h: f64, a: [f64; S], k: [&[f64]; S]) {
    let n = out.len();
    let (y, k) = (&y[..n], cut(k, n));
    for i in 0..n {
        out[i] = y[i] + h * weighted(&a, &k, i);
    }
}

/// The embedded error estimate `errs[i] = h * (E1 * k1[i] + E3 * k3[i] + ...)` and each
/// component's scaled square `q[i] = (errs[i] / sc_i)^2`, with `sc_i = atol + rtol *
/// max(|y_i|, |ynew_i|)` (a separate function for the same reason as [`stage`]).
#[inline(always)]
fn error_terms(
    errs: &mut [f64],
    q: &mut [f64],
    (y, yn): (&[f64], &[f64]),
    h: f64,
    (rtol, atol): (f64, f64),
    k: [&[f64]; 6],
) {
    let n = errs.len();
    let (q, y, yn, k) = (&mut q[..n], &y[..n], &yn[..n], cut(k, n));
    for i in 0..n {
        let e = h * weighted(&[E1, E3, E4, E5, E6, E7], &k, i);
        errs[i] = e;
        let sc = atol + rtol * y[i].abs().max(yn[i].abs());
        q[i] = (e / sc) * (e / sc);
    }
}

/// The dense-output coefficients of each component (Hairer's continuous extension), one
/// slice per coefficient: `r[0][i]`, ..., `r[4][i]` (each output a parameter of its own,
/// for the same reason as [`stage`]).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn dense_coefficients(
    r0: &mut [f64],
    r1: &mut [f64],
    r2: &mut [f64],
    r3: &mut [f64],
    r4: &mut [f64],
    (y, ynew): (&[f64], &[f64]),
    h: f64,
    k: [&[f64]; 6],
) {
    let n = r0.len();
    let (r1, r2, r3, r4) = (&mut r1[..n], &mut r2[..n], &mut r3[..n], &mut r4[..n]);
    let (y, ynew, k) = (&y[..n], &ynew[..n], cut(k, n));
    let [k1, _, _, _, _, k7] = k;
    for i in 0..n {
        let ydiff = ynew[i] - y[i];
        let bspl = h * k1[i] - ydiff;
        r0[i] = y[i];
        r1[i] = ydiff;
        r2[i] = bspl;
        r3[i] = ydiff - h * k7[i] - bspl;
        r4[i] = h * weighted(&[D1, D3, D4, D5, D6, D7], &k, i);
    }
}

/// Next step size from an error estimate (standard controller with safety factor 0.9,
/// growth limited to [0.2, 5]).
pub fn next_step(h: f64, err: f64) -> f64 {
    let fac = if err == 0.0 {
        5.0
    } else {
        (0.9 * err.powf(-1.0 / ERROR_ORDER)).clamp(0.2, 5.0)
    };
    h * fac
}

/// Initial step size (Hairer, Norsett & Wanner, II.4): from the derivative at `t0`.
pub fn initial_step(y: &[f64], f0: &[f64], rtol: f64, atol: f64, span: f64) -> f64 {
    let n = y.len() as f64;
    let (mut d0, mut d1) = (0.0, 0.0);
    for i in 0..y.len() {
        let sc = atol + rtol * y[i].abs();
        d0 += (y[i] / sc).powi(2);
        d1 += (f0[i] / sc).powi(2);
    }
    let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
    let h = if d0 < 1e-5 || d1 < 1e-5 {
        1e-6
    } else {
        0.01 * d0 / d1
    };
    h.min(0.1 * span)
}

/// Degree of the trigger polynomials along a step: quadratic in a quartic dense output.
pub const DEGREE: usize = 8;

/// Finds the first root of a polynomial of degree <= [`DEGREE`] on `[0, 1]` from its values
/// at fixed nodes, by conversion to the Bernstein basis: where all Bernstein coefficients
/// are negative the polynomial is negative (convex-hull property), so no crossing is
/// missed; intervals with one sign change are refined by Newton's method with bisection.
#[derive(Debug, Clone)]
pub struct RootIsolator {
    nodes: [f64; DEGREE + 1],
    /// The interior rows `1..DEGREE` of the inverse collocation matrix, stored by sample:
    /// `by_sample[j].0[k - 1]` is entry `(k, j)`. The end rows are not needed, the end
    /// coefficients being the end samples.
    by_sample: [Column; DEGREE + 1],
    /// `1 / (t[i + k] - t[i])` for `k = 1, 2, 3` (zero past the last node): the
    /// divided differences of a cubic through four neighbouring nodes
    /// ([`Self::refine_hint`]).
    gaps: [[f64; 3]; DEGREE],
}

/// The `DEGREE - 1` interior entries of a column of the inverse collocation matrix, and one
/// of padding (zero), aligned: a column is four aligned vector registers, each multiplied
/// straight from memory. (Seven unaligned lanes took more instructions than eight aligned
/// ones; the padding lane's products are never read.)
#[derive(Debug, Clone, Copy, Default)]
#[repr(align(16))]
struct Column([f64; DEGREE]);

impl Default for RootIsolator {
    fn default() -> Self {
        Self::new()
    }
}

fn binomial(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

impl RootIsolator {
    /// Chebyshev–Lobatto nodes on `[0, 1]` and the inverse Bernstein collocation matrix.
    pub fn new() -> Self {
        let m = DEGREE;
        let mut nodes = [0.0; DEGREE + 1];
        for (j, node) in nodes.iter_mut().enumerate() {
            *node = 0.5 * (1.0 - (std::f64::consts::PI * j as f64 / m as f64).cos());
        }
        nodes[0] = 0.0;
        nodes[m] = 1.0;
        let v = DMatrix::from_fn(m + 1, m + 1, |j, k| {
            binomial(m, k) * nodes[j].powi(k as i32) * (1.0 - nodes[j]).powi((m - k) as i32)
        });
        let inv = v
            .try_inverse()
            .expect("Bernstein collocation matrix is invertible");
        let mut by_sample = [Column::default(); DEGREE + 1];
        for (j, column) in by_sample.iter_mut().enumerate() {
            for (k, e) in column.0.iter_mut().enumerate().take(DEGREE - 1) {
                *e = inv[(k + 1, j)];
            }
        }
        let gaps = std::array::from_fn(|i| {
            std::array::from_fn(|k| {
                if i + k < DEGREE {
                    1.0 / (nodes[i + k + 1] - nodes[i])
                } else {
                    0.0
                }
            })
        });
        RootIsolator {
            nodes,
            by_sample,
            gaps,
        }
    }

    /// The sample nodes in `[0, 1]` (first 0, last 1).
    pub fn nodes(&self) -> &[f64; DEGREE + 1] {
        &self.nodes
    }

    /// Bernstein coefficients of the polynomial through `samples` at [`Self::nodes`].
    ///
    /// Each interior coefficient `k` is the sum of `m[k][j] * samples[j]` over `j` in
    /// ascending order, the first product being the start (a sum started from `-0.0`, as
    /// `Iterator::sum` does, gives the same bits: `-0.0 + p == p` for every `p`). The
    /// matrix is stored by sample, so the interior coefficients are accumulated side by
    /// side, a column at a time (as vector lanes); the end coefficients are the end
    /// samples themselves.
    #[inline]
    pub fn bernstein(&self, samples: &[f64; DEGREE + 1]) -> [f64; DEGREE + 1] {
        let mut acc = [0.0; DEGREE];
        for (a, &m) in acc.iter_mut().zip(&self.by_sample[0].0) {
            *a = m * samples[0];
        }
        for (column, &s) in self.by_sample[1..].iter().zip(&samples[1..]) {
            for (a, &m) in acc.iter_mut().zip(&column.0) {
                *a += m * s;
            }
        }
        let mut b = [0.0; DEGREE + 1];
        b[0] = samples[0];
        b[1..DEGREE].copy_from_slice(&acc[..DEGREE - 1]);
        b[DEGREE] = samples[DEGREE];
        b
    }

    /// A lower bound of the first root, without locating it: `None` when the polynomial
    /// is negative on `[0, 1]` (every Bernstein coefficient negative), `Some(0)` when it
    /// starts at or above zero, else `-b_0 / s` with `s` the largest slope from the first
    /// coefficient to another (the polynomial lies below `b_0 + s theta`).
    pub fn root_lower_bound(&self, samples: &[f64; DEGREE + 1]) -> Option<f64> {
        if samples[0] >= 0.0 {
            return Some(0.0);
        }
        Self::lower_bound_of(&self.bernstein(samples))
    }

    /// Whether the polynomial with Bernstein coefficients `b` can be `>= 0` somewhere
    /// on `[0, 1]` (not every coefficient negative): exactly when
    /// [`Self::lower_bound_of`] is `Some`.
    #[inline]
    pub fn may_cross(b: &[f64; DEGREE + 1]) -> bool {
        !b.iter().all(|&c| c < 0.0)
    }

    /// [`Self::root_lower_bound`] from the Bernstein coefficients ([`Self::bernstein`]).
    pub fn lower_bound_of(b: &[f64; DEGREE + 1]) -> Option<f64> {
        if b[0] >= 0.0 {
            return Some(0.0);
        }
        if b.iter().all(|&c| c < 0.0) {
            return None;
        }
        // The largest slope by compare-and-select, `if v > m { v } else { m }`: the same
        // number as `f64::max` (a NaN slope is skipped by both, and no slope is `-0`:
        // `b[k] - b[0]` is `+0` when they are equal).
        // Dividing by 1, 2, 4 or 8 is multiplying by its exact inverse (the same number):
        // four divisions fewer.
        const INV: [f64; DEGREE + 1] = [0.0, 1.0, 0.5, 0.0, 0.25, 0.0, 0.0, 0.0, 0.125];
        let slope = (1..=DEGREE)
            .map(|k| {
                let v = (b[k] - b[0]) * DEGREE as f64;
                if k.is_power_of_two() {
                    v * INV[k]
                } else {
                    v / k as f64
                }
            })
            .fold(f64::NEG_INFINITY, |m, v| if v > m { v } else { m });
        Some((-b[0] / slope).clamp(0.0, 1.0))
    }

    /// The smallest `theta` in `[0, 1]` where the polynomial is `>= 0`, if any, to within a
    /// few units in the last place.
    pub fn first_root(&self, samples: &[f64; DEGREE + 1]) -> Option<f64> {
        if samples[0] >= 0.0 {
            return Some(0.0);
        }
        self.first_root_of(samples, &self.bernstein(samples))
    }

    /// [`Self::first_root`] with the samples' Bernstein coefficients `b` already taken
    /// ([`Self::bernstein`]), so that a caller who screened them ([`Self::may_cross`],
    /// [`Self::lower_bound_of`]) does not convert twice.
    pub fn first_root_of(&self, samples: &[f64; DEGREE + 1], b: &[f64; DEGREE + 1]) -> Option<f64> {
        if samples[0] >= 0.0 {
            return Some(0.0);
        }
        if b.iter().all(|&c| c < 0.0) {
            return None;
        }
        // A starting guess for Newton: from the secant between the first pair of samples
        // that changes sign, the root of the cubic through the four samples around it (a
        // crossing between nodes has no such pair; then the secant of the end values is
        // used). On the paper scenario the guess is close enough for one pass of Newton's
        // method on the whole polynomial in nine roots of ten; from the secant alone it
        // took three.
        let hint = (1..=DEGREE).find(|&j| samples[j] >= 0.0).map(|j| {
            let (t0, t1) = (self.nodes[j - 1], self.nodes[j]);
            let (s0, s1) = (samples[j - 1], samples[j]);
            if s0 < 0.0 && s1 > s0 {
                let secant = t0 + (t1 - t0) * (-s0 / (s1 - s0));
                self.refine_hint(samples, j, secant)
            } else {
                t1
            }
        });
        search(b, 0.0, 1.0, 0, hint)
    }

    /// A starting guess for Newton's method on the whole polynomial: the root of the cubic
    /// through the four samples around the first sign change (between nodes `j - 1` and
    /// `j`), by two Newton steps from `secant`. A guess outside `[t[j - 1], t[j]]`, or not
    /// finite, gives `secant` back; the search that uses it is safeguarded either way.
    #[inline]
    fn refine_hint(&self, samples: &[f64; DEGREE + 1], j: usize, secant: f64) -> f64 {
        let a = j.saturating_sub(2).min(DEGREE - 3);
        let t = &self.nodes[a..a + 4];
        let g = &samples[a..a + 4];
        let r = &self.gaps;
        // Divided differences of the cubic in Newton form.
        let d01 = (g[1] - g[0]) * r[a][0];
        let d12 = (g[2] - g[1]) * r[a + 1][0];
        let d23 = (g[3] - g[2]) * r[a + 2][0];
        let d012 = (d12 - d01) * r[a][1];
        let d123 = (d23 - d12) * r[a + 1][1];
        let d0123 = (d123 - d012) * r[a][2];
        let mut x = secant;
        for _ in 0..2 {
            let (u0, u1, u2) = (x - t[0], x - t[1], x - t[2]);
            let q2 = d012 + u2 * d0123;
            let q1 = d01 + u1 * q2;
            let p = g[0] + u0 * q1;
            let dp = q1 + u0 * (q2 + u1 * d0123);
            x -= p / dp;
        }
        if x >= self.nodes[j - 1] && x <= self.nodes[j] {
            x
        } else {
            secant
        }
    }
}

fn split(c: &[f64; DEGREE + 1]) -> ([f64; DEGREE + 1], [f64; DEGREE + 1]) {
    let mut w = *c;
    let mut left = [0.0; DEGREE + 1];
    let mut right = [0.0; DEGREE + 1];
    left[0] = w[0];
    right[DEGREE] = w[DEGREE];
    for r in 1..=DEGREE {
        for i in 0..=DEGREE - r {
            w[i] = 0.5 * (w[i] + w[i + 1]);
        }
        left[r] = w[0];
        right[DEGREE - r] = w[DEGREE - r];
    }
    (left, right)
}

fn search(c: &[f64; DEGREE + 1], lo: f64, hi: f64, depth: u32, hint: Option<f64>) -> Option<f64> {
    if c[0] >= 0.0 {
        return Some(lo);
    }
    if c.iter().all(|&v| v < 0.0) {
        return None;
    }
    let variations = c
        .windows(2)
        .filter(|w| (w[0] < 0.0) != (w[1] < 0.0))
        .count();
    if variations == 1 {
        // c[0] < 0 and a single change of sign: exactly one root, c[DEGREE] >= 0.
        return Some(lo + (hi - lo) * newton_bisect(c, hint.map(|h| (h - lo) / (hi - lo))));
    }
    if depth >= 52 {
        return Some(hi);
    }
    let mid = 0.5 * (lo + hi);
    let (l, r) = split(c);
    search(&l, lo, mid, depth + 1, None).or_else(|| search(&r, mid, hi, depth + 1, None))
}

/// Value and derivative of a Bernstein polynomial at `s` (the reference loop's).
#[cfg(test)]
fn value_and_slope(c: &[f64; DEGREE + 1], s: f64) -> (f64, f64) {
    let (f, df, _) = value_slope_curvature(c, s);
    (f, df)
}

/// Value, derivative and second derivative of a Bernstein polynomial at `s` (one de
/// Casteljau pass; `f'' = DEGREE (DEGREE - 1) (w_2 - 2 w_1 + w_0)` at the level before
/// the last two).
///
/// Each level is computed from a copy of the one before, over all `DEGREE` entries: its
/// entries do not depend on each other, so a level runs as a few vector operations. The
/// entries a level needs (`0..=DEGREE - r`) are the same numbers as in the triangle
/// computed in place; those past it are convex combinations of the coefficients (finite,
/// never read for the result).
#[inline]
fn value_slope_curvature(c: &[f64; DEGREE + 1], s: f64) -> (f64, f64, f64) {
    let t = 1.0 - s;
    let mut w = *c;
    for _ in 1..DEGREE - 1 {
        let prev = w;
        for i in 0..DEGREE {
            w[i] = t * prev[i] + s * prev[i + 1];
        }
    }
    let d2f = (DEGREE * (DEGREE - 1)) as f64 * (w[2] - 2.0 * w[1] + w[0]);
    let prev = w;
    for i in 0..DEGREE {
        w[i] = t * prev[i] + s * prev[i + 1];
    }
    (t * w[0] + s * w[1], DEGREE as f64 * (w[1] - w[0]), d2f)
}

/// Root of a Bernstein polynomial on [0, 1] with `f(0) < 0 <= f(1)` by Newton's method
/// safeguarded with bisection (the bracket always holds the root).
fn newton_bisect(c: &[f64; DEGREE + 1], hint: Option<f64>) -> f64 {
    let (mut a, mut b) = (0.0_f64, 1.0_f64);
    let (fa, fb) = (c[0], c[DEGREE]);
    let secant = if fb > fa { -fa / (fb - fa) } else { 0.5 };
    let mut s = hint.filter(|h| *h > 0.0 && *h < 1.0).unwrap_or(secant);
    // Below this the polynomial's value is rounding noise (a few ulps of its coefficients).
    // The largest magnitude taken as `if a > m { a } else { m }`: the same number as
    // `m.max(a)` from `m = 0` (a NaN is skipped by both, and no magnitude is `-0`), in one
    // compare-and-select each instead of `f64::max`'s NaN handling.
    let largest = c.iter().fold(0.0_f64, |m, v| {
        let a = v.abs();
        if a > m {
            a
        } else {
            m
        }
    });
    let noise = 16.0 * f64::EPSILON * largest;
    for _ in 0..60 {
        let (f, df, d2f) = value_slope_curvature(c, s);
        if f.abs() <= noise {
            return s;
        }
        if f > 0.0 {
            b = s;
        } else {
            a = s;
        }
        let step = f / df;
        if step.abs() <= 1e-14 {
            return s - step;
        }
        let mut next = s - step;
        let newton = next > a && next < b;
        if !newton {
            next = 0.5 * (a + b);
        }
        if b - a <= 1e-15 {
            return next;
        }
        // After a small Newton step the value is about `f'' step^2 / 2` (the step
        // removed the linear term): when that is below half the noise level, the next
        // pass would find `|f(next)| <= noise` and return `next`, so it is returned
        // without that pass. The higher terms are below a quarter of the noise level
        // only for steps up to about 1.6e-6 (the cubic one is at most
        // `2688 max|c| |step|^3 / 6`), so larger steps (near an inflection, where `f''`
        // vanishes) always take the pass.
        if newton && step.abs() <= 1e-6 && (d2f * step * step).abs() <= noise {
            return next;
        }
        s = next;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn integrate(rtol: f64, atol: f64) -> (f64, usize) {
        // y' = -y + sin(t), y(0) = 1 on [0, 10].
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| dy[0] = -y[0] + t.sin();
        let mut s = Dopri5::new(1);
        let mut y = vec![1.0];
        let mut t = 0.0;
        f(t, &y, &mut s.k[0]);
        let mut h = initial_step(&y, &s.k[0], rtol, atol, 10.0);
        let mut steps = 0;
        while t < 10.0 {
            h = h.min(10.0 - t);
            let err = s.attempt(&mut f, t, &y, h, rtol, atol);
            if err <= 1.0 {
                s.accept(t, &y, h);
                t += h;
                y.copy_from_slice(&s.ynew);
                s.fsal();
                steps += 1;
            }
            h = next_step(h, err);
        }
        let exact = 1.5 * (-10f64).exp() + 0.5 * (10f64.sin() - 10f64.cos());
        ((y[0] - exact).abs(), steps)
    }

    #[test]
    fn converges_with_tolerance() {
        let (e6, _) = integrate(1e-6, 1e-9);
        let (e10, n10) = integrate(1e-10, 1e-13);
        assert!(e6 < 1e-5, "{e6}");
        assert!(e10 < 1e-9, "{e10}");
        assert!(e10 < e6);
        assert!(n10 > 50);
    }

    #[test]
    fn dense_output_is_fourth_order() {
        // y' = y from 0 with h = 0.1: interpolation error ~ h^5.
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = y[0];
        let mut s = Dopri5::new(1);
        let y = vec![1.0];
        f(0.0, &y, &mut s.k[0]);
        s.attempt(&mut f, 0.0, &y, 0.1, 1e-6, 1e-6);
        s.accept(0.0, &y, 0.1);
        let mut out = [0.0];
        for theta in [0.0, 0.25, 0.5, 0.9, 1.0] {
            s.dense(theta, &mut out);
            assert!((out[0] - (0.1 * theta).exp()).abs() < 1e-7, "theta {theta}");
        }
        s.dense(1.0, &mut out);
        assert_eq!(out[0], s.ynew[0]);
    }

    #[test]
    fn root_isolator_finds_first_root_and_misses_none() {
        let iso = RootIsolator::new();
        let sample = |p: &dyn Fn(f64) -> f64| {
            let mut s = [0.0; DEGREE + 1];
            for (v, &th) in s.iter_mut().zip(iso.nodes()) {
                *v = p(th);
            }
            s
        };
        // Two roots at 0.3 and 0.35, both inside the step, negative at both ends.
        let p = |t: f64| -(t - 0.3) * (t - 0.35) * (1.0 + t * t);
        let r = iso.first_root(&sample(&p)).unwrap();
        assert!((r - 0.3).abs() < 1e-12, "{r}");
        assert!(p(r).abs() < 1e-15);
        // Never non-negative.
        let q = |t: f64| -1e-3 - (t - 0.5) * (t - 0.5);
        assert_eq!(iso.first_root(&sample(&q)), None);
        // A single crossing at 0.7 with a degree-8 polynomial.
        let w = |t: f64| (t - 0.7) * (1.0 + t.powi(7));
        let r = iso.first_root(&sample(&w)).unwrap();
        assert!((r - 0.7).abs() < 1e-12, "{r}");
    }
    #[test]
    fn root_lower_bound_is_a_bound_and_exact_on_a_line() {
        let iso = RootIsolator::new();
        let sample = |p: &dyn Fn(f64) -> f64| {
            let mut s = [0.0; DEGREE + 1];
            for (v, &th) in s.iter_mut().zip(iso.nodes()) {
                *v = p(th);
            }
            s
        };
        // A line through 0.4: every Bernstein slope is the line's, the bound is the root.
        let line = |t: f64| 2.5 * (t - 0.4);
        let b = iso.root_lower_bound(&sample(&line)).unwrap();
        assert!((b - 0.4).abs() < 1e-12, "{b}");
        // Curved: below the first root, and not far below it.
        let w = |t: f64| (t - 0.7) * (1.0 + t.powi(7));
        let b = iso.root_lower_bound(&sample(&w)).unwrap();
        assert!(b <= 0.7 && b > 0.2, "{b}");
        assert_eq!(
            iso.root_lower_bound(&sample(&|t: f64| t - 1e-3 + 1.0)),
            Some(0.0)
        );
        assert_eq!(iso.root_lower_bound(&sample(&|t: f64| -1.0 - t)), None);
    }

    /// Deterministic pseudo-random numbers (xorshift64*) for the bit-for-bit comparisons.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let u = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11;
            u as f64 / (1u64 << 53) as f64
        }

        /// Values of mixed signs and magnitudes, with some exact zeros of either sign.
        fn value(&mut self) -> f64 {
            let (r, scale) = (self.next(), 10f64.powi((self.next() * 12.0) as i32 - 6));
            match (self.next() * 20.0) as u32 {
                0 => 0.0,
                1 => -0.0,
                _ => (2.0 * r - 1.0) * scale,
            }
        }
    }

    fn same_bits(a: &[f64], b: &[f64]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// The integrator as it was written before its loops were arranged for vectorisation:
    /// one loop per stage over the components, the dense-output coefficients stored per
    /// component.
    struct Reference {
        k: [Vec<f64>; 7],
        ynew: Vec<f64>,
        err: Vec<f64>,
        rcont: Vec<[f64; 5]>,
    }

    impl Reference {
        fn new(n: usize) -> Self {
            let v = || vec![0.0; n];
            Reference {
                k: [v(), v(), v(), v(), v(), v(), v()],
                ynew: v(),
                err: v(),
                rcont: vec![[0.0; 5]; n],
            }
        }

        #[allow(clippy::needless_range_loop)]
        fn attempt<F: FnMut(f64, &[f64], &mut [f64])>(
            &mut self,
            f: &mut F,
            (t, y, h): (f64, &[f64], f64),
            rtol: f64,
            atol: f64,
        ) -> f64 {
            let n = y.len();
            let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
            let mut yt = vec![0.0; n];
            for i in 0..n {
                yt[i] = y[i] + h * A21 * k1[i];
            }
            f(t + C2 * h, &yt, k2);
            for i in 0..n {
                yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            f(t + C3 * h, &yt, k3);
            for i in 0..n {
                yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            f(t + C4 * h, &yt, k4);
            for i in 0..n {
                yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            f(t + C5 * h, &yt, k5);
            for i in 0..n {
                yt[i] = y[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            f(t + h, &yt, k6);
            let yn = &mut self.ynew;
            for i in 0..n {
                yn[i] = y[i]
                    + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
            }
            f(t + h, yn, k7);
            let mut err = 0.0;
            for i in 0..n {
                let e = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                self.err[i] = e;
                let sc = atol + rtol * y[i].abs().max(yn[i].abs());
                err += (e / sc) * (e / sc);
            }
            (err / n as f64).sqrt()
        }

        fn accept(&mut self, y: &[f64], h: f64) {
            let [k1, _k2, k3, k4, k5, k6, k7] = &self.k;
            for i in 0..y.len() {
                let ydiff = self.ynew[i] - y[i];
                let bspl = h * k1[i] - ydiff;
                self.rcont[i] = [
                    y[i],
                    ydiff,
                    bspl,
                    ydiff - h * k7[i] - bspl,
                    h * (D1 * k1[i]
                        + D3 * k3[i]
                        + D4 * k4[i]
                        + D5 * k5[i]
                        + D6 * k6[i]
                        + D7 * k7[i]),
                ];
            }
        }

        fn dense(&self, theta: f64, out: &mut [f64]) {
            let t1 = 1.0 - theta;
            for (o, r) in out.iter_mut().zip(&self.rcont) {
                *o = r[0] + theta * (r[1] + t1 * (r[2] + theta * (r[3] + t1 * r[4])));
            }
        }
    }

    #[test]
    fn dopri5_matches_the_per_component_loops_bit_for_bit() {
        for n in [1, 5, 12, 13] {
            // A nonlinear system coupling every component to its neighbours.
            let mut f = |t: f64, y: &[f64], dy: &mut [f64]| {
                for i in 0..y.len() {
                    let next = y[(i + 1) % y.len()];
                    dy[i] = -0.7 * y[i] + (t + next).sin() - 0.1 * y[i] * y[i] * next;
                }
            };
            let mut rng = Rng(0x9e37_79b9_7f4a_7c15 ^ n as u64);
            let (mut s, mut r) = (Dopri5::new(n), Reference::new(n));
            let mut y: Vec<f64> = (0..n).map(|_| rng.value()).collect();
            let (mut t, mut h) = (0.3, 0.05);
            f(t, &y, &mut s.k[0]);
            r.k[0].copy_from_slice(&s.k[0]);
            for _ in 0..40 {
                let err = s.attempt(&mut f, t, &y, h, 1e-7, 1e-9);
                let err_ref = r.attempt(&mut f, (t, &y, h), 1e-7, 1e-9);
                assert_eq!(err.to_bits(), err_ref.to_bits(), "n {n}");
                assert!(same_bits(&s.ynew, &r.ynew) && same_bits(&s.err, &r.err));
                for (a, b) in s.k.iter().zip(&r.k) {
                    assert!(same_bits(a, b));
                }
                if err <= 1.0 {
                    s.accept(t, &y, h);
                    r.accept(&y, h);
                    for theta in [0.0, 0.1, 0.5, 0.77, 1.0, rng.next()] {
                        // Shorter, equal and longer outputs than the system.
                        for len in [n / 2, n, n + 3] {
                            let (mut a, mut b) = (vec![7.0; len], vec![7.0; len]);
                            s.dense(theta, &mut a);
                            r.dense(theta, &mut b);
                            assert!(same_bits(&a, &b), "n {n} theta {theta} len {len}");
                        }
                        let mut all = vec![0.0; n];
                        r.dense(theta, &mut all);
                        for (i, v) in all.iter().enumerate() {
                            assert_eq!(s.dense_component(theta, i).to_bits(), v.to_bits());
                        }
                    }
                    t += h;
                    y.copy_from_slice(&s.ynew);
                    s.fsal();
                    let last = r.k[6].clone();
                    r.k[0].copy_from_slice(&last);
                }
                h = next_step(h, err);
            }
        }
    }

    #[test]
    fn bernstein_is_the_row_sums_bit_for_bit() {
        let iso = RootIsolator::new();
        // The full inverse collocation matrix, rebuilt as `RootIsolator::new` builds it.
        let nodes = *iso.nodes();
        let v = DMatrix::from_fn(DEGREE + 1, DEGREE + 1, |j, k| {
            binomial(DEGREE, k)
                * nodes[j].powi(k as i32)
                * (1.0 - nodes[j]).powi((DEGREE - k) as i32)
        });
        let inv = v.try_inverse().unwrap();
        let mut rng = Rng(12345);
        for _ in 0..2000 {
            let samples: [f64; DEGREE + 1] = std::array::from_fn(|_| rng.value());
            let mut b = [0.0; DEGREE + 1];
            for (k, bk) in b.iter_mut().enumerate() {
                *bk = (0..=DEGREE).map(|j| inv[(k, j)] * samples[j]).sum();
            }
            b[0] = samples[0];
            b[DEGREE] = samples[DEGREE];
            assert!(same_bits(&iso.bernstein(&samples), &b), "{samples:?}");
        }
    }

    /// Root finding as it was written: `f64::max` for the noise level, and a last pass
    /// that confirms `|f(next)| <= noise` where the code under test stops on the
    /// predicted value `f'' step^2 / 2`.
    fn newton_bisect_reference(c: &[f64; DEGREE + 1], hint: Option<f64>) -> f64 {
        let (mut a, mut b) = (0.0_f64, 1.0_f64);
        let (fa, fb) = (c[0], c[DEGREE]);
        let secant = if fb > fa { -fa / (fb - fa) } else { 0.5 };
        let mut s = hint.filter(|h| *h > 0.0 && *h < 1.0).unwrap_or(secant);
        let noise = 16.0 * f64::EPSILON * c.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for _ in 0..60 {
            let (f, df) = value_and_slope(c, s);
            if f.abs() <= noise {
                return s;
            }
            if f > 0.0 {
                b = s;
            } else {
                a = s;
            }
            let step = f / df;
            if step.abs() <= 1e-14 {
                return s - step;
            }
            let mut next = s - step;
            if !(next > a && next < b) {
                next = 0.5 * (a + b);
            }
            if b - a <= 1e-15 {
                return next;
            }
            s = next;
        }
        s
    }

    /// The secant between the samples around the first sign change, and the sign change's
    /// node index (as `first_root_of` takes them).
    fn secant_hint(iso: &RootIsolator, s: &[f64; DEGREE + 1]) -> (usize, f64) {
        let j = (1..=DEGREE).find(|&j| s[j] >= 0.0).expect("a sign change");
        let (t0, t1) = (iso.nodes[j - 1], iso.nodes[j]);
        (j, t0 + (t1 - t0) * (-s[j - 1] / (s[j] - s[j - 1])))
    }

    #[test]
    fn the_refined_hint_is_the_root_of_a_cubic() {
        // Cubics with one root in [0, 1], increasing there, curved both ways: the refined
        // hint (two Newton steps on the cubic through four samples, which is the cubic
        // itself) is far closer to the root than the secant it starts from. (Two steps
        // from a secant off by e leave about (f'' / 2 f')^3 e^4: here below 1e-6, and
        // below e / 1000.)
        let iso = RootIsolator::new();
        let mut rng = Rng(4242);
        let mut checked = 0;
        for _ in 0..2000 {
            let r = 0.02 + 0.96 * rng.next();
            let (b, c) = (2.0 * rng.next() - 1.0, 0.5 * rng.next() - 0.25);
            let p = |t: f64| (t - r) * (1.0 + b * (t - r) + c * (t - r) * (t - r));
            if (0..=100).any(|k| {
                let t = k as f64 / 100.0;
                1.0 + 2.0 * b * (t - r) + 3.0 * c * (t - r) * (t - r) <= 0.1
            }) {
                continue; // not clearly increasing on [0, 1]
            }
            let s = iso.nodes().map(p);
            let (j, secant) = secant_hint(&iso, &s);
            let hint = iso.refine_hint(&s, j, secant);
            assert!(hint >= iso.nodes[j - 1] && hint <= iso.nodes[j]);
            let (e_sec, e_hint) = ((secant - r).abs(), (hint - r).abs());
            assert!(
                e_hint <= 1e-6 && e_hint <= 1e-3 * e_sec.max(1e-9),
                "root {r}: secant off by {e_sec:e}, hint by {e_hint:e}"
            );
            checked += 1;
        }
        assert!(checked > 1000, "{checked}");
    }

    #[test]
    fn the_refined_hint_is_two_newton_steps_on_the_cubic_through_the_four_samples() {
        // An independent reference: the cubic through nodes a..=a + 3 around the sign
        // change in Lagrange form (a = j - 2, kept inside the nodes), two Newton steps on
        // it from the secant, the gap's fallback. Smooth polynomials of degree 6 with one
        // root, so that the four nodes taken decide the cubic.
        let iso = RootIsolator::new();
        let mut rng = Rng(2024);
        let t = iso.nodes;
        let mut checked = 0;
        for _ in 0..2000 {
            let r = 0.01 + 0.98 * rng.next();
            let (b, c, d) = (
                rng.next() - 0.5,
                2.0 * rng.next() - 1.0,
                4.0 * rng.next() - 2.0,
            );
            let f = |x: f64| {
                let u = x - r;
                u * (1.0 + b * u + c * u.powi(3) + d * u.powi(5))
            };
            let s = t.map(f);
            let Some(j) = (1..=DEGREE).find(|&j| s[j] >= 0.0) else {
                continue;
            };
            if !(s[j - 1] < 0.0 && s[j] > s[j - 1]) {
                continue;
            }
            let (_, secant) = secant_hint(&iso, &s);
            let a = j.saturating_sub(2).min(DEGREE - 3);
            let lagrange = |x: f64| {
                let (mut p, mut dp) = (0.0, 0.0);
                for i in a..a + 4 {
                    let others: Vec<usize> = (a..a + 4).filter(|&k| k != i).collect();
                    let den: f64 = others.iter().map(|&k| t[i] - t[k]).product();
                    let num: f64 = others.iter().map(|&k| x - t[k]).product();
                    let dnum: f64 = others
                        .iter()
                        .map(|&m| {
                            others
                                .iter()
                                .filter(|&&k| k != m)
                                .map(|&k| x - t[k])
                                .product::<f64>()
                        })
                        .sum();
                    p += s[i] * num / den;
                    dp += s[i] * dnum / den;
                }
                (p, dp)
            };
            let mut x = secant;
            for _ in 0..2 {
                let (p, dp) = lagrange(x);
                x -= p / dp;
            }
            let reference = if x >= t[j - 1] && x <= t[j] {
                x
            } else {
                secant
            };
            let hint = iso.refine_hint(&s, j, secant);
            assert!(
                (hint - reference).abs() <= 1e-12,
                "root {r}, gap {j}: hint {hint}, reference {reference}"
            );
            checked += 1;
        }
        assert!(checked > 1500, "{checked}");
    }

    #[test]
    fn the_refined_hint_stays_in_its_gap_and_moves_the_root_by_rounding_only() {
        // Random samples with a sign change, some with special values: the hint never
        // leaves the gap of the sign change, and the root found from it is the root found
        // from the secant to within the polynomial's rounding (the search is safeguarded:
        // the hint only decides where Newton's method starts).
        let iso = RootIsolator::new();
        let mut rng = Rng(99);
        let mut specials = [f64::NAN, f64::INFINITY, -f64::INFINITY, -0.0, 0.0]
            .into_iter()
            .cycle();
        let mut special_in_window = 0;
        for round in 0..3000 {
            let mut s: [f64; DEGREE + 1] = std::array::from_fn(|_| rng.value());
            s[0] = -s[0].abs() - 1e-3;
            s[DEGREE] = s[DEGREE].abs() + 1e-3;
            let (j, secant) = secant_hint(&iso, &s);
            if !(s[j - 1] < 0.0 && s[j] > s[j - 1]) {
                continue; // first_root_of takes the node itself, not a secant
            }
            if round % 3 == 0 {
                // A special value among the cubic's four samples, away from the two that
                // bracket the sign change (which the secant is taken from).
                let a = j.saturating_sub(2).min(DEGREE - 3);
                if let Some(k) = (a..a + 4).find(|&k| k != j - 1 && k != j) {
                    s[k] = specials.next().expect("cycled");
                    special_in_window += 1;
                }
            }
            let hint = iso.refine_hint(&s, j, secant);
            assert!(
                hint >= iso.nodes[j - 1] && hint <= iso.nodes[j],
                "{hint} outside gap {j} of {s:?}"
            );
            let b = iso.bernstein(&s);
            if b.iter().any(|v| !v.is_finite()) {
                continue;
            }
            let variations = b
                .windows(2)
                .filter(|w| (w[0] < 0.0) != (w[1] < 0.0))
                .count();
            if variations != 1 {
                continue; // bisected before Newton's method, without the hint
            }
            let (from_hint, from_secant) = (
                newton_bisect(&b, Some(hint)),
                newton_bisect(&b, Some(secant)),
            );
            let largest = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            let value = |x: f64| value_slope_curvature(&b, x).0.abs();
            assert!(
                value(from_hint) <= 64.0 * f64::EPSILON * largest
                    || (from_hint - from_secant).abs() <= 1e-12,
                "{s:?}: {from_hint} vs {from_secant}"
            );
        }
        assert!(special_in_window > 500, "{special_in_window}");
    }

    #[test]
    fn newton_near_an_inflection_takes_its_confirming_pass() {
        // f'' vanishes at s = 0.5, where the first Newton step (0.1) is large: the
        // predicted value f'' step^2 / 2 is rounding only, and the step must not be
        // taken as the root.
        let f = |s: f64| (s - 0.5).powi(3) + 0.01 * (s - 0.5) + 0.001;
        let iso = RootIsolator::new();
        let b = iso.bernstein(&iso.nodes().map(f));
        let (mut lo, mut hi) = (0.0_f64, 0.5_f64);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let r = newton_bisect(&b, Some(0.5));
        assert!((r - hi).abs() < 1e-12, "root {r}, expected {hi}");
    }

    #[test]
    fn root_search_matches_f64_max_bit_for_bit() {
        let mut rng = Rng(777);
        let mut specials = [f64::NAN, f64::INFINITY, -f64::INFINITY, -0.0, 0.0].into_iter();
        for round in 0..3000 {
            // Negative first, one or more changes of sign after; now and then a special value.
            let mut c: [f64; DEGREE + 1] = std::array::from_fn(|_| rng.value());
            c[0] = -c[0].abs() - 1e-3;
            c[DEGREE] = c[DEGREE].abs();
            if round % 7 == 0 {
                let k = 1 + (rng.next() * (DEGREE - 1) as f64) as usize;
                c[k] = specials.next().unwrap_or(c[k]);
            }
            let hint = Some(rng.next());
            let (x, y) = (newton_bisect(&c, hint), newton_bisect_reference(&c, hint));
            assert_eq!(x.to_bits(), y.to_bits(), "{c:?}");
            let reference = if c.iter().all(|&v| v < 0.0) {
                None
            } else {
                let slope = (1..=DEGREE)
                    .map(|k| (c[k] - c[0]) * DEGREE as f64 / k as f64)
                    .fold(f64::NEG_INFINITY, f64::max);
                Some((-c[0] / slope).clamp(0.0, 1.0))
            };
            let bound = RootIsolator::lower_bound_of(&c);
            assert_eq!(
                bound.map(f64::to_bits),
                reference.map(f64::to_bits),
                "{c:?}"
            );
        }
    }
}
