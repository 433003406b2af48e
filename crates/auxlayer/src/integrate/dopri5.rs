//! [`Dopri5`], Dormand-Prince 5(4) with FSAL, Hairer's dense output of order 4 and
//! the embedded error of each component, and the step-size control around it.

use super::tableau::*;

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

    /// The five dense-output coefficients of component `i` of the last accepted step
    /// (`[r0, .., r4]`: the value at `theta` is
    /// `r0 + theta (r1 + (1 - theta) (r2 + theta (r3 + (1 - theta) r4)))`).
    pub fn coefficients(&self, i: usize) -> [f64; 5] {
        std::array::from_fn(|k| self.rcont[k].as_slice()[i])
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::testing::{same_bits, Rng};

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
}
