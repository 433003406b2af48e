//! The consensus law of both layers `[system_event_triggered]`, as sparse rows:
//!
//! ```text
//! x_i' = (A x)_i + beta (K zbar)_i + b_i x0 + d_i      (physical agent i)
//! z_i' = (H z)_i - beta (G xbar)_i + beta D_i x0       (virtual agent i)
//! ```
//!
//! The terms that depend on the other layer's held samples are kept as *held inputs*,
//! `cx = beta K zbar + b x0` and `cz = -beta G xbar + beta D x0`. A layer-wide sample
//! recomputes them; a per-agent sample of agent `j` changes them in O(degree of j)
//! (column `j` of `K` or `G`), which is what makes an event cheap at scale.

use crate::sparse::Csr;

/// The two layers' coupling: `A = -(L_x + B)`, `H`, `K`, `G`, `b`, `D = G 1`, `beta`, `x0`.
#[derive(Debug, Clone)]
pub struct ConsensusLaw {
    /// `A = -(L_x + B)`.
    pub a: Csr,
    /// `H`.
    pub h: Csr,
    /// `K`.
    pub k: Csr,
    /// `G`.
    pub g: Csr,
    /// Pinning gains `b_i`.
    pub b: Vec<f64>,
    /// `D = G 1`.
    pub d: Vec<f64>,
    /// Inter-layer gain.
    pub beta: f64,
    /// Leader state.
    pub x0: f64,
    kt: Csr,
    gt: Csr,
}

impl ConsensusLaw {
    /// The law of the given matrices (all `n x n`).
    pub fn new(a: Csr, h: Csr, k: Csr, g: Csr, b: Vec<f64>, beta: f64, x0: f64) -> Self {
        let n = a.n();
        let d = (0..n).map(|i| g.row(i).map(|(_, v)| v).sum()).collect();
        let (kt, gt) = (k.transpose(), g.transpose());
        ConsensusLaw {
            a,
            h,
            k,
            g,
            b,
            d,
            beta,
            x0,
            kt,
            gt,
        }
    }

    /// Agents per layer.
    pub fn n(&self) -> usize {
        self.a.n()
    }

    /// `cx = beta K zbar + b x0` for a whole held sample `zbar`.
    pub fn held_physical(&self, zbar: &[f64], cx: &mut [f64]) {
        for (c, b) in cx.iter_mut().zip(&self.b) {
            *c = b * self.x0;
        }
        self.k.mul_add(self.beta, zbar, cx);
    }

    /// `cz = -beta G xbar + beta D x0` for a whole held sample `xbar`.
    pub fn held_auxiliary(&self, xbar: &[f64], cz: &mut [f64]) {
        for (c, d) in cz.iter_mut().zip(&self.d) {
            *c = self.beta * d * self.x0;
        }
        self.g.mul_add(-self.beta, xbar, cz);
    }

    /// Virtual agent `j`'s held value changed from `old` to `new`: updates `cx` in
    /// O(entries of column j of K); returns that number of entries.
    pub fn update_held_physical(&self, j: usize, old: f64, new: f64, cx: &mut [f64]) -> usize {
        let dv = self.beta * (new - old);
        for (i, v) in self.kt.row(j) {
            cx[i] += v * dv;
        }
        self.kt.row_len(j)
    }

    /// Physical agent `j`'s held value changed from `old` to `new`: updates `cz` in
    /// O(entries of column j of G); returns that number of entries.
    pub fn update_held_auxiliary(&self, j: usize, old: f64, new: f64, cz: &mut [f64]) -> usize {
        let dv = self.beta * (new - old);
        for (i, v) in self.gt.row(j) {
            cz[i] -= v * dv;
        }
        self.gt.row_len(j)
    }

    /// Physical agent `i`'s consensus input `(A x)_i + cx_i` (without the attack), from
    /// its own and its neighbours' states in `x` (only row `i`'s entries are read).
    #[inline]
    pub fn physical_input(&self, i: usize, x: &[f64], cx_i: f64) -> f64 {
        self.a.row_dot(i, x) + cx_i
    }

    /// Virtual agent `i`'s rate `(H z)_i + cz_i`.
    #[inline]
    pub fn auxiliary_rate(&self, i: usize, z: &[f64], cz_i: f64) -> f64 {
        self.h.row_dot(i, z) + cz_i
    }

    /// `u = A x + cx` for the whole layer (without the attack).
    pub fn physical_inputs(&self, x: &[f64], cx: &[f64], u: &mut [f64]) {
        u.copy_from_slice(cx);
        self.a.mul_add(1.0, x, u);
    }

    /// `z' = H z + cz` for the whole layer.
    pub fn auxiliary_rates(&self, z: &[f64], cz: &[f64], dz: &mut [f64]) {
        dz.copy_from_slice(cz);
        self.h.mul_add(1.0, z, dz);
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    /// The paper's A (MODEL.md §8) and the mirror design.
    fn paper() -> ConsensusLaw {
        let l = [
            [3., -1., -1., 0., -1.],
            [-1., 2., -1., 0., 0.],
            [-1., -1., 3., -1., 0.],
            [0., 0., -1., 1., 0.],
            [-1., 0., 0., 0., 1.],
        ];
        let b = [1., 0., 0., 0., 0.];
        let mut a = Vec::new();
        for i in 0..5 {
            for j in 0..5 {
                a.push(-l[i][j] - if i == j { b[i] } else { 0.0 });
            }
        }
        let a = Csr::from_row_major(5, &a);
        ConsensusLaw::new(a.clone(), a.clone(), a.clone(), a, b.to_vec(), 1.5, 2.0)
    }

    #[test]
    fn d_is_g_times_ones() {
        // Rows of A sum to -b_i: D = -b.
        assert_eq!(paper().d, vec![-1.0, 0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn per_agent_updates_equal_a_recomputation() {
        let law = paper();
        let mut zbar = vec![0.5, -1.0, 2.0, 0.0, 1.0];
        let (mut cx, mut fresh) = (vec![0.0; 5], vec![0.0; 5]);
        law.held_physical(&zbar, &mut cx);
        let touched = law.update_held_physical(2, zbar[2], -3.0, &mut cx);
        zbar[2] = -3.0;
        law.held_physical(&zbar, &mut fresh);
        for i in 0..5 {
            assert!((cx[i] - fresh[i]).abs() < 1e-12);
        }
        // Column 3 of A has entries in rows 1, 2, 3, 4: agent 3's degree plus itself.
        assert_eq!(touched, 4);
        let mut xbar = vec![1.0; 5];
        let (mut cz, mut fresh) = (vec![0.0; 5], vec![0.0; 5]);
        law.held_auxiliary(&xbar, &mut cz);
        assert_eq!(law.update_held_auxiliary(0, 1.0, 4.0, &mut cz), 4);
        xbar[0] = 4.0;
        law.held_auxiliary(&xbar, &mut fresh);
        for i in 0..5 {
            assert!((cz[i] - fresh[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn the_leader_is_an_equilibrium_without_attack() {
        // x = x0 1, zbar = 0, z = 0: x' = A x0 1 + b x0 = -b x0 + b x0 = 0.
        let law = paper();
        let x = vec![2.0; 5];
        let mut cx = vec![0.0; 5];
        law.held_physical(&[0.0; 5], &mut cx);
        let mut u = vec![0.0; 5];
        law.physical_inputs(&x, &cx, &mut u);
        assert!(u.iter().all(|v| v.abs() < 1e-15));
        for i in 0..5 {
            assert!(law.physical_input(i, &x, cx[i]).abs() < 1e-15);
        }
    }
}
