//! The floor of a per-agent Euler step: one bare pass over the graph's edges, the sparse
//! product `A x` of the scenario's own system matrix (same size, same storage), and the
//! pass the step makes, both layers' products `A x`, `A z` in one pass over the edges
//! (`mul_pair_onto`). Prints one JSON line: agents, stored entries, seconds per product
//! and per pair product (medians of 9 batches).
//!
//! `cargo run --release -p auxlayer --example csr_floor -- scenarios/bench/rgg-1e4.toml`
use std::time::Instant;

fn main() {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "scenarios/bench/rgg-1e4.toml".to_string());
    let sc = auxlayer::Scenario::from_path(std::path::Path::new(&path), &[])
        .unwrap_or_else(|e| panic!("{e}"));
    let law = sc.law();
    let n = law.n();
    let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut out = vec![0.0; n];
    let reps = (2_000_000 / law.a.nnz().max(1)).max(10);
    let mut per = Vec::new();
    for _ in 0..9 {
        let start = Instant::now();
        for _ in 0..reps {
            law.a.mul_add(1.0, &x, &mut out);
        }
        per.push(start.elapsed().as_secs_f64() / reps as f64);
    }
    per.sort_by(f64::total_cmp);
    let z: Vec<f64> = (0..n).map(|i| (i as f64 * 0.11).cos()).collect();
    let (base_x, base_z) = (vec![0.25; n], vec![-0.25; n]);
    let (mut ox, mut oz) = (vec![0.0; n], vec![0.0; n]);
    let mut scratch = Vec::new();
    let mut pair = Vec::new();
    for _ in 0..9 {
        let start = Instant::now();
        for _ in 0..reps {
            law.a
                .mul_pair_onto(&x, &z, &mut scratch, &base_x, &base_z, &mut ox, &mut oz);
        }
        pair.push(start.elapsed().as_secs_f64() / reps as f64);
    }
    pair.sort_by(f64::total_cmp);
    println!(
        "{{\"agents\": {n}, \"nnz\": {}, \"product_s\": {:e}, \"pair_s\": {:e}, \"checksum\": {:e}}}",
        law.a.nnz(),
        per[4],
        pair[4],
        out.iter().chain(&ox).chain(&oz).sum::<f64>()
    );
}
