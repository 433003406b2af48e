//! Renders one picture of each kind with synthetic data, for a visual check.
//!
//! `cargo run -p auxlayer-plot --example gallery -- OUT_DIR` (default `plot-gallery`).

use auxlayer_plot::{
    save, save_animation, save_plane, Figure, Frame, Panel, PlaneScene, Pose, Series, Style,
};
use std::f64::consts::PI;
use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "plot-gallery".into()),
    );
    let n = 200_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-4).collect();
    let x0 = 2.0;
    let xs: Vec<Vec<f64>> = (0..4)
        .map(|i| {
            let a = (i as f64 - 1.5) * 3.0;
            let rate = 0.6 + 0.25 * i as f64;
            t.iter()
                .map(|&t| {
                    x0 + a * (-rate * t).exp() * (3.0 * t + i as f64).cos()
                        + 0.02 * (900.0 * t).sin()
                })
                .collect()
        })
        .collect();

    // 1. Stacked states with reference lines, styles and a long series.
    let mut states = Panel::new("physical state x_i [-]")
        .title("Physical layer")
        .hline(x0, "leader x0 = 2")
        .hline(-5.0, "attacker target x_ad = -5");
    let styles = [Style::Solid, Style::Dashed, Style::DashDot, Style::Dotted];
    for (i, x) in xs.iter().enumerate() {
        states = states
            .series(Series::line(format!("x{}", i + 1), t.clone(), x.clone()).style(styles[i]));
    }
    let z: Vec<f64> = t.iter().map(|&t| x0 * (1.0 - (-t).exp())).collect();
    let aux = Panel::new("auxiliary state z_i [-]")
        .title("Auxiliary layer")
        .series(Series::line("z1", t.clone(), z.clone()))
        .series(Series::line(
            "z2",
            t.clone(),
            z.iter().map(|v| v * 0.9).collect::<Vec<_>>(),
        ));
    let ev_t: Vec<f64> = (0..300)
        .map(|k| (k as f64 * 0.0667).powf(1.1))
        .filter(|&v| v < 20.0)
        .collect();
    let ev_y: Vec<f64> = ev_t
        .iter()
        .map(|&v| 0.05 + 0.4 * (-v / 5.0).exp())
        .collect();
    let events = Panel::new("inter-event time [s]")
        .title("Events of agent 1")
        .series(Series::stems("agent 1", ev_t.clone(), ev_y.clone()))
        .hline(0.02, "MIET bound");
    let fig = Figure::new(
        "Event-triggered consensus with auxiliary layer (beta = 2)",
        "time t [s]",
    )
    .panel(states)
    .panel(aux)
    .panel(events);
    let start = std::time::Instant::now();
    println!(
        "{:?} in {:?}",
        save(&fig, &out.join("states"))?,
        start.elapsed()
    );

    // 2. Log axis with markers and a right-hand axis (trade-off plot).
    let beta: Vec<f64> = (0..12)
        .map(|k| 0.25 * 2f64.powi(k / 2) * if k % 2 == 1 { 1.5 } else { 1.0 })
        .collect();
    let events: Vec<f64> = beta.iter().map(|b| 40.0 + 3000.0 / (1.0 + b)).collect();
    let err: Vec<f64> = beta.iter().map(|b| 0.8 / (1.0 + 0.3 * b)).collect();
    let fig = Figure::new(
        "Trade-off: events against final error",
        "inter-layer gain beta [-]",
    )
    .panel(
        Panel::new("number of events [-]")
            .log_y(true)
            .series(Series::line("events", beta.clone(), events).style(Style::Solid))
            .series(Series::markers("", beta.clone(), vec![3000.0; beta.len()]).color(0))
            .y2_label("final error |x - x0| [-]")
            .y2_series(
                Series::line("error", beta.clone(), err)
                    .style(Style::Dashed)
                    .color(1),
            ),
    );
    println!("{:?}", save(&fig, &out.join("tradeoff"))?);

    // 3. Constant, NaN, non-positive-on-log and out-of-range data.
    let fig = Figure::new("Odd data", "k [-]")
        .panel(
            Panel::new("value [-]")
                .series(Series::line(
                    "constant",
                    vec![0.0, 1.0, 2.0, 3.0],
                    vec![1.0; 4],
                ))
                .series(Series::line(
                    "with gaps",
                    vec![0.0, 1.0, 2.0, 3.0, 4.0],
                    vec![0.9, f64::NAN, 1.05, 1.1, f64::INFINITY],
                )),
        )
        .panel(
            Panel::new("log count [-]")
                .log_y(true)
                .series(Series::stems(
                    "events",
                    vec![0.5, 1.0, 2.0, 2.5],
                    vec![0.0, -1.0, 5.0, 300.0],
                )),
        )
        .panel(
            Panel::new("clipped [-]")
                .y_range(0.0, 1.0)
                .series(Series::line(
                    "far",
                    vec![0.0, 1.0, 2.0, 3.0],
                    vec![-1e300, 1e300, 0.5, 0.2],
                )),
        );
    println!("{:?}", save(&fig, &out.join("odd"))?);

    // 4. Plane view: robots converging in angle on their circles.
    let radii = [1.0, 2.0, 3.0, 4.0];
    let leader = PI / 4.0;
    let theta0 = [PI, -PI / 2.0, 2.5, 0.3];
    let angle = |i: usize, t: f64| leader + (theta0[i] - leader) * (-0.5 * t).exp();
    let steps = 400;
    let paths: Vec<Vec<(f64, f64)>> = (0..4)
        .map(|i| {
            (0..=steps)
                .map(|k| {
                    let a = angle(i, k as f64 * 0.025);
                    (radii[i] * a.cos(), radii[i] * a.sin())
                })
                .collect()
        })
        .collect();
    let pose = |i: usize, t: f64| {
        let a = angle(i, t);
        let da = angle(i, t + 1e-3) - a;
        let heading = a + if da >= 0.0 { PI / 2.0 } else { -PI / 2.0 };
        Pose::new(radii[i] * a.cos(), radii[i] * a.sin(), heading)
    };
    let labels: Vec<String> = (1..=4).map(|i| format!("robot {i}")).collect();
    let scene = PlaneScene {
        title: "Robots on concentric circles".into(),
        circles: radii.to_vec(),
        paths,
        starts: (0..4).map(|i| pose(i, 0.0)).collect(),
        ends: (0..4).map(|i| pose(i, 10.0)).collect(),
        labels,
        leader_angle: Some(leader),
        target_angle: Some(leader + 2.0),
        unit: "m".into(),
        size: 900,
        numbers: vec![],
    };
    println!("{:?}", save_plane(&scene, &out.join("plane"))?);

    // 5. Animation.
    let frames: Vec<Frame> = (0..40)
        .map(|k| {
            let t = k as f64 * 0.25;
            Frame {
                t,
                poses: (0..4).map(|i| pose(i, t)).collect(),
            }
        })
        .collect();
    let start = std::time::Instant::now();
    let anim = PlaneScene { size: 600, ..scene };
    let gif = save_animation(&anim, &frames, &out.join("robots.gif"), 100)?;
    println!("{gif:?} in {:?}", start.elapsed());
    Ok(())
}
