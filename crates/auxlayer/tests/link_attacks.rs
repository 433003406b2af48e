//! The attack kinds given per link (`replay`, `dos`, `byzantine`, `ramp`) on a 3-agent
//! path `1 - 2 - 3` with the leader pinned to agent 1, against hand computations: closed
//! forms where they exist (a byzantine constant, a value held by a DoS window, a ramp
//! before and after its cap, a replayed window) and, for every trajectory, a reference
//! written here from the definitions alone (what each link carries, then the
//! protocol's input), integrated by forward Euler on the same grid or by RK4 with a
//! fine step. Under `none`, `w-msr` and the auxiliary layer (with `beta = 0` its
//! physical layer is `x' = A x + B x0 + d`, the undefended layer), with Euler and the
//! adaptive method.

mod common;

use auxlayer::sim::Termination;
use auxlayer::single::{simulate_single, SingleRun};
use auxlayer::Scenario;
use common::{rejection, scenario};

const X0: f64 = 1.0;
const INITIAL: [f64; 3] = [0.0, 2.0, -1.0];
/// The Euler step and the reference's RK4 step: a power of two, so that every switching
/// time of the attacks below is a grid time and the times are exact.
const DT: f64 = 1.0 / 1024.0;
const T_END: f64 = 6.0;

/// The path's scenario under `protocol` with the attack section `attack` and `method`.
fn path(attack: &str, protocol: &str, method: &str) -> Scenario {
    let beta = if protocol == "auxiliary" { 0.0 } else { 1.0 };
    scenario(
        &format!(
            "t_end = {T_END}\n\
             [physical]\nedges = [[1, 2], [2, 3]]\npinned = [1]\nleader = {X0}\ninitial = {INITIAL:?}\n\
             [auxiliary]\nbeta = {beta}\ndesign = \"mirror\"\n\
             [trigger]\nkind = \"continuous\"\n\
             [protocol]\nkind = \"{protocol}\"\n\
             [attack]\n{attack}\n\
             [solver]\nmethod = \"{method}\"\ndt = {DT}\nrtol = 1e-11\natol = 1e-13\nrecord_dt = 0.25\n"
        ),
        &[],
    )
}

fn single(sc: &Scenario) -> SingleRun {
    let p = sc.protocol.single().expect("a single-layer protocol");
    simulate_single(sc, p.as_ref())
}

/// The recorded `(t, x)` of a run under `protocol`, and `||d||` at those times.
fn trajectory(sc: &Scenario, protocol: &str) -> (Vec<f64>, Vec<[f64; 3]>, Vec<f64>) {
    if protocol == "auxiliary" {
        let run = auxlayer::simulate(sc);
        assert_eq!(run.termination, Termination::Completed);
        let x = run
            .trajectory
            .y
            .iter()
            .map(|r| [r[0], r[1], r[2]])
            .collect();
        (run.trajectory.t.clone(), x, run.trajectory.d_norm.clone())
    } else {
        let run = single(sc);
        assert_eq!(run.termination, Termination::Completed);
        let x = run.rows.iter().map(|r| [r[0], r[1], r[2]]).collect();
        (run.t.clone(), x, run.d_norm.clone())
    }
}

/// What a link carries, from the definitions: `recv(t, i, j, x, past)` is what agent
/// `i` receives from `j` (0-based) at `t` with states `x`; `past(t, j)` is `x_j` at an
/// earlier time.
type Recv = dyn Fn(f64, usize, usize, &[f64; 3], &dyn Fn(f64, usize) -> f64) -> f64;

/// The switching times of an attack, for the reference's steps to end on.
struct Reference<'a> {
    recv: &'a Recv,
    w_msr: bool,
    switches: Vec<f64>,
}

const NEIGHBOURS: [&[usize]; 3] = [&[1], &[0, 2], &[1]];
const PIN: [f64; 3] = [1.0, 0.0, 0.0];

impl Reference<'_> {
    /// `x'` at `t`: the received values, trimmed by W-MSR with `f = 1` or not.
    fn rate(&self, t: f64, x: &[f64; 3], past: &dyn Fn(f64, usize) -> f64) -> [f64; 3] {
        let mut dx = [0.0; 3];
        for i in 0..3 {
            let mut r: Vec<f64> = NEIGHBOURS[i]
                .iter()
                .map(|&j| (self.recv)(t, i, j, x, past))
                .collect();
            if self.w_msr {
                r.sort_by(f64::total_cmp);
                let above = r.iter().rposition(|&v| v > x[i]);
                let below = r.iter().position(|&v| v < x[i]);
                let mut keep = vec![true; r.len()];
                if let Some(k) = above {
                    keep[k] = false;
                }
                if let Some(k) = below {
                    keep[k] = false;
                }
                r = r
                    .into_iter()
                    .zip(keep)
                    .filter(|(_, k)| *k)
                    .map(|(v, _)| v)
                    .collect();
            }
            dx[i] = r.iter().map(|v| v - x[i]).sum::<f64>() + PIN[i] * (X0 - x[i]);
        }
        dx
    }

    /// Integrates to `T_END` (Euler or RK4 with step `DT`), returning the states at
    /// every step; the past is read from them (Hermite cubics on the derivatives for
    /// RK4, straight lines for Euler).
    fn run(&self, rk4: bool) -> (Vec<f64>, Vec<[f64; 3]>) {
        let mut ts: Vec<f64> = vec![0.0];
        let mut xs = vec![INITIAL];
        let mut fs: Vec<[f64; 3]> = Vec::new();
        let steps = (T_END / DT).round() as usize;
        for k in 0..steps {
            let t = k as f64 * DT;
            let x = xs[k];
            let past = |tp: f64, j: usize| -> f64 {
                let m = ((tp / DT).floor() as usize).min(k.saturating_sub(1));
                let (a, b) = (ts[m], ts[m + 1].min(t));
                let s = ((tp - a) / DT).clamp(0.0, 1.0);
                if rk4 && m + 1 < fs.len() {
                    let (p0, p1, d0, d1) = (xs[m][j], xs[m + 1][j], fs[m][j], fs[m + 1][j]);
                    let h = b - a;
                    let (s2, s3) = (s * s, s * s * s);
                    (2.0 * s3 - 3.0 * s2 + 1.0) * p0
                        + (s3 - 2.0 * s2 + s) * h * d0
                        + (-2.0 * s3 + 3.0 * s2) * p1
                        + (s3 - s2) * h * d1
                } else {
                    xs[m][j] + s * (xs[m + 1][j] - xs[m][j])
                }
            };
            // The derivative at the start of the step, seen from the right of a switch.
            let k1 = self.rate(t, &x, &past);
            let next = if rk4 {
                let add =
                    |a: &[f64; 3], b: &[f64; 3], c: f64| std::array::from_fn(|i| a[i] + c * b[i]);
                let tm = t + 0.5 * DT;
                let k2 = self.rate(tm, &add(&x, &k1, 0.5 * DT), &past);
                let k3 = self.rate(tm, &add(&x, &k2, 0.5 * DT), &past);
                // The last stage at the step's end, seen from the left of a switch there.
                let te = if self.switches.contains(&(t + DT)) {
                    t + DT - 1e-12
                } else {
                    t + DT
                };
                let k4 = self.rate(te, &add(&x, &k3, DT), &past);
                std::array::from_fn(|i| {
                    x[i] + DT / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                })
            } else {
                add_scaled(&x, &k1, DT)
            };
            fs.push(k1);
            ts.push(t + DT);
            xs.push(next);
        }
        (ts, xs)
    }
}

fn add_scaled(a: &[f64; 3], b: &[f64; 3], c: f64) -> [f64; 3] {
    std::array::from_fn(|i| a[i] + c * b[i])
}

/// The reference's state at `t` (a grid time).
fn at(reference: &(Vec<f64>, Vec<[f64; 3]>), t: f64) -> [f64; 3] {
    let k = (t / DT).round() as usize;
    assert_eq!(reference.0[k], t, "the record times are grid times");
    reference.1[k]
}

/// Runs `attack` under each protocol and method and compares every recorded state with
/// the reference (Euler: the same steps, so to rounding; adaptive: RK4 with `DT`).
fn against_reference(attack: &str, recv: &Recv, switches: &[f64]) {
    for protocol in ["none", "w-msr", "auxiliary"] {
        let reference = Reference {
            recv,
            w_msr: protocol == "w-msr",
            switches: switches.to_vec(),
        };
        for (method, tol) in [("euler", 1e-12), ("adaptive", 1e-8)] {
            let r = reference.run(method == "adaptive");
            let sc = path(attack, protocol, method);
            let (t, x, _) = trajectory(&sc, protocol);
            assert_eq!(t.last(), Some(&T_END));
            for (tk, xk) in t.iter().zip(&x) {
                let want = at(&r, *tk);
                for i in 0..3 {
                    assert!(
                        (xk[i] - want[i]).abs() <= tol * (1.0 + want[i].abs()),
                        "{protocol}, {method}, t = {tk}, agent {}: {} vs the reference {}",
                        i + 1,
                        xk[i],
                        want[i]
                    );
                }
            }
        }
    }
}

const RAMP: &str =
    "kind = \"ramp\"\nlinks = [{ from = 2, to = 3 }, { from = 1, to = 2 }]\nslope = 0.5\ncap = 1.0";

fn ramp_value(t: f64) -> f64 {
    (0.5 * t).min(1.0)
}

#[test]
fn a_ramp_matches_the_reference_under_every_protocol_and_method() {
    let recv = |t: f64, i: usize, j: usize, x: &[f64; 3], _: &dyn Fn(f64, usize) -> f64| {
        let attacked = (j, i) == (1, 2) || (j, i) == (0, 1);
        x[j] + if attacked { ramp_value(t) } else { 0.0 }
    };
    against_reference(RAMP, &recv, &[2.0]);
}

/// `||d||` is the ramp on two links, `sqrt(2) min(slope t, cap)`, before and after the
/// cap (reached at `t = 2`), whatever the protocol.
#[test]
fn a_ramp_injects_its_closed_form_before_and_after_its_cap() {
    for protocol in ["none", "w-msr", "auxiliary"] {
        for method in ["euler", "adaptive"] {
            let sc = path(RAMP, protocol, method);
            let (t, _, d) = trajectory(&sc, protocol);
            assert!(t.iter().any(|&t| t < 2.0) && t.iter().any(|&t| t > 2.0));
            for (tk, dk) in t.iter().zip(&d) {
                let want = 2f64.sqrt() * ramp_value(*tk);
                assert!(
                    (dk - want).abs() <= 1e-14 * (1.0 + want),
                    "{protocol}, {method}, t = {tk}: {dk} vs {want}"
                );
            }
        }
    }
}

const BYZANTINE: &str = "kind = \"byzantine\"\nagents = [{ agent = 2, to = \"all\", value = 3.0 }, { agent = 2, to = [3], value = -1.0, slope = 0.2 }]";

#[test]
fn a_byzantine_agent_matches_the_reference_under_every_protocol_and_method() {
    let recv =
        |t: f64, i: usize, j: usize, x: &[f64; 3], _: &dyn Fn(f64, usize) -> f64| match (j, i) {
            (1, 0) => 3.0,
            (1, 2) => -1.0 + 0.2 * t,
            _ => x[j],
        };
    against_reference(BYZANTINE, &recv, &[]);
}

/// Agent 2 sends 3 to agent 1 and 3 to agent 3: without defence
/// `x_1' = (3 - x_1) + (x0 - x_1)` and `x_3' = 3 - x_3`, whatever agent 2's own state;
/// W-MSR with `f = 1` discards the single value above agent 3 (it stays put) and the
/// single value above agent 1 (which follows the leader alone). Agent 2 is left out of
/// the tracking error.
#[test]
fn a_byzantine_constant_follows_its_closed_form_on_the_path() {
    let attack = "kind = \"byzantine\"\nagents = [{ agent = 2, to = \"all\", value = 3.0 }]";
    for method in ["euler", "adaptive"] {
        for protocol in ["none", "w-msr", "auxiliary"] {
            let sc = path(attack, protocol, method);
            let (t, x, _) = trajectory(&sc, protocol);
            for (tk, xk) in t.iter().zip(&x) {
                let (x1, x3) = match (protocol, method) {
                    ("w-msr", "euler") => {
                        let k = (tk / DT).round() as i32;
                        (X0 + (INITIAL[0] - X0) * (1.0 - DT).powi(k), INITIAL[2])
                    }
                    ("w-msr", _) => (X0 + (INITIAL[0] - X0) * (-tk).exp(), INITIAL[2]),
                    (_, "euler") => {
                        let k = (tk / DT).round() as i32;
                        let m = (3.0 + X0) / 2.0;
                        (
                            m + (INITIAL[0] - m) * (1.0 - 2.0 * DT).powi(k),
                            3.0 + (INITIAL[2] - 3.0) * (1.0 - DT).powi(k),
                        )
                    }
                    _ => {
                        let m = (3.0 + X0) / 2.0;
                        (
                            m + (INITIAL[0] - m) * (-2.0 * tk).exp(),
                            3.0 + (INITIAL[2] - 3.0) * (-tk).exp(),
                        )
                    }
                };
                let tol = if method == "euler" { 1e-12 } else { 1e-9 };
                assert!(
                    (xk[0] - x1).abs() < tol,
                    "{protocol}, {method}, t = {tk}: x1 = {} vs {x1}",
                    xk[0]
                );
                assert!(
                    (xk[2] - x3).abs() < tol,
                    "{protocol}, {method}, t = {tk}: x3 = {} vs {x3}",
                    xk[2]
                );
            }
            if protocol != "auxiliary" {
                let run = single(&sc);
                let e = (run.y_final[0] - X0).abs().max((run.y_final[2] - X0).abs());
                assert_eq!(run.final_error(X0, 3), e, "agent 2 is not counted");
                assert_eq!(run.compromised, vec![1]);
            }
        }
    }
}

/// Under ET-W-MSR the compromised agent sends continuously and never broadcasts.
#[test]
fn a_byzantine_agent_never_broadcasts_under_et_w_msr() {
    for method in ["euler", "adaptive"] {
        let sc = path(BYZANTINE, "et-w-msr", method);
        let run = single(&sc);
        assert_eq!(run.termination, Termination::Completed);
        assert_eq!(run.per_agent[1], 0, "{method}");
        assert!(
            run.per_agent[0] > 0,
            "{method}: the honest agents broadcast"
        );
    }
}

const DOS: &str = "kind = \"dos\"\nperiod = 2.0\nduration = 1.0\noffset = 0.5";

fn dos_window(t: f64) -> Option<f64> {
    [0.5, 2.5, 4.5].into_iter().find(|&s| s <= t && t < s + 1.0)
}

#[test]
fn dos_matches_the_reference_under_every_protocol_and_method() {
    let recv = |t: f64, _i: usize, j: usize, x: &[f64; 3], past: &dyn Fn(f64, usize) -> f64| {
        match dos_window(t) {
            Some(s) => past(s, j),
            None => x[j],
        }
    };
    against_reference(DOS, &recv, &[0.5, 1.5, 2.5, 3.5, 4.5, 5.5]);
}

/// During a window agent 3 receives only agent 2's value at the window's start `t_s`
/// and follows it: `x_3(t) = x_2(t_s) + (x_3(t_s) - x_2(t_s)) e^{-(t - t_s)}` (Euler:
/// `(1 - dt)^k`), from the run's own states at `t_s`.
#[test]
fn dos_holds_the_value_of_the_windows_start() {
    for protocol in ["none", "auxiliary"] {
        for method in ["euler", "adaptive"] {
            let sc = path(DOS, protocol, method);
            let (t, x, _) = trajectory(&sc, protocol);
            let ks = t
                .iter()
                .position(|&v| v == 2.5)
                .expect("a record at the window's start");
            let (x2s, x3s) = (x[ks][1], x[ks][2]);
            for k in ks..t.len() {
                if t[k] >= 3.5 {
                    break;
                }
                let s = t[k] - 2.5;
                let decay = if method == "euler" {
                    (1.0 - DT).powi((s / DT).round() as i32)
                } else {
                    (-s).exp()
                };
                let want = x2s + (x3s - x2s) * decay;
                let tol = if method == "euler" { 1e-12 } else { 1e-9 };
                assert!(
                    (x[k][2] - want).abs() < tol,
                    "{protocol}, {method}, t = {}: {} vs {want}",
                    t[k],
                    x[k][2]
                );
            }
        }
    }
}

/// Random windows: one per frame of `period`, inside it, covering at most `max_fraction`
/// of it; the same seed draws the same windows.
#[test]
fn random_dos_windows_keep_their_budget() {
    let attack = "kind = \"dos\"\nperiod = 0.5\nmax_fraction = 0.3\nseed = 7";
    let sc = path(attack, "none", "euler");
    let again = path(attack, "none", "euler");
    let frames = (T_END / 0.5) as usize;
    let mut total = 0usize;
    for f in 0..frames {
        let samples = 5000;
        let on = (0..samples)
            .filter(|&s| {
                let t = 0.5 * (f as f64 + s as f64 / samples as f64);
                assert_eq!(sc.attack.link_active(t, 0), again.attack.link_active(t, 0));
                sc.attack.link_active(t, 0)
            })
            .count();
        assert!(
            on as f64 <= 0.3 * samples as f64 + 1.0,
            "frame {f}: {on} of {samples}"
        );
        total += on;
    }
    assert!(total > 0, "some window is drawn");
    let other = path(&attack.replace("seed = 7", "seed = 8"), "none", "euler");
    assert!((0..1000).any(|s| {
        let t = s as f64 * T_END / 1000.0;
        sc.attack.link_active(t, 0) != other.attack.link_active(t, 0)
    }));
}

const REPLAY: &str = "kind = \"replay\"\nlinks = [{ from = 2, to = 3 }, { from = 2, to = 1 }]\nrecord_from = 1.0\nrecord_to = 2.0\nstart = 3.0";

fn replayed(t: f64) -> Option<f64> {
    (t >= 3.0).then(|| 1.0 + (t - 3.0) % 1.0)
}

#[test]
fn replay_matches_the_reference_under_every_protocol_and_method() {
    let recv = |t: f64, i: usize, j: usize, x: &[f64; 3], past: &dyn Fn(f64, usize) -> f64| {
        match replayed(t) {
            Some(tp) if j == 1 && (i == 0 || i == 2) => past(tp, j),
            _ => x[j],
        }
    };
    against_reference(REPLAY, &recv, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
}

/// From `start` on, `||d||` is that of `x_2(t') - x_2(t)` on two links, with `x_2(t')`
/// the run's own recorded state at the replayed time.
#[test]
fn replay_reproduces_the_recorded_window() {
    for protocol in ["none", "w-msr", "auxiliary"] {
        for method in ["euler", "adaptive"] {
            let sc = path(REPLAY, protocol, method);
            let (t, x, d) = trajectory(&sc, protocol);
            for k in 0..t.len() {
                let want = match replayed(t[k]) {
                    None => 0.0,
                    Some(tp) => {
                        let kp = t.iter().position(|&v| v == tp).expect("a record at t'");
                        2f64.sqrt() * (x[kp][1] - x[k][1]).abs()
                    }
                };
                let tol = if method == "euler" { 1e-12 } else { 1e-9 };
                assert!(
                    (d[k] - want).abs() < tol,
                    "{protocol}, {method}, t = {}: {} vs {want}",
                    t[k],
                    d[k]
                );
            }
        }
    }
}

#[test]
fn each_new_kind_runs_under_et_w_msr_with_both_methods() {
    for attack in [RAMP, BYZANTINE, DOS, REPLAY] {
        for method in ["euler", "adaptive"] {
            let run = single(&path(attack, "et-w-msr", method));
            assert_eq!(
                run.termination,
                Termination::Completed,
                "{attack}, {method}"
            );
        }
    }
}

/// A base scenario on the path whose attack section is `attack`.
fn reject(attack: &str) -> String {
    rejection(
        &format!(
            "t_end = 6.0\n[physical]\nedges = [[1, 2], [2, 3]]\npinned = [1]\nleader = 1.0\ninitial = [0.0, 2.0, -1.0]\n\
             [auxiliary]\nbeta = 1.0\ndesign = \"mirror\"\n[trigger]\nkind = \"continuous\"\n[attack]\n{attack}\n"
        ),
        &[],
    )
}

fn expect(attack: &str, key: &str, words: &str) {
    let e = reject(attack);
    assert!(e.contains(key) && e.contains(words), "{attack}\n=> {e}");
}

#[test]
fn bad_new_attacks_are_refused_naming_the_key() {
    expect(
        "kind = \"byzantine\"\nagents = [{ agent = 0, to = \"all\", value = 1.0 }]",
        "attack.agents[0].agent",
        "leader",
    );
    expect(
        "kind = \"byzantine\"\nagents = [{ agent = 4, to = \"all\", value = 1.0 }]",
        "attack.agents[0].agent",
        "out of range",
    );
    expect(
        "kind = \"byzantine\"\nagents = [{ agent = 1, to = [3], value = 1.0 }]",
        "attack.agents[0].to",
        "edge",
    );
    expect(
        "kind = \"byzantine\"\nagents = [{ agent = 2, to = [3], value = 1.0 }]",
        "attack.agents",
        "every neighbour",
    );
    expect(
        "kind = \"byzantine\"\nagents = [{ agent = 2, to = \"some\", value = 1.0 }]",
        "attack.agents[0].to",
        "\"all\"",
    );
    expect(
        "kind = \"replay\"\nlinks = [{ from = 1, to = 2 }]\nrecord_from = 1.0\nrecord_to = 3.0\nstart = 2.0",
        "attack.start",
        "at or after record_to",
    );
    expect(
        "kind = \"replay\"\nlinks = [{ from = 1, to = 2 }]\nrecord_from = 1.0\nrecord_to = 1.0\nstart = 2.0",
        "attack.record_to",
        "empty",
    );
    expect(
        "kind = \"replay\"\nlinks = [{ from = 1, to = 3 }]\nrecord_from = 1.0\nrecord_to = 2.0\nstart = 2.0",
        "attack.links[0]",
        "edge",
    );
    expect(
        "kind = \"replay\"\nlinks = [{ from = 1, to = 2 }]\nrecord_from = 1.0\nstart = 2.0",
        "record_to",
        "missing",
    );
    expect(
        "kind = \"dos\"\nperiod = 1.0\nmax_fraction = 1.5",
        "attack.max_fraction",
        "[0, 1]",
    );
    expect(
        "kind = \"dos\"\nperiod = 1.0\nduration = 2.0",
        "attack.duration",
        "no longer than the period",
    );
    expect("kind = \"dos\"\nperiod = 1.0", "attack.duration", "missing");
    expect("kind = \"dos\"\nduration = 1.0", "period", "missing");
    expect(
        "kind = \"dos\"\nperiod = 1.0\nduration = 0.5\nlinks = [{ from = 3, to = 1 }]",
        "attack.links[0]",
        "edge",
    );
    expect(
        "kind = \"dos\"\nperiod = 1.0\nmax_fraction = 0.5\nduration = 0.2",
        "attack.duration",
        "only used",
    );
    expect(
        "kind = \"ramp\"\nlinks = [{ from = 1, to = 2 }]\nslope = 1.0\ncap = -1.0",
        "attack.cap",
        "sign of the slope",
    );
    expect(
        "kind = \"ramp\"\nlinks = [{ from = 2, to = 9 }]\nslope = 1.0\ncap = 1.0",
        "attack.links[0]",
        "out of range",
    );
    expect(
        "kind = \"ramp\"\nlinks = [{ from = 1, to = 2 }]\nslope = 1.0",
        "cap",
        "missing",
    );
    // A replay tape of 5e7 Euler steps (2 GB) is refused, with the numbers.
    expect(
        "kind = \"replay\"\nlinks = [{ from = 1, to = 2 }]\nrecord_from = 0.0\nrecord_to = 5.0\nstart = 5.0\n[solver]\nmethod = \"euler\"\ndt = 1e-7",
        "attack.record_to",
        "MiB",
    );
}

#[test]
fn the_auxiliary_layer_and_trigger_are_required_for_the_auxiliary_layer_only() {
    let text = "t_end = 2.0\n[physical]\nedges = [[1, 2], [2, 3]]\npinned = [1]\nleader = 1.0\ninitial = [0.0, 2.0, -1.0]\n[protocol]\nkind = \"w-msr\"\n";
    let sc = scenario(text, &[]);
    assert_eq!(sc.file.implied, vec!["auxiliary", "trigger"]);
    let run = single(&sc);
    assert_eq!(run.termination, Termination::Completed);
    let notes = auxlayer::single::output::notes(&sc, "w-msr");
    assert!(
        notes.iter().all(|n| !n.contains("[auxiliary]")),
        "{notes:?}"
    );
    let e = auxlayer::compare::run_protocol(&sc, "auxiliary", 0.05)
        .unwrap_err()
        .to_string();
    assert!(e.contains("auxiliary") && e.contains("missing"), "{e}");
    let e = rejection(
        &text.replace("kind = \"w-msr\"", "kind = \"auxiliary\""),
        &[],
    );
    assert!(e.contains("[auxiliary]") && e.contains("missing"), "{e}");
    let e = rejection(&text.replace("[protocol]\nkind = \"w-msr\"\n", ""), &[]);
    assert!(e.contains("[auxiliary]") && e.contains("missing"), "{e}");
    // Given, they are allowed and noted as unused.
    let given = format!(
        "{text}[auxiliary]\nbeta = 1.0\ndesign = \"mirror\"\n[trigger]\nkind = \"continuous\"\n"
    );
    let sc = scenario(&given, &[]);
    assert!(sc.file.implied.is_empty());
    let notes = auxlayer::single::output::notes(&sc, "w-msr");
    assert!(
        notes[0].contains("[auxiliary] and [trigger] are not used"),
        "{notes:?}"
    );
}
