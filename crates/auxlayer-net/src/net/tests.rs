//! The prediction's delay in run time.
use super::nodes::*;
use super::summary::*;
use crate::stats::NodeStats;

fn node(name: &str, latency_us: &[f64]) -> NodeStats {
    NodeStats {
        node: name.into(),
        latency_us: latency_us.to_vec(),
        ..NodeStats::default()
    }
}

/// Catches the prediction's delay left in wall time (`time_scale` not applied): the
/// median one-way latency of the layers' messages (the attacker's left out), in
/// seconds of run time, is the wall median times `time_scale`, and it is the
/// `hardware.delay` the prediction runs with.
#[test]
fn the_prediction_delay_is_the_wall_median_in_run_time() {
    let stats = [
        node("physical", &[400.0, 100.0, 900.0]),
        node("auxiliary", &[300.0, 700.0]),
        node("attacker", &[1e6, 2e6, 3e6, 4e6, 5e6, 6e6]),
    ];
    // The layers' five latencies sorted: 100, 300, 400, 700, 900 us; the median 400 us.
    let wall_median_s = 400e-6;
    for time_scale in [1.0, 10.0, 0.5] {
        let got = median_latency_s(&stats, time_scale);
        let want = wall_median_s * time_scale;
        assert!(
            (got - want).abs() <= 1e-15,
            "time_scale {time_scale}: delay {got} s of run time, expected {want}"
        );
        let delay = prediction_overrides(1e-3, got)
            .into_iter()
            .find_map(|o| o.strip_prefix("hardware.delay=").map(str::to_string))
            .expect("a hardware.delay override");
        let delay: f64 = delay.parse().unwrap();
        assert!((delay - want).abs() <= 1e-15, "hardware.delay={delay}");
    }
}

/// Two runs with one `--out` merged each other's logs into one "completed" summary:
/// the second is now refused while the first holds the directory, and may go once the
/// first has let it go (or has died).
#[test]
fn an_output_directory_is_claimed_by_one_run_at_a_time() {
    use super::options::OutLock;
    let dir = std::env::temp_dir().join(format!("auxlayer-outlock-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let first = OutLock::claim(&dir).unwrap();
    let e = OutLock::claim(&dir).unwrap_err().to_string();
    assert!(e.contains("another auxlayer net"), "{e}");
    assert!(e.contains(&std::process::id().to_string()), "{e}");
    drop(first);
    let again = OutLock::claim(&dir).unwrap();
    drop(again);
    // A claim left by a process that has ended is taken over (Linux: /proc).
    if std::path::Path::new("/proc/self").exists() {
        std::fs::write(dir.join(".auxlayer-net.lock"), "4294967295").unwrap();
        let taken = OutLock::claim(&dir).unwrap();
        drop(taken);
    }
    assert!(!dir.join(".auxlayer-net.lock").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
