//! End-to-end rendering: files are written, text is really drawn, odd data is handled.

use auxlayer_plot::{
    plane_svg_string, save, save_animation, save_plane, to_svg_string, Figure, Frame, Panel,
    PlaneScene, PlotError, Pose, RefLine, Series, Style,
};
use std::path::Path;

const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

fn ramp(n: usize) -> (Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 0.01).collect();
    let y: Vec<f64> = t.iter().map(|t| (-t).exp() * (5.0 * t).cos()).collect();
    (t, y)
}

fn sample_figure() -> Figure {
    let (t, y) = ramp(500);
    let ev: Vec<f64> = (0..40).map(|k| k as f64 * 0.12).collect();
    let gaps: Vec<f64> = ev.iter().map(|v| 0.05 + 0.01 * v).collect();
    Figure::new("Consensus of followers", "time t [s]")
        .panel(
            Panel::new("state x [-]")
                .title("Physical layer")
                .series(Series::line("x1", t.clone(), y.clone()))
                .series(
                    Series::line(
                        "x2",
                        t.clone(),
                        y.iter().map(|v| v * 0.5).collect::<Vec<_>>(),
                    )
                    .style(Style::Dashed),
                )
                .series(
                    Series::line("x3", t.clone(), y.iter().map(|v| -v).collect::<Vec<_>>())
                        .style(Style::DashDot),
                )
                .series(
                    Series::line("", t.clone(), y.iter().map(|v| v + 0.2).collect::<Vec<_>>())
                        .style(Style::Dotted),
                )
                .ref_line(RefLine::horizontal(0.0, "leader x0"))
                .vline(2.0, "attack starts"),
        )
        .panel(
            Panel::new("inter-event time [s]")
                .log_y(true)
                .series(Series::stems("agent 1", ev.clone(), gaps.clone()))
                .series(Series::markers("agent 2", ev, gaps).color(3))
                .hline(0.04, "MIET bound"),
        )
}

fn assert_files(paths: &[std::path::PathBuf], title: &str, labels: &[&str]) {
    assert_eq!(paths.len(), 2);
    let png = std::fs::read(&paths[0]).unwrap();
    assert!(paths[0].extension().unwrap() == "png");
    assert!(png.len() > 5_000, "PNG is only {} bytes", png.len());
    assert_eq!(&png[..8], &PNG_SIGNATURE);
    assert!(paths[1].extension().unwrap() == "svg");
    let svg = std::fs::read_to_string(&paths[1]).unwrap();
    assert!(svg.len() > 2_000);
    assert_text(&svg, title);
    for l in labels {
        assert_text(&svg, l);
    }
}

/// The SVG has `text` inside a `<text>` element.
fn assert_text(svg: &str, text: &str) {
    let found = svg.split("<text").skip(1).any(|el| {
        let body = el.split("</text>").next().unwrap_or("");
        let content = body.split_once('>').map(|(_, c)| c.trim()).unwrap_or("");
        content == text
    });
    assert!(found, "no <text> element with {text:?}");
}

#[test]
fn figure_is_written_as_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let paths = save(&sample_figure(), &dir.path().join("nested/figure")).unwrap();
    assert_eq!(paths[0], dir.path().join("nested/figure.png"));
    assert_eq!(paths[1], dir.path().join("nested/figure.svg"));
    assert_files(
        &paths,
        "Consensus of followers",
        &[
            "time t [s]",
            "state x [-]",
            "inter-event time [s]",
            "Physical layer",
            "x1",
            "agent 1",
            "leader x0",
            "MIET bound",
            "attack starts",
        ],
    );
}

#[test]
fn stem_keeps_its_dots() {
    let dir = tempfile::tempdir().unwrap();
    let paths = save(&sample_figure(), &dir.path().join("run.v2")).unwrap();
    assert_eq!(paths[0], dir.path().join("run.v2.png"));
}

#[test]
fn png_text_is_rendered_from_the_embedded_font() {
    let dir = tempfile::tempdir().unwrap();
    let mut a = sample_figure();
    a.panels.truncate(1);
    let mut b = a.clone();
    b.title = "Another title".into();
    let pa = save(&a, &dir.path().join("a")).unwrap();
    let pb = save(&b, &dir.path().join("b")).unwrap();
    let (ia, ib) = (
        std::fs::read(&pa[0]).unwrap(),
        std::fs::read(&pb[0]).unwrap(),
    );
    assert_ne!(ia, ib, "changing the title text must change the picture");
}

#[test]
fn svg_string_has_both_axes() {
    let (t, y) = ramp(200);
    let fig = Figure::new("Trade-off", "gain beta [-]").panel(
        Panel::new("events [-]")
            .log_y(true)
            .series(Series::line(
                "events",
                t.clone(),
                y.iter().map(|v| 10.0 + 100.0 * v.abs()).collect::<Vec<_>>(),
            ))
            .y2_label("error [-]")
            .y2_series(Series::line("error", t, y).style(Style::Dashed)),
    );
    let svg = to_svg_string(&fig).unwrap();
    assert!(svg.starts_with("<svg"));
    for text in [
        "Trade-off",
        "gain beta [-]",
        "events [-]",
        "error [-]",
        "error (right axis)",
    ] {
        assert_text(&svg, text);
    }
}

#[test]
fn default_sizes_follow_the_panel_count() {
    let one = Figure::new("a", "b").panel(Panel::new("c"));
    assert_eq!(one.pixel_size(), (1200, 700));
    let three = one.clone().panel(Panel::new("d")).panel(Panel::new("e"));
    assert_eq!(three.pixel_size(), (1200, 1400));
    assert_eq!(three.size(800, 600).pixel_size(), (800, 600));
}

#[test]
fn mismatched_lengths_are_reported() {
    let fig = Figure::new("bad", "t").panel(
        Panel::new("y")
            .series(Series::line("ok", vec![0.0, 1.0], vec![0.0, 1.0]))
            .series(Series::line("short", vec![0.0, 1.0, 2.0], vec![0.0, 1.0])),
    );
    match to_svg_string(&fig) {
        Err(PlotError::LengthMismatch {
            panel: 0,
            series: 1,
            label,
            x_len: 3,
            y_len: 2,
        }) => assert_eq!(label, "short"),
        other => panic!("unexpected {other:?}"),
    }
    let dir = tempfile::tempdir().unwrap();
    let err = save(&fig, &dir.path().join("bad")).unwrap_err();
    assert!(
        err.to_string().contains("x has 3 values but y has 2"),
        "{err}"
    );
    assert!(!dir.path().join("bad.png").exists());
}

#[test]
fn empty_and_nan_series_are_reported() {
    let empty = Figure::new("e", "t").panel(Panel::new("y").series(Series::line(
        "none",
        Vec::<f64>::new(),
        Vec::<f64>::new(),
    )));
    assert!(matches!(
        to_svg_string(&empty),
        Err(PlotError::EmptySeries { .. })
    ));
    let nan = Figure::new("n", "t").panel(Panel::new("y").y2_label("z").y2_series(Series::line(
        "nan",
        vec![0.0, 1.0],
        vec![f64::NAN, f64::INFINITY],
    )));
    assert!(matches!(
        to_svg_string(&nan),
        Err(PlotError::NoFiniteData {
            panel: 0,
            series: 0,
            len: 2,
            ..
        })
    ));
    let none = Figure::new("p", "t");
    assert!(matches!(
        to_svg_string(&none),
        Err(PlotError::NoPanels { .. })
    ));
    let range = Figure::new("r", "t").panel(
        Panel::new("y")
            .series(Series::line("a", vec![1.0], vec![1.0]))
            .y_range(0.0, 10.0)
            .log_y(true),
    );
    assert!(matches!(
        to_svg_string(&range),
        Err(PlotError::InvalidRange { .. })
    ));
    let size = Figure::new("s", "t").panel(Panel::new("y")).size(10, 10);
    assert!(matches!(
        to_svg_string(&size),
        Err(PlotError::InvalidSize { .. })
    ));
}

#[test]
fn odd_data_does_not_panic() {
    let fig = Figure::new("odd", "t")
        .panel(
            Panel::new("constant")
                .series(Series::line("c", vec![0.0, 1.0, 2.0], vec![3.0; 3]))
                .series(Series::line(
                    "gaps",
                    vec![0.0, f64::NAN, 2.0, 3.0],
                    vec![1.0, 2.0, f64::NAN, 4.0],
                ))
                .series(Series::markers("single", vec![1.5], vec![3.0])),
        )
        .panel(
            Panel::new("log with zeros")
                .log_y(true)
                .series(Series::stems(
                    "s",
                    vec![0.0, 1.0, 2.0],
                    vec![0.0, -1.0, 5.0],
                ))
                .hline(-3.0, "not shown on a log axis"),
        )
        .panel(Panel::new("no data, fixed range").y_range(2.0, 2.0))
        .panel(
            Panel::new("out of range")
                .y_range(0.0, 1.0)
                .series(Series::line(
                    "far",
                    vec![0.0, 1.0, 2.0],
                    vec![-1e300, 1e300, 0.5],
                )),
        )
        .x_range(0.0, 0.0);
    let svg = to_svg_string(&fig).unwrap();
    assert_text(&svg, "odd");
    let one_point = Figure::new("one", "t").panel(Panel::new("y").series(Series::line(
        "p",
        vec![5.0],
        vec![5.0],
    )));
    to_svg_string(&one_point).unwrap();
}

#[test]
fn long_series_are_decimated() {
    let n = 1_000_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-5).collect();
    let y: Vec<f64> = t
        .iter()
        .map(|t| (t * 50.0).sin() + 0.1 * (t * 1e4).sin())
        .collect();
    let ev: Vec<f64> = t.iter().step_by(10).copied().collect();
    let ones = vec![1.0; ev.len()];
    let fig = Figure::new("long", "t [s]").panel(
        Panel::new("y [-]")
            .series(Series::line("y", t, y))
            .series(Series::stems("events", ev, ones)),
    );
    let start = std::time::Instant::now();
    let svg = to_svg_string(&fig).unwrap();
    assert!(svg.len() < 3_000_000, "SVG has {} bytes", svg.len());
    // Generous bound for unoptimised builds.
    assert!(start.elapsed().as_secs() < 30);
}

fn scene() -> PlaneScene {
    let path = |r: f64, a0: f64, a1: f64| -> Vec<(f64, f64)> {
        (0..=100)
            .map(|k| {
                let a = a0 + (a1 - a0) * k as f64 / 100.0;
                (r * a.cos(), r * a.sin())
            })
            .collect()
    };
    PlaneScene {
        title: "Robots in the plane".into(),
        circles: vec![1.0, 2.0],
        paths: vec![path(1.0, 3.0, 0.8), path(2.0, -1.5, 0.8)],
        starts: vec![
            Pose::new(3f64.cos(), 3f64.sin(), 3.0 - 1.57),
            Pose::new(2.0 * (-1.5f64).cos(), 2.0 * (-1.5f64).sin(), 0.07),
        ],
        ends: vec![
            Pose::new(0.8f64.cos(), 0.8f64.sin(), 0.8 - 1.57),
            Pose::new(2.0 * 0.8f64.cos(), 2.0 * 0.8f64.sin(), 2.37),
        ],
        labels: vec!["robot 1".into(), "robot 2".into()],
        leader_angle: Some(0.8),
        target_angle: Some(-2.0),
        unit: "m".into(),
        size: 600,
        numbers: vec![],
    }
}

#[test]
fn plane_is_written_as_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let paths = save_plane(&scene(), &dir.path().join("plane")).unwrap();
    assert_files(
        &paths,
        "Robots in the plane",
        &[
            "x [m]",
            "y [m]",
            "robot 1",
            "leader ray (angle x0)",
            "attack target ray (angle x_ad)",
            "start pose (hollow)",
            "end pose (filled)",
        ],
    );
    let svg = plane_svg_string(&scene()).unwrap();
    assert_text(&svg, "robot 2");
    // Nothing but a title, and NaN poses, still draw.
    let bare = PlaneScene {
        title: "empty".into(),
        starts: vec![Pose::new(f64::NAN, 0.0, 0.0)],
        ..PlaneScene::default()
    };
    assert_text(&plane_svg_string(&bare).unwrap(), "empty");
}

fn gif_frames(path: &Path) -> Vec<Vec<u8>> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let mut dec = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let mut frames = Vec::new();
    while let Some(f) = dec.read_next_frame().unwrap() {
        frames.push(f.buffer.to_vec());
    }
    frames
}

#[test]
fn animation_has_many_frames() {
    let dir = tempfile::tempdir().unwrap();
    let frames: Vec<Frame> = (0..6)
        .map(|k| {
            let a = k as f64 * 0.3;
            Frame {
                t: k as f64 * 0.5,
                poses: vec![
                    Pose::new(a.cos(), a.sin(), a + 1.57),
                    Pose::new(2.0 * (-a).cos(), 2.0 * (-a).sin(), -a - 1.57),
                ],
            }
        })
        .collect();
    let anim = PlaneScene {
        circles: vec![1.0, 2.0],
        labels: vec!["r1".to_string(), "r2".to_string()],
        leader_angle: Some(0.5),
        target_angle: Some(2.0),
        unit: "m".into(),
        size: 300,
        ..PlaneScene::default()
    };
    let path = dir.path().join("anim/robots.gif");
    let out = save_animation(&anim, &frames, &path, 80).unwrap();
    assert_eq!(out, path);
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    assert!(bytes.len() > 5_000);
    let decoded = gif_frames(&path);
    assert_eq!(decoded.len(), 6);
    assert!(
        decoded.windows(2).all(|w| w[0] != w[1]),
        "frames must change"
    );

    let err = save_animation(&anim, &[], &path, 80).unwrap_err();
    assert!(matches!(err, PlotError::NoFrames { .. }));
}

#[test]
fn unwritable_target_names_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let err = save(&sample_figure(), &blocker.join("fig")).unwrap_err();
    assert!(err.to_string().contains("file"), "{err}");
    assert!(matches!(err, PlotError::Io { .. }));
}

#[test]
fn legend_beside_the_plot_and_markers_are_drawn_and_data_fills_the_axes() {
    use auxlayer_plot::{bounds, Legend, Marker};
    let (t, y) = ramp(300);
    let fig = Figure::new("Markers", "t [s]").panel(
        Panel::new("y [-]")
            .legend(Legend::Right)
            .series(Series::line("solid", t.clone(), y.clone()).width(4))
            .series(
                Series::line("same, dashed with circles", t.clone(), y.clone())
                    .style(Style::Dashed)
                    .marker(Marker::Circle),
            )
            .series(
                Series::markers("three squares", vec![0.5, 1.5, 2.5], vec![0.1, 0.2, 0.3])
                    .marker(Marker::Square),
            ),
    );
    let svg = to_svg_string(&fig).unwrap();
    for l in ["solid", "same, dashed with circles", "three squares"] {
        assert_text(&svg, l);
    }
    let b = bounds(&fig);
    let (fx, fy) = b[0].fill();
    assert!(fx > 0.95 && fy > 0.85, "{:?}", b[0]);
    // Hidden: no legend text at all.
    let mut hidden = fig.clone();
    hidden.panels[0].legend = Legend::Hidden;
    assert!(!to_svg_string(&hidden).unwrap().contains("three squares"));
    // A fixed range that leaves room is seen as such.
    let padded = fig.clone().panel(
        Panel::new("p")
            .series(Series::line("a", t, y))
            .y_range(-10.0, 10.0),
    );
    assert!(bounds(&padded)[1].fill().1 < 0.2);
}
