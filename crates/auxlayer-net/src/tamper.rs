//! The attacker's computation, sans-IO: which physical links it intercepts and what it
//! puts on them. It knows the scenario's attack and the graph, nothing else: the
//! states it needs (the offset attack depends on `x`) are read off the links themselves
//! (each agent's value travels on its outgoing links).
//!
//! What a link `j -> i` carries, given what `j` sent (`v_j`, its state or its last
//! broadcast), is the simulator's per-link view (`auxlayer::single::system`):
//! - the kinds given per link: `links` and `ramp` add their `d_ij(t)`; `byzantine`
//!   replaces the value by the attacker's `value + slope t`; `dos` delivers nothing
//!   during a window (the receiver holds the last value it got); `replay` records what
//!   each link carries during `[record_from, record_to)` and, from `start` on, puts the
//!   recorded value of the replayed time in its place (the last one recorded at or
//!   before it: the messages' values, held between them);
//! - the attacks on the agents' aggregate (`offset`, `constant`, `sinusoid`,
//!   `bounded-random`): `d_i`, evaluated on the values seen so far, split evenly over the
//!   links into `i` (`d_ij = d_i / deg_i`, so `sum_j d_ij = d_i`; the graph's links all
//!   weigh 1).
//!
//! The attacker acts on what is sent: on a link that carries nothing (an event-triggered
//! sender between broadcasts), it injects nothing until the next message.

use auxlayer::Scenario;
use std::sync::Arc;

/// One directed physical link `from -> to` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Link {
    /// Sender j.
    pub from: usize,
    /// Receiver i.
    pub to: usize,
}

/// Every directed link of the physical graph in the wire order of a link bundle: by
/// receiver, then by sender, ascending.
pub fn directed_links(sc: &Scenario) -> Vec<Link> {
    let n = sc.agents();
    let mut out = Vec::new();
    for i in 0..n {
        for j in 0..n {
            if i != j && sc.graph.has_edge(i, j) {
                out.push(Link { from: j, to: i });
            }
        }
    }
    out
}

/// The links the attacker intercepts, in bundle order (by receiver, then sender): the
/// attack's own links for the kinds given per link (`links`, `ramp`, `byzantine`, `dos`,
/// `replay`), every link for the attacks on the agents' aggregate, none without an
/// attack.
pub fn attacked_links(sc: &Scenario) -> Vec<Link> {
    use auxlayer::scenario::AttackFile;
    if matches!(sc.file.attack, AttackFile::None) {
        return Vec::new();
    }
    match sc.attack.link_ends() {
        Some(ends) => {
            let mut v: Vec<Link> = ends
                .into_iter()
                .map(|(from, to)| Link { from, to })
                .collect();
            v.sort_by_key(|l| (l.to, l.from));
            v.dedup();
            v
        }
        None => directed_links(sc),
    }
}

/// The attacker's state: the intercepted links, what it last saw on each, and the
/// replay tapes.
#[derive(Debug)]
pub struct AttackerCore {
    sc: Arc<Scenario>,
    links: Vec<Link>,
    /// Per intercepted link, its index among the attack's own links
    /// ([`auxlayer::attack::Attack::link_ends`]), for the kinds given per link.
    index: Option<Vec<usize>>,
    seen: Vec<f64>,
    degree: Vec<usize>,
    d: Vec<f64>,
    /// Per intercepted link, `(t, value)` of what it carried during the recorded window
    /// (`replay`).
    tape: Vec<Vec<(f64, f64)>>,
}

impl AttackerCore {
    /// The attacker of a scenario.
    pub fn new(sc: Arc<Scenario>) -> Self {
        let n = sc.agents();
        let links = attacked_links(&sc);
        let mut degree = vec![0; n];
        for l in &links {
            degree[l.to] += 1;
        }
        let index = sc.attack.link_ends().map(|ends| {
            links
                .iter()
                .map(|l| {
                    ends.iter()
                        .rposition(|&(f, t)| f == l.from && t == l.to)
                        .expect("an intercepted link is one of the attack's")
                })
                .collect()
        });
        AttackerCore {
            seen: sc.initial_x.clone(),
            d: vec![0.0; n],
            tape: vec![Vec::new(); links.len()],
            index,
            links,
            degree,
            sc,
        }
    }

    /// The intercepted links (bundle order).
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The value the attacker puts on the intercepted link `from -> to` (0-based) when
    /// it sees `value` on it at `t`, as [`AttackerCore::inject`] does for a bundle; `None`
    /// when the link is not intercepted or delivers nothing now (`dos`).
    pub fn inject_link(&mut self, t: f64, from: usize, to: usize, value: f64) -> Option<f64> {
        let n = self
            .links
            .iter()
            .position(|l| l.from == from && l.to == to)?;
        if self.index.is_some() {
            self.seen[from] = value;
            return self.per_link(n, t, value);
        }
        let mut bundle: Vec<f64> = self.links.iter().map(|l| self.seen[l.from]).collect();
        bundle[n] = value;
        self.inject(t, &mut bundle).then_some(bundle[n])
    }

    /// What link `n` (of [`AttackerCore::links`]) delivers at `t` for `value` sent, for
    /// the kinds given per link; `None`: nothing.
    fn per_link(&mut self, n: usize, t: f64, value: f64) -> Option<f64> {
        let a = &*self.sc.attack;
        let k = self.index.as_ref()?[n];
        if !a.delivers(t, k) {
            return None;
        }
        if let Some((from, to)) = a.recorded_window() {
            let tape = &mut self.tape[n];
            if t >= from && t < to {
                tape.push((t, value));
            }
            let Some(tp) = a.replayed_time(t) else {
                return Some(value);
            };
            let at = tape.partition_point(|e| e.0 <= tp).saturating_sub(1);
            return Some(tape.get(at).map_or(value, |e| e.1));
        }
        Some(a.received(t, k, value, None))
    }

    /// Puts `x_j + d_ij` on each intercepted link, in place, from the values `x_j` seen
    /// on them at `t` (see the module's documentation); `false` when the links deliver
    /// nothing now (`dos`: its windows are those of every link it attacks, and the whole
    /// bundle is dropped).
    pub fn inject(&mut self, t: f64, values: &mut [f64]) -> bool {
        for (l, v) in self.links.iter().zip(values.iter()) {
            self.seen[l.from] = *v;
        }
        if self.index.is_some() {
            for (n, v) in values.iter_mut().enumerate().take(self.links.len()) {
                match self.per_link(n, t, *v) {
                    Some(r) => *v = r,
                    None => return false,
                }
            }
            return true;
        }
        self.sc.attack.apply(t, &self.seen, &mut self.d);
        for (l, v) in self.links.iter().zip(values.iter_mut()) {
            *v += self.d[l.to] / self.degree[l.to] as f64;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::load_text;
    use std::path::Path;

    const PAPER: &str = include_str!("../../../scenarios/paper-simulation.toml");

    fn paper(overrides: &[&str]) -> Arc<Scenario> {
        let ov: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        Arc::new(
            load_text(PAPER, Path::new("p.toml"), "p", &ov)
                .unwrap()
                .scenario,
        )
    }

    #[test]
    fn relay_attack_equals_the_model_attack() {
        // The offset attack split over the links and added in flight gives the same d as
        // the model's d(x, t) when evaluated on the same x.
        let sc = paper(&[]);
        let mut atk = AttackerCore::new(sc.clone());
        // It intercepts the graph's directed links, each once, and nothing else.
        assert_eq!(atk.links().len(), 2 * sc.graph.edges().len());
        assert!(atk.links().iter().all(|l| sc.graph.has_edge(l.from, l.to)));
        let x = [1.0, -2.0, 3.5, 0.0, 9.0];
        let mut v: Vec<f64> = atk.links().iter().map(|l| x[l.from]).collect();
        atk.inject(0.3, &mut v);
        let mut d_links = [0.0; 5];
        for (l, r) in atk.links().iter().zip(&v) {
            d_links[l.to] += r - x[l.from];
        }
        let mut d = [0.0; 5];
        sc.attack.apply(0.3, &x, &mut d);
        for i in 0..5 {
            assert!((d[i] - d_links[i]).abs() < 1e-12, "{i}: {d:?} {d_links:?}");
        }
    }

    fn compare(file: &str) -> Arc<Scenario> {
        let path = format!(
            "{}/../../scenarios/compare/{file}",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).unwrap();
        Arc::new(
            load_text(&text, Path::new(&path), "c", &[])
                .unwrap()
                .scenario,
        )
    }

    /// A byzantine agent's links carry the attacker's values, exactly, per receiver;
    /// the other links are not intercepted.
    #[test]
    fn byzantine_links_carry_the_attackers_value_per_receiver() {
        let sc = compare("ring10-byzantine.toml");
        let mut atk = AttackerCore::new(sc);
        assert!(atk.links().iter().all(|l| l.from == 5));
        assert_eq!(atk.links().len(), 6);
        assert_eq!(atk.inject_link(2.0, 5, 3, 0.7), Some(25.0));
        assert_eq!(atk.inject_link(2.0, 5, 4, 0.7), Some(-25.0 + 0.1 * 2.0));
        assert_eq!(atk.inject_link(2.0, 0, 1, 0.7), None);
    }

    /// DoS: nothing is delivered during a window (`[0.5, 1.5)`, then every 2 s), the
    /// value as sent outside.
    #[test]
    fn dos_drops_what_the_links_carry_during_a_window() {
        let sc = compare("ring10-dos.toml");
        let mut atk = AttackerCore::new(sc);
        let l = atk.links()[0];
        assert_eq!(atk.inject_link(0.2, l.from, l.to, 1.25), Some(1.25));
        assert_eq!(atk.inject_link(0.5, l.from, l.to, 1.25), None);
        assert_eq!(atk.inject_link(1.49, l.from, l.to, 1.25), None);
        assert_eq!(atk.inject_link(1.5, l.from, l.to, 3.0), Some(3.0));
        assert_eq!(atk.inject_link(2.7, l.from, l.to, 3.0), None);
        let mut bundle = vec![1.0; atk.links().len()];
        assert!(!atk.inject(0.9, &mut bundle));
        assert!(atk.inject(1.9, &mut bundle));
        assert_eq!(bundle, vec![1.0; atk.links().len()]);
    }

    /// Replay: what a link carried during `[0, 2)` comes back from `t = 6` on, the last
    /// value recorded at or before the replayed time, in a loop.
    #[test]
    fn replay_plays_back_what_each_link_carried() {
        let sc = compare("ring10-replay.toml");
        let mut atk = AttackerCore::new(sc);
        let (a, b) = (atk.links()[0], atk.links()[1]);
        for k in 0..40 {
            let t = k as f64 * 0.1;
            assert_eq!(atk.inject_link(t, a.from, a.to, t), Some(t));
            assert_eq!(atk.inject_link(t, b.from, b.to, -t), Some(-t));
        }
        // Only the recorded window [0, 2) is kept: 20 messages per link (0.0 to 1.9 s),
        // not the one at 2.0 s nor any later.
        assert_eq!(atk.tape[0].len(), 20);
        assert_eq!(atk.tape[1].len(), 20);
        // 6.55 s replays 0.55 s: the last recorded value at or before it was sent at 0.5.
        let at = |atk: &mut AttackerCore, t: f64, l: Link| atk.inject_link(t, l.from, l.to, 99.0);
        assert!((at(&mut atk, 6.55, a).unwrap() - 0.5).abs() < 1e-12);
        assert!((at(&mut atk, 6.55, b).unwrap() + 0.5).abs() < 1e-12);
        // The loop restarts at 8 s: 9.05 s replays 1.05 s.
        assert!((at(&mut atk, 9.05, a).unwrap() - 1.0).abs() < 1e-12);
        // Before the replay starts a link carries what is sent.
        assert_eq!(at(&mut atk, 5.0, a), Some(99.0));
        assert_eq!(atk.tape[0].len(), 20);
    }
}
