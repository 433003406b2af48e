//! The Euler update `y += h dy` with the sums the guards and the maxima need: in index
//! order (the fixed-size paths) or over [`LANES`] partial sums ([`UpdateSums`], any size).

/// The Euler update `y += h dy` with `(||dx||^2, ||dz||^2, ||y||^2)` of the new state, each
/// sum taken in index order (the fixed-size paths: bit-identical to the code they replace).
#[inline(always)]
pub(super) fn euler_update_in_order(
    y: &mut [f64],
    dy: &[f64],
    n: usize,
    h: f64,
) -> (f64, f64, f64) {
    let (mut dx2, mut dz2, mut y2) = (0.0, 0.0, 0.0);
    let (yx, yrest) = y.split_at_mut(n);
    let (yz, yrest) = yrest.split_at_mut(n);
    for (v, d) in yx.iter_mut().zip(&dy[..n]) {
        dx2 += d * d;
        *v += h * d;
        y2 += *v * *v;
    }
    for (v, d) in yz.iter_mut().zip(&dy[n..2 * n]) {
        dz2 += d * d;
        *v += h * d;
        y2 += *v * *v;
    }
    for (v, d) in yrest.iter_mut().zip(&dy[2 * n..]) {
        *v += h * d;
        y2 += *v * *v;
    }
    (dx2, dz2, y2)
}

/// Partial sums per lane in [`euler_update_lanes`].
pub(super) const LANES: usize = 8;

/// What [`euler_update_lanes`] returns besides the new state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct UpdateSums {
    pub dx2: f64,
    pub dz2: f64,
    pub y2: f64,
    /// The smallest internal variable of the new state (`+inf` with none).
    pub min_internal: f64,
}

/// [`euler_update_in_order`] for any size, each sum split over [`LANES`] partial sums
/// (the lanes of one vector register) that are added at the end: the update runs at the
/// speed of memory instead of waiting for each addition of one long sum. The sums differ
/// from the in-order ones only by rounding; they serve as the divergence guard and the
/// largest derivative (`M_x`, `M_z`). The same pass takes the smallest of the `2 m`
/// internal variables that follow `x` and `z` (a minimum does not depend on the order).
///
/// On x86-64 with AVX2 the same code runs compiled for AVX2's wider registers (the same
/// operations in the same order, without fused multiply-adds: the same numbers).
#[inline]
pub(super) fn euler_update_lanes(
    y: &mut [f64],
    dy: &[f64],
    n: usize,
    m: usize,
    h: f64,
) -> UpdateSums {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked above).
        return unsafe { euler_update_lanes_avx2(y, dy, n, m, h) };
    }
    euler_update_lanes_portable(y, dy, n, m, h)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn euler_update_lanes_avx2(
    y: &mut [f64],
    dy: &[f64],
    n: usize,
    m: usize,
    h: f64,
) -> UpdateSums {
    euler_update_lanes_portable(y, dy, n, m, h)
}

#[inline(always)]
fn euler_update_lanes_portable(
    y: &mut [f64],
    dy: &[f64],
    n: usize,
    m: usize,
    h: f64,
) -> UpdateSums {
    #[inline(always)]
    fn pass(
        y: &mut [f64],
        dy: &[f64],
        h: f64,
        d2: &mut [f64; LANES],
        y2: &mut [f64; LANES],
        min: Option<&mut [f64; LANES]>,
    ) {
        let mut yc = y.chunks_exact_mut(LANES);
        let mut dc = dy.chunks_exact(LANES);
        let mut none = [0.0; LANES];
        let (track, mn) = match min {
            Some(m) => (true, m),
            None => (false, &mut none),
        };
        for (vs, ds) in (&mut yc).zip(&mut dc) {
            for l in 0..LANES {
                d2[l] += ds[l] * ds[l];
                vs[l] += h * ds[l];
                y2[l] += vs[l] * vs[l];
                if track && vs[l] < mn[l] {
                    mn[l] = vs[l];
                }
            }
        }
        for (v, d) in yc.into_remainder().iter_mut().zip(dc.remainder()) {
            d2[0] += d * d;
            *v += h * d;
            y2[0] += *v * *v;
            if track && *v < mn[0] {
                mn[0] = *v;
            }
        }
    }
    let (mut dx2, mut dz2, mut rest2, mut y2) =
        ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    let mut min = [f64::INFINITY; LANES];
    let (yx, yrest) = y.split_at_mut(n);
    let (yz, yrest) = yrest.split_at_mut(n);
    let (yint, yextra) = yrest.split_at_mut(2 * m);
    pass(yx, &dy[..n], h, &mut dx2, &mut y2, None);
    pass(yz, &dy[n..2 * n], h, &mut dz2, &mut y2, None);
    pass(
        yint,
        &dy[2 * n..2 * n + 2 * m],
        h,
        &mut rest2,
        &mut y2,
        Some(&mut min),
    );
    pass(yextra, &dy[2 * n + 2 * m..], h, &mut rest2, &mut y2, None);
    let sum = |a: [f64; LANES]| a.iter().sum::<f64>();
    UpdateSums {
        dx2: sum(dx2),
        dz2: sum(dz2),
        y2: sum(y2),
        min_internal: min.iter().copied().fold(f64::INFINITY, f64::min),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_update_by_lanes_moves_the_state_as_in_order_and_sums_to_rounding() {
        for n in [1, 7, 8, 9, 100, 1003] {
            let len = 4 * n + 3;
            let y0: Vec<f64> = (0..len)
                .map(|k| ((k * 37 % 101) as f64 - 50.0) * 0.1)
                .collect();
            let dy: Vec<f64> = (0..len)
                .map(|k| ((k * 53 % 89) as f64 - 44.0) * 0.3)
                .collect();
            let (mut a, mut b) = (y0.clone(), y0);
            let s = euler_update_lanes(&mut a, &dy, n, n, 1e-3);
            let r = euler_update_in_order(&mut b, &dy, n, 1e-3);
            assert_eq!(a, b, "n = {n}");
            let min = b[2 * n..4 * n]
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            assert_eq!(s.min_internal, min, "n = {n}");
            let s = (s.dx2, s.dz2, s.y2);
            for (u, v) in [(s.0, r.0), (s.1, r.1), (s.2, r.2)] {
                assert!((u - v).abs() <= 1e-13 * v.abs(), "n = {n}: {u} vs {v}");
            }
            // Not a stale or partial sum: the squares of the new state.
            let direct: f64 = b.iter().map(|v| v * v).sum();
            assert!((s.2 - direct).abs() <= 1e-13 * direct);
        }
    }
}
