//! One pass over the agents for a forward Euler step of a per-agent rule: each agent's
//! internal rates, its Euler update and its conditions on the new state, read and written
//! once (see [`euler_agents`]).
//!
//! The general step reads the agents' arrays three times: the right-hand side (the
//! internal rates), the update, and the conditions. At 10^4 agents and more the step
//! streams these arrays from beyond the processor's caches, so one pass instead of three
//! is what it saves. The numbers are those of the general step's formulas, one agent at a
//! time; only `||y||^2` (the divergence guard) adds its terms in another order.

use super::lanes::{UpdateSums, LANES};

const _: () = assert!(LANES == 8, "the flags of a block are read as one u64");
use crate::trigger::{EventRule, Measures};

/// The agents' arrays a pass reads and writes (all of length N).
pub(super) struct Agents<'a> {
    pub x: &'a mut [f64],
    pub z: &'a mut [f64],
    pub eta: &'a mut [f64],
    pub nu: &'a mut [f64],
    /// `x'`, `z'` (the products onto the held inputs, computed before the pass).
    pub dx: &'a [f64],
    pub dz: &'a [f64],
    /// `eta'`, `nu'`, written by the pass.
    pub deta: &'a mut [f64],
    pub dnu: &'a mut [f64],
    /// The agents' last sent samples and the times of their last sends.
    pub sent_x: &'a [f64],
    pub sent_z: &'a [f64],
    pub last_x: &'a [f64],
    pub last_z: &'a [f64],
}

/// The Euler step `y += h y'` of every agent with `eta_i' , nu_i'` from
/// [`EventRule::internal_rates`] on the state before the step, then the agent's conditions
/// ([`EventRule::evaluate`]) on the state after it at time `t`; the agents whose
/// conditions hold are appended to `firing` in agent order as `(i, physical, auxiliary)`.
///
/// The sums are those of `euler_update_lanes` (`||x'||^2` and `||z'||^2` over the same
/// lanes in the same order, so the same numbers; `||y||^2` over the same lanes, its terms
/// in agent order); the smallest internal variable does not depend on the order.
#[inline]
pub(super) fn euler_agents<R: EventRule>(
    rule: &R,
    t: f64,
    h: f64,
    a: Agents<'_>,
    firing: &mut Vec<(u32, bool, bool)>,
) -> UpdateSums {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the processor has AVX2 (checked above).
        return unsafe { euler_agents_avx2(rule, t, h, a, firing) };
    }
    euler_agents_portable(rule, t, h, a, firing)
}

/// [`euler_agents_portable`] compiled for AVX2's wider registers (the same operations in
/// the same order, without fused multiply-adds: the same numbers).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn euler_agents_avx2<R: EventRule>(
    rule: &R,
    t: f64,
    h: f64,
    a: Agents<'_>,
    firing: &mut Vec<(u32, bool, bool)>,
) -> UpdateSums {
    euler_agents_portable(rule, t, h, a, firing)
}

#[inline(always)]
fn euler_agents_portable<R: EventRule>(
    rule: &R,
    t: f64,
    h: f64,
    a: Agents<'_>,
    firing: &mut Vec<(u32, bool, bool)>,
) -> UpdateSums {
    let n = a.x.len();
    assert!(
        [a.z.len(), a.eta.len(), a.nu.len(), a.dx.len(), a.dz.len()]
            .iter()
            .chain(&[a.deta.len(), a.dnu.len(), a.sent_x.len(), a.sent_z.len()])
            .chain(&[a.last_x.len(), a.last_z.len()])
            .all(|&len| len == n),
        "every agent array has N entries"
    );
    let mut acc = Sums {
        dx2: [0.0; LANES],
        dz2: [0.0; LANES],
        y2: [0.0; LANES],
        min: [f64::INFINITY; LANES],
    };
    let mut a = a;
    let blocks = n / LANES;
    for b in 0..blocks {
        let flags = block::<R, LANES>(rule, t, h, &mut a, b * LANES, &mut acc);
        if u64::from_ne_bytes(flags) != 0 {
            for (l, &f) in flags.iter().enumerate() {
                if f != 0 {
                    firing.push(((b * LANES + l) as u32, f & 1 != 0, f & 2 != 0));
                }
            }
        }
    }
    // The remaining agents one at a time in lane 0, as `euler_update_lanes` does.
    for i in blocks * LANES..n {
        let [f] = block::<R, 1>(rule, t, h, &mut a, i, &mut acc);
        if f != 0 {
            firing.push((i as u32, f & 1 != 0, f & 2 != 0));
        }
    }
    let Sums { dx2, dz2, y2, min } = acc;
    let sum = |v: [f64; LANES]| v.iter().sum::<f64>();
    UpdateSums {
        dx2: sum(dx2),
        dz2: sum(dz2),
        y2: sum(y2),
        min_internal: min.iter().copied().fold(f64::INFINITY, f64::min),
    }
}

/// The lanes' partial sums and minima.
struct Sums {
    dx2: [f64; LANES],
    dz2: [f64; LANES],
    y2: [f64; LANES],
    min: [f64; LANES],
}

/// Agents `i0 .. i0 + L` in lanes `0 .. L`, as arrays of `L` entries (no bounds checks in
/// the lane loop, which becomes vector operations); returns each agent's flags, bit 0
/// physical and bit 1 auxiliary.
#[inline(always)]
fn block<R: EventRule, const L: usize>(
    rule: &R,
    t: f64,
    h: f64,
    a: &mut Agents<'_>,
    i0: usize,
    acc: &mut Sums,
) -> [u8; L] {
    let r = i0..i0 + L;
    let lanes = |v: &[f64]| -> [f64; L] { v[r.clone()].try_into().expect("L entries") };
    let (x0, z0, eta0, nu0) = (lanes(a.x), lanes(a.z), lanes(a.eta), lanes(a.nu));
    let (dx, dz) = (lanes(a.dx), lanes(a.dz));
    let (sx, sz) = (lanes(a.sent_x), lanes(a.sent_z));
    let (lx, lz) = (lanes(a.last_x), lanes(a.last_z));
    let (mut x, mut z, mut eta, mut nu) = ([0.0; L], [0.0; L], [0.0; L], [0.0; L]);
    let (mut deta, mut dnu) = ([0.0; L], [0.0; L]);
    let mut flags = [0u8; L];
    for l in 0..L {
        let (ex, ez) = (x0[l] - sx[l], z0[l] - sz[l]);
        let rates = rule.internal_rates(ex * ex, ez * ez, eta0[l], nu0[l]);
        deta[l] = rates[0];
        dnu[l] = rates[1];
        acc.dx2[l] += dx[l] * dx[l];
        acc.dz2[l] += dz[l] * dz[l];
        x[l] = x0[l] + h * dx[l];
        z[l] = z0[l] + h * dz[l];
        eta[l] = eta0[l] + h * deta[l];
        nu[l] = nu0[l] + h * dnu[l];
        acc.y2[l] += x[l] * x[l];
        acc.y2[l] += z[l] * z[l];
        acc.y2[l] += eta[l] * eta[l];
        acc.y2[l] += nu[l] * nu[l];
        if eta[l] < acc.min[l] {
            acc.min[l] = eta[l];
        }
        if nu[l] < acc.min[l] {
            acc.min[l] = nu[l];
        }
        let (ex, ez) = (x[l] - sx[l], z[l] - sz[l]);
        let c = rule.evaluate(&Measures {
            t,
            ex2: ex * ex,
            ez2: ez * ez,
            xt2: 0.0,
            z2: 0.0,
            eta: eta[l],
            nu: nu[l],
            last: [lx[l], lz[l]],
        });
        flags[l] = u8::from(c[0].fires()) | (u8::from(c[1].fires()) << 1);
    }
    a.x[r.clone()].copy_from_slice(&x);
    a.z[r.clone()].copy_from_slice(&z);
    a.eta[r.clone()].copy_from_slice(&eta);
    a.nu[r.clone()].copy_from_slice(&nu);
    a.deta[r.clone()].copy_from_slice(&deta);
    a.dnu[r].copy_from_slice(&dnu);
    flags
}
