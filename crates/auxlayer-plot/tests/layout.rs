//! Layout on the geometry the pictures are drawn with: captions belong to their panel,
//! legends and labels stay off the data, dense stems do not merge into an area.

use auxlayer_plot::{layout, Figure, FigureLayout, Legend, Panel, PixelBox, Series, Style};

/// Three stacked panels with captions, on a shared x axis.
fn stacked() -> Figure {
    let x: Vec<f64> = (0..=60).map(|k| f64::from(k) * 0.1).collect();
    let panel = |name: &str, f: fn(f64) -> f64| {
        Panel::new(format!("{name} [-]"))
            .title(format!("The {name} against beta"))
            .legend(Legend::Right)
            .series(Series::line(
                name,
                x.clone(),
                x.iter().map(|&v| f(v)).collect::<Vec<_>>(),
            ))
    };
    Figure::new("Trade-off", "inter-layer gain beta [-]")
        .panel(panel("events", |b| 10.0 + b * b).log_y(true))
        .panel(panel("error", |b| 12.0 - 2.0 * b))
        .panel(panel("difference", |b| (b * 2.0).sin()))
        .size(1200, 1400)
}

/// The texts drawn inside `area` (wholly or partly), by their strings.
fn texts_in<'a>(lay: &'a FigureLayout, area: &PixelBox) -> Vec<&'a str> {
    lay.texts
        .iter()
        .filter(|t| t.area.overlaps(area))
        .map(|t| t.text.as_str())
        .collect()
}

#[test]
fn a_caption_sits_nearer_its_own_plot_than_the_tick_labels_above() {
    let fig = stacked();
    let lay = layout(&fig).unwrap();
    assert_eq!(lay.panels.len(), 3);
    for k in 1..lay.panels.len() {
        let p = &lay.panels[k];
        let (title, plot) = (p.title.unwrap(), p.plot.unwrap());
        // Nothing else drawn over the caption.
        let over: Vec<&str> = lay
            .texts
            .iter()
            .filter(|t| t.area.overlaps(&title) && !t.text.starts_with("The "))
            .map(|t| t.text.as_str())
            .collect();
        assert!(over.is_empty(), "panel {k}: {over:?} over its caption");
        // The nearest text above it (the upper panel's tick labels or axis label) is at
        // least twice as far as its own plot below it.
        let above = lay
            .texts
            .iter()
            .filter(|t| {
                t.area.bottom <= title.top + 0.5
                    && t.area.right > title.left
                    && t.area.left < title.right
            })
            .map(|t| t.area.bottom)
            .fold(f64::NEG_INFINITY, f64::max);
        let gap_above = title.top - above;
        let gap_below = plot.top - title.bottom;
        assert!(gap_below > 0.0, "panel {k}: caption inside its plot");
        assert!(
            gap_above >= 2.0 * gap_below,
            "panel {k}: {gap_above:.0} px to the text above, {gap_below:.0} px to its plot"
        );
    }
}

#[test]
fn every_panel_can_name_the_shared_x_axis() {
    let label = "inter-layer gain beta [-]";
    let count = |f: &Figure| {
        layout(f)
            .unwrap()
            .texts
            .iter()
            .filter(|t| t.text == label)
            .count()
    };
    assert_eq!(count(&stacked()), 1);
    assert_eq!(count(&stacked().x_label_each(true)), 3);
}

/// A panel of stems: `n` events in `(from, to]` of 20 s, with two bounds drawn as lines.
fn events_within(n: usize, legend: Legend, from: f64, to: f64) -> Figure {
    let t: Vec<f64> = (1..=n)
        .map(|k| from + (to - from) * k as f64 / n as f64)
        .collect();
    let iv: Vec<f64> = t
        .iter()
        .map(|t| 0.004 + 0.001 * (t * 3.0).sin().abs() + 0.0005 * t)
        .collect();
    Figure::new("Events", "time t [s]").panel(
        Panel::new("inter-event time [s]")
            .title("Events")
            .log_y(true)
            .legend(legend)
            .series(Series::stems("both layers", t, iv))
            .vline(0.0, "")
            .vline(20.0, "")
            .hline(0.0041, "direct bound 4.1e-3 s")
            .hline(0.0030, "appendix bound 3.0e-3 s"),
    )
}

fn events(n: usize, legend: Legend) -> Figure {
    events_within(n, legend, 0.0, 20.0)
}

#[test]
fn dense_stems_do_not_merge_into_an_area_and_keep_every_tip() {
    for n in [40, 2000] {
        let fig = events(n, Legend::Right);
        let lay = layout(&fig).unwrap();
        let p = &lay.panels[0];
        let mut xs: Vec<f64> = p.stems.iter().map(|s| s[0].0).collect();
        xs.sort_by(f64::total_cmp);
        for w in xs.windows(2) {
            assert!(
                w[1] - w[0] >= 3.0,
                "{n} events: stems {:.0} and {:.0} px apart",
                w[0],
                w[1]
            );
        }
        let tips = p.data.iter().filter(|d| d.len() == 1).count();
        let plot = p.plot.unwrap();
        // Every event shows (one tip per distinct pixel).
        assert!(
            tips >= n.min(plot.right as usize - plot.left as usize) / 2,
            "{n}: {tips} tips"
        );
        if n == 40 {
            assert_eq!(p.stems.len(), 40, "sparse stems are all drawn");
        }
    }
}

#[test]
fn bound_labels_are_named_in_the_legend_beside_the_plot_not_over_the_stems() {
    let fig = events(300, Legend::Right);
    let lay = layout(&fig).unwrap();
    let p = &lay.panels[0];
    let plot = p.plot.unwrap();
    assert!(p.ref_labels.is_empty(), "{:?}", p.ref_labels);
    let legend = p.legend.unwrap();
    assert!(!legend.overlaps(&plot));
    let names = texts_in(&lay, &legend);
    for want in [
        "both layers",
        "direct bound 4.1e-3 s",
        "appendix bound 3.0e-3 s",
    ] {
        assert!(names.contains(&want), "{want} not in the legend: {names:?}");
    }
    // No text inside the plot area over a stem or a tip.
    for t in lay.texts.iter().filter(|t| t.area.overlaps(&plot)) {
        let hit: f64 = p.data.iter().map(|d| t.area.covered(d)).sum();
        assert_eq!(hit, 0.0, "{:?} over the data", t.text);
    }
}

#[test]
fn labels_inside_the_plot_avoid_the_stems_where_there_is_room() {
    let fig = events_within(60, Legend::Hidden, 6.0, 14.0);
    let lay = layout(&fig).unwrap();
    let p = &lay.panels[0];
    assert_eq!(p.ref_labels.len(), 2);
    for b in &p.ref_labels {
        for s in &p.stems {
            assert_eq!(
                b.covered(&[s[0], s[1]]),
                0.0,
                "label {b:?} over the stem {s:?}"
            );
        }
    }
}

/// A line with an empty label is counted as named nowhere, beside the line or in a
/// legend; one with a label is named in either place and drawn off the data.
#[test]
fn a_reference_line_without_a_label_is_reported_unnamed() {
    let x: Vec<f64> = (0..=40).map(|k| f64::from(k) * 0.5).collect();
    let y: Vec<f64> = x.iter().map(|t| 4.0 * (-t / 5.0).exp() + 0.5).collect();
    for legend in [Legend::Inside, Legend::Right, Legend::Hidden] {
        let panel = |label: &str| {
            Panel::new("error [-]")
                .legend(legend)
                .series(Series::line("beta = 1", x.clone(), y.clone()))
                .hline(0.0, label)
        };
        for (label, unnamed) in [("", 1), ("zero error", 0)] {
            let fig = Figure::new("Error", "time t [s]").panel(panel(label));
            let lay = layout(&fig).unwrap();
            let p = &lay.panels[0];
            assert_eq!(p.ref_styles.len(), 1, "{legend:?}: the line is drawn");
            assert_eq!(p.unnamed_refs, unnamed, "{legend:?}, label {label:?}");
            if !label.is_empty() {
                assert!(
                    lay.texts.iter().any(|t| t.text == label),
                    "{legend:?}: {label:?} is not drawn"
                );
                let plot = p.plot.unwrap();
                for t in lay.texts.iter().filter(|t| t.area.overlaps(&plot)) {
                    let hit: f64 = p.data.iter().map(|d| t.area.covered(d)).sum();
                    assert_eq!(hit, 0.0, "{legend:?}: {:?} over the data", t.text);
                }
            }
        }
    }
}

/// Three robots on circles; the outer one overshoots its circle towards the top right,
/// where a legend inside the plane would go.
fn robots() -> auxlayer_plot::PlaneScene {
    use auxlayer_plot::{PlaneScene, Pose};
    let arc = |r: f64, a0: f64, a1: f64, bulge: f64| -> Vec<(f64, f64)> {
        (0..=200)
            .map(|k| {
                let s = k as f64 / 200.0;
                let a = a0 + (a1 - a0) * s;
                let r = r * (1.0 + bulge * (std::f64::consts::PI * s).sin());
                (r * a.cos(), r * a.sin())
            })
            .collect()
    };
    PlaneScene {
        title: "Robots".into(),
        circles: vec![0.5, 0.9, 1.3],
        paths: vec![
            arc(0.5, 0.0, 5.0, 0.0),
            arc(0.9, 1.0, 5.5, 0.0),
            arc(1.3, -0.4, 1.3, 0.12),
        ],
        starts: vec![Pose::new(0.5, 0.0, 1.57); 3],
        ends: vec![Pose::new(0.5, 0.0, 1.57); 3],
        labels: vec!["robot 1".into(), "robot 2".into(), "robot 3".into()],
        leader_angle: Some(-0.5),
        target_angle: Some(0.5),
        unit: "m".into(),
        size: 900,
        numbers: vec![],
    }
}

#[test]
fn the_plane_legend_hides_no_path() {
    let lay = auxlayer_plot::plane_layout(&robots()).unwrap();
    let legend = lay.legend.unwrap();
    let hidden: f64 = lay
        .data
        .iter()
        .map(|d| legend.inflate(2.0).covered(d))
        .sum();
    assert_eq!(
        hidden, 0.0,
        "the legend {legend:?} hides {hidden:.0} px of paths"
    );
    // The whole overshoot is inside the plot area.
    let plot = lay.plot.unwrap();
    assert!(lay
        .data
        .iter()
        .flatten()
        .all(|p| plot.inflate(1.0).contains(*p)));
}

/// Past the palette's eight colours the robots' paths in the plane view change dash, so
/// that twelve robots are twelve looks (the layout reports how each path was drawn), and
/// a legend that names them shows the dash beside the colour.
#[test]
fn twelve_robots_in_the_plane_look_different() {
    use auxlayer_plot::Pose;
    let mut scene = robots();
    let n = 12;
    scene.circles = (0..n).map(|i| 0.5 + 0.1 * i as f64).collect();
    scene.paths = (0..n)
        .map(|i| {
            let r = 0.5 + 0.1 * i as f64;
            (0..=50)
                .map(|k| (r * (k as f64 * 0.02).cos(), r * (k as f64 * 0.02).sin()))
                .collect()
        })
        .collect();
    scene.starts = vec![Pose::new(0.5, 0.0, 1.57); n];
    scene.ends = vec![Pose::new(0.5, 0.0, 1.57); n];
    scene.labels = (0..n).map(|i| format!("robot {}", i + 1)).collect();
    let lay = auxlayer_plot::plane_layout(&scene).unwrap();
    assert_eq!(lay.looks.len(), n);
    for a in 0..n {
        for b in 0..a {
            let (la, lb) = (&lay.looks[a], &lay.looks[b]);
            assert!(
                (la.color, la.style) != (lb.color, lb.style),
                "robots {} and {} look alike: {la:?}",
                b + 1,
                a + 1
            );
        }
    }
    assert_eq!(lay.looks[0].style, Style::Solid);
    assert_ne!(lay.looks[8].style, Style::Solid);
}

/// A way of giving colours and styles: its name, the colour and the style of agent `i`.
type Way = (&'static str, fn(usize) -> Option<usize>, fn(usize) -> Style);

/// A panel of `n` agents' states beside a legend, with colours given as `color` gives
/// them (`None`: the palette in turn) and line styles as `style` does.
fn agents(n: usize, color: fn(usize) -> Option<usize>, style: fn(usize) -> Style) -> Figure {
    let t: Vec<f64> = (0..=200).map(|k| f64::from(k) * 0.05).collect();
    let mut p = Panel::new("state x_i [-]").legend(Legend::Right);
    for i in 0..n {
        let y: Vec<f64> = t
            .iter()
            .map(|&t| (i as f64 * 0.37 + t).sin() * (-0.1 * t).exp())
            .collect();
        let mut s = Series::line(format!("x{}", i + 1), t.clone(), y).style(style(i));
        if let Some(c) = color(i) {
            s = s.color(c);
        }
        p = p.series(s);
    }
    Figure::new(format!("{n} agents"), "time t [s]").panel(p)
}

/// Past the palette's eight colours (and past the six the state figures cycle through,
/// and the robots' colour-and-dash cycle) every series of a panel is drawn with a look of
/// its own, and its legend entry with the same; a panel whose series do not collide is
/// drawn as asked.
#[test]
fn many_agents_each_get_a_look_of_their_own() {
    use std::collections::HashSet;
    let ways: [Way; 3] = [
        ("the palette in turn", |_| None, |_| Style::Solid),
        ("six colours in turn", |i| Some(i % 6), |_| Style::Solid),
        ("colour i, dash i mod 4", Some, |i| {
            [Style::Solid, Style::Dashed, Style::DashDot, Style::Dotted][i % 4]
        }),
    ];
    for (what, color, style) in ways {
        for n in [5, 9, 13, 40, auxlayer_plot::DISTINCT_LINES] {
            let lay = layout(&agents(n, color, style)).unwrap();
            let looks = &lay.panels[0].looks;
            assert_eq!(looks.len(), n);
            let distinct: HashSet<_> = looks.iter().map(|l| (l.color, l.style, l.marker)).collect();
            assert_eq!(distinct.len(), n, "{what}, {n} agents: {looks:?}");
            for l in looks {
                assert!(l.style.is_line(), "{what}: {l:?}");
            }
            // The legend of many agents is set in columns beside the plot, as tall as
            // the plot at most, not running off the picture.
            let (plot, legend) = (lay.panels[0].plot.unwrap(), lay.panels[0].legend.unwrap());
            assert!(
                legend.left >= plot.right,
                "{what}, {n}: {legend:?} {plot:?}"
            );
            assert!(
                legend.top >= plot.top - 0.5 && legend.bottom <= plot.bottom + 0.5,
                "{what}, {n} agents: legend {legend:?}, plot {plot:?}"
            );
            let names: Vec<_> = lay
                .texts
                .iter()
                .filter(|t| t.text.starts_with('x'))
                .collect();
            assert_eq!(names.len(), n, "{what}: every agent named");
            for t in &names {
                assert!(
                    t.area.left >= legend.left && t.area.right <= legend.right + 0.5,
                    "{what}, {n}: {t:?} outside {legend:?}"
                );
            }
        }
        // Six agents or fewer: the colours asked for, the styles asked for, no marker.
        let lay = layout(&agents(6, color, style)).unwrap();
        for (i, l) in lay.panels[0].looks.iter().enumerate() {
            let want = auxlayer_plot::PALETTE[color(i).unwrap_or(i) % 8];
            assert_eq!(
                (l.color, l.style, l.marker),
                (want, style(i), None),
                "{what}"
            );
        }
    }
}

/// Robots on close circles (0.3, 0.4, 0.5 m, as in the paper's experiment) that each
/// went round their circle a few times and swung out and back (a large beta), ending side
/// by side: every near place for a label beside the end arrows is crossed by a path.
fn robots_wound() -> auxlayer_plot::PlaneScene {
    use auxlayer_plot::{PlaneScene, Pose};
    let radii = [0.3, 0.4, 0.5];
    let end = 5.78;
    let path = |r: f64, k: usize| -> Vec<(f64, f64)> {
        let turns = 2.0 + k as f64;
        (0..=2000)
            .map(|j| {
                let s = j as f64 / 2000.0;
                let a = end - std::f64::consts::TAU * turns * (1.0 - s);
                // A swing off the circle, as a robot with saturated inputs makes.
                let r =
                    r * (1.0 + 0.18 * (std::f64::consts::PI * s * 7.0).sin().powi(2) * (1.0 - s));
                (r * a.cos(), r * a.sin())
            })
            .collect()
    };
    let pose = |r: f64| {
        Pose::new(
            r * end.cos(),
            r * end.sin(),
            end + std::f64::consts::FRAC_PI_2,
        )
    };
    PlaneScene {
        title: "beta = 8: robots on their circles".into(),
        circles: radii.to_vec(),
        paths: radii.iter().enumerate().map(|(k, r)| path(*r, k)).collect(),
        starts: radii.iter().map(|r| Pose::new(*r, 0.0, 1.57)).collect(),
        ends: radii.iter().map(|r| pose(*r)).collect(),
        labels: radii
            .iter()
            .enumerate()
            .map(|(k, r)| format!("robot {} ({r} m)", k + 1))
            .collect(),
        leader_angle: Some(end),
        target_angle: None,
        unit: "m".into(),
        size: 900,
        numbers: vec![],
    }
}

#[test]
fn robot_labels_are_written_where_no_path_passes() {
    for scene in [robots(), robots_wound()] {
        let lay = auxlayer_plot::plane_layout(&scene).unwrap();
        assert_eq!(lay.labels.len(), scene.labels.len(), "{}", scene.title);
        assert_eq!(lay.paths.is_empty(), scene.paths.is_empty());
        let plot = lay.plot.unwrap();
        for (k, label) in lay.labels.iter().enumerate() {
            assert!(
                plot.contains((label.left, label.top))
                    && plot.contains((label.right, label.bottom)),
                "{}: label {k} {label:?} outside the plot {plot:?}",
                scene.title
            );
            for (i, path) in lay.paths.iter().enumerate() {
                let over = label.covered(path);
                assert_eq!(
                    over, 0.0,
                    "{}: label {k} {label:?} lies over {over:.0} px of path {i}",
                    scene.title
                );
            }
            // Nor over another label.
            for (j, other) in lay.labels.iter().enumerate().skip(k + 1) {
                assert!(
                    !label.overlaps(other),
                    "{}: labels {k} and {j} overlap",
                    scene.title
                );
            }
        }
    }
}

/// An event panel's caption, as long as a figure of the paper writes, beside a legend.
fn long_caption() -> Figure {
    let t: Vec<f64> = (1..=200).map(|k| f64::from(k) * 0.1).collect();
    let iv: Vec<f64> = t
        .iter()
        .map(|t| 0.01 + 0.002 * (t * 3.0).sin().abs())
        .collect();
    let states = Panel::new("physical state x_i [-]")
        .title("Physical layer: states x_i")
        .legend(Legend::Right)
        .series(Series::line("x1", t.clone(), iv.clone()))
        .series(Series::line(
            "leader x0 = 7.33861",
            vec![0.0, 20.0],
            vec![0.012; 2],
        ));
    let events = Panel::new("inter-event time [s]")
        .title(
            "Auxiliary layer (sends z): 1234 events, smallest interval 0.00566 s, \
             Theorem 2 bound 0.0004629 s (not guaranteed)",
        )
        .legend(Legend::Right)
        .series(Series::stems("auxiliary", t, iv));
    Figure::new("Figure 2. beta = 1", "time t [s]")
        .panel(states)
        .panel(events)
        .size(1200, 1100)
}

#[test]
fn a_caption_wider_than_its_plot_is_set_in_lines_centred_over_the_plot() {
    let lay = layout(&long_caption()).unwrap();
    for (k, p) in lay.panels.iter().enumerate() {
        let (title, plot) = (p.title.unwrap(), p.plot.unwrap());
        let centre = (title.left + title.right) / 2.0;
        let plot_centre = (plot.left + plot.right) / 2.0;
        assert!(
            (centre - plot_centre).abs() <= 1.0,
            "panel {k}: caption centred at {centre:.0}, its plot at {plot_centre:.0}"
        );
        assert!(
            title.left >= plot.left - 0.5 && title.right <= plot.right + 0.5,
            "panel {k}: caption {title:?} wider than its plot {plot:?}"
        );
        assert!(
            title.bottom < plot.top,
            "panel {k}: caption inside its plot"
        );
    }
    // The long caption took two lines or more, reported as one text: the caption, in
    // the box its lines fill.
    let fig = long_caption();
    let caption = fig.panels[1].title.as_deref().unwrap();
    let events = lay.panels[1].title.unwrap();
    let over: Vec<&str> = lay
        .texts
        .iter()
        .filter(|t| t.area.overlaps(&events))
        .map(|t| t.text.as_str())
        .collect();
    assert_eq!(over, [caption]);
    let one_line = lay.panels[0].title.unwrap();
    let h = |b: &PixelBox| b.bottom - b.top;
    assert!(
        h(&events) > 1.8 * h(&one_line),
        "{events:?} against {one_line:?}"
    );
}

#[test]
fn a_step_curve_holds_its_last_value_to_the_horizon() {
    // A cumulative count whose last event is at 19 s of a 20 s run.
    let s = Series::steps("events", vec![1.0, 2.0, 19.0], vec![1.0, 2.0, 3.0], 20.0);
    assert_eq!(s.x, [1.0, 2.0, 2.0, 19.0, 19.0, 20.0]);
    assert_eq!(s.y, [1.0, 1.0, 2.0, 2.0, 3.0, 3.0]);
    // Nothing added at or before the last point.
    let s = Series::steps("events", vec![1.0, 2.0], vec![1.0, 2.0], 2.0);
    assert_eq!((s.x, s.y), (vec![1.0, 2.0, 2.0], vec![1.0, 1.0, 2.0]));
    let fig = Figure::new("counts", "time t [s]")
        .x_range(0.0, 20.0)
        .panel(Panel::new("events [-]").series(Series::steps(
            "n",
            vec![1.0, 19.0],
            vec![1.0, 2.0],
            20.0,
        )));
    let lay = layout(&fig).unwrap();
    let (p, plot) = (&lay.panels[0], lay.panels[0].plot.unwrap());
    let right = p
        .data
        .iter()
        .flatten()
        .map(|q| q.0)
        .fold(f64::MIN, f64::max);
    assert!(
        right >= plot.right - 1.0,
        "the curve stops at {right}, the plot at {}",
        plot.right
    );
}

#[test]
fn a_deeper_series_is_drawn_first_and_keeps_its_place_in_the_legend() {
    let t = vec![0.0, 1.0];
    let fig = |depth: i32| {
        Figure::new("order", "time t [s]").panel(
            Panel::new("y [-]")
                .legend(Legend::Right)
                .series(Series::line("first", t.clone(), vec![1.0, 1.0]))
                .series(Series::line("second", t.clone(), vec![2.0, 2.0]).depth(depth)),
        )
    };
    let y_of_first_drawn = |f: &Figure| {
        let lay = layout(f).unwrap();
        let legend = lay.panels[0].legend.unwrap();
        let names: Vec<&str> = texts_in(&lay, &legend);
        assert_eq!(
            names,
            ["first", "second"],
            "the legend keeps the panel's order"
        );
        lay.panels[0].data[0][0].1
    };
    let on_top = y_of_first_drawn(&fig(0));
    let under = y_of_first_drawn(&fig(1));
    // y = 2 is higher on the picture (smaller pixel y) than y = 1.
    assert!(
        under < on_top,
        "the deeper series was not drawn first: {under} vs {on_top}"
    );
}

/// A figure's title too long for one line is broken into lines that stay inside the
/// picture, clear of its edges, and the panels start below it.
#[test]
fn a_long_figure_title_is_set_in_lines_inside_the_picture() {
    let title = "Figure 2.1. beta = 1: both layers' states and events under the offset attack on agent 1 (dynamic trigger, Euler dt = 10⁻⁵, the paper's method)";
    let fig = Figure::new(title, "t [s]")
        .panel(Panel::new("x [-]").series(Series::line("x", vec![0.0, 1.0], vec![0.0, 1.0])))
        .size(800, 500);
    let lay = layout(&fig).unwrap();
    let lines: Vec<_> = lay
        .texts
        .iter()
        .filter(|t| title.contains(t.text.as_str()) && t.text.len() > 10)
        .collect();
    assert!(lines.len() >= 2, "{lines:?}");
    let joined: Vec<&str> = lines.iter().map(|t| t.text.as_str()).collect();
    assert_eq!(joined.join(" "), title);
    for t in &lines {
        assert!(t.area.left >= 10.0 && t.area.right <= 790.0, "{t:?}");
    }
    let plot = lay.panels[0].plot.unwrap();
    let bottom = lines.iter().map(|t| t.area.bottom).fold(0.0, f64::max);
    assert!(plot.top > bottom, "{plot:?} under {bottom}");
}

/// So is a plane view's.
#[test]
fn a_long_plane_title_is_set_in_lines_inside_the_picture() {
    let mut scene = robots();
    scene.title =
        "paper-robots-attack-wrapped-target: beta = 1.25, attack x_ad = 0.5, t = 0 to 60 s".into();
    let lay = auxlayer_plot::plane_layout(&scene).unwrap();
    let title = lay.title.unwrap();
    assert!(title.left >= 10.0 && title.right <= 890.0, "{title:?}");
    // Two lines: taller than one.
    let one = {
        scene.title = "Robots".into();
        auxlayer_plot::plane_layout(&scene).unwrap().title.unwrap()
    };
    assert!(
        title.bottom - title.top > 1.8 * (one.bottom - one.top),
        "{title:?} {one:?}"
    );
    assert!(lay.plot.unwrap().top > title.bottom);
}

/// A caption set in two lines is balanced: its last line is no lone word.
#[test]
fn a_caption_in_lines_ends_with_no_lone_word() {
    let caption = "Inter-layer events (c1, c2, c3 of Table I's beta = 5 column for every beta)";
    // The caption's box in a figure `w` pixels wide.
    let boxed = |text: &str, w: u32| {
        let fig = Figure::new("Trade-off", "beta [-]")
            .panel(Panel::new("events [-]").title(text).series(Series::line(
                "e",
                vec![0.0, 1.0],
                vec![0.0, 1.0],
            )))
            .size(w, 400);
        let lay = layout(&fig).unwrap();
        (lay.panels[0].title.unwrap(), lay.panels[0].plot.unwrap())
    };
    let width = |b: &PixelBox| b.right - b.left;
    let height = |b: &PixelBox| b.bottom - b.top;
    let (area, plot) = boxed(caption, 400);
    // The caption's width on one line, at the narrow figure's font size: measured on a
    // wide figure and scaled by a short text's widths in both.
    let (short_narrow, _) = boxed("Inter-layer events", 400);
    let (short_wide, _) = boxed("Inter-layer events", 2000);
    let (whole_wide, _) = boxed(caption, 2000);
    let whole = width(&whole_wide) * width(&short_narrow) / width(&short_wide);
    assert!(
        whole > width(&plot),
        "the test needs a caption wider than the plot"
    );
    assert!(
        height(&area) > 1.8 * height(&short_narrow),
        "two lines: {area:?}"
    );
    assert!(
        height(&area) < 2.8 * height(&short_narrow),
        "two lines: {area:?}"
    );
    assert!(width(&area) <= width(&plot) + 1.0);
    assert!(
        width(&area) < 0.62 * whole,
        "the longer line {:.0} px of {whole:.0}: the last line is a lone word",
        width(&area)
    );
}
