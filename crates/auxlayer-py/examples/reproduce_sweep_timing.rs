//! Times `auxlayer reproduce`'s own beta sweep alone: the same jobs (Table I's beta = 5
//! scenario, adaptive, continuous coupling at beta = 0) through the same `execute`, in
//! parallel on rayon's pool, as `reproduce` runs them. Prints the wall time of each
//! repetition and the median, in seconds, as JSON (read by python/benches/bench.py).
//!
//! `cargo run --release -p auxlayer-py --example reproduce_sweep_timing -- [points] [repeats]`
use auxlayer_paper::reproduce::{execute, jobs, load_paper_set, Group};
use rayon::prelude::*;
use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let points: usize = args.next().map_or(61, |a| a.parse().expect("points"));
    let repeats: usize = args.next().map_or(7, |a| a.parse().expect("repeats"));
    let set = load_paper_set(None).expect("the built-in paper scenarios");
    let sweep: Vec<_> = jobs(&set, points)
        .expect("the jobs")
        .into_iter()
        .filter(|j| j.group == Group::Sweep)
        .collect();
    assert_eq!(sweep.len(), points);
    let mut times = Vec::new();
    let mut events = 0;
    for _ in 0..repeats {
        let t = Instant::now();
        let done: Vec<_> = sweep
            .clone()
            .into_par_iter()
            .map(|j| execute(j).expect("a sweep run"))
            .collect();
        times.push(t.elapsed().as_secs_f64());
        events = done
            .iter()
            .map(|d| d.summary.events.physical.count + d.summary.events.auxiliary.count)
            .sum::<usize>();
    }
    let mut sorted = times.clone();
    sorted.sort_by(f64::total_cmp);
    println!(
        "{{\"points\": {points}, \"threads\": {}, \"events\": {events}, \"times\": {times:?}, \"median\": {}}}",
        rayon::current_num_threads(),
        sorted[sorted.len() / 2]
    );
}
